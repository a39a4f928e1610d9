/*
 * result_json.c — result JSON: the streaming writer, the json_t form and the decoder.
 *
 * DESIGN. One writer (write_result) is the definition of the result's JSON shape; the json_t
 * form is that text parsed back, so the two can never disagree. The writer emits a sample
 * matrix row by row through a codec_buf that flushes every 64 KiB, so a 10^4-sample, Q = 40
 * result (about 2·10^6 numbers) never exists as a tree. Tables (cost_fields, diag_fields,
 * sample_arrays) list what is written and read, so the writer and the decoder share one list.
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec_int.h"

#define PATH_MAX_LEN 128

/* One scalar of a flat record (arch_cost, arch_diagnostics, arch_metrics). */
typedef enum { K_REAL = 0, K_LONG, K_SIZE, K_BOOL } record_kind;

typedef struct {
    const char *name;
    size_t offset;    /* in the record */
    record_kind kind; /* double, long, size_t or int used as a bool */
    int optional;     /* added after the first results were written: absent means "not recorded" */
} record_field;

static const record_field cost_fields[] = {
    {"wall", offsetof(arch_cost, wall), K_REAL, 0},
    {"wall_setup", offsetof(arch_cost, wall_setup), K_REAL, 0},
    {"wall_assembly", offsetof(arch_cost, wall_assembly), K_REAL, 0},
    {"wall_solve", offsetof(arch_cost, wall_solve), K_REAL, 0},
    {"wall_jacobian", offsetof(arch_cost, wall_jacobian), K_REAL, 0},
    {"steps", offsetof(arch_cost, steps), K_LONG, 0},
    {"rhs_evals", offsetof(arch_cost, rhs_evals), K_LONG, 0},
    {"jac_evals", offsetof(arch_cost, jac_evals), K_LONG, 0},
    {"lin_solves", offsetof(arch_cost, lin_solves), K_LONG, 0},
    {"factorizations", offsetof(arch_cost, factorizations), K_LONG, 0},
    {"err_test_fails", offsetof(arch_cost, err_test_fails), K_LONG, 0},
    {"nonlin_conv_fails", offsetof(arch_cost, nonlin_conv_fails), K_LONG, 0},
    {"nonlin_iters", offsetof(arch_cost, nonlin_iters), K_LONG, 0},
    {"last_step", offsetof(arch_cost, last_step), K_REAL, 0},
    {"switch_events", offsetof(arch_cost, switch_events), K_LONG, 1},
};
#define N_COST (sizeof cost_fields / sizeof cost_fields[0])

/* cost.effects: what each physical effect (and the solver) cost, wall seconds (issue 6). */
static const record_field effect_fields[] = {
    {"elastic", offsetof(arch_cost, wall_elastic), K_REAL, 0},
    {"flagellum_hydrodynamics", offsetof(arch_cost, wall_flagellum_hydro), K_REAL, 0},
    {"head_hydrodynamics", offsetof(arch_cost, wall_head_hydro), K_REAL, 0},
    {"repulsion", offsetof(arch_cost, wall_repulsion), K_REAL, 0},
    {"active", offsetof(arch_cost, wall_active), K_REAL, 0},
    {"linear_solve", offsetof(arch_cost, wall_solve), K_REAL, 0},
    {"jacobian", offsetof(arch_cost, wall_jacobian), K_REAL, 0},
    {"integrator", offsetof(arch_cost, wall_integrator), K_REAL, 0},
};
#define N_EFFECT (sizeof effect_fields / sizeof effect_fields[0])

static const record_field diag_fields[] = {
    {"max_force_imbalance", offsetof(arch_diagnostics, max_force_imbalance), K_REAL, 0},
    {"max_moment_imbalance", offsetof(arch_diagnostics, max_moment_imbalance), K_REAL, 0},
    {"accepted_force_imbalance", offsetof(arch_diagnostics, accepted_force_imbalance), K_REAL, 1},
    {"accepted_moment_imbalance", offsetof(arch_diagnostics, accepted_moment_imbalance), K_REAL, 1},
    {"min_dist_flag", offsetof(arch_diagnostics, min_dist_flag), K_REAL, 0},
    {"min_dist_head", offsetof(arch_diagnostics, min_dist_head), K_REAL, 0},
    {"rcond", offsetof(arch_diagnostics, rcond), K_REAL, 0},
    {"repulsion_pairs", offsetof(arch_diagnostics, repulsion_pairs), K_LONG, 1},
    {"contact_t_first", offsetof(arch_diagnostics, contact_t_first), K_REAL, 1},
    {"contact_episodes", offsetof(arch_diagnostics, contact_episodes), K_LONG, 1},
    {"contact_steps", offsetof(arch_diagnostics, contact_steps), K_LONG, 1},
};
#define N_DIAG (sizeof diag_fields / sizeof diag_fields[0])

/* The scalars of arch_metrics; beat_class, stop_reason and mean_abs_curvature are written apart. */
#define METRIC(name, kind) {#name, offsetof(arch_metrics, name), kind, 0}
static const record_field metric_fields[] = {
    METRIC(beating, K_BOOL),
    METRIC(period, K_REAL),
    METRIC(frequency, K_REAL),
    METRIC(vsl_per_beat, K_REAL),
    METRIC(vap_per_beat, K_REAL),
    METRIC(yaw, K_REAL),
    METRIC(lateral_amplitude, K_REAL),
    METRIC(amplitude, K_REAL),
    METRIC(wavenumber, K_REAL),
    METRIC(periodicity_residual, K_REAL),
    METRIC(period_change, K_REAL),
    METRIC(beats_simulated, K_SIZE),
    METRIC(beats_averaged, K_SIZE),
    METRIC(t_begin, K_REAL),
    METRIC(t_end, K_REAL),
};
#undef METRIC
#define N_METRIC (sizeof metric_fields / sizeof metric_fields[0])

/* metrics.casa (docs/metrics.md section 3.1); motility is written apart. Absent in results written
 * before it existed: then every value stays NaN. */
#define CASA(name, kind) {#name, offsetof(arch_casa, name), kind, 0}
static const record_field casa_fields[] = {
    CASA(t_begin, K_REAL),  CASA(t_end, K_REAL),    CASA(points, K_SIZE),
    CASA(vcl, K_REAL),      CASA(vap, K_REAL),      CASA(vsl, K_REAL),
    CASA(lin, K_REAL),      CASA(str, K_REAL),      CASA(wob, K_REAL),
    CASA(alh, K_REAL),      CASA(bcf, K_REAL),      CASA(beat_frequency_hz, K_REAL),
    CASA(vcl_um_s, K_REAL), CASA(vap_um_s, K_REAL), CASA(vsl_um_s, K_REAL),
    CASA(alh_um, K_REAL),   CASA(bcf_hz, K_REAL),
};
#undef CASA
#define N_CASA (sizeof casa_fields / sizeof casa_fields[0])

/* A sample array (ARCH_SAMPLE_ARRAY_TABLE): its JSON name, where it is, its row a Q + b. */
typedef struct {
    const char *name;
    size_t offset; /* of the double * in arch_samples */
    int a, b;
} sample_array;

static const sample_array sample_arrays[] = {
#define SAMPLE_X(member, a, b) {#member, offsetof(arch_samples, member), a, b},
    ARCH_SAMPLE_ARRAY_TABLE(SAMPLE_X)
#undef SAMPLE_X
};
#define N_ARRAYS (sizeof sample_arrays / sizeof sample_arrays[0])

static size_t width_of(const sample_array *a, size_t Q)
{
    return ARCH_SAMPLE_ROW(a->a, a->b, Q);
}

/* One number per sample (t, x0, y0, phi), written as a flat array, not as rows. */
static int is_scalar(const sample_array *a)
{
    return a->a == 0;
}

static double **array_slot(arch_samples *s, const sample_array *a)
{
    return (double **)((char *)s + a->offset);
}

static const double *array_of(const arch_samples *s, const sample_array *a)
{
    return *(const double *const *)((const char *)s + a->offset);
}

static int samples_consistent(const arch_scene *sc, const arch_samples *s)
{
    if (s->n == 0)
        return 1;
    if (s->Q != sc->numerics.Q || s->Q < 2)
        return 0;
    for (size_t i = 0; i < N_ARRAYS; ++i)
        if (!array_of(s, &sample_arrays[i]))
            return 0;
    return 1;
}

/* ---------------------------------------------------------------------------------------------
 * Writing.
 * ------------------------------------------------------------------------------------------- */
static void put_key(codec_buf *b, const char *key, int first)
{
    if (!first)
        codec_buf_putc(b, ',');
    codec_buf_put_string(b, key);
    codec_buf_putc(b, ':');
}

static void put_new_json(codec_buf *b, json_t *v)
{
    if (!v) {
        b->status = ARCH_ENOMEM;
        return;
    }
    codec_buf_put_json(b, v, 0, 0, 0);
    json_decref(v);
}

/* The members of a record, without the braces (so that callers can append more). */
static void put_record_members(codec_buf *b, const void *rec, const record_field *fields, size_t n)
{
    char tmp[32];
    for (size_t i = 0; i < n; ++i) {
        const char *p = (const char *)rec + fields[i].offset;
        put_key(b, fields[i].name, i == 0);
        switch (fields[i].kind) {
        case K_REAL: codec_buf_put_real(b, *(const double *)p); break;
        case K_LONG:
            snprintf(tmp, sizeof tmp, "%ld", *(const long *)p);
            codec_buf_puts(b, tmp);
            break;
        case K_SIZE: codec_buf_put_size(b, *(const size_t *)p); break;
        case K_BOOL: codec_buf_puts(b, *(const int *)p ? "true" : "false"); break;
        }
    }
}

static void put_record(codec_buf *b, const void *rec, const record_field *fields, size_t n)
{
    codec_buf_putc(b, '{');
    put_record_members(b, rec, fields, n);
    codec_buf_putc(b, '}');
}

/* metrics.per_beat: its arrays by name, in the block's order (arch.h ARCH_BEAT_SERIES_ARRAYS),
 * each of metrics.beats_simulated entries. Written when there is a complete beat; absent without
 * one and in results written before it existed: then n stays 0. */
static const char *const per_beat_names[ARCH_BEAT_SERIES_ARRAYS] = {
    "t", "period", "residual", "period_change", "amplitude_change", "rotation", "dx", "dy"};

static void put_per_beat(codec_buf *b, const arch_beat_series *p)
{
    codec_buf_putc(b, '{');
    for (size_t k = 0; k < ARCH_BEAT_SERIES_ARRAYS; ++k) {
        put_key(b, per_beat_names[k], k == 0);
        codec_buf_put_reals(b, p->t ? p->t + k * p->n : NULL, p->t ? p->n : 0);
    }
    codec_buf_putc(b, '}');
}

static void put_metrics(codec_buf *b, const arch_metrics *m)
{
    codec_buf_putc(b, '{');
    put_record_members(b, m, metric_fields, N_METRIC);
    put_key(b, "beat_class", 0);
    codec_buf_put_string(b, arch_beat_class_name((arch_beat_class)m->beat_class));
    put_key(b, "stop_reason", 0);
    codec_buf_put_string(b, arch_stop_reason_name((arch_stop_reason)m->stop_reason));
    put_key(b, "casa", 0);
    codec_buf_putc(b, '{');
    put_record_members(b, &m->casa, casa_fields, N_CASA);
    put_key(b, "motility", 0);
    codec_buf_put_string(b, arch_motility_name((arch_motility)m->casa.motility));
    codec_buf_putc(b, '}');
    put_key(b, "mean_abs_curvature", 0);
    codec_buf_put_reals(b, m->mean_abs_curvature, m->mean_abs_curvature ? m->n_curvature : 0);
    if (m->per_beat.t && m->per_beat.n) {
        put_key(b, "per_beat", 0);
        put_per_beat(b, &m->per_beat);
    }
    codec_buf_putc(b, '}');
}

/* [(first + off)/Q, (first + 1 + off)/Q, ...], count values: arclengths on the grid ds = 1/Q. */
static void put_grid(codec_buf *b, size_t first, size_t count, double off, size_t Q)
{
    codec_buf_putc(b, '[');
    for (size_t k = first; k < first + count; ++k) {
        if (k > first)
            codec_buf_putc(b, ',');
        codec_buf_put_real(b, ((double)k + off) / (double)Q);
    }
    codec_buf_putc(b, ']');
}

arch_status codec_samples_begin(codec_samples_cursor *c, const arch_scene *sc,
                                const arch_samples *s)
{
    memset(c, 0, sizeof *c);
    if (!sc || !s || !samples_consistent(sc, s))
        return ARCH_EINVAL;
    c->sc = sc;
    c->s = s;
    return ARCH_OK;
}

int codec_samples_next(codec_samples_cursor *c, codec_buf *b, size_t bytes)
{
    const arch_samples *s = c->s;
    const size_t Q = c->sc->numerics.Q;
    size_t written = 0;
    if (c->stage == 0) {
        codec_buf_putc(b, '{');
        put_key(b, "Q", 1);
        codec_buf_put_size(b, Q);
        put_key(b, "n_m", 0);
        codec_buf_put_size(b, arch_scene_n_m(c->sc));
        put_key(b, "s_segments", 0);
        put_grid(b, 0, Q, 0.5, Q);
        put_key(b, "s_joints", 0);
        put_grid(b, 1, Q - 1, 0.0, Q);
        c->stage = 1;
    }
    while (c->stage == 1 && written < bytes && codec_buf_status(b) == ARCH_OK) {
        size_t len0 = b->len;
        if (c->array == N_ARRAYS) {
            codec_buf_putc(b, '}');
            c->stage = 2;
            break;
        }
        const sample_array *a = &sample_arrays[c->array];
        if (!c->open) {
            put_key(b, a->name, 0);
            codec_buf_putc(b, '[');
            c->open = 1;
            c->row = 0;
        } else if (c->row < s->n) {
            const double *v = array_of(s, a);
            if (c->row)
                codec_buf_putc(b, ',');
            if (is_scalar(a)) {
                codec_buf_put_real(b, v[c->row]);
            } else {
                size_t w = width_of(a, Q);
                codec_buf_put_reals(b, v + c->row * w, w);
            }
            ++c->row;
        } else {
            codec_buf_putc(b, ']');
            c->open = 0;
            ++c->array;
        }
        /* With a sink the buffer may have been flushed: count at least one byte per step. */
        written += b->len > len0 ? b->len - len0 : 1;
    }
    if (codec_buf_status(b) != ARCH_OK)
        return -1;
    return c->stage == 2 ? 0 : 1;
}

/* The samples object in one go (the cursor above, run to its end). */
static void put_samples(codec_buf *b, const arch_scene *sc, const arch_samples *s)
{
    codec_samples_cursor c;
    if (codec_samples_begin(&c, sc, s) != ARCH_OK) {
        codec_buf_putc(b, '{'); /* not reached: write_result checked consistency */
        codec_buf_putc(b, '}');
        return;
    }
    while (codec_samples_next(&c, b, CODEC_BUF_FLUSH) > 0)
        ;
}

/* The result JSON; without with_samples, no "samples" and no "z_final". */
static arch_status write_result(codec_buf *b, const arch_scene *sc, const arch_result *res,
                                int with_samples)
{
    if (!sc || !res || !samples_consistent(sc, &res->samples))
        return ARCH_EINVAL;
    char tmp[32];
    codec_buf_putc(b, '{');
    put_key(b, "model_version", 1);
    snprintf(tmp, sizeof tmp, "%d", arch_model_version());
    codec_buf_puts(b, tmp);
    put_key(b, "scene", 0);
    put_new_json(b, codec_scene_to_json(sc));
    put_key(b, "status", 0);
    codec_buf_put_string(b, arch_status_name(res->status));
    put_key(b, "stop_reason", 0);
    codec_buf_put_string(b, arch_stop_reason_name((arch_stop_reason)res->stop_reason));
    put_key(b, "error", 0);
    if (res->status == ARCH_OK) {
        codec_buf_puts(b, "null");
    } else {
        arch_error e = res->error;
        e.code = res->status;
        put_new_json(b, codec_error_to_json(&e));
    }
    put_key(b, "t_final", 0);
    codec_buf_put_real(b, res->t_final);
    put_key(b, "cost", 0);
    codec_buf_putc(b, '{');
    put_record_members(b, &res->cost, cost_fields, N_COST);
    put_key(b, "effects", 0);
    put_record(b, &res->cost, effect_fields, N_EFFECT);
    codec_buf_putc(b, '}');
    put_key(b, "diagnostics", 0);
    put_record(b, &res->diag, diag_fields, N_DIAG);
    put_key(b, "metrics", 0);
    put_metrics(b, &res->metrics);
    if (with_samples) {
        put_key(b, "samples", 0);
        put_samples(b, sc, &res->samples);
        put_key(b, "z_final", 0);
        codec_buf_put_reals(b, res->z_final, res->z_final ? res->n_state : 0);
    }
    codec_buf_puts(b, "}\n");
    return codec_buf_flush(b);
}

arch_status codec_result_write(const arch_scene *sc, const arch_result *res, codec_write_fn write,
                               void *user)
{
    codec_buf b;
    codec_buf_init(&b, write, user);
    arch_status rc = write_result(&b, sc, res, 1);
    codec_buf_fini(&b);
    return rc;
}

static json_t *result_json(const arch_scene *sc, const arch_result *res, int with_samples)
{
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    json_t *root = NULL;
    if (write_result(&b, sc, res, with_samples) == ARCH_OK)
        root = json_loadb(b.data, b.len, 0, NULL);
    codec_buf_fini(&b);
    return root;
}

json_t *codec_result_to_json(const arch_scene *sc, const arch_result *res)
{
    return result_json(sc, res, 1);
}

json_t *codec_result_summary_json(const arch_scene *sc, const arch_result *res)
{
    return result_json(sc, res, 0);
}

/* ---------------------------------------------------------------------------------------------
 * Reading.
 * ------------------------------------------------------------------------------------------- */

/* Prefix err's path (and the path at the start of its message) with `prefix`. */
static void prefix_error(arch_error *err, const char *prefix)
{
    if (!err)
        return;
    char field[sizeof err->field + 16], message[sizeof err->message + sizeof err->field + 16];
    size_t flen = strlen(err->field);
    if (flen && strncmp(err->message, err->field, flen) == 0)
        snprintf(message, sizeof message, "%s.%s", prefix, err->message);
    else if (flen)
        snprintf(message, sizeof message, "%s", err->message);
    else
        snprintf(message, sizeof message, "%s: %s", prefix, err->message);
    snprintf(field, sizeof field, "%s%s%s", prefix, flen ? "." : "", err->field);
    snprintf(err->field, sizeof err->field, "%.*s", (int)sizeof err->field - 1, field);
    snprintf(err->message, sizeof err->message, "%.*s", (int)sizeof err->message - 1, message);
}

static const json_t *member(const json_t *obj, const char *parent, const char *key, arch_error *err)
{
    char path[PATH_MAX_LEN];
    const json_t *v = json_object_get(obj, key);
    if (!v) {
        codec_path_key(path, sizeof path, parent, key);
        arch_error_set(err, ARCH_EINVAL, path, "%s is missing", path);
    }
    return v;
}

/* An array of `n` numbers or nulls (NaN) at path into v[0..n). */
static arch_status read_row(const json_t *a, const char *path, size_t n, double *v, arch_error *err)
{
    if (!json_is_array(a) || json_array_size(a) != n)
        return arch_error_set(err, ARCH_EINVAL, path,
                              "%s must be an array of %zu numbers (got %s of %zu)", path, n,
                              codec_json_type_name(a), json_array_size(a));
    return codec_get_reals(a, path, 1, v, n, err);
}

static arch_status read_record(const json_t *obj, const char *name, void *rec,
                               const record_field *fields, size_t n, arch_error *err)
{
    char path[PATH_MAX_LEN];
    if (!json_is_object(obj))
        return arch_error_set(err, ARCH_EINVAL, name, "%s must be an object (got %s)", name,
                              codec_json_type_name(obj));
    for (size_t i = 0; i < n; ++i) {
        char *p = (char *)rec + fields[i].offset;
        if (fields[i].optional && !json_object_get(obj, fields[i].name))
            continue;
        const json_t *v = member(obj, name, fields[i].name, err);
        if (!v)
            return ARCH_EINVAL;
        codec_path_key(path, sizeof path, name, fields[i].name);
        switch (fields[i].kind) {
        case K_REAL: {
            arch_status rc = codec_get_real(v, path, 1, (double *)p, err);
            if (rc != ARCH_OK)
                return rc;
            break;
        }
        case K_LONG:
        case K_SIZE:
            if (!json_is_integer(v) || (fields[i].kind == K_SIZE && json_integer_value(v) < 0))
                return arch_error_set(err, ARCH_EINVAL, path, "%s must be %s integer (got %s)",
                                      path, fields[i].kind == K_SIZE ? "a non-negative" : "an",
                                      codec_json_type_name(v));
            if (fields[i].kind == K_LONG)
                *(long *)p = (long)json_integer_value(v);
            else
                *(size_t *)p = (size_t)json_integer_value(v);
            break;
        case K_BOOL:
            if (!json_is_boolean(v))
                return arch_error_set(err, ARCH_EINVAL, path, "%s must be true or false (got %s)",
                                      path, codec_json_type_name(v));
            *(int *)p = json_is_true(v);
            break;
        }
    }
    return ARCH_OK;
}

/* A slug member decoded by from_name (arch_stop_reason_from_name, ...). */
static arch_status read_slug(const json_t *obj, const char *parent, const char *key,
                             arch_status (*from_name)(const char *, int *), int *out,
                             arch_error *err)
{
    char path[PATH_MAX_LEN];
    const json_t *v = member(obj, parent, key, err);
    if (!v)
        return ARCH_EINVAL;
    codec_path_key(path, sizeof path, parent, key);
    if (!json_is_string(v) || from_name(json_string_value(v), out) != ARCH_OK)
        return arch_error_set(err, ARCH_EINVAL, path, "%s: unknown name (got %s%.64s%s)", path,
                              json_is_string(v) ? "\"" : codec_json_type_name(v),
                              json_is_string(v) ? json_string_value(v) : "",
                              json_is_string(v) ? "\"" : "");
    return ARCH_OK;
}

static arch_status stop_from_name(const char *name, int *out)
{
    arch_stop_reason r = ARCH_STOP_T_END;
    arch_status rc = arch_stop_reason_from_name(name, &r);
    *out = (int)r;
    return rc;
}

static arch_status class_from_name(const char *name, int *out)
{
    arch_beat_class c = ARCH_CLASS_NONE;
    arch_status rc = arch_beat_class_from_name(name, &c);
    *out = (int)c;
    return rc;
}

static arch_status motility_from_name(const char *name, int *out)
{
    arch_motility c = ARCH_MOTILITY_UNDETERMINED;
    arch_status rc = arch_motility_from_name(name, &c);
    *out = (int)c;
    return rc;
}

static arch_status read_per_beat(const json_t *obj, size_t beats, arch_beat_series *p,
                                 arch_error *err)
{
    char path[PATH_MAX_LEN];
    if (!json_is_object(obj))
        return arch_error_set(err, ARCH_EINVAL, "metrics.per_beat",
                              "metrics.per_beat must be an object (got %s)",
                              codec_json_type_name(obj));
    if (json_object_size(obj) != ARCH_BEAT_SERIES_ARRAYS)
        return arch_error_set(
            err, ARCH_EINVAL, "metrics.per_beat",
            "metrics.per_beat must have exactly the %d arrays t, period, residual, "
            "period_change, amplitude_change, rotation, dx, dy",
            ARCH_BEAT_SERIES_ARRAYS);
    if (beats == 0)
        return ARCH_OK;
    double *block = malloc(ARCH_BEAT_SERIES_ARRAYS * beats * sizeof *block);
    if (!block)
        return arch_error_set(err, ARCH_ENOMEM, "metrics.per_beat",
                              "metrics.per_beat: out of memory");
    arch_status rc = ARCH_OK;
    for (size_t k = 0; k < ARCH_BEAT_SERIES_ARRAYS && rc == ARCH_OK; ++k) {
        const json_t *a = member(obj, "metrics.per_beat", per_beat_names[k], err);
        codec_path_key(path, sizeof path, "metrics.per_beat", per_beat_names[k]);
        rc = a ? read_row(a, path, beats, block + k * beats, err) : ARCH_EINVAL;
    }
    if (rc != ARCH_OK) {
        free(block);
        return rc;
    }
    p->n = beats;
    p->t = block;
    p->period = block + beats;
    p->residual = block + 2 * beats;
    p->period_change = block + 3 * beats;
    p->amplitude_change = block + 4 * beats;
    p->rotation = block + 5 * beats;
    p->dx = block + 6 * beats;
    p->dy = block + 7 * beats;
    return ARCH_OK;
}

static arch_status read_metrics(const json_t *obj, arch_metrics *m, arch_error *err)
{
    arch_status rc = read_record(obj, "metrics", m, metric_fields, N_METRIC, err);
    if (rc == ARCH_OK)
        rc = read_slug(obj, "metrics", "beat_class", class_from_name, &m->beat_class, err);
    if (rc == ARCH_OK)
        rc = read_slug(obj, "metrics", "stop_reason", stop_from_name, &m->stop_reason, err);
    const json_t *casa = json_object_get(obj, "casa");
    if (rc == ARCH_OK && casa)
        rc = read_record(casa, "metrics.casa", &m->casa, casa_fields, N_CASA, err);
    if (rc == ARCH_OK && casa)
        rc = read_slug(casa, "metrics.casa", "motility", motility_from_name, &m->casa.motility,
                       err);
    const json_t *pb = json_object_get(obj, "per_beat");
    if (rc == ARCH_OK && pb)
        rc = read_per_beat(pb, m->beats_simulated, &m->per_beat, err);
    if (rc != ARCH_OK)
        return rc;
    const json_t *c = member(obj, "metrics", "mean_abs_curvature", err);
    if (!c)
        return ARCH_EINVAL;
    size_t n = json_array_size(c);
    if (!json_is_array(c))
        return arch_error_set(err, ARCH_EINVAL, "metrics.mean_abs_curvature",
                              "metrics.mean_abs_curvature must be an array (got %s)",
                              codec_json_type_name(c));
    if (n == 0)
        return ARCH_OK;
    m->mean_abs_curvature = malloc(n * sizeof *m->mean_abs_curvature);
    if (!m->mean_abs_curvature)
        return arch_error_set(err, ARCH_ENOMEM, "metrics", "metrics: out of memory");
    m->n_curvature = n;
    return read_row(c, "metrics.mean_abs_curvature", n, m->mean_abs_curvature, err);
}

static arch_status read_sample_array(const json_t *samples, const sample_array *a, size_t n,
                                     size_t Q, arch_samples *s, arch_error *err)
{
    char path[PATH_MAX_LEN], row[PATH_MAX_LEN];
    const json_t *v = member(samples, "samples", a->name, err);
    if (!v)
        return ARCH_EINVAL;
    codec_path_key(path, sizeof path, "samples", a->name);
    size_t w = width_of(a, Q);
    if (!json_is_array(v) || json_array_size(v) != n)
        return arch_error_set(
            err, ARCH_EINVAL, path, "%s must be an array of %zu %s (got %s of %zu)", path, n,
            is_scalar(a) ? "numbers" : "rows", codec_json_type_name(v), json_array_size(v));
    if (n == 0)
        return ARCH_OK;
    double *data = malloc(n * w * sizeof *data);
    if (!data)
        return arch_error_set(err, ARCH_ENOMEM, path, "%s: out of memory", path);
    *array_slot(s, a) = data; /* owned by s from here on */
    if (is_scalar(a))
        return read_row(v, path, n, data, err);
    for (size_t r = 0; r < n; ++r) {
        codec_path_index(row, sizeof row, path, r);
        arch_status rc = read_row(json_array_get(v, r), row, w, data + r * w, err);
        if (rc != ARCH_OK)
            return rc;
    }
    return ARCH_OK;
}

static arch_status read_samples(const json_t *obj, const arch_scene *sc, arch_samples *s,
                                arch_error *err)
{
    if (!json_is_object(obj))
        return arch_error_set(err, ARCH_EINVAL, "samples", "samples must be an object (got %s)",
                              codec_json_type_name(obj));
    const size_t Q = sc->numerics.Q;
    const json_t *q = member(obj, "samples", "Q", err), *nm = member(obj, "samples", "n_m", err);
    if (!q || !nm)
        return ARCH_EINVAL;
    if (!json_is_integer(q) || (size_t)json_integer_value(q) != Q)
        return arch_error_set(err, ARCH_EINVAL, "samples.Q",
                              "samples.Q must equal scene numerics.Q = %zu", Q);
    if (!json_is_integer(nm) || (size_t)json_integer_value(nm) != arch_scene_n_m(sc))
        return arch_error_set(err, ARCH_EINVAL, "samples.n_m",
                              "samples.n_m must equal %zu, the m nodes of the scene",
                              arch_scene_n_m(sc));
    const json_t *t = member(obj, "samples", "t", err);
    if (!t)
        return ARCH_EINVAL;
    if (!json_is_array(t))
        return arch_error_set(err, ARCH_EINVAL, "samples.t", "samples.t must be an array (got %s)",
                              codec_json_type_name(t));
    size_t n = json_array_size(t);
    s->Q = Q;
    s->n_m = arch_scene_n_m(sc);
    for (size_t i = 0; i < N_ARRAYS; ++i) {
        arch_status rc = read_sample_array(obj, &sample_arrays[i], n, Q, s, err);
        if (rc != ARCH_OK)
            return rc;
    }
    s->n = s->cap = n;
    return ARCH_OK;
}

static arch_status read_status(const json_t *v, arch_status *out, arch_error *err)
{
    const char *slug = json_string_value(v);
    for (int c = 0; slug && c < ARCH_STATUS_COUNT; ++c) {
        if (strcmp(arch_status_name((arch_status)c), slug) == 0) {
            *out = (arch_status)c;
            return ARCH_OK;
        }
    }
    return arch_error_set(err, ARCH_EINVAL, "status",
                          "status must be a status name such as \"ok\" or "
                          "\"cvode\" (got %s)",
                          slug ? slug : codec_json_type_name(v));
}

/* need_samples: "samples" must be present (a result file); otherwise it is read when present. */
static arch_status read_members(const json_t *root, int need_samples, arch_scene *sc,
                                arch_result *res, arch_error *err)
{
    if (!json_is_object(root))
        return arch_error_set(err, ARCH_EINVAL, "", "a result must be a JSON object (got %s)",
                              root ? codec_json_type_name(root) : "nothing");
    const json_t *scene = member(root, "", "scene", err);
    if (!scene)
        return ARCH_EINVAL;
    arch_status rc = codec_scene_from_json(scene, sc, err);
    if (rc != ARCH_OK) {
        prefix_error(err, "scene");
        arch_scene_init(sc);
        return rc;
    }
    const json_t *status = member(root, "", "status", err), *error = member(root, "", "error", err);
    const json_t *t_final = member(root, "", "t_final", err), *cost = member(root, "", "cost", err);
    const json_t *samples =
        need_samples ? member(root, "", "samples", err) : json_object_get(root, "samples");
    if (!status || !error || !t_final || !cost || (need_samples && !samples))
        return ARCH_EINVAL;
    if ((rc = read_status(status, &res->status, err)) != ARCH_OK)
        return rc;
    if (!json_is_null(error)) {
        if (codec_error_from_json(error, &res->error) != ARCH_OK) {
            if (err)
                *err = res->error;
            prefix_error(err, "error");
            return ARCH_EINVAL;
        }
    }
    if ((rc = codec_get_real(t_final, "t_final", 1, &res->t_final, err)) != ARCH_OK)
        return rc;
    if ((rc = read_record(cost, "cost", &res->cost, cost_fields, N_COST, err)) != ARCH_OK)
        return rc;
    const json_t *effects = json_object_get(cost, "effects");
    if (effects &&
        (rc = read_record(effects, "cost.effects", &res->cost, effect_fields, N_EFFECT, err)) != ARCH_OK)
        return rc;
    /* diagnostics, stop_reason and metrics are absent in results of older versions */
    const json_t *diag = json_object_get(root, "diagnostics");
    if (diag && (rc = read_record(diag, "diagnostics", &res->diag, diag_fields, N_DIAG, err)) != ARCH_OK)
        return rc;
    if (json_object_get(root, "stop_reason") &&
        (rc = read_slug(root, "", "stop_reason", stop_from_name, &res->stop_reason, err)) != ARCH_OK)
        return rc;
    const json_t *metrics = json_object_get(root, "metrics");
    if (metrics && (rc = read_metrics(metrics, &res->metrics, err)) != ARCH_OK)
        return rc;
    if (samples && (rc = read_samples(samples, sc, &res->samples, err)) != ARCH_OK)
        return rc;
    const json_t *z = json_object_get(root, "z_final");
    if (z && json_array_size(z) > 0) {
        res->z_final = malloc(json_array_size(z) * sizeof *res->z_final);
        if (!res->z_final)
            return arch_error_set(err, ARCH_ENOMEM, "z_final", "z_final: out of memory");
        res->n_state = json_array_size(z);
        return read_row(z, "z_final", res->n_state, res->z_final, err);
    }
    if (z && !json_is_array(z))
        return arch_error_set(err, ARCH_EINVAL, "z_final", "z_final must be an array (got %s)",
                              codec_json_type_name(z));
    return ARCH_OK;
}

/* What a decoded result claims, held to what the engine writes (issue 23 item 2): an error
 * object exactly when the status is a failure, with the status as its code; t_final a number in
 * [0, run.t_end] (the integrator's stop time is t_end); every metric real null or within
 * +-CODEC_METRIC_MAX, the window times in [0, t_final], the period in (0, t_final], the
 * magnitudes (amplitudes, speeds, residuals, curvatures) not negative. */
#define CODEC_METRIC_MAX 1e12

typedef enum { M_ANY = 0, M_NONNEG, M_POSITIVE, M_TIME, M_PERIOD } metric_rule;

typedef struct {
    const char *name;
    size_t offset; /* of the double */
    metric_rule rule;
} metric_range;

#define MR(name, rule) {#name, offsetof(arch_metrics, name), rule}
static const metric_range metric_ranges[] = {
    MR(period, M_PERIOD),           MR(frequency, M_POSITIVE),
    MR(vsl_per_beat, M_NONNEG),     MR(vap_per_beat, M_NONNEG),
    MR(yaw, M_NONNEG),              MR(lateral_amplitude, M_NONNEG),
    MR(amplitude, M_NONNEG),        MR(wavenumber, M_ANY),
    MR(periodicity_residual, M_NONNEG), MR(period_change, M_NONNEG),
    MR(t_begin, M_TIME),            MR(t_end, M_TIME),
};
#undef MR
#define MR(name, rule) {"casa." #name, offsetof(arch_metrics, casa) + offsetof(arch_casa, name), rule}
static const metric_range casa_ranges[] = {
    MR(t_begin, M_TIME),  MR(t_end, M_TIME),    MR(vcl, M_NONNEG),      MR(vap, M_NONNEG),
    MR(vsl, M_NONNEG),    MR(lin, M_NONNEG),    MR(str, M_NONNEG),      MR(wob, M_NONNEG),
    MR(alh, M_NONNEG),    MR(bcf, M_NONNEG),    MR(beat_frequency_hz, M_NONNEG),
    MR(vcl_um_s, M_NONNEG), MR(vap_um_s, M_NONNEG), MR(vsl_um_s, M_NONNEG),
    MR(alh_um, M_NONNEG), MR(bcf_hz, M_NONNEG),
};
#undef MR

static int metric_ok(double v, metric_rule rule, double t_final)
{
    if (isnan(v))
        return 1; /* not recorded */
    if (!(fabs(v) <= CODEC_METRIC_MAX))
        return 0;
    switch (rule) {
    case M_NONNEG:
        return v >= 0;
    case M_POSITIVE:
        return v > 0;
    case M_TIME:
        return v >= 0 && v <= t_final;
    case M_PERIOD:
        return v > 0 && v <= t_final;
    default:
        return 1;
    }
}

static arch_status check_metrics(const arch_metrics *m, double t_final, arch_error *err)
{
    const struct {
        const metric_range *r;
        size_t n;
    } tables[] = {{metric_ranges, sizeof metric_ranges / sizeof metric_ranges[0]},
                  {casa_ranges, sizeof casa_ranges / sizeof casa_ranges[0]}};
    for (size_t t = 0; t < sizeof tables / sizeof tables[0]; ++t)
        for (size_t i = 0; i < tables[t].n; ++i) {
            const metric_range *r = &tables[t].r[i];
            double v = *(const double *)((const char *)m + r->offset);
            char path[PATH_MAX_LEN];
            codec_path_key(path, sizeof path, "metrics", r->name);
            if (!metric_ok(v, r->rule, t_final))
                return arch_error_set(err, ARCH_EINVAL, path, "%s = %.17g is out of range%s", path, v,
                                      r->rule == M_TIME || r->rule == M_PERIOD
                                          ? " (0 .. t_final)"
                                          : "");
        }
    if (m->beats_averaged > m->beats_simulated)
        return arch_error_set(err, ARCH_EINVAL, "metrics.beats_averaged",
                              "metrics.beats_averaged exceeds metrics.beats_simulated");
    for (size_t j = 0; j < m->n_curvature; ++j)
        if (!metric_ok(m->mean_abs_curvature[j], M_NONNEG, t_final))
            return arch_error_set(err, ARCH_EINVAL, "metrics.mean_abs_curvature",
                                  "metrics.mean_abs_curvature[%zu] is out of range", j);
    return ARCH_OK;
}

static arch_status check_claims(const json_t *root, const arch_scene *sc, const arch_result *res,
                                arch_error *err)
{
    int has_error = !json_is_null(json_object_get(root, "error"));
    if (res->status == ARCH_OK && has_error)
        return arch_error_set(err, ARCH_EINVAL, "error", "a result with status ok has no error");
    if (res->status != ARCH_OK && !has_error)
        return arch_error_set(err, ARCH_EINVAL, "error",
                              "a result with status %s must carry its error object",
                              arch_status_name(res->status));
    if (has_error && res->error.code != res->status)
        return arch_error_set(err, ARCH_EINVAL, "error.code",
                              "error.code %s is not the status %s", arch_status_name(res->error.code),
                              arch_status_name(res->status));
    if (!(res->t_final >= 0 && res->t_final <= sc->run.t_end))
        return arch_error_set(err, ARCH_EINVAL, "t_final",
                              "t_final = %.17g is not in [0, run.t_end = %.17g]", res->t_final,
                              sc->run.t_end);
    return check_metrics(&res->metrics, res->t_final, err);
}

static arch_status read_result(const json_t *root, int need_samples, arch_scene *sc,
                               arch_result *res, arch_error *err)
{
    arch_status rc = read_members(root, need_samples, sc, res, err);
    return rc == ARCH_OK ? check_claims(root, sc, res, err) : rc;
}

arch_status codec_result_from_json(const json_t *root, arch_scene *sc, arch_result *res,
                                   arch_error *err)
{
    arch_result_init(res);
    arch_scene_init(sc);
    arch_status rc = read_result(root, 1, sc, res, err);
    if (rc != ARCH_OK) {
        arch_result_fini(res);
        arch_result_init(res);
        arch_scene_fini(sc);
    }
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * Stored rows.
 * ------------------------------------------------------------------------------------------- */

/* The members of the result JSON that the store keeps in their own columns: extra must not
 * carry them (a row whose extra says "status" would otherwise contradict its status column). */
static const char *const row_columns[] = {"model_version", "scene",   "status",  "error",
                                          "t_final",       "cost",    "samples", "z_final",
                                          "metrics",       NULL};

static int is_column(const char *member)
{
    for (const char *const *c = row_columns; *c; ++c)
        if (strcmp(*c, member) == 0)
            return 1;
    return 0;
}

/* Serialise one member of the result JSON (NULL if absent or null). */
static char *member_text(const json_t *obj, const char *name, int *oom)
{
    const json_t *v = json_object_get(obj, name);
    if (!v || json_is_null(v))
        return NULL;
    char *text = codec_dumps(v, 0, 0);
    if (!text)
        *oom = 1;
    return text;
}

arch_status codec_result_to_row(const arch_scene *sc, const arch_result *res,
                                codec_result_row *row)
{
    memset(row, 0, sizeof *row);
    json_t *rj = codec_result_to_json(sc, res);
    if (!rj)
        return ARCH_ENOMEM;
    int oom = 0;
    const char *slug = arch_status_name(res->status);
    row->status = malloc(strlen(slug) + 1);
    if (row->status)
        memcpy(row->status, slug, strlen(slug) + 1);
    oom |= row->status == NULL;
    row->error = member_text(rj, "error", &oom);
    row->metrics = member_text(rj, "metrics", &oom);
    row->cost = member_text(rj, "cost", &oom);
    row->final_state = member_text(rj, "z_final", &oom);
    json_t *extra = json_object();
    const char *k;
    json_t *v;
    json_object_foreach(rj, k, v)
    {
        if (!is_column(k) && extra)
            json_object_set(extra, k, v);
    }
    if (extra && json_object_size(extra) > 0) {
        row->extra = codec_dumps(extra, 0, 0);
        oom |= row->extra == NULL;
    }
    oom |= extra == NULL;
    json_decref(extra);
    row->samples = member_text(rj, "samples", &oom);
    row->samples_len = row->samples ? strlen(row->samples) : 0;
    row->t_final = isfinite(res->t_final) ? res->t_final : 0.0;
    json_decref(rj);
    if (oom) {
        codec_result_row_fini(row);
        return ARCH_ENOMEM;
    }
    return ARCH_OK;
}

void codec_result_row_fini(codec_result_row *row)
{
    if (!row)
        return;
    char *texts[] = {row->scene, row->status, row->error, row->metrics,
                     row->cost,  row->extra,  row->final_state, row->samples};
    for (size_t k = 0; k < sizeof texts / sizeof texts[0]; ++k)
        free(texts[k]);
    memset(row, 0, sizeof *row);
}

/* Parse column text (len bytes) into *out; errors are prefixed with the column's name. */
static arch_status parse_column(const char *name, const char *text, size_t len, json_t **out,
                                arch_error *err)
{
    *out = codec_json_parse(text, len, err);
    if (*out)
        return ARCH_OK;
    arch_status rc = err ? err->code : ARCH_EINVAL;
    prefix_error(err, name);
    return rc == ARCH_ENOMEM ? ARCH_ENOMEM : ARCH_EINVAL;
}

static arch_status row_to_json(const codec_result_row *row, json_t *root, arch_error *err)
{
    if (!row->scene)
        return arch_error_set(err, ARCH_EINVAL, "scene", "scene is missing");
    if (!row->status)
        return arch_error_set(err, ARCH_EINVAL, "status", "status is missing");
    if (!row->cost)
        return arch_error_set(err, ARCH_EINVAL, "cost", "cost is missing");
    struct {
        const char *member, *text;
        size_t len;
    } cols[] = {
        {"scene", row->scene, strlen(row->scene)},
        {"error", row->error, row->error ? strlen(row->error) : 0},
        {"cost", row->cost, strlen(row->cost)},
        {"metrics", row->metrics, row->metrics ? strlen(row->metrics) : 0},
        {"z_final", row->final_state, row->final_state ? strlen(row->final_state) : 0},
        {"samples", row->samples, row->samples_len},
    };
    for (size_t k = 0; k < sizeof cols / sizeof cols[0]; ++k) {
        json_t *v = NULL;
        if (!cols[k].text)
            continue;
        arch_status rc = parse_column(cols[k].member, cols[k].text, cols[k].len, &v, err);
        if (rc != ARCH_OK)
            return rc;
        if (json_object_set_new(root, cols[k].member, v) != 0)
            return arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    }
    if (!row->error && json_object_set_new(root, "error", json_null()) != 0)
        return arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    /* status first: json_string refuses text that is not UTF-8, and nothing may be made before
     * that refusal that it would leave unowned (fuzz_row found t_final leaking there). */
    json_t *status = json_string(row->status);
    if (!status)
        return arch_error_set(err, ARCH_EINVAL, "status", "status must be a UTF-8 status name");
    if (json_object_set_new(root, "status", status) != 0)
        return arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    json_t *t_final = json_real(row->t_final);
    if (json_object_set_new(root, "t_final", t_final ? t_final : json_null()) != 0)
        return arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    if (!row->extra)
        return ARCH_OK;
    json_t *extra = NULL;
    arch_status rc = parse_column("extra", row->extra, strlen(row->extra), &extra, err);
    if (rc != ARCH_OK)
        return rc;
    if (!json_is_object(extra)) {
        json_decref(extra);
        return arch_error_set(err, ARCH_EINVAL, "extra", "extra must be an object");
    }
    const char *k;
    json_t *v;
    json_object_foreach(extra, k, v)
    {
        if (is_column(k)) {
            char path[PATH_MAX_LEN];
            codec_path_key(path, sizeof path, "extra", k);
            rc = arch_error_set(err, ARCH_EINVAL, path,
                                "%s: \"%s\" is a column of its own, not an extra member", path, k);
        }
        if (rc == ARCH_OK && json_object_set(root, k, v) != 0)
            rc = arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
        if (rc != ARCH_OK)
            break;
    }
    json_decref(extra);
    return rc;
}

arch_status codec_result_from_row(const codec_result_row *row, arch_scene *sc, arch_result *res,
                                  arch_error *err)
{
    arch_result_init(res);
    arch_scene_init(sc);
    json_t *root = json_object();
    arch_status rc = !row ? arch_error_set(err, ARCH_EINVAL, "", "no row")
                     : root ? row_to_json(row, root, err)
                            : arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    if (rc == ARCH_OK)
        rc = read_result(root, 0, sc, res, err);
    json_decref(root);
    if (rc != ARCH_OK) {
        arch_result_fini(res);
        arch_result_init(res);
        arch_scene_fini(sc);
    }
    return rc;
}
