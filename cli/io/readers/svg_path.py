"""SVG path data (``d``) and number lists -> subpaths of points.

Every command is read: ``M m L l H h V v C c S s Q q T t A a Z z``, absolute and
relative, with implicit repeats (extra pairs after ``M`` are line-tos) and numbers
written tightly (``1e-3``, ``.5.5`` = 0.5 0.5, ``-1-2``, arc flags ``0 1110`` =
0 1 1 10). Each subpath (from one moveto to the next, or to ``Z``) is one
:class:`Subpath`; ``Z`` closes it; a subpath that is only a moveto draws nothing and is
dropped.

A curve segment (``C S Q T A``) contributes its end point only: the on-curve vertices,
left for the subdivision to smooth. Curves sampled within a tolerance
(``--flatten-curves``) come from :mod:`circlesub.io.readers.svg_segments`, which reads
checked path data as segments; :func:`arc_centre` is SVG's endpoint to centre
conversion of an arc for it (SVG 1.1 F.6.5, out-of-range radii scaled up).

Errors raise :class:`PathError` with the 1-based character position in ``d``. Given
``most``, reading stops as soon as the count passes it (:class:`TooMany`): numbers are
counted on the text before they are converted, points as they are made (issue 15).
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from circlesub.schemes import numerics

# Atomic groups (Python 3.11) keep the regexes linear: a number is the longest match,
# never re-split on backtracking ("1111x" fails fast).
# ASCII digits only: Python's \d and float() also take Arabic-Indic and full-width ones.
NUMBER = r"(?>[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)"
_NUMBER = re.compile(NUMBER)
_SEP = r"[\s,]*+"
_NUMBERS_ONLY = re.compile(rf"{_SEP}(?:{NUMBER}{_SEP})*+")  # possessive: no backtracking stack
_SCAN = re.compile(rf"({NUMBER})|([\s,]+)|(.)", re.DOTALL)
_COMMAND = re.compile(r"([MmLlHhVvCcSsQqTtAaZz])")
# One arc segment: the flags are single characters 0 or 1, even unseparated.
_ARC = re.compile(
    rf"{_SEP}({NUMBER}){_SEP}({NUMBER}){_SEP}({NUMBER}){_SEP}([01]){_SEP}([01])"
    rf"{_SEP}({NUMBER}){_SEP}({NUMBER})"
)
_SKIP = re.compile(r"[ \t\r\n\f,]*")
_PATH_CHARS = re.compile(rf"{_SEP}(?:(?:[MmLlHhVvCcSsQqTtAaZz]|{NUMBER}){_SEP})*+")
_END = {"L": 0, "T": 0, "C": 4, "S": 2, "Q": 2, "A": 5}  # where a segment's end point is
_ARITY = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7, "Z": 0}


class PathError(ValueError):
    """Bad path data or number list; ``position`` is 1-based in the text."""

    def __init__(self, message: str, position: int) -> None:
        super().__init__(message)
        self.message = message
        self.position = position


class TooMany(Exception):
    """More numbers (or points) than the caller's ``most``; ``count``: those counted when
    reading stopped (all of them when the numbers are separated)."""

    def __init__(self, count: int) -> None:
        super().__init__(count)
        self.count = count


@dataclass
class Subpath:
    """One subpath: ``points`` (n, 2) float and whether ``Z`` closed it."""

    points: NDArray[np.float64]
    closed: bool


def number_list(text: str, offset: int = 0, most: int | None = None) -> list[float]:
    """The numbers of an SVG list (``points``, transform arguments): finite floats.

    Raises
    ------
    PathError
        On anything but numbers, spaces and commas, or a number that is not finite;
        the position is ``offset`` + 1-based place in ``text``.
    TooMany
        When there are more than ``most`` numbers (``most + 1`` are converted).
    """
    if not _NUMBERS_ONLY.fullmatch(text):
        pos, char = _first_bad(text)
        raise PathError(f"expected a number, got {char!r}", offset + pos)
    values = _floats(text, most)
    if not all(map(math.isfinite, values)):
        m = next(m for m in _NUMBER.finditer(text) if not math.isfinite(float(m.group())))
        raise PathError(f"{m.group()} is not a finite number", offset + m.start() + 1)
    return values


_PLAIN = b"0123456789.eE+-, \t\n\r"
_PATH_PLAIN = b"MmLlHhVvCcSsQqTtAaZz" + _PLAIN + b"\f"
_SEPARATOR = np.zeros(256, dtype=bool)
_SEPARATOR[np.frombuffer(b", \t\n\r\f", dtype=np.uint8)] = True


def _floats(text: str, most: int | None) -> list[float]:
    """The numbers of ``text`` (numbers and separators), at most ``most + 1`` converted."""
    if most is None:
        return [float(t) for t in _NUMBER.findall(text)]
    found = itertools.islice(_NUMBER.finditer(text), most + 1)
    values = [float(m.group()) for m in found]
    if len(values) > most:
        raise TooMany(len(values))
    return values


def number_array(
    text: str, *, checked: bool = True, most: int | None = None
) -> NDArray[np.float64]:
    """:func:`number_list` as an array, parsed in one C pass when the text is plain
    (ASCII numbers, spaces and commas, each number separated); else, or when a number is
    not finite, through :func:`number_list` (same values, same errors).

    ``checked=False``: the text is known to hold only numbers and separators; nothing is
    raised and an overflow is left infinite (the fast pass of :func:`parse_path`).
    ``most``: :class:`TooMany` beyond that many numbers, counted before any is converted
    when the text is plain.
    """
    data = text.encode("ascii", "replace")
    if len(data) > 64 and not data.translate(None, _PLAIN):
        sep = _SEPARATOR[np.frombuffer(data, dtype=np.uint8)]
        tokens = int(sep[0] == 0) + int(np.count_nonzero(sep[:-1] & ~sep[1:]))
        del sep
        if most is not None and tokens > most:  # each token one number or more
            raise TooMany(tokens)
        try:
            values = np.fromstring(data.replace(b",", b" "), dtype=np.float64, sep=" ")
        except ValueError:  # tight numbers ("1-2", ".5.5"): the regex path splits them
            values = None
        if (
            values is not None
            and values.size == tokens
            and (not checked or np.isfinite(values).all())
        ):
            return values
    if not checked:
        return np.array(_floats(text, most), dtype=np.float64)
    return np.array(number_list(text, most=most), dtype=np.float64)


def _bulk_numbers(text: str, most: int | None) -> NDArray[np.float64]:
    """The numbers of ``text`` when numpy reads every separated token whole, else
    :class:`_NotBulk` (tight numbers such as ``1-2``, malformed ones, a lone sign);
    :class:`TooMany` beyond ``most`` tokens, before any is converted."""
    data = text.encode("ascii")
    sep = _SEPARATOR[np.frombuffer(data, dtype=np.uint8)]
    if not len(sep):
        return np.zeros(0)
    tokens = int(sep[0] == 0) + int(np.count_nonzero(sep[:-1] & ~sep[1:]))
    del sep
    if most is not None and tokens > most:
        raise TooMany(tokens)
    try:
        values = np.fromstring(data.replace(b",", b" "), dtype=np.float64, sep=" ")
    except ValueError:
        raise _NotBulk from None
    if values.size != tokens or (tokens == 0 and len(values)):
        raise _NotBulk
    return values


def _first_bad(text: str) -> tuple[int, str]:
    """1-based position and text of the first character that is no number or separator."""
    for m in _SCAN.finditer(text):
        if m.group(3) is not None:
            return m.start() + 1, m.group(3)
    return len(text) + 1, ""  # not reached: only a bad character fails _NUMBERS_ONLY


def drawn_part(d: str, error: PathError) -> str:
    """The path data before the command in which ``error`` lies: what a browser draws
    of a path whose data has an error (SVG 2, 9.5.4: "render up to and including the
    last correct path data command"); empty when the first command is at fault."""
    head = d[: max(error.position, 0)]  # through the character at fault (1-based)
    cut = max(head.rfind(c) for c in "MmLlHhVvCcSsQqTtAaZz")
    return d[:cut] if cut > 0 else ""


def bad_path_data(where: str, error: PathError) -> str:
    """The warning for path data with an error, drawn up to it."""
    return (
        f"{where}: bad path data at character {error.position}: {error.message}; drawn up "
        "to the command at fault, as browsers draw it"
    )


def parse_path(d: str, *, most: int | None = None) -> list[Subpath]:
    """Subpaths of path data ``d`` (see the module docstring).

    Parameters
    ----------
    d : str
    most : int, optional
        The most points to make: past them, :class:`TooMany` with the points counted
        (a command's numbers are counted before they are converted, at one point per
        segment).

    Returns
    -------
    list of Subpath
        Possibly empty (empty ``d``, or only movetos).

    Raises
    ------
    PathError
    TooMany
        Over ``most``: at once when there are more drawing commands than that (each
        draws a point or more; nothing is parsed), else from whichever pass reads the
        path (the limit is met before what only the checking pass would find further on).
    """
    if most is not None:  # each drawing command draws a point or more, after the moveto's
        drawn = sum(map(d.count, _DRAWING))
        drawn += drawn > 0
        if drawn > most:
            raise TooMany(drawn)
    # Bulk pass when every number list is plain (one C pass each, no regex over the
    # text) and the path is not short (numpy's set-up per command cost more); else the
    # fast pass when the text is all commands, numbers and separators; else, or when
    # something is wrong, the checking pass that says where.
    data = d.encode("ascii") if d.isascii() and len(d) > _SHORT_PATH else None
    if data is not None and not data.translate(None, _PATH_PLAIN):
        try:
            merged = _merge_repeats(d, data)
            del data
            out = _parse(merged, strict=False, bulk=True, most=most)
        except (_NotBulk, PathError):
            out = None
        if out is not None and all(np.isfinite(s.points).all() for s in out):
            return out
    if _PATH_CHARS.fullmatch(d):
        out = _parse(d, strict=False, most=most)
        if all(np.isfinite(s.points).all() for s in out):
            return out
    return _parse(d, strict=True, most=most)


_LETTER_BYTES = b"MmLlHhVvCcSsQqTtAaZz"
_DRAWING = "LlHhVvCcSsQqTtAa"
_FEW_COMMANDS = 256  # below this, merging saves less than it costs
_SHORT_PATH = 1024  # characters: below this, the fast pass is quicker than the bulk one
_LETTERS = np.zeros(256, dtype=bool)
_LETTERS[np.frombuffer(_LETTER_BYTES, dtype=np.uint8)] = True
_MERGED = _LETTERS.copy()  # a moveto starts a subpath, Z ends one: never merged
_MERGED[np.frombuffer(b"MmZz", dtype=np.uint8)] = False
_ARITIES = np.ones(256, dtype=np.intp)
for _letter, _n in _ARITY.items():
    _ARITIES[[ord(_letter), ord(_letter.lower())]] = max(_n, 1)


def _merge_repeats(d: str, data: bytes) -> str:
    """``d`` with every command letter that repeats the one before blanked (``L1 2 L3 4``
    -> ``L1 2  3 4``) when both commands hold whole segments of separated numbers: the
    same path, read as one command (a command per point cost ~7 us and ~300 bytes).
    ``data``: ``d`` as bytes. A path of a few commands is left as it is."""
    if len(data) - len(data.translate(None, _LETTER_BYTES)) <= _FEW_COMMANDS:
        return d
    b = np.frombuffer(data, dtype=np.uint8)
    at = np.flatnonzero(_LETTERS[b])
    letters = b[at]
    repeat = (letters[1:] == letters[:-1]) & _MERGED[letters[1:]]
    if not repeat.any():
        return d
    # The numbers of each command, as tokens between separators and letters.
    cut = _SEPARATOR[b] | _LETTERS[b]
    starts = np.flatnonzero(~cut & np.concatenate(([True], cut[:-1])))
    del cut
    tokens = np.diff(np.searchsorted(starts, np.append(at, len(b))))
    whole = (tokens > 0) & (tokens % _ARITIES[letters] == 0)
    blanked = b.copy()
    blanked[at[1:][repeat & whole[:-1] & whole[1:]]] = ord(" ")
    return blanked.tobytes().decode("ascii")


class _NotBulk(Exception):
    """A number list the bulk pass cannot read alone."""


def _parse(d: str, strict: bool, bulk: bool = False, most: int | None = None) -> list[Subpath]:
    """:func:`parse_path`; ``strict`` checks each command's numbers (slower); ``bulk``
    reads each number list in one C pass or raises :class:`_NotBulk`; ``most`` points."""
    first = _COMMAND.search(d)
    lead = d if first is None else d[: first.start()]
    head = lead.lstrip()
    if head:
        pos = len(lead) - len(head) + 1
        raise PathError(f"path data must start with M or m, got {head[0]!r}", pos)
    if first is not None and first.group() not in "Mm":
        raise PathError(f"path data must start with M or m, got {first.group()!r}", len(lead) + 1)

    out: list[Subpath] = []
    pts: _Points | None = None  # the open subpath
    drawn = False  # the open subpath has more than its moveto
    cx = cy = sx = sy = 0.0  # current point, subpath start
    offset = len(lead)
    done = 0  # points in ``out``

    def made() -> int:
        return done + (len(pts) if pts is not None and drawn else 0)

    for cmd, args in _commands(d, first):
        pos = offset + 1
        offset += 1 + len(args)
        up = cmd.upper()
        rel = cmd != up
        if up == "Z":
            if args.strip(" \t\r\n\f,"):
                raise PathError(f"{cmd} takes no numbers", pos)
            if pts is not None:
                done += len(pts)
                out.append(Subpath(pts.array(), True))
                pts, drawn = None, False
            cx, cy = sx, sy
            continue
        n = _ARITY[up]
        # The points so far, with the subpath's start that this command draws from.
        base = made() if up == "M" else done + (len(pts) if pts is not None else 1)
        # Numbers past which this command alone passes ``most``.
        room = None if most is None else (most - base + 1) * n - 1
        try:
            if up == "A":
                arc = _arc_numbers(cmd, args, pos, strict, room)
                numbers = np.array(arc, dtype=np.float64)
            elif strict:
                numbers = np.array(number_list(args, pos, room), dtype=np.float64)
            elif bulk:
                numbers = _bulk_numbers(args, room)
            else:  # one C pass for plain lists (_PATH_CHARS has vetted the characters)
                numbers = number_array(args, checked=False, most=room)
        except TooMany as e:
            raise TooMany(base + e.count // n) from None
        if not len(numbers) or len(numbers) % n:
            raise PathError(
                f"{cmd} takes {n} {'number' if n == 1 else 'numbers'} per segment, "
                f"got {len(numbers)}",
                pos,
            )

        if up == "M":
            if pts is not None and drawn:
                done += len(pts)
                out.append(Subpath(pts.array(), False))
            x, y = float(numbers[0]), float(numbers[1])
            if rel:
                x, y = x + cx, y + cy
            cx, cy = sx, sy = x, y
            pts, drawn = _Points((x, y)), False
            up, numbers = "L", numbers[2:]  # further pairs are line-tos
            if not len(numbers):
                continue
        if pts is None:  # drawing after Z: a new subpath from the start point
            pts = _Points((sx, sy))
        drawn = True
        if up == "H":
            for x in numbers.tolist():
                cx = x + cx if rel else x
                pts.append((cx, cy))
        elif up == "V":
            for y in numbers.tolist():
                cy = y + cy if rel else y
                pts.append((cx, cy))
        else:
            ends = numbers.reshape(-1, n)[:, _END[up] : _END[up] + 2]
            if rel:  # each from the one before: summed in the order a loop would
                ends = np.cumsum(np.vstack(([cx, cy], ends)), axis=0)[1:]
            pts.block(ends)
            cx, cy = float(ends[-1, 0]), float(ends[-1, 1])
        if most is not None and made() > most:
            raise TooMany(made())

    if pts is not None and drawn:
        out.append(Subpath(pts.array(), False))
    return out


def _commands(d: str, first: re.Match[str] | None) -> Iterator[tuple[str, str]]:
    """(letter, the text of its numbers) of each command from ``first`` on, one at a
    time (a list of them all took some 50 bytes per command)."""
    if first is None:
        return
    cmd, start = first.group(), first.end()
    for m in _COMMAND.finditer(d, start):
        yield cmd, d[start : m.start()]
        cmd, start = m.group(), m.end()
    yield cmd, d[start:]


class _Points:
    """The points of the open subpath: loose ones (tuples) and blocks (arrays)."""

    def __init__(self, first: tuple[float, float]) -> None:
        self.blocks: list[NDArray[np.float64]] = []
        self.loose: list[Sequence[float]] = [first]
        self.in_blocks = 0

    def __len__(self) -> int:
        return self.in_blocks + len(self.loose)

    def append(self, point: Sequence[float]) -> None:
        self.loose.append(point)

    def extend(self, points: Iterable[Sequence[float]]) -> None:
        self.loose.extend(points)

    def block(self, points: NDArray[np.float64]) -> None:
        self._flush()
        self.blocks.append(points)
        self.in_blocks += len(points)

    def _flush(self) -> None:
        if self.loose:
            self.blocks.append(np.array(self.loose, dtype=np.float64).reshape(-1, 2))
            self.in_blocks += len(self.loose)
            self.loose = []

    def array(self) -> NDArray[np.float64]:
        """All the points, (n, 2) float."""
        self._flush()
        return self.blocks[0] if len(self.blocks) == 1 else np.concatenate(self.blocks)


def _skip(text: str, at: int) -> int:
    """The end of the separators at ``at`` (the pattern matches the empty string too)."""
    m = _SKIP.match(text, at)
    assert m is not None
    return m.end()


def _arc_numbers(
    cmd: str, args: str, pos: int, strict: bool, most: int | None = None
) -> list[float]:
    """The numbers of an arc command, seven per segment, flags read as single digits;
    :class:`TooMany` past ``most`` numbers."""
    vals: list[float] = []
    if strict:
        number_list(args, pos, most)  # only numbers and separators, all finite
    at = _skip(args, 0)
    while at < len(args):  # linear: each step matches at ``at``, nothing is copied
        m = _ARC.match(args, at)
        if m is None:
            raise PathError(
                f"bad {cmd} segment: expected rx ry rotation large-arc sweep x y (flags 0 or 1)",
                pos + 1 + at,
            )
        vals.extend(float(g) for g in m.groups())
        if most is not None and len(vals) > most:
            raise TooMany(len(vals))
        at = _skip(args, m.end())
    return vals


class ArcCentre(NamedTuple):
    """An SVG arc in centre form: centre, radii (scaled up as F.6.6 says), the ellipse's
    rotation as ``cos``/``sin``, start angle ``t1`` and signed sweep ``dt`` in turns."""

    cx: float
    cy: float
    rx: float
    ry: float
    cos: float
    sin: float
    t1: float
    dt: float

    def points(self, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """x and y at the ellipse angles ``t`` (turns)."""
        cos, sin = numerics.cos_sin_turns(t)
        ex, ey = self.rx * cos, self.ry * sin
        return self.cos * ex - self.sin * ey + self.cx, self.sin * ex + self.cos * ey + self.cy


def arc_centre(
    x1: float,
    y1: float,
    rx: float,
    ry: float,
    phi_deg: float,
    large: bool,
    sweep: bool,
    x2: float,
    y2: float,
) -> ArcCentre | None:
    """SVG 1.1 F.6.5, endpoint to centre form; None where the arc draws a straight line
    or nothing (F.6.2), or the arithmetic overflows on huge numbers."""
    rx, ry = abs(rx), abs(ry)
    if (x1 == x2 and y1 == y2) or rx == 0 or ry == 0:
        return None
    cos, sin = (float(v) for v in numerics.cos_sin_degrees(phi_deg))
    # F.6.5.1: the start point in the ellipse's frame, centred between the end points.
    dx, dy = (x1 - x2) / 2, (y1 - y2) / 2
    xp, yp = cos * dx + sin * dy, -sin * dx + cos * dy
    # F.6.6: radii too small for the end points are scaled up just enough.
    lam = (xp / rx) * (xp / rx) + (yp / ry) * (yp / ry)
    if lam > 1:
        rx, ry = rx * math.sqrt(lam), ry * math.sqrt(lam)
    # F.6.5.2: the centre in the ellipse's frame.
    # (Products, not **: float ** raises on overflow; infinities are refused later.)
    num = (rx * ry) * (rx * ry) - (rx * yp) * (rx * yp) - (ry * xp) * (ry * xp)
    den = (rx * yp) * (rx * yp) + (ry * xp) * (ry * xp)
    coef = math.sqrt(max(0.0, num / den)) if den else 0.0
    if bool(large) == bool(sweep):
        coef = -coef
    cxp, cyp = coef * rx * yp / ry, -coef * ry * xp / rx
    # F.6.5.3: the centre in user space.
    ccx = cos * cxp - sin * cyp + (x1 + x2) / 2
    ccy = sin * cxp + cos * cyp + (y1 + y2) / 2
    # F.6.5.5-6: start angle and sweep, in turns.
    t1 = float(numerics.atan2_turns((yp - cyp) / ry, (xp - cxp) / rx))
    t2 = float(numerics.atan2_turns((-yp - cyp) / ry, (-xp - cxp) / rx))
    dt = t2 - t1
    if sweep and dt < 0:
        dt += 1.0
    elif not sweep and dt > 0:
        dt -= 1.0
    if not math.isfinite(dt):
        return None
    return ArcCentre(ccx, ccy, rx, ry, cos, sin, t1, dt)
