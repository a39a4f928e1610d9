/*
 * test_fit_roundtrip.c — the fit proven by round trip (issue 12 item 3): no experimental data
 * set exists here, so a held-out simulation plays the tracked cell.
 *
 *   1. A coarse grid of runs, M in {900, 1300} x kappa_c in {1, 1.5, 2} at (S, rho) = (18, 36.4),
 *      is stored in a fresh database (store_result_build / store_result_put, as a daemon's
 *      worker stores it).
 *   2. The held-out run (M, kappa_c) = (1100, 1.25) — not on the grid, at the centre of one of
 *      its cells — is simulated; its mean |kappa| profile is scaled to l = 45 um, read at 1 um
 *      steps over the proximal 70 % (the distal 30 % "lost by the tracking"), and each point is
 *      multiplied by 1 + 0.05 N(0, 1) (5 % noise).
 *   3. fit_search_store ranks the grid; the refinement (fit_plan_neighbours around the best,
 *      fit_refine_scene, run, stored, fit_ranking_add_row) runs up to two rounds of the eight
 *      neighbours, as `archsim fit` does.
 *   4. With the refined database, a matrix of noise levels (0, 2, 5, 10, 20 %) and tracked
 *      fractions (100, 70, 50, 30 %), 8 noise draws each, is ranked again: how often rank 1 is
 *      the held-out tuple, and the length error.
 *
 * Expected outcome. The search resolution is the finest refinement step on each axis (after two
 * rounds (dM, dkappa_c) = (100, 0.125)); "recovered" is rank 1 within one step of the held-out
 * tuple on both axes. The first round's runs contain the held-out tuple (the bisection of the
 * grid cell) and after refinement rank 1 is recovered with l within 1 um of 45. In the matrix:
 * noise-free, every tracked fraction gives exactly the held-out tuple, l within 0.05 um, rbar
 * below 1e-3; at 2 % noise with >= 50 % tracked all 8 draws are recovered; at 5 % noise with
 * >= 70 % tracked at least 7 of 8, those with |l - 45| < 1 um. The remaining cells (10-20 %
 * noise, 30-50 % tracked) are the method's limits: printed, not asserted (docs/fit.md quotes
 * the table). The draws are a fixed pseudo-random sequence, so the table is reproducible.
 *
 * Scenes: `--preset quick` (default; the default suite) Q = 20, head 2:4, t_end = 80 tau_d
 * (about a second a run); `--preset default` the default accuracy preset, run until periodic
 * (label slow; minutes a run).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "codec.h"
#include "fit_search.h"
#include "store_codec.h"

#define L_TRUE 45.0
#define M_TRUE 1100.0
#define K_TRUE 1.25

static const char *scene_base = NULL; /* JSON text with %g for M and kappa_c */
static const char quick_scene[] =
    "{\"numerics\": {\"Q\": 20, \"head_nf\": 2, \"head_nq\": 4}, \"run\": {\"t_end\": 80},"
    " \"params\": {\"M\": %.17g, \"kappa_c\": %.17g}}";
static const char default_scene[] = "{\"params\": {\"M\": %.17g, \"kappa_c\": %.17g}}";

static unsigned long long rng = 12345;
static double uniform01(void)
{
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return ((double)(rng >> 11) + 0.5) / 9007199254740992.0;
}
static double gauss(void)
{
    return sqrt(-2.0 * log(uniform01())) * cos(2.0 * 3.14159265358979323846 * uniform01());
}

/* Run a scene (JSON text) and store it; the metrics' profile into *prof when non-NULL. */
static int run_and_store(store *st, const char *json, double **prof, size_t *n_prof)
{
    arch_scene sc;
    arch_error err;
    arch_error_clear(&err);
    if (codec_scene_from_text(json, strlen(json), &sc, &err) != ARCH_OK) {
        fprintf(stderr, "scene: %s: %s\n", err.field, err.message);
        return -1;
    }
    arch_result res;
    arch_result_init(&res);
    arch_run(&sc, NULL, &res);
    char key[65], lineage[72];
    char *canon = codec_scene_canonical(&sc);
    int rc = -1;
    store_result row;
    if (canon && codec_scene_lineage(&sc, lineage) == ARCH_OK &&
        codec_cache_key(&sc, NULL, key) == ARCH_OK &&
        store_result_build(key, canon, lineage, &sc, &res, &row) == ARCH_OK) {
        store_error serr;
        rc = store_result_put(st, &row, &serr) == STORE_OK ? 0 : -1;
        store_result_fini(&row);
    }
    printf("  run M=%g kappa_c=%g: %s, %zu beats, beating %d\n", sc.params.M, sc.params.kappa_c,
           arch_status_name(res.status), res.metrics.beats_simulated, res.metrics.beating);
    if (prof) {
        *n_prof = res.metrics.n_curvature;
        *prof = malloc(*n_prof * sizeof **prof);
        memcpy(*prof, res.metrics.mean_abs_curvature, *n_prof * sizeof **prof);
    }
    free(canon);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return rc;
}

static char *scene_text(double M, double k)
{
    size_t n = strlen(scene_base) + 64;
    char *t = malloc(n);
    snprintf(t, n, scene_base, M, k);
    return t;
}

/* The tracked profile: the held-out profile at l, 1 um steps over frac of it, noise sigma. */
static void make_tracked(const double *k, size_t n, double frac, double sigma, fit_profile *p)
{
    size_t m = (size_t)floor(frac * L_TRUE) + 1;
    p->n = m;
    p->s_um = malloc(m * sizeof *p->s_um);
    p->kappa_per_um = malloc(m * sizeof *p->kappa_per_um);
    for (size_t i = 0; i < m; ++i) {
        double u = (double)i, x = u / L_TRUE * (double)(n - 1);
        size_t j = (size_t)floor(x);
        j = j >= n - 1 ? n - 2 : j;
        double w = x - (double)j, v = ((1 - w) * k[j] + w * k[j + 1]) / L_TRUE;
        v *= 1.0 + sigma * gauss();
        p->s_um[i] = u;
        p->kappa_per_um[i] = v > 0.0 ? v : 0.0;
    }
}

static int is_true(const fit_candidate *c)
{
    return fabs(c->M - M_TRUE) < 1e-9 && fabs(c->kappa_c - K_TRUE) < 1e-12;
}

/* Within the search resolution: one step of the finest refinement grid on each axis. */
static double res_M = 0.0, res_k = 0.0;
static int is_near(const fit_candidate *c)
{
    return fabs(c->M - M_TRUE) <= res_M * (1 + 1e-9) && fabs(c->kappa_c - K_TRUE) <= res_k * (1 + 1e-9);
}

int main(int argc, char **argv)
{
    int slow = argc > 2 && strcmp(argv[1], "--preset") == 0 && strcmp(argv[2], "default") == 0;
    scene_base = slow ? default_scene : quick_scene;
    codec_global_init();
    char dir[] = "/tmp/archsim_fit_rt_XXXXXX";
    if (!mkdtemp(dir))
        return 1;
    char path[300];
    snprintf(path, sizeof path, "%s/t.db", dir);
    store_config cfg = {.path = path};
    store *st = NULL;
    store_error serr;
    CHECK_INT_EQ(store_open(&cfg, &st, &serr), STORE_OK);
    if (!st)
        return check_exit();

    printf("coarse grid (%s scenes):\n", slow ? "default preset" : "quick");
    const double Ms[2] = {900, 1300}, Ks[3] = {1.0, 1.5, 2.0};
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 3; ++j) {
            char *t = scene_text(Ms[i], Ks[j]);
            CHECK_INT_EQ(run_and_store(st, t, NULL, NULL), 0);
            free(t);
        }
    printf("held-out target:\n");
    double *target = NULL;
    size_t n_target = 0;
    /* the target is simulated apart and not stored: the fit must schedule it itself */
    {
        char tdb[320];
        snprintf(tdb, sizeof tdb, "%s/target.db", dir);
        store_config tc = {.path = tdb};
        store *ts = NULL;
        CHECK_INT_EQ(store_open(&tc, &ts, &serr), STORE_OK);
        char *t = scene_text(M_TRUE, K_TRUE);
        CHECK_INT_EQ(run_and_store(ts, t, &target, &n_target), 0);
        free(t);
        store_close(ts);
    }

    fit_opts o;
    fit_opts_default(&o);
    fit_profile exp;
    fit_profile_init(&exp);
    make_tracked(target, n_target, 0.7, 0.05, &exp);
    fit_ranking r;
    fit_ranking_init(&r);
    CHECK_INT_EQ(fit_search_store(st, &exp, &o, &r, &serr), STORE_OK);
    CHECK(r.n > 0);
    if (r.n == 0)
        return check_exit();
    printf("coarse best: M=%g kappa_c=%g l=%.2f R=%.4f (of %zu candidates)\n", r.c[0].M,
           r.c[0].kappa_c, r.c[0].score.l_um, r.c[0].score.rbar, r.n);
    int round1_has_true = 0;
    fit_visited vs = {0};
    for (int round = 0; round < 2; ++round) {
        fit_round rd;
        arch_error err;
        CHECK_INT_EQ(fit_round_plan(st, &r, &vs, 100, 0.25, 8, &rd, &err), ARCH_OK);
        res_M = rd.dM;
        res_k = rd.dk;
        printf("refinement round %d around M=%g kappa_c=%g, steps (%g, %g), %zu runs:\n",
               round + 1, r.c[0].M, r.c[0].kappa_c, rd.dM, rd.dk, rd.n);
        CHECK_INT_EQ(rd.n, 8);
        for (size_t i = 0; i < rd.n; ++i) {
            round1_has_true |= round == 0 && fabs(rd.pts[i].M - M_TRUE) < 1e-9 &&
                               fabs(rd.pts[i].kappa_c - K_TRUE) < 1e-12;
            CHECK_INT_EQ(run_and_store(st, rd.scenes[i], NULL, NULL), 0);
        }
        size_t missing = 1;
        CHECK_INT_EQ(fit_round_collect(st, &rd, &exp, &o, &r, &missing), ARCH_OK);
        CHECK_INT_EQ(missing, 0); /* each planned key is the key of the run it names */
        fit_round_fini(&rd);
        printf("after round %d: best M=%g kappa_c=%g l=%.2f R=%.4f\n", round + 1, r.c[0].M,
               r.c[0].kappa_c, r.c[0].score.l_um, r.c[0].score.rbar);
    }
    fit_visited_fini(&vs);
    CHECK(round1_has_true);
    CHECK(is_near(&r.c[0]));
    CHECK_NEAR(r.c[0].score.l_um, L_TRUE, 1.0);
    fit_ranking_fini(&r);
    fit_profile_fini(&exp);

    /* The limits: noise x tracked fraction against the refined database. */
    const double noise[5] = {0.0, 0.02, 0.05, 0.10, 0.20}, frac[4] = {1.0, 0.7, 0.5, 0.3};
    const int draws = 8;
    printf("\nrank 1 within the search resolution (|dM| <= %g, |dkappa_c| <= %g of (%g, %g)) / "
           "exactly the held-out tuple, of %d draws; worst |l - %g| um among those within; "
           "median rbar of rank 1\n", res_M, res_k, M_TRUE, K_TRUE, draws, L_TRUE);
    printf("| noise | tracked 100 %% | 70 %% | 50 %% | 30 %% |\n|---|---|---|---|---|\n");
    for (int a = 0; a < 5; ++a) {
        printf("| %g %% |", 100 * noise[a]);
        for (int b = 0; b < 4; ++b) {
            int near = 0, exact = 0;
            double worst_l = 0.0, rb[8];
            int nd = noise[a] == 0.0 ? 1 : draws; /* every noise-free draw is the same */
            for (int d = 0; d < nd; ++d) {
                fit_profile p;
                fit_profile_init(&p);
                make_tracked(target, n_target, frac[b], noise[a], &p);
                fit_ranking rr;
                fit_ranking_init(&rr);
                CHECK_INT_EQ(fit_search_store(st, &p, &o, &rr, &serr), STORE_OK);
                int ok = rr.n > 0 && is_near(&rr.c[0]);
                exact += rr.n > 0 && is_true(&rr.c[0]);
                rb[d] = rr.n > 0 ? rr.c[0].score.rbar : NAN;
                if (ok) {
                    ++near;
                    worst_l = fmax(worst_l, fabs(rr.c[0].score.l_um - L_TRUE));
                }
                if (noise[a] == 0.0) {
                    CHECK(rr.n > 0 && is_true(&rr.c[0]));
                    CHECK_NEAR(rr.n ? rr.c[0].score.l_um : 0, L_TRUE, 0.05);
                    CHECK_NEAR(rb[d], 0.0, 1e-3);
                }
                fit_ranking_fini(&rr);
                fit_profile_fini(&p);
            }
            for (int i = 1; i < nd; ++i) /* median by insertion sort */
                for (int j = i; j > 0 && rb[j] < rb[j - 1]; --j) {
                    double t = rb[j];
                    rb[j] = rb[j - 1];
                    rb[j - 1] = t;
                }
            printf(" %d/%d, %d exact, %.2f um, %.3f |", near, nd, exact, worst_l, rb[nd / 2]);
            if (noise[a] > 0.0 && noise[a] <= 0.02 && frac[b] >= 0.5)
                CHECK_INT_EQ(near, nd);
            if (noise[a] > 0.02 && noise[a] <= 0.05 && frac[b] >= 0.7) {
                CHECK(near >= nd - 1);
                CHECK_NEAR(worst_l, 0.0, 1.0);
            }
        }
        printf("\n");
    }
    free(target);
    store_close(st);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return check_exit();
}
