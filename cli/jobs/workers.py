"""``--jobs N`` (refine, smooth): the inputs shared among N processes, the outputs
written by one.

The inputs are cut into at most N contiguous shares of about equal size on disk
(:func:`shares`). :func:`run_shared` forks a worker for every share but the first, which
the program does itself; forked, a worker has every module the program has loaded and
imports nothing again. Each share runs as a process of its own would run it, and a
worker sends back through a pipe what its share returned (or raised) and what it said
on stderr. The program takes the workers' answers in share order and says what each
said, so that stderr reads share by share, in input order; the caller writes every
output itself (the one atomic writer, all or nothing as without ``--jobs``).

A worker ignores Ctrl-C (the program, in the same process group, gets it too and ends
its workers) and leaves with :func:`os._exit`: nothing of the program's state (its
atomic writer, its handlers, its buffers) is run or flushed twice. Where there is no
``fork`` (Windows), or forking a process that has loaded system libraries is not safe
(macOS, where Python's own multiprocessing does not fork by default), there is one share.
"""

from __future__ import annotations

import contextlib
import io
import os
import pickle
import signal
import sys
import traceback
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import click

T = TypeVar("T")

#: Whether workers can be forked here (see the module docstring).
CAN_FORK = hasattr(os, "fork") and sys.platform != "darwin"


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


def run_shared(work: Callable[[range], T], parts: Sequence[range]) -> list[T]:
    """``work(part)`` for every part, in order: the first here, each other in a forked
    worker, at the same time. Raises what the first part to fail raised (in order), after
    saying on stderr what the parts before it said."""
    children: list[tuple[int, int]] = []
    try:
        for part in parts[1:]:
            read, write = os.pipe()
            sys.stdout.flush()
            sys.stderr.flush()
            pid = os.fork()
            if pid == 0:  # the worker
                os.close(read)
                _work_and_exit(work, part, write)
            os.close(write)
            children.append((pid, read))
        results = [work(parts[0])] if parts else []
        while children:
            pid, read = children[0]
            with open(read, "rb") as pipe:
                data = pipe.read()
            children.pop(0)
            _, status = os.waitpid(pid, 0)
            results.append(_answer(data, status))
        return results
    finally:
        for pid, read in children:  # an error or a signal here: the others are not needed
            with contextlib.suppress(OSError):
                os.close(read)
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)


def _answer(data: bytes, status: int) -> Any:
    """What a worker returned (its exit ``status``, its pipe's ``data``): what it said
    on stderr said here, what it raised raised."""
    if not data:
        how = (
            f"was ended by signal {os.WTERMSIG(status)}"
            if os.WIFSIGNALED(status)
            else f"exited with status {os.waitstatus_to_exitcode(status)}"
        )
        raise RuntimeError(f"a --jobs worker process {how} before it answered")
    raised, value, said = pickle.loads(data)
    if said:
        click.echo(said, err=True, nl=False)
    if raised:
        raise value
    return value


def _work_and_exit(work: Callable[[range], Any], part: range, write: int) -> None:
    """A worker's whole life: ``work(part)``, its answer into the pipe, then exit."""
    try:
        for signum in (signal.SIGTERM, getattr(signal, "SIGHUP", signal.SIGTERM)):
            signal.signal(signum, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        said = io.StringIO()
        sys.stderr = said
        try:
            answer = (False, work(part))
        except BaseException as e:  # sent to the program, which raises it
            answer = (True, e)
        try:
            data = pickle.dumps((*answer, said.getvalue()), protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # an exception that does not pickle: its traceback as text
            text = "".join(traceback.format_exception(answer[1])) if answer[0] else ""
            failure = RuntimeError(f"a --jobs worker's answer could not be sent:\n{text}")
            data = pickle.dumps((True, failure, said.getvalue()))
        with open(write, "wb") as pipe:
            pipe.write(data)
    finally:
        os._exit(0)
