"""JSON values: parsing, and the checks both JSON layouts share."""

from __future__ import annotations

import itertools
import json
import math
import re
from typing import Any

import numpy as np
from numpy.typing import NDArray

from circlesub.errors import DataError, cut, quoted, shown
from circlesub.readers.base import utf8_text

# An integer this long is beyond float range anyway; int() of a longer one may raise
# (Python's limit on digits, 640 at the lowest).
_LONGEST_INT = 600
# A \uD800-\uDFFF escape: the text may hold a lone surrogate (not encodable).
_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")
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
