"""Records: classes of named fields, as :func:`dataclasses.dataclass` makes them, but
made without compiling code.

Python 3.11's dataclasses compile every method they generate from source text when the
class is created: ``__init__`` always, and ``__setattr__`` and ``__delattr__`` for a
frozen class, 0.15-0.3 ms a class on this machine. The command line has some 40 classes
of fields on a tiny job's path, and their creation was 17 ms of the 45 ms that job spends
beyond importing numpy and click (docs/performance.md). A record's methods are functions
shared by every record instead, reading the class's table of fields:

- ``__init__`` takes the fields in order, by position or by name, with their defaults
  (``field(default_factory=...)`` is called per instance), then calls
  ``__post_init__`` if the class has one; its errors are ``TypeError`` s as a function
  call's would be. Filling ``__dict__`` directly, it also works for frozen records,
  whose ``__post_init__`` sets derived fields with ``object.__setattr__``;
- ``__eq__``: equal when of the same class and equal field by field (the fields with
  ``compare=True``), ``NotImplemented`` against anything else;
- ``__hash__``: the hash of those fields' tuple when frozen, unhashable when not (a
  record's own ``__hash__`` is kept), the object's identity with ``eq=False``;
- ``__repr__``: ``Name(field=value, ...)`` over the fields with ``repr=True``;
- frozen records raise :class:`FrozenInstanceError` on assignment and deletion.

This is what :func:`dataclasses.dataclass` gives for the options records use (a class's
own ``__eq__`` or ``__repr__`` is kept, as there). What records do not have: ``order``,
``slots``, ``kw_only``, ``InitVar``, ``ClassVar`` fields, inheritance from another
record, and dataclasses' own functions (use :func:`fields` and :func:`replace`).
Type checkers see records as dataclasses (``dataclass_transform``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, NoReturn, TypeVar, dataclass_transform, overload

T = TypeVar("T")


class FrozenInstanceError(AttributeError):
    """An assignment to, or deletion of, an attribute of a frozen record."""


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


MISSING: Any = _Missing()


class Field:
    """How :func:`field` describes a field: its default, and whether it is compared and
    shown."""

    __slots__ = ("compare", "default", "default_factory", "repr")

    def __init__(
        self, default: Any, default_factory: Callable[[], Any] | Any, repr: bool, compare: bool
    ) -> None:
        if default is not MISSING and default_factory is not MISSING:
            raise ValueError("a field cannot have both a default and a default_factory")
        self.default = default
        self.default_factory = default_factory
        self.repr = repr
        self.compare = compare


@overload
def field(*, default: T, repr: bool = True, compare: bool = True) -> T: ...


@overload
def field(*, default_factory: Callable[[], T], repr: bool = True, compare: bool = True) -> T: ...


@overload
def field(*, repr: bool = True, compare: bool = True) -> Any: ...


def field(
    *,
    default: Any = MISSING,
    default_factory: Any = MISSING,
    repr: bool = True,
    compare: bool = True,
) -> Any:
    """A field with more to say than its default, as :func:`dataclasses.field`."""
    return Field(default, default_factory, repr, compare)


def fields(record: Any) -> tuple[str, ...]:
    """The names of a record's (or a record class's) fields, in order."""
    names: tuple[str, ...] = record.__record_fields__
    return names


def replace(record: T, /, **changes: Any) -> T:
    """A new record of the same class with ``changes`` to its fields, as
    :func:`dataclasses.replace` (``__post_init__`` runs again)."""
    values = {name: getattr(record, name) for name in record.__record_fields__}  # type: ignore[attr-defined]
    values.update(changes)
    return record.__class__(**values)


def _init(self: Any, *args: Any, **kwargs: Any) -> None:
    cls = self.__class__
    names = cls.__record_fields__
    if len(args) == len(names) and not kwargs:
        self.__dict__.update(zip(names, args, strict=True))
    else:
        self.__dict__.update(_bind(cls, args, kwargs))
    if cls.__record_post_init__:
        self.__post_init__()


def _bind(cls: Any, args: tuple[Any, ...], kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The fields' values, from arguments given by position and by name, and the
    defaults; a ``TypeError`` as a call of a function would raise it."""
    names: tuple[str, ...] = cls.__record_fields__
    name = cls.__qualname__
    if len(args) > len(names):
        raise TypeError(f"{name}() takes {len(names)} arguments but {len(args)} were given")
    values = dict(cls.__record_plain__)
    values.update(zip(names, args, strict=False))
    if kwargs:
        if not kwargs.keys() <= cls.__record_defaults__.keys():
            unexpected = next(key for key in kwargs if key not in cls.__record_defaults__)
            raise TypeError(f"{name}() got an unexpected keyword argument {unexpected!r}")
        if args and not kwargs.keys().isdisjoint(names[: len(args)]):
            twice = next(key for key in names[: len(args)] if key in kwargs)
            raise TypeError(f"{name}() got multiple values for argument {twice!r}")
        values.update(kwargs)
    if len(values) < len(names):
        for key, factory in cls.__record_factories__:
            if key not in values:
                values[key] = factory()
        missing = [repr(key) for key in names if key not in values]
        if missing:
            raise TypeError(f"{name}() missing required arguments: {', '.join(missing)}")
    return values


def _compared(self: Any) -> tuple[Any, ...]:
    return tuple([getattr(self, name) for name in self.__record_compare__])


def _eq(self: Any, other: object) -> bool:
    if other.__class__ is self.__class__:
        return _compared(self) == _compared(other)
    return NotImplemented


def _hash(self: Any) -> int:
    return hash(_compared(self))


def _repr(self: Any) -> str:
    cls = self.__class__
    shown = ", ".join([f"{name}={getattr(self, name)!r}" for name in cls.__record_repr__])
    return f"{cls.__qualname__}({shown})"


def _frozen_setattr(self: Any, name: str, value: Any) -> NoReturn:
    raise FrozenInstanceError(f"cannot assign to field {name!r}")


def _frozen_delattr(self: Any, name: str) -> NoReturn:
    raise FrozenInstanceError(f"cannot delete field {name!r}")


def _make(cls: type[T], frozen: bool, eq: bool) -> type[T]:
    own = cls.__dict__
    if any(hasattr(base, "__record_fields__") for base in cls.__mro__[1:]):
        raise TypeError(f"{cls.__qualname__}: a record cannot extend another record")
    # Per field, its default: MISSING (required), a value, or the Field of a factory.
    defaults: dict[str, Any] = {}
    shown, compared = [], []
    for name in own.get("__annotations__", {}):
        spec = own.get(name, MISSING)
        if not isinstance(spec, Field):
            spec = Field(spec, MISSING, True, True)
        elif spec.default is MISSING:
            delattr(cls, name)  # as dataclasses leave it: no class attribute
        else:
            setattr(cls, name, spec.default)
        if spec.default_factory is not MISSING:
            defaults[name] = spec
        elif spec.default is not MISSING and spec.default.__class__.__hash__ is None:
            raise ValueError(f"{cls.__qualname__}.{name}: a mutable default; use default_factory")
        elif spec.default is MISSING and any(d is not MISSING for d in defaults.values()):
            raise TypeError(f"{cls.__qualname__}.{name}: a required field after a default")
        else:
            defaults[name] = spec.default
        if spec.repr:
            shown.append(name)
        if spec.compare:
            compared.append(name)
    table = {
        "__record_fields__": tuple(defaults),
        "__record_defaults__": defaults,
        "__record_plain__": {
            k: d for k, d in defaults.items() if d is not MISSING and not isinstance(d, Field)
        },
        "__record_factories__": tuple(
            (k, d.default_factory) for k, d in defaults.items() if isinstance(d, Field)
        ),
        "__record_repr__": tuple(shown),
        "__record_compare__": tuple(compared),
        "__record_post_init__": "__post_init__" in own,
        "__match_args__": tuple(defaults),
        "__init__": _init,
    }
    if "__repr__" not in own:
        table["__repr__"] = _repr
    if frozen:
        table["__setattr__"] = _frozen_setattr
        table["__delattr__"] = _frozen_delattr
    if eq:
        if "__eq__" not in own:
            table["__eq__"] = _eq
        # A class body that defines __eq__ gets __hash__ = None: not a hash of its own.
        if own.get("__hash__", None) is None:
            table["__hash__"] = _hash if frozen else None
    for key, value in table.items():
        setattr(cls, key, value)
    return cls


@overload
def record(cls: type[T], /) -> type[T]: ...


@overload
def record(*, frozen: bool = False, eq: bool = True) -> Callable[[type[T]], type[T]]: ...


@dataclass_transform(field_specifiers=(field,))
def record(
    cls: type[T] | None = None, /, *, frozen: bool = False, eq: bool = True
) -> type[T] | Callable[[type[T]], type[T]]:
    """The class as a record: :func:`dataclasses.dataclass` with ``frozen`` and ``eq``,
    its methods shared (the module's docstring)."""
    if cls is None:
        return lambda c: _make(c, frozen, eq)
    return _make(cls, frozen, eq)
