"""Stage geometry -> render-ready shape buffers (numpy), one per part, ready for Mitsuba.

Points become merged low-poly spheres (or ellipsoids along ``axes``), Instances are
merged into one mesh (Mitsuba 3.9.1's instancing does not scale), Curves stay curves.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from natsim.generators.geometry import Curves, Instances, Mesh, Points, Stage, merge_instances

from .config import SceneObject
from .materials import material_for


@dataclass(frozen=True, eq=False)
class ShapeData:
    """One Mitsuba shape as flat buffers: a triangle mesh or linear curves."""

    kind: str  # "mesh" | "curve"
    positions: np.ndarray  # mesh (V,3); curve control points (P,4) with radius
    indices: np.ndarray  # mesh faces (F,3); curve segment starts (S,)
    material: Any
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    attributes: dict[str, np.ndarray] = field(default_factory=dict)  # vertex_color (V,3), vertex_emission (V,3), vertex_opacity (V,1)

    @property
    def signature(self) -> tuple:
        """What must match for an in-place buffer update instead of a rebuild."""
        return (self.kind, self.normals is not None, self.uvs is not None, tuple(sorted(self.attributes)), id(self.material))


def _icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    t = (1 + 5**0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]])
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = len(v) + inverse.reshape(3, -1).T
        v = np.concatenate([v, (v[unique[:, 0]] + v[unique[:, 1]]) / 2])
        a, b, c = f.T
        ab, bc, ca = mid.T
        f = np.concatenate([np.stack(x, axis=1) for x in ((a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca))])
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return v.astype(np.float32), f.astype(np.int32)


SPHERE_FINE = _icosphere(1)  # 42 vertices, 80 faces
SPHERE_COARSE = _icosphere(0)  # 12 vertices, 20 faces
FINE_LIMIT = 500  # more points than this get 4-face billboards (or 20-face ellipsoids): Embree builds ~7 µs per triangle here


def points_to_mesh(points: Points, toward: np.ndarray | None = None) -> tuple[Mesh, dict[str, np.ndarray]]:
    """Merged spheres (ellipsoids along ``axes``), with per-vertex color/emission/opacity attributes.

    Large round clouds seen from ``toward`` (the camera position) become camera-facing
    hexagons with sphere-like normals: 4 triangles a point instead of 80, since
    Embree's build time, not the render, dominates for many small points.
    """
    n = points.count
    if toward is not None and points.axes is None and n > FINE_LIMIT:
        vertices, normals, faces = _billboards(points, np.asarray(toward, np.float64))
    else:
        vertices, normals, faces = _spheres(points)
    t = len(vertices) // max(n, 1)
    attributes = {}
    for name, values in (("vertex_color", points.colors), ("vertex_emission", points.emission)):
        if values is not None:
            attributes[name] = np.repeat(values, t, axis=0)
    if points.opacity is not None:
        attributes["vertex_opacity"] = np.repeat(points.opacity, t)[:, None]
    return Mesh(vertices, faces, normals), attributes


def _spheres(points: Points) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    template_v, template_f = SPHERE_FINE if points.count <= FINE_LIMIT else SPHERE_COARSE
    n, t = points.count, len(template_v)
    r = points.radii[:, None, None]
    if points.axes is None:
        offsets = r * template_v[None]
    else:
        length = np.linalg.norm(points.axes, axis=1)
        direction = points.axes / np.maximum(length, 1e-12)[:, None]
        along = (template_v @ direction.T).T[:, :, None]  # (n, t, 1)
        stretch = np.maximum(length, points.radii)[:, None, None]
        offsets = r * (template_v[None] - along * direction[:, None]) + along * direction[:, None] * stretch
    vertices = (points.positions[:, None, :] + offsets).reshape(-1, 3)
    normals = np.broadcast_to(template_v[None], (n, t, 3)).reshape(-1, 3) if points.axes is None else None
    faces = (template_f[None] + (np.arange(n, dtype=np.int32) * t)[:, None, None]).reshape(-1, 3)
    return vertices, normals, faces


_ANGLES = np.arange(6) * np.pi / 3
HEXAGON_CORNERS = np.stack([np.cos(_ANGLES), np.sin(_ANGLES)], axis=1) * np.sqrt(2 * np.pi / (3 * np.sqrt(3)))  # area of the disc
HEXAGON_FACES = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]], np.int32)


def _billboards(points: Points, toward: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = points.positions.astype(np.float64)
    w = toward[None] - p
    w /= np.maximum(np.linalg.norm(w, axis=1, keepdims=True), 1e-12)
    helper = np.where(np.abs(w[:, [1]]) < 0.95, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(helper, w)
    u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
    v = np.cross(w, u)
    offsets = HEXAGON_CORNERS[None, :, 0, None] * u[:, None] + HEXAGON_CORNERS[None, :, 1, None] * v[:, None]
    vertices = p[:, None] + points.radii.astype(np.float64)[:, None, None] * offsets
    normals = offsets * 0.6 + w[:, None] * 0.8  # tilted outwards: shades like a sphere
    normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    faces = (HEXAGON_FACES[None] + (np.arange(len(p), dtype=np.int32) * 6)[:, None, None]).reshape(-1, 3)
    return vertices.reshape(-1, 3), normals.reshape(-1, 3), faces


def _part_id(obj_name: str, part_name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", f"{obj_name}__{part_name}")


def stage_shapes(obj: SceneObject, stage: Stage, toward: np.ndarray | None = None) -> dict[str, ShapeData]:
    """The shapes of one object's (world-space) stage, keyed by a stable Mitsuba id;
    ``toward`` is the camera position (large point clouds face it)."""
    roles = {p.role for p in stage.parts}
    shapes: dict[str, ShapeData] = {}
    for part in stage.parts:
        g = part.geometry
        attributes: dict[str, np.ndarray] = {}
        if isinstance(g, Instances):
            g = merge_instances(g)
        if isinstance(g, Points):
            g, attributes = points_to_mesh(g, toward)
        if isinstance(g, Mesh):
            if g.colors is not None:
                attributes["vertex_color"] = g.colors
            material = material_for(obj, part.role, len(roles) == 1, "vertex_color" in attributes)
            shapes[_part_id(obj.name, part.name)] = ShapeData("mesh", g.vertices, g.faces, material, g.normals, g.uvs, attributes)
        elif isinstance(g, Curves):
            material = material_for(obj, part.role, len(roles) == 1, False)
            control = np.concatenate([g.points, g.radii[:, None]], axis=1)
            shapes[_part_id(obj.name, part.name)] = ShapeData("curve", control, g.segments, material)
    return shapes
