"""The circle-preserving four-point scheme of Sabin & Dodgson [SD], 2D and 3D.

M. A. Sabin, N. A. Dodgson, *A circle-preserving variant of the four-point
subdivision scheme*, Mathematical Methods for Curves and Surfaces, Tromsø 2004.
Formulas as resolved in SCHEMES.md section 2 (the three printed misprints fixed).
"""

from __future__ import annotations

import numpy as np

from schemes.batch import Batch, FloatArray
from schemes.ends import EndKind, Ends
from schemes.registry import Option, Scheme, register
from schemes.stencil import cross, cross_axis, end_stencil, norm, safe_div, unit

#: A span's placement ratio is kept within [RATIO_FLOOR, 1/RATIO_FLOOR] so that a cusp
#: (zero chord around a vertex) never puts the new point exactly on an old one.
RATIO_FLOOR = 1e-6
#: The major arc is taken only where the two neighbouring circles agree this well
#: (``|R_b - R_c|``, dimensionless), i.e. where the points lie on one circle.
SAME_CIRCLE = 1e-8
#: ... and where the arc is not all but a full circle (``|R|^2`` above this).
MIN_MAJOR_R2 = 1e-12


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.einsum("...i,...i->...", a, b)


def vertex_axes(batch: Batch, ends: Ends) -> tuple[FloatArray, ...]:
    """Curvature axis vectors ``V`` at every point, with the quantities around them.

    ``V_B = (C - B) x (B - A) / (|C - B| |B - A| |C - A|)`` at interior points,
    written with unit edges so that it stays finite (0 on a cusp, where ``C = A``);
    open ends take ``V`` from their end condition (SCHEMES.md section 4).

    Alongside, the signed cosines of the half arc angles that ``V_B`` implies for
    the span leaving ``B`` (``c_out``: the inscribed angle at ``A`` over ``BC``) and
    the span entering it (``c_in``: at ``C`` over ``AB``). They equal
    ``+-sqrt(1 - |V x chord|^2)`` but are computed from dot products, so they stay
    accurate for arcs near a semicircle, where the square root loses half the digits.

    Returns
    -------
    v : (N, 1) or (N, 3) float
        The axes (z component only in 2D).
    c_out, c_in : (N,) float
        The signed cosines (1 where straight; open ends from the end condition).
    d : (N,) float
        Length of the edge leaving each point (zero at open last points).
    e : (N,) float
        The chord ``|C - A|`` around each point (zero at open ends).
    """
    topo = batch.topology
    p = batch.points
    index = np.arange(len(p))
    nx = np.where(topo.nxt >= 0, topo.nxt, index)
    pv = np.where(topo.prev >= 0, topo.prev, index)
    u, d = unit(p[nx] - p)
    w, e = unit(p[nx] - p[pv])
    v = safe_div(cross(u, u[pv]), e[:, None])
    inner = (topo.prev >= 0) & (topo.nxt >= 0) & (e > 0)
    c_out = np.where(inner, _dot(u[pv], w), 1.0)
    c_in = np.where(inner, _dot(u, w), 1.0)

    st = end_stencil(batch, ends)
    a, b, c, _ = st.points(p)
    ib, ic = st.index[:, :, 1], st.index[:, :, 2]
    vb, vc = v[ib], v[ic]
    # The cosine B's circle gives for the end span (its other span, seen from B).
    cb = np.stack((c_in[ib[0]], c_out[ib[1]]))
    chord = b - a
    ab = norm(chord)[..., None]
    bc = norm(c - b)[..., None]
    # not-a-knot: extrapolate linearly in arc length, then drop the part along AB
    # (which does not change V x AB, so the cosine follows from B's exactly).
    k = safe_div(ab, bc)
    nak = vb + k * (vb - vc)
    r_b = cross_axis(vb, chord)
    dr = cross_axis(vb - vc, chord)
    c2_nak = cb**2 - k[..., 0] * (2 * _dot(r_b, dr) + k[..., 0] * _dot(dr, dr))
    if p.shape[1] == 3:
        nak = nak - safe_div(_dot(nak, chord)[..., None], ab**2) * chord
    tangent = unit(st.vector)[0]
    ua = safe_div(chord, ab)
    fixed = safe_div(cross(chord, tangent), ab**2)
    travel = np.array([1.0, -1.0])[:, None]  # the chord runs against travel at the end
    c_fixed = travel * _dot(tangent, ua)
    # dummy-point: the vertex formula with Z as the missing neighbour.
    z = st.vector
    uz, za = unit(a - z)
    uzb, zb = unit(b - z)
    dummy = travel[..., None] * safe_div(cross(ua, uz), zb[..., None])
    c_dummy = np.where((za > 0) & (zb > 0), _dot(uz, uzb), 1.0)

    end_v = np.zeros_like(vb)
    end_c = np.ones_like(cb)
    for kind, value, cos in (
        (EndKind.CONSTANT_CURVATURE, vb, cb),
        (EndKind.NOT_A_KNOT, nak, np.copysign(np.sqrt(np.abs(c2_nak)), cb) * np.sign(c2_nak)),
        (EndKind.FIXED_DIRECTION, fixed, c_fixed),
        (EndKind.DUMMY_POINT, dummy, c_dummy),
    ):
        chosen = st.is_(kind)
        end_v = np.where(chosen[..., None], value, end_v)
        end_c = np.where(chosen, cos, end_c)
    opened = st.open_ & (batch.sizes > 0)
    first, last = topo.first[opened], topo.last[opened]
    v[first], c_out[first] = end_v[0, opened], end_c[0, opened]
    v[last], c_in[last] = end_v[1, opened], end_c[1, opened]
    return v, c_out, c_in, d, e


@register
class CircleFourPoint(Scheme):
    """Circle-preserving four-point scheme [SD], 2D and 3D, open and closed.

    The new point of a span lies on the circular arc through the span's ends whose
    curvature axis is the (weighted) mean of the axes at the two ends, at the
    distance ratio ``dl : dr`` that evens out uneven spacing; it is the rational
    quadratic Bézier ``(B, Q, C)`` with weights ``(1, c, 1)`` at ``t = dl/(dl + dr)``,
    evaluated in the ``cQ`` form that stays finite as ``c -> 0`` (SCHEMES.md 2).

    Numerics: ``c^2 = 1 - |R|^2`` is evaluated as the exactly equal
    ``w_b c_b^2 + w_c c_c^2 + w_b w_c |R_b - R_c|^2`` (``R = w_b R_b + w_c R_c``,
    ``R_x = V_x x chord``, ``c_x`` the cosines from :func:`vertex_axes`), which keeps
    every digit for arcs near a semicircle. Where ``|R| > 1`` (an end axis asks for
    a tighter arc than the chord allows) the semicircle is used, as in the paper.

    Beyond the paper: where the points around a span lie on one circle (the two
    neighbouring circles agree to ``SAME_CIRCLE``) and both see the span as more than
    a semicircle, the major arc is taken (``c < 0``), so circles sampled with a gap
    over 180 degrees are reproduced too. Elsewhere the result is the paper's.

    Options: ``placement`` ``geometric`` (the ratio above) or ``bisector`` (the
    arc's midpoint; the curvature mean still uses the geometric weights);
    ``curvature_mean`` ``weighted`` or ``arithmetic``.
    """

    name = "circle-four-point"
    description = "Sabin-Dodgson circle-preserving 4-point scheme (2D and 3D)"
    interpolating = True
    circle_preserving = True
    end_conditions = tuple(EndKind)
    default_end = EndKind.NOT_A_KNOT
    options = (
        Option(
            "placement", "geometric", "where on the arc the new point goes",
            ("geometric", "bisector"),
        ),
        Option(
            "curvature_mean", "weighted", "how the two end axes are averaged",
            ("weighted", "arithmetic"),
        ),
    )  # fmt: skip

    def step(self, batch: Batch, ends: Ends) -> Batch:
        topo = batch.topology
        p = batch.points
        v, c_out, c_in, d, e = vertex_axes(batch, ends)
        b, c = topo.span_b, topo.span_c
        has_prev = topo.prev[b] >= 0
        has_next = topo.nxt[c] >= 0
        pv = np.where(has_prev, topo.prev[b], b)
        # Ratio lengths: chords around the span's ends; end spans compare edges.
        dl = np.where(has_prev, np.where(has_next, e[b], d[pv]), d[b])
        dr = np.where(has_next, np.where(has_prev, e[c], d[c]), d[b])
        lone = ~has_prev & ~has_next
        dl = np.sqrt(np.where(lone, 1.0, dl))
        dr = np.sqrt(np.where(lone, 1.0, dr))
        dl, dr = np.maximum(dl, RATIO_FLOOR * dr), np.maximum(dr, RATIO_FLOOR * dl)
        dl, dr = np.where(dl + dr > 0, dl, 1.0), np.where(dl + dr > 0, dr, 1.0)

        if self.values["curvature_mean"] == "weighted":
            wb = dr / (dl + dr)
        else:
            wb = np.full_like(dl, 0.5)
        wc = 1.0 - wb
        chord = p[c] - p[b]
        rb = cross_axis(v[b], chord)
        rc = cross_axis(v[c], chord)
        r = wb[:, None] * rb + wc[:, None] * rc
        gap = rb - rc
        cb, cc = c_out[b], c_in[c]
        cos2 = wb * cb**2 + wc * cc**2 + wb * wc * _dot(gap, gap)
        too_tight = cos2 < 0
        r = np.where(too_tight[:, None], safe_div(r, norm(r)[:, None]), r)
        cos_half = np.sqrt(np.maximum(cos2, 0.0))
        major = (cb < 0) & (cc < 0) & (_dot(gap, gap) <= SAME_CIRCLE**2)
        major &= _dot(r, r) > MIN_MAJOR_R2
        cos_half = np.where(major, -cos_half, cos_half)

        if self.values["placement"] == "bisector":
            dl = dr = np.ones_like(dl)
        cq = cos_half[:, None] * 0.5 * (p[b] + p[c]) + 0.5 * d[b][:, None] * r
        w0, w1, w2 = dr * dr, 2 * dl * dr, dl * dl
        den = w0 + w1 * cos_half + w2
        num = w0[:, None] * p[b] + w1[:, None] * cq + w2[:, None] * p[c]
        new = np.where((den > 0)[:, None], safe_div(num, den[:, None]), 0.5 * (p[b] + p[c]))
        points, offsets = topo.interleave(p, new)
        return Batch(points, offsets, batch.closed)
