"""circlesub.io.geomdiff and ``circlesub diff A B``: outputs compared as geometry, element by
element, numbers within --atol, everything else exactly."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from click.testing import CliRunner

from circlesub.errors import ConfigError, DataError
from circlesub.io import geomdiff
from circlesub.io.geomdiff import change, compare, compare_csv, compare_json, compare_svg
from circlesub.main import cli

CIRCLE = "x,y\n1,0\n0,1\n-1,0\n0,-1\n"
NAMES = ("a", "b")
# The perturbations below move a number written with 6 decimals by SHIFT; its change, as
# computed from the two parsed decimals, is SHIFT within a few ulps of 1 (< 1e-15), so
# --atol 10 * SHIFT passes it and --atol SHIFT / 10 does not, with room to spare.
SHIFT = 3e-7


def refined(tmp_path: Path, fmt: str, *args: str) -> bytes:
    source = tmp_path / "circle.csv"
    source.write_text(CIRCLE)
    out = tmp_path / f"out.{fmt}"
    done = CliRunner().invoke(cli, ["refine", str(source), "--closed", "-o", str(out), *args])
    assert done.exit_code == 0, done.output
    return out.read_bytes()


def nudged(data: bytes, old: bytes = b"0.707107", new: bytes = b"0.7071073") -> bytes:
    """``data`` with the first ``old`` number replaced (moved by :data:`SHIFT`)."""
    assert old in data
    return data.replace(old, new, 1)


# ----------------------------------------------------------------------------- numbers


def test_change_of_numbers_and_of_non_finite_ones():
    assert change(1.0, 1.5) == 0.5
    assert change(math.nan, math.nan) == 0.0
    assert change(math.inf, math.inf) == 0.0
    assert change(math.inf, -math.inf) == math.inf
    assert change(1.0, math.nan) == math.inf


def test_split_numbers_takes_separators_as_one():
    between, numbers = geomdiff.split_numbers("M 1,2 L3-4e-1 .5.5Z")
    assert numbers == [1, 2, 3, -0.4, 0.5, 0.5]
    assert between == geomdiff.split_numbers("M1 2L 3 -0.4, 0.5 0.5 Z")[0]


# ----------------------------------------------------------------------------- SVG


def test_svg_within_and_beyond_atol(tmp_path: Path):
    a = refined(tmp_path, "svg", "--depth", "3")
    b = nudged(a)
    same = compare_svg(a, b, 10 * SHIFT, NAMES)
    assert same.same and same.unit == "elements" and same.compared == 3  # svg, defs, path
    assert same.largest == pytest.approx(SHIFT, abs=1e-15)
    beyond = compare_svg(a, b, SHIFT / 10, NAMES)
    assert [d.line() for d in beyond.differences] == [
        "path#polyline-1 (line 4): d: largest change 3e-07 (number 9 of 64)"
    ]
    assert beyond.differences[0].change == pytest.approx(SHIFT, abs=1e-15)
    assert compare_svg(a, a, 0.0, NAMES).largest == 0.0


def test_svg_numbers_compare_as_numbers_and_separators_as_one():
    a = b'<svg viewBox="0 0 10 10"><path id="p" d="M 1.000000,0.000000 L 2,3 Z"/></svg>'
    b = b'<svg viewBox="0,0,10,10"><path id="p" d="M1 0L2.0 3.0z"/></svg>'
    found = compare_svg(a, b, 0.0, NAMES)
    assert [d.line() for d in found.differences] == [
        "path#p (line 1): d: 'Z' in a, 'z' in b (after number 4 of 4)"  # the text exactly
    ]
    b = b.replace(b"z", b"Z")
    assert compare_svg(a, b, 0.0, NAMES).same


def test_svg_structure_text_and_other_attributes_exactly():
    a = (
        b'<svg xmlns="http://www.w3.org/2000/svg">\n'
        b'<path id="p" d="M0 0L1 1" stroke="red" stroke-opacity="0.5"/>\n'
        b'<g><path d="M0 0L1 1"/></g>\n'
        b'<text x="1">hi</text>\n'
        b"<!-- circlesub: depth auto reached 3 -->\n"
        b"</svg>"
    )
    b = (
        b'<svg xmlns="http://www.w3.org/2000/svg">\n'
        b'<path id="p" d="M0 0L1 1 2 2" stroke="blue" stroke-opacity="0.5000001"/>\n'
        b'<g><circle r="1"/></g>\n'
        b'<text x="1" class="c">ho</text>\n'
        b"<!-- another comment, not compared -->\n"
        b"</svg>"
    )
    found = compare_svg(a, b, 0.5, NAMES)
    assert [d.line() for d in found.differences] == [
        "path#p (line 2): d: 4 numbers in a, 6 in b; stroke: 'red' in a, 'blue' in b; "
        "stroke-opacity: '0.5' in a, '0.5000001' in b",
        "svg > g[1] > path[1] (line 3): <path> in a, <circle> in b",  # in one place: paired
        "svg > text[1] (line 4): attribute 'class' only in b; text: 'hi' in a, 'ho' in b",
    ]


def test_svg_an_element_added_is_named_once_not_every_one_after_it():
    paths = [f'<path id="p{k}" d="M0 0L{k} 1"/>' for k in range(5)]
    a = ("<svg>" + "".join(paths) + "</svg>").encode()
    b = "<svg>" + "".join([*paths[:2], '<path id="new" d="M0 0"/>', *paths[2:]]) + "</svg>"
    found = compare_svg(a, b.encode(), 0.0, NAMES)
    assert [d.line() for d in found.differences] == ["path#new (line 1 of b): only in b"]
    assert found.compared == 7  # svg, the 5 pairs, the new one


def test_svg_a_tag_that_differs_is_not_compared_below():
    a, b = b"<svg><g><path d='M0 0'/></g></svg>", b"<svg><a><b/></a></svg>"
    found = compare_svg(a, b, 0, NAMES)
    assert [d.line() for d in found.differences] == ["svg > g[1] (line 1): <g> in a, <a> in b"]
    found = compare_svg(a, b"<svg><a><b/></a><a/></svg>", 0, NAMES)  # not in one place
    assert [d.line() for d in found.differences] == [
        "svg > g[1] (line 1): only in a (with 1 element below it)",
        "svg > a[1] (line 1 of b): only in b (with 1 element below it)",
        "svg > a[2] (line 1 of b): only in b",
    ]


def test_svg_that_is_not_xml_is_named_with_its_line():
    with pytest.raises(DataError) as caught:
        compare_svg(b"<svg>\n<path></svg>", b"<svg/>", 0.0, NAMES)
    assert caught.value.where == "a:2"


# ----------------------------------------------------------------------------- CSV


def test_csv_by_polyline_within_and_beyond_atol(tmp_path: Path):
    a = refined(tmp_path, "csv", "--depth", "2")
    b = nudged(a)
    assert compare_csv(a, b, 10 * SHIFT, NAMES).same
    found = compare_csv(a, b, SHIFT / 10, NAMES)
    assert found.unit == "polylines" and found.compared == 1
    assert [d.line() for d in found.differences] == [
        "polyline 'polyline-1' (lines 2-17): largest change 3e-07 in x (line 4)"
    ]


def test_csv_cells_ids_rows_and_header():
    a = b"polyline,x,curvature\n1,0.5,\n1,0.6,2\n2,0,1\n"
    b = b"polyline,x,curvature\n1.0,0.5,\n1.0,0.6,\n3,0,1\n"
    found = compare_csv(a, b, 1.0, NAMES)
    assert [d.line() for d in found.differences] == [  # ids compare exactly: '1' is not '1.0'
        "polyline '1' (lines 2-3): polyline (line 2): '1' in a, '1.0' in b; polyline (line 3): "
        "'1' in a, '1.0' in b; curvature (line 3): '2' in a, '' in b",
        "polyline '2' (line 4): polyline (line 4): '2' in a, '3' in b",
    ]
    found = compare_csv(a, b"polyline,x,curvature\n1.0,0.5,\n", 1.0, NAMES)
    assert [d.line() for d in found.differences] == [
        "polyline '1' (lines 2-3): only in a",
        "polyline '2' (line 4): only in a",
        "polyline '1.0' (line 2 of b): only in b",
    ]
    b = b"polyline,x,curvature\n1,0.5,\n1,0.6,\n"
    assert [d.line() for d in compare_csv(a, b, 1.0, NAMES).differences] == [
        "polyline '1' (lines 2-3): curvature (line 3): '2' in a, '' in b",
        "polyline '2' (line 4): only in a",
    ]
    header = compare_csv(a, b"polyline,x,y\n", 0.0, NAMES)
    assert [d.line() for d in header.differences] == [
        "header (line 1): 'polyline,x,curvature' in a, 'polyline,x,y' in b"
    ]
    rows = compare_csv(a, a.replace(b"1,0.6,2\n", b""), 0.0, NAMES)
    assert [d.line() for d in rows.differences] == [
        "polyline '1' (lines 2-3): 2 rows in a, 1 in b"
    ]


def test_csv_without_polyline_column_goes_row_by_row():
    found = compare_csv(b"x,y\n0,0\n1,1\n", b"x,y\n0,0\n1,1.5\n", 0.1, NAMES)
    assert found.unit == "rows" and found.compared == 2
    assert [d.line() for d in found.differences] == [
        "row (line 3): largest change 0.5 in y (line 3)"
    ]


# ----------------------------------------------------------------------------- JSON


def test_json_within_and_beyond_atol(tmp_path: Path):
    a = refined(tmp_path, "json", "--depth", "2")
    b = nudged(a)
    assert compare_json(a, b, 10 * SHIFT, NAMES).same
    found = compare_json(a, b, SHIFT / 10, NAMES)
    assert [d.line() for d in found.differences] == [
        "polylines[0] (id 'polyline-1'): largest change 3e-07 at points[2][0]"
    ]
    assert found.compared == 1


def test_json_structure_and_values():
    a = {
        "polylines": [
            {"id": "a", "closed": True, "points": [[0, 0], [1, 1]]},
            {"id": "b", "points": [[0, 0]]},
        ],
        "version": 1,
    }
    b = {
        "polylines": [
            {"id": "a", "closed": 1, "points": [[0, 0], [1, 2]], "extra": None},
            {"id": "b", "points": [[0, 0], [1, 1]]},
        ],
        "version": 2,
    }
    found = compare_json(json.dumps(a).encode(), json.dumps(b).encode(), 0.5, NAMES)
    assert [d.line() for d in found.differences] == [
        "polylines[0] (id 'a'): largest change 1 at points[1][1]; key 'extra' only in b; "
        "closed: true in a, 1 in b",
        "polylines[1] (id 'b'): points: 1 items in a, 2 in b",
        "version: largest change 1 at version",
    ]


def test_json_that_is_not_json_is_named_with_its_line():
    with pytest.raises(DataError) as caught:
        compare_json(b'{\n"a": [1,\n}', b"{}", 0.0, NAMES)
    assert caught.value.where == "a:3"


# ----------------------------------------------------------------------------- formats


def test_format_from_the_extension_else_sniffed():
    assert geomdiff.format_of("x.geojson", b"") == "json"
    assert geomdiff.format_of("-", b"\xef\xbb\xbf <svg/>") == "svg"
    assert geomdiff.format_of("-", b"[1]") == "json"
    assert geomdiff.format_of("-", b"x,y\n") == "csv"
    with pytest.raises(ConfigError, match=r"a\.svg is SVG and b\.csv is CSV"):
        compare(b"<svg/>", b"x\n", 0.0, ("a.svg", "b.csv"))
    with pytest.raises(ConfigError, match="finite number"):
        compare(b"x\n", b"x\n", -1.0)


# ----------------------------------------------------------------------------- command


def test_diff_command_exit_codes_and_lines(tmp_path: Path):
    a = tmp_path / "a.svg"
    a.write_bytes(refined(tmp_path, "svg", "--depth", "3"))
    b = tmp_path / "b.svg"
    b.write_bytes(nudged(a.read_bytes()))
    runner = CliRunner()
    done = runner.invoke(cli, ["diff", str(a), str(b), "--atol", str(10 * SHIFT)])
    assert (done.exit_code, done.stdout) == (0, "")
    assert done.stderr == (
        "circlesub: diff: the same within --atol 3e-06 (3 elements; largest change 3e-07)\n"
    )
    done = runner.invoke(cli, ["diff", str(a), str(b)])
    assert done.exit_code == 3
    assert done.stdout == "path#polyline-1 (line 4): d: largest change 3e-07 (number 9 of 64)\n"
    assert done.stderr == (
        "circlesub: diff: 1 of 3 elements differ beyond --atol 0 (largest change 3e-07)\n"
    )
    done = runner.invoke(cli, ["diff", str(a), str(b), "-q"])
    assert done.exit_code == 3 and done.stdout == ""
    done = runner.invoke(cli, ["diff", "-", str(b), "--atol", "1e-6"], input=a.read_bytes())
    assert done.exit_code == 0, done.output


@pytest.mark.parametrize(
    ("args", "code", "message"),
    [
        (["nope.svg", "{a}"], 1, "circlesub: error: nope.svg: cannot read input"),
        (["{a}", "{bad}"], 1, "circlesub: error: {bad}:1: not well-formed XML"),
        (["-", "-"], 2, "circlesub: error: B: stdin ('-') can be read only once"),
        (["{a}", "{a}", "--atol", "-1"], 2, "circlesub: error: --atol: must be a finite"),
        (["{a}", "{a}", "--atol", "nan"], 2, "circlesub: error: --atol: must be a finite"),
        (["{a}", "{csv}"], 2, "circlesub: error: {a} is SVG and {csv} is CSV"),
        (["{a}"], 2, "circlesub: error: B: missing argument"),
    ],
)
def test_diff_command_errors(tmp_path: Path, args: list[str], code: int, message: str):
    paths = {"a": tmp_path / "a.svg", "bad": tmp_path / "bad.svg", "csv": tmp_path / "c.csv"}
    paths["a"].write_bytes(b"<svg/>")
    paths["bad"].write_bytes(b"<svg")
    paths["csv"].write_bytes(b"x,y\n")
    given = [a.format(**paths) for a in args]
    done = CliRunner().invoke(cli, ["diff", *given])
    assert done.exit_code == code, done.output
    assert done.stderr.startswith(message.format(**paths)), done.stderr
