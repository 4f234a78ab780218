"""``refine --jobs N``: the inputs shared among processes, the same outputs, the same
failures, nothing written when a share fails under --strict or a worker dies."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st

from circlesub.jobs import memory, runner, workers
from circlesub.main import cli
from tests.helpers.runs import inputs, one_error_line

CSV = "x,y\n0,0\n1,0.5\n2,0.2\n3,1\n"
#: Reads with a warning: two polylines too short to refine, written unrefined.
SHORT = "polyline,x,y\nok,0,0\nok,1,1\nok,2,0\nlone,5,5\n"
BAD = "x,y\n1,oops\n"


def refine(paths: list[str], out: Path, *args: str):
    out.mkdir()
    return CliRunner().invoke(
        cli, ["refine", *paths, "-o", f"{out}/", "--curvature", str(out), *args]
    )


def written(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@given(st.lists(st.integers(0, 10_000), min_size=1, max_size=40), st.integers(1, 8))
def test_shares_are_contiguous_cover_every_input_and_balance(sizes: list[int], jobs: int):
    parts = workers.shares(sizes, jobs)
    assert [k for part in parts for k in part] == list(range(len(sizes)))
    assert all(len(part) > 0 for part in parts)
    assert len(parts) <= min(jobs, len(sizes))
    weights = [max(s, 1) for s in sizes]
    fair = sum(weights) / len(parts) + max(weights)
    assert all(sum(weights[k] for k in part) <= fair for part in parts)


FORKS = pytest.mark.skipif(not workers.CAN_FORK, reason="no safe fork here: one process")


@FORKS
def test_equal_inputs_are_shared_among_as_many_processes_as_asked() -> None:
    assert [len(p) for p in workers.shares([100] * 10, 2)] == [5, 5]
    assert [len(p) for p in workers.shares([100] * 10, 3)] == [4, 3, 3]
    assert workers.shares([5], 4) == [range(1)]
    assert workers.workers(0) == len(os.sched_getaffinity(0)) and workers.workers(3) == 3


@pytest.mark.parametrize("jobs", ["2", "3", "0"])
def test_the_outputs_and_warnings_are_those_of_one_process(tmp_path: Path, jobs: str) -> None:
    texts = [CSV, SHORT, CSV.replace("0.5", "0.7"), SHORT.replace("5,5", "6,6"), CSV] * 2
    paths = inputs(tmp_path / "in", texts)
    one = refine(paths, tmp_path / "one")
    shared = refine(paths, tmp_path / "shared", "--jobs", jobs)
    assert one.exit_code == shared.exit_code == 0, shared.output
    assert written(tmp_path / "shared") == written(tmp_path / "one")
    assert len(written(tmp_path / "one")) == 2 * len(texts)
    warnings = [line for line in one.stderr.splitlines() if line.startswith("circlesub: warn")]
    assert len(warnings) == 4
    assert sorted(shared.stderr.splitlines()) == sorted(one.stderr.splitlines())


def test_an_input_that_fails_is_named_and_the_others_written(tmp_path: Path) -> None:
    paths = inputs(tmp_path / "in", [CSV, CSV, CSV, BAD])
    one = refine(paths, tmp_path / "one")
    shared = refine(paths, tmp_path / "shared", "-j", "2")
    assert one.exit_code == shared.exit_code == 1
    assert shared.stderr == one.stderr
    assert shared.stderr.startswith(f"circlesub: error: {paths[3]}:2: ")
    assert written(tmp_path / "shared") == written(tmp_path / "one")
    assert len(written(tmp_path / "one")) == 6


def test_strict_writes_nothing_when_a_workers_input_fails(tmp_path: Path) -> None:
    paths = inputs(tmp_path / "in", [CSV, CSV, CSV, BAD])
    shared = refine(paths, tmp_path / "shared", "-j", "2", "--strict")
    assert shared.exit_code == 1
    assert shared.stderr.startswith(f"circlesub: error: {paths[3]}:2: ")
    assert shared.stderr.count("error") == 1
    assert written(tmp_path / "shared") == {}


def in_workers(monkeypatch: pytest.MonkeyPatch, act) -> None:
    """Make every worker (not the program, which does the first share) ``act()`` first."""
    refine_share = runner.refine_share

    def acting(share: range, *args: object) -> list[str]:
        if share.start > 0:
            act()
        return refine_share(share, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(runner, "refine_share", acting)


@FORKS
@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM])
def test_a_worker_that_dies_is_one_line_naming_its_inputs_and_nothing_is_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, signum: int
) -> None:
    in_workers(monkeypatch, lambda: os.kill(os.getpid(), signum))
    paths = inputs(tmp_path / "in", [CSV] * 4)
    shared = refine(paths, tmp_path / "shared", "-j", "2")
    assert shared.exit_code == 1
    assert one_error_line(shared) == (
        "circlesub: error: --jobs: a worker process ended before it answered (killed, or out "
        f"of memory?); nothing written; its share: {paths[2]}, {paths[3]}"
    )
    assert written(tmp_path / "shared") == {}


@FORKS
def test_a_stopped_worker_fails_the_run_instead_of_a_wait_forever(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(workers, "STOPPED_SECONDS", 0.2)
    monkeypatch.setattr(workers, "_LOOK_SECONDS", 0.05)
    in_workers(monkeypatch, lambda: os.kill(os.getpid(), signal.SIGSTOP))
    paths = inputs(tmp_path / "in", [CSV] * 4)
    shared = refine(paths, tmp_path / "shared", "-j", "2")
    assert shared.exit_code == 1
    line = one_error_line(shared)
    assert "has been stopped for 0.2 s; nothing written; its share was one of: " in line
    assert line.endswith(f"{paths[2]}, {paths[3]}")
    assert written(tmp_path / "shared") == {}


@FORKS
def test_workers_keep_an_ignored_hangup_ignored(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    paths = inputs(tmp_path / "in", [CSV, SHORT, CSV, CSV])
    one = refine(paths, tmp_path / "one")
    in_workers(monkeypatch, lambda: os.kill(os.getpid(), signal.SIGHUP))
    before = signal.signal(signal.SIGHUP, signal.SIG_IGN)  # as under nohup
    try:
        shared = refine(paths, tmp_path / "shared", "-j", "2")
    finally:
        signal.signal(signal.SIGHUP, before)
    assert shared.exit_code == 0, shared.output
    assert written(tmp_path / "shared") == written(tmp_path / "one")
    assert shared.stderr == one.stderr


@FORKS
def test_a_failed_fork_is_a_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def no_fork() -> int:
        raise BlockingIOError(errno.EAGAIN, os.strerror(errno.EAGAIN))

    monkeypatch.setattr(os, "fork", no_fork)
    paths = inputs(tmp_path / "in", [CSV] * 4)
    shared = refine(paths, tmp_path / "shared", "-j", "2")
    assert shared.exit_code == 1
    assert one_error_line(shared) == (
        "circlesub: error: --jobs: cannot start the workers: Resource temporarily "
        "unavailable; try fewer"
    )
    assert written(tmp_path / "shared") == {}


#: A program whose workers write their pid into the file named by argv[1], then sleep.
SLEEPING_WORKERS = """
import os, sys, time
from circlesub.jobs import runner
from circlesub.main import main

pids, refine_share = sys.argv.pop(1), runner.refine_share

def sleeping(share, *args):
    if share.start > 0:
        with open(pids, "a") as f:
            f.write(f"{os.getpid()}\\n")
        time.sleep(600)
    return refine_share(share, *args)

runner.refine_share = sleeping
main()
"""


@FORKS
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_workers_die_with_a_program_killed_by_sigkill(tmp_path: Path) -> None:
    paths = inputs(tmp_path / "in", [CSV] * 6)
    pids = tmp_path / "pids"
    (tmp_path / "out").mkdir()
    args = ["refine", *paths, "-o", f"{tmp_path}/out/", "-j", "3"]
    program = subprocess.Popen([sys.executable, "-c", SLEEPING_WORKERS, str(pids), *args])
    deadline = time.monotonic() + 60  # a bound on start-up, not a measurement
    while len(pids.read_text().split() if pids.exists() else []) < 2:
        assert time.monotonic() < deadline and program.poll() is None
        time.sleep(0.02)
    program.kill()
    program.wait()
    for pid in map(int, pids.read_text().split()):
        while _alive(pid):
            assert time.monotonic() < deadline, f"worker {pid} outlived its program"
            time.sleep(0.02)
    assert written(tmp_path / "out") == {}


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, whose parent has died, is being reaped: not)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as file:
            return file.read().rsplit(b")", 1)[1].split()[0] != b"Z"
    except FileNotFoundError:
        return False


@FORKS
def test_a_closed_stdout_does_not_stop_the_workers(tmp_path: Path) -> None:
    paths = inputs(tmp_path / "in", [CSV] * 4)
    (tmp_path / "out").mkdir()
    run = subprocess.run(
        [sys.executable, "-m", "circlesub", "refine", *paths, "-o", f"{tmp_path}/out/", "-j", "2"],
        preexec_fn=lambda: os.close(1),
        capture_output=False,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert (run.returncode, run.stderr) == (0, "")
    assert len(written(tmp_path / "out")) == 4


def test_each_process_may_have_its_share_of_the_memory(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(memory, "_meminfo_kib", lambda key: 1 << 20)  # 1 GiB available
    monkeypatch.setattr(memory, "_status_kib", lambda key: None)
    alone = memory.available()
    with memory.shared_by(4):
        assert memory.available() == alone // 4  # type: ignore[operator]
    assert memory.available() == alone
