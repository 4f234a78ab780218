"""``smooth`` through the one job runner: several inputs with one bad (the good ones
written, the bad one named; ``--strict`` writes none), ``--jobs``, ``--check`` and
the memory guard."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner, Result

from circlesub.jobs import workers
from circlesub.main import cli
from tests.helpers.runs import inputs, one_error_line
from tests.helpers.strokes import circle, sample

#: A y value that is not a number: a read error on line 3.
BAD = "x,y\n0,0\n1,abc\n"


def stroke_csv(seed: int) -> str:
    """A jittery circle of radius 50, the first point varying with ``seed``."""
    points = sample(circle(), True, 120 + seed, 0.3, seed)
    return "polyline,x,y\n" + "".join(f"s,{x:.4f},{y:.4f}\n" for x, y in points)


def smooth(paths: list[str], out: Path, *args: str, make: bool = True) -> Result:
    if make:
        out.mkdir()
    return CliRunner().invoke(
        cli,
        ["smooth", *paths, "--tolerance", "1", "-o", f"{out}/", "--curvature", f"{out}/", *args],
    )


def written(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_a_bad_input_is_named_and_the_good_ones_written(tmp_path: Path) -> None:
    paths = inputs(tmp_path / "in", [stroke_csv(1), BAD, stroke_csv(2)])
    result = smooth(paths, tmp_path / "out")
    assert result.exit_code == 1
    lines = result.stderr.splitlines()
    assert lines[0] == f"circlesub: error: {paths[1]}:3: y is not a number: 'abc'"
    assert lines[1].startswith("circlesub: error: 1 of 3 inputs failed (named above)")
    assert len(lines) == 2
    assert sorted(written(tmp_path / "out")) == [
        "in0-curvature.csv", "in0.svg", "in2-curvature.csv", "in2.svg"
    ]  # fmt: skip
    alone = smooth([paths[0]], tmp_path / "alone")  # a directory for one input, too
    assert alone.exit_code == 0, alone.stderr
    assert written(tmp_path / "alone") == {
        k: v for k, v in written(tmp_path / "out").items() if k.startswith("in0")
    }


def test_strict_writes_none_when_one_input_fails(tmp_path: Path) -> None:
    paths = inputs(tmp_path / "in", [stroke_csv(1), BAD])
    line = one_error_line(smooth(paths, tmp_path / "out", "--strict"))
    assert line == f"circlesub: error: {paths[1]}:3: y is not a number: 'abc'"
    assert written(tmp_path / "out") == {}


def test_an_input_the_fit_refuses_is_named_and_the_others_written(tmp_path: Path) -> None:
    # A 3-d stroke: read, then refused by the fit (not by the reader).
    solid = "polyline,x,y,z\nz,0,0,0\nz,1,1,1\nz,2,0,2\n"
    paths = inputs(tmp_path / "in", [solid, stroke_csv(3)])
    result = smooth(paths, tmp_path / "out")
    assert result.exit_code == 1
    assert "polyline 'z': smooth works on 2-d strokes" in result.stderr.splitlines()[0]
    assert sorted(written(tmp_path / "out")) == ["in1-curvature.csv", "in1.svg"]


@pytest.mark.parametrize("jobs", ["2", "0"])
def test_jobs_give_the_bytes_and_the_lines_of_one_process(tmp_path: Path, jobs: str) -> None:
    paths = inputs(tmp_path / "in", [stroke_csv(k) for k in range(5)] + [BAD])
    one = smooth(paths, tmp_path / "one", "-v")
    shared = smooth(paths, tmp_path / "shared", "-v", "--jobs", jobs)
    assert one.exit_code == shared.exit_code == 1
    assert len(written(tmp_path / "one")) == 10
    assert written(tmp_path / "shared") == written(tmp_path / "one")
    assert shared.stderr == one.stderr  # shares answer in input order
    assert one.stderr.count("largest distance of an input point") == 5


@pytest.mark.skipif(not workers.CAN_FORK, reason="no safe fork here: one process")
def test_jobs_share_the_inputs_out(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from circlesub.jobs import smoothing

    seen: list[range] = []  # only this process's share: a worker's list is its own
    share = smoothing.share

    def noted(corner_angle: float, part: range, *args: object, **_: object) -> list[str]:
        seen.append(part)
        return share(corner_angle, part, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(smoothing, "share", noted)
    paths = inputs(tmp_path / "in", [stroke_csv(k) for k in range(4)])
    result = smooth(paths, tmp_path / "out", "--jobs", "2")
    assert result.exit_code == 0, result.stderr
    assert len(written(tmp_path / "out")) == 8
    assert len(seen) == 1 and 0 < len(seen[0]) < 4


def test_check_compares_every_input_and_exits_3_on_a_change(tmp_path: Path) -> None:
    paths = inputs(tmp_path / "in", [stroke_csv(1), stroke_csv(2)])
    assert smooth(paths, tmp_path / "out").exit_code == 0
    before = written(tmp_path / "out")
    same = smooth(paths, tmp_path / "out", "--check", make=False)
    assert same.exit_code == 0, same.stderr
    Path(paths[1]).write_text(stroke_csv(4))
    changed = smooth(paths, tmp_path / "out", "--check", "-j", "2", make=False)
    assert changed.exit_code == 3
    assert "in1.svg" in changed.stderr and "in0.svg" not in changed.stderr
    assert written(tmp_path / "out") == before


def test_strokes_of_every_input_are_the_bytes_of_each_alone(tmp_path: Path) -> None:
    """No state carries from one input to the next (each is fitted by itself)."""
    texts = [stroke_csv(5), stroke_csv(6)]
    paths = inputs(tmp_path / "in", texts)
    together = smooth(paths, tmp_path / "both")
    assert together.exit_code == 0, together.stderr
    for k, path in enumerate(paths):
        alone = CliRunner().invoke(
            cli, ["smooth", path, "--tolerance", "1", "-o", str(tmp_path / f"a{k}.svg")]
        )
        assert alone.exit_code == 0, alone.stderr
        alone_bytes = (tmp_path / f"a{k}.svg").read_bytes()
        assert alone_bytes == (tmp_path / "both" / f"in{k}.svg").read_bytes()


def test_an_input_too_big_for_the_memory_is_refused_before_its_fit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from circlesub.jobs import memory

    monkeypatch.setattr(memory, "_meminfo_kib", lambda key: 2048)  # 2 MiB available
    monkeypatch.setattr(memory, "_status_kib", lambda key: None)
    big = "polyline,x,y\n" + "".join(f"s,{k},{k % 7}\n" for k in range(1000))
    paths = inputs(tmp_path / "in", [stroke_csv(1), big])  # 121 and 1,000 points
    assert 121 * memory.SMOOTH < 2048 * 1024 < 1000 * memory.SMOOTH
    result = smooth(paths, tmp_path / "out")
    assert result.exit_code == 1
    assert result.stderr.splitlines()[0] == (
        f"circlesub: error: {paths[1]}: the job would need about 4.0 MB of memory for "
        "1,000 input points, and only 2.1 MB can be had; split the input"
    )
    assert sorted(written(tmp_path / "out")) == ["in0-curvature.csv", "in0.svg"]


#: Strokes at the ends of the float range (issue: exit 70 after numpy warnings).
EXTREME = {
    "huge": [[0, 0], [1e300, 2e300], [2e300, 1e300], [3e300, 3e300]],
    "near-max": [[0, 0], [1e308, 5e307], [1.7e308, 1e308], [3e307, 1.7e308]],
    "mixed": [[1e-300, 0], [1e300, 1e-300], [2e300, 5e299], [1e-300, 1e300]],
    "subnormal": [[0, 0], [1.5e-323, 3e-323], [3e-323, 1.5e-323], [4.4e-323, 4.4e-323]],
}


@pytest.mark.parametrize("name", sorted(EXTREME))
@pytest.mark.parametrize("tolerance", ["1e-320", "0.1", "1e300"])
def test_strokes_at_the_float_range_ends_are_smoothed_or_refused_in_one_line(
    tmp_path: Path, name: str, tolerance: str
) -> None:
    # Warnings are errors in the tests: a numpy warning would be exit 70 here.
    text = "x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in EXTREME[name])
    paths = inputs(tmp_path / "in", [text])
    out = tmp_path / "out"
    result = smooth(paths, out, "--tolerance", tolerance)
    assert result.exit_code in (0, 1), result.output
    if result.exit_code == 1:
        assert one_error_line(result).startswith(f"circlesub: error: {paths[0]}")
        assert written(out) == {}
    else:
        assert result.stderr == ""
        assert len(written(out)) == 2
