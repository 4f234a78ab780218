"""The read step: one input (a file or stdin) into a Document, its size limited before
parsing, its format from the flag, the extension or (stdin) its first byte."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from circlesub.config import Config
from circlesub.model import Document

if TYPE_CHECKING:
    from circlesub.io.readers import Limits, ReadResult

from circlesub.jobs.job import STDIO, Job
from circlesub.jobs.outputs import output_format
from circlesub.jobs.reporter import Reporter


def preserving(job: Job, config: Config, path: str) -> bool:
    """Whether SVG input written to ``path`` keeps its document (:mod:`circlesub.io.svgdoc`)."""
    plain = not (job.comb or job.show_input) and config.path_style not in ("cubic", "arcs")
    return plain and output_format(path, job) == "svg"


def samples_curves(job: Job, path: str) -> bool:
    """Whether SVG input written to ``path`` has its curves sampled: with
    ``--flatten-curves``, and always for DXF and GeoJSON output, which have no curves to
    keep them in (read as their end points, an ellipse would be cut as one line)."""
    return job.flatten_curves or output_format(path, job) in ("dxf", "geojson")


def read(
    source: str,
    job: Job,
    config: Config,
    reporter: Reporter | None = None,
    preserve: bool = False,
    svg_reader: Callable[[str, bytes, Limits], ReadResult] | None = None,
    flatten_curves: bool | None = None,
) -> Document:
    """Read one input (a path or stdin) with the size limit applied before parsing.

    With ``preserve``, SVG is read by :func:`circlesub.io.svgdoc.read_preserving`; with
    ``svg_reader``, by ``svg_reader(name, data, limits)`` (``smooth``). SVG curves are
    sampled with ``flatten_curves`` (None: ``job.flatten_curves``).
    """
    from circlesub.io.readers import Limits, format_of, read_document
    from circlesub.io.readers.source import read_source

    limits = Limits(max_bytes=config.max_bytes, max_points=config.max_input_points)
    flatten = job.flatten_curves if flatten_curves is None else flatten_curves
    name = "<stdin>" if source == STDIO else source
    data = read_source(source, limits)
    fmt = job.input_format
    if fmt is None and source == STDIO:
        fmt = sniff(data)
    if svg_reader is not None and format_of(name, fmt) == "svg":
        result = svg_reader(name, data, limits)
    elif preserve and format_of(name, fmt) == "svg":
        from circlesub.io.svgdoc import read_preserving

        result = read_preserving(name, data, flatten_curves=flatten, limits=limits)
    else:
        result = read_document(name, data, fmt, flatten_curves=flatten, limits=limits)
    reporter = reporter or Reporter.of(job)
    for warning in result.warnings:
        reporter.warn(warning)
    for note in result.notes:
        reporter.info(note)
    return result.document


def sniff(data: bytes) -> str:
    """Format of stdin input from its first significant byte: ``<`` SVG, ``{`` JSON."""
    head = data.lstrip(b"\xef\xbb\xbf \t\r\n")[:1]
    return {b"<": "svg", b"{": "json", b"[": "json"}.get(head, "csv")
