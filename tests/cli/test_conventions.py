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


def test_counts_of_one_are_singular() -> None:
    result = CliRunner().invoke(
        cli, ["smooth", "-", "--input-format", "csv", "--tolerance", "1", "-v"],
        input="x,y\n0,0\n3,4\n",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "2 points -> 1 segment (1 straight" in result.stderr


def test_smooth_help_says_the_tolerance_is_required() -> None:
    out = CliRunner().invoke(cli, ["smooth", "--help"], terminal_width=200).output
    assert "Required (here or as the config's tolerance)" in out
