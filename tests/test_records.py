"""circlesub.records.record means what dataclasses.dataclass means (eq, hash, repr,
freezing, fields, replace), with fewer compiled methods."""

from __future__ import annotations

import dataclasses

import pytest

from circlesub.records import record


def twins(frozen: bool, eq: bool):
    def body():
        class Point:
            x: float
            y: float = 0.0
            tags: list = dataclasses.field(default_factory=list, compare=False, repr=False)

        return Point

    ours = record(frozen=frozen, eq=eq)(body())
    theirs = dataclasses.dataclass(frozen=frozen, eq=eq)(body())
    return ours, theirs


@pytest.mark.parametrize("frozen", [False, True])
@pytest.mark.parametrize("eq", [False, True])
def test_a_record_behaves_as_the_dataclass(frozen: bool, eq: bool) -> None:
    ours, theirs = twins(frozen, eq)
    a, b, c = ours(1.0, 2.0, ["a"]), ours(1.0, 2.0, ["b"]), ours(1.0, 3.0)
    da, db, dc = theirs(1.0, 2.0, ["a"]), theirs(1.0, 2.0, ["b"]), theirs(1.0, 3.0)
    assert repr(a) == repr(da)
    assert (a == b, a == c, a == a) == (da == db, da == dc, da == da)
    assert (a == (1.0, 2.0)) == (da == (1.0, 2.0))
    assert (ours.__hash__ is None) == (theirs.__hash__ is None)
    if ours.__hash__ is not None and eq:
        assert hash(a) == hash(da) == hash(b)
    assert [f.name for f in dataclasses.fields(a)] == ["x", "y", "tags"]
    moved = dataclasses.replace(a, y=5.0)
    assert (moved.x, moved.y, moved.tags) == (1.0, 5.0, ["a"])
    if frozen:
        with pytest.raises(dataclasses.FrozenInstanceError):
            a.x = 3.0  # type: ignore[misc]
    else:
        a.x = 3.0
        assert a.x == 3.0


def test_the_repr_names_the_class_and_the_shown_fields() -> None:
    ours, _ = twins(True, True)
    assert repr(ours(1.5, tags=[1])).endswith("Point(x=1.5, y=0.0)")
