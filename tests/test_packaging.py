"""The install layout: one ``circlesub`` package, no generic top-level names."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _run(code: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, check=False
    )


@pytest.mark.parametrize("name", ["cli", "schemes"])
def test_generic_names_are_not_installed(name: str, tmp_path: Path) -> None:
    result = _run(f"import {name}", tmp_path)
    assert "ModuleNotFoundError" in result.stderr


def test_circlesub_imports_and_runs_as_a_module(tmp_path: Path) -> None:
    assert _run("import circlesub, circlesub.schemes", tmp_path).returncode == 0
    result = subprocess.run(
        [sys.executable, "-m", "circlesub", "--version"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    )
    assert result.stdout.startswith("circlesub, version ")


def test_every_subpackage_is_listed_for_install() -> None:
    """pyproject lists packages by hand (a package-dir mapping defeats discovery)."""
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(tool["packages"])
    found = set()
    for package, folder in tool["package-dir"].items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder).parts
            found.add(".".join((package, *rel)))
    assert found == listed


def test_the_command_line_uses_only_the_core_public_api() -> None:
    """``cli/`` imports ``circlesub.schemes`` itself, never its modules."""
    import re

    private = re.compile(r"^\s*(from|import)\s+circlesub\.schemes\.\w+", re.MULTILINE)
    offenders = [
        f"{path.relative_to(ROOT)}: {m.group(0).strip()}"
        for path in sorted((ROOT / "cli").rglob("*.py"))
        for m in private.finditer(path.read_text())
    ]
    assert offenders == []
