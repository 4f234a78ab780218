"""DXF output: each curve one ``LWPOLYLINE`` (lines, and circular arcs as bulges).

A cutter, laser or CAD program reads lines and arcs, not splines; so:

- an arc piece is a bulge: ``tan(theta / 4)`` of its signed included angle ``theta``
  (positive counter-clockwise), 0 a straight line (:class:`DxfCurve`, the shape of
  :class:`circlesub.schemes.arcs.Arcs`);
- ``path_style: polyline`` writes the refined points, every bulge 0;
- ``path_style: cubic`` and ``smooth``'s cubic Béziers are flattened into points, each
  cubic cut into as few equal parameter steps as keep the chords within what the fit
  left of the tolerance (:func:`chord_tolerance`), so that the points written keep
  the tolerance as the curve does (:func:`circlesub.schemes.flatten_path`); no SPLINE
  entity.

Coordinates: y points up in DXF, down in SVG: SVG input is written with y negated (the
drawing as seen, not mirrored; a bulge's sign flips with it). Other inputs are written
as they are. Units (``$INSUNITS``): from an SVG's ``width``/``height`` when both are in
one of ``mm``, ``cm``, ``in`` (the coordinates then scaled from user units to that unit:
by the viewBox, or CSS's 96 px to the inch without one; :func:`svg_units`); else none
(``$INSUNITS`` 0, unitless), the coordinates as they are. CSV and JSON coordinates are
in ``--units`` when it is ``mm``, ``cm`` or ``in`` (written as they are, with that
``$INSUNITS``), else unitless.

Layers: one per group (:attr:`circlesub.model.Polyline.group`: an SVG ``<g>``'s label or
id, a GeoJSON feature's id, a CSV ``polyline`` value, a JSON ``id``), else one named
after the input file. Names are made valid DXF layer names (:func:`layer_name`).

Bytes: the same input gives the same file. DXF R2000 (AC1015, the first with
LWPOLYLINE) written by ezdxf with its fixed metadata (no ``$TDCREATE``/``$TDUPDATE``
times, the constant ``$FINGERPRINTGUID``/``$VERSIONGUID``), handles in creation order;
numbers rounded to ``precision`` decimals by :mod:`circlesub.io.numfmt`, then printed by
ezdxf as Python's shortest ``repr`` of that float (exact, CPU-independent).
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from circlesub.errors import ConfigError, DataError
from circlesub.io.numfmt import check_precision, format_fixed_list
from circlesub.schemes import flatten_path

if TYPE_CHECKING:
    from circlesub.model import Canvas, Document, Refined
    from circlesub.schemes import Path

__all__ = [
    "ArcsLike",
    "DxfCurve",
    "Placement",
    "arcs_dxf",
    "dxf_document",
    "layer_name",
    "placement",
    "refined_dxf",
    "smoothed_dxf",
    "svg_units",
]

#: $INSUNITS codes of the DXF reference (0 is unitless).
INSUNITS = {"in": 1, "mm": 4, "cm": 5}
#: The document units of an SVG length, in CSS px (96 to the inch).
PX_PER = {"in": 96.0, "mm": 96.0 / 25.4, "cm": 96.0 / 2.54}
#: Decimals of a bulge (dimensionless: its rounding moves an arc's middle by at most
#: 2.5e-13 of its chord, whatever --precision is).
BULGE_PRECISION = 12
#: Flattened cubics: every chord within this fraction of the tolerance of its cubic at
#: most, and within what the fit left of the tolerance; but never finer than
#: FLATTEN_FLOOR of it (a fit that used more than all but that of the tolerance keeps
#: it, written, to within that).
FLATTEN_FRACTION = 0.1
FLATTEN_FLOOR = 1e-3
#: Characters a DXF layer name may not hold (AutoCAD's symbol-table rules).
_BAD_LAYER = re.compile(r'[<>/\\":;?*|=`\x00-\x1f]')
_LENGTH = re.compile(r"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*([a-z%]*)\s*")


@dataclass(frozen=True, eq=False)
class DxfCurve:
    """One LWPOLYLINE: the data of :class:`circlesub.schemes.arcs.Arcs`, and its layer.

    Attributes
    ----------
    vertices : (m, 2) float
    bulges : (m - 1,) float or None
        Bulge of the piece ``vertices[k] -> vertices[k + 1]``; None: all straight.
    closed : bool
        Closed back to ``vertices[0]``: when ``vertices[-1] == vertices[0]`` the last
        piece is that closing piece, else a straight closing line is added.
    layer : str
    """

    vertices: NDArray[np.float64]
    bulges: NDArray[np.float64] | None
    closed: bool
    layer: str


def layer_name(raw: str | None, fallback: str) -> str:
    """``raw`` as a valid DXF layer name: characters DXF refuses become ``_``, at most
    255 characters; empty or None gives ``fallback`` (made valid the same way)."""
    name = _BAD_LAYER.sub("_", (raw or "").strip())[:255]
    if name:
        return name
    return _BAD_LAYER.sub("_", fallback.strip())[:255] or "0"


def svg_units(canvas: Canvas | None) -> tuple[str | None, float]:
    """The DXF unit of an SVG drawing and the scale from its user units to it.

    Both ``width`` and ``height`` in one of ``mm``, ``cm``, ``in``: that unit; the scale
    is the viewBox's (the smaller of width / viewBox width and height / viewBox height,
    SVG's default ``meet``), or CSS's px to that unit without a viewBox. Anything else
    (px, pt, percentages, no size): ``(None, 1.0)``, unitless.
    """
    if canvas is None or not canvas.width or not canvas.height:
        return None, 1.0
    sizes = [_LENGTH.fullmatch(canvas.width), _LENGTH.fullmatch(canvas.height)]
    if sizes[0] is None or sizes[1] is None:
        return None, 1.0
    unit = sizes[0].group(2)
    if unit not in INSUNITS or sizes[1].group(2) != unit:
        return None, 1.0
    width, height = float(sizes[0].group(1)), float(sizes[1].group(1))
    if not canvas.view_box:
        return unit, 1.0 / PX_PER[unit]
    box = canvas.view_box.replace(",", " ").split()
    try:
        vw, vh = float(box[2]), float(box[3])
    except (IndexError, ValueError):
        return None, 1.0
    if not (vw > 0 and vh > 0 and width > 0 and height > 0):
        return None, 1.0
    return unit, min(width / vw, height / vh)


def _rounded(values: NDArray[np.float64], precision: int) -> list[float]:
    """``values`` rounded to ``precision`` decimals exactly as the text writers print them."""
    return [float(t) for t in format_fixed_list(values, precision)]


def _ezdxf() -> Any:
    try:
        import ezdxf
    except ImportError:
        raise ConfigError(
            "DXF output needs ezdxf: pip install 'circlesub[dxf]'", "--format"
        ) from None
    return ezdxf


def dxf_document(
    curves: Sequence[DxfCurve],
    precision: int,
    units: str | None = None,
) -> bytes:
    """The curves as an ASCII DXF R2000 file, one LWPOLYLINE each (see the module docstring).

    Parameters
    ----------
    curves : sequence of DxfCurve
        In the order written; a layer is added for each name the first time it is met.
    precision : int
        Decimals of the coordinates and bulges, ``0..12``.
    units : {"mm", "cm", "in"} or None
        ``$INSUNITS``; None: unitless.

    Returns
    -------
    bytes
        UTF-8, ``\\n`` line ends.
    """
    p = check_precision(precision)
    ezdxf = _ezdxf()
    fixed = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True  # no clock, no random GUIDs
    try:
        doc = ezdxf.new("R2000", setup=False)
        doc.units = INSUNITS.get(units or "", 0)
        if units is not None:
            doc.header["$MEASUREMENT"] = 0 if units == "in" else 1
        msp = doc.modelspace()
        for curve in curves:
            if curve.layer not in doc.layers:
                doc.layers.add(curve.layer)
            msp.add_lwpolyline(
                _lw_points(curve, p),
                format="xyb",
                close=curve.closed,
                dxfattribs={"layer": curve.layer},
            )
        stream = io.StringIO()
        doc.write(stream)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = fixed
    return stream.getvalue().encode("utf-8")


def _lw_points(curve: DxfCurve, precision: int) -> list[tuple[float, float, float]]:
    """``(x, y, bulge)`` per LWPOLYLINE vertex; the bulge is of the piece after it."""
    xy = np.asarray(curve.vertices, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2 or not np.isfinite(xy).all():
        raise ValueError("vertices must be finite (m, 2)")
    m = len(xy)
    bulges = np.zeros(m, dtype=np.float64)
    if curve.bulges is not None:
        given = np.asarray(curve.bulges, dtype=np.float64)
        if given.shape != (max(m - 1, 0),) or not np.isfinite(given).all():
            raise ValueError(f"bulges must be finite ({max(m - 1, 0)},), got {given.shape}")
        bulges[: m - 1] = given
    if curve.closed and m > 1 and (xy[-1] == xy[0]).all():
        xy, bulges = xy[:-1], bulges[:-1]  # the closing piece is the last vertex's
    if not len(xy):
        raise DataError("a curve without points cannot be written as DXF")
    xs = _rounded(xy[:, 0], precision)
    ys = _rounded(xy[:, 1], precision)
    bs = _rounded(bulges, BULGE_PRECISION)
    return list(zip(xs, ys, bs, strict=True))


# --------------------------------------------------------------------------- from the jobs


@dataclass(frozen=True)
class Placement:
    """How one document's coordinates and groups go into the DXF file.

    Attributes
    ----------
    layers : list of str
        Per polyline, its layer.
    units : str or None
    scale : float
        User units to ``units``.
    flip : bool
        Negate y (SVG input).
    """

    layers: list[str]
    units: str | None
    scale: float
    flip: bool

    def place(
        self, xy: NDArray[np.float64], bulges: NDArray[np.float64] | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """``xy`` and ``bulges`` in the DXF file's coordinates (scaled; y up)."""
        out = np.array(xy, dtype=np.float64)
        if self.scale != 1.0:
            out *= self.scale
        if self.flip:
            out[:, 1] = -out[:, 1]
            if bulges is not None:
                bulges = -np.asarray(bulges, dtype=np.float64)
        return out, bulges

    def curve(
        self, k: int, xy: NDArray[np.float64], bulges: NDArray[np.float64] | None, closed: bool
    ) -> DxfCurve:
        """Polyline ``k`` as a :class:`DxfCurve` on its layer."""
        out, b = self.place(xy, bulges)
        return DxfCurve(out, b, closed, self.layers[k])


def placement(document: Document, units: str | None = None) -> Placement:
    """Layers, units and orientation of ``document``'s DXF output (the module docstring);
    ``units``: ``--units``, the unit of CSV and JSON coordinates (px: none)."""
    from pathlib import PurePath

    source = document.source
    fallback = "stdin" if source == "<stdin>" else PurePath(source).stem
    layers = [layer_name(p.group, fallback) for p in document.polylines]
    svg = document.canvas is not None  # only SVG input has a canvas
    if svg:
        unit, scale = svg_units(document.canvas)
    else:
        unit, scale = (units if units in INSUNITS else None), 1.0
    return Placement(layers, unit, scale, flip=svg)


def _two_d(points: NDArray[np.float64]) -> None:
    if np.shape(points)[1] != 2:
        raise DataError("DXF output is 2-d (LWPOLYLINE): write the 3-d points as CSV or JSON")


class ArcsLike(Protocol):
    """The data of :class:`circlesub.schemes.arcs.Arcs` (one curve as lines and arcs)."""

    @property
    def vertices(self) -> NDArray[np.float64]: ...
    @property
    def bulges(self) -> NDArray[np.float64]: ...
    @property
    def closed(self) -> bool: ...


def arcs_dxf(arcs: Sequence[ArcsLike], where: Placement, precision: int) -> bytes:
    """Curves fitted as lines and arcs (``path_style: arcs``), one per polyline in
    document order, as DXF: each an LWPOLYLINE with its bulges."""
    curves = [where.curve(k, a.vertices, a.bulges, a.closed) for k, a in enumerate(arcs)]
    return dxf_document(curves, precision, where.units)


def refined_dxf(
    refined: Refined,
    where: Placement,
    precision: int,
    path_style: str = "polyline",
    tolerance: NDArray[np.float64] | None = None,
) -> bytes:
    """``circlesub refine``'s polylines as DXF: the refined points (``polyline``) or the
    fitted cubics flattened (``cubic``; :func:`circlesub.schemes.flatten_path`); ``arcs``
    goes through :func:`arcs_dxf`, with the arcs fitted to the refined points."""
    _two_d(refined.points)
    points = np.asarray(refined.points, dtype=np.float64)
    offsets = np.asarray(refined.offsets).tolist()
    closed = np.asarray(refined.closed, dtype=bool).tolist()
    curves: list[DxfCurve] = []
    if path_style == "cubic":
        from circlesub.io.writers import path_tolerances, refined_cubics

        cubics = refined_cubics(refined, tolerance)
        tol = path_tolerances(refined, tolerance, "cubic")
        chords = chord_tolerance(tol, cubics.deviation)
        segs = cubics.offsets.tolist()
        for k in range(len(refined.ids)):
            controls = cubics.controls[segs[k] : segs[k + 1]]
            straight = np.zeros(len(controls), dtype=bool)
            xy = flatten_path(cubics.start[k], controls, straight, float(chords[k]))
            curves.append(where.curve(k, xy, None, closed[k]))
    elif path_style == "polyline":
        for k in range(len(refined.ids)):
            curves.append(where.curve(k, points[offsets[k] : offsets[k + 1]], None, closed[k]))
    elif path_style == "arcs":
        from circlesub.io.writers import refined_arcs

        return arcs_dxf(refined_arcs(refined, tolerance), where, precision)
    else:
        raise ConfigError(f"DXF output takes path_style polyline, cubic or arcs, not {path_style}")
    return dxf_document(curves, precision, where.units)


def chord_tolerance(tolerance: ArrayLike, used: ArrayLike) -> NDArray[np.float64]:
    """How far the chords of a flattened fit may stray from it: what the fit ``used`` of
    its ``tolerance`` (its largest distance, either way) leaves, at most
    ``FLATTEN_FRACTION`` and at least ``FLATTEN_FLOOR`` of the tolerance. A point is then
    at most ``used`` plus that from the chords, and the chords from the stroke."""
    tol = np.asarray(tolerance, dtype=np.float64)
    left = tol - np.asarray(used, dtype=np.float64)
    return np.clip(left, FLATTEN_FLOOR * tol, FLATTEN_FRACTION * tol)


def smoothed_dxf(
    paths: Sequence[Path],
    tolerances: Sequence[float],
    used: Sequence[float],
    where: Placement,
    precision: int,
) -> bytes:
    """``circlesub smooth``'s fitted paths as DXF, each flattened within what its fit
    left of its tolerance (:func:`chord_tolerance`; :func:`circlesub.schemes.flatten_path`)."""
    curves = []
    chords = chord_tolerance(tolerances, used).tolist()
    for k, (path, tol) in enumerate(zip(paths, chords, strict=True)):
        xy = flatten_path(path.start, path.controls, path.straight, tol)
        curves.append(where.curve(k, xy, None, path.closed))
    return dxf_document(curves, precision, where.units)
