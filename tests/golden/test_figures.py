"""Figures: golden outputs, SVG 1.1 validity, label layout, scale invariance, a browser.

Golden cases are the folders of ``fixtures/figures/`` (see its README): ``args`` is one
``circlesub`` command line run inside the folder, its stdout compared with
``expected.*``. On a mismatch the obtained file is written beside the expected one
(``expected.obtained.*``, git-ignored) and a diff shown; ``--regen-golden`` rewrites
the expected file and still fails, for a person to review.

The browser tests render the golden figures in headless Chromium (``chromium`` on
PATH, or ``$CHROMIUM``); without it they are skipped.
"""

from __future__ import annotations

import itertools
import json
import math
import re
import shlex
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import svgwrite.validator2
from click.testing import CliRunner

from circlesub import figures
from circlesub.main import cli
from circlesub.schemes import Batch
from circlesub.schemes.testing import EPS
from tests.helpers.browser import CachedBrowser, find_chromium, ink, read_png, svg_size
from tests.helpers.golden import FIGURE_CASES, golden_problem, run_figure_case

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures" / "figures"
CASES = FIGURE_CASES
SVG_CASES = [c for c in CASES if shlex.split((c / "args").read_text())[0] in ("plot", "compare")]
COMB_CASES = [c for c in CASES if "--comb" in (c / "args").read_text()]
NS = "{http://www.w3.org/2000/svg}"


def check_golden(case: Path, name: str, data: bytes, regen: bool) -> None:
    problem = golden_problem(case / name, data, regen)
    if problem:
        pytest.fail(problem)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_golden(case: Path, request: pytest.FixtureRequest) -> None:
    name, data = run_figure_case(case)
    check_golden(case, name, data, request.config.getoption("--regen-golden"))


@pytest.mark.parametrize("case", SVG_CASES + COMB_CASES, ids=lambda c: c.name)
def test_output_is_byte_stable(case: Path) -> None:
    assert run_figure_case(case) == run_figure_case(case)


# --------------------------------------------------------------------------- SVG 1.1


def expected_svg(case: Path) -> ET.Element:
    return ET.fromstring((case / "expected.svg").read_bytes())


@pytest.mark.parametrize("case", SVG_CASES + COMB_CASES, ids=lambda c: c.name)
def test_valid_svg_11(case: Path) -> None:
    """Every element, child and attribute is allowed by SVG 1.1 Full (svgwrite's tables)."""
    root = expected_svg(case)
    assert root.tag == f"{NS}svg" and root.get("version") == "1.1"
    validator = svgwrite.validator2.get_validator("full", debug=True)
    for element in root.iter():
        tag = element.tag.removeprefix(NS)
        for child in element:
            validator.check_valid_children(tag, child.tag.removeprefix(NS))
        attributes = {k: v for k, v in element.attrib.items() if not k.startswith("{")}
        validator.check_all_svg_attribute_values(tag, attributes)


@pytest.mark.parametrize("case", SVG_CASES, ids=lambda c: c.name)
def test_figure_is_sized_in_px(case: Path) -> None:
    root = expected_svg(case)
    width, height = float(root.get("width")), float(root.get("height"))
    assert root.get("viewBox") == f"0 0 {root.get('width')} {root.get('height')}"
    assert 300 <= width <= 2000 and 200 <= height <= 2000


def text_boxes(root: ET.Element) -> list[tuple[str, float, float, float, float]]:
    """Estimated boxes ``(text, x0, y0, x1, y1)`` of every text, as the layout sees them."""
    boxes = []
    parents = {child: parent for parent in root.iter() for child in parent}
    for element in root.iter(f"{NS}text"):
        size, anchor, node = None, "start", element
        while node is not None:
            size = size or node.get("font-size")
            if node.get("text-anchor") and anchor == "start":
                anchor = node.get("text-anchor")
            node = parents.get(node)
        em = float(size)
        text = element.text or ""
        width = figures.text_width(text, em)
        x, y = float(element.get("x")), float(element.get("y"))
        x0 = {"start": x, "middle": x - width / 2, "end": x - width}[anchor]
        box = (x0, y - 0.8 * em, x0 + width, y + 0.3 * em)  # ascent and descent
        turn = re.fullmatch(r"rotate\(-90 ([\d.]+) ([\d.]+)\)", element.get("transform", ""))
        if turn:  # a y-axis label: rotate the box about (cx, cy)
            cx, cy = float(turn.group(1)), float(turn.group(2))
            box = (cx + box[1] - cy, cy - (box[2] - cx), cx + box[3] - cy, cy - (box[0] - cx))
        boxes.append((text, *box))
    return boxes


def overlapping(boxes: list[tuple[str, float, float, float, float]]) -> list[str]:
    found = []
    for a, b in itertools.combinations(boxes, 2):
        if a[1] < b[3] and b[1] < a[3] and a[2] < b[4] and b[2] < a[4]:
            found.append(f"{a[0]!r} and {b[0]!r}")
    return found


@pytest.mark.parametrize("case", SVG_CASES, ids=lambda c: c.name)
def test_labels_do_not_overlap(case: Path) -> None:
    root = expected_svg(case)
    boxes = text_boxes(root)
    assert len(boxes) > 10
    assert not overlapping(boxes)
    width, height = float(root.get("width")), float(root.get("height"))
    for text, x0, y0, x1, y1 in boxes:
        assert x0 >= 0 and x1 <= width and y0 >= 0 and y1 <= height, f"{text!r} leaves the page"
    sizes = {float(t.get("font-size")) for t in root.iter() if t.get("font-size")}
    assert min(sizes) >= 11, "text must stay legible at 100 %"


# --------------------------------------------------------------------------- units


def test_nice_steps() -> None:
    assert figures.nice_step(10, 5) == 2
    assert figures.nice_step(1, 4) == 0.2
    assert figures.nice_step(7, 1) == 10
    # 1 (or 10) times 10.0**-300 (or two powers that far down): each power within an
    # ulp, the products half an ulp each.
    assert figures.nice_step(3e-300, 3) == pytest.approx(1e-300, rel=4 * EPS, abs=0)
    t = figures.ticks(0.0, 6.3, 6)
    assert t.values.tolist() == [0, 1, 2, 3, 4, 5, 6] and t.labels[-1] == "6"
    t = figures.ticks(0.95, 1.05, 5)
    assert t.labels == ["0.96", "0.98", "1.00", "1.02", "1.04"] and t.exponent == 0


def test_long_tick_labels_get_a_common_power_of_ten() -> None:
    tiny = figures.ticks(0.0, 3.3e-7, 3)
    assert tiny.exponent == -7 and tiny.labels == ["0", "1", "2", "3"]
    huge = figures.ticks(-2e12, 2e12, 4)
    assert huge.exponent == 12 and huge.labels == ["-2", "-1", "0", "1", "2"]
    assert figures.times_ten(-7) == " (×10⁻⁷)"


def panel_of(
    points: np.ndarray, closed: bool, kappa: np.ndarray, exponent: int = 0
) -> figures.Panel:
    """A panel of one polyline, its points and arc length scaled by ``2**exponent``."""
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    points, s = np.ldexp(points, exponent), np.ldexp(s, exponent)
    curve = Batch(points, np.array([0, len(points)]), np.array([closed]))
    return figures.Panel("t", [], curve, s, kappa, curve, s[::4], np.zeros(len(s[::4]), int))


def curve_paths(svg: bytes) -> list[str]:
    """The curve's path, and the x coordinates of the curvature trace (its y axis has
    nice ticks in data units, which differ with the scale)."""
    root = ET.fromstring(svg)
    curve, trace = (
        p.get("d") for p in root.iter(f"{NS}path") if p.get("stroke") in figures.PALETTE
    )
    return [curve, re.sub(r",[-\d.]+", "", trace)]


@pytest.mark.parametrize("exponent", [-1000, -60, 0, 60, 1000])
def test_drawing_does_not_depend_on_the_data_scale(exponent: int) -> None:
    """Data scaled by 2**k (exact) give the same curve and trace on the page."""
    angle = np.linspace(0, 5, 41)
    points = np.stack([np.cos(angle) * (1 + angle), np.sin(angle)], axis=1)
    kappa = np.cos(3 * angle)
    reference = curve_paths(figures.plot_figure(panel_of(points, False, kappa)))
    scaled = panel_of(points, False, np.ldexp(kappa, -exponent), exponent)
    assert curve_paths(figures.plot_figure(scaled)) == reference


def test_kappa_range_is_shared_and_flat_traces_stay_flat() -> None:
    angle = np.linspace(0, 2 * np.pi, 33)[:-1]
    circle = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    flat = panel_of(circle, True, np.ones(32))
    assert figures.kappa_range([flat]) == (0.95, 1.05)
    wavy = panel_of(circle, True, 1 + 0.5 * np.cos(8 * angle))
    lo, hi = figures.kappa_range([flat, wavy])
    assert lo < 0.5 and hi > 1.5


def circle_lines(radius: float, n: int = 64) -> tuple[Batch, np.ndarray]:
    angle = 2 * np.pi * np.arange(n) / n
    points = radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)  # counter-clockwise
    return Batch(points, np.array([0, n]), np.array([True])), np.full(n, 1 / radius)


@pytest.mark.parametrize("radius", [1e-9, 1.0, 1e9])
def test_comb_sides_and_automatic_scale(radius: float) -> None:
    lines, kappa = circle_lines(radius)
    outside = figures.comb(lines, kappa)
    length = np.linalg.norm(outside.tip - outside.base, axis=1)
    # every hair is the 95th-percentile one: 10 % of the diagonal (2 sqrt 2 r; the box
    # is exact, cos(pi) = -1 and sin(pi/2) = 1 in floating point). Rounding: the
    # diagonal, scale and hair 3 EPS, the unit normal 2 EPS, and base + hair - base
    # loses the hair's 0.28 r against r, 2.5 EPS per coordinate: under 16 EPS.
    expected = np.full(64, 0.1 * 2 * math.sqrt(2) * radius)
    assert length == pytest.approx(expected, rel=16 * EPS, abs=0)
    assert (np.linalg.norm(outside.tip, axis=1) > radius).all()  # away from the centre
    centre = figures.comb(lines, kappa, side="centre")
    assert (np.linalg.norm(centre.tip, axis=1) < radius).all()
    assert outside.close[-1] and outside.start[0] and not outside.start[1:].any()


def test_comb_skips_undefined_curvature_and_honours_the_scale() -> None:
    points = np.array([[0.0, 0], [1, 0], [2, 1], [3, 3]])
    lines = Batch(points, np.array([0, 4]), np.array([False]))
    kappa = np.array([np.nan, 0.5, -0.25, np.nan])
    hairs = figures.comb(lines, kappa, scale=2.0)
    assert len(hairs.base) == 2 and not hairs.close.any()
    # Scale times curvature is exact; the unit normal 2 EPS, and base + hair - base
    # loses a hair of 0.5 against coordinates up to 3: 6 EPS per coordinate.
    lengths = np.linalg.norm(hairs.tip - hairs.base, axis=1)
    assert lengths == pytest.approx([1.0, 0.5], rel=16 * EPS, abs=0)


def test_comb_needs_svg_output(tmp_path: Path) -> None:
    source = FIXTURES / "comb" / "input.csv"
    result = CliRunner().invoke(cli, ["refine", str(source), "--comb", "--format", "csv"])
    assert result.exit_code == 2 and "--comb and --show-input draw SVG" in result.stderr
    result = CliRunner().invoke(cli, ["refine", str(source), "--comb-scale", "2"])
    assert result.exit_code == 2 and "--comb-scale needs --comb" in result.stderr


def test_comb_layers_sit_under_the_curve_and_fit_the_view(tmp_path: Path) -> None:
    root = expected_svg(FIXTURES / "comb")
    order = [e.get("id") for e in root if e.tag in (f"{NS}g", f"{NS}path")]
    assert order[:2] == ["input", "comb"] and order[2:] == ["petal", "blob"]
    x, y, w, h = map(float, root.get("viewBox").split())
    tips = re.findall(
        r"[ML]([-\d.]+),([-\d.]+)", root.find(f".//{NS}path[@id='comb-outline']").get("d")
    )
    xy = np.array(tips, dtype=float)
    assert (xy[:, 0] >= x).all() and (xy[:, 0] <= x + w).all()
    assert (xy[:, 1] >= y).all() and (xy[:, 1] <= y + h).all()


def test_plot_marks_every_input_point() -> None:
    root = expected_svg(FIXTURES / "plot-spiral")
    marks = root.find(f".//{NS}path[@id='panel-1-marks']").get("d")
    points = len((FIXTURES / "plot-spiral" / "input.csv").read_text().splitlines()) - 1
    assert marks.count("M") == points


def test_compare_defaults_are_the_papers_figure(monkeypatch: pytest.MonkeyPatch) -> None:
    root = expected_svg(FIXTURES / "compare-default")
    titles = [t.text for t in root.iter(f"{NS}text") if t.get("font-weight") == "bold"]
    assert titles == ["cubic-bspline", "four-point", "circle-four-point"]
    assert "8 → 128 points" in ET.tostring(root, encoding="unicode")


# --------------------------------------------------------------------------- browser

CHROMIUM = find_chromium()
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium not found (apt-get install chromium): browser tests skipped"
)
RENDERED = SVG_CASES + COMB_CASES


@pytest.fixture(scope="module")
def browser(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[CachedBrowser]:
    """One Chromium for every browser test, started only if a golden changed: answers are
    kept in pytest's cache folder by a hash of the page and the browser's version."""
    assert CHROMIUM is not None
    cache = getattr(request.config, "cache", None)  # None with -p no:cacheprovider
    folder = cache.mkdir("browser") if cache is not None else tmp_path_factory.mktemp("browser")
    with CachedBrowser(CHROMIUM, folder) as cached:
        yield cached


@needs_chromium
@pytest.mark.parametrize("case", RENDERED, ids=lambda c: c.name)
def test_renders_in_a_browser(case: Path, tmp_path: Path, browser: CachedBrowser) -> None:
    png = tmp_path / "figure.png"
    width, height = svg_size(case / "expected.svg")
    png.write_bytes(browser.screenshot(case / "expected.svg", (width, height)))
    pixels = read_png(png)
    assert pixels.shape[:2] == (height, width)
    assert 0.01 < ink(pixels) < 0.5, "blank (or black) picture"
    # drawn all over, not in one corner: ink in every horizontal and vertical third
    for part in (*np.array_split(pixels, 3, axis=0), *np.array_split(pixels, 3, axis=1)):
        assert ink(part) > 0.002


OVERLAP_PAGE = """<!DOCTYPE html>
<html><body style="margin:0">{svg}
<pre id="result"></pre>
<script>
const boxes = [...document.querySelectorAll("svg text")].map(t => {{
  const r = t.getBoundingClientRect();
  return [t.textContent, r.left, r.top, r.right, r.bottom];
}});
const svg = document.querySelector("svg").getBoundingClientRect();
const bad = [];
for (let i = 0; i < boxes.length; i++) {{
  const a = boxes[i];
  if (a[1] < svg.left || a[3] > svg.right || a[2] < svg.top || a[4] > svg.bottom)
    bad.push("outside: " + a[0]);
  for (let j = i + 1; j < boxes.length; j++) {{
    const b = boxes[j];
    if (a[1] < b[3] - 0.5 && b[1] < a[3] - 0.5 && a[2] < b[4] - 0.5 && b[2] < a[4] - 0.5)
      bad.push(a[0] + " / " + b[0]);
  }}
}}
document.getElementById("result").textContent = JSON.stringify({{n: boxes.length, bad}});
</script></body></html>
"""


@needs_chromium
@pytest.mark.parametrize("case", SVG_CASES, ids=lambda c: c.name)
def test_no_overlapping_labels_in_a_browser(
    case: Path, tmp_path: Path, browser: CachedBrowser
) -> None:
    """The browser's own text boxes (real fonts) do not overlap or leave the figure."""
    svg = (case / "expected.svg").read_text(encoding="utf-8").split("?>", 1)[1]
    page = tmp_path / "page.html"
    page.write_text(OVERLAP_PAGE.format(svg=svg), encoding="utf-8")
    found = browser.evaluate(page, 'document.getElementById("result").textContent')
    assert found, "the page's script did not run"
    result = json.loads(found)
    assert result["n"] > 10 and result["bad"] == []


DOCS = FIXTURES.parent.parent / "docs" / "figures"


@pytest.mark.parametrize(
    ("figure", "case"), [("compare", "compare-default"), ("comb", "comb"), ("plot", "plot-spiral")]
)
def test_readme_figures_are_the_tools_output(figure: str, case: str) -> None:
    """docs/figures/*.svg are what `make figures` writes, i.e. these goldens."""
    shown = DOCS / f"{figure}.svg"
    assert shown.read_bytes() == (FIXTURES / case / "expected.svg").read_bytes(), "make figures"
