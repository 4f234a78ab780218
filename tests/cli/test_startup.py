"""The two start-up rules, and what the entry point sets up for the program.

1. A command's module is imported only when that command runs: ``circlesub --help``
   lists the commands from :data:`circlesub.main.SUMMARIES`, and a command loads its
   own module, not the others'.
2. ``--help`` and ``--version`` import no numpy (nor the core, the jobs, PyYAML).

Each is checked in a fresh interpreter, reading the modules loaded when it exits.
These are not timing tests: the times are in ``tests/bench/commands.py``
(docs/performance.md).
"""

from __future__ import annotations

import gc
import os
import subprocess
import sys
from pathlib import Path

import click
import pytest

from circlesub import main

# Dumps sys.modules at exit, whatever way the command leaves (click exits through SystemExit).
RUN = """
import atexit, runpy, sys
out = sys.argv.pop(1)
atexit.register(lambda: open(out, "w").write("\\n".join(sorted(sys.modules))))
sys.argv[0] = "circlesub"
runpy.run_module("circlesub", run_name="__main__", alter_sys=True)
"""

TINY = "x,y\n0,0\n1,0.5\n2,0.2\n3,1\n"


def loaded(tmp_path: Path, *args: str) -> set[str]:
    """The modules loaded by ``circlesub ARGS`` run in ``tmp_path``."""
    out = tmp_path / "modules.txt"
    done = subprocess.run(
        [sys.executable, "-c", RUN, str(out), *args], capture_output=True, text=True, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    return set(out.read_text().split())


def commands(modules: set[str]) -> set[str]:
    return {m for m in modules if m.startswith("circlesub.commands.")} - {
        "circlesub.commands.options"  # what the commands share
    }


@pytest.mark.parametrize("args", [["--version"], ["--help"], ["refine", "--help"]])
def test_version_and_help_load_no_numpy(tmp_path: Path, args: list[str]) -> None:
    modules = loaded(tmp_path, *args)
    assert "click" in modules
    heavy = {"numpy", "circlesub.schemes", "circlesub.io.atomic", "circlesub.jobs.runner", "yaml"}
    assert not heavy & modules, heavy & modules
    assert commands(modules) == ({"circlesub.commands.refine"} if args[0] == "refine" else set())


def test_a_job_loads_its_own_command_only(tmp_path: Path) -> None:
    (tmp_path / "tiny.csv").write_text(TINY)
    modules = loaded(tmp_path, "refine", "tiny.csv", "-o", "tiny.svg")
    assert (tmp_path / "tiny.svg").read_bytes().startswith(b"<?xml")
    assert commands(modules) == {"circlesub.commands.refine"}


@pytest.mark.parametrize("width", [40, 80, 200])
def test_help_lists_the_commands_as_click_would(width: int) -> None:
    """``circlesub --help`` lists the commands from main.SUMMARIES, and that is what
    click writes from the commands themselves."""
    ctx = click.Context(main.cli, info_name="circlesub", terminal_width=width)
    for name in main.COMMANDS:
        command = main.cli.get_command(ctx, name)
        assert command is not None and command.help is not None
        assert main.SUMMARIES[name] == command.help.split("\n\n")[0].strip()
    ours, clicks = click.HelpFormatter(width=width), click.HelpFormatter(width=width)
    main.cli.format_commands(ctx, ours)
    click.Group.format_commands(main.cli, ctx, clicks)
    assert ours.getvalue() == clicks.getvalue() and "refine" in ours.getvalue()


# The program's BLAS thread count as numpy would read it, after a run.
BLAS = """
import atexit, os, runpy, sys
atexit.register(lambda: print(os.environ.get("OPENBLAS_NUM_THREADS"), file=sys.stderr))
sys.argv = ["circlesub", "--version"]
runpy.run_module("circlesub", run_name="__main__", alter_sys=True)
"""


@pytest.mark.parametrize(
    ("given", "expected"),
    [({}, "1"), ({"OPENBLAS_NUM_THREADS": "2"}, "2"), ({"OMP_NUM_THREADS": "2"}, "None")],
)
def test_the_program_runs_blas_on_one_thread_unless_told(
    given: dict[str, str], expected: str
) -> None:
    """OpenBLAS would start a thread per core as numpy loads; circlesub needs none."""
    env = {k: v for k, v in os.environ.items() if k not in main.BLAS_THREADS} | given
    done = subprocess.run([sys.executable, "-c", BLAS], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip() == expected


def test_a_library_import_leaves_blas_alone() -> None:
    env = {k: v for k, v in os.environ.items() if k not in main.BLAS_THREADS}
    code = "import os, circlesub.main; print(os.environ.get('OPENBLAS_NUM_THREADS'))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert done.stdout.strip() == "None", done.stderr


# Reports at exit, after circlesub's main() has returned, whether its objects were moved
# out of the collector's reach (gc.freeze), and how many are tracked outside it.
FROZEN = """
import atexit, gc, runpy, sys
atexit.register(lambda: print(gc.get_freeze_count(), len(gc.get_objects()), file=sys.stderr))
sys.argv = ["circlesub", *sys.argv[1:]]
runpy.run_module("circlesub", run_name="__main__", alter_sys=True)
"""


@pytest.mark.parametrize("args", [["--version"], ["refine", "tiny.csv", "-o", "t.svg"]])
def test_the_program_leaves_its_objects_to_the_exit(tmp_path: Path, args: list[str]) -> None:
    """The exit's collections skip what the run leaves (docs/performance.md): every
    object is frozen once main() returns, and the outputs are whole by then."""
    (tmp_path / "tiny.csv").write_text(TINY)
    done = subprocess.run(
        [sys.executable, "-c", FROZEN, *args], capture_output=True, text=True, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    frozen, tracked = map(int, done.stderr.split())
    assert frozen > 10_000 and tracked < 100
    if args[0] == "refine":
        assert (tmp_path / "t.svg").read_text().rstrip().endswith("</svg>")


def test_a_library_caller_keeps_its_collector(monkeypatch: pytest.MonkeyPatch) -> None:
    """main() called from a program that is not circlesub (a test, a script) freezes
    nothing: that caller lives on and collects its garbage."""
    monkeypatch.setattr(sys, "argv", ["circlesub", "--version"])
    before = gc.get_freeze_count()
    with pytest.raises(SystemExit):
        main.main()
    assert gc.get_freeze_count() == before
