"""Two outputs of circlesub compared as geometry: ``circlesub diff A B --atol X``.

Goldens made by one version and checked against another differ in the last digits of
their numbers; this says which elements differ, and by how much, rather than which bytes.

- **SVG**: the two element trees, parsed as the SVG readers parse them
  (:func:`circlesub.io.readers.svg_xml.parse_svg_xml`), are walked together. The children of
  two matched elements are matched in order by tag and ``id`` (a longest common
  subsequence, as :mod:`difflib` finds it), so an element added or removed is named once
  rather than shifting every one after it. Tags, attribute names and text are compared
  exactly (text without its surrounding white space); in the attributes of
  :data:`GEOMETRY` (``d``, ``points``, ``transform``, ``viewBox``, ...) the numbers are
  compared within ``atol``, and the text between them exactly once white space and
  commas are taken as one separator (``M 1,2`` is ``M1 2``). Comments, processing
  instructions and the XML declaration are not compared.
- **CSV**: the header exactly; the rows in groups of consecutive rows with the same
  ``polyline`` (one group per row without that column), groups matched by id as
  children are; within a group cell by cell, numbers within ``atol``, other cells
  (and the ``polyline`` and ``id`` columns) exactly.
- **JSON**: the two trees: objects key by key, arrays item by item, numbers within
  ``atol``, strings, booleans and null exactly. Differences are reported per object in
  the first array of objects met on the way down (circlesub's ``polylines[2]``), named
  by its ``id`` when it has one.

A number's change is ``|a - b|``; two NaNs, or two infinities of one sign, are equal.
Everything is pure: bytes in, a :class:`Comparison` out (the command is
:mod:`circlesub.commands.diff`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar

from circlesub.errors import ConfigError, DataError, quoted

if TYPE_CHECKING:
    from xml.etree.ElementTree import Element

T = TypeVar("T")
FORMATS = ("svg", "csv", "json")
EXTENSIONS = {".svg": "svg", ".csv": "csv", ".json": "json", ".geojson": "json"}

#: SVG attributes whose numbers are compared within ``atol``.
GEOMETRY = frozenset(
    {
        "d",
        "points",
        "x",
        "y",
        "x1",
        "y1",
        "x2",
        "y2",
        "cx",
        "cy",
        "r",
        "rx",
        "ry",
        "width",
        "height",
        "transform",
        "viewBox",
        "stroke-width",  # circlesub's own comes from the drawing's size
    }
)
#: CSV columns compared exactly, numbers or not.
ID_COLUMNS = frozenset({"polyline", "id"})

NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_SEPARATORS = re.compile(r"[\s,]+")
#: Issues named in one line, at most, before "and N more".
SHOWN_ISSUES = 3


@dataclass(frozen=True)
class Difference:
    """One element, polyline or object that differs beyond ``atol``.

    Attributes
    ----------
    where : str
        Its name: ``path#outline (line 12)``, ``polyline 'a' (lines 2-65)``,
        ``polylines[0] (id 'a')``.
    issues : list of str
        What differs: ``d: largest change 3.1e-05 (number 17 of 66)``,
        ``attribute 'stroke': 'red' in A, 'blue' in B``.
    change : float
        The largest change of a number in it (0 when only its structure or text differs).
    """

    where: str
    issues: list[str]
    change: float = 0.0

    def line(self) -> str:
        """``where: issue; issue; ...`` (at most :data:`SHOWN_ISSUES` of them)."""
        shown = self.issues[:SHOWN_ISSUES]
        more = len(self.issues) - len(shown)
        return f"{self.where}: {'; '.join(shown)}" + (f"; and {more} more" if more else "")


@dataclass
class Comparison:
    """The outcome of comparing two files.

    Attributes
    ----------
    fmt : str
        ``svg``, ``csv`` or ``json``.
    unit : str
        What was compared one by one: ``elements``, ``polylines``, ``rows``, ``items``.
    compared : int
        How many of them (matched pairs and those found in one file only).
    differences : list of Difference
        Those that differ beyond ``atol``, in the order of file A.
    largest : float
        The largest change of a number anywhere, within ``atol`` or not.
    """

    fmt: str
    unit: str
    compared: int = 0
    differences: list[Difference] = field(default_factory=list)
    largest: float = 0.0

    @property
    def same(self) -> bool:
        """Whether the files agree within ``atol``."""
        return not self.differences


# ----------------------------------------------------------------------------- numbers


def change(a: float, b: float) -> float:
    """``|a - b|``; 0 for two NaNs or two equal infinities, inf for one non-finite."""
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.inf
    return abs(a - b)


def split_numbers(text: str) -> tuple[list[str], list[float]]:
    """The text between the numbers of ``text`` (white space and commas as one space,
    trimmed), and the numbers."""
    numbers = [float(m) for m in NUMBER.findall(text)]
    between = [_SEPARATORS.sub(" ", piece).strip() for piece in NUMBER.split(text)]
    return between, numbers


@dataclass(frozen=True)
class _Numbers:
    """How two lists of numbers compare: the largest change, and where (an index)."""

    largest: float
    at: int


def compare_numbers(a: Sequence[float], b: Sequence[float]) -> _Numbers:
    """The largest :func:`change` between ``a`` and ``b`` (of one length), and its index."""
    largest, at = 0.0, -1
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        c = change(x, y)
        if c > largest or (at < 0 and c == largest and c > 0):
            largest, at = c, k
    return _Numbers(largest, at)


def _number(text: str) -> float | None:
    """``text`` as a number if it is one (``1``, ``-2.5e-3``, ``nan``, ``inf``), else None."""
    try:
        return float(text)
    except ValueError:
        return None


def _g(x: float) -> str:
    return f"{x:.3g}"


# ----------------------------------------------------------------------------- matching


def matched(a: Sequence[T], b: Sequence[T], key: Callable[[T], object]) -> Iterator[tuple]:
    """Pairs ``(x, y)`` of ``a`` and ``b`` in order, matched by ``key`` (difflib's longest
    matching blocks); an item of one side only comes as ``(x, None)`` or ``(None, y)``.

    Where unmatched runs of the same length face each other (an element whose id changed,
    an edited row), they are paired item by item.
    """
    from difflib import SequenceMatcher

    ka, kb = [key(x) for x in a], [key(y) for y in b]
    if ka == kb:
        yield from zip(a, b, strict=True)
        return
    matcher = SequenceMatcher(None, ka, kb, autojunk=False)
    for op, i1, i2, j1, j2 in matcher.get_opcodes():
        if op == "equal" or (op == "replace" and i2 - i1 == j2 - j1):
            yield from zip(a[i1:i2], b[j1:j2], strict=True)
            continue
        for x in a[i1:i2]:
            yield x, None
        for y in b[j1:j2]:
            yield None, y


# ----------------------------------------------------------------------------- SVG


def _local(tag: str) -> str:
    return tag.rpartition("}")[2]


def compare_svg(
    a: bytes, b: bytes, atol: float, names: tuple[str, str] = ("A", "B")
) -> Comparison:
    """Compare two SVG documents element by element (see the module docstring).

    Raises
    ------
    DataError
        Either is not well-formed XML (or refused for safety), naming it and the line.
    """
    from circlesub.io.readers.svg_xml import parse_svg_xml

    parsed = [parse_svg_xml(n, d, text=True) for n, d in zip(names, (a, b), strict=True)]
    lines = [_line_finder(data, p.starts) for data, p in zip((a, b), parsed, strict=True)]
    result = Comparison("svg", "elements")

    def where(x: Element | None, y: Element | None, name: str) -> str:
        la = lines[0](x) if x is not None else None
        lb = lines[1](y) if y is not None else None
        if la is not None and (lb is None or lb == la):
            return f"{name} (line {la})"
        if la is None:
            return f"{name} (line {lb} of {names[1]})"
        return f"{name} (line {la}; line {lb} of {names[1]})"

    def element(x: Element, y: Element, name: str) -> None:
        """Compare one matched pair (not its children)."""
        result.compared += 1
        issues: list[str] = []
        largest = 0.0
        if x.tag != y.tag:
            issues.append(f"<{_local(x.tag)}> in {names[0]}, <{_local(y.tag)}> in {names[1]}")
        else:
            for attr in sorted(set(x.attrib) | set(y.attrib), key=_local):
                issue, moved = _attribute(attr, x.get(attr), y.get(attr), atol, names)
                largest = max(largest, moved)
                if issue:
                    issues.append(issue)
            for part in ("text", "tail"):
                tx, ty = ((getattr(el, part) or "").strip() for el in (x, y))
                if tx != ty:
                    what = "text" if part == "text" else "text after it"
                    issues.append(
                        f"{what}: {quoted(tx)} in {names[0]}, {quoted(ty)} in {names[1]}"
                    )
        result.largest = max(result.largest, largest)
        if issues:
            result.differences.append(Difference(where(x, y, name), issues, largest))

    def alone(x: Element | None, y: Element | None, label: str) -> None:
        """An element (and what is below it) found in one file only."""
        result.compared += 1
        one, side = (x, 0) if x is not None else (y, 1)
        assert one is not None
        below = f" (with {_count(one)} below it)" if len(one) else ""
        result.differences.append(
            Difference(where(x, y, label), [f"only in {names[side]}{below}"])
        )

    # Depth first, in document order (no recursion: a deep drawing is no deep stack).
    root_a, root_b = parsed[0].root, parsed[1].root
    stack: list[tuple[Element | None, Element | None, str]] = [
        (root_a, root_b, _local(root_a.tag))
    ]
    while stack:
        x, y, name = stack.pop()
        if x is None or y is None:
            alone(x, y, name)
            continue
        element(x, y, name)
        if x.tag != y.tag:
            continue
        names_x, names_y = _child_names(x, name), _child_names(y, name)
        pairs = [
            (cx, cy, names_x[id(cx)] if cx is not None else names_y[id(cy)])
            for cx, cy in matched(list(x), list(y), _element_key)
        ]
        stack.extend(reversed(pairs))
    return result


def _count(el: Element) -> str:
    n = sum(1 for _ in el.iter()) - 1
    return f"{n} element{'s' if n != 1 else ''}"


def _element_key(el: Element) -> tuple[str, str | None]:
    return el.tag, el.get("id")


def _child_names(parent: Element, name: str) -> dict[int, str]:
    """Each child's name: ``path#id``, else ``PARENT > path[k]`` (k-th of its tag, from 1)."""
    seen: dict[str, int] = {}
    names: dict[int, str] = {}
    for child in parent:
        tag = _local(child.tag)
        seen[tag] = seen.get(tag, 0) + 1
        el_id = child.get("id")
        names[id(child)] = f"{tag}#{el_id}" if el_id else f"{name} > {tag}[{seen[tag]}]"
    return names


def _line_finder(data: bytes, starts: dict[int, tuple[int, int]]) -> Callable[[Element], int]:
    """The line (from 1) where an element's start tag is, counted only when asked."""
    newlines: list[int] = []

    def line(el: Element) -> int:
        import bisect

        if not newlines:
            newlines.extend(m.start() for m in re.finditer(b"\n", data))
            newlines.append(len(data))
        return bisect.bisect_right(newlines, starts[id(el)][0] - 1) + 1

    return line


def _attribute(
    attr: str, x: str | None, y: str | None, atol: float, names: tuple[str, str]
) -> tuple[str | None, float]:
    """What differs in one attribute (None: nothing beyond ``atol``), and its change."""
    label = _local(attr)
    if x is None or y is None:
        side = names[0] if y is None else names[1]
        return f"attribute {quoted(label)} only in {side}", 0.0
    if x == y:
        return None, 0.0
    if label not in GEOMETRY:
        return f"{label}: {quoted(x)} in {names[0]}, {quoted(y)} in {names[1]}", 0.0
    return _numbers_issue(label, x, y, atol, names)


def _numbers_issue(
    label: str, x: str, y: str, atol: float, names: tuple[str, str]
) -> tuple[str | None, float]:
    between_x, numbers_x = split_numbers(x)
    between_y, numbers_y = split_numbers(y)
    if len(numbers_x) != len(numbers_y):
        return (
            f"{label}: {len(numbers_x):,} numbers in {names[0]}, {len(numbers_y):,} in {names[1]}",
            0.0,
        )
    if between_x != between_y:
        k = next(i for i, (p, q) in enumerate(zip(between_x, between_y, strict=True)) if p != q)
        return (
            f"{label}: {quoted(between_x[k])} in {names[0]}, {quoted(between_y[k])} in "
            f"{names[1]} (after number {k} of {len(numbers_x):,})",
            0.0,
        )
    moved = compare_numbers(numbers_x, numbers_y)
    if moved.largest <= atol:
        return None, moved.largest
    return (
        f"{label}: largest change {_g(moved.largest)} (number {moved.at + 1:,} of "
        f"{len(numbers_x):,})",
        moved.largest,
    )


# ----------------------------------------------------------------------------- CSV


@dataclass(frozen=True)
class _Rows:
    """A run of consecutive CSV rows: its id (None without a ``polyline`` column)."""

    key: str | None
    first: int  # line number of its first row
    rows: list[list[str]]
    lines: list[int]


def _csv_rows(name: str, data: bytes) -> tuple[list[str], list[list[str]], list[int]]:
    import csv
    import io

    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise DataError(f"not UTF-8 text (byte {e.start})", name) from None
    reader = csv.reader(io.StringIO(text, newline=""))
    rows, lines = [], []
    try:
        for row in reader:
            if row:
                rows.append(row)
                lines.append(reader.line_num)
    except csv.Error as e:
        raise DataError(f"not CSV ({e})", f"{name}:{reader.line_num}") from None
    if not rows:
        return [], [], []
    return rows[0], rows[1:], lines[1:]


def _groups(header: list[str], rows: list[list[str]], lines: list[int]) -> list[_Rows]:
    column = header.index("polyline") if "polyline" in header else None
    groups: list[_Rows] = []
    for row, line in zip(rows, lines, strict=True):
        key = row[column] if column is not None and column < len(row) else None
        if column is not None and groups and groups[-1].key == key:
            groups[-1].rows.append(row)
            groups[-1].lines.append(line)
        else:
            groups.append(_Rows(key, line, [row], [line]))
    return groups


def compare_csv(
    a: bytes, b: bytes, atol: float, names: tuple[str, str] = ("A", "B")
) -> Comparison:
    """Compare two CSV files cell by cell, grouped by polyline (see the module docstring).

    Raises
    ------
    DataError
        Either is not UTF-8 or not CSV.
    """
    header_a, rows_a, lines_a = _csv_rows(names[0], a)
    header_b, rows_b, lines_b = _csv_rows(names[1], b)
    by_id = "polyline" in header_a
    result = Comparison("csv", "polylines" if by_id else "rows")
    if header_a != header_b:
        result.compared = 1
        result.differences.append(
            Difference(
                "header (line 1)",
                [
                    f"{quoted(','.join(header_a))} in {names[0]}, "
                    f"{quoted(','.join(header_b))} in {names[1]}"
                ],
            )
        )
        return result
    exact = [h in ID_COLUMNS for h in header_a]
    groups_a = _groups(header_a, rows_a, lines_a)
    groups_b = _groups(header_b, rows_b, lines_b)
    for ga, gb in matched(groups_a, groups_b, lambda g: g.key if by_id else None):
        result.compared += 1
        if ga is None or gb is None:
            one, side = (ga, 0) if ga is not None else (gb, 1)
            assert one is not None
            result.differences.append(
                Difference(_group_name(one, side, names), [f"only in {names[side]}"])
            )
            continue
        issues, largest = _compare_rows(ga, gb, header_a, exact, atol, names)
        result.largest = max(result.largest, largest)
        if issues:
            result.differences.append(Difference(_group_name(ga, 0, names), issues, largest))
    return result


def _group_name(group: _Rows, side: int, names: tuple[str, str]) -> str:
    last = group.lines[-1]
    span = f"line {group.first}" if last == group.first else f"lines {group.first}-{last}"
    of = f" of {names[1]}" if side == 1 else ""
    if group.key is None:
        return f"row (line {group.first}{of})"
    return f"polyline {quoted(group.key)} ({span}{of})"


def _compare_rows(
    ga: _Rows,
    gb: _Rows,
    header: list[str],
    exact: list[bool],
    atol: float,
    names: tuple[str, str],
) -> tuple[list[str], float]:
    issues: list[str] = []
    if len(ga.rows) != len(gb.rows):
        issues.append(f"{len(ga.rows):,} rows in {names[0]}, {len(gb.rows):,} in {names[1]}")
        return issues, 0.0
    largest, at = 0.0, ("", 0)
    for ra, rb, line in zip(ga.rows, gb.rows, ga.lines, strict=True):
        if len(ra) != len(rb):
            issues.append(f"line {line}: {len(ra)} cells in {names[0]}, {len(rb)} in {names[1]}")
            continue
        for k, (x, y) in enumerate(zip(ra, rb, strict=True)):
            if x == y:
                continue
            column = header[k] if k < len(header) else f"column {k + 1}"
            nx, ny = (None, None) if k < len(exact) and exact[k] else (_number(x), _number(y))
            if nx is None or ny is None:
                issues.append(
                    f"{column} (line {line}): {quoted(x)} in {names[0]}, {quoted(y)} in {names[1]}"
                )
                continue
            c = change(nx, ny)
            if c > largest:
                largest, at = c, (column, line)
    if largest > atol:
        issues.insert(0, f"largest change {_g(largest)} in {at[0]} (line {at[1]})")
    return issues, largest


# ----------------------------------------------------------------------------- JSON


@dataclass
class _Group:
    """What differs in one reported object: its issues, and its numbers' largest change."""

    where: str
    issues: list[str] = field(default_factory=list)
    largest: float = 0.0
    at: str = ""
    beyond: int = 0  # numbers changed by more than atol

    def moved(self, label: str, amount: float, atol: float) -> None:
        if amount > self.largest:
            self.largest, self.at = amount, label
        self.beyond += amount > atol

    def difference(self) -> Difference | None:
        issues = list(self.issues)
        if self.beyond:
            many = f", {self.beyond:,} numbers beyond --atol" if self.beyond > 1 else ""
            issues.insert(0, f"largest change {_g(self.largest)} at {self.at}{many}")
        return Difference(self.where, issues, self.largest) if issues else None


def compare_json(
    a: bytes, b: bytes, atol: float, names: tuple[str, str] = ("A", "B")
) -> Comparison:
    """Compare two JSON documents as trees (see the module docstring).

    Raises
    ------
    DataError
        Either is not JSON, naming it and the line.
    """
    trees = [_json(name, data) for name, data in zip(names, (a, b), strict=True)]
    groups: dict[str, _Group] = {}  # in the order met
    # (value in A, value in B, its path, (path, name) of the object it is reported in)
    stack: list[tuple[Any, Any, str, tuple[str, str] | None]] = [(trees[0], trees[1], "", None)]
    while stack:
        x, y, path, group = stack.pop()
        here = group[1] if group is not None else path or "(root)"
        entry = groups[here] if here in groups else _Group(here)  # kept once it has news
        label = (path[len(group[0]) :].lstrip(".") if group else path) or "(value)"
        if _is_number(x) and _is_number(y):
            entry.moved(label, change(float(x), float(y)), atol)
            groups.setdefault(here, entry)
        elif isinstance(x, dict) and isinstance(y, dict):
            later = []
            for key in list(x) + [k for k in y if k not in x]:
                if key not in y or key not in x:
                    side = names[0] if key not in y else names[1]
                    inside = f"{label}: " if label != "(value)" else ""
                    entry.issues.append(f"{inside}key {quoted(key)} only in {side}")
                    groups.setdefault(here, entry)
                else:
                    later.append((x[key], y[key], f"{path}.{key}" if path else key, group))
            stack.extend(reversed(later))
        elif isinstance(x, list) and isinstance(y, list):
            if len(x) != len(y):
                entry.issues.append(
                    f"{label}: {len(x):,} items in {names[0]}, {len(y):,} in {names[1]}"
                )
                groups.setdefault(here, entry)
                continue
            later = []
            for k, (p, q) in enumerate(zip(x, y, strict=True)):
                sub = f"{path}[{k}]"
                opens = group is None and isinstance(p, dict) and isinstance(q, dict)
                if opens:
                    name = _json_group(sub, p)
                    groups.setdefault(name, _Group(name))  # compared, news or not
                later.append((p, q, sub, (sub, name) if opens else group))
            stack.extend(reversed(later))
        elif type(x) is not type(y) or x != y:
            entry.issues.append(
                f"{label}: {_json_text(x)} in {names[0]}, {_json_text(y)} in {names[1]}"
            )
            groups.setdefault(here, entry)
    result = Comparison("json", "items", compared=len(groups))
    for entry in groups.values():
        result.largest = max(result.largest, entry.largest)
        difference = entry.difference()
        if difference is not None:
            result.differences.append(difference)
    return result


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _json_group(path: str, value: dict) -> str:
    name = value.get("id")
    return f"{path} (id {quoted(name)})" if isinstance(name, str) else path


def _json_text(value: Any) -> str:
    import json

    text = json.dumps(value)
    return quoted(text) if len(text) > 40 else text


def _json(name: str, data: bytes) -> Any:
    import json

    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise DataError(f"not UTF-8 text (byte {e.start})", name) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise DataError(f"not JSON ({e.msg} at column {e.colno})", f"{name}:{e.lineno}") from None
    except RecursionError:
        raise DataError("not JSON that can be read (nested too deeply)", name) from None


# ----------------------------------------------------------------------------- files


def format_of(name: str, data: bytes, fmt: str | None = None) -> str:
    """``fmt``, else the format of ``name``'s extension, else sniffed from ``data``."""
    if fmt is not None:
        return fmt
    import os

    ext = os.path.splitext(name)[1].lower()
    if ext in EXTENSIONS:
        return EXTENSIONS[ext]
    head = data.lstrip(b"\xef\xbb\xbf \t\r\n")[:1]
    return {b"<": "svg", b"{": "json", b"[": "json"}.get(head, "csv")


COMPARE = {"svg": compare_svg, "csv": compare_csv, "json": compare_json}


def compare(
    a: bytes,
    b: bytes,
    atol: float = 0.0,
    names: tuple[str, str] = ("A", "B"),
    fmt: str | None = None,
) -> Comparison:
    """Compare the two outputs ``a`` and ``b`` (named ``names``) within ``atol``.

    Raises
    ------
    ConfigError
        The two are of different formats.
    DataError
        Either cannot be read as its format.
    """
    formats = [format_of(n, d, fmt) for n, d in zip(names, (a, b), strict=True)]
    if formats[0] != formats[1]:
        raise ConfigError(
            f"{names[0]} is {formats[0].upper()} and {names[1]} is {formats[1].upper()}; "
            "give two files of one format (or --format)"
        )
    if not (atol >= 0 and math.isfinite(atol)):
        raise ConfigError("must be a finite number >= 0", "--atol")
    return COMPARE[formats[0]](a, b, atol, names)
