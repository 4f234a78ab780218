"""The output plan: one input and ``-o DIR/`` (a trailing slash means a directory, as
for several inputs), in refine and smooth alike."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from circlesub.main import cli
from tests.helpers.runs import one_error_line
from tests.helpers.strokes import circle, sample


def stroke_csv(seed: int) -> str:
    points = sample(circle(), True, 120, 0.3, seed)
    return "polyline,x,y\n" + "".join(f"s,{x:.4f},{y:.4f}\n" for x, y in points)


def written(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("command", [["smooth", "--tolerance", "1"], ["refine"]])
def test_one_input_into_a_missing_directory_is_refused(tmp_path: Path, command) -> None:
    source = tmp_path / "in.csv"
    source.write_text(stroke_csv(1))
    missing = tmp_path / "newdir"
    result = CliRunner().invoke(cli, [command[0], str(source), *command[1:], "-o", f"{missing}/"])
    line = one_error_line(result)
    assert line == f"circlesub: error: --output: output directory does not exist: {missing}/"
    assert not missing.exists()  # was: a FILE named newdir


@pytest.mark.parametrize("command", [["smooth", "--tolerance", "1"], ["refine"]])
def test_one_input_into_a_directory_is_written_as_it_would_be_to_a_file(
    tmp_path: Path, command
) -> None:
    source = tmp_path / "in.csv"
    source.write_text(stroke_csv(1))
    folder = tmp_path / "out"
    folder.mkdir()
    run = CliRunner().invoke
    into = run(cli, [command[0], str(source), *command[1:], "-o", f"{folder}/",
                     "--curvature", f"{folder}/"])  # fmt: skip
    assert into.exit_code == 0, into.stderr
    assert sorted(written(folder)) == ["in-curvature.csv", "in.svg"]
    plain = run(cli, [command[0], str(source), *command[1:], "-o", str(tmp_path / "p.svg"),
                      "--curvature", str(tmp_path / "k.csv")])  # fmt: skip
    assert plain.exit_code == 0, plain.stderr
    assert (folder / "in.svg").read_bytes() == (tmp_path / "p.svg").read_bytes()
    assert (folder / "in-curvature.csv").read_bytes() == (tmp_path / "k.csv").read_bytes()
