"""``--report jsonl``: one JSON object per input on stderr, for pipelines (issue 24.6)."""

from __future__ import annotations

import json
import re
from contextlib import chdir
from pathlib import Path

import pytest
from click.testing import CliRunner, Result

from circlesub.jobs.reporter import REPORT_KEYS
from circlesub.main import cli

ZIGZAG = "x,y\n0,0\n1,2\n3,1\n4,3\n6,2\n"
SQUARE = "x,y\n10,10\n100,10\n100,50\n10,50\n"
NOT_A_NUMBER = "x,y\nq,1\n"


def run(folder: Path, args: list[str]) -> Result:
    for name, text in (("a.csv", ZIGZAG), ("b.csv", SQUARE), ("bad.csv", NOT_A_NUMBER)):
        (folder / name).write_text(text)
    with chdir(folder):
        return CliRunner().invoke(cli, args)


def report(result: Result) -> list[dict]:
    """The report's objects, each checked to be exactly as the writer spells it: keys all
    there and in order, JSON's default separators, ASCII."""
    lines = [line for line in result.stderr.splitlines() if line.startswith("{")]
    objects = [json.loads(line) for line in lines]
    for line, obj in zip(lines, objects, strict=True):
        assert tuple(obj) == REPORT_KEYS
        assert line == json.dumps(obj, ensure_ascii=True, allow_nan=False)
    return objects


def test_one_line_per_input_in_order_with_what_verbose_says(tmp_path: Path) -> None:
    result = run(tmp_path, ["refine", "a.csv", "bad.csv", "b.csv", "--closed", "-o", "out/",
                            "--report", "jsonl", "-v"])  # fmt: skip
    assert result.exit_code == 1  # one input failed, the others written
    a, bad, b = report(result)
    assert [r["input"] for r in (a, bad, b)] == ["a.csv", "bad.csv", "b.csv"]
    assert [r["status"] for r in (a, bad, b)] == ["ok", "failed", "ok"]
    assert bad["error"] == "bad.csv:2: x is not a number: 'q'"
    assert bad["polylines"] is None and bad["outputs"] == ["out/bad.svg"]
    said = re.findall(r"circlesub: (\S+): (\d+) polylines?, (\d+) points in, (\d+) out",
                      result.stderr)  # fmt: skip
    assert said == [
        (r["input"], str(r["polylines"]), str(r["points_in"]), str(r["points_out"]))
        for r in (a, b)
    ]
    assert a["outputs"] == ["out/a.svg"] and (tmp_path / "out/a.svg").exists()
    assert a["deviation"] is None and a["error"] is None  # a fixed depth measures none
    # The report comes after everything else the inputs said, before the closing line.
    last = result.stderr.splitlines()
    assert last[-1].startswith("circlesub: error: 1 of 3 inputs failed")
    assert all(line.startswith("{") for line in last[-4:-1])


def test_check_says_unchanged_or_changed_per_input(tmp_path: Path) -> None:
    args = ["refine", "a.csv", "b.csv", "-o", "out/", "--curvature", "curv/"]
    assert run(tmp_path, args).exit_code == 0
    same = run(tmp_path, [*args, "--check", "--report", "jsonl"])
    assert same.exit_code == 0
    assert [r["status"] for r in report(same)] == ["unchanged", "unchanged"]
    assert report(same)[0]["outputs"] == ["out/a.svg", "curv/a-curvature.csv"]
    (tmp_path / "curv/b-curvature.csv").write_text("edited\n")  # only b's curvature table differs
    differs = run(tmp_path, [*args, "--check", "--report", "jsonl"])
    assert differs.exit_code == 3
    assert [r["status"] for r in report(differs)] == ["unchanged", "changed"]


def test_strict_names_the_failed_input_and_the_skipped_ones(tmp_path: Path) -> None:
    result = run(tmp_path, ["refine", "a.csv", "bad.csv", "--strict", "-o", "out/", "--report",
                            "jsonl"])  # fmt: skip
    assert result.exit_code == 1 and not (tmp_path / "out").exists()
    assert [(r["input"], r["status"]) for r in report(result)] == [
        ("a.csv", "skipped"),
        ("bad.csv", "failed"),
    ]
    one = run(tmp_path, ["smooth", "bad.csv", "--tolerance", "1", "--report", "jsonl"])
    (only,) = report(one)
    assert only["status"] == "failed" and only["error"].startswith("bad.csv:2: ")


def test_smooth_reports_its_two_way_distance(tmp_path: Path) -> None:
    result = run(tmp_path, ["smooth", "a.csv", "b.csv", "--tolerance", "0.2", "-o", "out/",
                            "--report", "jsonl", "-v"])  # fmt: skip
    assert result.exit_code == 0
    records = report(result)
    # -v's two distances per stroke, at 3 significant digits: the report has the larger.
    said = re.findall(r"from the curve (\S+), of the curve from the stroke (\S+) \(tol",
                      result.stderr)  # fmt: skip
    for record, (deviation, stray) in zip(records, said, strict=True):
        assert f"{record['deviation']:.3g}" == f"{max(float(deviation), float(stray)):.3g}"
        assert 0 <= record["deviation"] <= 0.2  # smooth's promise, both ways
        assert record["segments"] >= 1
        assert record["points_out"] == record["segments"] + 1  # open: nodes = segments + 1


def test_depth_auto_reports_the_move_it_stopped_at(tmp_path: Path) -> None:
    result = run(tmp_path, ["refine", "a.csv", "--depth", "auto", "--tolerance", "0.01",
                            "--report", "jsonl", "-o", "a.svg"])  # fmt: skip
    (record,) = report(result)
    assert 0 < record["deviation"] <= 0.01  # met: the next step moves no point more


@pytest.mark.parametrize("command", [["refine"], ["smooth", "--tolerance", "0.5"]])
def test_the_report_is_the_same_bytes_with_jobs(tmp_path: Path, command: list[str]) -> None:
    args = [command[0], "a.csv", "b.csv", "bad.csv", *command[1:], "-o", "out/", "--report",
            "jsonl", "-q"]  # fmt: skip
    alone = run(tmp_path, [*args, "-j", "1"])
    shared = run(tmp_path, [*args, "-j", "2"])
    assert alone.exit_code == shared.exit_code == 1
    lines = [line for line in alone.stderr.splitlines() if line.startswith("{")]
    assert len(lines) == 3
    assert lines == [line for line in shared.stderr.splitlines() if line.startswith("{")]


def test_stdin_is_a_dash_and_without_report_nothing_is_added(tmp_path: Path) -> None:
    with chdir(tmp_path):
        piped = CliRunner().invoke(cli, ["refine", "-", "--report", "jsonl"], input=ZIGZAG)
        plain = CliRunner().invoke(cli, ["refine", "-"], input=ZIGZAG)
    (record,) = report(piped)
    assert (record["input"], record["outputs"]) == ("-", ["-"])
    assert piped.stdout == plain.stdout and plain.stderr == ""
