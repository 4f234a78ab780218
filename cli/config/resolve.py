"""Layered resolution: the settings of each polyline from defaults, file and flags.

Precedence, weakest first: the defaults in :data:`~circlesub.config.schema.KEYS`; the
config's top level; the polyline's entry under ``polylines``; command-line flags (which
therefore beat per-polyline entries too). Options merge by name and end conditions by
end across these layers, and both are checked against the scheme that finally applies:
with ``--scheme four-point``, an ``options: {placement: ...}`` in the file is an error
that names ``options.placement``.

Ids under ``polylines`` that match no polyline are allowed, since one config may serve
many inputs; :attr:`Config.override_ids` lets the caller report unused ones.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from circlesub.config.schema import (
    BY_KEYWORD,
    BY_PATH,
    FLAGS,
    KEYS,
    Closed,
    Depth,
    FromScheme,
    Given,
    Layer,
    Layers,
    parse_value,
    read_layers,
)
from circlesub.config.yamlfile import show
from circlesub.errors import ConfigError
from circlesub.schemes import EndCondition, Scheme, SchemeError, get_scheme, scheme_class

if TYPE_CHECKING:
    from circlesub.io.units import Page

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
    path_style : {"polyline", "cubic", "arcs"}
        ``output.path_style``; cubic and arcs need every polyline's tolerance (checked here).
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
    units: str | None = None  # output.units (circlesub.io.units)
    page: Page | None = None  # output.page
    strict: bool = False
    corner_angle: float | str | None = "auto"  # degrees, "auto" or None (no corners)
    source: str | None = None
    override_ids: frozenset[str] = frozenset()
    _layers: Layers = field(default_factory=Layers, repr=False, compare=False)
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
            key = BY_KEYWORD.get(name)
            if key is None:
                raise TypeError(f"unknown flag {name!r}; flags: {', '.join(BY_KEYWORD)}")
            if value is None:
                continue
            where = str(key.flag)
            if key.shape != "names":
                layer[key.path] = Given(parse_value(key, value, where, flag=True), where, FLAGS)
                continue
            if not isinstance(value, Mapping):
                raise ConfigError(f"must be a {key.parse.kind}, not {show(value)}", where)
            for sub, v in value.items():
                layer[f"{key.path}.{sub}"] = Given(
                    parse_value(key, v, where, flag=True), where, FLAGS
                )
        return _build(self.source, Layers(self._layers.top, self._layers.polylines, layer))

    def file_keys(self) -> list[str]:
        """The keys the config file sets, at its top or in a ``polylines`` entry (dotted:
        ``output.path_style``, ``options.tension``), sorted, each once."""
        given = set(self._layers.top)
        for layer in self._layers.polylines.values():
            given.update(layer)
        return sorted(given)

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
        return _build(None, Layers())
    from circlesub.config.yamlparse import read_yaml  # PyYAML only for a config file

    document = read_yaml(path, text)
    return _build(document.name, read_layers(document))


# ----------------------------------------------------------------------------- resolving


def _build(source: str | None, layers: Layers) -> Config:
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
    if values["path_style"] in ("cubic", "arcs"):
        missing = [pid for pid, s in per_id.items() if s.tolerance is None]
        if base.tolerance is None or missing:
            who = "" if base.tolerance is None else f" (polyline {missing[0]!r} has none)"
            raise ConfigError(
                f"path_style {values['path_style']} needs a tolerance{who} (tolerance: TOL "
                "in the config, or --tolerance TOL)",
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


def _settings(layers: tuple[Layer, ...], memo: dict[tuple[Any, ...], Settings]) -> Settings:
    """The settings from ``layers`` (weakest first), shared through ``memo``.

    ``memo`` maps what was given, and what results, to one :class:`Settings`: equal
    overrides are resolved once, and polylines whose effective settings are equal get
    the same object (so callers can batch them together).
    """
    merged: Layer = {}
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
    cls = scheme_class(scheme_given.value if scheme_given else BY_PATH["scheme"].default)

    def refused(e: SchemeError, given: Given) -> ConfigError:
        """``e`` at ``given``, saying where the scheme came from if not beside it."""
        message = str(e)
        if scheme_given is None:
            message += f"; scheme {cls.name} is the default"
        elif scheme_given.layer != given.layer:
            by = "by" if scheme_given.layer == FLAGS else "at"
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
        value = merged.get(key.path)
        if value is None:
            default = key.default
            fields[key.attr] = default.get(cls) if isinstance(default, FromScheme) else default
            continue
        if key.check is not None:
            try:
                key.check(value.value, scheme)
            except SchemeError as e:
                raise refused(e, value) from None
        fields[key.attr] = value.value
    if fields.get("depth") == "auto" and fields.get("tolerance") is None:
        depth = merged.get("depth")
        raise ConfigError(
            "depth auto needs a tolerance (tolerance: TOL in the config, or --tolerance TOL)",
            depth.where if depth is not None else None,
        )
    effective_key = ("effective", cls.name, *sorted(scheme.values.items()), *fields.items())
    settings = memo.setdefault(effective_key, Settings(scheme=scheme, **fields))
    memo[given_key] = settings
    return settings
