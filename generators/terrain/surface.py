"""Terrain surfaces: heightfield grids to smooth meshes, altitude/slope colouring, a water plane.

Heights run along +Y; the grid spans X and Z, centred on the origin.
"""
from __future__ import annotations

import numpy as np
from pydantic import Field

from ..geometry import FLOAT, Mesh, Part
from ..registry import Params

RGB = tuple[float, float, float]


class Palette(Params):
    """Colours by altitude and slope: beach, grass, rock on steep slopes and high up, snow above the snow line.

    Altitudes are fractions of the terrain's height range (0 = lowest, 1 = highest point).
    """

    sand: RGB = Field((0.76, 0.70, 0.50), description="beach colour just above the sea level")
    grass: RGB = Field((0.20, 0.36, 0.10), description="low meadows and forest")
    alpine: RGB = Field((0.40, 0.42, 0.22), description="high pasture below the rock line")
    rock: RGB = Field((0.36, 0.32, 0.29), description="bare rock: steep slopes and high ground")
    snow: RGB = Field((0.93, 0.94, 0.97), description="snow above the snow line on gentle slopes")
    beach: float = Field(0.03, ge=0, le=1, description="height of the beach band above the sea level")
    rock_line: float = Field(0.55, ge=0, le=1, description="altitude above which grass gives way to rock")
    snow_line: float = Field(0.70, ge=0, le=1, description="altitude above which snow settles")
    rock_slope: float = Field(35.0, gt=0, lt=90, description="slope in degrees above which rock shows through")
    snow_slope: float = Field(50.0, gt=0, lt=90, description="slope in degrees above which snow slides off")
    sediment: RGB = Field((0.55, 0.45, 0.33), description="erosion: silt and gravel where sediment settled")
    scour: RGB = Field((0.30, 0.26, 0.23), description="erosion: wet bare rock where the water cut in")
    erosion_depth: float = Field(0.01, gt=0, description="erosion: change in metres that shows the full sediment/scour colour")


def _smoothstep(lo: float, hi: float, x: np.ndarray) -> np.ndarray:
    """3t² − 2t³ of t = (x − lo)/(hi − lo) clamped to [0, 1], float32, with few temporaries."""
    t = x - np.float32(lo)
    t *= np.float32(1.0 / max(hi - lo, 1e-6))
    np.clip(t, 0.0, 1.0, out=t)
    square = t * t
    t *= np.float32(-2.0)
    t += np.float32(3.0)
    t *= square
    return t


def _layer(colors: list[RGB], weights: list[np.ndarray], color: RGB, weight: np.ndarray) -> None:
    colors.append(color)
    weights.append(weight)


def _blend(base: RGB, colors: list[RGB], weights: list[np.ndarray]) -> np.ndarray:
    """The result of lerping ``base`` towards each colour in turn, c ← c + (colour − c)·w, as one
    (N, layers) @ (layers, 3) product: layer j's share is w_j·Π_(l>j)(1 − w_l)."""
    shares = np.empty((len(weights) + 1, len(weights[0])), dtype=np.float32)
    remaining = shares[0]
    remaining[...] = 1.0
    for j in range(len(weights) - 1, -1, -1):
        np.multiply(weights[j], remaining, out=shares[j + 1])
        remaining -= shares[j + 1]
    palette = np.asarray([base, *colors], dtype=np.float32)
    return np.ascontiguousarray(np.einsum("ln,lc->nc", shares, palette, optimize=True))


def terrain_colors(altitude: np.ndarray, up: np.ndarray, palette: Palette, sea_level: float | None,
                   change: np.ndarray | None = None) -> np.ndarray:
    """Per-vertex RGB from altitude (fraction of the range) and the y component of the unit normal;
    ``change`` (metres, erosion < 0 < deposition) tints gullies as scoured rock and fans as sediment.

    Layers over grass: high pasture, rock by altitude, rock by slope, beach, sediment, scour, snow.
    """
    t = np.asarray(altitude, np.float32).reshape(-1)
    slope = np.arccos(np.clip(np.asarray(up, np.float32).reshape(-1), -1.0, 1.0))
    slope *= np.float32(180.0 / np.pi)
    low = 0.0 if sea_level is None else sea_level
    colors: list[RGB] = []
    weights: list[np.ndarray] = []
    _layer(colors, weights, palette.alpine, _smoothstep(low + 0.15, palette.rock_line, t))
    _layer(colors, weights, palette.rock, _smoothstep(palette.rock_line - 0.05, palette.rock_line + 0.1, t))
    _layer(colors, weights, palette.rock, _smoothstep(palette.rock_slope - 8, palette.rock_slope + 8, slope))
    if sea_level is not None:
        beach = 1.0 - _smoothstep(sea_level + palette.beach * 0.5, sea_level + palette.beach, t)
        beach *= 1.0 - _smoothstep(25, 40, slope)
        _layer(colors, weights, palette.sand, beach)
    if change is not None:
        c = np.asarray(change, np.float32).reshape(-1) / np.float32(palette.erosion_depth)
        _layer(colors, weights, palette.sediment, _smoothstep(0.1, 1.0, c))
        _layer(colors, weights, palette.scour, _smoothstep(0.1, 1.0, -c))
    snow = _smoothstep(palette.snow_line - 0.03, palette.snow_line + 0.05, t)
    snow *= 1.0 - _smoothstep(palette.snow_slope - 10, palette.snow_slope + 5, slope)
    _layer(colors, weights, palette.snow, snow)
    out = _blend(palette.grass, colors, weights)
    return np.clip(out, 0.0, 1.0, out=out).astype(FLOAT, copy=False)


def grid_faces(rows: int, cols: int) -> np.ndarray:
    """Two triangles per cell of a rows x cols vertex grid (row-major), wound so +Y faces up."""
    v00 = np.arange(rows - 1, dtype=np.int32)[:, None] * cols + np.arange(cols - 1, dtype=np.int32)[None, :]
    corners = np.array([0, cols, 1, 1, cols, cols + 1], dtype=np.int32)
    return (v00.reshape(-1, 1) + corners).reshape(-1, 3)


def heightfield_mesh(
    heights: np.ndarray, size: float, height_range: tuple[float, float], palette: Palette, sea_level: float | None,
    change: np.ndarray | None = None,
) -> Mesh:
    """A (rows, cols) grid of world heights -> Mesh with analytic smooth normals, UVs and vertex colours.

    Row i runs along +Z, column j along +X; the grid spans ``size`` in X (Z keeps the aspect).
    ``height_range`` (lo, hi) maps altitudes to [0, 1] for the palette; ``change`` is the erosion
    (< 0) and deposition (> 0) per sample, for the palette's sediment and scour colours.
    """
    h = np.asarray(heights, dtype=np.float32)
    rows, cols = h.shape
    cell = size / (cols - 1)
    xs = (np.arange(cols, dtype=np.float32) - (cols - 1) / 2) * cell
    zs = (np.arange(rows, dtype=np.float32) - (rows - 1) / 2) * cell
    vertices = np.empty((rows, cols, 3), dtype=np.float32)
    vertices[..., 0] = xs[None, :]
    vertices[..., 1] = h
    vertices[..., 2] = zs[:, None]
    dz, dx = np.gradient(h, cell) if min(rows, cols) > 1 else (np.zeros_like(h), np.zeros_like(h))
    inverse_length = dx * dx
    inverse_length += dz * dz
    inverse_length += np.float32(1.0)
    np.sqrt(inverse_length, out=inverse_length)
    np.divide(np.float32(1.0), inverse_length, out=inverse_length)
    normals = np.empty((rows, cols, 3), dtype=np.float32)
    np.multiply(dx, -inverse_length, out=normals[..., 0])
    normals[..., 1] = inverse_length
    np.multiply(dz, -inverse_length, out=normals[..., 2])
    uvs = np.empty((rows, cols, 2), dtype=np.float32)
    uvs[..., 0] = np.linspace(0.0, 1.0, cols, dtype=np.float32)[None, :]
    uvs[..., 1] = np.linspace(0.0, 1.0, rows, dtype=np.float32)[:, None]
    lo, hi = height_range
    altitude = (h - lo) / max(hi - lo, 1e-12)
    colors = terrain_colors(altitude, normals[..., 1], palette, sea_level, change)
    return Mesh(vertices.reshape(-1, 3), grid_faces(rows, cols), normals.reshape(-1, 3), uvs.reshape(-1, 2), colors)


def water_part(x_extent: tuple[float, float], z_extent: tuple[float, float], level: float) -> Part:
    """A flat quad at y = ``level`` over the given extents, role "water"."""
    (x0, x1), (z0, z1) = x_extent, z_extent
    vertices = np.array([[x0, level, z0], [x1, level, z0], [x0, level, z1], [x1, level, z1]], dtype=np.float32)
    faces = np.array([[0, 2, 1], [1, 2, 3]], dtype=np.int32)
    normals = np.tile(np.array([[0.0, 1.0, 0.0]], np.float32), (4, 1))
    uvs = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=np.float32)
    return Part("water", Mesh(vertices, faces, normals, uvs), role="water")


def mesh_bytes_per_vertex() -> int:
    """Bytes of one heightfield vertex in the output mesh (positions, normals, uvs, colours, 2 faces)."""
    return 4 * (3 + 3 + 2 + 3) + 2 * 3 * 4


def skirt_mesh(heights: np.ndarray, size: float, bottom: float, color: RGB) -> Mesh:
    """Vertical walls from the heightfield's border down to y = ``bottom``, facing outwards
    (a diorama block instead of a paper-thin edge)."""
    h = np.asarray(heights, dtype=np.float32)
    rows, cols = h.shape
    cell = size / (cols - 1)
    xs = (np.arange(cols) - (cols - 1) / 2) * cell
    zs = (np.arange(rows) - (rows - 1) / 2) * cell
    x_lo, x_hi, z_lo, z_hi = xs[0], xs[-1], zs[0], zs[-1]
    sides = [  # (x, z, heights, outward normal)
        (xs, np.full(cols, z_lo), h[0], (0.0, 0.0, -1.0)),
        (xs, np.full(cols, z_hi), h[-1], (0.0, 0.0, 1.0)),
        (np.full(rows, x_lo), zs, h[:, 0], (-1.0, 0.0, 0.0)),
        (np.full(rows, x_hi), zs, h[:, -1], (1.0, 0.0, 0.0)),
    ]
    meshes_v, meshes_f, meshes_n = [], [], []
    offset = 0
    for x, z, top, outward in sides:
        n = len(x)
        vertices = np.concatenate([np.stack([x, top, z], 1), np.stack([x, np.full(n, bottom), z], 1)])
        i = np.arange(n - 1)
        faces = np.concatenate([np.stack([i, i + n, i + 1], 1), np.stack([i + 1, i + n, i + n + 1], 1)])
        e1, e2 = vertices[faces[0, 1]] - vertices[faces[0, 0]], vertices[faces[0, 2]] - vertices[faces[0, 0]]
        if np.dot(np.cross(e1, e2), outward) < 0:
            faces = faces[:, ::-1]
        meshes_v.append(vertices)
        meshes_f.append(faces + offset)
        meshes_n.append(np.tile(np.asarray(outward, np.float32), (2 * n, 1)))
        offset += 2 * n
    vertices = np.concatenate(meshes_v)
    colors = np.tile(np.asarray(color, np.float32), (len(vertices), 1))
    shade = np.clip((vertices[:, 1] - bottom) / max(float(h.max()) - bottom, 1e-12), 0.0, 1.0)
    colors *= (0.45 + 0.55 * shade)[:, None]  # darker towards the bottom, like soil under rock
    return Mesh(vertices, np.concatenate(meshes_f), np.concatenate(meshes_n), None, colors)
