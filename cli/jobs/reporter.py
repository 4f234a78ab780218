"""The one voice on stderr (:class:`Reporter`: warnings, ``--verbose`` lines, progress
bars, the ``--report jsonl`` lines), and the failures of single inputs in a run of
several (:class:`Failures`).

``--report jsonl``: what ``-v`` says of each input, as one JSON object per input on
stderr, in the order of the inputs, once the outputs are written (or checked), after
everything the inputs said and before the run's closing line, if any (the ``--check``
summary, the count of failed inputs, the error that stopped it). Every other line on
stderr starts with ``circlesub:``, these with ``{``. Keys, always all of them
and in this order (:data:`REPORT_KEYS`): ``input`` (as given, ``-`` for stdin),
``status`` (``ok``: its outputs written; ``failed``; ``skipped``: not written because
another input failed, under ``--strict`` or one input; ``unchanged``/``changed``:
``--check`` and ``--diff``), ``error`` (the message, else null), ``polylines``,
``points_in``, ``points_out`` (refine: the refined points; smooth: the path's nodes,
the end points of its segments), ``segments`` (smooth), ``deviation`` (the largest
over the input's polylines of smooth's two-way distance, or of the move of the step
``depth: auto`` did not take; else null), ``outputs`` (the outputs of the input, written
or not: see ``status``). Numbers are integers or Python's shortest round-trip floats.
"""

from __future__ import annotations

import contextlib
import json
import math
import sys
from collections.abc import Callable, Iterable, Sequence
from typing import Any, TypeVar

import click

from circlesub.errors import CliError, DataError, shown
from circlesub.jobs.job import STDIO, Job

T = TypeVar("T")

#: The keys of a ``--report jsonl`` line, in their order.
REPORT_KEYS = (
    "input",
    "status",
    "error",
    "polylines",
    "points_in",
    "points_out",
    "segments",
    "deviation",
    "outputs",
)


class Reporter:
    """The one voice on stderr: warnings, ``--verbose`` lines and the progress bar."""

    def __init__(
        self, quiet: bool = False, verbose: bool = False, bars: bool = True, records: bool = False
    ) -> None:
        self.quiet = quiet
        self.verbose = verbose
        self.bars = bars
        #: ``--report``: what :meth:`record` was told, by input (its document's source).
        self.records: dict[str, dict[str, Any]] | None = {} if records else None

    @classmethod
    def of(cls, job: Job, bars: bool = True) -> Reporter:
        return cls(quiet=job.quiet, verbose=job.verbose, bars=bars, records=bool(job.report))

    def record(self, source: str, **fields: Any) -> None:
        """Note ``fields`` of the input read as ``source`` for ``--report`` (else nothing)."""
        if self.records is not None:
            self.records.setdefault(source, {}).update(fields)

    def warn(self, message: str) -> None:
        """``circlesub: warning: message``, unless ``--quiet``; one line, whatever the
        message holds (an id with a newline cannot forge a line)."""
        if not self.quiet:
            click.echo(shown(f"circlesub: warning: {message}"), err=True)

    def info(self, message: str) -> None:
        """``circlesub: message``, with ``--verbose`` only; one line, as warnings."""
        if self.verbose:
            click.echo(shown(f"circlesub: {message}"), err=True)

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


class Failures:
    """Errors of single inputs in a several-input run: named on stderr, the rest goes on.

    Not ``tolerant`` (one input, or ``--strict``): the first error stops the run.
    """

    def __init__(
        self, tolerant: bool, failed: list[str] | None = None, reporter: Reporter | None = None
    ) -> None:
        self.tolerant = tolerant
        self.failed: list[str] = [] if failed is None else failed
        self.reporter = reporter

    def attempt(self, call: Callable[[], T], source: str | None = None) -> T | None:
        """``call()``, or None after naming its :class:`DataError` on stderr (and, for
        ``--report``, as the error of the input ``source``)."""
        if not self.tolerant:
            return call()
        try:
            return call()
        except DataError as e:
            click.echo(e.line(), err=True)
            self.failed.append(e.where or "")
            if source is not None and self.reporter is not None:
                self.reporter.record(source, error=message_of(e))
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


def message_of(error: CliError) -> str:
    """An error's one line without the ``circlesub: error: `` in front."""
    return error.line().removeprefix("circlesub: ").removeprefix("error: ")


def source_of(path: str) -> str:
    """The name an input's document goes by (:func:`circlesub.jobs.inputs.read`)."""
    return "<stdin>" if path == STDIO else path


def blamed(error: CliError, inputs: Sequence[str]) -> str | None:
    """The input an error that stopped the run is about: the only one, else the one its
    place starts with (``a.csv:3``, ``a.svg: path#p``); None if none."""
    if len(inputs) == 1:
        return source_of(inputs[0])
    where = error.where or ""
    named = [
        source_of(i)
        for i in inputs
        if where == source_of(i) or where.startswith((source_of(i) + ":", source_of(i) + " "))
    ]
    return max(named, key=len) if named else None


def report_lines(
    job: Job,
    records: dict[str, dict[str, Any]],
    outputs: Sequence[Sequence[str]],
    states: dict[str, str] | None,
    stopped: CliError | None,
) -> list[str]:
    """The ``--report jsonl`` lines of a run, one per input, in their order.

    Parameters
    ----------
    records : dict
        What :meth:`Reporter.record` was told, by source.
    outputs : sequence of sequence of str
        Per input, its outputs.
    states : dict or None
        ``--check``: each output's verdict (:mod:`circlesub.io.check`); None: written.
    stopped : CliError or None
        The error that stopped the run before anything was written (the failure of one
        input, under ``--strict`` or alone); None: the outputs were committed.
    """
    guilty = blamed(stopped, job.inputs) if stopped is not None else None
    lines = []
    for given, paths in zip(job.inputs, outputs, strict=True):
        source = source_of(given)
        fields = dict(records.get(source, {}))
        if source == guilty and "error" not in fields and stopped is not None:
            fields["error"] = message_of(stopped)
        if "error" in fields:
            status = "failed"
        elif stopped is not None:
            status = "skipped"
        elif states is not None:
            changed = any(states.get(p) != "unchanged" for p in paths)
            status = "changed" if changed else "unchanged"
        else:
            status = "ok"
        fields.update(input=given, status=status, outputs=list(paths))
        line = {key: _finite(fields.get(key)) for key in REPORT_KEYS}
        lines.append(json.dumps(line, ensure_ascii=True, allow_nan=False))
    return lines


def _finite(value: Any) -> Any:
    """A report value as JSON can hold it: a float that is not finite is null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
