"""Testing helpers for circlesub and its users (in the manner of ``shapely.testing``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from circlesub.schemes.batch import FloatArray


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


def assert_on_circle(
    points: ArrayLike,
    center: ArrayLike,
    radius: float,
    normal: ArrayLike | None = None,
    rtol: float = 1e-12,
) -> None:
    """Assert every point lies on the circle (and in its plane) to ``rtol`` x radius."""
    err = circle_error(points, center, radius, normal)
    assert np.isfinite(err) and err <= rtol, (
        f"points leave the circle by {err:.3e} x radius (allowed {rtol:.1e})"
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
