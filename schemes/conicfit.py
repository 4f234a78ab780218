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
  coordinates centred on the four points, scaled to unit size and turned so that the
  chord ``B -> C`` runs along ``+x``; the coefficients are the right singular vector of
  the smallest singular value (:func:`fit_conics`). The ``xy`` column is weighted by
  ``sqrt 2``, which makes the coefficient norm, and so the fit, rotation invariant.
- Computation: Householder QR of each window's 8 x 6 rows to a triangular ``R``, then
  one-sided Jacobi on the columns of ``R^T`` [Hestenes 1958]: sweeps of plane
  rotations, each making two columns orthogonal, until a sweep finds every pair
  orthogonal to ``ORTHOGONAL``. That turns ``R^T = U S V^T`` into ``U S``: the column
  norms are the singular values, the normalised columns the left singular vectors of
  ``R^T``, which are the right singular vectors of ``R`` and of the rows [Drmač and
  Veselić, SIAM J. Matrix Anal. Appl. 29 (2008), 1322-1342; Golub and Van Loan,
  Matrix Computations, 8.6.3]. Taken in the order ``1, x^2, x, y, sqrt 2 xy, y^2``
  in the chord's frame, the columns that carry a nearly straight window come first
  (and ``x``, after centring nearly orthogonal to the even ``1`` and ``x^2``, last of
  them), so ``R`` comes out graded and nearly orthogonal, and the sweeps are few: 3 on
  average on the benches' curves, 2 to 6 on every window the tests build (random
  windows included), at most ``MAX_SWEEPS``. Where the smallest column has vanished
  (the window lies on a conic exactly, e.g. a square with its diagonal normals) its
  direction is gone, and the vector is the unit vector orthogonal to the other five.
- Accuracy: the QR and the rotations are backward stable [Higham, Accuracy and
  Stability of Numerical Algorithms, 19.3; Demmel and Veselić, SIAM J. Matrix Anal.
  Appl. 13 (1992), 1204-1245], and the sweeps stop at orthogonality to a few ``eps``:
  the result is the exact SVD of rows within a small multiple of ``eps s1`` of the
  window's. The singular values are therefore within that of the exact ones, and the
  coefficients within about ``eps s1 / (s5 - s6)`` (``s1 >= ... >= s6``), as LAPACK's
  SVD; ``test_fit_matches_lapack`` measures both against ``np.linalg.svd``.
- Determinism: only ``+ - * /`` and ``sqrt``, elementwise over the windows of a block,
  every sum over a window's rows in a fixed order: the same bits on every CPU (no BLAS
  or LAPACK, nothing that depends on numpy's SIMD dispatch or the C library), and a
  window's result does not depend on the windows beside it (each stops sweeping by its
  own test, so a block's size changes nothing).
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
  have no sagitta, so they stay straight. Spans shorter than ``TINY`` (window units)
  and windows of coinciding points take the circle-fit point too.
- Windows whose points and normals lie on one circle (to ``ON_CIRCLE``) take the
  circle-fit point directly: it is the conic's, and the fit of a nearly straight
  window is only good to about ``eps / (window size)^2`` (this took a 1000-point
  circle after 8 steps from 2e-11 to 2e-14 relative error); they need no fit (30% of
  the windows of a fine smooth curve).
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
``tests/schemes/test_conicfit.py::test_documented_comparison``:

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
(implicit value), against 5.7e-2 for circle-fit.

Speed: the fit is about 5,000 element operations a window (3 sweeps of 15 rotations
of some 75 each, and the QR), which whole-array numpy runs at 0.2-0.3 ns each: one
step takes 1.5-1.8 times as long as the numpy path of the closed form it replaced
(docs/performance.md). Tried and dropped: the eigenvector of the 6x6 ``A^T A``
(squares the condition number: points off by up to 1.7e-7 on fine windows, whose
``s5 / s1`` is near 1e-10); one-sided Jacobi on ``R`` itself, accumulating the
rotations (a sweep more, and half as much work again a sweep); column pivoting in
the QR, or sorting the columns before each sweep (5% fewer sweeps, for a gather a
sweep); the columns in the order ``1, x, x^2, ...`` (3.6-3.9 sweeps on the benches'
curves instead of 3.0).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from circlesub.schemes.batch import Batch, FloatArray
from circlesub.schemes.circlefit import CIRCLE_FIT_ENDS, fit_points, point_normals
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
#: Below this (window units; squares underflow) a chord or a Jacobi column has no
#: direction to go by. The largest singular value of a window is at least 2.
TINY = 1e-150
EPS = float(np.finfo(np.float64).eps)
#: Jacobi's test: two columns are orthogonal where their cosine is at most this
#: (above the rounding of a six-term dot product, about 6 eps, so that sweeps stop).
ORTHOGONAL = 8 * EPS
#: A window still turning after this many sweeps keeps its last iterate (none that
#: the tests build needs more than 6, or 7 for four exactly collinear points, which
#: are undetermined anyway).
MAX_SWEEPS = 12
#: Windows per block (measured faster than 2048 or 4096 and as fast as 16384: fewer
#: numpy calls against arrays that stay in the cache).
BLOCK = 8192
ROOT2 = float(np.sqrt(2.0))

#: The rounds of a sweep, as the slots ``lo:hi`` whose adjacent columns pair up:
#: odd-even transposition (slots 0-1, 2-3, 4-5, then 1-2, 3-4), in which every rotation
#: also swaps its two columns, so that in six rounds each pair of columns meets once
#: [Brent and Luk, SIAM J. Sci. Stat. Comput. 6 (1985), 69-84], and the pairs of a
#: round are one reshaped view.
_ROUNDS = ((0, 6), (1, 5)) * 3


def _sum6(m: FloatArray) -> FloatArray:
    """The sums over axis 1 (six components) of ``m`` (k, 6, S), in a fixed order."""
    half = m[:, :3] + m[:, 3:]
    return (half[:, 0] + half[:, 1]) + half[:, 2]


def _sum_rows(m: FloatArray) -> FloatArray:
    """The sum over the first axis, in order (numpy's own reductions sum a short
    contiguous axis in another order than a strided one)."""
    total = m[0].copy()
    for row in m[1:]:
        total += row
    return total


def design_rows(x: FloatArray, y: FloatArray, nx: FloatArray, ny: FloatArray) -> FloatArray:
    """The fit's rows, by column: ``(6, 2k, S)`` for ``(k, S)`` windows.

    Columns, for the coefficients ``(g, a, d, e, b / sqrt 2, c)`` of
    ``f = a x^2 + b xy + c y^2 + d x + e y + g``: ``1, x^2, x, y, sqrt 2 xy, y^2``.
    Rows: ``f(p_i)``, then ``grad f(p_i) x n_i`` (``grad f = (2ax + by + d, bx + 2cy +
    e)``) for each point.
    """
    k, count = x.shape
    rows = np.empty((6, 2 * k, count))
    f, g = rows[:, :k], rows[:, k:]
    f[0], g[0] = 1.0, 0.0
    np.multiply(x, x, out=f[1])
    np.multiply(x, ny, out=g[1])
    g[1] *= 2.0
    f[2], g[2] = x, ny
    f[3] = y
    np.negative(nx, out=g[3])
    np.multiply(x, y, out=f[4])
    f[4] *= ROOT2
    np.multiply(y, ny, out=g[4])
    g[4] -= x * nx
    g[4] *= ROOT2
    np.multiply(y, y, out=f[5])
    np.multiply(y, nx, out=g[5])
    g[5] *= -2.0
    return rows


class ConicFits(NamedTuple):
    """:func:`fit_conics` of ``S`` windows: ``coef`` (6, S) the coefficients ``(a, b, c,
    d, e, g)``, a unit vector in ``(a, b / sqrt 2, c, d, e, g)`` (of either sign);
    ``sv`` (6, S) the singular values of the rows, largest first."""

    coef: FloatArray
    sv: FloatArray


#: The smallest normal float: 2 / v for any v at least this is finite.
SMALLEST_NORMAL = float(np.finfo(np.float64).tiny)


def fit_conics(x: FloatArray, y: FloatArray, nx: FloatArray, ny: FloatArray) -> ConicFits:
    """Homogeneous algebraic conic fits to windows of points with normals [CJ VI].

    The right singular vector of the smallest singular value of :func:`design_rows`, by
    Householder QR and one-sided Jacobi on ``R^T`` (see the module docstring): exact for
    any conic through the points with those normals, the least-squares choice
    otherwise. Any frame will do; the sweeps are fewest with ``x`` along the chord of
    points 1 and 2 (the windows' ``B, C``).

    Parameters
    ----------
    x, y, nx, ny : (k, S) float
        The windows' ``k >= 3`` points (centred and scaled to unit size) and unit
        normals, by component.
    """
    count = x.shape[1]
    if count == 0:
        return ConicFits(np.zeros((6, 0)), np.zeros((6, 0)))
    w = _orthogonalise(_householder_r(design_rows(x, y, nx, ny)))
    norms = np.sqrt(_sum6(w * w))
    order = np.argsort(norms, axis=0, kind="stable")  # smallest first
    sv = np.take_along_axis(norms, order[::-1], axis=0)
    every = np.arange(count)
    u = w[order[0], :, every].T
    lost = sv[5] <= TINY
    u /= np.where(lost, 1.0, sv[5])
    if lost.any():
        at = np.flatnonzero(lost)
        u[:, at] = _complement(np.take(w, at, axis=-1), order[:, at], norms[:, at])
    g, a, d, e, b, c = u
    return ConicFits(np.array((a, ROOT2 * b, c, d, e, g)), sv)


def _householder_r(rows: FloatArray) -> FloatArray:
    """``R`` of ``rows = Q R``, (6, m, S) by column, as rows: ``r[i, j] = R_ij`` (6, 6,
    S); overwrites ``rows`` [Golub and Van Loan 5.2.2]."""
    k, _, count = rows.shape
    r = np.zeros((k, k, count))
    for j in range(k):
        x = rows[j, j:]
        size = np.sqrt(_sum_rows(x * x))
        alpha = np.where(x[0] < 0, size, -size)
        r[j, j] = alpha
        if j == k - 1:
            break
        # v = x - alpha e_1, with v . v = 2 |x| (|x| + |x_0|); a zero column reflects
        # nothing, and so does one whose v . v is subnormal (|x| < 1e-154 in a window of
        # unit size), for which 2 / (v . v) would overflow.
        vv = 2 * size * (size + np.abs(x[0]))
        x[0] -= alpha
        scaled = np.zeros(count)
        np.divide(2.0, vv, out=scaled, where=vv >= SMALLEST_NORMAL)
        for c in range(j + 1, k):
            column = rows[c, j:]
            column -= (_sum_rows(x * column) * scaled) * x
            r[j, c] = column[0]
    return r


def _orthogonalise(w: FloatArray) -> FloatArray:
    """The columns ``w[0..5]`` (6, 6, S) of each window turned until orthogonal.

    Sweeps of :func:`_sweep`, until every pair of a window's columns is orthogonal to
    ``ORTHOGONAL`` (tested before each sweep from the third on; the sweeps before
    never get there), at most ``MAX_SWEEPS``. Each window stops by its own test, so
    that its result does not depend on the others.
    """
    # No negative zeros (-0 + 0 = +0, and the rotations make none from others), so
    # that a pair that does not turn is swapped exactly, whatever its neighbours do.
    w += 0.0
    pieces, places = [], []  # the windows that have settled, and where they go
    index = np.arange(w.shape[-1])
    spare = np.empty_like(w)
    for sweep in range(MAX_SWEEPS):
        size2 = _sum6(w * w)  # (6, S): the squared column norms
        if sweep >= 2:
            settled = _orthogonal(w, size2)
            if settled.any():
                # (np.take: indexing the last axis would return it transposed, and slow)
                at, still = np.flatnonzero(settled), np.flatnonzero(~settled)
                pieces.append(np.take(w, at, axis=-1))
                places.append(index[at])
                if not len(still):
                    break
                w, size2, index = np.take(w, still, axis=-1), size2[:, still], index[still]
                spare = np.empty_like(w)
        # zeta overflows where one column is negligible (t = 0: no turn); where no pair
        # turns it may be 0 / 0, and is not used.
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            w, spare = _sweep(w, spare, size2)
    else:
        pieces.append(w)
        places.append(index)
    if len(pieces) == 1:
        return pieces[0]
    order = np.argsort(np.concatenate(places))
    return np.take(np.concatenate(pieces, axis=-1), order, axis=-1)


def _orthogonal(w: FloatArray, size2: FloatArray) -> np.ndarray:
    """Where every pair of the columns ``w`` (6, 6, S), of squared norms ``size2``,
    has a cosine of at most ``ORTHOGONAL``."""
    ok = np.ones(w.shape[-1], dtype=bool)
    for i in range(5):
        dots = _sum6(w[i][None] * w[i + 1 :])
        ok &= (dots * dots <= ORTHOGONAL * ORTHOGONAL * (size2[i] * size2[i + 1 :])).all(axis=0)
    return ok


def _sweep(w: FloatArray, out: FloatArray, size2: FloatArray) -> tuple[FloatArray, FloatArray]:
    """One sweep of rotations over the columns ``w`` (6, 6, S) of squared norms
    ``size2`` (6, S), round by round between ``w`` and ``out``: returns the result and
    the other buffer.

    Each rotation makes columns ``p, q`` orthogonal: with ``zeta = (|q|^2 - |p|^2) /
    (2 p . q)`` and ``t = sign(zeta) / (|zeta| + sqrt(1 + zeta^2))`` (the smaller
    angle), ``c = 1 / sqrt(1 + t^2)``, ``s = c t``: ``(c p - s q, s p + c q)``, whose
    squared norms are ``|p|^2 - t p . q`` and ``|q|^2 + t p . q``, carried so through
    the sweep [Golub and Van Loan 8.5.2, 8.6.3]. Pairs whose cosine is at most
    ``ORTHOGONAL`` are only swapped.
    """
    count = w.shape[-1]
    size2_out = np.empty_like(size2)
    prod = np.empty((3, 2, 6, count))  # work space: products, then the q terms
    coef = np.empty((2, 3, 2, 1, count))  # the rotations' (s, c) and (c, -s)
    for lo, hi in _ROUNDS:
        n = (hi - lo) // 2
        pairs, dest = w[lo:hi].reshape(n, 2, 6, count), out[lo:hi].reshape(n, 2, 6, count)
        norms = size2[lo:hi].reshape(n, 2, count)
        norms_dest = size2_out[lo:hi].reshape(n, 2, count)
        if lo:  # slots 0 and 5 sit this round out
            out[0], out[5], size2_out[0], size2_out[5] = w[0], w[5], size2[0], size2[5]
        p, q = pairs[:, 0], pairs[:, 1]
        alpha, beta = norms[:, 0], norms[:, 1]
        gamma = _sum6(np.multiply(p, q, out=prod[:n, 0]))
        rotate = gamma * gamma > ORTHOGONAL * ORTHOGONAL * (alpha * beta)
        if rotate.any():
            zeta = (beta - alpha) / (gamma + gamma)
            t = np.abs(zeta)
            t += np.sqrt(zeta * zeta + 1.0)
            np.divide(1.0, t, out=t)
            t = np.where(rotate, np.copysign(t, zeta), 0.0)
            along, across = coef[0, :n], coef[1, :n]
            c, s = along[:, 1, 0], along[:, 0, 0]
            np.divide(1.0, np.sqrt(t * t + 1.0), out=c)
            np.multiply(c, t, out=s)
            across[:, 0, 0] = c
            np.negative(s, out=across[:, 1, 0])
            # Back swapped: p's slot takes s p + c q, q's slot c p - s q. Where t = 0
            # (c = 1, s = +0) that is the plain swap, bit for bit: w has no -0.
            np.multiply(along, p[:, None], out=dest)
            dest += np.multiply(across, q[:, None], out=prod[:n])
            turn = t * gamma
            np.add(beta, turn, out=norms_dest[:, 0])
            np.subtract(alpha, turn, out=norms_dest[:, 1])
        else:
            dest[:, 0], dest[:, 1] = q, p
            norms_dest[:, 0], norms_dest[:, 1] = beta, alpha
        w, out = out, w
        size2, size2_out = size2_out, size2
    return w, out


def _complement(w: FloatArray, order: np.ndarray, norms: FloatArray) -> FloatArray:
    """Unit vectors (6, n) orthogonal to the five largest of the orthogonal columns
    ``w`` (6, 6, n): from the unit axis least in their span, Gram-Schmidt twice."""
    n = w.shape[-1]
    every = np.arange(n)
    basis = []
    for k in range(1, 6):
        size = norms[order[k], every]
        column = w[order[k], :, every].T
        basis.append(np.divide(column, size, out=np.zeros_like(column), where=size > TINY))
    inside = _sum_rows(np.array([b * b for b in basis]))  # (6, n): each axis's share
    z = np.zeros((6, n))
    z[np.argmin(inside, axis=0), every] = 1.0
    for _ in range(2):
        for b in basis:
            z -= _sum_rows(b * z) * b
    return z / np.sqrt(_sum_rows(z * z))


class _Window(NamedTuple):
    """The windows ``A, B, C, D`` of spans ``B -> C`` in their local frame.

    ``x, y, nx, ny`` (4, S): the points centred on their mean ``(cx, cy)``, divided by
    ``scale`` (their largest distance from it; ``divisor`` is 1 where that is zero) and
    turned by ``(cs, sn)`` (the chord's direction) so that the chord runs along ``+x``,
    and the normals turned alike; ``(xm, ym)`` the chord's midpoint there, ``(mx, my)``
    unturned, ``chord`` its length; ``s_circle`` the circle-fit point's offset along the
    bisector (``+y``), ``fit`` where a fit is needed (points spread, a chord above
    ``TINY``, not on one circle).
    """

    x: FloatArray
    y: FloatArray
    nx: FloatArray
    ny: FloatArray
    cx: FloatArray
    cy: FloatArray
    divisor: FloatArray
    cs: FloatArray
    sn: FloatArray
    xm: FloatArray
    ym: FloatArray
    mx: FloatArray
    my: FloatArray
    chord: FloatArray
    s_circle: FloatArray
    fit: np.ndarray

    @classmethod
    def build(
        cls, p: FloatArray, normals: FloatArray, window: np.ndarray, q_circle: FloatArray
    ) -> _Window:
        """The windows ``window`` (4, S) of points ``p`` with ``normals``, whose spans'
        circle-fit points are ``q_circle`` (S, 2)."""
        x, y = p[:, 0][window], p[:, 1][window]
        nx, ny = normals[:, 0][window], normals[:, 1][window]
        cx = (((x[0] + x[1]) + x[2]) + x[3]) / 4
        cy = (((y[0] + y[1]) + y[2]) + y[3]) / 4
        x -= cx
        y -= cy
        # The largest distance from the centre, without squaring huge or tiny values.
        big = np.maximum(np.abs(x), np.abs(y)).max(axis=0)
        unit = np.where(big > 0, big, 1.0)
        xs, ys = x / unit, y / unit
        scale = big * np.sqrt((xs * xs + ys * ys).max(axis=0))
        # zero only where the window's points coincide (possible after the gate, e.g.
        # when refine's pre-scaling flushes a tiny polyline to zero)
        spread = scale > 0
        divisor = np.where(spread, scale, 1.0)
        x /= divisor
        y /= divisor
        dx, dy = x[2] - x[1], y[2] - y[1]
        chord = np.sqrt(dx * dx + dy * dy)  # at most 2
        usable = spread & (chord > TINY)
        length = np.where(usable, chord, 1.0)
        cs, sn = np.where(usable, dx / length, 1.0), np.where(usable, dy / length, 0.0)
        mx, my = 0.5 * (x[1] + x[2]), 0.5 * (y[1] + y[2])
        x, y = cs * x + sn * y, cs * y - sn * x
        nx, ny = cs * nx + sn * ny, cs * ny - sn * nx
        xm, ym = 0.5 * (x[1] + x[2]), 0.5 * (y[1] + y[2])
        lx, ly = (q_circle[:, 0] - cx) / divisor, (q_circle[:, 1] - cy) / divisor
        s_circle = (cs * ly - sn * lx) - ym
        fit = usable & ~_on_circle(x, y, nx, ny, chord)
        return cls(
            x, y, nx, ny, cx, cy, divisor, cs, sn, xm, ym, mx, my, chord, s_circle, fit
        )  # fmt: skip

    def take(self, index: np.ndarray) -> _Window:
        """The windows ``index`` (the last axis of every array, kept contiguous)."""
        return _Window(*(np.take(field, index, axis=-1) for field in self))


def _on_circle(
    x: FloatArray, y: FloatArray, nx: FloatArray, ny: FloatArray, chord: FloatArray
) -> np.ndarray:
    """Windows ``A, B, C, D`` (the chord's frame, (4, S)) on one circle.

    The circle (or line) through ``B`` and ``C`` with normal ``n_B`` at ``B`` is
    ``g(X) = k |X - B|^2 - 2 n_B . (X - B) = 0`` with ``k = 2 n_B . (C - B) / |C - B|^2``
    (its curvature, finite even when straight; ``C - B`` runs along ``+x``); ``|grad
    g| = 2`` on it. A window is on it when ``g(A), g(D)`` and the cross products of
    ``grad g`` with ``n_A, n_C, n_D`` are all within ``ON_CIRCLE``.
    """
    usable = chord > TINY
    k = np.zeros_like(chord)
    np.divide(2 * nx[1], chord, out=k, where=usable)
    # At B itself both g and the cross product are exactly zero: only A, C, D count.
    near = usable
    for i in (0, 2, 3):
        rx, ry = x[i] - x[1], y[i] - y[1]
        g = k * (rx * rx + ry * ry) - 2 * (nx[1] * rx + ny[1] * ry)
        cross = (2 * k * rx - 2 * nx[1]) * ny[i] - (2 * k * ry - 2 * ny[1]) * nx[i]
        near &= (np.abs(g) <= ON_CIRCLE) & (np.abs(cross) <= 2 * ON_CIRCLE)
    return near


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


def conic_points(
    p: FloatArray,
    normals: FloatArray,
    window: np.ndarray,
    q_circle: FloatArray,
    nq_circle: FloatArray,
    fraction: float,
) -> tuple[FloatArray, FloatArray]:
    """The new points and normals of spans with windows ``window`` (4, S): ``A, B, C,
    D``, given their circle-fit points and normals, and the sagitta band ``fraction``.

    By blocks of ``BLOCK`` windows: each window's frame, :func:`fit_conics` where a fit
    is needed, the root on the bisector and the guards [docs/mathematics.md 3.2].
    """
    q, nq = q_circle.copy(), nq_circle.copy()
    for lo in range(0, window.shape[1], BLOCK):
        part = slice(lo, lo + BLOCK)
        every = _Window.build(p, normals, window[:, part], q_circle[part])
        at = np.flatnonzero(every.fit)
        if not len(at):
            continue
        win = every.take(at)
        (a, b, c, d, e, g), sv = fit_conics(win.x, win.y, win.nx, win.ny)
        xm, ym = win.xm, win.ym
        # f(xm, ym + s) = alpha s^2 + beta s + gamma on the bisector.
        alpha = c
        beta = b * xm + 2 * c * ym + e
        gamma = a * xm * xm + b * xm * ym + c * ym * ym + d * xm + e * ym + g
        s, root = _nearest_root(alpha, beta, gamma)
        determined = sv[4] > UNDETERMINED * sv[0]
        exact = sv[5] <= CONSISTENT * sv[4]
        band = fraction * np.abs(win.s_circle)
        ok = determined & root & (np.abs(s) <= win.chord)
        ok &= exact | (np.abs(s - win.s_circle) <= band)
        # The gradient at the root, turned back to the window's frame.
        ys = ym + s
        gx, gy = 2 * a * xm + b * ys + d, b * xm + 2 * c * ys + e
        gx, gy = win.cs * gx - win.sn * gy, win.sn * gx + win.cs * gy
        size = np.sqrt(gx * gx + gy * gy)
        spans = lo + at[ok]
        size, gx, gy, s = size[ok], gx[ok], gy[ok], s[ok]
        cs, sn, mx, my = win.cs[ok], win.sn[ok], win.mx[ok], win.my[ok]
        q[spans, 0] = win.cx[ok] + win.divisor[ok] * (mx - s * sn)
        q[spans, 1] = win.cy[ok] + win.divisor[ok] * (my + s * cs)
        turn = np.where(gx * nq_circle[spans, 0] + gy * nq_circle[spans, 1] < 0, -1.0, 1.0)
        has = size > 0  # else the circle-fit normal stays
        turn /= np.where(has, size, 1.0)
        nq[spans[has], 0], nq[spans[has], 1] = (turn * gx)[has], (turn * gy)[has]
    return q, nq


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
        a, d = topo.prev[b], topo.nxt[c]
        q, nq = fit_points(p[b], p[c], normals[b], normals[c])
        # Spans with four distinct window points (open end spans and closed triangles
        # keep the circle-fit point).
        inner = np.flatnonzero((a >= 0) & (d >= 0) & (a != c) & (d != b))
        if len(inner):
            window = np.stack((a[inner], b[inner], c[inner], d[inner]))
            fraction = float(self.values["sagitta_fraction"])
            q[inner], nq[inner] = conic_points(p, normals, window, q[inner], nq[inner], fraction)
        points, offsets = topo.interleave(p, q)
        out_normals, _ = topo.interleave(normals, nq)
        return Batch(points, offsets, batch.closed, out_normals)
