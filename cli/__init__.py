"""circlesub: circle-preserving curve subdivision for polylines.

The command line (readers, config, writers, the click commands) lives here; the
numeric core is :mod:`circlesub.schemes`.
"""

import _signal  # type: ignore[import-not-found]  # the C module: signal.py imports enum first
import os
import sys

__version__ = "0.1.0"


def _interrupted_early(signum: int, frame: object) -> None:
    """Ctrl-C before the commands run (while modules load): the usual line, no traceback.

    Nothing has been written yet, so there is nothing to clean up.
    """
    os.write(2, b"circlesub: interrupted\n")
    os._exit(130)


def _is_the_program() -> bool:
    """Whether this process is circlesub itself (the console script, ``python -m``),
    not a test or a library importing this module."""
    main = sys.modules.get("__main__")
    spec = getattr(main, "__spec__", None)
    script = os.path.basename(getattr(main, "__file__", None) or "")
    return script == "circlesub" or getattr(spec, "name", "") == "circlesub.__main__"


def _catch_early_interrupts() -> None:
    """Set :func:`_interrupted_early` for SIGINT if this is the program and Python's own
    handler is still there. Called here, the first of circlesub's code the console
    script runs (compiling and loading the rest takes a noticeable time), and again from
    :mod:`circlesub.main` for ``python -m circlesub``, whose ``__main__`` is set later."""
    if _is_the_program() and _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler:
        _signal.signal(_signal.SIGINT, _interrupted_early)


_catch_early_interrupts()
