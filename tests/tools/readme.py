"""Regenerate the generated blocks of README.md (``make readme``); ``--check`` compares.

A block sits between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``:
- ``schemes``: the output of ``circlesub schemes`` (from the registry);
- ``config``: the table of config keys (from ``cli.config.describe_keys``);
- ``refine-help``: ``circlesub refine --help``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from click.testing import CliRunner

from circlesub.config import describe_keys
from circlesub.main import cli

README = Path(__file__).resolve().parents[2] / "README.md"


def run(*args: str) -> str:
    result = CliRunner().invoke(cli, list(args), prog_name="circlesub", terminal_width=88)
    if result.exit_code:
        raise SystemExit(result.output)
    return result.output


def blocks() -> dict[str, str]:
    rows = ["| key | type | default | meaning |", "|---|---|---|---|"]
    for key in describe_keys():
        cells = (key.key, key.type, key.default, key.description)
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return {
        "schemes": "```text\n" + run("schemes") + "```",
        "config": "\n".join(rows),
        "refine-help": "```text\n" + run("refine", "--help") + "```",
    }


def render(text: str) -> str:
    for name, body in blocks().items():
        pattern = re.compile(
            rf"(<!-- {name}:begin -->\n)(?:.*?\n)?(<!-- {name}:end -->)", flags=re.DOTALL
        )
        if not pattern.search(text):
            raise SystemExit(f"README.md has no {name} block")
        text = pattern.sub(lambda m, b=body: m.group(1) + b + "\n" + m.group(2), text)
    return text


def main() -> None:
    old = README.read_text()
    new = render(old)
    if "--check" in sys.argv:
        sys.exit(0 if new == old else "README.md is out of date: run make readme")
    README.write_text(new)


if __name__ == "__main__":
    main()
