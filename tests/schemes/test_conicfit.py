"""conic-fit (EXPERIMENTAL, [CJ] VI): the fit against LAPACK, circles, ellipses, guards,
hostile input, invariances, the documented comparison."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import circlesub.schemes.conicfit as cf
from circlesub.schemes import validate
from circlesub.schemes.batch import Batch
from circlesub.schemes.circlefit import fit_points
from circlesub.schemes.ends import EndCondition, Ends
from circlesub.schemes.errors import SchemeError
from circlesub.schemes.refine import refine, refine_polyline
from circlesub.schemes.registry import get_scheme, scheme_class
from circlesub.schemes.testing import assert_on_circle, circle_points, random_angles
from tests.helpers.profiles import examples

SCHEME = "conic-fit"
CENTER = np.array([3.0, -1.0])
EPS = float(np.finfo(float).eps)
#: The fit's error bound, in units of eps s1 (the singular values) and of eps s1 /
#: (s5 - s6) (the unit coefficient vector): a backward error E moves them by at most
#: |E| and about |E| / (s5 - s6) (Weyl; Wedin), and Householder QR and plane rotations,
#: as LAPACK's SVD, have |E| within about m n eps |A| for the m x n = 8 x 6 rows
#: [Higham, Accuracy and Stability of Numerical Algorithms, 19.3]: one m n for each of
#: two methods compared.
FIT_K = 2 * 8 * 6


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


def jolted(monkeypatch, run):
    """``run()``, and ``run()`` again with every window the scheme fits moved first by
    the fit's backward error (``FIT_K eps``, relative, random signs): how far the
    second result lies from the first is what the fit's rounding can do to it (within
    a small factor: the worst direction is not known)."""
    out = run()
    fit = cf.fit_conics
    rng = np.random.default_rng(0)

    def moved(*window):
        return fit(*(v * (1 + FIT_K * EPS * rng.choice((-1.0, 1.0), v.shape)) for v in window))

    with monkeypatch.context() as m:
        m.setattr(cf, "fit_conics", moved)
        return out, run()


# ---------------------------------------------------------------------- the fit itself


def windows(kind: str, rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """``n`` windows of four points with unit normals, by component (4, n), centred,
    scaled to unit size and turned so that the chord of points 1 and 2 runs along
    ``+x``, as the scheme fits them."""
    t = np.sort(rng.uniform(-1, 1, (n, 4)), axis=1)
    if kind == "random":
        p, nr = rng.normal(size=(n, 4, 2)), rng.normal(size=(n, 4, 2))
    elif kind in ("fine arcs", "exact arcs"):
        h = 10.0 ** rng.uniform(-6, 0, (n, 1))
        p = np.stack((np.sin(t * h), 1 - np.cos(t * h)), axis=-1) / h[..., None]
        nr = np.stack((-np.sin(t * h), np.cos(t * h)), axis=-1)
        if kind == "fine arcs":  # noisy normals
            nr += rng.normal(0, 1e-3, nr.shape) * rng.uniform(0, 1, (n, 1, 1))
    elif kind == "ellipses":
        a = rng.uniform(1, 10, (n, 1))
        angle = t * rng.uniform(1e-4, 1.5, (n, 1))
        p = np.stack((a * np.cos(angle), np.sin(angle)), axis=-1)
        nr = np.stack((p[..., 0] / a**2, p[..., 1]), axis=-1)
    elif kind == "nearly collinear":
        p = np.stack((t, 0.3 * t + rng.normal(0, 1e-8, t.shape)), axis=-1)
        nr = np.tile([[-0.3, 1.0]], (n, 4, 1)) + rng.normal(0, 1e-8, (n, 4, 2))
    elif kind == "clusters":  # A near B, C near D
        p = rng.normal(size=(n, 2, 2)).repeat(2, axis=1) + rng.normal(0, 1e-9, (n, 4, 2))
        nr = rng.normal(size=(n, 4, 2))
    else:  # repeated: A = B, C = D
        p, nr = rng.normal(size=(n, 4, 2)), rng.normal(size=(n, 4, 2))
        p[:, 0], p[:, 3] = p[:, 1], p[:, 2]
    nr /= np.linalg.norm(nr, axis=-1, keepdims=True)
    p -= p.mean(axis=1, keepdims=True)
    p /= np.linalg.norm(p, axis=-1).max(axis=1)[:, None, None]
    chord = p[:, 2] - p[:, 1]
    cs, sn = (chord / np.linalg.norm(chord, axis=1, keepdims=True)).T
    x, y, nx, ny = p[..., 0].T, p[..., 1].T, nr[..., 0].T, nr[..., 1].T
    return cs * x + sn * y, cs * y - sn * x, cs * nx + sn * ny, cs * ny - sn * nx


def lapack_fit(x, y, nx, ny) -> tuple[np.ndarray, np.ndarray]:
    """The fit by ``np.linalg.svd`` of rows built here from their definition: ``f(p) =
    0`` and ``grad f(p) x n = 0``, ``f = a x^2 + b xy + c y^2 + d x + e y + g``,
    unknowns ``(a, b / sqrt 2, c, d, e, g)``. Returns those (6, n) and the singular
    values (6, n), largest first."""
    r2 = np.sqrt(2.0)
    one, zero = np.ones_like(x), np.zeros_like(x)
    f = np.stack((x * x, r2 * x * y, y * y, x, y, one), axis=-1)
    g = np.stack((2 * x * ny, r2 * (y * ny - x * nx), -2 * y * nx, ny, -nx, zero), axis=-1)
    rows = np.concatenate((f, g)).transpose(1, 0, 2)  # (n, 8, 6)
    _, sv, vh = np.linalg.svd(rows)
    return vh[:, -1].T, sv.T


KINDS = [
    "random",
    "fine arcs",
    "exact arcs",
    "ellipses",
    "nearly collinear",
    "clusters",
    "repeated",
]


@pytest.mark.parametrize("kind", KINDS)
def test_fit_matches_lapack(kind):
    """Singular values within FIT_K eps s1 of LAPACK's, and the coefficients within
    FIT_K eps s1 / (s5 - s6), where that bound says anything (below 0.1)."""
    x, y, nx, ny = windows(kind, np.random.default_rng(KINDS.index(kind)), 2000)
    fit = cf.fit_conics(x, y, nx, ny)
    want, sv = lapack_fit(x, y, nx, ny)
    s1 = sv[0]
    assert (np.abs(fit.sv - sv) <= FIT_K * EPS * s1).all()
    coef = fit.coef.copy()
    coef[1] /= np.sqrt(2.0)  # to (a, b / sqrt 2, c, d, e, g), the fit's unknowns
    assert np.allclose((coef * coef).sum(axis=0), 1.0, rtol=0, atol=16 * EPS)
    miss = np.minimum(np.abs(coef - want).max(axis=0), np.abs(coef + want).max(axis=0))
    bound = FIT_K * EPS * s1 / (sv[4] - sv[5])
    posed = bound < 0.1
    assert posed.mean() > 0.3
    assert (miss[posed] <= bound[posed]).all()


def test_fit_of_a_window_does_not_depend_on_the_others():
    """Each window alone, in a batch, and in a batch reversed: the same bits (every
    window sweeps until its own columns are orthogonal, so some stop before others)."""
    rng = np.random.default_rng(8)
    parts = [windows(kind, rng, 6) for kind in KINDS]
    x, y, nx, ny = (np.concatenate(c, axis=1) for c in zip(*parts, strict=True))
    together = cf.fit_conics(x, y, nx, ny)
    back = cf.fit_conics(*(v[:, ::-1].copy() for v in (x, y, nx, ny)))
    for i in range(x.shape[1]):
        alone = cf.fit_conics(*(v[:, i : i + 1].copy() for v in (x, y, nx, ny)))
        for field in ("coef", "sv"):
            mine = getattr(together, field)[:, i]
            assert mine.tobytes() == getattr(alone, field)[:, 0].tobytes()
            assert mine.tobytes() == getattr(back, field)[:, -1 - i].tobytes()


def test_fit_of_points_on_a_conic_exactly():
    """A square with its diagonal normals lies on ``x^2 + y^2 = 1/2`` exactly: the
    smallest singular value comes out 0 and its column carries no direction; the
    vector is then the one orthogonal to the other five."""
    c = np.array([[0.5, 0.5, -0.5, -0.5], [0.5, -0.5, -0.5, 0.5]])
    fit = cf.fit_conics(c[0][:, None], c[1][:, None], c[0][:, None], c[1][:, None])
    assert fit.sv[5, 0] == 0.0
    want = np.array([1.0, 0, 1, 0, 0, -0.5]) / 1.5
    got = fit.coef[:, 0] * np.sign(fit.coef[0, 0])
    np.testing.assert_allclose(got, want, rtol=0, atol=FIT_K * EPS * fit.sv[0, 0] / fit.sv[4, 0])


def test_fit_is_rotation_invariant_and_ignores_normal_signs():
    """Turned windows (points and normals) give the turned conic, flipped normals the
    same one: within twice the fit's bound (each fit within it of the exact one)."""
    x, y, nx, ny = windows("random", np.random.default_rng(9), 500)
    angle = 0.7
    cs, sn = np.cos(angle), np.sin(angle)
    turned = cf.fit_conics(
        cs * x - sn * y, sn * x + cs * y, -(cs * nx - sn * ny), -(sn * nx + cs * ny)
    )
    fit = cf.fit_conics(x, y, nx, ny)
    # f'(X) = f(R^T X) for X = R x: the quadratic form turns as R M R^T, (d, e) as R.
    a, b, c, d, e, g = turned.coef
    m = np.array([[a, b / 2], [b / 2, c]])
    r = np.array([[cs, -sn], [sn, cs]])
    back = np.einsum("ji,jkn,kl->iln", r, m, r)  # R^T M' R
    lin = np.einsum("ji,jn->in", r, np.array([d, e]))
    back = np.stack((back[0, 0], 2 * back[0, 1], back[1, 1], lin[0], lin[1], g))
    scale = np.array([1.0, 1 / np.sqrt(2.0), 1, 1, 1, 1])[:, None]
    miss = np.minimum(
        np.abs((back - fit.coef) * scale).max(axis=0),
        np.abs((back + fit.coef) * scale).max(axis=0),
    )
    bound = 2 * FIT_K * EPS * fit.sv[0] / (fit.sv[4] - fit.sv[5])
    np.testing.assert_allclose(turned.sv, fit.sv, rtol=0, atol=2 * FIT_K * EPS * fit.sv[0].max())
    assert (miss[bound < 0.1] <= bound[bound < 0.1]).all()


# ---------------------------------------------------------------- the scheme: exactness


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
def test_ellipse_reproduced_with_exact_normals(n, monkeypatch):
    rng = np.random.default_rng(n)
    p, g = ellipse(random_angles(rng, n, max_gap=2.0))
    out, moved = jolted(monkeypatch, lambda: refine_polyline(p, SCHEME, 6, closed=True, normals=g))
    # The input's own rounding, then each new point's: the fit's (the jolted run's
    # distance, twice) and the point formula's (8 eps of the coordinates, |p| <= 4, per
    # step); the implicit value moves by |grad| <= 2 times a point's distance.
    spread = np.abs(moved - out).max()
    assert ellipse_error(out) <= ellipse_error(p) + 2 * (2 * spread + 6 * 8 * EPS * 4)
    # circle-fit cannot do this
    assert ellipse_error(refine_polyline(p, "circle-fit", 6, closed=True, normals=g)) > 1e-4


def test_normals_of_new_points_are_the_conic_gradients(monkeypatch):
    p, g = ellipse(np.linspace(0, 2 * np.pi, 12, endpoint=False))
    batch = Batch(p, np.array([0, 12]), np.array([True]), g)
    out, moved = jolted(monkeypatch, lambda: refine(batch, SCHEME, 3))
    _, exact = ellipse(np.arctan2(out.points[:, 1], out.points[:, 0] / 4))
    # the gradient of the fitted conic, normalised: the fit's rounding (the jolted run's
    # distance, twice) and the normalisation's (a few eps), at each of 3 steps
    tol = 2 * np.abs(moved.normals - out.normals).max() + 3 * 8 * EPS
    np.testing.assert_allclose(out.normals, exact, rtol=0, atol=tol)


@pytest.mark.parametrize("closed", [False, True])
def test_straight_line_stays_straight(closed):
    rng = np.random.default_rng(11)
    t = np.sort(rng.uniform(0, 5, 9))
    pts = np.column_stack((t, 0.5 * t - 1))
    if closed:
        pts = np.concatenate((pts, pts[-2:0:-1]))
    out = refine_polyline(pts, SCHEME, 6, closed=closed)
    # Four collinear points fit no single conic (undetermined): every new point is the
    # circle-fit one, the chord's midpoint: the line's and the midpoints' rounding, a
    # few eps of the coordinates (|x| <= 5).
    np.testing.assert_allclose(out[:, 1], 0.5 * out[:, 0] - 1, rtol=0, atol=4 * EPS * 5)


# ------------------------------------------------------------------------- the guards


def span_points(p: np.ndarray, normals: np.ndarray, fraction: float = 0.25):
    """The new point and normal of the span 1 -> 2 of the window ``p`` (4 points) with
    ``normals``, by conic-fit, and by circle-fit."""
    q_circle, nq_circle = fit_points(p[1:2], p[2:3], normals[1:2], normals[2:3])
    window = np.arange(4)[:, None]
    q, nq = cf.conic_points(p, normals, window, q_circle, nq_circle, fraction)
    return (q, nq), (q_circle, nq_circle)


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_guard_undetermined_window():
    """Four collinear points with the line's normals: every conic containing the line
    fits (a pencil): the circle-fit point, the chord's midpoint."""
    p = np.array([[0.0, 0.0], [1.0, 0.5], [3.0, 1.5], [3.5, 1.75]])
    normals = np.tile(unit(np.array([-0.5, 1.0])), (4, 1))
    x, y, nx, ny = (np.array([v]).T for v in (p[:, 0], p[:, 1], normals[:, 0], normals[:, 1]))
    fit = cf.fit_conics(x - x.mean(), y - y.mean(), nx, ny)
    assert fit.sv[4, 0] <= cf.UNDETERMINED * fit.sv[0, 0]
    (q, nq), (qc, nqc) = span_points(p, normals)
    assert q.tobytes() == qc.tobytes() and nq.tobytes() == nqc.tobytes()


@pytest.mark.parametrize(
    ("conic", "p"),
    [
        # x^2 - y^2 = 1: the span joins the two branches, its bisector x = 0 misses both.
        ("no real root", np.array([[np.sqrt(2), 1], [1, 0], [-1, 0], [-np.sqrt(2), -1]])),
        # x^2 + y^2 / 100 = 1: the bisector meets it 10 chord halves away.
        ("root too far", np.array([[0.8, -6], [1, 0], [-1, 0], [-0.8, 6]])),
    ],
)
def test_guard_on_a_conic_that_misses_the_span(conic, p):
    """Exact points and normals of a conic whose root on the span's bisector is missing
    or beyond a chord length: the circle-fit point, although the window lies on a
    conic."""
    grad = {"no real root": p * [1, -1], "root too far": p * [1, 0.01]}[conic]
    (q, nq), (qc, nqc) = span_points(p, unit(grad))
    assert q.tobytes() == qc.tobytes() and nq.tobytes() == nqc.tobytes()


def test_guard_sagitta_band():
    """On noisy input (no window on a conic) a band of 0 leaves every span the
    circle-fit point: conic-fit's step is circle-fit's, bit for bit; an unbounded band
    takes the conic points."""
    batch = Batch.from_polylines([noisy(np.random.default_rng(s)) for s in range(3)], True)
    circle = refine(batch, "circle-fit", 1)
    none = refine(batch, get_scheme(SCHEME, sagitta_fraction=0.0), 1)
    assert none.points.tobytes() == circle.points.tobytes()
    assert none.normals.tobytes() == circle.normals.tobytes()
    every = refine(batch, get_scheme(SCHEME, sagitta_fraction=1e300), 1)
    assert np.abs(every.points - circle.points).max() > 1e-3


@pytest.mark.parametrize("fraction", [0.1, 0.25, 1.0])
def test_guard_sagitta_band_bounds_the_departure(fraction):
    """Every new point lies on its span's bisector within ``fraction`` of the circle-fit
    sagitta from the circle-fit point (noisy input: no window lies on a conic), to the
    rounding of the window's frame (a few eps of the coordinates, |p| < 3 here)."""
    batch = Batch.from_polylines([noisy(np.random.default_rng(s)) for s in range(5)], True)
    scheme = get_scheme(SCHEME, sagitta_fraction=fraction)
    cond = EndCondition(scheme.default_end)
    work = validate(batch, scheme)
    out = scheme.step(work, Ends.build(cond, cond, work.count, 2))
    circle = get_scheme("circle-fit").step(work, Ends.build(cond, cond, work.count, 2))
    a, b = work.points, np.roll(work.points, -1, axis=0)  # one closed polyline each...
    ends = np.cumsum(work.sizes) - 1
    b[ends] = work.points[work.offsets[:-1]]  # ... wrapping within its own points
    q, qc = out.points[1::2], circle.points[1::2]
    mid = 0.5 * (a + b)
    sagitta = np.linalg.norm(qc - mid, axis=1)
    depart = np.linalg.norm(q - qc, axis=1)
    assert (depart <= fraction * sagitta + 16 * EPS * 3).all()
    assert (depart > 0).any()


def test_windows_on_a_circle_need_no_fit(monkeypatch):
    """Points and normals on one circle: nearly every span takes the circle-fit point
    without a fit."""
    fitted = []
    fit = cf.fit_conics
    monkeypatch.setattr(cf, "fit_conics", lambda *w: fitted.append(w[0].shape[1]) or fit(*w))
    pts = circle_points(random_angles(np.random.default_rng(4), 300, max_gap=3.0), 2.5, CENTER)
    out = refine(Batch(pts, np.array([0, 300]), np.array([True]), radial(pts)), SCHEME, 3)
    assert_on_circle(out.points, CENTER, 2.5)
    assert sum(fitted) < 0.01 * len(out.points)


# ---------------------------------------------------------------------- hostile input


def _zigzag(n: int) -> np.ndarray:
    return np.column_stack((np.arange(n, dtype=float) % 2, np.zeros(n)))


HOSTILE = {
    "cusps": (np.array([[0.0, 0], [1, 0], [0, 0], [1, 1], [1, 1], [2, 5], [0, 0]]), False),
    "back and forth": (_zigzag(12), False),
    "collinear": (np.column_stack((np.arange(10.0), 2 * np.arange(10.0))), True),
    "repeated points": (np.repeat(np.random.default_rng(1).normal(size=(8, 2)), 2, axis=0), True),
    "clusters": (
        np.repeat(np.random.default_rng(2).normal(size=(6, 2)), 4, axis=0)
        + np.random.default_rng(3).normal(0, 1e-12, (24, 2)),
        True,
    ),
    "tiny zigzag": (np.column_stack((np.arange(30.0), 1e-7 * (-1.0) ** np.arange(30))), False),
    "1e-300": (1e-300 * np.random.default_rng(4).normal(size=(20, 2)), True),
    "1e300": (1e300 * np.random.default_rng(5).normal(size=(20, 2)), True),
    "1e-150": (1e-150 * np.random.default_rng(4).normal(size=(20, 2)), True),
    "1e150": (1e150 * np.random.default_rng(5).normal(size=(20, 2)), True),
    "mixed scales": (
        np.random.default_rng(6).normal(size=(20, 2)) * 10.0 ** np.arange(-150, 150, 15)[:, None],
        False,
    ),
}


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_hostile_input_gives_finite_points(case):
    """Through refine (scaled to unit size first): every point and normal finite, every
    input point kept (refine drops repeated points first)."""
    pts, closed = HOSTILE[case]
    out = refine(Batch.from_polylines([pts], closed), SCHEME, 3)
    assert np.isfinite(out.points).all() and np.isfinite(out.normals).all()
    kept = {tuple(p) for p in out.points.tolist()}
    assert all(tuple(p) in kept for p in pts.tolist())


@pytest.mark.parametrize("case", [c for c in sorted(HOSTILE) if "300" not in c])
def test_hostile_input_one_raw_step(case):
    """One step on the coordinates as given (no scaling to unit size; up to 1e+-150, so
    that circle-fit's normals, which square differences, stay in range): finite, the
    old points kept, and not a warning from the arithmetic."""
    pts, closed = HOSTILE[case]
    batch = Batch.from_polylines([pts], closed)
    scheme = get_scheme(SCHEME)
    cond = EndCondition(scheme.default_end)
    with np.errstate(all="raise"):
        out = scheme.step(batch, Ends.build(cond, cond, 1, 2))
    assert np.isfinite(out.points).all() and np.isfinite(out.normals).all()
    np.testing.assert_array_equal(out.points[::2], pts)


@settings(max_examples=examples(2 / 3))
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(4, 24),
    closed=st.booleans(),
    exponent=st.integers(-300, 300),
    shape=st.sampled_from(["random", "grid", "circle", "line"]),
)
def test_fuzzed_input_gives_finite_points(seed, n, closed, exponent, shape):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    p = {
        "random": rng.normal(size=(n, 2)),
        "grid": np.round(rng.normal(size=(n, 2))),  # coinciding points and cusps
        "circle": np.column_stack((np.cos(t), np.sin(t))),
        "line": np.column_stack((t, 0.3 * t)),
    }[shape] * 10.0**exponent
    out = refine(Batch.from_polylines([p], closed), SCHEME, 2)
    assert np.isfinite(out.points).all() and np.isfinite(out.normals).all()


# ------------------------------------------------------------------------ invariances


@pytest.mark.parametrize("closed", [False, True])
def test_similarity_invariance(closed, monkeypatch):
    rng = np.random.default_rng(12)
    pts = rng.normal(size=(9, 2))
    angle, scale, shift = 0.7, 3.5, np.array([10.0, -4.0])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    out, jolt = jolted(monkeypatch, lambda: refine_polyline(pts, SCHEME, 4, closed=closed))
    moved, jolt_moved = jolted(
        monkeypatch, lambda: refine_polyline(scale * pts @ rot.T + shift, SCHEME, 4, closed=closed)
    )
    # Invariant in exact arithmetic: the runs differ by the fits' rounding (each run's
    # jolted distance, twice) and the points' (8 eps of the coordinates, |p| <= 20, per
    # step; the similarity's own is within that).
    tol = 2 * scale * np.abs(jolt - out).max() + 2 * np.abs(jolt_moved - moved).max()
    tol += 4 * 8 * EPS * 20
    np.testing.assert_allclose(moved, scale * out @ rot.T + shift, rtol=0, atol=tol)


@pytest.mark.parametrize("closed", [False, True])
def test_reversing_reverses(closed, monkeypatch):
    rng = np.random.default_rng(13)
    pts = rng.normal(size=(8, 2))

    def backwards() -> np.ndarray:
        back = refine_polyline(pts[::-1], SCHEME, 4, closed=closed)[::-1]
        return np.roll(back, 1 - 2**4, axis=0) if closed else back

    out, jolt = jolted(monkeypatch, lambda: refine_polyline(pts, SCHEME, 4, closed=closed))
    back, jolt_back = jolted(monkeypatch, backwards)
    # as above (coordinates below 3 here)
    tol = 2 * np.abs(jolt - out).max() + 2 * np.abs(jolt_back - back).max() + 4 * 8 * EPS * 3
    np.testing.assert_allclose(back, out, rtol=0, atol=tol)


def test_documented_comparison():
    """The numbers in the module docstring (median over seeds 0-9 of max / RMS), to the
    three digits printed: each within half a unit of its last digit."""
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
        for value, printed in zip(got[key], want, strict=True):
            half_unit = 0.5 * 10.0 ** (np.floor(np.log10(printed)) - 2)
            assert abs(value - printed) <= half_unit, (key, value, printed)


def test_a_column_too_small_to_reflect_is_left_alone():
    """y of 1e-300 beside x of 9, given normals, closed (found by tests/cli/test_fuzz_cli.py):
    in a window scaled to unit size a Householder column's v . v is subnormal, and
    2 / (v . v) overflowed, with a RuntimeWarning on stderr and NaN rows after it (the
    suite turns warnings into errors)."""
    points = np.array([[0, 0], [9, 3e-300], [9, 3e-300], [9, 3e-300], [3, 1e-300],
                       [9, 3e-300], [0, 0]])  # fmt: skip
    normals = np.array([[0, 3], [3, 0], [3, 3], [3, 3], [3, 3], [3, 3], [3, 3]], dtype=float)
    batch = Batch.from_polylines([points], [True], [normals])  # closed, as it ends
    out = refine(batch, SCHEME, 2)
    assert np.isfinite(out.points).all()
