"""``smooth_strokes``: the fits of many strokes in lockstep give, bit for bit, what
``smooth_stroke`` gives one stroke at a time; and one refinement batch of many
requests answers each as ``refine`` of it alone would."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from circlesub.main import cli
from circlesub.schemes import SchemeError, smooth_strokes
from circlesub.schemes.ends import EndCondition, EndKind
from circlesub.schemes.fit import _answer, _Request, smooth_stroke
from circlesub.schemes.registry import get_scheme
from tests.helpers.runs import one_error_line
from tests.helpers.strokes import circle, issue_strokes, sample

ARROW = np.array([[613.5, 535.4957], [611.5004, 535.4957], [611.5004, 533.5263],
                  [606.5, 537.3763], [611.5004, 541.4951], [611.5004, 539.5022],
                  [613.5, 539.5022]])  # fmt: skip
BACK_AND_FORTH = np.c_[[0.0031, 0.3854, -0.7614, 0.7677, -0.3791, 0.0031], np.zeros(6)]


def fields(result) -> list[np.ndarray]:
    stroke, segs, worst = result
    return [stroke.points, stroke.knots, stroke.straight, stroke.corner, stroke.tangent_in,
            stroke.tangent_out, np.float64(stroke.deviation), np.int64(stroke.controls),
            segs.start, segs.controls, segs.straight, segs.corner, np.float64(worst)]  # fmt: skip


def mixed_strokes() -> list[tuple[np.ndarray, bool, float]]:
    """Curves, corners, lines, a ring, pieces that end where they start, a dot, 2 points."""
    out = [(s.points, s.closed, 1.0) for s in issue_strokes(seed=0)]
    out += [(s.points, s.closed, 1.0) for s in issue_strokes(uneven=True, seed=30)[:3]]
    t = np.linspace(0, 3 * 2 * np.pi, 150)
    spiral = np.c_[(5 + 3 * t) * np.cos(t), (5 + 3 * t) * np.sin(t)]
    out.append((spiral + np.random.default_rng(3).normal(0, 0.2, spiral.shape), False, 1.0))
    out += [(ARROW, True, 0.5), (BACK_AND_FORTH, False, 0.5)]
    out.append((np.array([[0.0, 0], [16, 0], [16, 16], [0, 16]]), True, 0.5))
    out += [(np.array([[1.0, 2.0]] * 3), False, 1.0), (np.array([[0.0, 0], [3, 4]]), False, 1.0)]
    return out


def test_strokes_in_lockstep_are_bit_identical_to_one_at_a_time() -> None:
    cases = mixed_strokes()
    together = smooth_strokes([p for p, _, _ in cases], [t for _, _, t in cases],
                              closed=[c for _, c, _ in cases])  # fmt: skip
    assert len(together) == len(cases)
    for (points, closed, tol), got in zip(cases, together, strict=True):
        alone = smooth_stroke(points, tol, closed=closed)
        for a, b in zip(fields(alone), fields(got), strict=True):
            assert np.array_equal(a, b)


def test_one_setting_for_all_or_one_per_stroke() -> None:
    strokes = [sample(circle(), True, 80, 0.3, k) for k in range(3)]
    a = smooth_strokes(strokes, 1.0, closed=True, scheme="circle-four-point")
    b = smooth_strokes(strokes, [1.0] * 3, closed=[True] * 3, scheme=["circle-four-point"] * 3)
    for x, y in zip(a, b, strict=True):
        assert all(np.array_equal(u, v) for u, v in zip(fields(x), fields(y), strict=True))
    with pytest.raises(SchemeError, match="as many tolerances"):
        smooth_strokes(strokes, [1.0, 1.0])
    assert smooth_strokes([], 1.0) == []


def test_the_first_failing_stroke_is_named() -> None:
    good = sample(circle(), True, 60, 0.3, 1)
    bad = good.copy()
    bad[3, 0] = np.nan
    with pytest.raises(SchemeError, match="finite") as caught:
        smooth_strokes([good, bad, bad], 1.0, closed=True)
    assert caught.value.polyline == 1


def test_the_command_names_the_failing_polyline(tmp_path) -> None:
    # Polyline b's own scheme is refused; a, fitted in the same call, is not named.
    pts = sample(circle(), True, 40, 0.3, 2)
    rows = "".join(f"{k},{x:.4f},{y:.4f}\n" for k in "ab" for x, y in pts)
    (tmp_path / "in.csv").write_text("polyline,x,y\n" + rows)
    (tmp_path / "c.yaml").write_text("polylines:\n  b: {scheme: chaikin}\n")
    result = CliRunner().invoke(cli, ["smooth", str(tmp_path / "in.csv"), "--tolerance", "1",
                                      "-c", str(tmp_path / "c.yaml")])  # fmt: skip
    line = one_error_line(result)
    assert "polyline 'b'" in line and "interpolating scheme" in line


def requests() -> list[_Request]:
    """Open and closed polygons, fixed directions and constant curvature, one that
    the gate would merge (a repeated point) and one too short once merged."""
    sch = get_scheme("circle-four-point")
    cc = EndCondition(EndKind.CONSTANT_CURVATURE)
    fixed = EndCondition(EndKind.FIXED_DIRECTION, (0.6, 0.8))
    rng = np.random.default_rng(7)
    walk = np.cumsum(rng.normal(size=(5, 9, 2)) + np.array([1.0, 0.2]), axis=1)
    t = np.linspace(0, 2 * np.pi, 7, endpoint=False)
    ring = 1e3 * np.c_[np.cos(t), np.sin(t)][None] + rng.normal(0, 1, (3, 7, 2))
    repeated = walk[:2].copy()
    repeated[1, 4] = repeated[1, 3]
    short = np.array([[[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]]])
    return [
        _Request(walk, False, sch, 5, (cc, cc)),
        _Request(walk[:3, :2], False, sch, 5, (fixed, cc)),
        _Request(ring, True, get_scheme("circle-four-point"), 5, (cc, cc)),
        _Request(repeated, False, sch, 5, (fixed, fixed)),
        _Request(walk[:1, :4] * 1e-7, False, sch, 3, (cc, fixed)),
        _Request(short, True, sch, 5, (cc, cc)),
        _Request(walk[:1], False, sch, 5, (fixed, cc), strict=True),
        _Request(walk[:1, :2], False, sch, 5, (cc, cc)),  # a chord
    ]


def test_one_batch_answers_each_request_as_refine_alone() -> None:
    reqs = requests()
    together = _answer(reqs)
    for r, got in zip(reqs, together, strict=True):
        alone = r.alone()
        assert got.shape == alone.shape
        assert np.array_equal(got, alone, equal_nan=True)
    assert np.isnan(together[3]).all() and np.isnan(together[5]).all()
    assert np.isfinite(together[0]).all() and np.isfinite(together[2]).all()
