/*
 * test_repulsion.c — the repulsion by quadrature (params.rep_distance = quadrature, repulsion.c).
 *
 * Expected outcomes:
 *   - line integral: the force at a point from a segment, at distances 0.05 .. 4 decay lengths
 *     (feet inside and outside the segment), agrees with a brute-force 40 000-panel Gauss rule
 *     in arclength to 1e-9 relative;
 *   - pair integrals: on two constructed near pairs (a hairpin with arms 1.6 and 0.6 decay
 *     lengths apart, one arm tilted so that segments meet at an angle), every segment's force
 *     and moment agree with a brute-force 512 x 512-point rule per segment pair with the exact
 *     window |s - s'| > delta; the error falls as numerics.rep_nodes grows and is below 1e-3 of
 *     the largest segment force at the default 2 nodes per decay length for the 1.6 gap;
 *   - symmetry: with no head the forces on all segments sum to zero and so do their moments
 *     (equal and opposite pair forces, central), to 1e-12 of the total magnitude;
 *   - Jacobian: d brep/d theta from arch_rep_quadrature equals central differences of brep to
 *     1e-5 of the largest entry, head included;
 *   - head: the local form's gradient equals central differences, and the local form is within
 *     the stated tolerance of a brute-force integral over the ellipsoid's surface;
 *   - contact: a constructed crossing and a segment cutting through the head outline are
 *     contact; arms 1e-4 apart and a segment passing just outside the head are not.
 */
#include <stdlib.h>
#include <string.h>

#include "arch_int.h"
#include "check.h"

#define COLM(A, ld, r, c) (A)[(size_t)(r) + (size_t)(c) * (ld)]

static void set_geometry(arch_model *mo, const double *theta)
{
    const size_t Q = mo->Q;
    const double ds = mo->ds;
    mo->jx[0] = mo->jy[0] = 0.0;
    for (size_t k = 0; k < Q; ++k) {
        const double a = theta[k] - theta[0];
        mo->alpha[k] = a;
        mo->mx[k] = mo->jx[k] + 0.5 * ds * cos(a);
        mo->my[k] = mo->jy[k] + 0.5 * ds * sin(a);
        mo->jx[k + 1] = mo->jx[k] + ds * cos(a);
        mo->jy[k + 1] = mo->jy[k] + ds * sin(a);
    }
}

/* A hairpin: straight out to s = 0.5, one segment rising by gap, straight back with the
 * returning arm opening by the angle tilt (so that its segments meet the outgoing ones at an
 * angle, the gap growing from gap to gap + 0.5 tilt). */
static void hairpin(size_t Q, double gap, double tilt, double *theta)
{
    const double ds = 1.0 / (double)Q;
    for (size_t k = 0; k < Q; ++k)
        theta[k] = k < Q / 2 ? 0.0 : (k == Q / 2 ? asin(gap / ds) : ARCH_PI - tilt);
}

static int make_model(arch_model *mo, size_t Q, double rep_nodes, int head)
{
    arch_scene sc;
    arch_scene_init(&sc);
    sc.numerics.accuracy = ARCH_ACCURACY_CUSTOM;
    sc.numerics.Q = Q;
    sc.numerics.rep_nodes = rep_nodes;
    sc.effects.hydrodynamics = ARCH_HYDRO_LOCAL; /* no hydrodynamic operators needed here */
    sc.effects.head = head ? ARCH_HEAD_ELLIPSOID : ARCH_HEAD_NONE;
    arch_error err;
    arch_error_clear(&err);
    const arch_status rc = arch_model_init(mo, &sc, NULL, &err);
    arch_scene_fini(&sc);
    return rc == ARCH_OK;
}

/* Shifted kernel, written independently of repulsion.c. */
static double kern(const arch_model *mo, double r)
{
    if (r >= mo->rep_cut)
        return 0.0;
    const double A = mo->rep_A, B = mo->rep_B, c = mo->rep_cut;
    const double pc = A / expm1(B * c), dpc = -B * A * exp(B * c) / (expm1(B * c) * expm1(B * c));
    return A / expm1(B * r) - pc - (r - c) * dpc;
}

static void line_brute(const arch_model *mo, double px, double py, double vx, double vy, double ta,
                       double tb, double I[2])
{
    const size_t n = 40000;
    const double g[2] = {-1.0 / sqrt(3.0), 1.0 / sqrt(3.0)};
    const double hw = (tb - ta) / (2.0 * (double)n);
    I[0] = I[1] = 0.0;
    for (size_t p = 0; p < n; ++p)
        for (int i = 0; i < 2; ++i) {
            const double t = ta + (2.0 * (double)p + 1.0 + g[i]) * hw;
            const double rx = px - t * vx, ry = py - t * vy, r = sqrt(rx * rx + ry * ry);
            const double f = kern(mo, r) / r;
            I[0] += hw * f * rx;
            I[1] += hw * f * ry;
        }
}

static void test_line(void)
{
    arch_model mo;
    if (!make_model(&mo, 40, 2.0, 0)) {
        CHECK(0);
        return;
    }
    const double B = mo.rep_B, v[2] = {cos(0.3), sin(0.3)};
    const double hs[] = {0.05 / B, 0.1 / B, 0.6 / B, 1.6 / B, 4.0 / B};
    const double feet[] = {0.3, -0.2, 1.1}; /* foot inside, before and beyond the piece (units ds) */
    double worst = 0.0;
    for (size_t a = 0; a < sizeof hs / sizeof hs[0]; ++a)
        for (size_t b = 0; b < 3; ++b) {
            const double t0 = feet[b] * mo.ds;
            const double px = t0 * v[0] + hs[a] * v[1], py = t0 * v[1] - hs[a] * v[0];
            double I[2], Ir[2], GX[4], GV[4];
            arch_rep_line(&mo, px, py, v[0], v[1], 0.0, mo.ds, 0, I, GX, GV);
            line_brute(&mo, px, py, v[0], v[1], 0.0, mo.ds, Ir);
            const double n = hypot(Ir[0], Ir[1]);
            if (n > 0.0)
                worst = fmax(worst, hypot(I[0] - Ir[0], I[1] - Ir[1]) / n);
        }
    printf("line integral vs brute force: worst relative error %.2e\n", worst);
    CHECK(worst < 1e-9);
    arch_model_fini(&mo);
}

/* Brute-force per-segment forces and moments fs[3Q] with the exact window: for each of 512
 * Gauss points of segment k, 512 Gauss points over the part of segment l outside the window. */
static void pairs_brute(const arch_model *mo, double *fs)
{
    const size_t Q = mo->Q, np = 64, n = 8 * np;
    const double ds = mo->ds;
    memset(fs, 0, 3 * Q * sizeof(double));
    for (size_t k = 0; k < Q; ++k)
        for (size_t l = 0; l < Q; ++l) {
            if (l == k)
                continue;
            const double dx = mo->mx[k] - mo->mx[l], dy = mo->my[k] - mo->my[l];
            if (hypot(dx, dy) > mo->rep_cut + ds)
                continue;
            const double ck = cos(mo->alpha[k]), sk = sin(mo->alpha[k]);
            const double cl = cos(mo->alpha[l]), sl = sin(mo->alpha[l]);
            for (size_t a = 0; a < n; ++a) {
                const double ta = ds * ((double)(a / 8) + 0.5 + 0.5 * mo->rep_g8x[a % 8]) / (double)np;
                const double wa = ds * 0.5 * mo->rep_g8w[a % 8] / (double)np;
                const double xa = mo->jx[k] + ta * ck, ya = mo->jy[k] + ta * sk;
                const double sa = (double)k * ds + ta, s0 = (double)l * ds;
                double lo = 0.0, hi = ds;
                if (l > k)
                    lo = fmax(lo, sa + mo->rep_delta - s0);
                else
                    hi = fmin(hi, sa - mo->rep_delta - s0);
                if (hi <= lo)
                    continue;
                for (size_t b = 0; b < n; ++b) {
                    const double tb = lo + (hi - lo) * ((double)(b / 8) + 0.5 + 0.5 * mo->rep_g8x[b % 8]) / (double)np;
                    const double wb = (hi - lo) * 0.5 * mo->rep_g8w[b % 8] / (double)np;
                    const double rx = xa - mo->jx[l] - tb * cl, ry = ya - mo->jy[l] - tb * sl;
                    const double r = sqrt(rx * rx + ry * ry), f = kern(mo, r) / r * wa * wb;
                    fs[3 * k] += f * rx;
                    fs[3 * k + 1] += f * ry;
                    fs[3 * k + 2] += f * (xa * ry - ya * rx);
                }
            }
        }
}

static double pair_error(size_t Q, double gap, double tilt, double nodes)
{
    arch_model mo;
    if (!make_model(&mo, Q, nodes, 0))
        return INFINITY;
    double *theta = malloc(Q * sizeof(double)), *ref = malloc(3 * Q * sizeof(double));
    double *brep = malloc(Q * sizeof(double));
    hairpin(Q, gap, tilt, theta);
    set_geometry(&mo, theta);
    CHECK(arch_rep_quadrature(&mo, brep, NULL, 0) == 1);
    pairs_brute(&mo, ref);
    double worst = 0.0, big = 0.0;
    for (size_t k = 0; k < Q; ++k)
        big = fmax(big, hypot(ref[3 * k], ref[3 * k + 1]));
    for (size_t k = 0; k < 3 * Q; ++k)
        worst = fmax(worst, fabs(mo.rep_fs[k] - ref[k]));
    free(theta);
    free(ref);
    free(brep);
    arch_model_fini(&mo);
    return worst / big;
}

static void test_pairs(void)
{
    const double B = 400.0; /* rep_B_eps / eps_flag at the defaults */
    const double gaps[2] = {1.6 / B, 0.6 / B};
    for (int g = 0; g < 2; ++g) {
        double prev = INFINITY;
        for (double nodes = 2.0; nodes <= 8.0; nodes *= 2.0) {
            const double e = pair_error(40, gaps[g], 0.005, nodes);
            printf("pair integrals, gap %.2f/B, rep_nodes %.0f: max error / max segment force %.2e\n",
                   gaps[g] * B, nodes, e);
            CHECK(e < prev || e < 1e-9);
            if (g == 0 && nodes == 2.0)
                CHECK(e < 1e-3);
            prev = e;
        }
    }
}

static void test_symmetry(void)
{
    arch_model mo;
    const size_t Q = 60;
    if (!make_model(&mo, Q, 2.0, 0)) {
        CHECK(0);
        return;
    }
    double theta[60], brep[60];
    hairpin(Q, 0.0015, 0.01, theta);
    set_geometry(&mo, theta);
    CHECK(arch_rep_quadrature(&mo, brep, NULL, 0) == 1);
    double F0 = 0.0, F1 = 0.0, M = 0.0, mag = 0.0;
    for (size_t k = 0; k < Q; ++k) {
        F0 += mo.rep_fs[3 * k];
        F1 += mo.rep_fs[3 * k + 1];
        M += mo.rep_fs[3 * k + 2];
        mag += hypot(mo.rep_fs[3 * k], mo.rep_fs[3 * k + 1]) + fabs(mo.rep_fs[3 * k + 2]);
    }
    printf("symmetry: net force (%.2e, %.2e), net moment %.2e, total magnitude %.3e\n", F0, F1, M, mag);
    CHECK(mag > 0.0);
    CHECK(fabs(F0) < 1e-12 * mag && fabs(F1) < 1e-12 * mag && fabs(M) < 1e-12 * mag);
    arch_model_fini(&mo);
}

/* brep of a state theta (repulsion only). */
static void brep_at(arch_model *mo, const double *theta, double *brep)
{
    set_geometry(mo, theta);
    arch_rep_quadrature(mo, brep, NULL, 0);
}

static void test_jacobian(void)
{
    arch_model mo;
    const size_t Q = 40;
    if (!make_model(&mo, Q, 2.0, 1)) {
        CHECK(0);
        return;
    }
    double theta[40], tp[40], bp[40], bm[40], brep[40];
    hairpin(Q, 0.002, 0.01, theta);
    /* bend the base so that the proximal flagellum passes near the head */
    for (size_t k = 0; k < Q; ++k)
        theta[k] += 0.4 * sin(3.0 * (double)k / (double)Q);
    double *B = calloc((Q - 1) * Q, sizeof(double));
    set_geometry(&mo, theta);
    CHECK(arch_rep_quadrature(&mo, brep, B, Q - 1) == 1);
    double big = 0.0, worst = 0.0;
    for (size_t i = 0; i < (Q - 1) * Q; ++i)
        big = fmax(big, fabs(B[i]));
    for (size_t i = 0; i < Q; ++i) {
        const double h = 1e-7;
        memcpy(tp, theta, sizeof tp);
        tp[i] = theta[i] + h;
        brep_at(&mo, tp, bp);
        tp[i] = theta[i] - h;
        brep_at(&mo, tp, bm);
        for (size_t j = 0; j + 1 < Q; ++j)
            worst = fmax(worst, fabs(COLM(B, Q - 1, j, i) - (bp[j] - bm[j]) / (2.0 * h)));
    }
    printf("Jacobian vs central differences: max error %.2e, largest entry %.3e\n", worst, big);
    CHECK(big > 0.0);
    CHECK(worst < 1e-5 * big);
    free(B);
    arch_model_fini(&mo);
}

/* Brute-force head force at the body-frame point (x, y, 0): midpoint rule in (polar, azimuth). */
static void head_brute(const arch_model *mo, double x, double y, double F[2])
{
    const double a = mo->head_a1, b = mo->head_a2, c = mo->head_a3;
    const size_t nt = 3000, np = 6000;
    F[0] = F[1] = 0.0;
    for (size_t i = 0; i < nt; ++i) {
        const double t = ARCH_PI * ((double)i + 0.5) / (double)nt, st = sin(t), ct = cos(t);
        for (size_t j = 0; j < np; ++j) {
            const double p = 2.0 * ARCH_PI * ((double)j + 0.5) / (double)np, sp = sin(p), cp = cos(p);
            const double Y[3] = {mo->head_centre[0] + a * ct, b * st * cp, c * st * sp};
            const double rx = x - Y[0], ry = y - Y[1], rz = -Y[2];
            const double r = sqrt(rx * rx + ry * ry + rz * rz);
            if (r >= mo->rep_cut)
                continue;
            /* |r_t x r_p| for r = (a cos t, b sin t cos p, c sin t sin p) */
            const double nx = b * c * st * ct, ny = a * c * st * st * cp, nz = a * b * st * st * sp;
            const double dA = sqrt(nx * nx + ny * ny + nz * nz) * (ARCH_PI / (double)nt) * (2.0 * ARCH_PI / (double)np);
            const double f = kern(mo, r) / r * dA * mo->rep_rhoH;
            F[0] += f * rx;
            F[1] += f * ry;
        }
    }
}

static void test_head(void)
{
    arch_model mo;
    if (!make_model(&mo, 40, 2.0, 1)) {
        CHECK(0);
        return;
    }
    const double a = mo.head_a1, b = mo.head_a2, B = mo.rep_B;
    const double psis[3] = {0.4, 1.3, 2.4}, hs[3] = {0.5 / B, 1.0 / B, 3.0 / B};
    double worst_g = 0.0, big_g = 0.0, worst_local = 0.0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const double cs = cos(psis[i]), sn = sin(psis[i]), N = hypot(b * cs, a * sn);
            const double x = mo.head_centre[0] + a * cs + hs[j] * b * cs / N;
            const double y = a * 0.0 + b * sn + hs[j] * a * sn / N;
            double F[2], G[4], Fp[2], Fm[2], Gd[4];
            CHECK(arch_rep_head(&mo, x, y, F, G) == 1);
            const double e = 1e-8;
            for (int c = 0; c < 2; ++c) {
                arch_rep_head(&mo, x + (c == 0 ? e : 0.0), y + (c == 1 ? e : 0.0), Fp, Gd);
                arch_rep_head(&mo, x - (c == 0 ? e : 0.0), y - (c == 1 ? e : 0.0), Fm, Gd);
                for (int r = 0; r < 2; ++r) {
                    worst_g = fmax(worst_g, fabs(G[2 * r + c] - (Fp[r] - Fm[r]) / (2.0 * e)));
                    big_g = fmax(big_g, fabs(G[2 * r + c]));
                }
            }
            double Fr[2];
            head_brute(&mo, x, y, Fr);
            const double rel = hypot(F[0] - Fr[0], F[1] - Fr[1]) / hypot(Fr[0], Fr[1]);
            printf("head at psi %.1f, h %.1f/B: local |F| %.4e, surface integral |F| %.4e, rel diff %.3f\n",
                   psis[i], hs[j] * B, hypot(F[0], F[1]), hypot(Fr[0], Fr[1]), rel);
            worst_local = fmax(worst_local, rel);
        }
    printf("head gradient vs central differences: max error %.2e, largest entry %.3e\n", worst_g, big_g);
    CHECK(worst_g < 1e-5 * big_g);
    CHECK(worst_local < 0.15);
    arch_model_fini(&mo);
}

static void test_contact(void)
{
    arch_model mo;
    const size_t Q = 40;
    if (!make_model(&mo, Q, 2.0, 1)) {
        CHECK(0);
        return;
    }
    double z[2 + 40 + 39], x[41], y[41];
    char msg[160];
    memset(z, 0, sizeof z);
    for (size_t p = 0; p < mo.P; ++p)
        z[2 + Q + p] = 1.0;
    /* out along y = 0 to x = 0.6, up by 1e-4, back to x = 0.35 either parallel (arms 1e-4
     * apart: near, not crossing) or sloping down through the outgoing arm (a crossing) */
    for (int cross = 0; cross < 2; ++cross) {
        for (size_t j = 0; j <= 24; ++j) {
            x[j] = 0.025 * (double)j;
            y[j] = 0.0;
        }
        for (size_t j = 25; j <= Q; ++j) {
            const double f = (double)(j - 25) / (double)(Q - 25);
            x[j] = 0.6 - 0.25 * f;
            y[j] = 1e-4 - (cross ? 0.01 * f : 0.0);
        }
        const int got = arch_model_contact(&mo, z, x, y, msg, sizeof msg);
        CHECK_INT_EQ(got, cross);
        if (cross)
            CHECK(strstr(msg, "cross") != NULL);
    }
    /* a path over the head whose segment 6 runs across the outline's top, its joints outside
     * the outline (scaled u = +-0.7) and its chord inside (v = 0.85) or not (v = 1.05) */
    const double a = mo.head_a1, b = mo.head_a2;
    for (int inside = 0; inside < 2; ++inside) {
        const double yc = (inside ? 0.85 : 1.05) * b;
        for (size_t j = 0; j <= 4; ++j) {
            x[j] = 0.025 * (double)j;
            y[j] = 0.0;
        }
        x[5] = 0.1;
        y[5] = 0.2;
        x[6] = -a + 0.7 * a;
        y[6] = yc;
        x[7] = -a - 0.7 * a;
        y[7] = yc;
        for (size_t j = 8; j <= Q; ++j) {
            x[j] = x[7];
            y[j] = 0.3 + 0.01 * (double)(j - 8);
        }
        z[2] = 0.0;
        const int got = arch_model_contact(&mo, z, x, y, msg, sizeof msg);
        CHECK_INT_EQ(got, inside);
        if (inside)
            CHECK(strstr(msg, "enters the head") != NULL);
    }
    arch_model_fini(&mo);
}

int main(int argc, char **argv)
{
    /* test_repulsion [line|pairs|symmetry|jacobian|head|contact]: one part, or all */
    static const struct {
        const char *name;
        void (*fn)(void);
    } parts[] = {{"line", test_line},         {"pairs", test_pairs}, {"symmetry", test_symmetry},
                 {"jacobian", test_jacobian}, {"head", test_head},   {"contact", test_contact}};
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; ++i)
        if (argc < 2 || strcmp(argv[1], parts[i].name) == 0)
            parts[i].fn();
    return check_exit();
}
