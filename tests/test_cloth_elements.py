"""Triangle-element cloth, XPBD and self-collision against analytic results (issue 6)."""
from __future__ import annotations

import numpy as np
import pytest

from natsim.generators.cloth.elements import (bending_energy, bending_forces, build_bending, build_membrane,
                                              membrane_energy, membrane_forces)
from natsim.generators.cloth.grid import grid_faces
from natsim.generators.cloth.model import build
from natsim.generators.cloth.params import ClothParams
from natsim.generators.cloth.simulate import Simulation
from natsim.generators.registry import Context


def flat_grid(rows: int, cols: int, width: float, height: float):
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    u, v = j / (cols - 1), i / (rows - 1)
    x = np.stack([u * width, v * height, np.zeros_like(u)], -1).reshape(-1, 3)
    return x, grid_faces(rows, cols), np.stack([u, v], -1).reshape(-1, 2)


def run(advance: int, **kw) -> Simulation:
    params = ClothParams(**kw)
    sim = Simulation(params, build(params, np.random.default_rng(0), Context()))
    for _ in range(advance):
        sim.advance_frame()
    return sim


@pytest.mark.parametrize("direction, stiffness", [(0, 800.0), (1, 200.0)])
def test_membrane_energy_of_a_uniform_stretch_is_orthotropic_stvk(direction, stiffness):
    x, f, uv = flat_grid(5, 7, 0.6, 0.4)
    m = build_membrane(x, f, uv, k_warp=800.0, k_weft=200.0, k_shear=50.0)
    stretch = 1.05
    y = x.copy()
    y[:, direction] *= stretch
    green = 0.5 * (stretch ** 2 - 1.0)
    assert membrane_energy(y, m) == pytest.approx(0.5 * stiffness * green ** 2 * 0.6 * 0.4, rel=1e-9)
    forces = membrane_forces(y, m)
    assert np.allclose(forces.sum(axis=0), 0.0, atol=1e-10)  # internal forces balance


def test_membrane_force_is_minus_energy_gradient():
    rng = np.random.default_rng(1)
    x, f, uv = flat_grid(4, 4, 0.3, 0.3)
    m = build_membrane(x, f, uv, 500.0, 300.0, 40.0)
    y = x + rng.normal(0, 0.01, x.shape)
    h, probe = 1e-7, (5, 2)
    yp, ym = y.copy(), y.copy()
    yp[probe] += h
    ym[probe] -= h
    numeric = -(membrane_energy(yp, m) - membrane_energy(ym, m)) / (2 * h)
    assert membrane_forces(y, m)[probe] == pytest.approx(numeric, rel=1e-5)


def test_bending_energy_of_a_cylinder_is_half_b_over_r_squared():
    rows, cols, radius, arc, length, b = 40, 60, 0.5, 1.5, 1.0, 2e-3
    x, f, _ = flat_grid(rows, cols, arc, length)
    bend = build_bending(x, f, b)
    s, z = x[:, 0], x[:, 1]
    cylinder = np.stack([radius * np.sin(s / radius), z, radius * np.cos(s / radius)], -1)
    assert bending_energy(x, bend) == pytest.approx(0.0, abs=1e-20)
    # boundary edges carry no stencil, so the discrete value is slightly below the continuum one
    assert bending_energy(cylinder, bend) == pytest.approx(0.5 * b * arc * length / radius ** 2, rel=0.03)
    assert np.allclose(bending_forces(cylinder, bend).sum(axis=0), 0.0, atol=1e-12)


def test_triangle_model_hangs_stably_and_stretches_less_with_stiffer_warp():
    common = dict(model="triangle", resolution=(10, 10), pins="top-edge", frames=30, damping=0.5, air_damping=2.0,
                  stretch=200.0, shear=50.0)
    soft = run(29, weft_stretch=50.0, **common)
    stiff = run(29, weft_stretch=400.0, **common)
    assert np.all(np.isfinite(soft.x))
    drop = lambda sim: sim.model.sheet.positions[:, 1].min() - sim.x[:, 1].min()  # noqa: E731
    # the weft (v, vertical here) carries the weight: a softer weft sags more
    assert drop(soft) > 2.0 * drop(stiff) > 0


def test_xpbd_is_stable_where_explicit_would_need_many_substeps():
    stiff = dict(stretch=1e6, shear=1e4, resolution=(8, 8), orientation="horizontal", frames=16)
    params = ClothParams(integrator="explicit", **stiff)
    assert Simulation(params, build(params, np.random.default_rng(0), Context())).substeps > 500
    sim = run(0, integrator="xpbd", **stiff)
    assert sim.substeps <= 20
    lowest = []
    for _ in range(15):
        sim.advance_frame()
        lowest.append(sim.x[-1, 1])
    assert np.all(np.isfinite(sim.x))
    assert sim.max_strain() < 0.05
    assert min(lowest) < sim.model.sheet.positions[-1, 1] - 0.5  # the free corner swings down


def _segments_cross_triangles(x: np.ndarray, faces: np.ndarray) -> int:
    """Count edge/triangle pairs (not sharing a vertex) where the edge pierces the triangle."""
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0)
    p, q = x[edges[:, 0]][:, None], x[edges[:, 1]][:, None]
    a, b, c = (x[faces[:, k]][None] for k in range(3))
    n = np.cross(b - a, c - a)
    dp, dq = np.sum((p - a) * n, -1), np.sum((q - a) * n, -1)
    t = dp / np.where(dp - dq != 0, dp - dq, 1.0)
    hit = p + t[..., None] * (q - p)
    inside = np.ones(dp.shape, bool)
    for u, w in ((a, b), (b, c), (c, a)):
        inside &= np.sum(np.cross(w - u, hit - u) * n, -1) > 0
    shared = (edges[:, None, :, None] == faces[None, :, None, :]).any(axis=(2, 3))
    return int(np.sum((dp * dq < 0) & inside & ~shared))


def test_cloth_falling_on_itself_ends_without_crossing_triangles():
    floor = {"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "friction": 0.5, "thickness": 0.01}
    sim = run(20, resolution=(16, 8), size=(0.4, 0.8), center=(0.0, 0.45, 0.0), pins="none", integrator="xpbd",
              self_collision=True, colliders=[floor], frames=21, damping=0.5, bend=2.0, jitter=0.002)
    faces = sim.model.sheet.faces
    assert sim.x[:, 1].max() - sim.x[:, 1].min() < 0.2  # it has crumpled onto the floor
    assert _segments_cross_triangles(sim.x, faces) == 0
