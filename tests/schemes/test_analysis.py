"""schemes.analysis: discrete curvature, arc length, the one-step artifact analysis.

The artifact numbers are checked against closed forms derived here.

Derivation (docs/mathematics.md 6). Put ``n`` points ``z_j = q^j``, ``q = exp(i theta)``,
``theta = 2 pi / n`` on the unit circle. A linear stationary scheme maps the geometric
sequence ``q^j`` to a sequence whose even and odd points are again geometric,

    z_{2j} = alpha q^j,    z_{2j+1} = beta q^(j + 1/2),

with ``alpha``, ``beta`` depending only on ``n``. With ``f = 2n`` and
``e_k = exp(2 pi i k / f)`` (so ``e_{2j} = q^j``, ``e_{2j+1} = q^(j+1/2)``) this is

    z_k = e_k ((alpha + beta)/2 + (alpha - beta)/2 (-1)^k),

and ``(-1)^k e_k = exp(2 pi i (1 + n) k / f)``: exactly two Fourier modes, so
``|c_1| = |alpha + beta| / 2`` and ``|c_{1+n}| = |alpha - beta| / 2`` (where the
output starts in the cycle only changes the phases). Write ``x = pi / f``, so that
``theta = 4x``.

- Four-point, tension ``w``: ``alpha = 1`` (interpolating), and the new point of span
  ``j`` is ``(1/2 + w)(q^j + q^(j+1)) - w (q^(j-1) + q^(j+2))
  = q^(j+1/2) [(1 + 2w) cos(theta/2) - 2w cos(3 theta/2)]``, so
  ``beta = A = (1 + 2w) cos 2x - 2w cos 6x``:

      fundamental = |1 + A| / 2,    artifact = |1 - A| / 2.

  Expanding, ``1 - A = (1/2 - 8w)(2x)^2 + (160w - 1)/24 (2x)^4 + ...``: for
  ``w = 1/16`` the square term cancels and ``1 - A ~ (3/8)(2x)^4``, so
  artifact = 1 - fundamental ~ ``3 pi^4 f^-4`` (about 292 f^-4). The two are the same
  number exactly (``(1 + A)/2 + (1 - A)/2 = 1``). For any other tension both fall
  only as ``(1/2 - 8w) (2 pi)^2 / 2 f^-2``.
- Chaikin: ``alpha = (3 + q)/4``, ``beta = q^(-1/2) (1 + 3q)/4``; taking ``q^(1/4)``
  out of ``alpha + beta`` and ``alpha - beta`` leaves ``(3 cos x + cos 3x)/2`` and
  ``i (sin 3x - 3 sin x)/2``, hence by the triple-angle formulas

      fundamental = cos^3(pi/f),    artifact = sin^3(pi/f),

  1 - fundamental ~ ``(3/2) pi^2 f^-2``, artifact ~ ``pi^3 f^-3``.
- Cubic B-spline: ``alpha = (6 + 2 cos 4x)/8 = (1 + cos^2 2x)/2`` (vertex rule),
  ``beta = cos 2x`` (edge midpoints), so ``(alpha +- beta)/2 = (1 +- cos 2x)^2 / 4``:

      fundamental = cos^4(pi/f),    artifact = sin^4(pi/f),

  1 - fundamental ~ ``2 pi^2 f^-2``, artifact ~ ``pi^4 f^-4``.
- Linear midpoint subdivision (the degree-1 B-spline; used below as a stand-in for a
  scheme registered later) gives ``cos^2(pi/f)``, ``sin^2(pi/f)``: the B-splines of
  degree d = 1, 2, 3 give ``cos^(d+1)``, ``sin^(d+1)``.

So the exponents stated in docs/mathematics.md 6 (approximation error f^-2, f^-2, f^-4;
artifact f^-3, f^-4, f^-4 for Chaikin, cubic B-spline, four-point) agree with this
derivation; the constants are the ones above. Fitted on f = 8..64 only, the exponents
come out a little low (1.96, 2.96; 1.94, 3.95; 3.91) because of the higher-order terms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from circlesub.schemes import Batch, SchemeError, get_scheme, scheme_names
from circlesub.schemes import registry as registry_module
from circlesub.schemes.analysis import (
    ArtifactResult,
    arc_length,
    arc_length_and_curvature,
    artifact,
    artifact_table,
    curvature,
    fit_power_law,
)
from circlesub.schemes.batch import Batch as BatchType
from circlesub.schemes.ends import EndKind, Ends
from circlesub.schemes.registry import Scheme
from circlesub.schemes.testing import EPS, assert_within, circle_rtol
from tests.helpers.reference import arc_length_shifted, curvature_shifted

FREQUENCIES = [8, 16, 32, 64, 128]
#: Half the smallest subnormal: what one rounding can be off by below the normal range.
TINY = 2.0**-1075


def circle(n: int, radius: float, centre=(0.0, 0.0), angles=None, clockwise=False):
    t = 2 * np.pi * np.arange(n) / n if angles is None else np.asarray(angles)
    if clockwise:
        t = -t
    return np.column_stack((centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)))


def sorted_angles(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.sort(rng.uniform(0, 2 * np.pi, n))


def tilt(points2d: np.ndarray, rng: np.random.Generator, shift=(1.0, -2.0, 0.5)) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    pts = np.column_stack((points2d, np.zeros(len(points2d))))
    return pts @ q.T + np.asarray(shift)


def moved_2d(pts: np.ndarray, radius: float) -> float:
    """How far :func:`circle` may put a point off its circle: ``radius * cos(t)`` (the
    cosine within 2 ulp on any CPU's libm or SIMD, the product half an ulp) plus the
    centre (half an ulp of the sum), per coordinate ``3 EPS M`` with ``M`` the largest
    of the radius and the coordinates; ``3 sqrt 2 < 5`` in distance."""
    return 5 * EPS * max(radius, float(np.abs(pts).max()))


def moved_3d(pts: np.ndarray, radius: float) -> float:
    """:func:`moved_2d` after :func:`tilt`: LAPACK's Q is orthogonal to a few EPS (the
    circle becomes an ellipse that far off), the 3-term products round by ``1.5 EPS``
    per coordinate, the shift by half an ulp: ``16 EPS M`` covers them."""
    return 16 * EPS * max(radius, float(np.abs(pts).max()))


def circle_curvature_bound(pts: np.ndarray, radius: float, moved: float) -> np.ndarray:
    """Bound on ``|kappa - 1/radius|`` at each point of a closed polyline whose points
    are within ``moved`` of a circle (an error bound, not a measurement).

    On the circle the three-point circle is the circle itself, with ``sin(turn) =
    |C - A| / (2 radius)`` and ``kappa = 2 sin(turn) / |C - A|``. Moving each point by
    ``moved`` turns the edges ``a``, ``b`` by at most ``2 moved / |a|``, ``2 moved / |b|``
    and changes ``|C - A|`` by at most ``2 moved``: relative to kappa,
    ``(2 moved / |C - A|) (2 radius (1/|a| + 1/|b|) + 1)``. The arithmetic (unit edges
    within ``2.5 EPS`` per component, so their cross product, the sine, within
    ``8 EPS`` absolute, ``12 EPS`` in 3D; the chord's norm and the quotient ``3 EPS``)
    adds ``(24 radius / |C - A| + 4) EPS`` relative, rounded up.
    """
    unit = pts / radius  # lengths in radii: no squares under- or overflow
    a = unit - np.roll(unit, 1, axis=0)
    b = np.roll(unit, -1, axis=0) - unit
    la, lb, ca = (np.linalg.norm(v, axis=1) for v in (a, b, a + b))
    relative = 2 * (moved / radius) / ca * (2 * (1 / la + 1 / lb) + 1)
    relative += (24 / ca + 4) * EPS
    return relative / radius


# --- curvature -------------------------------------------------------------------------


@pytest.mark.parametrize("radius", [1.0, 0.37, 250.0])
@pytest.mark.parametrize("clockwise", [False, True])
def test_curvature_closed_circle_2d_signed(radius, clockwise):
    rng = np.random.default_rng(7)
    pts = circle(40, radius, (3.0, -1.0), sorted_angles(rng, 40), clockwise)
    kappa = curvature(Batch.from_polylines([pts], closed=True))
    expected = -1 / radius if clockwise else 1 / radius
    assert_within(kappa, expected, circle_curvature_bound(pts, radius, moved_2d(pts, radius)))


def test_curvature_open_arc_nan_only_at_ends():
    pts = circle(12, 2.0, angles=np.linspace(0.2, 2.5, 12))
    kappa = curvature(Batch.from_polylines([pts]))
    assert np.isnan(kappa[[0, -1]]).all()
    bound = circle_curvature_bound(pts, 2.0, moved_2d(pts, 2.0))  # the ends' values unused
    assert_within(kappa[1:-1], 0.5, bound[1:-1])


def test_curvature_tilted_3d_unsigned():
    rng = np.random.default_rng(3)
    radius = 1.7
    forward = tilt(circle(30, radius, angles=sorted_angles(rng, 30)), rng)
    batch = Batch.from_polylines([forward, forward[::-1]], closed=True)
    bound = circle_curvature_bound(forward, radius, moved_3d(forward, radius))
    assert_within(curvature(batch), 1 / radius, np.concatenate((bound, bound[::-1])))


def test_curvature_straight_line_is_zero():
    t = np.array([0.0, 0.5, 1.25, 3.0, 7.0])
    line2 = np.column_stack((1 + 3 * t, -2 + 4 * t))
    line3 = np.column_stack((t, 2 * t, -t))
    kappa2 = curvature(Batch.from_polylines([line2]))
    kappa3 = curvature(Batch.from_polylines([line3]))
    # Exact: points within half an ulp of a line turn their unit edges by about
    # EPS / |edge|, inside ROUNDING_TURN's bound, which zeroes the turn. Only + - * /
    # sqrt on both sides, so these are the same bits on every CPU.
    np.testing.assert_array_equal(kappa2[1:-1], 0.0)
    np.testing.assert_array_equal(kappa3[1:-1], 0.0)


def test_curvature_ragged_batch_matches_each_polyline():
    rng = np.random.default_rng(11)
    polys = [rng.normal(size=(k, 2)) for k in (3, 7, 2, 5)]
    closed = [True, False, False, True]
    whole = curvature(Batch.from_polylines(polys, closed=closed))
    parts = [
        curvature(Batch.from_polylines([p], closed=[c]))
        for p, c in zip(polys, closed, strict=True)
    ]
    np.testing.assert_array_equal(whole, np.concatenate(parts))
    ends = np.isnan(whole)
    # Open ends only: the first and last points of the two open polylines.
    assert np.flatnonzero(ends).tolist() == [3, 9, 10, 11]


def test_curvature_matches_naive_formula():
    rng = np.random.default_rng(5)
    pts = rng.normal(size=(9, 2))
    kappa = curvature(Batch.from_polylines([pts], closed=True))
    a = pts - np.roll(pts, 1, axis=0)
    b = np.roll(pts, -1, axis=0) - pts
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    la, lb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    naive = 2 * cross / (la * lb * np.linalg.norm(a + b, axis=1))
    # Two orders of the same formula: each cross product (of unit edges, or of the
    # edges) is off by a few EPS of |a| |b|, i.e. by that over |sin(turn)| relative,
    # and the norms, products and quotients by a few EPS more: 16 EPS covers both.
    sine = np.abs(cross) / (la * lb)
    assert_within(kappa, naive, 16 * EPS * (1 + 1 / sine) * np.abs(naive))


@pytest.mark.parametrize("radius", [1e-300, 1e-307, 1e300, 1e307, 5e-320])
def test_curvature_extreme_scales(radius):
    rng = np.random.default_rng(2)
    pts = circle(16, radius, angles=sorted_angles(rng, 16))
    pts3 = tilt(pts / radius, rng, shift=(0.0, 0.0, 0.0)) * radius
    kappa = curvature(Batch.from_polylines([pts], closed=True))
    kappa3 = curvature(Batch.from_polylines([pts3], closed=True))
    assert np.isfinite(kappa).all() and np.isfinite(kappa3).all()
    if radius < 1e-308:  # 1 / radius = 2e319 is beyond the float range: all saturate
        assert (kappa == np.finfo(np.float64).max).all()
        return
    # A point rounded into the subnormals is off by up to TINY more.
    bound = circle_curvature_bound(pts, radius, moved_2d(pts, radius) + 2 * TINY)
    assert_within(kappa, 1 / radius, bound)
    bound3 = circle_curvature_bound(pts3, radius, moved_3d(pts3, radius) + 4 * TINY)
    assert_within(kappa3, 1 / radius, bound3)


def test_curvature_huge_coordinates_far_from_origin():
    # Differences of coordinates near +-1.7e308 overflow when taken naively.
    big = 1.7e308
    pts = np.array([[big, 0.0], [0.0, big], [-big, 0.0], [0.0, -big]])  # counter-clockwise
    kappa = curvature(Batch.from_polylines([pts], closed=True))
    # Exact points, so the arithmetic alone (scaled by 2**-1024, exactly).
    assert_within(kappa, 1 / big, circle_curvature_bound(pts / big, 1.0, 0.0) / big)


def test_curvature_degenerate_points_are_zero():
    # A repeated point (zero-length edge) and a cusp (C == A) have no unique circle.
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 1.0], [1.0, 0.0], [5.0, 5.0]])
    kappa = curvature(Batch.from_polylines([pts]))
    assert np.isnan(kappa[[0, 5]]).all()
    np.testing.assert_array_equal(kappa[1:4], [0.0, 0.0, 0.0])  # repeat, repeat, cusp
    assert kappa[4] < 0  # an ordinary right turn after the cusp


@pytest.mark.parametrize("size", [1, 2])
def test_curvature_tiny_polylines(size):
    pts = np.array([[0.0, 0.0], [1.0, 2.0]])[:size]
    assert np.isnan(curvature(Batch.from_polylines([pts]))).all()
    np.testing.assert_array_equal(curvature(Batch.from_polylines([pts], closed=True)), 0.0)


def test_curvature_beyond_float_range_saturates():
    tiny = 5e-324
    pts = np.array([[0.0, 0.0], [tiny, 0.0], [0.0, tiny]])
    kappa = curvature(Batch.from_polylines([pts]))
    assert kappa[1] == np.finfo(np.float64).max


def test_curvature_empty_batch_and_empty_polyline():
    empty = BatchType(np.empty((0, 2)), np.array([0], dtype=np.intp), np.zeros(0, dtype=bool))
    assert curvature(empty).shape == (0,)
    assert arc_length(empty).shape == (0,)
    pts = circle(5, 1.0)
    batch = BatchType(pts, np.array([0, 0, 5, 5]), np.array([False, True, False]))
    moved = moved_2d(pts, 1.0)
    assert_within(curvature(batch), 1.0, circle_curvature_bound(pts, 1.0, moved))
    # Four edges, each off by 2 moved (its ends) and 2 EPS (difference, norm) of its
    # length 1.18, summed with 3 roundings of the total 4.7; the sine within 2 ulp.
    side = 2 * np.sin(np.pi / 5)
    bound = 4 * (2 * moved + 2 * EPS * side) + 1.5 * EPS * 4 * side + 2 * EPS * 4 * side
    assert_within(arc_length(batch)[-1], 4 * side, bound)


coordinate = st.floats(allow_nan=False, allow_infinity=False)
polyline = st.integers(1, 7).flatmap(
    lambda n: st.lists(st.tuples(coordinate, coordinate), min_size=n, max_size=n)
)


@given(st.lists(st.tuples(polyline, st.booleans()), min_size=1, max_size=4))
def test_curvature_and_arc_length_total_on_finite_input(polys):
    batch = Batch.from_polylines([p for p, _ in polys], closed=[c for _, c in polys])
    kappa = curvature(batch)
    topo = batch.topology
    open_end = (topo.prev < 0) | (topo.nxt < 0)
    assert np.isnan(kappa[open_end]).all()
    assert np.isfinite(kappa[~open_end]).all()
    s = arc_length(batch)
    assert np.isfinite(s).all()
    assert (s[topo.first] == 0).all()
    inner = topo.seg[1:] == topo.seg[:-1]
    assert (np.diff(s)[inner] >= 0).all()


@given(
    st.lists(
        st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
        min_size=1,
        max_size=8,
    ),
    st.booleans(),
)
def test_curvature_3d_total_on_finite_input(points, closed):
    batch = Batch.from_polylines([points], closed=closed)
    kappa = curvature(batch)
    topo = batch.topology
    open_end = (topo.prev < 0) | (topo.nxt < 0)
    assert np.isnan(kappa[open_end]).all()
    assert (kappa[~open_end] >= 0).all()


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


# Any floats (subnormal to 1.8e308), many repeats (zero-length edges, cusps), any sizes
# (empty polylines too), open and closed, 2D and 3D.
any_float = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, 1.0, -1.0, 5e-324, 1e-300, 1.7e308]),
)


def ragged(d: int) -> st.SearchStrategy:
    """1-5 polylines of 0-7 ``d``-dimensional points (not all empty), open or closed."""
    points = st.lists(st.tuples(*[any_float] * d), min_size=0, max_size=7)
    polys = st.lists(st.tuples(points, st.booleans()), min_size=1, max_size=5)
    return polys.filter(lambda ps: any(p for p, _ in ps)).map(
        lambda ps: [(np.array(p, dtype=np.float64).reshape(-1, d), c) for p, c in ps]
    )


@given(st.integers(2, 3).flatmap(ragged))
def test_arc_length_and_curvature_bit_for_bit_as_the_shifted_copies(polys):
    """The slice-based edges (issue 13) give the very bits of the shifted-copy version."""
    batch = Batch.from_polylines([p for p, _ in polys], closed=[c for _, c in polys])
    s, kappa = arc_length_and_curvature(BatchType(batch.points, batch.offsets, batch.closed))
    assert same_bits(kappa, curvature_shifted(batch))
    assert same_bits(s, arc_length_shifted(batch))
    assert same_bits(curvature(BatchType(batch.points, batch.offsets, batch.closed)), kappa)
    assert same_bits(arc_length(BatchType(batch.points, batch.offsets, batch.closed)), s)


def test_arc_length_and_curvature_bit_for_bit_on_a_refined_ragged_batch():
    rng = np.random.default_rng(5)
    polys = [rng.normal(size=(n, 2)).cumsum(axis=0) for n in rng.integers(1, 40, 300)]
    batch = Batch.from_polylines(polys, closed=rng.random(300) < 0.5)
    s, kappa = arc_length_and_curvature(batch)
    assert same_bits(kappa, curvature_shifted(batch))
    assert same_bits(s, arc_length_shifted(batch))


# --- arc length ------------------------------------------------------------------------


def test_arc_length_is_cumulative_edge_length():
    rng = np.random.default_rng(9)
    polys = [rng.normal(size=(k, d)) for k, d in ((6, 2), (1, 2), (9, 2))]
    batch = Batch.from_polylines(polys, closed=[True, False, False])
    s = arc_length(batch)
    expected = np.concatenate(
        [
            np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))))
            for p in polys
        ]
    )
    # Exact: the same differences, squares, sums and cumulative sums in the same order,
    # only scaled by a power of two (exact) around them.
    np.testing.assert_array_equal(s, expected)


def test_arc_length_of_a_polygon_is_its_perimeter_minus_the_closing_edge():
    square = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [0.0, 4.0]])
    s = arc_length(Batch.from_polylines([square], closed=True))
    np.testing.assert_array_equal(s, [0.0, 3.0, 7.0, 10.0])
    s3 = arc_length(
        Batch.from_polylines([np.array([[0, 0, 0], [1, 2, 2], [1, 2, 2], [1, 2, 3.0]])])
    )
    np.testing.assert_array_equal(s3, [0.0, 3.0, 3.0, 4.0])


def test_arc_length_long_polyline_not_disturbed_by_neighbours():
    # A huge polyline before a tiny one: a global cumsum minus offsets would cancel.
    big = np.column_stack((np.arange(1000) * 1e12, np.zeros(1000)))
    small = np.array([[0.0, 0.0], [3e-9, 4e-9], [6e-9, 8e-9]])
    s = arc_length(Batch.from_polylines([big, small]))
    # Each edge's length: the difference and the norm, 1.5 EPS; the sum half an EPS;
    # the decimal literals half an EPS each: 4 EPS.
    np.testing.assert_allclose(s[-3:], [0.0, 5e-9, 1e-8], rtol=4 * EPS, atol=0)
    assert s[999] == 999e12  # exact: whole numbers below 2**53, sqrt(x * x) == |x|


@pytest.mark.parametrize("scale", [1e-310, 1e-300, 1e300, 1e307])
def test_arc_length_extreme_scales(scale):
    pts = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 0.0]]) * scale
    s = arc_length(Batch.from_polylines([pts]))
    # 4 EPS as above; below the normal range each of the points, the scaling back and
    # the expected values rounds by up to TINY (8 of them).
    np.testing.assert_allclose(s, [0.0, 5 * scale, 9 * scale], rtol=4 * EPS, atol=8 * TINY)


def test_arc_length_beyond_float_range_saturates():
    big = 1.7e308
    pts = np.array([[-big, 0.0], [big, 0.0], [-big, 0.0]])
    s = arc_length(Batch.from_polylines([pts]))
    assert s[0] == 0 and s[1] == s[2] == np.finfo(np.float64).max


# --- artifact analysis -----------------------------------------------------------------


def four_point_closed_form(f: int, w: float = 1 / 16) -> tuple[float, float]:
    a = (1 + 2 * w) * math.cos(2 * math.pi / f) - 2 * w * math.cos(6 * math.pi / f)
    return abs(1 + a) / 2, abs(1 - a) / 2


def chaikin_closed_form(f: int) -> tuple[float, float]:
    return math.cos(math.pi / f) ** 3, math.sin(math.pi / f) ** 3


def cubic_closed_form(f: int) -> tuple[float, float]:
    return math.cos(math.pi / f) ** 4, math.sin(math.pi / f) ** 4


CLOSED_FORMS = {
    "four-point": four_point_closed_form,
    "chaikin": chaikin_closed_form,
    "cubic-bspline": cubic_closed_form,
}


def artifact_atol(f: int) -> float:
    """Bound on how far a linear scheme's measured fundamental or artifact is from its
    closed form (absolute; both are at most 1).

    The circle's points (``np.cos``, ``np.sin``: within 2 ulp) go through one step of at
    most 4 terms whose weights add up to at most ``1 + 4 tension <= 1.4`` in magnitude:
    every output point within ``8 EPS`` of its exact place, so every ``c_m`` within
    ``8 EPS``. The FFT is off by at most ``2 log2(f) EPS ||c||_2`` with ``||c||_2 <= 1``
    (measured against an extended-precision DFT: 0.53 EPS at most). The closed forms,
    ``math.cos`` within 1 ulp and 5 operations: ``4 EPS``. Rounded up.
    """
    return (16 + 2 * math.log2(f)) * EPS


def circle_artifact_atol(f: int) -> float:
    """:func:`artifact_atol` for a circle-preserving scheme: every output point within
    :func:`~circlesub.schemes.testing.circle_rtol` of the exact one (evenly spaced input,
    ratio 1; measured: 3.5 EPS at most, on the circle and along it), plus the FFT's."""
    n = f // 2
    return circle_rtol(2 * np.pi * np.arange(n) / n, closed=True) + 2 * math.log2(f) * EPS


def fit_bounds(freqs: list[int], exact: list[float], atol: list[float]) -> tuple[float, float]:
    """How far :func:`fit_power_law` may move ``p`` and ``log c`` when each value is
    off its exact one by at most ``atol`` (an error bound).

    A value off by ``atol`` moves its logarithm by at most ``r = atol / y`` (to first
    order; ``r`` is far below 1 here). The slope of the least-squares line moves by
    ``|sum dx_i dr_i| / sum dx_i^2 <= max r sum |dx_i| / sum dx_i^2`` (``dx`` the logs
    of the frequencies about their mean), and ``log c = mean(log y) + p mean(log f)``
    by at most ``max r + mean(log f) |dp|``.
    """
    dx = np.log(freqs) - np.log(freqs).mean()
    r = max(a / y for a, y in zip(atol, exact, strict=True))
    dp = r * np.abs(dx).sum() / (dx * dx).sum()
    return dp, r + np.log(freqs).mean() * dp


@pytest.mark.parametrize("name", list(CLOSED_FORMS))
@pytest.mark.parametrize("f", FREQUENCIES)
def test_artifact_matches_closed_form(name, f):
    fundamental, art = CLOSED_FORMS[name](f)
    result = artifact(name, f)
    assert result.frequency == f
    assert result.fundamental == pytest.approx(fundamental, rel=0, abs=artifact_atol(f))
    assert result.artifact == pytest.approx(art, rel=0, abs=artifact_atol(f))


@pytest.mark.parametrize("tension", [0.0, 1 / 32, 1 / 16, 0.1])
@pytest.mark.parametrize("f", [8, 32, 128])
def test_artifact_four_point_any_tension(tension, f):
    fundamental, art = four_point_closed_form(f, tension)
    result = artifact(get_scheme("four-point", tension=tension), f)
    assert result.scheme == f"four-point (tension={tension})"
    assert result.fundamental == pytest.approx(fundamental, rel=0, abs=artifact_atol(f))
    assert result.artifact == pytest.approx(art, rel=0, abs=artifact_atol(f))


def test_artifact_four_point_error_equals_artifact():
    for f in FREQUENCIES:
        r = artifact("four-point", f)
        # Equal in exact arithmetic; each measured within artifact_atol of it.
        assert r.error == pytest.approx(r.artifact, rel=0, abs=2 * artifact_atol(f))


@pytest.mark.parametrize("f", FREQUENCIES)
def test_artifact_circle_four_point_is_exact(f):
    r = artifact("circle-four-point", f)
    assert r.fundamental == pytest.approx(1.0, rel=0, abs=circle_artifact_atol(f))
    assert r.artifact <= circle_artifact_atol(f)


@pytest.mark.parametrize("name", scheme_names())
def test_artifact_every_registered_scheme(name):
    scheme = get_scheme(name)
    for f in (8, 64):
        r = artifact(name, f)
        assert isinstance(r, ArtifactResult)
        assert r.scheme == scheme.label
        # No scheme enlarges the circle: 1 at most, up to the larger rounding bound.
        assert 0.5 < r.fundamental <= 1.0 + circle_artifact_atol(f)
        assert 0.0 <= r.artifact < 0.1
        if scheme.circle_preserving:
            assert r.fundamental == pytest.approx(1.0, rel=0, abs=circle_artifact_atol(f))
            assert r.artifact <= circle_artifact_atol(f)


class _Midpoint3D(Scheme):
    """Linear midpoint subdivision, 3D only: a stand-in for a scheme registered later."""

    name = "test-midpoint-3d"
    description = "midpoints"
    interpolating = True
    circle_preserving = False
    dimensions = (3,)
    end_conditions = (EndKind.NATURAL,)
    default_end = EndKind.NATURAL

    def step(self, batch: BatchType, ends: Ends) -> BatchType:
        topo = batch.topology
        mid = 0.5 * (batch.points[topo.span_b] + batch.points[topo.span_c])
        points, offsets = topo.interleave(batch.points, mid)
        return BatchType(points, offsets, batch.closed)


def test_artifact_scheme_registered_later_and_3d_only(monkeypatch):
    monkeypatch.setitem(registry_module._REGISTRY, _Midpoint3D.name, _Midpoint3D)
    for f in (8, 16, 64):
        r = artifact(_Midpoint3D.name, f)
        atol = artifact_atol(f)
        assert r.fundamental == pytest.approx(math.cos(math.pi / f) ** 2, rel=0, abs=atol)
        assert r.artifact == pytest.approx(math.sin(math.pi / f) ** 2, rel=0, abs=atol)
    assert artifact(_Midpoint3D(), 8) == artifact(_Midpoint3D.name, 8)


@pytest.mark.parametrize("f", [7, 9, 0, -8, 2, 4])
def test_artifact_rejects_odd_or_small_frequency(f):
    with pytest.raises(SchemeError, match="frequency"):
        artifact("four-point", f)


@pytest.mark.parametrize("f", [8.0, True, "8"])
def test_artifact_rejects_non_integer_frequency(f):
    with pytest.raises(SchemeError, match="whole number"):
        artifact("chaikin", f)


def test_artifact_unknown_scheme():
    with pytest.raises(SchemeError, match="unknown scheme"):
        artifact("no-such-scheme", 8)


def test_artifact_table_order():
    table = artifact_table(["chaikin", "four-point"], [8, 16])
    assert [(r.scheme, r.frequency) for r in table] == [
        ("chaikin", 8),
        ("chaikin", 16),
        ("four-point (tension=0.0625)", 8),
        ("four-point (tension=0.0625)", 16),
    ]
    assert table[0] == artifact("chaikin", 8)


# --- power laws --------------------------------------------------------------------------

# (scheme, constant and exponent of 1 - fundamental, of the artifact), asymptotically.
LAWS = {
    "chaikin": ((1.5 * math.pi**2, 2), (math.pi**3, 3)),
    "cubic-bspline": ((2 * math.pi**2, 2), (math.pi**4, 4)),
    "four-point": ((3 * math.pi**4, 4), (3 * math.pi**4, 4)),
}


@pytest.mark.parametrize("name", list(LAWS))
def test_fitted_laws_sabin_dodgson_range(name):
    # The table range of docs/mathematics.md 6: exponents within 0.1 of the derived ones.
    # Not rounding but truncation: the closed forms' own fits are at most 0.0934 off
    # (four-point's 3.91), and rounding moves the fits by less than 1e-9 (fit_bounds).
    freqs = [8, 16, 32, 64]
    table = artifact_table([name], freqs)
    (_, p_err), (_, p_art) = LAWS[name]
    assert fit_power_law(freqs, [r.error for r in table])[1] == pytest.approx(p_err, abs=0.1)
    assert fit_power_law(freqs, [r.artifact for r in table])[1] == pytest.approx(p_art, abs=0.1)


@pytest.mark.parametrize("name", list(LAWS))
def test_fitted_laws_asymptotic(name):
    freqs = [256, 512, 1024, 2048]
    table = artifact_table([name], freqs)
    forms = [CLOSED_FORMS[name](f) for f in freqs]
    exact = ([1 - fund for fund, _ in forms], [art for _, art in forms])
    # artifact_atol covers the closed forms' own rounding too (1 - fundamental is exact).
    atol = [artifact_atol(f) for f in freqs]
    for values, (c, p), y in zip(
        ([r.error for r in table], [r.artifact for r in table]), LAWS[name], exact, strict=True
    ):
        c_fit, p_fit = fit_power_law(freqs, values)
        # Truncation (the closed forms' own fit is off the law by their next terms)
        # plus rounding (values down to 5e-12, each within 8e-15: up to 2e-3 in p).
        c_exact, p_exact = fit_power_law(freqs, y)
        dp, dlog_c = fit_bounds(freqs, y, atol)
        assert abs(p_fit - p) <= abs(p_exact - p) + dp
        assert abs(math.log(c_fit / c)) <= abs(math.log(c_exact / c)) + dlog_c


def test_fit_power_law_exact_and_zeros():
    x = np.array([8.0, 16, 32, 64])
    # Each log(y) off by at most 4 EPS (pow, the product and log, |log y| < 4), the
    # fit's 4-term sums by a few EPS of p: p within 64 EPS; log c = mean(log y) +
    # p mean(log x) (3.1) within 256 EPS.
    c, p = fit_power_law(x, 3.5 * x**-2.5)
    assert c == pytest.approx(3.5, rel=256 * EPS, abs=0) and p == pytest.approx(2.5, abs=64 * EPS)
    c, p = fit_power_law(x, [0.0, 0.0, 0.0, 0.0])
    assert c == 0.0 and math.isnan(p)
    c, p = fit_power_law(x, [1e-16, 2e-17, 0.0, 3e-18])
    assert c == 0.0 and math.isnan(p)
    c, p = fit_power_law(x, [1e-16, 2e-17, 5e-17, 3e-18], floor=1e-14)
    assert c == 0.0 and math.isnan(p)
    c, p = fit_power_law(x, -(2.0 * x**-2))  # magnitudes are fitted
    assert c == pytest.approx(2.0, rel=256 * EPS, abs=0) and p == pytest.approx(2.0, abs=64 * EPS)


@pytest.mark.parametrize(
    ("x", "y", "message"),
    [
        ([8, 16], [1.0], "same length"),
        ([8, 8], [1.0, 2.0], "two distinct"),
        ([0, 8], [1.0, 2.0], "positive"),
        ([8, 16], [np.nan, 2.0], "finite"),
    ],
)
def test_fit_power_law_rejects_bad_input(x, y, message):
    with pytest.raises(SchemeError, match=message):
        fit_power_law(x, y)
