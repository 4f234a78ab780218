"""Whole-command benchmarks (``make bench``): start-up and many files in one call.

Every figure is a median of interleaved runs, quoted as a ratio against a reference
measured in the same run, because absolute times on shared machines drift:

1. start-up: ``circlesub refine tiny.csv -o tiny.svg`` against ``python -c "import
   numpy"`` (also with OpenBLAS's default of a thread per core, which circlesub
   otherwise sets to one), and ``circlesub --version`` / ``--help`` against ``python
   -c "import click"``; once with the bytecode cache, once without (a fresh, empty
   ``PYTHONPYCACHEPREFIX`` and ``PYTHONDONTWRITEBYTECODE`` for every run, baseline
   included). Measured on circlesub as ``pip install`` gives it to a user: a regular
   (not editable) install of the working tree in a venv of its own (``.venv/wheel``,
   built here when the sources or the pinned versions change, :func:`installed`),
   each command against that venv's ``python``; and, in the same turns, on this
   editable development install against this venv's ``python``;
2. many files: 1,000 small SVGs refined in one call, per file, against one process
   per file (on 50 of them); with ``BENCH_BASELINE=/path/to/old/circlesub``, also
   against that build on the same 1,000 files (how issue figures are reproduced);
3. two processes on half the files each, and one call with ``--jobs 2``, against one
   call on all (what two cores give; ``--jobs 2``'s outputs compared with the call's);
4. the 1M-point job of bench.py (a 62,500-point closed blob refined ``--depth 4`` to 1M
   points, and 10,000 open polylines of 16, each ``-o out.svg --curvature curv.csv``):
   wall and CPU (user + sys, ``os.wait4``) seconds and peak memory per output point;
   with ``BENCH_BASELINE``, that build on the same files, interleaved, its outputs
   compared byte for byte with ours.

``python tests/bench/commands.py whole`` runs section 4 only (``startup``, ``many``
the others).
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RUNS = int(os.environ.get("BENCH_RUNS", "7"))
BIN = Path(sys.executable).parent
CIRCLESUB = str(BIN / "circlesub")
PYTHON = sys.executable


def interleaved(
    commands: dict[str, list[list[str]]],
    env: dict[str, str] | None = None,
    runs: int = RUNS,
    fresh_cache: bool = False,
    cpu: dict[str, float] | None = None,
) -> dict[str, float]:
    """Median wall seconds of each entry (a list of commands run concurrently); with
    ``cpu``, also the median CPU seconds (user + sys, ``os.wait4``, summed over the
    entry's commands) put there, which another job on the machine sways less."""
    times: dict[str, list[float]] = {name: [] for name in commands}
    cpus: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(runs + 1):  # the first round warms the page cache and is dropped
        for name, group in commands.items():
            run_env = dict(os.environ if env is None else env)
            # With the cache: let the dropped first round write it (a PYTHONDONTWRITEBYTECODE
            # set in the caller's environment would measure every run without one).
            run_env.pop("PYTHONDONTWRITEBYTECODE", None)
            run_env.pop("PYTHONPYCACHEPREFIX", None)
            with tempfile.TemporaryDirectory(prefix="bench-pycache-") as cache:
                if fresh_cache:
                    run_env["PYTHONPYCACHEPREFIX"] = cache
                    run_env["PYTHONDONTWRITEBYTECODE"] = "1"
                start = time.perf_counter()
                procs = [
                    subprocess.Popen(c, env=run_env, stdout=subprocess.DEVNULL) for c in group
                ]
                waited = [os.wait4(p.pid, 0) for p in procs]
                times[name].append(time.perf_counter() - start)
            if any(status for _, status, _ in waited):
                raise SystemExit(f"benchmark command failed: {group}")
            cpus[name].append(sum(u.ru_utime + u.ru_stime for _, _, u in waited))
    if cpu is not None:
        cpu |= {name: statistics.median(t[1:]) for name, t in cpus.items()}
    return {name: statistics.median(t[1:]) for name, t in times.items()}


ROOT = Path(__file__).resolve().parents[2]
#: The regular install that the start-up figures are taken on (see :func:`installed`).
WHEEL_VENV = ROOT / ".venv" / "wheel"
#: What the regular install is built from: a change to any of these rebuilds it.
SOURCES = ("pyproject.toml", "README.md", "cli", "schemes")
RUNTIME = ("click", "numpy", "shapely", "pyyaml")


def installed() -> Path:
    """The ``bin`` folder of a venv with circlesub installed as users get it.

    ``pip install .`` of a copy of the working tree (a wheel, not the editable install
    of ``make install``, whose import hook, setuptools' ``__editable___*_finder``, loads
    pathlib, urllib.parse and ipaddress at every start), with the run-time
    dependencies pinned to this venv's versions. Rebuilt only when a file of
    :data:`SOURCES`, a pinned version or the Python changes (a stamp in the venv).
    """
    from importlib.metadata import version

    pins = [f"{name}=={version(name)}" for name in RUNTIME]
    digest = hashlib.sha256(f"{sys.version}\n{pins}\n".encode())
    for name in SOURCES:
        root = ROOT / name
        for path in sorted(root.rglob("*") if root.is_dir() else [root]):
            if path.is_file() and "__pycache__" not in path.parts:
                digest.update(f"{path.relative_to(ROOT)}\n".encode() + path.read_bytes())
    stamp = WHEEL_VENV / ".stamp"
    bin_dir = WHEEL_VENV / "bin"
    if stamp.exists() and stamp.read_text() == digest.hexdigest():
        return bin_dir
    print(f"start-up: installing the working tree (not editable) into {WHEEL_VENV}", flush=True)
    shutil.rmtree(WHEEL_VENV, ignore_errors=True)
    base = getattr(sys, "_base_executable", sys.executable)
    subprocess.run([base, "-m", "venv", str(WHEEL_VENV)], check=True)
    with tempfile.TemporaryDirectory() as tmp:
        # A copy: building in the tree would leave build/ there, and a stale build/lib
        # would put deleted modules into the wheel.
        src = Path(tmp) / "src"
        for name in SOURCES:
            if (ROOT / name).is_dir():
                shutil.copytree(
                    ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__")
                )
            else:
                src.mkdir(exist_ok=True)
                shutil.copy2(ROOT / name, src / name)
        pip = [str(bin_dir / "python"), "-m", "pip", "install", "--quiet"]
        subprocess.run([*pip, "--disable-pip-version-check", str(src), *pins], check=True)
    stamp.write_text(digest.hexdigest())
    return bin_dir


def startup(tmp: Path) -> list[str]:
    tiny = tmp / "tiny.csv"
    tiny.write_text("x,y\n0,0\n1,0.5\n2,0.2\n3,1\n")
    # OpenBLAS's own default (a thread per core), which circlesub sets to one thread: what
    # the job costs without that, from its imports alone.
    blas_default = ["env", f"OPENBLAS_NUM_THREADS={os.cpu_count() or 1}"]
    builds = {"pip install (wheel)": installed(), "editable (make install)": BIN}
    commands: dict[str, list[list[str]]] = {}
    for build, bin_dir in builds.items():
        python, circlesub = str(bin_dir / "python"), str(bin_dir / "circlesub")
        job = [circlesub, "refine", str(tiny), "-o", str(tmp / "t.svg")]
        commands |= {
            f"{build}: import numpy": [[python, "-c", "import numpy"]],
            f"{build}: tiny": [job],
            f"{build}: tiny, BLAS per core": [blas_default + job],
            f"{build}: import click": [[python, "-c", "import click"]],
            f"{build}: --version": [[circlesub, "--version"]],
            f"{build}: --help": [[circlesub, "--help"]],
        }
    lines = []
    for label, fresh in (("bytecode cache present", False), ("no bytecode cache", True)):
        cpu: dict[str, float] = {}
        m = interleaved(commands, fresh_cache=fresh, cpu=cpu)
        for build in builds:
            t = {k.split(": ", 1)[1]: v for k, v in m.items() if k.startswith(f"{build}: ")}
            c = {k.split(": ", 1)[1]: v for k, v in cpu.items() if k.startswith(f"{build}: ")}

            def ratio(name: str, to: str, t: dict[str, float] = t, c: dict[str, float] = c) -> str:
                return f"{t[name] / t[to]:.2f}x (CPU {c[name] / c[to]:.2f}x)"

            lines.append(
                f"start-up, {label}, {build}: refine tiny {t['tiny']:.3f} s = "
                f"{ratio('tiny', 'import numpy')} import numpy ({t['import numpy']:.3f} s); "
                f"with a BLAS thread per core {ratio('tiny, BLAS per core', 'import numpy')}; "
                f"--version {ratio('--version', 'import click')}, "
                f"--help {ratio('--help', 'import click')} import click "
                f"({t['import click']:.3f} s)"
            )
    return lines


def small_svgs(folder: Path, count: int) -> list[str]:
    folder.mkdir()
    paths = []
    for i in range(count):
        n = 5 + i % 8
        ring = " ".join(
            f"{50 + 20 * math.cos(2 * math.pi * k / n):.3f},"
            f"{50 + (20 + i % 3) * math.sin(2 * math.pi * k / n):.3f}"
            for k in range(n)
        )
        path = folder / f"s{i:04d}.svg"
        path.write_text(
            '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">'
            f'<polygon id="p" points="{ring}"/>'
            '<polyline id="q" points="10,10 20,15 30,12 40,20"/></svg>'
        )
        paths.append(str(path))
    return paths


def many_files(tmp: Path) -> list[str]:
    files = small_svgs(tmp / "in", 1000)
    outs = {name: tmp / name for name in ("one", "each", "half-a", "half-b", "jobs", "baseline")}
    for folder in outs.values():
        folder.mkdir()
    one = [CIRCLESUB, "refine", *files, "-o", f"{outs['one']}/"]
    commands = {"one call": [one]}
    baseline = os.environ.get("BENCH_BASELINE")
    if baseline:
        commands["baseline"] = [[baseline, "refine", *files, "-o", f"{outs['baseline']}/"]]
    m = interleaved(commands, runs=max(RUNS // 2, 3))
    each = interleaved(
        {
            "one process per file": [
                [CIRCLESUB, "refine", files[0], "-o", str(outs["each"] / "x.svg")]
            ]
        },
        runs=3,
    )  # one file's process, as a per-file cost
    halves = interleaved(
        {
            "one call": [one],
            "two processes": [
                [CIRCLESUB, "refine", *files[:500], "-o", f"{outs['half-a']}/"],
                [CIRCLESUB, "refine", *files[500:], "-o", f"{outs['half-b']}/"],
            ],
            "--jobs 2": [[CIRCLESUB, "refine", *files, "-o", f"{outs['jobs']}/", "--jobs", "2"]],
        },
        runs=max(RUNS // 2, 3),
    )
    per_file = m["one call"] / len(files)
    lines = [
        f"1,000 small SVGs in one call: {m['one call']:.2f} s, {per_file * 1e3:.1f} ms a file; "
        f"one process per file {each['one process per file'] * 1e3:.0f} ms "
        f"({each['one process per file'] / per_file:.0f}x)",
        f"two processes on 500 files each vs one call: "
        f"{halves['one call'] / halves['two processes']:.2f}x; one call with --jobs 2: "
        f"{halves['one call'] / halves['--jobs 2']:.2f}x, its outputs {same_files(outs)}",
    ]
    if baseline:
        lines.append(
            f"against BENCH_BASELINE on the same files: {m['baseline'] / m['one call']:.2f}x "
            f"faster ({m['baseline']:.2f} s vs {m['one call']:.2f} s)"
        )
    return lines


def same_files(outs: dict[str, Path]) -> str:
    """Whether ``--jobs 2`` wrote the files of the one call, byte for byte."""
    ones = {p.name: p.read_bytes() for p in outs["one"].iterdir()}
    jobs = {p.name: p.read_bytes() for p in outs["jobs"].iterdir()}
    return "identical" if ones == jobs else "DIFFER"


def run_measured(args: list[str]) -> tuple[float, float, float, int]:
    """Wall, user and sys seconds and peak RSS bytes of one command (``os.wait4``)."""
    start = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if status:
        raise SystemExit(f"benchmark command failed: {' '.join(args)}")
    return wall, usage.ru_utime, usage.ru_stime, usage.ru_maxrss * 1024


def whole_inputs(tmp: Path) -> list[tuple[str, list[str], int]]:
    """bench.py's whole-command inputs (same generator, same seed): label, args, points."""
    sys.path.insert(0, str(Path(__file__).parent))
    import numpy as np
    from bench import blob, strokes

    rng = np.random.default_rng(12)
    big = tmp / "big.csv"
    np.savetxt(big, blob(62_500, rng), delimiter=",", header="x,y", comments="", fmt="%.9f")
    cfg = tmp / "closed.yaml"
    cfg.write_text("closed: true\n")
    many = tmp / "many.csv"
    rows = np.column_stack(
        (np.repeat(np.arange(10_000), 16), np.concatenate(strokes(10_000, 16, rng)))
    )
    np.savetxt(many, rows, delimiter=",", header="polyline,x,y", comments="",
               fmt=["%d", "%.9f", "%.9f"])  # fmt: skip
    return [
        ("1 x 62,500 closed, depth 4", [str(big), "-c", str(cfg)], 1_000_000),
        ("10,000 x 16 open, depth 4", [str(many)], 10_000 * (15 * 16 + 1)),
    ]


def compared(a: Path, b: Path) -> str:
    """'identical', or how many lines differ and the first of them."""
    x, y = a.read_bytes(), b.read_bytes()
    if x == y:
        return "identical"
    xs, ys = x.split(b"\n"), y.split(b"\n")
    differ = [k for k, (u, v) in enumerate(zip(xs, ys, strict=False)) if u != v]
    return f"DIFFER in {len(differ) + abs(len(xs) - len(ys)):,} of {len(xs):,} lines" + (
        f" (first: line {differ[0] + 1})" if differ else ""
    )


def whole_job(tmp: Path) -> list[str]:
    """Section 4: medians of interleaved runs (who goes first alternates each round)."""
    builds = {"ours": CIRCLESUB}
    baseline = os.environ.get("BENCH_BASELINE")
    if baseline:
        builds["baseline"] = baseline
    lines = []
    for j, (label, source, points) in enumerate(whole_inputs(tmp)):
        out = {name: (tmp / f"{name}-{j}.svg", tmp / f"{name}-{j}.csv") for name in builds}
        samples: dict[str, list[tuple[float, float, float, int]]] = {n: [] for n in builds}
        order = list(builds)
        for k in range(RUNS + 1):  # the first round warms the page cache and is dropped
            for name in order if k % 2 else order[::-1]:
                svg, csv = out[name]
                args = [builds[name], "refine", *source, "--depth", "4"]
                samples[name].append(
                    run_measured([*args, "-o", str(svg), "--curvature", str(csv)])
                )
        med = {
            name: [statistics.median(s[i] for s in v[1:]) for i in range(3)]
            + [max(s[3] for s in v[1:])]
            for name, v in samples.items()
        }
        wall, user, system, peak = med["ours"]
        lines.append(
            f"whole job {label} ({points:,} points out): wall {wall:.2f} s, "
            f"CPU {user + system:.2f} s (user {user:.2f}, sys {system:.2f}), "
            f"peak {peak / points:.0f} B/point"
        )
        if baseline:
            bw, bu, bs, bp = med["baseline"]
            lines.append(
                f"  BENCH_BASELINE: wall {bw:.2f} s, CPU {bu + bs:.2f} s (user {bu:.2f}, sys "
                f"{bs:.2f}), peak {bp / points:.0f} B/point; ours is {bw / wall:.2f}x faster "
                f"(wall), {(bu + bs) / (user + system):.2f}x (CPU), {bu / user:.2f}x (user)"
            )
            for k, kind in enumerate(("SVG", "curvature CSV")):
                same = compared(out["baseline"][k], out["ours"][k])
                lines.append(f"  {kind} against the baseline's: {same}")
    return lines


SECTIONS = {"startup": startup, "many": many_files, "whole": whole_job}


def main() -> None:
    names = sys.argv[1:] or list(SECTIONS)
    if unknown := set(names) - set(SECTIONS):
        raise SystemExit(f"unknown sections {sorted(unknown)}; choose from {list(SECTIONS)}")
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            for line in SECTIONS[name](Path(tmp)):
                print(line, flush=True)


if __name__ == "__main__":
    main()
