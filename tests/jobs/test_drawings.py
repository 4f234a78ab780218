"""``corner_angle: auto`` (the default): an SVG drawing keeps its sharp corners and its
long straight edges; CSV and JSON polylines stay control polygons; ``off`` is no corners."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from circlesub.main import cli

ROOT = Path(__file__).resolve().parents[2]
SVG = '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 60">{}</svg>'


def refined(tmp_path: Path, name: str, text: str, *args: str) -> dict[str, np.ndarray]:
    """The refined points of every polyline of ``text`` (an input named ``name``)."""
    source = tmp_path / name
    source.write_text(text)
    out = tmp_path / "out.csv"
    result = CliRunner().invoke(cli, ["refine", str(source), "-o", str(out), *args])
    assert result.exit_code == 0, result.output
    rows: dict[str, list[tuple[float, float]]] = {}
    for row in csv.DictReader(io.StringIO(out.read_text())):
        rows.setdefault(row["polyline"], []).append((float(row["x"]), float(row["y"])))
    return {k: np.array(v) for k, v in rows.items()}


def distance_to_polygon(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Each point's distance to the closed polygon through ``corners``."""
    a, b = corners, np.roll(corners, -1, axis=0)
    ab = b - a
    t = ((points[:, None] - a) * ab).sum(-1) / (ab * ab).sum(-1)
    foot = a + np.clip(t, 0, 1)[..., None] * ab
    return np.sqrt(((points[:, None] - foot) ** 2).sum(-1)).min(axis=1)


#: Points written with 6 decimals: a point on an edge reads within 1e-6 of it (half a
#: unit of the last place in each coordinate, and a little more for the refined ones).
ON_EDGE = 2e-6


def test_a_thin_rectangle_stays_a_rectangle(tmp_path: Path) -> None:
    rect = '<rect id="r" x="10" y="10" width="80" height="10"/>'
    points = refined(tmp_path, "r.svg", SVG.format(rect))["r"]
    corners = np.array([[10, 10], [90, 10], [90, 20], [10, 20]], dtype=float)
    assert distance_to_polygon(points, corners).max() <= ON_EDGE
    off = refined(tmp_path, "r.svg", SVG.format(rect), "--corner-angle", "off")["r"]
    assert off[:, 0].min() < 10 - 0.3  # today's behaviour: the circle through the corners


def test_a_band_meeting_its_border_at_27_degrees_keeps_its_straight_edges(
    tmp_path: Path,
) -> None:
    # flag-icons' Solomon Islands: the band turns 26.6 degrees from the border, under the
    # 30 of auto; its long edges are lines of the drawing, refined with their short
    # neighbours they bowed into a disc.
    band = "M1024 0h-54.9L0 485.4V512h54.9L1024 27.6z"
    svg = SVG.replace("100 60", "1024 512").format(f'<path id="b" d="{band}"/>')
    points = refined(tmp_path, "b.svg", svg)["b"]
    corners = np.array(
        [[1024, 0], [969.1, 0], [0, 485.4], [0, 512], [54.9, 512], [1024, 27.6]], dtype=float
    )
    assert distance_to_polygon(points, corners).max() <= 1024 * ON_EDGE
    assert len(points) == len(corners)  # each edge as drawn: its ends, no points between


#: heroicons 2 (MIT), 24/outline/star.svg: arcs at the tips, straight edges between,
#: and a 0.001-long closing segment after the last edge ("L11.48 3.5Z", from 3.499).
HEROICONS_STAR = (
    "M11.48 3.499a.562.562 0 0 1 1.04 0l2.125 5.111a.563.563 0 0 0 .475.345l5.518.442c.499.04"
    ".701.663.321.988l-4.204 3.602a.563.563 0 0 0-.182.557l1.285 5.385a.562.562 0 0 1-.84.61"
    "l-4.725-2.885a.562.562 0 0 0-.586 0L6.982 20.54a.562.562 0 0 1-.84-.61l1.285-5.386a.562"
    ".562 0 0 0-.182-.557l-4.204-3.602a.562.562 0 0 1 .321-.988l5.518-.442a.563.563 0 0 0 "
    ".475-.345L11.48 3.5Z"
)


def test_a_near_zero_closing_segment_does_not_bow_an_edge(tmp_path: Path) -> None:
    # The last edge, refined with the tiny one, bowed out of line (0.3 of a 24-unit icon).
    source = tmp_path / "star.svg"
    source.write_text(SVG.replace("100 60", "24 24").format(f'<path d="{HEROICONS_STAR}"/>'))
    out = tmp_path / "out.svg"
    result = CliRunner().invoke(cli, ["refine", str(source), "-o", str(out)])
    assert result.exit_code == 0, result.output
    d = out.read_text().split(' d="')[1].split('"')[0]
    # The tiny segment dropped, the last edge is the closing line from the last arc's
    # end, straight as drawn (it was refined with the tiny one into a bow).
    assert d.endswith("a.563.563 0 0 0 .475-.345 Z")
    assert "L11.48" not in d and "3.500" not in d


def test_csv_points_stay_control_points(tmp_path: Path) -> None:
    # Four points of a circle refine to the circle, as before the drawing default.
    text = "x,y\n50,0\n0,50\n-50,0\n0,-50\n"
    points = refined(tmp_path, "c.csv", text, "--closed")["polyline-1"]
    radius = np.sqrt((points**2).sum(axis=1))
    assert len(points) > 4 and np.abs(radius - 50).max() <= 50 * ON_EDGE


@pytest.mark.parametrize(
    ("value", "ok"),
    [
        ("off", True),
        ("auto", True),
        ("45", True),
        ("false", True),
        ("blunt", False),
        ("-3", False),
    ],
)
def test_corner_angle_in_the_config(tmp_path: Path, value: str, ok: bool) -> None:
    (tmp_path / "c.yaml").write_text(f"corner_angle: {value}\n")
    (tmp_path / "a.csv").write_text("x,y\n0,0\n1,1\n2,0\n3,1\n")
    result = CliRunner().invoke(
        cli,
        [
            "refine",
            str(tmp_path / "a.csv"),
            "-c",
            str(tmp_path / "c.yaml"),
            "-o",
            str(tmp_path / "o.csv"),
        ],
    )
    assert result.exit_code == (0 if ok else 2), result.output
    if not ok:
        assert "corner_angle: must be a number of degrees > 0, off or auto" in result.stderr


MARKED = (
    '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 60">'
    '<defs><marker id="dot"><circle r="1"/></marker></defs>'
    '<polyline id="a" marker-mid="url(#dot)" points="10,10 20,12 30,10 40,12 50,10"/>'
    '<path id="b" style="fill:none;marker-mid:url(#dot)" d="M10 30 L20 32 L30 30 L40 32"/>'
    '<g style="marker:url(#dot)"><path id="c" d="M10 50 L20 52 L30 50 L40 52"/>'
    '<path id="d" marker-mid="none" d="M60 50 L62 50.4 L64 50.6 L66 50.6 L68 50.4"/></g>'
    "</svg>"
)


@pytest.mark.parametrize("command", [["refine"], ["smooth", "--tolerance", "0.5"]])
def test_shapes_with_vertex_markers_keep_their_vertices(
    tmp_path: Path, command: list[str]
) -> None:
    # A marker at every vertex (the US flag's 50 stars, Inkscape's dotted lines): refined,
    # the markers multiplied by the hundred; smoothed, they vanished.
    source, out = tmp_path / "m.svg", tmp_path / "out.svg"
    source.write_text(MARKED)
    result = CliRunner().invoke(cli, [*command, str(source), "-o", str(out), "-v"])
    assert result.exit_code == 0, result.output
    text = out.read_text()
    for kept in (
        '<polyline id="a" marker-mid="url(#dot)" points="10,10 20,12 30,10 40,12 50,10"/>',
        '<path id="b" style="fill:none;marker-mid:url(#dot)" d="M10 30 L20 32 L30 30 L40 32"/>',
        '<path id="c" d="M10 50 L20 52 L30 50 L40 52"/>',
    ):
        assert kept in text
    assert (
        '<path id="d" marker-mid="none" d="M60 50 L62 50.4 L64 50.6 L66 50.6 L68 50.4"/>'
        not in text
    )
    notes = [line for line in result.stderr.splitlines() if "vertex markers" in line]
    assert notes == [
        f"circlesub: {source}: {kind}#{name}: has vertex markers (marker-mid), kept as it is"
        for kind, name in (("polyline", "a"), ("path", "b"), ("path", "c"))
    ]


@pytest.mark.parametrize(
    "command", [["refine", "--corner-angle", "off"], ["smooth", "--tolerance", "0.5"]]
)
def test_a_polygon_with_a_stray_d_gives_valid_xml(tmp_path: Path, command: list[str]) -> None:
    # Sodipodi/Inkscape stars are polygons that also carry a d (mate's flags): written as
    # a path, the element had two d attributes, which no XML parser accepts.
    import xml.etree.ElementTree as ET

    polygon = (
        '<polygon id="p" points="10,10 40,12 30,40 12,35 5,20" d="M 1,1 L 2,2 Z" fill="red"/>'
    )
    source, out = tmp_path / "p.svg", tmp_path / "out.svg"
    source.write_text(SVG.format(polygon))
    result = CliRunner().invoke(cli, [*command, str(source), "-o", str(out)])
    assert result.exit_code == 0, result.output
    root = ET.fromstring(out.read_text())  # one d per element, or it does not parse
    (element,) = (e for e in root.iter() if e.get("id") == "p")
    assert element.get("fill") == "red"
    if command[0] == "smooth":  # written as a path, with the fitted curve as its d
        assert element.get("d").replace(" ", "").startswith("M10.")


#: flag-icons' Grenada, its star: a 1-unit star point in <defs>, drawn through uses
#: within uses at 52.8 times (the outer use's scale).
GRENADA = (
    '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
    'viewBox="0 0 640 480"><defs>'
    '<g id="c"><g id="b"><path id="a" fill="#fcd116" d="M0-1v1h.5" transform="rotate(18 0 -1)"/>'
    '<use xlink:href="#a" transform="scale(-1 1)"/></g>'
    '<use xlink:href="#b" transform="rotate(72)"/><use xlink:href="#b" transform="rotate(144)"/>'
    "</g></defs>"
    '<use xlink:href="#c" transform="translate(320 240)scale(52.8)"/>'
    '<use xlink:href="#c" transform="translate(320 33.6)scale(31.2)"/></svg>'
)


def test_smooth_fits_a_shape_at_the_scale_it_is_drawn(tmp_path: Path) -> None:
    # At T = 1.6 (0.2% of the flag's diagonal), fitted in its own units the star point's
    # corner became a curve 0.1 units off, 5 units off as drawn; fitted as drawn, the
    # corner stays.
    source, out = tmp_path / "gd.svg", tmp_path / "out.svg"
    source.write_text(GRENADA)
    result = CliRunner().invoke(cli, ["smooth", str(source), "--tolerance", "1.6", "-o", str(out)])
    assert result.exit_code == 0, result.output
    d = out.read_text().split('id="a" fill="#fcd116" d="')[1].split('"')[0]
    assert "C" not in d and d.replace(" ", "").startswith("M0.00000000,-1.00000000L")
