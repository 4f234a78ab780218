"""Files in and out: the readers (bytes of one input -> a Document), the writers (SVG,
CSV, JSON, the curvature table), the SVG builder (:mod:`~circlesub.io.svg`), the
document-preserving SVG of refine and smooth (:mod:`~circlesub.io.svgdoc`,
:mod:`~circlesub.io.smoothdoc`), number formatting (:mod:`~circlesub.io.numfmt`), the
all-or-nothing outputs (:mod:`~circlesub.io.atomic`, with ``--check`` in
:mod:`~circlesub.io.check`) and outputs read back as geometry
(:mod:`~circlesub.io.geomdiff`, ``circlesub diff``).

Nothing here refines or fits: that is :mod:`circlesub.schemes`, run by
:mod:`circlesub.jobs`.
"""
