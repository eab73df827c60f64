# ABOP figure 1.26, a flowering plant (n = 5, 18°): each internode carries two leaves,
# every apex ends in a flower of five wedge-shaped petals around a pedicel.
# (ABOP's module names plant, internode, seg, leaf, flower, pedicel, wedge are written
# P, I, S, L, K, D, W; the petal polygon is written ( ) so that it takes the flower role.)
scene: plant-flowering
seed: 1
render: {width: 320, height: 400, spp: 48}
camera: {position: [0.6, 1.2, 3.0], look_at: [0.2, 0.85, 0], fov: 40}
lights:
  - {type: sky, elevation: 45, azimuth: 70}
ground: {material: {type: diffuse, color: [0.3, 0.26, 0.18]}}
objects:
  - name: plant
    generator: lsystem
    preset: abop-1.26
    transform: {scale: 0.026}
    materials:
      flower: {type: diffuse, color: [0.95, 0.85, 0.3], two_sided: true}
stages: last
