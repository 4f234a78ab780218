"""circle-fit's step beside other builds' (issue 10's major-arc test and its cost).

``python tests/bench/circlefit.py BASELINE [OTHER ...]``: one circle-fit step (or
``BENCH_SCHEME``'s: ``scheme.step`` on the validated, scaled batch, as bench.py's "step
alone") on each case, for each directory given (put first on PYTHONPATH: one holding a
``circlesub`` package, or, as before issue 12, a top-level ``schemes`` one, e.g. a
worktree of c0b11fd) and for this tree. Each side runs ``BENCH_RUNS`` (default 7) timed
steps after a warm-up in a fresh process, ``BENCH_ROUNDS`` (default 5) processes per
side, the sides in turns so that load on the shared machine hits all alike. The table
gives medians over all runs of CPU seconds, the ratio to the first side, and, for
builds that have it, the major-arc test's (``major_arcs``) own time on the same spans
and its share of the step.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

RUNS = int(os.environ.get("BENCH_RUNS", "7"))
ROUNDS = int(os.environ.get("BENCH_ROUNDS", "5"))
#: Another scheme's step to time the same way (circle-four-point has a major-arc test too).
SCHEME = os.environ.get("BENCH_SCHEME", "circle-fit")

#: One process's measurements, printed as JSON: the step's CPU seconds per run, and
#: the major-arc test's alone (empty where the build has none).
_CHILD = r"""
import importlib, json, os, sys, time
here, case, runs, name = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
base = os.environ.get("CIRCLEFIT_SIDE")
flat = bool(base) and os.path.isfile(os.path.join(base, "schemes", "__init__.py"))
pkg = "schemes" if flat else "circlesub.schemes"  # "schemes": the layout before issue 12
S = importlib.import_module(pkg)
refine_mod = importlib.import_module(pkg + ".refine")
ends_mod = importlib.import_module(pkg + ".ends")
cf = importlib.import_module(pkg + ".circlefit")
scale = getattr(refine_mod, "scale_to_unit", None) or refine_mod._normalise
sys.path.insert(0, here)
from circlefit import case_batch
batch, carried = case_batch(S.Batch, case)
scheme = S.get_scheme(name)
valid = S.validate(batch, scheme)
cond = S.EndCondition(scheme.default_end)
ends = ends_mod.Ends.build(cond, cond, valid.count, valid.dim)
work, ends, _ = scale(valid, ends)
if carried:  # the next level: this build's first step, whose points carry normals
    work = scheme.step(work, ends)

def fresh():
    return S.Batch(work.points, work.offsets, work.closed, work.normals)  # no cache

def timed(call):
    call()  # warm-up
    out = []
    for _ in range(runs):
        clock = time.process_time()
        call()
        out.append(time.process_time() - clock)
    return out

step = timed(lambda: scheme.step(fresh(), ends))
arcs = []
if name == "circle-fit" and hasattr(cf, "major_arcs"):
    b = fresh()
    normals = cf.point_normals(b, ends)
    nxt = b.topology.shift(b.points, 1, axis=0)
    n_nxt = b.topology.shift(normals, 1, axis=0)
    args = (b, normals, ends, nxt, n_nxt)
    if hasattr(cf, "_fit"):  # since the major-arc test takes the fit's unit chords
        args += (cf._fit(b.points, nxt, normals, n_nxt)[2],)
    arcs = timed(lambda: cf.major_arcs(*args))
print(json.dumps({"step": step, "arcs": arcs}))
"""

#: The inputs; "carried": the step after the first, on points that carry normals
#: (what every later level of ``refine`` repeats), from half as many points.
CASES = (
    "1 x 1,000,000 closed",
    "1 x 1,000,000 closed, carried normals",
    "10,000 x 16 open",
    "10,000 x 31 open, carried normals",
)


def case_batch(batch_cls: type, case: str) -> tuple[object, bool]:
    """The bench's inputs, the same in every process: bench.py's curves, without
    importing bench.py (it imports this tree's package, not the side's)."""
    import numpy as np

    rng = np.random.default_rng(10)

    def blob(n: int) -> np.ndarray:  # a smooth closed curve, unevenly sampled
        t = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = 1 + 0.2 * np.sin(3 * t) + 0.1 * np.cos(5 * t)
        return np.column_stack((r * np.cos(t), r * np.sin(t)))

    def strokes(m: int, k: int) -> list[np.ndarray]:  # m open wavy strokes of k points
        t = np.linspace(0, 1, k)
        base = np.column_stack((t * 10, np.sin(3 * t)))
        return list(base[None] + rng.normal(0, 0.05, (m, k, 2)) + rng.normal(0, 5, (m, 1, 2)))

    carried = case.endswith("carried normals")
    if case.startswith("1 x"):
        return batch_cls.from_polylines([blob(500_000 if carried else 1_000_000)], True), carried
    return batch_cls.from_polylines(strokes(10_000, 16), False), carried


def measure(case: str, side: str | None) -> dict[str, list[float]]:
    """One fresh process's runs of ``side`` (a directory, or None for this tree)."""
    env = dict(os.environ)
    env.pop("CIRCLEFIT_SIDE", None)
    if side is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [side, env.get("PYTHONPATH")]))
        env["CIRCLEFIT_SIDE"] = side
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, str(Path(__file__).parent), case, str(RUNS), SCHEME],
        capture_output=True, text=True, check=True, env=env, cwd=side,
    )  # fmt: skip  # cwd: run from a checkout, ``-c`` would find its schemes/ first
    return json.loads(done.stdout)


def main() -> None:
    if len(sys.argv) < 2:
        raise SystemExit("usage: circlefit.py BASELINE [OTHER ...] (directories)")
    sides: dict[str, str | None] = {path: path for path in sys.argv[1:]}
    sides["this tree"] = None
    print(f"# {SCHEME} step, CPU seconds: medians of {ROUNDS} processes x {RUNS} runs, "
          "sides in turns; ratios to the first side", flush=True)  # fmt: skip
    print("| input | side | step (s) | x first | major_arcs (s) | share of step |")
    print("|---|---|---|---|---|---|")
    for case in CASES:
        got = {name: {"step": [], "arcs": []} for name in sides}
        for _ in range(ROUNDS):
            for name, path in sides.items():
                one = measure(case, path)
                for key in ("step", "arcs"):
                    got[name][key] += one[key]
        ref = statistics.median(got[next(iter(sides))]["step"])
        for name in sides:
            step = statistics.median(got[name]["step"])
            arcs = statistics.median(got[name]["arcs"]) if got[name]["arcs"] else None
            a = "- | -" if arcs is None else f"{arcs:.4f} | {arcs / step:.0%}"
            print(f"| {case} | {name} | {step:.4f} | {step / ref:.2f} | {a} |", flush=True)


if __name__ == "__main__":
    main()
