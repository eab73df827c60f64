# Fountain: a nozzle at 0.3 m shoots ~220 drops per frame straight up at 5.2 m/s inside a
# 7° ejection cone; gravity bends them into a parabolic plume (apex ≈ v²/2g ≈ 1.4 m above
# the nozzle) and they splash on the ground (restitution 0.3). Drops are ellipsoids along velocity.
scene: fountain
seed: 4
render: {width: 240, height: 320, spp: 32}
camera: {position: [0, 1.0, 4.2], look_at: [0, 0.9, 0], up: [0, 1, 0], fov: 40}
lights:
  - {type: constant, radiance: [0.2, 0.25, 0.32]}
  - {type: directional, direction: [-0.5, -1, -0.6], irradiance: 2.5}
ground: {height: 0, size: 8, material: {type: diffuse, color: [0.35, 0.33, 0.3]}}
objects:
  - name: jet
    generator: particles
    preset: fountain
    materials:
      water: {type: vertex_color}
animation: {fps: 24, frames: 48}
stages: "12:48:12"
