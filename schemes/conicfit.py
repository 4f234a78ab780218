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
  :func:`reduced_fits` (issue 13): in the frame of the chord the columns of ``1, x,
  x^2`` are well conditioned and are eliminated exactly, leaving a 3x3 generalised
  eigenproblem solved in closed form (and, where the smallest singular value matters,
  two steps of inverse iteration), whole-array over the spans in cache-sized blocks.
  Where that cannot vouch for its result, by QR and block inverse iteration
  (:func:`fast_fits`), and where that cannot either, by the general SVD
  (:func:`fit_conics`, the only method until issue 13; ``tests/reference.py`` keeps
  it whole).
- Vouching: a result stands where every guard decision is clear of its threshold
  (the spectral guards by bounds: ``s1`` lies between the Frobenius norm of the rows
  over ``sqrt 6`` and that norm; :func:`reduced_fits` brackets ``s5`` and ``s6``),
  and pushing the vector by the rounding it may carry (``NOISE`` eps s1 / (s5 - s6),
  what any method incurs, towards the next singular vector, plus the closed form's
  own) changes no decision, moves the point by under ``SHAKE`` of the coordinates
  and the normal by under ``AGREE_NORMAL`` (or the closed form's own rounding is
  below the SVD's). The QR path's results stand where its last two iterates agree
  (point within ``AGREE``, normal within ``AGREE_NORMAL``) and the same push moves
  the point by under ``SHAKE``. Measured against the SVD
  (``test_fast_path_matches_svd``): points within 1e-12 of the coordinates, normals
  within 1e-12, except on nearly straight or clustered windows, where the SVD itself
  is only reproducible to about 3e-9 (points) and 3e-6 (normals) -- reordering a
  window's rows, the same problem, moves it that much -- and the fast paths stay
  within 4 times that noise (over the 130,000 first windows of the bench's fine
  curve: normals of 623 windows differ by over 1e-12, at most 1.4e-7, and 3 of them
  by more than 4 times that window's own reordering noise, at most 6.3 times; the
  QR path alone: 608, 6.6e-9, 6 and 9.0 times).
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
(implicit value), against 5.7e-2 for circle-fit. The
closed form serves 99% of a fine curve's windows (QR 0.8%, the SVD 0.2%) and 97% of
noisy ones (3.4%, 1.3%).
It costs about 900 element operations per window, which whole-array numpy runs at
about 1 microsecond, and the windows' set-up, the guards and the vouching as much
again (docs/performance.md, "Where the time goes"). Tried
and dropped: the eigenvector of the 6x6 ``A^T A`` (squares the condition number:
points off by up to 1.7e-7 on fine windows, whose s5 / s1 is near 1e-10);
``np.linalg.eigh`` of the stacked 3x3 (slower than the closed form); eliminating
``d, e, g`` instead (``e`` is the line's own coefficient, ill conditioned on nearly
straight windows).

Compiled kernel
---------------
Where the install could build it, ``circlesub.schemes._conicfit`` (schemes/_conicfit.c,
the CPython C API and buffer protocol only; optional in pyproject.toml) runs
:func:`_Window.build`, :func:`_reduced_points` and :func:`_put_points` as one loop per
window, and the estimated normals (:func:`circlesub.schemes.circlefit.tangent_normals`)
and the interleaving as one loop per point, each expression in numpy's order and
rounding (no FMA contraction): every
output is bit for bit the numpy path's (tests/test_conicfit_compiled.py). numpy
computes, between its two passes, the one step whose numpy functions are not the C
library's (``arccos``, ``cos`` and ``** 3`` of the trigonometric eigenvalue), and the
QR and SVD fallbacks. So that it can, the numpy path's short reductions are explicit
sums in a fixed order (``np.einsum`` sums a single window's in another).
``CIRCLESUB_NO_COMPILED=1`` forces the numpy path (:data:`COMPILED` None). Speed
(``BENCH_ONLY=conic tests/bench/bench.py``, docs/performance.md): one step from 500k
to 1M points 15.6-19.2 times faster than with the SVD alone, the numpy path 4-6
times; 10,000 noisy strokes of 16 points 11.9-13.5 times, the numpy path 4 times.
The rest of the compiled step is the end conditions' normals and the fallbacks. The
kernel also gives every span its circle-fit point (:func:`fit_points` is elementwise)
and decides which spans get a conic.
"""

from __future__ import annotations

import functools
import importlib
import os
from types import ModuleType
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
#: Windows per block of :meth:`ConicFit._conic_points` (and per chunk of
#: :func:`reduced_fits`; measured a little faster than 4096 or 16384).
BLOCK = 8192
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
#: :func:`reduced_fits`: its two inverse-iteration steps must give coefficients within
#: STEADY of each other.
STEADY = 1e-11
#: The start block of :func:`fast_fits`, fixed (deterministic) and with no simple
#: relation to any conic's coefficients.
START = np.array([[0.4, 0.3, 0.5, 0.2, 0.6, 0.3], [0.5, -0.2, -0.4, 0.6, -0.1, 0.3]]).T
#: Windows per call of the compiled kernel (its state table, ``NSTATE`` doubles a
#: window, stays in cache).
KERNEL_CHUNK = 2048
#: Set (to anything but ``0``), the numpy path runs even where the kernel is built.
NO_COMPILED = "CIRCLESUB_NO_COMPILED"


def _load_compiled() -> ModuleType | None:
    """The optional compiled kernel ``circlesub.schemes._conicfit`` (schemes/_conicfit.c),
    or None where it is not built or :data:`NO_COMPILED` forbids it."""
    if os.environ.get(NO_COMPILED, "") not in ("", "0"):
        return None
    try:
        return importlib.import_module("circlesub.schemes._conicfit")
    except ImportError:
        return None


#: The compiled kernel :meth:`ConicFit._conic_points` uses, None for the numpy path
#: (the same results, bit for bit).
COMPILED = _load_compiled()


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
    ``sqrt 2``). The scheme solves most windows with :func:`reduced_fits` (or
    :func:`fast_fits`) and falls back to this general (and 5-7 times slower) SVD where
    those cannot vouch for their result.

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


class ReducedFits(NamedTuple):
    """:func:`reduced_fits` of ``S`` windows.

    ``coef`` (S, 6) the unit coefficients ``(a, b, c, d, e, g)`` of the smallest
    singular vector, ``coef_next`` (S, 6) those of the next one (the direction rounding
    pushes it); ``s5_low, s5_high`` (S,) bracket the second smallest singular value,
    ``s6_low, s6_high`` the smallest; ``top`` (S,) the Frobenius norm of the rows (at
    most ``sqrt 6`` times the largest singular value); ``push`` (S,) how far rounding
    may have moved ``coef`` (towards ``coef_next``), this method's and any method's;
    ``good`` (S,) bool: finite, and the eigenvalue correction converged; ``late`` (S,)
    bool: solved at ``lambda = 0`` only although ``lambda`` may matter (``settle``
    False), so bracketed and pushed by that much more; ``as_svd`` (S,) bool: this
    method's own rounding is below the part of ``push`` any method incurs.
    """

    coef: FloatArray
    coef_next: FloatArray
    s5_low: FloatArray
    s5_high: FloatArray
    s6_low: FloatArray
    s6_high: FloatArray
    top: FloatArray
    push: FloatArray
    good: np.ndarray
    late: np.ndarray
    as_svd: np.ndarray


def reduced_fits(
    x: FloatArray,
    y: FloatArray,
    nx: FloatArray,
    ny: FloatArray,
    cs: FloatArray,
    sn: FloatArray,
    settle: bool = True,
    keep: list[_Closed] | None = None,
) -> ReducedFits:
    """:func:`fit_conics` without a general SVD: the linear columns eliminated exactly.

    In the frame of the span's chord (``(cs, sn)`` its direction), the columns of
    ``1, x, x^2`` are well conditioned; orthogonal Gram-Schmidt on them (``L = U T``)
    leaves, for the other three coefficients ``q = (b / sqrt 2, c, e)``, the
    generalised 3x3 problem ``B^T B q = lambda W(lambda) q`` with ``B`` the rest of
    their columns orthogonal to ``U``, ``K = T^-1 U^T Q``,
    ``W(lambda) = I + K^T (I - lambda T^-1 T^-T)^-1 K`` and the linear coefficients
    ``l = -(I - lambda T^-1 T^-T)^-1 K q`` (the stationarity conditions of the 6x6
    problem, eliminated in closed form; lambda is the smallest squared singular value).
    At ``lambda = 0`` it is solved in closed form (Cholesky of ``W``, the largest
    eigenvalue of the 3x3 by the trigonometric formula deflated by its adjugate, a
    Jacobi rotation of the remaining 2x2); where ``lambda`` matters, two steps of
    inverse iteration with ``W(lambda)`` and the Rayleigh quotient finish it
    [Golub & Van Loan, Matrix Computations, 8.2 and 8.7; docs/mathematics.md 3.2].
    Whole-array over the windows, in chunks of ``BLOCK``. Its rounding error, like
    the SVD's, is mostly along the next singular vector: ``push`` bounds it.

    Parameters
    ----------
    x, y, nx, ny : (4, S) float
        The windows' points and normals, by component, as for :func:`fit_conics`.
    cs, sn : (S,) float
        The unit direction of each window's chord ``B -> C``.
    keep : list, optional
        Where given, the closed forms' state is appended to it (for
        :func:`_resettled`).
    """
    count = x.shape[1]
    chunks = []
    with np.errstate(all="ignore"):  # windows that overflow fail ``good``
        for lo in range(0, count, BLOCK):
            part = slice(lo, min(lo + BLOCK, count))
            closed = _closed_form(
                x[:, part], y[:, part], nx[:, part], ny[:, part], cs[part], sn[part]
            )
            if keep is not None:
                keep.append(closed)
            chunks.append((part, _finish(closed, settle)))
    return _assemble(chunks, count)


def _resettled(kept: list[_Closed], index: np.ndarray) -> ReducedFits:
    """:func:`reduced_fits` with ``settle`` of the windows ``index`` of an earlier call
    without, from its closed forms' state ``kept`` (the same result, without redoing
    the closed form)."""
    closed = kept[0]
    if len(kept) > 1:
        closed = _Closed(*(np.concatenate(fields, axis=-1) for fields in zip(*kept, strict=True)))
    with np.errstate(all="ignore"):
        got = _finish(_Closed(*(field[..., index] for field in closed)), True)
        return _assemble([(slice(0, len(index)), got)], len(index))


def _assemble(chunks: list[tuple[slice, tuple[np.ndarray, ...]]], count: int) -> ReducedFits:
    """The :class:`ReducedFits` of ``count`` windows from :func:`_finish`'s chunks."""
    coef, coef_next = np.empty((2, 6, count))
    s5_low, s5_high, s6_low, s6_high, top, push = np.empty((6, count))
    good, late, as_svd = np.empty((3, count), dtype=bool)
    with np.errstate(all="ignore"):
        for part, got in chunks:
            coef[:, part], coef_next[:, part] = got[0], got[1]
            outs = (s5_low, s5_high, s6_low, s6_high, top, push, good, late, as_svd)
            for out, value in zip(outs, got[2:], strict=True):
                out[part] = value
        good &= np.isfinite(coef).all(axis=0) & np.isfinite(coef_next).all(axis=0)
        good &= np.isfinite(push) & np.isfinite(s5_low) & np.isfinite(s6_high)
    coef[:, ~good] = coef_next[:, ~good] = np.array([0.0, 0, 0, 0, 0, 1])[:, None]
    return ReducedFits(
        coef.T, coef_next.T, s5_low, s5_high, s6_low, s6_high, top, np.where(good, push, 0.0),
        good, late, as_svd & good,
    )  # fmt: skip


def _dot8(u: FloatArray, v: FloatArray) -> FloatArray:
    """Column sums of ``u * v`` (m, n), in row order: the order does not depend on ``n``
    (``np.einsum`` sums a single window's in another) and the compiled kernel repeats it."""
    total = u[0] * v[0]
    for i in range(1, len(u)):
        total += u[i] * v[i]
    return total


def _dot3(u: FloatArray, v: FloatArray) -> FloatArray:
    """``u . v`` over the first axis of (3, n) arrays, in order (as :func:`_dot8`)."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _matvec3(m: FloatArray, v: FloatArray) -> FloatArray:
    """``m v`` for (3, 3, n) matrices and (3, n) vectors, each row summed in order."""
    return np.array([m[i, 0] * v[0] + m[i, 1] * v[1] + m[i, 2] * v[2] for i in range(3)])


def _centre(v: FloatArray) -> FloatArray:
    """Take the mean of the ``f`` rows (0-3) from them, in place; their sum over 2.

    That is the Householder step for the column of ones, ``u_1 = (1, 1, 1, 1, 0, ...)/2``.
    """
    total = ((v[0] + v[1]) + v[2]) + v[3]
    v[:4] -= total / 4
    return total / 2


def _sym3(m: tuple[FloatArray, ...]) -> FloatArray:
    """A (3, 3, n) symmetric matrix from its entries ``00, 11, 22, 01, 02, 12``."""
    s00, s11, s22, s01, s02, s12 = m
    return np.array([[s00, s01, s02], [s01, s11, s12], [s02, s12, s22]])


def _adjugate3(m: FloatArray) -> FloatArray:
    """Adjugate of symmetric (3, 3, n) matrices (read from their upper triangle)."""
    m00, m11, m22, m01, m02, m12 = m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2]
    return _sym3(
        (
            m11 * m22 - m12 * m12,
            m00 * m22 - m02 * m02,
            m00 * m11 - m01 * m01,
            m02 * m12 - m01 * m22,
            m01 * m12 - m02 * m11,
            m01 * m02 - m00 * m12,
        )
    )


class _Closed(NamedTuple):
    """:func:`_closed_form`'s state of ``n`` windows, what :func:`_finish` needs: ``K``
    (3, 3, n), the vectors ``q6, q5`` (3, n) at ``lambda = 0``, ``T``'s entries ``t12,
    t13, t22, t23, t33`` (5, n), ``G``'s ``00, 11, 22, 01, 02, 12`` (6, n), ``H``'s
    diagonal (3, n), the eigenvalues ``mu6, mu5``, ``|K|^2``, the rows' squared
    Frobenius norm, the chord directions ``cs, sn``."""

    k: FloatArray
    q6: FloatArray
    q5: FloatArray
    t: FloatArray
    g: FloatArray
    h: FloatArray
    mu6: FloatArray
    mu5: FloatArray
    ksq: FloatArray
    top2: FloatArray
    cs: FloatArray
    sn: FloatArray


def _closed_form(
    x: FloatArray,
    y: FloatArray,
    nx: FloatArray,
    ny: FloatArray,
    cs: FloatArray,
    sn: FloatArray,
) -> _Closed:
    """:func:`reduced_fits`'s elimination and closed form at ``lambda = 0``."""
    n = x.shape[1]
    # Columns (8 rows: f, then grad f x n): linear d (x), a (x^2); the rest b, c, e.
    d, a, tmp = np.empty((3, 8, n))
    xr, nyr = d[:4], d[4:]  # the chord frame's x and n_y are d's rows
    t4 = tmp[:4]
    np.multiply(cs, x, out=xr)
    xr += np.multiply(sn, y, out=t4)
    yr = np.multiply(cs, y)
    yr -= np.multiply(sn, x, out=t4)
    nxr = np.multiply(cs, nx)
    nxr += np.multiply(sn, ny, out=t4)
    np.multiply(cs, ny, out=nyr)
    nyr -= np.multiply(sn, nx, out=t4)
    np.multiply(xr, xr, out=a[:4])
    np.multiply(xr, nyr, out=a[4:])
    a[4:] *= 2.0
    rest = np.empty((3, 8, n))
    b, c, e = rest
    np.multiply(xr, yr, out=b[:4])
    np.multiply(yr, nyr, out=b[4:])
    b[4:] -= np.multiply(xr, nxr, out=t4)
    b *= ROOT2
    np.multiply(yr, yr, out=c[:4])
    np.multiply(yr, nxr, out=c[4:])
    c[4:] *= -2.0
    e[:4] = yr
    np.negative(nxr, out=e[4:])
    # Gram-Schmidt on (1, d, a) (twice for a): T = [[2, t12, t13], [0, t22, t23], [0, 0, t33]].
    t12 = _centre(d)
    # Summed as np.einsum sums a window-ordered copy (two lanes of alternate rows, each
    # from the last row up), the order this method has always used.
    sq = d * d
    t22 = np.sqrt((((sq[6] + sq[4]) + sq[2]) + sq[0]) + (((sq[7] + sq[5]) + sq[3]) + sq[1]))
    d /= t22
    t13 = _centre(a)
    t23 = _dot8(d, a)
    a -= np.multiply(t23, d, out=tmp)
    again = _dot8(d, a)
    a -= np.multiply(again, d, out=tmp)
    t23 += again
    t33 = np.sqrt(_dot8(a, a))
    a /= t33
    k = np.empty((3, 3, n))  # K = T^-1 U^T Q
    top2 = 4.0 + t12 * t12 + t13 * t13 + t22 * t22 + t23 * t23 + t33 * t33
    for j in range(3):
        col = rest[j]
        c1 = _centre(col)
        c2 = _dot8(d, col)
        col -= np.multiply(c2, d, out=tmp)
        c3 = _dot8(a, col)
        col -= np.multiply(c3, a, out=tmp)
        top2 += c1 * c1 + c2 * c2 + c3 * c3
        k3 = c3 / t33
        k2 = (c2 - t23 * k3) / t22
        k[0, j], k[1, j], k[2, j] = (c1 - t12 * k2 - t13 * k3) / 2.0, k2, k3
    g = (_dot8(b, b), _dot8(c, c), _dot8(e, e), _dot8(b, c), _dot8(b, e), _dot8(c, e))
    g00, g11, g22, g01, g02, g12 = g
    top2 += g00 + g11 + g22
    ksq = _dot8(k.reshape(9, n), k.reshape(9, n))
    w = np.array([[_dot3(k[:, i], k[:, j]) for j in range(3)] for i in range(3)])
    # Cholesky W = L L^T, M = L^-1, H = M G M^T.
    l11 = np.sqrt(1.0 + w[0, 0])
    l21, l31 = w[0, 1] / l11, w[0, 2] / l11
    l22 = np.sqrt(1.0 + w[1, 1] - l21 * l21)
    l32 = (w[1, 2] - l31 * l21) / l22
    l33 = np.sqrt(1.0 + w[2, 2] - l31 * l31 - l32 * l32)
    m11, m22, m33 = 1 / l11, 1 / l22, 1 / l33
    m21 = -l21 * m11 * m22
    m32 = -l32 * m22 * m33
    m31 = -(l31 * m11 + l32 * m21) * m33
    p10, p11, p12 = m21 * g00 + m22 * g01, m21 * g01 + m22 * g11, m21 * g02 + m22 * g12
    p20 = m31 * g00 + m32 * g01 + m33 * g02
    p21 = m31 * g01 + m32 * g11 + m33 * g12
    p22 = m31 * g02 + m32 * g12 + m33 * g22
    h00 = m11 * g00 * m11
    h01 = m11 * g01 * m22 + m11 * g00 * m21
    h02 = m11 * g00 * m31 + m11 * g01 * m32 + m11 * g02 * m33
    h11 = p10 * m21 + p11 * m22
    h12 = p10 * m31 + p11 * m32 + p12 * m33
    h22 = p20 * m31 + p21 * m32 + p22 * m33
    # The largest eigenvalue (trigonometric formula), its vector z (adjugate of H - mu4 I)
    mean = (h00 + h11 + h22) / 3
    f00, f11, f22 = h00 - mean, h11 - mean, h22 - mean
    spread = np.sqrt(
        (f00 * f00 + f11 * f11 + f22 * f22 + 2 * (h01 * h01 + h02 * h02 + h12 * h12)) / 6
    )
    det = (
        f00 * (f11 * f22 - h12 * h12)
        - h01 * (h01 * f22 - h12 * h02)
        + h02 * (h01 * h12 - f11 * h02)
    )
    half = np.clip(det / (2 * np.where(spread > 0, spread, 1.0) ** 3), -1.0, 1.0)
    mu4 = mean + 2 * spread * np.cos(np.arccos(half) / 3)
    a00, a11, a22 = h00 - mu4, h11 - mu4, h22 - mu4
    c00, c11, c22 = a11 * a22 - h12 * h12, a00 * a22 - h02 * h02, a00 * a11 - h01 * h01
    c01, c02, c12 = h02 * h12 - h01 * a22, h01 * h12 - h02 * a11, h01 * h02 - a00 * h12
    size0 = c00 * c00 + c01 * c01 + c02 * c02
    size1 = c01 * c01 + c11 * c11 + c12 * c12
    size2 = c02 * c02 + c12 * c12 + c22 * c22
    first = (size0 >= size1) & (size0 >= size2)
    second = ~first & (size1 >= size2)
    z = np.where(first, (c00, c01, c02), np.where(second, (c01, c11, c12), (c02, c12, c22)))
    z /= np.sqrt(_dot3(z, z))
    # (e1, e2) completing z: e1 = unit(axis x z) for the axis least along z, e2 = z x e1.
    za = np.abs(z)
    zero = np.zeros(n)
    least0 = (za[0] <= za[1]) & (za[0] <= za[2])
    least1 = ~least0 & (za[1] <= za[2])
    e1 = np.where(
        least0, (zero, -z[2], z[1]), np.where(least1, (z[2], zero, -z[0]), (-z[1], z[0], zero))
    )
    e1 /= np.sqrt(_dot3(e1, e1))
    e2 = np.array(
        (z[1] * e1[2] - z[2] * e1[1], z[2] * e1[0] - z[0] * e1[2], z[0] * e1[1] - z[1] * e1[0])
    )
    hm = _sym3((h00, h11, h22, h01, h02, h12))
    he1, he2 = _matvec3(hm, e1), _matvec3(hm, e2)
    s11, s22 = _dot3(e1, he1), _dot3(e2, he2)
    s12 = 0.5 * (_dot3(e1, he2) + _dot3(e2, he1))
    # One Jacobi rotation diagonalises the 2x2 [[s11, s12], [s12, s22]].
    zeta = np.full_like(s12, np.inf)
    np.divide(s22 - s11, 2 * s12, out=zeta, where=s12 != 0)
    t = np.sign(zeta) / (np.abs(zeta) + np.hypot(1.0, zeta))
    t[np.isinf(zeta)] = 0.0
    co = 1 / np.sqrt(1 + t * t)
    si = co * t
    lam_a, lam_b = s11 - t * s12, s22 + t * s12
    va, vb = co * e1 - si * e2, si * e1 + co * e2
    small = lam_a <= lam_b
    y6, y5 = np.where(small, va, vb), np.where(small, vb, va)
    mu6, mu5 = np.where(small, lam_a, lam_b), np.where(small, lam_b, lam_a)
    q6 = np.array(
        (m11 * y6[0] + m21 * y6[1] + m31 * y6[2], m22 * y6[1] + m32 * y6[2], m33 * y6[2])
    )
    q5 = np.array(
        (m11 * y5[0] + m21 * y5[1] + m31 * y5[2], m22 * y5[1] + m32 * y5[2], m33 * y5[2])
    )
    return _Closed(
        k, q6, q5, np.array((t12, t13, t22, t23, t33)), np.array(g), np.array((h00, h11, h22)),
        mu6, mu5, ksq, top2, cs, sn,
    )  # fmt: skip


def _finish(closed: _Closed, settle: bool) -> tuple[np.ndarray, ...]:
    """:func:`reduced_fits`'s results from the closed form: where ``lambda`` matters
    and ``settle``, inverse iteration; the brackets and the push."""
    k, q6, q5, _, g_rows, (h00, h11, h22), mu6, mu5, ksq, top2, cs, sn = closed
    t12, t13, t22, t23, t33 = closed.t
    g = tuple(g_rows)
    g00, g11, g22 = g[:3]
    n = k.shape[-1]
    l6 = -_matvec3(k, q6)
    l5 = -_matvec3(k, q5)
    # W(lambda) differs from W(0) by about lambda |T^-1|^2 |K|^2: where that may show,
    # inverse iteration with W(lambda) (twice; the two must agree).
    tinv = np.zeros((3, 3, n))
    tinv[0, 0], tinv[1, 1], tinv[2, 2] = 0.5, 1 / t22, 1 / t33
    tinv[0, 1] = -t12 * 0.5 * tinv[1, 1]
    tinv[1, 2] = -t23 * tinv[1, 1] * tinv[2, 2]
    tinv[0, 2] = -(t12 * tinv[1, 2] + t13 * tinv[2, 2]) * 0.5
    nsq = _dot8(tinv.reshape(9, n), tinv.reshape(9, n))
    lam0 = np.maximum(mu6, 0.0)
    hnorm = np.abs(h00) + np.abs(h11) + np.abs(h22)
    good = np.ones(n, dtype=bool)
    s6 = np.sqrt(lam0)
    # The Gram matrices' rounding: eps times their size (trace G >= trace H, W >= I).
    gnorm = g00 + g11 + g22
    s6_err = np.sqrt(lam0 + NOISE * EPS * gnorm) - np.sqrt(
        np.maximum(lam0 - NOISE * EPS * gnorm, 0.0)
    )
    # W(lambda) exceeds W(0) by at most beta0 (relative): where that may show, the
    # result at lambda = 0 is only a bracket (s6 between its value over sqrt(1 + beta0)
    # and its value) and a push, unless settled by inverse iteration with W(lambda).
    grow0 = lam0 * nsq
    beta0 = np.where(grow0 < 0.5, grow0 * ksq / np.maximum(1 - grow0, 0.5), np.inf)
    late = beta0 > EPS * 1e-2
    late_push = np.zeros(n)
    if settle and late.any():
        late_at = np.flatnonzero(late)
        tm = np.zeros((3, 3, len(late_at)))
        tm[0, 0] = 2.0
        tm[0, 1], tm[0, 2], tm[1, 1], tm[1, 2], tm[2, 2] = (
            v[late_at] for v in (t12, t13, t22, t23, t33)
        )
        steps = _lambda_steps(
            k[..., late_at], tinv[..., late_at], tm, _sym3(g)[..., late_at], q6[:, late_at],
            lam0[late_at],
        )  # fmt: skip
        (q_1, _, lam_1), (q_2, l_2, lam_2) = steps
        q6[:, late_at], l6[:, late_at] = q_2, l_2
        turn = np.where(_dot3(q_1, q_2) < 0, -1.0, 1.0)
        good[late_at] = np.abs(q_2 - turn * q_1).max(axis=0) <= STEADY
        lam_2 = np.maximum(lam_2, 0.0)
        s6[late_at] = np.sqrt(lam_2)
        rounding = NOISE * EPS * gnorm[late_at]
        s6_err[late_at] = np.abs(np.sqrt(lam_2) - np.sqrt(np.maximum(lam_1, 0.0)))
        s6_err[late_at] += np.sqrt(lam_2 + rounding) - np.sqrt(np.maximum(lam_2 - rounding, 0.0))
        late[:] = False
    elif late.any():
        s6_err += np.where(late, s6 - s6 / np.sqrt(1 + np.minimum(beta0, 1e300)), 0.0)
        gap0 = np.where(mu5 > mu6, mu5 - mu6, np.inf)
        late_push = np.where(
            late, 16 * beta0 * (1 + np.where(np.isinf(gap0), np.inf, mu6 / gap0)), 0.0
        )
    top = np.sqrt(top2)
    s6_err += NOISE * EPS * top
    s6_low, s6_high = np.maximum(s6 - s6_err, 0.0), s6 + s6_err
    # mu5 >= s5^2 >= mu5 / (1 + beta): W(s5^2) exceeds W(0) by at most beta.
    mu5_err = NOISE * EPS * hnorm
    grow = np.maximum(mu5, 0.0) * nsq
    beta = np.where(grow < 0.5, grow * ksq / np.maximum(1 - grow, 0.5), np.inf)
    s5_high = np.sqrt(np.maximum(mu5 + mu5_err, 0.0)) + NOISE * EPS * top
    s5_low = np.sqrt(np.maximum(mu5 - mu5_err, 0.0) / (1 + beta)) - NOISE * EPS * top
    good &= s5_low > s6_high
    gap = np.where(good, s5_low - s6_high, 1.0)
    gap2 = np.where(mu5 - mu6 > 0, mu5 - mu6, 0.0)
    push = NOISE * EPS * top / gap
    extra = np.full_like(push, np.inf)
    np.divide(NOISE * EPS * hnorm, gap2, out=extra, where=gap2 > 0)
    as_svd = ~late & (extra <= push)
    push = np.minimum(push + extra + late_push, 1.0)
    return (
        _chord_to_window(q6, l6, cs, sn),
        _chord_to_window(q5, l5, cs, sn),
        s5_low,
        s5_high,
        s6_low,
        s6_high,
        top,
        push,
        good,
        late,
        as_svd,
    )


def _lambda_steps(
    k: FloatArray, tinv: FloatArray, tm: FloatArray, g: FloatArray, q: FloatArray, lam: FloatArray
) -> list[tuple[FloatArray, FloatArray, FloatArray]]:
    """Two steps of inverse iteration ``(G - lambda W(lambda)) q' = W(lambda) q``, each
    followed by the Rayleigh quotient of the whole vector (see :func:`reduced_fits`).

    ``k``, ``tinv`` (``T^-1``), ``tm`` (``T``), ``g`` are (3, 3, n), ``q`` (3, n): written
    out by component (3x3 symmetric inverses by their adjugates).
    """
    ti = tinv
    n00 = ti[0, 0] * ti[0, 0] + ti[0, 1] * ti[0, 1] + ti[0, 2] * ti[0, 2]
    n01 = ti[0, 1] * ti[1, 1] + ti[0, 2] * ti[1, 2]
    n02 = ti[0, 2] * ti[2, 2]
    n11 = ti[1, 1] * ti[1, 1] + ti[1, 2] * ti[1, 2]
    n12 = ti[1, 2] * ti[2, 2]
    n22 = ti[2, 2] * ti[2, 2]
    vec = [q[0], q[1], q[2]]
    out = []
    for _ in range(2):
        e00, e11, e22, e01, e02, e12 = _inverse_sym3(
            1 - lam * n00, 1 - lam * n11, 1 - lam * n22, -lam * n01, -lam * n02, -lam * n12
        )
        e = ((e00, e01, e02), (e01, e11, e12), (e02, e12, e22))
        ek = [
            [e[i][0] * k[0, j] + e[i][1] * k[1, j] + e[i][2] * k[2, j] for j in range(3)]
            for i in range(3)
        ]
        w = {}
        for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)):
            w[i, j] = k[0, i] * ek[0][j] + k[1, i] * ek[1][j] + k[2, i] * ek[2][j]
            if i != j:
                w[i, j] = 0.5 * (
                    w[i, j] + (k[0, j] * ek[0][i] + k[1, j] * ek[1][i] + k[2, j] * ek[2][i])
                )
        w00, w11, w22 = 1.0 + w[0, 0], 1.0 + w[1, 1], 1.0 + w[2, 2]
        w01, w02, w12 = w[0, 1], w[0, 2], w[1, 2]
        wq = (
            w00 * vec[0] + w01 * vec[1] + w02 * vec[2],
            w01 * vec[0] + w11 * vec[1] + w12 * vec[2],
            w02 * vec[0] + w12 * vec[1] + w22 * vec[2],
        )
        a00, a11, a22, a01, a02, a12 = _adjugate_sym3(
            g[0, 0] - lam * w00, g[1, 1] - lam * w11, g[2, 2] - lam * w22,
            g[0, 1] - lam * w01, g[0, 2] - lam * w02, g[1, 2] - lam * w12,
        )  # fmt: skip
        vec = [
            a00 * wq[0] + a01 * wq[1] + a02 * wq[2],
            a01 * wq[0] + a11 * wq[1] + a12 * wq[2],
            a02 * wq[0] + a12 * wq[1] + a22 * wq[2],
        ]
        size = np.sqrt(vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2])
        vec = [v / size for v in vec]
        ln = [-(ek[i][0] * vec[0] + ek[i][1] * vec[1] + ek[i][2] * vec[2]) for i in range(3)]
        u = [k[i, 0] * vec[0] + k[i, 1] * vec[1] + k[i, 2] * vec[2] + ln[i] for i in range(3)]
        r0 = tm[0, 0] * u[0] + tm[0, 1] * u[1] + tm[0, 2] * u[2]
        r1 = tm[1, 1] * u[1] + tm[1, 2] * u[2]
        r2 = tm[2, 2] * u[2]
        gq = [g[i, 0] * vec[0] + g[i, 1] * vec[1] + g[i, 2] * vec[2] for i in range(3)]
        num = (vec[0] * gq[0] + vec[1] * gq[1] + vec[2] * gq[2]) + (r0 * r0 + r1 * r1 + r2 * r2)
        lam = num / (1.0 + (ln[0] * ln[0] + ln[1] * ln[1] + ln[2] * ln[2]))
        out.append((np.array(vec), np.array(ln), lam))
    return out


def _adjugate_sym3(
    s00: FloatArray,
    s11: FloatArray,
    s22: FloatArray,
    s01: FloatArray,
    s02: FloatArray,
    s12: FloatArray,
) -> tuple[FloatArray, ...]:
    """The adjugate of symmetric 3x3 matrices by entries ``00, 11, 22, 01, 02, 12``."""
    return (
        s11 * s22 - s12 * s12,
        s00 * s22 - s02 * s02,
        s00 * s11 - s01 * s01,
        s02 * s12 - s01 * s22,
        s01 * s12 - s02 * s11,
        s01 * s02 - s00 * s12,
    )


def _inverse_sym3(*entries: FloatArray) -> tuple[FloatArray, ...]:
    """The inverse of symmetric 3x3 matrices by entries ``00, 11, 22, 01, 02, 12``."""
    adj = _adjugate_sym3(*entries)
    det = entries[0] * adj[0] + entries[3] * adj[3] + entries[4] * adj[4]
    return tuple(a / det for a in adj)


def _chord_to_window(q: FloatArray, ln: FloatArray, cs: FloatArray, sn: FloatArray) -> FloatArray:
    """Unit ``(a, b, c, d, e, g)`` (6, n) in window coordinates from the chord frame's
    ``q = (b / sqrt 2, c, e)`` and ``l = (g, d, a)`` (``x' = cs x + sn y``,
    ``y' = cs y - sn x``)."""
    vec = np.stack((ln[2], q[0], q[1], ln[1], q[2], ln[0]))
    vec /= np.sqrt(_dot8(vec, vec))
    ap, bp, cp, dp, ep, gp = vec
    bp *= ROOT2
    cc, ss, cross = cs * cs, sn * sn, cs * sn
    out = np.empty_like(vec)
    a, b, c, d, e, g = out
    tmp = np.empty_like(cs)
    np.subtract(np.multiply(ap, cc, out=a), np.multiply(bp, cross, out=tmp), out=a)
    a += np.multiply(cp, ss, out=tmp)
    np.multiply(2 * cross, np.subtract(ap, cp, out=tmp), out=b)
    b += np.multiply(np.subtract(cc, ss, out=tmp), bp, out=tmp)
    np.add(np.multiply(ap, ss, out=c), np.multiply(bp, cross, out=tmp), out=c)
    c += np.multiply(cp, cc, out=tmp)
    np.subtract(np.multiply(cs, dp, out=d), np.multiply(sn, ep, out=tmp), out=d)
    np.add(np.multiply(sn, dp, out=e), np.multiply(cs, ep, out=tmp), out=e)
    g[:] = gp
    return out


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
        kernel = COMPILED
        if kernel is not None:  # the same bits, in one pass per point
            normals = point_normals(
                batch, ends, functools.partial(_compiled_tangent_normals, kernel)
            )
        else:
            normals = point_normals(batch, ends)
        topo = batch.topology
        p = batch.points
        b, c = topo.span_b, topo.span_c
        a, d = topo.prev[b], topo.nxt[c]
        if kernel is not None:  # the same bits, in one pass per span
            fraction = float(self.values["sagitta_fraction"])
            window = np.stack((a, b, c, d), axis=1)
            q, nq = _compiled_points(kernel, p, normals, window, fraction)
            points, out_normals = _compiled_interleave(kernel, batch, (p, q), (normals, nq))
            return Batch(points, 2 * batch.offsets - topo.open_cum, batch.closed, out_normals)
        q, nq = self._numpy_spans(p, normals, (a, b, c, d))
        points, offsets = topo.interleave(p, q)
        out_normals, _ = topo.interleave(normals, nq)
        return Batch(points, offsets, batch.closed, out_normals)

    def _numpy_spans(
        self, p: FloatArray, normals: FloatArray, abcd: tuple[np.ndarray, ...]
    ) -> tuple[FloatArray, FloatArray]:
        """The new points and normals of the spans ``b -> c`` with neighbours ``a, d``
        (-1 at open ends): circle-fit's, then :meth:`_conic_points` where the four
        window points are distinct (:func:`_compiled_points` does all this at once)."""
        a, b, c, d = abcd
        q, nq = fit_points(p[b], p[c], normals[b], normals[c])
        # Spans with four distinct window points (open end spans and closed triangles
        # keep the circle-fit point).
        inner = (a >= 0) & (d >= 0) & (a != c) & (d != b)
        sel = np.flatnonzero(inner)
        if len(sel) == len(inner):  # e.g. closed polylines: no gathers
            window = np.stack((a, b, c, d), axis=1)
            q, nq = self._conic_points(p, normals, window, q, nq)
        elif len(sel):
            window = np.stack((a[sel], b[sel], c[sel], d[sel]), axis=1)
            q[sel], nq[sel] = self._conic_points(p, normals, window, q[sel], nq[sel])
        return q, nq

    def _conic_points(
        self,
        p: FloatArray,
        normals: FloatArray,
        window: np.ndarray,
        q_circle: FloatArray,
        nq_circle: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """Conic points and normals of the spans with windows ``(S, 4)`` (A, B, C, D), by
        numpy (where the compiled kernel runs, :func:`_compiled_points` does this).

        In blocks of ``BLOCK`` windows (so that the work stays in cache), each by
        :func:`_reduced_points`; the windows it cannot vouch for go, all together, to
        :func:`_qr_points` (whose results do not depend on the blocking).
        """
        fraction = float(self.values["sagitta_fraction"])
        q, nq = q_circle.copy(), nq_circle.copy()
        rest = []
        for lo in range(0, len(window), BLOCK):
            part = slice(lo, lo + BLOCK)
            # Windows on a circle or of coinciding points take the circle-fit point
            # whatever the conic: they need no fit.
            sub, sel = _Window.build(
                p, normals, window[part], q_circle[part], nq_circle[part], fitted_only=True
            )
            if not len(sel):
                continue
            last, sure = _reduced_points(sub, fraction * np.abs(sub.s_circle))
            _put_points(q, nq, lo + sel, sub, last, sure)
            rest.append(lo + sel[~sure])
        again = np.concatenate(rest) if rest else np.zeros(0, dtype=np.intp)
        _qr_rest(p, normals, window, q_circle, nq_circle, fraction, q, nq, again)
        return q, nq


def _qr_rest(
    p: FloatArray,
    normals: FloatArray,
    window: np.ndarray,
    q_circle: FloatArray,
    nq_circle: FloatArray,
    fraction: float,
    q: FloatArray,
    nq: FloatArray,
    again: np.ndarray,
) -> None:
    """The conic points of the windows ``again`` by :func:`_qr_points`, into ``q, nq``."""
    if len(again):
        win, _ = _Window.build(p, normals, window[again], q_circle[again], nq_circle[again])
        last = _qr_points(win, fraction * np.abs(win.s_circle))
        _put_points(q, nq, again, win, last, np.ones(len(again), dtype=bool))


def _compiled_tangent_normals(kernel: ModuleType, batch: Batch) -> FloatArray:
    """:func:`circlesub.schemes.circlefit.tangent_normals` bit for bit, by the compiled
    kernel (one pass over the points, no temporaries)."""
    p = np.ascontiguousarray(batch.points, dtype=float)
    offsets = np.ascontiguousarray(batch.offsets, dtype=np.int64)
    closed = np.ascontiguousarray(batch.closed, dtype=bool)
    out = np.empty_like(p)
    kernel.tangent_normals(p, len(p), offsets, closed, len(closed), out)
    return out


def _compiled_interleave(
    kernel: ModuleType, batch: Batch, *pairs: tuple[FloatArray, FloatArray]
) -> list[FloatArray]:
    """:meth:`circlesub.schemes.batch.Topology.interleave` of each ``(old, new)`` pair of
    2-vectors (the same bytes), by the compiled kernel: one pass, no index arrays."""
    offsets = np.ascontiguousarray(batch.offsets, dtype=np.int64)
    closed = np.ascontiguousarray(batch.closed, dtype=bool)
    result = []
    for old, new in pairs:
        old = np.ascontiguousarray(old, dtype=float)
        new = np.ascontiguousarray(new, dtype=float)
        out = np.empty((len(old) + len(new), 2))
        kernel.interleave(old, len(old), new, len(new), offsets, closed, len(closed), out)
        result.append(out)
    return result


def _compiled_points(
    kernel: ModuleType, p: FloatArray, normals: FloatArray, window: np.ndarray, fraction: float
) -> tuple[FloatArray, FloatArray]:
    """The new points and normals of every span, with windows ``window`` (S, 4) (A or
    D -1 at open ends), by the compiled kernel: :meth:`ConicFit._numpy_spans` bit for
    bit (:func:`fit_points`, :func:`_Window.build`, :func:`_reduced_points` and
    :func:`_put_points` per window); the windows it cannot vouch for by
    :func:`_qr_points`, as in :meth:`ConicFit._conic_points`.

    numpy computes the one step between its two passes, the angle of
    :func:`_closed_form`'s trigonometric formula (numpy's ``arccos`` and ``**`` need
    not be the C library's).
    """
    p, normals = np.ascontiguousarray(p, dtype=float), np.ascontiguousarray(normals, dtype=float)
    window = np.ascontiguousarray(window, dtype=np.int64)
    count = len(window)
    q, nq = np.empty((2, count, 2))
    status = np.empty(count, dtype=np.int8)
    size = min(count, KERNEL_CHUNK)
    state = np.empty((size, kernel.NSTATE))
    det, spread = np.empty((2, size))
    for lo in range(0, count, KERNEL_CHUNK):
        hi = min(lo + KERNEL_CHUNK, count)
        d, sp = det[: hi - lo], spread[: hi - lo]
        args = (p, normals, len(p), window, count, q, nq, fraction, lo, hi)
        if kernel.prepare(*args, state, d, sp, status):
            with np.errstate(all="ignore"):  # as in reduced_fits
                half = np.clip(d / (2 * np.where(sp > 0, sp, 1.0) ** 3), -1.0, 1.0)
                angle = np.cos(np.arccos(half) / 3)
            kernel.finish(state, angle, q, nq, status, count, lo, hi)
    # q, nq hold the circle-fit points where the kernel did not place a conic point.
    again = np.flatnonzero(status == kernel.FALLBACK)
    _qr_rest(p, normals, window, q, nq, fraction, q, nq, again)
    return q, nq


def _put_points(
    q: FloatArray,
    nq: FloatArray,
    index: np.ndarray,
    win: _Window,
    last: _Placed,
    use: np.ndarray,
) -> None:
    """Write the conic points and normals of ``last`` (windows ``win``, spans
    ``index``) where they are taken and ``use`` says so."""
    ok = np.flatnonzero(last.ok & use)
    there = index[ok]
    q[there, 0] = win.cx[ok] + win.scale[ok] * last.atx[ok]
    q[there, 1] = win.cy[ok] + win.scale[ok] * last.aty[ok]
    nq[there, 0], nq[there, 1] = last.nqx[ok], last.nqy[ok]


def _reduced_points(win: _Window, band: FloatArray) -> tuple[_Placed, np.ndarray]:
    """The placed conic points of windows that need a fit by :func:`reduced_fits`, and
    where it can vouch for them (:func:`_vouch`; elsewhere the caller uses
    :func:`_qr_points`).

    Windows whose smallest singular value matters to the fit are first solved at
    ``lambda = 0`` only: a conic point that then falls back to the circle-fit point
    beyond doubt (:func:`_rejected_beyond_doubt`) stands; the others are settled by
    inverse iteration and vouched for.
    """
    kept: list[_Closed] = []
    red = reduced_fits(win.x, win.y, win.nx, win.ny, win.uy, -win.ux, settle=False, keep=kept)
    determined, exact, spectral, exact_known = _spectral_guards(red)
    spectral_late = spectral & exact_known
    if red.late.all():  # no vouching by a push for these: only the rejections stand
        last = _place(red.coef.T, win, determined, exact, band, band_margin=0.0)
        sure = spectral_late & _rejected_beyond_doubt(red, win, band, last, exact)
    else:
        last, sure = _vouch(red, win, band, determined, exact, spectral, exact_known)
        late = np.flatnonzero(red.late)
        if len(late):
            lred = ReducedFits(*(field[late] for field in red))
            placed = _Placed(*(field[late] for field in last))
            sure[late] = spectral_late[late] & _rejected_beyond_doubt(
                lred, win.take(late), band[late], placed, exact[late]
            )
    redo = np.flatnonzero(~sure & red.late)
    if len(redo):
        sub = win.take(redo)
        settled = _resettled(kept, redo)
        again, sure_again = _vouch(settled, sub, band[redo], *_spectral_guards(settled))
        last.put(redo, again)
        sure[redo] = sure_again
    return last, sure


def _spectral_guards(
    red: ReducedFits,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``determined`` and ``exact`` from the brackets of :func:`reduced_fits`, where the
    first is beyond doubt and the result good, and where the second is beyond doubt
    (``s1`` lies between ``top / sqrt 6`` and ``top``)."""
    determined = red.s5_low > UNDETERMINED * red.top * (1 + MARGIN)
    known = determined | (red.s5_high * SQRT6 < UNDETERMINED * red.top * (1 - MARGIN))
    exact = red.s6_high <= CONSISTENT * red.s5_low * (1 - MARGIN)
    exact_known = exact | (red.s6_low > CONSISTENT * red.s5_high * (1 + MARGIN))
    return determined, exact, known & red.good, exact_known


def _vouch(
    red: ReducedFits,
    win: _Window,
    band: FloatArray,
    determined: np.ndarray,
    exact: np.ndarray,
    spectral: np.ndarray,
    exact_known: np.ndarray,
) -> tuple[_Placed, np.ndarray]:
    """The conic points of :func:`reduced_fits` ``red``, and where they stand.

    A result stands where ``determined`` is beyond doubt (``spectral``), and ``exact``
    (``exact_known``) or the conic point is well inside the band, every other guard
    decision is clear of its threshold, and pushing the coefficients by
    ``push`` towards the next singular vector (the rounding this method and the SVD
    incur) changes no decision and, where the conic point is taken, moves it by under
    ``SHAKE`` times the coordinates' size and its normal by under ``AGREE_NORMAL``.
    """
    last = _place(red.coef.T, win, determined, exact, band, band_margin=0.0)
    shaken = _place(red.coef.T + red.push * red.coef_next.T, win, determined, exact, band, 0.0)
    # The band decision is beyond doubt where the departure is farther from the band
    # than the push moves the root (four times, and the band's own rounding).
    moved = np.abs(shaken.s - last.s)
    depart = np.abs(last.s - win.s_circle)
    clear = np.abs(depart - band) > 4 * moved + MARGIN * band + 4 * EPS
    sure = spectral & last.sure & shaken.sure & (~last.root | clear | exact)
    # Where the conic point lies well inside the band, exactness does not matter.
    sure &= (exact_known & (exact | clear)) | (depart < band - 4 * moved)
    sure &= (shaken.ok == last.ok) & (shaken.root == last.root)
    reach = np.maximum(np.maximum(np.abs(win.cx), np.abs(win.cy)), win.scale)
    still = win.scale * moved <= SHAKE * reach
    # The normal: within AGREE_NORMAL, or this method's rounding no worse than any
    # method's (the SVD's own noise, which on nearly straight windows exceeds it).
    still &= (np.abs(shaken.nqx - last.nqx) <= AGREE_NORMAL) | red.as_svd
    still &= (np.abs(shaken.nqy - last.nqy) <= AGREE_NORMAL) | red.as_svd
    sure &= ~last.ok | still
    return last, sure


def _qr_points(win: _Window, band: FloatArray) -> _Placed:
    """The placed conic points by :func:`fast_fits` where it can vouch for its result,
    by the general SVD (:func:`fit_conics`) elsewhere."""
    fast = fast_fits(win.x, win.y, win.nx, win.ny)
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
    shaken = _place((fast.coef + push[:, None] * fast.coef_next).T, win, determined, exact, band)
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
    return last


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
        fitted_only: bool = False,
    ) -> tuple[_Window, np.ndarray]:
        """The windows ``window`` (S, 4), and the indices (into it) of those built.

        With ``fitted_only``, only the windows that need a fit (not on a circle, not
        of coinciding points) are built: the others take the circle-fit point.
        """
        index = np.ascontiguousarray(window.T)  # (4, S), so that the windows are too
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
        on_circle = _on_circle(x, y, nx, ny)
        built = np.arange(len(scale))
        if fitted_only:
            built = np.flatnonzero(~on_circle & spread)
            if len(built) < len(scale):
                x, y, nx, ny = x[:, built], y[:, built], nx[:, built], ny[:, built]
                cx, cy, scale, spread = cx[built], cy[built], scale[built], spread[built]
                on_circle, q_circle = on_circle[built], q_circle[built]
                nq_circle = nq_circle[built]
        mx, my = 0.5 * (x[1] + x[2]), 0.5 * (y[1] + y[2])
        perp, chord = unit2(np.stack((y[1] - y[2], x[2] - x[1]), axis=-1))
        ux, uy = np.ascontiguousarray(perp.T)  # contiguous: used in many passes
        s_circle = np.zeros_like(scale)
        np.divide(
            (q_circle[:, 0] - (cx + scale * mx)) * ux + (q_circle[:, 1] - (cy + scale * my)) * uy,
            scale,
            out=s_circle,
            where=spread,
        )
        ncx, ncy = np.ascontiguousarray(nq_circle.T)
        return cls(
            x, y, nx, ny, cx, cy, scale, spread, mx, my, ux, uy, chord, s_circle, ncx, ncy,
            on_circle,
        ), built  # fmt: skip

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
    coef: FloatArray,
    win: _Window,
    determined: np.ndarray,
    exact: np.ndarray,
    band: FloatArray,
    band_margin: float = MARGIN,
) -> _Placed:
    """The conic point of each window on its bisector, and the guards [docs/mathematics.md 3.2].

    ``coef`` (6, S): the conics' ``(a, b, c, d, e, g)``; ``band_margin``: how far
    (window units) the departure must be from the band for ``sure``.
    """
    mx, my, ux, uy = win.mx, win.my, win.ux, win.uy
    qa, qb, qc, qd, qe, _ = coef
    alpha, beta, gamma = _on_bisector(coef, win)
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
    sure &= exact | (np.abs(depart - band) > band_margin)
    sure &= ok_g == ok
    return _Placed(ok, root, s, mx + s_used * ux, my + s_used * uy, gx, gy, nqx, nqy, sure)


def _on_bisector(coef: FloatArray, win: _Window) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``f(m + s u) = alpha s^2 + beta s + gamma`` on each window's bisector."""
    mx, my, ux, uy = win.mx, win.my, win.ux, win.uy
    qa, qb, qc, qd, qe, qg = coef
    alpha = qa * ux**2 + qb * ux * uy + qc * uy**2
    beta = (2 * qa * mx + qb * my + qd) * ux + (qb * mx + 2 * qc * my + qe) * uy
    gamma = qa * mx**2 + qb * mx * my + qc * my**2 + qd * mx + qe * my + qg
    return alpha, beta, gamma


def _monomials(x: FloatArray, y: FloatArray) -> FloatArray:
    """``|(x^2, sqrt 2 xy, y^2, x, y, 1)|``: how much a unit change of the fit's
    coefficients can change ``f(x, y)``."""
    r2 = x * x + y * y
    return np.sqrt(r2 * r2 + r2 + 1.0)


def _rejected_beyond_doubt(
    red: ReducedFits, win: _Window, band: FloatArray, last: _Placed, exact: np.ndarray
) -> np.ndarray:
    """Windows whose conic point is rejected by a guard by more than any coefficient
    error up to ``red.push`` (in norm, any direction) could change, to first order
    with a factor 4 to spare: no real root, the root beyond the chord, or beyond the
    sagitta band on a window not on a conic (``exact`` False, known by the caller)."""
    alpha, beta, gamma = _on_bisector(red.coef.T, win)
    err = red.push
    disc = beta * beta - 4 * alpha * gamma
    # |d alpha|, |d beta|, |d gamma| <= err times the norms of their monomial vectors in
    # the fit's (a, b / sqrt 2, c, d, e, g): 1 (|u| = 1); that of (2 m_x u_x,
    # sqrt 2 (m_y u_x + m_x u_y), 2 m_y u_y, u_x, u_y, 0); and |monomials(m)|.
    mx, my, ux, uy = win.mx, win.my, win.ux, win.uy
    mono_beta = np.sqrt(
        4 * (mx * ux) ** 2 + 2 * (my * ux + mx * uy) ** 2 + 4 * (my * uy) ** 2 + 1.0
    )
    d_disc = err * (2 * np.abs(beta) * mono_beta + 4 * np.abs(alpha) * _monomials(mx, my))
    d_disc += err * 4 * np.abs(gamma)
    no_root = ~last.root & (disc < -4 * d_disc)
    # The root moves by |d f| / |f'| with |f'| = sqrt(disc), |d f| <= err |monomials|.
    slope = np.sqrt(np.maximum(disc, 0.0))
    ds = np.full_like(slope, np.inf)
    px, py = mx + last.s * ux, my + last.s * uy
    np.divide(err * _monomials(px, py), slope, out=ds, where=slope > 0)
    beyond = last.root & (np.abs(last.s) - win.chord > 4 * ds)
    outside = last.root & ~exact
    outside &= np.abs(last.s - win.s_circle) - band > 4 * ds
    return ~last.ok & (err < 1e-3) & (no_root | beyond | outside)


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
    # At B itself both g and the cross product are exactly zero: only A, C, D count.
    near = usable
    for i in (0, 2, 3):
        rx, ry = x[i] - x[1], y[i] - y[1]
        g = k * (rx * rx + ry * ry) - 2 * (nx[1] * rx + ny[1] * ry)
        cross = (2 * k * rx - 2 * nx[1]) * ny[i] - (2 * k * ry - 2 * ny[1]) * nx[i]
        near &= (np.abs(g) <= ON_CIRCLE) & (np.abs(cross) <= 2 * ON_CIRCLE)
    return near
