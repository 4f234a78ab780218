"""EXPERIMENTAL: the conic-fit variant of the circle fit [CJ, section VI], 2D.

P. Chalmovianský, B. Jüttler, *A circle-preserving subdivision scheme based on local
algebraic fits* (2004/5), section VI, reports without detail a variant that fits a
general conic to four consecutive points with normals, for smoother curvature. This
module is one design of it, after SCHEMES.md section 3.2. It reproduces circles (any
normals orientation, estimated normals) and, given exact normals, ellipses and other
conics; on generic input it is measurably WORSE than ``circle-fit`` (below).

Design choices
--------------
- Fit: for the span ``B -> C`` with neighbours ``A, D``, the homogeneous algebraic
  fit: rows ``f(p) = 0`` and ``grad f(p) x n = 0`` for the four points (gradient
  parallel to the normal, either sign, so normal orientation does not matter), in
  coordinates centred on the four points and scaled to unit size; the coefficients
  are the right singular vector of the smallest singular value (one batched
  ``np.linalg.svd`` over all spans).
- New point: the root of ``f`` on the span's perpendicular bisector nearest the chord
  midpoint (stable quadratic formula); its normal the normalised gradient there,
  turned to the side of the circle-fit normal.
- Guards, each falling back to the ``circle-fit`` point and normal of the span
  (:func:`circlesub.schemes.circlefit.fit_points`): the window does not determine one conic
  (second smallest singular value below ``UNDETERMINED`` times the largest: e.g. four
  collinear points); no real root, or the root farther than the chord length from the
  midpoint; the root departs from the circle-fit point by more than
  ``sagitta_fraction`` (default 0.25) times the circle-fit sagitta, unless the window
  lies on a conic to rounding (smallest singular value below ``CONSISTENT`` times the
  next), so that sparse samples of exact conics are still reproduced. Straight spans
  have no sagitta, so they stay straight.
- Windows whose points and normals lie on one circle (to ``ON_CIRCLE``) take the
  circle-fit point directly: it is the conic's, and the SVD of a nearly straight
  window is only good to about ``eps / (window size)^2`` (this took a 1000-point
  circle after 8 steps from 2e-11 to 2e-14 relative error).
- End spans of open polylines (no ``A`` or no ``D``) and closed triangles (``A = D``)
  use the circle-fit point. Normals are as in ``circle-fit`` (given, else estimated;
  the same end conditions choose the end normals; given normals win); old points keep
  their normals, new points carry the conic's.

Variants measured as below (median max / RMS): no sagitta guard at all
(``sagitta_fraction=1e300``: blob 1.8e3 / 186, noisy 378 / 45); ``sagitta_fraction``
0.5 (blob 9.0 / 1.42, noisy 22.0 / 2.38). Tried and dropped, measured with an earlier
fit lacking the ``sqrt 2`` weight: letting old normals adapt to the normalised mean
gradient of the two conics through them (no better: blob 4.3 / 0.81, noisy 15.1 / 1.6
with a worst seed of 222, and circles drifted to 2e-10 at fine levels); clamping the
departure to the sagitta band instead of falling back (blob 75 / 7.2, noisy 105 / 12);
weighting the gradient rows by 0.1 or 10 (no better than 1).

Measured comparison with circle-fit
-----------------------------------
Closed polylines, estimated normals, 5 steps; metric: second differences (by index)
of the discrete signed curvature (SCHEMES.md 5) at every output point, their max and
RMS, median over seeds 0-9 (worst seed's max in brackets), see
``tests/test_conicfit.py::test_documented_comparison``:

=============================================  ==================  ==================
input                                          circle-fit          conic-fit
=============================================  ==================  ==================
random blob: 14 points at random angles,       max 1.62 [3.66]     max 4.39 [22.7]
r = 1 + sum_k=2..4 N(0, 0.15/k) cos(k t + c)   RMS 0.269           RMS 0.746
noisy 2:1 ellipse: 24 even points + N(0, 0.03) max 4.88 [8.18]     max 12.7 [22.6]
                                               RMS 0.690           RMS 1.52
=============================================  ==================  ==================

So on generic data conic-fit's curvature is about 2.5-3 times rougher than
circle-fit's (as SCHEMES.md 3.2 predicted). Where it wins is on conics with exact
normals: a 4:1 ellipse from 16 random points, 6 steps, stays on the ellipse to 1e-15
(implicit value), against 5.7e-2 for circle-fit. Speed: 5.0 s for one step from 500k
to 1M points (the batched SVD dominates), against 0.27 s for circle-fit.
"""

from __future__ import annotations

import numpy as np

from circlesub.schemes.batch import Batch, FloatArray
from circlesub.schemes.circlefit import CIRCLE_FIT_ENDS, fit_points, point_normals, unit2
from circlesub.schemes.ends import EndKind, Ends
from circlesub.schemes.registry import Option, Scheme, register

#: A conic whose second smallest singular value is below this fraction of the largest
#: is not determined by its window (a pencil of conics fits): use the circle fit.
UNDETERMINED = 1e-13
#: A window whose smallest singular value is below this fraction of the next lies on a
#: conic (to rounding): its conic point is taken even beyond the sagitta band, so
#: conics are reproduced at any sampling.
CONSISTENT = 1e-6
#: A window whose points and normals lie on one circle to this (in units of the
#: window's size) takes the circle-fit point.
ON_CIRCLE = 1e-9
TINY_CHORD = 1e-150
ROOT2 = np.sqrt(2.0)


def _perp(v: FloatArray) -> FloatArray:
    return np.stack((-v[..., 1], v[..., 0]), axis=-1)


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def fit_conics(points: FloatArray, normals: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Homogeneous algebraic conic fits to windows of points with normals.

    Rows ``f(p_i) = 0`` and ``grad f(p_i) x n_i = 0`` (gradient parallel to the normal,
    either sign), ``f = a x^2 + b xy + c y^2 + d x + e y + g``; the coefficients are
    the right singular vector of the smallest singular value [CJ, section VI; SCHEMES.md
    3.2]. Exact for any conic through the points with those normals; on other data the
    least-squares choice is similarity invariant (the ``xy`` column is weighted by
    ``sqrt 2``).

    Parameters
    ----------
    points, normals : (S, k, 2) float
        Windows of ``k`` points (in local, centred and unit-scaled coordinates) and
        unit normals.

    Returns
    -------
    coef : (S, 6) float
        Unit coefficient vectors ``(a, b, c, d, e, g)``.
    sv : (S, 6) float
        The singular values, largest first.
    """
    x, y = points[..., 0], points[..., 1]
    nx, ny = normals[..., 0], normals[..., 1]
    one, zero = np.ones_like(x), np.zeros_like(x)
    f_rows = np.stack((x * x, x * y, y * y, x, y, one), axis=-1)
    # grad f = (2ax + by + d, bx + 2cy + e); its cross product with n, per coefficient.
    g_rows = np.stack((2 * x * ny, y * ny - x * nx, -2 * y * nx, ny, -nx, zero), axis=-1)
    rows = np.concatenate((f_rows, g_rows), axis=1)
    # Solve for (a, b / sqrt 2, c, d, e, g): its norm is rotation invariant (that of
    # the quadratic form's matrix plus the linear part's), so the fit is too.
    rows[..., 1] *= ROOT2
    _, sv, vh = np.linalg.svd(rows, full_matrices=False)
    coef = vh[:, -1, :].copy()
    coef[:, 1] *= ROOT2
    return coef, sv


def conic_gradient(coef: FloatArray, u: FloatArray) -> FloatArray:
    """``grad f`` at points ``u`` (S, 2) of conics ``coef`` (S, 6)."""
    a, b, c, d, e = (coef[:, i] for i in range(5))
    return np.stack(
        (2 * a * u[:, 0] + b * u[:, 1] + d, b * u[:, 0] + 2 * c * u[:, 1] + e), axis=-1
    )


def _nearest_root(
    alpha: FloatArray, beta: FloatArray, gamma: FloatArray
) -> tuple[FloatArray, np.ndarray]:
    """Root of ``alpha s^2 + beta s + gamma`` nearest 0, and where one exists.

    The stable form ``s = -2 gamma / (beta + sign(beta) sqrt(disc))`` picks the root
    of smaller magnitude without cancellation.
    """
    disc = beta * beta - 4 * alpha * gamma
    real = disc >= 0
    denom = beta + np.where(beta < 0, -1.0, 1.0) * np.sqrt(np.where(real, disc, 0.0))
    ok = real & (denom != 0)
    s = np.zeros_like(beta)
    np.divide(-2 * gamma, denom, out=s, where=ok)
    return s, ok & np.isfinite(s)


@register
class ConicFit(Scheme):
    """EXPERIMENTAL conic fit, the G2 experiment of [CJ] (SCHEMES.md 3.2); 2D.

    The new point of each inner span is where the conic fitted to the span's four
    points and normals meets its perpendicular bisector, guarded by and falling back
    to the circle-fit point; interpolating, circle-preserving, conic-preserving given
    exact normals. Measured on generic input (closed blob and noisy ellipse, 5 steps,
    second differences of discrete curvature): median max 4.39 / 12.7 against
    circle-fit's 1.62 / 4.88, i.e. about 2.5-3x rougher. See the module docstring for the design,
    the guards and the numbers.

    Options: ``sagitta_fraction`` (default 0.25), the largest departure of the conic
    point from the circle-fit point, as a fraction of the circle-fit sagitta, beyond
    which the circle-fit point is used (unless the window lies on a conic).
    """

    name = "conic-fit"
    description = (
        "EXPERIMENTAL: Chalmovianský-Jüttler conic fit to 4 points and normals (2D); "
        "reproduces circles and, with exact normals, ellipses, but measured 2.5-3x "
        "rougher curvature than circle-fit on generic input (blob: max 2nd difference "
        "of curvature 4.4 vs 1.6)"
    )
    interpolating = True
    circle_preserving = True
    experimental = True
    dimensions = (2,)
    end_conditions = CIRCLE_FIT_ENDS
    default_end = EndKind.CONSTANT_CURVATURE
    uses_normals = True
    options = (
        Option(
            "sagitta_fraction",
            0.25,
            "farther than this fraction of the circle-fit sagitta from the circle-fit "
            "point, the conic point is replaced by it",
        ),
    )

    def step(self, batch: Batch, ends: Ends) -> Batch:
        normals = point_normals(batch, ends)
        topo = batch.topology
        p = batch.points
        b, c = topo.span_b, topo.span_c
        q, nq = fit_points(p[b], p[c], normals[b], normals[c])
        a, d = topo.prev[b], topo.nxt[c]
        # Spans with four distinct window points (open end spans and closed triangles
        # keep the circle-fit point).
        inner = (a >= 0) & (d >= 0) & (a != c) & (d != b)
        sel = np.flatnonzero(inner)
        if len(sel):
            window = np.stack((a[sel], b[sel], c[sel], d[sel]), axis=1)
            q[sel], nq[sel] = self._conic_points(p, normals, window, q[sel], nq[sel])
        points, offsets = topo.interleave(p, q)
        out_normals, _ = topo.interleave(normals, nq)
        return Batch(points, offsets, batch.closed, out_normals)

    def _conic_points(
        self,
        p: FloatArray,
        normals: FloatArray,
        window: np.ndarray,
        q_circle: FloatArray,
        nq_circle: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """Conic points and normals of the spans with windows ``(S, 4)`` (A, B, C, D)."""
        pts = p[window]  # (S, 4, 2): A, B, C, D
        nrm = normals[window]
        centre = pts.mean(axis=1)
        scale = np.hypot(*(pts - centre[:, None]).transpose(2, 0, 1)).max(axis=1)
        # scale > 0 unless the window's points coincide (possible only after the
        # gate, e.g. when refine's pre-scaling flushes a tiny polyline to zero).
        spread = scale > 0
        u = np.zeros_like(pts)
        np.divide(pts - centre[:, None], scale[:, None, None], out=u, where=spread[:, None, None])
        coef, sv = fit_conics(u, nrm)
        # sv[-2] / sv[0]: how well the window determines one conic; sv[-1] / sv[-2]: how
        # far the data is from every conic.
        gap = np.zeros(len(sv))
        np.divide(sv[:, -2], sv[:, 0], out=gap, where=sv[:, 0] > 0)
        ok = spread & (gap > UNDETERMINED)
        exact = sv[:, -1] <= CONSISTENT * sv[:, -2]
        # The span's perpendicular bisector m + s y in local coordinates.
        ub, uc = u[:, 1], u[:, 2]
        mid = 0.5 * (ub + uc)
        y, chord = unit2(_perp(uc - ub))
        qa, qb, qc, qd, qe, qg = (coef[:, i] for i in range(6))
        alpha = qa * y[:, 0] ** 2 + qb * y[:, 0] * y[:, 1] + qc * y[:, 1] ** 2
        grad_mid = conic_gradient(coef, mid)
        beta = _dot(grad_mid, y)
        gamma = (
            qa * mid[:, 0] ** 2
            + qb * mid[:, 0] * mid[:, 1]
            + qc * mid[:, 1] ** 2
            + qd * mid[:, 0]
            + qe * mid[:, 1]
            + qg
        )
        s, root = _nearest_root(alpha, beta, gamma)
        ok &= root & (np.abs(s) <= chord)
        # The circle-fit point on the same bisector, and the band allowed around it.
        s_circle = np.zeros_like(scale)
        np.divide(
            _dot(q_circle - (centre + scale[:, None] * mid), y), scale, out=s_circle, where=spread
        )
        band = float(self.values["sagitta_fraction"]) * np.abs(s_circle)
        depart = np.abs(s - s_circle)
        ok &= exact | (depart <= band)
        # Windows on one circle: the circle-fit point is the conic's, minus the rounding
        # the SVD adds when the window is nearly straight.
        ok &= ~_on_circle(u, nrm)
        s = np.where(ok, s, s_circle)
        q = np.where(ok[:, None], centre + scale[:, None] * (mid + s[:, None] * y), q_circle)
        g, glen = unit2(conic_gradient(coef, mid + s[:, None] * y))
        g = np.where((_dot(g, nq_circle) < 0)[:, None], -g, g)
        nq = np.where((ok & (glen > 0))[:, None], g, nq_circle)
        return q, nq


def _on_circle(u: FloatArray, n: FloatArray) -> np.ndarray:
    """Windows ``A, B, C, D`` (local coordinates, normals) that lie on one circle.

    The circle (or line) through ``B`` and ``C`` with normal ``n_B`` at ``B`` is
    ``g(X) = k |X - B|^2 - 2 n_B . (X - B) = 0`` with ``k = 2 n_B . (C - B) / |C - B|^2``
    (its curvature, finite even when straight); ``|grad g| = 2`` on it. A window is on
    it when ``g(A), g(D)`` and the cross products of ``grad g`` with ``n_A, n_C, n_D``
    are all within ``ON_CIRCLE``.
    """
    ub, nb = u[:, 1], n[:, 1]
    along, length = unit2(u[:, 2] - ub)
    # |C - B| is at most 2 in window units; a chord below TINY_CHORD of the window
    # (whose circle could overflow) is never taken for a circle.
    usable = length > TINY_CHORD
    k = np.zeros_like(length)
    np.divide(2 * _dot(nb, along), length, out=k, where=usable)
    rel = u - ub[:, None]
    g = k[:, None] * _dot(rel, rel) - 2 * _dot(nb[:, None], rel)
    grad = 2 * k[:, None, None] * rel - 2 * nb[:, None]
    cross = grad[..., 0] * n[..., 1] - grad[..., 1] * n[..., 0]
    near = (np.abs(g) <= ON_CIRCLE).all(axis=1) & (np.abs(cross) <= 2 * ON_CIRCLE).all(axis=1)
    return usable & near
