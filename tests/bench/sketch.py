"""``make bench-sketch``: ``circlesub smooth`` against scipy splprep and Paper.js simplify.

The strokes of issue 11 (tests/helpers/strokes.py: circle r=50, ellipse 80x30, an S of two
240-degree arcs, a rounded rectangle 160x100 r=15, a square of side 100; sigma 0.3,
300-400 points, seeded), evenly and unevenly sampled. Every method gets the same
promise, T = 1: every input point within T of its curve.

- ours: ``smooth_stroke(points, T)``;
- scipy: ``splprep`` (periodic when closed) with the largest smoothing factor ``s``
  (bisection) whose spline keeps every input point within T; its segments are the
  knot spans (one cubic Bézier each);
- Paper.js (when node is there; ``npm install paper`` into tests/bench/node/):
  ``path.simplify(tol)`` with the largest ``tol`` of a grid whose path keeps the
  promise.

Columns: segments, the largest distance from the TRUE curve (symmetric Hausdorff,
shapely; of an open stroke, the true curve between the places of its first and last
samples: what lies beyond them was never drawn, and no method can know it), the
largest distance of an input point (the promise).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import shapely
from shapely.ops import substring

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))  # tests.helpers

from circlesub.schemes.fit import smooth_stroke  # noqa: E402
from tests.helpers.strokes import Stroke, issue_strokes  # noqa: E402

T = 1.0
NODE_DIR = Path(__file__).resolve().parent / "node"
PAPER_GRID = np.geomspace(0.05, 5.0, 40)


def geometry(points: np.ndarray, closed: bool):
    if closed:
        return shapely.LinearRing(points)
    return shapely.LineString(points)


def measures(stroke: Stroke, curve: np.ndarray, closed: bool) -> tuple[float, float]:
    """(max distance from the true curve, max distance of an input point)."""
    out = geometry(curve, closed)
    true = geometry(stroke.true, stroke.closed)
    truth = stroke.true[::5]
    if not stroke.closed:  # the drawn part: between the first and the last sample
        ends = shapely.line_locate_point(true, shapely.points(stroke.points[[0, -1]]))
        drawn = substring(true, *sorted(ends))
        coords = np.array(drawn.coords)
        truth = np.vstack([coords[::5], coords[-1:]])
        true = drawn
    # Symmetric Hausdorff distance: both curves are dense polylines, so the largest
    # vertex-to-curve distance each way.
    there = shapely.distance(true, shapely.points(curve)).max()
    back = shapely.distance(out, shapely.points(truth)).max()
    hd = float(max(there, back))
    promise = float(shapely.distance(out, shapely.points(stroke.points)).max())
    return hd, promise


def promise_of(stroke: Stroke, curve: np.ndarray, closed: bool) -> float:
    """The largest distance of an input point from ``curve``."""
    return float(shapely.distance(geometry(curve, closed), shapely.points(stroke.points)).max())


def ours(stroke: Stroke) -> tuple[int, np.ndarray, float]:
    start = time.perf_counter()
    _, segs, _ = smooth_stroke(stroke.points, T, closed=stroke.closed)
    return len(segs.straight), segs.sample(64), time.perf_counter() - start


def scipy_fit(stroke: Stroke) -> tuple[int, np.ndarray]:
    from scipy.interpolate import splev, splprep

    pts = stroke.points
    if stroke.closed:
        pts = np.vstack([pts, pts[:1]])
    u_dense = np.linspace(0, 1, 4000)

    def fit(s: float):
        tck, _ = splprep(pts.T, s=s, per=int(stroke.closed), quiet=2)
        curve = np.array(splev(u_dense, tck)).T
        knots = np.unique(tck[0][3:-3])
        return len(knots) - 1, curve

    lo, hi = 0.0, len(pts) * T * T
    best = fit(lo)
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        segs, curve = fit(mid)
        if promise_of(stroke, curve, False) <= T:
            lo, best = mid, (segs, curve)
        else:
            hi = mid
    return best


def paper_fits(strokes: list[Stroke]) -> list[tuple[int, np.ndarray] | None]:
    """Paper.js simplify on every stroke at every grid tolerance, in one node run."""
    if shutil.which("node") is None or not (NODE_DIR / "node_modules" / "paper").exists():
        return [None] * len(strokes)
    script = """
const paper = require('paper');
paper.setup(new paper.Size(1000, 1000));
const job = JSON.parse(require('fs').readFileSync(0, 'utf8'));
const out = job.strokes.map(s => job.grid.map(tol => {
  const p = new paper.Path({segments: s.points, closed: s.closed});
  p.simplify(tol);
  return p.segments.map(g => [g.point.x, g.point.y, g.handleIn.x, g.handleIn.y,
                              g.handleOut.x, g.handleOut.y]);
}));
process.stdout.write(JSON.stringify(out));
"""
    job = {
        "grid": PAPER_GRID.tolist(),
        "strokes": [{"points": s.points.tolist(), "closed": s.closed} for s in strokes],
    }
    run = subprocess.run(
        ["node", "-e", script], input=json.dumps(job), capture_output=True, text=True,
        cwd=NODE_DIR, check=True,
    )  # fmt: skip
    results = []
    for stroke, fits in zip(strokes, json.loads(run.stdout), strict=True):
        best = None
        for segments in fits:
            n_seg, curve = _paper_curve(np.array(segments), stroke.closed)
            if promise_of(stroke, curve, stroke.closed) <= T:
                best = (n_seg, curve)
        results.append(best)
    return results


def _paper_curve(seg: np.ndarray, closed: bool) -> tuple[int, np.ndarray]:
    p = seg[:, :2]
    h_in, h_out = seg[:, 2:4], seg[:, 4:6]
    nxt = np.arange(1, len(p) + (1 if closed else 0)) % len(p)
    cur = nxt - 1
    p0, p1, p2, p3 = p[cur], p[cur] + h_out[cur], p[nxt] + h_in[nxt], p[nxt]
    t = np.linspace(0, 1, 65)[None, :, None]
    s = 1 - t
    pts = (s**3 * p0[:, None] + 3 * s * s * t * p1[:, None] + 3 * s * t * t * p2[:, None]
           + t**3 * p3[:, None])  # fmt: skip
    return len(cur), pts.reshape(-1, 2)


#: The seeds of the strokes (``BENCH_SEEDS=0,10,20,30``): the table is seed 0's.
SEEDS = [int(s) for s in os.environ.get("BENCH_SEEDS", "0").split(",")]


def main() -> None:
    strokes = [
        stroke
        for seed in SEEDS
        for stroke in issue_strokes(seed=seed) + issue_strokes(uneven=True, seed=seed)
    ]
    papers = paper_fits(strokes)
    head = (
        "| stroke (sigma 0.3, T = 1) | smooth: segments / from true / max input | "
        "scipy splprep | Paper.js simplify | smooth time |"
    )
    print(head)
    print("|---|---|---|---|---|")
    wins = 0
    for k, (stroke, paper) in enumerate(zip(strokes, papers, strict=True)):
        n, curve, seconds = ours(stroke)
        hd, promise = measures(stroke, curve, stroke.closed)
        sn, scurve = scipy_fit(stroke)
        shd, spromise = measures(stroke, scurve, False)
        cells = [f"{n} / {hd:.2f} / {promise:.2f}", f"{sn} / {shd:.2f} / {spromise:.2f}"]
        if paper is None:
            cells.append("-")
        else:
            pn, pcurve = paper
            phd, ppromise = measures(stroke, pcurve, stroke.closed)
            cells.append(f"{pn} / {phd:.2f} / {ppromise:.2f}")
        name = stroke.name if len(SEEDS) == 1 else f"{stroke.name} (seed {SEEDS[k // 10]})"
        print(f"| {name} | " + " | ".join(cells) + f" | {seconds:.2f} s |", flush=True)
        others = [(sn, shd)] + ([] if paper is None else [(pn, phd)])
        wins += all(n <= m and hd < d for m, d in others)
    print(f"\nfewer or as many segments and closer to the truth than every other: "
          f"{wins} of {len(strokes)} strokes")  # fmt: skip


if __name__ == "__main__":
    main()
