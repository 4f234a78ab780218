"""Readers: CSV, SVG, JSON and GeoJSON into Documents, and every refusal's message line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from circlesub.errors import ConfigError, DataError
from circlesub.io.readers import Limits, ReadResult, format_of, read_document
from circlesub.model import Document
from circlesub.schemes.testing import EPS, circle_error
from tests.helpers.profiles import examples
from tests.helpers.runs import count_elements


def transform_atol(expected: list) -> float:
    """Bound on the error of a point read through SVG transforms: each matrix entry is
    a parameter, or a cosine, sine or tangent of an angle (up to 360 degrees) off by
    the angle's rounding (2 pi EPS) and the function's 2 ulp, under 9 EPS of its
    size; composing the matrices and applying them (sums of 2 or 3 products, BLAS)
    adds 4 EPS of the result's size (the expected coordinates, translations included,
    plus 1): 16 EPS of that size covers both."""
    return 16 * EPS * (1 + float(np.abs(expected).max()))


LIMITS = Limits()
SVG_HEAD = '<svg xmlns="http://www.w3.org/2000/svg">'


def read(source: str, data: bytes | str, fmt: str | None = None, **kw) -> ReadResult:
    if isinstance(data, str):
        data = data.encode()
    kw.setdefault("limits", LIMITS)
    return read_document(source, data, fmt, **kw)


def error(source: str, data: bytes | str, fmt: str | None = None, **kw) -> str:
    with pytest.raises(DataError) as info:
        read(source, data, fmt, **kw)
    return info.value.line()


def svg(body: str, head: str = SVG_HEAD) -> str:
    return f"{head}{body}</svg>"


# ---------------------------------------------------------------- format and limits


@pytest.mark.parametrize(
    ("source", "fmt", "expected"),
    [
        ("a.csv", None, "csv"),
        ("dir/A.SVG", None, "svg"),
        ("a.json", None, "json"),
        ("a.geojson", None, "json"),
        ("<stdin>", "svg", "svg"),
        ("a.txt", "CSV", "csv"),
    ],
)
def test_format_of(source: str, fmt: str | None, expected: str) -> None:
    assert format_of(source, fmt) == expected


def test_unknown_format_names_file_and_formats() -> None:
    assert error("a.txt", b"") == (
        "circlesub: error: a.txt: cannot tell the input format (extension '.txt'); use a "
        "file ending in .csv, .svg, .json, .geojson or give the format (csv, svg, json)"
    )
    assert error("<stdin>", b"") == (
        "circlesub: error: <stdin>: cannot tell the input format (no extension); use a "
        "file ending in .csv, .svg, .json, .geojson or give the format (csv, svg, json)"
    )
    assert error("a.csv", b"", "xml") == (
        "circlesub: error: a.csv: unknown format 'xml' (valid: csv, svg, json)"
    )


def test_limits_say_how_to_raise_them() -> None:
    data = b"x,y\n0,0\n1,1\n2,2\n"
    assert error("a.csv", data, limits=Limits(max_bytes=10)) == (
        "circlesub: error: a.csv: input is 16 bytes, over the limit of 10 bytes "
        "(raise limits.max_bytes in the config)"
    )
    assert error("a.csv", data, limits=Limits(max_points=2)) == (
        "circlesub: error: a.csv: 3 points, over the limit of 2 "
        "(raise limits.max_points in the config)"
    )
    polys = {"polylines": [{"points": [[0, 0], [1, 1]]}, {"points": [[0, 0], [1, 1]]}]}
    assert error("a.json", json.dumps(polys), limits=Limits(max_points=3)) == (
        "circlesub: error: a.json: 4 points, over the limit of 3 "
        "(raise limits.max_points in the config)"
    )
    flat = svg('<path d="M0 0 A 1 1 0 0 1 2 0"/>')
    assert read("a.svg", flat, limits=Limits(max_points=2)).document.polylines
    assert "over the limit of 2" in error(
        "a.svg", flat, flatten_curves=True, limits=Limits(max_points=2)
    )


def test_limits_refuse_nonsense() -> None:
    with pytest.raises(ConfigError, match=r"limits.max_points must be a positive integer"):
        Limits(max_points=0)
    with pytest.raises(ConfigError, match=r"limits.max_bytes must be a positive integer"):
        Limits(max_bytes=True)


# ---------------------------------------------------------------- CSV


def test_csv_runs_ids_lines_and_normals() -> None:
    data = (
        "# made by hand\n\n"
        "polyline,x,y,nx,ny\n"
        "a,0,0,0,1\n"
        "a,1,0,0,1\n"
        "\n"
        "# b starts\n"
        "b,2,2,1,0\n"
        "a,3,3,1,0\n"
        "a,4,4,1,0\n"
    )
    doc = read("p.csv", data).document
    assert [p.id for p in doc.polylines] == ["a", "b", "a#2"]
    assert [p.where for p in doc.polylines] == ["p.csv:4", "p.csv:8", "p.csv:9"]
    a, b, a2 = doc.polylines
    assert_array_equal(a.points, [[0, 0], [1, 0]])
    assert a.points.dtype == np.float64
    assert_array_equal(a.lines, [4, 5])
    assert_array_equal(a2.lines, [9, 10])
    assert_array_equal(b.normals, [[1, 0]])
    assert all(p.closed is None for p in doc.polylines)
    assert doc.source == "p.csv" and doc.canvas is None


def test_csv_3d_without_ids() -> None:
    doc = read("p.csv", "X, Y, Z\n0, 0, 1\n1.5e0, -2, 3\n").document
    (p,) = doc.polylines
    assert p.id == "polyline-1"
    assert_array_equal(p.points, [[0, 0, 1], [1.5, -2, 3]])


def test_csv_index_column_is_ignored() -> None:
    """circlesub's CSV output (``polyline,index,x,y``) reads back as an input."""
    doc = read("out.csv", "polyline,index,x,y\na,0,0.5,1\na,1,2,3\nb,0,4,5\nb,1,6,7\n").document
    assert [p.id for p in doc.polylines] == ["a", "b"]
    assert_array_equal(doc.polylines[0].points, [[0.5, 1], [2, 3]])


def test_csv_bom_and_crlf() -> None:
    data = b"\xef\xbb\xbf# c\r\nx,y\r\n0,0\r\n1,2\r\n\r\n#\r\n3,4"
    (p,) = read("p.csv", data).document.polylines
    assert_array_equal(p.points, [[0, 0], [1, 2], [3, 4]])
    assert_array_equal(p.lines, [3, 4, 7])


def test_csv_quoted_cells() -> None:
    doc = read("p.csv", 'polyline,x,y\n"a,b",0,0\n"a,b","1",2\n').document
    assert [p.id for p in doc.polylines] == ["a,b"]
    assert_array_equal(doc.polylines[0].points, [[0, 0], [1, 2]])


def test_csv_quoted_and_plain_paths_agree() -> None:
    rows = "# c\npolyline,x,y\na,0,1\n\nb,2,3\n  # indented comment\nb,4,5\n"
    plain = read("p.csv", rows).document
    quoted = read("p.csv", rows.replace("b,", '"b",')).document
    for p, q in zip(plain.polylines, quoted.polylines, strict=True):
        assert (p.id, p.where) == (q.id, q.where)
        assert_array_equal(p.points, q.points)
        assert_array_equal(p.lines, q.lines)


def test_csv_id_already_taken() -> None:
    doc = read("p.csv", "polyline,x,y\na,0,0\na#2,1,1\na,2,2\n").document
    assert [p.id for p in doc.polylines] == ["a", "a#2", "a#3"]


@pytest.mark.parametrize(
    ("data", "line"),
    [
        (b"", "p.csv:1: empty file (no header row such as x,y)"),
        (b"# only a comment\n\n", "p.csv:1: empty file (no header row such as x,y)"),
        (b"# c\nx,y\n\n# c\n", "p.csv:2: no points after the header"),
        (b"x,z\n1,2\n", "p.csv:1: missing column y (header: x, z)"),
        (b"y\n1\n", "p.csv:1: missing column x (header: y)"),
        (
            b"x,y,colour\n1,2,3\n",
            "p.csv:1: unknown column 'colour' (valid: polyline, x, y, z, nx, ny)",
        ),
        (
            b"x;y\n1;2\n",
            "p.csv:1: unknown column 'x;y' (valid: polyline, x, y, z, nx, ny) "
            "(columns are separated by commas)",
        ),
        (b"x,y,x\n1,2,3\n", "p.csv:1: column x given twice"),
        (b"x,y,w\n1\n", "p.csv:1: unknown column 'w' (valid: polyline, x, y, z, nx, ny)"),
        (b"x,y,nx\n1,2,3\n", "p.csv:1: column nx without ny (give both normals or neither)"),
        (b"x,y\n1,2\n3,abc\n", "p.csv:3: y is not a number: 'abc'"),
        (b"x,y\n1,2\n\n#\n3,\n", "p.csv:5: y is empty"),
        (b"x,y\n1,2\nnan,3\n", "p.csv:3: x is not a finite number"),
        (b"x,y\n1,2\n3,-inf\n", "p.csv:3: y is not a finite number"),
        (b"x,y\n1,2\n3,1e999\n", "p.csv:3: y is not a finite number"),
        (b"x,y\n1,2\n3\n", "p.csv:3: 1 cell, but the header has 2 columns"),
        (b"x,y\n1,2\n3,4,5\n", "p.csv:3: 3 cells, but the header has 2 columns"),
        (b'x,y\n"1",2\n3,4,5\n', "p.csv:3: 3 cells, but the header has 2 columns"),
        (b'x,y\n"1,2\n', "p.csv:2: bad CSV quoting (unexpected end of data)"),
        (b"polyline,x,y\na,1,2\n,3,4\n", "p.csv:3: polyline id is empty"),
        (b"x,y\n1,2\n\xff,3\n", "p.csv:3: not UTF-8 text (byte 0xff at offset 8)"),
    ],
)
def test_csv_errors(data: bytes, line: str) -> None:
    assert error("p.csv", data) == f"circlesub: error: {line}"


# ---------------------------------------------------------------- SVG


def test_svg_nested_group_transforms_style_and_canvas() -> None:
    body = (
        '<g transform="translate(10,0)" stroke="red" opacity="0.5">'
        '<g transform="scale(2) rotate(90)">'
        '<path id="p" d="M0 0 L1 0" style="fill:none" class="k"/>'
        "</g></g>"
        '<polyline points="0,0 1,1" stroke="blue" stroke-width="3"/>'
    )
    head = (
        '<svg xmlns="http://www.w3.org/2000/svg" width="10cm" height="5cm" viewBox="0 0 100 50">'
    )
    doc = read("a.svg", svg(body, head)).document
    p, q = doc.polylines
    assert p.id == "p" and p.where == "a.svg: path#p" and p.closed is False
    assert_allclose(p.points, [[10, 0], [10, 2]], rtol=0, atol=transform_atol([[10, 2]]))
    assert p.style == {"stroke": "red", "class": "k", "style": "fill:none"}
    assert q.id == "polyline-2" and q.where == "a.svg: polyline[1]"
    assert q.style == {"stroke": "blue", "stroke-width": "3"}
    assert (doc.canvas.width, doc.canvas.height, doc.canvas.view_box) == (
        "10cm",
        "5cm",
        "0 0 100 50",
    )


def test_svg_style_attribute_overrides_inherited() -> None:
    body = '<g style="stroke:red" stroke-width="2"><path d="M0 0 L1 1" stroke="blue"/></g>'
    (p,) = read("a.svg", svg(body)).document.polylines
    # The group's style sets stroke for its children; the element's own attribute wins.
    assert p.style == {"stroke": "blue", "stroke-width": "2"}


@pytest.mark.parametrize(
    ("transform", "expected"),
    [
        ("matrix(1 0 0 1 5 6)", [[5, 6], [6, 6]]),
        ("translate(5)", [[5, 0], [6, 0]]),
        ("scale(2,3)", [[0, 0], [2, 0]]),
        ("rotate(90 1 0)", [[1, -1], [1, 0]]),
        ("skewY(45)", [[0, 0], [1, 1]]),
        ("skewX(45)", [[0, 0], [1, 0]]),
        ("translate(1,1), scale(2)", [[1, 1], [3, 1]]),
    ],
)
def test_svg_transforms(transform: str, expected: list) -> None:
    (p,) = read("a.svg", svg(f'<line x2="1" transform="{transform}"/>')).document.polylines
    assert_allclose(p.points, expected, rtol=0, atol=transform_atol(expected))


def test_svg_all_path_commands_end_points() -> None:
    d = (
        "M0,0 L10,0 l0,10 H0 h5 V20 v-5 C1 1 2 2 3 3 c1 1 2 2 3 3 S7 7 8 8 s1 1 2 2 "
        "Q1 1 2 2 q1 1 2 2 T6 6 t1 1 A5 5 0 0 1 20 20 a5 5 0 1 0 5 5 Z"
    )
    (p,) = read("a.svg", svg(f'<path id="all" d="{d}"/>')).document.polylines
    assert p.closed is True
    expected = [
        [0, 0], [10, 0], [10, 10], [0, 10], [5, 10], [5, 20], [5, 15], [3, 3], [6, 6],
        [8, 8], [10, 10], [2, 2], [4, 4], [6, 6], [7, 7], [20, 20], [25, 25],
    ]  # fmt: skip
    assert_array_equal(p.points, expected)


@pytest.mark.parametrize(
    ("d", "expected"),
    [
        ("M.5.5-1-2 1e-3,2E1", [[0.5, 0.5], [-1, -2], [0.001, 20]]),
        ("m1 1 2 2 3 3", [[1, 1], [3, 3], [6, 6]]),
        ("M1 1L2 2 3 3", [[1, 1], [2, 2], [3, 3]]),
        ("M0 0A10 10 0 1110 10", [[0, 0], [10, 10]]),
        ("M0 0a1,1,0,0,1,2,0", [[0, 0], [2, 0]]),
    ],
)
def test_svg_number_syntax(d: str, expected: list) -> None:
    (p,) = read("a.svg", svg(f'<path d="{d}"/>')).document.polylines
    # Exact: each point is a number read as Python reads the literal, or a sum of
    # two such with a short exact result.
    assert_array_equal(p.points, expected)


def test_svg_subpaths() -> None:
    d = "M0 0 L1 0 L1 1 Z l 5 5 M 9 9 M 10 10 l 1 0"
    doc = read("a.svg", svg(f'<path id="s" d="{d}"/><path d="M0 0 L1 1 z m2 2 l1 1"/>')).document
    assert [p.id for p in doc.polylines] == ["s", "s#2", "s#3", "polyline-4", "polyline-5"]
    assert [p.closed for p in doc.polylines] == [True, False, False, True, False]
    assert_array_equal(doc.polylines[1].points, [[0, 0], [5, 5]])  # after Z: from the start
    assert_array_equal(doc.polylines[2].points, [[10, 10], [11, 10]])  # lone moveto dropped
    assert_array_equal(doc.polylines[4].points, [[2, 2], [3, 3]])  # m after z: from the start
    assert [p.where for p in doc.polylines][1:] == [
        "a.svg: path#s (subpath 2)",
        "a.svg: path#s (subpath 3)",
        "a.svg: path[2]",
        "a.svg: path[2] (subpath 2)",
    ]


def _two_sided(points: np.ndarray, curve: np.ndarray) -> float:
    """The larger of the polylines' distances from each other (both densely sampled)."""
    import shapely

    a, b = shapely.linestrings(points), shapely.linestrings(curve)
    return float(
        max(shapely.distance(shapely.points(points), b).max(),
            shapely.distance(shapely.points(curve), a).max())
    )  # fmt: skip


def test_svg_flattened_arcs_lie_on_the_circle_within_the_tolerance() -> None:
    # Two half turns; the subpath's box (its end points) is 20 wide: chords within
    # FLATTEN_TOLERANCE of that, 0.02, of the circle.
    d = "M0 0 A10 10 0 0 1 20 0 a10 10 0 0 1 -20 0 Z"
    (p,) = read("a.svg", svg(f'<path d="{d}"/>'), flatten_curves=True).document.polylines
    # The centre and radius come out exact here (a half turn: no square root left);
    # each point is off its circle by the cosine's and sine's 2 ulp of the radius and
    # the centre's half ulp of 20 (a rounded angle only moves it along the circle),
    # and circle_error adds 2.5 EPS: 8 EPS relative, 16 allowed.
    assert circle_error(p.points, [10, 0], 10) <= 16 * EPS
    chord = np.linalg.norm(np.diff(np.vstack([p.points, p.points[:1]]), axis=0), axis=1)
    sagitta = 10 - np.sqrt(100 - chord * chord / 4)
    assert sagitta.max() <= 1e-3 * 20 and len(p.points) < 2 * 40  # not far finer either
    half = int(np.flatnonzero(p.points[:, 0] == 20)[0])
    assert (p.points[1:half, 1] < 0).all()  # sweep 1 runs through y < 0
    # A radius too small is scaled up to reach the end point (a half circle again).
    small = read("a.svg", svg('<path d="M0 0 A1 1 0 0 0 20 0"/>'), flatten_curves=True)
    assert circle_error(small.document.polylines[0].points, [10, 0], 10) <= 16 * EPS


def test_svg_flattened_beziers_within_the_tolerance() -> None:
    # S reflects the cubic's last control point, T the quadratic's; the box of the
    # points and control points is 6 x 2: chords within 1e-3 of its diagonal.
    d = "M0 0 C0 1 1 1 1 0 S2 -1 2 0 Q3 1 4 0 T6 0"
    (p,) = read("a.svg", svg(f'<path d="{d}"/>'), flatten_curves=True).document.polylines
    t = np.linspace(0, 1, 2001)[:, None]
    u = 1 - t

    def cubic(a, b, c, e):
        return u**3 * a + 3 * u * u * t * np.array(b) + 3 * u * t * t * np.array(c) + t**3 * e

    def quad(a, b, e):
        return u * u * np.array(a) + 2 * u * t * np.array(b) + t * t * np.array(e)

    curve = np.vstack([
        cubic([0, 0], [0, 1], [1, 1], [1, 0]), cubic([1, 0], [1, -1], [2, -1], [2, 0]),
        quad([2, 0], [3, 1], [4, 0]), quad([4, 0], [5, -1], [6, 0]),
    ])  # fmt: skip
    assert _two_sided(p.points, curve) <= 1e-3 * np.hypot(6, 2)
    ends = [[0, 0], [1, 0], [2, 0], [4, 0], [6, 0]]
    at = [int(np.flatnonzero((p.points == e).all(axis=1))[0]) for e in ends]
    assert at == sorted(at) and at[0] == 0 and at[-1] == len(p.points) - 1  # exactly


def test_flattened_paths_are_sampled_as_the_document_preserving_reader_samples_them(
    tmp_path,
) -> None:
    """One sampler for --flatten-curves: SVG to CSV (the plain reader) gives the points
    that SVG to SVG (the document kept) refines, at depth 0."""
    from click.testing import CliRunner

    from circlesub.main import cli

    d = "M3 12a9 9 0 1 0 18 0a9 9 0 1 0 -18 0 M0 0 C0 1 1 1 1 0 S2 -1 2 0 Q3 1 4 0 T6 0z"
    src = tmp_path / "a.svg"
    src.write_text(svg(f'<path id="p" d="{d}"/>'))
    (plain,) = read("a.svg", src.read_text(), flatten_curves=True).document.polylines[:1]
    out = tmp_path / "out.svg"
    got = CliRunner().invoke(
        cli, ["refine", str(src), "--flatten-curves", "--depth", "0", "-o", str(out)]
    )
    assert got.exit_code == 0, got.output
    (kept,) = read("out.svg", out.read_text()).document.polylines[:1]
    assert len(kept.points) == len(plain.points) > 16  # not 22.5 degrees a chord
    assert np.abs(kept.points - plain.points).max() <= 1e-6  # the writer's 6 decimals


def test_svg_rect_polygon_line_units() -> None:
    body = (
        '<rect x="1" y="2" width="3" height="4" rx="1"/>'
        '<polygon points="0,0 1,0 1,1"/>'
        '<line x1="1in" y1="0" x2="2.54cm" y2="72pt"/>'
    )
    r, g, ln = read("a.svg", svg(body)).document.polylines
    assert r.closed is True and g.closed is True and ln.closed is False
    assert_array_equal(r.points, [[1, 2], [4, 2], [4, 6], [1, 6]])
    assert_allclose(ln.points, [[96, 0], [96, 96]], rtol=EPS, atol=0)  # unit x factor


def test_svg_warnings_and_skipped_content() -> None:
    body = (
        '<circle r="1"/><circle r="2"/><text>t</text><defs><path d="M0 0 L1 1"/></defs>'
        '<path id="e" d=""/><rect width="0" height="3"/><line x2="1"/>'
        '<x:thing xmlns:x="urn:x"><path d="M0 0 L9 9"/></x:thing><use href="#e"/>'
    )
    result = read("a.svg", svg(body))
    assert [p.where for p in result.document.polylines] == ["a.svg: line[1]"]
    only = "(only path, polyline, polygon, rect and line are read)"
    assert result.warnings == [
        "a.svg: path#e: nothing to draw, skipped",
        "a.svg: rect[1]: nothing to draw, skipped",
        f"a.svg: skipped 2 circle elements {only}",
        f"a.svg: skipped 1 text element {only}",
        f"a.svg: skipped 1 use element {only}",
    ]


def test_svg_without_namespace() -> None:
    (p,) = read("a.svg", '<svg><line x2="1"/></svg>').document.polylines
    assert_array_equal(p.points, [[0, 0], [1, 0]])


@pytest.mark.parametrize(
    ("body", "line"),
    [
        (
            '<g id="g1" transform="scale(1e308)"><line x2="1e308"/></g>',
            "a.svg: line[1]: coordinates too large (not finite after curves and transforms)",
        ),
        (
            '<polyline id="q" points="0 0 1"/>',
            "a.svg: polyline#q: points has an odd number of coordinates (3)",
        ),
        (
            '<polygon points="0 0 1 nan"/>',
            "a.svg: polygon[1]: bad points at character 7: expected a number, got 'n'",
        ),
        (
            '<rect width="5em" height="1"/>',
            "a.svg: rect[1]: width '5em' is not a length (a number, optionally with px, mm, "
            "cm, in, pt or pc)",
        ),
        ('<rect width="-1" height="1"/>', "a.svg: rect[1]: rect width is negative"),
        ('<line x1="1e400"/>', "a.svg: line[1]: x1 is not a finite number"),
        ('<circle r="1"/>', "a.svg: no polylines found (path, polyline, polygon, rect, line)"),
    ],
)
def test_svg_errors(body: str, line: str) -> None:
    assert error("a.svg", svg(body)) == f"circlesub: error: {line}"


@pytest.mark.parametrize(
    ("body", "warning", "points"),
    [
        (
            '<path id="p" d="M 0 0 L 10 x 20"/>',
            "a.svg: path#p: bad path data at character 12: expected a number, got 'x'",
            None,  # the L at fault: the moveto alone draws nothing
        ),
        (
            '<path d="M0 0 L1 2 3"/>',
            "a.svg: path[1]: bad path data at character 6: L takes 2 numbers per segment, got 3",
            None,
        ),
        (
            '<path d="M0 0 L1 1 L2 0 Z 3"/>',
            "a.svg: path[1]: bad path data at character 16: Z takes no numbers",
            [[0, 0], [1, 1], [2, 0]],
        ),
        (
            '<path d="M0 0 L1 1 2 0 A 1 1 0 2 0 5 5"/>',
            "a.svg: path[1]: bad path data at character 17: bad A segment: expected rx ry "
            "rotation large-arc sweep x y (flags 0 or 1)",
            [[0, 0], [1, 1], [2, 0]],
        ),
        (
            '<path d="M0 0 L1 1 2 0 L 1e999 0"/>',
            "a.svg: path[1]: bad path data at character 17: 1e999 is not a finite number",
            [[0, 0], [1, 1], [2, 0]],
        ),
        (
            '<g id="layer"><polyline transform="perspective(2)" points="0,0 1,1 2,0"/></g>',
            "a.svg: polyline[1]: unknown transform 'perspective(2)' (valid: matrix, translate, "
            "scale, rotate, skewX, skewY)",
            [[0, 0], [1, 1], [2, 0]],  # drawn untransformed
        ),
        (
            '<g transform="rotate(1 2)"><polyline points="0,0 1,1 2,0"/></g>',
            "a.svg: g[1]: rotate takes 1 or 3 numbers, got 2",
            [[0, 0], [1, 1], [2, 0]],
        ),
    ],
)
def test_svg_errors_a_browser_draws_past_are_warnings(body: str, warning: str, points) -> None:
    # As browsers do (SVG 2: path data drawn up to the command at fault; a transform in
    # error is no transform): breeze's network-mobile-60-hsdpa-locked.svg, openclipart's
    # baby_tux_01.svg were refused.
    suffix = (
        "; drawn up to the command at fault, as browsers draw it"
        if "path data" in warning
        else "; ignored, as browsers ignore it (drawn untransformed)"
    )
    if points is None:
        assert error("a.svg", svg(body)).endswith(
            "no polylines found (path, polyline, polygon, rect, line)"
        )
        return
    result = read("a.svg", svg(body))
    assert result.warnings == [warning + suffix]
    assert_array_equal(result.document.polylines[0].points, points)


@pytest.mark.parametrize(
    ("data", "line"),
    [
        (
            b"<svg><path d='M0 0'</svg>",
            "a.svg:1: not well-formed XML (invalid token at column 20)",
        ),
        (b"<svg>\n<g>\n</svg>", "a.svg:3: not well-formed XML (mismatched tag at column 3)"),
        (b"", "a.svg:1: not well-formed XML (no element found at column 1)"),
        (b"<svg>&nbsp;</svg>", "a.svg:1: not well-formed XML (undefined entity at column 6)"),
        (b"<html/>", "a.svg: not an SVG document (the root element is <html>)"),
        (
            b'<?xml version="1.0" encoding="nope"?><svg/>',
            "a.svg: cannot read the XML (unknown encoding: nope)",
        ),
        (
            b"<!DOCTYPE svg><svg/>",  # accepted (issue 14): nothing is read from it
            "a.svg: no polylines found (path, polyline, polygon, rect, line)",
        ),
    ],
)
def test_svg_xml_errors(data: bytes, line: str) -> None:
    assert error("a.svg", data) == f"circlesub: error: {line}"


def test_svg_billion_laughs_refused_before_it_expands(monkeypatch: pytest.MonkeyPatch) -> None:
    """Refused at the declaration of ``lol1``: not one element of the body, where
    ``&lol9;`` would expand to 3 * 10**9 characters, is parsed."""
    lol = "".join(f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, 10))
    bomb = f'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY lol0 "lol">{lol}]><svg>&lol9;</svg>'
    built = count_elements(monkeypatch)
    line = error("bomb.svg", bomb)
    assert line == "circlesub: error: bomb.svg: DTDs and entities are not accepted (safety)"
    assert built == []


@pytest.mark.parametrize("kind", ["general", "parameter"])
def test_svg_external_entity_never_read(tmp_path, kind: str) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET-42")
    uri = secret.as_uri()
    if kind == "general":
        dtd = f'<!DOCTYPE svg [<!ENTITY xxe SYSTEM "{uri}">]>'
        body = '<svg xmlns="http://www.w3.org/2000/svg"><path id="&xxe;" d="M0 0 L1 1"/></svg>'
    else:
        dtd = f'<!DOCTYPE svg [<!ENTITY % xxe SYSTEM "{uri}"> %xxe;]>'
        body = "<svg/>"
    with pytest.raises(DataError) as info:
        read("x.svg", dtd + body)
    assert "TOP-SECRET" not in info.value.line()
    assert "secret" not in info.value.line()
    assert (
        info.value.line() == "circlesub: error: x.svg: DTDs and entities are not accepted (safety)"
    )


# ---------------------------------------------------------------- JSON


def test_json_own_layout() -> None:
    data = {
        "polylines": [
            {"id": "a", "points": [[0, 0], [1, 1.5]], "closed": True, "normals": [[0, 1], [1, 0]]},
            {"points": [[0, 0], [1, 1]], "closed": None},
            {"id": "a", "points": [[2, 2], [3, 3]], "closed": False},
        ]
    }
    doc = read("a.json", json.dumps(data)).document
    assert [p.id for p in doc.polylines] == ["a", "polyline-2", "a#2"]
    assert [p.closed for p in doc.polylines] == [True, None, False]
    assert [p.where for p in doc.polylines] == [f"a.json: polylines[{i}]" for i in range(3)]
    assert_array_equal(doc.polylines[0].points, [[0, 0], [1, 1.5]])
    assert doc.polylines[0].points.dtype == np.float64
    assert_array_equal(doc.polylines[0].normals, [[0, 1], [1, 0]])
    assert doc.polylines[1].normals is None


def test_json_3d_and_bom() -> None:
    data = b'\xef\xbb\xbf{"polylines": [{"points": [[0, 0, 0], [1, 1, 1]]}]}'
    assert read("a.json", data).document.polylines[0].points.shape == (2, 3)


P = '{"polylines": [%s]}'


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ('{\n  "polylines": [\n}', "a.json:3: invalid JSON: Expecting value (column 1)"),
        ("[]", 'a.json: expected an object with "polylines" (or a GeoJSON object with "type")'),
        ('{"polylines": {}}', "a.json: polylines: expected a list of polylines, got an object"),
        ('{"polylines": [], "colour": 1}', "a.json: colour: unknown key (valid: polylines)"),
        ('{"polylines": []}', "a.json: polylines: the list is empty"),
        (P % "[]", "a.json: polylines[0]: expected an object, got an empty list"),
        (P % '{"id": "a"}', 'a.json: polylines[0]: missing key "points"'),
        (
            P % '{"points": [[0, 0]]}, {"points": [[0, 0]], "colour": 1, "width": 2}',
            "a.json: polylines[1].colour: unknown key (valid: id, points, closed, normals; "
            "also unknown: width)",
        ),
        (P % '{"points": [[0, 0]], "id": 3}', "a.json: polylines[0].id: expected a string, got 3"),
        (
            P % '{"points": [[0, 0]], "closed": "yes"}',
            'a.json: polylines[0].closed: expected true, false or null, got "yes"',
        ),
        (
            P % '{"points": {}}',
            "a.json: polylines[0].points: expected a list of [x, y] or [x, y, z], got an object",
        ),
        (P % '{"points": []}', "a.json: polylines[0].points: no points"),
        (
            P % '{"points": [[0, 0], [1]]}',
            "a.json: polylines[0].points[1]: expected [x, y] or [x, y, z], got a list of 1",
        ),
        (
            P % '{"points": [[0, 0], [1, "2"]]}',
            'a.json: polylines[0].points[1]: y is not a number: "2"',
        ),
        (
            P % '{"points": [[0, 0], [true, 2]]}',
            "a.json: polylines[0].points[1]: x is not a number: true",
        ),
        (P % '{"points": [[0, NaN]]}', "a.json: polylines[0].points[0]: y is not a finite number"),
        (
            P % '{"points": [[-Infinity, 0]]}',
            "a.json: polylines[0].points[0]: x is not a finite number",
        ),
        (
            P % '{"points": [[1e999, 0]]}',
            "a.json: polylines[0].points[0]: x is not a finite number",
        ),
        (
            P % f'{{"points": [[1{"0" * 400}, 0]]}}',
            "a.json: polylines[0].points[0]: x is not a finite number",
        ),
        (
            P % '{"points": [[0, 0], [1, 1, 1]]}',
            "a.json: polylines[0].points[1]: 3 coordinates, but the ones before have 2",
        ),
        (
            P % '{"points": [[0, 0]]}, {"points": [[0, 0, 0]]}',
            "a.json: polylines[1]: 3D points after 2D ones (2D and 3D cannot be mixed in one "
            "document)",
        ),
        (
            P % '{"points": [[0, 0], [1, 1]], "normals": [[0, 1]]}',
            "a.json: polylines[0].normals: 1 normals for 2 points",
        ),
        (
            P % '{"points": [[0, 0]], "normals": [[0, 1, 2]]}',
            "a.json: polylines[0].normals[0]: expected [nx, ny], got a list of 3",
        ),
        (
            P % '{"points": [[0, 0]], "normals": [[0, "a"]]}',
            'a.json: polylines[0].normals[0]: ny is not a number: "a"',
        ),
        ("[" * 100_000, "a.json: invalid JSON: nested too deeply"),
    ],
)
def test_json_errors(text: str, line: str) -> None:
    assert error("a.json", text) == f"circlesub: error: {line}"


def test_json_not_utf8() -> None:
    assert error("a.json", b'{"polylines":\n\xff}') == (
        "circlesub: error: a.json:2: not UTF-8 text (byte 0xff at offset 14)"
    )


# ---------------------------------------------------------------- GeoJSON


def feature(geometry: dict | None, **kw) -> dict:
    return {"type": "Feature", "geometry": geometry, "properties": kw.pop("properties", {}), **kw}


LINE = {"type": "LineString", "coordinates": [[0, 0], [1, 1]]}
SQUARE = [[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]
HOLE = [[1, 1], [2, 1], [2, 2], [1, 1]]


def test_geojson_feature_collection() -> None:
    data = {
        "type": "FeatureCollection",
        "features": [
            feature(
                {"type": "MultiLineString", "coordinates": [[[0, 0], [1, 1]], [[2, 2], [3, 3]]]},
                id=7,
                properties={"stroke": "#f00", "stroke-width": 2, "name": "x"},
            ),
            feature({"type": "Polygon", "coordinates": [SQUARE, HOLE]}, properties={"id": "sq"}),
            feature(None),
            feature(
                {
                    "type": "GeometryCollection",
                    "geometries": [{"type": "Point", "coordinates": [1, 2]}, LINE],
                }
            ),
            feature({"type": "MultiPolygon", "coordinates": [[SQUARE], [SQUARE, HOLE]]}, id="m"),
            feature({"type": "LineString", "coordinates": []}),
        ],
    }
    result = read("a.geojson", json.dumps(data))
    doc = result.document
    assert [p.id for p in doc.polylines] == [
        "7", "7#2", "sq", "sq#2", "polyline-5", "m", "m#2", "m#3",
    ]  # fmt: skip
    assert [p.closed for p in doc.polylines] == [False, False, True, True, False, True, True, True]
    assert [p.where for p in doc.polylines] == [
        "a.geojson: features[0].geometry.coordinates[0]",
        "a.geojson: features[0].geometry.coordinates[1]",
        "a.geojson: features[1].geometry.coordinates[0]",
        "a.geojson: features[1].geometry.coordinates[1]",
        "a.geojson: features[3].geometry.geometries[1].coordinates",
        "a.geojson: features[4].geometry.coordinates[0][0]",
        "a.geojson: features[4].geometry.coordinates[1][0]",
        "a.geojson: features[4].geometry.coordinates[1][1]",
    ]
    assert doc.polylines[0].style == {"stroke": "#f00", "stroke-width": "2"}
    assert_array_equal(doc.polylines[2].points, SQUARE)  # the closing position kept
    assert_array_equal(doc.polylines[3].points, HOLE)
    only = "(only LineString, MultiLineString, Polygon and MultiPolygon are read)"
    assert result.warnings == [
        f"a.geojson: skipped 1 feature without geometry {only}",
        f"a.geojson: skipped 1 Point geometry {only}",
        f"a.geojson: skipped 1 empty geometry {only}",
    ]


@pytest.mark.parametrize(
    ("obj", "ids", "shape"),
    [
        (LINE, ["polyline-1"], (2, 2)),
        ({"type": "LineString", "coordinates": [[0, 0, 1], [1, 1, 2]]}, ["polyline-1"], (2, 3)),
        (feature(LINE, id="f"), ["f"], (2, 2)),
        (feature(LINE, id="f", properties={"id": "p"}), ["p"], (2, 2)),
        (
            {"type": "GeometryCollection", "geometries": [LINE, LINE]},
            ["polyline-1", "polyline-2"],
            (2, 2),
        ),
        (
            {"type": "Polygon", "coordinates": [SQUARE[:-1]]},
            ["polyline-1"],
            (5, 2),
        ),  # closed by shapely
    ],
)
def test_geojson_variants(obj: dict, ids: list[str], shape: tuple[int, int]) -> None:
    doc = read("a.json", json.dumps(obj)).document
    assert [p.id for p in doc.polylines] == ids
    assert doc.polylines[0].points.shape == shape


@pytest.mark.parametrize(
    ("obj", "line"),
    [
        (
            {"type": "MultiPoint", "coordinates": [[1, 2]]},
            "a.geojson: no line geometry, only 1 MultiPoint geometry (circlesub reads "
            "LineString, MultiLineString, Polygon and MultiPolygon)",
        ),
        (
            {"type": "Circle"},
            'a.geojson: unknown GeoJSON type "Circle" (valid: LineString, MultiLineString, '
            "Polygon, MultiPolygon, Point, MultiPoint, GeometryCollection, Feature, "
            "FeatureCollection)",
        ),
        ({"type": "LineString"}, 'a.geojson: missing key "coordinates"'),
        (
            {
                "type": "FeatureCollection",
                "features": [feature({"type": "LineString", "coordinates": [[1, 2]]})],
            },
            "a.geojson: features[0].geometry.coordinates: 1 position, needs 2",
        ),
        (
            {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [0, 0]]]},
            "a.geojson: coordinates[0]: 3 positions, needs 4",
        ),
        (
            {"type": "LineString", "coordinates": [[0, 0], [1, None]]},
            "a.geojson: coordinates[1]: y is not a number: null",
        ),
        (
            {"type": "MultiPolygon", "coordinates": [5]},
            "a.geojson: coordinates[0]: expected a list of rings, got 5",
        ),
        (
            {"type": "FeatureCollection", "features": {}},
            "a.geojson: features: expected a list, got an object",
        ),
        (
            {"type": "FeatureCollection", "features": [3]},
            "a.geojson: features[0]: expected a GeoJSON object, got 3",
        ),
        (
            {
                "type": "GeometryCollection",
                "geometries": [
                    LINE,
                    {"type": "LineString", "coordinates": [[0, 0, 0], [1, 1, 1]]},
                ],
            },
            "a.geojson: geometries[1].coordinates: 3D points after 2D ones (2D and 3D cannot "
            "be mixed in one document)",
        ),
    ],
)
def test_geojson_errors(obj: dict, line: str) -> None:
    assert error("a.geojson", json.dumps(obj)) == f"circlesub: error: {line}"


# ---------------------------------------------------------------- never another exception


def outcome(source: str, data: bytes, **kw) -> None:
    """A Document or a DataError, nothing else."""
    try:
        result = read(source, data, **kw)
    except DataError as e:
        assert "\n" not in e.line()
        return
    assert isinstance(result.document, Document)
    for p in result.document.polylines:
        assert p.points.dtype == np.float64 and p.points.ndim == 2
        assert p.points.shape[1] in (2, 3) and len(p.points) >= 1
        assert np.isfinite(p.points).all()


@pytest.mark.parametrize("source", ["f.csv", "f.svg", "f.json"])
@settings(max_examples=examples(0.5))
@given(data=st.binary(max_size=300))
def test_arbitrary_bytes(source: str, data: bytes) -> None:
    outcome(source, data)


CSV_CHARS = 'xyzn,pol"ine#.-+e0123456789 \r\n\t'


@given(st.text(CSV_CHARS, max_size=80))
def test_arbitrary_csv_text(text: str) -> None:
    outcome("f.csv", ("x,y\n" + text).encode())
    outcome("f.csv", text.encode())


PATH_CHARS = "MmLlHhVvCcSsQqTtAaZz0123456789.,-+eE \n"


@settings(max_examples=examples(1.5))
@given(st.text(PATH_CHARS, max_size=60), st.booleans())
def test_arbitrary_path_data(d: str, flatten: bool) -> None:
    outcome(
        "f.svg", svg(f'<path d="{d}" transform="rotate(30)"/>').encode(), flatten_curves=flatten
    )


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
        st.sampled_from(["type", "coordinates", "features", "geometry", "geometries", "id",
                         "points", "closed", "normals", "properties", "polylines"]),
        inner, max_size=4),
    max_leaves=20,
)  # fmt: skip
GEO_TYPES = st.sampled_from(
    ["LineString", "MultiLineString", "Polygon", "MultiPolygon", "Feature",
     "FeatureCollection", "GeometryCollection", "Point"]
)  # fmt: skip


@settings(max_examples=examples(1.5))
@given(JSON_VALUES, GEO_TYPES)
def test_arbitrary_json_values(value, kind: str) -> None:
    outcome("f.json", json.dumps({"polylines": value}).encode())
    outcome("f.json", json.dumps({"polylines": [{"points": value}]}).encode())
    for key in ("coordinates", "features", "geometry", "geometries"):
        outcome("f.json", json.dumps({"type": kind, key: value}).encode())


def test_records_of_arrays_compare_by_identity() -> None:
    """The dataclasses that hold arrays have no generated ``__eq__``/``__hash__``: those
    would raise on the arrays (ambiguous truth value, unhashable)."""
    from circlesub.model import Polyline
    from circlesub.schemes import Batch

    points = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.2]])
    for make in (
        lambda: Batch.from_polylines([points], closed=[False]),
        lambda: Polyline("p", points.copy(), closed=False),
    ):
        one, other = make(), make()
        assert one == one and one != other
        assert len({one, other}) == 2


def test_flattened_subpaths_keep_the_end_points_the_plain_parse_reads() -> None:
    """--flatten-curves reads path data with a second parser (svg_segments): on random
    paths of every command, relative and absolute, after Z and with extra movetos, it
    gives the plain parse's subpaths, closed as they are, each with its end points (to
    the bit, in order) among the samples."""
    from circlesub.io.readers.svg_path import parse_path
    from circlesub.io.readers.svg_reader import _flattened

    rng = np.random.default_rng(26)
    arity = {"L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7}
    numbers = ["1", "-2.5", "0.3", "1e2", "7", "-0.125", ".5", "3"]
    for _ in range(500):
        d = "M0 0"
        for _ in range(int(rng.integers(1, 7))):
            letter = str(rng.choice(list(arity)))
            letter = letter.lower() if rng.random() < 0.5 else letter
            values = [str(rng.choice(numbers)) for _ in range(arity[letter.upper()])]
            if letter in "Aa":
                values[3:5] = [str(rng.choice(["0", "1"])) for _ in values[3:5]]
            d += f" {letter}{' '.join(values)}"
            if rng.random() < 0.2:
                d += str(rng.choice([" Z", " z", " M1 1", " m-1 2"]))
        plain = parse_path(d)
        flat = _flattened(d, 10**6)
        assert [c for _, c in flat] == [s.closed for s in plain], d
        for (points, _), sub in zip(flat, plain, strict=True):
            rows = iter(points.tolist())  # each end point found after the one before
            assert all(any(row == p for row in rows) for p in sub.points.tolist()), d
            assert points[0].tolist() == sub.points[0].tolist(), d
