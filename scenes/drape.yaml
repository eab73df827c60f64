# A square cloth dropped over a ball resting on the floor: a 30 x 30 mass-spring sheet
# (1.4 m, 0.2 kg/m^2) falls from 0.9 m, drapes over the sphere (contact thickness 1 cm,
# Coulomb friction 0.5) and its free rim folds onto the floor. Stepped with XPBD (the
# preset's integrator): 13 substeps per frame instead of the ~150 the explicit bound needs.
scene: drape
seed: 2
render: {width: 400, height: 300, spp: 32}
camera: {position: [1.7, 1.5, 2.2], look_at: [0.0, 0.3, 0.0], up: [0, 1, 0], fov: 40}
lights:
  - {type: constant, radiance: [0.28, 0.3, 0.34]}
  - {type: directional, direction: [-0.5, -1, -0.3], irradiance: 3.2}
ground: {height: 0.0, size: 8}
objects:
  - name: cloth
    generator: cloth
    preset: drape                  # sphere r = 0.35 m on a floor plane at y = 0
    params: {render_subdivisions: 1}
    materials:
      cloth: {type: checker, color: [0.12, 0.32, 0.55], color2: [0.9, 0.86, 0.74], scale: 12}
    material: {type: plastic, color: [0.75, 0.55, 0.2], roughness: 0.3}    # the ball
animation: {fps: 24, frames: 48}
stages: [0, 8, 16, 47]
