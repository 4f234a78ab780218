"""JSON values: parsing, and the checks both JSON layouts share.

Two parses of one text: :func:`load_packed` finds the lists of positions on the bytes
(one regular expression, possessive so linear, checks their JSON syntax) and parses all
their numbers in one :func:`numpy.fromstring`, leaving :func:`json.loads` the rest of the
document; :func:`load` is :func:`json.loads` alone (about 150 bytes and 0.6 us a point).
A reader tries the first and, on any error, reads the document again with the second,
which gives the same result or finds the error and words it (``make bench`` measures
the first, tests/cli/test_hostile.py checks the two agree).
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import re
from typing import Any

import numpy as np
from numpy.typing import NDArray

from circlesub.errors import DataError, cut, quoted, shown
from circlesub.io.readers.base import utf8_text

# An integer this long is beyond float range anyway; int() of a longer one may raise
# (Python's limit on digits, 640 at the lowest).
_LONGEST_INT = 600
# A \uD800-\uDFFF escape: the text may hold a lone surrogate (not encodable).
_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")
_SURROGATE_ESCAPE_BYTES = re.compile(rb"\\u[dD][89a-fA-F]")
_LONE_SURROGATE = re.compile("[\ud800-\udfff]")


class _DuplicateKey(Exception):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _integer(text: str) -> int | float:
    """A JSON integer: an int, or a float (inf) when too long to be one."""
    return int(text) if len(text) <= _LONGEST_INT else float(text)


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object; a key given twice is refused (as the YAML config does)."""
    obj = dict(pairs)
    if len(obj) != len(pairs):
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise _DuplicateKey(key)
            seen.add(key)
    return obj


def load(source: str, data: bytes) -> Any:
    """Parse JSON text; errors name ``source:LINE``.

    Beyond :func:`json.loads`: a key given twice in an object and a string with a lone
    surrogate (``"\\ud800"``, not Unicode text) are refused; an integer of hundreds of
    digits is read as a float (infinite, refused where a number must be finite).
    """
    text = utf8_text(source, data)
    try:
        value = json.loads(
            text, parse_constant=float, parse_int=_integer, object_pairs_hook=_object
        )
    except json.JSONDecodeError as e:
        raise DataError(
            f"invalid JSON: {e.msg} (column {e.colno})", f"{source}:{e.lineno}"
        ) from None
    except RecursionError:
        raise DataError("invalid JSON: nested too deeply", source) from None
    except _DuplicateKey as e:
        raise DataError(
            f"invalid JSON: key {quoted(e.key)} given twice in one object", source
        ) from None
    if _SURROGATE_ESCAPE.search(text):
        _refuse_lone_surrogates(source, value)
    return value


def _refuse_lone_surrogates(source: str, value: Any) -> None:
    """Refuse a string (key or value) holding a lone surrogate, naming its JSON path."""
    stack: list[tuple[Any, str]] = [(value, "")]
    while stack:
        node, path = stack.pop()
        if isinstance(node, str) and _LONE_SURROGATE.search(node):
            raise DataError(
                "not Unicode text (a lone surrogate such as \\ud800)",
                f"{source}: {shown(path)}" if path else source,
            )
        if isinstance(node, dict):
            for key, item in node.items():
                if _LONE_SURROGATE.search(key):
                    where = f"{source}: {shown(path)}" if path else source
                    raise DataError("a key is not Unicode text (a lone surrogate)", where)
                stack.append((item, f"{path}.{key}" if path else key))
        elif isinstance(node, list):
            stack.extend((item, f"{path}[{i}]") for i, item in enumerate(node))


class PackedPositions:
    """A list of positions parsed on the bytes by :func:`load_packed`: ``array``, (n, d).

    Only :func:`positions` takes it; anywhere else a reader finds it where it expects
    something else, refuses it, and the reader's plain parse then says what is there.
    """

    __slots__ = ("array",)

    def __init__(self, array: NDArray[np.float64]) -> None:
        self.array = array

    def __len__(self) -> int:
        return len(self.array)


class Unpacked(Exception):
    """A packed list is not what :func:`positions` accepts: read the document plainly."""


# JSON's number and blanks (RFC 8259, section 6); possessive, so no backtracking.
_NUMBER = rb"-?+(?:0|[1-9][0-9]*+)(?:\.[0-9]++)?+(?:[eE][-+]?+[0-9]++)?+"
_BLANK = rb"[ \t\n\r]*+"
_BRACKETS_TO_BLANKS = bytes.maketrans(b"[]", b"  ")
# An integer -0 (json reads it as the int 0, numpy as the float -0.0).
_INTEGER_MINUS_ZERO = re.compile(rb"-0(?![.eE0-9])")


@functools.cache
def _packed_lists() -> re.Pattern[bytes]:
    """A list of one or more positions, all ``[x, y]`` (group d2) or all ``[x, y, z]``."""

    def of(dim: int) -> bytes:
        cell = _BLANK + _NUMBER + _BLANK
        one = rb"\[" + cell + (rb"," + cell) * (dim - 1) + rb"\]"
        more = rb"(?:" + _BLANK + rb"," + _BLANK + one + rb")*+"
        return rb"\[" + _BLANK + one + more + _BLANK + rb"\]"

    return re.compile(rb"(?P<d2>" + of(2) + rb")|(?P<d3>" + of(3) + rb")")


def load_packed(data: bytes) -> Any:
    """As :func:`load`, with every list of 2D or 3D positions a :class:`PackedPositions`.

    Returns None when there is no such list, or when the document holds what this
    parse does not tell apart (``NaN`` or ``Infinity``, its placeholder; ``\\uD800``;
    an integer ``-0``), or does not parse: :func:`load` then reads it and words the
    error. Never raises :class:`DataError`.
    """
    if b"NaN" in data or b"Infinity" in data or _SURROGATE_ESCAPE_BYTES.search(data):
        return None
    found = [(m.start(), m.end(), m.lastgroup == "d3") for m in _packed_lists().finditer(data)]
    if not found:
        return None
    quotes = _quotes(data)
    # A list found inside a string holds no quote: it starts after an odd number of them.
    starts = np.array([s for s, _, _ in found], dtype=np.intp)
    outside = np.searchsorted(quotes, starts) % 2 == 0
    spans = [f for f, keep in zip(found, outside.tolist(), strict=True) if keep]
    if not spans:
        return None
    packed: list[PackedPositions | None] = [None] * len(spans)
    for three in (False, True):
        which = [k for k, span in enumerate(spans) if span[2] == three]
        if not which:
            continue
        dim = 3 if three else 2
        text = b",".join(data[spans[k][0] : spans[k][1]] for k in which)
        # Positions per list: its "[" less one (the lists are joined by one comma each).
        sizes = np.array([spans[k][1] - spans[k][0] + 1 for k in which], dtype=np.intp)
        opens = np.flatnonzero(np.frombuffer(text, dtype=np.uint8) == ord("["))
        counts = np.diff(np.searchsorted(opens, np.cumsum(sizes)), prepend=0) - 1
        del opens
        text = text.translate(_BRACKETS_TO_BLANKS)
        values = np.fromstring(text, dtype=np.float64, sep=",")
        if values.size != dim * int(counts.sum()):  # not expected: the syntax was checked
            return None
        zero = values == 0
        if zero.any() and np.signbit(values[zero]).any() and _INTEGER_MINUS_ZERO.search(text):
            return None
        del text, zero
        arrays = np.split(values.reshape(-1, dim), np.cumsum(counts)[:-1])
        for k, array in zip(which, arrays, strict=True):
            packed[k] = PackedPositions(array)
    pieces = []
    end = 0
    for start, stop, _ in spans:
        pieces += [data[end:start], b"NaN"]
        end = stop
    pieces.append(data[end:])
    placeholders = iter(packed)
    try:
        value = json.loads(
            b"".join(pieces).decode("utf-8-sig"),
            parse_constant=lambda _: next(placeholders),
            parse_int=_integer,
            object_pairs_hook=_object,
        )
    except (ValueError, RecursionError, _DuplicateKey, StopIteration):
        return None
    if next(placeholders, None) is not None:  # a placeholder inside a string: not expected
        return None
    return value


def _quotes(data: bytes) -> NDArray[np.intp]:
    """Where the ``"`` that open and close JSON strings are (not the escaped ones)."""
    b = np.frombuffer(data, dtype=np.uint8)
    quotes = np.flatnonzero(b == ord('"'))
    if b"\\" not in data:
        return quotes
    slashes = np.flatnonzero(b == ord("\\"))
    # A quote is escaped when an odd number of backslashes stands right before it.
    first = np.diff(slashes, prepend=-2) != 1
    run_start = np.maximum.accumulate(np.where(first, slashes, 0))
    k = np.searchsorted(slashes, quotes) - 1
    before = (k >= 0) & (slashes[np.maximum(k, 0)] == quotes - 1)
    odd = (quotes - run_start[np.maximum(k, 0)]) % 2 == 1
    return quotes[~(before & odd)]


def describe(value: Any) -> str:
    """A short description of a JSON value for messages (never recursive)."""
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return f"a list of {len(value)}" if value else "an empty list"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        shown = value if len(value) <= 30 else value[:27] + "..."
        return json.dumps(shown)
    return repr(value)


def no_unknown_keys(source: str, obj: dict, valid: tuple[str, ...], path: str) -> None:
    """Refuse keys of ``obj`` not in ``valid``, naming the first by its JSON path."""
    unknown = [k for k in obj if k not in valid]
    if unknown:
        others = [cut(k) for k in unknown[1:6]] + (["..."] if len(unknown) > 6 else [])
        also = f"; also unknown: {', '.join(others)}" if others else ""
        at = f"{path}.{cut(unknown[0])}" if path else cut(unknown[0])
        raise DataError(f"unknown key (valid: {', '.join(valid)}{also})", f"{source}: {at}")


def positions(
    source: str,
    value: Any,
    path: str,
    *,
    dims: tuple[int, ...] = (2, 3),
    names: str = "",
    min_count: int = 1,
) -> NDArray[np.float64]:
    """A JSON list of coordinate lists as an (n, d) float array, every value checked.

    Parameters
    ----------
    source : str
    value : object
        The parsed JSON value.
    path : str
        Its JSON path, for messages (``polylines[3].points``).
    dims : tuple of int
        The lengths allowed for one position.
    names : str
        Prefix of the coordinate names in messages (``"n"``: nx, ny).
    min_count : int
        Fewest positions accepted.

    Raises
    ------
    DataError
        ``file.json: polylines[3].points[7]: y is not a number: "1"``, ...
    """
    if isinstance(value, PackedPositions):
        array = value.array
        if array.shape[1] not in dims or len(array) < min_count or not np.isfinite(array).all():
            raise Unpacked(path)
        return array
    fast = _fast_positions(value, dims, min_count)
    if fast is not None:
        return fast
    # Something is wrong: find the first bad position and say what.
    shape = " or ".join(f"[{', '.join(names + c for c in 'xyz'[:d])}]" for d in dims)
    if not isinstance(value, list):
        raise DataError(f"expected a list of {shape}, got {describe(value)}", f"{source}: {path}")
    if len(value) < min_count:
        n = len(value)
        empty = "no normals" if names == "n" else "no points"
        need = empty if not n else f"{n} position{'s' if n > 1 else ''}, needs {min_count}"
        raise DataError(need, f"{source}: {path}")
    dim = 0
    for i, p in enumerate(value):
        at = f"{source}: {path}[{i}]"
        if not isinstance(p, list) or len(p) not in dims:
            raise DataError(f"expected {shape}, got {describe(p)}", at)
        if dim and len(p) != dim:
            raise DataError(f"{len(p)} coordinates, but the ones before have {dim}", at)
        dim = len(p)
        for c, v in zip("xyz", p, strict=False):
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise DataError(f"{names}{c} is not a number: {describe(v)}", at)
            try:
                finite = math.isfinite(v)
            except OverflowError:  # an int too large for a float
                finite = False
            if not finite:
                raise DataError(f"{names}{c} is not a finite number", at)
    return np.array(value, dtype=np.float64)


def _fast_positions(
    value: Any, dims: tuple[int, ...], min_count: int
) -> NDArray[np.float64] | None:
    """The array when ``value`` is a good list of positions, else None (whole-list checks)."""
    if not isinstance(value, list) or len(value) < min_count or not value:
        return None
    # Types first: numpy would take "1.5" and true as numbers.
    if set(map(type, value)) != {list}:
        return None
    if not set(map(type, itertools.chain.from_iterable(value))) <= {int, float}:
        return None
    try:
        out = np.array(value, dtype=np.float64)
    except (ValueError, OverflowError):  # ragged, or an int beyond float range
        return None
    if out.ndim != 2 or out.shape[1] not in dims or not np.isfinite(out).all():
        return None
    return out
