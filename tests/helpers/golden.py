"""The golden-file check shared by the refine cases and the figure cases.

In the manner of pytest-regressions: on a mismatch the obtained file is written beside
the expected one (``NAME.obtained.EXT``, git-ignored) and a unified diff is shown;
with ``--regen-golden`` the expected file is rewritten and the test still fails, so
that a person reviews the diff.
"""

from __future__ import annotations

import contextlib
import csv
import difflib
import io
import math
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from click.testing import CliRunner

from circlesub.io.readers import Limits, read_document
from circlesub.main import cli
from circlesub.model import Document

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
# A refine case is a folder with a config.yaml (bad/ and figures/ have their own tests).
CASES = sorted(p.parent for p in FIXTURES.glob("*/config.yaml"))
# A figure case is a folder of fixtures/figures/ with an ``args`` file.
FIGURE_CASES = sorted(p.parent for p in (FIXTURES / "figures").glob("*/args"))
#: The real drawings that ``smooth`` is run on, and their tolerances (document units);
#: their outputs are golden files in ``fixtures/smooth-drawings/expected/``.
SMOOTH_DRAWINGS = {
    "adwaita-help-contents-symbolic.svg": 0.5,
    "openclipart-cavallo_architetto_franc_06.svg": 2.0,
    "tango-dialog-align-and-distribute.svg": 0.5,
}


def golden_problem(expected: Path, data: bytes, regen: bool) -> str | None:
    """None when ``expected`` holds exactly ``data``; else what to report."""
    stem, dot, ext = expected.name.partition(".")
    obtained = expected.with_name(f"{stem}.obtained{dot}{ext}")
    if expected.exists() and expected.read_bytes() == data:
        obtained.unlink(missing_ok=True)
        return None
    if regen:
        expected.write_bytes(data)
        obtained.unlink(missing_ok=True)
        return f"{expected.name}: regenerated, review `git diff {expected}`"
    obtained.write_bytes(data)
    old = expected.read_text().splitlines() if expected.exists() else []
    diff = difflib.unified_diff(
        old, data.decode().splitlines(), str(expected), str(obtained), lineterm=""
    )
    return "\n".join(list(diff)[:80]) or f"{expected} is missing"


def case_command(case: Path, tmp: Path) -> tuple[list[str], bytes | None, dict[str, Path]]:
    """The command line, the stdin bytes and the {expected file: obtained file} map."""
    (source,) = case.glob("input.*")
    extra = shlex.split((case / "args").read_text()) if (case / "args").exists() else []
    stdin = None
    if extra[:1] == ["-"]:
        args = extra
        stdin = source.read_bytes()
    else:
        args = [str(source), *extra]
    args += ["-c", str(case / "config.yaml")]
    fmt = args[args.index("--format") + 1] if "--format" in args else "svg"
    expected = f"expected.{fmt}"
    outputs: dict[str, Path] = {}
    if "-o" in args:  # the case writes to stdout
        outputs[expected] = tmp / "stdout"
    else:
        obtained = tmp / f"out.{fmt}"
        args += ["-o", str(obtained)]
        outputs[expected] = obtained
    if stdin is None or (case / "expected-curvature.csv").exists():
        curv = tmp / "curvature.csv"
        args += ["--curvature", str(curv)]
        outputs["expected-curvature.csv"] = curv
    return args, stdin, outputs


def run_case(case: Path, tmp: Path) -> dict[str, bytes]:
    args, stdin, outputs = case_command(case, tmp)
    command = case / "command"
    name = command.read_text().strip() if command.exists() else "refine"
    result = CliRunner().invoke(cli, [name, *args], input=stdin)
    assert result.exit_code == 0, result.output + (result.stderr if result.stderr_bytes else "")
    if "stdout" in {p.name for p in outputs.values()}:
        (tmp / "stdout").write_bytes(result.stdout_bytes)
    return {name: path.read_bytes() for name, path in outputs.items()}


def figure_name(args: list[str]) -> str:
    """``expected.svg`` for figures, else by ``--format`` (``table`` is ``txt``)."""
    if args[0] in ("plot", "compare"):
        return "expected.svg"
    fmt = args[args.index("--format") + 1] if "--format" in args else None
    if args[0] == "refine":
        return f"expected.{fmt or 'svg'}"
    return f"expected.{'txt' if fmt in (None, 'table') else fmt}"


def run_figure_case(case: Path) -> tuple[str, bytes]:
    """A figure case's command line run inside its folder: (expected name, stdout)."""
    args = shlex.split((case / "args").read_text())
    with contextlib.chdir(case):  # paths in args are relative to the case
        result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output + (result.stderr if result.stderr_bytes else "")
    return figure_name(args), result.stdout_bytes


def run_smooth_drawing(name: str, tmp: Path) -> bytes:
    """``circlesub smooth`` on one of :data:`SMOOTH_DRAWINGS` at its tolerance."""
    out = tmp / name
    args = ["smooth", str(FIXTURES / "smooth-drawings" / name), "-q", "-o", str(out)]
    result = CliRunner().invoke(cli, [*args, "--tolerance", str(SMOOTH_DRAWINGS[name])])
    assert result.exit_code == 0, result.output + (result.stderr if result.stderr_bytes else "")
    return out.read_bytes()


def every_output(tmp: Path) -> dict[Path, bytes]:
    """Every golden output (refine and smooth cases, figures, the smooth drawings), by
    the path of its golden file."""
    out: dict[Path, bytes] = {}
    for case in CASES:
        work = tmp / case.name
        work.mkdir()
        out.update({case / k: v for k, v in run_case(case, work).items()})
    for case in FIGURE_CASES:
        name, data = run_figure_case(case)
        out[case / name] = data
    for name in SMOOTH_DRAWINGS:
        out[FIXTURES / "smooth-drawings" / "expected" / name] = run_smooth_drawing(name, tmp)
    return out


# ------------------------------------------------------------------ invariants


@dataclass(frozen=True)
class Expect:
    """What one polyline's settings promise about its input points in the output."""

    interpolating: bool  # every kept input point is a refined point
    depth: int | None  # None: auto, found from the point counts
    simplified: bool  # simplify may drop input points before refining


def read_back(name: str, data: bytes) -> Document:
    """An output file read by circlesub's own reader for its format, every number in it
    finite (the reader refuses non-finite points; this also covers other numbers, such
    as a viewBox, which Python would spell nan or inf)."""
    assert not re.search(rb"(?i)\b(nan|inf|infinity)\b", data), f"{name}: a non-finite number"
    return read_document(name, data, None, limits=Limits()).document


def curvature_table(data: bytes) -> dict[str, list[dict[str, str]]]:
    """The rows of a ``--curvature`` table by polyline, every number checked finite.

    Only ``curvature`` and ``radius`` may be empty (where curvature is undefined).
    """
    rows: dict[str, list[dict[str, str]]] = {}
    for row in csv.DictReader(io.StringIO(data.decode("utf-8"))):
        for column, text in row.items():
            if column == "polyline" or (column in ("curvature", "radius") and text == ""):
                continue
            assert math.isfinite(float(text)), f"{column} {text!r} is not finite"
        rows.setdefault(row["polyline"], []).append(row)
    return rows


def gate(points: np.ndarray, closed: bool) -> np.ndarray:
    """The input as the core refines it: consecutive duplicates and a closing repeat go."""
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = (points[1:] != points[:-1]).any(axis=1)
    points = points[keep]
    if closed and len(points) > 1 and (points[-1] == points[0]).all():
        points = points[:-1]
    return points


def rounded(points: np.ndarray, precision: int) -> np.ndarray:
    """``points`` as written with ``precision`` decimals, read back."""
    return np.array([[float(f"{v:.{precision}f}") for v in row] for row in points.tolist()])


def check_input_points_kept(
    polyline: str,
    given: np.ndarray,
    closed: bool,
    refined: np.ndarray,
    is_input: np.ndarray | None,
    expect: Expect,
    precision: int,
) -> None:
    """The input's own points come out unchanged where the scheme promises it.

    Interpolating schemes keep every input point, every ``2**depth``-th refined point;
    the others keep the ends of an open polyline. With simplify, the kept points are a
    subsequence of the input's. ``is_input`` (the curvature table's column) must flag
    exactly those places; without a table they are found from ``expect``. Points are
    compared as written (``precision`` decimals): equal text means an unchanged point.
    """
    given = gate(given, closed)
    n, m = len(given), len(refined)
    if not expect.interpolating:
        places = [] if closed else [0, m - 1]
    else:
        if expect.depth is not None:
            step = 2**expect.depth
        elif expect.simplified:  # both the depth and the kept count are unknown
            assert is_input is not None, f"{polyline}: simplify with depth auto needs a table"
            flagged = np.flatnonzero(is_input)
            step = int(flagged[1] - flagged[0]) if len(flagged) > 1 else max(m, 1)
        else:
            step = (m - (0 if closed else 1)) // max(n - (0 if closed else 1), 1)
        assert step > 0 and step & (step - 1) == 0, f"{polyline}: input every {step} points"
        places = list(range(0, m, step))
    if is_input is not None:
        assert np.flatnonzero(is_input).tolist() == places, f"{polyline}: is_input"
    kept = refined[places]
    written = rounded(given, precision)[:, : refined.shape[1]]
    if not expect.simplified:
        whole = written if expect.interpolating else written[[0, -1]][: len(places)]
        assert np.array_equal(kept, whole), f"{polyline}: input points changed"
        return
    at = 0  # simplify keeps a subsequence of the input points
    for point in kept:
        while at < n and not np.array_equal(written[at], point):
            at += 1
        assert at < n, f"{polyline}: {point.tolist()} is not an input point"
        at += 1
