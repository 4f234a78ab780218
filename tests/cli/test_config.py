"""The YAML config: happy path, flags, per-polyline overrides and every error message."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from circlesub.config import KEYS, Config, describe_keys, load_config
from circlesub.errors import ConfigError
from circlesub.schemes import EndCondition, EndKind, scheme_names
from tests.helpers.profiles import examples

EXAMPLE = """\
scheme: circle-four-point
depth: 5
closed: auto            # auto | true | false
end_conditions:
  start: not-a-knot
  end: {type: fixed-direction, tangent: [1, 0]}
options: {placement: bisector}
output: {precision: 3}
max_points: 1000
limits: {max_bytes: 4096, max_points: 100}
polylines:
  stroke2:
    end_conditions: {end: {type: fixed-direction, tangent: [0, 1]}}
    depth: 3
"""

TOP_KEYS = (
    "scheme, depth, tolerance, simplify, closed, end_conditions, options, output, strict, "
    "corner_angle, max_points, limits, polylines"
)
POLYLINE_KEYS = "scheme, depth, tolerance, simplify, closed, end_conditions, options"


def load(text: str, **flags: Any) -> Config:
    return load_config("cfg.yaml", text).with_flags(**flags)


def error(text: str, **flags: Any) -> str:
    with pytest.raises(ConfigError) as info:
        load(text, **flags)
    assert info.value.exit_code == 2
    return info.value.line()


# ----------------------------------------------------------------------------- happy path


def test_example_config() -> None:
    config = load(EXAMPLE)
    base = config.base
    assert base.scheme.name == "circle-four-point"
    assert base.scheme.values == {"placement": "bisector", "curvature_mean": "weighted"}
    assert base.depth == 5
    assert base.closed == "auto"
    assert base.start == EndCondition(EndKind.NOT_A_KNOT)
    assert base.end == EndCondition(EndKind.FIXED_DIRECTION, (1.0, 0.0))
    assert (config.precision, config.max_points) == (3, 1000)
    assert (config.max_bytes, config.max_input_points) == (4096, 100)
    assert config.source == "cfg.yaml"
    assert config.override_ids == frozenset({"stroke2"})

    stroke2 = config.settings_for("stroke2")
    assert stroke2.depth == 3
    assert stroke2.end == EndCondition(EndKind.FIXED_DIRECTION, (0.0, 1.0))
    assert stroke2.start == base.start  # not overridden: inherited
    assert stroke2.scheme.values == base.scheme.values


def test_polylines_without_overrides_share_the_base_settings() -> None:
    config = load(EXAMPLE)
    assert all(config.settings_for(f"p{i}") is config.base for i in range(10_000))


@pytest.mark.parametrize(
    "text", [None, "", "# only a comment\n", "---\n", "output:\npolylines:\n"]
)
def test_defaults(text: str | None) -> None:
    config = load_config(None if text is None else "cfg.yaml", text)
    base = config.base
    assert base.scheme.name == "circle-four-point"
    assert base.scheme.values == {"placement": "geometric", "curvature_mean": "weighted"}
    assert (base.depth, base.closed) == (4, "auto")
    assert base.start == base.end == EndCondition(EndKind.NOT_A_KNOT)
    assert (config.precision, config.max_points) == (6, 20_000_000)
    assert (config.max_bytes, config.max_input_points) == (256 * 2**20, 10_000_000)
    assert config.override_ids == frozenset()


def test_end_conditions_default_to_the_schemes() -> None:
    base = load("scheme: chaikin").base
    assert base.start == base.end == EndCondition(EndKind.NATURAL)


def test_spellings_are_normalised() -> None:
    config = load("scheme: Four_Point\nclosed: 'TRUE'\nend_conditions: {start: Not_A_Knot}\n")
    assert config.base.scheme.name == "four-point"
    assert config.base.closed is True
    assert config.base.start == EndCondition(EndKind.NOT_A_KNOT)
    # dummy-point needs a point: the spelling is normalised before that is checked
    with pytest.raises(ConfigError, match="dummy-point needs a point"):
        load("end_conditions: {start: Dummy_Point}\n")
    assert load("closed: no").base.closed is False


def test_dummy_point_end() -> None:
    config = load("end_conditions:\n  end: {type: dummy-point, point: [2, 3.5]}\n")
    assert config.base.end == EndCondition(EndKind.DUMMY_POINT, (2.0, 3.5))


def test_read_from_file(tmp_path: Path) -> None:
    path = tmp_path / "cfg.yaml"
    path.write_text("\ufeffdepth: 2\n", encoding="utf-8")  # a BOM is fine
    assert load_config(str(path)).base.depth == 2


def test_merge_keys_and_anchors() -> None:
    config = load(
        "polylines:\n"
        "  a: &fine {depth: 7, closed: true}\n"
        "  b: *fine\n"
        "  c:\n"
        "    <<: *fine\n"
        "    depth: 1\n"
    )
    assert config.settings_for("b") is config.settings_for("a")
    assert (config.settings_for("c").depth, config.settings_for("c").closed) == (1, True)


# ----------------------------------------------------------------------------- flags


def test_flags_override_the_file() -> None:
    config = load(
        EXAMPLE,
        depth=2,
        closed=True,
        start="natural",
        precision=9,
        max_points=50,
        end=None,  # not given
    )
    assert (config.base.depth, config.base.closed) == (2, True)
    assert config.base.start == EndCondition(EndKind.NATURAL)
    assert config.base.end == EndCondition(EndKind.FIXED_DIRECTION, (1.0, 0.0))
    assert (config.precision, config.max_points) == (9, 50)
    assert (config.max_bytes, config.max_input_points) == (4096, 100)  # no flags


def test_false_and_zero_flags_are_given() -> None:
    config = load("closed: true\ndepth: 3", closed=False, depth=0)
    assert (config.base.closed, config.base.depth) == (False, 0)


def test_option_flags_merge_by_name() -> None:
    config = load(
        "options: {placement: bisector}\npolylines:\n  a: {options: {placement: geometric}}\n",
        options={"curvature_mean": "arithmetic"},
    )
    assert config.base.scheme.values == {"placement": "bisector", "curvature_mean": "arithmetic"}
    assert config.settings_for("a").scheme.values["placement"] == "geometric"
    config = load("scheme: four-point", options={"tension": 0.125})
    assert config.base.scheme.values == {"tension": 0.125}


def test_flags_beat_per_polyline_entries() -> None:
    config = load(EXAMPLE, depth=1, end="natural")
    stroke2 = config.settings_for("stroke2")
    assert (stroke2.depth, stroke2.end) == (1, EndCondition(EndKind.NATURAL))


def test_scheme_flag_brings_its_defaults() -> None:
    config = load("depth: 3", scheme="chaikin")
    assert config.base.scheme.name == "chaikin"
    assert config.base.start == config.base.end == EndCondition(EndKind.NATURAL)
    assert config.base.depth == 3


def test_flags_accumulate() -> None:
    config = load_config(None).with_flags(depth=1).with_flags(precision=2)
    assert (config.base.depth, config.precision) == (1, 2)


def test_flags_on_defaults() -> None:
    config = load_config(None).with_flags(scheme="four-point", depth=0)
    assert (config.base.scheme.name, config.base.depth) == ("four-point", 0)
    assert config.source is None


def test_unknown_flag_is_a_programming_error() -> None:
    with pytest.raises(TypeError, match="unknown flag 'tolerence'"):
        load_config(None).with_flags(tolerence=0.1)


def test_sketch_keys() -> None:
    config = load(
        "depth: auto\ntolerance: 0.5\nsimplify: 2\noutput: {path_style: cubic}\nstrict: true\n"
        "polylines:\n  a: {depth: 3, tolerance: 0.1, simplify: null}\n"
    )
    assert (config.base.depth, config.base.tolerance, config.base.simplify) == ("auto", 0.5, 2.0)
    assert (config.path_style, config.strict) == ("cubic", True)
    a = config.settings_for("a")
    assert (a.depth, a.tolerance, a.simplify) == (3, 0.1, None)
    flagged = load("depth: 3\n", depth="auto", tolerance=1, path_style="CUBIC", strict=True)
    assert (flagged.base.depth, flagged.base.tolerance, flagged.path_style) == (
        "auto",
        1.0,
        "cubic",
    )
    with pytest.raises(ConfigError, match="polyline 'b' has none"):
        load("output: {path_style: cubic}\ntolerance: 1\npolylines:\n  b: {tolerance: null}\n")


# ----------------------------------------------------------------------------- overrides


def test_per_polyline_options_merge_by_name() -> None:
    config = load(
        "options: {placement: bisector}\n"
        "polylines:\n"
        "  a: {options: {curvature_mean: arithmetic}}\n"
    )
    assert config.settings_for("a").scheme.values == {
        "placement": "bisector",
        "curvature_mean": "arithmetic",
    }
    assert config.base.scheme.values["curvature_mean"] == "weighted"


def test_per_polyline_scheme() -> None:
    config = load("polylines:\n  a: {scheme: cubic-bspline, depth: 2}\n")
    a = config.settings_for("a")
    assert (a.scheme.name, a.depth, a.start.kind) == ("cubic-bspline", 2, EndKind.NATURAL)
    assert config.base.scheme.name == "circle-four-point"


def test_equal_overrides_share_settings() -> None:
    config = load("polylines:\n  a: {depth: 2}\n  b: {depth: 2}\n  c: {depth: 4}\n")
    assert config.settings_for("a") is config.settings_for("b")
    assert config.settings_for("c") is config.base  # same effective settings as the base


def test_unknown_ids_are_allowed_and_numeric_ids_are_strings() -> None:
    config = load("polylines:\n  1: {depth: 1}\n  never-seen: {depth: 2}\n  empty:\n")
    assert config.settings_for("1").depth == 1
    assert config.override_ids == frozenset({"1", "never-seen"})


# ----------------------------------------------------------------------------- errors

TAKES_NATURAL = "chaikin does not take end condition not-a-knot; it takes: natural"
PLAIN = "a config holds only plain mappings, lists, strings, numbers and booleans"

ERRORS: list[tuple[str, dict[str, Any], str]] = [
    # YAML itself
    (
        "depth: [1",
        {},
        "cfg.yaml:1: invalid YAML: expected ',' or ']', but got '<stream end>' "
        "(while parsing a flow sequence)",
    ),
    (
        "depth: 1\nscheme: a: b\n",
        {},
        "cfg.yaml:2: invalid YAML: mapping values are not allowed here",
    ),
    (
        "scheme: !!python/object/apply:os.system [ls]",
        {},
        f"cfg.yaml:1: invalid YAML: tag !!python/object/apply:os.system is not allowed; {PLAIN}",
    ),
    ("\n\ndepth: !foo 3", {}, f"cfg.yaml:3: invalid YAML: tag !foo is not allowed; {PLAIN}"),
    ("depth: 1\nx: \x00", {}, "cfg.yaml:2: invalid YAML: unacceptable character #x0000"),
    ("depth: 2001-13-45", {}, "cfg.yaml:1: invalid YAML: month must be in 1..12"),
    ("depth: " + "1" * 5000, {}, "cfg.yaml:1: invalid YAML: integer with too many digits"),
    (
        "depth: 1\n---\ndepth: 2\n",
        {},
        "cfg.yaml:2: invalid YAML: expected a single document in the stream, "
        "but found another document",
    ),
    (
        "depth: 1\nscheme: chaikin\ndepth: 2\n",
        {},
        "cfg.yaml:3: depth: duplicate key 'depth' (first on line 1)",
    ),
    ("- depth: 1\n", {}, "cfg.yaml:1: the config must be a mapping of keys to values, not a list"),
    ("depth", {}, "cfg.yaml:1: the config must be a mapping of keys to values, not 'depth'"),
    # unknown keys, with a suggestion
    (
        "sheme: chaikin",
        {},
        f"cfg.yaml:1: sheme: unknown key 'sheme' (did you mean scheme?); valid: {TOP_KEYS}",
    ),
    (
        "depth: 1\noutput:\n  precison: 3\n",
        {},
        "cfg.yaml:3: output.precison: unknown key 'precison' (did you mean precision?); "
        "valid: precision, path_style, units, page",
    ),
    ("tolerance: 0", {}, "cfg.yaml:1: tolerance: must be a number > 0 or null, not 0"),
    ("simplify: -1", {}, "cfg.yaml:1: simplify: must be a number > 0 or null, not -1"),
    ("simplify: .inf", {}, "cfg.yaml:1: simplify: must be a number > 0 or null, not inf"),
    (
        "depth: auto",
        {},
        "cfg.yaml:1: depth: depth auto needs a tolerance (tolerance: TOL in the "
        "config, or --tolerance TOL)",
    ),
    ("strict: 1", {}, "cfg.yaml:1: strict: must be true or false, not 1"),
    (
        "output: {path_style: relative}",
        {},
        "cfg.yaml:1: output.path_style: must be one of polyline, cubic, arcs, not 'relative'",
    ),
    (
        "output: {path_style: cubic}",
        {},
        "cfg.yaml:1: output.path_style: path_style cubic needs a tolerance (tolerance: TOL in "
        "the config, or --tolerance TOL)",
    ),
    (
        "end_conditions: {begin: natural}",
        {},
        "cfg.yaml:1: end_conditions.begin: unknown key 'begin'; valid: start, end",
    ),
    # types and ranges
    ("depth: true", {}, "cfg.yaml:1: depth: must be an integer >= 0 or auto, not true"),
    ("depth: 2.0", {}, "cfg.yaml:1: depth: must be an integer >= 0 or auto, not 2.0"),
    ("depth: '5'", {}, "cfg.yaml:1: depth: must be an integer >= 0 or auto, not '5'"),
    ("depth:", {}, "cfg.yaml:1: depth: must be an integer >= 0 or auto, not null"),
    ("depth: -1", {}, "cfg.yaml:1: depth: must be an integer >= 0 or auto, not -1"),
    ("closed: maybe", {}, "cfg.yaml:1: closed: must be auto, true or false, not 'maybe'"),
    (
        "output: {precision: 13}",
        {},
        "cfg.yaml:1: output.precision: must be an integer from 0 to 12, not 13",
    ),
    (
        "output: {precision: -1}",
        {},
        "cfg.yaml:1: output.precision: must be an integer from 0 to 12, not -1",
    ),
    ("max_points: 0", {}, "cfg.yaml:1: max_points: must be an integer >= 1, not 0"),
    ("limits: {max_bytes: 0}", {}, "cfg.yaml:1: limits.max_bytes: must be an integer >= 1, not 0"),
    (
        "limits:\n  max_points: 1.5e+6\n",
        {},
        "cfg.yaml:2: limits.max_points: must be an integer >= 1, not 1500000.0",
    ),
    (
        "output: 6",
        {},
        "cfg.yaml:1: output: must be a mapping with keys precision, path_style, units, page, "
        "not 6",
    ),
    # schemes and their options
    (
        "scheme: circle-4-point",
        {},
        "cfg.yaml:1: scheme: unknown scheme 'circle-4-point' (did you mean circle-four-point?); "
        "valid: {ALL_SCHEMES}",
    ),
    ("scheme: 4", {}, "cfg.yaml:1: scheme: must be a scheme name ({ALL_SCHEMES}), not 4"),
    (
        "scheme: four-point\noptions: {placement: bisector}\n",
        {},
        "cfg.yaml:2: options.placement: four-point takes no option 'placement'; "
        "its options: tension",
    ),
    (
        "options: {tension: 0.1}",
        {},
        "cfg.yaml:1: options.tension: circle-four-point takes no option 'tension'; "
        "its options: placement, curvature_mean; scheme circle-four-point is the default",
    ),
    (
        "scheme: four-point\noptions:\n  tension: fast\n",
        {},
        "cfg.yaml:3: options.tension: four-point option tension must be a number, not 'fast'",
    ),
    (
        "scheme: four-point\noptions:\n  tension: .inf\n",
        {},
        "cfg.yaml:3: options.tension: four-point option tension must be from -1 to 1, not inf",
    ),
    (
        "options: {placement: middle}",
        {},
        "cfg.yaml:1: options.placement: circle-four-point option placement: 'middle' is not "
        "one of geometric, bisector",
    ),
    (
        "scheme: four-point\noptions: {tension: " + "9" * 400 + "}",
        {},
        "cfg.yaml:2: options.tension: four-point option tension must be finite",
    ),
    (
        "options: {placement: [1]}",
        {},
        "cfg.yaml:1: options.placement: must be a number or a name, not a list",
    ),
    # end conditions
    (
        "scheme: chaikin\ndepth: 5\nend_conditions:\n  start: not-a-knot\n",
        {},
        f"cfg.yaml:4: end_conditions.start: {TAKES_NATURAL}",
    ),
    (
        "end_conditions:\n  end: {type: fixed-direction, tangent: [0, 0]}\n",
        {},
        "cfg.yaml:2: end_conditions.end: fixed-direction tangent must not be zero",
    ),
    (
        "end_conditions:\n  end: {type: fixed-direction}\n",
        {},
        "cfg.yaml:2: end_conditions.end: end condition fixed-direction needs a tangent",
    ),
    (
        "end_conditions:\n  end: {type: fixed-direction, tangent: [1, 0], point: [1, 1]}\n",
        {},
        "cfg.yaml:2: end_conditions.end: end condition fixed-direction: unknown key 'point' "
        "(takes 'type' and 'tangent')",
    ),
    (
        "end_conditions: {start: sideways}",
        {},
        "cfg.yaml:1: end_conditions.start: unknown end condition 'sideways'; valid: natural, "
        "constant-curvature, not-a-knot, fixed-direction, dummy-point",
    ),
    (
        "end_conditions: {start: [1, 0]}",
        {},
        "cfg.yaml:1: end_conditions.start: must be an end condition name or a mapping with a "
        "type, not a list",
    ),
    (
        "end_conditions: {start: {type: [natural]}}",
        {},
        "cfg.yaml:1: end_conditions.start: type must be an end condition name, not a list",
    ),
    (
        "end_conditions: {end: {type: fixed-direction, tangent: [" + "9" * 400 + ", 0]}}",
        {},
        "cfg.yaml:1: end_conditions.end: end condition vector has a number too large",
    ),
    # per-polyline entries
    (
        "polylines:\n  a:\n    output: {precision: 2}\n",
        {},
        "cfg.yaml:3: polylines.a.output: output cannot be set per polyline; "
        f"per-polyline keys: {POLYLINE_KEYS}",
    ),
    (
        "polylines:\n  a:\n    dpeth: 2\n",
        {},
        "cfg.yaml:3: polylines.a.dpeth: unknown key 'dpeth' (did you mean depth?); "
        f"valid: {POLYLINE_KEYS}",
    ),
    (
        "polylines:\n  a: 3\n",
        {},
        f"cfg.yaml:2: polylines.a: must be a mapping with keys {POLYLINE_KEYS}, not 3",
    ),
    (
        "polylines:\n  a:\n    depth: -2\n",
        {},
        "cfg.yaml:3: polylines.a.depth: must be an integer >= 0 or auto, not -2",
    ),
    (
        "scheme: chaikin\npolylines:\n  a:\n    end_conditions: {start: not-a-knot}\n",
        {},
        f"cfg.yaml:4: polylines.a.end_conditions.start: {TAKES_NATURAL}; "
        "scheme chaikin is set at cfg.yaml:1: scheme",
    ),
    (
        "end_conditions: {start: not-a-knot}\npolylines:\n  a: {scheme: chaikin}\n",
        {},
        f"cfg.yaml:1: end_conditions.start: {TAKES_NATURAL}; "
        "scheme chaikin is set at cfg.yaml:3: polylines.a.scheme",
    ),
    # flags
    (
        "scheme: four-point",
        {"options": {"tension": "fast"}},
        "--option: four-point option tension must be a number, not 'fast'",
    ),
    (
        "scheme: four-point",
        {"options": {"placement": "bisector"}},
        "--option: four-point takes no option 'placement'; its options: tension; "
        "scheme four-point is set at cfg.yaml:1: scheme",
    ),
    (
        "",
        {"options": ["tension"]},
        "--option: must be a mapping of option name to a number or a name, not a list",
    ),
    ("", {"depth": -1}, "--depth: must be an integer >= 0 or auto, not -1"),
    ("", {"depth": True}, "--depth: must be an integer >= 0 or auto, not true"),
    ("", {"precision": 13}, "--precision: must be an integer from 0 to 12, not 13"),
    ("", {"max_points": 0}, "--max-points: must be an integer >= 1, not 0"),
    ("", {"scheme": "nope"}, "--scheme: unknown scheme 'nope'; valid: {ALL_SCHEMES}"),
    ("", {"closed": "sometimes"}, "--closed: must be auto, true or false, not 'sometimes'"),
    ("", {"start": "fixed-direction"}, "--start: end condition fixed-direction needs a tangent"),
    (
        "scheme: chaikin",
        {"end": "not-a-knot"},
        f"--end: {TAKES_NATURAL}; scheme chaikin is set at cfg.yaml:1: scheme",
    ),
    (
        "depth: 2\noptions:\n  placement: bisector\n",
        {"scheme": "four-point"},
        "cfg.yaml:3: options.placement: four-point takes no option 'placement'; "
        "its options: tension; scheme four-point is set by --scheme",
    ),
    (
        "end_conditions: {start: not-a-knot}",
        {"scheme": "chaikin"},
        f"cfg.yaml:1: end_conditions.start: {TAKES_NATURAL}; scheme chaikin is set by --scheme",
    ),
    (
        "polylines:\n  a:\n    end_conditions: {end: {type: fixed-direction, tangent: [0, 1]}}\n",
        {"scheme": "cubic-bspline"},
        "cfg.yaml:3: polylines.a.end_conditions.end: cubic-bspline does not take end condition "
        "fixed-direction; it takes: natural; scheme cubic-bspline is set by --scheme",
    ),
]


@pytest.mark.parametrize(("text", "flags", "expected"), ERRORS)
def test_error_message(text: str, flags: dict[str, Any], expected: str) -> None:
    # other test modules may register schemes after this one is imported
    expected = expected.replace("{ALL_SCHEMES}", ", ".join(scheme_names()))
    assert error(text, **flags) == f"circlesub: error: {expected}"


def test_a_flag_can_mend_what_it_would_break() -> None:
    # the file's end condition is overridden by the flag, so chaikin never sees it
    config = load("end_conditions: {start: not-a-knot}", scheme="chaikin", start="natural")
    assert config.base.start == EndCondition(EndKind.NATURAL)


def test_missing_file(tmp_path: Path) -> None:
    path = str(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert info.value.line() == (
        f"circlesub: error: {path}: cannot read config: No such file or directory"
    )


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "cfg.yaml"
    path.write_bytes(b"depth: 1\nscheme: \xff\n")
    with pytest.raises(ConfigError) as info:
        load_config(str(path))
    assert info.value.line() == f"circlesub: error: {path}:2: config is not UTF-8 text"


# ----------------------------------------------------------------------------- schema table


def test_describe_keys_covers_the_table() -> None:
    rows = describe_keys()
    assert [row.key for row in rows] == [k.path for k in KEYS]
    assert all(len(row) == 4 and all(isinstance(x, str) and x for x in row) for row in rows)
    by_key = {row.key: row for row in rows}
    assert by_key["depth"].default == "4"
    assert by_key["output.precision"].type == "integer from 0 to 12"
    assert POLYLINE_KEYS in by_key["polylines"].description


def test_defaults_come_from_the_table() -> None:
    config = load_config(None)
    defaults = {k.path: k.default for k in KEYS}
    assert config.base.scheme.name == defaults["scheme"]
    assert config.base.depth == defaults["depth"]
    assert config.precision == defaults["output.precision"]
    assert config.max_points == defaults["max_points"]
    assert config.max_input_points == defaults["limits.max_points"]


# ----------------------------------------------------------------------------- properties

WORDS = st.sampled_from(
    [
        *TOP_KEYS.split(", "),
        *("start", "end", "precision", "max_bytes", "type", "tangent", "point"),
        *("placement", "tension", "curvature_mean", "stroke2", "<<", "depht"),
    ]
)
SCALARS = (
    st.none()
    | st.booleans()
    | st.integers(-3, 30)
    | st.integers()
    | st.floats()
    | st.sampled_from(["auto", "natural", "fixed-direction", "dummy-point", "chaikin"])
    | st.sampled_from(["four-point", "bisector", "not-a-knot", "cubic-bspline"])
    | st.text(max_size=5)
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(WORDS, inner, max_size=4),
    max_leaves=12,
)
DOCUMENTS = st.dictionaries(WORDS, VALUES, max_size=6).map(yaml.safe_dump)


def _config_or_error(text: str) -> None:
    try:
        result = load_config("cfg.yaml", text)
    except ConfigError as e:
        assert e.line().startswith("circlesub: error: cfg.yaml")
        assert "\n" not in e.line()
    else:
        assert isinstance(result, Config)


@settings(max_examples=examples(2.5))
@given(st.text(max_size=80))
def test_any_text_gives_a_config_or_a_config_error(text: str) -> None:
    _config_or_error(text)


@settings(max_examples=examples(2.5))
@given(DOCUMENTS)
def test_any_yaml_mapping_gives_a_config_or_a_config_error(text: str) -> None:
    _config_or_error(text)


def test_the_briefs_example_message() -> None:
    pytest.importorskip("circlesub.schemes.circlefit")  # registers circle-fit
    text = "scheme: circle-fit\ndepth: 5\nend_conditions:\n  start: not-a-knot\n"
    assert error(text) == (
        "circlesub: error: cfg.yaml:4: end_conditions.start: circle-fit does not take end "
        "condition not-a-knot; it takes: natural, constant-curvature, fixed-direction, "
        "dummy-point"
    )
