/*
 * codec.h — the only module that knows the JSON shape of a scene and of a result.
 *
 * It decodes scene JSON into an arch_scene (every default filled, every value validated, unknown
 * keys rejected, errors naming the JSON path of the field and its allowed range), encodes the
 * scene as used and the result as JSON, and produces the canonical scene text and the cache key
 * (SHA-256 via nettle) that the store and the server use.
 *
 * Thread-safety: every function is reentrant; call json_object_seed() once before threads start
 * (codec_global_init() does it). Ownership: returned json_t are new references the caller decrefs;
 * returned char * are malloc'ed and freed by the caller with free().
 *
 * Numbers: every number this module writes as text (canonical scene, result stream, codec_dumps)
 * is the shortest decimal that strtod() reads back to the same double, except that integral
 * values below 1e16 in magnitude are written as integers (900, not 9e2); -0 is written as 0 and
 * non-finite values as null. Formatting assumes the "C" numeric locale (the default of
 * a program that never calls setlocale).
 *
 * Errors: arch_error.field is a JSON path — "params.S", "initial.theta[3]", "samples.t[7]"; a key
 * that is not an identifier is written in brackets: params["a b"]. The message repeats the path
 * and says what was expected (type, allowed names or keys, range).
 */
#ifndef CODEC_H
#define CODEC_H

#include <jansson.h>
#include <stdarg.h>
#include <stddef.h>

#include "arch.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Call once at program start, before threads (seeds jansson's hash). */
void codec_global_init(void);

/* Decode a scene from a JSON value. sc is initialised here (caller does not call
 * arch_scene_init first) and must be arch_scene_fini'd by the caller on success; on failure it
 * is left finalised. Returns ARCH_OK, ARCH_ENOMEM or ARCH_EINVAL with err->field = JSON path
 * ("params.S", "initial.theta[3]") and err->message naming the allowed range or the expected
 * type. Sections: params, effects, numerics, run (scalars from arch_scene_fields()) and initial
 * ({"theta": [Q numbers], "m": [P numbers], "x0": [x, y]}). Missing keys keep their defaults;
 * unknown keys, wrong types and out-of-range values are errors; arch_scene_validate() runs last. */
arch_status codec_scene_from_json(const json_t *root, arch_scene *sc, arch_error *err);

/* Parse JSON text (len bytes, need not be NUL-terminated) the way every scene and request is
 * parsed: one object or array, duplicate keys rejected, UTF-8 checked, nothing after the value.
 * Returns a new reference, or NULL with err filled (ARCH_EINVAL, field "", message "duplicate
 * key at line 1, column 12: ..." naming the parser's complaint; ARCH_ENOMEM). */
json_t *codec_json_parse(const char *text, size_t len, arch_error *err);

/* Same as codec_scene_from_json, from text (len bytes, need not be NUL-terminated), parsed by
 * codec_json_parse: malformed JSON, duplicate keys, invalid UTF-8, NaN/Infinity and trailing
 * text are ARCH_EINVAL with field "" and the parser's message with line and column. */
arch_status codec_scene_from_text(const char *text, size_t len, arch_scene *sc, arch_error *err);

/* The full scene as used: every field present, defaults filled. New reference or NULL (ENOMEM). */
json_t *codec_scene_to_json(const arch_scene *sc);

/* "real", "count", "enum" or "bool"; "?" out of range. */
const char *codec_field_type_name(arch_field_type t);
/* The engine's field table (arch_scene_fields) as JSON, for GET /v1/fields and the dashboard's
 * form: {"fields": [{"path", "type", "default", "unit", "doc"} plus "min", "max", "min_open"
 * (real, count) or "values" (enum), ...]} in the table's order; each default as a scene that
 * leaves the field out is given it (arch_scene_init, as codec_scene_to_json writes it). New
 * reference or NULL (ENOMEM). */
json_t *codec_fields_json(void);

/* Canonical scene text: codec_scene_to_json with keys sorted, compact, numbers in shortest
 * round-trip form (so 1.5, 1.50 and 15e-1 give the same text). malloc'ed, NUL-terminated. */
char *codec_scene_canonical(const arch_scene *sc);

/* Cache key: lower-case hex SHA-256 (64 chars + NUL into out[65]) of
 *   "archsim-key/1\n" model_version "\n" lineage "\n" canonical_text
 * lineage is "parabola" (the default initial shape), "user:<sha256 of the initial arrays>" or
 * "result:<parent key>" for continuation. lineage NULL means "derive it from the scene":
 * "user:<hex SHA-256 of the canonical text of the scene's "initial" object>" when run.initial is
 * "user", else "parabola" (docs/cache.md). Returns ARCH_OK, ARCH_ENOMEM, or ARCH_EINVAL when
 * lineage is not one of those forms (the hex parts must be 64 lower-case hex digits). */
arch_status codec_cache_key(const arch_scene *sc, const char *lineage, char out[65]);

/* The same recipe over a stored row's own fields: model_version, lineage (one of the forms
 * above, else ARCH_EINVAL) and a canonical scene text as stored. codec_cache_key is this with
 * the current model version and codec_scene_canonical(sc); the store re-derives the key of a
 * row of any model version with it (store_result_check). ARCH_OK or ARCH_EINVAL. */
arch_status codec_cache_key_text(int model_version, const char *lineage, const char *canonical,
                                 char out[65]);

/* The lineage codec_cache_key(sc, NULL, ...) derives, into out (NUL-terminated): "parabola",
 * "user:<hex>" or, for a continuation (initial.parent set), "result:<parent key>". For the
 * store's lineage column. Returns ARCH_OK, ARCH_ENOMEM or ARCH_EINVAL (malformed parent). */
arch_status codec_scene_lineage(const arch_scene *sc, char out[72]);

/* Lower-case hex SHA-256 (64 chars + NUL into out[65]) of the bytes of a followed by those of b
 * (b may be NULL). Both NUL-terminated. The hash behind codec_cache_key and the study key. */
void codec_sha256_hex(const char *a, const char *b, char out[65]);

/* ---------------------------------------------------------------------------------------------
 * Continuation (model.md 0 D7; docs/cache.md): a run that starts from a stored run's final state.
 * ------------------------------------------------------------------------------------------- */
/* A parent run: its scene, final state, cache key and how it ended. Caller-owned:
 * codec_parent_init, one of the codec_parent_from_* (any number of times), codec_parent_fini. */
typedef struct {
    arch_scene sc;   /* the parent's scene */
    double *z;       /* its final state (arch_result.z_final), owned; NULL if it has none */
    size_t n;
    char key[65];    /* its cache key */
    char status[24]; /* arch_status_name of how it ended */
} codec_parent;

void codec_parent_init(codec_parent *p);
void codec_parent_fini(codec_parent *p); /* accepts NULL */
/* From a result JSON (as codec_result_from_json reads it); the key is codec_cache_key of its
 * scene (whose initial.parent carries its own lineage). ARCH_OK, ARCH_ENOMEM or ARCH_EINVAL. */
arch_status codec_parent_from_result(const json_t *root, codec_parent *p, arch_error *err);
/* From a stored row: key, canonical scene text, status slug and the final state as JSON array
 * text (may be NULL: codec_continue then refuses). ARCH_OK, ARCH_ENOMEM or ARCH_EINVAL. */
arch_status codec_parent_from_stored(const char *key, const char *scene, const char *status,
                                     const char *final_state, codec_parent *p, arch_error *err);
/* The child's scene: base (a scene object, borrowed; NULL = the parent's scene) without its
 * "initial" object and run.initial, then the "path=value" overrides sets[0..n_sets) in order
 * (codec_scene_override), decoded, then continued from the parent's final state with
 * arch_scene_continue (theta and m copied, X0 = 0, initial.parent = the parent's key, so
 * codec_cache_key gives the lineage "result:<parent key>"). child is initialised here and owned
 * by the caller on ARCH_OK (finalised on failure). ARCH_EINVAL with err->field "from" for a
 * parent that did not end "ok" or has no final state, the overridden field for a bad override,
 * or the field that changes the state's size (numerics.Q, ...); ARCH_ENOMEM. */
arch_status codec_continue(const codec_parent *p, const json_t *base, const char *const *sets,
                           size_t n_sets, arch_scene *child, arch_error *err);
/* The scene of one step of a continuation path (`archsim chain` and `archsim cusp`, POST
 * /v1/chains), which decides its cache key: with a parent, codec_continue(p, base, sets);
 * without one (the path's first step), a fresh start: base (a scene object, borrowed, required)
 * with the overrides sets[0..n_sets) applied in order, decoded. sc is initialised here and owned
 * by the caller on ARCH_OK. ARCH_EINVAL (a bad override or scene, a parent that cannot be
 * continued) or ARCH_ENOMEM. */
arch_status codec_step_scene(const codec_parent *p, const json_t *base, const char *const *sets,
                             size_t n_sets, arch_scene *sc, arch_error *err);

/* Apply one "path=value" override to a scene JSON object before decoding (CLI --set, sweeps).
 * path is a scalar field path from arch_scene_fields() or initial.theta / initial.m /
 * initial.x0; value is JSON text (2.5, true, [0.1, 0.2]), except that an enum field also takes a
 * bare name (effects.head=none). Missing sections are created in root (borrowed, modified).
 * Type and range checks happen when the object is decoded. Returns ARCH_OK, ARCH_ENOMEM or
 * ARCH_EINVAL (no '=', unknown path, value not JSON, section not an object). */
arch_status codec_scene_override(json_t *root, const char *assignment, arch_error *err);

/* Result as JSON:
 *   {"model_version": n, "scene": {...}, "status": slug, "stop_reason": slug,
 *    "error": {...} or null, "t_final": t,
 *    "cost": {every arch_cost field}, "diagnostics": {every arch_diagnostics field},
 *    "metrics": {every arch_metrics scalar, "beat_class": slug, "stop_reason": slug,
 *                "casa": {every arch_casa scalar, "motility": slug},
 *                "mean_abs_curvature": [Q+1]},
 *    "samples": {"Q", "n_m", "s_segments": [Q midpoint arclengths (k-1/2)/Q],
 *                "s_joints": [Q-1 interior joint arclengths (j-1)/Q, j = 2..Q],
 *                "t", "x0", "y0", "phi": [n], "theta": [n][Q], "m", "kappa": [n][Q-1],
 *                "x", "y": [n][Q+1]},
 *    "z_final": [n_state]}
 * Non-finite numbers are null; integral numbers may appear as JSON integers (read every number
 * with json_number_value). The result's samples must have samples.Q == numerics.Q when
 * samples.n > 0. New reference, or NULL (ENOMEM, or samples inconsistent with the scene). */
json_t *codec_result_to_json(const arch_scene *sc, const arch_result *res);

/* Sink for streamed text: return 0 on success, non-zero to stop the writer. */
typedef int (*codec_write_fn)(void *user, const char *data, size_t len);

/* The text buffer behind every writer of the project (JSON here, CSV and SVG in src/render,
 * the study's tables). A codec_buf either accumulates everything (sink NULL: canonical text,
 * codec_dumps, a picture in memory) or hands its text to the sink whenever it holds
 * CODEC_BUF_FLUSH bytes (result streaming, files, HTTP bodies). Failures are sticky: after the
 * first ENOMEM or sink error every put is a no-op and codec_buf_status() reports it, so writers
 * check once at the end instead of after every put. Caller-owned; one thread at a time. */
#define CODEC_BUF_FLUSH 65536

typedef struct {
    char *data;          /* owned; NUL-terminated while status is ARCH_OK and data != NULL */
    size_t len, cap;
    codec_write_fn sink; /* NULL: keep everything in data */
    void *user;          /* borrowed, passed to sink */
    arch_status status;  /* ARCH_OK, ARCH_ENOMEM, or ARCH_EINTERNAL after a sink failure */
} codec_buf;

void codec_buf_init(codec_buf *b, codec_write_fn sink, void *user);
void codec_buf_fini(codec_buf *b); /* accepts NULL */
/* Empty the text, keep the memory and the sink, clear a sticky failure. */
void codec_buf_reset(codec_buf *b);
/* Hand data out (malloc'ed, NUL-terminated; "" when empty) and reset b; NULL if b failed. */
char *codec_buf_take(codec_buf *b);
/* Flush what is buffered to the sink (no-op without one); returns the sticky status. */
arch_status codec_buf_flush(codec_buf *b);
arch_status codec_buf_status(const codec_buf *b);

void codec_buf_put(codec_buf *b, const char *s, size_t n);
void codec_buf_puts(codec_buf *b, const char *s);
void codec_buf_putc(codec_buf *b, char c);
void codec_buf_printf(codec_buf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void codec_buf_vprintf(codec_buf *b, const char *fmt, va_list ap);
void codec_buf_put_real(codec_buf *b, double v);        /* shortest form, non-finite: null */
void codec_buf_put_size(codec_buf *b, size_t v);
void codec_buf_put_string(codec_buf *b, const char *s); /* quoted, JSON-escaped */
/* [v0,v1,...] of n reals. */
void codec_buf_put_reals(codec_buf *b, const double *v, size_t n);


/* Stream the same JSON as codec_result_to_json (compact, one trailing newline) to write(user,
 * ...), in chunks of about 64 KiB, without building a json_t tree: the fast path for large
 * results (files, HTTP bodies). Returns ARCH_OK, ARCH_ENOMEM, ARCH_EINVAL (samples inconsistent
 * with the scene) or ARCH_EINTERNAL when write returned non-zero (the sink keeps its own errno). */
arch_status codec_result_write(const arch_scene *sc, const arch_result *res, codec_write_fn write,
                               void *user);

/* The "samples" object of the result JSON a chunk at a time, for a reader that pulls (an HTTP
 * body). begin returns ARCH_EINVAL when the samples are inconsistent with the scene; each next
 * appends at least `bytes` bytes (whole rows) or the rest, and returns 1 while text remains, 0
 * once the object is complete, -1 when b failed (codec_buf_status). sc and s are borrowed until
 * the last call. The text is the same as the "samples" member of codec_result_write. */
typedef struct {
    const arch_scene *sc;
    const arch_samples *s;
    size_t array, row; /* next array and row */
    int stage;         /* 0 before the head, 1 in the arrays, 2 done */
    int open;          /* the current array's '[' is written */
} codec_samples_cursor;

arch_status codec_samples_begin(codec_samples_cursor *c, const arch_scene *sc,
                                const arch_samples *s);
int codec_samples_next(codec_samples_cursor *c, codec_buf *b, size_t bytes);

/* Decode a result written by codec_result_to_json / codec_result_write (for `archsim plot`, the
 * store and the service). sc and res are initialised here; on ARCH_OK the caller owns both
 * (arch_scene_fini, arch_result_fini); on failure both are left finalised. Unknown top-level keys
 * are ignored (forward compatibility); the scene is decoded strictly; null numbers become NaN.
 * What the result claims is held to what the engine writes: an error object exactly when the
 * status is a failure, its code the status; t_final in [0, run.t_end]; every metric null or
 * within +-1e12, the metrics' and CASA window times in [0, t_final], the period in (0, t_final],
 * the frequency positive, amplitudes, speeds, residuals and mean |kappa| not negative.
 * Returns ARCH_OK, ARCH_ENOMEM or ARCH_EINVAL with err->field the JSON path ("samples.theta[4]"). */
arch_status codec_result_from_json(const json_t *root, arch_scene *sc, arch_result *res,
                                   arch_error *err);

/* A result as the store keeps it (docs/store.md): the members of the result JSON in separate
 * texts, the one mapping between the two (codec_result_to_row cuts a result into them,
 * codec_result_from_row reads them back). NULL means the column is empty (SQL NULL). */
typedef struct {
    char *scene;       /* canonical scene text */
    char *status;      /* arch_status slug */
    char *error;       /* JSON error object, or NULL */
    char *metrics;     /* JSON metrics object, or NULL */
    char *cost;        /* JSON cost object */
    char *extra;       /* JSON object of the other members (stop_reason, diagnostics), or NULL */
    char *final_state; /* JSON array of the last state ("z_final"), or NULL */
    char *samples;     /* JSON samples object (samples_len bytes), or NULL: read without it */
    size_t samples_len;
    double t_final;
} codec_result_row;

/* The columns of the result of a run of sc (codec_result_to_json cut up): every text new
 * (codec_result_row_fini releases them), t_final 0 when not finite; scene is left NULL, since
 * the store keeps the job's own canonical text. ARCH_OK, or ARCH_ENOMEM with row released. */
arch_status codec_result_to_row(const arch_scene *sc, const arch_result *res,
                                codec_result_row *row);
/* Free the texts of a row codec_result_to_row filled (scene too, if the caller set one) and
 * zero it; accepts NULL. */
void codec_result_row_fini(codec_result_row *row);

/* Decode a stored row (its texts borrowed) as strictly as a result file (codec_result_from_json): every column is
 * parsed by codec_json_parse, the scene strictly, the samples checked against the scene (Q,
 * n_m, array sizes), extra must not repeat a member that has its own column. Without samples
 * the result has none (n = 0) and no final state. sc and res as in codec_result_from_json.
 * ARCH_EINVAL names the column and the path inside it in err->field ("extra.status",
 * "samples.theta[3]", "metrics.period"). */
arch_status codec_result_from_row(const codec_result_row *row, arch_scene *sc, arch_result *res,
                                  arch_error *err);

/* The result without its samples and final state, as JSON: codec_result_to_json minus
 * "samples" and "z_final". New reference or NULL (ENOMEM). */
json_t *codec_result_summary_json(const arch_scene *sc, const arch_result *res);

/* Error object {"code": slug, "message": ..., "field": path or null, "t": time or null,
 * "foreign": int} for APIs and the CLI. New reference or NULL (ENOMEM). NULL err gives the
 * object of ARCH_EINTERNAL. */
json_t *codec_error_to_json(const arch_error *err);

/* Parse an error object written by codec_error_to_json into *err. Returns ARCH_OK, or ARCH_EINVAL
 * with *err describing what was malformed. */
arch_status codec_error_from_json(const json_t *obj, arch_error *err);

/* ---------------------------------------------------------------------------------------------
 * Text helpers shared by the CLI and the service.
 * ------------------------------------------------------------------------------------------- */
#define CODEC_REAL_MAX 32

/* Shortest round-trip decimal form of v into out (NUL-terminated): tries %.1g ... %.17g until
 * strtod reads the text back to v; integral |v| < 1e16 is printed as an integer ("900"); -0 is
 * "0"; exponents are written without '+' or leading zeros ("1e-6", "2.5e20"); non-finite values
 * give "null". Returns the length. */
size_t codec_format_real(double v, char out[CODEC_REAL_MAX]);

/* A job's progress object (docs/service.md, "progress"), compact, into out (cap bytes; 448 is
 * enough): {"t","t_end","fraction","steps","wall","beats","max_beats","residual","wall_budget"}
 * from p, with max_beats null when the run has no cap, residual null before two beats and
 * wall_budget (the run's, after the daemon's cap) null when <= 0. Returns the length, or 0 when
 * cap is too small. The daemon's workers and the Slurm tasks of archsimd write the same text. */
size_t codec_progress_json(const arch_progress *p, double wall_budget, char *out, size_t cap);

/* Serialise any JSON value with codec_format_real numbers: indent 0 = compact (no spaces),
 * otherwise that many spaces per level; sort_keys != 0 sorts object keys bytewise. malloc'ed,
 * NUL-terminated, no trailing newline; NULL on ENOMEM. */
char *codec_dumps(const json_t *v, int indent, int sort_keys);

#ifdef __cplusplus
}
#endif
#endif /* CODEC_H */
