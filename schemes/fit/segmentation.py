"""Where a stroke turns sharply (corners) and where it runs straight (lines).

Both are decided from window means along the stroke (:class:`.local.Strokes`), for all
the points of all the strokes of a drawing at once.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from circlesub.schemes.corners import turn_degrees
from circlesub.schemes.fit.local import Strokes
from circlesub.schemes.fit.ragged import FloatArray, IntArray, Runs, dot2, restarted_cumsum, runs
from circlesub.schemes.numerics import acos_turns, unit


class Lines(NamedTuple):
    """Straight runs: points ``first..last`` of stroke ``stroke``, on the line from
    ``start`` to ``end``."""

    stroke: IntArray
    first: IntArray
    last: IntArray
    start: FloatArray
    end: FloatArray


def corners(
    st: Strokes, tolerance: FloatArray, angle: float, window: float, spacings: float
) -> tuple[IntArray, FloatArray]:
    """The points where each stroke turns by more than ``angle`` degrees, and their turns.

    At every point the direction over a window before it and after it (``window``
    tolerances long, at least ``spacings`` median point spacings, and twice that; the
    points at the window's ends averaged over a sixth of it, which quietens the
    jitter); a corner is the point of largest turn in each run of points that turn by
    more than ``angle`` in both windows, and of corners within a window of each other
    only the sharper stays (the jitter split one turn in two). A vertex between two
    edges longer than the window (an editor's polygon, not a pen's samples) turns by its
    own angle. On a closed stroke the window is at most the length over which a round
    loop turns by half the corner angle, so that a small loop is not all corners.
    """
    s, owner = st.s, st.owner
    spacing = _median_spacing(st)
    w = np.maximum(window * tolerance, spacings * spacing)
    w = np.where(st.closed, np.minimum(w, st.length * angle / 720.0), w)[owner]
    here = st.mean_around(owner, s, w / 6)
    turn = np.full(len(s), np.inf)
    for reach in (1.0, 2.0):
        before = st.mean_around(owner, s - reach * w, w / 6)
        after = st.mean_around(owner, s + reach * w, w / 6)
        a, b = unit(here - before), unit(after - here)
        turn = np.minimum(turn, 360.0 * acos_turns(dot2(a, b)))
    open_ = ~st.closed[owner]
    turn[open_ & ((s < w) | (s > st.length[owner] - w))] = 0.0  # the window must fit
    turn = np.maximum(turn, _vertex_turns(st, window * tolerance[owner]))
    turn[st.first[~st.closed]] = turn[st.last[~st.closed]] = 0.0
    turn[st.last[st.closed]] = 0.0  # the repeat of the first point
    sharp = turn > angle
    if not sharp.any():
        return np.zeros(0, dtype=np.intp), np.zeros(0)
    # Runs of sharp points; the sharpest of each (a run wraps round a closed stroke's seam).
    idx = np.flatnonzero(sharp)
    apart = (s[idx[1:]] - s[idx[:-1]] > w[idx[1:]]) | (owner[idx[1:]] != owner[idx[:-1]])
    new = np.concatenate([[True], (np.diff(idx) > 1) | apart])  # a polygon's vertices: each
    run = np.cumsum(new) - 1
    ring = st.closed[owner[idx]]
    at_first = idx == st.first[owner[idx]]
    at_last = idx == st.last[owner[idx]] - 1
    head = np.flatnonzero(ring & at_first)
    for h in head:  # a few closed strokes: a run at the seam joins the run before it
        tail = np.flatnonzero((owner[idx] == owner[idx[h]]) & at_last)
        if len(tail) and st.length[owner[idx[h]]] - s[idx[tail[0]]] <= w[idx[h]]:
            run[run == run[tail[0]]] = run[h]
    order = np.lexsort((-turn[idx], run))
    first_of_run = np.concatenate([[True], run[order][1:] != run[order][:-1]])
    found = idx[order][first_of_run]
    found = np.sort(found)
    # Of corners within a window of each other, the sharper.
    keep = np.ones(len(found), dtype=bool)
    for _ in range(3):  # a chain of close corners settles in a few passes
        cand = found[keep]
        if len(cand) < 2:
            break
        o, sc, tc = owner[cand], s[cand], turn[cand]
        same = o[1:] == o[:-1]
        near = same & (sc[1:] - sc[:-1] < w[cand][1:])
        lose_left = near & (tc[:-1] < tc[1:])
        lose_right = near & ~lose_left
        drop = np.zeros(len(cand), dtype=bool)
        drop[:-1] |= lose_left
        drop[1:] |= lose_right
        if not drop.any():
            break
        keep[np.flatnonzero(keep)[drop]] = False
    found = found[keep]
    return found, turn[found]


def lines(
    st: Strokes,
    tolerance: FloatArray,
    sigma: FloatArray,
    window: float,
    spacings: float,
    spread: float,
    share: float,
    trim: float,
    bow: float,
    corner: np.ndarray,
    seam: np.ndarray | None = None,
) -> Lines:
    """Straight runs of open strokes (pieces between corners): windows ``window``
    tolerances long (at least ``spacings`` point spacings) whose points spread about
    their total-least-squares line by at most ``spread`` times the stroke's jitter and
    show no bend (:func:`_bend`), merged where they overlap; cut where a point lies
    farther than ``share`` tolerances from the run's line; shortened by ``trim``
    tolerances where they meet a curve (the test stops only once the bend shows above
    the jitter, past the tangent point); a final run that bends as a whole beyond the
    jitter and by more than ``bow`` tolerances (but for ``trim`` at an end that
    ``corner`` (per piece: start, end) says is a corner) is no line.
    A piece's ends are corners or a stroke's ends, where nothing is trimmed, unless
    ``seam`` (per piece) says they are the seam of a closed stroke cut open, within a
    curve."""
    s, owner, p = st.s, st.owner, st.points
    sig = np.maximum(sigma, 0.02 * tolerance)[owner]
    length = np.maximum(window * tolerance, spacings * _median_spacing(st))[owner]
    lo_s, hi_s = s - length / 2, s + length / 2
    inside = (lo_s >= 0) & (hi_s <= st.length[owner]) & ~st.closed[owner]
    mom = _Moments(st)
    i0 = np.minimum(st.index_at(owner, lo_s, side="left"), st.last[owner])
    i1 = np.maximum(st.index_at(owner, hi_s, side="right"), i0 + 1)
    count, spread_rms, _, _ = mom.line(i0, i1)
    bend, limit = _bend(mom, i0, i1, sig)
    # The window's two ends, as drawn (means by arc length: sparse samples past a
    # corner weigh what they cover), near its line.
    _, _, centre, direction = mom.line(i0, i1)
    ends_off = np.zeros(len(s))
    for lo, hi in ((lo_s, lo_s + length / 8), (hi_s - length / 8, hi_s)):
        m = st.window_mean(owner, lo, hi) - centre
        ends_off = np.maximum(
            ends_off, np.abs(m[:, 0] * direction[:, 1] - m[:, 1] * direction[:, 0])
        )
    straight = inside & (count >= 8) & (spread_rms <= spread * sig) & (bend <= limit)
    straight &= ends_off <= share * tolerance[owner]
    # Runs of straight centres at least a quarter window long (one window that the
    # jitter made look straight is no line); each centre covers its window, and the
    # covered stretches are the runs.
    a, b = _stretches(straight, owner)
    solid = s[b] - s[a] >= length[a] / 4
    a, b = a[solid], b[solid]
    # Each run of straight centres covers from its first window's start to its last
    # window's end; two runs whose cover overlaps are one run when one line holds both,
    # else they are cut where their covers overlap, half way (a corner that the windows
    # did not see lies there).
    first, last = i0[a], i1[b] - 1
    limit_all = share * tolerance[owner]
    for _ in range(4):
        if len(first) < 2:
            break
        overlap = np.flatnonzero(
            (owner[first[1:]] == owner[first[:-1]]) & (first[1:] <= last[:-1])
        )
        if not len(overlap):
            break
        far = _far_from_held_lines(
            p, first[overlap], last[overlap + 1], limit_all, np.zeros(len(s), dtype=bool)
        )
        one = np.array([not far[first[k] : last[k + 1] + 1].any() for k in overlap], dtype=bool)
        mid = (first[overlap + 1] + last[overlap]) // 2
        cut = overlap[~one]
        last[cut], first[cut + 1] = mid[~one], mid[~one] + 1
        join = overlap[one]
        join = join[np.concatenate([[True], np.diff(join) > 1])] if len(join) else join
        if not len(join):
            break
        last[join] = last[join + 1]
        keep = np.ones(len(first), dtype=bool)
        keep[join + 1] = False
        first, last = first[keep], last[keep]
    covered = np.zeros(len(s), dtype=bool)
    if len(first):
        covered[runs(first, last).index] = True
    # Runs cut apart stay apart: a boundary between two covers that touch.
    boundary = np.zeros(len(s), dtype=bool)
    boundary[first] = True
    far = _far_from_held_lines(
        p, first, last, share * tolerance[owner], np.zeros(len(s), dtype=bool)
    )
    first, last = _stretches(covered & ~far, owner, boundary)
    long_ = s[last] - s[first] >= length[first] / 3
    first, last = first[long_], last[long_]
    # Trimmed where they meet a curve: not at a stroke's (piece's) ends.
    by = trim * tolerance[owner[first]]
    st_first, st_last = st.first[owner[first]], st.last[owner[first]]
    cut_open = np.zeros(len(st.length), dtype=bool) if seam is None else np.asarray(seam)
    at_seam = cut_open[owner[first]]
    a, b = _inset(
        st, owner[first], first, last, by,
        ~(((first - st_first <= 2) | (s[first] < 3 * by)) & ~at_seam),
        ~(((st_last - last <= 2) | (st.length[owner[first]] - s[last] < 3 * by)) & ~at_seam),
    )  # fmt: skip
    keep = b - a >= 2
    a, b = a[keep], b[keep]
    # A run that stops a few points short of its piece's end reaches it (the windows
    # could not be centred there), if those points lie near its line.
    f0, l0 = st.first[owner[a]], st.last[owner[a]]
    _, _, c, d = mom.line(a, b + 1)
    for tip, near in (
        (f0, (a - f0 <= 3) & ~cut_open[owner[a]]),
        (l0, (l0 - b <= 3) & ~cut_open[owner[a]]),
    ):
        q = p[tip] - c
        off = np.abs(q[:, 0] * d[:, 1] - q[:, 1] * d[:, 0])
        reach = near & (off <= share * tolerance[owner[a]])
        if tip is f0:
            a = np.where(reach, f0, a)
        else:
            b = np.where(reach, l0, b)
    # The final lines hold every point of their runs within the share of the tolerance;
    # a point that none can reach cuts its run again.
    limit = share * tolerance[owner]
    for _ in range(3):
        member = np.zeros(len(s), dtype=bool)
        r = runs(a, b)
        member[r.index] = True
        far = _far_from_held_lines(p, a, b, limit, np.zeros(len(s), dtype=bool))
        if not far.any():
            break
        a, b = _stretches(member & ~far, owner)
        keep = (b - a >= 2) & (s[b] - s[a] >= length[a] / 3)
        a, b = a[keep], b[keep]
    a, b = _merge_collinear(p, s, owner, a, b, limit, length)
    # Every line keeps all its points within the limit, or it is no line.
    far = _far_from_held_lines(p, a, b, limit, np.zeros(len(s), dtype=bool))
    if len(a):
        bad = np.maximum.reduceat(far[runs(a, b).index].astype(np.int8), runs(a, b).start) > 0
        a, b = a[~bad], b[~bad]
    # And a whole run shows no bend either (the windows' test, on the run less ``trim`` T
    # at an end at a corner, which it may reach round): runs merged from straight
    # windows along a gentle arc stay within the limit but bow by up to it.
    inner_a, inner_b = _inset(
        st, owner[a], a, b, trim * tolerance[owner[a]],
        (a == st.first[owner[a]]) & corner[owner[a], 0],
        (b == st.last[owner[a]]) & corner[owner[a], 1],
    )  # fmt: skip
    bend, allowed = _bend(mom, inner_a, inner_b + 1, sig[a])
    flat = (bend <= allowed) | (bend <= bow * tolerance[owner[a]])
    a, b = a[flat], b[flat]
    c, d = _held_lines(p, a, b, limit)
    start = c + (dot2((p[a] - c), d))[:, None] * d
    end = c + (dot2((p[b] - c), d))[:, None] * d
    return Lines(owner[a], a, b, start, end)


def _inset(
    st: Strokes, stroke: IntArray, a: IntArray, b: IntArray, by: FloatArray,
    at_a: np.ndarray, at_b: np.ndarray,
) -> tuple[IntArray, IntArray]:  # fmt: skip
    """Runs of points ``a..b`` (of strokes ``stroke``) with their starts where ``at_a``
    and their ends where ``at_b`` moved ``by`` inwards along the stroke; a run that this
    would leave less than half its length stays as it was."""
    s = st.s
    ia = np.where(at_a, st.index_at(stroke, s[a] + by, side="left"), a)
    ib = np.where(at_b, st.index_at(stroke, s[b] - by, side="right") - 1, b)
    shrink = s[ib] - s[ia] < 0.5 * (s[b] - s[a])
    return np.where(shrink, a, ia), np.where(shrink, b, ib)


def _bend(
    mom: _Moments, i0: IntArray, i1: IntArray, sig: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """For point ranges ``i0 .. i1 - 1``: how far the means of their inner two quarters
    lie off the line through the means of their outer two, and how far the jitter
    ``sig`` explains (four standard errors of a quarter's mean). A straight range
    bends no more than that; an arc bends both inner quarters one way, an S through
    its inflection one each way."""
    quarter = (i1 - i0) // 4
    m1 = mom.mean(i0, i0 + quarter)
    chord = unit(mom.mean(i1 - quarter, i1) - m1)
    bend = np.zeros(len(i0))
    for lo, hi in ((i0 + quarter, i0 + 2 * quarter), (i0 + 2 * quarter, i1 - quarter)):
        off = mom.mean(lo, hi) - m1
        bend = np.maximum(bend, np.abs(off[:, 0] * chord[:, 1] - off[:, 1] * chord[:, 0]))
    return bend, 4.0 * sig / np.sqrt(np.maximum(quarter, 1))


def _held_lines(
    p: FloatArray, first: IntArray, last: IntArray, limit: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Per run ``first..last``, its total-least-squares line moved (its active set) so
    that points beyond ``limit`` come to it: each such point's stand-in just inside the
    limit on its side, weighted up, thrice."""
    r = runs(first, last)
    q = p[r.index]
    target, w = q.copy(), np.ones(len(q))
    lim = limit[r.index]
    c, d = _weighted_line(target, w, r)
    for _ in range(4):
        off = q - c[r.owner]
        across = off[:, 0] * d[r.owner, 1] - off[:, 1] * d[r.owner, 0]
        over = np.abs(across) > lim
        if not over.any():
            break
        normal = np.stack([d[r.owner, 1], -d[r.owner, 0]], 1)
        held = q - ((across - np.sign(across) * 0.997 * lim)[:, None]) * normal
        target = np.where(over[:, None], held, target)
        w = np.where(over, 1e4, w)
        c, d = _weighted_line(target, w, r)
    # Pointing from the run's first point towards its last.
    along = dot2((p[last] - p[first]), d)
    return c, np.where((along < 0)[:, None], -d, d)


def _merge_collinear(
    p: FloatArray, s: FloatArray, owner: IntArray, a: IntArray, b: IntArray, limit: FloatArray,
    length: FloatArray,
) -> tuple[IntArray, IntArray]:  # fmt: skip
    """Consecutive runs of one piece, less than a window apart, that one held
    line keeps within ``limit``: one run (the jitter, or a point beyond the limit that a
    shorter line could not reach, cut a side in two)."""
    for _ in range(4):
        if len(a) < 2:
            break
        pair = (owner[a[1:]] == owner[a[:-1]]) & (s[a[1:]] - s[b[:-1]] <= length[a[1:]])
        k = np.flatnonzero(pair)
        if not len(k):
            break
        k = k[_held(p, a[k], b[k + 1], limit)]
        if not len(k):
            break
        k = k[np.concatenate([[True], np.diff(k) > 1])]  # not two merges into one run
        b[k] = b[k + 1]
        keep = np.ones(len(a), dtype=bool)
        keep[k + 1] = False
        a, b = a[keep], b[keep]
    return a, b


def _held(p: FloatArray, first: IntArray, last: IntArray, limit: FloatArray) -> np.ndarray:
    """Per run (runs may overlap), whether its held line brings all its points within
    ``limit``."""
    c, d = _held_lines(p, first, last, limit)
    r = runs(first, last)
    q = p[r.index] - c[r.owner]
    across = q[:, 0] * d[r.owner, 1] - q[:, 1] * d[r.owner, 0]
    return r.max(np.abs(across) - limit[r.index]) <= 0


def _far_from_held_lines(
    p: FloatArray, first: IntArray, last: IntArray, limit: FloatArray, out: np.ndarray
) -> np.ndarray:
    """Mark the points of the runs that their held lines do not bring within ``limit``."""
    if not len(first):
        return out
    c, d = _held_lines(p, first, last, limit)
    r = runs(first, last)
    q = p[r.index] - c[r.owner]
    across = q[:, 0] * d[r.owner, 1] - q[:, 1] * d[r.owner, 0]
    out[r.index] = np.abs(across) > limit[r.index]
    return out


def _weighted_line(q: FloatArray, w: FloatArray, r: Runs) -> tuple[FloatArray, FloatArray]:
    """Per run, the weighted total-least-squares line: centroid and unit direction."""
    sw = r.sum(w)
    c = r.sum(q * w[:, None]) / sw[:, None]
    d = q - c[r.owner]
    sxx = r.sum(w * d[:, 0] * d[:, 0]) / sw
    sxy = r.sum(w * d[:, 0] * d[:, 1]) / sw
    syy = r.sum(w * d[:, 1] * d[:, 1]) / sw
    half = 0.5 * (sxx - syy)
    big = 0.5 * (sxx + syy) + np.sqrt(half * half + sxy * sxy)
    v = np.where(
        (sxx >= syy)[:, None], np.stack([big - syy, sxy], 1), np.stack([sxy, big - sxx], 1)
    )
    return c, unit(v)


class _Moments:
    """Prefix sums of the points' coordinates and their products, per stroke, about
    each stroke's first point (less cancellation), for window statistics."""

    def __init__(self, st: Strokes) -> None:
        p = st.points - st.points[st.first][st.owner]
        self.origin = st.points[st.first][st.owner]
        cols = [
            np.ones(len(p)),
            p[:, 0],
            p[:, 1],
            p[:, 0] * p[:, 0],
            p[:, 0] * p[:, 1],
            p[:, 1] * p[:, 1],
        ]
        self.cum = np.zeros((len(p) + 1, 6))  # cum[i + 1]: the stroke's sums to point i
        for j, col in enumerate(cols):
            self.cum[1:, j] = restarted_cumsum(col, st.first)
        self.st = st

    def sums(self, i0: IntArray, i1: IntArray) -> FloatArray:
        """Sums over the points ``i0 .. i1 - 1`` of one stroke (at least one point: the
        window of a place past a stroke's end is never read)."""
        n = len(self.cum) - 1
        i0 = np.minimum(i0, n - 1)
        i1 = np.minimum(np.maximum(i1, i0 + 1), n)
        start = self.st.first[self.st.owner[i0]]
        return self.cum[i1] - np.where((i0 > start)[:, None], self.cum[i0], 0.0)

    def mean(self, i0: IntArray, i1: IntArray) -> FloatArray:
        m = self.sums(i0, i1)
        return m[:, 1:3] / m[:, :1] + self.origin[np.minimum(i0, len(self.origin) - 1)]

    def line(
        self, i0: IntArray, i1: IntArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Count, RMS spread about the total-least-squares line, its centroid and unit
        direction (from the first point towards the last)."""
        m = self.sums(i0, np.maximum(i1, i0 + 1))
        n = m[:, 0]
        mx, my = m[:, 1] / n, m[:, 2] / n
        sxx = m[:, 3] / n - mx * mx
        sxy = m[:, 4] / n - mx * my
        syy = m[:, 5] / n - my * my
        half = 0.5 * (sxx - syy)
        root = np.sqrt(half * half + sxy * sxy)
        small = np.maximum(0.5 * (sxx + syy) - root, 0.0)
        big = 0.5 * (sxx + syy) + root
        d = np.where(
            (sxx >= syy)[:, None], np.stack([big - syy, sxy], 1), np.stack([sxy, big - sxx], 1)
        )
        d = unit(d)
        d[~(np.abs(d) > 0).any(axis=1)] = (1.0, 0.0)
        pts = self.st.points
        along = dot2((pts[np.maximum(i1 - 1, i0)] - pts[i0]), d)
        d = np.where((along < 0)[:, None], -d, d)
        centroid = np.stack([mx, my], 1) + self.origin[i0]
        return n, np.sqrt(small), centroid, d


def _stretches(
    mask: np.ndarray, owner: IntArray, boundary: np.ndarray | None = None
) -> tuple[IntArray, IntArray]:
    """First and last index of each maximal stretch of ``mask`` within one stroke (a new
    stretch also at every ``boundary``)."""
    idx = np.flatnonzero(mask)
    if not len(idx):
        return idx, idx
    new = np.concatenate([[True], (np.diff(idx) > 1) | (owner[idx[1:]] != owner[idx[:-1]])])
    if boundary is not None:
        new |= boundary[idx]
    starts = np.flatnonzero(new)
    ends = np.concatenate([starts[1:] - 1, [len(idx) - 1]])
    return idx[starts], idx[ends]


def _median_spacing(st: Strokes) -> FloatArray:
    """Per stroke, the median distance between consecutive points."""
    d = np.diff(st.s, prepend=0.0)
    d[st.first] = np.nan
    out = np.zeros(len(st.length))
    valid = np.isfinite(d)
    if not valid.any():
        return out
    o = st.owner[valid]
    v = d[valid]
    order = np.lexsort((v, o))
    counts = np.bincount(o, minlength=len(out))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    mid = starts + (counts - 1) // 2
    has = counts > 0
    out[has] = v[order][mid[has]]
    return out


def _vertex_turns(st: Strokes, longer_than: FloatArray) -> FloatArray:
    """Degrees each point turns between its two edges, where both are longer than
    ``longer_than`` (0 elsewhere and at open ends)."""
    p, n = st.points, len(st.points)
    out = np.zeros(n)
    if n < 3:
        return out
    i = np.arange(1, n - 1)
    inner = (st.owner[i - 1] == st.owner[i]) & (st.owner[i + 1] == st.owner[i])
    i = i[inner]
    out[i] = _turn(p[i] - p[i - 1], p[i + 1] - p[i], longer_than[i])
    # A closed stroke's first point: between its closing edge and its first edge.
    ring = np.flatnonzero(st.closed)
    if len(ring):
        f, last = st.first[ring], st.last[ring]
        ok = last - f >= 3
        f, last = f[ok], last[ok]
        out[f] = _turn(p[last] - p[last - 1], p[f + 1] - p[f], longer_than[f])
    return out


def _turn(before: FloatArray, after: FloatArray, longer_than: FloatArray) -> FloatArray:
    """Degrees from edge ``before`` to edge ``after``, where both are longer than
    ``longer_than`` (0 elsewhere)."""
    lb = np.sqrt(dot2(before, before))
    la = np.sqrt(dot2(after, after))
    long_ = (lb > longer_than) & (la > longer_than)
    return np.where(long_, turn_degrees(before, after), 0.0)


__all__ = ["Lines", "corners", "lines", "restarted_cumsum"]
