"""circle-four-point [SD]: circle reproduction, the printed pitfalls, invariances."""

import numpy as np
import pytest

from circlesub.schemes import refine_polyline
from circlesub.schemes.testing import assert_on_circle, circle_error, circle_points, random_angles
from reference import circle_four_point_closed

SCHEME = "circle-four-point"


def rotation(rng: np.random.Generator) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q


@pytest.mark.parametrize("n", [3, 4, 7, 30, 1000])
@pytest.mark.parametrize("placement", ["geometric", "bisector"])
def test_closed_circle_any_spacing_2d(n, placement):
    rng = np.random.default_rng(n)
    pts = circle_points(random_angles(rng, n), 2.5, (3.0, -1.0))
    depth = 8 if n < 100 else 3
    out = refine_polyline(pts, SCHEME, depth, closed=True, placement=placement)
    assert len(out) == n * 2**depth
    assert_on_circle(out, (3.0, -1.0), 2.5)


@pytest.mark.parametrize("n", [3, 5, 40])
def test_closed_circle_tilted_3d(n):
    rng = np.random.default_rng(10 + n)
    rot = rotation(rng)
    center = (1.0, 2.0, -3.0)
    pts = circle_points(random_angles(rng, n), 0.7, center, rot)
    out = refine_polyline(pts, SCHEME, 8, closed=True)
    assert_on_circle(out, center, 0.7, normal=rot[:, 2])


@pytest.mark.parametrize("end", ["not-a-knot", "constant-curvature"])
@pytest.mark.parametrize("n", [3, 4, 9, 200])
@pytest.mark.parametrize("dim", [2, 3])
def test_open_arc(end, n, dim):
    rng = np.random.default_rng(100 + n + dim)
    rot = rotation(rng)
    center = (0.5, 0.25) if dim == 2 else (0.5, 0.25, 4.0)
    # not-a-knot extrapolates V over |AB|/|BC|: see test_not_a_knot_conditioning.
    ratio = 10.0 if end == "not-a-knot" else None
    # Three points give the end spans no fourth point: no span over 180 degrees there
    # (see test_three_point_hairpin_takes_the_minor_arc).
    max_gap = 3.0 if n == 3 else None
    angles = random_angles(rng, n, span=5.0, ratio=ratio, max_gap=max_gap)
    pts = circle_points(angles, 3.0, center, rot)
    depth = 8 if n < 100 else 4
    out = refine_polyline(pts, SCHEME, depth, start=end, end=end)
    assert len(out) == (n - 1) * 2**depth + 1
    assert_on_circle(out, center, 3.0, normal=None if dim == 2 else rot[:, 2])


def test_not_a_knot_conditioning():
    """Not-a-knot extrapolates V_A = V_B + k (V_B - V_C) with k = |AB|/|BC|, so the
    input's own rounding (a chord h long has its direction only to eps/h) is amplified
    by k at each level: with gap ratios in the thousands the arc is kept to ~1e-6,
    not 1e-12. Constant curvature and closed curves have no such amplification."""
    worst_nak = worst_cc = 0.0
    for seed in range(40):
        rng = np.random.default_rng(seed)
        pts = circle_points(random_angles(rng, 9, span=5.0), 3.0)
        nak = refine_polyline(pts, SCHEME, 8, start="not-a-knot", end="not-a-knot")
        cc = refine_polyline(pts, SCHEME, 8, start="constant-curvature", end="constant-curvature")
        worst_nak = max(worst_nak, circle_error(nak, (0, 0), 3.0))
        worst_cc = max(worst_cc, circle_error(cc, (0, 0), 3.0))
    assert worst_cc < 1e-12
    assert worst_nak < 1e-5


@pytest.mark.parametrize("end", ["not-a-knot", "constant-curvature"])
def test_gap_wider_than_a_semicircle(end):
    pts = circle_points([0.0, 0.5, 1.0], 1.0)  # the closing span is 300 degrees
    assert_on_circle(refine_polyline(pts, SCHEME, 8, closed=True), (0, 0), 1.0)
    # Open: an interior span of 195 degrees, and end spans of 195 and 200 degrees
    # (four real points on one circle around each).
    for angles in ([0.0, 0.3, 3.7, 4.0], [0.0, 3.4, 3.7, 4.0], [0.0, 0.3, 0.6, 4.1]):
        open_arc = circle_points(angles, 1.0)
        assert_on_circle(refine_polyline(open_arc, SCHEME, 8, start=end, end=end), (0, 0), 1.0)


HAIRPIN = np.array([[0, 0], [10, 0], [5, 1], [3, 4], [4, 8]], dtype=float)  # issue 10


@pytest.mark.parametrize("end", ["constant-curvature", "not-a-knot"])
def test_hairpin_at_an_end_takes_the_minor_arc(end):
    """The end axis agrees with the next circle by construction, which is no evidence
    of a circle: the first new point is the paper's, on the minor arc, and the curve
    stays near the input (it drew a loop down to y = -24.9 before)."""
    out = refine_polyline(HAIRPIN, SCHEME, 5, start=end, end=end)
    if end == "constant-curvature":
        np.testing.assert_allclose(out[16], [5.866451, -0.971093], atol=1e-6)
    assert out[:, 1].min() > -2.0 and out[:, 1].max() <= 8.0


def test_three_point_hairpin_takes_the_minor_arc():
    """Three points on a circle with a 236-degree end span: both axes of that span
    come from end conditions, so it is not taken as the major arc (the same data as
    a hairpin); the new point lies on a minor arc, in the disk on the chord."""
    pts = circle_points([0.0, 0.4, 4.5], 1.0)
    new = refine_polyline(pts, SCHEME, 1, start="constant-curvature", end="constant-curvature")[3]
    chord_mid, half = (pts[1] + pts[2]) / 2, np.linalg.norm(pts[2] - pts[1]) / 2
    assert np.linalg.norm(new - chord_mid) <= half * (1 + 1e-12)


def test_interpolates_input_exactly():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(9, 2)) * 1e3
    out = refine_polyline(pts, SCHEME, 3)
    np.testing.assert_array_equal(out[::8], pts)
    closed = refine_polyline(pts, SCHEME, 3, closed=True)
    np.testing.assert_array_equal(closed[::8], pts)


def test_agrees_with_plain_reference():
    rng = np.random.default_rng(5)
    pts = rng.normal(size=(12, 3))
    np.testing.assert_allclose(
        refine_polyline(pts, SCHEME, 1, closed=True), circle_four_point_closed(pts), atol=1e-13
    )


@pytest.mark.parametrize("misprint", ["printed_apex", "printed_weight", "printed_r_order"])
def test_each_printed_misprint_breaks_circles(misprint):
    rng = np.random.default_rng(8)
    pts = circle_points(random_angles(rng, 9, max_gap=2.0), 1.0)
    assert_on_circle(circle_four_point_closed(pts), (0, 0), 1.0)
    printed = circle_four_point_closed(pts, **{misprint: True})
    assert circle_error(printed, (0, 0), 1.0) > 1e-3


def test_straight_line_stays_straight():
    rng = np.random.default_rng(4)
    t = np.sort(rng.uniform(0, 10, 12))
    pts = np.column_stack((t, 2 * t + 1, -t))
    for end in ["natural", "not-a-knot", "constant-curvature"]:
        out = refine_polyline(pts, SCHEME, 5, start=end, end=end)
        np.testing.assert_allclose(out[:, 1], 2 * out[:, 0] + 1, atol=1e-12)
        np.testing.assert_allclose(out[:, 2], -out[:, 0], atol=1e-12)
        assert np.all(np.diff(out[:, 0]) > 0)


def test_similarity_invariance():
    rng = np.random.default_rng(6)
    pts = rng.normal(size=(10, 2))
    angle, scale, shift = 0.7, 3.5, np.array([10.0, -4.0])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = pts @ rot.T * scale + shift
    for closed in [False, True]:
        a = refine_polyline(pts, SCHEME, 4, closed=closed) @ rot.T * scale + shift
        b = refine_polyline(moved, SCHEME, 4, closed=closed)
        np.testing.assert_allclose(a, b, atol=1e-11 * scale)


def test_reversal_reverses_output():
    rng = np.random.default_rng(7)
    pts = rng.normal(size=(11, 3))
    out = refine_polyline(pts, SCHEME, 4)
    back = refine_polyline(pts[::-1], SCHEME, 4)
    np.testing.assert_allclose(back[::-1], out, atol=1e-12)
    closed = refine_polyline(pts, SCHEME, 3, closed=True)
    closed_back = refine_polyline(pts[::-1], SCHEME, 3, closed=True)
    np.testing.assert_allclose(np.roll(closed_back[::-1], -7, axis=0), closed, atol=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
def test_too_tight_not_a_knot_end_is_the_semicircle_rule(dim):
    """Where the extrapolated end axis asks for more than a semicircle on the end chord
    (here |V_A x AB| = 2.98), it is reduced to the semicircle [SD] with a cosine to
    match, so the end span's new point is placed like any other: on an arc through
    the span's ends, at the distance ratio sqrt(d1) : sqrt(d2), within the disk on
    the chord (the old mismatched cosine missed the ratio by 16 %)."""
    pts = np.array([[120, 80], [140, 120], [150, 100], [160, 80], [180, 120]], dtype=float)
    if dim == 3:
        pts = np.column_stack((pts, np.zeros(5))) @ rotation(np.random.default_rng(2)).T
    out = refine_polyline(pts, SCHEME, 1, start="not-a-knot", end="not-a-knot")
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    for a, b, new, ratio in (
        (pts[0], pts[1], out[1], d[0] / d[1]),
        (pts[4], pts[3], out[7], d[3] / d[2]),
    ):
        np.testing.assert_allclose(
            np.linalg.norm(new - a) / np.linalg.norm(new - b), np.sqrt(ratio)
        )
        assert np.linalg.norm(new - (a + b) / 2) <= np.linalg.norm(b - a) / 2
