"""What every reader shares: the limits, the result type, unique ids and the final checks.

Ids are unique within a document: an id met again (a later CSV run of the same
``polyline``, a later SVG subpath, a repeated JSON ``id``) becomes ``id#2``, ``id#3``, ...;
a polyline without an id gets ``polyline-<k>``, ``k`` its 1-based place in the document.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from circlesub.errors import ConfigError, DataError
from circlesub.model import Document, Polyline

MiB = 1024 * 1024

# Presentation attributes carried into Polyline.style (SVG; GeoJSON simplestyle properties).
STYLE_KEYS = (
    "stroke",
    "stroke-width",
    "stroke-opacity",
    "stroke-dasharray",
    "stroke-linecap",
    "stroke-linejoin",
    "fill",
    "opacity",
    "class",
    "style",
)

# How the limits are raised, named in the messages. (Not `--max-points`: that flag is the
# config's `max_points`, a limit on the output.)
MAX_BYTES_HOW = "raise limits.max_bytes in the config"
MAX_POINTS_HOW = "raise limits.max_points in the config"


#: Longest polyline id accepted.
MAX_ID_LENGTH = 1024


@dataclass(frozen=True)
class Limits:
    """Input size limits, checked before the work they bound.

    Attributes
    ----------
    max_bytes : int
        Largest input accepted, in bytes (default 256 MiB).
    max_points : int
        Most points in one document, all polylines together (default 10 million).
    """

    max_bytes: int = 256 * MiB
    max_points: int = 10_000_000

    def __post_init__(self) -> None:
        for name in ("max_bytes", "max_points"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"limits.{name} must be a positive integer, not {value!r}")

    def check_bytes(self, size: int, where: str) -> None:
        """Raise :class:`DataError` if ``size`` bytes exceed ``max_bytes``."""
        if size > self.max_bytes:
            raise DataError(
                f"input is {size:,} bytes, over the limit of {self.max_bytes:,} bytes "
                f"({MAX_BYTES_HOW})",
                where,
            )

    def check_points(self, count: int, where: str) -> None:
        """Raise :class:`DataError` if ``count`` points exceed ``max_points``."""
        if count > self.max_points:
            raise DataError(
                f"{count:,} points, over the limit of {self.max_points:,} ({MAX_POINTS_HOW})",
                where,
            )


@dataclass
class ReadResult:
    """What a reader returns.

    Attributes
    ----------
    document : Document
    warnings : list of str
        One line each, already naming the file (``file.svg: skipped 2 circle elements
        ...``); the command prints them on stderr as ``circlesub: warning: <line>``.
    notes : list of str
        One line each, naming the file: what ``-v`` shows (an element kept as it is).
    """

    document: Document
    warnings: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


class IdAllocator:
    """Hands out unique polyline ids: ``a``, then ``a#2``, ``a#3``, ... for a repeat."""

    def __init__(self) -> None:
        self._used: set[str] = set()
        self._next: dict[str, int] = {}

    def take(self, base: str | None, k: int) -> str:
        """A unique id for ``base``, or ``polyline-<k>`` when ``base`` is None or empty."""
        if not base:
            base = f"polyline-{k}"
        name = base
        n = self._next.get(base, 2)
        while name in self._used:
            name = f"{base}#{n}"
            n += 1
        self._next[base] = n
        self._used.add(name)
        return name


def finish(source: str, polylines: list[Polyline], limits: Limits, *, empty: str) -> Document:
    """Check the whole document (not empty, one dimension, point limit) and build it.

    ``empty`` is the message when there are no polylines.
    """
    if not polylines:
        raise DataError(empty, source)
    dim = polylines[0].points.shape[1]
    for p in polylines:
        if p.points.shape[1] != dim:
            raise DataError(
                f"{p.points.shape[1]}D points after {dim}D ones "
                "(2D and 3D cannot be mixed in one document)",
                p.where,
            )
    limits.check_points(sum(len(p.points) for p in polylines), source)
    for p in polylines:
        if len(p.id) > MAX_ID_LENGTH:
            raise DataError(
                f"the id is {len(p.id):,} characters long; at most {MAX_ID_LENGTH:,} are "
                "accepted (an id is repeated on every row of a CSV output)",
                p.where,
            )
    return Document(source=source, polylines=polylines)


def utf8_text(source: str, data: bytes) -> str:
    """``data`` decoded as UTF-8 (a BOM is dropped); not UTF-8 -> :class:`DataError` with line."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise DataError(
            f"not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start})",
            f"{source}:{line}",
        ) from None
