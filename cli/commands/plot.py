"""``circlesub plot``: the refined curve and, below it, its curvature against arc length."""

from __future__ import annotations

from pathlib import Path

import click

from circlesub.commands.options import (
    FILE,
    RefineFlags,
    figure_output_option,
    refine_options,
    y_axis_option,
)

HELP_EPILOG = """
\b
Examples:
  circlesub plot spiral.csv -o spiral-plot.svg
  circlesub plot sketch.svg --scheme four-point --depth 5 -o sketch-plot.svg
  circlesub plot arc.csv -c config.yaml --start constant-curvature -o arc.svg

The figure (SVG 1.1, sized in px): the refined curve (coloured) over the input's
control polygon (grey, dashed) and points (red); below it, the discrete curvature
against arc length, with the input points marked on the s axis (red ticks). Curvature
is signed in 2D: positive where the curve turns left (counter-clockwise, y up).
Every option of 'circlesub refine' that chooses the scheme and reads the input applies.
"""


@click.command(epilog=HELP_EPILOG)
@click.argument("source", type=FILE, metavar="INPUT")
@figure_output_option
@y_axis_option
@refine_options(precision=False)
def plot(source: str, output: str, y_axis: str, flags: RefineFlags) -> None:
    """Draw INPUT (a file, or - for stdin) refined, with its curvature plot beneath."""
    from circlesub import figures
    from circlesub.io.atomic import atomic_outputs
    from circlesub.jobs.inputs import read
    from circlesub.jobs.job import STDIO
    from circlesub.jobs.outputs import check_outputs
    from circlesub.jobs.panels import make_panel, y_up

    config = flags.config()
    check_outputs([(output, None)], [source], flags.config_path)
    document = read(source, flags.job([source]), config)
    scheme = config.settings_for(document.polylines[0].id if document.polylines else "").scheme
    name = "stdin" if source == STDIO else Path(source).name
    panel = make_panel(document, config, name, [scheme.label])
    with atomic_outputs() as out:
        out.add(output, figures.plot_figure(panel, y_up=y_up(y_axis, document)))
