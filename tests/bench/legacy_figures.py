"""refine's comb and input layers as they were drawn before issue 12, for tests/bench/bench.py.

A frozen excerpt of cli/figures.py at 4694454 (the layers spliced into the writer's text
with regular expressions): the bench times the one-tree builder against it. Not used by
circlesub itself.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from circlesub.io.numfmt import Fixed, Labels, format_number, join_rows
from circlesub.model import Document, Refined

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
PAGE_DECIMALS = 2
CONTROL = "#8c8c8c"
INPUT = "#d62728"
COMB_FRACTION = 0.1
COMB_PERCENTILE = 95.0
COMB_HAIR = "#7ea6d8"
COMB_OUTLINE = "#1f5fb4"
HAIR_FRACTION = 0.001
OUTLINE_FRACTION = 0.0015
CONTROL_FRACTION = 0.0015
DOT_FRACTION = 0.005
DERIVED_DIGITS = 4


def _normalised(values: FloatArray) -> tuple[FloatArray, int]:
    """``values * 2**-e`` in [-1, 1] (exact) and ``e``, for overflow-free mapping."""
    finite = values[np.isfinite(values)]
    top = float(np.abs(finite).max()) if finite.size else 0.0
    e = int(np.frexp(top)[1]) if top > 0 else 0
    return np.ldexp(values, -e), e


def path_data(
    x: FloatArray, y: FloatArray, start: BoolArray, close: BoolArray, decimals: int
) -> str:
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
        return ""
    return join_rows(
        [
            Labels(["L", "M"], start.astype(np.intp)),
            Fixed(x, decimals),
            ",",
            Fixed(y, decimals),
            Labels(["", "Z"], close.astype(np.intp)),
        ]
    ).decode("ascii")


def segments_data(a: FloatArray, b: FloatArray, decimals: int) -> str:
    """``M a L b`` for each row: separate straight segments (hairs, ticks)."""
    if not a.shape[0]:
        return ""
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
    ).decode("ascii")


def dots_data(xy: FloatArray, radius: str, decimals: int) -> str:
    """Filled circles of radius ``radius`` (already formatted) at each row, as arcs."""
    if not xy.shape[0]:
        return ""
    r = float(radius)
    arcs = f"a{radius},{radius} 0 1,0 {_text(2 * r)},0a{radius},{radius} 0 1,0 -{_text(2 * r)},0"
    return join_rows(
        ["M", Fixed(xy[:, 0] - r, decimals), ",", Fixed(xy[:, 1], decimals), arcs]
    ).decode("ascii")


def _text(value: float, decimals: int = PAGE_DECIMALS) -> str:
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


def _runs(finite: BoolArray, first: BoolArray) -> BoolArray:
    """Where a subpath starts: a finite point after a gap or at its polyline's start."""
    previous = np.concatenate([[False], finite[:-1]])
    return finite & (first | ~previous)


@dataclass(frozen=True)
class Lines:
    """Polylines as flat arrays (points, offsets, closed), as in a Batch.

    Attributes
    ----------
    points : (N, d) float
    offsets : (m + 1,) int
    closed : (m,) bool
    """

    points: FloatArray
    offsets: NDArray[np.intp]
    closed: BoolArray

    @property
    def first(self) -> BoolArray:
        """(N,) True at the first point of each polyline."""
        out = np.zeros(len(self.points), dtype=bool)
        sizes = np.diff(self.offsets)
        out[self.offsets[:-1][sizes > 0]] = True
        return out

    @property
    def last(self) -> BoolArray:
        """(N,) True at the last point of each polyline."""
        out = np.zeros(len(self.points), dtype=bool)
        sizes = np.diff(self.offsets)
        out[self.offsets[1:][sizes > 0] - 1] = True
        return out

    @property
    def polyline(self) -> NDArray[np.intp]:
        """(N,) the polyline of each point."""
        return np.repeat(np.arange(len(self.closed)), np.diff(self.offsets))

    @classmethod
    def of_refined(cls, refined: Refined) -> Lines:
        return cls(
            np.asarray(refined.points, dtype=np.float64),
            np.asarray(refined.offsets, dtype=np.intp),
            np.asarray(refined.closed, dtype=bool),
        )

    @classmethod
    def of_document(cls, document: Document, closed: BoolArray) -> Lines:
        """The input polylines (the control polygons), closed as they were refined."""
        polys = [np.asarray(p.points, dtype=np.float64) for p in document.polylines]
        dim = polys[0].shape[1] if polys else 2
        sizes = [len(p) for p in polys]
        return cls(
            np.concatenate(polys) if polys else np.zeros((0, dim)),
            np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp),
            np.asarray(closed, dtype=bool),
        )


def _lines_path(lines: Lines, xy: FloatArray, decimals: int) -> str:
    """Path data of ``lines`` drawn at ``xy`` (their points mapped to the page)."""
    close = lines.last & lines.closed[lines.polyline]
    return path_data(xy[:, 0], xy[:, 1], lines.first, close, decimals)


@dataclass(frozen=True)
class Comb:
    """The hairs of a curvature comb (in data units).

    Attributes
    ----------
    base, tip : (k, 2) float
        Each hair's foot (a refined point, x-y) and its tip.
    start, close : (k,) bool
        For the outline through the tips: where a run starts, where it closes (``Z``).
    scale : float
        Hair length per unit of curvature actually used.
    """

    base: FloatArray
    tip: FloatArray
    start: BoolArray
    close: BoolArray
    scale: float


def comb(
    lines: Lines, kappa: FloatArray, scale: float | None = None, side: str = "outside"
) -> Comb:
    """The curvature comb of refined polylines (see the module docstring).

    Parameters
    ----------
    lines : Lines
        The refined polylines, 2D or 3D (drawn as their x-y projection).
    kappa : (N,) float
        Their discrete curvature (signed in 2D; NaN where undefined: no hair).
    scale : float, optional
        Hair length per unit of curvature (data units squared); default automatic.
    side : {"outside", "centre"}
        Hairs away from the centre of curvature, or towards it.

    Returns
    -------
    Comb
    """
    from circlesub.schemes.batch import Topology

    if side not in ("outside", "centre"):
        raise ValueError(f"side must be outside or centre, not {side!r}")
    p = lines.points
    n = len(p)
    topo = Topology.of(lines.offsets, lines.closed)
    index = np.arange(n)
    prev = np.where(topo.prev >= 0, topo.prev, index)
    nxt = np.where(topo.nxt >= 0, topo.nxt, index)
    q, _ = _normalised(p)  # unit directions are scale-free: compute them in [-1, 1]
    if p.shape[1] == 2:
        tangent = _unit(q[nxt] - q[prev])  # central difference; one-sided at open ends
        towards = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)  # left normal
        signed = kappa  # kappa > 0: the centre is on the left
    else:
        towards = _unit(_unit(q[nxt] - q) - _unit(q - q[prev]))[:, :2]  # to the centre
        signed = np.abs(kappa)
    keep = np.isfinite(kappa)
    sign = -1.0 if side == "outside" else 1.0
    if scale is None:
        scale = auto_comb_scale(p, kappa)
    with np.errstate(over="ignore", invalid="ignore"):
        hair = (sign * scale) * signed[:, None] * towards
    hair[~keep | ~np.isfinite(hair).all(axis=1)] = 0.0
    base = p[:, :2]
    tip = base + hair
    start = _runs(keep, lines.first)
    close = lines.last & lines.closed[lines.polyline] & keep
    closed_all = np.bincount(lines.polyline[~keep], minlength=len(lines.closed)) == 0
    close &= closed_all[lines.polyline]  # close only a polyline whose every hair exists
    return Comb(base[keep], tip[keep], start[keep], close[keep], float(scale))


def auto_comb_scale(points: FloatArray, kappa: FloatArray) -> float:
    """The default comb scale: the 95th-percentile hair is 10 % of the diagonal."""
    size = _diagonal(points)
    magnitude = np.abs(kappa[np.isfinite(kappa)])
    magnitude = magnitude[magnitude > 0]
    if not magnitude.size or size == 0:
        return 1.0
    typical = float(np.percentile(magnitude, COMB_PERCENTILE))
    with np.errstate(over="ignore"):
        scale = COMB_FRACTION * size / typical
    return scale if math.isfinite(scale) else float(np.finfo(np.float64).max)


def _unit(v: FloatArray) -> FloatArray:
    length = np.sqrt(np.einsum("ij,ij->i", v, v))
    return np.divide(v, length[:, None], out=np.zeros_like(v), where=length[:, None] > 0)


def _diagonal(points: FloatArray) -> float:
    """The x-y bounding-box diagonal, without overflow in the squares."""
    if not points.shape[0]:
        return 0.0
    xy = points[:, :2]
    size = xy.max(axis=0) - xy.min(axis=0)
    with np.errstate(over="ignore"):
        return float(np.hypot(*size))


def refine_svg_extras(
    svg: str,
    refined: Refined,
    kappa: FloatArray,
    precision: int,
    *,
    control: Lines | None = None,
    comb_scale: float | None = None,
    comb_side: str = "outside",
    draw_comb: bool = False,
) -> str:
    """``svg`` (the writer's refine output) with a comb and/or the control polygon.

    The layers go first in the document, under the refined curve: the control polygon
    (grey, dashed) with its points (red dots), then the comb's hairs and outline. They
    are drawn in the SVG's data units, with strokes scaled to the drawing's diagonal.

    Parameters
    ----------
    svg : str
        The document :func:`circlesub.io.writers.svg_document` wrote.
    refined : Refined
    kappa : (N,) float
        The curvature at the refined points.
    precision : int
        Decimals of the coordinates (as the writer's).
    control : Lines, optional
        The input polylines: drawn when given.
    comb_scale, comb_side :
        As :func:`comb`.
    draw_comb : bool
        Draw the comb.

    Returns
    -------
    str
        The decorated document.
    """
    lines = Lines.of_refined(refined)
    everything = (
        lines.points if control is None else np.concatenate([lines.points, control.points])
    )
    diagonal = _diagonal(everything) or 1.0
    layers = []
    drawn = [lines.points[:, :2]]
    if control is not None:
        layers.append(_control_layer(control, diagonal, precision))
        reach = DOT_FRACTION * diagonal
        drawn += [control.points[:, :2] - reach, control.points[:, :2] + reach]
    if draw_comb:
        hairs = comb(lines, kappa, comb_scale, comb_side)
        layers.append(_comb_layer(hairs, diagonal, precision))
        drawn.append(hairs.tip)
    text = "".join(_indented(layer) for layer in layers)
    found = re.search(r"\n(  )?<defs ?/>\n", svg)
    at = found.end() if found else svg.index(">", svg.index("<svg")) + 1
    svg = svg[:at] + text + svg[at:]
    canvas = refined.canvas
    if canvas is None or not any((canvas.width, canvas.height, canvas.view_box)):
        svg = _refit(svg, np.concatenate(drawn))  # the writer fitted the curve alone
    return svg


def _refit(svg: str, xy: FloatArray) -> str:
    """``svg`` with its fitted width, height and viewBox made to cover ``xy`` too."""
    from legacy_writers import _fitted_view_box

    xy = xy[np.isfinite(xy).all(axis=1)]
    if not xy.shape[0]:
        return svg
    width, height, view_box = _fitted_view_box(xy.min(axis=0), xy.max(axis=0))
    start = svg.index("<svg")
    end = svg.index(">", start)
    tag = svg[start:end]
    for name, value in (("width", width), ("height", height), ("viewBox", view_box)):
        tag = re.sub(rf'(\s{name}=")[^"]*(")', rf"\g<1>{value}\g<2>", tag, count=1)
    return svg[:start] + tag + svg[end:]


def _control_layer(control: Lines, diagonal: float, precision: int) -> ET.Element:
    group = ET.Element("g", {"id": "input"})
    width = significant(CONTROL_FRACTION * diagonal)
    dash = significant(4 * CONTROL_FRACTION * diagonal)
    d = _lines_path(control, control.points[:, :2], precision)
    if d:
        ET.SubElement(
            group,
            "path",
            {
                "d": d,
                "fill": "none",
                "id": "input-polygon",
                "stroke": CONTROL,
                "stroke-dasharray": f"{dash} {dash}",
                "stroke-linejoin": "round",
                "stroke-width": width,
            },
        )
    radius = significant(DOT_FRACTION * diagonal)
    dots = dots_data(control.points[:, :2], radius, max(precision, _decimals_for(radius)))
    if dots:
        ET.SubElement(group, "path", {"d": dots, "fill": INPUT, "id": "input-points"})
    return group


def _decimals_for(text: str) -> int:
    """Decimals that keep a derived size's digits when its centre coordinates are cut."""
    value = float(text)
    return min(max(DERIVED_DIGITS - 1 - math.floor(math.log10(value)), 0), 12) if value else 0


def _comb_layer(hairs: Comb, diagonal: float, precision: int) -> ET.Element:
    group = ET.Element("g", {"id": "comb"})
    hair_d = segments_data(hairs.base, hairs.tip, precision)
    if hair_d:
        ET.SubElement(
            group,
            "path",
            {
                "d": hair_d,
                "fill": "none",
                "id": "comb-hairs",
                "stroke": COMB_HAIR,
                "stroke-width": significant(HAIR_FRACTION * diagonal),
            },
        )
    outline = path_data(hairs.tip[:, 0], hairs.tip[:, 1], hairs.start, hairs.close, precision)
    if outline:
        ET.SubElement(
            group,
            "path",
            {
                "d": outline,
                "fill": "none",
                "id": "comb-outline",
                "stroke": COMB_OUTLINE,
                "stroke-linejoin": "round",
                "stroke-width": significant(OUTLINE_FRACTION * diagonal),
            },
        )
    return group


def _indented(element: ET.Element) -> str:
    """One top-level element as the writer indents its children (two spaces)."""
    ET.indent(element, space="  ", level=1)
    return "  " + ET.tostring(element, encoding="unicode") + "\n"
