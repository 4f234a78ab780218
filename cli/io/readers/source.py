"""The bytes of one input (a file or stdin) or config, counted while they are read.

A limit is a cap, not an allocation: a regular file is refused from its size before
anything is read; a pipe, a device (``/dev/zero``) or stdin is read in growing chunks and
refused as soon as one byte more than the limit has arrived, so memory never exceeds
about twice the limit, and ``limits.max_bytes: 10^12`` costs nothing until that much
input comes.
"""

from __future__ import annotations

import io
import os
import stat
import sys
from typing import BinaryIO

from circlesub.errors import ConfigError, DataError
from circlesub.io.readers.base import MAX_BYTES_HOW, Limits

STDIN = "-"
STDIN_NAME = "<stdin>"
#: Largest config file accepted: a config is a few lines of YAML.
MAX_CONFIG_BYTES = 1024 * 1024
_FIRST_CHUNK = 1 << 20
_LARGEST_CHUNK = 64 << 20


def read_limited(file: BinaryIO, limit: int, size: int | None = None) -> bytes | None:
    """Everything ``file`` holds, or None as soon as it holds more than ``limit`` bytes.

    ``size``: the expected size (a regular file's), read in one call when it is within
    ``limit``.
    """
    chunks: list[bytes] = []
    total = 0
    step = size + 1 if size is not None and size < limit else _FIRST_CHUNK
    while total <= limit:
        chunk = file.read(min(step, limit + 1 - total))
        if not chunk:
            break
        chunks.append(chunk)
        total += len(chunk)
        step = min(max(step, _FIRST_CHUNK) * 2, _LARGEST_CHUNK)
    if total > limit:
        return None
    return chunks[0] if len(chunks) == 1 else b"".join(chunks)


def _size(file: BinaryIO) -> int | None:
    """The size of a regular file behind ``file``, else None (pipes, devices, terminals)."""
    try:
        info = os.fstat(file.fileno())
    except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
        return None
    return info.st_size if stat.S_ISREG(info.st_mode) else None


def read_source(source: str, limits: Limits) -> bytes:
    """The bytes of ``source`` (a path, or ``"-"`` for stdin), within ``limits.max_bytes``.

    Raises
    ------
    DataError
        Unreadable (missing, a directory, stdin closed) or over the limit, naming the
        input.
    """
    name = STDIN_NAME if source == STDIN else source
    limit = limits.max_bytes
    try:
        if source == STDIN:
            stream = sys.stdin
            if stream is None:  # started with stdin closed (`<&-`)
                raise DataError("cannot read input: stdin is closed", STDIN_NAME)
            buffer: BinaryIO = getattr(stream, "buffer", None) or stream  # type: ignore[assignment]
            size = _size(buffer)
            if size is not None:
                limits.check_bytes(size, name)
            data = read_limited(buffer, limit, size)
        else:
            with open(source, "rb") as file:
                size = _size(file)
                if size is not None:
                    limits.check_bytes(size, name)  # refused before reading
                data = read_limited(file, limit, size)
    except OSError as e:
        raise DataError(f"cannot read input: {e.strerror or e}", name) from None
    except ValueError:  # "I/O operation on closed file"
        raise DataError("cannot read input: stdin is closed", name) from None
    except MemoryError:
        raise DataError(
            f"not enough memory to read this input (limit {limit:,} bytes; {MAX_BYTES_HOW})",
            name,
        ) from None
    if data is None:
        raise DataError(f"input is over the limit of {limit:,} bytes ({MAX_BYTES_HOW})", name)
    return data


def read_config_bytes(path: str) -> bytes:
    """The bytes of a config file, refused over :data:`MAX_CONFIG_BYTES` (``-c /dev/zero``).

    Raises
    ------
    ConfigError
    """
    try:
        with open(path, "rb") as file:
            size = _size(file)
            too_big = size is not None and size > MAX_CONFIG_BYTES  # refused before reading
            data = None if too_big else read_limited(file, MAX_CONFIG_BYTES, size)
    except OSError as e:
        raise ConfigError(f"cannot read config: {e.strerror or e}", path) from None
    if data is None:
        raise ConfigError(
            f"config is over the limit of {MAX_CONFIG_BYTES:,} bytes (a config is a few "
            "lines of YAML)",
            path,
        )
    return data
