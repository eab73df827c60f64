"""Forces on cloth particles: spring-dampers (lecture), per-triangle drag and lift in a wind field."""
from __future__ import annotations

import numpy as np


def scatter_pairs(a: np.ndarray, b: np.ndarray, force: np.ndarray, count: int) -> np.ndarray:
    """Per-vertex sum of +force at a and -force at b, by bincount (fixed order, deterministic)."""
    index = np.concatenate([a, b])
    signed = np.concatenate([force, -force])
    return np.stack([np.bincount(index, weights=signed[:, c], minlength=count) for c in range(3)], axis=1)


def gather(x: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Rows x[index] (np.take is several times faster than fancy indexing on (N,3) arrays)."""
    return np.take(x, index, axis=0)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of (N,3) arrays."""
    return np.einsum("ij,ij->i", a, b)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N,3) arrays (faster than np.cross for small rows)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def spring_forces(x: np.ndarray, v: np.ndarray, a: np.ndarray, b: np.ndarray, rest: np.ndarray,
                  k: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """Hooke springs with damping along the spring on relative velocity only (free fall is not slowed)."""
    d = gather(x, b) - gather(x, a)
    length = np.sqrt(dot(d, d))
    inv_length = 1.0 / np.maximum(length, 1e-12)
    closing = dot(gather(v, b) - gather(v, a), d) * inv_length
    magnitude = (k * (length - rest) + kd * closing) * inv_length
    return scatter_pairs(a, b, magnitude[:, None] * d, len(x))


def spring_energy(x: np.ndarray, a: np.ndarray, b: np.ndarray, rest: np.ndarray, k: np.ndarray) -> float:
    """Elastic energy stored in the springs (J)."""
    d = x[b] - x[a]
    return float(0.5 * np.sum(k * (np.sqrt(dot(d, d)) - rest) ** 2))


def wind_at(t: float, x: np.ndarray, wind: np.ndarray, gust: float, frequency: float) -> np.ndarray:
    """The wind field: a steady wind modulated by gusts travelling downwind (no hidden state)."""
    speed = np.linalg.norm(wind)
    if speed == 0.0 or gust == 0.0:
        return np.broadcast_to(wind, x.shape)
    along = x @ (wind / speed)
    phase = 2.0 * np.pi * frequency * (t - along / speed)
    return wind[None, :] * (1.0 + gust * np.sin(phase))[:, None]


def aero_forces(x: np.ndarray, v: np.ndarray, faces: np.ndarray, wind: np.ndarray,
                density: float, drag: float, lift: float) -> np.ndarray:
    """Drag and lift on each triangle from its velocity relative to the wind at its centroid.

    Drag -1/2 rho C_d A |u| (u.n) n pushes along the normal; lift 1/2 rho C_l A |u|^2 cos(t)
    acts across the flow in the plane of u and n (Keckeisen et al. 2004). A third goes to each corner.
    """
    f0, f1, f2 = faces[:, 0], faces[:, 1], faces[:, 2]
    p0 = gather(x, f0)
    normal = cross(gather(x, f1) - p0, gather(x, f2) - p0)
    double_area = np.sqrt(dot(normal, normal))
    n = normal / np.maximum(double_area, 1e-20)[:, None]
    u = (gather(v, f0) + gather(v, f1) + gather(v, f2)) * (1.0 / 3.0) - wind
    speed = np.sqrt(dot(u, u))
    un = dot(u, n)
    half_rho_area = 0.25 * density * double_area
    force = (-drag * half_rho_area * speed * un)[:, None] * n
    across = cross(cross(n, u), u)
    across_len = np.sqrt(dot(across, across))
    # lift: 1/2 rho C_l A |u|^2 cos(t) along the unit vector across the flow, cos(t) = u.n / |u|
    lift_size = lift * half_rho_area * speed * un / np.maximum(across_len, 1e-20)
    force += np.where(across_len > 1e-20, lift_size, 0.0)[:, None] * across
    third = np.repeat(force * (1.0 / 3.0), 3, axis=0)
    flat = faces.ravel()
    return np.stack([np.bincount(flat, weights=third[:, c], minlength=len(x)) for c in range(3)], axis=1)
