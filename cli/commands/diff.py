"""``circlesub diff A B``: two outputs of circlesub compared as geometry, within ``--atol``.

The comparison is :func:`circlesub.io.geomdiff.compare`; this command reads the two files,
prints one line per element, polyline or object that differs beyond ``--atol`` on
stdout, and a summary line on stderr.
"""

from __future__ import annotations

import math

import click

from circlesub.commands.options import FILE
from circlesub.errors import DIFFER, ConfigError, OutputsDiffer, shown

EPILOG = f"""
\b
Examples:
  circlesub diff goldens/sketch.svg new/sketch.svg --atol 1e-6
  circlesub refine sketch.svg | circlesub diff - old.svg --atol 1e-6
  circlesub diff old-curvature.csv new-curvature.csv

SVG: elements matched by tag and id, their tags, attributes and text compared
exactly, but the numbers of d, points, transform, viewBox, x, y, cx, r, width, ...
within --atol. CSV: cell by cell, by polyline, numbers within --atol. JSON: as
trees, numbers within --atol. Exit 0 when the two agree within --atol, {DIFFER} when
they do not, 1 when one cannot be read, 2 for bad usage.
"""


@click.command(epilog=EPILOG)
@click.argument("a", type=FILE, metavar="A")
@click.argument("b", type=FILE, metavar="B")
@click.option(
    "--atol",
    type=float,
    default=0.0,
    show_default=True,
    metavar="X",
    help="Largest change of a number that counts as none (absolute).",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["svg", "csv", "json"]),
    help="Format of both files (default: from the extension, else sniffed).",
)
@click.option("-q", "--quiet", is_flag=True, help="Only the summary line, on stderr.")
def diff(a: str, b: str, atol: float, fmt: str | None, quiet: bool) -> None:
    """Compare two outputs of circlesub (SVG, CSV or JSON) as geometry, within --atol."""
    from circlesub.io import geomdiff
    from circlesub.io.readers import Limits
    from circlesub.io.readers.source import STDIN_NAME, read_source

    if a == "-" and b == "-":
        raise ConfigError("stdin ('-') can be read only once", "B")
    if not (atol >= 0 and math.isfinite(atol)):
        raise ConfigError("must be a finite number >= 0", "--atol")
    names = (STDIN_NAME if a == "-" else a, STDIN_NAME if b == "-" else b)
    data = [read_source(source, Limits()) for source in (a, b)]
    found = geomdiff.compare(data[0], data[1], atol, names, fmt)
    if not quiet:
        for difference in found.differences:
            click.echo(shown(difference.line()))
    what = f"{found.compared:,} {found.unit}"
    largest = f"largest change {found.largest:.3g}"
    if not found.same:
        raise OutputsDiffer(
            f"diff: {len(found.differences):,} of {what} differ beyond --atol {atol:g} ({largest})"
        )
    click.echo(
        shown(f"circlesub: diff: the same within --atol {atol:g} ({what}; {largest})"),
        err=True,
    )
