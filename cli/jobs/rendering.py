"""Refine's write step: a refined document as SVG, CSV or JSON (or a figure), its
curvature table, and its ``--verbose`` lines."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from circlesub.config import Config
from circlesub.errors import ConfigError
from circlesub.model import Document, Refined

if TYPE_CHECKING:
    from circlesub.io.atomic import Pieces
    from circlesub.io.units import Page

from circlesub.jobs.job import Job, Result
from circlesub.jobs.reporter import Reporter


def render_output(
    document: Document, result: Result, fmt: str, job: Job, config: Config
) -> str | bytes | Pieces:
    """The refined document in ``fmt``; with ``--comb``/``--show-input``, a figure."""
    if job.comb or job.show_input:
        return render_figure(document, result, fmt, job, config.precision, config.path_style)
    if fmt == "dxf":
        from circlesub.io import dxf

        where = dxf.placement(document, config.units)
        tolerance = result.tolerance
        return dxf.refined_dxf(
            result.refined, where, config.precision, config.path_style, tolerance
        )
    if fmt == "geojson":
        from circlesub.io.geojson import geojson_document

        return geojson_document(document, result.refined, config.precision)
    if document.origin is not None and fmt == "svg":
        from circlesub.io import svgdoc

        units_ignored(document, config, Reporter.of(job))
        return svgdoc.write(document.origin, result.refined, config.precision)
    if fmt == "svg":
        off_page_warning(document, result.refined, config, Reporter.of(job))
    return render(
        result.refined,
        fmt,
        config.precision,
        config.path_style,
        result.tolerance,
        units=config.units,
        page=config.page,
    )


def units_ignored(document: Document, config: Config, reporter: Reporter) -> None:
    """The warning that an SVG input keeps its own size (``--units``/``--page`` given)."""
    if config.units is not None or config.page is not None:
        reporter.warn(
            f"{document.source}: SVG input keeps its own width, height and viewBox: "
            "--units and --page ignored"
        )


def off_page_warning(
    document: Document, refined: Refined, config: Config, reporter: Reporter
) -> None:
    """The warning that the drawing reaches beyond ``--page`` (it is not moved)."""
    from circlesub.io.units import off_page

    xy = np.asarray(refined.points, dtype=np.float64)[:, :2]
    xy = xy[np.isfinite(xy).all(axis=1)]
    if config.page is None or not xy.shape[0]:
        return
    low = np.array([xy[:, 0].min(), xy[:, 1].min()])
    high = np.array([xy[:, 0].max(), xy[:, 1].max()])
    if off_page(config.page, config.units, low, high):
        reporter.warn(
            f"{document.source}: the drawing reaches beyond the page ({config.page.name}); "
            "it is drawn at its own coordinates, neither moved nor scaled"
        )


def render(
    refined: Refined,
    fmt: str,
    precision: int,
    path_style: str = "polyline",
    tolerance: np.ndarray | None = None,
    *,
    units: str | None = None,
    page: Page | None = None,
) -> bytes | Pieces:
    """The refined polylines in ``fmt``: SVG in pieces (its path data never copied again);
    ``units``/``page``: the SVG's real size (:mod:`circlesub.io.units`)."""
    from circlesub.io import writers
    from circlesub.io.atomic import Pieces

    if fmt == "csv":
        return writers.points_csv(refined, precision)
    if fmt == "json":
        return writers.points_json(refined, precision)
    return Pieces(
        writers.svg_document_pieces(
            refined, precision, path_style=path_style, tolerance=tolerance, units=units, page=page
        )
    )


def render_figure(
    document: Document,
    result: Result,
    fmt: str,
    job: Job,
    precision: int,
    path_style: str = "polyline",
) -> bytes:
    """The SVG of :func:`render` with the comb and/or the input polygon (``--comb``)."""
    from circlesub import figures

    if fmt != "svg":
        raise ConfigError(f"--comb and --show-input draw SVG, not {fmt}", "--format")
    refined = result.refined
    return figures.refine_figure(
        refined,
        result.kappa,
        precision,
        path_style=path_style,
        tolerance=result.tolerance,
        control=figures.control_polygons(document, refined.closed) if job.show_input else None,
        comb_scale=job.comb_scale,
        comb_side=job.comb_side,
        draw_comb=job.comb,
    )


def render_curvature(result: Result, precision: int, document: Document | None = None) -> Pieces:
    """The curvature CSV, checked now and formatted chunk by chunk as it is written."""
    from circlesub.io import writers
    from circlesub.io.atomic import Pieces

    refined, s, kappa = result.refined, result.s, result.kappa
    if document is not None and document.origin is not None:  # in document coordinates
        from circlesub.io import svgdoc

        refined, s, kappa = svgdoc.in_document(document.origin, refined)
    return Pieces(writers.curvature_csv_chunks(refined, s, kappa, precision))


def report(document: Document, result: Result, reporter: Reporter) -> None:
    """The ``--verbose`` lines of one document, and what ``--report`` says of it."""
    if not reporter.verbose and reporter.records is None:
        return
    n_in = sum(len(p.points) for p in document.polylines)
    moved = result.moved
    measured = moved[np.isfinite(moved)] if moved is not None else np.zeros(0)
    reporter.record(
        document.source,
        polylines=len(document.polylines),
        points_in=n_in,
        points_out=len(result.refined.points),
        deviation=float(measured.max()) if measured.size else None,
    )
    if not reporter.verbose:
        return
    reporter.info(
        f"{document.source}: {len(document.polylines)} polylines, "
        f"{n_in:,} points in, {len(result.refined.points):,} out"
    )
    for poly, cut, note in zip(
        document.polylines, result.removed, result.refined.notes, strict=True
    ):
        if cut is not None:
            reporter.info(
                f"polyline {poly.id!r}: simplify removed {cut:,} of {len(poly.points):,} points"
            )
        if note:
            reporter.info(f"polyline {poly.id!r}: {note.removeprefix('circlesub: ')}")
