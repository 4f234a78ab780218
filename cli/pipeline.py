"""The refine job, top to bottom: read, prepare, plan, execute, assemble, write.

::

    run(job, config)
      plan_outputs   where each input's outputs go (checked before anything is read)
      read           each input into a Document (a size limit before parsing)
      prepare        per polyline: its settings, open or closed, simplify
      plan           the polylines of ALL inputs that share a scheme and a depth form one
                     group: one validated ragged batch, one core call; the size guard
      execute        the core calls
      assemble       each document's polylines back in order, with curvature
      write          every output, all or nothing (circlesub.atomic)

Everything said on stderr (warnings, ``--verbose`` lines, the progress bar) goes
through one :class:`Reporter`. Core errors carry the index of the polyline to blame;
:func:`located` turns them into a message at that polyline's place in its file.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING, Any, TypeVar

import click
import numpy as np

from circlesub import memory, short
from circlesub.config import Config, Settings
from circlesub.errors import ConfigError, DataError
from circlesub.model import Document, Polyline, Refined
from circlesub.records import field, record, replace
from circlesub.schemes import (
    Batch,
    Scheme,
    SchemeError,
    arc_length,
    arc_length_and_curvature,
    depth_that_fits,
    subdivide,
    validate,
)

if TYPE_CHECKING:
    from circlesub.atomic import Content, Pieces
    from circlesub.check import Check
    from circlesub.readers import Limits, ReadResult
    from circlesub.schemes import Adaptive

T = TypeVar("T")
FORMATS = ("svg", "csv", "json")
STDIO = "-"


@record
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
    comb: bool = False  # SVG output: draw the curvature comb (circlesub.figures)
    comb_scale: float | None = None
    comb_side: str = "outside"
    show_input: bool = False  # SVG output: draw the input control polygon and points
    jobs: int = 1  # processes to share the inputs among (circlesub.workers); 0: one per core
    check: bool = False  # --check: compare the outputs with the files there, write nothing
    diff: bool = False  # --diff: --check, and a unified diff of each change on stdout


@record(frozen=True, eq=False)
class Result:
    """One document refined: the polylines and their curvature table columns.

    Attributes
    ----------
    refined : Refined
    s, kappa : (N,) float
        Arc length and curvature at every refined point.
    depths : list of int
        Per polyline, the depth applied (the one reached, for ``depth: auto``).
    removed : list of int or None
        Per polyline, points removed by ``simplify`` (None where it was not asked for).
    tolerance : (m,) float
        Per polyline, the tolerance (NaN where none), for ``path_style: cubic``.
    crosses : (m,) bool
        Per polyline, whether the refined curve crosses itself.
    """

    refined: Refined
    s: np.ndarray
    kappa: np.ndarray
    depths: list[int]
    removed: list[int | None]
    tolerance: np.ndarray
    crosses: np.ndarray


# ----------------------------------------------------------------------------- stderr


class Reporter:
    """The one voice on stderr: warnings, ``--verbose`` lines and the progress bar."""

    def __init__(self, quiet: bool = False, verbose: bool = False, bars: bool = True) -> None:
        self.quiet = quiet
        self.verbose = verbose
        self.bars = bars

    @classmethod
    def of(cls, job: Job, bars: bool = True) -> Reporter:
        return cls(quiet=job.quiet, verbose=job.verbose, bars=bars)

    def warn(self, message: str) -> None:
        """``circlesub: warning: message``, unless ``--quiet``."""
        if not self.quiet:
            click.echo(f"circlesub: warning: {message}", err=True)

    def info(self, message: str) -> None:
        """``circlesub: message``, with ``--verbose`` only."""
        if self.verbose:
            click.echo(f"circlesub: {message}", err=True)

    def progress(
        self, items: Iterable[T], label: str
    ) -> contextlib.AbstractContextManager[Iterable[T]]:
        """A progress bar over ``items`` on stderr, for several items on a terminal.

        Silent when stderr is not a terminal (pipelines, CI), under ``--quiet``, for a
        single item, where a bar would have nothing to count, and without ``bars`` (a
        share of ``--jobs``, whose bar would end before the others' work).
        """
        listed = list(items)
        if self.quiet or not self.bars or len(listed) < 2 or not sys.stderr.isatty():
            return contextlib.nullcontext(listed)
        return click.progressbar(listed, label=label, file=sys.stderr)


# ----------------------------------------------------------------------------- the job


def run(job: Job, config: Config, targets: list[tuple[str, str | None]] | None = None) -> None:
    """Run a refine job end to end.

    One input: its outputs appear only if every step succeeded. Several inputs: each
    input that fails is named on stderr, every other one is written, and the run then
    fails; with ``--strict`` (``strict: true``) one failure writes nothing. With
    ``--jobs`` N, the inputs are shared among N processes (:mod:`circlesub.workers`);
    the outputs are the same bytes, written by this one. ``targets``:
    :func:`plan_outputs` of the job, where the caller has it already.
    """
    from circlesub.atomic import atomic_outputs

    reporter = Reporter.of(job)
    if targets is None:
        targets = plan_outputs(job)
    tolerant = len(job.inputs) > 1 and not config.strict
    parts = [range(len(job.inputs))]
    if job.jobs != 1 and len(job.inputs) > 1 and STDIO not in job.inputs:
        from circlesub import workers

        parts = workers.shares([_size(path) for path in job.inputs], workers.workers(job.jobs))
    with atomic_outputs(checker(job)) as out:
        if len(parts) == 1:
            failed = refine_share(parts[0], job, config, targets, tolerant, reporter, out.add)
        else:  # workers was imported above, to share the inputs out
            failed = []
            work = functools.partial(refine_share_apart, job, config, targets, tolerant)
            with memory.shared_by(len(parts)):
                answers = workers.run_shared(work, parts)
            for outputs, share_failed in answers:
                for path, content in outputs:
                    out.add(path, content)
                failed += share_failed
    checked = job.check or job.diff
    Failures(tolerant, failed).raise_if_any(len(job.inputs), "checked" if checked else "written")
    out.finish_check()


def checker(job: Job) -> Check | None:
    """The comparison ``--check``/``--diff`` asks for (:mod:`circlesub.check`), to give
    :func:`circlesub.atomic.atomic_outputs`; None when the outputs are to be written."""
    if not (job.check or job.diff):
        return None
    from circlesub.check import Check

    return Check(diff=job.diff, quiet=job.quiet)


def refine_share(
    share: range,
    job: Job,
    config: Config,
    targets: list[tuple[str, str | None]],
    tolerant: bool,
    reporter: Reporter,
    add: Callable[[str, Content], None],
) -> list[str]:
    """Read, refine and render the inputs of ``share`` (indices into ``job.inputs``),
    each output given to ``add``; the names of the inputs that failed (tolerant)."""
    failures = Failures(tolerant)
    inputs = [(job.inputs[k], targets[k]) for k in share]
    with reporter.progress(inputs, "reading") as items:
        read_in = [
            failures.attempt(
                functools.partial(
                    read, source, job, config, reporter, preserving(job, config, path)
                )
            )
            for source, (path, _) in items
        ]
    kept = [(d, t) for d, (_, t) in zip(read_in, inputs, strict=True) if d is not None]
    results = refine_all([d for d, _ in kept], job, config, reporter, failures)
    pairs = [(d, r, t) for (d, t), r in zip(kept, results, strict=True) if r is not None]
    with reporter.progress(pairs, "writing") as written:
        for document, result, target in written:
            failures.attempt(functools.partial(write, add, document, result, target, job, config))
            report(document, result, reporter)
    return failures.failed


def refine_share_apart(
    job: Job,
    config: Config,
    targets: list[tuple[str, str | None]],
    tolerant: bool,
    share: range,
) -> tuple[list[tuple[str, Content]], list[str]]:
    """:func:`refine_share` in a worker: the outputs rendered to bytes and returned."""
    from circlesub.atomic import rendered

    outputs: list[tuple[str, Content]] = []
    failed = refine_share(
        share,
        job,
        config,
        targets,
        tolerant,
        Reporter.of(job, bars=False),
        lambda path, content: outputs.append((path, rendered(content))),
    )
    return outputs, failed


def _size(path: str) -> int:
    """An input's size on disk, to share the inputs out evenly (0 if it cannot be told)."""
    try:
        return os.stat(path).st_size
    except (OSError, ValueError):
        return 0


def write(
    add: Callable[[str, Content], None],
    document: Document,
    result: Result,
    target: tuple[str, str | None],
    job: Job,
    config: Config,
) -> None:
    """Render one document's outputs, each given to ``add`` (the atomic writer's
    :meth:`~circlesub.atomic.AtomicOutputs.add`); a writer's error names the input."""
    path, curv_path = target
    try:
        add(path, render_output(document, result, output_format(path, job), job, config))
        if curv_path is not None:
            add(curv_path, render_curvature(result, config.precision, document))
    except DataError as e:  # e.g. "coordinates span more than the float range allows"
        if e.where is None:
            e.where = document.source
        raise


def refine_all(
    documents: list[Document], job: Job, config: Config, reporter: Reporter, failures: Failures
) -> list[Result | None]:
    """Every document refined in one batch; if that fails and failures are tolerated,
    document by document, so that only the inputs at fault are left out (None)."""
    per_point = memory.bytes_per_point(
        curvature=job.curvature is not None,
        cubic=config.path_style == "cubic",
        figure=job.comb or job.show_input,
    )
    held = Held(quiet=reporter.quiet, verbose=reporter.verbose)
    try:
        results: list[Result | None] = list(refine_documents(documents, config, held, per_point))
    except DataError:
        if not failures.tolerant:
            raise
        return [
            failures.attempt(functools.partial(refine_document, d, config, reporter))
            for d in documents
        ]
    held.replay(reporter)
    return results


class Failures:
    """Errors of single inputs in a several-input run: named on stderr, the rest goes on.

    Not ``tolerant`` (one input, or ``--strict``): the first error stops the run.
    """

    def __init__(self, tolerant: bool, failed: list[str] | None = None) -> None:
        self.tolerant = tolerant
        self.failed: list[str] = [] if failed is None else failed

    def attempt(self, call: Callable[[], T]) -> T | None:
        """``call()``, or None after naming its :class:`DataError` on stderr."""
        if not self.tolerant:
            return call()
        try:
            return call()
        except DataError as e:
            click.echo(e.line(), err=True)
            self.failed.append(e.where or "")
            return None

    def raise_if_any(self, inputs: int, done: str = "written") -> None:
        """The error naming how many inputs failed; ``done``: what became of the others."""
        if self.failed:
            strict = "writes none" if done == "written" else "checks none"
            raise DataError(
                f"{len(self.failed)} of {inputs} inputs failed (named above); the others "
                f"were {done} (--strict {strict} when one fails)"
            )


class Held(Reporter):
    """A reporter that keeps its warnings until :meth:`replay` (a batch may be redone)."""

    def __init__(self, quiet: bool = False, verbose: bool = False) -> None:
        super().__init__(quiet, verbose)
        self.held: list[str] = []

    def warn(self, message: str) -> None:
        self.held.append(message)

    def replay(self, reporter: Reporter) -> None:
        for message in self.held:
            reporter.warn(message)
        self.held.clear()


def refine_document(
    document: Document, config: Config, reporter: Reporter | None = None
) -> Result:
    """Refine every polyline of one document with its effective settings."""
    return refine_documents([document], config, reporter or Reporter())[0]


def refine_documents(
    documents: list[Document],
    config: Config,
    reporter: Reporter,
    per_point: int = memory.BASE,
) -> list[Result]:
    """Refine the polylines of every document, batched across documents.

    ``per_point`` is the estimate of peak bytes per output point
    (:func:`circlesub.memory.bytes_per_point`) by which the job is sized up front.
    """
    prepared = [prepare(document, config, reporter) for document in documents]
    plan = make_plan(prepared, config, per_point)
    pieces = execute(plan, reporter)
    results = [assemble(p, pieces[d]) for d, p in enumerate(prepared)]
    if any(p.joins is not None for p in prepared):  # --corner-angle
        from circlesub.corners import unsplit

        results = [unsplit(r, p) for r, p in zip(results, prepared, strict=True)]
    for p, result in zip(prepared, results, strict=True):
        for message in crossings(p.whole or p.document, result.crosses, config.strict):
            reporter.warn(message)
    return results


# ----------------------------------------------------------------------------- outputs


def plan_outputs(job: Job) -> list[tuple[str, str | None]]:
    """The output (and curvature) path of each input."""
    many = len(job.inputs) > 1
    if job.inputs.count(STDIO) > 1:
        raise ConfigError("stdin ('-') can be read only once", "INPUT")
    if not many:
        return _checked([(job.output, job.curvature)], job)
    from pathlib import Path  # not for one input (start-up)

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
    return _checked(plans, job)


def _checked(plans: list[tuple[str, str | None]], job: Job) -> list[tuple[str, str | None]]:
    """``plans``, once every target can be written, or with ``--check`` compared (only
    files can be), before any input is read."""
    from circlesub.atomic import check_targets

    check_targets([path for pair in plans for path in pair if path is not None])
    if job.check or job.diff:
        from circlesub.check import refuse_streams

        refuse_streams(plans)
    return plans


def output_format(path: str, job: Job) -> str:
    """The format to write at ``path``: as asked, else from its suffix, else SVG."""
    if job.output_format is not None:
        return job.output_format
    suffix = path_suffix(path).lower().lstrip(".")
    return suffix if path != STDIO and suffix in FORMATS else "svg"


def path_suffix(path: str) -> str:
    """``pathlib.PurePath(path).suffix``, without importing :mod:`pathlib` (which loads
    urllib.parse and ipaddress): the last dot and what follows in the last name, if
    that dot is neither its first nor its last character."""
    names = [name for name in path.split(os.sep) if name and name != "."]
    name = names[-1] if names else ""
    dot = name.rfind(".")
    return name[dot:] if 0 < dot < len(name) - 1 else ""


# ----------------------------------------------------------------------------- read


def preserving(job: Job, config: Config, path: str) -> bool:
    """Whether SVG input written to ``path`` keeps its document (:mod:`circlesub.svgdoc`)."""
    plain = not (job.comb or job.show_input) and config.path_style != "cubic"
    return plain and output_format(path, job) == "svg"


def read(
    source: str,
    job: Job,
    config: Config,
    reporter: Reporter | None = None,
    preserve: bool = False,
    svg_reader: Callable[[str, bytes, Limits], ReadResult] | None = None,
) -> Document:
    """Read one input (a path or stdin) with the size limit applied before parsing.

    With ``preserve``, SVG is read by :func:`circlesub.svgdoc.read_preserving`; with
    ``svg_reader``, by ``svg_reader(name, data, limits)`` (``smooth``).
    """
    from circlesub.readers import Limits, format_of, read_document
    from circlesub.readers.source import read_source

    limits = Limits(max_bytes=config.max_bytes, max_points=config.max_input_points)
    name = "<stdin>" if source == STDIO else source
    data = read_source(source, limits)
    fmt = job.input_format
    if fmt is None and source == STDIO:
        fmt = sniff(data)
    if svg_reader is not None and format_of(name, fmt) == "svg":
        result = svg_reader(name, data, limits)
    elif preserve and format_of(name, fmt) == "svg":
        from circlesub.svgdoc import read_preserving

        result = read_preserving(name, data, flatten_curves=job.flatten_curves, limits=limits)
    else:
        result = read_document(name, data, fmt, flatten_curves=job.flatten_curves, limits=limits)
    for warning in result.warnings:
        (reporter or Reporter.of(job)).warn(warning)
    return result.document


def sniff(data: bytes) -> str:
    """Format of stdin input from its first significant byte: ``<`` SVG, ``{`` JSON."""
    head = data.lstrip(b"\xef\xbb\xbf \t\r\n")[:1]
    return {b"<": "svg", b"{": "json", b"[": "json"}.get(head, "csv")


# ----------------------------------------------------------------------------- prepare


@record(frozen=True, eq=False)
class Prepared:
    """One document ready for the core: each polyline with its settings.

    ``document`` is the input after ``simplify``; ``removed`` counts what it took.
    """

    document: Document
    settings: list[Settings]
    closed: list[bool]
    removed: list[int | None]
    aside: list[bool] = field(default_factory=list)  # too short: written unrefined
    joins: list[Any] | None = None  # --corner-angle: circlesub.corners.Join per polyline
    whole: Document | None = None  # --corner-angle: the document before the split


def prepare(document: Document, config: Config, reporter: Reporter) -> Prepared:
    """Settings and closedness of every polyline, ``simplify`` where asked, and the
    polylines too short for their scheme set aside (:func:`too_short`)."""
    settings = [config.settings_for(p.id) for p in document.polylines]
    closed = [
        resolve_closed(p, s.closed) for p, s in zip(document.polylines, settings, strict=True)
    ]
    document, removed = simplified(document, settings, closed, reporter)
    document = short.closing_repeat_dropped(document, closed)
    joins, whole = None, None
    if config.corner_angle is not None:
        from circlesub import corners

        whole, per = document, settings
        document, closed, joins = corners.split(document, closed, config.corner_angle)
        settings = [per[k] for k, j in enumerate(joins) for _ in range(j.first, j.stop)]
        removed = [removed[k] for k, j in enumerate(joins) for _ in range(j.first, j.stop)]
    aside = short.too_short(document, settings, closed, config.strict, reporter.warn)
    return Prepared(document, settings, closed, removed, aside, joins, whole)


def resolve_closed(polyline: Polyline, setting: object) -> bool:
    """``closed: auto`` uses what the format said, else a repeated first point."""
    if setting is True or setting is False:
        return bool(setting)
    if polyline.closed is not None:
        return polyline.closed
    pts = polyline.points
    return len(pts) > 2 and short.closes_on_start(pts)


def simplified(
    document: Document, settings: list[Settings], closed: list[bool], reporter: Reporter
) -> tuple[Document, list[int | None]]:
    """The document with ``simplify`` applied to the polylines that ask for it."""
    wanted = [s.simplify is not None for s in settings]
    if not any(wanted):
        return document, [None] * len(settings)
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
    for k in kept.skipped:
        reporter.warn(
            f"polyline {polylines[k].id!r}: simplify works on 2-d polylines; this 3-d one is "
            "left as it is"
        )
    removed = [int(r) if w else None for r, w in zip(kept.removed, wanted, strict=True)]
    return replace(document, polylines=out), removed


# ----------------------------------------------------------------------------- plan


@record(frozen=True, eq=False)
class Group:
    """Polylines that go through the core in one call.

    Attributes
    ----------
    scheme : Scheme
    depth : int or "auto"
    members : list of (document, polyline) index pairs
        In document order, then polyline order.
    valid : Batch
        Their points, through the core's gate (:func:`circlesub.schemes.validate`).
    """

    scheme: Scheme
    depth: int | str
    members: list[tuple[int, int]]
    valid: Batch


@record(frozen=True, eq=False)
class Plan:
    """The groups of a job: fixed depths (across documents) and ``depth: auto`` ones
    (one per document, each within what its fixed depths leave of ``max_points``)."""

    prepared: list[Prepared]
    fixed: list[Group]
    auto: list[Group]
    budget: list[int]  # per document, max_points less its fixed-depth output


def make_plan(prepared: list[Prepared], config: Config, per_point: int = memory.BASE) -> Plan:
    """Group the polylines, validate each group once, and refuse a job over
    ``max_points`` or over the memory the process can have (before any work)."""
    keys: dict[tuple[Scheme, int | str, int, int], list[tuple[int, int]]] = {}
    for d, p in enumerate(prepared):
        for k, (s, poly) in enumerate(zip(p.settings, p.document.polylines, strict=True)):
            if p.aside and p.aside[k]:
                continue
            per_document = d if s.depth == "auto" else -1
            dim = poly.points.shape[1] if poly.points.ndim == 2 else 0
            keys.setdefault((s.scheme, s.depth, dim, per_document), []).append((d, k))
    fixed: list[Group] = []
    auto: list[Group] = []
    for (scheme, depth, _, _), members in keys.items():
        group = Group(scheme, depth, members, _validated(prepared, scheme, members))
        (auto if depth == "auto" else fixed).append(group)
    planned = [0] * len(prepared)
    runs: list[list[tuple[Group, np.ndarray]]] = [[] for _ in prepared]
    for group in fixed:
        owner = np.array([d for d, _ in group.members], dtype=np.intp)
        for d in dict.fromkeys(owner.tolist()):
            mask = owner == d
            sizes, closed = group.valid.sizes[mask], group.valid.closed[mask]
            planned[d] += group.scheme.total_after(sizes, closed, int(group.depth))
            runs[d].append((group, mask))
    for d, p in enumerate(prepared):
        if planned[d] > config.max_points:
            raise DataError(_too_many(planned[d], config, runs[d]), p.document.source)
    if prepared:  # every output is held until the all-or-nothing commit: the sum counts
        biggest = prepared[int(np.argmax(planned))].document.source
        memory.check(sum(planned), per_point, biggest)
        memory.reuse_freed_memory(sum(planned))
    budget = [config.max_points - n for n in planned]
    free = memory.available()
    if auto and free is not None:  # depth auto: as many points as memory allows, too
        spare = free // per_point - sum(planned)
        budget = [min(b, spare) for b in budget]
    return Plan(prepared, fixed, auto, budget)


def _validated(prepared: list[Prepared], scheme: Scheme, members: list[tuple[int, int]]) -> Batch:
    polylines = [prepared[d].document.polylines[k] for d, k in members]
    normals = [p.normals for p in polylines]
    batch = Batch.from_polylines(
        [p.points for p in polylines],
        [prepared[d].closed[k] for d, k in members],
        normals if any(n is not None for n in normals) else None,
    )
    return core(prepared, members, lambda: validate(batch, scheme))


def _too_many(planned: int, config: Config, runs: list[tuple[Group, np.ndarray]]) -> str:
    share = config.max_points / max(len(runs), 1)
    fits = [
        depth_that_fits(g.scheme, g.valid.sizes[mask], g.valid.closed[mask], int(g.depth), share)
        for g, mask in runs
    ]
    return (
        f"the job would make {planned:,} points, more than max_points = "
        f"{config.max_points:,}; depth {min(fits)} fits (or raise --max-points)"
    )


# ----------------------------------------------------------------------------- execute


@record(frozen=True, eq=False)
class Output:
    """What one core call made, and what is measured on it (once, for every document).

    Attributes
    ----------
    batch : Batch
        The refined polylines of a group, in the group's order.
    is_input : (N,) bool
    s, kappa : (N,) float
        Arc length and curvature, computed together
        (:func:`circlesub.schemes.arc_length_and_curvature`).
    crosses : (m,) bool
        Which refined polylines cross themselves.
    depths : (m,) int
    notes : list of str
    """

    batch: Batch
    is_input: np.ndarray
    s: np.ndarray
    kappa: np.ndarray
    crosses: np.ndarray
    depths: np.ndarray
    notes: list[str]

    @classmethod
    def measure(
        cls, batch: Batch, is_input: np.ndarray, depths: np.ndarray, notes: list[str]
    ) -> Output:
        from circlesub.sketch import self_intersecting

        batch = Batch(batch.points, batch.offsets, batch.closed)  # normals are not written
        s, kappa = arc_length_and_curvature(batch)
        return cls(batch, is_input, s, kappa, self_intersecting(batch), depths, notes)


def execute(plan: Plan, reporter: Reporter) -> list[dict[int, tuple[Output, int]]]:
    """Run the core on every group; per document, polyline -> (its group's output, row)."""
    pieces: list[dict[int, tuple[Output, int]]] = [{} for _ in plan.prepared]
    for d, p in enumerate(plan.prepared):
        pieces[d].update(unrefined(p))
    for group in plan.fixed:
        depth = int(group.depth)
        out = core(plan.prepared, group.members, functools.partial(_subdivide, plan, group))
        output = Output.measure(
            out,
            group.scheme.input_mask(out, depth),
            np.full(out.count, depth),
            [""] * out.count,
        )
        for row, (d, k) in enumerate(group.members):
            pieces[d][k] = (output, row)
    for group in plan.auto:
        d = group.members[0][0]
        auto = core(plan.prepared, group.members, functools.partial(_auto, plan, group))
        plan.budget[d] -= int(auto.batch.sizes.sum())
        notes = []
        for row, (_, k) in enumerate(group.members):
            poly, s = plan.prepared[d].document.polylines[k], plan.prepared[d].settings[k]
            note, warning = _auto_note(poly, s, auto, row)
            if warning:
                reporter.warn(warning)
            notes.append(note)
        output = Output.measure(
            auto.batch, group.scheme.input_mask(auto.batch, auto.depths), auto.depths, notes
        )
        for row, (_, k) in enumerate(group.members):
            pieces[d][k] = (output, row)
    return pieces


def unrefined(p: Prepared) -> dict[int, tuple[Output, int]]:
    """The polylines set aside as too short, as they were (their input points)."""
    ks = [k for k, a in enumerate(p.aside) if a]
    if not ks:
        return {}
    batch = Batch.from_polylines(
        [p.document.polylines[k].points for k in ks], [p.closed[k] for k in ks]
    )
    output = Output(
        batch,
        np.ones(len(batch.points), dtype=bool),
        arc_length(batch),
        np.full(len(batch.points), np.nan),
        np.zeros(len(ks), dtype=bool),
        np.zeros(len(ks), dtype=np.intp),
        [""] * len(ks),
    )
    return {k: (output, row) for row, k in enumerate(ks)}


def _subdivide(plan: Plan, group: Group) -> Batch:
    settings = [plan.prepared[d].settings[k] for d, k in group.members]
    return subdivide(
        group.valid,
        group.scheme,
        int(group.depth),
        [s.start for s in settings],
        [s.end for s in settings],
    )


def _auto(plan: Plan, group: Group) -> Adaptive:
    """``depth: auto``: refine each polyline until the next step moves it <= tolerance."""
    from circlesub.schemes import refine_to_tolerance

    settings = [plan.prepared[d].settings[k] for d, k in group.members]
    return refine_to_tolerance(
        group.valid,
        group.scheme,
        np.array([s.tolerance for s in settings], dtype=np.float64),
        [s.start for s in settings],
        [s.end for s in settings],
        max_points=max(plan.budget[group.members[0][0]], 0),
    )


def _auto_note(poly: Polyline, s: Settings, auto: Adaptive, j: int) -> tuple[str, str | None]:
    """The SVG comment on the depth reached, and a warning if the tolerance was not met."""
    depth, moved = int(auto.depths[j]), float(auto.deviation[j])
    if auto.met[j]:
        return (
            f"circlesub: depth auto reached {depth}: the next step would move no point more "
            f"than {moved:.3g} (tolerance {s.tolerance:g})",
            None,
        )
    if auto.rounding[j]:
        note = (
            f"circlesub: depth auto stopped at {depth}: the next step would move points by "
            f"rounding only ({moved:.3g}), so no depth meets tolerance {s.tolerance:g}"
        )
    else:
        note = (
            f"circlesub: depth auto stopped at {depth} by max_points: tolerance "
            f"{s.tolerance:g} not met (the last step moved points up to {moved:.3g})"
        )
    return note, f"polyline {poly.id!r}: {note.removeprefix('circlesub: ')}"


def core(prepared: list[Prepared], members: list[tuple[int, int]], call: Callable[[], T]) -> T:
    """Run a core call on a group, its :class:`SchemeError` located in the input files."""
    try:
        return call()
    except SchemeError as e:
        raise located(e, prepared, members) from None


def located(e: SchemeError, prepared: list[Prepared], members: list[tuple[int, int]]) -> DataError:
    """The :class:`DataError` for core error ``e`` on a group: at the polyline to blame."""
    if e.polyline is None:
        return DataError(e.message, prepared[members[0][0]].document.source)
    d, k = members[e.polyline]
    document = prepared[d].document
    poly = document.polylines[k]
    message = e.about(f"polyline {poly.id!r}")
    if e.rule == SchemeError.TOO_SHORT and short.closed_by_repeat(
        poly, prepared[d].settings[k].closed
    ):
        message += short.CLOSED_BY_REPEAT
    return DataError(message, poly.where or document.source)


# ----------------------------------------------------------------------------- assemble


def assemble(p: Prepared, pieces: dict[int, tuple[Output, int]]) -> Result:
    """One document's refined polylines in document order, with their measurements.

    Where the document's polylines are consecutive rows of one group's output (the
    usual case: one scheme and depth), they are views of it; otherwise copies.
    """
    m = len(p.document.polylines)
    outputs = {id(pieces[k][0]) for k in range(m)}
    rows = np.array([pieces[k][1] for k in range(m)], dtype=np.intp)
    if len(outputs) == 1 and (m == 1 or bool((np.diff(rows) == 1).all())):
        out, lo, hi = pieces[0][0], int(rows[0]), int(rows[-1]) + 1
        a, b = int(out.batch.offsets[lo]), int(out.batch.offsets[hi])
        batch = out.batch.rows(lo, hi)
        is_input, s, kappa = out.is_input[a:b], out.s[a:b], out.kappa[a:b]
        crosses, depths, notes = out.crosses[lo:hi], out.depths[lo:hi], out.notes[lo:hi]
    else:
        spans = [pieces[k] for k in range(m)]
        index = [
            np.arange(o.batch.offsets[r], o.batch.offsets[r + 1], dtype=np.intp) for o, r in spans
        ]
        batch = Batch.from_polylines(
            [o.batch.points[i] for (o, _), i in zip(spans, index, strict=True)],
            [bool(o.batch.closed[r]) for o, r in spans],
        )
        is_input, s, kappa = (
            np.concatenate([getattr(o, name)[i] for (o, _), i in zip(spans, index, strict=True)])
            if m
            else np.zeros(0, dtype=bool if name == "is_input" else np.float64)
            for name in ("is_input", "s", "kappa")
        )
        crosses = np.array([o.crosses[r] for o, r in spans], dtype=bool)
        depths = np.array([o.depths[r] for o, r in spans], dtype=np.intp)
        notes = [o.notes[r] for o, r in spans]
    refined = Refined(
        batch=batch,
        is_input=is_input,
        ids=[poly.id for poly in p.document.polylines],
        styles=[poly.style for poly in p.document.polylines],
        canvas=p.document.canvas,
        notes=list(notes),
    )
    tolerance = [np.nan if st.tolerance is None else st.tolerance for st in p.settings]
    return Result(
        refined,
        s,
        kappa,
        depths=[int(x) for x in depths],
        removed=p.removed,
        tolerance=np.array(tolerance, dtype=np.float64),
        crosses=np.asarray(crosses, dtype=bool),
    )


def crossings(document: Document, crosses: np.ndarray, strict: bool) -> Iterator[str]:
    """Warnings for refined curves that cross themselves; an error with ``strict``."""
    for k in np.flatnonzero(crosses).tolist():
        poly = document.polylines[k]
        message = f"polyline {poly.id!r} crosses itself after refining"
        if strict:
            raise DataError(f"{message} (--strict)", poly.where or document.source)
        yield f"{poly.where or document.source}: {message}"


# ----------------------------------------------------------------------------- write


def render_output(
    document: Document, result: Result, fmt: str, job: Job, config: Config
) -> str | bytes | Pieces:
    """The refined document in ``fmt``; with ``--comb``/``--show-input``, a figure."""
    if job.comb or job.show_input:
        return render_figure(document, result, fmt, job, config.precision, config.path_style)
    if document.origin is not None and fmt == "svg":
        from circlesub import svgdoc

        return svgdoc.write(document.origin, result.refined, config.precision)
    return render(result.refined, fmt, config.precision, config.path_style, result.tolerance)


def render(
    refined: Refined,
    fmt: str,
    precision: int,
    path_style: str = "polyline",
    tolerance: np.ndarray | None = None,
) -> bytes | Pieces:
    """The refined polylines in ``fmt``: SVG in pieces (its path data never copied again)."""
    from circlesub import writers
    from circlesub.atomic import Pieces

    if fmt == "csv":
        return writers.points_csv(refined, precision)
    if fmt == "json":
        return writers.points_json(refined, precision)
    return Pieces(
        writers.svg_document_pieces(refined, precision, path_style=path_style, tolerance=tolerance)
    )


def render_figure(
    document: Document,
    result: Result,
    fmt: str,
    job: Job,
    precision: int,
    path_style: str = "polyline",
) -> bytes:
    """The SVG of :func:`render` with the comb and/or the input polygon (``--comb``)."""
    from circlesub import figures

    if fmt != "svg":
        raise ConfigError(f"--comb and --show-input draw SVG, not {fmt}", "--format")
    refined = result.refined
    return figures.refine_figure(
        refined,
        result.kappa,
        precision,
        path_style=path_style,
        tolerance=result.tolerance,
        control=figures.control_polygons(document, refined.closed) if job.show_input else None,
        comb_scale=job.comb_scale,
        comb_side=job.comb_side,
        draw_comb=job.comb,
    )


def render_curvature(result: Result, precision: int, document: Document | None = None) -> Pieces:
    """The curvature CSV, checked now and formatted chunk by chunk as it is written."""
    from circlesub import writers
    from circlesub.atomic import Pieces

    refined, s, kappa = result.refined, result.s, result.kappa
    if document is not None and document.origin is not None:  # in document coordinates
        from circlesub import svgdoc

        refined, s, kappa = svgdoc.in_document(document.origin, refined)
    return Pieces(writers.curvature_csv_chunks(refined, s, kappa, precision))


def report(document: Document, result: Result, reporter: Reporter) -> None:
    """The ``--verbose`` lines of one document."""
    if not reporter.verbose:
        return
    n_in = sum(len(p.points) for p in document.polylines)
    reporter.info(
        f"{document.source}: {len(document.polylines)} polylines, "
        f"{n_in:,} points in, {len(result.refined.points):,} out"
    )
    for poly, cut, note in zip(
        document.polylines, result.removed, result.refined.notes, strict=True
    ):
        if cut is not None:
            reporter.info(
                f"polyline {poly.id!r}: simplify removed {cut:,} of {len(poly.points):,} points"
            )
        if note:
            reporter.info(f"polyline {poly.id!r}: {note.removeprefix('circlesub: ')}")
