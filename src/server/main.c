/*
 * main.c — archsimd's start-up and shutdown (srv_main), shared by the archsimd binary and
 * `archsim serve`.
 *
 * Order: block SIGINT/SIGTERM in every thread (they are taken by sigwait in the main thread),
 * ignore SIGPIPE; one OpenBLAS thread (parallelism is across jobs); seed jansson; take the
 * database's owner lock (one daemon per database), open it and put RUNNING jobs of a previous
 * life back in the queue (or end them after max_attempts); start the workers, then
 * HTTP; announce the port. On a signal: refuse new submits (503), stop HTTP (in-flight requests
 * finish), stop the pool (running jobs return to QUEUED, so nothing accepted is lost), close.
 */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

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
    cfg->max_attempts = 3;
    cfg->result_max = (size_t)128 << 20;
    cfg->work_max = SRV_WORK_MAX_DEFAULT;
    cfg->job_wall_max = 3600;
    cfg->conn_max = 4000;
    cfg->per_ip_max = 64;
    cfg->header_timeout_s = 10;
    cfg->body_timeout_s = 30;
    cfg->body_budget = (size_t)64 << 20;
    cfg->slurm.throttle = 64;
}

static const char usage[] =
    "usage: archsimd [options]\n"
    "  --listen HOST:PORT   address and port to bind (default 127.0.0.1:8080, which also binds\n"
    "                       [::1] on the same port; IPv6 as [ADDR]:PORT; port 0 = any free\n"
    "                       port, printed on stderr). A non-loopback address needs\n"
    "                       --token-file (or --insecure-no-token)\n"
    "  --db PATH            SQLite database (default archsim.db; created if absent)\n"
    "  --workers N          simulation threads (default 2)\n"
    "  --queue-max N        QUEUED jobs accepted before 503 (default 64)\n"
    "  --http-threads N     HTTP threads (default 4)\n"
    "  --body-max BYTES     request body cap, 413 above it (default 1048576)\n"
    "  --token-file PATH    require 'Authorization: Bearer TOKEN', TOKEN = the file's first\n"
    "                       line without surrounding whitespace (16..1024 characters); the\n"
    "                       file must not be readable or writable by group or others\n"
    "  --insecure-no-token  allow a non-loopback --listen without a token: anyone who can\n"
    "                       reach the port may submit jobs and read every result\n"
    "  --port-file PATH     write the bound port to PATH once listening\n"
    "  --conn-max N         connections open at once; beyond, 503 (default 4000)\n"
    "  --conn-per-ip N      connections from one client address; beyond, 429 (default 64)\n"
    "  --header-timeout S   seconds from connect to a complete request head (default 10)\n"
    "  --body-timeout S     seconds from the head to a complete body (default 30)\n"
    "  --body-budget BYTES  request body bytes in flight over all connections; beyond, 503\n"
    "                       (default 67108864)\n"
    "  --result-max BYTES   a scene whose samples could exceed BYTES as JSON is refused (400,\n"
    "                       field run.output_dt; default 134217728)\n"
    "  --work-max W         a scene with (Q + 6 head_nf^2)^2 t_end above W is refused (400,\n"
    "                       field run.t_end; default 314572800)\n"
    "  --job-wall-max S     wall seconds a job may run, capping run.wall_budget (default 3600;\n"
    "                       0 = the scene's own budget only)\n"
    "  --max-attempts N     a job the daemon died under N times ends SYSTEM_ERROR instead of\n"
    "                       being retried at the next start (default 3; 0 = no limit)\n"
    "  --executor local|slurm  who runs the jobs: the worker threads (default), or Slurm\n"
    "                       array tasks submitted by the daemon (docs/slurm.md)\n"
    "  --slurm-dir DIR      work directory the compute nodes see (default DB.slurm)\n"
    "  --slurm-archsim PATH the archsim program the tasks run (default: next to archsimd)\n"
    "  --slurm-partition P  --slurm-time T   sbatch --partition / --time of the tasks\n"
    "  --slurm-throttle N   Slurm tasks in flight at most (default 64)\n"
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

/* HOST:PORT, [V6]:PORT or :PORT (loopback). "localhost" is 127.0.0.1. */
static int parse_listen(srv_config *cfg, const char *v)
{
    const char *colon = v ? strrchr(v, ':') : NULL;
    const char *host = v;
    size_t host_len = colon ? (size_t)(colon - v) : 0;
    if (v && v[0] == '[') {
        const char *close = strchr(v, ']');
        colon = close && close[1] == ':' ? close + 1 : NULL;
        host = v + 1;
        host_len = close ? (size_t)(close - host) : 0;
    }
    if (!colon || host_len >= sizeof cfg->listen_host) {
        fprintf(stderr, "archsimd: --listen takes HOST:PORT (e.g. 127.0.0.1:8080 or [::1]:8080)\n");
        return -1;
    }
    size_t port;
    if (parse_size("--listen port", colon + 1, 0, 65535, &port) != 0)
        return -1;
    if (host_len == 0 || (host_len == 9 && strncmp(host, "localhost", 9) == 0))
        snprintf(cfg->listen_host, sizeof cfg->listen_host, "127.0.0.1");
    else
        snprintf(cfg->listen_host, sizeof cfg->listen_host, "%.*s", (int)host_len, host);
    unsigned char addr[16];
    if (inet_pton(AF_INET, cfg->listen_host, addr) != 1 &&
        inet_pton(AF_INET6, cfg->listen_host, addr) != 1) {
        fprintf(stderr, "archsimd: --listen: '%s' is not an IPv4 or IPv6 address\n",
                cfg->listen_host);
        return -1;
    }
    cfg->port = (unsigned)port;
    return 0;
}

int srv_listen_is_loopback(const char *host)
{
    struct in_addr a4;
    struct in6_addr a6;
    if (inet_pton(AF_INET, host, &a4) == 1)
        return (ntohl(a4.s_addr) >> 24) == 127;
    return inet_pton(AF_INET6, host, &a6) == 1 && IN6_IS_ADDR_LOOPBACK(&a6);
}

/* The token is the first line of the file without surrounding blanks. The file must be a
 * regular file that neither group nor others may read or write (it is a password), and the token
 * must fit: a longer one is refused, never cut. */
static int load_token(srv_config *cfg)
{
    const char *path = cfg->token_file;
    int fd = open(path, O_RDONLY | O_NOCTTY);
    struct stat sb;
    if (fd < 0 || fstat(fd, &sb) != 0) {
        fprintf(stderr, "archsimd: --token-file %s: %s\n", path, strerror(errno));
        if (fd >= 0)
            close(fd);
        return -1;
    }
    int rc = -1;
    if (!S_ISREG(sb.st_mode)) {
        fprintf(stderr, "archsimd: --token-file %s: not a regular file\n", path);
        goto done;
    }
    if (sb.st_mode & (S_IRWXG | S_IRWXO)) {
        fprintf(stderr,
                "archsimd: --token-file %s: mode %03o lets group or others read or write the "
                "token; chmod 600 it\n",
                path, (unsigned)(sb.st_mode & 0777));
        goto done;
    }
    char buf[SRV_TOKEN_MAX + 2];
    ssize_t n = read(fd, buf, sizeof buf - 1);
    if (n < 0) {
        fprintf(stderr, "archsimd: --token-file %s: %s\n", path, strerror(errno));
        goto done;
    }
    buf[n] = '\0';
    size_t end = strcspn(buf, "\r\n");
    int whole_line = end < (size_t)n || (size_t)n < sizeof buf - 1;
    size_t start = 0;
    while (start < end && (buf[start] == ' ' || buf[start] == '\t'))
        ++start;
    while (end > start && (buf[end - 1] == ' ' || buf[end - 1] == '\t'))
        --end;
    size_t len = end - start;
    if (!whole_line || len > SRV_TOKEN_MAX) {
        fprintf(stderr, "archsimd: --token-file %s: the token is longer than %d characters\n", path,
                SRV_TOKEN_MAX);
        goto done;
    }
    for (size_t i = start; i < end; ++i) {
        unsigned char c = (unsigned char)buf[i];
        if (c <= 0x20 || c >= 0x7f) {
            fprintf(stderr,
                    "archsimd: --token-file %s: the token must be printable ASCII without "
                    "blanks inside\n",
                    path);
            goto done;
        }
    }
    if (len < SRV_TOKEN_MIN) {
        fprintf(stderr,
                "archsimd: --token-file %s: the first line must hold a token of at least %d "
                "characters\n",
                path, SRV_TOKEN_MIN);
        goto done;
    }
    memcpy(cfg->token, buf + start, len);
    cfg->token[len] = '\0';
    rc = 0;
done:
    close(fd);
    return rc;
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
        } else if (strcmp(a, "--conn-max") == 0) {
            rc = parse_size(a, v, 1, 100000, &cfg->conn_max);
        } else if (strcmp(a, "--conn-per-ip") == 0) {
            rc = parse_size(a, v, 1, 100000, &cfg->per_ip_max);
        } else if (strcmp(a, "--header-timeout") == 0) {
            size_t n = 0;
            rc = parse_size(a, v, 1, 3600, &n);
            cfg->header_timeout_s = (double)n;
        } else if (strcmp(a, "--body-timeout") == 0) {
            size_t n = 0;
            rc = parse_size(a, v, 1, 3600, &n);
            cfg->body_timeout_s = (unsigned)n;
        } else if (strcmp(a, "--body-budget") == 0) {
            rc = parse_size(a, v, 1024, (size_t)1 << 40, &cfg->body_budget);
        } else if (strcmp(a, "--result-max") == 0) {
            rc = parse_size(a, v, 1024, (size_t)1 << 40, &cfg->result_max);
        } else if (strcmp(a, "--work-max") == 0) {
            size_t n = 0;
            rc = parse_size(a, v, 1, (size_t)1 << 52, &n);
            cfg->work_max = (double)n;
        } else if (strcmp(a, "--job-wall-max") == 0) {
            size_t n = 0;
            rc = parse_size(a, v, 0, 10000000, &n);
            cfg->job_wall_max = (double)n;
        } else if (strcmp(a, "--max-attempts") == 0) {
            size_t n = 0;
            rc = parse_size(a, v, 0, 1000, &n);
            cfg->max_attempts = (int)n;
        } else if (strcmp(a, "--insecure-no-token") == 0) {
            cfg->insecure_no_token = 1;
            continue; /* takes no value */
        } else if (strcmp(a, "--executor") == 0) {
            rc = v && (strcmp(v, "local") == 0 || strcmp(v, "slurm") == 0) ? 0 : -1;
            if (rc == 0)
                cfg->executor_slurm = strcmp(v, "slurm") == 0;
            else if (v)
                fprintf(stderr, "archsimd: --executor takes local or slurm\n");
        } else if (strcmp(a, "--slurm-dir") == 0) {
            cfg->slurm.dir = v;
            rc = v && v[0] ? 0 : -1;
        } else if (strcmp(a, "--slurm-archsim") == 0) {
            cfg->slurm.archsim = v;
            rc = v && v[0] ? 0 : -1;
        } else if (strcmp(a, "--slurm-partition") == 0) {
            cfg->slurm.partition = v;
            rc = v && v[0] && !strpbrk(v, " \t\n,=") ? 0 : -1;
        } else if (strcmp(a, "--slurm-time") == 0) {
            cfg->slurm.time_limit = v;
            rc = v && v[0] && strspn(v, "0123456789:-") == strlen(v) ? 0 : -1;
            if (v && rc != 0)
                fprintf(stderr, "archsimd: --slurm-time takes a Slurm time limit (minutes, M:S, "
                                "H:M:S or D-H:M:S)\n");
        } else if (strcmp(a, "--slurm-throttle") == 0) {
            rc = parse_size(a, v, 1, 100000, &cfg->slurm.throttle);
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
    if (cfg->body_budget < cfg->body_max) {
        fprintf(stderr, "archsimd: --body-budget (%zu) must be at least --body-max (%zu)\n",
                cfg->body_budget, cfg->body_max);
        return -1;
    }
    if (cfg->token_file && load_token(cfg) != 0)
        return -1;
    if (!cfg->token_file && !cfg->insecure_no_token && !srv_listen_is_loopback(cfg->listen_host)) {
        fprintf(stderr,
                "archsimd: --listen %s is not a loopback address: anyone who can reach it could "
                "submit jobs and read every result. Give --token-file PATH, or "
                "--insecure-no-token to serve it without authentication anyway\n",
                cfg->listen_host);
        return -1;
    }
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
    int have_metrics = 0, have_db = 0, owner_fd = -1;
    srv_pool *pool = NULL;
    srv_http *http = NULL;
    srv_ctx ctx = {.cfg = &cfg, .metrics = &metrics, .db = &db};
    atomic_init(&ctx.stopping, 0);
    atomic_init(&ctx.body_bytes, 0);

    if (srv_metrics_init(&metrics) != 0) {
        fprintf(stderr, "archsimd: could not initialise metrics\n");
        goto done;
    }
    have_metrics = 1;
    store_error err;
    /* One daemon per database: before anything reads the queue (a second daemon would requeue
     * the first one's running jobs). Held until every connection is closed, below. */
    if (store_owner_lock(cfg.db_path, &owner_fd, &err) != STORE_OK) {
        fprintf(stderr, "archsimd: %s: %s\n", cfg.db_path, err.message);
        goto done;
    }
    if (srv_dbpool_init(&db, cfg.db_path, cfg.http_threads, &err) != 0) {
        fprintf(stderr, "archsimd: %s: %s\n", cfg.db_path, err.message);
        goto done;
    }
    have_db = 1;
    /* The jobs a dead daemon left RUNNING go back to the queue; the Slurm executor does this
     * itself, after adopting those whose Slurm tasks outlived it (slurm_exec.c, reconcile). */
    if (!cfg.executor_slurm) {
        size_t requeued = 0, exhausted = 0;
        store *st = srv_dbpool_borrow(&db);
        store_status src =
            store_job_requeue_running(st, cfg.max_attempts, &requeued, &exhausted, &err);
        srv_dbpool_return(&db, st);
        if (src != STORE_OK) {
            fprintf(stderr, "archsimd: requeue: %s\n", err.message);
            goto done;
        }
        srv_requeue_report(requeued, exhausted, cfg.max_attempts);
    }

    char slurm_dir[PATH_MAX], slurm_archsim[PATH_MAX];
    if (cfg.executor_slurm && !cfg.slurm.dir) {
        snprintf(slurm_dir, sizeof slurm_dir, "%s.slurm", cfg.db_path);
        cfg.slurm.dir = slurm_dir;
    }
    if (cfg.executor_slurm && !cfg.slurm.archsim) {
        /* archsim serve: this program; archsimd: the archsim installed beside it. */
        ssize_t n = readlink("/proc/self/exe", slurm_archsim, sizeof slurm_archsim - 16);
        slurm_archsim[n > 0 ? n : 0] = '\0';
        char *slash = strrchr(slurm_archsim, '/');
        if (slash && strcmp(slash + 1, "archsim") != 0)
            snprintf(slash + 1, 16, "archsim");
        cfg.slurm.archsim = slurm_archsim;
    }
    srv_pool_config pcfg = {.db_path = cfg.db_path,
                            .slurm = cfg.executor_slurm ? &cfg.slurm : NULL,
                            .daemon = &cfg,
                            .workers = cfg.workers,
                            .progress_write_s = cfg.progress_write_s,
                            .poll_s = cfg.poll_s,
                            .metrics = &metrics,
                            .on_job_end = srv_campaigns_job_ended,
                            .on_job_end_user = &cfg};
    if (srv_pool_create(&pcfg, &pool, errbuf, sizeof errbuf) != 0) {
        fprintf(stderr, "archsimd: %s\n", errbuf);
        goto done;
    }
    ctx.pool = pool;
    /* Chains and fits whose runs ended while the daemon was down move on now. */
    store *st = srv_dbpool_borrow(&db);
    srv_campaigns_job_ended(&cfg, pool, st);
    srv_dbpool_return(&db, st);
    unsigned port = 0;
    if (srv_http_start(&ctx, &http, &port, errbuf, sizeof errbuf) != 0) {
        fprintf(stderr, "archsimd: %s\n", errbuf);
        goto done;
    }
    int v6 = strchr(cfg.listen_host, ':') != NULL;
    fprintf(stderr, "archsimd listening on http://%s%s%s:%u (db %s, %zu workers, queue max %zu)\n",
            v6 ? "[" : "", cfg.listen_host, v6 ? "]" : "", port, cfg.db_path, cfg.workers,
            cfg.queue_max);
    if (!cfg.token[0] && !srv_listen_is_loopback(cfg.listen_host))
        fprintf(stderr,
                "archsimd: WARNING: --insecure-no-token: %s is served without "
                "authentication; anyone who can reach it may submit jobs and read every "
                "result\n",
                cfg.listen_host);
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
    store_owner_unlock(owner_fd); /* after every connection: see store_owner_lock */
    if (status == 0)
        fprintf(stderr, "archsimd: stopped\n");
    return status;
}
