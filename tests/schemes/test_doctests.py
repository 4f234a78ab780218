"""The numpydoc ``Examples`` of the core's public API, and the examples of docs/api.md,
run as doctests."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import circlesub.schemes

ROOT = Path(__file__).resolve().parents[2]
API = ROOT / "docs" / "api.md"

#: Every module of the core, the submodules of its packages (circlesub.schemes.fit) too.
MODULES = ["circlesub.schemes"] + [
    m.name for m in pkgutil.walk_packages(circlesub.schemes.__path__, "circlesub.schemes.")
]


@pytest.mark.parametrize("name", MODULES)
def test_examples(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_the_package_has_examples() -> None:
    assert doctest.testmod(circlesub.schemes).attempted > 0


def test_the_collector_reaches_the_fit_package() -> None:
    fit = {m for m in MODULES if m.startswith("circlesub.schemes.fit.")}
    files = {p.stem for p in (ROOT / "schemes" / "fit").glob("*.py") if p.stem != "__init__"}
    assert fit == {f"circlesub.schemes.fit.{f}" for f in files}
    assert doctest.testmod(importlib.import_module("circlesub.schemes.fit.stroke")).attempted


FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)


def markdown_examples(text: str) -> tuple[str, list[str]]:
    """The ``pycon`` blocks of a markdown page as one doctest text, every other line
    blank (so a failure's line number is the page's), and the languages of the other
    blocks that hold ``>>>`` prompts (examples that would not run)."""
    kept = [""] * text.count("\n")
    untested = []
    for block in FENCE.finditer(text):
        language, body = block.group(1), block.group(2)
        if language != "pycon":
            if ">>>" in body:
                untested.append(language or "(none)")
            continue
        first = text.count("\n", 0, block.start(2))
        for k, line in enumerate(body.splitlines()):
            kept[first + k] = line
    return "\n".join(kept) + "\n", untested


def test_the_api_page_runs_as_a_session() -> None:
    """docs/api.md's examples, in order, in one namespace (as in a notebook)."""
    text, untested = markdown_examples(API.read_text())
    assert untested == []  # every example on the page is one that runs
    test = doctest.DocTestParser().get_doctest(text, {}, "docs/api.md", str(API), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0
    assert result.attempted >= 40  # the page's examples were found


def test_markdown_examples_keep_the_lines_and_find_stray_prompts() -> None:
    page = "text\n```pycon\n>>> 1 + 1\n2\n```\n\n```python\n>>> 3\n```\n"
    text, untested = markdown_examples(page)
    assert text.splitlines()[2:4] == [">>> 1 + 1", "2"]
    assert untested == ["python"]
    assert doctest.DocTestParser().get_examples(text)[0].lineno == 2
