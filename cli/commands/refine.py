"""``circlesub refine``: polylines in, refined SVG/CSV/JSON and curvature CSV out."""

from __future__ import annotations

from typing import Any

import click

from cli.errors import ConfigError

HELP_EPILOG = """
\b
Examples:
  circlesub refine sketch.svg -o smooth.svg --curvature curvature.csv
  circlesub refine arc.csv --scheme circle-four-point --depth 6 \\
      --start fixed-direction:1,0 --end not-a-knot -o arc.svg
  circlesub refine shapes.json -c config.yaml -o out.json
  cat points.csv | circlesub refine - --input-format csv --format csv
  circlesub refine a.svg b.svg -o outdir/

\b
End conditions (--start/--end): natural, constant-curvature, not-a-knot,
fixed-direction:TX,TY[,TZ] (tangent, direction of travel),
dummy-point:X,Y[,Z] (an extra point beyond that end).
Flags override the YAML config (-c), which overrides the defaults.
"""


def parse_end(text: str | None, flag: str) -> Any:
    """``name`` or ``name:x,y[,z]`` as the config's spelling of an end condition."""
    if text is None:
        return None
    name, _, vector = text.partition(":")
    if not vector:
        return name
    key = {"fixed-direction": "tangent", "dummy-point": "point"}.get(name.strip().lower())
    if key is None:
        raise ConfigError(
            f"{name} takes no vector (only fixed-direction and dummy-point do)", flag
        )
    try:
        numbers = [float(v) for v in vector.split(",")]
    except ValueError:
        raise ConfigError(f"{vector!r} is not a list of numbers like 1,0", flag) from None
    return {"type": name, key: numbers}


def parse_options(pairs: tuple[str, ...]) -> dict[str, Any] | None:
    """``-O key=value`` pairs; numbers become floats."""
    if not pairs:
        return None
    options: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ConfigError(f"expected KEY=VALUE, not {pair!r}", "--option")
        try:
            options[key.strip()] = float(value)
        except ValueError:
            options[key.strip()] = value.strip()
    return options


@click.command(epilog=HELP_EPILOG)
@click.argument("inputs", nargs=-1, required=True, metavar="INPUT...")
@click.option(
    "-o",
    "--output",
    default="-",
    show_default=True,
    help="Output file, '-' for stdout, or a directory (ending in /) for several inputs.",
)
@click.option(
    "--curvature",
    "curvature_path",
    metavar="CSV",
    help="Also write the curvature table (a directory for several inputs).",
)
@click.option("-c", "--config", "config_path", metavar="CONFIG.yaml", help="YAML config file.")
@click.option("--scheme", metavar="NAME", help="Scheme (see 'circlesub schemes').")
@click.option("--depth", type=int, metavar="N", help="Number of subdivision steps.")
@click.option("--closed", "force_closed", is_flag=True, help="Treat every polyline as closed.")
@click.option("--open", "force_open", is_flag=True, help="Treat every polyline as open.")
@click.option("--start", metavar="COND", help="End condition at the first point.")
@click.option("--end", metavar="COND", help="End condition at the last point.")
@click.option(
    "-O",
    "--option",
    "options",
    multiple=True,
    metavar="KEY=VALUE",
    help="Scheme option, e.g. -O tension=0.1 (repeatable).",
)
@click.option(
    "--input-format",
    type=click.Choice(["csv", "svg", "json"]),
    help="Input format (default: from the extension; stdin: sniffed).",
)
@click.option(
    "--format",
    "output_format",
    type=click.Choice(["svg", "csv", "json"]),
    help="Output format (default: from the extension, else svg).",
)
@click.option("--precision", type=int, metavar="N", help="Decimals written (default 6).")
@click.option(
    "--max-points",
    type=int,
    metavar="N",
    help="Refuse jobs whose output would exceed N points (default 20,000,000).",
)
@click.option(
    "--flatten-curves",
    is_flag=True,
    help="SVG input: sample curve segments instead of keeping their end points.",
)
@click.option("-q", "--quiet", is_flag=True, help="No warnings on stderr.")
@click.option("-v", "--verbose", is_flag=True, help="Report what was done on stderr.")
def refine(
    inputs: tuple[str, ...],
    output: str,
    curvature_path: str | None,
    config_path: str | None,
    scheme: str | None,
    depth: int | None,
    force_closed: bool,
    force_open: bool,
    start: str | None,
    end: str | None,
    options: tuple[str, ...],
    input_format: str | None,
    output_format: str | None,
    precision: int | None,
    max_points: int | None,
    flatten_curves: bool,
    quiet: bool,
    verbose: bool,
) -> None:
    """Refine the polylines of INPUT (a file, or - for stdin) with a subdivision scheme."""
    from cli import pipeline
    from cli.config import load_config

    if force_closed and force_open:
        raise ConfigError("--closed and --open exclude each other", "--closed")
    config = load_config(config_path).with_flags(
        scheme=scheme,
        depth=depth,
        closed=True if force_closed else False if force_open else None,
        start=parse_end(start, "--start"),
        end=parse_end(end, "--end"),
        options=parse_options(options),
        precision=precision,
        max_points=max_points,
    )
    pipeline.run(
        pipeline.Job(
            inputs=list(inputs),
            output=output,
            curvature=curvature_path,
            input_format=input_format,
            output_format=output_format,
            flatten_curves=flatten_curves,
            quiet=quiet,
            verbose=verbose,
        ),
        config,
    )
