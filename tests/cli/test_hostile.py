"""Hostile input at the command line: safe parsing, size limits, nothing lost, signals.

The readers and the config are tested alone in test_readers.py and test_config.py; here
the whole ``circlesub refine`` runs, in process (CliRunner) or as a subprocess (signals).
"""

from __future__ import annotations

import io
import os
import signal
import stat
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner, Result

from circlesub.main import cli
from tests.helpers.profiles import examples
from tests.helpers.runs import count_elements, one_error_line

ROOT = Path(__file__).resolve().parents[2]
SECRET = "CIRCLESUB-TOP-SECRET-31337"
ARC = "x,y\n0,0\n1,0.5\n2,0.6\n3,0.5\n4,0\n"
SVG_NS = 'xmlns="http://www.w3.org/2000/svg"'


def refine(*args: str | Path, stdin: bytes | None = None) -> Result:
    return CliRunner().invoke(cli, ["refine", *map(str, args)], input=stdin)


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
def test_entity_bombs_are_refused_before_they_expand(
    tmp_path: Path, bomb, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Refused as the DTD declares the entity: no element of the body, where the
    references would expand (10**9 or 2 * 10**9 characters), is ever parsed."""
    source = tmp_path / "bomb.svg"
    source.write_text(bomb())
    out = tmp_path / "out.svg"
    built = count_elements(monkeypatch)
    result = refine(source, "-o", out)
    assert one_error_line(result) == (
        f"circlesub: error: {source}: DTDs and entities are not accepted (safety)"
    )
    assert built == []
    assert not out.exists()


def test_the_element_count_sees_a_document_parsed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The count above can fail: a harmless document builds its elements."""
    source = tmp_path / "fine.svg"
    source.write_text(f'<svg {SVG_NS}><g><path d="M0 0 L1 1 L2 0"/></g></svg>')
    built = count_elements(monkeypatch)
    assert refine(source, "-o", tmp_path / "out.svg").exit_code == 0
    assert [tag.rpartition("}")[2] for tag in built] == ["svg", "g", "path"]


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


def test_yaml_alias_bomb_is_harmless(
    tmp_path: Path, arc: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A "billion laughs" of YAML aliases: PyYAML shares the nodes, the config refuses them."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    config = tmp_path / "config.yaml"
    config.write_text("\n".join(lines) + "\n")
    from circlesub.config import yamlparse

    calls: list[object] = []
    real = yamlparse._Loader.construct_object

    def counted(self: yamlparse._Loader, node: object, deep: bool = False) -> object:
        calls.append(node)
        return real(self, node, deep=deep)

    monkeypatch.setattr(yamlparse._Loader, "construct_object", counted)
    line = one_error_line(refine(arc, "-c", config, "-o", tmp_path / "out.svg"))
    assert "unknown key 'a0'" in line
    # A work bound: one construction per node of the text (the mapping, its 10 keys and
    # 10 lists, their 9 + 9 * 9 items), not the 9**10 items the aliases stand for.
    assert 0 < len(calls) <= 1 + 10 + 10 + 9 + 9 * 9, len(calls)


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
    from circlesub.io import atomic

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


def default_sigint() -> None:
    """In the child: SIGINT and SIGHUP as in a terminal, even when pytest runs in the
    background (a shell's ``&`` starts it with SIGINT ignored, ``nohup`` with SIGHUP
    ignored, and children inherit that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


#: Seconds after which a child that neither reads its input nor ends is taken as hung:
#: a guard against a test that never ends, not a claim about speed.
HANG = 120.0


def open_once_read(fifo: Path, child: subprocess.Popen[bytes]) -> int:
    """The write end of the named pipe ``fifo``, opened once ``child`` has opened it to
    read (each end's open waits for the other's); the test fails if ``child`` never
    does (:data:`HANG`)."""
    opened: list[int] = []
    done = threading.Event()

    def open_writer() -> None:
        opened.append(os.open(fifo, os.O_WRONLY))
        done.set()

    threading.Thread(target=open_writer, daemon=True).start()
    if not done.wait(HANG):
        os.close(os.open(fifo, os.O_RDONLY | os.O_NONBLOCK))  # lets the thread's open end
        pytest.fail(f"the run never opened its input (exit code {child.poll()})")
    return opened[0]


INTERRUPTED = (signal.SIGINT, 130, "circlesub: interrupted")
TERMINATED = (signal.SIGTERM, 128 + signal.SIGTERM, "circlesub: terminated by SIGTERM")
HUNG_UP = (signal.SIGHUP, 128 + signal.SIGHUP, "circlesub: terminated by SIGHUP")


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc (Linux)")
@pytest.mark.parametrize(
    ("signum", "code", "message"),
    [
        pytest.param(*INTERRUPTED, id="SIGINT"),
        pytest.param(*TERMINATED, id="SIGTERM"),
        pytest.param(*HUNG_UP, id="SIGHUP"),
    ],
)
def test_signal_mid_run_keeps_the_old_outputs(
    tmp_path: Path, signum: int, code: int, message: str
) -> None:
    """A signal mid-run: one line, the signal's exit code, the old outputs untouched.

    The input is a named pipe that the test opens but never writes, so the run waits in
    reading it. Opening a pipe's write end returns once its read end is open too: by
    then the run has set its handlers (before the command starts), so no race and no
    waiting on the clock. A signal while the outputs are being written is
    test_atomic.py's test_signal_to_blocked_process.
    """
    source = tmp_path / "input.csv"
    os.mkfifo(source)
    out, curvature = tmp_path / "out.svg", tmp_path / "curvature.csv"
    out.write_bytes(b"precious old svg\n")
    curvature.write_bytes(b"precious old curvature\n")
    before = snapshot(tmp_path)
    args = ["refine", str(source), "-o", str(out), "--curvature", str(curvature)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with subprocess.Popen(
        [*command(), *args],
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        env=env,
        preexec_fn=default_sigint,
    ) as child:
        writer = None
        try:
            writer = open_once_read(source, child)
            assert catches(child.pid, signal.SIGTERM) and catches(child.pid, signum)
            child.send_signal(signum)
            stdout, stderr = child.communicate(timeout=HANG)
        finally:
            if writer is not None:
                os.close(writer)
            if child.poll() is None:
                child.kill()
                child.communicate()
    assert child.returncode == code, stderr
    assert stderr.decode().splitlines() == [message]
    assert stdout == b""
    assert snapshot(tmp_path) == before  # old outputs byte-identical, no temporaries
    assert leftovers(tmp_path) == []


# ------------------------------------------------------------------ echoed text

#: What an error line may reach whatever the user typed: the message, the lists of
#: valid keys or names it gives, and every echoed key or value cut to about 60.
LINE_BOUND = 400
HUGE = "k" * 100_000  # as the options' values below: far past any bound of a line
HALF = HUGE[:40_000]


@pytest.mark.parametrize(
    ("yaml", "place"),
    [
        (f"? {HUGE}\n: 1\n", "cfg.yaml:1: kkkkk"),
        (f"limits:\n  ? {HUGE}\n  : 1\n", "cfg.yaml:2: limits.kkkkk"),
        (f"options:\n  ? {HUGE}\n  : 1\n", "cfg.yaml:2: options.kkkkk"),
        (f"polylines:\n  ? {HUGE}\n  : {{depth: x}}\n", "cfg.yaml:3: polylines.kkkkk"),
        (f"polylines:\n  a:\n    ? {HUGE}\n    : 1\n", "cfg.yaml:3: polylines.a.kkkkk"),
        (f"? {HALF}\n: 1\n? {HALF}\n: 2\n", "cfg.yaml:3: kkkkk"),  # a duplicate key
        (f"depth: !{HUGE} 1\n", "cfg.yaml:1: invalid YAML: tag !kkkkk"),
        (f"depth: *{HUGE}\n", "cfg.yaml:1: invalid YAML: found undefined alias 'kkkkk"),
        (f"end_conditions:\n  start: {{type: {HUGE}}}\n", "cfg.yaml:2: end_conditions"),
        (f"scheme: four-point\noptions:\n  tension: {HUGE}\n", "cfg.yaml:3: options"),
        (f"scheme: circle-four-point\noptions:\n  placement: {HUGE}\n", "cfg.yaml:3: options"),
    ],
)
def test_a_huge_config_key_or_value_is_cut_in_the_message(
    tmp_path: Path, arc: Path, yaml: str, place: str
) -> None:
    """A huge key is cut in the message's place as values are (a megabyte key used to be
    echoed whole: a 1,000,267-byte line), and so is a huge value in the core's messages."""
    config = tmp_path / "cfg.yaml"
    config.write_text(yaml)
    line = one_error_line(refine(arc, "-c", config, "-o", tmp_path / "out.svg"))
    assert len(line) < LINE_BOUND, line[:500]
    assert line.removeprefix(f"circlesub: error: {tmp_path}/").startswith(place)
    assert "..." in line


@pytest.mark.parametrize(
    "args",
    [
        ["--start", "s" * 100_000],
        ["--end", "fixed-direction:" + "x" * 100_000],
        ["--depth", "s" * 100_000],
        ["--depth", "ab " * 40_000],  # many short words
        ["--format", "s" * 100_000],
        ["--jobs", "s" * 100_000],
        ["--" + "s" * 100_000],
        ["-O", "s" * 100_000],
        ["--scheme", "four-point", "-O", "tension=" + "s" * 100_000],
        ["-O", "s" * 100_000 + "=1"],
    ],
    ids=[
        "start",
        "end",
        "depth",
        "depth-words",
        "format",
        "jobs",
        "option",
        "O",
        "O-value",
        "O-key",
    ],
)
def test_a_huge_option_value_is_cut_in_the_message(
    tmp_path: Path, arc: Path, args: list[str]
) -> None:
    """Option values, and click's own usage errors (an unknown option, a bad integer),
    are cut as config values are."""
    line = one_error_line(refine(arc, *args, "-o", tmp_path / "out.svg"))
    assert len(line) < LINE_BOUND, line[:500]
    assert "..." in line


@pytest.mark.parametrize("where", ["input", "config", "output"])
def test_a_path_longer_than_any_file_has_is_elided_in_the_message(
    tmp_path: Path, arc: Path, where: str
) -> None:
    """A 100,000-character path (no file has one: PATH_MAX is 4,096) is named by its start
    and end, the line bounded, not echoed whole."""
    long = str(tmp_path / ("p" * 100_000))
    args = {
        "input": [long],
        "config": [arc, "-c", long],
        "output": [arc, "-o", f"{long}/out.svg"],
    }[where]
    line = one_error_line(refine(*args))
    assert len(line) < 2 * 4096 + LINE_BOUND
    assert f"{tmp_path}/ppp" in line and "ppp ... ppp" in line


# ------------------------------------------------------------------ Ctrl-C at start-up

#: A sitecustomize sending its process SIGINT at the Nth import (CIRCLESUB_TEST_KICK)
#: once circlesub's package has begun: a Ctrl-C landing at each point of start-up in
#: turn, found by counting rather than by the clock. Before the package's first line
#: (Python's own start-up, its site and .pth files) a Ctrl-C gets Python's traceback
#: whatever the program does (docs/formats.md); from there on it must be one line.
KICK = """
import os, sys
class Kick:
    count = 0
    def find_spec(self, name, path=None, target=None):
        if "circlesub" in sys.modules:
            Kick.count += 1
            if Kick.count == int(os.environ["CIRCLESUB_TEST_KICK"]):
                os.kill(os.getpid(), 2)
        return None
sys.meta_path.insert(0, Kick())
"""

#: The imports at which to send it: each of the first ones (the package, circlesub.main,
#: click), then some among the command's own (a tiny refine makes some 200).
KICKS = [*range(1, 11), 16, 30, 60, 100]


@pytest.mark.parametrize("entry", ["script", "module"])
def test_ctrl_c_anywhere_in_start_up_is_one_line(tmp_path: Path, arc: Path, entry: str) -> None:
    """SIGINT at any import from circlesub's first line on: ``circlesub: interrupted``,
    exit 130, no traceback (one landed while circlesub.main loaded: 1 in 16 Ctrl-C's in
    the first 0.3 s printed one)."""
    (tmp_path / "sitecustomize.py").write_text(KICK)
    script = Path(sys.executable).with_name("circlesub")
    if entry == "script" and not script.exists():
        pytest.skip("no console script beside this interpreter")
    program = [str(script)] if entry == "script" else [sys.executable, "-m", "circlesub"]
    args = [*program, "refine", str(arc), "-o", str(tmp_path / "out.svg")]

    def interrupted(kick: int) -> tuple[int, int, str]:
        env = {**os.environ, "PYTHONPATH": str(tmp_path), "CIRCLESUB_TEST_KICK": str(kick)}
        done = subprocess.run(
            args, env=env, capture_output=True, preexec_fn=default_sigint, timeout=HANG
        )
        return kick, done.returncode, done.stderr.decode()

    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as pool:  # two at a time: the machine's two cores
        runs = list(pool.map(interrupted, KICKS))
    assert [run for run in runs if run[1:] != (130, "circlesub: interrupted\n")] == []
    assert not (tmp_path / "out.svg").exists()


# ------------------------------------------------------------------ concurrent runs

#: Runs circlesub with os.replace and os.fsync wrapped to force the interleaving that
#: mixes two runs' pairs: FIRST renames its first output, then waits for SECOND (ready:
#: its temporaries fsynced) to rename both of its outputs, then renames its second one.
#: Without a lock that leaves SECOND's out.svg beside FIRST's curv.csv; with the lock,
#: the one that took it second waits on it, the other gives up waiting (RACE_WAIT) and
#: both commit whole.
RACE = """
import os, runpy, sys, time
role, marks, wait = sys.argv.pop(1), sys.argv.pop(1), float(sys.argv.pop(1))
real_replace, real_fsync, renamed, synced = os.replace, os.fsync, [0], [0]
def mark(name):
    open(os.path.join(marks, name), "w").close()
def wait_for(name, limit):
    end = time.monotonic() + limit
    while not os.path.exists(os.path.join(marks, name)) and time.monotonic() < end:
        time.sleep(0.002)
def fsync(fd):
    real_fsync(fd)
    synced[0] += 1
    if role == "second" and synced[0] == 2 and not renamed[0]:
        mark("second-ready")
def replace(src, dst):
    if role == "second" and not renamed[0]:
        wait_for("first-renamed", wait)  # unless SECOND holds the lock, FIRST waiting
    real_replace(src, dst)
    renamed[0] += 1
    if role == "first" and renamed[0] == 1:
        mark("first-renamed")
        wait_for("second-ready", 60)
        wait_for("second-done", wait)
    if role == "second" and renamed[0] == 2:
        mark("second-done")
os.replace, os.fsync = replace, fsync
sys.argv[0] = "circlesub"
runpy.run_module("circlesub", run_name="__main__", alter_sys=True)
"""

#: Seconds one run waits for the other's renames: long enough for them (milliseconds)
#: when no lock holds it back; with the lock, each run of the test waits this long.
RACE_WAIT = 0.3


def test_concurrent_runs_commit_one_after_the_other(tmp_path: Path) -> None:
    """Two runs with different inputs writing the same out.svg and curv.csv at once:
    the pair on disk comes from one run (the renames are serialised by a lock on the
    output directory), never out.svg of one beside curv.csv of the other."""
    sources = []
    for k, text in enumerate([ARC, ARC.replace("0.6", "0.9")]):
        sources.append(tmp_path / f"in{k}.csv")
        sources[-1].write_text(text)
    out, curv = tmp_path / "out" / "out.svg", tmp_path / "out" / "curv.csv"
    out.parent.mkdir()
    pairs = []  # each input's own pair, written alone
    for source in sources:
        assert refine(source, "-o", out, "--curvature", curv).exit_code == 0
        pairs.append((out.read_bytes(), curv.read_bytes()))
    assert pairs[0][0] != pairs[1][0] and pairs[0][1] != pairs[1][1]
    marks = tmp_path / "marks"
    marks.mkdir()
    race = [sys.executable, "-c", RACE]
    args = ["-o", str(out), "--curvature", str(curv)]
    children = [
        subprocess.Popen(
            [*race, role, str(marks), str(RACE_WAIT), "refine", str(source), *args],
            stderr=subprocess.PIPE,
            preexec_fn=default_sigint,
        )
        for role, source in zip(("first", "second"), sources, strict=True)
    ]
    for child in children:
        _, stderr = child.communicate(timeout=HANG)
        assert child.returncode == 0, stderr
    assert (marks / "second-done").exists()  # both raced through their renames
    assert (out.read_bytes(), curv.read_bytes()) in pairs
    assert leftovers(tmp_path) == []


# ------------------------------------------------------------------ the last resort


def test_a_bug_is_still_one_line_with_exit_70(
    arc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from circlesub.jobs import runner

    def broken(*args: object) -> None:
        raise ValueError("points must be\nfinite")

    monkeypatch.setattr(runner, "refine_documents", broken)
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


# ------------------------------------------------------------------ round two (issue 15)


def run_program(
    *args: str | Path, shell_redirect: str = "", **kwargs: object
) -> subprocess.CompletedProcess[bytes]:
    """``circlesub ARGS`` as a real process; ``shell_redirect`` (``>&-``) applied by sh."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    argv = [*command(), *map(str, args)]
    if shell_redirect:
        argv = ["sh", "-c", f'exec "$@" {shell_redirect}', "sh", *argv]
    kwargs.setdefault("stdout", subprocess.PIPE)
    return subprocess.run(argv, env=env, stderr=subprocess.PIPE, **kwargs)


def test_output_equal_to_an_input_is_refused_and_the_input_kept(tmp_path: Path) -> None:
    source = tmp_path / "in.csv"
    source.write_text(ARC)
    (tmp_path / "link.csv").hardlink_to(source)
    for args in (
        ["-o", source],
        ["-o", tmp_path / "x.svg", "--curvature", source],
        ["-o", tmp_path / "link.csv"],
    ):
        line = one_error_line(refine(source, *args))
        assert "output would overwrite the input" in line
    assert source.read_text() == ARC
    plot = CliRunner().invoke(cli, ["plot", str(source), "-o", str(source)])
    assert plot.exit_code == 2 and "output would overwrite the input" in plot.stderr
    assert source.read_text() == ARC


def test_stdin_redirected_from_the_output_is_refused(tmp_path: Path) -> None:
    source = tmp_path / "in.csv"
    source.write_text(ARC)
    with source.open("rb") as stdin:
        run = run_program("refine", "-", "--input-format", "csv", "-o", source, stdin=stdin)
    assert run.returncode == 2
    assert run.stderr.decode().splitlines() == [
        f"circlesub: error: {source}: output would overwrite the input - (stdin)"
    ]
    assert source.read_text() == ARC


def test_dangling_symlink_as_output(tmp_path: Path, arc: Path) -> None:
    link = tmp_path / "out.svg"
    link.symlink_to(tmp_path / "missing" / "out.svg")
    assert one_error_line(refine(arc, "-o", link)) == (
        f"circlesub: error: {link}: output is a symlink into a directory that does not "
        f"exist: {tmp_path / 'missing'}"
    )


@pytest.mark.parametrize("several", [False, True])
def test_a_link_inside_the_output_folder_is_refused(
    tmp_path: Path, arc: Path, several: bool
) -> None:
    """``-o d/`` where ``d/arc.svg`` (the name made from the input's) is a link out of
    the folder: refused by name before anything is read, the file outside untouched;
    so is a link at the curvature table's made name."""
    (tmp_path / "victim").mkdir()
    victim = tmp_path / "victim" / "v.svg"
    victim.write_text(SECRET)
    folder = tmp_path / "d"
    folder.mkdir()
    (folder / "arc.svg").symlink_to("../victim/v.svg")
    inputs = [arc]
    if several:
        other = tmp_path / "other.csv"
        other.write_text(ARC)
        inputs.append(other)
    line = one_error_line(refine(*inputs, "-o", f"{folder}/"))
    assert line.startswith(
        f"circlesub: error: {folder / 'arc.svg'}: output is a symbolic link (to ../victim/v.svg)"
    )
    assert victim.read_text() == SECRET
    assert sorted(p.name for p in folder.iterdir()) == ["arc.svg"]
    (folder / "arc.svg").unlink()
    (folder / "arc-curvature.csv").symlink_to("../victim/v.svg")
    line = one_error_line(refine(*inputs, "-o", f"{folder}/", "--curvature", f"{folder}/"))
    assert line.startswith(f"circlesub: error: {folder / 'arc-curvature.csv'}: output is a")
    assert victim.read_text() == SECRET
    result = refine(arc, "-o", folder / "arc-curvature.csv", "--format", "csv")
    assert result.exit_code == 0, result.stderr  # given as the path itself: followed
    assert victim.read_text().startswith("polyline,index,x,y")


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to plant another user's link")
def test_root_does_not_follow_a_link_planted_in_a_sticky_folder(tmp_path: Path, arc: Path) -> None:
    """Root writing ``-o st/out.svg`` in a world-writable sticky folder where another
    user put a link to a root-owned file: refused (fs.protected_symlinks' rule)."""
    victim = tmp_path / "shadow"
    victim.write_text(SECRET)
    sticky = tmp_path / "st"
    sticky.mkdir()
    sticky.chmod(0o1777)
    link = sticky / "out.svg"
    link.symlink_to(victim)
    os.lchown(link, 65534, 65534)
    line = one_error_line(refine(arc, "-o", link))
    assert line.startswith(f"circlesub: error: {link}: output is a symbolic link (to ")
    assert "world-writable sticky directory, owned by user 65534" in line
    assert victim.read_text() == SECRET


@pytest.mark.parametrize("flag", ["-o", "--curvature"])
def test_an_empty_output_path_names_its_option(tmp_path: Path, arc: Path, flag: str) -> None:
    args = ["-o", tmp_path / "out.svg"] if flag == "--curvature" else []
    assert one_error_line(refine(arc, *args, flag, "")) == (
        f"circlesub: error: {'--output' if flag == '-o' else flag}: the path is empty "
        "(give a file, DIR/ or - for stdout)"
    )
    assert list(tmp_path.iterdir()) == [arc]


def test_block_devices_are_refused(
    tmp_path: Path, arc: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from circlesub.io import atomic

    disk = tmp_path / "disk"
    disk.write_text("not really a disk")
    real_stat = os.stat

    def as_block_device(path: object, *args: object, **kwargs: object) -> os.stat_result:
        info = real_stat(path, *args, **kwargs)
        if str(path) == str(disk):
            fields = list(info)
            fields[0] = stat.S_IFBLK | 0o660
            return os.stat_result(fields)
        return info

    monkeypatch.setattr(atomic.os, "stat", as_block_device)
    assert one_error_line(refine(arc, "-o", disk)) == (
        f"circlesub: error: {disk}: output is a block device; circlesub writes files, "
        "character devices and FIFOs only"
    )
    assert disk.read_text() == "not really a disk"


def test_dev_stdout_into_a_pipe(arc: Path) -> None:
    """`-o /dev/stdout | cat` used to say "output directory does not exist: /dev"."""
    run = run_program("refine", arc, "-o", "/dev/stdout")
    assert (run.returncode, run.stderr) == (0, b"")
    assert run.stdout.startswith(b"<?xml")


def test_full_stdout_keeps_the_curvature_file(tmp_path: Path, arc: Path) -> None:
    """`-o - --curvature curv.csv > /dev/full` fails before curv.csv is replaced."""
    curv = tmp_path / "curv.csv"
    curv.write_bytes(b"old curvature\n")
    with open("/dev/full", "wb") as full:
        run = run_program("refine", arc, "-o", "-", "--curvature", curv, stdout=full)
    assert run.returncode == 1
    assert run.stderr.decode().splitlines() == [
        "circlesub: error: <stdout>: cannot write output: No space left on device"
    ]
    assert curv.read_bytes() == b"old curvature\n"
    assert leftovers(tmp_path) == []


def test_closed_stdout_and_stdin_are_errors(tmp_path: Path, arc: Path) -> None:
    curv = tmp_path / "curv.csv"
    curv.write_bytes(b"old\n")
    run = run_program("refine", arc, "--curvature", curv, shell_redirect=">&-")
    assert (run.returncode, run.stderr.decode().splitlines()) == (
        1,
        ["circlesub: error: <stdout>: cannot write output: stdout is closed"],
    )
    assert curv.read_bytes() == b"old\n"
    run = run_program("refine", "-", "--input-format", "csv", shell_redirect="<&-")
    assert (run.returncode, run.stderr.decode().splitlines()) == (
        1,
        ["circlesub: error: <stdin>: cannot read input: stdin is closed"],
    )


def test_broken_pipe_is_one_line(arc: Path) -> None:
    """A reader that is gone: one line, no 'Exception ignored' at exit."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        run = run_program("refine", arc, stdout=write_end)
    finally:
        os.close(write_end)
    assert (run.returncode, run.stderr.decode().splitlines()) == (
        141,
        [
            "circlesub: error: <stdout>: the reader closed the pipe before the end of the "
            "output; no file written"
        ],
    )


@pytest.mark.parametrize("module", ["signal", "click"])
def test_ctrl_c_while_modules_load_prints_one_line(tmp_path: Path, module: str) -> None:
    """SIGINT arriving while click is imported (the first ~0.06 s of a run), or while
    signal itself is, before its handler can be set."""
    script = tmp_path / "circlesub"  # the console script's name: the handler applies
    script.write_text(
        "import os, signal, sys\n"
        "class Interrupt:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        f"        if name == {module!r}:\n"
        "            os.kill(os.getpid(), signal.SIGINT)\n"
        "            sys.meta_path.remove(self)\n"
        "        return None\n"
        "sys.meta_path.insert(0, Interrupt())\n"
        f"sys.modules.pop({module!r}, None)\n"
        "from circlesub.main import main\n"
        "main()\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = subprocess.run(
        [sys.executable, str(script), "schemes"],
        env=env,
        capture_output=True,
        timeout=60,
        preexec_fn=default_sigint,  # a parent that ignores SIGINT would pass that on
    )
    assert (run.returncode, run.stderr.decode().splitlines()) == (
        130,
        ["circlesub: interrupted"],
    )
    assert run.stdout == b""


@pytest.mark.parametrize("command_name", ["plot", "compare"])
@pytest.mark.parametrize(("scale", "what"), [(1e-321, "small"), (1e306, "large")])
def test_figures_of_extreme_scales_are_refused(
    tmp_path: Path, command_name: str, scale: float, what: str
) -> None:
    """A subnormal arc's curvature overflowed (OverflowError); 1e307 leaked a warning."""
    t = np.linspace(0, np.pi / 2, 7)
    source = tmp_path / "arc.csv"
    rows = "".join(f"{scale * np.cos(a):.17g},{scale * np.sin(a):.17g}\n" for a in t)
    source.write_text("x,y\n" + rows)
    result = CliRunner().invoke(cli, [command_name, str(source), "-o", str(tmp_path / "f.svg")])
    line = one_error_line(result)
    assert line.startswith(f"circlesub: error: {source}: the curve is too {what} to draw")
    assert not (tmp_path / "f.svg").exists()


def test_config_over_a_megabyte_is_refused(tmp_path: Path, arc: Path) -> None:
    config = tmp_path / "big.yaml"
    config.write_text("scheme: " + "x" * (1 << 20) + "\n")
    assert one_error_line(refine(arc, "-c", config)) == (
        f"circlesub: error: {config}: config is over the limit of 1,048,576 bytes "
        "(a config is a few lines of YAML)"
    )


def test_stdin_limit_is_counted_while_reading(tmp_path: Path) -> None:
    """A pipe is refused once one byte more than the limit arrived, not read to its end."""
    from circlesub.io.readers.source import read_limited

    class Endless(io.RawIOBase):
        def __init__(self) -> None:
            self.given = 0

        def readable(self) -> bool:
            return True

        def readinto(self, buffer: bytearray) -> int:  # type: ignore[override]
            buffer[:] = b"1" * len(buffer)
            self.given += len(buffer)
            return len(buffer)

    endless = Endless()
    assert read_limited(io.BufferedReader(endless), 5_000_000) is None
    assert endless.given < 5_000_000 + (1 << 24)
    assert read_limited(io.BytesIO(b"x,y\n"), 10**12) == b"x,y\n"  # a cap, not a size


def test_a_newline_in_a_file_name_forges_no_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad\ncirclesub: error: forged.csv"
    bad.write_text("x,y\n0,zero\n")
    line = one_error_line(refine(bad))
    assert "bad\\ncirclesub: error: forged.csv:" in line
    bad.write_text("x,y\n0,0\n")  # too short: written through, with one warning line
    result = refine(bad, "-o", tmp_path / "short.svg")
    assert result.exit_code == 0, result.output
    assert len(result.stderr.splitlines()) == 1
    assert "bad\\ncirclesub: error: forged.csv" in result.stderr
    warned = tmp_path / "warned\ncirclesub: error: forged.svg"
    warned.write_text(f'<svg {SVG_NS}><circle r="1"/><path d="M0 0 L1 1 L2 0 L3 1"/></svg>')
    result = refine(warned, "-o", tmp_path / "out.csv")  # CSV: the circle is skipped, said once
    assert result.exit_code == 0
    assert len(result.stderr.splitlines()) == 1
    assert result.stderr.startswith("circlesub: warning: ")
    assert "warned\\ncirclesub" in result.stderr


def test_the_viewbox_message_names_the_file(tmp_path: Path) -> None:
    source = tmp_path / "huge.csv"
    source.write_text("x,y\n0,0\n1e307,5e306\n2e307,6e306\n3e307,5e306\n4e307,0\n")
    assert one_error_line(refine(source, "-o", tmp_path / "out.svg")) == (
        f"circlesub: error: {source}: coordinates span more than the float range allows in "
        "an SVG viewBox; write CSV or JSON (--format), or scale the input down"
    )


def test_long_transform_lists_and_arc_commands_parse_in_linear_time(tmp_path: Path) -> None:
    """A 100,000-item transform list took 9-21 s (the rest of the text was copied at each
    item), one arc command of 200,000 segments 113 s. Now linear (timed in make bench);
    here: the sizes are read, and a list over the cap is refused."""
    from circlesub.io.readers.svg_path import parse_path
    from circlesub.io.readers.svg_transform import MAX_ITEMS, parse_transform

    matrix = parse_transform("translate(1,2) " * MAX_ITEMS)
    assert matrix[:2, 2].tolist() == [MAX_ITEMS, 2 * MAX_ITEMS]
    (path,) = parse_path("M0 0 A" + " 1 1 0 0 1 2 2" * 50_000)
    assert len(path.points) == 50_001
    source = tmp_path / "long.svg"
    items = "scale(1) " * (MAX_ITEMS + 1)
    source.write_text(f'<svg {SVG_NS}><path transform="{items}" d="M0 0 L1 1 L2 0"/></svg>')
    assert one_error_line(refine(source)) == (
        f"circlesub: error: {source}: path[1]: more than {MAX_ITEMS:,} transforms in one list"
    )


def test_csv_bulk_path_agrees_with_the_checking_path(monkeypatch: pytest.MonkeyPatch) -> None:
    """The one-pass numeric parse gives what the cell-by-cell path gives: the same
    polylines, or the same message, on small random tables of good and bad cells."""
    from circlesub.errors import DataError
    from circlesub.io.readers import csv_reader
    from circlesub.io.readers.base import Limits

    def read(data: bytes, bulk: bool) -> object:
        if not bulk:
            monkeypatch.setattr(csv_reader, "_bulk", lambda *args: None)
        try:
            doc = csv_reader.read_csv("f.csv", data, limits=Limits()).document
        except DataError as e:
            return e.line()
        finally:
            monkeypatch.undo()
        return [
            (p.id, p.points.tolist(), None if p.normals is None else p.normals.tolist(), p.where)
            for p in doc.polylines
        ]

    rng = np.random.default_rng(15)
    heads = ["x,y", "polyline,x,y", "x,y,polyline", "x,polyline,y", " x , y ,z", '"x","y"']
    cells = ["1", "2.5", "-3e2", "+.5e-3", "5.", " 4 ", "\t1", "", " ", "a", "1e999", "nan",
             "-", "1.2.3", "1 2", "é", "1\r"]  # fmt: skip
    for _ in range(examples(25)):
        head = str(rng.choice(heads))
        newline = str(rng.choice(["\n", "\r\n"]))
        width = head.count(",") + 1
        rows = [
            ",".join(str(rng.choice(cells)) for _ in range(width))
            for _ in range(int(rng.integers(1, 5)))
        ]
        if "polyline" in head and rng.random() < 0.5:  # good rows, runs of ids
            names = [n.strip() for n in head.split(",")]
            rows = [
                ",".join(
                    str(rng.choice(["a", "b", "ab", "ba", "é", "aé"]))
                    if n == "polyline"
                    else str(rng.choice(["1", "2.5", "-3e2"]))
                    for n in names
                )
                for _ in range(int(rng.integers(1, 12)))
            ]
        lead = str(rng.choice(["", "# note\n", "   # note\n" * 70, "\n \n"]))
        data = (lead + head + newline + newline.join(rows) + newline).encode()
        assert read(data, bulk=True) == read(data, bulk=False), data


def test_csv_comment_lines_are_classified_in_bulk() -> None:
    """100 MB of '#' lines took 72 s (a Python step per line); blanks before '#' too."""
    from circlesub.io.readers.base import Limits
    from circlesub.io.readers.csv_reader import read_csv

    data = b"# head\n" * 100_000 + b"x,y\n" + b"   \t# indented\n" * 100_000 + b"0,0\n1,1\n"
    (poly,) = read_csv("c.csv", data, limits=Limits()).document.polylines
    assert poly.points.tolist() == [[0, 0], [1, 1]]
    assert poly.lines.tolist() == [200_002, 200_003]


def test_csv_point_limit_is_checked_before_cells_are_converted(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from circlesub.errors import DataError
    from circlesub.io.readers import csv_reader
    from circlesub.io.readers.base import Limits

    def never(*args: object) -> None:
        raise AssertionError("cells were converted")

    monkeypatch.setattr(csv_reader, "_bulk", never)
    monkeypatch.setattr(csv_reader, "_floats", never)
    with pytest.raises(DataError, match="1,001 points, over the limit of 1,000"):
        csv_reader.read_csv("c.csv", b"x,y\n" + b"1,2\n" * 1001, limits=Limits(max_points=1000))


@pytest.mark.parametrize("layout", ["own", "geojson"])
def test_json_point_limit_is_checked_before_parsing(
    layout: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """250 MB of JSON on stdin reached 3.7 GB before the limit was checked."""
    from circlesub.errors import DataError
    from circlesub.io.readers import json_reader
    from circlesub.io.readers.base import Limits

    def never(*args: object) -> None:
        raise AssertionError("the JSON was parsed")

    monkeypatch.setattr(json_reader, "load", never)
    positions = ",".join(["[1.5, 2]"] * 1001)
    head = '{"polylines": [{"points": [' if layout == "own" else '{"type": "LineString", '
    head += "" if layout == "own" else '"coordinates": ['
    data = (head + positions + ("]}]}" if layout == "own" else "]}")).encode()
    with pytest.raises(DataError, match="1,001 points, over the limit of 1,000"):
        json_reader.read_json("big.json", data, limits=Limits(max_points=1000))


def test_json_early_count_is_exact_on_random_text() -> None:
    """The bulk count of lists opening on a number (250 MB on stdin ran out of memory in
    the regex substitution that counted them) agrees with the regex's, blanks and all."""
    from circlesub.io.readers.json_reader import _POSITION_START, _count_positions

    rng = np.random.default_rng(15)
    pieces = ["[", "[[", " ", "\n", "1", "-", ".", "a", '"', ",", " " * 70, "\t" * 65]
    for _ in range(examples(50)):
        text = "".join(rng.choice(pieces, size=int(rng.integers(0, 40)))).encode()
        assert _count_positions(text) == len(_POSITION_START.findall(text)), text


def test_json_early_count_never_refuses_what_fits() -> None:
    """Brackets in strings and nested lists may raise the bound, never the refusal."""
    from circlesub.io.readers.base import Limits
    from circlesub.io.readers.json_reader import read_json

    data = b'{"polylines": [{"id": "[[[[[[[[", "points": [[0, 0], [1, 1], [2, 0]]}]}'
    doc = read_json("ok.json", data, limits=Limits(max_points=3)).document
    assert [len(p.points) for p in doc.polylines] == [3]


def _random_json(rng: np.random.Generator) -> bytes:
    """A small JSON or GeoJSON document, mostly good, now and then with a bad value."""

    def pick(options: list[str]) -> str:
        return str(rng.choice(options))

    good = ["1", "0", "-0.0", "2.5", "-3e2", "1E+2", "7e-1", "123456789012345678901", "5e-324"]
    bad = ["-0", "01", "1.", ".5", "+1", "1e999", "-1e999", "1e-400", "NaN", "Infinity",
           "true", "null", '"1"', "[1]", "{}", "1 2", "- 1", "1e", "0x1"]  # fmt: skip
    blank = ["", " ", "\n", "\t", " \r\n "]

    def number() -> str:
        return pick(bad) if rng.random() < 0.02 else pick(good)

    def positions(min_count: int) -> str:
        dim = int(rng.choice([2, 3], p=[0.8, 0.2]))
        count = int(rng.integers(min_count - (rng.random() < 0.05), min_count + 4))
        items = []
        for _ in range(max(count, 0)):
            d = dim if rng.random() > 0.03 else int(rng.integers(1, 5))
            sep = pick(blank) + "," + pick(blank)
            items.append("[" + pick(blank) + sep.join(number() for _ in range(d)) + "]")
        return "[" + pick(blank) + ("," + pick(blank)).join(items) + pick(blank) + "]"

    def name() -> str:  # brackets in strings, escaped quotes and backslashes, surrogates
        return '"' + pick(["a", "[[1,2]]", 'q\\"[[1,2]]', "\\\\", "\\u00e9", "\\ud800", "é"]) + '"'

    if rng.random() < 0.5:
        items = []
        for _ in range(int(rng.integers(1, 4))):
            keys = [f'"points": {positions(1)}']
            if rng.random() < 0.5:
                keys.append(f'"id": {name() if rng.random() < 0.9 else positions(1)}')
            if rng.random() < 0.3:
                keys.append(f'"normals": {positions(1)}')
            if rng.random() < 0.3:
                keys.append(f'"closed": {pick(["true", "false", "null", "[[1,2]]"])}')
            if rng.random() < 0.05:
                keys.append(pick(['"points": [[0,0]]', '"extra": 1']))
            rng.shuffle(keys)
            items.append("{" + ", ".join(keys) + "}")
        return ('{"polylines": [' + ", ".join(items) + "]}").encode()

    def geometry() -> str:
        kind = pick(["LineString", "MultiLineString", "Polygon", "MultiPolygon", "Point",
                     "MultiPoint"])  # fmt: skip
        if kind in ("LineString", "MultiPoint"):
            coords = positions(2)
        elif kind == "Point":
            coords = "[" + number() + ", " + number() + "]"
        elif kind == "MultiPolygon":
            coords = "[[" + ", ".join(positions(4) for _ in range(int(rng.integers(1, 3)))) + "]]"
        else:
            coords = "[" + ", ".join(positions(2 if kind[0] == "M" else 4)
                                     for _ in range(int(rng.integers(1, 3)))) + "]"  # fmt: skip
        if rng.random() < 0.05:  # the wrong depth
            coords = pick([positions(2), "[" + coords + "]", coords[1:-1] or "[]"])
        return f'{{"type": "{kind}", "coordinates": {coords}}}'

    features = []
    for _ in range(int(rng.integers(1, 4))):
        props = pick(["{}", f'{{"id": {name()}}}', '{"stroke": [[1,2]]}', '{"id": [[1,2]]}'])
        features.append(f'{{"type": "Feature", "properties": {props}, "geometry": {geometry()}}}')
    return ('{"type": "FeatureCollection", "features": [' + ", ".join(features) + "]}").encode()


def test_json_packed_path_agrees_with_the_plain_parse(monkeypatch: pytest.MonkeyPatch) -> None:
    """Positions parsed on the bytes give what json.loads gives: the same polylines (to
    the bit, -0.0 included), warnings and messages, on random JSON and GeoJSON."""
    from circlesub.errors import DataError
    from circlesub.io.readers import json_reader
    from circlesub.io.readers.base import Limits

    plain_parses = []
    plain_load = json_reader.load

    def counted(*args: object) -> object:
        plain_parses.append(1)
        return plain_load(*args)

    def read(data: bytes, packed: bool) -> object:
        monkeypatch.setattr(json_reader, "load", counted)
        if not packed:
            monkeypatch.setattr(json_reader, "load_packed", lambda data: None)
        try:
            result = json_reader.read_json("f.json", data, limits=Limits())
        except DataError as e:
            return e.line()
        finally:
            monkeypatch.undo()
        return result.warnings, [
            (p.id, p.points.shape, p.points.tobytes(), p.closed, p.where, p.style,
             None if p.normals is None else p.normals.tobytes())
            for p in result.document.polylines
        ]  # fmt: skip

    rng = np.random.default_rng(15)
    packed_reads = 0
    tries = examples(25)
    for _ in range(tries):
        data = _random_json(rng)
        before = len(plain_parses)
        outcome = read(data, packed=True)
        packed_reads += len(plain_parses) == before and not isinstance(outcome, str)
        assert outcome == read(data, packed=False), data
    assert packed_reads > tries // 5  # the packed path did the reading, not only its fallback


def _long_elements(n: int) -> dict[str, tuple[str, bool, int | None]]:
    """SVG elements of about ``n`` points in one attribute: (element, flatten, the count
    the limit message gives, after a 2-point line: the document's when the numbers are
    counted on the text, else the running count, 1,001; None: any count over 1,000)."""
    pairs = " ".join(f"{i},{i % 7}" for i in range(1, n))
    tight = "".join(f"-{i}-1" for i in range(n))
    lines = "".join(f" L{i} 1" for i in range(n))
    cubics = " 1 1 2 1 3 0" * (n // 8)
    arcs = " A1 1 0 0 1 2 0 A1 1 0 0 1 0 0" * (n // 32)
    return {
        "polyline": (f'<polyline points="0,0 {pairs}"/>', False, n + 2),
        "tight polyline": (f'<polyline points="{tight}"/>', False, 1001),
        "one line-to": (f'<path d="M0 0 L{pairs}"/>', False, n + 2),
        "a line-to per point": (f'<path d="M0 0{lines}"/>', False, n + 3),  # one command
        "tight relative": (f'<path d="M0 0 l{"-1-2" * n}"/>', False, 1001),
        "flattened cubics": (f'<path d="M0 0 C{cubics}"/>', True, n // 8 + 3),  # end points
        "flattened arcs": (f'<path d="M0 0{arcs}"/>', True, None),
    }


@pytest.mark.parametrize("case", list(_long_elements(10)))
def test_svg_point_limit_stops_inside_one_attribute(
    case: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The limit was checked after a whole element was parsed: one 200,000-point ``d``
    or ``points`` was turned into arrays (flattened: Python tuples) first. Now reading
    stops when the count passes the limit: numbers are counted on the text before they
    are converted (the count is then the element's), points as they are made; curves
    are sampled only once their end points are within it."""
    import tracemalloc

    from circlesub.errors import DataError
    from circlesub.io.readers.base import Limits
    from circlesub.io.readers.svg_reader import read_svg

    element, flatten, count = _long_elements(200_000)[case]
    data = f"<svg {SVG_NS}><line x2='1'/>{element}</svg>".encode()
    converted: list[int] = []
    fromstring = np.fromstring

    def spy(text: bytes, *args: object, **kwargs: object) -> np.ndarray:
        values = fromstring(text, *args, **kwargs)  # type: ignore[call-overload]
        converted.append(values.size)
        return values

    monkeypatch.setattr(np, "fromstring", spy)
    tracemalloc.start()
    try:
        with pytest.raises(DataError) as error:
            read_svg("a.svg", data, flatten_curves=flatten, limits=Limits(max_points=1000))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    line = error.value.line()
    total = int(line.split(": ")[3].split()[0].replace(",", ""))
    assert line == (
        f"circlesub: error: a.svg: {total:,} points, over the limit of 1,000 "
        "(raise limits.max_points in the config)"
    )
    assert total > 1000 and (count is None or total == count)
    assert sum(converted) <= 2 * 1000 + 2  # numbers converted by numpy
    # the text held a few times (bytes, the attribute's str, its pieces), no points
    assert peak < 16 * len(data), peak / len(data)


def test_svg_number_array_agrees_with_number_list() -> None:
    """The one-pass parse of polyline points gives number_list's values or its error."""
    from circlesub.io.readers.svg_path import PathError, number_array, number_list

    def outcome(parse, text: str) -> object:
        try:
            return [float(v) for v in parse(text)]
        except PathError as e:
            return (e.message, e.position)

    rng = np.random.default_rng(15)
    good = ["1", "2.5", "-3", "1e2", ".5", "+4", "0.5,1", "1.e5", "7,,8"]
    odd = ["1-2", ".5.5", "1e999", "e", "-", " ", ",", "\t", "\f", "é", "x", "\r\n"]
    for _ in range(examples(100 / 3)):
        words = [str(rng.choice(good)) for _ in range(int(rng.integers(10, 40)))]
        if rng.random() < 0.5:
            words.insert(int(rng.integers(0, len(words))), str(rng.choice(odd)))
        text = " ".join(words)
        assert outcome(number_array, text) == outcome(number_list, text), text


def test_svg_repeated_commands_read_as_one_agree_with_the_checking_pass(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``L1 2 L3 4`` read as ``L1 2 3 4`` by the bulk pass gives the checking pass's
    points to the bit, or its error, on random paths of repeated commands."""
    from circlesub.io.readers import svg_path
    from circlesub.io.readers.svg_path import PathError, _parse, parse_path

    monkeypatch.setattr(svg_path, "_FEW_COMMANDS", 0)  # merge short paths too

    def outcome(parse, d: str) -> object:
        try:
            return [(s.points.tobytes(), s.closed) for s in parse(d)]
        except PathError as e:
            return (e.message, e.position)

    def strict(d: str) -> object:
        return _parse(d, strict=True)

    rng = np.random.default_rng(15)
    arity = {"L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7}
    numbers = ["1", "-2.5", "0.3", "1e2", "7", "-0.125"]
    for _ in range(examples(25)):
        d = "M0 0"
        for _ in range(int(rng.integers(1, 8))):
            letter = str(rng.choice(list(arity)))
            letter = letter.lower() if rng.random() < 0.5 else letter
            for _ in range(int(rng.integers(1, 4))):  # the same command again
                n = arity[letter.upper()] * int(rng.integers(1, 3)) - (rng.random() < 0.05)
                values = [str(rng.choice(numbers)) for _ in range(n)]
                if letter in "Aa":
                    values[3:5] = [str(rng.choice(["0", "1"])) for _ in values[3:5]]
                d += f" {letter}{' '.join(values)}"
            if rng.random() < 0.2:
                d += str(rng.choice([" Z", " z", " M1 1", " m-1 2"]))
        assert outcome(parse_path, d) == outcome(strict, d), d


def test_svg_line_runs_are_read_in_bulk_exactly() -> None:
    """Relative line-tos summed in bulk give the bits a one-by-one loop gives."""
    from circlesub.io.readers.svg_path import parse_path

    rng = np.random.default_rng(15)
    steps = np.round(rng.normal(size=(5_000, 2)) * 100, 3)
    start = (0.1, -7.3)
    (path,) = parse_path(f"M{start[0]},{start[1]} l" + " ".join(f"{x},{y}" for x, y in steps))
    x, y = start
    expected = [(x, y)]
    for dx, dy in steps.tolist():
        x, y = dx + x, dy + y
        expected.append((x, y))
    assert path.points.tolist() == [list(p) for p in expected]
    (absolute,) = parse_path("M0 0 L" + " ".join(f"{x} {y}" for x, y in steps) + "Z")
    assert absolute.closed and absolute.points[1:].tolist() == steps.tolist()


def test_memory_error_while_reading_names_the_input(
    arc: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """'out of memory (lower --depth or --max-points)' named the wrong cause."""
    from circlesub.io.readers import csv_reader

    def exhausted(*args: object, **kwargs: object) -> None:
        raise MemoryError

    monkeypatch.setattr(csv_reader, "read_csv", exhausted)
    assert one_error_line(refine(arc)) == (
        f"circlesub: error: {arc}: not enough memory to read this CSV input of "
        f"{len(ARC):,} bytes (lower limits.max_bytes or limits.max_points to refuse such "
        "inputs early)"
    )
