"""Readers: bytes of one input -> :class:`circlesub.model.Document` (and warnings).

The format comes from ``fmt`` when given (``csv``, ``svg``, ``json``), else from the
extension of ``source`` (``.csv``, ``.svg``, ``.json``, ``.geojson``; ``.json`` and
``.geojson`` both go to the JSON reader, which tells circlesub's own layout from GeoJSON by
the content). Every reader:

- refuses input over ``Limits.max_bytes`` and documents over ``Limits.max_points``;
- returns float64 points of shape (n, 2) or (n, 3), all finite, as given (consecutive
  duplicates and a closing repeat are left to the core's gate); 2D and 3D are not mixed;
- gives every polyline a unique id (see :mod:`circlesub.io.readers.base`) and a ``where``;
- raises :class:`circlesub.errors.DataError` with a one-line message naming the file and place.

Format details: :mod:`~circlesub.io.readers.csv_reader`,
:mod:`~circlesub.io.readers.svg_reader` (with :mod:`~circlesub.io.readers.svg_path` and
:mod:`~circlesub.io.readers.svg_transform`), :mod:`~circlesub.io.readers.json_reader`
(with :mod:`~circlesub.io.readers.geojson_reader`).
"""

from __future__ import annotations

import os

from circlesub.errors import DataError, shown
from circlesub.io.readers.base import Limits, ReadResult

__all__ = ["EXTENSIONS", "FORMATS", "Limits", "ReadResult", "format_of", "read_document"]

FORMATS = ("csv", "svg", "json")
EXTENSIONS = {".csv": "csv", ".svg": "svg", ".json": "json", ".geojson": "json"}


def format_of(source: str, fmt: str | None) -> str:
    """The input format: ``fmt`` if given, else from the extension of ``source``.

    Raises
    ------
    DataError
        For an unknown ``fmt`` or extension, naming ``source`` and the valid formats.
    """
    if fmt is not None:
        name = fmt.strip().lower()
        if name not in FORMATS:
            raise DataError(f"unknown format {fmt!r} (valid: {', '.join(FORMATS)})", source)
        return name
    ext = os.path.splitext(source)[1].lower()
    if ext in EXTENSIONS:
        return EXTENSIONS[ext]
    what = f"extension {ext!r}" if ext else "no extension"
    raise DataError(
        f"cannot tell the input format ({what}); use a file ending in "
        f"{', '.join(EXTENSIONS)} or give the format ({', '.join(FORMATS)})",
        source,
    )


def read_document(
    source: str,
    data: bytes,
    fmt: str | None,
    *,
    flatten_curves: bool = False,
    limits: Limits,
) -> ReadResult:
    """Read one input.

    Parameters
    ----------
    source : str
        The path as given, or ``"<stdin>"``; used in messages and ``Document.source``.
    data : bytes
        The whole input.
    fmt : {"csv", "svg", "json"} or None
        The format; None: from the extension of ``source``.
    flatten_curves : bool
        SVG only: sample curve segments into several points instead of keeping their
        end points (see :mod:`circlesub.io.readers.svg_path`).
    limits : Limits

    Returns
    -------
    ReadResult
        The document and warning lines for stderr.

    Raises
    ------
    DataError
        Unknown format, input over a limit, or bad data.
    """
    source = shown(source)  # a newline in a file name must not forge a message line
    name = format_of(source, fmt)
    limits.check_bytes(len(data), source)
    # Each reader is imported when its format is read (start-up: XML and shapely are
    # not loaded for a CSV job).
    try:
        if name == "csv":
            from circlesub.io.readers.csv_reader import read_csv

            result = read_csv(source, data, limits=limits)
        elif name == "svg":
            from circlesub.io.readers.svg_reader import read_svg

            result = read_svg(source, data, flatten_curves=flatten_curves, limits=limits)
        else:
            from circlesub.io.readers.json_reader import read_json

            result = read_json(source, data, limits=limits)
    except MemoryError:  # the cause is this input, not the refinement
        raise DataError(
            f"not enough memory to read this {name.upper()} input of {len(data):,} bytes "
            f"(lower limits.max_bytes or limits.max_points to refuse such inputs early)",
            source,
        ) from None
    result.warnings = [shown(w) for w in result.warnings]
    return result
