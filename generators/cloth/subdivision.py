"""Loop subdivision of the cloth's render mesh, with the boundary rules (Loop 1987; Hoppe et al.
1994): boundary curves refine as cubic B-splines and the sheet's corners stay where they are
(a pinned corner keeps its pin). UVs are split linearly on the same topology."""
from __future__ import annotations

import numpy as np

from .grid import unique_edges


def loop_subdivide(vertices: np.ndarray, faces: np.ndarray, uvs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One Loop step: (V + E) vertices (old ones first, then one per edge), 4 F faces, UVs."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    count = len(v)
    edges, opposite, _ = unique_edges(f, v)
    a, b = edges[:, 0], edges[:, 1]
    boundary = opposite[:, 1] < 0
    inner_opp = np.where(boundary[:, None], 0, opposite)
    edge_points = np.where(boundary[:, None], 0.5 * (v[a] + v[b]),
                           0.375 * (v[a] + v[b]) + 0.125 * (v[inner_opp[:, 0]] + v[inner_opp[:, 1]]))

    def sums(index_a: np.ndarray, index_b: np.ndarray, values: np.ndarray) -> np.ndarray:
        idx = np.concatenate([index_a, index_b])
        return np.stack([np.bincount(idx, weights=np.concatenate([values[index_b, c], values[index_a, c]]),
                                     minlength=count) for c in range(3)], axis=1)

    valence = np.bincount(np.concatenate([a, b]), minlength=count).astype(np.float64)
    neighbours = sums(a, b, v)
    beta = (0.625 - (0.375 + 0.25 * np.cos(2 * np.pi / np.maximum(valence, 1))) ** 2) / np.maximum(valence, 1)
    moved = (1.0 - valence * beta)[:, None] * v + beta[:, None] * neighbours
    on_boundary = np.bincount(np.concatenate([a[boundary], b[boundary]]), minlength=count) > 0
    boundary_sum = sums(a[boundary], b[boundary], v)
    moved = np.where(on_boundary[:, None], 0.75 * v + 0.125 * boundary_sum, moved)
    corner = on_boundary & (valence <= 3)
    moved[corner] = v[corner]

    edge_id = _edge_lookup(edges, count)
    ab, bc, ca = (count + edge_id(f[:, i], f[:, j]) for i, j in ((0, 1), (1, 2), (2, 0)))
    new_faces = np.concatenate([np.stack([f[:, 0], ab, ca], 1), np.stack([ab, f[:, 1], bc], 1),
                                np.stack([ca, bc, f[:, 2]], 1), np.stack([ab, bc, ca], 1)])
    new_uvs = np.concatenate([uvs, 0.5 * (uvs[a] + uvs[b])])
    return np.concatenate([moved, edge_points]), new_faces, new_uvs


def _edge_lookup(edges: np.ndarray, count: int):
    keys = edges[:, 0] * count + edges[:, 1]  # unique_edges returns sorted (min, max) rows in key order

    def find(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return np.searchsorted(keys, np.minimum(p, q) * count + np.maximum(p, q))

    return find
