/*
 * metrics.c — counters behind GET /metrics, rendered in the Prometheus text format 0.0.4.
 * Gauges that live in the database (jobs by state, results cached) come from store_get_stats
 * at render time; counters that only this process sees (cache hits, job wall times) live here.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "srv.h"

/* Upper bounds (seconds) of the job wall-time histogram buckets. */
static const double wall_bounds[SRV_WALL_BUCKETS] = {0.1, 0.5, 1, 2, 5, 10, 30, 60, 300, 1800};

int srv_metrics_init(srv_metrics *m)
{
    memset(m, 0, sizeof *m);
    return pthread_mutex_init(&m->mu, NULL) == 0 ? 0 : -1;
}

void srv_metrics_fini(srv_metrics *m)
{
    if (m)
        pthread_mutex_destroy(&m->mu);
}

void srv_metrics_submit(srv_metrics *m, store_submit_outcome outcome)
{
    pthread_mutex_lock(&m->mu);
    if (outcome == STORE_SUBMIT_CACHED)
        m->c.cache_hits++;
    else
        m->c.cache_misses++;
    if (outcome == STORE_SUBMIT_DUPLICATE)
        m->c.deduplicated++;
    pthread_mutex_unlock(&m->mu);
}

void srv_metrics_job_done(srv_metrics *m, store_job_state state, double wall_s)
{
    size_t b = 0;
    while (b < SRV_WALL_BUCKETS && wall_s > wall_bounds[b])
        ++b;
    pthread_mutex_lock(&m->mu);
    if ((int)state >= 0 && state < STORE_JOB_STATE_COUNT)
        m->c.jobs_finished[state]++;
    m->c.wall_bucket[b]++;
    m->c.wall_sum += wall_s;
    m->c.wall_count++;
    pthread_mutex_unlock(&m->mu);
}

void srv_metrics_http(srv_metrics *m, unsigned status)
{
    pthread_mutex_lock(&m->mu);
    m->c.http_requests++;
    if (status >= 400)
        m->c.http_errors++;
    pthread_mutex_unlock(&m->mu);
}

typedef struct {
    char *buf;
    size_t len, cap;
    int oom;
} text_buf;

static void tb_printf(text_buf *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void tb_printf(text_buf *t, const char *fmt, ...)
{
    if (t->oom)
        return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(t->buf + t->len, t->cap - t->len, fmt, ap);
        va_end(ap);
        if (n < 0) {
            t->oom = 1;
            return;
        }
        if ((size_t)n < t->cap - t->len) {
            t->len += (size_t)n;
            return;
        }
        size_t cap = (t->cap + (size_t)n + 1) * 2;
        char *nb = realloc(t->buf, cap);
        if (!nb) {
            t->oom = 1;
            return;
        }
        t->buf = nb;
        t->cap = cap;
    }
}

char *srv_metrics_render(srv_metrics *m, const store_stats *stats, size_t workers, size_t busy)
{
    srv_counters c;
    pthread_mutex_lock(&m->mu);
    c = m->c;
    pthread_mutex_unlock(&m->mu);

    text_buf t = {.buf = malloc(4096), .cap = 4096};
    if (!t.buf)
        return NULL;
    t.buf[0] = '\0';
    tb_printf(&t,
              "# HELP archsim_jobs Jobs in the database by state.\n# TYPE archsim_jobs gauge\n");
    for (int s = 0; s < STORE_JOB_STATE_COUNT; ++s)
        tb_printf(&t, "archsim_jobs{state=\"%s\"} %zu\n", store_job_state_name((store_job_state)s),
                  stats->jobs[s]);
    tb_printf(&t,
              "# HELP archsim_queue_length Jobs waiting for a worker.\n"
              "# TYPE archsim_queue_length gauge\narchsim_queue_length %zu\n",
              stats->jobs[STORE_JOB_QUEUED]);
    tb_printf(&t,
              "# HELP archsim_results_cached Results in the cache (any status).\n"
              "# TYPE archsim_results_cached gauge\narchsim_results_cached %zu\n",
              stats->results);
    tb_printf(&t,
              "# HELP archsim_workers Worker threads.\n# TYPE archsim_workers gauge\n"
              "archsim_workers %zu\n",
              workers);
    tb_printf(&t,
              "# HELP archsim_workers_busy Workers running a job.\n"
              "# TYPE archsim_workers_busy gauge\narchsim_workers_busy %zu\n",
              busy);
    tb_printf(&t,
              "# HELP archsim_cache_hits_total Submits answered from the cache.\n"
              "# TYPE archsim_cache_hits_total counter\narchsim_cache_hits_total %llu\n",
              (unsigned long long)c.cache_hits);
    tb_printf(&t,
              "# HELP archsim_cache_misses_total Submits not in the cache (new or deduplicated).\n"
              "# TYPE archsim_cache_misses_total counter\narchsim_cache_misses_total %llu\n",
              (unsigned long long)c.cache_misses);
    tb_printf(&t,
              "# HELP archsim_jobs_deduplicated_total Submits that joined an active job.\n"
              "# TYPE archsim_jobs_deduplicated_total counter\n"
              "archsim_jobs_deduplicated_total %llu\n",
              (unsigned long long)c.deduplicated);
    uint64_t lookups = c.cache_hits + c.cache_misses;
    tb_printf(&t,
              "# HELP archsim_cache_hit_ratio Cache hits over submits since start.\n"
              "# TYPE archsim_cache_hit_ratio gauge\narchsim_cache_hit_ratio %.6g\n",
              lookups ? (double)c.cache_hits / (double)lookups : 0.0);
    tb_printf(&t, "# HELP archsim_jobs_finished_total Jobs this process finished, by state.\n"
                  "# TYPE archsim_jobs_finished_total counter\n");
    for (int s = STORE_JOB_COMPLETE; s < STORE_JOB_STATE_COUNT; ++s)
        tb_printf(&t, "archsim_jobs_finished_total{state=\"%s\"} %llu\n",
                  store_job_state_name((store_job_state)s), (unsigned long long)c.jobs_finished[s]);
    tb_printf(&t, "# HELP archsim_job_wall_seconds Wall time of finished jobs.\n"
                  "# TYPE archsim_job_wall_seconds histogram\n");
    uint64_t cum = 0;
    for (size_t b = 0; b < SRV_WALL_BUCKETS; ++b) {
        cum += c.wall_bucket[b];
        tb_printf(&t, "archsim_job_wall_seconds_bucket{le=\"%g\"} %llu\n", wall_bounds[b],
                  (unsigned long long)cum);
    }
    cum += c.wall_bucket[SRV_WALL_BUCKETS];
    tb_printf(&t, "archsim_job_wall_seconds_bucket{le=\"+Inf\"} %llu\n", (unsigned long long)cum);
    tb_printf(&t, "archsim_job_wall_seconds_sum %.6g\narchsim_job_wall_seconds_count %llu\n",
              c.wall_sum, (unsigned long long)c.wall_count);
    tb_printf(&t,
              "# HELP archsim_http_requests_total HTTP requests answered.\n"
              "# TYPE archsim_http_requests_total counter\narchsim_http_requests_total %llu\n",
              (unsigned long long)c.http_requests);
    tb_printf(&t,
              "# HELP archsim_http_errors_total HTTP replies with status >= 400.\n"
              "# TYPE archsim_http_errors_total counter\narchsim_http_errors_total %llu\n",
              (unsigned long long)c.http_errors);
    if (t.oom) {
        free(t.buf);
        return NULL;
    }
    return t.buf;
}
