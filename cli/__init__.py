"""circlesub: circle-preserving curve subdivision for polylines.

The command line lives here, one folder per job (docs/architecture.md):
:mod:`circlesub.commands` (the click commands), :mod:`circlesub.jobs` (the runner of
refine and smooth), :mod:`circlesub.config`, :mod:`circlesub.figures`, :mod:`circlesub.io`
(readers, writers, atomic outputs); the numeric core is :mod:`circlesub.schemes`.
"""

__version__ = "0.1.0"
