"""Named effects: parameter dicts a config selects with ``preset:`` (its params override them).

Sizes are in metres, Y up; each preset is small enough to simulate in well under
a second per frame and looks like its name at the default camera of its scene.
"""
from __future__ import annotations

FIRE = {
    "preroll": 1.5,
    "substeps": 2,
    "emitter": {"shape": "disc", "radius": 0.25, "volume": True},
    "emission": {"mean": 260, "var": 60},
    "velocity": {"direction": "normal", "cone": 10, "speed": {"mean": 0.5, "var": 0.2}},
    "lifetime": {"mean": 0.9, "var": 0.3},
    "size": {"mean": 0.032, "var": 0.01},
    "size_over_life": [(0.0, 0.6), (0.3, 1.1), (1.0, 0.4)],
    "color_over_life": [(0.0, (1.0, 0.92, 0.7)), (0.15, (1.0, 0.72, 0.3)), (0.45, (1.0, 0.38, 0.08)),
                        (0.68, (0.6, 0.1, 0.02)), (0.78, (0.1, 0.08, 0.07)), (1.0, (0.06, 0.06, 0.06))],
    "glow": {"mean": 3.0, "var": 0.8},
    "glow_over_life": [(0.0, 0.35), (0.2, 1.0), (0.45, 0.75), (0.7, 0.15), (0.78, 0.0), (1.0, 0.0)],
    "opacity_over_life": [(0.0, 0.8), (0.78, 0.5), (1.0, 0.0)],
    "role": "fire",
    "smoke_after": 0.78,
    "gravity": (0.0, 3.5, 0.0),
    "drag": 2.0,
    "turbulence": {"strength": 2.5, "scale": 0.3, "speed": 2.0},
    "attractors": [{"position": (0.0, 1.0, 0.0), "strength": 0.5, "softening": 0.3}],
}

WATERFALL = {
    "substeps": 4,
    "emitter": {"shape": "rectangle", "center": (0.0, 2.0, 0.0), "normal": (0.0, 1.0, 0.0), "size": (1.2, 0.06)},
    "emission": {"mean": 500, "var": 50},
    "velocity": {"direction": "fixed", "axis": (0.0, 0.0, 1.0), "cone": 6, "speed": {"mean": 1.3, "var": 0.25}},
    "lifetime": {"mean": 1.6, "var": 0.2},
    "size": {"mean": 0.018, "var": 0.006},
    "color": {"mean": (0.75, 0.88, 1.0), "var": (0.15, 0.1, 0.0)},
    "opacity": {"mean": 0.7, "var": 0.2},
    "opacity_over_life": [(0.0, 1.0), (0.8, 1.0), (1.0, 0.0)],
    "shape": "ellipsoid",
    "stretch": 1.0,
    "role": "water",
    "drag": 0.1,
    "turbulence": {"strength": 2.5, "scale": 0.25, "speed": 0.8},
    "collisions": {"planes": [{"point": (0.0, 0.0, 0.0), "normal": (0.0, 1.0, 0.0), "restitution": 0.35,
                               "friction": 0.3}]},
}

FOUNTAIN = {
    "substeps": 4,
    "emitter": {"shape": "disc", "center": (0.0, 0.3, 0.0), "radius": 0.03, "volume": True},
    "emission": {"mean": 220, "var": 30},
    "velocity": {"direction": "normal", "cone": 7, "speed": {"mean": 5.2, "var": 0.3}},
    "lifetime": {"mean": 1.9, "var": 0.2},
    "size": {"mean": 0.014, "var": 0.004},
    "color": {"mean": (0.8, 0.9, 1.0), "var": (0.1, 0.05, 0.0)},
    "opacity": {"mean": 0.75, "var": 0.15},
    "shape": "ellipsoid",
    "stretch": 1.0,
    "role": "water",
    "drag": 0.15,
    "collisions": {"planes": [{"point": (0.0, 0.0, 0.0), "normal": (0.0, 1.0, 0.0), "restitution": 0.3,
                               "friction": 0.3}]},
}

SMOKE = {
    "preroll": 3.0,
    "substeps": 2,
    "emitter": {"shape": "disc", "radius": 0.15, "volume": True},
    "emission": {"mean": 8, "var": 2},
    "velocity": {"direction": "normal", "cone": 20, "speed": {"mean": 0.6, "var": 0.2}},
    "lifetime": {"mean": 4.0, "var": 1.0},
    "size": {"mean": 0.05, "var": 0.015, "rate": 0.05},
    "color": {"mean": (0.7, 0.7, 0.72), "var": (0.1, 0.1, 0.1)},
    "opacity": {"mean": 0.2, "var": 0.05},
    "opacity_over_life": [(0.0, 0.0), (0.1, 1.0), (0.6, 0.6), (1.0, 0.0)],
    "role": "smoke",
    "gravity": (0.0, 0.35, 0.0),
    "wind": (0.6, 0.0, 0.0),
    "drag": 0.6,
    "turbulence": {"strength": 0.8, "scale": 0.8, "speed": 0.3},
}

SNOW = {
    "preroll": 4.0,
    "substeps": 2,
    "emitter": {"shape": "rectangle", "center": (0.0, 3.0, 0.0), "normal": (0.0, -1.0, 0.0), "size": (6.0, 6.0)},
    "emission": {"mean": 40, "var": 10},
    "velocity": {"direction": "normal", "speed": {"mean": 0.5, "var": 0.2}},
    "lifetime": {"mean": 8.0, "var": 1.0},
    "size": {"mean": 0.015, "var": 0.006},
    "color": {"mean": (0.97, 0.98, 1.0)},
    "role": "snow",
    "drag": 8.0,
    "wind": (0.3, 0.0, 0.1),
    "turbulence": {"strength": 1.5, "scale": 0.7, "speed": 0.2},
    "collisions": {"planes": [{"point": (0.0, 0.0, 0.0), "normal": (0.0, 1.0, 0.0), "restitution": 0.0,
                               "friction": 1.0}]},
}

FIREWORKS = {
    "substeps": 2,
    "emitter": {"shape": "point", "center": (0.0, 3.0, 0.0)},
    "emission": {"mean": 0, "var": 0, "bursts": [
        {"time": 0.1, "count": 500, "position": (-1.2, 3.2, 0.0), "color": (1.0, 0.35, 0.2)},
        {"time": 0.6, "count": 500, "position": (1.1, 3.6, -0.5), "color": (0.35, 0.8, 1.0)},
        {"time": 1.1, "count": 500, "position": (0.0, 2.8, 0.4), "color": (1.0, 0.85, 0.35)},
    ]},
    "velocity": {"direction": "radial", "speed": {"mean": 3.0, "var": 0.4}},
    "lifetime": {"mean": 1.6, "var": 0.4},
    "size": {"mean": 0.012, "var": 0.003},
    "color": {"var": (0.1, 0.1, 0.1)},
    "glow": {"mean": 12.0, "var": 3.0},
    "glow_over_life": [(0.0, 1.0), (0.6, 0.5), (1.0, 0.0)],
    "shape": "ellipsoid",
    "stretch": 1.5,
    "role": "fire",
    "gravity": (0.0, -2.5, 0.0),
    "drag": 1.2,
}

FLOCK = {
    "substeps": 2,
    "emitter": {"shape": "sphere", "center": (0.0, 2.0, 0.0), "radius": 1.5, "volume": True},
    "emission": {"mean": 0, "var": 0, "initial": 400},
    "velocity": {"direction": "fixed", "axis": (1.0, 0.0, 0.0), "cone": 60, "speed": {"mean": 1.5, "var": 0.3}},
    "lifetime": {"mean": 1.0e6},
    "size": {"mean": 0.03, "var": 0.005},
    "color": {"mean": (0.15, 0.15, 0.18), "var": (0.05, 0.05, 0.05)},
    "shape": "ellipsoid",
    "stretch": 2.0,
    "gravity": (0.0, 0.0, 0.0),
    "flocking": {"cohesion": 0.4, "separation": 3.0, "separation_radius": 0.15, "alignment": 1.5, "radius": 0.5,
                 "max_speed": 2.5, "min_speed": 1.0},
}

BOUNCING_BOX = {
    "substeps": 4,
    "subframe_birth": False,
    "emitter": {"shape": "box", "half_extent": (1.0, 1.0, 1.0)},
    "emission": {"mean": 0, "var": 0, "initial": 500},
    "velocity": {"speed": {"mean": 0.0}, "jitter": (2.0, 2.0, 2.0)},
    "lifetime": {"mean": 1.0e6},
    "size": {"mean": 0.03},
    "color": {"mean": (0.6, 0.5, 0.5), "var": (0.4, 0.5, 0.5)},
    "gravity": (0.0, -1.0, 0.0),
    "collisions": {"boxes": [{"min": (-1.0, -1.0, -1.0), "max": (1.0, 1.0, 1.0), "inside": True,
                              "restitution": 0.9}]},
}

PRESETS = {
    "fire": FIRE,
    "waterfall": WATERFALL,
    "fountain": FOUNTAIN,
    "smoke": SMOKE,
    "snow": SNOW,
    "fireworks": FIREWORKS,
    "flock": FLOCK,
    "bouncing-box": BOUNCING_BOX,
}
