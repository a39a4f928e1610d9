/*
 * sweeps.c — archsimd's parameter sweeps (contract: openapi.yaml, "sweeps"; the CLI twin:
 * `archsim sweep`, docs/cli.md; docs/service.md "Sweeps").
 *
 *   POST /v1/sweeps                      {scene, grid | points} → a sweep, its tuples as jobs
 *   GET  /v1/sweeps?limit=&cursor=       page of sweeps (summaries: state, progress in tuples)
 *   GET  /v1/sweeps/{id}                 state, progress, every tuple with its key and job
 *   POST /v1/sweeps/{id}:cancel          cancel its queued and running tuples
 *   GET  /v1/sweeps/{id}/table           the table as JSON (the columns of table.csv)
 *   GET  /v1/sweeps/{id}/table.csv       the table as `archsim sweep` writes DIR/table.csv
 *   GET  /v1/sweeps/{id}/phase.svg?x=&y= the phase map `archsim phase` draws from that table
 *
 * DESIGN
 *   A sweep is a campaign of the store (store_campaign_*, kind "sweep"): the tuples are planned
 *   here with the CLI's own code (src/campaign: the grid axes of --grid, the point's scene, the
 *   table's rows and lines; src/render: the phase map), each tuple's scene keyed as `archsim
 *   sweep` keys it, and all of them submitted with the sweep in one transaction: a tuple the
 *   cache holds needs no job, a tuple another client is computing shares its job, and a sweep
 *   whose new jobs do not fit the queue is refused whole (nothing is stored). Everything a POST
 *   can know is checked before anything is stored: the spec's shape, every tuple's scene
 *   (decoded, and within the daemon's per-run limits), the grid's size. The sweep's state and
 *   progress are derived by the store from its tuples' jobs and results, so a restart loses
 *   nothing and nothing needs advancing. The table is made on each request from the stored
 *   results (decoded through the codec, as every reply is), on the HTTP thread that asked,
 *   like the plots: it reads and never simulates.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"
#include "codec.h"
#include "render.h"
#include "srv.h"
#include "store_codec.h"

#define SWEEP_KEY_PREFIX "archsim-sweep/1\n"

/* ---------------------------------------------------------------------------------------------
 * The plan: columns (the swept paths) and, per tuple, the value of each column as override
 * text (NULL: the tuple leaves that path alone).
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    json_t *scene;    /* base scene object (new reference) */
    json_t *grid;     /* the grid specs as given (new reference), NULL for a list of points */
    size_t n_cols;
    char **cols;      /* [n_cols] owned */
    size_t *col_len;  /* [n_cols] */
    size_t n_points;
    char **cells;     /* [n_points * n_cols] owned, NULL = not set */
} sweep_plan;

static void plan_fini(sweep_plan *p)
{
    for (size_t i = 0; p->cells && i < p->n_points * p->n_cols; ++i)
        free(p->cells[i]);
    for (size_t c = 0; p->cols && c < p->n_cols; ++c)
        free(p->cols[c]);
    free(p->cells);
    free(p->cols);
    free(p->col_len);
    json_decref(p->scene);
    json_decref(p->grid);
    memset(p, 0, sizeof *p);
}

static const char *cell(const sweep_plan *p, size_t i, size_t c)
{
    return p->cells[i * p->n_cols + c];
}

static arch_status plan_alloc(sweep_plan *p, size_t n_cols, size_t n_points, arch_error *err)
{
    p->n_cols = n_cols;
    p->n_points = n_points;
    p->cols = calloc(n_cols ? n_cols : 1, sizeof *p->cols);
    p->col_len = calloc(n_cols ? n_cols : 1, sizeof *p->col_len);
    size_t n_cells = n_points * n_cols;
    p->cells = calloc(n_cells ? n_cells : 1, sizeof *p->cells);
    return p->cols && p->col_len && p->cells
               ? ARCH_OK
               : arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
}

static char *dup_n(const char *s, size_t n)
{
    char *d = malloc(n + 1);
    if (d) {
        memcpy(d, s, n);
        d[n] = '\0';
    }
    return d;
}

/* "grid": ["path=SPEC", ...], the last axis varying fastest. */
static arch_status plan_grid(const json_t *grid, sweep_plan *p, arch_error *err)
{
    size_t n_axes = json_array_size(grid);
    if (!json_is_array(grid) || n_axes == 0 || n_axes > CAMPAIGN_SWEEP_MAX_AXES)
        return arch_error_set(err, ARCH_EINVAL, "grid",
                              "grid must be an array of 1 to %d axes \"path=SPEC\" (SPEC: "
                              "values and ranges a:step:b, as archsim sweep --grid)",
                              CAMPAIGN_SWEEP_MAX_AXES);
    campaign_axis axes[CAMPAIGN_SWEEP_MAX_AXES];
    memset(axes, 0, sizeof axes);
    arch_status rc = ARCH_OK;
    for (size_t a = 0; a < n_axes && rc == ARCH_OK; ++a) {
        char field[32];
        snprintf(field, sizeof field, "grid[%zu]", a);
        const char *spec = json_string_value(json_array_get(grid, a));
        if (!spec) {
            rc = arch_error_set(err, ARCH_EINVAL, field, "%s: each axis is a string \"path=SPEC\"",
                                field);
            break;
        }
        rc = campaign_axis_parse(&axes[a], spec, err);
        if (rc == ARCH_EINVAL) {
            char msg[sizeof err->message];
            snprintf(msg, sizeof msg, "%s", err->message);
            rc = arch_error_set(err, ARCH_EINVAL, field, "%s: %s", field, msg);
        }
        for (size_t b = 0; rc == ARCH_OK && b < a; ++b)
            if (axes[b].path_len == axes[a].path_len &&
                memcmp(axes[b].path, axes[a].path, axes[a].path_len) == 0)
                rc = arch_error_set(err, ARCH_EINVAL, field,
                                    "%s: %.*s is swept by grid[%zu] already", field,
                                    (int)axes[a].path_len, axes[a].path, b);
    }
    size_t n_points = 0;
    if (rc == ARCH_OK &&
        campaign_grid_size(axes, n_axes, CAMPAIGN_SWEEP_MAX_POINTS, &n_points) != ARCH_OK)
        rc = arch_error_set(err, ARCH_EINVAL, "grid", "the grid has more than %d points",
                            CAMPAIGN_SWEEP_MAX_POINTS);
    if (rc == ARCH_OK)
        rc = plan_alloc(p, n_axes, n_points, err);
    for (size_t a = 0; rc == ARCH_OK && a < n_axes; ++a) {
        p->col_len[a] = axes[a].path_len;
        if (!(p->cols[a] = dup_n(axes[a].path, axes[a].path_len)))
            rc = arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
    }
    for (size_t i = 0; rc == ARCH_OK && i < n_points; ++i)
        for (size_t a = 0; rc == ARCH_OK && a < n_axes; ++a) {
            const char *v = axes[a].values[campaign_grid_index(axes, n_axes, i, a)];
            if (!(p->cells[i * n_axes + a] = dup_n(v, strlen(v))))
                rc = arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
        }
    for (size_t a = 0; a < n_axes; ++a)
        campaign_axis_fini(&axes[a]);
    return rc;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* "points": [{"path": value, ...}, ...]: the columns are every path named, sorted. */
static arch_status plan_points(const json_t *points, sweep_plan *p, arch_error *err)
{
    size_t n = json_array_size(points);
    if (!json_is_array(points) || n == 0 || n > CAMPAIGN_SWEEP_MAX_POINTS)
        return arch_error_set(err, ARCH_EINVAL, "points",
                              "points must be an array of 1 to %d objects "
                              "{\"path\": value, ...}",
                              CAMPAIGN_SWEEP_MAX_POINTS);
    json_t *names = json_object(); /* the set of paths */
    if (!names)
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
    arch_status rc = ARCH_OK;
    for (size_t i = 0; i < n && rc == ARCH_OK; ++i) {
        const json_t *o = json_array_get(points, i);
        if (!json_is_object(o)) {
            char field[32];
            snprintf(field, sizeof field, "points[%zu]", i);
            rc = arch_error_set(err, ARCH_EINVAL, field,
                                "%s: each point is an object {\"path\": value, ...}", field);
            break;
        }
        const char *k;
        json_t *v;
        json_object_foreach((json_t *)o, k, v)
        {
            if (json_object_set_new(names, k, json_true()) != 0)
                rc = arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
        }
    }
    size_t n_cols = json_object_size(names);
    if (rc == ARCH_OK && n_cols > 64)
        rc = arch_error_set(err, ARCH_EINVAL, "points", "the points name %zu paths, more than 64",
                            n_cols);
    if (rc == ARCH_OK)
        rc = plan_alloc(p, n_cols, n, err);
    size_t c = 0;
    const char *k;
    json_t *v;
    json_object_foreach(names, k, v)
    {
        if (rc == ARCH_OK && !(p->cols[c++] = dup_n(k, strlen(k))))
            rc = arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
    }
    if (rc == ARCH_OK)
        qsort(p->cols, n_cols, sizeof *p->cols, cmp_str);
    for (c = 0; rc == ARCH_OK && c < n_cols; ++c)
        p->col_len[c] = strlen(p->cols[c]);
    for (size_t i = 0; rc == ARCH_OK && i < n; ++i)
        for (c = 0; rc == ARCH_OK && c < n_cols; ++c) {
            const json_t *val = json_object_get(json_array_get(points, i), p->cols[c]);
            if (val && !(p->cells[i * n_cols + c] = codec_dumps(val, 0, 1)))
                rc = arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
        }
    json_decref(names);
    return rc;
}

/* The spec {"scene", "grid" | "points"} into a plan. */
static arch_status plan_from_json(const json_t *root, sweep_plan *p, arch_error *err)
{
    memset(p, 0, sizeof *p);
    if (!json_is_object(root))
        return arch_error_set(err, ARCH_EINVAL, "body",
                              "a sweep must be a JSON object {\"scene\", \"grid\" or "
                              "\"points\"}");
    const char *name;
    json_t *v;
    json_object_foreach((json_t *)root, name, v)
    {
        if (strcmp(name, "scene") && strcmp(name, "grid") && strcmp(name, "points"))
            return arch_error_set(err, ARCH_EINVAL, name,
                                  "unknown member \"%.80s\"; allowed: scene, grid, points", name);
    }
    const json_t *scene = json_object_get(root, "scene");
    const json_t *grid = json_object_get(root, "grid");
    const json_t *points = json_object_get(root, "points");
    if (scene && !json_is_object(scene))
        return arch_error_set(err, ARCH_EINVAL, "scene", "scene must be a scene object");
    if (!grid == !points)
        return arch_error_set(err, ARCH_EINVAL, grid ? "points" : "grid",
                              "a sweep takes either grid (axes \"path=SPEC\") or points (a list of "
                              "{\"path\": value} objects), %s",
                              grid ? "not both" : "and has neither");
    p->scene = scene ? json_deep_copy(scene) : json_object();
    if (!p->scene)
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
    if (grid && !(p->grid = json_deep_copy(grid)))
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
    return grid ? plan_grid(grid, p, err) : plan_points(points, p, err);
}

/* The stored spec: the base scene as given, the columns, each point's cells, the grid. */
static char *plan_spec_text(const sweep_plan *p)
{
    json_t *o = json_object(), *cols = json_array(), *pts = json_array();
    int bad = !o || !cols || !pts;
    for (size_t c = 0; !bad && c < p->n_cols; ++c)
        bad |= json_array_append_new(cols, json_string(p->cols[c])) != 0;
    for (size_t i = 0; !bad && i < p->n_points; ++i) {
        json_t *row = json_array();
        for (size_t c = 0; row && c < p->n_cols; ++c)
            bad |= json_array_append_new(row, cell(p, i, c) ? json_string(cell(p, i, c))
                                                            : json_null()) != 0;
        bad |= !row || json_array_append_new(pts, row) != 0;
    }
    if (!bad) {
        bad |= json_object_set(o, "scene", p->scene) != 0;
        bad |= json_object_set(o, "columns", cols) != 0;
        bad |= json_object_set(o, "points", pts) != 0;
        bad |= json_object_set(o, "grid", p->grid ? p->grid : json_null()) != 0;
    }
    char *text = bad ? NULL : codec_dumps(o, 0, 1);
    json_decref(cols);
    json_decref(pts);
    json_decref(o);
    return text;
}

/* The stored spec back into the columns and cells the table needs (scene and grid left out). */
static arch_status plan_from_spec(const char *text, sweep_plan *p, arch_error *err)
{
    memset(p, 0, sizeof *p);
    json_t *root = text ? json_loads(text, 0, NULL) : NULL;
    const json_t *cols = json_object_get(root, "columns");
    const json_t *pts = json_object_get(root, "points");
    arch_status rc =
        json_is_array(cols) && json_is_array(pts)
            ? plan_alloc(p, json_array_size(cols), json_array_size(pts), err)
            : arch_error_set(err, ARCH_EINVAL, "spec", "the stored sweep spec does not decode");
    for (size_t c = 0; rc == ARCH_OK && c < p->n_cols; ++c) {
        const char *s = json_string_value(json_array_get(cols, c));
        p->col_len[c] = s ? strlen(s) : 0;
        if (!(p->cols[c] = dup_n(s ? s : "", p->col_len[c])))
            rc = arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
    }
    for (size_t i = 0; rc == ARCH_OK && i < p->n_points; ++i)
        for (size_t c = 0; rc == ARCH_OK && c < p->n_cols; ++c) {
            const char *s = json_string_value(json_array_get(json_array_get(pts, i), c));
            if (s && !(p->cells[i * p->n_cols + c] = dup_n(s, strlen(s))))
                rc = arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
        }
    json_decref(root);
    return rc;
}

/* The cell as the table shows it: a JSON string's text without its quotes, else as given. */
static char *cell_text(const char *v)
{
    if (!v)
        return NULL;
    if (v[0] != '"')
        return dup_n(v, strlen(v));
    json_t *s = json_loads(v, JSON_DECODE_ANY, NULL);
    const char *t = json_string_value(s);
    char *out = t ? dup_n(t, strlen(t)) : dup_n(v, strlen(v));
    json_decref(s);
    return out;
}

/* "M=900 kappa_c=2": the last component of each set path and its value. */
static char *point_label(const sweep_plan *p, size_t i)
{
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    int first = 1;
    for (size_t c = 0; c < p->n_cols; ++c) {
        char *v = cell_text(cell(p, i, c));
        if (!v)
            continue;
        const char *name = strrchr(p->cols[c], '.');
        codec_buf_printf(&b, "%s%s=%s", first ? "" : " ", name ? name + 1 : p->cols[c], v);
        first = 0;
        free(v);
    }
    return codec_buf_take(&b);
}

/* ---------------------------------------------------------------------------------------------
 * Submit.
 * ------------------------------------------------------------------------------------------- */
/* 1 if path a is path b, or one of them lies inside the other ("bogus" and "bogus.path": the
 * codec names the first unknown member, which may be above the axis's last one). */
static int path_within(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b), n = la < lb ? la : lb;
    return strncmp(a, b, n) == 0 && (la == lb || (la < lb ? b[n] : a[n]) == '.');
}

/* The field that a tuple's scene error names: the grid axis or the point's member that set it,
 * else the base scene's field. */
static void point_field(const sweep_plan *p, size_t i, const char *efield, char *out, size_t cap)
{
    for (size_t c = 0; efield[0] && c < p->n_cols; ++c) {
        if (cell(p, i, c) && path_within(p->cols[c], efield)) {
            if (p->grid)
                snprintf(out, cap, "grid[%zu]", c);
            else
                snprintf(out, cap, "points[%zu].%s", i, p->cols[c]);
            return;
        }
    }
    snprintf(out, cap, "scene%s%s", efield[0] ? "." : "", efield);
}

typedef struct {
    store_study_run_in *in; /* [n_points] */
    char **texts;           /* [n_points] canonical scenes */
    char **labels;          /* [n_points] */
    char (*keys)[65];       /* [n_points] */
    char (*lineages)[72];   /* [n_points] what each key was made from (docs/cache.md) */
    size_t n;
} sweep_runs;

static void runs_fini(sweep_runs *r)
{
    for (size_t i = 0; i < r->n; ++i) {
        free(r->texts ? r->texts[i] : NULL);
        free(r->labels ? r->labels[i] : NULL);
    }
    free(r->in);
    free(r->texts);
    free(r->labels);
    free(r->keys);
    free(r->lineages);
    memset(r, 0, sizeof *r);
}

/* Plan every tuple's run (decoded, within the limits, keyed). 0, or -1 with reply filled. */
static int plan_runs(const sweep_plan *p, const srv_config *cfg, sweep_runs *r, srv_reply *reply)
{
    size_t n = p->n_points;
    r->n = n;
    r->in = calloc(n, sizeof *r->in);
    r->texts = calloc(n, sizeof *r->texts);
    r->labels = calloc(n, sizeof *r->labels);
    r->keys = calloc(n, sizeof *r->keys);
    r->lineages = calloc(n, sizeof *r->lineages);
    if (!r->in || !r->texts || !r->labels || !r->keys || !r->lineages) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory planning the sweep");
        return -1;
    }
    const char **values = calloc(p->n_cols ? p->n_cols : 1, sizeof *values);
    if (!values) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory planning the sweep");
        return -1;
    }
    int out = 0;
    for (size_t i = 0; i < n && out == 0; ++i) {
        for (size_t c = 0; c < p->n_cols; ++c)
            values[c] = cell(p, i, c);
        r->labels[i] = point_label(p, i);
        arch_scene sc;
        arch_error err;
        arch_status st = r->labels[i] ? campaign_point_scene(p->scene, (const char *const *)p->cols,
                                                             p->col_len, values, p->n_cols, NULL,
                                                             &sc, &err)
                                      : ARCH_ENOMEM;
        if (st != ARCH_OK) {
            char field[160];
            point_field(p, i, err.field, field, sizeof field);
            if (st == ARCH_ENOMEM)
                srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory planning the sweep");
            else
                srv_reply_error(reply, SRV_E_BAD_REQUEST, field, "point %zu (%s): %s%s%s", i,
                                r->labels[i], err.field[0] && strncmp(err.message, err.field,
                                                                      strlen(err.field))
                                                  ? err.field
                                                  : "",
                                err.field[0] && strncmp(err.message, err.field, strlen(err.field))
                                    ? ": "
                                    : "",
                                err.message);
            out = -1;
            break;
        }
        char prefix[48];
        snprintf(prefix, sizeof prefix, "points[%zu].", i);
        if (srv_scene_check_limits(&sc, cfg, prefix, reply) != 0) {
            arch_scene_fini(&sc);
            out = -1;
            break;
        }
        r->texts[i] = codec_scene_canonical(&sc);
        if (!r->texts[i] || codec_cache_key(&sc, NULL, r->keys[i]) != ARCH_OK ||
            codec_scene_lineage(&sc, r->lineages[i]) != ARCH_OK) {
            srv_reply_error(reply, SRV_E_INTERNAL, NULL, "could not make the cache key");
            out = -1;
        }
        r->in[i].key = r->keys[i];
        r->in[i].scene = r->texts[i];
        r->in[i].lineage = r->lineages[i];
        r->in[i].label = r->labels[i];
        arch_scene_fini(&sc);
    }
    free(values);
    return out;
}

/* The sweep key: its columns, each tuple's cells and cache key, so that one set of tuples is
 * one sweep however its base scene was spelt. */
static int sweep_key(const sweep_plan *p, const sweep_runs *r, char key[65])
{
    json_t *o = json_object(), *keys = json_array();
    int bad = !o || !keys;
    for (size_t i = 0; !bad && i < r->n; ++i)
        bad |= json_array_append_new(keys, json_string(r->keys[i])) != 0;
    char *spec = bad ? NULL : plan_spec_text(p);
    json_t *sj = spec ? json_loads(spec, 0, NULL) : NULL;
    if (!bad && sj) {
        bad |= json_object_set(o, "columns", json_object_get(sj, "columns")) != 0;
        bad |= json_object_set(o, "points", json_object_get(sj, "points")) != 0;
        bad |= json_object_set(o, "keys", keys) != 0;
    }
    char *text = !bad && sj ? codec_dumps(o, 0, 1) : NULL;
    char head[64];
    snprintf(head, sizeof head, SWEEP_KEY_PREFIX "%d\n", arch_model_version());
    if (text)
        codec_sha256_hex(head, text, key);
    free(text);
    free(spec);
    json_decref(sj);
    json_decref(keys);
    json_decref(o);
    return text ? 0 : -1;
}

static json_t *sweep_json(const store_campaign *c, const sweep_plan *p);

static void sweep_submit(const srv_request *req, srv_reply *reply)
{
    srv_ctx *ctx = req->ctx;
    json_t *root = srv_campaign_body(req, "sweep", reply);
    if (!root)
        return;
    arch_error aerr;
    arch_error_clear(&aerr);
    sweep_plan p;
    sweep_runs r;
    memset(&r, 0, sizeof r);
    char *spec = NULL;
    arch_status ac = plan_from_json(root, &p, &aerr);
    json_decref(root);
    if (ac != ARCH_OK) {
        if (ac == ARCH_ENOMEM)
            srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory decoding the sweep");
        else
            srv_reply_error(reply, SRV_E_BAD_REQUEST, aerr.field[0] ? aerr.field : "body", "%s",
                            aerr.message);
        goto done;
    }
    /* The base scene alone first, so that its own errors name scene.<field>. */
    arch_scene base;
    if ((ac = codec_scene_from_json(p.scene, &base, &aerr)) != ARCH_OK) {
        char field[160];
        snprintf(field, sizeof field, "scene%s%s", aerr.field[0] ? "." : "", aerr.field);
        srv_reply_error(reply, ac == ARCH_ENOMEM ? SRV_E_INTERNAL : SRV_E_BAD_REQUEST, field,
                        "scene: %s", aerr.message);
        goto done;
    }
    arch_scene_fini(&base);
    char key[65];
    if (plan_runs(&p, ctx->cfg, &r, reply) != 0)
        goto done;
    if (!(spec = plan_spec_text(&p)) || sweep_key(&p, &r, key) != 0) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory encoding the sweep");
        goto done;
    }
    store *st = srv_dbpool_borrow(ctx->db);
    store_campaign c;
    store_study_outcome outcome = STORE_STUDY_CREATED;
    size_t n_new = 0;
    store_error err;
    store_status rc = store_campaign_submit(st, STORE_CAMPAIGN_SWEEP, key, spec, r.in, r.n,
                                            ctx->cfg->queue_max, &outcome, &c, &n_new, &err);
    srv_dbpool_return(ctx->db, st);
    if (rc == STORE_EFULL && n_new > ctx->cfg->queue_max) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, p.grid ? "grid" : "points",
                        "the sweep has %zu tuples of which %zu need a new job, more than the "
                        "queue admits (--queue-max %zu): split the sweep, or raise --queue-max",
                        p.n_points, n_new, ctx->cfg->queue_max);
        goto done;
    }
    if (rc == STORE_EFULL) {
        srv_reply_error(reply, SRV_E_QUEUE_FULL, NULL,
                        "the job queue has no room for the sweep's %zu new jobs now (%zu queued "
                        "at most): nothing was submitted",
                        n_new, ctx->cfg->queue_max);
        reply->retry_after = 5;
        goto done;
    }
    if (rc != STORE_OK) {
        srv_reply_store_error(reply, &err);
        goto done;
    }
    for (size_t i = 0; i < n_new; ++i)
        srv_pool_notify(ctx->pool);
    int existing = outcome == STORE_STUDY_EXISTING;
    int complete = c.state == STORE_JOB_COMPLETE;
    json_t *o = sweep_json(&c, NULL);
    if (o) {
        json_object_set_new(o, "cached", json_boolean(complete && n_new == 0));
        json_object_set_new(o, "deduplicated", json_boolean(existing && !complete));
        json_object_set_new(o, "new_jobs", json_integer((json_int_t)n_new));
    }
    srv_reply_obj(reply, complete ? 200 : 202, o);
    store_campaign_fini(&c);
done:
    free(spec);
    runs_fini(&r);
    plan_fini(&p);
}

/* ---------------------------------------------------------------------------------------------
 * Encoding.
 * ------------------------------------------------------------------------------------------- */
/* One tuple: the campaign's run with its index, its values and whether the cache answered it. */
static json_t *point_json(const store_study_run *r, size_t i, const sweep_plan *p)
{
    json_t *o = srv_campaign_run_json(r);
    json_t *values = json_object();
    for (size_t c = 0; o && values && c < p->n_cols; ++c) {
        char *v = cell_text(cell(p, i, c));
        if (v)
            json_object_set_new(values, p->cols[c], json_string(v));
        free(v);
    }
    if (o && values) {
        json_object_set_new(o, "index", json_integer((json_int_t)i));
        json_object_set_new(o, "cached",
                            json_boolean(r->job_id == 0 && r->state == STORE_JOB_COMPLETE));
        json_object_set_new(o, "values", values);
        return o;
    }
    json_decref(values);
    json_decref(o);
    return NULL;
}

/* A sweep as JSON: the summary; with p (detail) also its columns and every tuple. */
static json_t *sweep_json(const store_campaign *c, const sweep_plan *p)
{
    char self[64], cancel[80], table[80], csv[96], phase[96];
    snprintf(self, sizeof self, "/v1/sweeps/%lld", (long long)c->id);
    snprintf(cancel, sizeof cancel, "%s:cancel", self);
    snprintf(table, sizeof table, "%s/table", self);
    snprintf(csv, sizeof csv, "%s/table.csv", self);
    snprintf(phase, sizeof phase, "%s/phase.svg", self);
    json_t *o = json_pack(
        "{s:I,s:s,s:s,s:b,s:o,s:o,s:{s:I,s:I,s:I,s:I,s:I,s:I},s:{s:s,s:s,s:s,s:s,s:s}}", "id",
        (json_int_t)c->id, "key", c->key, "state", store_job_state_name(c->state),
        "cancel_requested", c->cancel_requested, "created", srv_time_json(c->created),
        "finished", srv_time_json(c->finished), "progress", "tuples_total",
        (json_int_t)c->n_runs, "done", (json_int_t)c->n_complete, "cached",
        (json_int_t)c->n_cached, "failed", (json_int_t)c->n_failed, "running",
        (json_int_t)c->n_running, "queued", (json_int_t)c->n_queued, "links", "self", self,
        "cancel", cancel, "table", table, "table_csv", csv, "phase_svg", phase);
    if (!o || !p)
        return o;
    json_t *cols = json_array(), *points = json_array();
    int bad = !cols || !points;
    for (size_t k = 0; !bad && k < p->n_cols; ++k)
        bad |= json_array_append_new(cols, json_string(p->cols[k])) != 0;
    for (size_t i = 0; !bad && i < c->n_runs && i < p->n_points; ++i)
        bad |= json_array_append_new(points, point_json(&c->runs[i], i, p)) != 0;
    if (bad) {
        json_decref(cols);
        json_decref(points);
        json_decref(o);
        return NULL;
    }
    json_object_set_new(o, "columns", cols);
    json_object_set_new(o, "points", points);
    return o;
}

/* ---------------------------------------------------------------------------------------------
 * The table: the CLI's table.csv, made from the stored results.
 * ------------------------------------------------------------------------------------------- */
/* Fill row from the stored result of run r (if it has ended with one). Returns the status the
 * table shows: "" while the tuple is pending, the result's status, or its job's error code. */
static const char *point_row(store *st, const store_study_run *r, campaign_row *row)
{
    campaign_row_init(row);
    if (!store_job_state_is_terminal(r->state))
        return "";
    if (r->result_status) {
        store_result res;
        store_error err;
        if (store_result_get(st, r->key, 0, &res, &err) == STORE_OK) {
            (void)campaign_row_from_store(&res, row);
            store_result_fini(&res);
            return row->status;
        }
    }
    snprintf(row->status, sizeof row->status, "%s",
             r->state == STORE_JOB_CANCELED ? "canceled"
             : r->error_code                ? r->error_code
                                            : "no_result");
    return row->status;
}

/* The table.csv text of sweep c (malloc'ed), or NULL (reply filled). */
static char *table_csv(store *st, const store_campaign *c, const sweep_plan *p, srv_reply *reply)
{
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    const char **values = calloc(p->n_cols ? p->n_cols : 1, sizeof *values);
    if (!values || c->n_runs != p->n_points) {
        free(values);
        srv_reply_error(reply, SRV_E_INTERNAL, NULL,
                        values ? "sweep %lld: its stored spec does not match its tuples"
                               : "out of memory (sweep %lld)",
                        (long long)c->id);
        return NULL;
    }
    campaign_table_head(&b, (const char *const *)p->cols, p->col_len, p->n_cols);
    for (size_t i = 0; i < p->n_points; ++i) {
        char *texts[64] = {0};
        for (size_t k = 0; k < p->n_cols && k < 64; ++k)
            values[k] = texts[k] = cell_text(cell(p, i, k));
        campaign_row row;
        const char *status = point_row(st, &c->runs[i], &row);
        campaign_table_line(&b, values, p->n_cols, &row, status, c->runs[i].key);
        for (size_t k = 0; k < p->n_cols && k < 64; ++k)
            free(texts[k]);
    }
    free(values);
    char *text = codec_buf_take(&b);
    codec_buf_fini(&b);
    if (!text)
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory writing the table");
    return text;
}

/* The table's text columns: the swept values (the first n_swept) and these; every other column
 * of the row producer is a number. */
static int text_column(const char *name, size_t k, size_t n_swept)
{
    static const char *const texts[] = {"stop_reason", "beat_class", "motility", "status", "key",
                                        "error"};
    if (k < n_swept)
        return 1;
    for (size_t i = 0; i < sizeof texts / sizeof texts[0]; ++i)
        if (strcmp(name, texts[i]) == 0)
            return 1;
    return 0;
}

/* The table as JSON: {"columns": [header], "rows": [{column: cell}]}, the CSV's cells with
 * numbers as numbers and empty cells null. */
static json_t *table_json(const char *csv, size_t n_swept, srv_reply *reply)
{
    render_table t;
    arch_error err;
    if (render_table_parse(csv, &t, &err) != ARCH_OK) {
        render_table_fini(&t);
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "the sweep table does not parse: %s",
                        err.message);
        return NULL;
    }
    json_t *cols = json_array(), *rows = json_array();
    int bad = !cols || !rows;
    for (size_t k = 0; !bad && k < t.n_cols; ++k)
        bad |= json_array_append_new(cols, json_string(render_table_cell(&t, 0, (int)k))) != 0;
    for (size_t r = 1; !bad && r < t.n_rows; ++r) {
        json_t *row = json_object();
        for (size_t k = 0; row && k < t.n_cols; ++k) {
            const char *name = render_table_cell(&t, 0, (int)k), *v = render_table_cell(&t, r, (int)k);
            double num;
            json_t *jv = !v[0] ? json_null()
                         : !text_column(name, k, n_swept) && campaign_parse_real(v, &num) == 0
                             ? json_real(num)
                             : json_string(v);
            bad |= json_object_set_new(row, name, jv) != 0;
        }
        bad |= !row || json_array_append_new(rows, row) != 0;
    }
    render_table_fini(&t);
    json_t *o = bad ? NULL : json_pack("{s:o,s:o}", "columns", cols, "rows", rows);
    if (!o) {
        if (bad) {
            json_decref(cols);
            json_decref(rows);
        }
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
    }
    return o;
}

/* ---------------------------------------------------------------------------------------------
 * Get, files, list, cancel.
 * ------------------------------------------------------------------------------------------- */
/* Sweep id with its plan; 0, or -1 with reply filled. */
static int sweep_fetch(store *st, int64_t id, store_campaign *c, sweep_plan *p, srv_reply *reply)
{
    store_error err;
    store_status rc = store_campaign_get(st, STORE_CAMPAIGN_SWEEP, id, c, &err);
    if (rc != STORE_OK) {
        srv_reply_lookup_error(reply, rc, &err, "sweep", id);
        return -1;
    }
    arch_error aerr;
    if (plan_from_spec(c->spec, p, &aerr) != ARCH_OK || p->n_points != c->n_runs) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "sweep %lld: its stored spec does not decode",
                        (long long)id);
        store_campaign_fini(c);
        plan_fini(p);
        return -1;
    }
    return 0;
}

static void reply_text(srv_reply *reply, char *text, const char *type)
{
    reply->status = 200;
    reply->body = text;
    reply->len = strlen(text);
    reply->content_type = type;
}

static void sweep_get(const srv_request *req, srv_reply *reply, int64_t id, const char *file)
{
    static const char *const phase_args[] = {"x", "y", NULL};
    srv_query q;
    if (srv_query_parse(req, file && strcmp(file, "phase.svg") == 0 ? phase_args : srv_no_args,
                        &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_campaign c;
    sweep_plan p;
    if (sweep_fetch(st, id, &c, &p, reply) != 0) {
        srv_dbpool_return(req->ctx->db, st);
        return;
    }
    if (!file) {
        srv_reply_obj(reply, 200, sweep_json(&c, &p));
        goto done;
    }
    char *csv = table_csv(st, &c, &p, reply);
    if (!csv)
        goto done;
    if (strcmp(file, "table.csv") == 0) {
        reply_text(reply, csv, "text/csv; charset=utf-8");
        csv = NULL;
    } else if (strcmp(file, "table") == 0) {
        json_t *o = table_json(csv, p.n_cols, reply);
        if (o)
            srv_reply_obj(reply, 200, o);
    } else {
        /* The phase map: x and y default to the paper's axes when swept, else the last and the
         * first column. */
        const char *x = srv_query_get(&q, "x"), *y = srv_query_get(&q, "y");
        for (size_t k = 0; !x && k < p.n_cols; ++k)
            if (strcmp(p.cols[k], "params.kappa_c") == 0)
                x = p.cols[k];
        if (!x)
            x = p.cols[p.n_cols - 1];
        for (size_t k = 0; !y && k < p.n_cols; ++k)
            if (strcmp(p.cols[k], "params.M") == 0 && strcmp(x, p.cols[k]) != 0)
                y = p.cols[k];
        for (size_t k = 0; !y && k < p.n_cols; ++k)
            if (strcmp(x, p.cols[k]) != 0)
                y = p.cols[k];
        render_table t;
        arch_error err;
        codec_buf svg;
        codec_buf_init(&svg, NULL, NULL);
        arch_status rc = render_table_parse(csv, &t, &err);
        if (rc == ARCH_OK && !y) {
            rc = err.code = ARCH_EINVAL;
            snprintf(err.field, sizeof err.field, "y");
            snprintf(err.message, sizeof err.message,
                     "the phase map needs two swept columns; this sweep has one (%.100s)", x);
        } else if (rc == ARCH_OK) {
            rc = render_svg_phase(&t, x, y, "Beat class and vsl_per_beat", &svg, NULL, &err);
        }
        if (rc == ARCH_OK) {
            char *text = codec_buf_take(&svg);
            if (text)
                reply_text(reply, text, "image/svg+xml");
            else
                srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        } else if (rc == ARCH_EINVAL) {
            const char *field = strcmp(err.field, "y") == 0 ? "y" : "x";
            srv_reply_error(reply, SRV_E_BAD_REQUEST, field, "phase map of sweep %lld: %s",
                            (long long)id, err.message);
        } else {
            srv_reply_error(reply, SRV_E_INTERNAL, NULL, "phase map: %s", err.message);
        }
        codec_buf_fini(&svg);
        render_table_fini(&t);
    }
    free(csv);
done:
    srv_dbpool_return(req->ctx->db, st);
    store_campaign_fini(&c);
    plan_fini(&p);
}

static json_t *sweep_summary(const store_campaign *c)
{
    return sweep_json(c, NULL);
}

static int append_sweep(void *user, const store_campaign *c)
{
    return json_array_append_new(user, sweep_json(c, NULL)) != 0;
}

static store_status list_sweeps(store *st, int64_t after, size_t limit, json_t *arr, size_t *n,
                                store_error *err)
{
    return store_campaign_list(st, STORE_CAMPAIGN_SWEEP, after, limit, append_sweep, arr, n, err);
}

static void sweep_cancel(const srv_request *req, srv_reply *reply, int64_t id)
{
    srv_campaign_cancel(req, reply, STORE_CAMPAIGN_SWEEP, id, sweep_summary);
}

/* ---------------------------------------------------------------------------------------------
 * The kind (routed by kinds.c).
 * ------------------------------------------------------------------------------------------- */
static const char *const sweep_files[] = {"table", "table.csv", "phase.svg", NULL};

const srv_campaign_kind srv_kind_sweeps = {
    .name = "sweeps",
    .what = "sweep",
    .files = sweep_files,
    .submit = sweep_submit,
    .list = list_sweeps,
    .get = sweep_get,
    .cancel = sweep_cancel,
    .job_ended = NULL,
};
