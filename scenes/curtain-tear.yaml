# A curtain torn by a projectile: a 32 x 32 mass-spring sheet (1.6 m, hung by its top edge)
# is hit at 0.45 s by an 8 cm ball flying at 15 m/s. Springs strained beyond 30 % break,
# one per substep, so the crack runs from its tip; the render mesh loses the faces the
# broken springs held and the ball punches through the hole. Explicit integrator
# (103 substeps per frame): the fine time step lets the tear propagate. The ball hands the
# cloth its speed where they touch, so the curtain billows back and swings, holed.
scene: curtain-tear
seed: 5
render: {width: 400, height: 300, spp: 32}
camera: {position: [1.9, 1.35, 2.5], look_at: [0.0, 1.15, -0.1], up: [0, 1, 0], fov: 46}
lights:
  - {type: constant, radiance: [0.3, 0.31, 0.35]}
  - {type: directional, direction: [-0.4, -0.8, -0.6], irradiance: 3.2}
ground: {height: 0.0, size: 8}
objects:
  - name: curtain
    generator: cloth
    preset: curtain-tear           # tear_strain 0.3; ball starts 0.8 m in front at t = 0.4 s
    params: {render_subdivisions: 1}
    materials:
      cloth: {type: checker, color: [0.45, 0.12, 0.42], color2: [0.93, 0.9, 0.82], scale: 12}
    material: {type: conductor, metal: Cu, roughness: 0.2}   # the ball
animation: {fps: 24, frames: 30}
stages: [0, 12, 14, 18, 29]
