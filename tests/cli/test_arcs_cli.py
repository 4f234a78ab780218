"""``--path-style arcs`` on the command line: refine and smooth write SVG arcs and lines."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from circlesub.main import cli

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
CIRCLE = "x,y\n1,0\n0,1\n-1,0\n0,-1\n"


def run(*args: str, stdin: str | None = None):
    return CliRunner().invoke(cli, list(args), input=stdin)


def path_data(svg: str) -> list[str]:
    return re.findall(r' d="([^"]*)"', svg)


def test_refine_writes_a_circle_as_its_two_arcs() -> None:
    got = run("refine", "-", "--closed", "--depth", "3", "--path-style", "arcs",
              "--tolerance", "0.001", "--precision", "4", stdin=CIRCLE)  # fmt: skip
    assert got.exit_code == 0, got.output
    (d,) = path_data(got.stdout)
    assert d == (
        "M 1.0000,0.0000 A 1.0000,1.0000 0 1 1 0.0000,-1.0000 "
        "A 1.0000,1.0000 0 0 1 1.0000,0.0000 Z"
    )


def test_arcs_need_a_tolerance_as_cubic_does() -> None:
    for style in ("cubic", "arcs"):
        got = run("refine", "-", "--path-style", style, stdin=CIRCLE)
        assert got.exit_code == 2
        assert f"path_style {style} needs a tolerance" in got.stderr


def test_3d_input_with_arcs_is_one_error_line_naming_the_file(tmp_path: Path) -> None:
    src = tmp_path / "tilted.csv"
    src.write_text("x,y,z\n1,0,0\n0,1,0.5\n-1,0,1\n")
    out = tmp_path / "out.svg"
    got = run("refine", str(src), "--path-style", "arcs", "--tolerance", "0.1", "-o", str(out))
    assert got.exit_code != 0 and not out.exists()
    lines = got.stderr.strip().splitlines()
    assert len(lines) == 1 and str(src) in lines[0] and "2-d" in lines[0]
    assert "Traceback" not in got.output


def test_smooth_arcs_keep_the_promise_both_ways(tmp_path: Path) -> None:
    import shapely

    from circlesub.io.readers import Limits, read_document

    src = FIXTURES / "smooth-circle" / "input.svg"
    out = tmp_path / "arcs.svg"
    got = run("smooth", str(src), "--tolerance", "1", "--path-style", "arcs", "-v",
              "-o", str(out))  # fmt: skip
    assert got.exit_code == 0, got.output
    assert "2 arcs and 0 lines" in got.stderr
    (d,) = [x for x in path_data(out.read_text()) if x.startswith("M")]
    assert d.count("A ") == 2 and "C " not in d
    given = read_document(src.name, src.read_bytes(), None, limits=Limits()).document
    from circlesub.io.smoothdoc import read_strokes

    drawn = read_strokes("a.svg", out.read_bytes(), tolerance_for=lambda _: 1.0,
                         limits=Limits()).document  # fmt: skip
    (before,), (after,) = given.polylines, drawn.polylines
    # smooth's reader samples the written arcs to 1/20 of the tolerance; the promise
    # (tolerance 1) is measured against that polyline, the sampling's error (0.05) and
    # the written precision (6 decimals) the margin.
    curve = shapely.linestrings(np.vstack([after.points, after.points[:1]]))
    stroke = shapely.linestrings(np.vstack([before.points, before.points[:1]]))
    assert float(shapely.distance(shapely.points(before.points), curve).max()) <= 1 + 0.05
    assert float(shapely.distance(shapely.points(after.points), stroke).max()) <= 1 + 0.05


def test_smooth_default_is_cubic_and_the_config_key_is_read(tmp_path: Path) -> None:
    src = FIXTURES / "smooth-circle" / "input.svg"
    plain = run("smooth", str(src), "--tolerance", "1", "-o", "-")
    cubic = run("smooth", str(src), "--tolerance", "1", "--path-style", "cubic", "-o", "-")
    assert plain.exit_code == cubic.exit_code == 0 and plain.stdout == cubic.stdout
    config = tmp_path / "c.yaml"
    config.write_text("tolerance: 1\noutput: {path_style: arcs}\n")
    arcs = run("smooth", str(src), "-c", str(config), "-o", "-")
    assert arcs.exit_code == 0 and " A " in arcs.stdout and "warning" not in arcs.stderr
    config.write_text("tolerance: 1\noutput: {path_style: polyline}\n")
    kept = run("smooth", str(src), "-c", str(config), "-o", "-")
    assert kept.stdout == plain.stdout and "output.path_style" in kept.stderr


def test_smooth_arcs_under_transforms_are_drawn_where_the_strokes_are(tmp_path: Path) -> None:
    """A sheared and a rotated, mirrored, scaled circle: written in the elements' own
    coordinates (ellipses under the shear, a flipped sweep under the mirror), they draw
    the fitted arcs, within the tolerance both ways in document units. (At T 0.5 the
    40-gon's edges are no long straight lines to keep: smoothdoc.LONG_LINE.)"""
    import shapely

    from circlesub.io.readers import Limits
    from circlesub.io.smoothdoc import read_strokes

    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    pts = " ".join(f"{25 + 20 * np.cos(a):.4f},{25 + 20 * np.sin(a):.4f}" for a in t)
    src = tmp_path / "t.svg"
    src.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 200 100">\n'
        f'<g transform="matrix(2 0.5 0 1 10 5)"><polygon id="c" points="{pts}"/></g>\n'
        f'<g transform="rotate(30) scale(-1.5, 1.5)"><polygon id="d" points="{pts}"/></g>\n'
        "</svg>\n"
    )
    out = tmp_path / "out.svg"
    got = run("smooth", str(src), "--tolerance", "0.5", "--path-style", "arcs", "-o", str(out))
    assert got.exit_code == 0, got.output
    assert out.read_text().count(" A ") > 2

    def strokes(path: Path):
        return read_strokes(path.name, path.read_bytes(), tolerance_for=lambda _: 0.5,
                            limits=Limits()).document.polylines  # fmt: skip

    for before, after in zip(strokes(src), strokes(out), strict=True):
        # After: the arcs sampled to 0.5 / 20 (smoothdoc.SAMPLING), the margin below.
        ring = shapely.linestrings(np.vstack([after.points, after.points[:1]]))
        stroke = shapely.linestrings(np.vstack([before.points, before.points[:1]]))
        assert float(shapely.distance(shapely.points(before.points), ring).max()) <= 0.525
        assert float(shapely.distance(shapely.points(after.points), stroke).max()) <= 0.525


def test_arcs_as_dxf_are_lwpolylines_with_their_bulges(tmp_path: Path) -> None:
    """Refine and smooth with arcs to DXF: read back with ezdxf, one closed LWPOLYLINE
    of the circle's two arcs, its bulges those of the SVG (tan of a quarter of 270 and
    90 degrees for the refined unit circle), written with 12 decimals."""
    ezdxf = pytest.importorskip("ezdxf")
    src = tmp_path / "c.csv"
    src.write_text(CIRCLE)
    out = tmp_path / "c.dxf"
    got = run("refine", str(src), "--closed", "--depth", "3", "--path-style", "arcs",
              "--tolerance", "0.001", "-o", str(out))  # fmt: skip
    assert got.exit_code == 0, got.output
    (line,) = list(ezdxf.readfile(out).modelspace())
    assert line.dxftype() == "LWPOLYLINE" and line.closed
    xyb = np.array(list(line.get_points("xyb")))
    assert np.allclose(xyb[:, :2], [[1, 0], [0, -1]], rtol=0, atol=1e-12)
    assert np.allclose(xyb[:, 2], [1 + np.sqrt(2), np.sqrt(2) - 1], rtol=0, atol=1e-12)
    dxf = tmp_path / "s.dxf"
    src = FIXTURES / "smooth-circle" / "input.svg"
    got = run("smooth", str(src), "--tolerance", "1", "--path-style", "arcs", "-o", str(dxf))
    assert got.exit_code == 0, got.output
    (line,) = list(ezdxf.readfile(dxf).modelspace())
    assert line.closed and len(list(line.get_points("xyb"))) == 2
