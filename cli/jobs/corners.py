"""``--corner-angle``: each document's polylines cut at their corners before the core,
and the refined pieces joined again after it (:mod:`circlesub.schemes.corners`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from circlesub.io.readers.svg_transform import apply
from circlesub.io.svgdoc import SvgSource
from circlesub.jobs.job import Result
from circlesub.model import Document, Polyline
from circlesub.schemes import (
    Batch,
    Join,
    arc_length_and_curvature,
    join_pieces,
    numerics,
    split_at_corners,
)


def split(
    document: Document, closed: list[bool], degrees: float, drawn: bool = False
) -> tuple[Document, list[bool], list[Join]]:
    """The document with every polyline cut at its corners, and how to join it again;
    ``drawn`` (an SVG drawing): at the ends of its long straight edges too, and a piece
    that is one edge is joined again as that edge, its two ends (the refined points
    between them would be more points on the same line)."""
    out: list[Polyline] = []
    piece_closed: list[bool] = []
    joins: list[Join] = []
    sizes = page_sizes(document) if drawn else [None] * len(document.polylines)
    for poly, c, size in zip(document.polylines, closed, sizes, strict=True):
        first = len(out)
        cut = split_at_corners(poly.points, c, degrees, size)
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
        lines = tuple(len(rows) == 2 for rows in cut) if drawn else ()
        joins.append(Join(first, len(out), c, True, lines))
    return replace(document, polylines=out), piece_closed, joins


def page_sizes(document: Document) -> list[float | None]:
    """Per polyline of an SVG document, its page's diagonal in the polyline's own units
    (its element's transform undone): what its edges are long or tiny against. The page
    is the root ``viewBox``, else the drawing's bounding box."""
    scales = [1.0] * len(document.polylines)  # read with transforms applied
    ctms = None
    origin = document.origin
    if isinstance(origin, SvgSource):  # points in their elements' units
        ctms = [origin.elements[run.element].ctm for run in origin.runs]
        scales = [float(np.sqrt(abs(m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]))) for m in ctms]
    page = _view_box_diagonal(document)
    if page is None:  # the drawing's box, in page units
        mapped = [p.points for p in document.polylines]
        if ctms is not None:
            mapped = [apply(m, p) for m, p in zip(ctms, mapped, strict=True)]
        drawn = [p for p in mapped if len(p) and p.ndim == 2 and np.isfinite(p).all()]
        if not drawn:
            return [None] * len(scales)
        low = np.min([p.min(axis=0) for p in drawn], axis=0)
        high = np.max([p.max(axis=0) for p in drawn], axis=0)
        page = 2 * float(numerics.norm(high / 2 - low / 2))
    return [page / scale if scale > 0 and page > 0 else None for scale in scales]


def _view_box_diagonal(document: Document) -> float | None:
    """The diagonal of an SVG document's ``viewBox``; None without a usable one."""
    box = (document.canvas.view_box or "") if document.canvas is not None else ""
    try:
        width, height = (float(v) for v in box.replace(",", " ").split()[2:4])
    except ValueError:
        return None
    size = float(np.sqrt(width * width + height * height))
    return size if np.isfinite(size) and size > 0 else None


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
