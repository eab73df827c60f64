"""Terrain benchmarks: diamond-square 4097², spectral and octave fBm, a 1025² terrain stage, erosion steps and droplets,
with the previous implementations of the amplitude, the colours and the vertex normals as same-run baselines.

Prints best-of-3 wall times, peak traced memory relative to the output, and the ratio to the
floor of writing the output once (np.full over a fresh array of the same size), measured in the same run.
Run: /work/venv/bin/python bench/bench_terrain.py
"""
from __future__ import annotations

import time
import tracemalloc

import numpy as np

from natsim.generators.geometry import vertex_normals
from natsim.generators.registry import Context, all_generators
from natsim.generators.terrain import heightfield, noise
from natsim.generators.terrain.surface import Palette, heightfield_mesh, terrain_colors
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


def full_plane_amplitude(n: int, hurst: float) -> np.ndarray:
    """Baseline (before): |f|^-(H+1) over the whole rfft half-plane, as complex64."""
    fy = np.fft.fftfreq(n, 1.0 / n).astype(np.float32)
    fx = np.arange(n // 2 + 1, dtype=np.float32)
    k2 = fy[:, None] ** 2 + fx[None, :] ** 2
    k2[0, 0] = 1.0
    return np.power(k2, np.float32(-(hurst + 1.0) / 2.0)).astype(np.complex64)


def sequential_colors(altitude: np.ndarray, up: np.ndarray, p: Palette, sea: float) -> np.ndarray:
    """Baseline (before): the palette layers as successive (N, 3) lerps."""
    slope = np.degrees(np.arccos(np.clip(up, -1.0, 1.0)))
    ss = lambda lo, hi, x: (lambda t: t * t * (3 - 2 * t))(np.clip((x - lo) / (hi - lo), 0, 1))
    c = np.tile(np.asarray(p.grass, np.float32), (len(altitude), 1))
    for color, w in [(p.alpine, ss(sea + 0.15, p.rock_line, altitude)),
                     (p.rock, ss(p.rock_line - 0.05, p.rock_line + 0.1, altitude)),
                     (p.rock, ss(p.rock_slope - 8, p.rock_slope + 8, slope)),
                     (p.sand, (1 - ss(sea + p.beach / 2, sea + p.beach, altitude)) * (1 - ss(25, 40, slope))),
                     (p.snow, ss(p.snow_line - 0.03, p.snow_line + 0.05, altitude) * (1 - ss(p.snow_slope - 10, p.snow_slope + 5, slope)))]:
        c = c + (np.asarray(color, np.float32) - c) * w[:, None]
    return np.clip(c, 0, 1)


def add_at_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Baseline (before): area-weighted vertex normals scattered with np.add.at."""
    v = v.astype(np.float64)
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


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
    t_amp, _ = best_of(lambda: spectrum.view(np.float32).reshape(4096, 2049, 2).__imul__(
        heightfield._amplitude(4096, 0.8, 1.0)[..., None]))
    t_old, _ = best_of(lambda: spectrum.__imul__(full_plane_amplitude(4096, 0.8)))
    print(f"  amplitude |f|^-(H+1): {t_amp * 1e3:.0f} ms (half plane, mirrored, real multiply) vs "
          f"{t_old * 1e3:.0f} ms before (full plane, complex multiply)")
    octaves = noise.octave_count(4097, 2.0, 2.0)
    t, _ = best_of(lambda: list(noise.fbm_octaves(4097, 0.8, 2.0, octaves, 2.0, rng)), 1)
    print(f"octave fBm 4097², {octaves} gradient-noise octaves (all partial sums kept): {t:.2f} s")
    t, _ = best_of(lambda: list(noise.ridged_multifractal(1025, 1.0, 2.0, 9, 2.0, 1.0, 2.0, rng)))
    print(f"ridged multifractal 1025², 9 octaves: {t * 1e3:.0f} ms")

    specs = all_generators()
    for name in ("diamond_square", "fbm"):
        spec = specs[name]
        params = spec.params(grid=1025, sea_level=0.3)
        def last_stage():
            *_, stage = spec.stages(params, np.random.default_rng(0), Context())
            return stage
        all_t, _ = best_of(last_stage, 2)
        print(f"{name} 1025² terrain, all 11 stages incl. meshes: {all_t:.3f} s")
    field = heightfield.diamond_square(10, 0.8, rng) * 1.0
    t, mesh = best_of(lambda: heightfield_mesh(field, 10.0, (field.min(), field.max()), Palette(), 0.3))
    t_field, _ = best_of(lambda: heightfield.diamond_square(10, 0.8, rng))
    print(f"1025² terrain: heightfield {t_field * 1e3:.0f} ms + mesh (normals, uvs, colours) {t * 1e3:.0f} ms, "
          f"{mesh.nbytes / 2**20:.0f} MiB")
    altitude, up = mesh.vertices[:, 1] / field.max(), mesh.normals[:, 1]
    t_new, _ = best_of(lambda: terrain_colors(altitude, up, Palette(), 0.3))
    t_old, _ = best_of(lambda: sequential_colors(altitude, up, Palette(), 0.3))
    print(f"  colours: {t_new * 1e3:.0f} ms (one blend product) vs {t_old * 1e3:.0f} ms before (sequential lerps)")
    v, f = mesh.vertices, mesh.faces
    t_new, _ = best_of(lambda: vertex_normals(v, f))
    t_old, _ = best_of(lambda: add_at_normals(v, f), 1)
    print(f"  vertex_normals of its 2.1 M faces: {t_new * 1e3:.0f} ms (bincount) vs {t_old * 1e3:.0f} ms before (np.add.at)")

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
