/*
 * sim.c — the run driver: CVODE (BDF, Newton with the structured Jacobian of model.c) from
 * t = 0 to run.t_end, samples every output_dt, progress, cancellation, budgets and named
 * failures with the partial result kept.
 *
 * DESIGN. CVODE is stepped one step at a time (CV_ONE_STEP with a stop time), so that after
 * every accepted step the driver can emit the samples the step passed (by CVODE's dense output,
 * CVodeGetDky), check the state for NaN/Inf, honour the wall-clock and step budgets and ask the
 * caller's progress callback whether to go on. Each arch_sim owns its SUNContext. SUNDIALS'
 * error messages are captured by our handler into the run's error record, never printed.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "arch.h"
#include "arch_int.h"
#include "lsolver.h"

struct arch_sim {
    arch_scene scene;
    arch_beat_opts beat_opts;
    arch_beat_tracker tracker;
    arch_model model;
    arch_cost cost;
    arch_error cb_err;   /* written by callbacks and the SUNDIALS error handler */
    SUNContext ctx;
    void *cvode;
    N_Vector y, ytmp;
    SUNMatrix J;
    SUNLinearSolver LS;
    double *xbuf, *ybuf; /* Q+1 positions for samples */
    int events;          /* switching surfaces located by CVODE's root finding */
    long base[4];        /* CVODE counters accumulated before the last CVodeReInit */
    long base_jac;       /* the same for CVODE's Jacobian evaluations */
    double contact_t_first;             /* first accepted step in contact (NaN: none yet) */
    long contact_episodes, contact_steps; /* entries into contact; accepted steps in it */
    int in_contact;                     /* the last accepted step was in contact */
    int ran;
};

/* CVODE's flag name into buf (CVodeGetReturnFlagName returns a malloc'ed string). */
static const char *flag_name(int flag, char *buf, size_t len)
{
    char *name = CVodeGetReturnFlagName(flag);
    snprintf(buf, len, "%s", name ? name : "CV_UNKNOWN");
    free(name);
    return buf;
}

/* ---- CVODE callbacks: 0 ok, > 0 recoverable, < 0 fatal ------------------------------------ */
static int cv_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *ud)
{
    arch_sim *sim = ud;
    (void)t;
    return arch_model_rhs(&sim->model, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
}

static int cv_jac(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1,
                  N_Vector t2, N_Vector t3)
{
    arch_sim *sim = ud;
    (void)t, (void)fy, (void)t1, (void)t2, (void)t3;
    return arch_model_jac(&sim->model, N_VGetArrayPointer(y), SUNDenseMatrix_Data(J),
                          (size_t)SUNDenseMatrix_Rows(J));
}

/* Switching surfaces of the ARCH law (numerics.switch_events): for every node p,
 * g_{2p} = m_p (the sign of m switches the law's branch) and
 * g_{2p+1} = kappa_c(sgn m_p) - sgn(m_p) kappa_p (the Heaviside's argument). */
static int cv_roots(sunrealtype t, N_Vector y, sunrealtype *g, void *ud)
{
    arch_sim *sim = ud;
    const arch_model *mo = &sim->model;
    const double *z = N_VGetArrayPointer(y);
    const size_t Q = mo->Q;
    (void)t;
    for (size_t p = 0; p < mo->P; ++p) {
        const size_t j = p + 2;
        const double m = z[2 + Q + p];
        const double kap = j <= Q ? (z[2 + j - 1] - z[2 + j - 2]) / mo->ds : 0.0;
        const double sg = (m > 0.0) - (m < 0.0);
        g[2 * p] = m;
        g[2 * p + 1] = (m < 0.0 ? mo->kappa_c_neg : mo->kappa_c) - sg * kap;
    }
    return 0;
}

void arch_error_weights(const arch_numerics *nu, size_t Q, size_t nz, const double *y, double *w)
{
    const double rt = nu->rtol, at = nu->atol, ms = nu->m_scale;
    /* X0 and theta: relative with a floor. m (from index 2 + Q) lives in [-2, 2] and crosses
     * zero at every reversal, where a relative tolerance would shrink to atol: it is measured
     * against its scale m_scale, unless m_scale is 0 (docs/accuracy.md, "The active moments'
     * tolerance"). */
    const size_t nm = ms > 0.0 ? 2 + Q : nz;
    for (size_t i = 0; i < nm; ++i)
        w[i] = 1.0 / (rt * fmin(fabs(y[i]), 1.0) + at);
    for (size_t i = nm; i < nz; ++i)
        w[i] = 1.0 / (rt * ms + at);
}

static int cv_ewt(N_Vector y, N_Vector w, void *ud)
{
    arch_sim *sim = ud;
    arch_error_weights(&sim->scene.numerics, sim->model.Q, sim->model.nz, N_VGetArrayPointer(y),
                       N_VGetArrayPointer(w));
    return 0;
}

static void cv_err_handler(int code, const char *module, const char *function, char *msg, void *ud)
{
    arch_sim *sim = ud;
    sim->cb_err.foreign = code;
    snprintf(sim->cb_err.message, sizeof sim->cb_err.message, "%s:%s: %s", module ? module : "",
             function ? function : "", msg ? msg : "");
}

void arch_sim_destroy(arch_sim *sim)
{
    if (!sim)
        return;
    if (sim->cvode)
        CVodeFree(&sim->cvode);
    if (sim->LS)
        SUNLinSolFree(sim->LS);
    if (sim->J)
        SUNMatDestroy(sim->J);
    if (sim->y)
        N_VDestroy(sim->y);
    if (sim->ytmp)
        N_VDestroy(sim->ytmp);
    if (sim->ctx)
        SUNContext_Free(&sim->ctx);
    arch_model_fini(&sim->model);
    arch_beat_tracker_fini(&sim->tracker);
    arch_scene_fini(&sim->scene);
    free(sim->xbuf);
    free(sim->ybuf);
    free(sim);
}

arch_status arch_result_analyse(const arch_scene *sc, arch_result *res, arch_error *err)
{
    arch_beat_opts bo;
    arch_scene_beat_opts(sc, &bo);
    arch_beat_tracker tr;
    arch_status rc = arch_beat_tracker_init(&tr, &bo, err);
    if (rc != ARCH_OK)
        return rc;
    arch_beat_state state = ARCH_BEAT_CONTINUE;
    arch_error push_err;
    for (size_t i = 0; i < res->samples.n && state == ARCH_BEAT_CONTINUE; ++i) {
        if (arch_beat_tracker_push(&tr, &res->samples, i, &push_err) != ARCH_OK)
            break; /* a non-finite tail (failed run): analyse what came before */
        state = arch_beat_tracker_state(&tr, NULL);
    }
    arch_beat_tracker_fini(&tr);
    if (!sc->run.stop_when_periodic)
        state = ARCH_BEAT_CONTINUE;
    res->stop_reason = arch_stop_reason_from(res->status, res->status == ARCH_OK ? state : ARCH_BEAT_CONTINUE);
    rc = arch_metrics_compute(&res->samples, &bo, (arch_stop_reason)res->stop_reason, &res->metrics, err);
    res->metrics.stop_reason = res->stop_reason;
    return rc;
}

arch_status arch_sim_create(const arch_scene *sc, arch_sim **out, arch_error *err)
{
    *out = NULL;
    arch_status rc = arch_scene_validate(sc, err);
    if (rc != ARCH_OK)
        return rc;
    arch_sim *sim = calloc(1, sizeof *sim);
    if (!sim)
        return arch_error_set(err, ARCH_ENOMEM, NULL, "cannot allocate the simulation");
    sim->contact_t_first = NAN;
    arch_error_clear(&sim->cb_err);
    rc = arch_scene_copy(&sim->scene, sc);
    if (rc != ARCH_OK) {
        free(sim);
        return arch_error_set(err, rc, NULL, "cannot copy the scene");
    }
    const double t0 = arch_wall_clock();
    rc = arch_model_init(&sim->model, &sim->scene, &sim->cost, &sim->cb_err);
    if (rc != ARCH_OK) {
        if (err) {
            *err = sim->cb_err;
            err->code = rc;
        }
        arch_sim_destroy(sim);
        return rc;
    }
    sim->cost.wall_setup = arch_wall_clock() - t0;
    arch_scene_beat_opts(&sim->scene, &sim->beat_opts);
    rc = arch_beat_tracker_init(&sim->tracker, &sim->beat_opts, err);
    if (rc != ARCH_OK) {
        arch_sim_destroy(sim);
        return rc;
    }
    const size_t nz = sim->model.nz, Q = sim->model.Q;
    sim->xbuf = malloc((Q + 1) * sizeof(double));
    sim->ybuf = malloc((Q + 1) * sizeof(double));
    if (!sim->xbuf || !sim->ybuf || SUNContext_Create(NULL, &sim->ctx) != 0) {
        arch_sim_destroy(sim);
        return arch_error_set(err, ARCH_ENOMEM, NULL, "cannot create the SUNDIALS context");
    }
    sim->y = N_VNew_Serial((sunindextype)nz, sim->ctx);
    sim->ytmp = N_VNew_Serial((sunindextype)nz, sim->ctx);
    sim->J = SUNDenseMatrix((sunindextype)nz, (sunindextype)nz, sim->ctx);
    sim->cvode = CVodeCreate(CV_BDF, sim->ctx);
    if (!sim->y || !sim->ytmp || !sim->J || !sim->cvode) {
        arch_sim_destroy(sim);
        return arch_error_set(err, ARCH_ENOMEM, NULL, "cannot allocate the CVODE workspaces");
    }
    if (sim->J)
        arch_lsolver_matrix_ops(sim->J);
    sim->LS = arch_lsolver_create(sim->ctx, nz, 2 + Q);
    rc = arch_model_initial_state(&sim->model, &sim->scene, N_VGetArrayPointer(sim->y), err);
    if (rc != ARCH_OK || !sim->LS) {
        arch_sim_destroy(sim);
        return rc != ARCH_OK
                   ? rc
                   : arch_error_set(err, ARCH_ENOMEM, NULL, "cannot create the linear solver");
    }
    void *cv = sim->cvode;
    int flag = CVodeSetErrHandlerFn(cv, cv_err_handler, sim);
    flag = flag ? flag : CVodeInit(cv, cv_rhs, 0.0, sim->y);
    flag = flag ? flag : CVodeSetUserData(cv, sim);
    flag = flag ? flag : CVodeWFtolerances(cv, cv_ewt);
    flag = flag ? flag : CVodeSetLinearSolver(cv, sim->LS, sim->J);
    if (!flag && sim->scene.numerics.jacobian == ARCH_JACOBIAN_STRUCTURED)
        flag = CVodeSetJacFn(cv, cv_jac);
    flag = flag ? flag : CVodeSetMaxOrd(cv, (int)sim->scene.numerics.max_order);
    flag = flag ? flag : CVodeSetStopTime(cv, sim->scene.run.t_end);
    /* The RHS is discontinuous at every switch of the ARCH law (model.md 4.1, 7.3 item 7):
     * tolerate many error-test and convergence failures before giving up on a step. */
    flag = flag ? flag : CVodeSetMaxErrTestFails(cv, (int)sim->scene.numerics.max_err_test_fails);
    flag = flag ? flag : CVodeSetMaxConvFails(cv, (int)sim->scene.numerics.max_conv_fails);
    flag = flag ? flag : CVodeSetMaxNumSteps(cv, 1000000);
    sim->events = sim->scene.numerics.switch_events && sim->model.P > 0 &&
                  (sim->scene.effects.active == ARCH_ACTIVE_ARCH ||
                   sim->scene.effects.active == ARCH_ACTIVE_ARCH_ASYMMETRIC);
    if (!flag && sim->events)
        flag = CVodeRootInit(cv, (int)(2 * sim->model.P), cv_roots);
    if (flag) {
        char nb[32];
        arch_sim_destroy(sim);
        arch_error_set(err, ARCH_ECVODE, NULL, "CVODE set-up failed: %s",
                       flag_name(flag, nb, sizeof nb));
        if (err)
            err->foreign = flag;
        return ARCH_ECVODE;
    }
    *out = sim;
    return ARCH_OK;
}

/* ---- samples ---------------------------------------------------------------------------- */
size_t arch_sample_width(size_t Q)
{
    size_t w = 0;
#define SAMPLE_X(name, a, b) w += ARCH_SAMPLE_ROW(a, b, Q);
    ARCH_SAMPLE_ARRAY_TABLE(SAMPLE_X)
#undef SAMPLE_X
    return w;
}

static arch_status samples_reserve(arch_samples *s, size_t Q, size_t cap)
{
    if (cap <= s->cap)
        return ARCH_OK;
    struct { double **p; size_t per; } arr[] = {
#define SAMPLE_X(name, a, b) {&s->name, ARCH_SAMPLE_ROW(a, b, Q)},
        ARCH_SAMPLE_ARRAY_TABLE(SAMPLE_X)
#undef SAMPLE_X
    };
    for (size_t i = 0; i < sizeof arr / sizeof arr[0]; ++i) {
        double *p = realloc(*arr[i].p, cap * arr[i].per * sizeof(double));
        if (!p)
            return ARCH_ENOMEM;
        *arr[i].p = p;
    }
    s->cap = cap;
    return ARCH_OK;
}

static arch_status store_sample(arch_sim *sim, arch_samples *s, double t, const double *z)
{
    const arch_model *mo = &sim->model;
    const size_t Q = mo->Q;
    if (s->n == s->cap) {
        arch_status rc = samples_reserve(s, Q, s->cap ? 2 * s->cap : 64);
        if (rc != ARCH_OK)
            return rc;
    }
    const size_t i = s->n;
    s->t[i] = t;
    s->x0[i] = z[0];
    s->y0[i] = z[1];
    s->phi[i] = z[2];
    memcpy(s->theta + i * Q, z + 2, Q * sizeof(double));
    for (size_t j = 2; j <= Q; ++j) {
        s->kappa[i * (Q - 1) + j - 2] = (z[2 + j - 1] - z[2 + j - 2]) * (double)Q;
        s->m[i * (Q - 1) + j - 2] = (j - 2 < mo->P) ? z[2 + Q + j - 2] : 0.0;
    }
    arch_model_positions(mo, z, s->x + i * (Q + 1), s->y + i * (Q + 1));
    arch_model_track_distances(&sim->model, z, s->x + i * (Q + 1), s->y + i * (Q + 1));
    s->n++;
    return ARCH_OK;
}

static int finite_vec(const double *v, size_t n)
{
    for (size_t i = 0; i < n; ++i)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

/* Map a CVODE failure to our vocabulary; prefer the reason our callbacks recorded. */
static arch_status cvode_failure(arch_sim *sim, int flag, double t, arch_error *e)
{
    arch_status code = ARCH_ECVODE;
    const int why = sim->model.diag.last_fail;
    if ((flag == CV_RHSFUNC_FAIL || flag == CV_REPTD_RHSFUNC_ERR || flag == CV_UNREC_RHSFUNC_ERR ||
         flag == CV_FIRST_RHSFUNC_ERR || flag == CV_LSETUP_FAIL || flag == CV_CONV_FAILURE) &&
        (why == ARCH_ESINGULAR || why == ARCH_ENONFINITE))
        code = (arch_status)why;
    e->code = code;
    e->foreign = flag;
    e->t = t;
    char detail[sizeof e->message];
    snprintf(detail, sizeof detail, "%s", sim->cb_err.message);
    char nb[32];
    snprintf(e->message, sizeof e->message, "%s at t = %.6g%s%s%s", flag_name(flag, nb, sizeof nb), t,
             code == ARCH_ECVODE ? "" : " (", code == ARCH_ECVODE ? "" : arch_strerror(code),
             code == ARCH_ECVODE ? "" : ")");
    if (detail[0]) {
        size_t len = strlen(e->message);
        snprintf(e->message + len, sizeof e->message - len, ": %s", detail);
    }
    return code;
}

/* CVODE's counters since the last (re)initialisation: steps, error-test failures, nonlinear
 * convergence failures, nonlinear iterations. */
static void cvode_counters(void *cv, long c[4])
{
    c[0] = c[1] = c[2] = c[3] = 0;
    CVodeGetNumSteps(cv, &c[0]);
    CVodeGetNumErrTestFails(cv, &c[1]);
    CVodeGetNumNonlinSolvConvFails(cv, &c[2]);
    CVodeGetNumNonlinSolvIters(cv, &c[3]);
}

static void collect_stats(arch_sim *sim, arch_result *res)
{
    sunrealtype h = 0;
    void *cv = sim->cvode;
    long c[4];
    cvode_counters(cv, c);
    sim->cost.steps = sim->base[0] + c[0];
    sim->cost.err_test_fails = sim->base[1] + c[1];
    sim->cost.nonlin_conv_fails = sim->base[2] + c[2];
    sim->cost.nonlin_iters = sim->base[3] + c[3];
    if (sim->scene.numerics.jacobian == ARCH_JACOBIAN_FD) {
        /* CVODE's own difference-quotient Jacobians; their RHS calls are in rhs_evals already */
        long nje = 0;
        if (CVodeGetNumJacEvals(cv, &nje) == CV_SUCCESS)
            sim->cost.jac_evals = sim->base_jac + nje;
    }
    if (CVodeGetLastStep(cv, &h) == CV_SUCCESS)
        sim->cost.last_step = h;
    res->cost = sim->cost;
    const arch_model_diag *d = &sim->model.diag;
    res->diag.max_force_imbalance = d->max_force_imbalance;
    res->diag.max_moment_imbalance = d->max_moment_imbalance;
    res->diag.accepted_force_imbalance = d->acc_force_imbalance;
    res->diag.accepted_moment_imbalance = d->acc_moment_imbalance;
    res->diag.min_dist_flag = d->min_dist_flag;
    res->diag.min_dist_head = sim->model.has_head ? d->min_dist_head : INFINITY;
    res->diag.rcond = arch_model_rcond(&sim->model);
    res->diag.repulsion_pairs = d->rep_pairs;
    res->diag.contact_t_first = sim->contact_t_first;
    res->diag.contact_episodes = sim->contact_episodes;
    res->diag.contact_steps = sim->contact_steps;
}

/* The caller's monotonic clock if it gave one, else the calendar clock (arch_callbacks). */
static double run_clock(const arch_callbacks *cb)
{
    return cb && cb->clock ? cb->clock(cb->user) : arch_wall_clock();
}

arch_status arch_sim_run(arch_sim *sim, const arch_callbacks *cb, arch_result *res)
{
    const double wall0 = run_clock(cb);
    arch_error *e = &res->error;
    arch_error_clear(e);
    if (sim->ran) {
        res->status =
            arch_error_set(e, ARCH_EINVAL, NULL, "arch_sim_run: a simulation runs only once");
        return res->status;
    }
    sim->ran = 1;
    const arch_run_opts *ro = &sim->scene.run;
    const size_t Q = sim->model.Q, nz = sim->model.nz;
    arch_samples *s = &res->samples;
    s->Q = Q;
    s->n_m = sim->model.P;
    /* The buffers grow as samples come (store_sample doubles them): a run that stops early
     * (periodic, wall budget, failure) never holds memory for samples it did not store. */
    const size_t nout = (size_t)floor(ro->t_end / ro->output_dt * (1.0 + 1e-12)) + 1;
    arch_status rc = samples_reserve(s, Q, nout + 1 < 256 ? nout + 1 : 256);
    double *z = N_VGetArrayPointer(sim->y);
    if (rc == ARCH_OK)
        rc = store_sample(sim, s, 0.0, z);
    if (rc != ARCH_OK) {
        res->status = arch_error_set(e, rc, NULL, "cannot allocate the sample buffers");
        return rc;
    }
    arch_beat_state beat = ARCH_BEAT_CONTINUE;
    arch_beat_info info;
    arch_beat_tracker_state(&sim->tracker, &info);
    rc = arch_beat_tracker_push(&sim->tracker, s, 0, e);
    size_t next = 1;
    double t = 0.0, last_cb = wall0;
    /* In one-step mode CVODE reads tout only on the first call (and after a restart), for the
     * direction and the scale of its first step. One output spacing past the current time, not
     * t_end, gives that scale, so a run is the same step for step whatever its t_end: a longer
     * run reproduces a shorter one up to the shorter one's end. (After a restart at a switching
     * event tout must lie ahead of t, or CVODE rejects the stop time as behind it.) */
    const double t_scale = fmin(ro->t_end, ro->output_dt);
    while (rc == ARCH_OK && t < ro->t_end && beat == ARCH_BEAT_CONTINUE) {
        const int flag = CVode(sim->cvode, t + t_scale, sim->y, &t, CV_ONE_STEP);
        if (flag < 0) {
            rc = cvode_failure(sim, flag, t, e);
            break;
        }
        if (flag == CV_ROOT_RETURN) {
            /* A node crossed a switching surface at t: restart the BDF history there, at order
             * one, instead of letting the next steps straddle the discontinuity. */
            sim->cost.switch_events++;
            long c[4];
            cvode_counters(sim->cvode, c); /* CVodeReInit resets them */
            for (int k = 0; k < 4; ++k)
                sim->base[k] += c[k];
            long nje = 0;
            if (CVodeGetNumJacEvals(sim->cvode, &nje) == CV_SUCCESS)
                sim->base_jac += nje;
            if (CVodeReInit(sim->cvode, t, sim->y) != CV_SUCCESS) {
                rc =
                    arch_error_set(e, ARCH_ECVODE, NULL, "CVodeReInit failed at a switching event");
                e->t = t;
                break;
            }
        }
        /* The balance of the accepted step: its last RHS was the corrector's final iterate (a
         * root return or the stop time evaluates no RHS after it). A clamped base keeps NaN:
         * its reaction balances the swimmer. */
        arch_model_diag *md = &sim->model.diag;
        if (!sim->model.clamped) {
            md->acc_force_imbalance = fmax(md->acc_force_imbalance, md->last_force_imbalance);
            md->acc_moment_imbalance = fmax(md->acc_moment_imbalance, md->last_moment_imbalance);
        }
        if (!finite_vec(z, nz)) {
            rc =
                arch_error_set(e, ARCH_ENONFINITE, NULL, "non-finite state after an accepted step");
            e->t = t;
            break;
        }
        /* Contact after every accepted step: counted in the diagnostics whether or not it ends
         * the run (the first time, the entries into contact, the steps spent in it). */
        {
            char msg[200];
            arch_model_positions(&sim->model, z, sim->xbuf, sim->ybuf);
            const int in = arch_model_contact(&sim->model, z, sim->xbuf, sim->ybuf, msg, sizeof msg);
            if (in && sim->contact_steps++ == 0)
                sim->contact_t_first = t;
            if (in && !sim->in_contact)
                sim->contact_episodes++;
            sim->in_contact = in;
            if (in && ro->stop_on_contact) {
                rc = arch_error_set(e, ARCH_ECONTACT, NULL, "%s", msg);
                e->t = t;
                break;
            }
        }
        /* Samples passed by this step, from CVODE's interpolant. */
        while (next < nout && (double)next * ro->output_dt <= t * (1.0 + 1e-13)) {
            const double tout = (double)next * ro->output_dt;
            double *zo = N_VGetArrayPointer(sim->ytmp);
            if (CVodeGetDky(sim->cvode, tout, 0, sim->ytmp) != CV_SUCCESS)
                memcpy(zo, z, nz * sizeof(double));
            if (!finite_vec(zo, nz)) {
                rc = arch_error_set(e, ARCH_ENONFINITE, NULL,
                                    "non-finite interpolated state at an output time");
                e->t = tout;
                break;
            }
            rc = store_sample(sim, s, tout, zo);
            if (rc != ARCH_OK) {
                arch_error_set(e, rc, NULL, "cannot grow the sample buffers");
                break;
            }
            ++next;
            rc = arch_beat_tracker_push(&sim->tracker, s, s->n - 1, e);
            if (rc != ARCH_OK) {
                e->t = tout;
                break;
            }
            beat = arch_beat_tracker_state(&sim->tracker, &info);
            if (ro->stop_when_periodic && beat != ARCH_BEAT_CONTINUE) {
                /* The run ends at the sample that completed the test, with its state. */
                t = tout;
                memcpy(z, zo, nz * sizeof(double));
                break;
            }
            beat = ARCH_BEAT_CONTINUE;
        }
        if (rc != ARCH_OK || beat != ARCH_BEAT_CONTINUE)
            break;
        long nst = 0;
        CVodeGetNumSteps(sim->cvode, &nst);
        nst += sim->base[0];
        const double wall = run_clock(cb);
        if (ro->wall_budget > 0.0 && wall - wall0 > ro->wall_budget) {
            char msg[128];
            snprintf(msg, sizeof msg, "wall-clock budget of %g s spent at t = %.6g", ro->wall_budget, t);
            rc = arch_error_set(e, ARCH_EWALL, NULL, "%s", msg);
            e->t = t;
            break;
        }
        if (ro->max_steps > 0 && (size_t)nst >= ro->max_steps && t < ro->t_end) {
            char msg[128];
            snprintf(msg, sizeof msg, "step budget of %zu steps spent at t = %.6g", ro->max_steps, t);
            rc = arch_error_set(e, ARCH_ESTEPS, NULL, "%s", msg);
            e->t = t;
            break;
        }
        if (cb && cb->progress && (wall - last_cb >= cb->progress_interval || t >= ro->t_end)) {
            last_cb = wall;
            const arch_progress p = {t,           ro->t_end, nst, wall - wall0, info.beats,
                                     ro->max_beats, info.residual};
            if (cb->progress(cb->user, &p) != 0) {
                rc = arch_error_set(e, ARCH_ECANCELED, NULL, "canceled by the caller");
                e->t = t;
                break;
            }
        }
    }
    res->t_final = t;
    res->n_state = nz;
    res->z_final = malloc(nz * sizeof(double));
    if (res->z_final)
        memcpy(res->z_final, z, nz * sizeof(double));
    collect_stats(sim, res);
    /* Metrics of the final beats, for every run (a partial run reports what it has). */
    const arch_beat_state bs =
        ro->stop_when_periodic ? arch_beat_tracker_state(&sim->tracker, NULL) : ARCH_BEAT_CONTINUE;
    res->stop_reason = arch_stop_reason_from(rc, rc == ARCH_OK ? bs : ARCH_BEAT_CONTINUE);
    arch_error merr;
    arch_error_clear(&merr);
    if (s->n >= 2 &&
        arch_metrics_compute(s, &sim->beat_opts, (arch_stop_reason)res->stop_reason, &res->metrics,
                             &merr) == ARCH_ENOMEM &&
        rc == ARCH_OK) {
        rc = arch_error_set(e, ARCH_ENOMEM, NULL, "cannot allocate the metrics");
    }
    res->metrics.stop_reason = res->stop_reason;
    res->cost.wall = run_clock(cb) - wall0 + sim->cost.wall_setup;
    res->cost.wall_integrator = res->cost.wall - res->cost.wall_setup - res->cost.wall_assembly -
                                res->cost.wall_solve - res->cost.wall_jacobian;
    res->status = rc;
    e->code = rc;
    return rc;
}

void arch_result_init(arch_result *res)
{
    memset(res, 0, sizeof *res);
    arch_error_clear(&res->error);
    arch_metrics_init(&res->metrics);
    res->stop_reason = ARCH_STOP_T_END;
    /* not measured until a run says otherwise (and absent from results stored before them) */
    res->diag.accepted_force_imbalance = res->diag.accepted_moment_imbalance = NAN;
    res->diag.contact_t_first = NAN;
}

void arch_result_fini(arch_result *res)
{
    if (!res)
        return;
    arch_samples *s = &res->samples;
    free(s->t);
    free(s->x0);
    free(s->y0);
    free(s->phi);
    free(s->theta);
    free(s->m);
    free(s->kappa);
    free(s->x);
    free(s->y);
    free(res->z_final);
    arch_metrics_fini(&res->metrics);
    memset(res, 0, sizeof *res);
}

arch_status arch_run(const arch_scene *sc, const arch_callbacks *cb, arch_result *res)
{
    arch_sim *sim = NULL;
    arch_status rc = arch_sim_create(sc, &sim, &res->error);
    if (rc != ARCH_OK) {
        res->status = rc;
        res->error.code = rc;
        return rc;
    }
    rc = arch_sim_run(sim, cb, res);
    arch_sim_destroy(sim);
    return rc;
}
