"""End conditions of open polylines (docs/mathematics.md section 4).

An end condition can be spelled as text, ``NAME`` or ``NAME:X,Y[,Z]``
(``"not-a-knot"``, ``"fixed-direction:1,0"``: the command line's ``--start/--end``),
an :class:`EndKind`, a mapping (``{"type": "fixed-direction", "tangent": [1, 0]}``: the
YAML config) or an :class:`EndCondition`; :meth:`EndCondition.parse` is the one
parser that turns every spelling into the one canonical form, for the Python API,
the command line and the config alike. :class:`Ends` holds the conditions of a whole
batch as arrays. What each condition does, scheme by scheme: docs/end-conditions.md.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from circlesub.schemes.errors import SchemeError, brief


class EndKind(StrEnum):
    NATURAL = "natural"
    CONSTANT_CURVATURE = "constant-curvature"
    NOT_A_KNOT = "not-a-knot"
    FIXED_DIRECTION = "fixed-direction"
    DUMMY_POINT = "dummy-point"

    @property
    def code(self) -> int:
        return list(EndKind).index(self)

    @classmethod
    def get(cls, name: str | EndKind) -> EndKind:
        """The kind called ``name``; an unknown name lists the valid ones."""
        if isinstance(name, EndKind):
            return name
        try:
            return cls(str(name).strip().lower().replace("_", "-"))
        except ValueError:
            valid = ", ".join(k.value for k in cls)
            raise SchemeError(f"unknown end condition {brief(name)}; valid: {valid}") from None


#: What each kind needs beside its name.
_VECTOR_KEY = {EndKind.FIXED_DIRECTION: "tangent", EndKind.DUMMY_POINT: "point"}


@dataclass(frozen=True)
class EndCondition:
    """One end condition in canonical form.

    Attributes
    ----------
    kind : EndKind
    vector : tuple of float or None
        The tangent (``fixed-direction``, direction of travel from the first point
        towards the last, at either end) or the extra point (``dummy-point``, before
        the first point at the start, after the last at the end); None otherwise.
    """

    kind: EndKind
    vector: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        key = _VECTOR_KEY.get(self.kind)
        if key is None:
            if self.vector is not None:
                raise SchemeError(f"end condition {self.kind.value} takes no vector")
            return
        if self.vector is None:
            raise SchemeError(f"end condition {self.kind.value} needs a {key}")
        v = np.asarray(self.vector, dtype=np.float64)
        if v.shape not in ((2,), (3,)) or not np.all(np.isfinite(v)):
            raise SchemeError(f"{self.kind.value} {key} must be 2 or 3 finite numbers")
        if self.kind is EndKind.FIXED_DIRECTION and not np.any(v):
            raise SchemeError("fixed-direction tangent must not be zero")

    @classmethod
    def parse(cls, value: Any) -> EndCondition:
        """Normalise any accepted spelling of an end condition (see the module docstring).

        Raises
        ------
        SchemeError
            Naming what is wrong: an unknown name (listing the valid ones), a vector
            where the kind takes none or none where it needs one, a vector that is not
            2 or 3 finite numbers, a zero tangent.
        """
        if isinstance(value, EndCondition):
            return value
        if isinstance(value, EndKind):
            return cls(value)
        if isinstance(value, str):
            return cls._parse_text(value)
        if isinstance(value, Mapping):
            if "type" not in value:
                raise SchemeError("an end condition mapping needs a 'type'")
            kind = EndKind.get(value["type"])
            key = _VECTOR_KEY.get(kind)
            extra = set(value) - {"type"} - ({key} if key else set())
            if extra:
                allowed = f"'type' and '{key}'" if key else "only 'type'"
                raise SchemeError(
                    f"end condition {kind.value}: unknown key {brief(sorted(map(str, extra))[0])} "
                    f"(takes {allowed})"
                )
            raw = value.get(key) if key else None
            if isinstance(raw, np.ndarray):
                raw = raw.tolist()
            if raw is not None and not (
                isinstance(raw, Sequence) and all(_is_number(x) for x in raw)
            ):
                raise SchemeError(f"{kind.value} {key} must be a list of 2 or 3 numbers")
            return cls(kind, None if raw is None else tuple(float(x) for x in raw))
        raise SchemeError(f"cannot read an end condition from {brief(value)}")

    @classmethod
    def _parse_text(cls, text: str) -> EndCondition:
        """``NAME`` or ``NAME:X,Y[,Z]`` (the vector of ``fixed-direction``/``dummy-point``)."""
        name, colon, numbers = text.partition(":")
        kind = EndKind.get(name)
        if not colon:
            return cls(kind)
        if kind not in _VECTOR_KEY:
            raise SchemeError(
                f"{kind.value} takes no vector (only fixed-direction and dummy-point do)"
            )
        try:
            vector = tuple(float(x) for x in numbers.split(","))
        except ValueError:
            raise SchemeError(f"{brief(numbers)} is not a list of numbers like 1,0") from None
        return cls(kind, vector)

    def to_text(self) -> str:
        """The command line's spelling of this condition (``NAME[:X,Y[,Z]]``)."""
        if self.vector is None:
            return self.kind.value
        return f"{self.kind.value}:{','.join(repr(x) for x in self.vector)}"

    def to_config(self) -> str | dict[str, Any]:
        """The YAML/JSON spelling of this condition."""
        key = _VECTOR_KEY.get(self.kind)
        if key is None:
            return self.kind.value
        return {"type": self.kind.value, key: list(self.vector or ())}


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


@dataclass(frozen=True, eq=False)
class Ends:
    """The end conditions of every polyline of a batch, as arrays.

    Attributes
    ----------
    kind : (2, m) int
        ``EndKind.code`` at the start (row 0) and end (row 1) of each polyline.
    vector : (2, m, d) float
        The tangent (as a unit vector) or dummy point (zeros where the kind takes none).
    """

    kind: NDArray[np.int8]
    vector: NDArray[np.float64]

    @classmethod
    def build(
        cls,
        start: EndCondition | Sequence[EndCondition],
        end: EndCondition | Sequence[EndCondition],
        count: int,
        dim: int,
    ) -> Ends:
        """Arrays from one condition per end (broadcast) or one per polyline."""
        kind = np.zeros((2, count), dtype=np.int8)
        vector = np.zeros((2, count, dim))
        for row, spec in enumerate((start, end)):
            conds = [spec] * count if isinstance(spec, EndCondition) else list(spec)
            if len(conds) != count:
                raise SchemeError(f"{len(conds)} end conditions for {count} polylines")
            uniq = {c: i for i, c in enumerate(dict.fromkeys(conds))}
            codes = np.array([uniq[c] for c in conds], dtype=np.intp)
            for cond, i in uniq.items():
                rows = codes == i
                kind[row, rows] = cond.kind.code
                if cond.vector is not None:
                    v = np.zeros(dim)
                    given = np.asarray(cond.vector)
                    if len(given) > dim and np.any(given[dim:]):
                        raise SchemeError(
                            f"{cond.kind.value} vector {list(cond.vector)} has more "
                            f"dimensions than the {dim}D polyline"
                        )
                    v[: min(dim, len(given))] = given[:dim]
                    if cond.kind is EndKind.FIXED_DIRECTION:  # only its direction counts
                        v /= np.abs(v).max()
                        v /= np.sqrt((v * v).sum())
                    vector[row, rows] = v
        return cls(kind, vector)

    def mask(self, kind: EndKind) -> NDArray[np.bool_]:
        """(2, m) where the condition is ``kind``."""
        return self.kind == kind.code

    def select(self, keep: NDArray[np.intp]) -> Ends:
        return Ends(self.kind[:, keep], self.vector[:, keep])
