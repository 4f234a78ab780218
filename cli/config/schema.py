"""The config's schema: one table of keys, the parsers of their values, and the reader
that checks a loaded YAML document against the table into layers of given values.

Every key is one :class:`Key` in :data:`KEYS` (its parser, default, description and
command-line flag). The reader, the error messages, ``Config.with_flags`` and
:func:`describe_keys` (docs/config.md's table) all work from that table. A key not in the
table is refused as unknown, with a "did you mean".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple, Protocol

from circlesub.config.yamlfile import YamlDocument, show, show_key, show_place
from circlesub.errors import ConfigError
from circlesub.schemes import (
    EndCondition,
    Scheme,
    SchemeError,
    scheme_class,
    scheme_names,
)

Closed = bool | Literal["auto"]
Depth = int | Literal["auto"]

# Layers, weakest first; a value's layer decides precedence and how errors blame.
TOP, POLYLINE, FLAGS = 0, 1, 2


# ---------------------------------------------------------------------------- parsers


class _Invalid(Exception):
    """A value the schema refuses; the message says what is allowed.

    ``flag`` is the message for a command-line value, where it differs: a flag has no
    YAML (no null, no mapping), so its message names none.
    """

    def __init__(self, message: str, flag: str | None = None) -> None:
        super().__init__(message)
        self.flag = message if flag is None else flag


class Parser(Protocol):
    """Turns a YAML or flag value into its canonical form, or raises with a message."""

    @property
    def kind(self) -> str: ...

    def __call__(self, value: Any) -> Any: ...


@dataclass(frozen=True)
class Integer:
    """An integer (never a bool) in ``low..high``."""

    low: int
    high: int | None = None

    @property
    def kind(self) -> str:
        if self.high is None:
            return f"integer >= {self.low}"
        return f"integer from {self.low} to {self.high}"

    def __call__(self, value: Any) -> int:
        if (
            isinstance(value, int)
            and not isinstance(value, bool)
            and value >= self.low
            and (self.high is None or value <= self.high)
        ):
            return value
        raise _Invalid(f"must be an {self.kind}, not {show(value)}")


#: Most refinement steps: 2**64 times the input is beyond any max_points, and a larger
#: depth would make the point count itself (2**depth) a number too big to compute.
MAX_DEPTH = 64


class DepthValue:
    """A whole number of steps >= 0 (at most :data:`MAX_DEPTH`), or ``auto`` (steps until
    ``tolerance`` is met)."""

    kind = "integer >= 0 or auto"

    def __call__(self, value: Any) -> Depth:
        if isinstance(value, int) and not isinstance(value, bool) and value >= 0:
            if value > MAX_DEPTH:
                raise _Invalid(
                    f"must be at most {MAX_DEPTH} (each step about doubles the points), "
                    f"not {show(value)}"
                )
            return value
        if isinstance(value, str) and value.strip().lower() == "auto":
            return "auto"
        raise _Invalid(f"must be an {self.kind}, not {show(value)}")


@dataclass(frozen=True)
class Positive:
    """A finite number > 0 (never a bool); null too when ``nullable``."""

    nullable: bool = False

    @property
    def kind(self) -> str:
        return "number > 0" + (" or null" if self.nullable else "")

    def __call__(self, value: Any) -> float | None:
        if value is None and self.nullable:
            return None
        if isinstance(value, int | float) and not isinstance(value, bool):
            try:
                number = float(value)
            except OverflowError:
                raise _Invalid("must be a finite number") from None
            if math.isfinite(number) and number > 0:
                return number
        raise _Invalid(
            f"must be a {self.kind}, not {show(value)}", f"must be a number > 0, not {show(value)}"
        )


@dataclass(frozen=True)
class CornerAngle:
    """Degrees (a number > 0), ``off`` (or null: no corners) or ``auto``."""

    kind = "number of degrees > 0, off or auto"

    def __call__(self, value: Any) -> float | str | None:
        if value is None or value is False:  # YAML reads an unquoted off as false
            return None
        if isinstance(value, str):
            text = value.strip().lower()
            if text in ("auto", "off"):
                return None if text == "off" else "auto"
            try:
                value = float(text)
            except ValueError:
                raise _Invalid(f"must be a {self.kind}, not {show(value)}") from None
        if isinstance(value, int | float) and not isinstance(value, bool):
            try:
                return Positive()(value)
            except _Invalid:
                pass
        raise _Invalid(f"must be a {self.kind}, not {show(value)}")


@dataclass(frozen=True)
class Choice:
    """One of a few names (case and ``_``/``-`` do not matter)."""

    names: tuple[str, ...]

    @property
    def kind(self) -> str:
        return f"one of {', '.join(self.names)}"

    def __call__(self, value: Any) -> str:
        text = value.strip().lower().replace("_", "-") if isinstance(value, str) else None
        if text in self.names:
            return text
        raise _Invalid(f"must be {self.kind}, not {show(value)}")


class Boolean:
    """true or false."""

    kind = "true or false"

    def __call__(self, value: Any) -> bool:
        if isinstance(value, bool):
            return value
        raise _Invalid(f"must be true or false, not {show(value)}")


class AutoOrBool:
    """``auto``, true or false."""

    kind = "auto, true or false"

    def __call__(self, value: Any) -> Closed:
        if isinstance(value, bool):
            return value
        if isinstance(value, str):
            text = value.strip().lower()
            if text == "auto":
                return "auto"
            if text in ("true", "false"):
                return text == "true"
        raise _Invalid(f"must be auto, true or false, not {show(value)}")


class SchemeName:
    """A registered scheme name, normalised (the registry lists the valid ones)."""

    @property
    def kind(self) -> str:
        return f"one of {', '.join(scheme_names())}"

    def __call__(self, value: Any) -> str:
        if not isinstance(value, str):
            raise _Invalid(
                f"must be a scheme name ({', '.join(scheme_names())}), not {show(value)}"
            )
        return scheme_class(value).name


class EndSpec:
    """An end condition: a name, or ``{type: NAME, tangent|point: [x, y]}``."""

    kind = (
        "name, or {type: fixed-direction, tangent: [x, y]} or {type: dummy-point, point: [x, y]}"
    )

    def __call__(self, value: Any) -> EndCondition:
        # Check the shape first: the core's messages repr the value, which must stay small.
        if isinstance(value, Mapping):
            if not all(isinstance(k, str) for k in value):
                raise _Invalid("end condition keys must be words (type, tangent, point)")
            if "type" in value and not isinstance(value["type"], str):
                raise _Invalid(f"type must be an end condition name, not {show(value['type'])}")
        elif not isinstance(value, str | EndCondition):
            raise _Invalid(
                f"must be an end condition name or a mapping with a type, not {show(value)}"
            )
        try:
            return EndCondition.parse(value)
        except OverflowError:  # float() of an integer beyond 1e308
            raise _Invalid("end condition vector has a number too large") from None


class UnitsName:
    """The data's unit for SVG output (:mod:`circlesub.io.units`), or null (none: the
    drawing fitted to 800 px, as without units)."""

    @property
    def kind(self) -> str:
        from circlesub.io.units import UNITS

        return f"one of {', '.join(UNITS)}, or null"

    def __call__(self, value: Any) -> str | None:
        from circlesub.io.units import UNITS

        if value is None:
            return None
        text = value.strip().lower() if isinstance(value, str) else None
        if text in UNITS:
            return text
        raise _Invalid(
            f"must be {self.kind}, not {show(value)}",
            f"must be one of {', '.join(UNITS)}, not {show(value)}",
        )


class PageSize:
    """A page for SVG output: a name (A4, letter, ...), ``WxH`` with optional units,
    ``-landscape`` to turn it; or null."""

    kind = "page name (a4, a3, letter, ...) or WxH[unit] (210x297mm), or null"

    def __call__(self, value: Any) -> Any:
        from circlesub.io.units import Page, PageError

        if value is None or isinstance(value, Page):
            return value
        if not isinstance(value, str):
            raise _Invalid(f"must be a {self.kind}, not {show(value)}")
        try:
            return Page.parse(value)
        except PageError as e:
            raise _Invalid(str(e)) from None


class OptionValue:
    """One scheme option value; the scheme checks it (a number or one of its names)."""

    kind = "mapping of option name to a number or a name"

    def __call__(self, value: Any) -> str | int | float:
        if isinstance(value, str | int | float):
            return value
        raise _Invalid(f"must be a number or a name, not {show(value)}")


class Overrides:
    """The ``polylines`` mapping; read by :class:`_Reader` itself."""

    kind = "mapping of polyline id to keys"

    def __call__(self, value: Any) -> Any:
        return value


@dataclass(frozen=True)
class FromScheme:
    """A default that depends on the scheme in effect."""

    get: Callable[[type[Scheme]], Any]
    text: str


# ----------------------------------------------------------------------------- schema


@dataclass(frozen=True)
class Key:
    """One config key.

    Attributes
    ----------
    path : str
        Dotted path in the file, e.g. ``output.precision``.
    parse : Parser
        Checks and normalises a value from the file or a flag.
    default : object or FromScheme
    description : str
    per_polyline : bool
        Whether ``polylines.ID`` may set it (then it is a :class:`Settings` field).
    flag : str or None
        The command-line flag, named in its errors.
    keyword : str
        Its keyword for :meth:`Config.with_flags`; if empty, the flag's name with
        ``-`` as ``_`` (``--max-points`` -> ``max_points``).
    attr : str
        The field on :class:`Settings` or :class:`Config`; the last path part if empty.
    check : callable or None
        ``check(value, scheme)`` raises SchemeError if the scheme in effect refuses it.
    shape : {"value", "names", "overrides"}
        ``names``: a mapping of free names, ``parse`` applied to each value and the
        scheme checking the names (``options``); ``overrides``: ``polylines``.
    """

    path: str
    parse: Parser
    default: Any
    description: str
    per_polyline: bool = False
    flag: str | None = None
    keyword: str = ""
    attr: str = ""
    check: Callable[[Any, Scheme], None] | None = None
    shape: Literal["value", "names", "overrides"] = "value"

    def __post_init__(self) -> None:
        if not self.attr:
            object.__setattr__(self, "attr", self.path.rsplit(".", 1)[-1])
        if self.flag and not self.keyword:
            object.__setattr__(self, "keyword", self.flag[2:].replace("-", "_"))


def _check_end(cond: EndCondition, scheme: Scheme) -> None:
    scheme.check_end(cond.kind)


def _default_end(cls: type[Scheme]) -> EndCondition:
    return EndCondition(cls.default_end)


#: ``output.path_style`` values.
PATH_STYLES = ("polyline", "cubic", "arcs")

#: Every config key, in the order docs/config.md lists them. The defaults live here only.
KEYS: tuple[Key, ...] = (
    Key(
        "scheme",
        SchemeName(),
        "circle-four-point",
        "subdivision scheme",
        per_polyline=True,
        flag="--scheme",
    ),
    Key(
        "depth",
        DepthValue(),
        4,
        "refinement steps; each about doubles the points; auto: per polyline, until one "
        "more step would move no point farther than tolerance (within max_points)",
        per_polyline=True,
        flag="--depth",
    ),
    Key(
        "tolerance",
        Positive(nullable=True),
        None,
        "distance in input units, needed by depth auto (largest move of the next step) "
        "and output.path_style cubic or arcs (largest distance of the curves from the refined "
        "polyline); no default, since no one distance suits every drawing",
        per_polyline=True,
        flag="--tolerance",
    ),
    Key(
        "simplify",
        Positive(nullable=True),
        None,
        "before refining, drop points with shapely's topology-preserving simplification "
        "at this tolerance (input units; 2-d polylines; the scheme's minimum is kept)",
        per_polyline=True,
        flag="--simplify",
    ),
    Key(
        "closed",
        AutoOrBool(),
        "auto",
        "treat polylines as closed; auto: as the input format says, else closed when "
        "the last point repeats the first",
        per_polyline=True,
        flag="--closed",
    ),
    Key(
        "end_conditions.start",
        EndSpec(),
        FromScheme(_default_end, "the scheme's default"),
        "end condition at the first point of an open polyline",
        per_polyline=True,
        flag="--start",
        check=_check_end,
    ),
    Key(
        "end_conditions.end",
        EndSpec(),
        FromScheme(_default_end, "the scheme's default"),
        "end condition at the last point of an open polyline",
        per_polyline=True,
        flag="--end",
        check=_check_end,
    ),
    Key(
        "options",
        OptionValue(),
        FromScheme(lambda cls: {o.name: o.default for o in cls.options}, "the scheme's"),
        "scheme options by name, checked against the scheme in effect",
        per_polyline=True,
        flag="--option",
        keyword="options",
        shape="names",
    ),
    Key(
        "output.precision",
        Integer(0, 12),
        6,
        "decimal places of written coordinates",
        flag="--precision",
    ),
    Key(
        "output.path_style",
        Choice(PATH_STYLES),
        "polyline",
        "SVG paths as line segments (polyline), cubic Bezier segments fitted within "
        "tolerance, G1 at the joins (cubic), or circular arcs and lines within tolerance, "
        "G1 but at corners (arcs; 2-d input)",
        flag="--path-style",
    ),
    Key(
        "output.units",
        UnitsName(),
        None,
        "CSV and JSON input drawn as SVG: the unit of the coordinates; the SVG gets "
        "width/height in it and a viewBox in px (96 to the inch); SVG input keeps its own",
        flag="--units",
    ),
    Key(
        "output.page",
        PageSize(),
        None,
        "CSV and JSON input drawn as SVG: the page (a6 to a0, letter, legal, tabloid, or "
        "WxH with optional units, 210x297mm; -landscape turns it); the drawing stays at "
        "its coordinates in output.units (px if none)",
        flag="--page",
    ),
    Key(
        "strict",
        Boolean(),
        False,
        "make a refined curve that crosses itself an error (else a warning)",
        flag="--strict",
    ),
    Key(
        "corner_angle",
        CornerAngle(),
        "auto",
        "keep as a corner every vertex turning more than this many degrees (split there, "
        "each piece refined with its end conditions); auto: 30 for SVG drawings, whose "
        "long straight edges stay straight too, none for CSV and JSON; off: no corners",
        flag="--corner-angle",
    ),
    Key(
        "max_points",
        Integer(1),
        20_000_000,
        "refuse jobs whose output would exceed this many points",
        flag="--max-points",
    ),
    Key(
        "limits.max_bytes",
        Integer(1),
        256 * 2**20,
        "refuse input files larger than this many bytes (256 MiB)",
    ),
    Key(
        "limits.max_points",
        Integer(1),
        10_000_000,
        "refuse inputs with more points than this",
        attr="max_input_points",
    ),
    Key(
        "polylines",
        Overrides(),
        {},
        "per-polyline overrides by id",
        shape="overrides",
    ),
)

BY_PATH = {k.path: k for k in KEYS}
BY_KEYWORD = {k.keyword: k for k in KEYS if k.keyword}


def _children(prefix: str, per_polyline: bool) -> list[str]:
    """The names allowed right under ``prefix`` (``""`` or ``"output."``), in table order."""
    names: dict[str, None] = {}
    for k in KEYS:
        if k.path.startswith(prefix) and (k.per_polyline or not per_polyline):
            names[k.path[len(prefix) :].split(".", 1)[0]] = None
    return list(names)


class KeyDoc(NamedTuple):
    """One row of docs/config.md's table of config keys."""

    key: str
    type: str
    default: str
    description: str


def describe_keys() -> list[KeyDoc]:
    """Every config key with its type, default and description, for docs/config.md.

    Returns
    -------
    list of KeyDoc
        ``(key, type, default, description)`` in table order.
    """
    rows = []
    for k in KEYS:
        description = k.description
        if k.shape == "overrides":
            description += f"; each may set {', '.join(_children('', True))}"
        rows.append(KeyDoc(k.path, k.parse.kind, _default_text(k.default), description))
    return rows


def _default_text(default: Any) -> str:
    if isinstance(default, FromScheme):
        return default.text
    if isinstance(default, bool):
        return str(default).lower()
    if isinstance(default, Mapping):
        return "none" if not default else str(dict(default))
    return str(default)


# ----------------------------------------------------------------------------- layers


@dataclass(frozen=True)
class Given:
    """A value as given, where it was given, and in which layer."""

    value: Any
    where: str
    layer: int


Layer = dict[str, Given]


@dataclass(frozen=True)
class Layers:
    top: Layer = field(default_factory=dict)
    polylines: Mapping[str, Layer] = field(default_factory=dict)
    flags: Layer = field(default_factory=dict)


class _Reader:
    """Validates the loaded data against :data:`KEYS` into layers of given values."""

    def __init__(self, name: str, lines: Mapping[tuple[str, ...], int]) -> None:
        self.name = name
        self.lines = lines

    def where(self, parts: tuple[str, ...]) -> str:
        line = self.lines.get(parts)
        place = f"{self.name}:{line}" if line else self.name
        return f"{place}: {show_place(parts)}" if parts else place

    def read(self, document: YamlDocument) -> Layers:
        data, root = document.data, document.root
        if data is None:  # an empty file, or only comments
            return Layers()
        if not isinstance(data, Mapping):
            line = root.start_mark.line + 1 if root is not None else 1
            raise ConfigError(
                f"the config must be a mapping of keys to values, not {show(data)}",
                f"{self.name}:{line}",
            )
        top: Layer = {}
        polylines: dict[str, Layer] = {}
        self._mapping(data, (), "", TOP, top, polylines)
        return Layers(top, polylines)

    def _mapping(
        self,
        data: Mapping[Any, Any],
        parts: tuple[str, ...],
        prefix: str,
        layer: int,
        out: Layer,
        polylines: dict[str, Layer],
    ) -> None:
        """Read ``data`` found at ``parts`` (schema path ``prefix``) into ``out``."""
        allowed = _children(prefix, layer == POLYLINE)
        for raw, value in data.items():
            name = raw if isinstance(raw, str) else show(raw)
            here = (*parts, name)
            path = prefix + name
            if name not in allowed:
                if layer == POLYLINE and name in _children(prefix, False):
                    raise ConfigError(
                        f"{show_key(name)} cannot be set per polyline; "
                        f"per-polyline keys: {', '.join(allowed)}",
                        self.where(here),
                    )
                raise ConfigError(_unknown(name, allowed), self.where(here))
            key = BY_PATH.get(path)
            if key is None:  # a section such as output
                keys = ", ".join(_children(path + ".", layer == POLYLINE))
                section = self._as_mapping(value, here, f"a mapping with keys {keys}")
                self._mapping(section, here, path + ".", layer, out, polylines)
            elif key.shape == "names":
                for option, v in self._as_mapping(value, here, key.parse.kind).items():
                    sub = (*here, str(option))
                    where = self.where(sub)
                    out[f"{path}.{option}"] = Given(parse_value(key, v, where), where, layer)
            elif key.shape == "overrides":
                for pid, entry in self._as_mapping(value, here, key.parse.kind).items():
                    if not isinstance(pid, str | int) or isinstance(pid, bool):
                        raise ConfigError(
                            f"polyline ids are strings, not {show(pid)}", self.where(here)
                        )
                    sub = (*here, str(pid))
                    keys = ", ".join(_children("", True))
                    entry_map = self._as_mapping(entry, sub, f"a mapping with keys {keys}")
                    override: Layer = {}
                    self._mapping(entry_map, sub, "", POLYLINE, override, polylines)
                    if override:
                        polylines[str(pid)] = override
            else:
                where = self.where(here)
                out[path] = Given(parse_value(key, value, where), where, layer)

    def _as_mapping(self, value: Any, parts: tuple[str, ...], what: str) -> Mapping[Any, Any]:
        if value is None:  # `output:` with nothing under it
            return {}
        if not isinstance(value, Mapping):
            raise ConfigError(f"must be {what}, not {show(value)}", self.where(parts))
        return value


def parse_value(key: Key, value: Any, where: str, *, flag: bool = False) -> Any:
    """``value`` of ``key`` parsed, or a ConfigError naming ``where``; ``flag``: the value
    came from the command line (the message then names no YAML: no null, no mapping)."""
    try:
        return key.parse(value)
    except _Invalid as e:
        raise ConfigError(e.flag if flag else str(e), where) from None
    except SchemeError as e:
        raise ConfigError(str(e), where) from None


def _unknown(name: str, allowed: list[str]) -> str:
    import difflib

    close = difflib.get_close_matches(name, allowed, n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    return f"unknown key {show(name)}{hint}; valid: {', '.join(allowed)}"


def read_layers(document: YamlDocument) -> Layers:
    """Check ``document`` against :data:`KEYS`: its top level and each ``polylines`` entry."""
    return _Reader(document.name, document.lines).read(document)
