# Erosion as a post-pass: a diamond-square heightfield (stages 0..7 = levels, grid 2^k + 1),
# then 4 stages of droplet erosion (Beyer 2015): 40 000 rain drops per stage run downhill
# with inertia, pick up sediment on steep descents up to their capacity and drop it where
# they slow down, climb or die. Gullies cut into the slopes, fans of sediment fill the
# valley floors; terrain mass is conserved (info key mass_change).
#   natsim render scenes/terrain-erosion.yaml
scene: terrain-erosion
seed: 5
render: {width: 320, height: 240, spp: 16, exposure: 1.0}
camera: {position: [10, 7.5, 11], look_at: [0, 0.2, 0], fov: 40}
lights: [{type: sky, elevation: 18, azimuth: 120}]
ground: {material: {type: diffuse, color: [0.30, 0.28, 0.24]}}
objects:
  - name: valley
    generator: fbm
    params:
      grid: 257
      hurst: 1.0
      height: 2.2
      skirt: 0.3
      palette: {erosion_depth: 0.05}   # metres of cut or fill that show full scour / silt colour
      erosion: {type: droplets, iterations: 4, droplets: 60000, lifetime: 60, evaporation: 0.05, inertia: 0.2}
    material: {type: vertex_color}
stages: [8, 9, 12]
