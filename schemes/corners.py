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

Drawn shapes (``drawing`` given: the page's diagonal) keep their straight edges too: an
edge :data:`LONG` times longer than the shorter of its neighbours, or longer than
:data:`LONG_SHARE` of the page, is a line of the drawing, not a sample of a curve, so
both its ends are corners, whatever the turn there (a flag's diagonal band meets its
border at 27 degrees, a box's flap turns by 25: refined with their neighbours, they
bowed into arcs). And an edge shorter than :data:`TINY` of the page (an editor's
0.001-long closing segment in a 24-unit icon) is no edge: its end point is dropped like
a repeat, so that its arbitrary direction does not hide a corner.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from circlesub.schemes import numerics

#: An edge this many times longer than its shorter neighbour is a straight line of the
#: drawing (its ends are corners).
LONG = 4.0
#: So is an edge longer than this share of the drawing's size (its page's diagonal).
LONG_SHARE = 0.05
#: An edge shorter than this share of the drawing's size is not an edge: a hundredth of
#: a pixel at 96 pixels.
TINY = 1e-4


@dataclass(frozen=True)
class Join:
    """Original polyline -> pieces ``[first, stop)`` of the split document; ``lines``:
    per piece, whether it is one straight edge of a drawing, joined again as its two
    ends (its refined points are that edge's, only more of them)."""

    first: int
    stop: int
    closed: bool
    split: bool
    lines: tuple[bool, ...] = ()


def turn_degrees(
    incoming: NDArray[np.float64], outgoing: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Degrees from each edge ``incoming`` to the edge ``outgoing`` after it (rows, 2-d
    or 3-d): 0 straight on, 180 back; from their cross and dot products, accurate
    for small and large turns alike."""
    dot = numerics.dot(incoming, outgoing)
    if incoming.shape[1] == 2:
        cross = np.abs(incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0])
    else:
        cross = numerics.norm(np.cross(incoming, outgoing))
    return 360.0 * numerics.atan2_turns(cross, dot)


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
    found = np.flatnonzero(turn_degrees(incoming, outgoing) > degrees)
    return found if closed else found + 1


def split_at_corners(
    points: NDArray[np.float64], closed: bool, degrees: float, drawing: float | None = None
) -> list[NDArray[np.intp]] | None:
    """The rows of ``points`` of each piece it is cut into at its corners (sharing the
    corners); None where it has no corner.

    A closed polyline is cut corner to corner, its last piece wrapping round to the
    first corner; consecutive repeats (and a closed polyline's closing repeat) are left
    out of the pieces. In a drawing (``drawing``: its size, the page's diagonal, in the
    units of ``points``), the ends of its long edges are corners too and its tiny edges
    are dropped (module docstring).
    """
    keep = np.ones(len(points), dtype=bool)
    tiny = 0.0 if drawing is None else TINY * drawing
    step = numerics.norm(np.diff(points, axis=0)) if len(points) > 1 else np.zeros(0)
    if len(points) > 1:
        keep[1:] = step > tiny
    if closed and keep.sum() > 1:
        kept = points[keep]
        if float(numerics.norm(kept[-1] - kept[0])) <= tiny:
            keep[np.flatnonzero(keep)[-1]] = False  # the closing repeat
    elif not closed and len(points) > 1 and not keep[-1]:  # an open end stays where it is
        keep[-1] = True
        before = np.flatnonzero(keep[:-1])[-1]
        if before > 0:
            keep[before] = False
    corners = np.zeros(0, np.intp)
    if points.ndim == 2:
        corners = corner_indices(points[keep], closed, degrees)
        if drawing is not None:
            corners = np.union1d(corners, long_edge_ends(points[keep], closed, drawing))
    if len(corners) == 0:
        # One open piece without its tiny edges (more than repeats: those the core drops).
        distinct = 1 + int((step > 0).sum())
        dropped = tiny > 0 and int(keep.sum()) < distinct
        return [np.flatnonzero(keep)] if dropped and not closed else None
    index = np.flatnonzero(keep)
    cuts = corners.tolist()
    if closed:  # corner to corner, the last piece wrapping round to the first corner
        m = len(index)
        spans = [
            np.arange(a, (b if b > a else b + m) + 1) % m
            for a, b in zip(cuts, cuts[1:] + cuts[:1], strict=True)
        ]
    else:
        bounds = [0, *cuts, len(index) - 1]
        spans = [np.arange(a, b + 1) for a, b in itertools.pairwise(bounds)]
    return [index[span] for span in spans]


def long_edge_ends(points: NDArray[np.float64], closed: bool, size: float) -> NDArray[np.intp]:
    """Indices of the interior vertices (open) or of all vertices (closed) that end an
    edge :data:`LONG` times longer than its shorter neighbour, or longer than
    :data:`LONG_SHARE` of ``size``."""
    n = len(points)
    if n < 3:
        return np.zeros(0, dtype=np.intp)
    edges = np.diff(points, axis=0, append=points[:1]) if closed else np.diff(points, axis=0)
    length = numerics.norm(edges)
    if closed:
        shorter = np.minimum(np.roll(length, 1), np.roll(length, -1))
    else:  # an end edge has one neighbour
        before = np.r_[np.inf, length[:-1]]
        after = np.r_[length[1:], np.inf]
        shorter = np.minimum(before, after)
    long = (length > LONG * shorter) | (length > LONG_SHARE * size)
    ends = np.flatnonzero(long)
    found = np.union1d(ends, (ends + 1) % n if closed else ends + 1)
    return found if closed else found[(found > 0) & (found < n - 1)]


def join_pieces(
    points: NDArray[np.float64],
    offsets: NDArray[np.intp],
    is_input: NDArray[np.bool_],
    joins: list[Join],
) -> tuple[list[NDArray[np.float64]], list[bool], NDArray[np.bool_]]:
    """The refined pieces joined again: per original polyline its points and closedness,
    and ``is_input`` of the whole. A piece's first point (its previous piece's last, the
    corner) is dropped, and on a closed polyline the last (the first corner again); a
    piece that is a line (:attr:`Join.lines`) keeps only its ends."""
    out: list[NDArray[np.float64]] = []
    closed: list[bool] = []
    marks: list[NDArray[np.bool_]] = []
    for join in joins:
        rows = [np.arange(offsets[k], offsets[k + 1]) for k in range(join.first, join.stop)]
        if join.lines:
            rows = [r[[0, -1]] if line else r for r, line in zip(rows, join.lines, strict=True)]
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
        # A closed polyline's last piece, a line left as its two corners, keeps no row.
        mark[starts[starts < len(mark)]] = True
    return mark
