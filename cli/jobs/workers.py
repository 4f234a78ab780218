"""``--jobs N`` (refine, smooth): the inputs shared among N processes, the outputs
written by one.

The inputs are cut into at most N contiguous shares of about equal size on disk
(:func:`shares`). :func:`run_shared` does the first share itself and hands each other
share to a worker of a :class:`~concurrent.futures.ProcessPoolExecutor` whose workers are
forked: a worker has every module the program has loaded and imports nothing again, and
the work (a closure) reaches it by the fork, not by pickling; only the shares and their
answers are pickled. Each share runs as a process of its own would run it; a worker sends
back what its share returned (or raised) and what it said on stderr, and the program says
what each said in share order, so that stderr reads share by share, in input order.
Workers write no file: the caller writes every output itself (the one atomic writer, all
or nothing as without ``--jobs``).

A worker ignores Ctrl-C (the program, in the same process group, gets it too and ends
its workers); SIGTERM and SIGHUP end it quietly, or stay ignored where the program
ignores them (``nohup``); and on Linux it dies with the program (``PR_SET_PDEATHSIG``),
so a program killed by SIGKILL leaves no worker running. A worker that dies, or stays
stopped (SIGSTOP) for :data:`STOPPED_SECONDS`, fails the run with one line naming the
inputs it held; the other workers are ended and nothing is written.

Where there is no ``fork`` (Windows), or forking a process that has loaded system
libraries is not safe (macOS, where Python's own multiprocessing does not fork by
default), there is one share.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import multiprocessing
import os
import pickle
import signal
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_EXCEPTION, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, TypeVar

import click

from circlesub.errors import CliError, cut

T = TypeVar("T")

#: Whether workers can be forked here (see the module docstring).
CAN_FORK = hasattr(os, "fork") and sys.platform != "darwin"

#: How long a worker may stay stopped (SIGSTOP, a debugger) before the run fails.
STOPPED_SECONDS = 5.0

#: How often the program looks at its workers while it waits for them.
_LOOK_SECONDS = 0.5

_PR_SET_PDEATHSIG = 1

#: The work of a share, in a worker (set by :func:`_start`, inherited from the program).
_work: Callable[[range], Any] | None = None


def workers(jobs: int) -> int:
    """How many processes ``--jobs jobs`` asks for: 0 means one per core this process
    may run on (its CPU affinity, where the system tells it)."""
    if jobs != 0:
        return jobs
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0)) or 1
    return os.cpu_count() or 1


def shares(sizes: Sequence[int], jobs: int) -> list[range]:
    """At most ``jobs`` contiguous, non-empty ranges of indices covering ``sizes``, each
    about the same total: a new share starts where the running total passes the next
    ``k / jobs`` of it. One share where workers cannot be forked (:data:`CAN_FORK`)."""
    count = len(sizes)
    jobs = max(1, min(jobs, count)) if CAN_FORK else 1
    total = sum(max(size, 1) for size in sizes)
    starts, running = [0], 0
    for k, size in enumerate(sizes[:-1]):
        running += max(size, 1)
        if len(starts) < jobs and running * jobs >= total * len(starts):
            starts.append(k + 1)
    return [range(a, b) for a, b in zip(starts, [*starts[1:], count], strict=True)]


def run_shared(
    work: Callable[[range], T], parts: Sequence[range], names: Sequence[str]
) -> list[T]:
    """``work(part)`` for every part, in order: the first here, each other in a forked
    worker, at the same time. Raises what the first part to fail raised (in order), after
    saying on stderr what the parts before it said; a worker that dies or stays stopped
    raises a :class:`~circlesub.errors.CliError` naming its inputs (``names[k]``)."""
    if len(parts) < 2:
        return [work(part) for part in parts]
    for stream in (sys.stdout, sys.stderr):  # nothing buffered is written twice
        with contextlib.suppress(AttributeError, OSError, ValueError):
            stream.flush()
    pool = ProcessPoolExecutor(
        len(parts) - 1,
        mp_context=multiprocessing.get_context("fork"),
        initializer=_start,
        initargs=(work, os.getpid(), _kept_ignored()),
    )
    processes: list[multiprocessing.process.BaseProcess] = []
    try:
        try:
            futures = [pool.submit(_answer_for, part) for part in parts[1:]]
        except OSError as error:  # the fork failed (too many processes, no memory)
            reason = error.strerror or str(error)
            raise CliError(f"cannot start the workers: {reason}; try fewer", "--jobs") from None
        processes = multiprocessing.active_children()  # kept: their exit codes, later
        first = work(parts[0])
        _wait_alive(futures, processes, parts[1:], names)
        return [
            first,
            *(
                _answer(future, part, names)
                for future, part in zip(futures, parts[1:], strict=True)
            ),
        ]
    finally:  # an error or a signal here: the others are not needed
        for process in processes:
            with contextlib.suppress(OSError):
                process.kill()
        pool.shutdown(wait=True, cancel_futures=True)


def _wait_alive(
    futures: list[Future[Any]],
    processes: list[multiprocessing.process.BaseProcess],
    parts: Sequence[range],
    names: Sequence[str],
) -> None:
    """Wait for every worker's answer, failing if one stays stopped."""
    stopped_since: dict[int, float] = {}
    while True:
        done, pending = wait(futures, timeout=_LOOK_SECONDS, return_when=FIRST_EXCEPTION)
        if not pending or any(f.exception() is not None for f in done):
            return  # every answer, or a dead worker (:func:`_answer` says which)
        now = time.monotonic()
        for process in processes:
            if process.pid is None or not _stopped(process.pid):
                stopped_since.pop(process.pid or 0, None)
                continue
            since = stopped_since.setdefault(process.pid, now)
            if now - since >= STOPPED_SECONDS:
                held = [p for f, p in zip(futures, parts, strict=True) if not f.done()]
                raise CliError(
                    f"a worker process (pid {process.pid}) has been stopped for "
                    f"{STOPPED_SECONDS:g} s; nothing written; its share was one of: "
                    + _listed(held, names),
                    "--jobs",
                )


def _stopped(pid: int) -> bool:
    """Whether process ``pid`` is stopped (by a signal or a debugger)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as file:
            state = file.read().rsplit(b")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state in (b"T", b"t")


def _listed(held: Sequence[range], names: Sequence[str]) -> str:
    """The inputs of ``held``, named (the first few)."""
    shown = [names[k] for part in held for k in part]
    more = f" and {len(shown) - 3} more" if len(shown) > 3 else ""
    return ", ".join(cut(name, 200) for name in shown[:3]) + more


def _answer(future: Future[bytes], part: range, names: Sequence[str]) -> Any:
    """What a worker returned for ``part``: what it said on stderr said here, what it
    raised raised."""
    try:
        data = future.result()
    except BrokenProcessPool:
        raise CliError(
            "a worker process ended before it answered (killed, or out of memory?); "
            f"nothing written; its share: {_listed([part], names)}",
            "--jobs",
        ) from None
    raised, value, said = pickle.loads(data)
    if said:
        click.echo(said, err=True, nl=False)
    if raised:
        raise value
    return value


def _kept_ignored() -> tuple[int, ...]:
    """The ending signals the program ignores (``nohup``): its workers ignore them too."""
    ending = [signal.SIGTERM, *[getattr(signal, "SIGHUP", signal.SIGTERM)]]
    return tuple(s for s in ending if signal.getsignal(s) is signal.SIG_IGN)


def _start(work: Callable[[range], Any], parent: int, ignored: tuple[int, ...]) -> None:
    """A worker's set-up: its work, its signals, and death with the program."""
    global _work
    _work = work
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for signum in (signal.SIGTERM, getattr(signal, "SIGHUP", signal.SIGTERM)):
        signal.signal(signum, signal.SIG_IGN if signum in ignored else signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != parent:  # the program died before the prctl took effect
            os._exit(1)


def _answer_for(part: range) -> bytes:
    """A worker's answer for ``part``: what ``work(part)`` returned or raised, and what
    it said on stderr, pickled (an exception that does not pickle: its traceback)."""
    said = io.StringIO()
    sys.stderr = said
    try:
        assert _work is not None
        answer: tuple[bool, Any] = (False, _work(part))
    except BaseException as e:  # sent to the program, which raises it
        answer = (True, e)
    finally:
        sys.stderr = sys.__stderr__
    try:
        return pickle.dumps((*answer, said.getvalue()), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:
        text = "".join(traceback.format_exception(answer[1])) if answer[0] else ""
        failure = RuntimeError(f"a --jobs worker's answer could not be sent:\n{text}")
        return pickle.dumps((True, failure, said.getvalue()))
