"""Time stepping: the lecture's semi-implicit Euler with substeps from the stability bound,
and XPBD (Macklin et al. 2016), unconditionally stable for stiff springs."""
from __future__ import annotations

import numpy as np

from .elements import bending_stiffness_per_vertex, membrane_stiffness_per_vertex


def stable_dt(model) -> float:
    """Largest explicit step: min over free particles of sqrt(m / sum k) and m / sum k_d.

    Both follow from Gershgorin's bound on the spring and damping matrices
    (|lambda| <= 2 sum k / m) and the stability of v += a dt; r += v dt (dt * omega < 2).
    """
    count = len(model.inv_mass)
    a, b = model.springs.ends[:, 0], model.springs.ends[:, 1]
    k_sum = np.bincount(a, model.k, count) + np.bincount(b, model.k, count)
    kd_sum = np.bincount(a, model.kd, count) + np.bincount(b, model.kd, count)
    if model.membrane is not None:
        k_sum = k_sum + membrane_stiffness_per_vertex(model.membrane, count)
    if model.bending is not None:
        k_sum = k_sum + bending_stiffness_per_vertex(model.bending, count)
    free = model.inv_mass > 0
    if not np.any(free):
        return np.inf
    mass = 1.0 / model.inv_mass[free]
    with np.errstate(divide="ignore"):
        bound = np.minimum(np.sqrt(mass / k_sum[free]), mass / kd_sum[free])
    return float(np.min(bound))


def color_springs(ends: np.ndarray, vertex_count: int) -> list[np.ndarray]:
    """Split springs into groups that share no particle, so each group updates in parallel.

    Each round keeps the springs whose fixed scrambled priority is the lowest of the remaining
    springs at both ends (a matching, as in Luby's algorithm but deterministic); the number of
    rounds stays near the maximum degree.
    """
    priority = (np.arange(len(ends), dtype=np.int64) * 2654435761) % (1 << 32)  # a fixed scrambled order
    remaining = np.arange(len(ends))
    groups = []
    while len(remaining):
        a, b = ends[remaining, 0], ends[remaining, 1]
        rank = priority[remaining]
        lowest = np.full(vertex_count, np.iinfo(np.int64).max)
        np.minimum.at(lowest, a, rank)
        np.minimum.at(lowest, b, rank)
        chosen = (lowest[a] == rank) & (lowest[b] == rank)
        groups.append(np.sort(remaining[chosen]))
        remaining = remaining[~chosen]
    return groups


def xpbd_project(p: np.ndarray, x: np.ndarray, inv_mass: np.ndarray, ends: np.ndarray, rest: np.ndarray,
                 k: np.ndarray, kd: np.ndarray, groups: list[np.ndarray], lam: np.ndarray, dt: float) -> None:
    """One Gauss-Seidel pass over all distance constraints with compliance 1/k and damping kd
    (XPBD eq. 26: d_lambda = (-C - a~ lambda - gamma dC.(p - x)) / ((1 + gamma) w + a~))."""
    for g in groups:
        a, b = ends[g, 0], ends[g, 1]
        d = p[a] - p[b]
        length = np.linalg.norm(d, axis=1)
        n = d / np.maximum(length, 1e-12)[:, None]
        wa, wb = inv_mass[a], inv_mass[b]
        alpha = 1.0 / (k[g] * dt * dt)
        gamma = kd[g] / (k[g] * dt)
        moved = np.sum(n * ((p[a] - x[a]) - (p[b] - x[b])), axis=1)
        denom = (1.0 + gamma) * (wa + wb) + alpha
        dl = (-(length - rest[g]) - alpha * lam[g] - gamma * moved) / np.where(denom > 0, denom, 1.0)
        dl = np.where(wa + wb > 0, dl, 0.0)
        lam[g] += dl
        p[a] += (wa * dl)[:, None] * n
        p[b] -= (wb * dl)[:, None] * n
