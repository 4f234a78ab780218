"""The golden-file check shared by the refine cases and the figure cases.

In the manner of pytest-regressions: on a mismatch the obtained file is written beside
the expected one (``NAME.obtained.EXT``, git-ignored) and a unified diff is shown;
with ``--regen-golden`` the expected file is rewritten and the test still fails, so
that a person reviews the diff.
"""

from __future__ import annotations

import difflib
from pathlib import Path


def golden_problem(expected: Path, data: bytes, regen: bool) -> str | None:
    """None when ``expected`` holds exactly ``data``; else what to report."""
    stem, dot, ext = expected.name.partition(".")
    obtained = expected.with_name(f"{stem}.obtained{dot}{ext}")
    if expected.exists() and expected.read_bytes() == data:
        obtained.unlink(missing_ok=True)
        return None
    if regen:
        expected.write_bytes(data)
        obtained.unlink(missing_ok=True)
        return f"{expected.name}: regenerated, review `git diff {expected}`"
    obtained.write_bytes(data)
    old = expected.read_text().splitlines() if expected.exists() else []
    diff = difflib.unified_diff(
        old, data.decode().splitlines(), str(expected), str(obtained), lineterm=""
    )
    return "\n".join(list(diff)[:80]) or f"{expected} is missing"
