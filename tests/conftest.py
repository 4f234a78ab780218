import os

import numpy as np
import shapely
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


def pytest_addoption(parser):
    parser.addoption(
        "--regen-golden",
        action="store_true",
        help="rewrite golden files that differ (the tests still fail: review the diff)",
    )


def pytest_report_header(config):
    from importlib.metadata import version

    return (
        f"numpy {np.__version__}, shapely {shapely.__version__}, "
        f"click {version('click')}, pyyaml {version('pyyaml')}"
    )
