/*
 * test_store.c — unit tests of src/store: schema and migrations (a version 1 file migrated to
 * the current version keeps its jobs and gains the study, chain and campaign tables; a version 4
 * file keeps its study and gains the campaign tables; a version 5 file keeps its sweep and gains
 * the planned campaigns' columns; a version 6 file gets the lineage its run.initial "user" keys
 * were made from), the job life cycle (the start-up requeue, also sparing a kept
 * list of jobs whose run outlived the process),
 * the transactional
 * finish, cache rules, merge (crafted rows refused with their key named, nothing half-merged;
 * a relabelled row refused whatever its model version, rows of other versions never a hit;
 * file names with '?', '%', '#'), maintenance, studies (submit with cached, shared and new runs,
 * derived states, finalise, reopen, cancel, list, a full queue), chains (steps only in order
 * and only after a COMPLETE one, a cached step without a job, the failed step, cancel, reopen),
 * campaigns (all runs or none against the queue bound, progress counts, cancel sparing a job
 * another open campaign or study shares, reopen, lists by kind), planned campaigns (fits:
 * created without runs, advanced a round at a time with the plan, a stale revision refused, a
 * round over the queue bound writing nothing, ready and open lists, cancel, the final state),
 * and many threads each with its
 * own connection (claims never doubled, concurrent identical submits never duplicated).
 * Every error class of store_status is provoked on purpose at least once (not found, conflict,
 * queue full, invalid, busy — also from a step inside the row loop —, schema, sql) except
 * STORE_ENOMEM, which would need allocation fault injection the store does not have; not every
 * function's every error path is reached.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <sqlite3.h>

#include "check.h"
#include "codec.h"
#include "store.h"
#include "store_codec.h"
#include "tiny_run.h"

static char tmpdir[256];

static void path_in_tmp(char *out, size_t cap, const char *name)
{
    snprintf(out, cap, "%s/%s", tmpdir, name);
}

/* Open without CHECK (for worker threads: the check counters are not thread-safe). The threads
 * contend for the write lock in tight loops; a busy timeout of a minute, not the default 5 s,
 * so that one starved under TSan on a loaded machine waits instead of failing EBUSY (what is
 * checked is that each job is claimed once, not how long a lock is waited for). */
static store *open_db_quiet(const char *name)
{
    char path[512];
    path_in_tmp(path, sizeof path, name);
    store_config cfg = {.path = path, .busy_timeout_ms = 60000};
    store *st = NULL;
    store_error err;
    return store_open(&cfg, &st, &err) == STORE_OK ? st : NULL;
}

static store *open_db(const char *name)
{
    char path[512];
    path_in_tmp(path, sizeof path, name);
    store_config cfg = {.path = path};
    store *st = NULL;
    store_error err;
    store_status rc = store_open(&cfg, &st, &err);
    if (rc != STORE_OK)
        fprintf(stderr, "open %s: %s\n", path, err.message);
    CHECK_INT_EQ(rc, STORE_OK);
    return st;
}

/* A deterministic 64-hex key from a number. */
static void make_key(char out[65], unsigned n)
{
    for (int i = 0; i < 64; ++i)
        out[i] = "0123456789abcdef"[(n * 2654435761u >> (i % 28)) % 16 ^ (unsigned)(i % 16)];
    snprintf(out + 56, 9, "%08x", n);
}

static store_result sample_result(const char *key, const char *status, double S)
{
    static unsigned char blob[] = "{\"t\":[0,0.25],\"x0\":[0,0.001]}";
    store_result r;
    memset(&r, 0, sizeof r);
    snprintf(r.key, sizeof r.key, "%s", key);
    r.scene = (char *)"{\"params\":{\"S\":14.385}}";
    r.model_version = arch_model_version(); /* a hit only at the current version */
    r.lineage = (char *)"parabola";
    r.status = (char *)status;
    r.S = S;
    r.rho = 2.385;
    r.M = 0.0417;
    r.kappa_c = 7.25;
    r.metrics = (char *)"{\"period\":1.733}";
    r.cost = (char *)"{\"steps\":1284}";
    r.waveform_format = (char *)STORE_WAVEFORM_JSON;
    r.waveform = blob;
    r.waveform_len = sizeof blob - 1;
    return r;
}

/* A row the codec decodes: a real tiny run (Q = 20, head 2:4, 0.2 tau_d), built once by
 * store_result_build; copies share its strings. valid_result(n, ...) is that row recorded as of
 * model version current + 1 + n, under its true key at that version (codec_cache_key_text), so
 * that distinct n give distinct keys of one scene, as merge requires of every row. */
static store_result valid_tmpl;

/* Run scene_text and build its row (keyed by codec_cache_key) with the lineage given, or the
 * derived one when lineage is NULL; the derived lineage into derived (may be NULL). */
static void run_row(const char *scene_text, const char *lineage, store_result *row,
                    char derived[72])
{
    arch_scene sc;
    arch_result res;
    tiny_run(scene_text, &sc, &res);
    char *canonical = codec_scene_canonical(&sc);
    char k[65], own[72];
    CHECK_INT_EQ(codec_cache_key(&sc, NULL, k), ARCH_OK);
    CHECK_INT_EQ(codec_scene_lineage(&sc, own), ARCH_OK);
    CHECK_INT_EQ(store_result_build(k, canonical, lineage ? lineage : own, &sc, &res, row),
                 ARCH_OK);
    if (derived)
        snprintf(derived, 72, "%s", own);
    free(canonical);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
}

static store_result valid_result(unsigned n, const char *status)
{
    if (!valid_tmpl.scene)
        run_row("{\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},"
                "\"run\":{\"t_end\":0.2,\"output_dt\":0.1}}",
                NULL, &valid_tmpl, NULL);
    store_result r = valid_tmpl;
    r.status = (char *)status;
    if (strcmp(status, "ok") != 0) { /* a failure carries its error, code = status */
        static char errors[8][160];
        static unsigned next;
        char *e = errors[next++ % 8];
        snprintf(e, sizeof errors[0],
                 "{\"code\":\"%s\",\"message\":\"failed\",\"field\":\"\",\"t\":0.1,"
                 "\"foreign\":0}",
                 status);
        r.error = e;
    }
    r.model_version = arch_model_version() + 1 + (int)n;
    CHECK_INT_EQ(codec_cache_key_text(r.model_version, r.lineage, r.scene, r.key), ARCH_OK);
    return r;
}

static void test_vocabulary(void)
{
    CHECK_STR_EQ(store_status_name(STORE_EFULL), "queue_full");
    CHECK_STR_EQ(store_strerror(STORE_OK), "success");
    CHECK_STR_EQ(store_status_name((store_status)99), "unknown");
    CHECK_STR_EQ(store_job_state_name(STORE_JOB_NUMERICAL_ERROR), "NUMERICAL_ERROR");
    CHECK_STR_EQ(store_job_state_name((store_job_state)-1), "UNKNOWN");
    store_job_state s;
    CHECK_INT_EQ(store_job_state_parse("CANCELED", &s), 0);
    CHECK_INT_EQ(s, STORE_JOB_CANCELED);
    CHECK_INT_EQ(store_job_state_parse("canceled", &s), -1);
    CHECK_INT_EQ(store_job_state_parse(NULL, &s), -1);
    CHECK(store_job_state_is_terminal(STORE_JOB_SYSTEM_ERROR));
    CHECK(!store_job_state_is_terminal(STORE_JOB_RUNNING));
}

static void test_open_errors(void)
{
    store *st = (store *)0x1;
    store_error err;
    CHECK_INT_EQ(store_open(NULL, &st, &err), STORE_EINVAL);
    CHECK(st == NULL);
    store_config cfg = {.path = ""};
    CHECK_INT_EQ(store_open(&cfg, &st, &err), STORE_EINVAL);

    /* Not a database. */
    char path[512];
    path_in_tmp(path, sizeof path, "garbage.db");
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    for (int i = 0; f && i < 512; ++i)
        fputc("not sqlite "[i % 11], f);
    if (f)
        fclose(f);
    cfg.path = path;
    CHECK_INT_EQ(store_open(&cfg, &st, &err), STORE_ESCHEMA);
    CHECK(st == NULL);

    /* A newer schema is refused, never rewritten. */
    st = open_db("newer.db");
    store_close(st);
    path_in_tmp(path, sizeof path, "newer.db");
    char cmd[700];
    snprintf(cmd, sizeof cmd, "sqlite3 '%s' 'PRAGMA user_version = 97'", path);
    if (system(cmd) == 0) {
        cfg.path = path;
        CHECK_INT_EQ(store_open(&cfg, &st, &err), STORE_ESCHEMA);
        CHECK(strstr(err.message, "97") != NULL);
    } else {
        fprintf(stderr, "note: sqlite3 CLI absent, newer-schema case skipped\n");
    }

    /* Read-only open of a missing file. */
    path_in_tmp(path, sizeof path, "absent.db");
    cfg.path = path;
    cfg.read_only = 1;
    CHECK(store_open(&cfg, &st, &err) != STORE_OK);
    store_close(NULL); /* accepts NULL */
}

static void test_reopen_keeps_data(void)
{
    char key[65];
    make_key(key, 11);
    store *st = open_db("reopen.db");
    store_job job;
    store_submit_outcome oc;
    store_error err;
    CHECK_INT_EQ(store_job_submit(st, key, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_SUBMIT_CREATED);
    int64_t id = job.id;
    store_job_fini(&job);
    store_close(st);
    st = open_db("reopen.db");
    CHECK_INT_EQ(store_job_get(st, id, &job, &err), STORE_OK);
    CHECK_STR_EQ(job.key, key);
    CHECK_INT_EQ(job.state, STORE_JOB_QUEUED);
    store_job_fini(&job);
    store_stats stats;
    CHECK_INT_EQ(store_get_stats(st, &stats, &err), STORE_OK);
    CHECK_INT_EQ(stats.schema_version, STORE_SCHEMA_VERSION);
    CHECK_INT_EQ(stats.jobs[STORE_JOB_QUEUED], 1);
    CHECK(stats.file_bytes > 0);
    store_close(st);
}

static void test_job_lifecycle(void)
{
    store *st = open_db("life.db");
    store_error err;
    store_job job, job2;
    store_submit_outcome oc;
    char k1[65], k2[65], k3[65];
    make_key(k1, 1);
    make_key(k2, 2);
    make_key(k3, 3);

    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_ENOTFOUND);
    CHECK_INT_EQ(store_job_submit(st, "ABC", "{}", "parabola", 0, &oc, &job, &err), STORE_EINVAL);
    CHECK_INT_EQ(store_job_submit(st, k1, "{\"a\":1}", "parabola", 2, &oc, &job, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_SUBMIT_CREATED);
    CHECK_INT_EQ(job.state, STORE_JOB_QUEUED);
    CHECK_STR_EQ(job.scene, "{\"a\":1}");
    CHECK(job.created > 0);
    CHECK_INT_EQ(job.started, 0);
    int64_t id1 = job.id;
    store_job_fini(&job);

    /* The same key again: the same job. */
    CHECK_INT_EQ(store_job_submit(st, k1, "{\"a\":1}", "parabola", 2, &oc, &job, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_SUBMIT_DUPLICATE);
    CHECK_INT_EQ(job.id, id1);
    store_job_fini(&job);

    CHECK_INT_EQ(store_job_submit(st, k2, "{\"a\":2}", "parabola", 2, &oc, &job, &err), STORE_OK);
    int64_t id2 = job.id;
    store_job_fini(&job);
    /* Queue bound: two QUEUED, a third new key is refused; a duplicate still answered. */
    CHECK_INT_EQ(store_job_submit(st, k3, "{\"a\":3}", "parabola", 2, &oc, &job, &err),
                 STORE_EFULL);
    CHECK_STR_EQ(store_status_name(err.code), "queue_full");
    CHECK_INT_EQ(store_job_submit(st, k2, "{\"a\":2}", "parabola", 2, &oc, &job, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_SUBMIT_DUPLICATE);
    store_job_fini(&job);

    /* Claim takes the oldest. */
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.id, id1);
    CHECK_INT_EQ(job.state, STORE_JOB_RUNNING);
    CHECK_INT_EQ(job.attempts, 1);
    CHECK(job.started >= job.created);
    store_job_fini(&job);

    /* Progress, cancel flag. */
    int cancel = -1;
    CHECK_INT_EQ(store_job_progress(st, id1, "{\"t\":0.125}", &cancel, &err), STORE_OK);
    CHECK_INT_EQ(cancel, 0);
    CHECK_INT_EQ(store_job_progress(st, id2, "{\"t\":0.125}", &cancel, &err), STORE_ENOTFOUND);
    CHECK_INT_EQ(store_job_cancel(st, id1, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_RUNNING);
    CHECK_INT_EQ(job.cancel_requested, 1);
    CHECK_STR_EQ(job.progress, "{\"t\":0.125}");
    store_job_fini(&job);
    CHECK_INT_EQ(store_job_progress(st, id1, "{\"t\":0.25}", &cancel, &err), STORE_OK);
    CHECK_INT_EQ(cancel, 1);
    CHECK_INT_EQ(store_job_finish(st, id1, STORE_JOB_CANCELED, NULL, "canceled",
                                  "canceled by request", NULL, &err),
                 STORE_OK);
    CHECK_INT_EQ(store_job_cancel(st, id1, &job, &err), STORE_ECONFLICT);
    CHECK(strstr(err.message, "CANCELED") != NULL);
    CHECK_INT_EQ(store_job_cancel(st, 987654, &job, &err), STORE_ENOTFOUND);
    CHECK_INT_EQ(store_job_get(st, 987654, &job, &err), STORE_ENOTFOUND);

    /* Cancel while queued: at once. */
    CHECK_INT_EQ(store_job_cancel(st, id2, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_CANCELED);
    CHECK(job.finished > 0);
    CHECK_STR_EQ(job.error_code, "canceled");
    store_job_fini(&job);

    /* A canceled key may be submitted again (a new job). */
    CHECK_INT_EQ(store_job_submit(st, k1, "{\"a\":1}", "parabola", 0, &oc, &job, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_SUBMIT_CREATED);
    CHECK(job.id != id1);
    int64_t id3 = job.id;
    store_job_fini(&job);

    /* Finish with a result: one transaction, then a cache hit. */
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.id, id3);
    store_job_fini(&job);
    store_result r = sample_result(k1, "ok", 14.385);
    CHECK_INT_EQ(store_job_finish(st, id3, STORE_JOB_RUNNING, &r, NULL, NULL, NULL, &err),
                 STORE_EINVAL);
    CHECK_INT_EQ(store_job_finish(st, id3, STORE_JOB_COMPLETE, &r, NULL, NULL, NULL, &err),
                 STORE_OK);
    CHECK_INT_EQ(store_job_finish(st, id3, STORE_JOB_COMPLETE, &r, NULL, NULL, NULL, &err),
                 STORE_ENOTFOUND);
    CHECK_INT_EQ(store_job_get(st, id3, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_COMPLETE);
    CHECK(job.finished >= job.started);
    store_job_fini(&job);
    CHECK_INT_EQ(store_job_submit(st, k1, "{\"a\":1}", "parabola", 0, &oc, &job2, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_SUBMIT_CACHED);

    store_result got;
    CHECK_INT_EQ(store_result_get(st, k1, 0, &got, &err), STORE_OK);
    CHECK(got.waveform == NULL);
    CHECK_STR_EQ(got.status, "ok");
    CHECK_STR_EQ(got.metrics, "{\"period\":1.733}");
    CHECK_NEAR(got.rho, 2.385, 0);
    CHECK_INT_EQ(got.model_version, arch_model_version());
    store_result_fini(&got);
    CHECK_INT_EQ(store_result_get(st, k1, 1, &got, &err), STORE_OK);
    CHECK_INT_EQ(got.waveform_len, r.waveform_len);
    CHECK(got.waveform && memcmp(got.waveform, r.waveform, r.waveform_len) == 0);
    store_result_fini(&got);
    store_result_fini(&got); /* twice is fine */
    CHECK_INT_EQ(store_result_get(st, k3, 0, &got, &err), STORE_ENOTFOUND);

    /* Failure with a partial result: stored, but not a cache hit; an ok row is never
     * replaced by a failed one. */
    CHECK_INT_EQ(store_job_submit(st, k2, "{\"a\":2}", "parabola", 0, &oc, &job, &err), STORE_OK);
    store_job_fini(&job);
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    int64_t id4 = job.id;
    store_job_fini(&job);
    store_result bad = sample_result(k2, "cvode", 14.385);
    CHECK_INT_EQ(store_job_finish(st, id4, STORE_JOB_NUMERICAL_ERROR, &bad, "cvode",
                                  "CVODE integrator failure", NULL, &err),
                 STORE_OK);
    CHECK_INT_EQ(store_job_submit(st, k2, "{\"a\":2}", "parabola", 0, &oc, &job, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_SUBMIT_CREATED);
    store_job_fini(&job);
    store_result bad1 = sample_result(k1, "cvode", 1.0);
    CHECK_INT_EQ(store_result_put(st, &bad1, &err), STORE_OK);
    CHECK_INT_EQ(store_result_get(st, k1, 0, &got, &err), STORE_OK);
    CHECK_STR_EQ(got.status, "ok");
    store_result_fini(&got);
    store_result invalid = sample_result("short", "ok", 1.0);
    CHECK_INT_EQ(store_result_put(st, &invalid, &err), STORE_EINVAL);

    /* A failed finish rolls back: the result is not written either. */
    char k9[65];
    make_key(k9, 9);
    store_result orphan = sample_result(k9, "ok", 1.0);
    CHECK_INT_EQ(store_job_finish(st, 555555, STORE_JOB_COMPLETE, &orphan, NULL, NULL, NULL, &err),
                 STORE_ENOTFOUND);
    CHECK_INT_EQ(store_result_get(st, k9, 0, &got, &err), STORE_ENOTFOUND);

    /* Put back in the queue (shutdown path). */
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    int64_t id5 = job.id;
    store_job_fini(&job);
    CHECK_INT_EQ(store_job_finish(st, id5, STORE_JOB_QUEUED, NULL, NULL, NULL, NULL, &err),
                 STORE_OK);
    CHECK_INT_EQ(store_job_get(st, id5, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_QUEUED);
    store_job_fini(&job);
    store_close(st);
}

static void test_requeue(void)
{
    store *st = open_db("requeue.db");
    store_error err;
    store_job job;
    store_submit_outcome oc;
    int64_t ids[3];
    for (unsigned i = 0; i < 3; ++i) {
        char k[65];
        make_key(k, 100 + i);
        CHECK_INT_EQ(store_job_submit(st, k, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
        ids[i] = job.id;
        store_job_fini(&job);
    }
    for (int i = 0; i < 2; ++i) {
        CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
        store_job_fini(&job);
    }
    CHECK_INT_EQ(store_job_cancel(st, ids[1], NULL, &err), STORE_OK); /* running, flagged */
    size_t n = 99, failed = 99;
    CHECK_INT_EQ(store_job_requeue_running(st, 3, &n, &failed, &err), STORE_OK);
    CHECK_INT_EQ(n, 1);
    CHECK_INT_EQ(failed, 0);
    CHECK_INT_EQ(store_job_get(st, ids[0], &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_QUEUED);
    store_job_fini(&job);
    CHECK_INT_EQ(store_job_get(st, ids[1], &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_CANCELED);
    store_job_fini(&job);
    /* The requeued job is claimed again before the never-started one. */
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.id, ids[0]);
    CHECK_INT_EQ(job.attempts, 2);
    store_job_fini(&job);
    store_close(st);
}

/* requeue_running_except: the kept RUNNING jobs (adopted Slurm tasks) stay RUNNING with their
 * attempts, flagged or not, exhausted or not; the others are requeued, canceled or failed. */
static void test_requeue_except(void)
{
    store *st = open_db("requeue_except.db");
    store_error err;
    store_job job;
    store_submit_outcome oc;
    int64_t ids[4];
    for (unsigned i = 0; i < 4; ++i) {
        char k[65];
        make_key(k, 150 + i);
        CHECK_INT_EQ(store_job_submit(st, k, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
        ids[i] = job.id;
        store_job_fini(&job);
        CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
        store_job_fini(&job);
    }
    CHECK_INT_EQ(store_job_cancel(st, ids[1], NULL, &err), STORE_OK); /* kept, flagged */
    CHECK_INT_EQ(store_job_cancel(st, ids[3], NULL, &err), STORE_OK); /* not kept, flagged */
    const int64_t keep[] = {ids[0], ids[1]};
    size_t n = 99, failed = 99;
    /* max_attempts 1: every job has been claimed once, so only the kept ones escape failing. */
    CHECK_INT_EQ(store_job_requeue_running_except(st, 1, keep, 2, &n, &failed, &err), STORE_OK);
    CHECK_INT_EQ(n, 0);
    CHECK_INT_EQ(failed, 1);
    const store_job_state want[] = {STORE_JOB_RUNNING, STORE_JOB_RUNNING, STORE_JOB_SYSTEM_ERROR,
                                    STORE_JOB_CANCELED};
    for (unsigned i = 0; i < 4; ++i) {
        CHECK_INT_EQ(store_job_get(st, ids[i], &job, &err), STORE_OK);
        CHECK_INT_EQ(job.state, want[i]);
        CHECK_INT_EQ(job.attempts, 1);
        store_job_fini(&job);
    }
    /* Without the keep list the kept ones go as well (the flagged one CANCELED). */
    CHECK_INT_EQ(store_job_requeue_running_except(st, 0, NULL, 0, &n, &failed, &err), STORE_OK);
    CHECK_INT_EQ(n, 1);
    CHECK_INT_EQ(store_job_get(st, ids[1], &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_CANCELED);
    store_job_fini(&job);
    CHECK_INT_EQ(store_job_requeue_running_except(st, 0, NULL, 2, &n, &failed, &err), STORE_EINVAL);
    store_close(st);
}

typedef struct {
    int64_t ids[64];
    size_t n;
} id_list;

static int collect_job(void *user, const store_job *job)
{
    id_list *l = user;
    if (l->n < 64)
        l->ids[l->n++] = job->id;
    return 0;
}

static int collect_result(void *user, const store_result *res)
{
    id_list *l = user;
    if (l->n < 64)
        l->ids[l->n++] = (int64_t)res->key[63];
    return 0;
}

static int stop_at_once(void *user, const store_job *job)
{
    (void)user;
    (void)job;
    return 1;
}

/* A job found RUNNING at start-up max_attempts times ends SYSTEM_ERROR ("attempts", the count
 * in its message) instead of being requeued again; below the limit it is requeued. */
static void test_attempt_limit(void)
{
    store *st = open_db("attempts.db");
    store_error err;
    store_job job;
    store_submit_outcome oc;
    char k[65];
    make_key(k, 300);
    CHECK_INT_EQ(store_job_submit(st, k, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
    int64_t id = job.id;
    store_job_fini(&job);
    size_t n = 0, failed = 0;
    for (int attempt = 1; attempt <= 3; ++attempt) { /* three deaths under the job */
        CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
        CHECK_INT_EQ(job.attempts, attempt);
        store_job_fini(&job);
        CHECK_INT_EQ(store_job_requeue_running(st, 3, &n, &failed, &err), STORE_OK);
        CHECK_INT_EQ(n, attempt < 3 ? 1 : 0);
        CHECK_INT_EQ(failed, attempt < 3 ? 0 : 1);
    }
    CHECK_INT_EQ(store_job_get(st, id, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_SYSTEM_ERROR);
    CHECK_STR_EQ(job.error_code, "attempts");
    CHECK(job.error_message && strstr(job.error_message, "died 3 times") != NULL);
    CHECK(job.finished > 0);
    store_job_fini(&job);
    /* 0 = no limit. */
    make_key(k, 301);
    CHECK_INT_EQ(store_job_submit(st, k, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
    store_job_fini(&job);
    for (int attempt = 1; attempt <= 5; ++attempt) {
        CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
        store_job_fini(&job);
        CHECK_INT_EQ(store_job_requeue_running(st, 0, &n, &failed, &err), STORE_OK);
        CHECK_INT_EQ(n, 1);
        CHECK_INT_EQ(failed, 0);
    }
    CHECK_INT_EQ(store_job_requeue_running(st, -1, &n, &failed, &err), STORE_EINVAL);
    /* The kept queue length follows every transition: one QUEUED (the unlimited job) now; claim,
     * cancel and a new submit move it. */
    size_t queued = 99;
    CHECK_INT_EQ(store_queue_length(st, &queued, &err), STORE_OK);
    CHECK_INT_EQ(queued, 1);
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    int64_t running = job.id;
    store_job_fini(&job);
    CHECK_INT_EQ(store_queue_length(st, &queued, &err), STORE_OK);
    CHECK_INT_EQ(queued, 0);
    make_key(k, 302);
    CHECK_INT_EQ(store_job_submit(st, k, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
    int64_t fresh = job.id;
    store_job_fini(&job);
    CHECK_INT_EQ(store_job_finish(st, running, STORE_JOB_QUEUED, NULL, NULL, NULL, NULL, &err),
                 STORE_OK);
    CHECK_INT_EQ(store_queue_length(st, &queued, &err), STORE_OK);
    CHECK_INT_EQ(queued, 2);
    CHECK_INT_EQ(store_job_cancel(st, fresh, NULL, &err), STORE_OK);
    CHECK_INT_EQ(store_queue_length(st, &queued, &err), STORE_OK);
    CHECK_INT_EQ(queued, 1);
    store_close(st);
}

/* The owner lock: a second taker is refused (EBUSY) whatever path names the file; a reader opens
 * the database beside it; closing the lock lets the next owner in. */
static void test_owner_lock(void)
{
    char path[320], alias[340];
    path_in_tmp(path, sizeof path, "owner.db");
    snprintf(alias, sizeof alias, "%s/./owner.db", tmpdir);
    store_error err;
    int fd = -1, fd2 = -1;
    CHECK_INT_EQ(store_owner_lock(path, &fd, &err), STORE_OK);
    CHECK(fd >= 0);
    /* flock locks belong to the open file description: a second open in this process conflicts
     * just as another process's would. */
    CHECK_INT_EQ(store_owner_lock(alias, &fd2, &err), STORE_EBUSY);
    CHECK(strstr(err.message, "another archsimd") != NULL);
    CHECK_INT_EQ(fd2, -1);
    store *st = open_db("owner.db"); /* the empty file the lock created is a fresh database */
    CHECK(st != NULL);
    store_close(st);
    store_owner_unlock(fd);
    CHECK_INT_EQ(store_owner_lock(alias, &fd2, &err), STORE_OK);
    store_owner_unlock(fd2);
    CHECK_INT_EQ(store_owner_lock("/nonexistent-dir/x.db", &fd, &err), STORE_EIO);
}

static void test_lists(void)
{
    store *st = open_db("lists.db");
    store_error err;
    store_job job;
    store_submit_outcome oc;
    for (unsigned i = 0; i < 7; ++i) {
        char k[65];
        make_key(k, 200 + i);
        CHECK_INT_EQ(store_job_submit(st, k, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
        store_job_fini(&job);
    }
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    store_job_fini(&job);
    id_list l = {0};
    size_t seen = 0;
    CHECK_INT_EQ(store_job_list(st, -1, 0, 3, collect_job, &l, &seen, &err), STORE_OK);
    CHECK_INT_EQ(seen, 3);
    CHECK(l.ids[0] < l.ids[1] && l.ids[1] < l.ids[2]);
    int64_t cursor = l.ids[2];
    l.n = 0;
    CHECK_INT_EQ(store_job_list(st, -1, cursor, 100, collect_job, &l, &seen, &err), STORE_OK);
    CHECK_INT_EQ(seen, 4);
    CHECK(l.ids[0] > cursor);
    l.n = 0;
    CHECK_INT_EQ(store_job_list(st, STORE_JOB_RUNNING, 0, 100, collect_job, &l, &seen, &err),
                 STORE_OK);
    CHECK_INT_EQ(seen, 1);
    CHECK_INT_EQ(store_job_list(st, STORE_JOB_QUEUED, 0, 100, collect_job, &l, &seen, &err),
                 STORE_OK);
    CHECK_INT_EQ(seen, 6);
    CHECK_INT_EQ(store_job_list(st, -1, 0, 100, stop_at_once, NULL, &seen, &err), STORE_OK);
    CHECK_INT_EQ(seen, 1);
    CHECK_INT_EQ(store_job_list(st, -1, 0, 0, collect_job, &l, &seen, &err), STORE_EINVAL);
    CHECK_INT_EQ(store_job_list(st, 17, 0, 5, collect_job, &l, &seen, &err), STORE_EINVAL);

    double S[] = {14.385, 14.385, 16.2};
    for (unsigned i = 0; i < 3; ++i) {
        char k[65];
        make_key(k, 300 + i);
        store_result r = sample_result(k, "ok", S[i]);
        CHECK_INT_EQ(store_result_put(st, &r, &err), STORE_OK);
    }
    store_result_query q = {.limit = 50};
    l.n = 0;
    CHECK_INT_EQ(store_result_list(st, &q, collect_result, &l, &seen, &err), STORE_OK);
    CHECK_INT_EQ(seen, 3);
    q.has_S = 1;
    q.S = 14.385;
    CHECK_INT_EQ(store_result_list(st, &q, collect_result, &l, &seen, &err), STORE_OK);
    CHECK_INT_EQ(seen, 2);
    q.has_rho = 1;
    q.rho = 2.5;
    CHECK_INT_EQ(store_result_list(st, &q, collect_result, &l, &seen, &err), STORE_OK);
    CHECK_INT_EQ(seen, 0);
    q.limit = 0;
    CHECK_INT_EQ(store_result_list(st, &q, collect_result, &l, &seen, &err), STORE_EINVAL);
    store_close(st);
}

static void test_merge_and_maintenance(void)
{
    store *a = open_db("merge_a.db");
    store *b = open_db("merge_b.db");
    store_error err;
    char k[4][65];
    for (unsigned i = 0; i < 4; ++i)
        snprintf(k[i], sizeof k[i], "%s", valid_result(i, "ok").key);
    /* a: k0 ok, k1 failed.  b: k1 ok, k2 ok, k0 failed (must not replace a's ok). */
    store_result r;
    r = valid_result(0, "ok");
    CHECK_INT_EQ(store_result_put(a, &r, &err), STORE_OK);
    r = valid_result(1, "cvode");
    CHECK_INT_EQ(store_result_put(a, &r, &err), STORE_OK);
    r = valid_result(1, "ok");
    CHECK_INT_EQ(store_result_put(b, &r, &err), STORE_OK);
    r = valid_result(2, "ok");
    CHECK_INT_EQ(store_result_put(b, &r, &err), STORE_OK);
    r = valid_result(0, "nonfinite");
    CHECK_INT_EQ(store_result_put(b, &r, &err), STORE_OK);
    store_close(b);

    char pb[512];
    path_in_tmp(pb, sizeof pb, "merge_b.db");
    store_merge_stats ms;
    CHECK_INT_EQ(store_merge(a, pb, &ms, &err), STORE_OK);
    CHECK_INT_EQ(ms.inserted, 1);
    CHECK_INT_EQ(ms.replaced, 1);
    CHECK_INT_EQ(ms.kept, 1);
    /* Merging again changes nothing and duplicates nothing. */
    CHECK_INT_EQ(store_merge(a, pb, &ms, &err), STORE_OK);
    CHECK_INT_EQ(ms.inserted, 0);
    CHECK_INT_EQ(ms.replaced, 0);
    CHECK_INT_EQ(ms.kept, 3);
    store_stats stats;
    CHECK_INT_EQ(store_get_stats(a, &stats, &err), STORE_OK);
    CHECK_INT_EQ(stats.results, 3);
    CHECK_INT_EQ(stats.results_ok, 3);
    CHECK(stats.waveform_bytes > 0);
    store_result got;
    CHECK_INT_EQ(store_result_get(a, k[0], 0, &got, &err), STORE_OK);
    CHECK_STR_EQ(got.status, "ok");
    store_result_fini(&got);
    size_t wbytes = 0; /* the blob's size without the blob (the daemon's large-reply check) */
    CHECK_INT_EQ(store_result_waveform_bytes(a, k[0], &wbytes, &err), STORE_OK);
    CHECK_INT_EQ(wbytes, valid_tmpl.waveform_len);
    CHECK_INT_EQ(store_result_waveform_bytes(a, k[3], &wbytes, &err), STORE_ENOTFOUND);
    CHECK_INT_EQ(store_result_get(a, k[1], 1, &got, &err), STORE_OK);
    CHECK_STR_EQ(got.status, "ok");
    CHECK(got.waveform_len > 0);
    store_result_fini(&got);

    char missing[512];
    path_in_tmp(missing, sizeof missing, "no_such.db");
    CHECK(store_merge(a, missing, &ms, &err) != STORE_OK);
    CHECK_INT_EQ(store_merge(a, NULL, &ms, &err), STORE_EINVAL);

    CHECK_INT_EQ(store_vacuum(a, &err), STORE_OK);
    CHECK_INT_EQ(store_check(a, &err), STORE_OK);
    CHECK_INT_EQ(store_vacuum(NULL, &err), STORE_EINVAL);
    CHECK_INT_EQ(store_check(NULL, &err), STORE_EINVAL);
    store_close(a);
}

/* A writer holding the lock past the busy timeout gives STORE_EBUSY, not a hang or ESQL; a
 * database of another schema version is refused by merge. */
/* Put row into a fresh database called name (closed again). */
static void db_with_row(const char *name, const store_result *row)
{
    store *b = open_db(name);
    store_error err;
    CHECK_INT_EQ(store_result_put(b, row, &err), STORE_OK);
    store_close(b);
}

/* store_merge of the file name (in the test directory) into st. */
static store_status merge_named(store *st, const char *name, store_merge_stats *ms,
                                store_error *err)
{
    char path[512];
    path_in_tmp(path, sizeof path, name);
    return store_merge(st, path, ms, err);
}

static size_t result_count(store *st)
{
    store_stats stats;
    store_error err;
    CHECK_INT_EQ(store_get_stats(st, &stats, &err), STORE_OK);
    return stats.results;
}

/* Crafted rows (issue 14 item 7) are refused by merge with their key named, and nothing of the
 * file is merged: extra claiming "status" (which a reply would have carried twice), a 45-byte
 * waveform claiming Q = 5,000,000, a waveform that is not JSON, and a row whose query column
 * S is not its scene's, a row of the current model version whose key is not its scene's. A
 * good row in the same file as a bad one is not merged either. Paths
 * with '?', '%' and '#' are file names: the file is merged and no other file appears. */
static void test_merge_rejects_crafted_rows(void)
{
    store *a = open_db("crafted_a.db");
    store_error err;
    char bad[65];
    snprintf(bad, sizeof bad, "%s", valid_result(1, "ok").key);
    store_result r = valid_result(0, "ok");
    struct {
        const char *name, *extra, *waveform, *field;
        double S;
        int current; /* of the current model version: its key must be its scene's */
    } cases[] = {
        {"crafted_status.db", "{\"status\":\"pwned\"}", NULL, "extra.status", NAN, 0},
        {"crafted_q.db", NULL, "{\"Q\":5000000,\"n_m\":41,\"t\":[0,1],\"x0\":[0,0.5]}",
         "samples.Q", NAN, 0},
        {"crafted_text.db", NULL, "this is not JSON", "samples", NAN, 0},
        {"crafted_s.db", NULL, NULL, "params.S", 99.0, 0},
        {"crafted_key.db", NULL, NULL, "key", NAN, 1},
    };
    CHECK_INT_EQ(strlen(cases[1].waveform), 45);
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        store *b = open_db(cases[c].name);
        CHECK_INT_EQ(store_result_put(b, &r, &err), STORE_OK); /* a good row beside the bad */
        store_result x = valid_result(1, "ok");
        if (cases[c].extra)
            x.extra = (char *)cases[c].extra;
        if (cases[c].waveform) {
            x.waveform = (unsigned char *)cases[c].waveform;
            x.waveform_len = strlen(cases[c].waveform);
        }
        if (!isnan(cases[c].S))
            x.S = cases[c].S;
        if (cases[c].current)
            x.model_version = arch_model_version();
        CHECK_INT_EQ(store_result_put(b, &x, &err), STORE_OK); /* the store itself trusts it */
        store_close(b);
        char pb[512];
        path_in_tmp(pb, sizeof pb, cases[c].name);
        store_merge_stats ms;
        CHECK_INT_EQ(store_merge(a, pb, &ms, &err), STORE_EINVAL);
        CHECK(strstr(err.message, bad) != NULL);
        CHECK(strstr(err.message, cases[c].field) != NULL);
        CHECK(strstr(err.message, "1 of 2 rows") != NULL);
        if (!strstr(err.message, cases[c].field))
            fprintf(stderr, "merge message: %s\n", err.message);
        CHECK_INT_EQ(ms.inserted, 0);
        CHECK_INT_EQ(result_count(a), 0); /* not even the good row */
    }

    /* Odd file names: '?', '%' and '#' belong to the name. */
    static const char *const odd[] = {"odd?mode=rw.db", "odd%41.db", "hash#1.db"};
    for (size_t k = 0; k < sizeof odd / sizeof odd[0]; ++k) {
        store_result g = valid_result(10 + (unsigned)k, "ok");
        db_with_row(odd[k], &g);
        char pb[512];
        path_in_tmp(pb, sizeof pb, odd[k]);
        store_merge_stats ms;
        CHECK_INT_EQ(store_merge(a, pb, &ms, &err), STORE_OK);
        CHECK_INT_EQ(ms.inserted, 1);
    }
    CHECK_INT_EQ(result_count(a), 3);
    /* No stray file from a name cut at '?' or '#' ("odd", "hash", "odd%41.db" decoded as oddA). */
    static const char *const stray[] = {"odd", "hash", "oddA.db"};
    for (size_t k = 0; k < sizeof stray / sizeof stray[0]; ++k) {
        char p[512];
        path_in_tmp(p, sizeof p, stray[k]);
        CHECK(access(p, F_OK) != 0);
    }
    store_close(a);
}

/* Run sql on the file name (in the test directory) as a hand with sqlite3 would. */
static void tamper(const char *name, const char *sql)
{
    char path[512];
    path_in_tmp(path, sizeof path, name);
    sqlite3 *db = NULL;
    CHECK_INT_EQ(sqlite3_open(path, &db), SQLITE_OK);
    char *msg = NULL;
    int rc = sqlite3_exec(db, sql, NULL, NULL, &msg);
    if (rc != SQLITE_OK)
        fprintf(stderr, "tamper %s: %s\n", name, msg ? msg : "?");
    CHECK_INT_EQ(rc, SQLITE_OK);
    sqlite3_free(msg);
    sqlite3_close(db);
}

/* Issue 23 item 1, a merge can poison the cache: the row of a kappa_c 2.5 run relabelled with
 * the current key of a kappa_c 2.7 scene and another model version (-1, current + 1) is refused
 * by merge, and a submit of the 2.7 scene is then not a cache hit. A row of another model
 * version under its own true key merges (kept for the record) but never answers a submit, nor
 * does a row here whose model version was changed in place. */
static void test_merge_cannot_poison(void)
{
    static const char *const base = "{\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},"
                                    "\"run\":{\"t_end\":0.2,\"output_dt\":0.1},"
                                    "\"params\":{\"kappa_c\":%s}}";
    char text[256];
    snprintf(text, sizeof text, base, "2.5");
    store_result r25;
    run_row(text, NULL, &r25, NULL);
    snprintf(text, sizeof text, base, "2.7");
    arch_scene sc27;
    arch_error aerr;
    CHECK_INT_EQ(codec_scene_from_text(text, strlen(text), &sc27, &aerr), ARCH_OK);
    char k27[65];
    CHECK_INT_EQ(codec_cache_key(&sc27, NULL, k27), ARCH_OK);
    char *scene27 = codec_scene_canonical(&sc27);
    arch_scene_fini(&sc27);

    store *a = open_db("poison_a.db");
    store_error err;
    const int versions[] = {-1, 0, arch_model_version() + 1};
    for (size_t v = 0; v < sizeof versions / sizeof versions[0]; ++v) {
        char name[64], sql[512];
        snprintf(name, sizeof name, "poison_b%zu.db", v);
        db_with_row(name, &r25);
        snprintf(sql, sizeof sql, "UPDATE results SET key = '%s', model_version = %d", k27,
                 versions[v]);
        tamper(name, sql);
        store_merge_stats ms;
        CHECK_INT_EQ(merge_named(a, name, &ms, &err), STORE_EINVAL);
        CHECK(strstr(err.message, k27) != NULL);
        CHECK_INT_EQ(result_count(a), 0);
        store_submit_outcome out;
        store_job job;
        memset(&job, 0, sizeof job);
        CHECK_INT_EQ(store_job_submit(a, k27, scene27, "parabola", 100, &out, &job, &err),
                     STORE_OK);
        CHECK(out != STORE_SUBMIT_CACHED);
        store_job_fini(&job);
    }

    /* Another version's row under its own key: merged for the record, never a hit. */
    store_result other = valid_result(3, "ok");
    db_with_row("poison_other.db", &other);
    store_merge_stats ms;
    CHECK_INT_EQ(merge_named(a, "poison_other.db", &ms, &err), STORE_OK);
    CHECK_INT_EQ(ms.inserted, 1);
    store_submit_outcome out;
    store_job job;
    memset(&job, 0, sizeof job);
    CHECK_INT_EQ(store_job_submit(a, other.key, other.scene, other.lineage, 100, &out, &job, &err),
                 STORE_OK);
    CHECK(out != STORE_SUBMIT_CACHED);
    store_job_fini(&job);

    /* The current row, then its model version changed in place: no longer a hit. */
    db_with_row("poison_c.db", &r25);
    store *c = open_db("poison_c.db");
    memset(&job, 0, sizeof job);
    CHECK_INT_EQ(store_job_submit(c, r25.key, r25.scene, r25.lineage, 100, &out, &job, &err),
                 STORE_OK);
    CHECK_INT_EQ(out, STORE_SUBMIT_CACHED);
    store_close(c);
    tamper("poison_c.db", "UPDATE results SET model_version = model_version + 1");
    c = open_db("poison_c.db");
    CHECK_INT_EQ(store_job_submit(c, r25.key, r25.scene, r25.lineage, 100, &out, &job, &err),
                 STORE_OK);
    CHECK(out != STORE_SUBMIT_CACHED);
    store_job_fini(&job);
    store_close(c);
    store_close(a);
    free(scene27);
    store_result_fini(&r25);
}

/* text with the value of its first member "name" replaced by value (malloc'd). */
static char *with_member(const char *text, const char *name, const char *value)
{
    char pat[64];
    snprintf(pat, sizeof pat, "\"%s\":", name);
    const char *at = strstr(text, pat);
    CHECK(at != NULL);
    if (!at)
        return strdup(text);
    const char *v = at + strlen(pat), *end = v + strcspn(v, ",}");
    size_t n = (size_t)(v - text) + strlen(value) + strlen(end) + 1;
    char *out = malloc(n);
    snprintf(out, n, "%.*s%s%s", (int)(v - text), text, value, end);
    return out;
}

/* Issue 23 item 2: merge checks every column as strictly as the engine would have written it,
 * and the decoder every server reply goes through (store_result_decode) refuses the same row
 * read back from its file: t_final beyond the scene's t_end, a metric out of range, a created
 * that is not a timestamp or is far in the future, a status not in the status table, a failure
 * without its error and a success with one, an error whose code is not the status. */
static void test_merge_checks_columns(void)
{
    store *a = open_db("columns_a.db");
    store_error err;
    store_result good = valid_result(0, "ok");
    char *period = with_member(good.metrics, "period", "1e308");
    char *t_begin = with_member(good.metrics, "t_begin", "-1");
    char *amplitude = with_member(good.metrics, "amplitude", "-0.5");
    static const char *const cv_error =
        "{\"code\":\"cvode\",\"message\":\"CVODE failed\",\"field\":\"\",\"t\":0.1,\"foreign\":0}";
    static const char *const nf_error =
        "{\"code\":\"nonfinite\",\"message\":\"NaN\",\"field\":\"\",\"t\":0.1,\"foreign\":0}";
    struct {
        const char *name, *field;
        const char *status, *error, *metrics, *sql;
        double t_final;
        int64_t created;
    } cases[] = {
        {"col_tfinal.db", "t_final", NULL, NULL, NULL, NULL, 1e308, 0},
        {"col_tfinal_neg.db", "t_final", NULL, NULL, NULL, NULL, -0.1, 0},
        {"col_period.db", "metrics.period", NULL, NULL, period, NULL, NAN, 0},
        {"col_tbegin.db", "metrics.t_begin", NULL, NULL, t_begin, NULL, NAN, 0},
        {"col_amplitude.db", "metrics.amplitude", NULL, NULL, amplitude, NULL, NAN, 0},
        {"col_created_text.db", "created", NULL, NULL, NULL,
         "UPDATE results SET created = 'yesterday'", NAN, 0},
        {"col_created_max.db", "created", NULL, NULL, NULL, NULL, NAN, INT64_MAX},
        {"col_created_old.db", "created", NULL, NULL, NULL, NULL, NAN, 1000},
        {"col_tfinal_text.db", "t_final", NULL, NULL, NULL,
         "UPDATE results SET t_final = 'late'", NAN, 0},
        {"col_status.db", "status", "pwned", NULL, NULL, NULL, NAN, 0},
        {"col_noerror.db", "error", "cvode", NULL, NULL, NULL, NAN, 0},
        {"col_okerror.db", "error", "ok", cv_error, NULL, NULL, NAN, 0},
        {"col_code.db", "error.code", "cvode", nf_error, NULL, NULL, NAN, 0},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        store_result x = valid_result(1, cases[c].status ? cases[c].status : "ok");
        x.error = (char *)cases[c].error;
        if (cases[c].metrics)
            x.metrics = (char *)cases[c].metrics;
        if (!isnan(cases[c].t_final))
            x.t_final = cases[c].t_final;
        x.created = cases[c].created;
        db_with_row(cases[c].name, &x);
        if (cases[c].sql)
            tamper(cases[c].name, cases[c].sql);
        store_merge_stats ms;
        CHECK_INT_EQ(merge_named(a, cases[c].name, &ms, &err), STORE_EINVAL);
        if (!strstr(err.message, cases[c].field))
            fprintf(stderr, "%s: merge message: %s\n", cases[c].name, err.message);
        CHECK(strstr(err.message, cases[c].field) != NULL);
        CHECK(strstr(err.message, x.key) != NULL);
        CHECK_INT_EQ(result_count(a), 0);
        /* The row as the daemon reads it back is not served either. */
        store *b = open_db(cases[c].name);
        store_result row;
        CHECK_INT_EQ(store_result_get(b, x.key, 1, &row, &err), STORE_OK);
        arch_scene sc;
        arch_result res;
        arch_error aerr;
        arch_error_clear(&aerr);
        arch_status dr = store_result_decode(&row, &sc, &res, &aerr);
        if (dr == ARCH_OK) {
            fprintf(stderr, "%s: decoded\n", cases[c].name);
            arch_result_fini(&res);
            arch_scene_fini(&sc);
        }
        CHECK(dr != ARCH_OK);
        store_result_fini(&row);
        store_close(b);
    }
    /* The good row itself still merges. */
    db_with_row("col_good.db", &good);
    store_merge_stats ms;
    CHECK_INT_EQ(merge_named(a, "col_good.db", &ms, &err), STORE_OK);
    CHECK_INT_EQ(ms.inserted, 1);
    free(period);
    free(t_begin);
    free(amplitude);
    store_close(a);
}


static void test_busy_and_schema(void)
{
    char path[512];
    path_in_tmp(path, sizeof path, "busy.db");
    store_config cfg = {.path = path, .busy_timeout_ms = 50};
    store *st = NULL;
    store_error err;
    CHECK_INT_EQ(store_open(&cfg, &st, &err), STORE_OK);
    sqlite3 *raw = NULL;
    CHECK_INT_EQ(sqlite3_open(path, &raw), SQLITE_OK);
    CHECK_INT_EQ(sqlite3_exec(raw, "BEGIN IMMEDIATE", NULL, NULL, NULL), SQLITE_OK);
    char k[65];
    make_key(k, 5150);
    store_submit_outcome oc;
    store_job job;
    CHECK_INT_EQ(store_job_submit(st, k, "{}", "parabola", 0, &oc, &job, &err), STORE_EBUSY);
    CHECK_STR_EQ(store_status_name(err.code), "busy");
    CHECK((err.sqlite_rc & 0xff) == SQLITE_BUSY);
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_EBUSY);
    CHECK_INT_EQ(sqlite3_exec(raw, "COMMIT", NULL, NULL, NULL), SQLITE_OK);
    CHECK_INT_EQ(store_job_submit(st, k, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
    store_job_fini(&job);
    /* A step that fails inside the row loop (UPDATE … RETURNING outside a transaction, while
     * another writer holds the lock) is reported as EBUSY, not read as "no row". */
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    CHECK_INT_EQ(sqlite3_exec(raw, "BEGIN IMMEDIATE", NULL, NULL, NULL), SQLITE_OK);
    int cancel = -1;
    CHECK_INT_EQ(store_job_progress(st, job.id, "{\"t\":2.385}", &cancel, &err), STORE_EBUSY);
    CHECK_INT_EQ(cancel, -1);
    CHECK_INT_EQ(sqlite3_exec(raw, "COMMIT", NULL, NULL, NULL), SQLITE_OK);
    CHECK_INT_EQ(store_job_progress(st, job.id, "{\"t\":2.385}", &cancel, &err), STORE_OK);
    CHECK_INT_EQ(cancel, 0);
    store_job_fini(&job);

    /* A file whose user_version is newer: merge refuses it and changes nothing. */
    char other[512];
    path_in_tmp(other, sizeof other, "future.db");
    store *fut = open_db("future.db");
    store_close(fut);
    sqlite3 *fr = NULL;
    CHECK_INT_EQ(sqlite3_open(other, &fr), SQLITE_OK);
    CHECK_INT_EQ(sqlite3_exec(fr, "PRAGMA user_version = 42", NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(fr);
    store_merge_stats ms;
    CHECK_INT_EQ(store_merge(st, other, &ms, &err), STORE_ESCHEMA);
    CHECK_INT_EQ(ms.inserted, 0);
    sqlite3_close(raw);
    store_close(st);
}

/* ---------------------------------------------------------------------------------------------
 * Threads: each with its own connection.
 * ------------------------------------------------------------------------------------------- */
#define N_THREADS 4
#define N_JOBS 40

typedef struct {
    const char *name;
    int64_t got[N_JOBS];
    size_t n;
    int64_t submitted_id;
    store_submit_outcome outcome;
    store_status rc;
} thread_arg;

static void *claimer(void *p)
{
    thread_arg *a = p;
    store *st = open_db_quiet(a->name);
    store_error err;
    store_job job;
    if (!st) {
        a->rc = STORE_ESQL;
        return NULL;
    }
    for (;;) {
        store_status rc = store_job_claim(st, &job, &err);
        if (rc == STORE_ENOTFOUND)
            break;
        if (rc != STORE_OK) {
            a->rc = rc;
            break;
        }
        if (a->n < N_JOBS)
            a->got[a->n++] = job.id;
        store_job_finish(st, job.id, STORE_JOB_SYSTEM_ERROR, NULL, "internal", "test", NULL, &err);
        store_job_fini(&job);
    }
    store_close(st);
    return NULL;
}

static void *submitter(void *p)
{
    thread_arg *a = p;
    store *st = open_db_quiet(a->name);
    store_error err;
    store_job job;
    char k[65];
    if (!st) {
        a->rc = STORE_ESQL;
        return NULL;
    }
    make_key(k, 777);
    a->rc = store_job_submit(st, k, "{\"same\":true}", "parabola", 0, &a->outcome, &job, &err);
    if (a->rc == STORE_OK) {
        a->submitted_id = job.id;
        store_job_fini(&job);
    }
    store_close(st);
    return NULL;
}

static void test_threads(void)
{
    store *st = open_db("threads.db");
    store_error err;
    store_job job;
    store_submit_outcome oc;
    for (unsigned i = 0; i < N_JOBS; ++i) {
        char k[65];
        make_key(k, 1000 + i);
        CHECK_INT_EQ(store_job_submit(st, k, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
        store_job_fini(&job);
    }
    pthread_t th[N_THREADS];
    thread_arg args[N_THREADS];
    memset(args, 0, sizeof args);
    for (int i = 0; i < N_THREADS; ++i) {
        args[i].name = "threads.db";
        CHECK_INT_EQ(pthread_create(&th[i], NULL, claimer, &args[i]), 0);
    }
    for (int i = 0; i < N_THREADS; ++i)
        pthread_join(th[i], NULL);
    int seen[N_JOBS + 1] = {0};
    size_t total = 0;
    for (int i = 0; i < N_THREADS; ++i) {
        CHECK_INT_EQ(args[i].rc, STORE_OK);
        for (size_t j = 0; j < args[i].n; ++j) {
            int64_t id = args[i].got[j];
            CHECK(id >= 1 && id <= N_JOBS);
            if (id >= 1 && id <= N_JOBS)
                seen[id]++;
            ++total;
        }
    }
    CHECK_INT_EQ(total, N_JOBS);
    for (int id = 1; id <= N_JOBS; ++id)
        CHECK_INT_EQ(seen[id], 1);

    /* Concurrent identical submits: exactly one job. */
    memset(args, 0, sizeof args);
    for (int i = 0; i < N_THREADS; ++i) {
        args[i].name = "threads.db";
        CHECK_INT_EQ(pthread_create(&th[i], NULL, submitter, &args[i]), 0);
    }
    for (int i = 0; i < N_THREADS; ++i)
        pthread_join(th[i], NULL);
    int created = 0;
    for (int i = 0; i < N_THREADS; ++i) {
        CHECK_INT_EQ(args[i].rc, STORE_OK);
        CHECK_INT_EQ(args[i].submitted_id, args[0].submitted_id);
        created += args[i].outcome == STORE_SUBMIT_CREATED;
    }
    CHECK_INT_EQ(created, 1);
    store_stats stats;
    CHECK_INT_EQ(store_get_stats(st, &stats, &err), STORE_OK);
    CHECK_INT_EQ(stats.jobs[STORE_JOB_QUEUED], 1);
    CHECK_INT_EQ(stats.jobs[STORE_JOB_SYSTEM_ERROR], N_JOBS);
    size_t queued = 0;
    CHECK_INT_EQ(store_queue_length(st, &queued, &err), STORE_OK);
    CHECK_INT_EQ(queued, 1);
    CHECK_INT_EQ(store_queue_length(NULL, &queued, &err), STORE_EINVAL);
    store_close(st);
}


/* A version 1 database (the study tables dropped, user_version 1) is migrated to the current
 * version on open and keeps its jobs. */
static void test_migration_v1(void)
{
    char key[65], path[512];
    make_key(key, 41);
    store *st = open_db("v1.db");
    store_job job;
    store_submit_outcome oc;
    store_error err;
    CHECK_INT_EQ(store_job_submit(st, key, "{}", "parabola", 0, &oc, &job, &err), STORE_OK);
    int64_t id = job.id;
    store_job_fini(&job);
    store_close(st);
    path_in_tmp(path, sizeof path, "v1.db");
    sqlite3 *db = NULL;
    CHECK_INT_EQ(sqlite3_open(path, &db), SQLITE_OK);
    CHECK_INT_EQ(sqlite3_exec(db, "DROP TRIGGER jobs_queued_insert; DROP TRIGGER "
                                  "jobs_queued_update; DROP TRIGGER jobs_queued_delete; "
                                  "DROP TABLE queue_count; DROP TABLE chain_steps; DROP TABLE chains; "
                                  "DROP TABLE campaign_runs; DROP TABLE campaigns; "
                                  "DROP TABLE study_runs; "
                                  "DROP TABLE studies; PRAGMA user_version = 1",
                                  NULL, NULL, NULL),
                 SQLITE_OK);
    sqlite3_close(db);
    st = open_db("v1.db");
    CHECK_INT_EQ(store_job_get(st, id, &job, &err), STORE_OK);
    CHECK_STR_EQ(job.key, key);
    store_job_fini(&job);
    size_t queued = 0; /* the counter starts from the migrated queue */
    CHECK_INT_EQ(store_queue_length(st, &queued, &err), STORE_OK);
    CHECK_INT_EQ(queued, 1);
    store_study sd;
    CHECK_INT_EQ(store_study_get(st, 1, 0, &sd, &err), STORE_ENOTFOUND);
    store_close(st);
    CHECK_INT_EQ(sqlite3_open(path, &db), SQLITE_OK);
    sqlite3_stmt *q = NULL;
    CHECK_INT_EQ(sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &q, NULL), SQLITE_OK);
    CHECK_INT_EQ(sqlite3_step(q), SQLITE_ROW);
    CHECK_INT_EQ(sqlite3_column_int(q, 0), STORE_SCHEMA_VERSION);
    sqlite3_finalize(q);
    sqlite3_close(db);
}

static int count_study(void *user, const store_study *sd)
{
    int64_t *last = user;
    *last = sd->id;
    return 0;
}

/* Claim the job with id want (the queue holds only it, or it is the oldest). */
static void claim_expect(store *st, int64_t want)
{
    store_job job;
    store_error err;
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.id, want);
    store_job_fini(&job);
}

static void test_studies(void)
{
    store *st = open_db("studies.db");
    store_error err;
    char k[4][65], skey[65], skey2[65];
    for (unsigned i = 0; i < 4; ++i)
        make_key(k[i], 300 + i);
    make_key(skey, 777);
    make_key(skey2, 778);
    /* k0 is cached; k1 has an active job of its own; k2 is new. */
    store_result ok0 = sample_result(k[0], "ok", 14.385);
    CHECK_INT_EQ(store_result_put(st, &ok0, &err), STORE_OK);
    store_job job;
    store_submit_outcome oc;
    CHECK_INT_EQ(store_job_submit(st, k[1], "{\"s\":1}", "parabola", 0, &oc, &job, &err),
                 STORE_OK);
    int64_t j1 = job.id;
    store_job_fini(&job);
    const store_study_run_in runs[3] = {{k[0], "{\"s\":0}", "parabola", "reference"},
                                        {k[1], "{\"s\":1}", "parabola", "Q=20"},
                                        {k[2], "{\"s\":2}", "parabola", "Q=40"}};
    store_study sd;
    store_study_outcome so;
    size_t n_new = 99;
    /* A full queue: nothing is written. */
    CHECK_INT_EQ(store_study_submit(st, skey, "{\"spec\":1}", runs, 3, 1, &so, &sd, &n_new, &err),
                 STORE_EFULL);
    int64_t last = -1;
    size_t seen = 9;
    CHECK_INT_EQ(store_study_list(st, 0, 10, count_study, &last, &seen, &err), STORE_OK);
    CHECK_INT_EQ(seen, 0);
    CHECK_INT_EQ(store_study_submit(st, skey, "{\"spec\":1}", runs, 3, 0, &so, &sd, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(so, STORE_STUDY_CREATED);
    CHECK_INT_EQ(n_new, 1);
    CHECK_INT_EQ(sd.n_runs, 3);
    CHECK_INT_EQ(sd.n_done, 1);
    CHECK_INT_EQ(sd.state, STORE_JOB_RUNNING); /* one run already done */
    CHECK_INT_EQ(sd.runs[0].job_id, 0);
    CHECK_INT_EQ(sd.runs[0].state, STORE_JOB_COMPLETE);
    CHECK_INT_EQ(sd.runs[1].job_id, j1);
    CHECK_STR_EQ(sd.runs[2].label, "Q=40");
    CHECK_INT_EQ(sd.runs[2].state, STORE_JOB_QUEUED);
    int64_t sid = sd.id, j2 = sd.runs[2].job_id;
    store_study_fini(&sd);
    /* The same key again: the same study, nothing submitted. */
    CHECK_INT_EQ(store_study_submit(st, skey, "{\"spec\":1}", runs, 3, 0, &so, &sd, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(so, STORE_STUDY_EXISTING);
    CHECK_INT_EQ(sd.id, sid);
    CHECK_INT_EQ(n_new, 0);
    store_study_fini(&sd);
    /* Not yet done: finalising is refused. */
    CHECK_INT_EQ(store_study_finalise(st, sid, STORE_JOB_COMPLETE, "{}", NULL, NULL, NULL, &err),
                 STORE_ECONFLICT);
    /* k1 completes, k2 fails numerically: the study is NUMERICAL_ERROR. */
    claim_expect(st, j1);
    store_result ok1 = sample_result(k[1], "ok", 14.385);
    CHECK_INT_EQ(store_job_finish(st, j1, STORE_JOB_COMPLETE, &ok1, NULL, NULL, NULL, &err),
                 STORE_OK);
    claim_expect(st, j2);
    CHECK_INT_EQ(store_study_get(st, sid, 0, &sd, &err), STORE_OK);
    CHECK_INT_EQ(sd.state, STORE_JOB_RUNNING);
    store_study_fini(&sd);
    store_result bad2 = sample_result(k[2], "cvode", 14.385);
    CHECK_INT_EQ(store_job_finish(st, j2, STORE_JOB_NUMERICAL_ERROR, &bad2, "cvode", "failed", NULL,
                                  &err),
                 STORE_OK);
    CHECK_INT_EQ(store_study_get(st, sid, 1, &sd, &err), STORE_OK);
    CHECK_INT_EQ(sd.state, STORE_JOB_NUMERICAL_ERROR);
    CHECK_INT_EQ(sd.finalised, 0);
    CHECK_INT_EQ(sd.n_done, 3);
    CHECK(sd.finished > 0);
    CHECK_STR_EQ(sd.runs[2].result_status, "cvode");
    CHECK(sd.report == NULL);
    store_study_fini(&sd);
    CHECK_INT_EQ(store_study_cancel(st, sid, NULL, &err), STORE_ECONFLICT);
    CHECK_INT_EQ(store_study_finalise(st, sid, STORE_JOB_COMPLETE, "{}", NULL, NULL, NULL, &err),
                 STORE_ECONFLICT);
    CHECK_INT_EQ(store_study_finalise(st, sid, STORE_JOB_RUNNING, "{}", NULL, NULL, NULL, &err),
                 STORE_EINVAL);
    CHECK_INT_EQ(store_study_finalise(st, sid, STORE_JOB_NUMERICAL_ERROR, "{\"rows\":[]}",
                                      "knob\n", "order\n", "<svg/>", &err),
                 STORE_OK);
    CHECK_INT_EQ(store_study_finalise(st, sid, STORE_JOB_NUMERICAL_ERROR, "{}", NULL, NULL, NULL,
                                      &err),
                 STORE_ECONFLICT);
    CHECK_INT_EQ(store_study_get(st, sid, 1, &sd, &err), STORE_OK);
    CHECK_INT_EQ(sd.finalised, 1);
    CHECK_STR_EQ(sd.report, "{\"rows\":[]}");
    CHECK_STR_EQ(sd.work_precision_svg, "<svg/>");
    store_study_fini(&sd);
    CHECK_INT_EQ(store_study_get(st, sid, 0, &sd, &err), STORE_OK);
    CHECK(sd.accuracy_csv == NULL);
    store_study_fini(&sd);
    /* Submitted again, it reopens: only the failed run goes back to the queue. */
    CHECK_INT_EQ(store_study_submit(st, skey, "{\"spec\":1}", runs, 2, 0, &so, &sd, &n_new, &err),
                 STORE_EINVAL);
    CHECK_INT_EQ(store_study_submit(st, skey, "{\"spec\":1}", runs, 3, 0, &so, &sd, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(so, STORE_STUDY_REOPENED);
    CHECK_INT_EQ(n_new, 1);
    CHECK_INT_EQ(sd.finalised, 0);
    CHECK_INT_EQ(sd.state, STORE_JOB_RUNNING);
    CHECK(sd.runs[2].job_id != j2);
    CHECK_INT_EQ(sd.runs[1].job_id, j1);
    int64_t j3 = sd.runs[2].job_id;
    store_study_fini(&sd);
    /* A second study shares the queued job; canceling the first leaves it alone. */
    const store_study_run_in runs2[2] = {{k[2], "{\"s\":2}", "parabola", "reference"},
                                         {k[3], "{\"s\":3}", "parabola", "rtol=0.001"}};
    CHECK_INT_EQ(store_study_submit(st, skey2, "{\"spec\":2}", runs2, 2, 0, &so, &sd, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(sd.runs[0].job_id, j3);
    CHECK_INT_EQ(sd.state, STORE_JOB_QUEUED);
    int64_t sid2 = sd.id;
    store_study_fini(&sd);
    CHECK_INT_EQ(store_study_cancel(st, sid, &sd, &err), STORE_OK);
    CHECK_INT_EQ(sd.cancel_requested, 1);
    CHECK_INT_EQ(sd.state, STORE_JOB_RUNNING); /* its shared run is still queued */
    store_study_fini(&sd);
    CHECK_INT_EQ(store_job_get(st, j3, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_QUEUED);
    store_job_fini(&job);
    /* Canceling the second cancels both its jobs; then the first is CANCELED too. */
    CHECK_INT_EQ(store_study_cancel(st, sid2, &sd, &err), STORE_OK);
    CHECK_INT_EQ(sd.state, STORE_JOB_CANCELED);
    store_study_fini(&sd);
    CHECK_INT_EQ(store_study_get(st, sid, 0, &sd, &err), STORE_OK);
    CHECK_INT_EQ(sd.state, STORE_JOB_CANCELED);
    store_study_fini(&sd);
    CHECK_INT_EQ(store_study_cancel(st, sid2, NULL, &err), STORE_ECONFLICT);
    CHECK_INT_EQ(store_study_cancel(st, 424242, NULL, &err), STORE_ENOTFOUND);
    CHECK_INT_EQ(store_study_get(st, 424242, 0, &sd, &err), STORE_ENOTFOUND);
    /* Lists and paging. */
    CHECK_INT_EQ(store_study_list(st, 0, 1, count_study, &last, &seen, &err), STORE_OK);
    CHECK_INT_EQ(seen, 1);
    CHECK_INT_EQ(last, sid);
    CHECK_INT_EQ(store_study_list(st, sid, 10, count_study, &last, &seen, &err), STORE_OK);
    CHECK_INT_EQ(seen, 1);
    CHECK_INT_EQ(last, sid2);
    CHECK_INT_EQ(store_study_list(st, 0, 0, count_study, &last, &seen, &err), STORE_EINVAL);
    CHECK_INT_EQ(store_study_list(st, 0, 1001, count_study, &last, &seen, &err), STORE_EINVAL);
    CHECK_INT_EQ(store_study_submit(st, "nothex", "{}", runs, 3, 0, &so, &sd, &n_new, &err),
                 STORE_EINVAL);
    store_close(st);
}

/* Chains: step i only after step i-1 is COMPLETE; a cached step has no job; the first step that
 * fails stops the chain (failed_step); cancel; a canceled chain reopened from its failed step. */
static void test_chains(void)
{
    store *st = open_db("chains.db");
    store_error err;
    char ck[65], k0[65], k1[65], k2[65];
    make_key(ck, 501);
    make_key(k0, 502);
    make_key(k1, 503);
    make_key(k2, 504);
    store_study_outcome oc;
    store_chain c;
    CHECK_INT_EQ(store_chain_submit(st, ck, "{\"steps\":3}", 3, &oc, &c, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_STUDY_CREATED);
    CHECK_INT_EQ(c.state, STORE_JOB_QUEUED);
    CHECK_INT_EQ(c.n_runs, 0);
    int64_t id = c.id;
    store_chain_fini(&c);
    int64_t ids[4];
    size_t n = 0;
    CHECK_INT_EQ(store_chain_open_ids(st, ids, 4, &n, &err), STORE_OK);
    CHECK_INT_EQ(n, 1);
    /* Out of order: step 1 before step 0. */
    int nj = 0;
    CHECK_INT_EQ(store_chain_step_submit(st, id, 1, k1, "{}", "result:x", "b", 0, &nj, &err),
                 STORE_ECONFLICT);
    /* Step 0 is cached: no job. */
    store_result r = sample_result(k0, "ok", 14.385);
    CHECK_INT_EQ(store_result_put(st, &r, &err), STORE_OK);
    CHECK_INT_EQ(store_chain_step_submit(st, id, 0, k0, "{}", "parabola", "a", 0, &nj, &err),
                 STORE_OK);
    CHECK_INT_EQ(nj, 0);
    CHECK_INT_EQ(store_chain_step_submit(st, id, 0, k0, "{}", "parabola", "a", 0, &nj, &err),
                 STORE_ECONFLICT); /* submitted already */
    CHECK_INT_EQ(store_chain_get(st, id, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.n_done, 1);
    CHECK_INT_EQ(c.state, STORE_JOB_RUNNING); /* the next step is still to be submitted */
    CHECK_INT_EQ(c.runs[0].job_id, 0);
    CHECK_STR_EQ(c.runs[0].label, "a");
    store_chain_fini(&c);
    /* Step 1 is a new job; step 2 must wait for it. */
    CHECK_INT_EQ(store_chain_step_submit(st, id, 1, k1, "{}", "result:k0", "b", 0, &nj, &err),
                 STORE_OK);
    CHECK_INT_EQ(nj, 1);
    CHECK_INT_EQ(store_chain_step_submit(st, id, 2, k2, "{}", "result:k1", "c", 0, &nj, &err),
                 STORE_ECONFLICT);
    store_job job;
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    CHECK_STR_EQ(job.key, k1);
    store_result bad = sample_result(k1, "self_contact", 14.385);
    CHECK_INT_EQ(store_job_finish(st, job.id, STORE_JOB_NUMERICAL_ERROR, &bad, "self_contact",
                                  "crossed", NULL, &err),
                 STORE_OK);
    store_job_fini(&job);
    CHECK_INT_EQ(store_chain_get(st, id, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.state, STORE_JOB_NUMERICAL_ERROR);
    CHECK_INT_EQ(c.failed_step, 1);
    CHECK_INT_EQ(c.n_done, 1);
    store_chain_fini(&c);
    CHECK_INT_EQ(store_chain_step_submit(st, id, 2, k2, "{}", "result:k1", "c", 0, &nj, &err),
                 STORE_ECONFLICT); /* the chain stopped at step 1 */
    CHECK_INT_EQ(store_chain_cancel(st, id, NULL, &err), STORE_ECONFLICT); /* ended */
    /* The same key again: a numerical failure is deterministic, nothing reopened. */
    CHECK_INT_EQ(store_chain_submit(st, ck, "{\"steps\":3}", 3, &oc, &c, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_STUDY_EXISTING);
    store_chain_fini(&c);

    /* A second chain canceled while its step 0 is queued, then reopened. */
    char ck2[65], q0[65];
    make_key(ck2, 505);
    make_key(q0, 506);
    CHECK_INT_EQ(store_chain_submit(st, ck2, "{}", 2, &oc, &c, &err), STORE_OK);
    int64_t id2 = c.id;
    store_chain_fini(&c);
    CHECK_INT_EQ(store_chain_step_submit(st, id2, 0, q0, "{}", "parabola", "x", 0, &nj, &err),
                 STORE_OK);
    CHECK_INT_EQ(store_chain_cancel(st, id2, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.state, STORE_JOB_CANCELED);
    CHECK_INT_EQ(c.runs[0].state, STORE_JOB_CANCELED);
    store_chain_fini(&c);
    CHECK_INT_EQ(store_chain_step_submit(st, id2, 1, k2, "{}", "r", "y", 0, &nj, &err),
                 STORE_ECONFLICT);
    CHECK_INT_EQ(store_chain_submit(st, ck2, "{}", 2, &oc, &c, &err), STORE_OK);
    CHECK_INT_EQ(oc, STORE_STUDY_REOPENED);
    CHECK_INT_EQ(c.n_runs, 0); /* its steps from the failed one on are gone */
    CHECK_INT_EQ(c.cancel_requested, 0);
    store_chain_fini(&c);
    CHECK_INT_EQ(store_chain_get(st, 999, &c, &err), STORE_ENOTFOUND);
    CHECK_INT_EQ(store_chain_submit(st, "nothex", "{}", 2, &oc, &c, &err), STORE_EINVAL);
    CHECK_INT_EQ(store_chain_submit(st, ck2, "{}", 0, &oc, &c, &err), STORE_EINVAL);
    store_close(st);
}

/* Turn the database name of the temp dir into an older schema by running sql on it. */
static void make_older(const char *name, const char *sql)
{
    char path[512];
    path_in_tmp(path, sizeof path, name);
    sqlite3 *db = NULL;
    CHECK_INT_EQ(sqlite3_open(path, &db), SQLITE_OK);
    CHECK_INT_EQ(sqlite3_exec(db, sql, NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(db);
}

/* A version 4 database (the campaign tables dropped, user_version 4), holding a study, is
 * migrated to the current version on open: its jobs and study kept, the campaign tables new and
 * empty. */
static void test_migration_v4(void)
{
    char key[65], skey[65];
    make_key(key, 45);
    make_key(skey, 46);
    store *st = open_db("v4.db");
    store_error err;
    const store_study_run_in run = {key, "{}", "parabola", "reference"};
    store_study sd;
    store_study_outcome so;
    CHECK_INT_EQ(store_study_submit(st, skey, "{}", &run, 1, 0, &so, &sd, NULL, &err), STORE_OK);
    int64_t sid = sd.id, jid = sd.runs[0].job_id;
    store_study_fini(&sd);
    store_close(st);
    make_older("v4.db", "DROP TABLE campaign_runs; DROP TABLE campaigns; "
                        "PRAGMA user_version = 4");
    st = open_db("v4.db");
    CHECK_INT_EQ(store_study_get(st, sid, 0, &sd, &err), STORE_OK);
    CHECK_INT_EQ(sd.n_runs, 1);
    CHECK_INT_EQ(sd.n_runs ? sd.runs[0].job_id : 0, jid);
    CHECK_INT_EQ(sd.state, STORE_JOB_QUEUED);
    store_study_fini(&sd);
    store_campaign c;
    CHECK_INT_EQ(store_campaign_get(st, STORE_CAMPAIGN_SWEEP, 1, &c, &err), STORE_ENOTFOUND);
    store_stats stats;
    CHECK_INT_EQ(store_get_stats(st, &stats, &err), STORE_OK);
    CHECK_INT_EQ(stats.schema_version, STORE_SCHEMA_VERSION);
    store_close(st);
}

/* A version 5 database (the planned campaigns' columns dropped, user_version 5) holding a sweep
 * is migrated on open: the sweep and its run kept with their state, a fit can be created. */
static void test_migration_v5(void)
{
    char k0[65], ck[65], fk[65];
    make_key(k0, 61);
    make_key(ck, 62);
    make_key(fk, 63);
    store *st = open_db("v5.db");
    store_error err;
    const store_study_run_in run = {k0, "{}", "parabola", "M=1"};
    store_campaign c;
    store_study_outcome so;
    CHECK_INT_EQ(store_campaign_submit(st, STORE_CAMPAIGN_SWEEP, ck, "{}", &run, 1, 0, &so, &c,
                                       NULL, &err),
                 STORE_OK);
    int64_t cid = c.id, jid = c.n_runs ? c.runs[0].job_id : 0;
    store_campaign_fini(&c);
    store_close(st);
    make_older("v5.db", "DROP INDEX campaigns_open; "
                        "ALTER TABLE campaigns DROP COLUMN plan; "
                        "ALTER TABLE campaigns DROP COLUMN revision; "
                        "ALTER TABLE campaigns DROP COLUMN final_state; "
                        "ALTER TABLE campaigns DROP COLUMN finished; "
                        "PRAGMA user_version = 5");
    st = open_db("v5.db");
    CHECK_INT_EQ(store_campaign_get(st, STORE_CAMPAIGN_SWEEP, cid, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.n_runs, 1);
    CHECK_INT_EQ(c.n_runs ? c.runs[0].job_id : 0, jid);
    CHECK_INT_EQ(c.state, STORE_JOB_QUEUED);
    CHECK_INT_EQ(c.finalised, 0);
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_campaign_create(st, STORE_CAMPAIGN_FIT, fk, "{}", "{\"p\":0}", &c, &err),
                 STORE_OK);
    CHECK(c.id > cid);
    store_campaign_fini(&c);
    store_stats stats;
    CHECK_INT_EQ(store_get_stats(st, &stats, &err), STORE_OK);
    CHECK_INT_EQ(stats.schema_version, STORE_SCHEMA_VERSION);
    store_close(st);
}

/* A version 6 database holding what the daemon wrote for a run.initial "user" scene before the
 * lineage was derived (a result row and a job with the bare lineage "user", keyed by the derived
 * lineage as always) is migrated on open: both lineages become the one the key was made from,
 * the key stays, the row passes store_result_check and the file merges into another. */
static void test_migration_v6(void)
{
    static const char scene_text[] =
        "{\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},"
        "\"run\":{\"t_end\":0.2,\"output_dt\":0.1,\"initial\":\"user\"},"
        "\"initial\":{\"theta\":[0,0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09,0.1,0.11,"
        "0.12,0.13,0.14,0.15,0.16,0.17,0.18,0.19]}}";
    char key[65], lineage[72];
    store_result row;
    run_row(scene_text, "user", &row, lineage);
    CHECK(strncmp(lineage, "user:", 5) == 0);
    snprintf(key, sizeof key, "%s", row.key);
    char *canonical = strdup(row.scene);
    store *st = open_db("v6.db");
    store_error err;
    CHECK_INT_EQ(store_result_put(st, &row, &err), STORE_OK);
    store_result_fini(&row);
    char jkey[65];
    make_key(jkey, 66);
    store_submit_outcome oc;
    store_job job;
    CHECK_INT_EQ(store_job_submit(st, jkey, canonical, "user", 0, &oc, &job, &err), STORE_OK);
    int64_t jid = job.id;
    store_job_fini(&job);
    store_close(st);
    make_older("v6.db", "PRAGMA user_version = 6");
    st = open_db("v6.db");
    CHECK_INT_EQ(store_result_get(st, key, 1, &row, &err), STORE_OK);
    CHECK_STR_EQ(row.lineage, lineage);
    arch_error cerr;
    arch_error_clear(&cerr);
    CHECK_INT_EQ(store_result_check(&row, &cerr), ARCH_OK);
    store_result_fini(&row);
    CHECK_INT_EQ(store_job_get(st, jid, &job, &err), STORE_OK);
    CHECK_STR_EQ(job.lineage, lineage);
    store_job_fini(&job);
    store_close(st);
    store *dst = open_db("v6_merged.db");
    char path[512];
    path_in_tmp(path, sizeof path, "v6.db");
    store_merge_stats ms;
    CHECK_INT_EQ(store_merge(dst, path, &ms, &err), STORE_OK);
    CHECK_INT_EQ(ms.inserted, 1);
    store_close(dst);
    free(canonical);
}

/* Planned campaigns (fits): created with no runs (QUEUED), advanced a round at a time (the plan
 * rewritten and the round's runs submitted in one transaction, revision + 1); a write from a
 * stale revision is ECONFLICT and writes nothing; a round whose new jobs pass the queue bound is
 * EFULL and writes nothing; ready lists only fits with no active run, open every open one;
 * between rounds (all runs ended) the fit is RUNNING, once finalised its final state; cancel
 * flags it, cancels its queued job, and a canceled fit can no longer be advanced. */
static void test_planned_campaigns(void)
{
    store *st = open_db("planned.db");
    store_error err;
    char k[5][65], fk[65], fk2[65];
    for (unsigned i = 0; i < 5; ++i)
        make_key(k[i], 700 + i);
    make_key(fk, 801);
    make_key(fk2, 802);
    store_campaign c;
    store_study_outcome so;
    const store_study_run_in r1[2] = {{k[0], "{\"s\":0}", "parabola", "round=1 a"},
                                      {k[1], "{\"s\":1}", "parabola", "round=1 b"}};
    /* a planned kind is not submitted whole */
    CHECK_INT_EQ(store_campaign_submit(st, STORE_CAMPAIGN_FIT, fk, "{}", r1, 2, 0, &so, &c, NULL,
                                       &err),
                 STORE_EINVAL);
    CHECK_INT_EQ(store_campaign_create(st, STORE_CAMPAIGN_SWEEP, fk, "{}", "{}", &c, &err),
                 STORE_EINVAL);
    CHECK_INT_EQ(store_campaign_create(st, STORE_CAMPAIGN_FIT, fk, "{\"spec\":1}", "{\"plan\":0}",
                                       &c, &err),
                 STORE_OK);
    int64_t id = c.id;
    CHECK_INT_EQ(c.state, STORE_JOB_QUEUED);
    CHECK_INT_EQ(c.n_runs, 0);
    CHECK_INT_EQ(c.revision, 0);
    CHECK(c.plan == NULL); /* only store_campaign_get_plan reads it */
    store_campaign_fini(&c);
    int64_t ids[8];
    size_t n = 0;
    CHECK_INT_EQ(store_campaign_open_ids(st, STORE_CAMPAIGN_FIT, 1, ids, 8, &n, &err), STORE_OK);
    CHECK_INT_EQ(n, 1);
    /* a round over the bound (one job queued already, two new, bound 2): nothing written */
    store_job job;
    store_submit_outcome oc;
    CHECK_INT_EQ(store_job_submit(st, k[3], "{\"s\":3}", "parabola", 0, &oc, &job, &err),
                 STORE_OK);
    int64_t other = job.id;
    store_job_fini(&job);
    size_t n_new = 0;
    CHECK_INT_EQ(store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, 0, "{\"plan\":1}", r1, 2, -1,
                                        2, &n_new, &err),
                 STORE_EFULL);
    CHECK_INT_EQ(n_new, 2);
    CHECK_INT_EQ(store_campaign_get_plan(st, STORE_CAMPAIGN_FIT, id, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.n_runs, 0);
    CHECK_INT_EQ(c.revision, 0);
    CHECK_STR_EQ(c.plan ? c.plan : "", "{\"plan\":0}");
    store_campaign_fini(&c);
    /* round 1 written */
    CHECK_INT_EQ(store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, 0, "{\"plan\":1}", r1, 2, -1,
                                        0, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(n_new, 2);
    /* the same revision again (a second driver): refused, nothing written */
    CHECK_INT_EQ(store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, 0, "{\"plan\":9}", r1, 2, -1,
                                        0, &n_new, &err),
                 STORE_ECONFLICT);
    CHECK_INT_EQ(store_campaign_get_plan(st, STORE_CAMPAIGN_FIT, id, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.n_runs, 2);
    CHECK_INT_EQ(c.revision, 1);
    CHECK_INT_EQ(c.n_queued, 2);
    CHECK_INT_EQ(c.state, STORE_JOB_QUEUED);
    CHECK_STR_EQ(c.plan ? c.plan : "", "{\"plan\":1}");
    CHECK_STR_EQ(c.n_runs ? c.runs[1].label : "", "round=1 b");
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_campaign_open_ids(st, STORE_CAMPAIGN_FIT, 1, ids, 8, &n, &err), STORE_OK);
    CHECK_INT_EQ(n, 0); /* its runs are queued: not the driver's turn */
    CHECK_INT_EQ(store_campaign_open_ids(st, STORE_CAMPAIGN_FIT, 0, ids, 8, &n, &err), STORE_OK);
    CHECK_INT_EQ(n, 1);
    /* run the two jobs (the other one first: the queue is in id order) */
    for (int i = 0; i < 3; ++i) {
        CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
        store_result res = sample_result(job.key, "ok", 14.385);
        CHECK_INT_EQ(store_job_finish(st, job.id, STORE_JOB_COMPLETE, &res, NULL, NULL, NULL,
                                      &err),
                     STORE_OK);
        store_job_fini(&job);
    }
    CHECK_INT_EQ(store_campaign_get(st, STORE_CAMPAIGN_FIT, id, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.state, STORE_JOB_RUNNING); /* between rounds */
    CHECK_INT_EQ(c.n_complete, 2);
    CHECK_INT_EQ(c.finished, 0);
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_campaign_open_ids(st, STORE_CAMPAIGN_FIT, 1, ids, 8, &n, &err), STORE_OK);
    CHECK_INT_EQ(n, 1);
    /* round 2: one run, then finalised COMPLETE */
    const store_study_run_in r2 = {k[2], "{\"s\":2}", "parabola", "round=2 a"};
    CHECK_INT_EQ(store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, 1, "{\"plan\":2}", &r2, 1, -1,
                                        0, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(store_job_claim(st, &job, &err), STORE_OK);
    CHECK_INT_EQ(store_job_finish(st, job.id, STORE_JOB_NUMERICAL_ERROR, NULL, "numerical", "x",
                                  NULL, &err),
                 STORE_OK);
    store_job_fini(&job);
    CHECK_INT_EQ(store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, 2, "{\"plan\":3}", NULL, 0,
                                        STORE_JOB_RUNNING, 0, &n_new, &err),
                 STORE_EINVAL); /* not a final state */
    CHECK_INT_EQ(store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, 2, "{\"plan\":3}", NULL, 0,
                                        STORE_JOB_COMPLETE, 0, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(store_campaign_get_plan(st, STORE_CAMPAIGN_FIT, id, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.state, STORE_JOB_COMPLETE); /* the driver's state, not the failed run's */
    CHECK_INT_EQ(c.finalised, 1);
    CHECK(c.finished > 0);
    CHECK_INT_EQ(c.n_failed, 1);
    CHECK_STR_EQ(c.plan ? c.plan : "", "{\"plan\":3}");
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_campaign_open_ids(st, STORE_CAMPAIGN_FIT, 0, ids, 8, &n, &err), STORE_OK);
    CHECK_INT_EQ(n, 0);
    CHECK_INT_EQ(store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, 3, "{}", NULL, 0, -1, 0,
                                        &n_new, &err),
                 STORE_ECONFLICT); /* finalised */
    CHECK_INT_EQ(store_campaign_cancel(st, STORE_CAMPAIGN_FIT, id, NULL, &err), STORE_ECONFLICT);
    /* a second fit: canceled with its round queued */
    const store_study_run_in r3 = {k[4], "{\"s\":4}", "parabola", "round=1 a"};
    CHECK_INT_EQ(store_campaign_create(st, STORE_CAMPAIGN_FIT, fk2, "{}", "{}", &c, &err),
                 STORE_OK);
    int64_t id2 = c.id;
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_job_submit(st, k[4], "{\"s\":4}", "parabola", 0, &oc, &job, &err),
                 STORE_OK);
    CHECK_INT_EQ(oc, STORE_SUBMIT_CREATED);
    int64_t j3 = job.id;
    store_job_fini(&job);
    CHECK(j3 != other);
    CHECK_INT_EQ(store_campaign_advance(st, STORE_CAMPAIGN_FIT, id2, 0, "{}", &r3, 1, -1, 0,
                                        &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(n_new, 0); /* the queued job is shared, not copied */
    CHECK_INT_EQ(store_campaign_cancel(st, STORE_CAMPAIGN_FIT, id2, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.state, STORE_JOB_CANCELED);
    CHECK_INT_EQ(c.finalised, 0);
    CHECK(c.finished > 0);
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_job_get(st, j3, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_CANCELED);
    store_job_fini(&job);
    CHECK_INT_EQ(store_campaign_advance(st, STORE_CAMPAIGN_FIT, id2, 1, "{}", NULL, 0, -1, 0,
                                        &n_new, &err),
                 STORE_ECONFLICT);
    CHECK_INT_EQ(store_campaign_open_ids(st, STORE_CAMPAIGN_FIT, 0, ids, 8, &n, &err), STORE_OK);
    CHECK_INT_EQ(n, 0);
    /* kinds do not mix */
    CHECK_INT_EQ(store_campaign_get(st, STORE_CAMPAIGN_SWEEP, id, &c, &err), STORE_ENOTFOUND);
    CHECK_STR_EQ(store_campaign_kind_name(STORE_CAMPAIGN_FIT), "fit");
    store_close(st);
}

static int count_campaign(void *user, const store_campaign *c)
{
    int64_t *last = user;
    *last = c->id;
    return 0;
}

/* Campaigns (sweeps): one transaction per submit — cached, shared and new runs, all or none
 * against the queue bound (EFULL telling how many new jobs it needed); progress counts; the
 * same key is the same campaign; cancel spares a job another open campaign or study shares;
 * a canceled campaign is reopened; lists and lookups by kind. */
static void test_campaigns(void)
{
    store *st = open_db("campaigns.db");
    store_error err;
    char k[5][65], ckey[65], ckey2[65], skey[65];
    for (unsigned i = 0; i < 5; ++i)
        make_key(k[i], 500 + i);
    make_key(ckey, 901);
    make_key(ckey2, 902);
    make_key(skey, 903);
    store_result ok0 = sample_result(k[0], "ok", 14.385);
    CHECK_INT_EQ(store_result_put(st, &ok0, &err), STORE_OK);
    store_job job;
    store_submit_outcome oc;
    CHECK_INT_EQ(store_job_submit(st, k[1], "{\"s\":1}", "parabola", 0, &oc, &job, &err),
                 STORE_OK);
    int64_t j1 = job.id;
    store_job_fini(&job);
    const store_study_run_in runs[4] = {{k[0], "{\"s\":0}", "parabola", "M=100"},
                                        {k[1], "{\"s\":1}", "parabola", "M=500"},
                                        {k[2], "{\"s\":2}", "parabola", "M=900"},
                                        {k[3], "{\"s\":3}", "parabola", "M=1300"}};
    store_campaign c;
    store_study_outcome so;
    size_t n_new = 0, queued = 0;
    /* Two new jobs beside the one queued: a bound of 2 refuses the whole campaign. */
    CHECK_INT_EQ(store_campaign_submit(st, STORE_CAMPAIGN_SWEEP, ckey, "{}", runs, 4, 2, &so, &c,
                                       &n_new, &err),
                 STORE_EFULL);
    CHECK_INT_EQ(n_new, 2);
    CHECK(strstr(err.message, "2 new jobs") != NULL);
    CHECK_INT_EQ(store_queue_length(st, &queued, &err), STORE_OK);
    CHECK_INT_EQ(queued, 1);
    int64_t last = -1;
    size_t seen = 9;
    CHECK_INT_EQ(store_campaign_list(st, STORE_CAMPAIGN_SWEEP, 0, 10, count_campaign, &last,
                                     &seen, &err),
                 STORE_OK);
    CHECK_INT_EQ(seen, 0);
    CHECK_INT_EQ(store_campaign_submit(st, STORE_CAMPAIGN_SWEEP, ckey, "{\"spec\":1}", runs, 4, 3,
                                       &so, &c, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(so, STORE_STUDY_CREATED);
    CHECK_INT_EQ(n_new, 2);
    CHECK_INT_EQ(c.kind, STORE_CAMPAIGN_SWEEP);
    CHECK_STR_EQ(c.spec, "{\"spec\":1}");
    CHECK_INT_EQ(c.n_runs, 4);
    CHECK_INT_EQ(c.n_complete, 1);
    CHECK_INT_EQ(c.n_cached, 1);
    CHECK_INT_EQ(c.n_queued, 3);
    CHECK_INT_EQ(c.n_running + c.n_failed, 0);
    CHECK_INT_EQ(c.state, STORE_JOB_RUNNING); /* one tuple done already */
    CHECK_INT_EQ(c.runs[0].job_id, 0);
    CHECK_INT_EQ(c.runs[1].job_id, j1);
    CHECK_STR_EQ(c.runs[3].label, "M=1300");
    int64_t cid = c.id, j2 = c.runs[2].job_id, j3 = c.runs[3].job_id;
    store_campaign_fini(&c);
    /* The same key: the same campaign, nothing submitted. */
    CHECK_INT_EQ(store_campaign_submit(st, STORE_CAMPAIGN_SWEEP, ckey, "{\"spec\":1}", runs, 4, 0,
                                       &so, &c, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(so, STORE_STUDY_EXISTING);
    CHECK_INT_EQ(c.id, cid);
    CHECK_INT_EQ(n_new, 0);
    store_campaign_fini(&c);
    /* A second campaign sharing k3's job, and a study sharing k2's. */
    const store_study_run_in runs2[2] = {{k[3], "{\"s\":3}", "parabola", "M=1300"},
                                         {k[4], "{\"s\":4}", "parabola", "M=1700"}};
    CHECK_INT_EQ(store_campaign_submit(st, STORE_CAMPAIGN_SWEEP, ckey2, "{}", runs2, 2, 0, &so, &c,
                                       &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(n_new, 1);
    CHECK_INT_EQ(c.runs[0].job_id, j3);
    int64_t cid2 = c.id;
    store_campaign_fini(&c);
    store_study sd;
    CHECK_INT_EQ(store_study_submit(st, skey, "{}", &runs[2], 1, 0, &so, &sd, &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(sd.runs[0].job_id, j2);
    int64_t sid = sd.id;
    store_study_fini(&sd);
    /* k1's job runs; cancel: k1 is flagged, k2 (the study's) and k3 (campaign 2's) are spared. */
    claim_expect(st, j1);
    CHECK_INT_EQ(store_campaign_cancel(st, STORE_CAMPAIGN_SWEEP, cid, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.cancel_requested, 1);
    CHECK_INT_EQ(c.runs[1].state, STORE_JOB_RUNNING);
    CHECK_INT_EQ(c.runs[1].cancel_requested, 1);
    CHECK_INT_EQ(c.runs[2].state, STORE_JOB_QUEUED);
    CHECK_INT_EQ(c.runs[3].state, STORE_JOB_QUEUED);
    CHECK_INT_EQ(c.state, STORE_JOB_RUNNING);
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_job_finish(st, j1, STORE_JOB_CANCELED, NULL, "canceled", "canceled", NULL,
                                  &err),
                 STORE_OK);
    /* The study's cancel spares k2 no longer (campaign 1 is canceled) but must spare nothing
     * else: k2's job ends CANCELED; campaign 2's jobs stay queued. */
    CHECK_INT_EQ(store_study_cancel(st, sid, NULL, &err), STORE_OK);
    CHECK_INT_EQ(store_job_get(st, j2, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_CANCELED);
    store_job_fini(&job);
    CHECK_INT_EQ(store_job_get(st, j3, &job, &err), STORE_OK);
    CHECK_INT_EQ(job.state, STORE_JOB_QUEUED);
    store_job_fini(&job);
    /* Campaign 1 still has k3 active (campaign 2's job): RUNNING until it ends. Campaign 2's
     * cancel ends both. */
    CHECK_INT_EQ(store_campaign_get(st, STORE_CAMPAIGN_SWEEP, cid, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.state, STORE_JOB_RUNNING);
    CHECK_INT_EQ(c.n_failed, 2);
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_campaign_cancel(st, STORE_CAMPAIGN_SWEEP, cid2, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.state, STORE_JOB_CANCELED);
    CHECK(c.finished > 0);
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_campaign_get(st, STORE_CAMPAIGN_SWEEP, cid, &c, &err), STORE_OK);
    CHECK_INT_EQ(c.state, STORE_JOB_CANCELED);
    CHECK_INT_EQ(c.n_complete, 1);
    CHECK_INT_EQ(c.n_failed, 3);
    store_campaign_fini(&c);
    CHECK_INT_EQ(store_campaign_cancel(st, STORE_CAMPAIGN_SWEEP, cid, NULL, &err),
                 STORE_ECONFLICT);
    CHECK(strstr(err.message, "already CANCELED") != NULL);
    /* Submitted again, a canceled campaign is reopened: its runs without an ok result get new
     * jobs; a different number of runs is refused. */
    CHECK_INT_EQ(store_campaign_submit(st, STORE_CAMPAIGN_SWEEP, ckey, "{}", runs, 3, 0, &so, &c,
                                       &n_new, &err),
                 STORE_EINVAL);
    CHECK_INT_EQ(store_campaign_submit(st, STORE_CAMPAIGN_SWEEP, ckey, "{}", runs, 4, 0, &so, &c,
                                       &n_new, &err),
                 STORE_OK);
    CHECK_INT_EQ(so, STORE_STUDY_REOPENED);
    CHECK_INT_EQ(n_new, 3);
    CHECK_INT_EQ(c.id, cid);
    CHECK_INT_EQ(c.cancel_requested, 0);
    CHECK_INT_EQ(c.n_queued, 3);
    CHECK(c.runs[1].job_id != j1);
    store_campaign_fini(&c);
    /* Lists and lookups. */
    CHECK_INT_EQ(store_campaign_list(st, STORE_CAMPAIGN_SWEEP, 0, 1, count_campaign, &last, &seen,
                                     &err),
                 STORE_OK);
    CHECK_INT_EQ(seen, 1);
    CHECK_INT_EQ(last, cid);
    CHECK_INT_EQ(store_campaign_list(st, STORE_CAMPAIGN_SWEEP, cid, 10, count_campaign, &last,
                                     &seen, &err),
                 STORE_OK);
    CHECK_INT_EQ(seen, 1);
    CHECK_INT_EQ(last, cid2);
    CHECK_INT_EQ(store_campaign_get(st, STORE_CAMPAIGN_SWEEP, 999, &c, &err), STORE_ENOTFOUND);
    CHECK_INT_EQ(store_campaign_submit(st, STORE_CAMPAIGN_SWEEP, ckey, "{}", runs, 0, 0, &so, &c,
                                       &n_new, &err),
                 STORE_EINVAL);
    CHECK_STR_EQ(store_campaign_kind_name(STORE_CAMPAIGN_SWEEP), "sweep");
    store_close(st);
}

int main(void)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/archsim_test_store.XXXXXX");
    if (!mkdtemp(tmpdir)) {
        perror("mkdtemp");
        return 1;
    }
    test_vocabulary();
    test_open_errors();
    test_reopen_keeps_data();
    test_job_lifecycle();
    test_requeue();
    test_requeue_except();
    test_attempt_limit();
    test_owner_lock();
    test_lists();
    test_merge_and_maintenance();
    test_merge_rejects_crafted_rows();
    test_merge_cannot_poison();
    test_merge_checks_columns();
    test_busy_and_schema();
    test_migration_v1();
    test_migration_v4();
    test_migration_v5();
    test_migration_v6();
    test_studies();
    test_chains();
    test_campaigns();
    test_planned_campaigns();
    test_threads();
    store_result_fini(&valid_tmpl);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    if (check_failures_ == 0 && system(cmd) != 0)
        fprintf(stderr, "note: could not remove %s\n", tmpdir);
    return check_exit();
}
