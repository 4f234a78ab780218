"""``circlesub smooth`` SVG in, SVG out (circlesub.io.smoothdoc): the input document kept,
each fitted element's geometry in its own user coordinates, curves sampled."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from circlesub.main import cli
from circlesub.schemes.testing import EPS
from tests.helpers.strokes import distance_to

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
DRAWINGS = FIXTURES / "smooth-drawings"
FORWARD = FIXTURES / "real-tango-forward" / "input.svg"
NS = "http://www.w3.org/2000/svg"
SVG = f'<svg xmlns="{NS}" viewBox="0 0 200 200">'


def smooth(tmp_path: Path, source: Path | str, *args: str) -> tuple[bytes, str]:
    if isinstance(source, str):
        text, source = source, tmp_path / "in.svg"
        source.write_text(text)
    out = tmp_path / "out.svg"
    result = CliRunner().invoke(cli, ["smooth", str(source), "-o", str(out), *args])
    assert result.exit_code == 0, result.output
    return out.read_bytes(), result.stderr


def drawn(d: str, samples: int = 50) -> list[np.ndarray]:
    """Per subpath, points along path data of absolute ``M C L Z`` (what smooth writes),
    evaluated here by de Casteljau, independently of the module."""
    out = []
    t = np.linspace(0.0, 1.0, samples)[:, None]
    for sub in re.findall(r"M[^M]*", d):
        tokens = re.findall(r"([MCLZ])([^MCLZ]*)", sub)
        nums = [
            np.array(v.replace(",", " ").split(), dtype=float).reshape(-1, 2) for _, v in tokens
        ]
        p0 = nums[0][0]
        pts = [p0[None]]
        for (letter, _), xy in zip(tokens[1:], nums[1:], strict=True):
            if letter == "L":
                pts.append(p0 + t * (xy[0] - p0))
                p0 = xy[0]
            elif letter == "C":
                a, b, c = (
                    p0 + t * (xy[0] - p0),
                    xy[0] + t * (xy[1] - xy[0]),
                    xy[1] + t * (xy[2] - xy[1]),
                )
                ab, bc = a + t * (b - a), b + t * (c - b)
                pts.append(ab + t * (bc - ab))
                p0 = xy[2]
            else:  # Z: the closing line
                pts.append(p0 + t * (nums[0][0] - p0))
        out.append(np.vstack(pts))
    return out


def sampling_slack(d: str, samples: int, m: np.ndarray | None = None) -> float:
    """How much farther a point may be from :func:`drawn`'s polyline than from the curve
    (a bound, in the coordinates the distance is taken in: mapped by ``m``).

    A chord over ``dt`` of a curve is within ``max |B''| dt^2 / 8`` of it, and a cubic's
    ``|B''| <= 6 max(|P0 - 2 P1 + P2|, |P1 - 2 P2 + P3|)``; lines are their own chords.
    Plus the sampling's and the distance's rounding, 16 EPS of the coordinates' size.
    """
    worst, size = 0.0, 0.0
    for sub in re.findall(r"M[^M]*", d):
        tokens = re.findall(r"([MCLZ])([^MCLZ]*)", sub)
        nums = [
            np.array(v.replace(",", " ").split(), dtype=float).reshape(-1, 2) for _, v in tokens
        ]
        p0 = nums[0][0]
        for (letter, _), xy in zip(tokens[1:], nums[1:], strict=True):
            if letter in "LC":
                ctrl = np.vstack([p0, xy])
                if m is not None:
                    ctrl = ctrl @ m[:2, :2].T + m[:2, 2]
                size = max(size, float(np.abs(ctrl).max()))
                if letter == "C":
                    second = np.linalg.norm(ctrl[:-2] - 2 * ctrl[1:-1] + ctrl[2:], axis=1)
                    worst = max(worst, 6 * float(second.max()) / 8 / (samples - 1) ** 2)
                p0 = xy[-1]
    return worst + 16 * EPS * size


def without(data: bytes, attribute: bytes) -> bytes:
    return re.sub(rb"\s" + attribute + rb'="[^"]*"', b"", data)


def test_a_drawing_with_nothing_to_fit_comes_back_byte_for_byte(tmp_path: Path) -> None:
    # The Tango icon: six rects (kept: exact and straight) and one straight segment.
    source = DRAWINGS / "tango-dialog-align-and-distribute.svg"
    out, err = smooth(tmp_path, source, "--tolerance", "0.5")
    assert out == source.read_bytes()
    assert "no strokes to fit" in err
    text = (
        '<?xml version="1.0"?>\n<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" '
        '"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">\n<!-- by hand -->\n'
        f"{SVG}<defs><linearGradient id='g'><stop offset='0'/></linearGradient></defs>"
        "<style>.a { fill: url(#g) }</style><circle class='a' cx='5' cy='5' r='3'/>"
        "<ellipse cx='9' cy='9' rx='2' ry='1'/><rect x='1' y='1' width='4' height='4' rx='1'/>"
        "<rect x='1' y='1' width='4' height='4'/><line x1='0' y1='0' x2='9' y2='9'/>"
        "<path d='M0 0 L5 5'/><text>hi</text></svg>\n"
    )
    out, _ = smooth(tmp_path, text, "--tolerance", "0.5")
    assert out.decode() == text


def test_the_tango_icon_keeps_its_gradients(tmp_path: Path) -> None:
    source = FORWARD.read_bytes()
    out, _ = smooth(tmp_path, FORWARD, "--tolerance", "0.25")
    defs = re.compile(rb"<defs.*?</defs>", re.DOTALL)
    assert defs.search(out).group(0) == defs.search(source).group(0)
    # Everything but the path data is as it was, byte for byte.
    assert without(out, b"d") == without(source, b"d")
    assert out != source
    root = ET.fromstring(out)
    ids = {el.get("id") for el in root.iter()}
    paths = root.findall(f".//{{{NS}}}path")
    assert len(paths) == 4
    refs = [r for p in paths for r in re.findall(r"url\(#([^)]+)\)", p.get("style", ""))]
    assert len(refs) >= 3 and all(r in ids for r in refs)


def ctm_of(text: str, element_id: str) -> np.ndarray:
    """The CTM of an element of a document whose transforms are all ``matrix(...)``."""
    parents = {c: p for p in ET.fromstring(text).iter() for c in p}
    el = next(e for e in parents if e.get("id") == element_id)
    m = np.eye(3)
    while el is not None:
        found = re.fullmatch(
            r"\s*matrix\(([^)]*)\)\s*", el.get("transform", "matrix(1 0 0 1 0 0)")
        )
        a, b, c, d, e, f = map(float, found.group(1).replace(",", " ").split())
        m = np.array([[a, c, e], [b, d, f], [0, 0, 1]]) @ m
        el = parents.get(el)
    return m


def mapped(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ m[:2, :2].T + m[:2, 2]


def test_a_transformed_element_is_fitted_in_document_units_and_written_in_its_own(
    tmp_path: Path,
) -> None:
    # A noisy stroke in user units, under a rotation, a shear and a non-uniform scale.
    rng = np.random.default_rng(3)
    t = np.linspace(0, 1.6 * np.pi, 120)
    user = np.c_[20 * np.cos(t), 12 * np.sin(t)] + rng.normal(0, 0.1, (len(t), 2))
    points = " ".join(f"{x:.4f},{y:.4f}" for x, y in user)
    text = (
        f'{SVG}<g transform="matrix(2.5 0.8 -0.6 1.7 90 100)">'
        f'<g transform="matrix(0.9 0 0 1.3 -5 4)"><polyline id="pen" class="ink" '
        f'stroke="red" fill="none" points="{points}"></polyline></g></g></svg>'
    )
    tolerance = 0.5
    out, _ = smooth(tmp_path, text, "--tolerance", str(tolerance))
    root = ET.fromstring(out)
    (pen,) = [el for el in root.iter() if el.get("id") == "pen"]
    assert pen.tag == f"{{{NS}}}path"
    assert {k: v for k, v in pen.attrib.items() if k != "d"} == {
        "id": "pen", "class": "ink", "stroke": "red", "fill": "none"
    }  # fmt: skip
    assert out.decode().count("</path>") == 1 and "polyline" not in out.decode()
    m = ctm_of(text, "pen")
    (curve,) = drawn(pen.get("d"), 400)
    # Every input point, in document coordinates, within T of the written curve mapped
    # by the same CTM (smooth checks the written path; here sampled at 400 a segment).
    far = distance_to(mapped(m, user), mapped(m, curve))
    assert far.max() <= tolerance + sampling_slack(pen.get("d"), 400, m)
    assert len(re.findall("[CL]", pen.get("d"))) < len(user) / 4  # fitted, not traced


def test_curves_are_sampled_a_circle_of_four_cubics_stays_a_circle(tmp_path: Path) -> None:
    k = 4 / 3 * np.tan(np.pi / 8) * 50  # the usual 4-cubic circle, radius 50
    d = (
        f"M 150,100 C 150,{100 + k} {100 + k},150 100,150 C {100 - k},150 50,{100 + k} 50,100 "
        f"C 50,{100 - k} {100 - k},50 100,50 C {100 + k},50 150,{100 - k} 150,100 Z"
    )
    out, _ = smooth(tmp_path, f'{SVG}<path id="o" d="{d}"/></svg>', "--tolerance", "0.5")
    (path,) = ET.fromstring(out).iter(f"{{{NS}}}path")
    (curve,) = drawn(path.get("d"))
    radius = np.hypot(*(curve - 100).T)
    # The 4-cubic circle is within 0.014 of the true one; its end points alone (a
    # square's corners) would give a square, 15 units inside.
    assert np.abs(radius - 50).max() <= 0.5
    assert len(re.findall("C", path.get("d"))) <= 8


def test_every_subpath_is_fitted_and_a_hole_stays_a_hole(tmp_path: Path) -> None:
    outer = "M 20,20 C 80,0 120,0 180,20 L 180,180 L 20,180 Z"
    hole = "m 60,60 l 80,0 0,80 -80,0 z"
    text = f'{SVG}<path id="p" fill-rule="evenodd" d="{outer} {hole} M 5,5 M 9,9 z"/></svg>'
    out, _ = smooth(tmp_path, text, "--tolerance", "0.5")
    (path,) = ET.fromstring(out).iter(f"{{{NS}}}path")
    d = path.get("d")
    assert path.get("fill-rule") == "evenodd"
    assert d.count("Z") == 3 and d.endswith("M5,5 M9,9 Z")  # the lone movetos kept
    first, second, _, _ = drawn(d)
    corners = np.array([[80, 80], [160, 80], [160, 160], [80, 160]])  # m after Z: from 20,20
    assert distance_to(corners, second).max() <= 0.5
    # The hole's sides are its drawn lines, not curves through its corners.
    square = np.vstack([corners, corners[:1]])
    assert distance_to(second, square).max() <= 0.5
    assert distance_to(np.array([[20, 180], [180, 180], [100, 180]]), first).max() <= 0.5


def test_a_singular_transform_keeps_the_element(tmp_path: Path) -> None:
    text = f'{SVG}<path transform="scale(0 1)" d="M0 0 C 10 10 20 10 30 0 S 50 -10 60 0"/></svg>'
    out, err = smooth(tmp_path, text, "--tolerance", "0.5")
    assert out.decode() == text
    assert "singular" in err


def test_csv_and_curvature_are_in_document_coordinates(tmp_path: Path) -> None:
    # A circle of radius 25 in user units, drawn at scale 2: radius 50 on the page.
    k = 4 / 3 * np.tan(np.pi / 8) * 25
    d = (
        f"M 25,0 C 25,{k} {k},25 0,25 C {-k},25 -25,{k} -25,0 C -25,{-k} {-k},-25 0,-25 "
        f"C {k},-25 25,{-k} 25,0 Z"
    )
    source = tmp_path / "in.svg"
    source.write_text(f'{SVG}<path id="o" transform="matrix(2 0 0 2 100 100)" d="{d}"/></svg>')
    result = CliRunner().invoke(
        cli,
        ["smooth", str(source), "--tolerance", "0.5", "-o", str(tmp_path / "out.csv"),
         "--curvature", str(tmp_path / "k.csv")],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    rows = [r.split(",") for r in (tmp_path / "out.csv").read_text().splitlines()[1:]]
    xy = np.array([[float(r[2]), float(r[3])] for r in rows])
    assert np.abs(np.hypot(*(xy - 100).T) - 50).max() <= 0.5
    rows = (tmp_path / "k.csv").read_text().splitlines()
    kappa = np.array([float(r.split(",")[5]) for r in rows[1:] if r.split(",")[5]])
    assert np.median(np.abs(kappa)) == pytest.approx(1 / 50, rel=0.05)


def test_an_editors_polygon_keeps_its_straight_sides(tmp_path: Path) -> None:
    # The Tango arrow: 7 vertices and nothing between. Fitted on its vertices alone, two
    # sides came out as curves through them, 3.5 (14 T) off the drawn lines.
    out, err = smooth(tmp_path, FORWARD, "--tolerance", "0.25", "-v")
    assert "'path8643': 227 points -> 7 segments (7 straight, 7 at corners)" in err
    source = ET.fromstring(FORWARD.read_bytes())
    for name in ("path8643", "path8658"):
        d_in = next(el for el in source.iter() if el.get("id") == name).get("d")
        vertices = np.array(re.findall(r"(-?[\d.]+),(-?[\d.]+)", d_in), dtype=float)
        polygon = np.vstack([vertices, vertices[:1]])
        (el,) = [e for e in ET.fromstring(out).iter() if e.get("id") == name]
        (curve,) = drawn(el.get("d"))
        # path8658 keeps two hooks of 0.5 (2 T) at two vertices, within the tolerance:
        # a corner found a point early among the points added along its edges (known).
        assert name == "path8658" or "C" not in el.get("d")
        assert distance_to(curve, polygon).max() <= 0.25
        assert distance_to(vertices, curve).max() <= 0.25


def test_a_corner_at_a_closed_strokes_seam_keeps_the_promise(tmp_path: Path) -> None:
    # The page outline starts inside a corner drawn as a hook of tiny curves; the two
    # sides' lines meet across it at the seam (an internal error before).
    out, err = smooth(tmp_path, DRAWINGS / "adwaita-help-contents-symbolic.svg",
                      "--tolerance", "0.045", "-v")  # fmt: skip
    reported = re.findall(r"largest distance of an input point from the curve ([\d.e-]+)", err)
    assert len(reported) == err.count("polyline '") > 1
    assert max(float(r) for r in reported) <= 0.045
    assert "warning" not in err and out.startswith(b"<svg")


def test_a_long_straight_segment_between_arcs_stays_straight(tmp_path: Path) -> None:
    # feather's link icon: l3-3 between two arcs. Fitted through its two end points
    # alone, it bent by less than the refit's 2 T but visibly.
    d = "M10 13a5 5 0 0 0 7.54.54l3-3a5 5 0 0 0-7.07-7.07l-1.72 1.71"
    out, _ = smooth(tmp_path, f'<svg xmlns="{NS}" viewBox="0 0 24 24"><path d="{d}"/></svg>',
                    "--tolerance", "0.1")  # fmt: skip
    (curve,) = drawn(ET.fromstring(out).find(f"{{{NS}}}path").get("d"), samples=200)
    line = np.linspace([17.54, 13.54], [20.54, 10.54], 50)
    assert distance_to(line, curve).max() <= 0.1


@pytest.mark.parametrize("command", [["refine"], ["smooth", "--tolerance", "1"]])
def test_a_nested_svg_placed_by_a_percentage_is_kept_with_a_warning(
    tmp_path: Path, command: list[str]
) -> None:
    # The shared walk (circlesub.io.svgdoc.drawn_shapes) raised an internal error here.
    source = tmp_path / "in.svg"
    source.write_text(f'{SVG}<svg x="10%"><path d="M0 0 L 10 10 L 20 0 L 30 10"/></svg></svg>')
    out = tmp_path / "out.svg"
    result = CliRunner().invoke(cli, [command[0], str(source), "-o", str(out), *command[1:]])
    assert result.exit_code == 0, result.output
    assert out.read_bytes() == source.read_bytes()
    assert "x '10%' is not an absolute length; kept as it is, with its content" in result.stderr


def test_what_is_not_drawn_is_untouched_and_uses_stay_references(tmp_path: Path) -> None:
    wave = " ".join(f"{x},{10 * np.sin(x / 9):.3f}" for x in range(0, 120, 4))
    hidden = f'<polyline points="{wave}"/>'
    text = (
        f'{SVG}<defs><clipPath id="c"><polygon points="{wave}"/></clipPath>'
        f'<marker id="m"><path d="M0 0 C 1 2 3 2 4 0 S 7 -2 8 0"/></marker>'
        f'<symbol id="s"><polyline id="w" points="{wave}"/></symbol></defs>'
        f'<g style="display:none">{hidden}</g><g display="none">{hidden}</g>'
        f'<x:path xmlns:x="urn:other" d="M0 0 C 1 2 3 2 4 0"/>'
        '<use href="#s" x="10"/><use href="#s" y="40"/></svg>'
    )
    out, _ = smooth(tmp_path, text, "--tolerance", "0.5")
    text_out = out.decode()
    # Only the symbol's polyline is fitted (in place: both uses show it).
    fitted = text.replace(f'<polyline id="w" points="{wave}"/>', '<path id="w"/>')
    assert without(out, b"d") == without(fitted.encode(), b"d")
    assert text_out.count(f'points="{wave}"') == 3 and text_out.count("<use ") == 2
    assert 'd="M0 0 C 1 2 3 2 4 0 S 7 -2 8 0"' in text_out  # the marker's
    assert '<x:path xmlns:x="urn:other" d="M0 0 C 1 2 3 2 4 0"/>' in text_out
    assert re.search(r'<path id="w" d="M [^"]+"/>', text_out)


def test_a_sparse_open_polyline_keeps_the_promise(tmp_path: Path) -> None:
    # 30 exact points of a sine, 4 apart (8 T): fitted on them alone the curve's open
    # end missed its first point by 5.2 (10 T); refitted with the points along the
    # drawn edges, it keeps the promise.
    x = np.arange(0, 120, 4.0)
    pts = np.c_[x, np.round(10 * np.sin(x / 9), 3)]
    text = f'{SVG}<polyline id="s" points="{" ".join(f"{a},{b}" for a, b in pts)}"/></svg>'
    out, err = smooth(tmp_path, text, "--tolerance", "0.5")
    assert "warning" not in err
    (path,) = ET.fromstring(out).iter(f"{{{NS}}}path")
    (curve,) = drawn(path.get("d"), 200)
    assert distance_to(pts, curve).max() <= 0.5 + sampling_slack(path.get("d"), 200)


def test_a_fit_that_breaks_the_tolerance_fails_that_input(tmp_path: Path, monkeypatch) -> None:
    import dataclasses

    import circlesub.schemes

    real = circlesub.schemes.smooth_strokes

    def missing(*args, **kwargs):
        return [dataclasses.replace(r, stray=r.stray + 2.0) for r in real(*args, **kwargs)]

    monkeypatch.setattr(circlesub.schemes, "smooth_strokes", missing)
    (tmp_path / "in.csv").write_text("x,y\n0,0\n1,1\n2,0\n3,1\n")
    out = tmp_path / "out.svg"
    result = CliRunner().invoke(
        cli, ["smooth", str(tmp_path / "in.csv"), "--tolerance", "1", "-o", str(out)]
    )
    assert result.exit_code == 1, result.output
    assert "breaks the tolerance 1" in result.stderr and "in.csv" in result.stderr
    assert not out.exists()
