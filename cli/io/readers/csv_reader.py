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

Numbers are ASCII digits as ``float()`` spells them (no ``1_000``, no full-width or
Arabic-Indic digits, which ``float()`` would also take).

Speed and memory: the structure (line ends, comments, cell counts) is found on the raw
bytes with numpy, and the point limit is checked as soon as the rows are counted. Then
every numeric column is parsed in one C pass over the bytes (the id column cut out with
a byte mask): no Python object per number; ``make bench`` measures it. A file whose
cells are not all plain finite numbers takes the checking path (a ``str`` per cell, each
column converted in one ``np.array(cells, dtype=float)``; a cell is looked at alone only
to report an error), which gives the same result or the same message. Data rows
containing ``"`` take the :mod:`csv` module's path, several times slower (it builds a
list per row); a quoted header alone does not.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from circlesub.errors import DataError, quoted
from circlesub.io.readers.base import IdAllocator, Limits, ReadResult, finish, utf8_text
from circlesub.model import Polyline

COLUMNS = ("polyline", "x", "y", "z", "nx", "ny")
#: Accepted and not read: the point number of circlesub's own CSV output.
IGNORED = ("index",)
_BOM = b"\xef\xbb\xbf"
_NL, _CR, _COMMA, _HASH = 10, 13, 44, 35


@dataclass(eq=False)
class _Table:
    """The cells of a CSV file, by column, with the line of each row."""

    names: list[str]  # the checked column names
    header_line: int
    lines: NDArray[np.intp]  # (n,) the line of each data row
    columns: list[list[str]]  # a list of n cells per header column (empty: see values)
    spaced: bool  # cells may have spaces around them
    values: dict[str, NDArray[np.float64]] | None = None  # numeric columns, read in bulk
    ids: list[str] | _PackedIds | None = None  # the polyline column, with values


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
    if not data.isascii():
        utf8_text(source, data)  # refuses bytes that are not UTF-8
    buf = data[len(_BOM) :] if data.startswith(_BOM) else data
    table = _split_plain(source, buf, limits)
    if table is None:  # quotes in the data rows: the csv module's path
        table = _split_quoted(source, utf8_text(source, data))
    names, lines, columns = table.names, table.lines, table.columns
    if not len(lines):
        raise DataError("no points after the header", f"{source}:{table.header_line}")
    limits.check_points(len(lines), source)

    def column(name: str) -> NDArray[np.float64]:
        if table.values is not None:
            return table.values[name]
        return _floats(source, name, columns[names.index(name)], lines)

    dims = ("x", "y", "z") if "z" in names else ("x", "y")
    points = np.column_stack([column(n) for n in dims])
    normals = np.column_stack([column("nx"), column("ny")]) if "nx" in names else None

    ids: Any
    if isinstance(table.ids, _PackedIds):  # runs already found on the bytes
        ids, cuts = table.ids, table.ids.cuts
    elif "polyline" in names:
        ids = table.ids if table.ids is not None else columns[names.index("polyline")]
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
                group=(ids[s] or None) if ids else None,
            )
        )
    return ReadResult(finish(source, polylines, limits, empty="no points"))


def _split_plain(source: str, buf: bytes, limits: Limits) -> _Table | None:
    """The table of ``buf``, its structure found with numpy; None when the data rows hold
    quotes (then :func:`_split_quoted` reads it). The point limit is checked as soon as
    the rows are counted, before any cell is converted."""
    b = np.frombuffer(buf, dtype=np.uint8)
    starts = np.concatenate(([0], np.flatnonzero(b == _NL) + 1))
    if starts[-1] == len(b):  # nothing after the last "\n"
        starts = starts[:-1]
    if not len(starts):
        raise DataError("empty file (no header row such as x,y)", f"{source}:1")
    nexts = np.append(starts[1:], len(b))  # line i is buf[starts[i]:nexts[i]], "\n" included
    kept_idx = np.flatnonzero(_content_lines(buf, b, starts, nexts))
    if not len(kept_idx):
        raise DataError("empty file (no header row such as x,y)", f"{source}:1")

    h = int(kept_idx[0])
    header_text = buf[starts[h] : nexts[h]].decode("utf-8").rstrip("\r\n")
    if '"' in header_text:
        import csv

        try:
            header = next(csv.reader([header_text], strict=True))
        except csv.Error:
            return None  # the csv module's path says where the quoting goes wrong
    else:
        header = header_text.split(",")
    names = _columns(source, h + 1, header)
    rows = kept_idx[1:]
    lines = rows + 1
    if not len(rows):
        return _Table(names, h + 1, lines, [], spaced=False)
    limits.check_points(len(rows), source)  # before the cells become numbers
    if b'"' in buf[starts[rows[0]] :]:
        return None

    # Cells per row: the commas of each data row (where it starts and ends among the
    # comma positions), plus one.
    commas = np.flatnonzero(b == _COMMA)
    first_comma = np.searchsorted(commas, starts[rows])
    cells = np.searchsorted(commas, nexts[rows]) - first_comma + 1
    wrong = np.flatnonzero(cells != len(header))
    if len(wrong):
        i = int(wrong[0])
        raise DataError(_ragged(int(cells[i]), len(header)), f"{source}:{lines[i]}")
    del cells, wrong

    fast = _bulk(b, starts, nexts, rows, commas, first_comma, names)
    if fast is not None:
        values, ids, spaced = fast
        return _Table(names, h + 1, lines, [], spaced, values=values, ids=ids)

    # The data lines as one text, line ends turned into commas, split once.
    body = _body(buf, b, starts, nexts, rows)
    flat = body.replace(b"\n", b",").decode("utf-8").split(",")
    ncols = len(header)
    spaced = b" " in body or b"\t" in body
    return _Table(names, h + 1, lines, [flat[c::ncols] for c in range(ncols)], spaced)


def _content_lines(
    buf: bytes, b: NDArray[np.uint8], starts: NDArray[np.intp], nexts: NDArray[np.intp]
) -> NDArray[np.bool_]:
    """Which lines are neither blank nor comments (``#`` after optional blanks)."""
    first = b[starts]
    kept = (first != _HASH) & (first != _NL)
    # Lines starting with a blank: step over leading blanks for all of them at once.
    idx = np.flatnonzero((first == 32) | (first == 9) | (first == _CR))
    pos = starts[idx] + 1
    while len(idx) > 64:
        c = b[np.minimum(pos, len(b) - 1)]
        c[pos >= len(b)] = _NL  # the last line ended without "\n"
        blank = (c == 32) | (c == 9) | (c == _CR)
        done = ~blank
        kept[idx[done]] = (c[done] != _NL) & (c[done] != _HASH)
        idx, pos = idx[blank], pos[blank] + 1
    for i in idx.tolist():  # the few left: one at a time
        text = buf[starts[i] : nexts[i]].strip(b" \t\r\n")
        kept[i] = bool(text) and not text.startswith(b"#")
    return kept


def _body(
    buf: bytes,
    b: NDArray[np.uint8],
    starts: NDArray[np.intp],
    nexts: NDArray[np.intp],
    rows: NDArray[np.intp],
) -> bytes:
    """The data rows as one text, ``\n`` line ends (the last one dropped)."""
    if rows[-1] - rows[0] + 1 == len(rows):  # contiguous (the usual case): one slice
        body = buf[starts[rows[0]] : nexts[rows[-1]]]
    else:
        body = b[_row_bytes(starts, nexts, rows, len(b))].tobytes()
    if b"\r" in body:
        body = body.replace(b"\r\n", b"\n")
    return body.removesuffix(b"\n").removesuffix(b"\r")


def _row_bytes(
    starts: NDArray[np.intp], nexts: NDArray[np.intp], rows: NDArray[np.intp], size: int
) -> NDArray[np.bool_]:
    """A mask over the bytes: True on the lines ``rows``."""
    keep = np.zeros(len(starts), dtype=bool)
    keep[rows] = True
    return np.repeat(keep, nexts - starts)[:size]


_CHUNK = 1 << 16  # id bytes compared at once


class _PackedIds:
    """The id of every row, kept as one byte string (no ``str`` per row).

    ``cuts``: the rows where the id differs from the row before (a polyline starts);
    ``ids[r]`` decodes the id of row ``r``.
    """

    def __init__(self, data: bytes, starts: NDArray[np.intp], sizes: NDArray[np.intp]):
        self.data, self.starts, self.sizes = data, starts, sizes
        self.cuts = self._cuts()

    @classmethod
    def of(cls, data: bytes, spans: NDArray[np.intp], *, comma_first: bool) -> _PackedIds | None:
        """From the concatenated ``id,`` (or ``,id``) cells of ``spans`` bytes each;
        None when an id is empty (the checking path reports it)."""
        sizes = spans - 1
        if not len(sizes) or (sizes <= 0).any():
            return None
        starts = np.concatenate(([0], np.cumsum(spans)[:-1])) + (1 if comma_first else 0)
        return cls(data, starts, sizes)

    def _cuts(self) -> NDArray[np.intp]:
        sizes, starts = self.sizes, self.starts
        differ = sizes[1:] != sizes[:-1]
        same = np.flatnonzero(~differ) + 1  # rows as long as the row before: compare bytes
        if not len(same):
            return np.flatnonzero(differ) + 1
        b = np.frombuffer(self.data, dtype=np.uint8)
        # In pieces of about _CHUNK bytes, so that the byte indexes stay small.
        ends = np.cumsum(sizes[same])
        pieces = np.searchsorted(ends, np.arange(_CHUNK, int(ends[-1]) + _CHUNK, _CHUNK))
        lo = 0
        for hi in np.unique(np.append(pieces, len(same))).tolist():
            rows = same[lo:hi]
            if len(rows):
                n = sizes[rows]
                offsets = np.cumsum(n) - n
                inner = np.arange(int(n.sum())) - np.repeat(offsets, n)
                at = np.repeat(starts[rows], n) + inner
                step = np.repeat(starts[rows] - starts[rows - 1], n)
                differ[rows - 1] = np.logical_or.reduceat(b[at] != b[at - step], offsets)
            lo = hi
        return np.flatnonzero(differ) + 1

    def __len__(self) -> int:
        return len(self.sizes)

    def __getitem__(self, row: int) -> str:
        start = int(self.starts[row])
        return self.data[start : start + int(self.sizes[row])].decode("utf-8")


# What a bulk-read numeric cell may hold; anything else takes the checking path.
_NUMERIC_BYTES = b"0123456789.eE+-, \t\n"
_LINE_ENDS_TO_COMMAS = bytes.maketrans(b"\n", b",")


def _blank_cell(tight: bytes) -> bool:
    """Whether a cell is empty (fromstring would read it as -1); ``tight``: the data rows
    without blanks, line ends made commas."""
    return not tight or tight.startswith(b",") or tight.endswith(b",") or b",," in tight


def _bulk(
    b: NDArray[np.uint8],
    starts: NDArray[np.intp],
    nexts: NDArray[np.intp],
    rows: NDArray[np.intp],
    commas: NDArray[np.intp],
    first_comma: NDArray[np.intp],
    names: list[str],
) -> tuple[dict[str, NDArray[np.float64]], list[str] | None, bool] | None:
    """Every numeric column parsed in one C pass (and the ids split once), or None when
    a cell is not a plain finite number (the checking path then says which).

    The id column's bytes (with one comma) are cut out with a byte mask, so the rest is
    numbers and commas only, parsed by :func:`numpy.fromstring`; no Python object is
    made per number (1 to 2 M points/s, under 100 bytes per point).
    """
    ncols = len(names)
    size = len(b)
    contiguous = rows[-1] - rows[0] + 1 == len(rows)
    data = (
        None if contiguous and "polyline" not in names else _row_bytes(starts, nexts, rows, size)
    )
    ids = None
    spaced = False
    if "polyline" in names:
        c = names.index("polyline")
        if c == 0:
            lo, hi = starts[rows], commas[first_comma] + 1  # "id," of each row
        elif c < ncols - 1:
            lo, hi = commas[first_comma + c - 1] + 1, commas[first_comma + c] + 1
        else:  # the last column: ",id" up to the "\n"
            if _CR in b:  # where "\r" ends an id is the checking path's to say
                return None
            line_ends = nexts[rows]
            lo = commas[first_comma + c - 1]
            hi = line_ends - (b[line_ends - 1] == _NL)
            del line_ends
        edges = np.zeros(size + 1, dtype=np.int8)
        edges[lo] = 1
        edges[hi] -= 1
        spans = hi - lo
        del lo, hi
        in_id = np.cumsum(edges, dtype=np.int8, out=edges)[:-1].view(bool)
        id_bytes = b[in_id].tobytes()
        assert data is not None
        data[in_id] = False
        del edges, in_id  # freed before the ids are compared (issue 15: 200 B/point)
        spaced = b" " in id_bytes or b"\t" in id_bytes
        if spaced:  # stripped as str, as the checking path does
            ids = id_bytes.decode("utf-8").split(",")
            ids = ids[:-1] if c < ncols - 1 else ids[1:]
        else:
            ids = _PackedIds.of(id_bytes, spans, comma_first=c == ncols - 1)
            if ids is None:
                return None
        del spans
        names = [n for n in names if n != "polyline"]
    # Contiguous rows without ids: a slice, else the masked bytes. From here on bytes
    # methods, one C pass each (numpy's masks took a pass and a byte per byte each).
    if data is None:
        text = b[starts[rows[0]] : nexts[rows[-1]]].tobytes()
    else:
        text = b[data].tobytes()
        del data
    if b"\r" in text:
        text = text.replace(b"\r\n", b"\n")
    text = text.removesuffix(b"\n").removesuffix(b"\r")  # as the checking path drops them
    spaced = spaced or b" " in text or b"\t" in text  # as the checking path decides
    if spaced and isinstance(ids, _PackedIds):
        return None
    if text.translate(None, _NUMERIC_BYTES):  # a byte that no plain number holds
        return None
    text = text.translate(_LINE_ENDS_TO_COMMAS)
    if _blank_cell(text.translate(None, b" \t") if spaced else text):
        return None
    try:
        values = np.fromstring(text, dtype=np.float64, sep=",")
    except ValueError:  # a cell that is no number ("1.2.3", "1e")
        return None
    del text
    if values.size != len(rows) * len(names) or not np.isfinite(values).all():
        return None
    table = values.reshape(len(rows), len(names))
    return {n: table[:, k] for k, n in enumerate(names)}, ids, spaced


def _split_quoted(source: str, text: str) -> _Table:
    """As :func:`_split_plain`, through :mod:`csv` (quoted cells)."""
    import csv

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
            raise DataError(f"unknown column {quoted(name)} (valid: {valid}){hint}", where)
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
    joined = "".join(cells)
    if not joined.isascii() or "_" in joined:  # float() takes 1_000, ١٢ and full-width 12
        for i, cell in enumerate(cells):
            if not cell.isascii() or "_" in cell:
                raise DataError(
                    f"{name} is not a number: {quoted(cell.strip(), 40)} (ASCII digits only, "
                    "no _ separators)",
                    f"{source}:{lines[i]}",
                )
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
