"""The figure commands' job (``plot``, ``compare``): a document refined with one config,
gathered into what one figure panel draws (:class:`circlesub.figures.Panel`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from circlesub import figures
from circlesub.config import Config
from circlesub.errors import DataError
from circlesub.jobs.refining import refine_document
from circlesub.model import Document


def y_up(choice: str, document: Document) -> bool:
    """Whether to draw y upwards: SVG input keeps SVG's downward y unless told."""
    if choice != "auto":
        return choice == "up"
    return document.canvas is None  # only the SVG reader sets a canvas


def make_panel(
    document: Document, config: Config, title: str, subtitle: list[str]
) -> figures.Panel:
    """Refine ``document`` with ``config`` and gather what a figure panel draws.

    ``subtitle`` gets the depth and point counts appended.
    """
    if not document.polylines:
        raise DataError("no polylines to draw", document.source)
    result = refine_document(document, config)
    _check_drawable(result.refined.points, document.source)
    settings = config.settings_for(document.polylines[0].id)
    curve = result.refined.batch
    control = figures.control_polygons(document, curve.closed)
    marks, owners = figures.input_marks(
        curve, result.s, control, result.refined.is_input, settings.scheme.interpolating
    )
    counts = f"{len(control.points):,} → {len(curve.points):,} points"
    depth = result.depths[0] if result.depths else settings.depth
    return figures.Panel(
        title=title,
        subtitle=[*subtitle, f"depth {depth}, {counts}"],
        curve=curve,
        s=result.s,
        kappa=result.kappa,
        control=control,
        marks=marks,
        mark_polyline=owners,
    )


#: The extents a figure is drawn for: its squared distances and curvatures stay in range.
DRAWABLE = (1e-100, 1e100)


def _check_drawable(points: NDArray[np.float64], source: str) -> None:
    """Refuse a curve too small or too large for the figure's arithmetic (a subnormal
    arc's curvature overflows; squared distances of 1e307 do)."""
    if not len(points):
        return
    with np.errstate(over="ignore"):
        extent = float(np.max(np.ptp(points, axis=0)))
    lo, hi = DRAWABLE
    if 0 < extent < lo or extent > hi:
        what = "small" if extent < lo else "large"
        raise DataError(
            f"the curve is too {what} to draw (it spans {extent:.3g}; a figure needs "
            f"{lo:g} to {hi:g}): scale the input",
            source,
        )
