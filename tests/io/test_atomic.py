"""circlesub.io.atomic: outputs appear all together or not at all, whatever interrupts the run."""

from __future__ import annotations

import os
import signal
import socket
import stat
import subprocess
import sys
import textwrap
import threading
from pathlib import Path
from typing import BinaryIO

import pytest

from circlesub.errors import CliError, ConfigError
from circlesub.io import atomic
from circlesub.io.atomic import Terminated, atomic_outputs

ROOT = Path(__file__).resolve().parents[2]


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


def test_pieces_are_written_whole_in_gathered_writes(
    tmp_path: Path, capfdbinary: pytest.CaptureFixture[bytes], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Small pieces are gathered into writes of about WRITE_BYTES, a large one is
    written alone (uncopied); to a file and to stdout, the bytes are the pieces'."""
    big = bytes(range(256)) * (atomic.WRITE_BYTES // 128)
    pieces = [b"<head>", memoryview(big)[3:], *[b"%d," % k for k in range(300_000)], b"\n"]
    sizes: list[int] = []
    real = atomic.Pieces.write_to

    def spy(self: atomic.Pieces, file: BinaryIO) -> None:
        class Counting:
            def write(self, data: bytes) -> int:
                sizes.append(len(data))
                return file.write(data)

        real(self, Counting())  # type: ignore[arg-type]

    expected = b"".join(pieces)
    with atomic_outputs() as outputs:
        outputs.add("-", atomic.Pieces(iter(pieces)))
    assert capfdbinary.readouterr().out == expected
    monkeypatch.setattr(atomic.Pieces, "write_to", spy)
    with atomic_outputs() as outputs:
        outputs.add(tmp_path / "p.bin", atomic.Pieces(iter(pieces)))
    assert (tmp_path / "p.bin").read_bytes() == expected
    assert sizes[:2] == [len(b"<head>"), len(big) - 3]  # the large piece alone
    assert all(n >= atomic.WRITE_BYTES for n in sizes[2:-1]) and len(sizes) < 10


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


def test_stdout_before_the_renames_and_only_on_success(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Stdout is written once every temporary file is ready, and before any rename."""
    written: list[tuple[bytes, bool, list[str]]] = []

    def record(data: bytes) -> None:
        written.append((data, (tmp_path / "f").exists(), leftovers(tmp_path)))

    monkeypatch.setattr(atomic, "_write_stdout", record)
    with atomic_outputs() as outputs:
        outputs.add("-", "to stdout\n")
        outputs.add(tmp_path / "f", "file")
    assert len(written) == 1
    data, renamed, temporaries = written[0]
    assert (data, renamed, len(temporaries)) == (b"to stdout\n", False, 1)
    assert (tmp_path / "f").read_text() == "file"

    with pytest.raises(ZeroDivisionError), atomic_outputs() as outputs:
        outputs.add("-", "never\n")
        outputs.add(tmp_path / "g", lambda f: 1 / 0)
    assert len(written) == 1


def test_stdout_failure_keeps_every_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """`-o - --curvature curv.csv > /dev/full`: the failure comes before the rename."""
    curv = tmp_path / "curv.csv"
    curv.write_text("old")

    def full(data: bytes) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic, "_write_stdout", full)
    with pytest.raises(atomic.CliError) as caught, atomic_outputs() as outputs:
        outputs.add("-", "svg")
        outputs.add(curv, "new")
    assert caught.value.line() == (
        "circlesub: error: <stdout>: cannot write output: No space left on device"
    )
    assert curv.read_text() == "old"
    assert leftovers(tmp_path) == []


def test_closed_stdout_is_an_error_not_a_crash(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "stdout", None)  # what Python sets when fd 1 is closed
    curv = tmp_path / "curv.csv"
    curv.write_text("old")
    with pytest.raises(atomic.CliError) as caught, atomic_outputs() as outputs:
        outputs.add("-", "svg")
        outputs.add(curv, "new")
    assert caught.value.line() == (
        "circlesub: error: <stdout>: cannot write output: stdout is closed"
    )
    assert curv.read_text() == "old"


def test_stdout_really_reaches_stdout(capfdbinary: pytest.CaptureFixture[bytes]) -> None:
    with atomic_outputs() as outputs:
        outputs.add("-", "one\n")
    assert capfdbinary.readouterr().out == b"one\n"


@pytest.mark.parametrize("second", ["-", "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"])
def test_stdout_twice_is_refused(second: str) -> None:
    with atomic_outputs() as outputs:
        outputs.add("-", "one\n")
        with pytest.raises(ConfigError, match="stdout is given for two outputs"):
            outputs.add(second, "two\n")


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc/self/fd")
@pytest.mark.parametrize("path", ["/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"])
def test_dev_stdout_means_stdout(path: str, tmp_path: Path) -> None:
    """`-o /dev/stdout >> log.txt` appends to the log instead of replacing it."""
    log = tmp_path / "log.txt"
    log.write_text("old line\n")
    script = f"""
        from circlesub.io.atomic import atomic_outputs
        with atomic_outputs() as out:
            out.add({path!r}, "new line\\n")
    """
    with log.open("ab") as append:
        run = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(script)],
            stdout=append,
            stderr=subprocess.PIPE,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            check=False,
        )
    assert run.returncode == 0, run.stderr
    assert log.read_text() == "old line\nnew line\n"
    assert atomic.classify(path).kind == "stdout"


def test_other_descriptors_are_written_in_place(tmp_path: Path) -> None:
    """`-o /dev/stderr 2>> log.txt` appends to the log too."""
    log = tmp_path / "log.txt"
    log.write_text("old\n")
    with log.open("ab") as append:
        fd = append.fileno()
        with atomic_outputs() as outputs:
            outputs.add(f"/dev/fd/{fd}", "new\n")
    assert log.read_text() == "old\nnew\n"
    assert not list(tmp_path.glob(".circlesub-*"))


def test_fifo_is_written_in_place(tmp_path: Path) -> None:
    """A FIFO's reader gets the output; the FIFO stays a FIFO."""
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    with atomic_outputs() as outputs:
        outputs.add(fifo, "through the pipe\n")
    reader.join(timeout=10)
    assert got == [b"through the pipe\n"]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_character_devices_are_written_in_place_never_replaced(tmp_path: Path) -> None:
    """/dev/null takes the output; /dev/full fails and the files are kept (even as root,
    where a rename would replace the device node)."""
    for device in ("/dev/null", "/dev/full"):
        if not stat.S_ISCHR(os.stat(device).st_mode):  # replaced by some other program
            pytest.skip(f"{device} is not a character device on this machine")
    assert atomic.classify("/dev/null").kind == "device"
    assert atomic.classify("/dev/full").kind == "device"
    with atomic_outputs() as outputs:
        outputs.add("/dev/null", "gone\n")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    kept = tmp_path / "kept.csv"
    kept.write_text("old")
    with pytest.raises(atomic.CliError) as caught, atomic_outputs() as outputs:
        outputs.add(kept, "new")
        outputs.add("/dev/full", "too much\n")
    assert caught.value.line() == (
        "circlesub: error: /dev/full: cannot write output: No space left on device"
    )
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    assert kept.read_text() == "old" and leftovers(tmp_path) == []


def test_sockets_and_stdin_are_refused(tmp_path: Path) -> None:
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(tmp_path / "sock"))
        with pytest.raises(ConfigError, match="output is a socket"):
            atomic.classify(tmp_path / "sock")
    with pytest.raises(ConfigError, match="stdin is not an output"):
        atomic.classify("/dev/stdin")


def test_dangling_symlink_names_where_it_points(tmp_path: Path) -> None:
    link = tmp_path / "out.svg"
    link.symlink_to(tmp_path / "gone" / "out.svg")
    with pytest.raises(ConfigError) as caught:
        atomic.classify(link)
    assert caught.value.line() == (
        f"circlesub: error: {link}: output is a symlink into a directory that does not "
        f"exist: {tmp_path / 'gone'}"
    )


def test_setuid_bits_are_not_carried(tmp_path: Path) -> None:
    target = tmp_path / "tool"
    target.write_text("old")
    target.chmod(0o6755)
    with atomic_outputs() as outputs:
        outputs.add(target, "new")
    assert stat.S_IMODE(target.stat().st_mode) == 0o755


def test_outputs_equal_to_inputs_are_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    source = tmp_path / "in.csv"
    source.write_text("x,y\n")
    (tmp_path / "hard.csv").hardlink_to(source)
    (tmp_path / "soft.csv").symlink_to(source)
    monkeypatch.chdir(tmp_path)
    for target in (source, tmp_path / "." / "in.csv", tmp_path / "hard.csv", "soft.csv"):
        with pytest.raises(ConfigError, match="output would overwrite the input"):
            atomic.check_not_inputs(["-", None, str(target)], [str(source)])
    atomic.check_not_inputs([str(tmp_path / "other.csv"), "-"], [str(source), "-"])


def test_missing_directory(tmp_path: Path) -> None:
    missing = tmp_path / "nope"
    with atomic_outputs() as outputs, pytest.raises(ConfigError) as caught:
        outputs.add(missing / "out.svg", "x")
    assert caught.value.exit_code == 2
    assert caught.value.line() == f"circlesub: error: output directory does not exist: {missing}"


def test_permission_error_names_the_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(directory: str) -> tuple[int, str]:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(atomic, "_make_temporary", refuse)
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
    from circlesub.io.atomic import atomic_outputs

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


@pytest.mark.parametrize(
    "signum", [signal.SIGTERM, signal.SIGINT, signal.SIGALRM, signal.SIGUSR1, signal.SIGUSR2]
)
def test_signal_to_blocked_process(tmp_path: Path, signum: int) -> None:
    """Also SIGALRM and SIGUSR1, which left 8-54 MB temporaries behind."""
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
    if signum != signal.SIGINT:
        assert child.returncode == 128 + signum
    else:
        assert child.returncode != 0
        assert b"KeyboardInterrupt" in stderr
    assert target.read_bytes() == b"precious old content\n"
    assert not (tmp_path / "out.svg.first").exists()
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("syncfs", ["libc", "none"])
def test_many_files_are_flushed_once_per_file_system(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, syncfs: str
) -> None:
    """Past SYNC_EACH_UP_TO files one syncfs flushes them all (or, without it, fsync
    each); every file is still in place with its content."""
    if syncfs == "none":
        monkeypatch.setattr(atomic, "_libc_syncfs", lambda: None)
    count = atomic.SYNC_EACH_UP_TO + 3
    with atomic_outputs() as out:
        for k in range(count):
            out.add(str(tmp_path / f"f{k}.txt"), f"file {k}\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"f{k}.txt" for k in range(count))
    assert (tmp_path / "f3.txt").read_text() == "file 3\n"


def test_a_failed_flush_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(atomic, "_libc_syncfs", lambda: lambda fd: -1)
    old = tmp_path / "f0.txt"
    old.write_text("old\n")
    with pytest.raises(CliError, match="cannot write output"), atomic_outputs() as out:
        for k in range(atomic.SYNC_EACH_UP_TO + 1):
            out.add(str(tmp_path / f"f{k}.txt"), "new\n")
    assert [p.name for p in tmp_path.iterdir()] == ["f0.txt"]
    assert old.read_text() == "old\n"


def test_stale_temporaries_are_removed_on_the_next_run(tmp_path: Path) -> None:
    """What a SIGKILL leaves is cleaned by the next run into the same directory: only
    circlesub's own names, only when stale (old, or old enough and its process gone)."""
    dead = 2**31 - 1  # beyond any pid_max: no such process
    now = 1_000_000_000.0

    def make(name: str, age: float) -> None:
        (tmp_path / name).write_bytes(b"partial")
        os.utime(tmp_path / name, (now - age, now - age))

    make(f".circlesub-{dead}-abcdefgh.tmp", 2 * atomic.DEAD_SECONDS)  # gone: removed
    make(f".circlesub-{dead}-fresh123.tmp", 1.0)  # may still be someone's: kept
    make(f".circlesub-{os.getppid()}-running1.tmp", 2 * atomic.DEAD_SECONDS)  # alive: kept
    make(f".circlesub-{os.getppid()}-ancient1.tmp", 2 * atomic.STALE_SECONDS)  # removed
    make(".circlesub-legacy12.tmp", 2 * atomic.STALE_SECONDS)  # older naming: removed
    make(".circlesub-legacy34.tmp", 2 * atomic.DEAD_SECONDS)  # not stale yet: kept
    make(f".circlesub-{dead}-abcdefgh.tmp.keep", 2 * atomic.STALE_SECONDS)  # not ours
    make("circlesub-abcdefgh.tmp", 2 * atomic.STALE_SECONDS)  # not ours
    (tmp_path / f".circlesub-{dead}-adirecto.tmp").mkdir()  # not a file

    removed = atomic.remove_stale_temporaries(str(tmp_path), now=now)
    assert sorted(removed) == sorted(
        [
            f".circlesub-{dead}-abcdefgh.tmp",
            f".circlesub-{os.getppid()}-ancient1.tmp",
            ".circlesub-legacy12.tmp",
        ]
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [
            f".circlesub-{dead}-fresh123.tmp",
            f".circlesub-{os.getppid()}-running1.tmp",
            ".circlesub-legacy34.tmp",
            f".circlesub-{dead}-abcdefgh.tmp.keep",
            "circlesub-abcdefgh.tmp",
            f".circlesub-{dead}-adirecto.tmp",
        ]
    )


def test_a_run_cleans_its_target_directory(tmp_path: Path) -> None:
    stale = tmp_path / ".circlesub-2147483647-abcdefgh.tmp"
    stale.write_bytes(b"x" * 1000)
    old = os.stat(stale).st_mtime - 2 * atomic.DEAD_SECONDS
    os.utime(stale, (old, old))
    with atomic_outputs() as outputs:
        outputs.add(tmp_path / "out.svg", "new")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.svg"]


def test_temporaries_carry_the_pid(tmp_path: Path) -> None:
    seen: list[str] = []

    def spy(file: BinaryIO) -> None:
        seen.extend(leftovers(tmp_path))
        file.write(b"x")

    with atomic_outputs() as outputs:
        outputs.add(tmp_path / "out.svg", spy)
    assert len(seen) == 1 and seen[0].startswith(f".circlesub-{os.getpid()}-")
    assert atomic._TEMP_NAME.fullmatch(seen[0])


def test_realpath_with_its_folder_cache_is_os_realpath(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Resolving each folder once per run gives os.path.realpath's answer for every kind
    of path: links to folders and to files, dangling links, '..' after a link, relative
    paths, trailing slashes, files not yet there."""
    (tmp_path / "real" / "deep").mkdir(parents=True)
    (tmp_path / "real" / "a.svg").write_text("x")
    (tmp_path / "dirlink").symlink_to(tmp_path / "real" / "deep")
    (tmp_path / "real" / "filelink.svg").symlink_to(tmp_path / "real" / "a.svg")
    (tmp_path / "real" / "dangling.svg").symlink_to(tmp_path / "nowhere" / "b.svg")
    (tmp_path / "real" / "relative.svg").symlink_to("deep/../a.svg")
    monkeypatch.chdir(tmp_path)
    paths = [
        "real/a.svg", "real/new.svg", "dirlink/x.svg", "dirlink/../a.svg", "dirlink/..",
        "real/filelink.svg", "real/dangling.svg", "real/relative.svg", "real/", ".", "",
        "a.svg", str(tmp_path / "dirlink" / "y.svg"), "real//a.svg", "./real/./a.svg",
    ]  # fmt: skip
    folders: dict[str, str] = {}
    for _ in range(2):  # the second time from the cache
        assert [atomic.realpath(p, folders) for p in paths] == [os.path.realpath(p) for p in paths]


# ------------------------------------------------------------------ symbolic links


def test_a_link_inside_an_output_folder_is_refused(tmp_path: Path) -> None:
    """A name made inside ``-o DIR/`` that is a link (here out of the folder) is named
    and refused, as ``install`` and ``rsync --safe-links`` refuse; the file it points
    to is untouched. Given as the path itself, the same link is followed."""
    (tmp_path / "victim").mkdir()
    victim = tmp_path / "victim" / "v.svg"
    victim.write_text("victim")
    (tmp_path / "d").mkdir()
    link = tmp_path / "d" / "a.svg"
    link.symlink_to("../victim/v.svg")
    with pytest.raises(ConfigError) as caught:
        atomic.check_targets([str(link)], {str(link)})
    line = caught.value.line()
    assert line.startswith(f"circlesub: error: {link}: output is a symbolic link (to ../victim")
    with pytest.raises(ConfigError, match="symbolic link"), atomic_outputs() as outputs:
        outputs.add(link, "new", in_folder=True)
    assert victim.read_text() == "victim"
    assert leftovers(tmp_path / "d") == []
    with atomic_outputs() as outputs:  # given: followed, the link kept
        outputs.add(link, "new")
    assert link.is_symlink() and victim.read_text() == "new"


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to plant another user's link")
def test_another_users_link_in_a_sticky_folder_is_not_followed(tmp_path: Path) -> None:
    """Linux's fs.protected_symlinks: in a world-writable sticky directory a link is
    followed only when owned by the follower or by the directory's owner. circlesub
    resolves the link and renames onto its target, which the kernel does not check,
    so it applies the rule itself."""
    victim = tmp_path / "root-owned.svg"
    victim.write_text("root's")
    sticky = tmp_path / "st"
    sticky.mkdir()
    sticky.chmod(0o1777)
    link = sticky / "out.svg"
    link.symlink_to("../root-owned.svg")
    os.lchown(link, 65534, 65534)  # planted by "nobody"
    with pytest.raises(ConfigError) as caught, atomic_outputs() as outputs:
        outputs.add(link, "new")
    assert caught.value.line().startswith(
        f"circlesub: error: {link}: output is a symbolic link (to ../root-owned.svg) in a "
        "world-writable sticky directory, owned by user 65534"
    )
    assert victim.read_text() == "root's"
    os.chown(sticky, 65534, 65534)  # the directory's owner's own link: followed
    with atomic_outputs() as outputs:
        outputs.add(link, "dir owner's")
    assert victim.read_text() == "dir owner's"
    os.chown(sticky, 0, 0)
    os.lchown(link, os.geteuid(), os.getegid())  # the caller's own link: followed
    with atomic_outputs() as outputs:
        outputs.add(link, "mine")
    assert victim.read_text() == "mine" and link.is_symlink()


def _planted_link(tmp_path: Path) -> Path:
    """``st/evil``: a link to the root-owned folder ``etc``, planted by "nobody" in the
    world-writable sticky folder ``st``."""
    (tmp_path / "etc").mkdir()
    sticky = tmp_path / "st"
    sticky.mkdir()
    sticky.chmod(0o1777)
    evil = sticky / "evil"
    evil.symlink_to(tmp_path / "etc")
    os.lchown(evil, 65534, 65534)
    return evil


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to plant another user's link")
def test_another_users_link_on_the_way_in_a_sticky_folder_is_not_followed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The kernel's rule holds for every link the path follows, not only its last name:
    ``st/evil/out.svg`` where ``st/evil`` is another user's link to a root-owned folder,
    and a given link whose target goes through such a link."""
    evil = _planted_link(tmp_path)
    victim = tmp_path / "etc" / "out.svg"
    victim.write_text("root's")
    monkeypatch.chdir(tmp_path)
    for given in ["st/evil/out.svg", tmp_path / "st" / "evil" / "new.svg"]:
        with pytest.raises(ConfigError) as caught, atomic_outputs() as outputs:
            outputs.add(given, "new")
        assert caught.value.line() == (
            f"circlesub: error: {given}: the output's path goes through a symbolic link, "
            f"{evil}, in a world-writable sticky directory, owned by user 65534, neither "
            "you nor the directory's owner; not followed (as the kernel's "
            "fs.protected_symlinks would not)"
        )
    mine = tmp_path / "mine.svg"
    mine.symlink_to("st/evil/out.svg")  # the caller's link, through the other's
    with pytest.raises(ConfigError, match="goes through a symbolic link"):
        atomic.check_targets([str(mine)])
    assert victim.read_text() == "root's" and sorted(os.listdir(tmp_path / "etc")) == ["out.svg"]
    os.lchown(evil, 0, 0)  # the caller's own link on the way: followed
    with atomic_outputs() as outputs:
        outputs.add("st/evil/out.svg", "mine")
    assert victim.read_text() == "mine"


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to plant another user's link")
def test_a_folder_to_be_made_through_another_users_link_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``-o st/evil/new/``: ``mkdir -p`` would follow ``st/evil`` (another user's link in
    a sticky folder) and make ``new`` where it points. Refused before anything is read,
    as a file on that path is; nothing made."""
    from click.testing import CliRunner

    from circlesub.main import cli

    evil = _planted_link(tmp_path)
    (tmp_path / "in.csv").write_text("x,y\n0,0\n1,1\n2,0\n")
    monkeypatch.chdir(tmp_path)
    got = CliRunner().invoke(cli, ["refine", "in.csv", "-o", "st/evil/new/"])
    assert got.exit_code == 2
    assert got.stderr.splitlines() == [
        f"circlesub: error: st/evil/new/: the output's path goes through a symbolic link, "
        f"{evil}, in a world-writable sticky directory, owned by user 65534, neither you "
        "nor the directory's owner; not followed (as the kernel's fs.protected_symlinks "
        "would not)"
    ]
    assert os.listdir(tmp_path / "etc") == []
    os.lchown(evil, 0, 0)  # the caller's own link on the way: followed
    got = CliRunner().invoke(cli, ["refine", "in.csv", "-o", "st/evil/new/"])
    assert got.exit_code == 0, got.output
    assert os.listdir(tmp_path / "etc" / "new") == ["in.svg"]


def test_a_fifo_replaced_by_a_link_is_not_written_through(tmp_path: Path) -> None:
    """A FIFO (or device) is opened in place with O_NOFOLLOW when the path was not
    given as a link: one swapped for a link after the check does not get the bytes
    written into the file it points to."""
    victim = tmp_path / "victim.txt"
    victim.write_text("victim")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(CliError) as caught, atomic_outputs() as outputs:
        outputs.add(fifo, "new")
        fifo.unlink()
        fifo.symlink_to(victim)
    assert caught.value.line() == (
        f"circlesub: error: {fifo}: cannot write output: it became a symbolic link; not followed"
    )
    assert victim.read_text() == "victim"


def test_a_link_given_to_a_device_is_followed(tmp_path: Path) -> None:
    link = tmp_path / "null"
    link.symlink_to(os.devnull)
    with atomic_outputs() as outputs:
        outputs.add(link, "gone")
    assert link.is_symlink()


def test_an_empty_path_is_refused_by_name() -> None:
    with pytest.raises(ConfigError) as caught:
        atomic.classify("")
    assert caught.value.line() == (
        "circlesub: error: '': the output path is empty (give a file, DIR/ or - for stdout)"
    )


# ------------------------------------------------------------------ concurrent runs


def locked_by_another(directory: Path) -> bool:
    """Whether some other open description holds an flock on ``directory``."""
    import fcntl

    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


def test_the_renames_happen_under_a_lock_on_each_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Each rename is made while the output directories are flock'ed (a second run
    would wait there), and the locks are gone after."""
    folders = [tmp_path / "b", tmp_path / "a"]
    for folder in folders:
        folder.mkdir()
    seen: list[tuple[str, bool, bool]] = []
    real = os.replace

    def replace(src: str, dst: str) -> None:
        seen.append((os.path.basename(dst), *map(locked_by_another, folders)))
        real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with atomic_outputs() as outputs:
        outputs.add(folders[0] / "x.svg", "x")
        outputs.add(folders[1] / "y.csv", "y")
        outputs.add("-", "")  # a stream takes no lock
    assert seen == [("x.svg", True, True), ("y.csv", True, True)]
    assert not any(map(locked_by_another, folders))


def test_one_directory_under_two_names_is_locked_once(tmp_path: Path) -> None:
    """Two names of one directory (as a bind mount gives) are one lock: a second flock
    from the same run on another descriptor would wait on the first for ever."""
    done = threading.Event()

    def lock() -> None:
        with atomic._locked([str(tmp_path), f"{tmp_path}/."]):
            assert locked_by_another(tmp_path)
        done.set()

    threading.Thread(target=lock, daemon=True).start()
    assert done.wait(30), "the run waits on its own lock"
