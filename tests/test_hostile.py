"""Hostile input at the command line: safe parsing, size limits, nothing lost, signals.

The readers and the config are tested alone in test_readers.py and test_config.py; here
the whole ``circlesub refine`` runs, in process (CliRunner) or as a subprocess (signals).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner, Result

from circlesub.main import cli

ROOT = Path(__file__).resolve().parents[1]
SECRET = "CIRCLESUB-TOP-SECRET-31337"
ARC = "x,y\n0,0\n1,0.5\n2,0.6\n3,0.5\n4,0\n"
SVG_NS = 'xmlns="http://www.w3.org/2000/svg"'


def refine(*args: str | Path, stdin: bytes | None = None) -> Result:
    return CliRunner().invoke(cli, ["refine", *map(str, args)], input=stdin)


def one_error_line(result: Result) -> str:
    """The single stderr line of a failed run, after checking there is no traceback."""
    assert result.exit_code in (1, 2), (result.exit_code, result.stderr)
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("circlesub: error: ")
    return lines[0]


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.rglob(".circlesub-*"))


def snapshot(directory: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()
    }


@pytest.fixture
def arc(tmp_path: Path) -> Path:
    path = tmp_path / "arc.csv"
    path.write_text(ARC)
    return path


# ------------------------------------------------------------------ XML


def billion_laughs(levels: int = 10) -> str:
    lol = "".join(f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, levels))
    return (
        f'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY lol0 "lol">{lol}]>'
        f'<svg {SVG_NS}><path id="&lol{levels - 1};" d="M0 0 L1 1 L2 0"/></svg>'
    )


def quadratic_blowup() -> str:
    big = "x" * 100_000
    return (
        f'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY a "{big}">]>'
        f'<svg {SVG_NS}><path id="{"&a;" * 20_000}" d="M0 0 L1 1"/></svg>'
    )


@pytest.mark.parametrize("bomb", [billion_laughs, quadratic_blowup])
def test_entity_bombs_are_refused_fast(tmp_path: Path, bomb) -> None:
    source = tmp_path / "bomb.svg"
    source.write_text(bomb())
    out = tmp_path / "out.svg"
    start = time.perf_counter()
    result = refine(source, "-o", out)
    elapsed = time.perf_counter() - start
    assert one_error_line(result) == (
        f"circlesub: error: {source}: DTDs and entities are not accepted (safety)"
    )
    assert elapsed < 2.0  # generous: expanding the bomb would take minutes and gigabytes
    assert not out.exists()


def external_entities(uri: str) -> dict[str, str]:
    path = '<path id="&xxe;" d="M0 0 L1 1 L2 0"/>'
    return {
        "general": f'<!DOCTYPE svg [<!ENTITY xxe SYSTEM "{uri}">]><svg {SVG_NS}>{path}</svg>',
        "parameter": (
            f'<!DOCTYPE svg [<!ENTITY % xxe SYSTEM "{uri}"> %xxe;]>'
            f'<svg {SVG_NS}><path d="M0 0 L1 1"/></svg>'
        ),
        "external-dtd": (
            f'<!DOCTYPE svg SYSTEM "{uri}"><svg {SVG_NS}><path d="M0 0 L1 1"/></svg>'
        ),
        "in-attribute-default": (
            f'<!DOCTYPE svg [<!ENTITY xxe SYSTEM "{uri}">'
            '<!ATTLIST path id CDATA "&xxe;">]>'
            f'<svg {SVG_NS}><path d="M0 0 L1 1"/></svg>'
        ),
    }


@pytest.mark.parametrize("kind", ["general", "parameter", "external-dtd", "in-attribute-default"])
@pytest.mark.parametrize("output", ["file", "stdout"])
def test_external_entities_never_leak_a_local_file(tmp_path: Path, kind: str, output: str) -> None:
    secret = tmp_path / "private" / "passwords.txt"
    secret.parent.mkdir()
    secret.write_text(SECRET + "\n")
    source = tmp_path / "xxe.svg"
    source.write_text(external_entities(secret.as_uri())[kind])
    out, curvature = tmp_path / "out.svg", tmp_path / "curvature.csv"
    args = ["-o", out, "--curvature", curvature] if output == "file" else ["-o", "-"]
    result = refine(source, *args)
    line = one_error_line(result)
    assert line == f"circlesub: error: {source}: DTDs and entities are not accepted (safety)"
    everything = result.stdout + result.stderr
    assert SECRET not in everything
    assert "passwords" not in everything and "private" not in everything
    assert not out.exists() and not curvature.exists()


def test_xinclude_is_not_processed(tmp_path: Path) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text(SECRET)
    source = tmp_path / "xi.svg"
    source.write_text(
        f'<svg {SVG_NS} xmlns:xi="http://www.w3.org/2001/XInclude">'
        f'<path id="p" d="M0 0 L1 1 L2 0"/><xi:include href="{secret}" parse="text"/></svg>'
    )
    result = refine(source, "-o", "-", "--format", "csv")
    assert result.exit_code == 0, result.stderr
    assert SECRET not in result.stdout + result.stderr


def test_deeply_nested_svg_gives_a_result_not_a_crash(tmp_path: Path) -> None:
    depth = 50_000
    source = tmp_path / "deep.svg"
    source.write_text(
        f"<svg {SVG_NS}>"
        + "<g>" * depth
        + '<path d="M0 0 L1 1 L2 0"/>'
        + "</g>" * depth
        + "</svg>"
    )
    result = refine(source, "-o", "-", "--format", "csv", "--depth", "1")
    if result.exit_code:  # a refusal is fine, a traceback is not
        one_error_line(result)
    else:
        assert result.stdout.startswith("polyline,index,x,y")


# ------------------------------------------------------------------ YAML


@pytest.mark.parametrize(
    "tag",
    [
        '!!python/object/apply:os.system ["touch {marker}"]',
        '!!python/object/apply:subprocess.call [["touch", "{marker}"]]',
        "!!python/object/new:os.system [touch {marker}]",
        '!!python/name:os.system ""',
        "!!python/module:os",
    ],
)
def test_yaml_tags_never_run_code(tmp_path: Path, arc: Path, tag: str) -> None:
    marker = tmp_path / "pwned"
    config = tmp_path / "config.yaml"
    config.write_text(f"depth: {tag.format(marker=marker)}\n")
    out = tmp_path / "out.svg"
    result = refine(arc, "-c", config, "-o", out)
    line = one_error_line(result)
    assert result.exit_code == 2
    assert line.startswith(f"circlesub: error: {config}:1: invalid YAML: tag !!python/")
    assert not marker.exists()
    assert not out.exists()


def test_yaml_alias_bomb_is_harmless(tmp_path: Path, arc: Path) -> None:
    """A "billion laughs" of YAML aliases: PyYAML shares the nodes, the config refuses them."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    config = tmp_path / "config.yaml"
    config.write_text("\n".join(lines) + "\n")
    start = time.perf_counter()
    line = one_error_line(refine(arc, "-c", config, "-o", tmp_path / "out.svg"))
    assert time.perf_counter() - start < 2.0
    assert "unknown key 'a0'" in line


# ------------------------------------------------------------------ size limits


def test_input_over_max_bytes_is_refused_before_reading(tmp_path: Path) -> None:
    big = tmp_path / "huge.csv"
    with big.open("wb") as f:  # sparse where the file system allows: cheap to make
        f.write(b"x,y\n")
        f.truncate(256 * 2**20 + 1)
    line = one_error_line(refine(big, "-o", tmp_path / "out.svg"))
    assert line == (
        f"circlesub: error: {big}: input is 268,435,457 bytes, over the limit of "
        "268,435,456 bytes (raise limits.max_bytes in the config)"
    )


def test_size_limits_are_configurable(tmp_path: Path, arc: Path) -> None:
    size = len(ARC)
    small = tmp_path / "small.yaml"
    small.write_text(f"limits:\n  max_bytes: {size - 1}\n")
    assert one_error_line(refine(arc, "-c", small, "-o", tmp_path / "a.svg")) == (
        f"circlesub: error: {arc}: input is {size} bytes, over the limit of {size - 1} bytes "
        "(raise limits.max_bytes in the config)"
    )
    exact = tmp_path / "exact.yaml"
    exact.write_text(f"limits:\n  max_bytes: {size}\n  max_points: 5\n")
    assert refine(arc, "-c", exact, "-o", tmp_path / "b.svg").exit_code == 0
    few = tmp_path / "few.yaml"
    few.write_text("limits:\n  max_points: 4\n")
    assert one_error_line(refine(arc, "-c", few, "-o", tmp_path / "c.svg")) == (
        f"circlesub: error: {arc}: 5 points, over the limit of 4 "
        "(raise limits.max_points in the config)"
    )
    assert not any((tmp_path / n).exists() for n in ("a.svg", "c.svg"))


def test_stdin_over_max_bytes(tmp_path: Path) -> None:
    config = tmp_path / "c.yaml"
    config.write_text("limits:\n  max_bytes: 10\n")
    result = refine("-", "--input-format", "csv", "-c", config, stdin=ARC.encode())
    assert one_error_line(result) == (
        "circlesub: error: <stdin>: input is over the limit of 10 bytes "
        "(raise limits.max_bytes in the config)"
    )
    assert result.stdout == ""


def test_output_limit_is_checked_before_refining(arc: Path, tmp_path: Path) -> None:
    line = one_error_line(refine(arc, "--depth", "30", "-o", tmp_path / "out.svg"))
    assert "more than max_points = 20,000,000" in line
    assert "fits (or raise --max-points)" in line


# ------------------------------------------------------------------ nothing lost


def test_failed_run_leaves_existing_outputs_untouched(tmp_path: Path, arc: Path) -> None:
    out, curvature = tmp_path / "out.svg", tmp_path / "curvature.csv"
    out.write_bytes(b"old svg")
    curvature.write_bytes(b"old curvature")
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n0,0\n1,oops\n")
    before = snapshot(tmp_path)
    one_error_line(refine(bad, "-o", out, "--curvature", curvature))
    assert snapshot(tmp_path) == before


def test_success_writes_both_outputs(tmp_path: Path, arc: Path) -> None:
    out, curvature = tmp_path / "out.svg", tmp_path / "curvature.csv"
    out.write_bytes(b"old svg")
    curvature.write_bytes(b"old curvature")
    result = refine(arc, "-o", out, "--curvature", curvature)
    assert result.exit_code == 0, result.stderr
    assert out.read_bytes().startswith(b"<?xml") and curvature.read_bytes().startswith(b"poly")
    assert leftovers(tmp_path) == []


def test_one_bad_input_of_several_writes_nothing_with_strict(tmp_path: Path, arc: Path) -> None:
    outdir, curvdir = tmp_path / "out", tmp_path / "curv"
    outdir.mkdir()
    curvdir.mkdir()
    (outdir / "arc.svg").write_bytes(b"old arc")
    bad = tmp_path / "zbad.json"
    bad.write_text('{"polylines": [{"points": [[0, 0], [1]]}]}')
    before = snapshot(tmp_path)
    args = ("-o", f"{outdir}/", "--curvature", f"{curvdir}/")
    line = one_error_line(refine(arc, bad, *args, "--strict"))
    assert line.startswith(f"circlesub: error: {bad}: polylines[0].points[1]")
    assert snapshot(tmp_path) == before  # arc.svg old, no arc-curvature.csv, no zbad.svg
    # Without --strict the good input is written, the bad one named, and the run fails.
    result = refine(arc, bad, *args)
    assert result.exit_code == 1 and f"circlesub: error: {bad}: " in result.stderr
    assert (outdir / "arc.svg").read_bytes() != b"old arc" and not (outdir / "zbad.svg").exists()


def test_missing_output_directory_is_found_before_reading(tmp_path: Path) -> None:
    """The directory is checked first: a long job does not fail only at its end."""
    bad = tmp_path / "bad.csv"
    bad.write_text("not, a, valid, header\n")  # would be exit 1 if it were read
    out = tmp_path / "out.svg"
    out.write_bytes(b"old")
    result = refine(bad, "-o", out, "--curvature", tmp_path / "nope" / "c.csv")
    assert one_error_line(result) == (
        f"circlesub: error: output directory does not exist: {tmp_path / 'nope'}"
    )
    assert result.exit_code == 2
    assert out.read_bytes() == b"old"


def test_write_failure_keeps_the_old_outputs(
    tmp_path: Path, arc: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from circlesub import atomic

    out, curvature = tmp_path / "out.svg", tmp_path / "curvature.csv"
    out.write_bytes(b"old svg")
    curvature.write_bytes(b"old curvature")
    real_fdopen = os.fdopen
    calls = []

    def disk_full_on_second(fd: int, *args: object, **kwargs: object):
        calls.append(fd)
        if len(calls) == 2:
            os.close(fd)
            raise OSError(28, "No space left on device")
        return real_fdopen(fd, *args, **kwargs)

    monkeypatch.setattr(atomic.os, "fdopen", disk_full_on_second)
    line = one_error_line(refine(arc, "-o", out, "--curvature", curvature))
    assert line == f"circlesub: error: {curvature}: cannot write output: No space left on device"
    assert (out.read_bytes(), curvature.read_bytes()) == (b"old svg", b"old curvature")
    assert leftovers(tmp_path) == []


def test_failure_writes_nothing_to_stdout(arc: Path) -> None:
    result = refine(arc, "--scheme", "chaikin", "--end", "not-a-knot", "-o", "-")
    one_error_line(result)
    assert result.stdout == ""


# ------------------------------------------------------------------ signals


def command() -> list[str]:
    script = Path(sys.executable).with_name("circlesub")
    return [str(script)] if script.exists() else [sys.executable, "-m", "circlesub"]


def catches(pid: int, signum: int) -> bool:
    """Whether process ``pid`` has a handler for ``signum`` (Linux: /proc/PID/status)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (signum - 1) & 1)
    return False


@pytest.fixture(scope="module")
def big_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A spiral of 50,000 points: at depth 5, 1.6 million points and 150 MB written."""
    t = np.linspace(0, 200, 50_000)
    path = tmp_path_factory.mktemp("big") / "spiral.csv"
    np.savetxt(
        path,
        np.column_stack((t * np.cos(t), t * np.sin(t))),
        "%.6f",
        ",",
        header="x,y",
        comments="",
    )
    return path


INTERRUPTED = (signal.SIGINT, 130, "circlesub: interrupted")
TERMINATED = (signal.SIGTERM, 128 + signal.SIGTERM, "circlesub: terminated by SIGTERM")
HUNG_UP = (signal.SIGHUP, 128 + signal.SIGHUP, "circlesub: terminated by SIGHUP")


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc (Linux)")
@pytest.mark.parametrize(
    ("signum", "code", "message", "when"),
    [
        pytest.param(*INTERRUPTED, "early", id="SIGINT-early"),
        pytest.param(*TERMINATED, "early", id="SIGTERM-early"),
        pytest.param(*HUNG_UP, "early", id="SIGHUP-early"),
        pytest.param(*INTERRUPTED, "writing", id="SIGINT-writing"),
        pytest.param(*TERMINATED, "writing", id="SIGTERM-writing"),
    ],
)
def test_signal_mid_run_keeps_the_old_outputs(
    tmp_path: Path, big_csv: Path, signum: int, code: int, message: str, when: str
) -> None:
    out, curvature = tmp_path / "out.svg", tmp_path / "curvature.csv"
    out.write_bytes(b"precious old svg\n")
    curvature.write_bytes(b"precious old curvature\n")
    before = snapshot(tmp_path)
    args = ["refine", str(big_csv), "--depth", "5", "-o", str(out), "--curvature", str(curvature)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with subprocess.Popen(
        [*command(), *args], stderr=subprocess.PIPE, stdout=subprocess.PIPE, env=env
    ) as child:
        try:
            # "early": once the run is inside atomic_outputs (its SIGTERM handler is
            # set): reading and refining then take a second, far more than the poll
            # step. "writing": once the first temporary file exists (writing 150 MB
            # takes a while too).
            deadline = time.monotonic() + 60
            while not (
                catches(child.pid, signal.SIGTERM) if when == "early" else leftovers(tmp_path)
            ):
                assert child.poll() is None, "the run ended before it could be interrupted"
                assert time.monotonic() < deadline
                time.sleep(0.002)
            child.send_signal(signum)
            stdout, stderr = child.communicate(timeout=60)
        finally:
            if child.poll() is None:
                child.kill()
                child.communicate()
    if child.returncode == 0 and when == "writing":  # the signal came after the renames
        pytest.skip("the run finished before the signal arrived (a slow machine?)")
    assert child.returncode == code, stderr
    assert stderr.decode().splitlines() == [message]
    assert stdout == b""
    assert snapshot(tmp_path) == before  # old outputs byte-identical, no temporaries
    assert leftovers(tmp_path) == []


# ------------------------------------------------------------------ the last resort


def test_a_bug_is_still_one_line_with_exit_70(
    arc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from circlesub import pipeline

    def broken(*args: object) -> None:
        raise ValueError("points must be\nfinite")

    monkeypatch.setattr(pipeline, "refine_documents", broken)
    out = tmp_path / "out.svg"
    result = refine(arc, "-o", out)
    assert result.exit_code == 70
    assert result.stderr.splitlines() == [
        "circlesub: error: internal error (ValueError: points must be finite); this is a bug, "
        "please report it with the output of 'circlesub --debug ...'"
    ]
    assert not out.exists()
    debug = CliRunner().invoke(cli, ["--debug", "refine", str(arc), "-o", str(out)])
    assert debug.exit_code == 70
    assert "Traceback" in debug.stderr and "ValueError" in debug.stderr


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (["--bogus"], "circlesub: error: --bogus: no such option (see 'circlesub --help')"),
        (["nope"], "circlesub: error: no such command 'nope' (see 'circlesub --help')"),
        (
            ["refine"],
            "circlesub: error: INPUT: missing argument (see 'circlesub refine --help')",
        ),
    ],
)
def test_usage_errors_are_one_line(args: list[str], line: str) -> None:
    result = CliRunner().invoke(cli, args)
    assert (result.exit_code, result.stderr.splitlines()) == (2, [line])


def test_help_and_version_are_untouched() -> None:
    bare = CliRunner().invoke(cli, [])
    assert bare.exit_code == 2 and "Usage: " in bare.output and "Commands:" in bare.output
    assert CliRunner().invoke(cli, ["refine", "--help"]).exit_code == 0
    assert CliRunner().invoke(cli, ["--version"]).exit_code == 0
