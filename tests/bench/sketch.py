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

Then :func:`speed` (issue 22's CPU times beside Paper.js's), :func:`drawings` (many
strokes in one call), :func:`inflections` (curvature sign changes beside Paper.js's) and
:func:`many` (the command on files of thousands of small strokes; ``BENCH_BASELINE`` sets
an older build beside it).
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
    path = smooth_stroke(stroke.points, T, closed=stroke.closed).path
    return len(path.straight), path.sample(64), time.perf_counter() - start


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


PAPER_GRIDS = """
const paper = require('paper');
paper.setup(new paper.Size(1000, 1000));
const job = JSON.parse(require('fs').readFileSync(0, 'utf8'));
const out = job.strokes.map(s => s.grid.map(tol => {
  const p = new paper.Path({segments: s.points, closed: s.closed});
  p.simplify(tol);
  return p.segments.map(g => [g.point.x, g.point.y, g.handleIn.x, g.handleIn.y,
                              g.handleOut.x, g.handleOut.y]);
}));
process.stdout.write(JSON.stringify(out));
"""


def paper_simplify(strokes: list[Stroke], grids: list[list[float]]) -> list[list[np.ndarray]]:
    """Paper.js simplify on every stroke at each tolerance of its grid, in one node run:
    per stroke and tolerance, its segments (point, handle in, handle out)."""
    job = {"strokes": [{"points": s.points.tolist(), "closed": s.closed, "grid": g}
                       for s, g in zip(strokes, grids, strict=True)]}  # fmt: skip
    run = subprocess.run(["node", "-e", PAPER_GRIDS], input=json.dumps(job), capture_output=True,
                         text=True, cwd=NODE_DIR, check=True)  # fmt: skip
    return [[np.array(g) for g in fits] for fits in json.loads(run.stdout)]


def paper_fits(strokes: list[Stroke]) -> list[tuple[int, np.ndarray] | None]:
    """Paper.js simplify on every stroke: the largest grid tolerance that keeps T."""
    if shutil.which("node") is None or not (NODE_DIR / "node_modules" / "paper").exists():
        return [None] * len(strokes)
    results = []
    fitted = paper_simplify(strokes, [PAPER_GRID.tolist()] * len(strokes))
    for stroke, fits in zip(strokes, fitted, strict=True):
        best = None
        for segments in fits:
            n_seg, curve = _paper_curve(segments, stroke.closed)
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


PAPER_TIMED = """
const paper = require('paper');
paper.setup(new paper.Size(1000, 1000));
const job = JSON.parse(require('fs').readFileSync(0, 'utf8'));
const out = job.strokes.map(s => {
  const times = [];
  for (let r = 0; r < job.repeats; r++) {
    const p = new paper.Path({segments: s.points, closed: s.closed});
    const t0 = process.cpuUsage();
    p.simplify(s.tol);
    const t = process.cpuUsage(t0);
    times.push((t.user + t.system) / 1e6);
  }
  times.sort((a, b) => a - b);
  return times[Math.floor(times.length / 2)];
});
process.stdout.write(JSON.stringify(out));
"""


def speed_strokes() -> list[tuple[str, np.ndarray, bool, float]]:
    """Issue 22's strokes: (name, points, closed, T); seeded."""
    rng = np.random.default_rng(22)
    out = []
    for n in (100, 1000, 10000):
        x = np.linspace(0, 50 * n / 100, n)
        pts = np.c_[x, 10 * np.sin(2 * np.pi * x / 50)] + rng.normal(0, 0.3, (n, 2))
        out.append((f"noisy sine, {n:,} points", pts, False, 1.0))
    for n in (100, 1000, 10000):
        t = np.linspace(0, 2 * np.pi, n, endpoint=False)
        pts = 50 * np.c_[np.cos(t), np.sin(t)] + rng.normal(0, 0.3, (n, 2))
        out.append((f"circle r 50, {n:,} points", pts, True, 1.0))
    return out


def real_strokes_of_test() -> list[tuple[str, np.ndarray, bool, float]]:
    """The vendored real pen strokes (fixtures/strokes-real), T = 1% of each diagonal."""
    try:
        from tests.helpers.strokes import real_strokes
    except ImportError:
        return []
    out = []
    for s in real_strokes(min_points=100):
        pts = s.points
        diagonal = float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
        out.append((f"real stroke {s.name} ({len(pts)} points)", pts, False, 0.01 * diagonal))
    return out


def _far(points: np.ndarray, curve: np.ndarray, closed: bool, step: float) -> float:
    """The largest distance of ``points`` from the polyline ``curve``, from its samples
    ``step`` apart (a k-d tree; at most ``step / 2`` more than the true distance)."""
    from scipy.spatial import cKDTree

    ring = np.vstack([curve, curve[:1]]) if closed else curve
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ring, axis=0).T))])
    at = np.linspace(0.0, s[-1], max(2, int(np.ceil(s[-1] / step)) + 1))
    dense = np.c_[np.interp(at, s, ring[:, 0]), np.interp(at, s, ring[:, 1])]
    return float(cKDTree(dense).query(points)[0].max())


def _cpu(fn, repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def speed() -> None:
    """CPU time of the fit, ours in process and Paper.js's in node, side by side; Paper.js
    at the largest grid tolerance whose largest input distance is at most ours."""
    have_paper = shutil.which("node") is not None
    have_paper = have_paper and (NODE_DIR / "node_modules" / "paper").exists()
    rows = speed_strokes() + real_strokes_of_test()
    print("\n| stroke | smooth: segments / max input / CPU "
          "| Paper.js: segments / max input / CPU | time ratio |")  # fmt: skip
    print("|---|---|---|---|")
    matched = []
    for name, pts, closed, tol in rows:
        result = smooth_stroke(pts, tol, closed=closed)

        def fit(pts=pts, closed=closed, tol=tol):
            return smooth_stroke(pts, tol, closed=closed)

        seconds = _cpu(fit, 3 if len(pts) > 5000 else 5)
        dev = _far(pts, result.path.sample(64), closed, tol / 200)
        matched.append((name, pts, closed, tol, len(result.path.straight), dev, seconds))
    papers: list = [None] * len(matched)
    if have_paper:
        grids = paper_fits_at([Stroke(m[0], m[1], m[1], m[2], 0) for m in matched],
                              [m[3] for m in matched])  # fmt: skip
        chosen = []
        for m, fits in zip(matched, grids, strict=True):
            ok = [(tol, n, d) for tol, n, d in fits if d <= m[5]]
            chosen.append(max(ok) if ok else None)
        todo = [(m, c) for m, c in zip(matched, chosen, strict=True) if c is not None]
        job = {"repeats": 5, "strokes": [{"points": m[1].tolist(), "closed": m[2],
                                          "tol": c[0]} for m, c in todo]}  # fmt: skip
        run = subprocess.run(["node", "-e", PAPER_TIMED], input=json.dumps(job),
                             capture_output=True, text=True, cwd=NODE_DIR, check=True)  # fmt: skip
        times = iter(json.loads(run.stdout))
        papers = [None if c is None else (c[1], c[2], next(times)) for c in chosen]
    for (name, _, _, _, n, dev, sec), paper in zip(matched, papers, strict=True):
        if paper is None:
            print(f"| {name} | {n} / {dev:.3f} / {sec * 1000:.1f} ms | - | - |")
        else:
            pn, pdev, psec = paper
            ratio = sec / psec if psec > 0 else float("inf")
            cells = (
                f"{n} / {dev:.3f} / {sec * 1000:.1f} ms | {pn} / {pdev:.3f} / {psec * 1000:.1f} ms"
            )
            print(f"| {name} | {cells} | {ratio:.1f}x |", flush=True)


def paper_fits_at(
    strokes: list[Stroke], tols: list[float], grid: int = 30
) -> list[list[tuple[float, int, float]]]:
    """Per stroke, Paper.js simplify at a grid of ``grid`` tolerances about its own T
    (squared distances: Paper.js compares them to its tolerance): (tolerance, segments,
    largest input distance)."""
    grids = [(np.geomspace(0.02, 4.0, grid) * t * t).tolist() for t in tols]
    fitted = paper_simplify(strokes, grids)
    out = []
    for stroke, t, grid, fits in zip(strokes, tols, grids, fitted, strict=True):
        row, step = [], t / 200
        for tol, segments in zip(grid, fits, strict=True):
            n_seg, curve = _paper_curve(segments, stroke.closed)
            row.append((tol, n_seg, _far(stroke.points, curve, stroke.closed, step)))
        out.append(row)
    return out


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


def sign_changes(curve: np.ndarray) -> int:
    """How often the curvature of a densely sampled curve changes sign: the turns between
    its chords (zero-length chords dropped), those below 1e-9 radians (a line's
    rounding) counted as no turn."""
    d = np.diff(curve, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 0]
    turn = np.arctan2(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0], (d[:-1] * d[1:]).sum(axis=1))
    signs = np.sign(turn[np.abs(turn) > 1e-9])
    return int((signs[1:] != signs[:-1]).sum())


def inflections() -> None:
    """Issue 22, point 2: curvature sign changes per stroke, smooth against Paper.js at the
    largest grid tolerance whose largest input distance is at most smooth's (as
    :func:`speed`), on the speed strokes, the real strokes and the issue strokes."""
    if shutil.which("node") is None or not (NODE_DIR / "node_modules" / "paper").exists():
        print("inflections: Paper.js is not installed (make bench-sketch installs it)")
        return
    rows = speed_strokes() + real_strokes_of_test()
    rows += [(s.name, s.points, s.closed, T) for s in issue_strokes() + issue_strokes(uneven=True)]
    ours_ = []
    for _, pts, closed, tol in rows:
        path = smooth_stroke(pts, tol, closed=closed).path
        curve = path.sample(64)
        dev = _far(pts, curve, closed, tol / 200)
        ours_.append((len(path.straight), sign_changes(curve), dev))
    grids = [(np.geomspace(0.02, 4.0, 30) * t * t).tolist() for _, _, _, t in rows]
    fitted = paper_simplify([Stroke(r[0], r[1], r[1], r[2], 0) for r in rows], grids)
    print("\n| stroke | smooth: segments / sign changes | Paper.js: segments / sign changes |")
    print("|---|---|---|")
    more = 0
    for (name, pts, closed, tol), (n, changes, dev), fits in zip(rows, ours_, fitted, strict=True):
        best = None
        for segments in fits:  # grid ascending: the last that keeps smooth's deviation
            pn, curve = _paper_curve(segments, closed)
            if _far(pts, curve, closed, tol / 200) <= dev:
                best = (pn, sign_changes(curve))
        cell = "-" if best is None else f"{best[0]} / {best[1]}"
        more += best is not None and changes > best[1]
        print(f"| {name} | {n} / {changes} | {cell} |", flush=True)
    print(f"\nstrokes with more sign changes than Paper.js: {more} of {len(rows)}")


def drawings() -> None:
    """Issue 22's per-drawing ratio: many strokes fitted in one ``smooth_strokes`` call
    (one batch, as ``circlesub smooth`` fits a file), beside the sum of Paper.js's CPU
    times on the same strokes, each at the largest grid tolerance whose largest input
    distance is at most smooth's on that stroke. The drawings: the vendored real
    strokes (4 points or more), and copies of them jittered by N(0, 0.2) (seeded), at
    T = 1% of each stroke's diagonal."""
    from circlesub.schemes.fit import smooth_strokes
    from tests.helpers.strokes import real_strokes

    if shutil.which("node") is None or not (NODE_DIR / "node_modules" / "paper").exists():
        print("drawings: Paper.js is not installed (make bench-sketch installs it)")
        return
    base = [s.points for s in real_strokes(min_points=4)]
    rng = np.random.default_rng(22)
    print("\n| drawing | smooth: segments / CPU | Paper.js: segments / CPU | time ratio |")
    print("|---|---|---|---|")
    for count in (len(base), 300, 1000):
        strokes = base if count == len(base) else [
            base[k % len(base)] + rng.normal(0, 0.2, base[k % len(base)].shape)
            for k in range(count)
        ]  # fmt: skip
        tols = [0.01 * float(np.hypot(*(p.max(axis=0) - p.min(axis=0)))) for p in strokes]
        t0 = time.process_time()
        fitted = smooth_strokes(strokes, tols)
        seconds = time.process_time() - t0
        segments = sum(len(r.path.straight) for r in fitted)
        devs = [_far(p, r.path.sample(64), False, t / 200)
                for p, r, t in zip(strokes, fitted, tols, strict=True)]  # fmt: skip
        grids = paper_fits_at([Stroke("", p, p, False, 0) for p in strokes], tols, 12)
        chosen = [max([f for f in fits if f[2] <= d] or [min(fits)])
                  for fits, d in zip(grids, devs, strict=True)]  # fmt: skip
        todo = [{"points": p.tolist(), "closed": False, "tol": c[0]}
                for p, c in zip(strokes, chosen, strict=True)]  # fmt: skip
        job = {"repeats": 1, "strokes": todo}
        run = subprocess.run(["node", "-e", PAPER_TIMED], input=json.dumps(job),
                             capture_output=True, text=True, cwd=NODE_DIR, check=True)  # fmt: skip
        paper = float(sum(json.loads(run.stdout)))
        points = sum(len(p) for p in strokes)
        print(f"| {count:,} strokes, {points:,} points | {segments:,} / {seconds:.2f} s | "
              f"{sum(c[1] for c in chosen):,} / {paper:.2f} s | {seconds / paper:.1f}x |",
              flush=True)  # fmt: skip


def _many_svg(path: Path, kind: str, count: int, rng: np.random.Generator) -> int:
    """An SVG of ``count`` polylines of issue 22's many-strokes cases (and polygons: closed
    rings without corners, as icons' blobs and dots); its points."""
    points = 0
    with open(path, "w") as f:
        f.write('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 2000 2000">\n')
        for _ in range(count):
            cx, cy = rng.uniform(0, 2000, 2)
            if kind == "arc":  # a small noisy arc: 12 points, radius 3-20, 0.5-2 radians
                t, r = np.linspace(0, rng.uniform(0.5, 2), 12), rng.uniform(3, 20)
                pts = np.c_[cx + r * np.cos(t), cy + r * np.sin(t)] + rng.normal(0, 0.1, (12, 2))
            elif kind == "wave":  # 40 points along 30 units of a sine
                x = np.linspace(0, 30, 40)
                pts = np.c_[cx + x, cy + 3 * np.sin(x / 5)] + rng.normal(0, 0.1, (40, 2))
            elif kind == "ring":  # a closed noisy ellipse of 30 points, radius 5-20, 5:3
                t, r = np.linspace(0, 2 * np.pi, 30, endpoint=False), rng.uniform(5, 20)
                pts = np.c_[cx + r * np.cos(t), cy + 0.6 * r * np.sin(t)]
                pts += rng.normal(0, 0.1, (30, 2))
            else:  # 3 points of a random walk
                pts = np.c_[cx, cy] + np.cumsum(rng.normal(0, 2, (3, 2)), axis=0)
            text = " ".join(f"{x:.2f},{y:.2f}" for x, y in pts)
            tag = "polygon" if kind == "ring" else "polyline"
            f.write(f'<{tag} fill="none" stroke="black" points="{text}"/>\n')
            points += len(pts)
        f.write("</svg>\n")
    return points


def many() -> None:
    """Issue 22's many-strokes cases, ``circlesub smooth file.svg --tolerance 0.5`` as a
    user runs it (read, fit, write), CPU of the whole command; its target is 10 s each.
    Then fewer small arcs and rings under ``--path-style arcs``.
    With ``BENCH_BASELINE=/path/to/old/circlesub``, that build runs each case in the same
    turn (old, then new, twice) and the ratio of the medians is printed."""
    import tempfile

    from tests.bench.limits import run

    def cpu(argv: list[str], cwd: Path) -> float:
        done = run(argv, cwd, timeout=900)
        if done["rc"] != 0:
            raise RuntimeError(f"{' '.join(argv)}: exit {done['rc']}: {done['stderr']}")
        return float(done["cpu"])

    new = str(Path(sys.executable).parent / "circlesub")
    old = os.environ.get("BENCH_BASELINE")
    rng = np.random.default_rng(25)
    print("\n| many strokes, T 0.5 | CPU | " + ("baseline CPU | ratio |" if old else ""))
    print("|---|---|" + ("---|---|" if old else ""))
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path(tmp)
        cases = [("arc", 50_000, "cubic"), ("walk", 20_000, "cubic"), ("wave", 5_000, "cubic"),
                 ("ring", 5_000, "cubic"), ("arc", 5_000, "arcs"),
                 ("ring", 500, "arcs")]  # fmt: skip
        for kind, count, style in cases:
            points = _many_svg(cwd / "in.svg", kind, count, rng)
            argv = ["smooth", "in.svg", "--tolerance", "0.5", "-o", "out.svg"]
            argv += ["--path-style", style]
            ours, theirs = [], []
            for _ in range(2):
                if old:
                    theirs.append(cpu([old, *argv], cwd))
                ours.append(cpu([new, *argv], cwd))
            what = {"arc": "small arcs", "walk": "3-point strokes", "wave": "40-point waves",
                    "ring": "closed 30-point ellipses"}[kind]  # fmt: skip
            what += " as arcs" if style == "arcs" else ""
            row = f"| {count:,} {what} ({points:,} points) | {np.median(ours):.1f} s |"
            if old:
                row += f" {np.median(theirs):.1f} s | {np.median(ours) / np.median(theirs):.2f} |"
            print(row, flush=True)


if __name__ == "__main__":
    main()
    speed()
    drawings()
    inflections()
    many()
