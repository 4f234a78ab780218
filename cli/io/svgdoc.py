"""Document-preserving SVG: the input drawing with its straight-segment geometry refined.

When the input is SVG and the output SVG (and no figure is asked for: ``--comb``,
``--show-input``, ``--path-style cubic`` write today's one-path-per-polyline SVG), the
output is the input file itself, byte for byte, except the geometry attributes of the
elements that were refined. Everything else is as it was: the XML declaration,
DOCTYPE, comments, ``<defs>`` (gradients, markers, clip paths), ``<style>`` sheets and
classes, ``display:none``, text, images, ``use``/``symbol``, transforms, fill,
fill-rule and stroke, and SVG's default black fill.

What is refined, each in the element's OWN user coordinates (so transforms, stroke
widths, ``userSpaceOnUse`` gradients and clip paths stay valid with no rescaling):

- ``polyline``/``polygon``: the whole point list (``points`` rewritten);
- ``path``: each run of two or more consecutive straight segments (``L H V``, and the
  closing line of ``Z``) of each subpath, replaced by the refined points; a subpath
  made only of straight segments is refined whole (closed when it ends in ``Z``).
  Curve segments (``C S Q T A``) are written back exactly as they were, subpaths and
  their order kept: one ``<path>`` in, one ``<path>`` out, holes intact. Runs do not
  wrap around a subpath's start point (it stays a vertex of the drawing), and a run
  meets a kept curve with the scheme's end conditions, not the curve's tangent;
- ``rect`` (no ``rx``/``ry``): its four corners, closed; written as a ``<path>`` with
  the rect's other attributes (a CSS selector ``rect`` no longer matches it);
- kept as they are: ``line`` (one straight segment), ``circle``, ``ellipse``, a
  rounded ``rect``; with ``--flatten-curves`` curves, circles, ellipses and rounded
  rects (their true outline) are sampled to ``FLATTEN_TOLERANCE`` of the element's
  size and refined with the rest (written as ``<path>``);
- not refined: anything under ``display:none`` (attribute or ``style``), inside
  ``clipPath``, ``mask``, ``marker``, ``pattern`` (painting machinery, not drawing),
  and elements of other namespaces. Geometry in ``<defs>``/``<symbol>`` is refined in
  place, so every ``<use>`` of it shows the refined shape (uses stay references).

The curvature CSV is in document coordinates: the refined points mapped by the
element's transform and its ancestors' (not the root ``viewBox``), as a user reads
positions in an editor. The polyline ids are the element ids (``id#2`` for a second
run), else ``polyline-<k>``.

The input must be in an ASCII-compatible encoding (UTF-8, Latin-1, ...), as every
SVG editor writes; UTF-16 input is refused in this mode with a hint.
"""

from __future__ import annotations

import bisect
import itertools
import re
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from xml.etree.ElementTree import Element

import numpy as np
from numpy.typing import NDArray

from circlesub.errors import DataError
from circlesub.io.readers.base import IdAllocator, Limits, ReadResult
from circlesub.io.readers.svg_path import (
    PathError,
    TooMany,
    bad_path_data,
    drawn_part,
    number_array,
    parse_path,
)
from circlesub.io.readers.svg_reader import SVG_NS, _length, _name, _one_line, group_name
from circlesub.io.readers.svg_segments import (
    FLATTEN_TOLERANCE,
    SubpathSegments,
    ellipse_points,
    rounded_rect_path,
    sampled,
    segments,
)
from circlesub.io.readers.svg_transform import (
    TransformError,
    TransformLimit,
    apply,
    ignored_transform,
    parse_transform,
)
from circlesub.io.readers.svg_xml import Parsed, parse_svg_xml
from circlesub.model import Canvas, Document, Polyline, Refined
from circlesub.schemes import numerics

NOT_DRAWN = frozenset({"clipPath", "mask", "marker", "pattern", "text", "foreignObject"})
SHAPES = frozenset({"path", "polyline", "polygon", "rect", "line", "circle", "ellipse"})
_MARKER = re.compile(r"(?:^|;)\s*(marker-mid|marker)\s*:\s*([^;]*)", re.IGNORECASE)
_DISPLAY_NONE = re.compile(r"(?:^|;)\s*display\s*:\s*none\s*(?:;|$)", re.IGNORECASE)
_ATTR = re.compile(rb"""(\s+)([^\s=/>]+)(\s*=\s*)("[^"]*"|'[^']*')""")
_TAG = re.compile(rb"<([^\s/>]+)")
_TAIL = re.compile(rb"\s*(/?)>")


@dataclass
class Run:
    """One refined polyline: where it comes from and how to write it back.

    ``subpath`` is the index into the element's subpaths (paths), ``first``/``last``
    the segments it replaces (``last == len(segments)`` means through the ``Z`` line);
    ``whole`` is True when it is the subpath (or element) entire.
    """

    element: int  # index into SvgSource.elements
    points: NDArray[np.float64]
    closed: bool
    subpath: int = 0
    first: int = 0
    last: int = 0
    whole: bool = True
    sampled: bool = False  # from curves (--flatten-curves): written even if unrefined


@dataclass
class Shaped:
    """A shape element with runs: its tag offsets, kind, transform and subpaths."""

    kind: str
    start: int
    end: int
    ctm: NDArray[np.float64]
    subpaths: list[SubpathSegments] = field(default_factory=list)
    to_path: bool = False  # rect, circle, ellipse written as a <path>
    removed: tuple[str, ...] = ()  # attributes a <path> does not take
    group: str | None = None  # the nearest named <g> around it (Polyline.group)


@dataclass
class SvgSource:
    """What the preserve writer needs: the input bytes and where each polyline came from."""

    data: bytes
    elements: list[Shaped]
    runs: list[Run]  # one per Document polyline, in order


def read_preserving(
    source: str, data: bytes, *, flatten_curves: bool = False, limits: Limits
) -> ReadResult:
    """The straight runs of an SVG document as polylines in their elements' user coordinates.

    The document's ``origin`` is the :class:`SvgSource` that :func:`write` needs.
    """
    parsed, canvas = parse_document(source, data, limits)
    walk = _Walk(source, flatten_curves, limits)
    notes: list[str] = []
    with np.errstate(all="ignore"):
        for shape in drawn_shapes(source, parsed.root, parsed.starts, walk.warnings, notes):
            walk.shape(*shape)
    if not walk.polylines:
        walk.warnings.append(
            f"{source}: no straight segments to refine (curves, circles and ellipses are "
            "kept as they are; --flatten-curves refines them too): written unchanged"
        )
    document = Document(source=source, polylines=walk.polylines, canvas=canvas)
    document.origin = SvgSource(data, walk.elements, walk.runs)
    return ReadResult(document, walk.warnings, notes)


def parse_document(source: str, data: bytes, limits: Limits) -> tuple[Parsed, Canvas]:
    """The parsed input (with each element's byte offsets) and its canvas; refused when
    it cannot be kept byte for byte (UTF-16/32) or is not SVG."""
    limits.check_bytes(len(data), source)
    if data[:2] in (b"\xff\xfe", b"\xfe\xff") or data[:4] in (b"\0\0\xfe\xff", b"\xff\xfe\0\0"):
        raise DataError(
            "UTF-16/32 SVG cannot be kept as it is; save it as UTF-8, or write CSV/JSON",
            source,
        )
    parsed = parse_svg_xml(source, data)
    root = parsed.root
    ns, kind = _name(root)
    if kind != "svg" or ns not in ("", SVG_NS):
        raise DataError(f"not an SVG document (the root element is <{kind}>)", source)
    return parsed, Canvas(root.get("width"), root.get("height"), root.get("viewBox"))


def drawn_shapes(
    source: str,
    root: Element,
    starts: dict[int, tuple[int, int]],
    warnings: list[str],
    notes: list[str] | None = None,
) -> Iterator[tuple[Element, str, str | None, str, Shaped]]:
    """Every drawn shape element in document order: ``(element, kind, id, where, shaped)``.

    ``shaped`` holds its tag offsets and its CTM (its transform and its ancestors', a
    nested ``svg``'s ``x``/``y``; not the root ``viewBox``). Skipped with their content:
    :data:`NOT_DRAWN`, ``display:none``, other namespaces, and (with a warning appended
    to ``warnings``) a nested ``svg`` placed by a relative length. Skipped, with a note
    appended to ``notes``: a shape with vertex markers (``marker-mid``, or ``marker``,
    its own or inherited), which draws one at every vertex; refined or smoothed, its
    markers would move or multiply.
    """
    counts: dict[str, int] = {}
    stack: list[tuple[Element, NDArray[np.float64], bool, str | None]] = [
        (root, np.eye(3), False, None)
    ]
    while stack:
        el, ctm, marked, group = stack.pop()
        ns, kind = _name(el)
        if ns not in ("", SVG_NS):
            continue
        counts[kind] = counts.get(kind, 0) + 1
        el_id = el.get("id") or None
        where = f"{source}: " + (f"{kind}#{el_id}" if el_id else f"{kind}[{counts[kind]}]")
        if kind in NOT_DRAWN or _hidden(el):
            continue
        marked = _vertex_markers(el, marked)
        if kind in SHAPES and marked:
            if notes is not None:
                notes.append(f"{where}: has vertex markers (marker-mid), kept as it is")
            continue
        if el.get("transform"):
            try:
                ctm = numerics.affine(ctm, parse_transform(el.get("transform", "")))
            except TransformLimit as e:
                raise DataError(str(e), where) from None
            except TransformError as e:
                warnings.append(ignored_transform(where, e))
        if kind in SHAPES:
            start, end = starts[id(el)]
            yield el, kind, el_id, where, Shaped(kind, start, end, ctm, group=group)
            continue
        if kind == "svg" and el is not root:  # a nested viewport: its x, y only
            try:
                x, y = _length_or(el, "x", where), _length_or(el, "y", where)
            except _Kept as e:  # x="10%": where its content is drawn is not known here
                warnings.append(f"{e.args[0]}, with its content")
                continue
            ctm = numerics.affine(
                ctm, np.array([[1, 0, x], [0, 1, y], [0, 0, 1]], dtype=np.float64)
            )
        group = group_name(el, kind) or group
        stack.extend((child, ctm, marked, group) for child in reversed(el))


class _Walk:
    """The runs of each shape of :func:`read_preserving`."""

    def __init__(self, source: str, flatten: bool, limits: Limits) -> None:
        self.source = source
        self.flatten = flatten
        self.limits = limits
        self.polylines: list[Polyline] = []
        self.elements: list[Shaped] = []
        self.runs: list[Run] = []
        self.warnings: list[str] = []
        self.alloc = IdAllocator()
        self.total = 0

    def shape(self, el: Element, kind: str, el_id: str | None, where: str, shaped: Shaped) -> None:
        try:
            found = self._runs(el, kind, where, shaped)
        except _Kept as e:
            if e.args:
                self.warnings.append(str(e.args[0]))
            return
        if not found:
            return
        index = len(self.elements)
        self.elements.append(shaped)
        for n, (run, here) in enumerate(found, start=1):
            run.element = index
            mapped = apply(shaped.ctm, run.points)
            if not np.isfinite(mapped).all():
                raise DataError(
                    "coordinates too large (not finite after curves and transforms)", here
                )
            base = None if el_id is None else (el_id if n == 1 else f"{el_id}#{n}")
            self.polylines.append(
                Polyline(
                    id=self.alloc.take(base, len(self.polylines) + 1),
                    points=run.points,
                    closed=run.closed,
                    where=here,
                    group=shaped.group,
                )
            )
            self.runs.append(run)
            self.total += len(run.points)
        self.limits.check_points(self.total, self.source)

    def _runs(self, el: Element, kind: str, where: str, shaped: Shaped) -> list[tuple[Run, str]]:
        if kind == "path":
            shaped.subpaths = path_segments(el, where, self.limits, self.total, self.warnings)
            return self._path_runs(shaped, where)
        if kind in ("polyline", "polygon"):
            points = point_list(el, where, self.limits, self.total)
            closed = kind == "polygon"
            if len(points) < (2 if closed else 3):
                return []  # nothing, or one straight segment
            return [(Run(0, points, closed), where)]
        if kind == "line":
            return []
        shaped.to_path = True
        if kind == "rect":
            x, y = _length_or(el, "x", where), _length_or(el, "y", where)
            w, h = _length_or(el, "width", where), _length_or(el, "height", where)
            rx, ry = _radii(el, where, w, h)
            shaped.removed = ("x", "y", "width", "height", "rx", "ry")
            if w <= 0 or h <= 0:
                raise _Kept
            if rx == 0 or ry == 0:
                corners = [(x, y), (x + w, y), (x + w, y + h), (x, y + h)]
                return [(Run(0, np.array(corners, dtype=np.float64), True), where)]
            if not self.flatten:
                raise _Kept
            d = rounded_rect_path(x, y, w, h, rx, ry)
            tol = FLATTEN_TOLERANCE * float(numerics.hypot(w, h))
            points = sampled(segments(d)[0], tol)
            return [(Run(0, points[:-1], True, sampled=True), where)]
        if not self.flatten:
            raise _Kept
        cx, cy = _length_or(el, "cx", where), _length_or(el, "cy", where)
        if kind == "circle":
            rx = ry = _length_or(el, "r", where)
            shaped.removed = ("cx", "cy", "r")
        else:
            rx, ry = _radii(el, where, np.inf, np.inf, auto=False)
            shaped.removed = ("cx", "cy", "rx", "ry")
        if rx <= 0 or ry <= 0:
            raise _Kept
        tol = FLATTEN_TOLERANCE * 2 * float(numerics.hypot(rx, ry))
        return [(Run(0, ellipse_points(cx, cy, rx, ry, tol), True, sampled=True), where)]

    def _path_runs(self, shaped: Shaped, where: str) -> list[tuple[Run, str]]:
        found: list[tuple[Run, str]] = []
        for i, sub in enumerate(shaped.subpaths):
            here = where + (f" (subpath {i + 1})" if i else "")
            segs = sub.segments
            if self.flatten and not all(s.straight for s in segs):
                points = sampled(sub)
                if sub.closed or len(points) >= 3:
                    run = Run(0, points, sub.closed, i, 0, len(segs), True, sampled=True)
                    found.append((run, here))
                continue
            if all(s.straight for s in segs):
                points = np.array([sub.start, *(s.end for s in segs)], dtype=np.float64)
                if sub.closed or len(points) >= 3:
                    found.append((Run(0, points, sub.closed, i, 0, len(segs), True), here))
                continue
            # Runs of straight segments between curves; the Z line is the last segment.
            straight = [s.straight for s in segs]
            if sub.closed and segs[-1].end != sub.start:
                straight.append(True)
            k = 0
            while k < len(straight):
                if not straight[k]:
                    k += 1
                    continue
                j = k
                while j < len(straight) and straight[j]:
                    j += 1
                if j - k >= 2:
                    ends = [segs[m].end if m < len(segs) else sub.start for m in range(k, j)]
                    points = np.array([segs[k].start, *ends], dtype=np.float64)
                    found.append((Run(0, points, False, i, k, j, False), here))
                k = j
        return found


def path_segments(
    el: Element, where: str, limits: Limits, total: int, warnings: list[str]
) -> list[SubpathSegments]:
    """The subpaths of a ``path`` element's ``d``, checked; data with an error is drawn
    up to the command at fault, as browsers draw it, with a warning in ``warnings``.

    Refused (:meth:`Limits.check_points`) as soon as its points and the document's
    ``total`` so far pass ``limits.max_points``, before the rest of ``d`` is read and
    before any segment is made (a segment takes some 500 bytes, issue 25).
    """
    d = el.get("d", "")
    try:
        try:
            parse_path(d, most=limits.max_points - total)  # the checks and their messages
        except PathError as e:
            warnings.append(bad_path_data(where, e))
            d = drawn_part(d, e)
            parse_path(d, most=limits.max_points - total)
    except TooMany as e:
        limits.check_points(total + e.count, where)
        raise AssertionError("TooMany within the limit") from None
    return segments(d)


def point_list(el: Element, where: str, limits: Limits, total: int) -> NDArray[np.float64]:
    """The ``points`` of a ``polyline``/``polygon`` element as an (n, 2) array, checked;
    refused as soon as they and ``total`` pass ``limits.max_points``, as paths are."""
    try:
        values = number_array(el.get("points", ""), most=2 * (limits.max_points - total) + 1)
    except TooMany as e:
        limits.check_points(total + e.count // 2, where)
        raise AssertionError("TooMany within the limit") from None
    except PathError as e:
        raise DataError(f"bad points at character {e.position}: {e.message}", where) from None
    if len(values) % 2:
        raise DataError(f"points has an odd number of coordinates ({len(values)})", where)
    return values.reshape(-1, 2)


class _Kept(Exception):
    """The element is kept as it is (a curve, or nothing to draw)."""


def _vertex_markers(el: Element, inherited: bool) -> bool:
    """Whether ``el`` draws markers at its vertices: its ``marker-mid`` (or ``marker``)
    by attribute or in its ``style``, else its parent's (markers are inherited)."""
    value = el.get("marker-mid")
    for name, declared in _MARKER.findall(el.get("style", "")):
        if name.lower() == "marker-mid" or value is None:
            value = declared
    if value is None:
        return inherited
    return value.strip().lower() not in ("", "none")


def _hidden(el: Element) -> bool:
    return el.get("display", "").strip() == "none" or bool(
        _DISPLAY_NONE.search(el.get("style", ""))
    )


def _length_or(el: Element, name: str, where: str) -> float:
    """A length in user units; a relative unit (``%``, ``em``) keeps the element as it is."""
    try:
        return _length(el, name, where)
    except DataError:
        raise _Kept(
            f"{where}: {name} {_one_line(el.get(name, ''), 40)!r} is not an absolute "
            "length; kept as it is"
        ) from None


def _radii(el: Element, where: str, w: float, h: float, auto: bool = True) -> tuple[float, float]:
    """``rx``/``ry`` of a rect (one given: both; clamped to half the sides) or an ellipse."""
    rx = _length_or(el, "rx", where) if el.get("rx") not in (None, "auto") else None
    ry = _length_or(el, "ry", where) if el.get("ry") not in (None, "auto") else None
    if auto:
        rx = ry if rx is None else rx
        ry = rx if ry is None else ry
    rx, ry = rx or 0.0, ry or 0.0
    return min(abs(rx), w / 2), min(abs(ry), h / 2)


# ----------------------------------------------------------------------------- write


def write(origin: object, refined: Refined, precision: int) -> bytes:
    """The input bytes with each refined element's geometry replaced.

    ``refined`` holds, per run (document polyline), its refined points in the element's
    user coordinates (a closed run without its repeated first point).
    """
    assert isinstance(origin, SvgSource)
    offsets = refined.offsets.tolist()
    refined_points = [refined.points[a:b, :2] for a, b in itertools.pairwise(offsets)]
    texts = _Texts(refined.points, offsets, precision)
    by_element: dict[int, list[int]] = {}
    for k, run in enumerate(origin.runs):
        if run.sampled or not _unchanged(run.points, refined_points[k]):  # e.g. too short
            by_element.setdefault(run.element, []).append(k)
    data = origin.data
    edits: list[tuple[int, int, bytes]] = []
    for index, ks in by_element.items():
        shaped = origin.elements[index]
        runs = [(origin.runs[k], refined_points[k], texts[k]) for k in ks]
        if shaped.kind in ("polyline", "polygon"):
            new = {"points": " ".join(runs[0][2])}
        elif shaped.kind == "path":
            new = {"d": _path_text(shaped, runs)}
        else:
            nums = runs[0][2]
            new = {"d": f"M{nums[0]} L" + " ".join(nums[1:]) + " Z"}
        edits.extend(tag_edits(data, shaped, new))
        notes = [refined.notes[k] for k in ks if k < len(refined.notes) and refined.notes[k]]
        if notes:
            edits.append((shaped.start, shaped.start, _comments(data, shaped.start, notes)))
    return splice(data, edits)


def splice(data: bytes, edits: list[tuple[int, int, bytes]]) -> bytes:
    """``data`` with each ``(lo, hi, text)`` edit's byte range replaced (ranges disjoint)."""
    out, at = [], 0
    for lo, hi, text in sorted(edits):
        out.append(data[at:lo])
        out.append(text)
        at = hi
    out.append(data[at:])
    return b"".join(out)


def _unchanged(given: NDArray[np.float64], out: NDArray[np.float64]) -> bool:
    return bool(
        len(out) <= len(given) and np.array_equal(given[: len(out)], out) and len(out) < 3
    ) or bool(np.array_equal(given, out))


def tag_edits(data: bytes, shaped: Shaped, new: dict[str, str]) -> list[tuple[int, int, bytes]]:
    """Edits of one element: its start tag rewritten, its end tag renamed if need be."""
    tag = _TAG.match(data, shaped.start)
    if tag is None:  # pragma: no cover - expat gave the offset of a start tag
        raise DataError("cannot find the element in the input again")
    qname = tag.group(1)
    prefix = qname.rpartition(b":")[0]
    name = (prefix + b":" if prefix else b"") + b"path" if shaped.to_path else qname
    parts = [b"<" + name]
    at = tag.end()
    pending = {k.encode(): _quoted(v) for k, v in new.items()}
    removed = {r.encode() for r in shaped.removed}
    if shaped.to_path:  # a stray d on a polygon (Sodipodi's stars) is not drawn: replaced
        removed.add(b"d")
    while (m := _ATTR.match(data, at)) is not None:
        at = m.end()
        key = m.group(2)
        if key in pending:
            parts.append(m.group(1) + key + m.group(3) + pending.pop(key))
        elif key in removed:
            if pending:  # the path data where the first geometry attribute was
                parts.extend(m.group(1) + k + b"=" + v for k, v in pending.items())
                pending.clear()
        else:
            parts.append(m.group(0))
    parts.extend(b" " + k + b"=" + v for k, v in pending.items())
    tail = _TAIL.match(data, at)
    if tail is None:  # pragma: no cover - a start tag ends in > or />
        raise DataError("cannot find the end of an element's start tag")
    parts.append(tail.group(0))
    edits = [(shaped.start, tail.end(), b"".join(parts))]
    if shaped.to_path and not tail.group(1) and data.startswith(b"</" + qname, shaped.end):
        edits.append((shaped.end, shaped.end + 2 + len(qname), b"</" + name))
    return edits


def _comments(data: bytes, at: int, notes: list[str]) -> bytes:
    """XML comments before the element at ``at``, each on a line at its indentation."""
    line = data.rfind(b"\n", 0, at) + 1
    indent = data[line:at] if not data[line:at].strip() else b""
    text = [b"<!-- " + _comment(n).encode() + b" -->" for n in notes]
    return b"".join(t + (b"\n" + indent if indent or line else b" ") for t in text)


def _comment(note: str) -> str:
    while "--" in note:  # not allowed inside a comment
        note = note.replace("--", "- -")
    return note


def _quoted(text: str) -> bytes:
    return (
        b'"'
        + text.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;").encode()
        + b'"'
    )


class _Texts:
    """The formatted points of each run, ``texts[k]``, formatted in bulk a window of
    runs at a time (of :data:`TEXT_WINDOW` points or more), in increasing ``k``: the
    points' texts of the whole output at once took some 150 bytes per point (issue 25).
    """

    def __init__(self, points: NDArray[np.float64], offsets: list[int], precision: int) -> None:
        self.points, self.offsets, self.precision = points, offsets, precision
        self.first = 0  # the window's first run
        self.window: list[list[str]] = []

    def __getitem__(self, k: int) -> list[str]:
        if not self.first <= k < self.first + len(self.window):
            offsets = self.offsets
            end = bisect.bisect_left(offsets, offsets[k] + TEXT_WINDOW, lo=k + 1)
            end = min(max(end, k + 1), len(offsets) - 1)
            formatted = _numbers(self.points[offsets[k] : offsets[end], :2], self.precision)
            base = offsets[k]
            self.window = [
                formatted[a - base : b - base] for a, b in itertools.pairwise(offsets[k : end + 1])
            ]
            self.first = k
        return self.window[k - self.first]


#: Points formatted together by :class:`_Texts`.
TEXT_WINDOW = 1 << 16


def _numbers(points: NDArray[np.float64], precision: int) -> list[str]:
    from circlesub.io.numfmt import format_fixed_list

    xs = format_fixed_list(points[:, 0], precision)
    ys = format_fixed_list(points[:, 1], precision)
    return [f"{x},{y}" for x, y in zip(xs, ys, strict=True)]


def exact(p: tuple[float, float]) -> str:
    """A point that joins kept segments, in the shortest text that reads back exactly."""
    return f"{_short(p[0])},{_short(p[1])}"


def _short(x: float) -> str:
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def _path_text(shaped: Shaped, runs: list[tuple[Run, NDArray[np.float64], list[str]]]) -> str:
    """The path data with each run replaced (its points and their text) and every other
    segment as written."""
    per_subpath: dict[int, list[tuple[Run, NDArray[np.float64], list[str]]]] = {}
    for item in runs:
        per_subpath.setdefault(item[0].subpath, []).append(item)
    out: list[str] = []
    drift = False  # the current point differs from the input's: write the next moveto absolute
    for i, sub in enumerate(shaped.subpaths):
        mine = per_subpath.get(i, [])
        if mine and mine[0][0].whole:
            run, pts, nums = mine[0]
            if sub.closed:
                kept = bool((pts[0] == np.array(sub.start)).all())  # interpolating schemes
                out.append(f"M{exact(sub.start) if kept else nums[0]}")
                if len(nums) > 1:
                    out.append("L" + " ".join(nums[1:]))
                out.append(sub.close)
                drift = not kept
            else:
                out.append(f"M{exact(sub.start)}")
                if len(nums) > 2:
                    out.append("L" + " ".join(nums[1:-1]))
                out.append(f"L{exact(sub.segments[-1].end)}")
                drift = False
            continue
        if drift or not sub.move:
            out.append(f"M{exact(sub.start)}")
        else:
            out.append(sub.move)
        drift = False
        spans = {item[0].first: item for item in mine}
        k = 0
        n = len(sub.segments)
        while k < n:
            if k in spans:
                run, _, nums = spans[k]
                inner = nums[1:-1]
                if inner:
                    out.append("L" + " ".join(inner))
                if run.last > n:  # through the Z line: Z draws the last chord
                    k = n
                    break
                out.append(f"L{exact(sub.segments[run.last - 1].end)}")
                k = run.last
                continue
            seg = sub.segments[k]
            out.append(seg.source())
            k += 1
        if sub.closed:
            out.append(sub.close)
    return " ".join(out)


def in_document(
    origin: object, refined: Refined
) -> tuple[Refined, NDArray[np.float64], NDArray[np.float64]]:
    """``refined`` mapped to document coordinates, with its arc length and curvature there."""
    from circlesub.schemes import Batch, arc_length_and_curvature

    assert isinstance(origin, SvgSource)
    points = np.array(refined.points, dtype=np.float64)
    offsets = refined.offsets.tolist()
    for run, a, b in zip(origin.runs, offsets[:-1], offsets[1:], strict=True):
        points[a:b, :2] = apply(origin.elements[run.element].ctm, points[a:b, :2])
    batch = Batch(points, refined.offsets, refined.closed)
    return replace(refined, batch=batch), *arc_length_and_curvature(batch)
