/*
 * main.c — archsimd's start-up and shutdown (srv_main), shared by the archsimd binary and
 * `archsim serve`.
 *
 * Order: block SIGINT/SIGTERM in every thread (they are taken by sigwait in the main thread),
 * ignore SIGPIPE; one OpenBLAS thread (parallelism is across jobs); seed jansson; open the
 * database and put RUNNING jobs of a previous life back in the queue; start the workers, then
 * HTTP; announce the port. On a signal: refuse new submits (503), stop HTTP (in-flight requests
 * finish), stop the pool (running jobs return to QUEUED, so nothing accepted is lost), close.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arch.h"
#include "codec.h"
#include "srv.h"

/* OpenBLAS's own entry point (cblas.h of OpenBLAS; not in the reference CBLAS). */
void openblas_set_num_threads(int num_threads);

void srv_config_init(srv_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    snprintf(cfg->listen_host, sizeof cfg->listen_host, "127.0.0.1");
    cfg->port = 8080;
    cfg->db_path = "archsim.db";
    cfg->workers = 2;
    cfg->queue_max = 64;
    cfg->http_threads = 4;
    cfg->body_max = 1u << 20;
    cfg->progress_write_s = 1.0;
    cfg->poll_s = 1.0;
}

static const char usage[] =
    "usage: archsimd [options]\n"
    "  --listen HOST:PORT   IPv4 address and port to bind (default 127.0.0.1:8080; port 0 =\n"
    "                       any free port, printed on stderr)\n"
    "  --db PATH            SQLite database (default archsim.db; created if absent)\n"
    "  --workers N          simulation threads (default 2)\n"
    "  --queue-max N        QUEUED jobs accepted before 503 (default 64)\n"
    "  --http-threads N     HTTP threads (default 4)\n"
    "  --body-max BYTES     request body cap, 413 above it (default 1048576)\n"
    "  --token-file PATH    require 'Authorization: Bearer <first line of PATH>'\n"
    "  --port-file PATH     write the bound port to PATH once listening\n"
    "  --help\n";

static int parse_size(const char *flag, const char *v, size_t lo, size_t hi, size_t *out)
{
    char *end = NULL;
    errno = 0;
    unsigned long long n = v ? strtoull(v, &end, 10) : 0;
    if (!v || end == v || *end || errno || v[0] == '-' || n < lo || n > hi) {
        fprintf(stderr, "archsimd: %s takes an integer in %zu..%zu\n", flag, lo, hi);
        return -1;
    }
    *out = (size_t)n;
    return 0;
}

static int parse_listen(srv_config *cfg, const char *v)
{
    const char *colon = v ? strrchr(v, ':') : NULL;
    if (!colon || (size_t)(colon - v) >= sizeof cfg->listen_host) {
        fprintf(stderr, "archsimd: --listen takes HOST:PORT (e.g. 127.0.0.1:8080)\n");
        return -1;
    }
    size_t port;
    if (parse_size("--listen port", colon + 1, 0, 65535, &port) != 0)
        return -1;
    if (colon == v)
        snprintf(cfg->listen_host, sizeof cfg->listen_host, "127.0.0.1");
    else
        snprintf(cfg->listen_host, sizeof cfg->listen_host, "%.*s", (int)(colon - v), v);
    if (strcmp(cfg->listen_host, "localhost") == 0)
        snprintf(cfg->listen_host, sizeof cfg->listen_host, "127.0.0.1");
    cfg->port = (unsigned)port;
    return 0;
}

static int load_token(srv_config *cfg)
{
    FILE *f = fopen(cfg->token_file, "r");
    if (!f) {
        fprintf(stderr, "archsimd: --token-file %s: %s\n", cfg->token_file, strerror(errno));
        return -1;
    }
    char *line = fgets(cfg->token, sizeof cfg->token, f);
    fclose(f);
    if (line)
        cfg->token[strcspn(cfg->token, "\r\n")] = '\0';
    if (!line || strlen(cfg->token) < 16) {
        fprintf(stderr,
                "archsimd: --token-file %s: the first line must hold a token of at "
                "least 16 characters\n",
                cfg->token_file);
        return -1;
    }
    return 0;
}

int srv_config_parse(srv_config *cfg, int argc, char **argv)
{
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        int rc = 0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            fputs(usage, stdout);
            return 1;
        } else if (strcmp(a, "--listen") == 0) {
            rc = parse_listen(cfg, v);
        } else if (strcmp(a, "--db") == 0) {
            cfg->db_path = v;
            rc = v && v[0] ? 0 : -1;
        } else if (strcmp(a, "--workers") == 0) {
            rc = parse_size(a, v, 1, 256, &cfg->workers);
        } else if (strcmp(a, "--queue-max") == 0) {
            rc = parse_size(a, v, 1, 1000000, &cfg->queue_max);
        } else if (strcmp(a, "--http-threads") == 0) {
            rc = parse_size(a, v, 1, 64, &cfg->http_threads);
        } else if (strcmp(a, "--body-max") == 0) {
            rc = parse_size(a, v, 1024, (size_t)256 << 20, &cfg->body_max);
        } else if (strcmp(a, "--token-file") == 0) {
            cfg->token_file = v;
            rc = v ? 0 : -1;
        } else if (strcmp(a, "--port-file") == 0) {
            cfg->port_file = v;
            rc = v ? 0 : -1;
        } else {
            fprintf(stderr, "archsimd: unknown option '%s'\n%s", a, usage);
            return -1;
        }
        if (rc != 0) {
            if (!v)
                fprintf(stderr, "archsimd: %s needs a value\n", a);
            return -1;
        }
        ++i;
    }
    if (cfg->token_file && load_token(cfg) != 0)
        return -1;
    return 0;
}

static int write_port_file(const char *path, unsigned port)
{
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return -1;
    int ok = fprintf(f, "%u\n", port) > 0;
    ok &= fclose(f) == 0;
    return ok && rename(tmp, path) == 0 ? 0 : -1; /* atomic: readers never see a partial file */
}

int srv_main(int argc, char **argv)
{
    srv_config cfg;
    srv_config_init(&cfg);
    int prc = srv_config_parse(&cfg, argc, argv);
    if (prc != 0)
        return prc > 0 ? 0 : 2;

    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGINT);
    sigaddset(&sigs, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL); /* inherited by every thread created below */
    signal(SIGPIPE, SIG_IGN);
    openblas_set_num_threads(1);
    codec_global_init();

    int status = 1;
    char errbuf[512];
    srv_metrics metrics;
    srv_dbpool db;
    int have_metrics = 0, have_db = 0;
    srv_pool *pool = NULL;
    srv_http *http = NULL;
    srv_ctx ctx = {.cfg = &cfg, .metrics = &metrics, .db = &db};
    atomic_init(&ctx.stopping, 0);

    if (srv_metrics_init(&metrics) != 0) {
        fprintf(stderr, "archsimd: could not initialise metrics\n");
        goto done;
    }
    have_metrics = 1;
    store_error err;
    if (srv_dbpool_init(&db, cfg.db_path, cfg.http_threads, &err) != 0) {
        fprintf(stderr, "archsimd: %s: %s\n", cfg.db_path, err.message);
        goto done;
    }
    have_db = 1;
    size_t requeued = 0;
    store *st = srv_dbpool_borrow(&db);
    store_status src = store_job_requeue_running(st, &requeued, &err);
    srv_dbpool_return(&db, st);
    if (src != STORE_OK) {
        fprintf(stderr, "archsimd: requeue: %s\n", err.message);
        goto done;
    }
    if (requeued)
        fprintf(stderr, "archsimd: %zu interrupted job(s) back in the queue\n", requeued);

    srv_pool_config pcfg = {.db_path = cfg.db_path,
                            .workers = cfg.workers,
                            .progress_write_s = cfg.progress_write_s,
                            .poll_s = cfg.poll_s,
                            .metrics = &metrics};
    if (srv_pool_create(&pcfg, &pool, errbuf, sizeof errbuf) != 0) {
        fprintf(stderr, "archsimd: %s\n", errbuf);
        goto done;
    }
    ctx.pool = pool;
    unsigned port = 0;
    if (srv_http_start(&ctx, &http, &port, errbuf, sizeof errbuf) != 0) {
        fprintf(stderr, "archsimd: %s\n", errbuf);
        goto done;
    }
    fprintf(stderr, "archsimd listening on http://%s:%u (db %s, %zu workers, queue max %zu)\n",
            cfg.listen_host, port, cfg.db_path, cfg.workers, cfg.queue_max);
    if (cfg.port_file && write_port_file(cfg.port_file, port) != 0) {
        fprintf(stderr, "archsimd: --port-file %s: %s\n", cfg.port_file, strerror(errno));
        goto done;
    }

    int sig = 0;
    while (sigwait(&sigs, &sig) != 0) {
    }
    fprintf(stderr, "archsimd: signal %d, shutting down\n", sig);
    status = 0;
done:
    atomic_store(&ctx.stopping, 1);
    srv_http_stop(http);    /* no request is in flight after this */
    srv_pool_destroy(pool); /* running jobs go back to QUEUED */
    if (have_db)
        srv_dbpool_fini(&db);
    if (have_metrics)
        srv_metrics_fini(&metrics);
    if (status == 0)
        fprintf(stderr, "archsimd: stopped\n");
    return status;
}
