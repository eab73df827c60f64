"""Benchmark of the fractal generators: time, throughput and peak memory of the last stage.

Each vectorized generator is compared in the same run with the textbook loop it
replaces (a per-segment Koch recursion, a one-point-at-a-time chaos game), so the
ratio shows what the array formulation buys. Run: python bench/bench_fractals.py
"""
from __future__ import annotations

import math
import time
import tracemalloc
from typing import Callable

import numpy as np

from natsim.generators import fractals as F
from natsim.generators.registry import Context


def measure(fn: Callable[[], object], repeat: int = 3) -> tuple[float, float]:
    """Best wall time (s) over ``repeat`` runs and peak traced memory (MiB) of one run."""
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return best, peak / 2**20


def all_stages(name: str, **params) -> Callable[[], object]:
    spec = F.GENERATORS[name]
    p = spec.params(**params)
    return lambda: list(spec.stages(p, np.random.default_rng(0), Context()))


def koch_loop(iterations: int) -> list[tuple[float, float]]:
    """The textbook Koch snowflake: a Python loop over segments per iteration."""
    h = math.sqrt(3) / 2
    points = [(-0.5, -h / 3), (0.5, -h / 3), (0.0, 2 * h / 3), (-0.5, -h / 3)]
    c, s = 0.5, -h
    for _ in range(iterations):
        out = []
        for (ax, ay), (bx, by) in zip(points[:-1], points[1:]):
            dx, dy = (bx - ax) / 3, (by - ay) / 3
            p1 = (ax + dx, ay + dy)
            out += [(ax, ay), p1, (p1[0] + c * dx - s * dy, p1[1] + s * dx + c * dy), (ax + 2 * dx, ay + 2 * dy)]
        points = out + [points[-1]]
    return points


def chaos_game_loop(points: int, rng: np.random.Generator) -> np.ndarray:
    """Barnsley's chaos game, one point at a time (the classic formulation)."""
    linear, shift, probability = F._fern_maps(0.0)
    choices = np.searchsorted(np.cumsum(probability), rng.random(points), side="right").clip(max=3)
    out = np.empty((points, 2))
    x = np.zeros(2)
    for i, k in enumerate(choices):
        x = linear[k] @ x + shift[k]
        out[i] = x
    return out


def row(label: str, seconds: float, peak: float, amount: int, unit: str, baseline: float | None = None) -> None:
    ratio = f"  {baseline / seconds:7.1f}x vs loop" if baseline else ""
    print(f"{label:44s} {seconds * 1e3:9.1f} ms  {amount / seconds / 1e6:8.2f} M{unit}/s  peak {peak:8.1f} MiB{ratio}")


def main() -> None:
    print("fractal generators (all stages 0..n; best of 3)")
    n = 8
    vec, peak = measure(all_stages("koch", iterations=n, style="curve"))
    loop, loop_peak = measure(lambda: koch_loop(n), repeat=1)
    row(f"koch curve, n={n} ({3 * 4**n:,} segments)", vec, peak, 3 * 4**n, "seg", loop)
    row("  textbook per-segment loop", loop, loop_peak, 3 * 4**n, "seg")
    seconds, peak = measure(all_stages("koch", iterations=n, style="filled", depth=0.1))
    row(f"koch filled slab, n={n} ({5 * 4**n - 2:,} triangles)", seconds, peak, 5 * 4**n - 2, "tri")
    seconds, peak = measure(all_stages("sierpinski", iterations=10))
    row(f"sierpinski, n=10 ({3**10:,} triangles)", seconds, peak, 3**10, "tri")
    seconds, peak = measure(all_stages("sierpinski_pyramid", iterations=8))
    row(f"sierpinski pyramid, n=8 ({4**8:,} tetrahedra)", seconds, peak, 4**8, "tet")
    natural = F.TREE_PRESETS["natural"] | {"iterations": 14}
    seconds, peak = measure(all_stages("fractal_tree", **natural))
    tree = all_stages("fractal_tree", **natural)()[-1]
    row(f"fractal tree 'natural', n=14 ({tree.info['segments']:,} branches)", seconds, peak, tree.info["segments"], "seg")
    points, iterations = 200_000, 30
    seconds, peak = measure(all_stages("fern", points=points, iterations=iterations))
    applications = points * iterations
    loop, loop_peak = measure(lambda: chaos_game_loop(applications // 20, np.random.default_rng(0)), repeat=1)
    loop *= 20  # the loop ran on 1/20 of the map applications; it is linear in their number
    row(f"fern, {points:,} points x {iterations} iterations", seconds, peak, applications, "map", loop)
    row("  one-point chaos game (same applications)", loop, loop_peak, applications, "map")


if __name__ == "__main__":
    main()
