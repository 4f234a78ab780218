"""conic-fit (EXPERIMENTAL, [CJ] VI): circles, ellipses, guards, invariances, fuzzing."""

import numpy as np
import pytest

import circlesub.schemes.conicfit  # noqa: F401  (registers conic-fit, and circle-fit with it)
from circlesub.schemes.batch import Batch
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.refine import refine, refine_polyline
from circlesub.schemes.registry import scheme_class
from circlesub.schemes.testing import assert_on_circle, circle_points, random_angles
from reference import conic_fit_points_svd, conic_fit_svd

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


# The fast paths (issue 13: the reduced closed form, then QR + block inverse iteration)
# against the SVD algorithm as first shipped (tests/reference.py), on the same inputs.


def steps_and_noise(monkeypatch, batch: Batch, noise: bool) -> tuple[Batch, Batch, float, float]:
    """One conic-fit step by today's code and by the SVD algorithm as first shipped,
    and the latter's own rounding noise (zero unless ``noise``): the largest change of
    its new points and normals when a window's rows come in another order (the same
    least-squares problem), over the windows where the two steps differ by over 1e-13
    (the step's unit coordinates), the only ones where it can matter."""
    import circlesub.schemes.conicfit as cf

    cls = scheme_class(SCHEME)
    # The numpy path, whose fits _conic_points makes (the compiled kernel's results are
    # the same bits: test_conicfit_compiled.py).
    monkeypatch.setattr(cf, "COMPILED", None)
    today = cls._conic_points
    seen = {"points": 0.0, "normals": 0.0}

    def new_points(self, *args):
        seen["new"] = today(self, *args)
        return seen["new"]

    def svd_points(self, p, normals, window, q_circle, nq_circle):
        fraction = float(self.values["sagitta_fraction"])
        q, nq = conic_fit_points_svd(p, normals, window, q_circle, nq_circle, fraction)
        q_new, nq_new = seen["new"]
        differ = (np.abs(q_new - q).max(axis=1) > 1e-13) | (
            np.abs(nq_new - nq).max(axis=1) > 1e-13
        )
        at = np.flatnonzero(differ) if noise else np.zeros(0, dtype=int)
        for order in REORDER if len(at) else ():
            qo, nqo = conic_fit_points_svd(
                p, normals, window[at], q_circle[at], nq_circle[at], fraction, order
            )
            seen["points"] = max(seen["points"], float(np.abs(qo - q[at]).max()))
            seen["normals"] = max(seen["normals"], float(np.abs(nqo - nq[at]).max()))
        return q, nq

    with monkeypatch.context() as m:
        m.setattr(cls, "_conic_points", new_points)
        new = refine(batch, SCHEME, 1)
        m.setattr(cls, "_conic_points", svd_points)
        old = refine(batch, SCHEME, 1)
    return new, old, seen["points"], seen["normals"]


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
    "huge random": lambda rng: Batch.from_polylines([1e150 * rng.normal(size=(40, 2))], True),
    "tiny fine blob": lambda rng: Batch.from_polylines([1e-150 * blob(rng, 100)], True),
    "noisy ellipses": lambda rng: Batch.from_polylines([noisy(rng) for _ in range(3)], True),
}
#: Cases whose every window the SVD solves to rounding: there the points must agree to
#: 1e-12 outright.
REORDER = ((3, 2, 1, 0), (1, 0, 3, 2), (2, 3, 0, 1))
WELL_POSED = ("random open", "random closed", "circle", "ellipse, exact normals", "huge random")


@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_path_matches_svd(monkeypatch, case):
    """Four steps, each from the SVD reference's previous output: points within 1e-12
    of the coordinates' size, normals within 1e-12, or within 4 times the reference's
    own rounding noise (its results with the windows' points reordered, the same
    least-squares problem) where that is larger: on nearly straight or clustered
    windows the SVD itself moves points by up to 3e-9 and normals by up to 3e-6."""
    for seed in range(3):
        batch = CASES[case](np.random.default_rng(seed))
        size = np.abs(batch.points).max()
        for _ in range(4):
            new, old, point_noise, normal_noise = steps_and_noise(
                monkeypatch, batch, case not in WELL_POSED
            )
            assert np.isfinite(new.points).all() and np.isfinite(new.normals).all()
            point_tol = max(1e-12 * size, 4 * point_noise)
            np.testing.assert_allclose(new.points, old.points, rtol=0, atol=point_tol)
            normal_tol = max(1e-12, 4 * normal_noise)
            np.testing.assert_allclose(new.normals, old.normals, rtol=0, atol=normal_tol)
            batch = old


def fit_windows(kind: str, rng: np.random.Generator, n: int = 500):
    """``n`` windows of four points and unit normals, centred and scaled as the
    scheme's: random, fine arcs (curvature times size 1e-6 to 1) with noisy normals,
    collinear, nearly collinear, with repeated points."""
    t = np.sort(rng.uniform(-1, 1, (n, 4)), axis=1)
    if kind == "random":
        p, nr = rng.normal(size=(n, 4, 2)), rng.normal(size=(n, 4, 2))
    elif kind == "fine arcs":
        h = 10.0 ** rng.uniform(-6, 0, (n, 1))
        p = np.stack((np.sin(t * h), 1 - np.cos(t * h)), axis=-1) / h[..., None]
        nr = np.stack((-np.sin(t * h), np.cos(t * h)), axis=-1)
        nr += rng.normal(0, 1e-3, nr.shape) * rng.uniform(0, 1, (n, 1, 1))
    elif kind == "collinear":
        p, nr = np.stack((t, 0.3 * t), axis=-1), np.tile([[-0.3, 1.0]], (n, 4, 1))
    elif kind == "nearly collinear":
        p = np.stack((t, 0.3 * t + rng.normal(0, 1e-8, t.shape)), axis=-1)
        nr = np.tile([[-0.3, 1.0]], (n, 4, 1)) + rng.normal(0, 1e-8, (n, 4, 2))
    else:  # repeated: A = B, C = D
        p, nr = rng.normal(size=(n, 4, 2)), rng.normal(size=(n, 4, 2))
        p[:, 0], p[:, 3] = p[:, 1], p[:, 2]
    nr /= np.linalg.norm(nr, axis=-1, keepdims=True)
    p -= p.mean(axis=1, keepdims=True)
    p /= np.linalg.norm(p, axis=-1).max(axis=1)[:, None, None]
    return p, nr


@pytest.mark.parametrize(
    "kind", ["random", "fine arcs", "collinear", "nearly collinear", "repeated"]
)
@pytest.mark.parametrize("settle", [False, True])
def test_reduced_fits_bound_the_svd(kind, settle):
    """Where :func:`reduced_fits` calls its result good, the SVD's two smallest
    singular values lie in its brackets and the SVD's coefficients within ``push`` of
    its own (any sign); four exactly collinear points are never good (a pencil of
    conics fits them)."""
    import circlesub.schemes.conicfit as cf

    p, nr = fit_windows(kind, np.random.default_rng(5))
    chord = p[:, 2] - p[:, 1]
    length = np.linalg.norm(chord, axis=1)
    cs, sn = chord.T / np.where(length > 0, length, 1.0)
    components = (p[..., 0].T.copy(), p[..., 1].T.copy(), nr[..., 0].T.copy(), nr[..., 1].T.copy())
    red = cf.reduced_fits(*components, cs, sn, settle=settle)
    coef, sv = conic_fit_svd(p, nr)
    good = red.good
    if kind == "collinear":
        assert not good.any()
        return
    assert good.mean() > (0.02 if kind == "random" else 0.4)
    assert not (settle and red.late.any())
    slack = 4 * np.sqrt(6) * np.finfo(float).eps * sv[:, 0]  # the SVD's own rounding
    for low, value, high in (
        (red.s5_low, sv[:, 4], red.s5_high),
        (red.s6_low, sv[:, 5], red.s6_high),
    ):
        assert (low[good] <= value[good] + slack[good]).all()
        assert (value[good] <= high[good] + slack[good]).all()
    turn = np.where((red.coef * coef).sum(axis=1) < 0, -1.0, 1.0)
    diff = np.abs(red.coef - turn[:, None] * coef).max(axis=1)
    assert (diff[good] <= red.push[good]).all()


def counting_fits(monkeypatch) -> dict[str, int]:
    """Count the windows fitted by the reduced closed form (first pass), by QR and
    inverse iteration, and by the SVD: on the numpy path (the compiled kernel's own
    count is in test_conicfit_compiled.py)."""
    import circlesub.schemes.conicfit as cf

    monkeypatch.setattr(cf, "COMPILED", None)
    counts = {"reduced": 0, "fast": 0, "svd": 0}
    reduced, fast, svd = cf.reduced_fits, cf.fast_fits, cf.fit_conics

    def counting_reduced(x, y, nx, ny, cs, sn, settle=True, **kw):
        counts["reduced"] += 0 if settle else x.shape[1]
        return reduced(x, y, nx, ny, cs, sn, settle=settle, **kw)

    def counting_fast(x, y, nx, ny):
        counts["fast"] += x.shape[1]
        return fast(x, y, nx, ny)

    def counting_svd(points, normals):
        counts["svd"] += len(points)
        return svd(points, normals)

    monkeypatch.setattr(cf, "reduced_fits", counting_reduced)
    monkeypatch.setattr(cf, "fast_fits", counting_fast)
    monkeypatch.setattr(cf, "fit_conics", counting_svd)
    return counts


def test_windows_on_a_circle_need_no_fit(monkeypatch):
    counts = counting_fits(monkeypatch)
    pts = circle_points(random_angles(np.random.default_rng(4), 300, max_gap=3.0), 2.5, CENTER)
    out = refine_polyline(pts, SCHEME, 3, closed=True, normals=radial(pts))
    assert_on_circle(out, CENTER, 2.5)
    assert sum(counts.values()) < 0.01 * len(out)


@pytest.mark.parametrize(
    "batch",
    [
        Batch.from_polylines([blob(np.random.default_rng(4), 2000)], True),
        Batch.from_polylines([noisy(np.random.default_rng(s)) for s in range(10)], True),
    ],
    ids=["fine blob", "noisy ellipses"],
)
def test_fast_path_serves_most_windows(monkeypatch, batch):
    """The reduced closed form serves most windows of smooth or moderately noisy
    curves (measured: QR 0.8% and 3.4% of them, the general SVD 0.2% and 1.3%)."""
    counts = counting_fits(monkeypatch)
    refine(batch, SCHEME, 4)
    assert counts["reduced"] > 3000
    assert counts["fast"] < 0.1 * counts["reduced"]
    assert counts["svd"] < 0.03 * counts["reduced"]
