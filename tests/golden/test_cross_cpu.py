"""The same bytes on every CPU: every golden output made under other CPU settings.

Each setting runs every golden case (tests/tools/golden_bytes.py) in a subprocess and
the outputs must be the committed golden files, byte for byte. The settings change
the code paths that could change a result's last bits:

- OpenBLAS's kernel (``OPENBLAS_CORETYPE``) and thread count: circlesub calls no BLAS
  or LAPACK (small systems are solved in closed form or in fixed-order numpy code);
- numpy's SIMD dispatch (``NPY_DISABLE_CPU_FEATURES``): numpy's transcendental ufuncs
  are SVML on AVX-512; circlesub calls none of them (circlesub.schemes.numerics);
- glibc's FMA variants of its maths (``GLIBC_TUNABLES``), as on a CPU without FMA.

This machine's own setting is one of them: ``plain``. tests/cli/test_determinism.py checks
the source for the calls that would reintroduce a CPU dependence.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers.golden import FIXTURES, SMOOTH_DRAWINGS, golden_problem


def _dispatched_features() -> list[str]:
    """numpy's dispatched SIMD features that this CPU has (the ones one can disable)."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # another numpy layout: nothing to disable
        return []
    return [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]


FEATURES = _dispatched_features()
WIDEST = [f for f in FEATURES if f not in ("X86_V3", "AVX2", "FMA3", "ASIMD", "NEON")]
NO_FMA = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F,-AVX512DQ,-AVX512VL,-AVX512BW,-FMA4"
SETTINGS = {
    "plain": {},
    "SkylakeX-2-threads": {"OPENBLAS_CORETYPE": "SkylakeX", "OPENBLAS_NUM_THREADS": "2"},
    "Zen": {"OPENBLAS_CORETYPE": "Zen"},
    # Without the widest SIMD (AVX-512 here): numpy's SVML paths are gone.
    "Sandybridge-no-widest-simd": {
        "OPENBLAS_CORETYPE": "Sandybridge",
        "NPY_DISABLE_CPU_FEATURES": " ".join(WIDEST),
    },
    # An old CPU: no dispatched SIMD at all, no FMA in glibc's maths.
    "Prescott-baseline-no-fma": {
        "OPENBLAS_CORETYPE": "Prescott",
        "NPY_DISABLE_CPU_FEATURES": " ".join(FEATURES),
        "GLIBC_TUNABLES": NO_FMA,
    },
}
ROOT = FIXTURES.parent


#: A whole golden run each: ``slow`` (``make check``, as CI runs it). In ``make test``,
#: tests/golden/test_golden.py makes every golden case under this machine's own setting.
PARAMS = [pytest.param(name, marks=pytest.mark.slow, id=name) for name in SETTINGS]


@pytest.mark.parametrize("setting", PARAMS)
def test_every_golden_output_is_the_same_bytes(
    setting: str, tmp_path: Path, request: pytest.FixtureRequest
) -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OPENBLAS_", "NPY_"))}
    env.pop("GLIBC_TUNABLES", None)
    env.update(SETTINGS[setting])
    if "OPENBLAS_CORETYPE" not in SETTINGS[setting] and "OPENBLAS_CORETYPE" in os.environ:
        env["OPENBLAS_CORETYPE"] = os.environ["OPENBLAS_CORETYPE"]  # plain: as given
    tool = ROOT / "tests" / "tools" / "golden_bytes.py"
    run = subprocess.run(
        [sys.executable, str(tool), str(tmp_path)], env=env, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr[-3000:]
    made = sorted(p for p in tmp_path.rglob("*") if p.is_file())
    drawings = {FIXTURES / "smooth-drawings" / "expected" / n for n in SMOOTH_DRAWINGS}
    assert drawings <= {ROOT / p.relative_to(tmp_path) for p in made}
    # --regen-golden rewrites only the smooth drawings' goldens, from this machine's own
    # setting: the other goldens have their in-process tests (test_golden, test_figures).
    regen = request.config.getoption("--regen-golden") and setting == "plain"
    problems = []
    for path in made:
        golden = ROOT / path.relative_to(tmp_path)
        problem = golden_problem(golden, path.read_bytes(), regen and golden in drawings)
        if problem:
            problems.append(f"{setting}: {golden.relative_to(ROOT)}\n{problem}")
    assert not problems, "\n".join(problems)
