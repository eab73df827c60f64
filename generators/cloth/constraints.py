"""Spring-length corrections after a step: Provot's strain limiting, plastic creep, tearing,
and the connected components a torn cloth falls into."""
from __future__ import annotations

import numpy as np


def strain(x: np.ndarray, ends: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Engineering strain (L - L0) / L0 of every spring."""
    d = np.take(x, ends[:, 1], axis=0) - np.take(x, ends[:, 0], axis=0)
    return np.sqrt(np.einsum("ij,ij->i", d, d)) / rest - 1.0


def limit_strain(x: np.ndarray, inv_mass: np.ndarray, ends: np.ndarray, rest: np.ndarray, alive: np.ndarray,
                 groups: list[np.ndarray], limit: float, iterations: int) -> None:
    """Provot 1995: move the ends of springs stretched beyond (1 + limit) L0 back to that length.

    Gauss-Seidel over groups of springs that share no particle (see ``color_springs``), so
    every correction inside a group is exact and independent; the split follows inverse mass.
    """
    for _ in range(iterations):
        moved = False
        for g in groups:
            a, b = ends[g, 0], ends[g, 1]
            d = x[b] - x[a]
            length = np.linalg.norm(d, axis=1)
            target = (1.0 + limit) * rest[g]
            w = inv_mass[a] + inv_mass[b]
            over = (length > target) & (w > 0) & alive[g]
            if not np.any(over):
                continue
            moved = True
            a, b, d, w = a[over], b[over], d[over], w[over]
            step = ((length[over] - target[over]) / (length[over] * w))[:, None] * d
            x[a] += inv_mass[a][:, None] * step
            x[b] -= inv_mass[b][:, None] * step
        if not moved:
            return


def creep(x: np.ndarray, ends: np.ndarray, rest: np.ndarray, yield_strain: float, rate: float, dt: float) -> None:
    """Plasticity: rest lengths of springs strained beyond the yield creep towards the yield
    surface L / (1 + yield) at ``rate`` per second, so the cloth keeps part of its stretch."""
    plastic = (strain(x, ends, rest) + 1.0) * rest / (1.0 + yield_strain)
    over = plastic > rest
    rest[over] += np.minimum(rate * dt, 1.0) * (plastic[over] - rest[over])


def components(vertex_count: int, ends: np.ndarray) -> np.ndarray:
    """Label of the connected component of every vertex (smallest vertex index in it).

    Min-label propagation along edges, with pointer jumping so it takes about log(diameter) rounds.
    """
    label = np.arange(vertex_count)
    if len(ends) == 0:
        return label
    a, b = ends[:, 0], ends[:, 1]
    while True:
        low = np.minimum(label[a], label[b])
        new = label.copy()
        np.minimum.at(new, a, low)
        np.minimum.at(new, b, low)
        new = new[new]
        if np.array_equal(new, label):
            return label
        label = new


def alive_faces(faces: np.ndarray, ends: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """Faces all of whose edges are still joined by an intact spring (the rest tore off)."""
    broken = ends[~alive]
    if len(broken) == 0:
        return np.ones(len(faces), dtype=bool)
    cut = np.unique(_edge_key(broken[:, 0], broken[:, 1]))
    keep = np.ones(len(faces), dtype=bool)
    for u, w in ((0, 1), (1, 2), (2, 0)):
        keep &= ~np.isin(_edge_key(faces[:, u], faces[:, w]), cut)
    return keep


def edges_in_faces(ends: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Mask of the springs that are an edge of one of the faces."""
    keys = np.concatenate([_edge_key(faces[:, u], faces[:, w]) for u, w in ((0, 1), (1, 2), (2, 0))])
    return np.isin(_edge_key(ends[:, 0], ends[:, 1]), keys)


def _edge_key(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.minimum(p, q) * (1 << 32) + np.maximum(p, q)
