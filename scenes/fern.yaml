# Barnsley fern: the attractor of four affine maps (Barnsley 1988: stem p=.01, successive
# fronds p=.85, lowest left/right leaflets p=.07 each), as a point cloud with a green gradient.
# Stage k applies the random IFS operator k times to every point at once: stage 0 fills the
# attractor's bounding box, stage 1 is the "collage" of its four affine copies, and the cloud
# then converges to the fern (within 0.85^k of its size). Randomness, as in the lecture: `curl`
# bends a fern to one side, `curl_jitter` gives every seed its own bend; `arch` curves the
# frond out of the plane (3-D). Three ferns: curled right, Barnsley's own, and an arched one.
scene: fern
seed: 2
render: {width: 288, height: 224, spp: 24}
camera: {position: [0, 5.5, 19], look_at: [0, 4.6, 0], fov: 36}
lights:
  - {type: constant, radiance: [0.16, 0.2, 0.17]}                                  # green shade
  - {type: area, position: [-6, 12, 10], look_at: [0, 4, 0], size: 6, radiance: 3.5}   # soft light through the canopy
ground: {material: {type: diffuse, color: [0.23, 0.17, 0.11]}}                    # forest soil
objects:
  - name: curled
    generator: fern
    preset: curled
    params: {iterations: 24, points: 24000, radius: 0.035, curl: -3.0}
    transform: {translate: [-5.2, 0, -1.5], rotate: [0, 20, 0], scale: 0.8}
  - name: barnsley
    generator: fern
    params: {iterations: 24, points: 24000, radius: 0.035}
  - name: arched
    generator: fern
    preset: frond3d
    params: {iterations: 24, points: 24000, radius: 0.035, curl: 5.0}
    transform: {translate: [5.2, 0, -1.5], rotate: [0, -20, 0], scale: 0.8}
stages: [0, 1, 3, 24]
