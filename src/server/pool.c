/*
 * pool.c — archsimd's worker pool: a fixed number of threads running jobs from the persistent
 * queue through arch_run (contract and lock order in srv.h).
 *
 * DESIGN
 *   The queue of record is the jobs table: a submit commits a QUEUED row (bounded by queue_max
 *   in the same transaction) and then calls srv_pool_notify, which only bumps a wake-up counter.
 *   A worker claims with store_job_claim (atomic QUEUED → RUNNING), so several workers — or
 *   several processes — never run one job twice, and a job queued by another process is picked
 *   up within poll_s. Cancellation reaches a running job through an atomic flag in the worker's
 *   slot, read by the engine's progress callback every PROGRESS_INTERVAL_S of wall time: a
 *   cancel is honoured within that interval plus one CVODE step. Progress is written to the
 *   database at most every progress_write_s; that write also reads the job's cancel flag, so a
 *   cancel made by another process arrives too.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "arch.h"
#include "codec.h"
#include "srv.h"
#include "store_codec.h"

/* Wall seconds between calls of the engine's progress callback (cancel latency). */
#define PROGRESS_INTERVAL_S 0.05

enum { CANCEL_NONE = 0, CANCEL_REQUEST = 1, CANCEL_SHUTDOWN = 2 };

typedef struct {
    srv_pool *pool;
    size_t index;
    pthread_t thread;
    int started;
    store *st;         /* this worker's own connection */
    int64_t job_id;    /* job running here, 0 if idle; guarded by pool->mu */
    atomic_int cancel; /* CANCEL_*; written under pool->mu, read without it by the callback */
} srv_worker;

struct srv_pool {
    srv_pool_config cfg;
    srv_slurm *slurm; /* --executor slurm: every call below goes there; no worker threads */
    pthread_mutex_t mu; /* guards pending, stop, workers[].job_id */
    pthread_cond_t cv;
    size_t pending; /* wake-ups not yet consumed */
    int stop;
    size_t n;
    srv_worker *workers;
};

/* arch_clock_fn for the engine's wall budget and cost.wall. */
static double monotonic_clock(void *user)
{
    (void)user;
    return srv_mono_now();
}

/* ---------------------------------------------------------------------------------------------
 * One job.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    srv_worker *w;
    int64_t job_id;
    double last_write;
    double write_every;
    double wall_budget; /* the run's (srv_job_wall_budget), reported with the progress */
} progress_ctx;

static int progress_cb(void *user, const arch_progress *p)
{
    progress_ctx *c = user;
    if (atomic_load(&c->w->cancel) != CANCEL_NONE)
        return 1;
    double now = srv_mono_now();
    if (now - c->last_write < c->write_every)
        return 0;
    c->last_write = now;
    char json[448];
    if (codec_progress_json(p, c->wall_budget, json, sizeof json) == 0)
        return 0;
    int flagged = 0;
    store_error err;
    if (store_job_progress(c->w->st, c->job_id, json, &flagged, &err) == STORE_OK && flagged) {
        int expected = CANCEL_NONE;
        atomic_compare_exchange_strong(&c->w->cancel, &expected, CANCEL_REQUEST);
        return 1;
    }
    return 0; /* a failed progress write is not a reason to stop the run */
}

static void finish(srv_worker *w, const store_job *job, store_job_state state,
                   const store_result *row, const char *code, const char *message,
                   const char *field)
{
    srv_job_finish(w->st, job->id, state, row, code, message, field);
}

/* Run a claimed job; t0 is when its claim began (srv_mono_now before store_job_claim). */
static void run_job(srv_worker *w, const store_job *job, double t0)
{
    srv_pool *pool = w->pool;
    arch_scene sc;
    arch_error aerr;
    arch_error_clear(&aerr);
    if (codec_scene_from_text(job->scene, strlen(job->scene), &sc, &aerr) != ARCH_OK) {
        char msg[512];
        snprintf(msg, sizeof msg, "stored scene does not decode: %s", aerr.message);
        finish(w, job, STORE_JOB_SYSTEM_ERROR, NULL, arch_status_name(aerr.code), msg, aerr.field);
        srv_metrics_job_done(pool->cfg.metrics, STORE_JOB_SYSTEM_ERROR, srv_mono_now() - t0);
        return;
    }

    /* The daemon's wall budget caps the scene's (the stored scene and its key are unchanged). */
    if (pool->cfg.daemon)
        sc.run.wall_budget = srv_job_wall_budget(sc.run.wall_budget, pool->cfg.daemon);

    pthread_mutex_lock(&pool->mu);
    w->job_id = job->id;
    atomic_store(&w->cancel, job->cancel_requested ? CANCEL_REQUEST : CANCEL_NONE);
    if (pool->stop)
        atomic_store(&w->cancel, CANCEL_SHUTDOWN);
    pthread_mutex_unlock(&pool->mu);

    /* write_every 0 for the first call: picks up a cancel made between claim and here. */
    progress_ctx pc = {.w = w,
                       .job_id = job->id,
                       .last_write = t0 - pool->cfg.progress_write_s,
                       .write_every = pool->cfg.progress_write_s,
                       .wall_budget = sc.run.wall_budget};
    arch_callbacks cb = {.progress = progress_cb,
                         .user = &pc,
                         .progress_interval = PROGRESS_INTERVAL_S,
                         .clock = monotonic_clock};
    arch_result res;
    arch_result_init(&res);
    arch_status st = ARCH_ECANCELED;
    if (atomic_load(&w->cancel) == CANCEL_NONE)
        st = arch_run(&sc, &cb, &res);
    else
        res.status = ARCH_ECANCELED;

    pthread_mutex_lock(&pool->mu);
    w->job_id = 0;
    int reason = atomic_load(&w->cancel);
    atomic_store(&w->cancel, CANCEL_NONE);
    pthread_mutex_unlock(&pool->mu);

    if (st == ARCH_ECANCELED && reason == CANCEL_SHUTDOWN) {
        finish(w, job, STORE_JOB_QUEUED, NULL, NULL, NULL, NULL);
        fprintf(stderr, "archsimd: job %lld back to QUEUED (shutdown)\n", (long long)job->id);
        goto done;
    }
    store_job_state state = store_job_state_of(st);
    const char *message = res.error.message[0] ? res.error.message : arch_strerror(st);
    if (st == ARCH_ECANCELED)
        message = "canceled by request";
    store_result row;
    int have_row = 0;
    if (state == STORE_JOB_COMPLETE || state == STORE_JOB_NUMERICAL_ERROR) {
        if (store_result_build(job->key, job->scene, job->lineage, &sc, &res, &row) == ARCH_OK) {
            have_row = 1;
        } else {
            state = STORE_JOB_SYSTEM_ERROR;
            st = ARCH_ENOMEM;
            message = "the result could not be encoded";
        }
    }
    finish(w, job, state, have_row ? &row : NULL, st == ARCH_OK ? NULL : arch_status_name(st),
           st == ARCH_OK ? NULL : message, st == ARCH_OK ? NULL : res.error.field);
    if (have_row)
        store_result_fini(&row);
    /* The job's wall time: from the claim (t0 is taken before it, so the time spans the row's
     * started -> finished whatever the claim's commit costs) to the committed result, so
     * encoding and storing a large result count (the engine's own cost.wall covers arch_run
     * only). */
    double wall = srv_mono_now() - t0;
    srv_metrics_job_done(pool->cfg.metrics, state, wall);
    fprintf(stderr, "archsimd: job %lld %s in %.3f s\n", (long long)job->id,
            store_job_state_name(state), wall);
done:
    arch_result_fini(&res);
    arch_scene_fini(&sc);
}

/* ---------------------------------------------------------------------------------------------
 * Threads.
 * ------------------------------------------------------------------------------------------- */
/* Wait for a wake-up, the stop flag or poll_s. Returns 1 if the pool is stopping. */
static int wait_for_work(srv_pool *pool)
{
    struct timespec until = srv_deadline_after(pool->cfg.poll_s);
    pthread_mutex_lock(&pool->mu);
    while (!pool->stop && pool->pending == 0) {
        if (pthread_cond_timedwait(&pool->cv, &pool->mu, &until) == ETIMEDOUT)
            break;
    }
    if (pool->pending > 0)
        pool->pending--;
    int stop = pool->stop;
    pthread_mutex_unlock(&pool->mu);
    return stop;
}

static int pool_stopping(srv_pool *pool)
{
    pthread_mutex_lock(&pool->mu);
    int stop = pool->stop;
    pthread_mutex_unlock(&pool->mu);
    return stop;
}

static void *worker_main(void *arg)
{
    srv_worker *w = arg;
    srv_pool *pool = w->pool;
    while (!pool_stopping(pool)) {
        store_job job;
        store_error err;
        double t_claim = srv_mono_now();
        store_status rc = store_job_claim(w->st, &job, &err);
        if (rc == STORE_OK) {
            run_job(w, &job, t_claim);
            store_job_fini(&job);
            if (pool->cfg.on_job_end)
                pool->cfg.on_job_end(pool->cfg.on_job_end_user, pool, w->st);
            continue;
        }
        if (rc != STORE_ENOTFOUND)
            fprintf(stderr, "archsimd: worker %zu: claim failed: %s\n", w->index, err.message);
        if (wait_for_work(pool))
            break;
    }
    return NULL;
}

int srv_pool_create(const srv_pool_config *cfg, srv_pool **out, char *errbuf, size_t errcap)
{
    *out = NULL;
    if (!cfg || cfg->workers == 0 || !cfg->metrics) {
        snprintf(errbuf, errcap, "worker pool: bad configuration");
        return -1;
    }
    srv_pool *pool = calloc(1, sizeof *pool);
    if (!pool) {
        snprintf(errbuf, errcap, "worker pool: out of memory");
        return -1;
    }
    pool->cfg = *cfg;
    pool->n = cfg->workers;
    pthread_mutex_init(&pool->mu, NULL);
    srv_cond_init_monotonic(&pool->cv);
    if (cfg->slurm) {
        pool->n = cfg->slurm->throttle;
        if (srv_slurm_create(cfg, cfg->slurm, pool, &pool->slurm, errbuf, errcap) != 0)
            goto fail;
        *out = pool;
        return 0;
    }
    pool->workers = calloc(pool->n, sizeof *pool->workers);
    if (!pool->workers) {
        snprintf(errbuf, errcap, "worker pool: out of memory");
        goto fail;
    }
    /* Open every connection before any thread starts, so a failure leaves nothing running. */
    for (size_t i = 0; i < pool->n; ++i) {
        srv_worker *w = &pool->workers[i];
        w->pool = pool;
        w->index = i;
        atomic_init(&w->cancel, CANCEL_NONE);
        store_config scfg = {.path = cfg->db_path};
        store_error err;
        if (store_open(&scfg, &w->st, &err) != STORE_OK) {
            snprintf(errbuf, errcap, "worker %zu: %s", i, err.message);
            goto fail;
        }
    }
    for (size_t i = 0; i < pool->n; ++i) {
        srv_worker *w = &pool->workers[i];
        int rc = pthread_create(&w->thread, NULL, worker_main, w);
        if (rc != 0) {
            snprintf(errbuf, errcap, "worker %zu: pthread_create: %s", i, strerror(rc));
            goto fail;
        }
        w->started = 1;
    }
    *out = pool;
    return 0;
fail:
    srv_pool_destroy(pool);
    return -1;
}

void srv_pool_destroy(srv_pool *pool)
{
    if (!pool)
        return;
    srv_slurm_destroy(pool->slurm);
    pthread_mutex_lock(&pool->mu);
    pool->stop = 1;
    for (size_t i = 0; pool->workers && i < pool->n; ++i) {
        if (pool->workers[i].job_id != 0)
            atomic_store(&pool->workers[i].cancel, CANCEL_SHUTDOWN);
    }
    pthread_cond_broadcast(&pool->cv);
    pthread_mutex_unlock(&pool->mu);
    for (size_t i = 0; pool->workers && i < pool->n; ++i) {
        if (pool->workers[i].started)
            pthread_join(pool->workers[i].thread, NULL);
        store_close(pool->workers[i].st);
    }
    free(pool->workers);
    pthread_cond_destroy(&pool->cv);
    pthread_mutex_destroy(&pool->mu);
    free(pool);
}

void srv_pool_notify(srv_pool *pool)
{
    if (pool->slurm) {
        srv_slurm_notify(pool->slurm);
        return;
    }
    pthread_mutex_lock(&pool->mu);
    pool->pending++;
    pthread_cond_signal(&pool->cv);
    pthread_mutex_unlock(&pool->mu);
}

int srv_pool_cancel(srv_pool *pool, int64_t id)
{
    if (pool->slurm) { /* the dispatcher reads the cancel flag and scancels the task */
        srv_slurm_notify(pool->slurm);
        return 1;
    }
    int found = 0;
    pthread_mutex_lock(&pool->mu);
    for (size_t i = 0; i < pool->n; ++i) {
        if (pool->workers[i].job_id == id) {
            int expected = CANCEL_NONE;
            atomic_compare_exchange_strong(&pool->workers[i].cancel, &expected, CANCEL_REQUEST);
            found = 1;
        }
    }
    pthread_mutex_unlock(&pool->mu);
    return found;
}

size_t srv_pool_busy(srv_pool *pool)
{
    if (pool->slurm)
        return srv_slurm_busy(pool->slurm);
    size_t busy = 0;
    pthread_mutex_lock(&pool->mu);
    for (size_t i = 0; i < pool->n; ++i)
        busy += pool->workers[i].job_id != 0;
    pthread_mutex_unlock(&pool->mu);
    return busy;
}

size_t srv_pool_size(const srv_pool *pool)
{
    return pool->n;
}
