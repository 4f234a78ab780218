"""DXF output (circlesub.io.dxf), read back with ezdxf itself: entities, layers,
vertices and bulges, units, closed flags; the golden files; the same bytes under other
CPU settings; flattened cubics within their tolerance; the errors of bad combinations."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import shapely
from click.testing import CliRunner
from ezdxf.math import bulge_to_arc

from circlesub.io import dxf
from circlesub.io.dxf import DxfCurve, Placement, dxf_document, layer_name, svg_units
from circlesub.io.readers import Limits, read_document
from circlesub.main import cli
from circlesub.model import Canvas
from circlesub.schemes import flatten_path
from tests.golden.test_cross_cpu import SETTINGS
from tests.helpers.golden import golden_problem

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
LAYERS = FIXTURES / "dxf-layers"
SKETCH = FIXTURES / "sketch-demo" / "input.svg"
REFINE = ["--scheme", "circle-four-point", "--depth", "3", "--corner-angle", "off"]
#: Coordinates are rounded to 6 decimals (the default precision): half a unit of the last.
ROUND = 0.5e-6
#: The whole-document readback, every run (ezdxf.readfile of a file just written).
ENTITY = "LWPOLYLINE"


def run(*args: str):
    return CliRunner().invoke(cli, list(args))


def refine_layers(out: Path):
    return run("refine", str(LAYERS / "input.svg"), *REFINE, "-o", str(out))


def polylines(path: Path):
    doc = ezdxf.readfile(path)
    return doc, list(doc.modelspace())


def xyb(entity) -> np.ndarray:
    return np.array([tuple(p) for p in entity.get_points("xyb")], dtype=np.float64)


# --------------------------------------------------------------------------- refine, SVG


def test_svg_layers_units_flip_and_geometry(tmp_path: Path) -> None:
    out = tmp_path / "out.dxf"  # the format from the extension
    result = refine_layers(out)
    assert result.exit_code == 0, result.output
    doc, entities = polylines(out)
    auditor = doc.audit()  # ezdxf's own structure checks (handles, owners, tables)
    assert not auditor.has_errors and not auditor.has_fixes, auditor.errors + auditor.fixes
    assert [e.dxftype() for e in entities] == [ENTITY] * 4
    assert [e.dxf.layer for e in entities] == ["Cut outer", "engrave", "engrave", "input"]
    assert {"Cut outer", "engrave", "input"} <= {layer.dxf.name for layer in doc.layers}
    assert doc.units == 4  # mm: width="120mm" over a 240-wide viewBox
    assert doc.header["$MEASUREMENT"] == 1
    assert [e.closed for e in entities] == [True, False, True, False]
    wheel, zigzag, box, loose = (xyb(e) for e in entities)
    assert not np.any(np.concatenate([wheel, zigzag, box, loose])[:, 2])  # no bulges
    # The circle of centre (60, 80) r 40 user units is, at 0.5 mm a unit and y up, the
    # circle of centre (30, -40) r 20 mm; its 8 points refined by a circle-preserving
    # scheme stay on it (to about 1e-15): off only by the rounding of each coordinate.
    radius = np.hypot(wheel[:, 0] - 30.0, wheel[:, 1] + 40.0)
    assert len(wheel) == 8 * 2**3
    assert np.abs(radius - 20.0).max() <= ROUND * np.sqrt(2) + 1e-12
    # Interpolating: the input points are there, exactly (x 0.5 and y negated are exact),
    # the groups' transform applied.
    assert {(65.0, -10.0), (80.0, -30.0), (95.0, -15.0), (110.0, -45.0)} <= {
        (x, y) for x, y, _ in zigzag
    }
    assert {(70.0, -50.0), (100.0, -50.0), (100.0, -70.0), (70.0, -70.0)} <= {
        (x, y) for x, y, _ in box
    }
    assert {(100.0, -75.0), (115.0, -70.0)} <= {(x, y) for x, y, _ in loose}


def test_golden_files(tmp_path: Path, request: pytest.FixtureRequest) -> None:
    regen = request.config.getoption("--regen-golden")
    out = tmp_path / "out.dxf"
    assert refine_layers(out).exit_code == 0
    problems = [golden_problem(LAYERS / "expected.dxf", out.read_bytes(), regen)]
    problems.append(golden_problem(LAYERS / "expected-arcs.dxf", arcs_document(), regen))
    assert not [p for p in problems if p], "\n".join(p for p in problems if p)


def test_no_clock_and_no_random_in_the_file(tmp_path: Path) -> None:
    data = (LAYERS / "expected.dxf").read_text()
    lines = data.split("\n")
    for name in ("$TDCREATE", "$TDUPDATE"):  # a fixed date (2000-01-01), not now
        assert lines[lines.index(name) + 2] == "2451545.0"
    for name in ("$FINGERPRINTGUID", "$VERSIONGUID"):
        assert lines[lines.index(name) + 2] == "{00000000-0000-0000-0000-000000000000}"
    assert ezdxf.options.write_fixed_meta_data_for_testing is False  # restored
    assert lines[lines.index("$ACADVER") + 2] == "AC1015"  # R2000, for LWPOLYLINE


@pytest.mark.slow
@pytest.mark.parametrize("setting", SETTINGS, ids=list(SETTINGS))
def test_same_bytes_under_other_cpu_settings(setting: str, tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OPENBLAS_", "NPY_"))}
    env.pop("GLIBC_TUNABLES", None)
    env.update(SETTINGS[setting])
    outs = [tmp_path / "layers.dxf", tmp_path / "smooth.dxf"]
    commands = [
        ["refine", str(LAYERS / "input.svg"), *REFINE, "-o", str(outs[0])],
        ["smooth", str(SKETCH), "--tolerance", "3", "-o", str(outs[1])],
    ]
    for command in commands:
        subprocess.run([sys.executable, "-m", "circlesub", *command], env=env, check=True)
    assert outs[0].read_bytes() == (LAYERS / "expected.dxf").read_bytes()
    assert outs[1].read_bytes() == (LAYERS / "expected-smooth.dxf").read_bytes()


# --------------------------------------------------------------------------- arcs


RT = np.sqrt(2.0) - 1.0  # bulge of a quarter circle: tan(90 deg / 4)


def arcs_curves() -> list[DxfCurve]:
    """By hand, in the shape of circlesub.schemes.arcs.Arcs: a circle of radius 5 as two
    half circles (bulge 1), a rounded rectangle 10 x 6 (corner radius 1, counter-
    clockwise: four lines and four quarter arcs of bulge +RT), an open clockwise arc."""
    circle = DxfCurve(np.array([[5.0, 0.0], [-5.0, 0.0], [5.0, 0.0]]), np.ones(2), True, "circles")
    rounded = np.array(
        [[1, 0], [9, 0], [10, 1], [10, 5], [9, 6], [1, 6], [0, 5], [0, 1], [1, 0]], dtype=float
    )
    bulges = np.array([0, RT, 0, RT, 0, RT, 0, RT])
    rect = DxfCurve(rounded, bulges, True, "rounded")
    arc = DxfCurve(np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([-0.5]), False, "open")
    return [circle, rect, arc]


def arcs_document() -> bytes:
    return dxf_document(arcs_curves(), 6, "mm")


def test_arcs_read_back_as_arcs(tmp_path: Path) -> None:
    path = tmp_path / "arcs.dxf"
    path.write_bytes(arcs_document())
    doc, (circle, rect, arc) = polylines(path)
    assert doc.units == 4
    assert [e.dxf.layer for e in (circle, rect, arc)] == ["circles", "rounded", "open"]
    assert [e.closed for e in (circle, rect, arc)] == [True, True, False]
    # a closed Arcs' repeated last vertex is the LWPOLYLINE's closing piece: m - 1 vertices
    assert xyb(circle).tolist() == [[5.0, 0.0, 1.0], [-5.0, 0.0, 1.0]]
    points = xyb(rect)
    assert len(points) == 8
    # bulges are written with 12 decimals: RT off by at most 0.5e-12
    assert np.abs(points[:, 2] - np.array([0, RT] * 4)).max() <= 0.5e-12
    assert xyb(arc).tolist() == [[0.0, 0.0, -0.5], [2.0, 0.0, 0.0]]
    # ezdxf's own reading of the bulges: radius 5, corner radius 1 (trig in ezdxf, to
    # 1e-12 from the bulge's 12 decimals and a few ulps of its sin/tan)
    for start, end in ((0, 1), (1, 0)):
        centre, _, _, radius = bulge_to_arc(
            xyb(circle)[start][:2], xyb(circle)[end][:2], xyb(circle)[start][2]
        )
        assert radius == pytest.approx(5.0, abs=1e-12)
        assert tuple(centre) == pytest.approx((0.0, 0.0), abs=1e-12)
    # the corners: r = chord (1 + b^2) / (4 b) moves by about 1.7 chord per unit of b,
    # so 0.5e-12 in b is about 1.2e-12 in r; ezdxf's trig adds ulps
    for k in (1, 3, 5, 7):
        _, _, _, radius = bulge_to_arc(points[k][:2], points[(k + 1) % 8][:2], points[k][2])
        assert radius == pytest.approx(1.0, abs=1e-11)


def test_arcs_dxf_takes_the_arcs_shape() -> None:
    """:func:`arcs_dxf` (what ``--path-style arcs`` is wired to) takes objects shaped as
    circlesub.schemes.arcs.Arcs, flips them for SVG input and puts each on its layer."""
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Arcs:
        vertices: np.ndarray
        bulges: np.ndarray
        closed: bool

    half = Arcs(np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]]), np.array([1.0, 1.0]), True)
    where = Placement(["g"], "mm", 2.0, flip=True)
    data = dxf.arcs_dxf([half], where, 6)
    doc = ezdxf.read(io.StringIO(data.decode()))
    (entity,) = doc.modelspace()
    assert entity.dxf.layer == "g" and entity.closed
    assert xyb(entity).tolist() == [[2.0, 0.0, -1.0], [-2.0, 0.0, -1.0]]


def test_svg_flip_turns_the_bulges() -> None:
    """Negating y mirrors the drawing: an arc counter-clockwise in SVG's (x, y) runs
    clockwise once y is up, so its bulge changes sign; the scale leaves bulges alone."""
    where = Placement(["a"], "mm", 0.5, flip=True)
    xy, bulges = where.place(np.array([[2.0, 4.0], [6.0, 8.0]]), np.array([0.25]))
    assert xy.tolist() == [[1.0, -2.0], [3.0, -4.0]]
    assert bulges is not None and bulges.tolist() == [-0.25]
    same = Placement(["a"], None, 1.0, flip=False).place(np.array([[2.0, 4.0]]), None)
    assert same[0].tolist() == [[2.0, 4.0]] and same[1] is None


# --------------------------------------------------------------------------- rules


@pytest.mark.parametrize(
    ("width", "height", "view_box", "expected"),
    [
        ("120mm", "80mm", "0 0 240 160", ("mm", 0.5)),
        ("120mm", "80mm", "0 0 240 200", ("mm", 0.4)),  # meet: the smaller scale
        ("10cm", "5cm", "0,0,10,5", ("cm", 1.0)),
        ("2in", "1in", None, ("in", 1.0 / 96.0)),  # no viewBox: user units are CSS px
        ("300", "200", "0 0 300 200", (None, 1.0)),  # px: unitless
        ("300px", "200px", None, (None, 1.0)),
        ("10mm", "10cm", "0 0 1 1", (None, 1.0)),  # two units: unitless
        ("100%", "100%", "0 0 1 1", (None, 1.0)),
        (None, None, "0 0 1 1", (None, 1.0)),
        ("10mm", "10mm", "0 0 0 1", (None, 1.0)),  # an empty viewBox
    ],
)
def test_svg_units(width, height, view_box, expected) -> None:
    assert svg_units(Canvas(width, height, view_box)) == expected


def test_layer_names_are_valid() -> None:
    assert layer_name("a/b:c<d>", "f") == "a_b_c_d_"
    assert layer_name("", "in put") == "in put"
    assert layer_name(None, "") == "0"
    assert layer_name("x" * 300, "f") == "x" * 255
    assert all(ezdxf.lldxf.validator.is_valid_layer_name(layer_name(n, "f")) for n in "<>;=")


def test_csv_and_geojson_groups_are_layers(tmp_path: Path) -> None:
    csv = tmp_path / "parts.csv"
    csv.write_text("polyline,x,y\na,0,0\na,1,1\na,2,0\nb,0,5\nb,1,6\nb,2,5\na,5,5\na,6,6\n")
    out = tmp_path / "csv.dxf"
    assert run("refine", str(csv), "--depth", "1", "-o", str(out)).exit_code == 0
    doc, entities = polylines(out)
    assert [e.dxf.layer for e in entities] == ["a", "b", "a"]  # a's second run: a again
    assert doc.units == 0  # CSV has no units: unitless
    assert xyb(entities[0])[:, :2].tolist()[0] == [0.0, 0.0]  # y as given, not flipped
    holes = FIXTURES / "geojson-holes" / "input.geojson"
    out = tmp_path / "geo.dxf"
    result = run("refine", str(holes), "--depth", "1", "--format", "dxf", "-o", str(out))
    assert result.exit_code == 0, result.output
    layers = [e.dxf.layer for e in polylines(out)[1]]
    assert layers[:2] == ["ZA", "ZA"]  # a feature's exterior and hole: one layer
    assert "islands" in layers and "7" in layers


# --------------------------------------------------------------------------- cubics


def test_flatten_keeps_every_chord_within_the_tolerance() -> None:
    """Each piece's chord against the cubic, sampled densely: within the tolerance
    (the bound M / (8 n^2) of flatten's Notes), and the segment ends kept exactly."""
    start = np.array([0.0, 0.0])
    controls = np.array(
        [
            [[1.0, 3.0], [4.0, 3.0], [5.0, 0.0]],
            [[5.5, -1.0], [9.0, 4.0], [10.0, -2.0]],
            [[10.0, -2.0], [12.0, -2.0], [12.0, -2.0]],
        ]
    )
    straight = np.array([False, False, True])
    for tol in (1.0, 0.1, 0.003):
        points = flatten_path(start, controls, straight, tol)
        assert points[0].tolist() == [0.0, 0.0] and points[-1].tolist() == [12.0, -2.0]
        ends = {tuple(p) for p in points}
        assert {(5.0, 0.0), (10.0, -2.0)} <= ends
        t = np.linspace(0.0, 1.0, 2001)[:, None]
        s = 1.0 - t
        curve = shapely.LineString(points)
        p0 = np.vstack([start, controls[:-1, 2]])
        for k in range(2):
            c1, c2, p3 = controls[k]
            dense = s * s * s * p0[k] + 3 * s * s * t * c1 + 3 * s * t * t * c2 + t * t * t * p3
            far = max(curve.distance(shapely.Point(p)) for p in dense)
            assert far <= tol * (1 + 1e-9)
        assert len(points) < 4 * len(
            flatten_path(start, controls, straight, 4 * tol)
        )  # not wasteful


def test_refine_cubic_path_style_writes_flattened_lwpolylines(tmp_path: Path) -> None:
    out = tmp_path / "cubic.dxf"
    config = FIXTURES / "sketch-demo" / "config.yaml"
    result = run("refine", str(SKETCH), "-c", str(config), "-o", str(out))
    assert result.exit_code == 0, result.output
    doc = ezdxf.readfile(out)
    assert {e.dxftype() for e in doc.modelspace()} == {ENTITY}  # no SPLINE
    assert len(doc.modelspace()) == 4
    assert not any(xyb(e)[:, 2].any() for e in doc.modelspace())
    # The cubics within the tolerance (0.1) of the refined polylines, their chords within
    # what that left of it: the points written within it of them, both ways (both
    # rounded to 3 decimals).
    csv = tmp_path / "refined.csv"
    result = run("refine", str(SKETCH), "-c", str(config), "--path-style", "polyline",
                 "-o", str(csv))  # fmt: skip
    assert result.exit_code == 0, result.output
    refined = read_document(csv.name, csv.read_bytes(), None, limits=Limits()).document
    for poly, entity in zip(refined.polylines, doc.modelspace(), strict=True):
        again = [poly.points[:1]] if entity.closed else []
        ring = np.vstack([poly.points, *again]) * [1, -1]
        xy = xyb(entity)[:, :2]
        written = np.vstack([xy, *([xy[:1]] if entity.closed else [])])
        d = shapely.hausdorff_distance(shapely.LineString(ring), shapely.LineString(written))
        assert d <= 0.1 + 2 * 0.5e-3 * np.sqrt(2), poly.id


def test_smooth_dxf_keeps_its_tolerance(tmp_path: Path, request: pytest.FixtureRequest) -> None:
    """smooth's promise kept by the points written: the curve drawn is the SVG's, within
    T both ways, and its chords within what that left of T, so every input point of the
    sketch is within T of the LWPOLYLINE and every point of it within T of the stroke
    (plus rounding)."""
    out = tmp_path / "smooth.dxf"
    result = run("smooth", str(SKETCH), "--tolerance", "3", "-o", str(out))
    assert result.exit_code == 0, result.output
    regen = request.config.getoption("--regen-golden")
    problem = golden_problem(LAYERS / "expected-smooth.dxf", out.read_bytes(), regen)
    assert problem is None, problem
    _, entities = polylines(out)
    given = read_document(SKETCH.name, SKETCH.read_bytes(), None, limits=Limits()).document
    assert len(entities) == len(given.polylines)
    for poly, entity in zip(given.polylines, entities, strict=True):
        xy = xyb(entity)[:, :2]
        line = shapely.LinearRing(xy) if entity.closed else shapely.LineString(xy)
        flipped = poly.points * [1, -1]
        stroke = shapely.LinearRing(flipped) if entity.closed else shapely.LineString(flipped)
        far = max(line.distance(shapely.Point(p)) for p in flipped)
        back = max(stroke.distance(shapely.Point(p)) for p in xy)
        assert max(far, back) <= 3 + ROUND * np.sqrt(2), poly.id


# --------------------------------------------------------------------------- errors, --check


def one_line_error(result, *words: str) -> None:
    assert result.exit_code != 0
    lines = [line for line in result.output.splitlines() if line]
    assert len(lines) == 1, result.output
    assert lines[0].startswith("circlesub: error:"), lines[0]
    assert "Traceback" not in result.output
    for word in words:
        assert word in lines[0], lines[0]


def test_bad_combinations_are_one_line(tmp_path: Path) -> None:
    out = tmp_path / "x.dxf"
    one_line_error(refine_layers_with(out, "--comb"), "--comb", "dxf")
    one_line_error(
        run("refine", str(LAYERS / "input.svg"), "--show-input", "--format", "geojson"),
        "geojson",
    )
    tilted = tmp_path / "tilted.csv"
    tilted.write_text("x,y,z\n0,0,0\n1,1,1\n2,0,2\n")
    one_line_error(run("refine", str(tilted), "-o", str(out)), "2-d", str(tilted))
    assert not out.exists()


def refine_layers_with(out: Path, *extra: str):
    return run("refine", str(LAYERS / "input.svg"), *extra, "-o", str(out))


def test_without_ezdxf_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ezdxf", None)  # import ezdxf now raises ImportError
    out = tmp_path / "x.dxf"
    one_line_error(refine_layers(out), "pip install 'circlesub[dxf]'")
    assert not out.exists()


def test_check_and_diff(tmp_path: Path) -> None:
    out = tmp_path / "x.dxf"
    assert refine_layers(out).exit_code == 0
    first = out.read_bytes()
    assert refine_layers_with(out, *REFINE, "--check").exit_code == 0
    out.write_bytes(first.replace(b"Cut outer", b"Cut inner"))
    changed = refine_layers_with(out, *REFINE, "--diff")
    assert changed.exit_code == 3
    assert "-Cut inner" in changed.stdout and "+Cut outer" in changed.stdout
    assert out.read_bytes() != first  # --diff writes nothing


@pytest.mark.parametrize(("command", "units", "code"), [
    (["refine", "--depth", "0"], "mm", 4), (["refine", "--depth", "0"], "in", 1),
    (["smooth", "--tolerance", "0.5"], "cm", 5), (["refine", "--depth", "0"], "px", 0),
])  # fmt: skip
def test_csv_units_become_the_dxf_units(
    tmp_path: Path, command: list[str], units: str, code: int
) -> None:
    # CSV points in --units mm were written unitless: a cutter would guess the unit.
    source = tmp_path / "p.csv"
    source.write_text("x,y\n0,0\n10,0\n10,5\n0,5\n")
    out = tmp_path / "p.dxf"
    result = run(command[0], str(source), *command[1:], "--units", units, "-o", str(out))
    assert result.exit_code == 0, result.output
    doc, entities = polylines(out)
    assert doc.header.get("$INSUNITS", 0) == code
    # Not scaled: the data's numbers are lengths in that unit already (smooth: within T).
    assert xyb(entities[0])[:, :2].max(axis=0) == pytest.approx([10, 5], abs=0.5)
