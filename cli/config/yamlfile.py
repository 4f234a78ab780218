"""The config's YAML front end: plain YAML in, data plus the line of every key out.

Only plain YAML is read (``yaml.SafeLoader``, in :mod:`circlesub.config.yamlparse`,
imported only when there is a config to read); tags such as ``!!python/object`` are
refused, and so are duplicate keys and more than one document. The line of each key is
recorded before construction (which flattens ``<<`` merges), so that the schema's
messages can name ``cfg.yaml:4: depth``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, NamedTuple

from circlesub.errors import ConfigError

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


def read_yaml(path: str | None, text: str | None = None) -> YamlDocument:
    """Read the config file ``path`` (or ``text``, named ``path`` or ``<config>``).

    Raises
    ------
    ConfigError
        Unreadable file, not UTF-8, or invalid YAML, naming the file and line.
    """
    name = path if path is not None else "<config>"
    if text is None:
        from circlesub.io.readers.source import read_config_bytes

        raw = read_config_bytes(name)  # refuses over 1 MiB (-c /dev/zero), as it reads
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            line = raw.count(b"\n", 0, e.start) + 1
            raise ConfigError("config is not UTF-8 text", f"{name}:{line}") from None
    from circlesub.config.yamlparse import parse_yaml  # PyYAML only for a config file

    root, lines, data = parse_yaml(text, name)
    return YamlDocument(name, root, lines, data)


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
        return repr(value if len(value) <= 40 else value[:37] + "...")
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, bytes):
        return "binary data"
    return f"a {type(value).__name__}"
