"""Fractal terrain: 1-D midpoint mountains, triangle-subdivision mountains, diamond-square and
spectral fBm heightfields with optional erosion, as smooth vertex-coloured meshes (+Y up).

Surfaces carry role "surface" with per-vertex colours (render them with the material
``{type: vertex_color}``); a water plane has role "water"; 1-D ridge lines role "ridge".
"""
from __future__ import annotations

from ..registry import GeneratorSpec
from .params import DiamondSquareParams, FbmParams, Midpoint1DParams, MidpointParams, TrianglesParams
from .stages import (diamond_square_stages, fbm_stage_count, fbm_stages, heightfield_stage_count, midpoint_1d_stages,
                     midpoint_stages, triangles_stages)

GENERATORS: dict[str, GeneratorSpec] = {
    "midpoint_1d": GeneratorSpec(
        name="midpoint_1d",
        summary="1-D fractal mountain (lecture): midpoints raised by P(s)·Δx·Random(x_new), P(s) = 2^-s",
        params=Midpoint1DParams,
        stages=midpoint_1d_stages,
        stage_count=lambda p: p.iterations + 1,
        family="terrain",
        presets={"symmetric": {"random": "symmetric", "decay": 0.6, "iterations": 8}},
    ),
    "midpoint": GeneratorSpec(
        name="midpoint",
        summary="1-D random midpoint displacement with Gaussian offsets r = s·r_g·|b − a|",
        params=MidpointParams,
        stages=midpoint_stages,
        stage_count=lambda p: p.iterations + 1,
        family="terrain",
        presets={"brownian": {"hurst": 0.5, "iterations": 10}, "range": {"hurst": 0.8, "roughness": 0.2, "iterations": 9}},
        dimension=lambda p: 2.0 - p.hurst,
    ),
    "triangles": GeneratorSpec(
        name="triangles",
        summary="2-D fractal mountain: triangles split into four, shared midpoints displaced once along y",
        params=TrianglesParams,
        stages=triangles_stages,
        stage_count=lambda p: p.iterations + 1,
        family="terrain",
        presets={"island": {"initial": "hexagon", "sea_level": 0.35, "iterations": 7}},
        dimension=lambda p: 3.0 - p.hurst,
    ),
    "diamond_square": GeneratorSpec(
        name="diamond_square",
        summary="diamond-square heightfield on a (2^n + 1)^2 grid, optionally tileable",
        params=DiamondSquareParams,
        stages=diamond_square_stages,
        stage_count=heightfield_stage_count,
        family="terrain",
        presets={"tile": {"periodic": True}, "lakes": {"sea_level": 0.3}},
        dimension=lambda p: 3.0 - p.hurst,
    ),
    "fbm": GeneratorSpec(
        name="fbm",
        summary="fBm heightfield (power ∝ f^-(2H+2)): spectral synthesis, gradient-noise octaves or ridged multifractal",
        params=FbmParams,
        stages=fbm_stages,
        stage_count=fbm_stage_count,
        family="terrain",
        presets={
            "alps": {"method": "ridged", "hurst": 1.0, "height": 3.0},
            "archipelago": {"hurst": 0.75, "sea_level": 0.5},
            "eroded": {"grid": 257, "hurst": 1.0, "height": 1.5,
                       "erosion": {"type": "droplets", "iterations": 4, "droplets": 60000, "lifetime": 60,
                                   "evaporation": 0.05, "inertia": 0.2}},
        },
        dimension=lambda p: 3.0 - p.hurst,
    ),
}
