"""Golden cases: every folder of fixtures/ is one end-to-end run of `circlesub refine`
(or of the command named in the case's ``command`` file, e.g. ``smooth``).

See fixtures/README.md for the layout. On a mismatch the obtained file is written
beside the expected one (``*.obtained.*``, git-ignored) and the diff is shown;
``--regen-golden`` (``make golden``) rewrites the expected file and still fails.

Beyond the bytes, every case checks what any correct output must satisfy, as black
checks that its output is equivalent and stable: the output reads back through
circlesub's own reader, with the input's polylines; every number written is finite;
the input points come out unchanged where the scheme keeps them (every one for an
interpolating scheme, the ends of an open polyline otherwise; simplify may drop some).
An SVG written as the input drawing (straight runs refined, the rest kept) has the
input's elements and subpaths, with every input point still there, in order.
"""

from __future__ import annotations

import shlex
from pathlib import Path

import numpy as np
import pytest

from circlesub.config import KEYS, Config, load_config
from circlesub.io.readers import Limits, read_document
from circlesub.io.writers import svg_ids
from circlesub.model import Document
from circlesub.schemes.testing import EPS
from tests.helpers.golden import (
    CASES,
    Expect,
    check_input_points_kept,
    curvature_table,
    golden_problem,
    read_back,
    run_case,
)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_golden(case: Path, tmp_path: Path, request: pytest.FixtureRequest) -> None:
    obtained = run_case(case, tmp_path)
    regen = request.config.getoption("--regen-golden")
    problems = [golden_problem(case / name, data, regen) for name, data in obtained.items()]
    problems = [p for p in problems if p]
    assert not problems, "\n".join(problems)
    check_invariants(case, obtained)


SETTING_FLAGS = {k.flag for k in KEYS if k.flag}


def check_invariants(case: Path, obtained: dict[str, bytes]) -> None:
    """The invariants of the module's docstring, on one case's outputs."""
    args = shlex.split((case / "args").read_text()) if (case / "args").exists() else []
    assert not SETTING_FLAGS & set(args), f"{case.name}: settings belong in config.yaml"
    config = load_config(str(case / "config.yaml"))
    (source,) = case.glob("input.*")
    fmt = args[args.index("--input-format") + 1] if "--input-format" in args else None
    given = read_document(source.name, source.read_bytes(), fmt, limits=Limits()).document
    (main,) = (name for name in obtained if name.startswith("expected."))
    output = read_back(main, obtained[main])
    if (case / "command").exists():  # smooth: a fit, checked by tests/schemes/test_smooth.py
        assert [p.id for p in output.polylines] == [p.id for p in given.polylines]
        assert all(np.isfinite(p.points).all() for p in output.polylines)
        return
    ids = [p.id for p in given.polylines]
    assert [p.id for p in output.polylines] == (svg_ids(ids) if main.endswith(".svg") else ids)
    preserved = (
        source.suffix == ".svg"
        and main.endswith(".svg")
        and not {"--comb", "--show-input"} & set(args)
        and config.path_style != "cubic"
    )
    if preserved:  # the input drawing, its straight runs refined (docs/drawings.md)
        check_preserved(given, output, config)
        return
    table = curvature_table(obtained["expected-curvature.csv"]) if len(obtained) > 1 else None
    for before, after in zip(given.polylines, output.polylines, strict=True):
        assert np.isfinite(after.points).all()
        settings = config.settings_for(before.id)
        closed = after.closed
        if closed is None:  # CSV says nothing: as closed auto decides
            closed = settings.closed if settings.closed != "auto" else before.closed
        if closed is None:
            closed = bool((before.points[-1] == before.points[0]).all())
        expect = Expect(
            settings.scheme.interpolating,
            settings.depth if settings.depth != "auto" else None,
            settings.simplify is not None,
        )
        if table is not None:
            rows = table[before.id]
            dims = [d for d in ("x", "y", "z") if d in rows[0]]
            refined = np.array([[float(r[d]) for d in dims] for r in rows])
            is_input = np.array([r["is_input"] == "1" for r in rows])
            if config.path_style == "polyline":  # the output's points are the table's
                points = after.points
                if main.endswith(".geojson") and after.closed:  # RFC 7946 rings: closed,
                    points = points[:-1]  # and turned where the right-hand rule says
                    if not np.array_equal(points, refined[:, : points.shape[1]]):
                        points = points[::-1]
                assert np.array_equal(points, refined[:, : points.shape[1]])
        else:
            refined, is_input = after.points, None
        check_input_points_kept(
            before.id, before.points, closed, refined, is_input, expect, config.precision
        )


def check_preserved(given: Document, output: Document, config: Config) -> None:
    """SVG kept as a drawing: the same elements and subpaths, every number finite, and,
    for an interpolating scheme, every input point still there, in order (curves and
    the input's vertices are kept; refining only adds points between them)."""
    assert [p.id for p in output.polylines] == [p.id for p in given.polylines]
    for before, after in zip(given.polylines, output.polylines, strict=True):
        assert np.isfinite(after.points).all(), before.id
        if not config.settings_for(before.id).scheme.interpolating:
            continue
        points = before.points
        repeat = np.zeros(len(points), dtype=bool)
        repeat[1:] = (points[1:] == points[:-1]).all(axis=1)
        points = points[~repeat]  # repeated points: one in the output
        if len(points) > 1 and (points[-1] == points[0]).all():
            points = points[:-1]  # a closing repeat: written as Z
        # Written with `precision` decimals (or as given): within half a unit of the last;
        # reading both back through the same transforms rounds by 16 EPS of the size
        # at most (tests/io/test_readers.py's transform_atol), the subtraction by half an ulp.
        tol = 0.5 * 10.0**-config.precision
        at = 0
        for point in points:
            slack = 16 * EPS * (1 + np.abs(point).max())
            near = np.abs(after.points[at:] - point).max(axis=1) <= tol + slack
            found = np.flatnonzero(near)
            assert len(found), f"{before.id}: input point {point.tolist()} is missing"
            at += int(found[0]) + 1


@pytest.mark.slow  # test_golden holds every case to its committed bytes on every run
@pytest.mark.parametrize("case", CASES[:3] + CASES[-3:], ids=lambda c: c.name)
def test_output_is_byte_stable(case: Path, tmp_path: Path) -> None:
    first = run_case(case, tmp_path / "a" if (tmp_path / "a").mkdir() is None else tmp_path)
    (tmp_path / "b").mkdir()
    assert run_case(case, tmp_path / "b") == first
