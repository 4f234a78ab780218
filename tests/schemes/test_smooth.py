"""``circlesub smooth`` and its core (circlesub.schemes.fit): the tolerance promise,
circles, corners, straight runs, G1 joins, bounded arms, hostile strokes."""

from __future__ import annotations

import re

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from circlesub.main import cli
from circlesub.schemes import SchemeError
from circlesub.schemes.fit import ARM_MAX, ARM_MIN, Segments, find_corners, smooth_stroke
from tests.helpers.runs import one_error_line
from tests.helpers.strokes import circle, distance_to, issue_strokes, sample, square


def path_points(segs: Segments, count: int = 200) -> np.ndarray:
    """The path evaluated independently of the module (de Casteljau), densely."""
    t = np.linspace(0.0, 1.0, count)[:, None]
    out = [segs.start[None, :]]
    p0 = segs.start
    for (c1, c2, p3), line in zip(segs.controls, segs.straight, strict=True):
        if line:
            out.append(p0 + t * (p3 - p0))
        else:
            a, b, c = p0 + t * (c1 - p0), c1 + t * (c2 - c1), c2 + t * (p3 - c2)
            ab, bc = a + t * (b - a), b + t * (c - b)
            out.append(ab + t * (bc - ab))
        p0 = p3
    return np.vstack(out)


def check_promise(points: np.ndarray, segs: Segments, tolerance: float) -> float:
    curve = path_points(segs)
    if segs.closed:
        curve = np.vstack([curve, curve[:1]])
    worst = float(distance_to(points, curve).max())
    assert worst <= tolerance * (1 + 1e-9), (worst, tolerance)
    return worst


def joins(segs: Segments):
    """Incoming and outgoing tangent of every join that is not a corner."""
    c = segs.controls
    ends = np.vstack([segs.start, c[:-1, 2]])
    out = np.where(segs.straight[:, None], c[:, 2] - ends, c[:, 0] - ends)
    inc = np.where(segs.straight[:, None], c[:, 2] - ends, c[:, 2] - c[:, 1])
    nxt = np.arange(1, len(c) + (1 if segs.closed else 0)) % len(c)
    prev = nxt - 1
    smooth = ~segs.corner[nxt]
    return inc[prev[smooth]], out[nxt[smooth]]


@st.composite
def noisy_strokes(draw):
    kind = draw(st.sampled_from(["arc", "wave", "polygon", "line"]))
    n = draw(st.integers(20, 160))
    sigma = draw(st.floats(0.0, 0.5))
    seed = draw(st.integers(0, 2**16))
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 1, n))
    if kind == "arc":
        r = draw(st.floats(5, 80))
        sweep = draw(st.floats(0.3, 2 * np.pi))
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
    else:
        pts = np.c_[100 * t, 0.3 * t]
    pts = pts + rng.normal(0, sigma, pts.shape)
    closed = kind == "polygon" and draw(st.booleans())
    tol = draw(st.floats(0.2, 5.0))
    return pts, closed, tol


@settings(max_examples=12)
@given(noisy_strokes())
def test_every_input_point_lies_within_the_tolerance(case) -> None:
    pts, closed, tol = case
    _, segs, worst = smooth_stroke(pts, tol, closed=closed)
    measured = check_promise(pts, segs, tol)
    # -v reports it from 64 samples per segment: within 1 % of a 200-sample measure.
    assert worst == pytest.approx(measured, abs=1e-2 * tol)


@pytest.mark.parametrize("seed", [1, 2, 4, 5])
def test_a_noisy_circle_becomes_a_circle(seed: int) -> None:
    # The issue's circle: r = 50, sigma 0.3, 350 points; seeds whose jitter stays
    # within T = 1 (a point beyond T forces a bump: the promise comes first).
    pts = sample(circle(), True, 350, 0.3, seed)
    _, segs, _ = smooth_stroke(pts, 1.0, closed=True)
    radius = np.linalg.norm(path_points(segs), axis=1)
    assert np.abs(radius - 50).max() < 0.12
    assert len(segs.straight) <= 8
    assert not segs.straight.any()


def test_the_square_keeps_its_corners_and_straight_sides() -> None:
    pts = sample(square(), True, 360, 0.3, 4)
    _stroke, segs, _ = smooth_stroke(pts, 1.0, closed=True)
    assert segs.straight.all() and len(segs.straight) == 4
    assert segs.corner.all()
    ends = segs.controls[:, 2]
    true = np.array([[0, 0], [100, 0], [100, 100], [0, 100]])
    nearest = np.linalg.norm(ends[:, None] - true[None], axis=2).min(axis=0)
    assert nearest.max() < 0.5


def test_the_rounded_rectangle_keeps_straight_sides_and_round_corners() -> None:
    stroke = issue_strokes()[3]
    _, segs, _ = smooth_stroke(stroke.points, 1.0, closed=True)
    lines = (
        segs.controls[segs.straight, 2]
        - np.vstack([segs.start, segs.controls[:-1, 2]])[segs.straight]
    )
    assert segs.straight.sum() >= 4
    assert (np.linalg.norm(lines, axis=1) > 40).sum() >= 4  # the four sides
    assert not segs.corner.any()  # the round corners are no corners


def test_one_point_a_little_beyond_the_tolerance_does_not_cut_a_line() -> None:
    # The line moves (offset and slope) just enough to hold it: one L, not lines and
    # a short curve around the point.
    x = np.linspace(0, 100, 120)
    pts = np.c_[x, np.random.default_rng(11).normal(0, 0.2, len(x))]
    pts[60, 1] = 1.1
    _, segs, _ = smooth_stroke(pts, 1.0)
    check_promise(pts, segs, 1.0)
    assert segs.straight.all() and len(segs.straight) == 1


def test_sparse_points_at_a_corner_do_not_hide_it() -> None:
    # The uneven square of seed 40: a gap of 8 after the point nearest the corner
    # (100, 100), where the corner windows see two turns of less than 60 degrees; the
    # lines on either side tell the corner.
    stroke = issue_strokes(uneven=True, seed=40)[4]
    _, segs, _ = smooth_stroke(stroke.points, 1.0, closed=True)
    assert segs.straight.all() and len(segs.straight) == 4 and segs.corner.all()
    true = np.array([[0, 0], [100, 0], [100, 100], [0, 100]])
    nearest = np.linalg.norm(segs.controls[:, 2][:, None] - true[None], axis=2).min(axis=0)
    assert nearest.max() < 0.5


def test_an_open_stroke_keeps_its_corner() -> None:
    # Two straight legs at a right angle, drawn in one open stroke: cut at the corner.
    t = np.linspace(0, 1, 120)[:, None]
    pts = np.vstack([t * [100.0, 0.0], [100.0, 0.0] + t[1:] * [0.0, 100.0]])
    pts += np.random.default_rng(7).normal(0, 0.3, pts.shape)
    _, segs, _ = smooth_stroke(pts, 1.0)
    check_promise(pts, segs, 1.0)
    inner = np.flatnonzero(segs.corner[1:]) + 1  # segments starting at an inner corner
    starts = np.vstack([segs.start, segs.controls[:-1, 2]])[inner]
    assert len(inner) == 1
    assert np.linalg.norm(starts[0] - [100.0, 0.0]) < 1.0


@pytest.mark.parametrize("index", range(5))
def test_joins_that_are_not_corners_are_g1(index: int) -> None:
    stroke = issue_strokes(uneven=True)[index]
    _, segs, _ = smooth_stroke(stroke.points, 1.0, closed=stroke.closed)
    inc, out = joins(segs)
    if stroke.corners:  # the square: its 4 sides meet at corners, no join is smooth
        assert segs.corner.sum() >= stroke.corners
    if not len(inc):
        assert segs.corner.all()
        return
    inc = inc / np.linalg.norm(inc, axis=1, keepdims=True)
    out = out / np.linalg.norm(out, axis=1, keepdims=True)
    assert np.abs(inc[:, 0] * out[:, 1] - inc[:, 1] * out[:, 0]).max() < 1e-6
    assert (np.einsum("ij,ij->i", inc, out) > 0).all()


@pytest.mark.parametrize("index", range(5))
def test_arms_are_bounded(index: int) -> None:
    stroke = issue_strokes()[index]
    _, segs, _ = smooth_stroke(stroke.points, 1.0, closed=stroke.closed)
    c = segs.controls[~segs.straight]
    p0 = np.vstack([segs.start, segs.controls[:-1, 2]])[~segs.straight]
    chord = np.linalg.norm(c[:, 2] - p0, axis=1)
    for arm in (np.linalg.norm(c[:, 0] - p0, axis=1), np.linalg.norm(c[:, 2] - c[:, 1], axis=1)):
        assert (arm >= ARM_MIN * chord * (1 - 1e-9)).all()
        assert (arm <= ARM_MAX * chord * (1 + 1e-9)).all()


# --------------------------------------------------------------------------- hostile


def test_two_points_make_one_line() -> None:
    _, segs, worst = smooth_stroke(np.array([[0.0, 0.0], [3.0, 4.0]]), 1.0)
    assert segs.straight.tolist() == [True] and worst == 0.0
    assert segs.controls[0, 2].tolist() == [3.0, 4.0]


def test_all_points_equal_make_a_dot() -> None:
    _, segs, worst = smooth_stroke(np.full((5, 2), 7.0), 1.0, closed=True)
    assert segs.start.tolist() == [7.0, 7.0] and worst == 0.0
    assert segs.controls.reshape(-1, 2).tolist() == [[7.0, 7.0]] * 3


# Pieces of real drawings (the corpus: 43 of 100 sampled icons and clip art failed with
# "has 1 distinct point" before): a closed arrow whose one sharp turn makes a piece that
# ends where it starts, and 6 points of a pixel-art trace going back and forth along a
# line, whose control points' window means all fall on one point.
ARROW = np.array([[613.5, 535.4957], [611.5004, 535.4957], [611.5004, 533.5263],
                  [606.5, 537.3763], [611.5004, 541.4951], [611.5004, 539.5022],
                  [613.5, 539.5022]])  # fmt: skip
BACK_AND_FORTH = np.c_[[0.0031, 0.3854, -0.7614, 0.7677, -0.3791, 0.0031], np.zeros(6)]


@pytest.mark.parametrize(("points", "closed"), [(ARROW, True), (BACK_AND_FORTH, False)])
def test_degenerate_pieces_of_real_drawings_keep_the_promise(points, closed) -> None:
    _, segs, worst = smooth_stroke(points, 0.5, closed=closed)
    assert check_promise(points, segs, 0.5) == pytest.approx(worst, abs=5e-3)


# The bundled sketch's right eye: 12 points, two corners. Its 7-point piece missed T
# with 3 control points, the most allowed then, and was interpolated: the curve went
# through every jittery point (a hook at the bottom of the README's picture).
RIGHT_EYE = np.array([[189.4073, 100.7551], [187.5646, 102.6281], [183.1623, 110.7934],
                      [181.1651, 110.864], [181.3505, 111.8101], [174.2407, 106.9842],
                      [173.214, 107.4663], [172.4072, 105.6954], [169.8985, 100.4189],
                      [172.768, 95.2551], [186.4763, 91.8518], [186.9518, 93.1517]])  # fmt: skip


def test_a_small_piece_is_fitted_not_interpolated() -> None:
    stroke, segs, _ = smooth_stroke(RIGHT_EYE, 3.0, closed=True)
    check_promise(RIGHT_EYE, segs, 3.0)
    knots = np.vstack([segs.start, segs.controls[:, 2]])
    on_input = [(np.abs(RIGHT_EYE - k).max(axis=1) < 1e-9).any() for k in knots[:-1]]
    assert sum(on_input) == int(stroke.corner.sum())  # only the corners are input points


@pytest.mark.parametrize(("amplitude", "period"), [(10, 60), (5, 40), (20, 80)])
def test_sparse_exact_points_keep_the_promise_at_the_ends(amplitude, period) -> None:
    # 30 exact points 4 apart along a sine: the 12 points an open end is estimated from
    # span most of a period and lie on no quadratic (the ends were 3.9-6.9 T away).
    x = 4.0 * np.arange(30)
    points = np.c_[x, amplitude * np.sin(2 * np.pi * x / period)]
    _, segs, worst = smooth_stroke(points, 0.5)
    assert worst <= 0.5
    assert check_promise(points, segs, 0.5) <= 0.5
    assert len(segs.straight) < len(points) // 2


@pytest.mark.parametrize(("side", "tolerance"), [(16.0, 0.5), (100.0, 1.0), (16.0, 3.0)])
def test_an_editors_rectangle_stays_a_rectangle(side: float, tolerance: float) -> None:
    # Four vertices, no samples between (a Tango icon's rect): each turns by 90 degrees
    # between edges far longer than the corner window. It came out as a circle.
    rect = np.array([[0, 0], [side, 0], [side, side], [0, side]], dtype=float)
    _, segs, worst = smooth_stroke(rect, tolerance, closed=True)
    assert segs.straight.tolist() == [True] * 4 and worst == 0.0
    assert find_corners(rect, True, tolerance).tolist() == [0, 1, 2, 3]


def test_a_small_loop_is_not_all_corners_but_a_small_triangle_keeps_its_own() -> None:
    # The sketch's eyes: closed strokes a few T across. With a 3 T corner window a round
    # 12-gon of perimeter 34 (T = 3) turned by 94 degrees within one window: a corner.
    t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    assert find_corners(5.5 * np.c_[np.cos(t), np.sin(t)], True, 3.0).tolist() == []
    triangle = np.array([[0, 0], [3, 0], [6, 0], [4.5, 2.6], [3, 5.2], [1.5, 2.6]])
    assert find_corners(triangle, True, 3.0).tolist() == [0, 2, 4]


@pytest.mark.parametrize("tolerance", [0.0, -1.0, float("nan"), float("inf")])
def test_a_tolerance_must_be_positive(tolerance: float) -> None:
    with pytest.raises(SchemeError, match="tolerance must be a number > 0"):
        smooth_stroke(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]), tolerance)


def test_a_tolerance_larger_than_the_drawing_gives_few_segments() -> None:
    pts = sample(circle(), True, 200, 0.3, 1)
    _, segs, _ = smooth_stroke(pts, 500.0, closed=True)
    check_promise(pts, segs, 500.0)
    assert len(segs.straight) <= 4


def test_a_spiral_with_many_turns_is_fitted() -> None:
    # Fitted, not interpolated (the last resort, one segment per point): the first
    # control points follow the stroke's turning (a span per quarter turn).
    t = np.linspace(0, 3 * 2 * np.pi, 150)
    pts = np.c_[(5 + 3 * t) * np.cos(t), (5 + 3 * t) * np.sin(t)]
    pts += np.random.default_rng(3).normal(0, 0.2, pts.shape)
    _, segs, _ = smooth_stroke(pts, 1.0)
    check_promise(pts, segs, 1.0)
    assert len(segs.straight) < len(pts) / 4


def test_a_stroke_that_crosses_itself() -> None:
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    pts = np.c_[60 * np.sin(t), 30 * np.sin(2 * t)]
    pts += np.random.default_rng(5).normal(0, 0.2, pts.shape)
    _, segs, _ = smooth_stroke(pts, 1.0, closed=True)
    check_promise(pts, segs, 1.0)
    assert len(segs.straight) < len(pts) / 4


# --------------------------------------------------------------------------- command


def smooth(*args: str, stdin: str | None = None):
    return CliRunner().invoke(cli, ["smooth", *args], input=stdin)


def csv_of(points: np.ndarray, name: str = "s") -> str:
    return "polyline,x,y\n" + "".join(f"{name},{x:.4f},{y:.4f}\n" for x, y in points)


def test_command_stdin_to_stdout_is_deterministic() -> None:
    text = csv_of(sample(circle(), True, 200, 0.3, 2))
    runs = [smooth("-", "--input-format", "csv", "--tolerance", "1", stdin=text) for _ in "ab"]
    assert runs[0].exit_code == 0, runs[0].output
    assert runs[0].stdout_bytes == runs[1].stdout_bytes
    d = re.search(r' d="([^"]+)"', runs[0].stdout).group(1)
    assert d.startswith("M ") and " C " in d


def test_command_keeps_ids_and_styles(tmp_path) -> None:
    src = tmp_path / "in.svg"
    src.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">'
        '<polyline id="pen" stroke="red" stroke-width="2" fill="none" '
        'points="0,0 10,1 20,0 30,1 40,0 50,1"/></svg>'
    )
    result = smooth(str(src), "--tolerance", "1", "-o", str(tmp_path / "out.svg"), "-v")
    assert result.exit_code == 0, result.output
    out = (tmp_path / "out.svg").read_text()
    assert 'id="pen"' in out and 'stroke="red"' in out and 'viewBox="0 0 100 100"' in out
    assert re.search(r'd="M [^"]* L [^"]*"', out)  # a straight run within T
    assert "largest distance of an input point" in result.stderr


def test_command_writes_csv_json_and_curvature(tmp_path) -> None:
    text = csv_of(sample(circle(), True, 200, 0.3, 2))
    (tmp_path / "in.csv").write_text(text)
    for fmt in ("csv", "json"):
        out = tmp_path / f"out.{fmt}"
        result = smooth(str(tmp_path / "in.csv"), "--tolerance", "1", "-o", str(out),
                        "--curvature", str(tmp_path / f"k-{fmt}.csv"))  # fmt: skip
        assert result.exit_code == 0, result.output
        assert out.read_text().startswith("polyline,index,x,y" if fmt == "csv" else "{")
    rows = (tmp_path / "k-csv.csv").read_text().splitlines()
    kappa = np.array([float(r.split(",")[5]) for r in rows[1:] if r.split(",")[5]])
    assert np.median(np.abs(kappa)) == pytest.approx(1 / 50, rel=0.05)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((), "--tolerance: smooth needs a tolerance"),
        (("--tolerance", "0"), "--tolerance"),
        (("--tolerance", "1", "--corner-angle", "200"), "--corner-angle"),
        (("--tolerance", "1", "--scheme", "chaikin"), "interpolating scheme"),
    ],
)
def test_command_errors_are_one_line(tmp_path, args, message) -> None:
    (tmp_path / "in.csv").write_text(csv_of(sample(circle(), True, 50, 0.3, 2)))
    line = one_error_line(smooth(str(tmp_path / "in.csv"), *args))
    assert message in line


def test_smooth_never_writes_over_its_input(tmp_path) -> None:
    """As refine: an output that is an input is refused before anything is read."""
    source = tmp_path / "stroke.csv"
    source.write_text("x,y\n0,0\n1,1\n2,0\n3,1\n4,0\n")
    before = source.read_bytes()
    result = CliRunner().invoke(
        cli, ["smooth", str(source), "--tolerance", "0.5", "-o", str(source)]
    )
    assert result.exit_code == 2
    assert "output would overwrite the input" in result.stderr
    assert source.read_bytes() == before
