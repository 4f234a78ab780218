"""Command-line conventions a user expects of a serious tool (issue 26, point 7)."""

from __future__ import annotations

from contextlib import chdir
from pathlib import Path

import pytest
from click.testing import CliRunner, Result

from circlesub.main import cli
from tests.helpers.runs import one_error_line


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


def run_in(folder: Path, args: list[str]) -> Result:
    """``circlesub ARGS`` on a circle's CSV ``c.csv`` in ``folder``, from ``folder``."""
    (folder / "c.csv").write_text(CIRCLE)
    with chdir(folder):
        return CliRunner().invoke(cli, args)


CIRCLE = "x,y\n1,0\n0,1\n-1,0\n0,-1\n"
JOBS = [["refine", "--depth", "2"], ["smooth", "--tolerance", "0.1"]]


@pytest.mark.parametrize("command", JOBS)
def test_an_unknown_output_extension_is_refused(tmp_path: Path, command: list[str]) -> None:
    result = run_in(tmp_path, [command[0], "c.csv", *command[1:], "-o", "out.txt"])
    assert one_error_line(result) == (
        "circlesub: error: --output: out.txt: unknown extension .txt: use .svg, .csv, "
        ".json, .dxf or .geojson, or say the format with --format"
    )
    assert result.exit_code == 2 and not (tmp_path / "out.txt").exists()
    said = run_in(tmp_path, [command[0], "c.csv", *command[1:], "-o", "out.txt", "--format",
                             "csv"])  # fmt: skip
    assert said.exit_code == 0, said.output
    assert (tmp_path / "out.txt").read_text().startswith("polyline,")


@pytest.mark.parametrize(
    ("typed", "suggested"),
    [("--job", "--jobs"), ("--tolerence", "--tolerance"), ("--verbos", "--verbose")],
)
def test_a_close_misspelling_gets_a_suggestion(typed: str, suggested: str) -> None:
    line = one_error_line(CliRunner().invoke(cli, ["refine", "x.csv", typed, "1"]))
    assert f"{typed}: no such option; did you mean {suggested}?" in line


@pytest.mark.parametrize("typed", ["--bogus", "--x", "--frobnicate"])
def test_a_far_name_gets_no_suggestion(typed: str) -> None:
    # click's own cutoff (0.6, dashes counted) offered --jobs or --verbose for --bogus.
    line = one_error_line(CliRunner().invoke(cli, ["refine", "x.csv", typed]))
    assert line == f"circlesub: error: {typed}: no such option (see 'circlesub refine --help')"


YAML_WORDS = ("null", "mapping", "sequence")
BAD_FLAGS = [
    ["refine", "c.csv", "--tolerance", "0"],
    ["refine", "c.csv", "--tolerance", "nan"],
    ["refine", "c.csv", "--simplify", "-1"],
    ["refine", "c.csv", "--corner-angle", "0"],
    ["refine", "c.csv", "--start", "fixed-direction:x"],
    ["refine", "c.csv", "--end", "dummy-point"],
    ["refine", "c.csv", "--option", "placement=bogus"],
    ["refine", "c.csv", "--depth", "-1"],
    ["smooth", "c.csv", "--tolerance", "-2"],
    ["smooth", "c.csv", "--tolerance", "inf"],
    ["plot", "c.csv", "--tolerance", "0"],
]


@pytest.mark.parametrize("args", BAD_FLAGS, ids=" ".join)
def test_errors_about_flags_use_no_yaml_words(tmp_path: Path, args: list[str]) -> None:
    line = one_error_line(run_in(tmp_path, args))
    assert not [word for word in YAML_WORDS if word in line], line


def test_config_errors_keep_yaml_words(tmp_path: Path) -> None:
    (tmp_path / "cfg.yaml").write_text("tolerance: 0\n")
    line = one_error_line(run_in(tmp_path, ["smooth", "c.csv", "-c", "cfg.yaml"]))
    assert line == "circlesub: error: cfg.yaml:1: tolerance: must be a number > 0 or null, not 0"


def test_smooth_warns_once_of_refine_only_config_keys(tmp_path: Path) -> None:
    (tmp_path / "cfg.yaml").write_text(
        "scheme: four-point\ndepth: 3\ntolerance: 0.1\n"
        "end_conditions: {start: natural, end: natural}\n"
        "polylines:\n  a: {depth: 2}\n  b: {depth: 5, tolerance: 0.2}\n"
    )
    result = run_in(tmp_path, ["smooth", "c.csv", "-c", "cfg.yaml", "-o", "o.svg"])
    assert result.exit_code == 0, result.output
    assert result.stderr == (
        "circlesub: warning: cfg.yaml: smooth does not read scheme, depth, end_conditions "
        "(refine's keys): ignored\n"
    )
    (tmp_path / "own.yaml").write_text("tolerance: 0.1\noutput: {precision: 3}\n")
    clean = run_in(tmp_path, ["smooth", "c.csv", "-c", "own.yaml", "-o", "p.svg"])
    assert clean.exit_code == 0 and clean.stderr == ""


def test_a_scheme_option_as_a_flag_points_at_option() -> None:
    # Not a close name of refine's own options (click offered --option or --precision).
    line = one_error_line(CliRunner().invoke(cli, ["refine", "x.csv", "--tension", "0.1"]))
    assert line == (
        "circlesub: error: --tension: no such option; a scheme's options go in "
        "--option tension=VALUE (see 'circlesub refine --help')"
    )
