"""Particle attributes: Reeves' mean + Rand()·var at birth, a rate of change over age, and keyframes over life."""
from __future__ import annotations

import numpy as np

from .params import ColorRange, Range
from .state import F32


def spread(attribute: Range, n: int, rng: np.random.Generator, low: float | None = None) -> np.ndarray:
    """n initial values mean + Rand()·var (Rand uniform in [-1, 1]), clamped below at ``low``."""
    values = attribute.mean + rng.uniform(-1.0, 1.0, n) * attribute.var
    return (values if low is None else np.maximum(values, low)).astype(F32)


def spread_color(color: ColorRange, n: int, rng: np.random.Generator, mean: np.ndarray | None = None) -> np.ndarray:
    """(3, n) initial colours: one Rand per particle scales every channel's var (keeps hues coherent)."""
    centre = np.asarray(color.mean if mean is None else mean, dtype=np.float64)[:, None]
    values = centre + rng.uniform(-1.0, 1.0, n)[None, :] * np.asarray(color.var)[:, None]
    return np.clip(values, 0.0, 1.0).astype(F32)


def over_life(keyframes: list, fraction: np.ndarray) -> np.ndarray:
    """Piecewise-linear keyframes (age fraction, value) evaluated at each particle's age fraction."""
    t = np.array([k[0] for k in keyframes])
    values = np.array([k[1] for k in keyframes], dtype=np.float64)
    if values.ndim == 1:
        return np.interp(fraction, t, values).astype(F32)
    return np.stack([np.interp(fraction, t, values[:, c]) for c in range(values.shape[1])]).astype(F32)


def current(initial: np.ndarray, rate: float | np.ndarray, age: np.ndarray, keyframes: list, fraction: np.ndarray,
            low: float = 0.0, high: float | None = None) -> np.ndarray:
    """An attribute now: initial + rate·age, times the keyframe factor, clamped to [low, high]."""
    rate = np.asarray(rate, dtype=F32)
    value = initial + (rate[:, None] if rate.ndim else rate) * age
    if keyframes:
        value = value * over_life(keyframes, fraction)
    return np.clip(value, low, high).astype(F32)
