"""The one path of a job (refine, smooth), top to bottom.

::

    run(job, config, share)
      plan_outputs   where each input's outputs go (checked before anything is read)
      share          the inputs' work, in this process or shared among ``--jobs`` ones;
                     an input that fails is named and left out (unless one input or
                     ``--strict``); refine's (:func:`refine_share`):
        read         each input into a Document (a size limit before parsing)
        prepare      per polyline: its settings, open or closed, simplify
        plan         the polylines of ALL inputs that share a scheme and a depth form one
                     group: one validated ragged batch, one core call; the size guard
        execute      the core calls
        assemble     each document's polylines back in order, with curvature
        render       each document's outputs
                     smooth's (:func:`circlesub.jobs.smoothing.share`): per input, read,
                     the size guard, fit, render
      write          every output, all or nothing (circlesub.io.atomic)

Everything said on stderr (warnings, ``--verbose`` lines, the progress bar, the
``--report jsonl`` lines, made by :func:`circlesub.jobs.reporter.report_lines` at the
end) goes through one :class:`Reporter`. Core errors carry the index of the polyline to blame;
:func:`located` turns them into a message at that polyline's place in its file.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from typing import TYPE_CHECKING

from circlesub.config import Config
from circlesub.errors import CliError, DataError
from circlesub.jobs import memory
from circlesub.model import Document

if TYPE_CHECKING:
    from circlesub.io.atomic import Content
    from circlesub.io.check import Check

from circlesub.jobs.inputs import preserving, read, samples_curves
from circlesub.jobs.job import STDIO, Job, Result
from circlesub.jobs.outputs import (
    check_format,
    check_outputs,
    in_folders,
    make_folders,
    output_format,
    plan_outputs,
)
from circlesub.jobs.refining import refine_document, refine_documents
from circlesub.jobs.rendering import render_curvature, render_output
from circlesub.jobs.rendering import report as report_document
from circlesub.jobs.reporter import Failures, Held, Reporter, source_of

#: Where each input's outputs go (:func:`plan_outputs`), input by input.
Targets = list[tuple[str, str | None]]

#: A job's work on a share of its inputs (indices into ``job.inputs``), with
#: ``(share, job, config, targets, tolerant, reporter, add)``: each output given to
#: ``add``; returns the names of the inputs that failed (only when ``tolerant``).
Share = Callable[
    [range, Job, Config, Targets, bool, Reporter, Callable[[str, "Content"], None]], list[str]
]


def run(job: Job, config: Config, share: Share | None = None) -> None:
    """Run a job end to end: ``share`` its work (default :func:`refine_share`).

    One input: its outputs appear only if every step succeeded. Several inputs: each
    input that fails is named on stderr, every other one is written, and the run then
    fails; with ``--strict`` (``strict: true``) one failure writes nothing. With
    ``--jobs`` N, the inputs are shared among N processes (:mod:`circlesub.jobs.workers`);
    the outputs are the same bytes, written by this one.
    """
    from circlesub.io.atomic import atomic_outputs

    if share is None:
        share = refine_share  # looked up now: a test may replace it
    targets = plan_outputs(job)
    check_outputs(targets, job.inputs, config.source)  # never over an input or the config
    check_format(job)
    reporter = Reporter.of(job)
    tolerant = len(job.inputs) > 1 and not config.strict
    parts = [range(len(job.inputs))]
    if job.jobs != 1 and len(job.inputs) > 1 and STDIO not in job.inputs:
        from circlesub.jobs import workers

        parts = workers.shares([_size(path) for path in job.inputs], workers.workers(job.jobs))
    outputs: list[tuple[str, Content]] = []
    check = checker(job)
    try:
        if len(parts) == 1:
            failed = share(
                parts[0], job, config, targets, tolerant, reporter, lambda *o: outputs.append(o)
            )
        else:  # workers was imported above, to share the inputs out
            failed = []
            work = functools.partial(share_apart, share, job, config, targets, tolerant)
            with memory.shared_by(len(parts)):
                answers = workers.run_shared(work, parts, job.inputs)
            for share_outputs, share_failed, records in answers:
                outputs += share_outputs
                failed += share_failed
                for source, fields in records.items():
                    reporter.record(source, **fields)
        # Every output is made (to be written lazily), every module it needs imported: the
        # block only registers and commits them.
        made = in_folders(job, targets)  # names made inside -o DIR/: no link followed there
        if outputs and not (job.check or job.diff):
            make_folders(job)  # -o DIR/ not there yet: made only now that there is output
        with atomic_outputs(check) as out:
            for path, content in outputs:
                out.add(path, content, in_folder=path in made)
    except CliError as e:
        report(job, targets, reporter, outputs, check, e)
        raise
    report(job, targets, reporter, outputs, check, None)
    checked = job.check or job.diff
    Failures(tolerant, failed).raise_if_any(len(job.inputs), "checked" if checked else "written")
    out.finish_check()


def report(
    job: Job,
    targets: Targets,
    reporter: Reporter,
    outputs: list[tuple[str, Content]],
    check: Check | None,
    stopped: CliError | None,
) -> None:
    """``--report jsonl``: one line per input on stderr (:func:`report_lines`)."""
    if reporter.records is None:
        return
    import click

    from circlesub.jobs.reporter import report_lines

    states = None
    if check is not None and stopped is None:  # verdicts in the order the outputs came
        states = {path: v.state for (path, _), v in zip(outputs, check.verdicts, strict=False)}
    paths = [[p for p in target if p is not None] for target in targets]
    for line in report_lines(job, reporter.records, paths, states, stopped):
        click.echo(line, err=True)


def checker(job: Job) -> Check | None:
    """The comparison ``--check``/``--diff`` asks for (:mod:`circlesub.io.check`), to give
    :func:`circlesub.io.atomic.atomic_outputs`; None when the outputs are to be written."""
    if not (job.check or job.diff):
        return None
    from circlesub.io.check import Check

    return Check(diff=job.diff, quiet=job.quiet)


def refine_share(
    share: range,
    job: Job,
    config: Config,
    targets: Targets,
    tolerant: bool,
    reporter: Reporter,
    add: Callable[[str, Content], None],
) -> list[str]:
    """Refine's :data:`Share`: read, refine (the polylines of all the share's inputs
    batched) and render the inputs of ``share``."""
    failures = Failures(tolerant, reporter=reporter)
    inputs = [(job.inputs[k], targets[k]) for k in share]
    with reporter.progress(inputs, "reading") as items:
        read_in = [
            failures.attempt(
                functools.partial(
                    read,
                    source,
                    job,
                    config,
                    reporter,
                    preserving(job, config, path),
                    flatten_curves=samples_curves(job, path),
                ),
                source_of(source),
            )
            for source, (path, _) in items
        ]
    kept = [(d, t) for d, (_, t) in zip(read_in, inputs, strict=True) if d is not None]
    results = refine_all([d for d, _ in kept], job, config, reporter, failures)
    pairs = [(d, r, t) for (d, t), r in zip(kept, results, strict=True) if r is not None]
    with reporter.progress(pairs, "writing") as written:
        for document, result, target in written:
            failures.attempt(
                functools.partial(write, add, document, result, target, job, config),
                document.source,
            )
            report_document(document, result, reporter)
    return failures.failed


def share_apart(
    work: Share, job: Job, config: Config, targets: Targets, tolerant: bool, share: range
) -> tuple[list[tuple[str, Content]], list[str], dict[str, dict]]:
    """``work`` on ``share`` in a worker: the outputs rendered to bytes and returned, with
    the failed inputs and what the reporter recorded for ``--report``."""
    from circlesub.io.atomic import rendered

    outputs: list[tuple[str, Content]] = []
    reporter = Reporter.of(job, bars=False)
    failed = work(
        share,
        job,
        config,
        targets,
        tolerant,
        reporter,
        lambda path, content: outputs.append((path, rendered(content))),
    )
    return outputs, failed, reporter.records or {}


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
    :meth:`~circlesub.io.atomic.AtomicOutputs.add`); a writer's error names the input."""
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
        cubic=config.path_style in ("cubic", "arcs"),
        figure=job.comb or job.show_input,
    )
    held = Held(quiet=reporter.quiet, verbose=reporter.verbose)
    try:
        results: list[Result | None] = list(refine_documents(documents, config, held, per_point))
    except DataError:
        if not failures.tolerant:
            raise
        return [
            failures.attempt(functools.partial(refine_document, d, config, reporter), d.source)
            for d in documents
        ]
    held.replay(reporter)
    return results
