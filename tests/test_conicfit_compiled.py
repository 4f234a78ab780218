"""conic-fit's optional compiled kernel (schemes/_conicfit.c): built by the install, and
bit for bit the numpy path's results (issue 13)."""

import importlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import circlesub.schemes.conicfit as cf
from circlesub.schemes import validate
from circlesub.schemes.batch import Batch
from circlesub.schemes.ends import EndCondition, Ends
from circlesub.schemes.refine import scale_to_unit
from circlesub.schemes.registry import get_scheme
from circlesub.schemes.testing import circle_points, random_angles

ROOT = Path(__file__).resolve().parent.parent
#: Set where the machine has no C compiler: the install then leaves the kernel out.
NO_COMPILER = "CIRCLESUB_NO_COMPILER"


def _kernel():
    try:
        return importlib.import_module("circlesub.schemes._conicfit")
    except ImportError:
        return None


KERNEL = _kernel()
needs_kernel = pytest.mark.skipif(
    KERNEL is None,
    reason="circlesub.schemes._conicfit is not built (no C compiler at install): "
    "only the numpy path exists",
)


def test_the_install_built_the_kernel():
    """``make test``'s ``pip install -e`` compiles schemes/_conicfit.c (optional in
    pyproject, so that an install without a compiler still succeeds)."""
    if os.environ.get(NO_COMPILER):
        pytest.skip(f"{NO_COMPILER} is set: no C compiler on this machine")
    assert KERNEL is not None, "schemes/_conicfit.c was not built by the install"
    if os.environ.get(cf.NO_COMPILED, "") in ("", "0"):
        assert cf.COMPILED is KERNEL
    else:
        assert cf.COMPILED is None


def test_the_switch_forces_the_numpy_path():
    code = "import circlesub.schemes.conicfit as cf; print(cf.COMPILED is None)"
    env = {**os.environ, cf.NO_COMPILED: "1"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "True"


def _step(batch: Batch, kernel, raw: bool = False) -> Batch:
    """One conic-fit step (on the batch scaled to unit size, as refine runs it, unless
    ``raw``), by ``kernel`` or (None) the numpy path."""
    scheme = get_scheme("conic-fit")
    cond = EndCondition(scheme.default_end)
    ends = Ends.build(cond, cond, batch.count, batch.dim)
    if not raw:
        batch, ends, _ = scale_to_unit(validate(batch, scheme), ends)
    saved = cf.COMPILED
    cf.COMPILED = kernel
    try:
        return scheme.step(batch, ends)
    finally:
        cf.COMPILED = saved


def assert_identical(batch: Batch, steps: int = 3, raw: bool = False) -> None:
    """Both paths, ``steps`` steps, each from the numpy path's previous output: every
    point and normal bit for bit the same."""
    for _ in range(steps):
        fast = _step(batch, KERNEL, raw)
        slow = _step(batch, None, raw)
        for mine, theirs in ((fast.points, slow.points), (fast.normals, slow.normals)):
            assert mine.shape == theirs.shape
            assert mine.tobytes() == theirs.tobytes()
        assert np.array_equal(fast.offsets, slow.offsets)
        batch = Batch(slow.points, slow.offsets, slow.closed, None)


def _straight(rng, n, wiggle):
    t = np.sort(rng.uniform(0, 5, n))
    return np.column_stack((t, 0.5 * t - 1)) + rng.normal(0, wiggle, (n, 2))


def _blob(rng, n):
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = 1 + 0.2 * np.sin(3 * t) + 0.1 * np.cos(5 * t + rng.uniform(0, 6))
    return np.column_stack((r * np.cos(t), r * np.sin(t)))


def _ellipse(rng):
    t = random_angles(rng, 16, max_gap=2.0)
    p = np.column_stack((4 * np.cos(t), np.sin(t)))
    g = np.column_stack((p[:, 0] / 16, p[:, 1]))
    return Batch(p, np.array([0, 16]), np.array([True]), g / np.linalg.norm(g, axis=1)[:, None])


def _strokes(rng, m, k, noise):
    t = np.linspace(0, 1, k)
    base = np.column_stack((t * 10, np.sin(3 * t)))
    return [base + rng.normal(0, noise, (k, 2)) + rng.normal(0, 5, (1, 2)) for _ in range(m)]


CASES = {
    "circle": lambda rng: Batch.from_polylines(
        [circle_points(random_angles(rng, 40, max_gap=3.0), 2.5, np.array([3.0, -1.0]))], True
    ),
    "noisy circle": lambda rng: Batch.from_polylines(
        [
            circle_points(random_angles(rng, 40, max_gap=3.0), 2.5, np.zeros(2))
            + rng.normal(0, 1e-6, (40, 2))
        ],
        True,
    ),
    "ellipse, exact normals": _ellipse,
    "fine blob": lambda rng: Batch.from_polylines([_blob(rng, 3000)], True),
    "noisy strokes": lambda rng: Batch.from_polylines(_strokes(rng, 200, 16, 0.05), False),
    "rough strokes": lambda rng: Batch.from_polylines(_strokes(rng, 50, 16, 1.0), False),
    "random walk": lambda rng: Batch.from_polylines(
        [np.cumsum(rng.normal(size=(60, 2)), axis=0)], False
    ),
    "random closed": lambda rng: Batch.from_polylines([rng.normal(size=(40, 2))], True),
    "nearly straight 1e-9": lambda rng: Batch.from_polylines([_straight(rng, 30, 1e-9)], False),
    "nearly straight 1e-5": lambda rng: Batch.from_polylines([_straight(rng, 30, 1e-5)], True),
    "exactly straight": lambda rng: Batch.from_polylines([_straight(rng, 30, 0.0)], False),
    "tiny zigzag": lambda rng: Batch.from_polylines(
        [np.column_stack((np.arange(30.0), 1e-7 * (-1.0) ** np.arange(30)))], False
    ),
    "clusters": lambda rng: Batch.from_polylines(
        [np.repeat(rng.normal(size=(8, 2)), 4, axis=0) + rng.normal(0, 1e-9, (32, 2))], True
    ),
    "repeated points": lambda rng: Batch.from_polylines(
        [np.repeat(rng.normal(size=(10, 2)), 2, axis=0)], False
    ),
    "one window": lambda rng: Batch.from_polylines([rng.normal(size=(4, 2))], False),
    "many four-point polylines": lambda rng: Batch.from_polylines(
        [rng.normal(size=(4, 2)) for _ in range(300)], False
    ),
    "mixed open and closed": lambda rng: Batch(
        *(lambda ps: (np.concatenate(ps), np.cumsum([0] + [len(p) for p in ps])))(
            [_blob(rng, 20), rng.normal(size=(7, 2)), _straight(rng, 12, 1e-3)]
        ),
        np.array([True, False, True]),
    ),
    "huge": lambda rng: Batch.from_polylines([1e150 * rng.normal(size=(40, 2))], True),
    "tiny": lambda rng: Batch.from_polylines([1e-150 * _blob(rng, 100)], True),
}


@needs_kernel
@pytest.mark.parametrize("case", sorted(CASES))
def test_kernel_matches_numpy_bit_for_bit(case):
    for seed in range(3):
        assert_identical(CASES[case](np.random.default_rng(seed)))


@needs_kernel
@pytest.mark.parametrize("scale", [1e-150, 1e-20, 1.0, 1e20, 1e150])
def test_kernel_matches_numpy_unscaled(scale):
    """On coordinates as given (no scaling to unit size first): huge and tiny ones."""
    rng = np.random.default_rng(7)
    batch = Batch.from_polylines([scale * _blob(rng, 50), scale * rng.normal(size=(9, 2))], True)
    assert_identical(batch, steps=2, raw=True)


@needs_kernel
def test_kernel_matches_numpy_over_chunks():
    """More windows than one kernel call takes, and more than one numpy block."""
    rng = np.random.default_rng(3)
    n = cf.BLOCK + cf.KERNEL_CHUNK + 17
    noisy = _blob(rng, n) + rng.normal(0, 1e-4, (n, 2))
    assert_identical(Batch.from_polylines([noisy], True), steps=1)


@needs_kernel
def test_kernel_leaves_few_windows_to_numpy(monkeypatch):
    """The kernel vouches for most windows itself (the rest go to the QR / SVD path)."""
    seen = {"windows": 0, "fallback": 0}
    qr_rest, compiled = cf._qr_rest, cf._compiled_points

    def counting_qr(*args):
        seen["fallback"] += len(args[-1])
        return qr_rest(*args)

    def counting(kernel, p, normals, window, fraction):
        seen["windows"] += len(window)
        return compiled(kernel, p, normals, window, fraction)

    monkeypatch.setattr(cf, "_qr_rest", counting_qr)
    monkeypatch.setattr(cf, "_compiled_points", counting)
    rng = np.random.default_rng(1)
    _step(Batch.from_polylines(_strokes(rng, 500, 16, 0.05), False), KERNEL)
    assert seen["windows"] == 500 * 15  # every span: 13 inner, 2 end spans
    assert 0 < seen["fallback"] < 0.1 * 500 * 13


@needs_kernel
@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(4, 30),
    closed=st.booleans(),
    noise=st.sampled_from([0.0, 1e-12, 1e-8, 1e-4, 1e-2, 1.0]),
    shape=st.sampled_from(["circle", "line", "random", "ellipse"]),
)
def test_kernel_matches_numpy_fuzzed(seed, n, closed, noise, shape):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    if shape == "circle":
        p = np.column_stack((np.cos(t), np.sin(t)))
    elif shape == "line":
        p = np.column_stack((t, 0.3 * t))
    elif shape == "ellipse":
        p = np.column_stack((3 * np.cos(t), np.sin(t)))
    else:
        p = rng.normal(size=(n, 2))
    p = p + rng.normal(0, noise, p.shape) if noise else p
    assert_identical(Batch.from_polylines([p], closed), steps=2)


def _cli(tmp_path: Path, name: str, env: dict[str, str]) -> tuple[bytes, bytes]:
    out, curv = tmp_path / f"{name}.svg", tmp_path / f"{name}.csv"
    exe = str(Path(sys.executable).with_name("circlesub"))
    fixture = ROOT / "fixtures" / "scheme-conic-fit"
    subprocess.run(
        [exe, "refine", str(fixture / "input.csv"), "-c", str(fixture / "config.yaml"),
         "-o", str(out), "--curvature", str(curv)],
        env=env, check=True, capture_output=True,
    )  # fmt: skip
    return out.read_bytes(), curv.read_bytes()


@needs_kernel
def test_cli_outputs_are_the_same_bytes(tmp_path):
    plain = {k: v for k, v in os.environ.items() if k != cf.NO_COMPILED}
    compiled = _cli(tmp_path, "compiled", plain)
    numpy_path = _cli(tmp_path, "numpy", {**plain, cf.NO_COMPILED: "1"})
    assert compiled == numpy_path
    assert len(compiled[0]) > 1000


def _tangent_normals_cases(rng) -> dict[str, Batch]:
    """Adversarial polylines for circle-fit's estimated normals: cusps, repeated and
    coinciding points, one- and two-point polylines, edges whose squares underflow."""
    cusp = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [2.0, 5.0]])
    grid = [np.round(rng.normal(size=(k, 2))) for k in rng.integers(1, 9, 400)]
    scales = [rng.normal(size=(k, 2)) * 10.0 ** rng.integers(-300, 150) for k in range(1, 9)]
    return {
        "cusps and repeats": Batch.from_polylines([cusp, cusp[::-1], cusp[:2], cusp[:1]], False),
        "closed cusps": Batch.from_polylines([cusp, cusp[:3], cusp[:2], cusp[:1]], True),
        "integer grid": Batch.from_polylines(grid, list(rng.integers(0, 2, len(grid)) == 1)),
        "all scales": Batch.from_polylines(scales, [k % 2 == 0 for k in range(len(scales))]),
        "underflowing edges": Batch.from_polylines(
            [1e-200 * rng.normal(size=(9, 2)), 1e-160 * _blob(rng, 30)], [False, True]
        ),
        "single point": Batch.from_polylines([np.array([[3.0, 4.0]])], False),
        "strokes": Batch.from_polylines(_strokes(rng, 100, 16, 0.05), False),
    }


@needs_kernel
@pytest.mark.parametrize("case", sorted(_tangent_normals_cases(np.random.default_rng(0))))
def test_kernel_tangent_normals_match_numpy_bit_for_bit(case):
    from circlesub.schemes.circlefit import tangent_normals

    for seed in range(3):
        batch = _tangent_normals_cases(np.random.default_rng(seed))[case]
        mine, theirs = cf._compiled_tangent_normals(KERNEL, batch), tangent_normals(batch)
        assert mine.tobytes() == theirs.tobytes()
        assert np.isfinite(theirs).all()


@needs_kernel
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_kernel_tangent_normals_match_numpy_on_non_finite(bad):
    """Not finite inputs (refused before any scheme runs) still give numpy's bits."""
    from circlesub.schemes.circlefit import tangent_normals

    p = np.random.default_rng(5).normal(size=(12, 2))
    p[[3, 8], [0, 1]] = bad
    batch = Batch.from_polylines([p[:7], p[7:]], [False, True])
    with np.errstate(all="ignore"):
        theirs = tangent_normals(batch)
    assert cf._compiled_tangent_normals(KERNEL, batch).tobytes() == theirs.tobytes()


@needs_kernel
@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    sizes=st.lists(st.integers(1, 12), min_size=1, max_size=8),
    closed=st.lists(st.booleans(), min_size=8, max_size=8),
    exponent=st.integers(-300, 300),
    grid=st.booleans(),
)
def test_kernel_tangent_normals_fuzzed(seed, sizes, closed, exponent, grid):
    from circlesub.schemes.circlefit import tangent_normals

    rng = np.random.default_rng(seed)
    lines = [rng.normal(size=(k, 2)) for k in sizes]
    if grid:  # coinciding points and cusps
        lines = [np.round(line) for line in lines]
    lines = [line * 10.0**exponent for line in lines]
    batch = Batch.from_polylines(lines, closed[: len(lines)])
    with np.errstate(all="ignore"):
        theirs = tangent_normals(batch)
    assert cf._compiled_tangent_normals(KERNEL, batch).tobytes() == theirs.tobytes()


@needs_kernel
def test_kernel_tangent_normals_refuses_bad_offsets():
    p = np.zeros((5, 2))
    out = np.empty_like(p)
    closed = np.zeros(2, dtype=bool)
    with pytest.raises(ValueError, match="offsets"):
        KERNEL.tangent_normals(p, 5, np.array([0, 3, 4], dtype=np.int64), closed, 2, out)
    with pytest.raises(ValueError, match="offsets"):
        KERNEL.tangent_normals(p, 5, np.array([0, 4, 3], dtype=np.int64), closed, 2, out)
    with pytest.raises(ValueError, match="out"):
        KERNEL.tangent_normals(p, 5, np.array([0, 2, 5], dtype=np.int64), closed, 2, out[:4])


@needs_kernel
@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    sizes=st.lists(st.integers(1, 12), min_size=1, max_size=10),
    closed=st.lists(st.booleans(), min_size=10, max_size=10),
)
def test_kernel_interleave_matches_numpy(seed, sizes, closed):
    """The kernel's interleave: Topology.interleave's bytes (NaN payloads and -0 kept)."""
    rng = np.random.default_rng(seed)
    batch = Batch.from_polylines([rng.normal(size=(k, 2)) for k in sizes], closed[: len(sizes)])
    topo = batch.topology
    new = rng.normal(size=(len(topo.span_b), 2))
    new[::3] = -0.0
    new[1::5] = np.frombuffer(np.uint64(0x7FF8DEADBEEF0001).tobytes(), dtype=float)[0]
    normals = rng.normal(size=batch.points.shape)
    mine = cf._compiled_interleave(KERNEL, batch, (batch.points, new), (normals, new[::-1]))
    for got, (old, fresh) in zip(mine, ((batch.points, new), (normals, new[::-1])), strict=True):
        theirs, offsets = topo.interleave(old, fresh)
        assert got.tobytes() == theirs.tobytes()
        assert np.array_equal(offsets, 2 * batch.offsets - topo.open_cum)


@needs_kernel
def test_kernel_interleave_refuses_a_wrong_span_count():
    batch = Batch.from_polylines([np.zeros((4, 2)), np.zeros((3, 2))], [False, True])
    with pytest.raises(ValueError, match="span"):
        cf._compiled_interleave(KERNEL, batch, (batch.points, np.zeros((7, 2))))
