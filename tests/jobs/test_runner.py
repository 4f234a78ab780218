"""The refine job around the core: several inputs, the size guard, progress, stdin."""

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from circlesub.jobs.reporter import Reporter
from circlesub.main import cli

CSV = "x,y\n0,0\n1,0.5\n2,0.2\n3,1\n"


def invoke(args, **kw):
    return CliRunner().invoke(cli, ["refine", *args], **kw)


def test_several_inputs_write_one_output_each(tmp_path):
    (tmp_path / "a.csv").write_text(CSV)
    (tmp_path / "b.csv").write_text(CSV.replace("0.5", "0.7"))
    out = tmp_path / "out"
    out.mkdir()
    result = invoke([str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "-o", f"{out}/",
                     "--curvature", str(out), "--depth", "2"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == [
        "a-curvature.csv", "a.svg", "b-curvature.csv", "b.svg",
    ]  # fmt: skip
    assert (out / "a.svg").read_bytes() != (out / "b.svg").read_bytes()


def test_several_inputs_need_a_directory(tmp_path):
    (tmp_path / "a.csv").write_text(CSV)
    result = invoke([str(tmp_path / "a.csv"), str(tmp_path / "a.csv")])
    assert result.exit_code == 2
    assert "several inputs need an output directory (-o DIR/)" in result.stderr


def test_max_points_guard_refuses_before_work(tmp_path):
    (tmp_path / "a.csv").write_text(CSV)
    result = invoke([str(tmp_path / "a.csv"), "--depth", "12", "--max-points", "5000",
                     "-o", str(tmp_path / "o.svg")])  # fmt: skip
    assert result.exit_code == 1
    assert result.stderr.strip().endswith("depth 10 fits (or raise --max-points)")
    assert "12,289 points" in result.stderr
    assert not (tmp_path / "o.svg").exists()


def test_stdin_format_is_sniffed():
    result = invoke(["-", "--format", "csv", "--depth", "1"], input=CSV)
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines()[0] == "polyline,index,x,y"
    assert len(result.stdout.splitlines()) == 1 + 7


def test_progress_bar_only_for_several_inputs_on_a_terminal(monkeypatch):
    reporter = Reporter()
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with reporter.progress([1, 2], "reading") as items:
        assert list(items) == [1, 2]  # not a terminal: plain list
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    bar = reporter.progress([1, 2], "reading")
    assert type(bar).__name__ == "ProgressBar"
    assert isinstance(reporter.progress([1], "reading").__enter__(), list)
    quiet = Reporter(quiet=True)
    assert isinstance(quiet.progress([1, 2], "reading").__enter__(), list)


def test_input_points_are_marked(tmp_path):
    (tmp_path / "a.csv").write_text(CSV)
    result = invoke([str(tmp_path / "a.csv"), "--depth", "2", "-o", str(tmp_path / "o.csv"),
                     "--curvature", str(tmp_path / "c.csv")])  # fmt: skip
    assert result.exit_code == 0
    rows = np.genfromtxt(tmp_path / "c.csv", delimiter=",", names=True, dtype=None)
    assert rows["is_input"].tolist() == [1, 0, 0, 0] * 3 + [1]


def test_one_call_for_many_inputs_writes_what_separate_calls_write(tmp_path):
    """Inputs are batched into one core call per scheme and depth; each output is
    byte-identical to refining its input alone (2-d and 3-d inputs mixed)."""
    (tmp_path / "a.csv").write_text(CSV)
    (tmp_path / "b.csv").write_text("x,y,z\n0,0,0\n1,0.5,1\n2,0.2,0\n3,1,2\n")
    (tmp_path / "c.svg").write_text(
        '<svg xmlns="http://www.w3.org/2000/svg"><polygon id="tri" points="0,0 4,0 2,3"/>'
        '<polyline id="l" points="0,0 1,1 2,0 3,1"/></svg>'
    )
    (tmp_path / "cfg.yaml").write_text("polylines:\n  tri:\n    depth: 2\n")
    names = ["a.csv", "b.csv", "c.svg"]
    together, alone = tmp_path / "together", tmp_path / "alone"
    together.mkdir()
    alone.mkdir()
    common = ["-c", str(tmp_path / "cfg.yaml"), "--depth", "3"]
    result = invoke([*(str(tmp_path / n) for n in names), "-o", f"{together}/",
                     "--curvature", str(together), *common])  # fmt: skip
    assert result.exit_code == 0, result.output
    for name in names:
        stem = name.split(".")[0]
        one = invoke([str(tmp_path / name), "-o", str(alone / f"{stem}.svg"),
                      "--curvature", str(alone / f"{stem}-curvature.csv"), *common])  # fmt: skip
        assert one.exit_code == 0, one.output
    for path in sorted(alone.iterdir()):
        assert (together / path.name).read_bytes() == path.read_bytes(), path.name


def test_an_error_names_the_file_of_a_batched_polyline(tmp_path):
    (tmp_path / "a.csv").write_text(CSV)
    (tmp_path / "b.csv").write_text("polyline,x,y\nok,0,0\nok,1,1\nok,2,0\nlone,5,5\n")
    out = tmp_path / "out"
    out.mkdir()
    inputs = [str(tmp_path / "a.csv"), str(tmp_path / "b.csv")]
    result = invoke([*inputs, "-o", f"{out}/", "--strict"])
    assert result.exit_code == 1
    assert result.stderr.startswith(f"circlesub: error: {tmp_path / 'b.csv'}:5: polyline 'lone'")
    assert list(out.iterdir()) == []


def test_a_too_short_polyline_is_written_unrefined_with_one_warning(tmp_path):
    (tmp_path / "b.csv").write_text(
        "polyline,x,y\nok,0,0\nok,1,1\nok,2,0\nlone,5,5\ndot,7,7\ndot,7,7\n"
    )
    out = tmp_path / "b-out.csv"
    result = invoke([str(tmp_path / "b.csv"), "-o", str(out), "--depth", "1"])
    assert result.exit_code == 0, result.stderr
    assert result.stderr.count("warning") == 1
    assert "2 polylines too short or degenerate to refine" in result.stderr
    assert "--strict makes this an error" in result.stderr
    rows = out.read_text().splitlines()
    assert [r for r in rows if r.startswith(("lone", "dot"))] == [
        "lone,0,5.000000,5.000000",
        "dot,0,7.000000,7.000000",
        "dot,1,7.000000,7.000000",
    ]
    assert sum(r.startswith("ok,") for r in rows) == 5  # refined: 3 points, one step


def test_several_inputs_write_every_one_that_succeeded(tmp_path):
    (tmp_path / "a.csv").write_text(CSV)
    (tmp_path / "b.csv").write_text("x,y\n1,oops\n")
    out = tmp_path / "out"
    out.mkdir()
    inputs = [str(tmp_path / "a.csv"), str(tmp_path / "b.csv")]
    result = invoke([*inputs, "-o", f"{out}/"])
    assert result.exit_code == 1
    lines = result.stderr.splitlines()
    assert lines[0].startswith(f"circlesub: error: {tmp_path / 'b.csv'}:2: ")
    assert lines[-1] == (
        "circlesub: error: 1 of 2 inputs failed (named above); the others were written "
        "(--strict writes none when one fails)"
    )
    assert sorted(p.name for p in out.iterdir()) == ["a.svg"]
    strict = invoke([*inputs, "-o", f"{out}/", "--strict"])
    assert strict.exit_code == 1 and strict.stderr.count("error") == 1


def test_a_closing_point_within_float_noise_is_the_start(tmp_path):
    square = "x,y\n0,0\n1,0\n1,1\n0,1\n{}\n"
    (tmp_path / "exact.csv").write_text(square.format("0,0"))
    (tmp_path / "noisy.csv").write_text(square.format("5.7e-14,0"))
    outs = []
    for name in ("exact", "noisy"):
        out = tmp_path / f"{name}-out.csv"
        result = invoke([str(tmp_path / f"{name}.csv"), "-o", str(out), "--depth", "2"])
        assert result.exit_code == 0, result.stderr
        outs.append(out.read_text().replace(name, ""))
    assert outs[0] == outs[1]


def test_a_writer_error_names_its_input_and_the_others_are_written(tmp_path):
    """The SVG writer's viewBox refusal names the file, also among several inputs, and
    (without --strict) every other input is still written."""
    (tmp_path / "a.csv").write_text(CSV)
    (tmp_path / "huge.csv").write_text("x,y\n0,0\n1e307,5e306\n2e307,6e306\n3e307,5e306\n")
    out = tmp_path / "out"
    out.mkdir()
    result = invoke([str(tmp_path / "a.csv"), str(tmp_path / "huge.csv"), "-o", f"{out}/"])
    assert result.exit_code == 1
    lines = result.stderr.splitlines()
    assert lines[0].startswith(f"circlesub: error: {tmp_path / 'huge.csv'}: coordinates span")
    assert lines[-1].startswith("circlesub: error: 1 of 2 inputs failed")
    assert sorted(p.name for p in out.iterdir()) == ["a.svg"]


# Runs circlesub (argv[2:]) with the atomic block watched: the modules first imported
# inside it are written to argv[1]. A signal's exception raised inside an import can be
# lost or turned into another error, so a job imports what it needs before the block.
WATCHED = """
import sys
from circlesub.io import atomic

out = sys.argv.pop(1)
enter, leave = atomic.AtomicOutputs.__enter__, atomic.AtomicOutputs.__exit__

def watched_enter(self):
    self.modules_before = set(sys.modules)
    return enter(self)

def watched_exit(self, *exc):
    try:
        return leave(self, *exc)
    finally:
        with open(out, "a") as f:
            f.write(" ".join(sorted(set(sys.modules) - self.modules_before)) + "\\n")

atomic.AtomicOutputs.__enter__, atomic.AtomicOutputs.__exit__ = watched_enter, watched_exit
from circlesub.main import cli
cli.main(sys.argv[1:], prog_name="circlesub")
"""

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
SKETCH = str(FIXTURES / "sketch-demo" / "input.svg")
SPIRAL = str(FIXTURES / "spiral" / "input.csv")
SKETCHY = ["--simplify", "5", "--depth", "auto", "--tolerance", "0.1", "--path-style", "cubic"]


@pytest.mark.parametrize(
    "args",
    [
        ["refine", SPIRAL, "-o", "out.svg", "--curvature", "curv.csv"],
        ["refine", SKETCH, "-o", "out.svg", "--corner-angle", "30", "--curvature", "c.csv"],
        ["refine", SKETCH, *SKETCHY, "-o", "out.svg"],
        ["refine", SPIRAL, "--comb", "--show-input", "-o", "out.svg"],
        ["refine", SPIRAL, "sketch.svg", "-o", "./", "--format", "json", "--jobs", "2"],
        ["refine", SPIRAL, "-o", "expected.svg", "--diff"],
        ["smooth", SKETCH, "--tolerance", "3", "-o", "out.svg", "--curvature", "c.csv"],
        ["smooth", SPIRAL, "--tolerance", "0.1", "-o", "out.json"],
        ["plot", SPIRAL, "-o", "plot.svg"],
    ],
    ids=lambda args: " ".join(Path(a).name for a in args),
)
def test_a_job_imports_nothing_inside_the_atomic_block(tmp_path, args):
    (tmp_path / "sketch.svg").write_bytes(Path(SKETCH).read_bytes())
    modules = tmp_path / "modules.txt"
    done = subprocess.run(
        [sys.executable, "-c", WATCHED, str(modules), *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert done.returncode in (0, 3), done.stderr  # 3: --diff found a change
    assert modules.read_text().split("\n") == ["", ""]  # one block, nothing imported
