"""Measurements on polylines: discrete curvature, arc length, the artifact analysis.

Whole-array functions over a ragged :class:`~schemes.batch.Batch` (SCHEMES.md
sections 5 and 6). Every function here is total on finite input: no warning, no
exception from the arithmetic, at any scale from the subnormals to ``1.8e308``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from schemes.batch import Batch, FloatArray, IntArray
from schemes.errors import SchemeError
from schemes.refine import refine
from schemes.registry import Scheme, get_scheme

#: The largest float: what a curvature or length beyond the float range saturates to.
_BIG = float(np.finfo(np.float64).max)


def _scaled_unit(v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit vectors and lengths along the last axis, exact in range for any finite ``v``.

    Dividing by the largest component first keeps the squares away from underflow
    (a vector of length 1e-200 still has a direction); zero vectors give 0, 0.
    ``v`` must not be near the top of the float range (callers scale it first).
    """
    top = np.abs(v).max(axis=-1)
    scaled = np.divide(v, top[..., None], out=np.zeros_like(v), where=top[..., None] > 0)
    size = np.sqrt(np.einsum("...i,...i->...", scaled, scaled))  # in [1, sqrt(d)] or 0
    unit = np.divide(scaled, size[..., None], out=np.zeros_like(v), where=size[..., None] > 0)
    return unit, top * size


def _exponents(*points: FloatArray) -> IntArray:
    """Per row, the power-of-two exponent that puts all the given points in [-1, 1]."""
    peak = np.max([np.abs(p).max(axis=-1) for p in points], axis=0)
    return np.frexp(peak)[1]


def _saturate_ldexp(x: FloatArray, exponent: IntArray) -> FloatArray:
    """``x * 2**exponent``, a result beyond the float range clipped to the largest float."""
    with np.errstate(over="ignore"):
        out = np.ldexp(x, exponent)
    return np.clip(out, -_BIG, _BIG)


def curvature(batch: Batch) -> FloatArray:
    """Discrete three-point curvature at every point of every polyline.

    The curvature of the circle through a point and its two neighbours (SCHEMES.md
    section 5; twice the norm of the curvature axis ``V_B`` of [SD], SCHEMES.md 2):

        kappa = 2 |a x b| / (|a| |b| |a + b|)

    with ``a``, ``b`` the incoming and outgoing edges. Computed as
    ``2 |u x v| / |C - A|`` with unit edges ``u``, ``v`` and the chord ``C - A``, in
    coordinates scaled per point by a power of two so that the point and its
    neighbours lie in [-1, 1] (exact, scale invariant), so it is accurate from the
    subnormals up to ``1.8e308``.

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
          (:func:`schemes.circle4.vertex_axes`: zero-length edges have no direction,
          cusps have ``V = 0``). So do closed polylines of one or two points.
        - a curvature beyond the float range (three distinct points closer than
          about 1e-308) saturates to the largest float, ``+-1.8e308``.
    """
    p = np.asarray(batch.points, dtype=np.float64)
    topo = batch.topology
    index = np.arange(len(p))
    inner = (topo.prev >= 0) & (topo.nxt >= 0)
    prev = np.where(inner, topo.prev, index)  # placeholders at open ends (NaN later)
    nxt = np.where(inner, topo.nxt, index)
    # Scale each point's triple A, B, C by a power of two into [-1, 1]: exact, and the
    # edges below can then neither overflow nor lose their direction to underflow.
    exponent = _exponents(p[prev], p, p[nxt])
    shift = -exponent[:, None]
    a_pt, b_pt, c_pt = np.ldexp(p[prev], shift), np.ldexp(p, shift), np.ldexp(p[nxt], shift)
    u, _ = _scaled_unit(b_pt - a_pt)
    v, _ = _scaled_unit(c_pt - b_pt)
    _, chord = _scaled_unit(c_pt - a_pt)  # |a + b|, computed without cancellation
    if p.shape[1] == 2:
        turn = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]  # sin of the turning angle, signed
    else:
        axis = np.cross(u, v)
        turn = np.sqrt(np.einsum("ij,ij->i", axis, axis))  # sin of the turning angle
    # chord == 0 only on a cusp, where u == -v exactly and turn == 0: give 0 there.
    with np.errstate(over="ignore"):
        scaled = np.divide(2.0 * turn, chord, out=np.zeros_like(turn), where=chord > 0)
    kappa = _saturate_ldexp(scaled, -exponent)  # undo the scaling (kappa scales as 1/length)
    kappa[~inner] = np.nan
    return kappa


def arc_length(batch: Batch) -> FloatArray:
    """Cumulative chord length along each polyline (SCHEMES.md section 5).

    Parameters
    ----------
    batch : Batch
        Any polylines; zero-length edges simply add 0.

    Returns
    -------
    (N,) float
        At each point, the sum of the edge lengths from its polyline's first point
        (0 there) up to it. On closed polylines the closing edge (last point back to
        the first) is not included. Each edge length is computed in coordinates
        scaled by a power of two (no overflow or underflow in the squares); a total
        beyond the float range saturates to the largest float.
    """
    p = np.asarray(batch.points, dtype=np.float64)
    topo = batch.topology
    n = len(p)
    has_prev = np.zeros(n, dtype=bool)
    has_prev[1:] = topo.seg[1:] == topo.seg[:-1]  # not the first point of its polyline
    before = np.where(has_prev, np.arange(n) - 1, np.arange(n))
    exponent = _exponents(p[before], p)
    shift = -exponent[:, None]
    _, edge = _scaled_unit(np.ldexp(p, shift) - np.ldexp(p[before], shift))
    length = _saturate_ldexp(edge, exponent)  # edge i joins point i - 1 to i; 0 at firsts
    return _segmented_cumsum(length, topo.offsets, topo.seg)


def _segmented_cumsum(x: FloatArray, offsets: IntArray, seg: IntArray) -> FloatArray:
    """Inclusive prefix sums of ``x >= 0`` restarted at each polyline, nondecreasing.

    A Hillis-Steele scan: ``ceil(log2(longest polyline))`` whole-array passes. Unlike
    one global cumsum minus per-polyline offsets, no polyline's sum leaks into (or
    cancels in) another's, and the rounding error grows with ``log n``, not ``n``. The
    tree order of the additions can leave a sum a rounding error below the one before
    it, so a running maximum (exact, scanned the same way) restores monotonicity.
    """
    first = offsets[:-1][seg] if len(seg) else seg  # first point of each point's polyline
    rank = np.arange(len(x)) - first  # position within the polyline
    longest = int(np.diff(offsets).max()) if len(offsets) > 1 else 0
    out = x.copy()
    for op in (np.add, np.maximum):
        step = 1
        with np.errstate(over="ignore"):
            while step < longest:
                take = np.flatnonzero(rank >= step)
                out[take] = op(out[take], out[take - step])  # reads all before writing
                step *= 2
    return np.minimum(out, _BIG)


@dataclass(frozen=True)
class ArtifactResult:
    """One row of the artifact table (SCHEMES.md section 6).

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
    """The one-step artifact measurement of SCHEMES.md section 6 [SD].

    ``n = frequency / 2`` points evenly on the unit circle (a closed polyline, the
    first at angle 0, counter-clockwise) are refined by ONE step of ``scheme``
    (through :func:`schemes.refine.refine`, end conditions irrelevant). The ``f``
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
    angle = 2 * np.pi * np.arange(n) / n
    circle = np.stack((np.cos(angle), np.sin(angle)), axis=1)
    if 2 not in scheme.dimensions:
        circle = np.concatenate((circle, np.zeros((n, 1))), axis=1)
    batch = Batch(circle, np.array([0, n], dtype=np.intp), np.array([True]))
    out = refine(batch, scheme, 1).points
    if len(out) != f:
        raise SchemeError(f"{scheme.name} made {len(out)} points from a closed {n}, not {f}")
    c = np.fft.fft(out[:, 0] + 1j * out[:, 1]) / f  # c[m] as in SCHEMES.md 6
    return ArtifactResult(scheme.label, f, float(abs(c[1])), float(abs(c[1 + n])))


def artifact_table(
    schemes: Iterable[str | Scheme], frequencies: Iterable[int]
) -> list[ArtifactResult]:
    """:func:`artifact` for every scheme and frequency, scheme by scheme, in the given order."""
    freqs = list(frequencies)
    return [artifact(s, f) for s in schemes for f in freqs]


def fit_power_law(x: ArrayLike, y: ArrayLike, *, floor: float = 0.0) -> tuple[float, float]:
    """Least-squares fit of ``|y| = c x**-p`` on log-log axes (the laws of SCHEMES.md 6).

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
    lx, ly = np.log(xs), np.log(ys)
    dx = lx - lx.mean()
    slope = float(dx @ (ly - ly.mean()) / (dx @ dx))
    return float(np.exp(ly.mean() - slope * lx.mean())), -slope
