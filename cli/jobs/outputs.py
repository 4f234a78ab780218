"""The output plan: where each input's outputs go, checked before any input is read."""

from __future__ import annotations

import os
from pathlib import Path, PurePath

from circlesub.errors import ConfigError
from circlesub.jobs.job import FORMATS, STDIO, Job


def plan_outputs(job: Job) -> list[tuple[str, str | None]]:
    """The output (and curvature) path of each input.

    A path ending in ``/`` is a folder; one that does not exist yet is made, with its
    missing parents (as ``mkdir -p``), by :func:`make_folders` once the outputs are
    ready to be written, so that a refused or failed run makes nothing.
    """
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
    if job.output == STDIO:
        raise ConfigError("several inputs need an output directory (-o DIR/)", "--output")
    if not (_folder(job.output) or Path(job.output).is_dir()):
        raise ConfigError(
            f"several inputs need an output directory: {job.output} is not one "
            f"(end it with / to make it)",
            "--output",
        )
    _inside(job.output, "", "--output")
    if job.curvature is not None:
        if not (_folder(job.curvature) or Path(job.curvature).is_dir()):
            raise ConfigError(
                "with several inputs, --curvature must be a directory (end it with / to make it)",
                "--curvature",
            )
        _inside(job.curvature, "", "--curvature")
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


def check_format(job: Job) -> None:
    """Refuse ``-o FILE`` whose suffix names no format unless ``--format`` says it
    (``-o out.txt`` would be SVG in a file that says text); no suffix is SVG. After
    :func:`check_outputs`: an output over an input is the graver fault to name."""
    path = job.output
    suffix = PurePath(path).suffix
    if path == STDIO or _folder(path) or job.output_format is not None or not suffix:
        return
    if len(job.inputs) > 1:
        return  # a directory with a dot in its name: plan_outputs has checked it is one
    if suffix.lower().lstrip(".") not in FORMATS:
        raise ConfigError(
            f"{path}: unknown extension {suffix}: use .svg, .csv, .json, .dxf or .geojson, "
            "or say the format with --format",
            "--output",
        )


def _inside(folder: str, name: str, flag: str) -> str:
    """``folder/name``; a folder that is not there yet must be one that can be made:
    its nearest existing ancestor a directory (made later, :func:`make_folders`)."""
    here = Path(folder)
    while not here.exists() and here != here.parent:
        if here.is_symlink():  # a dangling link
            raise ConfigError(f"output directory is a dangling symlink: {here}", flag)
        here = here.parent
    if not here.is_dir():
        raise ConfigError(f"not a directory: {here}", flag)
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


def new_folders(job: Job) -> list[str]:
    """The folders ``-o DIR/`` and ``--curvature DIR/`` name that do not exist yet."""
    named = [job.output, *([job.curvature] if job.curvature is not None else [])]
    return [path for path in named if _folder(path) and not Path(path).is_dir()]


def make_folders(job: Job) -> None:
    """Make the output folders that :func:`new_folders` lists, with their parents; run
    once the outputs are made and about to be written (never for ``--check``)."""
    for path in new_folders(job):
        Path(path).mkdir(parents=True, exist_ok=True)


def _checked(plans: list[tuple[str, str | None]], job: Job) -> list[tuple[str, str | None]]:
    """``plans``, once every target can be written, or with ``--check`` compared (only
    files can be), before any input is read."""
    from circlesub.io.atomic import check_new_folder, check_targets

    _refuse_empty(plans)
    # A target in a folder still to be made is a new file: there is nothing to check
    # (check_targets refuses a missing folder) and nothing that --check could compare;
    # the folder's own path is checked.
    folders = new_folders(job)
    for folder in folders:
        check_new_folder(folder)
    pending = tuple(str(Path(folder)) for folder in folders)
    paths = [
        path
        for pair in plans
        for path in pair
        if path is not None and not (pending and str(Path(path).parent) in pending)
    ]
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
