# The lecture's 1-D fractal mountain: (a) the given segment, (b) its midpoint moved up by
# P(s)·(x_{i+1} − x_i)·Random(x_new) with P(s) = 2^-s and Random uniform in [0, 1],
# (c) the process repeated. Each stage is one round; the silhouette is a flat figure
# facing the camera, the ridge line is drawn on top (role "ridge").
#   natsim render scenes/terrain-midpoint.yaml
scene: terrain-midpoint
seed: 2
render: {width: 384, height: 192, spp: 16}
lights: [{type: constant, radiance: 1.0}]
objects:
  - name: profile
    generator: midpoint_1d
    # decay 0.5 is the lecture's P(s) = 2^-s (offsets shrink 4x per round: a smooth hill);
    # 0.8 keeps more detail in later rounds, which reads as a mountain range
    params: {iterations: 7, roughness: 1.0, decay: 0.8, random: symmetric, start: [-5, 0], end: [5, 0], base: -2, line_width: 0.04}
    material: {type: diffuse, color: [0.45, 0.52, 0.42]}
    materials: {ridge: {type: diffuse, color: [0.1, 0.1, 0.1]}}
stages: all
