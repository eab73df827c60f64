"""Particle systems (Reeves 1983): fire, waterfall, fountain, smoke, snow, fireworks, flocks; one stage per frame."""
from __future__ import annotations

from ..registry import GeneratorSpec
from .params import ParticleParams
from .presets import PRESETS
from .simulate import Simulation, stages

GENERATORS = {
    "particles": GeneratorSpec(
        name="particles",
        summary="Particle system (Reeves 1983): emitters, stochastic attributes, forces, collisions, flocking",
        params=ParticleParams,
        stages=stages,
        stage_count=lambda params: params.frames,
        family="particles",
        presets=PRESETS,
        animated=True,
    ),
}

__all__ = ["GENERATORS", "ParticleParams", "PRESETS", "Simulation", "stages"]
