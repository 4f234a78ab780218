"""circlesub.schemes.numerics: CPU-independent functions, checked against 40-digit values.

The bound is 4 ulp of the true value for every function: the arguments are reduced
exactly (quarter turns, powers of two) but for one rounding of the reduced argument
(at most 1 ulp of the result: the functions' condition numbers on the reduced ranges
are at most 1), the series are truncated below 1e-17 relative, and Horner's rule on
rapidly decreasing terms adds at most about 1 ulp, the final combination 1 more.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np

from circlesub.schemes import numerics

mpmath.mp.dps = 40
ULP_BOUND = 4.0
rng = np.random.default_rng(20261224)


def ulps(got: np.ndarray, exact: list) -> np.ndarray:
    """|got - exact| in units of the last place of the exact value (rounded)."""
    ref = np.array([float(v) for v in exact])
    err = np.array(
        [abs(mpmath.mpf(float(g)) - v) for g, v in zip(got.ravel(), exact, strict=True)], float
    )
    return err / np.spacing(np.maximum(np.abs(ref), np.finfo(float).tiny))


def test_cos_sin_turns_within_bound():
    t = np.concatenate([rng.uniform(-3, 3, 400), rng.uniform(-1e6, 1e6, 100), [1e-300, -1e-20]])
    cos, sin = numerics.cos_sin_turns(t)
    angle = [2 * mpmath.pi * mpmath.mpf(float(x)) for x in t]
    assert ulps(cos, [mpmath.cos(a) for a in angle]).max() <= ULP_BOUND
    assert ulps(sin, [mpmath.sin(a) for a in angle]).max() <= ULP_BOUND


def test_quarter_turns_and_right_angles_are_exact():
    cos, sin = numerics.cos_sin_turns(np.arange(-8, 9) / 4)
    assert np.array_equal(cos, np.tile([1.0, 0.0, -1.0, 0.0], 5)[:17])
    assert np.array_equal(sin, np.tile([0.0, 1.0, 0.0, -1.0], 5)[:17])
    zeros = np.concatenate([cos[cos == 0], sin[sin == 0]])
    assert len(zeros) == 17 and not np.signbit(zeros).any()  # no negative zeros
    c, s = numerics.cos_sin_degrees([90.0, -270.0, 450.0, 180.0])
    assert c.tolist() == [0.0, 0.0, 0.0, -1.0] and s.tolist() == [1.0, 1.0, 1.0, 0.0]


def test_cos_sin_degrees_and_tan():
    d = rng.uniform(-720, 720, 300)
    cos, sin = numerics.cos_sin_degrees(d)
    angle = [mpmath.radians(mpmath.mpf(float(x))) for x in d]
    assert ulps(cos, [mpmath.cos(a) for a in angle]).max() <= ULP_BOUND
    assert ulps(sin, [mpmath.sin(a) for a in angle]).max() <= ULP_BOUND
    d = rng.uniform(-89, 89, 200)
    tan = numerics.tan_degrees(d)
    # tan = sin / cos: both within the bound and one rounding of the quotient.
    exact = [mpmath.tan(mpmath.radians(mpmath.mpf(float(x)))) for x in d]
    assert ulps(tan, exact).max() <= 2 * ULP_BOUND + 1


def test_atan2_turns_within_bound_and_c_signs():
    x = np.concatenate([rng.normal(0, 1, 500), rng.normal(0, 1e-200, 20), [1.0, -1.0, 3.0]])
    y = np.concatenate([rng.normal(0, 1, 500), rng.normal(0, 1e200, 20), [0.0, 0.0, 3.0]])
    got = numerics.atan2_turns(y, x)
    exact = [mpmath.atan2(mpmath.mpf(float(b)), mpmath.mpf(float(a))) / (2 * mpmath.pi)
             for a, b in zip(x, y, strict=True)]  # fmt: skip
    assert ulps(got, exact).max() <= ULP_BOUND
    signed = numerics.atan2_turns([0.0, -0.0, 0.0, -0.0], [-1.0, -1.0, 1.0, 1.0])
    assert signed.tolist() == [0.5, -0.5, 0.0, -0.0]  # as C's atan2, divided by 2 pi
    assert numerics.atan2_turns(1.0, 1.0) == 0.125


def test_acos_turns():
    c = np.concatenate([rng.uniform(-1, 1, 300), [-1.0, 0.0, 1.0, 1 - 1e-12]])
    got = numerics.acos_turns(c)
    exact = [mpmath.acos(mpmath.mpf(float(v))) / (2 * mpmath.pi) for v in c]
    # acos(c) = atan2(sqrt((1 - c)(1 + c)), c): (1 - c) and (1 + c) are exact for
    # |c| >= 1/2 (Sterbenz) and the root halves the product's relative rounding.
    assert ulps(got, exact).max() <= ULP_BOUND
    assert got[-4:-1].tolist() == [0.5, 0.25, 0.0]


def test_exp_and_log_within_bound():
    x = np.concatenate([rng.uniform(-700, 700, 200), rng.uniform(-1, 1, 200)])
    assert ulps(numerics.exp(x), [mpmath.exp(mpmath.mpf(float(v))) for v in x]).max() <= 4
    y = np.exp(rng.uniform(-700, 700, 400))
    got = numerics.log(y)
    exact = [mpmath.log(mpmath.mpf(float(v))) for v in y]
    assert ulps(got, exact).max() <= ULP_BOUND
    assert numerics.log([1.0, 2.0, 0.5]).tolist() == [0.0, math.log(2), -math.log(2)]
    with np.errstate(invalid="ignore"):
        edge = numerics.log([0.0, -1.0, np.inf])
    assert edge[0] == -np.inf and np.isnan(edge[1]) and edge[2] == np.inf


def test_hypot_within_bound_from_the_subnormals_to_the_largest_floats():
    # The scaling is exact; the two squares and their sum are within 2 u (u = 2**-53)
    # relative, the square root halves that and rounds once more: 2 u = one epsilon,
    # at most 2 ulp of the result.
    scale = 10.0 ** rng.integers(-300, 300, (2, 300))
    x, y = rng.normal(0, 1, (2, 300)) * scale
    x = np.concatenate([x, [3.0, 1e308, 5e-324, 0.0, -1e-320]])
    y = np.concatenate([y, [4.0, 1e308, 0.0, 0.0, 1e-320]])
    got = numerics.hypot(x, y)
    exact = [
        mpmath.sqrt(mpmath.mpf(float(a)) ** 2 + mpmath.mpf(float(b)) ** 2)
        for a, b in zip(x, y, strict=True)
    ]
    assert ulps(got, exact).max() <= 2.0
    # Exact where every step is: 3-4-5, and a subnormal alone (scaled to 1/2 and back).
    assert got[300] == 5.0 and got[302] == 5e-324 and got[303] == 0.0
    assert np.isfinite(got[301])  # the squares of 1e308 would overflow unscaled


def test_affine_helpers():
    r = np.array([[0.0, -2.0, 5.0], [2.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
    t = np.array([[1.0, 0.0, 3.0], [0.0, 1.0, 4.0], [0.0, 0.0, 1.0]])
    assert np.array_equal(numerics.affine(r, t), r @ t)  # small integers: exact both ways
    assert np.array_equal(numerics.affine(r, numerics.invert_affine(r)), np.eye(3))
    pts = np.array([[1.0, 2.0], [-3.0, 0.5]])
    assert np.array_equal(numerics.apply_affine(r, pts), pts @ r[:2, :2].T + r[:2, 2])
    big, small = numerics.singular_values_2x2([[3.0, 1.0], [-2.0, 4.0]])
    assert np.allclose([big, small], np.linalg.svd([[3.0, 1.0], [-2.0, 4.0]])[1], rtol=1e-15)


def test_the_identity_maps_points_to_the_bits_of_its_products():
    """apply_affine's identity shortcut (``p + 0.0``) gives the bits of ``1 x + 0 y + 0``
    on every pair of special values: signed zeros, subnormals, the largest floats, and
    the infinities and NaN, where the products' ``0 * inf`` makes a NaN of the other."""
    special = [0.0, -0.0, 5e-324, -1e-310, 1.0, -3.5, 1e308, -1e308, np.inf, -np.inf, np.nan]
    pts = np.array([[x, y] for x in special for y in special])
    for m in (np.eye(3), np.array([[1.0, -0.0, 0.0], [0.0, 1.0, -0.0], [0.0, 0.0, 1.0]])):
        with np.errstate(invalid="ignore"):
            products = np.column_stack(
                [m[0, 0] * pts[:, 0] + m[0, 1] * pts[:, 1] + m[0, 2],
                 m[1, 0] * pts[:, 0] + m[1, 1] * pts[:, 1] + m[1, 2]]
            )  # fmt: skip
            for row, want in zip(pts, products, strict=True):
                got = numerics.apply_affine(m, row[None])[0]
                assert np.array_equal(np.isnan(got), np.isnan(want)), row
                keep = ~np.isnan(want)
                assert got[keep].tobytes() == want[keep].tobytes(), row


def test_segment_distance_to_the_foot_the_ends_and_a_point_segment():
    a, b = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    p = np.array([[1.0, 3.0], [-3.0, 4.0], [7.0, -4.0], [2.0, 0.0]])
    assert numerics.segment_distance(p, a, b).tolist() == [3.0, 5.0, 5.0, 0.0]
    assert numerics.segment_distance(p, a, a).tolist() == [np.sqrt(10.0), 5.0, np.sqrt(65.0), 2.0]
    # broadcast: 2 points against 3 segments in 3-d
    q = np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])[:, None]
    ends = np.zeros((3, 3)), np.eye(3)
    assert numerics.segment_distance(q, *ends).shape == (2, 3)
