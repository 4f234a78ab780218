"""The hostile-input corpus: every case of fixtures/bad/ is one run of `circlesub refine`.

See fixtures/bad/README.md for the layout. A case is a ``<name>.expected`` (the exit
code, then the exact stderr lines) with its input ``<name>.<ext>``, its config
``<name>.yaml`` (run on ``_input.csv``) or only its command line ``<name>.args``.
The runs start in fixtures/bad, so messages name files as the corpus does
(``csv-empty.csv:1: ...``). ``--regen-golden`` rewrites the ``.expected`` files that
differ and still fails, so that a person reads the diff.

Beyond the message, every case checks that nothing is lost or leaked: a failed run leaves
the existing outputs byte-identical, no temporary file is left behind, fixtures/bad is
unchanged, and the content of ``_secret.txt`` never appears in any output or message.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest
from click.testing import CliRunner

from circlesub.main import cli

BAD = Path(__file__).resolve().parents[2] / "fixtures" / "bad"
CASES = sorted(p.stem for p in BAD.glob("*.expected"))
SIDE = (".expected", ".args")  # beside a case, not its input
SECRET = (BAD / "_secret.txt").read_bytes().strip()
OLD_OUTPUT = b"precious old output\n"
OLD_CURVATURE = b"precious old curvature\n"


@dataclass
class Case:
    """One case's command line (after ``refine``) and what it should give."""

    args: list[str]
    exit_code: int
    stderr: list[str]
    writes: bool  # the test adds -o and --curvature (the case names no output itself)


def load_case(name: str, out: Path, curvature: Path) -> Case:
    inputs = [p for p in BAD.glob(f"{name}.*") if p.suffix not in SIDE]
    assert len(inputs) <= 1, f"{name}: several inputs {inputs}"
    args_file = BAD / f"{name}.args"
    extra = shlex.split(args_file.read_text()) if args_file.exists() else []
    if not inputs:
        assert extra, f"{name}: no input file and no {name}.args"
        args = extra
    elif inputs[0].suffix == ".yaml":
        args = ["_input.csv", "-c", inputs[0].name, *extra]
    else:
        args = [inputs[0].name, *extra]
    writes = not {"-o", "--output", "--curvature"} & set(args)
    if writes:
        args += ["-o", str(out), "--curvature", str(curvature)]
    code, *lines = (BAD / f"{name}.expected").read_text().splitlines()
    return Case(args, int(code), lines, writes)


def listing(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir()) if p.is_file()}


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.startswith(".circlesub-"))


@pytest.mark.parametrize("name", CASES)
def test_bad_input(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, request: pytest.FixtureRequest
) -> None:
    out, curvature = tmp_path / "out.svg", tmp_path / "curvature.csv"
    out.write_bytes(OLD_OUTPUT)
    curvature.write_bytes(OLD_CURVATURE)
    case = load_case(name, out, curvature)
    before = listing(BAD)
    monkeypatch.chdir(BAD)

    result = CliRunner().invoke(cli, ["refine", *case.args])

    stderr = result.stderr.splitlines()
    obtained = [str(result.exit_code), *stderr]
    if obtained != [str(case.exit_code), *case.stderr]:
        if request.config.getoption("--regen-golden"):
            (BAD / f"{name}.expected").write_text("\n".join(obtained) + "\n")
            pytest.fail(f"{name}.expected regenerated: review `git diff {BAD}`")
        assert obtained == [str(case.exit_code), *case.stderr], result.stdout
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "Traceback" not in result.stderr
    if case.exit_code:  # one line, starting as documented (warnings may come first)
        assert stderr[-1].startswith("circlesub: error: ")
        assert all(line.startswith("circlesub: warning: ") for line in stderr[:-1])
    assert listing(BAD) == before, "a case changed fixtures/bad"
    assert leftovers(tmp_path) == [] and leftovers(BAD) == []
    leaked = [result.stdout_bytes, result.stderr_bytes, out.read_bytes(), curvature.read_bytes()]
    assert not any(SECRET in data for data in leaked)
    if not case.writes:
        return
    if case.exit_code:  # nothing lost: both old outputs untouched
        assert (out.read_bytes(), curvature.read_bytes()) == (OLD_OUTPUT, OLD_CURVATURE)
    else:  # both new (an SVG kept as it is need not start with an XML declaration)
        assert out.read_bytes().startswith((b"<?xml", b"<svg", b"polyline,"))
        assert curvature.read_bytes().startswith(b"polyline,")


def test_accepted_variants_read_as_the_plain_input(tmp_path: Path) -> None:
    """BOM, CRLF, comments, blank lines and spaces change nothing in the result."""

    def run(source: str) -> bytes:
        target = tmp_path / f"{source}.svg"
        result = CliRunner().invoke(cli, ["refine", str(BAD / source), "-o", str(target)])
        assert result.exit_code == 0, result.stderr
        return target.read_bytes()

    plain = run("_input.csv")
    variants = sorted(p.name for p in BAD.glob("ok-*.csv"))
    assert len(variants) >= 4
    for name in variants:
        assert run(name) == plain, name


def test_every_file_belongs_to_a_case() -> None:
    """A case file without its ``.expected`` would silently never run."""
    for path in BAD.iterdir():
        if path.name == "README.md" or path.name.startswith("_"):
            continue
        stem = path.name.split(".", 1)[0]
        assert (BAD / f"{stem}.expected").exists(), f"{path.name} has no {stem}.expected"


def test_the_corpus_covers_the_issue() -> None:
    """The kinds of bad input issue 6 lists, by case name prefix."""
    prefixes = {name.split("-", 1)[0] for name in CASES}
    assert {"csv", "svg", "json", "geojson", "config", "cli", "ok"} <= prefixes
    assert len(CASES) >= 60
