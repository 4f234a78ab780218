"""What a stroke looks like near a place: window means, local fits, the jitter.

A stroke is a polyline with arc length ``s`` at its points. Everything here takes
many places (of many strokes) at once.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from circlesub.schemes.fit.ragged import (
    FloatArray,
    IntArray,
    dot2,
    restarted_cumsum,
    runs,
    search,
)
from circlesub.schemes.numerics import solve_batched, unit


class Strokes:
    """The strokes of a drawing, end to end: points, arc length, owner, offsets.

    A closed stroke has its first point repeated at its end, so that its closing edge
    is an edge like the others.

    With ``scale`` (per stroke, a length: the tolerance), the arc length ``s`` of a
    stroke whose points are denser than their jitter is that of its moving average
    (:func:`_steadied_edges`): the raw polyline's length is mostly jitter there, and
    windows and parameters by it would shrink to a few points.
    """

    def __init__(
        self, polylines: list[FloatArray], closed: list[bool], scale: FloatArray | None = None
    ) -> None:
        rings = [
            np.vstack([p, p[:1]]) if c and len(p) > 1 else p
            for p, c in zip(polylines, closed, strict=True)
        ]
        self.closed = np.asarray(closed, dtype=bool)
        sizes = np.array([len(p) for p in rings], dtype=np.intp)
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp)
        self.points = np.vstack(rings) if rings else np.zeros((0, 2))
        self.owner = np.repeat(np.arange(len(rings), dtype=np.intp), sizes)
        edge = _edges(self.points, self.first)
        if scale is not None and len(edge):
            edge = _steadied_edges(self.points, self.first, self.last, self.owner, edge, scale)
        self.s = restarted_cumsum(edge, self.first) if len(edge) else edge
        self.length = self.s[self.last] if len(edge) else np.zeros(0)
        self._integral: FloatArray | None = None

    @property
    def first(self) -> IntArray:
        return self.offsets[:-1]

    @property
    def last(self) -> IntArray:
        return self.offsets[1:] - 1

    def edge_at(self, stroke: IntArray, at: FloatArray) -> tuple[IntArray, FloatArray]:
        """The edge (index of its first point) and the distance along it of arc length
        ``at`` of ``stroke`` (clamped to the stroke)."""
        lo, hi = self.first[stroke], self.last[stroke]
        at = np.clip(at, 0.0, self.length[stroke])
        k = search(self.s, lo, hi, at, side="right") - 1
        k = np.clip(k, lo, np.maximum(hi - 1, lo))
        return k, at - self.s[k]

    def position(self, stroke: IntArray, at: FloatArray) -> FloatArray:
        """The points at arc lengths ``at`` of ``stroke`` (clamped)."""
        k, f = self.edge_at(stroke, at)
        nxt = np.minimum(k + 1, self.last[stroke])
        ell = self.s[nxt] - self.s[k]
        share = np.divide(f, ell, out=np.zeros_like(f), where=ell > 0)
        return self.points[k] + share[:, None] * (self.points[nxt] - self.points[k])

    def index_at(self, stroke: IntArray, at: FloatArray, side: str = "left") -> IntArray:
        """The point index where arc length ``at`` of ``stroke`` would be inserted in
        its points (``searchsorted``), clamped to the stroke's points (and one past)."""
        first, last = self.first[stroke], self.last[stroke]
        k = search(self.s, first, last, np.clip(at, 0.0, self.length[stroke]), side=side)
        return np.clip(k, self.first[stroke], self.last[stroke] + 1)

    def mean_around(self, stroke: IntArray, at: FloatArray, half: FloatArray) -> FloatArray:
        """The mean of each stroke over ``[at - half, at + half]``: clamped to an open
        stroke, wrapped round a closed one."""
        out = self.window_mean(stroke, at - half, at + half)
        ring = self.closed[stroke]
        if ring.any():
            k = np.flatnonzero(ring)
            total = self.length[stroke[k]]
            a, b = at[k] - half[k], at[k] + half[k]
            means: FloatArray | float = 0.0
            weights: FloatArray | float = 0.0
            for shift in (-1.0, 0.0, 1.0):  # the parts of the window in each lap
                lo = np.clip(a - shift * total, 0.0, total)
                hi = np.clip(b - shift * total, 0.0, total)
                part = hi - lo
                means = means + self.window_mean(stroke[k], lo, hi) * part[:, None]
                weights = weights + part
            # The three laps ran: both are arrays.
            means, weights = cast(FloatArray, means), cast(FloatArray, weights)
            fine = weights > 0
            out[k[fine]] = means[fine] / weights[fine][:, None]
        return out

    def window_mean(self, stroke: IntArray, a: FloatArray, b: FloatArray) -> FloatArray:
        """The mean of ``stroke`` over arc lengths ``[a, b]`` (clamped to the stroke; the
        point at ``a`` where the window has no length): the integral of the polyline
        over the window, divided by its length."""
        if self._integral is None:
            self._integral = self._integrate()
        lo = np.clip(a, 0.0, self.length[stroke])
        hi = np.clip(b, 0.0, self.length[stroke])
        width = hi - lo
        ends = []
        for x in (lo, hi):
            k, f = self.edge_at(stroke, x)
            nxt = np.minimum(k + 1, self.last[stroke])
            ell = self.s[nxt] - self.s[k]
            step = np.divide(
                self.points[nxt] - self.points[k], np.where(ell > 0, ell, 1.0)[:, None]
            )
            step[ell <= 0] = 0.0
            ends.append(
                self._integral[k] + f[:, None] * self.points[k] + (0.5 * f * f)[:, None] * step
            )
        mean = np.divide(ends[1] - ends[0], np.where(width > 0, width, 1.0)[:, None])
        return np.where((width > 0)[:, None], mean, self.position(stroke, lo))

    def _integrate(self) -> FloatArray:
        """The integral of each stroke's polyline by arc length at its points (exact for
        straight edges: the trapezoid rule)."""
        ell = np.diff(self.s, prepend=0.0)
        ell[self.first] = 0.0
        mid = np.zeros_like(self.points)
        mid[1:] = 0.5 * (self.points[1:] + self.points[:-1])
        cols = [restarted_cumsum(mid[:, j] * ell, self.first) for j in range(2)]
        return np.stack(cols, axis=1)

    def tangents(self, window: FloatArray) -> FloatArray:
        """The unit direction of travel at every point: from the mean of the stroke over
        ``window`` (per stroke) behind it to the mean over ``window`` ahead (wrapped
        round closed strokes)."""
        stroke, s = self.owner, self.s
        half = 0.5 * window[stroke]
        t = unit(
            self.mean_around(stroke, s + half, half) - self.mean_around(stroke, s - half, half)
        )
        # Where the means ahead and behind coincide (a stroke retraced over itself): the
        # chord through the point's neighbours, else any direction, never none.
        flat = dot2(t, t) == 0
        if flat.any():
            k = np.flatnonzero(flat)
            ahead = np.minimum(k + 1, self.last[stroke[k]])
            behind = np.maximum(k - 1, self.first[stroke[k]])
            chord = unit(self.points[ahead] - self.points[behind])
            chord[dot2(chord, chord) == 0] = (1.0, 0.0)
            t[k] = chord
        return t

    def jitter(self) -> FloatArray:
        """Per stroke, a robust estimate of the jitter of its points across its
        direction: the median of ``|P_i - (P_{i-1} + P_{i+1}) / 2|`` across the chord,
        divided by ``0.6745 sqrt(1.5)`` (for independent normal jitter sigma that
        component has standard deviation ``sqrt(1.5) sigma``)."""
        p = self.points
        n = len(p)
        out = np.zeros(len(self.offsets) - 1)
        if n < 3:
            return out
        mid = np.arange(1, n - 1)
        inner = (self.owner[mid - 1] == self.owner[mid]) & (self.owner[mid + 1] == self.owner[mid])
        mid = mid[inner]
        chord = unit(p[mid + 1] - p[mid - 1])
        d = p[mid] - 0.5 * (p[mid - 1] + p[mid + 1])
        across = np.abs(d[:, 0] * chord[:, 1] - d[:, 1] * chord[:, 0])
        owner = self.owner[mid]
        order = np.lexsort((across, owner))
        counts = np.bincount(owner, minlength=len(out))
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        has = counts > 0
        lo = starts + (counts - 1) // 2
        hi = starts + counts // 2
        median = 0.5 * (
            across[order][np.minimum(lo, len(order) - 1)]
            + across[order][np.minimum(hi, len(order) - 1)]
        )
        out[has] = median[has] / (0.6745 * np.sqrt(1.5))
        return out

    def quadratic(
        self,
        stroke: IntArray,
        at: FloatArray,
        width: FloatArray,
        origin: FloatArray,
        t: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """Local quadratic regression: for each place ``at`` of ``stroke``, the points
        within ``width`` of it (by arc length; tricube weights) fitted by
        ``y = c0 + c1 x + c2 x^2`` in the frame of ``origin`` and direction ``t``; returns
        the fit's point and unit tangent at ``x = 0``."""
        first = self.first[stroke]
        last = self.last[stroke]
        i0 = search(self.s, first, last, at - width, side="left")
        i1 = search(self.s, first, last, at + width, side="right") - 1
        i0, i1 = np.clip(i0, first, last), np.clip(i1, first, last)
        r = runs(i0, i1)
        o = r.owner
        d = self.points[r.index] - origin[o]
        x = d[:, 0] * t[o, 0] + d[:, 1] * t[o, 1]
        y = d[:, 1] * t[o, 0] - d[:, 0] * t[o, 1]
        z = np.minimum(np.abs(self.s[r.index] - at[o]) / np.maximum(width[o], 1e-300), 1.0)
        c = 1.0 - z * z * z
        wgt = c * c * c
        x2 = x * x
        m = [
            r.sum(wgt),
            r.sum(wgt * x),
            r.sum(wgt * x2),
            r.sum(wgt * x2 * x),
            r.sum(wgt * x2 * x2),
        ]
        v = [r.sum(wgt * y), r.sum(wgt * y * x), r.sum(wgt * y * x2)]
        a, b, c, d, e = m
        hankel = np.stack(
            [np.stack([a, b, c], 1), np.stack([b, c, d], 1), np.stack([c, d, e], 1)], 1
        )
        c0, c1, _ = solve_batched(hankel, np.stack(v, axis=1)).T
        n = np.stack([-t[:, 1], t[:, 0]], axis=1)
        ok = np.isfinite(c0) & (r.count >= 4)
        c0 = np.where(ok, c0, 0.0)
        c1 = np.where(ok, c1, 0.0)
        point = origin + c0[:, None] * n
        tangent = unit(t + c1[:, None] * n)
        return point, tangent


def _edges(points: FloatArray, first: IntArray) -> FloatArray:
    """Per point, the length of the edge that ends there (0 at each stroke's first)."""
    edge = np.zeros(len(points))
    d = np.diff(points, axis=0)
    edge[1:] = np.sqrt(dot2(d, d))
    edge[first] = 0.0
    return edge


#: A doubling of the moving average's width that shortens a stroke by more than this
#: share shows that jitter, not the stroke, made its length.
STEADY = 0.05


def _steadied_edges(
    points: FloatArray, first: IntArray, last: IntArray, owner: IntArray, edge: FloatArray,
    scale: FloatArray,
) -> FloatArray:  # fmt: skip
    """The edges of each stroke's moving average over ``k`` points: ``k`` doubled from 1
    while that shortens the averaged polyline by more than ``STEADY`` and the window
    spans at most ``scale`` of it (so that no shape the tolerance can see is averaged
    away). A stroke whose length is not jitter keeps ``k = 1``, its own edges."""
    m = len(first)
    count = last - first + 1
    sums = [np.zeros(len(points) + 1) for _ in range(2)]
    for j in range(2):
        sums[j][1:] = restarted_cumsum(points[:, j], first)
    idx = np.arange(len(points))

    def averaged(k: IntArray) -> FloatArray:
        """Each point's mean over the ``k`` (per stroke) around it, fewer towards the
        ends (a centred window to the last: means that differ from point to point)."""
        f, e = first[owner], last[owner]
        half = np.minimum(np.minimum(k[owner] // 2, idx - f), e - idx)
        lo, hi = idx - half, idx + half
        out = np.empty_like(points)
        for j in range(2):  # the sums restart at each stroke: sums[i + 1] holds f..i
            below = np.where(lo > f, sums[j][lo], 0.0)
            out[:, j] = (sums[j][hi + 1] - below) / (hi - lo + 1)
        return out

    def length(e: FloatArray) -> FloatArray:
        return cast(FloatArray, np.bincount(owner, e, minlength=m))  # weighted: float

    k = np.ones(m, dtype=np.intp)
    best, total = edge, length(edge)
    trying = count >= 4
    while trying.any():
        wider = np.where(trying, 2 * k, k)
        e = _edges(averaged(wider), first)
        shorter = length(e)
        trying &= (shorter < (1.0 - STEADY) * total) & (wider * shorter <= scale * (count - 1))
        trying &= wider <= count // 2
        if not trying.any():
            break
        k = np.where(trying, wider, k)
        mine = trying[owner]
        best = np.where(mine, e, best)
        total = np.where(trying, shorter, total)
    return best
