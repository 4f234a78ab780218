"""cli.atomic: outputs appear all together or not at all, whatever interrupts the run."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import BinaryIO

import pytest

from circlesub import atomic
from circlesub.atomic import Terminated, atomic_outputs
from circlesub.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.startswith(".circlesub-"))


def umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def test_writes_every_kind_of_content(tmp_path: Path) -> None:
    def produce(file: BinaryIO) -> None:
        file.write(b"from ")
        file.write(b"callable\n")

    with atomic_outputs() as outputs:
        outputs.add(tmp_path / "a.txt", "text ä\n")
        outputs.add(str(tmp_path / "b.bin"), b"\x00\x01")
        outputs.add(tmp_path / "c.txt", produce)
    assert (tmp_path / "a.txt").read_bytes() == "text ä\n".encode()
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert (tmp_path / "c.txt").read_text() == "from callable\n"
    assert leftovers(tmp_path) == []


def test_permissions_new_and_existing(tmp_path: Path) -> None:
    old = tmp_path / "old.txt"
    old.write_text("old")
    old.chmod(0o640)
    with atomic_outputs() as outputs:
        outputs.add(old, "new")
        outputs.add(tmp_path / "fresh.txt", "new")
    assert stat.S_IMODE(old.stat().st_mode) == 0o640
    assert stat.S_IMODE((tmp_path / "fresh.txt").stat().st_mode) == 0o666 & ~umask()


def test_failure_midway_leaves_existing_files_untouched(tmp_path: Path) -> None:
    first, second = tmp_path / "first.svg", tmp_path / "second.csv"
    first.write_bytes(b"old first\n")
    seen: list[list[str]] = []

    def fail(file: BinaryIO) -> None:
        file.write(b"half a file")
        seen.append(leftovers(tmp_path))  # the first output's temporary exists now
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"), atomic_outputs() as outputs:
        outputs.add(first, "new first\n")
        outputs.add(second, fail)
    assert len(seen[0]) == 2  # both temporaries were there when it failed
    assert first.read_bytes() == b"old first\n"
    assert not second.exists()
    assert leftovers(tmp_path) == []


def test_exception_in_block_writes_nothing(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    target.write_text("keep")
    with pytest.raises(KeyboardInterrupt), atomic_outputs() as outputs:
        outputs.add(target, "new")
        raise KeyboardInterrupt
    assert target.read_text() == "keep"
    assert leftovers(tmp_path) == []


def test_both_or_neither_when_a_rename_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[str] = []
    real_replace = os.replace

    def replace(src: str, dst: str) -> None:
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(5, "Input/output error")
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace)
    with pytest.raises(atomic.CliError, match="Input/output error"), atomic_outputs() as out:
        out.add(tmp_path / "a", "a")
        out.add(tmp_path / "b", "b")
    assert leftovers(tmp_path) == []  # documented limit: "a" is in place, "b" is not
    assert not (tmp_path / "b").exists()


def test_stdout_written_last_and_only_on_success(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    written: list[tuple[bytes, bool]] = []
    monkeypatch.setattr(
        atomic, "_write_stdout", lambda data: written.append((data, (tmp_path / "f").exists()))
    )
    with atomic_outputs() as outputs:
        outputs.add("-", "to stdout\n")
        outputs.add(tmp_path / "f", "file")
    assert written == [(b"to stdout\n", True)]

    with pytest.raises(ZeroDivisionError), atomic_outputs() as outputs:
        outputs.add("-", "never\n")
        outputs.add(tmp_path / "g", lambda f: 1 / 0)
    assert len(written) == 1


def test_stdout_really_reaches_stdout(capfdbinary: pytest.CaptureFixture[bytes]) -> None:
    with atomic_outputs() as outputs:
        outputs.add("-", "one\n")
        outputs.add("-", b"two\n")
    assert capfdbinary.readouterr().out == b"one\ntwo\n"


def test_missing_directory(tmp_path: Path) -> None:
    missing = tmp_path / "nope"
    with atomic_outputs() as outputs, pytest.raises(ConfigError) as caught:
        outputs.add(missing / "out.svg", "x")
    assert caught.value.exit_code == 2
    assert caught.value.line() == f"circlesub: error: output directory does not exist: {missing}"


def test_permission_error_names_the_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(**kwargs: object) -> tuple[int, str]:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(atomic.tempfile, "mkstemp", refuse)
    target = tmp_path / "out.svg"
    with pytest.raises(ConfigError) as caught, atomic_outputs() as outputs:
        outputs.add(target, "x")
    assert caught.value.line() == (
        f"circlesub: error: {target}: cannot write output: permission denied"
    )
    assert "\n" not in caught.value.line()


def test_refused_targets(tmp_path: Path) -> None:
    with atomic_outputs() as outputs:
        with pytest.raises(ConfigError, match="is a directory"):
            outputs.add(tmp_path, "x")
        outputs.add(tmp_path / "a", "x")
        with pytest.raises(ConfigError, match="two outputs"):
            outputs.add(tmp_path / "." / "a", "y")
    assert (tmp_path / "a").read_text() == "x"


def test_symlink_followed(tmp_path: Path) -> None:
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    with atomic_outputs() as outputs:
        outputs.add(link, "new")
    assert link.is_symlink()
    assert real.read_text() == "new"


def test_signal_handlers_restored(tmp_path: Path) -> None:
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    with atomic_outputs() as outputs:
        assert signal.getsignal(signal.SIGTERM) is not before[0]
        outputs.add(tmp_path / "a", "x")
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


def test_sigterm_in_process_raises_terminated(tmp_path: Path) -> None:
    target = tmp_path / "a"
    target.write_text("old")

    def interrupted(file: BinaryIO) -> None:
        file.write(b"partial")
        os.kill(os.getpid(), signal.SIGTERM)

    with pytest.raises(Terminated) as caught, atomic_outputs() as outputs:
        outputs.add(target, interrupted)
    assert caught.value.code == 128 + signal.SIGTERM
    assert target.read_text() == "old"
    assert leftovers(tmp_path) == []


CHILD = textwrap.dedent(
    """
    import sys, time
    from circlesub.atomic import atomic_outputs

    target = sys.argv[1]

    def slow(file):
        file.write(b"partial new content")
        file.flush()
        print("ready", flush=True)
        time.sleep(60)

    with atomic_outputs() as outputs:
        outputs.add(target + ".first", "a complete first output")
        outputs.add(target, slow)
    """
)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_to_blocked_process(tmp_path: Path, signum: int) -> None:
    target = tmp_path / "out.svg"
    target.write_bytes(b"precious old content\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with subprocess.Popen(
        [sys.executable, "-c", CHILD, str(target)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        # SIGINT as in a terminal, even under a shell's `&` (which starts pytest with
        # SIGINT ignored, inherited by its children)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        env=env,
        cwd=tmp_path,
    ) as child:
        try:
            assert child.stdout is not None
            assert child.stdout.readline() == b"ready\n"
            assert len(leftovers(tmp_path)) == 2  # mid-write: both temporaries exist
            child.send_signal(signum)
            _, stderr = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
                child.communicate()
    if signum == signal.SIGTERM:
        assert child.returncode == 128 + signal.SIGTERM
    else:
        assert child.returncode != 0
        assert b"KeyboardInterrupt" in stderr
    assert target.read_bytes() == b"precious old content\n"
    assert not (tmp_path / "out.svg.first").exists()
    assert leftovers(tmp_path) == []
