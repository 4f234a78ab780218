"""Measurements on polylines: discrete curvature, arc length, the artifact analysis.

Whole-array functions over a ragged :class:`~circlesub.schemes.batch.Batch` (docs/mathematics.md
sections 5 and 6). Every function here is total on finite input: no warning, no
exception from the arithmetic, at any scale from the subnormals to ``1.8e308``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from circlesub.schemes.batch import Batch, FloatArray, IntArray
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.numerics import cos_sin_turns, exp, log
from circlesub.schemes.refine import refine
from circlesub.schemes.registry import Scheme, get_scheme
from circlesub.schemes.stencil import cross_c, nonzero, norm_c, pow2_exponents, scale_pow2

#: Turns with ``|sin| <= ROUNDING_TURN (1/|a| + 1/|b|)`` (edges in polyline-scaled
#: units) are rounding noise on a straight line, and count as 0.
ROUNDING_TURN = 4 * float(np.finfo(np.float64).eps)
#: The largest float: what a curvature or length beyond the float range saturates to.
_BIG = float(np.finfo(np.float64).max)


def _scaled(batch: Batch) -> tuple[FloatArray, IntArray]:
    """Points component-major ``(d, N)``, each polyline scaled by a power of two into
    [-1, 1] (exact), and the exponent of each point's polyline."""
    p = np.asarray(batch.points, dtype=np.float64)
    per_polyline = pow2_exponents(p, batch.offsets)
    if len(per_polyline) == 1:
        return scale_pow2(p, -per_polyline[0]).T.copy(), per_polyline[0]
    exponent = per_polyline[batch.topology.seg]
    return scale_pow2(p, -exponent).T.copy(), exponent


def _saturate_ldexp(x: FloatArray, exponent: IntArray) -> FloatArray:
    """``x * 2**exponent``, a result beyond the float range clipped to the largest float."""
    with np.errstate(over="ignore"):
        out = np.ldexp(x, exponent)
    if np.isinf(out).any():
        np.clip(out, -_BIG, _BIG, out=out)
    return out


def curvature(batch: Batch) -> FloatArray:
    """Discrete three-point curvature at every point of every polyline.

    The curvature of the circle through a point and its two neighbours (docs/mathematics.md
    section 5; twice the norm of the curvature axis ``V_B`` of [SD], docs/mathematics.md 2):

        kappa = 2 |a x b| / (|a| |b| |a + b|)

    with ``a``, ``b`` the incoming and outgoing edges, computed as
    ``2 |u x v| / |C - A|`` with unit edges ``u``, ``v`` and the chord ``C - A``, in
    coordinates scaled per polyline by a power of two into [-1, 1] (exact, scale
    invariant; lengths too short for their squares are redone at a larger scale).

    Parameters
    ----------
    batch : Batch
        Any polylines, 2D or 3D, open or closed; not validated (duplicate points are
        allowed, see below).

    Returns
    -------
    (N,) float
        Signed in 2D (positive where the polyline turns left, i.e. counter-clockwise),
        unsigned (>= 0) in 3D. NaN means *undefined*: exactly at the first and last
        point of open polylines (and at a lone point of an open polyline), which have
        no two neighbours. Everywhere else the value is finite:

        - a zero-length edge (a point repeated) or a cusp (``C == A``, a 180-degree
          turn back along the same edge) has no unique three-point circle; these
          give 0, the convention of the core's curvature axis
          (:func:`circlesub.schemes.circle4.vertex_axes`: zero-length edges have no direction,
          cusps have ``V = 0``). So do closed polylines of one or two points.
        - a turn below the rounding level of the coordinates (collinear points, as
          rounded) gives exactly 0, so that straight runs have no meaningless radius;
        - a curvature beyond the float range (three distinct points closer than
          about 1e-308) saturates to the largest float, ``+-1.8e308``.

    Examples
    --------
    >>> import numpy as np
    >>> from circlesub.schemes import Batch, curvature
    >>> t = np.linspace(0, 1, 5)
    >>> arc = Batch.from_polylines([2 * np.column_stack([np.cos(t), np.sin(t)])])
    >>> curvature(arc).round(12).tolist()
    [nan, 0.5, 0.5, 0.5, nan]
    """
    if len(batch.points) == 0:
        return np.zeros(0)
    pts, exponent, u, la = _edges(batch)
    return _curvature(batch, pts, exponent, u, la)


def arc_length(batch: Batch) -> FloatArray:
    """Cumulative chord length along each polyline (docs/mathematics.md section 5).

    Parameters
    ----------
    batch : Batch
        Any polylines; zero-length edges simply add 0.

    Returns
    -------
    (N,) float
        At each point, the sum of the edge lengths from its polyline's first point
        (0 there) up to it, summed in order within each polyline exactly as
        ``np.cumsum`` of that polyline alone would (no leakage between polylines).
        On closed polylines the closing edge (last point back to the first) is not
        included. Edge lengths are computed in scaled coordinates (no overflow or
        underflow in the squares); a total beyond the float range saturates to the
        largest float.

    Examples
    --------
    >>> from circlesub.schemes import Batch, arc_length
    >>> arc_length(Batch.from_polylines([[[0, 0], [3, 4], [3, 5]]])).tolist()
    [0.0, 5.0, 6.0]
    """
    if len(batch.points) == 0:
        return np.zeros(0)
    _, exponent, _, la = _edges(batch)
    return _arc_length(batch, exponent, la)


def arc_length_and_curvature(batch: Batch) -> tuple[FloatArray, FloatArray]:
    """:func:`arc_length` and :func:`curvature` of ``batch``, the same values bit for bit,
    from one set of scaled points, edges and edge lengths (both need them).

    Examples
    --------
    >>> from circlesub.schemes import Batch, arc_length_and_curvature
    >>> s, kappa = arc_length_and_curvature(Batch.from_polylines([[[0, 0], [1, 1], [2, 0]]]))
    >>> s.round(6).tolist(), kappa.round(6).tolist()
    ([0.0, 1.414214, 2.828427], [nan, -1.0, nan])
    """
    if len(batch.points) == 0:
        return np.zeros(0), np.zeros(0)
    pts, exponent, u, la = _edges(batch)
    kappa = _curvature(batch, pts, exponent, u, la)  # before _arc_length zeroes la's firsts
    return _arc_length(batch, exponent, la), kappa


def _edges(batch: Batch) -> tuple[FloatArray, IntArray, FloatArray, FloatArray]:
    """Scaled points ``(d, N)`` (:func:`_scaled`), their exponents, the edge ``u``
    arriving at each point (``p_i - p_{i-1}``, cyclic on closed polylines, 0 at the
    first point of an open one) and its length.

    The differences of neighbours are taken from slices of the points (no shifted
    copy); only each polyline's first point is fixed up afterwards.
    """
    pts, exponent = _scaled(batch)
    first, last, _, _ = batch.topology._wrap
    u = np.empty_like(pts)
    np.subtract(pts[:, 1:], pts[:, :-1], out=u[:, 1:])
    closed = batch.closed[batch.sizes > 0]
    u[:, first] = np.where(closed, pts[:, first] - pts[:, last], 0.0)
    return pts, exponent, u, norm_c(u)


def _curvature(
    batch: Batch, pts: FloatArray, exponent: IntArray, u: FloatArray, la: FloatArray
) -> FloatArray:
    """:func:`curvature` from :func:`_edges` (``u`` is divided by its length in place).

    With ``v_i = u_{i+1}`` the edge leaving point ``i`` (read from the next column,
    the wrap of closed polylines fixed up), this is ``2 |u x v| / |C - A|`` of
    :func:`curvature` exactly: every quantity is the same operation on the same
    operands, so the same bits.  At the ends of open polylines (NaN in the result)
    the values are not needed, only finite.
    """
    first, last, wrap_next, wrap_prev = batch.topology._wrap
    la = nonzero(la)
    u /= la
    # The sine of the turning angle between u_i and v_i = u_{i+1}: signed in 2D.
    turn = np.empty(pts.shape[1])
    if len(pts) == 2:
        np.subtract(u[0, :-1] * u[1, 1:], u[1, :-1] * u[0, 1:], out=turn[:-1])
        a, b = u[:, last], u[:, wrap_next]
        turn[last] = a[0] * b[1] - a[1] * b[0]
    else:
        cross = np.empty_like(pts)
        cross[:, :-1] = cross_c(u[:, :-1], u[:, 1:])
        cross[:, last] = cross_c(u[:, last], u[:, wrap_next])
        turn = norm_c(cross)
    # Below the rounding level of the coordinates (an edge's direction is known only
    # to about eps / its length) a turn is noise: call it straight.
    with np.errstate(over="ignore", divide="ignore"):  # a subnormal edge: all noise
        inverse = 1.0 / la
        bound = np.empty_like(inverse)
        np.add(inverse[:-1], inverse[1:], out=bound[:-1])
        bound[last] = inverse[last] + inverse[wrap_next]
    bound *= ROUNDING_TURN
    turn[np.abs(turn) <= bound] = 0.0
    # The chord C - A from the point before to the point after.
    chord = np.empty_like(pts)
    np.subtract(pts[:, 2:], pts[:, :-2], out=chord[:, 1:-1])
    single = last == first
    chord[:, first] = pts[:, np.where(single, first, first + 1)] - pts[:, wrap_prev]
    chord[:, last] = pts[:, wrap_next] - pts[:, np.where(single, last, last - 1)]
    # chord == 0 only on a cusp (u == -v, turn == 0) or a lone point: give 0 there.
    with np.errstate(over="ignore"):
        turn *= 2.0
        turn /= nonzero(norm_c(chord))
    kappa = _saturate_ldexp(turn, -exponent)  # kappa scales as 1/length
    opened = ~batch.closed & (batch.sizes > 0)
    kappa[batch.topology.first[opened]] = np.nan
    kappa[batch.topology.last[opened]] = np.nan
    return kappa


def _arc_length(batch: Batch, exponent: IntArray, la: FloatArray) -> FloatArray:
    """:func:`arc_length` from :func:`_edges`' edge lengths (zeroed in place at the firsts)."""
    la[batch.topology.first[batch.sizes > 0]] = 0.0
    return _saturate_ldexp(_segmented_cumsum(la, batch.offsets), exponent)


def _segmented_cumsum(x: FloatArray, offsets: IntArray) -> FloatArray:
    """Prefix sums of ``x`` restarted at each polyline, each as ``np.cumsum`` would.

    Polylines are grouped by size class (powers of two), padded to a rectangle per
    class and summed along the rows: a few whole-array passes, at most twice the
    data, and no polyline's sum leaks into (or cancels against) another's.
    """
    sizes = np.diff(offsets)
    out = np.empty_like(x)
    if len(sizes) == 1:
        return np.cumsum(x, out=out)
    mantissa, exponent = np.frexp(np.maximum(sizes, 1))  # exact: ceil(log2(size))
    size_class = (exponent - (mantissa == 0.5)).astype(np.intp)
    # np.flatnonzero(np.bincount(...)): the classes present, without np.unique (which
    # imports numpy.ma, 20 ms of start-up).
    for k in np.flatnonzero(np.bincount(size_class[sizes > 0])):
        rows = np.flatnonzero((size_class == k) & (sizes > 0))
        width = int(sizes[rows].max())
        lane = np.arange(width)
        index = offsets[rows][:, None] + lane  # (rows, width), padded past each end
        inside = lane < sizes[rows][:, None]
        block = np.where(inside, x[np.minimum(index, len(x) - 1)], 0.0)
        np.cumsum(block, axis=1, out=block)
        out[index[inside]] = block[inside]
    return out


@dataclass(frozen=True)
class ArtifactResult:
    """One row of the artifact table (docs/mathematics.md section 6).

    Attributes
    ----------
    scheme : str
        The scheme's label (name and option values, :attr:`Scheme.label`).
    frequency : int
        ``f``, points per full circle after the step (twice the input points).
    fundamental : float
        ``|c_1|``, the radius of the best-fitting circle; 1 for circle-preserving schemes.
    artifact : float
        ``|c_{1+n}|``, the ripple at one cycle per input point; 0 for them.
    """

    scheme: str
    frequency: int
    fundamental: float
    artifact: float

    @property
    def error(self) -> float:
        """The approximation error ``1 - fundamental`` (the shrinkage of the circle)."""
        return 1.0 - self.fundamental


def artifact(scheme: str | Scheme, frequency: int) -> ArtifactResult:
    """The one-step artifact measurement of docs/mathematics.md section 6 [SD].

    ``n = frequency / 2`` points evenly on the unit circle (a closed polyline, the
    first at angle 0, counter-clockwise) are refined by ONE step of ``scheme``
    (through :func:`circlesub.schemes.refine.refine`, end conditions irrelevant). The ``f``
    output points, as ``z_k = x_k + i y_k`` in order from the image of the first input
    point, give the discrete Fourier coefficients
    ``c_m = (1/f) sum_k z_k exp(-2 pi i m k / f)``; the fundamental is ``|c_1|``, the
    artifact ``|c_{1+n}|``. (Starting elsewhere in the cycle multiplies ``c_m`` by a
    phase, so the magnitudes do not depend on which output comes first.)

    Schemes that take normals estimate them (none are given); a scheme for 3D only
    gets the circle in the plane ``z = 0``.

    Parameters
    ----------
    scheme : str or Scheme
        A registered name, or an instance (with its options, or not registered at all).
    frequency : int
        ``f``: even, and at least twice the scheme's minimum closed size (and 6).

    Returns
    -------
    ArtifactResult

    Raises
    ------
    SchemeError
        For an odd, too small or non-integer frequency, or if the step does not
        double the points of a closed polyline.
    """
    scheme = get_scheme(scheme)
    if isinstance(frequency, bool) or not isinstance(frequency, int | np.integer):
        raise SchemeError(f"frequency must be a whole number, not {frequency!r}")
    f = int(frequency)
    least = 2 * max(3, scheme.min_points_closed)
    if f % 2 or f < least:
        raise SchemeError(
            f"frequency must be even and at least {least} for {scheme.name} "
            f"(it is twice the number of input points), not {f}"
        )
    n = f // 2
    cos, sin = cos_sin_turns(np.arange(n) / n)
    circle = np.stack((cos, sin), axis=1)
    if 2 not in scheme.dimensions:
        circle = np.concatenate((circle, np.zeros((n, 1))), axis=1)
    batch = Batch(circle, np.array([0, n], dtype=np.intp), np.array([True]))
    out = refine(batch, scheme, 1).points
    if len(out) != f:
        raise SchemeError(f"{scheme.name} made {len(out)} points from a closed {n}, not {f}")
    return ArtifactResult(scheme.label, f, _coefficient(out, 1), _coefficient(out, 1 + n))


def _coefficient(z: FloatArray, m: int) -> float:
    """``|c_m|``, ``c_m = (1/f) sum_k z_k exp(-2 pi i m k / f)`` for the ``f`` points ``z``
    (x + i y), the phase reduced exactly (``m k mod f`` in integers)."""
    f = len(z)
    cos, sin = cos_sin_turns((m * np.arange(f)) % f / f)
    re = (z[:, 0] * cos + z[:, 1] * sin).sum() / f  # (x + i y)(cos - i sin)
    im = (z[:, 1] * cos - z[:, 0] * sin).sum() / f
    return float(np.sqrt(re * re + im * im))


def artifact_table(
    schemes: Iterable[str | Scheme], frequencies: Iterable[int]
) -> list[ArtifactResult]:
    """:func:`artifact` for every scheme and frequency, scheme by scheme, in the given order."""
    freqs = list(frequencies)
    return [artifact(s, f) for s in schemes for f in freqs]


def fit_power_law(x: ArrayLike, y: ArrayLike, *, floor: float = 0.0) -> tuple[float, float]:
    """Least-squares fit of ``|y| = c x**-p`` on log-log axes (the laws of docs/mathematics.md 6).

    Parameters
    ----------
    x : (k,) float
        Positive abscissae (frequencies), at least two distinct.
    y : (k,) float
        Values to fit; their magnitudes are fitted (an error ``1 - fundamental`` may
        come out negative by rounding).
    floor : float, default 0
        Values with ``|y| <= floor`` count as zero. Pass e.g. ``1e-14`` to treat
        rounding noise (a circle-preserving scheme's artifact) as zero.

    Returns
    -------
    c, p : float
        The law. If any ``|y| <= floor``, there is no power law: the quantity vanishes
        (a circle-preserving scheme's artifact), and ``(0.0, nan)`` is returned.

    Raises
    ------
    SchemeError
        For non-finite values, non-positive ``x``, mismatched shapes or fewer than two
        distinct ``x``.
    """
    xs = np.asarray(x, dtype=np.float64).ravel()
    ys = np.abs(np.asarray(y, dtype=np.float64).ravel())
    if xs.shape != ys.shape:
        raise SchemeError(f"x and y must have the same length, not {len(xs)} and {len(ys)}")
    if not (np.isfinite(xs).all() and np.isfinite(ys).all()):
        raise SchemeError("x and y must contain only finite values")
    if (xs <= 0).any():
        raise SchemeError("x must be positive")
    if len(np.unique(xs)) < 2:
        raise SchemeError("a power law needs at least two distinct x")
    if (ys <= floor).any():
        return 0.0, float("nan")
    lx, ly = log(xs), log(ys)
    dx = lx - lx.mean()
    slope = float((dx * (ly - ly.mean())).sum() / (dx * dx).sum())
    return float(exp(ly.mean() - slope * lx.mean())), -slope
