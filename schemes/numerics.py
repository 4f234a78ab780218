"""Elementary functions and small linear algebra with the same bits on every CPU.

The outputs of circlesub are golden files, compared byte for byte on other machines.
Three common tools give results that depend on the CPU they run on:

- numpy's transcendental ufuncs (``arctan2``, ``arccos``, ``exp``, ``log``, ``power``,
  ``tan`` ...) run Intel's SVML on AVX-512 machines and the C library elsewhere;
- the C library itself (glibc's libm: ``sin``, ``cos``, ``atan``, ``exp``, ``log``,
  ``pow``, which numpy's ``sin``/``cos`` and Python's :mod:`math` call) picks FMA
  variants by CPU;
- BLAS and LAPACK (``@``, ``np.dot``, ``np.linalg``) pick kernels by CPU and thread count.

Their results differ in the last bits, which the subdivision steps can carry into the
printed digits. The functions here use only the IEEE-754 basic operations (``+ - * /``
and ``sqrt``, correctly rounded on every CPU) in a fixed order, elementwise over whole
arrays, so they give the same bits everywhere.

Angles are in *turns* (a full circle is 1) or degrees, never radians: reducing a turn
to its quarter (``t - rint(4 t) / 4``) is exact, so quarter, half and whole turns come
out exactly (``cos_sin_degrees(90)`` is ``(0, 1)``), and no multiple of pi needs to be
split to reduce an argument. On the reduced range the functions are their Taylor
series (exact rational coefficients) to beyond double precision, evaluated by Horner's
rule: each is within a few units in the last place (ulp) of the true value
(``tests/schemes/test_numerics.py`` checks 4 ulp against 40-digit references).
"""

from __future__ import annotations

from math import factorial, sqrt

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: 2 pi, correctly rounded.
TAU = 6.283185307179586
#: ln 2 in two parts: the first has 32 significant bits, so ``k * LN2_HI`` is exact for
#: the exponents ``|k| < 2**21`` of doubles (the exp and log reductions).
LN2_HI = 0.6931471803691238
LN2_LO = 1.9082149292705877e-10
_TAN_PI_8 = sqrt(2.0) - 1.0  # sqrt is correctly rounded everywhere

# Taylor coefficients: sin r = r (1 + sum S_k r^2k), cos r = 1 + sum C_k r^2k, for
# |r| <= pi/4 the first omitted terms are below 1e-19; atan u = u (1 + sum A_k u^2k),
# for |u| <= tan(pi/8) below 5e-18; exp r, |r| <= ln2 / 2, below 5e-18; atanh s,
# |s| <= 3 - 2 sqrt 2, below 3e-18.
_SIN = tuple((-1) ** k / factorial(2 * k + 1) for k in range(1, 9))
_COS = tuple((-1) ** k / factorial(2 * k) for k in range(1, 10))
_ATAN = tuple((-1) ** k / (2 * k + 1) for k in range(1, 23))
_EXP = tuple(1 / factorial(k) for k in range(14))
_ATANH = tuple(1 / (2 * k + 1) for k in range(1, 12))


def _horner(coefficients: tuple[float, ...], x: FloatArray) -> FloatArray:
    """``sum c_k x^(k+1)`` for the coefficients ``c_0, c_1, ...`` (Horner's rule)."""
    acc = np.full_like(x, coefficients[-1])
    for c in coefficients[-2::-1]:
        acc = acc * x + c
    return acc * x


def _floats(x: ArrayLike) -> FloatArray:
    return np.asarray(x, dtype=np.float64)


def cos_sin_turns(t: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """``cos`` and ``sin`` of the angle ``t`` turns (``2 pi t`` radians).

    Exact at multiples of a quarter turn; elsewhere within 2 ulp of the true values
    for ``|t| < 2**50`` (the quarter-turn reduction is exact).
    """
    t = _floats(t)
    quarter = np.rint(4.0 * t)
    return _cos_sin_reduced((t - 0.25 * quarter) * TAU, quarter)  # exact subtraction


def cos_sin_degrees(d: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """``cos`` and ``sin`` of ``d`` degrees; exact at multiples of 90 degrees."""
    d = np.fmod(_floats(d), 360.0)  # exact
    quarter = np.rint(d / 90.0)
    return _cos_sin_reduced((d - 90.0 * quarter) * (TAU / 360.0), quarter)  # exact subtraction


def _cos_sin_reduced(r: FloatArray, quarter: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``cos`` and ``sin`` of ``r + quarter pi / 2`` radians, ``|r| <= pi / 4`` and
    ``quarter`` integral."""
    w = r * r
    s = r + r * _horner(_SIN, w)
    c = 1.0 + _horner(_COS, w)
    q = (quarter % 4.0).astype(np.intp)  # the remainder of an integral float is exact
    sin = np.choose(q, [s, c, -s, -c])
    cos = np.choose(q, [c, -s, -c, s])
    return cos + 0.0, sin + 0.0  # + 0.0: no negative zeros


def tan_degrees(d: ArrayLike) -> FloatArray:
    """``tan`` of ``d`` degrees (infinite at odd multiples of 90)."""
    cos, sin = cos_sin_degrees(d)
    with np.errstate(divide="ignore"):
        return sin / cos


def atan2_turns(y: ArrayLike, x: ArrayLike) -> FloatArray:
    """The angle of ``(x, y)`` in turns, in ``[-1/2, 1/2]``, as ``atan2(y, x) / 2 pi``.

    Signs of zero as C's ``atan2``: ``(x < 0, y = -0)`` gives -1/2. Within 3 ulp, or
    2e-17 turns absolute near the axes.
    """
    x, y = np.broadcast_arrays(_floats(x), _floats(y))
    ax, ay = np.abs(x), np.abs(y)
    steep = ay > ax
    top, bottom = np.where(steep, ax, ay), np.where(steep, ay, ax)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(bottom > 0, top / bottom, 0.0)  # in [0, 1]
    far = ratio > _TAN_PI_8  # atan(t) = pi/4 + atan((t - 1)/(t + 1))
    u = np.where(far, (ratio - 1.0) / (ratio + 1.0), ratio)
    a = (u + u * _horner(_ATAN, u * u)) / TAU + np.where(far, 0.125, 0.0)
    a = np.where(steep, 0.25 - a, a)
    a = np.where(np.signbit(x), 0.5 - a, a)
    return np.where(np.signbit(y), -a, a)


def acos_turns(c: ArrayLike) -> FloatArray:
    """``arccos(c)`` in turns, in ``[0, 1/2]``, for ``-1 <= c <= 1`` (clipped)."""
    c = np.clip(_floats(c), -1.0, 1.0)
    return atan2_turns(np.sqrt((1.0 - c) * (1.0 + c)), c)


def exp(x: ArrayLike) -> FloatArray:
    """``e**x`` of finite ``x`` (inf above about 709.78, 0 below about -745), within 2 ulp."""
    x = _floats(x)
    k = np.rint(x / (LN2_HI + LN2_LO))
    k = np.clip(k, -1100.0, 1100.0)  # beyond it the result is 0 or inf anyway
    r = (x - k * LN2_HI) - k * LN2_LO  # |r| <= ln2 / 2
    p = 1.0 + _horner(_EXP[1:], r)
    with np.errstate(over="ignore", under="ignore"):
        return np.ldexp(p, k.astype(np.intp))  # exact scaling by 2**k


def log(x: ArrayLike) -> FloatArray:
    """Natural logarithm of ``x > 0`` (NaN below 0, -inf at 0), within 2 ulp."""
    x = _floats(x)
    m, e = np.frexp(x)  # x = m 2**e, m in [1/2, 1), exactly
    low = m < 0.7071067811865476  # m in [sqrt(1/2), sqrt 2)
    m = np.where(low, 2.0 * m, m)
    k = (e - low).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):  # 0, inf, < 0: set below
        s = (m - 1.0) / (m + 1.0)  # |s| <= 3 - 2 sqrt 2; log m = 2 atanh s
        log_m = 2.0 * (s + s * _horner(_ATANH, s * s))
        out = k * LN2_HI + (log_m + k * LN2_LO)
    out = np.where(x == 0, -np.inf, out)
    out = np.where(np.isinf(x) & (x > 0), np.inf, out)
    return np.where(x < 0, np.nan, out)


def exponent10(x: float) -> int:
    """``floor(log10(|x|))`` of a finite non-zero ``x``, exactly: the exponent of its
    decimal digits (18 significant digits cannot round a double up to a power of ten)."""
    return int(f"{x:.17e}".partition("e")[2])


# ----------------------------------------------------------------- vectors and matrices


def dot(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Dot products along the last axis, summed in index order."""
    a, b = _floats(a), _floats(b)
    out = a[..., 0] * b[..., 0]
    for i in range(1, a.shape[-1]):
        out = out + a[..., i] * b[..., i]
    return out


def norm(v: ArrayLike) -> FloatArray:
    """Euclidean lengths along the last axis (``sqrt`` of :func:`dot`)."""
    v = _floats(v)
    return np.sqrt(dot(v, v))


def hypot(x: ArrayLike, y: ArrayLike) -> FloatArray:
    """``sqrt(x**2 + y**2)`` without overflow or underflow in the squares: both scaled by
    the power of two of the larger (exact), as C's ``hypot`` but in basic operations."""
    x, y = np.broadcast_arrays(_floats(x), _floats(y))
    _, e = np.frexp(np.maximum(np.abs(x), np.abs(y)))
    with np.errstate(over="ignore", under="ignore"):
        sx, sy = np.ldexp(x, -e), np.ldexp(y, -e)
        return np.ldexp(np.sqrt(sx * sx + sy * sy), e)


def segment_foot(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Where the perpendicular from each point ``p`` meets the segment ``a b``, as its
    parameter along it (0 at ``a``, 1 at ``b``), clamped to the segment (0 where
    ``a = b``); broadcast along the leading axes."""
    p, a, b = _floats(p), _floats(a), _floats(b)
    return _foot(p - a, b - a)


def _foot(pa: FloatArray, ab: FloatArray) -> FloatArray:
    den = dot(ab, ab)
    along = dot(pa, ab)
    t = np.divide(along, den, out=np.zeros_like(along), where=den > 0)
    return np.clip(t, 0.0, 1.0)


def segment_distance(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Distance of each point ``p`` from the segment ``a b`` (broadcast along the leading
    axes; from ``a`` where ``a = b``): to its foot on the segment (:func:`segment_foot`)."""
    p, a, b = _floats(p), _floats(a), _floats(b)
    ab = b - a
    return norm(p - (a + _foot(p - a, ab)[..., None] * ab))


def unit(v: ArrayLike) -> FloatArray:
    """``v`` scaled to unit length along the last axis (zero vectors stay zero)."""
    v = _floats(v)
    length = norm(v)[..., None]
    return np.divide(v, length, out=np.zeros_like(v), where=length > 0)


def matmul(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """``a @ b`` for ``a`` (..., n, k) and ``b`` (..., k, m) (stacks broadcast), summed
    over ``k`` in index order.

    For the small products of the readers and fits (affine matrices, Bernstein weights
    times control points, the fit's 5x5 blocks); not a replacement for BLAS on large
    matrices.
    """
    a, b = _floats(a), _floats(b)
    out = a[..., :, :1] * b[..., :1, :]
    for i in range(1, a.shape[-1]):
        out = out + a[..., :, i : i + 1] * b[..., i : i + 1, :]
    return out


def affine(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """The product ``a b`` of two 3x3 affine matrices (last rows ``0 0 1``), exactly as
    the composition of the maps is written: every entry one or two products summed."""
    a, b = _floats(a), _floats(b)
    out = np.zeros((3, 3))
    for i in range(2):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j]
        out[i, 2] += a[i, 2]
    out[2, 2] = 1.0
    return out


_IDENTITY = np.eye(3)[:2].tobytes()


def apply_affine(m: ArrayLike, points: ArrayLike) -> FloatArray:
    """``points`` (n, 2) mapped by the 3x3 affine matrix ``m``.

    Under the identity (its zeros all ``+0.0``) finite points map to ``p + 0.0``, the same
    bits as ``1 x + 0 y + 0`` (a ``-0.0`` becomes ``+0.0`` either way); most drawings have
    no transform, and this skips the products (a tenth of reading 50,000 small paths).
    """
    m, p = _floats(m), _floats(points)
    if m[:2].tobytes() == _IDENTITY:
        out = p[:, :2] + 0.0
        if np.isfinite(out).all():
            return out
    x, y = p[:, 0], p[:, 1]
    return np.column_stack(
        [m[0, 0] * x + m[0, 1] * y + m[0, 2], m[1, 0] * x + m[1, 1] * y + m[1, 2]]
    )


def invert_affine(m: ArrayLike) -> FloatArray:
    """The inverse of a 3x3 affine matrix (its 2x2 part inverted by the adjugate)."""
    m = _floats(m)
    a, c, e = m[0]
    b, d, f = m[1]
    det = a * d - b * c
    inv = np.array([[d, -c, 0.0], [-b, a, 0.0], [0.0, 0.0, det]]) / det
    inv[0, 2] = -(inv[0, 0] * e + inv[0, 1] * f)
    inv[1, 2] = -(inv[1, 0] * e + inv[1, 1] * f)
    inv[2, 2] = 1.0
    return inv


def singular_values_2x2(m: ArrayLike) -> tuple[float, float]:
    """The singular values (largest first) of the 2x2 matrix ``[[a, c], [b, d]]``.

    In closed form: ``sqrt(E^2 + H^2) +- sqrt(F^2 + G^2)`` with ``E, F = (a +- d) / 2``
    and ``G, H = (b +- c) / 2`` (the matrix is a rotation-scaling ``(E, H)`` plus a
    reflection-scaling ``(F, G)``).
    """
    m = _floats(m)
    a, c, b, d = float(m[0, 0]), float(m[0, 1]), float(m[1, 0]), float(m[1, 1])
    q = sqrt(((a + d) / 2) * ((a + d) / 2) + ((c - b) / 2) * ((c - b) / 2))
    r = sqrt(((a - d) / 2) * ((a - d) / 2) + ((c + b) / 2) * ((c + b) / 2))
    return q + r, abs(q - r)


def solve_batched(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """The solutions of many small square systems ``a[i] x[i] = b[i]`` (``a`` (B, n, n),
    ``b`` (B, n) or (B, n, m)), by Gaussian elimination with partial pivoting, each step
    whole-array across the batch. A singular system (a zero pivot) gives NaN rows."""
    m = np.array(a, dtype=np.float64)
    x = np.array(b, dtype=np.float64)
    vector = x.ndim == 2
    if vector:
        x = x[..., None]
    count, n = m.shape[0], m.shape[1]
    rows = np.arange(count)
    for k in range(n):
        p = k + np.argmax(np.abs(m[:, k:, k]), axis=1)
        swap = p != k
        if swap.any():
            i = rows[swap]
            m[i, k], m[i, p[swap]] = m[i, p[swap]].copy(), m[i, k].copy()
            x[i, k], x[i, p[swap]] = x[i, p[swap]].copy(), x[i, k].copy()
        pivot = m[:, k, k]
        with np.errstate(invalid="ignore", divide="ignore"):
            factor = m[:, k + 1 :, k] / pivot[:, None]
        m[:, k + 1 :, k:] -= factor[:, :, None] * m[:, None, k, k:]
        x[:, k + 1 :] -= factor[:, :, None] * x[:, None, k]
    with np.errstate(invalid="ignore", divide="ignore"):
        for k in range(n - 1, -1, -1):
            rest = (m[:, k, k + 1 :, None] * x[:, k + 1 :]).sum(axis=1)
            x[:, k] = (x[:, k] - rest) / m[:, k, k, None]
    return x[..., 0] if vector else x
