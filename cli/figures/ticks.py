"""Axis ticks: nice steps, their values and their labels."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from circlesub.figures.layout import (
    TICK_SIZE,
    X_TICK_SPACING,
    Y_TICK_SPACING,
    text_width,
)
from circlesub.figures.paths import FloatArray
from circlesub.io.numfmt import format_fixed_list
from circlesub.schemes import numerics

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def nice_step(span: float, count: int) -> float:
    """The "nice" step (1, 2 or 5 times a power of ten) giving about ``count`` ticks.

    Heckbert's nice numbers (Graphics Gems, 1990): the raw step ``span / count`` is
    rounded to the nearest 1, 2, 5 or 10 times its power of ten.

    Parameters
    ----------
    span : float
        ``hi - lo`` of the axis, positive and finite.
    count : int
        Wanted number of intervals, at least 1.
    """
    raw = span / max(count, 1)
    exponent = numerics.exponent10(raw)
    fraction = float(_shift10(raw, -exponent))
    if fraction < 1.5:
        nice = 1.0
    elif fraction < 3.0:
        nice = 2.0
    elif fraction < 7.0:
        nice = 5.0
    else:
        nice = 10.0
    return float(_shift10(nice, exponent))


@dataclass(frozen=True)
class Ticks:
    """Tick positions on an axis and their labels.

    Attributes
    ----------
    values : (k,) float
        Multiples of ``step`` inside ``[lo, hi]`` of the axis.
    step : float
    labels : list of str
        The values divided by ``10**exponent``, fixed-point, as few decimals as the
        step needs.
    exponent : int
        The power of ten factored out of the labels (0 unless they would be long);
        the axis label shows it as ``×10ⁿ``.
    """

    values: FloatArray
    step: float
    labels: list[str]
    exponent: int

    @property
    def widest(self) -> float:
        """Estimated width in px of the longest label at :data:`TICK_SIZE`."""
        return text_width(max(self.labels, key=len, default=""), TICK_SIZE)


def ticks(lo: float, hi: float, count: int) -> Ticks:
    """Nice ticks for the axis ``[lo, hi]`` (``lo < hi``), about ``count`` intervals."""
    return ticks_every(lo, hi, nice_step(hi - lo, count))


def ticks_every(lo: float, hi: float, step: float) -> Ticks:
    """The multiples of ``step`` in ``[lo, hi]``, labelled."""
    first = math.ceil(lo / step - 1e-9)
    last = math.floor(hi / step + 1e-9)
    values = np.arange(first, last + 1, dtype=np.float64) * step
    values[values == 0] = 0.0  # no -0
    return Ticks(values, step, *_labels(values, step))


def fitting_ticks(lo: float, hi: float, count: int, *, vertical: bool, length: float) -> Ticks:
    """Ticks for ``[lo, hi]`` whose labels do not touch along an axis ``length`` px long."""
    for n in range(count, 0, -1):
        t = ticks(lo, hi, n)
        spacing = t.step / (hi - lo) * length
        need = Y_TICK_SPACING * TICK_SIZE if vertical else t.widest + X_TICK_SPACING
        if spacing >= need or n == 1:
            return t
    raise AssertionError("unreachable")


def _labels(values: FloatArray, step: float) -> tuple[list[str], int]:
    top = float(np.abs(values).max()) if values.size else 0.0
    exponent = 0
    if top >= 1e5 or (top > 0 and step < 1e-3):
        exponent = numerics.exponent10(top)
    mantissa_step = float(_shift10(step, -exponent))
    decimals = min(max(0, -numerics.exponent10(mantissa_step * _NEARLY_TEN_TIMES)), 12)
    return format_fixed_list(_shift10(values, -exponent), decimals), exponent


#: 10**1e-9: a mantissa this close below a power of ten counts as that power.
_NEARLY_TEN_TIMES = 1.0000000023025851


def _shift10(x: FloatArray | float, exponent: int) -> FloatArray | float:
    """``x * 10**exponent``, one correctly rounded product or quotient by an integer
    power of ten (no ``pow``), without overflowing the power itself."""
    if abs(exponent) > 300:
        half = exponent // 2
        return _shift10(_shift10(x, half), exponent - half)
    return x * float(10**exponent) if exponent >= 0 else x / float(10**-exponent)


def times_ten(exponent: int) -> str:
    """`` (×10ⁿ)`` for a label, or ``""`` for exponent 0."""
    return f" (×10{str(exponent).translate(_SUPERSCRIPT)})" if exponent else ""
