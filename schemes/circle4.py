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


def vertex_axes(batch: Batch, ends: Ends) -> tuple[FloatArray, ...]:
    """Curvature axis vectors ``V`` at every point, with the quantities around them.

    ``V_B = (C - B) x (B - A) / (|C - B| |B - A| |C - A|)`` at interior points,
    written with unit edges so that it stays finite (0 on a cusp, where ``C = A``);
    open ends take ``V`` from their end condition (SCHEMES.md section 4).

    Returns
    -------
    v : (N, 1) or (N, 3) float
        The axes (z component only in 2D).
    u, d : (N, d), (N,) float
        Unit edge leaving each point and its length (zero at open last points).
    e : (N,) float
        The chord ``|C - A|`` around each point (zero at open ends).
    """
    topo = batch.topology
    p = batch.points
    index = np.arange(len(p))
    nx = np.where(topo.nxt >= 0, topo.nxt, index)
    pv = np.where(topo.prev >= 0, topo.prev, index)
    u, d = unit(p[nx] - p)
    e = norm(p[nx] - p[pv])
    v = safe_div(cross(u, u[pv]), e[:, None])

    st = end_stencil(batch, ends)
    a, b, c, _ = st.points(p)
    vb = v[st.index[:, :, 1]]
    vc = v[st.index[:, :, 2]]
    ab = norm(b - a)[..., None]
    bc = norm(c - b)[..., None]
    # not-a-knot: extrapolate linearly in arc length, then drop the part along AB.
    nak = safe_div((ab + bc) * vb - ab * vc, bc)
    if p.shape[1] == 3:
        along = b - a
        nak = nak - safe_div(np.einsum("...i,...i->...", nak, along)[..., None], ab**2) * along
    tangent = unit(st.vector)[0]
    fixed = safe_div(cross(b - a, tangent), ab**2)
    # dummy-point: the vertex formula with Z as the missing neighbour.
    z = st.vector
    sign = np.array([1.0, -1.0])[:, None, None]
    ua, _ = unit(b - a)
    uz, _ = unit(a - z)
    dummy = sign * safe_div(cross(ua, uz), norm(b - z)[..., None])

    end_v = np.zeros_like(vb)
    for kind, value in (
        (EndKind.CONSTANT_CURVATURE, vb),
        (EndKind.NOT_A_KNOT, nak),
        (EndKind.FIXED_DIRECTION, fixed),
        (EndKind.DUMMY_POINT, dummy),
    ):
        end_v = np.where(st.is_(kind)[..., None], value, end_v)
    opened = st.open_ & (batch.sizes > 0)
    v[topo.first[opened]] = end_v[0, opened]
    v[topo.last[opened]] = end_v[1, opened]
    return v, u, d, e


@register
class CircleFourPoint(Scheme):
    """Circle-preserving four-point scheme [SD], 2D and 3D, open and closed.

    The new point of a span lies on the circular arc through the span's ends whose
    curvature axis is the (weighted) mean of the axes at the two ends, at the
    distance ratio ``dl : dr`` that evens out uneven spacing; it is the rational
    quadratic Bézier ``(B, Q, C)`` with weights ``(1, c, 1)`` at ``t = dl/(dl + dr)``,
    evaluated in the ``cQ`` form that stays finite as ``c -> 0`` (SCHEMES.md 2).

    Beyond the paper: an arc longer than a semicircle is recognised (both
    neighbouring three-point circles see the span under an inscribed angle over
    90 degrees) and the major arc is taken (``c < 0``), so circles sampled at any
    spacing, even with a gap over 180 degrees, are reproduced. Where the mean axis
    asks for a tighter arc than the chord allows (``|R| > 1``), the semicircle is
    used, as in the paper.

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
        Option("placement", "geometric", "where on the arc the new point goes", ("geometric", "bisector")),
        Option("curvature_mean", "weighted", "how the two end axes are averaged", ("weighted", "arithmetic")),
    )

    def step(self, batch: Batch, ends: Ends) -> Batch:
        topo = batch.topology
        p = batch.points
        v, u, d, e = vertex_axes(batch, ends)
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
            vnew = (dr[:, None] * v[b] + dl[:, None] * v[c]) / (dl + dr)[:, None]
        else:
            vnew = 0.5 * (v[b] + v[c])
        chord = p[c] - p[b]
        length = d[b]
        r = cross_axis(vnew, chord)
        rn = norm(r)
        r = np.where((rn > 1)[:, None], safe_div(r, rn[:, None]), r)
        cos_half = np.sqrt(np.clip(1.0 - np.einsum("ij,ij->i", r, r), 0.0, 1.0))
        major = self._major(p, b, c, topo.prev[b], topo.nxt[c])
        cos_half = np.where(major, -cos_half, cos_half)

        if self.values["placement"] == "bisector":
            dl = dr = np.ones_like(dl)
        cq = cos_half[:, None] * 0.5 * (p[b] + p[c]) + 0.5 * length[:, None] * r
        wb, wq, wc = dr * dr, 2 * dl * dr, dl * dl
        new = (wb[:, None] * p[b] + wq[:, None] * cq + wc[:, None] * p[c]) / (
            wb + wq * cos_half + wc
        )[:, None]
        points, offsets = topo.interleave(p, new)
        return Batch(points, offsets, batch.closed)

    @staticmethod
    def _major(
        p: FloatArray, b: np.ndarray, c: np.ndarray, pa: np.ndarray, pd: np.ndarray
    ) -> np.ndarray:
        """Spans that the neighbouring 3-point circles see as more than a semicircle.

        The arc ``B -> C`` of the circle through ``A, B, C`` that misses ``A`` is
        major exactly when the inscribed angle at ``A`` is obtuse,
        ``(B - A).(C - A) < 0``; likewise with ``D`` on the circle through ``B, C, D``.
        ``pa``/``pd`` are -1 where the span has no such neighbour (open ends).
        """
        has_a, has_d = pa >= 0, pd >= 0
        ia, id_ = np.where(has_a, pa, b), np.where(has_d, pd, c)
        obtuse_a = np.einsum("ij,ij->i", p[b] - p[ia], p[c] - p[ia]) < 0
        obtuse_d = np.einsum("ij,ij->i", p[b] - p[id_], p[c] - p[id_]) < 0
        return (has_a | has_d) & (obtuse_a | ~has_a) & (obtuse_d | ~has_d)
