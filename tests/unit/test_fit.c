/*
 * test_fit.c — unit tests of src/fit's maths and input tables (fit.h).
 *
 * Expected outcomes:
 *   - Profile CSV: a good table is read exactly; each bad table is refused with the column in
 *     err.field and the line in the message: non-monotone arclength (line 4, s_um), a NaN and an
 *     "inf" cell, a ragged row, a negative curvature, too few rows, a simulation's s_L header
 *     (field "units"), an empty file.
 *   - Shapes CSV: frames out of order, points out of order, a repeated point, a frame of 3
 *     points are refused naming frame / point / x_um.
 *   - Curvature from shapes (tangent-angle line over a window): on a circle arc of radius 20 um
 *     (kappa = 0.05/um), 0.5 um point spacing, without noise every point within 1e-5/um (the
 *     chord-length arclength overestimates kappa by ds^2 / 24 R^2 = 2.6e-5 relative); with
 *     0.05 um point noise (angle noise 0.14 rad per chord, a per-frame kappa scatter of about
 *     half of kappa at a 5 um window), the mean |kappa| over 40 frames: averaged over the points
 *     a window away from the ends within 3 % of 0.05 (no systematic bias at this signal to
 *     noise), every such point within 15 % (the sampling scatter, about 8 % per point), the
 *     end points (one-sided windows) within 25 %; on a sine y = A sin(2 pi x / lambda)
 *     (A = 3 um, lambda = 25 um, peak kappa 0.19/um) the signed curvature within 0.02/um of the
 *     analytic value at every point at least a window from the ends (the window's attenuation,
 *     about (pi w / lambda)^2 / 6 = 6.6 % of the peak at w = 5 um, is the bulk of it) and within
 *     0.006/um with w = 2 um (there the point spacing's discretisation is most of it).
 *   - Scoring: a simulated profile scaled at l = 45 um and read at points recovers l within
 *     0.01 um with ssd ~ 0 and rbar ~ 0, also when only the proximal 70 % is tracked; at
 *     l_max below the tracked length nothing is feasible; rbar matches its definition on a
 *     hand-computed case.
 *   - Refinement plan: on a 2 x 2 family grid the steps are half the grid spacing and the
 *     eight neighbours include the held-out centre (700, 2); another family's points do not
 *     count; a family member nearer than the spacing halves the step on its axes; a lone
 *     point uses the default steps.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "fit.h"

#define PI 3.14159265358979323846

/* Deterministic N(0, 1) by Box-Muller over a 64-bit LCG. */
static unsigned long long rng = 42;
static double uniform01(void)
{
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return ((double)(rng >> 11) + 0.5) / 9007199254740992.0;
}
static double gauss(void)
{
    return sqrt(-2.0 * log(uniform01())) * cos(2.0 * PI * uniform01());
}

static void expect_profile_error(const char *text, const char *field, const char *line_tag)
{
    fit_profile p;
    arch_error err;
    arch_error_clear(&err);
    arch_status rc = fit_profile_parse_csv(text, strlen(text), &p, &err);
    CHECK_INT_EQ(rc, ARCH_EINVAL);
    CHECK_STR_EQ(err.field, field);
    CHECK(strstr(err.message, line_tag) != NULL);
    if (!strstr(err.message, line_tag))
        fprintf(stderr, "  message: %s\n", err.message);
    CHECK_INT_EQ(p.n, 0);
    fit_profile_fini(&p);
}

static void test_profile_csv(void)
{
    const char *good = "s_um,mean_abs_kappa_per_um\r\n0,0.01\r\n1.5,0.02\r\n3, 0.03\r\n4.5,0.05\n\n";
    fit_profile p;
    arch_error err;
    CHECK_INT_EQ(fit_profile_parse_csv(good, strlen(good), &p, &err), ARCH_OK);
    CHECK_INT_EQ(p.n, 4);
    CHECK(p.n == 4 && p.s_um[3] == 4.5 && p.kappa_per_um[2] == 0.03);
    fit_profile_fini(&p);
    fit_profile_fini(&p); /* twice is allowed */

    expect_profile_error("s_um,mean_abs_kappa_per_um\n0,0.1\n2,0.1\n1,0.1\n3,0.1\n", "s_um",
                         "line 4");
    expect_profile_error("s_um,mean_abs_kappa_per_um\n0,0.1\n2,nan\n3,0.1\n4,0.1\n",
                         "mean_abs_kappa_per_um", "line 3");
    expect_profile_error("s_um,mean_abs_kappa_per_um\n0,0.1\ninf,0.1\n3,0.1\n4,0.1\n", "s_um",
                         "line 3");
    expect_profile_error("s_um,mean_abs_kappa_per_um\n0,0.1\n2,0.1,7\n3,0.1\n4,0.1\n",
                         "mean_abs_kappa_per_um", "line 3");
    expect_profile_error("s_um,mean_abs_kappa_per_um\n0,0.1\n2,-0.1\n3,0.1\n4,0.1\n",
                         "mean_abs_kappa_per_um", "line 3");
    expect_profile_error("s_um,mean_abs_kappa_per_um\n0,0.1\n2,0.1\n3,0.1\n", "s_um", "at least");
    expect_profile_error("s_L,mean_abs_kappa_per_L\n0,1\n0.1,2\n0.2,3\n0.3,4\n", "units",
                         "line 1");
    expect_profile_error("", "header", "line 1");
    expect_profile_error("s_um,mean_abs_kappa_per_um\n0,0.1\n\n2,0.1\n3,0.1\n4,0.1\n", "s_um",
                         "line 4");
}

static void expect_shapes_error(const char *text, const char *field, const char *line_tag)
{
    fit_shapes sh;
    arch_error err;
    arch_error_clear(&err);
    CHECK_INT_EQ(fit_shapes_parse_csv(text, strlen(text), &sh, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, field);
    CHECK(strstr(err.message, line_tag) != NULL);
    if (!strstr(err.message, line_tag))
        fprintf(stderr, "  message: %s\n", err.message);
    fit_shapes_fini(&sh);
}

static void test_shapes_csv(void)
{
    const char *good = "frame,point,x_um,y_um\n0,0,0,0\n0,1,1,0\n0,2,2,0.1\n0,3,3,0.3\n"
                       "2,0,0,0\n2,1,1,0\n2,2,2,-0.1\n2,3,3,-0.3\n2,4,4,-0.6\n";
    fit_shapes sh;
    arch_error err;
    CHECK_INT_EQ(fit_shapes_parse_csv(good, strlen(good), &sh, &err), ARCH_OK);
    CHECK_INT_EQ(sh.n_frames, 2);
    CHECK_INT_EQ(sh.n_points, 9);
    CHECK(sh.n_frames == 2 && sh.start[1] == 4 && sh.start[2] == 9 && sh.frame_id[1] == 2);
    fit_shapes_fini(&sh);

    expect_shapes_error("frame,point,x_um,y_um\n1,0,0,0\n1,1,1,0\n1,2,2,0\n1,3,3,0\n0,0,0,0\n",
                        "frame", "line 6");
    expect_shapes_error("frame,point,x_um,y_um\n0,0,0,0\n0,2,1,0\n0,1,2,0\n0,3,3,0\n", "point",
                        "line 3");
    expect_shapes_error("frame,point,x_um,y_um\n0,0,0,0\n0,1,1,0\n0,2,1,0\n0,3,3,0\n", "x_um",
                        "line 4");
    expect_shapes_error("frame,point,x_um,y_um\n0,0,0,0\n0,1,1,0\n0,2,2,0\n1,0,0,0\n", "point",
                        "line 2");
    expect_shapes_error("frame,point,x_um,y_um\n0,0,0,0\n0,1,1,x\n0,2,2,0\n0,3,3,0\n", "y_um",
                        "line 3");
    expect_shapes_error("frame,point,x,y\n0,0,0,0\n", "header", "line 1");
}

/* nf frames of points every ds along the curve (x(t), y(t)) given by fn, with noise sigma. */
typedef void (*curve_fn)(double u, double *x, double *y);

static void arc20(double u, double *x, double *y) /* u: arclength in um on a circle of R 20 */
{
    *x = 20.0 * sin(u / 20.0);
    *y = 20.0 * (1.0 - cos(u / 20.0));
}

static void make_shapes(fit_shapes *sh, curve_fn fn, size_t nf, size_t np, double ds, double sigma)
{
    fit_shapes_init(sh);
    sh->n_frames = nf;
    sh->n_points = nf * np;
    sh->start = malloc((nf + 1) * sizeof *sh->start);
    sh->frame_id = malloc(nf * sizeof *sh->frame_id);
    sh->x_um = malloc(nf * np * sizeof(double));
    sh->y_um = malloc(nf * np * sizeof(double));
    for (size_t f = 0; f < nf; ++f) {
        sh->start[f] = f * np;
        sh->frame_id[f] = (long)f;
        for (size_t i = 0; i < np; ++i) {
            double x, y;
            fn((double)i * ds, &x, &y);
            sh->x_um[f * np + i] = x + sigma * gauss();
            sh->y_um[f * np + i] = y + sigma * gauss();
        }
    }
    sh->start[nf] = nf * np;
}

static void test_circle(void)
{
    fit_shapes sh;
    fit_curvature_opts o;
    fit_curvature_opts_default(&o);
    make_shapes(&sh, arc20, 1, 81, 0.5, 0.0); /* 40 um of arc */
    fit_profile p;
    arch_error err;
    CHECK_INT_EQ(fit_shapes_profile(&sh, &o, &p, &err), ARCH_OK);
    double worst = 0.0;
    for (size_t j = 0; j < p.n; ++j)
        worst = fmax(worst, fabs(p.kappa_per_um[j] - 0.05));
    printf("circle R 20 um, no noise: %zu points, worst |kappa - 0.05| = %.3g /um\n", p.n, worst);
    CHECK(p.n >= 39);
    CHECK_NEAR(worst, 0.0, 1e-5); /* chords are shorter than the arc: kappa (1 + ds^2 / 24 R^2) */
    fit_profile_fini(&p);
    fit_shapes_fini(&sh);

    make_shapes(&sh, arc20, 40, 81, 0.5, 0.05);
    CHECK_INT_EQ(fit_shapes_profile(&sh, &o, &p, &err), ARCH_OK);
    worst = 0.0;
    double worst_end = 0.0, bias = 0.0;
    size_t n_in = 0;
    for (size_t j = 0; j < p.n; ++j) {
        double e = p.kappa_per_um[j] / 0.05 - 1.0;
        if (p.s_um[j] >= o.window_um && p.s_um[j] <= 40.0 - o.window_um) {
            worst = fmax(worst, fabs(e));
            bias += e;
            ++n_in;
        } else {
            worst_end = fmax(worst_end, fabs(e));
        }
    }
    printf("circle R 20 um, noise 0.05 um, 40 frames: interior worst relative error %.3g (mean "
           "%+.3g), ends %.3g\n", worst, bias / (double)n_in, worst_end);
    CHECK_NEAR(bias / (double)n_in, 0.0, 0.03);
    CHECK_NEAR(worst, 0.0, 0.15);
    CHECK_NEAR(worst_end, 0.0, 0.25);
    fit_profile_fini(&p);
    fit_shapes_fini(&sh);
}

static void test_sine(void)
{
    const double A = 3.0, lam = 25.0, k = 2.0 * PI / lam, dx = 0.25;
    const size_t n = 241; /* x in [0, 60] */
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *s = malloc(n * sizeof *s);
    double *kap = malloc(n * sizeof *kap);
    for (size_t i = 0; i < n; ++i) {
        x[i] = (double)i * dx;
        y[i] = A * sin(k * x[i]);
    }
    s[0] = 0.0;
    for (size_t i = 1; i < n; ++i)
        s[i] = s[i - 1] + hypot(x[i] - x[i - 1], y[i] - y[i - 1]);
    const double windows[2] = {5.0, 2.0}, tol[2] = {0.02, 0.006};
    for (int w = 0; w < 2; ++w) {
        arch_error err;
        CHECK_INT_EQ(fit_curve_curvature(x, y, n, windows[w], s, n, kap, &err), ARCH_OK);
        double worst = 0.0;
        for (size_t i = 0; i < n; ++i) {
            if (s[i] < windows[w] || s[i] > s[n - 1] - windows[w])
                continue;
            double yp = A * k * cos(k * x[i]), ypp = -A * k * k * sin(k * x[i]);
            double exact = ypp / pow(1.0 + yp * yp, 1.5);
            worst = fmax(worst, fabs(kap[i] - exact));
        }
        printf("sine A 3 um, lambda 25 um (peak kappa %.3f /um), window %g um: worst |error| "
               "%.4f /um\n", A * k * k, windows[w], worst);
        CHECK_NEAR(worst, 0.0, tol[w]);
    }
    free(x);
    free(y);
    free(s);
    free(kap);
}

static void test_score(void)
{
    /* A simulated profile on s = j/20 (in L, 1/L) */
    const size_t Q = 20;
    double sL[21], kL[21];
    for (size_t j = 0; j <= Q; ++j) {
        sL[j] = (double)j / (double)Q;
        kL[j] = 1.5 + 8.0 * sL[j] * sL[j] * (j < Q ? 1.0 : 0.0);
    }
    const double l = 45.0;
    for (int trunc = 0; trunc < 2; ++trunc) {
        double frac = trunc ? 0.7 : 1.0;
        fit_profile p;
        size_t m = 30;
        p.n = m;
        p.s_um = malloc(m * sizeof(double));
        p.kappa_per_um = malloc(m * sizeof(double));
        for (size_t i = 0; i < m; ++i) {
            double u = frac * l * (double)i / (double)(m - 1) * 0.999; /* inside one segment */
            size_t j = (size_t)floor(u / l * Q);
            double w = u / l * Q - (double)j;
            p.s_um[i] = u;
            p.kappa_per_um[i] = ((1 - w) * kL[j] + w * kL[j + 1]) / l;
        }
        fit_opts o;
        fit_opts_default(&o);
        fit_score sc;
        CHECK_INT_EQ(fit_score_best(sL, kL, Q + 1, &p, &o, &sc), 0);
        printf("score, tracked %.0f %%: l = %.4f um, ssd %.3g, rbar %.3g\n", 100 * frac, sc.l_um,
               sc.ssd, sc.rbar);
        CHECK_NEAR(sc.l_um, l, 0.01);
        CHECK_NEAR(sc.rbar, 0.0, 1e-3);
        /* rbar by its definition at l = 50 */
        fit_score s50;
        CHECK_INT_EQ(fit_score_at(sL, kL, Q + 1, &p, 50.0, &s50), 0);
        double num = 0, den = 0;
        for (size_t i = 0; i < m; ++i) {
            double u = p.s_um[i] / 50.0 * Q;
            size_t j = (size_t)floor(u);
            double w = u - (double)j, ks = ((1 - w) * kL[j] + w * kL[j + 1]) / 50.0;
            num += (ks - p.kappa_per_um[i]) * (ks - p.kappa_per_um[i]);
            den += ks * ks;
        }
        CHECK_REL(s50.rbar, sqrt(num) / sqrt(den), 1e-12);
        CHECK_REL(s50.ssd, num, 1e-12);
        /* lengths that cannot hold the tracked profile */
        o.l_min_um = 10.0;
        o.l_max_um = frac * l * 0.9;
        CHECK_INT_EQ(fit_score_best(sL, kL, Q + 1, &p, &o, &sc), -1);
        fit_profile_fini(&p);
    }
    fit_opts o;
    fit_opts_default(&o);
    o.l_max_um = 20.0;
    arch_error err;
    CHECK_INT_EQ(fit_opts_validate(&o, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "l_max_um");
}

static void test_plan(void)
{
    fit_candidate c[5];
    memset(c, 0, sizeof c);
    const double M[4] = {500, 900, 500, 900}, K[4] = {1.5, 1.5, 2.5, 2.5};
    for (int i = 0; i < 4; ++i) {
        c[i].M = M[i];
        c[i].kappa_c = K[i];
        strcpy(c[i].family, "a");
        snprintf(c[i].key, sizeof c[i].key, "k%d", i);
    }
    c[4].M = 700;
    c[4].kappa_c = 2.0;
    strcpy(c[4].family, "b"); /* another family: not stored for family a */
    fit_point pts[8];
    size_t n;
    double dM, dk;
    fit_plan_neighbours(c, 5, 3, 100, 0.25, pts, &n, &dM, &dk);
    CHECK_NEAR(dM, 200.0, 0.0);
    CHECK_NEAR(dk, 0.5, 0.0);
    CHECK_INT_EQ(n, 8);
    int has = 0;
    for (size_t i = 0; i < n; ++i)
        has |= pts[i].M == 700 && pts[i].kappa_c == 2.0;
    CHECK(has);
    /* a family member nearer than the grid spacing halves the step on its axis */
    strcpy(c[4].family, "a");
    c[4].M = 800;
    fit_plan_neighbours(c, 5, 3, 100, 0.25, pts, &n, &dM, &dk);
    CHECK_NEAR(dM, 50.0, 0.0);
    CHECK_NEAR(dk, 0.25, 0.0);
    /* a lone point uses the defaults */
    fit_plan_neighbours(c, 1, 0, 100, 0.25, pts, &n, &dM, &dk);
    CHECK_NEAR(dM, 100.0, 0.0);
    CHECK_NEAR(dk, 0.25, 0.0);
    CHECK_INT_EQ(n, 8);
}

int main(void)
{
    test_profile_csv();
    test_shapes_csv();
    test_circle();
    test_sine();
    test_score();
    test_plan();
    return check_exit();
}
