"""Refinement: the entry points that validate, normalise scale and run the steps."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from circlesub.schemes.batch import Batch, FloatArray
from circlesub.schemes.ends import EndCondition, EndKind, Ends
from circlesub.schemes.errors import DUMMY_TOO_FAR, OUT_OF_RANGE, SchemeError
from circlesub.schemes.gate import validate
from circlesub.schemes.registry import Scheme, get_scheme
from circlesub.schemes.stencil import pow2_exponents, scale_pow2

EndSpec = Any  # "NAME[:X,Y[,Z]]", a mapping, an EndCondition, or a sequence of them (one per
# polyline); every spelling goes through EndCondition.parse (schemes/ends.py)


def resolve_ends(scheme: Scheme, spec: EndSpec, count: int) -> EndCondition | list[EndCondition]:
    """Canonical end condition(s) for ``scheme``; None means the scheme's default."""
    if spec is None:
        return EndCondition(scheme.default_end)
    if isinstance(spec, Sequence) and not isinstance(spec, str):
        conds = [resolve_ends(scheme, s, 1) for s in spec]
        return conds  # type: ignore[return-value]
    cond = EndCondition.parse(spec)
    scheme.check_end(cond.kind)
    return cond


def refine(
    batch: Batch,
    scheme: str | Scheme,
    depth: int,
    start: EndSpec = None,
    end: EndSpec = None,
    *,
    max_points: int | None = None,
    **options: Any,
) -> Batch:
    """Refine every polyline of ``batch`` by ``depth`` steps of ``scheme``.

    Parameters
    ----------
    batch : Batch
        The input polylines (validated here by :func:`circlesub.schemes.gate.validate`).
    scheme : str or Scheme
        A registered name (with ``options``) or a scheme instance.
    depth : int
        Number of steps, >= 0.
    start, end : end condition, or a sequence of them (one per polyline)
        For open polylines; None takes the scheme's default.
    max_points : int, optional
        Refuse, before allocating, a job whose output would exceed this many points.

    Returns
    -------
    Batch
        The refined polylines (normals too, for the schemes that carry them).

    Examples
    --------
    >>> from circlesub.schemes import Batch, refine
    >>> square = Batch.from_polylines([[[0, 0], [1, 0], [1, 1], [0, 1]]], closed=True)
    >>> refine(square, "chaikin", 1).points.tolist()[:3]
    [[0.25, 0.0], [0.75, 0.0], [1.0, 0.25]]
    """
    scheme = get_scheme(scheme, **options)
    if isinstance(depth, bool) or not isinstance(depth, int | np.integer) or depth < 0:
        raise SchemeError(f"depth must be a whole number >= 0, not {depth!r}")
    return subdivide(validate(batch, scheme), scheme, depth, start, end, max_points=max_points)


def subdivide(
    valid: Batch,
    scheme: Scheme,
    depth: int,
    start: EndSpec = None,
    end: EndSpec = None,
    *,
    max_points: int | None = None,
) -> Batch:
    """:func:`refine` for a batch that has already passed :func:`circlesub.schemes.gate.validate`
    for ``scheme`` (callers that validate first, to plan sizes, need not do it twice)."""
    if isinstance(depth, bool) or not isinstance(depth, int | np.integer) or depth < 0:
        raise SchemeError(f"depth must be a whole number >= 0, not {depth!r}")
    ends = Ends.build(
        resolve_ends(scheme, start, valid.count),
        resolve_ends(scheme, end, valid.count),
        valid.count,
        valid.dim,
    )
    if max_points is not None:
        check_size(scheme, valid, int(depth), max_points)
    work, ends, exponent = scale_to_unit(valid, ends)
    for _ in range(int(depth)):
        work = scheme.step(work, ends)
    return scale_back(work, exponent)


def depth_that_fits(
    scheme: Scheme, sizes: ArrayLike, closed: ArrayLike, depth: int, max_points: float
) -> int:
    """The largest depth up to ``depth`` whose output stays within ``max_points`` (or 0)."""
    sizes, closed = np.asarray(sizes), np.asarray(closed, dtype=bool)
    while depth > 0 and scheme.total_after(sizes, closed, depth) > max_points:
        depth -= 1
    return depth


def check_size(scheme: Scheme, batch: Batch, depth: int, max_points: int) -> None:
    """Raise if ``depth`` steps would make more than ``max_points`` points in all."""
    total = scheme.total_after(batch.sizes, batch.closed, depth)
    if total <= max_points:
        return
    fits = depth_that_fits(scheme, batch.sizes, batch.closed, depth, max_points)
    raise SchemeError(
        f"depth {depth} would make {total:,} points, more than max_points={max_points:,}; "
        f"depth {fits} fits"
    )


#: A dummy point may lie at most this many times the polyline's size from the origin
#: (beyond, the refined points could overflow once scaled back).
DUMMY_REACH_BITS = 20


def scale_to_unit(batch: Batch, ends: Ends) -> tuple[Batch, Ends, np.ndarray]:
    """Scale each polyline by a power of two into [-1, 1] (exact, and no overflow later).

    Every scheme is at least similarity invariant, so refining the scaled copy and
    scaling back gives the same points, and kept input points stay bit-identical.
    Dummy points are scaled with their polyline; one farther than ``2**20`` times
    the polyline's size is refused.
    """
    if len(batch.points) == 0:
        return batch, ends, np.zeros(0, dtype=np.intp)
    exponent = pow2_exponents(batch.points, batch.offsets)
    per_point = exponent[0] if batch.count == 1 else exponent[batch.topology.seg]
    points = scale_pow2(batch.points, -per_point)
    dummy = ends.mask(EndKind.DUMMY_POINT) & ~batch.closed[None, :]
    vector = ends.vector
    if dummy.any():
        vector = vector.copy()
        side, k = np.nonzero(dummy)
        with np.errstate(over="ignore"):  # too far to scale: refused just below
            scaled = np.ldexp(vector[side, k], -exponent[k][:, None])
        far = np.abs(scaled).max(axis=1) > float(2**DUMMY_REACH_BITS)
        if far.any():
            bad = int(k[np.argmax(far)])
            raise SchemeError(
                "dummy-point is too far away: more than 2^20 times the polyline's size",
                bad,
                rule=DUMMY_TOO_FAR,
            )
        vector[side, k] = scaled
    return batch.with_points(points, batch.normals), Ends(ends.kind, vector), exponent


def scale_back(batch: Batch, exponent: np.ndarray) -> Batch:
    """Undo :func:`scale_to_unit` on a batch refined from the scaled copy."""
    if len(batch.points) == 0:
        return batch
    per_point = exponent[0] if batch.count == 1 else exponent[batch.topology.seg]
    with np.errstate(over="ignore"):
        points = scale_pow2(batch.points, per_point)
    if not np.isfinite(points).all():
        i = int(np.argmax(~np.isfinite(points).all(axis=1)))
        raise SchemeError(
            "the refined curve leaves the floating-point range (coordinates near "
            "1.8e308); scale the input down",
            int(np.searchsorted(batch.offsets, i, side="right") - 1),
            rule=OUT_OF_RANGE,
        )
    return batch.with_points(points, batch.normals)


def refine_polyline(
    points: ArrayLike,
    scheme: str | Scheme = "circle-four-point",
    depth: int = 4,
    *,
    closed: bool = False,
    start: EndSpec = None,
    end: EndSpec = None,
    normals: ArrayLike | None = None,
    **options: Any,
) -> FloatArray:
    """Refine one polyline; a convenience wrapper around :func:`refine`.

    Returns
    -------
    (m, d) float
        The refined points.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2:
        raise SchemeError(f"points must have shape (n, 2) or (n, 3), not {pts.shape}")
    batch = Batch(
        pts,
        np.array([0, len(pts)], dtype=np.intp),
        np.array([closed]),
        None if normals is None else np.asarray(normals, dtype=np.float64),
    )
    return refine(batch, scheme, depth, start, end, **options).points
