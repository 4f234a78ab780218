"""Fit few lines and cubic Béziers to hand-drawn strokes, within a tolerance both ways.

:func:`smooth_strokes` is the entry point; :class:`Parameters` holds its tuning.
"""

from circlesub.schemes.fit.parameters import Parameters
from circlesub.schemes.fit.stroke import (
    Path,
    Smoothed,
    sample_paths,
    smooth_stroke,
    smooth_strokes,
)

__all__ = ["Parameters", "Path", "Smoothed", "sample_paths", "smooth_stroke", "smooth_strokes"]
