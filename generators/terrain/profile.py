"""1-D fractal mountains by midpoint displacement, as the lecture writes them, and their silhouette meshes.

Round s inserts x_new = (x_i + x_{i+1})/2, y_new = (y_i + y_{i+1})/2 + offset. The offset of a
new point is a function of the point itself (``Random(x_new)`` in the lecture): it is hashed
from the dyadic position of x_new, so a profile does not depend on the order of evaluation
and its first rounds do not depend on how many rounds follow.
"""
from __future__ import annotations

from typing import Literal

import numpy as np

from ..geometry import Curves, FLOAT, Mesh
from . import hashing

Distribution = Literal["uniform", "symmetric", "gaussian"]


def random_at(key: np.uint64, level: int, index: np.ndarray, distribution: Distribution) -> np.ndarray:
    """Random(x_new) for the points index*2^-level (index odd): uniform [0,1), uniform [-1,1) or N(0,1)."""
    keys = hashing.combine(key, np.uint64(level), index.astype(np.uint64))
    if distribution == "gaussian":
        return hashing.normal(keys)
    u = hashing.uniform(keys)
    return u if distribution == "uniform" else 2.0 * u - 1.0


def refine(y: np.ndarray, level: int, offsets: np.ndarray) -> np.ndarray:
    """Interleave the midpoints (y_i + y_{i+1})/2 + offsets between the points of y."""
    out = np.empty(2 * len(y) - 1, dtype=np.float64)
    out[0::2] = y
    out[1::2] = 0.5 * (y[:-1] + y[1:]) + offsets
    return out


def silhouette(x: np.ndarray, y: np.ndarray, base: float, depth: float) -> Mesh:
    """The region between the profile and y = base: a flat polygon facing +Z (depth 0) or a wall
    extruded from z = -depth/2 to +depth/2 with a smooth ridge on top."""
    n = len(x)
    ground = min(base, float(y.min()))
    z = depth / 2
    front = np.concatenate([np.stack([x, y, np.full(n, z)], 1), np.stack([x, np.full(n, ground), np.full(n, z)], 1)])
    i = np.arange(n - 1, dtype=np.int32)
    top, bottom = i, i + n
    quads = np.stack([np.stack([bottom, bottom + 1, top + 1], 1), np.stack([bottom, top + 1, top], 1)], 1).reshape(-1, 3)
    normals = np.tile(np.array([[0.0, 0.0, 1.0]], FLOAT), (2 * n, 1))
    if depth <= 0:
        return Mesh(front, quads, normals)
    back = front * np.array([1.0, 1.0, -1.0])
    slope = np.gradient(y, x)
    ridge_normal = np.stack([-slope, np.ones(n), np.zeros(n)], 1)
    ridge_normal /= np.linalg.norm(ridge_normal, axis=1, keepdims=True)
    ridge = np.concatenate([front[:n], back[:n]])
    strip = np.stack([np.stack([i, i + 1, i + n + 1], 1), np.stack([i, i + n + 1, i + n], 1)], 1).reshape(-1, 3)
    vertices = np.concatenate([front, back, ridge])
    faces = np.concatenate([quads, quads[:, ::-1] + 2 * n, strip + 4 * n])
    all_normals = np.concatenate([normals, -normals, ridge_normal, ridge_normal])
    return Mesh(vertices, faces, all_normals)


def ridge_line(x: np.ndarray, y: np.ndarray, z: float, radius: float) -> Curves:
    """The profile as a polyline of the given radius (the lecture's drawn line)."""
    return Curves.from_polylines([np.stack([x, y, np.full(len(x), z)], 1)], radius)
