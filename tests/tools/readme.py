"""Regenerate the generated blocks of the docs (``make readme``); ``--check`` compares.

A block sits between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->`` in the page
:data:`PAGES` names for it:

- ``circlesub-help``, ``refine-help``, ``plot-help``, ``compare-help``,
  ``artifacts-help``, ``schemes-help``, ``diff-help``, ``goldens-help``: each
  command's ``--help``;
- ``schemes``: the output of ``circlesub schemes`` (from the registry);
- ``config``: the table of config keys (from ``describe_keys``).
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from pathlib import Path

from click.testing import CliRunner

from circlesub.config import describe_keys
from circlesub.main import cli

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"

#: The generated blocks of each page, in the order they appear there.
PAGES: dict[str, tuple[str, ...]] = {
    "docs/commands.md": (
        "circlesub-help",
        "refine-help",
        "smooth-help",
        "plot-help",
        "compare-help",
        "artifacts-help",
        "schemes",
        "schemes-help",
        "diff-help",
        "goldens-help",
    ),
    "docs/config.md": ("config",),
}


#: The width click wraps a user's ``--help`` at: its default max_width of 80, less 2
#: (a terminal wider than that still gets 78; terminal_width given here wins over both).
HELP_WIDTH = 78


def run(*args: str) -> str:
    result = CliRunner().invoke(cli, list(args), prog_name="circlesub", terminal_width=HELP_WIDTH)
    if result.exit_code:
        raise SystemExit(result.output)
    return result.output


def text_block(*args: str) -> Callable[[], str]:
    return lambda: "```text\n" + run(*args) + "```"


def config_table() -> str:
    rows = ["| key | type | default | meaning |", "|---|---|---|---|"]
    for key in describe_keys():
        cells = (key.key, key.type, key.default, key.description)
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows)


#: How each block is made.
BLOCKS: dict[str, Callable[[], str]] = {
    "circlesub-help": text_block("--help"),
    "refine-help": text_block("refine", "--help"),
    "smooth-help": text_block("smooth", "--help"),
    "plot-help": text_block("plot", "--help"),
    "compare-help": text_block("compare", "--help"),
    "artifacts-help": text_block("artifacts", "--help"),
    "schemes": text_block("schemes"),
    "schemes-help": text_block("schemes", "--help"),
    "diff-help": text_block("diff", "--help"),
    "goldens-help": text_block("goldens", "--help"),
    "config": config_table,
}


def render(page: str, text: str) -> str:
    """``text`` (the contents of ``page``) with its generated blocks made anew."""
    for name in PAGES[page]:
        pattern = re.compile(
            rf"(<!-- {name}:begin -->\n)(?:.*?\n)?(<!-- {name}:end -->)", flags=re.DOTALL
        )
        if not pattern.search(text):
            raise SystemExit(f"{page} has no {name} block")
        body = BLOCKS[name]()
        text = pattern.sub(lambda m, b=body: m.group(1) + b + "\n" + m.group(2), text)
    return text


def main() -> None:
    stale = []
    for page in PAGES:
        path = ROOT / page
        old = path.read_text()
        new = render(page, old)
        if new != old:
            stale.append(page)
            if "--check" not in sys.argv:
                path.write_text(new)
    if stale and "--check" in sys.argv:
        sys.exit(f"out of date: {', '.join(stale)}: run make readme")


if __name__ == "__main__":
    main()
