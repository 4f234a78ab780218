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

Long attribute values (:data:`LONG_VALUE` bytes and more of plain ASCII) are cut out
before expat sees them: pyexpat feeds expat 1 MiB at a time, and expat 2.5 scans a
token that spans chunks again from its start at every chunk, so a 250 MB value took
some 25 s (issue 25). A cut value is put back into its attribute, normalised as expat
would (each tab, newline or CR a space), except a ``data:`` URI (an embedded image,
which no reader looks into): its value reads ``data:``, and it is never decoded. The
offsets in :attr:`Parsed.starts` and in error messages are of the input as given.
"""

from __future__ import annotations

import bisect
import functools
import pyexpat
import re
from dataclasses import dataclass
from xml.etree.ElementTree import Element

from circlesub.errors import DataError

# Characters all entity references of a document may expand to, together.
MAX_EXPANSION = 1 << 20
REFUSED = "DTDs and entities are not accepted (safety)"
_POSITION = re.compile(r":\s*line \d+, column \d+$")
#: Attribute values at least this long are cut out before parsing (:func:`_cut_long`).
LONG_VALUE = 1 << 20
#: What a cut value becomes while expat parses; an input holding it is parsed whole.
_MARK = b"circlesub-cut-value-"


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
    full = data
    data, cuts = (data, _Cuts()) if text else _cut_long(data)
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
        if cuts.values:
            attrs = {k: cuts.value(v) for k, v in attrs.items()}
        el = Element(name(tag), {name(k): v for k, v in attrs.items()})
        (stack[-1].append(el) if stack else roots.append(el))
        stack.append(el)
        opened[id(el)] = cuts.original(parser.CurrentByteIndex)

    def end(tag: str) -> None:
        el = stack.pop()
        starts[id(el)] = (opened.pop(id(el)), cuts.original(parser.CurrentByteIndex))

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
        expansion[0] += len(value) * full.count(b"&" + entity_name.encode("utf-8") + b";")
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
        column = cuts.column(data, parser.ErrorByteIndex, e.offset)
        what = f"{reason} at column {column + 1}"
        if reason == "no element found" and data.strip():  # expat's words for a cut-off file
            what = f"ends at column {column + 1} before its elements are closed: truncated?"
        raise DataError(f"not well-formed XML ({what})", f"{source}:{e.lineno}") from None
    except (LookupError, ValueError) as e:  # an unknown or unsupported declared encoding
        raise DataError(f"cannot read the XML ({_one_line(str(e))})", source) from None
    if not roots:  # pragma: no cover - expat reports "no element found" first
        raise DataError("not well-formed XML (no element found)", source)
    return Parsed(roots[0], starts)


def _one_line(text: str, size: int = 80) -> str:
    text = _POSITION.sub("", " ".join(text.split()))
    return text if len(text) <= size else text[: size - 3] + "..."


@functools.lru_cache(maxsize=2)
def _long(size: int) -> re.Pattern[bytes]:
    """An attribute value of ``size`` bytes or more that :func:`_cut_long` may cut."""
    return re.compile(
        rb"""=[ \t\r\n]*+(?:"([\t\n !#-%'-;=-~]{N,}+)"|'([\t\n -%(-;=-~]{N,}+)')""".replace(
            b"N", str(size).encode()
        )
    )


class _Cuts:
    """The long values cut out of a document (:func:`_cut_long`) and how to map back."""

    def __init__(self) -> None:
        self.values: list[tuple[int, int]] = []  # each cut value's span in the input
        self.at: list[int] = []  # where each stub ends, in the cut document
        self.shift: list[int] = [0]  # bytes removed up to and including each cut
        self.full = b""  # the input

    def value(self, v: str) -> str:
        """An attribute value as parsed, with a cut value put back."""
        if "circlesub-cut-value-" not in v:
            return v
        return _STUB.sub(self._put_back, v)

    def _put_back(self, m: re.Match[str]) -> str:
        lo, hi = self.values[int(m.group(1))]
        if self.full.startswith(b"data:", lo):
            return "data:"  # an embedded image or font: never copied nor decoded
        # Attribute-value normalisation (XML 1.0, 3.3.3): a newline or a tab is a space
        # (no CR is cut, so no CR LF pair to make one).
        return self.full[lo:hi].translate(_SPACES).decode("ascii")

    def original(self, index: int) -> int:
        """A byte offset in the cut document -> in the input."""
        return index + self.shift[bisect.bisect_right(self.at, index)]

    def column(self, data: bytes, index: int, column: int) -> int:
        """Expat's 0-based ``column`` of the error at ``index`` in the cut document, in the
        input: the bytes cut out of that line before it added back."""
        k = bisect.bisect_right(self.at, index)
        if not k:
            return column
        line = data.rfind(b"\n", 0, index)
        if self.at[k - 1] <= line:  # no cut on the error's line
            return column
        full = self.original(index)
        return full - (self.full.rfind(b"\n", 0, full) + 1)


_STUB = re.compile(_MARK.decode() + r"([0-9]+) *")
_SPACES = bytes.maketrans(b"\t\n", b"  ")


def _cut_long(data: bytes) -> tuple[bytes, _Cuts]:
    """``data`` with each attribute value of :data:`LONG_VALUE` bytes or more (printable
    ASCII, tabs and newlines; no ``&``, ``<`` or CR) replaced by a short stub, which keeps
    the value's line ends so that expat's line numbers stay those of the input."""
    cuts = _Cuts()
    if len(data) < LONG_VALUE or _MARK in data:
        return data, cuts
    parts: list[bytes] = []
    at = size = 0
    for m in _long(LONG_VALUE).finditer(data):
        group = 1 if m.group(1) is not None else 2
        lo, hi = m.span(group)
        stub = _MARK + str(len(cuts.values)).encode() + b"\n" * data.count(b"\n", lo, hi)
        parts.append(data[at:lo])
        size += lo - at
        parts.append(stub)
        size += len(stub)
        cuts.values.append((lo, hi))
        cuts.at.append(size)
        cuts.shift.append(cuts.shift[-1] + hi - lo - len(stub))
        at = hi
    if not cuts.values:
        return data, cuts
    parts.append(data[at:])
    cuts.full = data
    return b"".join(parts), cuts
