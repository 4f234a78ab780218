"""A deliberately plain, span-by-span reading of docs/mathematics.md section 2 (closed curves).

It uses the paper's own form (apex ``Q``, weights ``(1, h, 1)``) rather than the
kernel's ``cQ`` form, so agreement checks the algebra as well; three flags switch
on the printed misprints, each of which must break circle reproduction.
"""

from __future__ import annotations

import numpy as np


def circle_four_point_closed(
    p: np.ndarray,
    *,
    printed_apex: bool = False,
    printed_weight: bool = False,
    printed_r_order: bool = False,
) -> np.ndarray:
    p = np.asarray(p, dtype=np.float64)
    if p.shape[1] == 2:
        p = np.column_stack((p, np.zeros(len(p))))
        flat = True
    else:
        flat = False
    n = len(p)
    v = np.zeros((n, 3))
    e = np.zeros(n)
    for j in range(n):
        a, b, c = p[j - 1], p[j], p[(j + 1) % n]
        e[j] = np.linalg.norm(c - a)
        v[j] = np.cross(c - b, b - a) / (np.linalg.norm(c - b) * np.linalg.norm(b - a) * e[j])
    out = []
    for j in range(n):
        b, c = p[j], p[(j + 1) % n]
        dl, dr = np.sqrt(e[j]), np.sqrt(e[(j + 1) % n])
        vnew = (dr * v[j] + dl * v[(j + 1) % n]) / (dl + dr)
        chord = c - b
        r = np.cross(chord, vnew) if printed_r_order else np.cross(vnew, chord)
        if np.linalg.norm(r) > 1:
            r = r / np.linalg.norm(r)
        cos = np.sqrt(1 - r @ r)
        length = np.linalg.norm(chord)
        if printed_apex:
            q = (b + c + length * r) / (2 * cos)
        else:
            q = (b + c) / 2 + length * r / (2 * cos)
        h = cos * (1 - cos) / (r @ r) if printed_weight else cos
        t = dl / (dl + dr)
        w0, w1, w2 = (1 - t) ** 2, 2 * t * (1 - t) * h, t**2
        out.append(b)
        out.append((w0 * b + w1 * q + w2 * c) / (w0 + w1 + w2))
    res = np.array(out)
    return res[:, :2] if flat else res


def curvature_shifted(batch):
    """schemes.analysis.curvature as first written (before issue 13): each neighbour a
    shifted copy of the points, both edges and both lengths computed separately."""
    from circlesub.schemes.analysis import ROUNDING_TURN, _saturate_ldexp, _scaled
    from circlesub.schemes.stencil import cross_c, nonzero, norm_c

    if len(batch.points) == 0:
        return np.zeros(0)
    topo = batch.topology
    pts, exponent = _scaled(batch)
    after, before = topo.shift(pts, 1), topo.shift(pts, -1)
    u, v = pts - before, after - pts
    la, lb = nonzero(norm_c(u)), nonzero(norm_c(v))
    u /= la
    v /= lb
    chord = norm_c(after - before)
    turn = cross_c(u, v)[0] if len(pts) == 2 else norm_c(cross_c(u, v))
    with np.errstate(over="ignore", divide="ignore"):
        turn[np.abs(turn) <= ROUNDING_TURN * (1.0 / la + 1.0 / lb)] = 0.0
    with np.errstate(over="ignore"):
        scaled = 2.0 * turn / nonzero(chord)
    kappa = _saturate_ldexp(scaled, -exponent)
    opened = ~batch.closed & (batch.sizes > 0)
    kappa[topo.first[opened]] = np.nan
    kappa[topo.last[opened]] = np.nan
    return kappa


def arc_length_shifted(batch):
    """schemes.analysis.arc_length as first written (before issue 13)."""
    from circlesub.schemes.analysis import _saturate_ldexp, _scaled, _segmented_cumsum
    from circlesub.schemes.stencil import norm_c

    if len(batch.points) == 0:
        return np.zeros(0)
    topo = batch.topology
    pts, exponent = _scaled(batch)
    edge = norm_c(pts - topo.shift(pts, -1))
    edge[topo.first[batch.sizes > 0]] = 0.0
    return _saturate_ldexp(_segmented_cumsum(edge, batch.offsets), exponent)
