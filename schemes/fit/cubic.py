"""Cubic Bézier segments fitted to runs of points, many segments at once.

One segment runs from ``p0`` to ``p3`` with unit end tangents ``t0`` (leaving ``p0``)
and ``t1`` (arriving at ``p3``); its inner control points are ``p0 + a t0`` and
``p3 - b t1``. Given parameters ``u`` of its points, the arm lengths ``a, b`` that
minimise the squared distances are the solution of a 2x2 linear system (P. J. Schneider,
*An algorithm for automatically fitting digitized curves*, Graphics Gems, 1990; M. Plass,
M. Stone, *Curve-fitting with piecewise parametric cubics*, SIGGRAPH 1983); each point's
parameter is then moved by a Newton step towards the foot of the point on the curve,
and the two alternate. The arms are kept within ``[arm_min, arm_max]`` chords, so that a
segment neither loops back nor hides a cusp.

Every array expression runs over all the points of all the segments (:mod:`.ragged`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from circlesub.schemes.fit.ragged import FloatArray, IntArray, Runs, dot2, restarted_max, runs
from circlesub.schemes.numerics import norm, segment_distance, unit

#: Least-squares and Newton rounds of a fit.
ITERATIONS = 4
#: The stray check (:func:`_stray`): parts per cut of a loose interval, and rounds.
SPLIT = 16
ROUNDS = 4


class Polyline(NamedTuple):
    """The strokes that segments are fitted to.

    Attributes
    ----------
    points : (N, 2) float
    s : (N,) float
        Arc length of each point along its stroke (the initial parameters).
    tangent : (N, 2) float
        The stroke's unit direction at each point, for the backward check.
    linked : (N,) bool
        Whether point ``i`` and ``i + 1`` are consecutive points of one stroke.
    """

    points: FloatArray
    s: FloatArray
    tangent: FloatArray
    linked: np.ndarray


class Segments(NamedTuple):
    """Candidate segments: each over the points ``first..last`` (inclusive).

    Attributes
    ----------
    first, last : (S,) int
    p0, p3 : (S, 2) float
        End points.
    t0, t1 : (S, 2) float
        Unit tangents, both in the direction of travel.
    """

    first: IntArray
    last: IntArray
    p0: FloatArray
    p3: FloatArray
    t0: FloatArray
    t1: FloatArray

    def take(self, keep: IntArray | np.ndarray) -> Segments:
        return Segments._make(np.asarray(a)[keep] for a in self)


class Fit(NamedTuple):
    """What :func:`fit` made of some segments.

    Attributes
    ----------
    p1, p2 : (S, 2) float
        Inner control points.
    runs : Runs
        The segments' points (``runs.index`` into the point array).
    u : (K,) float
        Each point's parameter on its segment.
    dist : (K,) float
        Each point's distance from its place ``B(u)`` on the curve (so at least its
        distance from the curve: the promise is checked on it).
    worst : (S,) float
        Per segment, the largest ``dist``.
    stray : (S,) float
        Per segment, the largest distance of the curve from the polyline of its points
        (measured between each two consecutive points' places).
    backward : (S,) bool
        Whether the curve runs against the stroke's direction somewhere.
    """

    p1: FloatArray
    p2: FloatArray
    runs: Runs
    u: FloatArray
    dist: FloatArray
    worst: FloatArray
    stray: FloatArray
    backward: np.ndarray
    signed: FloatArray


def bernstein(u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    s = 1.0 - u
    return s * s * s, 3.0 * s * s * u, 3.0 * s * u * u, u * u * u


def evaluate(
    p0: FloatArray, p1: FloatArray, p2: FloatArray, p3: FloatArray, u: FloatArray
) -> FloatArray:
    """``B(u)`` for rows of control points and one parameter per row."""
    b0, b1, b2, b3 = (b[:, None] for b in bernstein(u))
    return b0 * p0 + b1 * p1 + b2 * p2 + b3 * p3


def derivatives(
    p0: FloatArray, p1: FloatArray, p2: FloatArray, p3: FloatArray, u: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``B'(u)`` and ``B''(u)`` for rows of control points and one parameter per row."""
    u = u[:, None]
    s = 1.0 - u
    d1 = 3.0 * (s * s * (p1 - p0) + 2.0 * s * u * (p2 - p1) + u * u * (p3 - p2))
    d2 = 6.0 * (s * (p2 - 2.0 * p1 + p0) + u * (p3 - 2.0 * p2 + p1))
    return d1, d2


def chord_parameters(
    s: FloatArray, seg: Segments, r: Runs, start: FloatArray | None = None
) -> FloatArray:
    """Each point's share of its segment's arc length ``s`` from ``start`` (default: its
    first point's) to its last point (evenly spread where the arc has no length)."""
    lo, hi = (s[seg.first] if start is None else start), s[seg.last]
    span = (hi - lo)[r.owner]
    local = (r.index - seg.first[r.owner]).astype(np.float64)
    even = local / np.maximum(r.count[r.owner] - 1, 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(span > 0, (s[r.index] - lo[r.owner]) / span, even)
    return np.clip(u, 0.0, 1.0)


def fit(
    line: Polyline,
    seg: Segments,
    arm_min: float,
    arm_max: float,
    limit: FloatArray,
    start: FloatArray | None = None,
    slides: tuple[FloatArray, FloatArray] | None = None,
) -> Fit:
    """The least-squares cubic of each segment (module docstring), and its errors.

    Parameters
    ----------
    line : Polyline
    seg : Segments
    arm_min, arm_max : float
        Bounds of the arms, in chords.
    limit : (S,) float
        The stray the promise allows (:func:`measure`).
    start : (S,) float, optional
        Arc length where each segment starts (default: at its first point).
    slides : two (S, 2) float, optional
        The lines the segments' start and end joins slide along (:func:`measure`).
    """
    r = runs(seg.first, seg.last)
    u = chord_parameters(line.s, seg, r, start)
    p1, p2, u = inner_controls(line.points[r.index], u, r, seg, arm_min, arm_max)
    return measure(line, r, u, (seg.p0, p1, p2, seg.p3), limit, slides)


def inner_controls(
    q: FloatArray, u: FloatArray, r: Runs, seg: Segments, arm_min: float, arm_max: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The inner control points of each segment fitted to its points ``q`` (runs ``r``)
    from their parameters ``u``: ``ITERATIONS`` least-squares fits of the arms, within
    ``[arm_min, arm_max]`` chords, each followed by a Newton step on the parameters,
    then a last fit (module docstring). Returns ``p1, p2`` and the parameters."""
    p0, p3, t0, t1 = seg.p0, seg.p3, seg.t0, seg.t1
    chord = np.sqrt(dot2((p3 - p0), (p3 - p0)))
    lo, hi = arm_min * chord, arm_max * chord
    for _ in range(ITERATIONS):
        a, b = arms(q, u, r, seg, lo, hi)
        u = newton(q, u, r, (p0, p0 + a[:, None] * t0, p3 - b[:, None] * t1, p3))
    a, b = arms(q, u, r, seg, lo, hi)
    return p0 + a[:, None] * t0, p3 - b[:, None] * t1, u


def newton(
    q: FloatArray,
    u: FloatArray,
    r: Runs,
    controls: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
) -> FloatArray:
    """One Newton step of every point's parameter towards its foot on its segment
    (controls per segment), kept in ``[0, 1]`` and in order along each segment."""
    c0, c1, c2, c3 = (c[r.owner] for c in controls)
    d1, d2 = derivatives(c0, c1, c2, c3, u)
    diff = evaluate(c0, c1, c2, c3, u) - q
    num = dot2(diff, d1)
    den = dot2(d1, d1) + dot2(diff, d2)
    step = np.divide(num, den, out=np.zeros_like(num), where=den > 0)
    return np.clip(u - step, 0.0, 1.0)


class Residuals(NamedTuple):
    """Each point's residual on its segment (:func:`residuals`): the cheap part of a
    :class:`Fit`, for the tests that need no stray (the misfit, the holds)."""

    runs: Runs
    u: FloatArray
    dist: FloatArray
    signed: FloatArray


def residuals(
    line: Polyline,
    r: Runs,
    u: FloatArray,
    controls: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
) -> Residuals:
    """Each point's distance from its place ``B(u)``, and its offset across the curve
    there (positive to the left of the direction of travel)."""
    c0, c1, c2, c3 = (x[r.owner] for x in controls)
    place = _offsets(line, r, u, controls)
    dist = np.sqrt(dot2(place, place))
    d1, _ = derivatives(c0, c1, c2, c3, u)
    normal = np.stack([-d1[:, 1], d1[:, 0]], axis=1)
    length = np.sqrt(dot2(normal, normal))
    signed = np.divide(-dot2(place, normal), length, out=np.zeros_like(length), where=length > 0)
    return Residuals(r, u, dist, signed)


def measure(
    line: Polyline,
    r: Runs,
    u: FloatArray,
    controls: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    limit: FloatArray,
    slides: tuple[FloatArray, FloatArray] | None = None,
) -> Fit:
    """The errors of segments with these controls and parameters (see :class:`Fit`);
    ``limit`` (per segment) is the stray the promise allows (:func:`_stray`).
    ``slides``: per segment, the direction of the line its start (end) join slides
    along (NaN: none), the stroke beyond the segment's points there."""
    _, p1, p2, _ = controls
    res = residuals(line, r, u, controls)
    stray, backward = _stray(line, r, u, controls, limit, slides)
    return Fit(p1, p2, r, u, res.dist, r.max(res.dist), stray, backward, res.signed)


def distances(
    line: Polyline,
    r: Runs,
    u: FloatArray,
    controls: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
) -> FloatArray:
    """Each point's distance from its segment's curve at its parameter (the cheap part
    of :func:`measure`)."""
    place = _offsets(line, r, u, controls)
    return np.sqrt(dot2(place, place))


def _offsets(
    line: Polyline,
    r: Runs,
    u: FloatArray,
    controls: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
) -> FloatArray:
    c0, c1, c2, c3 = (x[r.owner] for x in controls)
    return evaluate(c0, c1, c2, c3, u) - line.points[r.index]


def split(
    controls: tuple[FloatArray, ...], at: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Each cubic cut at parameter ``at`` (de Casteljau): the cut point, its unit tangent,
    and the arms of the two halves (``a0, b0`` of the first, ``a1, b1`` of the second)."""
    p0, p1, p2, p3 = controls
    t = at[:, None]
    l1 = p0 + t * (p1 - p0)
    m = p1 + t * (p2 - p1)
    r2 = p2 + t * (p3 - p2)
    l2 = l1 + t * (m - l1)
    r1 = m + t * (r2 - m)
    cut = l2 + t * (r1 - l2)

    direction = r1 - l2
    tangent = unit(direction)
    return cut, tangent, norm(l1 - p0), norm(cut - l2), norm(r1 - cut), norm(p3 - r2)


def arms(
    q: FloatArray, u: FloatArray, r: Runs, seg: Segments, lo: FloatArray, hi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The least-squares arm lengths for parameters ``u``, kept within ``[lo, hi]``."""
    b0, b1, b2, b3 = bernstein(u)
    t0, t1 = seg.t0[r.owner], seg.t1[r.owner]
    a1 = b1[:, None] * t0
    a2 = -b2[:, None] * t1
    rest = q - (b0 + b1)[:, None] * seg.p0[r.owner] - (b2 + b3)[:, None] * seg.p3[r.owner]
    c11 = r.sum(dot2(a1, a1))
    c12 = r.sum(dot2(a1, a2))
    c22 = r.sum(dot2(a2, a2))
    x1 = r.sum(dot2(a1, rest))
    x2 = r.sum(dot2(a2, rest))
    det = c11 * c22 - c12 * c12
    ok = det > 1e-12 * c11 * c22
    third = (lo + hi) * 0.0 + np.sqrt(dot2((seg.p3 - seg.p0), (seg.p3 - seg.p0))) / 3
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(ok, (x1 * c22 - x2 * c12) / det, third)
        b = np.where(ok, (c11 * x2 - c12 * x1) / det, third)
        a = np.clip(a, lo, hi)
        b = np.clip(b, lo, hi)
        # One arm at its bound: the other is the best for it (a 1-d least squares).
        b = np.where(ok & (c22 > 0), np.clip((x2 - c12 * a) / c22, lo, hi), b)
        a = np.where(ok & (c11 > 0), np.clip((x1 - c12 * b) / c11, lo, hi), a)
    return np.nan_to_num(a, nan=0.0), np.nan_to_num(b, nan=0.0)


def _stray(
    line: Polyline,
    r: Runs,
    u: FloatArray,
    controls: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    limit: FloatArray,
    slides: tuple[FloatArray, FloatArray] | None = None,
) -> tuple[FloatArray, np.ndarray]:
    """Per segment, a bound on the curve's largest distance from the polyline of its
    points, and whether it runs backward.

    The points' parameters, kept in order (a running maximum), cut the segment's
    parameter range into intervals from 0 to 1, one per edge of the stroke (the first
    and last: the edges into and out of the segment's points). On an interval the
    curve is measured against its edge and the edges beside it at the middle ``m``;
    within ``h`` of it the curve moves at most ``|B'(m)| h + |B''(m)| h^2 / 2 +
    |B'''| h^3 / 6`` (the Taylor expansion of the quadratic ``B'`` is exact), and at
    most ``L h`` (``L``, three times the longest control polygon leg, bounds the
    speed); a distance moves no faster. Intervals that this bound cannot keep within
    ``limit`` (per segment) are cut into parts measured the same way, for a few
    rounds, until it does or shows that it does not. Before a join that slides along
    a line (``slides``), the stroke is that line.
    """
    m = len(r.count)
    stray = np.zeros(m)
    backward = np.zeros(m, dtype=bool)
    full = np.flatnonzero(r.count > 0)
    if not len(full):
        return stray, backward
    points, linked = line.points, line.linked
    top = len(points) - 1
    mono = restarted_max(u, r.start[full])
    first, last = r.start[full], r.start[full] + r.count[full] - 1
    before = np.maximum(r.index[first] - 1, 0)
    has_before = linked[before] & (r.index[first] > 0)
    has_after = linked[np.minimum(r.index[last], top)]
    inner = np.flatnonzero(~r.last)
    lo = np.concatenate([np.zeros(len(full)), mono[inner], mono[last]])
    hi = np.concatenate([mono[first], mono[inner + 1], np.ones(len(full))])
    a = np.concatenate(
        [np.where(has_before, before, r.index[first]), r.index[inner], r.index[last]]
    )
    b = np.concatenate(
        [r.index[first], r.index[inner] + 1, np.where(has_after, r.index[last] + 1, r.index[last])]
    )
    owner = np.concatenate([full, r.owner[inner], full])
    p0, p1, p2, p3 = controls
    legs = np.maximum(np.maximum(norm(p1 - p0), norm(p2 - p1)), norm(p3 - p2))
    speed = 3.0 * legs[owner]
    jerk = 6.0 * norm(p3 - 3.0 * p2 + 3.0 * p1 - p0)[owner]

    # The line beside each end interval: through its join, along its slide.
    nan = np.full((len(owner), 2), np.nan)
    along, through = nan, nan.copy()
    if slides is not None:
        n0 = len(full)
        along = np.concatenate([slides[0][full], nan[n0:-n0], slides[1][full]])
        through = np.concatenate([p0[full], nan[n0:-n0], p3[full]])

    lim = limit[owner]

    def sample(
        k: IntArray, at: FloatArray, h: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, np.ndarray]:
        """For intervals ``k`` of half-width ``h`` about ``at``: the curve's distance
        from their edges at ``at``, a bound on it over the interval (the smaller of the
        movement bound and the convex-hull bound: the distance from one edge is convex,
        so the sub-curve's control points bound it), how far it can move, and whether
        it runs backward at ``at``."""
        c0, c1, c2, c3 = (x[owner[k]] for x in controls)
        ka, kb = a[k], b[k]
        ka0 = np.where(linked[np.maximum(ka - 1, 0)] & (ka > 0), ka - 1, ka)
        kb1 = np.where(linked[np.minimum(kb, top)], np.minimum(kb + 1, top), kb)
        sets = ((points[ka], points[kb]), (points[ka0], points[ka]), (points[kb], points[kb1]))
        slide = np.isfinite(along[k, 0])

        def each(p: FloatArray, i: IntArray) -> list[FloatArray]:
            """Distances of ``p`` (of intervals ``k[i]``) from their edges and from their
            slide line (or inf)."""
            off = p - through[k[i]]
            across = np.abs(off[:, 0] * along[k[i], 1] - off[:, 1] * along[k[i], 0])
            return [*(segment_distance(p, e0[i], e1[i]) for e0, e1 in sets),
                    np.where(slide[i], across, np.inf)]  # fmt: skip

        every = np.arange(len(k))
        mid = each(evaluate(c0, c1, c2, c3, at), every)
        d = np.minimum(np.minimum(mid[0], mid[1]), np.minimum(mid[2], mid[3]))
        d1, d2 = derivatives(c0, c1, c2, c3, at)
        taylor = h * (norm(d1) + h * (0.5 * norm(d2) + h * jerk[k] / 6.0))
        move = np.minimum(taylor, speed[k] * h)
        bound = d + move
        i = np.flatnonzero(bound > lim[k])  # the hull only where the movement is not enough
        if len(i):
            e0, e1, e2, e3 = c0[i], c1[i], c2[i], c3[i]
            lo_, hi_ = at[i] - h[i], at[i] + h[i]
            pa, pb = evaluate(e0, e1, e2, e3, lo_), evaluate(e0, e1, e2, e3, hi_)
            da, _ = derivatives(e0, e1, e2, e3, lo_)
            db, _ = derivatives(e0, e1, e2, e3, hi_)
            third = (2.0 * h[i] / 3.0)[:, None]
            hull = [each(q, i) for q in (pa, pa + third * da, pb - third * db, pb)]
            worst = [np.maximum(np.maximum(hull[0][j], hull[1][j]),
                                np.maximum(hull[2][j], hull[3][j])) for j in range(4)]  # fmt: skip
            held = np.minimum(np.minimum(worst[0], worst[1]), np.minimum(worst[2], worst[3]))
            bound[i] = np.minimum(bound[i], held)
        return d, bound, move, dot2(d1, line.tangent[ka] + line.tangent[kb]) < 0

    # Rounds of refinement: an interval whose bound is looser than its limit, while
    # its middle is within it, is cut into ``n`` parts, each measured the same way.
    k = np.arange(len(owner))
    at, width = lo, hi - lo
    bound = np.zeros(len(owner))
    back = np.zeros(len(owner), dtype=bool)
    for left in range(ROUNDS, 0, -1):
        d, reach, move, bk = sample(k, at + 0.5 * width, 0.5 * width)
        back[k[bk]] = True
        loose = (reach > lim[k]) & (d <= lim[k]) & (left > 1)
        np.maximum.at(bound, k[~loose], reach[~loose])
        if not loose.any():
            break
        k, at, width, d, move = k[loose], at[loose], width[loose], d[loose], move[loose]
        slack = np.maximum(lim[k] - d, 0.05 * lim[k])
        n = np.clip(np.ceil(move / slack), 2, SPLIT).astype(np.intp)
        j = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
        width = np.repeat(width / n, n)
        at = np.repeat(at, n) + j * width
        k = np.repeat(k, n)
    np.maximum.at(stray, owner, bound)
    backward[owner[back]] = True
    return stray, backward
