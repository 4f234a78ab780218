"""``circlesub artifacts`` and ``circlesub schemes``: formats, values, fits, errors.

The table outputs have goldens in fixtures/figures/ (tests/golden/test_figures.py).
"""

from __future__ import annotations

import csv
import io
import json

import pytest
from click.testing import CliRunner

from circlesub.main import cli
from circlesub.schemes import scheme_class, scheme_names
from circlesub.schemes.analysis import artifact


def invoke(*args: str) -> str:
    result = CliRunner().invoke(cli, list(args))
    assert result.exit_code == 0, result.output
    return result.stdout


def test_csv_has_the_documented_columns_and_the_core_values() -> None:
    text = invoke("artifacts", "--format", "csv")
    rows = list(csv.DictReader(io.StringIO(text)))
    assert list(rows[0]) == ["scheme", "frequency", "artifact", "fundamental"]
    assert len(rows) == 4 * len(scheme_names())  # every scheme, at 8 16 32 64
    assert [int(r["frequency"]) for r in rows[:4]] == [8, 16, 32, 64]
    for row in rows:
        name = row["scheme"].split(" (")[0]
        expected = artifact(name, int(row["frequency"]))
        assert row["scheme"] == expected.scheme
        assert float(row["artifact"]) == expected.artifact  # written in full (repr)
        assert float(row["fundamental"]) == expected.fundamental


def test_schemes_with_options_and_frequencies() -> None:
    text = invoke(
        "artifacts", "--scheme", "four-point:tension=0.05", "--frequency", "12", "--format", "csv"
    )
    (row,) = csv.DictReader(io.StringIO(text))
    assert row["scheme"] == "four-point (tension=0.05)" and row["frequency"] == "12"


def test_json_fits_match_the_sabin_dodgson_laws() -> None:
    data = json.loads(invoke("artifacts", "--format", "json"))
    fits = {f["scheme"].split(" (")[0]: f for f in data["fits"]}
    # docs/mathematics.md 6: error ~ f^-2 for the B-splines, f^-4 for four-point;
    # artifact ~ f^-3 (quadratic), f^-4 (cubic B-spline, four-point). Within 0.1, the
    # docs' band: a truncation bound (the closed forms' own fits on 8..64 are at most
    # 0.0934 off, four-point's 3.91); rounding moves them by < 1e-9 (test_analysis.py).
    assert fits["chaikin"]["error"]["power"] == pytest.approx(2, abs=0.1)
    assert fits["cubic-bspline"]["error"]["power"] == pytest.approx(2, abs=0.1)
    assert fits["four-point"]["error"]["power"] == pytest.approx(4, abs=0.1)
    assert fits["chaikin"]["artifact"]["power"] == pytest.approx(3, abs=0.1)
    assert fits["cubic-bspline"]["artifact"]["power"] == pytest.approx(4, abs=0.1)
    assert fits["four-point"]["artifact"]["power"] == pytest.approx(4, abs=0.1)
    # Circle-preserving: every artifact and error within 1.7e-14 of 0 (test_analysis's
    # circle_artifact_atol), below the command's NOISE (1e-13): no law.
    for name in scheme_names():
        if scheme_class(name).circle_preserving:
            assert fits[name]["artifact"] == {"c": 0.0, "power": None}
            assert fits[name]["error"] == {"c": 0.0, "power": None}
    assert len(data["results"]) == 4 * len(scheme_names())


def test_table_says_circle_schemes_have_no_law() -> None:
    text = invoke("artifacts", "--scheme", "circle-four-point", "--scheme", "cubic-bspline")
    assert "artifact = 0 at every frequency (circle-preserving): no power law" in text
    assert "artifact = 81.34 f^-q, q = 3.953" in text
    one = invoke("artifacts", "--scheme", "chaikin", "--frequency", "8")
    assert "one frequency, no fit" in one


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--frequency", "7"], "frequency must be even"),
        (["--scheme", "nope"], "unknown scheme 'nope'"),
        (["--scheme", "four-point:bogus=1"], "four-point takes no option 'bogus'"),
    ],
)
def test_bad_requests_are_usage_errors(args: list[str], message: str) -> None:
    result = CliRunner().invoke(cli, ["artifacts", *args])
    assert result.exit_code == 2 and message in result.stderr


def test_schemes_marks_experimental_ones() -> None:
    rows = json.loads(invoke("schemes", "--format", "json"))["schemes"]
    flagged = {r["name"] for r in rows if r["experimental"]}
    assert flagged == {n for n in scheme_names() if scheme_class(n).experimental}
    assert flagged  # conic-fit, today
    lines = invoke("schemes").splitlines()
    for name in scheme_names():
        (at,) = [k for k, line in enumerate(lines) if line.startswith(f"{name}: ")]
        assert ("EXPERIMENTAL" in lines[at + 1]) == scheme_class(name).experimental, name
