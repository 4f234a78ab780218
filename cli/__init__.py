"""circlesub: circle-preserving curve subdivision for polylines.

The command line (readers, config, writers, the click commands) lives here; the
numeric core is :mod:`circlesub.schemes`.
"""

__version__ = "0.1.0"
