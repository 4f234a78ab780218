"""Records: dataclasses whose only compiled method is ``__init__``.

Python 3.11's :func:`dataclasses.dataclass` compiles every method it generates from
source text when the class is created: ``__init__``, ``__repr__``, ``__eq__`` and, for
a frozen class, ``__setattr__``, ``__delattr__`` and ``__hash__``, about 0.43 ms a
frozen class on this machine. A tiny job creates some 40 of them before it reads a
byte, a tenth of its start-up over ``import numpy``. :func:`record` lets dataclasses
build ``__init__`` (and freezing), and gives ``__eq__``, ``__hash__`` and ``__repr__``
as functions shared by every record, with dataclasses' meaning: equal when of the same
class and equal field by field (the fields with ``compare=True``), hashed as the tuple
of those fields when frozen, unhashable when not, and shown as ``Name(field=value,
...)``. :func:`dataclasses.fields`, :func:`dataclasses.replace` and
:func:`dataclasses.field` work on records as on any dataclass.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar, dataclass_transform, overload

T = TypeVar("T")


def _compared(self: Any) -> tuple[Any, ...]:
    return tuple(getattr(self, name) for name in self.__record_compare__)


def _eq(self: Any, other: object) -> bool:
    if other.__class__ is self.__class__:
        return _compared(self) == _compared(other)
    return NotImplemented


def _hash(self: Any) -> int:
    return hash(_compared(self))


def _repr(self: Any) -> str:
    cls = self.__class__
    shown = ", ".join(f"{name}={getattr(self, name)!r}" for name in cls.__record_repr__)
    return f"{cls.__qualname__}({shown})"


@overload
def record(cls: type[T], /) -> type[T]: ...


@overload
def record(*, frozen: bool = False, eq: bool = True) -> Callable[[type[T]], type[T]]: ...


@dataclass_transform(field_specifiers=(dataclasses.field,))
def record(
    cls: type[T] | None = None, /, *, frozen: bool = False, eq: bool = True
) -> type[T] | Callable[[type[T]], type[T]]:
    """:func:`dataclasses.dataclass` (``frozen``, ``eq``) with shared ``__eq__``,
    ``__hash__`` and ``__repr__``."""

    def make(c: type[T]) -> type[T]:
        own_hash = "__hash__" in c.__dict__
        made = dataclasses.dataclass(c, frozen=frozen, eq=False, repr=False)
        fields = dataclasses.fields(made)  # type: ignore[arg-type]
        setattr(made, "__record_repr__", tuple(f.name for f in fields if f.repr))  # noqa: B010
        setattr(made, "__repr__", _repr)  # noqa: B010
        if eq:
            setattr(made, "__record_compare__", tuple(f.name for f in fields if f.compare))  # noqa: B010
            setattr(made, "__eq__", _eq)  # noqa: B010
            if not own_hash:
                setattr(made, "__hash__", _hash if frozen else None)  # noqa: B010
        return made

    return make if cls is None else make(cls)
