"""A deliberately plain, span-by-span reading of SCHEMES.md section 2 (closed curves).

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


def conic_fit_svd(points: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """conic-fit's window fit as first shipped: one general SVD per window.

    A verbatim copy of ``circlesub.schemes.conicfit.fit_conics`` before the fast path
    (issue 13): rows ``f(p) = 0`` and ``grad f(p) x n = 0``, the ``xy`` column weighted
    by ``sqrt 2``; returns the unit coefficients ``(a, b, c, d, e, g)`` of the smallest
    right singular vector and all singular values, largest first.
    """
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
