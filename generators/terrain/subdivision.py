"""2-D fractal mountains by triangle subdivision: each triangle splits into four at its edge
midpoints, and each midpoint is displaced along y by r = s·r_g·|b − a| (the lecture).

Every vertex carries a 64-bit key; a midpoint's key is hashed from the keys of its edge's
two ends and the level, and its Gaussian r_g from that key. A midpoint shared by two
triangles is therefore created and displaced once (no cracks), and the result does not
depend on the order of the triangles.
"""
from __future__ import annotations

import numpy as np

from . import hashing


def unique_edges(faces: np.ndarray, vertex_count: int) -> tuple[np.ndarray, np.ndarray]:
    """The distinct edges (E, 2) with the smaller id first, and each face's 3 edge indices (F, 3)."""
    pairs = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    lo, hi = pairs.min(axis=1), pairs.max(axis=1)
    codes, inverse = np.unique(lo * vertex_count + hi, return_inverse=True)
    edges = np.stack([codes // vertex_count, codes % vertex_count], axis=1)
    return edges, inverse.reshape(-1, 3)


def subdivide(vertices: np.ndarray, faces: np.ndarray, keys: np.ndarray, level: int, roughness: float,
              hurst: float, reference_length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One level: new vertices at the displaced edge midpoints, each face split into four (winding kept).

    The offset is r = roughness·r_g·L·(|b − a|/L)^H with L = ``reference_length``; H = 1 is the
    lecture's r = s·r_g·|b − a|.
    """
    edges, face_edges = unique_edges(faces, len(vertices))
    a, b = vertices[edges[:, 0]], vertices[edges[:, 1]]
    ka, kb = keys[edges[:, 0]], keys[edges[:, 1]]
    new_keys = hashing.combine(np.minimum(ka, kb), np.maximum(ka, kb), np.uint64(level))
    length = np.linalg.norm(b - a, axis=1)
    midpoints = 0.5 * (a + b)
    midpoints[:, 1] += roughness * reference_length * (length / reference_length) ** hurst * hashing.normal(new_keys)
    m = face_edges.astype(np.int64) + len(vertices)
    v0, v1, v2 = faces[:, 0], faces[:, 1], faces[:, 2]
    m01, m12, m20 = m[:, 0], m[:, 1], m[:, 2]
    new_faces = np.stack(
        [np.stack([v0, m01, m20], 1), np.stack([m01, v1, m12], 1), np.stack([m20, m12, v2], 1), np.stack([m01, m12, m20], 1)],
        axis=1,
    ).reshape(-1, 3)
    return np.concatenate([vertices, midpoints]), new_faces, np.concatenate([keys, new_keys])


def counts_after(vertex_count: int, edge_count: int, face_count: int, levels: int) -> tuple[int, int]:
    """(vertices, faces) after ``levels`` subdivisions: V' = V + E, E' = 2E + 3F, F' = 4F."""
    v, e, f = vertex_count, edge_count, face_count
    for _ in range(levels):
        v, e, f = v + e, 2 * e + 3 * f, 4 * f
    return v, f


def builtin_mesh(name: str, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Initial meshes in the XZ plane (y = 0) centred at the origin, faces wound to face +Y."""
    r = size / 2
    if name == "triangle":
        angles = np.radians([90.0, 210.0, 330.0])
        vertices = np.stack([r * np.cos(angles), np.zeros(3), -r * np.sin(angles)], 1)
        faces = np.array([[0, 1, 2]])
    elif name == "square":
        vertices = np.array([[-r, 0, -r], [r, 0, -r], [-r, 0, r], [r, 0, r]], dtype=np.float64)
        faces = np.array([[0, 2, 1], [1, 2, 3]])
    else:  # hexagon
        angles = np.radians(np.arange(6) * 60.0)
        rim = np.stack([r * np.cos(angles), np.zeros(6), -r * np.sin(angles)], 1)
        vertices = np.concatenate([np.zeros((1, 3)), rim])
        faces = np.stack([np.zeros(6, int), np.arange(6) + 1, (np.arange(6) + 1) % 6 + 1], 1)
    return vertices.astype(np.float64), faces.astype(np.int64)
