"""The tuning constants of the stroke fit, in one frozen object."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Parameters:
    """How :func:`circlesub.schemes.fit.smooth_strokes` fits (distances in tolerances
    ``T`` unless said otherwise).

    Corners (:func:`.segmentation.corners`): a point where the stroke turns by more than
    ``corner_angle`` degrees over a window ``corner_window`` T long (at least
    ``corner_spacings`` point spacings) on both sides, and over twice that.

    Straight runs (:func:`.segmentation.lines`): windows ``line_window`` T long (at least
    ``line_spacings`` spacings) spreading about their line by at most ``line_spread``
    times the stroke's jitter, with no bend; every point within ``line_share`` T of
    the run's line; shortened by ``line_trim`` T where they meet a curve (a curve's end
    then slides along the line by up to that much); a whole run (less ``line_trim`` T
    at a corner) whose quarters bend beyond the jitter and by more than ``line_bow`` T
    is no line (on make bench-families, parabolas' arms at sigma 0.3 had been lines 2.5
    sigma off the truth; without the ``line_bow`` floor, 2 of 192 corpus icons lost a
    line along a straight edge to cubics, for bends of a few hundredths of T).

    Curves (:mod:`.driver`): at first a segment per ``turn`` turns of the stroke (at
    most one per ``min_points`` points); arms within ``[arm_min, arm_max]`` chords; a
    segment misfits where a moving mean of its signed residuals over ``windows`` points
    exceeds ``misfit_z`` standard errors of the jitter (and ``misfit_floor`` T);
    points beyond ``aim`` T are held at ``hold_at`` T with weight ``hold_weight``, up
    to ``holds`` times; a merged segment may miss the promise by ``merge_slack`` T
    before the holds; pieces of at least twice ``chunk`` points and ``chunk_length`` T
    are fitted in chunks, each cut held on the local regression where that lies within
    ``cut_reach`` T of the cut's data point (on the hidden families of make
    bench-families, 0.5 left 70 of 260 fits beyond 1.5 sigma of their truth, 0.75 and
    0.9 left 65, with 15 segments fewer).
    """

    corner_angle: float = 60.0
    corner_window: float = 3.0
    corner_spacings: float = 2.0
    line_window: float = 30.0
    line_spacings: float = 12.0
    line_spread: float = 1.3
    line_share: float = 0.985
    line_trim: float = 3.0
    line_bow: float = 0.1
    turn: float = 0.25
    min_points: int = 4
    arm_min: float = 0.05
    arm_max: float = 0.9
    windows: tuple[int, ...] = (4, 12, 36)
    misfit_z: float = 4.0
    misfit_floor: float = 0.1
    aim: float = 0.999
    hold_at: float = 0.97
    hold_weight: float = 1e3
    holds: int = 6
    merge_slack: float = 1.1
    rough: float = 2.0
    rounds: int = 24
    chunk: int = 150
    chunk_length: float = 100.0
    cut_reach: float = 0.75
