"""Assertions about one run of a command (click's test runner)."""

from __future__ import annotations

from click.testing import Result


def one_error_line(result: Result) -> str:
    """The single stderr line of a failed run, after checking there is no traceback."""
    assert result.exit_code in (1, 2), (result.exit_code, result.stderr)
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("circlesub: error: ")
    return lines[0]
