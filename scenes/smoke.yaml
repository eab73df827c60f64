# Smoke: a slow, buoyant column (gravity +0.35 m/s²) blown sideways by wind through drag,
# swirled by curl noise. Puffs grow (size rate 0.12 m/s), fade in then out, and live 4 s.
scene: smoke
seed: 5
render: {width: 320, height: 240, spp: 32}
camera: {position: [1.0, 1.6, 6.5], look_at: [1.0, 1.5, 0], up: [0, 1, 0], fov: 45}
lights:
  - {type: constant, radiance: [0.5, 0.55, 0.62]}
  - {type: directional, direction: [-1, -0.6, -0.4], irradiance: 2}
ground: {height: 0, size: 10, material: {type: diffuse, color: [0.3, 0.32, 0.28]}}
objects:
  - name: plume
    generator: particles
    preset: smoke
animation: {fps: 24, frames: 48}
stages: "0:48:16"
