"""Bracket structure of a turtle string, vectorized: depth, enclosing branch, and path sums.

The turtle state at a symbol depends only on the symbols on its *path* (those
before it that are not inside a branch already closed). Sums along paths are
``cumsum(v)`` minus what the branches closed so far hold at their own level; a
branch's own-level sum is its whole sum (two lookups in ``cumsum(v)``) less its
children's, so the work per symbol is a cumsum and one monotone gather.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _small(a: np.ndarray) -> np.ndarray:
    """Narrow non-negative ints so numpy's stable sort is a radix sort."""
    return a.astype(np.uint16) if len(a) == 0 or a.max() < 2**16 else a


@dataclass(frozen=True)
class Brackets:
    """Bracket structure: depth after every position, and the branches (by level) with their brackets.

    ``push_at``/``pop_at``: each branch's brackets; ``parent``: the index of the enclosing branch
    (-1 at the root); ``pop_rank``: how many pops come before the branch's pop. Per bracket, in
    string order: ``bracket_at`` its position and ``branch_after`` the branch a position after it
    is in; ``rank[i]`` is the index of the last bracket at or before i (-1 before the first).
    """

    n: int
    depth: np.ndarray
    rank: np.ndarray
    bracket_at: np.ndarray
    branch_after: np.ndarray
    push_at: np.ndarray
    pop_at: np.ndarray
    parent: np.ndarray
    pop_rank: np.ndarray

    @classmethod
    def build(cls, is_push: np.ndarray, is_pop: np.ndarray) -> "Brackets":
        step = is_push.view(np.int8) - is_pop.view(np.int8)
        depth = np.cumsum(step, dtype=np.int32)
        is_bracket = is_push | is_pop
        brackets = np.flatnonzero(is_bracket)
        bracket_is_pop = is_pop[brackets]
        level = depth[brackets] + bracket_is_pop  # a push and its pop share a level
        order = np.argsort(_small(level), kind="stable")
        by_level = brackets[order]
        pushes, pops = by_level[0::2], by_level[1::2]  # balanced: push, pop alternate within a level
        push_level = depth[pushes]
        # the parent branch of each push: the last push one level up, before it
        parent = np.full(len(pushes), -1, dtype=np.int64)
        bounds = np.searchsorted(push_level, np.arange(push_level.max() + 2 if len(pushes) else 1))
        for d in range(2, len(bounds) - 1):
            here, up = slice(bounds[d], bounds[d + 1]), slice(bounds[d - 1], bounds[d])
            parent[here] = bounds[d - 1] + np.searchsorted(pushes[up], pushes[here]) - 1
        branch_after = np.empty(len(brackets), dtype=np.int64)
        branch_after[order[0::2]] = np.arange(len(pushes))
        branch_after[order[1::2]] = parent
        pop_rank = (np.cumsum(bracket_is_pop, dtype=np.int64) - 1)[order[1::2]]
        rank = np.cumsum(is_bracket, dtype=np.int32) - 1
        return cls(len(is_push), depth, rank, brackets, branch_after, pushes, pops, parent, pop_rank)

    def _branch_at(self, positions: np.ndarray) -> np.ndarray:
        """Innermost branch enclosing each position (-1 outside all); a push is inside its own branch."""
        r = self.rank[positions]
        return np.where(r >= 0, self.branch_after[np.maximum(r, 0)] if len(self.branch_after) else -1, -1)

    def enclosing(self, positions: np.ndarray) -> np.ndarray:
        """The push of the innermost branch around each position (-1 outside every branch)."""
        b = self._branch_at(positions)
        return np.where(b >= 0, self.push_at[np.maximum(b, 0)] if len(self.push_at) else -1, -1)

    def closing(self, positions: np.ndarray) -> np.ndarray:
        """The pop that closes the innermost branch around each position (n outside every branch)."""
        b = self._branch_at(positions)
        return np.where(b >= 0, self.pop_at[np.maximum(b, 0)] if len(self.pop_at) else self.n, self.n)

    def pops_before(self, positions: np.ndarray) -> np.ndarray:
        """How many pops lie at positions before each of ``positions`` (which are no pops themselves)."""
        return (self.rank[positions] + 1 - self.depth[positions]) // 2

    def paths(self, positions: np.ndarray, before: np.ndarray | None = None) -> "PathSums":
        """Path sums over sorted ``positions``; ``before[i]`` (n + 1 long), when known, counts positions < i."""
        return PathSums(self, positions, before)

    def path_count(self, positions: np.ndarray, marked: np.ndarray) -> np.ndarray:
        """How many marked positions lie on the path of each of ``positions`` (a superset of the marked)."""
        return self.paths(positions).count(marked)


class PathSums:
    """Path sums of values given at one fixed set of sorted positions (the lookups shared by all sums)."""

    def __init__(self, brackets: Brackets, positions: np.ndarray, before: np.ndarray | None = None) -> None:
        if before is None:
            marked = np.zeros(brackets.n, dtype=np.int32)
            marked[positions] = 1
            before = np.concatenate([[0], np.cumsum(marked, dtype=np.int32)])
        self.start, self.stop = before[brackets.push_at], before[brackets.pop_at]  # [push, pop) of each branch
        self.has_parent = np.flatnonzero(brackets.parent >= 0)
        self.parent = brackets.parent[self.has_parent]
        self.pop_rank = brackets.pop_rank
        self.closed_before = brackets.pops_before(positions)  # monotone: sequential lookups

    def sum(self, values: np.ndarray) -> np.ndarray:
        """Sums along the path of every position (inclusive) of ``values`` (one per position)."""
        total = np.cumsum(values, dtype=np.float64)
        if len(self.start) == 0 or len(values) == 0:
            return total
        padded = np.concatenate([[0.0], total])
        inside = padded[self.stop] - padded[self.start]
        own = inside - np.bincount(self.parent, weights=inside[self.has_parent], minlength=len(inside))
        closed = np.zeros(len(own) + 1)
        closed[1 + self.pop_rank] = own
        np.cumsum(closed, out=closed)
        total -= closed[self.closed_before]
        return total

    def count(self, marked: np.ndarray) -> np.ndarray:
        """How many marked positions lie on each path."""
        return np.rint(self.sum(marked.astype(np.float64))).astype(np.int64)


def last_on_path(counts_marked: np.ndarray, marked: np.ndarray, counts_query: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Index into ``marked`` of the nearest marked ancestor-or-self of each query (-1 if none).

    With ``c`` = number of marked positions on a path, the nearest marked ancestor of
    query i is the last marked position <= i whose own count is c[i]: marked
    positions after it with the same count would have to be inside a closed branch
    that started after it, and so have a larger count.
    """
    n = int(max(marked.max(initial=0), queries.max(initial=0))) + 1
    order = np.argsort(counts_marked, kind="stable")
    keys = counts_marked[order].astype(np.int64) * n + marked[order]
    j = np.searchsorted(keys, counts_query.astype(np.int64) * n + queries, side="right") - 1
    jc = np.maximum(j, 0)
    ok = (j >= 0) & (counts_query > 0)
    if len(keys):
        ok &= keys[jc] // n == counts_query
    return np.where(ok, order[jc] if len(order) else 0, -1)
