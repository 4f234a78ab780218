"""Corners kept on request (``--corner-angle DEG``, ``corner_angle:`` in the config).

Every vertex where the polyline turns by more than DEG degrees (the angle between the
incoming and the outgoing edge; 0 = straight on, 180 = back) is a corner: the polyline
is split there into pieces that share the corner point, each piece is refined on its own
with its end conditions, and the refined pieces are joined again. Open ends are kept
exactly by every scheme, so a square stays a square with refined (straight) sides and a
rounded shape keeps its sharp vertices. A closed polyline with corners is joined as a
closed polyline that starts at its first corner.

Consecutive repeated points are dropped before the angles are taken (a zero-length edge
has no direction), as the core's gate would drop them.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from circlesub.model import Document, Polyline
from circlesub.records import record, replace
from circlesub.schemes import numerics

if TYPE_CHECKING:
    from circlesub.pipeline import Prepared, Result


@record(frozen=True)
class Join:
    """Original polyline -> pieces ``[first, stop)`` of the split document."""

    first: int
    stop: int
    closed: bool
    split: bool


def corner_indices(points: NDArray[np.float64], closed: bool, degrees: float) -> NDArray[np.intp]:
    """Indices of the vertices turning more than ``degrees`` (no repeated points).

    Open: interior vertices only; closed: every vertex, the edge from the last point back
    to the first included.
    """
    n = len(points)
    if n < 3:
        return np.zeros(0, dtype=np.intp)
    edges = np.diff(points, axis=0, append=points[:1]) if closed else np.diff(points, axis=0)
    incoming = np.roll(edges, 1, axis=0) if closed else edges[:-1]
    outgoing = edges if closed else edges[1:]
    dot = (incoming * outgoing).sum(axis=1)
    if points.shape[1] == 2:
        cross = np.abs(incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0])
    else:
        cross = numerics.norm(np.cross(incoming, outgoing))
    turn = 360.0 * numerics.atan2_turns(cross, dot)
    found = np.flatnonzero(turn > degrees)
    return found if closed else found + 1


def split(
    document: Document, closed: list[bool], degrees: float
) -> tuple[Document, list[bool], list[Join]]:
    """The document with every polyline cut at its corners, and how to join it again."""
    pieces: list[Polyline] = []
    piece_closed: list[bool] = []
    joins: list[Join] = []
    for poly, c in zip(document.polylines, closed, strict=True):
        pts = poly.points
        keep = np.ones(len(pts), dtype=bool)
        if len(pts) > 1:
            keep[1:] = (pts[1:] != pts[:-1]).any(axis=1)
        if c and keep.sum() > 1 and np.array_equal(pts[keep][0], pts[keep][-1]):
            keep[np.flatnonzero(keep)[-1]] = False  # the closing repeat
        corners = corner_indices(pts[keep], c, degrees) if pts.ndim == 2 else np.zeros(0, np.intp)
        first = len(pieces)
        if len(corners) == 0:
            pieces.append(poly)
            piece_closed.append(c)
            joins.append(Join(first, first + 1, c, False))
            continue
        index = np.flatnonzero(keep)
        cuts = corners.tolist()
        if c:  # corner to corner, the last piece wrapping round to the first corner
            m = len(index)
            spans = [
                np.arange(a, (b if b > a else b + m) + 1) % m
                for a, b in zip(cuts, cuts[1:] + cuts[:1], strict=True)
            ]
        else:
            bounds = [0, *cuts, len(index) - 1]
            spans = [np.arange(a, b + 1) for a, b in itertools.pairwise(bounds)]
        for span in spans:
            rows = index[span]
            pieces.append(
                replace(
                    poly,
                    points=pts[rows],
                    closed=False,
                    normals=None if poly.normals is None else poly.normals[rows],
                    lines=None if poly.lines is None else poly.lines[rows],
                )
            )
            piece_closed.append(False)
        joins.append(Join(first, len(pieces), c, True))
    return replace(document, polylines=pieces), piece_closed, joins


def joined(
    points: NDArray[np.float64],
    offsets: NDArray[np.intp],
    is_input: NDArray[np.bool_],
    joins: list[Join],
) -> tuple[list[NDArray[np.float64]], list[bool], NDArray[np.bool_]]:
    """The refined pieces joined again: per original polyline its points and closedness,
    and ``is_input`` of the whole. A piece's first point (its previous piece's last, the
    corner) is dropped, and on a closed polyline the last (the first corner again)."""
    out: list[NDArray[np.float64]] = []
    closed: list[bool] = []
    marks: list[NDArray[np.bool_]] = []
    for join in joins:
        rows = [np.arange(offsets[k], offsets[k + 1]) for k in range(join.first, join.stop)]
        if join.split:
            rows = [rows[0]] + [r[1:] for r in rows[1:]]
            if join.closed:
                rows[-1] = rows[-1][:-1]
        index = np.concatenate(rows) if rows else np.zeros(0, dtype=np.intp)
        out.append(points[index])
        closed.append(join.closed)
        marks.append(is_input[index] | _corner_marks(rows, join))
    flags = np.concatenate(marks) if marks else np.zeros(0, dtype=bool)
    return out, closed, flags


def _corner_marks(rows: list[NDArray[np.intp]], join: Join) -> NDArray[np.bool_]:
    """True at the corners (input points), whatever the scheme marks there."""
    mark = np.zeros(sum(len(r) for r in rows), dtype=bool)
    if join.split:
        starts = np.cumsum([0] + [len(r) for r in rows[:-1]])
        mark[starts] = True
    return mark


def unsplit(result: Result, p: Prepared) -> Result:
    """With ``--corner-angle``, the refined pieces joined into the document's polylines."""
    from circlesub.pipeline import Result
    from circlesub.schemes import Batch, arc_length_and_curvature

    if p.joins is None or p.whole is None:
        return result
    refined = result.refined
    points, closed, is_input = joined(
        refined.points, refined.offsets, result.refined.is_input, p.joins
    )
    batch = Batch.from_polylines(points, closed)
    s, kappa = arc_length_and_curvature(batch)
    firsts = [j.first for j in p.joins]
    spans = [range(j.first, j.stop) for j in p.joins]
    return Result(
        replace(
            refined,
            batch=batch,
            is_input=is_input,
            ids=[poly.id for poly in p.whole.polylines],
            styles=[poly.style for poly in p.whole.polylines],
            notes=[next((refined.notes[k] for k in r if refined.notes[k]), "") for r in spans],
        ),
        s,
        kappa,
        depths=[max(result.depths[k] for k in r) for r in spans],
        removed=[result.removed[k] for k in firsts],
        tolerance=result.tolerance[firsts],
        crosses=np.array([bool(result.crosses[list(r)].any()) for r in spans], dtype=bool),
    )
