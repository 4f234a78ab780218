"""``circlesub goldens [MANIFEST]...``: check the golden files a manifest lists.

The manifest and the runs are :mod:`circlesub.jobs.goldens`; this is the command line (and
the entry of the pre-commit hook in ``.pre-commit-hooks.yaml``).
"""

from __future__ import annotations

import click

from circlesub.commands.options import FILE
from circlesub.errors import DIFFER

EPILOG = f"""
A manifest lists the refine and smooth command lines whose outputs are goldens,
paths relative to the manifest's folder:

\b
  # circlesub-goldens.yaml
  goldens:
    - refine drawings/logo.svg -c circlesub.yaml -o goldens/logo.svg
    - refine a.csv b.csv --closed -o goldens/ --curvature goldens/
    - [smooth, sketch.svg, --tolerance, "2", -o, goldens/sketch.svg]

Each entry runs with --check (or --diff): exit 0 when every golden is current,
{DIFFER} when one would change (each such entry is named with its outputs), 1 or 2
when an entry fails (bad data, bad usage; these win over {DIFFER}). --update runs the
entries that would change as written, rewriting their outputs.

\b
Examples:
  circlesub goldens
  circlesub goldens --diff
  circlesub goldens tests/circlesub-goldens.yaml --update
"""


@click.command(epilog=EPILOG)
@click.argument("manifests", nargs=-1, type=FILE, metavar="[MANIFEST]...")
@click.option(
    "--diff", is_flag=True, help="Also print a unified diff of each golden that would change."
)
@click.option("--update", is_flag=True, help="Rewrite the goldens that would change.")
@click.option("-q", "--quiet", is_flag=True, help="No summary line when every golden is current.")
@click.pass_context
def goldens(
    ctx: click.Context, manifests: tuple[str, ...], diff: bool, update: bool, quiet: bool
) -> None:
    """Check the golden files that MANIFEST (default circlesub-goldens.yaml) lists."""
    from circlesub.jobs import goldens as golden_files

    debug = bool(((ctx.find_root().obj) or {}).get("debug"))
    names = list(manifests) or [golden_files.DEFAULT]
    total, changed, _ = golden_files.run(
        ctx.find_root().command, names, diff=diff, update=update, debug=debug
    )
    if quiet:
        return
    what = f"{total:,} entr{'ies' if total != 1 else 'y'}"
    if changed:
        click.echo(f"circlesub: goldens: rewrote the outputs of {changed:,} of {what}", err=True)
    else:
        click.echo(f"circlesub: goldens: {what}, every golden current", err=True)
