"""The core's public API: every name of :data:`circlesub.schemes.__all__` is the one of
the module that defines it, and the registry's table of modules (imported on demand)
matches the scheme classes."""

from __future__ import annotations

import importlib

import pytest

import circlesub.schemes
from circlesub.schemes import registry


def test_every_built_in_scheme_is_where_the_registry_says() -> None:
    """The registry's table of modules (imported on demand) matches the classes."""
    for name, module in registry.BUILT_IN.items():
        importlib.import_module(module)
        cls = registry.scheme_class(name)
        assert (cls.name, cls.__module__) == (name, module)
    built_in = [n for n in registry._REGISTRY if n in registry.BUILT_IN]
    assert sorted(built_in) == sorted(registry.BUILT_IN)
    assert circlesub.schemes.scheme_names()[: len(registry.BUILT_IN)] == list(registry.BUILT_IN)


def test_the_lazy_public_names_are_the_modules_own() -> None:
    for name in circlesub.schemes.__all__:
        assert name in dir(circlesub.schemes)
        assert getattr(circlesub.schemes, name) is not None
    for name, module in circlesub.schemes._LAZY.items():
        assert name in circlesub.schemes.__all__
        own = importlib.import_module(f"circlesub.schemes.{module}")
        assert getattr(circlesub.schemes, name) is getattr(own, name)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        circlesub.schemes.nothing  # noqa: B018
