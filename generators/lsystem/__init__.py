"""L-system plants and curves: ABOP grammars, a vectorized 3-D turtle, stems, leaves and flowers."""
from __future__ import annotations

from ..registry import GeneratorSpec
from .params import LSystemParams
from .plant import stages
from .presets import PRESETS

GENERATORS: dict[str, GeneratorSpec] = {
    "lsystem": GeneratorSpec(
        name="lsystem",
        summary="Lindenmayer systems (ABOP): deterministic, stochastic, parametric, context-sensitive; "
        "stage k = generation k, drawn by a 3-D turtle with stems, leaves and flowers",
        params=LSystemParams,
        stages=stages,
        stage_count=lambda p: p.iterations + 1,
        family="lsystem",
        presets=PRESETS,
    ),
}
