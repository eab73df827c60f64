"""Published L-systems: ABOP (Prusinkiewicz & Lindenmayer 1990) chapters 1 and 2.

Axiom, rules, angle and derivation count are as printed; where ABOP names
modules with words or subscripts, single letters stand in (noted per preset).
Look settings (widths, leaves, sizes) are ours, chosen to render well.
"""
from __future__ import annotations

from typing import Any

CURVE = {"size": 2.0, "line_width": 0.006, "taper": 0.0}
PLANT_2D = {"width": 0.5, "width_factor": 0.75, "taper": 0.6, "tips": "leaf", "leaf_size": 3.0}


def _koch(axiom: str, rules: dict[str, str], iterations: int, angle: float = 90.0, **extra: Any) -> dict[str, Any]:
    return {"axiom": axiom, "rules": rules, "iterations": iterations, "angle": angle, **CURVE, **extra}


PRESETS: dict[str, dict[str, Any]] = {
    # Figure 1.6: quadratic Koch island, n = 0..3
    "abop-1.6": _koch("F-F-F-F", {"F": "F-F+F+FF-F-F+F"}, 3),
    # Figure 1.7 (a) quadratic Koch island, (b) quadratic snowflake curve
    "abop-1.7a": _koch("F-F-F-F", {"F": "F+FF-FF-F-F+F+FF-F-F+F+FF+FF-F"}, 2),
    "abop-1.7b": _koch("-F", {"F": "F+F-F-F+F"}, 4),
    # Figure 1.8: combination of islands and lakes (f moves without drawing)
    "abop-1.8": _koch("F+F+F+F", {"F": "F+f-FF+F+FF+Ff+FF-f+FF-F-FF-Ff-FFF", "f": "ffffff"}, 2),
    # Figure 1.9 (a)-(f): Koch curves from successive modifications of the successor
    "abop-1.9a": _koch("F-F-F-F", {"F": "FF-F-F-F-F-F+F"}, 4),
    "abop-1.9b": _koch("F-F-F-F", {"F": "FF-F-F-F-FF"}, 4),
    "abop-1.9c": _koch("F-F-F-F", {"F": "FF-F+F-F-FF"}, 3),
    "abop-1.9d": _koch("F-F-F-F", {"F": "FF-F--F-F"}, 4),
    "abop-1.9e": _koch("F-F-F-F", {"F": "F-FF--F-F"}, 5),
    "abop-1.9f": _koch("F-F-F-F", {"F": "F-F+F-F-F"}, 4),
    # Figure 1.10 (a) dragon curve, (b) Sierpinski gasket; edges Fl, Fr written L, R (both draw)
    "abop-1.10a": _koch("L", {"L": "L+R+", "R": "-L-R"}, 10, symbols={"L": "stem", "R": "stem"}),
    "abop-1.10b": _koch("R", {"L": "R+L+R", "R": "L-R-L"}, 6, 60.0, symbols={"L": "stem", "R": "stem"}),
    # Figure 1.24 (a)-(f): bracketed plant-like structures
    "abop-1.24a": {"axiom": "F", "rules": {"F": "F[+F]F[-F]F"}, "iterations": 5, "angle": 25.7, **PLANT_2D},
    "abop-1.24b": {"axiom": "F", "rules": {"F": "F[+F]F[-F][F]"}, "iterations": 5, "angle": 20.0, **PLANT_2D},
    "abop-1.24c": {"axiom": "F", "rules": {"F": "FF-[-F+F+F]+[+F-F-F]"}, "iterations": 4, "angle": 22.5, **PLANT_2D},
    "abop-1.24d": {"axiom": "X", "rules": {"X": "F[+X]F[-X]+X", "F": "FF"}, "iterations": 7, "angle": 20.0, **PLANT_2D},
    "abop-1.24e": {"axiom": "X", "rules": {"X": "F[+X][-X]FX", "F": "FF"}, "iterations": 7, "angle": 25.7, **PLANT_2D},
    "abop-1.24f": {"axiom": "X", "rules": {"X": "F-[[X]+X]+F[+FX]-X", "F": "FF"}, "iterations": 5, "angle": 22.5, **PLANT_2D},
    # Figure 1.25: a three-dimensional bush with polygon leaves
    "abop-1.25": {
        "axiom": "A",
        "rules": {"A": "[&FL!A]/////'[&FL!A]///////'[&FL!A]", "F": "S/////F", "S": "FL",
                  "L": "['''^^{-f+f+f-|-f+f+f}]"},
        "iterations": 7, "angle": 22.5, "width": 0.12, "width_decrement": 0.75, "taper": 0.3,
    },
    # Figure 1.26: a flowering plant; plant, internode, seg, leaf, flower, pedicel, wedge written
    # P, I, S, L, K, D, W; the wedge's petal polygon is written ( ) to give it the flower role
    "abop-1.26": {
        "axiom": "P",
        "rules": {
            "P": "I+[P+K]--//[--L]I[++L]-[PK]++PK",
            "I": "FS[//&&L][//^^L]FS",
            "S": "SFS",
            "L": "['{+f-ff-f+|+f-ff-f}]",
            "K": "[&&&D'/W////W////W////W////W]",
            "D": "FF",
            "W": "['^F][(&&&&-f+f|-f+f)]",
        },
        "symbols": {"(": "flower_polygon_start", ")": "polygon_end"},
        "iterations": 5, "angle": 18.0, "width": 0.15, "width_factor": 0.8, "taper": 0.2,
    },
    # Figure 1.27 / equation 1.10: stochastic branching (angle as in figure 1.24a)
    "abop-1.27": {
        "axiom": "F", "rules": {"F": {"F[+F]F[-F]F": 0.33, "F[+F]F": 0.33, "F[-F]F": 0.34}},
        "iterations": 5, "angle": 25.7, **PLANT_2D,
    },
    # Figure 2.6 (a): a monopodial tree (Honda's model as in ABOP)
    "abop-2.6a": {
        "axiom": "A(1,10)",
        "rules": [
            "A(l,w) : * -> !(w)F(l)[&(a0)B(l*r2,w*wr)]/(d)A(l*r1,w*wr)",
            "B(l,w) : * -> !(w)F(l)[-(a2)$C(l*r2,w*wr)]C(l*r1,w*wr)",
            "C(l,w) : * -> !(w)F(l)[+(a2)$B(l*r2,w*wr)]B(l*r1,w*wr)",
        ],
        "constants": {"r1": 0.9, "r2": 0.6, "a0": 45, "a2": 45, "d": 137.5, "wr": 0.707},
        "iterations": 10, "width_scale": 0.004, "tips": "leaf", "leaf_size": 0.14, "flower_fraction": 0.15,
        "flower_size": 0.07,
    },
    # Figure 2.7 (b): a sympodial tree
    "abop-2.7b": {
        "axiom": "A(1,10)",
        "rules": [
            "A(l,w) : * -> !(w)F(l)[&(a1)B(l*r1,w*wr)]/(180)[&(a2)B(l*r2,w*wr)]",
            "B(l,w) : * -> !(w)F(l)[+(a1)$B(l*r1,w*wr)][-(a2)$B(l*r2,w*wr)]",
        ],
        "constants": {"r1": 0.9, "r2": 0.7, "a1": 10, "a2": 60, "wr": 0.707},
        "iterations": 10, "width_scale": 0.004, "tips": "leaf", "leaf_size": 0.14, "flower_fraction": 0.15,
        "flower_size": 0.07,
    },
    # Figure 2.8 (a): a ternary tree bent by tropism
    "abop-2.8a": {
        "axiom": "!(1)F(200)/(45)A",
        "rules": [
            "A : * -> !(vr)F(50)[&(a)F(50)A]/(d1)[&(a)F(50)A]/(d2)[&(a)F(50)A]",
            "F(l) : * -> F(l*lr)",
            "!(w) : * -> !(w*vr)",
        ],
        "constants": {"d1": 94.74, "d2": 132.63, "a": 18.95, "lr": 1.109, "vr": 1.732},
        "iterations": 6, "susceptibility": 0.22, "tropism": (0.0, -1.0, 0.0), "step": 0.01, "width_scale": 0.01,
        "tips": "leaf", "leaf_size": 0.25,
    },
}
