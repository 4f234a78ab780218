"""Assertions about one run of a command (click's test runner)."""

from __future__ import annotations

from pathlib import Path
from xml.etree.ElementTree import Element

import pytest
from click.testing import Result


def one_error_line(result: Result) -> str:
    """The single stderr line of a failed run, after checking there is no traceback."""
    assert result.exit_code in (1, 2), (result.exit_code, result.stderr)
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("circlesub: error: ")
    return lines[0]


def count_elements(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The tags of the elements the SVG parser builds from now on (one per start tag:
    :func:`circlesub.io.readers.svg_xml.parse_svg_xml` makes each in its start handler).

    A work bound that does not depend on the machine's speed: a DTD refused as it is
    declared leaves the list empty, since the document's body, where entities would
    expand, is never parsed.
    """
    from circlesub.io.readers import svg_xml

    built: list[str] = []
    real = svg_xml.Element

    def counted(tag: str, attrib: dict[str, str]) -> Element:
        built.append(tag)
        return real(tag, attrib)

    monkeypatch.setattr(svg_xml, "Element", counted)
    return built


def inputs(folder: Path, texts: list[str]) -> list[str]:
    """``texts`` written as ``folder/in0.csv``, ``in1.csv``, ... (the folder made): their
    paths."""
    folder.mkdir()
    paths = []
    for k, text in enumerate(texts):
        path = folder / f"in{k}.csv"
        path.write_text(text)
        paths.append(str(path))
    return paths
