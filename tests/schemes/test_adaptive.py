"""depth auto (schemes.adaptive): the promise, per scheme, open and closed."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from circlesub.schemes import Batch, SchemeError, refine, scheme_class, scheme_names
from circlesub.schemes.adaptive import ROUNDING_MOVE, refine_to_tolerance, step_deviation
from circlesub.schemes.testing import EPS

TOL = 0.01


def _inputs() -> Batch:
    rng = np.random.default_rng(5)
    angle = np.sort(rng.uniform(0, 2 * np.pi, 11))
    blob = np.c_[np.cos(angle), np.sin(angle)] * (30 + rng.uniform(-3, 3, 11))[:, None]
    s = np.linspace(0, 3, 8)
    wave = np.c_[s * 20, np.sin(s * 2) * 15] + 100
    return Batch.from_polylines([blob, wave, wave[:3]], [True, False, False])


def _geometry(points: np.ndarray, closed: bool) -> shapely.Geometry:
    return shapely.linearrings(points) if closed else shapely.linestrings(points)


@pytest.mark.parametrize("name", scheme_names())
def test_depth_auto_keeps_its_promise(name: str) -> None:
    batch = _inputs()
    result = refine_to_tolerance(batch, name, TOL)
    assert result.met.all()
    assert (result.deviation <= TOL).all()
    interpolating = scheme_class(name).interpolating
    for k in range(batch.count):
        one = batch.select([k])
        depth = int(result.depths[k])
        now = refine(one, name, depth)
        after = refine(one, name, depth + 1)
        # Exactly what a fixed depth gives.
        np.testing.assert_array_equal(result.batch.polyline(k), now.points)
        closed = bool(batch.closed[k])
        current = _geometry(now.points, closed)
        # GEOS measures the distances its own way: a point-to-segment distance is a few
        # operations on the coordinates, off by at most 8 EPS of their size, and so is
        # the scheme's own measure, which met TOL: 16 EPS of the size between them.
        slack = 16 * EPS * np.abs(after.points).max()
        # The next step moves no point farther than TOL from the current polyline ...
        moved = shapely.distance(shapely.points(after.points), current)
        assert moved.max() <= TOL + slack
        # ... and, both ways, the polylines stay within TOL (independent check: GEOS).
        hausdorff = shapely.hausdorff_distance(current, _geometry(after.points, closed))
        assert hausdorff <= TOL + slack
        if depth > 0:  # and it did not stop a level too late
            before = refine(one, name, depth - 1)
            assert step_deviation(before, now, interpolating)[0] > TOL
    assert result.batch.sizes.sum() == sum(
        refine(batch.select([k]), name, int(d)).sizes[0] for k, d in enumerate(result.depths)
    )


def test_depths_differ_per_polyline_and_order_is_kept() -> None:
    batch = _inputs()
    result = refine_to_tolerance(batch, "circle-four-point", [TOL, 1.0, TOL])
    assert result.depths[1] < result.depths[0]
    np.testing.assert_array_equal(result.batch.closed, batch.closed)


def test_max_points_stops_and_says_so() -> None:
    batch = _inputs()
    result = refine_to_tolerance(batch, "four-point", 1e-9, max_points=2000)
    assert result.batch.sizes.sum() <= 2000
    assert not result.met.all()
    assert np.isfinite(result.deviation[~result.met]).all()
    nothing = refine_to_tolerance(batch, "four-point", 1e-9, max_points=10)
    assert (nothing.depths == 0).all() and np.isinf(nothing.deviation).all()


def test_3d_and_bad_tolerance() -> None:
    t = np.linspace(0, np.pi, 6)
    arc = np.c_[np.cos(t), np.sin(t), np.sin(t)] * 10
    result = refine_to_tolerance(Batch.from_polylines([arc]), "circle-four-point", 0.01)
    assert result.met[0] and result.depths[0] > 0
    with pytest.raises(SchemeError, match="tolerance must be"):
        refine_to_tolerance(Batch.from_polylines([arc]), "four-point", 0.0)


def test_a_tolerance_below_rounding_stops_where_steps_move_nothing() -> None:
    """``--tolerance 1e-300`` used to refine until max_points (depth 22, out of memory):
    a polyline whose steps move it by rounding only stops there, not met, flagged."""
    bent = np.array([[0.0, 0.0], [1.0, 3e-15], [2.0, 0.0], [3.0, 1e-15]]) * 1e6
    line = Batch.from_polylines([bent, bent[:, ::-1] * 3.0])
    auto = refine_to_tolerance(
        line, "circle-four-point", 1e-300, "natural", "natural", max_points=10_000
    )
    assert not auto.met.any() and auto.rounding.all()
    assert (auto.depths <= 2).all()
    # Exact logic: a move of at most ROUNDING_MOVE in [-1, 1] units, scaled back by each
    # polyline's power of two: 2^22 for 3e6, 2^24 for 9e6 (the old 3 x 2^22 was below
    # the second's bound, and held only because its move was 2^16 ROUNDING_MOVE).
    peaks = [np.abs(p).max() for p in (bent, bent[:, ::-1] * 3.0)]
    assert (auto.deviation <= ROUNDING_MOVE * np.ldexp(1.0, np.frexp(peaks)[1])).all()
    for k, depth in enumerate(auto.depths.tolist()):
        fine = refine(line.select([k]), "circle-four-point", depth, "natural", "natural")
        np.testing.assert_array_equal(auto.batch.polyline(k), fine.points)
    real = refine_to_tolerance(line, "circle-four-point", 1e-3, "natural", "natural")
    assert real.met.all() and not real.rounding.any()
