# Sierpinski triangle: each triangle keeps its three corner copies at scale 1/2, so iteration k
# has 3^k triangles of total area (3/4)^k and the similarity dimension is D = ln 3 / ln 2 ≈ 1.585.
# Here every triangle is a glazed ceramic tile (thickness > 0 makes closed prisms), seen slightly
# from below left so the tiles' edges catch the light. thickness: 0 gives the flat figure.
# `palette` colors each tile by its address: the three copies of iteration 1 get the three glazes
# and every finer level shades them, so the figure shows it is made of three copies of itself.
scene: sierpinski
seed: 1
render: {width: 320, height: 288, spp: 48}
camera: {position: [-0.9, -0.35, 3.6], look_at: [0, 0.3, 0], fov: 40}
lights:
  - {type: constant, radiance: [0.06, 0.06, 0.08]}                                   # dark backdrop
  - {type: area, position: [-2.5, 2.5, 3], look_at: [0, 0.3, 0], size: 2.5, radiance: 7}  # key light
  - {type: area, position: [2.5, -1, 2], look_at: [0, 0.3, 0], size: 1.5, radiance: [1.5, 1.8, 2.6]}  # cool fill
objects:
  - name: tiles
    generator: sierpinski
    params:
      iterations: 6
      size: 2.2
      thickness: 0.06
      palette: [[0.75, 0.22, 0.08], [0.85, 0.62, 0.16], [0.08, 0.42, 0.45]]       # terracotta, ochre, teal
    material: {type: vertex_color, roughness: 0.25}                                 # glazed: the palette under a gloss
stages: all
