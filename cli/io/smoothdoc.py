"""Document-preserving SVG for ``circlesub smooth``: the input drawing, its strokes fitted.

SVG in, SVG out: the output is the input file byte for byte except the geometry of the
elements that were fitted, as :mod:`circlesub.io.svgdoc` does for ``refine`` (same walk,
same tag editing): the XML declaration, DOCTYPE, comments, ``<defs>`` (gradients,
filters, clip paths), ``<style>`` sheets and classes, ids, transforms, ``use``/``symbol``,
``display:none``, text and images are all kept.

What is fitted, one stroke per subpath:

- ``path``: every subpath (its ``d`` rewritten with all of them, in order, ``Z`` kept;
  a lone moveto written back as it was, absolute);
- ``polyline``/``polygon`` (open/closed): written as a ``<path>`` keeping its other
  attributes (a CSS selector ``polygon`` no longer matches it);
- kept as they are, being exact and smooth or straight already: ``circle``,
  ``ellipse``, ``rect`` (plain or rounded), ``line``, and a path or point list whose
  every subpath is at most one straight segment;
- untouched, as in ``refine``: ``clipPath``, ``mask``, ``marker``, ``pattern``,
  ``display:none``, other namespaces. Geometry in ``<defs>``/``<symbol>`` is fitted in
  place (every ``<use>`` of it shows the fitted shape).

**Coordinates.** The fit runs in document coordinates: the element's points mapped by
its CTM (its transform and its ancestors', not the root ``viewBox``), so ``--tolerance``
is in the units the user reads in an editor, whatever the transforms, as for CSV/JSON
output and the curvature CSV. The fitted cubics are mapped back through the inverse CTM
into the element's own user coordinates (an affine map sends a Bézier to the Bézier of
the mapped control points, exactly), so transforms, stroke widths and
``userSpaceOnUse`` paint servers stay valid; the decimals written are of document units
(more in user units that the CTM enlarges). An element whose CTM is singular (it draws
nothing of any area; no inverse) is kept as it is, with a warning.

**Curves are sampled** (``C S Q T A``), not read as the polyline of their end points:
smooth fits the drawn shape. Each segment is flattened with a chord error of at most
:data:`SAMPLING` x the stroke's tolerance in document units (the error bound of
:func:`circlesub.io.readers.svg_segments.flattened`, with the tolerance divided by the CTM's
largest stretch), far below T and no denser: the fit's cost grows with the points.
Straight segments give their end points.

The polyline ids are the element ids (``id#2`` for a second subpath), else
``polyline-<k>``; per-id settings of the config apply to them.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any
from xml.etree.ElementTree import Element

import numpy as np
from numpy.typing import NDArray

from circlesub.errors import DataError
from circlesub.io.readers.base import IdAllocator, Limits, ReadResult
from circlesub.io.readers.svg_segments import flattened
from circlesub.io.readers.svg_transform import TransformError, apply, parse_transform
from circlesub.io.svgdoc import (
    Shaped,
    drawn_shapes,
    exact,
    parse_document,
    path_segments,
    point_list,
    splice,
    tag_edits,
)
from circlesub.model import Document, Polyline
from circlesub.schemes import numerics

# Chord error of the sampled curves, as a fraction of the stroke's tolerance.
SAMPLING = 1 / 20
# Largest spacing of the points put along a straight segment, in tolerances: the fit
# tells a straight run by 12 point spacings within 30 T; an editor's long edge with
# its two end points alone would be bent into a curve through them.
LINE_SPACING = 2.0
# A drawn straight segment at least this long (in tolerances; the shortest straight
# run the fit makes a line) is an editor's edge, not a step of a pen trace: it always
# gets points along it (a fit through its two ends alone could bend it, within the
# tolerance but visibly: feather's link icon).
LONG_LINE = 30.0
_EYE = np.eye(3)
# A CTM whose smallest stretch is below this fraction of its largest counts as singular.
SINGULAR = 1e-12


@dataclass
class Fittable:
    """One element to fit: its tag, its CTM's inverse, and per subpath the index of its
    stroke in the document's polylines (None: a lone moveto, written back at ``start``,
    with its ``Z`` if it had one: a round cap draws it as a dot)."""

    shaped: Shaped
    inverse: NDArray[np.float64]
    digits: int  # more decimals where a user unit is longer than a document unit
    parts: list[tuple[int | None, tuple[float, float], bool]] = field(default_factory=list)


def _digits(stretch: float) -> int:
    """The decimals a user unit ``stretch`` document units long needs beyond the
    document's: the least ``k >= 0`` with ``10**k >= stretch`` (exact powers, no log)."""
    k = 0
    while 10**k < stretch and k < 400:  # int against float: compared exactly
        k += 1
    return k


@dataclass
class SmoothSource:
    """What :func:`write` needs: the input bytes and the elements that were fitted."""

    data: bytes
    elements: list[Fittable]


def read_strokes(
    source: str,
    data: bytes,
    *,
    tolerance_for: Callable[[str], float],
    limits: Limits,
) -> ReadResult:
    """The strokes of an SVG document, in document coordinates, curves sampled.

    ``tolerance_for(polyline_id)`` gives a stroke's tolerance (document units), to
    sample its curves to :data:`SAMPLING` of it. The document's ``origin`` is the
    :class:`SmoothSource` that :func:`write` needs.
    """
    parsed, canvas = parse_document(source, data, limits)
    polylines: list[Polyline] = []
    elements: list[Fittable] = []
    warnings: list[str] = []
    notes: list[str] = []
    alloc = IdAllocator()
    total = 0
    as_used = _as_used(parsed.root)
    # Per CTM (most elements share a few): its stretch and inverse, None where singular.
    mapped: dict[bytes, tuple[tuple[float, float], NDArray[np.float64] | None]] = {}
    with np.errstate(all="ignore"):
        shapes = drawn_shapes(source, parsed.root, parsed.starts, warnings, notes)
        for el, kind, el_id, where, shaped in shapes:
            shaped.ctm = as_used(el, shaped.ctm)
            subpaths: list[tuple[tuple[float, float], Any, bool]]
            if kind == "path":
                subpaths = [
                    (sub.start, sub.segments, sub.closed)
                    for sub in path_segments(el, where, limits, total, warnings)
                ]
            elif kind in ("polyline", "polygon"):
                pts = point_list(el, where, limits, total)
                first = (float(pts[0, 0]), float(pts[0, 1])) if len(pts) else (0.0, 0.0)
                subpaths = [(first, pts[1:], kind == "polygon")] if len(pts) else []
                shaped.to_path, shaped.removed = True, ("points",)
            else:
                continue  # circle, ellipse, rect, line: exact already
            if all(_drawn_points(s) < 3 for s in subpaths):
                continue  # nothing, or one straight segment each
            key = shaped.ctm.tobytes()
            if key not in mapped:
                mapped[key] = _stretch_and_inverse(shaped.ctm)
            stretch, inverse = mapped[key]
            if inverse is None:
                warnings.append(f"{where}: its transform is singular (draws no area); kept")
                continue
            item = Fittable(shaped, inverse, _digits(stretch[0]))
            for n, (start, segs, closed) in enumerate(subpaths, start=1):
                if not len(segs):
                    item.parts.append((None, start, closed))
                    continue
                base = None if el_id is None else (el_id if n == 1 else f"{el_id}#{n}")
                pid = alloc.take(base, len(polylines) + 1)
                here = where + (f" (subpath {n})" if n > 1 else "")
                tol = tolerance_for(pid) / stretch[0]  # in user units, at most
                user, lines = _points(start, segs, tol)
                if closed:  # the closing point is the start again; Z draws a line
                    while len(user) > 2 and (user[-1] == user[0]).all():
                        user, lines = user[:-1], lines[:-1]
                spacing = LINE_SPACING * tol
                long = _along_lines(user, lines, closed, spacing, LONG_LINE * tol)
                if long is not None:
                    user, lines = long
                points = apply(shaped.ctm, user)
                if not np.isfinite(points).all():
                    raise DataError(
                        "coordinates too large (not finite after curves and transforms)", here
                    )
                item.parts.append((len(polylines), start, closed))
                polylines.append(
                    Polyline(id=pid, points=points, closed=closed, where=here, group=shaped.group)
                )
                total += len(points)
            limits.check_points(total, source)
            elements.append(item)
    if not polylines:
        warnings.append(
            f"{source}: no strokes to fit (circles, ellipses, rects and lines are kept as "
            "they are): written unchanged"
        )
    document = Document(source=source, polylines=polylines, canvas=canvas)
    document.origin = SmoothSource(data, elements)
    return ReadResult(document, warnings, notes)


def _stretch_and_inverse(
    ctm: NDArray[np.float64],
) -> tuple[tuple[float, float], NDArray[np.float64] | None]:
    """A CTM's singular values, and its inverse (None: singular, it draws no area). The
    identity's is the identity, with the zeros ``+0.0`` that :func:`numerics.apply_affine`
    passes points through by (the adjugate's are ``-0.0``: the same points but for a
    zero's sign, which the writer drops)."""
    stretch = numerics.singular_values_2x2(ctm[:2, :2])
    if not stretch[1] > SINGULAR * stretch[0]:
        return stretch, None
    if np.array_equal(ctm, _EYE):
        return stretch, np.eye(3)
    return stretch, numerics.invert_affine(ctm)


def _drawn_points(subpath: tuple[Any, Any, bool]) -> int:
    """Points of a subpath as read (a curve counts as 3: it is sampled)."""
    _, segs, _ = subpath
    if isinstance(segs, np.ndarray):
        return 1 + len(segs)
    return 1 + len(segs) + sum(not s.straight for s in segs)


def _points(
    start: tuple[float, float], segs: Any, tolerance: float
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """A subpath's points in user coordinates (its start, then each segment's points
    after its start: a curve flattened to ``SAMPLING * tolerance``) and per edge whether
    it is a drawn straight segment."""
    first = np.array([start], dtype=np.float64)
    if isinstance(segs, np.ndarray):
        return np.vstack([first, segs]), np.ones(len(segs), dtype=bool)
    pieces = flattened(segs, SAMPLING * tolerance)
    lines = [np.full(len(p), s.straight) for s, p in zip(segs, pieces, strict=True)]
    return np.vstack([first, *pieces]), np.concatenate(lines)


def _along_lines(
    points: NDArray[np.float64],
    lines: NDArray[np.bool_],
    closed: bool,
    spacing: float,
    longer_than: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]] | None:
    """``points`` with points added evenly along each straight edge (``lines``; a
    closed subpath's closing line is one) at least ``longer_than`` long, so that no
    piece of it is longer than ``spacing``; and per new edge whether it is drawn
    straight. None when no edge gets a point."""
    ring = np.vstack([points, points[:1]]) if closed else points
    flags = np.append(lines, True) if closed else lines
    edges = np.diff(ring, axis=0)
    with np.errstate(over="ignore", invalid="ignore"):
        squared = edges[:, 0] * edges[:, 0] + edges[:, 1] * edges[:, 1]
    if squared.max(initial=0.0) < longer_than * longer_than * (1.0 - 1e-9):
        return None  # no edge as long (a margin far beyond hypot's rounding): most strokes
    length = numerics.hypot(*edges.T)
    count = np.where(flags & (length >= longer_than), np.ceil(length / spacing), 1)
    count = np.maximum(count, 1).astype(np.intp)
    if (count == 1).all():
        return None
    edge = np.repeat(np.arange(len(edges)), count)
    step = np.arange(len(edge)) - np.repeat(np.cumsum(count) - count, count)
    t = (step / np.repeat(count, count))[:, None]
    dense = np.vstack([ring[edge] + t * edges[edge], ring[-1:]])
    dense_lines = np.repeat(flags, count)
    return (dense[:-1], dense_lines[:-1]) if closed else (dense, dense_lines)


def write(origin: object, fits: list[Any], precision: int) -> bytes:
    """The input bytes with each fitted element's ``d`` holding its fitted subpaths, in
    its own user coordinates.

    ``fits`` holds per document polyline the segments of
    :func:`circlesub.schemes.smooth_stroke`, in document coordinates; ``precision``
    decimals are of document units (more in user units that a transform enlarges).
    """
    from circlesub.schemes import Arcs

    assert isinstance(origin, SmoothSource)
    edits: list[tuple[int, int, bytes]] = []
    for item in origin.elements:
        parts = []
        for stroke, start, closed in item.parts:
            if stroke is None:
                parts.append(f"M{exact(start)}" + (" Z" if closed else ""))
                continue
            segs = fits[stroke]
            digits = precision + item.digits
            if isinstance(segs, Arcs):
                parts.append(arc_path(segs, digits, item.inverse))
                continue
            ends = apply(item.inverse, np.vstack([segs.start, segs.controls.reshape(-1, 2)]))
            parts.append(path_data(ends[0], ends[1:], segs.straight, segs.closed, digits))
        edits.extend(tag_edits(origin.data, item.shaped, {"d": " ".join(parts)}))
    return splice(origin.data, edits)


def path_data(
    start: NDArray[np.float64],
    controls: NDArray[np.float64],
    straight: NDArray[np.bool_],
    closed: bool,
    precision: int,
) -> str:
    """``M x,y C x1,y1 x2,y2 x,y L x,y ... [Z]`` for one fitted stroke: ``controls`` are
    per segment its two control points and its end point, flattened ((3 S, 2) or (S, 3, 2))."""
    from circlesub.io.numfmt import format_fixed_list

    numbers = format_fixed_list(np.concatenate([start, controls.reshape(-1)]), precision)
    pairs = [f"{x},{y}" for x, y in zip(numbers[0::2], numbers[1::2], strict=True)]
    parts = [f"M {pairs[0]}"]
    for k, line in enumerate(straight.tolist()):
        a = 1 + 3 * k
        parts.append(f"L {pairs[a + 2]}" if line else f"C {' '.join(pairs[a : a + 3])}")
    if closed:
        parts.append("Z")
    return " ".join(parts)


def arc_path(arcs: Any, precision: int, inverse: NDArray[np.float64] | None = None) -> str:
    """``M x,y A rx,ry rot large sweep x,y L x,y ... [Z]`` for one stroke's arcs
    (:class:`circlesub.schemes.arcs.Arcs`, document coordinates), mapped by ``inverse``
    (the element's inverse CTM) into its user coordinates when given.

    An affine map sends a circle to an ellipse: with the map's linear part ``A`` (SVD
    ``A = U S V^T``), a circle of radius ``r`` becomes the ellipse of semi-axes
    ``r s1, r s2`` along ``U``'s columns, written as ``A``'s rotation in degrees; a
    reflection (``det A < 0``) flips the sweep. A similarity (the usual case) keeps
    circles circles, rotation 0.
    """
    from circlesub.io.writers import arc_path_data
    from circlesub.schemes import Arcs

    if inverse is None or np.array_equal(inverse, _EYE):
        return arc_path_data([arcs], precision)[0]
    linear = inverse[:2, :2]
    vertices = apply(inverse, arcs.vertices)
    big, small = numerics.singular_values_2x2(linear)
    det = float(linear[0, 0] * linear[1, 1] - linear[0, 1] * linear[1, 0])
    bulges = -arcs.bulges if det < 0 else arcs.bulges
    mapped = Arcs(vertices, bulges, arcs.closed)
    if big - small <= 1e-12 * big:  # a similarity: circles stay circles
        return arc_path_data([mapped], precision)[0]
    # The ellipse's major axis: U's first column, the eigenvector of A A^T for s1^2.
    aat = numerics.matmul(linear, linear.T)
    a, b, d = float(aat[0, 0]), float(aat[0, 1]), float(aat[1, 1])
    big2 = big * big
    axis = np.array([b, big2 - a]) if abs(b) > 0 or big2 - a != 0 else np.array([1.0, 0.0])
    if not np.any(axis):
        axis = np.array([big2 - d, b]) if np.any([big2 - d, b]) else np.array([1.0, 0.0])
    rotation = float(numerics.atan2_turns(axis[1], axis[0])) * 360.0
    radii = arcs.radii()
    return arc_path_data(
        [mapped], precision, radii=np.column_stack([radii * big, radii * small]),
        rotation=rotation,
    )[0]  # fmt: skip


_HREF = ("href", "{http://www.w3.org/1999/xlink}href")


def _as_used(root: Element) -> Callable[[Element, NDArray[np.float64]], NDArray[np.float64]]:
    """``(element, ctm) -> ctm`` as the element is drawn: a shape inside an element that
    a ``<use>`` draws (in ``<defs>``, a ``<symbol>``; uses within uses too) is drawn
    through the use's transform and ``x``/``y``, not where it is written, and so it is
    fitted: in the units the drawing shows it in, at the largest scale it is used at
    (flag-icons' Grenada draws a 1-unit star point at 52.8 times). Others keep ``ctm``."""
    parent: dict[int, Element] = {}
    placed: dict[int, NDArray[np.float64]] = {}  # element id -> the CTM of its parent
    uses: dict[str, list[tuple[Element, NDArray[np.float64]]]] = {}  # id -> its uses
    stack: list[tuple[Element, NDArray[np.float64]]] = [(root, np.eye(3))]
    while stack:
        el, ctm = stack.pop()
        own = ctm
        if el.get("transform"):
            with contextlib.suppress(TransformError):  # warned about where it is read
                own = numerics.affine(ctm, parse_transform(el.get("transform", "")))
        if el.tag.rpartition("}")[2] == "use":
            ref = next((v for v in (el.get(h) for h in _HREF) if v), "")
            if ref.startswith("#"):
                try:
                    x, y = float(el.get("x") or 0), float(el.get("y") or 0)
                except ValueError:
                    x = y = 0.0
                at = numerics.affine(own, np.array([[1, 0, x], [0, 1, y], [0, 0, 1.0]]))
                uses.setdefault(ref[1:], []).append((el, at))
        for child in el:
            parent[id(child)] = el
            placed[id(child)] = own
            stack.append((child, own))
    if not uses:
        return lambda el, ctm: ctm
    largest: dict[str, NDArray[np.float64] | None] = {}

    def used_at(ref: str) -> NDArray[np.float64] | None:
        """The CTM of the largest drawing of element ``ref`` (None: a use loop)."""
        if ref not in largest:
            largest[ref] = None  # while it is worked out: a use within itself is a loop
            drawn_at = [drawn(u, at, ref) for u, at in uses[ref]]
            best = [m for m in drawn_at if m is not None]
            if best:
                largest[ref] = max(best, key=lambda m: numerics.singular_values_2x2(m[:2, :2])[0])
        return largest[ref]

    def drawn(
        el: Element, ctm: NDArray[np.float64], inside: str | None = None
    ) -> NDArray[np.float64] | None:
        at: Element | None = el
        while at is not None:
            ref = at.get("id") or ""
            if ref in uses and ref != inside:  # ctm = placed[at] @ chain: drawn as use @ chain
                use = used_at(ref)
                if use is None:
                    return None
                return numerics.affine(
                    use, numerics.affine(numerics.invert_affine(placed[id(at)]), ctm)
                )
            at = parent.get(id(at))
        return ctm

    def as_drawn(el: Element, ctm: NDArray[np.float64]) -> NDArray[np.float64]:
        got = drawn(el, ctm)
        return ctm if got is None else got

    return as_drawn
