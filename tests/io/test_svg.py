"""circlesub.io.svg: the one SVG builder writes what svgwrite + ElementTree wrote, as bytes.

The oracle is ElementTree itself, driven as svgwrite drove it (attributes sorted, empty
ones left out, ``ET.indent`` with two spaces): any tree, any text, the same bytes.
"""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from circlesub.io import svg

# Text with everything escaping cares about, and some non-ASCII.
TEXT = st.text(alphabet=st.sampled_from(list("ab &<>\"'\n\r\t-é€😀;#")), max_size=12)
NAMES = st.sampled_from(["d", "fill", "id", "stroke-width", "viewBox", "x", "xlink:href", "Z"])
TAGS = st.sampled_from(["g", "path", "text", "rect"])


@st.composite
def trees(draw: st.DrawFn, depth: int = 0) -> svg.Element | svg.Comment:
    if depth and draw(st.integers(0, 5)) == 0:
        return svg.Comment(draw(TEXT).replace("-", "_"))
    values = st.one_of(st.none(), TEXT, TEXT.map(lambda t: t.encode("ascii", "ignore")))
    attrs = draw(st.dictionaries(NAMES, values, max_size=4))
    # ASCII bytes that need no escaping stand for bulk path data
    attrs = {
        k: v.translate(None, b'&<>"\n\r\t') if isinstance(v, bytes) else v
        for k, v in attrs.items()
    }
    element = svg.Element(draw(TAGS), attrs)
    if depth < 3 and draw(st.booleans()):
        element.extend(draw(st.lists(trees(depth + 1), max_size=3)))
    if not element.children:
        element.text = draw(st.one_of(st.none(), TEXT))
    return element


def with_element_tree(root: svg.Element) -> bytes:
    """The bytes of the old path: ElementTree, as svgwrite fed it."""

    def convert(node: svg.Element | svg.Comment) -> ET.Element:
        if isinstance(node, svg.Comment):
            return ET.Comment(node.text)
        out = ET.Element(node.tag)
        for name, value in sorted(node.attrs.items()):
            text = value.decode("ascii") if isinstance(value, bytes) else value
            if text:
                out.set(name, text)
        out.extend(convert(child) for child in node.children)
        if node.text is not None:
            out.text = node.text
        return out

    tree = convert(root)
    ET.indent(tree, space="  ")
    text = ET.tostring(tree, encoding="unicode")
    return ('<?xml version="1.0" encoding="utf-8" ?>\n' + text + "\n").encode()


@given(trees())
def test_same_bytes_as_element_tree(root: svg.Element | svg.Comment) -> None:
    assert isinstance(root, svg.Element)  # comments only below the top
    assert svg.to_bytes(root) == with_element_tree(root)


def test_bulk_values_go_in_verbatim_and_in_sorted_place() -> None:
    data = b"M0,0L1,1" * 3
    root = svg.svg_root("10", None, "0 0 1 1")
    root.sub("path", {"stroke": "a&b", "d": memoryview(data)[:8], "fill": ""})
    assert svg.to_bytes(root) == (
        b'<?xml version="1.0" encoding="utf-8" ?>\n'
        b'<svg baseProfile="full" version="1.1" viewBox="0 0 1 1" width="10" '
        b'xmlns="http://www.w3.org/2000/svg" xmlns:ev="http://www.w3.org/2001/xml-events" '
        b'xmlns:xlink="http://www.w3.org/1999/xlink">\n'
        b"  <defs />\n"
        b'  <path d="M0,0L1,1" stroke="a&amp;b" />\n'
        b"</svg>\n"
    )


def test_text_and_children_together_refused() -> None:
    element = svg.Element("text", text="label")
    element.sub("tspan")
    with pytest.raises(ValueError, match="both text and children"):
        svg.to_bytes(element)


NAME_TEXT = st.text(
    alphabet=st.sampled_from(list("aZ_-.:09 é·\u0300\u203f\x00\x07\t\n\ud7ff\ufffe😀")), max_size=8
)


@given(NAME_TEXT)
def test_ascii_shortcuts_agree_with_the_unicode_rules(text: str) -> None:
    """The small ASCII patterns give what the patterns over all of Unicode give."""
    not_name, start, attribute, not_xml = svg._unicode_patterns()
    name = not_name.sub("_", text)
    assert svg.xml_name(text) == (name if start.match(name) else "_" + name)
    assert svg.attribute_name_ok(text) == (attribute.fullmatch(text) is not None)
    assert svg.xml_text(text) == not_xml.sub("\ufffd", text)


def imported_modules(tmp_path: Path, *args: str) -> str:
    """``python -X importtime`` of one circlesub call: every module it imported."""
    points = tmp_path / "tiny.csv"
    points.write_text("x,y\n0,0\n1,0\n1,1\n0,1\n")
    command = [sys.executable, "-X", "importtime", "-m", "circlesub", "refine", str(points)]
    done = subprocess.run([*command, *args], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    return done.stderr


def test_svg_machinery_only_for_svg_jobs(tmp_path: Path) -> None:
    csv_job = imported_modules(tmp_path, "-o", "out.csv")
    assert "circlesub.io.svg\n" not in csv_job and "svgwrite" not in csv_job
    svg_job = imported_modules(tmp_path, "-o", "out.svg")
    assert "circlesub.io.svg\n" in svg_job and "svgwrite" not in svg_job
