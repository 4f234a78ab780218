"""What the readers produce and the writers consume."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from circlesub.schemes import Batch


@dataclass(eq=False)
class Polyline:
    """One polyline as read from a file.

    Attributes
    ----------
    id : str
        The element id (SVG), the ``polyline`` column (CSV), ``id`` (JSON), or a
        generated ``polyline-<k>`` (1-based) where the input has none.
    points : (n, d) float
    closed : bool or None
        True/False where the format says so (SVG polygon/rect/Z, GeoJSON rings, JSON
        ``closed``); None where it does not (then ``closed: auto`` closes it when
        its last point repeats its first).
    normals : (n, 2) float or None
        Given normals (CSV ``nx,ny``, JSON ``normals``).
    where : str
        Where it starts, for messages: ``file.csv:12``, ``file.svg: path#a``,
        ``file.json: polylines[3]``.
    lines : (n,) int or None
        Source line of each point, where the format has lines (CSV).
    style : dict of str to str
        SVG presentation attributes to carry over (stroke, stroke-width, fill, ...).
    group : str or None
        The group it belongs to, as given (a DXF output's layer): the nearest enclosing
        SVG ``<g>`` with an ``inkscape:label`` or ``id``, the GeoJSON feature's id, the
        CSV ``polyline`` value or the JSON ``id`` before any ``#2``; None where there is
        none.
    """

    id: str
    points: NDArray[np.float64]
    closed: bool | None = None
    normals: NDArray[np.float64] | None = None
    where: str = ""
    lines: NDArray[np.intp] | None = None
    style: dict[str, str] = field(default_factory=dict)
    group: str | None = None


@dataclass
class Canvas:
    """The size attributes of an SVG input, kept verbatim on output."""

    width: str | None = None
    height: str | None = None
    view_box: str | None = None


@dataclass(eq=False)
class Document:
    """Everything read from one input."""

    source: str  # the path as given, or "<stdin>"
    polylines: list[Polyline]
    canvas: Canvas | None = None  # only for SVG input
    origin: object | None = None  # SVG kept as it is: circlesub.io.svgdoc.SvgSource
    features: object | None = None  # GeoJSON input's features: circlesub.io.geojson.Feature


@dataclass(frozen=True, eq=False)
class Refined:
    """Refined polylines of one document, end to end (the writers' input).

    Attributes
    ----------
    batch : Batch
        The refined polylines (points, offsets, closed), as the core made them.
    is_input : (N,) bool
        True on points that are the input's own points.
    ids : list of str
    styles : list of dict
        Per polyline, as :attr:`Polyline.style`.
    canvas : Canvas or None
    notes : list of str
        Per polyline, a comment for the SVG (e.g. the depth reached), or "".
    """

    batch: Batch
    is_input: NDArray[np.bool_]
    ids: list[str]
    styles: list[dict[str, str]]
    canvas: Canvas | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def points(self) -> NDArray[np.float64]:
        return self.batch.points

    @property
    def offsets(self) -> NDArray[np.intp]:
        return self.batch.offsets

    @property
    def closed(self) -> NDArray[np.bool_]:
        return self.batch.closed
