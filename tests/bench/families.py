"""``make bench-families``: ``circlesub smooth`` on strokes of shapes and seeds that the
fitter's tuning never saw (issue 22's hidden-family protocol), beside scipy splprep and
Paper.js simplify.

Thirteen shape families (circles large and small, a 3:1 ellipse, a bean, an S, a
rounded rectangle, a square, a triangle, a short and a long sine, a spiral, a J and a
parabola), each sampled with Gaussian jitter sigma 0.3 and 1.0 along its normal, evenly
and unevenly, at five seeds (101-105): 260 strokes. Every method gets T = 4 sigma: every
input point within T of its curve (scipy: the largest smoothing factor that keeps it;
Paper.js: the largest tolerance of a grid that keeps it).

Per family and sigma (10 strokes each), per method: the mean segment count, the largest
distance from the TRUE curve in sigmas (symmetric Hausdorff; of an open stroke, the true
curve between its first and last samples), how many fits lie farther than 1.5 sigma and
than T from the truth, and how many run backward along the true curve for more than one
unit somewhere (a fold, hook or loop). Issue 22's point 4 asks for no fit farther than
1.5 sigma, and its closing condition for none farther than T.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from circlesub.schemes.fit import smooth_strokes  # noqa: E402
from tests.bench.sketch import NODE_DIR, _paper_curve, paper_simplify  # noqa: E402
from tests.helpers.strokes import Stroke, families, sample  # noqa: E402

SEEDS = (101, 102, 103, 104, 105)
SIGMAS = (0.3, 1.0)


@dataclass(frozen=True)
class Case:
    family: str
    sigma: float
    stroke: Stroke

    @property
    def tolerance(self) -> float:
        return 4.0 * self.sigma


def cases() -> list[Case]:
    out = []
    for name, true, closed, n in families():
        for sigma in SIGMAS:
            for uneven in (False, True):
                for seed in SEEDS:
                    pts = sample(true, closed, n, sigma, seed, uneven)
                    out.append(Case(name, sigma, Stroke(name, pts, true, closed, 0)))
    return out


def _dense(curve: np.ndarray, closed: bool, step: float) -> np.ndarray:
    ring = np.vstack([curve, curve[:1]]) if closed else curve
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(ring, axis=0).T))]
    at = np.linspace(0.0, s[-1], max(2, int(np.ceil(s[-1] / step)) + 1))
    return np.c_[np.interp(at, s, ring[:, 0]), np.interp(at, s, ring[:, 1])]


def _drawn(stroke: Stroke) -> np.ndarray:
    """The true curve that was drawn: all of a closed one, an open one's between the
    places of its first and last samples."""
    if stroke.closed:
        return stroke.true
    tree = cKDTree(stroke.true)
    i, j = sorted(int(k) for k in tree.query(stroke.points[[0, -1]])[1])
    return stroke.true[i : j + 1]


@dataclass(frozen=True)
class Measure:
    segments: int
    truth: float  # symmetric Hausdorff distance from the drawn true curve
    promise: float  # largest distance of an input point
    backward: bool  # runs back along the true curve for more than 1 unit


def measure(case: Case, curve: np.ndarray, closed: bool, segments: int) -> Measure:
    """The measures of a fitted ``curve`` (a dense polyline) on ``case``."""
    step = case.sigma / 20
    fitted = _dense(curve, closed, step)
    drawn = _dense(_drawn(case.stroke), case.stroke.closed, step)
    there = cKDTree(drawn).query(fitted)
    back = cKDTree(fitted).query(drawn)[0].max()
    promise = cKDTree(fitted).query(case.stroke.points)[0].max()
    # The fit's places along the true curve, by arc length, unwrapped round a ring.
    along = there[1] * step
    run = np.diff(along)
    if case.stroke.closed:
        total = len(drawn) * step
        run = (run + total / 2) % total - total / 2
    pos = np.r_[0.0, np.cumsum(run)]
    if pos[-1] < 0:  # a ring drawn the other way round
        pos = -pos
    backward = bool((np.maximum.accumulate(pos) - pos).max() > 1.0)
    return Measure(segments, float(max(there[0].max(), back)), float(promise), backward)


def ours(batch: list[Case]) -> list[Measure]:
    fitted = smooth_strokes(
        [c.stroke.points for c in batch],
        [c.tolerance for c in batch],
        [c.stroke.closed for c in batch],
    )
    return [
        measure(c, r.path.sample(64), c.stroke.closed, len(r.path.straight))
        for c, r in zip(batch, fitted, strict=True)
    ]


def scipy_fit(case: Case) -> Measure:
    from scipy.interpolate import splev, splprep

    pts = case.stroke.points
    closed = case.stroke.closed
    if closed:
        pts = np.vstack([pts, pts[:1]])
    u = np.linspace(0, 1, 4000)
    tol = case.tolerance

    def fit(s: float) -> tuple[int, np.ndarray]:
        tck, _ = splprep(pts.T, s=s, per=int(closed), quiet=2)
        return len(np.unique(tck[0][3:-3])) - 1, np.array(splev(u, tck)).T

    lo, hi = 0.0, len(pts) * tol * tol
    best = fit(lo)
    for _ in range(16):
        mid = 0.5 * (lo + hi)
        segs, curve = fit(mid)
        if cKDTree(_dense(curve, False, tol / 50)).query(case.stroke.points)[0].max() <= tol:
            lo, best = mid, (segs, curve)
        else:
            hi = mid
    return measure(case, best[1], False, best[0])


def paper(batch: list[Case]) -> list[Measure | None]:
    if not (NODE_DIR / "node_modules" / "paper").exists():
        return [None] * len(batch)
    grids = [(np.geomspace(0.02, 4.0, 30) * c.tolerance**2).tolist() for c in batch]
    out: list[Measure | None] = []
    for c, fits in zip(batch, paper_simplify([c.stroke for c in batch], grids), strict=True):
        best = None
        for segments in fits:  # the grid ascends: the last that keeps the promise
            n, curve = _paper_curve(segments, c.stroke.closed)
            m = measure(c, curve, c.stroke.closed, n)
            if m.promise <= c.tolerance:
                best = m
        out.append(best)
    return out


def _cell(ms: list[Measure | None], sigma: float, tol: float) -> str:
    got = [m for m in ms if m is not None]
    if not got:
        return "-"
    segs = np.mean([m.segments for m in got])
    worst = max(m.truth for m in got) / sigma
    near = sum(m.truth > 1.5 * sigma for m in got)
    far = sum(m.truth > tol for m in got)
    back = sum(m.backward for m in got)
    return f"{segs:.1f} / {worst:.2f} / {near} / {far} / {back}"


def main() -> None:
    every = cases()
    mine = ours(every)
    papers = paper(every)
    scipys = [scipy_fit(c) for c in every]
    print(
        "\n| family, sigma (T = 4 sigma) | smooth | scipy splprep | Paper.js simplify |\n"
        "|---|---|---|---|"
    )
    order = [name for name, *_ in families()]
    keys = sorted({(c.family, c.sigma) for c in every}, key=lambda k: (order.index(k[0]), k[1]))
    for family, sigma in keys:
        rows = [i for i, c in enumerate(every) if (c.family, c.sigma) == (family, sigma)]
        cells = [_cell([ms[i] for i in rows], sigma, 4 * sigma) for ms in (mine, scipys, papers)]
        print(f"| {family}, {sigma} | " + " | ".join(cells) + " |", flush=True)
    for name, ms in (("smooth", mine), ("scipy", scipys), ("Paper.js", papers)):
        got = [(m, c) for m, c in zip(ms, every, strict=True) if m is not None]
        print(
            f"\n{name}: {len(got)} fits; beyond 1.5 sigma of the truth "
            f"{sum(m.truth > 1.5 * c.sigma for m, c in got)}, beyond T "
            f"{sum(m.truth > c.tolerance for m, c in got)}, backward "
            f"{sum(m.backward for m, _ in got)}, promise broken "
            f"{sum(m.promise > c.tolerance * (1 + 1e-9) for m, c in got)}"
        )


if __name__ == "__main__":
    main()
