"""Strokes in, paths out: the fewest lines and cubics that keep to a stroke.

Each stroke is laid out in lines, corners and curve pieces (:mod:`.layout`); a curve
piece that is a circle within the tolerance becomes that circle (:func:`.circle.whole`);
every other curve piece of every stroke is fitted in one batch (:class:`.driver.Fitter`),
its ends held where it meets a line (direction; its end slides along the line) or a
corner (place). Long pieces are fitted in chunks of about ``Parameters.chunk`` points,
cut at data points held to the local regression's direction there, so that the fit's
time grows with the points, not with their square.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from circlesub.schemes.errors import SchemeError
from circlesub.schemes.fit import circle, driver
from circlesub.schemes.fit.layout import CORNER, CURVE, LINE, Item, layout
from circlesub.schemes.fit.local import Strokes
from circlesub.schemes.fit.parameters import Parameters
from circlesub.schemes.fit.ragged import FloatArray, IntArray, dot2
from circlesub.schemes.numerics import norm, segment_distance, unit


@dataclass(frozen=True)
class Path:
    """A fitted stroke: lines (``L``) and cubic Béziers (``C``) from ``start``.

    Attributes
    ----------
    start : (2,) float
    controls : (K, 3, 2) float
        Per segment: its two inner control points and its end (a line: its end, thrice).
    straight : (K,) bool
    closed : bool
        The path closes back to its start (SVG's ``Z``).
    corner : (K,) bool
        Whether a segment starts at a corner (no tangent continuity there).
    """

    start: FloatArray
    controls: FloatArray
    straight: NDArray[np.bool_]
    closed: bool
    corner: NDArray[np.bool_]

    def sample(self, count: int = 32) -> FloatArray:
        """Points along the path, ``count`` per segment after the start (a cubic at equal
        parameter steps, a line at equal steps along it)."""
        return sample_paths([self], count)[0]

    def scaled(self, factor: float, shift: FloatArray) -> Path:
        """The path scaled by ``factor`` about the origin, then moved by ``shift``."""
        return Path(
            self.start * factor + shift,
            self.controls * factor + shift,
            self.straight,
            self.closed,
            self.corner,
        )


@dataclass(frozen=True)
class Smoothed:
    """One stroke's fit.

    Attributes
    ----------
    path : Path
    deviation : float
        The largest distance of an input point from the path.
    stray : float
        The largest distance of the path from the stroke's polyline.
    """

    path: Path
    deviation: float
    stray: float


def sample_paths(paths: Sequence[Path], count: int = 32) -> list[FloatArray]:
    """:meth:`Path.sample` of every path, in one pass over all their segments."""
    if not paths:
        return []
    sizes = np.array([len(p.controls) for p in paths])
    controls = np.concatenate([p.controls for p in paths]).reshape(-1, 3, 2)
    straight = np.concatenate([p.straight for p in paths]).astype(bool)
    starts = np.array([p.start for p in paths], dtype=np.float64).reshape(-1, 2)
    p0 = _segment_starts(starts, controls, np.repeat(np.arange(len(paths)), sizes))
    t = np.linspace(0.0, 1.0, count + 1)[1:][None, :, None]
    s = 1.0 - t
    c1, c2, p3 = (controls[:, i, None] for i in range(3))
    pts = s * s * s * p0[:, None] + 3 * s * s * t * c1 + 3 * s * t * t * c2 + t * t * t * p3
    line = s * p0[:, None] + t * p3  # exactly p3 at t = 1
    pts = np.where(straight[:, None, None], line, pts).reshape(-1, 2)
    cut = np.cumsum(sizes * count)[:-1]
    return [
        np.vstack([start, part]) for start, part in zip(starts, np.split(pts, cut), strict=True)
    ]


def _segment_starts(start: FloatArray, controls: FloatArray, owner: IntArray) -> FloatArray:
    """Where each segment of concatenated paths (``owner``: its path, in order) begins:
    its path's ``start``, or the end of the segment before it."""
    p0 = np.empty((len(owner), 2))
    if len(owner):
        p0[1:] = controls[:-1, 2]
        first = np.flatnonzero(np.append(True, owner[1:] != owner[:-1]))
        p0[first] = start[owner[first]]
    return p0


#: The tuning that :func:`smooth_strokes` uses unless told otherwise.
DEFAULT = Parameters()
#: A tolerance below this share of a stroke's extent is below its coordinates' rounding.
TOLERANCE_FLOOR = 1e-10
#: A cubic whose inner control points lie this close to its chord (in tolerances) is
#: written as a line; the reported deviation grows by as much.
FLAT = 1e-9


def smooth_strokes(
    strokes: Sequence[ArrayLike],
    tolerance: ArrayLike,
    closed: list[bool] | bool = False,
    params: Parameters = DEFAULT,
) -> list[Smoothed]:
    """Fit each stroke with few lines and cubic Béziers that keep every input point
    within ``tolerance`` of the path and the path within it of the stroke's polyline.

    The promise is kept exactly, not on average: a segment that would break it is cut
    (as a last resort at data points, which lie on the curve). Within the promise the
    segments are the least-squares curve of the points, joined with G1 continuity
    except at corners; straight runs become lines and circles (or arcs of one) become
    that circle. The result does not depend on the other strokes of the call.

    Parameters
    ----------
    strokes : list of (n, 2) float
    tolerance : float or (m,) float
        In the strokes' units, for all strokes or per stroke.
    closed : bool or list of bool
        A closed stroke's last point joins its first (a repeat of it is dropped).
    params : Parameters
        The tuning constants.

    Returns
    -------
    list of Smoothed
        Per stroke, in order.

    Raises
    ------
    SchemeError
        Naming the stroke: not an (n, 2) array, no points, a coordinate not finite, a
        tolerance not a positive finite number or below the rounding of its coordinates.
    """
    m = len(strokes)
    shut = [bool(closed)] * m if np.ndim(closed) == 0 else [bool(c) for c in closed]  # type: ignore[union-attr]
    tol = np.asarray(tolerance, dtype=np.float64)
    if len(shut) != m or tol.ndim > 1 or tol.size not in (1, m):
        raise SchemeError(f"{m} strokes need one tolerance and closed flag, or one each")
    tol = np.broadcast_to(tol, (m,))
    points, moved, centre, exponent = _prepared(strokes, tol, shut)
    out: list[Smoothed | None] = [None] * m
    for k in np.flatnonzero(np.array([len(p) for p in points]) <= 2).tolist():
        p = points[k]
        end = p[-1]
        out[k] = Smoothed(
            Path(
                p[0].copy(),
                np.array([[end, end, end]]),
                np.array([True]),
                shut[k] and len(p) == 2,
                np.array([False]),
            ),
            0.0,
            0.0,
        )
    work = [k for k in range(m) if out[k] is None]
    scaled = [moved[k] for k in work]
    shift, power = centre[work], exponent[work]
    if work:
        # Scaled, a stroke lies in [-1, 1]^2: a tolerance beyond 4 promises nothing more
        # (a line between its ends keeps it), and a larger one may not be finite.
        with np.errstate(over="ignore"):
            t = np.minimum(np.ldexp(tol[work], -power), 4.0)
        b = _smooth(scaled, [shut[k] for k in work], t, params)
        owner = np.repeat(np.arange(len(work)), b.sizes)
        with np.errstate(over="ignore"):  # checked below
            start = np.ldexp(b.start, power[:, None]) + shift
            controls = np.ldexp(b.controls, power[owner, None, None]) + shift[owner, None]
            deviation, stray = np.ldexp(b.deviation, power), np.ldexp(b.stray, power)
        bad = np.array(~np.isfinite(start).all(axis=1), dtype=bool)
        bad[owner[~np.isfinite(controls).all(axis=(1, 2))]] = True
        if bad.any():
            raise SchemeError(
                "coordinates too large: the fitted curve's control points pass the largest float",
                polyline=work[int(np.argmax(bad))],
            )
        cut = np.cumsum(b.sizes)[:-1]
        parts = zip(
            start,
            np.split(controls, cut),
            np.split(b.straight, cut),
            np.split(b.corner, cut),
            deviation.tolist(),
            stray.tolist(),
            strict=True,
        )
        for k, (p0, ctl, line, sharp, d, s) in zip(work, parts, strict=True):
            out[k] = Smoothed(Path(p0, ctl, line, shut[k], sharp), d, s)
    return out  # type: ignore[return-value]


def smooth_stroke(
    points: ArrayLike, tolerance: float, closed: bool = False, params: Parameters = DEFAULT
) -> Smoothed:
    """:func:`smooth_strokes` of one stroke.

    Examples
    --------
    Two straight runs that meet at a right angle: two lines, the second at a corner.

    >>> import numpy as np
    >>> from circlesub.schemes import smooth_stroke
    >>> run = np.arange(41.0)
    >>> ell = np.vstack([np.column_stack([run, 0 * run]), np.column_stack([0 * run + 40, run])])
    >>> fit = smooth_stroke(ell, 0.5)
    >>> fit.path.straight.tolist(), fit.path.corner.tolist(), fit.deviation, fit.stray
    ([True, True], [False, True], 0.0, 0.0)
    """
    return smooth_strokes([points], tolerance, [closed], params)[0]


def _prepared(
    strokes: Sequence[ArrayLike], tol: FloatArray, closed: list[bool]
) -> tuple[list[FloatArray], list[FloatArray], FloatArray, IntArray]:
    """Every stroke as float points, repeats dropped (and a closed one's closing point);
    the same moved by the centre of its box and scaled by a power of two (exactly) to
    within [-1, 1]; and per stroke that centre and power. All strokes at once: one
    stroke at a time, this was a sixth of the fit of many small ones.

    Raises a SchemeError naming the first stroke that is not an (n, 2) array, has no
    points or a coordinate that is not finite, or whose tolerance is not a positive
    number or lies below the rounding of its coordinates."""
    arrays: list[FloatArray] = []
    for raw in strokes:
        p = np.asarray(raw, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or not len(p):
            break  # refused below, after the strokes before it
        arrays.append(p)
    m = len(arrays)
    if not m:
        if strokes:
            raise _refusal(0, strokes[0], 0.0, [], 0.0)
        return [], [], np.zeros((0, 2)), np.zeros(0, dtype=np.intp)
    sizes = np.array([len(p) for p in arrays], dtype=np.intp)
    pts = np.concatenate(arrays)
    owner = np.repeat(np.arange(m), sizes)
    first = np.cumsum(sizes) - sizes
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = (pts[1:] != pts[:-1]).any(axis=1)
    keep[first] = True
    kept = np.bincount(owner[keep], minlength=m)
    at = np.flatnonzero(keep)
    head, tail = at[np.cumsum(kept) - kept], at[np.cumsum(kept) - 1]
    shut = np.array(closed[:m], dtype=bool) & (kept > 1)
    shut &= (pts[tail] == pts[head]).all(axis=1)
    keep[tail[shut]] = False
    q, owner = pts[keep], owner[keep]
    start = np.cumsum(kept - shut) - (kept - shut)
    with np.errstate(invalid="ignore", over="ignore"):
        low, high = np.minimum.reduceat(q, start), np.maximum.reduceat(q, start)
        centre = low / 2 + high / 2  # no overflow at the float range's end
        extent = np.maximum.reduceat(np.abs(q - centre[owner]).max(axis=1), start)
        t = tol[:m]
        refused = [
            np.bincount(owner, ~np.isfinite(q).all(axis=1), minlength=m) > 0,
            ~(np.isfinite(t) & (t > 0)),
            t < TOLERANCE_FLOOR * extent,
        ]
    bad = np.logical_or.reduce(refused)
    if bad.any():
        k = int(np.argmax(bad))
        raise _refusal(k, strokes[k], float(tol[k]), [r[k] for r in refused], float(extent[k]))
    if m < len(strokes):
        raise _refusal(m, strokes[m], 0.0, [], 0.0)
    exponent = np.frexp(extent)[1].astype(np.intp)
    scaled = np.ldexp(q - centre[owner], -exponent[owner, None])
    return np.split(q, start[1:]), np.split(scaled, start[1:]), centre, exponent


def _refusal(
    k: int, raw: ArrayLike, tol: float, refused: list[bool], extent: float
) -> SchemeError:
    """Why :func:`_prepared` refuses stroke ``k`` (``refused``: its three later checks)."""
    p = np.asarray(raw, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        return SchemeError("a stroke is an (n, 2) array of points", k)
    if not len(p):
        return SchemeError("has no points", k, predicate=True)
    if refused[0]:
        return SchemeError(
            "has a coordinate that is not finite", k, rule=SchemeError.NOT_FINITE, predicate=True
        )
    if refused[1]:
        return SchemeError(f"tolerance must be a number > 0, not {tol:g}", k)
    return SchemeError(
        f"tolerance {tol:g} is below the rounding of its coordinates "
        f"(at least {TOLERANCE_FLOOR * extent:.3g} for this stroke)",
        k,
    )


# ---------------------------------------------------------------- the fit, scaled


@dataclass(frozen=True)
class _Curve:
    """A curve piece to fit, with how its ends are held (kind, place, direction: see
    :mod:`.driver`) and where its result goes (stroke, item)."""

    points: FloatArray
    ring: bool
    tol: float
    sigma: float
    start: tuple[int, FloatArray, FloatArray]
    end: tuple[int, FloatArray, FloatArray]
    stroke: int
    item: int


#: A fitted curve piece: its cubics' control points (4 arrays (K, 2)), deviation, stray,
#: and which of its cubics start with a turn (a join the promise made sharp).
_Result = tuple[list[FloatArray], float, float, NDArray[np.bool_]]


def _smooth(
    strokes: list[FloatArray], closed: list[bool], tol: FloatArray, params: Parameters
) -> _Batch:
    sigma = Strokes(strokes, closed).jitter()
    sequences = layout(strokes, closed, tol, sigma, params)
    curves = [
        c
        for k, seq in enumerate(sequences)
        for c in _curves(seq, k, closed[k], tol[k], sigma[k], params)
    ]
    whole = [
        c
        for c in curves
        if len(c.points) >= 8
        and (c.ring or (c.start[0] == driver.FREE and c.end[0] == driver.FREE))
    ]
    fitted: dict[tuple[int, int], _Result] = {}
    for c, arc in zip(
        whole,
        circle.whole(
            [c.points for c in whole],
            np.array([c.ring for c in whole], dtype=bool),
            np.array([c.tol for c in whole]),
            np.array([c.sigma for c in whole]),
            params,
        ),
        strict=True,
    ):
        if arc is not None:
            controls, deviation, stray = arc
            sharp = np.zeros(len(controls), dtype=bool)
            fitted[c.stroke, c.item] = (
                [controls[:, i] for i in range(4)],
                deviation,
                stray,
                sharp,
            )
    rest = [c for c in curves if (c.stroke, c.item) not in fitted]
    fitted.update(_fit(rest, params))
    for c in curves:  # lines end where their curves' ends slid to
        ctl, seq = fitted[c.stroke, c.item][0], sequences[c.stroke]
        if c.start[0] == driver.LINE:
            seq[(c.item - 1) % len(seq)].end = ctl[0][0].copy()
        if c.end[0] == driver.LINE:
            seq[(c.item + 1) % len(seq)].start = ctl[3][-1].copy()
    parts = [_assemble(seq, k, closed[k], fitted) for k, seq in enumerate(sequences)]
    return _tidy(parts, FLAT * tol)


def _curves(
    seq: list[Item], k: int, closed: bool, tol: float, sigma: float, params: Parameters
) -> list[_Curve]:
    """The curve items of stroke ``k`` with their ends' holds. On a line a curve's end
    slides along it: the line's points within ``line_trim`` T of its end go with the
    curve too (both claim them), and the end starts from the first of them."""
    out = []
    m = len(seq)
    reach = params.line_trim * tol
    for i, it in enumerate(seq):
        if it.kind != CURVE:
            continue
        before = seq[i - 1] if m > 1 and (i > 0 or closed) else None
        after = seq[(i + 1) % m] if m > 1 and (i < m - 1 or closed) else None
        ring = closed and m == 1
        parts = [it.points]
        start, end = (
            (driver.FREE, it.points[0], np.zeros(2)),
            (driver.FREE, it.points[-1], np.zeros(2)),
        )
        if before is not None and before.kind == LINE:
            d = unit(before.end - before.start)
            claim = dot2(before.points - before.end, d) > -reach
            before.claimed = claim | (False if before.claimed is None else before.claimed)
            tail = before.points[claim]
            at = before.end + float(dot2(tail[:1] - before.end, d).sum()) * d
            parts.insert(0, tail)
            start = (driver.LINE, at, d)
        elif before is not None and before.kind == CORNER:
            parts.insert(0, before.points)
            start = (driver.CORNER, before.start, np.zeros(2))
        if after is not None and after.kind == LINE:
            d = unit(after.end - after.start)
            claim = dot2(after.points - after.start, d) < reach
            after.claimed = claim | (False if after.claimed is None else after.claimed)
            head = after.points[claim]
            at = after.start + float(dot2(head[-1:] - after.start, d).sum()) * d
            parts.append(head)
            end = (driver.LINE, at, d)
        elif after is not None and after.kind == CORNER:
            if not ring:
                parts.append(after.points)
            end = (driver.CORNER, after.start, np.zeros(2))
        out.append(_Curve(np.vstack(parts), ring, tol, sigma, start, end, k, i))
    return out


def _fit(curves: list[_Curve], params: Parameters) -> dict[tuple[int, int], _Result]:
    """Every curve fitted in one batch of the driver, long ones in chunks."""
    if not curves:
        return {}
    chunks = _chunks(curves, params)
    flat = [c for cs in chunks for c in cs]
    owner = np.repeat(np.arange(len(chunks)), [len(cs) for cs in chunks])

    def ends(which: str) -> tuple[np.ndarray, FloatArray, FloatArray]:
        kind, at, direction = zip(*(getattr(c, which) for c in flat), strict=True)
        return np.array(kind, dtype=np.intp), np.array(at), np.array(direction)

    fitter = driver.Fitter(
        [c.points for c in flat],
        [c.ring for c in flat],
        np.array([c.tol for c in flat]),
        np.array([c.sigma for c in flat]),
        ends("start"),
        ends("end"),
        params,
    )
    state, u = fitter.run()
    f, _ = fitter.measure(state, u)
    controls = state.controls()
    mine = owner[state.chain]  # the state is sorted by chain: chunks in order
    out = {}
    turn = np.concatenate([[False], (state.t0[1:] != state.t1[:-1]).any(axis=1)])
    bounds = np.searchsorted(mine, np.arange(len(curves) + 1))
    for j, c in enumerate(curves):
        rows = np.arange(bounds[j], bounds[j + 1])
        sharp = turn[rows]
        sharp[0] = False  # the piece's start: as its layout says
        out[c.stroke, c.item] = (
            [x[rows] for x in controls],
            float(f.worst[rows].max()),
            float(f.stray[rows].max()),
            sharp,
        )
    return out


def _chunks(curves: list[_Curve], params: Parameters) -> list[list[_Curve]]:
    """Each curve as the chunks it is fitted in: pieces of at least ``chunk`` points and
    ``chunk_length`` T, cut at equal arc lengths, each cut at the data point nearest the
    local quadratic regression there (within 4 corner windows) and held in the
    regression's direction, on the regression's place (:func:`_cut_place`). A chunk's
    cut costs a join the whole fit might not need; fitting a long chain whole costs
    time that grows faster than its points."""
    size = params.chunk
    out = [[c] for c in curves]
    long = [j for j, c in enumerate(curves) if len(c.points) >= 2 * size]
    if not long:
        return out
    # A ring thrice round, open, so that the regression's window runs across its seam.
    tol = np.array([curves[j].tol for j in long])
    laps = np.array([3 if curves[j].ring else 1 for j in long])
    st = Strokes(
        [np.vstack([c.points] * 3 + [c.points[:1]]) if c.ring else c.points
         for c in (curves[j] for j in long)],
        [False] * len(long),
        tol,
    )  # fmt: skip
    sizes = np.array([len(curves[j].points) for j in long])
    middle = st.first + np.where(laps == 3, sizes, 0)  # the middle lap's start
    base = st.s[middle]
    length = np.where(laps == 3, st.s[np.minimum(middle + sizes, st.last)] - base, st.length)
    count = np.minimum(sizes // size, np.floor(length / (params.chunk_length * tol)))
    count = np.maximum(count.astype(np.intp), 1)
    ring = laps == 3
    cuts = np.where(count > 1, np.where(ring, count, count - 1), 0)  # a ring's: at its seam too
    o = np.repeat(np.arange(len(long)), cuts)
    k = np.arange(len(o)) - np.repeat(np.cumsum(cuts) - cuts, cuts) + ~ring[o]
    at = base[o] + k * length[o] / count[o]
    at_point = np.minimum(st.index_at(o, at), st.last[o] - 1)
    tan = st.tangents(params.corner_window * tol)
    place, direction = st.quadratic(
        o, at, 4 * params.corner_window * tol[o], st.position(o, at), tan[at_point]
    )
    for i, j in enumerate(long):
        rows = np.flatnonzero(o == i)
        if not len(rows):
            continue
        c = curves[j]
        n = len(c.points)
        cut = []
        for r in rows:  # the data point nearest the regression's place, near the cut
            lo, hi = at_point[r] - size // 8, at_point[r] + size // 8
            if not c.ring:
                lo, hi = max(lo, st.first[i] + 1), min(hi, st.last[i] - 1)
            d = st.points[lo : hi + 1] - place[r]
            cut.append((lo + int(np.argmin(dot2(d, d))) - st.first[i]) % n)
        order = np.argsort(cut, kind="stable")  # a ring's first cut may have wrapped
        cut, rows = [cut[k] for k in order], rows[order]
        reach = params.cut_reach * c.tol
        held = [
            (driver.FIXED, _cut_place(c.points[k], place[r], reach), direction[r])
            for k, r in zip(cut, rows, strict=True)
        ]
        if c.ring:  # round from the first cut back to it
            pts = np.vstack([c.points, c.points])
            bounds = [*cut, cut[0] + n]
            ends = list(zip(held, held[1:] + held[:1], strict=True))
        else:
            pts = c.points
            bounds = [0, *cut, n - 1]
            ends = list(zip([c.start, *held], [*held, c.end], strict=True))
        out[j] = [
            _Curve(pts[a : b + 1], False, c.tol, c.sigma, s, e, c.stroke, c.item)
            for a, b, (s, e) in zip(bounds[:-1], bounds[1:], ends, strict=True)
        ]
    return out


def _cut_place(point: FloatArray, regression: FloatArray, reach: float) -> FloatArray:
    """Where a chunk's cut is held: on the regression (the jitter averaged out), if it
    lies within ``reach`` of the cut's data point (which the curve then passes within
    that much), else on that point (which is then on the curve: the promise can always
    be kept there). Held on the data point, a cut kept that point's jitter in the curve:
    1.86 sigma from the true curve on one of the hidden families' long waves at T = 4
    sigma, 1.06 on the regression."""
    d = regression - point
    return regression.copy() if float(dot2(d, d)) <= reach * reach else point.copy()


class _Batch(NamedTuple):
    """Strokes' paths, concatenated: each stroke's start (m, 2), the segments' inner
    controls and ends (N, 3, 2), lines and corners, how many segments each stroke has,
    and each stroke's deviation and stray."""

    start: FloatArray
    controls: FloatArray
    straight: NDArray[np.bool_]
    corner: NDArray[np.bool_]
    sizes: IntArray
    deviation: FloatArray
    stray: FloatArray


def _assemble(
    seq: list[Item], k: int, closed: bool, fitted: dict[tuple[int, int], _Result]
) -> _Batch:
    """Stroke ``k``'s segments from its items, and how close they keep to the stroke
    (before :func:`_tidy`)."""
    ends: list[FloatArray] = []  # per segment: c1, c2, end
    straight: list[bool] = []
    corner: list[bool] = []
    start: FloatArray | None = None
    deviation = stray = 0.0
    at_corner = False
    for i, it in enumerate(seq):
        if it.kind == CORNER:
            at_corner = True
            start = it.start if start is None else start
            continue
        if it.kind == LINE:
            if start is None:
                start = it.start
            elif not np.array_equal(ends[-1][2] if ends else start, it.start):
                ends.append(np.stack([it.start] * 3))  # to where the line starts
                straight.append(True)
                corner.append(False)
            ends.append(np.stack([it.end] * 3))
            straight.append(True)
            corner.append(at_corner or it.corner_before)
            near = [j % len(seq) for j in (i - 1, i + 1) if 0 <= j < len(seq) or closed]
            beside = [fitted[k, j][0] for j in near if seq[j].kind == CURVE]
            deviation = max(deviation, _line_deviation(seq, i, closed, beside))
        else:
            ctl, worst, off, sharp = fitted[k, i]
            start = ctl[0][0] if start is None else start
            ends.extend(np.stack([ctl[1], ctl[2], ctl[3]], axis=1))
            straight.extend([False] * len(ctl[0]))
            corner.extend([at_corner, *sharp[1:]])
            deviation, stray = max(deviation, worst), max(stray, off)
        at_corner = False
    assert start is not None  # a stroke has an item
    return _Batch(
        np.asarray(start, dtype=np.float64).reshape(1, 2),
        np.array(ends, dtype=np.float64).reshape(-1, 3, 2),
        np.array(straight, dtype=bool),
        np.array(corner, dtype=bool),
        np.array([len(ends)]),
        np.array([deviation]),
        np.array([stray]),
    )


def _tidy(parts: list[_Batch], flat: FloatArray) -> _Batch:
    """Every stroke's segments of no length dropped (a corner at one moves to the next
    of its stroke; a stroke keeps its last one), and cubics whose inner control points lie
    within ``flat`` (per stroke) of their chord written as lines (the line is within as
    much of the cubic: added to the deviation). All strokes at once: per stroke, this
    was a third of the fit of many small paths."""
    m = len(parts)
    start, controls, straight, corner, sizes, deviation, stray = (
        np.concatenate(x) for x in zip(*parts, strict=True)
    )
    owner = np.repeat(np.arange(m), sizes)
    n = len(owner)
    gap = controls - _segment_starts(start, controls, owner)[:, None]
    reach = np.sqrt((gap * gap).sum(axis=2)).max(axis=1)
    empty = reach <= flat[owner]
    last = np.flatnonzero(np.append(owner[1:] != owner[:-1], True))
    empty[last[np.bincount(owner, weights=~empty, minlength=m) == 0]] = False
    index = np.arange(n)
    later = np.minimum.accumulate(np.where(empty, n, index)[::-1])[::-1]
    moving = np.flatnonzero(empty & corner)
    to = later[moving]
    inside = to < n
    to, moving = to[inside], moving[inside]
    corner[to[owner[to] == owner[moving]]] = True  # a fresh array: concatenated
    moved = np.zeros(m)
    np.maximum.at(moved, owner[empty], reach[empty])
    keep = ~empty
    controls, straight, corner, owner = controls[keep], straight[keep], corner[keep], owner[keep]
    p0 = _segment_starts(start, controls, owner)
    c1, c2, p3 = controls[:, 0], controls[:, 1], controls[:, 2]
    off = np.maximum(segment_distance(c1, p0, p3), segment_distance(c2, p0, p3))
    flattened = ~straight & (off <= flat[owner])
    controls = np.where((straight | flattened)[:, None, None], p3[:, None], controls)
    np.maximum.at(moved, owner[flattened], off[flattened])
    sizes = np.bincount(owner, minlength=m)
    return _Batch(start, controls, straight | flattened, corner, sizes, deviation + moved, stray)


def _line_deviation(
    seq: list[Item], i: int, closed: bool, beside: Sequence[list[FloatArray]] = ()
) -> float:
    """The largest distance of line ``i``'s points (but those a curve beside it fits and
    measures) from it, from a line it meets at a corner, or, for a point beyond the
    line's ends (a curve's end slid back along the line), from the curves beside it
    (``beside``: their controls ``p0, p1, p2, p3``, each (K, 2))."""
    it = seq[i]
    mine = it.points if it.claimed is None else it.points[~it.claimed]
    if not len(mine):
        return 0.0
    lines = [it]
    for step in (-1, 1):  # the next item on either side that is no corner
        j = i + step
        while 0 <= j < len(seq) or closed:
            other = seq[j % len(seq)]
            if other.kind != CORNER:
                if other.kind == LINE and other is not it:
                    lines.append(other)
                break
            j += step
            if abs(j - i) > len(seq):
                break
    dist = np.minimum.reduce(
        [
            segment_distance(
                mine, np.broadcast_to(ln.start, mine.shape), np.broadcast_to(ln.end, mine.shape)
            )
            for ln in lines
        ]
    )
    along = it.end - it.start
    t = dot2(mine - it.start, np.broadcast_to(along, mine.shape))
    out = (t < 0) | (t > dot2(along, along))
    if out.any() and beside:
        dist[out] = np.minimum(dist[out], _curve_distance(mine[out], beside))
    return float(dist.max())


#: Samples per cubic for :func:`_curve_distance`.
SAMPLES = 32


def _curve_distance(q: FloatArray, curves: Sequence[list[FloatArray]]) -> FloatArray:
    """An upper bound on each point's distance from the cubics of ``curves``: its distance
    from their polygons of ``SAMPLES`` equal parameter steps, plus the polygons' largest
    distance from their cubics (a chord over a parameter step h lies within
    h^2/8 max|B''| = 6/8 h^2 max|second differences| of its arc)."""
    best = np.full(len(q), np.inf)
    t = np.linspace(0.0, 1.0, SAMPLES + 1)[None, :, None]
    s = 1.0 - t
    for p0, p1, p2, p3 in curves:
        pts = (s * s * s * p0[:, None] + 3 * s * s * t * p1[:, None]
               + 3 * s * t * t * p2[:, None] + t * t * t * p3[:, None])  # fmt: skip
        d2 = np.maximum(norm(p0 - 2 * p1 + p2), norm(p1 - 2 * p2 + p3))
        slack = np.repeat(0.75 * d2 / (SAMPLES * SAMPLES), SAMPLES)
        a, b = pts[:, :-1].reshape(-1, 2), pts[:, 1:].reshape(-1, 2)
        m, e = len(q), len(a)
        d = segment_distance(
            np.repeat(q, e, axis=0), np.tile(a, (m, 1)), np.tile(b, (m, 1))
        ).reshape(m, e)
        best = np.minimum(best, (d + slack).min(axis=1))
    return best
