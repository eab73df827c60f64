# The lecture's L-system tree, exactly as on the slide: A -> AA, B -> A[B]AA(B), axiom B.
# "A" is a stem segment, "B" a branch (a segment ending in a leaf); "[" and "(" both open a
# branch, turned left or right by 45°, and "]" / ")" close it. Stage k is generation k:
#   B  ->  A[B]AA(B)  ->  AA[A[B]AA(B)]AAAA(A[B]AA(B))  -> ...
# Later generations are thinner (width_factor per branch order) and the branches taper.
scene: lsystem-lecture
seed: 1
render: {width: 256, height: 256, spp: 32}
lights:
  - {type: constant, radiance: 0.5}
  - {type: directional, direction: [-0.4, -0.6, -1], irradiance: 2.5}
objects:
  - name: tree
    generator: lsystem
    params:
      axiom: B
      rules: {A: AA, B: "A[B]AA(B)"}
      iterations: 4
      angle: 45
      symbols:
        A: stem                # a stem segment
        B: [stem, leaf]        # a branch: a segment ending in a leaf
        "[": [push, left]      # the branch turns left by 45°
        "]": pop
        "(": [push, right]     # turn right by 45°
        ")": pop
      width: 0.3
      width_factor: 0.75
      taper: 0.5
      leaf_size: 3.0
stages: all
