"""Shared whole-array geometry: safe norms and divisions, end stencils."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from circlesub.schemes import numerics
from circlesub.schemes.batch import Batch, FloatArray, IntArray
from circlesub.schemes.ends import EndKind, Ends

BoolArray = NDArray[np.bool_]

#: Below this the squares in a plain norm may have underflowed; such lengths are redone.
_TINY = 1e-150
#: The power of two they are scaled up by, exactly (it brings 5e-324 to 2e-143).
_UP = 600


def norm(v: FloatArray) -> FloatArray:
    """Euclidean norm along the last axis, accurate for lengths down to the subnormals.

    The fast ``sqrt(v.v)`` is exact in range for the scale-normalised inputs of the
    kernels; the rare lengths where the squares may have underflowed are redone with
    the vector scaled up by an exact power of two.
    """
    length = numerics.norm(v)
    small = length < _TINY
    if small.any():
        length[small] = np.ldexp(numerics.norm(np.ldexp(v[small], _UP)), -_UP)
    return length


def safe_div(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a / b`` where ``b != 0``, else 0 (a zero-length edge has no direction)."""
    # np.broadcast for the shape: np.broadcast_shapes builds arrays of both shapes
    # (half the time of a large batch's subdivision step went there).
    out = np.zeros(np.broadcast(a, b).shape)
    return np.divide(a, b, out=out, where=np.not_equal(b, 0))


def unit(v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit vectors along the last axis (zero for zero vectors) and the lengths."""
    length = norm(v)
    return safe_div(v, length[..., None]), length


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product; for 2D vectors the z component, shape ``(..., 1)``."""
    if a.shape[-1] == 2:
        return (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])[..., None]
    return np.cross(a, b)


def cross_axis(v: FloatArray, e: FloatArray) -> FloatArray:
    """``v x e`` for a curvature axis ``v`` (z-only ``(..., 1)`` in 2D) and an edge ``e``."""
    if e.shape[-1] == 2:
        return v * np.stack((-e[..., 1], e[..., 0]), axis=-1)
    return np.cross(v, e)


@dataclass(frozen=True, eq=False)
class EndStencil:
    """The points next to each end of every polyline, ready for the end rules.

    ``index[s, k]`` holds the global indices of ``A, B, C, D`` at end ``s`` (0 start,
    1 end) of polyline ``k``: ``A`` the end point, then inward. ``kind`` is the end
    condition actually applied: a rule needing more points than the polyline has
    falls back to the next lower one (not-a-knot -> constant-curvature with 3 points,
    constant-curvature -> natural with 2).
    """

    index: IntArray  # (2, m, 4)
    kind: np.ndarray  # (2, m) EndKind codes after fallback
    vector: FloatArray  # (2, m, d)
    open_: np.ndarray  # (m,) open polylines

    def points(self, points: FloatArray) -> tuple[FloatArray, ...]:
        """A, B, C, D, each of shape (2, m, d)."""
        gathered = points[self.index]
        return tuple(gathered[:, :, j] for j in range(4))

    def is_(self, kind: EndKind) -> np.ndarray:
        return self.kind == kind.code


def end_stencil(batch: Batch, ends: Ends) -> EndStencil:
    sizes = batch.sizes
    first, last = batch.offsets[:-1], batch.offsets[1:] - 1
    steps = np.minimum(np.arange(4)[None, :], (sizes - 1)[:, None].clip(0))
    index = np.stack((first[:, None] + steps, last[:, None] - steps))
    kind = ends.kind.copy()
    nak, cc, nat = (
        k.code for k in (EndKind.NOT_A_KNOT, EndKind.CONSTANT_CURVATURE, EndKind.NATURAL)
    )
    kind[(kind == nak) & (sizes < 4)] = cc
    kind[(kind == cc) & (sizes < 3)] = nat
    return EndStencil(index, kind, ends.vector, ~batch.closed)


def supported_by_data(
    batch: Batch, same: BoolArray, agree: BoolArray, real: BoolArray
) -> BoolArray:
    """The spans among ``same`` whose agreement the data show, not an end condition.

    Span ``i`` runs from point ``i`` to the next. ``agree`` marks the spans whose two
    ends see one circle, ``same`` those of them that would take its major arc, and
    ``real`` the spans whose two ends' values (curvature axes, normals) come from input
    points rather than an end condition. A span of ``same`` is kept if it is ``real``;
    an open polyline's end span also if the next span inward is ``agree`` and ``real``
    (four input points on one circle), so that an end value that agrees with its
    neighbour by construction is never taken as evidence of a circle.
    """
    keep = same & real
    opened = ~batch.closed & (batch.sizes >= 4)  # end spans with an inner neighbour
    if not opened.any():
        return keep
    head = batch.offsets[:-1][opened]  # span P0 -> P1
    tail = batch.offsets[1:][opened] - 2  # span P(n-1) -> Pn
    inner = agree & real
    keep[head] |= same[head] & inner[head + 1]
    keep[tail] |= same[tail] & inner[tail - 1]
    return keep


# Component-major ("structure of arrays") helpers: arrays of shape (d, N), each
# component contiguous; the kernels' hot loops use these.


def dot_c(a: FloatArray, b: FloatArray) -> FloatArray:
    """Dot product of ``(d, N)`` arrays, ``(N,)``."""
    out = a[0] * b[0]
    for i in range(1, len(a)):
        out += a[i] * b[i]
    return out


def norm_c(a: FloatArray) -> FloatArray:
    """Norm of ``(d, N)`` vectors, with :func:`norm`'s underflow repair."""
    length = np.sqrt(dot_c(a, a))
    small = length < _TINY
    if small.any():
        length[small] = norm(a[:, small].T)
    return length


def cross_c(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product of ``(d, N)`` arrays: ``(1, N)`` (z only) in 2D, ``(3, N)`` in 3D."""
    if len(a) == 2:
        return (a[0] * b[1] - a[1] * b[0])[None]
    return np.stack(
        (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    )


def nonzero(x: FloatArray) -> FloatArray:
    """``x`` with zeros replaced by ones: a divisor for quantities that are 0 there."""
    return np.where(x != 0, x, 1.0)


def column_abs_max(points: FloatArray) -> FloatArray:
    """``abs(points).max(axis=1)`` for ``(N, d)`` points, column by column (much faster)."""
    peak = np.abs(points[:, 0])
    for i in range(1, points.shape[1]):
        np.maximum(peak, np.abs(points[:, i]), out=peak)
    return peak


def pow2_exponents(points: FloatArray, offsets: IntArray) -> IntArray:
    """Per polyline, the exponent ``e`` with all its coordinates in ``[-2**e, 2**e]``."""
    sizes = np.diff(offsets)
    peak = np.zeros(len(sizes))
    nonempty = sizes > 0
    if nonempty.any():
        peak[nonempty] = np.maximum.reduceat(column_abs_max(points), offsets[:-1][nonempty])
    return np.frexp(peak)[1]


def scale_pow2(points: FloatArray, exponent: IntArray) -> FloatArray:
    """``points * 2**exponent`` row by row: exact (a power of two), and fast.

    ``exponent`` is per row (``(N,)``) or one value. Multiplying by the power of two
    is exact whenever the result is a normal number, like ``np.ldexp``; outside
    the range where ``2**e`` itself is a normal float, ``np.ldexp`` is used.
    """
    exponent = np.asarray(exponent)
    if exponent.size and (exponent.min() < -1000 or exponent.max() > 1000):
        return np.ldexp(points, exponent[..., None] if exponent.ndim else exponent)
    factor = np.ldexp(1.0, exponent)
    return points * (factor[:, None] if np.ndim(factor) else factor)
