"""SVG ``transform`` attribute -> a 3×3 affine matrix.

A list of ``matrix(a b c d e f)``, ``translate(tx [ty])``, ``scale(sx [sy])``,
``rotate(deg [cx cy])``, ``skewX(deg)``, ``skewY(deg)``, separated by spaces or commas,
applied right to left as SVG says (the product left to right). An element's points are
mapped by the product of its ancestors' transforms and its own.
"""

from __future__ import annotations

import re

import numpy as np
from numpy.typing import NDArray

from circlesub.io.readers.svg_path import PathError, number_array
from circlesub.schemes import numerics

#: Most items in one transform list (real drawings have a few).
MAX_ITEMS = 10_000
KINDS = ("matrix", "translate", "scale", "rotate", "skewX", "skewY")
_ARGS = {
    "matrix": (6,),
    "translate": (1, 2),
    "scale": (1, 2),
    "rotate": (1, 3),
    "skewX": (1,),
    "skewY": (1,),
}
_ITEM = re.compile(r"[\s,]*([A-Za-z]+)\s*\(([^()]*)\)[\s,]*")
_SEPARATORS = re.compile(r"[\s,]*")


class TransformError(ValueError):
    """An unknown or malformed transform; the message names it."""


class TransformLimit(TransformError):
    """A transform list over :data:`MAX_ITEMS`: refused (a safety limit, not an error a
    browser would skip)."""


def parse_transform(text: str) -> NDArray[np.float64]:
    """The 3×3 matrix of an SVG transform list (identity for an empty one).

    Raises
    ------
    TransformError
    """
    m = np.eye(3)
    start = _SEPARATORS.match(text)
    assert start is not None  # it matches the empty string too
    pos = start.end()
    items = 0
    while pos < len(text):  # linear: each step matches at pos, nothing is copied
        items += 1
        if items > MAX_ITEMS:
            raise TransformLimit(f"more than {MAX_ITEMS:,} transforms in one list")
        item = _ITEM.match(text, pos)
        if item is None or item.group(1) not in _ARGS:
            shown = text[pos:].strip(" \t\r\n\f,")
            shown = shown[: shown.find(")") + 1] if ")" in shown[:40] else shown[:40]
            raise TransformError(f"unknown transform {shown!r} (valid: {', '.join(KINDS)})")
        kind = item.group(1)
        try:  # one C pass: a 50 MB argument list was 25M Python floats (19 s)
            values = number_array(item.group(2))
        except PathError as e:
            raise TransformError(f"bad transform {kind}(...): {e.message}") from None
        if len(values) not in _ARGS[kind]:
            counts = " or ".join(map(str, _ARGS[kind]))
            raise TransformError(f"{kind} takes {counts} numbers, got {len(values)}")
        m = numerics.affine(m, _matrix(kind, values.tolist()))
        pos = item.end()
    return m


def _matrix(kind: str, v: list[float]) -> NDArray[np.float64]:
    """The matrix of one transform item."""
    if kind == "matrix":
        a, b, c, d, e, f = v
        return np.array([[a, c, e], [b, d, f], [0, 0, 1]], dtype=np.float64)
    if kind == "translate":
        tx, ty = v[0], (v[1] if len(v) > 1 else 0.0)
        return np.array([[1, 0, tx], [0, 1, ty], [0, 0, 1]], dtype=np.float64)
    if kind == "scale":
        sx, sy = v[0], (v[1] if len(v) > 1 else v[0])
        return np.array([[sx, 0, 0], [0, sy, 0], [0, 0, 1]], dtype=np.float64)
    if kind == "rotate":
        cos, sin = (float(c) for c in numerics.cos_sin_degrees(v[0]))
        r = np.array([[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]], dtype=np.float64)
        if len(v) == 3:  # about (cx, cy): translate(cx cy) rotate translate(-cx -cy)
            cx, cy = v[1], v[2]
            r[0, 2] = cx - cos * cx + sin * cy
            r[1, 2] = cy - sin * cx - cos * cy
        return r
    t = float(numerics.tan_degrees(v[0]))
    if not np.isfinite(t):
        raise TransformError(f"{kind}({v[0]:g}) has no matrix (a skew of 90 degrees)")
    if kind == "skewX":
        return np.array([[1, t, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    return np.array([[1, 0, 0], [t, 1, 0], [0, 0, 1]], dtype=np.float64)


def apply(m: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    """``points`` (n, 2) mapped by the affine matrix ``m``."""
    return numerics.apply_affine(m, points)


def ignored_transform(where: str, error: TransformError) -> str:
    """The warning for a transform that does not parse, left out as browsers leave it."""
    return f"{where}: {error}; ignored, as browsers ignore it (drawn untransformed)"
