# Snow: flakes are born on a 6×6 m sheet 3 m up, fall at a terminal speed of about g/drag
# ≈ 1.2 m/s, drift with the wind and curl-noise gusts, and stick where they land
# (restitution 0, friction 1). A 4 s pre-roll fills the air at frame 0.
scene: snow
seed: 6
render: {width: 320, height: 240, spp: 32}
camera: {position: [0, 1.2, 4.5], look_at: [0, 1.0, 0], up: [0, 1, 0], fov: 50}
lights:
  - {type: constant, radiance: [0.3, 0.34, 0.42]}
  - {type: directional, direction: [0.4, -1, -0.5], irradiance: 1.5}
ground: {height: 0, size: 12, material: {type: diffuse, color: [0.55, 0.58, 0.62]}}
objects:
  - name: flakes
    generator: particles
    preset: snow
animation: {fps: 24, frames: 48}
stages: "0:48:16"
