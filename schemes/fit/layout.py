"""A stroke's layout: its corners, its straight runs and the curve pieces between them.

Corners and lines are decided for all the strokes of a drawing at once
(:mod:`.segmentation`); each stroke becomes a list of :class:`Item`: lines, curves
(runs of points that the cubic fit will take) and corners, in order along the stroke.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np
from numpy.typing import NDArray

from circlesub.schemes.fit import segmentation
from circlesub.schemes.fit.local import Strokes
from circlesub.schemes.fit.parameters import Parameters
from circlesub.schemes.fit.ragged import FloatArray, IntArray
from circlesub.schemes.numerics import cos_sin_degrees, segment_distance, unit

LINE, CURVE, CORNER = "line", "curve", "corner"


@dataclass
class Item:
    """One item of a stroke's layout.

    Attributes
    ----------
    kind : {"line", "curve", "corner"}
    points : (n, 2) float
        A line's or a curve's points (a corner: its place, as one point).
    start, end : (2,) float
        A line's ends (a corner: its place, twice).
    corner_before : bool
        A line that starts where two lines were extended to meet.
    claimed : (n,) bool or None
        A line's points that a curve beside it fits too (and measures).
    """

    kind: str
    points: FloatArray
    start: FloatArray
    end: FloatArray
    corner_before: bool = False
    claimed: NDArray[np.bool_] | None = None

    @staticmethod
    def corner(at: FloatArray) -> Item:
        return Item(CORNER, at[None].copy(), at.copy(), at.copy())


def layout(
    strokes: list[FloatArray],
    closed: list[bool],
    tol: FloatArray,
    sigma: FloatArray,
    params: Parameters,
) -> list[list[Item]]:
    """Per stroke, its items in order: corners cut it into pieces, lines are found in
    the pieces, the rest are curves. A closed stroke starts at its first corner, or
    with none at its first line (so that no curve runs across its seam), or with
    neither at its sharpest turn."""
    n = len(strokes)
    st = Strokes(strokes, closed, tol)
    found, _ = segmentation.corners(
        st, tol, params.corner_angle, params.corner_window, params.corner_spacings
    )
    bounds = np.searchsorted(st.owner[found], np.arange(n + 1))  # found is sorted
    cut = [found[bounds[k] : bounds[k + 1]] - st.first[k] for k in range(n)]
    uncut = [k for k in range(n) if closed[k] and not len(cut[k])]  # rings, no corner
    sharpest = dict(zip(uncut, _sharpest(strokes, uncut, tol, params.corner_window), strict=True))
    pieces, owner, ring, at_corner = [], [], [], []
    for k in range(n):
        p, c = strokes[k], cut[k]
        if closed[k]:
            start = int(c[0]) if len(c) else sharpest[k]
            p = np.roll(p, -start, axis=0)
            p = np.vstack([p, p[:1]])
            c = np.unique(np.concatenate([[0], (c - start) % (len(p) - 1), [len(p) - 1]]))
        else:
            c = np.unique(np.concatenate([[0], c, [len(p) - 1]]))
        for a, b in pairwise(c):
            pieces.append(p[a : b + 1])
            owner.append(k)
            ring.append(bool(closed[k]) and not len(cut[k]))
            if closed[k]:  # every end a corner, or a ring's seam
                at_corner.append((len(cut[k]) > 0, len(cut[k]) > 0))
            else:
                at_corner.append((a > 0, b < len(p) - 1))
    owner_a = np.array(owner, dtype=np.intp)
    lines = segmentation.lines(
        Strokes(pieces, [False] * len(pieces), tol[owner_a]),
        tol[owner_a],
        sigma[owner_a],
        params.line_window,
        params.line_spacings,
        params.line_spread,
        params.line_share,
        params.line_trim,
        params.line_bow,
        np.array(at_corner, dtype=bool).reshape(-1, 2),
        np.array(ring, dtype=bool),
    )
    # Each piece's lines, in index order: piece i's are by_piece[within[i] : within[i + 1]].
    by_piece = np.argsort(lines.stroke, kind="stable")
    within = np.searchsorted(lines.stroke[by_piece], np.arange(len(pieces) + 1))
    lines = _turn_rings_to_lines(pieces, ring, lines, by_piece, within)
    sequences = _sequences(pieces, owner_a, ring, lines, by_piece, within, n, closed)
    cos_limit = float(cos_sin_degrees(params.corner_angle)[0])
    for k in range(n):
        _meet_at_corners(sequences[k], bool(closed[k]), tol[k], params, cos_limit)
    return sequences


def _turn_rings_to_lines(
    pieces: list[FloatArray],
    ring: list[bool],
    lines: segmentation.Lines,
    by_piece: IntArray,
    within: IntArray,
) -> segmentation.Lines:
    """A closed stroke with lines but no corner turned to start at its first line; the
    lines keep their points at the new indices (found from the old seam, which lay in a
    curve, none runs across it). ``by_piece[within[i] : within[i + 1]]``: piece i's lines."""
    first, last = lines.first.copy(), lines.last.copy()
    base = np.concatenate([[0], np.cumsum([len(p) for p in pieces])])
    for i in np.unique(lines.stroke):
        if not ring[i]:
            continue
        mine = by_piece[within[i] : within[i + 1]]
        offset = int(lines.first[mine].min() - base[i])
        size = len(pieces[i]) - 1  # without the closing repeat
        body = np.roll(pieces[i][:-1], -offset, axis=0)
        pieces[i] = np.vstack([body, body[:1]])
        first[mine] = base[i] + (lines.first[mine] - base[i] - offset) % size
        last[mine] = base[i] + (lines.last[mine] - base[i] - offset) % size
    return lines._replace(first=first, last=last)


def _sharpest(
    strokes: list[FloatArray], which: list[int], tol: FloatArray, window: float
) -> list[int]:
    """Per closed stroke of ``which`` (3 points or more), the point where it turns most
    over ``window`` tolerances (the first such): the largest cross product of the unit
    tangents at a point and at the next, round the ring. All the strokes at once, each
    as if alone (one at a time, this was half the fit of 5,000 closed ellipses)."""
    if not which:
        return []
    scale = tol[which]
    st = Strokes([strokes[k] for k in which], [True] * len(which), scale)
    tan = st.tangents(window * scale)
    # A ring's rows: its points, then its start again; the next of its last is its start.
    repeat = np.zeros(len(st.points) + 1, dtype=bool)
    repeat[st.last] = True
    row = np.flatnonzero(~repeat[:-1])
    owner = st.owner[row]
    nxt = np.where(repeat[row + 1], st.first[owner], row + 1)
    cross = np.abs(tan[row, 0] * tan[nxt, 1] - tan[row, 1] * tan[nxt, 0])
    cross = np.where(np.isnan(cross), np.inf, cross)  # np.argmax's choice: the first NaN
    best = np.maximum.reduceat(cross, np.searchsorted(owner, np.arange(len(which))))
    at = np.flatnonzero(cross == best[owner])
    first = at[np.searchsorted(owner[at], np.arange(len(which)))]
    return (row[first] - st.first).tolist()


def _sequences(
    pieces: list[FloatArray],
    owner: np.ndarray,
    ring: list[bool],
    lines: segmentation.Lines,
    by_piece: IntArray,
    within: IntArray,
    n: int,
    closed: list[bool],
) -> list[list[Item]]:
    """Per stroke, its items: each piece's curves and lines, corners between pieces
    (and, for a closed stroke with corners, a corner at its start)."""
    base = np.concatenate([[0], np.cumsum([len(p) for p in pieces])])
    out: list[list[Item]] = [[] for _ in range(n)]
    for i, p in enumerate(pieces):
        seq = out[owner[i]]
        if seq or (closed[owner[i]] and not ring[i]):
            seq.append(Item.corner(p[0]))
        mine = by_piece[within[i] : within[i + 1]]
        mine = mine[np.argsort(lines.first[mine])]
        at = 0
        for j in mine:
            a, b = int(lines.first[j] - base[i]), int(lines.last[j] - base[i])
            if a > at:
                seq.append(Item(CURVE, p[at:a], p[at], p[a - 1]))
            seq.append(Item(LINE, p[a : b + 1], lines.start[j].copy(), lines.end[j].copy()))
            at = b + 1
        if ring[i] and not len(mine):
            seq.append(Item(CURVE, p[:-1], p[0], p[-2]))  # without the closing repeat
        elif at < len(p):
            seq.append(Item(CURVE, p[at:], p[at], p[-1]))
    return out


def _meet_at_corners(
    seq: list[Item], closed: bool, tol: float, params: Parameters, cos_limit: float
) -> None:
    """Two lines with only corners and short curves between them, all of whose points
    lie within the tolerance of the two lines extended to their intersection, meet
    there at a corner, when they turn by more than the corner angle there or a corner
    was found between them: sparse points at a corner (a chord across it) can hide it
    from the windows, or place it a point away from where the lines meet. ``cos_limit``:
    the cosine of the corner angle."""
    limit = params.line_share * tol
    at = [i for i, it in enumerate(seq) if it.kind == LINE]
    pairs = list(pairwise(at))
    if closed and at:
        pairs.append((at[-1], at[0] + len(seq)))
    drop: set[int] = set()
    for i1, i2 in pairs:
        l1, l2 = seq[i1], seq[i2 % len(seq)]
        between = [seq[j % len(seq)] for j in range(i1 + 1, i2)]
        if l1 is l2 or any(it.kind == LINE for it in between):
            continue
        d1, d2 = unit(l1.end - l1.start), unit(l2.end - l2.start)
        if _dot(d1, d2) > cos_limit and not any(it.kind == CORNER for it in between):
            continue
        x = _intersection(l1.start, d1, l2.start, d2)
        if x is None or _dot(x - l1.end, d1) < -limit or _dot(l2.start - x, d2) < -limit:
            continue  # parallel, or the lines meet behind their ends
        # The points between within the tolerance of the lines to x, and x within it of
        # the stroke (a sparse chord across the corner may pass far inside it).
        q = np.vstack([l1.points[-1:], *(it.points for it in between), l2.points[:1]])
        near = np.minimum(segment_distance(q, l1.end, x), segment_distance(q, x, l2.start))
        edges = segment_distance(np.broadcast_to(x, (len(q) - 1, 2)), q[:-1], q[1:])
        if near.max() > limit or (len(edges) and float(edges.min()) > limit):
            continue
        l1.end, l2.start = x.copy(), x.copy()
        l2.corner_before = True
        # The points between are l2's now: measured against it and l1 (across x).
        l2.points = np.vstack([*(it.points for it in between if it.kind == CURVE), l2.points])
        drop.update(j % len(seq) for j in range(i1 + 1, i2))
    if drop:
        seq[:] = [it for j, it in enumerate(seq) if j not in drop]


def _dot(a: FloatArray, b: FloatArray) -> float:
    return float(a[0] * b[0] + a[1] * b[1])


def _intersection(
    a: FloatArray, d1: FloatArray, b: FloatArray, d2: FloatArray
) -> FloatArray | None:
    """Where the line through ``a`` along ``d1`` meets the one through ``b`` along ``d2``
    (None: parallel)."""
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(den) < 1e-12:
        return None
    return a + ((b - a)[0] * d2[1] - (b - a)[1] * d2[0]) / den * d1
