"""The output plan: where each input's outputs go, checked before any input is read."""

from __future__ import annotations

import os
from pathlib import Path, PurePath

from circlesub.errors import ConfigError
from circlesub.jobs.job import FORMATS, STDIO, Job


def plan_outputs(job: Job) -> list[tuple[str, str | None]]:
    """The output (and curvature) path of each input."""
    many = len(job.inputs) > 1
    if job.inputs.count(STDIO) > 1:
        raise ConfigError("stdin ('-') can be read only once", "INPUT")
    ext = job.output_format or "svg"
    if not many:  # a path ending in / is a directory, as for several inputs
        stem = _stem(job.inputs[0])
        output, curvature = job.output, job.curvature
        if _folder(output):
            output = _inside(output, f"{stem}.{ext}", "--output")
        if curvature is not None and _folder(curvature):
            curvature = _inside(curvature, f"{stem}-curvature.csv", "--curvature")
        return _checked([(output, curvature)], job)
    if job.output == STDIO or not Path(job.output).is_dir():
        raise ConfigError(
            "several inputs need an existing output directory (-o DIR/)"
            if job.output == STDIO or job.output.endswith(("/", os.sep))
            else f"output directory does not exist: {job.output}",
            "--output",
        )
    if job.curvature is not None and not Path(job.curvature).is_dir():
        raise ConfigError("with several inputs, --curvature must be a directory", "--curvature")
    plans, seen = [], set()
    for source in job.inputs:
        stem = _stem(source)
        if stem in seen:
            raise ConfigError(f"two inputs would write {stem}.{ext}", source)
        seen.add(stem)
        curv = (
            None if job.curvature is None else str(Path(job.curvature) / f"{stem}-curvature.csv")
        )
        plans.append((str(Path(job.output) / f"{stem}.{ext}"), curv))
    return _checked(plans, job)


def _stem(source: str) -> str:
    """The name of an input's outputs in a directory: its file's, without the suffix."""
    return "stdin" if source == STDIO else Path(source).stem


def _folder(path: str) -> bool:
    """Whether ``path`` names a directory by its trailing slash (``-o DIR/``)."""
    return path != STDIO and path.endswith(("/", os.sep))


def _inside(folder: str, name: str, flag: str) -> str:
    """``folder/name``, once ``folder`` is an existing directory (never made here: a
    typo in ``-o`` is refused before any input is read, not made a new folder)."""
    if not Path(folder).is_dir():
        raise ConfigError(f"output directory does not exist: {folder}", flag)
    return str(Path(folder) / name)


def in_folders(job: Job, plans: list[tuple[str, str | None]]) -> set[str]:
    """The outputs of ``plans`` whose names circlesub made inside an output directory
    (``-o DIR/``, several inputs), not given: no symbolic link is followed there."""
    many = len(job.inputs) > 1
    made: set[str] = set()
    for output, curvature in plans:
        if many or _folder(job.output):
            made.add(output)
        if curvature is not None and (many or _folder(job.curvature or "")):
            made.add(curvature)
    return made


def _refuse_empty(plans: list[tuple[str, str | None]]) -> None:
    """An empty ``-o ''`` or ``--curvature ''`` is no path (it would mean this folder)."""
    for output, curvature in plans:
        for path, flag in ((output, "--output"), (curvature, "--curvature")):
            if path == "":
                raise ConfigError("the path is empty (give a file, DIR/ or - for stdout)", flag)


def _checked(plans: list[tuple[str, str | None]], job: Job) -> list[tuple[str, str | None]]:
    """``plans``, once every target can be written, or with ``--check`` compared (only
    files can be), before any input is read."""
    from circlesub.io.atomic import check_targets

    _refuse_empty(plans)
    paths = [path for pair in plans for path in pair if path is not None]
    check_targets(paths, in_folders(job, plans))
    if job.check or job.diff:
        from circlesub.io.atomic import refuse_streams

        refuse_streams(plans)
    return plans


def output_format(path: str, job: Job) -> str:
    """The format to write at ``path``: as asked, else from its suffix, else SVG."""
    if job.output_format is not None:
        return job.output_format
    suffix = PurePath(path).suffix.lower().lstrip(".")
    return suffix if path != STDIO and suffix in FORMATS else "svg"


def check_outputs(
    plans: list[tuple[str, str | None]], inputs: list[str], config_path: str | None
) -> None:
    """Refuse outputs that would overwrite an input or the config (before any reading)."""
    from circlesub.io.atomic import check_not_inputs

    _refuse_empty(plans)
    sources = [*inputs, *([config_path] if config_path else [])]
    check_not_inputs([path for pair in plans for path in pair], sources)
