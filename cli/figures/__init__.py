"""Figures: curvature plots, scheme comparisons and curvature combs, as SVG.

Pure functions: arrays in, a whole SVG document out (bytes, through the one builder
:mod:`circlesub.io.svg`), byte-stable for the same input. Numbers are formatted in bulk
by :mod:`circlesub.io.numfmt`; no point is formatted one by one. One module per job:

- :mod:`~circlesub.figures.paths`: polylines as flat arrays and their path data;
- :mod:`~circlesub.figures.ticks`: nice axis ticks and their labels;
- :mod:`~circlesub.figures.layout`: page style and every layout number (px);
- :mod:`~circlesub.figures.panels`: the plot and compare figures (page px);
- :mod:`~circlesub.figures.curvature_comb`: the curvature comb's geometry (data units);
- :mod:`~circlesub.figures.decorate`: refine's SVG with the comb and the input
  polygon (data units, strokes as fractions of the drawing's diagonal).
"""

from circlesub.figures.curvature_comb import Comb, auto_comb_scale, comb
from circlesub.figures.decorate import refine_figure
from circlesub.figures.layout import PALETTE, text_width
from circlesub.figures.panels import Panel, compare_figure, input_marks, kappa_range, plot_figure
from circlesub.figures.paths import control_polygons
from circlesub.figures.ticks import Ticks, nice_step, ticks, ticks_every, times_ten

__all__ = [
    "PALETTE",
    "Comb",
    "Panel",
    "Ticks",
    "auto_comb_scale",
    "comb",
    "compare_figure",
    "control_polygons",
    "input_marks",
    "kappa_range",
    "nice_step",
    "plot_figure",
    "refine_figure",
    "text_width",
    "ticks",
    "ticks_every",
    "times_ten",
]
