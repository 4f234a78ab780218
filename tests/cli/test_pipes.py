"""A broken stdout commits nothing: a reader that leaves before the end of the output
(``| head -c 10``) is exit 141 and every other output is left as it was, whether the
output fits in the pipe's buffer (``write`` says it was all taken) or not (EPIPE)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from circlesub.errors import BROKEN_PIPE

CIRCLESUB = f"{sys.executable} -m circlesub"
#: 200 points of a circle: refined at depth 4, about 66 kB of SVG, at depth 6 about 260 kB
#: (both more than ``head -c 10`` reads; the first within a 64 kB pipe buffer or about).
CIRCLE = "x,y\n" + "".join(
    f"{50 * math.cos(k * math.pi / 100):.6f},{50 * math.sin(k * math.pi / 100):.6f}\n"
    for k in range(200)
)


def piped(folder: Path, command: str, reader: str) -> tuple[int, str]:
    """Run ``command | reader`` in ``folder``: circlesub's exit code and stderr."""
    run = subprocess.run(
        ["bash", "-c", f"{command} | {reader} > /dev/null; exit ${{PIPESTATUS[0]}}"],
        cwd=folder,
        capture_output=True,
        text=True,
    )
    return run.returncode, run.stderr


@pytest.mark.parametrize(
    "command",
    [
        "refine in.csv -o - --curvature curv.csv",
        "refine in.csv -o - --depth 6 --curvature curv.csv",
        "refine in.csv -o out.svg --curvature -",
        "smooth in.csv --tolerance 0.1 -o - --curvature curv.csv",
        "smooth in.csv --tolerance 0.1 -o out.svg --curvature -",
    ],
)
def test_a_reader_that_leaves_early_is_exit_141_and_no_file_written(
    tmp_path: Path, command: str
) -> None:
    (tmp_path / "in.csv").write_text(CIRCLE)
    for name in ("curv.csv", "out.svg"):
        (tmp_path / name).write_text("old")
    code, stderr = piped(tmp_path, f"{CIRCLESUB} {command}", "head -c 10")
    assert (code, stderr) == (
        BROKEN_PIPE,
        "circlesub: error: <stdout>: the reader closed the pipe before the end of the "
        "output; no file written\n",
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["curv.csv", "in.csv", "out.svg"]
    assert (tmp_path / "curv.csv").read_text() == (tmp_path / "out.svg").read_text() == "old"


def test_a_reader_that_reads_everything_gets_every_file(tmp_path: Path) -> None:
    (tmp_path / "in.csv").write_text(CIRCLE)
    (tmp_path / "curv.csv").write_text("old")
    code, stderr = piped(tmp_path, f"{CIRCLESUB} refine in.csv -o - --curvature curv.csv", "cat")
    assert (code, stderr) == (0, "")
    assert (tmp_path / "curv.csv").read_text().startswith("polyline,index,")
