"""The one voice on stderr (:class:`Reporter`: warnings, ``--verbose`` lines, progress
bars), and the failures of single inputs in a run of several (:class:`Failures`)."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterable
from typing import TypeVar

import click

from circlesub.errors import DataError, shown
from circlesub.jobs.job import Job

T = TypeVar("T")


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
