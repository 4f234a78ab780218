"""Path data as segments with their source text, for the document-preserving SVG mode.

:func:`segments` reads ``d`` (already checked by :func:`circlesub.io.readers.svg_path.parse_path`,
so it assumes valid data) into :class:`SubpathSegments`: per subpath its start, its segments
in order and whether ``Z`` closed it. Each :class:`Segment` keeps its command letter and
number text as written, so that a segment that is not refined is written back exactly,
and its absolute geometry, for :func:`flattened` (curves sampled to a tolerance) and for the
straight runs (``L H V`` and the closing line of ``Z``) that the preserve mode refines.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from circlesub.io.readers.svg_path import NUMBER, TooMany, arc_centre
from circlesub.schemes import numerics

_NUMBER = re.compile(NUMBER)
_COMMAND = re.compile(r"([MmLlHhVvCcSsQqTtAaZz])")
_SEP = r"[\s,]*+"
_ARC = re.compile(
    rf"{_SEP}({NUMBER}){_SEP}({NUMBER}){_SEP}({NUMBER}){_SEP}([01]){_SEP}([01])"
    rf"{_SEP}({NUMBER}){_SEP}({NUMBER})"
)
_ARITY = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7}
# Most chords one curve segment is flattened into.
MAX_CHORDS = 256

Point = tuple[float, float]


@dataclass
class Segment:
    """One drawing segment.

    Attributes
    ----------
    kind : {"L", "C", "Q", "A"}
        ``L`` for ``L H V`` (straight); ``C`` for ``C S``, ``Q`` for ``Q T`` (with the
        reflected control point made explicit), ``A`` for arcs.
    letter : str
        The command as written (``h``, ``S``, ...), to write the segment back.
    text : str
        Its numbers as written.
    start, end : (float, float)
        Absolute end points.
    controls : tuple of float
        Absolute control points (``C``: 4 numbers, ``Q``: 2) or the arc's
        ``rx ry rotation large sweep`` (``A``).
    """

    kind: str
    letter: str
    text: str
    start: Point
    end: Point
    controls: tuple[float, ...] = ()

    @property
    def straight(self) -> bool:
        return self.kind == "L" or (
            self.kind == "A" and (self.controls[0] == 0 or self.controls[1] == 0)
        )

    def source(self) -> str:
        return f"{self.letter}{self.text}"


@dataclass
class SubpathSegments:
    """One subpath: its moveto (as written), segments, and whether ``Z`` closed it."""

    start: Point
    move: str  # "M10,20" as written; "" for a subpath drawn after Z without a moveto
    segments: list[Segment] = field(default_factory=list)
    closed: bool = False
    close: str = ""  # the Z letter as written


#: Sampled outlines (circles, ellipses, rounded rects) and flattened curves: every chord
#: within this share of the shape's size (its box's diagonal) of the outline.
FLATTEN_TOLERANCE = 1e-3


def rounded_rect_path(x: float, y: float, w: float, h: float, rx: float, ry: float) -> str:
    """The path data of a rect with corner radii ``rx``, ``ry`` (SVG's own construction
    of its outline: clockwise on screen from the top edge's start)."""
    return (
        f"M{x + rx!r},{y!r} H{x + w - rx!r} A{rx!r},{ry!r} 0 0 1 {x + w!r},{y + ry!r} "
        f"V{y + h - ry!r} A{rx!r},{ry!r} 0 0 1 {x + w - rx!r},{y + h!r} H{x + rx!r} "
        f"A{rx!r},{ry!r} 0 0 1 {x!r},{y + h - ry!r} V{y + ry!r} "
        f"A{rx!r},{ry!r} 0 0 1 {x + rx!r},{y!r} Z"
    )


def segments(d: str) -> list[SubpathSegments]:
    """The subpaths of valid path data ``d``, every moveto kept (even a lone one)."""
    pieces = _COMMAND.split(d)
    out: list[SubpathSegments] = []
    cur: SubpathSegments | None = None
    cx = cy = sx = sy = 0.0
    last_ctrl: Point | None = None
    last_kind = ""
    for i in range(1, len(pieces), 2):
        cmd, args = pieces[i], pieces[i + 1]
        up = cmd.upper()
        rel = cmd != up
        if up == "Z":
            if cur is not None:
                cur.closed, cur.close = True, cmd
            cx, cy = sx, sy
            cur = None
            last_kind = ""
            continue
        if up == "A":
            items = [
                (m.group(0).strip(" \t\r\n\f,"), [float(g) for g in m.groups()])
                for m in _ARC.finditer(args)
            ]
        else:
            spans = [(m.start(), m.end(), float(m.group(0))) for m in _NUMBER.finditer(args)]
            n = _ARITY[up]
            items = [
                (args[spans[j][0] : spans[j + n - 1][1]], [v for _, _, v in spans[j : j + n]])
                for j in range(0, len(spans), n)
            ]
        letter = cmd
        if up == "M":
            text, v = items[0]
            x, y = (v[0] + cx, v[1] + cy) if rel else (v[0], v[1])
            cx, cy = sx, sy = x, y
            cur = SubpathSegments((x, y), f"{cmd}{text}")
            out.append(cur)
            items = items[1:]
            up, letter = "L", "l" if rel else "L"
            last_kind = ""
        if cur is None:  # drawing after Z: a new subpath from the start point
            cur = SubpathSegments((sx, sy), "")
            out.append(cur)
        for text, v in items:
            p0 = (cx, cy)
            if up in "LT" or up == "H" or up == "V":
                if up == "H":
                    x, y = (v[0] + cx if rel else v[0]), cy
                elif up == "V":
                    x, y = cx, (v[0] + cy if rel else v[0])
                else:
                    x, y = (v[0] + cx, v[1] + cy) if rel else (v[0], v[1])
                if up == "T":
                    c1 = (
                        (2 * cx - last_ctrl[0], 2 * cy - last_ctrl[1])
                        if last_kind == "Q" and last_ctrl is not None
                        else p0
                    )
                    cur.segments.append(Segment("Q", letter, text, p0, (x, y), c1))
                    last_ctrl, last_kind = c1, "Q"
                else:
                    cur.segments.append(Segment("L", letter, text, p0, (x, y)))
                    last_kind = ""
            elif up == "A":
                x, y = (v[5] + cx, v[6] + cy) if rel else (v[5], v[6])
                cur.segments.append(Segment("A", letter, text, p0, (x, y), tuple(v[:5])))
                last_kind = ""
            else:
                w = [c + (cy if k % 2 else cx) for k, c in enumerate(v)] if rel else list(v)
                if up in "ST":
                    same = "C" if up == "S" else "Q"
                    c1 = (
                        (2 * cx - last_ctrl[0], 2 * cy - last_ctrl[1])
                        if last_kind == same and last_ctrl is not None
                        else p0
                    )
                    w = [*c1, *w]
                x, y = w[-2], w[-1]
                if up in "CS":
                    cur.segments.append(Segment("C", letter, text, p0, (x, y), tuple(w[:4])))
                    last_ctrl, last_kind = (w[2], w[3]), "C"
                else:
                    cur.segments.append(Segment("Q", letter, text, p0, (x, y), tuple(w[:2])))
                    last_ctrl, last_kind = (w[0], w[1]), "Q"
            cx, cy = x, y
    return out


def flattened(
    segs: Sequence[Segment], tolerance: float, most: int | None = None
) -> list[NDArray[np.float64]]:
    """Each segment's points after its start, its end point exactly last, within
    ``tolerance``; the Béziers all at once. :class:`TooMany` (with the count) before
    they are made when there would be more than ``most``.

    Béziers: ``n`` equal steps in the parameter with ``n^2 >= max|B''| / (8 tol)`` (the
    chord error bound of a C2 curve, e.g. Lane & Riesenfeld 1980; ``|B''|`` at most
    ``d (d - 1)`` times the largest second difference of the control points of a
    degree ``d`` curve); arcs: equal angles with sagitta ``r (1 - cos(step / 2)) <= tol``
    (angles in turns); lines: their end points.
    """
    out: list[NDArray[np.float64]] = [
        np.array([seg.end], dtype=np.float64) if seg.kind == "L" or seg.straight else _NONE
        for seg in segs
    ]
    for k, seg in enumerate(segs):
        if seg.kind == "A" and not seg.straight:
            out[k] = _arc_points(seg, tolerance)
    curves = []
    for degree, kind in ((3, "C"), (2, "Q")):
        at = [k for k, seg in enumerate(segs) if seg.kind == kind]
        if at:
            ctrl = np.array(
                [[segs[k].start, *zip(segs[k].controls[::2], segs[k].controls[1::2],
                                      strict=True), segs[k].end] for k in at],
                dtype=np.float64,
            )  # fmt: skip
            second = np.diff(ctrl, 2, axis=1)  # control polygon second differences
            bound = degree * (degree - 1) * numerics.hypot(second[..., 0], second[..., 1])
            curves.append((at, ctrl, _chord_counts(bound.max(axis=1), tolerance)))
    if most is not None:
        made = sum(len(p) for p in out) + sum(int(n.sum()) for _, _, n in curves)
        if made > most:
            raise TooMany(made)
    for at, ctrl, n in curves:
        inner = n - 1
        owner = np.repeat(np.arange(len(at)), inner)
        step = np.arange(len(owner)) - np.repeat(np.cumsum(inner) - inner, inner) + 1
        t = (step / n[owner])[:, None]
        u = 1 - t
        if ctrl.shape[1] == 4:
            w = np.hstack([u * u * u, 3 * t * u * u, 3 * t * t * u, t * t * t])
        else:
            w = np.hstack([u * u, 2 * t * u, t * t])
        pts = w[:, :1] * ctrl[owner, 0]
        for c in range(1, ctrl.shape[1]):  # summed in index order
            pts = pts + w[:, c : c + 1] * ctrl[owner, c]
        starts = np.cumsum(inner) - inner
        for m, (k, first, count) in enumerate(
            zip(at, starts.tolist(), inner.tolist(), strict=True)
        ):
            out[k] = np.vstack([pts[first : first + count], ctrl[m, -1:]])  # the end exactly
    return out


_NONE = np.zeros((0, 2))


def _chord_counts(bound: NDArray[np.float64], tolerance: float) -> NDArray[np.intp]:
    """:func:`_chords` of ``sqrt(bound / (8 tolerance))`` for many Béziers."""
    if not tolerance > 0:
        return np.full(len(bound), MAX_CHORDS, dtype=np.intp)
    n = np.sqrt(bound / (8 * tolerance))
    counts = np.clip(np.ceil(n - 1e-9), 2, MAX_CHORDS)
    return np.where(np.isfinite(n), counts, MAX_CHORDS).astype(np.intp)


def sampled(
    sub: SubpathSegments, tolerance: float | None = None, most: int | None = None
) -> NDArray[np.float64]:
    """The points of a subpath, its start first, its curves flattened within
    ``tolerance`` (default :data:`FLATTEN_TOLERANCE` of the size of its box, control
    points included); a closed subpath without a repeat of its start for ``Z``.
    :class:`TooMany` as soon as they pass ``most``."""
    if tolerance is None:
        pts = [sub.start]
        for seg in sub.segments:
            pts.append(seg.end)
            if seg.kind in "CQ":
                pts.extend(zip(seg.controls[::2], seg.controls[1::2], strict=True))
        xy = np.array(pts, dtype=np.float64)
        size = float(numerics.hypot(*(xy.max(axis=0) - xy.min(axis=0))))
        tolerance = FLATTEN_TOLERANCE * size if size > 0 else 1.0
    try:
        ends = flattened(sub.segments, tolerance, None if most is None else most - 1)
    except TooMany as e:
        raise TooMany(e.count + 1) from None
    return np.vstack([np.array([sub.start], dtype=np.float64), *ends])


def _chords(n: float) -> int:
    return int(min(MAX_CHORDS, max(2, math.ceil(n - 1e-9)))) if math.isfinite(n) else MAX_CHORDS


def _arc_points(seg: Segment, tolerance: float) -> NDArray[np.float64]:
    """An elliptical arc per SVG 1.1 F.6.5 (endpoint to centre), radii scaled up (F.6.6)."""
    (x1, y1), (x2, y2) = seg.start, seg.end
    rx, ry, phi_deg, large, sweep = seg.controls
    end = np.array([seg.end], dtype=np.float64)
    arc = arc_centre(x1, y1, rx, ry, phi_deg, bool(large), bool(sweep), x2, y2)
    if arc is None:
        return end
    n = _chords(abs(arc.dt) / _arc_step(max(arc.rx, arc.ry), tolerance))
    inner = np.column_stack(arc.points(arc.t1 + arc.dt * np.arange(1, n) / n))
    return np.vstack([inner, end])


def _arc_step(r: float, tolerance: float) -> float:
    """The largest angle (turns, at most a quarter) whose chord of a circle of radius
    ``r`` strays at most ``tolerance`` from it: ``r (1 - cos(step / 2)) = tolerance``."""
    step = 2 * float(numerics.acos_turns(1 - tolerance / r)) if tolerance < r else 0.25
    return min(step, 0.25)


def ellipse_points(
    cx: float, cy: float, rx: float, ry: float, tolerance: float
) -> NDArray[np.float64]:
    """A closed ellipse, clockwise on screen from ``(cx + rx, cy)``, within ``tolerance``."""
    n = max(8, _chords(1 / _arc_step(max(rx, ry), tolerance)))
    cos, sin = numerics.cos_sin_turns(np.arange(n) / n)
    return np.column_stack([cx + rx * cos, cy + ry * sin])
