"""The curvature comb (porcupine) of refined polylines, in data units.

At every refined point with a defined curvature, a hair along the normal of length
``|kappa| * scale``; ``side="outside"`` puts the hairs on the side away from the centre
of curvature (the usual CAD convention: a convex arc grows its comb outwards),
``side="centre"`` towards it. The hairs' tips are joined by the comb's outline. The
automatic scale makes the hair at the 95th percentile of ``|kappa|``
:data:`COMB_FRACTION` of the drawing's diagonal (a percentile, not the maximum, so that
one sharp corner does not flatten the rest of the comb).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from circlesub.figures.paths import BoolArray, FloatArray, diagonal, normalised, runs
from circlesub.schemes import Batch, numerics

#: The automatic comb: the 95th-percentile hair is this fraction of the diagonal.
COMB_FRACTION = 0.1
COMB_PERCENTILE = 95.0


@dataclass(frozen=True)
class Comb:
    """The hairs of a curvature comb (in data units).

    Attributes
    ----------
    base, tip : (k, 2) float
        Each hair's foot (a refined point, x-y) and its tip.
    start, close : (k,) bool
        For the outline through the tips: where a run starts, where it closes (``Z``).
    scale : float
        Hair length per unit of curvature actually used.
    """

    base: FloatArray
    tip: FloatArray
    start: BoolArray
    close: BoolArray
    scale: float


def comb(
    lines: Batch, kappa: FloatArray, scale: float | None = None, side: str = "outside"
) -> Comb:
    """The curvature comb of refined polylines (see the module docstring).

    Parameters
    ----------
    lines : Batch
        The refined polylines, 2D or 3D (drawn as their x-y projection).
    kappa : (N,) float
        Their discrete curvature (signed in 2D; NaN where undefined: no hair).
    scale : float, optional
        Hair length per unit of curvature (data units squared); default automatic.
    side : {"outside", "centre"}
        Hairs away from the centre of curvature, or towards it.

    Returns
    -------
    Comb
    """
    from circlesub.schemes import Topology

    if side not in ("outside", "centre"):
        raise ValueError(f"side must be outside or centre, not {side!r}")
    p = lines.points
    n = len(p)
    topo = Topology.of(lines.offsets, lines.closed)
    index = np.arange(n)
    prev = np.where(topo.prev >= 0, topo.prev, index)
    nxt = np.where(topo.nxt >= 0, topo.nxt, index)
    q, _ = normalised(p)  # unit directions are scale-free: compute them in [-1, 1]
    if p.shape[1] == 2:
        tangent = numerics.unit(q[nxt] - q[prev])  # central difference; one-sided at open ends
        towards = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)  # left normal
        signed = kappa  # kappa > 0: the centre is on the left
    else:
        towards = numerics.unit(numerics.unit(q[nxt] - q) - numerics.unit(q - q[prev]))[
            :, :2
        ]  # to the centre
        signed = np.abs(kappa)
    keep = np.isfinite(kappa)
    sign = -1.0 if side == "outside" else 1.0
    if scale is None:
        scale = auto_comb_scale(p, kappa)
    with np.errstate(over="ignore", invalid="ignore"):
        hair = (sign * scale) * signed[:, None] * towards
    hair[~keep | ~np.isfinite(hair).all(axis=1)] = 0.0
    base = p[:, :2]
    tip = base + hair
    start = runs(keep, lines.topology.is_first)
    close = lines.topology.is_last & lines.closed[lines.topology.seg] & keep
    closed_all = np.bincount(lines.topology.seg[~keep], minlength=len(lines.closed)) == 0
    close &= closed_all[lines.topology.seg]  # close only a polyline whose every hair exists
    return Comb(base[keep], tip[keep], start[keep], close[keep], float(scale))


def auto_comb_scale(points: FloatArray, kappa: FloatArray) -> float:
    """The default comb scale: the 95th-percentile hair is 10 % of the diagonal."""
    size = diagonal(points)
    magnitude = np.abs(kappa[np.isfinite(kappa)])
    magnitude = magnitude[magnitude > 0]
    if not magnitude.size or size == 0:
        return 1.0
    typical = float(np.percentile(magnitude, COMB_PERCENTILE))
    with np.errstate(over="ignore"):
        scale = COMB_FRACTION * size / typical
    return scale if math.isfinite(scale) else float(np.finfo(np.float64).max)
