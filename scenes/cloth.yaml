# The lecture's cloth: a 20 x 20 mass-spring grid (structural, shear and flexion springs,
# gravity, damping along the springs) held by two corners. It starts horizontal, falls and
# swings into the classic sag. The three copies are the same simulation rendered as in the
# lecture's figure: the render mesh Loop-subdivided 0, 1 and 2 times (left to right): the
# facets of the raw 20 x 20 grid smooth out, the cloth itself does not change.
# A little air damping (1/s) lets the swing settle within the 4 seconds; two-sided checker fabric.
scene: cloth
seed: 1
render: {width: 480, height: 240, spp: 32}
camera: {position: [0.3, 0.75, 3.3], look_at: [0.0, 0.45, 0.0], up: [0, 1, 0], fov: 38}
lights:
  - {type: constant, radiance: 0.35}
  - {type: directional, direction: [-0.4, -1, -0.7], irradiance: 3}
ground: {height: -0.15, size: 8}
objects:
  - name: raw                      # the simulated grid itself
    generator: cloth
    preset: hanging-sheet          # 20 x 20, 1 m, pins: top-corners, 0.2 kg/m^2
    params: {render_subdivisions: 0, air_damping: 1.0}
    materials:
      cloth: {type: checker, color: [0.75, 0.15, 0.12], color2: [0.92, 0.88, 0.78], scale: 10}
    transform: {translate: [-1.35, 0, 0]}
  - name: loop1
    generator: cloth
    preset: hanging-sheet
    params: {render_subdivisions: 1, air_damping: 1.0}
    materials:
      cloth: {type: checker, color: [0.75, 0.15, 0.12], color2: [0.92, 0.88, 0.78], scale: 10}
  - name: loop2
    generator: cloth
    preset: hanging-sheet
    params: {render_subdivisions: 2, air_damping: 1.0}
    materials:
      cloth: {type: checker, color: [0.75, 0.15, 0.12], color2: [0.92, 0.88, 0.78], scale: 10}
    transform: {translate: [1.35, 0, 0]}
animation: {fps: 24, frames: 97}
stages: [0, 6, 18, 96]
