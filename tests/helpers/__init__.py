"""What the tests share: golden-file checks (:mod:`~tests.helpers.golden`), reference
implementations (:mod:`~tests.helpers.reference`), generated inputs
(:mod:`~tests.helpers.sketches`, :mod:`~tests.helpers.strokes`), the hypothesis profiles
(:mod:`~tests.helpers.profiles`), a headless browser (:mod:`~tests.helpers.browser`) and
assertions about a command's run (:mod:`~tests.helpers.runs`)."""
