"""CSV input: a header row, then one point per row.

Columns (names are case-insensitive, spaces around cells are ignored):

- ``x``, ``y`` (required) and ``z`` (optional: then every point is 3D);
- ``polyline`` (optional): an id; consecutive rows with the same id form one polyline.
  A later run of an id already seen is a separate polyline named ``id#2``, ``id#3``, ...
  Without the column the file is one polyline, ``polyline-1``;
- ``nx``, ``ny`` (optional, both or neither): a given normal per point;
- ``index`` (optional, ignored): the point number that circlesub's own CSV output
  carries, so that an output reads back as an input.

Blank lines and lines starting with ``#`` are ignored anywhere, also before the header.
A UTF-8 BOM and CRLF line ends are accepted. Cells may be quoted the CSV way (``"a,b"``),
but one row is one line. ``closed`` is left to ``closed: auto`` (None).

Speed: the structure (line ends, comments, cell counts) is found on the raw bytes with
numpy, then each numeric column is converted in one ``np.array(cells, dtype=float)``; a
cell is looked at alone only to report an error (1M rows of ``x,y``: about 0.4 s).
Files containing ``"`` take the :mod:`csv` module's path, several times slower (it
builds a list per row).
"""

from __future__ import annotations

import csv
import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from circlesub.errors import DataError
from circlesub.model import Polyline
from circlesub.readers.base import IdAllocator, Limits, ReadResult, finish, utf8_text

COLUMNS = ("polyline", "x", "y", "z", "nx", "ny")
#: Accepted and not read: the point number of circlesub's own CSV output.
IGNORED = ("index",)
_BOM = b"\xef\xbb\xbf"
_NL, _CR, _COMMA, _HASH = 10, 13, 44, 35


@dataclass
class _Table:
    """The cells of a CSV file, by column, with the line of each row."""

    names: list[str]  # the checked column names
    header_line: int
    lines: NDArray[np.intp]  # (n,) the line of each data row
    columns: list[list[str]]  # a list of n cells per header column
    spaced: bool  # cells may have spaces around them


def read_csv(source: str, data: bytes, *, limits: Limits) -> ReadResult:
    """Read CSV ``data`` (see the module docstring); errors name ``source:LINE``.

    Parameters
    ----------
    source : str
        The path as given, or ``"<stdin>"``.
    data : bytes
    limits : Limits

    Returns
    -------
    ReadResult
    """
    text = utf8_text(source, data)  # refuses bytes that are not UTF-8
    buf = data[len(_BOM) :] if data.startswith(_BOM) else data
    table = _split_quoted(source, text) if b'"' in buf else _split_plain(source, buf)
    names, lines, columns = table.names, table.lines, table.columns
    if not len(lines):
        raise DataError("no points after the header", f"{source}:{table.header_line}")
    limits.check_points(len(lines), source)

    def column(name: str) -> NDArray[np.float64]:
        return _floats(source, name, columns[names.index(name)], lines)

    dims = ("x", "y", "z") if "z" in names else ("x", "y")
    points = np.column_stack([column(n) for n in dims])
    normals = np.column_stack([column("nx"), column("ny")]) if "nx" in names else None

    if "polyline" in names:
        ids = columns[names.index("polyline")]
        if table.spaced:
            ids = [s.strip() for s in ids]
        if "" in ids:
            raise DataError("polyline id is empty", f"{source}:{lines[ids.index('')]}")
        keys = np.array(ids, dtype=object)
        # A run starts where the id differs from the row before.
        cuts = np.flatnonzero(keys[1:] != keys[:-1]) + 1
    else:
        ids = None
        cuts = np.empty(0, dtype=np.intp)
    bounds = np.concatenate(([0], cuts, [len(lines)])).tolist()

    alloc = IdAllocator()
    polylines = []
    for k, (s, e) in enumerate(itertools.pairwise(bounds), start=1):
        polylines.append(
            Polyline(
                id=alloc.take(ids[s] if ids else None, k),
                points=points[s:e],
                closed=None,
                normals=None if normals is None else normals[s:e],
                where=f"{source}:{lines[s]}",
                lines=lines[s:e],
            )
        )
    return ReadResult(finish(source, polylines, limits, empty="no points"))


def _split_plain(source: str, buf: bytes) -> _Table:
    """The table of ``buf`` (no quotes in it), its structure found with numpy."""
    b = np.frombuffer(buf, dtype=np.uint8)
    starts = np.concatenate(([0], np.flatnonzero(b == _NL) + 1))
    if starts[-1] == len(b):  # nothing after the last "\n"
        starts = starts[:-1]
    if not len(starts):
        raise DataError("empty file (no header row such as x,y)", f"{source}:1")
    nexts = np.append(starts[1:], len(b))  # line i is buf[starts[i]:nexts[i]], "\n" included

    # Only a line whose first byte is blank or "#" can be blank or a comment: look at
    # those one by one (few, in a usual file).
    first = b[starts]
    maybe = (first == 32) | (first == 9) | (first == _CR) | (first == _NL) | (first == _HASH)
    kept = np.ones(len(starts), dtype=bool)
    for i in np.flatnonzero(maybe).tolist():
        text = buf[starts[i] : nexts[i]].strip(b" \t\r\n")
        kept[i] = bool(text) and not text.startswith(b"#")
    kept_idx = np.flatnonzero(kept)
    if not len(kept_idx):
        raise DataError("empty file (no header row such as x,y)", f"{source}:1")

    h = int(kept_idx[0])
    header = buf[starts[h] : nexts[h]].decode("utf-8").rstrip("\r\n").split(",")
    names = _columns(source, h + 1, header)
    rows = kept_idx[1:]
    lines = rows + 1
    if not len(rows):
        return _Table(names, h + 1, lines, [], spaced=False)

    # Cells per row: the commas of each line (from where each line starts among the
    # comma positions), plus one.
    before = np.searchsorted(np.flatnonzero(b == _COMMA), np.append(starts, len(b)))
    cells = np.diff(before)[rows] + 1
    wrong = np.flatnonzero(cells != len(header))
    if len(wrong):
        i = int(wrong[0])
        raise DataError(_ragged(int(cells[i]), len(header)), f"{source}:{lines[i]}")

    # The data lines as one text, line ends turned into commas, split once.
    if rows[-1] - rows[0] + 1 == len(rows):  # contiguous (the usual case): one slice
        body = buf[starts[rows[0]] : nexts[rows[-1]]]
    else:
        keep = np.zeros(len(starts), dtype=bool)
        keep[rows] = True
        body = b[np.repeat(keep, nexts - starts)].tobytes()
    if b"\r" in body:
        body = body.replace(b"\r\n", b"\n")
    body = body.removesuffix(b"\n").removesuffix(b"\r")
    flat = body.replace(b"\n", b",").decode("utf-8").split(",")
    ncols = len(header)
    spaced = b" " in body or b"\t" in body
    return _Table(names, h + 1, lines, [flat[c::ncols] for c in range(ncols)], spaced)


def _split_quoted(source: str, text: str) -> _Table:
    """As :func:`_split_plain`, through :mod:`csv` (quoted cells)."""
    kept = []  # (line number, text) of the lines that are not blank or comments
    for n, line in enumerate(text.split("\n"), start=1):
        stripped = line.strip(" \t\r")
        if stripped and not stripped.startswith("#"):
            kept.append((n, line.rstrip("\r")))
    if not kept:
        raise DataError("empty file (no header row such as x,y)", f"{source}:1")
    try:
        rows = list(csv.reader([line for _, line in kept], strict=True))
    except csv.Error:
        rows = []
    if len(rows) != len(kept):  # bad quoting, or a quoted cell running on: find where
        for n, line in kept:
            try:
                next(csv.reader([line], strict=True))
            except csv.Error as e:
                raise DataError(f"bad CSV quoting ({e})", f"{source}:{n}") from None
        raise DataError("bad CSV quoting", f"{source}:{kept[0][0]}")  # not expected
    header, header_line = rows[0], kept[0][0]
    names = _columns(source, header_line, header)
    rows = rows[1:]
    numbers = np.array([n for n, _ in kept[1:]], dtype=np.intp)
    sizes = np.fromiter(map(len, rows), dtype=np.intp, count=len(rows))
    wrong = np.flatnonzero(sizes != len(header))
    if len(wrong):
        i = int(wrong[0])
        raise DataError(_ragged(int(sizes[i]), len(header)), f"{source}:{numbers[i]}")
    columns = [list(c) for c in zip(*rows, strict=True)] if rows else []
    return _Table(names, header_line, numbers, columns, spaced=True)


def _ragged(cells: int, expected: int) -> str:
    return f"{cells} {'cell' if cells == 1 else 'cells'}, but the header has {expected} columns"


def _columns(source: str, line: int, header: list[str]) -> list[str]:
    """Normalised column names; refuses unknown, repeated and missing columns."""
    where = f"{source}:{line}"
    names = [h.strip().lower() for h in header]
    valid = ", ".join(COLUMNS)
    for name in names:
        if name not in COLUMNS and name not in IGNORED:
            hint = " (columns are separated by commas)" if ";" in name or "\t" in name else ""
            raise DataError(f"unknown column {name!r} (valid: {valid}){hint}", where)
    for name in names:
        if names.count(name) > 1:
            raise DataError(f"column {name} given twice", where)
    for name in ("x", "y"):
        if name not in names:
            raise DataError(f"missing column {name} (header: {', '.join(names)})", where)
    for have, need in (("nx", "ny"), ("ny", "nx")):
        if have in names and need not in names:
            raise DataError(f"column {have} without {need} (give both normals or neither)", where)
    return names


def _floats(
    source: str, name: str, cells: list[str], lines: NDArray[np.intp]
) -> NDArray[np.float64]:
    """One column converted in bulk; on failure the first bad cell is found and named."""
    try:
        values = np.array(cells, dtype=np.float64)
    except ValueError:
        for i, cell in enumerate(cells):
            try:
                float(cell)
            except ValueError:
                text = cell.strip()
                what = f"{name} is empty" if not text else f"{name} is not a number: {text[:40]!r}"
                raise DataError(what, f"{source}:{lines[i]}") from None
        raise  # np.array refused what float() accepts: not expected
    bad = np.flatnonzero(~np.isfinite(values))
    if len(bad):
        raise DataError(f"{name} is not a finite number", f"{source}:{lines[bad[0]]}")
    return values
