"""All-or-nothing output files: nothing is replaced unless every output was written.

::

    with atomic_outputs() as outputs:
        outputs.add("out.svg", svg_text)  # str (UTF-8), bytes,
        outputs.add("-", csv_text)  # "-" is stdout
        outputs.add("big.csv", lambda f: f.write(data))  # or a callable(binary file)
    # here: every file is in place, stdout written

On leaving the block normally, each file output is written to a temporary file *in the
target's directory* (``.circlesub-XXXX.tmp``, so the rename cannot cross file systems),
flushed and fsynced; only when all were written are they renamed over their targets with
:func:`os.replace`, and then the directories are fsynced.  Stdout is rendered first (in
memory) and written last, after every file is in place.

If anything fails -- an exception in the block or in a content callable, a write error,
``KeyboardInterrupt`` (SIGINT), SIGTERM or SIGHUP -- every temporary file is removed and
the existing targets are left byte-for-byte untouched.  While the context is active it
installs handlers that turn SIGTERM and SIGHUP into :class:`Terminated` (a
``SystemExit`` with code ``128 + signal``, so ``finally`` blocks run) and restores the
previous handlers on exit; signals that were ignored (``nohup``) stay ignored.  During
the short critical sections (creating a temporary file and recording it, the renames,
the clean-up) signals are deferred and raised right after.

Limits: each rename is atomic, the set of renames is not -- should a rename itself fail
(very unlikely once the temporaries exist in the same directory), the outputs already
renamed stay and the rest keep their old contents.  Deferral works from the main thread
(Python runs signal handlers there); elsewhere no handlers are installed.

Permissions: a new file gets ``0o666 & ~umask``, as ``open()`` would give it
(``mkstemp`` creates ``0o600``, hence a ``chmod``); an existing target keeps its
permission bits (not its owner or group).  A symlink target is followed: the file it
points to is replaced and the link stays.
"""

from __future__ import annotations

import contextlib
import functools
import io
import os
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from types import FrameType, TracebackType
from typing import BinaryIO

from circlesub.errors import CliError, ConfigError

STDOUT = "-"
TEMP_PREFIX = ".circlesub-"
TEMP_SUFFIX = ".tmp"

Content = str | bytes | Callable[[BinaryIO], object]
"""What an output holds: text (written as UTF-8), bytes, or a callable writing into a
binary file object."""


class Terminated(SystemExit):
    """Raised by the context's handler for SIGTERM/SIGHUP; exit code ``128 + signum``."""

    def __init__(self, signum: int) -> None:
        super().__init__(128 + signum)
        self.signum = signum


@dataclass
class _Output:
    shown: str  # the path as given, for messages
    path: str  # the file actually replaced (symlinks followed)
    content: Content


def _current_umask() -> int:
    """The process umask, read without changing it where the system allows."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # no getter elsewhere: set and restore
    os.umask(mask)
    return mask


def _write_content(file: BinaryIO, content: Content) -> None:
    if isinstance(content, str):
        file.write(content.encode("utf-8"))
    elif isinstance(content, bytes | bytearray | memoryview):
        file.write(content)
    else:
        content(file)


class AtomicOutputs:
    """Outputs registered with :meth:`add`, written all or nothing on a clean exit.

    Use through :func:`atomic_outputs`; see the module docstring.
    """

    def __init__(self) -> None:
        self._outputs: list[_Output] = []
        self._targets: set[str] = set()
        self._old_handlers: dict[int, signal._HANDLER] = {}
        self._critical = 0
        self._pending: int | None = None
        self._done = False

    # ------------------------------------------------------------------ registering

    def add(self, path: str | os.PathLike[str], content: Content) -> None:
        """Register one output: a file path or ``"-"`` (stdout), and its content.

        Raises
        ------
        ConfigError
            If the output directory does not exist, the path is a directory, or the same
            file is given twice (checked now, before any work is done).
        """
        if self._done:
            raise RuntimeError("outputs were already written")
        shown = os.fspath(path)
        if shown == STDOUT:
            self._outputs.append(_Output(STDOUT, STDOUT, content))
            return
        real = check_target(shown)
        if real in self._targets:
            raise ConfigError("the same file is given for two outputs", where=shown)
        self._targets.add(real)
        self._outputs.append(_Output(shown, real, content))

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
        wanted = [signal.SIGINT, signal.SIGTERM]
        if hasattr(signal, "SIGHUP"):
            wanted.append(signal.SIGHUP)
        for signum in wanted:
            old = signal.getsignal(signum)
            if old is signal.SIG_IGN:
                continue  # nohup and friends: keep ignoring
            if signum == signal.SIGINT and old not in (signal.default_int_handler, signal.SIG_DFL):
                continue  # someone else's SIGINT handling: leave it alone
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
        self._raise_for(signum)

    @staticmethod
    def _raise_for(signum: int) -> None:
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

    def _commit(self) -> None:
        files = [o for o in self._outputs if o.path != STDOUT]
        temps: dict[int, str] = {}  # output number -> its temporary file, until renamed
        try:
            mode_new = 0o666 & ~_current_umask()
            each = len(files) <= SYNC_EACH_UP_TO
            for k, output in enumerate(files):
                self._write_temporary(output, mode_new, temps, k, sync=each)
            if not each:
                try:
                    _sync_file_systems(list(temps.values()))
                except OSError as error:
                    raise _os_error(error, files[0]) from error
            stdout = io.BytesIO()
            for output in self._outputs:
                if output.path == STDOUT:
                    _write_content(stdout, output.content)
            with self._deferred_signals():
                for k, output in enumerate(files):
                    try:
                        os.replace(temps[k], output.path)
                    except OSError as error:
                        raise _os_error(error, output) from error
                    del temps[k]
                for directory in sorted({os.path.dirname(o.path) for o in files}):
                    _fsync_directory(directory)
        finally:
            with self._deferred_signals():
                for temp in temps.values():
                    with contextlib.suppress(OSError):
                        os.unlink(temp)
        if stdout.tell():
            _write_stdout(stdout.getvalue())

    def _write_temporary(
        self, output: _Output, mode_new: int, temps: dict[int, str], k: int, sync: bool = True
    ) -> None:
        """Write ``output`` to a new temporary file beside it, recorded in ``temps[k]``.

        ``sync=False`` leaves the fsync to the caller (:func:`_sync_file_systems`).
        """
        try:
            with self._deferred_signals():  # no gap between creating and recording it
                fd, temps[k] = tempfile.mkstemp(
                    dir=os.path.dirname(output.path), prefix=TEMP_PREFIX, suffix=TEMP_SUFFIX
                )
            with os.fdopen(fd, "wb") as file:
                _write_content(file, output.content)
                file.flush()
                if sync:
                    os.fsync(file.fileno())
            try:
                mode = os.stat(output.path).st_mode & 0o7777
            except FileNotFoundError:
                mode = mode_new
            os.chmod(temps[k], mode)
        except OSError as error:
            raise _os_error(error, output) from error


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
                    import ctypes

                    error = ctypes.get_errno()
                    raise OSError(error, os.strerror(error), path)
                done.add(device)
        finally:
            os.close(fd)


@functools.cache
def _libc_syncfs() -> Callable[[int], int] | None:
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    try:
        return ctypes.CDLL(None, use_errno=True).syncfs  # type: ignore[no-any-return]
    except (OSError, AttributeError):
        return None


def check_target(path: str | os.PathLike[str]) -> str:
    """The file an output at ``path`` would replace (symlinks followed), checked.

    Callers may check their targets with this (and :func:`check_targets`) before doing
    the work whose result goes there; :meth:`AtomicOutputs.add` checks again.

    Raises
    ------
    ConfigError
        If the output directory does not exist or the path is a directory.
    """
    shown = os.fspath(path)
    real = os.path.realpath(shown)  # follows symlinks, also to files not yet there
    directory = os.path.dirname(shown) or "."
    if not os.path.isdir(os.path.dirname(real)):
        raise ConfigError(f"output directory does not exist: {directory}")
    if os.path.isdir(real):
        raise ConfigError("output is a directory", where=shown)
    return real


def check_targets(paths: list[str]) -> None:
    """:func:`check_target` for each path but ``"-"``; refuses a file given twice."""
    seen: set[str] = set()
    for shown in paths:
        if shown == STDOUT:
            continue
        real = check_target(shown)
        if real in seen:
            raise ConfigError("the same file is given for two outputs", where=shown)
        seen.add(real)


def _os_error(error: OSError, output: _Output) -> CliError:
    """An OSError while writing ``output`` as a one-line error naming it."""
    if isinstance(error, FileNotFoundError):
        directory = os.path.dirname(output.shown) or "."
        return ConfigError(f"output directory does not exist: {directory}")
    if isinstance(error, PermissionError):
        return ConfigError("cannot write output: permission denied", where=output.shown)
    reason = error.strerror or str(error)
    return CliError(f"cannot write output: {reason}", where=output.shown)


def _fsync_directory(directory: str) -> None:
    """Make the renames durable; not every system lets a directory be fsynced."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_stdout(data: bytes) -> None:
    buffer = getattr(sys.stdout, "buffer", None)
    if buffer is not None:
        sys.stdout.flush()
        buffer.write(data)
        buffer.flush()
    else:  # a text-only stream (some test harnesses)
        sys.stdout.write(data.decode("utf-8"))
        sys.stdout.flush()


def atomic_outputs() -> AtomicOutputs:
    """A context collecting outputs, written all or nothing when it exits cleanly.

    Examples
    --------
    >>> with atomic_outputs() as outputs:  # doctest: +SKIP
    ...     outputs.add("out.svg", svg_document(refined, 6))
    ...     outputs.add("-", points_csv(refined, 6))
    """
    return AtomicOutputs()
