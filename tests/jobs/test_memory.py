"""Jobs are sized before any work: refused with the figures, never out of memory half-way."""

from __future__ import annotations

import platform
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from circlesub.jobs import memory
from circlesub.main import cli


def wavy_csv(path: Path, n: int) -> Path:
    t = np.linspace(0, 20, n)
    np.savetxt(path, np.column_stack([t, np.sin(t)]), fmt="%.6f", delimiter=",", header="x,y",
               comments="")  # fmt: skip
    return path


def test_bytes_per_point_adds_what_the_outputs_cost() -> None:
    plain = memory.bytes_per_point(curvature=False, cubic=False, figure=False)
    assert plain == memory.BASE
    both = memory.bytes_per_point(curvature=True, cubic=True, figure=True)
    assert both == memory.BASE + memory.CURVATURE + memory.CUBIC + memory.FIGURE


def test_a_job_over_the_memory_it_can_have_is_refused_with_both_figures(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    source = wavy_csv(tmp_path / "wave.csv", 1000)
    monkeypatch.setattr(memory, "available", lambda: 50_000_000)
    out = tmp_path / "out.svg"
    result = CliRunner().invoke(
        cli,
        [
            "refine",
            str(source),
            "--depth",
            "10",
            "-o",
            str(out),
            "--curvature",
            str(tmp_path / "c.csv"),
        ],
    )
    assert result.exit_code == 1
    assert result.stderr == (
        f"circlesub: error: {source}: the job would need about 235.3 MB of memory for "
        "1,022,977 output points, and only 50.0 MB can be had; lower --depth or split the "
        "input\n"
    )
    assert not out.exists()


def test_depth_auto_stays_within_the_memory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    source = wavy_csv(tmp_path / "wave.csv", 200)
    monkeypatch.setattr(memory, "available", lambda: 2_000_000)  # about 9,000 points
    result = CliRunner().invoke(
        cli,
        [
            "refine",
            str(source),
            "--depth",
            "auto",
            "--tolerance",
            "1e-9",
            "--format",
            "csv",
        ],
    )
    assert result.exit_code == 0, result.output
    # 200 -> 399 -> ... -> 6,369 points; the next step's 12,737 would not fit in 9,090
    assert len(result.stdout.splitlines()) == 1 + 6369
    assert "stopped at" in result.stderr


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_the_address_space_limit_is_what_counts(tmp_path: Path) -> None:
    """Under ``ulimit -v`` the job is refused up front, in well under a second of work,
    where it used to run out of memory after half a minute."""
    source = wavy_csv(tmp_path / "wave.csv", 9_600)
    limit = 1_500_000_000

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    script = [sys.executable, "-m", "circlesub", "refine", str(source), "--depth", "11",
              "-o", str(tmp_path / "o.svg")]  # fmt: skip
    done = subprocess.run(script, preexec_fn=cap, capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    assert "for 19,658,753 output points, and only" in done.stderr
    assert done.stderr.count("\n") == 1
    assert not (tmp_path / "o.svg").exists()


# The console script's name, so that circlesub.main takes this for the program.
PROGRAM = """
import sys
from circlesub.jobs import memory
memory.reuse_freed_memory = lambda: print("reuse", file=sys.stderr) or True
from circlesub.main import main
main()
"""


def test_the_program_keeps_freed_memory_for_reuse_a_library_call_does_not(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if platform.libc_ver()[0] == "glibc":
        assert memory.reuse_freed_memory() is True
    calls: list[int] = []
    monkeypatch.setattr(memory, "reuse_freed_memory", lambda: calls.append(1) or True)
    assert CliRunner().invoke(cli, ["schemes"]).exit_code == 0
    assert calls == []  # process-wide: not for a caller of cli
    script = tmp_path / "circlesub"
    script.write_text(PROGRAM)
    done = subprocess.run([sys.executable, str(script), "schemes"], capture_output=True, text=True)
    assert (done.returncode, done.stderr) == (0, "reuse\n")
