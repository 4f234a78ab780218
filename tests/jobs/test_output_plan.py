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
def test_one_input_into_a_missing_directory_makes_it(tmp_path: Path, command) -> None:
    source = tmp_path / "in.csv"
    source.write_text(stroke_csv(1))
    missing = tmp_path / "new" / "dir"  # its parent too, as mkdir -p
    result = CliRunner().invoke(
        cli, [command[0], str(source), *command[1:], "-o", f"{missing}/",
              "--curvature", f"{tmp_path}/curv/"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert sorted(written(missing)) == ["in.svg"]  # was: refused, and before that a FILE
    assert sorted(written(tmp_path / "curv")) == ["in-curvature.csv"]


@pytest.mark.parametrize("command", [["smooth", "--tolerance", "1"], ["refine"]])
def test_several_inputs_into_a_missing_directory_make_it(tmp_path: Path, command) -> None:
    for k in (1, 2):
        (tmp_path / f"s{k}.csv").write_text(stroke_csv(k))
    out = tmp_path / "outdir"
    args = [command[0], str(tmp_path / "s1.csv"), str(tmp_path / "s2.csv"), *command[1:]]
    result = CliRunner().invoke(cli, [*args, "-o", f"{out}/"])
    assert result.exit_code == 0, result.output
    assert sorted(written(out)) == ["s1.svg", "s2.svg"]
    bare = CliRunner().invoke(cli, [*args, "-o", str(tmp_path / "bare")])  # no slash: not one
    assert one_error_line(bare).endswith("bare is not one (end it with / to make it)")
    assert not (tmp_path / "bare").exists()


def test_a_refused_or_failed_run_makes_no_directory(tmp_path: Path) -> None:
    source = tmp_path / "in.csv"
    source.write_text(stroke_csv(1))
    refine = CliRunner().invoke
    over = refine(cli, ["refine", str(source), "-o", f"{tmp_path}/a/", "--curvature", str(source)])
    assert over.exit_code == 2 and "would overwrite the input" in over.stderr
    (tmp_path / "bad.csv").write_text("x,y\n0,zero\n")
    bad = refine(cli, ["refine", str(tmp_path / "bad.csv"), "-o", f"{tmp_path}/b/"])
    assert bad.exit_code == 1
    (tmp_path / "file").write_text("")
    under = refine(cli, ["refine", str(source), "-o", f"{tmp_path}/file/c/"])
    assert one_error_line(under) == f"circlesub: error: --output: not a directory: {tmp_path}/file"
    check = refine(cli, ["refine", str(source), "-o", f"{tmp_path}/d/", "--check"])
    assert check.exit_code == 2  # --check writes nothing: no folder to compare in
    assert "output directory does not exist" in check.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv", "file", "in.csv"]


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
