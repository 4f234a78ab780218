"""``circlesub smooth``: fit hand-drawn strokes within a tolerance, write compact paths
(the job: :mod:`circlesub.jobs.smoothing`)."""

from __future__ import annotations

import click

from circlesub.commands.options import (
    check_options,
    closed_flag,
    closed_options,
    config_option,
    curvature_option,
    flatten_curves_option,
    input_format_option,
    inputs_and_output,
    jobs_option,
    options_of,
    output_format_option,
    precision_option,
    report_option,
    strict_option,
    units_options,
    voice_options,
)
from circlesub.errors import ConfigError

HELP_EPILOG = """
\b
Examples:
  circlesub smooth sketch.svg --tolerance 1.0 -o clean.svg
  circlesub smooth sketch.svg --tolerance 0.5 --corner-angle 45 -v -o c.svg
  cat points.csv | circlesub smooth - --tolerance 2 > clean.svg
  circlesub smooth strokes.json --tolerance 1 --format json -o fitted.json
  circlesub smooth sketch.svg --tolerance 1.0 -o clean.svg --check

--tolerance T (input units) is a promise both ways: every input point lies within
T of the output curve, and every point of the curve within T of the stroke (-v
reports both distances). Within it, few segments, each the least-squares cubic of
its points: noise is averaged, not traced, and a stroke that is a circle or arc
within T becomes a circle or arc. A corner is where
the stroke turns by more than --corner-angle degrees (default 60) within a window
of 3 T (and twice that); straight runs at least 30 T long whose points spread about
a line no more than the jitter does become L segments.

--path-style arcs writes circular arcs and lines (SVG A and L, G1 but at corners):
each stroke is fitted at T and at T/2, its curves written as arcs within a share of
T (at most what the fit left of it), and the fewest arcs whose promise both ways,
measured on the arcs, holds are kept.

SVG in, SVG out: the input document byte for byte but the fitted elements' geometry
(paths, polylines, polygons; circles, ellipses, rects and lines kept). T is in document
units (transforms applied); curves are sampled, not read as their end points.
"""


#: Config keys only ``refine`` reads (``smooth`` fits, it does not subdivide; its corner
#: angle is its own flag): a config shared with refine is accepted, with a warning.
REFINE_ONLY = (
    "scheme",
    "depth",
    "simplify",
    "end_conditions",
    "options",
    "output.path_style",
    "corner_angle",
    "max_points",
)


def refine_only(keys: list[str]) -> list[str]:
    """The keys of ``keys`` (dotted paths) that smooth does not read, each once, in the
    order of :data:`REFINE_ONLY`."""
    return [k for k in REFINE_ONLY if any(g == k or g.startswith(k + ".") for g in keys)]


@click.command(epilog=HELP_EPILOG)
@inputs_and_output
@check_options
@click.option(
    "--tolerance",
    type=float,
    metavar="T",
    help="Required (here or as the config's tolerance): the largest distance of an input "
    "point from the curve, and of the curve from the stroke (input units).",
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
    "--path-style",
    type=click.Choice(["cubic", "arcs"]),
    help="SVG curves as cubic Bezier segments and lines (default), or as circular arcs "
    "and lines (A and L; for cutters and CAM), within --tolerance both ways.",
)
@curvature_option
@output_format_option
@options_of(*units_options)
@report_option
@jobs_option
@strict_option("Several inputs: if one fails, write none (default: the others are written).")
@config_option
@options_of(*closed_options)
@input_format_option
@precision_option
@flatten_curves_option(
    "SVG input: sample curve segments (the default for smooth; accepted, no effect)."
)
@options_of(*voice_options)
def smooth(
    inputs: tuple[str, ...],
    output: str,
    check: bool,
    diff: bool,
    tolerance: float | None,
    corner_angle: float,
    path_style: str | None,
    curvature_path: str | None,
    output_format: str | None,
    units: str | None,
    page: str | None,
    report: str | None,
    jobs: int,
    strict: bool,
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
    import functools

    from circlesub.config import load_config
    from circlesub.jobs import runner, smoothing
    from circlesub.jobs.job import Job

    closed = closed_flag(force_closed, force_open)
    if not 0.0 < corner_angle < 180.0:
        raise ConfigError("must be a number of degrees between 0 and 180", "--corner-angle")
    config = load_config(config_path).with_flags(
        tolerance=tolerance,
        closed=closed,
        precision=precision,
        strict=True if strict else None,
        units=units,
        page=page,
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
        jobs=jobs,
        report=report,
        check=check,
        diff=diff,
    )
    keys = config.file_keys()
    ignored = refine_only(keys)
    styled = any(k == "output.path_style" or k.startswith("output.path_style.") for k in keys)
    if styled and config.path_style in SMOOTH_STYLES:  # smooth reads cubic and arcs
        ignored = [k for k in ignored if k != "output.path_style"]
        path_style = path_style or config.path_style
    if ignored:
        from circlesub.jobs.reporter import Reporter

        Reporter.of(job).warn(
            f"{config_path}: smooth does not read {', '.join(ignored)} (refine's keys): ignored"
        )
    share = functools.partial(smoothing.share, corner_angle, path_style=path_style or "cubic")
    runner.run(job, config, share)


#: The ``output.path_style`` values smooth writes (polyline is refine's alone).
SMOOTH_STYLES = ("cubic", "arcs")
