"""``circlesub plot``: the refined curve and, below it, its curvature against arc length."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from circlesub.commands.refine import RefineFlags, check_outputs, refine_options

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from circlesub.config import Config
    from circlesub.figures import Panel
    from circlesub.model import Document

HELP_EPILOG = """
\b
Examples:
  circlesub plot spiral.csv -o spiral-plot.svg
  circlesub plot sketch.svg --scheme four-point --depth 5 -o sketch-plot.svg
  circlesub plot arc.csv -c config.yaml --start constant-curvature -o arc.svg

\b
The figure (SVG 1.1, sized in px): the refined curve (coloured) over the input's
control polygon (grey, dashed) and points (red); below it, the discrete curvature
against arc length, with the input points marked on the s axis (red ticks). Curvature
is signed in 2D: positive where the curve turns left (counter-clockwise, y up).
Every option of 'circlesub refine' that chooses the scheme and reads the input applies.
"""

Y_AXIS_HELP = (
    "Draw y upwards (mathematical) or downwards (as SVG does); auto: down for SVG input, "
    "up otherwise."
)


def y_axis_option(function: click.decorators.FC) -> click.decorators.FC:
    """``--y-axis auto|up|down``, shared with ``compare``."""
    return click.option(
        "--y-axis",
        type=click.Choice(["auto", "up", "down"]),
        default="auto",
        show_default=True,
        help=Y_AXIS_HELP,
    )(function)


def y_up(choice: str, document: Document) -> bool:
    """Whether to draw y upwards: SVG input keeps SVG's downward y unless told."""
    if choice != "auto":
        return choice == "up"
    return document.canvas is None  # only the SVG reader sets a canvas


def make_panel(document: Document, config: Config, title: str, subtitle: list[str]) -> Panel:
    """Refine ``document`` with ``config`` and gather what a figure panel draws.

    ``subtitle`` gets the depth and point counts appended.
    """
    from circlesub import figures, pipeline
    from circlesub.errors import DataError

    if not document.polylines:
        raise DataError("no polylines to draw", document.source)
    result = pipeline.refine_document(document, config)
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
    import numpy as np

    from circlesub.errors import DataError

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


@click.command(epilog=HELP_EPILOG)
@click.argument("source", metavar="INPUT")
@click.option(
    "-o", "--output", default="-", show_default=True, help="Figure file (SVG), '-' for stdout."
)
@y_axis_option
@refine_options(precision=False)
def plot(source: str, output: str, y_axis: str, flags: RefineFlags) -> None:
    """Draw INPUT (a file, or - for stdin) refined, with its curvature plot beneath."""
    from circlesub import figures, pipeline
    from circlesub.atomic import atomic_outputs

    config = flags.config()
    check_outputs([(output, None)], [source], flags.config_path)
    document = pipeline.read(source, flags.job([source]), config)
    scheme = config.settings_for(document.polylines[0].id if document.polylines else "").scheme
    name = "stdin" if source == pipeline.STDIO else Path(source).name
    panel = make_panel(document, config, name, [scheme.label])
    with atomic_outputs() as out:
        out.add(output, figures.plot_figure(panel, y_up=y_up(y_axis, document)))
