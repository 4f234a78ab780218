"""Errors shown to the user as one line: ``circlesub: error: WHERE: what is wrong``.

Names and values from the input (file names, ids, keys, config values) reach messages;
:func:`shown` escapes their control characters (a newline would forge a second
``circlesub: error:`` line) and :func:`quoted` also cuts a long value to
:data:`QUOTE_LIMIT` characters. :meth:`CliError.line` escapes the whole line once more,
so that no message, however built, spans two lines.
"""

from __future__ import annotations

import re

#: Most characters of a value quoted in a message.
QUOTE_LIMIT = 60

# C0 and C1 controls, DEL, lone surrogates (not encodable) and the Unicode line breaks.
# Compiled when first needed (re caches it): most runs show no message (start-up).
_UNSAFE = "[\x00-\x1f\x7f-\x9f\ud800-\udfff\u2028\u2029]"


def _escape(match: re.Match[str]) -> str:
    char = match.group()
    return {"\n": "\\n", "\r": "\\r", "\t": "\\t"}.get(char) or (
        f"\\x{ord(char):02x}" if ord(char) < 0x100 else f"\\u{ord(char):04x}"
    )


def shown(text: str) -> str:
    """``text`` with its control characters (and lone surrogates) escaped, as ``\\n``."""
    return re.sub(_UNSAFE, _escape, text)


def cut(text: str, limit: int = QUOTE_LIMIT) -> str:
    """``text``, or its first ``limit - 3`` characters and ``...`` when longer."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def quoted(value: object, limit: int = QUOTE_LIMIT) -> str:
    """A value for a message: ``repr`` of its text, cut to ``limit`` characters.

    ``repr`` escapes control characters; a value longer than ``limit`` shows its start
    and ``...`` inside the quotes.
    """
    return repr(cut(value if isinstance(value, str) else str(value), limit))


#: Most characters of a message's place (a path: no path of a file that can be opened is
#: longer, PATH_MAX) and of the message itself; past them the middle is left out, so that
#: an echo that escaped every other cut (a 100,000-character path) still ends one line.
PLACE_LIMIT = 4096
MESSAGE_LIMIT = 4096


def elided(text: str, limit: int) -> str:
    """``text``, or its start and end around `` ... `` when longer than ``limit``."""
    if len(text) <= limit:
        return text
    keep = (limit - 5) // 2
    return f"{text[:keep]} ... {text[-keep:]}"


# A value as a library quotes it (``repr``: single quotes, or double when it holds one).
_QUOTED = r"'(?:[^'\\]|\\.)*'|\"(?:[^\"\\]|\\.)*\""


def _cut_quoted(match: re.Match[str]) -> str:
    text = match.group()
    if len(text) <= QUOTE_LIMIT + 2:
        return text
    return f"{text[0]}{text[1 : QUOTE_LIMIT - 2]}...{text[-1]}"


def cut_echoes(message: str, limit: int = 8 * QUOTE_LIMIT) -> str:
    """A library's message (click's, PyYAML's) that echoes the user's text whole, cut as
    :func:`quoted` cuts a value: each quoted value and each long word to
    :data:`QUOTE_LIMIT` characters, the words joined by single spaces, then the whole
    to ``limit`` (a value of many short words)."""
    message = re.sub(_QUOTED, _cut_quoted, message)
    words = [cut(word, QUOTE_LIMIT + 2) for word in message.split()]  # a quoted one stays
    return cut(" ".join(words), limit)


class CliError(Exception):
    """An error for the user; ``where`` is a file and place (``a.csv:12``,
    ``b.svg: path#stroke1``, ``c.json: polylines[2].points``, ``cfg.yaml: depth``)."""

    exit_code = 1

    def __init__(self, message: str, where: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.where = where

    def line(self) -> str:
        place = f"{elided(self.where, PLACE_LIMIT)}: " if self.where else ""
        return shown(f"circlesub: error: {place}{elided(self.message, MESSAGE_LIMIT)}")


class DataError(CliError):
    """Bad input data: exit 1."""

    exit_code = 1


class ConfigError(CliError):
    """Bad usage or configuration: exit 2."""

    exit_code = 2


#: Exit code of a check that found differences: ``refine``/``smooth --check`` (an output
#: would change or is missing), ``circlesub diff`` (beyond ``--atol``), ``circlesub goldens``.
DIFFER = 3


class OutputsDiffer(CliError):
    """Outputs differ from the files they were checked against: exit :data:`DIFFER`.

    Not an error in the data or the usage, so its line is ``circlesub: message``.
    """

    exit_code = DIFFER

    def line(self) -> str:
        place = f"{self.where}: " if self.where else ""
        return shown(f"circlesub: {place}{self.message}")


#: Exit code of a run whose output pipe's reader left before reading all of it (``| head``):
#: ``128 + SIGPIPE``, what a shell shows for a program that SIGPIPE ended.
BROKEN_PIPE = 141


class BrokenPipe(CliError):
    """The reader of an output pipe (stdout, a FIFO) closed it before it read all of the
    output: no file was written; exit :data:`BROKEN_PIPE`."""

    exit_code = BROKEN_PIPE

    def __init__(self, where: str) -> None:
        super().__init__(
            "the reader closed the pipe before the end of the output; no file written", where
        )


class Terminated(SystemExit):
    """Raised by the handlers for SIGTERM and SIGHUP while a command runs
    (:mod:`circlesub.main`) and while :func:`circlesub.io.atomic.atomic_outputs` is active
    (also for the other signals it catches); exit code ``128 + signum``."""

    def __init__(self, signum: int) -> None:
        super().__init__(128 + signum)
        self.signum = signum
