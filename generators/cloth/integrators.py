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


class XpbdSolver:
    """Gauss-Seidel over groups of distance constraints that share no particle, with
    compliance 1/k and damping kd (XPBD, Macklin et al. 2016, eq. 26:
    d_lambda = (-C - a~ lambda - gamma dC.(p - x)) / ((1 + gamma) w + a~)).

    Everything that does not change within a substep (ends, weights, compliances) is gathered
    once per group; a pass is then a handful of whole-array operations per group.
    """

    def __init__(self, ends: np.ndarray, inv_mass: np.ndarray, k: np.ndarray, kd: np.ndarray,
                 groups: list[np.ndarray], dt: float) -> None:
        stiff = k > 0
        k_safe = np.where(stiff, k, 1.0)
        self.groups = []
        for g in groups:
            a, b = np.ascontiguousarray(ends[g, 0]), np.ascontiguousarray(ends[g, 1])
            wa, wb = inv_mass[a], inv_mass[b]
            alpha = 1.0 / (k_safe[g] * dt * dt)
            gamma = kd[g] / (k_safe[g] * dt)
            denom = (1.0 + gamma) * (wa + wb) + alpha
            inv_denom = np.where(stiff[g] & (wa + wb > 0), 1.0 / denom, 0.0)
            flat = (3 * np.concatenate([a, b])[:, None] + np.arange(3)).ravel()
            self.groups.append((g, a, b, wa[:, None], wb[:, None], alpha, gamma, inv_denom, flat))

    def project(self, p: np.ndarray, x: np.ndarray, rest: np.ndarray, alive: np.ndarray, iterations: int) -> None:
        """Move predicted positions p (V,3, C-contiguous) towards the constraints, in place;
        x are the positions at the start of the substep; dead springs (``alive`` False) are skipped."""
        flat_p = p.reshape(-1)
        state = []
        for g, a, b, _, _, _, _, inv_denom, _ in self.groups:
            start = np.take(x, a, axis=0) - np.take(x, b, axis=0)
            state.append((rest[g], inv_denom * alive[g], start, np.zeros(len(g))))
        for _ in range(iterations):
            for (_, a, b, wa, wb, alpha, gamma, _, flat), (rest_g, inv_denom, start, lam) in zip(self.groups, state):
                pa, pb = np.take(p, a, axis=0), np.take(p, b, axis=0)
                d = pa - pb
                length = np.sqrt(np.einsum("ij,ij->i", d, d))
                inv_length = 1.0 / np.maximum(length, 1e-12)
                moved = np.einsum("ij,ij->i", d, d - start) * inv_length
                dl = (rest_g - length - alpha * lam - gamma * moved) * inv_denom
                lam += dl
                step = (dl * inv_length)[:, None] * d
                flat_p[flat] = np.concatenate([pa + wa * step, pb - wb * step]).ravel()
