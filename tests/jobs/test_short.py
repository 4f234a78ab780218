"""The too-short rule (circlesub.jobs.short): bulk counts agree with counting one by one."""

from __future__ import annotations

import numpy as np

from circlesub.jobs.short import SAME_POINT, Counts, closes_on_start, distinct_points
from circlesub.model import Document, Polyline


def test_bulk_counts_match_one_polyline_at_a_time() -> None:
    rng = np.random.default_rng(14)
    polylines = []
    for k in range(300):
        n = int(rng.integers(1, 7))
        pts = rng.integers(0, 3, size=(n, 2)).astype(float)  # many repeats
        if k % 3 == 0 and n > 2:
            pts[-1] = pts[0] + [SAME_POINT / 10, 0]  # float noise at the close
        polylines.append(Polyline(id=f"p{k}", points=pts))
    counts = Counts.of(Document("x", polylines))
    for k, p in enumerate(polylines):
        assert counts.distinct[k] == distinct_points(p.points, closed=False), k
        assert counts.closes[k] == closes_on_start(p.points), k


def test_a_close_within_float_noise_is_the_start_and_farther_is_not() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float)
    noisy, far = square.copy(), square.copy()
    noisy[-1, 0] = 5.7e-14
    far[-1, 0] = 1e-6
    assert closes_on_start(noisy) and not closes_on_start(far)
    assert distinct_points(noisy, closed=True) == 4
    assert distinct_points(far, closed=True) == 5
