/* Optional compiled kernel of conic-fit (issue 13): conicfit.py's numpy path for the
 * windows that need a fit, fused into one loop per window.
 *
 * Every line mirrors an expression of schemes/conicfit.py in its evaluation order
 * (IEEE +, -, *, /, sqrt are correctly rounded in both; built with -ffp-contract=off,
 * no FMA), so that the results are bit-identical to the numpy path's: _Window.build
 * (fitted_only), reduced_fits (_closed_form, _finish, _assemble, _resettled,
 * _lambda_steps, _chord_to_window), _spectral_guards, _place, _vouch and
 * _rejected_beyond_doubt. The one step numpy computes with its own (SIMD) arccos and
 * cos, the trigonometric eigenvalue's angle, is left to the caller between the two
 * calls: prepare() fills a state table and (det, spread); finish() continues from
 * cos(arccos(half) / 3). Windows whose result the reduced fit cannot vouch for are
 * flagged for the numpy QR / SVD fallback. tangent_normals() is circlefit.tangent_normals
 * (the estimated normals before the end conditions) and interleave() Topology.interleave
 * of 2-vectors, one pass over the points each, the same bits. Plain CPython C API and
 * buffer protocol.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#define EPS 0x1p-52
#define ROOT2 1.4142135623730951
#define SQRT6 2.449489742783178
#define UNDETERMINED 1e-13
#define CONSISTENT 1e-6
#define ON_CIRCLE 1e-9
#define TINY_CHORD 1e-150
#define TINY 1e-150
#define MARGIN 1e-9
#define AGREE_NORMAL 1e-12
#define NOISE 16.0
#define SHAKE 1e-13
#define STEADY 1e-11
#define OPPOSITE 1e-12

/* Status per window. */
#define SKIP 0    /* on a circle or of coinciding points: the circle-fit point stays */
#define DONE 1    /* vouched for: the point and normal are written where taken */
#define FALLBACK 2 /* numpy's QR / SVD path decides */
#define PENDING 3 /* prepared, not finished */

/* Per-window state between prepare() and finish(). */
enum {
    S_CX, S_CY, S_SCALE, S_MX, S_MY, S_UX, S_UY, S_CHORD, S_SCIRCLE, S_NCX, S_NCY, S_BAND,
    S_K, /* 9: k[i][j] at S_K + 3 i + j */
    S_T12 = S_K + 9, S_T13, S_T22, S_T23, S_T33,
    S_G00, S_G11, S_G22, S_G01, S_G02, S_G12,
    S_H00, S_H11, S_H22, S_H01, S_H02, S_H12,
    S_MEAN, S_SPREAD,
    S_M11, S_M21, S_M22, S_M31, S_M32, S_M33,
    S_KSQ, S_TOP2,
    NSTATE
};

/* numpy's maximum / minimum: NaN propagates. */
static inline double np_max(double a, double b) { return (a >= b || a != a) ? a : b; }
static inline double np_min(double a, double b) { return (a <= b || a != a) ? a : b; }
static inline double np_sign(double a)
{
    return a > 0 ? 1.0 : (a < 0 ? -1.0 : (a == 0 ? 0.0 : a));
}
static inline double nonzero(double a) { return a != 0 ? a : 1.0; }

/* stencil.norm of a 2-vector: sqrt of the dot product, hypot where it underflowed. */
static inline double norm2(double x, double y)
{
    double length = sqrt(x * x + y * y);
    if (length < TINY)
        length = hypot(x, y);
    return length;
}

typedef struct {
    double cx, cy, scale, mx, my, ux, uy, chord, s_circle, ncx, ncy, band;
} Win;

/* circlefit.fit_points of the span a -> b: the circle-fit point q and normal nq. */
static void circle_fit(double ax, double ay, double bx, double by, double nax, double nay,
                       double nbx, double nby, double *q, double *nq)
{
    double ch0 = bx - ax, ch1 = by - ay;
    double m0 = nax + nbx, m1 = nay + nby;
    double one_plus_cos = 0.5 * (m0 * m0 + m1 * m1);
    int opposite = one_plus_cos <= OPPOSITE;
    double half = (nbx * nay - nby * nax) / (opposite ? 1.0 : one_plus_cos);
    double offset = 0.5 * half / (1.0 + sqrt(1.0 + half * half));
    if (opposite)
        offset = 0.0;
    double perp0 = -ch1, perp1 = ch0;
    q[0] = (ax + 0.5 * ch0) + offset * perp0;
    q[1] = (ay + 0.5 * ch1) + offset * perp1;
    double length = norm2(perp0, perp1);
    double y0 = perp0 / nonzero(length), y1 = perp1 / nonzero(length);
    int turn = (y0 * m0 + y1 * m1) < 0;
    nq[0] = turn ? -y0 : y0;
    nq[1] = turn ? -y1 : y1;
    if (!(length > 0)) { /* no chord direction: the mean normal, or na */
        double mean_len = norm2(m0, m1);
        int has = mean_len > 0;
        nq[0] = has ? m0 / nonzero(mean_len) : nax;
        nq[1] = has ? m1 / nonzero(mean_len) : nay;
    }
}

typedef struct {
    int ok, root, sure;
    double s, atx, aty, gx, gy, nqx, nqy;
} Placed;

typedef struct {
    double coef[6], coef_next[6];
    double s5_low, s5_high, s6_low, s6_high, top, push;
    int good, late, as_svd;
} Reduced;

/* _on_bisector */
static void on_bisector(const double *q, const Win *w, double *alpha, double *beta,
                        double *gamma)
{
    double mx = w->mx, my = w->my, ux = w->ux, uy = w->uy;
    double qa = q[0], qb = q[1], qc = q[2], qd = q[3], qe = q[4], qg = q[5];
    *alpha = (qa * (ux * ux) + qb * ux * uy) + qc * (uy * uy);
    *beta = ((2 * qa * mx + qb * my) + qd) * ux + ((qb * mx + 2 * qc * my) + qe) * uy;
    *gamma = ((((qa * (mx * mx) + qb * mx * my) + qc * (my * my)) + qd * mx) + qe * my) + qg;
}

/* _place with band_margin = 0 (windows spread, not on a circle) */
static Placed place(const double *q, const Win *w, int determined, int exact)
{
    Placed o;
    double alpha, beta, gamma;
    on_bisector(q, w, &alpha, &beta, &gamma);
    /* _nearest_root */
    double disc = beta * beta - 4 * alpha * gamma;
    int real = disc >= 0;
    double denom = beta + (beta < 0 ? -1.0 : 1.0) * sqrt(real ? disc : 0.0);
    int okr = real && (denom != 0);
    double s = okr ? (-2 * gamma) / denom : 0.0;
    int root = okr && isfinite(s);
    int within = fabs(s) <= w->chord;
    double depart = fabs(s - w->s_circle);
    int ok = determined && root && within && (exact || (depart <= w->band));
    double s_root = root ? s : 0.0;
    double rx = w->mx + s_root * w->ux, ry = w->my + s_root * w->uy;
    double g0 = (2 * q[0] * rx + q[1] * ry) + q[3];
    double g1 = (q[1] * rx + 2 * q[2] * ry) + q[4];
    double glen = norm2(g0, g1);
    double div = nonzero(glen);
    g0 = g0 / div;
    g1 = g1 / div;
    double flip = (g0 * w->ncx + g1 * w->ncy < 0) ? -1.0 : 1.0;
    double gx = flip * g0, gy = flip * g1;
    double s_used = ok ? s : w->s_circle;
    int ok_g = ok && (glen > 0);
    int sure = fabs(disc) > MARGIN * (beta * beta + fabs(4 * alpha * gamma));
    sure = sure && (fabs(fabs(s) - w->chord) > MARGIN);
    sure = sure && (exact || (fabs(depart - w->band) > 0.0));
    sure = sure && (ok_g == ok);
    o.ok = ok;
    o.root = root;
    o.s = s;
    o.atx = w->mx + s_used * w->ux;
    o.aty = w->my + s_used * w->uy;
    o.gx = gx;
    o.gy = gy;
    o.nqx = ok_g ? gx : w->ncx;
    o.nqy = ok_g ? gy : w->ncy;
    o.sure = sure;
    return o;
}

/* _chord_to_window */
static void chord_to_window(const double *q, const double *ln, double cs, double sn,
                            double *out)
{
    double vec[6] = {ln[2], q[0], q[1], ln[1], q[2], ln[0]};
    double size = 0.0;
    for (int i = 0; i < 6; i++)
        size = size + vec[i] * vec[i];
    size = sqrt(size);
    for (int i = 0; i < 6; i++)
        vec[i] = vec[i] / size;
    double ap = vec[0], bp = vec[1], cp = vec[2], dp = vec[3], ep = vec[4], gp = vec[5];
    bp = bp * ROOT2;
    double cc = cs * cs, ss = sn * sn, cross = cs * sn;
    out[0] = (ap * cc - bp * cross) + cp * ss;
    out[1] = (2 * cross) * (ap - cp) + (cc - ss) * bp;
    out[2] = (ap * ss + bp * cross) + cp * cc;
    out[3] = cs * dp - sn * ep;
    out[4] = sn * dp + cs * ep;
    out[5] = gp;
}

static void adjugate_sym3(double s00, double s11, double s22, double s01, double s02,
                          double s12, double *a)
{
    a[0] = s11 * s22 - s12 * s12;
    a[1] = s00 * s22 - s02 * s02;
    a[2] = s00 * s11 - s01 * s01;
    a[3] = s02 * s12 - s01 * s22;
    a[4] = s01 * s12 - s02 * s11;
    a[5] = s01 * s02 - s00 * s12;
}

/* The closed form's state of one window (numpy: _Closed), in st[]. */
typedef struct {
    const double *st;
    double q6[3], q5[3], mu6, mu5;
} Closed;

/* _lambda_steps: two steps; vec1/lam1 the first, vec2/ln2/lam2 the second. */
static void lambda_steps(const Closed *c, const double ti[3][3], double lam, double *vec1,
                         double *lam1, double *vec2, double *ln2, double *lam2)
{
    const double *st = c->st;
    double k[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            k[i][j] = st[S_K + 3 * i + j];
    double tm00 = 2.0, tm01 = st[S_T12], tm02 = st[S_T13], tm11 = st[S_T22],
           tm12 = st[S_T23], tm22 = st[S_T33];
    double g[3][3] = {{st[S_G00], st[S_G01], st[S_G02]},
                      {st[S_G01], st[S_G11], st[S_G12]},
                      {st[S_G02], st[S_G12], st[S_G22]}};
    double n00 = (ti[0][0] * ti[0][0] + ti[0][1] * ti[0][1]) + ti[0][2] * ti[0][2];
    double n01 = ti[0][1] * ti[1][1] + ti[0][2] * ti[1][2];
    double n02 = ti[0][2] * ti[2][2];
    double n11 = ti[1][1] * ti[1][1] + ti[1][2] * ti[1][2];
    double n12 = ti[1][2] * ti[2][2];
    double n22 = ti[2][2] * ti[2][2];
    double vec[3] = {c->q6[0], c->q6[1], c->q6[2]};
    for (int step = 0; step < 2; step++) {
        double adj[6];
        double s00 = 1 - lam * n00, s11 = 1 - lam * n11, s22 = 1 - lam * n22;
        double s01 = -lam * n01, s02 = -lam * n02, s12 = -lam * n12;
        adjugate_sym3(s00, s11, s22, s01, s02, s12, adj);
        double det = (s00 * adj[0] + s01 * adj[3]) + s02 * adj[4];
        double e00 = adj[0] / det, e11 = adj[1] / det, e22 = adj[2] / det;
        double e01 = adj[3] / det, e02 = adj[4] / det, e12 = adj[5] / det;
        double e[3][3] = {{e00, e01, e02}, {e01, e11, e12}, {e02, e12, e22}};
        double ek[3][3];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                ek[i][j] = (e[i][0] * k[0][j] + e[i][1] * k[1][j]) + e[i][2] * k[2][j];
        double w[3][3];
        static const int pairs[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
        for (int p = 0; p < 6; p++) {
            int i = pairs[p][0], j = pairs[p][1];
            double v = (k[0][i] * ek[0][j] + k[1][i] * ek[1][j]) + k[2][i] * ek[2][j];
            if (i != j)
                v = 0.5 * (v + ((k[0][j] * ek[0][i] + k[1][j] * ek[1][i]) + k[2][j] * ek[2][i]));
            w[i][j] = v;
        }
        double w00 = 1.0 + w[0][0], w11 = 1.0 + w[1][1], w22 = 1.0 + w[2][2];
        double w01 = w[0][1], w02 = w[0][2], w12 = w[1][2];
        double wq0 = (w00 * vec[0] + w01 * vec[1]) + w02 * vec[2];
        double wq1 = (w01 * vec[0] + w11 * vec[1]) + w12 * vec[2];
        double wq2 = (w02 * vec[0] + w12 * vec[1]) + w22 * vec[2];
        double a[6];
        adjugate_sym3(g[0][0] - lam * w00, g[1][1] - lam * w11, g[2][2] - lam * w22,
                      g[0][1] - lam * w01, g[0][2] - lam * w02, g[1][2] - lam * w12, a);
        double a00 = a[0], a11 = a[1], a22 = a[2], a01 = a[3], a02 = a[4], a12 = a[5];
        vec[0] = (a00 * wq0 + a01 * wq1) + a02 * wq2;
        vec[1] = (a01 * wq0 + a11 * wq1) + a12 * wq2;
        vec[2] = (a02 * wq0 + a12 * wq1) + a22 * wq2;
        double size = sqrt((vec[0] * vec[0] + vec[1] * vec[1]) + vec[2] * vec[2]);
        for (int i = 0; i < 3; i++)
            vec[i] = vec[i] / size;
        double ln[3], u[3], gq[3];
        for (int i = 0; i < 3; i++)
            ln[i] = -((ek[i][0] * vec[0] + ek[i][1] * vec[1]) + ek[i][2] * vec[2]);
        for (int i = 0; i < 3; i++)
            u[i] = ((k[i][0] * vec[0] + k[i][1] * vec[1]) + k[i][2] * vec[2]) + ln[i];
        double r0 = (tm00 * u[0] + tm01 * u[1]) + tm02 * u[2];
        double r1 = tm11 * u[1] + tm12 * u[2];
        double r2 = tm22 * u[2];
        for (int i = 0; i < 3; i++)
            gq[i] = (g[i][0] * vec[0] + g[i][1] * vec[1]) + g[i][2] * vec[2];
        double num = ((vec[0] * gq[0] + vec[1] * gq[1]) + vec[2] * gq[2]) +
                     ((r0 * r0 + r1 * r1) + r2 * r2);
        lam = num / (1.0 + ((ln[0] * ln[0] + ln[1] * ln[1]) + ln[2] * ln[2]));
        if (step == 0) {
            memcpy(vec1, vec, sizeof vec);
            *lam1 = lam;
        } else {
            memcpy(vec2, vec, sizeof vec);
            memcpy(ln2, ln, sizeof ln);
            *lam2 = lam;
        }
    }
}

/* _finish of one window (and _assemble's checks) */
static Reduced finish_one(const Closed *c, int settle)
{
    const double *st = c->st;
    Reduced r;
    double k[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            k[i][j] = st[S_K + 3 * i + j];
    double t12 = st[S_T12], t13 = st[S_T13], t22 = st[S_T22], t23 = st[S_T23],
           t33 = st[S_T33];
    double g00 = st[S_G00], g11 = st[S_G11], g22 = st[S_G22];
    double h00 = st[S_H00], h11 = st[S_H11], h22 = st[S_H22];
    double mu6 = c->mu6, mu5 = c->mu5, ksq = st[S_KSQ], top2 = st[S_TOP2];
    double cs = st[S_UY], sn = -st[S_UX];
    double q6[3] = {c->q6[0], c->q6[1], c->q6[2]};
    double l6[3], l5[3];
    for (int i = 0; i < 3; i++) {
        l6[i] = -((k[i][0] * q6[0] + k[i][1] * q6[1]) + k[i][2] * q6[2]);
        l5[i] = -((k[i][0] * c->q5[0] + k[i][1] * c->q5[1]) + k[i][2] * c->q5[2]);
    }
    double ti[3][3] = {{0}};
    ti[0][0] = 0.5;
    ti[1][1] = 1 / t22;
    ti[2][2] = 1 / t33;
    ti[0][1] = -t12 * 0.5 * ti[1][1];
    ti[1][2] = -t23 * ti[1][1] * ti[2][2];
    ti[0][2] = -(t12 * ti[1][2] + t13 * ti[2][2]) * 0.5;
    double nsq = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            nsq = nsq + ti[i][j] * ti[i][j];
    double lam0 = np_max(mu6, 0.0);
    double hnorm = (fabs(h00) + fabs(h11)) + fabs(h22);
    int good = 1;
    double s6 = sqrt(lam0);
    double gnorm = (g00 + g11) + g22;
    double s6_err = sqrt(lam0 + NOISE * EPS * gnorm) - sqrt(np_max(lam0 - NOISE * EPS * gnorm, 0.0));
    double grow0 = lam0 * nsq;
    double beta0 = grow0 < 0.5 ? grow0 * ksq / np_max(1 - grow0, 0.5) : INFINITY;
    int late = beta0 > EPS * 1e-2;
    double late_push = 0.0;
    if (settle && late) {
        double q_1[3], lam_1 = 0.0, q_2[3], l_2[3], lam_2 = 0.0;
        lambda_steps(c, ti, lam0, q_1, &lam_1, q_2, l_2, &lam_2);
        memcpy(q6, q_2, sizeof q6);
        memcpy(l6, l_2, sizeof l6);
        double turn = ((q_1[0] * q_2[0] + q_1[1] * q_2[1]) + q_1[2] * q_2[2]) < 0 ? -1.0 : 1.0;
        good = 1;
        for (int i = 0; i < 3; i++)
            good = good && (fabs(q_2[i] - turn * q_1[i]) <= STEADY);
        lam_2 = np_max(lam_2, 0.0);
        s6 = sqrt(lam_2);
        double rounding = NOISE * EPS * gnorm;
        s6_err = fabs(sqrt(lam_2) - sqrt(np_max(lam_1, 0.0)));
        s6_err += sqrt(lam_2 + rounding) - sqrt(np_max(lam_2 - rounding, 0.0));
        late = 0;
    } else if (late) {
        s6_err += s6 - s6 / sqrt(1 + np_min(beta0, 1e300));
        double gap0 = mu5 > mu6 ? mu5 - mu6 : INFINITY;
        late_push = 16 * beta0 * (1 + (isinf(gap0) ? INFINITY : mu6 / gap0));
    }
    double top = sqrt(top2);
    s6_err += NOISE * EPS * top;
    double s6_low = np_max(s6 - s6_err, 0.0), s6_high = s6 + s6_err;
    double mu5_err = NOISE * EPS * hnorm;
    double grow = np_max(mu5, 0.0) * nsq;
    double beta = grow < 0.5 ? grow * ksq / np_max(1 - grow, 0.5) : INFINITY;
    double s5_high = sqrt(np_max(mu5 + mu5_err, 0.0)) + NOISE * EPS * top;
    double s5_low = sqrt(np_max(mu5 - mu5_err, 0.0) / (1 + beta)) - NOISE * EPS * top;
    good = good && (s5_low > s6_high);
    double gap = good ? s5_low - s6_high : 1.0;
    double gap2 = mu5 - mu6 > 0 ? mu5 - mu6 : 0.0;
    double push = NOISE * EPS * top / gap;
    double extra = gap2 > 0 ? NOISE * EPS * hnorm / gap2 : INFINITY;
    int as_svd = !late && (extra <= push);
    push = np_min(push + extra + late_push, 1.0);
    chord_to_window(q6, l6, cs, sn, r.coef);
    chord_to_window(c->q5, l5, cs, sn, r.coef_next);
    /* _assemble */
    for (int i = 0; i < 6; i++)
        good = good && isfinite(r.coef[i]) && isfinite(r.coef_next[i]);
    good = good && isfinite(push) && isfinite(s5_low) && isfinite(s6_high);
    if (!good) {
        for (int i = 0; i < 6; i++)
            r.coef[i] = r.coef_next[i] = (i == 5) ? 1.0 : 0.0;
    }
    r.s5_low = s5_low;
    r.s5_high = s5_high;
    r.s6_low = s6_low;
    r.s6_high = s6_high;
    r.top = top;
    r.push = good ? push : 0.0;
    r.good = good;
    r.late = late;
    r.as_svd = as_svd && good;
    return r;
}

/* _spectral_guards */
static void spectral_guards(const Reduced *r, int *determined, int *exact, int *spectral,
                            int *exact_known)
{
    *determined = r->s5_low > UNDETERMINED * r->top * (1 + MARGIN);
    int known = *determined || (r->s5_high * SQRT6 < UNDETERMINED * r->top * (1 - MARGIN));
    *exact = r->s6_high <= CONSISTENT * r->s5_low * (1 - MARGIN);
    *exact_known = *exact || (r->s6_low > CONSISTENT * r->s5_high * (1 + MARGIN));
    *spectral = known && r->good;
}

/* _vouch */
static int vouch(const Reduced *r, const Win *w, Placed *last)
{
    int determined, exact, spectral, exact_known;
    spectral_guards(r, &determined, &exact, &spectral, &exact_known);
    *last = place(r->coef, w, determined, exact);
    double pushed[6];
    for (int i = 0; i < 6; i++)
        pushed[i] = r->coef[i] + r->push * r->coef_next[i];
    Placed shaken = place(pushed, w, determined, exact);
    double band = w->band;
    double moved = fabs(shaken.s - last->s);
    double depart = fabs(last->s - w->s_circle);
    int clear = fabs(depart - band) > 4 * moved + MARGIN * band + 4 * EPS;
    int sure = spectral && last->sure && shaken.sure && (!last->root || clear || exact);
    sure = sure && ((exact_known && (exact || clear)) || (depart < band - 4 * moved));
    sure = sure && (shaken.ok == last->ok) && (shaken.root == last->root);
    double reach = np_max(np_max(fabs(w->cx), fabs(w->cy)), w->scale);
    int still = w->scale * moved <= SHAKE * reach;
    still = still && ((fabs(shaken.nqx - last->nqx) <= AGREE_NORMAL) || r->as_svd);
    still = still && ((fabs(shaken.nqy - last->nqy) <= AGREE_NORMAL) || r->as_svd);
    sure = sure && (!last->ok || still);
    return sure;
}

static inline double monomials(double x, double y)
{
    double r2 = x * x + y * y;
    return sqrt(r2 * r2 + r2 + 1.0);
}

/* _rejected_beyond_doubt */
static int rejected_beyond_doubt(const Reduced *r, const Win *w, const Placed *last, int exact)
{
    double alpha, beta, gamma;
    on_bisector(r->coef, w, &alpha, &beta, &gamma);
    double err = r->push;
    double disc = beta * beta - 4 * alpha * gamma;
    double mx = w->mx, my = w->my, ux = w->ux, uy = w->uy;
    double t1 = mx * ux, t2 = my * ux + mx * uy, t3 = my * uy;
    double mono_beta = sqrt(4 * (t1 * t1) + 2 * (t2 * t2) + 4 * (t3 * t3) + 1.0);
    double d_disc = err * (2 * fabs(beta) * mono_beta + 4 * fabs(alpha) * monomials(mx, my));
    d_disc += err * 4 * fabs(gamma);
    int no_root = !last->root && (disc < -4 * d_disc);
    double slope = sqrt(np_max(disc, 0.0));
    double px = mx + last->s * ux, py = my + last->s * uy;
    double ds = slope > 0 ? err * monomials(px, py) / slope : INFINITY;
    int beyond = last->root && (fabs(last->s) - w->chord > 4 * ds);
    int outside = last->root && !exact;
    outside = outside && (fabs(last->s - w->s_circle) - w->band > 4 * ds);
    return !last->ok && (err < 1e-3) && (no_root || beyond || outside);
}

/* _centre: the f rows' mean taken from them; their sum over 2. */
static inline double centre(double *v)
{
    double total = ((v[0] + v[1]) + v[2]) + v[3];
    double mean = total / 4;
    for (int i = 0; i < 4; i++)
        v[i] = v[i] - mean;
    return total / 2;
}

static inline double dot8(const double *u, const double *v)
{
    double s = u[0] * v[0];
    for (int i = 1; i < 8; i++)
        s = s + u[i] * v[i];
    return s;
}

/* The span's circle-fit point (into qc, nqc), the window set-up (_Window.build) and the
 * closed form up to the trigonometric formula. Returns SKIP or PENDING; fills st[] and
 * *det, *spread. */
static int prepare_one(const double *p, const double *nrm, const int64_t *win, double *qc,
                       double *nqc, double fraction, double *st, double *det_out,
                       double *spread_out)
{
    double x[4], y[4], nx[4], ny[4];
    /* Only spans with four distinct window points get a conic (ConicFit.step's
     * ``inner``): open end spans (A or D is -1) and closed triangles keep the circle's. */
    int inner = win[0] >= 0 && win[3] >= 0 && win[0] != win[2] && win[3] != win[1];
    for (int i = 0; i < 4; i++) {
        int64_t j = (inner || i == 1 || i == 2) ? win[i] : win[1];
        x[i] = p[2 * j];
        y[i] = p[2 * j + 1];
        nx[i] = nrm[2 * j];
        ny[i] = nrm[2 * j + 1];
    }
    circle_fit(x[1], y[1], x[2], y[2], nx[1], ny[1], nx[2], ny[2], qc, nqc);
    *det_out = 0.0;
    *spread_out = 1.0;
    if (!inner)
        return SKIP;
    double cx = (((x[0] + x[1]) + x[2]) + x[3]) / 4;
    double cy = (((y[0] + y[1]) + y[2]) + y[3]) / 4;
    /* scale: the largest hypot. hypot (correct to under an ulp) is called only where
     * the squared length is within 1e-12 of the largest, which no other can exceed;
     * on all four where the squares may have overflowed, underflowed or are NaN. */
    double r2[4], most = 0.0;
    for (int i = 0; i < 4; i++) {
        x[i] = x[i] - cx;
        y[i] = y[i] - cy;
        r2[i] = x[i] * x[i] + y[i] * y[i];
        most = i ? np_max(most, r2[i]) : r2[i];
    }
    double least = (most < INFINITY && most > 1e-280) ? most * (1 - 1e-12) : -INFINITY;
    double scale = NAN;
    for (int i = 0, first = 1; i < 4; i++) {
        if (!(r2[i] >= least) && least > -INFINITY)
            continue;
        double h = hypot(x[i], y[i]);
        scale = first ? h : np_max(scale, h);
        first = 0;
    }
    if (!(scale > 0))
        return SKIP;
    for (int i = 0; i < 4; i++) {
        x[i] = x[i] / scale;
        y[i] = y[i] / scale;
    }
    /* _on_circle */
    {
        double vx = x[2] - x[1], vy = y[2] - y[1];
        double length = norm2(vx, vy);
        double ax = vx / nonzero(length), ay = vy / nonzero(length);
        int near = length > TINY_CHORD;
        double kc = near ? 2 * (nx[1] * ax + ny[1] * ay) / length : 0.0;
        static const int others[3] = {0, 2, 3};
        for (int o = 0; o < 3; o++) {
            int i = others[o];
            double rx = x[i] - x[1], ry = y[i] - y[1];
            double g = kc * (rx * rx + ry * ry) - 2 * (nx[1] * rx + ny[1] * ry);
            double cross = (2 * kc * rx - 2 * nx[1]) * ny[i] - (2 * kc * ry - 2 * ny[1]) * nx[i];
            near = near && (fabs(g) <= ON_CIRCLE) && (fabs(cross) <= 2 * ON_CIRCLE);
        }
        if (near)
            return SKIP;
    }
    double mx = 0.5 * (x[1] + x[2]), my = 0.5 * (y[1] + y[2]);
    double px = y[1] - y[2], py = x[2] - x[1];
    double chord = norm2(px, py);
    double ux = px / nonzero(chord), uy = py / nonzero(chord);
    double s_circle = ((qc[0] - (cx + scale * mx)) * ux + (qc[1] - (cy + scale * my)) * uy) / scale;
    st[S_CX] = cx;
    st[S_CY] = cy;
    st[S_SCALE] = scale;
    st[S_MX] = mx;
    st[S_MY] = my;
    st[S_UX] = ux;
    st[S_UY] = uy;
    st[S_CHORD] = chord;
    st[S_SCIRCLE] = s_circle;
    st[S_NCX] = nqc[0];
    st[S_NCY] = nqc[1];
    st[S_BAND] = fraction * fabs(s_circle);

    /* _closed_form, cs = uy, sn = -ux */
    double cs = uy, sn = -ux;
    double d[8], a[8], rest[3][8];
    double *b = rest[0], *c = rest[1], *e = rest[2];
    double xr[4], yr[4], nxr[4], nyr[4];
    for (int i = 0; i < 4; i++) {
        xr[i] = cs * x[i] + sn * y[i];
        yr[i] = cs * y[i] - sn * x[i];
        nxr[i] = cs * nx[i] + sn * ny[i];
        nyr[i] = cs * ny[i] - sn * nx[i];
        d[i] = xr[i];
        d[4 + i] = nyr[i];
        a[i] = xr[i] * xr[i];
        a[4 + i] = (xr[i] * nyr[i]) * 2.0;
        b[i] = (xr[i] * yr[i]) * ROOT2;
        b[4 + i] = (yr[i] * nyr[i] - xr[i] * nxr[i]) * ROOT2;
        c[i] = yr[i] * yr[i];
        c[4 + i] = (yr[i] * nxr[i]) * -2.0;
        e[i] = yr[i];
        e[4 + i] = -nxr[i];
    }
    double t12 = centre(d);
    /* numpy's einsum of the Fortran-ordered rows: two lanes, rows taken last first */
    double sq[8];
    for (int i = 0; i < 8; i++)
        sq[i] = d[i] * d[i];
    double t22 = sqrt((((sq[6] + sq[4]) + sq[2]) + sq[0]) + (((sq[7] + sq[5]) + sq[3]) + sq[1]));
    for (int i = 0; i < 8; i++)
        d[i] = d[i] / t22;
    double t13 = centre(a);
    double t23 = dot8(d, a);
    for (int i = 0; i < 8; i++)
        a[i] = a[i] - t23 * d[i];
    double again = dot8(d, a);
    for (int i = 0; i < 8; i++)
        a[i] = a[i] - again * d[i];
    t23 = t23 + again;
    double t33 = sqrt(dot8(a, a));
    for (int i = 0; i < 8; i++)
        a[i] = a[i] / t33;
    double k[3][3];
    double top2 = 4.0 + t12 * t12 + t13 * t13 + t22 * t22 + t23 * t23 + t33 * t33;
    for (int j = 0; j < 3; j++) {
        double *col = rest[j];
        double c1 = centre(col);
        double c2 = dot8(d, col);
        for (int i = 0; i < 8; i++)
            col[i] = col[i] - c2 * d[i];
        double c3 = dot8(a, col);
        for (int i = 0; i < 8; i++)
            col[i] = col[i] - c3 * a[i];
        top2 = top2 + (c1 * c1 + c2 * c2 + c3 * c3);
        double k3 = c3 / t33;
        double k2 = (c2 - t23 * k3) / t22;
        k[0][j] = (c1 - t12 * k2 - t13 * k3) / 2.0;
        k[1][j] = k2;
        k[2][j] = k3;
    }
    double g00 = dot8(b, b), g11 = dot8(c, c), g22 = dot8(e, e);
    double g01 = dot8(b, c), g02 = dot8(b, e), g12 = dot8(c, e);
    top2 = top2 + (g00 + g11 + g22);
    double ksq = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            ksq = ksq + k[i][j] * k[i][j];
    double w[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            w[i][j] = (k[0][i] * k[0][j] + k[1][i] * k[1][j]) + k[2][i] * k[2][j];
    double l11 = sqrt(1.0 + w[0][0]);
    double l21 = w[0][1] / l11, l31 = w[0][2] / l11;
    double l22 = sqrt(1.0 + w[1][1] - l21 * l21);
    double l32 = (w[1][2] - l31 * l21) / l22;
    double l33 = sqrt(1.0 + w[2][2] - l31 * l31 - l32 * l32);
    double m11 = 1 / l11, m22 = 1 / l22, m33 = 1 / l33;
    double m21 = -l21 * m11 * m22;
    double m32 = -l32 * m22 * m33;
    double m31 = -(l31 * m11 + l32 * m21) * m33;
    double p10 = m21 * g00 + m22 * g01, p11 = m21 * g01 + m22 * g11, p12 = m21 * g02 + m22 * g12;
    double p20 = m31 * g00 + m32 * g01 + m33 * g02;
    double p21 = m31 * g01 + m32 * g11 + m33 * g12;
    double p22 = m31 * g02 + m32 * g12 + m33 * g22;
    double h00 = m11 * g00 * m11;
    double h01 = m11 * g01 * m22 + m11 * g00 * m21;
    double h02 = m11 * g00 * m31 + m11 * g01 * m32 + m11 * g02 * m33;
    double h11 = p10 * m21 + p11 * m22;
    double h12 = p10 * m31 + p11 * m32 + p12 * m33;
    double h22 = p20 * m31 + p21 * m32 + p22 * m33;
    double mean = (h00 + h11 + h22) / 3;
    double f00 = h00 - mean, f11 = h11 - mean, f22 = h22 - mean;
    double spread =
        sqrt((f00 * f00 + f11 * f11 + f22 * f22 + 2 * (h01 * h01 + h02 * h02 + h12 * h12)) / 6);
    double det = f00 * (f11 * f22 - h12 * h12) - h01 * (h01 * f22 - h12 * h02) +
                 h02 * (h01 * h12 - f11 * h02);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            st[S_K + 3 * i + j] = k[i][j];
    st[S_T12] = t12;
    st[S_T13] = t13;
    st[S_T22] = t22;
    st[S_T23] = t23;
    st[S_T33] = t33;
    st[S_G00] = g00;
    st[S_G11] = g11;
    st[S_G22] = g22;
    st[S_G01] = g01;
    st[S_G02] = g02;
    st[S_G12] = g12;
    st[S_H00] = h00;
    st[S_H11] = h11;
    st[S_H22] = h22;
    st[S_H01] = h01;
    st[S_H02] = h02;
    st[S_H12] = h12;
    st[S_MEAN] = mean;
    st[S_SPREAD] = spread;
    st[S_M11] = m11;
    st[S_M21] = m21;
    st[S_M22] = m22;
    st[S_M31] = m31;
    st[S_M32] = m32;
    st[S_M33] = m33;
    st[S_KSQ] = ksq;
    st[S_TOP2] = top2;
    *det_out = det;
    *spread_out = spread;
    return PENDING;
}

/* The closed form from the largest eigenvalue on; then finish, guard, vouch. */
static int finish_window(const double *st, double cosv, double *q, double *nq)
{
    Closed cl;
    cl.st = st;
    double h00 = st[S_H00], h11 = st[S_H11], h22 = st[S_H22];
    double h01 = st[S_H01], h02 = st[S_H02], h12 = st[S_H12];
    double mu4 = st[S_MEAN] + 2 * st[S_SPREAD] * cosv;
    double a00 = h00 - mu4, a11 = h11 - mu4, a22 = h22 - mu4;
    double c00 = a11 * a22 - h12 * h12, c11 = a00 * a22 - h02 * h02, c22 = a00 * a11 - h01 * h01;
    double c01 = h02 * h12 - h01 * a22, c02 = h01 * h12 - h02 * a11, c12 = h01 * h02 - a00 * h12;
    double size0 = c00 * c00 + c01 * c01 + c02 * c02;
    double size1 = c01 * c01 + c11 * c11 + c12 * c12;
    double size2 = c02 * c02 + c12 * c12 + c22 * c22;
    int first = (size0 >= size1) && (size0 >= size2);
    int second = !first && (size1 >= size2);
    double z[3];
    if (first) {
        z[0] = c00; z[1] = c01; z[2] = c02;
    } else if (second) {
        z[0] = c01; z[1] = c11; z[2] = c12;
    } else {
        z[0] = c02; z[1] = c12; z[2] = c22;
    }
    double zn = sqrt((z[0] * z[0] + z[1] * z[1]) + z[2] * z[2]);
    for (int i = 0; i < 3; i++)
        z[i] = z[i] / zn;
    double za0 = fabs(z[0]), za1 = fabs(z[1]), za2 = fabs(z[2]);
    int least0 = (za0 <= za1) && (za0 <= za2);
    int least1 = !least0 && (za1 <= za2);
    double e1[3];
    if (least0) {
        e1[0] = 0.0; e1[1] = -z[2]; e1[2] = z[1];
    } else if (least1) {
        e1[0] = z[2]; e1[1] = 0.0; e1[2] = -z[0];
    } else {
        e1[0] = -z[1]; e1[1] = z[0]; e1[2] = 0.0;
    }
    double en = sqrt((e1[0] * e1[0] + e1[1] * e1[1]) + e1[2] * e1[2]);
    for (int i = 0; i < 3; i++)
        e1[i] = e1[i] / en;
    double e2[3] = {z[1] * e1[2] - z[2] * e1[1], z[2] * e1[0] - z[0] * e1[2],
                    z[0] * e1[1] - z[1] * e1[0]};
    double hm[3][3] = {{h00, h01, h02}, {h01, h11, h12}, {h02, h12, h22}};
    double he1[3], he2[3];
    for (int i = 0; i < 3; i++) {
        he1[i] = (hm[i][0] * e1[0] + hm[i][1] * e1[1]) + hm[i][2] * e1[2];
        he2[i] = (hm[i][0] * e2[0] + hm[i][1] * e2[1]) + hm[i][2] * e2[2];
    }
    double s11 = (e1[0] * he1[0] + e1[1] * he1[1]) + e1[2] * he1[2];
    double s22 = (e2[0] * he2[0] + e2[1] * he2[1]) + e2[2] * he2[2];
    double s12 = 0.5 * (((e1[0] * he2[0] + e1[1] * he2[1]) + e1[2] * he2[2]) +
                        ((e2[0] * he1[0] + e2[1] * he1[1]) + e2[2] * he1[2]));
    double zeta = s12 != 0 ? (s22 - s11) / (2 * s12) : INFINITY;
    double t = np_sign(zeta) / (fabs(zeta) + hypot(1.0, zeta));
    if (isinf(zeta))
        t = 0.0;
    double co = 1 / sqrt(1 + t * t);
    double si = co * t;
    double lam_a = s11 - t * s12, lam_b = s22 + t * s12;
    double va[3], vb[3];
    for (int i = 0; i < 3; i++) {
        va[i] = co * e1[i] - si * e2[i];
        vb[i] = si * e1[i] + co * e2[i];
    }
    int small = lam_a <= lam_b;
    const double *y6 = small ? va : vb, *y5 = small ? vb : va;
    cl.mu6 = small ? lam_a : lam_b;
    cl.mu5 = small ? lam_b : lam_a;
    double m11 = st[S_M11], m21 = st[S_M21], m22 = st[S_M22], m31 = st[S_M31],
           m32 = st[S_M32], m33 = st[S_M33];
    cl.q6[0] = m11 * y6[0] + m21 * y6[1] + m31 * y6[2];
    cl.q6[1] = m22 * y6[1] + m32 * y6[2];
    cl.q6[2] = m33 * y6[2];
    cl.q5[0] = m11 * y5[0] + m21 * y5[1] + m31 * y5[2];
    cl.q5[1] = m22 * y5[1] + m32 * y5[2];
    cl.q5[2] = m33 * y5[2];

    Win w = {st[S_CX], st[S_CY], st[S_SCALE], st[S_MX], st[S_MY], st[S_UX], st[S_UY],
             st[S_CHORD], st[S_SCIRCLE], st[S_NCX], st[S_NCY], st[S_BAND]};
    /* _reduced_points */
    Reduced red = finish_one(&cl, 0);
    Placed last;
    int sure;
    if (red.late) {
        int determined, exact, spectral, exact_known;
        spectral_guards(&red, &determined, &exact, &spectral, &exact_known);
        last = place(red.coef, &w, determined, exact);
        sure = spectral && exact_known && rejected_beyond_doubt(&red, &w, &last, exact);
        if (!sure) {
            Reduced settled = finish_one(&cl, 1);
            sure = vouch(&settled, &w, &last);
        }
    } else {
        sure = vouch(&red, &w, &last);
    }
    if (!sure)
        return FALLBACK;
    if (last.ok) { /* _put_points */
        q[0] = w.cx + w.scale * last.atx;
        q[1] = w.cy + w.scale * last.aty;
        nq[0] = last.nqx;
        nq[1] = last.nqy;
    }
    return DONE;
}

/* Buffers: C-contiguous, the expected item size and count. */
static int get_buffer(PyObject *obj, Py_buffer *view, Py_ssize_t itemsize, Py_ssize_t count,
                      int writable, const char *name)
{
    int flags = PyBUF_C_CONTIGUOUS | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0)
        return -1;
    if (view->itemsize != itemsize || view->len != itemsize * count) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items of %zd bytes", name, count,
                     itemsize);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

static PyObject *py_prepare(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *op, *onrm, *owin, *oqc, *onqc, *ost, *odet, *ospread, *ostatus;
    Py_ssize_t npoints, nwin, lo, hi;
    double fraction;
    if (!PyArg_ParseTuple(args, "OOnOnOOdnnOOOO", &op, &onrm, &npoints, &owin, &nwin, &oqc,
                          &onqc, &fraction, &lo, &hi, &ost, &odet, &ospread, &ostatus))
        return NULL;
    if (lo < 0 || hi < lo || hi > nwin) {
        PyErr_SetString(PyExc_ValueError, "bad window range");
        return NULL;
    }
    Py_ssize_t n = hi - lo;
    Py_buffer bp, bn, bw, bq, bnq, bst, bdet, bspread, bstatus;
    int got = 0;
    PyObject *result = NULL;
    if (get_buffer(op, &bp, 8, 2 * npoints, 0, "points") < 0) goto done;
    got++;
    if (get_buffer(onrm, &bn, 8, 2 * npoints, 0, "normals") < 0) goto done;
    got++;
    if (get_buffer(owin, &bw, 8, 4 * nwin, 0, "window") < 0) goto done;
    got++;
    if (get_buffer(oqc, &bq, 8, 2 * nwin, 1, "q") < 0) goto done;
    got++;
    if (get_buffer(onqc, &bnq, 8, 2 * nwin, 1, "nq") < 0) goto done;
    got++;
    if (PyObject_GetBuffer(ost, &bst, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0) goto done;
    got++;
    if (bst.len < (Py_ssize_t)(n * NSTATE * sizeof(double))) {
        PyErr_SetString(PyExc_ValueError, "state: too small");
        goto done;
    }
    if (get_buffer(odet, &bdet, 8, n, 1, "det") < 0) goto done;
    got++;
    if (get_buffer(ospread, &bspread, 8, n, 1, "spread") < 0) goto done;
    got++;
    if (get_buffer(ostatus, &bstatus, 1, nwin, 1, "status") < 0) goto done;
    got++;
    {
        const double *p = bp.buf, *nrm = bn.buf;
        double *qc = bq.buf, *nqc = bnq.buf;
        const int64_t *win = bw.buf;
        double *st = bst.buf, *det = bdet.buf, *spread = bspread.buf;
        int8_t *status = bstatus.buf;
        Py_ssize_t fitted = 0;
        for (Py_ssize_t i = 0; i < n; i++) {
            Py_ssize_t s = lo + i;
            const int64_t *wi = win + 4 * s;
            for (int j = 0; j < 4; j++)
                if (wi[j] < -1 || wi[j] >= npoints || (wi[j] < 0 && (j == 1 || j == 2))) {
                    PyErr_SetString(PyExc_IndexError, "window index out of range");
                    goto done;
                }
            status[s] = (int8_t)prepare_one(p, nrm, wi, qc + 2 * s, nqc + 2 * s, fraction,
                                            st + NSTATE * i, det + i, spread + i);
            fitted += status[s] == PENDING;
        }
        result = PyLong_FromSsize_t(fitted);
    }
done:
    if (got > 8) PyBuffer_Release(&bstatus);
    if (got > 7) PyBuffer_Release(&bspread);
    if (got > 6) PyBuffer_Release(&bdet);
    if (got > 5) PyBuffer_Release(&bst);
    if (got > 4) PyBuffer_Release(&bnq);
    if (got > 3) PyBuffer_Release(&bq);
    if (got > 2) PyBuffer_Release(&bw);
    if (got > 1) PyBuffer_Release(&bn);
    if (got > 0) PyBuffer_Release(&bp);
    return result;
}

static PyObject *py_finish(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *ost, *ocos, *oq, *onq, *ostatus;
    Py_ssize_t nwin, lo, hi;
    if (!PyArg_ParseTuple(args, "OOOOOnnn", &ost, &ocos, &oq, &onq, &ostatus, &nwin, &lo, &hi))
        return NULL;
    if (lo < 0 || hi < lo || hi > nwin) {
        PyErr_SetString(PyExc_ValueError, "bad window range");
        return NULL;
    }
    Py_ssize_t n = hi - lo;
    Py_buffer bst, bcos, bq, bnq, bstatus;
    int got = 0;
    PyObject *result = NULL;
    if (PyObject_GetBuffer(ost, &bst, PyBUF_C_CONTIGUOUS) < 0) goto done;
    got++;
    if (bst.len < (Py_ssize_t)(n * NSTATE * sizeof(double))) {
        PyErr_SetString(PyExc_ValueError, "state: too small");
        goto done;
    }
    if (get_buffer(ocos, &bcos, 8, n, 0, "cos") < 0) goto done;
    got++;
    if (get_buffer(oq, &bq, 8, 2 * nwin, 1, "q") < 0) goto done;
    got++;
    if (get_buffer(onq, &bnq, 8, 2 * nwin, 1, "nq") < 0) goto done;
    got++;
    if (get_buffer(ostatus, &bstatus, 1, nwin, 1, "status") < 0) goto done;
    got++;
    {
        const double *st = bst.buf, *cosv = bcos.buf;
        double *q = bq.buf, *nq = bnq.buf;
        int8_t *status = bstatus.buf;
        Py_ssize_t fallback = 0;
        for (Py_ssize_t i = 0; i < n; i++) {
            Py_ssize_t s = lo + i;
            if (status[s] != PENDING)
                continue;
            status[s] = (int8_t)finish_window(st + NSTATE * i, cosv[i], q + 2 * s, nq + 2 * s);
            fallback += status[s] == FALLBACK;
        }
        result = PyLong_FromSsize_t(fallback);
    }
done:
    if (got > 4) PyBuffer_Release(&bstatus);
    if (got > 3) PyBuffer_Release(&bnq);
    if (got > 2) PyBuffer_Release(&bq);
    if (got > 1) PyBuffer_Release(&bcos);
    if (got > 0) PyBuffer_Release(&bst);
    return result;
}

/* circlefit.estimate_normals before the end conditions, at every point:
 * _left_normal(circle_tangent(prev, p, next), fallback), prev and next as
 * Topology.shift gives them (cyclic on closed polylines, the point itself at open
 * ends), fallback p - prev (next - p at an open polyline's first point). */
static void tangent_normals_one(const double *p, Py_ssize_t first, Py_ssize_t last, int closed,
                                double *out)
{
    for (Py_ssize_t i = first; i <= last; i++) {
        Py_ssize_t pv = i > first ? i - 1 : (closed ? last : i);
        Py_ssize_t nx = i < last ? i + 1 : (closed ? first : i);
        double x0 = p[2 * i], x1 = p[2 * i + 1];
        double vi0 = x0 - p[2 * pv], vi1 = x1 - p[2 * pv + 1];
        double vo0 = p[2 * nx] - x0, vo1 = p[2 * nx + 1] - x1;
        double d_in = norm2(vi0, vi1), d_out = norm2(vo0, vo1);
        double ui0 = vi0 / nonzero(d_in), ui1 = vi1 / nonzero(d_in);
        double uo0 = vo0 / nonzero(d_out), uo1 = vo1 / nonzero(d_out);
        double total = nonzero(d_in + d_out);
        double wi = d_out / total, wo = d_in / total;
        double t0 = wi * ui0 + wo * uo0, t1 = wi * ui1 + wo * uo1;
        double length = norm2(t0, t1);
        t0 = t0 / nonzero(length);
        t1 = t1 / nonzero(length);
        if (!(length > 0)) { /* a cusp: the incoming edge (at an open start, the outgoing) */
            double f0 = vi0, f1 = vi1;
            if (i == first && !closed) {
                f0 = vo0;
                f1 = vo1;
            }
            double fl = norm2(f0, f1);
            t0 = f0 / nonzero(fl);
            t1 = f1 / nonzero(fl);
        }
        out[2 * i] = -t1;
        out[2 * i + 1] = t0;
    }
}

static PyObject *py_tangent_normals(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *op, *ooff, *oclosed, *oout;
    Py_ssize_t npoints, nlines;
    if (!PyArg_ParseTuple(args, "OnOOnO", &op, &npoints, &ooff, &oclosed, &nlines, &oout))
        return NULL;
    Py_buffer bp, boff, bcl, bout;
    int got = 0;
    PyObject *result = NULL;
    if (get_buffer(op, &bp, 8, 2 * npoints, 0, "points") < 0) goto done;
    got++;
    if (get_buffer(ooff, &boff, 8, nlines + 1, 0, "offsets") < 0) goto done;
    got++;
    if (get_buffer(oclosed, &bcl, 1, nlines, 0, "closed") < 0) goto done;
    got++;
    if (get_buffer(oout, &bout, 8, 2 * npoints, 1, "out") < 0) goto done;
    got++;
    {
        const int64_t *off = boff.buf;
        const uint8_t *closed = bcl.buf;
        if (off[0] != 0 || off[nlines] != npoints) {
            PyErr_SetString(PyExc_ValueError, "offsets do not span the points");
            goto done;
        }
        for (Py_ssize_t k = 0; k < nlines; k++)
            if (off[k + 1] < off[k]) {
                PyErr_SetString(PyExc_ValueError, "offsets decrease");
                goto done;
            }
        for (Py_ssize_t k = 0; k < nlines; k++)
            if (off[k + 1] > off[k])
                tangent_normals_one(bp.buf, off[k], off[k + 1] - 1, closed[k] != 0, bout.buf);
        result = Py_None;
        Py_INCREF(result);
    }
done:
    if (got > 3) PyBuffer_Release(&bout);
    if (got > 2) PyBuffer_Release(&bcl);
    if (got > 1) PyBuffer_Release(&boff);
    if (got > 0) PyBuffer_Release(&bp);
    return result;
}

/* Topology.interleave of 2-vectors: each polyline's old points at even and its spans'
 * new points at odd positions (an open polyline has no span at its last point). */
static PyObject *py_interleave(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *oold, *onew, *ooff, *oclosed, *oout;
    Py_ssize_t nold, nnew, nlines;
    if (!PyArg_ParseTuple(args, "OnOnOOnO", &oold, &nold, &onew, &nnew, &ooff, &oclosed,
                          &nlines, &oout))
        return NULL;
    Py_buffer bold, bnew, boff, bcl, bout;
    int got = 0;
    PyObject *result = NULL;
    if (get_buffer(oold, &bold, 8, 2 * nold, 0, "old") < 0) goto done;
    got++;
    if (get_buffer(onew, &bnew, 8, 2 * nnew, 0, "new") < 0) goto done;
    got++;
    if (get_buffer(ooff, &boff, 8, nlines + 1, 0, "offsets") < 0) goto done;
    got++;
    if (get_buffer(oclosed, &bcl, 1, nlines, 0, "closed") < 0) goto done;
    got++;
    if (get_buffer(oout, &bout, 8, 2 * (nold + nnew), 1, "out") < 0) goto done;
    got++;
    {
        const int64_t *off = boff.buf;
        const uint8_t *closed = bcl.buf;
        const double *old = bold.buf, *new = bnew.buf;
        double *out = bout.buf;
        Py_ssize_t spans = 0;
        if (off[0] != 0 || off[nlines] != nold) {
            PyErr_SetString(PyExc_ValueError, "offsets do not span the points");
            goto done;
        }
        for (Py_ssize_t k = 0; k < nlines; k++) {
            if (off[k + 1] < off[k]) {
                PyErr_SetString(PyExc_ValueError, "offsets decrease");
                goto done;
            }
            spans += off[k + 1] - off[k] - (off[k + 1] > off[k] && !closed[k]);
        }
        if (spans != nnew) {
            PyErr_SetString(PyExc_ValueError, "new: not one row per span");
            goto done;
        }
        for (Py_ssize_t k = 0; k < nlines; k++) {
            for (Py_ssize_t i = off[k]; i < off[k + 1]; i++) {
                memcpy(out, old + 2 * i, 2 * sizeof(double));
                out += 2;
                if (i + 1 < off[k + 1] || closed[k]) {
                    memcpy(out, new, 2 * sizeof(double));
                    out += 2;
                    new += 2;
                }
            }
        }
        result = Py_None;
        Py_INCREF(result);
    }
done:
    if (got > 4) PyBuffer_Release(&bout);
    if (got > 3) PyBuffer_Release(&bcl);
    if (got > 2) PyBuffer_Release(&boff);
    if (got > 1) PyBuffer_Release(&bnew);
    if (got > 0) PyBuffer_Release(&bold);
    return result;
}

static PyMethodDef methods[] = {
    {"prepare", py_prepare, METH_VARARGS,
     "prepare(points, normals, n_points, window, n_windows, q, nq, fraction, lo, hi, "
     "state, det, spread, status) -> windows to finish; the spans' circle-fit points "
     "into q, nq (windows A, B, C, D of every span; A or D -1 at open ends)"},
    {"finish", py_finish, METH_VARARGS,
     "finish(state, cos, q, nq, status, n_windows, lo, hi) -> windows for the fallback"},
    {"tangent_normals", py_tangent_normals, METH_VARARGS,
     "tangent_normals(points, n_points, offsets, closed, n_polylines, out): circle-fit's "
     "estimated normals at every point before the end conditions, into out"},
    {"interleave", py_interleave, METH_VARARGS,
     "interleave(old, n_old, new, n_new, offsets, closed, n_polylines, out): the old "
     "points and the spans' new points (2-vectors) in polyline order, into out"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_conicfit",
    .m_doc = "conic-fit's compiled per-window kernel (optional; bit-identical to the numpy "
             "path).",
    .m_size = -1,
    .m_methods = methods,
};

PyMODINIT_FUNC PyInit__conicfit(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m == NULL)
        return NULL;
    if (PyModule_AddIntConstant(m, "NSTATE", NSTATE) < 0 ||
        PyModule_AddIntConstant(m, "SKIP", SKIP) < 0 ||
        PyModule_AddIntConstant(m, "DONE", DONE) < 0 ||
        PyModule_AddIntConstant(m, "FALLBACK", FALLBACK) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
