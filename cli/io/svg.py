"""The one SVG builder: an element tree serialised to bytes, byte-stable.

Every SVG circlesub writes (refine's output with its comb and input layers, the plot
and compare figures) is one tree of :class:`Element` and :class:`Comment`, serialised
once by :func:`to_bytes`.  The text is what svgwrite + ElementTree wrote before (the
goldens): attributes in sorted order, empty or ``None`` ones left out, ElementTree's
escaping, children indented two spaces a level, ``<tag />`` when empty.

Bulk path data stays bytes: an attribute value given as ``bytes`` is written as it is
(it comes from :mod:`circlesub.io.numfmt`: ASCII digits, signs, letters, spaces, commas,
nothing to escape), so a million points are never decoded, copied into ``str`` and
encoded again.  That is why this is not svgwrite: its elements hold ``str`` only, go
through ElementTree's ``str`` serialiser, and importing it costs more than the rest of
a small SVG job (issue 13; figures in ``make bench``).

XML names and characters (:func:`xml_name`, :func:`attribute_name_ok`, :func:`xml_text`)
are checked with regular expressions over all of Unicode, compiled on first use and
only for text that is not plain ASCII (ASCII has small patterns, compiled at import).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable, Mapping

__all__ = [
    "Comment",
    "Element",
    "attribute_name_ok",
    "comment_text",
    "svg_root",
    "to_bytes",
    "to_pieces",
    "xml_name",
    "xml_text",
]

#: An attribute value: text, or bulk ASCII that needs no escaping (path data).
Value = str | bytes | memoryview | None

DECLARATION = b'<?xml version="1.0" encoding="utf-8" ?>\n'
INDENT = "  "
#: The root's fixed attributes (what svgwrite's full profile wrote).
ROOT_ATTRIBUTES = {
    "baseProfile": "full",
    "version": "1.1",
    "xmlns": "http://www.w3.org/2000/svg",
    "xmlns:ev": "http://www.w3.org/2001/xml-events",
    "xmlns:xlink": "http://www.w3.org/1999/xlink",
}


class Element:
    """One SVG element: a tag, attributes, children or text.

    Attributes
    ----------
    tag : str
    attrs : dict of str to str, bytes or None
        Written in sorted order; ``None`` and empty values are left out; ``str`` is
        escaped, ``bytes`` written verbatim (already XML-safe ASCII, e.g. path data).
    children : list of Element or Comment
    text : str or None
        Character data (``<text>``); an element has text or children, not both.
    """

    __slots__ = ("attrs", "children", "tag", "text")

    def __init__(
        self, tag: str, attrs: Mapping[str, Value] | None = None, text: str | None = None
    ) -> None:
        self.tag = tag
        self.attrs: dict[str, Value] = dict(attrs or {})
        self.children: list[Element | Comment] = []
        self.text = text

    def add(self, child: Element | Comment) -> Element | Comment:
        """Append ``child`` and return it."""
        self.children.append(child)
        return child

    def sub(
        self, tag: str, attrs: Mapping[str, Value] | None = None, text: str | None = None
    ) -> Element:
        """Append a new child element and return it."""
        child = Element(tag, attrs, text)
        self.children.append(child)
        return child

    def extend(self, children: Iterable[Element | Comment]) -> None:
        """Append ``children`` in order."""
        self.children.extend(children)


class Comment:
    """An XML comment; ``text`` must not hold ``--`` (see :func:`comment_text`)."""

    __slots__ = ("text",)

    def __init__(self, text: str) -> None:
        self.text = text


def svg_root(width: str | None, height: str | None, view_box: str | None) -> Element:
    """The ``<svg>`` element (SVG 1.1, full profile) with its empty ``<defs />``."""
    root = Element(
        "svg", {**ROOT_ATTRIBUTES, "width": width, "height": height, "viewBox": view_box}
    )
    root.sub("defs")
    return root


# --------------------------------------------------------------------------- serialising


def to_bytes(root: Element) -> bytes:
    """The whole document: the XML declaration, ``root`` indented, a newline at the end."""
    return b"".join(to_pieces(root))


def to_pieces(root: Element) -> list[bytes | memoryview]:
    """:func:`to_bytes` in the pieces that make it up (bulk values as given, uncopied)."""
    out: list[bytes | memoryview] = [DECLARATION]
    _write(root, 0, out)
    out.append(b"\n")
    return out


def _write(element: Element, level: int, out: list[bytes | memoryview]) -> None:
    """Append ``element``'s text to ``out``; bulk values go in as they are, uncopied."""
    out.append(f"<{element.tag}".encode())
    for name, value in sorted(element.attrs.items()):
        if not value:  # None or empty: left out, as svgwrite did
            continue
        if isinstance(value, str):
            out.append(f' {name}="{_escape_attribute(value)}"'.encode())
        else:
            out += (f' {name}="'.encode(), value, b'"')
    if element.children:
        if element.text and element.text.strip():
            raise ValueError(f"<{element.tag}> has both text and children")
        out.append(b">")
        inner = ("\n" + INDENT * (level + 1)).encode()
        for child in element.children:
            out.append(inner)
            if isinstance(child, Comment):
                out.append(f"<!--{child.text}-->".encode())
            else:
                _write(child, level + 1, out)
        out.append(f"\n{INDENT * level}</{element.tag}>".encode())
    elif element.text:
        out.append(f">{_escape_text(element.text)}</{element.tag}>".encode())
    else:
        out.append(b" />")


def _escape_text(text: str) -> str:
    """Character data escaped as ElementTree does."""
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _escape_attribute(text: str) -> str:
    """An attribute value escaped as ElementTree does (line ends and tabs as references)."""
    if text.isalnum():  # the usual case: nothing to do
        return text
    return (
        _escape_text(text)
        .replace('"', "&quot;")
        .replace("\r", "&#13;")
        .replace("\n", "&#10;")
        .replace("\t", "&#09;")
    )


# --------------------------------------------------------------------------- XML names

# XML 1.0 (5th edition) names: start characters, and the characters that may follow.
_NAME_START = (
    "A-Z_a-z\u00c0-\u00d6\u00d8-\u00f6\u00f8-\u02ff\u0370-\u037d\u037f-\u1fff"
    "\u200c-\u200d\u2070-\u218f\u2c00-\u2fef\u3001-\ud7ff\uf900-\ufdcf\ufdf0-\ufffd"
    "\U00010000-\U000effff"
)
_NAME_CHAR = _NAME_START + r"\-.0-9\u00b7\u0300-\u036f\u203f-\u2040"
# The same rules restricted to ASCII: small patterns, compiled at once.
_ASCII_NOT_NAME_CHAR = re.compile(r"[^-.0-9A-Z_a-z]")
_ASCII_NAME_START = re.compile(r"[A-Z_a-z]")
_ASCII_ATTRIBUTE_NAME = re.compile(r"((xlink|xml|ev):)?[A-Z_a-z][-.0-9A-Z_a-z]*")
_ASCII_NOT_XML_CHAR = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f]")


@functools.cache
def _unicode_patterns() -> tuple[
    re.Pattern[str], re.Pattern[str], re.Pattern[str], re.Pattern[str]
]:
    """The patterns over all of Unicode (tens of ms to compile: only when needed)."""
    return (
        re.compile(f"[^{_NAME_CHAR}]"),
        re.compile(f"[{_NAME_START}]"),
        # a plain name, or one in a namespace the document declares
        re.compile(f"((xlink|xml|ev):)?[{_NAME_START}][{_NAME_CHAR}]*"),
        # characters XML 1.0 cannot carry at all, not even escaped
        re.compile("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]"),
    )


def xml_name(raw: str) -> str:
    """``raw`` as an XML name: bad characters become ``_``, a bad start gets ``_`` before it."""
    if raw.isascii():
        name = _ASCII_NOT_NAME_CHAR.sub("_", raw)
        start = _ASCII_NAME_START
    else:
        not_name, start, _, _ = _unicode_patterns()
        name = not_name.sub("_", raw)
    return name if start.match(name) else "_" + name


def attribute_name_ok(name: str) -> bool:
    """Whether ``name`` can be carried over as an attribute (a name, or xlink/xml/ev:)."""
    if name.isascii():
        return _ASCII_ATTRIBUTE_NAME.fullmatch(name) is not None
    return _unicode_patterns()[2].fullmatch(name) is not None


def xml_text(text: str) -> str:
    """``text`` with the characters XML cannot carry replaced by U+FFFD."""
    if text.isascii():
        return _ASCII_NOT_XML_CHAR.sub("\ufffd", text)
    return _unicode_patterns()[3].sub("\ufffd", text)


def comment_text(note: str) -> str:
    """``note`` as the text of a comment: XML characters only, no ``--``, spaced."""
    text = xml_text(note)
    while "--" in text:  # not allowed inside a comment
        text = text.replace("--", "- -")
    return f" {text} "
