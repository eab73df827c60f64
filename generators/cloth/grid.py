"""The lecture's rectangular cloth: an m x n particle grid, its triangles, UVs and springs."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STRUCTURAL, SHEAR, BEND = 0, 1, 2
SPRING_KINDS = ("structural", "shear", "bend")


@dataclass(frozen=True)
class Sheet:
    """Rest geometry of a cloth: positions (V,3), faces (F,3), uvs (V,2), particle masses (V,)."""

    positions: np.ndarray
    faces: np.ndarray
    uvs: np.ndarray
    masses: np.ndarray
    rows: int = 0
    cols: int = 0


@dataclass(frozen=True)
class Springs:
    """Spring-dampers: endpoints (S,2), kind (S,) in STRUCTURAL/SHEAR/BEND, rest-area share (S,).

    ``area`` is the piece of cloth a spring stands for, so that a material
    stiffness ``s`` (N/m) becomes the spring constant ``s * area / rest**2``:
    a uniform strain then stores the same energy per area on any grid.
    """

    ends: np.ndarray
    kind: np.ndarray
    area: np.ndarray
    color: np.ndarray | None = None  # groups of springs sharing no particle (grids: 12, known in advance)

    def counts(self) -> dict[str, int]:
        """Number of springs of each kind, keyed by the lecture's names."""
        tally = np.bincount(self.kind, minlength=3)
        return {name: int(tally[k]) for k, name in enumerate(SPRING_KINDS)}


def grid_sheet(rows: int, cols: int, width: float, height: float, density: float,
               center: np.ndarray, horizontal: bool) -> Sheet:
    """A rows x cols grid (row 0 at the top / far edge) of width x height metres.

    Vertical sheets lie in the XY plane facing +Z; horizontal ones in the XZ
    plane facing +Y. Every particle carries the same mass (density * area / count),
    the lecture's model, so each column of a sheet hung by its top row is the same chain.
    """
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    x = (j / (cols - 1) - 0.5) * width
    t = (i / (rows - 1) - 0.5) * height
    zeros = np.zeros_like(x, dtype=np.float64)
    if horizontal:
        pos = np.stack([x, zeros, t], axis=-1)
    else:
        pos = np.stack([x, -t, zeros], axis=-1)
    pos = pos.reshape(-1, 3) + np.asarray(center, dtype=np.float64)
    uvs = np.stack([j / (cols - 1), 1.0 - i / (rows - 1)], axis=-1).reshape(-1, 2)
    masses = np.full(rows * cols, density * width * height / (rows * cols))
    return Sheet(pos, grid_faces(rows, cols), uvs, masses, rows, cols)


def grid_faces(rows: int, cols: int) -> np.ndarray:
    """Two triangles per cell, wound so the normal faces +Z (vertical) or +Y (horizontal)."""
    idx = np.arange(rows * cols).reshape(rows, cols)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[:-1, 1:].ravel(), idx[1:, 1:].ravel()
    return np.concatenate([np.stack([a, b, c], 1), np.stack([c, b, d], 1)]).astype(np.int64)


def grid_springs(rows: int, cols: int, dx: float, dy: float) -> Springs:
    """The lecture's springs: structural [i,j]-[i,j+1], [i,j]-[i+1,j]; shear [i,j]-[i+1,j+1],
    [i+1,j]-[i,j+1]; flexion [i,j]-[i,j+2], [i,j]-[i+2,j]."""
    idx = np.arange(rows * cols).reshape(rows, cols)
    cell = dx * dy
    groups = [
        (idx[:, :-1], idx[:, 1:], STRUCTURAL, cell),
        (idx[:-1, :], idx[1:, :], STRUCTURAL, cell),
        (idx[:-1, :-1], idx[1:, 1:], SHEAR, cell / 2),
        (idx[1:, :-1], idx[:-1, 1:], SHEAR, cell / 2),
        (idx[:, :-2], idx[:, 2:], BEND, cell),
        (idx[:-2, :], idx[2:, :], BEND, cell),
    ]
    ends = np.concatenate([np.stack([a.ravel(), b.ravel()], 1) for a, b, _, _ in groups]).astype(np.int64)
    kind = np.concatenate([np.full(a.size, k, np.int64) for a, _, k, _ in groups])
    area = np.concatenate([np.full(a.size, s) for a, _, _, s in groups])
    row, col = idx // cols, idx % cols
    parity = [col[:, :-1] % 2, row[:-1, :] % 2, row[:-1, :-1] % 2, row[1:, :-1] % 2,
              (col[:, :-2] // 2) % 2, (row[:-2, :] // 2) % 2]
    color = np.concatenate([(2 * g + p).ravel() for g, p in enumerate(parity)]).astype(np.int64)
    return Springs(ends.reshape(-1, 2), kind, area, color)


def mesh_sheet(vertices: np.ndarray, faces: np.ndarray, uvs: np.ndarray | None, density: float) -> Sheet:
    """Any triangle mesh as cloth: each vertex carries a third of its triangles' area times density."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    area = triangle_areas(v, f)
    masses = np.bincount(f.ravel(), weights=np.repeat(area / 3.0, 3), minlength=len(v)) * density
    if uvs is None:
        lo, hi = v.min(axis=0), v.max(axis=0)
        axes = np.argsort(hi - lo)[::-1][:2]
        uvs = (v[:, axes] - lo[axes]) / np.maximum((hi - lo)[axes].max(), 1e-12)
    return Sheet(v, f, np.asarray(uvs, dtype=np.float64), masses)


def mesh_springs(faces: np.ndarray, positions: np.ndarray) -> Springs:
    """Springs of an arbitrary mesh: every edge structural, every pair of opposite
    vertices across an interior edge a flexion spring; each gets a third of its triangles' area."""
    edges, opposite, edge_area = unique_edges(faces, positions)
    interior = opposite[:, 1] >= 0
    bends = opposite[interior]
    ends = np.concatenate([edges, bends])
    kind = np.concatenate([np.full(len(edges), STRUCTURAL), np.full(len(bends), BEND)]).astype(np.int64)
    area = np.concatenate([edge_area, edge_area[interior]])
    return Springs(ends, kind, area)


def unique_edges(faces: np.ndarray, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edges (E,2) of a mesh, the vertex opposite each on its one or two triangles (E,2; -1 if
    boundary), and a third of the area of the adjacent triangles (E,)."""
    f = np.asarray(faces, dtype=np.int64)
    half = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    opp = np.concatenate([f[:, 2], f[:, 0], f[:, 1]])
    face_area = np.tile(triangle_areas(positions, f), 3)
    key = np.sort(half, axis=1)
    edges, inverse = np.unique(key, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    order = np.argsort(inverse, kind="stable")
    first = np.searchsorted(inverse[order], np.arange(len(edges)))
    count = np.bincount(inverse, minlength=len(edges))
    opposite = np.full((len(edges), 2), -1, np.int64)
    opposite[:, 0] = opp[order[first]]
    two = count >= 2
    opposite[two, 1] = opp[order[first[two] + 1]]
    area = np.bincount(inverse, weights=face_area / 3.0, minlength=len(edges))
    return edges, opposite, area


def triangle_areas(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area of every triangle (F,)."""
    p = np.asarray(positions, dtype=np.float64)
    e1, e2 = p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]]
    return 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
