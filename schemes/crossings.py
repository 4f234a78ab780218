"""Which refined polylines cross themselves, on whole arrays (shapely 2, GEOS, after
exact tests that clear almost every smooth curve without it).

It works in the x-y plane, as shapely does: 3-d polylines are never reported (their x-y
shadow may cross without the curve doing so). shapely is imported only when GEOS has
work to do (importing it is some 30 ms, most of a tiny job's own time).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from circlesub.schemes import numerics
from circlesub.schemes.batch import Batch
from circlesub.schemes.stencil import pow2_exponents, scale_pow2

if TYPE_CHECKING:
    import shapely

IntArray = NDArray[np.intp]


def line_geometries(
    coords: NDArray[np.float64], offsets: IntArray, closed: NDArray[np.bool_]
) -> NDArray[np.object_]:
    """One LineString (open) or LinearRing (closed) per polyline, in bulk."""
    import shapely

    geoms = np.empty(len(closed), dtype=object)
    seg = np.repeat(np.arange(len(closed), dtype=np.intp), np.diff(offsets))
    for flag, build in ((False, shapely.linestrings), (True, shapely.linearrings)):
        which = np.flatnonzero(closed == flag)
        if not len(which):
            continue
        mask = closed[seg] == flag
        rank = np.cumsum(closed == flag) - 1  # shapely numbers the geometries 0, 1, ...
        geoms[which] = build(coords[mask], indices=rank[seg[mask]])
    return geoms


def self_intersecting(batch: Batch) -> NDArray[np.bool_]:
    """Which polylines cross or touch themselves (``shapely.is_simple``), in bulk.

    What :func:`_star_or_monotone` proves simple in one pass over the points is not
    asked again; the rest go to :func:`_turning` and then to GEOS.

    Parameters
    ----------
    batch : Batch
        Refined polylines; 3-d ones are never reported (their x-y shadow may cross
        without the curve doing so).

    Returns
    -------
    (m,) bool
    """
    out = np.zeros(batch.count, dtype=bool)
    if batch.count == 0 or batch.dim != 2:
        return out
    ask = np.flatnonzero(~_star_or_monotone(batch))
    if not len(ask):
        return out
    # A ring's closing point meeting its first is not a self-intersection; an open
    # polyline whose ends meet is simple too (GEOS treats it as closed).
    # Crossing is scale-free: each polyline scaled by a power of two into [-1, 1], so
    # that GEOS never overflows.
    sub = batch.select(ask)
    xy = sub.points[:, :2]
    exponent = pow2_exponents(xy, sub.offsets)
    sub = sub.with_points(scale_pow2(xy, -exponent[sub.topology.seg]))
    unsure = ~_turning(sub)
    ask, sub = ask[unsure], sub.select(np.flatnonzero(unsure))
    if not len(ask):
        return out
    # A polyline through one of its vertices twice touches itself: said without GEOS,
    # whose noding meets every pair of overlapping segments (a triangle traced 100,000
    # times over took it 27 s; issue 25).
    again = revisits(sub)
    out[ask[again]] = True
    ask, sub = ask[~again], sub.select(np.flatnonzero(~again))
    if not len(ask):
        return out
    import shapely

    geoms = line_geometries(sub.points, sub.offsets, sub.closed)
    # Subnormal coordinates make GEOS divide by zero inside; the answer stays right.
    with np.errstate(all="ignore"):
        try:
            out[ask] = ~shapely.is_simple(geoms)
        except shapely.errors.GEOSException:  # degenerate beyond GEOS: check one by one
            out[ask] = [_crosses(g) for g in geoms]
    return out


def revisits(batch: Batch) -> NDArray[np.bool_]:
    """Polylines that pass through one of their vertices twice, so touch or cross
    themselves (OGC simple features: a simple curve passes through no point twice, but
    for its two end points).

    Exact comparisons only. A run of equal consecutive points counts as one vertex;
    of an open polyline the end points are left out (its ends may meet, or touch it
    elsewhere: GEOS decides those), of a closed one the last vertex when it is the first.

    Parameters
    ----------
    batch : Batch
        2-d polylines.

    Returns
    -------
    (m,) bool
    """
    out = np.zeros(batch.count, dtype=bool)
    xy = batch.points[:, :2]
    if not len(xy):
        return out
    seg = batch.topology.seg
    first = batch.topology.is_first
    moved = np.ones(len(xy), dtype=bool)
    moved[1:] = (xy[1:, 0] != xy[:-1, 0]) | (xy[1:, 1] != xy[:-1, 1])
    keep = np.flatnonzero(first | moved)  # one point per run of equal ones
    owner = seg[keep]
    start = np.r_[True, owner[1:] != owner[:-1]]
    end = np.r_[owner[1:] != owner[:-1], True]
    closed = batch.closed[owner]
    head = keep[np.maximum.accumulate(np.where(start, np.arange(len(keep)), 0))]
    same_as_head = (xy[keep, 0] == xy[head, 0]) & (xy[keep, 1] == xy[head, 1])
    inner = np.where(closed, ~(end & ~start & same_as_head), ~start & ~end)
    keep, owner = keep[inner], owner[inner]
    order = np.lexsort((xy[keep, 1], xy[keep, 0], owner))
    k, o = keep[order], owner[order]
    twice = (o[1:] == o[:-1]) & (xy[k[1:], 0] == xy[k[:-1], 0]) & (xy[k[1:], 1] == xy[k[:-1], 1])
    out[o[1:][twice]] = True
    return out


def provably_simple(batch: Batch) -> NDArray[np.bool_]:
    """Polylines that cannot cross themselves, proven without GEOS.

    :func:`_star_or_monotone` (exact sign tests in one pass, which clear almost every
    smooth refined curve), then :func:`_turning` for what that leaves. False means
    *not proven*, not *crossing*.

    Parameters
    ----------
    batch : Batch
        2-d polylines, scaled into [-1, 1] (unit-free turning; no overflow).

    Returns
    -------
    (m,) bool
    """
    ok = _star_or_monotone(batch)
    rest = np.flatnonzero(~ok)
    if len(rest):
        ok[rest] = _turning(batch.select(rest))
    return ok


#: Relative margin of :func:`_star_or_monotone`'s sign tests: the rounding of a
#: difference, two products and their sum or difference is under 4 ulps of the terms'
#: magnitudes; 16 ulps (8 ``eps``) leave room, so no rounding can fake a sign.
SIGN_MARGIN = 8 * float(np.finfo(np.float64).eps)
#: Absolute margin of those tests: products can underflow, each by less than
#: ``2**-1074``; anything this close to 0 is left undecided.
SIGN_FLOOR = 1e-300


def _star_or_monotone(batch: Batch) -> NDArray[np.bool_]:
    """Closed polylines star-shaped around their vertex centroid, open ones monotone along
    their chord: both are simple, and both are decided by exact signs, in the input's
    own coordinates (no scaling: what overflows or underflows is left undecided).

    - Closed, ``n >= 3``: with ``a_i = p_i - c`` (``c`` the mean of the vertices), every
      edge turning the same way around ``c`` (all ``a_i x a_{i+1} > 0``, or all ``< 0``)
      sweeps an angle in ``(0, pi)``; if the ray from ``c`` along ``+x`` is crossed once
      (``a_y`` going from ``< 0`` to ``>= 0``, or the mirror image), the angles add up to
      one turn, the edges lie in disjoint wedges around ``c``, and the polygon is simple.
    - Open, ``n >= 2``: with ``w`` the chord from the first point to the last, every
      edge ``e`` with ``e . w > 0`` moves forward along ``w``, so no two points meet and
      no two edges cross.

    Each sign counts only when the computed value clears :data:`SIGN_MARGIN` of its
    terms' magnitudes plus :data:`SIGN_FLOOR`, more than its rounding can move it; the
    sign of a rounded difference ``a_y`` is always exact.
    """
    ok = np.zeros(batch.count, dtype=bool)
    rings = batch.closed & (batch.sizes >= 3)
    strokes = ~batch.closed & (batch.sizes >= 2)
    with np.errstate(all="ignore"):  # inf and NaN fail every test: undecided
        if rings.any():
            ok[rings] = _star(batch)[rings]
        if strokes.any():
            ok[strokes] = _monotone(batch, strokes)[strokes]
    return ok


def _ends(batch: Batch) -> tuple[IntArray, IntArray]:
    """The first and the last point of each non-empty polyline."""
    nonempty = batch.sizes > 0
    return batch.topology.first[nonempty], batch.topology.last[nonempty]


def _per_point(values: NDArray[Any], counts: IntArray) -> NDArray[Any]:
    """One value per polyline, repeated for its points (a scalar for one polyline)."""
    return values[0] if len(values) == 1 else np.repeat(values, counts)


def _star(batch: Batch) -> NDArray[np.bool_]:
    """The closed test of :func:`_star_or_monotone`, every non-empty polyline taken as
    closed; (m,) bool."""
    ok = np.zeros(batch.count, dtype=bool)
    first, last = _ends(batch)
    counts = batch.sizes[batch.sizes > 0]
    x, y = batch.points[:, 0], batch.points[:, 1]
    ax = x - _per_point(np.add.reduceat(x, first) / counts, counts)
    ay = y - _per_point(np.add.reduceat(y, first) / counts, counts)
    # a_i x a_{i+1} = t1 - t2; the next point read from a slice, the wrap fixed up.
    t1, t2 = np.empty(len(x)), np.empty(len(x))
    np.multiply(ax[:-1], ay[1:], out=t1[:-1])
    np.multiply(ay[:-1], ax[1:], out=t2[:-1])
    t1[last], t2[last] = ax[last] * ay[first], ay[last] * ax[first]
    value = t1 - t2
    # Turning the way the first edge turns: counter-clockwise (+1) or clockwise (-1).
    way = np.where(value[first] < 0, -1.0, 1.0)
    if not (way > 0).all():
        value *= _per_point(way, counts)
        ay *= _per_point(way, counts)  # clockwise: mirrored (y to -y), exactly
    sure = _clears(value, t1, t2)
    # Crossings of the ray from c along +x, upwards.
    below = ay < 0  # exact signs of the rounded differences
    up = np.empty(len(x), dtype=bool)
    np.greater(below[:-1], below[1:], out=up[:-1])  # below now, not below next
    up[last] = below[last] & ~below[first]
    ok[batch.sizes > 0] = np.logical_and.reduceat(sure, first) & (np.add.reduceat(up, first) == 1)
    return ok


def _monotone(batch: Batch, wanted: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The open test of :func:`_star_or_monotone` on the ``wanted`` polylines (of 2 points
    or more), taken as open; (m,) bool.

    Strictly monotone in x or in y is the chord test's easy case: the signs of rounded
    differences of coordinates are exact, so that is one comparison a point. What
    neither clears gets the chord test proper.
    """
    first, last = _ends(batch)
    nonempty = batch.sizes > 0
    ok = np.zeros(batch.count, dtype=bool)
    for axis in (0, 1):
        c = batch.points[:, axis]
        for forward in (np.greater, np.less):
            step = np.empty(len(c), dtype=bool)
            forward(c[1:], c[:-1], out=step[:-1])
            step[last] = True  # an open polyline's last point has no edge
            ok[nonempty] |= np.logical_and.reduceat(step, first)
        if ok[wanted].all():
            return ok
    rest = np.flatnonzero(wanted & ~ok)
    sub = batch.select(rest)
    first, last = _ends(sub)
    counts = sub.sizes
    x, y = sub.points[:, 0], sub.points[:, 1]
    wx = np.repeat(x[last] - x[first], counts)[:-1]
    wy = np.repeat(y[last] - y[first], counts)[:-1]
    # (p_{i+1} - p_i) . w = t1 + t2 at each point but the last of its polyline.
    t1, t2 = np.zeros(len(x)), np.zeros(len(x))
    np.multiply(x[1:] - x[:-1], wx, out=t1[:-1])
    np.multiply(y[1:] - y[:-1], wy, out=t2[:-1])
    sure = _clears(t1 + t2, t1, t2)
    sure[last] = True
    ok[rest] = np.logical_and.reduceat(sure, first)
    return ok


def _clears(
    value: NDArray[np.float64], t1: NDArray[np.float64], t2: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """Where ``value`` (``+-(t1 + t2)`` or ``+-(t1 - t2)`` as computed) is surely
    positive: above :data:`SIGN_MARGIN` of ``|t1| + |t2|`` plus :data:`SIGN_FLOOR`.
    ``t1`` and ``t2`` are overwritten."""
    bound = np.abs(t1, out=t1)
    bound += np.abs(t2, out=t2)
    bound *= SIGN_MARGIN
    bound += SIGN_FLOOR
    return value > bound


#: Margin (turns) by which :func:`_turning` stays inside its bounds: far above the
#: rounding of the turning sums, so nothing near a bound is waved through.
TURN_MARGIN = 1e-6


def _turning(batch: Batch) -> NDArray[np.bool_]:
    """Polylines that cannot cross themselves, by their turning alone (no GEOS).

    An open polyline whose edge directions all lie within an arc shorter than a
    half turn moves forward along the arc's bisector at every step, so no two of its
    points meet; a closed one that turns one way only, each turn under a half turn,
    by one full turn in all, is a convex polygon. Anything else (a zero-length edge,
    a near-reversal, fewer than 2 points) is left to GEOS: False here means *not
    proven*, not *crossing*.

    Parameters
    ----------
    batch : Batch
        2-d polylines, scaled into [-1, 1] (unit-free turning; no overflow).

    Returns
    -------
    (m,) bool
    """
    topo = batch.topology
    closed = batch.closed[topo.seg]
    edge = topo.shift(batch.points, 1, axis=0) - batch.points  # leaving each point
    has_edge = ~(topo.is_last & ~closed)
    has_turn = has_edge & ~(topo.is_first & ~closed)
    before = topo.shift(edge, -1, axis=0)  # the edge arriving at each point
    cross = before[:, 0] * edge[:, 1] - before[:, 1] * edge[:, 0]
    dot = before[:, 0] * edge[:, 0] + before[:, 1] * edge[:, 1]
    turn = np.where(has_turn, numerics.atan2_turns(cross, dot), 0.0)
    zero = has_edge & ~(edge != 0).any(axis=1)
    doubtful = zero | (has_turn & (np.abs(turn) > 0.5 - TURN_MARGIN))
    sizes = batch.sizes
    starts = batch.offsets[:-1][sizes > 0]
    ok = np.zeros(batch.count, dtype=bool)
    if not len(starts):
        return ok
    # Turning so far along each polyline (restarted at its first point).
    heading = np.cumsum(turn)
    heading -= np.repeat(heading[starts] - turn[starts], sizes[sizes > 0])
    span = np.maximum.reduceat(heading, starts) - np.minimum.reduceat(heading, starts)
    total = np.add.reduceat(turn, starts)
    left = np.minimum.reduceat(turn, starts) >= 0
    right = np.maximum.reduceat(turn, starts) <= 0
    nonempty = np.flatnonzero(sizes > 0)
    is_closed = batch.closed[nonempty]
    convex = (left | right) & (np.abs(np.abs(total) - 1.0) < TURN_MARGIN)
    proven = np.where(is_closed, convex & (sizes[nonempty] >= 3), span < 0.5 - TURN_MARGIN)
    ok[nonempty] = proven & (sizes[nonempty] >= 2) & ~np.logical_or.reduceat(doubtful, starts)
    return ok


def _crosses(geom: shapely.Geometry) -> bool:
    """``not is_simple`` for one geometry; False where GEOS cannot decide."""
    import shapely

    try:
        return not bool(shapely.is_simple(geom))
    except shapely.errors.GEOSException:
        return False
