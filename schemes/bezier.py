"""Cubic Bézier paths fitted to refined polylines (``output.path_style: cubic``).

A refined polyline is dense; its SVG is large. This module replaces it by a few cubic
Bézier segments, whole-array over all segments of all polylines:

1. **Knots.** One segment per input span to start with: the knots are the refined
   points that are input points (``Refined.is_input``); a polyline that has too few of
   them (the approximating schemes keep none on closed curves) gets evenly spaced ones.
2. **Tangents.** At every refined point, the Bessel tangent (the tangent of the
   parabola through the point and its two neighbours, chord-length parametrised);
   at open ends the end chord's mirror of the neighbour's tangent (exact on a circle).
   Both segments meeting at a knot use the same unit tangent, so joins are G1; a
   closed curve's last segment ends on its first point with its first tangent, so
   there is no seam.
3. **Fit.** Control points at arm lengths along the tangents from the ends, fitted by
   least squares to the refined points of the piece, alternating with Newton steps on
   their parameters (P. J. Schneider, *An algorithm for automatically fitting digitized
   curves*, Graphics Gems, 1990): the fit of :mod:`circlesub.schemes.fit.cubic`, the
   one smooth uses, arms kept within its bounds (so the direction never flips).
4. **Check and split.** Each segment, sampled, is compared with its refined piece by
   ``shapely.hausdorff_distance``; a segment farther than the tolerance is split at
   its refined middle point, and the round repeats. A piece of one refined span is
   not split further (the refined polyline is all there is to follow).

Only x and y are used (SVG draws the x-y projection).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from circlesub.schemes import numerics
from circlesub.schemes.batch import Topology
from circlesub.schemes.fit import cubic
from circlesub.schemes.fit.parameters import Parameters
from circlesub.schemes.fit.ragged import restarted_cumsum, runs
from circlesub.schemes.stencil import pow2_exponents, scale_pow2

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Points sampled on each fitted segment for the Hausdorff check.
SAMPLES = 32
#: Most refined points per segment used by the least-squares fit.
FIT_SAMPLES = 17
#: The arms' bounds in chords, as smooth's fit has them.
ARMS = Parameters().arm_min, Parameters().arm_max
#: Fewest knots on a closed polyline (fewer make a degenerate first fit).
MIN_CLOSED_KNOTS = 3


@dataclass(frozen=True)
class Cubics:
    """Cubic Bézier segments of many polylines, end to end.

    Attributes
    ----------
    start : (m, 2) float
        The first point of each polyline (the path's ``M``).
    controls : (S, 3, 2) float
        Per segment: first control point, second control point, end point.
    offsets : (m + 1,) int
        Segments of polyline ``k`` are ``controls[offsets[k]:offsets[k + 1]]``.
    closed : (m,) bool
    deviation : (m,) float
        Largest Hausdorff distance of a segment from its refined piece.
    """

    start: FloatArray
    controls: FloatArray
    offsets: IntArray
    closed: NDArray[np.bool_]
    deviation: FloatArray

    @property
    def counts(self) -> IntArray:
        """Segments per polyline."""
        return np.diff(self.offsets)


def tangents(points: FloatArray, offsets: IntArray, closed: NDArray[np.bool_]) -> FloatArray:
    """Unit tangent (direction of travel) at every point, whole-array.

    Parameters
    ----------
    points : (N, 2) float
    offsets : (m + 1,) int
    closed : (m,) bool

    Returns
    -------
    (N, 2) float
        Bessel tangents inside (and all round closed polylines); at open ends, the
        neighbour's tangent mirrored in the end chord. Where neighbours coincide, the
        chord direction.
    """
    topo = Topology(offsets, closed)
    sizes = np.diff(offsets)
    first, last = topo.first, topo.last
    before, after = topo.shift(points, -1, axis=0), topo.shift(points, 1, axis=0)
    u = points - before  # incoming chord (zero at an open start)
    v = after - points
    lu = numerics.norm(u)[:, None]
    lv = numerics.norm(v)[:, None]
    # Bessel: (|v| u/|u| + |u| v/|v|) / (|u| + |v|), written without the divisions.
    t = numerics.unit(lv * lv * u + lu * lu * v)
    chord = numerics.unit(after - before)
    t = np.where(numerics.norm(t)[:, None] > 0, t, chord)
    ends = np.flatnonzero(~closed & (sizes > 2))
    two = np.flatnonzero(~closed & (sizes == 2))
    t[first[two]] = t[last[two]] = numerics.unit(points[last[two]] - points[first[two]])
    fixed = []
    for end, inner, travel in (
        (first[ends], first[ends] + 1, 1.0),
        (last[ends], last[ends] - 1, -1.0),
    ):
        c = numerics.unit(points[inner] - points[end])
        # The inner tangent mirrored in the end chord: a circle's end tangent, and still
        # in the direction of travel (else, the chord's direction of travel).
        mirrored = numerics.unit(2 * np.sum(c * t[inner], axis=1, keepdims=True) * c - t[inner])
        good = numerics.norm(mirrored)[:, None] > 0
        fixed.append((end, np.where(good, mirrored, travel * c)))
    for end, value in fixed:  # after the loop: the far end reads the inner values
        t[end] = value
    return t


def _ragged(counts: IntArray) -> tuple[IntArray, IntArray]:
    """Owner and local index of every item of ragged runs of ``counts``."""
    owner = np.repeat(np.arange(len(counts), dtype=np.intp), counts)
    starts = np.zeros(len(counts), dtype=np.intp)
    np.cumsum(counts[:-1], out=starts[1:])
    return owner, np.arange(int(counts.sum()), dtype=np.intp) - starts[owner]


@dataclass(frozen=True)
class _Segments:
    """Segments given by their knots: polyline, first and last local index (unwrapped)."""

    poly: IntArray
    a: IntArray
    b: IntArray


def _fit(
    points: FloatArray,
    offsets: IntArray,
    tangent: FloatArray,
    segs: _Segments,
) -> tuple[FloatArray, FloatArray]:
    """Control points ``(S, 4, 2)`` of each segment and its Hausdorff deviation ``(S,)``.

    The least squares and Newton steps of smooth's fit
    (:func:`circlesub.schemes.fit.cubic.inner_controls`) on at most FIT_SAMPLES of the
    segment's refined points, its arms within the smooth fitter's bounds; every refined
    point is used for the check.
    """
    sizes = np.diff(offsets)
    base = offsets[:-1][segs.poly]
    size = sizes[segs.poly]
    counts = segs.b - segs.a + 1
    owner, local = _ragged(counts)
    piece = points[base[owner] + (segs.a[owner] + local) % size[owner]]
    # The least squares need only a few points per segment: FIT_SAMPLES evenly spaced
    # ones (always both ends), which keeps long pieces cheap.
    stride = np.maximum((counts - 1) // (FIT_SAMPLES - 1), 1)[owner]
    pick = np.flatnonzero((local % stride == 0) | (local == counts[owner] - 1))
    # Arc length along each segment's refined points (from 0 at its first).
    step = np.zeros(len(piece))
    step[1:] = numerics.norm(np.diff(piece, axis=0))
    step[local == 0] = 0.0
    s = restarted_cumsum(step, np.flatnonzero(local == 0))
    last = np.cumsum(np.bincount(owner[pick], minlength=len(counts))) - 1
    first = last - np.bincount(owner[pick], minlength=len(counts)) + 1
    q, s = piece[pick], s[pick]
    ia, ib = base + segs.a % size, base + segs.b % size
    seg = cubic.Segments(first, last, points[ia], points[ib], tangent[ia], tangent[ib])
    r = runs(first, last)
    u = cubic.chord_parameters(s, seg, r)
    p1, p2, _ = cubic.inner_controls(q, u, r, seg, *ARMS)
    control = np.stack([seg.p0, p1, p2, seg.p3], axis=1)
    return control, _deviation(control, piece, counts)


def sample(control: FloatArray, count: int = SAMPLES) -> FloatArray:
    """``count`` points of each segment, ``(S, count, 2)``, from t = 0 to 1."""
    bern = cubic.bernstein(np.linspace(0.0, 1.0, count))
    out = bern[0][None, :, None] * control[:, None, 0, :]
    for k in range(1, 4):
        out = out + bern[k][None, :, None] * control[:, None, k, :]
    return out


def flatten_path(
    start: FloatArray, controls: FloatArray, straight: NDArray[np.bool_], tolerance: float
) -> FloatArray:
    """Points along a path of lines and cubic Béziers, every chord within ``tolerance`` of
    its cubic, all segments at once.

    Parameters
    ----------
    start : (2,) float
    controls : (K, 3, 2) float
        Per segment its two inner control points and its end.
    straight : (K,) bool
        Segments that are lines (only their ends are used).
    tolerance : float
        Largest distance of a chord from its cubic.

    Returns
    -------
    (n, 2) float
        ``start``, then per segment its interior points and its end (exactly).

    Notes
    -----
    A cubic cut into ``n`` equal parameter steps has every chord within ``M / (8 n^2)``
    of it, ``M`` the largest ``|B''(t)|``, which is at most
    ``6 max(|P0 - 2 P1 + P2|, |P1 - 2 P2 + P3|)`` (the second derivative of a Bézier is
    linear in the second differences of its control points; Wang's formula, as in
    Goldman, *Pyramid Algorithms*, 2003, ch. 5).
    """
    first = np.asarray(start, dtype=np.float64)[None]
    if not len(controls):
        return first.copy()
    p0 = np.vstack([first, controls[:-1, 2]])
    c1, c2, p3 = controls[:, 0], controls[:, 1], controls[:, 2]
    d1, d2 = p0 - 2 * c1 + c2, c1 - 2 * c2 + p3
    second = np.maximum(
        np.sqrt(d1[:, 0] * d1[:, 0] + d1[:, 1] * d1[:, 1]),
        np.sqrt(d2[:, 0] * d2[:, 0] + d2[:, 1] * d2[:, 1]),
    )
    steps = np.ceil(np.sqrt(6.0 * second / (8.0 * tolerance)))
    steps = np.where(straight | ~(steps >= 1), 1, steps).astype(np.intp)
    k, j = _ragged(steps)
    t = ((j + 1) / steps[k])[:, None]  # (j + 1) / n: exactly 1 at a segment's end
    s = 1.0 - t
    pts = s * s * s * p0[k] + 3 * s * s * t * c1[k] + 3 * s * t * t * c2[k] + t * t * t * p3[k]
    ends = np.cumsum(steps) - 1
    pts[ends] = p3  # the ends exactly, as the next segments start
    return np.vstack([first, pts])


def _deviation(control: FloatArray, sample_points: FloatArray, counts: IntArray) -> FloatArray:
    """Hausdorff distance of each sampled segment from its refined piece, in bulk."""
    curve = sample(control)
    s = len(control)
    fitted = shapely.linestrings(
        curve.reshape(-1, 2), indices=np.repeat(np.arange(s), curve.shape[1])
    )
    piece = shapely.linestrings(sample_points, indices=np.repeat(np.arange(s), counts))
    return np.asarray(shapely.hausdorff_distance(fitted, piece), dtype=np.float64)


def _initial_knots(
    knots: NDArray[np.bool_], offsets: IntArray, closed: NDArray[np.bool_]
) -> _Segments:
    """Segments between the given knots; ends always knots; closed ones enough of them."""
    topo = Topology(offsets, closed)
    sizes = np.diff(offsets)
    m = len(sizes)
    seg, local = topo.seg, topo.local
    mask = np.asarray(knots, dtype=bool).copy()
    mask[offsets[:-1][sizes > 0]] = True
    mask[(offsets[1:] - 1)[(sizes > 0) & ~closed]] = True
    per = np.bincount(seg[mask], minlength=m)
    few = closed & (per < MIN_CLOSED_KNOTS)
    if few.any():  # evenly spaced knots on closed polylines with too few
        step = np.maximum(sizes // MIN_CLOSED_KNOTS, 1)
        mask |= few[seg] & (local % step[seg] == 0) & (local // step[seg] < MIN_CLOSED_KNOTS)
    at = np.flatnonzero(mask)
    poly, a = seg[at], local[at]
    # Each knot starts a segment ending at the next knot of its polyline; a closed
    # polyline's last one wraps round to its first (local index = size).
    is_last = np.ones(len(at), dtype=bool)
    is_last[:-1] = poly[1:] != poly[:-1]
    b = np.empty_like(a)
    b[:-1] = a[1:]
    b[is_last] = sizes[poly[is_last]]
    starts = ~(is_last & ~closed[poly])  # an open polyline's last point starts nothing
    starts &= sizes[poly] > 1
    return _Segments(poly[starts], a[starts], b[starts])


def fit_cubics(
    points: ArrayLike,
    offsets: ArrayLike,
    closed: ArrayLike,
    knots: ArrayLike,
    tolerance: ArrayLike,
) -> Cubics:
    """Fit G1 chains of cubic Bézier segments to refined polylines.

    Parameters
    ----------
    points : (N, d) float
        Refined polylines end to end (x and y used).
    offsets : (m + 1,) int
    closed : (m,) bool
    knots : (N,) bool
        Points where a segment should start (the input points).
    tolerance : float or (m,) float
        Largest Hausdorff distance of a segment from the refined polyline, > 0.

    Returns
    -------
    Cubics
    """
    xy = np.asarray(points, dtype=np.float64)[:, :2]
    offsets = np.asarray(offsets, dtype=np.intp)
    closed = np.asarray(closed, dtype=bool)
    m = len(closed)
    tol = np.broadcast_to(np.asarray(tolerance, dtype=np.float64), (m,))
    sizes = np.diff(offsets)
    # Fit each polyline scaled by a power of two into [-1, 1] (exact; no overflow on
    # huge coordinates, no underflow on tiny ones), and scale the result back.
    exponent = pow2_exponents(xy, offsets)
    xy = scale_pow2(xy, -np.repeat(exponent, sizes))
    with np.errstate(over="ignore"):  # a tolerance beyond the float range: always met
        tol = np.ldexp(tol, -exponent)
    tangent = tangents(xy, offsets, closed)
    segs = _initial_knots(np.asarray(knots, dtype=bool), offsets, closed)
    while True:
        control, deviation = _fit(xy, offsets, tangent, segs)
        split = (deviation > tol[segs.poly]) & (segs.b - segs.a >= 2)
        if not split.any():
            break
        # Split a failing segment at its refined middle point: insert it after it.
        mid = (segs.a[split] + segs.b[split]) // 2
        order = np.argsort(
            np.concatenate([np.arange(len(segs.a)) * 2, np.flatnonzero(split) * 2 + 1]),
            kind="stable",
        )
        new_a = np.concatenate([segs.a, mid])[order]
        new_b = np.concatenate([np.where(split, (segs.a + segs.b) // 2, segs.b), segs.b[split]])
        new_b = new_b[order]
        poly = np.concatenate([segs.poly, segs.poly[split]])[order]
        segs = _Segments(poly, new_a, new_b)
    counts = np.bincount(segs.poly, minlength=m)
    seg_offsets = np.zeros(m + 1, dtype=np.intp)
    np.cumsum(counts, out=seg_offsets[1:])
    worst = np.zeros(m)
    np.maximum.at(worst, segs.poly, deviation)
    start = np.zeros((m, 2))
    start[sizes > 0] = xy[offsets[:-1][sizes > 0]]
    controls = scale_pow2(control[:, 1:].reshape(-1, 2), np.repeat(exponent[segs.poly], 3))
    return Cubics(
        scale_pow2(start, exponent),
        controls.reshape(-1, 3, 2),
        seg_offsets,
        closed,
        np.ldexp(worst, exponent),
    )
