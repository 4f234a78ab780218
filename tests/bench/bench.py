"""circlesub benchmarks (``make bench``): one table, medians measured side by side.

Not part of the test suite: times on shared machines drift, so only this script
measures them, and it prints ratios of figures taken in the same run.

Sections:
1. kernels in process: one step of each scheme producing ~1M points from one closed
   2D polyline (500,000 -> 1,000,000), and from 10,000 polylines of 16 points
   (-> 310,000); through the public ``refine`` (validation and scaling included);
2. the usual alternative for the same output size: ``scipy.interpolate.splprep`` +
   ``splev`` (periodic for closed input, one call per polyline), and a
   straightforward per-polyline use of circle-four-point (``refine_polyline`` in a
   loop) and a plain span-by-span Python implementation (tests/helpers/reference.py), as
   ratios against our batch;
3. the whole command, CSV in, SVG and curvature CSV out: wall seconds, peak memory;
4. each reader alone, ``BENCH_READER_POINTS`` points (default 1,000,000) into the
   core's arrays: seconds and the memory added per input point, in a fresh process;
   with ``BENCH_READER_BASELINE`` (a directory holding another ``circlesub`` package,
   put first on PYTHONPATH) the same runs of that code interleaved, and the ratio;
5. start-up: ``circlesub --version``;
6. conic-fit (experimental, so not in 1): one step, against circle-four-point's,
   timed in turns; with ``BENCH_CONIC_BASELINE`` (a directory holding another
   ``circlesub`` package, put first on PYTHONPATH) the same step of that code beside
   ours, each in fresh processes in turns, also with ``CIRCLESUB_NO_COMPILED=1`` (the
   switch of the builds that had a compiled conic-fit kernel: their numpy path);
7. the SVG and curvature writers; with ``BENCH_WRITER_BASELINE`` (a directory holding
   another build's ``circlesub`` package) against that build's, in fresh processes in
   turns, the bytes checked equal.

``BENCH_ONLY=readers`` runs section 4 alone, ``BENCH_ONLY=conic`` section 6 alone.
"""

from __future__ import annotations

import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))  # tests.helpers

from circlesub.schemes import (  # noqa: E402
    Batch,
    EndCondition,
    get_scheme,
    refine,
    refine_polyline,
    scheme_class,
    scheme_names,
    validate,
)
from circlesub.schemes.ends import Ends  # noqa: E402
from circlesub.schemes.refine import scale_to_unit  # noqa: E402
from tests.helpers.reference import circle_four_point_closed  # noqa: E402

RUNS = int(os.environ.get("BENCH_RUNS", "5"))
CIRCLESUB = str(Path(sys.executable).with_name("circlesub"))


def median_time(call: Callable[[], object], runs: int = RUNS) -> float:
    call()  # warm-up
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def blob(n: int, rng: np.random.Generator, dim: int = 2) -> np.ndarray:
    """A smooth closed curve, unevenly sampled."""
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = 1 + 0.2 * np.sin(3 * t) + 0.1 * np.cos(5 * t)
    pts = np.column_stack((r * np.cos(t), r * np.sin(t)))
    if dim == 3:
        pts = np.column_stack((pts, 0.3 * np.sin(2 * t)))
    return pts


def strokes(m: int, k: int, rng: np.random.Generator, dim: int = 2) -> list[np.ndarray]:
    """``m`` open wavy strokes of ``k`` points."""
    t = np.linspace(0, 1, k)
    base = np.column_stack((t * 10, np.sin(3 * t)))
    if dim == 3:
        base = np.column_stack((base, np.cos(2 * t)))
    return list(base[None] + rng.normal(0, 0.05, (m, k, dim)) + rng.normal(0, 5, (m, 1, dim)))


def row(table: list[list[str]], *cells: object) -> None:
    table.append([str(c) for c in cells])
    print("  ".join(str(c) for c in cells), file=sys.stderr, flush=True)


def kernels(table: list[list[str]], rng: np.random.Generator) -> dict[str, float]:
    times = {}
    for dim in (2, 3):
        one = Batch.from_polylines([blob(500_000, rng, dim)], True)
        many = Batch.from_polylines(strokes(10_000, 16, rng, dim), False)
        for name in scheme_names():
            cls = scheme_class(name)
            if dim not in cls.dimensions or cls.experimental:
                continue
            for label, batch in (("1 x 500,000 closed", one), ("10,000 x 16 open", many)):
                out = len(refine(batch, name, 1).points)
                t = median_time(lambda b=batch, n=name: refine(b, n, 1))
                times[f"{name}/{dim}D/{label}"] = t
                step = median_time(step_only(batch, name))
                row(table, "kernel", f"{name} {dim}D", label, f"{out:,}", f"{t:.4f}",
                    f"{out / t / 1e6:.1f}", f"step alone {out / step / 1e6:.1f} M/s")  # fmt: skip
    return times


def step_only(batch: Batch, name: str) -> Callable[[], object]:
    """One ``scheme.step`` on the validated, scaled batch (what ``refine`` repeats)."""
    scheme = get_scheme(name)
    valid = validate(batch, scheme)
    cond = EndCondition(scheme.default_end)
    ends = Ends.build(cond, cond, valid.count, valid.dim)
    work, ends, _ = scale_to_unit(valid, ends)

    def call() -> object:
        fresh = Batch(work.points, work.offsets, work.closed, work.normals)  # no cache
        return scheme.step(fresh, ends)

    return call


def alternatives(table: list[list[str]], rng: np.random.Generator, ours: dict) -> None:
    from scipy.interpolate import splev, splprep

    closed = blob(500_000, rng)
    u_out = np.linspace(0, 1, 1_000_000, endpoint=False)

    def scipy_one() -> None:
        pts = np.vstack((closed, closed[:1]))
        tck, _ = splprep(pts.T, s=0, per=1)
        splev(u_out, tck)

    t = median_time(scipy_one, max(3, RUNS // 2))
    base = ours["circle-four-point/2D/1 x 500,000 closed"]
    row(
        table,
        "alternative",
        "splprep+splev (periodic)",
        "1 x 500,000 closed",
        "1,000,000",
        f"{t:.4f}",
        f"{1e6 / t / 1e6:.1f}",
        f"ratio {t / base:.1f} x circle-four-point",
    )

    lines = strokes(10_000, 16, rng)
    u16 = np.linspace(0, 1, 31)

    def scipy_many() -> None:
        for p in lines:
            tck, _ = splprep(p.T, s=0)
            splev(u16, tck)

    t = median_time(scipy_many, max(3, RUNS // 2))
    base = ours["circle-four-point/2D/10,000 x 16 open"]
    row(
        table,
        "alternative",
        "splprep+splev per polyline",
        "10,000 x 16 open",
        "310,000",
        f"{t:.4f}",
        f"{0.31 / t:.1f}",
        f"ratio {t / base:.1f} x circle-four-point",
    )

    def loop() -> None:
        for p in lines:
            refine_polyline(p, "circle-four-point", 1)

    t = median_time(loop, max(3, RUNS // 2))
    row(table, "alternative", "circle-four-point one polyline at a time", "10,000 x 16 open",
        "310,000", f"{t:.4f}", f"{0.31 / t:.1f}", f"ratio {t / base:.1f} x the batch")  # fmt: skip

    sample = closed[::10]  # 50,000 points: the plain loop is slow
    t = median_time(lambda: circle_four_point_closed(sample), 1)
    rate = 2 * len(sample) / t / 1e6
    fast = 1.0 / ours["circle-four-point/2D/1 x 500,000 closed"]
    row(
        table,
        "alternative",
        "circle-four-point span by span in Python",
        "1 x 50,000 closed",
        "100,000",
        f"{t:.4f}",
        f"{rate:.2f}",
        f"ratio {fast / rate:.0f} x slower per point",
    )


def run_command(args: list[str]) -> tuple[float, int]:
    """Wall seconds and peak RSS (bytes) of one command."""
    start = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if status:
        raise SystemExit(f"command failed: {' '.join(args)}")
    return wall, usage.ru_maxrss * 1024


def whole_command(table: list[list[str]], rng: np.random.Generator, tmp: Path) -> None:
    big = tmp / "big.csv"
    pts = blob(62_500, rng)
    np.savetxt(big, pts, delimiter=",", header="x,y", comments="", fmt="%.9f")
    cfg = tmp / "closed.yaml"
    cfg.write_text("closed: true\n")
    many = tmp / "many.csv"
    lines = strokes(10_000, 16, rng)
    ids = np.repeat(np.arange(10_000), 16)
    table_rows = np.column_stack((ids, np.concatenate(lines)))
    np.savetxt(many, table_rows, delimiter=",", header="polyline,x,y", comments="",
               fmt=["%d", "%.9f", "%.9f"])  # fmt: skip
    jobs = [
        ("1 x 62,500 closed, depth 4", big, ["-c", str(cfg)], 1_000_000),
        ("10,000 x 16 open, depth 4", many, [], 10_000 * (15 * 16 + 1)),
    ]
    for label, source, extra, n_out in jobs:
        args = [CIRCLESUB, "refine", str(source), "--depth", "4", *extra,
                "-o", str(tmp / "out.svg"), "--curvature", str(tmp / "curv.csv")]  # fmt: skip
        run_command(args)  # warm-up (file cache)
        results = [run_command(args) for _ in range(RUNS)]
        wall = statistics.median(r[0] for r in results)
        peak = max(r[1] for r in results)
        row(table, "command", "refine CSV -> SVG + curvature CSV", label, f"{n_out:,}",
            f"{wall:.3f}", f"{n_out / wall / 1e6:.2f}",
            f"peak {peak / 2**20:.0f} MiB = {peak / n_out:.0f} B/point")  # fmt: skip


#: Points per reader input (``BENCH_READER_POINTS``; up to limits.max_points, 10M).
READER_POINTS = int(os.environ.get("BENCH_READER_POINTS", "1000000"))
# One reader run in a fresh process: the bytes read and parsed into the core's arrays
# (a Batch); prints its seconds (wall, then CPU: on a loaded machine the wall time
# measures the load too), or (with "memory") the peak bytes allocated while it ran
# (tracemalloc, numpy's buffers included; traced in a run of its own, as tracing
# slows the Python objects down).
_READ_ONE = """
import sys, time, tracemalloc
from circlesub.io.readers import Limits, read_document
from circlesub.io.readers.source import read_source
from circlesub.schemes import Batch
# imported before the clock starts (start-up is timed in its own section)
import circlesub.io.readers.csv_reader, circlesub.io.readers.json_reader
import circlesub.io.readers.svg_reader
import circlesub.io.readers.geojson_reader
path, fmt, what = sys.argv[1:4]
limits = Limits(max_bytes=2**40, max_points=10**8)
if what == "memory":
    tracemalloc.start()
start, cpu = time.perf_counter(), time.process_time()
doc = read_document(path, read_source(path, limits), fmt, limits=limits).document
batch = Batch.from_polylines([p.points for p in doc.polylines], [False] * len(doc.polylines))
wall, cpu = time.perf_counter() - start, time.process_time() - cpu
if what == "memory":
    print(tracemalloc.get_traced_memory()[1], 0, len(batch.points))
else:
    print(wall, cpu, len(batch.points))
"""


def reader_inputs(n: int, rng: np.random.Generator, tmp: Path) -> list[tuple[str, Path, str]]:
    """One file per reader and layout, ``n`` points each (polylines of 1,000 points)."""
    pts = np.round(blob(n, rng) * 1000, 3)
    k = 1000
    ids = np.arange(n) // k
    text = [f"{x:.3f},{y:.3f}" for x, y in pts.tolist()]
    out = []

    def write(name: str, label: str, fmt: str, body: str) -> None:
        (tmp / name).write_text(body)
        out.append((label, tmp / name, fmt))

    write("plain.csv", "CSV x,y", "csv", "x,y\n" + "\n".join(text) + "\n")
    write(
        "ids.csv",
        "CSV polyline,x,y",
        "csv",
        "polyline,x,y\n" + "\n".join(f"p{i},{t}" for i, t in zip(ids, text, strict=True)),
    )
    write("quoted.csv", 'CSV "x","y" header', "csv", '"x","y"\n' + "\n".join(text) + "\n")
    chunks = [pts[i : i + k] for i in range(0, n, k)]
    lists = [",".join(f"[{x:.3f},{y:.3f}]" for x, y in c.tolist()) for c in chunks]
    write("own.json", "JSON", "json", '{"polylines":[' + ",".join(
        f'{{"id":"p{i}","points":[{c}]}}' for i, c in enumerate(lists)) + "]}")  # fmt: skip
    write("geo.json", "GeoJSON", "json", '{"type":"FeatureCollection","features":[' + ",".join(
        f'{{"type":"Feature","properties":{{}},"geometry":{{"type":"LineString",'
        f'"coordinates":[{c}]}}}}' for c in lists) + "]}")  # fmt: skip
    svg = '<svg xmlns="http://www.w3.org/2000/svg">'
    flat = [" ".join(f"{x:.3f},{y:.3f}" for x, y in c.tolist()) for c in chunks]
    write("polyline.svg", "SVG polyline", "svg",
          svg + "".join(f'<polyline points="{f}"/>' for f in flat) + "</svg>")  # fmt: skip
    write("path.svg", "SVG path", "svg",
          svg + "".join(f'<path d="M{f[: f.index(" ")]} L{f[f.index(" "):]}"/>'
                        for f in flat) + "</svg>")  # fmt: skip
    each = "".join(f'<path d="M{f.replace(" ", " L")}"/>' for f in flat)
    write("path-each.svg", "SVG path, L per point", "svg", svg + each + "</svg>")
    return out


#: Another circlesub package's directory, read side by side (``BENCH_READER_BASELINE``).
READER_BASELINE = os.environ.get("BENCH_READER_BASELINE")


def readers(table: list[list[str]], rng: np.random.Generator, tmp: Path) -> None:
    """Each reader into the core's arrays: the targets are 1M points/s and 200 B/point."""
    n = READER_POINTS
    for label, path, fmt in reader_inputs(n, rng, tmp):

        def measure(
            what: str, code: str | None, path: Path = path, fmt: str = fmt
        ) -> tuple[float, float]:
            env = dict(os.environ)
            if code is not None:
                env["PYTHONPATH"] = os.pathsep.join(filter(None, [code, env.get("PYTHONPATH")]))
            done = subprocess.run(
                [sys.executable, "-c", _READ_ONE, str(path), fmt, what],
                capture_output=True, text=True, check=True, env=env,
            )  # fmt: skip
            value, cpu, count = done.stdout.split()
            assert int(count) == n, (path, count)
            return float(value), float(cpu)

        sides = (
            {"ours": None} if READER_BASELINE is None else {"ours": None, "base": READER_BASELINE}
        )
        times: dict[str, list[tuple[float, float]]] = {side: [] for side in sides}
        for _ in range(max(1, min(RUNS, 3))):  # in turns, so that load hits both alike
            for side, code in sides.items():
                times[side].append(measure("time", code))
        wall = {side: statistics.median(t[0] for t in v) for side, v in times.items()}
        cpu = {side: statistics.median(t[1] for t in v) for side, v in times.items()}
        peak = {side: measure("memory", code)[0] for side, code in sides.items()}
        size = path.stat().st_size
        note = (f"CPU {n / cpu['ours'] / 1e6:.2f} M/s, peak {peak['ours'] / n:.0f} B/point "
                "(targets: 1 M points/s, 200 B/point)")  # fmt: skip
        if "base" in wall:
            note += (f"; baseline {n / wall['base'] / 1e6:.2f} M/s (CPU "
                     f"{n / cpu['base'] / 1e6:.2f}), {peak['base'] / n:.0f} B/point: "
                     f"{wall['base'] / wall['ours']:.2f} x faster (CPU "
                     f"{cpu['base'] / cpu['ours']:.2f} x)")  # fmt: skip
        row(table, "reader", f"{label} -> Batch", f"{size / 2**20:.0f} MiB", f"{n:,}",
            f"{wall['ours']:.3f}", f"{n / wall['ours'] / 1e6:.2f}", note)  # fmt: skip


def startup(table: list[list[str]]) -> None:
    times = [run_command([CIRCLESUB, "--version"])[0] for _ in range(max(RUNS, 10))]
    row(table, "start-up", "circlesub --version", "", "", f"{statistics.median(times):.3f}")


# --------------------------------------------------------------------------- writers


#: Another circlesub package's directory, whose writers are timed beside ours
#: (``BENCH_WRITER_BASELINE``: a regular install's site-packages, or a checkout's
#: ``cli/`` and ``schemes/`` linked as ``circlesub/`` and ``circlesub/schemes/``).
WRITER_BASELINE = os.environ.get("BENCH_WRITER_BASELINE")

#: The writers on the 1M-point job's refined data (62,500 closed points, depth 4), in a
#: fresh process for the code first on PYTHONPATH: per writer, the median seconds and a
#: digest of the bytes. Older builds had the writers at ``circlesub.writers``.
_WRITERS = """
import hashlib, statistics, sys, time
import numpy as np
from circlesub import figures
from circlesub.model import Refined
from circlesub.schemes import Batch, arc_length_and_curvature, refine
try:
    from circlesub.io import writers
except ImportError:
    from circlesub import writers
runs = int(sys.argv[1])
rng = np.random.default_rng(12)
t = np.sort(rng.uniform(0, 2 * np.pi, 62_500))
r = 1 + 0.2 * np.sin(3 * t) + 0.1 * np.cos(5 * t)
out = refine(Batch.from_polylines([np.column_stack((r * np.cos(t), r * np.sin(t)))], True),
             "circle-four-point", 4)
is_input = np.zeros(len(out.points), dtype=bool)
is_input[:: 2**4] = True
refined = Refined(out, is_input, ["blob"], [{}])
s, kappa = arc_length_and_curvature(out)
inputs = out.points[is_input]
control = Batch(inputs, np.array([0, len(inputs)]), out.closed)
calls = {
    "SVG 6 decimals": lambda: writers.svg_document(refined, 6),
    "SVG + comb + input": lambda: figures.refine_figure(refined, kappa, 6, control=control,
                                                        draw_comb=True),
    "curvature CSV": lambda: writers.curvature_csv(refined, s, kappa, 6),
}
for label, call in calls.items():
    data = bytes(call())  # warm-up
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    print(label, statistics.median(times), hashlib.sha256(data).hexdigest(), sep="\t")
"""


def svg_writers(table: list[list[str]]) -> None:
    """The writers on the 1M-point job, each side in fresh processes in turns; with
    ``BENCH_WRITER_BASELINE``, against that build's writers (the bytes must be equal)."""
    sides = {"ours": None} if WRITER_BASELINE is None else {"ours": None, "base": WRITER_BASELINE}
    found: dict[str, dict[str, list[float]]] = {side: {} for side in sides}
    digests: dict[str, dict[str, str]] = {side: {} for side in sides}
    for _ in range(max(1, min(RUNS, 3))):  # in turns, so that load hits both alike
        for side, code in sides.items():
            env = dict(os.environ)
            if code is not None:
                env["PYTHONPATH"] = os.pathsep.join(filter(None, [code, env.get("PYTHONPATH")]))
            done = subprocess.run([sys.executable, "-c", _WRITERS, str(RUNS)],
                                  capture_output=True, text=True, check=True, env=env)  # fmt: skip
            for line in done.stdout.splitlines():
                label, seconds, digest = line.split("\t")
                found[side].setdefault(label, []).append(float(seconds))
                digests[side][label] = digest
    n = 1_000_000
    for label, times in found["ours"].items():
        ours = statistics.median(times)
        note = ""
        if "base" in found:
            if digests["base"][label] != digests["ours"][label]:
                raise SystemExit(f"writers: {label}: our bytes differ from the baseline's")
            base = statistics.median(found["base"][label])
            note = f"baseline {base:.3f} s: {base / ours:.2f} x, same bytes"
        row(table, "writer", label, "1 x 62,500 closed, depth 4", f"{n:,}", f"{ours:.3f}",
            f"{n / ours / 1e6:.2f}", note)  # fmt: skip


def import_costs(table: list[list[str]]) -> None:
    """What the SVG machinery costs at start-up: fresh interpreters, medians."""
    python = sys.executable
    cases = [
        ("python -c pass", "pass"),
        ("import numpy", "import numpy"),
        ("import svgwrite", "import svgwrite"),
        ("import circlesub.io.writers", "import circlesub.io.writers"),
        ("import circlesub.io.svg", "import circlesub.io.svg"),
    ]
    for label, code in cases:
        times = [run_command([python, "-c", code])[0] for _ in range(max(RUNS, 10))]
        row(table, "import", label, "", "", f"{statistics.median(times):.3f}")


#: Another circlesub package's directory, whose conic-fit step is timed beside ours
#: (``BENCH_CONIC_BASELINE``).
CONIC_BASELINE = os.environ.get("BENCH_CONIC_BASELINE")

#: One conic-fit step of a case of :func:`conic_cases`, timed in a fresh process
#: (medians of wall and CPU seconds), for the code first on PYTHONPATH.
_CONIC_STEP = """
import statistics, sys, time
sys.path.insert(0, sys.argv[1])
import bench
call = bench.step_only(bench.conic_cases()[sys.argv[2]], "conic-fit")
call()  # warm-up
wall, cpu = [], []
for _ in range(int(sys.argv[3])):
    start, clock = time.perf_counter(), time.process_time()
    call()
    wall.append(time.perf_counter() - start)
    cpu.append(time.process_time() - clock)
print(statistics.median(wall), statistics.median(cpu))
"""


def conic_cases() -> dict[str, Batch]:
    """The conic-fit bench's inputs, the same in every process."""
    rng = np.random.default_rng(13)
    return {
        "1 x 500,000 closed": Batch.from_polylines([blob(500_000, rng)], True),
        "10,000 x 16 open": Batch.from_polylines(strokes(10_000, 16, rng), False),
    }


def conic_fit(table: list[list[str]]) -> None:
    """conic-fit's step against circle-four-point's, in turns; and against
    ``BENCH_CONIC_BASELINE``'s (its compiled kernel where it has one, and its numpy
    path), each side in fresh processes, in turns."""
    cases = conic_cases()
    for label, batch in cases.items():
        calls = {
            "circle-four-point": step_only(batch, "circle-four-point"),
            "conic-fit": step_only(batch, "conic-fit"),
        }
        out = len(refine(batch, "circle-four-point", 1).points)
        times: dict[str, list[float]] = {name: [] for name in calls}
        for call in calls.values():
            call()  # warm-up
        for _ in range(RUNS):  # in turns, so that load on the machine hits all alike
            for name, call in calls.items():
                start = time.perf_counter()
                call()
                times[name].append(time.perf_counter() - start)
        t = {name: statistics.median(v) for name, v in times.items()}
        note = f"{t['conic-fit'] / t['circle-four-point']:.1f} x circle-four-point's time"
        if CONIC_BASELINE is not None:
            note += "; " + _conic_baseline(label)
        row(table, "conic-fit", "conic-fit step", label, f"{out:,}", f"{t['conic-fit']:.4f}",
            f"{out / t['conic-fit'] / 1e6:.2f}", note)  # fmt: skip


def _conic_baseline(case: str) -> str:
    """Ours against ``CONIC_BASELINE``'s step on ``case``, each in fresh processes in
    turns: CPU seconds (medians) and the ratios."""
    assert CONIC_BASELINE is not None
    base_env = {
        "PYTHONPATH": os.pathsep.join(filter(None, [CONIC_BASELINE, os.environ.get("PYTHONPATH")]))
    }
    sides = {
        "ours": {},
        "baseline": base_env,
        "baseline numpy": {**base_env, "CIRCLESUB_NO_COMPILED": "1"},
    }
    cpu: dict[str, list[float]] = {side: [] for side in sides}
    for _ in range(max(1, min(RUNS, 3))):  # in turns, so that load hits all alike
        for side, extra in sides.items():
            done = subprocess.run(
                [sys.executable, "-c", _CONIC_STEP, str(Path(__file__).parent), case, str(RUNS)],
                capture_output=True, text=True, check=True, env={**os.environ, **extra},
            )  # fmt: skip
            cpu[side].append(float(done.stdout.split()[1]))
    t = {side: statistics.median(v) for side, v in cpu.items()}
    ours, base, numpy_path = t["ours"], t["baseline"], t["baseline numpy"]
    return (f"CPU {ours:.3f} s; baseline {base:.3f} s (ours {ours / base:.2f} x its time), "
            f"its numpy path {numpy_path:.3f} s ({ours / numpy_path:.2f} x)")  # fmt: skip


def main() -> None:
    rng = np.random.default_rng(12)
    table: list[list[str]] = []
    print(f"# circlesub benchmark: {platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}; "
          f"medians of {RUNS} runs after a warm-up", flush=True)  # fmt: skip
    only = os.environ.get("BENCH_ONLY")
    if only not in (None, "readers", "conic"):
        raise SystemExit(f"BENCH_ONLY={only}: only 'readers' and 'conic' are known")
    if only == "conic":
        conic_fit(table)
    elif only is None:
        ours = kernels(table, rng)
        alternatives(table, rng, ours)
        with tempfile.TemporaryDirectory() as tmp:
            whole_command(table, rng, Path(tmp))
        svg_writers(table)
    if only in (None, "readers"):
        with tempfile.TemporaryDirectory() as tmp:
            readers(table, rng, Path(tmp))
    if only is None:
        startup(table)
        import_costs(table)
        conic_fit(table)
    head = ["what", "task", "input", "output points", "seconds", "M points/s", "note"]
    # kernel rows: "seconds" and "M points/s" through refine(); the note, the step alone
    widths = [max(len(r[i]) if i < len(r) else 0 for r in [head, *table]) for i in range(7)]
    for r in [head, *table]:
        print("| " + " | ".join((r[i] if i < len(r) else "").ljust(widths[i])
                                for i in range(7)) + " |")  # fmt: skip


if __name__ == "__main__":
    main()
