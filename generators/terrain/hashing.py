"""Counter-based randomness: a 64-bit key per sample point, hashed to uniform or normal numbers.

A generator takes one key from the run's numpy Generator, then derives every
offset from the key of the thing it displaces (an edge, a dyadic x position), so
the value of a point does not depend on the order in which points are visited.
"""
from __future__ import annotations

import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


def splitmix64(x: np.ndarray) -> np.ndarray:
    """The splitmix64 finaliser (Steele et al. 2014) applied elementwise to uint64 keys."""
    with np.errstate(over="ignore"):  # wrapping arithmetic is the point
        z = np.asarray(x, dtype=np.uint64) + _GOLDEN
        z = (z ^ (z >> np.uint64(30))) * _MIX1
        z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


def combine(*keys: np.ndarray | int) -> np.ndarray:
    """One key from several (order matters): hash(hash(k0) ^ k1) ..., broadcast over arrays."""
    out = splitmix64(np.asarray(keys[0], dtype=np.uint64))
    for k in keys[1:]:
        out = splitmix64(out ^ np.asarray(k, dtype=np.uint64))
    return out


def uniform(keys: np.ndarray) -> np.ndarray:
    """Uniform float64 in [0, 1) from keys (53 high bits of the hash)."""
    return (splitmix64(keys) >> np.uint64(11)).astype(np.float64) * (1.0 / 2**53)


def normal(keys: np.ndarray) -> np.ndarray:
    """Standard normal float64 from keys (Box-Muller on two hashed uniforms)."""
    h1 = splitmix64(keys)
    h2 = splitmix64(h1 ^ _GOLDEN)
    u1 = ((h1 >> np.uint64(11)).astype(np.float64) + 0.5) * (1.0 / 2**53)
    u2 = (h2 >> np.uint64(11)).astype(np.float64) * (1.0 / 2**53)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


def key_from(rng: np.random.Generator) -> np.uint64:
    """Draw the one key a counter-based generator needs from the run's numpy Generator."""
    return np.uint64(rng.integers(0, 2**63, dtype=np.int64))
