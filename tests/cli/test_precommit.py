"""The pre-commit hook (``.pre-commit-hooks.yaml``), run by the real pre-commit.

A temporary git repository holds an input, a manifest (``circlesub-goldens.yaml``) and
the golden made from it by this checkout's circlesub. Then:

1. ``pre-commit try-repo SNAPSHOT circlesub-goldens --all-files`` passes;
2. with the hook installed from a ``.pre-commit-config.yaml``, a commit passes;
3. a commit that changes the input, its golden left stale, fails naming the golden, and
   is not made.

SNAPSHOT is a committed copy of this checkout as it is on disk (tracked files, and new
ones git does not ignore), so that the hook tested is the code under test also before it
is committed; pre-commit pip-installs it into an environment of its own (from PyPI). That
install is most of the time (about 20 s each on 2 cores): try-repo always makes its own
in a store of its own; steps 2 and 3 share one in a PRE_COMMIT_HOME of this module, so
two installs in all. Marked ``slow``: ``make check`` runs it, as CI does.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HOOK = "circlesub-goldens"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed"),
    pytest.mark.skipif(not (ROOT / ".git").exists(), reason="not a git checkout"),
]


def git_env(home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("GIT_", "PRE_COMMIT"))}
    env.update(
        GIT_AUTHOR_NAME="test",
        GIT_AUTHOR_EMAIL="test@example.invalid",
        GIT_COMMITTER_NAME="test",
        GIT_COMMITTER_EMAIL="test@example.invalid",
        GIT_CONFIG_NOSYSTEM="1",
        GIT_CONFIG_GLOBAL=os.devnull,
        PRE_COMMIT_HOME=str(home),
        PRE_COMMIT_COLOR="never",
    )
    return env


def run(args: list[str], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600, check=False
    )


def git(cwd: Path, env: dict[str, str], *args: str) -> str:
    done = run(["git", "-c", "commit.gpgsign=false", *args], cwd, env)
    assert done.returncode == 0, done.stderr
    return done.stdout


def pre_commit(cwd: Path, env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return run([sys.executable, "-m", "pre_commit", *args], cwd, env)


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, object]]:
    """The snapshot of this checkout, its commit, the environment, and the user's repo."""
    base = tmp_path_factory.mktemp("precommit")
    env = git_env(base / "pre-commit-home")
    listed = git(ROOT, env, "ls-files", "-z", "--cached", "--others", "--exclude-standard")
    snapshot = base / "circlesub"
    for name in sorted(set(filter(None, listed.split("\0")))):
        source = ROOT / name
        if source.is_file():  # a tracked file deleted on disk is left out, as it is
            (snapshot / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, snapshot / name)
    git(snapshot, env, "init", "-q")
    git(snapshot, env, "add", "-A")
    git(snapshot, env, "commit", "-q", "-m", "snapshot")
    rev = git(snapshot, env, "rev-parse", "HEAD").strip()

    repo = base / "user"
    (repo / "goldens").mkdir(parents=True)
    (repo / "circle.csv").write_text("x,y\n1,0\n0,1\n-1,0\n0,-1\n")
    (repo / "circlesub-goldens.yaml").write_text(
        "goldens:\n  - refine circle.csv --closed --depth 3 -o goldens/circle.svg\n"
    )
    made = run([sys.executable, "-m", "circlesub", "goldens", "--update"], repo, dict(os.environ))
    assert made.returncode == 0, made.stderr
    assert (repo / "goldens" / "circle.svg").read_bytes().startswith(b"<?xml")
    git(repo, env, "init", "-q")
    git(repo, env, "add", "-A")
    yield {"snapshot": snapshot, "rev": rev, "env": env, "repo": repo}
    shutil.rmtree(base, ignore_errors=True)  # some 120 MB: the hook's environment


def test_try_repo_passes_on_current_goldens(world: dict) -> None:
    done = pre_commit(
        world["repo"], world["env"], "try-repo", str(world["snapshot"]), HOOK, "--all-files"
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "circlesub goldens" in done.stdout and "Passed" in done.stdout


def test_a_commit_passes_then_a_stale_golden_fails_it(world: dict) -> None:
    repo, env = world["repo"], world["env"]
    (repo / ".pre-commit-config.yaml").write_text(
        f"repos:\n  - repo: {world['snapshot']}\n    rev: {world['rev']}\n"
        f"    hooks:\n      - id: {HOOK}\n"
    )
    installed = pre_commit(repo, env, "install")
    assert installed.returncode == 0, installed.stdout + installed.stderr
    git(repo, env, "add", "-A")
    first = run(["git", "-c", "commit.gpgsign=false", "commit", "-m", "goldens"], repo, env)
    assert first.returncode == 0, first.stdout + first.stderr
    assert "Passed" in first.stdout + first.stderr

    # Another point: the refined circle changes, its golden does not.
    (repo / "circle.csv").write_text("x,y\n1,0\n0,1\n-1,0\n0,-1.5\n")
    git(repo, env, "add", "circle.csv")
    second = run(["git", "-c", "commit.gpgsign=false", "commit", "-m", "stale"], repo, env)
    said = second.stdout + second.stderr
    assert second.returncode != 0, said
    assert "Failed" in said and "would change: goldens/circle.svg" in said, said
    assert "circlesub-goldens.yaml:2: refine circle.csv" in said, said
    log = git(repo, env, "log", "--format=%s")
    assert log.split() == ["goldens"]  # the stale commit was not made
