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
from dataclasses import replace

import numpy as np

from circlesub.config import Settings
from circlesub.errors import DataError
from circlesub.model import Document

# A closing point within this distance of the start, relative to the polyline's size,
# is the start point (float noise from editors: 5.7e-14 seen in real icon sets).
SAME_POINT = 1e-9


def closes_on_start(points: np.ndarray) -> bool:
    """Whether the last point is the first, within :data:`SAME_POINT` of the extent."""
    if len(points) < 2 or points.ndim != 2:
        return False
    extent = float(np.abs(points.max(axis=0) - points.min(axis=0)).max())
    gap = float(np.abs(points[-1] - points[0]).max())
    return gap <= SAME_POINT * extent


def closing_repeat_dropped(document: Document, closed: list[bool]) -> Document:
    """The document with a closed polyline's last point dropped where it is the first
    within :data:`SAME_POINT` but not exactly (the core's gate drops exact repeats)."""
    out, changed = [], False
    for p, c in zip(document.polylines, closed, strict=True):
        pts = p.points
        if c and len(pts) > 2 and closes_on_start(pts) and not np.array_equal(pts[0], pts[-1]):
            p = replace(
                p,
                points=pts[:-1],
                normals=None if p.normals is None else p.normals[:-1],
                lines=None if p.lines is None else p.lines[:-1],
            )
            changed = True
        out.append(p)
    return replace(document, polylines=out) if changed else document


def distinct_points(points: np.ndarray, closed: bool) -> int:
    """Points left once consecutive repeats (and a closing repeat) are dropped, as the
    core's gate does, with a closing point within :data:`SAME_POINT` the same point."""
    if points.ndim != 2 or len(points) == 0:
        return 0
    n = 1 + int((points[1:] != points[:-1]).any(axis=1).sum())
    if closed and n > 1 and closes_on_start(points):
        n -= 1
    return n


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
    aside = []
    for poly, s, c in zip(document.polylines, settings, closed, strict=True):
        need = s.scheme.min_points_closed if c else s.scheme.min_points_open
        aside.append(distinct_points(poly.points, c) < need)
    short = [k for k, a in enumerate(aside) if a]
    if not short:
        return aside
    k = short[0]
    poly, c = document.polylines[k], closed[k]
    n, scheme = distinct_points(poly.points, c), settings[k].scheme
    need = scheme.min_points_closed if c else scheme.min_points_open
    detail = (
        f"polyline {poly.id!r} has {n} distinct point{'' if n == 1 else 's'}; {scheme.name} "
        f"needs at least {need} for {'a closed' if c else 'an open'} polyline"
    )
    if strict:
        hint = ""
        if c and poly.closed is None:
            hint = " (closed because its last point repeats its first; --open keeps it open)"
        raise DataError(f"{detail}{hint} (--strict)", poly.where or document.source)
    names = ", ".join(repr(document.polylines[j].id) for j in short[:3])
    more = f" and {len(short) - 3} more" if len(short) > 3 else ""
    count = f"{len(short)} polyline{'s' if len(short) > 1 else ''}"
    warn(
        f"{document.source}: {count} too short or degenerate to refine, written unchanged: "
        f"{names}{more} (the first: {detail}; --strict makes this an error)"
    )
    return aside
