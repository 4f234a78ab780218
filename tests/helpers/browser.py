"""Render SVG files in headless Chromium and look at the pixels (figure tests, make figures).

Chromium is optional: :func:`find_chromium` returns None where it is absent, and the
tests skip. As a script, ``python tests/helpers/browser.py FIGURE.svg ...`` writes
``FIGURE.png`` beside each figure (``make figures``).
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import re
import select
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib
from pathlib import Path
from typing import Any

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
TIMEOUT = 60  # seconds for any one answer of the browser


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


class Browser:
    """One headless Chromium, driven over ``--remote-debugging-pipe`` (the DevTools
    protocol: NUL-terminated JSON on fds 3 and 4), so that many pages cost one start.

    Use as a context manager; :meth:`screenshot` and :meth:`evaluate` load one page each.
    """

    def __init__(self, chromium: str) -> None:
        self._profile = tempfile.TemporaryDirectory()
        child_in, self._out = os.pipe()
        self._in, child_out = os.pipe()

        def fds_3_and_4() -> None:  # in the child: the pipe ends where Chromium expects them
            read, write = os.dup(child_in), os.dup(child_out)
            os.dup2(read, 3)
            os.dup2(write, 4)

        self._process = subprocess.Popen(
            [
                chromium,
                *FLAGS,
                f"--user-data-dir={self._profile.name}",
                "--remote-debugging-pipe",
                "about:blank",
            ],
            pass_fds=(3, 4),
            preexec_fn=fds_3_and_4,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(child_in)
        os.close(child_out)
        self._buffer = b""
        self._last_id = 0
        target = self._call("Target.createTarget", url="about:blank")["targetId"]
        self._session = self._call("Target.attachToTarget", targetId=target, flatten=True)[
            "sessionId"
        ]
        self._call("Page.enable", session=self._session)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            self._call("Browser.close")
            self._process.wait(TIMEOUT)
        except (OSError, RuntimeError, subprocess.TimeoutExpired):
            self._process.kill()
            self._process.wait()
        finally:
            os.close(self._in)
            os.close(self._out)
            self._profile.cleanup()

    def screenshot(self, page: Path, size: tuple[int, int], fast: bool = True) -> bytes:
        """The PNG of ``page`` in a ``(width, height)`` px viewport.

        ``fast``: the same pixels in a larger PNG whose rows are all filtered "Up", which
        :func:`read_png` undoes in whole rows (other filters take it a loop per byte).
        """
        width, height = size
        self._call(
            "Emulation.setDeviceMetricsOverride",
            session=self._session,
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=False,
        )
        self._load(page)
        shot = self._call(
            "Page.captureScreenshot", session=self._session, format="png", optimizeForSpeed=fast
        )
        return base64.b64decode(shot["data"])

    def evaluate(self, page: Path, expression: str) -> Any:
        """The value of the JavaScript ``expression`` once ``page`` has loaded."""
        self._load(page)
        done = self._call(
            "Runtime.evaluate", session=self._session, expression=expression, returnByValue=True
        )
        if "exceptionDetails" in done:
            raise RuntimeError(f"{page}: {done['exceptionDetails'].get('text')}")
        return done["result"].get("value")

    def _load(self, page: Path) -> None:
        self._call("Page.navigate", session=self._session, url=page.resolve().as_uri())
        while True:  # the navigation's load event, skipping any other event
            message = self._receive()
            if message.get("method") == "Page.loadEventFired":
                return

    def _call(self, method: str, session: str | None = None, **params: Any) -> dict[str, Any]:
        self._last_id += 1
        message: dict[str, Any] = {"id": self._last_id, "method": method, "params": params}
        if session is not None:
            message["sessionId"] = session
        os.write(self._out, json.dumps(message).encode() + b"\0")
        while True:
            reply = self._receive()
            if reply.get("id") == self._last_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def _receive(self) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            ready, _, _ = select.select([self._in], [], [], TIMEOUT)
            chunk = os.read(self._in, 1 << 20) if ready else b""
            if not chunk:
                raise RuntimeError("chromium stopped answering" if ready else "chromium timed out")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)


def chromium_version(chromium: str) -> str:
    """``chromium --version``: part of the key of cached renders."""
    done = subprocess.run(
        [chromium, "--version"], check=True, capture_output=True, timeout=TIMEOUT
    )
    return done.stdout.decode("utf-8", "replace").strip()


class CachedBrowser:
    """:class:`Browser`'s answers kept in ``folder``, keyed by a hash of the page's bytes,
    the question and ``chromium --version``: an unchanged golden is not rendered again.

    Chromium starts on the first question not in the folder, once. Pages must be whole in
    themselves (the goldens are): what they might load is not part of the key.
    """

    def __init__(self, chromium: str, folder: Path) -> None:
        self._chromium = chromium
        self._folder = folder
        self._version = chromium_version(chromium)
        self._browser: Browser | None = None
        self.started = 0  # browser starts, for the tests' own check

    def __enter__(self) -> CachedBrowser:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._browser is not None:
            self._browser.__exit__(*exc)
            self._browser = None

    def screenshot(self, page: Path, size: tuple[int, int]) -> bytes:
        """:meth:`Browser.screenshot`, from the folder when asked before."""
        cached = self._place(page, f"screenshot {size}", ".png")
        if not cached.exists():
            _write(cached, self._live().screenshot(page, size))
        return cached.read_bytes()

    def evaluate(self, page: Path, expression: str) -> Any:
        """:meth:`Browser.evaluate`, from the folder when asked before (JSON values)."""
        cached = self._place(page, f"evaluate {expression}", ".json")
        if not cached.exists():
            _write(cached, json.dumps(self._live().evaluate(page, expression)).encode())
        return json.loads(cached.read_bytes())

    def _place(self, page: Path, question: str, suffix: str) -> Path:
        key = hashlib.sha256(f"{self._version}\0{FLAGS}\0{question}\0".encode())
        key.update(page.read_bytes())
        return self._folder / f"{key.hexdigest()}{suffix}"

    def _live(self) -> Browser:
        if self._browser is None:
            self._browser = Browser(self._chromium)
            self.started += 1
        return self._browser


def _write(path: Path, data: bytes) -> None:
    """Write whole or not at all, so that an interrupted run leaves no half answer."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f"{path.name}.{os.getpid()}.partial")
    partial.write_bytes(data)
    partial.replace(path)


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
    with Browser(chromium) as browser:
        for name in paths:
            svg = Path(name)
            png = svg.with_suffix(".png")
            png.write_bytes(browser.screenshot(svg, svg_size(svg), fast=False))
            print(f"wrote {png} (ink {ink(read_png(png)):.1%})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
