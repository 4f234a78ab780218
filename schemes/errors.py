"""The one exception type of the core, and the rules it names."""

from __future__ import annotations

#: Rules a :class:`SchemeError` can name, for callers that react to one kind of failure
#: (the command line adds a hint to :data:`TOO_SHORT` on a polyline it closed itself).
TOO_SHORT = "too-short"
NOT_FINITE = "not-finite"
BAD_NORMAL = "bad-normal"
DUMMY_TOO_FAR = "dummy-too-far"
OUT_OF_RANGE = "out-of-range"


#: Most characters of a value that a message quotes (as the command line's own
#: ``QUOTE_LIMIT``): a megabyte of config value or option stays one short line.
BRIEF_LIMIT = 60


def brief(value: object) -> str:
    """``value`` for a message: ``repr`` of a string cut to :data:`BRIEF_LIMIT`
    characters (``...`` inside the quotes), any other value's ``repr`` cut likewise.

    Examples
    --------
    >>> brief("x" * 100)
    "'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...'"
    >>> brief([1, 2])
    '[1, 2]'
    """
    if isinstance(value, str):
        cut = len(value) > BRIEF_LIMIT
        return repr(value[: BRIEF_LIMIT - 3] + "..." if cut else value)
    text = repr(value)
    return text if len(text) <= BRIEF_LIMIT else text[: BRIEF_LIMIT - 3] + "..."


class SchemeError(ValueError):
    """Bad input or options for a scheme, with a message fit to show a user.

    Parameters
    ----------
    message : str
        What is wrong, in words, without naming the polyline.
    polyline : int or None
        Index of the offending polyline within the batch, when one is to blame;
        the command line maps it back to a file, a line and the polyline's id.
    rule : str or None
        Which check failed (:data:`TOO_SHORT`, :data:`NOT_FINITE`, ...).
    predicate : bool
        The message continues a sentence whose subject is the polyline
        (``"has 2 distinct points; ..."``) rather than standing after a colon.

    The rule names are also class attributes (``SchemeError.TOO_SHORT``).

    Examples
    --------
    >>> e = SchemeError("has 1 distinct point", 2, rule=TOO_SHORT, predicate=True)
    >>> str(e)
    'polyline 2 has 1 distinct point'
    >>> e.about("polyline 'outline'")
    "polyline 'outline' has 1 distinct point"
    """

    TOO_SHORT = TOO_SHORT
    NOT_FINITE = NOT_FINITE
    BAD_NORMAL = BAD_NORMAL
    DUMMY_TOO_FAR = DUMMY_TOO_FAR
    OUT_OF_RANGE = OUT_OF_RANGE

    def __init__(
        self,
        message: str,
        polyline: int | None = None,
        *,
        rule: str | None = None,
        predicate: bool = False,
    ) -> None:
        self.message = message
        self.polyline = polyline
        self.rule = rule
        self.predicate = predicate
        super().__init__(self.about(f"polyline {polyline}"))

    def about(self, subject: str) -> str:
        """The message with ``subject`` naming the polyline (unchanged if none is to blame)."""
        if self.polyline is None:
            return self.message
        return f"{subject}{' ' if self.predicate else ': '}{self.message}"
