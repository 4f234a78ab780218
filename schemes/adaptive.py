"""Depth by tolerance: refine each polyline until one more step would hardly move it.

:func:`refine_to_tolerance` steps a whole batch at once, measures for every polyline how
far the *next* step would move it (:func:`step_deviation`), freezes the polylines that
meet the tolerance (:meth:`Batch.select`) and goes on with the rest. Nothing loops
over points or polylines; the loop is over levels.

What "move" means
-----------------
- Interpolating schemes keep every old point, so a step only inserts one point per
  span: the move is the distance of each new point from its span's chord (the segment
  between its two old neighbours). That bounds the distance of the new polyline from
  the old one both ways (a point of the chord is never farther from the two new edges
  than the new point is from the chord).
- Approximating schemes (the B-splines) move the old points too, and Chaikin's new
  points all lie *on* the old polyline, so "distance of the new points" would be 0.
  The equivalent used is the discrete Hausdorff distance between the polylines before
  and after the step: every new point's distance to the old polyline and every old
  point's distance to the new one. Subdivision is local, so each point's nearest
  segment is searched only among the few segments at the same parametric place
  (:data:`WINDOW` on either side); a nearer segment elsewhere could only make the true
  distance smaller, so the measure never understates it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from circlesub.schemes import numerics
from circlesub.schemes.batch import Batch, FloatArray, IntArray
from circlesub.schemes.ends import Ends
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.gate import validate
from circlesub.schemes.refine import EndSpec, resolve_ends, scale_back, scale_to_unit
from circlesub.schemes.registry import Scheme, get_scheme

#: Segments searched on either side of a point's parametric place (approximating schemes).
WINDOW = 2
#: Most steps taken when ``max_points`` does not stop the refinement first.
MAX_DEPTH = 24
#: A step that moves no point of a polyline (scaled into [-1, 1]) by more than this
#: moves it by rounding only (64 units in the last place of 1): further steps add
#: points but no shape, so the refinement stops there whatever the tolerance.
ROUNDING_MOVE = 64 * float(np.finfo(np.float64).eps)


@dataclass(frozen=True)
class Adaptive:
    """The result of :func:`refine_to_tolerance`.

    Attributes
    ----------
    batch : Batch
        The refined polylines, in input order.
    depths : (m,) int
        Steps taken for each polyline.
    deviation : (m,) float
        For polylines that met the tolerance, how far the next step would move them
        (<= tolerance). For the others, how far the last step taken moved them
        (``inf`` if no step could be taken), in input units.
    met : (m,) bool
        Whether the polyline met the tolerance; False where ``max_points``,
        ``max_depth`` or rounding stopped it first.
    rounding : (m,) bool
        Where a step moved the polyline by rounding only (:data:`ROUNDING_MOVE`) while
        still above the tolerance: it stopped there, since no depth could meet it.
    """

    batch: Batch
    depths: IntArray
    deviation: FloatArray
    met: NDArray[np.bool_]
    rounding: NDArray[np.bool_]


def _per_polyline_max(values: FloatArray, offsets: IntArray) -> FloatArray:
    """Largest value of each polyline (every polyline has at least one point)."""
    if len(offsets) == 1:
        return np.zeros(0)
    return np.maximum.reduceat(values, offsets[:-1])


def _windowed_distance(points: Batch, to: Batch) -> FloatArray:
    """For each point of ``points``, distance to polyline ``to`` of the same index.

    Only the ``2 * WINDOW + 1`` segments of ``to`` around the point's parametric place
    are searched (the place of local index ``i`` of a polyline of ``L`` spans is
    ``i / L`` of the way along).
    """
    topo = points.topology
    seg = topo.seg
    local = np.arange(len(points.points)) - points.offsets[:-1][seg]
    closed = points.closed[seg]
    spans_from = np.where(closed, points.sizes[seg], points.sizes[seg] - 1)
    size_to = to.sizes[seg]
    spans_to = np.where(closed, size_to, size_to - 1)
    place = np.floor(local * spans_to / np.maximum(spans_from, 1)).astype(np.intp)
    j = place[:, None] + np.arange(-WINDOW, WINDOW + 1)[None, :]  # (N, w) candidate spans
    last = np.maximum(spans_to - 1, 0)[:, None]
    j = np.where(closed[:, None], j % np.maximum(spans_to, 1)[:, None], np.clip(j, 0, last))
    start = to.offsets[:-1][seg][:, None]
    a = start + j
    # The segment's far end wraps round on closed polylines; an open polyline of one
    # point (never after validation) would give a == b, a point distance.
    b = start + np.where(closed[:, None], (j + 1) % size_to[:, None], np.minimum(j + 1, last + 1))
    distance = numerics.segment_distance(points.points[:, None, :], to.points[a], to.points[b])
    return distance.min(axis=1)


def step_deviation(before: Batch, after: Batch, interpolating: bool) -> FloatArray:
    """How far one step moved each polyline, whole-array.

    Parameters
    ----------
    before, after : Batch
        A batch and the same batch one step finer.
    interpolating : bool
        Whether the scheme keeps the old points (at even indices of ``after``).

    Returns
    -------
    (m,) float
        Interpolating: the largest distance of a new point from its span's chord.
        Otherwise: the windowed discrete Hausdorff distance between ``before`` and
        ``after`` (module docstring).
    """
    if before.count == 0:
        return np.zeros(0)
    if interpolating:
        topo = after.topology
        local = np.arange(len(after.points)) - after.offsets[:-1][topo.seg]
        # New points sit at odd local indices and always have both neighbours.
        new = np.flatnonzero(local % 2 == 1)
        distance = np.zeros(len(after.points))
        distance[new] = numerics.segment_distance(
            after.points[new], after.points[topo.prev[new]], after.points[topo.nxt[new]]
        )
        return _per_polyline_max(distance, after.offsets)
    forward = _per_polyline_max(_windowed_distance(after, before), after.offsets)
    backward = _per_polyline_max(_windowed_distance(before, after), before.offsets)
    return np.maximum(forward, backward)


def _concat(pieces: list[Batch]) -> Batch:
    """The polylines of several batches end to end, in order."""
    sizes = np.concatenate([p.sizes for p in pieces])
    offsets = np.zeros(len(sizes) + 1, dtype=np.intp)
    np.cumsum(sizes, out=offsets[1:])
    normals = None
    if all(p.normals is not None for p in pieces):
        normals = np.concatenate([p.normals for p in pieces])
    return Batch(
        np.concatenate([p.points for p in pieces]),
        offsets,
        np.concatenate([p.closed for p in pieces]),
        normals,
    )


def refine_to_tolerance(
    batch: Batch,
    scheme: str | Scheme,
    tolerance: ArrayLike,
    start: EndSpec = None,
    end: EndSpec = None,
    *,
    max_points: int | None = None,
    max_depth: int = MAX_DEPTH,
    **options: Any,
) -> Adaptive:
    """Refine each polyline until the next step would move it at most ``tolerance``.

    Parameters
    ----------
    batch : Batch
        The input polylines (validated here).
    scheme : str or Scheme
        A registered name (with ``options``) or a scheme instance.
    tolerance : float or (m,) float
        Largest move of the next step, in input units, > 0; one per polyline or one
        for all.
    start, end : end condition, or a sequence of them (one per polyline)
        As for :func:`circlesub.schemes.refine`.
    max_points : int, optional
        The points of every step computed (the output, and the trial step that
        measures it) stay within this many; polylines still above tolerance when the
        next step would pass it stop where they are, with ``met`` False.
    max_depth : int
        Most steps for any polyline.

    Returns
    -------
    Adaptive
        The refined batch, the depth reached and the measured move per polyline.

    Notes
    -----
    The move is measured on the scale-normalised copy the steps run on (each
    polyline scaled by a power of two, see :func:`circlesub.schemes.refine`), with the tolerance
    scaled alike, so a polyline reaching depth ``k`` gets exactly the points that
    ``refine(batch, scheme, k)`` gives it.
    """
    scheme = get_scheme(scheme, **options)
    batch = validate(batch, scheme)
    m = batch.count
    tol = np.broadcast_to(np.asarray(tolerance, dtype=np.float64), (m,))
    if not (np.isfinite(tol).all() and (tol > 0).all()):
        raise SchemeError("tolerance must be a finite number > 0")
    if isinstance(max_depth, bool) or not isinstance(max_depth, int) or max_depth < 0:
        raise SchemeError(f"max_depth must be a whole number >= 0, not {max_depth!r}")
    ends = Ends.build(resolve_ends(scheme, start, m), resolve_ends(scheme, end, m), m, batch.dim)
    depths = np.zeros(m, dtype=np.intp)
    deviation = np.full(m, np.inf)
    met = np.zeros(m, dtype=bool)
    rounding = np.zeros(m, dtype=bool)
    if m == 0:
        return Adaptive(batch, depths, deviation, met, met.copy())
    work, ends, exponent = scale_to_unit(batch, ends)
    with np.errstate(over="ignore"):  # a tolerance beyond the float range: always met
        scaled_tol = np.ldexp(tol, -exponent)
    active = np.arange(m, dtype=np.intp)  # input index of each polyline of `work`
    pieces: list[Batch] = []
    order: list[IntArray] = []
    frozen = 0  # points of the frozen polylines
    for level in range(max_depth):
        trial = scheme.total_after(work.sizes, work.closed, 1)
        if max_points is not None and frozen + trial > max_points:
            break
        finer = scheme.step(work, ends)
        moved = step_deviation(work, finer, scheme.interpolating)
        with np.errstate(over="ignore"):
            deviation[active] = np.ldexp(moved, exponent[active])
        meets = moved <= scaled_tol[active]
        done = meets | (moved <= ROUNDING_MOVE)
        if done.any():
            keep = np.flatnonzero(done)
            pieces.append(work.select(keep))
            order.append(active[keep])
            frozen += int(pieces[-1].sizes.sum())
            met[active[keep]] = meets[keep]
            rounding[active[keep]] = ~meets[keep]
        rest = np.flatnonzero(~done)
        if not len(rest):
            active = rest
            break
        work, ends, active = finer.select(rest), ends.select(rest), active[rest]
        depths[active] = level + 1
    if len(active):
        pieces.append(work)
        order.append(active)
    merged = _concat(pieces)
    inverse = np.empty(m, dtype=np.intp)
    inverse[np.concatenate(order)] = np.arange(m)
    return Adaptive(scale_back(merged.select(inverse), exponent), depths, deviation, met, rounding)
