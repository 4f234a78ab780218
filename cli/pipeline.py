"""The refine job: read documents, refine them through the core, write the outputs.

Polylines of one document that share a scheme and depth go through the core as one
ragged batch; the results are put back in document order.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import click
import numpy as np

from cli.config import Config, Settings
from cli.errors import ConfigError, DataError
from cli.model import Document, Polyline, Refined
from schemes import Batch, SchemeError, refine
from schemes.analysis import arc_length, curvature
from schemes.gate import validate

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


@dataclass
class Result:
    """One document refined: the polylines and their curvature table columns."""

    refined: Refined
    s: np.ndarray
    kappa: np.ndarray
    depths: list[int] = field(default_factory=list)


def run(job: Job, config: Config) -> None:
    """Run a refine job end to end; outputs appear only if every step succeeded."""
    from cli.atomic import atomic_outputs

    targets = plan_outputs(job)
    with atomic_outputs() as out:
        for source, (path, curv_path) in zip(job.inputs, targets, strict=True):
            document = read(source, job, config)
            result = refine_document(document, config)
            fmt = output_format(path, job.output_format)
            out.add(path, render(result.refined, fmt, config.precision))
            if curv_path is not None:
                out.add(curv_path, render_curvature(result, config.precision))
            if job.verbose:
                report(document, result)


def plan_outputs(job: Job) -> list[tuple[str, str | None]]:
    """The output (and curvature) path of each input."""
    many = len(job.inputs) > 1
    if job.inputs.count(STDIO) > 1:
        raise ConfigError("stdin ('-') can be read only once", "INPUT")
    if not many:
        return [(job.output, job.curvature)]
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
    return plans


def output_format(path: str, given: str | None) -> str:
    if given is not None:
        return given
    suffix = Path(path).suffix.lower().lstrip(".")
    return suffix if path != STDIO and suffix in FORMATS else "svg"


def read(source: str, job: Job, config: Config) -> Document:
    """Read one input (a path or stdin) with the size limit applied before parsing."""
    from cli.readers import Limits, read_document

    limit = config.max_bytes
    name = "<stdin>" if source == STDIO else source
    if source == STDIO:
        data = sys.stdin.buffer.read(limit + 1)
    else:
        try:
            with open(source, "rb") as f:
                data = f.read(limit + 1)
        except OSError as e:
            raise DataError(f"cannot read input: {e.strerror or e}", source) from None
    if len(data) > limit:
        raise DataError(
            f"input is larger than limits.max_bytes = {limit:,} bytes (raise it in the config)",
            name,
        )
    fmt = job.input_format
    if fmt is None and source == STDIO:
        fmt = sniff(data)
    result = read_document(
        name,
        data,
        fmt,
        flatten_curves=job.flatten_curves,
        limits=Limits(max_bytes=limit, max_points=config.max_input_points),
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
    groups: dict[tuple[int, int], list[int]] = {}
    for k, s in enumerate(settings):
        groups.setdefault((id(s.scheme), s.depth), []).append(k)

    pieces: dict[int, tuple[Batch, np.ndarray, int]] = {}
    planned = 0
    runs = []
    for members in groups.values():
        s = settings[members[0]]
        batch = _batch(document, [polylines[k] for k in members], [closed[k] for k in members])
        valid = _guard(document, members, lambda b=batch, s=s: validate(b, s.scheme))
        planned += s.scheme.total_after(valid.sizes, valid.closed, s.depth)
        runs.append((members, s, valid))
    if planned > config.max_points:
        raise DataError(_too_many(planned, config, runs), document.source)
    for members, s, valid in runs:
        out = _guard(document, members, lambda v=valid, s=s, m=members: _refine(v, s, m, settings))
        is_input = _input_mask(valid, s, out)
        for j, k in enumerate(members):
            pieces[k] = (out, is_input, j)
    return _assemble(document, pieces, [settings[k].depth for k in range(len(polylines))])


def _batch(document: Document, polys: list[Polyline], closed: list[bool]) -> Batch:
    normals = [p.normals for p in polys]
    return Batch.from_polylines(
        [p.points for p in polys], closed, normals if any(n is not None for n in normals) else None
    )


def _refine(valid: Batch, s: Settings, members: list[int], settings: list[Settings]) -> Batch:
    starts = [settings[k].start for k in members]
    ends = [settings[k].end for k in members]
    return refine(valid, s.scheme, s.depth, starts, ends)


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
    if s.scheme.interpolating:
        return local % (2**s.depth) == 0
    size = out.sizes[topo.seg]
    opened = ~out.closed[topo.seg]
    return opened & ((local == 0) | (local == size - 1))


def _assemble(
    document: Document, pieces: dict[int, tuple[Batch, np.ndarray, int]], depths: list[int]
) -> Result:
    polylines = document.polylines
    pts, masks, closed = [], [], []
    for k in range(len(polylines)):
        out, is_input, j = pieces[k]
        lo, hi = out.offsets[j], out.offsets[j + 1]
        pts.append(out.points[lo:hi])
        masks.append(is_input[lo:hi])
        closed.append(bool(out.closed[j]))
    batch = Batch.from_polylines(pts, closed)
    refined = Refined(
        ids=[p.id for p in polylines],
        points=batch.points,
        offsets=batch.offsets,
        closed=batch.closed,
        is_input=np.concatenate(masks) if masks else np.zeros(0, dtype=bool),
        styles=[p.style for p in polylines],
        canvas=document.canvas,
    )
    return Result(refined, arc_length(batch), curvature(batch), depths)


def render(refined: Refined, fmt: str, precision: int) -> str:
    from cli import writers

    if fmt == "csv":
        return writers.points_csv(refined, precision)
    if fmt == "json":
        return writers.points_json(refined, precision)
    return writers.svg_document(refined, precision)


def render_curvature(result: Result, precision: int) -> str:
    from cli import writers

    return writers.curvature_csv(result.refined, result.s, result.kappa, precision)


def report(document: Document, result: Result) -> None:
    n_in = sum(len(p.points) for p in document.polylines)
    click.echo(
        f"circlesub: {document.source}: {len(document.polylines)} polylines, "
        f"{n_in:,} points in, {len(result.refined.points):,} out",
        err=True,
    )
