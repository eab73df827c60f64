"""The application's pipeline: stage selection, world transforms, the frame cache and resumed animations."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from natsim.cli.cache import stage_from_arrays, stage_to_arrays
from natsim.cli.pipeline import select_stages
from natsim.cli.yamlsource import ConfigError
from natsim.generators.geometry import Curves, Instances, Mesh, Part, Points, Stage, transform_stage, translate_rotate_scale

from .conftest import render_pngs, small_scene, write_config


@pytest.mark.parametrize(
    "spec,expected",
    [("all", [0, 1, 2, 3, 4]), ("last", [4]), ([3, 1, 3], [1, 3]), (2, [2]), ("0:5:2", [0, 2, 4]), ("1:", [1, 2, 3, 4]), ("-2:", [3, 4]), ("0,4", [0, 4]), ("3", [3])],
)
def test_stage_selection(spec, expected) -> None:
    assert select_stages(spec, 5, "stages") == expected


@pytest.mark.parametrize("spec", [[5], "7:9", "0:5:0", "a:b", True, "4:2"])
def test_bad_stage_selection(spec) -> None:
    with pytest.raises(ConfigError):
        select_stages(spec, 5, "stages")


def _every_kind() -> Stage:
    rng = np.random.default_rng(1)
    tri = Mesh(rng.random((3, 3)), [[0, 1, 2]], colors=rng.random((3, 3)))
    return Stage(
        4,
        (
            Part("m", tri),
            Part("c", Curves.from_polylines([rng.random((4, 3))], 0.1), "stem"),
            Part("p", Points(rng.random((5, 3)), 0.2, emission=rng.random((5, 3)), axes=rng.random((5, 3))), "fire"),
            Part("i", Instances(tri, np.stack([np.eye(4)] * 2)), "leaf"),
        ),
        {"born": 3, "counts": {"F": 2}},
        time=0.5,
    )


def test_cache_round_trip_keeps_every_array_bit_for_bit() -> None:
    stage = _every_kind()
    back = stage_from_arrays(stage_to_arrays(stage))
    assert (back.index, back.time, back.info, back.planar) == (stage.index, stage.time, stage.info, stage.planar)
    for a, b in zip(stage.parts, back.parts):
        assert (a.name, a.role, type(a.geometry)) == (b.name, b.role, type(b.geometry))
        for field in ("vertices", "faces", "colors", "points", "radii", "segments", "positions", "emission", "axes", "transforms"):
            if hasattr(a.geometry, field) and getattr(a.geometry, field) is not None:
                assert np.array_equal(getattr(a.geometry, field), getattr(b.geometry, field))


def test_transform_stage_moves_and_scales_every_kind() -> None:
    stage = _every_kind()
    m = translate_rotate_scale((1, 2, 3), (0, 90, 0), 2.0)
    moved = transform_stage(stage, m)
    expect = stage.parts[1].geometry.points @ m[:3, :3].T + m[:3, 3]
    assert np.allclose(moved.parts[1].geometry.points, expect, atol=1e-5)
    assert np.allclose(moved.parts[1].geometry.radii, 0.2)
    assert np.allclose(moved.parts[2].geometry.radii, 0.4)
    assert np.allclose(moved.parts[3].geometry.transforms[0], m)


BOX = """\
scene: box-anim
seed: 9
render: {width: 64, height: 64, spp: 8}
camera: {position: [3.0, 2.2, 4.2], look_at: [0, 0, 0], fov: 40}
objects:
  - name: particles
    generator: particles
    preset: bouncing-box
    params: {fps: 24, frames: 8}
"""


def test_resumed_animation_equals_one_run_and_updates_in_place(tmp_path: Path) -> None:
    config = write_config(tmp_path, BOX)
    whole = render_pngs(small_scene(config, width=64, spp=8), tmp_path / "whole", "0:8")
    manifest = json.loads((tmp_path / "whole" / "box-anim" / "manifest.json").read_text())
    assert manifest["scene_builds"] == {"box-anim": 1}, "frames after the first must not rebuild the scene"
    render_pngs(small_scene(config, width=64, spp=8), tmp_path / "parts", "0:4")
    cache = sorted((tmp_path / "parts" / "box-anim" / ".cache" / "particles").glob("*/frame_*.npz"))
    assert len(cache) == 4
    from natsim.cli.job import RenderOptions, render_scene

    render_scene(small_scene(config, width=64, spp=8), RenderOptions(out=tmp_path / "parts", stages="0:8", resume=True, progress=False, gif=False), lambda m: None)
    from natsim.cli.outputs import read_png

    for k in range(8):
        assert np.array_equal(read_png(tmp_path / "parts" / "box-anim" / f"stage_{k:04d}.png"), whole[k]), k
