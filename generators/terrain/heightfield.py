"""Heightfield synthesis: diamond-square (Fournier, Fussell & Carpenter 1982; Miller 1986) and
spectral fBm (Voss 1985; Saupe 1988), both refined level by level on dyadic grids.

Level k of either is a (2^k + 1)^2 grid; the finest level L is the (2^L + 1)^2 output.
Offsets are uniform noise scaled to unit variance by default (the heights are sums of
many offsets, hence Gaussian anyway) because numpy draws uniforms ~4x faster than normals.
"""
from __future__ import annotations

from typing import Iterator

import numpy as np

_SQRT12 = np.float32(np.sqrt(12.0))


def _noise(rng: np.random.Generator, shape: tuple[int, ...], scale: float, gaussian: bool) -> np.ndarray:
    """Unit-variance float32 noise times ``scale``."""
    if gaussian:
        out = rng.standard_normal(shape, dtype=np.float32)
        out *= np.float32(scale)
        return out
    out = rng.random(shape, dtype=np.float32)
    out -= np.float32(0.5)
    out *= np.float32(scale) * _SQRT12
    return out


def diamond_square(levels: int, hurst: float, rng: np.random.Generator, periodic: bool = False,
                   gaussian: bool = False) -> np.ndarray:
    """The (2^levels + 1)^2 float32 diamond-square heightfield, computed in place.

    Level k halves the spacing: the square step sets cell centres from 4 corners with offsets
    of standard deviation 2^-(k+1/2)H (distance step/sqrt 2), the diamond step sets edge
    midpoints from their 4 neighbours (3 on a non-periodic border) with 2^-(k+1)H.
    ``periodic`` wraps the diamond step around, so the last row/column equals the first and
    the field tiles seamlessly. The coarse levels only draw their own points, so level k of
    a seed does not depend on ``levels``. Level k is ``h[::2^(L-k), ::2^(L-k)]``.
    """
    n = 1 << levels
    h = np.empty((n + 1, n + 1), dtype=np.float32)
    if periodic:
        h[0, 0] = _noise(rng, (1,), 1.0, gaussian)[0]
        h[0, n] = h[n, 0] = h[n, n] = h[0, 0]
    else:
        h[::n, ::n] = _noise(rng, (2, 2), 1.0, gaussian)
    quarter = np.float32(0.25)
    for k in range(levels):
        step = n >> k
        half = step >> 1
        m = 1 << k
        # square step: centres from the 4 corners of their cell
        centres = h[half::step, half::step]
        np.add(h[0:-1:step, 0:-1:step], h[0:-1:step, step::step], out=centres)
        centres += h[step::step, 0:-1:step]
        centres += h[step::step, step::step]
        centres *= quarter
        centres += _noise(rng, (m, m), 2.0 ** (-(k + 0.5) * hurst), gaussian)
        sigma = 2.0 ** (-(k + 1) * hurst)
        # diamond step, points on horizontal lines (corner rows, centre columns) then vertical lines
        for rows_first in (True, False):
            view = h[0::step, half::step] if rows_first else h[half::step, 0::step].T
            corners_a = h[0::step, 0:-1:step] if rows_first else h[0:-1:step, 0::step].T
            corners_b = h[0::step, step::step] if rows_first else h[step::step, 0::step].T
            c = centres if rows_first else centres.T
            total = corners_a + corners_b
            total[:-1] += c
            total[1:] += c
            if periodic:
                total[0] += c[-1]
                total *= quarter
                total[-1] = total[0]
            else:
                total[1:-1] *= quarter
                total[[0, -1]] *= np.float32(1.0 / 3.0)
            noise = _noise(rng, (m, m), sigma, gaussian)
            total[:-1] += noise
            if periodic:
                total[-1] = total[0]
            else:
                total[-1] += _noise(rng, (m,), sigma, gaussian)
            view[...] = total
    return h


def _ring_blocks(level: int, n: int) -> list[tuple[slice, slice]]:
    """Blocks of the rfft half-plane (rows fy in numpy's order, columns fx >= 0) of a 2^L = n grid
    whose max(|fy|, fx) lies in (b/2, b], b = 2^(level-1): the frequencies level k adds.

    Their shapes depend on the level only, so the same draws land on the same frequencies for
    any grid size (on the finest level the rows +b and -b coincide: the Nyquist row).
    """
    b = 1 << (level - 1)
    a = b // 2
    return [
        (slice(0, b + 1), slice(a + 1, b + 1)),  # fx in (a, b], fy in [0, b]
        (slice(n - b, n), slice(a + 1, b + 1)),  # fx in (a, b], fy in [-b, 0)
        (slice(a + 1, b + 1), slice(0, a + 1)),  # fx in [0, a], fy in (a, b]
        (slice(n - b, n - a), slice(0, a + 1)),  # fx in [0, a], fy in [-b, -a)
    ]


def fbm_spectrum(levels: int, hurst: float, rng: np.random.Generator, gaussian: bool = False) -> np.ndarray:
    """Random rfft2 coefficients (2^L, 2^(L-1)+1) complex64 with power |f|^-(2H+2).

    Coefficients are drawn ring by ring from low to high frequency, so the low
    frequencies of a seed do not depend on the grid size. The mean is zero.
    """
    n = 1 << levels
    spectrum = np.zeros((n, n // 2 + 1), dtype=np.complex64)
    parts = spectrum.view(np.float32).reshape(n, n // 2 + 1, 2)
    half = np.float32(0.5)
    for level in range(1, levels + 1):
        for rows, cols in _ring_blocks(level, n):
            block = parts[rows, cols]
            if gaussian:
                block[...] = rng.standard_normal(block.shape, dtype=np.float32)
            else:
                np.subtract(rng.random(block.shape, dtype=np.float32), half, out=block)
    parts *= _amplitude(n, hurst, np.sqrt(0.5) if gaussian else np.sqrt(0.5) * float(_SQRT12))[..., None]
    return spectrum


def _amplitude(n: int, hurst: float, unit: float) -> np.ndarray:
    """unit·|f|^-(H+1) on the rfft half-plane (n, n/2 + 1), 0 at f = 0; the power is computed on the
    rows fy >= 0 only and mirrored, since |f| does not depend on the sign of fy."""
    half = n // 2
    fx = np.arange(half + 1, dtype=np.float32)
    k2 = fx[:, None] ** 2 + fx[None, :] ** 2  # rows fy = 0..n/2
    k2[0, 0] = 1.0
    upper = np.power(k2, np.float32(-(hurst + 1.0) / 2.0), out=k2)
    upper *= np.float32(unit)
    upper[0, 0] = 0.0
    amplitude = np.empty((n, half + 1), dtype=np.float32)
    amplitude[: half + 1] = upper
    amplitude[half + 1:] = upper[half - 1:0:-1]  # fy = -(n/2 - 1) .. -1
    return amplitude


def fbm_level(spectrum: np.ndarray, level: int) -> np.ndarray:
    """The periodic (2^level + 1)^2 float32 field holding the frequencies of levels 0..level.

    Frequencies with |fy| or fx up to 2^(level-1) are kept (the Nyquist row and
    column included); the last row and column repeat the first (seam-free tile).
    """
    n = spectrum.shape[0]
    m = 1 << level
    if m == 1:
        return np.zeros((2, 2), dtype=np.float32)
    half = m // 2
    sub = np.zeros((m, half + 1), dtype=np.complex64)
    sub[:half] = spectrum[:half, : half + 1]
    sub[half:] = spectrum[n - half:, : half + 1]
    if m < n:
        sub[half] += spectrum[half, : half + 1]  # fold +Nyquist row onto the -Nyquist row
    field = np.fft.irfft2(sub, s=(m, m))
    field *= np.float32(m * m)
    out = np.empty((m + 1, m + 1), dtype=np.float32)
    out[:m, :m] = field
    out[m, :m] = field[0]
    out[:, m] = out[:, 0]
    return out


def fbm(levels: int, hurst: float, rng: np.random.Generator, gaussian: bool = False) -> np.ndarray:
    """The periodic 2^L x 2^L float32 fBm field (without the repeated border), one inverse FFT."""
    field = np.fft.irfft2(fbm_spectrum(levels, hurst, rng, gaussian))
    field *= np.float32(4.0 ** levels)
    return field


def refinement_levels(final: np.ndarray, levels: int) -> Iterator[np.ndarray]:
    """Views of a diamond-square field at levels 0..L (every 2^(L-k)-th sample)."""
    for k in range(levels + 1):
        step = 1 << (levels - k)
        yield final[::step, ::step]
