"""The numbers of docs/smooth.md that the tool gives, computed (issue 26, point 6): the
figure's segment counts, the drawings' strokes, points and segments, the shape table's
smooth column and the real strokes' sizes. The benchmark's times and the other tools'
columns are measurements (``make bench-sketch``), not checked here. The tests that fit
whole drawings or tables again are ``slow``: ``make check`` (CI) runs them; a change that
moves a fit mostly shows in ``make test``'s golden files too."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from circlesub.main import cli
from tests.tools import readme

ROOT = readme.ROOT
PAGE = ROOT / "docs/smooth.md"
HORSE = ROOT / "fixtures/smooth-drawings/openclipart-cavallo_architetto_franc_06.svg"
#: One -v line per stroke: ``polyline 'face': 60 points -> 9 segments (0 straight, 0 at
#: corners), largest distance of an input point from the curve 2.92, of the curve from
#: the stroke 2.97``: name, points, segments, straight, corners, the two distances.
REPORT = re.compile(
    r"polyline '([^']+)': (\d+) points? -> (\d+) segments? \((\d+) straight, (\d+) at "
    r"corners\), largest distance of an input point from the curve ([\d.e+-]+), of the "
    r"curve from the stroke ([\d.e+-]+)"
)


def text() -> str:
    """The page, its lines joined (a phrase may break anywhere)."""
    return " ".join(PAGE.read_text().split())


def smooth(source: Path, tolerance: float, *more: str) -> tuple[bytes, list[tuple[str, ...]]]:
    """The SVG ``smooth -v`` writes to stdout, and its per-stroke report."""
    args = ["smooth", str(source), "--tolerance", str(tolerance), "-v", *more]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    return result.stdout_bytes, REPORT.findall(result.stderr)


def totals(report: list[tuple[str, ...]]) -> tuple[int, int, int]:
    """(strokes, points, segments) of a report."""
    return len(report), sum(int(r[1]) for r in report), sum(int(r[2]) for r in report)


def test_the_sketch_figure_counts_are_the_tools() -> None:
    svg, report = smooth(ROOT / "fixtures/sketch-demo/input.svg", 3, "--precision", "3")
    assert svg == (ROOT / "docs/figures/smooth-after.svg").read_bytes()  # make figures-smooth
    cubics = {r[0]: int(r[2]) - int(r[3]) for r in report}
    assert (
        text().count(
            f"the face in {cubics['face']} cubics, the smile in {cubics['smile']}, the left eye "
            f"in {cubics['left-eye']} and the right eye in {cubics['right-eye']},"
        )
        == 1
    )


@pytest.mark.slow
def test_the_drawings_rows_are_the_tools() -> None:
    page = text()
    _, tango = smooth(ROOT / "fixtures/real-tango-forward/input.svg", 0.25)
    strokes, points, segments = totals(tango)
    assert f"| {strokes} strokes, {points:,} points, {segments} segments" in page
    counts = {t: totals(smooth(HORSE, t)[1]) for t in (0.5, 1, 2)}
    strokes, points, segments = counts[0.5]
    assert f"| {strokes} strokes, {points:,} points, {segments:,} segments" in page
    p = {t: f"{c[1]:,}" for t, c in counts.items()}
    s = {t: f"{c[2]:,}" for t, c in counts.items()}
    assert f"{p[0.5]} points at T = 0.5, {p[1]} at T = 1, {p[2]} at T = 2)" in page
    assert f"The new fitter writes {s[0.5]}, {s[1]} and {s[2]} segments at T = 0.5" in page


def test_the_drawn_horse_is_as_the_page_says() -> None:
    from circlesub.io.readers import Limits, read_document

    data = HORSE.read_bytes()
    ends = read_document(HORSE.name, data, None, flatten_curves=False, limits=Limits())
    points = sum(len(p.points) for p in ends.document.polylines)
    # Curve segments as drawn: one per C S Q T A command, and one per repeated set of
    # its numbers (a C with 12 numbers is two curves).
    arity = {"c": 6, "s": 4, "q": 4, "t": 2, "a": 7}
    curves = 0
    for d in re.findall(rb'\sd="([^"]*)"', data):
        for command, numbers in re.findall(rb"([A-Za-z])([^A-Za-z]*)", d):
            key = command.decode().lower()
            if key in arity:
                count = len(re.findall(rb"-?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", numbers))
                curves += count // arity[key]
    assert f"The horse is {curves} curve segments as drawn ({points} end points;" in text()


def shape_rows() -> dict[str, str]:
    """The shape table's smooth cells by stroke name: ``segments / truth / input``."""
    rows = re.findall(r"^\| ([a-z-]+) \| (\d+ / [\d.]+ / [\d.]+) \|", PAGE.read_text(), re.M)
    return dict(rows)


@pytest.mark.slow
def test_the_shape_table_smooth_column_is_the_tools() -> None:
    sketch = pytest.importorskip("tests.bench.sketch")  # shapely, as the benchmark
    from tests.helpers.strokes import issue_strokes

    strokes = issue_strokes(seed=0) + issue_strokes(uneven=True, seed=0)
    rows = shape_rows()
    assert sorted(rows) == sorted(s.name for s in strokes)
    for stroke in strokes:
        n, curve, _ = sketch.ours(stroke)
        hd, promise = sketch.measures(stroke, curve, stroke.closed)
        assert rows[stroke.name] == f"{n} / {hd:.2f} / {promise:.2f}", stroke.name


def test_the_real_strokes_are_as_the_page_says() -> None:
    from tests.helpers.strokes import real_strokes

    sizes = [len(s.points) for s in real_strokes()]
    assert f"{len(sizes)} pen strokes of {min(sizes)} to {max(sizes)} samples" in text()


@pytest.mark.slow
def test_the_tolerance_paragraph_is_the_tools() -> None:
    sketch = ROOT / "fixtures/sketch-demo/input.svg"
    svg, _ = smooth(sketch, 1, "--precision", "3")
    assert svg == (ROOT / "docs/figures/smooth-tolerance-1.svg").read_bytes()  # current
    at = {t: {r[0]: r for r in smooth(sketch, t)[1]} for t in (1, 3, 5)}
    _, _, n, _, corners, far, _ = at[1]["face"]
    _, _, smile, _, smile_corners, _, _ = at[1]["smile"]
    page = text()
    assert (
        f"at T = 1 the face takes {n} segments ({corners} at corners), its largest distance "
        f"{far}, and the smile {smile} ({smile_corners} at corners)"
    ) in page
    _, _, n, _, _, far, _ = at[3]["face"]
    assert f"At T = 3 the face is {n} segments, its largest distance {far}," in page
    _, _, n, _, _, far, stray = at[5]["face"]
    assert f"and at T = 5 it is {n}, at {far}:" in page
    assert f"lets the curve stray {stray} from the stroke" in page


@pytest.mark.slow
def test_the_speed_table_segments_are_the_tools() -> None:
    # The segment counts of the speed table's smooth column, for its rows under 5,000
    # points (the 10,000-point fits take seconds; their counts are make bench-sketch's).
    sketch = pytest.importorskip("tests.bench.sketch")
    from circlesub.schemes.fit import smooth_stroke

    cells = dict(re.findall(r"^\| ((?:noisy sine|circle r 50|real stroke)[^|]*?)(?:, T [^|]*)? "
                            r"\| (\d+) / ", PAGE.read_text(), re.M))  # fmt: skip
    rows = [r for r in sketch.speed_strokes() + sketch.real_strokes_of_test() if len(r[1]) < 5000]
    checked = 0
    for name, points, closed, tolerance in rows:
        if name in cells:
            path = smooth_stroke(points, tolerance, closed=closed).path
            assert cells[name] == str(len(path.straight)), name
            checked += 1
    assert checked == 8
