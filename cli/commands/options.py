"""The options and parsers the commands share, each declared once.

The options of every job (:data:`config_option`, :data:`closed_options`,
:data:`input_format_option`, :data:`precision_option`, :func:`flatten_curves_option`,
:data:`voice_options`, :func:`strict_option`, :data:`jobs_option`); the inputs and
outputs of ``refine`` and ``smooth`` (:func:`inputs_and_output`, :func:`check_options`,
:data:`curvature_option`, :data:`output_format_option`); :func:`refine_options` (these
and scheme, depth, end conditions: ``refine``, ``plot`` and ``compare``) collected into
one :class:`RefineFlags`; ``--y-axis`` of the figures.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any, TypeVar

import click

from circlesub.errors import ConfigError, quoted

F = TypeVar("F", bound=Callable[..., Any])

if TYPE_CHECKING:
    from circlesub.config import Config
    from circlesub.jobs.job import Job


def parse_end(text: str | None, flag: str) -> Any:
    """``--start/--end``: ``NAME`` or ``NAME:X,Y[,Z]``, read by the one end-condition parser
    (:meth:`circlesub.schemes.EndCondition.parse`, which also reads the config's)."""
    if text is None:
        return None
    from circlesub.schemes import EndCondition, SchemeError

    try:
        return EndCondition.parse(text)
    except SchemeError as e:
        raise ConfigError(str(e), flag) from None


def parse_options(pairs: tuple[str, ...]) -> dict[str, Any] | None:
    """``-O key=value`` pairs; numbers become floats."""
    if not pairs:
        return None
    options: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ConfigError(f"expected KEY=VALUE, not {quoted(pair)}", "--option")
        try:
            options[key.strip()] = float(value)
        except ValueError:
            options[key.strip()] = value.strip()
    return options


class FilePath(click.Path):
    """A file name (``-`` for stdin/stdout), completed as one by the shell.

    Only the completion of :class:`click.Path`: the value is passed on as given, so that
    circlesub's own checks say what is wrong with it (one line naming the file), not
    click's.
    """

    def __init__(self) -> None:
        super().__init__(allow_dash=True, readable=False)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        return value


FILE = FilePath()


def complete_scheme(
    ctx: click.Context, param: click.Parameter, incomplete: str
) -> list[click.shell_completion.CompletionItem]:
    """The scheme names starting with what is typed (``--scheme circ<TAB>``)."""
    from click.shell_completion import CompletionItem

    from circlesub.schemes import scheme_names

    return [CompletionItem(n) for n in scheme_names() if n.startswith(incomplete.lower())]


def complete_end(
    ctx: click.Context, param: click.Parameter, incomplete: str
) -> list[click.shell_completion.CompletionItem]:
    """The end conditions starting with what is typed: those of the ``--scheme`` already
    on the line, else every one; ``fixed-direction:`` and ``dummy-point:`` ask for a
    vector after them."""
    from click.shell_completion import CompletionItem

    from circlesub.schemes import EndKind, SchemeError, scheme_class

    kinds: tuple[EndKind, ...] = tuple(EndKind)
    scheme = ctx.params.get("scheme")
    if isinstance(scheme, str):
        with contextlib.suppress(SchemeError):  # a misspelt --scheme: every condition
            kinds = scheme_class(scheme).end_conditions
    vector = (EndKind.FIXED_DIRECTION, EndKind.DUMMY_POINT)
    names = [k.value + (":" if k in vector else "") for k in kinds]
    return [CompletionItem(n) for n in names if n.startswith(incomplete.lower())]


class DepthType(click.ParamType):
    """``--depth``: a whole number of steps, or ``auto``."""

    name = "depth"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, int) or str(value).strip().lower() == "auto":
            return value if isinstance(value, int) else "auto"
        try:
            return int(value)
        except ValueError:
            self.fail(f"{value!r} is not a whole number or auto", param, ctx)


DEPTH = DepthType()


class CornerAngleType(click.ParamType):
    """``--corner-angle``: degrees, ``off`` or ``auto``."""

    name = "corner-angle"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        text = str(value).strip().lower()
        if text in ("off", "auto"):
            return text
        try:
            return float(text)
        except ValueError:
            self.fail(f"{value!r} is not a number of degrees, off or auto", param, ctx)


CORNER_ANGLE = CornerAngleType()


@dataclass(frozen=True)
class RefineFlags:
    """The values of the options :func:`refine_options` adds (None: not given)."""

    config_path: str | None
    scheme: str | None
    depth: int | str | None
    tolerance: float | None
    simplify: float | None
    strict: bool
    force_closed: bool
    force_open: bool
    start: str | None
    end: str | None
    options: tuple[str, ...]
    input_format: str | None
    precision: int | None
    max_points: int | None
    flatten_curves: bool
    quiet: bool
    verbose: bool

    def config(
        self, scheme: str | None = None, options: tuple[str, ...] = (), **more: Any
    ) -> Config:
        """The config file with these flags on top.

        ``scheme`` replaces ``--scheme``, ``options`` adds to ``-O``; ``more`` are further
        :meth:`circlesub.config.Config.with_flags` keywords (None: not given).
        """
        from circlesub.config import load_config

        closed = closed_flag(self.force_closed, self.force_open)
        return load_config(self.config_path).with_flags(
            scheme=scheme if scheme is not None else self.scheme,
            depth=self.depth,
            tolerance=self.tolerance,
            simplify=self.simplify,
            strict=True if self.strict else None,
            closed=closed,
            start=parse_end(self.start, "--start"),
            end=parse_end(self.end, "--end"),
            options=parse_options(self.options + options),
            precision=self.precision,
            max_points=self.max_points,
            **more,
        )

    def job(self, inputs: list[str], **fields: Any) -> Job:
        """A :class:`circlesub.jobs.job.Job` for ``inputs`` with these flags' input handling."""
        from circlesub.jobs.job import Job

        return Job(
            inputs=inputs,
            input_format=self.input_format,
            flatten_curves=self.flatten_curves,
            quiet=self.quiet,
            verbose=self.verbose,
            **fields,
        )


config_option = click.option(
    "-c", "--config", "config_path", type=FILE, metavar="CONFIG.yaml", help="YAML config file."
)
closed_options = [
    click.option("--closed", "force_closed", is_flag=True, help="Treat every polyline as closed."),
    click.option("--open", "force_open", is_flag=True, help="Treat every polyline as open."),
]
input_format_option = click.option(
    "--input-format",
    type=click.Choice(["csv", "svg", "json"]),
    help="Input format (default: from the extension; stdin: sniffed).",
)
precision_option = click.option(
    "--precision", type=int, metavar="N", help="Decimals written (default 6)."
)
#: ``-q`` and ``-v``: what the :class:`circlesub.jobs.reporter.Reporter` says.
voice_options = [
    click.option("-q", "--quiet", is_flag=True, help="No warnings on stderr."),
    click.option("-v", "--verbose", is_flag=True, help="Report what was done on stderr."),
]
jobs_option = click.option(
    "-j",
    "--jobs",
    type=click.IntRange(min=0),
    default=1,
    metavar="N",
    help="Share the inputs among N processes (default 1; 0: one per core); same outputs.",
)


def strict_option(help: str) -> Callable[[F], F]:
    """``--strict``, with what it means to the command (config ``strict``; for several
    inputs, one that fails writes none: :class:`circlesub.jobs.reporter.Failures`)."""
    return click.option("--strict", is_flag=True, help=help)


def flatten_curves_option(help: str) -> Callable[[F], F]:
    """``--flatten-curves``, with what it does for the command."""
    return click.option("--flatten-curves", is_flag=True, help=help)


def closed_flag(force_closed: bool, force_open: bool) -> bool | None:
    """The config's ``closed`` from ``--closed``/``--open`` (None: neither given)."""
    if force_closed and force_open:
        raise ConfigError("--closed and --open exclude each other", "--closed")
    return True if force_closed else False if force_open else None


def options_of(*options: Callable[[F], F]) -> Callable[[F], F]:
    """The decorators ``options`` as one, in the order given (that of ``--help``)."""

    def decorate(function: F) -> F:
        for option in reversed(options):
            function = option(function)
        return function

    return decorate


def refine_options(
    *, schemes_help: str | None = None, precision: bool = True
) -> Callable[[Callable], Callable]:
    """The options of ``refine`` shared by ``plot`` and ``compare``, as one decorator.

    The decorated function receives them as ``flags: RefineFlags``. With
    ``schemes_help``, ``--scheme`` is repeatable and given as ``schemes`` (a tuple)
    instead of being part of the flags (``flags.scheme`` is then None). Without
    ``precision`` (figures, whose page coordinates have their own), there is no
    ``--precision`` (``flags.precision`` is None).
    """
    names = [f.name for f in fields(RefineFlags) if f.name not in ("scheme", "precision")]
    scheme_option = (
        click.option(
            "--scheme",
            "schemes",
            multiple=True,
            metavar="NAME",
            help=schemes_help,
            shell_complete=complete_scheme,
        )
        if schemes_help
        else click.option(
            "--scheme",
            metavar="NAME",
            help="Scheme (see 'circlesub schemes').",
            shell_complete=complete_scheme,
        )
    )
    options = [
        config_option,
        scheme_option,
        click.option(
            "--depth",
            type=DEPTH,
            metavar="N|auto",
            help="Number of subdivision steps; auto: until a step moves no point more "
            "than --tolerance.",
        ),
        click.option(
            "--tolerance",
            type=float,
            metavar="TOL",
            help="Distance in input units for --depth auto and --path-style cubic or arcs.",
        ),
        click.option(
            "--simplify",
            type=float,
            metavar="TOL",
            help="Before refining, drop points (topology-preserving, at this tolerance).",
        ),
        strict_option(
            "A refined curve that crosses itself is an error; several inputs: if one "
            "fails, write none."
        ),
        *closed_options,
        click.option(
            "--start",
            metavar="COND",
            help="End condition at the first point.",
            shell_complete=complete_end,
        ),
        click.option(
            "--end",
            metavar="COND",
            help="End condition at the last point.",
            shell_complete=complete_end,
        ),
        click.option(
            "-O",
            "--option",
            "options",
            multiple=True,
            metavar="KEY=VALUE",
            help="Scheme option, e.g. -O tension=0.1 (repeatable).",
        ),
        input_format_option,
        *([precision_option] if precision else []),
        click.option(
            "--max-points",
            type=int,
            metavar="N",
            help="Refuse jobs whose output would exceed N points (default 20,000,000).",
        ),
        flatten_curves_option(
            "SVG input: sample curves (and circles, ellipses, rounded rects) and refine "
            "them too; without it SVG output keeps them exactly (see docs/drawings.md). "
            "DXF and GeoJSON output always sample them."
        ),
        *voice_options,
    ]

    def decorate(function: Callable) -> Callable:
        @functools.wraps(function)
        def wrapper(**kwargs: Any) -> Any:
            scheme = None if schemes_help else kwargs.pop("scheme")
            given = kwargs.pop("precision") if precision else None
            flags = RefineFlags(
                scheme=scheme, precision=given, **{n: kwargs.pop(n) for n in names}
            )
            return function(flags=flags, **kwargs)

        for option in reversed(options):
            wrapper = option(wrapper)
        return wrapper

    return decorate


def inputs_and_output(f: F) -> F:
    """``INPUT...`` and ``-o/--output``, as refine and smooth take them."""
    f = click.option(
        "-o",
        "--output",
        type=FILE,
        default="-",
        show_default=True,
        help="Output file, '-' for stdout, or a directory, ending in / (made, with its "
        "parents, if missing); several inputs need a directory.",
    )(f)
    return click.argument("inputs", nargs=-1, required=True, type=FILE, metavar="INPUT...")(f)


def check_options(f: F) -> F:
    """``--check`` and ``--diff``, as refine and smooth take them (:mod:`circlesub.io.check`)."""
    f = click.option(
        "--diff",
        is_flag=True,
        help="As --check, and print a unified diff of each output that would change to stdout.",
    )(f)
    return click.option(
        "--check",
        is_flag=True,
        help="Write nothing: exit 0 if every output file already holds exactly these "
        "bytes, else name each one that would change (or is missing) and exit 3.",
    )(f)


curvature_option = click.option(
    "--curvature",
    "curvature_path",
    type=FILE,
    metavar="CSV",
    help="Also write the curvature table (a directory for several inputs, as -o).",
)

output_format_option = click.option(
    "--format",
    "output_format",
    type=click.Choice(["svg", "csv", "json", "dxf", "geojson"]),
    help="Output format (default: from -o's extension, .svg, .csv, .json, .dxf or "
    ".geojson, any other refused; none: svg).",
)


class PageType(click.ParamType):
    """``--page``: a page name or ``WxH[unit]``, read by the config's parser (one set of
    messages); the names completed in the shell."""

    name = "page"

    def shell_complete(
        self, ctx: click.Context, param: click.Parameter, incomplete: str
    ) -> list[click.shell_completion.CompletionItem]:
        from click.shell_completion import CompletionItem

        from circlesub.io.units import LANDSCAPE, PAGES

        names = [*PAGES, *(name + LANDSCAPE for name in PAGES)]
        return [CompletionItem(n) for n in names if n.startswith(incomplete.lower())]


#: ``--report jsonl``: one JSON object per input on stderr (:mod:`circlesub.jobs.reporter`).
report_option = click.option(
    "--report",
    type=click.Choice(["jsonl"]),
    help="Also say on stderr, once everything is done, one JSON object per input: input, "
    "status (ok, failed, skipped, unchanged, changed), error, polylines, points_in, "
    "points_out, segments, deviation, outputs (see docs/formats.md).",
)


#: ``--units`` and ``--page``: CSV and JSON input drawn as SVG in real units
#: (:mod:`circlesub.io.units`).
units_options = [
    click.option(
        "--units",
        type=click.Choice(["mm", "cm", "in", "px"], case_sensitive=False),
        help="CSV/JSON input to SVG: the coordinates are lengths in this unit; the SVG "
        "gets width/height in it and a px viewBox (96 px to the inch). SVG input keeps "
        "its own size (warning). Config: output.units.",
    ),
    click.option(
        "--page",
        type=PageType(),
        metavar="A4|A3|letter|WxH[UNIT]",
        help="CSV/JSON input to SVG: the page (a6..a0, letter, legal, tabloid, or WxH such "
        "as 210x297mm, a bare WxH in --units; -landscape turns it, A4-landscape); the "
        "drawing stays at its own coordinates, neither moved nor scaled. Config: output.page.",
    ),
]


Y_AXIS_HELP = (
    "Draw y upwards (mathematical) or downwards (as SVG does); auto: down for SVG input, "
    "up otherwise."
)


def y_axis_option(function: click.decorators.FC) -> click.decorators.FC:
    """``--y-axis auto|up|down``, shared with ``compare``."""
    return click.option(
        "--y-axis",
        type=click.Choice(["auto", "up", "down"]),
        default="auto",
        show_default=True,
        help=Y_AXIS_HELP,
    )(function)


def figure_output_option(function: click.decorators.FC) -> click.decorators.FC:
    """``-o/--output`` of the figure commands (``plot``, ``compare``)."""
    return click.option(
        "-o",
        "--output",
        type=FILE,
        default="-",
        show_default=True,
        help="Figure file (SVG), '-' for stdout.",
    )(function)


def parse_scheme_spec(spec: str) -> tuple[str, tuple[str, ...]]:
    """``NAME`` or ``NAME:KEY=VALUE[,KEY=VALUE]`` as the name and ``-O``-style pairs."""
    name, _, rest = spec.partition(":")
    if not name.strip():
        raise ConfigError(f"expected NAME[:KEY=VALUE,...], not {quoted(spec)}", "--scheme")
    pairs = tuple(p for p in rest.split(",") if p.strip()) if rest else ()
    return name.strip(), pairs
