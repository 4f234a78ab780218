"""The ``circlesub`` command group and its one-line error handling.

Heavy modules (numpy, the schemes, the readers) are imported inside the commands, so
that ``circlesub --version`` and ``--help`` start fast.
"""

from __future__ import annotations

import sys
import traceback
from typing import Any

import click

from cli.errors import CliError

EXAMPLES = """
\b
Examples:
  circlesub refine sketch.svg -o smooth.svg --curvature curvature.csv
  circlesub refine points.csv --scheme four-point --depth 3 -o out.csv
  cat points.csv | circlesub refine - --input-format csv > out.svg
  circlesub schemes
"""


class Group(click.Group):
    """Turns every expected failure into one line on stderr and a meaningful exit code.

    Exit codes: 0 success, 1 bad input data, 2 bad usage or configuration,
    130 interrupted. ``--debug`` shows the traceback instead.
    """

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except CliError as e:
            self._fail(ctx, e.line(), e.exit_code)
        except KeyboardInterrupt:
            self._fail(ctx, "circlesub: interrupted", 130)
        except OSError as e:
            self._fail(ctx, f"circlesub: error: {_os_message(e)}", 1)
        except MemoryError:
            self._fail(ctx, "circlesub: error: out of memory (lower --depth or --max-points)", 1)

    @staticmethod
    def _fail(ctx: click.Context, line: str, code: int) -> None:
        if (ctx.obj or {}).get("debug"):
            traceback.print_exc()
        click.echo(line, err=True)
        ctx.exit(code)


def _os_message(e: OSError) -> str:
    where = f"{e.filename}: " if e.filename else ""
    return f"{where}{e.strerror or e}"


@click.group(cls=Group, epilog=EXAMPLES)
@click.version_option(package_name="circlesub", prog_name="circlesub")
@click.option("--debug", is_flag=True, help="Show a traceback on errors.")
@click.pass_context
def cli(ctx: click.Context, debug: bool) -> None:
    """Smooth polylines with curve subdivision, above all circle-preserving schemes.

    Reads polylines from CSV, SVG or JSON, refines them with a scheme (default
    circle-four-point) and writes SVG, CSV or JSON, and optionally a curvature CSV.
    """
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug


def _register() -> None:
    from cli.commands import refine, schemes

    cli.add_command(refine.refine)
    cli.add_command(schemes.schemes)


_register()


def main() -> None:
    """Console-script entry point."""
    cli(prog_name="circlesub")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
