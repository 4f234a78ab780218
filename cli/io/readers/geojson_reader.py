"""GeoJSON input (RFC 7946), built into geometries with shapely (its array constructors).

- ``LineString`` -> an open polyline; ``MultiLineString`` -> one per line string;
  ``Polygon`` -> one closed polyline per ring (exterior first, then holes, the closing
  position kept as given); ``MultiPolygon`` -> the rings of each polygon.
- ``Feature`` (its id: ``properties.id``, else the feature's ``id``; its
  ``stroke``/``fill``/... properties, as in simplestyle, become the style),
  ``FeatureCollection`` and ``GeometryCollection`` are walked in order. The parts of one
  feature are ``id``, ``id#2``, ...
- ``Point`` and ``MultiPoint``, features with a null geometry and empty geometries are
  skipped with a warning per kind; input with no line geometry at all is refused.
- Positions are ``[x, y]`` or ``[x, y, z]`` (checked finite), a line string has at least
  2, a ring at least 4; unknown members are allowed (GeoJSON's foreign members).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely
import shapely.errors

from circlesub.errors import DataError
from circlesub.io.readers.base import STYLE_KEYS, IdAllocator, Limits, ReadResult, finish
from circlesub.io.readers.json_values import PackedPositions, describe, positions
from circlesub.model import Polyline

LINES = ("LineString", "MultiLineString", "Polygon", "MultiPolygon")
POINTS = ("Point", "MultiPoint")
TYPES = (*LINES, *POINTS, "GeometryCollection", "Feature", "FeatureCollection")


def read_geojson(source: str, obj: dict[str, Any], *, limits: Limits) -> ReadResult:
    """Polylines of a parsed GeoJSON object (see the module docstring).

    Parameters
    ----------
    source : str
    obj : dict
        The parsed JSON, an object with ``"type"``.
    limits : Limits

    Returns
    -------
    ReadResult
    """
    from circlesub.io.geojson import Feature, Geometry

    polylines: list[Polyline] = []
    skipped: dict[str, int] = {}
    alloc = IdAllocator()
    total = 0
    # The features as read, for GeoJSON output (circlesub.io.geojson): each node's
    # Geometry goes into its sink, its parent's list, in document order.
    features: list[Feature] = []
    top: list[Geometry | None] = []
    # (node, JSON path, feature id, feature style, sink); a stack keeps document order
    # without recursion (GeometryCollections may nest deeply).
    stack: list[tuple[Any, str, str | None, dict[str, str], list[Geometry | None]]] = [
        (obj, "", None, {}, top)
    ]
    while stack:
        node, path, fid, style, sink = stack.pop()
        where = f"{source}: {path}" if path else source
        if not isinstance(node, dict):
            raise DataError(f"expected a GeoJSON object, got {describe(node)}", where)
        kind = node.get("type")
        if kind == "FeatureCollection":
            items = _list(source, node, "features", path)
            stack.extend(
                (f, f"{_key(path, 'features')}[{i}]", None, {}, sink)
                for i, f in reversed(list(enumerate(items)))
            )
        elif kind == "Feature":
            props = node.get("properties")
            props = props if isinstance(props, dict) else {}
            fid = _id(props.get("id", node.get("id")))
            geom = node.get("geometry")
            feature = Feature(node.get("id"), "id" in node, node.get("properties"), [])
            features.append(feature)
            if geom is None:
                what = "feature without geometry"
                skipped[what] = skipped.get(what, 0) + 1
                feature.geometry.append(None)
            else:
                stack.append((geom, _key(path, "geometry"), fid, _style(props), feature.geometry))
        elif kind == "GeometryCollection":
            geoms = _list(source, node, "geometries", path)
            collection = Geometry(kind, children=[])
            sink.append(collection)
            stack.extend(
                (g, f"{_key(path, 'geometries')}[{i}]", fid, style, collection.children)
                for i, g in reversed(list(enumerate(geoms)))
            )
        elif kind in POINTS:
            skipped[f"{kind} geometry"] = skipped.get(f"{kind} geometry", 0) + 1
            sink.append(Geometry(kind, raw=node))
        elif kind in LINES:
            parts = _parts(source, node, kind, path)
            sink.append(Geometry(kind, parts=_shape(kind, node, len(polylines), len(parts))))
            if not parts:
                skipped["empty geometry"] = skipped.get("empty geometry", 0) + 1
            for points, closed, part_path in parts:
                polylines.append(
                    Polyline(
                        id=alloc.take(fid, len(polylines) + 1),
                        points=points,
                        closed=closed,
                        where=f"{source}: {part_path}",
                        style=dict(style),
                        group=fid,
                    )
                )
                total += len(points)
                limits.check_points(total, source)
        else:
            raise DataError(
                f"unknown GeoJSON type {describe(kind)} (valid: {', '.join(TYPES)})", where
            )

    warnings = [
        f"{source}: skipped {n} {_plural(what, n)} "
        f"(only {', '.join(LINES[:-1])} and {LINES[-1]} are read)"
        for what, n in skipped.items()
    ]
    read = f"circlesub reads {', '.join(LINES[:-1])} and {LINES[-1]}"
    found = [f"{n} {_plural(what, n)}" for what, n in skipped.items()]
    empty = (
        f"no line geometry, only {' and '.join(found)} ({read})"
        if found
        else f"no line geometry ({read})"
    )
    document = finish(source, polylines, limits, empty=empty)
    if top and top[0] is not None and not features:  # a bare geometry: one feature
        features.append(Feature(None, False, None, top))
    document.features = features
    return ReadResult(document, warnings)


def _shape(kind: str, node: dict[str, Any], first: int, count: int) -> list[list[int]]:
    """The polyline indices of a line geometry's parts, from ``first`` on: one list per
    line string (of one index), or per polygon (its rings, exterior first)."""
    if not count:
        return []
    if kind == "Polygon":
        return [list(range(first, first + count))]
    if kind == "MultiPolygon":
        out, k = [], first
        for poly in node["coordinates"]:
            out.append(list(range(k, k + len(poly))))
            k += len(poly)
        return [rings for rings in out if rings]
    return [[first + j] for j in range(count)]


def _parts(
    source: str, node: dict[str, Any], kind: str, path: str
) -> list[tuple[np.ndarray, bool, str]]:
    """(points, closed, JSON path) of each line or ring of one line geometry."""
    cpath = _key(path, "coordinates")
    coords: Any = node.get("coordinates")
    if not (kind == "LineString" and isinstance(coords, PackedPositions)):
        coords = _list(source, node, "coordinates", path)
    if not coords:
        return []
    # Check every position first (for messages that point at it), then build with
    # shapely's array constructors (its mapping constructor loops in Python per point).
    if kind == "LineString":
        groups = [[positions(source, coords, cpath, min_count=2)]]
        paths = [cpath]
    elif kind == "MultiLineString":
        paths = [f"{cpath}[{j}]" for j in range(len(coords))]
        groups = [
            [positions(source, c, p, min_count=2)] for c, p in zip(coords, paths, strict=True)
        ]
    elif kind == "Polygon":
        paths = [f"{cpath}[{j}]" for j in range(len(coords))]
        groups = [
            [positions(source, c, p, min_count=4) for c, p in zip(coords, paths, strict=True)]
        ]
    else:
        paths, groups = [], []
        for j, poly in enumerate(coords):
            if not isinstance(poly, list):
                raise DataError(
                    f"expected a list of rings, got {describe(poly)}", f"{source}: {cpath}[{j}]"
                )
            groups.append([])
            for r, ring in enumerate(poly):
                paths.append(f"{cpath}[{j}][{r}]")
                groups[-1].append(positions(source, ring, paths[-1], min_count=4))
    try:
        if kind in ("LineString", "MultiLineString"):
            lines: list[tuple[Any, bool]] = [(shapely.linestrings(g[0]), False) for g in groups]
        else:
            polygons: list[Any] = [
                shapely.polygons(g[0], holes=g[1:] or None) for g in groups if g
            ]
            lines = [(ring, True) for p in polygons for ring in (p.exterior, *p.interiors)]
    except (ValueError, TypeError, shapely.errors.ShapelyError) as e:
        raise DataError(f"invalid {kind} ({e})", f"{source}: {path or kind}") from None
    if len(lines) != len(paths):  # shapely dropped or added a part: not expected
        raise DataError(f"invalid {kind} (parts do not match)", f"{source}: {path or kind}")
    return [
        (shapely.get_coordinates(g, include_z=g.has_z), closed, p)
        for (g, closed), p in zip(lines, paths, strict=True)
    ]


def _list(source: str, node: dict[str, Any], key: str, path: str) -> list[Any]:
    """``node[key]``, which must be a list."""
    if key not in node:
        raise DataError(f'missing key "{key}"', f"{source}: {path}" if path else source)
    value = node[key]
    if not isinstance(value, list):
        raise DataError(f"expected a list, got {describe(value)}", f"{source}: {_key(path, key)}")
    return value


def _key(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _id(value: Any) -> str | None:
    """A feature id as text (GeoJSON allows strings and numbers)."""
    if isinstance(value, str):
        return value
    if isinstance(value, int | float) and not isinstance(value, bool):
        return str(value)
    return None


def _style(props: dict[str, Any]) -> dict[str, str]:
    """The style properties of a feature (simplestyle's stroke, fill, ...), as text."""
    return {
        k: str(v)
        for k in STYLE_KEYS
        if isinstance(v := props.get(k), str | int | float) and not isinstance(v, bool)
    }


def _plural(what: str, n: int) -> str:
    if n == 1:
        return what
    head, sep, tail = what.partition(" ")
    if what.endswith("geometry"):
        return what[: -len("geometry")] + "geometries"
    return f"{head}s{sep}{tail}"
