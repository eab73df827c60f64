# ABOP figure 1.6, the quadratic Koch island: axiom F-F-F-F, F -> F-F+F+FF-F-F+F, 90°.
# Stage k is derivation k (k = 0..3): each edge is replaced by the eight-edge generator,
# scaled 1/4, so the island keeps its area while its coastline grows 2x per step
# (similarity dimension log 8 / log 4 = 1.5). Every stage is drawn at the same size, with
# lines of constant width, as in the book. Try preset abop-1.7a ... abop-1.10b too.
scene: lsystem-koch
seed: 1
render: {width: 256, height: 256, spp: 16}
lights:
  - {type: constant, radiance: 1.0}
objects:
  - name: island
    generator: lsystem
    preset: abop-1.6
    params: {line_width: 0.008}
    material: {type: diffuse, color: [0.08, 0.2, 0.45]}
stages: all
