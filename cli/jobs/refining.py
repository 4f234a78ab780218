"""Refine's steps between reading and writing: prepare, plan, execute, assemble.

The polylines of ALL inputs that share a scheme and a depth form one group: one
validated ragged batch, one core call; the plan refuses a job over ``max_points`` or
over the memory the process can have before any work. Core errors carry the index of
the polyline to blame; :func:`located` turns them into a message at that polyline's
place in its file.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from circlesub.config import Config, Settings
from circlesub.errors import DataError
from circlesub.jobs import memory, short
from circlesub.model import Document, Polyline, Refined
from circlesub.schemes import (
    Batch,
    Scheme,
    SchemeError,
    arc_length,
    arc_length_and_curvature,
    depth_that_fits,
    subdivide,
    validate,
)

if TYPE_CHECKING:
    from circlesub.schemes import Adaptive

from circlesub.jobs.job import Result
from circlesub.jobs.reporter import Reporter

T = TypeVar("T")


def refine_document(
    document: Document, config: Config, reporter: Reporter | None = None
) -> Result:
    """Refine every polyline of one document with its effective settings."""
    return refine_documents([document], config, reporter or Reporter())[0]


def refine_documents(
    documents: list[Document],
    config: Config,
    reporter: Reporter,
    per_point: int = memory.BASE,
) -> list[Result]:
    """Refine the polylines of every document, batched across documents.

    ``per_point`` is the estimate of peak bytes per output point
    (:func:`circlesub.jobs.memory.bytes_per_point`) by which the job is sized up front.
    """
    prepared = [prepare(document, config, reporter) for document in documents]
    plan = make_plan(prepared, config, per_point)
    pieces = execute(plan, reporter)
    results = [assemble(p, pieces[d]) for d, p in enumerate(prepared)]
    if any(p.joins is not None for p in prepared):  # --corner-angle
        from circlesub.jobs.corners import unsplit

        results = [
            r if p.joins is None or p.whole is None else unsplit(r, p.joins, p.whole)
            for r, p in zip(results, prepared, strict=True)
        ]
    for p, result in zip(prepared, results, strict=True):
        for message in crossings(p.whole or p.document, result, config.strict):
            reporter.warn(message)
    return results


@dataclass(frozen=True, eq=False)
class Prepared:
    """One document ready for the core: each polyline with its settings.

    ``document`` is the input after ``simplify``; ``removed`` counts what it took.
    """

    document: Document
    settings: list[Settings]
    closed: list[bool]
    removed: list[int | None]
    aside: list[bool] = field(default_factory=list)  # too short: written unrefined
    joins: list[Any] | None = None  # --corner-angle: circlesub.schemes.corners.Join per polyline
    whole: Document | None = None  # --corner-angle: the document before the split


def prepare(document: Document, config: Config, reporter: Reporter) -> Prepared:
    """Settings and closedness of every polyline, ``simplify`` where asked, and the
    polylines too short for their scheme set aside (:func:`too_short`)."""
    settings = [config.settings_for(p.id) for p in document.polylines]
    closed = [
        resolve_closed(p, s.closed) for p, s in zip(document.polylines, settings, strict=True)
    ]
    document, removed = simplified(document, settings, closed, reporter)
    document = short.closing_repeat_dropped(document, closed)
    joins, whole = None, None
    angle = corner_angle(config.corner_angle, document)
    if angle is not None:
        from circlesub.jobs import corners

        cut, cut_closed, cut_joins = corners.split(
            document, closed, angle, drawn=is_drawing(document)
        )
        if any(j.split for j in cut_joins):  # else nothing to join again (nor to copy)
            whole, per, joins = document, settings, cut_joins
            document, closed = cut, cut_closed
            settings = [per[k] for k, j in enumerate(joins) for _ in range(j.first, j.stop)]
            removed = [removed[k] for k, j in enumerate(joins) for _ in range(j.first, j.stop)]
    aside = short.too_short(document, settings, closed, config.strict, reporter.warn)
    return Prepared(document, settings, closed, removed, aside, joins, whole)


#: ``corner_angle: auto`` in an SVG drawing (measured on real icon sets and clip art:
#: docs/drawings.md).
DRAWING_CORNER_ANGLE = 30.0


def is_drawing(document: Document) -> bool:
    """Whether ``document`` was drawn (SVG), not listed as control points (CSV, JSON)."""
    return document.canvas is not None


def corner_angle(setting: float | str | None, document: Document) -> float | None:
    """The corner angle of ``document``: ``auto`` is :data:`DRAWING_CORNER_ANGLE` for a
    drawing and none for control points; None: no corners."""
    if setting == "auto":
        return DRAWING_CORNER_ANGLE if is_drawing(document) else None
    return None if setting is None else float(setting)


def resolve_closed(polyline: Polyline, setting: object) -> bool:
    """``closed: auto`` uses what the format said, else a repeated first point."""
    if setting is True or setting is False:
        return bool(setting)
    if polyline.closed is not None:
        return polyline.closed
    pts = polyline.points
    return len(pts) > 2 and short.closes_on_start(pts)


def simplified(
    document: Document, settings: list[Settings], closed: list[bool], reporter: Reporter
) -> tuple[Document, list[int | None]]:
    """The document with ``simplify`` applied to the polylines that ask for it."""
    wanted = [s.simplify is not None for s in settings]
    if not any(wanted):
        return document, [None] * len(settings)
    from circlesub.schemes import simplify

    polylines = document.polylines
    kept = simplify(
        [p.points for p in polylines],
        closed,
        [np.nan if s.simplify is None else s.simplify for s in settings],
        [
            s.scheme.min_points_closed if c else s.scheme.min_points_open
            for s, c in zip(settings, closed, strict=True)
        ],
    )
    out = []
    for p, keep in zip(polylines, kept.keep, strict=True):
        if len(keep) == len(p.points):
            out.append(p)
            continue
        out.append(
            replace(
                p,
                points=p.points[keep],
                normals=None if p.normals is None else p.normals[keep],
                lines=None if p.lines is None else p.lines[keep],
            )
        )
    for k in kept.skipped:
        reporter.warn(
            f"polyline {polylines[k].id!r}: simplify works on 2-d polylines; this 3-d one is "
            "left as it is"
        )
    removed = [int(r) if w else None for r, w in zip(kept.removed, wanted, strict=True)]
    return replace(document, polylines=out), removed


@dataclass(frozen=True, eq=False)
class Group:
    """Polylines that go through the core in one call.

    Attributes
    ----------
    scheme : Scheme
    depth : int or "auto"
    members : list of (document, polyline) index pairs
        In document order, then polyline order.
    valid : Batch
        Their points, through the core's gate (:func:`circlesub.schemes.validate`).
    """

    scheme: Scheme
    depth: int | str
    members: list[tuple[int, int]]
    valid: Batch


@dataclass(frozen=True, eq=False)
class Plan:
    """The groups of a job: fixed depths (across documents) and ``depth: auto`` ones
    (one per document, each within what its fixed depths leave of ``max_points``)."""

    prepared: list[Prepared]
    fixed: list[Group]
    auto: list[Group]
    budget: list[int]  # per document, max_points less its fixed-depth output


def make_plan(prepared: list[Prepared], config: Config, per_point: int = memory.BASE) -> Plan:
    """Group the polylines, validate each group once, and refuse a job over
    ``max_points`` or over the memory the process can have (before any work)."""
    keys: dict[tuple[Scheme, int | str, int, int], list[tuple[int, int]]] = {}
    for d, p in enumerate(prepared):
        for k, (s, poly) in enumerate(zip(p.settings, p.document.polylines, strict=True)):
            if p.aside and p.aside[k]:
                continue
            per_document = d if s.depth == "auto" else -1
            dim = poly.points.shape[1] if poly.points.ndim == 2 else 0
            keys.setdefault((s.scheme, s.depth, dim, per_document), []).append((d, k))
    fixed: list[Group] = []
    auto: list[Group] = []
    for (scheme, depth, _, _), members in keys.items():
        group = Group(scheme, depth, members, _validated(prepared, scheme, members))
        (auto if depth == "auto" else fixed).append(group)
    planned = [0] * len(prepared)
    runs: list[list[tuple[Group, np.ndarray]]] = [[] for _ in prepared]
    for group in fixed:
        owner = np.array([d for d, _ in group.members], dtype=np.intp)
        for d in dict.fromkeys(owner.tolist()):
            mask = owner == d
            sizes, closed = group.valid.sizes[mask], group.valid.closed[mask]
            planned[d] += group.scheme.total_after(sizes, closed, int(group.depth))
            runs[d].append((group, mask))
    for d, p in enumerate(prepared):
        if planned[d] > config.max_points:
            raise DataError(_too_many(planned[d], config, runs[d]), p.document.source)
    if prepared:  # every output is held until the all-or-nothing commit: the sum counts
        biggest = prepared[int(np.argmax(planned))].document.source
        memory.check(sum(planned), per_point, biggest)
    budget = [config.max_points - n for n in planned]
    free = memory.available()
    if auto and free is not None:  # depth auto: as many points as memory allows, too
        spare = free // per_point - sum(planned)
        budget = [min(b, spare) for b in budget]
    return Plan(prepared, fixed, auto, budget)


def _validated(prepared: list[Prepared], scheme: Scheme, members: list[tuple[int, int]]) -> Batch:
    polylines = [prepared[d].document.polylines[k] for d, k in members]
    normals = [p.normals for p in polylines]
    batch = Batch.from_polylines(
        [p.points for p in polylines],
        [prepared[d].closed[k] for d, k in members],
        normals if any(n is not None for n in normals) else None,
    )
    return core(prepared, members, lambda: validate(batch, scheme))


def _too_many(planned: int, config: Config, runs: list[tuple[Group, np.ndarray]]) -> str:
    share = config.max_points / max(len(runs), 1)
    fits = [
        depth_that_fits(g.scheme, g.valid.sizes[mask], g.valid.closed[mask], int(g.depth), share)
        for g, mask in runs
    ]
    return (
        f"the job would make {planned:,} points, more than max_points = "
        f"{config.max_points:,}; depth {min(fits)} fits (or raise --max-points)"
    )


@dataclass(frozen=True, eq=False)
class Output:
    """What one core call made, and what is measured on it (once, for every document).

    Attributes
    ----------
    batch : Batch
        The refined polylines of a group, in the group's order.
    is_input : (N,) bool
    s, kappa : (N,) float
        Arc length and curvature, computed together
        (:func:`circlesub.schemes.arc_length_and_curvature`).
    crosses : (m,) bool
        Which refined polylines cross themselves.
    depths : (m,) int
    notes : list of str
    moved : (m,) float or None
        ``depth: auto``: the largest move of the step not taken (None: a fixed depth).
    """

    batch: Batch
    is_input: np.ndarray
    s: np.ndarray
    kappa: np.ndarray
    crosses: np.ndarray
    depths: np.ndarray
    notes: list[str]
    moved: np.ndarray | None = None

    @classmethod
    def measure(
        cls,
        batch: Batch,
        is_input: np.ndarray,
        depths: np.ndarray,
        notes: list[str],
        moved: np.ndarray | None = None,
    ) -> Output:
        from circlesub.schemes import self_intersecting

        batch = Batch(batch.points, batch.offsets, batch.closed)  # normals are not written
        s, kappa = arc_length_and_curvature(batch)
        return cls(batch, is_input, s, kappa, self_intersecting(batch), depths, notes, moved)


def execute(plan: Plan, reporter: Reporter) -> list[dict[int, tuple[Output, int]]]:
    """Run the core on every group; per document, polyline -> (its group's output, row)."""
    pieces: list[dict[int, tuple[Output, int]]] = [{} for _ in plan.prepared]
    for d, p in enumerate(plan.prepared):
        pieces[d].update(unrefined(p))
    for group in plan.fixed:
        depth = int(group.depth)
        out = core(plan.prepared, group.members, functools.partial(_subdivide, plan, group))
        output = Output.measure(
            out,
            group.scheme.input_mask(out, depth),
            np.full(out.count, depth),
            [""] * out.count,
        )
        for row, (d, k) in enumerate(group.members):
            pieces[d][k] = (output, row)
    for group in plan.auto:
        d = group.members[0][0]
        auto = core(plan.prepared, group.members, functools.partial(_auto, plan, group))
        plan.budget[d] -= int(auto.batch.sizes.sum())
        notes = []
        for row, (_, k) in enumerate(group.members):
            poly, s = plan.prepared[d].document.polylines[k], plan.prepared[d].settings[k]
            note, warning = _auto_note(poly, s, auto, row)
            if warning:
                reporter.warn(warning)
            notes.append(note)
        output = Output.measure(
            auto.batch,
            group.scheme.input_mask(auto.batch, auto.depths),
            auto.depths,
            notes,
            np.asarray(auto.deviation, dtype=np.float64),
        )
        for row, (_, k) in enumerate(group.members):
            pieces[d][k] = (output, row)
    return pieces


def unrefined(p: Prepared) -> dict[int, tuple[Output, int]]:
    """The polylines set aside as too short, as they were (their input points)."""
    ks = [k for k, a in enumerate(p.aside) if a]
    if not ks:
        return {}
    batch = Batch.from_polylines(
        [p.document.polylines[k].points for k in ks], [p.closed[k] for k in ks]
    )
    output = Output(
        batch,
        np.ones(len(batch.points), dtype=bool),
        arc_length(batch),
        np.full(len(batch.points), np.nan),
        np.zeros(len(ks), dtype=bool),
        np.zeros(len(ks), dtype=np.intp),
        [""] * len(ks),
    )
    return {k: (output, row) for row, k in enumerate(ks)}


def _subdivide(plan: Plan, group: Group) -> Batch:
    settings = [plan.prepared[d].settings[k] for d, k in group.members]
    return subdivide(
        group.valid,
        group.scheme,
        int(group.depth),
        [s.start for s in settings],
        [s.end for s in settings],
    )


def _auto(plan: Plan, group: Group) -> Adaptive:
    """``depth: auto``: refine each polyline until the next step moves it <= tolerance."""
    from circlesub.schemes import refine_to_tolerance

    settings = [plan.prepared[d].settings[k] for d, k in group.members]
    return refine_to_tolerance(
        group.valid,
        group.scheme,
        np.array([s.tolerance for s in settings], dtype=np.float64),
        [s.start for s in settings],
        [s.end for s in settings],
        max_points=max(plan.budget[group.members[0][0]], 0),
    )


def _auto_note(poly: Polyline, s: Settings, auto: Adaptive, j: int) -> tuple[str, str | None]:
    """The SVG comment on the depth reached, and a warning if the tolerance was not met."""
    depth, moved = int(auto.depths[j]), float(auto.deviation[j])
    if auto.met[j]:
        return (
            f"circlesub: depth auto reached {depth}: the next step would move no point more "
            f"than {moved:.3g} (tolerance {s.tolerance:g})",
            None,
        )
    if auto.rounding[j]:
        note = (
            f"circlesub: depth auto stopped at {depth}: the next step would move points by "
            f"rounding only ({moved:.3g}), so no depth meets tolerance {s.tolerance:g}"
        )
    else:
        note = (
            f"circlesub: depth auto stopped at {depth} by max_points: tolerance "
            f"{s.tolerance:g} not met (the last step moved points up to {moved:.3g})"
        )
    return note, f"polyline {poly.id!r}: {note.removeprefix('circlesub: ')}"


def core(prepared: list[Prepared], members: list[tuple[int, int]], call: Callable[[], T]) -> T:
    """Run a core call on a group, its :class:`SchemeError` located in the input files."""
    try:
        return call()
    except SchemeError as e:
        raise located(e, prepared, members) from None


def located(e: SchemeError, prepared: list[Prepared], members: list[tuple[int, int]]) -> DataError:
    """The :class:`DataError` for core error ``e`` on a group: at the polyline to blame."""
    if e.polyline is None:
        return DataError(e.message, prepared[members[0][0]].document.source)
    d, k = members[e.polyline]
    document = prepared[d].document
    poly = document.polylines[k]
    message = e.about(f"polyline {poly.id!r}")
    if e.rule == SchemeError.TOO_SHORT and short.closed_by_repeat(
        poly, prepared[d].settings[k].closed
    ):
        message += short.CLOSED_BY_REPEAT
    return DataError(message, poly.where or document.source)


def assemble(p: Prepared, pieces: dict[int, tuple[Output, int]]) -> Result:
    """One document's refined polylines in document order, with their measurements.

    Where the document's polylines are consecutive rows of one group's output (the
    usual case: one scheme and depth), they are views of it; otherwise copies.
    """
    m = len(p.document.polylines)
    outputs = {id(pieces[k][0]) for k in range(m)}
    rows = np.array([pieces[k][1] for k in range(m)], dtype=np.intp)
    if len(outputs) == 1 and (m == 1 or bool((np.diff(rows) == 1).all())):
        out, lo, hi = pieces[0][0], int(rows[0]), int(rows[-1]) + 1
        a, b = int(out.batch.offsets[lo]), int(out.batch.offsets[hi])
        batch = out.batch.rows(lo, hi)
        is_input, s, kappa = out.is_input[a:b], out.s[a:b], out.kappa[a:b]
        crosses, depths, notes = out.crosses[lo:hi], out.depths[lo:hi], out.notes[lo:hi]
    else:
        spans = [pieces[k] for k in range(m)]
        index = [
            np.arange(o.batch.offsets[r], o.batch.offsets[r + 1], dtype=np.intp) for o, r in spans
        ]
        batch = Batch.from_polylines(
            [o.batch.points[i] for (o, _), i in zip(spans, index, strict=True)],
            [bool(o.batch.closed[r]) for o, r in spans],
        )
        is_input, s, kappa = (
            np.concatenate([getattr(o, name)[i] for (o, _), i in zip(spans, index, strict=True)])
            if m
            else np.zeros(0, dtype=bool if name == "is_input" else np.float64)
            for name in ("is_input", "s", "kappa")
        )
        crosses = np.array([o.crosses[r] for o, r in spans], dtype=bool)
        depths = np.array([o.depths[r] for o, r in spans], dtype=np.intp)
        notes = [o.notes[r] for o, r in spans]
    refined = Refined(
        batch=batch,
        is_input=is_input,
        ids=[poly.id for poly in p.document.polylines],
        styles=[poly.style for poly in p.document.polylines],
        canvas=p.document.canvas,
        notes=list(notes),
    )
    tolerance = [np.nan if st.tolerance is None else st.tolerance for st in p.settings]
    moved = [np.nan if o.moved is None else o.moved[r] for o, r in (pieces[k] for k in range(m))]
    return Result(
        refined,
        s,
        kappa,
        depths=[int(x) for x in depths],
        removed=p.removed,
        tolerance=np.array(tolerance, dtype=np.float64),
        crosses=np.asarray(crosses, dtype=bool),
        moved=np.array(moved, dtype=np.float64),
    )


def crossings(document: Document, result: Result, strict: bool) -> Iterator[str]:
    """One warning for the refined curves of ``document`` that cross themselves where
    their input polylines do not (a crossing already drawn is the drawing's); with
    ``strict``, the first is an error."""
    from circlesub.schemes import Batch, self_intersecting

    ks = np.flatnonzero(result.crosses).tolist()
    if not ks:
        return
    closed = result.refined.batch.closed
    drawn = self_intersecting(
        Batch.from_polylines(
            [document.polylines[k].points for k in ks], [bool(closed[k]) for k in ks]
        )
    )
    new = [k for k, already in zip(ks, drawn, strict=True) if not already]
    if not new:
        return
    poly = document.polylines[new[0]]
    if strict:
        message = f"polyline {poly.id!r} crosses itself after refining, its input does not"
        raise DataError(f"{message} (--strict)", poly.where or document.source)
    names = ", ".join(repr(document.polylines[k].id) for k in new[:3])
    more = f" and {len(new) - 3} more" if len(new) > 3 else ""
    if len(new) == 1:
        what = "1 polyline crosses itself after refining, its input not"
    else:
        what = f"{len(new)} polylines cross themselves after refining, their inputs not"
    yield f"{document.source}: {what}: {names}{more}"
