"""Hand-drawn strokes for tests and bench: synthetic ones with known true curves
(issue 11), and real ones recorded from a pen tablet (``real_strokes``).

Each synthetic stroke is a dense true polyline sampled at (even or uneven) arc-length
positions, the samples moved along the true curve's normal by seeded Gaussian jitter.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DENSE = 20000


@dataclass(frozen=True)
class Stroke:
    name: str
    points: np.ndarray  # (n, 2) the noisy input
    true: np.ndarray  # (DENSE, 2) the true curve, densely
    closed: bool
    corners: int  # true corners


def circle(r: float = 50.0) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, DENSE, endpoint=False)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def ellipse(a: float = 40.0, b: float = 15.0) -> np.ndarray:
    """Width 2a = 80, height 2b = 30."""
    t = np.linspace(0, 2 * np.pi, DENSE, endpoint=False)
    return np.c_[a * np.cos(t), b * np.sin(t)]


def s_curve(r: float = 30.0, sweep: float = 240.0) -> np.ndarray:
    """Two arcs of ``sweep`` degrees, turning opposite ways, meeting tangentially."""
    phi0 = np.radians(150.0)
    sw = np.radians(sweep)
    t = np.linspace(0, 1, DENSE // 2)
    a1 = phi0 + sw * t
    first = np.c_[r * np.cos(a1), r * np.sin(a1)]
    phi1 = phi0 + sw
    c2 = 2 * r * np.array([np.cos(phi1), np.sin(phi1)])
    a2 = phi1 + np.pi - sw * t
    second = c2 + np.c_[r * np.cos(a2), r * np.sin(a2)]
    return np.vstack([first, second[1:]])


def rounded_rectangle(w: float = 160.0, h: float = 100.0, r: float = 15.0) -> np.ndarray:
    per = 2 * (w + h - 4 * r) + 2 * np.pi * r
    s = np.linspace(0, per, DENSE, endpoint=False)
    a, b = w / 2 - r, h / 2 - r
    # Corner centres and the start angle of each quarter, going anticlockwise from the
    # bottom side's right end.
    pieces = [
        ("line", np.array([-a, -h / 2]), np.array([a, -h / 2])),
        ("arc", np.array([a, -b]), -np.pi / 2),
        ("line", np.array([w / 2, -b]), np.array([w / 2, b])),
        ("arc", np.array([a, b]), 0.0),
        ("line", np.array([a, h / 2]), np.array([-a, h / 2])),
        ("arc", np.array([-a, b]), np.pi / 2),
        ("line", np.array([-w / 2, b]), np.array([-w / 2, -b])),
        ("arc", np.array([-a, -b]), np.pi),
    ]
    out = np.empty((len(s), 2))
    at = 0.0
    for kind, u, v in pieces:
        size = float(np.linalg.norm(v - u)) if kind == "line" else np.pi * r / 2
        m = (s >= at) & (s < at + size)
        f = (s[m] - at) / size
        if kind == "line":
            out[m] = u + f[:, None] * (v - u)
        else:
            ang = v + f * np.pi / 2
            out[m] = u + r * np.c_[np.cos(ang), np.sin(ang)]
        at += size
    return out


def square(side: float = 100.0) -> np.ndarray:
    q = DENSE // 4
    t = np.linspace(0, 1, q, endpoint=False)[:, None]
    c = np.array([[0, 0], [side, 0], [side, side], [0, side], [0, 0]], dtype=float)
    return np.vstack([c[k] + t * (c[k + 1] - c[k]) for k in range(4)])


def _closed_polar(r: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.c_[r * np.cos(t), r * np.sin(t)]


def _resampled(points: np.ndarray) -> np.ndarray:
    """``points`` (a fine open polyline) at DENSE even arc-length places."""
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(points, axis=0).T))]
    at = np.linspace(0.0, s[-1], DENSE)
    return np.c_[np.interp(at, s, points[:, 0]), np.interp(at, s, points[:, 1])]


def families() -> list[tuple[str, np.ndarray, bool, int]]:
    """Issue 22's hidden families, as tests/bench/families.py samples them: (name,
    dense true curve, closed, number of samples)."""
    t = np.linspace(0, 2 * np.pi, DENSE, endpoint=False)
    x = np.linspace(0, 1, 4 * DENSE)
    tri = np.array([[0.0, 0.0], [120.0, 0.0], [60.0, 104.0], [0.0, 0.0]])
    q = DENSE // 3
    step = np.linspace(0, 1, q, endpoint=False)[:, None]
    triangle = np.vstack([tri[k] + step * (tri[k + 1] - tri[k]) for k in range(3)])
    turns = 3 * 2 * np.pi * x
    spiral = _resampled(np.c_[(8 + 30 * x) * np.cos(turns), (8 + 30 * x) * np.sin(turns)])
    line = np.c_[np.zeros(DENSE), np.linspace(80, 0, DENSE)]
    arc = np.linspace(np.pi, 2 * np.pi, DENSE)
    hook = np.vstack([line, np.c_[20 + 20 * np.cos(arc), 20 * np.sin(arc)][1:]])
    return [
        ("circle r 50", _closed_polar(np.full(DENSE, 50.0), t), True, 320),
        ("circle r 8", _closed_polar(np.full(DENSE, 8.0), t), True, 120),
        ("ellipse 3:1", np.c_[60 * np.cos(t), 20 * np.sin(t)], True, 280),
        ("bean", _closed_polar(40 + 25 * np.cos(t), t), True, 300),
        ("s-curve", s_curve(), False, 400),
        ("rounded rectangle", rounded_rectangle(), True, 380),
        ("square", square(), True, 360),
        ("triangle", triangle, True, 300),
        ("sine, 2 waves", _resampled(np.c_[100 * x, 10 * np.sin(4 * np.pi * x)]), False, 150),
        ("sine, 8 waves", _resampled(np.c_[480 * x, 10 * np.sin(16 * np.pi * x)]), False, 700),
        ("spiral, 3 turns", spiral, False, 500),
        ("J", _resampled(hook), False, 200),
        ("parabola", _resampled(np.c_[160 * x - 80, (160 * x - 80) ** 2 / 80]), False, 250),
    ]


def sample(
    true: np.ndarray,
    closed: bool,
    n: int,
    sigma: float = 0.3,
    seed: int = 0,
    uneven: bool = False,
) -> np.ndarray:
    """``n`` points along ``true`` (arc-length spaced, or at sorted random places when
    ``uneven``), each moved by N(0, sigma) along the true normal."""
    rng = np.random.default_rng(seed)
    pts = np.vstack([true, true[:1]]) if closed else true
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(d)]
    total = s[-1]
    u = np.sort(rng.uniform(0, 1, n)) if uneven else np.arange(n) / (n if closed else n - 1)
    q = u * total
    x = np.interp(q, s, pts[:, 0])
    y = np.interp(q, s, pts[:, 1])
    # Normal from the dense curve around each sample.
    k = np.clip(np.searchsorted(s, q), 1, len(pts) - 2)
    tan = pts[k + 1] - pts[k - 1]
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    normal = np.c_[-tan[:, 1], tan[:, 0]]
    return np.c_[x, y] + normal * rng.normal(0, sigma, n)[:, None]


def issue_strokes(sigma: float = 0.3, uneven: bool = False, seed: int = 0) -> list[Stroke]:
    """The five strokes of issue 11."""
    specs = [
        ("circle", circle(), True, 0, 350),
        ("ellipse", ellipse(), True, 0, 300),
        ("s-curve", s_curve(), False, 0, 400),
        ("rounded-rectangle", rounded_rectangle(), True, 0, 380),
        ("square", square(), True, 4, 360),
    ]
    return [
        Stroke(
            name + ("-uneven" if uneven else ""),
            sample(true, closed, n, sigma, seed + k, uneven),
            true,
            closed,
            corners,
        )
        for k, (name, true, closed, corners, n) in enumerate(specs)
    ]


def distance_to(points: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """Distance of each point to the polyline ``curve`` (brute force, chunked)."""
    a, b = curve[:-1], curve[1:]
    ab = b - a
    den = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    out = np.empty(len(points))
    for k in range(0, len(points), 64):
        p = points[k : k + 64, None, :]
        t = np.clip(np.einsum("pij,ij->pi", p - a, ab) / den, 0, 1)
        d = np.linalg.norm(p - (a + t[..., None] * ab), axis=2)
        out[k : k + 64] = d.min(axis=1)
    return out


REAL = Path(__file__).resolve().parents[2] / "fixtures" / "strokes-real" / "painting30sec.json"


@dataclass(frozen=True)
class RealStroke:
    name: str
    points: np.ndarray  # (n, 2) pen samples as recorded: screen pixels, y down


def real_strokes(min_points: int = 1) -> list[RealStroke]:
    """The pen-down strokes of a recorded 30-second painting, in recording order.

    ``fixtures/strokes-real/`` (libmypaint's test input, see its README and LICENSE):
    30 open strokes of 4 to 454 raw samples, nothing resampled or smoothed. Strokes of
    fewer than ``min_points`` points are left out.
    """
    polylines = json.loads(REAL.read_text())["polylines"]
    return [
        RealStroke(p["id"], np.array(p["points"], dtype=float))
        for p in polylines
        if len(p["points"]) >= min_points
    ]
