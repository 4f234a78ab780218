"""Writers: refined polylines to SVG, points CSV/JSON and curvature CSV text.

Every writer returns the whole file as UTF-8 ``bytes`` (``\\n`` line ends, a newline at
the end), built as bytes end to end: a million points are never decoded and encoded
again.  Each is deterministic: the same :class:`~circlesub.model.Refined` and precision
give the same bytes.  Numbers come from :mod:`circlesub.io.numfmt` (exactly Python's
``f"{x:.{p}f}"``, without ``-0``), formatted in bulk, never one by one.  The SVG is one
element tree of :mod:`circlesub.io.svg`, whose bulk path data stays bytes.

Conventions
-----------
- ``index`` columns count from 0 within each polyline.
- SVG coordinates are written as given: y points down, as in SVG (no flip); 3-d points
  are drawn as their x-y projection.  Ids in the SVG are made XML names and unique
  (:func:`svg_ids`); CSV and JSON keep the ids as given (CSV-quoted / JSON-escaped).
- A polyline with no style gets ``fill="none"``, ``stroke="black"``,
  ``stroke-linejoin="round"`` and a ``stroke-width`` of 0.25 % of the data's bounding-box
  diagonal; a polyline with a style gets exactly its style (attribute names that are not
  XML names -- or are in a namespace other than ``xlink``, ``xml``, ``ev`` -- and
  ``id``/``d`` are left out).
- Notes go into an XML comment just before their path.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from circlesub.errors import DataError
from circlesub.io.numfmt import (
    Fixed,
    Ints,
    Labels,
    Part,
    RowChunks,
    check_precision,
    csv_field,
    format_number,
    join_rows,
    join_rows_with_offsets,
)
from circlesub.model import Refined
from circlesub.schemes import Topology, numerics

if TYPE_CHECKING:
    from circlesub.io.svg import Element
    from circlesub.io.units import Page
    from circlesub.schemes import Arcs, Cubics

__all__ = [
    "curvature_csv",
    "curvature_csv_chunks",
    "points_csv",
    "points_json",
    "svg_document",
    "svg_document_pieces",
    "svg_ids",
]

# Length in px of the longer side of a fitted canvas (the viewBox stays in data units).
FITTED_PIXELS = 800.0
# Fraction of the bounding-box diagonal used as the default stroke width.
STROKE_FRACTION = 0.0025
# Margin around the data in a fitted viewBox, as a fraction of its larger side.
VIEWBOX_MARGIN = 0.05
# Significant digits of the numbers the writer makes up (stroke width, fitted viewBox).
DERIVED_DIGITS = 4

# --------------------------------------------------------------------------- layout


@dataclass(frozen=True, eq=False)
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
    topo = refined.batch.topology
    return _Layout(counts, topo.seg, topo.local, topo.local == 0, topo.is_last)


def _coordinates(refined: Refined, precision: int, separator: str) -> list[Part]:
    """x, y[, z] columns with ``separator`` between them."""
    points = np.asarray(refined.points, dtype=np.float64)
    parts: list[Part] = []
    for axis in range(points.shape[1]):
        if axis:
            parts.append(separator)
        parts.append(Fixed(points[:, axis], precision))
    return parts


#: Index columns of polylines up to this long are written from a table of their texts.
INDEX_TABLE = 4096


def _index_column(layout: _Layout, separator: str) -> list[Part]:
    """The ``index`` column and the separator after it: each index formatted once, as a
    label with the separator, where the polylines are short (the usual case)."""
    longest = int(layout.counts.max()) if layout.counts.size else 0
    if longest <= INDEX_TABLE:
        return [Labels([f"{i}{separator}" for i in range(longest)], layout.index)]
    return [Ints(layout.index), separator]


def _csv_ids(ids: Sequence[str]) -> list[str]:
    # NUL cannot be written (and no reader wants it): U+FFFD instead.
    return [csv_field(i.replace("\0", "\ufffd")) for i in ids]


def _axes(refined: Refined) -> str:
    return "x,y,z" if np.shape(refined.points)[1] == 3 else "x,y"


# --------------------------------------------------------------------------- CSV / JSON


def points_csv(refined: Refined, precision: int) -> bytes:
    """The refined points as CSV: ``polyline,index,x,y[,z]``, one row per point.

    Parameters
    ----------
    refined : Refined
    precision : int
        Digits after the decimal point, ``0..12``.

    Returns
    -------
    bytes
        UTF-8: the header and one line per point; ids quoted where they need it.
    """
    p = check_precision(precision)
    layout = _layout(refined)
    header = f"polyline,index,{_axes(refined)}\n".encode()
    if not layout.polyline.size:
        return header
    return join_rows(
        [
            Labels([f"{i}," for i in _csv_ids(refined.ids)], layout.polyline),
            *_index_column(layout, ","),
            *_coordinates(refined, p, ","),
            "\n",
        ],
        head=header,
    )


def curvature_csv(refined: Refined, s: ArrayLike, kappa: ArrayLike, precision: int) -> bytes:
    """:func:`curvature_csv_chunks`, joined: the whole file as bytes."""
    return b"".join(curvature_csv_chunks(refined, s, kappa, precision))


def curvature_csv_chunks(
    refined: Refined, s: ArrayLike, kappa: ArrayLike, precision: int
) -> Iterable[bytes]:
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
    iterable of bytes
        The file in chunks, formatted as they are taken (checked now): UTF-8 (ids as
        given).  ``radius`` is ``1/|curvature|``, empty where the curvature is 0 or NaN
        (or so small that the radius overflows); ``is_input`` is 1 on the input's own
        points, else 0.
    """
    p = check_precision(precision)
    layout = _layout(refined)
    n = layout.polyline.shape[0]
    s = np.asarray(s, dtype=np.float64)
    kappa = np.asarray(kappa, dtype=np.float64)
    if s.shape != (n,) or kappa.shape != (n,):
        raise ValueError(f"s and kappa must be ({n},), got {s.shape} and {kappa.shape}")
    header = f"polyline,index,s,{_axes(refined)},curvature,radius,is_input\n".encode()
    if not n:
        return [header]
    with np.errstate(divide="ignore", over="ignore"):
        radius = 1.0 / np.abs(kappa)
    radius[~np.isfinite(radius)] = np.nan  # kappa 0 (inf), NaN, or tiny (overflow)
    # Separators next to a label go into its strings: fewer, fuller words to format.
    return RowChunks(
        [
            Labels([f"{i}," for i in _csv_ids(refined.ids)], layout.polyline),
            *_index_column(layout, ","),
            Fixed(s, p),
            ",",
            *_coordinates(refined, p, ","),
            ",",
            Fixed(kappa, p),
            ",",
            Fixed(radius, p),
            Labels([",0\n", ",1\n"], np.asarray(refined.is_input, dtype=bool).astype(np.intp)),
        ],
        head=header,
    )


def points_json(refined: Refined, precision: int) -> bytes:
    """The refined points as JSON, numbers at fixed precision.

    Returns
    -------
    bytes
        UTF-8: ``{"polylines": [{"id": ..., "closed": ..., "points": [[x, y], ...]}, ...]}``,
        one polyline per line, keys in this order, a newline at the end.
    """
    p = check_precision(precision)
    layout = _layout(refined)
    bodies = _per_polyline_bytes(
        layout,
        Labels(["[", ", ["], (~layout.first).astype(np.intp)),
        [*_coordinates(refined, p, ", "), "]"],
    )
    if not bodies:
        return b'{\n  "polylines": []\n}\n'
    import json

    out: list[bytes | memoryview] = [b'{\n  "polylines": [\n']
    for k, (pid, closed, body) in enumerate(
        zip(refined.ids, np.asarray(refined.closed).tolist(), bodies, strict=True)
    ):
        name = json.dumps(pid, ensure_ascii=False).encode()
        flag = b"true" if closed else b"false"
        out += (b",\n" if k else b"", b'    {"id": ', name, b', "closed": ', flag)
        out += (b', "points": [', body, b"]}")
    out.append(b"\n  ]\n}\n")
    return b"".join(out)


#: Marks where each polyline's bytes start in :func:`_per_polyline_bytes`' text; no
#: writer's numbers or labels hold it.
_START = "\x01"


def _per_polyline_bytes(layout: _Layout, lead: Labels, parts: Sequence[Part]) -> list[memoryview]:
    """Join ``lead`` and ``parts`` row by row and cut the bytes per polyline (views: no
    copies). ``lead`` labels each polyline's first row with its first string.

    The cuts are found as a marker put before that string (one ``find`` a polyline),
    so no row's length is ever computed.
    """
    if not layout.polyline.size:
        return [memoryview(b"")] * layout.counts.shape[0]
    strings = [_START + lead.strings[0], *lead.strings[1:]]
    data = join_rows([Labels(strings, lead.index), *parts])
    view = memoryview(data)
    out = []
    at = data.find(b"\x01")
    for count in layout.counts.tolist():
        if not count:
            out.append(view[0:0])
            continue
        end = data.find(b"\x01", at + 1)
        out.append(view[at + 1 : end if end >= 0 else len(data)])
        at = end
    return out


# --------------------------------------------------------------------------- SVG


def svg_ids(ids: Sequence[str]) -> list[str]:
    """Make ids XML names (``id`` attributes) and unique, deterministically.

    Characters not allowed in an XML name become ``_``; a name that cannot start as it
    does gets a leading ``_``; an empty id becomes ``polyline-<k>`` (1-based).  The first
    polyline with a name keeps it; later ones get ``-2``, ``-3``, ... (a suffix no other
    polyline has).
    """
    from circlesub.io.svg import xml_name

    names = [xml_name(raw) if raw else f"polyline-{k + 1}" for k, raw in enumerate(ids)]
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


def _derived(value: float) -> str:
    """A made-up number (stroke width, viewBox) with about 4 significant digits."""
    if value == 0 or not math.isfinite(value):
        return "0"
    decimals = DERIVED_DIGITS - 1 - numerics.exponent10(value)
    text = format_number(value, min(max(decimals, 0), 12))
    return text.rstrip("0").rstrip(".") if "." in text else text


def _bounds(xy: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lower and upper corner of the x-y bounding box (per column: axis=0 is slow)."""
    low = np.array([xy[:, 0].min(), xy[:, 1].min()])
    high = np.array([xy[:, 0].max(), xy[:, 1].max()])
    return low, high


def _finite_rows(arrays: Sequence[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
    """Each array's rows that are finite (the array itself when all are: no copy)."""
    return [xy if np.isfinite(xy).all() else xy[np.isfinite(xy).all(axis=1)] for xy in arrays]


def _fitted_view_box(low: NDArray[np.float64], high: NDArray[np.float64]) -> tuple[str, str, str]:
    """``(width, height, viewBox)`` around the box with a 5 % margin."""
    size = high - low
    margin = VIEWBOX_MARGIN * float(size.max()) or 1.0  # one point: 1 unit around it
    low = low - margin
    size = size + 2 * margin
    # Decimals from the size, so that small data keeps its viewBox at any precision.
    decimals = DERIVED_DIGITS - numerics.exponent10(float(size.min()))
    decimals = min(max(decimals, 0), 12)
    numbers = [format_number(float(v), decimals) for v in (*low, *size)]
    numbers = [t.rstrip("0").rstrip(".") if "." in t else t for t in numbers]
    # Display size: the longer side FITTED_PIXELS px, whatever the data's units.
    scale = FITTED_PIXELS / float(size.max())
    width, height = (_derived(float(v) * scale) for v in size)
    return width, height, " ".join(numbers)


def _default_style(low: NDArray[np.float64], high: NDArray[np.float64]) -> dict[str, str]:
    diagonal = float(numerics.hypot(*(high - low)))
    width = _derived(STROKE_FRACTION * diagonal) if diagonal > 0 else "1"
    return {
        "fill": "none",
        "stroke": "black",
        "stroke-linejoin": "round",
        "stroke-width": width,
    }


def _path_data(
    refined: Refined, layout: _Layout, precision: int, scale: float = 1.0
) -> list[memoryview]:
    """``M x,y L x,y x,y ... [Z]`` per polyline, in bulk; ``scale``: px per data unit."""
    points = np.asarray(refined.points, dtype=np.float64)
    if scale != 1.0:
        points = points * scale
    lead = np.full(layout.index.shape[0], 2, dtype=np.intp)  # " " between points
    lead[layout.index == 1] = 1  # " L " before the second point
    lead[layout.first] = 0  # "M " before the first
    closes = layout.last & np.asarray(refined.closed, dtype=bool)[layout.polyline]
    return _per_polyline_bytes(
        layout,
        Labels(["M ", " L ", " "], lead),
        [
            Fixed(points[:, 0], precision),
            ",",
            Fixed(points[:, 1], precision),
            Labels(["", " Z"], closes.astype(np.intp)),
        ],
    )


def refined_cubics(refined: Refined, tolerance: ArrayLike | None) -> Cubics:
    """The refined polylines fitted with cubic Béziers within ``tolerance`` (one, or one
    per polyline), for ``path_style: cubic``."""
    from circlesub.schemes import fit_cubics

    tol = path_tolerances(refined, tolerance, "cubic")
    return fit_cubics(refined.points, refined.offsets, refined.closed, refined.is_input, tol)


def path_tolerances(
    refined: Refined, tolerance: ArrayLike | None, path_style: str
) -> NDArray[np.float64]:
    """``tolerance`` (one, or one per polyline) for each refined polyline, checked: the
    fitted path styles (cubic, arcs) need a finite one > 0 for every polyline."""
    if tolerance is None:
        raise ValueError(f"path_style {path_style} needs a tolerance")
    tol = np.broadcast_to(np.asarray(tolerance, dtype=np.float64), (len(refined.ids),))
    if not (np.isfinite(tol) & (tol > 0)).all():
        raise ValueError(
            f"path_style {path_style} needs a finite tolerance > 0 for every polyline"
        )
    return tol


def _cubic_path_data(
    refined: Refined, precision: int, tolerance: ArrayLike | None, scale: float = 1.0
) -> list[bytes]:
    """``M x,y C ... [Z]`` per polyline (:mod:`circlesub.schemes.bezier`), fitted in data
    units and written ``scale`` times (px per data unit)."""
    cubics = refined_cubics(refined, tolerance)
    if scale != 1.0:
        from dataclasses import replace

        cubics = replace(cubics, start=cubics.start * scale, controls=cubics.controls * scale)
    return [d.encode("ascii") for d in cubic_path_data(cubics, precision)]


def _arc_path_data(
    refined: Refined, precision: int, tolerance: ArrayLike | None, scale: float = 1.0
) -> list[bytes]:
    """``M x,y A r,r 0 large sweep x,y L x,y ... [Z]`` per polyline
    (:func:`circlesub.schemes.arcs.fit_arcs`, corners where the refined polyline turns
    more than :data:`ARC_CORNER` degrees), fitted in data units and written ``scale``
    times (px per data unit: arcs scale to arcs, bulges kept)."""
    from circlesub.schemes import Arcs

    chains = refined_arcs(refined, tolerance)
    if scale != 1.0:
        chains = [Arcs(a.vertices * scale, a.bulges, a.closed) for a in chains]
    return [d.encode("ascii") for d in arc_path_data(chains, precision)]


def refined_arcs(refined: Refined, tolerance: ArrayLike | None) -> list[Arcs]:
    """Each refined polyline as arcs and lines within its ``tolerance``
    (:func:`circlesub.schemes.fit_arcs`, corners where it turns more than
    :data:`ARC_CORNER` degrees); SVG and DXF output write these."""
    from circlesub.schemes import fit_arcs_each

    tol = path_tolerances(refined, tolerance, "arcs")
    points = np.asarray(refined.points, dtype=np.float64)
    if points.shape[1] != 2:
        raise DataError(
            "path_style arcs draws 2-d curves: the input has 3-d points (write "
            "--path-style cubic or polyline, or drop z)"
        )
    offsets = np.asarray(refined.offsets).tolist()
    closed = np.asarray(refined.closed, dtype=bool).tolist()
    polylines = [points[a:b] for a, b in itertools.pairwise(offsets)]
    return fit_arcs_each(polylines, tol.tolist(), closed, corner_angle=ARC_CORNER)


#: A refined vertex turning more than this (degrees) is a corner of the arcs written
#: (refining leaves a drawing's corners sharp and turns every other vertex little).
ARC_CORNER = 30.0


def arc_path_data(
    chains: Sequence[Arcs],
    precision: int,
    *,
    radii: NDArray[np.float64] | None = None,
    rotation: float = 0.0,
) -> list[str]:
    """``M x,y A r,r 0 large sweep x,y L x,y ... [Z]`` per curve.

    A piece whose sagitta is below half the last written decimal (at ``precision``) is
    written as a line (``L``): at that precision it is one, and its radius could be any
    huge number. The radius is ``chord (1 + b^2) / (4 |b|)``; ``large`` is ``|b| > 1``,
    ``sweep`` is 1 where ``b > 0`` (counter-clockwise in the coordinates as written,
    SVG's positive angle direction). ``radii`` ``(K, 2)`` and ``rotation`` (degrees)
    write the pieces as elliptical arcs instead (one curve: an affinely mapped one).
    """
    from circlesub.io.numfmt import format_fixed_list

    half_unit = float(f"0.5e-{precision}")  # exactly as written, no pow
    turn = format_number(rotation, min(precision, 6)) if radii is not None else "0"
    out = []
    for arcs in chains:
        v, b = arcs.vertices, arcs.bulges
        gap = v[1:] - v[:-1]
        chord = np.sqrt(gap[:, 0] * gap[:, 0] + gap[:, 1] * gap[:, 1])
        arc = np.abs(b) * chord / 2 >= half_unit
        safe = np.where(arc, np.abs(b), 1.0)
        radius = np.where(arc, chord * (1 + safe * safe) / (4 * safe), 0.0)
        axes = np.column_stack([radius, radius]) if radii is None else radii
        numbers = format_fixed_list(np.concatenate([v.reshape(-1), axes.reshape(-1)]), precision)
        cut = 2 * len(v)
        pairs = [f"{x},{y}" for x, y in zip(numbers[0:cut:2], numbers[1:cut:2], strict=True)]
        sizes = [f"{x},{y}" for x, y in zip(numbers[cut::2], numbers[cut + 1 :: 2], strict=True)]
        parts = [f"M {pairs[0]}"] if len(pairs) else []
        for k, (is_arc, bulge) in enumerate(zip(arc.tolist(), b.tolist(), strict=True)):
            if is_arc:
                flags = f"{int(abs(bulge) > 1)} {int(bulge > 0)}"
                parts.append(f"A {sizes[k]} {turn} {flags} {pairs[k + 1]}")
            else:
                parts.append(f"L {pairs[k + 1]}")
        if arcs.closed and len(b):
            parts.append("Z")
        out.append(" ".join(parts))
    return out


def cubic_path_data(cubics: Cubics, precision: int) -> list[str]:
    """``M x,y C x1,y1 x2,y2 x,y ... [Z]`` per polyline, in bulk.

    A polyline without segments (a single point) is ``M x,y``.
    """
    m = len(cubics.closed)
    counts = cubics.counts
    single = counts == 0
    # One row per segment, plus one row for each polyline without any.
    rows = np.maximum(counts, 1)
    row_offsets = np.zeros(m + 1, dtype=np.intp)
    np.cumsum(rows, out=row_offsets[1:])
    topology = Topology.of(row_offsets, np.zeros(m, dtype=bool))
    owner, local = topology.seg, topology.local
    first = local == 0
    last = local == rows[owner] - 1
    ctrl = np.full((len(owner), 3, 2), np.nan)
    has = ~single[owner]
    ctrl[has] = cubics.controls
    sx = np.where(first, cubics.start[owner, 0], np.nan)
    sy = np.where(first, cubics.start[owner, 1], np.nan)
    curve = has.astype(np.intp)
    closes = (last & cubics.closed[owner] & has).astype(np.intp)
    parts: list[Fixed | Labels] = [
        Labels(["", "M "], first.astype(np.intp)),
        Fixed(sx, precision),
        Labels(["", ","], first.astype(np.intp)),
        Fixed(sy, precision),
        Labels(["", " C "], curve),
    ]
    for j in range(3):
        if j:
            parts.append(Labels(["", " "], curve))
        parts += [Fixed(ctrl[:, j, 0], precision), Labels(["", ","], curve)]
        parts.append(Fixed(ctrl[:, j, 1], precision))
    parts.append(Labels(["", " Z"], closes))
    data, row_offsets = join_rows_with_offsets(parts)
    text = data.decode("ascii")
    bounds = row_offsets[np.concatenate([[0], np.cumsum(rows)])].tolist()
    out = [text[bounds[k] : bounds[k + 1]] for k in range(m)]
    return out


def svg_document(refined: Refined, precision: int, **options: Any) -> bytes:
    """:func:`svg_document_pieces` (the same keyword options), joined: the whole document
    as bytes."""
    return b"".join(svg_document_pieces(refined, precision, **options))


def svg_document_pieces(
    refined: Refined,
    precision: int,
    *,
    path_style: str = "polyline",
    tolerance: ArrayLike | None = None,
    path_data: Sequence[bytes] | None = None,
    units: str | None = None,
    page: Page | None = None,
) -> list[bytes | memoryview]:
    """The refined polylines as an SVG 1.1 document, one ``<path>`` per polyline.

    Parameters
    ----------
    refined : Refined
    precision : int
        Digits after the decimal point of the path coordinates, ``0..12``.
    path_style : {"polyline", "cubic", "arcs"}
        ``polyline``: ``M x,y L x,y ...``; ``cubic``: ``M x,y C x1,y1 x2,y2 x,y ...``,
        cubic Bézier segments fitted by :func:`circlesub.schemes.bezier.fit_cubics`,
        starting from one per input span (``refined.is_input``), within ``tolerance`` of
        the refined polyline, G1 at every join; ``arcs``: ``M x,y A r,r 0 f f x,y L x,y
        ...``, circular arcs and lines of :func:`circlesub.schemes.arcs.fit_arcs` within
        ``tolerance`` of the refined polyline, G1 but at its corners.
    tolerance : float or (m,) float, optional
        Needed by ``cubic``: the largest distance of a segment from the refined polyline.
    path_data : sequence of bytes, optional
        The paths' ``d`` attributes as made elsewhere (``circlesub smooth``); the
        points then only size the viewBox and the default stroke width. With ``units``
        or ``page``, already in px.
    units, page : optional
        Without a canvas: the points are lengths in ``units`` and the drawing is laid
        out on ``page`` (:func:`circlesub.io.units.layout`; coordinates written in px).

    Returns
    -------
    list of bytes or memoryview
        Pieces which, concatenated, are the UTF-8 document (the bulk path data as views
        of one buffer, not copied again): an XML declaration, then the ``<svg>``
        element indented one element per line, attributes in alphabetical order, a
        newline at the end.  The canvas's
        ``width``/``height``/``viewBox`` are kept verbatim when it has any, else the
        viewBox is fitted to the data with a 5 % margin and width/height give it
        800 px on its longer side (or, with ``units`` or ``page``, its real size).
    """
    from circlesub.io.svg import to_pieces

    tree = svg_tree(
        refined,
        precision,
        path_style=path_style,
        tolerance=tolerance,
        path_data=path_data,
        units=units,
        page=page,
    )
    return to_pieces(tree)


def svg_tree(
    refined: Refined,
    precision: int,
    *,
    path_style: str = "polyline",
    tolerance: ArrayLike | None = None,
    layers: Sequence[Element] = (),
    fit: Sequence[NDArray[np.float64]] = (),
    path_data: Sequence[bytes] | None = None,
    units: str | None = None,
    page: Page | None = None,
) -> Element:
    """The ``<svg>`` element of :func:`svg_document`, with ``layers`` under the curves.

    Parameters
    ----------
    refined, precision, path_style, tolerance, path_data, units, page :
        As :func:`svg_document`.
    layers : sequence of Element
        Drawn first (beneath the polylines), in this order, right after ``<defs />``.
    fit : sequence of (k, 2) float
        Where there is no canvas, fit the viewBox to these points (their finite rows)
        instead of the polylines alone: everything the layers draw, and the polylines.

    Returns
    -------
    Element
        Serialised by :func:`circlesub.io.svg.to_bytes`.
    """
    from circlesub.io.svg import Comment, attribute_name_ok, comment_text, svg_root
    from circlesub.io.svg import xml_text as safe

    p = check_precision(precision)
    layout = _layout(refined)
    xy = np.asarray(refined.points, dtype=np.float64)[:, :2]
    if xy.shape[0]:
        low, high = _bounds(xy)
    else:  # nothing to draw: as a single point at the origin
        low = high = np.zeros(2)
    with np.errstate(over="ignore"):
        drawable = bool(
            np.isfinite(numerics.hypot(*(high - low))) and (np.abs(high - low) < 1e307).all()
        )
    if not drawable:
        raise DataError(
            "coordinates span more than the float range allows in an SVG viewBox; "
            "write CSV or JSON (--format), or scale the input down"
        )
    canvas = refined.canvas
    scale = 1.0
    if canvas is not None and any((canvas.width, canvas.height, canvas.view_box)):
        width, height, view_box = canvas.width, canvas.height, canvas.view_box
    elif units is not None or page is not None:
        from circlesub.io.units import layout as page_layout

        sized = page_layout(units, page, low, high, VIEWBOX_MARGIN, DERIVED_DIGITS)
        width, height, view_box, scale = sized.width, sized.height, sized.view_box, sized.scale
    else:
        corners = [_bounds(xy) for xy in _finite_rows(fit) if xy.shape[0]]
        if corners:
            lows, highs = zip(*corners, strict=True)
            width, height, view_box = _fitted_view_box(np.min(lows, 0), np.max(highs, 0))
        else:
            width, height, view_box = _fitted_view_box(low, high)
    root = svg_root(
        safe(width) if width else None,
        safe(height) if height else None,
        safe(view_box) if view_box else None,
    )
    root.extend(layers)

    default = _default_style(low * scale, high * scale)
    m = len(refined.ids)
    notes = (list(refined.notes) + [""] * m)[:m]
    styles = (list(refined.styles) + [{}] * m)[:m]
    data: list[bytes] | list[memoryview]
    if path_data is not None:
        data = list(path_data)
    elif path_style == "cubic":
        data = _cubic_path_data(refined, p, tolerance, scale)
    elif path_style == "arcs":
        data = _arc_path_data(refined, p, tolerance, scale)
    elif path_style == "polyline":
        data = _path_data(refined, layout, p, scale)
    else:
        raise ValueError(f"path_style must be polyline, cubic or arcs, not {path_style!r}")
    for name, d, style, note in zip(svg_ids(refined.ids), data, styles, notes, strict=True):
        if note:
            root.add(Comment(comment_text(note)))
        path = root.sub("path", {"d": cast("bytes | memoryview", d)})
        for key, value in (style or default).items():
            if key not in ("id", "d") and attribute_name_ok(key):
                path.attrs[key] = safe(str(value))
        path.attrs["id"] = name
    return root
