"""Golden files kept by a manifest: the circlesub command lines whose outputs they are.

A manifest (``circlesub-goldens.yaml`` by default) lists ``refine`` and ``smooth``
command lines, each a string (split as a POSIX shell splits words, without expanding
anything) or a list of words::

    # circlesub-goldens.yaml
    goldens:
      - refine drawings/logo.svg -c circlesub.yaml -o goldens/logo.svg
      - refine a.csv b.csv --closed -o goldens/ --curvature goldens/
      - [smooth, sketch.svg, --tolerance, "2", -o, goldens/sketch.svg]

Paths in it are relative to the manifest's folder; nothing is expanded (no ``*``, no
``$VAR``), so name each file. :func:`run` runs each entry with
``--check`` (``--diff``) in this process, its messages held back: an entry whose
outputs are current says nothing, one that would change (or fails) is named
(``MANIFEST:LINE: the entry``) with what it said. With ``update``, the entries that
would change are run again as written, which rewrites their outputs.

The outcome is an exit code: 0 every golden current; otherwise the code of the first
entry that failed (1 bad data, 2 bad usage), which wins over
:data:`~circlesub.errors.DIFFER` (some golden would change), as for ``--check`` itself.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import click

from circlesub.errors import DIFFER, CliError, ConfigError, OutputsDiffer, quoted, shown

#: The manifest read when none is named.
DEFAULT = "circlesub-goldens.yaml"
#: The commands an entry may run: those with --check.
CHECKABLE = ("refine", "smooth")
#: Flags the manifest may not hold: goldens adds them itself.
ADDED = ("--check", "--diff")


@dataclass(frozen=True)
class Entry:
    """One command line of a manifest: its words (the command first) and where it is."""

    words: list[str]
    where: str  # MANIFEST:LINE

    def text(self) -> str:
        import shlex

        return shlex.join(self.words)


def read_manifest(path: str) -> list[Entry]:
    """The entries of the manifest at ``path``.

    Raises
    ------
    ConfigError
        The manifest cannot be read, is not YAML, or an entry is not a refine or smooth
        command line (naming the manifest and line).
    """
    from circlesub.config.yamlparse import parse_yaml
    from circlesub.io.readers.source import MAX_CONFIG_BYTES, read_limited

    try:
        with open(path, "rb") as file:
            data = read_limited(file, MAX_CONFIG_BYTES)
    except FileNotFoundError:
        hint = " (see 'circlesub goldens --help')" if path == DEFAULT else ""
        raise ConfigError(f"no manifest here{hint}", path) from None
    except OSError as e:
        raise ConfigError(f"cannot read the manifest: {e.strerror or e}", path) from None
    if data is None:
        raise ConfigError(f"manifest is over {MAX_CONFIG_BYTES:,} bytes", path)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise ConfigError("manifest is not UTF-8 text", f"{path}:{line}") from None
    root, lines, tree = parse_yaml(text, path)
    if not isinstance(tree, dict) or "goldens" not in tree:
        raise ConfigError("a manifest is a mapping with one key, goldens: a list", path)
    unknown = sorted(str(k) for k in tree if k != "goldens")
    if unknown:
        at = lines.get((unknown[0],))
        raise ConfigError(
            f"unknown key {quoted(unknown[0])} (a manifest has only goldens)",
            f"{path}:{at}" if at else path,
        )
    items = tree["goldens"]
    if not isinstance(items, list):
        raise ConfigError("goldens must be a list of command lines", _at(path, lines))
    item_lines = _item_lines(root)
    return [
        _entry(item, f"{path}:{item_lines[k]}" if k < len(item_lines) else path)
        for k, item in enumerate(items)
    ]


def _at(path: str, lines: dict[tuple[str, ...], int]) -> str:
    line = lines.get(("goldens",))
    return f"{path}:{line}" if line else path


def _item_lines(root: Any) -> list[int]:
    """The line of each item of ``goldens`` (from the YAML nodes: 1-based)."""
    for key, value in getattr(root, "value", []):
        if getattr(key, "value", None) == "goldens" and isinstance(value.value, list):
            return [item.start_mark.line + 1 for item in value.value]
    return []


def _entry(item: object, where: str) -> Entry:
    import shlex

    if isinstance(item, str):
        try:
            words = shlex.split(item, comments=True)
        except ValueError as e:  # "No closing quotation"
            raise ConfigError(f"cannot split the command line: {str(e).lower()}", where) from None
    elif isinstance(item, list) and all(
        isinstance(w, str | int | float) and not isinstance(w, bool) for w in item
    ):
        words = [str(w) for w in item]
    else:
        raise ConfigError("an entry is a command line: a string or a list of words", where)
    if words[:1] == ["circlesub"]:
        words = words[1:]
    if not words or words[0] not in CHECKABLE:
        first = quoted(words[0]) if words else "nothing"
        raise ConfigError(
            f"an entry runs {' or '.join(CHECKABLE)} (the commands with --check), not {first}",
            where,
        )
    added = [w for w in words if w in ADDED]
    if added:
        raise ConfigError(f"leave {added[0]} out: goldens adds it", where)
    return Entry(words, where)


@dataclass(frozen=True)
class Outcome:
    """What one entry's run gave: its exit code and what it wrote on stdout and stderr."""

    code: int
    out: str
    err: str


@contextlib.contextmanager
def _in(folder: str) -> Iterator[None]:
    """Run in ``folder`` (the manifest's), and come back."""
    if folder in ("", "."):
        yield
        return
    before = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(before)


def run_entry(cli: click.Command, words: list[str], debug: bool = False) -> Outcome:
    """Run ``circlesub WORDS`` (``cli``: the program's command group) in this process,
    its stdout and stderr held."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(
                [*(["--debug"] if debug else []), *words],
                prog_name="circlesub",
                standalone_mode=False,
            )
        except click.ClickException as e:  # a usage error, shown as the command line would
            e.show()
            code = e.exit_code
        except click.exceptions.Abort:
            code = 130
    return Outcome(code if isinstance(code, int) else 0, out.getvalue(), err.getvalue())


def run(
    cli: click.Command,
    manifests: list[str],
    *,
    diff: bool = False,
    update: bool = False,
    debug: bool = False,
) -> tuple[int, int, int]:
    """Check (``update``: and rewrite) the goldens of each manifest; each entry that
    would change or fails is named on stderr with what it said.

    Returns
    -------
    (int, int, int)
        The entries run, how many would change, and how many failed.

    Raises
    ------
    CliError
        A manifest cannot be read (exit 2); an entry failed (its own exit code, the
        first one's); :class:`OutputsDiffer` when, without ``update``, a golden would
        change.
    """
    import click

    entries = [(m, e) for m in manifests for e in read_manifest(m)]  # every one before any
    changed = failed = 0
    first_failure: int | None = None
    for manifest, entry in entries:
        with _in(os.path.dirname(manifest)):
            outcome = run_entry(cli, [*entry.words, "--diff" if diff else "--check"], debug)
            if outcome.code == DIFFER and update:
                written = run_entry(cli, entry.words, debug)
                if written.code != 0:
                    outcome = written
        if outcome.code == 0:
            continue
        click.echo(shown(f"{entry.where}: {entry.text()}"), err=True)
        sys.stdout.write(outcome.out)
        sys.stdout.flush()
        click.echo(outcome.err, err=True, nl=False)
        if outcome.code == DIFFER:
            changed += 1
            continue
        failed += 1
        first_failure = outcome.code if first_failure is None else first_failure
        if outcome.code >= 128:  # interrupted or terminated: no further entries
            break
    if first_failure is not None:
        error = CliError(
            f"goldens: {failed} of {len(entries)} entries failed (named above)"
            + (f"; {changed} would change" if changed and not update else "")
        )
        error.exit_code = first_failure
        raise error
    if changed and not update:
        raise OutputsDiffer(
            f"goldens: {changed} of {len(entries)} entries would change (named above); "
            "'circlesub goldens --update' rewrites their outputs"
        )
    return len(entries), changed, failed
