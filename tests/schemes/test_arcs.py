"""Arcs and lines fitted within a tolerance (circlesub.schemes.arcs, ``--path-style arcs``)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from circlesub.schemes import Batch, refine
from circlesub.schemes.arcs import (
    MAX_BULGE,
    Arcs,
    arc_distance,
    arcs_deviation,
    fit_arcs,
    fit_arcs_each,
)
from tests.helpers.profiles import examples

EPS = np.finfo(float).eps
#: Rounding of a fit on points of size ~1 (scaled to [-1, 1] by a power of two):
#: tangents of circles through three points are exact but for rounding, amplified by
#: at most 1 / (the smallest gap's angle) (a chord's direction from two close points):
#: gaps here are at least 0.05 rad, so 1e4 EPS of the size covers it with room.
ROUNDING = 1e4 * EPS


def circle_points(t: np.ndarray, r: float = 3.0, centre=(1.0, -2.0)) -> np.ndarray:
    return np.column_stack([np.cos(t), np.sin(t)]) * r + centre


def joins(arcs: Arcs) -> np.ndarray:
    """Sine of the turn between each piece's end tangent and the next one's start."""
    start, end = arcs.tangents()
    if arcs.closed:
        a, b = end, np.roll(start, -1, axis=0)
    else:
        a, b = end[:-1], start[1:]
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def on_circle(arcs: Arcs, r: float, centre, atol: float) -> None:
    assert np.allclose(np.hypot(*(arcs.vertices - centre).T), r, rtol=0, atol=atol)
    assert np.allclose(arcs.radii(), r, rtol=0, atol=atol)


gaps = st.lists(st.floats(0.05, 1.5), min_size=5, max_size=40)


@settings(max_examples=examples(1))
@given(gaps, st.floats(0, 6.28))
def test_points_of_a_circle_at_any_spacing_are_two_arcs_of_it(steps, phase) -> None:
    gap = np.array(steps) / sum(steps) * 2 * np.pi  # once round, the last gap back home
    assume(gap.min() >= 0.05 and gap.max() <= 1.5)
    t = phase + np.concatenate([[0.0], np.cumsum(gap[:-1])])
    arcs = fit_arcs(circle_points(t), 1e-3, closed=True)
    assert len(arcs.bulges) == 2 and arcs.arc_count == 2
    on_circle(arcs, 3.0, (1.0, -2.0), 4 * ROUNDING * 3)
    assert np.abs(joins(arcs)).max() <= ROUNDING


@pytest.mark.parametrize("depth", [1, 2, 4])
def test_a_circle_refined_with_circle_four_point_is_two_arcs(depth: int) -> None:
    t = np.array([0.1, 1.2, 2.0, 3.9, 5.1])  # uneven, as fixtures/arcs-circle
    fine = refine(Batch.from_polylines([circle_points(t, 40, (50, 50))], [True]),
                  "circle-four-point", depth).points  # fmt: skip
    arcs = fit_arcs(fine, 1e-3, closed=True)
    assert arcs.arc_count == 2 and arcs.line_count == 0
    # The refined points are on the circle to ~1e-15 of its size (the scheme is exact).
    on_circle(arcs, 40.0, (50, 50), 90 * ROUNDING * 40)


@settings(max_examples=examples(1))
@given(st.lists(st.floats(0.02, 0.5), min_size=2, max_size=40), st.floats(0, 6.28),
       st.booleans())  # fmt: skip
def test_the_points_of_an_arc_are_one_arc(steps, phase, clockwise) -> None:
    t = phase + np.cumsum([0.0, *steps])
    if t[-1] - t[0] > 1.4 * np.pi:  # at most 252 degrees: one arc of at most 270
        return
    pts = circle_points(-t if clockwise else t)
    arcs = fit_arcs(pts, 1e-3)
    assert len(arcs.bulges) == 1
    assert (arcs.bulges[0] < 0) == clockwise
    assert np.array_equal(arcs.vertices[[0, -1]], pts[[0, -1]])
    on_circle(arcs, 3.0, (1.0, -2.0), 4 * ROUNDING * 3)


def rounded_rectangle(w: float, h: float, r: float, step: float, roll: int) -> np.ndarray:
    """Points along a rounded rectangle: each quarter circle and each edge sampled."""
    out = []
    centres = [(w - r, h - r), (r, h - r), (r, r), (w - r, r)]
    for k, (cx, cy) in enumerate(centres):
        n = max(int(np.ceil(r * np.pi / 2 / step)), 2)
        t = k * np.pi / 2 + np.linspace(0, np.pi / 2, n + 1)
        corner = np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)])
        nxt = centres[(k + 1) % 4]
        t1 = (k + 1) * np.pi / 2
        start_next = np.array([nxt[0] + r * np.cos(t1), nxt[1] + r * np.sin(t1)])
        edge = np.linspace(
            0, 1, max(int(np.ceil(np.hypot(*(start_next - corner[-1])) / step)), 1) + 1
        )
        out += [corner, corner[-1] + edge[1:-1, None] * (start_next - corner[-1])]
    return np.roll(np.vstack(out), roll, axis=0)


@pytest.mark.parametrize("step", [0.5, 1.3, 3.0])
@pytest.mark.parametrize("roll", [0, 3, 11])
@pytest.mark.parametrize("clockwise", [False, True])
def test_a_rounded_rectangle_is_four_lines_and_four_arcs(step, roll, clockwise) -> None:
    pts = rounded_rectangle(60, 40, 8, step, roll)
    if clockwise:
        pts = pts[::-1]
    arcs = fit_arcs(pts, 1e-3, closed=True)
    assert (arcs.line_count, arcs.arc_count) == (4, 4)
    assert np.allclose(arcs.radii()[arcs.bulges != 0], 8, rtol=0, atol=1e3 * ROUNDING * 60)
    assert np.abs(joins(arcs)).max() <= 1e3 * ROUNDING
    assert arcs_deviation(arcs, pts) <= 1e-3


def wavy(n: int, seed: int) -> np.ndarray:
    """A smooth wavy open curve, unevenly sampled."""
    rng = np.random.default_rng(seed)
    s = np.sort(rng.uniform(0, 10, n))
    a, f = rng.uniform(0.2, 2, 3), rng.uniform(0.2, 1.5, 3)
    y = (a[:, None] * np.sin(f[:, None] * s + rng.uniform(0, 6, 3)[:, None])).sum(axis=0)
    return np.column_stack([s, y])


@settings(max_examples=examples(2 / 3))
@given(st.integers(3, 300), st.integers(0, 10**6), st.floats(1e-4, 0.5), st.booleans())
def test_every_point_within_the_tolerance_and_g1_joins(n, seed, tol, closed) -> None:
    pts = wavy(n, seed)
    if closed:  # a closed blob: the curve wrapped round a circle
        t = pts[:, 0] / 10 * 2 * np.pi * 0.97
        pts = np.column_stack([np.cos(t), np.sin(t)]) * (5 + pts[:, 1:2] / 3)
    arcs = fit_arcs(pts, tol, closed)
    # Each point's distance from its piece is checked against tol in the fit; measured
    # again here, exactly, in the input's own coordinates (scaled back: rounding).
    assert arcs_deviation(arcs, pts) <= tol * (1 + 1e-9) + ROUNDING * 10
    assert np.abs(arcs.bulges).max() <= MAX_BULGE * (1 + 1e-12)
    turn = np.abs(joins(arcs))
    if not closed and len(turn):
        # The last piece of an open curve may be a line to its end point, turned from the
        # tangent by at most SINGLE_SLACK; a span nothing fits (two points far off every
        # arc through them) is a line too: only where the points are that sparse.
        turn = turn[:-1]
    assert (turn <= 1e3 * ROUNDING).mean() > 0.97 if len(turn) else True


def test_arc_distance_inside_outside_and_flat() -> None:
    a, b = np.array([1.0, 0.0]), np.array([-1.0, 0.0])
    upper = np.array(1.0)  # a half turn counter-clockwise: the upper unit semicircle
    pts = np.array([[0, 2.0], [0, 0.5], [0, -1.0], [2, 0], [3, -1]])
    want = [1.0, 0.5, np.sqrt(2.0), 1.0, np.hypot(2, 1)]
    assert np.allclose(arc_distance(pts, a, b, upper), want, rtol=0, atol=4 * EPS)
    flat = arc_distance(np.array([[0.3, 0.7], [3.0, 0.0]]), a, b, np.array(0.0))
    assert np.allclose(flat, [0.7, 2.0], rtol=0, atol=4 * EPS)


def test_refused_input() -> None:
    from circlesub.schemes import SchemeError

    with pytest.raises(SchemeError):
        fit_arcs(np.zeros((4, 3)), 0.1)
    with pytest.raises(SchemeError):
        fit_arcs(np.zeros((4, 2)), 0.0)


@pytest.mark.parametrize("spacing", [0.01, 0.3, 5.0])
def test_samples_within_a_spacing_lie_on_the_arcs_with_their_step_bound(spacing) -> None:
    """A line, a shallow arc, a semicircle and a 270-degree arc (clockwise): every sample
    on its piece, each piece's end exactly, and no two neighbours farther apart along
    the curve than the step returned (their chord is a lower bound of that)."""
    v = np.array([[0.0, 0.0], [3.0, 0.0], [5.0, 1.0], [7.0, 1.0], [9.0, 1.0]])
    arcs = Arcs(v, np.array([0.0, 0.05, 1.0, -MAX_BULGE]), closed=False)
    pts, step = arcs.sample_within(spacing)
    assert pts[0].tolist() == v[0].tolist()
    for end in v[1:]:
        assert any(p == end.tolist() for p in pts.tolist())
    piece = np.minimum.reduce(
        [arc_distance(pts, v[k], v[k + 1], arcs.bulges[k]) for k in range(4)]
    )
    rounding = 1e3 * EPS * 10  # a few hundred operations on coordinates of size ~10
    assert piece.max() <= rounding  # on a piece
    gap = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert gap.max() <= step + rounding
    assert step <= spacing  # (no piece here needs the cap of 4,096 steps)


@pytest.mark.parametrize("corner_angle", [None, 40.0])
def test_curves_fitted_side_by_side_are_each_as_if_alone(corner_angle) -> None:
    """fit_arcs_each runs the greedy fits of all its curves in lockstep, their questions
    answered in shared arrays: each curve's arcs are the bits fit_arcs gives it alone,
    whatever its neighbours (rings, open wavy curves, polygons, a lone segment, a point;
    loose and tight tolerances; a curve of some thousand points beside tiny ones)."""
    rng = np.random.default_rng(5)
    curves, tols, closed = [], [], []
    for k in range(24):
        pts = wavy(int(rng.integers(3, 60)), k)
        if k % 3 == 0:
            t = pts[:, 0] / 10 * 2 * np.pi * 0.97
            pts = np.column_stack([np.cos(t), np.sin(t)]) * (5 + pts[:, 1:2] / 3)
        elif k % 3 == 1:
            pts = np.repeat(pts[::4], 3, axis=0) + rng.normal(0, 0.05, (3 * len(pts[::4]), 2))
        curves.append(pts * 10.0 ** rng.integers(-3, 4))
        tols.append(float(10.0 ** rng.uniform(-4, -0.5)) * float(np.ptp(curves[-1])))
        closed.append(k % 2 == 0)
    curves += [wavy(2000, 99), np.array([[0.0, 0.0], [1.0, 2.0]]), np.array([[3.0, 3.0]])]
    tols += [0.01, 0.1, 0.1]
    closed += [False, True, False]
    together = fit_arcs_each(curves, tols, closed, corner_angle=corner_angle)
    for pts, tol, c, got in zip(curves, tols, closed, together, strict=True):
        alone = fit_arcs(pts, tol, c, corner_angle=corner_angle)
        assert got.closed == alone.closed
        assert got.vertices.tobytes() == alone.vertices.tobytes()
        assert got.bulges.tobytes() == alone.bulges.tobytes()
