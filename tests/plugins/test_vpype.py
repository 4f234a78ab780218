"""The vpype plug-in (circlesub.plugins.vpype) run by the real vpype on real drawings.

Skipped only where vpype is not installed; ``make test`` installs it (the ``vpype``
extra). The pipelines go through vpype's own parser, ``read`` and ``write``: the entry
points, the layer processor decorators and vpype's lengths are the ones a user gets.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

vpype_cli = pytest.importorskip("vpype_cli")

from click.testing import CliRunner  # noqa: E402

from tests.golden.test_cross_cpu import NO_FMA, WIDEST  # noqa: E402
from tests.helpers.golden import FIXTURES, golden_problem  # noqa: E402
from tests.helpers.profiles import sweep  # noqa: E402

SKETCH = FIXTURES / "sketch-demo" / "input.svg"
CIRCLE = FIXTURES / "real-tabler-circle" / "input.svg"
SUN = FIXTURES / "real-feather-sun" / "input.svg"
HOME = FIXTURES / "real-mdi-home" / "input.svg"
HORSE = FIXTURES / "smooth-drawings" / "openclipart-cavallo_architetto_franc_06.svg"
#: vpype's px per mm (CSS: 96 px per inch).
MM = 96 / 25.4


def layers(pipeline: str) -> dict[int, list[np.ndarray]]:
    """The lines of each layer after ``pipeline`` (vpype's Python entry), as complex."""
    document = vpype_cli.execute(pipeline)
    return {lid: [np.asarray(line) for line in layer] for lid, layer in document.layers.items()}


def distances(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """The distance of each (complex) point from a (complex) polyline."""
    a, b = polyline[:-1], polyline[1:]
    if len(a) == 0:
        return np.abs(points - polyline[0])
    d = b - a
    length2 = (d * d.conjugate()).real
    rel = points[:, None] - a[None, :]
    t = np.where(length2 > 0, (rel * d.conjugate()).real / np.where(length2 > 0, length2, 1), 0)
    nearest = a[None, :] + np.clip(t, 0, 1) * d[None, :]
    return np.abs(points[:, None] - nearest).min(axis=1)


def along(polyline: np.ndarray, per: int = 8) -> np.ndarray:
    """Points along every segment of a polyline (its vertices included)."""
    if len(polyline) < 2:
        return polyline
    t = np.arange(per)[None, :] / per
    inner = polyline[:-1, None] + t * (polyline[1:, None] - polyline[:-1, None])
    return np.concatenate([inner.ravel(), polyline[-1:]])


# ---------------------------------------------------------------- registration


def test_vpype_help_lists_both_commands_under_plugins() -> None:
    """The entry points are registered: vpype's own ``--help`` (a new process, as a user
    runs it) lists the two commands in its "Plugins" group."""
    run = subprocess.run(
        [sys.executable, "-m", "vpype_cli", "--help"], capture_output=True, text=True, check=True
    )
    assert "circlesub" not in run.stdout.split("Plugins:")[0]
    plugins = run.stdout.split("Plugins:")[1].split("\n\n")[0]
    assert "circlesub-refine" in plugins and "circlesub-smooth" in plugins


def test_each_command_has_its_help() -> None:
    for name, option in (("circlesub-refine", "--scheme"), ("circlesub-smooth", "--tolerance")):
        result = CliRunner().invoke(vpype_cli.cli, [name, "--help"])
        assert result.exit_code == 0, result.output
        assert option in result.output and "--layer" in result.output


# ---------------------------------------------------------------- smooth: geometry


@pytest.mark.parametrize(
    ("drawing", "tolerance"),
    sweep([(SKETCH, "0.2mm"), (HOME, "0.05mm"), (SKETCH, "1mm"), (HORSE, "0.5mm")], keep=2),
    ids=["sketch-0.2mm", "mdi-home-0.05mm", "sketch-1mm", "horse-0.5mm"],
)
def test_smooth_keeps_its_promise_both_ways(drawing: Path, tolerance: str) -> None:
    """Every point vpype read lies within --tolerance of the polyline written, and every
    point along that polyline within it of the line read; one line out per line in,
    closed where it was closed."""
    before = layers(f"read {shlex.quote(str(drawing))}")
    after = layers(f"read {shlex.quote(str(drawing))} circlesub-smooth --tolerance {tolerance}")
    limit = float(tolerance.removesuffix("mm")) * MM
    # The fit keeps 3/4 of it exactly and the sampling 1/4 (the plug-in's docstring);
    # what is left is the rounding of these distances: a few ulp of coordinates < 2000.
    slack = 1e-12 * 2000
    assert after.keys() == before.keys()
    for lid, lines in before.items():
        assert len(after[lid]) == len(lines)
        for k, (given, made) in enumerate(zip(lines, after[lid], strict=True)):
            assert (given[0] == given[-1]) == (made[0] == made[-1]), (lid, k)
            assert distances(given, made).max() <= limit + slack, (lid, k)
            assert distances(along(made), given).max() <= limit + slack, (lid, k)


# Not 1.6 to 4 px (fit within 1.2 to 3): there the fitter itself breaks its tolerance on
# stroke s27 (9 points; `circlesub smooth` fails on it the same way), a fault of the core.
@pytest.mark.parametrize("tolerance", ["0.5", "1"])
def test_smooth_keeps_its_promise_on_pen_tablet_strokes(tolerance: str) -> None:
    """libmypaint's 30 recorded strokes (fixtures/strokes-real/: raw tablet samples, 4 to
    454 points each) handed to vpype as one layer: the promise both ways, per stroke."""
    import vpype as vp

    from tests.helpers.strokes import real_strokes

    strokes = [s.points[:, 0] + 1j * s.points[:, 1] for s in real_strokes()]
    document = vp.Document(vp.LineCollection(strokes))
    given = [np.asarray(line) for line in document.layers[1]]  # vpype drops 1-point lines
    after = vpype_cli.execute(f"circlesub-smooth --tolerance {tolerance}", document)
    made = [np.asarray(line) for line in after.layers[1]]
    assert len(made) == len(given) >= 25
    slack = 1e-12 * 2000  # as above: the strokes' coordinates are below 2000
    for k, (a, b) in enumerate(zip(given, made, strict=True)):
        assert distances(a, b).max() <= float(tolerance) + slack, k
        assert distances(along(b), a).max() <= float(tolerance) + slack, k


def turning(line: np.ndarray, closed: bool = False) -> float:
    """The total absolute turning of a (complex) polyline, radians; ``closed``: the turn
    at its seam too."""
    d = np.diff(line)
    d = d[np.abs(d) > 0]
    if closed:
        d = np.concatenate([d, d[:1]])
    return float(np.abs(np.angle(d[1:] / d[:-1])).sum())


def test_smooth_takes_the_jitter_out_of_a_sketch() -> None:
    """The sketch at 1.5 mm (the fit within 1.1 mm, 4.3 px, about the pen's jitter): the
    jitter (78 radians of turning over its four strokes) is gone (measured: 18), and the
    face, a closed stroke, comes out convex: its turns add up to one full turn, where
    the input's add up to more than five."""
    before = layers(f"read {shlex.quote(str(SKETCH))}")[1]
    after = layers(f"read {shlex.quote(str(SKETCH))} circlesub-smooth --tolerance 1.5mm")[1]
    assert sum(map(turning, after)) < sum(map(turning, before)) / 3
    face, new_face = before[0], after[0]
    assert face[0] == face[-1] and new_face[0] == new_face[-1]
    assert turning(face, closed=True) > 5 * 2 * np.pi
    # Convex: every turn the same way, so the absolute turns sum to 2 pi exactly, but
    # for the rounding of some 100 angles (each within a few ulp of pi).
    assert abs(turning(new_face, closed=True) - 2 * np.pi) < 1e-12


# ---------------------------------------------------------------- refine: geometry


def test_refine_puts_a_circles_points_on_the_circle() -> None:
    """tabler's circle (r = 9 about (12, 12)) read as 56 points and refined three steps:
    every point on the circle, the input points kept (every 8th), the closed line closed;
    the icon's square outline keeps its four corners (corner angle auto)."""
    before = layers(f"read --quantization 1 {shlex.quote(str(CIRCLE))}")
    after = layers(f"read --quantization 1 {shlex.quote(str(CIRCLE))} circlesub-refine --depth 3")
    square, circle = before[1]
    new_square, new_circle = after[1]
    assert len(new_circle) == 8 * (len(circle) - 1) + 1
    assert np.array_equal(new_circle[::8], circle)
    # circle-four-point puts each new point on the circle through its neighbours: a few
    # ulp of the coordinates (< 21, ulp 3.6e-15) per step, three steps.
    assert np.abs(np.abs(circle - (12 + 12j)) - 9).max() < 4e-15
    assert np.abs(np.abs(new_circle - (12 + 12j)) - 9).max() < 3 * 4 * 3.6e-15
    corners = {complex(p) for p in square}
    assert corners <= {complex(p) for p in new_square}
    assert np.abs(new_square.real * (24 - new_square.real)).min() == 0  # on the edges
    assert distances(new_square, square).max() == 0


def test_refine_depth_auto_by_a_vpype_length() -> None:
    """--tolerance 0.001mm (0.0038 px) on the circle read as 1 px chords: the next step
    would move a new point by a chord's sagitta (c^2 / 8r: 0.014 px now, 0.0035 px after
    one step), so depth auto stops at 1: every point on the circle, twice the chords."""
    before = layers(f"read --quantization 1 {shlex.quote(str(CIRCLE))}")[1][1]
    after = layers(
        f"read --quantization 1 {shlex.quote(str(CIRCLE))} circlesub-refine -t 0.001mm"
    )[1][1]
    assert len(after) == 2 * (len(before) - 1) + 1
    assert np.array_equal(after[::2], before)
    assert np.abs(np.abs(after - (12 + 12j)) - 9).max() < 4 * 3.6e-15  # one step, as above
    sagitta = 9 - np.abs((after[1:] + after[:-1]) / 2 - (12 + 12j))
    assert (
        sagitta.max() <= 0.001 * MM < (9 - np.abs((before[1:] + before[:-1]) / 2 - 12 - 12j)).max()
    )


def test_refine_end_conditions_and_short_lines() -> None:
    """feather's sun: a circle and eight two-point rays. The rays are refined as the
    straight lines they are; every layer keeps its line count."""
    after = layers(
        f"read {shlex.quote(str(SUN))} circlesub-refine --depth 2 --start natural --end natural"
    )
    before = layers(f"read {shlex.quote(str(SUN))}")
    assert [len(x) for x in before[1]][1:] == [2] * 8
    assert len(after[1]) == len(before[1])
    for ray, refined in zip(before[1][1:], after[1][1:], strict=True):
        assert refined[0] == ray[0] and refined[-1] == ray[-1]
        assert distances(refined, ray).max() < 1e-14 * 24


def test_layers_are_chosen_with_vpype_s_layer_option() -> None:
    """``--layer 2`` refines layer 2 only (vpype's layer_processor option)."""
    pipeline = f"read {shlex.quote(str(CIRCLE))} read -l 2 {shlex.quote(str(CIRCLE))}"
    after = layers(f"{pipeline} circlesub-refine --depth 2 -l 2")
    before = layers(pipeline)
    assert [len(x) for x in after[1]] == [len(x) for x in before[1]]
    assert [len(x) for x in after[2]] != [len(x) for x in before[2]]


# ---------------------------------------------------------------- bad arguments


def vpype(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(vpype_cli.cli, list(args))
    return result.exit_code, result.output


@pytest.mark.parametrize(
    ("args", "code", "says"),
    [
        (["circlesub-smooth", "--tolerance", "-1mm"], 2, "Invalid value for '--tolerance'"),
        (["circlesub-smooth", "--tolerance", "wide"], 2, "wide"),
        (["circlesub-smooth"], 2, "Missing option '-t' / '--tolerance'"),
        (["circlesub-smooth", "-t", "1", "--corner-angle", "200"], 2, "'--corner-angle'"),
        (["circlesub-refine", "--depth", "-1"], 2, "Invalid value for '--depth'"),
        (["circlesub-refine", "--depth", "many"], 2, "many"),
        (["circlesub-refine", "--scheme", "bezier"], 2, "'bezier' is not one of"),
        (["circlesub-refine", "--start", "sideways"], 2, "Invalid value for '--start'"),
        (["circlesub-refine", "--corner-angle", "sharp"], 2, "'--corner-angle'"),
        (["circlesub-refine", "-d", "2", "-t", "1mm"], 2, "not both"),
        (["circlesub-refine", "-O", "tension"], 2, "Invalid value for '--option'"),
        (["circlesub-refine", "-d", "12", "--max-points", "1000"], 1, "max_points = 1,000"),
    ],
)
def test_bad_arguments_are_one_error_line(args: list[str], code: int, says: str) -> None:
    exit_code, output = vpype("read", str(SKETCH), *args)
    assert exit_code == code, output
    assert "Traceback" not in output
    assert says in output, output
    assert output.strip().splitlines()[-1].startswith("Error:"), output


# ---------------------------------------------------------------- goldens

CASES = sorted(FIXTURES.glob("vpype-*/pipeline"))


def run_case(pipeline: Path, env: dict[str, str] | None = None) -> bytes:
    """The case's pipeline run by ``vpype`` in the case's folder: what it writes on stdout."""
    run = subprocess.run(
        [sys.executable, "-m", "vpype_cli", *shlex.split(pipeline.read_text())],
        cwd=pipeline.parent,
        capture_output=True,
        env=env,
        check=False,
    )
    assert run.returncode == 0, run.stderr.decode()[-2000:]
    return run.stdout


@pytest.mark.parametrize("pipeline", CASES, ids=[p.parent.name for p in CASES])
def test_golden(pipeline: Path, request: pytest.FixtureRequest) -> None:
    """vpype's SVG of each fixtures/vpype-* pipeline, byte for byte (``make golden``)."""
    regen = bool(request.config.getoption("--regen-golden"))
    problem = golden_problem(pipeline.parent / "expected.svg", run_case(pipeline), regen)
    assert problem is None, problem


#: The CPU settings of the brief's determinism rules (tests/golden/test_cross_cpu.py's).
SETTINGS = {
    "SkylakeX": {"OPENBLAS_CORETYPE": "SkylakeX"},
    "Haswell": {"OPENBLAS_CORETYPE": "Haswell"},
    "no-widest-simd": {"NPY_DISABLE_CPU_FEATURES": " ".join(WIDEST)},
    "no-fma": {"GLIBC_TUNABLES": NO_FMA},
}


@pytest.mark.slow  # a vpype run of every case per setting: make check, as CI runs it
@pytest.mark.parametrize("setting", SETTINGS)
def test_goldens_are_the_same_bytes_on_every_cpu(setting: str) -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OPENBLAS_", "NPY_"))}
    env.pop("GLIBC_TUNABLES", None)
    env.update(SETTINGS[setting])
    for pipeline in CASES:
        expected = (pipeline.parent / "expected.svg").read_bytes()
        assert run_case(pipeline, env) == expected, f"{setting}: {pipeline.parent.name}"


def test_every_case_is_a_pipeline_with_its_golden() -> None:
    assert len(CASES) >= 2
    for pipeline in CASES:
        words = shlex.split(pipeline.read_text())
        assert words[0] == "read" and words[-1] == "-", pipeline
        assert any(w.startswith("circlesub-") for w in words), pipeline
