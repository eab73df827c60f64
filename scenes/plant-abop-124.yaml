# ABOP figure 1.24: three bracketed plants side by side, with a leaf on every tip.
#   left   1.24a  F -> F[+F]F[-F]F, 25.7°, n = 5      (edge rewriting)
#   middle 1.24d  X -> F[+X]F[-X]+X, F -> FF, 20°, n = 7 (node rewriting)
#   right  1.24f  X -> F-[[X]+X]+F[+FX]-X, F -> FF, 22.5°, n = 5
# Stems taper along each branch; leaves roll by the golden angle, so the flat plants catch light.
scene: plant-abop-124
seed: 4
render: {width: 480, height: 320, spp: 32}
camera: {position: [0, 1.1, 4.2], look_at: [0, 0.95, 0], fov: 40}
lights:
  - {type: sky, elevation: 35, azimuth: 60, scale: 1.0}
ground: {material: {type: diffuse, color: [0.28, 0.24, 0.17]}}
objects:
  - name: weed
    generator: lsystem
    preset: abop-1.24a
    transform: {translate: [-1.4, 0, 0], scale: 0.0082}
  - name: bush
    generator: lsystem
    preset: abop-1.24d
    transform: {translate: [0, 0, 0], scale: 0.0075}
  - name: shrub
    generator: lsystem
    preset: abop-1.24f
    transform: {translate: [1.4, 0, 0], scale: 0.019}
stages: last
