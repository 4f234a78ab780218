"""Every shell example of README.md and docs/*.md runs as written (issue 26, point 6).

A page's ``sh`` and ``console`` blocks that hold a ``circlesub`` command run in order,
from a temporary folder holding a copy of ``fixtures/`` (so the examples name the
repository's own files, and what they write stays in the copy). ``circlesub`` stages run
in process (CliRunner); other lines and stages (``awk``, ``printf``, ``cut``) run in
bash. Each circlesub stage must exit 0, or the code a comment on its line states
(``# exit 3: ...``).
"""

from __future__ import annotations

import glob
import re
import shlex
import shutil
import subprocess
from contextlib import chdir
from dataclasses import dataclass
from pathlib import Path

import pytest
from click.testing import CliRunner

from circlesub.main import cli
from tests.tools import readme

ROOT = readme.ROOT
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^```(?:sh|console)\n(.*?)^```", flags=re.MULTILINE | re.DOTALL)
#: The exit a line's comment states: ``# exit 3: spiral.svg missing``.
STATED_EXIT = re.compile(r"#.*\bexit (\d+)")


@dataclass(frozen=True)
class Example:
    line: int  # of the page, where the command starts
    text: str  # the command, continuation lines joined


def examples(text: str) -> list[Example]:
    """The commands of the blocks of ``text`` that hold a circlesub command."""
    found = []
    for block in BLOCK.finditer(text):
        start = text[: block.start(1)].count("\n") + 1
        commands, pending, first = [], "", 0
        for k, raw in enumerate(block.group(1).splitlines()):
            line = raw[2:] if raw.startswith("$ ") else raw
            if not pending and (not line.strip() or line.lstrip().startswith("#")):
                continue
            first = first if pending else start + k
            pending += line
            if pending.endswith("\\"):
                pending = pending[:-1] + " "
                continue
            try:
                shlex.split(pending, comments=True)
            except ValueError:  # a quote open across lines (awk's program)
                pending += "\n"
                continue
            commands.append(Example(first, pending))
            pending = ""
        if any(c.text.startswith("circlesub ") or "| circlesub " in c.text for c in commands):
            found += commands
    return found


def stated_exit(text: str) -> int:
    match = STATED_EXIT.search(text)
    return int(match.group(1)) if match else 0


def bash(command: str, stdin: bytes | None = None) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run(["bash", "-c", command], input=stdin, capture_output=True, check=False)


def run(example: Example) -> str | None:
    """Run ``example`` in the current folder; what went wrong, or None."""
    words = shlex.shlex(example.text, posix=True, punctuation_chars="|<>")
    words.whitespace_split, words.commenters = True, "#"
    tokens = list(words)
    if "circlesub" not in tokens:
        done = bash(example.text)
        return None if done.returncode == 0 else f"exit {done.returncode}: {done.stderr!r}"
    stages: list[list[str]] = [[]]
    for token in tokens:
        stages.append([]) if token == "|" else stages[-1].append(token)
    stdin: bytes | None = None
    for k, stage in enumerate(stages):
        if stage[0] != "circlesub":
            if k == 0:
                stdin = bash(shlex.join(stage)).stdout
                continue
            rest = " | ".join(shlex.join(s) for s in stages[k:])
            done = bash(rest, stdin)
            return None if done.returncode == 0 else f"{rest}: exit {done.returncode}"
        args, out = [], None
        words_iter = iter(stage[1:])
        for word in words_iter:
            if word == ">":
                out = next(words_iter)
            elif word == "<":
                stdin = Path(next(words_iter)).read_bytes()
            elif "*" in word:
                args += sorted(glob.glob(word))
            else:
                args.append(word)
        result = CliRunner().invoke(cli, args, input=stdin)
        if result.exception and not isinstance(result.exception, SystemExit):
            return f"{shlex.join(stage)}: {result.exception!r}"
        if result.exit_code != stated_exit(example.text):
            return f"{shlex.join(stage)}: exit {result.exit_code}: {result.stderr.strip()}"
        stdin = result.stdout_bytes
        if out is not None:
            Path(out).write_bytes(stdin)
    return None


@pytest.mark.parametrize(
    "page",
    [p for p in PAGES if examples(p.read_text())],
    ids=lambda p: str(p.relative_to(ROOT)),
)
def test_every_shell_example_runs(page: Path, tmp_path: Path) -> None:
    shutil.copytree(ROOT / "fixtures", tmp_path / "fixtures")
    problems = []
    with chdir(tmp_path):
        for example in examples(page.read_text()):
            problem = run(example)
            if problem:
                problems.append(f"{page.name}:{example.line}: {problem}")
    assert not problems, "\n".join(problems)


def test_the_extractor_finds_commands_and_their_exits() -> None:
    text = (
        "```sh\nmake demo\n```\n\n```sh\nawk 'BEGIN {\n  print 1 }' > a.csv\n"
        "circlesub refine a.csv \\\n    -o b.svg  # exit 3: missing\n# output\n```\n"
    )
    found = examples(text)
    assert [e.line for e in found] == [6, 8]
    assert shlex.split(found[1].text, comments=True) == [
        "circlesub",
        "refine",
        "a.csv",
        "-o",
        "b.svg",
    ]
    assert [stated_exit(e.text) for e in found] == [0, 3]
