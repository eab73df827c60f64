"""Shared fixtures: the --update-golden option and small in-process renders."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"
GOLDEN = Path(__file__).resolve().parent / "golden"
GOLDEN_WIDTH = 96
GOLDEN_SPP = 256


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--update-golden", action="store_true", help="rewrite golden images that are missing or failing")


@pytest.fixture
def update_golden(request: pytest.FixtureRequest) -> bool:
    return bool(request.config.getoption("--update-golden"))


def small_scene(path: Path, width: int = GOLDEN_WIDTH, spp: int = GOLDEN_SPP, **render_changes):
    """A scene loaded from ``path`` with a small image (aspect ratio kept) and ``render_changes``."""
    from natsim.cli.config import Scene, load_scene

    scene = load_scene(path)
    r = scene.config.render
    height = max(8, round(width * r.height / r.width))
    render = r.model_copy(update={"width": width, "height": height, "spp": spp, "formats": ["png"], **render_changes})
    return Scene(scene.source, scene.config.model_copy(update={"render": render}), scene.objects)


def render_pngs(scene, out: Path, stages=None) -> dict[int, np.ndarray]:
    """Render ``scene`` into ``out`` and return its PNGs by stage index."""
    from natsim.cli.job import RenderOptions, render_scene
    from natsim.cli.outputs import read_png

    manifest = render_scene(scene, RenderOptions(out=out, stages=stages, progress=False, gif=False), lambda m: None)
    folder = out / scene.config.scene
    return {k: read_png(folder / f"stage_{k:04d}.png") for k in manifest["stages_selected"]}


def write_config(folder: Path, text: str, name: str = "scene.yaml") -> Path:
    path = folder / name
    path.write_text(text)
    return path
