# Erosion as a post-pass: a diamond-square heightfield (stages 0..7 = levels, grid 2^k + 1),
# then 4 stages of hydraulic erosion (rain, pipe-model water flow, sediment pick-up and
# deposition; mass is conserved), 150 time steps each.
#   natsim render scenes/terrain-erosion.yaml
scene: terrain-erosion
seed: 5
render: {width: 320, height: 240, spp: 16, exposure: 1.0}
camera: {position: [8, 5, 8], look_at: [0, 0.4, 0], fov: 42}
lights: [{type: sky, elevation: 25, azimuth: 140}]
ground: {material: {type: diffuse, color: [0.30, 0.28, 0.24]}}
objects:
  - name: valley
    generator: diamond_square
    params:
      grid: 129
      hurst: 0.8
      height: 1.8
      skirt: 0.3
      erosion: {type: hydraulic, iterations: 4, steps: 200}
    material: {type: vertex_color}
stages: [7, 9, 11]
