# Fractal mountains: a spectral-fBm heightfield (Voss 1985) with a lake,
# coloured by altitude and slope (meadow, rock, snow), lit by Mitsuba's sunsky.
# Stages 0..8 are the refinement levels (level k adds the frequencies up to 2^(k-1)
# cycles across, on a (2^k + 1)^2 grid); `stages: last` renders only the finest.
#   natsim render scenes/mountains.yaml
scene: mountains
seed: 7
render: {width: 480, height: 320, spp: 32, exposure: 1.0}
camera: {position: [8.5, 4.2, 8.5], look_at: [0, 0.6, 0], fov: 42}   # a 3/4 aerial view
lights:
  - {type: sky, elevation: 22, azimuth: 150}
ground: {material: {type: diffuse, color: [0.32, 0.30, 0.26]}}
objects:
  - name: range
    generator: fbm
    params:
      grid: 257            # 2^n + 1 samples per side
      size: 10             # metres across (X and Z)
      height: 2.0          # metres from the lowest to the highest point
      hurst: 0.8           # H: smoother for larger H; fractal dimension 3 - H
      sea_level: 0.35      # water plane at 35 % of the height range
      skirt: 0.3           # diorama walls down to y = -0.3
      palette: {snow_line: 0.72, rock_slope: 38}
    material: {type: vertex_color}   # the terrain's altitude/slope colours
stages: last
