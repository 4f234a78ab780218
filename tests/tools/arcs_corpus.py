"""How many arcs ``--path-style arcs`` writes, and how close they keep (issue 24.2).

::

    python tests/tools/arcs_corpus.py CORPUS OUT   # e.g. /work/corpus (corpus.py fetch)

Takes ``ARCS_PER_SOURCE`` SVG files of each icon set and clip-art package of the corpus
(:func:`tests.tools.corpus.sources`: evenly spaced in path order), refines each at the
defaults and ``--flatten-curves`` (curves sampled, so that circles are circles) with
``--tolerance`` ``ARCS_SHARE`` of the drawing's diagonal, and writes per
file the curves, their cubic segments (``--path-style cubic``), arcs and lines
(``--path-style arcs``), the largest distance of a refined point from the arcs (in
tolerances) and the times, into ``OUT/summary-arcs.md``, with the cubic and arcs SVGs
beside it (``OUT/<source>-<k>-{cubic,arcs}.svg``) and, with Chromium, the first files
drawn side by side (input, cubic, arcs) in ``OUT/arcs-side-by-side.png``.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

PER_SOURCE = int(os.environ.get("ARCS_PER_SOURCE", "4"))
SHARE = float(os.environ.get("ARCS_SHARE", "0.002"))
SIDE_BY_SIDE = 12


def measure(path: Path, out: Path, stem: str) -> dict[str, float] | str:
    """The counts and distances of one file (or why it was left out)."""
    from circlesub.config import load_config
    from circlesub.errors import CliError
    from circlesub.io.writers import ARC_CORNER
    from circlesub.jobs.inputs import read
    from circlesub.jobs.job import Job
    from circlesub.jobs.refining import refine_documents
    from circlesub.jobs.rendering import render
    from circlesub.jobs.reporter import Reporter
    from circlesub.schemes import fit_cubics
    from circlesub.schemes.arcs import arcs_deviation, fit_arcs
    from tests.tools.corpus import drawing_diagonal

    tol = SHARE * drawing_diagonal(path)
    quiet = Reporter(quiet=True)
    config = load_config(None).with_flags(tolerance=tol, path_style="cubic")
    try:
        job = Job(inputs=[str(path)], output=str(out / f"{stem}-cubic.svg"), flatten_curves=True)
        document = read(str(path), job, config, quiet)
        refined = refine_documents([document], config, quiet)[0].refined
    except CliError as e:
        return e.message
    pts = np.asarray(refined.points, dtype=np.float64)
    if pts.shape[1] != 2 or not len(refined.ids):
        return "no 2-d curves"
    offsets = np.asarray(refined.offsets).tolist()
    closed = np.asarray(refined.closed, dtype=bool).tolist()
    start = time.perf_counter()
    cubics = fit_cubics(pts, refined.offsets, refined.closed, refined.is_input, tol)
    cubic_seconds = time.perf_counter() - start
    start = time.perf_counter()
    arcs = [
        fit_arcs(pts[a:b], tol, c, corner_angle=ARC_CORNER)
        for a, b, c in zip(offsets[:-1], offsets[1:], closed, strict=True)
    ]
    arc_seconds = time.perf_counter() - start
    worst = max(
        arcs_deviation(arc, pts[a:b]) / tol
        for arc, a, b in zip(arcs, offsets[:-1], offsets[1:], strict=True)
    )
    for style in ("cubic", "arcs"):
        data = render(refined, "svg", 3, style, np.full(len(refined.ids), tol))
        (out / f"{stem}-{style}.svg").write_bytes(b"".join(bytes(p) for p in data.pieces))
    return {
        "curves": len(arcs),
        "points": len(pts),
        "cubics": int(cubics.counts.sum()),
        "arcs": sum(a.arc_count for a in arcs),
        "lines": sum(a.line_count for a in arcs),
        "worst": worst,
        "cubic_s": cubic_seconds,
        "arcs_s": arc_seconds,
    }


def main(corpus: Path, out: Path) -> None:
    from tests.tools.corpus import sources

    out.mkdir(parents=True, exist_ok=True)
    found = sources(corpus, PER_SOURCE)
    rows, pairs = [], []
    for source, files in found.items():
        for k, path in enumerate(files):
            stem = f"{source}-{k}"
            got = measure(path, out, stem)
            rows.append((source, path, got))
            if isinstance(got, dict) and len(pairs) < SIDE_BY_SIDE:
                pairs.append((path, out / f"{stem}-cubic.svg", out / f"{stem}-arcs.svg"))
            print(source, path.name, got, flush=True)
    done = [(s, p, g) for s, p, g in rows if isinstance(g, dict)]
    total = {k: sum(g[k] for _, _, g in done) for k in ("curves", "cubics", "arcs", "lines")}
    lines = [
        f"# --path-style arcs on {len(done)} corpus drawings "
        f"(tolerance {SHARE:g} of the diagonal)",
        "",
        f"{total['curves']} curves: {total['cubics']} cubic segments, {total['arcs']} arcs "
        f"and {total['lines']} lines ({(total['arcs'] + total['lines']) / max(total['cubics'], 1):.2f}"
        " pieces per cubic segment). Largest distance of a refined point from its arcs: "
        f"{max(g['worst'] for _, _, g in done):.4f} tolerances.",
        "",
        "| file | curves | points | cubic segments | arcs | lines | arcs per curve "
        "| largest distance / T | cubic s | arcs s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for source, path, g in rows:
        if not isinstance(g, dict):
            lines.append(f"| {source}/{path.name} | left out: {g} |||||||||")
            continue
        lines.append(
            f"| {source}/{path.name} | {g['curves']} | {g['points']} | {g['cubics']} "
            f"| {g['arcs']} | {g['lines']} | {(g['arcs'] + g['lines']) / g['curves']:.2f} "
            f"| {g['worst']:.4f} | {g['cubic_s']:.2f} | {g['arcs_s']:.2f} |"
        )
    (out / "summary-arcs.md").write_text("\n".join(lines) + "\n")
    side_by_side(pairs, out)


def side_by_side(pairs: list[tuple[Path, Path, Path]], out: Path) -> None:
    """Input, cubic and arcs drawn by Chromium in a row per file."""
    from tests.helpers.browser import Browser, find_chromium

    chromium = find_chromium()
    if chromium is None or not pairs:
        return
    cell = 160
    cells = "".join(
        "<div>" + "".join(f'<img src="{p.resolve().as_uri()}">' for p in row) + "</div>"
        for row in pairs
    )
    page = out / "arcs-side-by-side.html"
    page.write_text(
        "<!doctype html><style>body{margin:0;background:#fff}div{display:flex;height:"
        f"{cell}px}}img{{width:{cell}px;height:{cell}px;object-fit:contain}}</style>" + cells
    )
    with Browser(chromium) as browser:
        png = browser.screenshot(page, (3 * cell, cell * len(pairs)))
    (out / "arcs-side-by-side.png").write_bytes(png)


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
