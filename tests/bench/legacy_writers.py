"""The SVG and curvature-CSV writers as they were before issue 13, kept for tests/bench/bench.py.

A frozen copy (cli/writers.py at 4694454): the bench times the new writers against it
side by side, on the same data, in one run. Not used by circlesub itself.
"""

from __future__ import annotations

import io
import itertools
import json
import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import svgwrite
from numpy.typing import ArrayLike, NDArray

from circlesub.errors import DataError
from circlesub.io.numfmt import (
    Fixed,
    Ints,
    Labels,
    Part,
    check_precision,
    csv_field,
    format_number,
    join_rows,
    join_rows_with_offsets,
)
from circlesub.model import Refined

__all__ = ["curvature_csv", "points_csv", "points_json", "svg_document", "svg_ids"]

# Length in px of the longer side of a fitted canvas (the viewBox stays in data units).
FITTED_PIXELS = 800.0
# Fraction of the bounding-box diagonal used as the default stroke width.
STROKE_FRACTION = 0.0025
# Margin around the data in a fitted viewBox, as a fraction of its larger side.
VIEWBOX_MARGIN = 0.05
# Significant digits of the numbers the writer makes up (stroke width, fitted viewBox).
DERIVED_DIGITS = 4

# XML 1.0 (5th edition) names: start characters, and the characters that may follow.
_NAME_START = (
    "A-Z_a-z\u00c0-\u00d6\u00d8-\u00f6\u00f8-\u02ff\u0370-\u037d\u037f-\u1fff"
    "\u200c-\u200d\u2070-\u218f\u2c00-\u2fef\u3001-\ud7ff\uf900-\ufdcf\ufdf0-\ufffd"
    "\U00010000-\U000effff"
)
_NAME_CHAR = _NAME_START + r"\-.0-9\u00b7\u0300-\u036f\u203f-\u2040"
_NOT_NAME_CHAR = re.compile(f"[^{_NAME_CHAR}]")
_NAME_START_RE = re.compile(f"[{_NAME_START}]")
# An attribute name carried over: a plain name, or one in a namespace the document declares.
_ATTRIBUTE_NAME = re.compile(f"((xlink|xml|ev):)?[{_NAME_START}][{_NAME_CHAR}]*")
# Characters XML 1.0 cannot carry at all, not even escaped.
_NOT_XML_CHAR = re.compile("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


# --------------------------------------------------------------------------- layout


@dataclass(frozen=True)
class _Layout:
    """Where each point sits: its polyline and its place in it."""

    counts: NDArray[np.intp]  # (m,) points per polyline
    polyline: NDArray[np.intp]  # (N,) polyline of each point
    index: NDArray[np.intp]  # (N,) index of each point within its polyline
    first: NDArray[np.bool_]  # (N,) first point of its polyline
    last: NDArray[np.bool_]  # (N,) last point of its polyline


def _layout(refined: Refined) -> _Layout:
    """Check the shapes of ``refined`` (a programming error if wrong) and index it."""
    points = np.asarray(refined.points)
    offsets = np.asarray(refined.offsets)
    m = len(refined.ids)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise ValueError(f"points must be (N, 2) or (N, 3), got shape {points.shape}")
    n = points.shape[0]
    if offsets.shape != (m + 1,) or offsets[0] != 0 or offsets[-1] != n:
        raise ValueError(f"offsets must be (m + 1,) from 0 to {n} for {m} ids")
    counts = np.diff(offsets).astype(np.intp)
    if (counts < 0).any():
        raise ValueError("offsets must not decrease")
    if np.shape(refined.closed) != (m,) or np.shape(refined.is_input) != (n,):
        raise ValueError("closed must be (m,) and is_input (N,)")
    if not np.isfinite(points).all():
        raise ValueError("points must be finite")
    polyline = np.repeat(np.arange(m, dtype=np.intp), counts)
    index = np.arange(n, dtype=np.intp) - np.repeat(offsets[:-1].astype(np.intp), counts)
    last = np.zeros(n, dtype=bool)
    last[offsets[1:][counts > 0] - 1] = True
    return _Layout(counts, polyline, index, index == 0, last)


def _coordinates(refined: Refined, precision: int, separator: str) -> list[Part]:
    """x, y[, z] columns with ``separator`` between them."""
    points = np.asarray(refined.points, dtype=np.float64)
    parts: list[Part] = []
    for axis in range(points.shape[1]):
        if axis:
            parts.append(separator)
        parts.append(Fixed(points[:, axis], precision))
    return parts


def _csv_ids(ids: Sequence[str]) -> list[str]:
    # NUL cannot be written (and no reader wants it): U+FFFD instead.
    return [csv_field(i.replace("\0", "\ufffd")) for i in ids]


def _axes(refined: Refined) -> str:
    return "x,y,z" if np.shape(refined.points)[1] == 3 else "x,y"


# --------------------------------------------------------------------------- CSV / JSON


def points_csv(refined: Refined, precision: int) -> str:
    """The refined points as CSV: ``polyline,index,x,y[,z]``, one row per point.

    Parameters
    ----------
    refined : Refined
    precision : int
        Digits after the decimal point, ``0..12``.

    Returns
    -------
    str
        The header and one line per point; ids quoted where they need it.
    """
    p = check_precision(precision)
    layout = _layout(refined)
    header = f"polyline,index,{_axes(refined)}\n"
    if not layout.polyline.size:
        return header
    body = join_rows(
        [
            Labels(_csv_ids(refined.ids), layout.polyline),
            ",",
            Ints(layout.index),
            ",",
            *_coordinates(refined, p, ","),
            "\n",
        ]
    )
    return header + body.decode("utf-8")


def curvature_csv(refined: Refined, s: ArrayLike, kappa: ArrayLike, precision: int) -> str:
    """Arc length and curvature per point as CSV.

    Columns ``polyline,index,s,x,y[,z],curvature,radius,is_input``.

    Parameters
    ----------
    refined : Refined
    s : (N,) float
        Arc length of each point along its polyline.
    kappa : (N,) float
        Signed curvature; NaN where undefined (written empty).
    precision : int
        Digits after the decimal point of every number, ``0..12``.

    Returns
    -------
    str
        ``radius`` is ``1/|curvature|``, empty where the curvature is 0 or NaN (or so small
        that the radius overflows); ``is_input`` is 1 on the input's own points, else 0.
    """
    p = check_precision(precision)
    layout = _layout(refined)
    n = layout.polyline.shape[0]
    s = np.asarray(s, dtype=np.float64)
    kappa = np.asarray(kappa, dtype=np.float64)
    if s.shape != (n,) or kappa.shape != (n,):
        raise ValueError(f"s and kappa must be ({n},), got {s.shape} and {kappa.shape}")
    header = f"polyline,index,s,{_axes(refined)},curvature,radius,is_input\n"
    if not n:
        return header
    with np.errstate(divide="ignore", over="ignore"):
        radius = 1.0 / np.abs(kappa)
    radius[~np.isfinite(radius)] = np.nan  # kappa 0 (inf), NaN, or tiny (overflow)
    body = join_rows(
        [
            Labels(_csv_ids(refined.ids), layout.polyline),
            ",",
            Ints(layout.index),
            ",",
            Fixed(s, p),
            ",",
            *_coordinates(refined, p, ","),
            ",",
            Fixed(kappa, p),
            ",",
            Fixed(radius, p),
            ",",
            Labels(["0", "1"], np.asarray(refined.is_input, dtype=bool).astype(np.intp)),
            "\n",
        ]
    )
    return header + body.decode("utf-8")


def points_json(refined: Refined, precision: int) -> str:
    """The refined points as JSON, numbers at fixed precision.

    Returns
    -------
    str
        ``{"polylines": [{"id": ..., "closed": ..., "points": [[x, y], ...]}, ...]}``,
        one polyline per line, keys in this order, a newline at the end.
    """
    p = check_precision(precision)
    layout = _layout(refined)
    bodies = _per_polyline(
        layout,
        [
            Labels(["[", ", ["], (~layout.first).astype(np.intp)),
            *_coordinates(refined, p, ", "),
            "]",
        ],
    )
    lines = [
        f'    {{"id": {json.dumps(pid, ensure_ascii=False)}, '
        f'"closed": {"true" if closed else "false"}, "points": [{body}]}}'
        for pid, closed, body in zip(
            refined.ids, np.asarray(refined.closed).tolist(), bodies, strict=True
        )
    ]
    if not lines:
        return '{\n  "polylines": []\n}\n'
    return '{\n  "polylines": [\n' + ",\n".join(lines) + "\n  ]\n}\n"


def _per_polyline(layout: _Layout, parts: Sequence[Part]) -> list[str]:
    """Join ``parts`` row by row and cut the text per polyline."""
    if not layout.polyline.size:
        return [""] * layout.counts.shape[0]
    data, offsets = join_rows_with_offsets(parts)
    text = data.decode("ascii")  # numbers and literals only: byte offsets = str offsets
    ends = np.cumsum(layout.counts)
    bounds = offsets[np.concatenate([[0], ends])].tolist()
    return [text[a:b] for a, b in itertools.pairwise(bounds)]


# --------------------------------------------------------------------------- SVG


def svg_ids(ids: Sequence[str]) -> list[str]:
    """Make ids XML names (``id`` attributes) and unique, deterministically.

    Characters not allowed in an XML name become ``_``; a name that cannot start as it
    does gets a leading ``_``; an empty id becomes ``polyline-<k>`` (1-based).  The first
    polyline with a name keeps it; later ones get ``-2``, ``-3``, ... (a suffix no other
    polyline has).
    """
    names: list[str] = []
    for k, raw in enumerate(ids):
        name = _NOT_NAME_CHAR.sub("_", raw) if raw else f"polyline-{k + 1}"
        if not _NAME_START_RE.match(name):
            name = "_" + name
        names.append(name)
    taken = set(names)
    seen: set[str] = set()
    out: list[str] = []
    for name in names:
        if name in seen:
            k = 2
            while f"{name}-{k}" in taken:
                k += 1
            name = f"{name}-{k}"
            taken.add(name)
        seen.add(name)
        out.append(name)
    return out


def _xml_text(text: str) -> str:
    """``text`` with the characters XML cannot carry replaced by U+FFFD."""
    return _NOT_XML_CHAR.sub("\ufffd", text)


def _comment_text(note: str) -> str:
    text = _xml_text(note)
    while "--" in text:  # not allowed inside a comment
        text = text.replace("--", "- -")
    return f" {text} "


def _derived(value: float) -> str:
    """A made-up number (stroke width, viewBox) with about 4 significant digits."""
    if value == 0 or not math.isfinite(value):
        return "0"
    decimals = DERIVED_DIGITS - 1 - math.floor(math.log10(abs(value)))
    text = format_number(value, min(max(decimals, 0), 12))
    return text.rstrip("0").rstrip(".") if "." in text else text


def _bounds(xy: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lower and upper corner of the x-y bounding box (per column: axis=0 is slow)."""
    low = np.array([xy[:, 0].min(), xy[:, 1].min()])
    high = np.array([xy[:, 0].max(), xy[:, 1].max()])
    return low, high


def _fitted_view_box(low: NDArray[np.float64], high: NDArray[np.float64]) -> tuple[str, str, str]:
    """``(width, height, viewBox)`` around the box with a 5 % margin."""
    size = high - low
    margin = VIEWBOX_MARGIN * float(size.max()) or 1.0  # one point: 1 unit around it
    low = low - margin
    size = size + 2 * margin
    # Decimals from the size, so that small data keeps its viewBox at any precision.
    decimals = DERIVED_DIGITS - math.floor(math.log10(float(size.min())))
    decimals = min(max(decimals, 0), 12)
    numbers = [format_number(float(v), decimals) for v in (*low, *size)]
    numbers = [t.rstrip("0").rstrip(".") if "." in t else t for t in numbers]
    # Display size: the longer side FITTED_PIXELS px, whatever the data's units.
    scale = FITTED_PIXELS / float(size.max())
    width, height = (_derived(float(v) * scale) for v in size)
    return width, height, " ".join(numbers)


def _default_style(low: NDArray[np.float64], high: NDArray[np.float64]) -> dict[str, str]:
    diagonal = float(np.hypot(*(high - low)))
    width = _derived(STROKE_FRACTION * diagonal) if diagonal > 0 else "1"
    return {
        "fill": "none",
        "stroke": "black",
        "stroke-linejoin": "round",
        "stroke-width": width,
    }


class _Comment:
    """An XML comment among svgwrite's elements (svgwrite has none)."""

    def __init__(self, text: str) -> None:
        self.text = text

    def get_xml(self) -> ET.Element:
        return ET.Comment(self.text)


def _path_data(refined: Refined, layout: _Layout, precision: int) -> list[str]:
    """``M x,y L x,y x,y ... [Z]`` per polyline, in bulk."""
    points = np.asarray(refined.points, dtype=np.float64)
    lead = np.full(layout.index.shape[0], 2, dtype=np.intp)  # " " between points
    lead[layout.index == 1] = 1  # " L " before the second point
    lead[layout.first] = 0  # "M " before the first
    closes = layout.last & np.asarray(refined.closed, dtype=bool)[layout.polyline]
    return _per_polyline(
        layout,
        [
            Labels(["M ", " L ", " "], lead),
            Fixed(points[:, 0], precision),
            ",",
            Fixed(points[:, 1], precision),
            Labels(["", " Z"], closes.astype(np.intp)),
        ],
    )


def _cubic_path_data(refined: Refined, precision: int, tolerance: ArrayLike | None) -> list[str]:
    """``M x,y C ... [Z]`` per polyline (:mod:`circlesub.schemes.bezier`)."""
    from circlesub.schemes import bezier

    if tolerance is None:
        raise ValueError("path_style cubic needs a tolerance")
    tol = np.broadcast_to(np.asarray(tolerance, dtype=np.float64), (len(refined.ids),))
    if not (np.isfinite(tol) & (tol > 0)).all():
        raise ValueError("path_style cubic needs a finite tolerance > 0 for every polyline")
    cubics = bezier.fit_cubics(
        refined.points, refined.offsets, refined.closed, refined.is_input, tol
    )
    return bezier.path_data(cubics, precision)


def svg_document(
    refined: Refined,
    precision: int,
    *,
    path_style: str = "polyline",
    tolerance: ArrayLike | None = None,
) -> str:
    """The refined polylines as an SVG 1.1 document, one ``<path>`` per polyline.

    Parameters
    ----------
    refined : Refined
    precision : int
        Digits after the decimal point of the path coordinates, ``0..12``.
    path_style : {"polyline", "cubic"}
        ``polyline``: ``M x,y L x,y ...``; ``cubic``: ``M x,y C x1,y1 x2,y2 x,y ...``,
        cubic Bézier segments fitted by :func:`circlesub.schemes.bezier.fit_cubics`,
        starting from one per input span (``refined.is_input``), within ``tolerance`` of
        the refined polyline, G1 at every join.
    tolerance : float or (m,) float, optional
        Needed by ``cubic``: the largest distance of a segment from the refined polyline.

    Returns
    -------
    str
        An XML declaration, then the ``<svg>`` element indented one element per line,
        attributes in alphabetical order (svgwrite's), a newline at the end.  The canvas's
        ``width``/``height``/``viewBox`` are kept verbatim when it has any, else the
        viewBox is fitted to the data with a 5 % margin and width/height give it
        800 px on its longer side.
    """
    p = check_precision(precision)
    layout = _layout(refined)
    xy = np.asarray(refined.points, dtype=np.float64)[:, :2]
    if xy.shape[0]:
        low, high = _bounds(xy)
    else:  # nothing to draw: as a single point at the origin
        low = high = np.zeros(2)
    with np.errstate(over="ignore"):
        drawable = bool(
            np.isfinite(np.hypot(*(high - low))) and (np.abs(high - low) < 1e307).all()
        )
    if not drawable:
        raise DataError(
            "coordinates span more than the float range allows in an SVG viewBox; "
            "write CSV or JSON (--format), or scale the input down"
        )
    canvas = refined.canvas
    if canvas is not None and any((canvas.width, canvas.height, canvas.view_box)):
        width, height, view_box = canvas.width, canvas.height, canvas.view_box
    else:
        width, height, view_box = _fitted_view_box(low, high)
    drawing = svgwrite.Drawing(
        size=(
            _xml_text(width) if width else None,
            _xml_text(height) if height else None,
        ),
        debug=False,
    )
    if view_box:
        drawing.attribs["viewBox"] = _xml_text(view_box)

    default = _default_style(low, high)
    m = len(refined.ids)
    notes = (list(refined.notes) + [""] * m)[:m]
    styles = (list(refined.styles) + [{}] * m)[:m]
    if path_style == "cubic":
        data = _cubic_path_data(refined, p, tolerance)
    elif path_style == "polyline":
        data = _path_data(refined, layout, p)
    else:
        raise ValueError(f"path_style must be polyline or cubic, not {path_style!r}")
    for name, d, style, note in zip(svg_ids(refined.ids), data, styles, notes, strict=True):
        if note:
            drawing.add(_Comment(_comment_text(note)))
        path = drawing.path(d=d)
        path.attribs["id"] = name
        for key, value in (style or default).items():
            if key not in ("id", "d") and _ATTRIBUTE_NAME.fullmatch(key):
                path.attribs[key] = _xml_text(str(value))
        drawing.add(path)

    root = drawing.get_xml()
    ET.indent(root, space="  ")
    out = io.StringIO()
    out.write('<?xml version="1.0" encoding="utf-8" ?>\n')
    out.write(ET.tostring(root, encoding="unicode"))
    out.write("\n")
    return out.getvalue()
