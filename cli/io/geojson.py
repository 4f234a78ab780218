"""GeoJSON output (RFC 7946): a FeatureCollection of the refined lines and polygons.

- GeoJSON input comes back feature by feature, in its order: each feature's ``id`` and
  ``properties`` as read (re-serialised, key order kept), its geometry of the type it
  had (``LineString``, ``MultiLineString``, ``Polygon``, ``MultiPolygon``; a
  ``GeometryCollection`` with its members; ``Point``/``MultiPoint`` members and null
  geometries as they were), each line or ring refined; a polygon's rings stay its
  exterior and its holes. A bare geometry becomes one feature (``properties: null``).
  Foreign members and ``bbox`` (no longer true once refined) are left out.
- Other input (CSV, SVG, circlesub JSON): one feature per polyline, ``id`` the polyline's
  id, ``properties`` ``{}``, a ``Polygon`` when it is closed, else a ``LineString``.
  SVG's y points down: its y is negated, as for DXF, so that the drawing is not mirrored.

Rings are closed (the first position repeated at the end) and wound by the right-hand
rule (RFC 7946, 3.1.6): an exterior counter-clockwise, a hole clockwise, by the sign of
the shoelace area (sums in a fixed order: no trigonometry). Numbers are those of the
other text writers (:mod:`circlesub.io.numfmt`, ``precision`` decimals); one feature a
line, so the same input gives the same bytes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from circlesub.errors import DataError
from circlesub.io.numfmt import check_precision, format_fixed_list

if TYPE_CHECKING:
    from circlesub.model import Document, Refined

__all__ = ["Feature", "Geometry", "geojson_document", "signed_area"]


@dataclass
class Geometry:
    """One geometry of a GeoJSON input, its lines and rings as polyline indices.

    Attributes
    ----------
    kind : str
        The GeoJSON type.
    parts : list of list of int
        Line types: per line string its polyline, per polygon its rings' (exterior first).
    children : list of Geometry
        A ``GeometryCollection``'s members.
    raw : dict or None
        A ``Point``/``MultiPoint`` as read, written back as it was.
    """

    kind: str
    parts: list[list[int]] = field(default_factory=list)
    children: list[Geometry | None] = field(default_factory=list)
    raw: dict[str, Any] | None = None


@dataclass
class Feature:
    """One feature of a GeoJSON input: its ``id`` (and whether it had one), its
    ``properties`` as read, and its geometry (a one-item list; ``[None]`` for null)."""

    id: Any
    has_id: bool
    properties: Any
    geometry: list[Geometry | None]


def signed_area(xy: NDArray[np.float64]) -> float:
    """Twice the signed area of the ring ``xy`` (the shoelace sum, in point order):
    positive when it runs counter-clockwise (y up)."""
    x, y = xy[:, 0], xy[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    return float((x * yn - xn * y).sum())


class _Writer:
    def __init__(self, refined: Refined, precision: int, flip: bool) -> None:
        self.points = np.array(refined.points, dtype=np.float64)
        if flip:
            self.points[:, 1] = -self.points[:, 1]
        self.offsets = np.asarray(refined.offsets).tolist()
        self.precision = precision

    def _positions(self, k: int, ring: bool, ccw: bool = True) -> str:
        xy = self.points[self.offsets[k] : self.offsets[k + 1]]
        if ring and len(xy):
            if len(xy) > 1 and (xy[-1] == xy[0]).all():
                xy = xy[:-1]
            if (signed_area(xy[:, :2]) > 0) != ccw:
                xy = xy[::-1]
            xy = np.vstack([xy, xy[:1]])
        columns = [format_fixed_list(xy[:, a], self.precision) for a in range(xy.shape[1])]
        return "[" + ", ".join("[" + ", ".join(c) + "]" for c in zip(*columns, strict=True)) + "]"

    def _polygon(self, rings: list[int]) -> str:
        texts = [self._positions(k, True, ccw=j == 0) for j, k in enumerate(rings)]
        return "[" + ", ".join(texts) + "]"

    def geometry(self, geom: Geometry | None) -> str:
        if geom is None:
            return "null"
        if geom.raw is not None:
            return _dumps(geom.raw)
        head = f'{{"type": "{geom.kind}", '
        if geom.kind == "GeometryCollection":
            members = ", ".join(self.geometry(g) for g in geom.children)
            return f'{head}"geometries": [{members}]}}'
        if geom.kind == "LineString":
            body = self._positions(geom.parts[0][0], False) if geom.parts else "[]"
        elif geom.kind == "MultiLineString":
            body = "[" + ", ".join(self._positions(p[0], False) for p in geom.parts) + "]"
        elif geom.kind == "Polygon":
            body = self._polygon(geom.parts[0]) if geom.parts else "[]"
        else:
            body = "[" + ", ".join(self._polygon(p) for p in geom.parts) + "]"
        return f'{head}"coordinates": {body}}}'

    def polyline(self, k: int, closed: bool) -> str:
        if closed:
            return f'{{"type": "Polygon", "coordinates": [{self._positions(k, True)}]}}'
        return f'{{"type": "LineString", "coordinates": {self._positions(k, False)}}}'


def _dumps(value: Any) -> str:
    try:
        return json.dumps(value, ensure_ascii=False, allow_nan=False)
    except ValueError as e:  # NaN or Infinity in the input's properties
        raise DataError(f"cannot be written as JSON ({e})") from None


def geojson_document(document: Document, refined: Refined, precision: int) -> bytes:
    """``refined`` (the polylines of ``document``, in order) as a GeoJSON FeatureCollection.

    Parameters
    ----------
    document : Document
        As read: its :attr:`~circlesub.model.Document.features` (GeoJSON input) give the
        features; else one feature per polyline.
    refined : Refined
    precision : int
        Decimals of every coordinate, ``0..12``.

    Returns
    -------
    bytes
        UTF-8: ``{"type": "FeatureCollection", "features": [`` then one feature a line.
    """
    p = check_precision(precision)
    writer = _Writer(refined, p, flip=document.canvas is not None)  # SVG input: y up
    lines: list[str] = []
    features = document.features
    if isinstance(features, list):
        for f in features:
            assert isinstance(f, Feature)
            member = f", {_dumps('id')}: {_dumps(f.id)}" if f.has_id else ""
            lines.append(
                f'{{"type": "Feature"{member}, "properties": {_dumps(f.properties)}, '
                f'"geometry": {writer.geometry(f.geometry[0])}}}'
            )
    else:
        closed = np.asarray(refined.closed, dtype=bool).tolist()
        for k, pid in enumerate(refined.ids):
            lines.append(
                f'{{"type": "Feature", "id": {_dumps(pid)}, "properties": {{}}, '
                f'"geometry": {writer.polyline(k, closed[k])}}}'
            )
    if not lines:
        return b'{"type": "FeatureCollection", "features": []}\n'
    body = ",\n".join(lines)
    return f'{{"type": "FeatureCollection", "features": [\n{body}\n]}}\n'.encode()
