"""Polylines too short or degenerate for their scheme: found before the core, written unrefined.

A polyline with fewer distinct points than its scheme needs (``min_points_open`` /
``min_points_closed``) is set aside by the plan instead of failing the whole file: it is
written through as it was, and one warning per document names them, with a hint;
``strict`` makes the first an error, located as the core's gate would. Distinct points
are counted as the gate counts them (consecutive repeats dropped), with a closing point
within :data:`SAME_POINT` of the start the same point.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from circlesub.config import Settings
from circlesub.errors import DataError
from circlesub.model import Document, Polyline

# A closing point within this distance of the start, relative to the polyline's size,
# is the start point (float noise from editors: 5.7e-14 seen in real icon sets).
SAME_POINT = 1e-9


def closes_on_start(points: np.ndarray) -> bool:
    """Whether the last point is the first, within :data:`SAME_POINT` of the extent."""
    if len(points) < 2 or points.ndim != 2:
        return False
    # Halves: no overflow at the float range's end (the ratio is what counts).
    extent = float(np.abs(points.max(axis=0) / 2 - points.min(axis=0) / 2).max())
    gap = float(np.abs(points[-1] / 2 - points[0] / 2).max())
    return gap <= SAME_POINT * extent


@dataclass(frozen=True, eq=False)
class Counts:
    """Per polyline of a document, measured in bulk (whole arrays, no per-point loop).

    Attributes
    ----------
    distinct : (m,) int
        Points left once consecutive repeats are dropped, as the core's gate does.
    closes : (m,) bool
        The last point is the first within :data:`SAME_POINT` of the extent (exactly
        equal included).
    exact : (m,) bool
        The last point equals the first exactly.
    """

    distinct: np.ndarray
    closes: np.ndarray
    exact: np.ndarray

    @classmethod
    def of(cls, document: Document) -> Counts:
        polylines = document.polylines
        m = len(polylines)
        sizes = np.array([len(p.points) for p in polylines], dtype=np.intp)
        dims = {p.points.shape[1] for p in polylines if p.points.ndim == 2 and len(p.points)}
        if m == 0 or len(dims) != 1 or not sizes.all():
            return cls(
                *(
                    np.array([_one(p.points, k) for p in polylines], dtype=dtype)
                    for k, dtype in enumerate((np.intp, bool, bool))
                )
            )
        pts = np.concatenate([p.points for p in polylines])
        first = np.zeros(m, dtype=np.intp)
        np.cumsum(sizes[:-1], out=first[1:])
        last = first + sizes - 1
        moved = np.ones(len(pts), dtype=bool)  # point differs from its predecessor
        moved[1:] = (pts[1:] != pts[:-1]).any(axis=1)
        moved[first] = True
        distinct = np.add.reduceat(moved, first).astype(np.intp)
        extent = (np.maximum.reduceat(pts, first) - np.minimum.reduceat(pts, first)).max(axis=1)
        gap = np.abs(pts[last] - pts[first]).max(axis=1)
        closes = (sizes > 1) & (gap <= SAME_POINT * extent)
        return cls(distinct, closes, (sizes > 1) & (gap == 0))


def _one(points: np.ndarray, what: int) -> int | bool:
    """One polyline's :class:`Counts` field, for the mixed and empty cases."""
    if points.ndim != 2 or len(points) == 0:
        return 0 if what == 0 else False
    if what == 0:
        return 1 + int((points[1:] != points[:-1]).any(axis=1).sum())
    if what == 1:
        return closes_on_start(points)
    return len(points) > 1 and bool(np.array_equal(points[0], points[-1]))


def closing_repeat_dropped(document: Document, closed: list[bool]) -> Document:
    """The document with a closed polyline's last point dropped where it is the first
    within :data:`SAME_POINT` but not exactly (the core's gate drops exact repeats)."""
    counts = Counts.of(document)
    sizes = np.array([len(p.points) for p in document.polylines], dtype=np.intp)
    trim = np.asarray(closed, dtype=bool) & counts.closes & ~counts.exact & (sizes > 2)
    if not trim.any():
        return document
    out = list(document.polylines)
    for k in np.flatnonzero(trim).tolist():
        p = out[k]
        out[k] = replace(
            p,
            points=p.points[:-1],
            normals=None if p.normals is None else p.normals[:-1],
            lines=None if p.lines is None else p.lines[:-1],
        )
    return replace(document, polylines=out)


def distinct_points(points: np.ndarray, closed: bool) -> int:
    """Points left once consecutive repeats (and a closing repeat) are dropped, as the
    core's gate does, with a closing point within :data:`SAME_POINT` the same point."""
    n = int(_one(points, 0))
    return n - 1 if closed and n > 1 and closes_on_start(points) else n


#: Said of a too-short polyline that ``closed: auto`` closed (docs/formats.md).
CLOSED_BY_REPEAT = " (closed because its last point repeats its first; --open keeps it open)"


def closed_by_repeat(poly: Polyline, setting: object) -> bool:
    """Whether ``closed: auto`` closed ``poly`` only because its last point repeats its
    first (not the format, not ``--closed``)."""
    pts = poly.points
    return (
        setting == "auto"
        and poly.closed is None
        and len(pts) > 2
        and bool(np.array_equal(pts[0], pts[-1]))
    )


def too_short(
    document: Document,
    settings: list[Settings],
    closed: list[bool],
    strict: bool,
    warn: Callable[[str], None],
) -> list[bool]:
    """Per polyline, whether it is too short for its scheme (written through unrefined).

    One warning per document names them; with ``strict`` the first is an error.
    """
    counts = Counts.of(document)
    is_closed = np.asarray(closed, dtype=bool)
    distinct = counts.distinct - (is_closed & counts.closes & (counts.distinct > 1))
    need = np.array(
        [
            s.scheme.min_points_closed if c else s.scheme.min_points_open
            for s, c in zip(settings, closed, strict=True)
        ],
        dtype=np.intp,
    )
    aside = (distinct < need).tolist()
    short = np.flatnonzero(distinct < need).tolist()
    if not short:
        return aside
    k = short[0]
    poly, c = document.polylines[k], closed[k]
    n, scheme = distinct_points(poly.points, c), settings[k].scheme
    least = scheme.min_points_closed if c else scheme.min_points_open
    detail = (
        f"polyline {poly.id!r} has {n} distinct point{'' if n == 1 else 's'}; {scheme.name} "
        f"needs at least {least} for {'a closed' if c else 'an open'} polyline"
    )
    if strict:
        hint = CLOSED_BY_REPEAT if c and closed_by_repeat(poly, settings[k].closed) else ""
        raise DataError(f"{detail}{hint} (--strict)", poly.where or document.source)
    names = ", ".join(repr(document.polylines[j].id) for j in short[:3])
    more = f" and {len(short) - 3} more" if len(short) > 3 else ""
    count = f"{len(short)} polyline{'s' if len(short) > 1 else ''}"
    warn(
        f"{document.source}: {count} too short or degenerate to refine, written unchanged: "
        f"{names}{more} (the first: {detail}; --strict makes this an error)"
    )
    return aside
