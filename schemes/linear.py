"""The linear (stationary) schemes: four-point, Chaikin, cubic B-spline.

Each coordinate is refined independently, so these schemes are affine invariant;
none of them reproduces circles.
"""

from __future__ import annotations

import numpy as np

from circlesub.schemes.batch import Batch, FloatArray
from circlesub.schemes.ends import EndKind, Ends
from circlesub.schemes.registry import Option, Scheme, register
from circlesub.schemes.stencil import end_stencil, norm, safe_div

_ALL_ENDS = tuple(EndKind)


def ghost_points(batch: Batch, ends: Ends) -> FloatArray:
    """The ghost point beyond each end of every polyline, shape ``(2, m, d)``.

    The four-point end rules of docs/mathematics.md section 1.1 [DLG87]: ``natural``
    ``2A - B``, ``constant-curvature`` ``3A - 3B + C``, ``not-a-knot``
    ``4A - 6B + 4C - D``, ``fixed-direction`` ``A -+ |AB| T/|T|``, ``dummy-point`` the
    given point. Too short a polyline falls back to a lower rule (see
    :class:`circlesub.schemes.stencil.EndStencil`). Rows of closed polylines are unused.
    """
    st = end_stencil(batch, ends)
    a, b, c, d = st.points(batch.points)
    ghost = 2 * a - b
    ghost = np.where(st.is_(EndKind.CONSTANT_CURVATURE)[..., None], 3 * a - 3 * b + c, ghost)
    ghost = np.where(st.is_(EndKind.NOT_A_KNOT)[..., None], 4 * a - 6 * b + 4 * c - d, ghost)
    tangent = safe_div(st.vector, norm(st.vector)[..., None])
    direction = np.array([-1.0, 1.0])[:, None, None]  # back at the start, on at the end
    fixed = a + direction * norm(b - a)[..., None] * tangent
    ghost = np.where(st.is_(EndKind.FIXED_DIRECTION)[..., None], fixed, ghost)
    return np.where(st.is_(EndKind.DUMMY_POINT)[..., None], st.vector, ghost)


def span_neighbours(batch: Batch, ends: Ends) -> tuple[FloatArray, ...]:
    """``A, B, C, D`` of the span leaving every point, ghost points at open ends.

    Arrays of shape ``(N, d)``; the row of an open polyline's last point (which has
    no span) is filler.
    """
    topo = batch.topology
    b = batch.points
    c = topo.shift(b, 1, axis=0)
    a = topo.shift(b, -1, axis=0)
    opened = ~batch.closed
    if opened.any():
        ghost = ghost_points(batch, ends)
        first, last = topo.first[opened], topo.last[opened]
        a[first] = ghost[0, opened]
        c[last] = ghost[1, opened]  # so that D, the next of C, is the ghost at the end
    d = topo.shift(c, 1, axis=0)
    return a, b, c, d


@register
class FourPoint(Scheme):
    """Interpolatory four-point scheme, Dyn, Levin & Gregory [DLG87].

    New point on span ``B, C``: ``(1/2 + w)(B + C) - w(A + D)``, tension ``w``
    (1/16 reproduces cubics). Open ends use ghost points chosen by the end condition.
    """

    name = "four-point"
    description = "Dyn-Levin-Gregory interpolatory 4-point scheme (C1; cubic precision at w=1/16)"
    interpolating = True
    circle_preserving = False
    end_conditions = _ALL_ENDS
    default_end = EndKind.NOT_A_KNOT
    options = (
        Option(
            "tension", 1 / 16, "tension w of the mask [-w, 0, 1/2+w, 1, 1/2+w, 0, -w]",
            bounds=(-1.0, 1.0),
        ),
    )  # fmt: skip

    def step(self, batch: Batch, ends: Ends) -> Batch:
        w = float(self.values["tension"])
        a, b, c, d = span_neighbours(batch, ends)
        new = b + c
        new *= 0.5 + w
        new -= w * (a + d)
        points, offsets = batch.topology.interleave_all(batch.points, new)
        return Batch(points, offsets, batch.closed)


@register
class Chaikin(Scheme):
    """Chaikin corner cutting (1974): the quadratic B-spline refinement.

    Each span ``B, C`` gives ``3/4 B + 1/4 C`` and ``1/4 B + 3/4 C``. Open polylines
    keep their two end points, so ``n`` points become ``2n`` (closed: ``2n``).
    """

    name = "chaikin"
    description = "Chaikin corner cutting, the quadratic B-spline (C1, approximating)"
    interpolating = False
    circle_preserving = False
    end_conditions = (EndKind.NATURAL,)
    default_end = EndKind.NATURAL
    open_extra = 0

    def step(self, batch: Batch, ends: Ends) -> Batch:
        topo = batch.topology
        p = batch.points
        b, c = topo.span_b, topo.span_c
        out = np.empty((2 * len(p), p.shape[1]))
        shift = ~batch.closed[topo.seg[b]]  # open polylines start with their end point
        q = 2 * b + shift
        out[q] = 0.75 * p[b] + 0.25 * p[c]
        out[q + 1] = 0.25 * p[b] + 0.75 * p[c]
        is_open = ~batch.closed & (batch.sizes > 0)
        out[2 * topo.first[is_open]] = p[topo.first[is_open]]
        out[2 * topo.last[is_open] + 1] = p[topo.last[is_open]]
        return Batch(out, 2 * batch.offsets, batch.closed)


@register
class CubicBSpline(Scheme):
    """Uniform cubic B-spline refinement (Lane & Riesenfeld 1980).

    Vertex points ``(P[j-1] + 6 P[j] + P[j+1]) / 8``, edge points ``(P[j] + P[j+1]) / 2``;
    open polylines keep their end points.
    """

    name = "cubic-bspline"
    description = "uniform cubic B-spline (C2, approximating)"
    interpolating = False
    circle_preserving = False
    end_conditions = (EndKind.NATURAL,)
    default_end = EndKind.NATURAL

    def step(self, batch: Batch, ends: Ends) -> Batch:
        topo = batch.topology
        p = batch.points
        inner = (topo.prev >= 0) & (topo.nxt >= 0)
        vertex = p.copy()
        vertex[inner] = (p[topo.prev[inner]] + 6 * p[inner] + p[topo.nxt[inner]]) / 8
        edge = 0.5 * (p[topo.span_b] + p[topo.span_c])
        points, offsets = topo.interleave(vertex, edge)
        return Batch(points, offsets, batch.closed)
