"""The circle-fit scheme of Chalmovianský & Jüttler [CJ], 2D, open and closed.

P. Chalmovianský, B. Jüttler, *A circle-preserving subdivision scheme based on local
algebraic fits* (2004/5). Formulas as resolved in docs/mathematics.md section 3: the new point
of a span ``a -> b`` with unit normals ``n_a, n_b`` is

    q = (a + b)/2 + (1/2) tan(beta/2) (b - a)^perp,    beta = (theta - phi)/2,

``theta - phi`` the angle from ``n_b`` to ``n_a``, ``(b - a)^perp`` the chord turned
+90 degrees, and its normal ``n_q = +-y`` (the unit chord turned +90 degrees) with the
sign that makes ``n_q . (n_a + n_b) > 0``. The paper prints the offset with the
opposite sign, which does not reproduce circles (see the tests).

Design choices
--------------
- ``theta - phi`` is taken as the principal value of the angle from ``n_b`` to
  ``n_a``, ``atan2(n_b x n_a, n_b . n_a)`` in ``(-pi, pi]``. That is the spec's
  local-frame ``atan2`` difference whenever the latter lies in ``(-pi, pi)`` (in
  particular on every circular arc shorter than a semicircle), needs no frame, and
  keeps ``|tan(beta/2)| <= 1``: ``q`` is never more than half a chord from the
  chord's midpoint, so it is finite for every finite input.
- Only the difference of the normal angles moves ``q``, so flipping every normal of a
  polyline (inward versus outward) changes nothing; mixing orientations within one
  polyline does (give normals consistently oriented).
- Where ``n_a . n_b <= -1 + OPPOSITE`` (opposite normals, to rounding: the fit is
  undetermined and the side it would take is noise, as at a cusp) or the chord
  has zero length, ``q = (a + b)/2`` and ``n_q`` is the normalised mean of ``n_a``,
  ``n_b`` (or ``n_a``), as the spec asks.
- [CJ] takes the arc nearest the chord, which is right while a span covers less
  than half its circle. Beyond the paper, a span over 180 degrees (a sparse sample,
  e.g. three points with a gap over 180 degrees) gets its new point on the major
  arc where the data show that circle: the two end normals are mirror images across
  the span's bisector (to ``SYMMETRIC``), parallel to the normals of the three-point
  circles at its ends, which are mirror images too, and whose tangent (they lie left
  of the direction of travel) at the span's start points away from its end: four
  points on one circle around the span (:func:`major_arcs`). An open polyline's end
  normals come from the end condition (``constant-curvature`` uses the same circle as
  the next point), so an end span needs the next span inward to show the circle by
  itself (four input points on one circle). Without this the new point went to the
  other arc and the polyline folded over; with it, a hairpin never draws a loop.

Normals
-------
Given normals (``batch.normals``, rows of NaN where none is given) are used as
given and win over the end conditions. Missing ones are estimated (docs/mathematics.md 3.1):
at an interior point, the normal of the circle through it and its two neighbours
(straight: of the chord), turned to the left of the direction of travel; on an open
polyline the end points take theirs from the end condition:

- ``natural``: the normal of the end chord;
- ``constant-curvature`` (the default): the circle through the three end points;
- ``fixed-direction``: perpendicular to the given tangent (direction of travel from
  the first towards the last point, at both ends);
- ``dummy-point``: the circle through ``Z, A, B`` (``Z`` before the first point at
  the start, after the last one at the end).

Too short a polyline falls back as :func:`circlesub.schemes.stencil.end_stencil` says
(``constant-curvature`` -> ``natural`` with 2 points). Where a polyline has some given
normals, its estimated ones are turned to the side most of the given ones point to,
so the orientation stays consistent. Degenerate estimates (a cusp, where the
three-point circle is undefined) take the left normal of the incoming edge (at an
open end, of the end chord). ``not-a-knot`` is not taken: the scheme needs only the
end normals, and a cubic extrapolation has no meaning for them.

Every output point carries a normal: old points keep theirs (given or estimated),
new points get ``n_q``, so later steps refine with them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from circlesub.schemes.batch import Batch, FloatArray, IntArray
from circlesub.schemes.ends import EndKind, Ends
from circlesub.schemes.registry import Scheme, register
from circlesub.schemes.stencil import BoolArray, end_stencil, nonzero, norm, supported_by_data

#: Normals this close to opposite (``1 + n_a . n_b``, dimensionless; within about 1.4e-6
#: rad of 180 degrees) leave the fit undetermined: the sign of their cross product is
#: rounding noise (e.g. at a cusp), so the span takes its midpoint.
OPPOSITE = 1e-12

#: A span's end normals are mirror images (``|(n_a + n_b) . chord| / |chord|``,
#: dimensionless) to this, where its two ends see one circle: the major-arc test.
SYMMETRIC = 1e-8
#: ... and they differ by more than this (``|tan(theta - phi)/2|``): no near-full circle.
MIN_MAJOR_TURN = 1e-6
#: Where a point's two unit edges have a dot product above this (a turn below about
#: 90 degrees), its three-point circle's tangent points towards the next point, by a
#: margin far above rounding: no major arc starts there (:func:`major_arcs`).
TURN_COS = 1e-6

#: End conditions the circle fit honours (they choose the end normals).
CIRCLE_FIT_ENDS = (
    EndKind.NATURAL,
    EndKind.CONSTANT_CURVATURE,
    EndKind.FIXED_DIRECTION,
    EndKind.DUMMY_POINT,
)


def _perp(v: FloatArray) -> FloatArray:
    """``v`` turned +90 degrees (2D, last axis)."""
    out = np.empty_like(v)
    np.negative(v[..., 1], out=out[..., 0])
    out[..., 1] = v[..., 0]
    return out


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def unit2(v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit 2D vectors (zero for zero vectors) and lengths.

    :func:`circlesub.schemes.stencil.norm` redoes at a larger scale the lengths whose squares may
    have underflowed, so an edge of 1e-200 still has a direction; the kernels' input
    is scaled into [-1, 1], so nothing overflows.
    """
    length = norm(v)
    return v / _divisor(length)[..., None], length


def _divisor(x: FloatArray) -> FloatArray:
    """:func:`circlesub.schemes.stencil.nonzero`, with no copy where no ``x`` is 0."""
    return x if (x != 0).all() else nonzero(x)


def circle_tangent(prev: FloatArray, x: FloatArray, nxt: FloatArray) -> FloatArray:
    """Unnormalised tangent at ``x`` of the circle through ``prev, x, nxt``.

    It points along the circle's traversal ``prev -> x -> nxt``: by inversion about
    ``x`` it is parallel to ``(nxt - x)/|nxt - x|^2 + (x - prev)/|x - prev|^2``, written
    here as ``d_out/(d_in + d_out) u_in + d_in/(d_in + d_out) u_out`` with unit edges
    ``u`` so that nothing overflows or underflows. Collinear points give the line's
    direction; zero only at a cusp (``nxt = prev``) or where an edge is zero.
    """
    u_in, d_in = unit2(x - prev)
    u_out, d_out = unit2(nxt - x)
    total = _divisor(d_in + d_out)
    return (d_out / total)[..., None] * u_in + (d_in / total)[..., None] * u_out


def _left_normal(tangent: FloatArray, fallback: Callable[[], FloatArray]) -> FloatArray:
    """Unit normal to the left of ``tangent``; of ``fallback()`` where ``tangent`` is 0."""
    t, length = unit2(tangent)
    if not (length > 0).all():
        t = np.where((length > 0)[..., None], t, unit2(fallback())[0])
    return _perp(t)


def tangent_normals(batch: Batch) -> FloatArray:
    """Unit normals of the three-point circles at every point, before the end conditions.

    Left of the direction of travel (docs/mathematics.md 3.1); at open ends, where a
    neighbour is missing, the one edge's normal; at a cusp the incoming edge's (at an
    open polyline's first point, the outgoing one's).
    """
    topo = batch.topology
    p = batch.points
    pv = topo.shift(p, -1, axis=0)  # the point itself at open ends
    nx = topo.shift(p, 1, axis=0)
    # At open ends pv or nx is the point itself: the tangent is then the one edge's
    # direction (overwritten by the end condition anyway).

    def fallback() -> FloatArray:  # the incoming edge where the circle has no tangent (a cusp)
        edge = p - pv
        starts = topo.first[~batch.closed & (batch.sizes > 0)]
        edge[starts] = nx[starts] - p[starts]
        return edge

    return _left_normal(circle_tangent(pv, p, nx), fallback)


def estimate_normals(batch: Batch, ends: Ends) -> FloatArray:
    """Unit normals at every point, left of the direction of travel (docs/mathematics.md 3.1).

    Parameters
    ----------
    batch : Batch
        Validated 2D polylines (given normals are ignored here).
    ends : Ends
        End conditions; they choose the normals at the ends of open polylines.

    Returns
    -------
    (N, 2) float
        Unit normals of the three-point circles [CJ]; open ends from the end rules.
    """
    topo = batch.topology
    normals = tangent_normals(batch)
    opened = ~batch.closed & (batch.sizes > 0)
    if not opened.any():
        return normals
    end_n = _end_normals(batch, ends)
    normals[topo.first[opened]] = end_n[0, opened]
    normals[topo.last[opened]] = end_n[1, opened]
    return normals


def _end_normals(batch: Batch, ends: Ends) -> FloatArray:
    """(2, m, 2) the end conditions' normals at the first (row 0) and last points."""
    st = end_stencil(batch, ends)
    a, b, c, _ = st.points(batch.points)
    # Direction of travel along the end chord: A -> B at the start, B -> A at the end.
    chord = np.stack((b[0] - a[0], a[1] - b[1]))
    tangent = chord  # natural; each other rule computed only where some end asks for it
    if (three := st.is_(EndKind.CONSTANT_CURVATURE)).any():
        tangent = np.where(three[..., None], _travel_tangent(a, b, c), tangent)
    if (fixed := st.is_(EndKind.FIXED_DIRECTION)).any():
        tangent = np.where(fixed[..., None], st.vector, tangent)
    if (dummy := st.is_(EndKind.DUMMY_POINT)).any():
        tangent = np.where(dummy[..., None], _travel_tangent(a, b, st.vector), tangent)
    return _left_normal(tangent, lambda: chord)


def _travel_tangent(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """The tangent at ``A`` of the circle through ``A, B, C`` (each ``(2, m, 2)``, rows
    start and end), traversed in the order of travel: ``C, A, B`` at the start, ``B, A,
    C`` at the end (the same cyclic order as the polyline's)."""
    return np.stack((circle_tangent(c[0], a[0], b[0]), circle_tangent(b[1], a[1], c[1])))


def _estimate_at(batch: Batch, ends: Ends, at: IntArray) -> FloatArray:
    """``estimate_normals(batch, ends)[at]``, the same bits, computed at ``at`` alone.

    The same elementwise expressions as :func:`tangent_normals` on the gathered
    neighbours; the end conditions' normals (all polylines at once) only where ``at``
    holds an open polyline's end point.
    """
    p = batch.points
    k = np.searchsorted(batch.offsets, at, side="right") - 1  # the polyline of each
    first, last = batch.offsets[k], batch.offsets[k + 1] - 1
    closed = batch.closed[k]
    # The neighbours as Topology.shift gives them: cyclic, or the point itself at open ends.
    prev = np.where(at == first, np.where(closed, last, at), at - 1)
    nxt = np.where(at == last, np.where(closed, first, at), at + 1)
    x, pv, nx = p[at], p[prev], p[nxt]
    start = (at == first) & ~closed

    def fallback() -> FloatArray:  # as in tangent_normals
        edge = x - pv
        edge[start] = nx[start] - x[start]
        return edge

    normals = _left_normal(circle_tangent(pv, x, nx), fallback)
    at_end = ~closed & (start | (at == last))
    if at_end.any():
        end_n = _end_normals(batch, ends)
        # As in estimate_normals, the last point's wins on a polyline of one point.
        row = np.where(at == last, 1, 0)[at_end]
        normals[at_end] = end_n[row, k[at_end]]
    return normals


def point_normals(batch: Batch, ends: Ends) -> FloatArray:
    """Given normals where there are any, estimated ones elsewhere, consistently oriented.

    Returns
    -------
    (N, 2) float
        Unit normals, finite everywhere.
    """
    given = batch.normals
    if given is not None and not np.isnan(given).any():
        return given
    est = estimate_normals(batch, ends)
    if given is None:
        return est
    has = ~np.isnan(given[:, 0])
    if not has.any():
        return est
    seg = batch.topology.seg
    # Turn each polyline's estimates to the side most of its given normals point to.
    vote = np.bincount(
        seg[has],
        weights=np.sign(_dot(np.where(has[:, None], given, 0.0), est))[has],
        minlength=batch.count,
    )
    flip = np.where(vote[seg] < 0, -1.0, 1.0)
    return np.where(has[:, None], given, flip[:, None] * est)


def fit_points(
    a: FloatArray, b: FloatArray, na: FloatArray, nb: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """New points and normals of spans ``a -> b`` by the circle fit [CJ].

    Parameters
    ----------
    a, b : (S, 2) float
        Span ends.
    na, nb : (S, 2) float
        Unit normals at the ends.

    Returns
    -------
    q : (S, 2) float
        ``(a + b)/2 + (1/2) tan(beta/2) (b - a)^perp`` (docs/mathematics.md 3); the midpoint
        where ``1 + na . nb <= OPPOSITE`` (undetermined fit).
    nq : (S, 2) float
        Unit normal at ``q``: the chord's normal, on the side of ``na + nb``.
    """
    q, nq, _ = _fit(a, b, na, nb)
    return q, nq


def _fit(
    a: FloatArray, b: FloatArray, na: FloatArray, nb: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`fit_points`, and the unit chords turned +90 degrees (zero for zero chords)."""
    chord = b - a
    mean = na + nb
    # theta - phi is the angle from nb to na, in (-pi, pi]; tan of its quarter by the
    # half-angle formula twice: tan(x/2) = sin x / (1 + cos x), with 1 + cos x =
    # |na + nb|^2 / 2 computed without cancellation (no arctan2, no tan).
    one_plus_cos = 0.5 * _dot(mean, mean)
    opposite = one_plus_cos <= OPPOSITE
    some_opposite = bool(opposite.any())
    if some_opposite:
        one_plus_cos = np.where(opposite, 1.0, one_plus_cos)
    half = _cross(nb, na) / one_plus_cos
    # 0.5 half / (1 + sqrt(1 + half^2)) and a + chord/2 + offset perp, in place.
    root = half * half
    root += 1.0
    np.sqrt(root, out=root)
    root += 1.0
    offset = 0.5 * half
    offset /= root
    if some_opposite:
        offset[opposite] = 0.0
    perp = _perp(chord)
    q = 0.5 * chord
    q += a
    q += offset[:, None] * perp
    y, length = unit2(perp)
    flip = _dot(y, mean) < 0  # -y there: mostly nowhere or everywhere
    if not flip.any():
        nq = y.copy()
    elif flip.all():
        nq = -y
    else:  # times -1: the same bits as negation, and faster than np.where on rows
        nq = y * np.where(flip, -1.0, 1.0)[:, None]
    if not (length > 0).all():  # no chord direction: the mean normal, or na
        mean_unit, mean_len = unit2(mean)
        fallback = np.where((mean_len > 0)[:, None], mean_unit, na)
        nq = np.where((length > 0)[:, None], nq, fallback)
    return q, nq, y


def _major_points(
    a: FloatArray, b: FloatArray, na: FloatArray, nb: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """:func:`fit_points` on the other branch of the normals' angle, the major arc.

    ``theta - phi`` is the principal value ``delta`` minus a full turn, so
    ``tan(beta/2) = tan(delta/4 -+ pi/2) = -1/tan(delta/4)``, and ``n_q`` faces away
    from ``n_a + n_b`` (the arc's apex lies across the centre from the chord).
    """
    chord = b - a
    mean = na + nb
    half = _cross(nb, na) / (0.5 * _dot(mean, mean))  # tan(delta/2), never 0 here
    offset = -0.5 * (1.0 + np.sqrt(1.0 + half * half)) / half  # -1/(2 tan(delta/4))
    perp = _perp(chord)
    y, _ = unit2(perp)
    nq = np.where((_dot(y, mean) > 0)[:, None], -y, y)
    return a + 0.5 * chord + offset[:, None] * perp, nq


def major_arcs(
    batch: Batch,
    normals: FloatArray,
    ends: Ends,
    nxt: FloatArray,
    n_nxt: FloatArray,
    left: FloatArray,
) -> BoolArray:
    """The spans over 180 degrees of a circle the points show (module docstring).

    Decided on the points alone, as in circle-four-point: the normals estimated from
    the three-point circles (left of the direction of travel, so the tangent is known)
    are mirror images across the span's bisector, the tangent at the span's start
    points away from its end, and the normals the fit uses are parallel to them (the
    fit's circle is that circle). An open end span needs the next span inward to show
    the circle too (:func:`circlesub.schemes.stencil.supported_by_data`). Carried
    normals alone are no evidence: at finer levels they keep an end condition's circle.

    ``normals`` are :func:`point_normals` (so, on a batch without normals, the
    estimated ones); ``nxt``, ``n_nxt``: the next point and its normal, for every
    point; ``left``: the unit chords turned +90 degrees (from :func:`_fit`).

    Every test is elementwise, so each is computed only on the spans still in the
    running, with the same expressions: the same bits as on every span. First, on all
    spans at once, one that needs no normals: where the polyline turns by less than
    about 90 degrees at a span's start (``u_in . u > TURN_COS`` for its unit edges, the
    dot product of ``left`` with the previous span's), the three-point circle's tangent
    there, ``t = w_in u_in + w_out u`` with weights of sum 1, has ``t . u > TURN_COS``,
    far above rounding, so ``e_a x u = -t . u / |t| < 0``: the tangent points towards
    the span's end. Open polylines' end points have the end conditions' normals
    instead; their end spans are decided in full once the next span inward agrees.
    """
    topo = batch.topology
    n = len(batch.points)
    # u_in . u for every span, as left's with the previous span's (cyclic on closed
    # polylines; at open first points it is not used).
    turn = np.empty(n)
    turn[1:] = _dot(left[:-1], left[1:])
    ring = batch.closed & (batch.sizes > 0)
    if ring.any():
        turn[topo.first[ring]] = _dot(left[topo.last[ring]], left[topo.first[ring]])
    cand = turn <= TURN_COS
    opened = ~batch.closed & (batch.sizes > 0)
    first, last = topo.first[opened], topo.last[opened]
    end_span = np.maximum(last - 1, first)
    long = last - first >= 3  # open polylines of four points or more
    head, tail = first[long], last[long] - 1
    tail = tail[cand[tail]]  # the turn test holds at an end span's inner start
    cand[first] = cand[end_span] = cand[last] = False  # only real spans left
    spans = np.flatnonzero(cand)

    def estimate(at: IntArray) -> FloatArray:
        """The estimated normals at ``at`` (on a batch without normals, ``normals``)."""
        return normals[at] if batch.normals is None else _estimate_at(batch, ends, at)

    spans, head, tail = (
        s[_symmetric(batch.points, nxt, normals, n_nxt, s)] for s in (spans, head, tail)
    )
    if len(head):
        head = head[_head_may_turn_away(estimate, batch.points, normals, nxt, n_nxt, head)]
    # An end span counts only where the next span inward agrees (supported_by_data):
    # that test first, on the spans inward of the end spans (real, not wrapping).
    inner = np.concatenate((head + 1, tail - 1))
    inner_agree = np.zeros(len(inner), dtype=bool)
    if len(inner):
        chord, _ = unit2(nxt[inner] - batch.points[inner])
        both = estimate(np.concatenate((inner, inner + 1)))
        inner_agree = np.abs(_dot(both[: len(inner)] + both[len(inner) :], chord)) <= SYMMETRIC
        ok = np.split(inner_agree, [len(head)])
        spans = np.concatenate((spans, head[ok[0]], tail[ok[1]]))
    same = np.zeros(n, dtype=bool)
    if not len(spans):
        return same
    same[spans] = _major_tests(estimate, batch, normals, nxt, n_nxt, spans)
    agree = np.zeros(n, dtype=bool)
    agree[inner] = inner_agree
    real = np.ones(n, dtype=bool)  # spans whose two normals come from input points
    real[first] = real[end_span] = False
    return supported_by_data(batch, same, agree, real)


def _symmetric(
    p: FloatArray, nxt: FloatArray, na: FloatArray, nb: FloatArray, spans: IntArray
) -> BoolArray:
    """The tests of :func:`major_arcs` on the fit's normals alone, at ``spans``: mirror
    images (``|mean . u| <= SYMMETRIC`` for the unit chord ``u``, without square roots or
    divisions), a turn ``|tan(delta/2)|`` above MIN_MAJOR_TURN (``delta`` the angle between
    the normals), not opposite."""
    chord = nxt[spans] - p[spans]
    na, nb = na[spans], nb[spans]
    mean = na + nb
    along = _dot(mean, chord)
    same = along * along <= SYMMETRIC**2 * _dot(chord, chord)
    one_plus_cos = 0.5 * _dot(mean, mean)
    same &= np.abs(_cross(nb, na)) > MIN_MAJOR_TURN * one_plus_cos
    same &= one_plus_cos > OPPOSITE
    return same


def _head_may_turn_away(
    estimate: Callable[[IntArray], FloatArray],
    p: FloatArray,
    normals: FloatArray,
    nxt: FloatArray,
    n_nxt: FloatArray,
    head: IntArray,
) -> BoolArray:
    """Tests of :func:`major_arcs` at open polylines' first spans without the end
    condition's normal ``e_a`` (the whole end rule runs only for the spans they leave).

    ``n_b`` parallel to ``e_b`` (one of the tests), and the tangent test with ``n_a`` for
    ``e_a``: the tests ask ``|n_a x e_a| <= SYMMETRIC`` with ``n_a . e_a`` of the sign
    ``s`` of ``n_b . e_b``, so for unit ``e_a`` and any ``n_a``, ``|n_a - s |n_a| e_a|
    <= sqrt 2 SYMMETRIC``, and ``e_a x u > 0`` needs ``s n_a x u > -sqrt 2 SYMMETRIC``
    (checked with 100 times that, far above rounding).
    """
    chord, _ = unit2(nxt[head] - p[head])
    na, nb, eb = normals[head], n_nxt[head], estimate(head + 1)
    sign = np.where(_dot(nb, eb) > 0, 1.0, -1.0)
    parallel = np.abs(_cross(nb, eb)) <= SYMMETRIC
    return parallel & (sign * _cross(na, chord) > -100 * SYMMETRIC)


def _next_point(batch: Batch, spans: IntArray) -> IntArray:
    """The end point of each span (cyclic on closed polylines), as Topology.shift."""
    k = np.searchsorted(batch.offsets, spans, side="right") - 1
    wrap = (spans == batch.offsets[k + 1] - 1) & batch.closed[k]
    return np.where(wrap, batch.offsets[k], spans + 1)


def _major_tests(
    estimate: Callable[[IntArray], FloatArray],
    batch: Batch,
    normals: FloatArray,
    nxt: FloatArray,
    n_nxt: FloatArray,
    spans: IntArray,
) -> BoolArray:
    """The tests of :func:`major_arcs` on the estimated normals, at ``spans``."""
    chord, _ = unit2(nxt[spans] - batch.points[spans])
    both = estimate(np.concatenate((spans, _next_point(batch, spans))))
    ea, eb = both[: len(spans)], both[len(spans) :]
    na, nb = normals[spans], n_nxt[spans]
    agree = np.abs(_dot(ea + eb, chord)) <= SYMMETRIC
    parallel = (np.abs(_cross(na, ea)) <= SYMMETRIC) & (np.abs(_cross(nb, eb)) <= SYMMETRIC)
    parallel &= (_dot(na, ea) > 0) == (_dot(nb, eb) > 0)  # one orientation at both ends
    # The tangent at the start, t = -e_a^perp, points away from the end: e_a x chord > 0.
    return agree & parallel & (_cross(ea, chord) > 0)


def fit_step(batch: Batch, normals: FloatArray, ends: Ends | None = None) -> Batch:
    """One circle-fit step given the normals at every point; the result carries normals.

    With ``ends`` (then ``normals`` are :func:`point_normals`), spans over 180 degrees
    of a circle the points show (:func:`major_arcs`) get their point on the major arc;
    without, every span takes the arc nearest its chord, as in [CJ].
    """
    topo = batch.topology
    p = batch.points
    # The span leaving every point (a filler span at open last points, dropped below).
    nxt, n_nxt = topo.shift(p, 1, axis=0), topo.shift(normals, 1, axis=0)
    q, nq, left = _fit(p, nxt, normals, n_nxt)
    if ends is not None:
        major = major_arcs(batch, normals, ends, nxt, n_nxt, left)
        if major.any():
            q[major], nq[major] = _major_points(p[major], nxt[major], normals[major], n_nxt[major])
    points, offsets = topo.interleave_all(p, q)
    new_normals, _ = topo.interleave_all(normals, nq)
    return Batch(points, offsets, batch.closed, new_normals)


@register
class CircleFit(Scheme):
    """Circle fit from points and normals, Chalmovianský & Jüttler [CJ]; 2D.

    Each span's new point lies where the algebraic circle fitted to its two end
    points and normals meets the span's perpendicular bisector, nearest the chord;
    its normal is the chord's normal there. Interpolating and circle-preserving (for
    inward, outward or estimated normals); the limit curve is G1. Open polylines
    need end normals only, chosen by the end condition where normals are estimated;
    given normals win over end conditions. See the module docstring for the
    estimation, orientation and fallbacks.
    """

    name = "circle-fit"
    description = "Chalmovianský-Jüttler circle fit from points and normals (2D, G1)"
    interpolating = True
    circle_preserving = True
    dimensions = (2,)
    end_conditions = CIRCLE_FIT_ENDS
    default_end = EndKind.CONSTANT_CURVATURE
    uses_normals = True

    def step(self, batch: Batch, ends: Ends) -> Batch:
        return fit_step(batch, point_normals(batch, ends), ends)
