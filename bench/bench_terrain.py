"""Terrain benchmarks: diamond-square 4097², spectral fBm 4096², a 1025² terrain stage, erosion steps and droplets.

Prints best-of-3 wall times, peak traced memory relative to the output, and the ratio to the
floor of writing the output once (np.full over a fresh array of the same size), measured in the same run.
Run: /work/venv/bin/python bench/bench_terrain.py
"""
from __future__ import annotations

import time
import tracemalloc

import numpy as np

from natsim.generators.registry import Context, all_generators
from natsim.generators.terrain import heightfield
from natsim.generators.terrain.droplets import erode_droplets
from natsim.generators.terrain.erosion import Erosion, HydraulicState, hydraulic_step, thermal_step


def best_of(fn, repeat: int = 3) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def peak_ratio(fn) -> float:
    tracemalloc.start()
    out = fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / out.nbytes


def main() -> None:
    rng = np.random.default_rng(1)
    floor_ds, _ = best_of(lambda: np.full((4097, 4097), 1.0, dtype=np.float32))
    t, h = best_of(lambda: heightfield.diamond_square(12, 0.8, rng))
    print(f"diamond-square 4097² float32: {t:.3f} s ({h.size / t / 1e6:.0f} M heights/s), "
          f"peak {peak_ratio(lambda: heightfield.diamond_square(12, 0.8, rng)):.2f}x output, "
          f"{t / floor_ds:.0f}x the {floor_ds * 1e3:.0f} ms write floor")
    t, h = best_of(lambda: heightfield.diamond_square(12, 0.8, rng, gaussian=True))
    print(f"diamond-square 4097² gaussian offsets: {t:.3f} s")
    floor_fbm, _ = best_of(lambda: np.full((4096, 4096), 1.0, dtype=np.float32))
    t_spec, spectrum = best_of(lambda: heightfield.fbm_spectrum(12, 0.8, rng))
    t_fft, _ = best_of(lambda: np.fft.irfft2(spectrum))
    t, h = best_of(lambda: heightfield.fbm(12, 0.8, rng))
    print(f"fBm 4096² float32: {t:.3f} s (spectrum {t_spec:.3f} s + irfft2 {t_fft:.3f} s), "
          f"peak {peak_ratio(lambda: heightfield.fbm(12, 0.8, rng)):.2f}x output, {t / floor_fbm:.0f}x the write floor")

    specs = all_generators()
    for name in ("diamond_square", "fbm"):
        spec = specs[name]
        params = spec.params(grid=1025, sea_level=0.3)
        def last_stage():
            *_, stage = spec.stages(params, np.random.default_rng(0), Context())
            return stage
        all_t, _ = best_of(last_stage, 2)
        print(f"{name} 1025² terrain, all 11 stages incl. meshes: {all_t:.3f} s")
    from natsim.generators.terrain.surface import heightfield_mesh, Palette
    field = heightfield.diamond_square(10, 0.8, rng) * 1.0
    t, mesh = best_of(lambda: heightfield_mesh(field, 10.0, (field.min(), field.max()), Palette(), 0.3))
    t_field, _ = best_of(lambda: heightfield.diamond_square(10, 0.8, rng))
    print(f"1025² terrain: heightfield {t_field * 1e3:.0f} ms + mesh (normals, uvs, colours) {t * 1e3:.0f} ms, "
          f"{mesh.nbytes / 2**20:.0f} MiB")

    h = heightfield.fbm_level(heightfield.fbm_spectrum(9, 0.8, rng), 9).astype(np.float64) * 0.3
    cell = 10 / 512
    t, _ = best_of(lambda: thermal_step(h, cell, 30.0, 0.5))
    print(f"thermal erosion 513²: {t * 1e3:.1f} ms/step")
    state, p = HydraulicState(h.shape), Erosion(type="hydraulic")
    t, _ = best_of(lambda: hydraulic_step(h, state, cell, p))
    print(f"hydraulic erosion 513²: {t * 1e3:.1f} ms/step")
    h257 = h[::2, ::2] / (2 * cell)
    drops = Erosion(type="droplets", lifetime=60, evaporation=0.05, inertia=0.2)
    t, _ = best_of(lambda: erode_droplets(h257, np.random.default_rng(0), 20000, drops, h257.size // 32))
    print(f"droplet erosion 257²: {20000 * drops.lifetime / t / 1e6:.2f} M droplet-steps/s (20 000 drops in {t:.2f} s)")


if __name__ == "__main__":
    main()
