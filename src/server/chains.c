/*
 * chains.c — archsimd's continuation chains (contract: openapi.yaml, "chains"; the method:
 * docs/cache.md "Lineage and continuation", model.md 0 D7; the CLI twin: `archsim chain`).
 *
 *   POST /v1/chains                 a spec {scene, steps, from} → a chain; its first step queued
 *   GET  /v1/chains?limit=&cursor=  page of chains
 *   GET  /v1/chains/{id}            state, progress in steps, each step with its key and metrics
 *   POST /v1/chains/{id}:cancel     cancel the step that is queued or running; no later step
 *
 * DESIGN
 *   A chain is a campaign of ordinary cached runs, like a study, except that step i's scene
 *   holds step i-1's final state, so it can only be made once step i-1 has a result. The store
 *   keeps the steps submitted so far; chain_advance() makes and submits the next one whenever
 *   the last is COMPLETE — at the POST (step 0, and every following step the cache already
 *   holds), after every job a worker finishes (chains_job_ended, on the worker's own
 *   connection), at start-up and on each GET (so a chain whose step was finished by another
 *   process moves on). Two threads advancing one chain build the same step with the same key;
 *   the store accepts the first (store_chain_step_submit refuses a step that is not the next)
 *   and the other stops. Each step is keyed exactly as `archsim chain` keys it (the parent's
 *   key is the lineage), so a path the cache holds is answered without running anything, and
 *   a chain sharing a prefix with a stored one reuses the prefix. Everything a POST can know
 *   is checked before anything is stored: each step's scene decodes, consecutive steps keep
 *   the state's size (400 naming the field), a `from` parent exists in the cache and ended ok.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "srv.h"

#define CHAIN_MAX_STEPS 1000
#define CHAIN_KEY_PREFIX "archsim-chain/1\n"
#define CHAIN_OPEN_SCAN 64 /* open chains advanced after one job */

/* ---------------------------------------------------------------------------------------------
 * The spec: {"scene": {...}, "steps": [{"path": value, ...}, ...], "from": key}.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    json_t *scene;   /* the base scene object (new reference), NULL: from's scene (with from) */
    size_t n_steps;
    char ***sets;    /* [n_steps] arrays of "path=value" */
    size_t *n_sets;  /* [n_steps] */
    char **labels;   /* [n_steps] the sets joined by spaces */
    char from[65];   /* the parent key of step 0, "" for a fresh start */
} chain_spec;

static void spec_fini(chain_spec *sp)
{
    for (size_t i = 0; sp->sets && i < sp->n_steps; ++i) {
        for (size_t k = 0; k < sp->n_sets[i]; ++k)
            free(sp->sets[i][k]);
        free(sp->sets[i]);
        free(sp->labels ? sp->labels[i] : NULL);
    }
    free(sp->sets);
    free(sp->n_sets);
    free(sp->labels);
    json_decref(sp->scene);
    memset(sp, 0, sizeof *sp);
}

/* One step object into "path=value" strings (keys sorted, so one step has one spelling). */
static arch_status step_from_json(const json_t *o, size_t i, chain_spec *sp, arch_error *err)
{
    char field[64];
    snprintf(field, sizeof field, "steps[%zu]", i);
    if (!json_is_object(o))
        return arch_error_set(err, ARCH_EINVAL, field,
                              "each step must be an object {\"path\": value, ...}");
    size_t n = json_object_size(o), k = 0;
    const char **keys = calloc(n ? n : 1, sizeof *keys);
    sp->sets[i] = calloc(n ? n : 1, sizeof **sp->sets);
    if (!keys || !sp->sets[i]) {
        free(keys);
        return ARCH_ENOMEM;
    }
    const char *name;
    json_t *v;
    json_object_foreach((json_t *)o, name, v) keys[k++] = name;
    for (size_t a = 1; a < n; ++a) /* insertion sort: a step has a handful of keys */
        for (size_t b = a; b > 0 && strcmp(keys[b - 1], keys[b]) > 0; --b) {
            const char *t = keys[b];
            keys[b] = keys[b - 1];
            keys[b - 1] = t;
        }
    size_t label_len = 1;
    arch_status rc = ARCH_OK;
    for (k = 0; k < n && rc == ARCH_OK; ++k) {
        char *text = codec_dumps(json_object_get(o, keys[k]), 0, 1);
        size_t len = text ? strlen(keys[k]) + strlen(text) + 2 : 0;
        char *set = text ? malloc(len) : NULL;
        if (!set) {
            free(text);
            rc = ARCH_ENOMEM;
            break;
        }
        snprintf(set, len, "%s=%s", keys[k], text);
        free(text);
        sp->sets[i][sp->n_sets[i]++] = set;
        label_len += len;
    }
    free(keys);
    if (rc != ARCH_OK)
        return rc;
    if (!(sp->labels[i] = malloc(label_len)))
        return ARCH_ENOMEM;
    sp->labels[i][0] = '\0';
    for (k = 0; k < sp->n_sets[i]; ++k) {
        if (k)
            strcat(sp->labels[i], " ");
        strcat(sp->labels[i], sp->sets[i][k]);
    }
    return ARCH_OK;
}

static arch_status spec_from_json(const json_t *root, chain_spec *sp, arch_error *err)
{
    memset(sp, 0, sizeof *sp);
    if (!json_is_object(root))
        return arch_error_set(err, ARCH_EINVAL, "body",
                              "a chain must be a JSON object {\"scene\", \"steps\", \"from\"}");
    const char *name;
    json_t *v;
    json_object_foreach((json_t *)root, name, v)
    {
        if (strcmp(name, "scene") && strcmp(name, "steps") && strcmp(name, "from"))
            return arch_error_set(err, ARCH_EINVAL, name,
                                  "unknown member \"%.80s\"; allowed: scene, steps, from", name);
    }
    const json_t *from = json_object_get(root, "from");
    if (from && !json_is_null(from)) {
        const char *k = json_string_value(from);
        if (!k || !arch_key_form_valid(k))
            return arch_error_set(err, ARCH_EINVAL, "from",
                                  "from must be a result key: 64 lower-case hex digits");
        snprintf(sp->from, sizeof sp->from, "%s", k);
    }
    const json_t *scene = json_object_get(root, "scene");
    if (scene && !json_is_object(scene))
        return arch_error_set(err, ARCH_EINVAL, "scene", "scene must be a scene object");
    if (scene)
        sp->scene = json_deep_copy(scene);
    else if (!sp->from[0])
        sp->scene = json_object();
    if ((scene || !sp->from[0]) && !sp->scene)
        return ARCH_ENOMEM;
    const json_t *steps = json_object_get(root, "steps");
    size_t n = json_array_size(steps);
    if (!json_is_array(steps) || n == 0 || n > CHAIN_MAX_STEPS)
        return arch_error_set(err, ARCH_EINVAL, "steps",
                              "steps must be an array of 1 to %d step objects", CHAIN_MAX_STEPS);
    sp->n_steps = n;
    sp->sets = calloc(n, sizeof *sp->sets);
    sp->n_sets = calloc(n, sizeof *sp->n_sets);
    sp->labels = calloc(n, sizeof *sp->labels);
    if (!sp->sets || !sp->n_sets || !sp->labels)
        return ARCH_ENOMEM;
    for (size_t i = 0; i < n; ++i) {
        arch_status rc = step_from_json(json_array_get(steps, i), i, sp, err);
        if (rc != ARCH_OK)
            return rc;
    }
    return ARCH_OK;
}

/* The canonical chain text: the base scene's canonical text (decoded, so spelling does not
 * matter), each step's sorted overrides, the parent. */
static char *spec_canonical(const chain_spec *sp, const arch_scene *base)
{
    json_t *o = json_object();
    json_t *steps = json_array();
    char *scene = base ? codec_scene_canonical(base) : NULL;
    int bad = !o || !steps || (base && !scene);
    for (size_t i = 0; !bad && i < sp->n_steps; ++i) {
        json_t *st = json_array();
        for (size_t k = 0; st && k < sp->n_sets[i]; ++k)
            bad |= json_array_append_new(st, json_string(sp->sets[i][k])) != 0;
        bad |= !st || json_array_append_new(steps, st) != 0;
    }
    if (!bad) {
        bad |= json_object_set_new(o, "from", sp->from[0] ? json_string(sp->from) : json_null());
        bad |= json_object_set_new(o, "scene", scene ? json_loads(scene, 0, NULL) : json_null());
        bad |= json_object_set(o, "steps", steps);
    }
    char *text = bad ? NULL : codec_dumps(o, 0, 1);
    free(scene);
    json_decref(steps);
    json_decref(o);
    return text;
}

/* The stored canonical text back into a spec (the sets were written as "path=value"). */
static arch_status spec_from_canonical(const char *text, chain_spec *sp, arch_error *err)
{
    json_t *root = json_loads(text, 0, NULL);
    json_t *steps = json_object_get(root, "steps");
    memset(sp, 0, sizeof *sp);
    arch_status rc = root && json_is_array(steps) ? ARCH_OK : ARCH_EINVAL;
    json_t *in = rc == ARCH_OK ? json_pack("{s:O,s:O,s:[]}", "scene",
                                           json_object_get(root, "scene"), "from",
                                           json_object_get(root, "from"), "steps")
                               : NULL;
    json_t *arr = json_object_get(in, "steps");
    for (size_t i = 0; arr && i < json_array_size(steps); ++i) {
        json_t *step = json_object();
        const json_t *sets = json_array_get(steps, i);
        for (size_t k = 0; step && k < json_array_size(sets); ++k) {
            const char *set = json_string_value(json_array_get(sets, k));
            const char *eq = set ? strchr(set, '=') : NULL;
            json_t *val = eq ? json_loads(eq + 1, JSON_DECODE_ANY, NULL) : NULL;
            char path[128];
            snprintf(path, sizeof path, "%.*s", eq ? (int)(eq - set) : 0, set ? set : "");
            if (!val || json_object_set_new(step, path, val) != 0)
                rc = ARCH_EINVAL;
        }
        if (!step || json_array_append_new(arr, step) != 0)
            rc = ARCH_ENOMEM;
    }
    if (json_is_null(json_object_get(in, "scene")))
        json_object_del(in, "scene");
    if (rc == ARCH_OK)
        rc = in ? spec_from_json(in, sp, err) : ARCH_ENOMEM;
    json_decref(in);
    json_decref(root);
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * Steps.
 * ------------------------------------------------------------------------------------------- */
/* The stored result under key as a parent. 0, or -1 with err filled (field "from"). */
static int parent_from_store(store *st, const char *key, codec_parent *p, arch_error *err)
{
    store_result row;
    store_error serr;
    store_status rc = store_result_get(st, key, 0, &row, &serr);
    if (rc != STORE_OK) {
        arch_error_set(err, rc == STORE_ENOTFOUND ? ARCH_EINVAL : ARCH_EINTERNAL, "from",
                       "from: no result with key %s in the cache%s", key,
                       rc == STORE_ENOTFOUND ? "" : " (the store could not be read)");
        return -1;
    }
    arch_status ac = codec_parent_from_stored(row.key, row.scene, row.status, row.final_state, p,
                                              err);
    store_result_fini(&row);
    return ac == ARCH_OK ? 0 : -1;
}

/* Step i's scene (codec_step_scene): a fresh start from the base (i == 0 without a parent) or a
 * continuation of parent, as `archsim chain` makes it. */
static arch_status step_scene(const chain_spec *sp, size_t i, const codec_parent *parent,
                              arch_scene *sc, arch_error *err)
{
    return codec_step_scene(parent, sp->scene, (const char *const *)sp->sets[i], sp->n_sets[i],
                            sc, err);
}

/* Submit the next step of chain id while the one before it is COMPLETE (cached steps follow
 * at once). Stops quietly when another thread got there first or the queue is full. */
static void chain_advance(store *st, size_t queue_max, srv_pool *pool, int64_t id)
{
    chain_spec sp;
    int have_spec = 0;
    for (;;) {
        store_chain c;
        store_error serr;
        if (store_chain_get(st, id, &c, &serr) != STORE_OK)
            break;
        int ready = !c.cancel_requested && c.n_runs < c.n_steps &&
                    (c.n_runs == 0 || c.runs[c.n_runs - 1].state == STORE_JOB_COMPLETE);
        size_t idx = c.n_runs;
        char parent_key[65] = "";
        if (ready && idx > 0)
            snprintf(parent_key, sizeof parent_key, "%s", c.runs[idx - 1].key);
        arch_error err;
        arch_error_clear(&err);
        if (ready && !have_spec) {
            have_spec = spec_from_canonical(c.spec, &sp, &err) == ARCH_OK && sp.n_steps == c.n_steps;
            if (!have_spec)
                fprintf(stderr, "archsimd: chain %lld: its stored spec does not decode\n",
                        (long long)id);
        }
        store_chain_fini(&c);
        if (!ready || !have_spec)
            break;
        if (idx == 0 && sp.from[0])
            snprintf(parent_key, sizeof parent_key, "%s", sp.from);
        codec_parent parent;
        codec_parent_init(&parent);
        arch_scene sc;
        arch_scene_init(&sc);
        int ok = !parent_key[0] || parent_from_store(st, parent_key, &parent, &err) == 0;
        if (ok) {
            arch_scene_fini(&sc);
            ok = step_scene(&sp, idx, parent_key[0] ? &parent : NULL, &sc, &err) == ARCH_OK;
        }
        char key[65], lineage[72];
        char *canonical = ok ? codec_scene_canonical(&sc) : NULL;
        ok = canonical && codec_cache_key(&sc, NULL, key) == ARCH_OK &&
             codec_scene_lineage(&sc, lineage) == ARCH_OK;
        int new_job = 0;
        store_status rc = STORE_EINVAL;
        if (ok)
            rc = store_chain_step_submit(st, id, idx, key, canonical, lineage, sp.labels[idx],
                                         queue_max, &new_job, &serr);
        else
            fprintf(stderr, "archsimd: chain %lld: step %zu cannot be made: %s\n", (long long)id,
                    idx, err.message);
        free(canonical);
        arch_scene_fini(&sc);
        codec_parent_fini(&parent);
        if (rc != STORE_OK)
            break; /* ECONFLICT: advanced elsewhere; EFULL: the next job's end retries */
        if (new_job) {
            srv_pool_notify(pool);
            break; /* the next step waits for this job */
        }
    }
    if (have_spec)
        spec_fini(&sp);
}

static void chains_job_ended(void *user, srv_pool *pool, store *st)
{
    const srv_config *cfg = user;
    int64_t ids[CHAIN_OPEN_SCAN];
    size_t n = 0;
    store_error err;
    if (store_chain_open_ids(st, ids, CHAIN_OPEN_SCAN, &n, &err) != STORE_OK)
        return;
    for (size_t i = 0; i < n; ++i)
        chain_advance(st, cfg->queue_max, pool, ids[i]);
}

/* ---------------------------------------------------------------------------------------------
 * Encoding.
 * ------------------------------------------------------------------------------------------- */
static json_t *step_json(store *st, const store_chain *c, size_t i, const char *from)
{
    const store_study_run *r = &c->runs[i];
    json_t *metrics = json_null();
    if (st && r->result_status) {
        store_result row;
        store_error err;
        if (store_result_get(st, r->key, 0, &row, &err) == STORE_OK) {
            json_decref(metrics);
            metrics = srv_stored_json(row.metrics);
            store_result_fini(&row);
        }
    }
    json_t *o = srv_campaign_run_json(r);
    if (!o) {
        json_decref(metrics);
        return NULL;
    }
    json_object_set_new(o, "index", json_integer((json_int_t)i));
    json_object_set_new(o, "parent", i      ? json_string(c->runs[i - 1].key)
                                     : from ? json_string(from)
                                            : json_null());
    json_object_set_new(o, "metrics", metrics);
    return o;
}

/* A chain as JSON: the summary; with st (detail) also its spec and every submitted step. */
static json_t *chain_json(store *st, const store_chain *c)
{
    char self[64], cancel[80];
    snprintf(self, sizeof self, "/v1/chains/%lld", (long long)c->id);
    snprintf(cancel, sizeof cancel, "/v1/chains/%lld:cancel", (long long)c->id);
    json_t *failed = json_null();
    if (c->failed_step >= 0) {
        const store_study_run *r = &c->runs[c->failed_step];
        json_decref(failed);
        failed = json_pack("{s:I,s:s,s:s,s:s,s:o,s:o}", "index", (json_int_t)c->failed_step,
                           "label", r->label ? r->label : "", "key", r->key, "state",
                           store_job_state_name(r->state), "error_code",
                           r->error_code ? json_string(r->error_code) : json_null(),
                           "result_status",
                           r->result_status ? json_string(r->result_status) : json_null());
    }
    json_t *o = json_pack(
        "{s:I,s:s,s:s,s:b,s:o,s:o,s:{s:I,s:I,s:I},s:o,s:{s:s,s:s}}", "id", (json_int_t)c->id,
        "key", c->key, "state", store_job_state_name(c->state), "cancel_requested",
        c->cancel_requested, "created", srv_time_json(c->created), "finished",
        srv_time_json(c->finished), "progress", "steps_total", (json_int_t)c->n_steps,
        "steps_done", (json_int_t)c->n_done, "steps_submitted", (json_int_t)c->n_runs,
        "failed_step", failed, "links", "self", self, "cancel", cancel);
    if (!o || !st)
        return o;
    json_t *spec = srv_stored_json(c->spec);
    const char *from = json_string_value(json_object_get(spec, "from"));
    json_t *steps = json_array();
    for (size_t i = 0; steps && i < c->n_runs; ++i)
        if (json_array_append_new(steps, step_json(st, c, i, from)) != 0) {
            json_decref(steps);
            steps = NULL;
        }
    if (!steps) {
        json_decref(spec);
        json_decref(o);
        return NULL;
    }
    json_object_set_new(o, "steps", steps);
    json_object_set_new(o, "spec", spec);
    return o;
}

/* ---------------------------------------------------------------------------------------------
 * Submit.
 * ------------------------------------------------------------------------------------------- */
/* Every step's scene decodes, keeps the state's size of the step before (a dry run of the
 * continuation on a zero state) and is within the limits of any submitted scene
 * (srv_scene_check_limits, as POST /v1/jobs). 0, or -1 with a 400 in reply naming steps[i] and
 * the field. */
static int spec_check(store *st, const srv_config *cfg, const chain_spec *sp, arch_scene *base,
                      srv_reply *reply)
{
    arch_scene prev, cur;
    arch_error err;
    arch_error_clear(&err);
    int have_prev = 0, out = 0;
    codec_parent parent;
    codec_parent_init(&parent);
    arch_scene_init(base);
    if (sp->from[0] && parent_from_store(st, sp->from, &parent, &err) != 0) {
        srv_reply_error(reply, err.code == ARCH_EINVAL ? SRV_E_BAD_REQUEST : SRV_E_INTERNAL,
                        "from", "%s", err.message);
        codec_parent_fini(&parent);
        return -1;
    }
    for (size_t i = 0; i < sp->n_steps && out == 0; ++i) {
        arch_status rc;
        if (i == 0) {
            rc = step_scene(sp, 0, sp->from[0] ? &parent : NULL, &cur, &err);
        } else {
            /* The parent's state is not known yet: the previous step's scene with a zero state
             * of its size stands in (only the sizes are compared). */
            codec_parent dry;
            codec_parent_init(&dry);
            arch_scene_fini(&dry.sc);
            rc = arch_scene_copy(&dry.sc, &prev);
            dry.n = arch_scene_n_state(&prev);
            dry.z = rc == ARCH_OK ? calloc(dry.n, sizeof *dry.z) : NULL;
            snprintf(dry.status, sizeof dry.status, "ok");
            memset(dry.key, '0', 64);
            rc = dry.z ? step_scene(sp, i, &dry, &cur, &err) : ARCH_ENOMEM;
            codec_parent_fini(&dry);
        }
        if (rc != ARCH_OK) {
            char field[200];
            if (strcmp(err.field, "from") == 0)
                snprintf(field, sizeof field, "from");
            else
                snprintf(field, sizeof field, "steps[%zu]%s%s", i, err.field[0] ? "." : "",
                         err.field);
            if (rc == ARCH_ENOMEM)
                srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory checking the chain");
            else
                srv_reply_error(reply, SRV_E_BAD_REQUEST, field, "step %zu (%s): %s", i,
                                sp->labels[i], err.message);
            out = -1;
            break;
        }
        char prefix[48];
        snprintf(prefix, sizeof prefix, "steps[%zu].", i);
        if (srv_scene_check_limits(&cur, cfg, prefix, reply) != 0) {
            arch_scene_fini(&cur);
            out = -1;
            break;
        }
        if (i == 0)
            arch_scene_copy(base, &cur);
        if (have_prev)
            arch_scene_fini(&prev);
        prev = cur;
        have_prev = 1;
    }
    if (have_prev)
        arch_scene_fini(&prev);
    codec_parent_fini(&parent);
    return out;
}

static void chain_submit(const srv_request *req, srv_reply *reply)
{
    srv_ctx *ctx = req->ctx;
    json_t *root = srv_campaign_body(req, "chain", reply);
    if (!root)
        return;
    arch_error aerr;
    arch_error_clear(&aerr);
    chain_spec sp;
    arch_status ac = spec_from_json(root, &sp, &aerr);
    json_decref(root);
    if (ac != ARCH_OK) {
        if (ac == ARCH_ENOMEM)
            srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory decoding the chain");
        else
            srv_reply_error(reply, SRV_E_BAD_REQUEST, aerr.field, "%s", aerr.message);
        spec_fini(&sp);
        return;
    }
    store *st = srv_dbpool_borrow(ctx->db);
    arch_scene base;
    char *canonical = NULL;
    if (spec_check(st, ctx->cfg, &sp, &base, reply) != 0)
        goto done;
    /* Without a scene of its own the chain is defined by its parent and steps alone. */
    canonical = spec_canonical(&sp, sp.scene ? &base : NULL);
    char key[65], head[64];
    snprintf(head, sizeof head, CHAIN_KEY_PREFIX "%d\n", arch_model_version());
    if (!canonical) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory encoding the chain");
        goto done;
    }
    codec_sha256_hex(head, canonical, key);
    store_chain c;
    store_study_outcome outcome = STORE_STUDY_CREATED;
    store_error err;
    store_status rc = store_chain_submit(st, key, canonical, sp.n_steps, &outcome, &c, &err);
    if (rc != STORE_OK) {
        srv_reply_store_error(reply, &err);
        goto done;
    }
    int64_t id = c.id;
    int existing = outcome == STORE_STUDY_EXISTING;
    store_chain_fini(&c);
    chain_advance(st, ctx->cfg->queue_max, ctx->pool, id);
    /* Read it back after the advance: the steps the cache holds are in already. */
    if ((rc = store_chain_get(st, id, &c, &err)) != STORE_OK) {
        srv_reply_store_error(reply, &err);
        goto done;
    }
    int complete = c.state == STORE_JOB_COMPLETE;
    json_t *o = chain_json(st, &c);
    if (o) {
        json_object_set_new(o, "cached", json_boolean(complete && c.n_done == c.n_steps));
        json_object_set_new(o, "deduplicated", json_boolean(existing && !complete));
    }
    srv_reply_obj(reply, complete ? 200 : 202, o);
    store_chain_fini(&c);
done:
    arch_scene_fini(&base);
    srv_dbpool_return(ctx->db, st);
    free(canonical);
    spec_fini(&sp);
}

/* ---------------------------------------------------------------------------------------------
 * Get, list, cancel.
 * ------------------------------------------------------------------------------------------- */
static void chain_get(const srv_request *req, srv_reply *reply, int64_t id, const char *file)
{
    (void)file; /* a chain has no files */
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(req->ctx->db);
    chain_advance(st, req->ctx->cfg->queue_max, req->ctx->pool, id);
    store_chain c;
    store_error err;
    store_status rc = store_chain_get(st, id, &c, &err);
    if (rc != STORE_OK)
        srv_reply_lookup_error(reply, rc, &err, "chain", id);
    else
        srv_reply_obj(reply, 200, chain_json(st, &c));
    if (rc == STORE_OK)
        store_chain_fini(&c);
    srv_dbpool_return(req->ctx->db, st);
}

static void chain_cancel(const srv_request *req, srv_reply *reply, int64_t id)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_chain c;
    store_error err;
    store_status rc = store_chain_cancel(st, id, &c, &err);
    if (rc != STORE_OK) {
        srv_dbpool_return(req->ctx->db, st);
        srv_reply_lookup_error(reply, rc, &err, "chain", id);
        return;
    }
    unsigned status = srv_campaign_stop_running(req->ctx, c.runs, c.n_runs); /* the last step */
    srv_reply_obj(reply, status, chain_json(st, &c));
    srv_dbpool_return(req->ctx->db, st);
    store_chain_fini(&c);
}

static int append_chain(void *user, const store_chain *c)
{
    return json_array_append_new(user, chain_json(NULL, c)) != 0;
}

static store_status list_chains(store *st, int64_t after, size_t limit, json_t *arr, size_t *n,
                                store_error *err)
{
    return store_chain_list(st, after, limit, append_chain, arr, n, err);
}

/* ---------------------------------------------------------------------------------------------
 * The kind (routed by kinds.c).
 * ------------------------------------------------------------------------------------------- */
const srv_campaign_kind srv_kind_chains = {
    .name = "chains",
    .what = "chain",
    .files = NULL,
    .submit = chain_submit,
    .list = list_chains,
    .get = chain_get,
    .cancel = chain_cancel,
    .job_ended = chains_job_ended,
};
