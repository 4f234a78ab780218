"""Circles fitted to runs of points, many at once: where a stroke is a circle within
the tolerance, it is written as that circle.

The fit starts from the algebraic circle of I. Kåsa (*A circle fitting procedure and
its error analysis*, IEEE Trans. Instrum. Meas. 25, 1976): ``x^2 + y^2 + D x + E y + F``
by linear least squares, in coordinates centred on each run's centroid; then
Gauss-Newton steps on the geometric distances ``|p - c| - r`` (centre and radius, a
3x3 system solved in closed form) make it the least-squares circle.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import numpy as np

from circlesub.schemes.fit.driver import misfit
from circlesub.schemes.fit.parameters import Parameters
from circlesub.schemes.fit.ragged import (
    FloatArray,
    IntArray,
    Runs,
    dot2,
    restarted_cumsum,
    restarted_max,
    runs,
)
from circlesub.schemes.numerics import TAU, atan2_turns, cos_sin_turns, solve_batched

#: Gauss-Newton steps on the geometric distances.
STEPS = 6
#: How far the cubics of a quarter circle stray from it, in radii (at most 2.73e-4).
QUARTER_ERROR = 2.8e-4


def fit(
    points: FloatArray, r: Runs, limit: FloatArray | None = None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The least-squares circle of each run: centres (R, 2), radii (R,), and each
    point's signed distance from its circle (outside positive). With ``limit`` (per
    run), points farther than it are then held just inside it (weighted up, their
    targets moved to the limit), so that the circle moves as little as the promise asks."""
    q = points[r.index]
    centroid = r.sum(q) / np.maximum(r.count, 1)[:, None]
    p = q - centroid[r.owner]
    x, y = p[:, 0], p[:, 1]
    z = x * x + y * y
    sxx, sxy, syy = r.sum(x * x), r.sum(x * y), r.sum(y * y)
    sx, sy, n = r.sum(x), r.sum(y), r.count.astype(np.float64)
    b = -np.stack([r.sum(x * z), r.sum(y * z), r.sum(z)], axis=1)
    a = np.stack(
        [np.stack([sxx, sxy, sx], 1), np.stack([sxy, syy, sy], 1), np.stack([sx, sy, n], 1)],
        axis=1,
    )
    d, e, f = solve_batched(a, b).T
    c = np.stack([-d / 2, -e / 2], axis=1)
    radius = np.sqrt(np.maximum(c[:, 0] * c[:, 0] + c[:, 1] * c[:, 1] - f, 0.0))
    w = np.ones(len(p))
    shift = np.zeros(len(p))  # held points: their residual's target
    rounds = STEPS + (3 * STEPS if limit is not None else 0)
    for step_no in range(rounds):
        v = p - c[r.owner]
        dist = np.sqrt(dot2(v, v))
        u = np.divide(v, dist[:, None], out=np.zeros_like(v), where=dist[:, None] > 0)
        res = dist - radius[r.owner]
        if limit is not None and step_no >= STEPS and step_no % STEPS == 0:
            lim = 0.997 * limit[r.owner]
            over = np.abs(res) > lim
            w = np.where(over | (w > 1), 1e4, 1.0)
            shift = np.where(w > 1, np.sign(res) * lim, 0.0)
        res = res - shift
        # Jacobian rows (d res / d (cx, cy, r)) = (-ux, -uy, -1).
        j = [-u[:, 0], -u[:, 1], -np.ones(len(u))]
        a = np.stack(
            [np.stack([r.sum(w * j[i] * j[k]) for k in range(3)], 1) for i in range(3)], 1
        )
        g = np.stack([r.sum(w * j[i] * res) for i in range(3)], 1)
        step = solve_batched(a, -g).T
        ok = np.isfinite(step[0]) & np.isfinite(step[1]) & np.isfinite(step[2])
        c = c + np.where(ok[:, None], np.stack(cast(Sequence[FloatArray], step[:2]), 1), 0.0)
        radius = radius + np.where(ok, step[2], 0.0)
    v = p - c[r.owner]
    signed = np.sqrt(dot2(v, v)) - radius[r.owner]
    return c + centroid, radius, signed


def arc_cubics(
    centre: FloatArray, radius: FloatArray, start: FloatArray, sweep: FloatArray
) -> list[FloatArray]:
    """Arcs of circles, from angle ``start`` (turns) through ``sweep`` turns, as cubic
    Béziers of at most a quarter turn each: per arc (K, 4, 2) control points (the
    classic ``4/3 tan(theta/4)`` arms, within 2.7e-4 of the radius for a quarter).
    ``centre`` (J, 2), the others (J,): all the arcs at once."""
    k = _pieces(sweep)
    step = sweep / k
    owner = np.repeat(np.arange(len(k)), k + 1)
    index = np.arange(len(owner)) - np.repeat(np.cumsum(k + 1) - (k + 1), k + 1)
    cos, sin = cos_sin_turns(start[owner] + step[owner] * index)
    pts = centre[owner] + radius[owner, None] * np.stack([cos, sin], axis=1)
    tangent = np.stack([-sin, cos], axis=1) * np.sign(step)[owner, None]
    # 4/3 tan(theta/4) with theta = |step| turns: tan from sin and cos of a quarter of it.
    qc, qs = cos_sin_turns(np.abs(step) / 4)
    arm = (4.0 / 3.0 * radius * (qs / qc))[owner, None]
    head, tail = index < k[owner], index > 0  # a piece's start, its end
    p0, p3 = pts[head], pts[tail]
    controls = np.stack([p0, p0 + (arm * tangent)[head], p3 - (arm * tangent)[tail], p3], axis=1)
    return np.split(controls, np.cumsum(k)[:-1]) if len(k) else []


def whole(
    pieces: list[FloatArray],
    ring: np.ndarray,
    tol: FloatArray,
    sigma: FloatArray,
    params: Parameters,
) -> list[tuple[FloatArray, float, float] | None]:
    """Pieces that are a circle, or an arc of one, within the tolerance with no misfit,
    written as that circle: per piece its cubics' control points (K, 4, 2), the largest
    distance of a point from them and of them from the piece's polyline (None: not a
    circle). ``ring``: the piece is a closed stroke.

    Adequacy is judged on the least-squares circle (no misfit, :func:`.driver.misfit`);
    the promise on the circle held within the aim less the cubics' own error
    (:func:`_cubic_error`); the points must go round it one way, once (a closed
    stroke) or less, and the arc between two points must stay near their edge.
    """
    out: list[tuple[FloatArray, float, float] | None] = [None] * len(pieces)
    if not pieces:
        return out
    sizes = np.array([len(p) for p in pieces], dtype=np.intp)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    r = runs(starts, starts + sizes - 1)
    pts = np.vstack(pieces)
    c0, r0, free = fit(pts, r)
    ok = ~misfit(free, r, sigma, tol, params)
    aim = params.aim * tol
    room = aim - _cubic_error(
        np.nan_to_num(r0, nan=0.0), r.sum(_steps(pts - c0[r.owner], r, ring))
    )
    centre, radius, signed = fit(pts, r, np.maximum(room, 0.0))
    worst = r.max(np.abs(signed))
    ok &= (room > 0) & np.isfinite(radius) & (radius > 0)
    v = pts - centre[r.owner]
    last = r.last
    open_end = last & ~ring[r.owner]
    step = _steps(v, r, ring)
    total = r.sum(step)
    way = np.where(total < 0, -1.0, 1.0)
    # Jitter along a dense circle steps back now and then; the points may back up along
    # it by less than the band's width, twice the aim (farther, the stroke runs back).
    # ``at``: each point's place round the circle from the first, in turns, the way
    # the stroke goes; an open stroke's arc spans all of them (before its first point
    # too, where the stroke backs up there).
    at = restarted_cumsum(step * way[r.owner], r.start) - step * way[r.owner]
    retreat = restarted_max(at, r.start) - at
    one_way = r.max(retreat * TAU * radius[r.owner]) <= 2.0 * params.aim * tol
    low, high = -r.max(-at), r.max(at)
    ok &= one_way & np.where(ring, np.abs(np.abs(total) - 1.0) < 1e-6, high - low < 1.0)
    # The arc between two points strays from their edge by its sagitta and their residuals.
    sag = radius[r.owner] * (1.0 - cos_sin_turns(np.abs(step) / 2)[0])
    after = np.roll(signed, -1)
    after[last] = signed[r.start]
    gap = sag + np.maximum(np.abs(signed), np.abs(after))
    gap[open_end] = 0.0
    sweep = np.where(ring, way, way * (high - low))
    error = _cubic_error(radius, sweep)
    worst, stray = worst + error, r.max(gap) + error
    # The stray, two bounds added (the arc's gap from the edges, the cubics' from the
    # arc), is held to the promise itself rather than to the aim inside it.
    ok &= (worst <= aim) & (stray <= tol)
    j = np.flatnonzero(ok)
    first = v[starts[j]]
    a0 = atan2_turns(first[:, 1], first[:, 0])
    a0 = np.where(ring[j], a0, a0 + way[j] * low[j])
    arcs = arc_cubics(centre[j], radius[j], a0, sweep[j])
    for i, controls in zip(j, arcs, strict=True):
        out[i] = (controls, float(worst[i]), float(stray[i]))
    return out


def _steps(v: FloatArray, r: Runs, ring: np.ndarray) -> FloatArray:
    """Each point's turn round its run's centre to the next point (``v``: the points
    less their centres; a ring's last point: to its first, an open run's: 0)."""
    nxt = np.roll(v, -1, axis=0)
    nxt[r.last] = v[r.start]
    step = atan2_turns(v[:, 0] * nxt[:, 1] - v[:, 1] * nxt[:, 0], dot2(v, nxt))
    step[r.last & ~ring[r.owner]] = 0.0
    return step


def _pieces(sweep: FloatArray) -> IntArray:
    """How many cubics :func:`arc_cubics` writes an arc of ``sweep`` turns in."""
    return np.maximum(1, np.ceil(np.abs(sweep) * 4 - 1e-9)).astype(np.intp)


def _cubic_error(radius: FloatArray, sweep: FloatArray) -> FloatArray:
    """How far :func:`arc_cubics`' cubics stray from their arc: ``QUARTER_ERROR``
    radii for a quarter turn, and for a cubic of q quarter turns at most q^6 of that (the
    error grows as the sixth power of the angle, and a little slower towards a quarter)."""
    q = 4.0 * np.abs(sweep) / _pieces(sweep)
    q2 = q * q
    return QUARTER_ERROR * (q2 * q2 * q2) * radius
