"""How much each run tests: hypothesis profiles, example budgets that scale with the
profile in use, and parameter sweeps that ``make test`` samples.

``ci`` (the default, and ``make check``'s, as CI runs it) is derandomised; ``quick``
(``make test``, set by ``CIRCLESUB_QUICK=1``) runs a third of its examples; ``fuzz``
(``make fuzz``, set by ``CIRCLESUB_FUZZ=1``) fifty times as many. A test that needs more
(or fewer) examples than the default says so relative to the profile, with
:func:`examples`, so that every profile scales it.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

_BASE = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("ci", max_examples=60, derandomize=True, **_BASE)
settings.register_profile("quick", max_examples=20, derandomize=True, **_BASE)
settings.register_profile("fuzz", max_examples=3000, **_BASE)
if os.environ.get("CIRCLESUB_FUZZ"):
    settings.load_profile("fuzz")
else:
    settings.load_profile("quick" if os.environ.get("CIRCLESUB_QUICK") else "ci")


def examples(times: float) -> int:
    """``times`` the profile's ``max_examples`` (at least 1): ``@settings(max_examples=...)``."""
    return max(1, round(settings.default.max_examples * times))


def sweep(values: Iterable[Any], keep: int = 1) -> list[Any]:
    """``values`` for ``pytest.mark.parametrize``, all but the first ``keep`` marked slow.

    A sweep repeats one property over cases alike in kind (more seeds, more
    tolerances); ``make test`` checks its first cases, ``make check`` (CI) all of them.
    A tuple is one case of several arguments. The test ids are the same either way.
    """
    cases = []
    for i, value in enumerate(values):
        if i < keep:
            cases.append(value)
        else:
            args = value if isinstance(value, tuple) else (value,)
            cases.append(pytest.param(*args, marks=pytest.mark.slow))
    return cases
