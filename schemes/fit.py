"""Fit subdivision curves to noisy strokes: least squares on the control polygon.

The interpolating schemes pass through their control points, so refining a noisy
stroke traces its noise. Here the control polygon is *chosen*: a few control points,
moved by Gauss-Newton steps so that the scheme's limit curve (refined to ``depth``)
comes as close as it can, in the least-squares sense, to every input point, each
point measured at its closest place on the curve (parameter correction, as in
Hoschek's intrinsic parametrisation, J. Hoschek, *Intrinsic parametrization for
approximation*, CAGD 5 (1988) 27-31). Control points are added where the residuals
show a systematic misfit; then the points still beyond the tolerance are held at it
(an active set), which bends the fit only as much as they ask, and where that bump
is too wide, control points next to them make it narrower.

The Jacobian of the refined curve with respect to the control points is taken by
forward differences, all perturbations in one refinement batch (the circle-preserving
scheme [SD] is not linear; the linear four-point matrix [DLG87] as a Jacobian made
the held-point steps stall on spans of a quarter circle); a step is accepted only
if it lowers the cost.

Strokes are first cut at corners (where the direction turns by more than
``corner_angle`` within a short window) and straight runs are found (windows of
points whose spread about their best line is no more than the noise); runs become
line segments and the curved pieces between them are fitted with their end points
and end tangents fixed, so that lines and curves meet with G1 continuity.

All kernels are whole-array; the Python loops run over pieces and iterations only.
"""

from __future__ import annotations

from collections.abc import Generator, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from circlesub.schemes.batch import Batch
from circlesub.schemes.ends import EndCondition, EndKind, Ends
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.numerics import (
    TAU,
    acos_turns,
    atan2_turns,
    dot,
    lstsq,
    matmul,
    norm,
    solve,
    unit,
)
from circlesub.schemes.refine import refine, resolve_ends, scale_back, scale_to_unit
from circlesub.schemes.registry import Scheme, get_scheme

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Refinement depth of the fitted curve (2**DEPTH refined points per control span).
DEPTH = 5
#: Default corner angle in degrees: a turn sharper than this within the corner window.
CORNER_ANGLE = 60.0
#: The corner window, in tolerances (and at least CORNER_SPACINGS point spacings).
CORNER_WINDOW = 3.0
CORNER_SPACINGS = 2.0
#: The fit aims at this share of the tolerance, leaving room for the Bézier step.
FIT_SHARE = 0.985
#: Gauss-Newton iterations per round, and rounds of control point insertion.
ITERATIONS = 8
ROUNDS = 60
#: A straight run: windows this long (in tolerances, and point spacings) ...
LINE_WINDOW = 30.0
LINE_SPACINGS = 12.0
#: ... whose RMS spread about their line is at most this many noise sigmas ...
LINE_SPREAD = 1.3
#: ... and whose points all lie within this share of the tolerance of it.
LINE_SHARE = FIT_SHARE
#: ... and shortened by this many tolerances where they meet a curve.
LINE_TRIM = 3.0


@dataclass(frozen=True)
class FittedStroke:
    """One stroke fitted: a dense polyline of its curve, cut into spans.

    Attributes
    ----------
    points : (N, 2) float
        The refined curve (closed: without repeating the first point).
    closed : bool
    knots : (K,) int
        Indices into ``points`` where spans begin and end, increasing from 0; open:
        the last is ``N - 1``; closed: spans wrap, the last span ends at point 0.
    straight : (K - 1,) or (K,) bool
        Per span (closed: K spans), whether it is a straight line segment.
    corner : (K,) bool
        Per knot, whether the curve has a corner there (no G1 join).
    tangent_in, tangent_out : (K, 2) float
        Unit tangents arriving at and leaving each knot.
    deviation : float
        Largest distance of an input point from ``points`` (the refined curve).
    controls : int
        Control points used (all pieces).
    """

    points: FloatArray
    closed: bool
    knots: IntArray
    straight: NDArray[np.bool_]
    corner: NDArray[np.bool_]
    tangent_in: FloatArray
    tangent_out: FloatArray
    deviation: float
    controls: int


@dataclass(frozen=True)
class _Piece:
    """A fitted piece: refined points and its span knots (local indices)."""

    points: FloatArray  # (n, 2), open: first and last are the piece's ends
    knots: IntArray
    straight: NDArray[np.bool_]
    tangent_in: FloatArray
    tangent_out: FloatArray
    controls: int
    deviation: float = 0.0
    extra: dict = field(default_factory=dict)


def _unit(v: FloatArray) -> FloatArray:
    return unit(v)


def _gram(j: FloatArray) -> FloatArray:
    """``j.T @ j`` summed in row order (einsum: no BLAS)."""
    return np.einsum("ik,il->kl", j, j)


def _tdot(j: FloatArray, v: FloatArray) -> FloatArray:
    """``j.T @ v`` summed in row order."""
    return np.einsum("ik,i->k", j, v)


# --------------------------------------------------------------------------- geometry


def _arc_length(points: FloatArray, closed: bool) -> tuple[FloatArray, float]:
    """Cumulative chord length at each point, and the total (closed: with the closing chord)."""
    d = norm(np.diff(points, axis=0))
    s = np.concatenate([[0.0], np.cumsum(d)])
    total = s[-1] + (float(norm(points[0] - points[-1])) if closed else 0.0)
    return s, float(total)


def _at_length(
    points: FloatArray, s: FloatArray, total: float, closed: bool, q: FloatArray
) -> FloatArray:
    """Points of the polyline at arc lengths ``q`` (wrapped when closed, else clamped)."""
    if closed:
        xs = np.concatenate([s, [total]])
        pts = np.vstack([points, points[:1]])
        q = np.mod(q, total) if total > 0 else np.zeros_like(q)
    else:
        xs, pts = s, points
        q = np.clip(q, 0.0, s[-1])
    return np.column_stack([np.interp(q, xs, pts[:, 0]), np.interp(q, xs, pts[:, 1])])


def _window_mean(
    points: FloatArray, s: FloatArray, total: float, closed: bool, at: FloatArray, half: float
) -> FloatArray:
    """Mean of the polyline (as a curve, by arc length) over ``[at - half, at + half]``."""
    k = 9  # samples per window: enough to average the jitter of the points inside
    offs = np.linspace(-half, half, k)
    q = at[:, None] + offs[None, :]
    pts = _at_length(points, s, total, closed, q.ravel()).reshape(len(at), k, 2)
    return pts.mean(axis=1)


def noise_sigma(points: ArrayLike, closed: bool = False) -> float:
    """Robust estimate of the jitter of a stroke's points across its direction.

    The normal component of the second difference ``P_i - (P_{i-1} + P_{i+1}) / 2``
    has variance ``1.5 sigma^2`` for independent normal jitter of ``sigma``; its median
    absolute value / 0.6745 estimates its standard deviation.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 3:
        return 0.0
    prev = np.roll(p, 1, axis=0) if closed else p[:-2]
    nxt = np.roll(p, -1, axis=0) if closed else p[2:]
    mid = p if closed else p[1:-1]
    t = _unit(nxt - prev)
    d = mid - 0.5 * (prev + nxt)
    normal = np.abs(d[:, 0] * t[:, 1] - d[:, 1] * t[:, 0])
    return float(np.median(normal) / 0.6745 / np.sqrt(1.5))


def find_corners(
    points: ArrayLike, closed: bool, tolerance: float, corner_angle: float = CORNER_ANGLE
) -> IntArray:
    """Indices of the points where the stroke turns by more than ``corner_angle`` degrees.

    At every point, the direction over a window before it and after it (the window
    ``CORNER_WINDOW`` tolerances, at least ``CORNER_SPACINGS`` median point spacings
    long, end points averaged over a third of it to quieten the jitter; on a closed
    stroke at most the length over which a round loop turns by half the corner angle,
    so that a loop a few windows long is not all corners); a corner is the point of
    largest turn in each run of points that turn by more.
    """
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    if n < 3:
        return np.zeros(0, dtype=np.intp)
    s, total = _arc_length(p, closed)
    spacing = float(np.median(np.diff(s))) if n > 1 else 0.0
    w = max(CORNER_WINDOW * tolerance, CORNER_SPACINGS * spacing)
    if total <= 0:
        return np.zeros(0, dtype=np.intp)
    if closed:  # a round loop turns by 360 w / total degrees within one window
        w = min(w, total * corner_angle / 720.0)
    here = _window_mean(p, s, total, closed, s, w / 6)
    turn = np.full(n, np.inf)
    for reach in (w, 2 * w):  # a corner turns as sharply in the short and the long window
        before = _window_mean(p, s, total, closed, s - reach, w / 6)
        after = _window_mean(p, s, total, closed, s + reach, w / 6)
        a, b = _unit(here - before), _unit(after - here)
        cos = np.clip(np.einsum("ij,ij->i", a, b), -1.0, 1.0)
        turn = np.minimum(turn, 360.0 * acos_turns(cos))
    if not closed:  # the window must fit on both sides
        turn[(s < w) | (s > s[-1] - w)] = 0.0
    # A vertex between two edges longer than the tolerance's window (an editor's
    # polygon, not a pen's samples) turns by its own angle: no jitter explains it.
    turn = np.maximum(turn, _vertex_turns(p, closed, CORNER_WINDOW * tolerance))
    sharp = turn > corner_angle
    if not sharp.any():
        return np.zeros(0, dtype=np.intp)
    # Runs of sharp points (cyclic when closed); the largest turn of each run.
    idx = np.flatnonzero(sharp)
    gap = (np.diff(idx) > 1) | (np.diff(s[idx]) > w)  # neighbours a window apart: two
    run = np.concatenate([[0], np.cumsum(gap)])
    wraps = total - s[idx[-1]] + s[idx[0]] <= w
    if closed and sharp[0] and sharp[-1] and run[-1] > 0 and wraps:
        run[run == run[-1]] = 0
    order = np.lexsort((-turn[idx], run))
    first = np.concatenate([[True], run[order][1:] != run[order][:-1]])
    found = idx[order][first]
    # Two corners within a window of each other are one corner whose turn the jitter
    # split (the window cannot tell them apart): the sharper stays.
    kept: list[int] = []
    for i in found[np.argsort(-turn[found], kind="stable")].tolist():  # a few corners
        apart = np.abs(s[kept] - s[i]) if kept else np.zeros(0)
        if closed:
            apart = np.minimum(apart, total - apart)
        if not (apart < w).any():
            kept.append(i)
    return np.sort(np.asarray(kept, dtype=np.intp))


def _vertex_turns(p: FloatArray, closed: bool, longer_than: float) -> FloatArray:
    """Degrees each point turns between its two edges, where both are longer than
    ``longer_than`` (0 elsewhere, and at an open stroke's ends)."""
    edges = np.diff(np.vstack([p, p[:1]]) if closed else p, axis=0)
    length = norm(edges)
    before, after = (np.roll(edges, 1, axis=0), edges) if closed else (edges[:-1], edges[1:])
    long_ = (np.roll(length, 1) if closed else length[:-1]) > longer_than
    long_ &= (length if closed else length[1:]) > longer_than
    cos = np.einsum("ij,ij->i", _unit(before), _unit(after))
    turn = np.where(long_, 360.0 * acos_turns(cos), 0.0)
    return turn if closed else np.concatenate([[0.0], turn, [0.0]])


# --------------------------------------------------------------------------- lockstep

#: The fits run as generators that yield their refinement requests (lists of
#: :class:`_Request`) and are sent the refined curves back: :func:`_gather` runs
#: many fits in lockstep, so that one call of the scheme's steps serves the requests
#: of every piece of every stroke at once (a step costs about 1 ms whatever its size,
#: a Gauss-Newton iteration of one piece refines a few dozen points).
_T = TypeVar("_T")
_Gen = Generator[list["_Request"], list[FloatArray], _T]

#: At most this many control points go through the scheme's steps in one call.
CHUNK = 8192
#: At most this many strokes are fitted in lockstep (the rest wait their turn), and
#: of at most this sum of squared point counts unless one alone: a fit's Jacobian
#: grows with the square of its stroke (hundreds of MB for 600 points).
LOCKSTEP = 64
LOCKSTEP_POINTS2 = 400**2


@dataclass(frozen=True)
class _Request:
    """Refine ``polys`` ``(count, m, 2)``, each closed or open with ``ends``.

    ``strict``: as :func:`refine` of one polyline (its points, errors raised);
    else as :meth:`_Fitter.refine_many` (all NaN when the gate would merge points
    or refuse the polygon).
    """

    polys: FloatArray
    closed: bool
    scheme: Scheme
    depth: int
    ends: tuple
    strict: bool = False

    @property
    def size(self) -> int:
        """Refined points per polygon."""
        m = self.polys.shape[1]
        return (m if self.closed else m - 1) * 2**self.depth + (0 if self.closed else 1)

    def linear(self) -> bool:
        """Two control points and no end tangents: the scheme's curve is their chord."""
        fixed = any(e.kind is EndKind.FIXED_DIRECTION for e in self.ends)
        return self.polys.shape[1] == 2 and not self.closed and not fixed

    def clean(self) -> bool:
        """Whether the gate (:func:`circlesub.schemes.gate.validate`) would pass the
        polygons unchanged: finite, no point equal to the one before, enough points."""
        p = self.polys
        need = self.scheme.min_points_closed if self.closed else self.scheme.min_points_open
        if p.shape[1] < need or not np.isfinite(p).all():
            return False
        same = (p[:, 1:] == p[:, :-1]).all(axis=2)
        if self.closed:
            same = np.concatenate([same, (p[:, :1] == p[:, -1:]).all(axis=2)], axis=1)
        return not same.any()

    def alone(self) -> FloatArray:
        """The answer through :func:`refine`, this request by itself (a chord without
        it)."""
        count, m = self.polys.shape[:2]
        if self.linear():
            t = np.linspace(0.0, 1.0, 2**self.depth + 1)[None, :, None]
            return self.polys[:, :1] * (1 - t) + self.polys[:, 1:] * t
        if self.strict:
            batch = Batch.from_polylines([self.polys[0]], self.closed)
            return refine(batch, self.scheme, self.depth, self.ends[0], self.ends[1]).points[None]
        batch = Batch(
            self.polys.reshape(-1, 2), np.arange(count + 1) * m, np.full(count, self.closed)
        )
        e0, e1 = self.ends
        try:
            done = refine(batch, self.scheme, self.depth, [e0] * count, [e1] * count)
        except SchemeError as e:  # collapsed to fewer distinct points than the scheme needs
            if e.rule != SchemeError.TOO_SHORT:
                raise
            return np.full((count, self.size, 2), np.nan)
        if len(done.points) != count * self.size:  # the gate merged repeated points
            return np.full((count, self.size, 2), np.nan)
        return done.points.reshape(count, self.size, 2)


def _ask(request: _Request) -> _Gen[FloatArray]:
    """Yield one request; its answer."""
    (answer,) = yield [request]
    return answer


def _gather(
    gens: Sequence[_Gen[Any]],
    limit: int | None = None,
    capture: bool = False,
    weights: Sequence[int] | None = None,
    budget: int | None = None,
) -> _Gen[list[Any]]:
    """Run generators in lockstep (at most ``limit`` at a time, and of ``weights`` at
    most ``budget`` together unless one alone): each round yields the requests of
    all, and sends each its answers. Their results, in order (with ``capture``, a
    :class:`SchemeError` one raised instead)."""
    results: list[Any] = [None] * len(gens)
    waiting: dict[int, list[_Request]] = {}
    started = 0

    def room() -> bool:
        if started >= len(gens) or (limit is not None and len(waiting) >= limit):
            return False
        if weights is None or budget is None or not waiting:
            return True
        return sum(weights[i] for i in waiting) + weights[started] <= budget

    def advance(i: int, answers: list[FloatArray] | None) -> None:
        try:
            waiting[i] = next(gens[i]) if answers is None else gens[i].send(answers)
        except StopIteration as stop:
            results[i] = stop.value
        except SchemeError as e:
            if not capture:
                raise
            results[i] = e

    while started < len(gens) or waiting:
        while room():
            started += 1
            advance(started - 1, None)
        if not waiting:
            continue
        order = list(waiting)
        answers = yield [r for i in order for r in waiting[i]]
        at = 0
        for i in order:
            k = len(waiting.pop(i))
            advance(i, answers[at : at + k])
            at += k
    return results


def _drive(gen: _Gen[_T]) -> _T:
    """Run a fit to its end, answering its requests."""
    try:
        requests = next(gen)
        while True:
            requests = gen.send(_answer(requests))
    except StopIteration as stop:
        return stop.value


def _answer(requests: list[_Request]) -> list[FloatArray]:
    """The refined curves of ``requests``: the clean ones of one scheme and depth in
    as few calls of its steps as :data:`CHUNK` allows, each polygon exactly as
    :func:`refine` by itself would refine it (the steps work point by point, and
    scale each polyline by its own power of two)."""
    out: list[Any] = [None] * len(requests)
    groups: dict[tuple, list[int]] = {}
    for i, r in enumerate(requests):
        if r.linear() or not r.clean():
            out[i] = r.alone()
        else:
            groups.setdefault((_scheme_key(r.scheme), r.depth), []).append(i)
    for members in groups.values():
        chunk: list[int] = []
        total = 0
        for j, i in enumerate(members):
            chunk.append(i)
            total += requests[i].polys.shape[0] * requests[i].polys.shape[1]
            if total >= CHUNK or j == len(members) - 1:
                for k, answer in zip(chunk, _together([requests[k] for k in chunk]), strict=True):
                    out[k] = answer
                chunk, total = [], 0
    return out


def _scheme_key(scheme: Scheme) -> tuple:
    """Schemes of one class and options step alike (each stroke gets its own instance)."""
    return type(scheme), tuple(sorted((k, repr(v)) for k, v in scheme.values.items()))


_ENDS: dict[tuple, Ends] = {}


def _ends_of(request: _Request) -> Ends:
    """The request's end conditions as :func:`refine` resolves them, for one polyline."""
    key = (_scheme_key(request.scheme), request.ends)
    if key not in _ENDS:
        e0, e1 = (resolve_ends(request.scheme, [e], 1) for e in request.ends)
        _ENDS[key] = Ends.build(e0, e1, 1, 2)
    return _ENDS[key]


def _together(requests: list[_Request]) -> list[FloatArray]:
    """Clean requests of one scheme and depth in one batch: :func:`refine` without
    the gate (they pass it unchanged) and without resolving the ends again."""
    first = requests[0]
    counts = [r.polys.shape[0] for r in requests]
    sizes = np.repeat([r.polys.shape[1] for r in requests], counts)
    offsets = np.zeros(len(sizes) + 1, dtype=np.intp)
    np.cumsum(sizes, out=offsets[1:])
    closed = np.repeat([r.closed for r in requests], counts)
    ends = [_ends_of(r) for r in requests]
    kind = np.concatenate(
        [np.repeat(e.kind, c, axis=1) for e, c in zip(ends, counts, strict=True)], axis=1
    )
    vector = np.concatenate(
        [np.repeat(e.vector, c, axis=1) for e, c in zip(ends, counts, strict=True)], axis=1
    )
    batch = Batch(np.concatenate([r.polys.reshape(-1, 2) for r in requests]), offsets, closed)
    try:
        work, scaled, exponent = scale_to_unit(batch, Ends(kind, vector))
        for _ in range(first.depth):
            work = first.scheme.step(work, scaled)
        points = scale_back(work, exponent).points
    except SchemeError:  # e.g. out of the float range: each by itself, as refine says
        return [r.alone() for r in requests]
    want = [r.polys.shape[0] * r.size for r in requests]
    if sum(want) != len(points):
        return [r.alone() for r in requests]
    parts = np.split(points, np.cumsum(want)[:-1])
    return [p.reshape(r.polys.shape[0], r.size, 2) for p, r in zip(parts, requests, strict=True)]


# --------------------------------------------------------------------------- the fit


def _refined(
    controls: FloatArray, closed: bool, scheme: Scheme, depth: int, ends: tuple
) -> _Gen[FloatArray]:
    if len(controls) == 2 and not closed:
        start, end = ends
        if start.kind is not EndKind.FIXED_DIRECTION and end.kind is not EndKind.FIXED_DIRECTION:
            t = np.linspace(0.0, 1.0, 2**depth + 1)[:, None]
            return controls[0] * (1 - t) + controls[1] * t
    request = _Request(np.asarray(controls, dtype=np.float64)[None], closed, scheme, depth, ends,
                       strict=True)  # fmt: skip
    return (yield from _ask(request))[0]


def _project(
    points: FloatArray, curve: FloatArray, closed: bool, guess: FloatArray, reach: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Closest place on the polyline ``curve`` to each point, searched near ``guess``.

    Returns the parameter (a fractional index into ``curve``), the foot point and the
    distance. Only the ``2 reach + 1`` segments around each guess are searched, so a
    stroke that crosses itself keeps each point on its own branch.
    """
    n_seg = len(curve) if closed else len(curve) - 1
    if n_seg < 1:
        d = norm(points - curve[0])
        return np.zeros(len(points)), np.broadcast_to(curve[0], points.shape).copy(), d
    return _project_many(points, curve[None], closed, guess, reach)


def _project_many(
    points: FloatArray, curves: FloatArray, closed: bool, guess: FloatArray, reach: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`_project` on each of ``curves`` ``(c, N, 2)`` (at least two points), all
    in one set of array expressions: the same arithmetic row by row, so the same
    values. Returns ``(c n,)`` parameters, ``(c n, 2)`` feet and ``(c n,)`` distances,
    curve after curve."""
    c, size = curves.shape[:2]
    n_seg = size if closed else size - 1
    base = np.floor(guess).astype(np.intp)
    offs = np.arange(-reach, reach + 1)
    seg = base[:, None] + offs[None, :]
    seg = np.mod(seg, n_seg) if closed else np.clip(seg, 0, n_seg - 1)
    ahead = np.roll(curves, -1, axis=1) if closed else np.concatenate(
        [curves[:, 1:], curves[:, -1:]], axis=1)  # fmt: skip
    d = (ahead - curves).reshape(-1, 2)
    flat = curves.reshape(-1, 2)
    dd = np.einsum("ij,ij->i", d, d)
    first = np.repeat(np.arange(c) * size, len(points))  # each row's curve, in ``flat``
    seg = np.tile(seg, (c, 1)) + first[:, None]
    ax, ay = flat[seg, 0], flat[seg, 1]
    dx, dy, den = d[seg, 0], d[seg, 1], dd[seg]
    pts = np.tile(points, (c, 1))
    px = pts[:, :1] - ax
    py = pts[:, 1:] - ay
    t = np.clip(np.divide(px * dx + py * dy, den, out=np.zeros_like(den), where=den > 0),
                0.0, 1.0)  # fmt: skip
    ex, ey = px - t * dx, py - t * dy
    dist2 = ex * ex + ey * ey
    best = np.argmin(dist2, axis=1)
    rows = np.arange(len(pts))
    tb = t[rows, best]
    at = seg[rows, best]
    foot = flat[at] + tb[:, None] * d[at]
    return (at - first) + tb, foot, np.sqrt(dist2[rows, best])


def _row_basis(basis: FloatArray, u: FloatArray, closed: bool) -> FloatArray:
    """Rows of ``basis`` at fractional refined indices ``u`` (linear in between)."""
    n = len(basis)
    k = np.floor(u).astype(np.intp)
    f = (u - k)[:, None]
    k0 = np.mod(k, n) if closed else np.clip(k, 0, n - 1)
    k1 = np.mod(k + 1, n) if closed else np.clip(k + 1, 0, n - 1)
    return (1 - f) * basis[k0] + f * basis[k1]


@dataclass
class _Curve:
    """The state of one curve piece's fit."""

    controls: FloatArray
    u: FloatArray  # per input point, a parameter in control-span units
    closed: bool
    fixed: NDArray[np.bool_]  # per control point, held in place


#: The turning of a stroke is measured on this many window means, summed in chunks
#: of TURN_CHUNK (the jitter's turns cancel within a chunk, a spiral's add up).
TURN_SAMPLES = 48
TURN_CHUNK = 6
#: At most this many control points to start with.
MOST_START = 24


def _turning(points: FloatArray, closed: bool) -> tuple[FloatArray, FloatArray, float]:
    """Arc lengths, the cumulative turning (radians) at them, and the total turning."""
    s, total = _arc_length(points, closed)
    if total <= 0 or len(points) < 3:
        return np.array([0.0, max(total, 1.0)]), np.zeros(2), 0.0
    q = np.linspace(0.0, total, TURN_SAMPLES + 1)
    mean = _window_mean(points, s, total, closed, q, total / TURN_SAMPLES)
    d = np.diff(mean, axis=0)
    ang = np.unwrap(TAU * atan2_turns(d[:, 1], d[:, 0]))
    turn = np.diff(ang)
    chunks = np.add.reduceat(turn, np.arange(0, len(turn), TURN_CHUNK))
    share = np.repeat(np.abs(chunks) / np.maximum(
        np.add.reduceat(np.abs(turn), np.arange(0, len(turn), TURN_CHUNK)), 1e-300),
        TURN_CHUNK)[: len(turn)]  # fmt: skip
    cum = np.concatenate([[0.0, 0.0], np.cumsum(np.abs(turn) * share)])
    return q, cum, float(cum[-1])


def _initial(
    points: FloatArray,
    closed: bool,
    m: int,
    ends: tuple[FloatArray, FloatArray] | None,
    turning: tuple[FloatArray, FloatArray, float] | None = None,
) -> _Curve:
    """``m`` control points along the stroke: window means at knots spaced evenly in
    arc length and turning half and half (a spiral's inner turns get their share)."""
    s, total = _arc_length(points, closed)
    spans = m if closed else m - 1
    if total <= 0:
        measure = np.zeros(len(points))
        knots_s = np.zeros(spans + 1)
    else:
        grid = np.linspace(0.0, total, 257)
        mu = grid / total
        if turning is not None and turning[2] > 0:
            mu = 0.5 * mu + 0.5 * np.interp(grid, turning[0], turning[1]) / turning[2]
        measure = np.interp(s, grid, mu)
        knots_s = np.interp(np.linspace(0.0, 1.0, spans + 1), mu, grid)
    q = knots_s[: m if closed else None]
    half = 0.25 * float(np.diff(knots_s).min()) if total > 0 else 0.0
    controls = _window_mean(points, s, total, closed, q, half) if total > 0 else points[:m].copy()
    fixed = np.zeros(m, dtype=bool)
    if not closed:
        controls[0], controls[-1] = points[0], points[-1]
        if ends is not None:
            controls[0], controls[-1] = ends
        fixed[0] = fixed[-1] = True
    u = np.interp(measure, np.linspace(0.0, 1.0, spans + 1), np.arange(spans + 1.0))
    return _Curve(controls, u, closed, fixed)


#: Gauss-Newton: the weight of the tangential term (keeps the feet from sliding), the
#: Levenberg damping (share of the mean diagonal), the penalty weight of the points
#: held at the tolerance, and the step lengths tried (in one batch) along each step.
TANGENTIAL = 0.05
DAMPING = 1e-4
PENALTY = 1e4
STEPS = (1.0, 0.5, 0.2)
#: Misfit: moving means of the signed residuals over these many points, significant
#: beyond this many of their standard errors (and this share of the tolerance).
MISFIT_WINDOWS = (7, 21)
MISFIT_Z = (3.5, 3.0)
MISFIT_FLOOR = 0.02
#: A span is split for misfit only when it holds this many points.
MISFIT_POINTS = 8
#: The jitter is taken as at least this share of the tolerance.
SIGMA_FLOOR = 0.05
#: A bump that keeps the promise may move the curve by at most BUMP times the
#: excess of the free fit (plus BUMP_FLOOR tolerances); else it is made narrower.
BUMP = 2.0
BUMP_FLOOR = 0.05
#: A control point that narrows a bump goes to the held point's foot, at least
#: 1 / NARROW_EDGE span from a knot (a misfit split: 1 / 4): a bump peaks at its
#: control point, and a quarter span away from the point it must rise higher.
NARROW_EDGE = 8
#: Re-solves with the grown set of held points before the bump is judged.
HOLD_PASSES = 4
#: Held points are pulled this share of the tolerance inside the aim.
HOLD_MARGIN = 0.003
#: Control points this many apart are perturbed together for the Jacobian: a control
#: point of a four-point scheme moves the refined curve only within 3 spans of it.
GROUP = 8
REACH = 3
#: The refined curve may lie this many tolerances (plus a quarter of the largest point
#: spacing) from the stroke's polyline; beyond, a penalty of this weight pulls it back
#: (a loop where no point sees it). Checked on every STRAY_EVERY-th refined point.
STRAY = 1.5
STRAY_PENALTY = 1e2
STRAY_EVERY = 4


@dataclass
class _State:
    """One evaluation of a curve against the points."""

    refined: FloatArray
    u: FloatArray  # span units
    foot: FloatArray
    dist: FloatArray
    signed: FloatArray  # along the curve's left normal at the foot
    normal: FloatArray
    stray: FloatArray  # per refined point, how much farther than allowed from the stroke
    away: FloatArray  # per refined point, unit direction from the stroke to it


class _Fitter:
    """Least squares on the control points of one piece (module docstring).

    The Jacobian of the refined curve is taken by forward differences
    (:meth:`jacobian`). Residuals are measured along the curve's normal at each
    point's foot (tangent distance minimisation, W. Wang, H. Pottmann, Y. Liu,
    *Fitting B-spline curves to point clouds by curvature-based squared distance
    minimization*, ACM TOG 25 (2006)), with a small tangential term and Levenberg
    damping; every step length of ``STEPS`` is refined in one batch, the best kept.
    The Jacobian is kept from step to step while its steps lower the cost.
    """

    def __init__(
        self,
        points: FloatArray,
        scheme: Scheme,
        depth: int,
        ends: tuple,
        closed: bool,
        tolerance: float,
    ) -> None:
        self.points = points
        self.scheme = scheme
        self.depth = depth
        self.ends = ends
        self.closed = closed
        self.scale = 2**depth
        self.fixed_dir = tuple(e.kind is EndKind.FIXED_DIRECTION for e in ends)
        import shapely

        ring = np.vstack([points, points[:1]]) if closed else points
        self.line = shapely.LineString(ring if len(ring) > 1 else np.vstack([ring, ring]))
        gaps = norm(np.diff(ring, axis=0))
        self.allowed = STRAY * tolerance + 0.25 * (float(gaps.max()) if len(gaps) else 0.0)
        self.tolerance = tolerance
        self.slack = np.inf  # see strays()

    def refine_many(self, polys: FloatArray) -> _Gen[FloatArray]:
        """Refined curves of ``(c, m, 2)`` control polygons: ``(c, N, 2)`` (all NaN
        where the gate would merge points or refuse the polygons)."""
        return (yield from _ask(_Request(polys, self.closed, self.scheme, self.depth, self.ends)))

    def state(self, refined: FloatArray, guess: FloatArray) -> _State:
        """Project every point on ``refined`` near its parameter ``guess`` (span units)."""
        x, foot, dist = _project(
            self.points, refined, self.closed, guess * self.scale, self.scale // 2
        )
        n_ref = len(refined)
        k = np.floor(x).astype(np.intp)
        if self.closed:
            a, b = refined[k % n_ref], refined[(k + 1) % n_ref]
        else:
            k = np.clip(k, 0, n_ref - 2)
            a, b = refined[k], refined[k + 1]
        t = _unit(b - a)
        normal = np.column_stack([-t[:, 1], t[:, 0]])
        signed = np.einsum("ij,ij->i", self.points - foot, normal)
        stray, away = self.strays(refined)
        return _State(refined, x / self.scale, foot, dist, signed, normal, stray, away)

    def states(self, curves: FloatArray, guess: FloatArray) -> list[_State]:
        """:meth:`state` of each of the finite ``curves`` ``(c, N, 2)``: the
        projections and the distances from the stroke of all in one go."""
        import shapely

        c, size = curves.shape[:2]
        if size < 2:
            return [self.state(curve, guess) for curve in curves]
        n = len(self.points)
        x, foot, dist = _project_many(
            self.points, curves, self.closed, guess * self.scale, self.scale // 2
        )
        flat = curves.reshape(-1, 2)
        first = np.repeat(np.arange(c) * size, n)
        k = np.floor(x).astype(np.intp)
        if self.closed:
            a, b = flat[k % size + first], flat[(k + 1) % size + first]
        else:
            k = np.clip(k, 0, size - 2)
            a, b = flat[k + first], flat[k + 1 + first]
        t = _unit(b - a)
        normal = np.column_stack([-t[:, 1], t[:, 0]])
        signed = np.einsum("ij,ij->i", np.tile(self.points, (c, 1)) - foot, normal)
        every = curves[:, ::STRAY_EVERY].reshape(-1, 2)
        seen = shapely.distance(self.line, shapely.points(every)).reshape(c, -1)
        out = []
        for j in range(c):  # three step lengths
            rows = slice(j * n, (j + 1) * n)
            stray, away = self.strays(curves[j], seen[j])
            out.append(_State(curves[j], x[rows] / self.scale, foot[rows], dist[rows],
                              signed[rows], normal[rows], stray, away))  # fmt: skip
        return out

    def strays(
        self, refined: FloatArray, seen: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """How far each refined point lies beyond ``STRAY`` tolerances (plus a quarter of
        the stroke's largest point spacing, plus how far the farthest point lay beyond
        the tolerance when the run began) from the stroke's polyline, and the unit
        direction away from it: a loop or bulge where no point sees it. ``seen``: the
        distances of every STRAY_EVERY-th refined point, when known."""
        import shapely

        if not np.isfinite(refined).all():
            return np.full(len(refined), np.inf), np.zeros_like(refined)
        # Every STRAY_EVERY-th refined point: a loop spans many.
        dist = np.zeros(len(refined))
        dist[::STRAY_EVERY] = (
            shapely.distance(self.line, shapely.points(refined[::STRAY_EVERY]))
            if seen is None
            else seen
        )
        over = np.maximum(dist - self.allowed - self.slack, 0.0)
        away = np.zeros_like(refined)
        hit = (over > 0) & np.isfinite(refined).all(axis=1)
        if hit.any():
            link = shapely.shortest_line(self.line, shapely.points(refined[hit]))
            ends = shapely.get_coordinates(link).reshape(-1, 2, 2)
            away[hit] = _unit(ends[:, 1] - ends[:, 0])
        return over, away

    def evaluate(self, curve: _Curve) -> _Gen[_State]:
        return self.state((yield from self.refine_many(curve.controls[None]))[0], curve.u)

    def jacobian(self, controls: FloatArray, free: IntArray) -> _Gen[FloatArray]:
        """``d refined / d controls`` by forward differences, all in one batch.

        Free control points ``GROUP`` apart are moved together and each is credited
        with the change within ``REACH`` spans of it (a four-point scheme's control
        point moves its curve only there), so the batch has at most ``2 GROUP + 1``
        polygons. Returns ``(N_refined, 2, k, 2)``: refined point, its coordinate,
        free control point, its coordinate.
        """
        m, k = len(controls), len(free)
        spans = m if self.closed else m - 1
        h = 1e-6 * (float(np.ptp(controls, axis=0).max()) or 1.0)
        grouped = spans >= 2 * GROUP or not self.closed
        group = free % GROUP if grouped else np.arange(k)
        n_groups = int(group.max()) + 1
        polys = np.broadcast_to(controls, (2 * n_groups + 1, m, 2)).copy()
        polys[1 + 2 * group, free, 0] += h
        polys[2 + 2 * group, free, 1] += h
        out = yield from self.refine_many(polys)
        diff = (out[1:] - out[0]) / h  # (2 groups, N, 2)
        n_ref = diff.shape[1]
        d = diff.reshape(n_groups, 2, n_ref, 2)[group]  # (k, c, N, 2)
        if grouped:
            lag = np.arange(n_ref)[None, :] - (free * self.scale)[:, None]
            if self.closed:
                lag = (lag + n_ref // 2) % n_ref - n_ref // 2
            d = d * (np.abs(lag) < REACH * self.scale + 1)[:, None, :, None]
        return d.transpose(2, 3, 0, 1)

    def cost(self, st: _State, hold: NDArray[np.bool_], side: FloatArray, aim: float) -> float:
        held = side[hold] * st.signed[hold] - aim
        return float((st.dist * st.dist).sum() + PENALTY * (held * held).sum()
                     + STRAY_PENALTY * (st.stray * st.stray).sum())  # fmt: skip

    def run(
        self,
        curve: _Curve,
        st: _State,
        iterations: int,
        hold: NDArray[np.bool_] | None = None,
        side: FloatArray | None = None,
        aim: float = 0.0,
    ) -> _Gen[_State]:
        """Gauss-Newton steps on the free control points, in place; the last state.

        Points in ``hold`` are pulled (with weight ``PENALTY``) to the distance
        ``aim`` on their ``side`` of the curve: the promise as a soft equality.
        """
        free = np.flatnonzero(~curve.fixed)
        if not len(free):
            return st
        slack = max(float(st.dist.max()) - self.tolerance, 0.0) if len(st.dist) else 0.0
        if slack != self.slack:
            self.slack = slack
            st = self.state(st.refined, st.u)
        hold = np.zeros(len(self.points), dtype=bool) if hold is None else hold
        side = np.zeros(len(self.points)) if side is None else side
        m = len(curve.controls)
        cost = self.cost(st, hold, side, aim)
        jac, fresh = None, False
        rows = np.zeros((0, 0))  # jac as (N_refined, 4 k), copied once per fresh jac
        for _ in range(iterations):
            nrm = st.normal
            if jac is None:  # kept while its steps lower the cost (a chord method)
                jac, fresh = (yield from self.jacobian(curve.controls, free)), True
                if not np.isfinite(jac).all():
                    break
                rows = jac.reshape(len(jac), -1)  # a copy (jac is transposed): once per jac
            at = _row_basis(rows, st.u * self.scale, self.closed)
            at = at.reshape(len(at), 2, len(free), 2)
            jn = np.einsum("iakc,ia->ick", at, nrm).reshape(len(at), -1)
            tan = np.column_stack([nrm[:, 1], -nrm[:, 0]])
            jt = np.einsum("iakc,ia->ick", at, tan).reshape(len(at), -1)
            hess = _gram(jn) + TANGENTIAL * _gram(jt)
            grad = _tdot(jn, st.signed)
            if hold.any():
                jh = jn[hold]
                hess += PENALTY * _gram(jh)
                grad += PENALTY * _tdot(jh, st.signed[hold] - side[hold] * aim)
            if st.stray.any():
                out = st.stray > 0
                ju = np.einsum("jakc,ja->jck", jac[out], st.away[out]).reshape(int(out.sum()), -1)
                hess += STRAY_PENALTY * _gram(ju)
                grad -= STRAY_PENALTY * _tdot(ju, st.stray[out])
            hess[np.diag_indices_from(hess)] += DAMPING * (np.trace(hess) / len(hess) + 1e-300)
            try:
                step = solve(hess, grad)
            except ZeroDivisionError:  # singular
                break
            delta = np.column_stack([step[: len(free)], step[len(free) :]])
            polys = np.broadcast_to(curve.controls, (len(STEPS), m, 2)).copy()
            polys[:, free] += np.asarray(STEPS)[:, None, None] * delta[None]
            curves = yield from self.refine_many(polys)
            best = None
            ok = [j for j in range(len(STEPS)) if np.isfinite(curves[j]).all()]
            trials = self.states(curves[ok], st.u) if ok else []
            for j, trial in zip(ok, trials, strict=True):  # the step that lowers the cost most
                c = self.cost(trial, hold, side, aim)
                if c < cost and (best is None or c < best[0]):
                    best = (c, j, trial)
            if best is None:
                if fresh:
                    break
                jac = None  # a stale Jacobian: retake it and try again
                continue
            gain = (cost - best[0]) / max(cost, 1e-300)
            cost, st = best[0], best[2]
            curve.controls, curve.u = polys[best[1]], st.u
            if gain < 1e-4:
                if fresh:
                    break
                jac = None  # converged on a stale Jacobian: check with a fresh one
            fresh = False
        return st


def _insert(
    curve: _Curve, refined: FloatArray, depth: int, dist: FloatArray, edge: int = 4
) -> _Curve:
    """A control point at the foot of the farthest point of each span that has one.

    ``dist`` is zero except at the points that call for a split. The new point splits
    its span at the refined point nearest that foot (not within ``1 / edge`` of the
    span's ends); the parameters of the points follow the split.
    """
    n_spans = len(curve.controls) if curve.closed else len(curve.controls) - 1
    k = np.clip(np.floor(curve.u).astype(np.intp), 0, n_spans - 1)
    f = curve.u - k
    order = np.lexsort((-dist, k))
    first = np.concatenate([[True], k[order][1:] != k[order][:-1]])
    worst = order[first & (dist[order] > 0)]
    return _split(curve, refined, depth, k[worst], f[worst], edge)


def _split(
    curve: _Curve,
    refined: FloatArray,
    depth: int,
    spans: IntArray,
    where: FloatArray,
    edge: int = 4,
) -> _Curve:
    """Split each of ``spans`` (increasing) near ``where`` (span fraction, kept
    ``1 / edge`` from its ends) by a control point on the refined curve."""
    scale = 2**depth
    n_spans = len(curve.controls) if curve.closed else len(curve.controls) - 1
    k = np.clip(np.floor(curve.u).astype(np.intp), 0, n_spans - 1)
    f = curve.u - k
    at = np.clip(np.round(where * scale), scale // edge, scale - scale // edge) / scale
    mids = refined[np.round((spans + at) * scale).astype(np.intp) % len(refined)]
    controls = np.insert(curve.controls, spans + 1, mids, axis=0)
    fixed = np.insert(curve.fixed, spans + 1, False)
    # Spans before shift by the insertions before them; a split span maps its two
    # parts onto two spans.
    before = np.searchsorted(spans, k, side="left")
    hit = np.minimum(np.searchsorted(spans, k), len(spans) - 1)
    split = spans[hit] == k
    cut = at[hit]
    inner = np.where(f < cut, f / cut, 1.0 + (f - cut) / (1.0 - cut))
    u = k + before + np.where(split, inner, f)
    return _Curve(controls, u.astype(np.float64), curve.closed, fixed)


def _remove(curve: _Curve, spans: IntArray) -> _Curve:
    """Drop a free control point of each of ``spans`` (a loop where no point sees it
    comes from too many control points there); parameters follow the merge."""
    m = len(curve.controls)
    drop = []
    for k in spans.tolist():  # a handful of spans
        for j in ((k + 1) % m, k):
            if not curve.fixed[j] and j not in drop:
                drop.append(j)
                break
    # An open piece from a closed stroke's one corner back to it starts where it ends:
    # it needs a third control point to stay a curve.
    loop = not curve.closed and bool((curve.controls[0] == curve.controls[-1]).all())
    keep_min = 3 if curve.closed or loop else 2
    drop = sorted(drop)[: max(m - keep_min, 0)]
    if not drop:
        return curve
    idx = np.asarray(drop, dtype=np.intp)
    u = curve.u.copy()
    n_spans = m if curve.closed else m - 1
    for j in idx[::-1].tolist():  # merge spans j - 1 and j
        k = np.floor(u).astype(np.intp)
        left = (j - 1) % n_spans
        if curve.closed and j == 0:
            u = np.where(k == n_spans - 1, (u - (n_spans - 1)) / 2 + (n_spans - 2), u)
            u = np.where(k == 0, (n_spans - 2) + 0.5 + u / 2, u - 1.0)
        else:
            merged = (k == left) | (k == j)
            u = np.where(merged, left + (u - left) / 2, np.where(k > j, u - 1.0, u))
        n_spans -= 1
        u = np.mod(u, n_spans) if curve.closed else u
    return _Curve(np.delete(curve.controls, idx, axis=0), u, curve.closed,
                  np.delete(curve.fixed, idx))  # fmt: skip


def _moving_mean(r: FloatArray, w: int, closed: bool) -> FloatArray:
    """Mean of ``r`` over ``w`` consecutive points centred at each (clamped at open ends)."""
    n = len(r)
    half = w // 2
    idx = np.arange(n)[:, None] + np.arange(-half, half + 1)[None, :]
    idx = np.mod(idx, n) if closed else np.clip(idx, 0, n - 1)
    return r[idx].mean(axis=1)


def _misfit(st: _State, closed: bool, sigma: float, tolerance: float, spans: int) -> FloatArray:
    """Per point, how far the fit misses systematically: the largest z-score of the
    moving means of the signed residuals (``MISFIT_WINDOWS``) beyond ``MISFIT_Z``,
    else 0; only in spans holding ``MISFIT_POINTS`` points."""
    n = len(st.signed)
    score = np.zeros(n)
    for w, z_max in zip(MISFIT_WINDOWS, MISFIT_Z, strict=True):
        if n < 2 * w:
            continue
        mean = np.abs(_moving_mean(st.signed, w, closed))
        z = mean / (sigma / np.sqrt(w))
        hit = (z > z_max) & (mean > MISFIT_FLOOR * tolerance)
        score = np.maximum(score, np.where(hit, z, 0.0))
    k = np.clip(np.floor(st.u).astype(np.intp), 0, spans - 1)
    count = np.bincount(k, minlength=spans)
    return np.where(count[k] >= MISFIT_POINTS, score, 0.0)


def _near(u: FloatArray, hold: NDArray[np.bool_], closed: bool, m: int) -> NDArray[np.bool_]:
    """The points within ``REACH`` spans of a held point (where its bump may reach)."""
    if not hold.any():
        return np.zeros(len(u), dtype=bool)
    lag = u[:, None] - u[hold][None, :]
    if closed:
        lag = (lag + m / 2) % m - m / 2
    return np.abs(lag).min(axis=1) <= REACH


def _stray_spans(st: _State, depth: int) -> IntArray:
    """Spans with refined points too far from the stroke (see :meth:`_Fitter.strays`)."""
    return np.unique(np.flatnonzero(st.stray > 0) // 2**depth)


def fit_curve(
    points: ArrayLike,
    tolerance: float,
    *,
    closed: bool = False,
    scheme: str | Scheme = "circle-four-point",
    depth: int = DEPTH,
    ends: tuple[ArrayLike, ArrayLike] | None = None,
    tangents: tuple[ArrayLike | None, ArrayLike | None] = (None, None),
    free_ends: tuple[bool, bool] = (False, False),
    start_controls: int | None = None,
    sigma: float | None = None,
) -> tuple[FloatArray, FloatArray, float]:
    """Fit one smooth piece: the control polygon whose refined curve is within ``tolerance``.

    First the least-squares fit (:class:`_Fitter`) gets control points where its
    residuals show a systematic misfit (:func:`_misfit`); then the points still
    farther than ``FIT_SHARE`` tolerances are held at that distance (an active set,
    as a penalty: the smallest change of the fit that keeps the promise), and where
    that bump moves the curve by more than ``BUMP`` times what the points ask for,
    control points are added next to them to make it narrower.

    Parameters
    ----------
    points : (n, 2) float
    tolerance : float
        Every point ends up within this distance of the refined curve.
    closed : bool
    scheme : str or Scheme
        An interpolating scheme (its curve passes through the control points).
    depth : int
        Refinement depth of the curve the points are measured against.
    ends : pair of (2,) float, optional
        Open pieces: fixed end points (default: the first and last input point).
    tangents : pair of (2,) float or None
        Open pieces: fixed end tangents (direction of travel), as ``fixed-direction``.
    free_ends : pair of bool
        Open pieces: let that end point move with the fit (a stroke's own ends).
    sigma : float, optional
        The jitter of the points (default :func:`noise_sigma` of them).

    Returns
    -------
    controls : (m, 2) float
    refined : (N, 2) float
    deviation : float
        Largest distance of an input point from ``refined``.
    """
    return _drive(
        _fit_curve(
            points,
            tolerance,
            closed=closed,
            scheme=scheme,
            depth=depth,
            ends=ends,
            tangents=tangents,
            free_ends=free_ends,
            start_controls=start_controls,
            sigma=sigma,
        )
    )


def _fit_curve(
    points: ArrayLike,
    tolerance: float,
    *,
    closed: bool = False,
    scheme: str | Scheme = "circle-four-point",
    depth: int = DEPTH,
    ends: tuple[ArrayLike, ArrayLike] | None = None,
    tangents: tuple[ArrayLike | None, ArrayLike | None] = (None, None),
    free_ends: tuple[bool, bool] = (False, False),
    start_controls: int | None = None,
    sigma: float | None = None,
) -> _Gen[tuple[FloatArray, FloatArray, float]]:
    """:func:`fit_curve` as a generator of refinement requests (:func:`_gather`)."""
    p = np.asarray(points, dtype=np.float64)
    sch = get_scheme(scheme)
    end_conds = tuple(
        EndCondition(EndKind.FIXED_DIRECTION, tuple(float(x) for x in np.asarray(t)))
        if t is not None
        else EndCondition(EndKind.CONSTANT_CURVATURE if sch.name != "chaikin" else sch.default_end)
        for t in tangents
    )
    fixed_ends = None if ends is None else (np.asarray(ends[0]), np.asarray(ends[1]))
    loop = not closed and norm(p[-1] - p[0]) <= 1e-9 * (np.ptp(p, axis=0).max() + 1)
    if fixed_ends is not None and not closed:
        loop = bool(norm(fixed_ends[1] - fixed_ends[0]) <= 1e-9 * np.ptp(p, axis=0).max())
    # An open piece that ends where it starts (a closed stroke with one corner) needs a
    # control point besides its two ends to be a curve at all.
    min_m = max(sch.min_points_closed, 3) if closed else 3 if loop else 2
    turning = _turning(p, closed)
    quarters = int(turning[2] / (0.5 * np.pi))  # a control span per quarter turn
    m = start_controls or (max(4, quarters) if closed or loop else 2 + quarters)
    m = max(min(m, len(p) // 3, MOST_START), min_m)
    curve = _initial(p, closed, m, fixed_ends, turning)
    if not closed:
        curve.fixed[0], curve.fixed[-1] = not free_ends[0], not free_ends[1]
    sig = max(noise_sigma(p, closed) if sigma is None else sigma, SIGMA_FLOOR * tolerance)
    aim = FIT_SHARE * tolerance
    held_at = aim - HOLD_MARGIN * tolerance
    fit = _Fitter(p, sch, depth, end_conds, closed, tolerance)
    most = max(min_m, len(p) // 3)
    st = yield from fit.evaluate(curve)
    if not np.isfinite(st.dist).all():  # e.g. the start's window means all one point
        return (yield from _interpolate(p, closed, sch, depth, end_conds, fixed_ends))
    # 1. Least squares, control points added where the fit misses systematically.
    for _round in range(ROUNDS):
        st = yield from fit.run(curve, st, ITERATIONS)
        curve.u = st.u
        spans = len(curve.controls) - (0 if closed else 1)
        stray = _stray_spans(st, depth)
        score = _misfit(st, closed, sig, tolerance, spans)
        if len(curve.controls) >= most or not (score.any() or len(stray)):
            break
        grown = _remove(curve, stray) if len(stray) else None
        curve = grown if grown is not None else _insert(curve, st.refined, depth, score)
        st = yield from fit.evaluate(curve)
        if not np.isfinite(st.dist).all():
            return (yield from _interpolate(p, closed, sch, depth, end_conds, fixed_ends))
    # 2. The promise: hold the points beyond the aim at it; narrow too wide a bump.
    free_st = st
    free_curve = _Curve(curve.controls.copy(), curve.u.copy(), closed, curve.fixed.copy())
    excess = max(float(st.dist.max()) - aim, 0.0) if len(p) else 0.0
    allowed = BUMP * excess + BUMP_FLOOR * tolerance
    hold = np.zeros(len(p), dtype=bool)
    side = np.zeros(len(p))
    for _round in range(ROUNDS):
        for _pass in range(HOLD_PASSES):
            far = st.dist > aim
            if not far.any() and (_pass or not hold.any()):
                break
            side = np.where(far & ~hold, np.sign(st.signed), side)
            hold |= far
            st = yield from fit.run(curve, st, ITERATIONS, hold, side, held_at)
            curve.u = st.u
            # Release the points the curve now leaves inside by itself.
            hold &= side * st.signed >= held_at - 1e-3 * tolerance
        stray = _stray_spans(st, depth)
        moved = np.abs(st.signed - free_st.signed)  # the curve's move along its normal
        moved = np.where(_near(st.u, hold, closed, len(curve.controls)), moved, 0.0)
        worst = float(st.dist.max()) if len(p) else 0.0
        if worst <= aim and not len(stray) and (moved.max() <= allowed or not hold.any()):
            return curve.controls, st.refined, worst
        if len(curve.controls) >= max(len(p) // 2, min(len(p) - 2, 6)):  # about one per point
            break
        if len(stray):
            curve = _remove(curve, stray)
        else:
            # Narrow the bumps: a control point next to each held (or still far) point,
            # in the free fit (a bent curve that missed would only bend further).
            cause = free_st.dist > aim
            need = np.where(cause if cause.any() else hold | (st.dist > aim), moved + st.dist, 0.0)
            free_now = yield from fit.evaluate(free_curve)
            free_curve.u = free_now.u
            free_curve = _insert(free_curve, free_now.refined, depth, need, NARROW_EDGE)
            curve = _Curve(free_curve.controls.copy(), free_curve.u.copy(), closed,
                           free_curve.fixed.copy())  # fmt: skip
            hold[:] = False
        st = yield from fit.evaluate(curve)
        if not np.isfinite(st.dist).all():
            break
    return (yield from _interpolate(p, closed, sch, depth, end_conds, fixed_ends))


def _interpolate(
    p: FloatArray,
    closed: bool,
    sch: Scheme,
    depth: int,
    end_conds: Any,
    fixed_ends: Any,
) -> _Gen[tuple[FloatArray, FloatArray, float]]:
    """The last resort: the scheme's curve through the input points themselves."""
    controls = p.copy()
    if fixed_ends is not None and not closed:
        controls[0], controls[-1] = fixed_ends
    refined = yield from _refined(controls, closed, sch, depth, end_conds)
    return controls, refined, 0.0


# --------------------------------------------------------------------------- lines


def _line_fit(points: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Total least squares line: centroid and unit direction (the principal axis of
    the points' scatter, in closed form; pointing from the first point to the last)."""
    c = points.mean(axis=0)
    q = points - c
    sxx, sxy, syy = (q[:, 0] * q[:, 0]).sum(), (q[:, 0] * q[:, 1]).sum(), (q[:, 1] * q[:, 1]).sum()
    big = 0.5 * (sxx + syy) + np.sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy)
    d = np.array([big - syy, sxy] if sxx >= syy else [sxy, big - sxx])  # no cancellation
    d = unit(d) if (d != 0).any() else np.array([1.0, 0.0])
    return c, _directed(d, points[-1] - points[0])


def _held_line_fit(points: FloatArray, limit: float) -> tuple[FloatArray, FloatArray]:
    """The total-least-squares line moved (offset and slope) just enough that the
    points beyond ``limit`` come to it: the line's own active set, as in
    :func:`fit_curve`'s step 2 (held points pulled to ``limit`` on their side, with
    weight ``PENALTY``), so that one point of the jitter a little beyond the
    tolerance does not cut a straight run. Returns the TLS line when no point is
    beyond ``limit``."""
    c, d = _line_fit(points)
    nrm = np.array([d[1], -d[0]])
    q = points - c
    x, y = dot(q, d), dot(q, nrm)
    held_at = limit - HOLD_MARGIN * limit
    hold = np.zeros(len(points), dtype=bool)
    side = np.zeros(len(points))
    coef = np.zeros(2)
    design = np.column_stack([np.ones_like(x), x])
    for _ in range(HOLD_PASSES):
        r = y - dot(design, coef)
        far = np.abs(r) > limit
        if not (far & ~hold).any():
            break
        side = np.where(far & ~hold, np.sign(r), side)
        hold |= far
        w = np.where(hold, PENALTY, 1.0)
        target = np.where(hold, y - side * held_at, y)
        coef = lstsq(design * np.sqrt(w)[:, None], target * np.sqrt(w))
    if not hold.any():
        return c, d
    return c + coef[0] * nrm, _unit(d + coef[1] * nrm)


def _offsets_from_line(points: FloatArray, c: FloatArray, d: FloatArray) -> FloatArray:
    q = points - c
    return np.abs(q[:, 0] * d[1] - q[:, 1] * d[0])


def find_lines(
    points: ArrayLike, closed: bool, tolerance: float, sigma: float | None = None
) -> list[tuple[int, int]]:
    """Straight runs of a corner-free piece, as ``(first, last)`` point indices.

    A point is the centre of a straight window when the points within
    ``LINE_WINDOW`` tolerances (and ``LINE_SPACINGS`` spacings) of it, by arc length,
    spread about their total-least-squares line by no more than ``LINE_SPREAD`` times
    the stroke's jitter (:func:`noise_sigma`): no curvature can be told from the
    noise there. Runs of such centres, with their windows, are the straight runs,
    grown while the next point stays within the jitter of the run's line, and kept
    when every point of them lies within ``LINE_SHARE`` of the tolerance of it.
    Closed pieces are not searched across their first point.
    """
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    if n < 5:
        return []
    sig = max(noise_sigma(p, closed) if sigma is None else sigma, 0.02 * tolerance)
    s, _ = _arc_length(p, False)
    spacing = float(np.median(np.diff(s)))
    length = max(LINE_WINDOW * tolerance, LINE_SPACINGS * spacing)
    if s[-1] < length:
        return []
    lo = np.searchsorted(s, s - length / 2, side="left")
    hi = np.searchsorted(s, s + length / 2, side="right")
    inside = (s - length / 2 >= 0) & (s + length / 2 <= s[-1])
    # Window moments from cumulative sums, about the stroke's centre (less cancellation).
    q = p - p.mean(axis=0)
    cols = np.column_stack([q[:, 0], q[:, 1], q[:, 0] ** 2, q[:, 0] * q[:, 1], q[:, 1] ** 2])
    cum = np.vstack([np.zeros(5), np.cumsum(cols, axis=0)])
    cnt = (hi - lo).astype(np.float64)
    mom = (cum[hi] - cum[lo]) / np.maximum(cnt, 1)[:, None]
    sxx = mom[:, 2] - mom[:, 0] ** 2
    sxy = mom[:, 3] - mom[:, 0] * mom[:, 1]
    syy = mom[:, 4] - mom[:, 1] ** 2
    lam = 0.5 * (sxx + syy) - np.sqrt(0.25 * (sxx - syy) ** 2 + sxy**2)
    straight = inside & (cnt >= 5) & (np.sqrt(np.maximum(lam, 0)) <= LINE_SPREAD * sig)
    if not straight.any():
        return []
    idx = np.flatnonzero(straight)
    cut = np.flatnonzero(np.diff(idx) > 1)
    starts = idx[np.concatenate([[0], cut + 1])]
    ends = idx[np.concatenate([cut, [len(idx) - 1]])]
    grown: list[tuple[int, int]] = []
    grow = min(2.5 * sig / np.sqrt(3.0), LINE_SHARE * tolerance)
    for a_c, b_c in zip(starts.tolist(), ends.tolist(), strict=True):
        # The centres' stretch and a quarter window beyond (half a window reaches
        # into the bends on either side).
        a = int(np.searchsorted(s, s[a_c] - length / 4, side="left"))
        b = int(np.searchsorted(s, s[b_c] + length / 4, side="right")) - 1
        if _curved(p[a : b + 1], sig):
            continue
        core = (a, b)
        c, d = _line_fit(p[a : b + 1])
        q = p - c
        signed = q[:, 0] * d[1] - q[:, 1] * d[0]
        mean3 = np.convolve(signed, np.ones(3) / 3, mode="same")
        far = (np.abs(signed) > LINE_SHARE * tolerance) | (np.abs(mean3) > grow)
        # Grow outwards while points stay near the line.
        left = far[:a][::-1]
        a -= int(np.argmax(left)) if left.any() else a
        right = far[b + 1 :]
        b += int(np.argmax(right)) if right.any() else n - 1 - b
        if _curved(p[a : b + 1], sig):
            a, b = core
        if s[b] - s[a] < length:
            continue
        if grown and a <= grown[-1][1]:
            # Overlapping windows of one line (its jitter made a window in between
            # look less straight): one run, when together they are still straight
            # and within the tolerance of their line; else they meet half way.
            lo_u = grown[-1][0]
            c, d = _held_line_fit(p[lo_u : b + 1], LINE_SHARE * tolerance)
            if not _curved(p[lo_u : b + 1], sig) and (
                _offsets_from_line(p[lo_u : b + 1], c, d).max() <= LINE_SHARE * tolerance
            ):
                grown[-1] = (lo_u, max(b, grown[-1][1]))
                continue
            mid = (a + grown[-1][1]) // 2
            grown[-1] = (grown[-1][0], mid)
            a = mid + 1
        grown.append((a, b))
    runs: list[tuple[int, int]] = []
    for a, b in grown:
        # A point too far from the line (an outlier of the jitter) cuts the run: it
        # is left to a short curved piece, within the tolerance; one the line can
        # reach by moving a little (its active set) does not.
        c, d = _held_line_fit(p[a : b + 1], LINE_SHARE * tolerance)
        cut_at = a + np.flatnonzero(
            _offsets_from_line(p[a : b + 1], c, d) > LINE_SHARE * tolerance
        )
        bounds = np.concatenate([[a - 2], cut_at, [b + 2]])
        for lo_b, hi_b in zip(bounds[:-1] + 2, bounds[1:] - 2, strict=True):
            if hi_b - lo_b >= 2 and s[hi_b] - s[lo_b] >= length / 3:
                runs.append((int(lo_b), int(hi_b)))
    return [_trimmed(s, lo, hi, LINE_TRIM * tolerance) for lo, hi in runs]


def _trimmed(s: FloatArray, lo: int, hi: int, by: float) -> tuple[int, int]:
    """A run shortened by arc length ``by`` at each end that meets a curve (not within
    2 points or ``3 by`` of its piece's ends, which are corners): the line test stops
    only once the bend shows above the jitter, past the tangent point."""
    n = len(s)
    # Not next to a corner either: a short curve between a line and a corner would
    # only grow.
    a = lo if lo <= 2 or s[lo] < 3 * by else int(np.searchsorted(s, s[lo] + by))
    b = (hi if hi >= n - 3 or s[-1] - s[hi] < 3 * by
         else int(np.searchsorted(s, s[hi] - by, side="right")) - 1)  # fmt: skip
    if s[b] - s[a] < 0.5 * (s[hi] - s[lo]):
        return lo, hi
    return a, b


def _curved(points: FloatArray, sigma: float) -> bool:
    """Whether a cubic tells a bend from the jitter: a term over 3 standard errors."""
    c, d = _line_fit(points)
    q = points - c
    x = dot(q, d)
    y = q[:, 0] * d[1] - q[:, 1] * d[0]
    half = 0.5 * float(np.ptp(x))
    if half <= 0 or len(points) < 6:
        return False
    xs = x / half
    design = np.column_stack([np.ones_like(xs), xs, xs * xs, xs * xs * xs])
    gram = matmul(design.T, design)
    coef = solve(gram, matmul(design.T, y[:, None])[:, 0])
    se = np.sqrt(np.diag(solve(gram, np.eye(4)))) * sigma
    return bool((np.abs(coef[2:]) > 3.0 * se[2:]).any())


# --------------------------------------------------------------------------- strokes


def _tangent_ends(refined: FloatArray) -> tuple[FloatArray, FloatArray]:
    """One-sided second-order tangents at the two ends of an open refined polyline."""
    if len(refined) < 3:
        d = _unit(refined[-1] - refined[0])
        return d, d
    t0 = _unit(-3 * refined[0] + 4 * refined[1] - refined[2])
    t1 = _unit(3 * refined[-1] - 4 * refined[-2] + refined[-3])
    return t0, t1


def _curve_piece(
    refined: FloatArray,
    controls: int,
    closed: bool,
    depth: int,
    tangents: tuple[FloatArray | None, FloatArray | None],
) -> _Piece:
    scale = 2**depth
    spans = controls if closed else controls - 1
    knots = np.arange(spans + (0 if closed else 1)) * scale
    n = len(refined)
    prev = refined[(knots - 1) % n] if closed else refined[np.maximum(knots - 1, 0)]
    nxt = refined[(knots + 1) % n] if closed else refined[np.minimum(knots + 1, n - 1)]
    t = _unit(nxt - prev)
    if not closed:
        t0, t1 = _tangent_ends(refined)
        t[0] = t0 if tangents[0] is None else _unit(np.asarray(tangents[0], dtype=np.float64))
        t[-1] = t1 if tangents[1] is None else _unit(np.asarray(tangents[1], dtype=np.float64))
    # Two control points and no end tangents: the scheme's curve is their chord.
    line = not closed and controls == 2 and tangents[0] is None and tangents[1] is None
    straight = np.full(len(knots) - (0 if closed else 1), line, dtype=bool)
    return _Piece(refined, knots, straight, t, t.copy(), controls)


def _line_piece(a: FloatArray, b: FloatArray, depth: int) -> _Piece:
    t = np.linspace(0.0, 1.0, 2**depth + 1)[:, None]
    d = _unit(b - a)
    return _Piece(a * (1 - t) + b * t, np.array([0, 2**depth]), np.array([True]),
                  np.array([d, d]), np.array([d, d]), 2)  # fmt: skip


def _intersect(
    c1: FloatArray, d1: FloatArray, c2: FloatArray, d2: FloatArray
) -> FloatArray | None:
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(den) < 1e-9:
        return None
    w = c2 - c1
    t = (w[0] * d2[1] - w[1] * d2[0]) / den
    return c1 + t * d1


def fit_stroke(
    points: ArrayLike,
    tolerance: float,
    *,
    closed: bool = False,
    scheme: str | Scheme = "circle-four-point",
    corner_angle: float = CORNER_ANGLE,
    depth: int = DEPTH,
) -> FittedStroke:
    """Fit one hand-drawn stroke: corners, straight runs, and smooth pieces between.

    Parameters
    ----------
    points : (n, 2) float
        The stroke's points in drawing order (consecutive repeats are dropped; a
        closed stroke's repeated first point too).
    tolerance : float
        Every input point ends up within this distance of ``points`` of the result.
    closed : bool
    scheme : str or Scheme
        An interpolating scheme for the smooth pieces (default circle-four-point [SD]).
    corner_angle : float
        Degrees; sharper turns (see :func:`find_corners`) are corners.
    depth : int
        Refined points per control span: ``2**depth``.

    Returns
    -------
    FittedStroke
    """
    return _drive(_fit_stroke(points, tolerance, closed=closed, scheme=scheme,
                              corner_angle=corner_angle, depth=depth))  # fmt: skip


def _fit_stroke(
    points: ArrayLike,
    tolerance: float,
    *,
    closed: bool = False,
    scheme: str | Scheme = "circle-four-point",
    corner_angle: float = CORNER_ANGLE,
    depth: int = DEPTH,
) -> _Gen[FittedStroke]:
    """:func:`fit_stroke` as a generator of refinement requests (:func:`_gather`)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise SchemeError(f"points must have shape (n, 2), not {p.shape}")
    if not np.isfinite(p).all():
        raise SchemeError("points must be finite")
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise SchemeError(f"tolerance must be a number > 0, not {tolerance!r}")
    sch = get_scheme(scheme)
    if not sch.interpolating:
        raise SchemeError(f"smooth needs an interpolating scheme; {sch.name} is not")
    keep = np.concatenate([[True], np.any(np.diff(p, axis=0) != 0, axis=1)])
    p = p[keep]
    if closed and len(p) > 1 and np.array_equal(p[0], p[-1]):
        p = p[:-1]
    if len(p) == 1:  # all points equal: a dot
        z = np.zeros((1, 2))
        return FittedStroke(p.copy(), False, np.array([0]), np.zeros(0, dtype=bool),
                            np.array([True]), z, z, 0.0, 1)  # fmt: skip
    if len(p) < 3:
        closed = False
    sigma = noise_sigma(p, closed)
    rotate_only = False
    corners = find_corners(p, closed, tolerance, corner_angle)
    if closed and not len(corners):
        runs = find_lines(p, False, tolerance, sigma)
        if runs:  # start at a straight run: then no run is cut by the first point
            corners = np.array([(runs[0][0] + runs[0][1]) // 2])
            rotate_only = True
    if closed and len(corners):
        p = np.roll(p, -int(corners[0]), axis=0)
        corners = np.mod(corners - corners[0], len(p))
        p = np.vstack([p, p[:1]])  # the pieces go round to the first corner again
        breaks = np.concatenate([corners, [len(p) - 1]])
        ring = False
    elif not closed:  # an open stroke is cut at its corners too
        inner = corners[(corners > 0) & (corners < len(p) - 1)]
        breaks = np.concatenate([[0], inner, [len(p) - 1]]).astype(np.intp)
        ring = False
    else:
        breaks = np.array([0])
        ring = closed
    n_pieces = 1 if ring else len(breaks) - 1
    # Per corner-free piece: its straight runs (local indices).
    segments: list[tuple[str, int, int]] = []  # (kind, first, last) in p's indices
    found: dict[int, tuple[int, int]] = {}  # per line segment, the run find_lines found
    for k in range(n_pieces):
        a = int(breaks[k])
        b = len(p) - 1 if ring else int(breaks[k + 1])
        runs = find_lines(p[a : b + 1], False, tolerance, sigma)
        at = a
        for ra0, rb0 in runs:
            ra, rb = ra0 + a, rb0 + a
            # Up to the piece's ends (corners) when the points left there lie within
            # the tolerance of the run's line: a line tolerates them, a short curve
            # between the corner and the line would only wiggle.
            line = _held_line_fit(p[ra : rb + 1], LINE_SHARE * tolerance)
            near = LINE_SHARE * tolerance
            if ra - at <= 2 or (at == a and _offsets_from_line(p[at:ra], *line).max() <= near):
                ra = at
            last_run = rb0 == runs[-1][1]
            if b - rb <= 2 or (
                last_run and _offsets_from_line(p[rb + 1 : b + 1], *line).max() <= near
            ):
                rb = b
            if ra > at:
                segments.append(("curve", at, ra))
            found[len(segments)] = (ra0 + a, rb0 + a)
            segments.append(("line", ra, rb))
            at = rb
        if at < b or (ring and not runs):
            segments.append(("curve", at, b))
    corner_at = set(breaks.tolist()) if not (ring or rotate_only) else set()
    if not closed:
        corner_at -= {0, len(p) - 1}
    # A line is fitted to its run's own points: the two or so it takes up towards a
    # corner may already turn (the corner's place is only known to a few points).
    lines = {
        i: _held_line_fit(p[fa : fb + 1], LINE_SHARE * tolerance) for i, (fa, fb) in found.items()
    }
    last = len(segments) - 1
    segments, found, lines, met = _meet_at_corners(
        p, segments, found, lines, closed and not ring, tolerance, corner_angle
    )
    corner_at |= met
    last = len(segments) - 1
    if rotate_only and last > 0 and segments[0][0] == segments[last][0] == "line":
        # One straight run cut by the start of the ring: one line for both halves.
        a0, b0 = found[0]
        a1, b1 = found[last]
        lines[0] = lines[last] = _held_line_fit(
            np.vstack([p[a0 : b0 + 1], p[a1 : b1 + 1]]), LINE_SHARE * tolerance
        )
    # Join points: corners and the ends of lines.
    n_seg = len(segments)
    joins: dict[int, FloatArray] = {}
    cyclic = closed and not ring
    for i, (_kind, a, b) in enumerate(segments):
        for end, idx in ((0, a), (1, b)):
            if idx in joins:
                continue
            nb = None
            if end == 1 and (i + 1 < n_seg or cyclic):
                nb = (i + 1) % n_seg
            if end == 0 and (i > 0 or cyclic):
                nb = (i - 1) % n_seg
            here = lines.get(i)
            there = lines.get(nb) if nb is not None else None
            point = p[idx]
            if here is not None and there is not None:
                x = _intersect(*here, *there)
                point = x if x is not None and norm(x - point) < 5 * tolerance else point
                if x is None or norm(x - p[idx]) >= 5 * tolerance:
                    c, d = here
                    point = c + dot(p[idx] - c, d) * d
            elif here is not None or there is not None:
                c, d = here if here is not None else there  # type: ignore[misc]
                point = c + dot(p[idx] - c, d) * d
            joins[idx] = point
    if cyclic:
        joins[len(p) - 1] = joins[0]
    # Lines now; the curve pieces' fits in lockstep (one refinement call per round).
    pieces: list[_Piece | None] = []
    devs: list[float] = []
    fits: list[_Gen[tuple[FloatArray, FloatArray, float]]] = []
    wanted: list[tuple[int, bool, tuple]] = []  # per fit: its piece, closed, end tangents
    for i, (kind, a, b) in enumerate(segments):
        if kind == "line":
            c, d = lines[i]
            pa, pb = joins[a], joins[b]
            if dot(pb - pa, d) < 0:
                d = -d
            piece = _line_piece(pa, pb, depth)
            off = _offsets_from_line(p[a : b + 1], pa, _unit(pb - pa))
            devs.append(float(off.max()))
            pieces.append(piece)
            continue
        devs.append(0.0)
        pieces.append(None)
        if ring:
            fits.append(_fit_curve(p, tolerance, closed=True, scheme=sch, depth=depth,
                                   sigma=sigma))  # fmt: skip
            wanted.append((i, True, (None, None)))
            continue
        # A line's direction carries over into the curve next to it, not across a
        # corner.
        has_prev = (i > 0 or cyclic) and a not in corner_at
        has_next = (i + 1 < n_seg or cyclic) and b not in corner_at
        prev_line = lines.get((i - 1) % n_seg) if has_prev else None
        next_line = lines.get((i + 1) % n_seg) if has_next else None
        t0 = None if prev_line is None else _directed(prev_line[1], p[b] - p[a])
        t1 = None if next_line is None else _directed(next_line[1], p[b] - p[a])
        free0 = free1 = False
        # A stroke's own ends (not corners, not lines): averaged, not the last point.
        start_at, end_at = joins.get(a, p[a]), joins.get(b, p[b])
        if a == 0 and not closed and t0 is None:
            start_at = _stroke_end(p[a : b + 1], tolerance)
        if b == len(p) - 1 and not closed and t1 is None:
            end_at = _stroke_end(p[a : b + 1][::-1], tolerance)
        fits.append(
            _fit_curve(
                p[a : b + 1],
                tolerance,
                scheme=sch,
                depth=depth,
                ends=(start_at, end_at),
                tangents=(t0, t1),
                free_ends=(free0, free1),
                sigma=sigma,
            )
        )
        wanted.append((i, False, (t0, t1)))
    done = (yield from _gather(fits)) if len(fits) > 1 else [(yield from fits[0])] if fits else []
    for (i, ring_piece, tangents), (controls, refined, dev) in zip(wanted, done, strict=True):
        pieces[i] = _curve_piece(refined, len(controls), ring_piece, depth, tangents)
        devs[i] = dev
    deviation = 0.0
    for dev in devs:
        deviation = max(deviation, dev)
    fitted = [pc for pc in pieces if pc is not None]
    return _assemble(fitted, closed, ring, corner_at_pieces(segments, corner_at), deviation)


def _segment_distance(points: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    ab = b - a
    den = float(dot(ab, ab))
    t = np.clip(dot(points - a, ab) / den, 0.0, 1.0) if den > 0 else np.zeros(len(points))
    return norm(points - (a + t[:, None] * ab))


def _meet_at_corners(
    p: FloatArray,
    segments: list[tuple[str, int, int]],
    found: dict[int, tuple[int, int]],
    lines: dict[int, tuple[FloatArray, FloatArray]],
    cyclic: bool,
    tolerance: float,
    corner_angle: float,
) -> tuple[list, dict, dict, set[int]]:
    """Two lines that turn by more than ``corner_angle`` with only a short curve
    between them, all of whose points lie within the tolerance of the two lines
    extended to their intersection, meet there at a corner: sparse points at a
    corner (a chord across it) can hide it from :func:`find_corners`' windows, and
    the lines tell it. Returns the segments, runs and lines renumbered, and the new
    corners (point indices)."""
    n_seg = len(segments)
    gone: set[int] = set()
    moved: dict[int, tuple[str, int, int]] = {}
    met: set[int] = set()
    limit = LINE_SHARE * tolerance
    for i, (kind, a, b) in enumerate(segments):  # a few segments
        before, after = (i - 1) % n_seg, (i + 1) % n_seg
        if kind != "curve" or not (cyclic or 0 < i < n_seg - 1) or n_seg < 3:
            continue
        if before not in lines or after not in lines or before in gone or after in gone:
            continue
        (c1, d1), (c2, d2) = lines[before], lines[after]
        d1 = _directed(d1, p[b] - p[segments[before][1]])
        d2 = _directed(d2, p[segments[after][2]] - p[a])
        if 360.0 * acos_turns(dot(d1, d2)) <= corner_angle:
            continue
        x = _intersect(c1, d1, c2, d2)
        if x is None:
            continue
        pa = c1 + dot(p[a] - c1, d1) * d1
        pb = c2 + dot(p[b] - c2, d2) * d2
        if dot(x - pa, d1) < -limit or dot(pb - x, d2) < -limit:
            continue  # the lines meet behind the curve's ends: no corner between
        q = p[a : b + 1]
        near = np.minimum(_segment_distance(q, pa, x), _segment_distance(q, x, pb))
        if near.max() > limit:
            continue
        k = a + int(np.argmin(norm(q - x)))
        k = min(max(k, a + 1), b - 1) if b - a >= 2 else a
        # At a closed stroke's seam the corner is its first point (and its repeat
        # p[-1]): the pieces do not wrap round through the end of the points.
        seam = cyclic and i in (0, n_seg - 1)
        k_end, k_start = (len(p) - 1, 0) if seam else (k, k)
        kb, ka = moved.get(before, segments[before]), moved.get(after, segments[after])
        moved[before] = (kb[0], kb[1], k_end)
        moved[after] = (ka[0], k_start, ka[2])
        gone.add(i)
        met.add(k_start)
    if not gone:
        return segments, found, lines, met
    keep = [i for i in range(n_seg) if i not in gone]
    renumber = {old: new for new, old in enumerate(keep)}
    segs = [moved.get(i, segments[i]) for i in keep]
    return (segs, {renumber[i]: v for i, v in found.items() if i in renumber},
            {renumber[i]: v for i, v in lines.items() if i in renumber}, met)  # fmt: skip


#: An open stroke's end is taken from a quadratic fitted to the points within this
#: many tolerances of it (and END_POINTS points at least).
END_WINDOW = 15.0
END_POINTS = 12


def _stroke_end(points: FloatArray, tolerance: float) -> FloatArray:
    """Where an open stroke's curve ends: its first point moved across the stroke onto
    a least-squares quadratic of the points near it (in the frame of their line), so
    that the end averages the jitter as the rest of the fit does; the end point
    itself carries a full sigma. The quadratic's end value has about 9 / k of the
    points' variance for k points (local polynomial regression at a boundary). Where
    that moves the end by more than ``tolerance`` (points too sparse for the window's
    turn to be a quadratic), the first point is the end."""
    s, _ = _arc_length(points, False)
    k = max(int(np.searchsorted(s, END_WINDOW * tolerance, side="right")), END_POINTS)
    q = points[: min(k, len(points))]
    if len(q) < END_POINTS:
        return points[0].copy()
    c, d = _line_fit(q)
    nrm = np.array([d[1], -d[0]])
    x, y = dot(q - c, d), dot(q - c, nrm)
    half = max(0.5 * float(np.ptp(x)), 1e-300)
    design = np.column_stack([np.ones_like(x), x / half, (x / half) * (x / half)])
    coef = lstsq(design, y)
    end = c + x[0] * d + float(dot(design[0], coef)) * nrm
    # Sparse points along a curve that turns within the window lie on no quadratic:
    # an end moved by more than the tolerance would break the promise at the end point.
    return end if np.hypot(*(end - points[0])) <= tolerance else points[0].copy()


def _directed(d: FloatArray, along: FloatArray) -> FloatArray:
    return d if dot(d, along) >= 0 else -d


def corner_at_pieces(segments: Sequence[tuple[Any, int, Any]], corner_at: Any) -> list[bool]:
    """Per piece, whether it starts at a corner."""
    return [a in corner_at for _, a, _ in segments]


def _assemble(
    pieces: list[_Piece], closed: bool, ring: bool, starts_corner: list[bool], deviation: float
) -> FittedStroke:
    if ring:
        pc = pieces[0]
        return FittedStroke(pc.points, True, pc.knots, pc.straight,
                            np.zeros(len(pc.knots), dtype=bool), pc.tangent_in, pc.tangent_out,
                            deviation, pc.controls)  # fmt: skip
    pts, knots, straight, corner, t_in, t_out = [], [], [], [], [], []
    base = 0
    for j, pc in enumerate(pieces):
        body = pc.points if j == 0 else pc.points[1:]
        shift = base if j == 0 else base - 1
        ks = pc.knots + shift
        if j == 0:
            knots.append(ks)
            corner.append([True] + [False] * (len(ks) - 1))
            t_in.append(pc.tangent_in)
            t_out.append(pc.tangent_out)
        else:
            knots.append(ks[1:])
            corner[-1][-1] = starts_corner[j]
            corner.append([False] * (len(ks) - 1))
            t_out[-1][-1] = pc.tangent_out[0]
            t_in.append(pc.tangent_in[1:])
            t_out.append(pc.tangent_out[1:].copy())
            t_out[-1] = t_out[-1]
        straight.append(pc.straight)
        pts.append(body)
        base = shift + len(pc.points)
    points = np.concatenate(pts)
    knots_a = np.concatenate(knots)
    corner_a = np.array([c for cs in corner for c in cs], dtype=bool)
    tin, tout = np.concatenate(t_in), np.concatenate(t_out)
    if not closed:
        corner_a[-1] = True
    if closed:  # the last point repeats the first: drop it, the last span wraps
        points = points[:-1]
        knots_a = knots_a[:-1]
        corner_a[0] = starts_corner[0]
        tin[0] = tin[-1]
        tin, tout, corner_a = tin[:-1], tout[:-1], corner_a[:-1]
    return FittedStroke(points, closed, knots_a, np.concatenate(straight), corner_a, tin, tout,
                        deviation, sum(pc.controls for pc in pieces))  # fmt: skip


# --------------------------------------------------------------------------- Béziers

#: Bézier arms are kept within these shares of their segment's chord: long arms make
#: a segment loop back, very short ones hide a cusp (issue 11).
ARM_MIN = 0.1
ARM_MAX = 0.75
#: Share of the tolerance a Bézier segment may differ from the refined curve.
BEZIER_SHARE = 0.1
#: Should the written path miss the tolerance, the Béziers are redone with these
#: shares (the first is BEZIER_SHARE), the last two after fits aiming RETRY closer.
RETRY_SHARES = (BEZIER_SHARE, BEZIER_SHARE / 2, BEZIER_SHARE / 6, BEZIER_SHARE / 6,
                BEZIER_SHARE / 6)  # fmt: skip
RETRY = 0.95
#: Least-squares / Newton rounds of the arm fit.
ARM_ITERATIONS = 8


@dataclass(frozen=True)
class Segments:
    """A stroke as an SVG path: cubic Bézier segments and straight lines.

    Attributes
    ----------
    start : (2,) float
    controls : (S, 3, 2) float
        Per segment: first control point, second control point, end point (a line
        has its end point in all three).
    straight : (S,) bool
        Lines (``L``) rather than cubics (``C``).
    closed : bool
    corner : (S,) bool
        Whether a segment starts at a corner (or at the start of an open path).
    """

    start: FloatArray
    controls: FloatArray
    straight: NDArray[np.bool_]
    closed: bool
    corner: NDArray[np.bool_]

    def sample(self, count: int = 64) -> FloatArray:
        """Points along the path (``count`` per segment), the start included."""
        if not len(self.controls):
            return self.start[None, :].copy()
        p0 = np.vstack([self.start, self.controls[:-1, 2]])
        t = np.linspace(0.0, 1.0, count + 1)[1:]
        pts = _bezier(p0, self.controls[:, 0], self.controls[:, 1], self.controls[:, 2], t)
        return np.vstack([self.start, pts.reshape(-1, 2)])


def _bezier(
    p0: FloatArray, p1: FloatArray, p2: FloatArray, p3: FloatArray, t: FloatArray
) -> FloatArray:
    """Cubic Bézier points ``(S, T, 2)`` at parameters ``t`` ``(T,)`` or ``(S, T)``."""
    t = np.broadcast_to(t, (len(p0), np.shape(t)[-1]))[..., None]
    s = 1.0 - t
    return (s * s * s * p0[:, None] + 3 * s * s * t * p1[:, None]
            + 3 * s * t * t * p2[:, None] + t * t * t * p3[:, None])  # fmt: skip


def _bezier_d(
    p0: FloatArray, p1: FloatArray, p2: FloatArray, p3: FloatArray, t: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """First and second derivatives at ``t`` ``(S, T)``."""
    t = t[..., None]
    s = 1.0 - t
    d1 = 3 * (s * s * (p1 - p0)[:, None] + 2 * s * t * (p2 - p1)[:, None]
              + t * t * (p3 - p2)[:, None])  # fmt: skip
    d2 = 6 * (s * (p2 - 2 * p1 + p0)[:, None] + t * (p3 - 2 * p2 + p1)[:, None])
    return d1, d2


def _fit_arms(q: FloatArray, t0: FloatArray, t1: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Cubics through the ends of each row of ``q`` ``(S, k, 2)`` with end tangents
    ``t0``, ``t1``; arms by least squares with Newton-corrected parameters
    (Schneider, *An algorithm for automatically fitting digitized curves*, Graphics
    Gems 1990), clamped to ``[ARM_MIN, ARM_MAX]`` chords. Returns controls and the
    largest distance of each row's points from its cubic."""
    p0, p3 = q[:, 0], q[:, -1]
    chord = norm(p3 - p0)
    seg = norm(np.diff(q, axis=1))
    cum = np.concatenate([np.zeros((len(q), 1)), np.cumsum(seg, axis=1)], axis=1)
    u = cum / np.maximum(cum[:, -1:], 1e-300)
    lo, hi = ARM_MIN * chord, ARM_MAX * chord
    alpha = beta = chord / 3
    for _ in range(ARM_ITERATIONS):
        s = 1.0 - u
        b1, b2 = 3 * s * s * u, 3 * s * u * u
        a1 = b1[..., None] * t0[:, None]
        a2 = -b2[..., None] * t1[:, None]
        base = (s * s * s + b1)[..., None] * p0[:, None] + (b2 + u * u * u)[..., None] * p3[
            :, None
        ]
        r = q - base
        c11 = np.einsum("ski,ski->s", a1, a1)
        c12 = np.einsum("ski,ski->s", a1, a2)
        c22 = np.einsum("ski,ski->s", a2, a2)
        x1 = np.einsum("ski,ski->s", a1, r)
        x2 = np.einsum("ski,ski->s", a2, r)
        det = c11 * c22 - c12 * c12
        ok = np.abs(det) > 1e-12 * np.maximum(c11 * c22, 1e-300)
        alpha = np.where(ok, (x1 * c22 - x2 * c12) / np.where(ok, det, 1), chord / 3)
        beta = np.where(ok, (c11 * x2 - c12 * x1) / np.where(ok, det, 1), chord / 3)
        alpha, beta = np.clip(alpha, lo, hi), np.clip(beta, lo, hi)
        p1, p2 = p0 + alpha[:, None] * t0, p3 - beta[:, None] * t1
        # Newton step on each parameter: the foot of each point on the cubic.
        pt = _bezier(p0, p1, p2, p3, u)
        d1, d2 = _bezier_d(p0, p1, p2, p3, u)
        diff = pt - q
        num = np.einsum("ski,ski->sk", diff, d1)
        den = np.einsum("ski,ski->sk", d1, d1) + np.einsum("ski,ski->sk", diff, d2)
        u = np.clip(u - np.divide(num, den, out=np.zeros_like(num), where=np.abs(den) > 0),
                    0.0, 1.0)  # fmt: skip
        u[:, 0], u[:, -1] = 0.0, 1.0
    p1, p2 = p0 + alpha[:, None] * t0, p3 - beta[:, None] * t1
    err = norm(_bezier(p0, p1, p2, p3, u) - q).max(axis=1)
    return np.stack([p1, p2, p3], axis=1), err


#: Refined points per segment (resampled) for the arm fit; passes of merging.
MERGE_WIDTH = 64
MERGE_PASSES = 6


def _span_rows(pts: FloatArray, closed: bool, a: IntArray, b: IntArray, width: int) -> FloatArray:
    """The refined polyline from index ``a`` to ``b`` (``b > a``; closed: may pass the
    end), resampled evenly in index to ``width + 1`` points per row."""
    n = len(pts)
    f = a[:, None] + (b - a)[:, None] * np.linspace(0.0, 1.0, width + 1)[None, :]
    i0 = np.floor(f).astype(np.intp)
    w = (f - i0)[..., None]
    i1 = (i0 + 1) % n if closed else np.minimum(i0 + 1, n - 1)
    return pts[i0 % n] * (1 - w) + pts[i1] * w


def _merged_knots(stroke: FittedStroke, tol: float) -> NDArray[np.bool_]:
    """Knots to keep: a knot goes when one cubic over its two neighbouring segments,
    with their outer tangents, stays within ``tol`` of the refined curve (never a
    corner or the end of a line; greedy, non-adjacent knots per pass)."""
    knots, n = stroke.knots, len(stroke.points)
    k = len(knots)
    keep = np.ones(k, dtype=bool)
    spans = k if stroke.closed else k - 1
    straight = stroke.straight[:spans]
    before = straight[(np.arange(k) - 1) % spans] if stroke.closed else np.r_[True, straight]
    after = straight[np.arange(k) % spans] if stroke.closed else np.r_[straight, True]
    removable = ~stroke.corner & ~before & ~after
    least = 4 if stroke.closed else 2
    for _ in range(MERGE_PASSES):
        kept = np.flatnonzero(keep)
        count = len(kept)
        if count <= least:
            break
        pos = np.arange(count) if stroke.closed else np.arange(1, count - 1)
        pos = pos[removable[kept[pos]]]
        if not len(pos):
            break
        a = kept[(pos - 1) % count]
        b = kept[(pos + 1) % count]
        b = np.where(b <= a, b + n, b)
        rows = _span_rows(stroke.points, stroke.closed, knots[a], np.where(
            b >= k, knots[b % k] + n, knots[np.minimum(b, k - 1)]), MERGE_WIDTH)  # fmt: skip
        _, err = _fit_arms(rows, stroke.tangent_out[a], stroke.tangent_in[b % k])
        gone = np.zeros(count, dtype=bool)
        for j in np.argsort(err, kind="stable").tolist():  # a few knots per pass
            if err[j] > tol or count - int(gone.sum()) <= least:
                break
            p = int(pos[j])
            if not (gone[(p - 1) % count] or gone[(p + 1) % count]):
                gone[p] = True
        if not gone.any():
            break
        keep[kept[gone]] = False
    return keep


def to_segments(stroke: FittedStroke, tolerance: float, share: float = BEZIER_SHARE) -> Segments:
    """Cubic Bézier segments (and lines) within ``share * tolerance`` of the
    stroke's refined curve: one per span, halved where that is not close enough.

    Both segments at a knot use its tangents, so joins are G1 except at corners;
    arms are bounded (``ARM_MIN``, ``ARM_MAX``), so no segment loops or hides a cusp.
    """
    pts = stroke.points
    n = len(pts)
    if n == 1:
        return Segments(pts[0].copy(), np.repeat(pts[None, :1], 3, axis=1), np.array([True]),
                        False, np.array([True]))  # fmt: skip
    tol = share * tolerance
    keep = _merged_knots(stroke, tol)
    kept = np.flatnonzero(keep)
    knots = stroke.knots[kept]
    k = len(knots)
    spans = k if stroke.closed else k - 1
    ends = np.append(knots[1:], knots[0] + n if stroke.closed else n - 1)[:spans]
    q = _span_rows(pts, stroke.closed, knots[:spans], ends, MERGE_WIDTH)
    t0 = stroke.tangent_out[kept][:spans]
    t1 = stroke.tangent_in[kept][(np.arange(spans) + 1) % k]
    straight = stroke.straight[kept[:spans]].copy()
    corner = stroke.corner[kept[:spans]].copy()
    order = np.arange(spans, dtype=np.float64)  # where each segment sits, for sorting
    out_c, out_s, out_o, out_k = [], [], [], []
    level = 0
    while len(q):
        controls, err = _fit_arms(q, t0, t1)
        controls[straight] = q[straight, -1][:, None, :]
        done = straight | (err <= tol) | (q.shape[1] <= 3)
        out_c.append(controls[done])
        out_s.append(straight[done])
        out_o.append(order[done])
        out_k.append(corner[done])
        if done.all():
            break
        # Halve the others at their middle refined point, with its central tangent.
        q, t0, t1, order = q[~done], t0[~done], t1[~done], order[~done]
        corner = np.concatenate([corner[~done], np.zeros(int((~done).sum()), dtype=bool)])
        half = (q.shape[1] - 1) // 2
        tm = _unit(q[:, half + 1] - q[:, half - 1])
        level += 1
        step = 1.0 / 2**level
        q = np.concatenate([q[:, : half + 1], q[:, half:]])
        t0, t1 = np.concatenate([t0, tm]), np.concatenate([tm, t1])
        order = np.concatenate([order, order + step])
        straight = np.zeros(len(q), dtype=bool)
    controls = np.concatenate(out_c)
    flags = np.concatenate(out_s)
    sort = np.argsort(np.concatenate(out_o), kind="stable")
    corners = np.concatenate(out_k)[sort]
    return Segments(pts[0].copy(), controls[sort], flags[sort], stroke.closed, corners)


def path_distance(points: ArrayLike, segments: Segments, samples: int = 64) -> FloatArray:
    """Distance of each point from the path (sampled densely; shapely's distance)."""
    import shapely

    line = segments.sample(samples)
    if len(line) < 2:
        return norm(np.asarray(points) - line[0])
    geom = shapely.LineString(np.vstack([line, line[:1]]) if segments.closed else line)
    out = shapely.distance(geom, shapely.points(np.asarray(points, dtype=np.float64)))
    return np.asarray(out, dtype=np.float64)


def smooth_stroke(
    points: ArrayLike,
    tolerance: float,
    *,
    closed: bool = False,
    scheme: str | Scheme = "circle-four-point",
    corner_angle: float = CORNER_ANGLE,
    depth: int = DEPTH,
) -> tuple[FittedStroke, Segments, float]:
    """:func:`fit_stroke` and :func:`to_segments`, checked against the input.

    Returns the fitted stroke, its path and the largest distance of an input point
    from the path. Should the path miss the tolerance (the Béziers add small errors
    to the refined curve's), the Béziers are redone closer to the refined curve
    (``RETRY_SHARES``), and then the fit with a tighter tolerance (``RETRY``).
    """
    return _drive(_smooth_stroke(points, tolerance, closed=closed, scheme=scheme,
                                 corner_angle=corner_angle, depth=depth))  # fmt: skip


def smooth_strokes(
    strokes: Sequence[ArrayLike],
    tolerance: float | Sequence[float],
    *,
    closed: bool | Sequence[bool] = False,
    scheme: str | Scheme | Sequence[str | Scheme] = "circle-four-point",
    corner_angle: float = CORNER_ANGLE,
    depth: int = DEPTH,
) -> list[tuple[FittedStroke, Segments, float]]:
    """:func:`smooth_stroke` of many strokes, fitted in lockstep: the same results, but
    one call of the scheme's steps per round serves every piece of every stroke.

    ``tolerance``, ``closed`` and ``scheme`` are one for all or one per stroke.

    Raises
    ------
    SchemeError
        The first stroke's (in order) that :func:`smooth_stroke` would raise, with
        ``polyline`` set to its index.
    """
    n = len(strokes)

    def each(value: Any, scalar: bool) -> list[Any]:
        return [value] * n if scalar else list(value)

    tols = each(tolerance, np.ndim(tolerance) == 0)
    flags = each(closed, isinstance(closed, bool | np.bool_))
    schemes = each(scheme, isinstance(scheme, str | Scheme))
    if not len(tols) == len(flags) == len(schemes) == n:
        raise SchemeError(f"{n} strokes need as many tolerances, closed flags and schemes")
    gens = [
        _smooth_stroke(p, t, closed=bool(c), scheme=s, corner_angle=corner_angle, depth=depth)
        for p, t, c, s in zip(strokes, tols, flags, schemes, strict=True)
    ]
    sizes = [len(np.asarray(p)) ** 2 for p in strokes]
    results = _drive(_gather(gens, LOCKSTEP, True, sizes, LOCKSTEP_POINTS2))
    for k, r in enumerate(results):
        if isinstance(r, SchemeError):
            raise SchemeError(r.message, k, rule=r.rule, predicate=r.predicate) from r
    return results


def _smooth_stroke(
    points: ArrayLike,
    tolerance: float,
    *,
    closed: bool = False,
    scheme: str | Scheme = "circle-four-point",
    corner_angle: float = CORNER_ANGLE,
    depth: int = DEPTH,
) -> _Gen[tuple[FittedStroke, Segments, float]]:
    """:func:`smooth_stroke` as a generator of refinement requests (:func:`_gather`)."""
    p = np.asarray(points, dtype=np.float64)
    aim = tolerance
    stroke = yield from _fit_stroke(p, aim, closed=closed, scheme=scheme,
                                    corner_angle=corner_angle, depth=depth)  # fmt: skip
    for attempt, share in enumerate(RETRY_SHARES):
        if attempt >= 3:
            aim *= RETRY
            stroke = yield from _fit_stroke(p, aim, closed=closed, scheme=scheme,
                                            corner_angle=corner_angle, depth=depth)  # fmt: skip
        segs = to_segments(stroke, tolerance, share)
        dist = path_distance(p, segs)
        worst = float(dist.max()) if len(dist) else 0.0
        if worst <= tolerance:
            break
    return stroke, segs, worst
