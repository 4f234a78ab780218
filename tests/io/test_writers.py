"""circlesub.io.writers: exact output for small cases, valid XML, determinism, bulk agreement."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from circlesub.io.writers import (
    curvature_csv,
    curvature_csv_chunks,
    points_csv,
    points_json,
    svg_document,
    svg_document_pieces,
    svg_ids,
)
from circlesub.model import Canvas, Refined
from circlesub.schemes import Batch
from circlesub.schemes.testing import assert_within


def refined_of(*, points, offsets, closed, **fields) -> Refined:
    """A :class:`Refined` from its arrays (the writers' input, as the pipeline builds it)."""
    batch = Batch(np.asarray(points, float), np.asarray(offsets, np.intp), np.asarray(closed))
    return Refined(batch=batch, **fields)


SVG = "{http://www.w3.org/2000/svg}"
HEAD = (
    '<?xml version="1.0" encoding="utf-8" ?>\n'
    '<svg baseProfile="full" height="{h}" version="1.1" viewBox="{vb}" width="{w}" '
    'xmlns="http://www.w3.org/2000/svg" xmlns:ev="http://www.w3.org/2001/xml-events" '
    'xmlns:xlink="http://www.w3.org/1999/xlink">\n'
    "  <defs />\n"
)
DEFAULT = 'fill="none" id="{id}" stroke="black" stroke-linejoin="round" stroke-width="{sw}"'


def two_d() -> Refined:
    """A closed square, a styled open line with an awkward id, a lone point."""
    return refined_of(
        ids=["square", 'odd, "id"', "square"],
        points=np.array(
            [[0, 0], [2, 0], [2, 2], [0, 2], [-0.0001, 1.5], [3.25, -1e-9], [1, 1]], float
        ),
        offsets=np.array([0, 4, 6, 7]),
        closed=np.array([True, False, False]),
        is_input=np.array([1, 0, 1, 0, 1, 1, 1], bool),
        styles=[{}, {"stroke": "red", "stroke-width": "0.5", "id": "x"}, {}],
        notes=["depth 2 -- 4 points", "", ""],
    )


def three_d() -> Refined:
    return refined_of(
        ids=["a"],
        points=np.array([[0, 0, 1], [1, 2, 3.5]], float),
        offsets=np.array([0, 2]),
        closed=np.array([False]),
        is_input=np.array([True, True]),
        styles=[{}],
        canvas=Canvas(width="100mm", height="50mm", view_box="0 0 100 50"),
    )


def random_refined(n: int, m: int, d: int = 2, seed: int = 0) -> Refined:
    rng = np.random.default_rng(seed)
    offsets = np.linspace(0, n, m + 1).astype(np.intp)
    return refined_of(
        ids=[f"p,{k}" for k in range(m)],
        points=rng.normal(size=(n, d)) * 10.0 ** rng.integers(-3, 6, size=(n, 1)),
        offsets=offsets,
        closed=rng.random(m) < 0.5,
        is_input=rng.random(n) < 0.2,
        styles=[{}] * m,
        notes=[""] * m,
    )


# --------------------------------------------------------------------------- goldens


def test_svg_2d_golden() -> None:
    expected = (
        HEAD.format(h="520.3", w="800", vb="-0.1626 -0.1625 3.5751 2.325")
        + "  <!-- depth 2 - - 4 points -->\n"
        '  <path d="M 0.00,0.00 L 2.00,0.00 2.00,2.00 0.00,2.00 Z" '
        + DEFAULT.format(id="square", sw="0.00954")
        + " />\n"
        '  <path d="M 0.00,1.50 L 3.25,0.00" id="odd___id_" stroke="red" stroke-width="0.5" />\n'
        '  <path d="M 1.00,1.00" ' + DEFAULT.format(id="square-2", sw="0.00954") + " />\n"
        "</svg>\n"
    )
    assert svg_document(two_d(), 2) == expected.encode()


def test_svg_3d_canvas_kept_golden() -> None:
    expected = (
        HEAD.format(h="50mm", w="100mm", vb="0 0 100 50")
        + '  <path d="M 0.0,0.0 L 1.0,2.0" '
        + DEFAULT.format(id="a", sw="0.00559")
        + " />\n</svg>\n"
    )
    assert svg_document(three_d(), 1) == expected.encode()


def test_points_csv_golden() -> None:
    assert points_csv(two_d(), 2).decode() == (
        "polyline,index,x,y\n"
        "square,0,0.00,0.00\n"
        "square,1,2.00,0.00\n"
        "square,2,2.00,2.00\n"
        "square,3,0.00,2.00\n"
        '"odd, ""id""",0,0.00,1.50\n'
        '"odd, ""id""",1,3.25,0.00\n'
        "square,0,1.00,1.00\n"
    )
    assert (
        points_csv(three_d(), 1).decode()
        == "polyline,index,x,y,z\na,0,0.0,0.0,1.0\na,1,1.0,2.0,3.5\n"
    )


def test_points_json_golden() -> None:
    assert points_json(two_d(), 2).decode() == (
        "{\n"
        '  "polylines": [\n'
        '    {"id": "square", "closed": true, "points": '
        "[[0.00, 0.00], [2.00, 0.00], [2.00, 2.00], [0.00, 2.00]]},\n"
        '    {"id": "odd, \\"id\\"", "closed": false, "points": [[0.00, 1.50], [3.25, 0.00]]},\n'
        '    {"id": "square", "closed": false, "points": [[1.00, 1.00]]}\n'
        "  ]\n"
        "}\n"
    )
    assert points_json(three_d(), 1).decode() == (
        '{\n  "polylines": [\n'
        '    {"id": "a", "closed": false, "points": [[0.0, 0.0, 1.0], [1.0, 2.0, 3.5]]}\n'
        "  ]\n}\n"
    )


def test_curvature_csv_golden() -> None:
    s = np.array([0, 2, 4, 6, 0, 3.5, 0])
    kappa = np.array([0.5, 0.5, 0.5, 0.5, np.nan, 0, -0.25])
    assert curvature_csv(two_d(), s, kappa, 3).decode() == (
        "polyline,index,s,x,y,curvature,radius,is_input\n"
        "square,0,0.000,0.000,0.000,0.500,2.000,1\n"
        "square,1,2.000,2.000,0.000,0.500,2.000,0\n"
        "square,2,4.000,2.000,2.000,0.500,2.000,1\n"
        "square,3,6.000,0.000,2.000,0.500,2.000,0\n"
        '"odd, ""id""",0,0.000,0.000,1.500,,,1\n'
        '"odd, ""id""",1,3.500,3.250,0.000,0.000,,1\n'
        "square,0,0.000,1.000,1.000,-0.250,4.000,1\n"
    )
    assert curvature_csv(three_d(), np.array([0, 2.5]), np.full(2, np.nan), 1).decode() == (
        "polyline,index,s,x,y,z,curvature,radius,is_input\n"
        "a,0,0.0,0.0,0.0,1.0,,,1\n"
        "a,1,2.5,1.0,2.0,3.5,,,1\n"
    )


def test_curvature_chunks_are_checked_at_once_and_formatted_when_taken(monkeypatch) -> None:
    s = np.array([0, 2, 4, 6, 0, 3.5, 0])
    kappa = np.array([0.5, 0.5, 0.5, 0.5, np.nan, 0, -0.25])
    with pytest.raises(ValueError, match="s and kappa"):
        curvature_csv_chunks(two_d(), s[:3], kappa, 3)  # before any formatting
    calls = []
    monkeypatch.setattr("circlesub.io.numfmt._Rows._chunk", lambda *a: calls.append(a))
    curvature_csv_chunks(two_d(), s, kappa, 3)
    assert calls == []  # nothing formatted until the chunks are taken


def test_svg_pieces_join_to_the_document_and_keep_the_path_data_uncopied() -> None:
    refined = random_refined(500, 7)
    pieces = svg_document_pieces(refined, 3)
    assert b"".join(pieces) == svg_document(refined, 3)
    views = [p for p in pieces if isinstance(p, memoryview)]
    assert len(views) == len(refined.ids) and len({id(v.obj) for v in views}) == 1


def test_radius_of_tiny_curvature_is_empty() -> None:
    refined = three_d()
    text = curvature_csv(refined, np.zeros(2), np.array([1e-320, -4.0]), 2).decode()
    assert text.splitlines()[1:] == [
        "a,0,0.00,0.00,0.00,1.00,0.00,,1",
        "a,1,0.00,1.00,2.00,3.50,-4.00,0.25,1",
    ]


# --------------------------------------------------------------------------- SVG


def test_svg_parses_one_path_per_polyline() -> None:
    refined = random_refined(500, 7)
    root = ET.fromstring(svg_document(refined, 3))
    assert root.tag == f"{SVG}svg"
    paths = root.findall(f"{SVG}path")
    assert len(paths) == 7
    ids = [p.get("id") for p in paths]
    assert len(set(ids)) == 7
    for path, closed, count in zip(
        paths, refined.closed.tolist(), np.diff(refined.offsets).tolist(), strict=True
    ):
        d = path.get("d", "")
        assert d.startswith("M ")
        assert d.endswith(" Z") == closed
        assert d.count(",") == count


def test_svg_ids_xml_safe_and_unique() -> None:
    assert svg_ids(["a", "a", "a-2", "", "1st", "x y<z>&", "ünï", "-dash"]) == [
        "a",
        "a-3",
        "a-2",
        "polyline-4",
        "_1st",
        "x_y_z__",
        "ünï",
        "_-dash",
    ]


def test_svg_hostile_text_is_escaped() -> None:
    refined = dataclasses.replace(three_d(), ids=['<a href="x">&'])
    refined = dataclasses.replace(
        refined,
        styles=[
            {
                "stroke": 'url("#g")&<',
                "bad name": "x",
                "d": "M 0,0",
                "fill\x00": "x",
                "inkscape:label": "x",
                "xlink:title": "t",
            }
        ],
    )
    refined = dataclasses.replace(refined, notes=["bell \x07 and -- dashes -"])
    text = svg_document(refined, 1).decode()
    root = ET.fromstring(text)  # well-formed
    (path,) = root.findall(f"{SVG}path")
    assert path.get("stroke") == 'url("#g")&<'
    assert path.get("d") == "M 0.0,0.0 L 1.0,2.0"
    assert sorted(path.keys()) == ["d", "id", "stroke", "{http://www.w3.org/1999/xlink}title"]
    assert "<!-- bell \ufffd and - - dashes - -->" in text


def test_svg_fitted_viewbox_contains_data() -> None:
    refined = random_refined(1000, 3, seed=3)
    root = ET.fromstring(svg_document(refined, 6))
    x0, y0, w, h = (float(v) for v in root.get("viewBox", "").split())
    xy = refined.points[:, :2]
    assert x0 < xy[:, 0].min() and x0 + w > xy[:, 0].max()
    assert y0 < xy[:, 1].min() and y0 + h > xy[:, 1].max()
    width, height = float(root.get("width", "")), float(root.get("height", ""))
    assert max(width, height) == 800  # display size in px, the viewBox in data units
    # The shorter display side has 4 significant digits (5e-4 relative at most), the
    # viewBox sides 5 or more (5e-5 each): their ratios agree to 6e-4.
    assert width / height == pytest.approx(w / h, rel=6.1e-4, abs=0)


def test_svg_empty_and_single_point() -> None:
    empty = refined_of(
        ids=[],
        points=np.zeros((0, 2)),
        offsets=np.array([0]),
        closed=np.zeros(0, bool),
        is_input=np.zeros(0, bool),
        styles=[],
    )
    root = ET.fromstring(svg_document(empty, 3))
    assert root.findall(f"{SVG}path") == []
    assert root.get("viewBox") == "-1 -1 2 2"
    assert points_csv(empty, 3).decode() == "polyline,index,x,y\n"
    assert points_json(empty, 3).decode() == '{\n  "polylines": []\n}\n'


# --------------------------------------------------------------------------- all writers


def all_outputs(refined: Refined, precision: int) -> list[bytes]:
    n = refined.points.shape[0]
    s = np.linspace(0, 1, n)
    kappa = np.where(np.arange(n) % 5 == 0, np.nan, np.cos(np.arange(n)))
    return [
        svg_document(refined, precision),
        points_csv(refined, precision),
        points_json(refined, precision),
        curvature_csv(refined, s, kappa, precision),
    ]


def test_deterministic_and_line_ends() -> None:
    first = all_outputs(random_refined(2000, 5, d=3), 4)
    again = all_outputs(random_refined(2000, 5, d=3), 4)
    assert first == again
    for data in first:
        assert isinstance(data, bytes)
        assert b"\r" not in data
        assert data.endswith(b"\n") and not data.endswith(b"\n\n")


def test_bulk_csv_matches_python_formatting() -> None:
    refined = random_refined(3000, 4, d=3, seed=9)
    rows = list(csv.reader(io.StringIO(points_csv(refined, 5).decode())))
    assert rows[0] == ["polyline", "index", "x", "y", "z"]
    expected = []
    for k, pid in enumerate(refined.ids):
        for i, point in enumerate(refined.points[refined.offsets[k] : refined.offsets[k + 1]]):
            expected.append([pid, str(i), *(f"{v:z.5f}" for v in point.tolist())])
    assert rows[1:] == expected


def test_json_parses() -> None:
    refined = random_refined(300, 3, seed=2)
    data = json.loads(points_json(refined, 12).decode())
    assert [p["id"] for p in data["polylines"]] == refined.ids
    assert [p["closed"] for p in data["polylines"]] == refined.closed.tolist()
    got = np.array([pt for p in data["polylines"] for pt in p["points"]])
    # 12 decimals: within half a unit of the last, and the read back rounds by half
    # an ulp (from 4096 to 8192 that is 9.5e-13 in all; above, the digits round-trip).
    assert_within(got, refined.points, 0.5e-12 + 0.5 * np.spacing(np.abs(refined.points)))
    assert list(data["polylines"][0]) == ["id", "closed", "points"]


def test_bad_input_refused() -> None:
    refined = two_d()
    with pytest.raises(ValueError, match="precision"):
        points_csv(refined, 13)
    with pytest.raises(ValueError, match="s and kappa"):
        curvature_csv(refined, np.zeros(3), np.zeros(7), 3)
    batch = refined.batch
    refined = dataclasses.replace(
        refined, batch=Batch(batch.points, np.array([0, 4, 6, 8]), batch.closed)
    )
    with pytest.raises(ValueError, match="offsets"):
        svg_document(refined, 3)
    refined = two_d()
    refined.points[0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        points_json(refined, 3)


def test_index_column_from_a_table_or_formatted_alike(monkeypatch) -> None:
    """Short polylines write their index from a table of texts, long ones format it:
    the same bytes either way, in both CSV writers."""
    refined = random_refined(3000, 4, seed=3)
    s, kappa = np.arange(3000.0), np.linspace(-1, 1, 3000)
    table = curvature_csv(refined, s, kappa, 4), points_csv(refined, 4)
    monkeypatch.setattr("circlesub.io.writers.INDEX_TABLE", 10)
    assert (curvature_csv(refined, s, kappa, 4), points_csv(refined, 4)) == table
    rows = table[1].decode().splitlines()[1:]
    assert [int(r.rsplit(",", 3)[1]) for r in rows[748:752]] == [748, 749, 0, 1]
