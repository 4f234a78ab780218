"""Circular arcs and lines fitted to polylines within a tolerance (``path_style: arcs``).

A cutter, a laser or a CAD program wants a curve as a few arcs and lines (G-code
``G2``/``G3``, a DXF ``LWPOLYLINE`` with bulges, SVG ``A`` and ``L``), joined
tangent-continuously (G1). This module fits such a chain to a polyline, one chain of
:class:`Arcs` per curve, so that every point of the polyline lies within the tolerance
of the chain and the chain within it of the polyline.

The method is the biarc fit (K. M. Bolton, *Biarc curves*, Computer-Aided Design 7,
1975; D. S. Meek and D. J. Walton, *Approximating smooth planar curves by arc splines*,
J. Comput. Appl. Math. 59, 1995): between two points with given unit tangents there
is a one-parameter family of pairs of arcs, tangent to each other where they meet; the
pair with equal tangent lengths ``d`` at both ends is taken. Its junction tangent is
along the line between the two tangent points, and when the two tangents belong to one
circle through both points the pair is that circle (one arc).

1. **Tangents** at the points (:func:`estimate_tangents`): at each point, of three
   estimates (the tangent there of the circle through it and its two neighbours, and of
   the circles through it and its next two on either side) the mean of the two that
   agree best. Each is exact on a circle and on a line; where a line meets an arc
   tangentially (a rounded rectangle) two of them are exact at the meeting point and at
   its neighbours, where one circle of three points takes in both line and arc.
2. **Greedy spans.** From the current start (a point, with the tangent the chain has
   there), the farthest end point is searched (doubling, then bisection over the end
   index) for each kind of piece: a line along the tangent; one arc; a biarc ending with
   the end point's tangent. A span is kept when every point of it lies within the
   tolerance of the piece and a few points along the piece lie within it of the span's
   polyline (of an edge, plus the sagitta of the piece's circle over that edge: the
   polyline of a circle's points is that much inside the circle). The piece that
   covers the most points per arc is taken; its end tangent is the next piece's start
   tangent, so every join is G1 by construction. A line ends at the foot of its last
   point on it (its direction stays the tangent); one arc is taken only to a point
   where its end tangent agrees with the point's to ``tol / chord`` (else the tangents
   drift along a chain of single arcs); a biarc whose two arcs lie on one circle is
   written as one arc.

   Each chain's fit is a generator that asks its questions (where would a line or one
   arc end with the tangent? do these pieces, to that end point, fit?) instead of
   computing the answers; a step's three searches (line, one arc, biarc) run side by
   side, and so do the chains of all the curves given at once (:func:`fit_arcs_each`,
   :func:`arcs_from_paths`): one round answers every question asked in shared arrays
   (:func:`_reply`). The decisions are each chain's own, so each curve comes out as it
   would alone, bit for bit; many curves cost a few hundred rounds, not a few hundred
   small numpy calls per piece of each.
3. **Corners.** With ``corner_angle``, a point where the polyline turns by more than
   that is a corner: the chain is cut there into pieces fitted on their own (no G1 at
   a corner).

Distances are algebraic (no trigonometry: the same bits on every CPU): a point's
distance from an arc is its distance from the arc's circle where its direction from
the centre lies within the arc (signs of cross products), else from the nearer end
point, all written in terms of the chord and the bulge so that flat arcs (huge radii)
lose no precision and a line is an arc of bulge 0.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Generator, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from circlesub.schemes import numerics
from circlesub.schemes.errors import SchemeError

FloatArray = NDArray[np.float64]

#: The largest bulge of one arc: tan(270 deg / 4) = 1 + sqrt(2). An arc of nearly a full
#: circle has its end points close together and its centre ill-defined by them.
MAX_BULGE = 1.0 + np.sqrt(2.0)
#: Points sampled inside each piece to check that it keeps near the polyline.
STRAY_SAMPLES = 8
#: Two arcs whose tangents agree to this (sine of the angle) lie on one circle.
COCIRCULAR = 1e-9
#: The largest angle (sine) between a single arc's end tangent and its end point's
#: tangent, whatever ``tol / chord`` allows.
SINGLE_SLACK = 0.02


@dataclass(frozen=True, eq=False)
class Arcs:
    """One curve as lines and circular arcs (a DXF LWPOLYLINE with bulges).

    Attributes
    ----------
    vertices : (m, 2) float
        For a closed curve ``vertices[-1] == vertices[0]``.
    bulges : (m - 1,) float
        Bulge of the piece ``vertices[k] -> vertices[k + 1]``: ``tan(theta / 4)`` of its
        signed turning angle, ``2 * sagitta / chord``; 0 is a line, positive turns
        counter-clockwise in the (x, y) coordinates as written.
    closed : bool
    """

    vertices: FloatArray
    bulges: FloatArray
    closed: bool

    @property
    def arc_count(self) -> int:
        """Pieces that are arcs (bulge not 0)."""
        return int(np.count_nonzero(self.bulges))

    @property
    def line_count(self) -> int:
        """Pieces that are lines (bulge 0)."""
        return int(len(self.bulges) - self.arc_count)

    def sample(self, count: int = 16) -> FloatArray:
        """Points along the curve: its first vertex, then ``count`` per piece (the
        last of each its end vertex)."""
        a, b = self.vertices[:-1, None], self.vertices[1:, None]
        t = np.arange(1, count + 1, dtype=np.float64) / count
        pts = _arc_points(a, b, self.bulges[:, None], t[None, :])  # (K, count, 2)
        return np.vstack([self.vertices[:1], pts.reshape(-1, 2)])

    def sample_within(self, spacing: float) -> tuple[FloatArray, float]:
        """Points along the curve, each piece cut into equal steps of its bulge, as many
        as keep every step at most ``spacing`` long along the curve (at most 4,096 a
        piece), and the longest step (a bound).

        At parameter ``t`` a piece of radius ``R`` moves ``4 R b / (1 + t^2 b^2)`` per
        unit of ``t`` (:func:`_arc_points`), at most ``4 R b = chord (1 + b^2)``; so a
        step of ``1 / n`` is at most ``chord (1 + b^2) / n`` long (a line's: its chord).
        """
        chord = numerics.norm(self.vertices[1:] - self.vertices[:-1])
        speed = chord * (1.0 + self.bulges * self.bulges)
        count = np.clip(np.ceil(speed / spacing), 1, 4096).astype(np.intp)
        k = np.repeat(np.arange(len(count)), count)
        t = (np.arange(len(k)) - np.repeat(np.cumsum(count) - count, count) + 1) / count[k]
        a, b = self.vertices[:-1][k], self.vertices[1:][k]
        pts = _arc_points(a, b, self.bulges[k], t)
        step = float((speed / count).max()) if len(count) else 0.0
        return np.vstack([self.vertices[:1], pts]), step

    def tangents(self) -> tuple[FloatArray, FloatArray]:
        """Each piece's unit tangent at its start and at its end, ``(K, 2)`` each."""
        a, b = self.vertices[:-1], self.vertices[1:]
        return _start_tangent(a, b, self.bulges), _end_tangent(a, b, self.bulges)

    def radii(self) -> FloatArray:
        """Each piece's radius, ``chord (1 + b^2) / (4 |b|)`` (inf for a line)."""
        chord = numerics.norm(self.vertices[1:] - self.vertices[:-1])
        b = np.abs(self.bulges)
        with np.errstate(divide="ignore"):
            return np.where(b > 0, chord * (1 + b * b) / (4 * np.where(b > 0, b, 1.0)), np.inf)


# ------------------------------------------------------------------ arc geometry


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


#: Turns a vector a quarter counter-clockwise, its coordinates swapped (:func:`_perp`).
_QUARTER = np.array([-1.0, 1.0])


def _perp(v: FloatArray) -> FloatArray:
    """``v`` turned a quarter counter-clockwise: ``(-y, x)`` (times -1 is exact)."""
    return v[..., ::-1] * _QUARTER


def bulge_of(a: FloatArray, tangent: FloatArray, b: FloatArray) -> FloatArray:
    """The bulge of the arc from ``a`` with unit ``tangent`` there through ``b``.

    Half the arc's turn is the angle ``phi`` from the tangent to the chord, and
    ``tan(phi / 2) = sin(phi) / (1 + cos(phi))``: ``cross(t, c) / (1 + t . c)``. Infinite
    (or NaN) where the chord points straight back along the tangent.
    """
    c = numerics.unit(b - a)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _cross(tangent, c) / (1.0 + numerics.dot(tangent, c))


def _half_turn(bulge: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``cos`` and ``sin`` of half the turn of arcs of ``bulge`` (``phi = 2 atan b``)."""
    bb = bulge * bulge
    return (1.0 - bb) / (1.0 + bb), 2.0 * bulge / (1.0 + bb)


def _start_tangent(a: FloatArray, b: FloatArray, bulge: FloatArray) -> FloatArray:
    """The unit tangent at the start: the chord turned back by half the turn."""
    c = numerics.unit(b - a)
    cos, sin = _half_turn(bulge)
    return cos[..., None] * c - sin[..., None] * _perp(c)


def _end_tangent(a: FloatArray, b: FloatArray, bulge: FloatArray) -> FloatArray:
    """The unit tangent at the end: the chord turned on by half the turn."""
    c = numerics.unit(b - a)
    cos, sin = _half_turn(bulge)
    return cos[..., None] * c + sin[..., None] * _perp(c)


def _arc_points(a: FloatArray, b: FloatArray, bulge: FloatArray, t: FloatArray) -> FloatArray:
    """Points of arcs ``a -> b`` of ``bulge`` at the parameters ``t`` (all broadcast;
    ``a``, ``b`` with a last axis of 2).

    The point at ``t`` ends the part of the arc whose bulge is ``t * bulge`` (``t = 1``:
    ``b``; evenly spaced in ``tan`` of a quarter of the turn, so the steps near the start
    are ``b / atan(b)`` times the mean, 2.05 times for 270 degrees): its chord from ``a`` is
    ``L t (1 + b^2) / (1 + t^2 b^2)`` long, the start tangent turned by half its turn.
    """
    tangent = _start_tangent(a, b, bulge)
    normal = _perp(tangent)
    chord = numerics.norm(b - a)
    tb = t * bulge
    q = 1.0 + tb * tb
    length = chord * t * (1.0 + bulge * bulge) / q
    cos, sin = (1.0 - tb * tb) / q, 2.0 * tb / q
    out = a + length[..., None] * (cos[..., None] * tangent + sin[..., None] * normal)
    return np.where((t == 1.0)[..., None], b, out)  # the end point exactly


def arc_distance(p: FloatArray, a: FloatArray, b: FloatArray, bulge: FloatArray) -> FloatArray:
    """The distance of each point ``p`` from its arc ``a -> b`` of ``bulge`` (broadcast).

    With ``w = p - m`` (``m`` the chord's midpoint, ``L`` its length, ``u`` its direction,
    ``n`` its left normal), ``k = 1 / r = 4 |b| / (L (1 + b^2))`` and ``g n = k (c - m)``
    (``c`` the centre; ``g = sign(b) (1 - b^2) / (1 + b^2)``), the distance from the
    circle is ``|k (w.w - L^2 / 4) - 2 g n.w| / (|k w - g n| + 1)``, which for ``b -> 0``
    is the distance from the chord's line. The point's direction from the centre lies
    within the arc where ``sign(b) (-k L/2 u x w + g (L/2 +- u.w)) >= 0`` (both for an
    arc of at most a half turn, either for more): the cross products of the end points'
    and the point's directions from the centre, divided by ``r^2``.
    """
    m = 0.5 * (a + b)
    chord = b - a
    L = numerics.norm(chord)
    u = np.divide(chord, L[..., None], out=np.zeros_like(chord), where=L[..., None] > 0)
    n = _perp(u)
    w = p - m
    bb = bulge * bulge
    sign = np.where(bulge < 0, -1.0, 1.0)
    k = 4.0 * np.abs(bulge) / np.where(L > 0, L * (1.0 + bb), 1.0)
    g = sign * (1.0 - bb) / (1.0 + bb)
    nw, uw, cw = numerics.dot(n, w), numerics.dot(u, w), _cross(u, w)
    e = k[..., None] * w - g[..., None] * n
    circle = np.abs(k * (numerics.dot(w, w) - 0.25 * L * L) - 2.0 * g * nw) / (
        numerics.norm(e) + 1.0
    )
    half = 0.5 * L
    first = sign * (-k * half * cw + g * (half + uw)) >= 0
    second = sign * (-k * half * cw + g * (half - uw)) >= 0
    inside = np.where(np.abs(bulge) > 1.0, first | second, first & second)
    ends = np.minimum(numerics.norm(p - a), numerics.norm(p - b))
    return np.where(inside, np.minimum(circle, ends), ends)


# ------------------------------------------------------------------ tangents


def estimate_tangents(points: ArrayLike, closed: bool = False) -> FloatArray:
    """Unit tangents at the points of one polyline (direction of travel).

    At each point, of the tangents there of three circles (through it and its two
    neighbours: the Bessel tangent of :func:`circlesub.schemes.bezier.tangents`; through
    it and its next two; through it and its two before: a neighbour's Bessel tangent
    mirrored in the chord between them), the mean of the two that agree best. At open
    ends, the one circle there is.
    """
    from circlesub.schemes.bezier import tangents

    p = np.asarray(points, dtype=np.float64)[:, :2]
    n = len(p)
    if n < 2:
        return np.zeros((n, 2))
    if n == 2 or (closed and n < 3):
        c = numerics.unit(p[1] - p[0])
        return np.vstack([c, c])
    bessel = tangents(p, np.array([0, n]), np.array([closed]))
    if closed:
        ahead, behind = np.roll(p, -1, axis=0), np.roll(p, 1, axis=0)
        b_ahead, b_behind = np.roll(bessel, -1, axis=0), np.roll(bessel, 1, axis=0)
    else:
        ahead, behind = np.vstack([p[1:], p[-1:]]), np.vstack([p[:1], p[:-1]])
        b_ahead = np.vstack([bessel[1:], bessel[-1:]])
        b_behind = np.vstack([bessel[:1], bessel[:-1]])
    forward = _mirror(b_ahead, numerics.unit(ahead - p))
    backward = _mirror(b_behind, numerics.unit(p - behind))
    if not closed:
        # Next to an end, the neighbour's tangent there is already one-sided: the point's
        # own Bessel tangent stands for the side that has no circle of three.
        forward[-2:] = bessel[-2:]
        backward[:2] = bessel[:2]
    # Of the three estimates (forward, centred, backward) the two that agree best: where a
    # line meets an arc, the point itself has both one-sided ones exact, and its
    # neighbours the centred one and the one on their own side.
    d_fb = numerics.norm(forward - backward)
    d_fc = numerics.norm(forward - bessel)
    d_cb = numerics.norm(bessel - backward)
    pair = np.where(
        ((d_fb <= d_fc) & (d_fb <= d_cb))[:, None],
        forward + backward,
        np.where((d_fc <= d_cb)[:, None], forward + bessel, bessel + backward),
    )
    mean = numerics.unit(pair)
    good = numerics.norm(mean) > 0.5  # the two do not nearly cancel
    out = np.where(good[:, None], mean, bessel)
    if not closed:
        out[0], out[-1] = bessel[0], bessel[-1]
    return out


def _mirror(t: FloatArray, c: FloatArray) -> FloatArray:
    """``t`` mirrored in the line of unit ``c``: ``2 (t . c) c - t``."""
    return 2.0 * numerics.dot(t, c)[:, None] * c - t


def corners_of(points: ArrayLike, closed: bool, angle: float) -> NDArray[np.bool_]:
    """Which points of a polyline turn by more than ``angle`` degrees (its edges'
    directions; an open polyline's ends are none)."""
    from circlesub.schemes.numerics import cos_sin_degrees

    p = np.asarray(points, dtype=np.float64)[:, :2]
    n = len(p)
    out = np.zeros(n, dtype=bool)
    if n < 3:
        return out
    before = p - np.roll(p, 1, axis=0)
    after = np.roll(p, -1, axis=0) - p
    cos, _ = cos_sin_degrees(angle)
    turn = numerics.dot(before, after) < float(cos) * numerics.norm(before) * numerics.norm(after)
    out[:] = turn
    if not closed:
        out[0] = out[-1] = False
    return out


# ------------------------------------------------------------------ the greedy fit


@dataclass
class _Piece:
    start: FloatArray  # (2,)
    end: FloatArray  # (2,)
    bulge: float


@dataclass(frozen=True, eq=False)
class _Chain:
    """Points ``p`` with unit tangents, fitted within ``tol``; ``ring``: ``p[-1] == p[0]``
    closes a ring, where the chain must end with its first tangent exactly."""

    p: FloatArray
    tangent: FloatArray
    tol: float
    ring: bool


LINE, SINGLE, BIARC = 0, 1, 2


@dataclass(frozen=True, eq=False)
class _Ask:
    """Whether the piece(s) of ``kind`` from ``here`` along unit ``towards`` (point ``s``
    of ``chain``) to its point ``e`` keep the tolerance."""

    kind: int
    here: FloatArray
    towards: FloatArray
    chain: _Chain
    s: int
    e: int


@dataclass(frozen=True, eq=False)
class _Look:
    """Which points after point ``s`` of ``chain`` a line from ``here`` along unit
    ``towards``, and one arc from there, would end at with their tangent (to the
    point's tangent within ``tol / chord``, at most :data:`SINGLE_SLACK`)."""

    here: FloatArray
    towards: FloatArray
    chain: _Chain
    s: int


#: Where the pieces of an ask are: the arrays of its group (:func:`_make`) and its row.
Made = tuple[NDArray[np.intp], FloatArray, FloatArray, FloatArray, int]
#: The answer to an :class:`_Ask`: whether the pieces fit, and where they are.
Answer = tuple[bool, Made]
#: What a :class:`_Look` sees: where a line, and where one arc, ends with the tangent
#: (indexed from ``s + 1``).
Sight = tuple[NDArray[np.bool_], NDArray[np.bool_]]
_T = TypeVar("_T")
#: A chain's search: it yields its questions and is sent their replies (an
#: :data:`Answer` to an :class:`_Ask`, a :data:`Sight` to a :class:`_Look`).
Talk = Generator["_Ask | _Look", Any, _T]
#: Whether the pieces of one kind to an end index fit, asked.
Test = Callable[[int], Talk[bool]]


def _reach(ok: Test, s: int, last: int) -> Talk[int]:
    """The farthest ``e`` in ``s + 1 .. last`` with ``ok(e)``, by doubling the step and
    then bisecting (``s``: none)."""
    good, step, bad = s, 1, last + 1
    while True:
        e = good + step
        if e > last:
            if good < last:
                if (yield from ok(last)):
                    return last
                bad = last
            break
        if not (yield from ok(e)):
            bad = e
            break
        good, step = e, step * 2
    while bad - good > 1:
        mid = (good + bad) // 2
        if (yield from ok(mid)):
            good = mid
        else:
            bad = mid
    return good


#: Tries back from the farthest fitting end for one whose tangent agrees.
AGREE_TRIES = 4


def _agreeing(e: int, s: int, agrees: NDArray[np.bool_], ok: Test) -> Talk[int]:
    """The last index in ``s + 1 .. e`` where ``agrees`` (indexed from ``s + 1``) and the
    piece fits (the last :data:`AGREE_TRIES` such), else ``s``."""
    for k in (s + 1 + np.flatnonzero(agrees[: e - s])[::-1][:AGREE_TRIES]).tolist():
        if (yield from ok(k)):
            return k
    return s


def _agree(a: FloatArray, b: FloatArray, tol: FloatArray | float) -> NDArray[np.bool_]:
    """Where unit tangents ``a`` and ``b`` agree (sine of the angle) to ``tol``."""
    return (np.abs(_cross(a, b)) <= tol) & (numerics.dot(a, b) > 0)


def _consider(
    options: list[tuple[float, int, list[_Piece], int]],
    s: int,
    agrees: NDArray[np.bool_],
    ok: Test,
    made: dict[int, Made],
    kind: int,
) -> Talk[None]:
    """The farthest end (beyond ``s``) whose tangent agrees and whose piece keeps the
    tolerance, searched only as far as the last end that agrees, added to ``options``."""
    if not agrees.any():
        return
    cap = s + 1 + int(np.flatnonzero(agrees)[-1])
    e = yield from _agreeing((yield from _reach(ok, s, cap)), s, agrees, ok)
    got = _pieces(made[e]) if e > s else None
    if got is not None:
        options.append((float(e - s), kind, got, e))


def _asker(
    kind: int, here: FloatArray, towards: FloatArray, chain: _Chain, s: int
) -> tuple[Test, dict[int, Made]]:
    """The test of one kind of piece from ``here``, and where the pieces it was
    answered with are (by end index)."""
    made: dict[int, Made] = {}

    def ok(e: int) -> Talk[bool]:
        fits, made[e] = yield _Ask(kind, here, towards, chain, s, e)
        return fits

    return ok, made


#: A chain's fit: it yields the questions of a round (its searches' at once) and is
#: sent their replies, in order.
Rounds = Generator[list["_Ask | _Look"], list[Any], _T]


def _together(searches: Sequence[Talk[Any]]) -> Rounds[list[Any]]:
    """Independent searches run side by side, each round asking the question each
    unfinished one asks; their results, in order."""
    results: list[Any] = [None] * len(searches)
    asked: dict[int, _Ask | _Look] = {}

    def advance(i: int, reply: Any) -> None:
        try:
            asked[i] = searches[i].send(reply)
        except StopIteration as done:
            results[i] = done.value

    for i in range(len(searches)):
        advance(i, None)
    while asked:
        now = list(asked.items())
        asked.clear()
        replies = yield [q for _, q in now]
        for (i, _), reply in zip(now, replies, strict=True):
            advance(i, reply)
    return results


def _fit_chain(chain: _Chain) -> Rounds[list[_Piece]]:
    """Greedy G1 pieces along the chain, asking (:func:`_reply`) where they may end and
    which fit: at each step, the searches of a line, one arc and a biarc side by side."""
    p, tangent = chain.p, chain.tangent
    last = len(p) - 1
    pieces: list[_Piece] = []
    at, direction, s = p[0].copy(), tangent[0].copy(), 0
    while s < last:
        here, towards = at, direction
        [(on_line, agrees)] = yield [_Look(here, towards, chain, s)]
        # (points covered per arc, preference, pieces, end index)
        options: list[tuple[float, int, list[_Piece], int]] = []
        line_ok, line_made = _asker(LINE, here, towards, chain, s)
        single_ok, single_made = _asker(SINGLE, here, towards, chain, s)
        biarc_ok, biarc_made = _asker(BIARC, here, towards, chain, s)
        *_, e = yield from _together(
            [
                _consider(options, s, on_line, line_ok, line_made, LINE),
                _consider(options, s, agrees, single_ok, single_made, SINGLE),
                _reach(biarc_ok, s, last),
            ]
        )
        got = _pieces(biarc_made[e]) if e > s else None
        if got is not None:
            options.append(((e - s) / len(got), BIARC, got, e))
        if not options:  # one span that nothing keeps within tol: the best there is
            got = _pieces(biarc_made[s + 1]) or [_Piece(here, p[s + 1].copy(), 0.0)]
            options.append((1.0, 3, got, s + 1))
        # Most points per arc; ties: a line, then one arc, then a biarc.
        _, kind, chosen, s = max(options, key=lambda o: (o[0], -o[1]))
        pieces.extend(chosen)
        end = chosen[-1]
        at = end.end.copy()
        if kind != LINE:
            direction = _end_tangent(end.start, end.end, np.array(end.bulge))
    return pieces


def _solve(chains: Sequence[_Chain]) -> list[list[_Piece]]:
    """The greedy pieces of every chain, the chains run side by side: each round
    replies to the questions every unfinished chain has asked, all in one
    :func:`_reply`."""
    runs = [_fit_chain(c) for c in chains]
    out: list[list[_Piece]] = [[] for _ in runs]
    pending: list[tuple[int, list[_Ask | _Look]]] = []

    def advance(i: int, replies: list[Any] | None) -> None:
        try:
            pending.append((i, next(runs[i]) if replies is None else runs[i].send(replies)))
        except StopIteration as done:
            out[i] = done.value

    for i in range(len(runs)):
        advance(i, None)
    while pending:
        asked, pending = pending, []
        replies = _reply([q for _, questions in asked for q in questions])
        at = 0
        for i, questions in asked:
            advance(i, replies[at : at + len(questions)])
            at += len(questions)
    return out


#: Points of the chains taken in by one group of questions (:func:`_reply`; bounded
#: memory: some 40 floats a point).
GROUP_POINTS = 1 << 16


def _reply(questions: Sequence[_Ask | _Look]) -> list[Any]:
    """The reply to each question (:func:`_answer_group`, :func:`_sight`)."""
    out: list[Any] = [None] * len(questions)
    asks = [(i, q) for i, q in enumerate(questions) if isinstance(q, _Ask)]
    looks = [(i, q) for i, q in enumerate(questions) if isinstance(q, _Look)]
    replies = [*_grouped(_answer_group, [q for _, q in asks]),
               *_grouped(_sight, [q for _, q in looks])]  # fmt: skip
    for (i, _), reply in zip([*asks, *looks], replies, strict=True):
        out[i] = reply
    return out


_Q = TypeVar("_Q", _Ask, _Look)


def _grouped(reply: Callable[[list[_Q]], list[_T]], questions: list[_Q]) -> list[_T]:
    """``reply`` to the questions in groups of at most about :data:`GROUP_POINTS` points
    of the chains."""
    sizes = [_points_of(q) for q in questions]
    if sum(sizes) <= GROUP_POINTS:
        return reply(questions) if questions else []
    ends = np.cumsum(sizes, dtype=np.intp)
    cuts: list[int] = (np.flatnonzero(np.diff(ends // GROUP_POINTS)) + 1).tolist()
    out: list[_T] = []
    for lo, hi in itertools.pairwise([0, *cuts, len(questions)]):
        out.extend(reply(questions[lo:hi]))
    return out


def _points_of(q: _Ask | _Look) -> int:
    """How many of its chain's points a question takes in."""
    return q.e - q.s if isinstance(q, _Ask) else len(q.chain.p) - 1 - q.s


def _sight(looks: list[_Look]) -> list[Sight]:
    """What each look sees (:class:`_Look`), all in one go: one arc's end tangent is
    the chord turned on by half the arc's turn (:func:`bulge_of`); a ring's last point,
    its seam, is left to a biarc (exactly G1)."""
    if not looks:
        return []
    ahead = np.concatenate([q.chain.p[q.s + 1 :] for q in looks])
    tangent = np.concatenate([q.chain.tangent[q.s + 1 :] for q in looks])
    counts = np.array([len(q.chain.p) - 1 - q.s for q in looks])
    owner = np.repeat(np.arange(len(looks)), counts)
    here = np.array([q.here for q in looks])[owner]
    towards = np.array([q.towards for q in looks])[owner]
    tol = np.array([q.chain.tol for q in looks])[owner]
    chord = np.maximum(numerics.norm(ahead - here), tol)
    slack = np.minimum(tol / chord, SINGLE_SLACK)
    on_line = _agree(towards, tangent, slack)
    bulge = bulge_of(here, towards, ahead)
    ends = _end_tangent(here, ahead, np.clip(np.nan_to_num(bulge), -1e3, 1e3))
    agrees = _agree(ends, tangent, slack)
    ring = np.array([q.chain.ring for q in looks])
    agrees[(np.cumsum(counts) - 1)[ring]] = False
    cuts = np.cumsum(counts)[:-1]
    return list(zip(np.split(on_line, cuts), np.split(agrees, cuts), strict=True))


def _make(asks: Sequence[_Ask]) -> tuple[NDArray[np.intp], FloatArray, FloatArray, FloatArray]:
    """The pieces of each ask: their number (0: none, 1, 2), and their starts, ends and
    bulges, (q, 2, 2), (q, 2, 2) and (q, 2), a single piece written twice.

    A line runs along the tangent to the foot of the end point (to the end point itself
    only at a chain's last point, where it must be the tangent); one arc runs from the
    tangent through the end point; a biarc is :func:`_biarcs`.
    """
    kind = np.array([a.kind for a in asks])
    here = np.array([a.here for a in asks])
    towards = np.array([a.towards for a in asks])
    end = np.array([a.chain.p[a.e] for a in asks])
    count = np.ones(len(asks), dtype=np.intp)
    a, b = np.repeat(here[:, None], 2, axis=1), np.repeat(end[:, None], 2, axis=1)
    bulge = np.zeros((len(asks), 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        line = kind == LINE
        if line.any():
            last = np.array([a.e == len(a.chain.p) - 1 for a in asks])[line]
            ring = np.array([a.chain.ring for a in asks])[line]
            tol = np.array([a.chain.tol for a in asks])[line]
            final = np.array([a.chain.tangent[-1] for a in asks])[line]
            h, t, q = here[line], towards[line], end[line]
            along = numerics.dot(q - h, t)
            c = numerics.unit(q - h)
            slack = np.where(ring, COCIRCULAR, np.minimum(tol / along, SINGLE_SLACK))
            tangential = _agree(c, t, slack) & (~ring | _agree(c, final, COCIRCULAR))
            count[line] = (along > 0) & (~last | tangential)
            foot = np.where(last[:, None], q, h + along[:, None] * t)
            b[line] = foot[:, None]
        single = kind == SINGLE
        if single.any():
            g = bulge_of(here[single], towards[single], end[single])
            count[single] = np.abs(g) <= MAX_BULGE
            bulge[single] = g[:, None]
        two = kind == BIARC
        if two.any():
            tangent = np.array([a.chain.tangent[a.e] for a in asks])[two]
            count[two], a[two], b[two], bulge[two] = _biarcs(
                here[two], towards[two], end[two], tangent
            )
    return count, a, b, bulge


def _biarcs(
    a: FloatArray, t0: FloatArray, b: FloatArray, t1: FloatArray
) -> tuple[NDArray[np.intp], FloatArray, FloatArray, FloatArray]:
    """The equal-tangent-length biarcs from ``a`` (tangent ``t0``) to ``b`` (``t1``), as
    :func:`_make` gives pieces: one arc where the two lie on one circle; none where
    there is none (or an arc would turn more than 270 degrees).

    ``d`` solves ``|v - d (t0 + t1)| = 2 d`` (``v = b - a``), the positive root written
    ``v.v / (v.t + sqrt((v.t)^2 + 2 (1 - t0.t1) v.v))`` without cancellation.
    """
    v = b - a
    vv = numerics.dot(v, v)
    vt = numerics.dot(v, t0 + t1)
    cos = numerics.dot(t0, t1)
    den = vt + np.sqrt(np.maximum(vt * vt + 2.0 * (1.0 - cos) * vv, 0.0))
    single = bulge_of(a, t0, b)
    end = _end_tangent(a, b, np.where(np.abs(single) <= MAX_BULGE, single, 0.0))
    one = (np.abs(single) <= MAX_BULGE) & _agree(end, t1, COCIRCULAR)
    d = (vv / den)[:, None]
    p1, p2 = a + d * t0, b - d * t1
    joint = 0.5 * (p1 + p2)
    tm = numerics.unit(p2 - p1)
    tm = np.where((numerics.norm(tm) > 0)[:, None], tm, t0)
    b1, b2 = bulge_of(a, t0, joint), bulge_of(joint, tm, b)
    pair = (np.abs(b1) <= MAX_BULGE) & (np.abs(b2) <= MAX_BULGE)
    count = np.where((vv > 0) & (den > 0), np.where(one, 1, 2 * pair), 0)
    starts = np.where(one[:, None, None], a[:, None], np.stack([a, joint], axis=1))
    ends = np.where(one[:, None, None], b[:, None], np.stack([joint, b], axis=1))
    bulges = np.where(one[:, None], single[:, None], np.stack([b1, b2], axis=1))
    return count, starts, ends, bulges


def _sagitta(bulge: FloatArray, chord: FloatArray, edge: FloatArray) -> FloatArray:
    """How far arcs (``bulge``, ``chord``) bulge from chords ``edge`` long of their own
    circles: ``k (L^2 / 4) / (1 + sqrt(1 - k^2 L^2 / 4))``, ``k`` the curvature (an edge
    longer than the diameter: the radius)."""
    k = 4.0 * bulge / np.where(chord > 0, chord * (1.0 + bulge * bulge), 1.0)
    q = 0.25 * edge * edge
    return k * q / (1.0 + np.sqrt(np.maximum(1.0 - k * k * q, 0.0)))


def _answer_group(asks: list[_Ask]) -> list[Answer]:
    """Whether each ask's pieces fit: every point of its span within the tolerance of
    them (:func:`_points_within`), and then the pieces within it of the span's polyline
    (:func:`_stray_within`, each piece in turn)."""
    count, a, b, bulge = _make(asks)
    fits = count > 0
    which = np.flatnonzero(fits)
    if len(which):
        spans = _spans(asks, which)
        fits[which] = _points_within(spans, count[which], a[which], b[which], bulge[which])
        for k in (0, 1):
            keep = fits[which] & (count[which] > k)
            if keep.any():
                fits[which[keep]] = _stray_within(
                    _subset(spans, keep), *(x[which[keep], k] for x in (a, b, bulge))
                )
    return [(f, (count, a, b, bulge, i)) for i, f in enumerate(fits.tolist())]


#: The spans of some asks, flattened (:func:`_spans`).
Spans = tuple[FloatArray, FloatArray, NDArray[np.intp], NDArray[np.intp], FloatArray]


def _spans(asks: list[_Ask], which: NDArray[np.intp]) -> Spans:
    """The spans of the asks ``which``, flattened: each edge's end (the span's points)
    and start (the span's polyline runs from ``here`` through them), the ask it is of,
    and each ask's first edge and tolerance."""
    span = [asks[i] for i in which.tolist()]
    inner = np.concatenate([q.chain.p[q.s + 1 : q.e + 1] for q in span])
    edges = np.array([q.e - q.s for q in span])
    first = np.r_[0, np.cumsum(edges)[:-1]]
    tail = np.empty_like(inner)
    tail[1:] = inner[:-1]
    tail[first] = np.array([q.here for q in span])
    tol = np.array([q.chain.tol for q in span])
    return inner, tail, np.repeat(np.arange(len(span)), edges), first, tol


def _subset(spans: Spans, keep: NDArray[np.bool_]) -> Spans:
    """The spans of the asks ``keep`` (a mask over the asks of ``spans``)."""
    inner, tail, owner, first, tol = spans
    if keep.all():
        return spans
    on = keep[owner]
    edges = np.bincount(owner[on], minlength=len(keep))[keep]
    first = np.r_[0, np.cumsum(edges)[:-1]]
    return inner[on], tail[on], np.repeat(np.arange(len(edges)), edges), first, tol[keep]


def _points_within(
    spans: Spans, count: NDArray[np.intp], a: FloatArray, b: FloatArray, bulge: FloatArray
) -> NDArray[np.bool_]:
    """Whether every point of each span lies within the tolerance of the ask's pieces
    (``count`` of them: (q, 2, 2), (q, 2, 2), (q, 2))."""
    inner, _, owner, first, tol = spans
    with np.errstate(divide="ignore", invalid="ignore"):
        near = arc_distance(inner, a[owner, 0], b[owner, 0], bulge[owner, 0])
        two = np.flatnonzero(count[owner] == 2)
        if len(two):
            o = owner[two]
            near[two] = np.minimum(
                near[two], arc_distance(inner[two], a[o, 1], b[o, 1], bulge[o, 1])
            )
    return np.bincount(owner[~(near <= tol[owner])], minlength=len(first)) == 0


def _stray_within(
    spans: Spans, a: FloatArray, b: FloatArray, bulge: FloatArray
) -> NDArray[np.bool_]:
    """Whether :data:`STRAY_SAMPLES` inner points of each ask's piece (one each: (q, 2),
    (q, 2), (q,)) lie within the tolerance of its span's polyline, an edge allowed the
    sagitta of the piece's circle over it (an arc through two points bulges from their
    chord by that much: a circle's points keep to the circle)."""
    inner, tail, owner, first, tol = spans
    t = np.arange(1, STRAY_SAMPLES + 1, dtype=np.float64) / (STRAY_SAMPLES + 1)
    samples = _arc_points(a[:, None], b[:, None], bulge[:, None], t)  # (q, S, 2)
    off = numerics.segment_distance(samples[owner], tail[:, None], inner[:, None])
    chord = numerics.norm(b - a)
    sag = _sagitta(np.abs(bulge)[owner], chord[owner], numerics.norm(inner - tail))
    stray = np.minimum.reduceat(off - sag[:, None], first, axis=0)
    return np.asarray((stray <= tol[:, None]).all(axis=1))


def _pieces(made: Made) -> list[_Piece] | None:
    """The pieces of one ask (None: there are none)."""
    count, a, b, bulge, i = made
    # Copies: a view would keep the whole round's arrays alive as long as the piece.
    return [
        _Piece(a[i, k].copy(), b[i, k].copy(), float(bulge[i, k])) for k in range(count[i])
    ] or None


# ------------------------------------------------------------------ entry points


def _merge_seam(pieces: list[_Piece]) -> list[_Piece]:
    """A ring's last and first pieces as one where they are one line or one arc across
    the seam (the seam is where the input happened to start): the ring then starts
    at the last piece's start."""
    if len(pieces) < 3:
        return pieces
    first, last = pieces[0], pieces[-1]
    b1, b2 = last.bulge, first.bulge
    if b1 == 0 and b2 == 0:
        t1 = numerics.unit(last.end - last.start)
        t2 = numerics.unit(first.end - first.start)
        if not _agree(t1, t2, COCIRCULAR):
            return pieces
        merged = 0.0
    else:
        if b1 * b2 <= 0 or b1 * b2 >= 1:
            return pieces
        k1 = 4 * b1 / (float(numerics.norm(last.end - last.start)) * (1 + b1 * b1))
        k2 = 4 * b2 / (float(numerics.norm(first.end - first.start)) * (1 + b2 * b2))
        if abs(k1 - k2) > COCIRCULAR * max(abs(k1), abs(k2)):
            return pieces
        merged = (b1 + b2) / (1 - b1 * b2)  # tan(theta1 / 4 + theta2 / 4)
        if abs(merged) > MAX_BULGE:
            return pieces
    return [_Piece(last.start, first.end, merged), *pieces[1:-1]]


@dataclass(frozen=True, eq=False)
class _Curve:
    """One curve's corner-free chains to fit, in coordinates scaled by ``2**-exponent``,
    and what it is when none of them has two points."""

    chains: list[_Chain]
    exponent: int
    closed: bool
    empty: Arcs


def _assemble(curve: _Curve, solved: list[list[_Piece]]) -> Arcs:
    """The curve of its chains' pieces (:func:`_solve`), a ring's seam merged."""
    vertices: list[FloatArray] = []
    bulges: list[float] = []
    for chain, pieces in zip(curve.chains, solved, strict=True):
        if chain.ring:
            pieces = _merge_seam(pieces)
        if not vertices:
            vertices.append(pieces[0].start)
        for piece in pieces:
            vertices.append(piece.end)
            bulges.append(piece.bulge)
    if not vertices:
        return curve.empty
    v = np.ldexp(np.array(vertices), curve.exponent) + 0.0  # (-0.0 written as 0.0)
    if curve.closed:
        v[-1] = v[0]
    return Arcs(v, np.array(bulges, dtype=np.float64), curve.closed)


#: Points of the chains of the curves fitted side by side (:func:`_fit_curves`), about:
#: memory bounded whatever the number of curves (50,000 small arcs under smooth: 847 MB
#: peak, 1.13 GB unbounded), rounds shared by enough chains to be whole-array work.
BLOCK_POINTS = 1 << 18


def _fit_curves(curves: Iterable[_Curve | Arcs]) -> list[Arcs]:
    """Every curve fitted (those that are already :class:`Arcs` as they are), the
    chains of many side by side (:func:`_solve`), in blocks of about
    :data:`BLOCK_POINTS` chain points; ``curves`` are made as the blocks need them."""
    out: list[Arcs] = []
    block: list[_Curve | Arcs] = []
    size = 0

    def fit() -> None:
        todo = [c for c in block if isinstance(c, _Curve)]
        solved = iter(_solve([chain for c in todo for chain in c.chains]))
        out.extend(
            c if isinstance(c, Arcs) else _assemble(c, [next(solved) for _ in c.chains])
            for c in block
        )
        block.clear()

    for curve in curves:
        block.append(curve)
        if isinstance(curve, _Curve):
            size += sum(len(chain.p) for chain in curve.chains)
        if size >= BLOCK_POINTS:
            fit()
            size = 0
    fit()
    return out


def fit_arcs(
    points: ArrayLike,
    tolerance: float,
    closed: bool = False,
    *,
    corner_angle: float | None = None,
    tangents: ArrayLike | None = None,
) -> Arcs:
    """Fit a polyline with few lines and circular arcs, G1 except at corners.

    Parameters
    ----------
    points : (n, 2) float
        (A third column is refused.)
    tolerance : float
        Every point lies within it of the result, and the result (sampled) within it of
        the polyline; > 0, in the points' units.
    closed : bool
        The last point joins the first (a repeat of the first at the end is dropped).
    corner_angle : float, optional
        Degrees: points where the polyline turns more are corners (no G1 there).
    tangents : (n, 2) float, optional
        Unit tangents at the points (else :func:`estimate_tangents`); with corners, a
        corner's tangent is not used.

    Returns
    -------
    Arcs
    """
    return _fit_curves([_arcs_curve(points, tolerance, closed, corner_angle, tangents)])[0]


def fit_arcs_each(
    polylines: Sequence[ArrayLike],
    tolerances: Sequence[float],
    closed: Sequence[bool],
    *,
    corner_angle: float | None = None,
) -> list[Arcs]:
    """:func:`fit_arcs` of each polyline (with its tolerance and ``closed``), all fitted
    side by side: the same curves, in a fraction of the time for many polylines."""
    return _fit_curves(
        _arcs_curve(p, t, c, corner_angle, None)
        for p, t, c in zip(polylines, tolerances, closed, strict=True)
    )


def _arcs_curve(
    points: ArrayLike,
    tolerance: float,
    closed: bool,
    corner_angle: float | None,
    tangents: ArrayLike | None,
) -> _Curve | Arcs:
    """:func:`fit_arcs`'s checks and chains (a polyline of fewer than two distinct
    points: its arcs)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise SchemeError("arcs are fitted to 2-d points, an (n, 2) array")
    if not np.isfinite(p).all():
        raise SchemeError("has a coordinate that is not finite", rule=SchemeError.NOT_FINITE)
    tol = float(tolerance)
    if not (np.isfinite(tol) and tol > 0):
        raise SchemeError(f"tolerance must be a number > 0, not {tol:g}")
    given = None if tangents is None else numerics.unit(np.asarray(tangents, dtype=np.float64))
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = (p[1:] != p[:-1]).any(axis=1)
    if closed and len(p) > 1 and (p[-1] == p[0]).all():
        keep[-1] = False
    p = p[keep]
    if given is not None:
        given = given[keep]
    if len(p) < 2:
        v = p if len(p) else np.zeros((0, 2))
        return Arcs(v.copy(), np.zeros(max(len(v) - 1, 0)), closed and len(v) > 0)
    if closed and len(p) == 2:
        closed = False
    # Work in coordinates scaled by a power of two into [-1, 1]: exact both ways, so
    # the vertices that are input points come out as they went in.
    exponent = int(np.frexp(float(np.abs(p).max()) or 1.0)[1])
    q = np.ldexp(p, -exponent)
    t_scaled = min(float(np.ldexp(tol, -exponent)), 4.0)
    corner = (
        corners_of(q, closed, corner_angle)
        if corner_angle is not None
        else np.zeros(len(q), dtype=bool)
    )
    chains = [
        _Chain(pts, tan, t_scaled, ring) for pts, tan, ring in _chains(q, closed, corner, given)
    ]
    return _Curve(chains, exponent, closed, Arcs(p[:1].copy(), np.zeros(0), False))


def _chains(
    q: FloatArray, closed: bool, corner: NDArray[np.bool_], given: FloatArray | None
) -> list[tuple[FloatArray, FloatArray, bool]]:
    """The corner-free runs of the polyline, each with its points' tangents; a closed
    polyline without corners is one ring (its first point repeated at its end)."""
    n = len(q)
    if closed and not corner.any():
        tan = estimate_tangents(q, True) if given is None else given
        return [(np.vstack([q, q[:1]]), np.vstack([tan, tan[:1]]), True)]
    if closed:  # start at the first corner, end there again
        first = int(np.flatnonzero(corner)[0])
        order = np.r_[np.arange(first, n), np.arange(first + 1)]
        q, corner = q[order], corner[order]
        given = None if given is None else given[order]
    cuts = np.flatnonzero(corner)
    bounds = [0, *[int(c) for c in cuts if 0 < c < len(q) - 1], len(q) - 1]
    out = []
    for a, b in itertools.pairwise(bounds):
        pts = q[a : b + 1]
        tan = estimate_tangents(pts) if given is None else given[a : b + 1].copy()
        if given is not None:  # a corner's given tangent is neither side's
            if corner[a]:
                tan[0] = estimate_tangents(pts[:3])[0]
            if corner[b]:
                tan[-1] = estimate_tangents(pts[-3:])[-1]
        out.append((pts, tan, False))
    return out


def fit_chains(
    chains: Sequence[tuple[ArrayLike, ArrayLike]],
    tolerance: float,
    closed: bool,
    ring: bool | None = None,
) -> Arcs:
    """Fit consecutive corner-free runs given with their unit tangents (each run's last
    point the next one's first; corners between them), as :func:`fit_arcs` does each.

    A closed curve of one run is a ring (unless ``ring`` is False: a corner at its
    start): its points need not repeat the first at the end, and the chain is G1 at its
    start too.
    """
    return _fit_curves([_chains_curve(chains, tolerance, closed, ring)])[0]


def _chains_curve(
    chains: Sequence[tuple[ArrayLike, ArrayLike]],
    tolerance: float,
    closed: bool,
    ring: bool | None,
) -> _Curve:
    """:func:`fit_chains`'s chains, scaled."""
    runs = [(np.asarray(p, dtype=np.float64), numerics.unit(np.asarray(t, dtype=np.float64)))
            for p, t in chains]  # fmt: skip
    every = np.vstack([p for p, _ in runs])
    # Scaled by a power of two alone: exact (as in fit_arcs).
    exponent = int(np.frexp(float(np.abs(every).max()) or 1.0)[1])
    t_scaled = min(float(np.ldexp(float(tolerance), -exponent)), 4.0)
    out: list[_Chain] = []
    ring = closed and len(runs) == 1 if ring is None else ring
    for pts, tan in runs:
        q = np.ldexp(pts, -exponent)
        keep = np.ones(len(q), dtype=bool)
        keep[1:] = (q[1:] != q[:-1]).any(axis=1)
        q, tan = q[keep], tan[keep]
        if ring:
            if len(q) > 1 and (q[-1] == q[0]).all():
                q, tan = q[:-1], tan[:-1]
            q, tan = np.vstack([q, q[:1]]), np.vstack([tan, tan[:1]])
        if len(q) >= 2:
            out.append(_Chain(q, tan, t_scaled, ring))
    empty = Arcs(np.ldexp(np.ldexp(every[:1], -exponent), exponent) + 0.0, np.zeros(0), False)
    return _Curve(out, exponent, closed, empty)


def arcs_deviation(arcs: Arcs, points: ArrayLike) -> float:
    """The largest distance of a point from the curve (exact, every piece measured)."""
    p = np.asarray(points, dtype=np.float64)[:, :2]
    if not len(p) or not len(arcs.bulges):
        if not len(p):
            return 0.0
        return float(numerics.norm(p - arcs.vertices[0]).max())
    a, b = arcs.vertices[:-1], arcs.vertices[1:]
    worst = 0.0
    for lo in range(0, len(p), 4096):  # bounded memory: 4096 points times the pieces
        chunk = p[lo : lo + 4096]
        d = arc_distance(chunk[:, None], a[None], b[None], arcs.bulges[None]).min(axis=1)
        worst = max(worst, float(d.max()))
    return worst


def arcs_from_path(path: object, tolerance: float) -> Arcs:
    """Arcs and lines within ``tolerance`` of a fitted stroke's path (lines and cubics,
    :class:`circlesub.schemes.fit.Path`), G1 where the path is, cut at its corners.

    Each cubic is sampled finely enough that its polyline is within a twentieth of the
    tolerance of it (``|B''| <= 6 max |second difference of its control points|``,
    chord error ``<= |B''| h^2 / 8`` at parameter step ``h``), with its exact unit
    tangents there; a line gives its two ends with its direction. The runs between
    corners are fitted by :func:`fit_chains`.
    """
    return arcs_from_paths([path], [tolerance])[0]


def arcs_from_paths(paths: Sequence[object], tolerances: Sequence[float]) -> list[Arcs]:
    """:func:`arcs_from_path` of each path with its tolerance, all fitted side by side:
    the same arcs, in a fraction of the time for many paths."""
    return _fit_curves(_path_curve(p, t) for p, t in zip(paths, tolerances, strict=True))


def _path_curve(path: object, tolerance: float) -> _Curve | Arcs:
    """:func:`arcs_from_path`'s runs of points and tangents, to fit."""
    from circlesub.schemes.fit import Path

    assert isinstance(path, Path)
    start = np.asarray(path.start, dtype=np.float64)
    controls = np.asarray(path.controls, dtype=np.float64)
    if not len(controls):
        return Arcs(start[None].copy(), np.zeros(0), False)
    p0 = np.vstack([start, controls[:-1, 2]])
    c1, c2, p3 = controls[:, 0], controls[:, 1], controls[:, 2]
    second = np.maximum(numerics.norm(p0 - 2 * c1 + c2), numerics.norm(c1 - 2 * c2 + p3))
    chord_error = float(tolerance) / 20
    steps = np.ceil(np.sqrt(6 * second / (8 * chord_error)))
    steps = np.where(path.straight, 1, np.clip(steps, 4, MAX_CUBIC_SAMPLES)).astype(np.intp)
    runs: list[tuple[FloatArray, FloatArray]] = []
    pts: list[FloatArray] = [start[None]]
    tan: list[FloatArray] = []
    for k in range(len(controls)):
        t = np.arange(steps[k] + 1, dtype=np.float64) / steps[k]
        if path.straight[k]:
            d = numerics.unit(p3[k] - p0[k])
            piece, dirs = np.vstack([p0[k], p3[k]]), np.vstack([d, d])
        else:
            s = 1.0 - t[:, None]
            tt = t[:, None]
            piece = s * s * s * p0[k] + 3 * s * s * tt * c1[k] + 3 * s * tt * tt * c2[k]
            piece = piece + tt * tt * tt * p3[k]
            piece[-1] = p3[k]
            d1 = s * s * (c1[k] - p0[k]) + 2 * s * tt * (c2[k] - c1[k]) + tt * tt * (p3[k] - c2[k])
            dirs = numerics.unit(d1)
            fallback = numerics.unit(np.vstack([c2[k] - p0[k], p3[k] - c1[k]]))  # an arm of 0
            dirs[0] = dirs[0] if numerics.norm(dirs[0]) > 0 else fallback[0]
            dirs[-1] = dirs[-1] if numerics.norm(dirs[-1]) > 0 else fallback[1]
        if k and path.corner[k]:  # a corner: the run so far ends here
            runs.append((np.vstack(pts), np.vstack(tan)))
            pts, tan = [piece[:1]], []
        if not tan:
            tan.append(dirs[:1])
        pts.append(piece[1:])
        tan.append(dirs[1:])
    runs.append((np.vstack(pts), np.vstack(tan)))
    closed = bool(path.closed)
    if closed and len(runs) > 1 and not bool(path.corner[0]):
        # The path's start is no corner: its first and last runs are one across it.
        first, last = runs[0], runs[-1]
        runs = [(np.vstack([last[0], first[0][1:]]), np.vstack([last[1], first[1][1:]])),
                *runs[1:-1]]  # fmt: skip
    ring = False if closed and len(runs) == 1 and bool(path.corner[0]) else None
    return _chains_curve(runs, tolerance, closed, ring)


#: The most points a cubic is sampled at for :func:`arcs_from_path`.
MAX_CUBIC_SAMPLES = 4096
