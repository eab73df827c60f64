"""Triangle-element cloth: an orthotropic St. Venant-Kirchhoff membrane and quadratic bending.

Membrane: per triangle the deformation gradient F = Ds Dm^-1 (3x2), Green strain
E = (F^T F - I) / 2 in the warp/weft frame, energy per area
1/2 k_u E_uu^2 + 1/2 k_v E_vv^2 + 1/2 k_s (2 E_uv)^2 (Volino et al. 2009, no Poisson coupling).
Bending: the isometric quadratic model of Bergou et al. 2006 (cotangent stencils per
interior edge, flat rest state), scaled so a bend of radius R stores B / (2 R^2) per area.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grid import triangle_areas, unique_edges


@dataclass(frozen=True)
class Membrane:
    """Rest data of every triangle: faces (F,3), inverse rest shape Dm^-1 (F,2,2), rest area (F,),
    stiffness k_u, k_v, k_s (N/m)."""

    faces: np.ndarray
    dm_inv: np.ndarray
    area: np.ndarray
    k_warp: float
    k_weft: float
    k_shear: float


@dataclass(frozen=True)
class Bending:
    """Stencils of interior edges: vertices (E,4) = edge ends, then opposite vertices;
    weights (E,4) and scale B / (A0 + A1) (E,)."""

    stencil: np.ndarray
    weights: np.ndarray
    scale: np.ndarray


def warp_directions(positions: np.ndarray, faces: np.ndarray, uvs: np.ndarray) -> np.ndarray:
    """Unit 3-D direction of increasing u on each rest triangle (the warp); the first edge if the UVs are degenerate."""
    p = positions
    e1, e2 = p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]]
    du1, du2 = uvs[faces[:, 1], 0] - uvs[faces[:, 0], 0], uvs[faces[:, 2], 0] - uvs[faces[:, 0], 0]
    dv1, dv2 = uvs[faces[:, 1], 1] - uvs[faces[:, 0], 1], uvs[faces[:, 2], 1] - uvs[faces[:, 0], 1]
    det = du1 * dv2 - du2 * dv1
    tangent = (e1 * dv2[:, None] - e2 * dv1[:, None]) / np.where(np.abs(det) > 1e-20, det, 1.0)[:, None]
    normal = np.cross(e1, e2)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-30)
    tangent -= np.sum(tangent * normal, axis=1, keepdims=True) * normal
    length = np.linalg.norm(tangent, axis=1, keepdims=True)
    fallback = e1 / np.maximum(np.linalg.norm(e1, axis=1, keepdims=True), 1e-30)
    return np.where((length > 1e-12) & (np.abs(det) > 1e-20)[:, None], tangent / np.maximum(length, 1e-30), fallback)


def build_membrane(positions: np.ndarray, faces: np.ndarray, uvs: np.ndarray,
                   k_warp: float, k_weft: float, k_shear: float) -> Membrane:
    """Rest shapes of every triangle in its warp/weft frame."""
    p = np.asarray(positions, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    e1, e2 = p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]
    t = warp_directions(p, f, uvs)
    n = np.cross(e1, e2)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    b = np.cross(n, t)
    dm = np.stack([np.stack([np.sum(e1 * t, 1), np.sum(e2 * t, 1)], 1),
                   np.stack([np.sum(e1 * b, 1), np.sum(e2 * b, 1)], 1)], 1)
    return Membrane(f, np.linalg.inv(dm), triangle_areas(p, f), k_warp, k_weft, k_shear)


def subset(m: Membrane, keep: np.ndarray) -> Membrane:
    """The membrane of the kept triangles only (after tearing)."""
    return Membrane(m.faces[keep], m.dm_inv[keep], m.area[keep], m.k_warp, m.k_weft, m.k_shear)


def green_strain(x: np.ndarray, m: Membrane) -> tuple[np.ndarray, np.ndarray]:
    """Deformation gradients (F,3,2) and Green strains (F,2,2) at positions x."""
    f = m.faces
    ds = np.stack([x[f[:, 1]] - x[f[:, 0]], x[f[:, 2]] - x[f[:, 0]]], axis=2)
    grad = ds @ m.dm_inv
    strain = 0.5 * (np.transpose(grad, (0, 2, 1)) @ grad - np.eye(2))
    return grad, strain


def membrane_forces(x: np.ndarray, m: Membrane) -> np.ndarray:
    """Elastic forces (V,3) of every triangle, -dW/dx, summed per vertex."""
    grad, e = green_strain(x, m)
    stress = np.empty_like(e)
    stress[:, 0, 0] = m.k_warp * e[:, 0, 0]
    stress[:, 1, 1] = m.k_weft * e[:, 1, 1]
    stress[:, 0, 1] = stress[:, 1, 0] = 2.0 * m.k_shear * e[:, 0, 1]
    h = -m.area[:, None, None] * (grad @ stress @ np.transpose(m.dm_inv, (0, 2, 1)))
    corner = np.stack([-h[:, :, 0] - h[:, :, 1], h[:, :, 0], h[:, :, 1]], axis=1)
    return scatter_corners(m.faces, corner, len(x))


def membrane_energy(x: np.ndarray, m: Membrane) -> float:
    """Stored membrane energy (J)."""
    _, e = green_strain(x, m)
    w = 0.5 * m.k_warp * e[:, 0, 0] ** 2 + 0.5 * m.k_weft * e[:, 1, 1] ** 2 + 2.0 * m.k_shear * e[:, 0, 1] ** 2
    return float(np.sum(w * m.area))


def principal_strain(x: np.ndarray, m: Membrane) -> np.ndarray:
    """Largest principal stretch minus one per triangle (engineering strain)."""
    grad, _ = green_strain(x, m)
    c = np.transpose(grad, (0, 2, 1)) @ grad
    return np.sqrt(np.maximum(np.linalg.eigvalsh(c)[:, 1], 0.0)) - 1.0


def membrane_stiffness_per_vertex(m: Membrane, vertex_count: int) -> np.ndarray:
    """An upper estimate of each vertex's summed stiffness (N/m), for the explicit stability bound."""
    grads = np.concatenate([-m.dm_inv.sum(axis=1, keepdims=True), m.dm_inv], axis=1)  # (F,3,2) shape-function gradients
    k_t = 2.0 * max(m.k_warp, m.k_weft, m.k_shear) * m.area * np.sum(grads ** 2, axis=(1, 2))
    return np.bincount(m.faces.ravel(), weights=np.repeat(k_t, 3), minlength=vertex_count)


def _cot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=1) / np.maximum(np.linalg.norm(np.cross(a, b), axis=1), 1e-30)


def build_bending(positions: np.ndarray, faces: np.ndarray, stiffness: float) -> Bending:
    """Cotangent stencils of every interior edge at rest (Bergou et al. 2006, eq. 9)."""
    p = np.asarray(positions, dtype=np.float64)
    edges, opposite, _ = unique_edges(faces, p)
    inner = opposite[:, 1] >= 0
    st = np.concatenate([edges[inner], opposite[inner]], axis=1)
    x0, x1, x2, x3 = (p[st[:, k]] for k in range(4))
    a0, a1 = _cot(x1 - x0, x2 - x0), _cot(x0 - x1, x2 - x1)
    b0, b1 = _cot(x1 - x0, x3 - x0), _cot(x0 - x1, x3 - x1)
    weights = np.stack([a1 + b1, a0 + b0, -(a0 + a1), -(b0 + b1)], axis=1)
    areas = 0.5 * (np.linalg.norm(np.cross(x1 - x0, x2 - x0), axis=1) + np.linalg.norm(np.cross(x1 - x0, x3 - x0), axis=1))
    return Bending(st, weights, stiffness / np.maximum(areas, 1e-30))


def _bend_vectors(x: np.ndarray, b: Bending) -> np.ndarray:
    return np.einsum("ek,ekc->ec", b.weights, x[b.stencil])


def bending_forces(x: np.ndarray, b: Bending) -> np.ndarray:
    """Bending forces (V,3): -dE/dx of E = sum_e B/(A0+A1) |sum_j K_j x_j|^2 / 2."""
    s = _bend_vectors(x, b) * b.scale[:, None]
    corner = -b.weights[:, :, None] * s[:, None, :]
    return scatter_corners(b.stencil, corner, len(x))


def bending_energy(x: np.ndarray, b: Bending) -> float:
    """Stored bending energy (J)."""
    s = _bend_vectors(x, b)
    return float(0.5 * np.sum(b.scale * np.sum(s * s, axis=1)))


def bending_stiffness_per_vertex(b: Bending, vertex_count: int) -> np.ndarray:
    """Each vertex's row sum of the bending Hessian (N/m), for the stability bound."""
    row = b.scale[:, None] * np.abs(b.weights) * np.abs(b.weights).sum(axis=1, keepdims=True)
    return np.bincount(b.stencil.ravel(), weights=row.ravel(), minlength=vertex_count)


def scatter_corners(index: np.ndarray, values: np.ndarray, count: int) -> np.ndarray:
    """Sum values (N,K,3) into (count,3) at index (N,K), in a fixed order (deterministic)."""
    flat = index.ravel()
    vals = values.reshape(-1, 3)
    return np.stack([np.bincount(flat, weights=vals[:, c], minlength=count) for c in range(3)], axis=1)
