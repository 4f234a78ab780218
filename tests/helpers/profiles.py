"""Hypothesis profiles, and example budgets that scale with the profile in use.

``ci`` (the default) is small and derandomised; ``fuzz`` (``make fuzz``, set by
``CIRCLESUB_FUZZ=1``) runs fifty times as many examples. A test that needs more (or
fewer) examples than the default says so relative to the profile, with
:func:`examples`, so that ``make fuzz`` scales it too.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "fuzz",
    max_examples=3000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("fuzz" if os.environ.get("CIRCLESUB_FUZZ") else "ci")


def examples(times: float) -> int:
    """``times`` the profile's ``max_examples`` (at least 1): ``@settings(max_examples=...)``."""
    return max(1, round(settings.default.max_examples * times))
