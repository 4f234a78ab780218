"""Figures: curvature plots, scheme comparisons and curvature combs, as SVG text.

Pure functions: arrays in, a whole SVG document (or its extra layers) out, byte-stable
for the same input. Numbers are formatted in bulk by :mod:`circlesub.numfmt`; no point is
formatted one by one.

Two coordinate systems are used:

- **page px** for :func:`plot_figure` and :func:`compare_figure`: the data are mapped
  to pixels here (equal aspect for the curve, an affine map per axis for the plot), so
  fonts, strokes and dots are in px and look the same whatever the data's units (1e-9
  or 1e9). The mapping first scales the data by a power of two (exact) so that the
  arithmetic neither overflows nor underflows near the ends of the float range.
- **data units** for :func:`refine_svg_extras`, which decorates the SVG that
  ``circlesub refine`` writes (its viewBox is in data units): stroke widths and dot
  sizes are fractions of the drawing's diagonal, like the writer's own stroke width.

Curvature comb (porcupine): at every refined point with a defined curvature, a hair
along the normal of length ``|kappa| * scale``; ``side="outside"`` puts the hairs on
the side away from the centre of curvature (the usual CAD convention: a convex arc
grows its comb outwards), ``side="centre"`` towards it. The hairs' tips are joined by
the comb's outline. The automatic scale makes the hair at the 95th percentile of
``|kappa|`` :data:`COMB_FRACTION` of the drawing's diagonal (a percentile, not the
maximum, so that one sharp corner does not flatten the rest of the comb).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import svgwrite
from numpy.typing import NDArray

from circlesub.model import Document, Refined
from circlesub.numfmt import Fixed, Labels, format_fixed_list, format_number, join_rows

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

# ----------------------------------------------------------------------- page style

FONT_FAMILY = "DejaVu Sans, Liberation Sans, Arial, Helvetica, sans-serif"
TITLE_SIZE = 14.0  # px
TEXT_SIZE = 12.0  # px: axis labels, subtitles
TICK_SIZE = 11.0  # px: tick labels
#: Conservative advance of one character, in em, for layout (DejaVu Sans digits: 0.64).
CHAR_EM = 0.64
#: Decimals of page coordinates (px): 1/100 px is far below what a screen shows.
PAGE_DECIMALS = 2

INK = "#222222"
GRID = "#e3e3e3"
MUTED = "#666666"
CONTROL = "#8c8c8c"  # control polygon
INPUT = "#d62728"  # input points and their marks on the s axis
#: Colours of the polylines of a document, in order (then repeated).
PALETTE = ("#1f4e9c", "#2ca02c", "#9467bd", "#e07b00", "#17becf", "#8c564b")

MARGIN = 16.0  # px around the figure
PANEL_GAP = 24.0  # px between compare panels
CURVE_WIDTH = 1.6  # px
PLOT_WIDTH = 1.4  # px
CONTROL_WIDTH = 1.0  # px
DOT_RADIUS = 2.6  # px
MARK_LENGTH = 7.0  # px: input marks on the s axis
TICK_LENGTH = 4.0  # px

# ----------------------------------------------------------------------- comb style

#: The automatic comb: the 95th-percentile hair is this fraction of the diagonal.
COMB_FRACTION = 0.1
COMB_PERCENTILE = 95.0
COMB_HAIR = "#7ea6d8"
COMB_OUTLINE = "#1f5fb4"
#: Stroke widths and dot radius of refine's extra layers, as fractions of the diagonal.
HAIR_FRACTION = 0.001
OUTLINE_FRACTION = 0.0015
CONTROL_FRACTION = 0.0015
DOT_FRACTION = 0.005
#: Significant digits of derived sizes (stroke widths, radii) in data units.
DERIVED_DIGITS = 4

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


# ----------------------------------------------------------------------- nice numbers


def nice_step(span: float, count: int) -> float:
    """The "nice" step (1, 2 or 5 times a power of ten) giving about ``count`` ticks.

    Heckbert's nice numbers (Graphics Gems, 1990): the raw step ``span / count`` is
    rounded to the nearest 1, 2, 5 or 10 times its power of ten.

    Parameters
    ----------
    span : float
        ``hi - lo`` of the axis, positive and finite.
    count : int
        Wanted number of intervals, at least 1.
    """
    raw = span / max(count, 1)
    exponent = math.floor(math.log10(raw))
    fraction = float(_shift10(raw, -exponent))
    if fraction < 1.5:
        nice = 1.0
    elif fraction < 3.0:
        nice = 2.0
    elif fraction < 7.0:
        nice = 5.0
    else:
        nice = 10.0
    return float(_shift10(nice, exponent))


@dataclass(frozen=True)
class Ticks:
    """Tick positions on an axis and their labels.

    Attributes
    ----------
    values : (k,) float
        Multiples of ``step`` inside ``[lo, hi]`` of the axis.
    step : float
    labels : list of str
        The values divided by ``10**exponent``, fixed-point, as few decimals as the
        step needs.
    exponent : int
        The power of ten factored out of the labels (0 unless they would be long);
        the axis label shows it as ``×10ⁿ``.
    """

    values: FloatArray
    step: float
    labels: list[str]
    exponent: int

    @property
    def widest(self) -> float:
        """Estimated width in px of the longest label at :data:`TICK_SIZE`."""
        return text_width(max(self.labels, key=len, default=""), TICK_SIZE)


def ticks(lo: float, hi: float, count: int) -> Ticks:
    """Nice ticks for the axis ``[lo, hi]`` (``lo < hi``), about ``count`` intervals."""
    return ticks_every(lo, hi, nice_step(hi - lo, count))


def ticks_every(lo: float, hi: float, step: float) -> Ticks:
    """The multiples of ``step`` in ``[lo, hi]``, labelled."""
    first = math.ceil(lo / step - 1e-9)
    last = math.floor(hi / step + 1e-9)
    values = np.arange(first, last + 1, dtype=np.float64) * step
    values[values == 0] = 0.0  # no -0
    return Ticks(values, step, *_labels(values, step))


def _labels(values: FloatArray, step: float) -> tuple[list[str], int]:
    top = float(np.abs(values).max()) if values.size else 0.0
    exponent = 0
    if top >= 1e5 or (top > 0 and step < 1e-3):
        exponent = math.floor(math.log10(top))
    mantissa_step = _shift10(step, -exponent)
    decimals = min(max(0, -math.floor(math.log10(mantissa_step) + 1e-9)), 12)
    return format_fixed_list(_shift10(values, -exponent), decimals), exponent


def _shift10(x: FloatArray | float, exponent: int) -> FloatArray | float:
    """``x * 10**exponent`` without overflowing the power itself (``|exponent| > 308``)."""
    if abs(exponent) <= 300:
        return x * 10.0**exponent
    half = exponent // 2
    return x * 10.0**half * 10.0 ** (exponent - half)


def text_width(text: str, size: float) -> float:
    """A generous estimate of the rendered width of ``text`` in px."""
    return len(text) * size * CHAR_EM


def times_ten(exponent: int) -> str:
    """`` (×10ⁿ)`` for a label, or ``""`` for exponent 0."""
    return f" (×10{str(exponent).translate(_SUPERSCRIPT)})" if exponent else ""


# ----------------------------------------------------------------------- mapping


def _normalised(values: FloatArray) -> tuple[FloatArray, int]:
    """``values * 2**-e`` in [-1, 1] (exact) and ``e``, for overflow-free mapping."""
    finite = values[np.isfinite(values)]
    top = float(np.abs(finite).max()) if finite.size else 0.0
    e = int(np.frexp(top)[1]) if top > 0 else 0
    return np.ldexp(values, -e), e


@dataclass(frozen=True)
class Axis:
    """An affine map from data ``[lo, hi]`` to page ``[start, stop]`` (px)."""

    lo: float
    hi: float
    start: float
    stop: float

    def __call__(self, values: FloatArray) -> FloatArray:
        v = np.asarray(values, dtype=np.float64)
        both = np.concatenate([v.ravel(), [self.lo, self.hi]])
        q, _ = _normalised(both)
        lo, hi = q[-2], q[-1]
        span = hi - lo
        if span <= 0:
            return np.full(v.shape, (self.start + self.stop) / 2)
        return self.start + (q[:-2].reshape(v.shape) - lo) / span * (self.stop - self.start)


def fit_box(
    xy: FloatArray, left: float, top: float, width: float, height: float, y_up: bool
) -> FloatArray:
    """Map points into the box with equal aspect, centred; ``y_up`` flips y.

    Parameters
    ----------
    xy : (n, 2) float
    left, top, width, height : float
        The box on the page, px.
    y_up : bool
        True for mathematical axes (y grows upwards), False for SVG's (downwards).

    Returns
    -------
    (n, 2) float
        Page coordinates.
    """
    if not xy.shape[0]:
        return xy.copy()
    q, _ = _normalised(xy)  # one exponent for both axes keeps the aspect exact
    low = q.min(axis=0)
    size = q.max(axis=0) - low
    big = float(size.max())
    if big <= 0:  # one point (or all equal): the centre of the box
        return np.tile([left + width / 2, top + height / 2], (xy.shape[0], 1))
    scale = min(
        width / size[0] if size[0] > 0 else math.inf,
        height / size[1] if size[1] > 0 else math.inf,
    )
    page = (q - low) * scale
    pad = (np.array([width, height]) - size * scale) / 2
    x = left + pad[0] + page[:, 0]
    y = top + pad[1] + (size[1] * scale - page[:, 1] if y_up else page[:, 1])
    return np.stack([x, y], axis=1)


def box_height(xy: FloatArray, width: float, least: float, most: float) -> float:
    """The height of a box ``width`` wide that fits ``xy`` at equal aspect, clamped."""
    if not xy.shape[0]:
        return least
    q, _ = _normalised(xy)
    size = q.max(axis=0) - q.min(axis=0)
    if size[0] <= 0:
        return most if size[1] > 0 else least
    return min(max(width * float(size[1] / size[0]), least), most)


# ----------------------------------------------------------------------- path text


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


# ----------------------------------------------------------------------- polylines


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


# ----------------------------------------------------------------------- comb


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
    from circlesub.schemes import Topology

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


# ----------------------------------------------------------------------- refine extras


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
        The document :func:`circlesub.writers.svg_document` wrote.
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
    from circlesub.writers import _fitted_view_box  # the writer's own fit, for the same look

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


# ----------------------------------------------------------------------- panels


@dataclass(frozen=True)
class Panel:
    """One refined document to draw: its curve, control polygon and curvature.

    Attributes
    ----------
    title : str
        Bold first line (the scheme, or the file).
    subtitle : list of str
        Smaller lines under it (options, depth, sizes).
    curve : Lines
        The refined polylines.
    s, kappa : (N,) float
        Arc length and curvature at each refined point.
    control : Lines
        The input polylines.
    marks : (K,) float
        Arc length of each input point's place on the refined curve.
    mark_polyline : (K,) int
        The polyline of each mark.
    """

    title: str
    subtitle: list[str]
    curve: Lines
    s: FloatArray
    kappa: FloatArray
    control: Lines
    marks: FloatArray
    mark_polyline: NDArray[np.intp]


def input_marks(
    curve: Lines, s: FloatArray, control: Lines, is_input: BoolArray, interpolating: bool
) -> tuple[FloatArray, NDArray[np.intp]]:
    """Arc length of the input points on the refined curve, and their polylines.

    An interpolating scheme keeps the input points (``is_input``); for an
    approximating one each input point is marked at the refined point nearest to it
    (in its own polyline), which for B-splines is the image of the control point.
    """
    if interpolating:
        where = np.flatnonzero(is_input)
        return s[where], curve.polyline[where]
    marks, owners = [], []
    for k in range(len(curve.closed)):  # per polyline; each one is whole-array
        a, b = curve.offsets[k], curve.offsets[k + 1]
        c, d = control.offsets[k], control.offsets[k + 1]
        if a == b or c == d:
            continue
        pts, ctl = curve.points[a:b], control.points[c:d]
        chunk = max(1, 2_000_000 // (b - a))
        nearest = np.concatenate(
            [
                np.argmin(((ctl[i : i + chunk, None, :] - pts[None]) ** 2).sum(-1), axis=1)
                for i in range(0, d - c, chunk)
            ]
        )
        marks.append(s[a:b][nearest])
        owners.append(np.full(d - c, k, dtype=np.intp))
    if not marks:
        return np.zeros(0), np.zeros(0, dtype=np.intp)
    return np.concatenate(marks), np.concatenate(owners)


def _trace(panel: Panel) -> tuple[FloatArray, FloatArray, BoolArray, NDArray[np.intp]]:
    """Curvature against arc length, a closed polyline's first point repeated at its end.

    Returns s, kappa, the subpath starts (a new polyline or after an undefined
    value) and the polyline of each sample.
    """
    curve = panel.curve
    s, kappa, owner, first = panel.s, panel.kappa, curve.polyline, curve.first
    closing = np.flatnonzero(curve.last & curve.closed[owner])  # last points of closed ones
    if closing.size:
        begin = curve.offsets[:-1][owner[closing]]
        q, e = _normalised(curve.points)  # no overflow in the squares
        edge = np.ldexp(np.linalg.norm(q[begin] - q[closing], axis=1), e)
        at = closing + 1
        s = np.insert(s, at, s[closing] + edge)
        kappa = np.insert(kappa, at, kappa[begin])
        owner = np.insert(owner, at, owner[closing])
        first = np.insert(first, at, False)
    return s, kappa, _runs(np.isfinite(kappa), first), owner


@dataclass(frozen=True)
class _Sizes:
    """The layout of one column (panel) of a figure, in px."""

    width: float
    curve_height: float
    plot_height: float
    axis_left: float  # room for the y tick labels and the y label
    title_lines: int
    subtitle_lines: int

    @property
    def head(self) -> float:
        return self.title_lines * 1.3 * TITLE_SIZE + self.subtitle_lines * 1.35 * TEXT_SIZE + 6

    @property
    def height(self) -> float:
        # head, curve, gap, plot, x tick labels and the x label
        return self.head + self.curve_height + 22 + self.plot_height + 2.6 * TEXT_SIZE + 16


def kappa_range(panels: Sequence[Panel]) -> tuple[float, float]:
    """A vertical range covering every panel's finite curvature, with a margin.

    A constant curvature (a circle) gets ±5 % around its value (or ±1 around 0 for
    a straight line), so that a flat trace is drawn as such, not as noise.
    """
    values = np.concatenate([p.kappa[np.isfinite(p.kappa)] for p in panels] or [np.zeros(0)])
    if not values.size:
        return -1.0, 1.0
    lo, hi = float(values.min()), float(values.max())
    middle = lo / 2 + hi / 2
    flat = 0.05 * abs(middle)
    if hi - lo <= 1e-9 * max(abs(lo), abs(hi)) or hi - lo < flat * 1e-3:
        half = flat or 1.0
        return middle - half, middle + half
    pad = 0.06 * (hi - lo)
    return lo - pad, hi + pad


def plot_figure(panel: Panel, *, y_up: bool = True, width: float = 640.0) -> str:
    """The curve and, below it, its curvature against arc length.

    Parameters
    ----------
    panel : Panel
    y_up : bool
        Draw the data with y upwards (mathematical) rather than downwards (SVG).
    width : float
        Of the figure, px.

    Returns
    -------
    str
        An SVG 1.1 document, sized in px.
    """
    return _figure([panel], y_up=y_up, column=width - 2 * MARGIN, caption=True)


def compare_figure(panels: Sequence[Panel], *, y_up: bool = True, column: float = 300.0) -> str:
    """One column per panel: title, curve and control polygon, curvature plot beneath.

    The curvature plots share one vertical scale (and the curves one height), so that
    the schemes can be compared by eye.

    Parameters
    ----------
    panels : sequence of Panel
        In the order drawn, left to right.
    y_up : bool
        As :func:`plot_figure`.
    column : float
        Width of each panel, px.
    """
    return _figure(list(panels), y_up=y_up, column=column, caption=True)


def _wrap(text: str, size: float, width: float) -> list[str]:
    """Break ``text`` at ", " and spaces into lines no wider than ``width`` (estimated)."""
    words = re.split(r"(?<=,) |(?<=\)) | (?=\()", text)
    lines: list[str] = []
    for word in words:
        if lines and text_width(lines[-1] + " " + word, size) <= width:
            lines[-1] += " " + word
        else:
            lines.append(word)
    return lines


def _figure(panels: list[Panel], *, y_up: bool, column: float, caption: bool) -> str:
    plot_height = 170.0 if len(panels) > 1 else 200.0
    lo, hi = kappa_range(panels)
    step = _fitting_ticks(lo, hi, 5, vertical=True, length=plot_height).step
    # the axis ends on ticks ("loose" labelling): every panel shares it
    lo, hi = math.floor(lo / step + 1e-9) * step, math.ceil(hi / step - 1e-9) * step
    k_ticks = ticks_every(lo, hi, step)
    axis_left = k_ticks.widest + TICK_LENGTH + 6 + 1.6 * TEXT_SIZE
    inner = column - axis_left - 8
    titles = [_wrap(p.title, TITLE_SIZE, column) for p in panels]
    subtitles = [[w for t in p.subtitle for w in _wrap(t, TEXT_SIZE, column)] for p in panels]
    curve_height = max(
        box_height(p.curve.points[:, :2], column, 0.35 * column, 0.8 * column) for p in panels
    )
    sizes = _Sizes(
        width=column,
        curve_height=curve_height,
        plot_height=plot_height,
        axis_left=axis_left,
        title_lines=max(len(t) for t in titles),
        subtitle_lines=max(len(t) for t in subtitles),
    )
    n = len(panels)
    width = 2 * MARGIN + n * column + (n - 1) * PANEL_GAP
    note = (
        "grey dashed: control polygon; red: input points, also marked on the s axis"
        if caption
        else ""
    )
    note_lines = _wrap(note, TICK_SIZE, width - 2 * MARGIN) if note else []
    height = 2 * MARGIN + sizes.height + len(note_lines) * 1.4 * TICK_SIZE
    drawing = svgwrite.Drawing(size=(_text(width), _text(height)), debug=False)
    drawing.attribs["viewBox"] = f"0 0 {_text(width)} {_text(height)}"
    drawing.add(drawing.rect(insert=(0, 0), size=("100%", "100%"), fill="white"))
    root = drawing.g(font_family=FONT_FAMILY, font_size=_text(TEXT_SIZE), fill=INK, id="figure")
    drawing.add(root)
    for k, panel in enumerate(panels):
        left = MARGIN + k * (column + PANEL_GAP)
        group = drawing.g(id=f"panel-{k + 1}")
        root.add(group)
        _panel(
            drawing,
            group,
            panel,
            left,
            MARGIN,
            sizes,
            titles[k],
            subtitles[k],
            inner,
            y_up,
            (lo, hi),
            k_ticks,
        )
    for j, line in enumerate(note_lines):
        y = MARGIN + sizes.height + (j + 0.9) * 1.4 * TICK_SIZE
        root.add(_label(drawing, line, MARGIN, y, TICK_SIZE, fill=MUTED))
    return _serialise(drawing)


def _fitting_ticks(lo: float, hi: float, count: int, *, vertical: bool, length: float) -> Ticks:
    """Ticks for ``[lo, hi]`` whose labels do not touch along an axis ``length`` px long."""
    for n in range(count, 0, -1):
        t = ticks(lo, hi, n)
        spacing = t.step / (hi - lo) * length
        need = 1.6 * TICK_SIZE if vertical else t.widest + 10
        if spacing >= need or n == 1:
            return t
    raise AssertionError("unreachable")


def _panel(
    drawing: svgwrite.Drawing,
    group: svgwrite.container.Group,
    panel: Panel,
    left: float,
    top: float,
    sizes: _Sizes,
    title: list[str],
    subtitle: list[str],
    inner: float,
    y_up: bool,
    k_range: tuple[float, float],
    k_ticks: Ticks,
) -> None:
    y = top
    for line in title:
        y += 1.3 * TITLE_SIZE
        group.add(_label(drawing, line, left, y - 0.3 * TITLE_SIZE, TITLE_SIZE, bold=True))
    for line in subtitle:
        y += 1.35 * TEXT_SIZE
        group.add(_label(drawing, line, left, y - 0.35 * TEXT_SIZE, TEXT_SIZE, fill=MUTED))
    y = top + sizes.head
    _curve(drawing, group, panel, left, y, sizes.width, sizes.curve_height, y_up)
    plot_top = y + sizes.curve_height + 22
    _curvature_plot(
        drawing,
        group,
        panel,
        left + sizes.axis_left,
        plot_top,
        inner,
        sizes.plot_height,
        k_range,
        k_ticks,
    )


def _curve(
    drawing: svgwrite.Drawing,
    group: svgwrite.container.Group,
    panel: Panel,
    left: float,
    top: float,
    width: float,
    height: float,
    y_up: bool,
) -> None:
    curve, control = panel.curve, panel.control
    pad = DOT_RADIUS + 2
    both = np.concatenate([curve.points[:, :2], control.points[:, :2]])
    page = fit_box(both, left + pad, top + pad, width - 2 * pad, height - 2 * pad, y_up)
    curve_xy, control_xy = page[: len(curve.points)], page[len(curve.points) :]
    g = drawing.g(id=group.attribs["id"] + "-curve", fill="none")
    group.add(g)
    d = _lines_path(control, control_xy, PAGE_DECIMALS)
    if d:
        g.add(
            drawing.path(
                d=d,
                stroke=CONTROL,
                stroke_width=_text(CONTROL_WIDTH),
                stroke_dasharray="4 3",
                stroke_linejoin="round",
            )
        )
    colour = curve.polyline % len(PALETTE)
    close = curve.last & curve.closed[curve.polyline]
    for c in range(min(len(curve.closed), len(PALETTE))):  # one path per colour
        mine = colour == c
        x, y = curve_xy[mine, 0], curve_xy[mine, 1]
        d = path_data(x, y, curve.first[mine], close[mine], PAGE_DECIMALS)
        if d:
            g.add(
                drawing.path(
                    d=d,
                    stroke=PALETTE[c],
                    stroke_width=_text(CURVE_WIDTH),
                    stroke_linejoin="round",
                )
            )
    dots = dots_data(control_xy, _text(DOT_RADIUS), PAGE_DECIMALS)
    if dots:
        g.add(drawing.path(d=dots, fill=INPUT, stroke="none"))


def _curvature_plot(
    drawing: svgwrite.Drawing,
    group: svgwrite.container.Group,
    panel: Panel,
    left: float,
    top: float,
    width: float,
    height: float,
    k_range: tuple[float, float],
    k_ticks: Ticks,
) -> None:
    g = drawing.g(id=group.attribs["id"] + "-curvature")
    group.add(g)
    s, kappa, start, owner = _trace(panel)
    s_max = float(s[np.isfinite(s)].max()) if s.size else 0.0
    s_hi = s_max if s_max > 0 else 1.0
    s_ticks = _fitting_ticks(0.0, s_hi, 6, vertical=False, length=width)
    bottom = top + height
    sx = Axis(0.0, s_hi, left, left + width)
    ky = Axis(k_range[0], k_range[1], bottom, top)

    grid = np.array([ky(k_ticks.values)]).ravel()
    lines_a = np.stack([np.full_like(grid, left), grid], axis=1)
    lines_b = np.stack([np.full_like(grid, left + width), grid], axis=1)
    g.add(
        drawing.path(
            d=segments_data(lines_a, lines_b, PAGE_DECIMALS),
            stroke=GRID,
            stroke_width="0.8",
            fill="none",
        )
    )
    if k_range[0] < 0 < k_range[1]:
        zero = float(ky(np.zeros(1))[0])
        g.add(
            drawing.path(
                d=f"M{_text(left)},{_text(zero)}H{_text(left + width)}",
                stroke=MUTED,
                stroke_width="0.8",
                fill="none",
            )
        )
    plot = drawing.g(fill="none", stroke_width=_text(PLOT_WIDTH), stroke_linejoin="round")
    g.add(plot)
    x, y = sx(s), ky(kappa)
    colour = owner % len(PALETTE)
    for c in range(min(len(panel.curve.closed), len(PALETTE))):  # one path per colour
        mine = (colour == c) & np.isfinite(kappa)
        d = path_data(
            x[mine], y[mine], start[mine], np.zeros(int(mine.sum()), bool), PAGE_DECIMALS
        )
        if d:
            plot.add(drawing.path(d=d, stroke=PALETTE[c]))
    # the frame, then the ticks and their labels
    g.add(
        drawing.rect(
            insert=(_text(left), _text(top)),
            size=(_text(width), _text(height)),
            fill="none",
            stroke=INK,
            stroke_width="1",
        )
    )
    xt = sx(s_ticks.values)
    foot = np.stack([xt, np.full_like(xt, bottom)], axis=1)
    g.add(
        drawing.path(
            d=segments_data(foot, foot + np.array([0, TICK_LENGTH]), PAGE_DECIMALS),
            stroke=INK,
            stroke_width="1",
            fill="none",
        )
    )
    yt = ky(k_ticks.values)
    side = np.stack([np.full_like(yt, left), yt], axis=1)
    g.add(
        drawing.path(
            d=segments_data(side, side - np.array([TICK_LENGTH, 0]), PAGE_DECIMALS),
            stroke=INK,
            stroke_width="1",
            fill="none",
        )
    )
    if panel.marks.size:
        mx = sx(panel.marks)
        foot = np.stack([mx, np.full_like(mx, bottom)], axis=1)
        g.add(
            drawing.path(
                d=segments_data(foot, foot - np.array([0, MARK_LENGTH]), PAGE_DECIMALS),
                stroke=INPUT,
                stroke_width="1.6",
                fill="none",
                id=group.attribs["id"] + "-marks",
            )
        )
    labels = drawing.g(font_size=_text(TICK_SIZE))
    g.add(labels)
    for value, text in zip(xt.tolist(), s_ticks.labels, strict=True):
        labels.add(
            _label(
                drawing, text, value, bottom + TICK_LENGTH + TICK_SIZE + 3, None, anchor="middle"
            )
        )
    for value, text in zip(yt.tolist(), k_ticks.labels, strict=True):
        labels.add(
            _label(
                drawing, text, left - TICK_LENGTH - 3, value + 0.36 * TICK_SIZE, None, anchor="end"
            )
        )
    x_label = "arc length s" + times_ten(s_ticks.exponent)
    g.add(
        _label(
            drawing,
            x_label,
            left + width / 2,
            bottom + TICK_LENGTH + TICK_SIZE + 7 + 1.2 * TEXT_SIZE,
            None,
            anchor="middle",
        )
    )
    y_label = "curvature κ" + times_ten(k_ticks.exponent)
    label_x = left - k_ticks.widest - TICK_LENGTH - 6 - 0.35 * TEXT_SIZE
    label_y = top + height / 2
    text = _label(drawing, y_label, label_x, label_y, None, anchor="middle")
    text.attribs["transform"] = f"rotate(-90 {_text(label_x)} {_text(label_y)})"
    g.add(text)


def _label(
    drawing: svgwrite.Drawing,
    text: str,
    x: float,
    y: float,
    size: float | None,
    *,
    anchor: str | None = None,
    bold: bool = False,
    fill: str | None = None,
) -> svgwrite.text.Text:
    element = drawing.text(text, insert=(_text(x), _text(y)))
    if size is not None:
        element.attribs["font-size"] = _text(size)
    if anchor:
        element.attribs["text-anchor"] = anchor
    if bold:
        element.attribs["font-weight"] = "bold"
    if fill:
        element.attribs["fill"] = fill
    return element


def _serialise(drawing: svgwrite.Drawing) -> str:
    root = drawing.get_xml()
    ET.indent(root, space="  ")
    return (
        '<?xml version="1.0" encoding="utf-8" ?>\n' + ET.tostring(root, encoding="unicode") + "\n"
    )
