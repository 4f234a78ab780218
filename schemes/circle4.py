"""The circle-preserving four-point scheme of Sabin & Dodgson [SD], 2D and 3D.

M. A. Sabin, N. A. Dodgson, *A circle-preserving variant of the four-point
subdivision scheme*, Mathematical Methods for Curves and Surfaces, Tromsø 2004.
Formulas as resolved in docs/mathematics.md section 2 (the three printed misprints fixed).
"""

from __future__ import annotations

import numpy as np

from circlesub.schemes import numerics
from circlesub.schemes.batch import Batch, FloatArray
from circlesub.schemes.ends import EndKind, Ends
from circlesub.schemes.registry import Option, Scheme, register
from circlesub.schemes.stencil import (
    BoolArray,
    EndStencil,
    cross,
    cross_axis,
    cross_c,
    dot_c,
    end_stencil,
    nonzero,
    norm,
    norm_c,
    safe_div,
    supported_by_data,
    unit,
)

#: A span's placement ratio is kept within [RATIO_FLOOR, 1/RATIO_FLOOR] so that a cusp
#: (zero chord around a vertex) never puts the new point exactly on an old one.
RATIO_FLOOR = 1e-6
#: The major arc is taken only where the two neighbouring circles agree this well
#: (``|R_b - R_c|``, dimensionless), i.e. where the points lie on one circle.
SAME_CIRCLE = 1e-8
#: ... and where the arc is not all but a full circle (``|R|^2`` above this).
MIN_MAJOR_R2 = 1e-12


def axis_norm2(v: FloatArray, edge: FloatArray, d: FloatArray) -> FloatArray:
    """``|v x edge|^2`` for axes ``v`` ((1, N) z-only in 2D) and edges of length ``d``."""
    if len(edge) == 2:
        vd = v[0] * d
        return vd * vd
    r = cross_c(v, edge)
    return dot_c(r, r)


def add_axis_term(out: FloatArray, v: FloatArray, edge: FloatArray) -> None:
    """``out += v x edge`` in place (in 2D ``v`` is the z component)."""
    if len(edge) == 2:
        out[0] -= v[0] * edge[1]
        out[1] += v[0] * edge[0]
    else:
        out += cross_c(v, edge)


def vertex_axes(batch: Batch, ends: Ends, pts: FloatArray) -> tuple[FloatArray, ...]:
    """Curvature axis vectors ``V`` at every point, with the quantities around them.

    ``V_B = (C - B) x (B - A) / (|C - B| |B - A| |C - A|)`` at interior points,
    written with unit edges so that it stays finite (0 on a cusp, where ``C = A``);
    open ends take ``V`` from their end condition (docs/mathematics.md section 4).

    Alongside, the signed cosines of the half arc angles that ``V_B`` implies for
    the span leaving ``B`` (``c_out``: the inscribed angle at ``A`` over ``BC``) and
    the span entering it (``c_in``: at ``C`` over ``AB``). They equal
    ``+-sqrt(1 - |V x chord|^2)`` but are computed from dot products, so they stay
    accurate for arcs near a semicircle, where the square root loses half the digits.

    Parameters
    ----------
    pts : (d, N) float
        ``batch.points`` component-major.

    Returns
    -------
    v : (1, N) or (3, N) float
        The axes (z component only in 2D).
    c_out, c_in : (N,) float
        The signed cosines (1 where straight; open ends from the end condition).
    edge : (d, N) float
        The edge leaving each point (zero at open last points).
    d, e : (N,) float
        Its length, and the chord ``|C - A|`` around each point.
    """
    topo = batch.topology
    after = topo.shift(pts, 1)
    edge = after - pts
    d = norm_c(edge)
    u = edge / nonzero(d)
    u_in = topo.shift(u, -1)
    chord = np.subtract(after, topo.shift(pts, -1), out=after)
    e = norm_c(chord)
    straight = e == 0  # a cusp (C == A), or an open end
    e_div = nonzero(e)
    v = cross_c(u, u_in) / e_div
    c_out = np.where(straight, 1.0, dot_c(u_in, chord) / e_div)
    c_in = np.where(straight, 1.0, dot_c(u, chord) / e_div)
    _apply_ends(batch, ends, v, c_out, c_in)
    return v, c_out, c_in, edge, d, e


def _apply_ends(
    batch: Batch, ends: Ends, v: FloatArray, c_out: FloatArray, c_in: FloatArray
) -> None:
    """Overwrite ``V`` and the end span's cosine at the ends of open polylines.

    Where a rule's arithmetic leaves the float range (spacing ratios near 1e300 make
    the not-a-knot extrapolation overflow), that end falls back to constant curvature.
    """
    opened = ~batch.closed
    if not opened.any():
        return
    with np.errstate(all="ignore"):
        end_v, end_c, cb, vb = _end_values(batch, ends, v, c_out, c_in)
    bad = ~(np.isfinite(end_v).all(axis=-1) & np.isfinite(end_c))
    if bad.any():
        end_v[bad], end_c[bad] = vb[bad], cb[bad]
    topo = batch.topology
    opened &= batch.sizes > 0
    first, last = topo.first[opened], topo.last[opened]
    v[:, first], c_out[first] = end_v[0, opened].T, end_c[0, opened]
    v[:, last], c_in[last] = end_v[1, opened].T, end_c[1, opened]


def _end_values(
    batch: Batch, ends: Ends, v: FloatArray, c_out: FloatArray, c_in: FloatArray
) -> tuple[FloatArray, ...]:
    """End axes and cosines of every polyline's two ends (docs/mathematics.md section 4)."""
    p = batch.points
    st = end_stencil(batch, ends)
    a, b, c, _ = st.points(p)
    ib, ic = st.index[:, :, 1], st.index[:, :, 2]
    vb = np.moveaxis(v[:, ib], 0, -1)
    vc = np.moveaxis(v[:, ic], 0, -1)
    # The cosine B's circle gives for the end span (its other span, seen from B).
    cb = np.stack((c_in[ib[0]], c_out[ib[1]]))
    chord = b - a
    ab = norm(chord)[..., None]
    end_v = np.zeros_like(vb)
    end_c = np.ones_like(cb)
    # Only the rules some end asks for (each is a dozen small array expressions).
    for kind in (EndKind.CONSTANT_CURVATURE, EndKind.NOT_A_KNOT, EndKind.FIXED_DIRECTION,
                 EndKind.DUMMY_POINT):  # fmt: skip
        chosen = st.is_(kind)
        if not chosen.any():
            continue
        value, cos = _end_rule(kind, st, vb, vc, cb, a, b, c, chord, ab)
        end_v = np.where(chosen[..., None], value, end_v)
        end_c = np.where(chosen, cos, end_c)
    return end_v, end_c, cb, vb


def _end_rule(
    kind: EndKind,
    st: EndStencil,
    vb: FloatArray,
    vc: FloatArray,
    cb: FloatArray,
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    chord: FloatArray,
    ab: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """One end rule's axes and cosines at every end (docs/mathematics.md section 4)."""
    if kind is EndKind.CONSTANT_CURVATURE:
        return vb, cb
    if kind is EndKind.NOT_A_KNOT:
        # Extrapolate linearly in arc length, then drop the part along AB (which does
        # not change V x AB, so the cosine follows from B's exactly).
        bc = norm(c - b)[..., None]
        k = safe_div(ab, bc)
        nak = vb + k * (vb - vc)
        r_b = cross_axis(vb, chord)
        dr = cross_axis(vb - vc, chord)
        c2_nak = cb**2 - k[..., 0] * (2 * numerics.dot(r_b, dr) + k[..., 0] * numerics.dot(dr, dr))
        if a.shape[-1] == 3:
            nak = nak - safe_div(numerics.dot(nak, chord)[..., None], ab**2) * chord
        # Too tight (|V_A x AB| > 1, c^2 < 0): reduce the axis to the semicircle on AB,
        # |V_A x AB| = 1 and c = 0 [SD]. |V_A x AB|^2 = 1 - c^2 (all of V_A is now across AB).
        tight = c2_nak < 0
        nak = np.where(
            tight[..., None], nak / np.sqrt(1.0 - np.minimum(c2_nak, 0.0))[..., None], nak
        )
        return nak, np.copysign(np.sqrt(np.maximum(c2_nak, 0.0)), cb)
    travel = np.array([1.0, -1.0])[:, None]  # the chord runs against travel at the end
    ua = safe_div(chord, ab)
    if kind is EndKind.FIXED_DIRECTION:
        tangent = unit(st.vector)[0]
        fixed = safe_div(cross(chord, tangent), ab**2)
        return fixed, travel * numerics.dot(tangent, ua)
    # dummy-point: the vertex formula with Z as the missing neighbour.
    z = st.vector
    uz, za = unit(a - z)
    uzb, zb = unit(b - z)
    dummy = travel[..., None] * safe_div(cross(ua, uz), zb[..., None])
    return dummy, np.where((za > 0) & (zb > 0), numerics.dot(uz, uzb), 1.0)


@register
class CircleFourPoint(Scheme):
    """Circle-preserving four-point scheme [SD], 2D and 3D, open and closed.

    The new point of a span lies on the circular arc through the span's ends whose
    curvature axis is the (weighted) mean of the axes at the two ends, at the
    distance ratio ``dl : dr`` that evens out uneven spacing; it is the rational
    quadratic Bézier ``(B, Q, C)`` with weights ``(1, c, 1)`` at ``t = dl/(dl + dr)``,
    evaluated in the ``cQ`` form that stays finite as ``c -> 0`` (docs/mathematics.md 2).

    Numerics: ``c^2 = 1 - |R|^2`` is evaluated as the exactly equal
    ``w_b c_b^2 + w_c c_c^2 + w_b w_c |R_b - R_c|^2`` (``R = w_b R_b + w_c R_c``,
    ``R_x = V_x x chord``, ``c_x`` the cosines from :func:`vertex_axes`), which keeps
    every digit for arcs near a semicircle. The paper clamps ``|R| <= 1`` (at most a
    semicircle); here the one axis that can ask for more, the not-a-knot end axis, is
    reduced to the semicircle on its end chord before the mean (``|V_A x AB| = 1``,
    ``c_A = 0``), so that ``|R| <= 1`` holds for every span with ``c`` consistent.

    Beyond the paper: where four real points around a span lie on one circle (the
    circles at its two ends agree to ``SAME_CIRCLE``) and both see the span as more
    than a semicircle, the major arc is taken (``c < 0``), so circles sampled with a
    gap over 180 degrees are reproduced too. An axis given by an end condition never
    counts as such evidence (see :meth:`_major_arcs`). Elsewhere the result is the
    paper's minor arc, which lies in the disk on the span's chord as diameter.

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
        # Spacing ratios near the float range (edges 1e-309 beside edges of 1) can
        # overflow V; such spans get the chord's midpoint (see the check below).
        with np.errstate(all="ignore"):
            return self._step(batch, ends)

    def _step(self, batch: Batch, ends: Ends) -> Batch:
        topo = batch.topology
        pts = np.ascontiguousarray(batch.points.T)  # (d, N): every component contiguous
        v, c_out, c_in, edge, d, e = vertex_axes(batch, ends, pts)
        # Span i runs from B = point i to C = B + edge; quantities "at C" are shifted.
        # The values at open last points (no span) are computed and dropped at the end.
        v_c = topo.shift(v, 1)
        c_c = topo.shift(c_in, 1)
        dl = np.sqrt(e)  # ratio lengths: the chords around the span's ends ...
        dr = topo.shift(dl, 1)
        self._end_span_ratios(batch, d, dl, dr)  # ... but edges on open end spans
        if not (dl > 0).all() or not (dr > 0).all():  # cusps: keep the ratio finite
            dl, dr = np.maximum(dl, RATIO_FLOOR * dr), np.maximum(dr, RATIO_FLOOR * dl)
            both_zero = (dl + dr) == 0
            dl[both_zero] = dr[both_zero] = 1.0

        # Mean axis Vnew = wb V_b + wc V_c; R = Vnew x edge; c^2 = 1 - |R|^2 computed
        # as wb c_b^2 + wc c_c^2 + wb wc |R_b - R_c|^2 (equal, and accurate).
        wb = dr / (dl + dr) if self.values["curvature_mean"] == "weighted" else 0.5
        dv = v - v_c
        vnew = v_c + wb * dv
        gap2 = axis_norm2(dv, edge, d)
        cc2 = c_c * c_c
        cos2 = cc2 + wb * (c_out * c_out - cc2) + wb * (1.0 - wb) * gap2
        # Every axis has |V x edge| <= 1 (the end rules see to it), so |R| <= 1 and
        # cos2 >= 0 up to rounding: the paper's clamp of |R| is never needed.
        cos_half = np.sqrt(np.maximum(cos2, 0.0))
        major = (c_out < 0) & (c_c < 0)
        if major.any():
            major = self._major_arcs(batch, major, gap2, axis_norm2(vnew, edge, d))
            cos_half[major] *= -1.0

        if self.values["placement"] == "bisector":
            dl = dr = np.ones_like(dl)
        # The rational Bezier (B, Q, C; 1, c, 1) at t = dl/(dl + dr), with
        # cQ = c (B + C)/2 + |C - B| R / 2 and C = B + edge, is B + alpha edge + beta R.
        h = dl * dr
        den = dl * dl + dr * dr + 2.0 * h * cos_half
        flat = den <= 0  # c = -1 with dl = dr: no such arc; take the chord's midpoint
        den[flat] = 1.0
        alpha = (dl * dl + h * cos_half) / den
        alpha[flat] = 0.5
        beta = h * d / den
        beta[flat] = 0.0
        new = pts + alpha * edge
        add_axis_term(new, beta * vnew, edge)
        lost = ~np.isfinite(new).all(axis=0)
        if lost.any():  # only on spacing ratios near the float range: the chord midpoint
            new[:, lost] = pts[:, lost] + 0.5 * edge[:, lost]
        points, offsets = topo.interleave_all(batch.points, new.T)
        return Batch(points, offsets, batch.closed)

    @staticmethod
    def _major_arcs(
        batch: Batch, candidate: BoolArray, gap2: FloatArray, r2: FloatArray
    ) -> BoolArray:
        """Spans to take as the major arc, among ``candidate`` (both cosines negative).

        A span qualifies where the circles at its two ends agree (``gap2 <=
        SAME_CIRCLE^2``), the arc is not a full circle, and the agreement is the data's
        (:func:`circlesub.schemes.stencil.supported_by_data`): an open end's axis comes
        from the end condition (``constant-curvature`` copies the next one), so an end
        span needs the next span inward to agree too, four input points on one circle.
        Otherwise a hairpin near an end would draw the major arc of the circle through
        its first three points.
        """
        agree = gap2 <= SAME_CIRCLE**2
        same = candidate & agree & (r2 > MIN_MAJOR_R2)
        if not same.any() or batch.closed.all():
            return same
        real = np.ones_like(same)  # spans whose two axes come from input points
        opened = ~batch.closed & (batch.sizes > 1)
        real[batch.offsets[:-1][opened]] = False
        real[batch.offsets[1:][opened] - 2] = False
        return supported_by_data(batch, same, agree, real)

    @staticmethod
    def _end_span_ratios(batch: Batch, d: FloatArray, dl: FloatArray, dr: FloatArray) -> None:
        """Open end spans compare edge lengths (docs/mathematics.md 2): span 1 ``d1 : d2``,
        span n ``d(n-1) : dn``; a lone span (two points) takes its midpoint."""
        opened = ~batch.closed
        if not opened.any():
            return
        first = batch.offsets[:-1][opened]
        last = batch.offsets[1:][opened] - 1
        lone = last - first == 1
        head, tail = first[~lone], last[~lone] - 1  # first and last spans
        dl[head], dr[head] = np.sqrt(d[head]), np.sqrt(d[head + 1])
        dl[tail], dr[tail] = np.sqrt(d[tail - 1]), np.sqrt(d[tail])
        dl[first[lone]] = dr[first[lone]] = 1.0
