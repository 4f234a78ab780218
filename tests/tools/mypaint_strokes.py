"""Rebuild ``fixtures/strokes-real/`` from libmypaint's recorded tablet events.

::

    apt-get source --download-only libmypaint    # Debian; needs a deb-src line
    python tests/tools/mypaint_strokes.py libmypaint_1.6.0.orig.tar.xz

The argument is Debian's ``libmypaint_1.6.0.orig.tar.xz`` (source package libmypaint
1.6.0-2) or the file ``painting30sec.dat`` itself, extracted from it. The file is 30
seconds of a person painting with a pen tablet, as libmypaint's tests replay it: one
event per line, ``time x y pressure`` (seconds, screen pixels with y down, pressure in
[0, 1]), 2,937 events sampled at about 125 Hz. Its SHA-256 is checked, so the fixture
is rebuilt from exactly the bytes that ``LICENSE`` names.

A stroke is a maximal run of consecutive events with pressure > 0 (pen on the tablet;
pressure 0 is the pen hovering). Every pen-down sample is kept as recorded: no
resampling, no smoothing, no removal of repeated points. The strokes are written in
recording order to ``fixtures/strokes-real/painting30sec.json`` in circlesub's JSON
input format, one point a line, each number the shortest decimal that reads back to the
float parsed from the file (``repr``), so the output is the same bytes on every run.
"""

from __future__ import annotations

import hashlib
import sys
import tarfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "fixtures" / "strokes-real" / "painting30sec.json"
MEMBER = "libmypaint-1.6.0/tests/events/painting30sec.dat"
SHA256 = "bb76370f5320b2766a51c53e05e30dc093da29cdbff607b3c922b4e3c017c280"


def read_source(path: Path) -> bytes:
    """The bytes of ``painting30sec.dat``, from the tarball or the file itself."""
    if path.name.endswith((".tar.xz", ".tar.gz", ".tar")):
        with tarfile.open(path) as tar:
            handle = tar.extractfile(MEMBER)
            if handle is None:
                raise SystemExit(f"{path}: no file {MEMBER}")
            return handle.read()
    return path.read_bytes()


def strokes(data: bytes) -> list[list[tuple[float, float]]]:
    """The pen-down runs of the event file, as lists of (x, y)."""
    out: list[list[tuple[float, float]]] = []
    run: list[tuple[float, float]] = []
    for k, line in enumerate(data.decode("ascii").splitlines(), 1):
        cells = line.split()
        if len(cells) != 4:
            raise SystemExit(f"painting30sec.dat:{k}: expected 4 numbers, got {len(cells)}")
        _, x, y, pressure = (float(c) for c in cells)
        if pressure > 0:
            run.append((x, y))
        elif run:
            out.append(run)
            run = []
    if run:
        out.append(run)
    return out


def render(runs: list[list[tuple[float, float]]]) -> str:
    """circlesub's JSON input format, one point a line."""
    items = []
    for k, run in enumerate(runs, 1):
        points = ",\n".join(f"    [{x!r}, {y!r}]" for x, y in run)
        items.append(f'  {{"id": "s{k:02d}", "points": [\n{points}\n  ]}}')
    return '{"polylines": [\n' + ",\n".join(items) + "\n]}\n"


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__)
        return 2
    data = read_source(Path(argv[1]))
    digest = hashlib.sha256(data).hexdigest()
    if digest != SHA256:
        print(f"{argv[1]}: SHA-256 {digest}, expected {SHA256} (another version?)")
        return 1
    runs = strokes(data)
    OUT.write_text(render(runs))
    print(f"wrote {OUT.relative_to(ROOT)}: {len(runs)} strokes, {sum(map(len, runs))} points")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
