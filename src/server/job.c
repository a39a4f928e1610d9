/*
 * job.c — what archsimd's two executors share: the worker pool's threads (pool.c) and the
 * Slurm dispatcher (slurm_exec.c) wait on the same monotonic clock, end a job the same way
 * (srv_job_finish) and report the start-up requeue alike (srv_requeue_report, also main.c's).
 * A leaf: it calls the store and nothing else of the server, so neither executor reaches the
 * other through it.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <time.h>

#include "srv.h"

double srv_mono_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

struct timespec srv_deadline_after(double seconds)
{
    struct timespec until;
    clock_gettime(CLOCK_MONOTONIC, &until);
    double d = seconds > 0 ? seconds : 1.0;
    until.tv_sec += (time_t)d;
    until.tv_nsec += (long)((d - floor(d)) * 1e9);
    if (until.tv_nsec >= 1000000000L) {
        until.tv_sec += 1;
        until.tv_nsec -= 1000000000L;
    }
    return until;
}

void srv_cond_init_monotonic(pthread_cond_t *cv)
{
    pthread_condattr_t attr;
    pthread_condattr_init(&attr);
    pthread_condattr_setclock(&attr, CLOCK_MONOTONIC);
    pthread_cond_init(cv, &attr);
    pthread_condattr_destroy(&attr);
}

void srv_job_finish(store *st, int64_t id, store_job_state state, const store_result *row,
                    const char *code, const char *message, const char *field)
{
    store_error err;
    store_status rc = store_job_finish(st, id, state, row, code, message,
                                       field && field[0] ? field : NULL, &err);
    if (rc != STORE_OK && row) {
        /* The result could not be written (disk full, ...): the job must still end. */
        fprintf(stderr, "archsimd: job %lld: storing the result failed: %s\n", (long long)id,
                err.message);
        rc = store_job_finish(st, id, STORE_JOB_SYSTEM_ERROR, NULL, "store",
                              "the result could not be stored", NULL, &err);
    }
    if (rc != STORE_OK)
        fprintf(stderr, "archsimd: job %lld: finishing failed: %s\n", (long long)id,
                err.message);
}

void srv_requeue_report(size_t requeued, size_t exhausted, int max_attempts)
{
    if (requeued)
        fprintf(stderr, "archsimd: %zu interrupted job(s) back in the queue\n", requeued);
    if (exhausted)
        fprintf(stderr,
                "archsimd: %zu interrupted job(s) ended SYSTEM_ERROR after %d attempts "
                "(--max-attempts)\n",
                exhausted, max_attempts);
}
