"""The refine job: read documents, refine them through the core, write the outputs.

Polylines of one document that share a scheme and depth go through the core as one
ragged batch; the results are put back in document order.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TypeVar

import click
import numpy as np

from circlesub.config import Config, Settings
from circlesub.errors import ConfigError, DataError
from circlesub.model import Document, Polyline, Refined
from circlesub.schemes import Batch, SchemeError
from circlesub.schemes.analysis import arc_length, curvature
from circlesub.schemes.gate import validate
from circlesub.schemes.refine import subdivide

T = TypeVar("T")
FORMATS = ("svg", "csv", "json")
STDIO = "-"


@dataclass
class Job:
    """What the command line asked for, beside the config."""

    inputs: list[str]
    output: str = STDIO
    curvature: str | None = None
    input_format: str | None = None
    output_format: str | None = None
    flatten_curves: bool = False
    quiet: bool = False
    verbose: bool = False
    comb: bool = False  # SVG output: draw the curvature comb (cli.figures)
    comb_scale: float | None = None
    comb_side: str = "outside"
    show_input: bool = False  # SVG output: draw the input control polygon and points


@dataclass
class Result:
    """One document refined: the polylines and their curvature table columns."""

    refined: Refined
    s: np.ndarray
    kappa: np.ndarray
    depths: list[int] = field(default_factory=list)
    #: Warnings for stderr (self-intersections, tolerance not met, ...).
    warnings: list[str] = field(default_factory=list)
    #: Per polyline: points removed by ``simplify`` (None where it was not asked for).
    removed: list[int | None] = field(default_factory=list)
    #: Per polyline: the tolerance (NaN where none), for ``path_style: cubic``.
    tolerance: np.ndarray = field(default_factory=lambda: np.zeros(0))


def run(job: Job, config: Config) -> None:
    """Run a refine job end to end; outputs appear only if every step succeeded."""
    from circlesub.atomic import atomic_outputs

    targets = plan_outputs(job)
    with atomic_outputs() as out, progress(job, zip(job.inputs, targets, strict=True)) as jobs:
        for source, (path, curv_path) in jobs:
            document = read(source, job, config)
            result = refine_document(document, config)
            if not job.quiet:
                for warning in result.warnings:
                    click.echo(f"circlesub: warning: {warning}", err=True)
            fmt = output_format(path, job.output_format)
            if job.comb or job.show_input:
                figure = render_figure(
                    document, result, fmt, job, config.precision, config.path_style
                )
                out.add(path, figure)
            else:
                out.add(
                    path,
                    render(
                        result.refined, fmt, config.precision, config.path_style, result.tolerance
                    ),
                )
            if curv_path is not None:
                out.add(curv_path, render_curvature(result, config.precision))
            if job.verbose:
                report(document, result)


def progress(job: Job, items: Iterable[T]) -> contextlib.AbstractContextManager[Iterable[T]]:
    """A progress bar over the inputs on stderr, for several inputs on a terminal.

    Silent when stderr is not a terminal (pipelines, CI), under ``--quiet``, and for a
    single input, where a bar would have nothing to count.
    """
    listed = list(items)
    if job.quiet or len(listed) < 2 or not sys.stderr.isatty():
        return contextlib.nullcontext(listed)
    return click.progressbar(listed, label="refining", file=sys.stderr)


def plan_outputs(job: Job) -> list[tuple[str, str | None]]:
    """The output (and curvature) path of each input."""
    many = len(job.inputs) > 1
    if job.inputs.count(STDIO) > 1:
        raise ConfigError("stdin ('-') can be read only once", "INPUT")
    if not many:
        return _checked([(job.output, job.curvature)])
    if job.output == STDIO or not Path(job.output).is_dir():
        raise ConfigError(
            "several inputs need an existing output directory (-o DIR/)"
            if job.output == STDIO or job.output.endswith(("/", os.sep))
            else f"output directory does not exist: {job.output}",
            "--output",
        )
    if job.curvature is not None and not Path(job.curvature).is_dir():
        raise ConfigError("with several inputs, --curvature must be a directory", "--curvature")
    ext = job.output_format or "svg"
    plans, seen = [], set()
    for source in job.inputs:
        stem = "stdin" if source == STDIO else Path(source).stem
        if stem in seen:
            raise ConfigError(f"two inputs would write {stem}.{ext}", source)
        seen.add(stem)
        curv = (
            None if job.curvature is None else str(Path(job.curvature) / f"{stem}-curvature.csv")
        )
        plans.append((str(Path(job.output) / f"{stem}.{ext}"), curv))
    return _checked(plans)


def _checked(plans: list[tuple[str, str | None]]) -> list[tuple[str, str | None]]:
    """``plans``, once every target can be written (before any input is read)."""
    from circlesub.atomic import check_targets

    check_targets([path for pair in plans for path in pair if path is not None])
    return plans


def output_format(path: str, given: str | None) -> str:
    if given is not None:
        return given
    suffix = Path(path).suffix.lower().lstrip(".")
    return suffix if path != STDIO and suffix in FORMATS else "svg"


def read(source: str, job: Job, config: Config) -> Document:
    """Read one input (a path or stdin) with the size limit applied before parsing."""
    import stat

    from circlesub.readers import Limits, read_document
    from circlesub.readers.base import MAX_BYTES_HOW

    limits = Limits(max_bytes=config.max_bytes, max_points=config.max_input_points)
    limit = min(limits.max_bytes, 2**62)  # a read size must fit an index
    name = "<stdin>" if source == STDIO else source
    if source == STDIO:
        data = sys.stdin.buffer.read(limit + 1)
    else:
        try:
            with open(source, "rb") as f:
                info = os.fstat(f.fileno())
                if stat.S_ISREG(info.st_mode):
                    limits.check_bytes(info.st_size, source)  # refused before reading
                data = f.read(limit + 1)
        except OSError as e:
            raise DataError(f"cannot read input: {e.strerror or e}", source) from None
    if len(data) > limit:  # stdin, a pipe or a device: its size was not known
        raise DataError(f"input is over the limit of {limit:,} bytes ({MAX_BYTES_HOW})", name)
    fmt = job.input_format
    if fmt is None and source == STDIO:
        fmt = sniff(data)
    result = read_document(
        name,
        data,
        fmt,
        flatten_curves=job.flatten_curves,
        limits=limits,
    )
    if not job.quiet:
        for warning in result.warnings:
            click.echo(f"circlesub: warning: {warning}", err=True)
    return result.document


def sniff(data: bytes) -> str:
    """Format of stdin input from its first significant byte: ``<`` SVG, ``{`` JSON."""
    head = data.lstrip(b"\xef\xbb\xbf \t\r\n")[:1]
    return {b"<": "svg", b"{": "json", b"[": "json"}.get(head, "csv")


def resolve_closed(polyline: Polyline, setting: object) -> bool:
    """``closed: auto`` uses what the format said, else a repeated first point."""
    if setting is True or setting is False:
        return bool(setting)
    if polyline.closed is not None:
        return polyline.closed
    pts = polyline.points
    return len(pts) > 2 and bool(np.array_equal(pts[0], pts[-1]))


def refine_document(document: Document, config: Config) -> Result:
    """Refine every polyline of ``document`` with its effective settings."""
    polylines = document.polylines
    settings = [config.settings_for(p.id) for p in polylines]
    closed = [resolve_closed(p, s.closed) for p, s in zip(polylines, settings, strict=True)]
    document, removed, warnings = _simplify(document, settings, closed)
    polylines = document.polylines
    groups: dict[tuple[int, int | str], list[int]] = {}
    for k, s in enumerate(settings):
        groups.setdefault((id(s.scheme), s.depth), []).append(k)

    pieces: dict[int, tuple[Batch, np.ndarray, int]] = {}
    planned = 0
    runs, auto_runs = [], []
    for members in groups.values():
        s = settings[members[0]]
        batch = _batch(document, [polylines[k] for k in members], [closed[k] for k in members])
        valid = _guard(document, members, lambda b=batch, s=s: validate(b, s.scheme))
        if s.depth == "auto":  # planned as it goes, within what the fixed depths leave
            auto_runs.append((members, s, valid))
            continue
        planned += s.scheme.total_after(valid.sizes, valid.closed, s.depth)
        runs.append((members, s, valid))
    if planned > config.max_points:
        raise DataError(_too_many(planned, config, runs), document.source)
    depths: list[int] = [s.depth if s.depth != "auto" else 0 for s in settings]
    notes = [""] * len(polylines)
    for members, s, valid in runs:
        out = _guard(document, members, lambda v=valid, s=s, m=members: _refine(v, s, m, settings))
        is_input = _input_mask(valid, s, out)
        for j, k in enumerate(members):
            pieces[k] = (out, is_input, j)
    budget = config.max_points - planned
    for members, s, valid in auto_runs:
        auto = _guard(
            document,
            members,
            lambda v=valid, s=s, m=members, b=budget: _auto(v, s, m, settings, b),
        )
        budget -= int(auto.batch.sizes.sum())
        is_input = _auto_input_mask(s, auto.batch, auto.depths)
        for j, k in enumerate(members):
            pieces[k] = (auto.batch, is_input, j)
            depths[k] = int(auto.depths[j])
            notes[k], warning = _auto_note(polylines[k], settings[k], auto, j)
            if warning:
                warnings.append(warning)
    result = _assemble(document, pieces, depths)
    result.refined.notes = notes
    result.removed = removed
    result.tolerance = np.array(
        [np.nan if s.tolerance is None else s.tolerance for s in settings], dtype=np.float64
    )
    result.warnings = warnings + _crossings(document, result, config.strict)
    return result


def _simplify(
    document: Document, settings: list[Settings], closed: list[bool]
) -> tuple[Document, list[int | None], list[str]]:
    """The document with ``simplify`` applied to the polylines that ask for it."""
    wanted = [s.simplify is not None for s in settings]
    if not any(wanted):
        return document, [None] * len(settings), []
    from circlesub.sketch import simplify

    polylines = document.polylines
    kept = simplify(
        [p.points for p in polylines],
        closed,
        [np.nan if s.simplify is None else s.simplify for s in settings],
        [
            s.scheme.min_points_closed if c else s.scheme.min_points_open
            for s, c in zip(settings, closed, strict=True)
        ],
    )
    out = []
    for p, keep in zip(polylines, kept.keep, strict=True):
        if len(keep) == len(p.points):
            out.append(p)
            continue
        out.append(
            replace(
                p,
                points=p.points[keep],
                normals=None if p.normals is None else p.normals[keep],
                lines=None if p.lines is None else p.lines[keep],
            )
        )
    warnings = [
        f"polyline {polylines[k].id!r}: simplify works on 2-d polylines; this 3-d one is "
        "left as it is"
        for k in kept.skipped
    ]
    removed = [int(r) if w else None for r, w in zip(kept.removed, wanted, strict=True)]
    return replace(document, polylines=out), removed, warnings


def _auto(valid: Batch, s: Settings, members: list[int], settings: list[Settings], budget: int):
    """``depth: auto``: refine each polyline until the next step moves it <= tolerance."""
    from circlesub.schemes.adaptive import refine_to_tolerance

    return refine_to_tolerance(
        valid,
        s.scheme,
        np.array([settings[k].tolerance for k in members], dtype=np.float64),
        [settings[k].start for k in members],
        [settings[k].end for k in members],
        max_points=max(budget, 0),
    )


def _auto_input_mask(s: Settings, out: Batch, depths: np.ndarray) -> np.ndarray:
    """:func:`_input_mask` with a depth per polyline."""
    topo = out.topology
    local = np.arange(len(out.points)) - out.offsets[:-1][topo.seg]
    depth = depths[topo.seg]
    if s.scheme.interpolating:
        return local % (2**depth) == 0
    size = out.sizes[topo.seg]
    ends = ~out.closed[topo.seg] & ((local == 0) | (local == size - 1))
    return ends | (depth == 0)


def _auto_note(poly: Polyline, s: Settings, auto, j: int) -> tuple[str, str | None]:
    """The SVG comment on the depth reached, and a warning if the tolerance was not met."""
    depth, moved = int(auto.depths[j]), float(auto.deviation[j])
    if auto.met[j]:
        return (
            f"circlesub: depth auto reached {depth}: the next step would move no point more "
            f"than {moved:.3g} (tolerance {s.tolerance:g})",
            None,
        )
    note = (
        f"circlesub: depth auto stopped at {depth} by max_points: tolerance {s.tolerance:g} "
        f"not met (the last step moved points up to {moved:.3g})"
    )
    return note, f"polyline {poly.id!r}: {note.removeprefix('circlesub: ')}"


def _crossings(document: Document, result: Result, strict: bool) -> list[str]:
    """Warnings for refined curves that cross themselves; an error with ``strict``."""
    from circlesub.sketch import self_intersecting

    refined = result.refined
    batch = Batch(np.asarray(refined.points), np.asarray(refined.offsets), refined.closed)
    messages = []
    for k in np.flatnonzero(self_intersecting(batch)).tolist():
        poly = document.polylines[k]
        message = f"polyline {poly.id!r} crosses itself after refining"
        if strict:
            raise DataError(f"{message} (--strict)", poly.where or document.source)
        messages.append(f"{poly.where or document.source}: {message}")
    return messages


def _batch(document: Document, polys: list[Polyline], closed: list[bool]) -> Batch:
    normals = [p.normals for p in polys]
    return Batch.from_polylines(
        [p.points for p in polys], closed, normals if any(n is not None for n in normals) else None
    )


def _refine(valid: Batch, s: Settings, members: list[int], settings: list[Settings]) -> Batch:
    starts = [settings[k].start for k in members]
    ends = [settings[k].end for k in members]
    assert s.depth != "auto"  # depth auto goes through _auto
    return subdivide(valid, s.scheme, s.depth, starts, ends)  # validated by the caller


def _guard(document: Document, members: list[int], call):
    """Run a core call, turning its SchemeError into a DataError at the polyline's place."""
    try:
        return call()
    except SchemeError as e:
        if e.polyline is None:
            raise DataError(e.message, document.source) from None
        poly = document.polylines[members[e.polyline]]
        message = e.message
        if message.startswith("polyline "):
            message = f"polyline {poly.id!r} {message.removeprefix('polyline ')}"
        else:
            message = f"polyline {poly.id!r}: {message}"
        if message.endswith("for a closed polyline") and poly.closed is None:
            message += " (closed because its last point repeats its first; --open keeps it open)"
        raise DataError(message, poly.where or document.source) from None


def _too_many(planned: int, config: Config, runs: list) -> str:
    fits = []
    for _members, s, valid in runs:
        depth = s.depth
        while depth > 0 and s.scheme.total_after(
            valid.sizes, valid.closed, depth
        ) > config.max_points / max(len(runs), 1):
            depth -= 1
        fits.append(depth)
    return (
        f"the job would make {planned:,} points, more than max_points = "
        f"{config.max_points:,}; depth {min(fits)} fits (or raise --max-points)"
    )


def _input_mask(valid: Batch, s: Settings, out: Batch) -> np.ndarray:
    """Which refined points are the input's own (after the gate's normalisation)."""
    topo = out.topology
    local = np.arange(len(out.points)) - out.offsets[:-1][topo.seg]
    if s.depth == 0:
        return np.ones(len(out.points), dtype=bool)
    assert s.depth != "auto"  # depth auto has _auto_input_mask
    if s.scheme.interpolating:
        return local % (2**s.depth) == 0
    size = out.sizes[topo.seg]
    opened = ~out.closed[topo.seg]
    return opened & ((local == 0) | (local == size - 1))


def _assemble(
    document: Document, pieces: dict[int, tuple[Batch, np.ndarray, int]], depths: list[int]
) -> Result:
    polylines = document.polylines
    batches = {id(out) for out, _, _ in pieces.values()}
    first = pieces[0] if pieces else None
    if (
        first is not None
        and len(batches) == 1
        and first[0].count == len(polylines)
        and all(pieces[k][2] == k for k in range(len(polylines)))
    ):  # one group, already in document order: nothing to reassemble
        batch, mask = first[0], first[1]
    else:
        pts, masks, closed = [], [], []
        for k in range(len(polylines)):
            out, is_input, j = pieces[k]
            lo, hi = out.offsets[j], out.offsets[j + 1]
            pts.append(out.points[lo:hi])
            masks.append(is_input[lo:hi])
            closed.append(bool(out.closed[j]))
        batch = Batch.from_polylines(pts, closed)
        mask = np.concatenate(masks) if masks else np.zeros(0, dtype=bool)
    refined = Refined(
        ids=[p.id for p in polylines],
        points=batch.points,
        offsets=batch.offsets,
        closed=batch.closed,
        is_input=mask,
        styles=[p.style for p in polylines],
        canvas=document.canvas,
    )
    return Result(refined, arc_length(batch), curvature(batch), depths)


def render(
    refined: Refined,
    fmt: str,
    precision: int,
    path_style: str = "polyline",
    tolerance: np.ndarray | None = None,
) -> str:
    from circlesub import writers

    if fmt == "csv":
        return writers.points_csv(refined, precision)
    if fmt == "json":
        return writers.points_json(refined, precision)
    return writers.svg_document(refined, precision, path_style=path_style, tolerance=tolerance)


def render_figure(
    document: Document,
    result: Result,
    fmt: str,
    job: Job,
    precision: int,
    path_style: str = "polyline",
) -> str:
    """The SVG of :func:`render` with the comb and/or the input polygon (``--comb``)."""
    from circlesub import figures

    if fmt != "svg":
        raise ConfigError(f"--comb and --show-input draw SVG, not {fmt}", "--format")
    refined = result.refined
    return figures.refine_svg_extras(
        render(refined, fmt, precision, path_style, result.tolerance),
        refined,
        result.kappa,
        precision,
        control=figures.Lines.of_document(document, refined.closed) if job.show_input else None,
        comb_scale=job.comb_scale,
        comb_side=job.comb_side,
        draw_comb=job.comb,
    )


def render_curvature(result: Result, precision: int) -> str:
    from circlesub import writers

    return writers.curvature_csv(result.refined, result.s, result.kappa, precision)


def report(document: Document, result: Result) -> None:
    n_in = sum(len(p.points) for p in document.polylines)
    click.echo(
        f"circlesub: {document.source}: {len(document.polylines)} polylines, "
        f"{n_in:,} points in, {len(result.refined.points):,} out",
        err=True,
    )
    notes = result.refined.notes or [""] * len(document.polylines)
    removed = result.removed or [None] * len(notes)
    for poly, cut, note in zip(document.polylines, removed, notes, strict=True):
        if cut is not None:
            click.echo(
                f"circlesub: polyline {poly.id!r}: simplify removed {cut:,} of "
                f"{len(poly.points):,} points",
                err=True,
            )
        if note:
            click.echo(
                f"circlesub: polyline {poly.id!r}: {note.removeprefix('circlesub: ')}", err=True
            )
