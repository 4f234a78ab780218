"""Start-up hygiene: each command imports what its job needs, and nothing else.

Every check runs circlesub in a fresh interpreter (``python -m circlesub``, as a user
would) and reads the modules loaded when it exits. The interpreter runs without
``site`` (``-S``), circlesub laid out as a regular install has it (links to ``cli/`` and
``schemes/``) and the venv's site-packages on its path: the editable install's
import hook, which ``site`` would load first, imports pathlib, urllib.parse and
ipaddress itself, and would hide whether circlesub does. These are not timing tests:
the times are in ``tests/bench/commands.py`` (docs/performance.md).
"""

from __future__ import annotations

import gc
import importlib
import os
import subprocess
import sys
import sysconfig
from pathlib import Path, PurePath

import click
import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

import circlesub.schemes
from circlesub import main
from circlesub.jobs import outputs
from circlesub.schemes import registry

ROOT = Path(__file__).resolve().parents[2]

# Dumps sys.modules at exit, whatever way the command leaves (click exits through SystemExit).
RUN = """
import atexit, os, runpy, sys
sys.path[:0] = sys.argv[1].split(os.pathsep)  # the package's folder, then site-packages
out = sys.argv.pop(2)
del sys.argv[1]
atexit.register(lambda: open(out, "w").write("\\n".join(sorted(sys.modules))))
sys.argv[0] = "circlesub"
runpy.run_module("circlesub", run_name="__main__", alter_sys=True)
"""

TINY = "x,y\n0,0\n1,0.5\n2,0.2\n3,1\n"

#: The core's modules that a plain circle-four-point job has no use for.
OTHER_SCHEMES = {
    "circlesub.schemes.linear",
    "circlesub.schemes.circlefit",
    "circlesub.schemes.conicfit",
}
NOT_FOR_A_FIXED_DEPTH = {"circlesub.schemes.adaptive", "circlesub.schemes.fit"}


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The folders for ``sys.path``: circlesub as installed (cli/ as circlesub, schemes/ as
    circlesub.schemes, links to the sources), then this venv's site-packages."""
    top = tmp_path_factory.mktemp("installed")
    package = top / "circlesub"
    package.mkdir()
    for item in (ROOT / "cli").iterdir():
        if item.name != "__pycache__":
            (package / item.name).symlink_to(item)
    (package / "schemes").symlink_to(ROOT / "schemes")
    site = dict.fromkeys([sysconfig.get_path("purelib"), sysconfig.get_path("platlib")])
    return os.pathsep.join([str(top), *site])


def loaded(installed: str, tmp_path: Path, *args: str, stdin: str | None = None) -> set[str]:
    """The modules loaded by ``circlesub ARGS`` run in ``tmp_path`` (without ``site``)."""
    (tmp_path / "tiny.csv").write_text(TINY)
    out = tmp_path / "modules.txt"
    done = subprocess.run(
        [sys.executable, "-S", "-c", RUN, installed, str(out), *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        input=stdin,
    )
    assert done.returncode == 0, done.stderr
    return set(out.read_text().split())


@pytest.mark.parametrize("args", [["--version"], ["--help"], ["refine", "--help"]])
def test_version_and_help_load_no_numpy(installed: str, tmp_path: Path, args: list[str]) -> None:
    modules = loaded(installed, tmp_path, *args)
    assert "click" in modules
    heavy = {"numpy", "circlesub.schemes", "circlesub.io.atomic", "circlesub.jobs.runner", "yaml"}
    assert not heavy & modules, heavy & modules
    assert not {"tempfile", "traceback", "pathlib"} & modules
    commands = {m for m in modules if m.startswith("circlesub.commands.")}
    commands.discard("circlesub.commands.options")  # the options the commands share
    assert commands == ({"circlesub.commands.refine"} if args[0] == "refine" else set())
    if args[0] != "refine":
        # what only a command's run needs (the error lines, signal handling), and shutil
        # (with bz2, lzma, zlib), which click's help formatter imports for the width
        unused = {"circlesub.errors", "shutil", "bz2", "lzma"}
        assert not unused & modules, unused & modules


@pytest.mark.parametrize("columns", ["40", "100", "300", "0", "x", None])
def test_the_help_is_as_wide_as_clicks(
    monkeypatch: pytest.MonkeyPatch, columns: str | None
) -> None:
    """The group's help width, found without shutil, is the one click would use."""
    if columns is None:
        monkeypatch.delenv("COLUMNS", raising=False)
    else:
        monkeypatch.setenv("COLUMNS", columns)
    ours = main.Context(main.cli, info_name="circlesub").make_formatter()
    clicks = click.Context(main.cli, info_name="circlesub").make_formatter()
    assert ours.width == clicks.width
    assert main.cli.context_class is main.Context


def test_the_help_text_in_a_terminal_of_given_width(tmp_path: Path) -> None:
    """``circlesub --help`` at COLUMNS=60 is click's text for that width."""
    env = dict(os.environ, COLUMNS="60")
    done = subprocess.run(
        [sys.executable, "-m", "circlesub", "--help"], capture_output=True, text=True, env=env
    )
    texts = {}
    for width in (58, 78):  # click: min(60, 80) - 2, and the width without a terminal
        formatter = click.HelpFormatter(width=width)
        main.cli.format_help(click.Context(main.cli, info_name="circlesub"), formatter)
        texts[width] = formatter.getvalue()
    assert done.stdout == texts[58] != texts[78]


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


def test_a_tiny_job_loads_its_scheme_only(installed: str, tmp_path: Path) -> None:
    modules = loaded(installed, tmp_path, "refine", "tiny.csv", "-o", "tiny.svg")
    assert (tmp_path / "tiny.svg").read_bytes().startswith(b"<?xml")
    assert {"numpy", "circlesub.schemes.circle4", "circlesub.io.svg"} <= modules
    assert not (OTHER_SCHEMES | NOT_FOR_A_FIXED_DEPTH) & modules
    # no config file: no yaml; no --corner-angle, no GeoJSON, no simplify: no shapely
    unused = {
        "yaml",
        "shapely",
        "circlesub.schemes.corners",
        "circlesub.io.svgdoc",
        "circlesub.figures",
    }
    assert not unused & modules, unused & modules
    # what other writers, quoted CSV and the error path would need
    assert not {"tempfile", "json", "csv", "traceback", "circlesub.schemes.bezier"} & modules
    # paths as strings (pathlib loads urllib.parse and ipaddress); no help, so no shutil
    assert not {"pathlib", "urllib.parse", "ipaddress", "shutil"} & modules


def test_another_scheme_loads_that_scheme(installed: str, tmp_path: Path) -> None:
    modules = loaded(
        installed, tmp_path, "refine", "tiny.csv", "--scheme", "chaikin", "-o", "t.csv"
    )
    assert "circlesub.schemes.linear" in modules and "circlesub.io.svg" not in modules
    # (circle4 too: the defaults, circle-four-point, are resolved before the flags)
    assert not {"circlesub.schemes.circlefit", "circlesub.schemes.conicfit"} & modules


def test_depth_auto_loads_adaptive(installed: str, tmp_path: Path) -> None:
    modules = loaded(
        installed,
        tmp_path,
        "refine",
        "tiny.csv",
        "--depth",
        "auto",
        "--tolerance",
        "0.1",
        "-o",
        "t.svg",
    )
    assert "circlesub.schemes.adaptive" in modules and "circlesub.schemes.fit" not in modules


def test_smooth_loads_the_stroke_fit(installed: str, tmp_path: Path) -> None:
    modules = loaded(
        installed, tmp_path, "smooth", "tiny.csv", "--tolerance", "0.5", "-o", "t.svg"
    )
    assert "circlesub.schemes.fit" in modules
    assert "circlesub.schemes.adaptive" not in modules


def test_a_config_loads_yaml_and_corners_when_asked(installed: str, tmp_path: Path) -> None:
    (tmp_path / "c.yaml").write_text("corner_angle: 45\n")
    modules = loaded(installed, tmp_path, "refine", "tiny.csv", "-c", "c.yaml", "-o", "t.json")
    assert {"yaml", "circlesub.schemes.corners", "json"} <= modules


def test_every_built_in_scheme_is_where_the_registry_says() -> None:
    """The registry's table of modules (imported on demand) matches the classes."""
    for name, module in registry.BUILT_IN.items():
        importlib.import_module(module)
        cls = registry.scheme_class(name)
        assert (cls.name, cls.__module__) == (name, module)
    built_in = [n for n in registry._REGISTRY if n in registry.BUILT_IN]
    assert sorted(built_in) == sorted(registry.BUILT_IN)
    assert circlesub.schemes.scheme_names()[: len(registry.BUILT_IN)] == list(registry.BUILT_IN)


def test_the_lazy_public_names_are_the_modules_own() -> None:
    for name in circlesub.schemes.__all__:
        assert name in dir(circlesub.schemes)
        assert getattr(circlesub.schemes, name) is not None
    for name, module in circlesub.schemes._LAZY.items():
        assert name in circlesub.schemes.__all__
        own = importlib.import_module(f"circlesub.schemes.{module}")
        assert getattr(circlesub.schemes, name) is getattr(own, name)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        circlesub.schemes.nothing  # noqa: B018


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


@given(st.text(alphabet="a./-", max_size=12))
@example("dir/x.csv/")
@example("x.d/.")
@example("a/..")
@example("a.")
def test_a_paths_suffix_is_pathlibs(path: str) -> None:
    """The tiny job reads an output's suffix without pathlib, as pathlib would."""
    assert outputs.path_suffix(path) == PurePath(path).suffix


def test_records_of_arrays_compare_by_identity() -> None:
    """The dataclasses that hold arrays have no generated ``__eq__``/``__hash__``: those
    would raise on the arrays (ambiguous truth value, unhashable), and a tiny job would
    pay for compiling them at start-up (docs/performance.md)."""
    from circlesub.model import Polyline
    from circlesub.schemes import Batch

    points = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.2]])
    for make in (
        lambda: Batch.from_polylines([points], closed=[False]),
        lambda: Polyline("p", points.copy(), closed=False),
    ):
        one, other = make(), make()
        assert one == one and one != other
        assert len({one, other}) == 2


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
