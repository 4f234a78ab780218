"""circlesub in vpype: the ``circlesub-refine`` and ``circlesub-smooth`` layer processors.

``pip install 'circlesub[vpype]'`` installs them; vpype finds them through the
``vpype.plugins`` entry points of pyproject.toml and lists them under "Plugins" in
``vpype --help``::

    vpype read in.svg circlesub-smooth --tolerance 0.1mm linesort write out.svg

Each works on the lines of a layer (complex arrays in CSS pixels, as vpype holds them)
with the command line's own jobs: ``circlesub-refine`` is ``circlesub refine``
(:func:`circlesub.jobs.refining.refine_documents`), ``circlesub-smooth`` is
``circlesub smooth`` (:func:`circlesub.jobs.smoothing.fit_document`), with their
defaults. A line whose last point is its first is closed. Lengths are vpype lengths
(``0.1mm``, ``0.5``: pixels), angles vpype angles (``30``, ``30deg``, ``0.5rad``).
circlesub's warnings go to vpype's log (``vpype -v`` also shows each line's fit); a bad
argument or input stops the pipeline with one ``Error:`` line.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import click
import numpy as np
import vpype as vp
import vpype_cli

from circlesub.commands.options import parse_end, parse_options
from circlesub.config import Config, load_config
from circlesub.errors import CliError, ConfigError, shown
from circlesub.jobs.refining import refine_documents
from circlesub.jobs.reporter import Reporter
from circlesub.model import Canvas, Document, Polyline
from circlesub.schemes import scheme_names

#: ``circlesub-smooth --tolerance T`` fits within ``(1 - SAMPLING) T`` and samples each
#: fitted cubic within ``SAMPLING T``: the polyline written keeps the fit's promise at T.
#: A quarter: on the sketch and two openclipart drawings it writes about half the points
#: that 1/20 does (a fit closer to T, sampled far finer than a pen draws), and 20 to 40 %
#: more than 1/2 does, whose fit, within T/2, smooths a stroke's jitter out much less.
SAMPLING = 1 / 4

HELP_GROUP = "Plugins"


class _Log(Reporter):
    """circlesub's voice in vpype: warnings through ``logging.warning``, the ``-v``
    reports through ``logging.info`` (vpype's ``-v`` shows them)."""

    def warn(self, message: str) -> None:
        logging.warning(shown(f"circlesub: {message}"))

    def info(self, message: str) -> None:
        logging.info(shown(f"circlesub: {message}"))


def _document(lines: vp.LineCollection, state: vpype_cli.State) -> tuple[Document, list[int]]:
    """The lines of the current layer with two points or more as a circlesub document
    (``closed: auto``: a line ending where it starts is closed), and their places.

    The document's page is vpype's page where there is one (a refine's long straight
    edges are long against it), else the layer's bounding box.
    """
    source = f"layer {state.current_layer_id}"
    kept = [k for k, line in enumerate(lines) if len(line) >= 2]
    polylines = [
        Polyline(
            f"line-{k + 1}",
            np.column_stack([lines[k].real, lines[k].imag]).astype(np.float64),
            where=f"{source}: line {k + 1}",
        )
        for k in kept
    ]
    size = state.document.page_size
    view_box = None if size is None else f"0 0 {float(size[0])!r} {float(size[1])!r}"
    return Document(source, polylines, canvas=Canvas(view_box=view_box)), kept


def _lines(lines: vp.LineCollection, kept: list[int], made: list[np.ndarray]) -> vp.LineCollection:
    """The layer with line ``kept[j]`` replaced by the (n, 2) points ``made[j]``, the
    others (fewer than two points) as they were, the layer's metadata kept."""
    out = list(lines)
    for k, points in zip(kept, made, strict=True):
        out[k] = points[:, 0] + 1j * points[:, 1]
    return lines.clone(out)


def _config(**flags: Any) -> Config:
    """The defaults with the processor's options on top; a refused one as vpype's
    ``Invalid value for '--depth': ...``."""
    try:
        return load_config(None).with_flags(**flags)
    except ConfigError as e:
        raise _bad(e) from None


def _bad(e: ConfigError) -> click.BadParameter:
    return click.BadParameter(e.message, param_hint=[e.where] if e.where else None)


def _failed(command: str, e: CliError) -> click.ClickException:
    """A data error of circlesub (a line it cannot refine, a job too big) as one
    ``Error: circlesub-refine: layer 1: line 3: ...`` line."""
    if isinstance(e, ConfigError) and e.where and e.where.startswith("--"):
        return _bad(e)
    place = f"{e.where}: " if e.where else ""
    return click.ClickException(shown(f"{command}: {place}{e.message}"))


def _corner_angle(text: str) -> float | str:
    """``--corner-angle``: ``auto``, ``off`` or a vpype angle (degrees by default)."""
    word = text.strip().lower()
    if word in ("auto", "off"):
        return word
    try:
        degrees = float(vp.convert_angle(word))
    except ValueError:
        raise click.BadParameter(
            f"{text!r} is not an angle, off or auto", param_hint=["--corner-angle"]
        ) from None
    return degrees


@click.command("circlesub-refine")
@click.option(
    "-s",
    "--scheme",
    type=click.Choice(scheme_names()),
    default="circle-four-point",
    show_default=True,
    help="Subdivision scheme (circle-four-point and circle-fit keep circles exact).",
)
@click.option(
    "-d",
    "--depth",
    type=vpype_cli.IntegerType(),
    help="Refinement steps, each about doubling the points [default: 4].",
)
@click.option(
    "-t",
    "--tolerance",
    type=vpype_cli.LengthType(),
    help="Depth auto instead of --depth: refine each line until one more step would move "
    "no point farther than this length.",
)
@click.option(
    "-a",
    "--corner-angle",
    type=vpype_cli.TextType(),
    default="auto",
    show_default=True,
    help="Keep every vertex turning more than this angle as a corner; auto: 30 degrees, "
    "long straight edges kept straight too; off: no corners.",
)
@click.option(
    "--start",
    type=vpype_cli.TextType(),
    help="End condition at the start of open lines: natural, constant-curvature, "
    "not-a-knot, fixed-direction:TX,TY, dummy-point:X,Y [default: the scheme's].",
)
@click.option(
    "--end",
    type=vpype_cli.TextType(),
    help="End condition at the end of open lines (as --start).",
)
@click.option(
    "-O",
    "--option",
    "options",
    multiple=True,
    metavar="KEY=VALUE",
    help="A scheme option (circlesub schemes lists them), e.g. -O tension=0.05.",
)
@click.option(
    "--max-points",
    type=vpype_cli.IntegerType(),
    help="Refuse a layer that would make more points than this [default: 20,000,000].",
)
@vpype_cli.layer_processor
@vpype_cli.pass_state
def refine(
    state: vpype_cli.State,
    lines: vp.LineCollection,
    scheme: str,
    depth: int | None,
    tolerance: float | None,
    corner_angle: str,
    start: str | None,
    end: str | None,
    options: tuple[str, ...],
    max_points: int | None,
) -> vp.LineCollection:
    """Refine lines with a (circle-preserving) subdivision scheme.

    Every line gets --depth steps of --scheme (default 4 steps of circle-four-point),
    or with --tolerance as many as it needs. Points sampled from a circle, at any
    spacing, refine to points on that circle; an interpolating scheme keeps every
    input point. Corners sharper than --corner-angle stay corners.
    """
    if depth is not None and tolerance is not None:
        raise click.BadParameter(
            "give --depth or --tolerance (depth auto), not both", param_hint=["--tolerance"]
        )
    if tolerance is not None and not 0 < tolerance < math.inf:
        raise click.BadParameter(
            f"must be a length > 0, not {tolerance:.6g} px", param_hint=["--tolerance"]
        )
    try:
        config = _config(
            scheme=scheme,
            depth="auto" if tolerance is not None else depth,
            tolerance=tolerance,
            start=parse_end(start, "--start"),
            end=parse_end(end, "--end"),
            options=parse_options(options),
            corner_angle=_corner_angle(corner_angle),
            max_points=max_points,
        )
    except ConfigError as e:
        raise _bad(e) from None
    document, kept = _document(lines, state)
    if not kept:
        return lines
    try:
        (result,) = refine_documents([document], config, _Log())
    except CliError as e:
        raise _failed("circlesub-refine", e) from None
    batch = result.refined.batch
    made = [
        np.vstack([points, points[:1]]) if closed else points
        for points, closed in zip(batch.split(), batch.closed.tolist(), strict=True)
    ]
    logging.info(
        f"circlesub-refine: {document.source}: {len(lines)} lines, "
        f"{sum(len(p.points) for p in document.polylines)} -> {sum(map(len, made))} points"
    )
    return _lines(lines, kept, made)


@click.command("circlesub-smooth")
@click.option(
    "-t",
    "--tolerance",
    type=vpype_cli.LengthType(),
    required=True,
    help="Required: the largest distance of an input point from the curve, and of the "
    "curve from the line (e.g. 0.1mm).",
)
@click.option(
    "-a",
    "--corner-angle",
    type=vpype_cli.AngleType(),
    default="60",
    show_default=True,
    help="A turn sharper than this angle (degrees by default) is a corner.",
)
@vpype_cli.layer_processor
@vpype_cli.pass_state
def smooth(
    state: vpype_cli.State, lines: vp.LineCollection, tolerance: float, corner_angle: float
) -> vp.LineCollection:
    """Fit hand-drawn lines with few smooth curves, within --tolerance.

    Each line becomes the fewest least-squares cubic Béziers and straight segments that
    keep every input point within --tolerance of the curve and the curve within it of
    the line; noise is averaged out, corners, straight runs and circles are kept. vpype
    holds polylines, so each cubic is written as points: the fit is made within 3/4 of
    --tolerance and each cubic sampled at equal parameter steps, enough that no chord
    strays more than 1/4 of it from the curve (n steps with n^2 >= max|B''| / (8 tol),
    the chord bound of a C2 curve); the polyline written keeps the promise at --tolerance.
    Straight segments stay single segments.
    """
    if not 0 < tolerance < math.inf:
        raise click.BadParameter(
            f"must be a length > 0, not {tolerance:.6g} px", param_hint=["--tolerance"]
        )
    if not 0.0 < corner_angle < 180.0:
        raise click.BadParameter(
            f"must be an angle between 0 and 180 degrees, not {corner_angle!r}",
            param_hint=["--corner-angle"],
        )
    from circlesub.jobs.smoothing import fit_document

    config = _config(tolerance=(1 - SAMPLING) * tolerance)
    document, kept = _document(lines, state)
    if not kept:
        return lines
    try:
        fitted = fit_document(document, config, corner_angle)
    except CliError as e:
        raise _failed("circlesub-smooth", e) from None
    made = [_sampled(path, SAMPLING * tolerance) for path in fitted.segments]
    for line in fitted.reports:
        logging.info(shown(f"circlesub-smooth: {document.source}: {line}"))
    return _lines(lines, kept, made)


def _sampled(path: Any, tolerance: float) -> np.ndarray:
    """A fitted path (:class:`circlesub.schemes.fit.Path`) as points: each cubic
    flattened within ``tolerance`` (:func:`circlesub.schemes.flatten_path`), each line
    its end point; a closed path ends on its start."""
    from circlesub.schemes import flatten_path

    points = flatten_path(path.start, path.controls, path.straight, tolerance)
    if path.closed and not np.array_equal(points[-1], points[0]):
        points = np.vstack([points, points[:1]])
    return points


# vpype's --help groups its commands by this attribute (its own commands set it too).
refine.help_group = HELP_GROUP  # type: ignore[attr-defined]
smooth.help_group = HELP_GROUP  # type: ignore[attr-defined]
