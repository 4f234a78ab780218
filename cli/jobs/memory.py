"""What a job will need in memory, and what the process may still take, before any work.

A job refused here is refused with both figures, before a byte of its output is
allocated, instead of running out of memory half-way (issue 15). The need is the
planned number of output points times the peak bytes per output point measured on
the 1M-point job (``make bench``, docs/performance.md): the refinement, the curvature
table and the writers' buffers all scale with it. What may still be taken is the
smaller of the address-space limit (``ulimit -v``) less what the process already
maps, and the system's available memory; where neither can be read, nothing is
refused.
"""

from __future__ import annotations

import contextlib
import resource
from collections.abc import Iterator

#: Peak bytes per output point, as measured (rounded up) on the 1M-point job:
#: refining and one output; the curvature CSV (streamed to its file chunk by chunk, so
#: only its buffers); cubic Bezier paths; a comb or input layer.
BASE = 220
CURVATURE = 10
CUBIC = 380
FIGURE = 220
#: ``smooth``, per INPUT point (its outputs are far smaller than its input): reading, the
#: fit and the outputs of one input, as measured (peak RSS less a 50-point run's) with SVG
#: and curvature out: 3,820 B on 1,000 strokes of 200 points (3,720 on 2,000 of 200,
#: 3,070 on 10,000 of 40, 1,300 on one stroke of 400,000).
SMOOTH = 4000


def bytes_per_point(*, curvature: bool, cubic: bool, figure: bool) -> int:
    """The estimate of peak bytes per output point for a job writing these outputs."""
    return BASE + CURVATURE * curvature + CUBIC * cubic + FIGURE * figure


#: How many processes share the memory (``--jobs``, :func:`shared_by`).
_SHARERS = 1


@contextlib.contextmanager
def shared_by(processes: int) -> Iterator[None]:
    """Within: each of ``processes`` processes may have an equal share of the system's
    available memory (the program and its ``--jobs`` workers, forked inside, run at the
    same time; each has its own address-space limit)."""
    global _SHARERS
    before, _SHARERS = _SHARERS, processes
    try:
        yield
    finally:
        _SHARERS = before


def available() -> int | None:
    """Bytes this process may still allocate, or None where that cannot be told: of the
    system's available memory, its share (:func:`shared_by`)."""
    limits = []
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    mapped = _status_kib("VmSize")
    if soft != resource.RLIM_INFINITY and mapped is not None:
        limits.append(soft - mapped * 1024)
    free = _meminfo_kib("MemAvailable")
    if free is not None:
        limits.append(free * 1024 // _SHARERS)
    return max(min(limits), 0) if limits else None


def _status_kib(key: str) -> int | None:
    return _kib("/proc/self/status", key)


def _meminfo_kib(key: str) -> int | None:
    return _kib("/proc/meminfo", key)


def _kib(path: str, key: str) -> int | None:
    """The ``key:  N kB`` line of a /proc file, in KiB (None off Linux)."""
    try:
        with open(path, "rb") as f:  # bytes: no text codec to load (start-up)
            for line in f:
                name, _, value = line.partition(b":")
                if name == key.encode():
                    return int(value.split()[0])
    except (OSError, ValueError, IndexError):
        return None
    return None


def check(
    points: int,
    per_point: int,
    source: str,
    what: str = "output points",
    advice: str = "lower --depth or split the input",
) -> None:
    """Refuse a job of ``points`` output points (or ``what``) that will not fit in memory."""
    need = points * per_point
    free = available()
    if free is None or need <= free:
        return
    from circlesub.errors import DataError

    raise DataError(
        f"the job would need about {_size(need)} of memory for {points:,} {what}, "
        f"and only {_size(free)} can be had; {advice}",
        source,
    )


def reuse_freed_memory() -> bool:
    """Have glibc's malloc keep freed blocks instead of returning them (called by the
    program, :mod:`circlesub.main`, never by a library call: it is process-wide).

    A refine job allocates and frees arrays of the output's size many times over. By
    default glibc maps each block over its (adaptive) threshold afresh and unmaps it
    when freed, and trims the heap as soon as a few MB are free at its top, so the
    same memory is faulted in and zeroed by the kernel again and again. With the
    thresholds raised, freed blocks are reused: on the 1M-point job half the page
    faults (71,000 -> 37,000) for the same peak (182 MB), and 10-20 % less CPU time
    on the project's VM (docs/performance.md). Output is unaffected; off glibc (no
    ``mallopt``) nothing is done. Returns whether the setting was made.
    """
    import ctypes  # numpy imports it too: nothing more to load for a job

    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3  # <malloc.h>
    return bool(mallopt(m_mmap_threshold, 1 << 30)) and bool(mallopt(m_trim_threshold, 1 << 30))


def _size(n: int) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n / 1e3:.0f} kB"
