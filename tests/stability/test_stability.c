/*
 * test_stability.c — the hard-case suite (issue 5): corners and edges of the paper's parameter
 * box S in [12, 18], rho in [18.2, 36.4], M in [100, 2000], kappa_c in [1, 10]; large kappa_c
 * with large M where the flagellum wraps towards the head and the repulsion must act; very fine
 * discretisations and very tight tolerances; a nearly straight initial shape; an initial shape
 * that already touches itself.
 *
 * Usage: test_stability CASE | --list | --all. Expected outcome, for each case and each Q it
 * runs at (the table `expected` below):
 *   - the run ends with the expected status and stop reason (and, for a named failure, a message
 *     containing the expected words), the expected beat class, and at least the expected number
 *     of beats. Where that outcome is an artefact rather than the physics the row names the
 *     finding (docs/engine.md) and the ctest carries the label known_finding;
 *   - the budgets: every case runs with a step budget (run.max_steps, about twice the steps
 *     measured for it, so the outcome and the budget are both deterministic: a case that needs
 *     more steps is a regression, seen as status step_budget) and a wall budget that is only a
 *     runaway guard (well above the need on a loaded machine; timings are never asserted). The
 *     run does not end on either unless that is the expected stop, and the engine honours the
 *     wall budget: its recorded wall time stays within 10 % + 5 s of it (read after each step);
 *   - nothing non-finite stored: every sample and the final state finite, and the result JSON
 *     free of NaN/Infinity tokens (undefined metrics are null);
 *   - the swimmer force- and moment-free to 1e-9 (free anchor) at every accepted step, always,
 *     and at every RHS (Newton iterates of rejected steps included) unless the row marks the
 *     balance group: where the system is nearly singular at a trial state (deep contact) its
 *     solve may be O(1) off there, which CVODE's convergence test rejects;
 *   - the record consistent with the integrated state: the stored positions x(s), y(s) equal this
 *     test's own reconstruction from the stored X0 and theta (every segment ds long, ds = 1/Q,
 *     to 1e-12 per unit length), the stored curvature equals the differences of the stored theta,
 *     and the last sample equals the final state vector when it was taken at t_final;
 *   - a bitwise identical record when run twice;
 *   - (cases marked "refine") metrics that change continuously when Q doubles: both runs end
 *     with the same stop reason, both have a finite period (a NaN period fails), and the period
 *     and the mean |kappa| profile move by less than 15 %.
 * A check group a row marks xfail is a known failure: it must fail (the program reports it as
 * "known finding reproduced" and it does not count as a failure); if it passes the program fails
 * with "known finding gone", so the table is updated on purpose. A red run therefore means a
 * regression or a changed outcome, never a known finding.
 * A summary line per case: stop reason, class, beats, wall, steps, error-test and convergence
 * failures, min distances.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "arch_int.h"
#include "check.h"
#include "codec.h"

typedef struct {
    const char *name;
    double S, rho, M, kappa_c;
    size_t Q, nf, nq;
    double rtol, t_end, wall; /* wall: a runaway guard, far above the run's need */
    int shape;  /* 0 parabola, 1 nearly straight, 2 touching hairpin */
    int refine; /* also run at 2Q and compare */
    int segrep; /* params.rep_distance = segment */
    size_t max_steps; /* run.max_steps: about twice the measured steps (0: not measured) */
} stab_case;

#define SMALL 20, 2, 6
#define DEFAULT 40, 4, 10
static const stab_case cases[] = {
    /* quick: CI */
    {"corner_low", 12, 18.2, 100, 1, SMALL, 1e-4, 60, 600, 0, 0, 0, 6500},
    {"corner_high", 18, 36.4, 2000, 10, SMALL, 1e-4, 60, 600, 0, 0, 0, 2500},
    {"corner_mixed", 12, 36.4, 2000, 1, SMALL, 1e-4, 60, 600, 0, 0, 0, 2000},
    {"wrap_towards_head", 18, 36.4, 1900, 5, SMALL, 1e-4, 60, 600, 0, 0, 0, 4500},
    {"nearly_straight", 18, 36.4, 900, 1.5, SMALL, 1e-4, 40, 600, 1, 0, 0, 5500},
    {"touching_start", 18, 36.4, 900, 1.5, DEFAULT, 1e-4, 5, 600, 2, 0, 0, 2000},
    {"tight_tolerance", 18, 36.4, 900, 1.5, SMALL, 1e-9, 5, 600, 0, 0, 0, 9000},
    {"fig1_refine", 18, 36.4, 900, 1.5, SMALL, 1e-5, 150, 600, 0, 1, 0, 45000},
    {"segment_repulsion_high", 18, 36.4, 2000, 10, SMALL, 1e-4, 60, 600, 0, 0, 1, 9000},
    /* slow: the 16 corners at the default discretisation, the wrap case, Q = 160 */
    {"slow_corner_0000", 12, 18.2, 100, 1, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 15000},
    {"slow_corner_0001", 12, 18.2, 100, 10, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 1500},
    {"slow_corner_0010", 12, 18.2, 2000, 1, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 1500},
    {"slow_corner_0011", 12, 18.2, 2000, 10, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 1500},
    {"slow_corner_0100", 12, 36.4, 100, 1, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 15000},
    {"slow_corner_0101", 12, 36.4, 100, 10, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 1500},
    {"slow_corner_0110", 12, 36.4, 2000, 1, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 2000},
    {"slow_corner_0111", 12, 36.4, 2000, 10, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 1500},
    {"slow_corner_1000", 18, 18.2, 100, 1, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 15000},
    {"slow_corner_1001", 18, 18.2, 100, 10, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 1000},
    {"slow_corner_1010", 18, 18.2, 2000, 1, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 7500},
    {"slow_corner_1011", 18, 18.2, 2000, 10, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 2000},
    {"slow_corner_1100", 18, 36.4, 100, 1, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 14000},
    {"slow_corner_1101", 18, 36.4, 100, 10, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 1000},
    {"slow_corner_1110", 18, 36.4, 2000, 1, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 20000},
    {"slow_corner_1111", 18, 36.4, 2000, 10, DEFAULT, 1e-4, 200, 1800, 0, 0, 0, 62000},
    {"slow_wrap_default", 18, 36.4, 1900, 5, DEFAULT, 1e-4, 200, 3600, 0, 1, 0, 31000},
    {"slow_segment_repulsion_mixed", 12, 18.2, 2000, 1, DEFAULT, 1e-4, 20, 3000, 0, 0, 1, 56000},
    {"slow_segment_wrap", 18, 36.4, 1900, 5, DEFAULT, 1e-4, 200, 3600, 0, 0, 1, 315000},
    {"slow_fine_q160", 18, 36.4, 900, 1.5, 160, 4, 10, 1e-6, 20, 3600, 0, 0, 0, 0},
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
    sc->run.max_steps = c->max_steps;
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

/* ---- expected outcomes ----------------------------------------------------------------------
 * What the engine does now, measured by `test_stability CASE`: the quick cases at model version
 * 6 (they run in `ctest --preset release`), the 16 slow corners and the wrap case at Q = 40
 * and 80 at model version 6 (the table in docs/engine.md "Hard-case suite"),
 * slow_segment_repulsion_mixed at model version 2. Findings named here are described in
 * docs/engine.md "Findings and departures". When the physics changes on purpose (the repulsion rewrite, a new
 * model version), rerun the cases and update the rows; each row stands alone. */
#define F_REP_GAP                                                                                 \
    "the repulsion can be stepped around at M = 2000: segments cross at coarse Q "               \
    "(docs/engine.md, 'The repulsion can be stepped around')"
#define F_REP_HEAD                                                                                \
    "segment repulsion closes the self-crossing gap, then the flagellum enters the head between " \
    "its quadrature points (docs/engine.md, same finding)"
#define F_WRAP                                                                                    \
    "wrap-around (1900, 5) is not continuous under refinement: self_contact at Q = 40, periodic " \
    "at Q = 80 (docs/engine.md, 'Wrap-around at (M, kappa_c) = (1900, 5)')"
#define F_SEGREP_HEAD                                                                             \
    "segment repulsion at M = 2000 (docs/engine.md, 'The repulsion can be stepped around'): deep "  \
    "contact, one convergence failure every two steps, then the flagellum enters the head; on the " \
    "way Newton iterates of rejected steps meet a nearly singular system (force and moment "        \
    "imbalance O(1) at such trial states, below 1e-13 at every accepted step)"

enum { G_REFINE = 1u << 0, G_BALANCE = 1u << 1 }; /* check groups a row may mark */

typedef struct {
    const char *name;
    size_t Q;
    const char *status;   /* arch_status_name; NULL: outcome not measured yet (see the rows) */
    const char *stop;     /* arch_stop_reason_name */
    const char *cls;      /* arch_beat_class_name */
    size_t min_beats;     /* beats_simulated at least */
    const char *message;  /* words of the error message of a named failure, or NULL */
    unsigned xfail;       /* groups that must fail (known finding) */
    unsigned xmay;        /* groups that may fail (known finding, not reproducible each run) */
    const char *finding;  /* NULL, or the finding this outcome is */
} stab_expect;

static const stab_expect expected[] = {
    /* case                 Q   status          stop            class           beats message */
    {"corner_low", 20, "ok", "t_end", "none", 2, NULL, 0, 0, NULL},
    {"corner_high", 20, "self_contact", "self_contact", "none", 0, "cross", 0, 0, F_REP_GAP},
    {"corner_mixed", 20, "self_contact", "self_contact", "none", 0, "cross", 0, 0, F_REP_GAP},
    {"wrap_towards_head", 20, "self_contact", "self_contact", "none", 0, "cross", 0, 0, F_WRAP},
    {"nearly_straight", 20, "ok", "t_end", "penetrative", 3, NULL, 0, 0, NULL}, /* v2: activated */
    {"touching_start", 40, "ok", "t_end", "none", 0, NULL, 0, 0, NULL},
    {"tight_tolerance", 20, "ok", "t_end", "none", 0, NULL, 0, 0, NULL},
    {"fig1_refine", 20, "ok", "periodic", "penetrative", 9, NULL, 0, 0, NULL}, /* v2: activated */
    {"fig1_refine", 40, "ok", "periodic", "penetrative", 9, NULL, 0, 0, NULL}, /* v2: activated */
    {"segment_repulsion_high", 20, "self_contact", "self_contact", "none", 0, "enters the head", 0,
     0, F_REP_HEAD}, /* version 2: 1 beat by t = 18.3; version 3: none by t = 18.6 */
    {"slow_corner_0000", 40, "ok", "periodic", "activated", 5, NULL, 0, 0, NULL},
    {"slow_corner_0001", 40, "ok", "t_end", "none", 0, NULL, 0, 0, NULL},
    {"slow_corner_0010", 40, "self_contact", "self_contact", "none", 0, "cross", 0, 0, F_REP_GAP},
    {"slow_corner_0011", 40, "self_contact", "self_contact", "none", 0, "cross", 0, 0, F_REP_GAP},
    {"slow_corner_0100", 40, "ok", "periodic", "activated", 5, NULL, 0, 0, NULL},
    {"slow_corner_0101", 40, "ok", "t_end", "none", 0, NULL, 0, 0, NULL},
    {"slow_corner_0110", 40, "self_contact", "self_contact", "none", 0, "cross", 0, 0, F_REP_GAP},
    {"slow_corner_0111", 40, "self_contact", "self_contact", "none", 0, "cross", 0, 0, F_REP_GAP},
    {"slow_corner_1000", 40, "ok", "t_end", "activated", 3, NULL, 0, 0, NULL},
    {"slow_corner_1001", 40, "ok", "t_end", "none", 0, NULL, 0, 0, NULL},
    {"slow_corner_1010", 40, "self_contact", "self_contact", "none", 0, "cross", 0, 0, F_REP_GAP},
    {"slow_corner_1011", 40, "self_contact", "self_contact", "none", 0, "cross", 0, 0, F_REP_GAP},
    {"slow_corner_1100", 40, "ok", "t_end", "activated", 3, NULL, 0, 0, NULL}, /* v2: hyper- */
    {"slow_corner_1101", 40, "ok", "t_end", "none", 0, NULL, 0, 0, NULL},
    {"slow_corner_1110", 40, "self_contact", "self_contact", "activated", 3, "cross", 0, 0,
     F_REP_GAP},
    {"slow_corner_1111", 40, "self_contact", "self_contact", "none", 0, "cross", 0, 0,
     F_REP_GAP}, /* v2 (point-sampled repulsion): ok, t_end, 7 beats */
    {"slow_wrap_default", 40, "self_contact", "self_contact", "none", 0, "cross", G_REFINE, 0,
     F_WRAP},
    {"slow_wrap_default", 80, "ok", "periodic", "activated", 6, NULL, 0, 0, F_WRAP},
    /* The two segment-repulsion rows measured at model version 7 (`test_stability CASE`): mixed
     * 28 149 steps to t = 2.8, 90 s per run at load 3; wrap 157 619 steps to t = 37.0, 634 s per
     * run at load 6. */
    {"slow_segment_repulsion_mixed", 40, "self_contact", "self_contact", "none", 0,
     "enters the head", G_BALANCE, 0, F_SEGREP_HEAD},
    /* Measured at model version 6 (`test_stability CASE`: 220 and 120 user-s for the two runs of
     * each at load 8). */
    {"slow_fine_q160", 160, "ok", "t_end", "none", 0, NULL, 0, 0, NULL},
    {"slow_segment_wrap", 40, "self_contact", "self_contact", "none", 1, "enters the head",
     G_BALANCE, 0, F_SEGREP_HEAD},

};
#define N_EXPECTED (sizeof expected / sizeof expected[0])

static const stab_expect *expectation(const char *name, size_t Q)
{
    for (size_t i = 0; i < N_EXPECTED; ++i)
        if (strcmp(expected[i].name, name) == 0 && expected[i].Q == Q)
            return &expected[i];
    return NULL;
}

static int group_mode(const stab_expect *e, unsigned g)
{
    if (e && (e->xfail & g))
        return CHECK_EXPECT_FAIL;
    if (e && (e->xmay & g))
        return CHECK_MAY_FAIL;
    return CHECK_EXPECT_PASS;
}

/* ---- checks --------------------------------------------------------------------------------- */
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

/* The stored positions against this test's own reconstruction: from the stored joint X0 walk
 * along the stored tangent angles by ds = 1/Q (so every segment is ds long), and the stored
 * curvature against the differences of the stored angles. Returns the worst position error per
 * unit length; *kworst gets the worst curvature error. */
static double record_error(const arch_samples *s, double *kworst)
{
    const size_t Q = s->Q;
    const double ds = 1.0 / (double)Q;
    double worst = 0.0;
    *kworst = 0.0;
    for (size_t i = 0; i < s->n; ++i) {
        const double *th = s->theta + i * Q, *x = s->x + i * (Q + 1), *y = s->y + i * (Q + 1);
        double cx = s->x0[i], cy = s->y0[i];
        worst = fmax(worst, fmax(fabs(x[0] - cx), fabs(y[0] - cy)));
        for (size_t k = 0; k < Q; ++k) {
            cx += ds * cos(th[k]);
            cy += ds * sin(th[k]);
            const double scale = 1.0 + fabs(cx) + fabs(cy);
            worst = fmax(worst, fmax(fabs(x[k + 1] - cx), fabs(y[k + 1] - cy)) / scale);
        }
        for (size_t j = 1; j < Q; ++j) {
            const double k = (th[j] - th[j - 1]) / ds;
            *kworst = fmax(*kworst, fabs(s->kappa[i * (Q - 1) + j - 1] - k) / (1.0 + fabs(k)));
        }
    }
    return worst;
}

static void check_outcome(const stab_case *c, size_t Q, const arch_result *r)
{
    const stab_expect *e = expectation(c->name, Q);
    if (!e) {
        CHECK(!"no expected outcome for this case and Q in the table `expected`");
        return;
    }
    if (!e->status) {
        printf("|   | expected outcome not measured at this model version: only a classified result "
               "or a named failure is required |\n");
        CHECK(r->status != ARCH_EINTERNAL && r->status != ARCH_ENOMEM && r->status != ARCH_EINVAL);
        CHECK(r->status != ARCH_EWALL);
        CHECK(r->cost.wall <= 1.1 * c->wall + 5.0);
        return;
    }
    CHECK_STR_EQ(arch_status_name(r->status), e->status);
    CHECK_STR_EQ(arch_stop_reason_name((arch_stop_reason)r->stop_reason), e->stop);
    CHECK_STR_EQ(arch_beat_class_name((arch_beat_class)r->metrics.beat_class), e->cls);
    CHECK(r->metrics.beats_simulated >= e->min_beats);
    if (r->metrics.beats_simulated < e->min_beats)
        fprintf(stderr, "  beats %zu, expected at least %zu\n", r->metrics.beats_simulated,
                e->min_beats);
    if (e->message)
        CHECK(strstr(r->error.message, e->message) != NULL);
    if (e->finding)
        printf("|   | expected outcome is a known finding: %s |\n", e->finding);
    /* the budgets: not spent unless that is the expected stop; the wall budget honoured */
    if (strcmp(e->status, "wall_budget") != 0)
        CHECK(r->status != ARCH_EWALL);
    if (strcmp(e->status, "step_budget") != 0)
        CHECK(r->status != ARCH_ESTEPS);
    CHECK(r->cost.wall <= 1.1 * c->wall + 5.0);
    /* the contact check's record: the one contact that ended the run, or none */
    if (r->status == ARCH_ECONTACT)
        CHECK(r->diag.contact_t_first == r->t_final && r->diag.contact_episodes == 1 &&
              r->diag.contact_steps == 1);
    else
        CHECK(isnan(r->diag.contact_t_first) && r->diag.contact_steps == 0);
}

static void check_result(const stab_case *c, const arch_scene *sc, const arch_result *r)
{
    const arch_samples *s = &r->samples;
    const size_t Q = s->Q;
    const stab_expect *e = expectation(c->name, Q);
    check_outcome(c, Q, r);
    CHECK(s->n >= 1);
    if (s->n < 1)
        return;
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
    /* force- and moment-free at every accepted step, always; at every RHS, trial states
     * included, unless the row says the system is nearly singular at some trial state */
    CHECK(r->diag.accepted_force_imbalance < 1e-9);
    CHECK(r->diag.accepted_moment_imbalance < 1e-9);
    printf("|   | imbalance: accepted steps force %.3g, moment %.3g; every RHS force %.3g, moment "
           "%.3g |\n",
           r->diag.accepted_force_imbalance, r->diag.accepted_moment_imbalance,
           r->diag.max_force_imbalance, r->diag.max_moment_imbalance);
    const int mark = check_group_begin();
    CHECK(r->diag.max_force_imbalance < 1e-9);
    CHECK(r->diag.max_moment_imbalance < 1e-9);
    if (r->diag.max_force_imbalance >= 1e-9 || r->diag.max_moment_imbalance >= 1e-9)
        fprintf(stderr, "  imbalance: force %.3g, moment %.3g\n", r->diag.max_force_imbalance,
                r->diag.max_moment_imbalance);
    check_group_end(mark, group_mode(e, G_BALANCE), e ? e->finding : "");
    /* the record against the integrated state */
    double kerr = 0.0;
    const double perr = record_error(s, &kerr);
    CHECK(perr < 1e-12);
    CHECK(kerr < 1e-9);
    if (perr >= 1e-12 || kerr >= 1e-9)
        fprintf(stderr, "  record: positions off by %.3g per unit length, curvature by %.3g\n",
                perr, kerr);
    if (r->z_final && s->t[s->n - 1] == r->t_final) {
        const size_t last = s->n - 1;
        CHECK(s->x0[last] == r->z_final[0] && s->y0[last] == r->z_final[1]);
        CHECK(memcmp(s->theta + last * Q, r->z_final + 2, Q * sizeof(double)) == 0);
    }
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

/* arch_clock_fn: the budgets and cost.wall on a clock that does not jump. */
static double monotonic(void *user)
{
    (void)user;
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static const arch_callbacks clock_cb = {.clock = monotonic};

static void run_case(const stab_case *c)
{
    arch_scene sc;
    make_scene(c, c->Q, &sc);
    arch_result r1, r2;
    arch_result_init(&r1);
    arch_result_init(&r2);
    arch_run(&sc, &clock_cb, &r1);
    summary(c, c->Q, &r1);
    check_result(c, &sc, &r1);
    arch_run(&sc, &clock_cb, &r2);
    CHECK(same_record(&r1, &r2)); /* bitwise reproducible */
    if (c->refine) {
        arch_scene fine;
        make_scene(c, 2 * c->Q, &fine);
        arch_result rf;
        arch_result_init(&rf);
        arch_run(&fine, &clock_cb, &rf);
        summary(c, 2 * c->Q, &rf);
        check_result(c, &fine, &rf);
        const stab_expect *e = expectation(c->name, c->Q);
        const int mark = check_group_begin();
        CHECK_INT_EQ(rf.stop_reason, r1.stop_reason);
        CHECK(isfinite(r1.metrics.period) && isfinite(rf.metrics.period));
        const double dp = fabs(rf.metrics.period / r1.metrics.period - 1.0);
        const double dk = rel_l2(&r1.metrics, &rf.metrics);
        printf("|   | refinement Q=%zu -> %zu: period %+.2f %%, mean |kappa| profile %.2f %% (L2) |\n",
               c->Q, 2 * c->Q, 100 * dp, 100 * dk);
        CHECK(dp < 0.15); /* NaN fails */
        CHECK(dk < 0.15);
        check_group_end(mark, group_mode(e, G_REFINE), e ? e->finding : "");
        arch_result_fini(&rf);
        arch_scene_fini(&fine);
    }
    arch_result_fini(&r1);
    arch_result_fini(&r2);
    arch_scene_fini(&sc);
}

/* --check-table NAME...: every case has an expected row for each Q it runs at, and the NAMEs
 * (the ctest list labelled known_finding in stability.cmake) are exactly the cases whose rows
 * name a finding. */
static int check_table(int n, char **names)
{
    int listed = 0;
    for (size_t i = 0; i < N_CASES; ++i) {
        const stab_case *c = &cases[i];
        const stab_expect *e = expectation(c->name, c->Q);
        const stab_expect *f = c->refine ? expectation(c->name, 2 * c->Q) : NULL;
        CHECK(e != NULL && (!c->refine || f != NULL));
        if (!e || (c->refine && !f))
            fprintf(stderr, "  %s: no expected outcome for its Q\n", c->name);
        const int finding = (e && e->finding) || (f && f->finding);
        int in_list = 0;
        for (int k = 0; k < n; ++k)
            in_list |= strcmp(names[k], c->name) == 0;
        listed += in_list;
        CHECK(finding == in_list);
        if (finding != in_list)
            fprintf(stderr, "  %s: %s\n", c->name,
                    finding ? "names a finding but is not labelled known_finding"
                            : "labelled known_finding but names no finding");
    }
    CHECK_INT_EQ(listed, n);
    return check_exit();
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
    if (strcmp(argv[1], "--check-table") == 0)
        return check_table(argc - 2, argv + 2);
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
