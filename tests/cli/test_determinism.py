"""No call in cli/ or schemes/ whose result depends on the CPU (tests/golden/test_cross_cpu.py
proves the outputs; this names the cause before a golden file changes on some machine).

Refused, with what to use instead (circlesub.schemes.numerics):

- BLAS and LAPACK, which pick kernels by CPU and thread count: ``@``, ``.dot()``,
  ``np.dot``, ``np.matmul``, ``np.inner``, ``np.vdot``, ``np.tensordot``, ``np.linalg``,
  ``np.polyfit``, ``np.cov``, ``np.corrcoef``, ``np.roots``; and ``np.einsum``, whose
  sum-of-products loops are SIMD kernels (fused multiply-adds where the CPU has them);
  use ``numerics.dot``, ``norm`` or ``matmul``;
- ``np.hypot`` and ``math.hypot``: the C library's, with CPU variants; use
  ``numerics.hypot``;
- transcendental functions, which are SVML on AVX-512 (numpy) or glibc's FMA variants
  (numpy's sin and cos, Python's math): ``np.sin`` ... ``np.power``, ``math.sin`` ...
  ``math.pow``, ``np.fft``; and ``**`` with an exponent other than 2 or 0.5 (numpy
  squares and square roots those exactly; any other exponent is ``pow``) or with a
  float literal as its base.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: Files exempt, and why.
EXEMPT = {
    "schemes/testing.py": "a test helper: its circles and error measures make no output",
}
BLAS = {"dot", "matmul", "inner", "vdot", "tensordot", "polyfit", "cov", "corrcoef", "roots"}
TRANSCENDENTAL = {
    "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh",
    "arcsinh", "arccosh", "arctanh", "exp", "exp2", "expm1", "log", "log2", "log10", "log1p",
    "power", "float_power", "cbrt", "logaddexp", "logaddexp2", "sinc", "i0", "hypot",
    "einsum",
}  # fmt: skip
MATH = {
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "asinh",
    "acosh", "atanh", "exp", "exp2", "expm1", "log", "log2", "log10", "log1p", "pow", "cbrt",
    "erf", "erfc", "gamma", "lgamma", "dist", "hypot",
}  # fmt: skip


def _dotted(node: ast.AST) -> str:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
    return ".".join(reversed(parts))


def problems(path: Path, root: Path = ROOT) -> list[str]:
    """The CPU-dependent calls in one source file, as ``file:line: what``."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        what = None
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult):
            what = "@ (BLAS)"
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            exponent, base = node.right, node.left
            exact = isinstance(exponent, ast.Constant) and exponent.value in (2, 0.5)
            if isinstance(base, ast.UnaryOp) and isinstance(base.op, ast.USub):
                base = base.operand
            integral = isinstance(base, ast.Constant) and type(base.value) is int
            if not exact and not integral:
                what = "** (pow)"
        elif isinstance(node, ast.Attribute):
            name = _dotted(node)
            head, _, last = name.rpartition(".")
            if (
                head in ("np", "numpy") and (last in BLAS | TRANSCENDENTAL | {"linalg", "fft"})
            ) or (head == "math" and last in MATH):
                what = name
            elif last == "dot" and head not in ("np", "numpy", "numerics", ""):
                what = f"{name} (BLAS)"
        if what:
            found.append(f"{path.relative_to(root)}:{node.lineno}: {what}")
    return found


def test_no_cpu_dependent_calls_in_the_product() -> None:
    files = sorted([*(ROOT / "cli").rglob("*.py"), *(ROOT / "schemes").rglob("*.py")])
    found = [p for f in files if str(f.relative_to(ROOT)) not in EXEMPT for p in problems(f)]
    assert found == []


def test_the_check_finds_what_it_refuses(tmp_path: Path) -> None:
    sample = tmp_path / "sample.py"
    sample.write_text(
        "import math\nimport numpy as np\n"
        "a = b @ c\nd = np.linalg.solve(a, b)\ne = np.arctan2(1, 2)\nf = x ** 3\n"
        "g = math.exp(1)\nh = v.dot(w)\ni = 10.0 ** k\nj = x ** 2 + 2**k + y**0.5\n"
        "k = np.einsum('ij,ij->i', a, b)\nm = np.hypot(x, y) + math.hypot(x, y)\n"
    )
    found = sorted(problems(sample, tmp_path), key=lambda p: int(p.split(":")[1]))
    assert [p.split(": ", 1)[1] for p in found] == [
        "@ (BLAS)",
        "np.linalg",
        "np.arctan2",
        "** (pow)",
        "math.exp",
        "v.dot (BLAS)",
        "** (pow)",
        "np.einsum",
        "np.hypot",
        "math.hypot",
    ]
