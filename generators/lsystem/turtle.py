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


def _frames(ops: np.ndarray, args: np.ndarray, brackets: Brackets, s: TurtleSettings, queries: np.ndarray):
    """Frames after each query position and before it (they differ only at steering ops)."""
    steering = np.isin(ops, [OP[n] for n in ROTATIONS + ("horizontal",)])
    if s.susceptibility > 0:
        steering |= np.isin(ops, [OP["stem"], OP["move"]])
    events = np.flatnonzero(steering)
    ev_ops, ev_args = ops[events], args[events]
    count_ev = brackets.path_count(events, events)
    count_q = brackets.path_count(events, queries)
    parent = last_on_path(count_ev, events, count_ev - 1, events)  # strict: one fewer event on the path
    axis, degrees = _rotation_of(ev_ops, ev_args, s.angle)
    state_dependent = np.isin(ev_ops, [OP["horizontal"], OP["stem"], OP["move"]])
    frames = np.empty((len(events), 3, 3))
    if not state_dependent.any():
        acc, jump = local_quaternions(axis, degrees), parent.copy()
        active = np.flatnonzero(jump >= 0)
        while len(active):  # pointer doubling: acc = product of rotations from root to each event
            acc[:, active] = quaternion_product(acc[:, jump[active]], acc[:, active])
            jump[active] = jump[jump[active]]
            active = active[jump[active] >= 0]
        frames = np.matmul(INITIAL_FRAME, quaternion_matrices(acc))
    else:
        local = rotation_matrices(axis, degrees)
        tropism = np.asarray(s.tropism, dtype=np.float64)
        order = np.argsort(count_ev, kind="stable")
        bounds = np.searchsorted(count_ev[order], np.arange(1, count_ev.max(initial=0) + 2))
        for level in range(len(bounds) - 1):  # every event whose path holds `level+1` events, at once
            sel = order[bounds[level]:bounds[level + 1]]
            p = parent[sel]
            base = np.where((p >= 0)[:, None, None], frames[np.maximum(p, 0)], INITIAL_FRAME)
            out = np.matmul(base, local[sel])
            sd = state_dependent[sel]
            if sd.any():
                hz = ev_ops[sel] == OP["horizontal"]
                out[hz] = _horizontal(base[hz])
                bend = sd & ~hz
                out[bend] = _bend(base[bend], tropism, s.susceptibility)
            frames[sel] = out
    nearest = last_on_path(count_ev, events, count_q, queries)
    after = np.where((nearest >= 0)[:, None, None], frames[np.maximum(nearest, 0)], INITIAL_FRAME)
    before = after
    if state_dependent.any():
        is_event = nearest >= 0
        is_event[is_event] = events[nearest[is_event]] == queries[is_event]
        prev = np.where(is_event, parent[np.maximum(nearest, 0)], nearest)
        before = np.where((prev >= 0)[:, None, None], frames[np.maximum(prev, 0)], INITIAL_FRAME)
    return after, before


def _planar_frames(ops: np.ndarray, args: np.ndarray, brackets: Brackets, s: TurtleSettings, queries: np.ndarray):
    """Planar case (+, -, | only): the heading angle is a plain sum along the path."""
    turning = np.flatnonzero(np.isin(ops, [OP[n] for n in PLANAR_ROTATIONS]))
    _, degrees = _rotation_of(ops[turning], args[turning], s.angle)
    theta = np.radians(brackets.path_sum(turning, degrees, queries))
    c, sn = np.cos(theta), np.sin(theta)
    frames = np.zeros((len(queries), 3, 3))
    frames[:, 0, 0], frames[:, 1, 0] = -sn, c
    frames[:, 0, 1], frames[:, 1, 1] = c, sn
    frames[:, 2, 2] = -1.0
    return frames, frames


def interpret(ops: np.ndarray, args: np.ndarray, settings: TurtleSettings) -> TurtleResult:
    """Run the turtle over an op stream (one op per element; ``args`` NaN where none was given)."""
    s = settings
    ops = np.asarray(ops, dtype=np.uint8)
    args = np.asarray(args, dtype=np.float64)
    brackets = Brackets.build(ops == OP["push"], ops == OP["pop"])
    depth = brackets.depth
    starts_polygon = (ops == OP["polygon_start"]) | (ops == OP["flower_polygon_start"])
    poly_open = np.cumsum(starts_polygon.astype(np.int32) - (ops == OP["polygon_end"]), dtype=np.int32)
    in_polygon = poly_open > 0
    moving = np.isin(ops, [OP["stem"], OP["move"]])
    organ = np.isin(ops, [OP["leaf"], OP["flower"], OP["polygon_start"], OP["flower_polygon_start"], OP["vertex"]])
    queries = np.flatnonzero(moving | organ)
    used = set(np.unique(ops).tolist())
    planar = s.susceptibility == 0 and not used & {OP[n] for n in set(ROTATIONS + ("horizontal",)) - set(PLANAR_ROTATIONS)}
    after, before = (_planar_frames if planar else _frames)(ops, args, brackets, s, queries)

    q_ops, q_args, q_depth = ops[queries], args[queries], depth[queries]
    is_move = np.isin(q_ops, [OP["stem"], OP["move"]])
    length = np.where(np.isnan(q_args), s.step * s.length_factor ** q_depth, s.step * q_args)
    moves = queries[is_move]
    disp = before[is_move, :, 0] * length[is_move, None]
    position = brackets.path_sum(moves, disp, queries)

    drawn = is_move & (q_ops == OP["stem"]) & ~in_polygon[queries]
    d_pos = queries[drawn]
    ends = position[drawn]
    starts = ends - disp[drawn[is_move]]
    seg_len = length[drawn]
    radius = _widths(ops, args, brackets, d_pos, s)
    r_start, r_end = radius, radius
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    below = lambda p: np.searchsorted(d_pos, p, side="left")  # drawn segments strictly before p  # noqa: E731
    remaining = cum[below(brackets.closing[d_pos])] - cum[below(d_pos) + 1]  # drawn descendants
    if s.taper > 0 and len(d_pos):
        enc = brackets.enclosing[d_pos]
        branch = cum[below(brackets.closing[d_pos])] - np.where(enc >= 0, cum[below(np.maximum(enc, 0))], 0.0)
        fraction = lambda x: 1.0 - s.taper * (1.0 - np.sqrt(np.clip(x / np.maximum(branch, 1e-300), 0, 1)))  # noqa: E731
        r_start, r_end = radius * fraction(remaining + seg_len), radius * fraction(remaining)
    tips = remaining <= 0

    def organs(name: str):
        m = q_ops == OP[name]
        size = np.where(np.isnan(q_args[m]), 1.0, q_args[m])
        return position[m], after[m], size

    leaf_p, leaf_f, leaf_s = organs("leaf")
    flower_p, flower_f, flower_s = organs("flower")
    vertices, faces, flower_faces, count = _polygons(ops, queries, q_ops, position, in_polygon, is_move)
    return TurtleResult(
        starts, ends, r_start, r_end, leaf_p, leaf_f, leaf_s,
        ends[tips], after[drawn][tips], np.ones(int(tips.sum())), flower_p, flower_f, flower_s,
        vertices, faces, flower_faces, count, int(depth.max(initial=0)), bool(planar),
    )


def _widths(ops: np.ndarray, args: np.ndarray, brackets: Brackets, drawn: np.ndarray, s: TurtleSettings) -> np.ndarray:
    """Stem radius at each drawn op: ``!(w)`` sets (times width_scale), ``!`` multiplies by width_decrement,
    and otherwise the radius shrinks by width_factor per branch order."""
    width_ops = np.flatnonzero(ops == OP["width"])
    base = s.width * s.width_factor ** brackets.depth[drawn].astype(np.float64)
    if len(width_ops) == 0:
        return base
    is_set = ~np.isnan(args[width_ops])
    sets, decs = width_ops[is_set], width_ops[~is_set]
    dec_count = brackets.path_count(decs, drawn) if len(decs) else np.zeros(len(drawn), np.int64)
    if len(sets) == 0:
        return base * s.width_decrement ** dec_count
    set_count = brackets.path_count(sets, sets)
    nearest = last_on_path(set_count, sets, brackets.path_count(sets, drawn), drawn)
    dec_at_set = brackets.path_count(decs, sets) if len(decs) else np.zeros(len(sets), np.int64)
    has = nearest >= 0
    value = np.where(has, args[sets][np.maximum(nearest, 0)] * s.width_scale, base)
    since = dec_count - np.where(has, dec_at_set[np.maximum(nearest, 0)], 0)
    return value * s.width_decrement ** since


def _polygons(ops, queries, q_ops, position, in_polygon, is_move):
    """ABOP ``{ ... }`` polygons: vertices at ``.`` (when the polygon has any), else at the start and
    after every move inside; triangulated as fans. Returns vertices, leaf faces, flower faces, count."""
    is_start = (ops == OP["polygon_start"]) | (ops == OP["flower_polygon_start"])
    poly_id = np.cumsum(is_start)
    count = int(poly_id[-1]) + 1 if len(poly_id) else 1
    petal = np.zeros(count, dtype=bool)
    petal[poly_id[ops == OP["flower_polygon_start"]]] = True
    q_in = in_polygon[queries]
    q_id = poly_id[queries]
    has_dots = np.zeros(count, dtype=bool)
    dots = q_ops == OP["vertex"]
    has_dots[q_id[dots & q_in]] = True
    q_start = (q_ops == OP["polygon_start"]) | (q_ops == OP["flower_polygon_start"])
    record = q_in & np.where(has_dots[q_id], dots, q_start | is_move)
    ids = q_id[record]
    verts = position[record]
    empty = np.zeros((0, 3), np.int64)
    if len(ids) == 0:
        return np.zeros((0, 3)), empty, empty, 0
    first = np.searchsorted(ids, ids, side="left")
    local = np.arange(len(ids)) - first
    k = np.flatnonzero(local >= 2)
    faces = np.stack([first[k], k - 1, k], axis=1)
    is_petal = petal[ids[k]]
    return verts, faces[~is_petal], faces[is_petal], int(len(np.unique(ids[k])))
