"""The YAML config file: one schema table, validation, and the settings of each polyline.

Three modules, one job each: :mod:`~circlesub.config.yamlparse` reads plain YAML and the
line of every key (into a :mod:`~circlesub.config.yamlfile` document, which needs no
PyYAML); :mod:`~circlesub.config.schema` holds the table of keys and their
parsers and checks a document against it; :mod:`~circlesub.config.resolve` merges the
layers into the settings of each polyline.

Every key is one :class:`Key` in :data:`KEYS` (its parser, default, description and
command-line flag). The loader, the error messages, :meth:`Config.with_flags` and
:func:`describe_keys` (docs/config.md's table) all work from that table, so adding a key is
one entry there plus the dataclass field that carries its value: on :class:`Settings`
when it can be set per polyline, else on :class:`Config`. A key not in the table is
refused as unknown, with a "did you mean".

Precedence, weakest first: the defaults; the config's top level; the polyline's entry
under ``polylines``; command-line flags (see :mod:`~circlesub.config.resolve`).
"""

from circlesub.config.resolve import Config, Settings, load_config
from circlesub.config.schema import (
    KEYS,
    MAX_DEPTH,
    PATH_STYLES,
    Closed,
    Depth,
    Key,
    KeyDoc,
    describe_keys,
)

__all__ = [
    "KEYS",
    "MAX_DEPTH",
    "PATH_STYLES",
    "Closed",
    "Config",
    "Depth",
    "Key",
    "KeyDoc",
    "Settings",
    "describe_keys",
    "load_config",
]
