/*
 * slurm_exec.c — archsimd's Slurm executor (`archsimd --executor slurm`, docs/slurm.md): the
 * daemon keeps its queue and cache, but instead of running claimed jobs on its own threads it
 * submits them as Slurm array tasks, follows them with `scontrol show job`, takes each finished
 * task's result from its database shard and ends the job with the state the API already has.
 *
 * DESIGN. One dispatcher thread with its own store connection does everything, every poll_s
 * (or at once after srv_pool_notify):
 *   1. track: for every array in flight, `scontrol show job -o ARRAY`; a task in a final Slurm
 *      state is finished (below); an array Slurm no longer knows ends its remaining tasks.
 *   2. progress: each task's DIR/jobs/ID.progress (written by the task about every second),
 *      when it changed, into the job's progress column (GET /v1/jobs/ID shows it).
 *   3. cancel: a job in flight whose cancel was requested (the DB flag that DELETE /v1/jobs
 *      sets) gets `scancel ARRAY_TASK` once.
 *   4. submit: claim up to (throttle - in flight) QUEUED jobs (store_job_claim: RUNNING,
 *      attempts + 1), write DIR/jobs/ID.json (key, canonical scene, lineage, the daemon's wall
 *      budget cap) and a batch file DIR/batches/SEQ.txt naming them, `sbatch --array=0-(k-1)
 *      --job-name=archsimd-SEQ DIR/task.sh BATCH` and write the array id to SEQ.array (the
 *      ledger: both files stay until every task of the batch has ended). A failed sbatch puts
 *      the jobs back in the queue and waits SUBMIT_BACKOFF_S.
 * Start-up (reconcile, before the thread starts and before anything reads the queue): every
 * ledger entry's jobs still RUNNING in the database are adopted with their array task (the
 * array found by SEQ.array, else by its job name), the other RUNNING jobs are requeued
 * (store_job_requeue_running_except), and the first round ends the tasks that ended meanwhile.
 * A task (`archsim _job-task DIR BATCH`) runs its job's scene and writes DIR/jobs/ID.db (one
 * result row, written on node-local scratch and copied whole). Both sides of those files, and
 * of DIR/task.sh and DIR/jobs/ID.progress, are the exec layer's Slurm task protocol
 * (slurm_task.h). Finishing a job reads that row
 * (store_result_check: decoded strictly, key and scene consistent) and ends the job in one
 * transaction with store_job_finish, mapping:
 *   result ok                               COMPLETE (result stored)
 *   engine failure (cvode, wall_budget, ...) NUMERICAL_ERROR, code = status (partial stored)
 *   canceled: Slurm TIMEOUT                 SYSTEM_ERROR slurm_timeout (partial stored)
 *   canceled: scancel / DELETE              CANCELED
 *   no result: CANCELLED                    CANCELED
 *   no result: TIMEOUT, NODE_FAIL, FAILED,  SYSTEM_ERROR slurm_timeout, slurm_node_fail,
 *     OUT_OF_MEMORY, ...                      slurm_failed, ... (message: state, exit code, log)
 *   no result, Slurm forgot the task        SYSTEM_ERROR slurm_lost (sacct is asked first)
 * Shutdown: every task in flight is scancel'ed and its job goes back to QUEUED (as the local
 * pool does), so the next start submits it again; if scancel fails the jobs stay RUNNING with
 * their ledger and the next start adopts them.
 *
 * Threads and locks: mu guards stop, pending and n_inflight (read by srv_pool_busy from HTTP
 * threads); leaf lock, never held across a Slurm command or SQLite. Everything else belongs to
 * the dispatcher thread.
 */
#define _POSIX_C_SOURCE 200809L
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "codec.h"
#include "slurm.h"
#include "slurm_task.h"
#include "srv.h"
#include "store_codec.h"

#define SUBMIT_BACKOFF_S 10.0 /* after a failed sbatch */

typedef struct {
    int64_t job_id;
    char key[65];
    size_t batch; /* index into batches */
    size_t task;  /* array task index */
    double claimed;
    int cancel_sent;
    int done;
    struct timespec progress_mtime; /* of DIR/jobs/ID.progress when last read */
} inflight;

typedef struct {
    char array_id[SLURM_JOBID_MAX];
    long long seq; /* DIR/batches/SEQ.txt and SEQ.array, job name archsimd-SEQ */
    size_t n_tasks;
    size_t remaining;
} batch;

struct srv_slurm {
    srv_pool_config pcfg;
    srv_slurm_config cfg;
    srv_pool *pool; /* the facade handed to on_job_end */
    char dir[PATH_MAX];
    char sbatch[PATH_MAX], scontrol[PATH_MAX], scancel[PATH_MAX];
    char squeue[PATH_MAX], sacct[PATH_MAX]; /* "" when not on PATH (optional) */
    size_t max_array;
    store *st;
    pthread_t thread;
    int started;
    pthread_mutex_t mu; /* guards stop, pending, n_inflight */
    pthread_cond_t cv;
    int stop;
    size_t pending;
    size_t n_inflight;
    /* The dispatcher's own. */
    inflight *jobs;
    size_t n_jobs, cap_jobs;
    batch *batches;
    size_t n_batches, cap_batches;
    unsigned long batch_seq;
    double backoff_until;
};

static void set_inflight(srv_slurm *s, size_t n)
{
    pthread_mutex_lock(&s->mu);
    s->n_inflight = n;
    pthread_mutex_unlock(&s->mu);
}

static size_t count_inflight(const srv_slurm *s)
{
    size_t n = 0;
    for (size_t k = 0; k < s->n_jobs; ++k)
        n += !s->jobs[k].done;
    return n;
}

/* ---------------------------------------------------------------------------------------------
 * Finishing a job.
 * ------------------------------------------------------------------------------------------- */
static void finish_job(srv_slurm *s, inflight *f, store_job_state state, const store_result *row,
                       const char *code, const char *message)
{
    srv_job_finish(s->st, f->job_id, state, row, code, message, NULL);
    f->done = 1;
    if (state != STORE_JOB_QUEUED) {
        srv_metrics_job_done(s->pcfg.metrics, state, srv_mono_now() - f->claimed);
        fprintf(stderr, "archsimd: job %lld %s (Slurm)%s%s\n", (long long)f->job_id,
                store_job_state_name(state), code ? ": " : "", code ? code : "");
        if (s->pcfg.on_job_end)
            s->pcfg.on_job_end(s->pcfg.on_job_end_user, s->pool, s->st);
    }
}

/* "slurm_" + Slurm's state name in lower case ("slurm_node_fail"): the job's error code. */
static void slurm_code(char *code, size_t cap, const char *sname)
{
    snprintf(code, cap, "slurm_%s", sname);
    for (char *c = code; *c; ++c)
        *c = (char)(*c >= 'A' && *c <= 'Z' ? *c - 'A' + 'a' : *c);
}

/* Task f ended in Slurm (info NULL: neither slurmctld nor accounting knows it). */
static void task_ended(srv_slurm *s, inflight *f, const slurm_job_info *info)
{
    char msg[640] = "", code[48];
    const batch *b = &s->batches[f->batch];
    slurm_state sst = info ? info->state : SLURM_OTHER;
    const char *sname = info ? slurm_state_name(sst) : "unknown to Slurm";
    store_result row;
    int have = slurm_task_shard_read(s->dir, (long long)f->job_id, f->key, &row, msg, sizeof msg);
    int cancel_requested = 0;
    store_job job;
    store_error err;
    if (store_job_get(s->st, f->job_id, &job, &err) == STORE_OK) {
        cancel_requested = job.cancel_requested;
        store_job_fini(&job);
    }
    if (have == 1) {
        arch_status ended = arch_status_named(row.status);
        store_job_state state = store_job_state_of(ended);
        if (ended == ARCH_ECANCELED) {
            if (sst == SLURM_TIMEOUT) {
                snprintf(msg, sizeof msg,
                         "Slurm's time limit ended task %s_%zu at t = %.6g tau_d; the partial "
                         "result is stored under the key",
                         b->array_id, f->task, row.t_final);
                finish_job(s, f, STORE_JOB_SYSTEM_ERROR, &row, "slurm_timeout", msg);
            } else if (cancel_requested || sst == SLURM_CANCELLED) {
                finish_job(s, f, STORE_JOB_CANCELED, NULL, "canceled",
                           cancel_requested ? "canceled by request"
                                            : "canceled in Slurm (scancel)");
            } else if (!info) {
                snprintf(msg, sizeof msg,
                         "task %s_%zu was stopped (SIGTERM: scancel or the time limit) at t = "
                         "%.6g tau_d and Slurm no longer knows which; the partial result is "
                         "stored under the key",
                         b->array_id, f->task, row.t_final);
                finish_job(s, f, STORE_JOB_SYSTEM_ERROR, &row, "slurm_lost", msg);
            } else {
                slurm_code(code, sizeof code, sname);
                snprintf(msg, sizeof msg, "task %s_%zu stopped (SIGTERM) and ended %s", b->array_id,
                         f->task, sname);
                finish_job(s, f, STORE_JOB_SYSTEM_ERROR, &row, code, msg);
            }
        } else {
            const char *m = state == STORE_JOB_COMPLETE ? NULL : row.status;
            finish_job(s, f, state, &row, m, m ? "the run ended with this status" : NULL);
        }
        store_result_fini(&row);
        return;
    }
    if (have == 0 && (sst == SLURM_CANCELLED || cancel_requested)) {
        finish_job(s, f, STORE_JOB_CANCELED, NULL, "canceled",
                   cancel_requested ? "canceled by request" : "canceled in Slurm (scancel)");
        return;
    }
    if (!info)
        snprintf(code, sizeof code, "slurm_lost");
    else
        slurm_code(code, sizeof code, sname);
    if (have == 0)
        snprintf(msg, sizeof msg,
                 "Slurm task %s_%zu ended %s (exit %d, signal %d) without a result; its log is "
                 "%.200s/logs/%s_%zu.out",
                 b->array_id, f->task, sname, info ? info->exit_code : -1,
                 info ? info->exit_signal : -1, s->dir, b->array_id, f->task);
    finish_job(s, f, STORE_JOB_SYSTEM_ERROR, NULL, code, msg);
}

/* ---------------------------------------------------------------------------------------------
 * The ledger: DIR/batches/SEQ.txt (the batch's job ids, one per task; the task reads its line)
 * and SEQ.array (the array's Slurm id, written once sbatch answered). Both stay while a task of
 * the batch is in flight, so a daemon started after a crash finds its arrays again (reconcile).
 * ------------------------------------------------------------------------------------------- */
static void ledger_path(const srv_slurm *s, long long seq, const char *ext, char *out, size_t cap)
{
    snprintf(out, cap, "%s/batches/%lld.%s", s->dir, seq, ext);
}

static void ledger_drop(const srv_slurm *s, const batch *b)
{
    char path[PATH_MAX + 64];
    ledger_path(s, b->seq, "array", path, sizeof path);
    unlink(path);
    ledger_path(s, b->seq, "txt", path, sizeof path);
    unlink(path);
}

/* ---------------------------------------------------------------------------------------------
 * The steps of a round.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    slurm_job_info *tasks; /* [n_tasks] */
    int *seen;
    size_t n_tasks;
    /* The record of the tasks Slurm has not split off: a pending range ("ArrayTaskId=3-9"),
     * or, once such a range was canceled before it ever ran, one record in a final state whose
     * ArrayTaskId is no task (4294967294). It stands for every task not seen on its own. */
    slurm_job_info rest;
    int have_rest;
} array_view;

static void note_task(void *user, const slurm_job_info *info)
{
    array_view *v = user;
    if (info->array_task >= 0 && (size_t)info->array_task < v->n_tasks) {
        v->tasks[info->array_task] = *info;
        v->seen[info->array_task] = 1;
    } else {
        v->rest = *info;
        v->have_rest = 1;
    }
}

static void track(srv_slurm *s)
{
    for (size_t bi = 0; bi < s->n_batches; ++bi) {
        batch *b = &s->batches[bi];
        if (b->remaining == 0)
            continue;
        array_view v = {.tasks = calloc(b->n_tasks, sizeof *v.tasks),
                        .seen = calloc(b->n_tasks, sizeof *v.seen),
                        .n_tasks = b->n_tasks};
        char err[512];
        size_t n = 0;
        if (!v.tasks || !v.seen ||
            slurm_job_query(s->scontrol, b->array_id, note_task, &v, &n, err, sizeof err) != 0) {
            if (v.tasks && v.seen)
                fprintf(stderr, "archsimd: Slurm array %s: %s\n", b->array_id, err);
            free(v.tasks);
            free(v.seen);
            continue;
        }
        /* The whole array has left slurmctld's memory (MinJobAge; a daemon that was down long):
         * Slurm's accounting, where there is one, still says how each task ended. */
        if (n == 0 && s->sacct[0] &&
            slurm_acct_query(s->sacct, b->array_id, note_task, &v, &n, err, sizeof err) != 0) {
            fprintf(stderr, "archsimd: Slurm array %s is no longer in slurmctld and sacct failed "
                            "(%s): its tasks end by their shards\n", b->array_id, err);
            n = 0;
        }
        for (size_t k = 0; k < s->n_jobs; ++k) {
            inflight *f = &s->jobs[k];
            if (f->done || f->batch != bi)
                continue;
            const slurm_job_info *info = v.seen[f->task] ? &v.tasks[f->task]
                                         : v.have_rest     ? &v.rest
                                                           : NULL;
            if (n == 0) /* neither slurmctld nor accounting has the array */
                task_ended(s, f, NULL);
            else if (info && slurm_state_is_final(info->state))
                task_ended(s, f, info);
            if (f->done)
                b->remaining--;
        }
        if (b->remaining == 0)
            ledger_drop(s, b);
        free(v.tasks);
        free(v.seen);
    }
}

/* The progress each running task wrote (DIR/jobs/ID.progress, rewritten whole about every
 * second by `archsim _job-task`) into its job's row, where GET /v1/jobs/ID serves it: read when
 * the file changed, and only an object of sane size is stored. */
static void progress(srv_slurm *s)
{
    for (size_t k = 0; k < s->n_jobs; ++k) {
        inflight *f = &s->jobs[k];
        char text[1024];
        if (f->done || !slurm_task_progress_read(s->dir, (long long)f->job_id,
                                                 &f->progress_mtime, text, sizeof text))
            continue;
        store_error err;
        if (store_job_progress(s->st, f->job_id, text, NULL, &err) != STORE_OK &&
            err.code != STORE_ENOTFOUND)
            fprintf(stderr, "archsimd: job %lld: progress: %s\n", (long long)f->job_id,
                    err.message);
    }
}

static void cancels(srv_slurm *s)
{
    for (size_t k = 0; k < s->n_jobs; ++k) {
        inflight *f = &s->jobs[k];
        if (f->done || f->cancel_sent)
            continue;
        store_job job;
        store_error err;
        if (store_job_get(s->st, f->job_id, &job, &err) != STORE_OK)
            continue;
        int flagged = job.cancel_requested;
        store_job_fini(&job);
        if (!flagged)
            continue;
        char id[2 * SLURM_JOBID_MAX], msg[512];
        snprintf(id, sizeof id, "%s_%zu", s->batches[f->batch].array_id, f->task);
        const char *ids[] = {id};
        if (slurm_cancel(s->scancel, ids, 1, msg, sizeof msg) != 0)
            fprintf(stderr, "archsimd: job %lld: %s\n", (long long)f->job_id, msg);
        f->cancel_sent = 1;
    }
}

static int grow(void **arr, size_t *cap, size_t need, size_t size)
{
    if (need <= *cap)
        return 0;
    size_t c = *cap ? 2 * *cap : 16;
    while (c < need)
        c *= 2;
    void *p = realloc(*arr, c * size);
    if (!p)
        return -1;
    *arr = p;
    *cap = c;
    return 0;
}

/* The job file of a claimed job: its key, canonical scene, lineage and wall budget cap. */
static int job_file(srv_slurm *s, const store_job *job, char *msg, size_t cap)
{
    arch_scene sc;
    arch_error aerr;
    arch_error_clear(&aerr);
    if (codec_scene_from_text(job->scene, strlen(job->scene), &sc, &aerr) != ARCH_OK) {
        snprintf(msg, cap, "stored scene does not decode: %s", aerr.message);
        return -1;
    }
    double budget = srv_job_wall_budget(sc.run.wall_budget, s->pcfg.daemon);
    arch_scene_fini(&sc);
    return slurm_task_spec_write(s->dir, (long long)job->id, job->key, job->scene, job->lineage,
                                 budget, msg, cap);
}

static void submit(srv_slurm *s)
{
    if (srv_mono_now() < s->backoff_until)
        return;
    size_t busy = count_inflight(s);
    if (busy >= s->cfg.throttle)
        return;
    size_t room = s->cfg.throttle - busy;
    if (room > s->max_array)
        room = s->max_array;
    if (grow((void **)&s->jobs, &s->cap_jobs, s->n_jobs + room, sizeof *s->jobs) != 0 ||
        grow((void **)&s->batches, &s->cap_batches, s->n_batches + 1, sizeof *s->batches) != 0)
        return;
    size_t first = s->n_jobs, k = 0;
    char *list = calloc(room, 24);
    if (!list)
        return;
    size_t used = 0;
    while (k < room) {
        store_job job;
        store_error err;
        if (store_job_claim(s->st, &job, &err) != STORE_OK)
            break;
        char msg[512];
        inflight *f = &s->jobs[first + k];
        *f = (inflight){.job_id = job.id, .batch = s->n_batches, .task = k, .claimed = srv_mono_now()};
        memcpy(f->key, job.key, sizeof f->key);
        if (job_file(s, &job, msg, sizeof msg) != 0) {
            finish_job(s, f, STORE_JOB_SYSTEM_ERROR, NULL, "slurm_submit", msg);
        } else {
            used += (size_t)sprintf(list + used, "%lld\n", (long long)job.id);
            ++k;
        }
        store_job_fini(&job);
    }
    if (k == 0) {
        free(list);
        return;
    }
    char bfile[PATH_MAX + 64], out[PATH_MAX + 32], task[PATH_MAX + 16], err[1024], name[48];
    batch *b = &s->batches[s->n_batches];
    long long seq = (long long)time(NULL) * 1000 + (long long)(s->batch_seq++ % 1000);
    *b = (batch){.seq = seq, .n_tasks = k, .remaining = k};
    ledger_path(s, seq, "txt", bfile, sizeof bfile);
    snprintf(name, sizeof name, "archsimd-%lld", seq); /* found by name after a crash */
    int rc = slurm_task_write_file(bfile, list, 0644);
    snprintf(out, sizeof out, "%s/logs/%%A_%%a.out", s->dir);
    snprintf(task, sizeof task, "%s/task.sh", s->dir);
    slurm_submit_opts o = {.sbatch = s->sbatch,
                           .script = task,
                           .script_arg = bfile,
                           .array_n = k,
                           .partition = s->cfg.partition,
                           .time_limit = s->cfg.time_limit,
                           .job_name = name,
                           .output = out};
    if (rc == 0)
        rc = slurm_submit(&o, b->array_id, err, sizeof err);
    else
        snprintf(err, sizeof err, "%.300s: %s", bfile, strerror(errno));
    free(list);
    if (rc == 0) {
        char afile[PATH_MAX + 64], text[SLURM_JOBID_MAX + 2];
        ledger_path(s, seq, "array", afile, sizeof afile);
        snprintf(text, sizeof text, "%s\n", b->array_id);
        if (slurm_task_write_file(afile, text, 0644) != 0) /* found by its name after a crash */
            fprintf(stderr, "archsimd: %s: %s\n", afile, strerror(errno));
    } else {
        unlink(bfile);
    }
    if (rc != 0) {
        fprintf(stderr, "archsimd: submitting %zu job(s) to Slurm failed: %s; back in the queue, "
                        "trying again in %.0f s\n",
                k, err, SUBMIT_BACKOFF_S);
        for (size_t j = 0; j < k; ++j) {
            inflight *f = &s->jobs[first + j];
            if (!f->done)
                finish_job(s, f, STORE_JOB_QUEUED, NULL, NULL, NULL);
        }
        s->n_jobs = first;
        s->backoff_until = srv_mono_now() + SUBMIT_BACKOFF_S;
        return;
    }
    s->n_jobs = first + k;
    s->n_batches++;
    fprintf(stderr, "archsimd: %zu job(s) submitted as Slurm array %s\n", k, b->array_id);
}

/* Drop the finished jobs and batches from the tables (indices of batches are kept while a job
 * refers to them: batches are dropped only when nothing is in flight). */
static void compact(srv_slurm *s)
{
    size_t w = 0;
    for (size_t k = 0; k < s->n_jobs; ++k)
        if (!s->jobs[k].done)
            s->jobs[w++] = s->jobs[k];
    s->n_jobs = w;
    if (w == 0)
        s->n_batches = 0;
}

/* ---------------------------------------------------------------------------------------------
 * The dispatcher thread.
 * ------------------------------------------------------------------------------------------- */
static int wait_round(srv_slurm *s)
{
    struct timespec until = srv_deadline_after(s->pcfg.poll_s);
    pthread_mutex_lock(&s->mu);
    while (!s->stop && s->pending == 0)
        if (pthread_cond_timedwait(&s->cv, &s->mu, &until) == ETIMEDOUT)
            break;
    s->pending = 0;
    int stop = s->stop;
    pthread_mutex_unlock(&s->mu);
    return stop;
}

static void *dispatcher_main(void *arg)
{
    srv_slurm *s = arg;
    for (;;) {
        track(s);
        progress(s);
        cancels(s);
        pthread_mutex_lock(&s->mu);
        int stop = s->stop;
        pthread_mutex_unlock(&s->mu);
        if (stop)
            break;
        submit(s);
        compact(s);
        set_inflight(s, count_inflight(s));
        if (wait_round(s))
            break;
    }
    /* Shutdown: what is in flight is canceled in Slurm and goes back to the queue. When scancel
     * fails the tasks may still run: their jobs stay RUNNING and the ledger stays, so that the
     * next start adopts them (reconcile) instead of running them a second time. */
    size_t n = 0;
    char(*ids)[2 * SLURM_JOBID_MAX] = calloc(s->n_jobs ? s->n_jobs : 1, sizeof *ids);
    const char **list = calloc(s->n_jobs ? s->n_jobs : 1, sizeof *list);
    for (size_t k = 0; ids && list && k < s->n_jobs; ++k) {
        inflight *f = &s->jobs[k];
        if (f->done)
            continue;
        snprintf(ids[n], sizeof ids[n], "%s_%zu", s->batches[f->batch].array_id, f->task);
        list[n] = ids[n];
        ++n;
    }
    char err[512] = "out of memory";
    if (!ids || !list || (n > 0 && slurm_cancel(s->scancel, list, n, err, sizeof err) != 0)) {
        fprintf(stderr, "archsimd: shutdown: %s; %zu job(s) left RUNNING with their Slurm tasks "
                        "(the next start adopts them)\n", err, count_inflight(s));
    } else {
        for (size_t k = 0; k < s->n_jobs; ++k)
            if (!s->jobs[k].done)
                finish_job(s, &s->jobs[k], STORE_JOB_QUEUED, NULL, NULL, NULL);
        for (size_t bi = 0; bi < s->n_batches; ++bi)
            if (s->batches[bi].remaining > 0)
                ledger_drop(s, &s->batches[bi]);
        if (n > 0)
            fprintf(stderr, "archsimd: shutdown: %zu Slurm task(s) canceled, their jobs back to "
                            "QUEUED\n", n);
    }
    free(ids);
    free(list);
    set_inflight(s, 0);
    return NULL;
}

/* ---------------------------------------------------------------------------------------------
 * Start-up: the arrays an earlier daemon submitted (its ledger), adopted before anything else
 * reads the queue. A job of the ledger still RUNNING in the database is followed again as if
 * this daemon had submitted it: its task, pending or running, goes on and its shard is
 * collected when it ends; a task that ended while no daemon was there ends its job at the first
 * round (track: slurmctld, else accounting, else the shard alone). Every other RUNNING job (its
 * batch never reached Slurm) is requeued as after any crash (store_job_requeue_running_except:
 * --max-attempts, a requested cancel).
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    srv_slurm *s;
    size_t batch;
} adopt_ctx;

/* Line i of a batch file names job id: adopt it if it is still RUNNING. */
static int adopt_job(adopt_ctx *a, size_t i, int64_t id)
{
    srv_slurm *s = a->s;
    store_job job;
    store_error err;
    if (store_job_get(s->st, id, &job, &err) != STORE_OK)
        return 0;
    int running = job.state == STORE_JOB_RUNNING;
    if (running && grow((void **)&s->jobs, &s->cap_jobs, s->n_jobs + 1, sizeof *s->jobs) == 0) {
        inflight *f = &s->jobs[s->n_jobs++];
        *f = (inflight){.job_id = id, .batch = a->batch, .task = i, .claimed = srv_mono_now()};
        memcpy(f->key, job.key, sizeof f->key);
        s->batches[a->batch].remaining++;
    }
    store_job_fini(&job);
    return running;
}

/* One ledger entry SEQ: its array id (SEQ.array, else by the job name: the daemon died between
 * sbatch and writing SEQ.array) and the RUNNING jobs among its lines. */
static void adopt_batch(srv_slurm *s, long long seq)
{
    char path[PATH_MAX + 64], name[48], err[512], line[64];
    batch b = {.seq = seq};
    ledger_path(s, seq, "array", path, sizeof path);
    FILE *fp = fopen(path, "r");
    if (fp && fgets(line, sizeof line, fp) && strspn(line, "0123456789") > 0)
        snprintf(b.array_id, sizeof b.array_id, "%.*s", (int)strspn(line, "0123456789"), line);
    if (fp)
        fclose(fp);
    snprintf(name, sizeof name, "archsimd-%lld", seq);
    if (!b.array_id[0] && s->squeue[0]) {
        int rc = slurm_job_by_name(s->squeue, name, b.array_id, err, sizeof err);
        if (rc < 0)
            fprintf(stderr, "archsimd: batch %lld: looking for job %s: %s\n", seq, name, err);
        if (rc != 0)
            b.array_id[0] = '\0';
    }
    if (!b.array_id[0]) { /* never reached Slurm: its jobs are requeued */
        ledger_drop(s, &b);
        return;
    }
    if (grow((void **)&s->batches, &s->cap_batches, s->n_batches + 1, sizeof *s->batches) != 0)
        return;
    ledger_path(s, seq, "txt", path, sizeof path);
    fp = fopen(path, "r");
    size_t bi = s->n_batches;
    s->batches[bi] = b;
    adopt_ctx a = {.s = s, .batch = bi};
    size_t i = 0;
    while (fp && fgets(line, sizeof line, fp)) {
        long long id = strtoll(line, NULL, 10);
        if (id > 0)
            adopt_job(&a, i, id);
        ++i;
    }
    if (fp)
        fclose(fp);
    s->batches[bi].n_tasks = i;
    if (s->batches[bi].remaining == 0) {
        ledger_drop(s, &s->batches[bi]);
        return;
    }
    s->n_batches++;
    fprintf(stderr, "archsimd: adopted %zu job(s) of Slurm array %s (%s), submitted before the "
                    "last stop\n",
            s->batches[bi].remaining, b.array_id, name);
}

static int reconcile(srv_slurm *s, char *errbuf, size_t errcap)
{
    char dir[PATH_MAX + 16];
    snprintf(dir, sizeof dir, "%s/batches", s->dir);
    DIR *d = opendir(dir);
    if (!d) {
        snprintf(errbuf, errcap, "--slurm-dir: %s: %s", dir, strerror(errno));
        return -1;
    }
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        char *end = NULL;
        long long seq = strtoll(e->d_name, &end, 10);
        if (end != e->d_name && seq > 0 && strcmp(end, ".txt") == 0)
            adopt_batch(s, seq);
    }
    closedir(d);
    int64_t *keep = calloc(s->n_jobs ? s->n_jobs : 1, sizeof *keep);
    if (!keep) {
        snprintf(errbuf, errcap, "Slurm executor: out of memory");
        return -1;
    }
    for (size_t k = 0; k < s->n_jobs; ++k)
        keep[k] = s->jobs[k].job_id;
    size_t requeued = 0, exhausted = 0;
    int max_attempts = s->pcfg.daemon ? s->pcfg.daemon->max_attempts : 0;
    store_error err;
    store_status rc = store_job_requeue_running_except(s->st, max_attempts, keep, s->n_jobs,
                                                       &requeued, &exhausted, &err);
    free(keep);
    if (rc != STORE_OK) {
        snprintf(errbuf, errcap, "requeue: %s", err.message);
        return -1;
    }
    srv_requeue_report(requeued, exhausted, max_attempts);
    set_inflight(s, count_inflight(s));
    return 0;
}

/* mkdir -p of one level under s->dir. */
static int make_sub(const srv_slurm *s, const char *name, char *errbuf, size_t errcap)
{
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/%s", s->dir, name);
    if (mkdir(path, 0755) != 0 && errno != EEXIST) {
        snprintf(errbuf, errcap, "--slurm-dir: %s: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

int srv_slurm_create(const srv_pool_config *pcfg, const srv_slurm_config *scfg, srv_pool *pool,
                     srv_slurm **out, char *errbuf, size_t errcap)
{
    *out = NULL;
    srv_slurm *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(errbuf, errcap, "Slurm executor: out of memory");
        return -1;
    }
    s->pcfg = *pcfg;
    s->cfg = *scfg;
    s->pool = pool;
    pthread_mutex_init(&s->mu, NULL);
    srv_cond_init_monotonic(&s->cv);
    char err[1024];
    if (slurm_find("sbatch", s->sbatch, sizeof s->sbatch, err, sizeof err) != 0 ||
        slurm_find("scontrol", s->scontrol, sizeof s->scontrol, err, sizeof err) != 0 ||
        slurm_find("scancel", s->scancel, sizeof s->scancel, err, sizeof err) != 0) {
        snprintf(errbuf, errcap, "--executor slurm: %s", err);
        goto fail;
    }
    /* Optional: squeue finds an array by name after a crash, sacct one slurmctld forgot. */
    if (slurm_find("squeue", s->squeue, sizeof s->squeue, err, sizeof err) != 0)
        s->squeue[0] = '\0';
    if (slurm_find("sacct", s->sacct, sizeof s->sacct, err, sizeof err) != 0)
        s->sacct[0] = '\0';
    if (slurm_max_array_size(s->scontrol, &s->max_array, err, sizeof err) != 0) {
        snprintf(errbuf, errcap, "--executor slurm: Slurm is not reachable: %s", err);
        goto fail;
    }
    if (access(scfg->archsim, X_OK) != 0) {
        snprintf(errbuf, errcap, "--slurm-archsim %s: %s (the program the tasks run)",
                 scfg->archsim, strerror(errno));
        goto fail;
    }
    if (mkdir(scfg->dir, 0755) != 0 && errno != EEXIST) {
        snprintf(errbuf, errcap, "--slurm-dir %s: %s", scfg->dir, strerror(errno));
        goto fail;
    }
    if (!realpath(scfg->dir, s->dir)) {
        snprintf(errbuf, errcap, "--slurm-dir %s: %s", scfg->dir, strerror(errno));
        goto fail;
    }
    if (make_sub(s, "jobs", errbuf, errcap) || make_sub(s, "batches", errbuf, errcap) ||
        make_sub(s, "logs", errbuf, errcap))
        goto fail;
    if (slurm_task_script_write(s->dir, scfg->archsim, err, sizeof err) != 0) {
        snprintf(errbuf, errcap, "--slurm-dir: %s", err);
        goto fail;
    }
    store_config cfg = {.path = pcfg->db_path};
    store_error serr;
    if (store_open(&cfg, &s->st, &serr) != STORE_OK) {
        snprintf(errbuf, errcap, "Slurm executor: %s", serr.message);
        goto fail;
    }
    if (reconcile(s, errbuf, errcap) != 0)
        goto fail;
    int rc = pthread_create(&s->thread, NULL, dispatcher_main, s);
    if (rc != 0) {
        snprintf(errbuf, errcap, "Slurm executor: pthread_create: %s", strerror(rc));
        goto fail;
    }
    s->started = 1;
    fprintf(stderr, "archsimd: executor slurm: at most %zu tasks in flight, MaxArraySize %zu, "
                    "files in %s\n",
            s->cfg.throttle, s->max_array, s->dir);
    *out = s;
    return 0;
fail:
    srv_slurm_destroy(s);
    return -1;
}

void srv_slurm_destroy(srv_slurm *s)
{
    if (!s)
        return;
    pthread_mutex_lock(&s->mu);
    s->stop = 1;
    pthread_cond_broadcast(&s->cv);
    pthread_mutex_unlock(&s->mu);
    if (s->started)
        pthread_join(s->thread, NULL);
    store_close(s->st);
    free(s->jobs);
    free(s->batches);
    pthread_cond_destroy(&s->cv);
    pthread_mutex_destroy(&s->mu);
    free(s);
}

void srv_slurm_notify(srv_slurm *s)
{
    pthread_mutex_lock(&s->mu);
    s->pending++;
    pthread_cond_signal(&s->cv);
    pthread_mutex_unlock(&s->mu);
}

size_t srv_slurm_busy(srv_slurm *s)
{
    pthread_mutex_lock(&s->mu);
    size_t n = s->n_inflight;
    pthread_mutex_unlock(&s->mu);
    return n;
}
