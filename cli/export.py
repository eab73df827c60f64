"""`natsim export`: each stage's geometry through trimesh (PLY/OBJ/GLB), or the scene as Mitsuba XML.

Mitsuba's XML references meshes as PLY files; those are written with float RGB
vertex colors (Mitsuba reads trimesh's uchar colors unscaled) and curves as
Mitsuba's text curve files.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from natsim.generators.geometry import Curves, Instances, Mesh, Points, merge_instances

from . import config as C
from .assemble import light_dicts, sensor_dict, write_curve_file
from .job import iterate_scene, output_dir, scene_setup, world_shapes
from .materials import bsdf_dict, emitter_dict
from .outputs import atomic_path
from .pipeline import SceneRun
from .render import activate, choose_variant
from .shapes import points_to_mesh


def curves_to_mesh(curves: Curves, sides: int = 6) -> Mesh:
    """Tubes around each segment (for formats without curves), ``sides`` quads per segment."""
    a = curves.points[curves.segments].astype(np.float64)
    b = curves.points[curves.segments + 1].astype(np.float64)
    ra, rb = curves.radii[curves.segments], curves.radii[curves.segments + 1]
    axis = b - a
    axis /= np.maximum(np.linalg.norm(axis, axis=1, keepdims=True), 1e-12)
    helper = np.where(np.abs(axis[:, [1]]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(axis, helper)
    u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
    v = np.cross(axis, u)
    angles = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.cos(angles)[None, :, None] * u[:, None] + np.sin(angles)[None, :, None] * v[:, None]  # (S, sides, 3)
    vertices = np.concatenate([a[:, None] + ra[:, None, None] * ring, b[:, None] + rb[:, None, None] * ring], axis=1)
    i = np.arange(sides)
    j = (i + 1) % sides
    quad = np.concatenate([np.stack([i, j, sides + j], 1), np.stack([i, sides + j, sides + i], 1)])
    faces = quad[None] + (np.arange(len(a)) * 2 * sides)[:, None, None]
    normals = np.concatenate([ring, ring], axis=1)
    return Mesh(vertices.reshape(-1, 3), faces.reshape(-1, 3), normals.reshape(-1, 3))


def part_mesh(geometry: Any) -> Mesh:
    """Any part geometry as one triangle mesh."""
    if isinstance(geometry, Mesh):
        return geometry
    if isinstance(geometry, Instances):
        return merge_instances(geometry)
    if isinstance(geometry, Points):
        mesh, attributes = points_to_mesh(geometry)
        return Mesh(mesh.vertices, mesh.faces, mesh.normals, None, attributes.get("vertex_color"))
    return curves_to_mesh(geometry)


def write_ply(path: Path, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray | None = None, uvs: np.ndarray | None = None, colors: np.ndarray | None = None) -> None:
    """Binary little-endian PLY with float attributes (as Mitsuba's PLY loader expects them)."""
    columns = [("x", vertices[:, 0]), ("y", vertices[:, 1]), ("z", vertices[:, 2])]
    if normals is not None:
        columns += [("nx", normals[:, 0]), ("ny", normals[:, 1]), ("nz", normals[:, 2])]
    if uvs is not None:
        columns += [("u", uvs[:, 0]), ("v", uvs[:, 1])]
    if colors is not None:
        columns += [("r", colors[:, 0]), ("g", colors[:, 1]), ("b", colors[:, 2])]
    vertex = np.empty(len(vertices), dtype=[(name, "<f4") for name, _ in columns])
    for name, values in columns:
        vertex[name] = values
    face = np.empty(len(faces), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face["n"], face["i"] = 3, faces
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(vertices)}"]
    header += [f"property float {name}" for name, _ in columns]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header"]
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(("\n".join(header) + "\n").encode())
            handle.write(vertex.tobytes())
            handle.write(face.tobytes())


def export_scene(scene: C.Scene, fmt: str, out: Path, stages: str | None) -> list[Path]:
    run = SceneRun(scene)
    folder = output_dir(out, scene.config.scene) / "export"
    origin = "--stages" if stages is not None else scene.source.where(("stages",))
    selected = run.select(stages if stages is not None else scene.config.stages, origin)
    if fmt == "xml":
        return _export_xml(scene, run, folder, selected)
    import trimesh

    written = []
    for world in iterate_scene(run, selected[-1]):
        if world.index not in selected:
            continue
        for obj in scene.config.objects:
            stage = world.by_object[obj.name]
            meshes = [part_mesh(p.geometry) for p in stage.parts]
            tm = trimesh.Scene()
            for part, mesh in zip(stage.parts, meshes):
                colors = None if mesh.colors is None else np.clip(np.round(mesh.colors * 255), 0, 255).astype(np.uint8)
                tm.add_geometry(trimesh.Trimesh(mesh.vertices, mesh.faces, vertex_normals=mesh.normals, vertex_colors=colors, process=False), geom_name=part.name)
            path = folder / obj.name / f"stage_{world.index:04d}.{fmt}"
            data = tm.export(file_type=fmt) if fmt == "glb" else (tm.to_geometry() if len(meshes) > 1 else tm.dump()[0]).export(file_type=fmt)
            with atomic_path(path) as tmp:
                tmp.write_bytes(data if isinstance(data, bytes) else data.encode())
            written.append(path)
    return written


def _export_xml(scene: C.Scene, run: SceneRun, folder: Path, selected: list[int]) -> list[Path]:
    """One self-contained Mitsuba XML per stage, meshes as PLY files beside it."""
    import mitsuba as mi

    cfg = scene.config
    variant, _ = choose_variant(cfg.render.variant, scene.source.where(("render", "variant")))
    activate(variant)
    worlds = [w for w in iterate_scene(run, selected[-1]) if w.index in selected]
    view, lights, ground = scene_setup(cfg, worlds[-1])
    written = []
    for world in worlds:
        shapes = world_shapes(cfg, world, None, ground, view.position)
        doc: dict[str, Any] = {"type": "scene", "integrator": {"type": "path", "max_depth": cfg.render.max_depth}, "sensor": sensor_dict(view, cfg.render)}
        doc.update(light_dicts(lights, scene.base_dir))
        for key, shape in shapes.items():
            relative = f"meshes/stage_{world.index:04d}/{key}.{'ply' if shape.kind == 'mesh' else 'txt'}"
            if shape.kind == "mesh":
                write_ply(folder / relative, shape.positions, shape.indices, shape.normals, shape.uvs, shape.attributes.get("vertex_color"))
                entry: dict[str, Any] = {"type": "ply", "filename": relative, "face_normals": shape.normals is None}
            else:
                (folder / relative).parent.mkdir(parents=True, exist_ok=True)
                write_curve_file(folder / relative, shape.positions, shape.indices)
                entry = {"type": "linearcurve", "filename": relative}
            bsdf = bsdf_dict(shape.material, "vertex_color" in shape.attributes)
            entry["bsdf"] = bsdf
            emitter = emitter_dict(shape.material, False)
            if emitter is not None:
                entry["emitter"] = emitter
            doc[key] = entry
        path = folder / f"stage_{world.index:04d}.xml"
        state = mi.parser.parse_dict(mi.parser.ParserConfig(variant), doc)
        with atomic_path(path) as tmp:
            mi.parser.write_file(state, str(tmp))
        written.append(path)
    return written
