"""Bulk fixed-point number formatting, byte-identical to Python's ``f"{x:.{p}f}"``.

The writers print millions of coordinates; ``"{:.6f}".format`` in a loop manages about
3 million a second, this module several times that.  A value becomes text with
whole-array arithmetic:

1. ``y = |x| * 10**p`` in float64.  ``10**p`` is exact (``p <= 12``) and the product is
   correctly rounded, so ``y`` is within half an ulp of the exact ``E = |x| * 10**p``.
2. ``r = rint(y)`` is the correctly rounded ``round(E)`` -- the decimal Python prints --
   except where ``y`` is itself exactly a half-integer: there the exact product error
   ``E - y`` (Dekker's two-product, for just those values) says on which side ``E`` lies,
   and an exact tie goes to the even neighbour as in Python.  Below ``2**52`` there is no
   other case (see :func:`_round_scaled`), so no tolerance or guesswork is involved.
3. ``r < 2**52`` splits exactly into integer and fraction parts (``floor(r / 10**p)``),
   whose digits come four at a time from ``"0000".."9999"`` lookup tables as ``uint32``
   words.  Leading zeros of the integer part come from a table whose padding is NUL.

Values with ``y >= 2**52`` (``|x| >= 4.5e15 / 10**p``, e.g. ``|x| >= 4503.6`` at
``p = 12``) and infinities are formatted by Python itself, so the output is always
identical to Python's, with two deliberate differences: negative zero and negative values
that round to zero (``-1e-9`` at ``p = 6``) are written without the minus sign (Python's
``z`` option), and NaN is written as the empty string (an undefined curvature).

Rows of several columns (:func:`join_rows`) are laid out side by side in one matrix of
``uint32`` words per chunk of rows, every unused byte NUL, and the matrix becomes text
with one ``bytes.translate(None, b"\\0")`` -- no per-field masks or Python loops.  Hence
NUL is refused in labels and literals.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

MAX_PRECISION = 12

# Above this, digits are left to Python: y - rint(y) must be exact with ulp(y) <= 1/2.
_EXACT_LIMIT = float(2**52)

# Rows per chunk: intermediate arrays of a chunk stay in the L2 cache.
_CHUNK_ROWS = 16_384
# Fewer rows per chunk when the labels (ids) are long: bound the padded matrix.
_CHUNK_BYTES = 4 << 20


def _words(raw: bytes, nwords: int | None = None) -> NDArray[np.uint32]:
    """``raw`` left-padded with NUL to ``nwords`` (default: the fewest) native words."""
    if nwords is None:
        nwords = -(-len(raw) // 4)
    return np.frombuffer(raw.rjust(4 * nwords, b"\0"), dtype=np.uint32)


def _digit_groups(lead: bool, blank_zero: bool = False) -> NDArray[np.uint32]:
    """The 10,000 four-digit groups as words, built with whole-array stores.

    ``lead=False``: ``"0042"`` (a group inside a number).  ``lead=True``: leading zeros
    as NUL, ``"\\0\\0" + "42"`` and ``"\\0\\0\\0" + "0"``; ``blank_zero``: group 0 all NUL.
    """
    digit = np.arange(ord("0"), ord("9") + 1, dtype=np.uint8)
    grid = np.empty((10, 10, 10, 10, 4), dtype=np.uint8)  # group abcd at [a, b, c, d]
    for place in range(4):  # thousands, hundreds, tens, units
        grid[..., place] = digit.reshape((10,) + (1,) * (3 - place))
    text = grid.reshape(10_000, 4)
    if lead:
        zeros = np.logical_and.accumulate(text == ord("0"), axis=1)
        zeros[:, 3] = False  # the units digit stays
        text[zeros] = 0
    if blank_zero:
        text[0] = 0
    return text.view(np.uint32).ravel()


# Index + 10000 where the group is the leading one: "\0\0" + "42"; a leading zero group is
# all NUL in the middle of the integer part and "\0\0\0" + "0" as its last group. Built
# when first used (start-up: few numbers are left to Python, format_fixed_list).
@functools.cache
def _table_last() -> NDArray[np.uint32]:
    return np.concatenate([_digit_groups(lead=False), _digit_groups(lead=True)])


@functools.cache
def _table_mid() -> NDArray[np.uint32]:
    return np.concatenate([_digit_groups(lead=False), _digit_groups(lead=True, blank_zero=True)])


_MINUS_WORD = _words(b"-")[0]


def check_precision(precision: int) -> int:
    """Return ``precision`` if it is an int in ``0..12``, else raise.

    Raises
    ------
    ValueError
        If it is not an integer (bools are refused too) or is out of range. Callers
        pass a precision the config has validated, so this is a bug, not bad input.
    """
    if (
        isinstance(precision, bool)
        or not isinstance(precision, int | np.integer)
        or not 0 <= precision <= MAX_PRECISION
    ):
        raise ValueError(
            f"precision must be an integer from 0 to {MAX_PRECISION}, got {precision!r}"
        )
    return int(precision)


# --------------------------------------------------------------------------- numbers


def _round_scaled(
    a: NDArray[np.float64], precision: int
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Correctly rounded ``round_half_even(a * 10**precision)`` for ``a >= 0``.

    Returns
    -------
    r : (n,) float
        The rounded value (integer-valued), 0 where not ``ok``.
    ok : (n,) bool
        False where ``a * 10**p >= 2**52`` or ``a`` is not finite (left to Python).

    Notes
    -----
    Let ``E = a * b`` exactly, ``b = 10**p``, ``y = fl(E)``, ``u = ulp(y)``, so
    ``|E - y| <= u/2``.  With ``r0 = rint(y)`` and ``d = y - r0`` (exact, ``|d| <= 1/2``):
    for ``y < 2**52``, ``u <= 1/2`` and ``d`` is a multiple of ``u`` (of the ulp of numbers
    just below 1/2 when ``y < 1/2``), so ``|d| < 1/2`` means ``|d| <= 1/2 - u`` and ``E``
    rounds to ``r0``.  Only ``|d| = 1/2`` needs the sign of ``e = E - y``: ``d = +1/2,
    e > 0`` rounds up, ``d = -1/2, e < 0`` rounds down, and ``e = 0`` is a true tie, for
    which ``r0`` (``rint`` rounds half to even) is already Python's answer.
    """
    scale = float(10**precision)
    with np.errstate(over="ignore", invalid="ignore"):
        y = a * scale
        ok = y < _EXACT_LIMIT  # False for inf and nan as well
    y = np.where(ok, y, 0.0)
    r = np.rint(y)
    d = y - r
    half = np.flatnonzero(np.abs(d) == 0.5)
    if half.size:
        e = _two_product_error(a[half], scale, y[half])
        r[half] += (d[half] > 0) & (e > 0)
        r[half] -= (d[half] < 0) & (e < 0)
    return r, ok


def _two_product_error(
    a: NDArray[np.float64], b: float, p: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Exact ``a * b - p`` where ``p = fl(a * b)`` (Dekker 1971, Veltkamp splitting)."""
    factor = 134217729.0  # 2**27 + 1
    c = a * factor
    a_hi = c - (c - a)
    a_lo = a - a_hi
    cb = b * factor
    b_hi = cb - (cb - b)
    b_lo = b - b_hi
    return ((a_hi * b_hi - p) + a_hi * b_lo + a_lo * b_hi) + a_lo * b_lo


def _python_fixed(x: float, precision: int) -> bytes:
    """The reference: Python's formatting with negative zero folded (``z``); NaN aside."""
    return f"{x:z.{precision}f}".encode("ascii")


@functools.cache
def _signed_last_table() -> NDArray[np.uint32]:
    """:func:`_table_last`, then (index + 20000) the leading groups with a minus sign
    just before their first digit: ``"\\0\\0-5"``, ``"-123"`` (under 1000 only)."""
    value = np.arange(10_000)
    text = _digit_groups(lead=True).view(np.uint8).reshape(-1, 4).copy()
    digits = 1 + (value >= 10) + (value >= 100) + (value >= 1000)
    room = np.flatnonzero(digits < 4)
    text[room, 3 - digits[room]] = ord("-")
    return np.concatenate([_table_last(), text.view(np.uint32).ravel()])


@functools.cache
def _fraction_words(precision: int, tail: bytes) -> tuple[tuple[int, NDArray[np.uint32]], ...]:
    """The words of ``"." + digits + tail``, left-aligned, NUL after: per word, the
    number of digits in it and its table (indexed by those digits' value; one entry
    for a word of tail bytes only).

    E.g. ``precision=6, tail=b","``: ``".ddd"`` and ``"ddd,"``, two tables of 1000.
    """
    size = 1 + precision + len(tail)
    out = []
    for j in range(-(-size // 4)):
        where = range(4 * j, 4 * j + 4)
        digits = [i for i in where if 1 <= i <= precision]
        value = np.arange(10 ** len(digits))
        text = np.zeros((len(value), 4), dtype=np.uint8)
        for b, i in enumerate(where):
            if i == 0:
                text[:, b] = ord(".")
            elif i <= precision:
                text[:, b] = value // 10 ** (digits[-1] - i) % 10 + ord("0")
            elif i < size:
                text[:, b] = tail[i - precision - 1]
        out.append((len(digits), text.view(np.uint32).ravel()))
    return tuple(out)


class _Number:
    """One chunk of a numeric column as NUL-padded words: [sign] [integer] [. fraction].

    Written column-major (:meth:`fill` takes one row per word), each word from a table
    of digit groups: the integer part right-aligned in groups of four digits, leading
    zeros NUL; the minus sign in the leading group's first free byte when every
    negative number of the chunk is under 1000 (else a word of its own); the point,
    the fraction and the literal that follows the column (``tail``, e.g. ``","``)
    left-aligned in as many words as they need.

    Parameters
    ----------
    r : (n,) float
        ``round(|x| * 10**precision)``, integer-valued, ``< 2**52``.
    negative : (n,) bool
        Where to write a minus sign.
    precision : int
    texts : dict of int to bytes
        Rows written verbatim instead (Python's text for huge values), the tail after.
    tail : bytes
        Written after every number (only with ``precision > 0``).
    blank : (k,) int, optional
        Rows written empty (NaN), but for the tail.
    """

    def __init__(
        self,
        r: NDArray[np.float64],
        negative: NDArray[np.bool_],
        precision: int,
        texts: dict[int, bytes],
        tail: bytes = b"",
        blank: NDArray[np.intp] | None = None,
    ) -> None:
        self.precision = p = precision
        self.tail = tail
        self.blank = blank if blank is not None and blank.size else None
        whole = r.astype(np.int64)  # exact: integer-valued below 2**52
        if p:
            scale = 10**p
            self.integer = whole // scale
            self.fraction = whole - self.integer * scale
        else:
            self.integer = whole
        top = int(self.integer.max()) if r.size else 0
        self.int_digits = len(str(top))
        self.int_groups = -(-self.int_digits // 4)
        self.fractions = _fraction_words(p, tail) if p else ()
        self.negative = negative if negative.any() else None
        # The sign in the leading group: there is room when it has three digits at most.
        self.folded = self.negative is not None and (
            top < 1000 or not (self.integer[negative] >= 1000).any()
        )
        self.sign_word = self.negative is not None and not self.folded
        self.texts = texts
        self.width = self.sign_word + self.int_groups + len(self.fractions)
        if texts:
            self.width = max(self.width, *(-(-len(t + tail) // 4) for t in texts.values()))
        if self.blank is not None:
            self.width = max(self.width, -(-len(tail) // 4))

    def lengths(self) -> NDArray[np.intp]:
        """Bytes of text per row."""
        p = self.precision
        n = np.full(self.integer.shape[0], 1 + (p + 1 + len(self.tail) if p else 0), np.intp)
        for k in range(1, self.int_digits):
            n += self.integer >= 10**k
        if self.negative is not None:
            n += self.negative
        for i, t in self.texts.items():
            n[i] = len(t) + len(self.tail)
        if self.blank is not None:
            n[self.blank] = len(self.tail)
        return n

    def fill(self, out: NDArray[np.uint32]) -> None:
        """Write the words into ``out`` (width, n): one row per word."""
        at = self.width - self.sign_word - self.int_groups - len(self.fractions)
        if at:
            out[:at] = 0
        negative = self.negative
        if self.sign_word and negative is not None:
            out[at] = np.where(negative, _MINUS_WORD, np.uint32(0))
            at += 1
        # Integer part, least significant group first; a group is "leading" when nothing
        # is left above it, and then its zeros are NUL.
        v = self.integer
        for g in range(self.int_groups - 1, -1, -1):
            table = _table_last() if g == self.int_groups - 1 else _table_mid()
            if g:
                q = v // 10_000
                index = v - q * 10_000
                index += (q == 0) * 10_000
                v = q
            else:
                index = v + 10_000
            if self.folded and negative is not None and g == self.int_groups - 1:
                table = _signed_last_table()
                index += negative * 10_000  # leading, since under 1000
            np.take(table, index, out=out[at + g], mode="clip")
        at += self.int_groups
        v = self.fraction if self.fractions else v
        for j in range(len(self.fractions) - 1, -1, -1):
            digits, table = self.fractions[j]
            if not digits:
                out[at + j] = table[0]
                continue
            if j:
                scale = 10**digits
                q = v // scale
                index = v - q * scale
                v = q
            else:
                index = v
            np.take(table, index, out=out[at + j], mode="clip")
        for i, t in self.texts.items():
            out[:, i] = _words(t + self.tail, self.width)
        if self.blank is not None:
            out[:, self.blank] = _words(self.tail, self.width)[:, None]


def _fixed_number(x: NDArray[np.float64], precision: int, tail: bytes = b"") -> _Number:
    r, ok = _round_scaled(np.abs(x), precision)
    texts: dict[int, bytes] = {}
    blank = None
    if not ok.all():
        unsure = np.flatnonzero(~ok)
        nan = np.isnan(x[unsure])
        blank = unsure[nan]
        for i in unsure[~nan].tolist():
            texts[i] = _python_fixed(float(x[i]), precision)
    return _Number(r, (x < 0) & (r > 0), precision, texts, tail, blank)


def _int_number(v: NDArray[np.integer]) -> _Number:
    if v.dtype.kind not in "iub":
        raise TypeError(f"Ints needs integers, got {v.dtype}")
    v = v.astype(np.int64)
    small = np.abs(v) < 2**52  # exact as float64
    texts = {i: b"%d" % int(v[i]) for i in np.flatnonzero(~small).tolist()}
    r = np.abs(np.where(small, v, 0)).astype(np.float64)
    return _Number(r, (v < 0) & small, 0, texts)


# --------------------------------------------------------------------------- rows


@dataclass(frozen=True, eq=False)
class Fixed:
    """A column of floats at fixed precision (NaN -> empty)."""

    values: NDArray[np.float64]
    precision: int

    def __post_init__(self) -> None:
        check_precision(self.precision)
        object.__setattr__(self, "values", np.asarray(self.values, dtype=np.float64))
        if self.values.ndim != 1:
            raise ValueError(f"Fixed needs a 1-d array, got shape {self.values.shape}")


@dataclass(frozen=True, eq=False)
class Ints:
    """A column of integers (bools as 0/1)."""

    values: NDArray[np.integer]

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", np.asarray(self.values))
        if self.values.ndim != 1:
            raise ValueError(f"Ints needs a 1-d array, got shape {self.values.shape}")


@dataclass(frozen=True, eq=False)
class Labels:
    """A column whose row ``i`` is ``strings[index[i]]`` (ids, flags, separators).

    The strings are written verbatim (already quoted as the format needs); NUL is refused.
    """

    strings: Sequence[str]
    index: NDArray[np.intp]

    def __post_init__(self) -> None:
        if any("\0" in s for s in self.strings):
            raise ValueError("labels must not contain NUL")
        object.__setattr__(self, "index", np.asarray(self.index, dtype=np.intp))
        if self.index.ndim != 1:
            raise ValueError(f"Labels needs a 1-d index, got shape {self.index.shape}")


Part = Fixed | Ints | Labels | str
"""One piece of every row: a column, or a literal string written on every row."""


class _LabelTable:
    """Encoded labels as NUL-padded words: ``columns[j]`` holds word ``j`` of each label."""

    def __init__(self, strings: Sequence[str]) -> None:
        encoded = [s.encode("utf-8") for s in strings]
        self.lengths = np.array([len(e) for e in encoded], dtype=np.intp)
        self.width = max((-(-len(e) // 4) for e in encoded), default=0)
        words = np.zeros((len(encoded), self.width), dtype=np.uint32)
        for k, e in enumerate(encoded):
            words[k] = _words(e, self.width)
        self.columns = np.ascontiguousarray(words.T)

    def fill(self, out: NDArray[np.uint32], index: NDArray[np.intp]) -> None:
        """Write the labels ``index`` into ``out`` (width, n): one row per word."""
        for j in range(self.width):
            np.take(self.columns[j], index, out=out[j], mode="clip")


def _row_count(parts: Sequence[Part]) -> int:
    counts = {
        (part.index if isinstance(part, Labels) else part.values).shape[0]
        for part in parts
        if not isinstance(part, str)
    }
    if len(counts) != 1:
        raise ValueError(f"join_rows needs columns of one length, got {sorted(counts)}")
    return counts.pop()


class _Rows:
    """The rows of ``parts``, checked now and formatted chunk by chunk when iterated.

    A literal right after a fixed-point column (a separator) is written by that column,
    in the last word of its fraction (:class:`_Number`'s ``tail``): fewer words to fill
    and to strip of their NUL padding.
    """

    def __init__(self, parts: Sequence[Part]) -> None:
        self.n = _row_count(parts)
        self.parts: list[Part] = []
        self.tails: dict[int, bytes] = {}  # part index -> the literal it writes after it
        self.tables: dict[int, _LabelTable] = {}
        self.label_index: dict[int, NDArray[np.intp]] = {}
        self.literals: dict[int, tuple[NDArray[np.uint32], int]] = {}
        label_bytes = 0
        for part in parts:
            k = len(self.parts)
            if isinstance(part, str):
                if "\0" in part:
                    raise ValueError("literals must not contain NUL")
                raw = part.encode("utf-8")
                previous = self.parts[-1] if self.parts else None
                if (
                    raw
                    and isinstance(previous, Fixed)
                    and previous.precision
                    and k - 1 not in self.tails
                ):
                    self.tails[k - 1] = raw
                    continue
                self.literals[k] = (_words(raw), len(raw))
            elif isinstance(part, Labels):
                self.tables[k] = _LabelTable(part.strings)
                self.label_index[k] = part.index
                label_bytes += 4 * self.tables[k].width
            self.parts.append(part)
        self.chunk = max(64, min(_CHUNK_ROWS, _CHUNK_BYTES // max(label_bytes, 1)))

    def chunks(self, with_lengths: bool) -> Iterator[tuple[bytes, NDArray[np.int64] | None]]:
        """Each chunk's text, and (``with_lengths``) the bytes of each of its rows."""
        for start in range(0, self.n, self.chunk):
            yield self._chunk(start, min(self.n, start + self.chunk), with_lengths)

    def _chunk(
        self, start: int, stop: int, with_lengths: bool
    ) -> tuple[bytes, NDArray[np.int64] | None]:
        blocks: list[_Number | int] = []  # a number, or the key of a table or literal
        width = 0
        for k, part in enumerate(self.parts):
            block: _Number | int
            if isinstance(part, Fixed):
                block = _fixed_number(
                    part.values[start:stop], part.precision, self.tails.get(k, b"")
                )
                width += block.width
            elif isinstance(part, Ints):
                block = _int_number(part.values[start:stop])
                width += block.width
            else:
                block = k
                width += self.tables[k].width if k in self.tables else self.literals[k][0].shape[0]
            blocks.append(block)
        # Column-major: every word of every row written as one contiguous row here, the
        # rows' text then read across them (tobytes of the transpose).
        matrix = np.empty((width, stop - start), dtype=np.uint32)
        lengths = np.zeros(stop - start, dtype=np.int64) if with_lengths else None
        at = 0
        for block in blocks:
            if isinstance(block, _Number):
                block.fill(matrix[at : at + block.width])
                if lengths is not None:
                    lengths += block.lengths()
                at += block.width
            elif block in self.tables:
                table = self.tables[block]
                index = self.label_index[block][start:stop]
                table.fill(matrix[at : at + table.width], index)
                if lengths is not None:
                    lengths += table.lengths[index]
                at += table.width
            else:
                words, size = self.literals[block]
                for j, word in enumerate(words):
                    matrix[at + j] = word
                if lengths is not None:
                    lengths += size
                at += words.shape[0]
        return matrix.T.tobytes().translate(None, b"\0"), lengths


class RowChunks:
    """:func:`join_rows` as an iterable of chunks of bytes (``head`` first), formatted
    only as they are taken: a writer streams them to a file without ever holding the
    whole text. The parts are checked on construction; each iteration formats anew.
    """

    def __init__(self, parts: Sequence[Part], head: bytes = b"") -> None:
        self._rows = _Rows(parts)
        self.head = head

    def __iter__(self) -> Iterator[bytes]:
        if self.head:
            yield self.head
        for text, _ in self._rows.chunks(with_lengths=False):
            yield text


def _join(
    parts: Sequence[Part], with_offsets: bool, head: bytes = b""
) -> tuple[bytes, NDArray[np.int64] | None]:
    if not with_offsets:
        return b"".join(RowChunks(parts, head)), None
    rows = _Rows(parts)
    pieces, lengths = [head], []
    for text, row_lengths in rows.chunks(with_lengths=True):
        assert row_lengths is not None
        pieces.append(text)
        lengths.append(row_lengths)
    offsets = np.zeros(rows.n + 1, dtype=np.int64)
    if lengths:
        np.cumsum(np.concatenate(lengths), out=offsets[1:])
    return b"".join(pieces), offsets


def join_rows(parts: Sequence[Part], head: bytes = b"") -> bytes:
    """Concatenate, row by row, the texts of ``parts``.

    Parameters
    ----------
    parts : sequence of Fixed, Ints, Labels or str
        At least one column; literal strings (separators, line ends) go on every row.
    head : bytes
        Put before the rows (a file's header) in the same join: ``head + join_rows(...)``
        would hold the whole text twice.

    Returns
    -------
    bytes
        ``head``, row 0 of every part, then row 1, ...; nothing between parts but the
        literals.

    Examples
    --------
    >>> import numpy as np
    >>> join_rows([Ints(np.arange(2)), ",", Fixed(np.array([0.25, -1.25]), 1), "\\n"])
    b'0,0.2\\n1,-1.2\\n'
    """
    return _join(parts, with_offsets=False, head=head)[0]


def join_rows_with_offsets(parts: Sequence[Part]) -> tuple[bytes, NDArray[np.int64]]:
    """:func:`join_rows`, and the byte offset where each row starts.

    Returns
    -------
    data : bytes
    offsets : (n + 1,) int
        Row ``i`` is ``data[offsets[i]:offsets[i + 1]]``.
    """
    data, offsets = _join(parts, with_offsets=True)
    assert offsets is not None
    return data, offsets


# --------------------------------------------------------------------------- values


def format_fixed(values: ArrayLike, precision: int) -> NDArray[np.bytes_]:
    """Format floats exactly as ``f"{x:.{precision}f}"``, vectorised.

    Parameters
    ----------
    values : array_like of float, any shape
    precision : int
        Digits after the decimal point, ``0..12``.

    Returns
    -------
    ndarray of ``S<w>`` (bytes), same shape
        ASCII text of each value; ``-0`` and negatives rounding to zero without a minus
        sign, NaN as ``b""``.  ``.astype(str)`` or :func:`format_fixed_list` give str.
        For rows of text, :func:`join_rows` is faster (no padded result).

    Examples
    --------
    >>> format_fixed([1.5, -0.0, 2.675, float("nan")], 2).tolist()
    [b'1.50', b'0.00', b'2.67', b'']
    """
    x = np.asarray(values, dtype=np.float64)
    data, offsets = join_rows_with_offsets([Fixed(x.reshape(-1), precision)])
    lengths = np.diff(offsets)
    width = max(int(lengths.max()) if lengths.size else 0, 1)
    out = np.zeros((lengths.shape[0], width), dtype=np.uint8)
    out[np.arange(width)[None, :] < lengths[:, None]] = np.frombuffer(data, dtype=np.uint8)
    return out.view(f"S{width}").reshape(x.shape)


#: Up to this many values, Python formats them faster than the arrays above (whose fixed
#: cost is some 65 us a call, against 0.2 us a value for Python; even at about 2,000).
SMALL_LIST = 1024


def format_fixed_list(values: ArrayLike, precision: int) -> list[str]:
    """:func:`format_fixed` of the flattened values as a list of str (a few values: by
    the reference the arrays match, :func:`_python_fixed`)."""
    flat = np.ravel(np.asarray(values, dtype=np.float64))
    if flat.size > SMALL_LIST:
        return format_fixed(flat, precision).astype(str).tolist()
    spec = f"z.{check_precision(precision)}f"
    return [format(x, spec) if x == x else "" for x in flat.tolist()]


def format_number(value: float, precision: int) -> str:
    """One value, as :func:`format_fixed` writes it."""
    return format_fixed_list([value], precision)[0]


def csv_field(text: str) -> str:
    """Quote a CSV field where needed (RFC 4180, as ``csv.QUOTE_MINIMAL``)."""
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text
