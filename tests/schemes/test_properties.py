"""Properties every registered scheme must have, over arbitrary input (hypothesis)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from circlesub.schemes import (
    Batch,
    EndCondition,
    EndKind,
    SchemeError,
    get_scheme,
    refine,
    refine_polyline,
    scheme_names,
)
from circlesub.schemes.circle4 import RATIO_FLOOR
from circlesub.schemes.gate import validate
from circlesub.schemes.testing import (
    EPS,
    assert_on_circle,
    circle_error,
    circle_points,
    circle_rtol,
    refinement_rtol,
    spacing_ratio,
)

SCHEMES = scheme_names()

coordinate = st.one_of(
    st.floats(-1e6, 1e6, allow_nan=False),
    st.sampled_from([0.0, 1.0, -1.0, 1e-300, -1e-300, 1e300, -1e300, 5e-324]),
)


@st.composite
def polylines(draw, dims=(2, 3)):
    dim = draw(st.sampled_from(dims))
    n = draw(st.integers(1, 12))
    # Few distinct values make repeats, cusps and collinear runs likely.
    pool = draw(st.lists(coordinate, min_size=1, max_size=6))
    pts = draw(arrays(np.float64, (n, dim), elements=st.sampled_from(pool)))
    return pts


def end_conditions(scheme, dim):
    vector = st.lists(coordinate, min_size=dim, max_size=dim)
    options = []
    for kind in scheme.end_conditions:
        if kind is EndKind.FIXED_DIRECTION:
            options.append(
                vector.filter(any).map(lambda v: EndCondition(EndKind.FIXED_DIRECTION, tuple(v)))
            )
        elif kind is EndKind.DUMMY_POINT:
            options.append(vector.map(lambda v: EndCondition(EndKind.DUMMY_POINT, tuple(v))))
        else:
            options.append(st.just(EndCondition(kind)))
    return st.one_of(options)


@pytest.mark.parametrize("name", SCHEMES)
@given(data=st.data())
def test_any_finite_input_gives_finite_output_or_a_scheme_error(name, data):
    scheme = get_scheme(name)
    pts = data.draw(polylines(scheme.dimensions))
    closed = data.draw(st.booleans())
    depth = data.draw(st.integers(0, 3))
    start = data.draw(end_conditions(scheme, pts.shape[1]))
    end = data.draw(end_conditions(scheme, pts.shape[1]))
    normals = None
    if scheme.uses_normals and data.draw(st.booleans()):  # given (not unit, maybe zero)
        normals = data.draw(arrays(np.float64, (len(pts), 2), elements=coordinate))
    batch = Batch.from_polylines([pts], closed, None if normals is None else [normals])
    try:
        out = refine(batch, scheme, depth, start, end)
    except SchemeError:  # the documented refusal: size, spacing, far dummy points
        return
    clean = validate(batch, scheme)
    assert np.isfinite(out.points).all()
    expected = scheme.sizes_after(clean.sizes, clean.closed, depth)
    np.testing.assert_array_equal(out.sizes, expected)


@pytest.mark.parametrize("name", SCHEMES)
@pytest.mark.parametrize("closed", [False, True])
def test_straight_input_stays_straight(name, closed):
    scheme = get_scheme(name)
    t = np.sort(np.random.default_rng(0).uniform(0, 5, 9))
    pts = np.column_stack((t, 1 - 0.5 * t))
    if closed:  # a degenerate closed "polygon" back and forth along the line
        pts = np.concatenate((pts, pts[-2:0:-1]))
    out = refine_polyline_all(scheme, pts, closed)
    # A line is a circle of infinite radius: refinement_rtol relative to the largest
    # coordinate (and the test's own 1 - 0.5 x, half an ulp). circle-four-point puts
    # the new point of a span into a cusp (the closed polygon's two ends) RATIO_FLOOR
    # of the way along, a spacing ratio of 1 / RATIO_FLOOR: that rounding put it 3e-11
    # (1.4e5 EPS) off the line, which the old atol of 1e-12 hid only through
    # assert_allclose's default rtol of 1e-7.
    ratio = spacing_ratio(t)
    if closed and name == "circle-four-point":
        ratio = 1 / RATIO_FLOOR
    atol = (refinement_rtol(ratio) + EPS) * np.abs(pts).max()
    np.testing.assert_allclose(out[:, 1], 1 - 0.5 * out[:, 0], rtol=0, atol=atol)


def refine_polyline_all(scheme, pts, closed):
    return refine(Batch.from_polylines([pts], closed), scheme, 3).points


INTERPOLATING = [n for n in SCHEMES if get_scheme(n).interpolating]


@pytest.mark.parametrize("name", INTERPOLATING)
@pytest.mark.parametrize("n", [2, 3, 5, 17])
@pytest.mark.parametrize("depth", [0, 1, 4])
def test_point_counts_and_old_points_kept_exactly(name, n, depth):
    """Interpolating schemes: n points become (n-1) 2^k + 1 (open) or n 2^k (closed),
    and every input point is found bit for bit at every 2^k-th place."""
    rng = np.random.default_rng(n + 10 * depth)
    pts = rng.normal(size=(n, 2))
    out = refine_polyline(pts, name, depth)
    assert len(out) == (n - 1) * 2**depth + 1
    np.testing.assert_array_equal(out[:: 2**depth], pts)
    if n >= get_scheme(name).min_points_closed:
        closed = refine_polyline(pts, name, depth, closed=True)
        assert len(closed) == n * 2**depth
        np.testing.assert_array_equal(closed[:: 2**depth], pts)


DEGENERATE = {
    "cusps": [[0, 0], [1, 0], [0, 0], [1, 0], [0, 0.5]],
    "near-cusp": [[0, 0], [1, 0], [0, 1e-7], [1, 1]],
    "180-degree turns": [[0, 0], [2, 0], [1, 0], [3, 0]],
    "turn back": [[0, 0], [1, 0], [-1, 0]],
    "near collinear": [[0, 0], [1, 0], [2, 1e-17], [3, 0], [4, 1e-17]],
    "two points": [[0, 0], [1, 0]],
    "three points": [[0, 0], [1, 0], [1, 1]],
    "near 1e-300": [[0, 0], [1e-300, 0], [1e-300, 1e-300], [0, 2e-300]],
    "near 1e300": [[1e300, 0], [0, 1e300], [-1e300, 0], [0, -1.7e308]],
    "tiny edges": [[0, 0], [1e-200, 0], [1e-200, 1e-200], [1, 1], [0, 1]],
}


@pytest.mark.parametrize("name", SCHEMES)
@pytest.mark.parametrize("case", DEGENERATE)
@pytest.mark.parametrize("closed", [False, True])
def test_degenerate_input_stays_finite(name, case, closed):
    scheme = get_scheme(name)
    pts = np.array(DEGENERATE[case], dtype=float)
    if closed and len(pts) < scheme.min_points_closed:
        pytest.skip("too few points for a closed polyline")
    for end in scheme.end_conditions:
        if end in (EndKind.FIXED_DIRECTION, EndKind.DUMMY_POINT):
            continue
        out = refine_polyline(pts, name, 5, closed=closed, start=end, end=end)
        assert np.isfinite(out).all()
        if scheme.interpolating:
            np.testing.assert_array_equal(out[::32], pts)


CIRCLE_SCHEMES = [n for n in SCHEMES if get_scheme(n).circle_preserving]


@pytest.mark.parametrize("name", CIRCLE_SCHEMES)
def test_open_arc_kept_by_true_tangents_and_circle_points(name):
    """fixed-direction with the arc's true tangents, and dummy points on its circle,
    reproduce it; natural ends straighten it."""
    angles = np.array([0.2, 0.9, 1.3, 2.6, 3.0])
    pts = circle_points(angles, 1.0)

    def tangent(a):  # the direction of travel
        return [-np.sin(a), np.cos(a)]

    def on_circle(a):
        return circle_points([a], 1.0)[0].tolist()

    ends = {
        "fixed-direction": (
            {"type": "fixed-direction", "tangent": tangent(0.2)},
            {"type": "fixed-direction", "tangent": tangent(3.0)},
        ),
        "dummy-point": (
            {"type": "dummy-point", "point": on_circle(-0.5)},
            {"type": "dummy-point", "point": on_circle(3.5)},
        ),
    }
    for start, end in ends.values():
        out = refine_polyline(pts, name, 7, start=start, end=end)
        assert_on_circle(out, (0, 0), 1.0, rtol=circle_rtol(angles))
    natural = refine_polyline(pts, name, 7, start="natural", end="natural")
    assert circle_error(natural, (0, 0), 1.0) > 1e-4  # by 0.03: a property, not rounding


@pytest.mark.parametrize("name", SCHEMES)
def test_closed_curves_have_no_seam(name):
    """Moving the start point of a closed input only moves the start of the output."""
    pts = np.random.default_rng(14).normal(size=(7, 2))
    out = refine_polyline(pts, name, 4, closed=True)
    for k in (1, 3, 6):
        rolled = refine_polyline(np.roll(pts, -k, axis=0), name, 4, closed=True)
        # Exact: every new point is the same expression of the same neighbours, in the
        # same order, wherever the polyline starts (and scaled by the same power of 2).
        np.testing.assert_array_equal(rolled, np.roll(out, -k * 16, axis=0))


@pytest.mark.parametrize("name", SCHEMES)
def test_a_batch_equals_its_polylines_one_by_one(name):
    """Batching changes nothing, bit for bit, whatever the sizes and end conditions."""
    scheme = get_scheme(name)
    rng = np.random.default_rng(11)
    polys = [rng.normal(size=(k, 2)) for k in (2, 3, 5, 8)]
    closed = [False, True, False, True]
    names = [k for k in scheme.end_conditions if k.value in ("natural", "constant-curvature",
                                                             "not-a-knot")]  # fmt: skip
    ends = [EndCondition(names[k % len(names)]) for k in range(len(polys))]
    out = refine(Batch.from_polylines(polys, closed), name, 3, start=ends, end=ends)
    for k, (p, c) in enumerate(zip(polys, closed, strict=True)):
        alone = refine_polyline(p, name, 3, closed=c, start=ends[k], end=ends[k])
        np.testing.assert_array_equal(out.polyline(k), alone)
