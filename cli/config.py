"""The YAML config file: one schema table, validation, and the settings of each polyline.

Every key is one :class:`Key` in :data:`KEYS` (its parser, default, description and
command-line flag). The loader, the error messages, :meth:`Config.with_flags` and
:func:`describe_keys` (the README's table) all work from that table, so adding a key is
one entry there plus the dataclass field that carries its value: on :class:`Settings`
when it can be set per polyline, else on :class:`Config`. A key not in the table is
refused as unknown, with a "did you mean".

Precedence, weakest first: the defaults in :data:`KEYS`; the config's top level; the
polyline's entry under ``polylines``; command-line flags (which therefore beat
per-polyline entries too). Options merge by name and end conditions by end across
these layers, and both are checked against the scheme that finally applies: with
``--scheme four-point``, an ``options: {placement: ...}`` in the file is an error that
names ``options.placement``.

Ids under ``polylines`` that match no polyline are allowed, since one config may serve
many inputs; :attr:`Config.override_ids` lets the caller report unused ones.

Only plain YAML is read (``yaml.SafeLoader``); tags such as ``!!python/object`` are
refused, and so are duplicate keys and more than one document.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, NamedTuple, Protocol

import yaml

from circlesub.errors import ConfigError
from circlesub.schemes import (
    EndCondition,
    Scheme,
    SchemeError,
    get_scheme,
    scheme_class,
    scheme_names,
)

Closed = bool | Literal["auto"]
Depth = int | Literal["auto"]

# Layers, weakest first; a value's layer decides precedence and how errors blame.
_TOP, _POLYLINE, _FLAGS = 0, 1, 2

#: How deep key lines are recorded (``polylines.ID.end_conditions.end.type``).
_LINE_DEPTH = 5


# ---------------------------------------------------------------------------- parsers


class _Invalid(Exception):
    """A value the schema refuses; the message says what is allowed."""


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
        raise _Invalid(f"must be an {self.kind}, not {_show(value)}")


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
                    f"not {_show(value)}"
                )
            return value
        if isinstance(value, str) and value.strip().lower() == "auto":
            return "auto"
        raise _Invalid(f"must be an {self.kind}, not {_show(value)}")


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
        raise _Invalid(f"must be a {self.kind}, not {_show(value)}")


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
        raise _Invalid(f"must be {self.kind}, not {_show(value)}")


class Boolean:
    """true or false."""

    kind = "true or false"

    def __call__(self, value: Any) -> bool:
        if isinstance(value, bool):
            return value
        raise _Invalid(f"must be true or false, not {_show(value)}")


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
        raise _Invalid(f"must be auto, true or false, not {_show(value)}")


class SchemeName:
    """A registered scheme name, normalised (the registry lists the valid ones)."""

    @property
    def kind(self) -> str:
        return f"one of {', '.join(scheme_names())}"

    def __call__(self, value: Any) -> str:
        if not isinstance(value, str):
            raise _Invalid(
                f"must be a scheme name ({', '.join(scheme_names())}), not {_show(value)}"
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
                raise _Invalid(f"type must be an end condition name, not {_show(value['type'])}")
        elif not isinstance(value, str | EndCondition):
            raise _Invalid(
                f"must be an end condition name or a mapping with a type, not {_show(value)}"
            )
        try:
            return EndCondition.parse(value)
        except OverflowError:  # float() of an integer beyond 1e308
            raise _Invalid("end condition vector has a number too large") from None


class OptionValue:
    """One scheme option value; the scheme checks it (a number or one of its names)."""

    kind = "mapping of option name to a number or a name"

    def __call__(self, value: Any) -> str | int | float:
        if isinstance(value, str | int | float):
            return value
        raise _Invalid(f"must be a number or a name, not {_show(value)}")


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
PATH_STYLES = ("polyline", "cubic")

#: Every config key, in the order the README lists them. The defaults live here only.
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
        "and output.path_style cubic (largest distance of the curves from the refined "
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
        "SVG paths as line segments (polyline) or cubic Bezier segments fitted within "
        "tolerance, G1 at the joins (cubic)",
        flag="--path-style",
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
        Positive(nullable=True),
        None,
        "keep as a corner every vertex turning more than this many degrees (split there, "
        "each piece refined with its end conditions); null: no corners",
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

_BY_PATH = {k.path: k for k in KEYS}
_BY_KEYWORD = {k.keyword: k for k in KEYS if k.keyword}
#: Dotted prefixes that are mappings of keys (``end_conditions``, ``output``, ...).
_SECTIONS = {k.path.rsplit(".", i)[0] for k in KEYS for i in range(1, k.path.count(".") + 1)}


def _children(prefix: str, per_polyline: bool) -> list[str]:
    """The names allowed right under ``prefix`` (``""`` or ``"output."``), in table order."""
    names: dict[str, None] = {}
    for k in KEYS:
        if k.path.startswith(prefix) and (k.per_polyline or not per_polyline):
            names[k.path[len(prefix) :].split(".", 1)[0]] = None
    return list(names)


class KeyDoc(NamedTuple):
    """One row of the README's table of config keys."""

    key: str
    type: str
    default: str
    description: str


def describe_keys() -> list[KeyDoc]:
    """Every config key with its type, default and description, for the README.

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


# ----------------------------------------------------------------------------- result


@dataclass(frozen=True)
class Settings:
    """The effective settings of one polyline.

    Attributes
    ----------
    scheme : Scheme
        Built with :func:`circlesub.schemes.get_scheme` from the name and options.
    depth : int or "auto"
    closed : "auto" or bool
    start, end : EndCondition
        Each taken by ``scheme``.
    tolerance : float or None
        Set whenever ``depth`` is auto (checked here).
    simplify : float or None
    """

    scheme: Scheme
    depth: Depth
    closed: Closed
    start: EndCondition
    end: EndCondition
    tolerance: float | None = None
    simplify: float | None = None


@dataclass(frozen=True)
class _Given:
    """A value as given, where it was given, and in which layer."""

    value: Any
    where: str
    layer: int


_Layer = dict[str, _Given]


@dataclass(frozen=True)
class _Layers:
    top: _Layer = field(default_factory=dict)
    polylines: Mapping[str, _Layer] = field(default_factory=dict)
    flags: _Layer = field(default_factory=dict)


@dataclass(frozen=True)
class Config:
    """A whole config: base settings, output and size limits, per-polyline overrides.

    Build it with :func:`load_config`, then :meth:`with_flags`; ask
    :meth:`settings_for` for each polyline.

    Attributes
    ----------
    base : Settings
        The settings of a polyline without an entry under ``polylines``.
    precision : int
        ``output.precision``.
    max_points : int
        Most output points of a job.
    max_bytes : int
        ``limits.max_bytes``: largest input file.
    max_input_points : int
        ``limits.max_points``: most input points.
    path_style : {"polyline", "cubic"}
        ``output.path_style``; cubic needs every polyline's tolerance (checked here).
    strict : bool
        Self-intersecting refined curves are errors.
    source : str or None
        The config's name in messages; None without a config file.
    override_ids : frozenset of str
        The ids under ``polylines`` (they need not match any polyline).
    """

    base: Settings
    precision: int
    max_points: int
    max_bytes: int
    max_input_points: int
    path_style: str = "polyline"
    strict: bool = False
    corner_angle: float | None = None  # degrees; None: no corners kept
    source: str | None = None
    override_ids: frozenset[str] = frozenset()
    _layers: _Layers = field(default_factory=_Layers, repr=False, compare=False)
    _settings: Mapping[str, Settings] = field(default_factory=dict, repr=False, compare=False)

    def with_flags(self, **flags: Any) -> Config:
        """This config with command-line flags on top (None means not given).

        Parameters
        ----------
        **flags
            ``scheme``, ``depth``, ``closed``, ``start``, ``end`` (a name or the
            config's mapping), ``options`` (a mapping of name to value, merged by name
            over the file's), ``precision``, ``max_points``; an error names the flag
            (``--depth``).

        Returns
        -------
        Config
            Re-validated: a flag's scheme must take every option and end condition
            still in effect, wherever it was set.
        """
        layer = dict(self._layers.flags)
        for name, value in flags.items():
            key = _BY_KEYWORD.get(name)
            if key is None:
                raise TypeError(f"unknown flag {name!r}; flags: {', '.join(_BY_KEYWORD)}")
            if value is None:
                continue
            where = str(key.flag)
            if key.shape != "names":
                layer[key.path] = _Given(_parse(key, value, where), where, _FLAGS)
                continue
            if not isinstance(value, Mapping):
                raise ConfigError(f"must be a {key.parse.kind}, not {_show(value)}", where)
            for sub, v in value.items():
                layer[f"{key.path}.{sub}"] = _Given(_parse(key, v, where), where, _FLAGS)
        return _build(self.source, _Layers(self._layers.top, self._layers.polylines, layer))

    def settings_for(self, polyline_id: str) -> Settings:
        """The effective settings of the polyline ``polyline_id``.

        Resolved once per distinct override when the config is built; polylines
        with equal effective settings share one :class:`Settings` object.
        """
        return self._settings.get(polyline_id, self.base)


# ----------------------------------------------------------------------------- loading


def load_config(path: str | None, text: str | None = None) -> Config:
    """Read and validate a YAML config.

    Parameters
    ----------
    path : str or None
        The file, also its name in messages; None with ``text`` None gives the defaults.
    text : str, optional
        The config's text, instead of reading ``path``.

    Returns
    -------
    Config

    Raises
    ------
    ConfigError
        Naming the file, line and key: ``cfg.yaml:4: depth: must be ...``.
    """
    if path is None and text is None:
        return _build(None, _Layers())
    name = path if path is not None else "<config>"
    if text is None:
        try:
            raw = Path(name).read_bytes()
        except OSError as e:
            raise ConfigError(f"cannot read config: {e.strerror or e}", name) from None
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            line = raw.count(b"\n", 0, e.start) + 1
            raise ConfigError("config is not UTF-8 text", f"{name}:{line}") from None
    root, lines, data = _parse_yaml(text, name)
    reader = _Reader(name, lines)
    return _build(name, reader.read(data, root))


class _Loader(yaml.SafeLoader):
    """SafeLoader whose construction failures carry the YAML line.

    The safe constructors raise plain ValueError and friends on odd scalars
    (``2001-13-45``, an integer of 5000 digits, ``!!int x``); those become
    ConstructorErrors marked at the offending node.
    """

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except (yaml.YAMLError, RecursionError):
            raise
        except Exception as e:  # any failure of the parser on untrusted text is bad YAML
            problem = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise yaml.constructor.ConstructorError(None, None, problem, node.start_mark) from e


def _parse_yaml(text: str, name: str) -> tuple[yaml.Node | None, dict[tuple[str, ...], int], Any]:
    """The root node, the line of each key (by path), and the data of the one document."""
    try:
        loader = _Loader(text)
    except yaml.YAMLError as e:  # the reader checks for unprintable characters at once
        raise _yaml_error(e, name, text) from None
    try:
        root = loader.get_single_node()
        lines = _key_lines(root, name)  # before construction, which flattens `<<` merges
        data = None if root is None else loader.construct_document(root)
    except yaml.YAMLError as e:
        raise _yaml_error(e, name, text) from None
    except RecursionError:
        raise ConfigError("invalid YAML: nested too deeply", name) from None
    finally:
        loader.dispose()
    return root, lines, data


def _yaml_error(e: yaml.YAMLError, name: str, text: str) -> ConfigError:
    if isinstance(e, yaml.reader.ReaderError):
        line = text.count("\n", 0, e.position) + 1
        char = f"#x{e.character:04x}" if isinstance(e.character, int) else repr(e.character)
        return ConfigError(f"invalid YAML: unacceptable character {char}", f"{name}:{line}")
    if not isinstance(e, yaml.MarkedYAMLError):
        return ConfigError(f"invalid YAML: {e}", name)
    problem = e.problem or ""
    context = e.context or ""
    tag = "could not determine a constructor for the tag "
    if problem.startswith(tag):
        shown = problem[len(tag) :].strip("'").replace("tag:yaml.org,2002:", "!!")
        problem = (
            f"tag {shown} is not allowed; a config holds only plain mappings, lists, "
            "strings, numbers and booleans"
        )
    elif "integer string conversion" in problem:  # Python's 4300-digit limit
        problem = "integer with too many digits"
    elif context.startswith("while"):
        problem = f"{problem} ({context})"
    elif context:
        problem = f"{context}, {problem}"
    mark = e.problem_mark or e.context_mark
    where = f"{name}:{mark.line + 1}" if mark else name
    return ConfigError(f"invalid YAML: {' '.join(problem.split())}", where)


def _key_lines(root: yaml.Node | None, name: str) -> dict[tuple[str, ...], int]:
    """Line of each key, by path; refuses duplicate keys (PyYAML keeps the last).

    Aliases may share a node or loop back to one, so each node is walked once, by the
    first path that reaches it; ``<<`` merges are walked last, so a mapping's own keys
    and an anchor's own place win over a merge.
    """
    lines: dict[tuple[str, ...], int] = {}
    Item = tuple[yaml.Node | None, tuple[str, ...]]
    stack: list[Item] = [(root, ())]
    merges: list[Item] = []
    seen: set[int] = set()
    seen_merges: set[tuple[int, tuple[str, ...]]] = set()
    while stack or merges:
        merged = not stack
        node, parts = stack.pop() if stack else merges.pop()
        if not isinstance(node, yaml.MappingNode) or len(parts) > _LINE_DEPTH:
            continue
        if merged:  # a merged mapping gives its keys to every mapping merging it
            if (id(node), parts) in seen_merges:
                continue
            seen_merges.add((id(node), parts))
        elif id(node) in seen:
            continue
        seen.add(id(node))
        first: dict[str, int] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *base` or `<<: [*a, *b]`
                bases = (
                    value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
                )
                merges.extend((m, parts) for m in bases)
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                continue
            key, line = key_node.value, key_node.start_mark.line + 1
            if key in first:
                raise ConfigError(
                    f"duplicate key {_show(key)} (first on line {first[key]})",
                    f"{name}:{line}: {'.'.join((*parts, key))}",
                )
            first[key] = line
            lines.setdefault((*parts, key), line)
            stack.append((value_node, (*parts, key)))
    return lines


class _Reader:
    """Validates the loaded data against :data:`KEYS` into layers of given values."""

    def __init__(self, name: str, lines: Mapping[tuple[str, ...], int]) -> None:
        self.name = name
        self.lines = lines

    def where(self, parts: tuple[str, ...]) -> str:
        line = self.lines.get(parts)
        place = f"{self.name}:{line}" if line else self.name
        return f"{place}: {'.'.join(parts)}" if parts else place

    def read(self, data: Any, root: yaml.Node | None) -> _Layers:
        if data is None:  # an empty file, or only comments
            return _Layers()
        if not isinstance(data, Mapping):
            line = root.start_mark.line + 1 if root is not None else 1
            raise ConfigError(
                f"the config must be a mapping of keys to values, not {_show(data)}",
                f"{self.name}:{line}",
            )
        top: _Layer = {}
        polylines: dict[str, _Layer] = {}
        self._mapping(data, (), "", _TOP, top, polylines)
        return _Layers(top, polylines)

    def _mapping(
        self,
        data: Mapping[Any, Any],
        parts: tuple[str, ...],
        prefix: str,
        layer: int,
        out: _Layer,
        polylines: dict[str, _Layer],
    ) -> None:
        """Read ``data`` found at ``parts`` (schema path ``prefix``) into ``out``."""
        allowed = _children(prefix, layer == _POLYLINE)
        for raw, value in data.items():
            name = raw if isinstance(raw, str) else _show(raw)
            here = (*parts, name)
            path = prefix + name
            if name not in allowed:
                if layer == _POLYLINE and name in _children(prefix, False):
                    raise ConfigError(
                        f"{name} cannot be set per polyline; "
                        f"per-polyline keys: {', '.join(allowed)}",
                        self.where(here),
                    )
                raise ConfigError(_unknown(name, allowed), self.where(here))
            key = _BY_PATH.get(path)
            if key is None:  # a section such as output
                keys = ", ".join(_children(path + ".", layer == _POLYLINE))
                section = self._as_mapping(value, here, f"a mapping with keys {keys}")
                self._mapping(section, here, path + ".", layer, out, polylines)
            elif key.shape == "names":
                for option, v in self._as_mapping(value, here, key.parse.kind).items():
                    sub = (*here, str(option))
                    where = self.where(sub)
                    out[f"{path}.{option}"] = _Given(_parse(key, v, where), where, layer)
            elif key.shape == "overrides":
                for pid, entry in self._as_mapping(value, here, key.parse.kind).items():
                    if not isinstance(pid, str | int) or isinstance(pid, bool):
                        raise ConfigError(
                            f"polyline ids are strings, not {_show(pid)}", self.where(here)
                        )
                    sub = (*here, str(pid))
                    keys = ", ".join(_children("", True))
                    entry_map = self._as_mapping(entry, sub, f"a mapping with keys {keys}")
                    override: _Layer = {}
                    self._mapping(entry_map, sub, "", _POLYLINE, override, polylines)
                    if override:
                        polylines[str(pid)] = override
            else:
                where = self.where(here)
                out[path] = _Given(_parse(key, value, where), where, layer)

    def _as_mapping(self, value: Any, parts: tuple[str, ...], what: str) -> Mapping[Any, Any]:
        if value is None:  # `output:` with nothing under it
            return {}
        if not isinstance(value, Mapping):
            raise ConfigError(f"must be {what}, not {_show(value)}", self.where(parts))
        return value


def _parse(key: Key, value: Any, where: str) -> Any:
    try:
        return key.parse(value)
    except (_Invalid, SchemeError) as e:
        raise ConfigError(str(e), where) from None


def _unknown(name: str, allowed: list[str]) -> str:
    close = difflib.get_close_matches(name, allowed, n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    return f"unknown key {_show(name)}{hint}; valid: {', '.join(allowed)}"


def _show(value: Any) -> str:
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


# ----------------------------------------------------------------------------- resolving


def _build(source: str | None, layers: _Layers) -> Config:
    """Resolve the base and every override once, and the file-wide values."""
    memo: dict[tuple[Any, ...], Settings] = {}
    base = _settings((layers.top, layers.flags), memo)
    per_id = {
        pid: _settings((layers.top, layer, layers.flags), memo)
        for pid, layer in layers.polylines.items()
    }
    merged = {**layers.top, **layers.flags}
    values = {
        k.attr: merged[k.path].value if k.path in merged else k.default
        for k in KEYS
        if not k.per_polyline and k.shape == "value"
    }
    if values["path_style"] == "cubic":
        missing = [pid for pid, s in per_id.items() if s.tolerance is None]
        if base.tolerance is None or missing:
            who = "" if base.tolerance is None else f" (polyline {missing[0]!r} has none)"
            raise ConfigError(
                f"path_style cubic needs a tolerance{who} (tolerance: TOL in the config, "
                "or --tolerance TOL)",
                merged["output.path_style"].where,
            )
    return Config(
        base=base,
        source=source,
        override_ids=frozenset(layers.polylines),
        _layers=layers,
        _settings=per_id,
        **values,
    )


def _settings(layers: tuple[_Layer, ...], memo: dict[tuple[Any, ...], Settings]) -> Settings:
    """The settings from ``layers`` (weakest first), shared through ``memo``.

    ``memo`` maps what was given, and what results, to one :class:`Settings`: equal
    overrides are resolved once, and polylines whose effective settings are equal get
    the same object (so callers can batch them together).
    """
    merged: _Layer = {}
    for layer in layers:
        merged.update(layer)
    # The type keeps 1, 1.0 and true apart: they may differ in validity.
    given_key = (
        "given",
        *((p, type(g.value).__name__, g.value) for p, g in sorted(merged.items())),
    )
    if given_key in memo:
        return memo[given_key]
    scheme_given = merged.get("scheme")
    cls = scheme_class(scheme_given.value if scheme_given else _BY_PATH["scheme"].default)

    def refused(e: SchemeError, given: _Given) -> ConfigError:
        """``e`` at ``given``, saying where the scheme came from if not beside it."""
        message = str(e)
        if scheme_given is None:
            message += f"; scheme {cls.name} is the default"
        elif scheme_given.layer != given.layer:
            by = "by" if scheme_given.layer == _FLAGS else "at"
            message += f"; scheme {cls.name} is set {by} {scheme_given.where}"
        return ConfigError(message, given.where)

    known = {o.name: o for o in cls.options}
    options: dict[str, Any] = {}
    for path, given in merged.items():
        if not path.startswith("options."):
            continue
        name, value = path.removeprefix("options."), given.value
        if name not in known:
            try:
                cls(**{name: value})  # raises; the registry's message lists its options
            except SchemeError as e:
                raise refused(e, given) from None
        option = known[name]
        try:
            if not option.choices and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)  # numpy cannot test integers beyond int64
            options[name] = option.validate(value, cls.name)
        except OverflowError:
            raise ConfigError(f"{cls.name} option {name} must be finite", given.where) from None
        except SchemeError as e:
            raise ConfigError(str(e), given.where) from None
    scheme = get_scheme(cls.name, **options)
    fields: dict[str, Any] = {}
    for key in KEYS:
        if not key.per_polyline or key.shape != "value" or key.path == "scheme":
            continue
        given = merged.get(key.path)
        if given is None:
            default = key.default
            fields[key.attr] = default.get(cls) if isinstance(default, FromScheme) else default
            continue
        if key.check is not None:
            try:
                key.check(given.value, scheme)
            except SchemeError as e:
                raise refused(e, given) from None
        fields[key.attr] = given.value
    if fields.get("depth") == "auto" and fields.get("tolerance") is None:
        given = merged.get("depth")
        raise ConfigError(
            "depth auto needs a tolerance (tolerance: TOL in the config, or --tolerance TOL)",
            given.where if given else None,
        )
    effective_key = ("effective", cls.name, *sorted(scheme.values.items()), *fields.items())
    settings = memo.setdefault(effective_key, Settings(scheme=scheme, **fields))
    memo[given_key] = settings
    return settings
