# A composed landscape: fractal terrain with a lake, L-system and fractal trees on its
# slopes, a waterfall that pours off a hill and runs down the terrain into the lake
# (its drops collide with the terrain itself, looked up by name), and a flag in the wind.
# Every object is grown from the one scene seed; `stages: last` renders the final state
# (frame 47 of the simulations, the finest level of the terrain, the last generation).
scene: valley
seed: 11
render: {width: 480, height: 300, spp: 48}
camera: {position: [7.6, 3.3, 7.4], look_at: [0, 1.0, 0.6], fov: 40}
lights:
  - {type: sky, elevation: 35, azimuth: 300}
ground: {material: {type: diffuse, color: [0.30, 0.28, 0.24]}}
animation: {fps: 24, frames: 48}
objects:
  - name: land
    generator: fbm
    params: {grid: 129, size: 12, height: 2.4, hurst: 0.8, sea_level: 0.3, skirt: 0.3}
    material: {type: vertex_color}
  - name: falls                      # no transform: it collides with `land` in world space
    generator: particles
    preset: waterfall
    params:
      emitter: {center: [0.0, 1.6, 3.2], tangent: [0, 0, 1], size: [0.7, 0.05]}
      velocity: {axis: [1, 0, 0]}
      collisions:
        heightfields: [{object: land, restitution: 0.2, friction: 0.5}]
        planes: [{point: [0, 0.72, 0], normal: [0, 1, 0], restitution: 0.1, friction: 0.6}]   # the lake
    materials:
      water: {type: vertex_color}
  - name: elm                        # ABOP fig. 2.8a: a ternary tree bent by tropism
    generator: lsystem
    preset: abop-2.8a
    transform: {translate: [-2.2, 1.2, 0.8], scale: 0.22}
  - name: oak
    generator: fractal_tree
    preset: tree3d
    transform: {translate: [3.8, 1.35, -3.0], scale: 0.45}
  - name: flag
    generator: cloth
    preset: flag
    material: {type: diffuse, color: [0.6, 0.6, 0.62]}    # the pole
    materials:
      cloth: {type: checker, color: [0.75, 0.1, 0.08], color2: [0.95, 0.92, 0.85], scale: 6}
    transform: {translate: [-0.8, 1.35, 3.8], rotate: [0, 30, 0], scale: 0.65}
stages: last
