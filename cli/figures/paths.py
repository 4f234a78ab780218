"""Polylines as flat arrays, and their SVG path data as bytes, formatted in bulk.

Path data goes into the SVG tree (:mod:`circlesub.io.svg`) as the ``bytes`` that
:func:`circlesub.io.numfmt.join_rows` makes: no point is formatted one by one, and no
text is decoded and encoded again.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from circlesub.io.numfmt import Fixed, Labels, format_number, join_rows
from circlesub.io.writers import DERIVED_DIGITS
from circlesub.model import Document
from circlesub.schemes import Batch, numerics

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def normalised(values: FloatArray) -> tuple[FloatArray, int]:
    """``values * 2**-e`` in [-1, 1] (exact) and ``e``, for overflow-free mapping."""
    finite = values[np.isfinite(values)]
    top = float(np.abs(finite).max()) if finite.size else 0.0
    e = int(np.frexp(top)[1]) if top > 0 else 0
    return np.ldexp(values, -e), e


def diagonal(points: FloatArray) -> float:
    """The x-y bounding-box diagonal, without overflow in the squares."""
    if not points.shape[0]:
        return 0.0
    # per column: a reduction over axis 0 of an (N, d) array is several times slower
    width = points[:, 0].max() - points[:, 0].min()
    height = points[:, 1].max() - points[:, 1].min()
    with np.errstate(over="ignore"):
        return float(numerics.hypot(width, height))


# ----------------------------------------------------------------------- numbers


def page_number(value: float, decimals: int) -> str:
    """One page number (px), trailing zeros dropped."""
    text = format_number(value, decimals)
    return text.rstrip("0").rstrip(".") if "." in text else text


def significant(value: float, digits: int = DERIVED_DIGITS) -> str:
    """A made-up size (stroke width, radius) in data units, ``digits`` significant."""
    if value == 0 or not math.isfinite(value):
        return "0"
    text = f"{value:.{digits}g}"
    if "e" in text:  # SVG numbers take exponents, but keep the mantissa short
        mantissa, _, exp = text.partition("e")
        return f"{mantissa}e{int(exp)}"
    return text


# ----------------------------------------------------------------------- path data


def path_data(
    x: FloatArray, y: FloatArray, start: BoolArray, close: BoolArray, decimals: int
) -> bytes:
    """``M x,y L x,y ... Z`` for many subpaths at once.

    Parameters
    ----------
    x, y : (n,) float
        Coordinates, in order.
    start : (n,) bool
        Where a subpath begins (``M``); the first point must be one.
    close : (n,) bool
        Where a subpath ends with ``Z`` (after that point).
    decimals : int
        Digits after the decimal point.
    """
    if not x.shape[0]:
        return b""
    return join_rows(
        [
            Labels(["L", "M"], start.astype(np.intp)),
            Fixed(x, decimals),
            ",",
            Fixed(y, decimals),
            Labels(["", "Z"], close.astype(np.intp)),
        ]
    )


def segments_data(a: FloatArray, b: FloatArray, decimals: int) -> bytes:
    """``M a L b`` for each row: separate straight segments (hairs, ticks)."""
    if not a.shape[0]:
        return b""
    return join_rows(
        [
            "M",
            Fixed(a[:, 0], decimals),
            ",",
            Fixed(a[:, 1], decimals),
            "L",
            Fixed(b[:, 0], decimals),
            ",",
            Fixed(b[:, 1], decimals),
        ]
    )


def dots_data(xy: FloatArray, radius: str, decimals: int, page_decimals: int) -> bytes:
    """Filled circles of radius ``radius`` (already formatted) at each row, as arcs.

    ``decimals`` for the centres, ``page_decimals`` for the diameter in the arcs.
    """
    if not xy.shape[0]:
        return b""
    r = float(radius)
    across = page_number(2 * r, page_decimals)
    arcs = f"a{radius},{radius} 0 1,0 {across},0a{radius},{radius} 0 1,0 -{across},0"
    return join_rows(["M", Fixed(xy[:, 0] - r, decimals), ",", Fixed(xy[:, 1], decimals), arcs])


def runs(finite: BoolArray, first: BoolArray) -> BoolArray:
    """Where a subpath starts: a finite point after a gap or at its polyline's start."""
    previous = np.concatenate([[False], finite[:-1]])
    return finite & (first | ~previous)


# ----------------------------------------------------------------------- polylines


def control_polygons(document: Document, closed: BoolArray) -> Batch:
    """The input polylines (the control polygons), closed as they were refined."""
    polys = [np.asarray(p.points, dtype=np.float64) for p in document.polylines]
    return (
        Batch.from_polylines(polys, [bool(c) for c in closed])
        if polys
        else Batch(np.zeros((0, 2)), np.zeros(1, dtype=np.intp), np.zeros(0, dtype=bool))
    )


def lines_path(lines: Batch, xy: FloatArray, decimals: int) -> bytes:
    """Path data of ``lines`` drawn at ``xy`` (their points mapped to the page)."""
    topo = lines.topology
    close = topo.is_last & lines.closed[topo.seg]
    return path_data(xy[:, 0], xy[:, 1], topo.is_first, close, decimals)
