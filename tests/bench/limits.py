"""Hostile big inputs (issue 25, point 6): how long and how much memory before a refusal.

Each case is a generated input and one command, run under a 4 GB address-space cap
(``RLIMIT_AS``) and a 30 s wall limit, as the issue measured them. Reported per case:
wall and CPU seconds (user + sys, ``os.wait4``), peak RSS, the exit code and the first
line of stderr. With ``BENCH_BASELINE=/path/to/old/circlesub`` the same case runs with
that build in the same turn (old, then new), and the ratios are printed.

``readers`` runs each reader alone (no refinement) in a subprocess on 1M and 9M points
of repeated points, a triangle traced over and over (JSON, GeoJSON, SVG polyline and
SVG path), with freed memory reused as the program has it, and prints peak bytes per
input point (peak RSS less that of the same process reading a 10-point file) and input
points per CPU second, so that a reader growing faster than its input shows.

    python tests/bench/limits.py [CASE ...]     # all cases when none is named
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

CAP = 4 << 30
TIMEOUT = float(os.environ.get("BENCH_TIMEOUT", "30"))
NEW = str(Path(sys.executable).parent / "circlesub")
OLD = os.environ.get("BENCH_BASELINE")


def _cap() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (CAP, CAP))


def run(argv: list[str], cwd: Path, timeout: float = TIMEOUT) -> dict[str, object]:
    """One command under the caps (the address space, ``timeout`` seconds of wall time):
    wall, cpu, peak RSS (MB), exit code, stderr's first line."""
    err = cwd / "stderr.txt"
    t0 = time.perf_counter()
    with open(err, "wb") as f:
        proc = subprocess.Popen(
            argv, cwd=cwd, stdout=subprocess.DEVNULL, stderr=f, preexec_fn=_cap
        )
        deadline = t0 + timeout
        status = None
        while status is None:
            pid, st, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                status = st
                break
            if time.perf_counter() > deadline:
                proc.kill()
                pid, st, usage = os.wait4(proc.pid, 0)
                status = None
                break
            time.sleep(0.02)
    wall = time.perf_counter() - t0
    lines = err.read_text(errors="replace").splitlines()
    return {
        "wall": wall,
        "cpu": usage.ru_utime + usage.ru_stime,
        "rss_mb": usage.ru_maxrss / 1024,
        "rc": "timeout" if status is None else os.waitstatus_to_exitcode(status),
        "stderr": next((s for s in lines if "warning" not in s), lines[0] if lines else "")[:150],
    }


# ----------------------------------------------------------------------------- inputs


def symbols_and_uses(path: Path, n: int = 50_000) -> None:
    with open(path, "w") as f:
        f.write(
            '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink">\n<defs>\n'
        )
        for i in range(n):
            f.write(f'<symbol id="s{i}"><path d="M0 0 L{i % 7 + 1} 0 L1 1 L0 2 Z"/></symbol>\n')
        f.write("</defs>\n")
        for i in range(n):
            f.write(f'<use xlink:href="#s{i}" x="{i % 100}" y="{i // 100}"/>\n')
        f.write("</svg>\n")


def image_uri(path: Path, size: int = 250_000_000) -> None:
    with open(path, "wb") as f:
        f.write(b'<svg xmlns="http://www.w3.org/2000/svg">\n')
        f.write(
            b'<path d="M0 0 L10 0 L10 10 L0 10 Z" stroke="black"/>\n'
            b'<image href="data:image/png;base64,'
        )
        chunk = b"QUFB" * (1 << 18)
        for _ in range(size // len(chunk)):
            f.write(chunk)
        f.write(b'" width="10" height="10"/>\n</svg>\n')


def long_path(path: Path, n: int = 10_000_001) -> None:
    with open(path, "w") as f:
        f.write('<svg xmlns="http://www.w3.org/2000/svg"><path d="M0 0')
        step = 100_000
        for a in range(0, n, step):
            f.write(
                "".join(f" L{i % 1000} {i // 1000 % 1000}" for i in range(a, min(n, a + step)))
            )
        f.write('"/></svg>\n')


def csv_points(path: Path, n: int = 1_000_000) -> None:
    import numpy as np

    t = np.arange(n) / n * 6.283185307179586
    with open(path, "w") as f:
        f.write("x,y\n")
        np.savetxt(
            f, np.column_stack([np.cos(t) * 100, np.sin(t) * 100]), fmt="%.6f", delimiter=","
        )


def traced(path: Path) -> None:
    """A triangle traced 100,000 times (300,000 points of JSON)."""
    repeated(path, 300_000, "json")


def repeated(path: Path, n: int, kind: str) -> None:
    """``n`` points, the same few repeated, as one polyline of ``kind``."""
    one = ["1.5,2.5", "3.25,4", "5,6.75"]
    if kind == "json":
        body = ",".join(f"[{one[i % 3]}]" for i in range(3))
        with open(path, "w") as f:
            f.write('{"polylines": [{"id": "a", "points": [')
            for a in range(0, n, 3):
                f.write(("," if a else "") + body)
            f.write("]}]}")
    elif kind == "geojson":
        body = ",".join(f"[{one[i % 3]}]" for i in range(3))
        with open(path, "w") as f:
            f.write('{"type": "FeatureCollection", "features": [{"type": "Feature", ')
            f.write('"properties": {}, "geometry": {"type": "LineString", "coordinates": [')
            for a in range(0, n, 3):
                f.write(("," if a else "") + body)
            f.write("]}}]}")
    else:
        body = " ".join(p.replace(",", " ") for p in one)
        tag = ('<polyline points="', '"/>') if kind == "polyline" else ('<path d="M', '"/>')
        with open(path, "w") as f:
            f.write('<svg xmlns="http://www.w3.org/2000/svg">' + tag[0])
            for a in range(0, n, 3):
                f.write(
                    (" " if a else "") + (body if kind == "polyline" or a == 0 else "L" + body)
                )
            f.write(tag[1] + "</svg>")


# ----------------------------------------------------------------------------- cases

Case = tuple[str, Callable[[Path], None], str, list[str]]
CASES: list[Case] = [
    ("use-svg", symbols_and_uses, "uses.svg", ["refine", "uses.svg", "-o", "out.svg"]),
    ("use-csv", symbols_and_uses, "uses.svg", ["refine", "uses.svg", "-o", "out.csv"]),
    ("image-refine", image_uri, "image.svg", ["refine", "image.svg", "-o", "out.svg"]),
    (
        "image-smooth",
        image_uri,
        "image.svg",
        ["smooth", "image.svg", "--tolerance", "1", "-o", "out.svg"],
    ),
    ("L10M-svg", long_path, "long.svg", ["refine", "long.svg", "-o", "out.svg"]),
    ("L10M-csv", long_path, "long.svg", ["refine", "long.svg", "-o", "out.csv"]),
    (
        "csv1M-depth4",
        csv_points,
        "points.csv",
        ["refine", "points.csv", "--closed", "-o", "out.csv"],
    ),
    (
        "csv1M-depth4-svg",
        csv_points,
        "points.csv",
        ["refine", "points.csv", "--closed", "-o", "out.svg"],
    ),
    (
        "traced-depth0",
        traced,
        "traced.json",
        ["refine", "traced.json", "--depth", "0", "-o", "out.csv"],
    ),
]


def cases(names: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path(tmp)
        made: set[str] = set()
        for name, make, file, argv in CASES:
            if names and name not in names:
                continue
            if file not in made:
                make(cwd / file)
                made.add(file)
            builds = ([("old", OLD)] if OLD else []) + [("new", NEW)]
            results = {}
            for label, exe in builds:
                (cwd / "out.svg").unlink(missing_ok=True)
                (cwd / "out.csv").unlink(missing_ok=True)
                r = run([exe, *argv], cwd)
                r["written"] = (cwd / argv[-1]).exists()
                results[label] = r
                print(
                    f"{name:14} {label}: {r['wall']:6.2f} s wall {r['cpu']:6.2f} s cpu "
                    f"{r['rss_mb']:7.0f} MB rc={r['rc']} written={r['written']} | {r['stderr']}",
                    flush=True,
                )
            if OLD:
                o, n = results["old"], results["new"]
                print(
                    f"{name:14} old/new: wall x{o['wall'] / n['wall']:.1f}, "
                    f"peak x{o['rss_mb'] / n['rss_mb']:.1f}",
                    flush=True,
                )


# ----------------------------------------------------------------------------- readers

_READ = """
import sys, resource, time
from circlesub.io.readers import Limits, read_document
from circlesub.jobs import memory
memory.reuse_freed_memory()  # as the program does (circlesub.main)
data = open(sys.argv[1], 'rb').read()
t = time.process_time()
limits = Limits(max_bytes=1 << 31, max_points=1 << 30)
doc = read_document(sys.argv[1], data, None, limits=limits).document
cpu = time.process_time() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(sum(len(p.points) for p in doc.polylines), cpu, peak)
"""


def read_once(python: str, path: Path) -> tuple[int, float, int]:
    out = subprocess.run(
        [python, "-c", _READ, str(path)], capture_output=True, text=True, check=True
    ).stdout.split()
    return int(out[0]), float(out[1]), int(out[2]) * 1024


def readers(sizes: tuple[int, ...] = (1_000_000, 9_000_000)) -> None:
    pythons = ([("old", str(Path(OLD).parent / "python"))] if OLD else []) + [
        ("new", sys.executable)
    ]
    ext = {"json": "json", "geojson": "geojson", "polyline": "svg", "path": "svg"}
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path(tmp)
        for kind in ("json", "geojson", "polyline", "path"):
            small = cwd / f"small.{ext[kind]}"
            repeated(small, 9, kind)
            for n in sizes:
                big = cwd / f"big.{ext[kind]}"
                repeated(big, n, kind)
                for label, python in pythons:
                    _, _, base = read_once(python, small)
                    points, cpu, peak = read_once(python, big)
                    print(
                        f"reader {kind:8} {points:>10,} points {label}: "
                        f"{(peak - base) / points:6.0f} B/point, "
                        f"{cpu:6.2f} cpu-s, {points / cpu / 1e6:5.2f} M points/s",
                        flush=True,
                    )
                big.unlink()


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args or "readers" in args:
        readers()
    rest = [a for a in args if a != "readers"]
    if rest or not args:
        cases(rest)
