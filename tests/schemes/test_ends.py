"""One spelling of an end condition everywhere: API, command line and YAML config read
the same strings through one parser (EndCondition.parse, schemes/ends.py)."""

import numpy as np
import pytest
from click.testing import CliRunner

from circlesub.main import cli
from circlesub.schemes import EndCondition, EndKind, SchemeError, refine_polyline
from circlesub.schemes.testing import EPS

SAME = [
    ("natural", EndCondition(EndKind.NATURAL)),
    ("Not_A_Knot", EndCondition(EndKind.NOT_A_KNOT)),
    ("fixed-direction:1,0", EndCondition(EndKind.FIXED_DIRECTION, (1.0, 0.0))),
    ("fixed_direction:0.5,-2,1e-3", EndCondition(EndKind.FIXED_DIRECTION, (0.5, -2.0, 1e-3))),
    ("dummy-point:-1, 0.25", EndCondition(EndKind.DUMMY_POINT, (-1.0, 0.25))),
]


@pytest.mark.parametrize(("text", "cond"), SAME)
def test_text_mapping_and_canonical_forms_agree(text, cond):
    assert EndCondition.parse(text) == cond
    assert EndCondition.parse(cond.to_config()) == cond
    assert EndCondition.parse(cond.to_text()) == cond


BAD = [
    ("sideways", "unknown end condition 'sideways'; valid: natural, constant-curvature, "
     "not-a-knot, fixed-direction, dummy-point"),
    ("natural:1,0", "natural takes no vector (only fixed-direction and dummy-point do)"),
    ("not-a-knot:", "not-a-knot takes no vector (only fixed-direction and dummy-point do)"),
    ("fixed-direction:a,b", "'a,b' is not a list of numbers like 1,0"),
    ("fixed-direction:1,,0", "'1,,0' is not a list of numbers like 1,0"),
    ("fixed-direction", "end condition fixed-direction needs a tangent"),
    ("dummy-point:1", "dummy-point point must be 2 or 3 finite numbers"),
    ("fixed-direction:inf,0", "fixed-direction tangent must be 2 or 3 finite numbers"),
    ("fixed-direction:0,0", "fixed-direction tangent must not be zero"),
]  # fmt: skip


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_text_says_what_is_wrong(text, message):
    with pytest.raises(SchemeError) as info:
        EndCondition.parse(text)
    assert str(info.value) == message


@pytest.mark.parametrize(("text", "message"), BAD)
def test_the_command_line_gives_the_parsers_message(text, message, tmp_path):
    (tmp_path / "a.csv").write_text("x,y\n0,0\n1,0.5\n2,0.6\n3,0\n")
    result = CliRunner().invoke(cli, ["refine", str(tmp_path / "a.csv"), "--end", text])
    assert result.exit_code == 2
    assert result.stderr.strip() == f"circlesub: error: --end: {message}"


def test_api_cli_and_config_spellings_give_the_same_curve(tmp_path):
    pts = np.array([[0, 0], [1, 0.5], [2, 0.6], [3, 0.0], [4, -0.5]])
    (tmp_path / "a.csv").write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in pts) + "\n")
    start, end = "fixed-direction:1,1", "dummy-point:5,-1"
    api = refine_polyline(pts, "circle-four-point", 3, start=start, end=end)
    mapping = refine_polyline(
        pts, "circle-four-point", 3,
        start={"type": "fixed-direction", "tangent": [1, 1]},
        end={"type": "dummy-point", "point": [5, -1]},
    )  # fmt: skip
    np.testing.assert_array_equal(api, mapping)
    (tmp_path / "mapping.yaml").write_text(
        "end_conditions:\n  start: {type: fixed-direction, tangent: [1, 1]}\n"
        "  end: {type: dummy-point, point: [5, -1]}\n"
    )
    (tmp_path / "text.yaml").write_text(f"end_conditions: {{start: '{start}', end: '{end}'}}\n")
    common = ["refine", str(tmp_path / "a.csv"), "--scheme", "circle-four-point", "--depth", "3",
              "--format", "csv", "--precision", "12"]  # fmt: skip
    runs = [
        ["--start", start, "--end", end],
        ["-c", str(tmp_path / "mapping.yaml")],
        ["-c", str(tmp_path / "text.yaml")],
    ]
    outputs = []
    for extra in runs:
        result = CliRunner().invoke(cli, common + extra)
        assert result.exit_code == 0, result.stderr
        outputs.append(result.stdout)
    assert outputs[0] == outputs[1] == outputs[2]
    rows = [line.split(",") for line in outputs[0].splitlines()[1:]]
    xy = np.array([[float(r[-2]), float(r[-1])] for r in rows])
    # Written to 12 decimals: half a unit of the last, and the read back rounds by
    # half an ulp (the refinement is the same call, the same bits).
    atol = 0.5e-12 + EPS * np.abs(api).max()
    np.testing.assert_allclose(xy, api, rtol=0, atol=atol)
