"""``circlesub schemes``: every registered scheme, generated from the registry."""

from __future__ import annotations

import json
from typing import Any

import click

EPILOG = """
\b
Examples:
  circlesub schemes
  circlesub schemes --format json > schemes.json
"""


@click.command(epilog=EPILOG)
@click.option(
    "--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True
)
def schemes(fmt: str) -> None:
    """List the schemes with their properties, end conditions and options."""
    from circlesub.schemes import scheme_class, scheme_names

    rows: list[dict[str, Any]] = []
    for name in scheme_names():
        cls = scheme_class(name)
        rows.append(
            {
                "name": name,
                "description": cls.description,
                "experimental": cls.experimental,
                "interpolating": cls.interpolating,
                "circle_preserving": cls.circle_preserving,
                "dimensions": [f"{d}D" for d in cls.dimensions],
                "end_conditions": [k.value for k in cls.end_conditions],
                "default_end_condition": cls.default_end.value,
                "options": {o.name: {"default": o.default, "choices": list(o.choices),
                                     "description": o.description} for o in cls.options},
            }
        )  # fmt: skip
    if fmt == "json":
        click.echo(json.dumps({"schemes": rows}, indent=2))
        return
    for row in rows:
        flags = [
            "EXPERIMENTAL" if row["experimental"] else "",
            "interpolating" if row["interpolating"] else "approximating",
            "circle-preserving" if row["circle_preserving"] else "",
            "/".join(row["dimensions"]),
        ]
        click.echo(f"{row['name']}: {row['description']}")
        click.echo(f"  {', '.join(f for f in flags if f)}")
        ends = ", ".join(
            e + (" (default)" if e == row["default_end_condition"] else "")
            for e in row["end_conditions"]
        )
        click.echo(f"  end conditions: {ends}")
        for key, opt in row["options"].items():
            choices = f" [{'|'.join(opt['choices'])}]" if opt["choices"] else ""
            click.echo(f"  option {key}={opt['default']}{choices}: {opt['description']}")
