"""The hostile corpus of issue 25 (round three), rerun: ``make hostile``.

::

    python tests/tools/hostile.py DIR [NAME ...]   # every case (or those named), DIR/summary.md

Each case is made in a folder of its own under ``DIR`` and run as the user would run
it: a shell command, with a 4 GiB address-space cap (``ulimit -v``) and
:data:`SECONDS` at most (then the process group is killed: a *hang*). Every run is
judged on the same rules:

- *internal error*: exit 70, a traceback, or a Python warning on stderr;
- *data loss*: a run that failed left a file of the folder changed, or a new file;
  a run that succeeded changed a file it was not asked to write (a *clobber*);
- *leftover*: a ``.circlesub-*.tmp`` temporary left after a run that was not killed;
- *refusal*: a non-zero exit with one line on stderr naming a place (``file:``, ``--option``
  or ``<stdout>``), nothing written. A case says whether it expects a refusal or
  success; some add checks of their own (a worker outliving its program, a pair of
  outputs from two different runs).

The summary lists each case with its exit code, CPU seconds, peak memory and verdict;
the run exits 1 if any case breaks a rule. The cases are those of the issue (links,
broken pipes, concurrent runs, ``--jobs`` faults, smooth's extremes, limits before work,
messages); the unit tests hold the same cases at sizes a test run can afford.
"""

from __future__ import annotations

import math
import os
import re
import resource
import signal
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

#: Most wall seconds a case may take before it counts as a hang.
SECONDS = 30
#: The address-space cap of every run, in KiB (ulimit -v): 4 GiB.
ADDRESS_KIB = 4 << 20
CIRCLESUB = f"{sys.executable} -m circlesub"
#: A refusal's line: ``circlesub: error: PLACE: message`` (a file and place, an option, stdout).
PLACED = re.compile(r"circlesub: error: \S+: ")


@dataclass
class Case:
    """A hostile case: ``setup`` makes its files, ``command`` runs in its folder."""

    name: str
    command: str
    setup: Callable[[Path], None] = lambda folder: None
    expect: str = "refused"  # "refused", "ok" or "either"
    writes: tuple[str, ...] = ()  # files a successful run may write or replace
    check: Callable[[Path, subprocess.CompletedProcess[str]], str | None] | None = None
    killed: bool = False  # the case kills circlesub itself: temporaries may stay
    seconds: float = SECONDS  # a case of many runs may take longer


@dataclass
class Verdict:
    case: Case
    code: int | None
    seconds: float
    problems: list[str] = field(default_factory=list)
    stderr: str = ""


def circle_csv(n: int, radius: float = 50.0) -> str:
    return "x,y\n" + "".join(
        f"{radius * math.cos(2 * math.pi * k / n):.6f},{radius * math.sin(2 * math.pi * k / n):.6f}\n"
        for k in range(n)
    )


def write(folder: Path, name: str, text: str | bytes) -> None:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)


def files(**texts: str | bytes) -> Callable[[Path], None]:
    """A set-up writing ``texts`` (``name=text``; ``__`` in a name is ``/``)."""

    def setup(target: Path) -> None:
        for name, text in texts.items():
            write(target, name.replace("__", "/").replace("_dot_", "."), text)

    return setup


# -- the cases ---------------------------------------------------------------------


def _link_in_folder(folder: Path) -> None:
    write(folder, "a.csv", circle_csv(40))
    write(folder, "victim/v.svg", "victim\n")
    (folder / "d").mkdir()
    (folder / "d/a.svg").symlink_to("../victim/v.svg")


def _sticky_link(folder: Path) -> None:
    write(folder, "a.csv", circle_csv(40))
    write(folder, "root-owned.svg", "root's\n")
    sticky = folder / "st"
    sticky.mkdir()
    sticky.chmod(0o1777)
    (sticky / "out.svg").symlink_to(folder / "root-owned.svg")
    os.lchown(sticky / "out.svg", 65534, 65534)  # planted by another user (nobody)


def _jobs_inputs(folder: Path) -> None:
    for k in range(8):
        write(folder, f"in{k}.csv", circle_csv(120_000, 50 + k))
    (folder / "out").mkdir()


def _no_worker_left(folder: Path, run: subprocess.CompletedProcess[str]) -> str | None:
    left = subprocess.run(["pgrep", "-f", f"circlesub refine {folder}"], capture_output=True)
    return "a --jobs worker outlived its program" if left.stdout.strip() else None


def _pairs_from_one_run(folder: Path, run: subprocess.CompletedProcess[str]) -> str | None:
    return run.stdout.strip() or None  # the loop below prints a line per mixed round


CONCURRENT = """
for k in 0 1 2 3 4 5 6 7 8 9; do {c} refine in$k.csv -o ref$k.svg --curvature ref$k.csv; done
for round in $(seq 15); do
  for k in 0 1 2 3 4 5 6 7 8 9; do {c} refine in$k.csv -o out.svg --curvature curv.csv & done
  wait
  svg=""; csv=""
  for k in 0 1 2 3 4 5 6 7 8 9; do
    cmp -s out.svg ref$k.svg && svg=$k; cmp -s curv.csv ref$k.csv && csv=$k
  done
  [ "$svg" = "$csv" ] || echo "round $round: out.svg from run $svg, curv.csv from run $csv"
done
"""


def _concurrent(folder: Path) -> None:
    for k in range(10):
        write(folder, f"in{k}.csv", circle_csv(2000, 40 + k))


def _symbols(count: int) -> bytes:
    parts = [
        b'<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink">'
    ]
    for k in range(count):
        parts.append(b'<symbol id="s%d"><polyline points="0,0 1,2 2,1 3,3"/></symbol>' % k)
        parts.append(b'<use xlink:href="#s%d" x="%d"/>' % (k, k))
    return b"".join([*parts, b"</svg>"])


def _image_uri(megabytes: int) -> bytes:
    data = b"A" * (megabytes << 20)
    return (
        b'<svg xmlns="http://www.w3.org/2000/svg"><image href="data:image/png;base64,'
        + data
        + b'"/><polyline points="0,0 1,2 2,1 3,3" fill="none" stroke="black"/></svg>'
    )


def _long_path(commands: int) -> bytes:
    return (
        b'<svg xmlns="http://www.w3.org/2000/svg"><path d="M0,0'
        + b" L1,2 L2,1" * (commands // 2)
        + b'"/></svg>'
    )


def _repeated(points: int, kind: str) -> bytes:
    if kind == "json":
        return b'{"polylines": [{"points": [' + b"[1, 2], " * (points - 1) + b"[1, 2]]}]}"
    if kind == "geojson":
        body = b"[1, 2], " * (points - 1) + b"[1, 2]"
        return (
            b'{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},'
            b' "geometry": {"type": "LineString", "coordinates": [' + body + b"]}}]}"
        )
    return (
        b'<svg xmlns="http://www.w3.org/2000/svg"><polyline points="'
        + b"1,2 " * points
        + b'"/></svg>'
    )


def _at_most_200_bytes_a_point(folder: Path, run: subprocess.CompletedProcess[str]) -> str | None:
    peak = int((folder.parent / "peak.txt").read_text().split()[-1]) << 10
    per_point = peak / 9_000_000
    return f"peak {peak >> 20} MiB, {per_point:.0f} B a point" if per_point > 200 else None


def _big_yaml_key(folder: Path) -> None:
    write(folder, "a.csv", circle_csv(40))
    write(folder, "c.yaml", "? " + "k" * 1_000_000 + "\n: 1\n")  # a key past 1,024 characters


def _one_short_line(folder: Path, run: subprocess.CompletedProcess[str]) -> str | None:
    return "an error line over 1,000 characters" if len(run.stderr) > 1000 else None


def _sigint_early(folder: Path, run: subprocess.CompletedProcess[str]) -> str | None:
    return run.stdout.strip() or None


SIGINTS = """
for k in $(seq 16); do
  {c} refine a.csv -o out.svg 2> err.txt & p=$!
  sleep 0.0$k; kill -INT $p; wait $p; code=$?
  grep -q Traceback err.txt && echo "SIGINT $k: a traceback"
  [ $code -eq 130 ] || [ $code -eq 0 ] || echo "SIGINT $k: exit $code"
done
rm -f err.txt out.svg
"""

EXTREMES = {
    "huge": [[0, 0], [1e300, 2e300], [2e300, 1e300], [3e300, 3e300]],
    "near-max": [[0, 0], [1e308, 5e307], [1.7e308, 1e308], [3e307, 1.7e308]],
    "mixed": [[1e-300, 0], [1e300, 1e-300], [2e300, 5e299], [1e-300, 1e300]],
    "subnormal": [[0, 0], [1.5e-323, 3e-323], [3e-323, 1.5e-323], [4.4e-323, 4.4e-323]],
}


def _extreme(name: str) -> Callable[[Path], None]:
    text = "x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in EXTREMES[name])
    return files(s_dot_csv=text)


def cases() -> list[Case]:
    c = CIRCLESUB
    small = files(a_dot_csv=circle_csv(200), curv_dot_csv="old\n", out_dot_svg="old\n")
    out = []
    out += [
        Case("link in an output folder", f"{c} refine a.csv -o d/", _link_in_folder),
        Case("link planted in a sticky folder", f"{c} refine a.csv -o st/out.svg", _sticky_link),
    ]
    for name, command in [
        ("broken stdout, curvature to a file", "refine a.csv -o - --curvature curv.csv"),
        ("broken stdout, SVG to a file", "refine a.csv -o out.svg --curvature -"),
        ("broken stdout, smooth", "smooth a.csv --tolerance 0.1 -o - --curvature curv.csv"),
        ("broken stdout, deep", "refine a.csv --depth 6 -o - --curvature curv.csv"),
    ]:
        out.append(
            Case(name, f"{c} {command} | head -c 10 > /dev/null; exit ${{PIPESTATUS[0]}}", small)
        )
    out.append(
        Case(
            "10 concurrent runs, one pair",
            CONCURRENT.format(c=c),
            _concurrent,
            "ok",
            writes=(
                "out.svg",
                "curv.csv",
                *[f"ref{k}.{e}" for k in range(10) for e in ("svg", "csv")],
            ),
            check=_pairs_from_one_run,
            seconds=300,
        )
    )
    jobs = f"{c} refine {{folder}}/in*.csv -o out/ -j 2"
    for signame in ("KILL", "TERM", "STOP"):
        out.append(
            Case(
                f"--jobs worker SIG{signame}",
                f"{jobs} & p=$!; sleep 1; kill -{signame} $(pgrep -P $p | head -1); wait $p",
                _jobs_inputs,
            )
        )
    out += [
        Case(
            "--jobs program SIGKILL",
            f"{jobs} & p=$!; sleep 1; kill -KILL $p; wait $p; sleep 1",
            _jobs_inputs,
            "either",
            check=_no_worker_left,
            killed=True,
        ),
        Case(
            "--jobs under nohup, workers sent SIGHUP",
            f"nohup {jobs} > /dev/null 2> err.txt & p=$!; sleep 1; kill -HUP $(pgrep -P $p); "
            "wait $p; c=$?; cat err.txt >&2; rm err.txt; exit $c",
            _jobs_inputs,
            "ok",
            writes=tuple(f"out/in{k}.svg" for k in range(8)),
        ),
        Case(
            "--jobs with stdout closed",
            f"{jobs} >&-",
            _jobs_inputs,
            "ok",
            writes=tuple(f"out/in{k}.svg" for k in range(8)),
        ),
    ]
    for name in EXTREMES:
        for tol in ("1e-320", "0.1", "1e300"):
            out.append(
                Case(
                    f"smooth {name} at T {tol}",
                    f"{c} smooth s.csv --tolerance {tol} -o s.svg",
                    _extreme(name),
                    "either",
                    writes=("s.svg",),
                )
            )
    out += [
        Case(
            "50,000 symbols and uses, SVG to SVG",
            f"{c} refine u.svg -o out.svg",
            files(u_dot_svg=_symbols(50_000)),
            "either",
            writes=("out.svg",),
        ),
        Case(
            "a 250 MB data: URI image, refine",
            f"{c} refine i.svg -o out.svg",
            files(i_dot_svg=_image_uri(250)),
            "either",
            writes=("out.svg",),
        ),
        Case(
            "a 250 MB data: URI image, smooth",
            f"{c} smooth i.svg --tolerance 0.1 -o out.svg",
            files(i_dot_svg=_image_uri(250)),
            "either",
            writes=("out.svg",),
        ),
        Case(
            "10M L commands",
            f"{c} refine p.svg -o out.svg",
            files(p_dot_svg=_long_path(10_000_000)),
        ),
        Case(
            # 16M points out: within max_points, and within 4 GiB (about 2.7 GB at its
            # peak; the memory estimate refuses it under a 3 GiB cap): work, not a hang
            "1M points at depth 4",
            f"{c} refine big.csv -o out.csv",
            files(big_dot_csv=circle_csv(1_000_000)),
            "either",
            writes=("out.csv",),
            seconds=180,
        ),
    ]
    timed = f"/usr/bin/time -f %M -o ../peak.txt {c}"
    for kind in ("json", "geojson", "svg"):
        ext = kind
        out.append(
            Case(
                f"9M repeated points, {kind}",
                f"{timed} refine r.{ext} --depth 0 -o out.csv",
                files(**{f"r_dot_{ext}": _repeated(9_000_000, kind)}),
                "either",
                writes=("out.csv",),
                check=_at_most_200_bytes_a_point,
            )
        )
    out += [
        Case(
            "a 1 MB YAML key",
            f"{c} refine a.csv --config c.yaml -o out.svg",
            _big_yaml_key,
            check=_one_short_line,
        ),
        Case(
            "a 120 kB option value (the most one argument may hold)",
            f"{c} refine a.csv --scheme {'x' * 120_000} -o out.svg",
            files(a_dot_csv=circle_csv(40)),
            check=_one_short_line,
        ),
        Case("-o ''", f"{c} refine a.csv -o ''", files(a_dot_csv=circle_csv(40))),
        Case(
            "SIGINT in the first 0.16 s",
            SIGINTS.format(c=c),
            files(a_dot_csv=circle_csv(40)),
            "ok",
            check=_sigint_early,
            killed=True,
        ),
    ]
    return out


# -- running and judging -----------------------------------------------------------


def snapshot(folder: Path) -> dict[str, bytes | str]:
    """Every file under ``folder`` (a link: where it points), by relative path."""
    out: dict[str, bytes | str] = {}
    for path in sorted(folder.rglob("*")):
        rel = str(path.relative_to(folder))
        if path.is_symlink():
            out[rel] = "-> " + os.readlink(path)
        elif path.is_file():
            out[rel] = path.read_bytes()
    return out


def judge(case: Case, folder: Path) -> Verdict:
    case.setup(folder)
    before = snapshot(folder)
    command = case.command.replace("{folder}", str(folder))
    start = resource.getrusage(resource.RUSAGE_CHILDREN)
    process = subprocess.Popen(
        ["bash", "-c", f"ulimit -v {ADDRESS_KIB}; {command}"],
        cwd=folder,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        stdout, stderr = process.communicate(timeout=case.seconds)
        code: int | None = process.returncode
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        stdout, stderr = process.communicate()
        code = None
    end = resource.getrusage(resource.RUSAGE_CHILDREN)
    verdict = Verdict(
        case, code, end.ru_utime + end.ru_stime - start.ru_utime - start.ru_stime, stderr=stderr
    )
    run = subprocess.CompletedProcess(command, code or 0, stdout, stderr)
    problems = verdict.problems
    if code is None:
        problems.append(f"hang: over {case.seconds:g} s")
    if code == 70 or "Traceback" in stderr or "Warning:" in stderr:
        problems.append("internal error")
    after = snapshot(folder)
    temporaries = [name for name in after if ".circlesub-" in name]
    if temporaries and not case.killed:
        problems.append(f"leftover: {temporaries[0]}")
    changed = sorted(
        name
        for name in set(before) | set(after)
        if before.get(name) != after.get(name) and ".circlesub-" not in name
    )
    if code not in (0, None):
        if case.expect == "ok":
            problems.append(f"expected success, got exit {code}")
        lines = stderr.strip().splitlines()
        if len(lines) != 1 and not case.killed:
            problems.append(f"{len(lines)} lines on stderr")
        elif lines and not case.killed and not PLACED.match(lines[0]):
            problems.append("a refusal that names no place")
        if changed:
            problems.append(f"data loss: {changed[0]} changed by a failed run")
    elif code == 0:
        if case.expect == "refused":
            problems.append("expected a refusal, got exit 0")
        clobbered = [name for name in changed if name not in case.writes]
        if clobbered:
            problems.append(f"clobber: {clobbered[0]}")
    problem = case.check(folder, run) if case.check is not None and code is not None else None
    if problem is not None:
        problems.append(problem)
    return verdict


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__)
        return 2
    root = Path(argv[0]).resolve()
    root.mkdir(parents=True, exist_ok=True)
    wanted = set(argv[1:])
    verdicts = []
    for k, case in enumerate(cases()):
        if wanted and case.name not in wanted:
            continue
        folder = root / f"case{k:02d}"
        subprocess.run(["rm", "-rf", str(folder)], check=True)
        folder.mkdir()
        verdict = judge(case, folder)
        verdicts.append(verdict)
        shown = "; ".join(verdict.problems) or "ok"
        first = verdict.stderr.strip().splitlines()[:1]
        print(
            f"{case.name}: exit {verdict.code}, {verdict.seconds:.1f} CPU-s, {shown}"
            + (f"\n    {first[0][:160]}" if first else ""),
            flush=True,
        )
        subprocess.run(["rm", "-rf", str(folder)], check=True)
    bad = [v for v in verdicts if v.problems]
    lines = [
        "# Hostile corpus, round three",
        "",
        f"{len(verdicts)} cases, {len(bad)} breaking a rule; cap {ADDRESS_KIB >> 20} GiB, {SECONDS} s each.",
        "",
        "| case | exit | CPU s | verdict | stderr (first line) |",
        "|---|---|---|---|---|",
    ]
    for v in verdicts:
        first = (v.stderr.strip().splitlines() or [""])[0][:120].replace("|", "\\|")
        lines.append(
            f"| {v.case.name} | {v.code} | {v.seconds:.1f} | {'; '.join(v.problems) or 'ok'} | {first} |"
        )
    (root / "summary.md").write_text("\n".join(lines) + "\n")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
