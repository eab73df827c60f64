"""Golden-image comparison: NVIDIA FLIP (mean and 99th percentile) plus a failing-pixel fraction.

The thresholds tolerate Monte Carlo noise and the llvm/scalar sampling difference,
but catch a moved camera, a missing object or a wrong color (tests/test_golden.py
shows each of the three is caught).
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import config as C
from .outputs import read_png, write_png
from .yamlsource import ConfigError

MAX_MEAN_FLIP = 0.04
MAX_P99_FLIP = 0.2
PIXEL_TOLERANCE = 0.15  # a pixel "fails" when its FLIP error exceeds this...
MAX_FAILING_FRACTION = 0.01  # ...and at most this fraction of pixels may fail


@dataclass(frozen=True)
class Comparison:
    name: str
    mean_flip: float
    p99_flip: float
    failing_fraction: float
    note: str = ""
    updated: bool = False

    @property
    def passed(self) -> bool:
        return self.updated or not self.note and self.mean_flip <= MAX_MEAN_FLIP and self.p99_flip <= MAX_P99_FLIP and self.failing_fraction <= MAX_FAILING_FRACTION

    def describe(self) -> str:
        verdict = "ok  " if self.passed else "FAIL"
        if self.updated:
            return f"new  {self.name}: reference written ({self.note or 'was missing'})"
        if self.note:
            return f"{verdict} {self.name}: {self.note}"
        return (
            f"{verdict} {self.name}: mean FLIP {self.mean_flip:.4f} (<= {MAX_MEAN_FLIP}), p99 {self.p99_flip:.3f} (<= {MAX_P99_FLIP}), "
            f"failing pixels {100 * self.failing_fraction:.2f}% (<= {100 * MAX_FAILING_FRACTION:.0f}%)"
        )


def compare_images(name: str, reference: np.ndarray, test: np.ndarray) -> Comparison:
    """FLIP statistics of ``test`` against ``reference`` (both 8-bit sRGB, same size)."""
    import flip_evaluator as flip

    if reference.shape != test.shape:
        return Comparison(name, 1.0, 1.0, 1.0, f"size {test.shape[1]}x{test.shape[0]} differs from the reference {reference.shape[1]}x{reference.shape[0]}")
    ref = reference.astype(np.float32) / 255
    img = test.astype(np.float32) / 255
    error, mean, _ = flip.evaluate(ref, img, "LDR", applyMagma=False)
    error = np.asarray(error, np.float32).reshape(ref.shape[:2] + (-1,))[..., 0]
    return Comparison(name, float(mean), float(np.percentile(error, 99)), float((error > PIXEL_TOLERANCE).mean()))


def check_scene(scene: C.Scene, golden: Path, out: Path | None, update: bool) -> list[Comparison]:
    """Render the stages the config selects at the references' size and compare each with its
    reference; a selected stage without a reference, or a reference of a stage the config does
    not select, fails too."""
    from .job import RenderOptions, render_scene
    from .pipeline import SceneRun

    references = sorted(golden.glob("stage_*.png"))
    if not references and not update:
        raise ConfigError(f"--golden: no reference images stage_*.png in {golden} (run with --update to create them).")
    selected = SceneRun(scene).select(scene.config.stages, scene.source.where(("stages",)))
    scene = _at_reference_size(scene, references)
    results = []
    with tempfile.TemporaryDirectory(prefix="natsim-check-") as tmp:
        root = out or Path(tmp)
        render_scene(scene, RenderOptions(out=root, stages=",".join(map(str, selected)), progress=False, gif=False), lambda m: None)
        for k in selected:
            name = f"stage_{k:04d}.png"
            test = read_png(root / scene.config.scene / name)
            result = _compare_with(golden / name, test)
            if update and not result.passed:
                write_png(golden / name, test)
                result = Comparison(name, result.mean_flip, result.p99_flip, result.failing_fraction, result.note or "was failing", updated=True)
            results.append(result)
    for path in references:
        if int(path.stem.split("_")[1]) not in selected:
            results.append(Comparison(path.name, 1.0, 1.0, 1.0, "a reference for a stage the config does not select"))
    return results


def _compare_with(reference: Path, test: np.ndarray) -> Comparison:
    if not reference.is_file():
        return Comparison(reference.name, 1.0, 1.0, 1.0, "no reference image")
    try:
        expected = read_png(reference)
    except (OSError, ValueError) as exc:
        return Comparison(reference.name, 1.0, 1.0, 1.0, f"cannot read the reference ({exc})")
    return compare_images(reference.name, expected, test)


def _at_reference_size(scene: C.Scene, references: list[Path]) -> C.Scene:
    if not references:
        return scene
    height, width = read_png(references[0]).shape[:2]
    render = scene.config.render.model_copy(update={"width": width, "height": height, "formats": ["png"]})
    return C.Scene(scene.source, scene.config.model_copy(update={"render": render}), scene.objects)
