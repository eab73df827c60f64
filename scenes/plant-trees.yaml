# ABOP chapter 2: three parametric trees (Honda's model), n = 10 / 10 / 6.
#   left   2.6a monopodial: a trunk A(l,w) with lateral B/C axes, divergence 137.5°
#   middle 2.7b sympodial: every apex forks into two, 10° and 60° off, $ keeps branches level
#   right  2.8a ternary, bent by tropism (T = gravity, e = 0.22)
# !(w) sets the published widths; leaves (and some flowers) sit at the tips.
scene: plant-trees
seed: 2
render: {width: 480, height: 320, spp: 32}
camera: {position: [0, 2.4, 12.5], look_at: [0, 2.6, 0], fov: 42}
lights:
  - {type: sky, elevation: 30, azimuth: 50}
ground: {material: {type: diffuse, color: [0.27, 0.3, 0.16]}}
objects:
  - name: monopodial
    generator: lsystem
    preset: abop-2.6a
    transform: {translate: [-3.0, 0, 0], scale: 0.9}
  - name: sympodial
    generator: lsystem
    preset: abop-2.7b
    transform: {translate: [0.3, 0, -1.0], scale: 0.9}
  - name: ternary
    generator: lsystem
    preset: abop-2.8a
    transform: {translate: [3.3, 0, 0], scale: 0.5}
stages: last
