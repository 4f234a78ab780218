"""Ragged batches of polylines: concatenated points plus offsets.

Every kernel works on a whole :class:`Batch` at once, so that the many polylines of
one file go through a subdivision step together, as a fixed number of whole-array
numpy expressions.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True, eq=False)
class Batch:
    """Many polylines of one dimension, stored end to end.

    Attributes
    ----------
    points : (N, d) float
        All points, polyline after polyline; ``d`` is 2 or 3.
    offsets : (m + 1,) int
        Polyline ``k`` is ``points[offsets[k]:offsets[k + 1]]``.
    closed : (m,) bool
        Whether each polyline is closed (its last point joins its first).
    normals : (N, 2) float or None
        Unit normals at the points (circle-fit and conic-fit), else None.
    """

    points: FloatArray
    offsets: IntArray
    closed: NDArray[np.bool_]
    normals: FloatArray | None = None
    _topology: Topology | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_polylines(
        cls,
        polylines: Sequence[ArrayLike],
        closed: bool | Sequence[bool] = False,
        normals: Sequence[ArrayLike | None] | None = None,
    ) -> Batch:
        """Concatenate separate polylines.

        No validation: see :func:`~circlesub.schemes.gate.validate`.
        """
        arrays = [np.asarray(p, dtype=np.float64) for p in polylines]
        counts = np.array([len(a) for a in arrays], dtype=np.intp)
        offsets = np.zeros(len(arrays) + 1, dtype=np.intp)
        np.cumsum(counts, out=offsets[1:])
        dim = arrays[0].shape[1] if arrays and arrays[0].ndim == 2 else 2
        points = np.concatenate(arrays) if arrays else np.empty((0, dim))
        flags = np.broadcast_to(np.asarray(closed, dtype=bool), (len(arrays),)).copy()
        stacked = None
        if normals is not None and any(n is not None for n in normals):
            stacked = np.concatenate(
                [
                    np.full((len(a), 2), np.nan) if n is None else np.asarray(n, np.float64)
                    for a, n in zip(arrays, normals, strict=True)
                ]
            )
        return cls(points, offsets, flags, stacked)

    @property
    def dim(self) -> int:
        return int(self.points.shape[1])

    @property
    def count(self) -> int:
        """Number of polylines."""
        return len(self.closed)

    @property
    def sizes(self) -> IntArray:
        """Number of points of each polyline."""
        return np.diff(self.offsets)

    def polyline(self, k: int) -> FloatArray:
        return self.points[self.offsets[k] : self.offsets[k + 1]]

    def split(self) -> list[FloatArray]:
        """The polylines as separate (views of) arrays."""
        return np.split(self.points, self.offsets[1:-1])

    def select(self, keep: ArrayLike) -> Batch:
        """The sub-batch of the polylines whose indices are in ``keep`` (in that order)."""
        keep = np.asarray(keep, dtype=np.intp)
        sizes = self.sizes[keep]
        offsets = np.zeros(len(keep) + 1, dtype=np.intp)
        np.cumsum(sizes, out=offsets[1:])
        # Point indices of the kept polylines: a ragged arange, no loop.
        starts = np.repeat(self.offsets[keep] - offsets[:-1], sizes)
        index = np.arange(offsets[-1], dtype=np.intp) + starts
        normals = None if self.normals is None else self.normals[index]
        return Batch(self.points[index], offsets, self.closed[keep], normals)

    def rows(self, lo: int, hi: int) -> Batch:
        """Polylines ``lo`` to ``hi - 1`` as a batch of views (no copy)."""
        a, b = int(self.offsets[lo]), int(self.offsets[hi])
        normals = None if self.normals is None else self.normals[a:b]
        return Batch(self.points[a:b], self.offsets[lo : hi + 1] - a, self.closed[lo:hi], normals)

    def with_points(self, points: FloatArray, normals: FloatArray | None = None) -> Batch:
        """A batch of the same polylines with new point (and normal) arrays."""
        return Batch(points, self.offsets, self.closed, normals, self._topology)

    @property
    def topology(self) -> Topology:
        """Neighbour indices of every point (computed once, then cached)."""
        if self._topology is None:
            object.__setattr__(self, "_topology", Topology.of(self.offsets, self.closed))
        assert self._topology is not None
        return self._topology


def drop_rows(array: FloatArray, rows: IntArray) -> FloatArray:
    """``array`` without the given rows (a fast ``np.delete(array, rows, axis=0)``).

    Each row is viewed as one opaque item, so the copy moves whole rows at once.
    """
    keep = np.ones(len(array), dtype=bool)
    keep[rows] = False
    if array.ndim == 2 and array.flags.c_contiguous:
        width = array.shape[1] * array.itemsize
        items = array.view(np.dtype((np.void, width))).ravel()
        return np.compress(keep, items).view(array.dtype).reshape(-1, array.shape[1])
    return np.compress(keep, array, axis=0)


class Topology:
    """Index arrays describing the neighbours of every point of a batch.

    ``prev[i]``/``nxt[i]`` is the global index of the point before/after ``i`` in its
    polyline (cyclic on closed ones), or -1 at the ends of open ones. A *span* is an
    edge ``b -> c``; spans are listed in point order, one per point that has a next.
    Every array is computed on first use: the kernels mostly need only :meth:`shift`.
    """

    def __init__(self, offsets: IntArray, closed: NDArray[np.bool_]) -> None:
        self.offsets = offsets
        self.closed = closed

    @classmethod
    def of(cls, offsets: IntArray, closed: NDArray[np.bool_]) -> Topology:
        return cls(offsets, closed)

    @functools.cached_property
    def seg(self) -> IntArray:
        """(N,) the polyline of each point."""
        sizes = np.diff(self.offsets)
        return np.repeat(np.arange(len(sizes), dtype=np.intp), sizes)

    @functools.cached_property
    def local(self) -> IntArray:
        """(N,) each point's index within its own polyline."""
        return np.arange(int(self.offsets[-1]), dtype=np.intp) - self.offsets[:-1][self.seg]

    @functools.cached_property
    def is_first(self) -> NDArray[np.bool_]:
        """(N,) True on the first point of each polyline."""
        out = np.zeros(int(self.offsets[-1]), dtype=bool)
        out[self.offsets[:-1][np.diff(self.offsets) > 0]] = True
        return out

    @functools.cached_property
    def is_last(self) -> NDArray[np.bool_]:
        """(N,) True on the last point of each polyline."""
        out = np.zeros(int(self.offsets[-1]), dtype=bool)
        out[self.offsets[1:][np.diff(self.offsets) > 0] - 1] = True
        return out

    @functools.cached_property
    def _links(self) -> tuple[IntArray, IntArray]:
        first, last, _, _ = self._wrap
        closed = self.closed[np.diff(self.offsets) > 0]
        index = np.arange(int(self.offsets[-1]), dtype=np.intp)
        prev, nxt = index - 1, index + 1
        prev[first] = np.where(closed, last, -1)
        nxt[last] = np.where(closed, first, -1)
        return prev, nxt

    @property
    def prev(self) -> IntArray:
        """(N,) the previous point, -1 at the start of an open polyline."""
        return self._links[0]

    @property
    def nxt(self) -> IntArray:
        """(N,) the next point, -1 at the end of an open polyline."""
        return self._links[1]

    @functools.cached_property
    def span_b(self) -> IntArray:
        """(S,) start point of each span."""
        return np.flatnonzero(self.nxt >= 0)

    @property
    def span_c(self) -> IntArray:
        """(S,) end point of each span."""
        return self.nxt[self.span_b]

    @functools.cached_property
    def open_cum(self) -> IntArray:
        """(m + 1,) number of open polylines before polyline k."""
        out = np.zeros(len(self.closed) + 1, dtype=np.intp)
        np.cumsum(~self.closed, out=out[1:])
        return out

    @property
    def first(self) -> IntArray:
        """Index of the first point of each polyline."""
        return self.offsets[:-1]

    @property
    def last(self) -> IntArray:
        """Index of the last point of each polyline."""
        return self.offsets[1:] - 1

    @functools.cached_property
    def _wrap(self) -> tuple[IntArray, IntArray, IntArray, IntArray]:
        sizes = np.diff(self.offsets)
        keep = sizes > 0
        first, last = self.offsets[:-1][keep], self.offsets[1:][keep] - 1
        closed = self.closed[keep]
        return first, last, np.where(closed, first, last), np.where(closed, last, first)

    def shift(self, x: FloatArray, step: int, axis: int = -1) -> FloatArray:
        """``x`` at each point's next (``step=1``) or previous (``-1``) point.

        Works along ``axis``: the last for component-major arrays ``(d, N)`` or
        ``(N,)``, 0 for row-major points ``(N, d)``.
        Cyclic on closed polylines; at the open ends, where there is no such
        neighbour, the point's own value. One contiguous copy plus a fix-up per
        polyline: much faster than gathering with ``prev``/``nxt``.
        """
        first, last, wrap_next, wrap_prev = self._wrap
        y = np.empty_like(x)
        if axis == 0 and x.ndim > 1:
            if step > 0:
                y[:-1] = x[1:]
                y[last] = x[wrap_next]
            else:
                y[1:] = x[:-1]
                y[first] = x[wrap_prev]
            return y
        if step > 0:
            y[..., :-1] = x[..., 1:]
            y[..., last] = x[..., wrap_next]
        else:
            y[..., 1:] = x[..., :-1]
            y[..., first] = x[..., wrap_prev]
        return y

    def interleave_all(self, old: FloatArray, new: FloatArray) -> tuple[FloatArray, IntArray]:
        """Like :meth:`interleave`, with ``new`` given for EVERY point (span ``i -> next``).

        The values at the last point of open polylines (no span) are dropped.
        """
        out = np.empty((2 * len(old), *old.shape[1:]), dtype=old.dtype)
        out[0::2] = old
        out[1::2] = new
        if self.open_cum[-1]:
            _, last, _, _ = self._wrap
            dangling = 2 * last[~self.closed[np.diff(self.offsets) > 0]] + 1
            if len(dangling) == 1 and dangling[0] == len(out) - 1:
                out = out[:-1]
            else:
                out = drop_rows(out, dangling)
        return out, 2 * self.offsets - self.open_cum

    def interleave(self, old: FloatArray, new: FloatArray) -> tuple[FloatArray, IntArray]:
        """Old points at even and span points at odd positions of each polyline.

        Returns the refined points and their offsets: an open polyline of ``n`` points
        becomes ``2n - 1`` points, a closed one ``2n``.
        """
        old_at, new_at = self._interleaved_at
        out = np.empty((len(old) + len(new), *old.shape[1:]), dtype=old.dtype)
        _put_rows(out, old_at, old)
        _put_rows(out, new_at, new)
        return out, 2 * self.offsets - self.open_cum

    @functools.cached_property
    def _interleaved_at(self) -> tuple[IntArray, IntArray]:
        """Where :meth:`interleave` puts the old points and the span points."""
        shift = self.open_cum[self.seg]
        old_at = 2 * np.arange(int(self.offsets[-1])) - shift
        return old_at, 2 * self.span_b - shift[self.span_b] + 1


def _put_rows(out: np.ndarray, at: IntArray, rows: np.ndarray) -> None:
    """``out[at] = rows``; C-contiguous 2-D arrays as one record a row (the same bytes,
    about 2.5x faster than numpy's row-by-row subspace copy)."""
    same = rows.dtype == out.dtype and rows.shape[1:] == out.shape[1:]
    contiguous = out.flags.c_contiguous and rows.flags.c_contiguous
    if same and contiguous and out.ndim == 2 and out.shape[1]:
        record = np.dtype((np.void, out.itemsize * out.shape[1]))
        out.view(record).reshape(len(out))[at] = rows.view(record).reshape(len(rows))
    else:
        out[at] = rows
