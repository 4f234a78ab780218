"""``--units`` and ``--page``: CSV/JSON input drawn as SVG in real units (issue 24.5)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from contextlib import chdir
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner, Result

from circlesub.io.units import PX_PER_UNIT, Page, PageError
from circlesub.main import cli
from tests.helpers.runs import one_error_line

SVG = "{http://www.w3.org/2000/svg}"
#: A rectangle from (10, 20) to (100, 60), in whatever unit --units says.
RECT = "x,y\n10,20\n100,20\n100,60\n10,60\n"
#: Written coordinates have 6 decimals (--precision's default): each is within half a
#: unit of the last decimal of the exact product, so in data units within 0.5e-6 / scale.
HALF_ULP_OF_OUTPUT = 0.5e-6


def run(folder: Path, args: list[str], text: str = RECT) -> Result:
    (folder / "r.csv").write_text(text)
    with chdir(folder):
        return CliRunner().invoke(cli, args)


def root_of(result: Result) -> ET.Element:
    assert result.exit_code == 0, result.output
    return ET.fromstring(result.stdout)


def path_points(root: ET.Element) -> np.ndarray:
    d = root.find(f"{SVG}path").get("d")
    return np.array([[float(v) for v in p.split(",")] for p in re.findall(r"[-\d.]+,[-\d.]+", d)])


def length(text: str) -> tuple[float, str]:
    number, unit = re.fullmatch(r"([\d.]+)([a-z]*)", text).groups()
    return float(number), unit


@pytest.mark.parametrize("unit", ["mm", "cm", "in", "px"])
def test_a4_page_keeps_the_data_at_its_coordinates_in_its_unit(tmp_path: Path, unit: str) -> None:
    root = root_of(run(tmp_path, ["refine", "r.csv", "--closed", "--depth", "0", "--units",
                                  unit, "--page", "A4"]))  # fmt: skip
    assert (root.get("width"), root.get("height")) == ("210mm", "297mm")
    # 210 mm and 297 mm in CSS px (96 per inch), to the viewBox's 6 decimals.
    assert root.get("viewBox") == "0 0 793.700787 1122.519685"
    scale = PX_PER_UNIT[unit]
    drawn = path_points(root) / scale
    corners = np.array([[10, 20], [100, 20], [100, 60], [10, 60]], dtype=float)
    assert np.abs(drawn - corners).max() <= HALF_ULP_OF_OUTPUT / scale


def test_units_without_a_page_size_the_page_to_the_data_one_to_one(tmp_path: Path) -> None:
    root = root_of(run(tmp_path, ["refine", "r.csv", "--closed", "--depth", "0",
                                  "--units", "mm"]))  # fmt: skip
    x, y, w, h = (float(v) for v in root.get("viewBox").split())
    width, wu = length(root.get("width"))
    height, hu = length(root.get("height"))
    assert wu == hu == "mm"
    # The data's box (90 x 40 mm) with a 5 % margin of its larger side all round.
    assert (width, height) == (99.0, 49.0)
    # One mm of data is one mm of paper: the viewBox is the page in px, to 6 decimals.
    scale = PX_PER_UNIT["mm"]
    assert abs(w - width * scale) <= 0.5e-6 and abs(h - height * scale) <= 0.5e-6
    assert abs(x - 5.5 * scale) <= 0.5e-6 and abs(y - 15.5 * scale) <= 0.5e-6


@pytest.mark.parametrize(
    ("spec", "size"),
    [
        ("a4-landscape", ("297mm", "210mm")),
        ("Letter", ("8.5in", "11in")),
        ("letter-landscape", ("11in", "8.5in")),
        ("210x297mm", ("210mm", "297mm")),
        ("13.5inx4cm", ("13.5in", "4cm")),
        ("8inx5", ("8in", "5in")),
    ],
)
def test_page_sizes(tmp_path: Path, spec: str, size: tuple[str, str]) -> None:
    root = root_of(run(tmp_path, ["refine", "r.csv", "--page", spec, "--units", "mm"]))
    assert (root.get("width"), root.get("height")) == size
    _, _, w, h = (float(v) for v in root.get("viewBox").split())
    (wn, wu), (hn, hu) = length(size[0]), length(size[1])
    assert abs(w - wn * PX_PER_UNIT[wu]) <= 0.5e-6 and abs(h - hn * PX_PER_UNIT[hu]) <= 0.5e-6


def test_a_bare_page_size_is_in_the_data_units(tmp_path: Path) -> None:
    root = root_of(run(tmp_path, ["refine", "r.csv", "--page", "200x100", "--units", "cm"]))
    assert (root.get("width"), root.get("height")) == ("200cm", "100cm")
    root = root_of(run(tmp_path, ["refine", "r.csv", "--page", "800x600"]))  # px, no --units
    assert (root.get("width"), root.get("height"), root.get("viewBox")) == (
        "800px", "600px", "0 0 800 600"
    )  # fmt: skip


def test_the_config_keys_are_the_flags(tmp_path: Path) -> None:
    (tmp_path / "c.yaml").write_text("output:\n  units: mm\n  page: a4-landscape\n")
    by_config = run(tmp_path, ["refine", "r.csv", "-c", "c.yaml"])
    by_flags = run(tmp_path, ["refine", "r.csv", "--units", "mm", "--page", "A4-landscape"])
    assert by_config.exit_code == 0 and by_config.stdout == by_flags.stdout
    assert 'width="297mm"' in by_config.stdout


@pytest.mark.parametrize(
    ("args", "config", "line"),
    [
        (["--page", "A9"], None, "circlesub: error: --page: not a page size: 'A9'; use a6,"),
        (["--page", "0x10mm"], None, "circlesub: error: --page: a page's sides must be"),
        ([], "output: {page: 12}\n", "circlesub: error: c.yaml:1: output.page: must be a"),
        ([], "output: {units: yd}\n", "circlesub: error: c.yaml:1: output.units: must be one"),
        (["--units", "yd"], None, "circlesub: error: --units: 'yd' is not one of"),
    ],
)
def test_bad_units_and_pages_are_one_line(
    tmp_path: Path, args: list[str], config: str | None, line: str
) -> None:
    if config is not None:
        (tmp_path / "c.yaml").write_text(config)
        args = [*args, "-c", "c.yaml"]
    result = run(tmp_path, ["refine", "r.csv", *args, "-o", "out.svg"])
    assert one_error_line(result).startswith(line), result.stderr
    assert result.exit_code == 2 and not (tmp_path / "out.svg").exists()


def test_svg_input_keeps_its_own_size_with_a_warning(tmp_path: Path) -> None:
    drawing = '<svg xmlns="http://www.w3.org/2000/svg" width="40" height="30" viewBox="0 0 4 3">'
    (tmp_path / "d.svg").write_text(drawing + '<polyline points="0,0 1,2 3,1 4,3"/></svg>')
    plain = run(tmp_path, ["refine", "d.svg"])
    given = run(tmp_path, ["refine", "d.svg", "--units", "mm", "--page", "a4"])
    assert given.exit_code == 0 and given.stdout == plain.stdout
    assert given.stderr == (
        "circlesub: warning: d.svg: SVG input keeps its own width, height and viewBox: "
        "--units and --page ignored\n"
    )
    smoothed = run(tmp_path, ["smooth", "d.svg", "--tolerance", "0.1", "--units", "mm"])
    assert smoothed.exit_code == 0 and "--units and --page ignored" in smoothed.stderr


def test_a_drawing_beyond_the_page_is_drawn_where_it_is_with_a_warning(tmp_path: Path) -> None:
    result = run(tmp_path, ["refine", "r.csv", "--units", "cm", "--page", "a4"])
    assert result.exit_code == 0
    assert result.stderr == (
        "circlesub: warning: r.csv: the drawing reaches beyond the page (a4); it is drawn "
        "at its own coordinates, neither moved nor scaled\n"
    )
    drawn = path_points(ET.fromstring(result.stdout)) / PX_PER_UNIT["cm"]
    assert np.abs(drawn[0] - [10, 20]).max() <= HALF_ULP_OF_OUTPUT / PX_PER_UNIT["cm"]


def test_smooth_writes_real_units_too(tmp_path: Path) -> None:
    args = ["smooth", "r.csv", "--closed", "--tolerance", "0.01"]
    plain = path_points(root_of(run(tmp_path, args)))
    root = root_of(run(tmp_path, [*args, "--units", "in", "--page", "letter"]))
    assert (root.get("width"), root.get("height")) == ("8.5in", "11in")
    # The same fit (in data units, whatever --units), each point written 96 times.
    assert np.abs(path_points(root) / 96.0 - plain).max() <= HALF_ULP_OF_OUTPUT


def test_cubic_paths_are_fitted_in_data_units_and_written_in_px(tmp_path: Path) -> None:
    args = ["refine", "r.csv", "--closed", "--depth", "3", "--tolerance", "0.05",
            "--path-style", "cubic"]  # fmt: skip
    plain = path_points(root_of(run(tmp_path, args)))
    scaled = path_points(root_of(run(tmp_path, [*args, "--units", "mm"])))
    scale = PX_PER_UNIT["mm"]
    assert scaled.shape == plain.shape  # the same segments: the tolerance is in mm
    assert np.abs(scaled / scale - plain).max() <= HALF_ULP_OF_OUTPUT * (1 + 1 / scale)


def test_csv_output_stays_in_the_data_units(tmp_path: Path) -> None:
    args = ["refine", "r.csv", "--depth", "2", "--format", "csv"]
    assert (
        run(tmp_path, [*args, "--units", "mm", "--page", "a4"]).stdout
        == run(tmp_path, args).stdout
    )


def test_a_figure_refuses_real_units(tmp_path: Path) -> None:
    line = one_error_line(run(tmp_path, ["refine", "r.csv", "--comb", "--units", "mm"]))
    assert line.startswith("circlesub: error: --units: ")


def test_page_parser_turns_and_refuses() -> None:
    assert Page.parse(" A4 - landscape ") == Page(297.0, 210.0, "mm", "mm", "a4-landscape")
    assert Page.parse("11x8.5in-landscape").width == 11.0  # already landscape: kept
    with pytest.raises(PageError):
        Page.parse("10mmx")
    # Turned by its length, not its numbers: 1 in is longer than 20 mm.
    assert Page.parse("1inx20mm-landscape").width_unit == "in"
