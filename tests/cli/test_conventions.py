"""Command-line conventions a user expects of a serious tool (issue 26, point 7)."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from circlesub.main import cli


@pytest.mark.parametrize("command", [[], ["refine"], ["smooth"], ["plot"], ["diff"]])
def test_dash_h_is_help(command: list[str]) -> None:
    short = CliRunner().invoke(cli, [*command, "-h"])
    long = CliRunner().invoke(cli, [*command, "--help"])
    assert short.exit_code == 0 and short.output.startswith("Usage:")
    assert short.output == long.output
