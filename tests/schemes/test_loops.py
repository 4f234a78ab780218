"""No scheme and no end condition draws loops (issue 10): on random walks with zigzags and
hairpins, every refined point stays within a proven bound of the input polyline, and
within one longest input edge of it (asserted for every pair, proven where the bound
below is under 1).

The bounds, in units of ``L``, the longest edge of the input polyline (closing edge
included; with ``dummy-point``, the edges to the dummy points too). Each output point
descends from one input span ``BC`` (the span it was inserted in, level by level), and
its distance to that segment bounds its distance to the polyline. ``l_j`` is the
longest span after ``j`` steps, ``off_j`` the largest distance of a step-``j`` point from
its parent span; the segment from a parent end to the new point is within ``off_j``
of the parent span, so after ``k`` steps the distance is at most
``off_1 + ... + off_k`` (distance to one segment is convex along a segment).

- four-point [DLG87], ``E = M + w[(B - A) + (C - D)]`` with ``w = 1/16``: ``off_j <=
  (|AB| + |CD|)/16`` with ``|AB| <= l`` inside and, at an open end, the ghost point's
  distance ``|ZA| <= g l``: ``g = 1`` natural (``2A - B``) and fixed-direction
  (``|AB|``), ``3`` constant-curvature (``3A - 3B + C``), ``7`` not-a-knot
  (``4A - 6B + 4C - D``), and ``|ZA| <= L`` for the (fixed) dummy point; ``l_j <=
  l_(j-1)/2 + off_j``.
- chaikin: new points lie on the old edges, corner cuts within ``l/4`` of the old
  corner, ``l_j <= l_(j-1)/2``: ``5/16`` at depth 4 (recursion in :func:`bound`).
- cubic B-spline: edge points are midpoints, vertex points move by ``(u - 2v + w)/8``,
  at most ``l/4``; ``l_j <= 3/4 l_(j-1)``: ``(1 + 3/4 + 9/16 + 27/64)/4``.
- circle-four-point [SD] and circle-fit [CJ] off their major arcs: every new point
  ``P`` lies on an arc of at most a semicircle over its span (|R| <= 1, c >= 0; the
  circle-fit offset is at most half the chord), so in the disk on ``BC``:
  ``|BP|^2 + |PC|^2 <= |BC|^2`` and ``P`` is ``|BP||PC|/|BC|`` or less from ``BC``.
  With ``s = |BP|/|BC|``, ``G_k = max_s s sqrt(1 - s^2) + s G_(k-1)``, ``G_0 = 0``
  (closed form below): ``G_4 = 1.4704``. The major arc is taken only on four points
  of one circle, which the test excludes (a circle is then drawn, not a loop).
- conic-fit: the new point lies on the span's perpendicular bisector, within one
  chord of its midpoint (or it falls back to circle-fit's): ``off_j <= l_(j-1)``,
  ``l_j <= sqrt(5)/2 l_(j-1)``.

Measured (tests/tools/loops.py, 1000 walks per pair): the largest distance is 0.50 L
for circle-four-point, 0.54 L for circle-fit, 0.67 L for conic-fit, 0.31 L or less for
the linear schemes; before issue 10, circle-four-point with constant-curvature ends
drew loops on 96 walks in 1000, up to 227 L.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from circlesub.schemes import EndKind, get_scheme, refine_polyline, scheme_names
from circlesub.schemes.testing import EPS
from tests.helpers.profiles import sweep

DEPTH = 4
GHOST = {  # |ZA| <= GHOST * l for the four-point end rules (None: the dummy point)
    EndKind.NATURAL: 1.0,
    EndKind.FIXED_DIRECTION: 1.0,
    EndKind.CONSTANT_CURVATURE: 3.0,
    EndKind.NOT_A_KNOT: 7.0,
    EndKind.DUMMY_POINT: None,
}


def disk_bound(depth: int) -> float:
    """``G_depth`` for points in the disk on their span (module docstring).

    ``s (sqrt(1 - s^2) + g)`` is largest where ``2u^2 + g u - 1 = 0``, ``u = sqrt(1 - s^2)``.
    """
    g = 0.0
    for _ in range(depth):
        u = (-g + math.sqrt(g * g + 8.0)) / 4.0
        g = math.sqrt(1.0 - u * u) * (u + g)
    return g


def bound(name: str, end: EndKind, closed: bool, depth: int = DEPTH) -> float:
    """The proven bound, in units of the longest input edge (module docstring)."""
    if name in ("circle-four-point", "circle-fit"):
        return disk_bound(depth)
    total, span = 0.0, 1.0
    if name == "four-point":
        for _ in range(depth):
            ghost = span if closed else (1.0 if GHOST[end] is None else GHOST[end] * span)
            off = (max(ghost, span) + span) / 16
            total, span = total + off, span / 2 + off
        return total
    if name == "chaikin":
        vertex = edge = 0.0  # largest distance of the vertices / of any edge point
        for _ in range(depth):
            vertex, edge, span = edge, max(edge, vertex + span / 4), span / 2
        return vertex
    if name == "cubic-bspline":
        for _ in range(depth):
            total, span = total + span / 4, 3 * span / 4
        return total
    if name == "conic-fit":
        for _ in range(depth):
            total, span = total + span, span * math.sqrt(5) / 2
        return total
    raise AssertionError(f"no proven bound for {name}: add one to this module")


def test_the_bounds():
    # sqrt(8) / 4, its square, 1 minus it, a root and a product: 2.5 EPS.
    assert disk_bound(1) == pytest.approx(0.5, rel=4 * EPS, abs=0)
    assert disk_bound(4) == pytest.approx(1.470443, abs=5e-7)  # to the 6 decimals given
    # Exact: quarters, halves and three quarters of dyadic numbers.
    assert bound("chaikin", EndKind.NATURAL, False) == 5 / 16
    assert bound("cubic-bspline", EndKind.NATURAL, False) == 175 / 256
    # A coarse grid search of G_2's maximisation agrees with the closed form, to the
    # grid's own error: a maximum on a grid of step h misses by at most |f''| (h/2)^2 / 2,
    # with |f''| < 6.7 here (g1's own search: < 4.1), h = 1e-5: 8.4e-11 + 0.8 x 5.1e-11.
    s = np.linspace(0, 1, 100001)
    g1 = (s * np.sqrt(1 - s * s)).max()
    assert (s * (np.sqrt(1 - s * s) + g1)).max() == pytest.approx(disk_bound(2), abs=1.3e-10)


def distance_to_polyline(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of each point to the polyline through ``poly`` (its segments)."""
    a, ab = poly[:-1], np.diff(poly, axis=0)
    length2 = np.einsum("nd,nd->n", ab, ab)
    rel = points[:, None, :] - a[None]
    t = np.einsum("mnd,nd->mn", rel, ab) / np.where(length2 > 0, length2, 1.0)
    foot = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - foot) ** 2).sum(axis=-1)).min(axis=1)


def on_one_circle(pts: np.ndarray, closed: bool) -> bool:
    """Whether four consecutive points lie on one (proper) circle, to 1e-6.

    A classification margin, not a rounding bound: the scheme takes a major arc only
    where the circles agree to SAME_CIRCLE = 1e-8, so walks excluded to 1e-6 stay 100
    times clear of that, whatever their rounding."""
    pts = np.column_stack((pts, np.zeros(len(pts))))[:, :3]  # 2D as z = 0
    ext = np.vstack((pts, pts[:3])) if closed else pts
    a, b, c = ext[:-2], ext[1:-1], ext[2:]
    scale = np.linalg.norm(c - b, axis=1) * np.linalg.norm(b - a, axis=1)
    scale *= np.linalg.norm(c - a, axis=1)  # 0 on a cusp: no circle there
    v = np.cross(c - b, b - a) / np.where(scale > 0, scale, np.inf)[:, None]  # V_B
    edge = np.linalg.norm(c[:-1] - b[:-1], axis=1)  # the span between two vertices
    gap = np.linalg.norm(v[1:] - v[:-1], axis=1) * edge
    curved = np.linalg.norm(v[1:], axis=1) * edge > 1e-6
    return bool(((gap < 1e-6) & curved).any())


turn = st.one_of(
    st.floats(-math.pi, math.pi),
    st.floats(2.8, math.pi),  # hairpins, either way
    st.floats(-math.pi, -2.8),
)


@st.composite
def walks(draw, dim: int):
    """4 to 12 points: steps of 0.1 to 1, any turn, hairpins likely, zigzags optional."""
    n = draw(st.integers(4, 12))
    steps = np.array(draw(st.lists(st.floats(0.1, 1.0), min_size=n - 1, max_size=n - 1)))
    turns = np.array(draw(st.lists(turn, min_size=n - 1, max_size=n - 1)))
    if draw(st.booleans()):  # a zigzag: turns alternate in sign
        turns = np.abs(turns) * (-1.0) ** np.arange(n - 1)
    heading = np.cumsum(turns)
    moves = steps[:, None] * np.column_stack((np.cos(heading), np.sin(heading)))
    pts = np.vstack((np.zeros(2), np.cumsum(moves, axis=0)))
    if dim == 3:
        z = draw(st.lists(st.floats(-0.5, 0.5), min_size=n, max_size=n))
        pts = np.column_stack((pts, z))
    return pts


def vector(draw, dim: int) -> np.ndarray:
    angle = draw(st.floats(0, 2 * math.pi))
    v = np.array([math.cos(angle), math.sin(angle), 0.0][:dim])
    if dim == 3:
        v[2] = draw(st.floats(-0.5, 0.5))
    return v


#: Every scheme with each of its end conditions; make test takes each scheme's first.
PAIRS = [(n, e) for n in scheme_names() for e in get_scheme(n).end_conditions]
CASES = [case for n in scheme_names() for case in sweep([p for p in PAIRS if p[0] == n])]


@pytest.mark.parametrize(("name", "end"), CASES, ids=[f"{n}-{e.value}" for n, e in PAIRS])
@given(data=st.data())
def test_refined_points_stay_near_the_input(name, end, data):
    scheme = get_scheme(name)
    dim = data.draw(st.sampled_from(scheme.dimensions))
    pts = data.draw(walks(dim))
    closed = data.draw(st.booleans())
    reference = np.vstack((pts, pts[:1])) if closed else pts
    ends = [end.value, end.value]
    if end is EndKind.FIXED_DIRECTION:
        ends = [
            f"fixed-direction:{','.join(repr(float(x)) for x in vector(data.draw, dim))}"
            for _ in "se"
        ]
    elif end is EndKind.DUMMY_POINT:  # one more step of the walk beyond each end
        step = [data.draw(st.floats(0.1, 1.0)) * vector(data.draw, dim) for _ in "se"]
        dummy = [pts[0] + step[0], pts[-1] + step[1]]
        ends = [f"dummy-point:{','.join(repr(float(x)) for x in z)}" for z in dummy]
        if not closed:
            reference = np.vstack((dummy[0], pts, dummy[1]))
    assume(not on_one_circle(pts, closed))
    out = refine_polyline(pts, name, DEPTH, closed=closed, start=ends[0], end=ends[1])
    longest = np.linalg.norm(np.diff(reference, axis=0), axis=1).max()
    worst = distance_to_polyline(out, np.vstack((pts, pts[:1])) if closed else pts).max()
    limit = bound(name, end, closed) * longest
    # The proof is exact arithmetic; the refined points round by a few EPS of the size
    # a step (the linear schemes, which come near their bounds, are weighted sums), the
    # distance by 8 EPS. (The circle schemes' rounding grows with spacing ratios, but
    # they stay 0.9 L inside their bound.)
    slack = 64 * EPS * np.abs(reference).max()
    assert worst <= limit + slack, f"{worst / longest:.3f} L, bound {limit / longest:.3f} L"
    # What issue 10 asks, where the proof above gives more than one edge: within one
    # longest input edge (measured: 0.67 L at most).
    assert worst <= longest, f"{worst / longest:.3f} L: more than one longest edge"
