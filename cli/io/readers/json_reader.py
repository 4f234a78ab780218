"""JSON input: circlesub's own layout, or GeoJSON (told apart by the content).

Own layout::

    {"polylines": [{"id": "a", "points": [[x, y], ...], "closed": false,
                    "normals": [[nx, ny], ...]}]}

``id`` (a string), ``closed`` (true, false or null) and ``normals`` (one ``[nx, ny]`` per
point) are optional; any other key is refused, naming its JSON path. Points are
``[x, y]`` or ``[x, y, z]``, all of one polyline alike; a repeated ``id`` becomes
``id#2``. ``closed`` is None (``closed: auto``) unless given.

An object with ``"type"`` and no ``"polylines"`` is GeoJSON: see
:mod:`circlesub.io.readers.geojson_reader`.

The text must be UTF-8 (a BOM is accepted). ``NaN`` and ``Infinity``, which Python's
:mod:`json` accepts, are refused like every non-finite number.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from circlesub.errors import DataError
from circlesub.io.readers.base import IdAllocator, Limits, ReadResult, finish
from circlesub.io.readers.json_values import (
    Unpacked,
    describe,
    load,
    load_packed,
    no_unknown_keys,
    positions,
)
from circlesub.model import Polyline

KEYS = ("id", "points", "closed", "normals")
_POSITION = " or ".join(("[x, y]", "[x, y, z]"))


def read_json(source: str, data: bytes, *, limits: Limits) -> ReadResult:
    """Read JSON or GeoJSON ``data`` (see the module docstring).

    Parameters
    ----------
    source : str
        The path as given, or ``"<stdin>"``.
    data : bytes
    limits : Limits

    Returns
    -------
    ReadResult
    """
    _refuse_early(source, data, limits)
    packed = load_packed(data)
    if packed is not None:
        try:
            return _read(source, packed, limits)
        except (DataError, Unpacked):
            del packed  # read again plainly: the same error, or what the packed lists hid
    return _read(source, load(source, data), limits)


def _read(source: str, obj: Any, limits: Limits) -> ReadResult:
    """The polylines of the parsed document ``obj``."""
    if isinstance(obj, dict) and "polylines" not in obj and "type" in obj:
        from circlesub.io.readers.geojson_reader import read_geojson  # shapely: only for GeoJSON

        return read_geojson(source, obj, limits=limits)
    if not isinstance(obj, dict) or "polylines" not in obj:
        raise DataError(
            'expected an object with "polylines" (or a GeoJSON object with "type")', source
        )
    no_unknown_keys(source, obj, ("polylines",), "")
    items = obj["polylines"]
    if not isinstance(items, list):
        raise DataError(
            f"expected a list of polylines, got {describe(items)}", f"{source}: polylines"
        )

    alloc = IdAllocator()
    polylines = []
    total = 0
    for k, item in enumerate(items):
        path = f"polylines[{k}]"
        polylines.append(_polyline(source, item, path, alloc, k + 1))
        total += len(polylines[-1].points)
        limits.check_points(total, source)
    return ReadResult(finish(source, polylines, limits, empty="polylines: the list is empty"))


_POSITION_START = re.compile(rb"\[[ \t\r\n]*+[-0-9.]")
_NUMBER_START = np.zeros(256, dtype=bool)
_NUMBER_START[np.frombuffer(b"-0123456789.", dtype=np.uint8)] = True
_BLANK = np.zeros(256, dtype=bool)
_BLANK[np.frombuffer(b" \t\r\n", dtype=np.uint8)] = True


def _refuse_early(source: str, data: bytes, limits: Limits) -> None:
    """Refuse a document with more positions than ``limits.max_points`` before parsing it
    (Python's parse takes about 150 bytes per point: 250 MB reached 3.7 GB).

    Every position is a list starting with a number: ``[`` minus ``[[`` bounds them from
    above in one pass; only when that is over the limit are they counted exactly (a list
    opening on a number). The limit is checked again on the parsed points.
    """
    bound = data.count(b"[") - data.count(b"[[")
    if bound <= limits.max_points:
        return
    limits.check_points(_count_positions(data), source)


def _count_positions(data: bytes) -> int:
    """The lists opening on a number (blanks after the ``[`` stepped over in bulk)."""
    b = np.frombuffer(data, dtype=np.uint8)
    at = np.flatnonzero(b == ord("[")) + 1
    count = 0
    for _ in range(64):
        at = at[at < len(b)]
        c = b[at]
        blank = _BLANK[c]
        count += int(np.count_nonzero(_NUMBER_START[c[~blank]]))
        at = at[blank] + 1
        if not len(at):
            return count
    # The few with longer blanks: one match each (linear: the runs do not overlap).
    return count + sum(_POSITION_START.match(data, int(i) - 65) is not None for i in at)


def _polyline(source: str, item: Any, path: str, alloc: IdAllocator, k: int) -> Polyline:
    where = f"{source}: {path}"
    if not isinstance(item, dict):
        raise DataError(f"expected an object, got {describe(item)}", where)
    no_unknown_keys(source, item, KEYS, path)
    if "points" not in item:
        raise DataError('missing key "points"', where)
    name = item.get("id")
    if name is not None and not isinstance(name, str):
        raise DataError(f"expected a string, got {describe(name)}", f"{where}.id")
    closed = item.get("closed")
    if closed is not None and not isinstance(closed, bool):
        raise DataError(f"expected true, false or null, got {describe(closed)}", f"{where}.closed")
    points = positions(source, item["points"], f"{path}.points")
    normals = None
    if item.get("normals") is not None:
        normals = positions(source, item["normals"], f"{path}.normals", dims=(2,), names="n")
        if len(normals) != len(points):
            raise DataError(
                f"{len(normals)} normals for {len(points)} point{'s' if len(points) > 1 else ''}",
                f"{where}.normals",
            )
    return Polyline(
        id=alloc.take(name, k),
        points=points,
        closed=closed,
        normals=normals,
        where=where,
        group=name or None,
    )
