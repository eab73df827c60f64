# Alpine ridges: Musgrave's ridged multifractal (Texturing and Modeling, ch. 16) of
# gradient-noise octaves. Each octave's signal (offset − |noise|)² peaks in sharp creases
# where the noise crosses zero; it is weighted by gain × the previous octave's signal, so
# detail piles up along the ridges while the valleys stay smooth. Stage k sums the first
# k octaves (stage 0 is flat): watch the crests sharpen.
#   natsim render scenes/terrain-ridged.yaml
scene: terrain-ridged
seed: 11
render: {width: 480, height: 320, spp: 32, exposure: 1.4}
camera: {position: [8.5, 7, 9.5], look_at: [0, 0.7, -0.3], fov: 42}
lights: [{type: sky, elevation: 28, azimuth: 200}]
ground: {material: {type: diffuse, color: [0.32, 0.30, 0.26]}}
objects:
  - name: alps
    generator: fbm
    params:
      method: ridged
      grid: 257
      size: 10
      height: 3.0
      hurst: 1.0           # per-octave amplitude lacunarity^-H (Musgrave's H = 1)
      lacunarity: 2.0
      frequency: 1.2       # noise cells across the terrain in the first octave
      offset: 1.0
      gain: 3.0            # > 2: detail only on the strongest ridges, broader smooth valleys
      skirt: 0.2           # diorama walls: the border is mostly high ground
      palette: {rock: [0.46, 0.42, 0.38], rock_line: 0.62, snow_line: 0.8, rock_slope: 40, snow_slope: 45}
    material: {type: vertex_color}
stages: [2, 4, 7]
