"""circlesub's numeric core: curve subdivision schemes on ragged batches of polylines.

numpy arrays in, numpy arrays out; nothing here reads files or knows the command
line. Importing the package registers every scheme (see :func:`scheme_names`). The
names below are the core's public API, and all that :mod:`circlesub`'s command line
uses of it.

Examples
--------
Points from a circle, unevenly spaced, refine to points on that circle:

>>> import numpy as np
>>> from circlesub.schemes import refine_polyline
>>> t = np.array([0.0, 0.3, 1.1, 1.5, 2.6])
>>> arc = 5 * np.column_stack([np.cos(t), np.sin(t)])
>>> fine = refine_polyline(arc, "circle-four-point", 4, start="constant-curvature",
...                        end="constant-curvature")
>>> len(fine), bool(np.allclose(np.hypot(*fine.T), 5, rtol=1e-12, atol=0))
(65, True)

Many polylines go through a step together as one ragged :class:`Batch`:

>>> from circlesub.schemes import Batch, refine
>>> batch = Batch.from_polylines([arc, arc[:3]], closed=[False, False])
>>> out = refine(batch, "four-point", 2)
>>> out.sizes.tolist()
[17, 9]
"""

# Importing registers; registration order is listing order: the classics first.
import circlesub.schemes.linear  # noqa: I001
import circlesub.schemes.circle4
import circlesub.schemes.circlefit
import circlesub.schemes.conicfit  # noqa: F401
from circlesub.schemes.adaptive import Adaptive, refine_to_tolerance
from circlesub.schemes.analysis import (
    ArtifactResult,
    arc_length,
    arc_length_and_curvature,
    artifact,
    artifact_table,
    curvature,
    fit_power_law,
)
from circlesub.schemes.batch import Batch, Topology
from circlesub.schemes.ends import EndCondition, EndKind
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.fit import smooth_stroke
from circlesub.schemes.gate import validate
from circlesub.schemes.refine import (
    check_size,
    depth_that_fits,
    refine,
    refine_polyline,
    subdivide,
)
from circlesub.schemes.registry import Option, Scheme, get_scheme, scheme_class, scheme_names
from circlesub.schemes.stencil import pow2_exponents, scale_pow2

__all__ = [
    "Adaptive",
    "ArtifactResult",
    "Batch",
    "EndCondition",
    "EndKind",
    "Option",
    "Scheme",
    "SchemeError",
    "Topology",
    "arc_length",
    "arc_length_and_curvature",
    "artifact",
    "artifact_table",
    "check_size",
    "curvature",
    "depth_that_fits",
    "fit_power_law",
    "get_scheme",
    "pow2_exponents",
    "refine",
    "refine_polyline",
    "refine_to_tolerance",
    "scale_pow2",
    "scheme_class",
    "scheme_names",
    "smooth_stroke",
    "subdivide",
    "validate",
]
