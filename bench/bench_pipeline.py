"""natsim's pipeline overhead: `natsim render` of a scene against Mitsuba's own `mi.render`
of the same scene in the same process, and llvm_ad_rgb against scalar_rgb.

    python bench/bench_pipeline.py [CONFIG] [--stages N]

Prints seconds per stage and the ratios (aim: natsim / mitsuba <= 1.10).
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def natsim_seconds(config: Path, variant: str, stages: str, repeats: int) -> tuple[float, list[float]]:
    """Wall time of the whole `render_scene` (generation, scene, render, files), and per-stage render times."""
    from natsim.cli.config import load_scene
    from natsim.cli.job import RenderOptions, render_scene

    scene = load_scene(config)
    scene = type(scene)(scene.source, scene.config.model_copy(update={"render": scene.config.render.model_copy(update={"variant": variant})}), scene.objects)
    times = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            manifest = render_scene(scene, RenderOptions(out=Path(out), stages=stages, progress=False, gif=False), lambda m: None)
            times.append(time.perf_counter() - start)
    renders = [r["seconds"]["render"] for r in manifest["stages"]]
    return min(times), renders


def mitsuba_seconds(config: Path, variant: str, stages: str, repeats: int) -> float:
    """The same scenes as plain Mitsuba dicts, each loaded with load_dict and rendered with mi.render."""
    import mitsuba as mi

    from natsim.cli.assemble import build_scene
    from natsim.cli.config import load_scene
    from natsim.cli.job import iterate_scene, scene_setup, world_shapes
    from natsim.cli.pipeline import SceneRun

    mi.set_variant(variant)
    scene = load_scene(config)
    run = SceneRun(scene)
    selected = run.select(stages, "stages")
    worlds = [w for w in iterate_scene(run, selected[-1]) if w.index in selected]
    view, lights, ground = scene_setup(scene.config, worlds[-1])
    shapes = [world_shapes(scene.config, w, None, ground, view.position) for w in worlds]
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for s in shapes:
            mi_scene = build_scene(s, view, scene.config.render, lights, scene.base_dir)
            mi.render(mi_scene, spp=scene.config.render.spp, seed=0).numpy()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", nargs="?", default=str(ROOT / "scenes" / "koch.yaml"))
    parser.add_argument("--stages", default="all")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    config = Path(args.config)
    print(f"scene: {config}  stages: {args.stages}  (best of {args.repeats}, after one warm-up run of each)")
    totals = {}
    for variant in ("llvm_ad_rgb", "scalar_rgb"):
        mitsuba_seconds(config, variant, args.stages, 1)  # warm-up: kernels compiled once per process
        natsim_seconds(config, variant, args.stages, 1)
        mitsuba = mitsuba_seconds(config, variant, args.stages, args.repeats)
        natsim, per_stage = natsim_seconds(config, variant, args.stages, args.repeats)
        totals[variant] = natsim
        print(f"{variant:12s} mitsuba load_dict+render {mitsuba:7.3f} s | natsim render {natsim:7.3f} s (mean render per stage {statistics.fmean(per_stage):.3f} s) | natsim/mitsuba {natsim / mitsuba:5.2f}")
    print(f"scalar/llvm time of natsim render: {totals['scalar_rgb'] / totals['llvm_ad_rgb']:.2f}x")


if __name__ == "__main__":
    main()
