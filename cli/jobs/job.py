"""What a job is asked for and what it makes: :class:`Job` (the command line's
request, beside the config) and :class:`Result` (one document refined)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from circlesub.model import Refined

FORMATS = ("svg", "csv", "json", "dxf", "geojson")
STDIO = "-"


@dataclass
class Job:
    """What the command line asked for, beside the config."""

    inputs: list[str]
    output: str = STDIO
    curvature: str | None = None
    input_format: str | None = None
    output_format: str | None = None
    flatten_curves: bool = False
    quiet: bool = False
    verbose: bool = False
    comb: bool = False  # SVG output: draw the curvature comb (circlesub.figures)
    comb_scale: float | None = None
    comb_side: str = "outside"
    show_input: bool = False  # SVG output: draw the input control polygon and points
    jobs: int = 1  # processes to share the inputs among (circlesub.jobs.workers); 0: one per core
    check: bool = False  # --check: compare the outputs with the files there, write nothing
    diff: bool = False  # --diff: --check, and a unified diff of each change on stdout
    report: str | None = None  # --report jsonl: one JSON line per input on stderr (reporter)


@dataclass(frozen=True, eq=False)
class Result:
    """One document refined: the polylines and their curvature table columns.

    Attributes
    ----------
    refined : Refined
    s, kappa : (N,) float
        Arc length and curvature at every refined point.
    depths : list of int
        Per polyline, the depth applied (the one reached, for ``depth: auto``).
    removed : list of int or None
        Per polyline, points removed by ``simplify`` (None where it was not asked for).
    tolerance : (m,) float
        Per polyline, the tolerance (NaN where none), for ``path_style: cubic``.
    crosses : (m,) bool
        Per polyline, whether the refined curve crosses itself.
    moved : (m,) float or None
        Per polyline, for ``depth: auto``, the largest move of the step not taken (NaN
        for a fixed depth); None: not measured.
    """

    refined: Refined
    s: np.ndarray
    kappa: np.ndarray
    depths: list[int]
    removed: list[int | None]
    tolerance: np.ndarray
    crosses: np.ndarray
    moved: np.ndarray | None = None
