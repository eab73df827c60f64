# Koch snowflake: each segment becomes four at scale 1/3, so iteration k has 3·4^k segments
# and the similarity dimension is D = ln 4 / ln 3 ≈ 1.26 (natsim inspect reports it).
# Here the flake is a clear slab of ice (style: filled, depth > 0) standing on snow at dusk;
# stage k is iteration k. Try style: tube (a shaded outline) or curve: true (one Koch curve).
scene: koch
seed: 1
render: {width: 320, height: 320, spp: 48, max_depth: 12}
camera: {position: [0.9, 0.5, 4.8], look_at: [0, 0, 0], up: [0, 1, 0], fov: 40}
lights:
  - {type: constant, radiance: [0.10, 0.15, 0.28]}                                  # blue dusk all around
  - {type: area, position: [-3, 4, 3], look_at: [0, 0, 0], size: 2, radiance: 9}     # key light, front left
  - {type: area, position: [0, 5, -4], look_at: [0, 0, 0], size: 3, radiance: [3, 4, 6]}   # cold light from behind
ground: {material: {type: diffuse, color: [0.85, 0.9, 0.97]}}                         # snow
objects:
  - name: flake
    generator: koch
    params: {iterations: 4, size: 2.4, style: filled, depth: 0.18}
    material: {type: dielectric, ior: 1.31, tint: [0.82, 0.93, 1.0]}                 # clear ice
    transform: {rotate: [0, -20, 0]}                                                  # turned to show its thickness
stages: all
