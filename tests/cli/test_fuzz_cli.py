"""Fuzzing the whole ``circlesub refine`` (hypothesis): never a traceback.

Whatever the input, config and flags, a run either succeeds with finite output, or fails
with a documented error: exit 1 (data) or 2 (usage, config) and exactly one stderr line
starting ``circlesub: error:`` (after warnings, if any). The example counts follow the
hypothesis profile of conftest.py: "ci" by default, many more under ``make fuzz``
(CIRCLESUB_FUZZ=1).
"""

from __future__ import annotations

import json
import math
import re
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from click.testing import CliRunner, Result
from hypothesis import event, given
from hypothesis import strategies as st

from circlesub.errors import DataError
from circlesub.io.readers import Limits, read_document
from circlesub.main import cli
from circlesub.schemes import scheme_class, scheme_names

SCHEMES = scheme_names()
ARC = "x,y\n0,0\n1,0.5\n2,0.6\n3,0.5\n4,0\n"

# ------------------------------------------------------------------ checking a run


def check_run(result: Result, outputs: dict[str, Path], stdout_format: str | None) -> None:
    """Success with finite outputs, or one documented error line; never a traceback."""
    event(f"exit {result.exit_code}")
    exc = result.exception
    assert exc is None or isinstance(exc, SystemExit), repr(exc)
    assert "Traceback" not in result.stderr
    lines = result.stderr.splitlines()
    if result.exit_code == 0:
        assert all(line.startswith("circlesub: ") for line in lines), result.stderr
        assert not any(line.startswith("circlesub: error:") for line in lines)
        for fmt, path in outputs.items():
            check_finite(fmt, path.read_text())
        if stdout_format is not None:
            check_finite(stdout_format, result.stdout)
        return
    assert result.exit_code in (1, 2), (result.exit_code, result.stderr)
    assert lines, "an error without a message"
    assert lines[-1].startswith("circlesub: error: "), result.stderr
    assert all(line.startswith("circlesub: warning: ") for line in lines[:-1]), result.stderr
    for path in outputs.values():
        assert not path.exists(), f"{path.name} written by a failed run"
    assert result.stdout == ""


def check_finite(fmt: str, text: str) -> None:
    """Every coordinate written is a finite number."""
    if fmt == "svg":  # the SVG reader refuses non-finite coordinates
        try:
            read_document("out.svg", text.encode(), "svg", limits=Limits(max_points=10**9))
        except DataError as e:  # only lone points, written unrefined (too short)
            assert e.message.startswith("no polylines found"), e.message
            numbers = re.findall(r"[-+\d.eE]+", " ".join(re.findall(r' d="([^"]*)"', text)))
            assert numbers and all(math.isfinite(float(v)) for v in numbers)
    elif fmt == "json":
        for polyline in json.loads(text)["polylines"]:
            assert all(math.isfinite(v) for point in polyline["points"] for v in point)
    else:  # points or curvature CSV (ids here have no commas); empty cells are NaN
        header, *rows = text.splitlines()
        names = header.split(",")
        coords = [i for i, n in enumerate(names) if n in ("x", "y", "z", "s")]
        assert coords, header
        for row in rows:
            cells = row.split(",")
            assert all(math.isfinite(float(cells[i])) for i in coords), row


def run(args: list[str], stdin: bytes | None = None) -> Result:
    return CliRunner().invoke(cli, ["refine", *args], input=stdin)


# ------------------------------------------------------------------ strategies

# Coordinates go to the limits of float64: overflow (1e300 squared, 1.5e308 doubled),
# underflow (subnormals), tension at its bounds. The bugs these found when this was
# written (1/length overflowing in curvature and circle-four-point, hypot on huge
# normals, refined points beyond the float range, GEOS on subnormal coordinates,
# a read size beyond an index) are fixed; `make fuzz` runs many more examples.
FULL_RANGE = True
EXTREMES = [0.0, 1.0, -1.0, 0.5, 1e-9, -1e-9, 1e9, -1e9]
if FULL_RANGE:
    EXTREMES += [1e-300, -1e-300, 1e100, 1e300, -1e300, 5e-324, 1.5e308]

# Few distinct values make repeats, cusps and collinear runs likely.
coordinate = st.one_of(
    st.floats(-1e6, 1e6, allow_nan=False, allow_subnormal=FULL_RANGE), st.sampled_from(EXTREMES)
)


@st.composite
def polylines(draw: st.DrawFn) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """1 to 3 polylines of 1 to 12 points, 2D or 3D, sometimes with normals (2D)."""
    dim = draw(st.sampled_from([2, 3]))
    pool = draw(st.lists(coordinate, min_size=2, max_size=6))
    with_normals = dim == 2 and draw(st.booleans())
    out = []
    for _ in range(draw(st.integers(1, 3))):
        n = draw(st.integers(1, 12))
        if draw(st.booleans()):  # collinear: points on one line through the pool
            t = np.array(draw(st.lists(st.sampled_from(pool), min_size=n, max_size=n)))
            direction = np.array(draw(st.lists(st.sampled_from(pool), min_size=dim, max_size=dim)))
            with np.errstate(all="ignore"):
                pts = t[:, None] * direction[None, :]
            if not np.isfinite(pts).all():
                pts = np.outer(np.arange(n, dtype=float), np.ones(dim))
        else:
            cells = draw(st.lists(st.sampled_from(pool), min_size=n * dim, max_size=n * dim))
            pts = np.array(cells, dtype=np.float64).reshape(n, dim)
        normals = None
        if with_normals:
            cells = draw(st.lists(st.sampled_from([*pool, 0.0]), min_size=2 * n, max_size=2 * n))
            normals = np.array(cells, dtype=np.float64).reshape(n, 2)
        out.append((pts, normals))
    return out


def as_csv(polys: list[tuple[np.ndarray, np.ndarray | None]]) -> bytes:
    dim = polys[0][0].shape[1]
    normals = polys[0][1] is not None
    header = ["polyline", "x", "y", "z"][: dim + 1] + (["nx", "ny"] if normals else [])
    rows = [",".join(header)]
    for k, (pts, nrm) in enumerate(polys):
        for i, p in enumerate(pts):
            cells = [f"p{k}", *map(repr, p.tolist())]
            if nrm is not None:
                cells += map(repr, nrm[i].tolist())
            rows.append(",".join(cells))
    return ("\n".join(rows) + "\n").encode()


def as_json(polys: list[tuple[np.ndarray, np.ndarray | None]], closed: bool | None) -> bytes:
    items: list[dict[str, Any]] = []
    for k, (pts, nrm) in enumerate(polys):
        item: dict[str, Any] = {"id": f"p{k}", "points": pts.tolist()}
        if closed is not None:
            item["closed"] = closed
        if nrm is not None:
            item["normals"] = nrm.tolist()
        items.append(item)
    return json.dumps({"polylines": items}).encode()


VECTORS = ["1,0", "0,1", "-3,4", "1e-9,1"]
# Mistakes, one of which a run may carry: values no scheme takes, or not this one.
MISTAKES = [
    ["--depth", "-1"],
    ["--depth", "x"],
    ["--depth", "65"],
    ["--depth", "auto"],
    ["--open", "--closed"],
    ["--start", "fixed-direction:0,0"],
    ["--start", "fixed-direction:1,0,0"],
    ["--end", "dummy-point:1e300,-1e300"],
    ["--end", "natural:1"],
    ["--end", "bogus"],
    ["--start", ""],
    ["--end", "not-a-knot"],
    ["-O", "tension=-5"],
    ["-O", "tension=nan"],
    ["-O", "placement=nope"],
    ["-O", "sagitta_fraction=-1"],
    ["-O", "bogus=1"],
    ["-O", "novalue"],
    ["--precision", "-1"],
    ["--precision", "13"],
    ["--max-points", "0"],
    ["--max-points", "7"],
    ["--tolerance", "0"],
    ["--tolerance", "-1"],
    ["--bogus"],
    *([["-O", "tension=1e308"]] if FULL_RANGE else []),
]


@st.composite
def flags(draw: st.DrawFn, scheme: str) -> list[str]:
    """Refine flags valid for ``scheme`` (mostly), sometimes with one mistake."""
    cls = scheme_class(scheme)
    # Keep every run small (depth auto with a tiny tolerance goes up to max_points).
    words: list[str] = ["--max-points", "20000", "--depth", str(draw(st.integers(0, 3)))]
    words += draw(st.sampled_from([[], ["--open"], ["--closed"]]))
    ends = [k.value for k in cls.end_conditions]
    for flag in ("--start", "--end"):
        if draw(st.booleans()):
            end = draw(st.sampled_from(ends))
            if end in ("fixed-direction", "dummy-point"):
                end += ":" + draw(st.sampled_from(VECTORS))
            words += [flag, end]
    for option in cls.options:
        if draw(st.booleans()):
            choices = option.choices or (option.default, 0.0, 0.1)
            words += ["-O", f"{option.name}={draw(st.sampled_from(choices))}"]
    if draw(st.booleans()):
        words += ["--precision", str(draw(st.integers(0, 12)))]
    words += draw(st.sampled_from([[], ["-q"], ["-v"], ["--flatten-curves"]]))
    # About one run in four carries a mistake (one_of picks its branches evenly).
    mistake = draw(st.one_of(st.none(), st.none(), st.none(), st.sampled_from(MISTAKES)))
    words += mistake or []
    return words


# ------------------------------------------------------------------ the tests


@pytest.mark.parametrize("scheme", SCHEMES)
@given(
    data=st.data(),
    polys=polylines(),
    fmt=st.sampled_from(["csv", "json"]),
    json_closed=st.sampled_from([None, True, False]),
    out_fmt=st.sampled_from(["svg", "csv", "json"]),
    curvature=st.booleans(),
    stdin=st.booleans(),
)
def test_fuzz_polylines_and_flags_through_every_scheme(
    scheme: str,
    data: st.DataObject,
    polys: list[tuple[np.ndarray, np.ndarray | None]],
    fmt: str,
    json_closed: bool | None,
    out_fmt: str,
    curvature: bool,
    stdin: bool,
) -> None:
    """Arbitrary finite polylines (repeats, collinear runs, extremes) and random flags."""
    words = data.draw(flags(scheme), label="flags")
    text = as_csv(polys) if fmt == "csv" else as_json(polys, json_closed)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        outputs = {out_fmt: folder / f"out.{out_fmt}"}
        if curvature:
            outputs["curvature"] = folder / "curvature.csv"
        args = ["--scheme", scheme, *words, "-o", str(outputs[out_fmt])]
        if curvature:
            args += ["--curvature", str(outputs["curvature"])]
        if stdin:
            result = run(["-", "--input-format", fmt, *args], stdin=text)
        else:
            source = folder / f"in.{fmt}"
            source.write_bytes(text)
            result = run([str(source), *args])
        check_run(result, outputs, None)


@given(
    polys=polylines(),
    scheme=st.sampled_from(SCHEMES),
    depth=st.integers(0, 3),
    closed=st.sampled_from([[], ["--open"], ["--closed"]]),
)
def test_fuzz_valid_flags_to_stdout(
    polys: list[tuple[np.ndarray, np.ndarray | None]],
    scheme: str,
    depth: int,
    closed: list[str],
) -> None:
    """Valid flags only, output on stdout: the common path, checked for finite output."""
    args = ["-", "--input-format", "csv", "--scheme", scheme, "--depth", str(depth), *closed]
    result = run([*args, "--format", "csv", "-o", "-"], stdin=as_csv(polys))
    check_run(result, {}, "csv")


yaml_scalar = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 8),
    st.sampled_from([10**30, -(10**30), 2**63, 0.5, -0.0, 1e308, math.inf, math.nan]),
    st.sampled_from(
        [*SCHEMES, "auto", "natural", "not-a-knot", "fixed-direction", "dummy-point", "x", ""]
    ),
)
yaml_value = st.recursive(
    yaml_scalar,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3),
        st.dictionaries(st.sampled_from(["type", "tangent", "point", "a", "start"]), inner),
    ),
    max_leaves=6,
)
CONFIG_KEYS = [
    "scheme",
    "depth",
    "closed",
    "tolerance",
    "end_conditions",
    "options",
    "output",
    "max_points",
    "limits",
    "polylines",
    "deph",
    "Scheme",
]
config_mapping = st.dictionaries(st.sampled_from(CONFIG_KEYS), yaml_value, max_size=4)
nested_config = st.fixed_dictionaries(
    {},
    optional={
        "end_conditions": st.dictionaries(st.sampled_from(["start", "end", "both"]), yaml_value),
        "output": st.dictionaries(st.sampled_from(["precision", "precison"]), yaml_value),
        "limits": st.dictionaries(st.sampled_from(["max_bytes", "max_points"]), yaml_value),
        "polylines": st.dictionaries(st.sampled_from(["polyline-1", "7", "x"]), config_mapping),
    },
)


def run_config(text: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "c.yaml").write_text(text, encoding="utf-8")
        (folder / "in.csv").write_text(ARC)
        out = folder / "out.svg"
        result = run([str(folder / "in.csv"), "-c", str(folder / "c.yaml"), "-o", str(out)])
        check_run(result, {"svg": out}, None)


@given(st.text(max_size=200))
def test_fuzz_any_text_as_config(text: str) -> None:
    run_config(text)


@given(st.one_of(config_mapping, nested_config))
def test_fuzz_yaml_mappings_as_config(config: dict[str, Any]) -> None:
    run_config(yaml.safe_dump(config, allow_unicode=True))


@given(data=st.binary(max_size=400), fmt=st.sampled_from(["csv", "svg", "json"]))
def test_fuzz_arbitrary_bytes_as_input(data: bytes, fmt: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.svg"
        result = run(["-", "--input-format", fmt, "-o", str(out)], stdin=data)
        check_run(result, {"svg": out}, None)
