"""circlesub.records.record means what dataclasses.dataclass means (init, defaults,
eq, hash, repr, freezing, fields, replace, __post_init__), without compiling code."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest

from circlesub import records
from circlesub.records import FrozenInstanceError, record


def twins(frozen: bool, eq: bool) -> tuple[Any, Any]:
    """The same class body as a record and as a dataclass."""

    def body(field: Any) -> type:
        class Point:
            x: float
            y: float = 0.0
            tags: list = field(default_factory=list, compare=False, repr=False)
            label: str = field(default="p", compare=False)

        return Point

    ours = record(frozen=frozen, eq=eq)(body(records.field))
    theirs = dataclasses.dataclass(frozen=frozen, eq=eq)(body(dataclasses.field))
    return ours, theirs


CALLS: list[tuple[tuple[Any, ...], dict[str, Any]]] = [
    ((1.0,), {}),
    ((1.0, 2.0), {}),
    ((1.0, 2.0, ["a"], "q"), {}),
    ((), {"x": 1.0}),
    ((1.0,), {"label": "q", "tags": [1]}),
    ((), {"tags": [2], "y": 3.0, "x": 4.0}),
]

BAD_CALLS: list[tuple[tuple[Any, ...], dict[str, Any]]] = [
    ((), {}),
    ((1.0, 2.0, [], "q", 5), {}),
    ((1.0,), {"x": 2.0}),
    ((1.0,), {"z": 2.0}),
    ((), {"y": 2.0}),
]


@pytest.mark.parametrize("frozen", [False, True])
@pytest.mark.parametrize("eq", [False, True])
def test_a_record_behaves_as_the_dataclass(frozen: bool, eq: bool) -> None:
    ours, theirs = twins(frozen, eq)
    for args, kwargs in CALLS:
        a, da = ours(*args, **kwargs), theirs(*args, **kwargs)
        assert repr(a).split(".")[-1] == repr(da).split(".")[-1]
        assert vars(a) == vars(da)
    for args, kwargs in BAD_CALLS:
        with pytest.raises(TypeError):
            theirs(*args, **kwargs)
        with pytest.raises(TypeError):
            ours(*args, **kwargs)
    a, b, c = ours(1.0, 2.0, ["a"]), ours(1.0, 2.0, ["b"]), ours(1.0, 3.0)
    da, db, dc = theirs(1.0, 2.0, ["a"]), theirs(1.0, 2.0, ["b"]), theirs(1.0, 3.0)
    assert (a == b, a == c, a == a, a != c) == (da == db, da == dc, da == da, da != dc)
    assert (a == (1.0, 2.0)) == (da == (1.0, 2.0))
    assert (ours.__hash__ is None) == (theirs.__hash__ is None)
    if ours.__hash__ is not None and eq:
        assert hash(a) == hash(da) == hash(b)
    assert records.fields(a) == records.fields(ours) == ("x", "y", "tags", "label")
    assert ours.__match_args__ == theirs.__match_args__
    assert (ours.y, ours.label, hasattr(ours, "tags")) == (0.0, "p", hasattr(theirs, "tags"))
    moved = records.replace(a, y=5.0)
    assert (moved.x, moved.y, moved.tags, moved.label) == (1.0, 5.0, ["a"], "p")
    with pytest.raises(TypeError):
        records.replace(a, z=1.0)
    if frozen:
        with pytest.raises(FrozenInstanceError):
            a.x = 3.0
        with pytest.raises(FrozenInstanceError):
            del a.x
        with pytest.raises(dataclasses.FrozenInstanceError):
            da.x = 3.0
    else:
        a.x = 3.0
        assert a.x == 3.0


def test_each_instance_gets_its_own_factory_default() -> None:
    ours, _ = twins(False, True)
    one, other = ours(1.0), ours(1.0)
    one.tags.append(1)
    assert other.tags == []


def test_the_repr_names_the_class_and_the_shown_fields() -> None:
    ours, _ = twins(True, True)
    assert repr(ours(1.5, tags=[1])).endswith("Point(x=1.5, y=0.0, label='p')")


def test_post_init_runs_after_the_fields_and_may_set_derived_ones() -> None:
    @record(frozen=True)
    class Span:
        start: int
        stop: int
        length: int = 0

        def __post_init__(self) -> None:
            if self.stop < self.start:
                raise ValueError("backwards")
            object.__setattr__(self, "length", self.stop - self.start)

    assert Span(2, 5).length == 3
    assert records.replace(Span(2, 5), stop=9).length == 7
    with pytest.raises(ValueError, match="backwards"):
        Span(5, 2)


def test_a_class_keeps_its_own_methods() -> None:
    @record(frozen=True)
    class Tagged:
        name: str

        def __repr__(self) -> str:
            return f"<{self.name}>"

        def __eq__(self, other: object) -> bool:
            return isinstance(other, Tagged) and other.name.lower() == self.name.lower()

        def __hash__(self) -> int:
            return hash(self.name.lower())

    assert repr(Tagged("A")) == "<A>"
    assert Tagged("A") == Tagged("a") and len({Tagged("A"), Tagged("a")}) == 1


def test_an_eq_of_its_own_leaves_a_mutable_record_unhashable() -> None:
    def body() -> type:
        class Box:
            size: int

            def __eq__(self, other: object) -> bool:
                return getattr(other, "size", None) == self.size

        return Box

    ours, theirs = record(body()), dataclasses.dataclass(body())
    assert ours.__hash__ is None and theirs.__hash__ is None
    assert ours(3) == theirs(3)


def test_definitions_dataclasses_refuse_are_refused() -> None:
    with pytest.raises(TypeError, match="required field after a default"):

        @record
        class Late:
            a: int = 1
            b: int

    with pytest.raises(ValueError, match="mutable default"):

        @record
        class Shared:
            a: list = []  # noqa: RUF012

    with pytest.raises(ValueError, match="both"):
        records.field(default=1, default_factory=list)

    @record
    class Base:
        a: int

    with pytest.raises(TypeError, match="cannot extend"):

        @record
        class Child(Base):
            b: int
