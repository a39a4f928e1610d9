/*
 * test_stability.c — the hard-case suite (issue 5): corners and edges of the paper's parameter
 * box S in [12, 18], rho in [18.2, 36.4], M in [100, 2000], kappa_c in [1, 10]; large kappa_c
 * with large M where the flagellum wraps towards the head and the repulsion must act; very fine
 * discretisations and very tight tolerances; a nearly straight initial shape; an initial shape
 * that already touches itself.
 *
 * Usage: test_stability CASE | --list | --all. For each case the run must
 *   - end in a classified result or a named failure (never internal/nomem/invalid) within its
 *     wall budget;
 *   - store no NaN or Inf: every sample and the final state finite, and the result JSON free of
 *     NaN/Infinity tokens (undefined metrics are null);
 *   - keep the swimmer force- and moment-free at every RHS to 1e-9 (free anchor);
 *   - keep every segment of length exactly ds (inextensible by construction) to 1e-12;
 *   - give a bitwise identical record when run twice;
 *   - (cases marked "refine") change its metrics continuously when Q doubles: the period and
 *     the mean |kappa| profile move by less than 15 %.
 * A summary line per case: stop reason, class, beats, wall, steps, error-test and convergence
 * failures, min distances.
 */
#include <stdlib.h>
#include <string.h>

#include "arch_int.h"
#include "check.h"
#include "codec.h"

typedef struct {
    const char *name;
    double S, rho, M, kappa_c;
    size_t Q, nf, nq;
    double rtol, t_end, wall;
    int shape;  /* 0 parabola, 1 nearly straight, 2 touching hairpin */
    int refine; /* also run at 2Q and compare */
    int segrep; /* params.rep_distance = segment */
} stab_case;

#define SMALL 20, 2, 6
#define DEFAULT 40, 4, 10
static const stab_case cases[] = {
    /* quick: CI */
    {"corner_low", 12, 18.2, 100, 1, SMALL, 1e-4, 60, 120, 0, 0, 0},
    {"corner_high", 18, 36.4, 2000, 10, SMALL, 1e-4, 60, 120, 0, 0, 0},
    {"corner_mixed", 12, 36.4, 2000, 1, SMALL, 1e-4, 60, 120, 0, 0, 0},
    {"wrap_towards_head", 18, 36.4, 1900, 5, SMALL, 1e-4, 60, 120, 0, 0, 0},
    {"nearly_straight", 18, 36.4, 900, 1.5, SMALL, 1e-4, 40, 120, 1, 0, 0},
    {"touching_start", 18, 36.4, 900, 1.5, DEFAULT, 1e-4, 5, 120, 2, 0, 0},
    {"tight_tolerance", 18, 36.4, 900, 1.5, SMALL, 1e-9, 5, 240, 0, 0, 0},
    {"fig1_refine", 18, 36.4, 900, 1.5, SMALL, 1e-5, 150, 300, 0, 1, 0},
    {"segment_repulsion_high", 18, 36.4, 2000, 10, SMALL, 1e-4, 60, 240, 0, 0, 1},
    /* slow: the 16 corners at the default discretisation, the wrap case, Q = 160 */
    {"slow_corner_0000", 12, 18.2, 100, 1, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_0001", 12, 18.2, 100, 10, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_0010", 12, 18.2, 2000, 1, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_0011", 12, 18.2, 2000, 10, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_0100", 12, 36.4, 100, 1, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_0101", 12, 36.4, 100, 10, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_0110", 12, 36.4, 2000, 1, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_0111", 12, 36.4, 2000, 10, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_1000", 18, 18.2, 100, 1, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_1001", 18, 18.2, 100, 10, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_1010", 18, 18.2, 2000, 1, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_1011", 18, 18.2, 2000, 10, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_1100", 18, 36.4, 100, 1, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_1101", 18, 36.4, 100, 10, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_1110", 18, 36.4, 2000, 1, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_corner_1111", 18, 36.4, 2000, 10, DEFAULT, 1e-4, 200, 900, 0, 0, 0},
    {"slow_wrap_default", 18, 36.4, 1900, 5, DEFAULT, 1e-4, 200, 900, 0, 1, 0},
    {"slow_segment_repulsion_mixed", 12, 18.2, 2000, 1, DEFAULT, 1e-4, 20, 900, 0, 0, 1},
    {"slow_segment_wrap", 18, 36.4, 1900, 5, DEFAULT, 1e-4, 200, 1800, 0, 0, 1},
    {"slow_fine_q160", 18, 36.4, 900, 1.5, 160, 4, 10, 1e-6, 20, 3600, 0, 0, 0},
};
#define N_CASES (sizeof cases / sizeof cases[0])

static void make_scene(const stab_case *c, size_t Q, arch_scene *sc)
{
    arch_scene_init(sc);
    sc->params.S = c->S;
    sc->params.rho = c->rho;
    sc->params.M = c->M;
    sc->params.kappa_c = c->kappa_c;
    sc->numerics.Q = Q;
    sc->numerics.head_nf = c->nf;
    sc->numerics.head_nq = c->nq;
    sc->numerics.rtol = c->rtol;
    sc->numerics.atol = c->rtol * 1e-2;
    sc->run.t_end = c->t_end;
    sc->run.output_dt = c->t_end > 20 ? 0.1 : 0.02;
    sc->run.wall_budget = c->wall;
    if (c->segrep)
        sc->params.rep_distance = ARCH_REP_DIST_SEGMENT;
    if (c->shape == 1)
        sc->run.parabola_a = 1e-4;
    if (c->shape == 2) {
        /* a hairpin whose arms are 0.032 apart (inside the cut-off 4 eps = 0.04) */
        sc->run.initial = ARCH_INITIAL_USER;
        sc->initial.n_theta = Q;
        sc->initial.theta = malloc(Q * sizeof(double));
        const double r = 0.016, arc = ARCH_PI * r, ds = 1.0 / (double)Q, s0 = 0.5 * (1.0 - arc);
        for (size_t k = 0; k < Q; ++k) {
            const double s = ((double)k + 0.5) * ds;
            sc->initial.theta[k] = s < s0 ? 0.0 : (s < s0 + arc ? (s - s0) / r : ARCH_PI);
        }
        sc->initial.x0[0] = -0.5;
    }
}

static int finite_all(const double *v, size_t n)
{
    for (size_t i = 0; i < n; ++i)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

/* Bitwise equal records. A wall-clock budget ends a run at a point that depends on how fast the
 * machine was, so when either run ended on it only the samples both have must agree (and do: the
 * budget is read after each step and changes nothing before the end). */
static int same_record(const arch_result *a, const arch_result *b)
{
    const arch_samples *x = &a->samples, *y = &b->samples;
    const int wall = a->status == ARCH_EWALL || b->status == ARCH_EWALL;
    if (!wall && (x->n != y->n || a->status != b->status || a->t_final != b->t_final))
        return 0;
    const size_t n = x->n < y->n ? x->n : y->n;
    if (n == 0 || x->Q != y->Q)
        return 0;
    return memcmp(x->theta, y->theta, n * x->Q * sizeof(double)) == 0 &&
           memcmp(x->m, y->m, n * (x->Q - 1) * sizeof(double)) == 0 &&
           memcmp(x->x0, y->x0, n * sizeof(double)) == 0 &&
           memcmp(x->y0, y->y0, n * sizeof(double)) == 0;
}

static void check_result(const stab_case *c, const arch_scene *sc, const arch_result *r)
{
    const arch_samples *s = &r->samples;
    const size_t Q = s->Q;
    /* a classified result or a named failure */
    CHECK(r->status != ARCH_EINTERNAL && r->status != ARCH_ENOMEM && r->status != ARCH_EINVAL);
    CHECK(s->n >= 1);
    /* nothing non-finite stored */
    CHECK(finite_all(s->t, s->n) && finite_all(s->x0, s->n) && finite_all(s->y0, s->n));
    CHECK(finite_all(s->theta, s->n * Q) && finite_all(s->m, s->n * (Q - 1)));
    CHECK(finite_all(s->x, s->n * (Q + 1)) && finite_all(s->y, s->n * (Q + 1)));
    CHECK(r->z_final && finite_all(r->z_final, r->n_state));
    char *text = NULL;
    json_t *j = codec_result_to_json(sc, r);
    CHECK(j != NULL);
    if (j) {
        text = json_dumps(j, JSON_COMPACT);
        CHECK(text && !strstr(text, "NaN") && !strstr(text, "Infinity"));
        json_decref(j);
    }
    free(text);
    /* force- and moment-free at every RHS */
    CHECK(r->diag.max_force_imbalance < 1e-9);
    CHECK(r->diag.max_moment_imbalance < 1e-9);
    /* inextensible: every segment exactly ds long */
    double worst = 0.0;
    for (size_t i = 0; i < s->n; ++i)
        for (size_t k = 0; k < Q; ++k) {
            const double dx = s->x[i * (Q + 1) + k + 1] - s->x[i * (Q + 1) + k];
            const double dy = s->y[i * (Q + 1) + k + 1] - s->y[i * (Q + 1) + k];
            worst = fmax(worst, fabs(sqrt(dx * dx + dy * dy) - 1.0 / (double)Q));
        }
    CHECK(worst < 1e-12);
    (void)c;
}

static void summary(const stab_case *c, size_t Q, const arch_result *r)
{
    printf("| %s | Q=%zu | %s | %s | %s | %zu | %.1f | %.1f | %ld | %ld | %ld | %.4f | %.4f |\n",
           c->name, Q, arch_status_name(r->status),
           arch_stop_reason_name((arch_stop_reason)r->stop_reason),
           arch_beat_class_name((arch_beat_class)r->metrics.beat_class), r->metrics.beats_simulated,
           r->t_final, r->cost.wall, r->cost.steps, r->cost.err_test_fails, r->cost.nonlin_conv_fails,
           r->diag.min_dist_flag, r->diag.min_dist_head);
    if (r->status != ARCH_OK)
        printf("|   | %s |\n", r->error.message);
    fflush(stdout);
}

static double rel_l2(const arch_metrics *a, const arch_metrics *b)
{
    /* profiles on s_j = j/Q for two Q; compare at the coarse points */
    const size_t na = a->n_curvature, nb = b->n_curvature;
    if (na < 2 || nb < 2 || !a->mean_abs_curvature || !b->mean_abs_curvature)
        return INFINITY;
    const size_t step = (nb - 1) / (na - 1);
    double num = 0.0, den = 0.0;
    for (size_t j = 0; j < na; ++j) {
        const double d = a->mean_abs_curvature[j] - b->mean_abs_curvature[j * step];
        num += d * d;
        den += b->mean_abs_curvature[j * step] * b->mean_abs_curvature[j * step];
    }
    return sqrt(num / den);
}

static void run_case(const stab_case *c)
{
    arch_scene sc;
    make_scene(c, c->Q, &sc);
    arch_result r1, r2;
    arch_result_init(&r1);
    arch_result_init(&r2);
    arch_run(&sc, NULL, &r1);
    summary(c, c->Q, &r1);
    check_result(c, &sc, &r1);
    arch_run(&sc, NULL, &r2);
    CHECK(same_record(&r1, &r2)); /* bitwise reproducible */
    if (c->refine) {
        arch_scene fine;
        make_scene(c, 2 * c->Q, &fine);
        arch_result rf;
        arch_result_init(&rf);
        arch_run(&fine, NULL, &rf);
        summary(c, 2 * c->Q, &rf);
        check_result(c, &fine, &rf);
        CHECK_INT_EQ(rf.stop_reason, r1.stop_reason);
        if (isfinite(r1.metrics.period) && isfinite(rf.metrics.period)) {
            const double dp = fabs(rf.metrics.period / r1.metrics.period - 1.0);
            const double dk = rel_l2(&r1.metrics, &rf.metrics);
            printf("|   | refinement Q=%zu -> %zu: period %+.2f %%, mean |kappa| profile %.2f %% (L2) |\n",
                   c->Q, 2 * c->Q, 100 * dp, 100 * dk);
            CHECK(dp < 0.15);
            CHECK(dk < 0.15);
        }
        arch_result_fini(&rf);
        arch_scene_fini(&fine);
    }
    arch_result_fini(&r1);
    arch_result_fini(&r2);
    arch_scene_fini(&sc);
}

void openblas_set_num_threads(int);

int main(int argc, char **argv)
{
    openblas_set_num_threads(1);
    codec_global_init();
    if (argc < 2) {
        fprintf(stderr, "usage: test_stability CASE | --list | --all\n");
        return 2;
    }
    if (strcmp(argv[1], "--list") == 0) {
        for (size_t i = 0; i < N_CASES; ++i)
            printf("%s\n", cases[i].name);
        return 0;
    }
    printf("| case | Q | status | stop | class | beats | t | wall s | steps | err-test fails | conv fails | min dist flag | min dist head |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    int found = 0;
    for (size_t i = 0; i < N_CASES; ++i) {
        if (strcmp(argv[1], "--all") == 0 || strcmp(argv[1], cases[i].name) == 0) {
            run_case(&cases[i]);
            found = 1;
        }
    }
    if (!found) {
        fprintf(stderr, "unknown case %s\n", argv[1]);
        return 2;
    }
    return check_exit();
}
