"""Physics of the mass-spring cloth against analytic results (lecture model, issue 6)."""
from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from natsim.generators.cloth import GENERATORS
from natsim.generators.cloth.model import build
from natsim.generators.cloth.params import ClothParams
from natsim.generators.cloth.simulate import Simulation
from natsim.generators.errors import ParamError, SimulationError
from natsim.generators.registry import Context

SPEC = GENERATORS["cloth"]
G = 9.81


def simulate(advance: int | None = None, **kw) -> Simulation:
    """Build a simulation and advance it ``advance`` frames (default: params.frames - 1)."""
    params = ClothParams(**kw)
    sim = Simulation(params, build(params, np.random.default_rng(0), Context()))
    for _ in range(params.frames - 1 if advance is None else advance):
        sim.advance_frame()
    return sim


@pytest.mark.parametrize("rows, cols", [(20, 20), (7, 11), (2, 2), (3, 2)])
def test_spring_counts_per_type(rows, cols):
    stage = next(SPEC.stages(ClothParams(resolution=(rows, cols), frames=1), np.random.default_rng(0), Context()))
    assert stage.info["springs"] == {
        "structural": rows * (cols - 1) + (rows - 1) * cols,
        "shear": 2 * (rows - 1) * (cols - 1),
        "bend": rows * max(cols - 2, 0) + max(rows - 2, 0) * cols,
    }


def test_sheet_pinned_along_top_settles_to_analytic_stretch():
    rows = 5
    sim = simulate(resolution=(rows, 3), size=(0.5, 1.0), pins="top-edge", spring_types=["structural"],
                   stretch=40.0, damping=1.0, air_damping=15.0, fps=10, frames=41, backend="numpy")
    m = sim.model
    vertical = np.abs(np.diff(m.sheet.positions[m.springs.ends][:, :, 1], axis=1)[:, 0]) > 0
    k = m.k[vertical][0]
    assert np.allclose(m.k[vertical], k)
    mass = m.sheet.masses[0]
    expected = mass * G * rows * (rows - 1) / (2 * k)
    y = sim.x[:, 1].reshape(rows, 3)
    stretch = (y[0] - y[-1]) - 1.0
    assert np.allclose(stretch, expected, rtol=1e-6, atol=0)
    assert np.max(np.abs(sim.v)) < 1e-6


def test_free_fall_is_half_g_t_squared():
    sim = simulate(advance=6, orientation="horizontal", pins="none", fps=12, backend="numpy", damping=0.5)
    t = sim.time
    assert t == pytest.approx(0.5)
    drop = sim.model.sheet.positions[:, 1] - sim.x[:, 1]
    # semi-implicit Euler falls g dt t / 2 further than the exact parabola
    assert np.allclose(drop, 0.5 * G * t * t, rtol=0, atol=G * t * sim.dt)
    assert np.allclose(drop, 0.5 * G * t * t + 0.5 * G * t * sim.dt, rtol=1e-9)


def test_drjit_backend_follows_the_numpy_trajectory():
    a = simulate(advance=12, backend="numpy")
    b = simulate(advance=12, backend="drjit")
    assert b.fast is not None
    assert np.max(np.abs(a.x - b.x)) < 1e-4


def test_energy_never_increases_with_damping():
    params = dict(resolution=(10, 10), orientation="horizontal", damping=0.5, air_damping=0.5, fps=24, frames=49,
                  backend="numpy")
    sim = simulate(advance=0, **params)
    energies = [sim.energy()["total"]]
    for _ in range(48):
        sim.advance_frame()
        energies.append(sim.energy()["total"])
    assert np.all(np.diff(energies) <= 1e-12 * abs(energies[0]))
    assert energies[-1] < energies[0]


def test_long_run_stays_finite():
    sim = simulate(advance=240, resolution=(12, 12), orientation="horizontal")
    assert np.all(np.isfinite(sim.x))


def test_instability_stops_with_advice():
    # drag on a very light cloth in a gale is stiffer than the springs' stability bound
    with pytest.raises(SimulationError, match="substeps|xpbd"):
        simulate(advance=24, density=0.001, air_density=1.2, wind=(0.0, 0.0, 100.0), resolution=(8, 8),
                 pins="top-edge")


def test_unstable_time_step_is_refused_with_a_suggestion():
    with pytest.raises(ParamError, match=r"substeps >= \d+") as err:
        simulate(advance=1, substeps=2)
    assert err.value.key == "substeps"


def test_strain_limiting_holds_the_limit():
    sim = simulate(advance=24, stretch=20.0, shear=5.0, bend=1.0, orientation="horizontal", strain_limiting=True,
                   strain_limit=0.1, strain_iterations=50, resolution=(8, 8))
    assert 0.05 < sim.max_strain() <= 0.1 + 0.001
    free = simulate(advance=24, stretch=20.0, shear=5.0, bend=1.0, orientation="horizontal", resolution=(8, 8))
    assert free.max_strain() > 0.15


def test_explicit_euler_converges_first_order():
    kw = dict(resolution=(6, 6), orientation="horizontal", fps=2.0, frames=2, backend="numpy")
    base = simulate(advance=0, **kw).substeps
    corner = lambda n: simulate(advance=1, substeps=n, **kw).x[-1]  # noqa: E731
    reference = corner(64 * base)
    errors = [np.linalg.norm(corner(n * base) - reference) for n in (1, 2, 4)]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 1.7) & (ratios < 2.4)), ratios


def test_drape_over_sphere_never_enters_the_sphere():
    sphere = {"type": "sphere", "center": [0.0, 0.3, 0.0], "radius": 0.3, "friction": 0.5, "thickness": 0.01}
    params = ClothParams(resolution=(14, 14), size=(1.2, 1.2), orientation="horizontal", center=(0.0, 0.7, 0.0),
                         pins="none", colliders=[sphere], frames=24)
    sim = Simulation(params, build(params, np.random.default_rng(0), Context()))
    for _ in range(23):
        sim.advance_frame()
        assert np.min(np.linalg.norm(sim.x - [0.0, 0.3, 0.0], axis=1)) >= 0.3 - 0.01
    assert np.min(np.linalg.norm(sim.x - [0.0, 0.3, 0.0], axis=1)) < 0.3 + 0.05  # it is resting on it


def test_friction_holds_a_tablecloth_that_slides_without_it():
    def slide(mu):
        table = {"type": "box", "center": [0.3, 0.4, 0.0], "size": [1.0, 0.8, 1.0], "friction": mu, "thickness": 0.01}
        sim = simulate(advance=24, resolution=(10, 10), size=(1.0, 1.0), orientation="horizontal",
                       center=(0.0, 0.82, 0.0), pins="none", colliders=[table])
        return sim.x[:, 0].mean()

    assert slide(0.0) < slide(1.0) - 0.05


def test_tearing_splits_into_two_pieces():
    cols = 10
    pull = lambda side, vertices: {"vertices": vertices, "keyframes": [{"time": 2.0, "offset": [side, 0.2, 0]}]}  # noqa: E731
    handles = [pull(-1.0, list(range(cols // 2))), pull(1.0, list(range(cols // 2, cols)))]
    params = ClothParams(resolution=(10, cols), pins="none", handles=handles, tear_strain=0.2, frames=49,
                         jitter=1e-3, damping=0.2)
    stages = list(SPEC.stages(params, np.random.default_rng(3), Context()))
    assert stages[0].info["pieces"] == 1 and stages[0].info["torn"] == 0
    assert stages[-1].info["pieces"] == 2
    assert stages[-1].info["torn"] > 0


def test_same_config_same_frames_bit_for_bit():
    for backend in ("numpy", "drjit"):
        params = ClothParams(frames=6, resolution=(9, 9), jitter=0.001, backend=backend)
        runs = [[s.parts[0].geometry.vertices.tobytes() for s in SPEC.stages(params, np.random.default_rng(7), Context())]
                for _ in range(2)]
        assert runs[0] == runs[1]


def test_stage_mesh_has_normals_uvs_and_subdivision():
    s0 = list(SPEC.stages(ClothParams(frames=2, resolution=(5, 5)), np.random.default_rng(0), Context()))[-1]
    s2 = list(SPEC.stages(ClothParams(frames=2, resolution=(5, 5), render_subdivisions=2),
                          np.random.default_rng(0), Context()))[-1]
    cloth0, cloth2 = s0.parts[0], s2.parts[0]
    assert cloth0.role == "cloth" and s0.time == pytest.approx(1 / 24)
    assert len(cloth2.geometry.faces) == 16 * len(cloth0.geometry.faces)
    for mesh in (cloth0.geometry, cloth2.geometry):
        assert mesh.uvs is not None and mesh.uvs.min() >= -1e-6 and mesh.uvs.max() <= 1 + 1e-6
        assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
    rest = list(SPEC.stages(ClothParams(frames=1, resolution=(5, 5), render_subdivisions=2), np.random.default_rng(0),
                            Context()))[0].parts[0].geometry
    # Loop's boundary rules: a flat sheet stays flat, inside its rectangle, with its corners in place
    assert np.abs(rest.vertices[:, 2]).max() == 0 and np.allclose(np.abs(rest.vertices[:, :2]).max(axis=0), 0.5)
    assert np.all(rest.normals[:, 2] > 0.999)


@pytest.mark.parametrize("field, value", [("density", 0.0), ("density", -1.0), ("stretch", 0.0), ("shear", -5.0),
                                          ("resolution", (1, 5)), ("frames", 0)])
def test_impossible_values_are_refused(field, value):
    with pytest.raises(ValidationError):
        ClothParams(**{field: value})


def test_pin_outside_the_grid_names_the_entry():
    with pytest.raises(ParamError) as err:
        simulate(advance=0, resolution=(4, 4), pins=[0, 3, 16])
    assert err.value.key == "pins.2" and "outside" in err.value.message


def test_unreadable_collider_mesh(tmp_path):
    bad = tmp_path / "broken.obj"
    bad.write_text("this is not a mesh\n")
    params = ClothParams(frames=1, colliders=[{"type": "mesh", "file": "broken.obj"}])
    with pytest.raises(ParamError) as err:
        build(params, np.random.default_rng(0), Context(base_dir=tmp_path))
    assert err.value.key == "colliders.0.file"
    with pytest.raises(ParamError):
        build(ClothParams(frames=1, colliders=[{"type": "mesh", "file": "missing.obj"}]), np.random.default_rng(0),
              Context(base_dir=tmp_path))


def test_a_grid_too_big_to_simulate_is_refused_before_allocating():
    from natsim.generators.errors import BudgetError

    params = ClothParams(resolution=(100_000, 100_000))
    with pytest.raises(BudgetError) as refused:
        next(iter(GENERATORS["cloth"].stages(params, np.random.default_rng(0), Context())))
    assert refused.value.key == "resolution" and "MiB" in refused.value.message
