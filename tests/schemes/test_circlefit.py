"""circle-fit [CJ]: circle reproduction, the printed sign, normals, invariances, fuzzing."""

import numpy as np
import pytest

import circlesub.schemes.circlefit  # noqa: F401  (registers circle-fit)
from circlesub.schemes.batch import Batch
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.refine import refine, refine_polyline
from circlesub.schemes.testing import (
    EPS,
    assert_on_circle,
    circle_points,
    circle_rtol,
    edge_ratio,
    random_angles,
    refinement_rtol,
    spacing_ratio,
)

SCHEME = "circle-fit"
CENTER = np.array([3.0, -1.0])


def normal_atol(angles: np.ndarray, radius: float, depth: int) -> float:
    """Bound on how far a normal after ``depth`` steps is from the radial direction at
    its point (absolute, per component), for points at ``angles`` on a circle round
    CENTER.

    Every point is within ``delta`` of its exact place: the input's rounding (the
    cosine within 2 ulp, the product and the centre half an ulp each: ``3 sqrt 2 EPS``
    of the largest coordinate, 5 rounded up) plus circle_rtol. An estimated normal
    (the three-point circle's) turns with the three chords around its point, each by
    at most ``2 delta / h``: ``6 delta / h``; a new point's (the chord's normal) with
    its chord, ``h / 2**(depth - 1)`` long at the last step. The test's radial
    direction turns by ``delta / radius``; unit vectors round by a few EPS (8).
    """
    delta = 5 * EPS * (radius + np.abs(CENTER).max()) + circle_rtol(angles) * radius
    h = 2 * radius * np.sin(np.diff(angles).min() / 2)
    return max(6, 2 * 2.0 ** (depth - 1)) * delta / h + delta / radius + 8 * EPS


def radial(pts: np.ndarray, center: np.ndarray = CENTER) -> np.ndarray:
    d = pts - center
    return d / np.linalg.norm(d, axis=1)[:, None]


def printed_sign_closed(p: np.ndarray, normals: np.ndarray, depth: int) -> np.ndarray:
    """A plain span-by-span reading of [CJ] with the paper's printed sign of the offset.

    Local frame x, y; theta, phi the normal angles in it; the printed
    ``q = (a + b)/2 - (1/2) tan(beta/2) (b - a)^perp``.
    """
    for _ in range(depth):
        out, nout = [], []
        n = len(p)
        for j in range(n):
            a, b = p[j], p[(j + 1) % n]
            na, nb = normals[j], normals[(j + 1) % n]
            x = (b - a) / np.linalg.norm(b - a)
            y = np.array([-x[1], x[0]])
            theta = np.arctan2(na @ y, na @ x)
            phi = np.arctan2(nb @ y, nb @ x)
            beta = (theta - phi) / 2
            perp = np.array([-(b - a)[1], (b - a)[0]])
            q = (a + b) / 2 - 0.5 * np.tan(beta / 2) * perp
            out += [a, q]
            nout += [na, y if y @ (na + nb) > 0 else -y]
        p, normals = np.array(out), np.array(nout)
    return p


# ---------------------------------------------------------------- point counts


def test_normals_carried_for_every_output_point():
    angles = np.array([0.0, 0.4, 1.1, 1.5])
    pts = circle_points(angles, 2.0, CENTER)
    batch = Batch(pts, np.array([0, 4]), np.array([False]))
    once = refine(batch, SCHEME, 1)
    assert once.normals is not None and once.normals.shape == (7, 2)
    # Unit vectors v / sqrt(v . v): 2 EPS per component, and hypot's 1 ulp.
    np.testing.assert_allclose(np.hypot(*once.normals.T), 1.0, rtol=0, atol=4 * EPS)
    # Estimated normals point left of travel (inward on this counter-clockwise arc).
    atol = normal_atol(angles, 2.0, 1)
    np.testing.assert_allclose(once.normals, -radial(once.points), rtol=0, atol=atol)
    # A second step from the carried normals equals two steps at once, up to the
    # gate's rescaling of given normals to unit length (they are unit to 2 EPS, so
    # it moves them by up to 4 EPS, and the points with them, inside refinement_rtol).
    # Bit equality held for these very bits, but not for 7 % of the inputs moved by
    # 1 or 2 ulp (another libm's cosine): 1 ulp apart.
    twice = refine(once, SCHEME, 1)
    atol = circle_rtol(angles) * np.abs(pts).max()
    np.testing.assert_allclose(twice.points, refine(batch, SCHEME, 2).points, rtol=0, atol=atol)


def test_given_normals_are_kept_at_old_points():
    angles = np.array([0.0, 0.4, 1.1, 1.5, 2.0])
    pts = circle_points(angles, 2.0, CENTER)
    normals = radial(pts)  # outward
    batch = Batch(pts, np.array([0, 5]), np.array([False]), normals)
    out = refine(batch, SCHEME, 3)
    # Kept, but rescaled to unit length: |normals| is 1 to 2 EPS, hypot's ulp and the
    # quotient's half: 4 EPS. (1e-16, less than one ulp of 1, held on these points only.)
    np.testing.assert_allclose(out.normals[::8], normals, rtol=0, atol=4 * EPS)
    atol = normal_atol(angles, 2.0, 3)
    np.testing.assert_allclose(out.normals, radial(out.points), rtol=0, atol=atol)


# ---------------------------------------------------------------- circles


@pytest.mark.parametrize("n", [3, 4, 7, 30, 1000])
@pytest.mark.parametrize("normals", ["estimated", "inward", "outward"])
def test_closed_circle_uneven_spacing(n, normals):
    rng = np.random.default_rng(n)
    # Spans below a semicircle: [CJ] takes the arc nearest the chord.
    angles = random_angles(rng, n, max_gap=3.0)
    pts = circle_points(angles, 2.5, CENTER)
    given = {"estimated": None, "inward": -radial(pts), "outward": radial(pts)}[normals]
    depth = 8 if n < 100 else 6
    out = refine_polyline(pts, SCHEME, depth, closed=True, normals=given)
    assert len(out) == n * 2**depth
    assert_on_circle(out, CENTER, 2.5, rtol=circle_rtol(angles, closed=True))
    # ... and in order round the circle (no folding).
    turn = np.diff(np.unwrap(np.arctan2(*(out - CENTER).T[::-1])))
    assert (turn > 0).all()


@pytest.mark.parametrize("n", [3, 4, 9, 200, 1000])
@pytest.mark.parametrize("normals", ["estimated", "inward", "outward"])
def test_open_arc_constant_curvature(n, normals):
    rng = np.random.default_rng(100 + n)
    angles = random_angles(rng, n, span=5.0)
    pts = circle_points(angles, 3.0, (0.5, 0.25))
    c = np.array([0.5, 0.25])
    given = {"estimated": None, "inward": -radial(pts, c), "outward": radial(pts, c)}[normals]
    depth = 8 if n < 100 else 5
    out = refine_polyline(pts, SCHEME, depth, normals=given, start="constant-curvature")
    assert len(out) == (n - 1) * 2**depth + 1
    assert_on_circle(out, c, 3.0, rtol=circle_rtol(angles))


def in_order(out: np.ndarray, center: np.ndarray, closed: bool) -> bool:
    """Each step turns the same way by less than a quarter turn (no fold, no loop),
    and the turns add up to the input's (a full turn when closed)."""
    pts = np.vstack((out, out[:1])) if closed else out
    angle = np.arctan2(*(pts - center).T[::-1])
    step = np.angle(np.exp(1j * np.diff(angle)))  # each step in (-pi, pi]
    return bool((step > 0).all() or (step < 0).all()) and bool(np.abs(step).max() < np.pi / 2)


@pytest.mark.parametrize("angles", [[0.0, 0.5, 1.0], [0.0, 2.5, 3.0], [0.0, 0.3, 0.6, 0.9]])
@pytest.mark.parametrize("normals", ["estimated", "inward", "outward"])
@pytest.mark.parametrize("turn", [1, -1])
def test_closed_circle_with_a_gap_over_180_degrees(angles, normals, turn):
    """A closing or inner span of 300 or 237 degrees is refined along its own arc,
    the major one: on the circle and in order (it folded back over the minor arc)."""
    pts = circle_points(turn * np.array(angles), 2.5, CENTER)
    given = {"estimated": None, "inward": -radial(pts), "outward": radial(pts)}[normals]
    out = refine_polyline(pts, SCHEME, 6, closed=True, normals=given)
    assert_on_circle(out, CENTER, 2.5, rtol=circle_rtol(angles, closed=True))
    assert in_order(out, CENTER, closed=True)
    turns = np.angle(np.exp(1j * np.diff(np.arctan2(*(out - CENTER).T[::-1]))))
    assert np.sign(turns[0]) == turn


@pytest.mark.parametrize(
    "angles",
    [
        [0.0, 3 * np.pi / 4, 3 * np.pi / 2],  # 270 degrees on 3 points
        [0.0, 0.3, 3.9, 4.2],  # an inner span of 206 degrees
        [0.0, 3.6, 3.9, 4.2],  # an end span of 206 degrees (4 points on the circle)
        [0.0, 0.3, 0.6, 4.7],  # and at the far end
    ],
)
@pytest.mark.parametrize("normals", ["estimated", "inward", "outward"])
def test_open_arc_over_180_degrees(angles, normals):
    pts = circle_points(angles, 3.0, CENTER)
    given = {"estimated": None, "inward": -radial(pts), "outward": radial(pts)}[normals]
    out = refine_polyline(pts, SCHEME, 6, normals=given)
    assert_on_circle(out, CENTER, 3.0, rtol=circle_rtol(angles))
    assert in_order(out, CENTER, closed=False)


def test_hairpin_at_an_end_makes_no_loop():
    """The first three points (issue 10) lie on a circle of radius 13 that sees the
    first span as its major arc, but constant-curvature's end normal is that circle's
    by construction: no evidence, so the span takes the minor arc."""
    pts = np.array([[0, 0], [10, 0], [5, 1], [3, 4], [4, 8]], dtype=float)
    out = refine_polyline(pts, SCHEME, 5, start="constant-curvature", end="constant-curvature")
    assert out[:, 1].min() > -5.0 and out[:, 1].max() <= 8.0


def test_clockwise_circle():
    rng = np.random.default_rng(7)
    angles = random_angles(rng, 12, max_gap=2.0)[::-1]
    pts = circle_points(angles, 0.3, CENTER)
    out = refine_polyline(pts, SCHEME, 8, closed=True)
    assert_on_circle(out, CENTER, 0.3, rtol=circle_rtol(angles, closed=True))


def test_natural_end_is_not_circular_but_finite():
    angles = np.linspace(0, 2, 6)
    pts = circle_points(angles, 1.0)
    out = refine_polyline(pts, SCHEME, 5, start="natural", end="natural")
    assert np.isfinite(out).all()
    r = np.hypot(*out.T)
    assert np.abs(r[:32] - 1).max() > 1e-4  # the end span is flattened (by 0.011)
    # The inner spans are not: their normals are the points' own.
    assert np.abs(r[64:-64] - 1).max() <= circle_rtol(angles) + EPS  # + hypot's ulp


def test_not_a_knot_is_refused_by_name():
    with pytest.raises(SchemeError, match="natural, constant-curvature, fixed-direction"):
        refine_polyline(np.eye(2), SCHEME, 1, start="not-a-knot")


def test_three_d_is_refused():
    with pytest.raises(SchemeError, match="2D"):
        refine_polyline(np.eye(3), SCHEME, 1)


def test_printed_sign_leaves_the_circle():
    rng = np.random.default_rng(3)
    angles = random_angles(rng, 9, max_gap=2.0)
    pts = circle_points(angles, 2.5, CENTER)
    for normals in (radial(pts), -radial(pts)):
        ours = refine_polyline(pts, SCHEME, 4, closed=True, normals=normals)
        assert_on_circle(ours, CENTER, 2.5, rtol=circle_rtol(angles, closed=True))
        printed = printed_sign_closed(pts, normals, 4)
        np.testing.assert_array_equal(printed[::16], ours[::16])  # same old points
        err = np.abs(np.linalg.norm(printed - CENTER, axis=1) - 2.5).max() / 2.5
        assert err > 1e-2  # a property, far from any rounding (circle_rtol: 1e-13)


# ---------------------------------------------------------------- lines, invariance


@pytest.mark.parametrize("closed", [False, True])
def test_straight_line_stays_straight(closed):
    rng = np.random.default_rng(11)
    t = np.sort(rng.uniform(0, 5, 9))
    pts = np.column_stack((t, 0.5 * t - 1))
    if closed:  # a closed polyline along one line: there and back
        pts = np.concatenate((pts, pts[-2:0:-1] * [1, 1]))
    out = refine_polyline(pts, SCHEME, 6, closed=closed)
    # A line is a circle of infinite radius: refinement_rtol relative to the largest
    # coordinate (and the test's own 0.5 x - 1, half an ulp).
    atol = (refinement_rtol(spacing_ratio(t)) + EPS) * np.abs(pts).max()
    np.testing.assert_allclose(out[:, 1], 0.5 * out[:, 0] - 1, rtol=0, atol=atol)
    assert np.isfinite(out).all()


@pytest.mark.parametrize("closed", [False, True])
def test_similarity_invariance(closed):
    rng = np.random.default_rng(12)
    pts = rng.normal(size=(9, 2))
    angle, scale, shift = 0.7, 3.5, np.array([10.0, -4.0])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = scale * pts @ rot.T + shift
    out = refine_polyline(pts, SCHEME, 5, closed=closed)
    expected = scale * out @ rot.T + shift
    atol = refinement_rtol(edge_ratio(pts, closed)) * np.abs(expected).max()
    np.testing.assert_allclose(
        refine_polyline(moved, SCHEME, 5, closed=closed), expected, rtol=0, atol=atol
    )
    # Exact: negating y commutes with every operation (rounding is symmetric).
    mirror = pts * [1, -1]
    np.testing.assert_array_equal(refine_polyline(mirror, SCHEME, 5, closed=closed), out * [1, -1])


@pytest.mark.parametrize("closed", [False, True])
def test_reversing_reverses(closed):
    rng = np.random.default_rng(13)
    pts = rng.normal(size=(8, 2))
    out = refine_polyline(pts, SCHEME, 5, closed=closed)
    back = refine_polyline(pts[::-1], SCHEME, 5, closed=closed)
    if closed:  # the reversed closed polyline starts at the old last point
        back = np.roll(back[::-1], 1 - 2**5, axis=0)
    atol = refinement_rtol(edge_ratio(pts, closed)) * np.abs(pts).max()
    np.testing.assert_allclose(back[::-1] if not closed else back, out, rtol=0, atol=atol)


def test_reversing_with_fixed_directions():
    pts = circle_points(np.array([0.1, 0.5, 1.4, 1.9]), 1.0)
    pts[1] += [0, 0.1]  # off the circle
    t0, t1 = [0.3, 1.0], [-1.0, 0.2]
    fwd = refine_polyline(
        pts,
        SCHEME,
        4,
        start={"type": "fixed-direction", "tangent": t0},
        end={"type": "fixed-direction", "tangent": t1},
    )
    back = refine_polyline(
        pts[::-1],
        SCHEME,
        4,
        start={"type": "fixed-direction", "tangent": [-x for x in t1]},
        end={"type": "fixed-direction", "tangent": [-x for x in t0]},
    )
    atol = refinement_rtol(edge_ratio(pts)) * np.abs(pts).max()
    np.testing.assert_allclose(back[::-1], fwd, rtol=0, atol=atol)


def test_batch_equals_separate_polylines():
    rng = np.random.default_rng(15)
    polys = [rng.normal(size=(n, 2)) for n in (2, 5, 3, 9)]
    closed = [False, True, True, False]
    given = [None, None, radial(polys[2], np.zeros(2)), None]
    batch = Batch.from_polylines(polys, closed, given)
    out = refine(batch, SCHEME, 3)
    for k, (p, c, g) in enumerate(zip(polys, closed, given, strict=True)):
        alone = refine_polyline(p, SCHEME, 3, closed=c, normals=g)
        np.testing.assert_array_equal(out.polyline(k), alone)


# ---------------------------------------------------------------- degenerate input


def test_opposite_normals_fall_back_to_the_midpoint():
    pts = np.array([[0.0, 0.0], [1.0, 0.0]])
    out = refine_polyline(pts, SCHEME, 1, normals=[[0, 1], [0, -1]])
    np.testing.assert_array_equal(out[1], [0.5, 0.0])
