"""Corners kept on request: --corner-angle / corner_angle (circlesub.schemes.corners)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from click.testing import CliRunner

from circlesub.main import cli
from circlesub.schemes.corners import corner_indices
from circlesub.schemes.testing import EPS


def refined_csv(tmp_path: Path, text: str, *args: str) -> np.ndarray:
    source = tmp_path / "in.csv"
    source.write_text(text)
    result = CliRunner().invoke(cli, ["refine", str(source), "-o", "-", "--format", "csv", *args])
    assert result.exit_code == 0, result.stderr
    rows = [r.split(",") for r in result.stdout.splitlines()[1:]]
    return np.array([[float(r[2]), float(r[3])] for r in rows])


SQUARE = "x,y\n0,0\n10,0\n10,10\n0,10\n"


def test_corner_indices_measure_the_turn() -> None:
    square = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], dtype=float)
    assert corner_indices(square, True, 45).tolist() == [0, 1, 2, 3]
    assert corner_indices(square, False, 45).tolist() == [1, 2]
    assert corner_indices(square, True, 90).tolist() == []  # exactly 90 is not more
    gentle = np.array([[0, 0], [1, 0.1], [2, 0]], dtype=float)
    assert corner_indices(gentle, False, 30).tolist() == []


def test_a_square_stays_a_square_with_refined_sides(tmp_path: Path) -> None:
    pts = refined_csv(tmp_path, SQUARE, "--closed", "--depth", "3", "--corner-angle", "45")
    assert len(pts) == 4 * 8
    # Exact: a straight side has no curvature (its cross products are 0), so its new
    # points keep the side's coordinate, 0 or 10, bit for bit, and 6 decimals keep it.
    on_side = (pts == 0) | (pts == 10)
    assert on_side.any(axis=1).all()  # every point on the square's outline
    corners = {tuple(p) for p in pts.tolist()} & {(0, 0), (10, 0), (10, 10), (0, 10)}
    assert len(corners) == 4
    # Without corners the circle-preserving scheme rounds it: points leave the outline
    # (by 2.07, where the written decimals are good to 5e-7).
    round_ = refined_csv(tmp_path, SQUARE, "--closed", "--depth", "3")
    off = np.min(np.abs(np.stack([round_, round_ - 10])), axis=(0, 2))
    assert off.max() > 1.0


def test_only_the_sharp_vertex_is_kept(tmp_path: Path) -> None:
    # A gentle arc of an open polyline with one sharp turn in the middle.
    t = np.linspace(0, np.pi / 2, 5)
    arc = np.column_stack([np.cos(t), np.sin(t)]) * 10
    spike = np.vstack([arc, arc[-1] + [5, -1], arc[-1] + [10, 0]])
    text = "x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in spike.tolist())
    pts = refined_csv(tmp_path, text, "--depth", "2", "--corner-angle", "60")
    corner = arc[-1].tolist()
    # Written to 6 decimals: within half a unit of the last (and half an ulp of 10).
    near = np.abs(pts - corner).max(axis=1) <= 0.5e-6 + 10 * EPS
    k = int(np.flatnonzero(near)[0])
    before, after = pts[k] - pts[k - 1], pts[k + 1] - pts[k]
    turn = np.degrees(np.arccos(before @ after / np.linalg.norm(before) / np.linalg.norm(after)))
    assert turn > 60  # still a corner after refining


def test_corner_angle_in_the_config_file(tmp_path: Path) -> None:
    (tmp_path / "c.yaml").write_text("corner_angle: 45\nclosed: true\ndepth: 2\n")
    by_file = refined_csv(tmp_path, SQUARE, "-c", str(tmp_path / "c.yaml"))
    by_flag = refined_csv(tmp_path, SQUARE, "--closed", "--depth", "2", "--corner-angle", "45")
    assert np.array_equal(by_file, by_flag)


def test_a_polygon_keeps_its_corners_in_an_svg(tmp_path: Path) -> None:
    source = tmp_path / "in.svg"
    source.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg"><polygon points="0,0 10,0 10,10 0,10"/></svg>'
    )
    result = CliRunner().invoke(
        cli, ["refine", str(source), "-o", "-", "--depth", "1", "--corner-angle", "45"]
    )
    assert result.exit_code == 0, result.stderr
    # Its sides are long edges of the drawing too: each is written as drawn, its ends.
    assert '<polygon points="0,0 10,0 10,10 0,10"/>' in result.stdout


def test_a_closed_polyline_whose_last_piece_is_a_bare_line_joins_again() -> None:
    # A triangle cut at its corners, each side left as its two corners (depth 0, or
    # depth auto on a line): the last piece keeps no row of its own once joined.
    from circlesub.schemes.corners import Join, join_pieces

    tri = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])
    pieces = [tri[[0, 1]], tri[[1, 2]], tri[[2, 0]]]
    points = np.concatenate(pieces)
    offsets = np.array([0, 2, 4, 6])
    joined, closed, marks = join_pieces(
        points, offsets, np.ones(6, dtype=bool), [Join(0, 3, True, True)]
    )
    assert joined[0].tolist() == tri.tolist() and closed == [True]
    assert marks.tolist() == [True, True, True]
