"""Limits before work (issue 25, point 6): big inputs refused, or read, without the work
they would cost. Small inputs stand in for big ones: the limit is lowered through the
config, or the size from which a value is cut (:data:`svg_xml.LONG_VALUE`); what is
asserted is the work done (parses, bytes handed to expat), never a time. The big
figures are measured by tests/bench/limits.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner, Result

from circlesub.io.readers import svg_path, svg_xml
from circlesub.main import cli
from tests.helpers.runs import one_error_line

SVG_NS = 'xmlns="http://www.w3.org/2000/svg"'
LIMIT = "(raise limits.max_points in the config)"


def run(*args: str | Path) -> Result:
    return CliRunner().invoke(cli, [*map(str, args)])


@pytest.fixture
def small_limit(tmp_path: Path) -> Path:
    config = tmp_path / "limit.yaml"
    config.write_text("limits:\n  max_points: 50\n")
    return config


def parses(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The length of every path data that :func:`svg_path._parse` reads from now on."""
    seen: list[int] = []
    real = svg_path._parse

    def counted(d: str, *args: object, **kwargs: object) -> list[svg_path.Subpath]:
        seen.append(len(d))
        return real(d, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(svg_path, "_parse", counted)
    return seen


# ------------------------------------------------------------------ max_points while parsing


@pytest.mark.parametrize("command", [["refine"], ["smooth", "--tolerance", "1"]])
@pytest.mark.parametrize("output", ["out.svg", "out.csv"])
def test_a_path_over_max_points_is_refused_before_its_tail_is_read(
    tmp_path: Path, small_limit: Path, command: list[str], output: str, monkeypatch
) -> None:
    """The document-preserving reader (SVG to SVG) parsed the whole ``d`` (and made a
    segment object per command) before it counted: 10M line-tos took 30 s and 1.6 GB.
    Now the drawing commands are counted on the text first: a path of 200 line-tos
    over a limit of 50 is refused without being parsed, before the bad tail that a
    parse would have reported."""
    source = tmp_path / "long.svg"
    source.write_text(f'<svg {SVG_NS}><path id="p" d="M0 0{" L1 2 L3 4" * 100} L5 oops"/></svg>')
    seen = parses(monkeypatch)
    result = run(*command, source, "-c", small_limit, "-o", tmp_path / output)
    line = one_error_line(result)
    assert line.startswith(f"circlesub: error: {source}: ") and line.endswith(LIMIT)
    assert "over the limit of 50" in line and "bad path data" not in line
    assert seen == []
    assert not (tmp_path / output).exists()


def test_a_polyline_over_max_points_is_refused_naming_it(tmp_path: Path, small_limit) -> None:
    """SVG to SVG: a ``points`` list is counted before it is converted, and the refusal
    names the element (it named the file only, after the whole list was read)."""
    source = tmp_path / "long.svg"
    pairs = " ".join(f"{i},{i % 3}" for i in range(200))
    source.write_text(f'<svg {SVG_NS}><polyline points="{pairs}"/></svg>')
    line = one_error_line(run("refine", source, "-c", small_limit, "-o", tmp_path / "out.svg"))
    assert (
        line
        == f"circlesub: error: {source}: polyline[1]: 200 points, over the limit of 50 {LIMIT}"
    )
    assert not (tmp_path / "out.svg").exists()


# ------------------------------------------------------------------ long attribute values


def document(uri: int, path: int) -> bytes:
    """An SVG with an image of a ``uri``-byte data: URI and a path of ``path`` line-tos
    written over several lines."""
    d = "M0 0" + "".join(f" L{k} {k % 5}" + ("\n" if k % 7 == 0 else "") for k in range(path))
    return (
        f'<?xml version="1.0"?>\n<svg {SVG_NS} xmlns:x="http://www.w3.org/1999/xlink">\n'
        f'  <image x:href="data:image/png;base64,{"QUFB" * (uri // 4)}" width="9"/>\n'
        f'  <path id="p" d="{d}" stroke="black"/>\n'
        f"  <polyline points='0,0 5,5 9,1'/>\n</svg>\n"
    ).encode()


def test_long_values_are_cut_before_expat_and_put_back(monkeypatch) -> None:
    """pyexpat hands expat 1 MiB at a time, and expat 2.5 rescans a token that spans
    chunks from its start at each one: a 250 MB data: URI took 25 s to parse. A value
    of LONG_VALUE bytes or more is now cut out first: expat sees a few bytes of it,
    a data: URI is never decoded (it reads ``data:``), any other value is put back as
    expat gives it (newlines as spaces), and the offsets are those of the input."""
    data = document(uri=4000, path=300)
    whole = svg_xml.parse_svg_xml("a.svg", data)
    monkeypatch.setattr(svg_xml, "LONG_VALUE", 1000)
    cut, cuts = svg_xml._cut_long(data)
    assert len(cut) < len(data) - 4000 - 1000 and len(cuts.values) == 2
    parsed = svg_xml.parse_svg_xml("a.svg", data)
    image, path, polyline = list(parsed.root)
    assert image.get("{http://www.w3.org/1999/xlink}href") == "data:"
    assert path.attrib == whole.root[1].attrib and polyline.attrib == whole.root[2].attrib
    assert [parsed.starts[id(e)] for e in parsed.root.iter()] == [
        whole.starts[id(e)] for e in whole.root.iter()
    ]
    assert data[parsed.starts[id(polyline)][0] :].startswith(b"<polyline")


@pytest.mark.parametrize("where", ["after the path, same line", "lines further on"])
def test_an_error_after_a_cut_value_is_placed_in_the_input(monkeypatch, where: str) -> None:
    """Line and column of a parse error are the input's, whatever was cut before it."""
    from circlesub.errors import DataError

    bad = b' stroke="1" <' if where.startswith("after") else b"/>\n\n  <g <"
    data = document(uri=4000, path=300).replace(b' stroke="black"/>', bad)
    messages = []
    for long in (1 << 40, 1000):
        monkeypatch.setattr(svg_xml, "LONG_VALUE", long)
        with pytest.raises(DataError) as error:
            svg_xml.parse_svg_xml("a.svg", data)
        messages.append(error.value.line())
    assert messages[0] == messages[1]
    assert "not well-formed XML (invalid token at column" in messages[0]


@pytest.mark.parametrize("command", [["refine"], ["smooth", "--tolerance", "0.5"]])
def test_svg_to_svg_with_cut_values_writes_the_same_bytes(
    tmp_path: Path, command: list[str], monkeypatch
) -> None:
    """The image is passed through byte for byte, the path refined as before."""
    source = tmp_path / "in.svg"
    source.write_bytes(document(uri=4000, path=300))
    outs = []
    for long in (1 << 40, 1000):
        monkeypatch.setattr(svg_xml, "LONG_VALUE", long)
        out = tmp_path / f"out-{long}.svg"
        assert run(*command, source, "-o", out).exit_code == 0
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    assert b"QUFB" * 1000 in outs[1]
