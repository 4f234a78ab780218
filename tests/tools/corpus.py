"""The real-world corpus check of issue 14: ``make corpus``.

::

    python tests/tools/corpus.py fetch DIR     # npm pack + apt-get download, unpacked in DIR
    python tests/tools/corpus.py run DIR       # refine every sampled file, DIR/summary.md
    python tests/tools/corpus.py render DIR    # refine rendered per mode, DIR/summary-render.md
    python tests/tools/corpus.py smooth DIR    # smooth a smaller sample, DIR/summary-smooth.md

``fetch`` uses only the ordinary package clients: ``npm pack`` for the icon sets on
npm and ``apt-get download`` + ``dpkg-deb -x`` for Debian's (no install, no root
needed for npm; ``apt-get update`` must have run once). ``run`` takes up to
``PER_SOURCE`` files per source (evenly spaced in path order, so the sample is the
same every time), refines each with the defaults (``circlesub refine FILE -o
OUT.svg``, in this process), and writes ``DIR/summary.md``: per source the files,
refused (exit 1, with the reason), internal errors, how many came out byte for byte
unchanged (nothing straight to refine) and how many refined; every refused file with
its message; and the rendering check: for a sample of the unchanged files and of the
refined ones, input and output drawn side by side by headless Chromium
(``tests/helpers/browser.py``), with the share of pixels that differ.

``render`` takes ``RENDER_PER_SOURCE`` files per source and refines each at the defaults
and at every ``--corner-angle`` of ``CORPUS_RENDER_MODES`` (default ``off``); input and
output drawn by Chromium, it writes ``DIR/summary-render.md``: per mode the share of
pixels that differ (median, p90, p99, files over 5 %), and the defaults' worst files.

``smooth`` takes ``SMOOTH_PER_SOURCE`` files per source the same way and runs the
real command on each (``circlesub smooth FILE --tolerance T -o OUT.svg``, a process per
file, ``SMOOTH_SECONDS`` at most), with ``T`` = ``SMOOTH_SHARE`` of the drawing's
diagonal (its root ``viewBox``, else ``width``/``height``, else 100). Its summary gives
the exit codes, the times (median, largest, how many over 10 s), and for every written
file Chromium's rendering of input and output side by side: the share of pixels that
differ and the ink (non-white pixels) of each. A smoothed drawing should look like its
input: files whose ink changed by more than half, or whose pixels differ by more than
``SMOOTH_DIFFER``, are listed to be looked at.

Every SVG written (``run``, ``render``, ``smooth``) is parsed by expat: one that is not
well-formed XML (what a browser shows as a broken image) counts as an internal error
(``smooth``: exit 70 in its table).

The rendering threshold for "the rendered output equals the rendered input" is
``RENDER_THRESHOLD``: at most 0.1 % of a cell's pixels may differ by more than 8/255 in
a channel. Identical bytes render identically in one Chromium (0 differing pixels are
expected); the margin only absorbs anti-aliasing noise between two ``<img>`` of the
same file, and 0.1 % of a 96 x 96 cell is 9 pixels, less than one stroke end.
"""

from __future__ import annotations

import html
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))  # tests.helpers

NPM = {
    "simple-icons": "simple-icons",
    "bootstrap-icons": "bootstrap-icons",
    "feather-icons": "feather-icons",
    "tabler-icons": "@tabler/icons",
    "mdi": "@mdi/svg",
    # issue 26's sources beyond the first ten: flags, and icon sets of straight edges
    "flag-icons": "flag-icons",
    "heroicons": "heroicons",
    "ionicons": "ionicons",
    "lucide": "lucide-static",
    "octicons": "@primer/octicons",
}
DEBIAN = (
    "openclipart-svg",
    "tango-icon-theme",
    "adwaita-icon-theme",
    "inkscape",
    "inkscape-tutorials",
    "mate-icon-theme",
)
PER_SOURCE = int(os.environ.get("CORPUS_PER_SOURCE", "700"))
# Variants: CORPUS_FLATTEN=1 adds --flatten-curves, CORPUS_CORNER_ANGLE=DEG --corner-angle;
# the summary is then summary-<variant>.md.
FLATTEN = os.environ.get("CORPUS_FLATTEN") == "1"
CORNER_ANGLE = os.environ.get("CORPUS_CORNER_ANGLE")
SECONDS_PER_FILE = 60
CELL = 96
RENDER_SAMPLE = 20  # per source, of the unchanged files and of the refined ones
RENDER_THRESHOLD = 0.001  # share of a cell's pixels that may differ by more than 8/255
RENDER_PER_SOURCE = int(os.environ.get("CORPUS_RENDER_PER_SOURCE", "40"))
#: The modes rendered beside the defaults: ``--corner-angle`` values.
RENDER_MODES = os.environ.get("CORPUS_RENDER_MODES", "off").split()
SMOOTH_PER_SOURCE = int(os.environ.get("CORPUS_SMOOTH_PER_SOURCE", "10"))
SMOOTH_SHARE = float(os.environ.get("CORPUS_SMOOTH_SHARE", "0.002"))
SMOOTH_SECONDS = 120
SMOOTH_DIFFER = 0.05


def fetch(where: Path) -> None:
    """Download and unpack every source into ``where`` (an ignored folder)."""
    npm, deb = where / "npm", where / "deb"
    npm.mkdir(parents=True, exist_ok=True)
    deb.mkdir(parents=True, exist_ok=True)
    for name, package in NPM.items():
        target = npm / name
        if target.exists():
            continue
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run(["npm", "pack", "--silent", package], cwd=tmp, check=True)
            (tarball,) = Path(tmp).glob("*.tgz")
            target.mkdir()
            subprocess.run(["tar", "-xzf", str(tarball), "-C", str(target)], check=True)
    for package in DEBIAN:
        target = deb / package
        if target.exists():
            continue
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run(["apt-get", "download", "-q", package], cwd=tmp, check=True)
            (archive,) = Path(tmp).glob("*.deb")
            target.mkdir()
            subprocess.run(["dpkg-deb", "-x", str(archive), str(target)], check=True)


def sources(where: Path, per_source: int = PER_SOURCE) -> dict[str, list[Path]]:
    """Per source, ``per_source`` of its SVG files, evenly spaced in path order."""
    found = {}
    for folder in sorted([*(where / "npm").iterdir(), *(where / "deb").iterdir()]):
        files = sorted(p for p in folder.rglob("*.svg") if p.is_file())
        step = max(1, -(-len(files) // per_source))
        found[folder.name] = files[::step][:per_source]
    return found


@dataclass
class Outcome:
    source: str
    path: Path
    status: str  # ok, refused, internal
    message: str = ""
    unchanged: bool = False
    seconds: float = 0.0


def xml_problem(path: Path) -> str | None:
    """Why the file at ``path`` is not well-formed XML (expat, as a browser's parser
    would refuse it), or None."""
    from xml.parsers import expat

    parser = expat.ParserCreate()
    try:
        parser.Parse(path.read_bytes(), True)
    except expat.ExpatError as e:
        return str(e)
    return None


def refine_one(
    source: str, path: Path, out: Path, corner_angle: str | None = CORNER_ANGLE
) -> Outcome:
    """``circlesub refine PATH -o OUT`` at the defaults (``--corner-angle`` given: with
    it), in this process."""
    from circlesub.config import load_config
    from circlesub.errors import CliError
    from circlesub.jobs.inputs import preserving, read
    from circlesub.jobs.job import Job
    from circlesub.jobs.refining import refine_documents
    from circlesub.jobs.rendering import render_output
    from circlesub.jobs.reporter import Reporter

    def timeout(*_: object) -> None:
        raise TimeoutError(f"over {SECONDS_PER_FILE} s")

    signal.signal(signal.SIGALRM, timeout)
    signal.alarm(SECONDS_PER_FILE)
    start = time.perf_counter()
    try:
        # run() without its atomic, synced writes (a corpus needs no durability).
        job = Job(inputs=[str(path)], output=str(out), flatten_curves=FLATTEN)
        config, quiet = load_config(None), Reporter(quiet=True)
        if corner_angle is not None:
            angle = corner_angle if corner_angle in ("off", "auto") else float(corner_angle)
            config = config.with_flags(corner_angle=angle)
        document = read(str(path), job, config, quiet, preserving(job, config, str(out)))
        result = refine_documents([document], config, quiet)[0]
        data = render_output(document, result, "svg", job, config)
        out.write_bytes(data if isinstance(data, bytes) else data.encode())
        status, message = "ok", ""
        if (broken := xml_problem(out)) is not None:
            status, message = "internal", f"output is not well-formed XML: {broken}"
    except CliError as e:
        status, message = "refused", e.message
    except Exception as e:  # an internal error is what is counted here
        frame = traceback.extract_tb(e.__traceback__)[-1]
        status = "internal"
        message = f"{type(e).__name__}: {e} ({Path(frame.filename).name}:{frame.lineno})"
    finally:
        signal.alarm(0)
    seconds = time.perf_counter() - start
    unchanged = status == "ok" and out.read_bytes() == path.read_bytes()
    return Outcome(source, path, status, message, unchanged, seconds)


def rendered_pairs(pairs: list[tuple[Path, Path]], work: Path, name: str = "render"):
    """Per pair (input, output), Chromium's rendering of each as ``(CELL, CELL, 3)``
    pixels side by side (None without Chromium); the page PNGs are kept in ``work``."""
    from tests.helpers.browser import Browser, find_chromium, read_png

    chromium = find_chromium()
    if chromium is None or not pairs:
        return None
    results = []
    with Browser(chromium) as browser:
        for lo in range(0, len(pairs), 40):
            chunk = pairs[lo : lo + 40]
            cells = "".join(
                f'<div><img src="{a.resolve().as_uri()}"><img src="{b.resolve().as_uri()}"></div>'
                for a, b in chunk
            )
            page = work / f"{name}-{lo}.html"
            page.write_text(
                "<!doctype html><style>body{margin:0;background:#fff}div{display:flex;height:"
                f"{CELL}px}}img{{width:{CELL}px;height:{CELL}px;object-fit:contain}}</style>"
                + cells
            )
            png = work / f"{name}-{lo}.png"
            png.write_bytes(browser.screenshot(page, (2 * CELL, CELL * len(chunk))))
            pixels = read_png(png)[..., :3].astype(np.int16)
            for k, (a, _) in enumerate(chunk):
                row = pixels[k * CELL : (k + 1) * CELL]
                results.append((a, row[:, :CELL], row[:, CELL : 2 * CELL]))
    return results


def render_check(pairs: list[tuple[Path, Path]], work: Path) -> list[tuple[Path, float]] | None:
    """Per pair (input, output), the share of pixels that differ in Chromium's rendering."""
    got = rendered_pairs(pairs, work)
    if got is None:
        return None
    return [(a, float((np.abs(left - right) > 8).any(axis=2).mean())) for a, left, right in got]


def reason_kind(message: str) -> str:
    """A refusal's message without its numbers and quoted parts, to count kinds."""
    return re.sub(r"\d+", "N", re.sub(r"'[^']*'", "'…'", message))[:90]


def summary(
    outcomes: list[Outcome], renders: dict[str, list[tuple[Path, float]] | None], where: Path
) -> str:
    lines = ["# Corpus check (issue 14)", ""]
    total = Counter(o.status for o in outcomes)
    n = len(outcomes)
    lines += [
        f"{n:,} files from {len({o.source for o in outcomes})} sources: "
        f"{total['ok']:,} written, {total['refused']:,} refused "
        f"({100 * total['refused'] / max(n, 1):.2f} %), {total['internal']:,} internal errors; "
        f"{sum(o.unchanged for o in outcomes):,} byte for byte unchanged (nothing straight to "
        f"refine); {sum(o.seconds for o in outcomes):.0f} s in all.",
        "",
        "| source | files | written | refused | internal | unchanged | refined |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    by_source: dict[str, list[Outcome]] = {}
    for o in outcomes:
        by_source.setdefault(o.source, []).append(o)
    for name, items in by_source.items():
        c = Counter(o.status for o in items)
        same = sum(o.unchanged for o in items)
        lines.append(
            f"| {name} | {len(items)} | {c['ok']} | {c['refused']} | {c['internal']} | "
            f"{same} | {c['ok'] - same} |"
        )
    for status in ("refused", "internal"):
        bad = [o for o in outcomes if o.status == status]
        lines += ["", f"## {status.capitalize()} ({len(bad)})", ""]
        kinds = Counter(reason_kind(o.message) for o in bad)
        lines += [
            f"- {count} x {html.escape(kind, quote=False)}" for kind, count in kinds.most_common()
        ]
        lines += [""] + [
            f"- `{o.path.relative_to(where)}`: {html.escape(o.message, quote=False)}" for o in bad
        ]
    lines += ["", "## Rendering (headless Chromium)", ""]
    for label, got in renders.items():
        if got is None:
            lines.append(f"- {label}: Chromium not found, not checked")
            continue
        shares = np.array([s for _, s in got])
        over = [p for p, s in got if s > RENDER_THRESHOLD]
        lines.append(
            f"- {label}: {len(got)} files, pixels differing: median {np.median(shares):.4%}, "
            f"max {shares.max():.4%}; over the threshold ({RENDER_THRESHOLD:.1%}): {len(over)}"
        )
        lines += [f"  - `{p.relative_to(where)}`" for p in over[:20]]
    return "\n".join(lines) + "\n"


def run_all(where: Path) -> int:
    found = sources(where)
    outcomes: list[Outcome] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        outputs: dict[Path, Path] = {}
        for name, files in found.items():
            for k, path in enumerate(files):
                out = work / name / f"{k}.svg"
                out.parent.mkdir(exist_ok=True)
                outcome = refine_one(name, path, out)
                outcomes.append(outcome)
                if outcome.status == "ok":
                    outputs[path] = out
            print(f"{name}: {len(files)} files", file=sys.stderr)
        renders = {}
        for label, pick in (
            ("unchanged files (must render the same)", True),
            ("refined files (for information)", False),
        ):
            pairs = []
            for name in found:
                chosen = [
                    o
                    for o in outcomes
                    if o.source == name and o.status == "ok" and o.unchanged == pick
                ]
                pairs += [(o.path, outputs[o.path]) for o in chosen[:RENDER_SAMPLE]]
            renders[label] = render_check(pairs, work)
        text = summary(outcomes, renders, where)
    variant = "-".join(
        [*(["flatten"] if FLATTEN else []), *([f"corner{CORNER_ANGLE}"] if CORNER_ANGLE else [])]
    )
    (where / (f"summary-{variant}.md" if variant else "summary.md")).write_text(text)
    print(text)
    internal = sum(o.status == "internal" for o in outcomes)
    return 1 if internal else 0


def percentiles_row(label: str, shares: np.ndarray) -> str:
    """A row of the rendering table: files, median, p90, p99, share of files over 5 %."""
    if len(shares) == 0:
        return f"| {label} | 0 | | | | |"
    median, p90, p99 = np.percentile(shares, [50, 90, 99])
    over = float((shares > 0.05).mean())
    return f"| {label} | {len(shares)} | {median:.2%} | {p90:.2%} | {p99:.2%} | {over:.1%} |"


TABLE_HEAD = [
    "| mode | files rendered | median | p90 | p99 | files over 5% |",
    "| --- | ---: | ---: | ---: | ---: | ---: |",
]


def render_all(where: Path) -> int:
    """``refine`` at the defaults and at each of :data:`RENDER_MODES`, on
    :data:`RENDER_PER_SOURCE` files a source: input and output rendered by Chromium,
    the share of pixels that differ per mode (the table of issue 26), and the worst
    files of the defaults, to be looked at (their pictures kept in ``where/render``)."""
    found = sources(where, RENDER_PER_SOURCE)
    pictures = where / "render"
    pictures.mkdir(exist_ok=True)
    rows, worst, internal = [], [], 0
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for mode in ("auto", *RENDER_MODES):
            pairs = []
            for name, files in found.items():
                for k, path in enumerate(files):
                    out = work / mode / name / f"{k}.svg"
                    out.parent.mkdir(parents=True, exist_ok=True)
                    outcome = refine_one(name, path, out, mode)
                    internal += outcome.status == "internal"
                    if outcome.status == "ok":
                        pairs.append((path, out))
            got = render_check(pairs, pictures if mode == "auto" else work) or []
            shares = np.array([share for _, share in got])
            label = "`refine` (defaults)" if mode == "auto" else f"`refine --corner-angle {mode}`"
            rows.append(percentiles_row(label, shares))
            if mode == "auto":
                worst = sorted(got, key=lambda pair: -pair[1])[:20]
            print(rows[-1], file=sys.stderr)
    lines = [
        "# Corpus check: refine, rendered", "",
        f"{RENDER_PER_SOURCE} files a source, {len(found)} sources; share of pixels that "
        f"differ, input against output, {CELL} px renders by headless Chromium.", "",
        *TABLE_HEAD, *rows, "", "## The defaults' worst files", "",
        *[f"- `{p.relative_to(where)}`: {share:.2%}" for p, share in worst],
    ]  # fmt: skip
    text = "\n".join(lines) + "\n"
    (where / "summary-render.md").write_text(text)
    print(text)
    return 1 if internal else 0


def drawing_diagonal(path: Path) -> float:
    """The diagonal of a drawing's root viewBox (else width/height, else 100)."""
    from circlesub.io.readers.svg_xml import parse_svg_xml

    root = parse_svg_xml(str(path), path.read_bytes()).root
    box = re.split(r"[\s,]+", (root.get("viewBox") or "").strip())
    try:
        if len(box) == 4:
            return float(np.hypot(float(box[2]), float(box[3])))
        w, h = (float(re.sub(r"[a-z%]+$", "", root.get(k) or "")) for k in ("width", "height"))
        return float(np.hypot(w, h))
    except ValueError:
        return 100.0


def ink_and_difference(pairs: list[tuple[Path, Path]], work: Path) -> dict[Path, tuple]:
    """Per pair: (share of differing pixels, ink share of the input, of the output)."""
    results = {}
    for a, left, right in rendered_pairs(pairs, work, "smooth") or []:
        differ = (np.abs(left - right) > 8).any(axis=2).mean()
        ink = [float((side < 247).any(axis=2).mean()) for side in (left, right)]
        results[a] = (float(differ), *ink)
    return results


def smooth_all(where: Path) -> int:
    """``circlesub smooth`` on a sample of every source: exit codes, times, renderings."""
    found = sources(where, SMOOTH_PER_SOURCE)
    circlesub = str(Path(sys.executable).with_name("circlesub"))
    rows: list[tuple[str, Path, int, float, str, Path]] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for name, files in found.items():
            for k, path in enumerate(files):
                out = work / f"{name}-{k}.svg"
                tol = SMOOTH_SHARE * drawing_diagonal(path)
                start = time.perf_counter()
                try:
                    done = subprocess.run(
                        [circlesub, "smooth", str(path), "--tolerance", f"{tol:.6g}", "-o",
                         str(out)],
                        capture_output=True, text=True, timeout=SMOOTH_SECONDS,
                    )  # fmt: skip
                    code, message = done.returncode, (done.stderr.strip().splitlines() or [""])[-1]
                    if code == 0 and (broken := xml_problem(out)) is not None:
                        code, message = 70, f"output is not well-formed XML: {broken}"
                except subprocess.TimeoutExpired:
                    code, message = -1, f"over {SMOOTH_SECONDS} s"
                rows.append((name, path, code, time.perf_counter() - start, message, out))
            print(f"{name}: {len(files)} files", file=sys.stderr)
        written = [(p, o) for _, p, code, _, _, o in rows if code == 0]
        renders = ink_and_difference(written, where)  # its PNGs kept there, to be looked at
    times = np.array([r[3] for r in rows])
    codes = Counter(r[2] for r in rows)
    lines = [
        "# Corpus check: smooth", "",
        f"{len(rows)} files, tolerance {SMOOTH_SHARE:g} of each drawing's diagonal: "
        + ", ".join(f"exit {c}: {n}" for c, n in sorted(codes.items()))
        + f"; seconds: median {np.median(times):.2f}, largest {times.max():.1f}, "
        f"over 10 s: {int((times > 10).sum())}, in all {times.sum():.0f}.", "",
    ]  # fmt: skip
    if renders:
        differ = np.array([v[0] for v in renders.values()])
        lines += [
            f"Rendered {len(renders)}: pixels differing median {np.median(differ):.2%}, "
            f"max {differ.max():.2%}.", "", *TABLE_HEAD,
            percentiles_row(f"`smooth --tolerance` {SMOOTH_SHARE:.1%} of the diagonal", differ),
            "",
            "| file | seconds | differing | ink in | ink out |", "| --- | ---: | ---: | ---: | ---: |",
        ]  # fmt: skip
        for _, path, _, sec, _, _ in rows:
            if path in renders:
                d, ink_in, ink_out = renders[path]
                odd = d > SMOOTH_DIFFER or not 0.5 <= (ink_out + 1e-9) / (ink_in + 1e-9) <= 2
                mark = " **look**" if odd else ""
                lines.append(
                    f"| `{path.relative_to(where)}`{mark} | {sec:.1f} | {d:.2%} | "
                    f"{ink_in:.1%} | {ink_out:.1%} |"
                )
    failed = [r for r in rows if r[2] != 0]
    lines += ["", f"## Not written ({len(failed)})", ""]
    lines += [f"- `{r[1].relative_to(where)}` (exit {r[2]}): {r[4]}" for r in failed]
    text = "\n".join(lines) + "\n"
    (where / "summary-smooth.md").write_text(text)
    print(text)
    return 1 if any(r[2] not in (0, 1) for r in rows) else 0


def main(argv: list[str]) -> int:
    if len(argv) != 2 or argv[0] not in ("fetch", "run", "render", "smooth"):
        print(__doc__.split("::", 1)[1].split("``fetch``")[0].strip("\n"), file=sys.stderr)
        return 2
    where = Path(argv[1])
    if argv[0] == "fetch":
        fetch(where)
        return 0
    return {"smooth": smooth_all, "render": render_all, "run": run_all}[argv[0]](where)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
