"""SVG input: every ``path``, ``polyline``, ``polygon``, ``rect`` and ``line`` -> polylines.

- XML is parsed by :func:`circlesub.io.readers.svg_xml.parse_svg_xml`: a DOCTYPE with a
  public id and plain-text entities are accepted, entity bombs, external and parameter
  entities refused before anything is expanded or read.
- ``path``: one polyline per subpath (ids ``id``, ``id#2``, ...); see
  :mod:`circlesub.io.readers.svg_path` for the commands and what becomes of curves.
  ``polygon`` and ``rect`` are closed, ``polyline`` and ``line`` open, a subpath closed
  when it ends in ``Z``. ``rect`` gives its 4 corners from ``(x, y)`` clockwise on screen;
  ``rx``/``ry`` (rounded corners) are ignored. Lengths may carry the absolute units
  ``px mm cm in pt pc`` (96 per inch); ``em``, ``%`` and the like are refused.
- Transforms of the element and all its ancestor groups are applied to the points (see
  :mod:`circlesub.io.readers.svg_transform`); the root's ``viewBox`` is not: it is kept, with
  ``width`` and ``height``, verbatim in :class:`circlesub.model.Canvas`.
- Style: the element's own ``stroke``, ``stroke-width``, ``stroke-opacity``,
  ``stroke-dasharray``, ``stroke-linecap``, ``stroke-linejoin``, ``fill``, ``opacity``,
  ``class`` and ``style`` attributes are kept verbatim; the inherited ones (``stroke*``
  and ``fill``) that the element does not set, by attribute or in its ``style``, are
  added from the nearest ancestor that does. A group's ``opacity`` and ``class`` are
  not carried (they do not inherit), nor are ``<style>`` sheets applied. Stroke widths
  are not scaled by transforms.
- Ids: the element's ``id``; ``polyline-<k>`` without one. ``where`` is
  ``file.svg: path#id``, or ``path[3]`` (the 3rd ``path`` read, in document order).
- Circles, ellipses and rounded rects: with ``flatten_curves``, their outlines sampled as
  the paths they are (a rect's corner radii are otherwise not read: its corners).
- Skipped: other drawable elements (``circle ellipse`` without ``flatten_curves``,
  ``text image use foreignObject`` and a nested ``svg``) with one warning per kind; the
  content of ``defs symbol clipPath mask pattern marker`` (not drawn by itself);
  elements of other namespaces (Inkscape's...); an element with nothing to draw (empty
  ``d`` or ``points``, zero-sized ``rect``), with a warning each.
"""

from __future__ import annotations

import math
import re
from xml.etree.ElementTree import Element

import numpy as np
from numpy.typing import NDArray

from circlesub.errors import DataError, cut, shown
from circlesub.io.readers.base import STYLE_KEYS, IdAllocator, Limits, ReadResult, finish
from circlesub.io.readers.svg_path import (
    NUMBER,
    PathError,
    TooMany,
    bad_path_data,
    drawn_part,
    number_array,
    parse_path,
)
from circlesub.io.readers.svg_segments import (
    FLATTEN_TOLERANCE,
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
from circlesub.io.readers.svg_xml import parse_svg_xml
from circlesub.model import Canvas, Polyline
from circlesub.schemes import numerics

SVG_NS = "http://www.w3.org/2000/svg"
SHAPES = ("path", "polyline", "polygon", "rect", "line")
GROUPS = frozenset({"g", "a", "switch"})
SKIPPED = frozenset({"circle", "ellipse", "text", "image", "use", "foreignObject", "svg"})
#: Read as the paths of their outlines with ``flatten_curves``.
OUTLINED = frozenset({"circle", "ellipse"})
INHERITED = STYLE_KEYS[:7]  # stroke* and fill inherit; opacity and class do not
# Absolute units in user units (CSS: 96 px to the inch).
UNITS = {"": 1.0, "px": 1.0, "mm": 96 / 25.4, "cm": 96 / 2.54, "in": 96.0, "pt": 4 / 3, "pc": 16.0}
_LENGTH = re.compile(rf"\s*({NUMBER})\s*(px|mm|cm|in|pt|pc)?\s*")

Shape = tuple[NDArray[np.float64], bool]


def read_svg(
    source: str, data: bytes, *, flatten_curves: bool = False, limits: Limits
) -> ReadResult:
    """Read SVG ``data`` (see the module docstring).

    Parameters
    ----------
    source : str
        The path as given, or ``"<stdin>"``.
    data : bytes
    flatten_curves : bool
        Sample curve segments of paths instead of keeping their end points.
    limits : Limits

    Returns
    -------
    ReadResult
        With a warning line per skipped kind of element and per empty element.
    """
    root = _parse_xml(source, data)
    ns, kind = _name(root)
    if kind != "svg" or ns not in ("", SVG_NS):
        raise DataError(f"not an SVG document (the root element is <{kind}>)", source)
    canvas = Canvas(root.get("width"), root.get("height"), root.get("viewBox"))

    with np.errstate(all="ignore"):  # overflow shows as non-finite points, refused below
        return _read(root, source, canvas, flatten_curves, limits)


def _read(
    root: Element, source: str, canvas: Canvas, flatten_curves: bool, limits: Limits
) -> ReadResult:
    """The walk over the elements of :func:`read_svg`."""
    polylines: list[Polyline] = []
    warnings: list[str] = []
    skipped: dict[str, int] = {}
    counts: dict[str, int] = {}
    alloc = IdAllocator()
    total = 0
    # Depth first in document order, without recursion (nesting depth is unbounded).
    stack: list[tuple[Element, NDArray[np.float64], dict[str, str], str | None]] = [
        (root, np.eye(3), {}, None)
    ]
    while stack:
        el, ctm, inherited, group = stack.pop()
        ns, kind = _name(el)
        if ns not in ("", SVG_NS):
            continue
        if el is not root:
            counts[kind] = counts.get(kind, 0) + 1
            outlined = flatten_curves and kind in OUTLINED
            if kind in SKIPPED and not outlined:
                skipped[kind] = skipped.get(kind, 0) + 1
                continue
            if kind not in GROUPS and kind not in SHAPES and not outlined:
                continue  # defs, symbol, metadata, ...: not drawn by themselves
        el_id = el.get("id") or None
        where = f"{kind}#{cut(shown(el_id))}" if el_id else f"{kind}[{counts.get(kind, 1)}]"
        if el.get("transform"):
            try:
                ctm = numerics.affine(ctm, parse_transform(el.get("transform", "")))
            except TransformLimit as e:
                raise DataError(str(e), f"{source}: {where}") from None
            except TransformError as e:
                warnings.append(ignored_transform(f"{source}: {where}", e))
        style, inherited = _style(el, inherited)
        if el is root or kind in GROUPS:
            group = group_name(el, kind) or group
            stack.extend((child, ctm, inherited, group) for child in reversed(el))
            continue

        try:  # stops as soon as the count passes the limit, before the rest is read
            shapes = _shape(
                el, kind, f"{source}: {where}", flatten_curves, limits.max_points - total, warnings
            )
        except TooMany as e:
            limits.check_points(total + e.count, source)
            raise AssertionError("TooMany within the limit") from None
        if not shapes:
            warnings.append(f"{source}: {where}: nothing to draw, skipped")
        for i, (points, closed) in enumerate(shapes, start=1):
            mapped = apply(ctm, points)
            here = f"{source}: {where}" + (f" (subpath {i})" if i > 1 else "")
            if not np.isfinite(mapped).all():
                raise DataError(
                    "coordinates too large (not finite after curves and transforms)", here
                )
            base = None if el_id is None else (el_id if i == 1 else f"{el_id}#{i}")
            polylines.append(
                Polyline(
                    id=alloc.take(base, len(polylines) + 1),
                    points=mapped,
                    closed=closed,
                    where=here,
                    style=dict(style),
                    group=group,
                )
            )
            total += len(mapped)
        limits.check_points(total, source)

    for kind, n in skipped.items():
        label = "nested svg" if kind == "svg" else kind
        warnings.append(
            f"{source}: skipped {n} {label} element{'s' if n > 1 else ''} "
            f"(only {', '.join(SHAPES[:-1])} and {SHAPES[-1]} are read)"
        )
    doc = finish(source, polylines, limits, empty=f"no polylines found ({', '.join(SHAPES)})")
    doc.canvas = canvas
    return ReadResult(doc, warnings)


INKSCAPE_LABEL = "{http://www.inkscape.org/namespaces/inkscape}label"


def group_name(el: Element, kind: str) -> str | None:
    """A ``<g>``'s name as a group (a DXF layer): its ``inkscape:label``, else its ``id``."""
    if kind != "g":
        return None
    return el.get(INKSCAPE_LABEL) or el.get("id") or None


def _parse_xml(source: str, data: bytes) -> Element:
    """The root element, parsed safely (:mod:`circlesub.io.readers.svg_xml`)."""
    return parse_svg_xml(source, data).root


def _one_line(text: str, size: int = 80) -> str:
    text = " ".join(text.split())
    return text if len(text) <= size else text[: size - 3] + "..."


def _name(el: Element) -> tuple[str, str]:
    """(namespace, local name) of an element."""
    tag = el.tag if isinstance(el.tag, str) else ""
    if tag.startswith("{"):
        ns, _, local = tag[1:].partition("}")
        return ns, local
    return "", tag


def _style(el: Element, inherited: dict[str, str]) -> tuple[dict[str, str], dict[str, str]]:
    """The style to carry for ``el``, and the inherited values for its children."""
    own = {k: v for k in STYLE_KEYS if (v := el.get(k)) is not None}
    decls = _declarations(own.get("style", ""))
    for p in INHERITED:
        if own.get(p, "").strip() == "inherit" and p in inherited:
            own[p] = inherited[p]
    down = dict(inherited)
    for p in INHERITED:
        value = decls.get(p, own.get(p))
        if value is not None and value.strip() != "inherit":
            down[p] = value
    merged = {p: v for p, v in inherited.items() if p not in own and p not in decls}
    merged.update(own)
    return {k: merged[k] for k in STYLE_KEYS if k in merged}, down


def _declarations(style: str) -> dict[str, str]:
    """``a: b; c: d`` -> ``{"a": "b", "c": "d"}`` (property names lowercased)."""
    out = {}
    for item in style.split(";"):
        name, sep, value = item.partition(":")
        if sep and name.strip():
            out[name.strip().lower()] = value.strip()
    return out


def _shape(
    el: Element, kind: str, where: str, flatten: bool, most: int, warnings: list[str]
) -> list[Shape]:
    """The untransformed point sets of one shape element, with whether each is closed;
    :class:`TooMany` past ``most`` points."""
    if flatten and kind in ("circle", "ellipse", "rect"):
        outline = _outline(el, kind, where)
        if outline is not None:
            return [(outline, True)]
    if kind in OUTLINED:
        return []
    if kind == "path":
        d = el.get("d", "")
        try:
            subpaths = parse_path(d, most=most)
        except PathError as e:  # drawn up to the command at fault, as browsers draw it
            warnings.append(bad_path_data(where, e))
            d = drawn_part(d, e)
            subpaths = parse_path(d, most=most)
        if flatten and _CURVES.search(d):
            return _flattened(d, most)
        return [(s.points, s.closed) for s in subpaths]
    if kind in ("polyline", "polygon"):
        try:
            values = number_array(el.get("points", ""), most=2 * most + 1)
        except TooMany as e:
            raise TooMany(e.count // 2) from None
        except PathError as e:
            raise DataError(f"bad points at character {e.position}: {e.message}", where) from None
        if len(values) % 2:
            raise DataError(f"points has an odd number of coordinates ({len(values)})", where)
        if not len(values):
            return []
        return [(values.reshape(-1, 2), kind == "polygon")]
    if kind == "rect":
        x, y = _length(el, "x", where), _length(el, "y", where)
        w, h = _length(el, "width", where), _length(el, "height", where)
        for name, v in (("width", w), ("height", h)):
            if v < 0:
                raise DataError(f"rect {name} is negative", where)
        if w == 0 or h == 0:
            return []
        corners = [(x, y), (x + w, y), (x + w, y + h), (x, y + h)]
        return [(np.array(corners, dtype=np.float64), True)]
    ends = [(_length(el, "x1", where), _length(el, "y1", where))]
    ends.append((_length(el, "x2", where), _length(el, "y2", where)))
    return [(np.array(ends, dtype=np.float64), False)]


_CURVES = re.compile("[CcSsQqTtAa]")


def _flattened(d: str, most: int) -> list[Shape]:
    """The subpaths of checked path data ``d``, curves sampled within
    ``FLATTEN_TOLERANCE`` of each subpath's size, as the document-preserving reader
    samples them; :class:`TooMany` past ``most`` points."""
    out: list[Shape] = []
    made = 0
    for sub in segments(d):
        if sub.segments:
            try:
                out.append((sampled(sub, most=most - made), sub.closed))
            except TooMany as e:
                raise TooMany(made + e.count) from None
            made += len(out[-1][0])
    return out


def _outline(el: Element, kind: str, where: str) -> NDArray[np.float64] | None:
    """A circle's, an ellipse's or a rounded rect's outline, sampled within
    ``FLATTEN_TOLERANCE`` of its size as the document-preserving reader samples it (a
    rect's radii, one given, are both, each at most half its side); None for a rect with
    square corners, or nothing to draw."""
    if kind == "rect":
        x, y = _length(el, "x", where), _length(el, "y", where)
        w, h = _length(el, "width", where), _length(el, "height", where)
        given = [el.get(k) not in (None, "auto") for k in ("rx", "ry")]
        rx = _length(el, "rx", where) if given[0] else None
        ry = _length(el, "ry", where) if given[1] else None
        rx, ry = (ry if rx is None else rx) or 0.0, (rx if ry is None else ry) or 0.0
        rx, ry = min(abs(rx), w / 2), min(abs(ry), h / 2)
        if w <= 0 or h <= 0 or rx == 0 or ry == 0:
            return None
        (sub,) = segments(rounded_rect_path(x, y, w, h, rx, ry))
        return sampled(sub, FLATTEN_TOLERANCE * math.sqrt(w * w + h * h))[:-1]  # no repeat
    cx, cy = _length(el, "cx", where), _length(el, "cy", where)
    if kind == "circle":
        rx = ry = _length(el, "r", where)
    else:
        rx, ry = _length(el, "rx", where), _length(el, "ry", where)
        rx, ry = rx or ry, ry or rx  # one given: both (SVG 2's auto)
    if rx <= 0 or ry <= 0:
        return None
    return ellipse_points(cx, cy, rx, ry, FLATTEN_TOLERANCE * 2 * math.sqrt(rx * rx + ry * ry))


def _length(el: Element, name: str, where: str) -> float:
    """A length attribute in user units (0 when absent)."""
    text = el.get(name)
    if text is None:
        return 0.0
    m = _LENGTH.fullmatch(text)
    if m is None:
        raise DataError(
            f"{name} {_one_line(text, 40)!r} is not a length "
            "(a number, optionally with px, mm, cm, in, pt or pc)",
            where,
        )
    value = float(m.group(1)) * UNITS[m.group(2) or ""]
    if not np.isfinite(value):
        raise DataError(f"{name} is not a finite number", where)
    return value
