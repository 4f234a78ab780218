"""Sketch helpers: simplify and the self-intersection check, alone and through the CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st

from circlesub.main import cli
from circlesub.schemes import Batch
from circlesub.schemes.crossings import (
    _star_or_monotone,
    provably_simple,
    revisits,
    self_intersecting,
)
from circlesub.schemes.simplification import simplify
from circlesub.schemes.testing import EPS
from tests.helpers.sketches import circle_csv, figure_eight, noisy_circle

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


def test_fixture_input_is_the_generated_circle() -> None:
    # Exact text: no coordinate is within 9e5 ulp of a tie at 4 decimals, so a cosine
    # or sine off by 2 ulp (another libm or SIMD path) writes the same digits.
    text = circle_csv(noisy_circle())
    assert (FIXTURES / "sketch-circle" / "input.csv").read_text() == text
    assert (FIXTURES / "sketch-simplify" / "input.csv").read_text() == text


def test_simplify_keeps_closed_rings_and_order() -> None:
    circle = noisy_circle()
    ring = np.vstack([circle, circle[:1]])  # closed, given with its first point repeated
    out = simplify([circle, ring, circle], [True, True, False], [2.0, 2.0, np.nan], 3)
    keep = out.keep[0]
    assert 15 <= len(keep) <= 40
    assert (np.diff(keep) > 0).all()  # input order, whatever the ring's start after GEOS
    np.testing.assert_array_equal(out.keep[1], keep)  # the repeat is dropped, not kept
    assert out.removed.tolist() == [400 - len(keep), 401 - len(keep), 0]
    # Every dropped point is within the tolerance of the simplified ring (1.97 at most:
    # GEOS measured it so when simplifying; measured again, a point-to-segment distance
    # rounds by at most 8 EPS of the coordinates, 250).
    simplified = shapely.linearrings(circle[keep])
    assert shapely.distance(shapely.points(circle), simplified).max() <= 2.0 + 16 * EPS * 250


def test_simplify_keeps_the_scheme_minimum_and_skips_3d() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1e-3], [0, 1e-3]], dtype=float)
    out = simplify([square], [True], 10.0, 4)
    assert out.removed.tolist() == [0]  # 3 points would be fewer than the 4 asked for
    three = np.c_[noisy_circle(50), np.zeros(50)]
    out = simplify([three], [True], 2.0, 3)
    assert out.removed.tolist() == [0] and out.skipped == [0]


def test_self_intersection_on_figure_eight_not_circle() -> None:
    eight = figure_eight()
    circle = noisy_circle(60, jitter=0.0)
    found = self_intersecting(
        Batch.from_polylines([eight, circle, eight[:10]], [True, True, False])
    )
    assert found.tolist() == [True, False, False]


def _run(tmp_path: Path, points: np.ndarray, *args: str):
    source = tmp_path / "in.csv"
    source.write_text(circle_csv(points, "shape"))
    return CliRunner().invoke(
        cli, ["refine", str(source), "--closed", "-o", str(tmp_path / "out.svg"), *args]
    )


#: A simple pentagon whose four-point refinement crosses itself at its short edge.
LOOPS_WHEN_REFINED = 10 * np.array(
    [[0.72, 0.03], [-0.12, 0.77], [-0.85, 0.15], [0.27, -0.33], [0.27, -0.26]]
)


def test_cli_warns_on_a_crossing_made_by_refining_and_strict_refuses(tmp_path: Path) -> None:
    result = _run(tmp_path, LOOPS_WHEN_REFINED, "--scheme", "four-point")
    assert result.exit_code == 0
    assert result.stderr.count("\n") == 1 and result.stderr.startswith("circlesub: warning: ")
    assert "1 polyline crosses itself after refining, its input not: 'shape'" in result.stderr
    quiet = _run(tmp_path, noisy_circle())
    assert quiet.exit_code == 0 and "crosses itself" not in quiet.stderr
    strict = _run(tmp_path, LOOPS_WHEN_REFINED, "--scheme", "four-point", "--strict")
    assert strict.exit_code == 1
    assert (
        "polyline 'shape' crosses itself after refining, its input does not (--strict)"
        in strict.stderr
    )


def test_a_crossing_already_drawn_is_not_warned_about(tmp_path: Path) -> None:
    # A figure eight crosses itself as drawn: refined, it still does, and that is the
    # drawing's (real files warned 1,700 times, mostly about such crossings).
    result = _run(tmp_path, figure_eight())
    assert result.exit_code == 0 and "crosses itself" not in result.stderr
    assert _run(tmp_path, figure_eight(), "--strict").exit_code == 0


def test_crossings_are_one_warning_per_file(tmp_path: Path) -> None:
    text = "polyline,x,y\n" + "".join(
        f"p{k},{x + 30 * k},{y}\n" for k in range(5) for x, y in LOOPS_WHEN_REFINED
    )
    (tmp_path / "in.csv").write_text(text)
    result = CliRunner().invoke(
        cli,
        ["refine", str(tmp_path / "in.csv"), "--closed", "--scheme", "four-point",
         "-o", str(tmp_path / "out.svg")],
    )  # fmt: skip
    assert result.exit_code == 0
    assert result.stderr.splitlines() == [
        f"circlesub: warning: {tmp_path / 'in.csv'}: 5 polylines cross themselves after "
        "refining, their inputs not: 'p0', 'p1', 'p2' and 2 more"
    ]


def test_cli_reports_simplify_and_depth(tmp_path: Path) -> None:
    result = _run(
        tmp_path, noisy_circle(), "--simplify", "2", "--depth", "auto", "--tolerance", "0.05", "-v"
    )
    assert result.exit_code == 0, result.stderr
    assert "polyline 'shape': simplify removed 379 of 400 points" in result.stderr
    assert "polyline 'shape': depth auto reached 3" in result.stderr
    svg = (tmp_path / "out.svg").read_text()
    assert "<!-- circlesub: depth auto reached 3: the next step would move no point" in svg


def test_cli_depth_auto_needs_a_tolerance(tmp_path: Path) -> None:
    result = _run(tmp_path, noisy_circle(), "--depth", "auto")
    assert result.exit_code == 2
    assert "depth auto needs a tolerance" in result.stderr
    cubic = _run(tmp_path, noisy_circle(), "--path-style", "cubic")
    assert cubic.exit_code == 2 and "path_style cubic needs a tolerance" in cubic.stderr


@st.composite
def polylines(draw: st.DrawFn) -> tuple[np.ndarray, bool]:
    """Random walks, zigzags and convex-ish rings: crossing and not, near the bounds."""
    kind = draw(st.sampled_from(["walk", "ring", "arc"]))
    n = draw(st.integers(3 if kind == "ring" else 2, 14))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if kind == "walk":
        return np.cumsum(rng.normal(size=(n, 2)), axis=0), n > 2 and draw(st.booleans())
    turns = draw(st.floats(0.2, 2.2)) * 2 * np.pi  # up to more than two full turns
    t = np.sort(rng.uniform(0, turns, n))
    points = np.column_stack([np.cos(t), np.sin(t)]) * rng.uniform(0.5, 2.0, (n, 1)) ** (
        kind == "ring"
    )
    return points, kind == "ring"


@given(st.lists(polylines(), min_size=1, max_size=6))
def test_provably_simple_never_clears_a_crossing(cases: list[tuple[np.ndarray, bool]]) -> None:
    """The turning pre-filter only ever clears polylines GEOS finds simple."""
    batch = Batch.from_polylines([p for p, _ in cases], [c for _, c in cases])
    proven = provably_simple(batch)
    geoms = [shapely.linearrings(p) if c else shapely.linestrings(p) for p, c in cases]
    simple = np.array([shapely.is_simple(g) for g in geoms])
    assert not (proven & ~simple).any()


def test_provably_simple_clears_arcs_and_convex_rings() -> None:
    t = np.linspace(0, 3, 40)
    arc = np.column_stack([np.cos(t), np.sin(t)])  # under a half turn of edge directions
    ring = np.column_stack([np.cos(2 * t), np.sin(2 * t)])[:-1]  # about one turn, convex
    batch = Batch.from_polylines([arc, ring, figure_eight()], [False, True, True])
    assert provably_simple(batch).tolist() == [True, True, False]


def star_ring(n: int, rng: np.random.Generator, turns: int = 1) -> np.ndarray:
    """A wavy, non-convex ring star-shaped around the origin, unevenly sampled."""
    t = np.sort(rng.uniform(0, 2 * np.pi * turns, n))
    r = 1 + 0.2 * np.sin(3 * t) + 0.1 * np.cos(5 * t) + 0.3 * (t > 2 * np.pi)
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def test_star_shaped_rings_and_chord_monotone_strokes_need_no_geos() -> None:
    """The one-pass sign tests clear what refining usually makes (the bench's curves),
    so GEOS is not asked; GEOS agrees that they are simple."""
    rng = np.random.default_rng(3)
    blob = star_ring(5000, rng)
    t = np.linspace(0, 1, 200)
    stroke = np.column_stack([10 * t, np.sin(3 * t)]) + rng.normal(0, 0.002, (200, 2))
    cw = blob[::-1]
    k = np.arange(30)[:, None]  # along (1, 1), zigzagging across it: monotone in neither
    zigzag = k * [1.0, 1.0] + (-1.0) ** k * 0.6 * np.array([-1.0, 1.0])
    batch = Batch.from_polylines([blob, stroke, cw, zigzag], [True, False, True, False])
    assert _star_or_monotone(batch).tolist() == [True, True, True, True]
    assert (np.diff(zigzag, axis=0) < 0).any(axis=0).all()
    for geom in (
        shapely.linearrings(blob),
        shapely.linestrings(stroke),
        shapely.linestrings(zigzag),
    ):
        assert shapely.is_simple(geom)
    twice = star_ring(5000, rng, turns=2)  # every edge turns left around c, twice round
    hook = np.vstack([np.column_stack([np.linspace(0, 10, 50), np.zeros(50)]),
                      [[10.5, 0.5], [10.4, 0.9]]])  # fmt: skip
    batch = Batch.from_polylines([twice, hook], [True, False])
    assert _star_or_monotone(batch).tolist() == [False, False]
    # The hook's edge directions lie within a half turn: the turning test clears it.
    assert provably_simple(batch).tolist() == [False, True]
    assert not shapely.is_simple(shapely.linearrings(twice))


@given(st.lists(polylines(), min_size=1, max_size=6))
def test_star_or_monotone_never_clears_a_crossing(cases: list[tuple[np.ndarray, bool]]) -> None:
    batch = Batch.from_polylines([p for p, _ in cases], [c for _, c in cases])
    proven = _star_or_monotone(batch)
    geoms = [shapely.linearrings(p) if c else shapely.linestrings(p) for p, c in cases]
    simple = np.array([shapely.is_simple(g) for g in geoms])
    assert not (proven & ~simple).any()


@st.composite
def grid_polylines(draw: st.DrawFn) -> tuple[np.ndarray, bool]:
    """Polylines on a 3 x 3 grid: vertices revisited, repeated, ends meeting."""
    closed = draw(st.booleans())
    n = draw(st.integers(3 if closed else 2, 9))
    cells = draw(st.lists(st.integers(0, 8), min_size=n, max_size=n))
    return np.array([(c % 3, c // 3) for c in cells], dtype=np.float64), closed


@given(st.lists(grid_polylines(), min_size=1, max_size=6))
def test_a_revisited_vertex_is_a_crossing_for_geos_too(
    cases: list[tuple[np.ndarray, bool]],
) -> None:
    """What :func:`revisits` reports without GEOS, GEOS finds not simple."""
    batch = Batch.from_polylines([p for p, _ in cases], [c for _, c in cases])
    again = revisits(batch)
    geoms = [shapely.linearrings(p) if c else shapely.linestrings(p) for p, c in cases]
    simple = np.array([shapely.is_simple(g) for g in geoms])
    assert not (again & simple).any()


def test_a_shape_traced_over_and_over_is_not_handed_to_geos(monkeypatch) -> None:
    """A triangle traced 20,000 times (under every input limit): GEOS's noding met each
    pair of its overlapping segments (300,000 points: 27 s). It revisits its vertices,
    which says it crosses itself before GEOS is asked."""
    asked: list[int] = []
    real = shapely.is_simple

    def counted(geoms: object, **kwargs: object) -> object:
        asked.append(int(np.size(geoms)))
        return real(geoms, **kwargs)

    monkeypatch.setattr(shapely, "is_simple", counted)
    triangle = np.tile([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], (20_000, 1))
    batch = Batch.from_polylines([triangle, figure_eight()[:, :2]], [False, True])
    assert self_intersecting(batch).tolist() == [True, True]
    assert asked == [1]  # the figure eight alone
