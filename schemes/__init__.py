"""circlesub's numeric core: curve subdivision schemes on ragged batches of polylines.

numpy arrays in, numpy arrays out; nothing here reads files or knows the command
line. :func:`scheme_names` lists every scheme; a scheme's module (its kernels) is
imported the first time it is asked for, and so are the modules of depth auto, the
analysis, the stroke fit and the plain geometry (cubic Bézier paths, corners, simplify,
self-crossings), on first use of their names. The names below are the
core's public API, and all that :mod:`circlesub`'s command line uses of it;
:mod:`~circlesub.schemes.numerics` holds the elementary functions that give the same
bits on every CPU.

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

from typing import TYPE_CHECKING, Any

from circlesub.schemes import numerics
from circlesub.schemes.batch import Batch, Topology
from circlesub.schemes.ends import EndCondition, EndKind
from circlesub.schemes.errors import SchemeError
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

if TYPE_CHECKING:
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
    from circlesub.schemes.arcs import (
        Arcs,
        arcs_deviation,
        arcs_from_path,
        arcs_from_paths,
        fit_arcs,
        fit_arcs_each,
    )
    from circlesub.schemes.bezier import Cubics, fit_cubics, flatten_path
    from circlesub.schemes.corners import (
        Join,
        corner_indices,
        join_pieces,
        split_at_corners,
    )
    from circlesub.schemes.crossings import self_intersecting
    from circlesub.schemes.fit import (
        Parameters,
        Path,
        Smoothed,
        sample_paths,
        smooth_stroke,
        smooth_strokes,
    )
    from circlesub.schemes.simplification import Simplified, simplify

#: Names imported from their module on first use (start-up: a job loads what it uses).
_LAZY = {
    "Adaptive": "adaptive",
    "refine_to_tolerance": "adaptive",
    "ArtifactResult": "analysis",
    "arc_length": "analysis",
    "arc_length_and_curvature": "analysis",
    "artifact": "analysis",
    "artifact_table": "analysis",
    "curvature": "analysis",
    "fit_power_law": "analysis",
    "Arcs": "arcs",
    "arcs_deviation": "arcs",
    "arcs_from_path": "arcs",
    "arcs_from_paths": "arcs",
    "fit_arcs": "arcs",
    "fit_arcs_each": "arcs",
    "Cubics": "bezier",
    "fit_cubics": "bezier",
    "flatten_path": "bezier",
    "Join": "corners",
    "corner_indices": "corners",
    "join_pieces": "corners",
    "split_at_corners": "corners",
    "self_intersecting": "crossings",
    "Simplified": "simplification",
    "simplify": "simplification",
    "Parameters": "fit",
    "Path": "fit",
    "Smoothed": "fit",
    "sample_paths": "fit",
    "smooth_stroke": "fit",
    "smooth_strokes": "fit",
}


def __getattr__(name: str) -> Any:
    """The public names of :data:`_LAZY`, their module imported now."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


__all__ = [
    "Adaptive",
    "Arcs",
    "ArtifactResult",
    "Batch",
    "Cubics",
    "EndCondition",
    "EndKind",
    "Join",
    "Option",
    "Parameters",
    "Path",
    "Scheme",
    "SchemeError",
    "Simplified",
    "Smoothed",
    "Topology",
    "arc_length",
    "arc_length_and_curvature",
    "arcs_deviation",
    "arcs_from_path",
    "arcs_from_paths",
    "artifact",
    "artifact_table",
    "check_size",
    "corner_indices",
    "curvature",
    "depth_that_fits",
    "fit_arcs",
    "fit_arcs_each",
    "fit_cubics",
    "fit_power_law",
    "flatten_path",
    "get_scheme",
    "join_pieces",
    "numerics",
    "pow2_exponents",
    "refine",
    "refine_polyline",
    "refine_to_tolerance",
    "sample_paths",
    "scale_pow2",
    "scheme_class",
    "scheme_names",
    "self_intersecting",
    "simplify",
    "smooth_stroke",
    "smooth_strokes",
    "split_at_corners",
    "subdivide",
    "validate",
]
