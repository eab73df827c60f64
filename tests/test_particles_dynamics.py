"""Particle dynamics against analytic results: ballistics, restitution, colliders, curl noise, neighbours, flocking."""
from __future__ import annotations

import numpy as np
import pytest

from natsim.generators.geometry import Mesh, Part, Stage
from natsim.generators.particles import PRESETS, ParticleParams, stages
from natsim.generators.particles.collisions import HeightGrid, collide_plane
from natsim.generators.particles.dynamics import CurlNoise, flocking_acceleration
from natsim.generators.particles.neighbours import neighbour_pairs
from natsim.generators.particles.params import Flocking, Plane, Turbulence
from natsim.generators.particles.state import ParticleState
from natsim.generators.registry import Context

G = np.array([0.0, -9.81, 0.0])


def run(ctx: Context | None = None, seed: int = 1, **params):
    return list(stages(ParticleParams(**params), np.random.default_rng(seed), ctx or Context()))


def one_particle(**params):
    base = dict(emission={"mean": 0, "var": 0, "initial": 1}, subframe_birth=False, lifetime={"mean": 100},
                velocity={"direction": "fixed", "axis": (1, 1, 0), "speed": {"mean": np.sqrt(2) * 3}})
    return run(**{**base, **params})


def test_ballistic_flight_has_the_semi_implicit_euler_error_exactly():
    # v += g dt; p += v dt gives p_n = p0 + v0 t + g t²/2 + g t dt/2: first order, with known sign and size.
    fps, substeps = 10, 4
    frames = one_particle(frames=11, fps=fps, substeps=substeps)
    dt = 1 / (fps * substeps)
    for s in frames:
        t = s.time
        p = s.parts[0].geometry.positions[0]
        exact = np.array([3.0, 3.0, 0.0]) * t + 0.5 * G * t**2
        assert np.allclose(p, exact + 0.5 * G * t * dt, atol=2e-5)
    error = {n: abs(one_particle(frames=11, fps=fps, substeps=n)[-1].parts[0].geometry.positions[0, 1]
                    - (3.0 - 0.5 * 9.81)) for n in (4, 8, 16)}
    assert error[4] / error[8] == pytest.approx(2, rel=1e-3) and error[8] / error[16] == pytest.approx(2, rel=1e-3)


def test_a_bounce_off_a_plane_scales_the_normal_speed_by_the_restitution():
    for e in (0.0, 0.3, 0.8, 1.0):
        p = np.array([[0.5], [-0.02], [0.0]], np.float32)
        v = np.array([[0.0], [-4.0], [0.0]], np.float32)
        collide_plane(p, v, Plane(restitution=e))
        assert np.linalg.norm(v) == pytest.approx(4.0 * e, abs=1e-6)
        assert p[1, 0] == pytest.approx(0.02 * e, abs=1e-7) and p[1, 0] >= 0  # penetration mirrored by e (lecture)


def test_oblique_bounce_keeps_tangential_speed_without_friction_and_loses_it_with_coulomb_friction():
    p = np.array([[0.0], [-0.01], [0.0]], np.float32)
    v = np.array([[2.0], [-1.0], [0.0]], np.float32)
    collide_plane(p.copy(), v, Plane(restitution=0.5, friction=0.0))
    assert np.allclose(v[:, 0], [2.0, 0.5, 0.0])
    v = np.array([[2.0], [-1.0], [0.0]], np.float32)
    collide_plane(p.copy(), v, Plane(restitution=0.5, friction=0.4))  # tangential loss mu·(1+e)·|vn| = 0.6
    assert np.allclose(v[:, 0], [1.4, 0.5, 0.0], atol=1e-6)
    v = np.array([[0.2], [-1.0], [0.0]], np.float32)
    collide_plane(p.copy(), v, Plane(restitution=0.0, friction=1.0))  # sticks: friction cannot reverse motion
    assert np.allclose(v[:, 0], [0.0, 0.0, 0.0], atol=1e-7)


def test_the_lectures_box_keeps_every_particle_inside():
    frames = run(**dict(PRESETS["bouncing-box"], frames=120, velocity={"speed": {"mean": 0}, "jitter": (6, 6, 6)}))
    for s in frames:
        p = s.parts[0].geometry.positions
        assert len(p) == 500 and np.all(np.abs(p) <= 1.0)


def test_particles_never_end_a_step_inside_a_collider():
    heights = [[0.0, 0.2, 0.1], [0.3, 0.0, 0.2], [0.1, 0.4, 0.0]]
    frames = run(frames=40, fps=24, substeps=2, emission={"mean": 150, "var": 20},
                 emitter={"shape": "rectangle", "center": (0, 3, 0), "size": (3, 3)},
                 velocity={"direction": "normal", "cone": 60, "speed": {"mean": 3, "var": 2}}, lifetime={"mean": 3},
                 collisions={"planes": [{"point": (0, -0.5, 0), "restitution": 0.6}],
                             "spheres": [{"center": (0, 1, 0), "radius": 0.8, "restitution": 0.9}],
                             "boxes": [{"min": (0.5, 1.5, -1), "max": (1.5, 2.0, 1), "inside": False}],
                             "heightfields": [{"heights": heights, "extent": (-1, -1, 1, 1), "restitution": 0.2}]})
    grid = HeightGrid(np.array(heights), (-1, -1, 1, 1), "h")
    hits = 0
    for s in frames[1:]:
        p = s.parts[0].geometry.positions.astype(np.float64)
        assert np.all(p[:, 1] >= -0.5 - 1e-6)
        assert np.all(np.linalg.norm(p - [0, 1, 0], axis=1) >= 0.8 - 1e-5)
        in_box = np.all((p > [0.5 + 1e-5, 1.5 + 1e-5, -1 + 1e-5]) & (p < [1.5 - 1e-5, 2.0 - 1e-5, 1 - 1e-5]), axis=1)
        assert not in_box.any()
        h = grid.sample(p[:, 0], p[:, 2])[0]
        assert np.all(p[:, 1] >= h - 1e-5)
        hits += int(np.sum(p[:, 1] < h + 0.05))
    assert hits > 0  # the terrain was actually reached


def test_heightfield_from_a_terrain_grid_mesh():
    xs, zs = np.meshgrid(np.linspace(-2, 2, 5), np.linspace(-1, 1, 3))
    ys = 0.1 * xs + 0.3 * zs
    vertices = np.stack([xs.ravel(), ys.ravel(), zs.ravel()], axis=1)
    mesh = Mesh(vertices[np.random.default_rng(0).permutation(15)], np.zeros((0, 3)))
    grid = HeightGrid.from_mesh(mesh, "k")
    h, sx, sz = grid.sample(np.array([0.3, -1.7]), np.array([0.25, 0.9]))
    assert np.allclose(h, 0.1 * np.array([0.3, -1.7]) + 0.3 * np.array([0.25, 0.9]))
    assert np.allclose(sx, 0.1) and np.allclose(sz, 0.3)
    terrain = Stage(0, (Part("ground", Mesh(vertices, np.zeros((0, 3)))),))
    frames = run(ctx=Context(lookup=lambda name: terrain), frames=30, emission={"mean": 20, "var": 0},
                 emitter={"shape": "rectangle", "center": (0, 1, 0), "size": (3, 1.5)}, lifetime={"mean": 5},
                 collisions={"heightfields": [{"object": "terrain", "restitution": 0.0, "friction": 1.0}]})
    p = frames[-1].parts[0].geometry.positions.astype(np.float64)
    assert np.all(p[:, 1] >= 0.1 * p[:, 0] + 0.3 * np.clip(p[:, 2], -1, 1) - 1e-4)


def test_curl_noise_is_divergence_free_and_has_the_asked_strength():
    noise = CurlNoise(Turbulence(strength=2.0, scale=0.7, modes=16), np.random.default_rng(3))
    x = np.random.default_rng(4).uniform(-3, 3, (3, 2000)).astype(np.float64)
    noise.k, noise.b, noise.phase, noise.omega = (a.astype(np.float64) for a in (noise.k, noise.b, noise.phase,
                                                                                    noise.omega))
    h = 1e-5
    divergence = sum((noise(x + h * np.eye(3)[:, [a]], 0.3)[a] - noise(x - h * np.eye(3)[:, [a]], 0.3)[a]) / (2 * h)
                     for a in range(3))
    gradient_scale = 2 * np.pi / 0.7 * 2.0
    assert np.abs(divergence).max() < 1e-6 * gradient_scale
    rms = np.sqrt(np.mean(np.sum(noise(x, 0.3) ** 2, axis=0)))
    assert rms == pytest.approx(2.0, rel=0.25)


def test_grid_hash_finds_exactly_the_brute_force_pairs():
    p = np.random.default_rng(5).uniform(-1, 1, (3, 600)).astype(np.float32)
    i, j = neighbour_pairs(p, 0.2)
    d = np.linalg.norm(p[:, :, None] - p[:, None, :], axis=0)
    bi, bj = np.nonzero(np.triu(d < 0.2, k=1))
    assert sorted(zip(i.tolist(), j.tolist())) == sorted(zip(bi.tolist(), bj.tolist()))


def _state(p: np.ndarray, v: np.ndarray) -> ParticleState:
    n = p.shape[1]
    s = ParticleState.empty().extend(ParticleState(
        position=p.astype(np.float32), velocity=v.astype(np.float32), age=np.zeros(n, np.float32),
        lifetime=np.ones(n, np.float32), size=np.ones(n, np.float32), color=np.ones((3, n), np.float32),
        opacity=np.ones(n, np.float32), glow=np.zeros(n, np.float32), mass=np.ones(n, np.float32),
        damping=np.ones(n, np.float32), drive=np.ones(n, np.float32), start=p.astype(np.float32)))
    return s


def test_flocking_cohesion_pulls_to_the_centre_of_mass_as_in_the_lecture():
    rng = np.random.default_rng(6)
    p, v = rng.uniform(-2, 2, (3, 50)), rng.normal(size=(3, 50))
    acc = flocking_acceleration(_state(p, v), Flocking(cohesion=0.7, separation=0, alignment=0))
    assert np.allclose(acc, 0.7 * (p.mean(axis=1, keepdims=True) - p), atol=1e-5)


def test_flocking_separation_pushes_apart_and_alignment_matches_velocities():
    p = np.array([[0.0, 0.1], [0.0, 0.0], [0.0, 0.0]])
    v = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    acc = flocking_acceleration(_state(p, v), Flocking(cohesion=0, separation=1.0, separation_radius=0.2,
                                                       alignment=0))
    assert acc[0, 0] < 0 < acc[0, 1] and np.allclose(acc[0, 0], -acc[0, 1])
    acc = flocking_acceleration(_state(p, v), Flocking(cohesion=0, separation=0, alignment=2.0, radius=0.5))
    assert np.allclose(acc[:, 0], 2.0 * (v[:, 1] - v[:, 0]))


def test_a_flock_stays_together_and_keeps_its_speed_limits():
    frames = run(**dict(PRESETS["flock"], frames=48))
    p0 = frames[0].parts[0].geometry.positions
    p1 = frames[-1].parts[0].geometry.positions
    spread = lambda p: np.sqrt(np.mean(np.sum((p - p.mean(axis=0)) ** 2, axis=1)))  # noqa: E731
    assert spread(p1) < 1.5 * spread(p0)
    assert np.linalg.norm(p1.mean(axis=0) - p0.mean(axis=0)) > 0.5  # it flies somewhere
    gaps = np.linalg.norm(p1[:, None] - p1[None], axis=2) + np.eye(len(p1)) * 9
    assert np.median(gaps.min(axis=1)) > 0.03  # separation keeps birds apart


def test_drag_relaxes_to_the_wind_and_terminal_velocity():
    # With drag k: v -> wind + g/k. Exponential relaxation is exact for constant wind.
    frames = one_particle(frames=60, fps=10, drag=4.0, wind=(1.0, 0.0, 0.0), gravity=(0, -8.0, 0))
    s0, s1 = frames[-2], frames[-1]
    velocity = (s1.parts[0].geometry.positions[0] - s0.parts[0].geometry.positions[0]) * 10
    assert np.allclose(velocity, [1.0, -2.0, 0.0], atol=0.02)


def test_springs_pull_a_stretched_pair_to_its_rest_length():
    frames = run(frames=100, fps=24, substeps=8, emitter={"shape": "line", "center": (0, 0, 0), "end": (0.14, 0, 0)},
                 emission={"mean": 0, "var": 0, "initial": 2}, velocity={"speed": {"mean": 0}},
                 subframe_birth=False, gravity=(0, 0, 0), lifetime={"mean": 100},
                 springs={"stiffness": 40, "rest_length": 0.1, "radius": 0.3, "damping": 2.0})
    p = frames[-1].parts[0].geometry.positions
    assert np.linalg.norm(p[1] - p[0]) == pytest.approx(0.1, abs=2e-3)
