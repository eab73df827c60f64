"""Golden images of every example scene, and proof that the comparison catches what users see.

`pytest --update-golden` rewrites the references that are missing or failing.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from natsim.cli.golden import compare_images
from natsim.cli.outputs import read_png, write_png

from .conftest import GOLDEN, SCENES, render_pngs, small_scene, write_config

SCENE_FILES = sorted(SCENES.glob("*.yaml"))


def golden_stages(scene) -> str:
    """At most three stages of what the config selects: first, middle, last."""
    from natsim.cli.pipeline import SceneRun

    run = SceneRun(scene)
    chosen = run.select(scene.config.stages, "stages")
    picks = sorted({chosen[0], chosen[len(chosen) // 2], chosen[-1]})
    return ",".join(map(str, picks))


@pytest.mark.parametrize("config", SCENE_FILES, ids=[p.stem for p in SCENE_FILES])
def test_example_scene_matches_golden(config: Path, tmp_path: Path, update_golden: bool) -> None:
    scene = small_scene(config)
    images = render_pngs(scene, tmp_path, golden_stages(scene))
    folder = GOLDEN / config.stem
    failures = []
    for k, image in images.items():
        reference = folder / f"stage_{k:04d}.png"
        if not reference.is_file():
            if update_golden:
                write_png(reference, image)
                continue
            failures.append(f"{reference} is missing (run pytest --update-golden)")
            continue
        result = compare_images(reference.name, read_png(reference), image)
        if not result.passed:
            if update_golden:
                write_png(reference, image)
            else:
                failures.append(f"{config.stem}: {result.describe()}")
    assert not failures, "\n".join(failures)


PROBE = """\
scene: probe
seed: 5
render: {width: 96, height: 72, spp: 64}
camera: {position: [2.6, 1.6, 3.4], look_at: [0, 0.3, 0], fov: 40}
ground: true
objects:
  - name: pyramid
    generator: sierpinski_pyramid
    params: {iterations: 2}
    material: {type: diffuse, color: [0.8, 0.55, 0.2]}
  - name: flake
    generator: koch
    params: {iterations: 2}
    material: {type: diffuse, color: [0.2, 0.5, 0.9]}
    transform: {translate: [-1.4, 0.8, -0.6], scale: 0.6}
"""


@pytest.fixture(scope="module")
def probe_reference(tmp_path_factory: pytest.TempPathFactory):
    folder = tmp_path_factory.mktemp("probe")
    config = write_config(folder, PROBE)
    image = render_pngs(small_scene(config, width=96, spp=256), folder / "ref")[2]
    return config, image


def _render_variation(tmp_path: Path, config: Path, old: str = "", new: str = "", **render) -> object:
    config.with_name("variation.yaml").write_text(config.read_text().replace(old, new))
    scene = small_scene(config.with_name("variation.yaml"), width=96, spp=render.pop("spp", 256), **render)
    return render_pngs(scene, tmp_path, "2")[2]


def test_monte_carlo_noise_passes(probe_reference, tmp_path: Path) -> None:
    config, reference = probe_reference
    image = _render_variation(tmp_path, config, "seed: 5", "seed: 6")
    assert compare_images("noise", reference, image).passed


def test_scalar_variant_passes(probe_reference, tmp_path: Path) -> None:
    config, reference = probe_reference
    image = _render_variation(tmp_path, config, variant="scalar_rgb")
    result = compare_images("scalar", reference, image)
    assert result.passed, result.describe()


@pytest.mark.parametrize(
    "old,new",
    [
        ("position: [2.6, 1.6, 3.4]", "position: [2.9, 1.6, 3.1]"),  # moved camera
        ("transform: {translate: [-1.4, 0.8, -0.6], scale: 0.6}", "visible: false"),  # missing object
        ("color: [0.8, 0.55, 0.2]", "color: [0.3, 0.7, 0.25]"),  # wrong color
    ],
    ids=["moved-camera", "missing-object", "wrong-color"],
)
def test_visible_changes_fail(probe_reference, tmp_path: Path, old: str, new: str) -> None:
    config, reference = probe_reference
    assert old in config.read_text()
    image = _render_variation(tmp_path, config, old, new)
    result = compare_images("change", reference, image)
    assert not result.passed, result.describe()
