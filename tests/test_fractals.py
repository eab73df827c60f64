"""The fractal family against the literature: counts, areas, volumes, box-counting dimensions, the fern's attractor."""
from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from natsim.generators import fractals as F
from natsim.generators.errors import BudgetError
from natsim.generators.geometry import Curves, Mesh, Points
from natsim.generators.registry import Context, all_generators


def run(name: str, seed: int = 0, ctx: Context = Context(), **params):
    spec = F.GENERATORS[name]
    return list(spec.stages(spec.params(**params), np.random.default_rng(seed), ctx))


def geometry_bytes(stages) -> bytes:
    """Every array of every part of every stage, as one byte string."""
    chunks = []
    for stage in stages:
        for part in stage.parts:
            g = part.geometry
            for value in vars(g).values():
                if isinstance(value, np.ndarray):
                    chunks.append(value.tobytes())
    return b"".join(chunks)


def occupied_boxes(cells: np.ndarray) -> int:
    """Number of distinct integer grid cells (rows of ``cells``, non-negative)."""
    keys = cells[:, 0] * (int(cells[:, 1].max()) + 1) + cells[:, 1]
    return len(np.unique(keys))


def box_counting_dimension(points: np.ndarray, eps: np.ndarray, offsets: int = 8) -> float:
    """Slope of log N(eps) against log 1/eps, N = fewest occupied grid boxes over random grid offsets."""
    rng = np.random.default_rng(12345)
    points = points - points.min(axis=0)
    counts = []
    for e in eps:
        shifts = rng.random((offsets, points.shape[1])) * e
        counts.append(min(occupied_boxes(np.floor((points + s) / e).astype(np.int64)) for s in shifts))
    return float(np.polyfit(np.log(1.0 / eps), np.log(counts), 1)[0])


def signed_areas(mesh: Mesh) -> np.ndarray:
    v = mesh.vertices.astype(np.float64)[mesh.faces]
    e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def enclosed_volume(mesh: Mesh) -> float:
    """Divergence theorem: positive for a closed mesh with outward faces."""
    v = mesh.vertices.astype(np.float64)[mesh.faces]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def is_closed_and_oriented(mesh: Mesh) -> bool:
    """Every directed edge appears once and its reverse once (a watertight, consistently oriented surface)."""
    f = mesh.faces
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    keys = set(map(tuple, directed.tolist()))
    return len(keys) == len(directed) and all((b, a) in keys for a, b in keys)


# ---------------------------------------------------------------- registry and stages


def test_every_fractal_is_registered_under_its_name():
    names = {"koch", "fractal_tree", "fern", "sierpinski", "sierpinski_pyramid"}
    registered = all_generators()
    assert names <= set(registered)
    assert all(registered[n].family == "fractals" for n in names)


@pytest.mark.parametrize("name", sorted(F.GENERATORS))
def test_stage_k_is_iteration_k(name):
    spec = F.GENERATORS[name]
    params = spec.params(iterations=3)
    stages = list(spec.stages(params, np.random.default_rng(0), Context()))
    assert spec.stage_count(params) == len(stages) == 4
    assert [s.index for s in stages] == [s.info["iteration"] for s in stages] == [0, 1, 2, 3]


@pytest.mark.parametrize("name", sorted(F.GENERATORS))
def test_every_preset_builds(name):
    spec = F.GENERATORS[name]
    for preset in spec.presets.values():
        params = spec.params(**{**preset, "iterations": 2})
        assert len(list(spec.stages(params, np.random.default_rng(0), Context()))) == 3


@pytest.mark.parametrize("name", sorted(F.GENERATORS))
def test_negative_iterations_are_refused(name):
    with pytest.raises(ValidationError, match="iterations"):
        F.GENERATORS[name].params(iterations=-1)


# ---------------------------------------------------------------- Koch


def test_koch_snowflake_has_3_times_4_to_the_n_equal_segments():
    for n, stage in enumerate(run("koch", iterations=5, size=3.0)):
        curves = stage.parts[0].geometry
        assert isinstance(curves, Curves) and stage.planar
        assert curves.segment_count == stage.info["segments"] == 3 * 4**n
        p = curves.points.astype(np.float64)
        np.testing.assert_allclose(p[0], p[-1], atol=1e-6)  # a closed loop
        np.testing.assert_allclose(np.linalg.norm(np.diff(p, axis=0), axis=1), 3.0 / 3**n, rtol=1e-4)
        assert stage.info["perimeter"] == pytest.approx(3 * 3.0 * (4 / 3) ** n)


def test_koch_curve_has_4_to_the_n_segments_and_spans_its_segment():
    last = run("koch", iterations=4, curve=True, size=1.0)[-1].parts[0].geometry
    assert last.segment_count == 4**4
    np.testing.assert_allclose(last.points[[0, -1], :2], [[-0.5, 0.0], [0.5, 0.0]], atol=1e-6)
    assert last.points[:, 1].max() == pytest.approx(math.sqrt(3) / 6, rel=1e-5)  # the first bump's peak


def test_filled_koch_area_follows_the_geometric_series():
    """A_n = A_0 (8/5 - 3/5 (4/9)^n), covered once by counter-clockwise triangles."""
    a0 = math.sqrt(3) / 4 * 2.0**2
    for n, stage in enumerate(run("koch", iterations=5, size=2.0, style="filled")):
        areas = signed_areas(stage.parts[0].geometry)
        assert len(areas) == 5 * 4**n - 2 and (areas > 0).all()
        assert areas.sum() == pytest.approx(a0 * (8 / 5 - 3 / 5 * (4 / 9) ** n), rel=1e-5)


def test_thick_koch_flake_is_a_closed_slab():
    mesh = run("koch", iterations=3, size=2.0, style="filled", depth=0.1)[-1].parts[0].geometry
    assert is_closed_and_oriented(mesh)
    area = math.sqrt(3) / 4 * 4.0 * (8 / 5 - 3 / 5 * (4 / 9) ** 3)
    assert enclosed_volume(mesh) == pytest.approx(area * 0.1, rel=1e-4)


def test_koch_tube_thins_with_each_iteration():
    radii = [s.parts[0].geometry.radii[0] for s in run("koch", iterations=3, radius=0.1, radius_decay=0.5)]
    np.testing.assert_allclose(radii, [0.1, 0.05, 0.025, 0.0125], rtol=1e-6)


def test_koch_box_counting_dimension_is_ln4_over_ln3():
    curve = run("koch", iterations=7, curve=True, size=1.0)[-1].parts[0].geometry
    p = curve.points[:, :2].astype(np.float64)
    t = np.linspace(0.0, 1.0, 4, endpoint=False)[:, None, None]
    samples = (p[:-1] * (1 - t) + p[1:] * t).reshape(-1, 2)  # points along every segment
    d = box_counting_dimension(samples, 2.0 ** -np.arange(2.0, 8.01, 0.5))
    assert d == pytest.approx(math.log(4) / math.log(3), abs=0.05)
    assert F.GENERATORS["koch"].dimension(F.KochParams()) == pytest.approx(math.log(4) / math.log(3))


def test_koch_refuses_curve_and_filled_together():
    with pytest.raises(ValidationError, match="filled"):
        F.KochParams(curve=True, style="filled")


# ---------------------------------------------------------------- Sierpinski


def test_sierpinski_triangle_keeps_3_to_the_n_triangles_of_area_three_quarters_per_iteration():
    a0 = math.sqrt(3) / 4
    for n, stage in enumerate(run("sierpinski", iterations=6, size=1.0)):
        areas = signed_areas(stage.parts[0].geometry)
        assert len(areas) == stage.info["triangles"] == 3**n
        assert (areas > 0).all()
        assert areas.sum() == pytest.approx(a0 * 0.75**n, rel=1e-5)


def test_sierpinski_box_counting_dimension_is_ln3_over_ln2():
    mesh = run("sierpinski", iterations=8, size=1.0)[-1].parts[0].geometry
    corners = mesh.vertices[:, :2].astype(np.float64).reshape(-1, 3, 2)
    weights = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1 / 3, 1 / 3, 1 / 3], [0.5, 0.5, 0], [0, 0.5, 0.5], [0.5, 0, 0.5]])
    samples = np.einsum("sk,tkd->tsd", weights, corners).reshape(-1, 2)
    d = box_counting_dimension(samples, 2.0 ** -np.arange(2.0, 7.01, 0.5))
    assert d == pytest.approx(math.log(3) / math.log(2), abs=0.05)


def test_sierpinski_tiles_are_closed_prisms():
    mesh = run("sierpinski", iterations=2, size=1.0, thickness=0.05)[-1].parts[0].geometry
    assert is_closed_and_oriented(mesh)
    assert enclosed_volume(mesh) == pytest.approx(math.sqrt(3) / 4 * 0.75**2 * 0.05, rel=1e-4)


@pytest.mark.parametrize("name, copies, corners_of", [("sierpinski", 3, 3), ("sierpinski_pyramid", 4, 4)])
def test_palette_colors_show_the_copy_each_piece_belongs_to(name, copies, corners_of):
    """With one primary per copy, every piece is dominated by the color of the corner copy it lies in."""
    palette = [tuple(row) for row in np.eye(4)[:copies, :3]] if copies == 3 else [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)]
    stages = run(name, iterations=3, palette=palette)
    mesh = stages[-1].parts[0].geometry
    corners = stages[0].parts[0].geometry.vertices.astype(np.float64)[:corners_of]
    pieces = mesh.vertices.astype(np.float64).reshape(-1, corners_of, 3).mean(axis=1)
    colors = mesh.colors.reshape(-1, corners_of, 3)[:, 0].astype(np.float64)
    nearest = np.argmin(np.linalg.norm(pieces[:, None] - corners[None], axis=2), axis=1)
    closest_palette_color = np.argmin(np.linalg.norm(colors[:, None] - np.asarray(palette, dtype=np.float64)[None], axis=2), axis=1)
    np.testing.assert_array_equal(closest_palette_color, nearest)
    np.testing.assert_allclose(stages[1].parts[0].geometry.colors.reshape(-1, corners_of, 3)[:, 0], palette, atol=1e-6)
    with pytest.raises(ValidationError, match="palette"):
        F.GENERATORS[name].params(palette=palette[:2])


def test_sierpinski_pyramid_keeps_4_to_the_n_closed_tetrahedra_of_half_the_volume():
    edge = 2.0
    v0 = edge**3 / (6 * math.sqrt(2))
    for n, stage in enumerate(run("sierpinski_pyramid", iterations=4, size=edge)):
        mesh = stage.parts[0].geometry
        assert stage.info["tetrahedra"] == 4**n and len(mesh.faces) == 4 * 4**n
        assert is_closed_and_oriented(mesh)
        assert enclosed_volume(mesh) == pytest.approx(v0 * 0.5**n, rel=1e-5)
        assert mesh.vertices[:, 1].min() == pytest.approx(0.0, abs=1e-6)  # stands on the ground
    assert F.GENERATORS["sierpinski_pyramid"].dimension(F.PyramidParams()) == pytest.approx(2.0)
    assert F.GENERATORS["sierpinski"].dimension(F.SierpinskiParams()) == pytest.approx(math.log(3) / math.log(2))


# ---------------------------------------------------------------- Barnsley fern


def test_fern_converges_to_the_attractor_bounding_box():
    """Known bounds of the Barnsley fern: x in [-2.1820, 2.6558], y in [0, 9.9983]."""
    stages = run("fern", iterations=40, points=40_000, seed=3)
    first, last = stages[0].parts[0].geometry, stages[-1].parts[0].geometry
    assert isinstance(last, Points) and last.count == 40_000
    lo, hi = last.positions[:, :2].min(axis=0), last.positions[:, :2].max(axis=0)
    np.testing.assert_allclose(lo[0], -2.1820, atol=0.06)
    np.testing.assert_allclose(hi, [2.6558, 9.9983], atol=0.06)
    assert lo[1] >= -0.01 and lo[1] < 0.3
    assert first.positions[:, 1].max() - first.positions[:, 1].min() == pytest.approx(9.9983, abs=0.01)
    assert last.colors is not None and (last.colors >= 0).all() and (last.colors <= 1).all()


def test_fern_leaflet_share_follows_the_map_probabilities():
    """The stem map (p = 0.01) sends 1 % of the points onto the segment x = 0, 0 <= y <= 1.6."""
    last = run("fern", iterations=20, points=50_000, seed=5)[-1].parts[0].geometry
    on_stem = np.abs(last.positions[:, 0]) < 1e-6
    assert on_stem.mean() == pytest.approx(0.01, abs=0.003)


def test_fern_curl_bends_it_to_one_side_and_arch_lifts_it_out_of_the_plane():
    straight = run("fern", iterations=30, points=20_000)[-1]
    curled = run("fern", iterations=30, points=20_000, curl=4.0)[-1]
    arched = run("fern", iterations=30, points=20_000, arch=0.3)[-1]
    tip = lambda s: s.parts[0].geometry.positions[np.argmax(s.parts[0].geometry.positions[:, 1])]
    assert tip(curled)[0] < tip(straight)[0] - 0.5  # a positive curl bends the top to the left
    assert straight.planar and not arched.planar
    assert arched.parts[0].geometry.positions[:, 2].max() == pytest.approx(0.3 * 9.9983, rel=0.02)


# ---------------------------------------------------------------- fractal tree


def test_regular_tree_doubles_its_branches_and_shortens_them_by_the_scale():
    stages = run("fractal_tree", iterations=5, scale=0.6, trunk_length=2.0)
    for n, stage in enumerate(stages):
        curves = stage.parts[0].geometry
        assert stage.parts[0].role == "stem" and stage.planar
        assert curves.segment_count == stage.info["segments"] == 2 ** (n + 1) - 1
        assert stage.info["tips"] == 2**n
        assert np.abs(curves.points[:, 2]).max() < 1e-6  # a 2-D tree lies in the XY plane
    p = stages[-1].parts[0].geometry.points.astype(np.float64).reshape(-1, 2, 3)
    lengths = np.sort(np.linalg.norm(p[:, 1] - p[:, 0], axis=1))[::-1]
    expected = np.concatenate([np.full(2**k, 2.0 * 0.6**k) for k in range(6)])
    np.testing.assert_allclose(lengths, expected, rtol=1e-5)


def test_tree_radii_follow_leonardos_rule():
    """r_parent^2 = sum of r_child^2: a regular tree keeps the trunk's cross-section in every generation."""
    stage = run("fractal_tree", iterations=5, trunk_radius=0.1, angles=[-40, 0, 40])[-1]
    radius = stage.parts[0].geometry.radii[::2].astype(np.float64)
    generation = np.repeat(np.arange(6), 3 ** np.arange(6))
    np.testing.assert_allclose(np.bincount(generation, radius**2), 0.01, rtol=1e-5)


def test_leonardos_rule_holds_for_branches_that_survive_random_drops():
    params = F.TreeParams(angles=[-40, 0, 40], drop_probability=0.4, add_probability=0.5)
    rng = np.random.default_rng(4)
    parents = F._Branches(np.zeros((200, 3)), np.tile([0.0, 1.0, 0.0], (200, 1)), np.tile([0.0, 0.0, 1.0], (200, 1)),
                          np.ones(200), rng.uniform(0.05, 0.1, 200))
    children, counts = F._grow(params, parents, rng)
    assert len(set(counts.tolist())) > 2 and len(children) == counts.sum()
    assert (children.radius**2).sum() == pytest.approx((parents.radius[counts > 0] ** 2).sum(), rel=1e-9)


def test_tree_dimension_solves_morans_equation():
    assert F.tree_dimension(F.TreeParams(angles=[-30, 30], scale=0.5)) == pytest.approx(1.0)
    assert F.tree_dimension(F.TreeParams(angles=[-30, 30], scale=0.7)) == pytest.approx(math.log(2) / math.log(1 / 0.7))
    d = F.tree_dimension(F.TreeParams(angles=[-30, 10, 40], scale=[0.5, 0.6, 0.4]))
    assert 0.5**d + 0.6**d + 0.4**d == pytest.approx(1.0)


def test_tree_leaves_sit_on_every_tip_without_changing_the_branches():
    bare = run("fractal_tree", iterations=4, seed=7, angle_jitter=10, drop_probability=0.2)
    leafy = run("fractal_tree", iterations=4, seed=7, angle_jitter=10, drop_probability=0.2, leaves=3)
    for b, l in zip(bare, leafy):
        np.testing.assert_array_equal(b.parts[0].geometry.points, l.parts[0].geometry.points)
        leaves = l.parts[1]
        assert leaves.role == "leaf" and l.info["leaves"] == 3 * l.info["tips"]
        assert len(leaves.geometry.faces) == len(F.LEAF_FACES) * l.info["leaves"]
        assert leaves.geometry.colors is not None


def test_3d_tree_leaves_the_plane():
    stage = run("fractal_tree", iterations=4, planar=False)[-1]
    assert not stage.planar and np.abs(stage.parts[0].geometry.points[:, 2]).max() > 0.1


def test_tree_refuses_impossible_scales():
    with pytest.raises(ValidationError, match="scale"):
        F.TreeParams(scale=1.5)
    with pytest.raises(ValidationError, match="angles"):
        F.TreeParams(angles=[-30, 30], scale=[0.5, 0.6, 0.7])


# ---------------------------------------------------------------- determinism and budget


@pytest.mark.parametrize(
    "name, params",
    [("fractal_tree", {"iterations": 6, "angle_jitter": 12, "length_jitter": 0.2, "add_probability": 0.3, "leaves": 2}),
     ("fractal_tree", {"iterations": 5, "planar": False, "angle_jitter": 5, "drop_probability": 0.2}),
     ("fern", {"iterations": 10, "points": 5_000, "curl_jitter": 2.0})],
)
def test_random_fractals_are_reproducible_from_the_seed(name, params):
    same = geometry_bytes(run(name, seed=11, **params))
    assert same == geometry_bytes(run(name, seed=11, **params))
    assert same != geometry_bytes(run(name, seed=12, **params))


@pytest.mark.parametrize(
    "name, params",
    [("koch", {"iterations": 30}), ("fractal_tree", {"iterations": 60}), ("fern", {"points": 10**12}),
     ("sierpinski", {"iterations": 40}), ("sierpinski_pyramid", {"iterations": 30})],
)
def test_oversized_stages_are_refused_before_building(name, params):
    spec = F.GENERATORS[name]
    with pytest.raises(BudgetError, match="MiB") as error:
        next(spec.stages(spec.params(**params), np.random.default_rng(0), Context(max_bytes=2**30)))
    assert error.value.key == ("points" if "points" in params else "iterations")


def test_budget_estimate_matches_the_built_stage():
    cases = [("koch", {"iterations": 4}), ("koch", {"iterations": 3, "style": "filled"}), ("koch", {"iterations": 3, "style": "filled", "depth": 0.1}),
             ("sierpinski", {"iterations": 4}), ("sierpinski", {"iterations": 3, "thickness": 0.1, "palette": [(1, 0, 0)] * 3}),
             ("sierpinski_pyramid", {"iterations": 3}), ("sierpinski_pyramid", {"iterations": 2, "palette": [(0, 1, 0)] * 4})]
    for name, params in cases:
        built = run(name, **params)[-1].nbytes
        run(name, ctx=Context(max_bytes=built), **params)
        with pytest.raises(BudgetError):
            run(name, ctx=Context(max_bytes=built // 2), **params)
