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
    """For every position: bracket depth after it, its innermost enclosing push, and the pop closing it.

    ``enclosing[i]`` is -1 and ``closing[i]`` is n for positions outside every branch;
    ``pops_before[i]`` counts pops at positions < i (length n + 1). Branches, by level:
    ``push_at``/``pop_at`` their brackets, ``parent`` the index of the enclosing branch (-1 at the root).
    """

    n: int
    depth: np.ndarray
    enclosing: np.ndarray
    closing: np.ndarray
    pops_before: np.ndarray
    push_at: np.ndarray
    pop_at: np.ndarray
    parent: np.ndarray

    @classmethod
    def build(cls, is_push: np.ndarray, is_pop: np.ndarray) -> "Brackets":
        n = len(is_push)
        step = is_push.view(np.int8) - is_pop.view(np.int8)
        depth = np.cumsum(step, dtype=np.int32)
        is_bracket = is_push | is_pop
        brackets = np.flatnonzero(is_bracket)
        level = depth[brackets] + is_pop[brackets]  # a push and its pop share a level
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
        match_pop = np.full(n + 1, n, dtype=np.int64)
        match_pop[pushes] = pops
        seen = np.full(len(brackets), -1, dtype=np.int64)  # what a position after each bracket is enclosed by
        seen[order[0::2]] = pushes
        seen[order[1::2]] = np.where(parent >= 0, pushes[np.maximum(parent, 0)] if len(pushes) else -1, -1)
        rank = np.cumsum(is_bracket, dtype=np.int32) - 1  # index of the last bracket at or before i
        enclosing = np.where(rank >= 0, seen[np.maximum(rank, 0)] if len(seen) else -1, -1)
        closing = match_pop[enclosing]  # enclosing == -1 -> match_pop[-1] == n
        pops_before = np.concatenate([[0], np.cumsum(is_pop, dtype=np.int32)])
        return cls(n, depth, enclosing, closing, pops_before, pushes, pops, parent)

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
        self.pop_rank = brackets.pops_before[brackets.pop_at]
        self.closed_before = brackets.pops_before[positions]  # monotone: a sequential gather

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
