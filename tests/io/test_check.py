"""``refine --check`` / ``--diff`` and ``smooth --check`` / ``--diff`` (circlesub.io.check):
nothing is written, exit 0 when every output holds these bytes, 3 naming each that would
change or is missing, the unified diff a real patch from the old file to the new."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from typing import BinaryIO

import pytest
from click.testing import CliRunner

from circlesub.errors import DIFFER, ConfigError, OutputsDiffer
from circlesub.io import check
from circlesub.io.atomic import Pieces, atomic_outputs
from circlesub.main import cli

CIRCLE = "x,y\n1,0\n0,1\n-1,0\n0,-1\n"
SQUARE = "x,y\n1,1\n-1,1\n-1,-1\n1,-1\n"
OLD = 1_000_000_000  # an mtime (2001) that any write would change


def invoke(*args: str, stdin: str | None = None):
    return CliRunner().invoke(cli, list(args), input=stdin)


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file below ``folder``: its bytes and mtime (temporaries included)."""
    return {
        str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def made(tmp_path: Path, command: str = "refine", *extra: str) -> tuple[Path, Path, Path]:
    """An input and its outputs as written (both aged to :data:`OLD`)."""
    source = tmp_path / "circle.csv"
    source.write_text(CIRCLE)
    out, curvature = tmp_path / "circle.svg", tmp_path / "circle-k.csv"
    args = [command, str(source), "--closed", "-o", str(out), "--curvature", str(curvature)]
    done = invoke(*args, *extra)
    assert done.exit_code == 0, done.output
    for path in (out, curvature):
        os.utime(path, (OLD, OLD))
    return source, out, curvature


@pytest.mark.parametrize("command", ["refine", "smooth"])
def test_check_of_current_outputs_exits_0_and_writes_nothing(tmp_path: Path, command: str):
    extra = ("--tolerance", "0.01") if command == "smooth" else ()
    source, out, curvature = made(tmp_path, command, *extra)
    before = snapshot(tmp_path)
    for flag in ("--check", "--diff"):
        done = invoke(
            command,
            str(source),
            "--closed",
            "-o",
            str(out),
            "--curvature",
            str(curvature),
            flag,
            *extra,
        )
        assert done.exit_code == 0, done.output
        assert done.stdout == ""  # no diff
        assert done.stderr == "circlesub: 2 outputs unchanged (--check)\n"
        assert snapshot(tmp_path) == before  # same bytes, same mtimes, no temporaries


@pytest.mark.parametrize("command", ["refine", "smooth"])
def test_check_names_what_would_change_and_what_is_missing(tmp_path: Path, command: str):
    extra = ("--tolerance", "0.01") if command == "smooth" else ()
    source, out, curvature = made(tmp_path, command, *extra)
    lines = out.read_bytes().split(b"\n")
    lines[3] = lines[3].replace(b"1.000000", b"1.000001", 1)  # one number in the 4th line
    out.write_bytes(b"\n".join(lines))
    curvature.unlink()
    before = snapshot(tmp_path)
    done = invoke(
        command,
        str(source),
        "--closed",
        "-o",
        str(out),
        "--curvature",
        str(curvature),
        "--check",
        *extra,
    )
    assert done.exit_code == DIFFER == 3
    assert done.stderr.splitlines() == [
        f"would change: {out} (from line 4)",
        f"missing: {curvature}",
        "circlesub: 2 of 2 outputs would change (1 missing); nothing was written (--check)",
    ]
    assert snapshot(tmp_path) == before and not curvature.exists()


def git_apply(folder: Path, patch: str) -> None:
    subprocess.run(["git", "apply", "-p1", "-"], cwd=folder, input=patch, text=True, check=True)


needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")


@needs_git
@pytest.mark.parametrize("command", ["refine", "smooth"])
def test_diff_is_a_patch_from_the_old_outputs_to_the_new(tmp_path: Path, command: str):
    extra = ("--tolerance", "0.01") if command == "smooth" else ()
    source, out, curvature = made(tmp_path, command, *extra)
    old = {p: p.read_bytes() for p in (out, curvature)}
    source.write_text(SQUARE)
    os.chdir(tmp_path)  # paths as given: relative, as a user's would be
    try:
        args = (command, source.name, "--closed", "-o", out.name, "--curvature", curvature.name)
        done = invoke(*args, "--diff", *extra)
        assert done.exit_code == 3, done.output
        assert snapshot(tmp_path)[out.name][0] == old[out]  # nothing written
        assert done.stdout.startswith(f"--- a/{out.name}\n+++ b/{out.name}\n@@ ")
        assert f"\n--- a/{curvature.name}\n+++ b/{curvature.name}\n@@ " in done.stdout
        git_apply(tmp_path, done.stdout)
        patched = {p: p.read_bytes() for p in (out, curvature)}
        for p in (out, curvature):
            p.unlink()
        assert invoke(*args, *extra).exit_code == 0  # written now
        assert patched == {p: p.read_bytes() for p in (out, curvature)} != old
    finally:
        os.chdir(Path(__file__).parent)


@needs_git
def test_diff_of_a_missing_output_creates_it(tmp_path: Path):
    source = tmp_path / "circle.csv"
    source.write_text(CIRCLE)
    os.chdir(tmp_path)
    try:
        done = invoke("refine", "circle.csv", "--closed", "-o", "new.csv", "--diff")
        assert done.exit_code == 3
        assert done.stdout.startswith("--- /dev/null\n+++ b/new.csv\n@@ -0,0 +1,")
        assert not Path("new.csv").exists()
        git_apply(tmp_path, done.stdout)
        patched = Path("new.csv").read_bytes()
        Path("new.csv").unlink()
        assert invoke("refine", "circle.csv", "--closed", "-o", "new.csv").exit_code == 0
        assert Path("new.csv").read_bytes() == patched
    finally:
        os.chdir(Path(__file__).parent)


@needs_git
@pytest.mark.parametrize(
    ("old", "new"),
    [(b"a\nb\nc", b"a\nB\nc"), (b"a\nb\n", b"a\nb"), (b"a\nb", b"a\nb\nc\n"), (b"", b"x")],
)
def test_unified_diff_marks_a_last_line_without_newline_as_git_reads_it(
    tmp_path: Path, old: bytes, new: bytes
):
    (tmp_path / "f.txt").write_bytes(old)
    git_apply(tmp_path, check.unified_diff("f.txt", old, new))
    assert (tmp_path / "f.txt").read_bytes() == new


def test_unified_diff_of_bytes_that_are_not_text():
    assert (
        check.unified_diff("f.bin", b"\xff", b"a") == "Binary files a/f.bin and b/f.bin differ\n"
    )


def test_several_inputs_with_an_output_folder_jobs_and_stdin(tmp_path: Path):
    ins, outs = tmp_path / "in", tmp_path / "out"
    ins.mkdir()
    outs.mkdir()
    for name, text in (("a", CIRCLE), ("b", SQUARE), ("c", CIRCLE)):
        (ins / f"{name}.csv").write_text(text)
    paths = [str(ins / f"{n}.csv") for n in "abc"]
    args = ["-o", f"{outs}/", "--curvature", f"{outs}/", "--closed"]
    assert invoke("refine", *paths, *args).exit_code == 0
    (outs / "b.svg").write_text("stale\n")
    (outs / "c-curvature.csv").unlink()
    before = snapshot(outs)
    for jobs in ("1", "2"):
        done = invoke("refine", *paths, *args, "--check", "--jobs", jobs)
        assert done.exit_code == 3, done.output
        assert done.stderr.splitlines() == [
            f"would change: {outs}/b.svg (from line 1)",
            f"missing: {outs}/c-curvature.csv",
            "circlesub: 2 of 6 outputs would change (1 missing); nothing was written (--check)",
        ]
        assert snapshot(outs) == before
    # stdin among the inputs: its outputs are DIR/stdin.svg and DIR/stdin-curvature.csv
    done = invoke("refine", paths[0], "-", *args, "--check", stdin=CIRCLE)
    assert done.exit_code == 3
    assert done.stderr.splitlines()[:2] == [
        f"missing: {outs}/stdin.svg",
        f"missing: {outs}/stdin-curvature.csv",
    ]


def test_stdin_input_with_one_output(tmp_path: Path):
    out = tmp_path / "out.svg"
    assert invoke("refine", "-", "--closed", "-o", str(out), stdin=CIRCLE).exit_code == 0
    done = invoke("refine", "-", "--closed", "-o", str(out), "--check", stdin=CIRCLE)
    assert done.exit_code == 0, done.output
    done = invoke("refine", "-", "--closed", "-o", str(out), "--check", stdin=SQUARE)
    assert done.exit_code == 3 and f"would change: {out}" in done.stderr


@pytest.mark.parametrize("command", ["refine", "smooth"])
@pytest.mark.parametrize(
    ("where", "args"),
    [
        ("--output", []),
        ("--output", ["-o", "-"]),
        ("--output", ["-o", "/dev/stdout"]),
        ("--output", ["-o", os.devnull]),
        ("--curvature", ["-o", "{tmp}/out.svg", "--curvature", "-"]),
    ],
)
def test_outputs_that_are_not_files_are_refused_before_reading(
    tmp_path: Path, command: str, where: str, args: list[str]
):
    given = [a.replace("{tmp}", str(tmp_path)) for a in args]
    for flag in ("--check", "--diff"):  # the input does not exist: not read yet
        done = invoke(command, str(tmp_path / "nope.csv"), *given, flag, "--tolerance", "1")
        assert done.exit_code == 2, done.output
        assert done.stderr.startswith(
            f"circlesub: error: {where}: --check and --diff compare files, and "
        )
    assert list(tmp_path.iterdir()) == []


def test_bad_input_wins_over_a_stale_output(tmp_path: Path):
    (tmp_path / "good.csv").write_text(CIRCLE)
    (tmp_path / "bad.csv").write_text("x,y\n1,oops\n")
    paths = [str(tmp_path / "good.csv"), str(tmp_path / "bad.csv")]
    done = invoke("refine", *paths, "-o", f"{tmp_path}/", "--check")
    assert done.exit_code == 1
    assert done.stderr.splitlines() == [
        f"circlesub: error: {tmp_path}/bad.csv:2: y is not a number: 'oops'",
        f"missing: {tmp_path}/good.svg",  # the good input was still checked
        "circlesub: error: 1 of 2 inputs failed (named above); the others were checked "
        "(--strict checks none when one fails)",
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv", "good.csv"]


def test_quiet_keeps_the_names_and_drops_the_all_clear(tmp_path: Path):
    source, out, curvature = made(tmp_path)
    args = ["refine", str(source), "--closed", "-o", str(out), "--curvature", str(curvature)]
    done = invoke(*args, "--check", "-q")
    assert (done.exit_code, done.stderr) == (0, "")
    out.write_text("")
    done = invoke(*args, "--check", "-q")
    assert done.exit_code == 3 and done.stderr.startswith(f"would change: {out} (from line 1)")


# ----------------------------------------------------------------------------- the writer


def pieces(*chunks: bytes) -> Pieces:
    return Pieces(list(chunks))


@pytest.mark.parametrize(
    ("old", "new", "line"),
    [
        (b"a\nb\nc\n", b"a\nb\nc\n", None),
        (b"a\nb\nc\n", b"a\nb\nX\n", 3),
        (b"a\nb\nc\n", b"a\nb\nc\nd\n", 4),  # longer: from where the old one ends
        (b"a\nb\nc\nd\n", b"a\nb\nc\n", 4),  # shorter: from where the new one ends
        (b"a\nb\nc\n", b"a\nb\nc", 3),
        (b"", b"a", 1),
    ],
)
@pytest.mark.parametrize("read_bytes", [1, 2, 1 << 16])
def test_compare_streams_and_finds_the_first_line_that_differs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, old: bytes, new: bytes, line, read_bytes
):
    monkeypatch.setattr(check, "READ_BYTES", read_bytes)
    path = tmp_path / "f"
    path.write_bytes(old)

    def produce(file: BinaryIO) -> None:
        for k in range(len(new)):
            file.write(new[k : k + 1])

    expected = "unchanged" if line is None else "changed"
    for content in (new, new.decode(), pieces(new[:3], new[3:]), produce):
        verdict = check.compare(str(path), "f", content)
        assert (verdict.state, verdict.line) == (expected, line)
        assert check.compare_bytes(str(path), "f", new)[0] == verdict


def test_the_check_mode_of_the_writer_writes_nothing_and_gives_a_verdict(tmp_path: Path):
    same, other = tmp_path / "same.txt", tmp_path / "other.txt"
    same.write_text("one\n")
    with atomic_outputs(check.Check()) as out:
        out.add(same, "one\n")
        out.add(other, "two\n")
        with pytest.raises(ConfigError, match="compare files, and stdout is not one"):
            out.add("-", "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["same.txt"]
    with pytest.raises(OutputsDiffer) as caught:
        out.finish_check()
    assert caught.value.exit_code == 3
    assert caught.value.line() == (
        "circlesub: 1 of 2 outputs would change (1 missing); nothing was written (--check)"
    )


def test_finish_check_without_a_check_does_nothing(tmp_path: Path):
    with atomic_outputs() as out:
        out.add(tmp_path / "f", "x")
    out.finish_check()
    assert (tmp_path / "f").read_text() == "x"
