# Fireworks: three bursts of 500 sparks (Reeves' explosion: radial velocity from a point),
# each with its own colour and position; sparks glow, fade over ~1.6 s, fall under
# gravity with drag, and are ellipsoids stretched along their velocity (motion streaks).
scene: fireworks
seed: 7
render: {width: 320, height: 240, spp: 32}
camera: {position: [0, 3.2, 7.5], look_at: [0, 3.1, 0], up: [0, 1, 0], fov: 45}
lights:
  - {type: constant, radiance: 0.002}
objects:
  - name: show
    generator: particles
    preset: fireworks
    materials:
      fire: {type: emissive, strength: 1.0}
animation: {fps: 24, frames: 48}
stages: "6:48:12"
