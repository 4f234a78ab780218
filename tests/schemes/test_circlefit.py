"""circle-fit [CJ]: circle reproduction, the printed sign, normals, invariances, fuzzing."""

import numpy as np
import pytest

import circlesub.schemes.circlefit as cf  # (importing registers circle-fit)
from circlesub.schemes.batch import Batch
from circlesub.schemes.ends import EndCondition, EndKind, Ends
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.refine import refine, refine_polyline
from circlesub.schemes.stencil import end_stencil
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
from tests.helpers.profiles import sweep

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


# ------------------------------------------- the major-arc test against its definition

# The fit, the estimated normals and the major-arc test as first written
# (schemes/circlefit.py at 57dfb62): every test on every span, whole arrays. major_arcs
# computes each test only where it can still hold, with the same expressions, and the
# normals only at those points: its decisions and the step's bits must be these.


def reference_unit2(v):
    length = cf.norm(v)
    return v / cf.nonzero(length)[..., None], length


def reference_perp(v):
    return np.stack((-v[..., 1], v[..., 0]), axis=-1)


def reference_circle_tangent(prev, x, nxt):
    u_in, d_in = reference_unit2(x - prev)
    u_out, d_out = reference_unit2(nxt - x)
    total = cf.nonzero(d_in + d_out)
    return (d_out / total)[..., None] * u_in + (d_in / total)[..., None] * u_out


def reference_left_normal(tangent, fallback):
    t, length = reference_unit2(tangent)
    if not (length > 0).all():
        t = np.where((length > 0)[..., None], t, reference_unit2(fallback)[0])
    return reference_perp(t)


def reference_estimate_normals(batch, ends):
    topo = batch.topology
    p = batch.points
    pv, nx = topo.shift(p, -1, axis=0), topo.shift(p, 1, axis=0)
    fallback = p - pv
    starts = topo.first[~batch.closed & (batch.sizes > 0)]
    fallback[starts] = nx[starts] - p[starts]
    normals = reference_left_normal(reference_circle_tangent(pv, p, nx), fallback)
    opened = ~batch.closed & (batch.sizes > 0)
    if not opened.any():
        return normals
    st = end_stencil(batch, ends)
    a, b, c, _ = st.points(p)
    start = np.array([True, False])[:, None, None]
    chord = np.where(start, b - a, a - b)
    three = np.where(start, reference_circle_tangent(c, a, b), reference_circle_tangent(b, a, c))
    z = st.vector
    dummy = np.where(start, reference_circle_tangent(z, a, b), reference_circle_tangent(b, a, z))
    tangent = chord
    for kind, value in (
        (EndKind.CONSTANT_CURVATURE, three),
        (EndKind.FIXED_DIRECTION, st.vector),
        (EndKind.DUMMY_POINT, dummy),
    ):
        tangent = np.where(st.is_(kind)[..., None], value, tangent)
    end_n = reference_left_normal(tangent, chord)
    normals[topo.first[opened]] = end_n[0, opened]
    normals[topo.last[opened]] = end_n[1, opened]
    return normals


def reference_fit_points(a, b, na, nb):
    chord = b - a
    mean = na + nb
    one_plus_cos = 0.5 * cf._dot(mean, mean)
    opposite = one_plus_cos <= cf.OPPOSITE
    half = cf._cross(nb, na) / np.where(opposite, 1.0, one_plus_cos)
    offset = 0.5 * half / (1.0 + np.sqrt(1.0 + half * half))
    offset[opposite] = 0.0
    perp = reference_perp(chord)
    q = a + 0.5 * chord + offset[:, None] * perp
    y, length = reference_unit2(perp)
    nq = np.where((cf._dot(y, mean) < 0)[:, None], -y, y)
    if not (length > 0).all():
        mean_unit, mean_len = reference_unit2(mean)
        fallback = np.where((mean_len > 0)[:, None], mean_unit, na)
        nq = np.where((length > 0)[:, None], nq, fallback)
    return q, nq


def reference_major_arcs(batch, normals, ends, nxt, n_nxt):
    topo = batch.topology
    chord = nxt - batch.points
    na, nb = normals, n_nxt
    mean = na + nb
    along = cf._dot(mean, chord)
    same = along * along <= cf.SYMMETRIC**2 * cf._dot(chord, chord)
    one_plus_cos = 0.5 * cf._dot(mean, mean)
    same &= np.abs(cf._cross(nb, na)) > cf.MIN_MAJOR_TURN * one_plus_cos
    same &= one_plus_cos > cf.OPPOSITE
    chord, _ = reference_unit2(chord)
    est = normals if batch.normals is None else reference_estimate_normals(batch, ends)
    ea, eb = est, topo.shift(est, 1, axis=0)
    agree = np.abs(cf._dot(ea + eb, chord)) <= cf.SYMMETRIC
    parallel = (np.abs(cf._cross(na, ea)) <= cf.SYMMETRIC) & (
        np.abs(cf._cross(nb, eb)) <= cf.SYMMETRIC
    )
    parallel &= (cf._dot(na, ea) > 0) == (cf._dot(nb, eb) > 0)
    same &= agree & parallel & (cf._cross(ea, chord) > 0)
    real = np.ones_like(same)
    opened = ~batch.closed & (batch.sizes > 0)
    if opened.any():
        first, last = topo.first[opened], topo.last[opened]
        real[first] = real[np.maximum(last - 1, first)] = False
        same[last] = agree[last] = False
    return cf.supported_by_data(batch, same, agree, real)


def reference_fit_step(batch, normals, ends):
    topo = batch.topology
    p = batch.points
    nxt, n_nxt = topo.shift(p, 1, axis=0), topo.shift(normals, 1, axis=0)
    q, nq = reference_fit_points(p, nxt, normals, n_nxt)
    major = reference_major_arcs(batch, normals, ends, nxt, n_nxt)
    if major.any():
        q[major], nq[major] = cf._major_points(p[major], nxt[major], normals[major], n_nxt[major])
    points, offsets = topo.interleave_all(p, q)
    new_normals, _ = topo.interleave_all(normals, nq)
    return Batch(points, offsets, batch.closed, new_normals), major


def turning(rng, n, cos):
    """``n`` points whose every turn has the cosine ``cos`` (left or right at random),
    with edge lengths over twelve orders of magnitude."""
    turn = np.arccos(cos) * rng.choice([-1.0, 1.0], n)
    heading = rng.uniform(0, 2 * np.pi) + np.cumsum(turn)
    edges = 10.0 ** rng.uniform(-6, 6, n)[:, None] * np.column_stack(
        (np.cos(heading), np.sin(heading))
    )
    return np.cumsum(edges, axis=0)


def fuzz_polyline(rng):
    """One polyline meant to sit on the tests' edges, and its circle's centre (else the
    origin): circles with a gap over 180 degrees (major arcs, also at open ends: four
    points on the circle), sparse or even, jittered to the mirror-image threshold;
    turns at TURN_COS's 90 degrees and around it, cusps, duplicates, collinear runs,
    edges from 1e-160 to 1, spacings of 1e-10 beside 1, hairpins."""
    n = int(rng.integers(1, 10))
    kind = int(rng.integers(-2, 8))
    radius = 10.0 ** rng.uniform(-3, 3)
    center = rng.normal(size=2) * radius
    if kind <= 1:  # a circle: a gap over 180 degrees, sparse, or evenly sampled
        if kind < 0:  # one gap of 190 to 340 degrees, the others small (often an end span)
            gaps = rng.uniform(0.05, 0.5, n)
            gaps[int(rng.integers(0, n))] = rng.uniform(1.05, 1.9) * np.pi
        elif kind == 0:
            gaps = rng.uniform(0.05, 1.6 * np.pi, n)
        else:
            gaps = np.full(n, 2 * np.pi / n)
        gaps *= min(1.0, 1.95 * np.pi / gaps.sum())
        angles = rng.uniform(0, 2 * np.pi) + rng.choice([-1, 1]) * np.cumsum(gaps)
        pts = center + radius * np.column_stack((np.cos(angles), np.sin(angles)))
        jitter = rng.choice([0.0, 0.0, 1e-13, 1e-10, 1e-8, 1e-6])
        return pts + jitter * radius * rng.normal(size=pts.shape), center
    if kind == 2:  # random zigzags: turns of every size
        return rng.normal(size=(n, 2)), np.zeros(2)
    if kind == 3:  # turns at, just below and just above about 90 degrees
        cos = rng.choice([cf.TURN_COS, cf.TURN_COS * (1 - 1e-9), cf.TURN_COS * (1 + 1e-9),
                          0.0, 1e-17, -1e-17, -cf.TURN_COS])  # fmt: skip
        return turning(rng, n, cos), np.zeros(2)
    if kind == 4:  # a small grid: duplicates, cusps, collinear runs
        return rng.integers(-2, 3, size=(n, 2)).astype(float), np.zeros(2)
    if kind == 5:  # edges from 1e-160 to 1
        steps = rng.normal(size=(n, 2)) * 10.0 ** rng.choice([-160.0, -80.0, -8.0, 0.0], (n, 1))
        return np.cumsum(steps, axis=0), np.zeros(2)
    if kind == 6:  # a circle sampled with spacings 1e-10 beside 1
        gaps = np.where(rng.random(n) < 0.5, 1e-10, 1.0)
        angles = np.cumsum(gaps)
        return center + radius * np.column_stack((np.cos(angles), np.sin(angles))), center
    # hairpins: a reversal at random points of a smooth arc
    angles = np.linspace(0, rng.uniform(0.5, 6.0), n)
    pts = center + radius * np.column_stack((np.cos(angles), np.sin(angles)))
    flip = rng.random(n) < 0.3
    pts[flip] = center + (pts[flip] - center)[:, ::-1]
    return pts, center


def fuzz_ends(rng, count):
    conds = []
    for _ in range(2 * count):
        kind = cf.CIRCLE_FIT_ENDS[int(rng.integers(0, len(cf.CIRCLE_FIT_ENDS)))]
        vector = None
        if kind in (EndKind.FIXED_DIRECTION, EndKind.DUMMY_POINT):
            vector = tuple(float(x) for x in rng.normal(size=2))
        conds.append(EndCondition(kind, vector))
    return Ends.build(conds[:count], conds[count:], count, 2)


def fuzz_batch(rng):
    made = [fuzz_polyline(rng) for _ in range(int(rng.integers(1, 6)))]
    polys, centers = [p for p, _ in made], [c for _, c in made]
    closed = list(rng.random(len(polys)) < 0.4)
    normals = None
    style = int(rng.integers(0, 4))
    if style:  # given: random unit, radial (inward or outward on circles), partly missing
        normals = []
        for p, center in zip(polys, centers, strict=True):
            given = rng.normal(size=p.shape) if style == 1 else p - center
            given *= rng.choice([-1.0, 1.0])
            given /= np.maximum(np.linalg.norm(given, axis=1), 1e-300)[:, None]
            given[~np.isfinite(given).all(axis=1) | (np.abs(given).sum(axis=1) == 0)] = [1, 0]
            if style == 3:
                given[rng.random(len(p)) < 0.5] = np.nan
            normals.append(given)
    batch = Batch.from_polylines(polys, closed, normals)
    return batch, fuzz_ends(rng, batch.count)


@pytest.mark.parametrize("seed", sweep(range(8), keep=2))
def test_major_arcs_decides_as_the_whole_array_test(seed):
    """On fuzzed and adversarial polylines, three steps each (the later ones on
    carried normals): the same major-arc decisions and the same bits as the test as
    first written. Also straight on the raw, unvalidated input (duplicates kept)."""
    rng = np.random.default_rng(seed)
    found = spans = 0
    for _ in range(150):
        batch, ends = fuzz_batch(rng)
        for _level in range(3):
            normals = cf.point_normals(batch, ends)
            want, major = reference_fit_step(batch, normals, ends)
            topo = batch.topology
            nxt, n_nxt = topo.shift(batch.points, 1, axis=0), topo.shift(normals, 1, axis=0)
            left = cf._fit(batch.points, nxt, normals, n_nxt)[2]
            np.testing.assert_array_equal(
                cf.major_arcs(batch, normals, ends, nxt, n_nxt, left), major
            )
            got = cf.fit_step(batch, normals, ends)
            assert got.points.tobytes() == want.points.tobytes()
            assert got.normals.tobytes() == want.normals.tobytes()
            found, spans = found + int(major.sum()), spans + len(major)
            batch = got
    # The fuzz reaches both answers (a set without major arcs would test little).
    assert 0 < found < spans


@pytest.mark.parametrize("seed", range(4))
def test_estimated_normals_are_the_whole_array_ones(seed):
    """Every end rule computed only where some end asks for it, each end with its own
    order, and the estimate at some points alone: the same bits as first written."""
    rng = np.random.default_rng(100 + seed)
    for _ in range(100):
        batch, ends = fuzz_batch(rng)
        want = reference_estimate_normals(batch, ends)
        assert cf.estimate_normals(batch, ends).tobytes() == want.tobytes()
        at = rng.permutation(len(batch.points))[: int(rng.integers(0, len(batch.points) + 1))]
        assert cf._estimate_at(batch, ends, at).tobytes() == want[at].tobytes()
