"""The fit of curve pieces: chains of cubics, split where they fail, merged where they can.

Every piece is a chain of cubic segments whose joins are G1 (:mod:`.joint`). The fit of
all the pieces of a drawing runs in rounds, each a few whole-array passes over all the
chains still at work:

1. a start: a segment per quarter turn of the piece, its arms by least squares
   (:func:`.cubic.fit`), split at its worst point while it misses the tolerance by far;
2. the *free* fit: the joint least squares of every chain;
3. the *held* fit: where points lie beyond the tolerance, they are held just inside it
   (an active set: the curve bends only as far as the promise asks);
4. a segment whose free fit *misfits* (its residuals run to one side for longer than
   the jitter explains) is cut at its middle, one whose held fit misses the promise
   (or strays from the stroke, or runs backward) at its worst point; then round again;
5. when no segment needs a cut, joins are removed where one segment fitted across
   both sides keeps the promise with no misfit; a chain whose merges break its fit
   goes back to before them; a chain that takes no merge is done.

A chain the rounds leave failing gets the last resort: joins at data points, split at
the worst point until every segment keeps the promise (P. J. Schneider's scheme,
Graphics Gems 1990, as Paper.js's ``simplify``): a data point as a join lies on the
curve, so the promise can always be kept.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from circlesub.schemes.fit import cubic, joint
from circlesub.schemes.fit.local import Strokes
from circlesub.schemes.fit.parameters import Parameters
from circlesub.schemes.fit.ragged import (
    FloatArray,
    IntArray,
    Runs,
    dot2,
    restarted_cumsum,
    runs,
    search,
)
from circlesub.schemes.numerics import atan2_turns, norm, segment_foot

#: How a piece's end is held: an open stroke's end (FREE: held only along its tangent at
#: the end point), a corner (its place), a line (its direction; its place slides along
#: the line) or a chunk's cut (place and direction).
FREE, CORNER, LINE, FIXED = 0, 1, 2, 3

BoolArray = np.ndarray


class State(NamedTuple):
    """The segments of all chains, sorted by (chain, first point); each chain's points
    are partitioned among its segments.

    Attributes
    ----------
    chain, first, last : (S,) int
    p0, t0, p3, t1 : (S, 2) float
        Ends and unit end tangents (direction of travel).
    a, b : (S,) float
        Arm lengths: ``p1 = p0 + a t0``, ``p2 = p3 - b t1``.
    fix0, fix1 : (S, 2) bool
        Whether the start (end) join keeps its place, its direction.
    slide0, slide1 : (S, 2) float
        The line a start (end) join slides along (NaN: none).
    s0 : (S,) float
        Arc length at the start join (the start's chord parameters).
    """

    chain: IntArray
    first: IntArray
    last: IntArray
    p0: FloatArray
    t0: FloatArray
    p3: FloatArray
    t1: FloatArray
    a: FloatArray
    b: FloatArray
    fix0: BoolArray
    fix1: BoolArray
    slide0: FloatArray
    slide1: FloatArray
    s0: FloatArray

    def take(self, keep: np.ndarray) -> State:
        return State(*(x[keep] for x in self))

    @staticmethod
    def cat(states: list[State]) -> State:
        return State(*(np.concatenate(x) for x in zip(*states, strict=True)))

    def sorted(self) -> State:
        return self.take(np.lexsort((self.first, self.chain)))

    def controls(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        p1 = self.p0 + self.a[:, None] * self.t0
        return self.p0, p1, self.p3 - self.b[:, None] * self.t1, self.p3

    def runs(self) -> Runs:
        return runs(self.first, self.last)

    def slides(self) -> tuple[FloatArray, FloatArray]:
        return self.slide0, self.slide1

    def to_chains(self, ring: BoolArray) -> tuple[joint.Chains, IntArray]:
        """The chains of these segments (only the chains that have some, in order) and
        the chain ids they stand for (``ring`` is per chain id)."""
        present, local = np.unique(self.chain, return_inverse=True)
        count = len(present)
        segments = np.concatenate([[0], np.cumsum(np.bincount(local, minlength=count))])
        starts = np.arange(len(self.first)) + local
        ends = segments[1:] + np.arange(count)  # each chain's last join
        last = segments[1:] - 1
        size = len(self.first) + count

        def joins_of(start: np.ndarray, end: np.ndarray, fill: float) -> np.ndarray:
            out = np.full((size, *start.shape[1:]), fill, dtype=start.dtype)
            out[starts], out[ends] = start, end[last]
            return out

        chains = joint.Chains(
            self.first,
            self.last,
            joins_of(self.p0, self.p3, 0.0),
            joins_of(self.t0, self.t1, 0.0),
            np.stack([self.a, self.b], axis=1),
            joins_of(self.fix0, self.fix1, True),
            segments.astype(np.intp),
            ring[present],
            joins_of(self.slide0, self.slide1, np.nan),
        )
        return chains, present

    def with_chains(self, ch: joint.Chains) -> State:
        j0, j1 = ch.segment_joins()
        return self._replace(
            p0=ch.joins[j0],
            t0=ch.tangents[j0],
            p3=ch.joins[j1],
            t1=ch.tangents[j1],
            a=ch.arms[:, 0],
            b=ch.arms[:, 1],
        )


def misfit(
    signed: FloatArray, r: Runs, sigma: FloatArray, tol: FloatArray, params: Parameters
) -> BoolArray:
    """Per run, whether its signed residuals show a systematic misfit: a moving mean over
    ``params.windows`` consecutive points beyond ``misfit_z`` standard errors of the
    jitter ``sigma`` (and beyond ``misfit_floor`` of the tolerance)."""
    out = np.zeros(len(r.count), dtype=bool)
    if not len(signed):
        return out
    c = restarted_cumsum(signed, r.start[r.count > 0])
    idx = np.arange(len(signed))
    local = idx - r.start[r.owner]
    for m in params.windows:
        at = local >= m - 1
        if not at.any():
            continue
        e = idx[at]
        before = np.where(local[at] >= m, c[np.maximum(e - m, 0)], 0.0)
        mean = np.abs(c[e] - before) / m
        limit = np.maximum(params.misfit_z * sigma / np.sqrt(m), params.misfit_floor * tol)
        out[r.owner[e][mean > limit[r.owner[e]]]] = True
    return out


class Fitter:
    """The curve pieces of a drawing, each fitted as a chain of cubics (module docstring).

    Parameters
    ----------
    pieces : list of (n, 2) float
    ring : list of bool
        Closed pieces (a closed stroke with no corner or line).
    tolerance, sigma : (C,) float
        Per piece, the tolerance and the jitter of its stroke.
    start, end : (kinds (C,) int, places (C, 2), directions (C, 2))
        How each open piece's ends are held (FREE, CORNER, LINE, FIXED).
    """

    def __init__(
        self,
        pieces: list[FloatArray],
        ring: list[bool],
        tolerance: FloatArray,
        sigma: FloatArray,
        start: tuple[np.ndarray, FloatArray, FloatArray],
        end: tuple[np.ndarray, FloatArray, FloatArray],
        params: Parameters,
    ) -> None:
        self.params = params
        self.st = st = Strokes(pieces, ring, np.asarray(tolerance, dtype=np.float64))
        self.n = len(pieces)
        self.tol = np.asarray(tolerance, dtype=np.float64)
        self.sigma = np.asarray(sigma, dtype=np.float64)
        self.tan = st.tangents(params.corner_window * self.tol)
        linked = np.append(st.owner[1:] == st.owner[:-1], False)
        self.line = cubic.Polyline(st.points, st.s, self.tan, linked)
        closed = st.closed
        self.start = tuple(np.asarray(x) for x in start)
        self.end = tuple(np.asarray(x) for x in end)
        free0 = ~closed & (self.start[0] == FREE)
        free1 = ~closed & (self.end[0] == FREE)
        self.anchor0 = np.where(free0[:, None], st.points[st.first], np.nan)
        self.anchor1 = np.where(free1[:, None], st.points[st.last], np.nan)

    # ------------------------------------------------------------ measures

    def measure(self, state: State, u: FloatArray) -> tuple[cubic.Fit, BoolArray]:
        """The errors of every segment, and which keep the promise (every point within
        the aim, the curve within it of the polyline, not running backward)."""
        f = cubic.measure(
            self.line, state.runs(), u, state.controls(), self._aim(state), state.slides()
        )
        aim = self.params.aim * self.tol[state.chain]
        return f, (f.worst <= aim) & (f.stray <= aim) & ~f.backward

    def residuals(self, state: State, u: FloatArray) -> cubic.Residuals:
        """Every point's residual (no stray: :meth:`measure` for the promise)."""
        return cubic.residuals(self.line, state.runs(), u, state.controls())

    def misfit(self, f: cubic.Fit | cubic.Residuals, state: State) -> BoolArray:
        chain = state.chain
        return misfit(f.signed, f.runs, self.sigma[chain], self.tol[chain], self.params)

    # ------------------------------------------------------------ the start

    def initial(self) -> State:
        """A segment per ``turn`` turns of each piece (turning summed in chunks of 10 T,
        signed within a chunk so that the jitter's turns cancel), at least two on a
        closed piece, at most one per ``min_points`` points; joins at data points."""
        st, tan, params = self.st, self.tan, self.params
        n = len(st.points)
        turn = np.zeros(n)
        i = np.arange(1, n)
        i = i[st.owner[i] == st.owner[i - 1]]
        turn[i] = atan2_turns(
            tan[i - 1, 0] * tan[i, 1] - tan[i - 1, 1] * tan[i, 0], dot2(tan[i - 1], tan[i])
        )
        signed = restarted_cumsum(turn, st.first)
        chunk = np.floor(st.s / (10.0 * self.tol[st.owner])).astype(np.intp)
        key = chunk + (int(chunk.max()) + 2) * st.owner if n else chunk
        edge = np.flatnonzero(np.diff(key) != 0) + 1
        starts, ends = np.concatenate([[0], edge]), np.concatenate([edge - 1, [n - 1]])
        mark = np.zeros(n)
        mark[ends] = np.abs(signed[ends] - signed[starts] + turn[starts])
        cum = restarted_cumsum(mark, st.first)
        total = cum[st.last]
        count = np.maximum(
            np.ceil(total / params.turn - 1e-9).astype(np.intp), np.where(st.closed, 2, 1)
        )
        count = np.minimum(count, np.maximum((st.last - st.first) // params.min_points, 1))
        # Breaks at equal shares of the turning (of the points where there is none).
        chain = np.repeat(np.arange(self.n), count)
        k = np.arange(len(chain)) - np.repeat(np.cumsum(count) - count, count)
        f0, l0 = st.first[chain], st.last[chain]
        want = k * total[chain] / count[chain]
        by_turn = search(cum, f0, l0, want)
        by_index = f0 + (k * (l0 - f0)) // count[chain]
        first = np.where(total[chain] > 0, by_turn, by_index)
        first = np.where(k == 0, f0, np.clip(first, f0 + 1, l0 - 1))
        keep = np.concatenate([[True], (first[1:] > first[:-1]) | (chain[1:] != chain[:-1])])
        chain, first = chain[keep], first[keep]
        is_last = np.append(chain[1:] != chain[:-1], True)
        last = np.where(is_last, st.last[chain], np.append(first[1:], 0) - 1)
        return self._with_point_joins(chain, first, last)

    def _with_point_joins(self, chain: IntArray, first: IntArray, last: IntArray) -> State:
        """Segments whose joins are data points: each ends at its last point and the next
        starts there; a piece's ends as its kinds say."""
        pts, tan, s = self.st.points, self.tan, self.st.s
        m = len(first)
        same_prev = np.insert(chain[1:] == chain[:-1], 0, False)
        same_next = np.append(chain[1:] == chain[:-1], False)
        p0, t0, p3, t1 = pts[first].copy(), tan[first].copy(), pts[last].copy(), tan[last].copy()
        p0[same_prev], t0[same_prev] = p3[:-1][same_prev[1:]], t1[:-1][same_prev[1:]]
        fix0, fix1 = np.zeros((m, 2), dtype=bool), np.zeros((m, 2), dtype=bool)
        slide0, slide1 = np.full((m, 2), np.nan), np.full((m, 2), np.nan)
        ring = self.st.closed[chain]
        for end, (kind_of, at, direction), p, t, fix, slide in (
            (~same_prev & ~ring, self.start, p0, t0, fix0, slide0),
            (~same_next & ~ring, self.end, p3, t1, fix1, slide1),
        ):
            k = np.flatnonzero(end)
            c = chain[k]
            kind = kind_of[c]
            p[k] = np.where((kind >= CORNER)[:, None], at[c], p[k])
            t[k] = np.where((kind >= LINE)[:, None], direction[c], t[k])
            fix[k, 0] = (kind == CORNER) | (kind == FIXED)
            fix[k, 1] = kind >= LINE
            slide[k] = np.where((kind == LINE)[:, None], direction[c], np.nan)
        s0 = np.where(same_prev, s[np.maximum(first - 1, 0)], s[first])
        zeros = np.zeros(m)
        return State(
            chain, first, last, p0, t0, p3, t1, zeros, zeros.copy(), fix0, fix1, slide0, slide1, s0
        )

    def schneider(self, state: State, rough: float = 1.0) -> tuple[State, FloatArray]:
        """Arms by least squares for every segment; the segments that miss ``rough``
        times the aim are split at their worst point (a data point becomes the join),
        until every one keeps it (or has too few points to split: ``min_points`` at a
        rough start, 1 for the last resort, where a join on every point keeps the
        promise)."""
        pts, s, tan, params = self.st.points, self.st.s, self.tan, self.params
        least = params.min_points if rough > 1.0 else 1
        done = []
        while len(state.first):
            seg = cubic.Segments(state.first, state.last, state.p0, state.p3, state.t0, state.t1)
            f = cubic.fit(
                self.line, seg, params.arm_min, params.arm_max, self._aim(state), state.s0,
                state.slides(),
            )  # fmt: skip
            limit = rough * params.aim * self.tol[state.chain]
            ok = (f.worst <= limit) & (f.stray <= limit) & (~f.backward | (rough > 1.0))
            ok |= state.last - state.first + 1 < 2 * least
            state = state._replace(a=norm(f.p1 - state.p0), b=norm(state.p3 - f.p2))
            done.append((state.take(ok), f.u[ok[f.runs.owner]]))
            bad = np.flatnonzero(~ok)
            if not len(bad):
                break
            r = f.runs
            local = np.arange(len(r.owner)) - r.start[r.owner]
            inside = (local >= least - 1) & (local <= r.count[r.owner] - least - 1)
            k = r.index[r.argmax(np.where(inside, f.dist, -1.0))][bad]
            sb = state.take(bad)
            no, nan = np.zeros((len(bad), 2), dtype=bool), np.full((len(bad), 2), np.nan)
            left = sb._replace(last=k, p3=pts[k], t1=tan[k], fix1=no, slide1=nan)
            right = sb._replace(first=k + 1, p0=pts[k], t0=tan[k], fix0=no, slide0=nan, s0=s[k])
            state = State.cat([left, right])
        # A segment's fit depends on its own points only: its parameters are the ones
        # of the round that kept it.
        return self._gather(done)

    # ------------------------------------------------------------ least squares

    def _refine(
        self,
        state: State,
        u: FloatArray,
        steps: int,
        weight: FloatArray | None = None,
        targets: FloatArray | None = None,
    ) -> tuple[State, FloatArray]:
        chains, present = state.to_chains(self.st.closed)
        ch, u = joint.refine(
            self.st.points,
            u,
            chains,
            self.params.arm_min,
            self.params.arm_max,
            steps=steps,
            weight=weight,
            anchor0=self.anchor0[present],
            anchor1=self.anchor1[present],
            targets=targets,
        )
        return state.with_chains(ch), u

    def free(self, state: State, u: FloatArray) -> tuple[State, FloatArray]:
        """The joint least-squares fit of every chain (:mod:`.joint`)."""
        return self._refine(state, u, joint.STEPS)

    def hold(self, state: State, u: FloatArray) -> tuple[State, FloatArray]:
        """The fit of the chains with points beyond the aim, those points held: each
        one's target moved towards the curve to ``hold_at`` T from the point, weighted
        up, in up to ``holds`` rounds; a chain's rounds end when no point of it is
        beyond the aim but the held ones (an active set: the curve bends only as far
        as the promise asks)."""
        params = self.params
        f = self.residuals(state, u)
        limit = 0.98 * params.aim * self.tol
        over = f.dist > limit[state.chain][f.runs.owner]
        chains = self._chains_of(state.chain[f.runs.owner[over]])
        if not chains.any():
            return state, u
        sub, su = self._subset(state, u, chains)
        r = sub.runs()
        point_chain = sub.chain[r.owner]
        q, tol = self.st.points[r.index], self.tol[point_chain]
        held = np.zeros(len(su), dtype=bool)
        going = chains.copy()
        for _ in range(params.holds):
            c0, c1, c2, c3 = (x[r.owner] for x in sub.controls())
            away = q - cubic.evaluate(c0, c1, c2, c3, su)
            dist = np.sqrt(dot2(away, away))
            over = dist > limit[point_chain]
            going &= self._chains_of(point_chain[over]) | ~self._chains_of(point_chain[held])
            if not going.any():
                break
            held |= over & going[point_chain]
            step = np.divide(params.hold_at * tol, dist, out=np.zeros_like(dist), where=dist > 0)
            targets = np.where(held[:, None], q - step[:, None] * away, q)
            weight = np.where(held, params.hold_weight, 1.0)
            rows = going[point_chain]
            moved, mu = self._refine(
                *self._subset(sub, su, going), HOLD_STEPS, weight[rows], targets[rows]
            )
            sub, su = self._replace_chains(sub, su, moved, mu, going)
        return self._replace_chains(state, u, sub, su, chains)

    # ------------------------------------------------------------ split and merge

    def split(
        self, state: State, u: FloatArray, which: IntArray, at_worst: BoolArray
    ) -> tuple[State, FloatArray]:
        """Each segment of ``which`` cut in two (de Casteljau: the same curve, in two
        segments): a misfit at the middle of its parameter (a cut at the worst point
        would crowd joins round an outlier), a missed promise (``at_worst``) at its
        worst point, which the new join can then reach."""
        r = state.runs()
        dist = cubic.distances(self.line, r, u, state.controls())
        least = self.params.min_points
        local = np.arange(len(r.owner)) - r.start[r.owner]
        inside = (local >= least - 1) & (local <= r.count[r.owner] - least - 1)
        middle = r.argmax(np.where(inside, -np.abs(u - 0.5), -np.inf))[which]
        worst = r.argmax(np.where(inside, dist, -1.0))[which]
        k = np.where(at_worst, worst, middle)
        # Too few points for both halves to keep ``least``: the middle point's edge.
        few = r.count[which] < 2 * least
        k = np.where(few, r.start[which] + np.maximum(r.count[which] // 2 - 1, 0), k)
        after = np.minimum(k + 1, r.start[which] + np.maximum(r.count[which] - 1, 0))
        at = np.clip(0.5 * (u[k] + u[after]), 0.05, 0.95)
        cut, tcut, a0, b0, a1, b1 = cubic.split(tuple(c[which] for c in state.controls()), at)
        sb = state.take(which)
        kp = r.index[k]
        no, nan = np.zeros((len(which), 2), dtype=bool), np.full((len(which), 2), np.nan)
        left = sb._replace(last=kp, p3=cut, t1=tcut, a=a0, b=b0, fix1=no, slide1=nan)
        right = sb._replace(first=kp + 1, p0=cut, t0=tcut, a=a1, b=b1, fix0=no, slide0=nan)
        # The cut segments' points' parameters, rescaled to their halves.
        upoint = self._by_point(state, u)
        cut_at = np.full(len(state.first), np.nan)
        cut_at[which] = at
        kpoint = np.full(len(state.first), -1)
        kpoint[which] = kp
        c = cut_at[r.owner]
        lpart = np.isfinite(c) & (r.index <= kpoint[r.owner])
        rpart = np.isfinite(c) & ~lpart
        upoint[r.index[lpart]] = np.clip(u[lpart] / c[lpart], 0.0, 1.0)
        upoint[r.index[rpart]] = np.clip((u[rpart] - c[rpart]) / (1 - c[rpart]), 0.0, 1.0)
        keep = np.ones(len(state.first), dtype=bool)
        keep[which] = False
        new = State.cat([state.take(keep), left, right]).sorted()
        return new, upoint[new.runs().index]

    def merge(
        self, state: State, u: FloatArray, frozen: BoolArray
    ) -> tuple[State, FloatArray, IntArray]:
        """Joins removed where one segment over both sides, its arms fitted by least
        squares between the outer joins, keeps the promise (within ``merge_slack``: the
        holds come after) and shows no misfit; of two such joins next to each other the
        one whose merged segment is closer. Returns the chains that took a merge."""
        params = self.params
        n = len(state.first)
        cand = np.flatnonzero(state.chain[1:] == state.chain[:-1])
        cand = cand[~frozen[state.chain[cand]]]
        none = np.zeros(0, dtype=np.intp)
        if not len(cand):
            return state, u, none
        seg = cubic.Segments(
            state.first[cand],
            state.last[cand + 1],
            state.p0[cand],
            state.p3[cand + 1],
            state.t0[cand],
            state.t1[cand + 1],
        )
        aim = params.aim * self.tol[state.chain[cand]]
        slides = (state.slide0[cand], state.slide1[cand + 1])
        f = cubic.fit(self.line, seg, params.arm_min, params.arm_max, aim, None, slides)
        merged = state.take(cand)._replace(
            last=seg.last,
            p3=seg.p3,
            t1=seg.t1,
            a=norm(f.p1 - seg.p0),
            b=norm(seg.p3 - f.p2),
            fix1=state.fix1[cand + 1],
            slide1=state.slide1[cand + 1],
        )
        tol = self.tol[merged.chain]
        good = (f.worst <= params.merge_slack * tol) & (f.stray <= params.aim * tol)
        good &= ~f.backward & ~self.misfit(f, merged)
        score = np.full(n, np.inf)
        score[cand] = np.where(good, f.worst / tol, np.inf)
        pick = np.flatnonzero(
            np.isfinite(score)
            & np.concatenate([[True], score[:-1] > score[1:]])
            & np.concatenate([score[:-1] <= score[1:], [True]])
        )
        if not len(pick):
            return state, u, none
        ci = np.searchsorted(cand, pick)
        keep = np.ones(n, dtype=bool)
        keep[pick] = keep[pick + 1] = False
        upoint = self._by_point(state, u)
        taken = np.isin(f.runs.owner, ci)
        upoint[f.runs.index[taken]] = f.u[taken]
        new = State.cat([state.take(keep), merged.take(ci)]).sorted()
        return new, upoint[new.runs().index], np.unique(state.chain[pick])

    # ------------------------------------------------------------ bookkeeping

    def _by_point(self, state: State, u: FloatArray) -> FloatArray:
        """The points' parameters indexed by point."""
        out = np.empty(len(self.st.points))
        out[state.runs().index] = u
        return out

    def _subset(self, state: State, u: FloatArray, chains: BoolArray) -> tuple[State, FloatArray]:
        """The segments (and their points' parameters) of the chains in ``chains``."""
        rows = chains[state.chain]
        return state.take(rows), u[rows[state.runs().owner]]

    def _replace_chains(
        self, state: State, u: FloatArray, sub: State, su: FloatArray, chains: BoolArray
    ) -> tuple[State, FloatArray]:
        """``state`` with the chains of ``chains`` taken from ``sub``."""
        upoint = self._by_point(state, u)
        upoint[sub.runs().index] = su
        out = State.cat([state.take(~chains[state.chain]), sub]).sorted()
        return out, upoint[out.runs().index]

    # ------------------------------------------------------------ the fit

    def run(self) -> tuple[State, FloatArray]:
        """The rounds of the module docstring; the fitted segments and their points'
        parameters. Every chain takes the same steps as it would alone: in each round
        it is cut, merged or done by its own state only."""
        params = self.params
        state, u = self.schneider(self.initial(), rough=params.rough)
        frozen = np.zeros(self.n, dtype=bool)  # done merging
        merged = np.zeros(self.n, dtype=bool)  # took merges in the round before
        finished: list[tuple[State, FloatArray]] = []
        held = state, u
        # ``before``: the merged chains before their merges (their state, their held fit)
        before = held, held
        for _ in range(params.rounds):
            if not len(state.first):
                break
            state, u = self.free(state, u)
            held = self.hold(state, u)
            mis, invalid = self._faults(state, u, held)
            broken = merged & self._chains_of(state.chain[mis | invalid])
            if broken.any():  # back to before the merges, and no more of them
                state, u = self._replace_chains(
                    state, u, *self._subset(*before[0], broken), broken
                )
                held = self._replace_chains(*held, *self._subset(*before[1], broken), broken)
                frozen |= broken
                mis, invalid = self._faults(state, u, held)
            which = (mis | invalid) & (state.last - state.first + 1 >= 2 * params.min_points)
            busy = self._chains_of(state.chain[which])
            done = frozen & ~busy
            if done.any():
                finished.append(self._subset(*held, done))
                keep = ~done[state.chain]
                which, mis, invalid = which[keep], mis[keep], invalid[keep]
                state, u = self._subset(state, u, ~done)
                held = self._subset(*held, ~done)
            idx = np.flatnonzero(which)
            if len(idx):
                state, u = self.split(state, u, idx, invalid[idx] & ~mis[idx])
            before = (state, u), held
            state, u, took = self.merge(state, u, frozen | busy)
            merged = self._chains_of(took)
            frozen |= self._chains_of(state.chain) & ~busy & ~merged
        if len(held[0].first):
            finished.append(held)
        return self._last_resort(*self._gather(finished))

    def _faults(
        self, state: State, u: FloatArray, held: tuple[State, FloatArray]
    ) -> tuple[BoolArray, BoolArray]:
        """Per segment: a misfit of its free fit, and its held fit missing the promise."""
        return self.misfit(self.residuals(state, u), state), ~self.measure(*held)[1]

    def _aim(self, state: State) -> FloatArray:
        return self.params.aim * self.tol[state.chain]

    def _chains_of(self, chain: IntArray) -> BoolArray:
        out = np.zeros(self.n, dtype=bool)
        out[chain] = True
        return out

    def _gather(self, parts: list[tuple[State, FloatArray]]) -> tuple[State, FloatArray]:
        """The segments of disjoint sets of chains, together, sorted."""
        state = State.cat([p[0] for p in parts]).sorted()
        upoint = np.empty(len(self.st.points))
        for s, u in parts:
            upoint[s.runs().index] = u
        return state, upoint[state.runs().index]

    def _last_resort(self, state: State, u: FloatArray) -> tuple[State, FloatArray]:
        """Segments that still miss the promise: each run of them, with a neighbour on
        either side, becomes one segment between the run's outer joins and is split at
        its worst points, joins at data points (module docstring); a chain that this
        leaves failing (a short segment whose ends are no data points), all of it."""
        _, valid = self.measure(state, u)
        if valid.all():
            return state, u
        same = state.chain[1:] == state.chain[:-1]
        redo = ~valid
        redo[1:] |= ~valid[:-1] & same
        redo[:-1] |= ~valid[1:] & same
        # Runs of segments to redo, each as one segment from its first to its last.
        new = redo & np.concatenate([[True], ~(redo[:-1] & same)])
        end = redo & np.concatenate([~(redo[1:] & same), [True]])
        spans = state.take(new)._replace(
            last=state.last[end], p3=state.p3[end], t1=state.t1[end],
            fix1=state.fix1[end], slide1=state.slide1[end],
        )  # fmt: skip
        fixed, fu = self.schneider(spans)
        state, u = self._gather([(state.take(~redo), u[~redo[state.runs().owner]]), (fixed, fu)])
        # The segments kept were valid, and a segment's measure is its own: only the new
        # ones are measured again.
        _, valid = self.measure(fixed, fu)
        if valid.all():
            return state, u
        bad = self._chains_of(fixed.chain[~valid])
        start = self.initial()
        again, au = self.schneider(start.take(bad[start.chain]))
        # A segment that still strays (jitter wider than the tolerance, tangents across
        # the edge it spans) has one point, at its end, both ends on the stroke: it
        # becomes that edge, straight (and its joins corners).
        _, valid = self.measure(again, au)
        chord = again.p3 - again.p0
        length = norm(chord)
        direction = np.divide(
            chord, length[:, None], out=again.t0.copy(), where=length[:, None] > 0
        )
        straight = ~valid
        again = again._replace(
            t0=np.where(straight[:, None], direction, again.t0),
            t1=np.where(straight[:, None], direction, again.t1),
            a=np.where(straight, length / 3, again.a),
            b=np.where(straight, length / 3, again.b),
        )
        # Its points' parameters are their feet on it (arms of a third of the chord
        # make the cubic the chord at uniform speed), not the curved fit's: measured at
        # those, a point on the edge read as far as the edge is long.
        r = again.runs()
        on = straight[r.owner]
        o = r.owner[on]
        au = au.copy()
        au[on] = segment_foot(self.st.points[r.index[on]], again.p0[o], again.p3[o])
        return self._replace_chains(state, u, again, au, bad)


#: Gauss-Newton steps of each holding round.
HOLD_STEPS = 2
