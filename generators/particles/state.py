"""The particle state as a structure of arrays: one float32 array per attribute, particles along the last axis.

Vector attributes are (3, N) so each component is a contiguous row (fast in-place
numpy updates); the state is compacted once per frame by dropping the dead.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

F32 = np.float32


@dataclass
class ParticleState:
    """Every live particle's attributes at birth (size, colour, ...) and its evolving position, velocity, age."""

    position: np.ndarray  # (3, N) m
    velocity: np.ndarray  # (3, N) m/s
    age: np.ndarray  # (N,) s
    lifetime: np.ndarray  # (N,) s
    size: np.ndarray  # (N,) radius at birth, m
    color: np.ndarray  # (3, N) RGB at birth
    opacity: np.ndarray  # (N,) at birth
    glow: np.ndarray  # (N,) emission strength at birth
    mass: np.ndarray  # (N,)
    damping: np.ndarray  # (N,) velocity relaxation factor per substep, exp(-drag·dt/mass)
    drive: np.ndarray  # (N,) what an acceleration adds to velocity per substep under drag, (1 - damping)·mass/drag
    start: np.ndarray  # (3, N) position at the start of the current frame (for streaks)

    @classmethod
    def empty(cls) -> "ParticleState":
        """No particles."""
        return cls(**{f.name: np.zeros((3, 0) if f.name in VECTORS else 0, F32) for f in fields(cls)})

    @property
    def count(self) -> int:
        return int(self.age.shape[0])

    def keep(self, alive: np.ndarray) -> "ParticleState":
        """The state without the particles where ``alive`` is False (compaction on death)."""
        return ParticleState(**{f.name: np.ascontiguousarray(getattr(self, f.name)[..., alive]) for f in fields(self)})

    def extend(self, other: "ParticleState") -> "ParticleState":
        """This state followed by the newborn particles of ``other``."""
        return ParticleState(**{f.name: np.concatenate([getattr(self, f.name), getattr(other, f.name)], axis=-1)
                                for f in fields(self)})


VECTORS = frozenset({"position", "velocity", "color", "start"})
