"""Emitters: how many particles are born per frame, where, and with which initial velocity.

Counts follow Reeves (1983): N = MeanParts + Rand()·VarParts, Rand uniform in
[-1, 1], or the screen-area variant (MeanParts_SA + Rand()·VarParts_SA)·ScreenArea.
"""
from __future__ import annotations

import numpy as np

from ..errors import ParamError
from ..geometry import Mesh
from ..registry import Context
from .params import Camera, Emitter, Velocity


def frame_count(mean: float, var: float, rng: np.random.Generator) -> tuple[int, bool]:
    """Reeves' count for one frame, clamped at 0 (second value: whether it was clamped).

    The real-valued count is rounded stochastically (floor(x + U[0,1))), so the
    expected number born equals the formula's mean even for fractional rates.
    """
    x = mean + rng.uniform(-1.0, 1.0) * var
    clamped = x < 0
    return int(np.floor(max(x, 0.0) + rng.random())), bool(clamped)


def unit(v, key: str = "") -> np.ndarray:
    """The vector normalised; a ParamError for the zero vector."""
    a = np.asarray(v, dtype=np.float64)
    length = np.linalg.norm(a)
    if length < 1e-12:
        raise ParamError(key, "this direction must not be the zero vector")
    return a / length


def orthonormal_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents for each unit normal in (..., 3), branch-free (Duff et al. 2017)."""
    x, y, z = n[..., 0], n[..., 1], n[..., 2]
    sign = np.where(z >= 0, 1.0, -1.0)
    a = -1.0 / (sign + z)
    b = x * y * a
    t1 = np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=-1)
    t2 = np.stack([b, sign + y * y * a, -y], axis=-1)
    return t1, t2


def random_directions(n: int, rng: np.random.Generator) -> np.ndarray:
    """n directions uniform on the unit sphere (normalised Gaussians)."""
    d = rng.standard_normal((n, 3))
    return d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)


def emitter_mesh(emitter: Emitter, ctx: Context) -> Mesh | None:
    """The surface a mesh emitter emits from: another object's last stage or a file; None otherwise."""
    if emitter.shape != "mesh":
        return None
    if emitter.object is not None:
        mesh = ctx.mesh("emitter.object", emitter.object)
    elif emitter.file is not None:
        import trimesh

        path = ctx.path("emitter.file", emitter.file)
        try:
            loaded = trimesh.load(path, force="mesh")
            mesh = Mesh(np.asarray(loaded.vertices), np.asarray(loaded.faces))
        except Exception as exc:  # noqa: BLE001 - trimesh raises many kinds for a bad file
            raise ParamError("emitter.file", f"cannot read {emitter.file} as a triangle mesh ({type(exc).__name__}: {exc})") from None
        if len(mesh.faces) == 0:
            raise ParamError("emitter.file", f"{emitter.file} has no triangles to emit from")
    else:
        raise ParamError("emitter.shape", "a mesh emitter needs emitter.object or emitter.file")
    if emitter.within is not None:
        lo, hi = np.asarray(emitter.within, dtype=np.float32)
        centroids = mesh.vertices[mesh.faces].mean(axis=1)
        inside = np.all((centroids >= lo) & (centroids <= hi), axis=1)
        mesh = Mesh(mesh.vertices, mesh.faces[inside])
    if len(mesh.faces) == 0 or _areas(mesh).sum() <= 0:
        raise ParamError("emitter.within" if emitter.within else "emitter.shape", "the emitter mesh has no area")
    return mesh


def _areas(mesh: Mesh) -> np.ndarray:
    v = mesh.vertices.astype(np.float64)[mesh.faces]
    return 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)


def sample_positions(emitter: Emitter, mesh: Mesh | None, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """n birth positions on the emitter and the surface normal at each, both (n, 3) float64."""
    c = np.asarray(emitter.center, dtype=np.float64)
    shape = emitter.shape
    if shape == "point":
        return np.tile(c, (n, 1)), np.tile(unit(emitter.normal, "emitter.normal"), (n, 1))
    if shape == "sphere":
        d = random_directions(n, rng)
        r = emitter.radius * (np.cbrt(rng.random(n)) if emitter.volume else 1.0)
        return c + d * np.reshape(r, (-1, 1)), d
    if shape == "box":
        return c + rng.uniform(-1.0, 1.0, (n, 3)) * np.asarray(emitter.half_extent), random_directions(n, rng)
    if shape == "line":
        u = rng.random((n, 1))
        return c + u * (np.asarray(emitter.end) - c), np.tile(unit(emitter.normal, "emitter.normal"), (n, 1))
    if shape in ("disc", "rectangle"):
        normal = unit(emitter.normal, "emitter.normal")
        t1, t2 = _plane_axes(emitter, normal)
        if shape == "disc":
            angle = rng.random(n) * 2 * np.pi
            r = emitter.radius * (np.sqrt(rng.random(n)) if emitter.volume else 1.0)
            a, b = r * np.cos(angle), r * np.sin(angle)
        else:
            a = (rng.random(n) - 0.5) * emitter.size[0]
            b = (rng.random(n) - 0.5) * emitter.size[1]
        return c + a[:, None] * t1 + b[:, None] * t2, np.tile(normal, (n, 1))
    assert mesh is not None
    areas = _areas(mesh)
    cdf = np.cumsum(areas)
    faces = np.minimum(np.searchsorted(cdf, rng.random(n) * cdf[-1], side="right"), len(areas) - 1)
    v = mesh.vertices.astype(np.float64)[mesh.faces[faces]]
    r1, r2 = np.sqrt(rng.random((n, 1))), rng.random((n, 1))
    p = (1 - r1) * v[:, 0] + r1 * (1 - r2) * v[:, 1] + r1 * r2 * v[:, 2]
    fn = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    return p, fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-30)


def _plane_axes(emitter: Emitter, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rectangle's side directions: ``tangent`` made orthogonal to the normal, and their cross product."""
    t = np.asarray(emitter.tangent, dtype=np.float64)
    t = t - normal * (t @ normal)
    if np.linalg.norm(t) < 1e-9:
        t = orthonormal_basis(normal)[0]
    t1 = t / np.linalg.norm(t)
    return t1, np.cross(normal, t1)


def sample_velocities(velocity: Velocity, emitter: Emitter, positions: np.ndarray, normals: np.ndarray,
                      rng: np.random.Generator) -> np.ndarray:
    """Initial velocities (n, 3): speed mean + Rand()·var, uniform in the ejection cone around the direction."""
    n = len(positions)
    if velocity.direction == "normal":
        base = normals
    elif velocity.direction == "radial":
        d = positions - np.asarray(emitter.center, dtype=np.float64)
        length = np.linalg.norm(d, axis=1, keepdims=True)
        base = np.where(length > 1e-9, d / np.maximum(length, 1e-12), random_directions(n, rng))
    else:
        base = np.tile(unit(velocity.axis, "velocity.axis"), (n, 1))
    cos_max = np.cos(np.radians(velocity.cone))
    cos_t = 1.0 - rng.random(n) * (1.0 - cos_max)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    phi = rng.random(n) * 2 * np.pi
    t1, t2 = orthonormal_basis(base)
    direction = base * cos_t[:, None] + (t1 * np.cos(phi)[:, None] + t2 * np.sin(phi)[:, None]) * sin_t[:, None]
    speed = velocity.speed.mean + rng.uniform(-1.0, 1.0, n) * velocity.speed.var
    jitter = rng.uniform(-1.0, 1.0, (n, 3)) * np.asarray(velocity.jitter)
    return direction * speed[:, None] + jitter


def project(points: np.ndarray, camera: Camera) -> np.ndarray:
    """Pixel coordinates (n, 2) of world points seen by a pinhole camera (horizontal fov)."""
    eye = np.asarray(camera.position, dtype=np.float64)
    forward = unit(np.asarray(camera.look_at) - eye, "emission.camera.look_at")
    right = np.cross(forward, np.asarray(camera.up, dtype=np.float64))
    if np.linalg.norm(right) < 1e-9:
        raise ParamError("emission.camera.up", "the camera's up vector is parallel to its view direction")
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = np.asarray(points, dtype=np.float64) - eye
    depth = d @ forward
    if np.any(depth <= 1e-9):
        raise ParamError("emission.camera", "the emitter is (partly) behind the camera: its screen area is undefined")
    focal = 0.5 * camera.resolution[0] / np.tan(np.radians(camera.fov) / 2)
    return focal * np.stack([d @ right, d @ up], axis=1) / depth[:, None]


def _polygon_area(pixels: np.ndarray) -> float:
    x, y = pixels[:, 0], pixels[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def screen_area(emitter: Emitter, mesh: Mesh | None, camera: Camera, outline: int = 256) -> float:
    """Area in pixels of the emitter's projection (Reeves' ScreenArea); a pure function of the geometry.

    Discs and rectangles project their outline; a sphere its silhouette circle (the
    tangent circle seen from the eye); a mesh sums its projected triangles facing
    the camera (exact for open surfaces and convex closed ones). Off-screen parts count.
    """
    c = np.asarray(emitter.center, dtype=np.float64)
    angles = np.linspace(0, 2 * np.pi, outline, endpoint=False)
    if emitter.shape in ("disc", "rectangle"):
        normal = unit(emitter.normal, "emitter.normal")
        t1, t2 = _plane_axes(emitter, normal)
        if emitter.shape == "disc":
            ring = c + emitter.radius * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2)
        else:
            sx, sy = emitter.size[0] / 2, emitter.size[1] / 2
            ring = c + np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]) @ np.stack([t1, t2])
        return _polygon_area(project(ring, camera))
    if emitter.shape == "sphere":
        to_eye = np.asarray(camera.position, dtype=np.float64) - c
        dist = np.linalg.norm(to_eye)
        if dist <= emitter.radius:
            raise ParamError("emission.camera.position", "the camera is inside the sphere emitter")
        axis = to_eye / dist
        centre = c + to_eye * (emitter.radius / dist) ** 2
        radius = emitter.radius * np.sqrt(1.0 - (emitter.radius / dist) ** 2)
        t1, t2 = orthonormal_basis(axis)
        ring = centre + radius * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2)
        return _polygon_area(project(ring, camera))
    if emitter.shape == "mesh":
        assert mesh is not None
        px = project(mesh.vertices, camera)[mesh.faces]
        e1, e2 = px[:, 1] - px[:, 0], px[:, 2] - px[:, 0]
        signed = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        return float(max(signed[signed > 0].sum(), -signed[signed < 0].sum()))
    raise ParamError("emission.per_screen_area", f"a {emitter.shape} emitter has no screen area; use a disc, "
                     "rectangle, sphere or mesh emitter, or per_screen_area: false")
