"""The one exception type of the core."""

from __future__ import annotations


class SchemeError(ValueError):
    """Bad input or options for a scheme, with a message fit to show a user.

    Parameters
    ----------
    message : str
        What is wrong, in words (no location prefix).
    polyline : int or None
        Index of the offending polyline within the batch, when one is to blame;
        the command line maps it back to a file and line.
    """

    def __init__(self, message: str, polyline: int | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.polyline = polyline
