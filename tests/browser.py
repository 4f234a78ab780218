"""Render SVG files in headless Chromium and look at the pixels (figure tests, make figures).

Chromium is optional: :func:`find_chromium` returns None where it is absent, and the
tests skip. As a script, ``python tests/browser.py FIGURE.svg ...`` writes
``FIGURE.png`` beside each figure (``make figures``).
"""

from __future__ import annotations

import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)
TIMEOUT = 60  # seconds per page


def find_chromium() -> str | None:
    """The Chromium executable (``$CHROMIUM``, else the usual names), or None."""
    wanted = os.environ.get("CHROMIUM")
    if wanted:
        return shutil.which(wanted)
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


def svg_size(svg: Path) -> tuple[int, int]:
    """The px width and height of a figure's root element (rounded up)."""
    head = svg.read_text(encoding="utf-8")[:2000]
    root = re.search(r"<svg\b[^>]*>", head)
    assert root, f"{svg}: no <svg> element"
    width = re.search(r'\bwidth="([\d.]+)"', root.group(0))
    height = re.search(r'\bheight="([\d.]+)"', root.group(0))
    assert width and height, f"{svg}: width and height must be plain px numbers"
    return -int(-float(width.group(1)) // 1), -int(-float(height.group(1)) // 1)


def render(chromium: str, svg: Path, png: Path, size: tuple[int, int] | None = None) -> None:
    """Screenshot ``svg`` at its own size (or ``size``) to ``png``."""
    width, height = size or svg_size(svg)
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                chromium,
                *FLAGS,
                f"--user-data-dir={profile}",
                f"--screenshot={png}",
                f"--window-size={width},{height}",
                svg.resolve().as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=TIMEOUT,
        )


def dump_dom(chromium: str, page: Path) -> str:
    """The DOM of ``page`` after its scripts ran (``--dump-dom``)."""
    with tempfile.TemporaryDirectory() as profile:
        done = subprocess.run(
            [
                chromium,
                *FLAGS,
                f"--user-data-dir={profile}",
                "--dump-dom",
                page.resolve().as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=TIMEOUT,
        )
    return done.stdout.decode("utf-8")


def read_png(path: Path) -> NDArray[np.uint8]:
    """The pixels of an 8-bit RGB or RGBA PNG (what Chromium writes) as (h, w, c)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
    at, idat, header = 8, [], None
    while at < len(data):
        (length,) = struct.unpack(">I", data[at : at + 4])
        kind = data[at + 4 : at + 8]
        body = data[at + 8 : at + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        at += 12 + length
    assert header is not None, f"{path}: no IHDR"
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and colour in (2, 6) and not interlace, f"{path}: unsupported {header}"
    channels = 3 if colour == 2 else 4
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8)
    rows = raw.reshape(height, 1 + width * channels)
    return _unfilter(rows, channels).reshape(height, width, channels)


def _unfilter(rows: NDArray[np.uint8], bpp: int) -> NDArray[np.uint8]:
    """Undo the PNG row filters (None, Sub, Up, Average, Paeth)."""
    height, stride = rows.shape[0], rows.shape[1] - 1
    out = np.zeros((height, stride), dtype=np.uint8)
    previous = np.zeros(stride, dtype=np.int32)
    for y in range(height):  # each row depends on the one above: row by row
        kind, line = rows[y, 0], rows[y, 1:].astype(np.int32)
        if kind == 0:
            cur = line
        elif kind == 2:
            cur = (line + previous) & 255
        elif kind == 1:  # Sub: a running sum per channel
            cur = (np.cumsum(line.reshape(-1, bpp), axis=0) & 255).ravel()
        else:  # Average, Paeth: byte by byte
            cur = line.copy()
            for x in range(stride):
                a = int(cur[x - bpp]) if x >= bpp else 0
                b = int(previous[x])
                if kind == 3:
                    cur[x] = (cur[x] + (a + b) // 2) & 255
                else:
                    c = int(previous[x - bpp]) if x >= bpp else 0
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else b if pb <= pc else c
                    cur[x] = (cur[x] + pred) & 255
        out[y] = cur
        previous = cur.astype(np.int32)
    return out


def ink(pixels: NDArray[np.uint8]) -> float:
    """The fraction of pixels that are not (near) white."""
    rgb = pixels[..., :3].astype(np.int32)
    return float((rgb.min(axis=-1) < 235).mean())


def main(paths: list[str]) -> int:
    chromium = find_chromium()
    if chromium is None:
        print("browser.py: chromium not found: PNGs not rendered", file=sys.stderr)
        return 0
    for name in paths:
        svg = Path(name)
        png = svg.with_suffix(".png")
        render(chromium, svg, png)
        print(f"wrote {png} (ink {ink(read_png(png)):.1%})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
