"""Real pen strokes (fixtures/strokes-real/, libmypaint's recorded painting): the loader,
the converter that made them, circlesub's reader, and smooth's promise on them."""

from __future__ import annotations

import numpy as np
import pytest

from circlesub.io.readers import Limits, read_document
from circlesub.schemes import smooth_strokes
from tests.helpers.profiles import sweep
from tests.helpers.strokes import REAL, real_strokes
from tests.schemes.test_fit import check_promise, joins
from tests.tools import mypaint_strokes


def test_real_strokes_load_as_recorded() -> None:
    strokes = real_strokes()
    # The recording's 2,253 pen-down samples in 30 runs (see the fixture's README).
    assert [s.name for s in strokes] == [f"s{k:02d}" for k in range(1, 31)]
    assert sum(len(s.points) for s in strokes) == 2253
    for s in strokes:
        assert s.points.ndim == 2 and s.points.shape[1] == 2 and len(s.points) >= 4, s.name
        assert np.isfinite(s.points).all(), s.name
    # Raw, not cleaned: the pen rested during two strokes, and its repeats are kept.
    repeats = {s.name: int((np.diff(s.points, axis=0) == 0).all(axis=1).sum()) for s in strokes}
    assert {k: v for k, v in repeats.items() if v} == {"s05": 7, "s09": 3}
    long = real_strokes(min_points=100)
    assert [len(s.points) for s in long] == [350, 122, 207, 454, 104, 180, 173, 106]
    licence = (REAL.parent / "LICENSE").read_text()
    assert "Source file:" in licence and mypaint_strokes.SHA256 in licence


def test_fixture_is_what_the_converter_writes() -> None:
    """The file is the converter's output for these points (no hand edits), and the
    converter cuts strokes where the pen lifts (pressure 0)."""
    points = [[(float(x), float(y)) for x, y in s.points] for s in real_strokes()]
    assert mypaint_strokes.render(points) == REAL.read_text()
    events = b"0 1 2 0\n0.008 1.5 2.5 0.3\n0.016 2 3 0.4\n0.024 9 9 0\n0.032 4 5 0.1\n"
    assert mypaint_strokes.strokes(events) == [[(1.5, 2.5), (2.0, 3.0)], [(4.0, 5.0)]]


def test_circlesub_reads_the_same_points() -> None:
    doc = read_document(str(REAL), REAL.read_bytes(), None, limits=Limits()).document
    strokes = real_strokes()
    assert [p.id for p in doc.polylines] == [s.name for s in strokes]
    for line, s in zip(doc.polylines, strokes, strict=True):
        assert np.array_equal(line.points, s.points), s.name


def test_smooth_keeps_its_promise_on_real_strokes() -> None:
    """Every recorded sample within T of the written path and the path within T of the
    stroke (measured independently of the module), at T = 1 px, about 8 grid steps of
    the tablet: the scale a person would ask of a screen drawing; G1 but at corners."""
    strokes = real_strokes()
    fitted = smooth_strokes([s.points for s in strokes], 1.0)
    for s, result in zip(strokes, fitted, strict=True):
        check_promise(s.points, False, result, 1.0)
        inc, out = joins(result.path)
        cross = inc[:, 0] * out[:, 1] - inc[:, 1] * out[:, 0]
        size = np.linalg.norm(inc, axis=1) * np.linalg.norm(out, axis=1)
        assert (np.abs(cross) <= 1e-6 * size).all() and ((inc * out).sum(axis=1) >= 0).all()


@pytest.mark.parametrize("tolerance", sweep([1.5, 0.5, 1.2, 3.0, 8.0]))
def test_smooth_keeps_its_promise_on_real_strokes_at_any_tolerance(tolerance: float) -> None:
    # At 1.2-3 px stroke s27 (9 points, nearly straight) was refused: its arc, of radius
    # about 10,000, was charged a quarter circle's cubic error, 2.8e-4 radii = 2.8 px,
    # where its cubic strays 1e-14 px (the error grows as the angle to the sixth).
    strokes = real_strokes()
    fitted = smooth_strokes([s.points for s in strokes], tolerance)
    for s, result in zip(strokes, fitted, strict=True):
        check_promise(s.points, False, result, tolerance)
