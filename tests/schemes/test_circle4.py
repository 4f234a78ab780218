"""circle-four-point [SD]: circle reproduction, the printed pitfalls, invariances."""

import numpy as np
import pytest

from circlesub.schemes import refine_polyline
from circlesub.schemes.testing import (
    EPS,
    assert_on_circle,
    circle_error,
    circle_points,
    circle_rtol,
    edge_ratio,
    random_angles,
    refinement_rtol,
    spacing_ratio,
)
from tests.helpers.reference import circle_four_point_closed

SCHEME = "circle-four-point"
#: Not-a-knot ends extrapolate the end axis by the end gap ratio at every level (see
#: test_not_a_knot_conditioning), so their rounding has no circle_rtol form. Measured
#: on 2,000 random open arcs with neighbouring gaps within a factor 12 (3 to 200 points,
#: 2D and 3D, depth 4 to 8, every point moved by up to 2 ulp): off the circle by at most
#: 1.3e4 EPS (2.9e-12, four points in 3D); this allows ten times that.
NOT_A_KNOT_RTOL = 3e-11


def open_arc_rtol(end: str, angles: np.ndarray) -> float:
    return NOT_A_KNOT_RTOL if end == "not-a-knot" else circle_rtol(angles)


def rotation(rng: np.random.Generator) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q


@pytest.mark.parametrize("n", [3, 4, 7, 30, 1000])
@pytest.mark.parametrize("placement", ["geometric", "bisector"])
def test_closed_circle_any_spacing_2d(n, placement):
    rng = np.random.default_rng(n)
    angles = random_angles(rng, n)
    pts = circle_points(angles, 2.5, (3.0, -1.0))
    depth = 8 if n < 100 else 3
    out = refine_polyline(pts, SCHEME, depth, closed=True, placement=placement)
    assert len(out) == n * 2**depth
    assert_on_circle(out, (3.0, -1.0), 2.5, rtol=circle_rtol(angles, closed=True))


@pytest.mark.parametrize("n", [3, 5, 40])
def test_closed_circle_tilted_3d(n):
    rng = np.random.default_rng(10 + n)
    rot = rotation(rng)
    center = (1.0, 2.0, -3.0)
    angles = random_angles(rng, n)
    pts = circle_points(angles, 0.7, center, rot)
    out = refine_polyline(pts, SCHEME, 8, closed=True)
    assert_on_circle(out, center, 0.7, normal=rot[:, 2], rtol=circle_rtol(angles, closed=True))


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
    normal = None if dim == 2 else rot[:, 2]
    assert_on_circle(out, center, 3.0, normal=normal, rtol=open_arc_rtol(end, angles))


def test_not_a_knot_conditioning():
    """Not-a-knot extrapolates V_A = V_B + k (V_B - V_C) with k = |AB|/|BC|, so the
    input's own rounding (a chord h long has its direction only to eps/h) is amplified
    by k at each level: with gap ratios in the thousands the arc is kept to ~1e-9
    (2.2e-10 here; 7.6e-10 at worst with the points moved by up to 2 ulp, in 1,600
    runs), not to circle_rtol. Constant curvature has no such amplification."""
    worst_nak = 0.0
    for seed in range(40):
        rng = np.random.default_rng(seed)
        angles = random_angles(rng, 9, span=5.0)
        pts = circle_points(angles, 3.0)
        nak = refine_polyline(pts, SCHEME, 8, start="not-a-knot", end="not-a-knot")
        cc = refine_polyline(pts, SCHEME, 8, start="constant-curvature", end="constant-curvature")
        worst_nak = max(worst_nak, circle_error(nak, (0, 0), 3.0))
        assert circle_error(cc, (0, 0), 3.0) <= circle_rtol(angles)
    assert worst_nak < 1e-8  # the measured worst, times 13


@pytest.mark.parametrize("end", ["not-a-knot", "constant-curvature"])
def test_gap_wider_than_a_semicircle(end):
    angles = [0.0, 0.5, 1.0]
    pts = circle_points(angles, 1.0)  # the closing span is 300 degrees
    out = refine_polyline(pts, SCHEME, 8, closed=True)
    assert_on_circle(out, (0, 0), 1.0, rtol=circle_rtol(angles, closed=True))
    # Open: an interior span of 195 degrees, and end spans of 195 and 200 degrees
    # (four real points on one circle around each). Not-a-knot's end gap ratios of 11
    # put these 7,200 EPS (1.6e-12) off at worst with the points moved by 2 ulp.
    for angles in ([0.0, 0.3, 3.7, 4.0], [0.0, 3.4, 3.7, 4.0], [0.0, 0.3, 0.6, 4.1]):
        out = refine_polyline(circle_points(angles, 1.0), SCHEME, 8, start=end, end=end)
        assert_on_circle(out, (0, 0), 1.0, rtol=open_arc_rtol(end, np.array(angles)))


HAIRPIN = np.array([[0, 0], [10, 0], [5, 1], [3, 4], [4, 8]], dtype=float)  # issue 10


@pytest.mark.parametrize("end", ["constant-curvature", "not-a-knot"])
def test_hairpin_at_an_end_takes_the_minor_arc(end):
    """The end axis agrees with the next circle by construction, which is no evidence
    of a circle: the first new point is the paper's, on the minor arc, and the curve
    stays near the input (it drew a loop down to y = -24.9 before)."""
    out = refine_polyline(HAIRPIN, SCHEME, 5, start=end, end=end)
    if end == "constant-curvature":
        # To the 6 decimals given: half a unit of the last one (the refinement's own
        # rounding, 1e-14 here, is far inside the 1.5e-7 the value leaves).
        np.testing.assert_allclose(out[16], [5.866451, -0.971093], rtol=0, atol=5e-7)
    assert out[:, 1].min() > -2.0 and out[:, 1].max() <= 8.0


def test_three_point_hairpin_takes_the_minor_arc():
    """Three points on a circle with a 236-degree end span: both axes of that span
    come from end conditions, so it is not taken as the major arc (the same data as
    a hairpin); the new point lies on a minor arc, in the disk on the chord."""
    pts = circle_points([0.0, 0.4, 4.5], 1.0)
    new = refine_polyline(pts, SCHEME, 1, start="constant-curvature", end="constant-curvature")[3]
    chord_mid, half = (pts[1] + pts[2]) / 2, np.linalg.norm(pts[2] - pts[1]) / 2
    # Inside by 0.28 of 0.89, far beyond any rounding: no allowance needed.
    assert np.linalg.norm(new - chord_mid) <= half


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
    # Two forms of one step, the reference with BLAS norms: measured on 1,500 random
    # inputs like this one, at most 10.7 EPS of the largest coordinate apart (1.2 here).
    np.testing.assert_allclose(
        refine_polyline(pts, SCHEME, 1, closed=True),
        circle_four_point_closed(pts),
        rtol=0,
        atol=64 * EPS * np.abs(pts).max(),
    )


@pytest.mark.parametrize("misprint", ["printed_apex", "printed_weight", "printed_r_order"])
def test_each_printed_misprint_breaks_circles(misprint):
    rng = np.random.default_rng(8)
    angles = random_angles(rng, 9, max_gap=2.0)
    pts = circle_points(angles, 1.0)
    assert_on_circle(circle_four_point_closed(pts), (0, 0), 1.0, rtol=circle_rtol(angles, True))
    printed = circle_four_point_closed(pts, **{misprint: True})
    # Each misprint leaves the circle by 0.09 to 0.65: 1e-3 is far from both that and
    # any rounding (circle_rtol, 1e-13).
    assert circle_error(printed, (0, 0), 1.0) > 1e-3


def test_straight_line_stays_straight():
    rng = np.random.default_rng(4)
    t = np.sort(rng.uniform(0, 10, 12))
    pts = np.column_stack((t, 2 * t + 1, -t))
    size = np.abs(pts).max()
    for end in ["natural", "not-a-knot", "constant-curvature"]:
        out = refine_polyline(pts, SCHEME, 5, start=end, end=end)
        # A line is a circle of infinite radius: the same rounding models, relative
        # to the largest coordinate (and the test's own 2 x + 1, half an ulp).
        rtol = NOT_A_KNOT_RTOL if end == "not-a-knot" else refinement_rtol(spacing_ratio(t))
        atol = (rtol + EPS) * size
        np.testing.assert_allclose(out[:, 1], 2 * out[:, 0] + 1, rtol=0, atol=atol)
        np.testing.assert_allclose(out[:, 2], -out[:, 0], rtol=0, atol=atol)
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
        atol = refinement_rtol(edge_ratio(pts, closed)) * np.abs(b).max()
        np.testing.assert_allclose(a, b, rtol=0, atol=atol)


def test_reversal_reverses_output():
    rng = np.random.default_rng(7)
    pts = rng.normal(size=(11, 3))
    out = refine_polyline(pts, SCHEME, 4)
    back = refine_polyline(pts[::-1], SCHEME, 4)
    atol = refinement_rtol(edge_ratio(pts)) * np.abs(pts).max()
    np.testing.assert_allclose(back[::-1], out, rtol=0, atol=atol)
    closed = refine_polyline(pts, SCHEME, 3, closed=True)
    closed_back = refine_polyline(pts[::-1], SCHEME, 3, closed=True)
    atol = refinement_rtol(edge_ratio(pts, closed=True)) * np.abs(pts).max()
    np.testing.assert_allclose(np.roll(closed_back[::-1], -7, axis=0), closed, rtol=0, atol=atol)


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
        # The ratio of the distances is the step's placement ratio. One step, so no
        # not-a-knot amplification: refinement_rtol's rounding on each distance (22 or
        # more), and 4 EPS for the norms and quotients of both sides.
        np.testing.assert_allclose(
            np.linalg.norm(new - a) / np.linalg.norm(new - b),
            np.sqrt(ratio),
            rtol=2 * refinement_rtol(edge_ratio(pts)) * np.abs(pts).max() / d.min() + 4 * EPS,
        )
        assert np.linalg.norm(new - (a + b) / 2) <= np.linalg.norm(b - a) / 2
