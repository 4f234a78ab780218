"""A deliberately plain, span-by-span reading of docs/mathematics.md section 2 (closed curves).

It uses the paper's own form (apex ``Q``, weights ``(1, h, 1)``) rather than the
kernel's ``cQ`` form, so agreement checks the algebra as well; three flags switch
on the printed misprints, each of which must break circle reproduction.
"""

from __future__ import annotations

import numpy as np

from circlesub.schemes.circlefit import unit2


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


def conic_fit_svd(
    points: np.ndarray, normals: np.ndarray, order: tuple[int, ...] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """conic-fit's window fit as first shipped: one general SVD per window.

    A verbatim copy of ``circlesub.schemes.conicfit.fit_conics`` before the fast path
    (issue 13): rows ``f(p) = 0`` and ``grad f(p) x n = 0``, the ``xy`` column weighted
    by ``sqrt 2``; returns the unit coefficients ``(a, b, c, d, e, g)`` of the smallest
    right singular vector and all singular values, largest first. ``order`` takes
    the window's points in that order instead: the same least-squares problem, so the
    difference shows the SVD's own rounding noise.
    """
    if order is not None:
        points, normals = points[:, order], normals[:, order]
    x, y = points[..., 0], points[..., 1]
    nx, ny = normals[..., 0], normals[..., 1]
    one, zero = np.ones_like(x), np.zeros_like(x)
    f_rows = np.stack((x * x, x * y, y * y, x, y, one), axis=-1)
    g_rows = np.stack((2 * x * ny, y * ny - x * nx, -2 * y * nx, ny, -nx, zero), axis=-1)
    rows = np.concatenate((f_rows, g_rows), axis=1)
    rows[..., 1] *= np.sqrt(2.0)
    _, sv, vh = np.linalg.svd(rows, full_matrices=False)
    coef = vh[:, -1, :].copy()
    coef[:, 1] *= np.sqrt(2.0)
    return coef, sv


def conic_fit_points_svd(
    p: np.ndarray,
    normals: np.ndarray,
    window: np.ndarray,
    q_circle: np.ndarray,
    nq_circle: np.ndarray,
    sagitta_fraction: float,
    order: tuple[int, ...] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """conic-fit's new points and normals as first shipped (``ConicFit._conic_points``).

    The SVD fit of every window (:func:`conic_fit_svd`, ``order`` passed on) and the
    guards, verbatim but for the module prefixes; tests swap it in to compare the fast
    path with it.
    """
    pts = p[window]  # (S, 4, 2): A, B, C, D
    nrm = normals[window]
    centre = pts.mean(axis=1)
    scale = np.hypot(*(pts - centre[:, None]).transpose(2, 0, 1)).max(axis=1)
    spread = scale > 0
    u = np.zeros_like(pts)
    np.divide(pts - centre[:, None], scale[:, None, None], out=u, where=spread[:, None, None])
    coef, sv = conic_fit_svd(u, nrm, order)
    gap = np.zeros(len(sv))
    np.divide(sv[:, -2], sv[:, 0], out=gap, where=sv[:, 0] > 0)
    ok = spread & (gap > CONIC_UNDETERMINED)
    exact = sv[:, -1] <= CONIC_CONSISTENT * sv[:, -2]
    ub, uc = u[:, 1], u[:, 2]
    mid = 0.5 * (ub + uc)
    y, chord = unit2(_conic_perp(uc - ub))
    qa, qb, qc, qd, qe, qg = (coef[:, i] for i in range(6))
    alpha = qa * y[:, 0] ** 2 + qb * y[:, 0] * y[:, 1] + qc * y[:, 1] ** 2
    grad_mid = _conic_gradient(coef, mid)
    beta = _conic_dot(grad_mid, y)
    gamma = (
        qa * mid[:, 0] ** 2
        + qb * mid[:, 0] * mid[:, 1]
        + qc * mid[:, 1] ** 2
        + qd * mid[:, 0]
        + qe * mid[:, 1]
        + qg
    )
    s, root = _conic_nearest_root(alpha, beta, gamma)
    ok &= root & (np.abs(s) <= chord)
    s_circle = np.zeros_like(scale)
    np.divide(
        _conic_dot(q_circle - (centre + scale[:, None] * mid), y),
        scale,
        out=s_circle,
        where=spread,
    )
    band = sagitta_fraction * np.abs(s_circle)
    depart = np.abs(s - s_circle)
    ok &= exact | (depart <= band)
    ok &= ~_conic_on_circle(u, nrm)
    s = np.where(ok, s, s_circle)
    q = np.where(ok[:, None], centre + scale[:, None] * (mid + s[:, None] * y), q_circle)
    g, glen = unit2(_conic_gradient(coef, mid + s[:, None] * y))
    g = np.where((_conic_dot(g, nq_circle) < 0)[:, None], -g, g)
    nq = np.where((ok & (glen > 0))[:, None], g, nq_circle)
    return q, nq


# conic-fit's constants and helpers as first shipped (circlesub.schemes.conicfit).
CONIC_UNDETERMINED = 1e-13
CONIC_CONSISTENT = 1e-6
CONIC_ON_CIRCLE = 1e-9
CONIC_TINY_CHORD = 1e-150


def _conic_perp(v: np.ndarray) -> np.ndarray:
    return np.stack((-v[..., 1], v[..., 0]), axis=-1)


def _conic_dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _conic_gradient(coef: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``grad f`` at points ``u`` (S, 2) of conics ``coef`` (S, 6)."""
    a, b, c, d, e = (coef[:, i] for i in range(5))
    return np.stack(
        (2 * a * u[:, 0] + b * u[:, 1] + d, b * u[:, 0] + 2 * c * u[:, 1] + e), axis=-1
    )


def _conic_nearest_root(
    alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Root of ``alpha s^2 + beta s + gamma`` nearest 0, and where one exists.

    The stable form ``s = -2 gamma / (beta + sign(beta) sqrt(disc))`` picks the root
    of smaller magnitude without cancellation.
    """
    disc = beta * beta - 4 * alpha * gamma
    real = disc >= 0
    denom = beta + np.where(beta < 0, -1.0, 1.0) * np.sqrt(np.where(real, disc, 0.0))
    ok = real & (denom != 0)
    s = np.zeros_like(beta)
    np.divide(-2 * gamma, denom, out=s, where=ok)
    return s, ok & np.isfinite(s)


def _conic_on_circle(u: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Windows ``A, B, C, D`` (local coordinates, normals) that lie on one circle.

    The circle (or line) through ``B`` and ``C`` with normal ``n_B`` at ``B`` is
    ``g(X) = k |X - B|^2 - 2 n_B . (X - B) = 0`` with ``k = 2 n_B . (C - B) / |C - B|^2``
    (its curvature, finite even when straight); ``|grad g| = 2`` on it. A window is on
    it when ``g(A), g(D)`` and the cross products of ``grad g`` with ``n_A, n_C, n_D``
    are all within ``CONIC_ON_CIRCLE``.
    """
    ub, nb = u[:, 1], n[:, 1]
    along, length = unit2(u[:, 2] - ub)
    # |C - B| is at most 2 in window units; a chord below CONIC_TINY_CHORD of the window
    # (whose circle could overflow) is never taken for a circle.
    usable = length > CONIC_TINY_CHORD
    k = np.zeros_like(length)
    np.divide(2 * _conic_dot(nb, along), length, out=k, where=usable)
    rel = u - ub[:, None]
    g = k[:, None] * _conic_dot(rel, rel) - 2 * _conic_dot(nb[:, None], rel)
    grad = 2 * k[:, None, None] * rel - 2 * nb[:, None]
    cross = grad[..., 0] * n[..., 1] - grad[..., 1] * n[..., 0]
    near = (np.abs(g) <= CONIC_ON_CIRCLE).all(axis=1) & (np.abs(cross) <= 2 * CONIC_ON_CIRCLE).all(
        axis=1
    )
    return usable & near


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
