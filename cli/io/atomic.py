"""All-or-nothing output files: nothing is replaced unless every output was written.

::

    with atomic_outputs() as outputs:
        outputs.add("out.svg", svg_text)  # str (UTF-8), bytes,
        outputs.add("-", csv_text)  # "-" is stdout
        outputs.add("big.csv", lambda f: f.write(data))  # or a callable(binary file)
        outputs.add("huge.csv", Pieces(chunks))  # or pieces of bytes, written as they come
    # here: every file is in place, stdout written

Targets come in two kinds:

- *files* (a regular file, or nothing yet at the path): written to a temporary file in
  the target's directory (``.circlesub-PID-XXXXXXXX.tmp``, so the rename cannot cross
  file systems), flushed and fsynced, then renamed over the target with
  :func:`os.replace`;
- *streams*, written in place because they cannot be renamed over: stdout (``-``, and
  ``/dev/stdout``, ``/dev/fd/1``, ``/proc/self/fd/1``, which mean the same), another
  open descriptor (``/dev/stderr``, ``/dev/fd/N``: written to descriptor N as the shell
  set it up, so ``2>> log`` appends), and an existing character device or FIFO
  (``/dev/null``, a named pipe: opened for writing, never replaced; a FIFO's open waits
  for a reader, as the shell's ``>`` does). A block device, a socket or a directory is
  refused. Two outputs on one stream are refused (they would be
  mixed).

The order on leaving the block normally: (1) every stream's content is rendered in
memory; (2) every file's temporary is written and fsynced; (3) the streams are written,
in the order they were added; (4) only when every stream took all its bytes are the
temporaries renamed over their targets, and then the directories fsynced. So a stream
that fails (stdout closed or full, a broken pipe) leaves every file untouched. What a
stream received cannot be taken back: a stream written before the failing one has all of
its output, the failing one part of it.

If anything fails -- an exception in the block or in a content callable, a write error,
``KeyboardInterrupt`` (SIGINT), SIGTERM, SIGHUP, SIGALRM, SIGUSR1 or SIGUSR2 -- every
temporary file is removed and the existing files are left byte-for-byte untouched.
While the context is active it installs handlers that turn SIGTERM and SIGHUP (and
SIGALRM, SIGUSR1 and SIGUSR2 unless the program has handlers of its own) into
:class:`Terminated` (a ``SystemExit`` with code ``128 + signal``, so ``finally`` blocks
run) and restores the previous handlers on exit; signals that were ignored (``nohup``)
stay ignored.  During the short critical sections (creating a temporary file and
recording it, the renames, the clean-up, the imports the commit needs) signals are
deferred and raised right after. Callers import what their outputs' contents need
before the block (the jobs render every output first): an exception raised by a
signal inside an import can be lost ("Exception ignored ...") or turned into another
error.

Concurrent runs: the renames of one commit happen under an exclusive advisory lock
(:func:`fcntl.flock`) on each output directory, taken in the order of the directories'
(device, inode), each once (two runs cannot deadlock, nor one on a directory it names
twice), and held until the last rename and directory fsync.  Runs writing the same
files are serialised, not refused: each commits whole, the last one's set of outputs is
what stays, never ``out.svg`` of one run beside ``curv.csv`` of another.  Only the
commit waits (rendering and the temporaries are written in parallel); streams take no
lock; a directory that cannot be opened or locked (no read permission, a file system
without ``flock``) is written unlocked, as before; the lock is advisory, so other
programs writing there are not held back.

Limits: each rename is atomic, the set of renames is not -- should a rename itself fail
(very unlikely once the temporaries exist in the same directory), the outputs already
renamed stay and the rest keep their old contents.  Deferral works from the main thread
(Python runs signal handlers there); elsewhere no handlers are installed.

What a kill that cannot be caught (SIGKILL, the OOM killer, a power cut, or a signal
outside those above whose default action ends the process, such as SIGVTALRM) can
leave: while temporaries are written, a ``.circlesub-PID-XXXXXXXX.tmp`` beside a target
(the targets untouched); between two renames, some targets new and the others old
(``out.svg`` new beside an old ``curv.csv``); during a stream, part of that stream's
output.  A later run writing into the same directory removes the temporaries of
circlesub's own naming that are stale: unchanged for :data:`STALE_SECONDS`, or unchanged
for :data:`DEAD_SECONDS` and left by a process id that no longer runs on this machine.

Checking (``atomic_outputs(Check(...))``, for ``--check`` and ``--diff``): nothing is
written and no temporary made; on leaving the block normally every output is compared
with the file at its path (:mod:`circlesub.io.check`), and only files can be outputs.

Permissions: a new file gets ``0o666 & ~umask``, as ``open()`` would give it (the
temporary is created ``0o600``, as by ``mkstemp``, hence a ``chmod``); an existing
target keeps its ``rwx`` bits, not its setuid, setgid or sticky bits (as a write by
another user would clear them), nor its owner or group.

Symbolic links: nothing is written through a link that was not given as the output
path itself.  A path given that is a link is followed (the file it points to is
replaced, the link stays), except in a world-writable sticky directory (``/tmp``) when
the link belongs to neither this user nor the directory's owner: refused, the rule of
Linux's ``fs.protected_symlinks``, which ``open()`` would apply but a rename onto the
resolved path does not; the rule is applied to every link the path follows (a folder on
the way, ``/tmp/x/out.svg`` with ``/tmp/x`` such a link, is refused alike).  A name
circlesub makes inside an output directory (``-o DIR/`` and the input's name,
``add(..., in_folder=True)``) that is a link is refused, naming it, as ``install`` and
``rsync --safe-links`` refuse.  Temporaries are made by ``mkstemp`` (``O_EXCL``) and
renamed onto a name, which replaces a link put there since rather than following it; a
character device or FIFO is opened with ``O_NOFOLLOW`` unless its path was given as a
link.
"""

from __future__ import annotations

import array
import contextlib
import ctypes
import errno
import fcntl
import functools
import io
import os
import re
import select
import signal
import stat
import sys
import tempfile
import termios
import threading
import time
from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from dataclasses import dataclass
from types import FrameType, TracebackType
from typing import BinaryIO, Protocol

from circlesub.errors import BrokenPipe, CliError, ConfigError, Terminated, cut, shown

STDOUT = "-"
STDOUT_NAME = "<stdout>"
TEMP_PREFIX = ".circlesub-"
TEMP_SUFFIX = ".tmp"
#: A temporary file of circlesub's naming unchanged this long is abandoned.
STALE_SECONDS = 24 * 3600
#: ... and this long, when the process that made it no longer runs.
DEAD_SECONDS = 60
# Ours: ".circlesub-PID-" + mkstemp's 8 characters (older versions: no PID).
_TEMP_NAME = re.compile(r"\.circlesub-(?:(\d{1,10})-)?[a-z0-9_]{8}\.tmp")
# Paths that name an open descriptor rather than a file.
_FD_PATH = re.compile(r"/(?:dev/fd|proc/self/fd)/(\d{1,6})")
_STD_PATHS = {"/dev/stdin": 0, "/dev/stdout": 1, "/dev/stderr": 2}

# SIGINT, SIGTERM and SIGHUP always; the others whose default action ends the process at
# once (``timeout -s ALRM``, ``kill -USR1``) while they have that default.
_ALWAYS = {signal.SIGINT, signal.SIGTERM, *[getattr(signal, "SIGHUP", signal.SIGTERM)]}
CAUGHT = [
    getattr(signal, name)
    for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGALRM", "SIGUSR1", "SIGUSR2")
    if hasattr(signal, name)
]


class Pieces:
    """Content given in pieces of bytes (an iterable, taken once per write): written
    as they come, small ones gathered into writes of about :data:`WRITE_BYTES`, so a
    large output is never joined into one buffer, and a lazy one (a writer's chunks
    formatted on demand) never held whole in memory."""

    def __init__(self, pieces: Iterable[bytes | memoryview]) -> None:
        self.pieces = pieces

    def write_to(self, file: BinaryIO) -> None:
        gathered: list[bytes | memoryview] = []
        size = 0
        for piece in self.pieces:
            if len(piece) >= WRITE_BYTES:  # large enough alone: not copied into a join
                if gathered:
                    file.write(b"".join(gathered))
                    gathered, size = [], 0
                file.write(piece)
                continue
            gathered.append(piece)
            size += len(piece)
            if size >= WRITE_BYTES:
                file.write(b"".join(gathered))
                gathered, size = [], 0
        if gathered:
            file.write(b"".join(gathered))


#: Bytes gathered into one write by :class:`Pieces`.
WRITE_BYTES = 1 << 20

Content = str | bytes | Pieces | Callable[[BinaryIO], object]
"""What an output holds: text (written as UTF-8), bytes, :class:`Pieces`, or a callable
writing into a binary file object."""


@dataclass(frozen=True)
class Target:
    """Where an output goes: ``kind`` is ``file`` (replaced by a rename), ``stdout``,
    ``fd`` (descriptor ``fd``) or ``device`` (a character device or FIFO at ``path``,
    written in place)."""

    kind: str
    path: str  # the file replaced or written (symlinks followed); STDOUT for stdout
    fd: int = -1
    link: bool = False  # the path was given as a symbolic link (then followed)


@dataclass
class _Output:
    shown: str  # the path as given, for messages
    target: Target
    content: Content

    @property
    def path(self) -> str:
        return self.target.path


def _current_umask() -> int:
    """The process umask, read without changing it where the system allows."""
    try:
        with open("/proc/self/status", "rb") as status:  # bytes: no codec to look up
            for line in status:
                if line.startswith(b"Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # no getter elsewhere: set and restore
    os.umask(mask)
    return mask


def write_content(file: BinaryIO, content: Content) -> None:
    """Write ``content`` into the binary file ``file``."""
    if isinstance(content, str):
        file.write(content.encode("utf-8"))
    elif isinstance(content, bytes | bytearray | memoryview):
        file.write(content)
    elif isinstance(content, Pieces):
        content.write_to(file)
    else:
        content(file)


def rendered(content: Content) -> bytes:
    """An output's content as the bytes it writes."""
    if isinstance(content, bytes):
        return content
    buffer = io.BytesIO()
    write_content(buffer, content)
    return buffer.getvalue()


class Comparison(Protocol):
    """What :func:`atomic_outputs` hands the outputs to instead of writing them
    (``--check``: :class:`circlesub.io.check.Check`)."""

    def compare(self, outputs: Sequence[tuple[str, str, Content]]) -> None:
        """Compare each ``(path, path as given, content)`` with the file there."""

    def finish(self) -> None:
        """The verdict, once every output was compared."""


class AtomicOutputs:
    """Outputs registered with :meth:`add`, written all or nothing on a clean exit.

    Use through :func:`atomic_outputs`; see the module docstring. With ``check``
    (``--check``, ``--diff``), nothing is written: the outputs are compared with the
    files at their paths (:mod:`circlesub.io.check`).
    """

    def __init__(self, check: Comparison | None = None) -> None:
        self._check = check
        self._outputs: list[_Output] = []
        self._targets: set[str] = set()
        self._folders: dict[str, str] = {}  # realpath's, for this run's outputs
        self._old_handlers: dict[int, signal._HANDLER] = {}
        self._critical = 0
        self._pending: int | None = None
        self._done = False
        self._raising = False

    # ------------------------------------------------------------------ registering

    def add(
        self, path: str | os.PathLike[str], content: Content, *, in_folder: bool = False
    ) -> None:
        """Register one output: a file path or ``"-"`` (stdout), and its content.

        ``in_folder``: the path's name was made by circlesub inside an output directory
        (``-o DIR/``), not given; a symbolic link there is refused (:func:`classify`).

        Raises
        ------
        ConfigError
            If the output directory does not exist, the path is a directory, a block
            device, a socket or a link refused (:func:`classify`), or the same file is
            given twice (checked now, before any work is done).
        """
        if self._done:
            raise RuntimeError("outputs were already written")
        given = os.fspath(path)
        target = classify(given, self._folders, in_folder=in_folder)
        if self._check is not None:
            refuse_stream(given, target)
        _refuse_twice(target, given, self._targets)
        self._outputs.append(_Output(given, target, content))

    # ------------------------------------------------------------------ context

    def __enter__(self) -> AtomicOutputs:
        self._install_handlers()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        try:
            if exc_type is None:
                self._commit()
        finally:
            self._done = True
            self._restore_handlers()

    # ------------------------------------------------------------------ signals

    def _install_handlers(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for signum in CAUGHT:
            old = signal.getsignal(signum)
            if old is signal.SIG_IGN:
                continue  # nohup and friends: keep ignoring
            if signum == signal.SIGINT and old not in (signal.default_int_handler, signal.SIG_DFL):
                continue  # someone else's SIGINT handling: leave it alone
            if signum not in _ALWAYS and old is not signal.SIG_DFL:
                continue  # a handler of the program's own: leave it alone
            self._old_handlers[signum] = old
            signal.signal(signum, self._on_signal)

    def _restore_handlers(self) -> None:
        for signum, old in self._old_handlers.items():
            signal.signal(signum, old)
        self._old_handlers.clear()

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        if self._critical:
            self._pending = signum  # raised when the critical section ends
            return
        if self._raising:
            return  # a second signal while the first one's exception unwinds the block
        self._raise_for(signum)

    def _raise_for(self, signum: int) -> None:
        self._raising = True
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(signum)

    @contextlib.contextmanager
    def _deferred_signals(self) -> Iterator[None]:
        """A section no signal interrupts: a signal arriving in it is raised at its end."""
        self._critical += 1
        try:
            yield
        finally:
            self._critical -= 1
            if not self._critical and self._pending is not None:
                signum, self._pending = self._pending, None
                self._raise_for(signum)

    # ------------------------------------------------------------------ writing

    def finish_check(self) -> None:
        """With a check: its verdict (a summary line, or
        :class:`~circlesub.errors.OutputsDiffer`); without one, nothing.

        Call it after the block, once the caller's own errors have been raised.
        """
        if self._check is not None and self._done:
            self._check.finish()

    def _commit(self) -> None:
        if self._check is not None:  # compare, write nothing
            self._check.compare([(o.path, o.shown, o.content) for o in self._outputs])
            return
        files = [o for o in self._outputs if o.target.kind == "file"]
        streams = [(o, rendered(o.content)) for o in self._outputs if o.target.kind != "file"]
        temps: dict[int, str] = {}  # output number -> its temporary file, until renamed
        try:
            for directory in sorted({os.path.dirname(o.path) for o in files}):
                remove_stale_temporaries(directory)
            mode_new = 0o666 & ~_current_umask()
            each = len(files) <= SYNC_EACH_UP_TO
            for k, output in enumerate(files):
                self._write_temporary(output, mode_new, temps, k, sync=each)
            if not each:
                try:
                    _sync_file_systems(list(temps.values()))
                except OSError as error:
                    raise _os_error(error, files[0]) from error
            for output, data in streams:  # before any rename: a failure here keeps the files
                if output.target.kind == "device":
                    _write_device(output, data)
                else:
                    _write_stream(output, data)
            directories = sorted({os.path.dirname(o.path) for o in files})
            with _locked(directories), self._deferred_signals():
                for k, output in enumerate(files):
                    try:
                        os.replace(temps[k], output.path)
                    except OSError as error:
                        raise _os_error(error, output) from error
                    del temps[k]
                for directory in directories:
                    _fsync_directory(directory)
        finally:
            with self._deferred_signals():
                for temp in temps.values():
                    with contextlib.suppress(OSError):
                        os.unlink(temp)

    def _write_temporary(
        self, output: _Output, mode_new: int, temps: dict[int, str], k: int, sync: bool = True
    ) -> None:
        """Write ``output`` to a new temporary file beside it, recorded in ``temps[k]``.

        ``sync=False`` leaves the fsync to the caller (:func:`_sync_file_systems`).
        """
        try:
            with self._deferred_signals():  # no gap between creating and recording it
                fd, temps[k] = _make_temporary(os.path.dirname(output.path))
            with os.fdopen(fd, "wb") as file:
                write_content(file, output.content)
                file.flush()
                if sync:
                    os.fsync(file.fileno())
            try:  # not through a link put there since (nor setuid, setgid, sticky)
                info = os.stat(output.path, follow_symlinks=False)
                mode = mode_new if stat.S_ISLNK(info.st_mode) else info.st_mode & 0o777
            except FileNotFoundError:
                mode = mode_new
            os.chmod(temps[k], mode)
        except OSError as error:
            raise _os_error(error, output) from error


def _make_temporary(directory: str) -> tuple[int, str]:
    """A new ``.circlesub-PID-XXXXXXXX.tmp`` in ``directory`` (mode 0o600, created by this
    call only, never through a link: :func:`tempfile.mkstemp`): its descriptor and
    absolute path."""
    fd, path = tempfile.mkstemp(TEMP_SUFFIX, f"{TEMP_PREFIX}{os.getpid()}-", directory)
    return fd, os.path.abspath(path)


#: Up to this many files are fsynced one by one; more are flushed with one ``syncfs``
#: per file system (1,000 small files: about 3x faster than 1,000 fsyncs).
SYNC_EACH_UP_TO = 8


def _sync_file_systems(paths: list[str]) -> None:
    """Flush ``paths`` to disk: one Linux ``syncfs`` per file system, else fsync each."""
    syncfs = _libc_syncfs()
    done: set[int] = set()
    for path in paths:
        fd = os.open(path, os.O_RDONLY)
        try:
            device = os.fstat(fd).st_dev
            if syncfs is None:
                os.fsync(fd)
            elif device not in done:
                if syncfs(fd) != 0:
                    error = ctypes.get_errno()
                    raise OSError(error, os.strerror(error), path)
                done.add(device)
        finally:
            os.close(fd)


@functools.cache
def _libc_syncfs() -> Callable[[int], int] | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        syncfs: Callable[[int], int] = ctypes.CDLL(None, use_errno=True).syncfs
        return syncfs
    except (OSError, AttributeError):
        return None


def remove_stale_temporaries(directory: str, now: float | None = None) -> list[str]:
    """Remove the stale temporary files of circlesub's naming in ``directory``.

    Only names ``.circlesub-[PID-]XXXXXXXX.tmp`` that are regular files are looked at;
    one is stale when unchanged for :data:`STALE_SECONDS`, or for :data:`DEAD_SECONDS`
    when process PID no longer runs. Failures are ignored (another user's file, a
    read-only directory).

    Returns
    -------
    list of str
        The names removed.
    """
    now = time.time() if now is None else now
    removed: list[str] = []
    try:
        entries = list(os.scandir(directory or "."))
    except OSError:
        return removed
    for entry in entries:
        if not entry.name.startswith(TEMP_PREFIX):
            continue
        match = _TEMP_NAME.fullmatch(entry.name)
        if match is None:
            continue
        try:
            info = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        if not stat.S_ISREG(info.st_mode):
            continue
        age = now - info.st_mtime
        pid = match.group(1)
        dead = pid is not None and int(pid) != os.getpid() and not _running(int(pid))
        if age >= STALE_SECONDS or (dead and age >= DEAD_SECONDS):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(entry.name)
    return removed


def _running(pid: int) -> bool:
    """Whether a process ``pid`` runs on this machine (another user's counts)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):  # none, or beyond any process id
        return False
    except OSError:
        return True  # exists (not ours), or cannot tell: keep its files
    return True


def _descriptor(given: str) -> int | None:
    """The descriptor a path such as ``/dev/stdout`` or ``/dev/fd/3`` names, else None.

    The path's own symlinks are followed until one lands on such a name, so a link to
    ``/dev/stdout`` counts too.
    """
    path = os.path.abspath(given)
    for _ in range(40):  # the kernel's own limit on a chain of links
        if path in _STD_PATHS:
            return _STD_PATHS[path]
        match = _FD_PATH.fullmatch(path)
        if match is not None:
            return int(match.group(1))
        try:
            link = os.readlink(path)
        except OSError:
            return None
        path = os.path.normpath(os.path.join(os.path.dirname(path), link))
    return None


def realpath(path: str, folders: dict[str, str] | None = None) -> str:
    """:func:`os.path.realpath`; with ``folders``, each folder's own resolved once and
    kept there (many outputs of one run in one folder: a link test each, instead of a
    test of every part of every path). The same result: only the last name is joined
    to the resolved folder, and it is resolved again if it is a link."""
    if folders is None:
        return os.path.realpath(path)
    head, name = os.path.split(path)
    if name in ("", ".", ".."):
        return os.path.realpath(path)
    real_head = folders.get(head)
    if real_head is None:
        real_head = folders[head] = os.path.realpath(head)
    joined = os.path.join(real_head, name)
    return os.path.realpath(joined) if os.path.islink(joined) else joined


def classify(
    path: str | os.PathLike[str],
    folders: dict[str, str] | None = None,
    *,
    in_folder: bool = False,
) -> Target:
    """Where an output at ``path`` goes (see the module docstring), checked.

    ``in_folder``: the name was made inside an output directory (``-o DIR/`` and the
    input's name), not given; a symbolic link there is refused. A link given as the
    path itself is followed, unless it lies in a world-writable sticky directory and
    belongs to neither this user nor the directory's owner (the rule of Linux's
    ``fs.protected_symlinks``, which a rename onto the resolved path would bypass).

    Raises
    ------
    ConfigError
        If the path is empty, the output directory does not exist, the path is a
        directory, a block device, a socket, stdin, or a link refused as above.

    ``folders`` is :func:`realpath`'s cache.
    """
    given = os.fspath(path)
    if given == STDOUT:
        return Target("stdout", STDOUT)
    if given == "":
        raise ConfigError("the output path is empty (give a file, DIR/ or - for stdout)", "''")
    link = os.path.islink(given)
    if link:
        _refuse_link(given, in_folder)
    _refuse_protected_links(given, link, folders)
    fd = _descriptor(given)
    if fd == 1:
        return Target("stdout", STDOUT)
    if fd == 0:
        raise ConfigError("stdin is not an output", where=shown(given))
    if fd is not None:
        try:
            os.fstat(fd)
        except OSError:
            raise ConfigError(f"descriptor {fd} is not open", where=shown(given)) from None
        return Target("fd", f"/dev/fd/{fd}", fd)
    real = realpath(given, folders)  # follows symlinks, also to files not yet there
    try:
        mode = os.stat(real).st_mode
    except OSError:
        mode = None
    if mode is None:
        if not os.path.isdir(os.path.dirname(real)):
            directory = os.path.dirname(given) or "."
            if os.path.islink(given):  # a dangling link: say where it points
                raise ConfigError(
                    f"output is a symlink into a directory that does not exist: "
                    f"{shown(os.path.dirname(real))}",
                    where=shown(given),
                )
            raise ConfigError(f"output directory does not exist: {shown(directory)}")
        return Target("file", real, link=link)
    if stat.S_ISDIR(mode):
        raise ConfigError("output is a directory", where=shown(given))
    if stat.S_ISREG(mode):
        return Target("file", real, link=link)
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        return Target("device", real, link=link)
    what = "a block device" if stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else None
    raise ConfigError(
        f"output is {what or 'not a file'}; circlesub writes files, character devices "
        "and FIFOs only",
        where=shown(given),
    )


def _refuse_link(given: str, in_folder: bool) -> None:
    """Refuse the symbolic link ``given`` as an output made inside an output directory
    (``in_folder``): it is not followed there (:func:`classify`)."""
    if in_folder:
        raise ConfigError(
            f"output is a symbolic link{_link_to(given)}; circlesub does not write through "
            "a link inside an output directory (remove it, or give the link itself as the "
            "output)",
            where=shown(given),
        )


def _link_to(path: str) -> str:
    try:
        return f" (to {shown(cut(os.readlink(path)))})"
    except OSError:
        return ""


# Key prefix, in classify's ``folders``, of a folder whose path was walked for links that
# must not be followed (a NUL is in no path, so no folder of realpath's is mistaken).
_WALKED = "\0"


def _refuse_protected_links(given: str, link: bool, folders: dict[str, str] | None) -> None:
    """Refuse an output whose path follows a symbolic link that Linux's
    ``fs.protected_symlinks`` forbids following (:func:`_protected_link`): the folder's
    path once per folder (``folders``), the whole path when it is itself a link."""
    head = os.path.dirname(given)
    found = None
    if folders is None or _WALKED + head not in folders:
        found = _protected_link(head or ".")
        if found is None and folders is not None:
            folders[_WALKED + head] = ""
    if found is None and link:
        found = _protected_link(given)
    if found is None:
        return
    path, owner = found
    why = (
        f"in a world-writable sticky directory, owned by user {owner}, neither you nor the "
        "directory's owner; not followed (as the kernel's fs.protected_symlinks would not)"
    )
    if link and path == _walk_start(given):
        raise ConfigError(f"output is a symbolic link{_link_to(given)} {why}", shown(given))
    raise ConfigError(
        f"the output's path goes through a symbolic link, {shown(path)}, {why}",
        shown(given),
    )


def _walk_start(path: str) -> str:
    """``path`` made absolute without resolving ``..`` (the kernel's walk does that
    after the links before it)."""
    return path if os.path.isabs(path) else os.path.join(os.getcwd(), path)


def _protected_link(path: str) -> tuple[str, int] | None:
    """The first symbolic link that resolving ``path`` follows (part by part, as the
    kernel does) lying in a world-writable sticky directory and owned by neither this
    user nor that directory's owner: the links ``fs.protected_symlinks`` does not let
    ``open()`` follow, and that a rename onto the resolved path would. With its owner;
    None when there is none (or the rest of the path does not exist yet)."""
    me = os.geteuid()
    pending = list(reversed(_walk_start(path).split("/")))
    current, hops = "/", 0
    while pending:
        name = pending.pop()
        if name in ("", "."):
            continue
        if name == "..":
            current = os.path.dirname(current)
            continue
        candidate = os.path.join(current, name)
        try:
            info = os.lstat(candidate)
        except OSError:
            return None  # not there (yet): nothing further is followed
        if not stat.S_ISLNK(info.st_mode):
            current = candidate
            continue
        hops += 1
        if hops > 40:  # the kernel's limit: the open would fail (ELOOP) anyway
            return None
        if info.st_uid != me:
            try:
                folder = os.stat(current)
            except OSError:
                return None
            sticky = folder.st_mode & stat.S_ISVTX and folder.st_mode & stat.S_IWOTH
            if sticky and info.st_uid != folder.st_uid:
                return candidate, info.st_uid
        try:
            target = os.readlink(candidate)
        except OSError:
            return None
        if target.startswith("/"):
            current = "/"
        pending.extend(reversed(target.split("/")))
    return None


def _refuse_twice(target: Target, given: str, seen: set[str]) -> None:
    key = target.path
    if key in seen:
        if target.kind == "stdout":
            raise ConfigError("stdout is given for two outputs (they would be mixed)", given)
        raise ConfigError("the same file is given for two outputs", where=shown(given))
    seen.add(key)


def refuse_stream(given: str, target: Target, flag: str | None = None) -> None:
    """Refuse an output that is not a file (``target``: its
    :func:`circlesub.io.atomic.classify`): only files can be compared.

    Raises
    ------
    ConfigError
        ``--output: --check and --diff compare files, and stdout is not one (give a file)``.
    """
    if target.kind == "file":
        return
    what = "stdout" if target.kind == "stdout" else shown(given)
    raise ConfigError(
        f"--check and --diff compare files, and {what} is not one (give a file)",
        flag or shown(given),
    )


def refuse_streams(plans: Sequence[tuple[str, str | None]]) -> None:
    """:func:`refuse_stream` for each ``(output, curvature)`` of
    :func:`circlesub.jobs.outputs.plan_outputs`, before any input is read."""
    folders: dict[str, str] = {}
    for output, curvature in plans:
        refuse_stream(output, classify(output, folders), "--output")
        if curvature is not None:
            refuse_stream(curvature, classify(curvature, folders), "--curvature")


def check_new_folder(folder: str) -> None:
    """Refuse a folder still to be made (``-o DIR/``) whose existing part goes through a
    link that :func:`classify` would refuse on the way to a file: made as ``mkdir -p``
    makes it, it would follow that link."""
    _refuse_protected_links(os.path.join(folder, ""), False, None)


def check_targets(paths: list[str], in_folder: Collection[str] = ()) -> None:
    """:func:`classify` for each path (those in ``in_folder`` named inside an output
    directory); refuses a file (or stdout) given twice."""
    seen: set[str] = set()
    folders: dict[str, str] = {}
    for given in paths:
        _refuse_twice(classify(given, folders, in_folder=given in in_folder), given, seen)


def _identity(path: str, folders: dict[str, str]) -> tuple[str, tuple[int, int] | None]:
    real = realpath(path, folders)
    try:
        info = os.stat(real)
    except OSError:
        return real, None
    return real, (info.st_dev, info.st_ino)


def check_not_inputs(targets: Sequence[str | None], inputs: Sequence[str]) -> None:
    """Refuse an output that is one of the inputs: the same path once resolved, or the
    same file (device and inode: a hard link, or stdin redirected from it).

    ``targets`` may hold None (no such output) and ``"-"``; ``inputs`` may hold ``"-"``
    (stdin: counted when it is a regular file).

    Raises
    ------
    ConfigError
        ``out.csv: output would overwrite the input in.csv``.
    """
    # The first input (in order) of each resolved path and of each file (device, inode).
    by_path: dict[str, tuple[int, str]] = {}
    by_inode: dict[tuple[int, int], tuple[int, str]] = {}
    folders: dict[str, str] = {}
    for k, source in enumerate(inputs):
        if source == STDOUT:
            try:
                info = os.fstat(sys.stdin.fileno()) if sys.stdin is not None else None
            except (OSError, ValueError, io.UnsupportedOperation):
                info = None
            if info is not None and stat.S_ISREG(info.st_mode):
                by_inode.setdefault((info.st_dev, info.st_ino), (k, "- (stdin)"))
            continue
        real, inode = _identity(source, folders)
        by_path.setdefault(real, (k, source))
        if inode is not None:
            by_inode.setdefault(inode, (k, source))
    for target in targets:
        if target is None or target == STDOUT or _descriptor(target) is not None:
            continue
        real, inode = _identity(target, folders)
        found = [m for m in (by_path.get(real), by_inode.get(inode) if inode else None) if m]
        if found:
            raise ConfigError(
                f"output would overwrite the input {shown(min(found)[1])}", where=shown(target)
            )


def _os_error(error: OSError, output: _Output) -> CliError:
    """An OSError while writing ``output`` as a one-line error naming it."""
    name = STDOUT_NAME if output.target.kind == "stdout" else shown(output.shown)
    if isinstance(error, FileNotFoundError) and output.target.kind == "file":
        directory = os.path.dirname(output.shown) or "."
        return ConfigError(f"output directory does not exist: {shown(directory)}")
    if isinstance(error, PermissionError):
        return ConfigError("cannot write output: permission denied", where=name)
    reason = error.strerror or str(error)
    return CliError(f"cannot write output: {reason}", where=name)


def _fsync_directory(directory: str) -> None:
    """Make the renames durable; not every system lets a directory be fsynced."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_device(output: _Output, data: bytes) -> None:
    """Write all of ``data`` to a character device or FIFO, opened in place (never
    created or truncated), and not through a link unless one was given as the path."""
    nofollow = 0 if output.target.link else getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(output.path, os.O_WRONLY | getattr(os, "O_NOCTTY", 0) | nofollow)
    except OSError as error:
        if error.errno == errno.ELOOP and nofollow:
            raise CliError(
                "cannot write output: it became a symbolic link; not followed",
                where=shown(output.shown),
            ) from None
        raise _os_error(error, output) from error
    try:
        _write_stream(_Output(output.shown, Target("fd", output.path, fd), output.content), data)
    finally:
        os.close(fd)


@contextlib.contextmanager
def _locked(directories: Sequence[str]) -> Iterator[None]:
    """Hold an exclusive advisory lock (:func:`fcntl.flock`) on each of ``directories``,
    so that runs writing into the same directories rename their outputs one run after
    the other. Taken in the order of the directories' (device, inode), each directory
    once, so that two runs cannot deadlock, nor one run on itself (two names of one
    directory: a bind mount). A directory that cannot be opened or locked (no read
    permission, a file system without flock) is not locked."""
    opened: dict[tuple[int, int], int] = {}
    try:
        for directory in directories:
            try:
                fd = os.open(directory or ".", os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
            except OSError:
                continue
            info = os.fstat(fd)
            if (info.st_dev, info.st_ino) in opened:
                os.close(fd)
                continue
            opened[info.st_dev, info.st_ino] = fd
        for key in sorted(opened):
            with contextlib.suppress(OSError):
                fcntl.flock(opened[key], fcntl.LOCK_EX)
        yield
    finally:
        for fd in opened.values():
            os.close(fd)  # closing the last descriptor releases its lock


def _write_stream(output: _Output, data: bytes) -> None:
    """Write all of ``data`` to a stream output, or raise a :class:`CliError`."""
    try:
        if output.target.kind == "stdout":
            _write_stdout(data)
        elif output.target.kind == "fd":
            _write_all(output.target.fd, data)
        else:  # a character device or FIFO: opened in place, never created or truncated
            fd = os.open(output.path, os.O_WRONLY | getattr(os, "O_NOCTTY", 0))
            try:
                _write_all(fd, data)
            finally:
                os.close(fd)
    except BrokenPipeError:
        raise BrokenPipe(
            STDOUT_NAME if output.target.kind == "stdout" else shown(output.shown)
        ) from None
    except OSError as error:
        raise _os_error(error, output) from error


def _write_all(fd: int, data: bytes) -> None:
    """Write all of ``data`` to ``fd``; to a pipe, wait until its reader has read it all
    (:func:`_wait_read`)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]
    _wait_read(fd)


def _wait_read(fd: int) -> None:
    """If ``fd`` is a pipe, wait until its reader has read everything in it, or raise
    BrokenPipeError when the reader closes it first (``| head -c 10`` on output that fits
    in the pipe's buffer, which ``write`` alone reports as written)."""
    if not stat.S_ISFIFO(os.fstat(fd).st_mode):
        return
    poller = select.poll()
    poller.register(fd, 0)  # POLLERR, reported whatever the mask: the reader has gone
    wait_ms = 1
    while _unread(fd):
        if poller.poll(wait_ms):
            raise BrokenPipeError(errno.EPIPE, os.strerror(errno.EPIPE))
        wait_ms = min(2 * wait_ms, 50)


def _unread(fd: int) -> int:
    """How many bytes written to pipe ``fd`` are still unread (0 where the system does
    not say: then the write is taken as delivered)."""
    count = array.array("i", [0])
    try:
        fcntl.ioctl(fd, termios.FIONREAD, count)
    except OSError:
        return 0
    return count[0]


def _write_stdout(data: bytes) -> None:
    """Write ``data`` to stdout, straight to its descriptor (a buffered write can report
    a broken pipe as success), after whatever the text layer holds."""
    stream = sys.stdout
    if stream is None:  # started with stdout closed (`>&-`)
        raise CliError("cannot write output: stdout is closed", where=STDOUT_NAME)
    try:
        stream.flush()
        fd: int | None = stream.fileno()
    except (OSError, ValueError):  # io.UnsupportedOperation is both
        fd = None
    try:
        if fd is not None:
            _write_all(fd, data)
        elif (buffer := getattr(stream, "buffer", None)) is not None:  # no descriptor
            buffer.write(data)
            buffer.flush()
        else:  # a text-only stream (some test harnesses)
            stream.write(data.decode("utf-8"))
            stream.flush()
    except (OSError, ValueError) as error:
        _silence_stdout()
        if isinstance(error, ValueError):  # "I/O operation on closed file"
            raise CliError("cannot write output: stdout is closed", where=STDOUT_NAME) from None
        raise


def _silence_stdout() -> None:
    """After a failed write, point stdout at /dev/null so that the interpreter's flush at
    exit does not fail again (and print "Exception ignored ...")."""
    with contextlib.suppress(OSError, ValueError, AttributeError, io.UnsupportedOperation):
        fd = sys.stdout.fileno()
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, fd)
        os.close(devnull)


def atomic_outputs(check: Comparison | None = None) -> AtomicOutputs:
    """A context collecting outputs, written all or nothing when it exits cleanly;
    with ``check``, compared with the files there instead (:mod:`circlesub.io.check`).

    Examples
    --------
    >>> with atomic_outputs() as outputs:  # doctest: +SKIP
    ...     outputs.add("out.svg", svg_document(refined, 6))
    ...     outputs.add("-", points_csv(refined, 6))
    """
    return AtomicOutputs(check)
