"""The input gate, the registry and end-condition parsing: the messages users see."""

import numpy as np
import pytest

from circlesub.schemes import Batch, EndCondition, SchemeError, get_scheme, refine, refine_polyline
from circlesub.schemes.gate import validate
from circlesub.schemes.testing import EPS


def message(excinfo) -> str:
    return str(excinfo.value)


def test_duplicates_removed_and_closed_repeat_dropped():
    scheme = get_scheme("circle-four-point")
    batch = Batch.from_polylines(
        [
            [[0, 0], [0, 0], [1, 0], [1, 0], [1, 1]],
            [[0, 0], [1, 0], [1, 1], [0, 0], [0, 0]],
        ],
        closed=[False, True],
    )
    out = validate(batch, scheme)
    np.testing.assert_array_equal(out.sizes, [3, 3])
    np.testing.assert_array_equal(out.polyline(1), [[0, 0], [1, 0], [1, 1]])


@pytest.mark.parametrize(
    ("points", "closed", "text", "polyline"),
    [
        ([[0.0, 0.0]], False, "polyline 1 has 1 distinct point; circle-four-point needs "
         "at least 2 for an open polyline", 1),
        ([[0, 0], [1, 1], [0, 0]], True, "polyline 1 has 2 distinct points; circle-four-point "
         "needs at least 3 for a closed polyline", 1),
        ([[0, 0], [np.nan, 1]], False, "polyline 1: point 1: coordinates must be finite numbers",
         1),
        ([[0, 0], [np.inf, 1]], False, "polyline 1: point 1: coordinates must be finite numbers",
         1),
    ],
)  # fmt: skip
def test_gate_messages(points, closed, text, polyline):
    batch = Batch.from_polylines([[[5, 5], [6, 6]], points], closed=[False, closed])
    with pytest.raises(SchemeError) as exc:
        refine(batch, "circle-four-point", 1)
    assert message(exc) == text
    assert exc.value.polyline == polyline


def test_shape_and_dimension_messages():
    with pytest.raises(SchemeError, match=r"^points must have shape \(n, 2\) or \(n, 3\)"):
        refine_polyline(np.zeros((4, 4)), "four-point", 1)
    with pytest.raises(SchemeError, match=r"^points must have shape"):
        refine_polyline(np.zeros(4), "four-point", 1)


def test_registry_messages():
    with pytest.raises(SchemeError) as exc:
        get_scheme("circle-4-point")
    assert message(exc).startswith(
        "unknown scheme 'circle-4-point' (did you mean circle-four-point?); valid: four-point"
    )
    with pytest.raises(SchemeError) as exc:
        get_scheme("four-point", tenson=0.1)
    assert message(exc) == "four-point takes no option 'tenson'; its options: tension"
    with pytest.raises(SchemeError) as exc:
        get_scheme("circle-four-point", placement="middle")
    assert message(exc) == (
        "circle-four-point option placement: 'middle' is not one of geometric, bisector"
    )
    with pytest.raises(SchemeError, match="must be a number"):
        get_scheme("four-point", tension="x")
    assert get_scheme("four-point", tension=0.1).values == {"tension": 0.1}
    assert get_scheme("circle-four-point").label == (
        "circle-four-point (placement=geometric, curvature_mean=weighted)"
    )


@pytest.mark.parametrize("depth", [-1, 1.5, True, "2"])
def test_depth_must_be_a_whole_number(depth):
    with pytest.raises(SchemeError, match=r"^depth must be a whole number >= 0"):
        refine_polyline(np.eye(2), "four-point", depth)


@pytest.mark.parametrize(
    ("spec", "text"),
    [
        ("straight", "unknown end condition 'straight'; valid: natural, constant-curvature, "
         "not-a-knot, fixed-direction, dummy-point"),
        ({"type": "fixed-direction"}, "end condition fixed-direction needs a tangent"),
        ({"type": "fixed-direction", "tangent": [0, 0]}, "fixed-direction tangent must not "
         "be zero"),
        ({"type": "dummy-point", "point": [1, "a"]}, "dummy-point point must be a list of 2 "
         "or 3 numbers"),
        ({"type": "natural", "tangent": [1, 0]}, "end condition natural: unknown key "
         "'tangent' (takes only 'type')"),
        ({"tangent": [1, 0]}, "an end condition mapping needs a 'type'"),
    ],
)  # fmt: skip
def test_end_condition_messages(spec, text):
    with pytest.raises(SchemeError) as exc:
        EndCondition.parse(spec)
    assert message(exc) == text


def test_end_condition_spellings_normalise():
    assert EndCondition.parse("Not_A_Knot") == EndCondition.parse("not-a-knot")
    cond = EndCondition.parse({"type": "fixed-direction", "tangent": [1, 0]})
    assert cond.to_config() == {"type": "fixed-direction", "tangent": [1.0, 0.0]}


def test_max_points_guard_says_which_depth_fits():
    batch = Batch.from_polylines([np.random.default_rng(0).normal(size=(100, 2))], closed=True)
    with pytest.raises(SchemeError) as exc:
        refine(batch, "four-point", 10, max_points=20_000)
    assert message(exc) == (
        "depth 10 would make 102,400 points, more than max_points=20,000; depth 7 fits"
    )
    assert len(refine(batch, "four-point", 7, max_points=20_000).points) == 12_800


def test_max_points_guard_is_exact_at_absurd_depths():
    batch = Batch.from_polylines([np.eye(3)[:, :2]], closed=False)
    with pytest.raises(SchemeError) as exc:
        refine(batch, "four-point", 100, max_points=1000)
    assert message(exc).startswith(f"depth 100 would make {2 * 2**100 + 1:,} points")
    assert message(exc).endswith("depth 8 fits")


def test_normals_are_unit_vectors_at_any_magnitude():
    """Given normals are scaled to unit length exactly as far as rounding goes, from
    the subnormals to components whose length is past the largest float."""
    normals = np.array([[3.0, 4.0], [1.5e308, 1.5e308], [-1e308, 1e-308], [5e-324, 0.0]])
    t = np.linspace(0, 2 * np.pi, 4, endpoint=False)
    batch = Batch.from_polylines([np.c_[np.cos(t), np.sin(t)]], closed=True, normals=[normals])
    got = validate(batch, get_scheme("circle-fit")).normals
    # numerics.hypot within 2 EPS, the divisions and this test's own hypot 1 EPS more.
    assert np.abs(np.hypot(got[:, 0], got[:, 1]) - 1).max() <= 4 * EPS
    assert got[0].tolist() == [0.6, 0.8]
    assert got[1, 0] == got[1, 1] > 0 and got[3].tolist() == [1.0, 0.0]
