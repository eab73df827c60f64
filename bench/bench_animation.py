"""Cost of an animation: frame 1 (scene build and kernel compilation) against frames 2..N
(buffers updated in place), with the simulation time per frame.

    python bench/bench_animation.py [CONFIG] [--frames 120] [--width 320] [--height 240] [--spp 16]
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", nargs="?", default=str(ROOT / "scenes" / "fire.yaml"))
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--spp", type=int, default=16)
    args = parser.parse_args()

    from natsim.cli.config import Scene, load_scene
    from natsim.cli.job import RenderOptions, render_scene

    scene = load_scene(args.config)
    render = scene.config.render.model_copy(update={"width": args.width, "height": args.height, "spp": args.spp})
    animation = scene.config.animation.model_copy(update={"frames": args.frames})
    plans = tuple(p if not p.spec.animated else type(p)(p.config, p.spec, p.params.model_copy(update={"frames": args.frames}), p.index) for p in scene.objects)
    scene = Scene(scene.source, scene.config.model_copy(update={"render": render, "animation": animation}), plans)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        manifest = render_scene(scene, RenderOptions(out=Path(out), stages=f"0:{args.frames}", progress=False, gif=False), lambda m: None)
        total = time.perf_counter() - start
    records = [r["seconds"] for r in manifest["stages"]]
    first, rest = records[0], records[1:]

    def cost(r: dict) -> float:
        return r["generate"] + r["scene"] + r["render"] + r["write"]

    print(f"{args.config}: {args.frames} frames at {args.width}x{args.height}, {args.spp} spp, {manifest['variant']}; scene builds: {manifest['scene_builds']}")
    print(f"total {total:.1f} s (setup {manifest['setup_seconds']:.2f} s: framing, lights, ground)")
    for name in ("generate", "scene", "render", "write"):
        print(f"  {name:9s} frame 1 {first[name]:7.3f} s | frames 2..N mean {statistics.fmean(r[name] for r in rest):7.3f} s")
    print(f"frame 2..N cost / frame 1 cost: {statistics.fmean(cost(r) for r in rest) / cost(first):.2f}")


if __name__ == "__main__":
    main()
