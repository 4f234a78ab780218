"""The numpydoc ``Examples`` of the core's public API run as doctests."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import circlesub.schemes

MODULES = ["circlesub.schemes"] + [
    f"circlesub.schemes.{m.name}" for m in pkgutil.iter_modules(circlesub.schemes.__path__)
]


@pytest.mark.parametrize("name", MODULES)
def test_examples(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_the_package_has_examples() -> None:
    assert doctest.testmod(circlesub.schemes).attempted > 0
