"""The document-preserving SVG mode (circlesub.io.svgdoc): the input, its straight runs refined."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from circlesub.io.readers.svg_path import number_list
from circlesub.main import cli
from circlesub.schemes.testing import EPS

NS = "http://www.w3.org/2000/svg"
SVG = f'<svg xmlns="{NS}" xmlns:xlink="http://www.w3.org/1999/xlink" viewBox="0 0 100 100">'


#: These tests refine polygons to see what is kept around them: with the drawing
#: default (``auto``) a polygon's long edges would stay as drawn.
POLYGONS = ("--corner-angle", "off")


def refine(tmp_path: Path, text: str, *args: str) -> tuple[str, str]:
    source = tmp_path / "in.svg"
    source.write_text(text)
    out = tmp_path / "out.svg"
    result = CliRunner().invoke(cli, ["refine", str(source), "-o", str(out), *args])
    assert result.exit_code == 0, result.output
    return out.read_text(), result.stderr


def elements(text: str) -> list[tuple[str, dict[str, str]]]:
    return [(el.tag, dict(el.attrib)) for el in ET.fromstring(text).iter()]


def pairs(text: str) -> np.ndarray:
    """The coordinates of a point list, or of path data of straight segments."""
    return np.array(number_list(re.sub("[MLZ]", " ", text))).reshape(-1, 2)


def test_a_drawing_without_straight_segments_is_written_byte_for_byte(tmp_path: Path) -> None:
    text = (
        '<?xml version="1.0"?>\n<!-- made by hand -->\n'
        f"{SVG}<defs><linearGradient id='g'><stop offset='0'/></linearGradient></defs>"
        "<style>.a { fill: red }</style>"
        '<circle class="a" cx="5" cy="5" r="3"/><ellipse cx="9" cy="9" rx="2" ry="1"/>'
        '<path d="M0 0 C 1 1 2 1 3 0 A 2 2 0 0 1 0 0 Z" fill="url(#g)"/>'
        '<rect x="1" y="1" width="4" height="4" rx="1"/><text>hi</text></svg>\n'
    )
    out, err = refine(tmp_path, text)
    assert out == text
    assert "no straight segments to refine" in err


def test_everything_but_the_refined_geometry_is_as_it_was(tmp_path: Path) -> None:
    text = (
        f"{SVG}<defs><clipPath id='c'><rect width='50' height='50'/></clipPath></defs>"
        '<g transform="scale(2)" style="fill:#abc">'
        '<polygon id="tri" class="k" points="10,10 40,10 25,40"/>'
        '<use xlink:href="#tri" x="5"/></g>'
        '<g style="display:none"><polyline points="0,0 5,5 10,0"/></g></svg>'
    )
    out, _ = refine(tmp_path, text, "--scheme", "four-point", "--depth", "2", *POLYGONS)
    before, after = elements(text), elements(out)
    assert [t for t, _ in before] == [t for t, _ in after]
    for (_, a), (_, b) in zip(before, after, strict=True):
        assert {k: v for k, v in a.items() if k != "points"} == {
            k: v for k, v in b.items() if k != "points"
        }
    tri = ET.fromstring(out).find(f".//{{{NS}}}polygon")
    refined = pairs(tri.get("points"))
    assert len(refined) == 3 * 4  # 3 points, closed, two steps
    # The four-point scheme interpolates: the input's own user coordinates are kept
    # (not mapped by scale(2)).
    assert refined[::4].tolist() == [[10, 10], [40, 10], [25, 40]]
    hidden = ET.fromstring(out).find(f".//{{{NS}}}polyline")
    assert hidden.get("points") == "0,0 5,5 10,0"  # display:none: not refined
    assert "fill=" not in out.split("<polygon", 1)[1].split(">", 1)[0]  # no fill="none" added


def test_a_compound_path_stays_one_path_with_its_curves_exact(tmp_path: Path) -> None:
    d = "M0 0 H10 V10 H0 Z M2 2 c1 0 2 1 2 2 l2 0 2 2 2 -2 s -1 -3 -2 -3 z"
    text = f'{SVG}<path id="p" fill-rule="evenodd" d="{d}"/></svg>'
    out, _ = refine(tmp_path, text, "--depth", "1", *POLYGONS)
    paths = ET.fromstring(out).findall(f"{{{NS}}}path")
    assert len(paths) == 1 and paths[0].get("fill-rule") == "evenodd"
    new = paths[0].get("d")
    assert new.count("M") == 2 and new.lower().count("z") == 2
    assert "c1 0 2 1 2 2" in new and "s-1 -3 -2 -3" in new  # curves as written
    # The run l2 0 2 2 2 -2 (4 points from 4,4) is refined and ends exactly where the
    # kept s segment starts.
    run = new.split("c1 0 2 1 2 2", 1)[1].split("s-1", 1)[0]
    assert run.strip().endswith("L10,4")


def test_a_rect_becomes_a_path_with_its_other_attributes(tmp_path: Path) -> None:
    rect = '<rect id="r" class="q" x="10" y="10" width="20" height="10"><title>t</title></rect>'
    text = f"{SVG}{rect}</svg>"
    out, _ = refine(tmp_path, text, "--depth", "1", *POLYGONS)
    assert '<path id="r" class="q" d="M' in out and "</path>" in out and "rect" not in out


def test_flatten_curves_samples_circles_and_rounded_rects_to_their_outline(tmp_path: Path) -> None:
    text = (
        f'{SVG}<circle id="c" cx="50" cy="50" r="20"/>'
        '<rect id="r" x="0" y="0" width="40" height="20" rx="5"/></svg>'
    )
    out, _ = refine(tmp_path, text, "--flatten-curves", "--depth", "0")
    root = ET.fromstring(out)
    circle = pairs(root.find(f"{{{NS}}}path[@id='c']").get("d"))
    # Written to 6 decimals: each point within sqrt(2) / 2 units of the last decimal of
    # its place; the sampling (cosine, sine, centre) rounds by a few EPS of 70.
    written = np.sqrt(2) * 0.5e-6 + 16 * EPS * 70
    radius = np.hypot(*(circle - 50).T)
    assert len(circle) >= 16 and np.abs(radius - 20).max() <= written
    rect = pairs(root.find(f"{{{NS}}}path[@id='r']").get("d"))
    # Every point lies on the rounded outline: inside the box, and in the corners at 5
    # from the corner circle's centre.
    x, y = rect.T
    cx, cy = np.clip(x, 5, 35), np.clip(y, 5, 15)
    off = np.hypot(x - cx, y - cy)
    assert np.abs(off - 5).max() <= written


def test_the_curvature_table_is_in_document_coordinates(tmp_path: Path) -> None:
    text = (
        f'{SVG}<g transform="translate(100 0)"><polyline id="a" points="0,0 10,5 20,0"/></g></svg>'
    )
    source = tmp_path / "in.svg"
    source.write_text(text)
    curv = tmp_path / "c.csv"
    result = CliRunner().invoke(
        cli, ["refine", str(source), "-o", str(tmp_path / "o.svg"), "--curvature", str(curv)]
    )
    assert result.exit_code == 0, result.output
    rows = curv.read_text().splitlines()
    assert rows[1].startswith("a,0,0.000000,100.000000,0.000000")


def test_notes_of_depth_auto_are_comments_before_the_element(tmp_path: Path) -> None:
    text = f'{SVG}\n  <polyline id="a" points="0,0 10,5 20,0 30,8"/>\n</svg>'
    out, _ = refine(
        tmp_path, text, "--depth", "auto", "--tolerance", "0.1", "--corner-angle", "off"
    )
    assert re.search(r"\n  <!-- circlesub: depth auto reached \d+: .* -->\n  <polyline", out)


@pytest.mark.parametrize(
    "d",
    ["M0 0 L5 5 L10 0 Z m 1 1 c 1 0 1 1 0 1 z", "M0 0 L5 5 L10 0 Z l 3 3 l 1 0"],
)
def test_moves_after_a_refined_closed_subpath_stay_where_they_were(tmp_path: Path, d: str) -> None:
    # chaikin moves a closed subpath's start point: the next subpath is written from
    # an absolute moveto, so it does not move with it.
    text = f'{SVG}<path d="{d}"/></svg>'
    out, _ = refine(tmp_path, text, "--scheme", "chaikin", "--depth", "1", "--corner-angle", "off")
    new = ET.fromstring(out).find(f"{{{NS}}}path").get("d")
    second = new.split("Z", 1)[1]
    assert second.lstrip().startswith(("M1,1", "M0,0"))


def test_a_degenerate_subpath_is_written_through_with_one_warning(tmp_path: Path) -> None:
    d = "m.56 12.087z M2 2 L5 5 L9 2 Z M1.5 14a.5.5 0 0 0 0 1z"
    text = f'{SVG}<path stroke-linecap="round" d="{d}"/><polygon points="1,1 2,2"/></svg>'
    out, err = refine(tmp_path, text, "--depth", "1", *POLYGONS)
    new = ET.fromstring(out).find(f"{{{NS}}}path").get("d")
    assert new.startswith("m.56 12.087") and new.endswith("M1.5 14 a.5.5 0 0 0 0 1 z")
    assert '<polygon points="1,1 2,2"/>' in out
    assert err.count("warning") == 1 and "2 polylines too short" in err
    source = tmp_path / "in.svg"
    strict = CliRunner().invoke(cli, ["refine", str(source), "-o", "-", "--strict"])
    assert strict.exit_code == 1 and "(subpath" not in strict.stderr
    assert strict.stderr.startswith(f"circlesub: error: {source}: path[1]: polyline ")


@pytest.mark.parametrize(
    "d",
    [
        "m10 10 l5 0 5 5 5 -5 c1 1 2 2 3 0 s1-2 3 0 h4 v4 h-4 q1 1 2 0 t2 0 z",
        "M0 0 10 10 20 0 30 10 A5 5 0 0 1 40 10 L50 0 60 10 Z m5 5 l1 0 1 1 0 1 z",
        "M1 1 C2 2 3 2 4 1 L5 2 6 1 7 2 8 1 Z l2 2 2 0 2 2",
        "M0,0H10V10H0ZM2,2h2v2h-2z",
    ],
)
def test_kept_curves_are_where_they_were(tmp_path: Path, d: str) -> None:
    from circlesub.io.readers.svg_segments import segments

    text = f'{SVG}<path d="{d}"/></svg>'
    out, _ = refine(tmp_path, text, "--depth", "2")
    new = ET.fromstring(out).find(f"{{{NS}}}path").get("d")

    def curves(data: str) -> list[tuple]:
        return [
            (s.kind, s.start, s.end, s.controls)
            for sub in segments(data)
            for s in sub.segments
            if not s.straight
        ]

    assert curves(new) == curves(d)
    assert len(segments(new)) == len(segments(d))  # the same subpaths
    assert [s.closed for s in segments(new)] == [s.closed for s in segments(d)]
