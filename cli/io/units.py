"""Real units for SVG drawn from CSV or JSON points: ``--units`` and ``--page``.

The data's coordinates are lengths in ``--units`` (mm, cm, in or px). The SVG written
from them has ``width``/``height`` in those units and a ``viewBox`` in CSS px (96 px to
the inch, the user unit of Inkscape, vpype and the AxiDraw tools); the coordinates are
written in px, so that a point at (10, 20) mm is drawn 10 mm right of and 20 mm below
the page's top-left corner.

- ``--page`` (A4, A3, letter, ... or ``WxH`` with optional units, ``210x297mm``;
  ``-landscape`` turns it): the page is that size and the drawing sits at its own
  coordinates, neither moved nor scaled (as vpype's ``write --page-size`` without
  ``--center``).
- ``--units`` without ``--page``: the page is the data's bounding box with the usual
  5 % margin, its size in those units.

Without either, the SVG is as before: a viewBox in data units, 800 px on its longer side.
Only multiplications by the constants of :data:`PX_PER_UNIT` touch the coordinates
(exactly rounded on every CPU).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from circlesub.io.numfmt import format_number

#: CSS px per unit (CSS Values and Units 3: 1in = 96px = 2.54cm).
PX_PER_UNIT = {"px": 1.0, "mm": 96.0 / 25.4, "cm": 96.0 / 2.54, "in": 96.0}

#: ``--units`` values, in the order ``--help`` lists them.
UNITS = ("mm", "cm", "in", "px")

#: Named pages: width, height (portrait) and their unit. ISO 216 A series; US sizes.
PAGES: dict[str, tuple[float, float, str]] = {
    "a6": (105.0, 148.0, "mm"),
    "a5": (148.0, 210.0, "mm"),
    "a4": (210.0, 297.0, "mm"),
    "a3": (297.0, 420.0, "mm"),
    "a2": (420.0, 594.0, "mm"),
    "a1": (594.0, 841.0, "mm"),
    "a0": (841.0, 1189.0, "mm"),
    "letter": (8.5, 11.0, "in"),
    "legal": (8.5, 14.0, "in"),
    "tabloid": (11.0, 17.0, "in"),
}

LANDSCAPE = "-landscape"

#: Decimals of the px numbers of a page (viewBox): 1e-6 px, whatever ``--precision``.
PX_DECIMALS = 6

_NUMBER = r"(\d+(?:\.\d*)?|\.\d+)"
_SIZE = re.compile(rf"^{_NUMBER}({'|'.join(UNITS)})?x{_NUMBER}({'|'.join(UNITS)})?$")


class PageError(ValueError):
    """A page size that cannot be read; the message says what is allowed."""


@dataclass(frozen=True)
class Page:
    """A page: each side a number and its unit (None: the data's ``--units``)."""

    width: float
    height: float
    width_unit: str | None
    height_unit: str | None
    name: str  # as given, normalised (``a4-landscape``, ``210x297mm``), for messages

    @classmethod
    def parse(cls, text: str) -> Page:
        """``A4``, ``letter``, ``A4-landscape``, ``210x297mm``, ``11x8.5in``, ``800x600``.

        ``WxH``: a side without a unit takes the other's; neither has one: both are in
        ``--units`` (px if none).
        """
        spec = "".join(text.split()).lower()
        body, landscape = spec, spec.endswith(LANDSCAPE)
        if landscape:
            body = spec[: -len(LANDSCAPE)]
        if body in PAGES:
            w, h, unit = PAGES[body]
            wu: str | None = unit
            hu: str | None = unit
        else:
            match = _SIZE.match(body)
            if match is None:
                raise PageError(
                    f"not a page size: {text!r}; use {', '.join(PAGES)}, WxH with "
                    f"optional units ({', '.join(UNITS)}), e.g. 210x297mm, and "
                    f"{LANDSCAPE} to turn it"
                )
            w_text, wu, h_text, hu = match.groups()
            w, h = float(w_text), float(h_text)
            wu, hu = wu or hu, hu or wu
            if not (0 < w < math.inf and 0 < h < math.inf):
                raise PageError(f"a page's sides must be finite numbers > 0, not {text!r}")
        if landscape and h * PX_PER_UNIT[hu or "px"] > w * PX_PER_UNIT[wu or "px"]:
            w, h, wu, hu = h, w, hu, wu
        return cls(w, h, wu, hu, spec)


@dataclass(frozen=True)
class Layout:
    """The ``<svg>`` size of a drawing: its attributes and the factor from data to px."""

    width: str
    height: str
    view_box: str
    scale: float  # px per data unit


def _trimmed(value: float, decimals: int) -> str:
    text = format_number(value, decimals)
    return text.rstrip("0").rstrip(".") if "." in text else text


def layout(
    units: str | None,
    page: Page | None,
    low: NDArray[np.float64],
    high: NDArray[np.float64],
    margin: float,
    digits: int,
) -> Layout:
    """The size attributes for data in ``units`` (px if None) on ``page``.

    Parameters
    ----------
    units : str or None
        The data's unit, a key of :data:`PX_PER_UNIT`.
    page : Page or None
        None: the page is the box ``low..high`` grown by ``margin`` times its larger
        side, rounded to ``digits`` significant digits of its smaller side (data units).
    low, high : (2,) float
        The data's bounding box, in data units.
    """
    unit = units or "px"
    scale = PX_PER_UNIT[unit]
    if page is not None:
        wu, hu = page.width_unit or unit, page.height_unit or unit
        width_px = page.width * PX_PER_UNIT[wu]
        height_px = page.height * PX_PER_UNIT[hu]
        box = f"0 0 {_trimmed(width_px, PX_DECIMALS)} {_trimmed(height_px, PX_DECIMALS)}"
        return Layout(
            _trimmed(page.width, PX_DECIMALS) + wu,
            _trimmed(page.height, PX_DECIMALS) + hu,
            box,
            scale,
        )
    from circlesub.schemes import numerics

    size = high - low
    grow = margin * float(size.max()) or 1.0  # one point: 1 unit around it
    corner = low - grow
    size = size + 2 * grow
    decimals = min(max(digits - numerics.exponent10(float(size.min())), 0), 12)
    # Rounded in data units first, so that width/height and the viewBox say the same size.
    x, y, w, h = (float(format_number(float(v), decimals)) for v in (*corner, *size))
    box = " ".join(_trimmed(v * scale, PX_DECIMALS) for v in (x, y, w, h))
    return Layout(_trimmed(w, decimals) + unit, _trimmed(h, decimals) + unit, box, scale)


def off_page(
    page: Page | None, units: str | None, low: NDArray[np.float64], high: NDArray[np.float64]
) -> bool:
    """Whether data in ``low..high`` (data units) reaches beyond ``page``."""
    if page is None:
        return False
    scale = PX_PER_UNIT[units or "px"]
    unit = units or "px"
    width = page.width * PX_PER_UNIT[page.width_unit or unit]
    height = page.height * PX_PER_UNIT[page.height_unit or unit]
    return bool(
        low[0] * scale < 0 or low[1] * scale < 0 or high[0] * scale > width
        or high[1] * scale > height
    )  # fmt: skip
