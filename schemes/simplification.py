"""Topology-preserving simplification of many polylines at once (shapely 2, GEOS).

It works in the x-y plane, as shapely does: 3-d polylines are left as they are (a
projected tolerance would be wrong for them). shapely is imported only when GEOS has
work to do (importing it is some 30 ms, most of a tiny job's own time).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from circlesub.schemes.crossings import line_geometries
from circlesub.schemes.stencil import pow2_exponents, scale_pow2

IntArray = NDArray[np.intp]


@dataclass(frozen=True, eq=False)
class Simplified:
    """What :func:`simplify` kept.

    Attributes
    ----------
    keep : list of (n_k,) int
        Per polyline, the indices of the kept points (in order; all of them where the
        polyline was not simplified).
    removed : (m,) int
        Points removed from each polyline.
    skipped : list of int
        Polylines left alone because they are 3-d.
    """

    keep: list[IntArray]
    removed: IntArray
    skipped: list[int]


def simplify(
    polylines: Sequence[ArrayLike],
    closed: Sequence[bool],
    tolerance: ArrayLike,
    min_points: ArrayLike,
) -> Simplified:
    """Topology-preserving simplification of many polylines at once.

    Parameters
    ----------
    polylines : sequence of (n_k, d) float
    closed : (m,) bool
        Closed polylines are simplified as rings (they stay closed); a last point that
        repeats the first is dropped.
    tolerance : float or (m,) float
        Douglas-Peucker tolerance in input units; NaN or <= 0 leaves that polyline as is.
    min_points : int or (m,) int
        Fewest distinct points to keep (the scheme's minimum): a polyline that would
        end up with fewer keeps all its points.

    Returns
    -------
    Simplified
        Indices into each input polyline, so that normals and source lines can follow.

    Notes
    -----
    ``shapely.simplify(..., preserve_topology=True)`` (GEOS
    TopologyPreservingSimplifier) keeps a subset of the vertices, so each point's index
    is carried through as its z coordinate and read back. A ring may come back rotated;
    the kept indices are sorted back into input order.
    """
    m = len(polylines)
    arrays = [np.asarray(p, dtype=np.float64) for p in polylines]
    sizes = np.array([len(a) for a in arrays], dtype=np.intp)
    closed_arr = np.asarray(closed, dtype=bool).reshape(m)
    tol = np.broadcast_to(np.asarray(tolerance, dtype=np.float64), (m,))
    need = np.broadcast_to(np.asarray(min_points, dtype=np.intp), (m,))
    keep = [np.arange(n, dtype=np.intp) for n in sizes]
    dims = np.array([a.shape[1] if a.ndim == 2 else 0 for a in arrays], dtype=np.intp)
    skipped = [k for k in range(m) if dims[k] == 3 and tol[k] > 0]
    if m == 0:
        return Simplified(keep, np.zeros(0, dtype=np.intp), skipped)
    finite = np.array([bool(np.isfinite(a).all()) for a in arrays])
    # Ring input with the first point repeated at the end: drop the repeat.
    repeat = np.array(
        [
            c and n > 1 and bool(np.array_equal(a[0], a[-1]))
            for a, c, n in zip(arrays, closed_arr, sizes, strict=True)
        ],
        dtype=bool,
    )
    usable = sizes - repeat
    todo = np.flatnonzero(
        (dims == 2) & finite & (tol > 0) & (usable > np.maximum(need, 2)) & ~np.isnan(tol)
    )
    if len(todo):
        coords, offsets = _stack([arrays[k] for k in todo], usable[todo])
        # Each polyline scaled by a power of two into [-1, 1] (exact): GEOS then never
        # overflows on coordinates near 1e308.
        exponent = pow2_exponents(coords[:, :2], offsets)
        seg = np.repeat(np.arange(len(todo)), np.diff(offsets))
        coords[:, :2] = scale_pow2(coords[:, :2], -exponent[seg])
        geoms = line_geometries(coords, offsets, closed_arr[todo])
        with np.errstate(over="ignore"):  # a huge tolerance: simplify as far as it goes
            scaled_tol = np.minimum(np.ldexp(tol[todo], -exponent), 1e300)
        import shapely

        out = shapely.simplify(geoms, scaled_tol, preserve_topology=True)
        xyz = shapely.get_coordinates(out, include_z=True)
        # z carries the global index; np.unique sorts (polyline-major) and drops the
        # ring's closing repeat.
        kept = np.unique(xyz[:, 2].astype(np.intp))
        owner = np.searchsorted(offsets, kept, side="right") - 1
        counts = np.bincount(owner, minlength=len(todo))
        local = kept - offsets[owner]
        parts = np.split(local, np.cumsum(counts)[:-1])
        for j, k in enumerate(todo):
            if counts[j] >= need[k] and len(parts[j]) >= (3 if closed_arr[k] else 2):
                keep[k] = parts[j]
    removed = sizes - np.array([len(k) for k in keep], dtype=np.intp)
    return Simplified(keep, removed, skipped)


def _stack(
    arrays: Sequence[NDArray[np.float64]], counts: IntArray
) -> tuple[NDArray[np.float64], IntArray]:
    """x, y and the global index as z, of the first ``counts`` points; the offsets."""
    offsets = np.zeros(len(arrays) + 1, dtype=np.intp)
    np.cumsum(counts, out=offsets[1:])
    xy = np.concatenate([a[:n, :2] for a, n in zip(arrays, counts, strict=True)])
    return np.column_stack([xy, np.arange(len(xy), dtype=np.float64)]), offsets
