/*
 * test_failures.c — every named failure of the engine provoked on purpose, with the partial
 * result kept: step budget, wall-clock budget, cancellation, CVODE failure (with its flag
 * name), a non-finite state and a singular system (at the model and LU level), and scene
 * validation naming the offending field.
 */
#include <stdlib.h>

#include "arch_int.h"
#include "check.h"

static void quick_scene(arch_scene *sc)
{
    arch_scene_init(sc);
    sc->numerics.Q = 20;
    sc->numerics.head_nf = 2;
    sc->numerics.head_nq = 4;
}

static int cancel_after(void *user, const arch_progress *p)
{
    int *calls = user;
    (void)p;
    return ++*calls >= 3;
}

static void check_partial(const arch_result *res, arch_status want, const char *what)
{
    CHECK_INT_EQ(res->status, want);
    CHECK_INT_EQ(res->error.code, want);
    CHECK(res->samples.n >= 1);
    CHECK(res->t_final > 0.0);
    CHECK(res->z_final != NULL);
    CHECK(res->error.message[0] != '\0');
    fprintf(stderr, "%s: %s (%s), t = %g, %zu samples kept: %s\n", what, arch_status_name(res->status),
            arch_strerror(res->status), res->t_final, res->samples.n, res->error.message);
}

static arch_status validate_with(void (*mutate)(arch_scene *), const char *field)
{
    arch_scene sc;
    arch_error err;
    arch_scene_init(&sc);
    arch_error_clear(&err);
    mutate(&sc);
    arch_status rc = arch_scene_validate(&sc, &err);
    CHECK_INT_EQ(rc, ARCH_EINVAL);
    CHECK_STR_EQ(err.field, field);
    CHECK(strstr(err.message, field) == err.message);
    arch_scene_fini(&sc);
    return rc;
}

static void m_Q(arch_scene *s) { s->numerics.Q = 30; }
static void m_S(arch_scene *s) { s->params.S = -2.5; }
static void m_nan(arch_scene *s) { s->params.kappa_c = NAN; }
static void m_nf(arch_scene *s) { s->numerics.head_nf = 3; }
static void m_nq(arch_scene *s)
{
    s->numerics.head_nf = 4;
    s->numerics.head_nq = 2;
}
static void m_m0(arch_scene *s) { s->run.m0 = 0.0; }
static void m_dt(arch_scene *s) { s->run.output_dt = 2.0 * s->run.t_end; }
static void m_excl(arch_scene *s) { s->params.rep_exclusion_eps = 3.0; }
static void m_user(arch_scene *s) { s->run.initial = ARCH_INITIAL_USER; }
static void m_enum(arch_scene *s) { s->effects.head = 7; }
static void m_rtol(arch_scene *s) { s->numerics.rtol = 0.5; }

int main(void)
{
    arch_result res;
    arch_scene sc;

    /* Step budget. */
    quick_scene(&sc);
    sc.run.max_steps = 25;
    arch_result_init(&res);
    CHECK_INT_EQ(arch_run(&sc, NULL, &res), ARCH_ESTEPS);
    check_partial(&res, ARCH_ESTEPS, "step budget");
    CHECK_INT_EQ(res.cost.steps, 25);
    arch_result_fini(&res);
    arch_scene_fini(&sc);

    /* Wall-clock budget, on a run that cannot end by itself before it (no periodic stop, no
     * beat cap, t_end 1e5), however fast the engine is. */
    quick_scene(&sc);
    sc.run.t_end = 1e5;
    sc.run.stop_when_periodic = 0;
    sc.run.max_beats = 0;
    sc.run.wall_budget = 0.05;
    arch_result_init(&res);
    CHECK_INT_EQ(arch_run(&sc, NULL, &res), ARCH_EWALL);
    check_partial(&res, ARCH_EWALL, "wall budget");
    CHECK(res.t_final < 1e5);
    arch_result_fini(&res);
    arch_scene_fini(&sc);

    /* Cancellation through the progress callback. */
    quick_scene(&sc);
    int calls = 0;
    arch_callbacks cb = {.progress = cancel_after, .user = &calls, .progress_interval = 0.0};
    arch_result_init(&res);
    CHECK_INT_EQ(arch_run(&sc, &cb, &res), ARCH_ECANCELED);
    check_partial(&res, ARCH_ECANCELED, "cancel");
    CHECK_INT_EQ(calls, 3);
    arch_result_fini(&res);
    arch_scene_fini(&sc);

    /* CVODE failure: no error-test failure tolerated, at the discontinuous ARCH law. */
    quick_scene(&sc);
    sc.numerics.max_err_test_fails = 1;
    sc.run.t_end = 20.0;
    arch_result_init(&res);
    arch_status rc = arch_run(&sc, NULL, &res);
    if (rc == ARCH_ECVODE) {
        check_partial(&res, ARCH_ECVODE, "CVODE failure");
        CHECK(strstr(res.error.message, "CV_ERR_FAILURE") != NULL);
        CHECK(res.error.foreign < 0);
    } else {
        fprintf(stderr, "CVODE failure not provoked: %s\n", arch_status_name(rc));
        CHECK(rc == ARCH_ECVODE);
    }
    arch_result_fini(&res);
    arch_scene_fini(&sc);

    /* Self-contact: a user shape that winds 1.2 times round a circle crosses itself; with the
     * repulsion off the run must end with self_contact after its first step. */
    quick_scene(&sc);
    sc.effects.repulsion = ARCH_REPULSION_OFF;
    sc.effects.active = ARCH_ACTIVE_PASSIVE;
    sc.run.initial = ARCH_INITIAL_USER;
    sc.initial.n_theta = 20;
    sc.initial.theta = malloc(20 * sizeof(double));
    for (size_t k = 0; k < 20; ++k)
        sc.initial.theta[k] = 2.0 * ARCH_PI * 1.2 * ((double)k + 0.5) / 20.0;
    arch_result_init(&res);
    CHECK_INT_EQ(arch_run(&sc, NULL, &res), ARCH_ECONTACT);
    check_partial(&res, ARCH_ECONTACT, "self-contact");
    CHECK(strstr(res.error.message, "cross") != NULL);
    arch_result_fini(&res);
    /* The same shape with the contact check off runs on. */
    sc.run.stop_on_contact = 0;
    sc.run.t_end = 0.01;
    sc.run.output_dt = 0.005;
    arch_result_init(&res);
    CHECK_INT_EQ(arch_run(&sc, NULL, &res), ARCH_OK);
    arch_result_fini(&res);
    arch_scene_fini(&sc);

    /* Non-finite state and singular systems at the model level. */
    {
        quick_scene(&sc);
        arch_cost cost = {0};
        arch_error err;
        arch_error_clear(&err);
        arch_model mo;
        CHECK_INT_EQ(arch_model_init(&mo, &sc, &cost, &err), ARCH_OK);
        double *z = calloc(mo.nz, sizeof(double)), *f = calloc(mo.nz, sizeof(double));
        CHECK_INT_EQ(arch_model_initial_state(&mo, &sc, z, &err), ARCH_OK);
        z[7] = NAN;
        CHECK(arch_model_rhs(&mo, z, f) > 0);
        CHECK_INT_EQ(mo.diag.last_fail, ARCH_ENONFINITE);
        free(z);
        free(f);
        arch_model_fini(&mo);
        arch_scene_fini(&sc);
        double A[9] = {1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.5, 0.1, 0.2}; /* rank 2 */
        int piv[3];
        CHECK_INT_EQ(arch_lu_factor(A, 3, 3, piv, &err), ARCH_ESINGULAR);
        CHECK_INT_EQ(err.code, ARCH_ESINGULAR);
        CHECK(err.foreign > 0);
    }

    /* A run does not depend on its t_end: a longer run repeats a shorter one step for step up
     * to the shorter one's end (only the last step, cut at the stop time, differs). */
    {
        arch_result shorter, longer;
        quick_scene(&sc);
        sc.run.t_end = 1.0;
        arch_result_init(&shorter);
        CHECK_INT_EQ(arch_run(&sc, NULL, &shorter), ARCH_OK);
        sc.run.t_end = 2.0;
        arch_result_init(&longer);
        CHECK_INT_EQ(arch_run(&sc, NULL, &longer), ARCH_OK);
        const size_t n = shorter.samples.n, Q = shorter.samples.Q;
        CHECK(n >= 3 && longer.samples.n > n);
        int same = n >= 3;
        for (size_t i = 0; same && i + 1 < n; ++i)
            same = memcmp(shorter.samples.theta + i * Q, longer.samples.theta + i * Q,
                          Q * sizeof(double)) == 0 &&
                   shorter.samples.x0[i] == longer.samples.x0[i];
        CHECK(same);
        arch_result_fini(&shorter);
        arch_result_fini(&longer);
        arch_scene_fini(&sc);
    }

    /* Validation names the field. */
    validate_with(m_Q, "numerics.Q");
    validate_with(m_S, "params.S");
    validate_with(m_nan, "params.kappa_c");
    validate_with(m_nf, "numerics.head_nf");
    validate_with(m_nq, "numerics.head_nq");
    validate_with(m_m0, "run.m0");
    validate_with(m_dt, "run.output_dt");
    validate_with(m_excl, "params.rep_exclusion_eps");
    validate_with(m_user, "initial.theta");
    validate_with(m_enum, "effects.head");
    validate_with(m_rtol, "numerics.rtol");
    {
        arch_scene d;
        arch_scene_init(&d);
        arch_error err;
        CHECK_INT_EQ(arch_scene_validate(&d, &err), ARCH_OK);
        arch_sim *sim = (arch_sim *)0x1;
        d.numerics.Q = 30;
        CHECK_INT_EQ(arch_sim_create(&d, &sim, &err), ARCH_EINVAL);
        CHECK(sim == NULL);
        arch_scene_fini(&d);
    }
    /* Every status has a message and a distinct slug, and is named back by it. */
    for (int i = 0; i < ARCH_STATUS_COUNT; ++i) {
        CHECK(strlen(arch_strerror((arch_status)i)) > 0);
        for (int j = 0; j < i; ++j)
            CHECK(strcmp(arch_status_name((arch_status)i), arch_status_name((arch_status)j)) != 0);
        CHECK_INT_EQ(arch_status_named(arch_status_name((arch_status)i)), i);
    }
    CHECK_INT_EQ(arch_status_named("OK"), ARCH_STATUS_COUNT);
    CHECK_INT_EQ(arch_status_named(NULL), ARCH_STATUS_COUNT);
    /* The kinds (a job's end state) and the cut ends that are never served again, as
     * docs/cache.md and docs/service.md list them. */
    static const struct {
        arch_status st;
        arch_status_kind kind;
        int cut;
    } kinds[] = {{ARCH_OK, ARCH_KIND_OK, 0},
                 {ARCH_EINVAL, ARCH_KIND_CALLER, 0},
                 {ARCH_ENOMEM, ARCH_KIND_SYSTEM, 0},
                 {ARCH_ECVODE, ARCH_KIND_NUMERICAL, 0},
                 {ARCH_ESINGULAR, ARCH_KIND_NUMERICAL, 0},
                 {ARCH_ENONFINITE, ARCH_KIND_NUMERICAL, 0},
                 {ARCH_ESTEPS, ARCH_KIND_NUMERICAL, 0},
                 {ARCH_EWALL, ARCH_KIND_NUMERICAL, 1},
                 {ARCH_ECANCELED, ARCH_KIND_CANCELED, 1},
                 {ARCH_ECONTACT, ARCH_KIND_NUMERICAL, 0},
                 {ARCH_EINTERNAL, ARCH_KIND_SYSTEM, 0}};
    CHECK_INT_EQ(sizeof kinds / sizeof kinds[0], ARCH_STATUS_COUNT);
    for (size_t k = 0; k < sizeof kinds / sizeof kinds[0]; ++k) {
        CHECK_INT_EQ(arch_status_kind_of(kinds[k].st), kinds[k].kind);
        CHECK_INT_EQ(arch_status_cut(kinds[k].st), kinds[k].cut);
    }
    CHECK_INT_EQ(arch_status_kind_of(ARCH_STATUS_COUNT), ARCH_KIND_UNKNOWN);
    CHECK_INT_EQ(arch_status_cut(ARCH_STATUS_COUNT), 0);
    /* The one filler of an arch_error: a fresh report (what an earlier one left is gone), the
     * formatted message, the field, and the code returned; NULL err and field are allowed. */
    {
        arch_error e;
        arch_error_clear(&e);
        e.foreign = 7;
        e.t = 1.5;
        snprintf(e.field, sizeof e.field, "numerics.Q");
        CHECK_INT_EQ(arch_error_set(&e, ARCH_ESTEPS, "run.max_steps", "%d of %s", 40, "steps"),
                     ARCH_ESTEPS);
        CHECK_INT_EQ(e.code, ARCH_ESTEPS);
        CHECK_STR_EQ(e.field, "run.max_steps");
        CHECK_STR_EQ(e.message, "40 of steps");
        CHECK_INT_EQ(e.foreign, 0);
        CHECK(isnan(e.t));
        CHECK_INT_EQ(arch_error_set(&e, ARCH_ENOMEM, NULL, "out of memory"), ARCH_ENOMEM);
        CHECK_STR_EQ(e.field, "");
        CHECK_INT_EQ(arch_error_set(NULL, ARCH_EINVAL, "x", "y"), ARCH_EINVAL);
    }
    return check_exit();
}
