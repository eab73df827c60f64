# Fractal tree: a trunk and a generator that puts three branches (at -42°, 8° and 42°, scaled
# 0.66/0.74/0.66) on every tip; stage k has k generations of branches. In 3-D every branching
# plane is rolled by the golden angle (137.5°) about its parent. Randomness (lecture: "vary the
# angles, the lengths and the branching factor"): angle and length jitter, dropped branches.
# Radii follow Leonardo's rule r² = Σ r_child². Leaves sit on every tip (role "leaf").
# For the lecture's flat generator use `preset: regular` (2-D, two branches at ±28°, scale 0.7).
scene: fractal-tree
seed: 3
render: {width: 320, height: 320, spp: 48}
camera: {position: [3.5, 1.8, 4.3], look_at: [0, 1.5, 0], fov: 44}
lights:
  - {type: constant, radiance: [0.36, 0.44, 0.6]}                                # sky
  - {type: directional, direction: [-0.5, -1, -0.6], irradiance: [3.3, 3.0, 2.5]}  # warm sun
ground: {material: {type: diffuse, color: [0.30, 0.36, 0.17]}}                    # meadow
objects:
  - name: tree
    generator: fractal_tree
    preset: tree3d
    params: {trunk_length: 0.95}
    materials:
      stem: {type: diffuse, color: [0.33, 0.22, 0.13]}
stages: all
