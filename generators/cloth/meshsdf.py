"""Triangle meshes as cloth or as colliders: reading them (trimesh) and a signed distance grid
for collisions, sampled trilinearly each substep."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ParamError
from .collisions import RigidCollider


def read_mesh(path: Path, key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Vertices, triangles and UVs (if any) of a mesh file; ParamError if trimesh cannot read it."""
    import trimesh

    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise ParamError(key, f"cannot read mesh {path.name}: {exc}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ParamError(key, f"{path.name} holds no triangles")
    uv = getattr(loaded.visual, "uv", None)
    uvs = None if uv is None or len(uv) != len(loaded.vertices) else np.asarray(uv, dtype=np.float64)
    return np.asarray(loaded.vertices, dtype=np.float64), np.asarray(loaded.faces, dtype=np.int64), uvs


def closest_points(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Closest point on triangles (a, b, c) to points p, all (N,3) (Ericson, Real-Time Collision Detection 5.1.5)."""
    def safe(num: np.ndarray, den: np.ndarray) -> np.ndarray:
        return num / np.where(den != 0, den, 1.0)

    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.sum(ab * ap, -1), np.sum(ac * ap, -1)
    bp = p - b
    d3, d4 = np.sum(ab * bp, -1), np.sum(ac * bp, -1)
    cp = p - c
    d5, d6 = np.sum(ab * cp, -1), np.sum(ac * cp, -1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    denom = va + vb + vc
    v = vb / np.where(denom != 0, denom, 1.0)
    w = vc / np.where(denom != 0, denom, 1.0)
    result = a + ab * v[..., None] + ac * w[..., None]
    cases = [
        ((d1 <= 0) & (d2 <= 0), a),
        ((d3 >= 0) & (d4 <= d3), b),
        ((d6 >= 0) & (d5 <= d6), c),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * safe(d1, d1 - d3)[..., None]),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * safe(d2, d2 - d6)[..., None]),
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + (c - b) * safe(d4 - d3, (d4 - d3) + (d5 - d6))[..., None]),
    ]
    for mask, point in reversed(cases):
        result = np.where(mask[..., None], point, result)
    return result


def signed_distance(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray, chunk: int = 2_000_000) -> np.ndarray:
    """Distance from each point to the mesh, negative behind the nearest triangle (brute force, chunked)."""
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    normal = np.cross(b - a, c - a)
    out = np.empty(len(points))
    step = max(1, chunk // max(len(faces), 1))
    for s in range(0, len(points), step):
        p = points[s:s + step, None, :]
        q = closest_points(np.broadcast_to(p, (len(p), len(faces), 3)), a[None], b[None], c[None])
        d2 = np.sum((p - q) ** 2, axis=-1)
        near = np.argmin(d2, axis=1)
        rows = np.arange(len(p))
        side = np.sum((p[:, 0] - q[rows, near]) * normal[near], axis=1)
        out[s:s + step] = np.sqrt(d2[rows, near]) * np.where(side < 0, -1.0, 1.0)
    return out


def mesh_collider(vertices: np.ndarray, faces: np.ndarray, resolution: int, friction: float,
                  thickness: float) -> RigidCollider:
    """A static mesh obstacle: signed distances on a grid around it, interpolated trilinearly."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    pad = 0.1 * float(np.max(hi - lo)) + 2 * thickness
    lo, hi = lo - pad, hi + pad
    h = float(np.max(hi - lo)) / resolution
    shape = np.maximum(np.ceil((hi - lo) / h).astype(np.int64) + 1, 2)
    axes = [lo[k] + h * np.arange(shape[k]) for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    sdf = signed_distance(grid, vertices, faces).reshape(tuple(shape))

    def distance(x: np.ndarray, _: float) -> tuple[np.ndarray, np.ndarray]:
        g = np.clip((x - lo) / h, 0.0, shape - 1 - 1e-9)
        i = g.astype(np.int64)
        f = g - i
        value = np.zeros(len(x))
        grad = np.zeros((len(x), 3))
        for corner in np.ndindex(2, 2, 2):
            o = np.array(corner)
            weight = np.prod(np.where(o, f, 1.0 - f), axis=1)
            s = sdf[i[:, 0] + o[0], i[:, 1] + o[1], i[:, 2] + o[2]]
            value += weight * s
            for k in range(3):
                others = np.prod(np.where(o, f, 1.0 - f)[:, [m for m in range(3) if m != k]], axis=1)
                grad[:, k] += (1.0 if o[k] else -1.0) * others * s / h
        outside = np.linalg.norm(np.maximum(np.maximum(lo - x, x - hi), 0.0), axis=1)
        n = grad / np.maximum(np.linalg.norm(grad, axis=1, keepdims=True), 1e-12)
        return value + outside, n

    return RigidCollider(distance, lambda _: np.zeros(3), friction, thickness)
