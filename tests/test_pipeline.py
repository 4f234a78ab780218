"""The refine job around the core: several inputs, the size guard, progress, stdin."""

import io
import sys

import numpy as np
from click.testing import CliRunner

from circlesub import pipeline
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
    assert "several inputs need an existing output directory" in result.stderr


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
    job = pipeline.Job(inputs=["a", "b"])
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with pipeline.progress(job, [1, 2]) as items:
        assert list(items) == [1, 2]  # not a terminal: plain list
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    bar = pipeline.progress(job, [1, 2])
    assert type(bar).__name__ == "ProgressBar"
    assert isinstance(pipeline.progress(pipeline.Job(inputs=["a"]), [1]).__enter__(), list)
    quiet = pipeline.Job(inputs=["a", "b"], quiet=True)
    assert isinstance(pipeline.progress(quiet, [1, 2]).__enter__(), list)


def test_input_points_are_marked(tmp_path):
    (tmp_path / "a.csv").write_text(CSV)
    result = invoke([str(tmp_path / "a.csv"), "--depth", "2", "-o", str(tmp_path / "o.csv"),
                     "--curvature", str(tmp_path / "c.csv")])  # fmt: skip
    assert result.exit_code == 0
    rows = np.genfromtxt(tmp_path / "c.csv", delimiter=",", names=True, dtype=None)
    assert rows["is_input"].tolist() == [1, 0, 0, 0] * 3 + [1]
