/*
 * study_json.c — the study spec as JSON (decoding a POST /v1/studies body, the resolved form,
 * its canonical text and key) and the JSON report of an analysed study (contracts in study.h).
 *
 * DESIGN. As for the scene (src/codec/key.c), the canonical text is written from the decoded,
 * resolved spec, never from the request: defaults filled, the quick set folded into the ladders
 * and the base scene, numbers in shortest round-trip form. Two requests that plan the same runs
 * with the same options therefore have one text and one key.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "study_int.h"

#define STUDY_KEY_PREFIX "archsim-study/1\n"
#define COUNT_MAX 1000000 /* the largest count a ladder or the reference may name */

/* ---------------------------------------------------------------------------------------------
 * Decoding.
 * ------------------------------------------------------------------------------------------- */
static const char *type_name(const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_OBJECT:
        return "object";
    case JSON_ARRAY:
        return "array";
    case JSON_STRING:
        return "string";
    case JSON_INTEGER:
        return "integer";
    case JSON_REAL:
        return "real";
    case JSON_TRUE:
        return "true";
    case JSON_FALSE:
        return "false";
    default:
        return "null";
    }
}

/* "PATH must be WHAT (got TYPE)": fmt has one %s, for what. */
static arch_status wrong_type(arch_error *err, const char *path, const char *fmt, const char *what,
                              const json_t *got)
{
    char detail[256];
    snprintf(detail, sizeof detail, fmt, what);
    return arch_error_set(err, ARCH_EINVAL, path, "%s %s (got %s)", path, detail,
                          got ? type_name(got) : "nothing");
}

/* Every key of obj must be in allowed (NULL-terminated). parent "" is the root. */
static arch_status check_keys(const json_t *obj, const char *parent, const char *const *allowed,
                              arch_error *err)
{
    const char *k;
    const json_t *v;
    json_object_foreach((json_t *)obj, k, v)
    {
        const char *const *a = allowed;
        while (*a && strcmp(*a, k) != 0)
            ++a;
        if (*a)
            continue;
        char list[160] = "", field[128];
        for (a = allowed; *a; ++a) {
            size_t n = strlen(list);
            snprintf(list + n, sizeof list - n, "%s%s", a == allowed ? "" : ", ", *a);
        }
        snprintf(field, sizeof field, "%s%s%.64s", parent, parent[0] ? "." : "", k);
        return arch_error_set(err, ARCH_EINVAL, field, "%s: unknown key; allowed keys are %s",
                              field, list);
    }
    return ARCH_OK;
}

/* A JSON integer in 1..COUNT_MAX. */
static arch_status get_count(const json_t *v, const char *path, size_t *out, arch_error *err)
{
    if (!json_is_integer(v) || json_integer_value(v) < 1 || json_integer_value(v) > COUNT_MAX)
        return wrong_type(err, path, "must be an integer in 1..%s", "1000000", v);
    *out = (size_t)json_integer_value(v);
    return ARCH_OK;
}

/* A finite number > 0 (min_zero: >= 0). */
static arch_status get_positive(const json_t *v, const char *path, int min_zero, double *out,
                                arch_error *err)
{
    double d = json_is_number(v) ? json_number_value(v) : NAN;
    if (!isfinite(d) || (min_zero ? d < 0.0 : !(d > 0.0)))
        return wrong_type(err, path, "must be a finite number %s", min_zero ? ">= 0" : "> 0", v);
    *out = d;
    return ARCH_OK;
}

/* {"head_nf": n, "head_nq": n}: both required (all_required) or each optional. */
static arch_status get_head(const json_t *v, const char *path, size_t *nf, size_t *nq,
                            arch_error *err)
{
    static const char *const keys[] = {"head_nf", "head_nq", NULL};
    char p[96];
    if (!json_is_object(v))
        return wrong_type(err, path, "must be %s", "an object {\"head_nf\": n, \"head_nq\": n}", v);
    arch_status rc = check_keys(v, path, keys, err);
    for (int i = 0; rc == ARCH_OK && i < 2; ++i) {
        snprintf(p, sizeof p, "%s.%s", path, keys[i]);
        rc = get_count(json_object_get(v, keys[i]), p, i == 0 ? nf : nq, err);
    }
    return rc;
}

static arch_status get_ladder(const json_t *a, int k, study_spec *sp, arch_error *err)
{
    static const char *const member[STUDY_KNOB_COUNT] = {"Q", "head", "eps", "rtol"};
    char path[32], item[64];
    snprintf(path, sizeof path, "ladders.%s", member[k]);
    if (!json_is_array(a))
        return wrong_type(err, path, "must be %s", "an array", a);
    if (json_array_size(a) > STUDY_MAX_RUNGS)
        return arch_error_set(err, ARCH_EINVAL, path, "%s has %zu rungs; at most %d", path,
                              json_array_size(a), STUDY_MAX_RUNGS);
    size_t i;
    const json_t *v;
    json_array_foreach(a, i, v)
    {
        snprintf(item, sizeof item, "%s[%zu]", path, i);
        arch_status rc;
        size_t n = 0;
        switch (k) {
        case STUDY_KNOB_Q:
            rc = get_count(v, item, &n, err);
            sp->ladder[k][i] = (double)n;
            break;
        case STUDY_KNOB_HEAD:
            rc = get_head(v, item, &n, &sp->ladder_nq[i], err);
            sp->ladder[k][i] = (double)n;
            break;
        default:
            rc = get_positive(v, item, 0, &sp->ladder[k][i], err);
            break;
        }
        if (rc != ARCH_OK)
            return rc;
    }
    sp->n_ladder[k] = json_array_size(a);
    return ARCH_OK;
}

static arch_status get_ladders(const json_t *obj, study_spec *sp, arch_error *err)
{
    static const char *const keys[] = {"Q", "head", "eps", "rtol", NULL};
    if (!json_is_object(obj))
        return wrong_type(err, "ladders", "must be %s", "an object", obj);
    arch_status rc = check_keys(obj, "ladders", keys, err);
    for (int k = 0; rc == ARCH_OK && k < STUDY_KNOB_COUNT; ++k) {
        const json_t *a = json_object_get(obj, keys[k]);
        if (a)
            rc = get_ladder(a, k, sp, err);
    }
    return rc;
}

static arch_status get_reference(const json_t *obj, study_spec *sp, arch_error *err)
{
    static const char *const keys[] = {"Q", "head_nf", "head_nq", "rtol", NULL};
    size_t *counts[] = {&sp->ref_q, &sp->ref_nf, &sp->ref_nq};
    char path[48];
    if (!json_is_object(obj))
        return wrong_type(err, "reference", "must be %s", "an object", obj);
    arch_status rc = check_keys(obj, "reference", keys, err);
    for (int i = 0; rc == ARCH_OK && i < 4; ++i) {
        const json_t *v = json_object_get(obj, keys[i]);
        if (!v)
            continue;
        snprintf(path, sizeof path, "reference.%s", keys[i]);
        rc = i < 3 ? get_count(v, path, counts[i], err)
                   : get_positive(v, path, 0, &sp->ref_rtol, err);
    }
    return rc;
}

/* The codec's scene error, moved under "scene". */
static void scene_error(arch_error *err)
{
    if (!err)
        return;
    char field[sizeof err->field], message[sizeof err->message];
    size_t flen = strlen(err->field);
    snprintf(field, sizeof field, "scene%s%.*s", flen ? "." : "", (int)sizeof field - 8,
             err->field);
    if (flen && strncmp(err->message, err->field, flen) == 0)
        snprintf(message, sizeof message, "scene.%.*s", (int)sizeof message - 8, err->message);
    else
        snprintf(message, sizeof message, "scene: %.*s", (int)sizeof message - 8, err->message);
    memcpy(err->field, field, sizeof field);
    memcpy(err->message, message, sizeof message);
}

/* The base scene the spec makes (study_spec_base: the scene with the spec's t_end, wall_budget
 * and quick numerics) must be a valid scene, since the canonical text carries it and must decode
 * again: an error there names the spec's own member (t_end, wall_budget) or scene.<path>. */
static arch_status check_base(const study_spec *sp, arch_error *err)
{
    arch_scene base;
    if (study_spec_base(sp, &base) != ARCH_OK)
        return arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    arch_error e;
    arch_error_clear(&e);
    arch_status rc = arch_scene_validate(&base, &e);
    arch_scene_fini(&base);
    if (rc == ARCH_OK)
        return ARCH_OK;
    if (rc == ARCH_ENOMEM)
        return arch_error_set(err, rc, "", "out of memory");
    if (strcmp(e.field, "run.t_end") == 0 || strcmp(e.field, "run.wall_budget") == 0)
        return arch_error_set(err, ARCH_EINVAL, e.field + 4, "%s: %s", e.field + 4, e.message);
    if (err)
        *err = e;
    scene_error(err);
    return ARCH_EINVAL;
}

static arch_status spec_decode(const json_t *root, study_spec *sp, arch_error *err)
{
    static const char *const keys[] = {"scene",   "quick",     "t_end", "wall_budget",
                                       "ladders", "reference", NULL};
    if (!json_is_object(root))
        return wrong_type(err, "", "a study must be %s", "a JSON object", root);
    arch_status rc = check_keys(root, "", keys, err);
    if (rc != ARCH_OK)
        return rc;
    const json_t *quick = json_object_get(root, "quick");
    if (quick && !json_is_boolean(quick))
        return wrong_type(err, "quick", "must be %s", "true or false", quick);
    study_spec_fini(sp);
    study_spec_init(sp, json_is_true(quick));
    const json_t *scene = json_object_get(root, "scene");
    if (scene) {
        arch_scene sc;
        rc = codec_scene_from_json(scene, &sc, err);
        if (rc != ARCH_OK) {
            scene_error(err);
            return rc;
        }
        arch_scene_fini(&sp->scene);
        sp->scene = sc;
    }
    const json_t *v;
    if ((v = json_object_get(root, "t_end")) && (rc = get_positive(v, "t_end", 0, &sp->t_end, err)))
        return rc;
    if ((v = json_object_get(root, "wall_budget")) &&
        (rc = get_positive(v, "wall_budget", 1, &sp->wall_budget, err)))
        return rc;
    if ((v = json_object_get(root, "ladders")) && (rc = get_ladders(v, sp, err)))
        return rc;
    if ((v = json_object_get(root, "reference")) && (rc = get_reference(v, sp, err)))
        return rc;
    return check_base(sp, err);
}

arch_status study_spec_from_json(const json_t *root, study_spec *sp, arch_error *err)
{
    study_spec_init(sp, 0);
    arch_status rc = spec_decode(root, sp, err);
    if (rc != ARCH_OK) {
        study_spec_fini(sp);
        arch_scene_init(&sp->scene); /* finalised and safe to fini again */
    }
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * The resolved spec, its canonical text and key.
 * ------------------------------------------------------------------------------------------- */
static json_t *real_or_null(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

static json_t *head_json(size_t nf, size_t nq)
{
    return json_pack("{s:I,s:I}", "head_nf", (json_int_t)nf, "head_nq", (json_int_t)nq);
}

json_t *study_spec_to_json(const study_spec *sp)
{
    arch_scene base;
    if (study_spec_base(sp, &base) != ARCH_OK)
        return NULL;
    json_t *scene = codec_scene_to_json(&base);
    arch_scene_fini(&base);
    json_t *lad[STUDY_KNOB_COUNT];
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k) {
        lad[k] = json_array();
        for (size_t i = 0; lad[k] && i < sp->n_ladder[k]; ++i) {
            double v = sp->ladder[k][i];
            json_t *item = k == STUDY_KNOB_Q      ? json_integer((json_int_t)v)
                           : k == STUDY_KNOB_HEAD ? head_json((size_t)v, sp->ladder_nq[i])
                                                  : json_real(v);
            if (json_array_append_new(lad[k], item) != 0) {
                json_decref(lad[k]);
                lad[k] = NULL;
            }
        }
    }
    json_t *out = NULL;
    if (scene && lad[0] && lad[1] && lad[2] && lad[3])
        out = json_pack("{s:{s:O,s:O,s:O,s:O},s:{s:I,s:I,s:I,s:f},s:O,s:f,s:f}", "ladders", "Q",
                        lad[0], "head", lad[1], "eps", lad[2], "rtol", lad[3], "reference", "Q",
                        (json_int_t)sp->ref_q, "head_nf", (json_int_t)sp->ref_nf, "head_nq",
                        (json_int_t)sp->ref_nq, "rtol", sp->ref_rtol, "scene", scene, "t_end",
                        sp->t_end, "wall_budget", sp->wall_budget);
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k)
        json_decref(lad[k]);
    json_decref(scene);
    return out;
}

char *study_spec_canonical(const study_spec *sp)
{
    json_t *v = study_spec_to_json(sp);
    char *text = v ? codec_dumps(v, 0, 1) : NULL;
    json_decref(v);
    return text;
}

arch_status study_spec_key(const study_spec *sp, char out[65])
{
    out[0] = '\0';
    char *canonical = study_spec_canonical(sp);
    if (!canonical)
        return ARCH_ENOMEM;
    char head[64];
    snprintf(head, sizeof head, STUDY_KEY_PREFIX "%d\n%d\n", arch_model_version(),
             STUDY_ANALYSIS_VERSION);
    size_t n = strlen(head) + strlen(canonical) + 1;
    char *text = malloc(n);
    if (text) {
        snprintf(text, n, "%s%s", head, canonical);
        codec_sha256_hex(text, NULL, out);
    }
    free(text);
    free(canonical);
    return text ? ARCH_OK : ARCH_ENOMEM;
}

/* ---------------------------------------------------------------------------------------------
 * The report.
 * ------------------------------------------------------------------------------------------- */
static json_t *str_or_null(int cond, const char *s)
{
    return cond ? json_string(s) : json_null();
}

static json_t *rung_json(const study *st, const study_rung *g)
{
    const study_run *r = &st->runs[g->run], *ref = &st->runs[g->ref];
    json_t *errors = json_object(), *fitted = json_object();
    for (int e = 0; errors && e < STUDY_ERR_COUNT; ++e)
        json_object_set_new(errors, study_err_name((study_err)e), real_or_null(g->err[e]));
    for (int e = 0; fitted && e < STUDY_ERR_MAIN; ++e)
        json_object_set_new(fitted, study_err_name((study_err)e), json_boolean(g->fitted >> e & 1));
    const arch_metrics *m = &r->res.metrics;
    const arch_cost *c = &r->res.cost;
    int l = r->loaded;
    json_t *cost = json_pack(
        "{s:o,s:o,s:o,s:o,s:o,s:o}", "wall_per_beat_s", real_or_null(r->wall_per_beat), "wall_s",
        l ? real_or_null(c->wall) : json_null(), "steps", l ? json_integer(c->steps) : json_null(),
        "rhs_evals", l ? json_integer(c->rhs_evals) : json_null(), "jac_evals",
        l ? json_integer(c->jac_evals) : json_null(), "beats_simulated",
        l ? json_integer((json_int_t)m->beats_simulated) : json_null());
    return json_pack(
        "{s:s,s:s,s:o,s:s,s:s,s:s,s:b,s:s,s:o,s:o,s:o,s:{s:o,s:o},s:{s:o,s:o},s:o,s:o}", "knob",
        study_knob_name(g->knob), "rung", g->label, "h", real_or_null(g->h), "run", r->label, "key",
        r->key, "reference", g->is_ref ? "self" : ref->label, "eps_reference", g->is_ref, "status",
        r->status, "stop_reason", str_or_null(l, r->stop), "errors", errors, "fitted", fitted,
        "value", "frequency", real_or_null(g->win_value[0]), "vsl_per_beat",
        real_or_null(g->win_value[1]), "reference_value", "frequency",
        real_or_null(g->win_ref_value[0]), "vsl_per_beat", real_or_null(g->win_ref_value[1]),
        "window_end_beat", g->window ? json_integer((json_int_t)g->window) : json_null(), "cost",
        cost);
}

static json_t *order_json(const study_order *o, int k, int e)
{
    json_t *rungs = json_array();
    for (const char *p = o->rungs; rungs && *p;) { /* space-separated labels */
        size_t n = strcspn(p, " ");
        json_array_append_new(rungs, json_stringn(p, n));
        p += n;
        p += *p == ' ';
    }
    return json_pack(
        "{s:s,s:s,s:s,s:o,s:i,s:b,s:o,s:s,s:o}", "knob", study_knob_name((study_knob)k), "h",
        study_knob_h((study_knob)k), "metric", study_err_name((study_err)e), "order",
        o->used >= 2 ? real_or_null(o->p) : json_null(), "rungs_used", o->used > 0 ? o->used : 0,
        "reference_limited", o->limited, "reference_error_estimate", real_or_null(o->ref_est),
        "compared_with", o->own ? "finest_rung" : "reference", "rungs", rungs);
}

json_t *study_report_json(const study *st)
{
    const study_spec *sp = &st->spec;
    const study_run *ref = &st->runs[st->ref_run];
    int l = ref->loaded;
    json_t *rows = json_array(), *orders = json_array();
    for (size_t i = 0; rows && i < st->n_rungs; ++i)
        if (json_array_append_new(rows, rung_json(st, &st->rungs[i])) != 0) {
            json_decref(rows);
            rows = NULL;
        }
    for (int k = 0; orders && k < STUDY_KNOB_COUNT; ++k)
        for (int e = 0; orders && e < STUDY_ERR_MAIN; ++e)
            if (json_array_append_new(orders, order_json(&st->orders[k][e], k, e)) != 0) {
                json_decref(orders);
                orders = NULL;
            }
    json_t *reference = json_pack(
        "{s:s,s:s,s:s,s:o,s:I,s:I,s:I,s:f,s:f,s:f,s:o,s:o,s:o}", "run", ref->label, "key", ref->key,
        "status", ref->status, "stop_reason", str_or_null(l, ref->stop), "Q", (json_int_t)sp->ref_q,
        "head_nf", (json_int_t)sp->ref_nf, "head_nq", (json_int_t)sp->ref_nq, "rtol", sp->ref_rtol,
        "atol", study_atol_of(sp->ref_rtol), "eps", st->base.numerics.eps_flag, "frequency",
        l ? real_or_null(ref->res.metrics.frequency) : json_null(), "vsl_per_beat",
        l ? real_or_null(ref->res.metrics.vsl_per_beat) : json_null(), "wall_per_beat_s",
        real_or_null(ref->wall_per_beat));
    if (!rows || !orders || !reference) {
        json_decref(rows);
        json_decref(orders);
        json_decref(reference);
        return NULL;
    }
    return json_pack("{s:o,s:o,s:o}", "reference", reference, "rows", rows, "orders", orders);
}
