# Waterfall (Reeves 1983): a 1.2 m lip at 2 m height pours ~500 drops per frame forward (+Z).
# Drops fall under gravity with a little drag and turbulence, are drawn as ellipsoids stretched
# along their velocity (motion streaks), splash on the pool (restitution 0.25, friction 0.4)
# and fade out at the end of their 1.6 s life. Births are spread over each frame, so the
# sheet of water has no layers.
scene: waterfall
seed: 2
render: {width: 320, height: 240, spp: 32}
camera: {position: [3.4, 1.2, 3.4], look_at: [0, 0.9, 0.7], up: [0, 1, 0], fov: 40}
lights:
  - {type: constant, radiance: [0.22, 0.27, 0.33]}            # overcast sky
  - {type: directional, direction: [-0.6, -1, -0.4], irradiance: 2.5}
ground: {height: 0, size: 10, material: {type: diffuse, color: [0.08, 0.1, 0.09]}}
objects:
  - name: falls
    generator: particles
    preset: waterfall
    materials:
      water: {type: vertex_color}   # white-blue drops in their particle colours (dielectric is darker and noisier)
animation: {fps: 24, frames: 48}
stages: "12:48:12"
