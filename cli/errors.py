"""Errors shown to the user as one line: ``circlesub: error: WHERE: what is wrong``."""

from __future__ import annotations


class CliError(Exception):
    """An error for the user; ``where`` is a file and place (``a.csv:12``,
    ``b.svg: path#stroke1``, ``c.json: polylines[2].points``, ``cfg.yaml: depth``)."""

    exit_code = 1

    def __init__(self, message: str, where: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.where = where

    def line(self) -> str:
        place = f"{self.where}: " if self.where else ""
        return f"circlesub: error: {place}{self.message}"


class DataError(CliError):
    """Bad input data: exit 1."""

    exit_code = 1


class ConfigError(CliError):
    """Bad usage or configuration: exit 2."""

    exit_code = 2
