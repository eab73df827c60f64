# The lecture's simple example: 500 particles start uniformly in the [-1, 1]³ box with
# velocities uniform in [-2, 2]³ m/s, fall under gravity (-1 along Y, as in the lecture's
# forces()) and bounce off the walls with a coefficient of restitution of 0.9: a particle
# past a wall is mirrored back by coef and its velocity reversed and scaled by coef.
scene: bouncing-box
seed: 9
render: {width: 256, height: 256, spp: 32}
camera: {position: [3.0, 2.2, 4.2], look_at: [0, 0, 0], up: [0, 1, 0], fov: 40}
lights:
  - {type: constant, radiance: 0.4}
  - {type: directional, direction: [-1, -1, -1], irradiance: 2.5}
ground: {height: -1.0, size: 6}
objects:
  - name: particles
    generator: particles
    preset: bouncing-box
animation: {fps: 24, frames: 72}
stages: "0:72:24"
