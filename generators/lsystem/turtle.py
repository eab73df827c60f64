"""The 3-D turtle of ABOP, vectorized over the whole string.

Positions, widths and counts are sums along bracket paths (:mod:`.brackets`).
Orientations are products of rotations along paths: composed by pointer
doubling over the rotation symbols (log2 of the path depth rounds), or, when
the state itself steers the turtle (``$``, tropism), level by level along the
paths, every branch at once.

Frames are ABOP's: columns H (heading), L (left), U (up), with H x L = U; the
turtle starts at the origin heading +Y with L = +X, so ``+`` turns
counterclockwise as seen from +Z.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .brackets import Brackets, last_on_path

OPS = ("none", "stem", "move", "left", "right", "pitch_down", "pitch_up", "roll_left", "roll_right",
       "turn_around", "horizontal", "push", "pop", "leaf", "flower", "width", "color",
       "polygon_start", "polygon_end", "vertex", "cut", "flower_polygon_start")
OP = {name: code for code, name in enumerate(OPS)}
ROTATIONS = ("left", "right", "pitch_down", "pitch_up", "roll_left", "roll_right", "turn_around")
PLANAR_ROTATIONS = ("left", "right", "turn_around")

ABOP_SYMBOLS: dict[str, tuple[str, ...]] = {
    "F": ("stem",), "f": ("move",), "+": ("left",), "-": ("right",), "&": ("pitch_down",), "^": ("pitch_up",),
    "\\": ("roll_left",), "/": ("roll_right",), "|": ("turn_around",), "$": ("horizontal",), "[": ("push",),
    "]": ("pop",), "!": ("width",), "'": ("color",), "{": ("polygon_start",), "}": ("polygon_end",),
    ".": ("vertex",), "~": ("leaf",), "%": ("cut",),
}
INITIAL_FRAME = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]).T  # columns H, L, U
UP = np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True)
class TurtleSettings:
    """Numbers the turtle needs: angles in degrees, lengths in scene units."""

    angle: float = 25.7
    step: float = 1.0
    length_factor: float = 1.0
    width: float = 0.1
    width_factor: float = 0.7
    width_decrement: float = 0.7
    width_scale: float = 1.0
    taper: float = 0.0
    tropism: tuple[float, float, float] = (0.0, -1.0, 0.0)
    susceptibility: float = 0.0


@dataclass(frozen=True)
class TurtleResult:
    """What a string draws: stem segments, organ placements (position + frame + size), polygons."""

    starts: np.ndarray
    ends: np.ndarray
    r_start: np.ndarray
    r_end: np.ndarray
    leaf_positions: np.ndarray
    leaf_frames: np.ndarray
    leaf_sizes: np.ndarray
    tip_positions: np.ndarray
    tip_frames: np.ndarray
    tip_sizes: np.ndarray
    flower_positions: np.ndarray
    flower_frames: np.ndarray
    flower_sizes: np.ndarray
    polygon_vertices: np.ndarray
    polygon_faces: np.ndarray
    polygon_flower_faces: np.ndarray
    polygons: int
    max_depth: int
    planar: bool


def rotation_matrices(axis: np.ndarray, degrees: np.ndarray) -> np.ndarray:
    """ABOP's R_U, R_L, R_H (axis 0 = U, 1 = L, 2 = H) for each angle: (k,3,3), applied as frame @ R."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    r = np.zeros((len(a), 3, 3))
    r[:] = np.eye(3)
    u, l, h = axis == 0, axis == 1, axis == 2
    r[u, 0, 0], r[u, 0, 1], r[u, 1, 0], r[u, 1, 1] = c[u], s[u], -s[u], c[u]
    r[l, 0, 0], r[l, 0, 2], r[l, 2, 0], r[l, 2, 2] = c[l], -s[l], s[l], c[l]
    r[h, 1, 1], r[h, 1, 2], r[h, 2, 1], r[h, 2, 2] = c[h], -s[h], s[h], c[h]
    return r


def local_quaternions(axis: np.ndarray, degrees: np.ndarray) -> np.ndarray:
    """The rotations of :func:`rotation_matrices` as unit quaternions (4,k): R_U(a) = Rz(-a),
    R_L(a) = Ry(-a), R_H(a) = Rx(a) in the turtle's (H, L, U) coordinates."""
    half = np.radians(degrees) / 2
    sign = np.where(axis == 2, 1.0, -1.0)
    q = np.zeros((4, len(degrees)))
    q[0] = np.cos(half)
    q[np.array([3, 2, 1])[axis], np.arange(len(degrees))] = sign * np.sin(half)
    return q


def quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of (4,k) quaternion stacks, component-wise (much faster than stacked matmul)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])


def quaternion_matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (k,3,3) of (4,k) quaternions (renormalized)."""
    w, x, y, z = q / np.linalg.norm(q, axis=0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], 1)


def _rotation_of(ops: np.ndarray, args: np.ndarray, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Axis code and signed angle of each rotation op (an op's argument overrides the default angle)."""
    amount = np.where(np.isnan(args), angle, args)
    sign = np.ones(len(ops))
    axis = np.zeros(len(ops), dtype=np.int8)
    for name, ax, sg in (("left", 0, 1), ("right", 0, -1), ("pitch_down", 1, 1), ("pitch_up", 1, -1),
                         ("roll_left", 2, 1), ("roll_right", 2, -1)):
        m = ops == OP[name]
        axis[m], sign[m] = ax, sg
    around = ops == OP["turn_around"]
    amount[around] = 180.0
    return axis, sign * amount


def powers(factor: float, exponents: np.ndarray) -> np.ndarray:
    """factor ** exponents for small non-negative integer exponents, by table lookup."""
    if factor == 1.0 or len(exponents) == 0:
        return np.ones(len(exponents))
    return (factor ** np.arange(int(exponents.max()) + 1, dtype=np.float64))[exponents]


def _bend(frames: np.ndarray, tropism: np.ndarray, e: float) -> np.ndarray:
    """ABOP tropism: rotate each frame about H x T by e |H x T| (radians)."""
    h = frames[:, :, 0]
    axis = np.cross(h, tropism)
    norm = np.linalg.norm(axis, axis=1)
    angle = e * norm
    k = axis / np.maximum(norm, 1e-300)[:, None]
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    out = np.empty_like(frames)
    for col in range(3):
        v = frames[:, :, col]
        out[:, :, col] = v * c + np.cross(k, v) * s + k * np.sum(k * v, axis=1, keepdims=True) * (1 - c)
    keep = norm < 1e-12
    out[keep] = frames[keep]
    return out


def _horizontal(frames: np.ndarray) -> np.ndarray:
    """ABOP ``$``: roll about H so that L is horizontal (L = V x H / |V x H|, U = H x L)."""
    h = frames[:, :, 0]
    l = np.cross(UP, h)
    norm = np.linalg.norm(l, axis=1)
    ok = norm > 1e-9
    out = frames.copy()
    l = l[ok] / norm[ok, None]
    out[ok, :, 1] = l
    out[ok, :, 2] = np.cross(h[ok], l)
    return out


def _table(names) -> np.ndarray:
    """Lookup table over op codes: ``_table(names)[ops]`` is a fast ``isin``."""
    t = np.zeros(256, dtype=bool)
    t[[OP[n] for n in names]] = True
    return t


STEERING = _table(ROTATIONS + ("horizontal",))
MOVES = _table(("stem", "move"))
TURTLE_3D = _table(set(ROTATIONS + ("horizontal",)) - set(PLANAR_ROTATIONS))
PLANAR = _table(PLANAR_ROTATIONS)
POLYGON_STARTS = _table(("polygon_start", "flower_polygon_start"))
QUERIED = _table(set(OPS) - {"none", "push", "pop", "cut", "polygon_end", "color"})


class Orientation:
    """Turtle frames at the queried positions, kept compact until a subset is asked for."""

    def __init__(self, theta=None, frames=None, after=None, before=None) -> None:
        self.theta, self.event_frames, self.after_index, self.before_index = theta, frames, after, before

    def frames(self, sel: np.ndarray, before: bool = False) -> np.ndarray:
        if self.theta is not None:
            t = np.radians(self.theta[sel])
            c, s = np.cos(t), np.sin(t)
            f = np.zeros((len(t), 3, 3))
            f[:, 0, 0], f[:, 1, 0], f[:, 0, 1], f[:, 1, 1], f[:, 2, 2] = -s, c, c, s, -1.0
            return f
        index = (self.before_index if before else self.after_index)[sel]
        out = self.event_frames[np.maximum(index, 0)]
        out[index < 0] = INITIAL_FRAME
        return out

    def headings(self, sel: np.ndarray) -> np.ndarray:
        """H before each selected op (the direction a move at that op goes)."""
        if self.theta is not None:
            t = np.radians(self.theta[sel])
            return np.stack([-np.sin(t), np.cos(t), np.zeros(len(t))], axis=1)
        return self.frames(sel, before=True)[:, :, 0]


def _frames(q_ops: np.ndarray, q_args: np.ndarray, queries: np.ndarray, brackets: Brackets, s: TurtleSettings) -> Orientation:
    """3-D frames: products of rotations along paths, or level by level where the state steers."""
    steering = STEERING[q_ops]
    if s.susceptibility > 0:
        steering |= MOVES[q_ops]
    count = brackets.path_count(queries, steering)  # steering ops on the path of each query
    ev = np.flatnonzero(steering)  # events, as indices into the queries
    count_ev = count[ev]
    ev_ops = q_ops[ev]
    parent = last_on_path(count_ev, ev, count_ev - 1, ev)  # strict: one fewer event on the path
    axis, degrees = _rotation_of(ev_ops, q_args[ev], s.angle)
    state_dependent = (ev_ops == OP["horizontal"]) | MOVES[ev_ops]
    if not state_dependent.any():
        acc, jump = local_quaternions(axis, degrees), parent.copy()
        active = np.flatnonzero(jump >= 0)
        while len(active):  # pointer doubling: acc = product of rotations from root to each event
            acc[:, active] = quaternion_product(acc[:, jump[active]], acc[:, active])
            jump[active] = jump[jump[active]]
            active = active[jump[active] >= 0]
        frames = np.matmul(INITIAL_FRAME, quaternion_matrices(acc))
    else:
        frames = np.empty((len(ev), 3, 3))
        local = rotation_matrices(axis, degrees)
        tropism = np.asarray(s.tropism, dtype=np.float64)
        order = np.argsort(count_ev, kind="stable")
        bounds = np.searchsorted(count_ev[order], np.arange(1, count_ev.max(initial=0) + 2))
        for level in range(len(bounds) - 1):  # every event whose path holds `level+1` events, at once
            sel = order[bounds[level]:bounds[level + 1]]
            p = parent[sel]
            base = frames[np.maximum(p, 0)]
            base[p < 0] = INITIAL_FRAME
            out = np.matmul(base, local[sel])
            sd = state_dependent[sel]
            if sd.any():
                hz = ev_ops[sel] == OP["horizontal"]
                out[hz] = _horizontal(base[hz])
                bend = sd & ~hz
                out[bend] = _bend(base[bend], tropism, s.susceptibility)
            frames[sel] = out
    m = np.arange(len(queries))
    after = last_on_path(count_ev, ev, count, m)
    before = after
    if state_dependent.any():
        before = after.copy()
        before[ev] = parent  # an event's own frame comes after it; before it is its parent's
    return Orientation(frames=frames, after=after, before=before)


def _planar_frames(q_ops: np.ndarray, q_args: np.ndarray, queries: np.ndarray, brackets: Brackets, s: TurtleSettings) -> Orientation:
    """Planar case (+, -, | only): the heading angle is a plain sum along the path."""
    turning = np.flatnonzero(PLANAR[q_ops])
    turns = np.zeros(len(q_ops))
    turns[turning] = _rotation_of(q_ops[turning], q_args[turning], s.angle)[1]
    return Orientation(theta=brackets.path_sum(queries, turns))


def interpret(ops: np.ndarray, args: np.ndarray, settings: TurtleSettings) -> TurtleResult:
    """Run the turtle over an op stream (one op per element; ``args`` NaN where none was given)."""
    s = settings
    ops = np.asarray(ops, dtype=np.uint8)
    args = np.asarray(args, dtype=np.float64)
    brackets = Brackets.build(ops == OP["push"], ops == OP["pop"])
    queries = np.flatnonzero(QUERIED[ops])
    q_ops, q_args = ops[queries], args[queries]
    q_depth = brackets.depth[queries]
    q_closing = brackets.closing[queries]
    used = np.zeros(256, dtype=bool)
    used[q_ops] = True
    planar = s.susceptibility == 0 and not (used & TURTLE_3D).any()
    orientation = (_planar_frames if planar else _frames)(q_ops, q_args, queries, brackets, s)

    in_polygon = None
    if (used & POLYGON_STARTS).any():
        starts_polygon = POLYGON_STARTS[ops]
        open_count = np.cumsum(starts_polygon.view(np.int8) - (ops == OP["polygon_end"]).view(np.int8), dtype=np.int32)
        in_polygon = open_count[queries] > 0
    is_move = MOVES[q_ops]
    moves = np.flatnonzero(is_move)
    length = np.where(np.isnan(q_args[moves]), s.step * powers(s.length_factor, q_depth[moves]), s.step * q_args[moves])
    disp = np.zeros((len(queries), 3))
    disp[moves] = orientation.headings(moves) * length[:, None]
    position = brackets.path_sum(queries, disp)

    drawn_mask = q_ops == OP["stem"]
    if in_polygon is not None:
        drawn_mask &= ~in_polygon
    drawn = np.flatnonzero(drawn_mask)
    ends = position[drawn]
    starts = ends - disp[drawn]
    seg_len = np.zeros(len(queries))
    seg_len[moves] = length
    seg_len[~drawn_mask] = 0.0
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])  # drawn length before each query
    queries_before = np.concatenate([[0], np.cumsum(QUERIED[ops], dtype=np.int32)])  # n + 1
    closing = q_closing[drawn]
    within = cum[queries_before[closing]]  # drawn length before the end of the branch
    remaining = within - cum[drawn + 1]  # drawn descendants of each segment
    radius = _widths(q_ops, q_args, queries, brackets, drawn, q_depth, s)
    r_start = r_end = radius
    if s.taper > 0 and len(drawn):
        enc = brackets.enclosing[queries[drawn]]
        branch = within - np.where(enc >= 0, cum[queries_before[np.maximum(enc, 0)]], 0.0)
        scale = np.maximum(branch, 1e-300)
        r_start = radius * (1.0 - s.taper * (1.0 - np.sqrt(np.clip((remaining + seg_len[drawn]) / scale, 0, 1))))
        r_end = radius * (1.0 - s.taper * (1.0 - np.sqrt(np.clip(remaining / scale, 0, 1))))
    tips = drawn[remaining <= 0]

    def organs(name: str):
        sel = np.flatnonzero(q_ops == OP[name])
        size = np.where(np.isnan(q_args[sel]), 1.0, q_args[sel])
        return position[sel], orientation.frames(sel), size

    leaf_p, leaf_f, leaf_s = organs("leaf")
    flower_p, flower_f, flower_s = organs("flower")
    vertices, faces, flower_faces, count = _polygons(ops, queries, q_ops, position, in_polygon, is_move)
    return TurtleResult(
        starts, ends, r_start, r_end, leaf_p, leaf_f, leaf_s,
        position[tips], orientation.frames(tips), np.ones(len(tips)), flower_p, flower_f, flower_s,
        vertices, faces, flower_faces, count, int(brackets.depth.max(initial=0)), bool(planar),
    )


def _widths(q_ops, q_args, queries, brackets: Brackets, drawn: np.ndarray, q_depth, s: TurtleSettings) -> np.ndarray:
    """Stem radius at each drawn op: ``!(w)`` sets (times width_scale), ``!`` multiplies by width_decrement,
    and otherwise the radius shrinks by width_factor per branch order."""
    base = s.width * powers(s.width_factor, q_depth[drawn])
    is_width = q_ops == OP["width"]
    if not is_width.any():
        return base
    is_set = is_width & ~np.isnan(q_args)
    decs = brackets.path_count(queries, is_width & ~is_set)
    if not is_set.any():
        return base * s.width_decrement ** decs[drawn]
    sets = np.flatnonzero(is_set)
    set_count = brackets.path_count(queries, is_set)
    nearest = last_on_path(set_count[sets], sets, set_count[drawn], drawn)
    has = nearest >= 0
    at = sets[np.maximum(nearest, 0)]
    value = np.where(has, q_args[at] * s.width_scale, base)
    since = decs[drawn] - np.where(has, decs[at], 0)
    return value * s.width_decrement ** since


def _polygons(ops, queries, q_ops, position, in_polygon, is_move):
    """ABOP ``{ ... }`` polygons: vertices at ``.`` (when the polygon has any), else at the start and
    after every move inside; triangulated as fans. Returns vertices, leaf faces, flower faces, count."""
    empty = np.zeros((0, 3), np.int64)
    if in_polygon is None:
        return np.zeros((0, 3)), empty, empty, 0
    is_start = (ops == OP["polygon_start"]) | (ops == OP["flower_polygon_start"])
    poly_id = np.cumsum(is_start)
    count = int(poly_id[-1]) + 1
    petal = np.zeros(count, dtype=bool)
    petal[poly_id[ops == OP["flower_polygon_start"]]] = True
    q_id = poly_id[queries]
    has_dots = np.zeros(count, dtype=bool)
    dots = q_ops == OP["vertex"]
    has_dots[q_id[dots & in_polygon]] = True
    q_start = (q_ops == OP["polygon_start"]) | (q_ops == OP["flower_polygon_start"])
    record = in_polygon & np.where(has_dots[q_id], dots, q_start | is_move)
    ids = q_id[record]
    verts = position[record]
    if len(ids) == 0:
        return np.zeros((0, 3)), empty, empty, 0
    first = np.searchsorted(ids, ids, side="left")
    local = np.arange(len(ids)) - first
    k = np.flatnonzero(local >= 2)
    faces = np.stack([first[k], k - 1, k], axis=1)
    is_petal = petal[ids[k]]
    return verts, faces[~is_petal], faces[is_petal], int(len(np.unique(ids[k])))
