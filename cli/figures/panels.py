"""The plot and compare figures: per panel, the curve over its control polygon, and
its curvature against arc length beneath.

Drawn in page px (:mod:`circlesub.figures.layout`): the data are mapped to pixels
here (equal aspect for the curve, an affine map per axis for the plot), so fonts,
strokes and dots are in px and look the same whatever the data's units (1e-9 or 1e9).
The mapping first scales the data by a power of two (exact) so that the arithmetic
neither overflows nor underflows near the ends of the float range.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from circlesub.figures import layout as L
from circlesub.figures.layout import Axis, Column, box_height, fit_box, wrap
from circlesub.figures.paths import (
    BoolArray,
    FloatArray,
    dots_data,
    lines_path,
    normalised,
    page_number,
    path_data,
    runs,
    segments_data,
)
from circlesub.figures.ticks import Ticks, fitting_ticks, ticks_every, times_ten
from circlesub.io.svg import Element, svg_root, to_bytes, xml_text
from circlesub.schemes import Batch, numerics

#: A flat curvature trace gets this fraction of its value above and below it.
FLAT_MARGIN = 0.05
#: Otherwise the curvature range is padded by this fraction of its span.
RANGE_PAD = 0.06


@dataclass(frozen=True)
class Panel:
    """One refined document to draw: its curve, control polygon and curvature.

    Attributes
    ----------
    title : str
        Bold first line (the scheme, or the file).
    subtitle : list of str
        Smaller lines under it (options, depth, sizes).
    curve : Batch
        The refined polylines.
    s, kappa : (N,) float
        Arc length and curvature at each refined point.
    control : Batch
        The input polylines.
    marks : (K,) float
        Arc length of each input point's place on the refined curve.
    mark_polyline : (K,) int
        The polyline of each mark.
    """

    title: str
    subtitle: list[str]
    curve: Batch
    s: FloatArray
    kappa: FloatArray
    control: Batch
    marks: FloatArray
    mark_polyline: NDArray[np.intp]


def input_marks(
    curve: Batch, s: FloatArray, control: Batch, is_input: BoolArray, interpolating: bool
) -> tuple[FloatArray, NDArray[np.intp]]:
    """Arc length of the input points on the refined curve, and their polylines.

    An interpolating scheme keeps the input points (``is_input``); for an
    approximating one each input point is marked at the refined point nearest to it
    (in its own polyline), which for B-splines is the image of the control point.
    """
    if interpolating:
        where = np.flatnonzero(is_input)
        return s[where], curve.topology.seg[where]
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
    s, kappa, owner, first = panel.s, panel.kappa, curve.topology.seg, curve.topology.is_first
    closing = np.flatnonzero(
        curve.topology.is_last & curve.closed[owner]
    )  # last points of closed ones
    if closing.size:
        begin = curve.offsets[:-1][owner[closing]]
        q, e = normalised(curve.points)  # no overflow in the squares
        edge = np.ldexp(numerics.norm(q[begin] - q[closing]), e)
        at = closing + 1
        s = np.insert(s, at, s[closing] + edge)
        kappa = np.insert(kappa, at, kappa[begin])
        owner = np.insert(owner, at, owner[closing])
        first = np.insert(first, at, False)
    return s, kappa, runs(np.isfinite(kappa), first), owner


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
    flat = FLAT_MARGIN * abs(middle)
    if hi - lo <= 1e-9 * max(abs(lo), abs(hi)) or hi - lo < flat * 1e-3:
        half = flat or 1.0
        return middle - half, middle + half
    pad = RANGE_PAD * (hi - lo)
    return lo - pad, hi + pad


# ----------------------------------------------------------------------- figures


def plot_figure(panel: Panel, *, y_up: bool = True, width: float = 640.0) -> bytes:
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
    bytes
        An SVG 1.1 document, sized in px.
    """
    return _figure([panel], y_up=y_up, column=width - 2 * L.MARGIN)


def compare_figure(panels: Sequence[Panel], *, y_up: bool = True, column: float = 300.0) -> bytes:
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
    return _figure(list(panels), y_up=y_up, column=column)


def _text(value: float) -> str:
    return page_number(value, L.PAGE_DECIMALS)


def _figure(panels: list[Panel], *, y_up: bool, column: float) -> bytes:
    plot_height = L.COMPARE_PLOT_HEIGHT if len(panels) > 1 else L.PLOT_HEIGHT
    lo, hi = kappa_range(panels)
    step = fitting_ticks(lo, hi, L.KAPPA_TICKS, vertical=True, length=plot_height).step
    # the axis ends on ticks ("loose" labelling): every panel shares it
    lo, hi = math.floor(lo / step + 1e-9) * step, math.ceil(hi / step - 1e-9) * step
    k_ticks = ticks_every(lo, hi, step)
    titles = [wrap(p.title, L.TITLE_SIZE, column) for p in panels]
    subtitles = [[w for t in p.subtitle for w in wrap(t, L.TEXT_SIZE, column)] for p in panels]
    curve_height = max(
        box_height(p.curve.points[:, :2], column, L.CURVE_LEAST * column, L.CURVE_MOST * column)
        for p in panels
    )
    sizes = Column(
        width=column,
        curve_height=curve_height,
        plot_height=plot_height,
        axis_left=L.axis_left(k_ticks.widest),
        title_lines=max(len(t) for t in titles),
        subtitle_lines=max(len(t) for t in subtitles),
    )
    n = len(panels)
    width = 2 * L.MARGIN + n * column + (n - 1) * L.PANEL_GAP
    note_lines = wrap(L.CAPTION, L.TICK_SIZE, width - 2 * L.MARGIN)
    height = 2 * L.MARGIN + sizes.height + len(note_lines) * L.CAPTION_LINE * L.TICK_SIZE
    root = svg_root(_text(width), _text(height), f"0 0 {_text(width)} {_text(height)}")
    root.sub("rect", {"fill": "white", "height": "100%", "width": "100%", "x": "0", "y": "0"})
    figure = root.sub(
        "g",
        {
            "fill": L.INK,
            "font-family": L.FONT_FAMILY,
            "font-size": _text(L.TEXT_SIZE),
            "id": "figure",
        },
    )
    for k, panel in enumerate(panels):
        left = L.MARGIN + k * (column + L.PANEL_GAP)
        group = figure.sub("g", {"id": f"panel-{k + 1}"})
        _panel(
            group,
            f"panel-{k + 1}",
            panel,
            left,
            L.MARGIN,
            sizes,
            titles[k],
            subtitles[k],
            y_up,
            (lo, hi),
            k_ticks,
        )
    for j, line in enumerate(note_lines):
        y = L.MARGIN + sizes.height + (j + L.CAPTION_BASELINE) * L.CAPTION_LINE * L.TICK_SIZE
        figure.add(_label(line, L.MARGIN, y, L.TICK_SIZE, fill=L.MUTED))
    return to_bytes(root)


def _panel(
    group: Element,
    name: str,
    panel: Panel,
    left: float,
    top: float,
    sizes: Column,
    title: list[str],
    subtitle: list[str],
    y_up: bool,
    k_range: tuple[float, float],
    k_ticks: Ticks,
) -> None:
    y = top
    for line in title:
        y += L.TITLE_LINE * L.TITLE_SIZE
        baseline = y - L.TITLE_BASELINE * L.TITLE_SIZE
        group.add(_label(line, left, baseline, L.TITLE_SIZE, bold=True))
    for line in subtitle:
        y += L.SUBTITLE_LINE * L.TEXT_SIZE
        baseline = y - L.SUBTITLE_BASELINE * L.TEXT_SIZE
        group.add(_label(line, left, baseline, L.TEXT_SIZE, fill=L.MUTED))
    y = top + sizes.head
    _curve(
        group.sub("g", {"fill": "none", "id": f"{name}-curve"}),
        panel,
        left,
        y,
        sizes.width,
        sizes.curve_height,
        y_up,
    )
    plot_top = y + sizes.curve_height + L.CURVE_PLOT_GAP
    _curvature_plot(
        group.sub("g", {"id": f"{name}-curvature"}),
        name,
        panel,
        left + sizes.axis_left,
        plot_top,
        sizes.plot_width,
        sizes.plot_height,
        k_range,
        k_ticks,
    )


def _curve(
    g: Element, panel: Panel, left: float, top: float, width: float, height: float, y_up: bool
) -> None:
    curve, control = panel.curve, panel.control
    pad = L.DOT_RADIUS + L.DOT_PAD
    both = np.concatenate([curve.points[:, :2], control.points[:, :2]])
    page = fit_box(both, left + pad, top + pad, width - 2 * pad, height - 2 * pad, y_up)
    curve_xy, control_xy = page[: len(curve.points)], page[len(curve.points) :]
    d = lines_path(control, control_xy, L.PAGE_DECIMALS)
    if d:
        g.sub(
            "path",
            {
                "d": d,
                "stroke": L.CONTROL,
                "stroke-dasharray": L.CONTROL_DASH,
                "stroke-linejoin": "round",
                "stroke-width": _text(L.CONTROL_WIDTH),
            },
        )
    colour = curve.topology.seg % len(L.PALETTE)
    close = curve.topology.is_last & curve.closed[curve.topology.seg]
    for c in range(min(len(curve.closed), len(L.PALETTE))):  # one path per colour
        mine = colour == c
        x, y = curve_xy[mine, 0], curve_xy[mine, 1]
        d = path_data(x, y, curve.topology.is_first[mine], close[mine], L.PAGE_DECIMALS)
        if d:
            g.sub(
                "path",
                {
                    "d": d,
                    "stroke": L.PALETTE[c],
                    "stroke-linejoin": "round",
                    "stroke-width": _text(L.CURVE_WIDTH),
                },
            )
    dots = dots_data(control_xy, _text(L.DOT_RADIUS), L.PAGE_DECIMALS, L.PAGE_DECIMALS)
    if dots:
        g.sub("path", {"d": dots, "fill": L.INPUT, "stroke": "none"})


def _lines(d: bytes | str, stroke: str, width: str, **more: str) -> dict[str, str | bytes]:
    """Attributes of an unfilled path."""
    return {"d": d, "fill": "none", "stroke": stroke, "stroke-width": width, **more}


def _curvature_plot(
    g: Element,
    name: str,
    panel: Panel,
    left: float,
    top: float,
    width: float,
    height: float,
    k_range: tuple[float, float],
    k_ticks: Ticks,
) -> None:
    s, kappa, start, owner = _trace(panel)
    s_max = float(s[np.isfinite(s)].max()) if s.size else 0.0
    s_hi = s_max if s_max > 0 else 1.0
    s_ticks = fitting_ticks(0.0, s_hi, L.S_TICKS, vertical=False, length=width)
    bottom = top + height
    sx = Axis(0.0, s_hi, left, left + width)
    ky = Axis(k_range[0], k_range[1], bottom, top)

    grid = np.array([ky(k_ticks.values)]).ravel()
    lines_a = np.stack([np.full_like(grid, left), grid], axis=1)
    lines_b = np.stack([np.full_like(grid, left + width), grid], axis=1)
    g.sub("path", _lines(segments_data(lines_a, lines_b, L.PAGE_DECIMALS), L.GRID, L.GRID_WIDTH))
    if k_range[0] < 0 < k_range[1]:
        zero = float(ky(np.zeros(1))[0])
        axis = f"M{_text(left)},{_text(zero)}H{_text(left + width)}"
        g.sub("path", _lines(axis, L.MUTED, L.GRID_WIDTH))
    plot = g.sub(
        "g", {"fill": "none", "stroke-linejoin": "round", "stroke-width": _text(L.PLOT_WIDTH)}
    )
    x, y = sx(s), ky(kappa)
    colour = owner % len(L.PALETTE)
    for c in range(min(len(panel.curve.closed), len(L.PALETTE))):  # one path per colour
        mine = (colour == c) & np.isfinite(kappa)
        d = path_data(
            x[mine], y[mine], start[mine], np.zeros(int(mine.sum()), bool), L.PAGE_DECIMALS
        )
        if d:
            plot.sub("path", {"d": d, "stroke": L.PALETTE[c]})
    # the frame, then the ticks and their labels
    g.sub(
        "rect",
        {
            "fill": "none",
            "height": _text(height),
            "stroke": L.INK,
            "stroke-width": L.FRAME_WIDTH,
            "width": _text(width),
            "x": _text(left),
            "y": _text(top),
        },
    )
    xt = sx(s_ticks.values)
    foot = np.stack([xt, np.full_like(xt, bottom)], axis=1)
    d = segments_data(foot, foot + np.array([0, L.TICK_LENGTH]), L.PAGE_DECIMALS)
    g.sub("path", _lines(d, L.INK, L.FRAME_WIDTH))
    yt = ky(k_ticks.values)
    side = np.stack([np.full_like(yt, left), yt], axis=1)
    d = segments_data(side, side - np.array([L.TICK_LENGTH, 0]), L.PAGE_DECIMALS)
    g.sub("path", _lines(d, L.INK, L.FRAME_WIDTH))
    if panel.marks.size:
        mx = sx(panel.marks)
        foot = np.stack([mx, np.full_like(mx, bottom)], axis=1)
        d = segments_data(foot, foot - np.array([0, L.MARK_LENGTH]), L.PAGE_DECIMALS)
        g.sub("path", _lines(d, L.INPUT, L.MARK_WIDTH, id=f"{name}-marks"))
    labels = g.sub("g", {"font-size": _text(L.TICK_SIZE)})
    s_label_y = bottom + L.TICK_LENGTH + L.TICK_SIZE + L.TICK_GAP
    for value, text in zip(xt.tolist(), s_ticks.labels, strict=True):
        labels.add(_label(text, value, s_label_y, None, anchor="middle"))
    for value, text in zip(yt.tolist(), k_ticks.labels, strict=True):
        labels.add(
            _label(
                text,
                left - L.TICK_LENGTH - L.TICK_GAP,
                value + L.TICK_BASELINE * L.TICK_SIZE,
                None,
                anchor="end",
            )
        )
    x_label = "arc length s" + times_ten(s_ticks.exponent)
    x_label_y = bottom + L.TICK_LENGTH + L.TICK_SIZE + L.X_LABEL_GAP + L.X_LABEL_DROP * L.TEXT_SIZE
    g.add(_label(x_label, left + width / 2, x_label_y, None, anchor="middle"))
    y_label = "curvature κ" + times_ten(k_ticks.exponent)
    label_x = L.y_label_x(left, k_ticks.widest)
    label_y = top + height / 2
    rotated = _label(y_label, label_x, label_y, None, anchor="middle")
    rotated.attrs["transform"] = f"rotate(-90 {_text(label_x)} {_text(label_y)})"
    g.add(rotated)


def _label(
    text: str,
    x: float,
    y: float,
    size: float | None,
    *,
    anchor: str | None = None,
    bold: bool = False,
    fill: str | None = None,
) -> Element:
    return Element(
        "text",
        {
            "x": _text(x),
            "y": _text(y),
            "font-size": None if size is None else _text(size),
            "text-anchor": anchor,
            "font-weight": "bold" if bold else None,
            "fill": fill,
        },
        xml_text(text),
    )
