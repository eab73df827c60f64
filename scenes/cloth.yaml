# The lecture's cloth: a 20 x 20 mass-spring grid (structural, shear and flexion springs,
# gravity and damping along the springs) held by two corners. It starts horizontal, falls,
# swings and hangs in the classic sag. The render mesh is Loop-subdivided twice (the lecture's
# figure shows 0, 1 and 2 levels: set render_subdivisions to compare). Two-sided checker fabric.
scene: cloth
seed: 1
render: {width: 320, height: 320, spp: 32}
camera: {position: [2.2, 1.3, 2.6], look_at: [0, 0.45, 0], up: [0, 1, 0], fov: 40}
lights:
  - {type: constant, radiance: 0.35}
  - {type: directional, direction: [-0.5, -1, -0.6], irradiance: 3}
ground: {height: -0.1, size: 6}
objects:
  - name: sheet
    generator: cloth
    preset: hanging-sheet          # 20 x 20, 1 m, pins: top-corners, mass 0.2 kg/m^2
    params: {render_subdivisions: 2}
    materials:
      cloth: {type: checker, color: [0.75, 0.15, 0.12], color2: [0.92, 0.88, 0.78], scale: 10}
animation: {fps: 24, frames: 72}
stages: "0:72:12"
