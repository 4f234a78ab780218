"""``circlesub artifacts``: the one-step artifact measurement, with fitted power laws."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import click

from circlesub.commands.options import complete_scheme
from circlesub.errors import ConfigError

if TYPE_CHECKING:
    from circlesub.schemes import ArtifactResult, Scheme

DEFAULT_FREQUENCIES = (8, 16, 32, 64)
#: Below this, an artifact or an approximation error is rounding noise: zero.
NOISE = 1e-13
#: Significant digits in the table (the CSV and JSON carry full precision).
TABLE_DIGITS = 6

HELP_EPILOG = """
\b
Examples:
  circlesub artifacts
  circlesub artifacts --scheme four-point --scheme four-point:tension=0.05 \\
      --format csv
  circlesub artifacts --frequency 8 --frequency 128 --format json

The measurement (Sabin and Dodgson): n = f/2 points evenly on the unit circle are
refined by ONE step; of the discrete Fourier coefficients of the f output points,
fundamental = |c_1| (the radius of the best circle) and artifact = |c_(1+n)| (the
ripple at one cycle per input point). The table adds, per scheme, the least-squares
laws over the frequencies: |1 - fundamental| = c f^-p and artifact = c f^-q. A
circle-preserving scheme has neither (both vanish), and the table says so.
CSV columns: scheme,frequency,artifact,fundamental.
"""


@dataclass(frozen=True)
class Law:
    """A fitted ``c * f**-power``; ``power`` is None when the quantity vanishes."""

    c: float
    power: float | None


@dataclass(frozen=True)
class Fit:
    """The two laws of one scheme over the measured frequencies."""

    scheme: str
    error: Law
    artifact: Law


def measure(schemes: Sequence[Scheme], frequencies: Sequence[int]) -> list[ArtifactResult]:
    """:func:`circlesub.schemes.analysis.artifact_table`, its errors as usage errors."""
    from circlesub.schemes import SchemeError, artifact_table

    try:
        return artifact_table(schemes, frequencies)
    except SchemeError as e:
        raise ConfigError(e.message, "--frequency") from None


def fit(results: Sequence[ArtifactResult]) -> list[Fit]:
    """Per scheme (in order), the laws fitted over its rows; None powers where zero."""
    from circlesub.schemes import fit_power_law

    order: dict[str, list[ArtifactResult]] = {}
    for r in results:
        order.setdefault(r.scheme, []).append(r)
    fits = []
    for scheme, rows in order.items():
        f = [r.frequency for r in rows]
        laws = []
        for values in ([r.error for r in rows], [r.artifact for r in rows]):
            if len(set(f)) < 2:
                laws.append(Law(float("nan"), float("nan")))
                continue
            c, p = fit_power_law(f, values, floor=NOISE)
            laws.append(Law(c, None if c == 0 else p))
        fits.append(Fit(scheme, laws[0], laws[1]))
    return fits


def _number(x: float) -> str:
    """A table number: ``TABLE_DIGITS`` significant digits, noise shown as 0."""
    return "0" if abs(x) < NOISE else f"{x:.{TABLE_DIGITS}g}"


def _law(law: Law, name: str, letter: str) -> str:
    if law.power is None:
        return f"{name} = 0 at every frequency (circle-preserving): no power law"
    if law.power != law.power:  # NaN: one frequency only
        return f"{name}: one frequency, no fit"
    return f"{name} = {law.c:.4g} f^-{letter}, {letter} = {law.power:.3f}"


def table(results: Sequence[ArtifactResult], fits: Sequence[Fit]) -> str:
    """The measurements as aligned text, each scheme followed by its fitted laws."""
    width = max([len(r.scheme) for r in results] + [len("scheme")])
    head = f"{'scheme':<{width}}  {'f':>5}  {'fundamental':>14}  {'1 - fundamental':>15}"
    lines = [f"{head}  {'artifact':>12}"]
    by_scheme = {f.scheme: f for f in fits}
    for k, r in enumerate(results):
        lines.append(
            f"{r.scheme:<{width}}  {r.frequency:>5}  {r.fundamental:>14.{TABLE_DIGITS + 3}f}  "
            f"{_number(r.error):>15}  {_number(r.artifact):>12}"
        )
        if k + 1 == len(results) or results[k + 1].scheme != r.scheme:
            law = by_scheme[r.scheme]
            lines.append(f"  {_law(law.error, '|1 - fundamental|', 'p')}")
            lines.append(f"  {_law(law.artifact, 'artifact', 'q')}")
    return "\n".join(lines) + "\n"


def csv_text(results: Sequence[ArtifactResult]) -> str:
    """``scheme,frequency,artifact,fundamental``; numbers in full (``repr``) precision."""
    from circlesub.io.numfmt import csv_field

    rows = [
        f"{csv_field(r.scheme)},{r.frequency},{r.artifact!r},{r.fundamental!r}" for r in results
    ]
    return "scheme,frequency,artifact,fundamental\n" + "".join(f"{row}\n" for row in rows)


def json_text(results: Sequence[ArtifactResult], fits: Sequence[Fit]) -> str:
    """The rows and the laws (``null`` powers: the quantity vanishes)."""

    def law(x: Law) -> dict[str, float | None]:
        return {"c": x.c, "power": x.power}

    data = {
        "results": [
            {
                "scheme": r.scheme,
                "frequency": r.frequency,
                "artifact": r.artifact,
                "fundamental": r.fundamental,
            }
            for r in results
        ],
        "fits": [
            {"scheme": f.scheme, "error": law(f.error), "artifact": law(f.artifact)} for f in fits
        ],
    }
    return json.dumps(data, indent=2) + "\n"


def schemes_from(specs: Sequence[str]) -> list[Scheme]:
    """Scheme instances from ``NAME[:KEY=VALUE,...]`` (default: every registered one)."""
    from circlesub.commands.options import parse_options, parse_scheme_spec
    from circlesub.schemes import SchemeError, get_scheme, scheme_names

    out = []
    for spec in specs or scheme_names():
        name, pairs = parse_scheme_spec(spec)
        try:
            out.append(get_scheme(name, **(parse_options(pairs) or {})))
        except SchemeError as e:
            raise ConfigError(e.message, "--scheme") from None
    return out


@click.command(epilog=HELP_EPILOG)
@click.option(
    "--scheme",
    "specs",
    multiple=True,
    metavar="NAME[:KEY=VALUE,...]",
    help="Scheme to measure (repeatable; default: every registered scheme).",
    shell_complete=complete_scheme,
)
@click.option(
    "--frequency",
    "frequencies",
    multiple=True,
    type=int,
    metavar="F",
    help="Points per circle after the step, even (repeatable; default: 8 16 32 64).",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["table", "csv", "json"]),
    default="table",
    show_default=True,
)
def artifacts(specs: tuple[str, ...], frequencies: tuple[int, ...], fmt: str) -> None:
    """Measure each scheme's one-step artifact on the unit circle at each frequency."""
    results = measure(schemes_from(specs), frequencies or DEFAULT_FREQUENCIES)
    if fmt == "csv":
        click.echo(csv_text(results), nl=False)
    elif fmt == "json":
        click.echo(json_text(results, fit(results)), nl=False)
    else:
        click.echo(table(results, fit(results)), nl=False)
