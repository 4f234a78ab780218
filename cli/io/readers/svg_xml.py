"""Safe XML for the SVG readers: an element tree, where each element starts, and a DTD policy.

What real editors write is accepted; what attacks rely on is refused:

- a DOCTYPE with a public id (``<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN"
  "...svg11.dtd">``, 47 % of openclipart) or none: accepted; the external DTD is never
  read. A system id alone (``<!DOCTYPE svg SYSTEM "file:///...">``) names a private
  file or URL, and is refused;
- in an internal subset, ``<!ATTLIST ...>`` (Sodipodi's ``xmlns:xlink`` default),
  ``<!ELEMENT>`` and ``<!NOTATION>``: accepted;
- plain-text general entities (``<!ENTITY ns_svg "http://www.w3.org/2000/svg">``, as
  Illustrator writes): accepted when the value holds no ``&`` or ``<`` (so no entity is
  defined through another: no exponential growth) and everything their references expand
  to stays within ``MAX_EXPANSION`` characters;
- refused, as before, with "DTDs and entities are not accepted (safety)": external
  entities (``SYSTEM``/``PUBLIC``), parameter entities (``%name;``), unparsed entities,
  nested entities (the billion-laughs bomb) and expansion over the bound. The message does
  not quote the entity: a system id may be a file path.

Parsing is expat's (:mod:`pyexpat`), as ``xml.etree`` and ``defusedxml`` use, with
parameter-entity parsing off and no external entity ever fetched.
"""

from __future__ import annotations

import pyexpat
import re
from dataclasses import dataclass
from xml.etree.ElementTree import Element

from circlesub.errors import DataError

# Characters all entity references of a document may expand to, together.
MAX_EXPANSION = 1 << 20
REFUSED = "DTDs and entities are not accepted (safety)"
_POSITION = re.compile(r":\s*line \d+, column \d+$")


class _Refused(Exception):
    """A DTD construct that attacks use; raised inside expat's callbacks."""


@dataclass(frozen=True)
class Parsed:
    """A parsed SVG file.

    Attributes
    ----------
    root : Element
    starts : dict of int to (int, int)
        Per element (by ``id()``), the byte offsets of its start tag's ``<`` and of its
        end tag's ``<`` (the same for an empty-element tag ``<a/>``).
    """

    root: Element
    starts: dict[int, tuple[int, int]]


def parse_svg_xml(source: str, data: bytes, text: bool = False) -> Parsed:
    """Parse ``data`` safely (see the module docstring); with ``text``, the elements'
    ``text`` and ``tail`` too (the readers need none).

    Raises
    ------
    DataError
        One line: a refused DTD construct, or where the XML is not well-formed.
    """
    parser = pyexpat.ParserCreate(None, "}")
    parser.SetParamEntityParsing(pyexpat.XML_PARAM_ENTITY_PARSING_NEVER)
    parser.buffer_text = True
    stack: list[Element] = []
    roots: list[Element] = []
    starts: dict[int, tuple[int, int]] = {}
    opened: dict[int, int] = {}
    expansion = [0]

    def name(raw: str) -> str:
        return "{" + raw if "}" in raw else raw

    def start(tag: str, attrs: dict[str, str]) -> None:
        el = Element(name(tag), {name(k): v for k, v in attrs.items()})
        (stack[-1].append(el) if stack else roots.append(el))
        stack.append(el)
        opened[id(el)] = parser.CurrentByteIndex

    def end(tag: str) -> None:
        el = stack.pop()
        starts[id(el)] = (opened.pop(id(el)), parser.CurrentByteIndex)

    def entity(
        entity_name: str,
        is_parameter: bool,
        value: str | None,
        base: str | None,
        system_id: str | None,
        public_id: str | None,
        notation: str | None,
    ) -> None:
        if is_parameter or value is None or notation is not None:
            raise _Refused
        if "&" in value or "<" in value:
            raise _Refused  # defined through other entities or markup: how bombs grow
        expansion[0] += len(value) * data.count(b"&" + entity_name.encode("utf-8") + b";")
        if expansion[0] > MAX_EXPANSION:
            raise _Refused

    def refuse(*_: object) -> int:
        raise _Refused

    def doctype(name: str, system_id: str | None, public_id: str | None, subset: int) -> None:
        if system_id is not None and public_id is None:
            raise _Refused  # a private DTD (a file, a URL) rather than a published one

    def characters(chars: str) -> None:
        if stack:
            el = stack[-1]
            if len(el):
                el[-1].tail = (el[-1].tail or "") + chars
            else:
                el.text = (el.text or "") + chars

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    if text:
        parser.CharacterDataHandler = characters
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.UnparsedEntityDeclHandler = refuse
    parser.ExternalEntityRefHandler = refuse
    try:
        parser.Parse(data, True)
    except _Refused:
        raise DataError(REFUSED, source) from None
    except pyexpat.ExpatError as e:
        # "not well-formed (invalid token)" -> "invalid token"
        reason = pyexpat.ErrorString(e.code).removeprefix("not well-formed ").strip("()")
        what = f"{reason} at column {e.offset + 1}"
        if reason == "no element found" and data.strip():  # expat's words for a cut-off file
            what = f"ends at column {e.offset + 1} before its elements are closed: truncated?"
        raise DataError(f"not well-formed XML ({what})", f"{source}:{e.lineno}") from None
    except (LookupError, ValueError) as e:  # an unknown or unsupported declared encoding
        raise DataError(f"cannot read the XML ({_one_line(str(e))})", source) from None
    if not roots:  # pragma: no cover - expat reports "no element found" first
        raise DataError("not well-formed XML (no element found)", source)
    return Parsed(roots[0], starts)


def _one_line(text: str, size: int = 80) -> str:
    text = _POSITION.sub("", " ".join(text.split()))
    return text if len(text) <= size else text[: size - 3] + "..."
