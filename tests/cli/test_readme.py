"""The README is a short front door, the docs' generated blocks are current, and every
relative link in README.md and docs/*.md leads to a file (and heading) in the repository."""

import re
import shlex
from contextlib import chdir
from pathlib import Path

import pytest
from click.testing import CliRunner

from circlesub.main import cli
from tests.tools import readme

ROOT = readme.ROOT
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

#: ``[text](target)`` and ``![alt](target)``, an optional title after the target.
INLINE_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+(?:\"[^\"]*\"|'[^']*'))?\s*\)")
#: ``[label]: target`` reference definitions.
REFERENCE_LINK = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s|$)", flags=re.MULTILINE)
FENCE = re.compile(r"^(```|~~~).*?^\1", flags=re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r"`[^`\n]*`")


@pytest.mark.parametrize("page", sorted(readme.PAGES))
def test_generated_blocks_are_current(page):
    text = (ROOT / page).read_text()
    assert readme.render(page, text) == text, f"{page} is out of date: run `make readme`"


def test_readme_shows_the_two_commands_first():
    text = readme.README.read_text()
    first_code = text.index("```")
    assert "make demo" in text[first_code : first_code + 200]
    assert "make test" in text[first_code : first_code + 200]


def test_readme_is_a_front_door():
    # The reference lives in docs/; the README stays short enough to read at once.
    size = len(readme.README.read_bytes())
    assert size <= 10 * 1024, f"README.md is {size:,} bytes; move reference text to docs/"


def prose(text: str) -> str:
    """``text`` without fenced code blocks and code spans, where links are not links."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def links(text: str) -> list[str]:
    body = prose(text)
    return INLINE_LINK.findall(body) + REFERENCE_LINK.findall(body)


def anchor(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to ``-``."""
    text = re.sub(r"[`*_]|<[^>]+>", "", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path: Path) -> set[str]:
    found: set[str] = set()
    for line in prose(path.read_text()).splitlines():
        match = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if match:
            slug = anchor(match.group(1))
            n, unique = 0, slug
            while unique in found:  # GitHub numbers repeated headings: -1, -2, ...
                n += 1
                unique = f"{slug}-{n}"
            found.add(unique)
    return found


def is_relative(target: str) -> bool:
    return not re.match(r"[a-z][a-z0-9+.-]*:", target, flags=re.IGNORECASE)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    broken = []
    for target in filter(is_relative, links(page.read_text())):
        path_part, _, fragment = target.partition("#")
        path = (page.parent / path_part).resolve() if path_part else page
        if not path.is_relative_to(ROOT) or not path.exists():
            broken.append(f"{target}: no such file in the repository")
        elif fragment and path.suffix == ".md" and fragment not in anchors(path):
            broken.append(f"{target}: no heading #{fragment} in {path.name}")
    assert not broken, f"{page.relative_to(ROOT)}: " + "; ".join(broken)


def test_link_checker_finds_every_link():
    # The checker itself: links in code are ignored, real ones are all found.
    text = "[a](x.md) ![b](figures/y.png 'title') `[c](no.md)`\n```\n[d](no.md)\n```\n[e]: z.md\n"
    assert links(text) == ["x.md", "figures/y.png", "z.md"]
    assert anchor("2. Circle-preserving four-point [SD]") == "2-circle-preserving-four-point-sd"
    assert anchor("The curvature comb: `refine --comb`") == "the-curvature-comb-refine---comb"


HELPS = [[], *([name] for name in ("refine", "smooth", "plot", "compare", "artifacts",
                                    "schemes", "diff", "goldens"))]  # fmt: skip


@pytest.mark.parametrize("columns", ["200", "80"])
def test_help_is_generated_at_the_width_a_user_sees(monkeypatch, columns: str) -> None:
    # A terminal of any width from 80 up gets click's max_width of 80, less 2: the docs'
    # blocks are made at that width (they were at 88, wider than any user's). CliRunner
    # forces its own width, so click's formatter is asked directly, as a terminal would.
    import click

    monkeypatch.setenv("COLUMNS", columns)
    assert click.HelpFormatter().width == readme.HELP_WIDTH


@pytest.mark.parametrize("command", HELPS, ids=lambda c: " ".join(c) or "circlesub")
def test_help_lines_fit_in_80_columns(command: list[str]) -> None:
    lines = readme.run(*command, "--help").splitlines()
    long = [line for line in lines if len(line) > 80]
    assert not long, f"help lines over 80 columns: {long}"


def lowest_y(scheme: str, start: str) -> float:
    """The lowest refined y of docs/end-conditions.md's hairpin at depth 5."""
    hairpin = "x,y\n0,0\n10,0\n5,1\n3,4\n4,8\n"
    args = ["refine", "-", "--scheme", scheme, "--depth", "5", "--start", start, "--format", "csv"]
    result = CliRunner().invoke(cli, args, input=hairpin)
    assert result.exit_code == 0, result.output
    return min(float(row.split(",")[3]) for row in result.stdout.splitlines()[1:])


def test_the_hairpin_numbers_are_the_tools() -> None:
    # Each number of "At a hairpin" (two decimals, as the page prints them), computed.
    text = " ".join((ROOT / "docs/end-conditions.md").read_text().split())
    ends = ("natural", "constant-curvature", "not-a-knot", "fixed-direction:1,0",
            "dummy-point:-1,0")  # fmt: skip
    four = [f"{y:.2f}" for y in sorted(lowest_y("four-point", e) for e in ends)]
    c4 = {e.partition(":")[0]: f"{lowest_y('circle-four-point', e):.2f}" for e in ends}
    assert c4["natural"] == c4["fixed-direction"] == c4["dummy-point"]
    fits = {
        s: {e.partition(":")[0]: f"{lowest_y(s, e):.2f}" for e in ends if e != "not-a-knot"}
        for s in ("circle-fit", "conic-fit")
    }
    for fit in fits.values():
        assert fit["natural"] == fit["fixed-direction"] == fit["dummy-point"]
    assert fits["circle-fit"]["constant-curvature"] == fits["conic-fit"]["constant-curvature"]
    expected = [
        f"four-point {four[-1]} to {four[0]}",
        f"circle-four-point {c4['natural']} (`natural`, `fixed-direction`, `dummy-point`)",
        f"{c4['constant-curvature']} (`constant-curvature`, whose",
        f"{c4['not-a-knot']} (`not-a-knot`",
        f"circle-fit and conic-fit {fits['circle-fit']['constant-curvature']} "
        f"(`constant-curvature`) or circle-fit {fits['circle-fit']['natural']} and "
        f"conic-fit {fits['conic-fit']['natural']} (`natural`",
    ]
    assert [e for e in expected if e not in text] == []


def test_fixtures_readme_counts_the_real_drawings() -> None:
    text = " ".join((ROOT / "fixtures/README.md").read_text().split())
    cases = sorted(ROOT.glob("fixtures/real-*/input.svg"))
    drawings = sorted((ROOT / "fixtures/smooth-drawings").glob("*.svg"))
    assert f"**{len(cases) + len(drawings)} real drawings**" in text
    assert f"the {len(cases)} `real-*` cases and the {len(drawings)} of `smooth-drawings/`" in text
    commands = {p.read_text().strip() for p in ROOT.glob("fixtures/*/command")}
    assert "`command` (optional)" in text and all(f"`{c}`" in text for c in commands)


def test_sketch_page_shows_the_demo_job(tmp_path: Path) -> None:
    # docs/sketch.md's command and YAML are the demo's config: the same bytes as its golden.
    from circlesub.config import load_config

    text = (ROOT / "docs/sketch.md").read_text()
    (command,) = [b for b in fenced(text, "sh") if "--simplify" in b]
    args = shlex.split(command.replace("\\\n", " "))
    assert args[:2] == ["circlesub", "refine"]
    out = args.index("-o") + 1
    args[out] = str(tmp_path / "smooth.svg")
    with chdir(ROOT):
        result = CliRunner().invoke(cli, args[1:])
    assert result.exit_code == 0, result.output
    demo = ROOT / "fixtures/sketch-demo"
    assert (tmp_path / "smooth.svg").read_bytes() == (demo / "expected.svg").read_bytes()
    (yaml,) = fenced(text, "yaml")
    (tmp_path / "page.yaml").write_text(yaml)
    page, golden = load_config(str(tmp_path / "page.yaml")), load_config(str(demo / "config.yaml"))
    assert page.settings_for("face") == golden.settings_for("face")
    assert (page.precision, page.path_style) == (golden.precision, golden.path_style)


def fenced(text: str, lang: str) -> list[str]:
    """The bodies of ``text``'s fenced blocks of language ``lang``."""
    return re.findall(rf"^```{lang}\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL)
