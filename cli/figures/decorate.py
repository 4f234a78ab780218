"""refine's SVG with the curvature comb and/or the input polygon (``--comb``, ``--show-input``).

The layers are drawn in the SVG's data units, under the refined curves, with stroke
widths and dot sizes as fractions of the drawing's diagonal (like the writer's own
stroke width). They go into the writer's tree (:func:`circlesub.io.writers.svg_tree`),
which also fits its viewBox to them: one document, built once.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from circlesub.figures.curvature_comb import Comb, comb
from circlesub.figures.layout import CONTROL, INPUT, PAGE_DECIMALS
from circlesub.figures.paths import (
    FloatArray,
    diagonal,
    dots_data,
    lines_path,
    path_data,
    segments_data,
    significant,
)
from circlesub.io.svg import Element, to_bytes
from circlesub.io.writers import DERIVED_DIGITS
from circlesub.model import Refined
from circlesub.schemes import Batch, numerics

COMB_HAIR = "#7ea6d8"
COMB_OUTLINE = "#1f5fb4"
#: Stroke widths and dot radius of the layers, as fractions of the diagonal.
HAIR_FRACTION = 0.001
OUTLINE_FRACTION = 0.0015
CONTROL_FRACTION = 0.0015
DOT_FRACTION = 0.005
#: Dash and gap of the control polygon, in its stroke widths.
CONTROL_DASH = 4


def refine_figure(
    refined: Refined,
    kappa: FloatArray,
    precision: int,
    *,
    path_style: str = "polyline",
    tolerance: ArrayLike | None = None,
    control: Batch | None = None,
    comb_scale: float | None = None,
    comb_side: str = "outside",
    draw_comb: bool = False,
) -> bytes:
    """:func:`circlesub.io.writers.svg_document` with a comb and/or the control polygon.

    The layers go first in the document, under the refined curve: the control polygon
    (grey, dashed) with its points (red dots), then the comb's hairs and outline.

    Parameters
    ----------
    refined : Refined
    kappa : (N,) float
        The curvature at the refined points.
    precision, path_style, tolerance :
        As :func:`circlesub.io.writers.svg_document`.
    control : Batch, optional
        The input polylines: drawn when given.
    comb_scale, comb_side :
        As :func:`circlesub.figures.curvature_comb.comb`.
    draw_comb : bool
        Draw the comb.

    Returns
    -------
    bytes
        The document; where the input has no canvas, its viewBox covers the layers too.
    """
    from circlesub.io.writers import svg_tree

    lines = refined.batch
    everything = (
        lines.points if control is None else np.concatenate([lines.points, control.points])
    )
    size = diagonal(everything) or 1.0
    layers = []
    drawn = [lines.points[:, :2]]
    if control is not None:
        layers.append(_control_layer(control, size, precision))
        reach = DOT_FRACTION * size
        drawn += [control.points[:, :2] - reach, control.points[:, :2] + reach]
    if draw_comb:
        hairs = comb(lines, kappa, comb_scale, comb_side)
        layers.append(_comb_layer(hairs, size, precision))
        drawn.append(hairs.tip)
    tree = svg_tree(
        refined,
        precision,
        path_style=path_style,
        tolerance=tolerance,
        layers=layers,
        fit=drawn,
    )
    return to_bytes(tree)


def _control_layer(control: Batch, size: float, precision: int) -> Element:
    group = Element("g", {"id": "input"})
    width = significant(CONTROL_FRACTION * size)
    dash = significant(CONTROL_DASH * CONTROL_FRACTION * size)
    d = lines_path(control, control.points[:, :2], precision)
    if d:
        group.sub(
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
    radius = significant(DOT_FRACTION * size)
    dots = dots_data(
        control.points[:, :2], radius, max(precision, _decimals_for(radius)), PAGE_DECIMALS
    )
    if dots:
        group.sub("path", {"d": dots, "fill": INPUT, "id": "input-points"})
    return group


def _decimals_for(text: str) -> int:
    """Decimals that keep a derived size's digits when its centre coordinates are cut."""
    value = float(text)
    return min(max(DERIVED_DIGITS - 1 - numerics.exponent10(value), 0), 12) if value else 0


def _comb_layer(hairs: Comb, size: float, precision: int) -> Element:
    group = Element("g", {"id": "comb"})
    hair_d = segments_data(hairs.base, hairs.tip, precision)
    if hair_d:
        group.sub(
            "path",
            {
                "d": hair_d,
                "fill": "none",
                "id": "comb-hairs",
                "stroke": COMB_HAIR,
                "stroke-width": significant(HAIR_FRACTION * size),
            },
        )
    outline = path_data(hairs.tip[:, 0], hairs.tip[:, 1], hairs.start, hairs.close, precision)
    if outline:
        group.sub(
            "path",
            {
                "d": outline,
                "fill": "none",
                "id": "comb-outline",
                "stroke": COMB_OUTLINE,
                "stroke-linejoin": "round",
                "stroke-width": significant(OUTLINE_FRACTION * size),
            },
        )
    return group
