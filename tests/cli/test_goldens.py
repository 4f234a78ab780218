"""``circlesub goldens``: the manifest's command lines run with --check; a golden that
would change, or an entry that fails, is named with what it said."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from click.testing import CliRunner

from circlesub.errors import ConfigError
from circlesub.jobs import goldens
from circlesub.main import cli

CIRCLE = "x,y\n1,0\n0,1\n-1,0\n0,-1\n"
MANIFEST = """\
# the goldens of this folder
goldens:
  - refine circle.csv --closed -o goldens/circle.svg --curvature goldens/circle-k.csv
  - [smooth, circle.csv, --closed, --tolerance, 0.01, -o, goldens/smooth.svg]
"""
OLD = 1_000_000_000  # an mtime (2001) that any write would change


def invoke(*args: str):
    return CliRunner().invoke(cli, list(args))


@pytest.fixture
def project(tmp_path: Path) -> Path:
    """A folder with an input, a manifest and the goldens it lists (aged to OLD)."""
    folder = tmp_path / "project"
    (folder / "goldens").mkdir(parents=True)
    (folder / "circle.csv").write_text(CIRCLE)
    (folder / goldens.DEFAULT).write_text(MANIFEST)
    done = invoke("goldens", str(folder / goldens.DEFAULT), "--update")
    assert done.exit_code == 0, done.output
    for path in (folder / "goldens").iterdir():
        os.utime(path, (OLD, OLD))
    return folder


def goldens_now(folder: Path) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in (folder / "goldens").iterdir()}


def test_update_makes_the_goldens_the_commands_write(project: Path, tmp_path: Path):
    assert sorted(goldens_now(project)) == ["circle-k.csv", "circle.svg", "smooth.svg"]
    os.chdir(project)
    try:
        for args in (
            ["refine", "circle.csv", "--closed", "-o", "a.svg", "--curvature", "a.csv"],
            ["smooth", "circle.csv", "--closed", "--tolerance", "0.01", "-o", "b.svg"],
        ):
            assert invoke(*args).exit_code == 0
    finally:
        os.chdir(tmp_path)
    assert (project / "a.svg").read_bytes() == (project / "goldens/circle.svg").read_bytes()
    assert (project / "a.csv").read_bytes() == (project / "goldens/circle-k.csv").read_bytes()
    assert (project / "b.svg").read_bytes() == (project / "goldens/smooth.svg").read_bytes()


def test_current_goldens_pass_from_the_manifests_folder_or_another(
    project: Path, monkeypatch: pytest.MonkeyPatch
):
    before = goldens_now(project)
    monkeypatch.chdir(project)
    done = invoke("goldens")  # the default manifest, here
    assert done.exit_code == 0, done.output
    assert (done.stdout, done.stderr) == (
        "",
        "circlesub: goldens: 2 entries, every golden current\n",
    )
    monkeypatch.chdir(project.parent)
    done = invoke("goldens", "project/circlesub-goldens.yaml", "-q")
    assert (done.exit_code, done.output) == (0, "")
    assert goldens_now(project) == before
    assert Path.cwd() == project.parent  # back where it was


def test_a_stale_golden_names_its_entry_and_outputs(project: Path, monkeypatch):
    (project / "circle.csv").write_text(CIRCLE.replace("0,-1", "0,-1.5"))
    before = goldens_now(project)
    monkeypatch.chdir(project)
    done = invoke("goldens")
    assert done.exit_code == 3, done.output
    assert done.stderr.splitlines() == [
        "circlesub-goldens.yaml:3: refine circle.csv --closed -o goldens/circle.svg "
        "--curvature goldens/circle-k.csv",
        "would change: goldens/circle.svg (from line 2)",
        "would change: goldens/circle-k.csv (from line 2)",
        "circlesub: 2 of 2 outputs would change; nothing was written (--check)",
        "circlesub-goldens.yaml:4: smooth circle.csv --closed --tolerance 0.01 -o "
        "goldens/smooth.svg",
        "would change: goldens/smooth.svg (from line 2)",
        "circlesub: 1 of 1 output would change; nothing was written (--check)",
        "circlesub: goldens: 2 of 2 entries would change (named above); 'circlesub goldens "
        "--update' rewrites their outputs",
    ]
    assert goldens_now(project) == before
    diffed = invoke("goldens", "--diff")
    assert diffed.exit_code == 3
    assert diffed.stdout.startswith("--- a/goldens/circle.svg\n+++ b/goldens/circle.svg\n")
    assert "\n--- a/goldens/smooth.svg\n+++ b/goldens/smooth.svg\n" in diffed.stdout


def test_update_rewrites_only_the_goldens_that_would_change(project: Path, monkeypatch):
    manifest = project / goldens.DEFAULT
    manifest.write_text(MANIFEST.replace("--closed -o", "--closed --depth 2 -o"))
    before = goldens_now(project)
    monkeypatch.chdir(project)
    done = invoke("goldens", "--update")
    assert done.exit_code == 0, done.output
    assert done.stderr.splitlines()[0].startswith("circlesub-goldens.yaml:3: refine")
    assert (
        done.stderr.splitlines()[-1] == "circlesub: goldens: rewrote the outputs of 1 of 2 entries"
    )
    after = goldens_now(project)
    assert after["smooth.svg"] == before["smooth.svg"]  # current: not even touched
    assert after["circle.svg"][0] != before["circle.svg"][0]
    assert invoke("goldens").exit_code == 0


def test_a_failing_entry_wins_over_a_stale_one(project: Path, monkeypatch):
    manifest = project / goldens.DEFAULT
    manifest.write_text(
        MANIFEST.replace("--closed -o", "--closed --depth 2 -o")
        + "  - refine missing.csv -o goldens/missing.svg\n"
    )
    monkeypatch.chdir(project)
    done = invoke("goldens")
    assert done.exit_code == 1, done.output
    lines = done.stderr.splitlines()
    assert "circlesub-goldens.yaml:5: refine missing.csv -o goldens/missing.svg" in lines
    assert lines[-1] == (
        "circlesub: error: goldens: 1 of 3 entries failed (named above); 1 would change"
    )
    # a usage error in an entry: exit 2, said as the command line says it
    manifest.write_text("goldens:\n  - refine circle.csv --depth x -o goldens/x.svg\n")
    done = invoke("goldens")
    assert done.exit_code == 2
    assert "circlesub: error: --depth: 'x' is not a whole number or auto" in done.stderr


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("- refine a.csv\n", "circlesub.yaml: a manifest is a mapping with one key"),
        ("goldens: refine a.csv\n", "circlesub.yaml:1: goldens must be a list"),
        ("goldens: []\nother: 1\n", "circlesub.yaml:2: unknown key 'other'"),
        (
            "goldens:\n  - plot a.csv -o p.svg\n",
            "circlesub.yaml:2: an entry runs refine or smooth",
        ),
        ("goldens:\n  - refine a.csv --check\n", "circlesub.yaml:2: leave --check out"),
        ("goldens:\n  - - refine\n    - [a]\n", "circlesub.yaml:2: an entry is a command line"),
        ("goldens:\n  - ''\n", "circlesub.yaml:2: an entry runs refine or smooth"),
        ("goldens:\n  - refine 'a.csv\n", "circlesub.yaml:2: cannot split the command line"),
        ("goldens: [\n", "circlesub.yaml:2: invalid YAML"),
    ],
)
def test_manifest_errors_name_the_manifest_and_line(tmp_path: Path, text: str, message: str):
    path = tmp_path / "circlesub.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as caught:
        goldens.read_manifest(str(path))
    assert caught.value.line().startswith(f"circlesub: error: {tmp_path}/{message}")
    done = invoke("goldens", str(path))
    assert done.exit_code == 2 and message in done.stderr


def test_no_manifest_is_a_usage_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.chdir(tmp_path)
    done = invoke("goldens")
    assert done.exit_code == 2
    assert done.stderr == (
        "circlesub: error: circlesub-goldens.yaml: no manifest here (see 'circlesub goldens "
        "--help')\n"
    )


def test_entries_are_words_as_a_shell_splits_them(tmp_path: Path):
    path = tmp_path / "m.yaml"
    path.write_text(
        "goldens:\n"
        "  - circlesub refine 'a b.csv' -o \"out dir/x.svg\"  # a comment\n"
        "  - [refine, a.csv, --depth, 3]\n"
    )
    entries = goldens.read_manifest(str(path))
    assert [e.words for e in entries] == [
        ["refine", "a b.csv", "-o", "out dir/x.svg"],
        ["refine", "a.csv", "--depth", "3"],
    ]
    assert [e.where for e in entries] == [f"{path}:2", f"{path}:3"]
    assert entries[0].text() == "refine 'a b.csv' -o 'out dir/x.svg'"
