"""``--check`` and ``--diff``: compare what a run would write with the files already there.

The outputs of ``refine`` and ``smooth`` go through one all-or-nothing writer
(:func:`circlesub.io.atomic.atomic_outputs`). Given a :class:`Check`, that writer writes
nothing: on leaving its block it hands every output to :meth:`Check.compare`, which

- compares each output's bytes with the file at its path, as they are made (an output
  in :class:`~circlesub.io.atomic.Pieces` is never held whole; the comparison stops at the
  first byte that differs);
- names each output that would change on stderr, one line each, in the order the outputs
  were added: ``would change: out.svg (from line 3)``, ``missing: out.svg``;
- with ``diff``, prints a unified diff of each of them on stdout (``--- a/out.svg``,
  ``+++ b/out.svg``; ``--- /dev/null`` for a missing one). It is a diff of lines, as
  ``diff -u`` and ``git diff`` make it: an SVG path's data is one line, and a change
  anywhere in it shows as that whole line (``circlesub diff`` compares the geometry).

:meth:`Check.finish` (through :meth:`~circlesub.io.atomic.AtomicOutputs.finish_check`) then
gives the verdict: a summary line, and :class:`~circlesub.errors.OutputsDiffer`
(exit :data:`~circlesub.errors.DIFFER`) when anything would change. Callers raise their
own errors first (an input that failed: exit 1), so those take precedence.

Only files can be checked: an output to stdout, another descriptor, a device or a FIFO
is refused before any input is read (:func:`circlesub.io.atomic.refuse_streams`).
"""

from __future__ import annotations

import difflib
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, BinaryIO, cast

import click

from circlesub.errors import CliError, ConfigError, OutputsDiffer, shown

if TYPE_CHECKING:
    from circlesub.io.atomic import Content

UNCHANGED, CHANGED, MISSING = "unchanged", "changed", "missing"
#: Bytes of the existing file read at a time, to compare with what the run would write.
READ_BYTES = 1 << 16


@dataclass(frozen=True)
class Verdict:
    """What ``--check`` found for one output.

    Attributes
    ----------
    shown : str
        The path as given.
    state : str
        :data:`UNCHANGED`, :data:`CHANGED` or :data:`MISSING`.
    line : int or None
        For a changed output, the line (from 1) where it first differs.
    """

    shown: str
    state: str
    line: int | None = None

    def message(self) -> str:
        """``would change: out.svg (from line 3)`` or ``missing: out.svg``."""
        if self.state == MISSING:
            return f"missing: {shown(self.shown)}"
        where = f" (from line {self.line})" if self.line is not None else ""
        return f"would change: {shown(self.shown)}{where}"


def first_difference(a: bytes, b: bytes) -> int:
    """The index of the first byte where ``a`` and ``b`` differ (one ends: its length)."""
    same = min(len(a), len(b))
    return next((k for k in range(same) if a[k] != b[k]), same)


class _Differs(Exception):
    """Raised inside a content's write once it has been found to differ."""


class _Comparing:
    """A write-only binary file that compares what is written with an open file."""

    def __init__(self, existing: BinaryIO) -> None:
        self.existing = existing
        self.lines = 0  # newlines in the part found equal
        self.line: int | None = None  # where the first difference is, once found

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data).cast("B")
        done = 0
        while done < len(view):
            chunk = bytes(view[done : done + READ_BYTES])
            old = self.existing.read(len(chunk))
            if old != chunk:
                self._found(old, chunk)
            self.lines += chunk.count(b"\n")
            done += len(chunk)
        return len(view)

    def _found(self, old: bytes, new: bytes) -> None:
        same = first_difference(old, new)
        self.line = self.lines + new.count(b"\n", 0, same) + 1
        raise _Differs

    def finish(self) -> None:
        """After the last write: a longer existing file differs where the new one ends."""
        if self.existing.read(1):
            self.line = self.lines + 1
            raise _Differs

    def flush(self) -> None:
        pass

    def writable(self) -> bool:
        return True


def compare(path: str, shown_path: str, content: Content) -> Verdict:
    """Compare the file at ``path`` with ``content``, made as for writing.

    Raises
    ------
    CliError
        The existing file cannot be read (a permission: exit 2, as for writing).
    """
    from circlesub.io.atomic import write_content

    try:
        existing = open(path, "rb")  # noqa: SIM115 - closed below, also on _Differs
    except FileNotFoundError:
        return Verdict(shown_path, MISSING)
    except OSError as error:
        raise _read_error(error, shown_path) from error
    with existing:
        comparing = _Comparing(existing)
        try:
            write_content(cast(BinaryIO, comparing), content)
            comparing.finish()
        except _Differs:
            return Verdict(shown_path, CHANGED, comparing.line)
        except OSError as error:
            raise _read_error(error, shown_path) from error
    return Verdict(shown_path, UNCHANGED)


def compare_bytes(path: str, shown_path: str, data: bytes) -> tuple[Verdict, bytes | None]:
    """:func:`compare` for content made already; also the existing file's bytes."""
    try:
        with open(path, "rb") as existing:
            old = existing.read()
    except FileNotFoundError:
        return Verdict(shown_path, MISSING), None
    except OSError as error:
        raise _read_error(error, shown_path) from error
    if old == data:
        return Verdict(shown_path, UNCHANGED), old
    same = first_difference(old, data)
    return Verdict(shown_path, CHANGED, data.count(b"\n", 0, same) + 1), old


def _read_error(error: OSError, shown_path: str) -> CliError:
    where = shown(shown_path)
    if isinstance(error, PermissionError):
        return ConfigError("cannot read output to check it: permission denied", where)
    return CliError(f"cannot read output to check it: {error.strerror or error}", where)


def unified_diff(shown_path: str, old: bytes | None, new: bytes) -> str:
    """The unified diff (3 lines of context) from ``old`` (None: no file) to ``new``.

    Lines are compared as they are; a last line without a newline is marked as
    ``diff -u`` marks it. Bytes that are not UTF-8 give ``Binary files ... differ``.
    """
    name = shown(shown_path)
    before = "/dev/null" if old is None else f"a/{name}"
    try:
        old_lines = [] if old is None else old.decode("utf-8").splitlines(keepends=True)
        new_lines = new.decode("utf-8").splitlines(keepends=True)
    except UnicodeDecodeError:
        return f"Binary files {before} and b/{name} differ\n"
    lines = difflib.unified_diff(old_lines, new_lines, before, f"b/{name}")
    return "".join(
        line if line.endswith("\n") else line + "\n\\ No newline at end of file\n"
        for line in lines
    )


class Check:
    """The comparison of a run's outputs with the files there (see the module docstring).

    Parameters
    ----------
    diff : bool
        Also print a unified diff of each output that would change, on stdout.
    quiet : bool
        No summary line when every output is unchanged.
    """

    def __init__(self, diff: bool = False, quiet: bool = False) -> None:
        self.diff = diff
        self.quiet = quiet
        self.verdicts: list[Verdict] = []

    def compare(self, outputs: Sequence[tuple[str, str, Content]]) -> None:
        """Compare each ``(path, path as given, content)``, and name what would change."""
        from circlesub.io.atomic import rendered

        for path, given, content in outputs:
            if self.diff:
                new = rendered(content)
                verdict, old = compare_bytes(path, given, new)
            else:
                verdict = compare(path, given, content)
            self.verdicts.append(verdict)
            if verdict.state == UNCHANGED:
                continue
            _echo(verdict.message(), sys.stderr)
            if self.diff:
                _echo(unified_diff(given, old, new), sys.stdout, newline=False)

    def finish(self) -> None:
        """The summary line on stderr; :class:`OutputsDiffer` if any output would change."""
        changed = [v for v in self.verdicts if v.state != UNCHANGED]
        total = len(self.verdicts)
        if changed:
            missing = sum(v.state == MISSING for v in changed)
            also = f" ({missing} missing)" if missing else ""
            raise OutputsDiffer(
                f"{len(changed):,} of {_outputs(total)} would change{also}; nothing was "
                "written (--check)"
            )
        if not self.quiet:
            _echo(f"circlesub: {_outputs(total)} unchanged (--check)", sys.stderr)


def _outputs(n: int) -> str:
    return f"{n:,} output{'s' if n != 1 else ''}"


def _echo(text: str, stream: object, newline: bool = True) -> None:
    click.echo(text, file=stream, nl=newline)  # type: ignore[arg-type]
