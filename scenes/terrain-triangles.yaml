# 2-D fractal mountain by triangle subdivision (lecture): each triangle splits into four at
# its edge midpoints and each midpoint moves along y by r = s·r_g·|b − a|, r_g ~ N(0, 1).
# A midpoint shared by two triangles is displaced once (keyed by its edge): no cracks.
# Stage k is the mesh after k levels (6·4^k triangles from the hexagon).
#   natsim render scenes/terrain-triangles.yaml
scene: terrain-triangles
seed: 4
render: {width: 320, height: 240, spp: 16}
camera: {position: [7, 5.5, 7], look_at: [0, 0, 0], fov: 45}
lights: [{type: sky, elevation: 30, azimuth: 140}]
ground: {material: {type: diffuse, color: [0.30, 0.28, 0.24]}}
objects:
  - name: island
    generator: triangles
    params: {initial: hexagon, iterations: 7, roughness: 0.12, sea_level: 0.45, size: 10}
    material: {type: vertex_color}
stages: [0, 1, 2, 4, 7]
