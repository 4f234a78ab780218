"""Shell completion and the conventions around it (issue 24.6): click's own bash completion
run in a subprocess as bash runs it, file names as click.Path, ``-h`` everywhere."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from circlesub.main import COMMANDS, cli
from circlesub.schemes import EndKind, scheme_class, scheme_names


def complete(words: str, shell: str = "bash") -> list[tuple[str, str]]:
    """What ``circlesub`` offers for the last of ``words`` (bash: ``type,value`` lines), as
    bash's completion function asks it (``COMP_WORDS``, ``COMP_CWORD``)."""
    parts = words.split(" ")
    env = {
        **os.environ,
        "_CIRCLESUB_COMPLETE": f"{shell}_complete",
        "COMP_WORDS": words,
        "COMP_CWORD": str(len(parts) - 1),
    }
    done = subprocess.run(
        [sys.executable, "-m", "circlesub"], env=env, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0 and done.stderr == "", done.stderr
    return [tuple(line.split(",", 1)) for line in done.stdout.splitlines()]  # type: ignore[misc]


def test_scheme_names_complete() -> None:
    assert complete("circlesub refine --scheme circ") == [
        ("plain", "circle-four-point"),
        ("plain", "circle-fit"),
    ]
    assert ("plain", "four-point") in complete("circlesub compare --scheme f")


def test_end_conditions_complete_from_the_scheme_on_the_line() -> None:
    every = [("plain", k.value + (":" if "-" in k.value and k.value[0] in "fd" else ""))
             for k in EndKind]  # fmt: skip
    assert complete("circlesub refine a.csv --start ") == every
    assert complete("circlesub refine a.csv --end not") == [("plain", "not-a-knot")]
    assert complete("circlesub refine a.csv --end fix") == [("plain", "fixed-direction:")]
    for name in scheme_names():  # only what the scheme takes
        offered = {v.rstrip(":") for _, v in complete(f"circlesub refine --scheme {name} --end ")}
        assert offered == {k.value for k in scheme_class(name).end_conditions}


def test_files_complete_as_files() -> None:
    # click's marker for "let the shell complete a file name here".
    assert complete("circlesub refine sk") == [("file", "sk")]
    assert complete("circlesub smooth a.svg -o ou") == [("file", "ou")]
    assert complete("circlesub refine a.csv --curvature c") == [("file", "c")]
    assert complete("circlesub diff a.svg b") == [("file", "b")]


def test_commands_units_and_pages_complete() -> None:
    assert complete("circlesub sm") == [("plain", "smooth")]
    assert complete("circlesub refine a.csv --units c") == [("plain", "cm")]
    assert complete("circlesub smooth a.csv --page a4") == [
        ("plain", "a4"),
        ("plain", "a4-landscape"),
    ]


README = Path(__file__).parents[2] / "README.md"


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_the_readme_set_up_lines_complete_in_bash(tmp_path: Path) -> None:
    # The README's bash lines as a user runs them, then its function as bash calls it.
    lines = [line.split("  #")[0] for line in README.read_text().splitlines()
             if "bash_source" in line or ".circlesub-complete.bash' >>" in line]  # fmt: skip
    assert len(lines) == 2, lines
    script = "\n".join([
        *lines,
        ". ~/.bashrc",
        "COMP_WORDS=(circlesub refine --scheme circ); COMP_CWORD=3",
        "_circlesub_completion circlesub",
        'printf "%s\\n" "${COMPREPLY[@]}"',
    ])  # fmt: skip
    path = os.pathsep.join([os.path.dirname(sys.executable), os.environ.get("PATH", "")])
    done = subprocess.run(["bash", "-c", script], env={**os.environ, "HOME": str(tmp_path),
                          "PATH": path}, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["circle-four-point", "circle-fit"]


@pytest.mark.parametrize("command", [[], *([c] for c in COMMANDS)])
def test_dash_h_is_help_for_every_command(command: list[str]) -> None:
    short = CliRunner().invoke(cli, [*command, "-h"])
    assert short.exit_code == 0 and short.output.startswith("Usage:")
    assert short.output == CliRunner().invoke(cli, [*command, "--help"]).output


def test_a_dash_and_a_missing_file_keep_their_messages() -> None:
    # click.Path only completes: '-' is stdin, and a missing input is circlesub's one line.
    result = CliRunner().invoke(cli, ["refine", "no-such.csv"])
    assert result.exit_code == 1
    assert result.stderr.startswith("circlesub: error: no-such.csv: ")
    piped = CliRunner().invoke(cli, ["refine", "-", "--format", "csv", "--depth", "0"],
                               input="x,y\n0,0\n1,1\n")  # fmt: skip
    assert piped.exit_code == 0 and piped.stdout.startswith("polyline,index,x,y\n")
