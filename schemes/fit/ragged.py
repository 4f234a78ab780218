"""Ragged runs of points: many index ranges of one point array, handled whole-array.

A *run* is an inclusive index range ``first..last`` of a point array; a batch of runs
(all the candidate segments of all the strokes of a drawing) is two index arrays. Each
helper here is a few numpy calls whatever the number of runs, so that the fit's loops
run over rounds, never over strokes or segments.
"""

from __future__ import annotations

from typing import NamedTuple, cast

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


class Runs(NamedTuple):
    """The points of runs ``first..last`` laid end to end.

    Attributes
    ----------
    owner : (K,) int
        The run each entry belongs to.
    index : (K,) int
        The entry's index into the point array.
    start : (R,) int
        Where each run's entries begin (``count`` entries each).
    count : (R,) int
    """

    owner: IntArray
    index: IntArray  # type: ignore[assignment]  # shadows tuple.index, never called
    start: IntArray
    count: IntArray  # type: ignore[assignment]  # shadows tuple.count, never called

    @property
    def first(self) -> NDArray[np.bool_]:
        """Whether each entry is the first of its run."""
        out = np.zeros(len(self.owner), dtype=bool)
        out[self.start[self.count > 0]] = True
        return out

    @property
    def last(self) -> NDArray[np.bool_]:
        out = np.zeros(len(self.owner), dtype=bool)
        out[(self.start + self.count - 1)[self.count > 0]] = True
        return out

    def sum(self, values: FloatArray) -> FloatArray:
        """Per run, the sum of ``values`` (one per entry; 1-d or 2-d), in entry order."""
        m = len(self.count)
        if values.ndim == 1:
            return cast(FloatArray, np.bincount(self.owner, values, minlength=m))
        return np.stack(
            [np.bincount(self.owner, values[:, j], minlength=m) for j in range(values.shape[1])],
            axis=1,
        )

    def max(self, values: FloatArray) -> FloatArray:
        """Per run, its largest value (-inf for an empty run)."""
        out = np.full(len(self.count), -np.inf)
        full = self.count > 0
        if full.any():
            out[full] = np.maximum.reduceat(values, self.start[full])
        return out

    def argmax(self, values: FloatArray) -> IntArray:
        """Per run (of at least one entry), the entry of its largest value (the first
        of equal ones; NaN values never count)."""
        top = self.max(values)
        at = np.where(values == top[self.owner], np.arange(len(values)), len(values))
        return np.minimum.reduceat(at, self.start)


def runs(first: IntArray, last: IntArray) -> Runs:
    """The entries of the runs ``first[r]..last[r]`` (inclusive; empty where
    ``last < first``)."""
    count = np.maximum(np.asarray(last) - np.asarray(first) + 1, 0).astype(np.intp)
    start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.intp)
    owner = np.repeat(np.arange(len(count), dtype=np.intp), count)
    local = np.arange(len(owner), dtype=np.intp) - start[owner]
    return Runs(owner, np.asarray(first, dtype=np.intp)[owner] + local, start, count)


def restarted_cumsum(values: FloatArray, starts: IntArray) -> FloatArray:
    """Cumulative sums of ``values`` restarted at each index of ``starts`` (sorted, the
    first 0): each group's as ``np.cumsum`` of that group alone would give."""
    return _restarted(np.add, values, starts)


def restarted_max(values: FloatArray, starts: IntArray) -> FloatArray:
    """Running maxima of ``values`` restarted at each index of ``starts`` (as
    :func:`restarted_cumsum`)."""
    return _restarted(np.maximum, values, starts)


def _restarted(op: np.ufunc, values: FloatArray, starts: IntArray) -> FloatArray:
    """``op.accumulate`` of each group alone. The groups are taken one class of sizes at a
    time as rows of a padded matrix, so that no group's result carries another's
    rounding (a global accumulation less each group's offset would)."""
    n = len(values)
    bounds = np.append(np.asarray(starts, dtype=np.intp), n)
    sizes = np.diff(bounds)
    out = np.empty(n)
    if len(sizes) == 1:
        return op.accumulate(values, out=out)
    mantissa, exponent = np.frexp(np.maximum(sizes, 1))
    size_class = exponent - (mantissa == 0.5)  # ceil(log2(size)), exactly
    for k in np.flatnonzero(np.bincount(size_class[sizes > 0])):
        rows = np.flatnonzero((size_class == k) & (sizes > 0))
        width = int(sizes[rows].max())
        col = np.arange(width)
        take = bounds[rows][:, None] + col[None, :]
        inside = col[None, :] < sizes[rows][:, None]
        block = values[np.minimum(take, n - 1)]  # past a group's end: never read back
        out[take[inside]] = op.accumulate(block, axis=1)[inside]
    return out


def search(
    values: FloatArray, first: IntArray, last: IntArray, v: FloatArray, side: str = "left"
) -> IntArray:
    """``np.searchsorted`` of each ``v[i]`` in its run ``values[first[i]..last[i]]``
    (sorted): an index into ``values`` from ``first[i]`` to ``last[i] + 1``. A bisection,
    whole-array over the queries: exact, and blind to the other runs (one global search
    would need a key that mixes the runs' values, and their rounding)."""
    lo = np.asarray(first, dtype=np.intp).copy()
    hi = np.asarray(last, dtype=np.intp) + 1
    one = len(lo) and (lo == lo[0]).all() and (hi == hi[0]).all()
    if one and not np.isnan(v).any():  # one run (the usual case): numpy's own search
        a, b = int(lo[0]), int(hi[0])
        found = np.searchsorted(values[a:b], v, side=side)  # type: ignore[call-overload]
        return np.asarray(found, dtype=np.intp) + a
    top = max(len(values) - 1, 0)
    while True:
        active = lo < hi
        if not active.any():
            return lo
        mid = (lo + hi) // 2
        at = values[np.minimum(mid, top)]
        right = active & ((at < v) if side == "left" else (at <= v))
        lo = np.where(right, mid + 1, lo)
        hi = np.where(active & ~right, mid, hi)


def dot2(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise dot products of (K, 2) arrays (a sum over a length-2 axis is numpy's
    slowest reduction: its inner loop runs twice per row)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
