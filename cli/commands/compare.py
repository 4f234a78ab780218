"""``circlesub compare``: one panel per scheme, curvature plots on one vertical scale."""

from __future__ import annotations

from typing import TYPE_CHECKING

import click

from circlesub.commands.options import (
    FILE,
    RefineFlags,
    figure_output_option,
    parse_scheme_spec,
    refine_options,
    y_axis_option,
)

if TYPE_CHECKING:
    from circlesub.model import Document

#: The papers' comparison: the classic approximating and interpolating schemes beside
#: the circle-preserving one.
DEFAULT_SCHEMES = ("cubic-bspline", "four-point", "circle-four-point")
#: Points on the unit circle of the built-in input.
DEFAULT_POINTS = 8

HELP_EPILOG = """
\b
Examples:
  circlesub compare -o compare.svg
  circlesub compare spiral.csv --scheme four-point --scheme circle-four-point
  circlesub compare blob.csv --scheme four-point:tension=0.1 \\
      --scheme four-point --scheme circle-fit --depth 5 -o tension.svg

Without INPUT, the input is eight points evenly on the unit circle (a closed
polygon): the figure of the papers, where only a circle-preserving scheme gives a
circle (constant curvature 1). Each --scheme is NAME or NAME:KEY=VALUE[,KEY=VALUE]
(options of that scheme only); -O options apply to every scheme. Each panel: the
scheme and its options, the refined curve over the control polygon, and its
curvature against arc length; all curvature plots share one vertical scale.
"""


def circle_document(points: int = DEFAULT_POINTS) -> Document:
    """``points`` points evenly on the unit circle, counter-clockwise from (1, 0), closed."""
    import numpy as np

    from circlesub.model import Document, Polyline
    from circlesub.schemes import numerics

    cos, sin = numerics.cos_sin_turns(np.arange(points) / points)  # exact at quarter turns
    xy = np.stack([cos, sin], axis=1)
    return Document(
        source=f"<{points} points on the unit circle>",
        polylines=[Polyline("circle", xy, closed=True, where="circle")],
    )


@click.command(epilog=HELP_EPILOG)
@click.argument("source", type=FILE, metavar="[INPUT]", required=False)
@figure_output_option
@y_axis_option
@refine_options(
    schemes_help="A scheme to compare, NAME[:KEY=VALUE,...] (repeatable; default: "
    + ", ".join(DEFAULT_SCHEMES)
    + ").",
    precision=False,
)
def compare(
    source: str | None, output: str, y_axis: str, schemes: tuple[str, ...], flags: RefineFlags
) -> None:
    """Compare schemes on INPUT (default: 8 points on a circle), one panel each."""
    from circlesub import figures
    from circlesub.io.atomic import atomic_outputs
    from circlesub.jobs.inputs import read
    from circlesub.jobs.outputs import check_outputs
    from circlesub.jobs.panels import make_panel, y_up

    specs = [parse_scheme_spec(s) for s in schemes or DEFAULT_SCHEMES]
    configs = [flags.config(scheme=name, options=pairs) for name, pairs in specs]
    check_outputs([(output, None)], [source] if source else [], flags.config_path)
    if source is None:
        document = circle_document()
    else:
        document = read(source, flags.job([source]), configs[0])
    panels = []
    for config in configs:
        scheme = config.settings_for(document.polylines[0].id if document.polylines else "").scheme
        options = scheme.label.removeprefix(scheme.name).strip()
        panels.append(make_panel(document, config, scheme.name, [options] if options else []))
    with atomic_outputs() as out:
        out.add(output, figures.compare_figure(panels, y_up=y_up(y_axis, document)))
