"""``circlesub smooth``: fit hand-drawn strokes within a tolerance, write compact paths.

Each polyline is fitted by :func:`circlesub.schemes.fit.smooth_stroke` (least squares
on the control polygon of an interpolating scheme; corners and straight runs kept)
and written as SVG cubic Bézier ``C`` and line ``L`` segments; CSV/JSON output and
``--curvature`` give the fitted curve's refined points.

SVG input is read by :func:`circlesub.smoothdoc.read_strokes`: one stroke per subpath
of every ``path``, ``polyline`` and ``polygon``, in document coordinates (the CTM
applied, so ``--tolerance`` is in the units an editor shows), curves sampled to a
twentieth of the tolerance. SVG output is then the input document with only the fitted
elements' geometry replaced, in their own user coordinates
(:func:`circlesub.smoothdoc.write`); CSV/JSON output and the curvature CSV are in
document coordinates.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any

import click

from circlesub.commands.refine import check_options, inputs_and_output, output_format_option
from circlesub.errors import ConfigError, DataError
from circlesub.records import record

if TYPE_CHECKING:
    import numpy as np

    from circlesub.readers import Limits, ReadResult

HELP_EPILOG = """
\b
Examples:
  circlesub smooth sketch.svg --tolerance 1.0 -o clean.svg
  circlesub smooth sketch.svg --tolerance 0.5 --corner-angle 45 -v -o clean.svg
  cat points.csv | circlesub smooth - --input-format csv --tolerance 2 > clean.svg
  circlesub smooth strokes.json --tolerance 1 --format json -o fitted.json
  circlesub smooth sketch.svg --tolerance 1.0 -o clean.svg --check

\b
--tolerance T (input units) is a promise about the input: every input point lies
within T of the output curve (-v reports the largest distance). Within it, the
fewest control points the fit can do with: noise is averaged, not traced, and a
stroke that is a circle or arc within T becomes a circle or arc. A corner is where
the stroke turns by more than --corner-angle degrees (default 60) within a window
of 3 T (and twice that); straight runs at least 30 T long whose points spread about
a line no more than the jitter does become L segments.

\b
SVG in, SVG out: the input document byte for byte but the fitted elements' geometry
(paths, polylines, polygons; circles, ellipses, rects and lines kept). T is in document
units (transforms applied); curves are sampled, not read as their end points.
"""


@record(frozen=True)
class _Fitted:
    """One document's fits, in document order."""

    paths: list[str]
    segments: list[Any]  # of circlesub.schemes.smooth_stroke
    points: list[np.ndarray]
    closed: list[bool]
    reports: list[str]
    missed: list[str]  # warnings: strokes whose fit misses the tolerance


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
@click.option("--scheme", metavar="NAME", help="Interpolating scheme (default circle-four-point).")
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
    scheme: str | None,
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
    from circlesub import pipeline, smoothdoc
    from circlesub.atomic import Pieces, atomic_outputs
    from circlesub.commands.refine import check_outputs
    from circlesub.config import load_config

    if force_closed and force_open:
        raise ConfigError("--closed and --open exclude each other", "--closed")
    if not 0.0 < corner_angle < 180.0:
        raise ConfigError("must be a number of degrees between 0 and 180", "--corner-angle")
    config = load_config(config_path).with_flags(
        scheme=scheme,
        tolerance=tolerance,
        closed=True if force_closed else False if force_open else None,
        precision=precision,
    )
    job = pipeline.Job(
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

    def svg_reader(name: str, data: bytes, limits: Limits) -> ReadResult:
        tolerance_for = functools.partial(_tolerance, config)
        return smoothdoc.read_strokes(name, data, tolerance_for=tolerance_for, limits=limits)

    targets = pipeline.plan_outputs(job)
    check_outputs(targets, job.inputs, config_path)  # never over an input or the config
    with atomic_outputs(pipeline.checker(job)) as out:
        for source, (path, curv_path) in zip(job.inputs, targets, strict=True):
            document = pipeline.read(source, job, config, svg_reader=svg_reader)
            fitted = fit_document(document, config, corner_angle)
            refined = _refined(document, fitted)
            fmt = pipeline.output_format(path, job)
            if fmt == "svg" and document.origin is not None:
                text: bytes | Pieces = smoothdoc.write(
                    document.origin, fitted.segments, config.precision
                )
            elif fmt == "svg":
                from circlesub.writers import svg_document

                paths = [d.encode("ascii") for d in fitted.paths]
                text = svg_document(refined, config.precision, path_data=paths)
            else:
                text = pipeline.render(refined, fmt, config.precision)
            out.add(path, text)
            if curv_path is not None:
                out.add(curv_path, _curvature(refined, config.precision))
            if verbose:
                for line in fitted.reports:
                    click.echo(f"circlesub: {document.source}: {line}", err=True)
            if not quiet:
                for line in fitted.missed:
                    click.echo(f"circlesub: warning: {line}", err=True)
    out.finish_check()


def _tolerance(config, polyline_id: str) -> float:
    """The tolerance of one polyline (its per-id setting, else ``--tolerance``)."""
    tolerance = config.settings_for(polyline_id).tolerance
    if tolerance is None:
        raise ConfigError("smooth needs a tolerance in input units (--tolerance T)",
                          "--tolerance")  # fmt: skip
    return float(tolerance)


def fit_document(document, config, corner_angle: float) -> _Fitted:
    """Fit every polyline of ``document`` with its effective settings (all in one
    :func:`~circlesub.schemes.smooth_strokes` call: the fits run in lockstep; the SVG
    strokes refitted with points along their drawn edges in a second one)."""
    import numpy as np

    from circlesub.pipeline import resolve_closed
    from circlesub.schemes import SchemeError, smooth_strokes
    from circlesub.smoothdoc import STRAY, drawn_distance, path_data

    polys, inputs, tolerances, flags, schemes = [], [], [], [], []
    refused: Exception | None = None  # raised after the fits of the polylines before it
    for poly in document.polylines:
        settings = config.settings_for(poly.id)
        where = poly.where or document.source
        pts = np.asarray(poly.points, dtype=np.float64)
        try:
            tolerance = _tolerance(config, poly.id)
            if pts.shape[1] != 2:
                raise DataError(f"polyline {poly.id!r}: smooth works on 2-d strokes", where)
            if len(pts) == 0:
                raise DataError(f"polyline {poly.id!r} has no points", where)
        except (ConfigError, DataError) as e:
            refused = e
            break
        polys.append(poly)
        inputs.append(pts)
        tolerances.append(tolerance)
        flags.append(resolve_closed(poly, settings.closed))
        schemes.append(settings.scheme)

    def fit(indices: list[int], strokes: list[np.ndarray]) -> list:
        try:
            return smooth_strokes(
                strokes,
                [tolerances[i] for i in indices],
                closed=[flags[i] for i in indices],
                scheme=[schemes[i] for i in indices],
                corner_angle=corner_angle,
            )
        except SchemeError as e:
            poly = polys[indices[e.polyline or 0]]  # smooth_strokes names the stroke
            raise DataError(
                f"polyline {poly.id!r}: {e.message}", poly.where or document.source
            ) from None

    results = fit(list(range(len(polys))), inputs)
    notes = [""] * len(polys)
    along = getattr(document.origin, "along_lines", None)  # SVG: circlesub.smoothdoc
    if along is not None:
        again = [
            i
            for i, (_, segs, worst) in enumerate(results)
            if along[i] is not None
            and (
                worst > tolerances[i]  # the fit missed (sparse points; e.g. an open end)
                or drawn_distance(segs, along[i], bool(polys[i].closed)) > STRAY * tolerances[i]
            )
        ]
        if again:
            for i, result in zip(again, fit(again, [along[i] for i in again]), strict=True):
                results[i], inputs[i] = result, along[i]  # the drawn edges, not their ends
                notes[i] = ", points added along its straight edges"
    if refused is not None:
        raise refused
    paths, fits, points, closed, reports, missed = [], [], [], [], [], []
    for poly, pts, tolerance, note, (stroke, segs, worst) in zip(
        polys, inputs, tolerances, notes, results, strict=True
    ):
        where = poly.where or document.source
        paths.append(path_data(segs.start, segs.controls, segs.straight, segs.closed,
                               config.precision))  # fmt: skip
        if worst > tolerance:
            missed.append(
                f"{where}: polyline {poly.id!r}: an input point lies {worst:.3g} from the "
                f"curve, beyond the tolerance {tolerance:g}"
            )
        fits.append(segs)
        points.append(stroke.points)
        closed.append(stroke.closed)
        reports.append(
            f"polyline {poly.id!r}: {len(pts):,} points -> {len(segs.straight)} segments "
            f"({int(segs.straight.sum())} straight, {int(stroke.corner.sum())} corners or "
            f"ends), largest distance of an input point {worst:.3g} "
            f"(tolerance {tolerance:g}{note})"
        )
    return _Fitted(paths, fits, points, closed, reports, missed)


def _refined(document, fitted: _Fitted):
    import numpy as np

    from circlesub.model import Refined
    from circlesub.schemes import Batch

    batch = (
        Batch.from_polylines(fitted.points, fitted.closed)
        if fitted.points
        else Batch(np.zeros((0, 2)), np.zeros(1, dtype=np.intp), np.zeros(0, dtype=bool))
    )
    return Refined(
        batch=batch,
        is_input=np.zeros(len(batch.points), dtype=bool),
        ids=[p.id for p in document.polylines],
        styles=[p.style for p in document.polylines],
        canvas=document.canvas,
    )


def _curvature(refined, precision: int) -> bytes:
    from circlesub.schemes import arc_length_and_curvature
    from circlesub.writers import curvature_csv

    return curvature_csv(refined, *arc_length_and_curvature(refined.batch), precision)
