"""The one input gate every batch passes before any maths.

In the manner of ``scipy.interpolate``: float64, shape ``(n, 2)`` or ``(n, 3)``,
finite values, then two documented normalisations:

- consecutive duplicate points are removed (a zero-length span has no direction,
  so no scheme could use it); on closed polylines the last point repeating the first
  counts as such a duplicate and is dropped;
- given normals are scaled to unit length (a zero normal is refused).

Finally each polyline is checked against the scheme's minimum size.
"""

from __future__ import annotations

import numpy as np

from circlesub.schemes import numerics
from circlesub.schemes.batch import Batch
from circlesub.schemes.errors import BAD_NORMAL, NOT_FINITE, TOO_SHORT, SchemeError
from circlesub.schemes.registry import Scheme


def validate(batch: Batch, scheme: Scheme) -> Batch:
    """Check and normalise ``batch`` for ``scheme``; raise :class:`SchemeError` if unfit.

    Examples
    --------
    >>> from circlesub.schemes import Batch, get_scheme, validate
    >>> square = Batch.from_polylines([[[0, 0], [1, 0], [1, 0], [1, 1], [0, 1], [0, 0]]], True)
    >>> validate(square, get_scheme("four-point")).sizes.tolist()
    [4]
    """
    points = np.asarray(batch.points)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise SchemeError(f"points must have shape (n, 2) or (n, 3), not {points.shape}")
    if not np.issubdtype(points.dtype, np.number) or np.iscomplexobj(points):
        raise SchemeError("points must be real numbers")
    points = points.astype(np.float64, copy=False)
    dim = points.shape[1]
    if dim not in scheme.dimensions:
        dims = " or ".join(f"{d}D" for d in scheme.dimensions)
        raise SchemeError(f"{scheme.name} takes {dims} polylines only, not {dim}D")
    if not np.isfinite(points).all():
        i = int(np.argmax(~np.isfinite(points).all(axis=1)))
        raise SchemeError(
            _at(batch, i, "coordinates must be finite numbers"), _owner(batch, i), rule=NOT_FINITE
        )

    normals = _normals(batch, scheme)

    # Drop a point equal to its predecessor in the same polyline.
    same = points[1:, 0] == points[:-1, 0]
    for axis in range(1, dim):
        same &= points[1:, axis] == points[:-1, axis]
    same[batch.offsets[1:-1][batch.sizes[1:] > 0] - 1] = False  # across polylines
    if same.any():
        keep = np.ones(len(points), dtype=bool)
        keep[1:] = ~same
        batch = _compress(points, normals, batch, keep)
        points, normals = batch.points, batch.normals
    # Closed: drop a last point that repeats the first.
    first, last = batch.offsets[:-1], batch.offsets[1:] - 1
    sizes = batch.sizes
    repeat = batch.closed & (sizes > 1)
    repeat[repeat] = (points[last[repeat]] == points[first[repeat]]).all(axis=1)
    if repeat.any():
        keep = np.ones(len(points), dtype=bool)
        keep[last[repeat]] = False
        batch = _compress(points, normals, batch, keep)
    else:
        batch = Batch(points, batch.offsets, batch.closed, normals)

    sizes = batch.sizes
    need = np.where(batch.closed, scheme.min_points_closed, scheme.min_points_open)
    short = sizes < need
    if short.any():
        k = int(np.argmax(short))
        kind = "a closed" if batch.closed[k] else "an open"
        distinct = "distinct point" if sizes[k] == 1 else "distinct points"
        raise SchemeError(
            f"has {sizes[k]} {distinct}; {scheme.name} needs at least {need[k]} for {kind} "
            "polyline",
            k,
            rule=TOO_SHORT,
            predicate=True,
        )
    return batch


def _owner(batch: Batch, i: int) -> int:
    """The polyline that point ``i`` belongs to."""
    return int(np.searchsorted(batch.offsets, i, side="right") - 1)


def _at(batch: Batch, i: int, message: str) -> str:
    return f"point {i - int(batch.offsets[_owner(batch, i)])}: {message}"


def _normals(batch: Batch, scheme: Scheme) -> np.ndarray | None:
    if batch.normals is None or not scheme.uses_normals:
        return None
    normals = np.asarray(batch.normals, dtype=np.float64)
    if normals.shape != (len(batch.points), 2):
        raise SchemeError(f"normals must have shape ({len(batch.points)}, 2), not {normals.shape}")
    given = ~np.isnan(normals).all(axis=1)
    bad = given & ~(np.isfinite(normals).all(axis=1) & normals.any(axis=1))
    if bad.any():
        i = int(np.argmax(bad))
        raise SchemeError(
            _at(batch, i, "normals must be finite and non-zero"), _owner(batch, i), rule=BAD_NORMAL
        )
    out = np.full_like(normals, np.nan)
    rows = normals[given]
    length = numerics.hypot(rows[:, 0], rows[:, 1])
    huge = ~np.isfinite(length)  # longer than the largest float: scaled down first
    if huge.any():
        rows[huge] /= np.abs(rows[huge]).max(axis=1)[:, None]
        length[huge] = numerics.hypot(rows[huge, 0], rows[huge, 1])
    out[given] = rows / length[:, None]
    return out


def _compress(
    points: np.ndarray, normals: np.ndarray | None, batch: Batch, keep: np.ndarray
) -> Batch:
    kept = np.zeros(len(points) + 1, dtype=np.intp)
    np.cumsum(keep, out=kept[1:])
    offsets = kept[batch.offsets]
    return Batch(points[keep], offsets, batch.closed, None if normals is None else normals[keep])
