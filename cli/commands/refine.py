"""``circlesub refine``: polylines in, refined SVG/CSV/JSON and curvature CSV out."""

from __future__ import annotations

import math

import click

from circlesub.commands.options import (
    CORNER_ANGLE,
    RefineFlags,
    check_options,
    curvature_option,
    inputs_and_output,
    jobs_option,
    options_of,
    output_format_option,
    refine_options,
    report_option,
    units_options,
)
from circlesub.errors import ConfigError

HELP_EPILOG = """
\b
Examples:
  circlesub refine sketch.svg -o smooth.svg --curvature curvature.csv
  circlesub refine arc.csv --scheme circle-four-point --depth 6 \\
      --start fixed-direction:1,0 --end not-a-knot -o arc.svg
  circlesub refine shapes.json -c config.yaml -o out.json
  cat points.csv | circlesub refine - --input-format csv --format csv
  circlesub refine a.svg b.svg -o outdir/
  circlesub refine a.svg b.svg -o goldens/ --check  # exit 3: one would change
  circlesub refine spiral.csv --comb --show-input -o spiral-comb.svg

\b
End conditions (--start/--end): natural, constant-curvature, not-a-knot,
fixed-direction:TX,TY[,TZ] (tangent, direction of travel),
dummy-point:X,Y[,Z] (an extra point beyond that end).
Flags override the YAML config (-c), which overrides the defaults.

--comb draws a curvature comb: at every refined point a hair along the normal,
its length |curvature| x SCALE (--comb-scale; default: the longest hairs, at the
95th percentile of |curvature|, are 10 % of the drawing's diagonal), pointing away
from the centre of curvature (--comb-side outside, the default) or towards it
(--comb-side centre); the hairs' tips are joined by the comb's outline.
"""


@click.command(epilog=HELP_EPILOG)
@inputs_and_output
@check_options
@curvature_option
@output_format_option
@click.option("--comb", is_flag=True, help="SVG output: draw the curvature comb (see below).")
@click.option(
    "--comb-scale",
    type=float,
    metavar="SCALE",
    help="Comb hair length per unit of curvature (data units squared; default: automatic).",
)
@click.option(
    "--comb-side",
    type=click.Choice(["outside", "centre"]),
    default="outside",
    show_default=True,
    help="Hairs away from the centre of curvature, or towards it.",
)
@click.option(
    "--show-input",
    is_flag=True,
    help="SVG output: draw the input control polygon and its points under the curve.",
)
@click.option(
    "--corner-angle",
    type=CORNER_ANGLE,
    metavar="DEG|off|auto",
    help="Keep every vertex turning more than DEG degrees as a corner. Default auto: 30 "
    "for SVG drawings, whose long straight edges stay straight too; none for CSV and JSON.",
)
@click.option(
    "--path-style",
    type=click.Choice(["polyline", "cubic", "arcs"]),
    help="SVG paths as line segments, cubic Bezier segments or circular arcs and lines "
    "within --tolerance.",
)
@options_of(*units_options)
@report_option
@jobs_option
@refine_options()
def refine(
    inputs: tuple[str, ...],
    output: str,
    check: bool,
    diff: bool,
    curvature_path: str | None,
    output_format: str | None,
    comb: bool,
    comb_scale: float | None,
    comb_side: str,
    show_input: bool,
    path_style: str | None,
    corner_angle: float | str | None,
    jobs: int,
    units: str | None,
    page: str | None,
    report: str | None,
    flags: RefineFlags,
) -> None:
    """Refine the polylines of INPUT (a file, or - for stdin) with a subdivision scheme."""
    from circlesub.jobs import runner

    config = flags.config(path_style=path_style, corner_angle=corner_angle, units=units, page=page)
    if comb_scale is not None and not (0 < comb_scale < math.inf):  # also refuses NaN
        raise ConfigError("must be a finite number > 0", "--comb-scale")
    if (comb or show_input) and (config.units is not None or config.page is not None):
        raise ConfigError(
            "lays out plain SVG output; --comb and --show-input draw a figure, in data units",
            "--units" if config.units is not None else "--page",
        )
    if comb_scale is not None and not comb:
        raise ConfigError("--comb-scale needs --comb", "--comb-scale")
    job = flags.job(
        list(inputs),
        output=output,
        curvature=curvature_path,
        output_format=output_format,
        comb=comb,
        comb_scale=comb_scale,
        comb_side=comb_side,
        show_input=show_input,
        jobs=jobs,
        report=report,
        check=check,
        diff=diff,
    )
    runner.run(job, config)
