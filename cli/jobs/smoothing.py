"""The smooth job: fit hand-drawn strokes within a tolerance, write compact paths.

Each polyline is fitted by :func:`circlesub.schemes.fit.smooth_strokes` (lines and
least-squares cubic Béziers within the tolerance both ways: every input point near the
curve and the curve near the stroke; corners, straight runs and circles kept) and
written as SVG cubic Bézier ``C`` and line ``L`` segments; CSV/JSON output and
``--curvature`` give points along the fitted curve.

SVG input is read by :func:`circlesub.io.smoothdoc.read_strokes`: one stroke per subpath
of every ``path``, ``polyline`` and ``polygon``, in document coordinates (the CTM
applied, so ``--tolerance`` is in the units an editor shows), curves sampled to a
twentieth of the tolerance. SVG output is then the input document with only the fitted
elements' geometry replaced, in their own user coordinates
(:func:`circlesub.io.smoothdoc.write`); CSV/JSON output and the curvature CSV are in
document coordinates.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from circlesub.errors import ConfigError, DataError
from circlesub.jobs import memory
from circlesub.jobs.inputs import read
from circlesub.jobs.job import Job
from circlesub.jobs.outputs import output_format
from circlesub.jobs.rendering import off_page_warning, render, units_ignored
from circlesub.jobs.reporter import Failures, Reporter, source_of

if TYPE_CHECKING:
    import numpy as np

    from circlesub.config import Config
    from circlesub.io.atomic import Content, Pieces
    from circlesub.io.readers import Limits, ReadResult
    from circlesub.jobs.runner import Targets


@dataclass(frozen=True)
class _Fitted:
    """One document's fits, in document order."""

    segments: list[Any]  # circlesub.schemes.fit.Path or circlesub.schemes.Arcs
    closed: list[bool]
    reports: list[str]
    distances: list[float]  # per stroke, the larger of its two distances (input <-> curve)


#: Points per cubic segment of the curve's points (CSV/JSON output, curvature table).
SAMPLES = 16


def share(
    corner_angle: float,
    part: range,
    job: Job,
    config: Config,
    targets: Targets,
    tolerant: bool,
    reporter: Reporter,
    add: Callable[[str, Content], None],
    *,
    path_style: str = "cubic",
) -> list[str]:
    """Smooth's :data:`~circlesub.jobs.runner.Share` (with ``corner_angle`` given, by
    :func:`functools.partial`): each input of ``part`` read, fitted and rendered by
    itself (:func:`smooth_input`)."""
    failures = Failures(tolerant, reporter=reporter)
    inputs = [(job.inputs[k], targets[k]) for k in part]
    with reporter.progress(inputs, "smoothing") as items:
        for source, target in items:
            failures.attempt(
                functools.partial(
                    smooth_input,
                    source,
                    target,
                    job,
                    config,
                    corner_angle,
                    reporter,
                    add,
                    path_style=path_style,
                ),
                source_of(source),
            )
    return failures.failed


def smooth_input(
    source: str,
    target: tuple[str, str | None],
    job: Job,
    config: Config,
    corner_angle: float,
    reporter: Reporter,
    add: Callable[[str, Content], None],
    *,
    path_style: str = "cubic",
) -> None:
    """Read, fit and render one input; its outputs given to ``add`` only once all of
    them are made (a failed input adds none)."""
    from circlesub.io import smoothdoc

    def svg_reader(name: str, data: bytes, limits: Limits) -> ReadResult:
        tolerance_for = functools.partial(_tolerance, config)
        return smoothdoc.read_strokes(name, data, tolerance_for=tolerance_for, limits=limits)

    path, curv_path = target
    document = read(source, job, config, reporter, svg_reader=svg_reader)
    points = sum(len(p.points) for p in document.polylines)
    memory.check(points, memory.SMOOTH, document.source, "input points", "split the input")
    fitted = fit_document(document, config, corner_angle, path_style)
    # The curves as points, only for the outputs that write them (not the document's SVG).
    refined = functools.cache(functools.partial(_refined, document, fitted))
    fmt = output_format(path, job)
    text: bytes | Pieces
    try:
        if fmt == "svg" and document.origin is not None:
            units_ignored(document, config, reporter)
            text = smoothdoc.write(document.origin, fitted.segments, config.precision)
        elif fmt == "svg":
            from circlesub.io.writers import svg_document

            paths = [d.encode("ascii") for d in _in_px(fitted, config)]
            off_page_warning(document, refined(), config, reporter)
            text = svg_document(
                refined(), config.precision, path_data=paths, units=config.units, page=config.page
            )
        elif fmt == "dxf":
            from circlesub.io import dxf

            tolerances = [_tolerance(config, p.id) for p in document.polylines]
            where = dxf.placement(document, config.units)
            if path_style == "arcs":  # the fits are Arcs: LWPOLYLINEs with their bulges
                text = dxf.arcs_dxf(fitted.segments, where, config.precision)
            else:
                text = dxf.smoothed_dxf(
                    fitted.segments, tolerances, fitted.distances, where, config.precision
                )
        elif fmt == "geojson":
            from circlesub.io.geojson import geojson_document

            text = geojson_document(document, refined(), config.precision)
        else:
            text = render(refined(), fmt, config.precision)
        outputs: list[tuple[str, Content]] = [(path, text)]
        if curv_path is not None:
            outputs.append((curv_path, _curvature(refined(), config.precision)))
    except DataError as e:  # e.g. "coordinates span more than the float range allows"
        if e.where is None:
            e.where = document.source
        raise
    for output in outputs:
        add(*output)
    from circlesub.schemes import Arcs

    segments = [len(p.bulges) if isinstance(p, Arcs) else len(p.straight) for p in fitted.segments]
    reporter.record(
        document.source,
        polylines=len(document.polylines),
        points_in=points,
        points_out=sum(n + (not c) for n, c in zip(segments, fitted.closed, strict=True)),
        segments=sum(segments),
        deviation=max(fitted.distances) if fitted.distances else None,
    )
    for line in fitted.reports:
        reporter.info(f"{document.source}: {line}")


def _tolerance(config, polyline_id: str) -> float:
    """The tolerance of one polyline (its per-id setting, else ``--tolerance``)."""
    tolerance = config.settings_for(polyline_id).tolerance
    if tolerance is None:
        raise ConfigError("smooth needs a tolerance in input units (--tolerance T)",
                          "--tolerance")  # fmt: skip
    return float(tolerance)


def fit_document(document, config, corner_angle: float, path_style: str = "cubic") -> _Fitted:
    """Fit every polyline of ``document`` with its effective settings, all in one
    :func:`~circlesub.schemes.smooth_strokes` call (each result as if alone).

    With ``path_style`` arcs, the strokes are fitted at their tolerance and at
    :data:`ARC_SHARE` of it, and the fitted paths then written as arcs and lines
    (:func:`_arcs_of`); the promise is measured on the arcs themselves."""
    import numpy as np

    from circlesub.jobs.refining import resolve_closed
    from circlesub.schemes import Parameters, SchemeError, smooth_strokes

    polys, inputs, tolerances, flags = [], [], [], []
    refused: Exception | None = None  # raised after the fits of the polylines before it
    for poly in document.polylines:
        settings = config.settings_for(poly.id)
        where = poly.where or document.source
        pts = np.asarray(poly.points, dtype=np.float64)
        try:
            tolerance = _tolerance(config, poly.id)
            if pts.shape[1] != 2:
                raise DataError(f"polyline {poly.id!r}: smooth works on 2-d strokes", where)
            if len(pts) == 0:
                raise DataError(f"polyline {poly.id!r} has no points", where)
        except (ConfigError, DataError) as e:
            refused = e
            break
        polys.append(poly)
        inputs.append(pts)
        tolerances.append(tolerance)
        flags.append(resolve_closed(poly, settings.closed))
    try:
        results = smooth_strokes(
            inputs,
            tolerances,
            closed=flags,
            params=Parameters(corner_angle=corner_angle),
        )
        halves = (
            smooth_strokes(
                inputs,
                [ARC_SHARE * t for t in tolerances],
                closed=flags,
                params=Parameters(corner_angle=corner_angle),
            )
            if path_style == "arcs"
            else results
        )
    except SchemeError as e:
        poly = polys[e.polyline or 0]  # smooth_strokes names the stroke
        raise DataError(
            f"polyline {poly.id!r}: {e.message}", poly.where or document.source
        ) from None
    if refused is not None:
        raise refused
    if path_style == "arcs":
        tries = [
            _arc_tries(t, (r, h)) for t, r, h in zip(tolerances, results, halves, strict=True)
        ]
        chosen = _choose_arcs(tries, inputs, flags, tolerances)
    fits, closed, reports, distances = [], [], [], []
    for k, (poly, pts, tolerance, result) in enumerate(
        zip(polys, inputs, tolerances, results, strict=True)
    ):
        path = result.path
        if max(result.deviation, result.stray) > tolerance:  # the fitter's own guarantee
            raise DataError(
                f"polyline {poly.id!r}: the fit breaks the tolerance {tolerance:g} (input "
                f"point {result.deviation:.3g} from the curve, curve {result.stray:.3g} from "
                "the stroke); nothing written",
                poly.where or document.source,
            )
        if path_style == "arcs":
            arcs, deviation, stray = chosen[k]
            if arcs is None:
                raise DataError(
                    f"polyline {poly.id!r}: the arcs break the tolerance {tolerance:g} (input "
                    f"point {deviation:.3g} from the arcs, arcs {stray:.3g} from the stroke); "
                    "nothing written",
                    poly.where or document.source,
                )
            fits.append(arcs)
            closed.append(arcs.closed)
            distances.append(float(max(deviation, stray)))
            reports.append(
                f"polyline {poly.id!r}: {_count(len(pts), 'point')} -> "
                f"{_count(arcs.arc_count, 'arc')} and {_count(arcs.line_count, 'line')}, "
                f"largest distance of an input point from the curve {deviation:.3g}, "
                f"of the curve from the stroke {stray:.3g} (tolerance {tolerance:g})"
            )
            continue
        fits.append(path)
        closed.append(path.closed)
        distances.append(float(max(result.deviation, result.stray)))
        reports.append(
            f"polyline {poly.id!r}: {_count(len(pts), 'point')} -> "
            f"{_count(len(path.straight), 'segment')} "
            f"({int(path.straight.sum())} straight, {int(path.corner.sum())} at corners), "
            f"largest distance of an input point from the curve {result.deviation:.3g}, "
            f"of the curve from the stroke {result.stray:.3g} (tolerance {tolerance:g})"
        )
    return _Fitted(fits, closed, reports, distances)


def _in_px(fitted: _Fitted, config: Config) -> list[str]:
    """The paths' data, in px when ``--units``/``--page`` ask for real units (the same
    multiplication of every point as :func:`circlesub.io.units.layout` gives the page;
    by 1, exact, otherwise)."""
    from circlesub.io.smoothdoc import arc_path, path_data
    from circlesub.io.units import PX_PER_UNIT
    from circlesub.schemes import Arcs

    no_units = config.units is None and config.page is None
    scale = 1.0 if no_units else PX_PER_UNIT[config.units or "px"]
    return [
        arc_path(Arcs(p.vertices * scale, p.bulges, p.closed), config.precision)
        if isinstance(p, Arcs)
        else path_data(p.start * scale, p.controls * scale, p.straight, p.closed, config.precision)
        for p in fitted.segments
    ]


#: The share of smooth's tolerance that the cubic fit gets under ``--path-style arcs``;
#: the arcs get the rest (at least as much).
ARC_SHARE = 0.5
#: Points per arc of the arcs' curve for CSV/JSON output and the curvature table.
ARC_SAMPLES = 16
#: Arc tolerances tried (shares of smooth's tolerance), loosest first, before what the
#: cubic fit left of it.
ARC_TRIES = (0.5, 0.25, 0.125)
#: Points sampled along the arcs per tolerance of their length, to measure the stray.
STRAY_DENSITY = 20


def _arc_tries(tolerance: float, fits) -> list[tuple[object, float]]:
    """The paths and arc tolerances tried for one stroke, in the order of choice.

    ``fits`` are the stroke's fits at all of the tolerance and at :data:`ARC_SHARE` of
    it. For each, arcs within :data:`ARC_TRIES` shares of the tolerance of its curve, and
    within what the fit left of it (which keeps the promise but for rounding), loosest
    first."""
    out: list[tuple[object, float]] = []
    for result in fits:
        left = tolerance - max(result.deviation, result.stray)
        tries = sorted({*(share * tolerance for share in ARC_TRIES), left}, reverse=True)
        out.extend((result.path, t) for t in tries if t > 0)
    return out


def _choose_arcs(tries, inputs, closed, tolerances) -> list[tuple[Any, float, float]]:
    """Of each stroke's arcs tried (:func:`_arc_tries`, in turn), the one with the fewest
    pieces whose promise, measured, holds (ties: the first), with its two distances:
    every input point's distance from the arcs (exact), and the arcs' distance from the
    stroke (sampled every twentieth of the tolerance, plus the most a point between
    samples can be farther). None where no try keeps it, with the last try's distances.

    The strokes' tries are fitted side by side, a try of each stroke still searching in
    one :func:`~circlesub.schemes.arcs_from_paths` call: a stroke's search ends at the
    first kept try of one piece (fewer is none, which only a path of one point gives, at
    every tolerance: no later try can be chosen)."""
    from circlesub.schemes import arcs_from_paths

    best: list[tuple[Any, float, float] | None] = [None] * len(tries)
    measured = [(float("inf"), float("inf"))] * len(tries)
    searching = [k for k, each in enumerate(tries) if each]
    turn = 0
    while searching:
        fitted = arcs_from_paths([tries[k][turn][0] for k in searching],
                                 [tries[k][turn][1] for k in searching])  # fmt: skip
        still = []
        for k, arcs in zip(searching, fitted, strict=True):
            kept = best[k]
            # Arcs of no fewer pieces than those kept could not be chosen: not measured.
            if kept is None or len(arcs.bulges) < len(kept[0].bulges):
                measured[k] = _promise(arcs, inputs[k], closed[k], tolerances[k])
                if max(measured[k]) <= tolerances[k]:
                    best[k] = (arcs, *measured[k])
                    if len(arcs.bulges) <= 1:
                        continue
            if turn + 1 < len(tries[k]):
                still.append(k)
        searching, turn = still, turn + 1
    return [b if b is not None else (None, *m) for b, m in zip(best, measured, strict=True)]


def _promise(arcs, pts, closed: bool, tolerance: float) -> tuple[float, float]:
    """Input points' largest distance from ``arcs``, and a bound on the arcs' largest
    distance from the stroke's polyline (closed: round to its start)."""
    import numpy as np
    import shapely

    from circlesub.schemes import arcs_deviation as point_deviation

    deviation = point_deviation(arcs, pts)
    ring = np.vstack([pts, pts[:1]]) if closed and len(pts) > 2 else pts
    if len(ring) < 2 or not len(arcs.bulges):
        return deviation, deviation
    samples, step = arcs.sample_within(tolerance / STRAY_DENSITY)
    # Each sample's distance from its nearest edge of the stroke, found through a tree
    # of the edges (a distance from the whole polyline is a pass over all its edges).
    edges = np.asarray(shapely.linestrings(np.stack([ring[:-1], ring[1:]], axis=1)))
    _, far = shapely.STRtree(edges).query_nearest(shapely.points(samples), return_distance=True)
    return deviation, float(far.max()) + step / 2


def _arc_points(arcs):
    """The arcs' curve as points: :data:`ARC_SAMPLES` per piece (a closed curve without
    the repeat of its start)."""
    pts = arcs.sample(ARC_SAMPLES)
    return pts[:-1] if arcs.closed and len(pts) > 1 else pts


def _count(n: int, what: str) -> str:
    """``1 point``, ``2 points``, ``1,000 points``."""
    return f"{n:,} {what}" + ("" if n == 1 else "s")


def _curve_points(paths) -> list[np.ndarray]:
    """The fitted curves as points for CSV/JSON output and the curvature table:
    :data:`SAMPLES` per segment (a closed path without the repeat of its start), so that
    a line reads as curvature 0 along it and a corner as a sharp turn, not as the
    circle through a polygon's corners."""
    import numpy as np

    from circlesub.schemes import sample_paths

    return [
        pts[:-1] if path.closed and len(pts) > 1 and np.array_equal(pts[0], pts[-1]) else pts
        for path, pts in zip(paths, sample_paths(paths, SAMPLES), strict=True)
    ]


def _refined(document, fitted: _Fitted):
    """The fitted curves as points (:func:`_arc_points`, :func:`_curve_points`), as the
    writers of CSV, JSON, GeoJSON and a new SVG and the curvature table take them."""
    import numpy as np

    from circlesub.model import Refined
    from circlesub.schemes import Arcs, Batch

    segs = fitted.segments
    arcs = bool(segs) and isinstance(segs[0], Arcs)  # one path style per document
    points = [_arc_points(a) for a in segs] if arcs else _curve_points(segs)
    batch = (
        Batch.from_polylines(points, fitted.closed)
        if points
        else Batch(np.zeros((0, 2)), np.zeros(1, dtype=np.intp), np.zeros(0, dtype=bool))
    )
    return Refined(
        batch=batch,
        is_input=np.zeros(len(batch.points), dtype=bool),
        ids=[p.id for p in document.polylines],
        styles=[p.style for p in document.polylines],
        canvas=document.canvas,
    )


def _curvature(refined, precision: int) -> bytes:
    from circlesub.io.writers import curvature_csv
    from circlesub.schemes import arc_length_and_curvature

    return curvature_csv(refined, *arc_length_and_curvature(refined.batch), precision)
