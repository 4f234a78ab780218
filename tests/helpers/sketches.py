"""Hand-drawn test figures shared by the sketch tests (and the sketch-* golden inputs)."""

from __future__ import annotations

import numpy as np

#: The noisy circle of fixtures/sketch-circle: centre, radius, radial jitter, points.
CENTRE = (150.0, 150.0)
RADIUS = 100.0
JITTER = 0.5
POINTS = 400


def noisy_circle(
    n: int = POINTS, radius: float = RADIUS, jitter: float = JITTER, seed: int = 7
) -> np.ndarray:
    """``n`` points at random angles (in order) on a circle, radius jittered by ±``jitter``.

    Rounded to 4 decimals, as written to the fixture.
    """
    rng = np.random.default_rng(seed)
    angle = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = radius + rng.uniform(-jitter, jitter, n)
    return np.round(np.c_[np.cos(angle), np.sin(angle)] * r[:, None] + CENTRE, 4)


def circle_csv(points: np.ndarray, name: str = "circle") -> str:
    """The CSV text of one polyline (the format the CSV reader takes)."""
    rows = "".join(f"{name},{x:.4f},{y:.4f}\n" for x, y in points)
    return "polyline,x,y\n" + rows


def figure_eight(n: int = 40) -> np.ndarray:
    """A closed lemniscate of Gerono: one crossing, at the origin."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False) + 0.05
    return np.c_[np.sin(t), np.sin(2 * t) / 2] * 50
