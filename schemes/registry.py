"""The scheme registry: name -> scheme class, with everything the CLI lists.

Each scheme is a subclass of :class:`Scheme` whose class variables carry its public
description; the command line lists, validates and documents from them, so nothing
about a scheme is written twice.
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from circlesub.schemes.batch import Batch, IntArray
from circlesub.schemes.ends import EndKind, Ends
from circlesub.schemes.errors import SchemeError, brief


@dataclass(frozen=True)
class Option:
    """A named scheme option: a float, or one of a few names."""

    name: str
    default: float | str
    description: str
    choices: tuple[str, ...] = ()
    bounds: tuple[float, float] = (-np.inf, np.inf)

    def validate(self, value: Any, scheme: str) -> float | str:
        if self.choices:
            text = str(value).strip().lower().replace("_", "-") if value is not None else ""
            if text not in self.choices:
                valid = ", ".join(self.choices)
                raise SchemeError(
                    f"{scheme} option {self.name}: {brief(value)} is not one of {valid}"
                )
            return text
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SchemeError(f"{scheme} option {self.name} must be a number, not {brief(value)}")
        low, high = self.bounds
        if not (np.isfinite(value) and low <= value <= high):
            limits = f"from {low:g} to {high:g}" if np.isfinite(low) else "finite"
            raise SchemeError(f"{scheme} option {self.name} must be {limits}, not {brief(value)}")
        return float(value)


class Scheme(ABC):
    """One subdivision scheme with its option values fixed.

    Subclasses set the class variables and implement :meth:`step`, which maps a
    validated, scale-normalised batch to the batch one level finer. Option values are
    read by name from :attr:`values` (``self.values["tension"]``); they are not
    attributes, so that any misspelt attribute is an error a type checker reports.
    """

    name: ClassVar[str]
    description: ClassVar[str]
    interpolating: ClassVar[bool]
    circle_preserving: ClassVar[bool]
    dimensions: ClassVar[tuple[int, ...]] = (2, 3)
    end_conditions: ClassVar[tuple[EndKind, ...]]
    default_end: ClassVar[EndKind]
    options: ClassVar[tuple[Option, ...]] = ()
    experimental: ClassVar[bool] = False
    uses_normals: ClassVar[bool] = False
    min_points_open: ClassVar[int] = 2
    min_points_closed: ClassVar[int] = 3
    #: One step turns an open polyline of ``n`` points into ``2n + open_extra``.
    open_extra: ClassVar[int] = -1

    def __init__(self, **values: Any) -> None:
        known = {o.name: o for o in self.options}
        for key in values:
            if key not in known:
                valid = ", ".join(known) or "none"
                raise SchemeError(
                    f"{self.name} takes no option {brief(key)}; its options: {valid}"
                )
        self.values: dict[str, float | str] = {
            o.name: o.validate(values[o.name], self.name) if o.name in values else o.default
            for o in self.options
        }

    def __repr__(self) -> str:
        return (
            f"get_scheme({self.name!r}{''.join(f', {k}={v!r}' for k, v in self.values.items())})"
        )

    @property
    def label(self) -> str:
        """The name and option values, e.g. ``four-point (tension=0.0625)``."""
        if not self.values:
            return self.name
        return f"{self.name} ({', '.join(f'{k}={v}' for k, v in self.values.items())})"

    def check_end(self, kind: EndKind) -> None:
        if kind not in self.end_conditions:
            valid = ", ".join(k.value for k in self.end_conditions)
            raise SchemeError(
                f"{self.name} does not take end condition {kind.value}; it takes: {valid}"
            )

    def sizes_after(self, sizes: IntArray, closed: np.ndarray, depth: int) -> IntArray:
        """Point counts of each polyline after ``depth`` steps.

        Closed polylines double; open ones follow ``n -> 2n + x``, which after ``k``
        steps gives ``(n + x) 2^k - x``.
        """
        sizes = np.asarray(sizes, dtype=np.int64)
        x = self.open_extra
        return np.where(closed, sizes * 2**depth, (sizes + x) * 2**depth - x)

    def total_after(self, sizes: IntArray, closed: np.ndarray, depth: int) -> int:
        """Total point count after ``depth`` steps, exact for any depth (Python ints)."""
        sizes = np.asarray(sizes, dtype=np.int64)
        closed = np.asarray(closed, dtype=bool)
        x = self.open_extra
        n_closed = int(sizes[closed].sum())
        n_open, m_open = int(sizes[~closed].sum()), int((~closed).sum())
        return 2**depth * (n_closed + n_open + x * m_open) - x * m_open

    def input_mask(self, refined: Batch, depth: int | IntArray) -> NDArray[np.bool_]:
        """Which points of ``refined`` are the input's own points.

        ``refined`` is what ``depth`` steps (one depth, or one per polyline) made of a
        validated batch. Interpolating schemes keep every old point, so input point
        ``i`` lands at ``i 2^depth``; the approximating ones keep only the two end
        points of open polylines; at depth 0 every point is an input point.

        Examples
        --------
        >>> from circlesub.schemes import Batch, get_scheme, refine
        >>> line = Batch.from_polylines([[[0, 0], [1, 0], [2, 0]]])
        >>> scheme = get_scheme("four-point")
        >>> scheme.input_mask(refine(line, scheme, 1), 1).tolist()
        [True, False, True, False, True]
        """
        topo = refined.topology
        depth = np.asarray(depth, dtype=np.intp)
        per_point = depth if depth.ndim == 0 else depth[topo.seg]
        if self.interpolating:
            return (topo.local & ((1 << per_point) - 1)) == 0
        ends = (topo.local == 0) | topo.is_last
        return (ends & ~refined.closed[topo.seg]) | (per_point == 0)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scheme):
            return NotImplemented
        return type(self) is type(other) and self.values == other.values

    def __hash__(self) -> int:
        return hash((self.name, tuple(self.values.items())))

    @abstractmethod
    def step(self, batch: Batch, ends: Ends) -> Batch:
        """One level of refinement of a validated batch."""


_REGISTRY: dict[str, type[Scheme]] = {}

#: The built-in schemes in listing order (the classics first), each with the module that
#: registers it. A scheme's module is imported the first time the scheme is asked for,
#: so that a job loads only the kernels it runs (start-up, docs/performance.md).
BUILT_IN: dict[str, str] = {
    "four-point": "circlesub.schemes.linear",
    "chaikin": "circlesub.schemes.linear",
    "cubic-bspline": "circlesub.schemes.linear",
    "circle-four-point": "circlesub.schemes.circle4",
    "circle-fit": "circlesub.schemes.circlefit",
    "conic-fit": "circlesub.schemes.conicfit",
}

S = TypeVar("S", bound=type[Scheme])


def register(cls: S) -> S:
    """Class decorator adding a scheme to the registry under ``cls.name``."""
    if cls.name in _REGISTRY:
        raise ValueError(f"scheme {cls.name!r} registered twice")
    _REGISTRY[cls.name] = cls
    return cls


def scheme_names() -> list[str]:
    """Every scheme's name: the built-in ones, then any registered since, in that order."""
    return [*BUILT_IN, *(name for name in _REGISTRY if name not in BUILT_IN)]


def scheme_class(name: str) -> type[Scheme]:
    """The class registered as ``name``; an unknown name lists the valid ones."""
    key = str(name).strip().lower().replace("_", "-")
    if key not in _REGISTRY and key in BUILT_IN:
        importlib.import_module(BUILT_IN[key])
    if key in _REGISTRY:
        return _REGISTRY[key]
    import difflib

    names = scheme_names()
    close = difflib.get_close_matches(key, names, n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    raise SchemeError(f"unknown scheme {brief(str(name))}{hint}; valid: {', '.join(names)}")


def get_scheme(name: str | Scheme, **options: Any) -> Scheme:
    """A scheme instance from its name and options (or the instance itself).

    Examples
    --------
    >>> from circlesub.schemes import get_scheme
    >>> get_scheme("four-point", tension=0.05).label
    'four-point (tension=0.05)'
    """
    if isinstance(name, Scheme):
        if options:
            return type(name)(**{**name.values, **options})
        return name
    return scheme_class(name)(**options)


Kernel = Callable[[Batch, Ends], Batch]
