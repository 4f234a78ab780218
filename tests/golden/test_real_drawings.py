"""Real drawings (fixtures/real-*, each with its LICENSE) look like themselves after refine.

The golden bytes are checked by test_golden.py like every case; here the pictures are:
input and expected output drawn side by side by headless Chromium (skipped without it).

- A file with nothing straight to refine is written byte for byte, so it renders the
  same: at most ``SAME`` of its pixels may differ (by more than 8/255 in a channel).
- A refined file is the same drawing smoothed out: its ink (non-white pixels) overlaps
  the input's with intersection over union >= ``OVERLAP``, and the ink's mean colour is
  within ``COLOUR`` (gradients, fills and default black kept, not blanked or outlined).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.helpers.browser import Browser, find_chromium, read_png

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
CASES = sorted(FIXTURES.glob("real-*"))
CELL = 96
SAME = 0.001
OVERLAP = 0.8
COLOUR = 40.0
CHROMIUM = find_chromium()


def test_every_real_drawing_carries_its_licence() -> None:
    assert len(CASES) >= 6
    for case in CASES:
        text = (case / "LICENSE").read_text()
        assert "Source file:" in text and len(text) > 200, case.name


@pytest.fixture(scope="module")
def pictures(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per case, the input's and the expected output's pixels (one Chromium run)."""
    if CHROMIUM is None:
        pytest.skip("chromium not found (apt-get install chromium): browser tests skipped")
    work = tmp_path_factory.mktemp("real")
    cells = "".join(
        f'<div><img src="{(c / "input.svg").as_uri()}"><img src="{(c / "expected.svg").as_uri()}">'
        "</div>"
        for c in CASES
    )
    page = work / "page.html"
    page.write_text(
        "<!doctype html><style>body{margin:0;background:#fff}"
        f"div{{display:flex;height:{CELL}px}}img{{width:{CELL}px;height:{CELL}px;"
        "object-fit:contain}</style>" + cells
    )
    png = work / "page.png"
    with Browser(CHROMIUM) as browser:
        png.write_bytes(browser.screenshot(page, (2 * CELL, CELL * len(CASES))))
    pixels = read_png(png)[..., :3].astype(np.int16)
    out = {}
    for k, case in enumerate(CASES):
        row = pixels[k * CELL : (k + 1) * CELL]
        out[case.name] = (row[:, :CELL], row[:, CELL : 2 * CELL])
    return out


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_the_output_is_the_same_drawing(case: Path, pictures: dict) -> None:
    before, after = pictures[case.name]
    ink_before, ink_after = before.min(axis=2) < 235, after.min(axis=2) < 235
    assert ink_before.mean() > 0.01, "the input draws (almost) nothing"
    if (case / "input.svg").read_bytes() == (case / "expected.svg").read_bytes():
        differ = (np.abs(before - after) > 8).any(axis=2)
        assert differ.mean() <= SAME
        return
    union = (ink_before | ink_after).sum()
    assert (ink_before & ink_after).sum() / union >= OVERLAP
    colour = np.abs(before[ink_before].mean(axis=0) - after[ink_after].mean(axis=0)).max()
    assert colour <= COLOUR
