# Flock: 400 boids with cohesion to the flock's centre of mass (the lecture), separation from
# close neighbours and alignment with the neighbours' velocity (Reynolds 1987), speeds kept
# between 1 and 2.5 m/s. Neighbours come from a grid hash, not an O(N²) search.
scene: flock
seed: 8
render: {width: 320, height: 240, spp: 32}
camera: {position: [2.0, 2.5, 8.0], look_at: [2.0, 2.0, 0], up: [0, 1, 0], fov: 50}
lights:
  - {type: constant, radiance: [0.55, 0.65, 0.8]}
  - {type: directional, direction: [-0.3, -1, -0.4], irradiance: 2}
objects:
  - name: birds
    generator: particles
    preset: flock
animation: {fps: 24, frames: 48}
stages: "0:48:16"
