"""Golden cases: every folder of fixtures/ is one end-to-end run of `circlesub refine`
(or of the command named in the case's ``command`` file, e.g. ``smooth``).

See fixtures/README.md for the layout. On a mismatch the obtained file is written
beside the expected one (``*.obtained.*``, git-ignored) and the diff is shown;
``--regen-golden`` (``make golden``) rewrites the expected file and still fails.
"""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest
from click.testing import CliRunner

from circlesub.main import cli
from golden import golden_problem

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"
# A refine case is a folder with a config.yaml (bad/ and figures/ have their own tests).
CASES = sorted(p.parent for p in FIXTURES.glob("*/config.yaml"))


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


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_golden(case: Path, tmp_path: Path, request: pytest.FixtureRequest) -> None:
    obtained = run_case(case, tmp_path)
    regen = request.config.getoption("--regen-golden")
    problems = [golden_problem(case / name, data, regen) for name, data in obtained.items()]
    problems = [p for p in problems if p]
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("case", CASES[:3] + CASES[-3:], ids=lambda c: c.name)
def test_output_is_byte_stable(case: Path, tmp_path: Path) -> None:
    first = run_case(case, tmp_path / "a" if (tmp_path / "a").mkdir() is None else tmp_path)
    (tmp_path / "b").mkdir()
    assert run_case(case, tmp_path / "b") == first
