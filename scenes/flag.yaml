# A flag in gusty wind: a 1.5 x 1 m mass-spring sheet pinned along its left edge to a pole,
# pushed by per-triangle aerodynamic drag and lift (air 1.2 kg/m^3, wind 7 m/s along +X with
# 30 % gusts travelling downwind). Smooth normals, one level of Loop subdivision. The pole is
# the preset's capsule collider, drawn with the object's material.
scene: flag
seed: 3
render: {width: 320, height: 240, spp: 32}
camera: {position: [0.9, 1.4, 3.4], look_at: [0.75, 1.2, 0], up: [0, 1, 0], fov: 40}
lights:
  - {type: constant, radiance: [0.3, 0.34, 0.4]}
  - {type: directional, direction: [-0.3, -1, -0.7], irradiance: 3}
objects:
  - name: flag
    generator: cloth
    preset: flag
    params: {render_subdivisions: 1}
    materials:
      cloth: {type: checker, color: [0.1, 0.2, 0.6], color2: [0.95, 0.95, 0.92], scale: 6}
    material: {type: diffuse, color: [0.6, 0.6, 0.62]}   # the pole
animation: {fps: 24, frames: 48}
stages: "0:48:12"
