"""Collisions with planes, spheres, boxes and terrain heightfields: restitution and Coulomb friction.

A particle found inside a collider after a step is pushed out as in the lecture's
box example (its penetration mirrored and scaled by the restitution e), its normal
velocity becomes -e times itself, and friction removes up to mu times the normal
impulse from its tangential velocity. No particle ends a step inside a collider.
"""
from __future__ import annotations

import numpy as np

from ..errors import ParamError
from ..geometry import Mesh
from ..registry import Context
from .emitters import unit
from .params import BoxCollider, Collisions, Heightfield, Plane, SphereCollider
from .state import F32


def respond(p: np.ndarray, v: np.ndarray, hit: np.ndarray, depth: np.ndarray, normal: np.ndarray,
            restitution: float, friction: float) -> None:
    """Push the particles ``hit`` out along ``normal`` (3, M) by (1+e)·depth and reflect their velocity; in place."""
    e = F32(restitution)
    p[:, hit] += normal * ((1 + e) * depth)
    vel = v[:, hit]
    vn = np.einsum("ij,ij->j", vel, normal)
    approaching = np.minimum(vn, 0)
    vel -= normal * ((1 + e) * approaching)
    if friction > 0:
        tangential = vel - normal * np.einsum("ij,ij->j", vel, normal)
        speed = np.sqrt(np.einsum("ij,ij->j", tangential, tangential))
        keep = np.maximum(0, 1 - F32(friction) * (1 + e) * -approaching / np.maximum(speed, F32(1e-9)))
        vel -= tangential * (1 - keep)
    v[:, hit] = vel


def collide_plane(p: np.ndarray, v: np.ndarray, plane: Plane) -> None:
    """The half-space below the plane is solid."""
    n = unit(plane.normal, "collisions.planes.normal").astype(F32)
    offset = F32(n @ np.asarray(plane.point, dtype=np.float64))
    distance = sum(n[axis] * p[axis] for axis in np.flatnonzero(n)) - offset  # skips the zero components
    hit = np.flatnonzero(distance < 0)
    if len(hit):
        respond(p, v, hit, -distance[hit], np.repeat(n[:, None], len(hit), axis=1), plane.restitution, plane.friction)


def collide_sphere(p: np.ndarray, v: np.ndarray, sphere: SphereCollider) -> None:
    """A solid ball, or a spherical container with ``inside``."""
    c = np.asarray(sphere.center, dtype=F32)[:, None]
    d = p - c
    r = np.sqrt(np.einsum("ij,ij->j", d, d))
    depth = (r - sphere.radius) if sphere.inside else (sphere.radius - r)
    hit = np.flatnonzero(depth > 0)
    if len(hit):
        outward = d[:, hit] / np.maximum(r[hit], F32(1e-9))
        respond(p, v, hit, depth[hit], -outward if sphere.inside else outward, sphere.restitution, sphere.friction)
        d = p[:, hit] - c
        r = np.sqrt(np.einsum("ij,ij->j", d, d))
        fix = (r > sphere.radius) if sphere.inside else (r < sphere.radius)  # overshoot past the far wall
        p[:, hit[fix]] = c + d[:, fix] * (F32(sphere.radius) / np.maximum(r[fix], F32(1e-9)))


def collide_box(p: np.ndarray, v: np.ndarray, box: BoxCollider) -> None:
    """The lecture's box: per axis, a particle past a wall is mirrored back by e and its velocity reversed by e."""
    lo, hi = np.asarray(box.min, dtype=F32), np.asarray(box.max, dtype=F32)
    if box.inside:
        for axis in range(3):
            for wall, sign in ((hi[axis], -1), (lo[axis], 1)):
                depth = (wall - p[axis]) * sign
                hit = np.flatnonzero(depth > 0)
                if len(hit):
                    normal = np.zeros((3, len(hit)), F32)
                    normal[axis] = sign
                    respond(p, v, hit, depth[hit], normal, box.restitution, box.friction)
        np.clip(p, lo[:, None], hi[:, None], out=p)
        return
    below, above = p - lo[:, None], hi[:, None] - p
    inside = np.flatnonzero(np.all((below > 0) & (above > 0), axis=0))
    if len(inside):
        depths = np.concatenate([below[:, inside], above[:, inside]])  # (6, M): to the -x, -y, -z, +x, +y, +z faces
        face = np.argmin(depths, axis=0)
        normal = np.zeros((3, len(inside)), F32)
        normal[face % 3, np.arange(len(inside))] = np.where(face < 3, -1, 1)
        respond(p, v, inside, depths[face, np.arange(len(inside))], normal, box.restitution, box.friction)


class HeightGrid:
    """A terrain y = h(x, z) sampled on a regular grid over (xmin, zmin, xmax, zmax), bilinear between samples."""

    def __init__(self, heights: np.ndarray, extent: tuple[float, float, float, float], key: str) -> None:
        self.h = np.asarray(heights, dtype=np.float64)
        if self.h.ndim != 2 or min(self.h.shape) < 2:
            raise ParamError(key, "a heightfield needs at least a 2×2 grid of heights (rows along z)")
        self.x0, self.z0, x1, z1 = extent
        if x1 <= self.x0 or z1 <= self.z0:
            raise ParamError(key, "heightfield extent must be xmin, zmin, xmax, zmax with max > min")
        self.dx = (x1 - self.x0) / (self.h.shape[1] - 1)
        self.dz = (z1 - self.z0) / (self.h.shape[0] - 1)

    @classmethod
    def from_mesh(cls, mesh: Mesh, key: str) -> "HeightGrid":
        """Recover the grid from a terrain mesh whose vertices lie on a regular x-z lattice."""
        v = mesh.vertices.astype(np.float64)
        xs, ix = np.unique(np.round(v[:, 0], 5), return_inverse=True)
        zs, iz = np.unique(np.round(v[:, 2], 5), return_inverse=True)
        if len(xs) * len(zs) != len(v) or len(xs) < 2 or len(zs) < 2 or not (
                np.allclose(np.diff(xs), xs[1] - xs[0], rtol=1e-3) and np.allclose(np.diff(zs), zs[1] - zs[0], rtol=1e-3)):
            raise ParamError(key, "the terrain mesh's vertices do not form a regular x-z grid (Y up)")
        heights = np.zeros((len(zs), len(xs)))
        heights[iz, ix] = v[:, 1]
        return cls(heights, (xs[0], zs[0], xs[-1], zs[-1]), key)

    def sample(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Height and its slopes dh/dx, dh/dz at (x, z) (clamped to the grid's edge)."""
        rows, cols = self.h.shape
        x, z = np.asarray(x, dtype=np.float64), np.asarray(z, dtype=np.float64)
        u = np.clip((x - self.x0) / self.dx, 0, cols - 1 - 1e-9)
        w = np.clip((z - self.z0) / self.dz, 0, rows - 1 - 1e-9)
        i, j = np.floor(w).astype(np.int64), np.floor(u).astype(np.int64)
        fu, fw = u - j, w - i
        h00, h01, h10, h11 = self.h[i, j], self.h[i, j + 1], self.h[i + 1, j], self.h[i + 1, j + 1]
        height = (h00 * (1 - fu) + h01 * fu) * (1 - fw) + (h10 * (1 - fu) + h11 * fu) * fw
        slope_x = ((h01 - h00) * (1 - fw) + (h11 - h10) * fw) / self.dx
        slope_z = ((h10 - h00) * (1 - fu) + (h11 - h01) * fu) / self.dz
        return height, slope_x, slope_z


def collide_heightfield(p: np.ndarray, v: np.ndarray, grid: HeightGrid, field: Heightfield) -> None:
    """Terrain: push out along the surface normal, then lift anything still below onto the surface."""
    height, sx, sz = grid.sample(p[0], p[2])
    below = np.flatnonzero(p[1] < height)
    if not len(below):
        return
    normal = np.stack([-sx[below], np.ones(len(below)), -sz[below]])
    normal /= np.linalg.norm(normal, axis=0)
    depth = (height[below] - p[1, below]) * normal[1]
    respond(p, v, below, depth.astype(F32), normal.astype(F32), field.restitution, field.friction)
    again = grid.sample(p[0, below], p[2, below])[0]
    p[1, below] = np.maximum(p[1, below], again.astype(F32))


class Colliders:
    """Every collider of a simulation (heightfields resolved once), applied in order after each step."""

    def __init__(self, collisions: Collisions, ctx: Context) -> None:
        self.collisions = collisions
        self.grids = [self._grid(field, k, ctx) for k, field in enumerate(collisions.heightfields)]

    @staticmethod
    def _grid(field: Heightfield, k: int, ctx: Context) -> HeightGrid:
        key = f"collisions.heightfields.{k}"
        if field.heights is not None:
            return HeightGrid(np.asarray(field.heights), field.extent, f"{key}.heights")
        try:
            stage = ctx.lookup(field.object)
        except KeyError:
            raise ParamError(f"{key}.object", f"no object named {field.object!r} in the scene to collide with") from None
        meshes = [part.geometry for part in stage.parts if isinstance(part.geometry, Mesh)]
        if not meshes:
            raise ParamError(f"{key}.object", f"object {field.object!r} has no mesh to collide with")
        return HeightGrid.from_mesh(meshes[0], f"{key}.object")

    def __bool__(self) -> bool:
        c = self.collisions
        return bool(c.planes or c.spheres or c.boxes or c.heightfields)

    def apply(self, p: np.ndarray, v: np.ndarray) -> None:
        """Resolve every collision of positions p and velocities v (3, N), in place."""
        for plane in self.collisions.planes:
            collide_plane(p, v, plane)
        for sphere in self.collisions.spheres:
            collide_sphere(p, v, sphere)
        for box in self.collisions.boxes:
            collide_box(p, v, box)
        for grid, field in zip(self.grids, self.collisions.heightfields):
            collide_heightfield(p, v, grid, field)
