"""Page style and layout of the plot and compare figures: every number in px, once.

A figure is one column per panel (``MARGIN`` around, ``PANEL_GAP`` between). A column,
top to bottom: the title and subtitle lines, the curve in a box of equal aspect, and
the curvature plot with its ticks, tick labels and axis labels (see :class:`Column`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from circlesub.figures.paths import FloatArray, normalised

# ----------------------------------------------------------------------- text

FONT_FAMILY = "DejaVu Sans, Liberation Sans, Arial, Helvetica, sans-serif"
TITLE_SIZE = 14.0  # px
TEXT_SIZE = 12.0  # px: axis labels, subtitles
TICK_SIZE = 11.0  # px: tick labels
#: Conservative advance of one character, in em, for layout (DejaVu Sans digits: 0.64).
CHAR_EM = 0.64
#: Line heights (em) of the title, the subtitle and the caption, and where the
#: baseline sits above the bottom of a title or subtitle line (em).
TITLE_LINE = 1.3
TITLE_BASELINE = 0.3
SUBTITLE_LINE = 1.35
SUBTITLE_BASELINE = 0.35
CAPTION_LINE = 1.4
CAPTION_BASELINE = 0.9  # of a caption line, from its top
CAPTION = "grey dashed: control polygon; red: input points, also marked on the s axis"

# ----------------------------------------------------------------------- colours

INK = "#222222"
GRID = "#e3e3e3"
MUTED = "#666666"
CONTROL = "#8c8c8c"  # control polygon
INPUT = "#d62728"  # input points and their marks on the s axis
#: Colours of the polylines of a document, in order (then repeated).
PALETTE = ("#1f4e9c", "#2ca02c", "#9467bd", "#e07b00", "#17becf", "#8c564b")

# ----------------------------------------------------------------------- strokes, marks

CURVE_WIDTH = 1.6
PLOT_WIDTH = 1.4
CONTROL_WIDTH = 1.0
CONTROL_DASH = "4 3"
GRID_WIDTH = "0.8"  # grid lines and the zero line
FRAME_WIDTH = "1"  # the plot's frame and its ticks
MARK_WIDTH = "1.6"
DOT_RADIUS = 2.6
MARK_LENGTH = 7.0  # input marks on the s axis
TICK_LENGTH = 4.0

# ----------------------------------------------------------------------- spacing

MARGIN = 16.0  # around the figure
PANEL_GAP = 24.0  # between compare panels
HEAD_GAP = 6.0  # under the subtitle
DOT_PAD = 2.0  # between the curve's box and its dots' extent
CURVE_PLOT_GAP = 22.0  # between the curve's box and the plot's frame
PLOT_HEIGHT = 200.0  # plot: one panel
COMPARE_PLOT_HEIGHT = 170.0  # compare: several panels side by side
PLOT_RIGHT_PAD = 8.0  # between the plot's frame and the column's right edge
#: The curve's box: its height from the data's aspect, within these fractions of the width.
CURVE_LEAST, CURVE_MOST = 0.35, 0.8
TICK_GAP = 3.0  # tick to its label
TICK_BASELINE = 0.36  # em: a y tick label's baseline below its tick
LABEL_GAP = 6.0  # y tick labels to the y axis label
Y_LABEL_ROOM = 1.6  # em: the rotated y axis label
Y_LABEL_CENTRE = 0.35  # em: its centre line, right of its room's left edge
#: The s axis label's baseline: X_LABEL_GAP px and X_LABEL_DROP em below the tick labels'.
X_LABEL_GAP = 7.0
X_LABEL_DROP = 1.2
#: Room under the frame for the s tick labels and the s axis label: em, then px.
X_AXIS_ROOM_EM, X_AXIS_ROOM_PX = 2.6, 16.0
#: Ticks wanted on the curvature and the arc-length axes, and the room labels need.
KAPPA_TICKS = 5
S_TICKS = 6
Y_TICK_SPACING = 1.6  # em of TICK_SIZE between y tick labels
X_TICK_SPACING = 10.0  # px between s tick labels

#: Decimals of page coordinates (px): 1/100 px is far below what a screen shows.
PAGE_DECIMALS = 2


def text_width(text: str, size: float) -> float:
    """A generous estimate of the rendered width of ``text`` in px."""
    return len(text) * size * CHAR_EM


def wrap(text: str, size: float, width: float) -> list[str]:
    """Break ``text`` at ", " and spaces into lines no wider than ``width`` (estimated)."""
    words = re.split(r"(?<=,) |(?<=\)) | (?=\()", text)
    lines: list[str] = []
    for word in words:
        if lines and text_width(lines[-1] + " " + word, size) <= width:
            lines[-1] += " " + word
        else:
            lines.append(word)
    return lines


@dataclass(frozen=True)
class Column:
    """The layout of one column (panel) of a figure, in px; every panel shares it."""

    width: float
    curve_height: float
    plot_height: float
    axis_left: float  # room for the y tick labels and the y label
    title_lines: int
    subtitle_lines: int

    @property
    def head(self) -> float:
        """Height of the title and subtitle lines and the gap under them."""
        return (
            self.title_lines * TITLE_LINE * TITLE_SIZE
            + self.subtitle_lines * SUBTITLE_LINE * TEXT_SIZE
            + HEAD_GAP
        )

    @property
    def height(self) -> float:
        """Head, curve, gap, plot, then the s tick labels and the s axis label."""
        return (
            self.head
            + self.curve_height
            + CURVE_PLOT_GAP
            + self.plot_height
            + X_AXIS_ROOM_EM * TEXT_SIZE
            + X_AXIS_ROOM_PX
        )

    @property
    def plot_width(self) -> float:
        """Width of the plot's frame."""
        return self.width - self.axis_left - PLOT_RIGHT_PAD


def axis_left(widest_tick_label: float) -> float:
    """Room left of the plot's frame: the y tick labels and the y axis label."""
    return widest_tick_label + TICK_LENGTH + LABEL_GAP + Y_LABEL_ROOM * TEXT_SIZE


def y_label_x(frame_left: float, widest_tick_label: float) -> float:
    """The centre line of the rotated y axis label."""
    return frame_left - widest_tick_label - TICK_LENGTH - LABEL_GAP - Y_LABEL_CENTRE * TEXT_SIZE


# ----------------------------------------------------------------------- mapping


@dataclass(frozen=True)
class Axis:
    """An affine map from data ``[lo, hi]`` to page ``[start, stop]`` (px)."""

    lo: float
    hi: float
    start: float
    stop: float

    def __call__(self, values: FloatArray) -> FloatArray:
        v = np.asarray(values, dtype=np.float64)
        both = np.concatenate([v.ravel(), [self.lo, self.hi]])
        q, _ = normalised(both)
        lo, hi = q[-2], q[-1]
        span = hi - lo
        if span <= 0:
            return np.full(v.shape, (self.start + self.stop) / 2)
        return self.start + (q[:-2].reshape(v.shape) - lo) / span * (self.stop - self.start)


def fit_box(
    xy: FloatArray, left: float, top: float, width: float, height: float, y_up: bool
) -> FloatArray:
    """Map points into the box with equal aspect, centred; ``y_up`` flips y.

    Parameters
    ----------
    xy : (n, 2) float
    left, top, width, height : float
        The box on the page, px.
    y_up : bool
        True for mathematical axes (y grows upwards), False for SVG's (downwards).

    Returns
    -------
    (n, 2) float
        Page coordinates.
    """
    if not xy.shape[0]:
        return xy.copy()
    q, _ = normalised(xy)  # one exponent for both axes keeps the aspect exact
    low = q.min(axis=0)
    size = q.max(axis=0) - low
    big = float(size.max())
    if big <= 0:  # one point (or all equal): the centre of the box
        return np.tile([left + width / 2, top + height / 2], (xy.shape[0], 1))
    scale = min(
        width / size[0] if size[0] > 0 else math.inf,
        height / size[1] if size[1] > 0 else math.inf,
    )
    page = (q - low) * scale
    pad = (np.array([width, height]) - size * scale) / 2
    x = left + pad[0] + page[:, 0]
    y = top + pad[1] + (size[1] * scale - page[:, 1] if y_up else page[:, 1])
    return np.stack([x, y], axis=1)


def box_height(xy: FloatArray, width: float, least: float, most: float) -> float:
    """The height of a box ``width`` wide that fits ``xy`` at equal aspect, clamped."""
    if not xy.shape[0]:
        return least
    q, _ = normalised(xy)
    size = q.max(axis=0) - q.min(axis=0)
    if size[0] <= 0:
        return most if size[1] > 0 else least
    return min(max(width * float(size[1] / size[0]), least), most)
