"""GeoJSON output (circlesub.io.geojson, RFC 7946): GeoJSON refined and written back is
the same features (count, order, ids, properties, holes as holes, valid polygons) read by
shapely; rings closed and wound by the right-hand rule; other inputs one feature per
polyline; the same bytes each run.

The fixture ``fixtures/geojson-holes/input.geojson`` is hand-made: a rough outline of
South Africa with Lesotho as its hole, typed from memory (a few dozen vertices, not
survey data), wound against the right-hand rule on purpose, with a river, islands (a
MultiPolygon, one island with a lake), roads, a GeometryCollection with a Point and a
null geometry. ``fixtures/geojson/`` is the older golden case's input.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from click.testing import CliRunner
from shapely.geometry import shape

from circlesub.io.geojson import signed_area
from circlesub.io.readers.svg_segments import FLATTEN_TOLERANCE
from circlesub.main import cli

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
HOLES = FIXTURES / "geojson-holes"


def run(*args: str, stdin: str | None = None):
    return CliRunner().invoke(cli, list(args), input=stdin)


def refined(tmp_path: Path, source: Path, *extra: str) -> dict:
    out = tmp_path / "out.geojson"
    result = run("refine", str(source), *extra, "-o", str(out))
    assert result.exit_code == 0, result.output
    return json.loads(out.read_text(encoding="utf-8"))


def rings(geometry: dict) -> list[tuple[list, bool]]:
    """(ring, is exterior) of every polygon of a geometry."""
    kind, coords = geometry["type"], geometry["coordinates"]
    polygons = [coords] if kind == "Polygon" else coords if kind == "MultiPolygon" else []
    return [(ring, j == 0) for poly in polygons for j, ring in enumerate(poly)]


@pytest.mark.parametrize(
    "case", ["geojson-holes", "geojson"], ids=["hand-made-holes", "golden-case"]
)
def test_features_come_back_as_they_were(case: str, tmp_path: Path) -> None:
    source = FIXTURES / case / "input.geojson"
    given = json.loads(source.read_text(encoding="utf-8"))
    out = refined(tmp_path, source, "-c", str(FIXTURES / case / "config.yaml"))
    assert out["type"] == "FeatureCollection"
    assert len(out["features"]) == len(given["features"])
    for before, after in zip(given["features"], out["features"], strict=True):
        assert after["type"] == "Feature"
        assert after.get("id") == before.get("id")
        assert ("id" in after) == ("id" in before)
        assert after["properties"] == before["properties"]
        if before["geometry"] is None:
            assert after["geometry"] is None
            continue
        geometry_b, geometry_a = before["geometry"], after["geometry"]
        assert geometry_a["type"] == geometry_b["type"]
        if geometry_b["type"] == "GeometryCollection":
            members = zip(geometry_b["geometries"], geometry_a["geometries"], strict=True)
            for member_b, member_a in members:
                assert member_a["type"] == member_b["type"]
                if member_b["type"] == "Point":
                    assert member_a == member_b  # not refined: as it was
            continue
        a, b = shape(geometry_a), shape(geometry_b)
        assert a.is_valid, shapely.is_valid_reason(a)
        if geometry_b["type"] in ("Polygon", "MultiPolygon"):
            parts_a = list(getattr(a, "geoms", [a]))
            parts_b = list(getattr(b, "geoms", [b]))
            assert [len(p.interiors) for p in parts_a] == [len(p.interiors) for p in parts_b]
            for pa, pb in zip(parts_a, parts_b, strict=True):
                # holes as holes: each refined hole lies inside its refined exterior
                # and inside the input's hole's neighbourhood, not elsewhere
                for hole_a, hole_b in zip(pa.interiors, pb.interiors, strict=True):
                    assert shapely.Polygon(pa.exterior).contains(shapely.Polygon(hole_a))
                    assert shapely.Polygon(hole_b).intersects(shapely.Polygon(hole_a))
                assert pa.area > 0


def test_rings_are_closed_and_wound_by_the_right_hand_rule(tmp_path: Path) -> None:
    given = json.loads((HOLES / "input.geojson").read_text(encoding="utf-8"))
    (za,) = (f for f in given["features"] if f.get("id") == "ZA")
    # the input is wound the wrong way: the output must turn it
    assert [signed_area(np.array(r)) > 0 for r, _ in rings(za["geometry"])] == [False, True]
    out = refined(tmp_path, HOLES / "input.geojson", "-c", str(HOLES / "config.yaml"))
    seen = 0
    for feature in out["features"]:
        if not feature["geometry"] or "coordinates" not in feature["geometry"]:
            continue
        for ring, exterior in rings(feature["geometry"]):
            assert ring[0] == ring[-1]
            assert len(ring) >= 4
            area = signed_area(np.array(ring)[:-1])
            assert (area > 0) == exterior, (feature.get("id"), exterior)
            seen += 1
    assert seen == 5  # ZA and its hole, the islands (one with a lake)


def test_a_bare_geometry_becomes_one_feature(tmp_path: Path) -> None:
    source = tmp_path / "in.geojson"
    square = [[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]
    hole = [[1, 1], [1, 3], [3, 3], [3, 1], [1, 1]]
    source.write_text(json.dumps({"type": "Polygon", "coordinates": [square, hole]}))
    out = refined(tmp_path, source, "--depth", "0", "--precision", "0")
    (feature,) = out["features"]
    assert "id" not in feature and feature["properties"] is None
    assert feature["geometry"] == {"type": "Polygon", "coordinates": [square, hole]}


def test_other_inputs_give_one_feature_per_polyline(tmp_path: Path) -> None:
    source = tmp_path / "in.csv"
    source.write_text(
        "polyline,x,y\nsquare,0,0\nsquare,2,0\nsquare,2,2\nsquare,0,2\nsquare,0,0\n"
        "line,0,3\nline,1,4\nline,3,4\n"
    )
    out = refined(tmp_path, source, "--depth", "2")
    kinds = [(f["id"], f["geometry"]["type"], f["properties"]) for f in out["features"]]
    assert kinds == [("square", "Polygon", {}), ("line", "LineString", {})]
    (ring,) = out["features"][0]["geometry"]["coordinates"]
    assert ring[0] == ring[-1]
    assert signed_area(np.array(ring)[:-1]) > 0
    assert shape(out["features"][0]["geometry"]).is_valid


def test_svg_input_is_written_y_up(tmp_path: Path) -> None:
    """SVG's y points down: written negated, so a clockwise-on-screen square is still
    a valid counter-clockwise exterior, not a mirror image."""
    source = tmp_path / "in.svg"
    source.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">'
        '<polygon id="sq" points="1,1 9,1 9,9 1,9"/></svg>'
    )
    out = refined(tmp_path, source, "--depth", "0", "--precision", "1")
    (feature,) = out["features"]
    assert feature["id"] == "sq"
    (ring,) = feature["geometry"]["coordinates"]
    assert {tuple(p) for p in ring} == {(1.0, -1.0), (9.0, -1.0), (9.0, -9.0), (1.0, -9.0)}
    assert signed_area(np.array(ring)[:-1]) > 0


def test_same_bytes_and_check(tmp_path: Path) -> None:
    out = tmp_path / "a.geojson"
    args = ["refine", str(HOLES / "input.geojson"), "-c", str(HOLES / "config.yaml")]
    assert run(*args, "-o", str(out)).exit_code == 0
    first = out.read_bytes()
    assert run(*args, "-o", str(tmp_path / "b.geojson")).exit_code == 0
    assert (tmp_path / "b.geojson").read_bytes() == first
    assert run(*args, "-o", str(out), "--check").exit_code == 0
    out.write_bytes(first.replace(b"Lesotho", b"Lesoto"))
    changed = run(*args, "-o", str(out), "--diff")
    assert changed.exit_code == 3
    assert '-{"type": "Feature", "id": "ZA"' in changed.stdout
    assert "Lesotho" in changed.stdout


def test_smooth_writes_geojson(tmp_path: Path) -> None:
    source = FIXTURES / "sketch-demo" / "input.svg"
    out = tmp_path / "s.geojson"
    result = run("smooth", str(source), "--tolerance", "3", "-o", str(out))
    assert result.exit_code == 0, result.output
    features = json.loads(out.read_text())["features"]
    assert all(shape(f["geometry"]).is_valid for f in features)
    assert len(features) == 4


@pytest.mark.parametrize("fmt", ["geojson", "dxf"])
def test_svg_curves_and_ellipses_are_drawn_not_dropped(tmp_path: Path, fmt: str) -> None:
    # Read as their end points, a curve became its chord and an ellipse was skipped:
    # a cutter got a line where the drawing has an arc, and no hole at all. Formats with
    # no curves of their own sample them (as --flatten-curves does).
    source = tmp_path / "e.svg"
    source.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 60">'
        '<ellipse id="e" cx="50" cy="30" rx="40" ry="20"/>'
        '<path id="p" d="M10 50 C 30 10 70 10 90 50"/></svg>'
    )
    out = tmp_path / f"e.{fmt}"
    result = run("refine", str(source), "-o", str(out))
    assert result.exit_code == 0, result.output
    assert "skipped" not in result.stderr
    if fmt == "dxf":
        import ezdxf

        shapes = [np.array([tuple(p)[:2] for p in e.get_points("xy")]) for e in
                  ezdxf.readfile(out).modelspace()]  # fmt: skip
    else:
        features = json.loads(out.read_text())["features"]
        shapes = [np.array(f["geometry"]["coordinates"][0] if f["geometry"]["type"] == "Polygon"
                           else f["geometry"]["coordinates"]) for f in features]  # fmt: skip
    ellipse, curve = shapes
    x, y = ellipse[:, 0] - 50, -ellipse[:, 1] - 30  # written y up
    # Its samples lie within FLATTEN_TOLERANCE of its size of it, and refining them moves
    # no point farther (the distance to first order: |F| / |grad F|).
    f = (x / 40) ** 2 + (y / 20) ** 2 - 1
    distance = np.abs(f) / np.hypot(2 * x / 40**2, 2 * y / 20**2)
    assert distance.max() <= FLATTEN_TOLERANCE * 2 * np.hypot(40, 20)
    assert len(ellipse) >= 16
    assert len(curve) > 2 and (-curve[:, 1]).min() < 50 - 1  # bends up towards its controls
