"""The least-squares G1 chain: every join and arm of a piece's cubics moved together.

A piece of a stroke is a chain of cubic segments ``k = 0 .. S-1`` meeting at joins
``j = 0 .. S`` (position ``E_j``, unit tangent ``T_j``); segment ``k`` has arms
``a_k`` along ``T_k`` and ``b_k`` back along ``T_{k+1}``. With each point's parameter
fixed, the squared distances of the points from their places on the chain are a
function of the joins (2 + 1 numbers each: the position and the tangent's angle) and
the arms (2 a segment) whose Gauss-Newton normal equations are block tridiagonal, one
5x5 block a segment (its start join and arms); they are solved by block elimination
along the chain, whole-array across all the chains at once. Steps alternate with the
Newton correction of the parameters (:func:`circlesub.schemes.fit.cubic.fit` does the
same for one segment), so the chain converges to the orthogonal-distance least-squares
fit with its segment count and its fixed joins (corners, the ends of lines).
"""

from __future__ import annotations

from typing import NamedTuple, cast

import numpy as np

from circlesub.schemes.fit import cubic
from circlesub.schemes.fit.ragged import FloatArray, IntArray, Runs, dot2, runs
from circlesub.schemes.numerics import matmul, solve_batched

#: Gauss-Newton steps; each is followed by a Newton step on every point's parameter.
STEPS = 4
#: Levenberg damping, relative to each block's diagonal.
DAMPING = 1e-6
#: Weight of an anchored end's hold along its tangent, relative to its join's own.
ANCHOR = 1e3


class Chains(NamedTuple):
    """Pieces as chains of segments, segment ``k`` of chain ``c`` at ``start[c] + k``.

    Attributes
    ----------
    first, last : (S,) int
        Each segment's points.
    joins : (S + C, 2) float, tangents : (S + C, 2) float
        The joins of each chain in order, ``S_c + 1`` of them, chain after chain.
    arms : (S, 2) float
    fixed : (S + C, 2) bool
        Joins that keep their place (column 0) and their direction (column 1).
    segments : (C + 1,) int
        Offsets of each chain's segments (its joins: ``segments + chain index``).
    ring : (C,) bool
        Closed chains: the last join is the first (both rows hold it).
    slide : (S + C, 2) float, optional
        A join that moves only along this unit direction (NaN: in any direction): the
        end of a curve on a line, which slides along it.
    """

    first: IntArray
    last: IntArray
    joins: FloatArray
    tangents: FloatArray
    arms: FloatArray
    fixed: np.ndarray
    segments: IntArray
    ring: np.ndarray
    slide: FloatArray | None = None

    def segment_joins(self) -> tuple[IntArray, IntArray]:
        """The index of each segment's start and end join."""
        chain = np.repeat(np.arange(len(self.segments) - 1), np.diff(self.segments))
        start = np.arange(len(self.first)) + chain
        return start, start + 1


def refine(
    points: FloatArray,
    u0: FloatArray,
    chains: Chains,
    arm_min: float,
    arm_max: float,
    steps: int = STEPS,
    weight: FloatArray | None = None,
    anchor0: FloatArray | None = None,
    anchor1: FloatArray | None = None,
    targets: FloatArray | None = None,
) -> tuple[Chains, FloatArray]:
    """:data:`STEPS` Gauss-Newton steps on every chain (module docstring); ``u0`` are the
    points' parameters on their segments, in segment order. The arms are kept within
    ``[arm_min, arm_max]`` chords after each step. Returns the chains and the points'
    parameters on them. ``weight`` (one per point, in segment order) weighs each point's
    squared distance (1 by default). ``anchor0``/``anchor1`` (per chain, NaN for none)
    hold a chain's first/last join at that point along its tangent (moved only across
    it): an open stroke's curve ends where its first and last points lie along it, not
    on them (a free end would move onto the end point, with all its jitter)."""
    r = runs(chains.first, chains.last)
    w = np.ones(len(r.index)) if weight is None else weight
    q = points[r.index] if targets is None else targets
    u = u0.copy()
    joins, tangents, arms = chains.joins.copy(), chains.tangents.copy(), chains.arms.copy()
    j0, j1 = chains.segment_joins()
    chain_of = np.repeat(np.arange(len(chains.segments) - 1), np.diff(chains.segments))
    # Each join's frame: x and y, or, for a sliding join, along and across its line.
    nj = len(chains.joins)
    slide = chains.slide if chains.slide is not None else np.full((nj, 2), np.nan)
    slides = np.isfinite(slide[:, 0])
    frame_a = np.where(slides[:, None], np.nan_to_num(slide), [1.0, 0.0])
    frame_b = np.where(slides[:, None], np.stack([-frame_a[:, 1], frame_a[:, 0]], 1), [0.0, 1.0])
    join_chain = np.repeat(np.arange(len(chains.segments) - 1), np.diff(chains.segments) + 1)
    for _ in range(steps):
        e0, e1 = joins[j0][r.owner], joins[j1][r.owner]
        t0, t1 = tangents[j0][r.owner], tangents[j1][r.owner]
        a, b = arms[r.owner, 0], arms[r.owner, 1]
        b0, b1, b2, b3 = cubic.bernstein(u)
        place = (b0 + b1)[:, None] * e0 + (b1 * a)[:, None] * t0 + (b2 + b3)[:, None] * e1
        place -= (b2 * b)[:, None] * t1
        err = q - place
        n0 = np.stack([-t0[:, 1], t0[:, 0]], axis=1)
        n1 = np.stack([-t1[:, 1], t1[:, 0]], axis=1)
        # Columns of the Jacobian (each (K, 2)): E0 E0' d0 a b E1 E1' d1, the join's
        # place in its frame (x and y, or along and across its slide).
        fa0, fb0 = frame_a[j0][r.owner], frame_b[j0][r.owner]
        fa1, fb1 = frame_a[j1][r.owner], frame_b[j1][r.owner]
        cols = [
            (b0 + b1)[:, None] * fa0,
            (b0 + b1)[:, None] * fb0,
            (b1 * a)[:, None] * n0,
            b1[:, None] * t0,
            -b2[:, None] * t1,
            (b2 + b3)[:, None] * fa1,
            (b2 + b3)[:, None] * fb1,
            -(b2 * b)[:, None] * n1,
        ]
        f0, f1 = chains.fixed[j0], chains.fixed[j1]
        s0, s1 = slides[j0], slides[j1]
        mask = np.stack(
            [
                f0[:, 0],
                f0[:, 0] | s0,
                f0[:, 1],
                np.zeros(len(j0), bool),
                np.zeros(len(j0), bool),
                f1[:, 0],
                f1[:, 0] | s1,
                f1[:, 1],
            ],
            axis=1,
        )  # (S, 8): the columns that do not move
        keep = ~mask[r.owner].T
        cx = np.stack([c[:, 0] for c in cols]) * keep  # (8, K)
        cy = np.stack([c[:, 1] for c in cols]) * keep
        wx, wy = cx * w, cy * w
        # Row i of the normal equations from column i on, and its right-hand side,
        # summed per segment in one pass (each row's sums as r.sum would give them).
        m = len(j0)
        normal = np.zeros((m, 8, 8))
        rhs = np.zeros((m, 8))
        for i in range(8):
            prod = np.concatenate(
                [wx[i] * cx[i:] + wy[i] * cy[i:], (wx[i] * err[:, 0] + wy[i] * err[:, 1])[None]]
            )
            bins = (r.owner + m * np.arange(9 - i)[:, None]).ravel()
            sums = np.bincount(bins, prod.ravel(), minlength=(9 - i) * m).reshape(9 - i, m)
            normal[:, i, i:] = sums[:-1].T
            normal[:, i:, i] = sums[:-1].T
            rhs[:, i] = sums[-1]
        normal[:, np.arange(8), np.arange(8)] += mask  # fixed: a zero step
        for anchor, seg, col, join in (
            (anchor0, chains.segments[:-1], 0, j0),
            (anchor1, chains.segments[1:] - 1, 5, j1),
        ):
            if anchor is None:
                continue
            has = np.isfinite(anchor[:, 0]) & (np.diff(chains.segments) > 0)
            k = seg[has]
            t = tangents[join[k]]
            off = dot2((anchor[has] - joins[join[k]]), t)
            scale = ANCHOR * np.maximum(normal[k, col, col] + normal[k, col + 1, col + 1], 1.0)
            normal[k, col : col + 2, col : col + 2] += (
                scale[:, None, None] * t[:, :, None] * t[:, None, :]
            )
            rhs[k, col : col + 2] += (scale * off)[:, None] * t
        delta = _solve_chains(normal, rhs, chains.segments, chains.ring)
        delta[~np.isfinite(delta).all(axis=1)] = 0.0  # a singular chain stays as it was
        delta *= _step_cap(delta, joins, j0, j1, join_chain, chain_of)[join_chain][:, None]
        # A step that does not lower a chain's cost is halved, twice, then not taken.
        cost = _chain_cost(q, u, r, w, joins, tangents, arms, j0, j1, chain_of)
        take = np.zeros(len(chains.segments) - 1)

        fixed = (chains.segments, j0, j1, arm_min, arm_max, frame_a, frame_b)
        for scale in (1.0, 0.5, 0.25):
            moved = _moved(joins, tangents, arms, delta, scale, *fixed)
            better = _chain_cost(q, u, r, w, *moved, j0, j1, chain_of) < cost
            fresh = better & (take == 0)
            take[fresh] = scale
            if (take > 0).all():
                break
        joins, tangents, arms = _moved(
            joins, tangents, arms, delta * take[join_chain][:, None], 1.0, *fixed
        )
        # A Newton step on the parameters on the moved chain.
        e0, e1 = joins[j0], joins[j1]
        controls = (e0, e0 + arms[:, :1] * tangents[j0], e1 - arms[:, 1:] * tangents[j1], e1)
        u = cubic.newton(q, u, r, controls)
    out = chains._replace(joins=joins, tangents=tangents, arms=arms)
    return out, u


#: The largest step of a Gauss-Newton round: a join's turn (radians) and its move in
#: chords of its segments (a nearly singular system, such as a segment that few points
#: see, asks for steps far beyond where its linearisation holds).
MAX_TURN, MAX_MOVE = 0.5, 0.5


def _step_cap(
    delta: FloatArray, joins: FloatArray, j0: IntArray, j1: IntArray, join_chain: IntArray,
    chain_of: IntArray,
) -> FloatArray:  # fmt: skip
    """Per chain, the share of its step that keeps every join's turn within
    ``MAX_TURN`` and its move within ``MAX_MOVE`` chords of the shorter of its segments
    (the whole step where it does: its direction is kept)."""
    chord = joins[j1] - joins[j0]
    chord = np.sqrt(dot2(chord, chord))
    reach = np.full(len(joins), np.inf)
    np.minimum.at(reach, j0, chord)
    np.minimum.at(reach, j1, chord)
    move = np.sqrt(dot2(delta[:, :2], delta[:, :2]))
    with np.errstate(divide="ignore", invalid="ignore"):
        need = np.maximum(np.abs(delta[:, 2]) / MAX_TURN, move / (MAX_MOVE * reach))
    worst = np.zeros(int(join_chain.max()) + 1 if len(join_chain) else 0)
    np.maximum.at(worst, join_chain, np.nan_to_num(need, nan=0.0, posinf=0.0))
    return 1.0 / np.maximum(worst, 1.0)


def _moved(
    joins: FloatArray, tangents: FloatArray, arms: FloatArray, delta: FloatArray, scale: float,
    segments: IntArray, j0: IntArray, j1: IntArray, arm_min: float, arm_max: float,
    frame_a: FloatArray, frame_b: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """The chains moved by ``scale`` times the step ``delta`` (arms kept in bounds)."""
    joins = joins + scale * (delta[:, :1] * frame_a + delta[:, 1:2] * frame_b)
    tangents = _rotate(tangents, scale * delta[:, 2])
    arms = arms + scale * _segment_rows(delta, segments)[:, 3:5]
    chord = joins[j1] - joins[j0]
    chord = np.sqrt(dot2(chord, chord))[:, None]
    return joins, tangents, np.clip(arms, arm_min * chord, arm_max * chord)


def _chain_cost(
    q: FloatArray, u: FloatArray, r: Runs, w: FloatArray, joins: FloatArray, tangents: FloatArray,
    arms: FloatArray, j0: IntArray, j1: IntArray, chain_of: IntArray,
) -> FloatArray:  # fmt: skip
    """Per chain, the weighted sum of the squared distances of its points from their
    places (parameters ``u``)."""
    e0, e1 = joins[j0][r.owner], joins[j1][r.owner]
    t0, t1 = tangents[j0][r.owner], tangents[j1][r.owner]
    a, b = arms[r.owner, 0], arms[r.owner, 1]
    d = cubic.evaluate(e0, e0 + a[:, None] * t0, e1 - b[:, None] * t1, e1, u) - q
    per_segment = r.sum(w * dot2(d, d))
    return cast(  # weighted: float
        FloatArray,
        np.bincount(
            chain_of, per_segment, minlength=int(chain_of.max()) + 1 if len(chain_of) else 0
        ),
    )


def _rotate(t: FloatArray, angle: FloatArray) -> FloatArray:
    """``t`` turned by the small angles ``angle`` and normalised (a first-order step)."""
    n = np.stack([-t[:, 1], t[:, 0]], axis=1)
    v = t + angle[:, None] * n
    size = np.sqrt(dot2(v, v))[:, None]
    return np.divide(v, size, out=t.copy(), where=size > 0)


def _segment_rows(delta: FloatArray, segments: IntArray) -> FloatArray:
    """The rows of ``delta`` (one per join) that belong to a segment's start join."""
    chain = np.repeat(np.arange(len(segments) - 1), np.diff(segments))
    return delta[np.arange(len(chain)) + chain]


def _solve_chains(
    normal: FloatArray, rhs: FloatArray, segments: IntArray, ring: np.ndarray
) -> FloatArray:
    """The steps of every join and arm from the segments' 8x8 normal equations.

    Block ``k`` of a chain is ``z_k = (E_k, d_k, a_k, b_k)``; an open chain's last join
    has a block of its own with no arms (identity rows); a ring's last join is its
    first. Segment ``k`` adds its ``[0:5, 0:5]`` to block ``k``, its ``[5:8, 5:8]`` to
    the join part of the block of its end join, and couples the two. The system is
    solved with block 0 as a border (it couples to block 1 and, on a ring, to the last
    block): block elimination along blocks ``1 ..`` for the border's columns and the
    right-hand side together, then the border's Schur complement. The blocks are stored
    block-major over the chains sorted longest first, so that step ``b`` of the
    elimination is one slice of the chains that have a block ``b`` (no padding: the
    work is linear in the blocks). Returns per join (chains' joins in order, a ring's
    last join a copy of its first) ``(Ex, Ey, d, a, b)``.
    """
    count = np.diff(segments)
    nchains = len(count)
    size = np.where(ring, count, count + 1)  # blocks per chain
    blocks = int(size.max()) if nchains else 1
    rank = np.empty(nchains, dtype=np.intp)
    rank[np.argsort(-size, kind="stable")] = np.arange(nchains)
    # ``active[b]`` chains have a block b: ranks 0 .. active[b] - 1, stored from at[b].
    active = nchains - np.cumsum(np.bincount(size, minlength=blocks + 1))[:blocks]
    at = np.concatenate([[0], np.cumsum(active)[:-1]]).astype(np.intp)
    total = int(active.sum())

    def gid(c: IntArray, b: IntArray) -> IntArray:
        return at[b] + rank[c]

    diag = np.zeros((total, 5, 5))
    upper = np.zeros((total, 5, 5))  # block k with block k + 1 (k >= 1)
    border = np.zeros((total, 5, 5))  # block j (rows) with block 0 (columns)
    vec = np.zeros((total, 5))
    chain = np.repeat(np.arange(nchains), count)
    k = np.arange(len(chain)) - segments[chain]
    end = np.where(ring[chain] & (k == count[chain] - 1), 0, k + 1)
    here, there = gid(chain, k), gid(chain, end)
    diag[here] += normal[:, :5, :5]
    diag[there, :3, :3] += normal[:, 5:, 5:]
    vec[here] += rhs[:, :5]
    vec[there, :3] += rhs[:, 5:]
    coupling = np.zeros((len(chain), 5, 5))
    coupling[:, :, :3] = normal[:, :5, 5:]  # rows: block k; columns: block ``end``
    first = k == 0
    inner = ~first & (end > 0)
    upper[here[inner]] = coupling[inner]
    # Block 0 with block 1 (segment 0), and a ring's last block with block 0.
    np.add.at(border, there[first], np.swapaxes(coupling[first], 1, 2))
    wrap = end == 0
    np.add.at(border, here[wrap], coupling[wrap])
    eye = np.eye(5)
    last_join = np.flatnonzero(~ring)
    tail = gid(last_join, count[last_join])
    diag[tail, 3, 3] += 1.0  # an open chain's last join: no arms
    diag[tail, 4, 4] += 1.0
    d = np.diagonal(diag, axis1=1, axis2=2)
    diag += (DAMPING * d + (d == 0))[..., None] * eye  # an unknown no point sees: no step
    # Blocks 1 .. : elimination with six right-hand sides (the border's five columns and
    # the right-hand side); one per block: D^-1 [U | right], kept for the way back.
    right = np.concatenate([border, vec[..., None]], axis=2)  # (total, 5, 6)
    solved = np.zeros((total, 5, 11))

    def rows(b: int, n: int) -> slice:
        return slice(at[b], at[b] + n)

    for b in range(1, blocks):
        cur, prev = rows(b, active[b]), rows(b - 1, active[b])
        if b >= 2:
            ut = np.swapaxes(upper[prev], 1, 2)
            diag[cur] -= matmul(ut, solved[prev, :, :5])
            right[cur] -= matmul(ut, solved[prev, :, 5:])
        solved[cur] = solve_batched(diag[cur], np.concatenate([upper[cur], right[cur]], axis=2))
    # z_b = D'^-1 (r'_b - U_b z_{b+1}) = (D'^-1 r'_b) - (D'^-1 U_b) z_{b+1}
    y = solved[..., 5:].copy()
    for b in range(blocks - 2, 0, -1):
        cur, nxt = rows(b, active[b + 1]), rows(b + 1, active[b + 1])
        y[cur] = solved[cur, :, 5:] - matmul(solved[cur, :, :5], y[nxt])
    # The border: D0 - B Y (B = the border's rows: the transposes of ``border``), summed
    # block by block.
    schur, rhs0 = diag[rows(0, nchains)].copy(), vec[rows(0, nchains)].copy()
    for b in range(1, blocks):
        cur, n = rows(b, active[b]), active[b]
        by = matmul(np.swapaxes(border[cur], 1, 2), y[cur])
        schur[:n] -= by[..., :5]
        rhs0[:n] -= by[..., 5]
    z0 = solve_batched(schur, rhs0)
    block_rank = np.repeat(np.arange(blocks), active)
    block_rank = np.arange(total) - at[block_rank]  # each stored block's chain's rank
    out = y[..., 5] - matmul(y[..., :5], z0[block_rank][:, :, None])[..., 0]
    out[rows(0, nchains)] = z0
    # Per chain, its blocks in order, then a ring's last join (not a block of its own)
    # as its first: chains' joins in order, open chains ``size`` of them, rings
    # ``size + 1``.
    joins_per = count + 1
    join_chain = np.repeat(np.arange(nchains), joins_per)
    local = np.arange(joins_per.sum()) - np.repeat(np.cumsum(joins_per) - joins_per, joins_per)
    local = np.where(local >= size[join_chain], 0, local)
    return out[gid(join_chain, local)]
