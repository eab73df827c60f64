"""The frame cache of simulations: one compressed numpy file per frame, written atomically.

Frames are independent render tasks once simulated, so a render can be resumed or
split into shards without simulating twice.
"""
from __future__ import annotations

import dataclasses
import json
import zipfile
from pathlib import Path

import numpy as np

from natsim.generators.geometry import Curves, Instances, Mesh, Part, Points, Stage

from .outputs import atomic_path

KINDS = {"Mesh": Mesh, "Curves": Curves, "Points": Points, "Instances": Instances}


def stage_to_arrays(stage: Stage) -> dict[str, np.ndarray]:
    """A stage as named arrays plus one JSON header (``meta``)."""
    arrays: dict[str, np.ndarray] = {}
    parts = []
    for i, part in enumerate(stage.parts):
        g = part.geometry
        fields = {}
        if isinstance(g, Instances):
            for f in dataclasses.fields(Mesh):
                value = getattr(g.mesh, f.name)
                if value is not None:
                    arrays[f"p{i}.mesh.{f.name}"] = value
        for f in dataclasses.fields(g):
            value = getattr(g, f.name)
            if isinstance(value, np.ndarray):
                arrays[f"p{i}.{f.name}"] = value
                fields[f.name] = True
        parts.append({"name": part.name, "role": part.role, "kind": type(g).__name__, "fields": sorted(fields)})
    meta = {"index": stage.index, "time": stage.time, "planar": stage.planar, "info": stage.info, "parts": parts}
    arrays["meta"] = np.frombuffer(json.dumps(meta, default=float).encode(), dtype=np.uint8)
    return arrays


def stage_from_arrays(arrays: dict[str, np.ndarray]) -> Stage:
    meta = json.loads(bytes(arrays["meta"]).decode())
    parts = []
    for i, p in enumerate(meta["parts"]):
        values = {name: arrays[f"p{i}.{name}"] for name in p["fields"]}
        if p["kind"] == "Instances":
            mesh_fields = {f.name: arrays[f"p{i}.mesh.{f.name}"] for f in dataclasses.fields(Mesh) if f"p{i}.mesh.{f.name}" in arrays}
            values["mesh"] = Mesh(**mesh_fields)
        parts.append(Part(p["name"], KINDS[p["kind"]](**values), p["role"]))
    return Stage(meta["index"], tuple(parts), meta["info"], meta["time"], meta["planar"])


class FrameCache:
    """Frames of one simulation (keyed by its params and seed) under ``folder``."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder

    def path(self, k: int) -> Path:
        return self.folder / f"frame_{k:06d}.npz"

    def load(self, k: int) -> Stage | None:
        path = self.path(k)
        if not path.is_file():
            return None
        try:
            with np.load(path) as data:
                return stage_from_arrays({name: data[name] for name in data.files})
        except (OSError, ValueError, KeyError, zipfile.BadZipFile):
            return None  # a damaged cache file is simply simulated again

    def save(self, k: int, stage: Stage) -> None:
        with atomic_path(self.path(k)) as tmp:
            with open(tmp, "wb") as handle:
                np.savez_compressed(handle, **stage_to_arrays(stage))
