# Sierpinski pyramid: a regular tetrahedron replaced by its four corner copies at scale 1/2,
# so iteration k has 4^k closed tetrahedra, the volume halves every iteration and the
# similarity dimension is D = ln 4 / ln 2 = 2 exactly. Polished gold on a stone floor.
scene: sierpinski-pyramid
seed: 1
render: {width: 320, height: 256, spp: 64}
camera: {position: [2.6, 1.7, 3.4], look_at: [0, 0.55, 0], fov: 40}
lights:
  - {type: constant, radiance: [0.17, 0.17, 0.2]}                                     # soft studio fill
  - {type: area, position: [-3, 4, 2], look_at: [0, 0.5, 0], size: 2.5, radiance: 12}  # key light
  - {type: area, position: [3, 2.5, -3], look_at: [0, 0.5, 0], size: 2, radiance: [3, 3.2, 4]}  # rim light
ground: {material: {type: diffuse, color: [0.2, 0.2, 0.22]}}                        # slate floor
objects:
  - name: pyramid
    generator: sierpinski_pyramid
    params: {iterations: 5, size: 2.0}
    material: {type: conductor, metal: Au, roughness: 0.18}
    transform: {rotate: [0, -23, 0]}                                               # an edge towards the camera
stages: all
