"""conic-fit (EXPERIMENTAL, [CJ] VI): circles, ellipses, guards, invariances, fuzzing."""

import numpy as np
import pytest

import circlesub.schemes.conicfit  # noqa: F401  (registers conic-fit, and circle-fit with it)
from circlesub.schemes.batch import Batch
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.refine import refine, refine_polyline
from circlesub.schemes.registry import scheme_class
from circlesub.schemes.testing import assert_on_circle, circle_points, random_angles
from reference import conic_fit_points_svd

SCHEME = "conic-fit"
CENTER = np.array([3.0, -1.0])


def radial(pts: np.ndarray, center: np.ndarray = CENTER) -> np.ndarray:
    d = pts - center
    return d / np.linalg.norm(d, axis=1)[:, None]


def ellipse(angles: np.ndarray, a: float = 4.0, b: float = 1.0):
    p = np.column_stack((a * np.cos(angles), b * np.sin(angles)))
    g = np.column_stack((p[:, 0] / a**2, p[:, 1] / b**2))
    return p, g / np.linalg.norm(g, axis=1)[:, None]


def ellipse_error(p: np.ndarray, a: float = 4.0, b: float = 1.0) -> float:
    return float(np.abs((p[:, 0] / a) ** 2 + (p[:, 1] / b) ** 2 - 1).max())


def curvature_roughness(p: np.ndarray) -> tuple[float, float]:
    """Max and RMS of the second differences of discrete curvature (closed)."""
    a = p - np.roll(p, 1, axis=0)
    b = np.roll(p, -1, axis=0) - p
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    k = 2 * cross / (np.hypot(*a.T) * np.hypot(*b.T) * np.hypot(*(a + b).T))
    d2 = np.roll(k, -1) - 2 * k + np.roll(k, 1)
    return float(np.abs(d2).max()), float(np.sqrt(np.mean(d2**2)))


def blob(rng: np.random.Generator, n: int = 14) -> np.ndarray:
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = 1 + sum(rng.normal(0, 0.15 / k) * np.cos(k * t + rng.uniform(0, 6.3)) for k in range(2, 5))
    return np.column_stack((r * np.cos(t), r * np.sin(t)))


def noisy(rng: np.random.Generator, n: int = 24) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack((2 * np.cos(t), np.sin(t))) + rng.normal(0, 0.03, (n, 2))


def test_listed_as_experimental():
    cls = scheme_class(SCHEME)
    assert cls.experimental and cls.description.startswith("EXPERIMENTAL:")
    with pytest.raises(SchemeError, match="2D"):
        refine_polyline(np.eye(3), SCHEME, 1)
    with pytest.raises(SchemeError, match="constant-curvature"):
        refine_polyline(np.eye(2), SCHEME, 1, end="not-a-knot")


@pytest.mark.parametrize("n", [3, 4, 7, 30, 1000])
@pytest.mark.parametrize("normals", ["estimated", "inward", "outward"])
def test_closed_circle_uneven_spacing(n, normals):
    rng = np.random.default_rng(n)
    pts = circle_points(random_angles(rng, n, max_gap=3.0), 2.5, CENTER)
    given = {"estimated": None, "inward": -radial(pts), "outward": radial(pts)}[normals]
    depth = 8 if n < 100 or normals == "estimated" else 5
    out = refine_polyline(pts, SCHEME, depth, closed=True, normals=given)
    assert len(out) == n * 2**depth
    assert_on_circle(out, CENTER, 2.5)


@pytest.mark.parametrize("n", [3, 4, 9, 200])
@pytest.mark.parametrize("normals", ["estimated", "inward", "outward"])
def test_open_arc_constant_curvature(n, normals):
    rng = np.random.default_rng(100 + n)
    c = np.array([0.5, 0.25])
    pts = circle_points(random_angles(rng, n, span=5.0), 3.0, c)
    given = {"estimated": None, "inward": -radial(pts, c), "outward": radial(pts, c)}[normals]
    depth = 8 if n < 100 else 5
    out = refine_polyline(pts, SCHEME, depth, normals=given)
    assert len(out) == (n - 1) * 2**depth + 1
    assert_on_circle(out, c, 3.0)


@pytest.mark.parametrize("n", [6, 16, 64])
def test_ellipse_reproduced_with_exact_normals(n):
    rng = np.random.default_rng(n)
    p, g = ellipse(random_angles(rng, n, max_gap=2.0))
    out = refine_polyline(p, SCHEME, 6, closed=True, normals=g)
    assert ellipse_error(out) < 1e-13
    # circle-fit cannot do this
    assert ellipse_error(refine_polyline(p, "circle-fit", 6, closed=True, normals=g)) > 1e-4


def test_normals_of_new_points_are_the_conic_gradients():
    p, g = ellipse(np.linspace(0, 2 * np.pi, 12, endpoint=False))
    out = refine(Batch(p, np.array([0, 12]), np.array([True]), g), SCHEME, 3)
    _, exact = ellipse(np.arctan2(out.points[:, 1], out.points[:, 0] / 4))
    np.testing.assert_allclose(out.normals, exact, atol=1e-13)


@pytest.mark.parametrize("closed", [False, True])
def test_straight_line_stays_straight(closed):
    rng = np.random.default_rng(11)
    t = np.sort(rng.uniform(0, 5, 9))
    pts = np.column_stack((t, 0.5 * t - 1))
    if closed:
        pts = np.concatenate((pts, pts[-2:0:-1]))
    out = refine_polyline(pts, SCHEME, 6, closed=closed)
    np.testing.assert_allclose(out[:, 1], 0.5 * out[:, 0] - 1, atol=1e-14)


@pytest.mark.parametrize("closed", [False, True])
def test_similarity_invariance(closed):
    rng = np.random.default_rng(12)
    pts = rng.normal(size=(9, 2))
    angle, scale, shift = 0.7, 3.5, np.array([10.0, -4.0])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    out = refine_polyline(pts, SCHEME, 4, closed=closed)
    moved = refine_polyline(scale * pts @ rot.T + shift, SCHEME, 4, closed=closed)
    np.testing.assert_allclose(moved, scale * out @ rot.T + shift, atol=1e-11)


@pytest.mark.parametrize("closed", [False, True])
def test_reversing_reverses(closed):
    rng = np.random.default_rng(13)
    pts = rng.normal(size=(8, 2))
    out = refine_polyline(pts, SCHEME, 4, closed=closed)
    back = refine_polyline(pts[::-1], SCHEME, 4, closed=closed)[::-1]
    if closed:
        back = np.roll(back, 1 - 2**4, axis=0)
    np.testing.assert_allclose(back, out, atol=1e-12)


def test_documented_comparison():
    """The numbers in the module docstring (median over seeds 0-9 of max / RMS)."""
    got = {}
    for name in ("circle-fit", SCHEME):
        for shape in (blob, noisy):
            rows = np.array(
                [
                    curvature_roughness(
                        refine_polyline(shape(np.random.default_rng(s)), name, 5, closed=True)
                    )
                    for s in range(10)
                ]
            )
            got[name, shape.__name__] = (*np.median(rows, axis=0), rows[:, 0].max())
    documented = {
        ("circle-fit", "blob"): (1.62, 0.269, 3.66),
        ("circle-fit", "noisy"): (4.88, 0.690, 8.18),
        (SCHEME, "blob"): (4.39, 0.746, 22.7),
        (SCHEME, "noisy"): (12.7, 1.52, 22.6),
    }
    for key, want in documented.items():
        np.testing.assert_allclose(got[key], want, rtol=0.01, err_msg=str(key))


# The fast path (QR + block inverse iteration, issue 13) against the SVD algorithm as
# first shipped (tests/reference.py), on the same step inputs.


def reference_step(monkeypatch, batch: Batch, order: tuple[int, ...] | None = None) -> Batch:
    """One conic-fit step by the SVD algorithm as first shipped (``order``: of the
    window's rows, see ``conic_fit_svd``)."""

    def svd_points(self, p, normals, window, q_circle, nq_circle):
        fraction = float(self.values["sagitta_fraction"])
        return conic_fit_points_svd(p, normals, window, q_circle, nq_circle, fraction, order)

    with monkeypatch.context() as m:
        m.setattr(scheme_class(SCHEME), "_conic_points", svd_points)
        return refine(batch, SCHEME, 1)


def straight_ish(rng: np.random.Generator, n: int, wiggle: float) -> np.ndarray:
    t = np.sort(rng.uniform(0, 5, n))
    return np.column_stack((t, 0.5 * t - 1)) + rng.normal(0, wiggle, (n, 2))


def exact_ellipse(rng: np.random.Generator) -> Batch:
    p, g = ellipse(random_angles(rng, 16, max_gap=2.0))
    return Batch(p, np.array([0, 16]), np.array([True]), g)


CASES = {
    "random open": lambda rng: Batch.from_polylines([rng.normal(size=(40, 2))], False),
    "random closed": lambda rng: Batch.from_polylines([rng.normal(size=(40, 2))], True),
    "circle": lambda rng: Batch.from_polylines(
        [circle_points(random_angles(rng, 30, max_gap=3.0), 2.5, CENTER)], True
    ),
    "ellipse, exact normals": exact_ellipse,
    "fine smooth blob": lambda rng: Batch.from_polylines([blob(rng, 400)], True),
    "nearly straight 1e-9": lambda rng: Batch.from_polylines([straight_ish(rng, 30, 1e-9)], False),
    "nearly straight 1e-5": lambda rng: Batch.from_polylines([straight_ish(rng, 30, 1e-5)], True),
    "exactly straight": lambda rng: Batch.from_polylines([straight_ish(rng, 30, 0.0)], False),
    "tiny zigzag": lambda rng: Batch.from_polylines(
        [np.column_stack((np.arange(30.0), 1e-7 * (-1.0) ** np.arange(30)))], False
    ),
    "clusters": lambda rng: Batch.from_polylines(
        [np.repeat(rng.normal(size=(8, 2)), 4, axis=0) + rng.normal(0, 1e-9, (32, 2))], True
    ),
}
#: Cases whose every window the SVD solves to rounding: there the points must agree to
#: 1e-12 outright.
REORDER = ((3, 2, 1, 0), (1, 0, 3, 2), (2, 3, 0, 1))
WELL_POSED = ("random open", "random closed", "circle", "ellipse, exact normals")


@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_path_matches_svd(monkeypatch, case):
    """Four steps, each from the SVD reference's previous output: points within 1e-12
    of the coordinates' size, normals within 1e-12, or within 4 times the reference's
    own rounding noise (its results with the windows' points reordered, the same
    least-squares problem) where that is larger: on nearly straight or clustered
    windows the SVD itself moves points by up to 3e-9 and normals by up to 8e-7."""
    for seed in range(3):
        batch = CASES[case](np.random.default_rng(seed))
        size = np.abs(batch.points).max()
        for _ in range(4):
            new = refine(batch, SCHEME, 1)
            old = reference_step(monkeypatch, batch)
            noise = [reference_step(monkeypatch, batch, order) for order in REORDER]
            assert np.isfinite(new.points).all() and np.isfinite(new.normals).all()
            point_floor = 4 * max(np.abs(n.points - old.points).max() for n in noise)
            normal_floor = 4 * max(np.abs(n.normals - old.normals).max() for n in noise)
            if case in WELL_POSED:
                point_floor = normal_floor = 0.0
            point_tol = max(1e-12 * size, point_floor)
            np.testing.assert_allclose(new.points, old.points, rtol=0, atol=point_tol)
            normal_tol = max(1e-12, normal_floor)
            np.testing.assert_allclose(new.normals, old.normals, rtol=0, atol=normal_tol)
            batch = old


def counting_fits(monkeypatch) -> dict[str, int]:
    """Count the windows fitted by the fast path and by the SVD."""
    import circlesub.schemes.conicfit as cf

    counts = {"fast": 0, "svd": 0}
    fast, svd = cf.fast_fits, cf.fit_conics

    def counting_fast(x, y, nx, ny):
        counts["fast"] += x.shape[1]
        return fast(x, y, nx, ny)

    def counting_svd(points, normals):
        counts["svd"] += len(points)
        return svd(points, normals)

    monkeypatch.setattr(cf, "fast_fits", counting_fast)
    monkeypatch.setattr(cf, "fit_conics", counting_svd)
    return counts


def test_windows_on_a_circle_need_no_fit(monkeypatch):
    counts = counting_fits(monkeypatch)
    pts = circle_points(random_angles(np.random.default_rng(4), 300, max_gap=3.0), 2.5, CENTER)
    out = refine_polyline(pts, SCHEME, 3, closed=True, normals=radial(pts))
    assert_on_circle(out, CENTER, 2.5)
    assert counts["fast"] + counts["svd"] < 0.01 * len(out)


@pytest.mark.parametrize(
    "batch",
    [
        Batch.from_polylines([blob(np.random.default_rng(4), 2000)], True),
        Batch.from_polylines([noisy(np.random.default_rng(s)) for s in range(10)], True),
    ],
    ids=["fine blob", "noisy ellipses"],
)
def test_fast_path_serves_most_windows(monkeypatch, batch):
    """The general SVD runs only where the fast path cannot vouch: a few percent of the
    windows of smooth or moderately noisy curves (on pure noise, most windows)."""
    counts = counting_fits(monkeypatch)
    refine(batch, SCHEME, 4)
    assert counts["fast"] > 1000
    assert counts["svd"] < 0.1 * counts["fast"]
