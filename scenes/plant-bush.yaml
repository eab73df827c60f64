# ABOP figure 1.25, a three-dimensional bush (n = 7, 22.5°): apices A branch in three
# directions 137.5°-ish apart (the / rolls), internodes F grow by S -> FL, and every L is a
# polygon leaf ['''^^{-f+f+f-|-f+f+f}]. ! thins each new order of branches.
# Stage k is generation k: the bush grows from a bud to a dense shrub.
scene: plant-bush
seed: 1
render: {width: 320, height: 320, spp: 32}
camera: {position: [1.5, 1.0, 2.6], look_at: [0, 0.62, 0], fov: 40}
lights:
  - {type: sky, elevation: 40, azimuth: 30}
ground: {material: {type: diffuse, color: [0.3, 0.26, 0.18]}}
objects:
  - name: bush
    generator: lsystem
    preset: abop-1.25
    transform: {scale: 0.05}
stages: [3, 5, 7]
