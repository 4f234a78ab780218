"""The stroke fitter (circlesub.schemes.fit): the two-sided promise, circles, corners,
straight runs, G1 joins, bounded arms, strokes from the edge of what can be drawn.

Distances are measured here independently of the fitter: the path evaluated by de
Casteljau's construction at many parameters, distances to polylines by brute force.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from circlesub.schemes import SchemeError
from circlesub.schemes.fit import Parameters, Path, Smoothed, smooth_stroke, smooth_strokes
from circlesub.schemes.fit.circle import QUARTER_ERROR
from tests.helpers.profiles import examples, sweep
from tests.helpers.strokes import circle, families, issue_strokes, sample, square

#: De Casteljau samples per segment of the independent measure.
SAMPLES = 200


def path_points(path: Path, count: int = SAMPLES) -> np.ndarray:
    """The path evaluated densely by de Casteljau's construction (a line: its chord)."""
    t = np.linspace(0.0, 1.0, count)[:, None]
    out = [path.start[None, :]]
    p0 = path.start
    for (c1, c2, p3), line in zip(path.controls, path.straight, strict=True):
        if line:
            out.append(p0 + t * (p3 - p0))
        else:
            a, b, c = p0 + t * (c1 - p0), c1 + t * (c2 - c1), c2 + t * (p3 - c2)
            ab, bc = a + t * (b - a), b + t * (c - b)
            out.append(ab + t * (bc - ab))
        p0 = p3
    if path.closed:
        out.append(p0 + t * (path.start - p0))
    return np.vstack(out)


def distance_to(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance of each point from the polyline (brute force, in blocks)."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    den = np.maximum((ab * ab).sum(axis=1), 1e-300)
    out = np.empty(len(points))
    for k in range(0, len(points), 64):
        p = points[k : k + 64, None, :]
        t = np.clip(((p - a) * ab).sum(axis=2) / den, 0, 1)
        out[k : k + 64] = np.sqrt(((p - (a + t[..., None] * ab)) ** 2).sum(axis=2)).min(axis=1)
    return out


def sampling_slack(path: Path) -> float:
    """How far the true path can be from its dense samples: a chord of a cubic whose
    second derivative is at most ``M`` strays at most ``M h^2 / 8`` from it, with the
    parameter step ``h`` and ``M`` at most 6 times the largest second difference of the
    control points (Bernstein bound)."""
    p0 = np.vstack([path.start, path.controls[:-1, 2]])
    c = np.stack([p0, path.controls[:, 0], path.controls[:, 1], path.controls[:, 2]], 1)
    second = np.linalg.norm(c[:, 2:] - 2 * c[:, 1:-1] + c[:, :-2], axis=2).max()
    return float(6 * second / (8 * (SAMPLES - 1) ** 2))


def check_promise(points: np.ndarray, closed: bool, result, tolerance: float) -> None:
    """Every input point within ``tolerance`` of the path (of the polyline of its dense
    samples, up to how far that can be from the path) and every sample of the path
    within it of the stroke, as measured here; the fit's own report no smaller."""
    path = result.path
    curve = path_points(path)
    stroke = np.vstack([points, points[:1]]) if closed else points
    slack = sampling_slack(path)
    deviation = float(distance_to(points, curve).max())
    stray = float(distance_to(curve, stroke).max())
    assert deviation <= tolerance + slack, (deviation, tolerance)
    assert stray <= tolerance * (1 + 1e-9), (stray, tolerance)  # samples lie on the path
    assert result.deviation >= deviation - slack - 1e-12 * tolerance
    assert result.deviation <= tolerance


def joins(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Incoming and outgoing directions at every join that is not a corner."""
    c = path.controls
    ends = np.vstack([path.start, c[:-1, 2]])
    out = np.where(path.straight[:, None], c[:, 2] - ends, c[:, 0] - ends)
    inc = np.where(path.straight[:, None], c[:, 2] - ends, c[:, 2] - c[:, 1])
    nxt = np.arange(1, len(c) + (1 if path.closed else 0)) % len(c)
    prev = nxt - 1
    smooth = ~path.corner[nxt]
    return inc[prev[smooth]], out[nxt[smooth]]


@st.composite
def noisy_strokes(draw):
    kind = draw(st.sampled_from(["arc", "wave", "polygon", "line", "spiral"]))
    n = draw(st.integers(20, 300))
    sigma = draw(st.floats(0.0, 1.0))
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    t = np.sort(rng.uniform(0, 1, n))
    if kind == "arc":
        r, sweep = draw(st.floats(5, 80)), draw(st.floats(0.3, 2 * np.pi))
        pts = r * np.c_[np.cos(sweep * t), np.sin(sweep * t)]
    elif kind == "wave":
        pts = np.c_[100 * t, 10 * np.sin(draw(st.floats(1, 12)) * t)]
    elif kind == "polygon":
        k = draw(st.integers(3, 6))
        ang = 2 * np.pi * np.arange(k + 1) / k
        corners = 40 * np.c_[np.cos(ang), np.sin(ang)]
        f = t * k
        i = np.minimum(f.astype(int), k - 1)
        pts = corners[i] + (f - i)[:, None] * (corners[i + 1] - corners[i])
    elif kind == "spiral":
        a = 6 * np.pi * t
        pts = (5 + 3 * a)[:, None] * np.c_[np.cos(a), np.sin(a)]
    else:
        pts = np.c_[100 * t, 0.3 * t]
    pts = pts + rng.normal(0, sigma, pts.shape)
    closed = kind == "polygon" and draw(st.booleans())
    return pts, closed, draw(st.floats(0.2, 5.0))


@settings(max_examples=examples(0.4))
@given(noisy_strokes())
def test_the_promise_holds_both_ways(case) -> None:
    pts, closed, tol = case
    check_promise(pts, closed, smooth_stroke(pts, tol, closed), tol)


# Walks on a pixel grid that double back along their own edges, as traced pixel art
# does (an Inkscape tutorial's trace was refused: input point 0.56 from the curve at
# T 0.3). The last resort makes such an edge straight; its points were still measured
# at their parameters on the curved fit it replaced, so a point on the edge read as
# far from it as the edge is long (0.53 and 0.374 here before the fix).
DOUBLING_BACK = [
    [[0.187, 0.187], [0.374, 0.374], [0.464, 0.374], [0.464, -0.186], [0.277, -0.186],
     [0.367, -0.096], [0.367, -0.283], [0.18, -0.47], [0.554, -0.47], [0.18, -0.47],
     [0.18, -0.283], [0.18, -0.47], [-0.194, -0.47], [0.18, -0.844], [0.18, -0.47]],
    [[0.0, 0.56], [0.374, 0.56], [0.284, 0.65], [0.284, 0.74], [0.844, 0.74],
     [0.844, 1.114], [0.47, 0.74], [0.47, 0.927], [0.47, 0.553], [0.47, 0.927],
     [-0.09, 0.367], [0.097, 0.18], [0.097, 0.09]],
]  # fmt: skip


@pytest.mark.parametrize("walk", range(len(DOUBLING_BACK)))
def test_an_edge_made_straight_measures_its_points_on_it(walk: int) -> None:
    pts = np.array(DOUBLING_BACK[walk])
    check_promise(pts, False, smooth_stroke(pts, 0.3), 0.3)


@pytest.mark.parametrize("uneven", [False, True])
@pytest.mark.parametrize("seed", sweep([0, 1, 2]))
def test_the_issue_strokes_keep_the_promise(uneven: bool, seed: int) -> None:
    for stroke in issue_strokes(uneven=uneven, seed=seed):
        result = smooth_stroke(stroke.points, 1.0, stroke.closed)
        check_promise(stroke.points, stroke.closed, result, 1.0)


@pytest.mark.parametrize(("count", "tolerance"), [(9, 4.0), (40, 0.5), (3000, 0.5)])
def test_exact_circle_points_give_the_circle(count: int, tolerance: float) -> None:
    # At any spacing whose chords' sagitta r (1 - cos(pi / n)) the tolerance allows
    # (the path must stay within it of the polygon too): the path is the least-squares
    # circle, which is the circle, written as quarter arcs whose cubics stray from it
    # by at most QUARTER_ERROR radii.
    t = 2 * np.pi * np.arange(count) / count + 0.3
    pts = 50.0 * np.c_[np.cos(t), np.sin(t)] + [7.0, -3.0]
    result = smooth_stroke(pts, tolerance, closed=True)
    radius = np.linalg.norm(path_points(result.path) - [7.0, -3.0], axis=1)
    assert np.abs(radius - 50.0).max() <= QUARTER_ERROR * 50.0
    assert len(result.path.straight) == 4 and not result.path.straight.any()


@pytest.mark.parametrize("seed", [1, 2, 4, 5])
def test_a_noisy_circle_becomes_a_circle(seed: int) -> None:
    # The issue's circle: r = 50, sigma 0.3, 350 points. The least-squares circle's
    # radius is off by about sigma / sqrt(n) = 0.016; 0.12 is over 7 of those, with the
    # cubics' 0.014.
    pts = sample(circle(), True, 350, 0.3, seed)
    result = smooth_stroke(pts, 1.0, closed=True)
    radius = np.linalg.norm(path_points(result.path), axis=1)
    assert np.abs(radius - 50).max() < 0.12
    assert len(result.path.straight) == 4


@pytest.mark.parametrize("seed", [1, 2])
def test_a_dense_noisy_circle_becomes_a_circle(seed: int) -> None:
    # 1,000 points 0.31 apart, jittered by sigma 0.3 in every direction (as a pen's):
    # about one step in four goes back along the circle, which counted as running
    # backward, and the circle was refused (6 segments). T = 1.2 = 4 sigma leaves room
    # for the largest of 1,000 residuals.
    t = np.linspace(0, 2 * np.pi, 1000, endpoint=False)
    noise = np.random.default_rng(seed).normal(0, 0.3, (1000, 2))
    pts = 50 * np.c_[np.cos(t), np.sin(t)] + noise
    result = smooth_stroke(pts, 1.2, closed=True)
    radius = np.linalg.norm(path_points(result.path), axis=1)
    assert np.abs(radius - 50).max() < 0.12  # as above: sigma / sqrt(n) is smaller still
    assert len(result.path.straight) == 4


def test_a_circle_drawn_back_over_itself_is_not_the_circle() -> None:
    # Round a circle 3/4 of a turn, back a quarter turn, then on round and a quarter past
    # the start: every point is on the circle, but the stroke runs back 78 units, far
    # more than 2 T: it is no circle, and its path must not be one either.
    t = np.concatenate(
        [np.linspace(0, 1.5 * np.pi, 60), np.linspace(1.5 * np.pi, np.pi, 20)[1:],
         np.linspace(np.pi, 2.5 * np.pi, 60)[1:]]
    )  # fmt: skip
    pts = 50.0 * np.c_[np.cos(t), np.sin(t)]
    result = smooth_stroke(pts, 1.0)
    check_promise(pts, False, result, 1.0)
    assert len(result.path.straight) > 4


def test_an_arc_that_backs_up_at_its_start_is_covered_by_its_arc() -> None:
    # The pen steps back 1.5 units along the arc before it sets off (less than the
    # band's 2 T): the arc must reach back over those points too (it began at the
    # first point, and they lay 1.5 from it).
    t = np.concatenate([[0.33, 0.315, 0.303], np.linspace(0.31, 1.5, 40)])
    pts = 50.0 * np.c_[np.cos(t), np.sin(t)]
    result = smooth_stroke(pts, 1.2)
    check_promise(pts, False, result, 1.2)
    assert len(result.path.straight) == 1  # one arc, of less than a quarter turn


def test_the_square_keeps_its_corners_and_straight_sides() -> None:
    pts = sample(square(), True, 360, 0.3, 4)
    path = smooth_stroke(pts, 1.0, closed=True).path
    assert path.straight.all() and len(path.straight) == 4 and path.corner.all()
    true = np.array([[0, 0], [100, 0], [100, 100], [0, 100]])
    nearest = np.linalg.norm(path.controls[:, 2][:, None] - true[None], axis=2).min(axis=0)
    assert nearest.max() < 0.5


def test_the_rounded_rectangle_keeps_straight_sides_and_round_corners() -> None:
    stroke = issue_strokes()[3]
    path = smooth_stroke(stroke.points, 1.0, closed=True).path
    ends = np.vstack([path.start, path.controls[:-1, 2]])
    sides = np.linalg.norm(path.controls[path.straight, 2] - ends[path.straight], axis=1)
    assert (sides > 40).sum() == 4
    assert not path.corner.any()


def test_one_point_a_little_beyond_the_tolerance_does_not_cut_a_line() -> None:
    x = np.linspace(0, 100, 120)
    pts = np.c_[x, np.random.default_rng(11).normal(0, 0.2, len(x))]
    pts[60, 1] = 1.1
    result = smooth_stroke(pts, 1.0)
    check_promise(pts, False, result, 1.0)
    assert len(result.path.straight) <= 3


def test_an_open_stroke_keeps_its_corner() -> None:
    t = np.linspace(0, 1, 120)[:, None]
    pts = np.vstack([t * [100.0, 0.0], [100.0, 0.0] + t[1:] * [0.0, 100.0]])
    pts += np.random.default_rng(7).normal(0, 0.3, pts.shape)
    result = smooth_stroke(pts, 1.0)
    check_promise(pts, False, result, 1.0)
    path = result.path
    inner = np.flatnonzero(path.corner[1:]) + 1
    assert len(inner) == 1
    starts = np.vstack([path.start, path.controls[:-1, 2]])[inner]
    assert np.linalg.norm(starts[0] - [100.0, 0.0]) < 1.0


@pytest.mark.parametrize("uneven", [False, True])
@pytest.mark.parametrize("index", range(5))
def test_joins_that_are_not_corners_are_g1(index: int, uneven: bool) -> None:
    stroke = issue_strokes(uneven=uneven)[index]
    path = smooth_stroke(stroke.points, 1.0, stroke.closed).path
    inc, out = joins(path)
    if not len(inc):
        assert path.corner.all()
        return
    inc = inc / np.linalg.norm(inc, axis=1, keepdims=True)
    out = out / np.linalg.norm(out, axis=1, keepdims=True)
    # Unit vectors from coordinates of size 100: the cross product of two equal
    # directions is their rounding, a few 1e-14.
    assert np.abs(inc[:, 0] * out[:, 1] - inc[:, 1] * out[:, 0]).max() < 1e-9
    assert ((inc * out).sum(axis=1) > 0).all()


@pytest.mark.parametrize("index", range(5))
def test_arms_are_bounded(index: int) -> None:
    stroke = issue_strokes()[index]
    path = smooth_stroke(stroke.points, 1.0, stroke.closed).path
    curved = ~path.straight
    c = path.controls[curved]
    p0 = np.vstack([path.start, path.controls[:-1, 2]])[curved]
    chord = np.linalg.norm(c[:, 2] - p0, axis=1)
    params = Parameters()
    for arm in (np.linalg.norm(c[:, 0] - p0, axis=1), np.linalg.norm(c[:, 2] - c[:, 1], axis=1)):
        assert (arm >= params.arm_min * chord * (1 - 1e-9)).all()
        assert (arm <= params.arm_max * chord * (1 + 1e-9)).all()


def test_the_result_does_not_depend_on_the_other_strokes() -> None:
    strokes = issue_strokes(seed=3) + issue_strokes(uneven=True, seed=4)
    x = np.linspace(0, 100, 1000)
    dense = np.c_[x, 10 * np.sin(x / 8)] + np.random.default_rng(1).normal(0, 0.3, (1000, 2))
    points = [s.points for s in strokes] + [dense]
    closed = [s.closed for s in strokes] + [False]
    together = smooth_strokes(points, 1.0, closed)
    for p, c, res in zip(points, closed, together, strict=True):
        alone = smooth_stroke(p, 1.0, c)
        assert np.array_equal(alone.path.controls, res.path.controls)
        assert np.array_equal(alone.path.start, res.path.start)
        assert alone.deviation == res.deviation


def test_a_ring_starts_at_its_sharpest_turn_each_as_if_alone() -> None:
    """layout._sharpest of many closed strokes at once: at a drop's tip (point 7 of 40:
    the turn from 6 into it or from it to 8), and per ring the index it gives the ring
    alone, on rings of repeated points, a segment there and back, and one point many
    times (tangents from the chord fallback)."""
    from circlesub.schemes.fit.layout import _sharpest

    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    drop = np.c_[np.cos(t), np.sin(t) * np.abs(np.sin(t / 2)) ** 1.5] * 20
    drop = np.roll(drop, 7, axis=0)
    rng = np.random.default_rng(4)
    rings = [
        drop,
        np.repeat(rng.normal(0, 5, (6, 2)), 3, axis=0),
        np.c_[np.r_[np.linspace(0, 9, 10), np.linspace(9, 0, 10)], np.zeros(20)],
        np.full((5, 2), 3.0),
        np.round(rng.normal(0, 3, (30, 2))),
    ]
    tol = np.array([0.5, 1.0, 0.1, 1.0, 2.0])
    together = _sharpest(rings, list(range(len(rings))), tol, 3.0)
    assert together[0] in (6, 7)
    assert together == [_sharpest(rings, [k], tol, 3.0)[0] for k in range(len(rings))]
    assert _sharpest(rings, [4, 0], tol, 3.0) == [together[4], together[0]]


def test_the_fit_moves_with_the_stroke() -> None:
    # Scaled by a power of two, with its tolerance, every coordinate is exact: the path
    # is the same path, exactly, scaled (a shift would round the points: another stroke).
    stroke = issue_strokes(seed=2)[2]
    base = smooth_stroke(stroke.points, 1.0, stroke.closed).path
    for factor in (4.0, 2.0**-20, 2.0**40):
        moved = smooth_stroke(stroke.points * factor, factor, stroke.closed).path
        assert np.array_equal(moved.controls, base.controls * factor)
        assert np.array_equal(moved.straight, base.straight)


# --------------------------------------------------------------------------- the edge


def test_two_points_make_one_line() -> None:
    result = smooth_stroke(np.array([[0.0, 0.0], [3.0, 4.0]]), 1.0)
    assert result.path.straight.tolist() == [True] and result.deviation == 0.0
    assert result.path.controls[0, 2].tolist() == [3.0, 4.0]


def test_all_points_equal_make_a_dot() -> None:
    result = smooth_stroke(np.full((5, 2), 7.0), 1.0, closed=True)
    assert result.path.start.tolist() == [7.0, 7.0] and result.deviation == 0.0
    assert result.path.controls.reshape(-1, 2).tolist() == [[7.0, 7.0]] * 3


@pytest.mark.parametrize("scale", [1e-300, 1e-150, 1e150, 1e300])
def test_coordinates_near_the_ends_of_the_float_range(scale: float) -> None:
    # The fit runs on the stroke scaled by a power of two to within [-1, 1].
    stroke = issue_strokes(seed=1)[2]
    pts = stroke.points / 100.0 * scale
    result = smooth_stroke(pts, 0.01 * scale)
    assert np.isfinite(result.path.controls).all()
    # Measured back at the stroke's own size (the measure here squares distances).
    back = Smoothed(
        result.path.scaled(1 / scale, np.zeros(2)),
        result.deviation / scale,
        result.stray / scale,
    )
    check_promise(pts / scale, False, back, 0.01)


@pytest.mark.parametrize("tolerance", [0.0, -1.0, float("nan"), float("inf")])
def test_a_tolerance_must_be_positive(tolerance: float) -> None:
    with pytest.raises(SchemeError, match="tolerance must be a number > 0"):
        smooth_stroke(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]), tolerance)


def test_a_tolerance_below_the_rounding_is_refused() -> None:
    with pytest.raises(SchemeError, match="below the rounding"):
        smooth_stroke(np.array([[1e6, 0.0], [1e6 + 1, 1.0], [1e6 + 2, 0.0]]), 1e-12)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_coordinate_must_be_finite(bad: float) -> None:
    pts = np.array([[0.0, 0.0], [1.0, bad], [2.0, 0.0]])
    with pytest.raises(SchemeError, match="not finite") as info:
        smooth_strokes([np.zeros((3, 2)), pts], 1.0)
    assert info.value.polyline == 1


def test_a_tolerance_larger_than_the_drawing_gives_few_segments() -> None:
    pts = sample(circle(), True, 200, 0.3, 1)
    result = smooth_stroke(pts, 500.0, closed=True)
    check_promise(pts, True, result, 500.0)
    assert len(result.path.straight) <= 4


def test_a_spiral_with_many_turns_is_fitted_not_interpolated() -> None:
    t = np.linspace(0, 3 * 2 * np.pi, 150)
    pts = np.c_[(5 + 3 * t) * np.cos(t), (5 + 3 * t) * np.sin(t)]
    pts += np.random.default_rng(3).normal(0, 0.2, pts.shape)
    result = smooth_stroke(pts, 1.0)
    check_promise(pts, False, result, 1.0)
    assert len(result.path.straight) <= 16  # about a segment per quarter turn


def test_a_stroke_that_crosses_itself() -> None:
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    pts = np.c_[60 * np.sin(t), 30 * np.sin(2 * t)]
    pts += np.random.default_rng(5).normal(0, 0.2, pts.shape)
    result = smooth_stroke(pts, 1.0, closed=True)
    check_promise(pts, True, result, 1.0)
    assert len(result.path.straight) <= 12


@pytest.mark.parametrize("seed", sweep([1, 2, 5]))
def test_dense_jitter_is_averaged_not_traced(seed: int) -> None:
    # 3,000 points round a circle of perimeter 314 with jitter 0.3 in x and y: points
    # three times closer than their jitter (the window means average it).
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, 3000, endpoint=False)
    pts = 50 * np.c_[np.cos(t), np.sin(t)] + rng.normal(0, 0.3, (3000, 2))
    result = smooth_stroke(pts, 1.0, closed=True)
    check_promise(pts, True, result, 1.0)
    assert len(result.path.straight) <= 40


def _retraced() -> np.ndarray:
    r = np.r_[np.linspace(0, 10, 50), np.linspace(10, 0, 50), np.linspace(0, 10, 50)]
    return np.c_[r, 0.5 * r]


@pytest.mark.parametrize(
    ("points", "tolerance"),
    [
        (_retraced(), 1.0),  # back and forth along a line: no tangent at the turns
        (np.c_[0.1 * np.arange(10000), np.tile([0.0, 1.0], 5000)], 1.0),  # zigzag
        pytest.param(
            np.c_[0.1 * np.arange(10000), np.tile([0.0, 1.0], 5000)], 1e-3, marks=pytest.mark.slow
        ),
        (50 * np.c_[np.cos(np.arange(200) / 30), np.sin(np.arange(200) / 30)] * 1e-312, 1e-312),
        # subnormal points at a tolerance of 0.1 or 1e300: scaled, the tolerance overflowed
        (np.array([[0, 0], [1, 2], [2, 1], [3, 3], [4, 0]]) * 1.5e-323, 0.1),
        (np.array([[0, 0], [1, 2], [2, 1], [3, 3], [4, 0]]) * 1.5e-323, 1e300),
        (np.array([[0, 0], [1, 2], [2, 1], [3, 3], [4, 0]]) * 1e300, 1e300),
    ],
)
def test_hostile_strokes_give_a_path_that_keeps_the_promise(points, tolerance) -> None:
    # Warnings are errors in the tests: no numpy warning either.
    result = smooth_stroke(points, tolerance)
    assert np.isfinite(result.path.controls).all()
    assert max(result.deviation, result.stray) <= tolerance


@pytest.mark.parametrize("shape", ["circle", "parabola"])
def test_strokes_at_the_largest_float_give_finite_paths(shape: str) -> None:
    # Scaled back by 2**1024 (no overflow: ldexp on the coordinates); a parabola's
    # cubic has inner control points above its peak, which lies at 1.7e308.
    if shape == "circle":
        t = np.linspace(0, 2 * np.pi, 200)
        pts = np.c_[np.cos(t), np.sin(t)] * 1.7e308
    else:
        x = np.linspace(-1, 1, 60)
        pts = np.c_[x * 1e308, 1.7e308 * (1 - x * x)]
    result = smooth_stroke(pts, 1e306)
    assert np.isfinite(result.path.controls).all()
    assert max(result.deviation, result.stray) <= 1e306


@pytest.mark.parametrize("seed", [104, 105])
def test_a_long_wave_cut_in_chunks_lies_within_one_and_a_half_sigma_of_its_truth(
    seed: int,
) -> None:
    """Issue 22, point 4, on the hidden family whose chunk cuts were held on a data point
    (its jitter then stayed in the curve: 1.86 and 1.61 sigma before): at T = 4 sigma
    the curve lies within 1.5 sigma of the true wave, both ways."""
    _, true, _, n = next(f for f in families() if f[0] == "sine, 8 waves")
    sigma = 0.3
    pts = sample(true, False, n, sigma, seed)
    path = smooth_stroke(pts, 4 * sigma).path
    curve = path.sample(64)
    truth = shapely.LineString(true)
    there = shapely.distance(truth, shapely.points(curve)).max()
    back = shapely.distance(shapely.LineString(curve), shapely.points(true[::10])).max()
    assert max(there, back) <= 1.5 * sigma


@pytest.mark.parametrize("seed", sweep(range(6)))
def test_a_gentle_arc_is_no_chain_of_lines_bowing_from_it(seed: int) -> None:
    """Issue 22, point 4: an arc of radius 300 over 300 units (sigma 0.3, T = 4 sigma)
    bows too little over one line window (36 units: 0.5 across) for the windows' bend
    test, but runs merged from such windows bowed by up to T (2.6 sigma from the arc
    on these seeds before each whole run was tested for a bend too): the curve lies
    within 1.5 sigma of the arc."""
    sigma, radius = 0.3, 300.0
    t = np.linspace(0, 300 / radius, 400)
    pts = radius * np.c_[np.sin(t), 1 - np.cos(t)]
    pts += np.random.default_rng(seed).normal(0, sigma, pts.shape)
    curve = smooth_stroke(pts, 4 * sigma).path.sample(64)
    off = np.abs(np.hypot(curve[:, 0], curve[:, 1] - radius) - radius)
    assert off.max() <= 1.5 * sigma
