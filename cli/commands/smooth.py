"""``circlesub smooth``: fit hand-drawn strokes within a tolerance, write compact paths
(the job: :mod:`circlesub.jobs.smoothing`)."""

from __future__ import annotations

import click

from circlesub.commands.options import check_options, inputs_and_output, output_format_option
from circlesub.errors import ConfigError

HELP_EPILOG = """
\b
Examples:
  circlesub smooth sketch.svg --tolerance 1.0 -o clean.svg
  circlesub smooth sketch.svg --tolerance 0.5 --corner-angle 45 -v -o clean.svg
  cat points.csv | circlesub smooth - --input-format csv --tolerance 2 > clean.svg
  circlesub smooth strokes.json --tolerance 1 --format json -o fitted.json
  circlesub smooth sketch.svg --tolerance 1.0 -o clean.svg --check

\b
--tolerance T (input units) is a promise both ways: every input point lies within
T of the output curve, and every point of the curve within T of the stroke (-v
reports both distances). Within it, few segments, each the least-squares cubic of
its points: noise is averaged, not traced, and a stroke that is a circle or arc
within T becomes a circle or arc. A corner is where
the stroke turns by more than --corner-angle degrees (default 60) within a window
of 3 T (and twice that); straight runs at least 30 T long whose points spread about
a line no more than the jitter does become L segments.

\b
SVG in, SVG out: the input document byte for byte but the fitted elements' geometry
(paths, polylines, polygons; circles, ellipses, rects and lines kept). T is in document
units (transforms applied); curves are sampled, not read as their end points.
"""


@click.command(epilog=HELP_EPILOG)
@inputs_and_output
@check_options
@click.option(
    "--tolerance",
    type=float,
    metavar="T",
    help="Largest distance of an input point from the output curve (input units).",
)
@click.option(
    "--corner-angle",
    type=float,
    default=60.0,
    show_default=True,
    metavar="DEG",
    help="A turn sharper than this (degrees) is a corner.",
)
@click.option(
    "--curvature", "curvature_path", metavar="CSV", help="Also write the curvature table."
)
@output_format_option
@click.option("-c", "--config", "config_path", metavar="CONFIG.yaml", help="YAML config file.")
@click.option("--closed", "force_closed", is_flag=True, help="Treat every polyline as closed.")
@click.option("--open", "force_open", is_flag=True, help="Treat every polyline as open.")
@click.option(
    "--input-format",
    type=click.Choice(["csv", "svg", "json"]),
    help="Input format (default: from the extension; stdin: sniffed).",
)
@click.option("--precision", type=int, metavar="N", help="Decimals written (default 6).")
@click.option(
    "--flatten-curves",
    is_flag=True,
    help="SVG input: sample curve segments (the default for smooth; accepted, no effect).",
)
@click.option("-q", "--quiet", is_flag=True, help="No warnings on stderr.")
@click.option("-v", "--verbose", is_flag=True, help="Report what was done on stderr.")
def smooth(
    inputs: tuple[str, ...],
    output: str,
    check: bool,
    diff: bool,
    tolerance: float | None,
    corner_angle: float,
    curvature_path: str | None,
    output_format: str | None,
    config_path: str | None,
    force_closed: bool,
    force_open: bool,
    input_format: str | None,
    precision: int | None,
    flatten_curves: bool,
    quiet: bool,
    verbose: bool,
) -> None:
    """Fit the hand-drawn strokes of INPUT (a file, or - for stdin) within --tolerance."""
    from circlesub.config import load_config
    from circlesub.jobs import smoothing
    from circlesub.jobs.job import Job

    if force_closed and force_open:
        raise ConfigError("--closed and --open exclude each other", "--closed")
    if not 0.0 < corner_angle < 180.0:
        raise ConfigError("must be a number of degrees between 0 and 180", "--corner-angle")
    config = load_config(config_path).with_flags(
        tolerance=tolerance,
        closed=True if force_closed else False if force_open else None,
        precision=precision,
    )
    job = Job(
        inputs=list(inputs),
        output=output,
        curvature=curvature_path,
        input_format=input_format,
        output_format=output_format,
        flatten_curves=flatten_curves,
        quiet=quiet,
        verbose=verbose,
        check=check,
        diff=diff,
    )

    smoothing.run(job, config, corner_angle)
