"""circlesub: circle-preserving curve subdivision for polylines.

The command line lives here, one folder per job (docs/architecture.md):
:mod:`circlesub.commands` (the click commands), :mod:`circlesub.jobs` (the runner of
refine and smooth), :mod:`circlesub.config`, :mod:`circlesub.figures`, :mod:`circlesub.io`
(readers, writers, atomic outputs); the numeric core is :mod:`circlesub.schemes`.
"""

__version__ = "0.1.0"


def _interrupted_early(signum: int, frame: object) -> None:
    """Ctrl-C before a command runs (while modules load): the usual line, no traceback.

    Nothing has been written yet, so there is nothing to clean up.
    """
    import os  # loaded long before (site): no import machinery runs here

    os.write(2, b"circlesub: interrupted\n")
    os._exit(130)


def _take_ctrl_c(program: bool = False) -> None:
    """When this process is circlesub itself (``program``, or the console script, or
    ``python -m circlesub``), let Ctrl-C end it with one line from here on.

    Done here, the package's first line, rather than in :mod:`circlesub.main`: a Ctrl-C
    while ``circlesub.main`` was found and loaded (and ``signal`` with its ``enum``) got
    Python's traceback. ``_signal`` is built in and loaded with the interpreter, so
    nothing is imported before the handler is in place.
    """
    import sys

    if not program:
        main = sys.modules.get("__main__")
        script = (getattr(main, "__file__", None) or "").rsplit("/", 1)[-1]
        if script != "circlesub" and getattr(sys, "orig_argv", [])[1:3] != ["-m", "circlesub"]:
            return  # a library or a test importing circlesub: its signals are its own
    import _signal  # type: ignore[import-not-found]  # signal without its enum import

    if _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler:  # not ignored
        _signal.signal(_signal.SIGINT, _interrupted_early)


try:
    _take_ctrl_c()
except KeyboardInterrupt:  # in the few instructions before the handler was in place
    _interrupted_early(2, None)
