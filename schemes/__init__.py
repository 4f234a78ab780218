"""circlesub's numeric core: curve subdivision schemes on ragged batches of polylines.

numpy arrays in, numpy arrays out; nothing here reads files or knows the command line.
Importing the package registers every scheme (see :func:`scheme_names`).
"""

# Importing registers; registration order is listing order: the classics first.
import circlesub.schemes.linear  # noqa: I001
import circlesub.schemes.circle4
import circlesub.schemes.circlefit
import circlesub.schemes.conicfit  # noqa: F401
from circlesub.schemes.batch import Batch
from circlesub.schemes.ends import EndCondition, EndKind
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.gate import validate
from circlesub.schemes.refine import check_size, refine, refine_polyline
from circlesub.schemes.registry import Option, Scheme, get_scheme, scheme_class, scheme_names

__all__ = [
    "Batch",
    "EndCondition",
    "EndKind",
    "Option",
    "Scheme",
    "SchemeError",
    "check_size",
    "get_scheme",
    "refine",
    "refine_polyline",
    "scheme_class",
    "scheme_names",
    "validate",
]
