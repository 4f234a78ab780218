"""The install layout: one ``circlesub`` package, no generic top-level names."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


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


def _build(kind: str, tmp_path: Path) -> list[str]:
    """The names in an sdist or wheel built from a copy of the sources (no ``.venv``,
    no caches), by the build backend in this interpreter."""
    import shutil
    import tarfile
    import zipfile

    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for folder in ("cli", "schemes"):
        shutil.copytree(ROOT / folder, src / folder, ignore=shutil.ignore_patterns("__pycache__"))
    out = tmp_path / "dist"
    code = f"from setuptools import build_meta; print(build_meta.build_{kind}({str(out)!r}))"
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=src, capture_output=True, text=True, check=True
    )
    built = out / done.stdout.strip().splitlines()[-1]
    if kind == "sdist":
        with tarfile.open(built) as tar:
            return tar.getnames()
    with zipfile.ZipFile(built) as wheel:
        return wheel.namelist()


def test_sdist_carries_the_sources(tmp_path: Path) -> None:
    names = _build("sdist", tmp_path)
    assert any(n.endswith("/schemes/conicfit.py") for n in names)
    assert not [n for n in names if n.endswith((".c", ".so"))]


def test_wheel_holds_one_pure_python_package(tmp_path: Path) -> None:
    """The wheel installs ``circlesub`` only, and nothing compiled: one wheel for
    every platform."""
    names = _build("wheel", tmp_path)
    tops = {n.split("/")[0] for n in names}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"circlesub"}
    assert "circlesub/schemes/conicfit.py" in names
    assert not [n for n in names if n.endswith((".c", ".so", ".pyd"))]
