"""Testing helpers for circlesub and its users (in the manner of ``shapely.testing``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from circlesub.schemes.batch import FloatArray

#: The spacing of float64 numbers at 1, ``2**-52``: every correctly rounded ``+ - * /
#: sqrt`` is off by at most ``EPS / 2`` relative. Test tolerances are written in it.
EPS = float(np.finfo(np.float64).eps)

#: The constant of the rounding model of refinement, see :func:`refinement_rtol`.
REFINEMENT_ROUNDING = 32.0


def circle_points(
    angles: ArrayLike,
    radius: float = 1.0,
    center: ArrayLike = (0.0, 0.0),
    rotation: ArrayLike | None = None,
) -> FloatArray:
    """Points at ``angles`` on a circle; 3D when ``center`` has 3 entries.

    ``rotation`` (3x3) tilts the circle's plane (z = 0 before rotating) in 3D.
    """
    angles = np.asarray(angles, dtype=np.float64)
    center = np.asarray(center, dtype=np.float64)
    pts = np.stack((np.cos(angles), np.sin(angles)), axis=1) * radius
    if len(center) == 3:
        pts = np.column_stack((pts, np.zeros(len(pts))))
        if rotation is not None:
            pts = pts @ np.asarray(rotation, dtype=np.float64).T
    return pts + center


def circle_error(
    points: ArrayLike,
    center: ArrayLike,
    radius: float,
    normal: ArrayLike | None = None,
) -> float:
    """Largest distance of ``points`` from the circle, relative to ``radius``.

    In 3D ``normal`` is the axis of the circle's plane; the distance then also
    counts the offset from that plane.
    """
    d = np.asarray(points, dtype=np.float64) - np.asarray(center, dtype=np.float64)
    if normal is None:
        return float(np.abs(np.linalg.norm(d, axis=1) - radius).max() / radius)
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    height = d @ n
    inplane = np.linalg.norm(d - np.outer(height, n), axis=1)
    return float(np.hypot(inplane - radius, height).max() / radius)


def spacing_ratio(angles: ArrayLike, closed: bool = False) -> float:
    """The largest ratio of two neighbouring gaps between ``angles`` (radians, sorted
    either way round); with ``closed`` the gap from the last round to the first too."""
    gaps = np.abs(np.diff(np.asarray(angles, dtype=np.float64)))
    if closed:  # sorted either way round within one turn
        gaps = np.append(gaps, 2 * np.pi - gaps.sum())
    if len(gaps) < 2:
        return 1.0
    pairs = np.stack((gaps, np.roll(gaps, -1)))[:, : len(gaps) if closed else -1]
    return float((pairs.max(axis=0) / pairs.min(axis=0)).max())


def edge_ratio(points: ArrayLike, closed: bool = False) -> float:
    """The largest ratio of the lengths of two neighbouring edges of a polyline."""
    p = np.asarray(points, dtype=np.float64)
    if closed:
        p = np.concatenate((p, p[:1]))
    edges = p[1:] - p[:-1]
    lengths = np.sqrt((edges * edges).sum(axis=1))
    if len(lengths) < 2:
        return 1.0
    pairs = np.stack((lengths, np.roll(lengths, -1)))[:, : len(lengths) if closed else -1]
    return float((pairs.max(axis=0) / pairs.min(axis=0)).max())


def refinement_rtol(ratio: float) -> float:
    """How far rounding may move a refined polyline, relative to its size (a circle's
    radius, else its largest coordinate), when neighbouring gaps or edges of the input
    differ by at most ``ratio``: ``REFINEMENT_ROUNDING * (1 + ratio) * EPS``.

    A rounding model, its constant measured. Each input point is off by a few ``EPS``
    of the size, so a chord ``h`` long points the right way only to about ``EPS / h``;
    a step reads the curvature across that chord and carries it over the next span,
    ``H`` long, so the new point there moves by about ``(H / h) EPS``, the ratio. Later
    steps, on evener spacing, add little. With every input point moved by up to 2
    units in the last place (standing in for another CPU's sine, cosine and BLAS):

    - circles, 1,400 random spacings (3 to 100 points, ratios 1 to 14,000, depth 3 to
      6, 2D and 3D, closed and open with constant-curvature ends; circle-four-point,
      circle-fit, conic-fit): off the circle by at most ``(5 + 16 (ratio - 1)) EPS``,
      and by 10 ``EPS`` where the ratio is below 3;
    - lines, 1,400 random spacings, every scheme, natural and constant-curvature ends:
      off the line by at most ``1.6 (1 + ratio) EPS``;
    - a similarity, reversal or mirror of 300 random polygons per scheme, refined,
      against the refinement transformed: at most ``1.2 (1 + ratio) EPS``.

    The constant allows twice the worst of these (and three times at ratio 1).
    Not-a-knot ends extrapolate the curvature by the end gap ratio at every level:
    their error has no such form (tests/schemes/test_circle4.py).
    """
    return REFINEMENT_ROUNDING * (1.0 + ratio) * EPS


def circle_rtol(angles: ArrayLike, closed: bool = False) -> float:
    """:func:`refinement_rtol` for points at ``angles`` on a circle (radians, sorted)."""
    return refinement_rtol(spacing_ratio(angles, closed))


def assert_on_circle(
    points: ArrayLike,
    center: ArrayLike,
    radius: float,
    normal: ArrayLike | None = None,
    rtol: float = 1e-12,
) -> None:
    """Assert every point lies on the circle (and in its plane) to ``rtol`` x radius.

    The default is :func:`refinement_rtol` for spacing ratios up to 139 (``1e-12 /
    (32 EPS) = 140.7``); pass ``circle_rtol(angles)`` where the angles are known.
    """
    err = circle_error(points, center, radius, normal)
    assert np.isfinite(err) and err <= rtol, (
        f"points leave the circle by {err:.3e} x radius (allowed {rtol:.1e})"
    )


def assert_within(actual: ArrayLike, desired: ArrayLike, bound: ArrayLike, what: str = "") -> None:
    """Assert ``|actual - desired| <= bound`` everywhere (``bound`` broadcasts: one
    error bound per element), NaN where ``desired`` is NaN."""
    a, d = np.broadcast_arrays(np.asarray(actual, np.float64), np.asarray(desired, np.float64))
    b = np.broadcast_to(np.asarray(bound, np.float64), a.shape)
    nan = np.isnan(d)
    assert (np.isnan(a) == nan).all(), f"{what}: NaN where none is expected, or none where one is"
    with np.errstate(invalid="ignore"):
        off = np.where(nan, 0.0, np.abs(a - d))
    bad = ~(off <= np.where(nan, 0.0, b))
    if bad.any():
        excess = np.where(bad, off / np.where(b > 0, b, 1e-300), 0.0)
        i = tuple(int(k) for k in np.unravel_index(np.argmax(excess), a.shape))
        raise AssertionError(
            f"{what}: {int(bad.sum())} of {a.size} beyond their bound; worst at {i}: "
            f"{float(a[i])!r} vs {float(d[i])!r}, off by {off[i]:.3e}, allowed {b[i]:.3e}"
        )


def random_angles(
    rng: np.random.Generator,
    n: int,
    span: float = 2 * np.pi,
    max_gap: float | None = None,
    ratio: float | None = None,
) -> FloatArray:
    """``n`` sorted angles in ``[0, span)`` with random, uneven gaps.

    Without ``ratio`` the angles are uniform random (gaps of any size). With it, the
    gaps are drawn from ``[1, ratio]`` and scaled to fill ``span`` (for a full turn
    the closing gap counts). ``max_gap`` caps every gap, closing gap included.
    """
    for _ in range(1000):
        if ratio is None:
            angles = np.sort(rng.uniform(0.0, span, n))
        else:
            full = np.isclose(span, 2 * np.pi)
            gaps = rng.uniform(1.0, ratio, n if full else n - 1)
            angles = np.concatenate(([0.0], np.cumsum(gaps)))[:n] * (span / gaps.sum())
        gaps = np.diff(np.concatenate((angles, [angles[0] + 2 * np.pi])))
        if max_gap is None or gaps.max() <= max_gap:
            return angles
    raise ValueError("could not draw angles with such a max_gap")
