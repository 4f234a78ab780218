"""four-point [DLG87], chaikin, cubic-bspline: exact rules, precision, invariances."""

import numpy as np
import pytest

from circlesub.schemes import SchemeError, refine_polyline
from circlesub.schemes.testing import EPS

LINEAR = ["four-point", "chaikin", "cubic-bspline"]


def cubic(x):
    return x**3 - 2 * x**2 + 0.5 * x - 1


@pytest.mark.parametrize(
    ("scheme", "open_count", "closed_count"),
    [
        ("four-point", lambda n, k: (n - 1) * 2**k + 1, lambda n, k: n * 2**k),
        ("chaikin", lambda n, k: n * 2**k, lambda n, k: n * 2**k),
        ("cubic-bspline", lambda n, k: (n - 1) * 2**k + 1, lambda n, k: n * 2**k),
    ],
)
@pytest.mark.parametrize("n", [3, 4, 11])
@pytest.mark.parametrize("depth", [0, 1, 4])
def test_point_counts(scheme, open_count, closed_count, n, depth):
    pts = np.random.default_rng(n).normal(size=(n, 2))
    assert len(refine_polyline(pts, scheme, depth)) == open_count(n, depth)
    assert len(refine_polyline(pts, scheme, depth, closed=True)) == closed_count(n, depth)


@pytest.mark.parametrize(
    ("end", "degree"), [("natural", 1), ("constant-curvature", 2), ("not-a-knot", 3)]
)
def test_four_point_end_rules_reproduce_polynomials(end, degree):
    """Ghost points extrapolate with degree 1/2/3, and the interior mask (w = 1/16)
    reproduces cubics, so samples of a polynomial of that degree stay on it."""
    x = np.linspace(-1.0, 2.0, 7)
    coeffs = [1.5, -2.0, 0.5, -1.0][-(degree + 1) :]
    pts = np.column_stack((x, np.polyval(coeffs, x)))
    out = refine_polyline(pts, "four-point", 3, start=end, end=end)
    # Exact: x on a grid of 1/2, dyadic coefficients, weights 9/16 and 1/16 and the
    # integer ghost rules: every sum and product is a short dyadic number, exactly
    # representable, so the reproduction is exact in floating point too.
    np.testing.assert_array_equal(out[:, 0], np.linspace(-1.0, 2.0, 49))
    np.testing.assert_array_equal(out[:, 1], np.polyval(coeffs, out[:, 0]))
    if degree < 3:  # one degree more is not reproduced by the lower rule
        higher = np.column_stack((x, cubic(x)))
        out = refine_polyline(higher, "four-point", 1, start=end, end=end)
        assert np.abs(out[1, 1] - cubic(out[1, 0])) > 1e-6  # 0.047 or more (exact too)


def test_four_point_mask_and_tension():
    pts = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 3.0], [4.0, 0.0], [2.0, -1.0]])
    w = 0.1
    out = refine_polyline(pts, "four-point", 1, closed=True, tension=w)
    a, b, c, d = pts[4], pts[0], pts[1], pts[2]
    # Exact: the scheme's very operations in its order (its scaling by a power of two
    # is exact); so below.
    np.testing.assert_array_equal(out[1], (0.5 + w) * (b + c) - w * (a + d))
    midpoints = refine_polyline(pts, "four-point", 1, closed=True, tension=0.0)
    np.testing.assert_array_equal(midpoints[1::2], 0.5 * (pts + np.roll(pts, -1, axis=0)))


def test_four_point_fixed_direction_and_dummy_ghosts():
    pts = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 1.0], [4.0, 0.0]])
    w = 1 / 16
    t = np.array([0.0, 2.0])  # not unit: only the direction counts
    out = refine_polyline(
        pts,
        "four-point",
        1,
        start={"type": "fixed-direction", "tangent": t},
        end={"type": "dummy-point", "point": [5.0, 5.0]},
    )
    ghost = pts[0] - np.sqrt(2) * np.array([0.0, 1.0])
    # Exact: the scheme's operations in its order; sqrt(2 / 16) == sqrt(2) / 4 exactly.
    np.testing.assert_array_equal(out[1], (0.5 + w) * (pts[0] + pts[1]) - w * (ghost + pts[2]))
    np.testing.assert_array_equal(
        out[5], (0.5 + w) * (pts[2] + pts[3]) - w * (pts[1] + np.array([5.0, 5.0]))
    )


def test_short_inputs_fall_back_to_lower_end_rules():
    # Exact: dyadic points and weights, as in the polynomial test above.
    two = np.array([[0.0, 0.0], [2.0, 1.0]])
    np.testing.assert_array_equal(
        refine_polyline(two, "four-point", 1), [[0, 0], [1, 0.5], [2, 1]]
    )
    three = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 4.0]])  # not-a-knot -> quadratic
    out = refine_polyline(three, "four-point", 2)
    np.testing.assert_array_equal(out[:, 1], out[:, 0] * out[:, 0])


def test_chaikin_and_cubic_bspline_rules():
    # Exact: whole-number corners and dyadic weights (3/4, 1/4, 6/8, 1/2).
    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    out = refine_polyline(square, "chaikin", 1, closed=True)
    np.testing.assert_array_equal(out[:2], [[1.0, 0.0], [3.0, 0.0]])
    np.testing.assert_array_equal(out[-2:], [[0.0, 3.0], [0.0, 1.0]])
    opened = refine_polyline(square, "chaikin", 1)
    np.testing.assert_array_equal(opened[[0, -1]], square[[0, -1]])
    cub = refine_polyline(square, "cubic-bspline", 1, closed=True)
    np.testing.assert_array_equal(cub[0], (square[3] + 6 * square[0] + square[1]) / 8)
    np.testing.assert_array_equal(cub[1], (square[0] + square[1]) / 2)
    cub_open = refine_polyline(square, "cubic-bspline", 2)
    np.testing.assert_array_equal(cub_open[[0, -1]], square[[0, -1]])


@pytest.mark.parametrize("scheme", ["chaikin", "cubic-bspline"])
def test_bsplines_take_only_natural_ends(scheme):
    with pytest.raises(SchemeError, match=f"^{scheme} does not take end condition not-a-knot; "):
        refine_polyline(np.eye(3)[:, :2], scheme, 1, start="not-a-knot")


@pytest.mark.parametrize("scheme", LINEAR)
@pytest.mark.parametrize("closed", [False, True])
def test_affine_invariance(scheme, closed):
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(9, 3))
    m = rng.normal(size=(3, 3))
    shift = rng.normal(size=3) * 10
    a = refine_polyline(pts, scheme, 3, closed=closed) @ m.T + shift
    b = refine_polyline(pts @ m.T + shift, scheme, 3, closed=closed)
    # A bound: each step is an affine combination whose weights add up to at most
    # 2.125 in magnitude (four-point beside a not-a-knot ghost 4A - 6B + 4C - D) and
    # rounds by at most 4 EPS of the coordinates' size S; the map (3-term sums, the
    # shift) by 2 EPS S. Three steps on both sides, the map's rounding carried through
    # them: 2 (4 (1 + 2.125 + 2.125^2)) + 2 (2.125^3 + 1) < 82 EPS S; 128 rounds it up.
    size = np.abs(m).sum(axis=1).max() * np.abs(pts).max() + np.abs(shift).max()
    np.testing.assert_allclose(a, b, rtol=0, atol=128 * EPS * size)


@pytest.mark.parametrize("scheme", LINEAR)
def test_reversal_reverses_output(scheme):
    rng = np.random.default_rng(2)
    pts = rng.normal(size=(8, 2))
    out = refine_polyline(pts, scheme, 3)
    back = refine_polyline(pts[::-1], scheme, 3)[::-1]
    if scheme == "cubic-bspline":
        # The vertex rule adds its three terms the other way round: two sums of up to
        # 8 x the size rounded differently on each side, over 8: 2 EPS of the size a
        # step; its weights are positive and add up to 1, so three steps add up.
        np.testing.assert_allclose(back, out, rtol=0, atol=3 * 2 * EPS * np.abs(pts).max())
    else:  # exact: the rules are symmetric sums (B + C == C + B), the ghosts alike
        np.testing.assert_array_equal(back, out)


@pytest.mark.parametrize("scheme", ["four-point", "circle-four-point"])
def test_interpolating_schemes_keep_points_bit_exact(scheme):
    pts = np.random.default_rng(3).normal(size=(6, 2)) * [1e-5, 7e8]
    out = refine_polyline(pts, scheme, 4, closed=True)
    np.testing.assert_array_equal(out[::16], pts)
