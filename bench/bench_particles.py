"""Particle-system benchmark: one step of 1 M particles (gravity, drag, ground plane, aging), numpy vs drjit,
and the per-frame simulation time of every preset.

Run: /work/venv/bin/python bench/bench_particles.py [--particles 1000000] [--repeat 20]
Prints figures only; nothing here asserts a time.
"""
from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

from natsim.generators.particles import PRESETS, ParticleParams
from natsim.generators.particles.collisions import Colliders
from natsim.generators.particles.dynamics import Dynamics
from natsim.generators.particles.simulate import Simulation
from natsim.generators.particles.state import F32, ParticleState
from natsim.generators.registry import Context

STEP = dict(fps=24, substeps=4, drag=0.3, collisions={"planes": [{"restitution": 0.5, "friction": 0.2}]})


def random_state(n: int, params: ParticleParams, seed: int = 0) -> ParticleState:
    """n particles spread over a 4 m cube above the ground, moving in random directions."""
    rng = np.random.default_rng(seed)
    sim = Simulation(params, rng, Context())
    mass = np.ones(n, F32)
    return ParticleState(
        position=rng.uniform(-2, 2, (3, n)).astype(F32) + np.array([[0], [2], [0]], F32),
        velocity=rng.normal(0, 2, (3, n)).astype(F32), age=np.zeros(n, F32),
        lifetime=rng.uniform(1, 3, n).astype(F32), size=np.full(n, 0.01, F32), color=np.ones((3, n), F32),
        opacity=np.ones(n, F32), glow=np.zeros(n, F32), mass=mass, start=np.zeros((3, n), F32),
        **sim._drag_factors(mass))


def time_calls(step, repeat: int) -> float:
    """Median wall time of ``step()`` in milliseconds, after two warm-up calls."""
    for _ in range(2):
        step()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        step()
        times.append(time.perf_counter() - t)
    return float(np.median(times)) * 1e3


def bench_numpy(n: int, repeat: int) -> float:
    """The generator's own substep: Dynamics.accelerate + move + plane collision + the lifetime test."""
    params = ParticleParams(**STEP)
    state = random_state(n, params)
    dynamics, colliders = Dynamics(params, np.random.default_rng(0)), Colliders(params.collisions, Context())
    dt = 1 / (params.fps * params.substeps)

    def step() -> None:
        dynamics.accelerate(state, 0.0, dt)
        dynamics.move(state, dt)
        colliders.apply(state.position, state.velocity)
        np.less(state.age, state.lifetime)

    return time_calls(step, repeat)


def bench_drjit(n: int, repeat: int) -> float | None:
    """The same substep written for drjit's LLVM backend (evaluated each step); None if LLVM is unusable here."""
    from natsim.generators.jit import llvm_usable

    if not llvm_usable():
        return None
    import drjit as dr
    from drjit.llvm import Array3f, Float

    params = ParticleParams(**STEP)
    s = random_state(n, params)
    dt = 1 / (params.fps * params.substeps)
    e, mu = 0.5, 0.2
    g = Array3f(*params.gravity)
    pos, vel, age = Array3f(s.position), Array3f(s.velocity), Float(s.age)
    life, damping, drive = Float(s.lifetime), Float(s.damping), Float(s.drive)

    def step() -> None:
        nonlocal pos, vel, age
        v = vel * damping + g * drive
        p = pos + v * dt
        hit = p.y < 0
        vn = dr.minimum(v.y, 0)
        tangential = dr.norm(Array3f(v.x, 0, v.z))
        keep = dr.maximum(0, 1 - mu * (1 + e) * -vn / dr.maximum(tangential, 1e-9))
        vel = dr.select(hit, Array3f(v.x * keep, v.y - (1 + e) * vn, v.z * keep), v)
        pos = dr.select(hit, Array3f(p.x, -e * p.y, p.z), p)
        age = age + dt
        alive = age < life
        dr.eval(pos, vel, age, alive)
        dr.sync_thread()

    return time_calls(step, repeat)


def bench_presets() -> list[tuple[str, int, float, int, float]]:
    """(preset, frames, ms per frame, peak live particles, peak traced MiB) over 120 frames of each preset."""
    rows = []
    for name, preset in PRESETS.items():
        params = ParticleParams(**dict(preset, frames=120))
        tracemalloc.start()
        t = time.perf_counter()
        peak_points = max(s.info["points"] for s in Simulation(params, np.random.default_rng(1), Context()).frames())
        elapsed = time.perf_counter() - t
        peak_bytes = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        frames = params.frames + int(round(params.preroll * params.fps))  # every simulated frame
        rows.append((name, frames, elapsed / frames * 1e3, peak_points, peak_bytes / 2**20))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    n = args.particles
    numpy_ms = bench_numpy(n, args.repeat)
    print(f"one substep, {n:,} particles (gravity, drag, ground plane with friction, aging):")
    print(f"  numpy (the generator's path): {numpy_ms:7.2f} ms  ({n / numpy_ms / 1e3:6.1f} M particles/s)")
    drjit_ms = bench_drjit(n, args.repeat)
    if drjit_ms is None:
        print("  drjit LLVM: not usable here")
    else:
        print(f"  drjit LLVM (same step):       {drjit_ms:7.2f} ms  ratio numpy/drjit = {numpy_ms / drjit_ms:.2f}")
    print("presets, 120 frames each plus their pre-roll (time per simulated frame):")
    print(f"  {'preset':13s} {'ms/frame':>9s} {'peak alive':>11s} {'peak MiB':>9s}")
    for name, _frames, ms, peak, mib in bench_presets():
        print(f"  {name:13s} {ms:9.2f} {peak:11,d} {mib:9.1f}")


if __name__ == "__main__":
    main()
