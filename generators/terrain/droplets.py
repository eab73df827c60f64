"""Droplet (particle) hydraulic erosion after Beyer (2015), vectorised over a batch of droplets.

Each droplet starts at a random point with water and speed, follows the bilinear gradient
with inertia, picks up sediment up to its capacity max(−Δh, min_slope)·speed·water·K and
sheds it when it is over capacity or climbs, evaporates, and dies after ``lifetime`` steps
or at the border. Erosion is spread over a radius brush, deposition over the 4 corners of
the droplet's cell; a dying droplet drops all it carries, so terrain mass is conserved.
All droplets of a batch move at once on the heights of the step's start (sums by bincount).
"""
from __future__ import annotations

import numpy as np


def brush(radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid offsets (row, col) within ``radius`` of a node and Beyer's weights max(0, r − d)."""
    r = int(np.ceil(radius))
    dr, dc = np.mgrid[-r:r + 1, -r:r + 1]
    weight = np.maximum(radius - np.hypot(dr, dc), 0.0)
    keep = weight > 0
    return dr[keep], dc[keep], weight[keep]


def _bilinear(h: np.ndarray, cols: int, x: np.ndarray, z: np.ndarray):
    """Height and gradient (d/dx, d/dz) at fractional grid positions, plus the cell's corner index."""
    ix, iz = x.astype(np.int64), z.astype(np.int64)
    fx, fz = x - ix, z - iz
    i00 = iz * cols + ix
    h00, h10, h01, h11 = h[i00], h[i00 + 1], h[i00 + cols], h[i00 + cols + 1]
    gx = (h10 - h00) * (1 - fz) + (h11 - h01) * fz
    gz = (h01 - h00) * (1 - fx) + (h11 - h10) * fx
    height = h00 * (1 - fx) * (1 - fz) + h10 * fx * (1 - fz) + h01 * (1 - fx) * fz + h11 * fx * fz
    return height, gx, gz, i00, fx, fz


def erode_droplets(h: np.ndarray, rng: np.random.Generator, count: int, p, batch: int) -> None:
    """Run ``count`` droplets over the heightfield ``h`` (float64, in cell units) in place.

    ``p`` carries Beyer's parameters (inertia, carry, min_slope, erode_speed, deposit_speed,
    evaporation, gravity, lifetime, radius).
    """
    rows, cols = h.shape
    flat = h.reshape(-1)
    size = flat.size
    br, bc, bw = brush(p.radius)
    for start in range(0, count, batch):
        n = min(batch, count - start)
        x = rng.random(n) * (cols - 1)
        z = rng.random(n) * (rows - 1)
        dx, dz = np.zeros(n), np.zeros(n)
        speed, water, sediment = np.ones(n), np.ones(n), np.zeros(n)
        for step in range(p.lifetime):
            old, gx, gz, i00, fx, fz = _bilinear(flat, cols, x, z)
            dx = dx * p.inertia - gx * (1 - p.inertia)
            dz = dz * p.inertia - gz * (1 - p.inertia)
            length = np.hypot(dx, dz)
            moving = length > 0
            dx = np.where(moving, dx / np.where(moving, length, 1.0), 0.0)
            dz = np.where(moving, dz / np.where(moving, length, 1.0), 0.0)
            nx, nz = x + dx, z + dz
            alive = moving & (nx >= 0) & (nx < cols - 1) & (nz >= 0) & (nz < rows - 1) & (step + 1 < p.lifetime)
            new = _bilinear(flat, cols, np.where(alive, nx, x), np.where(alive, nz, z))[0]
            dh = np.where(alive, new - old, 0.0)
            capacity = np.maximum(-dh, p.min_slope) * speed * water * p.carry
            sheds = (sediment > capacity) | (dh > 0)
            drop = np.where(dh > 0, np.minimum(dh, sediment), (sediment - capacity) * p.deposit_speed)
            drop = np.where(alive, np.where(sheds, drop, 0.0), sediment)  # the dying drop all they carry
            take = np.where(alive & ~sheds, np.minimum((capacity - sediment) * p.erode_speed, -dh), 0.0)
            # deposition on the 4 corners of the cell, bilinear weights
            corners = np.stack([i00, i00 + 1, i00 + cols, i00 + cols + 1], 1)
            wts = np.stack([(1 - fx) * (1 - fz), fx * (1 - fz), (1 - fx) * fz, fx * fz], 1)
            change = np.bincount(corners.ravel(), (wts * drop[:, None]).ravel(), size)
            # erosion over the brush around the nearest node, weights renormalised inside the grid
            eroding = np.flatnonzero(take > 0)
            if len(eroding):
                node_r = np.rint(z[eroding]).astype(np.int64)[:, None] + br
                node_c = np.rint(x[eroding]).astype(np.int64)[:, None] + bc
                inside = (node_r >= 0) & (node_r < rows) & (node_c >= 0) & (node_c < cols)
                w = np.where(inside, bw, 0.0)
                w *= (take[eroding] / w.sum(axis=1))[:, None]
                change -= np.bincount((node_r * cols + node_c)[inside], w[inside], size)
            flat += change
            sediment += take - drop
            speed = np.sqrt(np.maximum(speed * speed + dh * p.gravity, 0.0))
            water *= 1 - p.evaporation
            x, z, dx, dz, speed, water, sediment = (a[alive] for a in (nx, nz, dx, dz, speed, water, sediment))
            if len(x) == 0:
                break
