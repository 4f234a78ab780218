"""Cubic Bézier output (circlesub.schemes.bezier, ``--path-style cubic``)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml
from click.testing import CliRunner

from circlesub.io.writers import cubic_path_data as path_data
from circlesub.main import cli
from circlesub.schemes.bezier import fit_cubics, sample
from circlesub.schemes.testing import EPS
from tests.helpers.sketches import CENTRE, JITTER, RADIUS

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
CUBIC_CASES = sorted(
    p.parent
    for p in FIXTURES.glob("*/config.yaml")
    if (yaml.safe_load(p.read_text()).get("output") or {}).get("path_style") == "cubic"
)


def parse_cubic(d: str) -> tuple[np.ndarray, np.ndarray, bool]:
    """``M x,y C ... [Z]`` as the start point, (S, 3, 2) controls and closedness."""
    assert re.fullmatch(
        r"M [-\d.]+,[-\d.]+( C [-\d.]+,[-\d.]+ [-\d.]+,[-\d.]+ [-\d.]+,[-\d.]+)*( Z)?", d
    )
    numbers = np.array([float(v) for v in re.findall(r"-?\d+(?:\.\d+)?", d)]).reshape(-1, 2)
    return numbers[0], numbers[1:].reshape(-1, 3, 2), d.endswith(" Z")


def parse_polyline(d: str) -> np.ndarray:
    return np.array([float(v) for v in re.findall(r"-?\d+(?:\.\d+)?", d)]).reshape(-1, 2)


def segments(start: np.ndarray, controls: np.ndarray) -> np.ndarray:
    """(S, 4, 2) with each segment's start point."""
    begins = np.concatenate([start[None], controls[:-1, 2]])
    return np.concatenate([begins[:, None], controls], axis=1)


def run(case: Path, *more: str) -> tuple[str, list[str]]:
    """The SVG of a golden case (with more flags) and its path ``d`` strings."""
    (source,) = case.glob("input.*")
    extra = shlex.split((case / "args").read_text()) if (case / "args").exists() else []
    args = ["refine", str(source), *extra, "-c", str(case / "config.yaml"), *more, "-o", "-"]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.stderr
    return result.stdout, re.findall(r' d="([^"]+)"', result.stdout)


def assert_g1(start: np.ndarray, controls: np.ndarray, closed: bool, precision: int) -> None:
    """Same tangent direction on both sides of every join (to the written precision)."""
    seg = segments(start, controls)
    incoming = seg[:-1, 3] - seg[:-1, 2]
    outgoing = seg[1:, 1] - seg[1:, 0]
    if closed:
        incoming = np.vstack([incoming, seg[-1, 3] - seg[-1, 2]])
        outgoing = np.vstack([outgoing, seg[0, 1] - seg[0, 0]])
    cross = incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0]
    dot = np.sum(incoming * outgoing, axis=1)
    lengths = np.linalg.norm(incoming, axis=1) * np.linalg.norm(outgoing, axis=1)
    assert (dot > 0).all()
    # Rounding the control points to `precision` decimals moves each by 0.71 units of
    # the last decimal, so tilts each tangent by 1.42 of them over its length: the sine
    # between the two sides by 2.83 / arm at most. The fitter's controls are collinear
    # to a few EPS of the coordinates over the arm, and this test's sine rounds by 4 EPS.
    arm = np.minimum(np.linalg.norm(incoming, axis=1), np.linalg.norm(outgoing, axis=1))
    size = np.abs(seg).max()
    bound = 3 * 10.0**-precision / arm + 8 * EPS * (1 + size / arm)
    assert (np.abs(cross) / lengths <= bound).all()


def test_noisy_circle_becomes_a_few_dozen_smooth_segments() -> None:
    """--simplify 2 --depth auto --tolerance 0.05 --path-style cubic on 400 jittered points.

    Measured: 21 segments; every sampled point at most 0.50007 from the true circle
    (the jitter band is radius 100 ± 0.5; 7e-5 beyond it, far below the tolerance).
    """
    _, (d,) = run(FIXTURES / "sketch-circle")
    start, controls, closed = parse_cubic(d)
    assert closed and np.array_equal(controls[-1, 2], start)  # closed without a seam
    assert len(controls) <= 36
    points = sample(segments(start, controls), 64)
    radius = np.linalg.norm(points - CENTRE, axis=-1)
    # The jitter band, widened by the tolerance the run promises.
    assert np.abs(radius - RADIUS).max() <= JITTER + 0.05
    assert_g1(start, controls, closed, 3)


@pytest.mark.parametrize("case", CUBIC_CASES, ids=[c.name for c in CUBIC_CASES])
def test_cubic_output_is_within_tolerance_of_polyline_output(case: Path) -> None:
    config = yaml.safe_load((case / "config.yaml").read_text())
    precision = (config.get("output") or {}).get("precision", 6)
    tolerances = {None: config["tolerance"]}
    for pid, entry in (config.get("polylines") or {}).items():
        tolerances[pid] = entry.get("tolerance", config["tolerance"])
    cubic_svg, cubic = run(case)
    _, polyline = run(case, "--path-style", "polyline")
    ids = re.findall(r'<path d="[^"]+"[^>]* id="([^"]+)"', cubic_svg)
    assert len(cubic) == len(polyline) == len(ids) > 0
    for d_cubic, d_line, pid in zip(cubic, polyline, ids, strict=True):
        start, controls, closed = parse_cubic(d_cubic)
        assert closed == d_line.endswith(" Z")
        assert_g1(start, controls, closed, precision)
        curve = shapely.linestrings(sample(segments(start, controls), 64).reshape(-1, 2))
        points = parse_polyline(d_line)
        line = shapely.linearrings(points) if closed else shapely.linestrings(points)
        # Both paths written to `precision` decimals: each point 0.71 units of the last
        # decimal off, the two curves 1.42 (GEOS's own rounding, 1e-13, aside).
        rounding = 2 * 10.0**-precision
        tol = tolerances.get(pid, tolerances[None])
        assert shapely.hausdorff_distance(curve, line, densify=0.1) <= tol + rounding


def test_cubic_svg_is_much_smaller_at_equal_accuracy() -> None:
    """The spiral (sketch-cubic: depth 5, tolerance 0.01).

    Against the limit curve (depth 9 as its stand-in) the 16 cubic segments are 0.0097
    off; the depth-4 polyline is 0.017 off, so equal accuracy needs depth 5 (0.0045 off).
    Measured: cubic SVG 1,335 bytes, depth-5 polyline SVG 5,790 bytes: 4.3 times
    smaller (the path data alone: 5.7 times).
    """
    case = FIXTURES / "sketch-cubic"
    cubic_svg, (d,) = run(case)
    start, controls, _ = parse_cubic(d)
    curve = shapely.linestrings(sample(segments(start, controls), 64).reshape(-1, 2))
    _, (limit,) = run(case, "--path-style", "polyline", "--depth", "9")
    limit_line = shapely.linestrings(parse_polyline(limit))

    def error(depth: int) -> tuple[float, int]:
        svg, (line,) = run(case, "--path-style", "polyline", "--depth", str(depth))
        off = shapely.hausdorff_distance(shapely.linestrings(parse_polyline(line)), limit_line)
        return off, len(svg)

    cubic_error = shapely.hausdorff_distance(curve, limit_line, densify=0.1)
    assert error(4)[0] > cubic_error  # depth 4 is not as accurate as the cubics
    polyline_error, polyline_size = error(5)
    assert polyline_error <= cubic_error
    assert len(cubic_svg) * 4 < polyline_size
    # Not rounding (sizes are whole numbers): the docstring's figures, to 5 %.
    assert len(cubic_svg) / polyline_size == pytest.approx(1335 / 5790, rel=0.05)


def test_fit_on_an_exact_circle_is_one_segment_per_span() -> None:
    angle = np.linspace(0, 2 * np.pi, 257)[:-1]
    points = np.c_[np.cos(angle), np.sin(angle)] * 10
    knots = np.zeros(256, dtype=bool)
    knots[::32] = True  # 8 input points
    cubics = fit_cubics(points, [0, 256], [True], knots, 0.01)
    assert cubics.counts.tolist() == [8]
    assert cubics.deviation[0] <= 0.01
    seg = segments(cubics.start[0], cubics.controls)
    radius = np.linalg.norm(sample(seg, 50), axis=-1)
    # An approximation threshold, not rounding: measured 1.09e-3 (a cubic per 45
    # degrees, fitted to the 256-gon), rounding moves it by ~1e-15.
    assert np.abs(radius - 10).max() < 2e-3


def test_splits_where_one_segment_is_not_enough_and_formats_in_bulk() -> None:
    t = np.linspace(0, 4 * np.pi, 401)
    wave = np.c_[t * 5, np.sin(t) * 10]
    knots = np.zeros(401, dtype=bool)  # only the ends: splitting must do the work
    cubics = fit_cubics(
        np.vstack([wave, [[0, 0], [1, 1]]]),
        [0, 401, 403],
        [False, False],
        np.r_[knots, False, False],
        0.01,
    )
    assert cubics.counts[0] > 4 and cubics.counts[1] == 1
    assert (cubics.deviation <= 0.01).all()
    d = path_data(cubics, 2)
    assert d[1] == "M 0.00,0.00 C 0.33,0.33 0.67,0.67 1.00,1.00"
    assert d[0].startswith("M 0.00,0.00 C ") and not d[0].endswith("Z")
    one = fit_cubics(np.zeros((1, 2)), [0, 1], [False], [True], 0.1)
    assert path_data(one, 1) == ["M 0.0,0.0"]
