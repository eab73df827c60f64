"""Octave noise heightfields (Musgrave in Ebert et al., *Texturing and Modeling*, ch. 16):
fBm as a sum of gradient-noise octaves, and the ridged multifractal.

Gradient noise (Perlin 2002: quintic fade, random unit gradients on an integer lattice) is
evaluated on a regular grid separably: the x interpolation runs on the lattice rows, the
z interpolation gathers whole rows, so an octave costs a few passes over the grid.
Lattice gradients are hashed from (key, octave, node), so values do not depend on the grid.
"""
from __future__ import annotations

from typing import Iterator

import numpy as np

from . import hashing


def _fade(t: np.ndarray) -> np.ndarray:
    return t * t * t * (t * (t * 6 - 15) + 10)


def _axis(samples: int, frequency: float, offset: float):
    """Lattice cell index (relative to the first), fade weights and offsets inside the cell per sample."""
    u = offset + np.linspace(0.0, frequency, samples)
    cell = np.floor(u)
    t = u - cell
    first = int(cell[0])
    return (cell - first).astype(np.intp), first, _fade(t).astype(np.float32), t.astype(np.float32)


def gradient_noise(samples: int, frequency: float, key: np.uint64, octave: int, offset: tuple[float, float]) -> np.ndarray:
    """(samples, samples) float32 gradient noise over a square spanning ``frequency`` lattice cells,
    shifted by ``offset`` (x, z) cells; values lie in [−√2/2, √2/2]."""
    ix, bx, sx, tx = _axis(samples, frequency, offset[0])
    iz, bz, sz, tz = _axis(samples, frequency, offset[1])
    a = np.arange(bz, bz + iz[-1] + 2, dtype=np.uint64)
    b = np.arange(bx, bx + ix[-1] + 2, dtype=np.uint64)
    angle = (2 * np.pi * hashing.uniform(hashing.combine(key, np.uint64(octave), a[:, None], b[None, :]))).astype(np.float32)
    gx, gz = np.cos(angle), np.sin(angle)
    # along x on every lattice row: PX = Σ_cx w_cx·g_x·(t_x − cx), PZ = Σ_cx w_cx·g_z
    px = gx[:, ix] * ((1 - sx) * tx) + gx[:, ix + 1] * (sx * (tx - 1))
    pz = gz[:, ix] * (1 - sx) + gz[:, ix + 1] * sx
    # along z, gathering rows: n = Σ_cz w_cz·(PX + g_z·(t_z − cz))
    out = np.take(px, iz, axis=0)
    out *= (1 - sz)[:, None]
    row = np.take(pz, iz, axis=0)
    row *= ((1 - sz) * tz)[:, None]
    out += row
    np.take(px, iz + 1, axis=0, out=row)
    row *= sz[:, None]
    out += row
    np.take(pz, iz + 1, axis=0, out=row)
    row *= (sz * (tz - 1))[:, None]
    out += row
    return out


def octave_count(samples: int, frequency: float, lacunarity: float) -> int:
    """Octaves until a lattice cell spans fewer than 2 samples (finer ones would alias)."""
    finest = (samples - 1) / 2
    return max(1, int(np.floor(np.log(finest / frequency) / np.log(lacunarity) + 1e-9)) + 1)


def _octaves(samples: int, frequency: float, lacunarity: float, octaves: int,
             rng: np.random.Generator) -> Iterator[np.ndarray]:
    key = hashing.key_from(rng)
    offsets = rng.random((octaves, 2)) * 1024.0  # decorrelates the lattices of the octaves
    for i in range(octaves):
        yield gradient_noise(samples, frequency * lacunarity**i, key, i, tuple(offsets[i]))


def fbm_octaves(samples: int, hurst: float, lacunarity: float, octaves: int, frequency: float,
                rng: np.random.Generator) -> Iterator[np.ndarray]:
    """Partial sums of Musgrave's fBm Σ_i lacunarity^(−iH)·noise(lacunarity^i·p): one field per octave."""
    total = np.zeros((samples, samples), dtype=np.float32)
    for i, octave in enumerate(_octaves(samples, frequency, lacunarity, octaves, rng)):
        octave *= np.float32(lacunarity ** (-i * hurst))
        total += octave
        yield total.copy()


def ridged_multifractal(samples: int, hurst: float, lacunarity: float, octaves: int, frequency: float,
                        offset: float, gain: float, rng: np.random.Generator) -> Iterator[np.ndarray]:
    """Partial sums of Musgrave's ridged multifractal: signal_i = (offset − |noise_i|)², weighted by
    clamp(gain·signal_(i−1), 0, 1) so detail piles up on the ridges and the valleys stay smooth."""
    total = np.zeros((samples, samples), dtype=np.float32)
    weight = np.ones((samples, samples), dtype=np.float32)
    for i, octave in enumerate(_octaves(samples, frequency, lacunarity, octaves, rng)):
        signal = np.float32(offset) - np.abs(octave, out=octave)
        signal *= signal
        signal *= weight
        np.clip(signal * np.float32(gain), 0.0, 1.0, out=weight)
        signal *= np.float32(lacunarity ** (-i * hurst))
        total += signal
        yield total.copy()
