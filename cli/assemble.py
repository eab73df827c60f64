"""Shape buffers + camera + lights -> a Mitsuba scene (built once), updated in place per stage.

Meshes are built in memory (``mi.Mesh`` + ``mi.traverse``); curves start from a
one-segment file and get their buffers replaced in memory, so no geometry is
written to disk. Frames after the first only swap buffers (no recompilation).
"""
from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from . import config as C
from .framing import View
from .materials import bsdf_dict, emitter_dict, rgb
from .shapes import ShapeData
from .yamlsource import ConfigError


def _mi():
    import mitsuba as mi

    return mi


def sensor_dict(view: View, render: C.RenderSettings) -> dict:
    mi = _mi()
    return {
        "type": "perspective",
        "fov": float(view.fov),
        "fov_axis": "smaller",
        "near_clip": 1e-3,
        "far_clip": 1e6,
        "to_world": mi.ScalarTransform4f().look_at(origin=view.position.tolist(), target=view.look_at.tolist(), up=view.up.tolist()),
        "sampler": {"type": "independent", "sample_count": render.spp},
        "film": {"type": "hdrfilm", "width": render.width, "height": render.height, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
    }


def light_dicts(lights: list, base_dir: Path) -> dict[str, dict]:
    """Mitsuba emitters of the config's lights (world is Y-up)."""
    mi = _mi()
    out: dict[str, dict] = {}
    for i, light in enumerate(lights):
        key = f"light_{i}"
        if light.type == "constant":
            out[key] = {"type": "constant", "radiance": rgb(light.radiance)}
        elif light.type == "environment":
            out[key] = {"type": "envmap", "filename": str((base_dir / light.filename).resolve()), "scale": light.scale}
        elif light.type == "directional":
            out[key] = {"type": "directional", "direction": [float(x) for x in light.direction], "irradiance": rgb(light.irradiance)}
        elif light.type == "sky":
            el, az = math.radians(light.elevation), math.radians(light.azimuth)
            # sunsky is Z-up: its frame is rotated so that its zenith is our +Y; the sun
            # direction is given in world space (Y-up, azimuth 0 = +X, 90 = -Z).
            world_sun = [math.cos(el) * math.cos(az), math.sin(el), -math.cos(el) * math.sin(az)]
            out[key] = {
                "type": "sunsky",
                "to_world": mi.ScalarTransform4f().rotate([1, 0, 0], -90),
                "sun_direction": world_sun,
                "turbidity": light.turbidity,
                "albedo": light.albedo,
                "sky_scale": light.scale,
                "sun_scale": light.sun_scale * light.scale,
            }
        elif light.type == "point":
            out[key] = {"type": "point", "position": [float(x) for x in light.position], "intensity": rgb(light.intensity)}
        elif light.type == "area":
            half = light.size / 2
            to_world = mi.ScalarTransform4f().look_at(origin=list(light.position), target=list(light.look_at), up=_any_up(light.position, light.look_at))
            out[key] = {
                "type": "rectangle",
                "to_world": to_world @ mi.ScalarTransform4f().scale([half, half, 1]),
                "emitter": {"type": "area", "radiance": rgb(light.radiance)},
                "bsdf": {"type": "diffuse", "reflectance": rgb(0.0)},
            }
    return out


def _any_up(position: Any, target: Any) -> list[float]:
    d = np.asarray(target, float) - np.asarray(position, float)
    return [0.0, 0.0, 1.0] if abs(d[1]) > 0.99 * np.linalg.norm(d) else [0.0, 1.0, 0.0]


def write_curve_file(path: Path, control: np.ndarray, segments: np.ndarray) -> None:
    """Mitsuba's curve text format: ``x y z radius`` per line, a blank line between curves."""
    breaks = np.flatnonzero(np.diff(segments) != 1) + 1
    runs = [control[run[0] : run[-1] + 2] for run in np.split(segments, breaks)]
    with open(path, "w") as handle:
        for run in runs:
            np.savetxt(handle, run, fmt="%.8g")
            handle.write("\n")


DEGENERATE_MESH = (np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.int32))
DEGENERATE_CURVE = (np.array([[0, 0, 0, 1e-6], [0, 1e-6, 0, 1e-6]], np.float32), np.array([0], np.int32))


def _mesh_buffers(shape: ShapeData) -> dict[str, np.ndarray]:
    """Flat buffers for traverse (an empty mesh keeps one degenerate triangle: Mitsuba needs one)."""
    positions, faces = (shape.positions, shape.indices) if len(shape.indices) else DEGENERATE_MESH
    nv = len(positions)
    out = {"vertex_positions": positions.ravel(), "faces": faces.astype(np.uint32).ravel()}
    if shape.normals is not None:
        out["vertex_normals"] = (shape.normals if len(shape.indices) else np.tile([0, 0, 1], (nv, 1))).astype(np.float32).ravel()
    if shape.uvs is not None:
        out["vertex_texcoords"] = (shape.uvs if len(shape.indices) else np.zeros((nv, 2))).astype(np.float32).ravel()
    for name, values in shape.attributes.items():
        out[name] = (values if len(shape.indices) else np.zeros((nv, values.shape[1]))).astype(np.float32).ravel()
    return out


def _curve_buffers(shape: ShapeData) -> dict[str, Any]:
    control, segments = (shape.positions, shape.indices) if len(shape.indices) else DEGENERATE_CURVE
    return {"control_points": control.astype(np.float32).ravel(), "segment_indices": segments.astype(np.uint32), "control_point_count": len(control)}


def make_shape(shape: ShapeData) -> Any:
    """A Mitsuba shape object from buffers, with its BSDF (and emitter) attached."""
    mi = _mi()
    has_colors = "vertex_color" in shape.attributes
    bsdf = bsdf_dict(shape.material, has_colors)
    if "vertex_opacity" in shape.attributes:
        bsdf = {"type": "mask", "opacity": {"type": "mesh_attribute", "name": "vertex_opacity"}, "bsdf": bsdf}
    emitter = emitter_dict(shape.material, "vertex_emission" in shape.attributes)
    if shape.kind == "curve":
        # Curves only load from a file; later stages replace their buffers in memory.
        control, segments = (shape.positions, shape.indices) if len(shape.indices) else DEGENERATE_CURVE
        with tempfile.TemporaryDirectory(prefix="natsim-") as folder:
            path = Path(folder) / "curves.txt"
            write_curve_file(path, control, segments)
            spec = {"type": "linearcurve", "filename": str(path), "bsdf": bsdf}
            if emitter is not None:
                spec["emitter"] = emitter
            return mi.load_dict(spec)
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(bsdf)
    if emitter is not None:
        props["emitter"] = mi.load_dict(emitter)
    buffers = _mesh_buffers(shape)
    mesh = mi.Mesh("mesh", len(buffers["vertex_positions"]) // 3, len(buffers["faces"]) // 3, props, shape.normals is not None, shape.uvs is not None)
    params = mi.traverse(mesh)
    float_array = type(params["vertex_positions"])
    for name, values in shape.attributes.items():
        mesh.add_attribute(name, values.shape[1], float_array(buffers[name]))
    _assign(params, "", {k: v for k, v in buffers.items() if k not in shape.attributes})
    params.update()
    return mesh


def _assign(params: Any, prefix: str, buffers: dict[str, Any]) -> None:
    """Set flat buffers on traversed parameters, in the array type the variant uses there
    (``mi.Float`` for JIT variants, ``drjit.scalar.ArrayXf`` for scalar); the caller calls
    ``params.update()``."""
    for name, values in buffers.items():
        key = prefix + name
        params[key] = values if isinstance(values, int) else type(params[key])(values)


def ground_shape(height: float, size: float, material: Any) -> ShapeData:
    half = size / 2
    v = np.array([[-half, height, -half], [half, height, -half], [half, height, half], [-half, height, half]], np.float32)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32) * (size / 2)
    return ShapeData("mesh", v, np.array([[0, 2, 1], [0, 3, 2]], np.int32), material, np.tile([0, 1, 0], (4, 1)).astype(np.float32), uv)


def build_scene(shapes: dict[str, ShapeData], view: View, render: C.RenderSettings, lights: list, base_dir: Path) -> Any:
    """Load the Mitsuba scene of one stage (camera, lights, integrator and every shape)."""
    mi = _mi()
    scene: dict[str, Any] = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": render.max_depth},
        "sensor": sensor_dict(view, render),
    }
    scene.update(light_dicts(lights, base_dir))
    try:
        for key, shape in shapes.items():
            scene[key] = make_shape(shape)
        return mi.load_dict(scene)
    except RuntimeError as exc:  # e.g. an environment map that is not an image
        raise ConfigError(f"Mitsuba could not build the scene: {str(exc).strip().splitlines()[-1]}") from None


def update_scene(params: Any, shapes: dict[str, ShapeData]) -> None:
    """Swap the buffers of every shape in place (counts may change; no recompilation)."""
    for key, shape in shapes.items():
        buffers = _curve_buffers(shape) if shape.kind == "curve" else _mesh_buffers(shape)
        _assign(params, f"{key}.", buffers)
    params.update()
