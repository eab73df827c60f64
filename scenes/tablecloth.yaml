# A tablecloth settling on a table: a 32 x 32 mass-spring sheet (1.6 m square, 0.2 kg/m^2)
# falls 6 cm onto a 1 m box; Coulomb friction (0.6) holds it on the top while the 30 cm
# overhang folds down over the edges into corner pleats. XPBD with 6 iterations per substep.
scene: tablecloth
seed: 4
render: {width: 400, height: 300, spp: 32}
camera: {position: [2.0, 1.75, 2.4], look_at: [0.0, 0.55, 0.0], up: [0, 1, 0], fov: 40}
lights:
  - {type: constant, radiance: [0.3, 0.3, 0.33]}
  - {type: directional, direction: [-0.6, -1, -0.35], irradiance: 3.2}
ground: {height: 0.0, size: 8}
objects:
  - name: tablecloth
    generator: cloth
    preset: tablecloth             # table: box 1 x 0.8 x 1 m centred at y = 0.4
    params: {render_subdivisions: 1}
    materials:
      cloth: {type: checker, color: [0.7, 0.1, 0.1], color2: [0.95, 0.93, 0.88], scale: 16}
    material: {type: plastic, color: [0.35, 0.2, 0.1], roughness: 0.4}   # the table
animation: {fps: 24, frames: 48}
stages: [0, 6, 12, 47]
