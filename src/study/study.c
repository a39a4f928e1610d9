/*
 * study.c — the accuracy study's plan and analysis (contract in study.h; method in
 * docs/accuracy.md): the ladders and the quick set, the distinct runs and their keys, the
 * errors of every rung against its reference and the observed orders of convergence.
 *
 * DESIGN. The plan is a pure function of the spec: the same spec always gives the same runs in
 * the same order with the same keys, which is what lets the CLI keep results in files named by
 * key and the service keep them in the shared result cache. Runs are deduplicated by key, so a
 * rung at the scene's own value in several ladders is one run. The analysis reads only what
 * the caller handed to the runs; a run without a result leaves NaN ("n/a") in its rungs, never
 * a missing row.
 */
#include "study.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "study_vocab.h"
#include "study_num.h"

#define STUDY_REF_FACTOR 10.0 /* fit only rungs with error above this times the ref's estimate */

/* The spec member of each knob's ladder, for fault paths. */
static const char *const knob_members[STUDY_KNOB_COUNT] = {"Q", "head", "eps", "rtol"};

/* ---------------------------------------------------------------------------------------------
 * The specification.
 * ------------------------------------------------------------------------------------------- */
/* The default ladders and the quick set (docs/accuracy.md). */
typedef struct {
    double v[STUDY_KNOB_COUNT][STUDY_MAX_RUNGS];
    size_t n[STUDY_KNOB_COUNT];
    size_t head_nq[STUDY_MAX_RUNGS];
    size_t ref_q, ref_nf, ref_nq;
    double ref_rtol;
    double t_end; /* tau_d */
} ladder_set;

static const ladder_set ladders_full = {
    .v = {{20, 40, 60, 80, 120}, {2, 4, 6}, {0.02, 0.01, 0.005}, {1e-3, 1e-4, 1e-5, 1e-6}},
    .n = {5, 3, 3, 4},
    .head_nq = {6, 10, 16},
    .ref_q = 160,
    .ref_nf = 8,
    .ref_nq = 24,
    .ref_rtol = 1e-8,
    .t_end = 300};

static const ladder_set ladders_quick = {.v = {{20, 40}, {2}, {0.02, 0.01}, {1e-3, 1e-4}},
                                         .n = {2, 1, 2, 2},
                                         .head_nq = {6},
                                         .ref_q = 60,
                                         .ref_nf = 4,
                                         .ref_nq = 10,
                                         .ref_rtol = 1e-5,
                                         .t_end = 40};

/* The quick set's base discretisation. */
#define QUICK_Q 20
#define QUICK_NF 2
#define QUICK_NQ 6

void study_spec_init(study_spec *sp, int quick)
{
    const ladder_set *l = quick ? &ladders_quick : &ladders_full;
    memset(sp, 0, sizeof *sp);
    arch_scene_init(&sp->scene);
    memcpy(sp->ladder, l->v, sizeof sp->ladder);
    memcpy(sp->n_ladder, l->n, sizeof sp->n_ladder);
    memcpy(sp->ladder_nq, l->head_nq, sizeof sp->ladder_nq);
    sp->ref_q = l->ref_q;
    sp->ref_nf = l->ref_nf;
    sp->ref_nq = l->ref_nq;
    sp->ref_rtol = l->ref_rtol;
    sp->t_end = l->t_end;
    sp->wall_budget = 0.0;
    sp->quick = quick != 0;
}

void study_spec_fini(study_spec *sp)
{
    if (sp)
        arch_scene_fini(&sp->scene);
}

arch_status study_spec_set_scene(study_spec *sp, const arch_scene *sc)
{
    arch_scene copy;
    if (arch_scene_copy(&copy, sc) != ARCH_OK)
        return ARCH_ENOMEM;
    arch_scene_fini(&sp->scene);
    sp->scene = copy;
    return ARCH_OK;
}

arch_status study_spec_base(const study_spec *sp, arch_scene *base)
{
    if (arch_scene_copy(base, &sp->scene) != ARCH_OK)
        return ARCH_ENOMEM;
    if (sp->quick) {
        base->numerics.Q = QUICK_Q;
        base->numerics.head_nf = QUICK_NF;
        base->numerics.head_nq = QUICK_NQ;
    }
    base->run.t_end = sp->t_end;
    base->run.wall_budget = sp->wall_budget;
    return ARCH_OK;
}

/* A deep copy of a spec (its scene copied). */
static arch_status spec_copy(study_spec *dst, const study_spec *src)
{
    *dst = *src;
    return arch_scene_copy(&dst->scene, &src->scene);
}

/* ---------------------------------------------------------------------------------------------
 * The plan.
 * ------------------------------------------------------------------------------------------- */
static void fault_set(study_fault *f, study_fault_kind kind, const char *label, const char *path)
{
    if (!f)
        return;
    f->kind = kind;
    snprintf(f->label, sizeof f->label, "%s", label ? label : "");
    snprintf(f->path, sizeof f->path, "%s", path ? path : "");
}

/* Where an invalid run's field came from: the study option behind run.t_end or
 * run.wall_budget, the reference's member for its knobs, else the rung's own spec path. */
static void scene_fault_path(const char *field, const char *rung_path, int is_reference, char *out,
                             size_t cap)
{
    if (strcmp(field, "run.t_end") == 0) {
        snprintf(out, cap, "t_end");
    } else if (strcmp(field, "run.wall_budget") == 0) {
        snprintf(out, cap, "wall_budget");
    } else if (is_reference) {
        const char *m = strcmp(field, "numerics.Q") == 0         ? ".Q"
                        : strcmp(field, "numerics.head_nf") == 0 ? ".head_nf"
                        : strcmp(field, "numerics.head_nq") == 0 ? ".head_nq"
                        : strcmp(field, "numerics.rtol") == 0 || strcmp(field, "numerics.atol") == 0
                            ? ".rtol"
                            : "";
        snprintf(out, cap, "reference%s", m);
    } else {
        snprintf(out, cap, "%s", rung_path);
    }
}

/* Index of the run with sc's key, adding it (sc taken) when new. Returns STUDY_MAX_RUNS on
 * failure (fault filled; sc finalised). */
static size_t add_run(study *st, arch_scene *sc, const char *label, const char *path,
                      int is_reference, study_fault *fault)
{
    arch_error err;
    arch_scene keyed;
    char key[65];
    arch_error_clear(&err);
    if (arch_scene_validate(sc, &err) != ARCH_OK) {
        char where[64];
        scene_fault_path(err.field, path, is_reference, where, sizeof where);
        fault_set(fault, STUDY_FAULT_SCENE, label, where);
        if (fault)
            fault->err = err;
        arch_scene_fini(sc);
        return STUDY_MAX_RUNS;
    }
    /* The key ignores the wall budget: a budget does not change a finished result. */
    if (arch_scene_copy(&keyed, sc) != ARCH_OK) {
        fault_set(fault, STUDY_FAULT_NOMEM, label, path);
        arch_scene_fini(sc);
        return STUDY_MAX_RUNS;
    }
    keyed.run.wall_budget = 0.0;
    arch_status ks = codec_cache_key(&keyed, NULL, key);
    arch_scene_fini(&keyed);
    if (ks != ARCH_OK) {
        fault_set(fault, ks == ARCH_ENOMEM ? STUDY_FAULT_NOMEM : STUDY_FAULT_KEY, label, path);
        arch_scene_fini(sc);
        return STUDY_MAX_RUNS;
    }
    for (size_t i = 0; i < st->n_runs; ++i)
        if (strcmp(st->runs[i].key, key) == 0) {
            arch_scene_fini(sc);
            return i;
        }
    if (st->n_runs == STUDY_MAX_RUNS) {
        fault_set(fault, STUDY_FAULT_TOO_MANY, label, path);
        arch_scene_fini(sc);
        return STUDY_MAX_RUNS;
    }
    study_run *r = &st->runs[st->n_runs];
    memset(r, 0, sizeof *r);
    r->sc = *sc;
    memcpy(r->key, key, sizeof key);
    snprintf(r->label, sizeof r->label, "%s", label);
    arch_result_init(&r->res);
    r->wall_per_beat = NAN;
    return st->n_runs++;
}

/* The base scene with the knob of rung (knob, value, nq) set; new scene in *out. */
static int rung_scene(const study *st, study_knob knob, double value, size_t nq, arch_scene *out)
{
    if (arch_scene_copy(out, &st->base) != ARCH_OK)
        return -1;
    switch (knob) {
    case STUDY_KNOB_Q:
        out->numerics.Q = (size_t)value;
        break;
    case STUDY_KNOB_HEAD:
        out->numerics.head_nf = (size_t)value;
        out->numerics.head_nq = nq;
        break;
    case STUDY_KNOB_EPS:
        out->numerics.eps_flag = out->numerics.eps_head = value;
        break;
    case STUDY_KNOB_RTOL:
        out->numerics.rtol = value;
        out->numerics.atol = study_atol_of(value);
        break;
    case STUDY_KNOB_COUNT:
        break;
    }
    return 0;
}

static arch_status study_build(study *st, study_fault *fault)
{
    const study_spec *sp = &st->spec;
    arch_scene sc;
    /* The main reference: finest Q, head and rtol together, the scene's eps. */
    if (arch_scene_copy(&sc, &st->base) != ARCH_OK)
        goto nomem;
    sc.numerics.Q = sp->ref_q;
    sc.numerics.head_nf = sp->ref_nf;
    sc.numerics.head_nq = sp->ref_nq;
    sc.numerics.rtol = sp->ref_rtol;
    sc.numerics.atol = study_atol_of(sp->ref_rtol);
    if ((st->ref_run = add_run(st, &sc, "reference", "reference", 1, fault)) == STUDY_MAX_RUNS)
        goto fail;
    /* The eps ladder's own reference is its smallest eps. */
    size_t eps_min = 0;
    for (size_t i = 1; i < sp->n_ladder[STUDY_KNOB_EPS]; ++i)
        if (sp->ladder[STUDY_KNOB_EPS][i] < sp->ladder[STUDY_KNOB_EPS][eps_min])
            eps_min = i;
    size_t eps_ref_run = STUDY_MAX_RUNS;
    char path[64];
    if (sp->n_ladder[STUDY_KNOB_EPS]) {
        if (rung_scene(st, STUDY_KNOB_EPS, sp->ladder[STUDY_KNOB_EPS][eps_min], 0, &sc))
            goto nomem;
        char label[48] = "eps=";
        study_format_value(label + 4, sizeof label - 4, sp->ladder[STUDY_KNOB_EPS][eps_min]);
        snprintf(path, sizeof path, "ladders.eps[%zu]", eps_min);
        if ((eps_ref_run = add_run(st, &sc, label, path, 0, fault)) == STUDY_MAX_RUNS)
            goto fail;
    }
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k)
        for (size_t i = 0; i < sp->n_ladder[k]; ++i) {
            int is_eps_ref = k == STUDY_KNOB_EPS && i == eps_min;
            study_rung *g = &st->rungs[st->n_rungs];
            memset(g, 0, sizeof *g);
            g->knob = (study_knob)k;
            g->value = sp->ladder[k][i];
            g->nq = k == STUDY_KNOB_HEAD ? sp->ladder_nq[i] : 0;
            if (k == STUDY_KNOB_HEAD)
                snprintf(g->label, sizeof g->label, "%zu:%zu", (size_t)g->value, g->nq);
            else
                study_format_value(g->label, sizeof g->label, g->value);
            g->h = k == STUDY_KNOB_Q || k == STUDY_KNOB_HEAD ? 1.0 / g->value : g->value;
            g->is_ref = is_eps_ref;
            char label[48];
            snprintf(label, sizeof label, "%s=%s", study_knob_name((study_knob)k), g->label);
            snprintf(path, sizeof path, "ladders.%s[%zu]", knob_members[k], i);
            if (rung_scene(st, g->knob, g->value, g->nq, &sc))
                goto nomem;
            if ((g->run = add_run(st, &sc, label, path, 0, fault)) == STUDY_MAX_RUNS)
                goto fail;
            g->ref = k == STUDY_KNOB_EPS ? eps_ref_run : st->ref_run;
            for (int e = 0; e < STUDY_ERR_COUNT; ++e)
                g->err[e] = NAN;
            st->n_rungs++;
        }
    return ARCH_OK;
nomem:
    fault_set(fault, STUDY_FAULT_NOMEM, "", "");
    return ARCH_ENOMEM;
fail:
    return fault && fault->kind == STUDY_FAULT_NOMEM ? ARCH_ENOMEM : ARCH_EINVAL;
}

arch_status study_create(const study_spec *sp, study **out, study_fault *fault)
{
    arch_status rc = ARCH_OK;
    *out = NULL;
    if (fault) {
        memset(fault, 0, sizeof *fault);
        arch_error_clear(&fault->err);
    }
    study *st = calloc(1, sizeof *st); /* large: the runs and their results */
    if (!st) {
        fault_set(fault, STUDY_FAULT_NOMEM, "", "");
        return ARCH_ENOMEM;
    }
    arch_scene_init(&st->base);
    arch_scene_init(&st->spec.scene);
    if (spec_copy(&st->spec, sp) != ARCH_OK) {
        arch_scene_init(&st->spec.scene);
        rc = ARCH_ENOMEM;
    } else {
        arch_scene_fini(&st->base);
        rc = study_spec_base(sp, &st->base);
        if (rc != ARCH_OK)
            arch_scene_init(&st->base);
    }
    if (rc != ARCH_OK) {
        fault_set(fault, STUDY_FAULT_NOMEM, "", "");
        goto done;
    }
    rc = study_build(st, fault);
done:
    if (rc != ARCH_OK) {
        study_destroy(st);
        return rc;
    }
    *out = st;
    return ARCH_OK;
}

static void run_clear(study_run *r)
{
    if (r->loaded)
        arch_result_fini(&r->res);
    arch_result_init(&r->res);
    r->loaded = 0;
    r->stop[0] = '\0';
    r->wall_per_beat = NAN;
}

void study_destroy(study *st)
{
    if (!st)
        return;
    for (size_t i = 0; i < st->n_runs; ++i) {
        run_clear(&st->runs[i]);
        arch_result_fini(&st->runs[i].res);
        arch_scene_fini(&st->runs[i].sc);
    }
    arch_scene_fini(&st->base);
    study_spec_fini(&st->spec);
    free(st);
}

void study_run_take_result(study_run *r, arch_result *res)
{
    run_clear(r);
    r->res = *res;
    arch_result_init(res);
    r->loaded = 1;
    snprintf(r->status, sizeof r->status, "%s", arch_status_name(r->res.status));
    snprintf(r->stop, sizeof r->stop, "%s",
             arch_stop_reason_name((arch_stop_reason)r->res.stop_reason));
    double T = r->res.metrics.period;
    r->wall_per_beat =
        T > 0.0 && r->res.t_final > 0.0 ? r->res.cost.wall * T / r->res.t_final : NAN;
}

void study_run_set_missing(study_run *r, const char *reason)
{
    run_clear(r);
    snprintf(r->status, sizeof r->status, "%s", reason ? reason : "");
}

/* ---------------------------------------------------------------------------------------------
 * Errors and orders.
 * ------------------------------------------------------------------------------------------- */
static double rel_err(double v, double ref)
{
    return isfinite(v) && isfinite(ref) && ref != 0.0 ? fabs(v - ref) / fabs(ref) : NAN;
}

/* Shape error of run a against run b at each phase of their windows ma, mb; err[0..3] and the
 * max in *worst. */
static void shape_errors(const study_run *a, const arch_metrics *ma, const study_run *b,
                         const arch_metrics *mb, double *err, double *worst)
{
    const arch_samples *sa = &a->res.samples, *sb = &b->res.samples;
    double *pa = sa->Q ? malloc(sa->Q * sizeof *pa) : NULL;
    double *pb = sb->Q ? malloc(sb->Q * sizeof *pb) : NULL;
    *worst = NAN;
    for (int f = 0; f < STUDY_N_PHASES; ++f) {
        double ph = 0.25 * f;
        err[f] = NAN;
        if (!pa || !pb || !isfinite(ma->t_begin) || !isfinite(mb->t_begin))
            continue;
        if (study_shape_at(sa, ma->t_begin + ph * ma->period, pa) ||
            study_shape_at(sb, mb->t_begin + ph * mb->period, pb))
            continue;
        err[f] = study_shape_diff(pa, sa->Q, pb, sb->Q);
        if (isfinite(err[f]) && !(err[f] <= *worst))
            *worst = err[f];
    }
    free(pa);
    free(pb);
}

static double curvature_error(const arch_metrics *ma, const arch_metrics *mb)
{
    size_t na = ma->n_curvature, nb = mb->n_curvature;
    if (na < 2 || nb < 2 || !ma->mean_abs_curvature || !mb->mean_abs_curvature)
        return NAN;
    double *sa = malloc(na * sizeof *sa), *sb = malloc(nb * sizeof *sb);
    double e = NAN;
    if (sa && sb) {
        for (size_t j = 0; j < na; ++j)
            sa[j] = (double)j / (double)(na - 1);
        for (size_t j = 0; j < nb; ++j)
            sb[j] = (double)j / (double)(nb - 1);
        e = study_l2_rel(sa, ma->mean_abs_curvature, na, sb, mb->mean_abs_curvature, nb);
    }
    free(sa);
    free(sb);
    return e;
}

/* Errors of run a against run b over the same beats — both start from the same shape and pass
 * through the same transient, so they are compared over the window ending with the last beat
 * both have. err[STUDY_ERR_COUNT] (NaN where undefined); the window's end beat (0: none) and
 * the frequency and vsl of both over it in val[2], ref_val[2]. */
static size_t pair_errors(const study_run *a, const study_run *b, double *err, double *val,
                          double *ref_val)
{
    for (int e = 0; e < STUDY_ERR_COUNT; ++e)
        err[e] = NAN;
    val[0] = val[1] = ref_val[0] = ref_val[1] = NAN;
    if (!a->loaded || !b->loaded)
        return 0;
    size_t na = a->res.metrics.beats_simulated, nb = b->res.metrics.beats_simulated;
    size_t w = na < nb ? na : nb;
    if (w == 0)
        return 0;
    arch_metrics ma, mb;
    arch_metrics_init(&ma);
    arch_metrics_init(&mb);
    arch_beat_opts oa, ob;
    arch_scene_beat_opts(&a->sc, &oa);
    arch_scene_beat_opts(&b->sc, &ob);
    if (arch_metrics_at_beat(&a->res.samples, &oa, w, (arch_stop_reason)a->res.stop_reason, &ma,
                             NULL) == ARCH_OK &&
        arch_metrics_at_beat(&b->res.samples, &ob, w, (arch_stop_reason)b->res.stop_reason, &mb,
                             NULL) == ARCH_OK) {
        val[0] = ma.frequency;
        val[1] = ma.vsl_per_beat;
        ref_val[0] = mb.frequency;
        ref_val[1] = mb.vsl_per_beat;
        err[STUDY_ERR_FREQ] = rel_err(ma.frequency, mb.frequency);
        err[STUDY_ERR_VSL] = rel_err(ma.vsl_per_beat, mb.vsl_per_beat);
        err[STUDY_ERR_CURV] = curvature_error(&ma, &mb);
        shape_errors(a, &ma, b, &mb, &err[STUDY_ERR_WAVE0], &err[STUDY_ERR_WAVE]);
    } else {
        w = 0;
    }
    arch_metrics_fini(&ma);
    arch_metrics_fini(&mb);
    return w;
}

/* The rung of knob k's ladder with the smallest h, or SIZE_MAX; *count its rungs. */
static size_t finest_rung(const study *st, int k, size_t *count)
{
    size_t best = SIZE_MAX;
    *count = 0;
    for (size_t i = 0; i < st->n_rungs; ++i) {
        const study_rung *g = &st->rungs[i];
        if ((int)g->knob != k)
            continue;
        ++*count;
        if (best == SIZE_MAX || g->h < st->rungs[best].h)
            best = i;
    }
    return best;
}

static void rung_errors(const study *st, study_rung *g)
{
    const study_run *a = &st->runs[g->run];
    if (g->is_ref) {
        double val[2], ref_val[2];
        for (int e = 0; e < STUDY_ERR_COUNT; ++e)
            g->err[e] = 0.0;
        g->window =
            pair_errors(a, a, g->own_err, val, ref_val) ? a->res.metrics.beats_simulated : 0;
        g->win_value[0] = g->win_ref_value[0] = val[0];
        g->win_value[1] = g->win_ref_value[1] = val[1];
    } else {
        g->window = pair_errors(a, &st->runs[g->ref], g->err, g->win_value, g->win_ref_value);
    }
    size_t count;
    size_t f = finest_rung(st, (int)g->knob, &count);
    double err[STUDY_ERR_COUNT], val[2], ref_val[2];
    for (int e = 0; e < STUDY_ERR_MAIN; ++e)
        g->own_err[e] = NAN;
    if (f != SIZE_MAX && st->rungs[f].run != g->run) {
        pair_errors(a, &st->runs[st->rungs[f].run], err, val, ref_val);
        for (int e = 0; e < STUDY_ERR_MAIN; ++e)
            g->own_err[e] = err[e];
    }
}

/* Fit knob k's metric e over rungs whose error exceeds floor (NaN floor: all rungs): the
 * errors against the ladder's finest rung when o->own, else against the reference. */
static void fit_knob(study *st, int k, int e, double floor)
{
    double h[STUDY_MAX_RUNGS], y[STUDY_MAX_RUNGS];
    size_t n = 0;
    study_order *o = &st->orders[k][e];
    o->rungs[0] = '\0';
    size_t used = 0;
    for (size_t i = 0; i < st->n_rungs; ++i) {
        study_rung *g = &st->rungs[i];
        if ((int)g->knob != k || g->is_ref)
            continue;
        g->fitted &= ~(1 << e);
        const double err = o->own ? g->own_err[e] : g->err[e];
        if (!(err > 0.0) || (isfinite(floor) && !(err > STUDY_REF_FACTOR * floor)))
            continue;
        h[n] = g->h;
        y[n] = err;
        ++n;
        g->fitted |= 1 << e;
        size_t len = strlen(o->rungs);
        snprintf(o->rungs + len, sizeof o->rungs - len, "%s%s", used++ ? " " : "", g->label);
    }
    o->used = study_order_fit(h, y, n, &o->p, &o->logC);
}

/* C h^p of a fit at h (0 when the fit is missing or not converging). */
static double fit_at(const study_order *o, double h)
{
    return o->used >= 2 && o->p > 0.0 ? exp(o->logC + o->p * log(h)) : 0.0;
}

void study_analyse(study *st)
{
    const study_spec *sp = &st->spec;
    for (size_t i = 0; i < st->n_rungs; ++i)
        rung_errors(st, &st->rungs[i]);
    double h_ref[STUDY_KNOB_COUNT] = {1.0 / (double)sp->ref_q, 1.0 / (double)sp->ref_nf, NAN,
                                      sp->ref_rtol};
    double eps_min = INFINITY;
    for (size_t i = 0; i < sp->n_ladder[STUDY_KNOB_EPS]; ++i)
        eps_min = fmin(eps_min, sp->ladder[STUDY_KNOB_EPS][i]);
    h_ref[STUDY_KNOB_EPS] = eps_min;
    for (int e = 0; e < STUDY_ERR_MAIN; ++e) {
        /* First fit over every rung, the reference's estimated error from it, then the fit over
         * the rungs clear of that estimate. */
        st->ref_est[e] = 0.0;
        for (int k = 0; k < STUDY_KNOB_COUNT; ++k) {
            /* A ladder of 3 rungs or more is fitted against its own finest rung, so that the
             * compared runs differ in this knob only and the other knobs' errors cancel; the
             * eps ladder always is (its finest rung is its reference). */
            size_t count;
            size_t f = finest_rung(st, k, &count);
            study_order *o = &st->orders[k][e];
            o->own = k == STUDY_KNOB_EPS || (count >= 3 && f != SIZE_MAX);
            o->limited = 0;
            fit_knob(st, k, e, NAN);
            double est = fit_at(o, h_ref[k]);
            if (k != STUDY_KNOB_EPS)
                st->ref_est[e] += est;
            double floor = o->own && k != STUDY_KNOB_EPS ? fit_at(o, st->rungs[f].h) : est;
            fit_knob(st, k, e, floor);
            if (st->orders[k][e].used < 2) { /* the reference is not fine enough: say so */
                fit_knob(st, k, e, NAN);
                st->orders[k][e].limited = st->orders[k][e].used >= 2;
            }
            o->ref_est = o->own && k != STUDY_KNOB_EPS ? floor : est;
        }
    }
}
