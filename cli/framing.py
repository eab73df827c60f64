"""Automatic camera framing and the default light rig, from the scene's bounding box."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import config as C


@dataclass(frozen=True)
class View:
    position: np.ndarray
    look_at: np.ndarray
    up: np.ndarray
    fov: float  # degrees, along the smaller image axis


THREE_QUARTER = np.array([0.75, 0.55, 1.0])
THREE_QUARTER_LOW = np.array([0.75, 0.32, 1.0])  # wide flat scenes (terrain): keep the horizon in view
TOP = np.array([0.0, 1.0, 0.02])


def frame(camera: C.Camera, bbox: np.ndarray | None, planar: bool) -> View:
    """The camera of the config, with whatever it leaves out chosen to frame ``bbox``.

    Flat 2-D figures (all stages planar in XY) get a front view; everything else a
    3/4 view from above. The distance fits the bounding sphere in the field of view.
    """
    if bbox is None:
        bbox = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    centre = bbox.mean(axis=0)
    radius = max(float(np.linalg.norm(bbox[1] - bbox[0])) / 2, 1e-3)
    look_at = np.asarray(camera.look_at, float) if camera.look_at is not None else centre
    up = np.asarray(camera.up, float)
    if camera.position is not None:
        return View(np.asarray(camera.position, float), look_at, up, camera.fov)
    view = camera.view if camera.view != "auto" else ("front" if planar else "three_quarter")
    extent = bbox[1] - bbox[0]
    flat = extent[1] < 0.35 * max(extent[0], extent[2])
    direction = {"front": np.array([0.0, 0.0, 1.0]), "three_quarter": THREE_QUARTER_LOW if flat else THREE_QUARTER, "top": TOP}[view]
    direction = direction / np.linalg.norm(direction)
    if planar and view == "front":
        half = (bbox[1] - bbox[0])[:2].max() / 2  # a flat figure: fit its extent, not its sphere
        radius = max(float(half), 1e-3)
        distance = radius * camera.margin / math.tan(math.radians(camera.fov) / 2) + (bbox[1, 2] - bbox[0, 2]) / 2
    else:
        distance = radius * camera.margin / math.sin(math.radians(camera.fov) / 2)
    return View(look_at + direction * distance, look_at, up, camera.fov)


def default_lights(planar: bool) -> list:
    """A soft sky fill and a warm key sun from the upper left (front-lit for flat figures)."""
    sun = (-0.4, -0.5, -1.0) if planar else (-0.6, -1.0, -0.45)
    return [
        C.ConstantLight(type="constant", radiance=(0.22, 0.24, 0.28)),
        C.DirectionalLight(type="directional", direction=sun, irradiance=(3.2, 3.0, 2.7)),
    ]


def ground_height(ground: C.Ground, bbox: np.ndarray | None) -> tuple[float, float]:
    """(height, size) of the ground plane: under the lowest point, wide enough to reach the horizon."""
    if bbox is None:
        bbox = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    height = ground.height if ground.height is not None else float(bbox[0, 1])
    size = ground.size if ground.size is not None else 1000 * float(np.max(bbox[1] - bbox[0]))  # reaches the horizon
    return height, max(size, 1.0)
