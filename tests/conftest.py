import numpy as np
import shapely

import tests.helpers.profiles  # noqa: F401  (registers and loads the hypothesis profile)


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
