"""``--corner-angle``: each document's polylines cut at their corners before the core,
and the refined pieces joined again after it (:mod:`circlesub.schemes.corners`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from circlesub.jobs.job import Result
from circlesub.model import Document, Polyline
from circlesub.schemes import (
    Batch,
    Join,
    arc_length_and_curvature,
    join_pieces,
    split_at_corners,
    typical_edge,
)


def split(
    document: Document, closed: list[bool], degrees: float, drawn: bool = False
) -> tuple[Document, list[bool], list[Join]]:
    """The document with every polyline cut at its corners, and how to join it again;
    ``drawn`` (an SVG drawing): at the ends of its long straight edges too."""
    out: list[Polyline] = []
    piece_closed: list[bool] = []
    joins: list[Join] = []
    sampling = typical_edge([p.points for p in document.polylines]) if drawn else None
    for poly, c in zip(document.polylines, closed, strict=True):
        first = len(out)
        cut = split_at_corners(poly.points, c, degrees, sampling)
        if cut is None:
            out.append(poly)
            piece_closed.append(c)
            joins.append(Join(first, first + 1, c, False))
            continue
        for rows in cut:
            out.append(
                replace(
                    poly,
                    points=poly.points[rows],
                    closed=False,
                    normals=None if poly.normals is None else poly.normals[rows],
                    lines=None if poly.lines is None else poly.lines[rows],
                )
            )
            piece_closed.append(False)
        joins.append(Join(first, len(out), c, True))
    return replace(document, polylines=out), piece_closed, joins


def unsplit(result: Result, joins: list[Join], whole: Document) -> Result:
    """The refined pieces of :func:`split` joined into the polylines of ``whole``, the
    document before the split."""
    refined = result.refined
    points, closed, is_input = join_pieces(
        refined.points, refined.offsets, result.refined.is_input, joins
    )
    batch = Batch.from_polylines(points, closed)
    s, kappa = arc_length_and_curvature(batch)
    firsts = [j.first for j in joins]
    spans = [range(j.first, j.stop) for j in joins]
    return Result(
        replace(
            refined,
            batch=batch,
            is_input=is_input,
            ids=[poly.id for poly in whole.polylines],
            styles=[poly.style for poly in whole.polylines],
            notes=[next((refined.notes[k] for k in r if refined.notes[k]), "") for r in spans],
        ),
        s,
        kappa,
        depths=[max(result.depths[k] for k in r) for r in spans],
        removed=[result.removed[k] for k in firsts],
        tolerance=result.tolerance[firsts],
        crosses=np.array([bool(result.crosses[list(r)].any()) for r in spans], dtype=bool),
    )
