"""What the config's YAML front end (:mod:`circlesub.config.yamlparse`) hands the schema:
the one document's data with the line of every key, and how values are spelled in
messages. No PyYAML here: it is imported only when there is a config to read (some
10 ms).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, NamedTuple

from circlesub.errors import cut

if TYPE_CHECKING:
    import yaml

#: The line of each key, by its path of names.
KeyLines = dict[tuple[str, ...], int]


class YamlDocument(NamedTuple):
    """The one document of a config file.

    Attributes
    ----------
    name : str
        The file's name in messages.
    root : yaml.Node or None
        None for an empty file (or only comments).
    lines : KeyLines
        The line of each key, by path (``("output", "precision")``).
    data : object
        The constructed data: plain mappings, lists, strings, numbers and booleans.
    """

    name: str
    root: yaml.Node | None
    lines: KeyLines
    data: Any


#: Most characters of a string value, or of each key of a place, that a message shows.
SHOW_LIMIT = 40


def show_key(key: str) -> str:
    """A key as a message's place spells it (``limits.max_bytes``), cut to
    :data:`SHOW_LIMIT` characters as :func:`show` cuts a string value."""
    return cut(key, SHOW_LIMIT)


def show_place(parts: tuple[str, ...]) -> str:
    """The dotted path of keys ``parts`` for a message, each key cut (:func:`show_key`)."""
    return ".".join(map(show_key, parts))


def show(value: Any) -> str:
    """A short, one-line spelling of a value for messages (YAML words for null/bools)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value) if abs(value) < 10**20 else "a very large integer"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return repr(cut(value, SHOW_LIMIT))
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, bytes):
        return "binary data"
    return f"a {type(value).__name__}"
