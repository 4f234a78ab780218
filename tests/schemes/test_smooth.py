"""``smooth`` on pieces of real drawings, and the command around the fitter.

The fitter's own properties are in test_fit.py; the measures are its helpers.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from circlesub.io.readers import Limits
from circlesub.io.smoothdoc import read_strokes
from circlesub.main import cli
from circlesub.schemes import smooth_stroke
from tests.helpers.runs import one_error_line
from tests.helpers.strokes import circle, issue_strokes, sample
from tests.schemes.test_fit import check_promise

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
    check_promise(points, closed, smooth_stroke(points, 0.5, closed=closed), 0.5)


# The bundled sketch's right eye: 12 points, two corners. Its 7-point piece missed T
# with 3 control points, the most allowed then, and was interpolated: the curve went
# through every jittery point (a hook at the bottom of the README's picture).
RIGHT_EYE = np.array([[189.4073, 100.7551], [187.5646, 102.6281], [183.1623, 110.7934],
                      [181.1651, 110.864], [181.3505, 111.8101], [174.2407, 106.9842],
                      [173.214, 107.4663], [172.4072, 105.6954], [169.8985, 100.4189],
                      [172.768, 95.2551], [186.4763, 91.8518], [186.9518, 93.1517]])  # fmt: skip


def test_a_small_piece_is_fitted_not_interpolated() -> None:
    result = smooth_stroke(RIGHT_EYE, 3.0, closed=True)
    check_promise(RIGHT_EYE, True, result, 3.0)
    path = result.path
    knots = np.vstack([path.start, path.controls[:, 2]])
    on_input = [(np.abs(RIGHT_EYE - k).max(axis=1) < 1e-9).any() for k in knots[:-1]]
    assert sum(on_input) <= int(path.corner.sum())  # only corners may be input points


@pytest.mark.parametrize(("amplitude", "period"), [(10, 60), (5, 40), (20, 80)])
def test_sparse_exact_points_keep_the_promise_at_the_ends(amplitude, period) -> None:
    # 30 exact points 4 apart along a sine: the 12 points an open end is estimated from
    # span most of a period and lie on no quadratic (the ends were 3.9-6.9 T away).
    x = 4.0 * np.arange(30)
    points = np.c_[x, amplitude * np.sin(2 * np.pi * x / period)]
    result = smooth_stroke(points, 0.5)
    check_promise(points, False, result, 0.5)
    assert len(result.path.straight) < len(points) // 2


@pytest.mark.parametrize(("side", "tolerance"), [(16.0, 0.5), (100.0, 1.0), (16.0, 3.0)])
def test_an_editors_rectangle_stays_a_rectangle(side: float, tolerance: float) -> None:
    # Four vertices, no samples between (a Tango icon's rect): each turns by 90 degrees
    # between edges far longer than the corner window. It came out as a circle.
    rect = np.array([[0, 0], [side, 0], [side, side], [0, side]], dtype=float)
    result = smooth_stroke(rect, tolerance, closed=True)
    assert result.path.straight.tolist() == [True] * 4
    assert result.deviation <= 1e-12 * side  # the lines' rounding
    assert result.path.corner.all()


def test_a_small_loop_is_not_all_corners_but_a_small_triangle_keeps_its_own() -> None:
    # The sketch's eyes: closed strokes a few T across. With a 3 T corner window a round
    # 12-gon of perimeter 34 (T = 3) turned by 94 degrees within one window: a corner.
    t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    assert not smooth_stroke(5.5 * np.c_[np.cos(t), np.sin(t)], 3.0, True).path.corner.any()
    triangle = np.array([[0, 0], [3, 0], [6, 0], [4.5, 2.6], [3, 5.2], [1.5, 2.6]])
    path = smooth_stroke(triangle, 3.0, True).path
    assert path.corner.sum() == 3 and path.straight.all()


def test_sparse_points_at_a_corner_keep_both_promises() -> None:
    # The uneven square of seed 40: gaps of about 8 at the corners (100, 100) and
    # (0, 0), whose chords pass 1.42 and 1.19 from the corners. A sharp corner there
    # would lie farther than T from the drawn stroke: the path rounds those two (within
    # T of the chord) and keeps the two whose points reach them as sharp corners.
    stroke = issue_strokes(uneven=True, seed=40)[4]
    result = smooth_stroke(stroke.points, 1.0, closed=True)
    check_promise(stroke.points, True, result, 1.0)
    path = result.path
    ends = path.controls[:, 2]
    for kept in ([100.0, 0.0], [0.0, 100.0]):
        at = np.linalg.norm(ends - kept, axis=1).argmin()
        assert np.linalg.norm(ends[at] - kept) < 0.5
        assert path.corner[(at + 1) % len(path.corner)]  # the next segment starts there
    assert int(path.straight.sum()) == 4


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
    assert re.search(r'd="M [^"]*[CL] [^"]*"', out)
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


SKETCH = Path(__file__).parents[2] / "fixtures" / "sketch-demo" / "input.svg"


@pytest.mark.parametrize("tolerance", [0.5, 1.0, 2.0])
def test_the_bundled_sketch_keeps_the_promise_and_reports_it_truly(tolerance: float) -> None:
    # At T = 0.5 the face's fit was refused ("input point 1.37 from the curve"), though
    # no point was farther than 0.485: a curve's end had slid back along the line
    # beside it, and the line's points past its new end were measured against the line
    # alone, not against the curve that runs on past them. smooth samples an SVG's
    # curves at a share of T (306 points on the face at 0.5).
    data = SKETCH.read_bytes()
    doc = read_strokes(
        str(SKETCH), data, tolerance_for=lambda _: tolerance, limits=Limits()
    ).document
    for poly in doc.polylines:
        closed = bool(poly.closed)
        check_promise(
            poly.points, closed, smooth_stroke(poly.points, tolerance, closed), tolerance
        )
