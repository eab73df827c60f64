"""Self-collision of cloth particles: close pairs through a spatial hash (sort + binary search),
and a separation constraint along each pair's direction at the start of the substep, so a
pair that would cross within one substep is stopped instead of tunnelling."""
from __future__ import annotations

import itertools

import numpy as np

_OFFSETS = np.array(list(itertools.product((-1, 0, 1), repeat=3)), dtype=np.int64)


def close_pairs(x: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs i < j closer than radius, found in the 27 neighbouring cells of a uniform grid."""
    cell = np.floor((x - x.min(axis=0)) / radius).astype(np.int64)
    dims = cell.max(axis=0) + 3
    cell += 1
    key = cell[:, 0] + dims[0] * (cell[:, 1] + dims[1] * cell[:, 2])
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    firsts, seconds = [], []
    for off in _OFFSETS:
        nkey = key + off[0] + dims[0] * (off[1] + dims[1] * off[2])
        lo = np.searchsorted(sorted_key, nkey, "left")
        hi = np.searchsorted(sorted_key, nkey, "right")
        count = hi - lo
        owner = np.repeat(np.arange(len(x)), count)
        start = np.repeat(lo - np.cumsum(count) + count, count)
        other = order[start + np.arange(count.sum())]
        keep = owner < other
        firsts.append(owner[keep])
        seconds.append(other[keep])
    i, j = np.concatenate(firsts), np.concatenate(seconds)
    close = np.sum((x[i] - x[j]) ** 2, axis=1) < radius * radius
    return i[close], j[close]


class SelfCollision:
    """Particles keep ``thickness`` apart unless they are neighbours in the rest cloth."""

    def __init__(self, rest: np.ndarray, thickness: float) -> None:
        self.rest = rest
        self.thickness = thickness

    def candidates(self, x: np.ndarray, max_move: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pairs that may touch during the coming substep, with their current unit directions."""
        i, j = close_pairs(x, self.thickness + 2.0 * max_move)
        far_at_rest = np.sum((self.rest[i] - self.rest[j]) ** 2, axis=1) > (2.0 * self.thickness) ** 2
        i, j = i[far_at_rest], j[far_at_rest]
        d = x[i] - x[j]
        return i, j, d / np.maximum(np.linalg.norm(d, axis=1), 1e-12)[:, None]

    def separate(self, x: np.ndarray, v: np.ndarray, inv_mass: np.ndarray,
                 pairs: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """Push pairs apart to ``thickness`` along their start directions; cancel approach speed."""
        i, j, n = pairs
        if len(i) == 0:
            return
        gap = np.sum((x[i] - x[j]) * n, axis=1)
        w = inv_mass[i] + inv_mass[j]
        hit = (gap < self.thickness) & (w > 0)
        if not np.any(hit):
            return
        i, j, n, gap, w = i[hit], j[hit], n[hit], gap[hit], w[hit]
        push = ((self.thickness - gap) / w)[:, None] * n
        closing = np.minimum(np.sum((v[i] - v[j]) * n, axis=1), 0.0)
        kick = (closing / w)[:, None] * n
        index = np.concatenate([i, j])
        count = len(x)
        hits = np.maximum(np.bincount(index, minlength=count), 1).astype(np.float64)[:, None]
        for target, delta in ((x, push), (v, -kick)):
            moves = np.concatenate([delta * inv_mass[i][:, None], -delta * inv_mass[j][:, None]])
            target += np.stack([np.bincount(index, weights=moves[:, c], minlength=count) for c in range(3)], axis=1) / hits
