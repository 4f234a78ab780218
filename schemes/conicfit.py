"""EXPERIMENTAL: the conic-fit variant of the circle fit [CJ, section VI], 2D.

P. Chalmovianský, B. Jüttler, *A circle-preserving subdivision scheme based on local
algebraic fits* (2004/5), section VI, reports without detail a variant that fits a
general conic to four consecutive points with normals, for smoother curvature. This
module is one design of it, after docs/mathematics.md section 3.2. It reproduces circles (any
normals orientation, estimated normals) and, given exact normals, ellipses and other
conics; on generic input it is measurably WORSE than ``circle-fit`` (below).

Design choices
--------------
- Fit: for the span ``B -> C`` with neighbours ``A, D``, the homogeneous algebraic
  fit: rows ``f(p) = 0`` and ``grad f(p) x n = 0`` for the four points (gradient
  parallel to the normal, either sign, so normal orientation does not matter), in
  coordinates centred on the four points and scaled to unit size; the coefficients
  are the right singular vector of the smallest singular value. Computed by
  :func:`fast_fits` (Householder QR, then inverse iteration on a block of two
  vectors, whole-array over the spans) and, for the few windows where that cannot
  vouch for its result, by the general SVD (:func:`fit_conics`, the only method
  until issue 13; ``tests/reference.py`` keeps it whole).
- Vouching: a fast result stands where its last two iterates agree (point within
  ``AGREE`` of the coordinates' size, normal within ``AGREE_NORMAL``; or, without a
  root on the bisector, the same conic on a well-posed window), every guard decision
  is clear of its threshold (``MARGIN``), and pushing the vector by the rounding any
  method incurs (``NOISE`` eps s1 / (s5 - s6), towards the next singular vector)
  moves the point by under ``SHAKE`` of the coordinates. The spectral guards use
  bounds (``s1`` lies between the Frobenius norm of ``R`` over ``sqrt 6`` and that
  norm). Measured against the SVD (``test_fast_path_matches_svd``): points within
  1e-12 of the coordinates, normals within 1e-12, except on nearly straight or
  clustered windows, where the SVD itself is only reproducible to about 3e-9
  (points) and 8e-7 (normals) -- reordering a window's rows, the same problem,
  moves it that much -- and the fast path stays within that noise.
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
of the discrete signed curvature (docs/mathematics.md 5) at every output point, their max and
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
circle-fit's (as docs/mathematics.md 3.2 predicted). Where it wins is on conics with exact
normals: a 4:1 ellipse from 16 random points, 6 steps, stays on the ellipse to 1e-15
(implicit value), against 5.7e-2 for circle-fit. Speed (``make bench``, the
``conic-fit`` rows, in turns on a loaded 2-core machine, several runs): one step from
500k to 1M points 2.1-2.9 times faster than with the SVD alone (which took 59-115
times circle-four-point's time), still 27-40 times circle-four-point's; 10,000 noisy
strokes of 16 points 1.9-2.9 times faster. The SVD still serves about 4% of those
windows. Tried and dropped: the eigenvector of the 6x6 ``A^T A`` (squares the
condition number: points off by up to 1.7e-7 on fine windows, whose s5 / s1 is near
1e-10); three iterations (the SVD then served 85-99% of noisy windows); a start block
from ``R``'s smallest pivots (saves half a step, costs as much). There is no closed
form for this 6-unknown eigenproblem, and whole-array numpy spends some 3,000
element operations per window on QR and iteration, so the 10x of issue 13 needs
compiled code or a smaller fit.
"""

from __future__ import annotations

from typing import NamedTuple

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
EPS = float(np.finfo(np.float64).eps)
#: Inverse-iteration steps of :func:`fast_fits`, and the windows per chunk (the
#: chunk's rows, 6 x 8 x CHUNK doubles, stay in a core's cache).
ITERATIONS = 6
CHUNK = 4096
#: Fast results stand where every guard decision is farther than MARGIN (relative, or in
#: window units) from its threshold and the last two iterates give points within AGREE
#: times the coordinates' size and normals within AGREE_NORMAL (without a root: the
#: same conic to AGREE_NORMAL, on windows with s5 above POSED times s1); and where a
#: push of NOISE eps s1 / (s5 - s6) moves the point by under SHAKE times the
#: coordinates' size. Elsewhere the SVD runs.
MARGIN = 1e-9
AGREE = 1e-14
AGREE_NORMAL = 1e-12
POSED = 1e-4
NOISE = 16.0
SHAKE = 1e-13
SQRT6 = np.sqrt(6.0)
#: The start block of :func:`fast_fits`, fixed (deterministic) and with no simple
#: relation to any conic's coefficients.
START = np.array([[0.4, 0.3, 0.5, 0.2, 0.6, 0.3], [0.5, -0.2, -0.4, 0.6, -0.1, 0.3]]).T


def _perp(v: FloatArray) -> FloatArray:
    return np.stack((-v[..., 1], v[..., 0]), axis=-1)


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def fit_conics(points: FloatArray, normals: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Homogeneous algebraic conic fits to windows of points with normals, by SVD.

    Rows ``f(p_i) = 0`` and ``grad f(p_i) x n_i = 0`` (gradient parallel to the normal,
    either sign), ``f = a x^2 + b xy + c y^2 + d x + e y + g``; the coefficients are
    the right singular vector of the smallest singular value [CJ, section VI; docs/mathematics.md
    3.2]. Exact for any conic through the points with those normals; on other data the
    least-squares choice is similarity invariant (the ``xy`` column is weighted by
    ``sqrt 2``). The scheme solves most windows with :func:`fast_fits` and falls back
    to this general (and 20-40 times slower) SVD where that cannot vouch for its result.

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
    rows = design_matrix(points[..., 0].T, points[..., 1].T, normals[..., 0].T, normals[..., 1].T)
    rows = rows.transpose(2, 1, 0)
    _, sv, vh = np.linalg.svd(rows, full_matrices=False)
    coef = vh[:, -1, :].copy()
    coef[:, 1] *= ROOT2
    return coef, sv


def design_matrix(x: FloatArray, y: FloatArray, nx: FloatArray, ny: FloatArray) -> FloatArray:
    """The fit's rows, column-major per window: ``(6, 2k, S)`` for ``(k, S)`` windows.

    Columns ``(a, b / sqrt 2, c, d, e, g)``: solving for ``b / sqrt 2`` makes the
    coefficient norm rotation invariant (that of the quadratic form's matrix plus the
    linear part's), so the fit is too. Rows: ``f(p_i)``, then ``grad f(p_i) x n_i``
    (``grad f = (2ax + by + d, bx + 2cy + e)``), per coefficient.
    """
    k, count = x.shape
    rows = np.empty((6, 2 * k, count))
    f, g = rows[:, :k], rows[:, k:]
    np.multiply(x, x, out=f[0])
    np.multiply(x, y, out=f[1])
    f[1] *= ROOT2
    np.multiply(y, y, out=f[2])
    f[3], f[4], f[5] = x, y, 1.0
    np.multiply(x, ny, out=g[0])
    g[0] *= 2.0
    np.multiply(y, ny, out=g[1])
    g[1] -= x * nx
    g[1] *= ROOT2
    np.multiply(y, nx, out=g[2])
    g[2] *= -2.0
    g[3], g[4], g[5] = ny, -nx, 0.0
    return rows


class FastFits(NamedTuple):
    """:func:`fast_fits` of ``S`` windows: its last two iterates and their spectrum.

    ``coef`` and ``coef_prev`` (S, 6) are unit coefficient vectors ``(a, b, c, d, e,
    g)`` after the last and the last-but-one iteration; ``s5`` and ``s6`` (S,) estimate
    the two smallest singular values, ``top`` (S,) bounds the largest from above
    (Frobenius norm, at most ``sqrt 6`` times it); ``finite`` says the iteration stayed
    finite. Whether the result may stand for the SVD's is decided by the caller, on the
    points it gives.
    """

    coef: FloatArray
    coef_prev: FloatArray
    coef_next: FloatArray
    s5: FloatArray
    s6: FloatArray
    top: FloatArray
    finite: np.ndarray

    def spread_to(self, where: np.ndarray) -> FastFits:
        """These fits at ``where`` (S,) bool, stand-ins (the conic ``1 = 0``) elsewhere."""
        out = []
        for field in self:
            full = np.zeros((len(where), *field.shape[1:]), dtype=field.dtype)
            full[where] = field
            out.append(full)
        coef, coef_prev, coef_next, s5, s6, top, finite = out
        for c in (coef, coef_prev, coef_next):
            c[~where, 5] = 1.0
        top[~where] = s5[~where] = 1.0  # clear of both spectral thresholds
        return FastFits(coef, coef_prev, coef_next, s5, s6, top, finite)


def fast_fits(x: FloatArray, y: FloatArray, nx: FloatArray, ny: FloatArray) -> FastFits:
    """:func:`fit_conics` without a general SVD: QR, then block inverse iteration.

    Householder QR of the fit's ``8 x 6`` rows (whole-array over the windows, in
    cache-sized chunks) gives a triangular ``R`` with the same singular vectors,
    without squaring the condition number as ``A^T A`` would; ``ITERATIONS`` steps of
    inverse iteration on a block of two vectors (``R^T R X = Z``, two triangular
    solves) then converge on the two smallest right singular vectors at the rate
    ``(s5 / s4)^2`` per step, and a 2x2 one-sided Jacobi rotation of ``R Z`` (Ritz
    values) separates them [Golub & Van Loan, Matrix Computations, 8.2.4 and 8.6.3].
    Fast on smooth data at fine levels, where the two smallest singular values lie far
    below the others; where they do not (noisy or coarse windows), the iterates still
    move, and the caller falls back to :func:`fit_conics`.

    Parameters
    ----------
    x, y, nx, ny : (4, S) float
        The windows' points and normals, by component, as for :func:`fit_conics`.
    """
    count = x.shape[1]
    coef, coef_prev, coef_next = np.empty((3, count, 6))
    s5, s6, top = np.empty((3, count))
    with np.errstate(all="ignore"):  # a window that overflows falls back (finite below)
        _fast_chunks((x, y, nx, ny), coef, coef_prev, coef_next, s5, s6, top)
    coef[:, 1] *= ROOT2
    coef_prev[:, 1] *= ROOT2
    coef_next[:, 1] *= ROOT2
    finite = np.isfinite(coef).all(axis=1) & np.isfinite(coef_prev).all(axis=1)
    finite &= np.isfinite(coef_next).all(axis=1)
    finite &= np.isfinite(s5) & np.isfinite(s6)
    # Harmless stand-ins where not finite, so that evaluating them warns of nothing.
    coef[~finite] = coef_prev[~finite] = coef_next[~finite] = (0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    s5[~finite] = s6[~finite] = 0.0
    return FastFits(coef, coef_prev, coef_next, s5, s6, top, finite)


def _fast_chunks(
    window: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    coef: FloatArray,
    coef_prev: FloatArray,
    coef_next: FloatArray,
    s5: FloatArray,
    s6: FloatArray,
    top: FloatArray,
) -> None:
    count = window[0].shape[1]
    for lo in range(0, count, CHUNK):
        hi = min(lo + CHUNK, count)
        rows = design_matrix(*(w[:, lo:hi] for w in window))
        r = _householder_r(rows)
        top[lo:hi] = np.sqrt(np.einsum("ijs,ijs->s", r, r))
        diag = np.diagonal(r).T.copy()
        # A singular R (e.g. collinear points) gets its zero pivots nudged to eps times
        # its size: inverse iteration only needs the direction, and such windows are
        # undetermined anyway.
        tiny = EPS * top[lo:hi]
        np.copyto(diag, np.where(diag < 0, -tiny, tiny), where=np.abs(diag) < tiny)
        block = np.repeat(START[:, :, None], hi - lo, axis=2)
        for step in range(ITERATIONS):
            block = _orthonormal_pair(_solve_r(r, diag, _solve_rt(r, diag, block)))
            if step == ITERATIONS - 2:
                coef_prev[lo:hi] = _ritz(r, block)[0].T
        v, w, s6[lo:hi], s5[lo:hi] = _ritz(r, block)
        coef[lo:hi], coef_next[lo:hi] = v.T, w.T


def _householder_r(rows: FloatArray) -> FloatArray:
    """Upper triangular ``R`` (6, 6, S) of ``rows`` (6, m, S) = Q R; overwrites ``rows``."""
    k, _, count = rows.shape
    r = np.zeros((k, k, count))
    for j in range(k):
        x = rows[j, j:]
        size = np.sqrt(np.einsum("is,is->s", x, x))
        alpha = np.where(x[0] < 0, size, -size)
        r[j, j] = alpha
        if j == k - 1:
            break
        v = x.copy()
        v[0] -= alpha
        # v . v = 2 |x| (|x| + |x_0|); zero for a zero column (no reflection).
        vv = 2 * size * (size + np.abs(x[0]))
        scaled = np.zeros(count)
        np.divide(2.0, vv, out=scaled, where=vv > 0)
        scaled = scaled * v
        for c in range(j + 1, k):
            column = rows[c, j:]
            column -= np.einsum("is,is->s", v, column) * scaled
            r[j, c] = column[0]
    return r


def _solve_rt(r: FloatArray, diag: FloatArray, z: FloatArray) -> FloatArray:
    """``Y`` with ``R^T Y = Z`` for blocks ``Z`` (6, c, S) (forward substitution)."""
    y = np.empty_like(z)
    y[0] = z[0] / diag[0]
    for i in range(1, len(diag)):
        y[i] = (z[i] - np.einsum("js,jcs->cs", r[:i, i], y[:i])) / diag[i]
    return y


def _solve_r(r: FloatArray, diag: FloatArray, y: FloatArray) -> FloatArray:
    """``X`` with ``R X = Y`` (back substitution)."""
    n = len(diag)
    x = np.empty_like(y)
    x[n - 1] = y[n - 1] / diag[n - 1]
    for i in range(n - 2, -1, -1):
        x[i] = (y[i] - np.einsum("js,jcs->cs", r[i, i + 1 :], x[i + 1 :])) / diag[i]
    return x


def _orthonormal_pair(block: FloatArray) -> FloatArray:
    """Orthonormal columns spanning those of ``block`` (6, 2, S): Gram-Schmidt twice."""
    first, second = block[:, 0], block[:, 1]
    first = first / np.sqrt(np.einsum("is,is->s", first, first))
    for _ in range(2):
        second = second - np.einsum("is,is->s", first, second) * first
    second = second / np.sqrt(np.einsum("is,is->s", second, second))
    return np.stack((first, second), axis=1)


def _ritz(
    r: FloatArray, block: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Right singular vectors of ``R`` in ``Z``'s span (smaller first), their values.

    One one-sided Jacobi rotation orthogonalises the two columns of ``R Z`` exactly
    (Hestenes); their norms are the singular values of ``R`` restricted to the span.
    """
    rz = np.empty_like(block)
    for i in range(len(r)):  # R is upper triangular
        rz[i] = np.einsum("js,jcs->cs", r[i, i:], block[i:])
    b1, b2 = rz[:, 0], rz[:, 1]
    n11 = np.einsum("is,is->s", b1, b1)
    n22 = np.einsum("is,is->s", b2, b2)
    n12 = np.einsum("is,is->s", b1, b2)
    zeta = np.full_like(n12, np.inf)
    np.divide(n22 - n11, 2 * n12, out=zeta, where=n12 != 0)
    t = np.sign(zeta) / (np.abs(zeta) + np.hypot(1.0, zeta))
    t[np.isinf(zeta)] = 0.0
    c = 1 / np.sqrt(1 + t * t)
    s = c * t
    z1 = c * block[:, 0] - s * block[:, 1]
    z2 = s * block[:, 0] + c * block[:, 1]
    c1, c2 = c * b1 - s * b2, s * b1 + c * b2
    m1 = np.sqrt(np.einsum("is,is->s", c1, c1))
    m2 = np.sqrt(np.einsum("is,is->s", c2, c2))
    small = m1 <= m2
    pick = small[None]
    return (
        np.where(pick, z1, z2),
        np.where(pick, z2, z1),
        np.where(small, m1, m2),
        np.where(small, m2, m1),
    )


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
    """EXPERIMENTAL conic fit, the G2 experiment of [CJ] (docs/mathematics.md 3.2); 2D.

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
        win = _Window.build(p, normals, window, q_circle, nq_circle)
        band = float(self.values["sagitta_fraction"]) * np.abs(win.s_circle)
        # Windows on a circle or of coinciding points take the circle-fit point whatever
        # the conic: they need no fit (worth skipping when they are many).
        need = ~win.on_circle & win.spread
        if np.count_nonzero(need) > 0.75 * len(need):
            fast = fast_fits(win.x, win.y, win.nx, win.ny)
        else:
            fast = fast_fits(*(w[:, need] for w in win[:4])).spread_to(need)
        # The guards' spectral tests, from bounds: s5 / s1 lies between s5 / top and
        # sqrt 6 times that. Near a threshold the SVD decides.
        determined = fast.s5 > UNDETERMINED * fast.top
        sure = determined | (fast.s5 * SQRT6 < UNDETERMINED * fast.top * (1 - MARGIN))
        exact = fast.s6 <= CONSISTENT * fast.s5
        sure &= np.abs(fast.s6 - CONSISTENT * fast.s5) > MARGIN * CONSISTENT * fast.s5
        last = _place(fast.coef.T, win, determined, exact, band)
        prev = _place(fast.coef_prev.T, win, determined, exact, band)
        # Where the fit cannot matter (window on a circle, coinciding points, no conic
        # determined), the decision stands; elsewhere both iterates must agree on every
        # guard and give the same point and gradient, or (no root) the same conic.
        reach = np.maximum(np.maximum(np.abs(win.cx), np.abs(win.cy)), win.scale)
        agree = fast.finite & last.sure & prev.sure & (last.ok == prev.ok)
        agree &= last.root == prev.root
        same = win.scale * np.abs(last.s - prev.s) <= AGREE * reach
        same &= np.abs(last.gx - prev.gx) <= AGREE_NORMAL
        same &= np.abs(last.gy - prev.gy) <= AGREE_NORMAL
        turn = np.where((fast.coef * fast.coef_prev).sum(axis=1) < 0, -1.0, 1.0)
        steady = np.abs(fast.coef - turn[:, None] * fast.coef_prev).max(axis=1) <= AGREE_NORMAL
        # (the conic itself is then fixed to about eps s1 / s5 only: so only when that is
        # far below the margins)
        steady &= fast.s5 > POSED * fast.top
        agree &= np.where(last.root, same, steady)
        # Rounding moves any fit's vector by about eps s1 / (s5 - s6) towards the next
        # singular vector: the SVD's too. The fast point stands only where a push that
        # size moves it by less than SHAKE times the coordinates' size.
        push = np.full_like(fast.s5, np.inf)
        np.divide(NOISE * EPS * fast.top, fast.s5 - fast.s6, out=push, where=fast.s5 > fast.s6)
        push = np.minimum(push, 1.0)
        shaken = _place(
            (fast.coef + push[:, None] * fast.coef_next).T, win, determined, exact, band
        )
        agree &= (shaken.ok == last.ok) & (shaken.root == last.root)
        agree &= ~last.root | (win.scale * np.abs(shaken.s - last.s) <= SHAKE * reach)
        sure &= agree | win.on_circle | ~win.spread | ~determined
        rest = np.flatnonzero(~sure)
        if len(rest):
            sub = win.take(rest)
            coef, sv = fit_conics(
                np.stack((sub.x.T, sub.y.T), axis=-1), np.stack((sub.nx.T, sub.ny.T), axis=-1)
            )
            # sv[-2] / sv[0]: how well the window determines one conic; sv[-1] / sv[-2]:
            # how far the data is from every conic.
            gap = np.zeros(len(sv))
            np.divide(sv[:, -2], sv[:, 0], out=gap, where=sv[:, 0] > 0)
            exact_svd = sv[:, -1] <= CONSISTENT * sv[:, -2]
            last.put(rest, _place(coef.T, sub, gap > UNDETERMINED, exact_svd, band[rest]))
        ok = last.ok
        q = np.where(
            ok[:, None],
            np.stack((win.cx + win.scale * last.atx, win.cy + win.scale * last.aty), axis=-1),
            q_circle,
        )
        nq = np.where(ok[:, None], np.stack((last.nqx, last.nqy), axis=-1), nq_circle)
        return q, nq


class _Window(NamedTuple):
    """The local frame of each span's window and the span's perpendicular bisector.

    Component arrays: ``x, y`` (4, S) the window's points A, B, C, D centred on
    ``(cx, cy)`` and divided by ``scale`` (their largest distance from the centre;
    zero where the points coincide, then ``spread`` is False); ``nx, ny`` (4, S)
    their normals; the bisector is ``(mx, my) + s (ux, uy)`` (unit direction,
    ``chord`` the span's length, local units); ``s_circle`` is where the circle-fit
    point lies on it, ``(ncx, ncy)`` the circle-fit normal; ``on_circle`` flags
    windows on one circle (:func:`_on_circle`).
    """

    x: FloatArray
    y: FloatArray
    nx: FloatArray
    ny: FloatArray
    cx: FloatArray
    cy: FloatArray
    scale: FloatArray
    spread: np.ndarray
    mx: FloatArray
    my: FloatArray
    ux: FloatArray
    uy: FloatArray
    chord: FloatArray
    s_circle: FloatArray
    ncx: FloatArray
    ncy: FloatArray
    on_circle: np.ndarray

    @classmethod
    def build(
        cls,
        p: FloatArray,
        normals: FloatArray,
        window: np.ndarray,
        q_circle: FloatArray,
        nq_circle: FloatArray,
    ) -> _Window:
        index = window.T
        x, y = p[:, 0][index], p[:, 1][index]  # (4, S): A, B, C, D
        nx, ny = normals[:, 0][index], normals[:, 1][index]
        # The mean as numpy's sums it along a short axis: in order, then divided.
        cx = (((x[0] + x[1]) + x[2]) + x[3]) / 4
        cy = (((y[0] + y[1]) + y[2]) + y[3]) / 4
        x -= cx
        y -= cy
        scale = np.hypot(x, y).max(axis=0)
        # scale > 0 unless the window's points coincide (possible only after the
        # gate, e.g. when refine's pre-scaling flushes a tiny polyline to zero).
        spread = scale > 0
        divisor = np.where(spread, scale, 1.0)
        np.divide(x, divisor, out=x)
        np.divide(y, divisor, out=y)
        x[:, ~spread] = 0.0
        y[:, ~spread] = 0.0
        mx, my = 0.5 * (x[1] + x[2]), 0.5 * (y[1] + y[2])
        perp, chord = unit2(np.stack((y[1] - y[2], x[2] - x[1]), axis=-1))
        ux, uy = perp[:, 0], perp[:, 1]
        s_circle = np.zeros_like(scale)
        np.divide(
            (q_circle[:, 0] - (cx + scale * mx)) * ux + (q_circle[:, 1] - (cy + scale * my)) * uy,
            scale,
            out=s_circle,
            where=spread,
        )
        on_circle = _on_circle(x, y, nx, ny)
        ncx, ncy = nq_circle[:, 0], nq_circle[:, 1]
        return cls(
            x, y, nx, ny, cx, cy, scale, spread, mx, my, ux, uy, chord, s_circle, ncx, ncy,
            on_circle,
        )  # fmt: skip

    def take(self, index: np.ndarray) -> _Window:
        """The windows ``index`` (the last axis of every array)."""
        return _Window(*(field[..., index] for field in self))


class _Placed(NamedTuple):
    """Where a conic meets the bisector: ``ok`` (the guards pass), ``root`` (it meets
    it), the root ``s``, the point ``(atx, aty)`` on the bisector (local; the circle-fit
    one where not ``ok``), the unit gradient ``(gx, gy)`` at the root (turned to the
    circle-fit normal's side), the new normal ``(nqx, nqy)`` (that gradient; the
    circle-fit normal where not ``ok`` or the gradient vanishes), and ``sure``: every
    guard decision is clear of its threshold."""

    ok: np.ndarray
    root: np.ndarray
    s: FloatArray
    atx: FloatArray
    aty: FloatArray
    gx: FloatArray
    gy: FloatArray
    nqx: FloatArray
    nqy: FloatArray
    sure: np.ndarray

    def put(self, index: np.ndarray, other: _Placed) -> None:
        for mine, theirs in zip(self, other, strict=True):
            mine[index] = theirs


def _place(
    coef: FloatArray, win: _Window, determined: np.ndarray, exact: np.ndarray, band: FloatArray
) -> _Placed:
    """The conic point of each window on its bisector, and the guards [docs/mathematics.md 3.2].

    ``coef`` (6, S): the conics' ``(a, b, c, d, e, g)``.
    """
    mx, my, ux, uy = win.mx, win.my, win.ux, win.uy
    qa, qb, qc, qd, qe, qg = coef
    alpha = qa * ux**2 + qb * ux * uy + qc * uy**2
    beta = (2 * qa * mx + qb * my + qd) * ux + (qb * mx + 2 * qc * my + qe) * uy
    gamma = qa * mx**2 + qb * mx * my + qc * my**2 + qd * mx + qe * my + qg
    s, root = _nearest_root(alpha, beta, gamma)
    within = np.abs(s) <= win.chord
    depart = np.abs(s - win.s_circle)
    ok = win.spread & determined & root & within & (exact | (depart <= band))
    # Windows on one circle: the circle-fit point is the conic's, minus the rounding
    # the SVD adds when the window is nearly straight.
    ok &= ~win.on_circle
    s_root = np.where(root, s, 0.0)
    rx, ry = mx + s_root * ux, my + s_root * uy
    grad, glen = unit2(np.stack((2 * qa * rx + qb * ry + qd, qb * rx + 2 * qc * ry + qe), axis=-1))
    flip = np.where(grad[:, 0] * win.ncx + grad[:, 1] * win.ncy < 0, -1.0, 1.0)
    gx, gy = flip * grad[:, 0], flip * grad[:, 1]
    s_used = np.where(ok, s, win.s_circle)
    ok_g = ok & (glen > 0)
    nqx, nqy = np.where(ok_g, gx, win.ncx), np.where(ok_g, gy, win.ncy)
    disc = beta * beta - 4 * alpha * gamma
    sure = np.abs(disc) > MARGIN * (beta * beta + np.abs(4 * alpha * gamma))
    sure &= np.abs(np.abs(s) - win.chord) > MARGIN
    sure &= exact | (np.abs(depart - band) > MARGIN)
    sure &= ok_g == ok
    return _Placed(ok, root, s, mx + s_used * ux, my + s_used * uy, gx, gy, nqx, nqy, sure)


def _on_circle(x: FloatArray, y: FloatArray, nx: FloatArray, ny: FloatArray) -> np.ndarray:
    """Windows ``A, B, C, D`` (local coordinates, normals; (4, S)) on one circle.

    The circle (or line) through ``B`` and ``C`` with normal ``n_B`` at ``B`` is
    ``g(X) = k |X - B|^2 - 2 n_B . (X - B) = 0`` with ``k = 2 n_B . (C - B) / |C - B|^2``
    (its curvature, finite even when straight); ``|grad g| = 2`` on it. A window is on
    it when ``g(A), g(D)`` and the cross products of ``grad g`` with ``n_A, n_C, n_D``
    are all within ``ON_CIRCLE``.
    """
    along, length = unit2(np.stack((x[2] - x[1], y[2] - y[1]), axis=-1))
    # |C - B| is at most 2 in window units; a chord below TINY_CHORD of the window
    # (whose circle could overflow) is never taken for a circle.
    usable = length > TINY_CHORD
    k = np.zeros_like(length)
    np.divide(2 * (nx[1] * along[:, 0] + ny[1] * along[:, 1]), length, out=k, where=usable)
    rx, ry = x - x[1], y - y[1]
    g = k * (rx * rx + ry * ry) - 2 * (nx[1] * rx + ny[1] * ry)
    cross = (2 * k * rx - 2 * nx[1]) * ny - (2 * k * ry - 2 * ny[1]) * nx
    near = (np.abs(g) <= ON_CIRCLE).all(axis=0) & (np.abs(cross) <= 2 * ON_CIRCLE).all(axis=0)
    return usable & near
