"""The jobs between reading and writing: the runner that refine and smooth share
(:mod:`~circlesub.jobs.runner`: read, prepare, plan, execute, assemble, write), refine's
and smooth's steps (:mod:`~circlesub.jobs.refining`, :mod:`~circlesub.jobs.smoothing`),
the output plan, the reporter on stderr, the memory guard and ``--jobs``.

A job takes a :class:`~circlesub.jobs.job.Job` (what the command line asked) and a
:class:`~circlesub.config.Config`; the commands (:mod:`circlesub.commands`) only parse
options into those.
"""
