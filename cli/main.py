"""The ``circlesub`` command group: its commands loaded on demand, every failure one
line on stderr with an exit code, and what the program sets up for its own process
(signals, BLAS threads, the allocator, the collector at exit) -- only when it runs as
circlesub, never for a library or test importing this module.

Heavy modules (numpy, the schemes, the readers) are imported by the commands, so that
``circlesub --version`` and ``--help`` start fast.
"""

from __future__ import annotations

import os
import sys


def _is_the_program() -> bool:
    """Whether this process is circlesub itself (the console script, ``python -m``),
    not a test or a library importing this module."""
    main = sys.modules.get("__main__")
    spec = getattr(main, "__spec__", None)
    script = os.path.basename(getattr(main, "__file__", None) or "")
    return script == "circlesub" or getattr(spec, "name", "") == "circlesub.__main__"


# First of all, before the seconds that loading modules can take: Ctrl-C is one line
# (done already by the package itself for the console script and `python -m circlesub`).
if _is_the_program():
    from circlesub import _interrupted_early, _take_ctrl_c

    try:
        _take_ctrl_c(program=True)
    except KeyboardInterrupt:
        _interrupted_early(2, None)

#: Variables that set OpenBLAS's thread count; with none set, it starts one thread per
#: core as numpy loads (some 30-90 ms of a 2-core machine's start-up, docs/performance.md).
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")

# circlesub multiplies no large matrices (the core is element-wise numpy and small batched
# solves), so the program runs BLAS on one thread unless the user says otherwise.
if _is_the_program() and not any(name in os.environ for name in BLAS_THREADS):
    os.environ["OPENBLAS_NUM_THREADS"] = "1"

import contextlib  # noqa: E402
import gc  # noqa: E402
import signal  # noqa: E402
from collections.abc import Callable, Iterator  # noqa: E402
from types import FrameType  # noqa: E402
from typing import Any  # noqa: E402

import click  # noqa: E402

from circlesub import __version__  # noqa: E402

EXAMPLES = """
\b
Examples:
  circlesub smooth sketch.svg --tolerance 1.0 -o clean.svg
  circlesub refine sketch.svg -o smooth.svg --curvature curvature.csv
  circlesub refine sketch.svg --simplify 5 --depth auto --tolerance 0.1 \\
      --path-style cubic
  circlesub refine points.csv --scheme four-point --depth 3 -o out.csv
  circlesub refine sketch.svg -o goldens/smooth.svg --check  # 3: would change
  circlesub diff goldens/smooth.svg smooth.svg --atol 1e-6
  cat points.csv | circlesub refine - --input-format csv > out.svg
  circlesub plot spiral.csv --scheme circle-four-point -o plot.svg
  circlesub compare -o compare.svg
  circlesub artifacts --format csv
  circlesub schemes
"""


class OneLineUsageError(click.ClickException):
    """A click usage error (unknown option, bad value, missing argument) shown as one line."""

    exit_code = 2

    def __init__(self, error: click.UsageError, command: str = "circlesub") -> None:
        super().__init__(_usage_line(error, command or "circlesub"))

    def show(self, file: Any = None) -> None:
        click.echo(self.message, err=True)


#: The commands (--help lists them sorted); each is the function of that name in the
#: module of that name under circlesub.commands.
COMMANDS = ("refine", "smooth", "plot", "compare", "artifacts", "schemes", "diff", "goldens")

#: The first paragraph of each command's help (a test checks them against the commands),
#: from which ``circlesub --help`` lists them without importing their modules.
SUMMARIES = {
    "refine": "Refine the polylines of INPUT (a file, or - for stdin) with a subdivision scheme.",
    "smooth": "Fit the hand-drawn strokes of INPUT (a file, or - for stdin) within --tolerance.",
    "plot": "Draw INPUT (a file, or - for stdin) refined, with its curvature plot beneath.",
    "compare": "Compare schemes on INPUT (default: 8 points on a circle), one panel each.",
    "artifacts": "Measure each scheme's one-step artifact on the unit circle at each frequency.",
    "schemes": "List the schemes with their properties, end conditions and options.",
    "diff": "Compare two outputs of circlesub (SVG, CSV or JSON) as geometry, within --atol.",
    "goldens": "Check the golden files that MANIFEST (default circlesub-goldens.yaml) lists.",
}


class Group(click.Group):
    """Turns every expected failure into one line on stderr and a meaningful exit code.

    Exit codes: 0 success, 1 bad input data, 2 bad usage or configuration, 3 outputs differ
    (``--check``, ``diff``, ``goldens``: circlesub.errors.DIFFER), 70 internal error (a
    bug), 130 interrupted (Ctrl-C), 128 + N terminated by signal N (143: SIGTERM).
    ``--debug`` shows the traceback instead.
    """

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        """The command, its module imported only now (start-up: a job loads one)."""
        if cmd_name not in COMMANDS:
            return None
        import importlib

        command = getattr(importlib.import_module(f"circlesub.commands.{cmd_name}"), cmd_name)
        assert isinstance(command, click.Command)
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The list of commands as click writes it, from :data:`SUMMARIES`."""
        listing = {name: click.Command(name, help=SUMMARIES[name]) for name in COMMANDS}
        click.Group(commands=listing).format_commands(ctx, formatter)

    def make_context(
        self,
        info_name: str | None,
        args: list[str],
        parent: click.Context | None = None,
        **extra: Any,
    ) -> click.Context:
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except click.UsageError as e:  # the group's own options: `circlesub --bogus`
            if isinstance(e, _NO_ARGS_IS_HELP):
                raise  # bare `circlesub`: the help text
            raise OneLineUsageError(e) from None

    def invoke(self, ctx: click.Context) -> Any:
        from circlesub.errors import CliError, Terminated

        if _is_the_program():
            from circlesub.jobs.memory import reuse_freed_memory

            reuse_freed_memory()
        try:
            with _signals_raised():
                return super().invoke(ctx)
        except click.UsageError as e:  # a command's options or an unknown command
            if isinstance(e, _NO_ARGS_IS_HELP):
                raise
            sub = ctx.invoked_subcommand
            raise OneLineUsageError(e, f"{ctx.command_path} {sub}" if sub else "") from None
        except CliError as e:
            self._fail(ctx, e.line(), e.exit_code)
        except KeyboardInterrupt:
            self._fail(ctx, "circlesub: interrupted", 130)
        except Terminated as e:  # SIGTERM or SIGHUP
            self._fail(ctx, f"circlesub: terminated by {_signal_name(e.signum)}", 128 + e.signum)
        except OSError as e:
            self._fail(ctx, f"circlesub: error: {_os_message(e)}", 1)
        except MemoryError:
            self._fail(ctx, "circlesub: error: out of memory (lower --depth or --max-points)", 1)
        except (click.exceptions.Exit, click.exceptions.Abort, click.ClickException):
            raise  # click's own ways out (RuntimeError and Exception subclasses)
        except Exception as e:  # a bug: still one line, and a way to report it
            self._fail(ctx, _internal_message(e), INTERNAL_ERROR)

    @staticmethod
    def _fail(ctx: click.Context, line: str, code: int) -> None:
        if (ctx.obj or {}).get("debug"):
            import traceback

            traceback.print_exc()
        click.echo(line, err=True)
        ctx.exit(code)


@contextlib.contextmanager
def _signals_raised() -> Iterator[None]:
    """While a command runs: SIGINT raises KeyboardInterrupt, SIGTERM and SIGHUP raise
    :class:`~circlesub.errors.Terminated` (each one line and its exit code, ``finally``
    blocks run); a signal that is ignored (``nohup``, ``&``) stays ignored. The previous
    handlers come back after. From the main thread only (Python runs handlers there)."""
    import threading

    from circlesub.errors import Terminated

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminate(signum: int, frame: FrameType | None) -> None:
        raise Terminated(signum)

    wanted: dict[int, Callable[[int, FrameType | None], Any]] = {
        signal.SIGINT: signal.default_int_handler,
        signal.SIGTERM: terminate,
    }
    if hasattr(signal, "SIGHUP"):
        wanted[signal.SIGHUP] = terminate
    before = {signum: signal.getsignal(signum) for signum in wanted}
    for signum, handler in wanted.items():
        if before[signum] is not signal.SIG_IGN:
            signal.signal(signum, handler)
    try:
        yield
    finally:
        for signum, old in before.items():
            if old is not None:  # None: set from C, cannot be restored from Python
                signal.signal(signum, old)


_NO_ARGS_IS_HELP: tuple[type[Exception], ...] = tuple(
    c for c in [getattr(click.exceptions, "NoArgsIsHelpError", None)] if c is not None
)


#: Exit code of an unexpected exception (a bug), as sysexits.h's EX_SOFTWARE.
INTERNAL_ERROR = 70


def _internal_message(e: Exception) -> str:
    what = " ".join(str(e).split())
    what = what if len(what) <= 120 else what[:117] + "..."
    return (
        f"circlesub: error: internal error ({type(e).__name__}: {what}); this is a bug, "
        "please report it with the output of 'circlesub --debug ...'"
    )


def _signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _usage_line(e: click.UsageError, command: str) -> str:
    """One line such as ``circlesub: error: --depth: 'x' is not a valid integer (see ...)``."""
    where: str | None = None
    if isinstance(e, click.NoSuchOption):
        where = e.option_name
        message = "no such option"
        close = _close_options(e.option_name, e.ctx)
        if close:
            message += f"; did you mean {' or '.join(close)}?"
        elif _takes_scheme_options(e.ctx) and e.option_name.lstrip("-") in _scheme_options():
            name = e.option_name.lstrip("-")
            message += f"; a scheme's options go in --option {name}=VALUE"
    elif isinstance(e, click.BadOptionUsage):
        where = e.option_name
        message = e.message.replace(f"Option {e.option_name!r} ", "")
    elif isinstance(e, click.BadParameter) and e.param is not None:
        param = e.param
        longs = [o for o in param.opts if o.startswith("--")]
        where = longs[0] if longs else param.human_readable_name.rstrip(".")
        if isinstance(e, click.MissingParameter):
            message = f"missing {param.param_type_name}"
        else:
            message = e.message
    else:
        message = e.format_message()
    from circlesub.errors import CliError, cut, cut_echoes

    message = cut_echoes(message).rstrip(".")  # click quotes the value whole
    message = message[:1].lower() + message[1:]
    if e.ctx is not None:
        command = e.ctx.command_path
    # The program's own name, also when invoked under another (python -m, CliRunner).
    command = " ".join(["circlesub", *command.split()[1:]])
    return CliError(f"{message} (see '{command} --help')", cut(where) if where else None).line()


#: How alike (difflib's ratio, the dashes left out) a name must be to be suggested: a
#: letter dropped, doubled or swapped in a word of four or more (``--job``, ``--tolerence``)
#: is 0.8 or more; click's own 0.6 offered ``--jobs`` for ``--bogus``.
CLOSE_CUTOFF = 0.75


def _close_options(name: str, ctx: click.Context | None) -> list[str]:
    """The command's long options spelled like ``name``, closest first (at most two)."""
    import difflib

    if ctx is None:
        return []
    longs = [o for p in ctx.command.get_params(ctx) for o in p.opts if o.startswith("--")]
    bare = {o[2:]: o for o in longs}
    close = difflib.get_close_matches(name.lstrip("-"), bare, n=2, cutoff=CLOSE_CUTOFF)
    return [bare[c] for c in close]


def _takes_scheme_options(ctx: click.Context | None) -> bool:
    return ctx is not None and any("--option" in p.opts for p in ctx.command.get_params(ctx))


def _scheme_options() -> set[str]:
    """Every option name of every scheme (``tension``, ``placement``), from the registry."""
    from circlesub.schemes import scheme_class, scheme_names

    return {o.name for name in scheme_names() for o in scheme_class(name).options}


def _os_message(e: OSError) -> str:
    where = f"{e.filename}: " if e.filename else ""
    return f"{where}{e.strerror or e}"


@click.group(cls=Group, epilog=EXAMPLES, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="circlesub")  # not importlib.metadata: start-up
@click.option("--debug", is_flag=True, help="Show a traceback on errors.")
@click.pass_context
def cli(ctx: click.Context, debug: bool) -> None:
    """Smooth polylines with curve subdivision, above all circle-preserving schemes.

    Reads polylines from CSV, SVG or JSON, refines them with a scheme (default
    circle-four-point) and writes SVG, CSV or JSON, and optionally a curvature CSV.
    """
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug


def main() -> None:
    """Console-script entry point."""
    try:
        cli(prog_name="circlesub")
    finally:
        # What is left lives until the process ends: the interpreter's collections at exit
        # need not walk it (numpy's and click's objects; measured: some 20 ms of a tiny
        # job's 130, docs/performance.md). Outputs are committed and closed by now.
        if _is_the_program():
            gc.freeze()


if __name__ == "__main__":  # pragma: no cover
    main()
