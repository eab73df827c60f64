# Fire (Reeves 1983): a disc of embers emits ~90 particles per frame (N = Mean + Rand·Var).
# Each particle is emissive, its colour and glow keyed to its age: white-yellow when born,
# orange, then dark red, and after 78 % of its life it turns into dark smoke (role "smoke").
# Buoyancy (gravity pointing up), drag and curl-noise turbulence make the flames lick.
# A 1.5 s pre-roll means the fire is already burning at frame 0.
scene: fire
seed: 3
render: {width: 320, height: 240, spp: 32, exposure: 0}
camera: {position: [0, 0.75, 3.0], look_at: [0, 0.55, 0], up: [0, 1, 0], fov: 38}
lights:
  - {type: constant, radiance: 0.004}           # night: the fire is the only real light
ground: {height: 0, size: 8, material: {type: diffuse, color: [0.25, 0.22, 0.2]}}
objects:
  - name: fire
    generator: particles
    preset: fire
    materials:
      fire: {type: emissive, strength: 1.0}      # the particles' own emission, unscaled
animation: {fps: 24, frames: 48}
stages: "0:48:12"
