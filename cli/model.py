"""What the readers produce and the writers consume."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


@dataclass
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
    """

    id: str
    points: NDArray[np.float64]
    closed: bool | None = None
    normals: NDArray[np.float64] | None = None
    where: str = ""
    lines: NDArray[np.intp] | None = None
    style: dict[str, str] = field(default_factory=dict)


@dataclass
class Canvas:
    """The size attributes of an SVG input, kept verbatim on output."""

    width: str | None = None
    height: str | None = None
    view_box: str | None = None


@dataclass
class Document:
    """Everything read from one input."""

    source: str  # the path as given, or "<stdin>"
    polylines: list[Polyline]
    canvas: Canvas | None = None  # only for SVG input


@dataclass
class Refined:
    """Refined polylines of one document, end to end (the writers' input).

    Attributes
    ----------
    ids : list of str
    points : (N, d) float
    offsets : (m + 1,) int
    closed : (m,) bool
    is_input : (N,) bool
        True on points that are the input's own points.
    styles : list of dict
        Per polyline, as :attr:`Polyline.style`.
    canvas : Canvas or None
    notes : list of str
        Per polyline, an optional comment for the SVG (e.g. the depth reached).
    """

    ids: list[str]
    points: NDArray[np.float64]
    offsets: NDArray[np.intp]
    closed: NDArray[np.bool_]
    is_input: NDArray[np.bool_]
    styles: list[dict[str, str]]
    canvas: Canvas | None = None
    notes: list[str] = field(default_factory=list)
