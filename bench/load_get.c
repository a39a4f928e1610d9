/*
 * load_get.c — load check of archsimd's cached-result GETs: many concurrent clients
 * on loopback, bounded in count and time; prints requests/s and latency percentiles.
 *
 *   load_get [ARCHSIMD] [--clients N] [--seconds S] [--path result|waveform|csv|health]
 *            [--http-threads N]       (ARCHSIMD defaults to ../src/server/archsimd of this build)
 *   load_get --url http://127.0.0.1:8080 --key KEY [...]   against a running daemon
 *
 * Without --url it starts ARCHSIMD on port 0 against a temporary database, submits one tiny
 * scene, waits for it, and GETs that cached result. Figures, never assertions: nothing here is
 * a test. Latencies are per request, measured by the client (curl_easy_perform).
 */
#define _POSIX_C_SOURCE 200809L
#include <curl/curl.h>
#include <jansson.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define MAX_CLIENTS 512
#define MAX_SAMPLES_PER_CLIENT 2000000

/* Defaults: 32 clients for 10 s on GET /v1/results/{key}. */
static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
    char *data;
    size_t len;
} body;

static size_t on_body(char *p, size_t size, size_t n, void *user)
{
    body *b = user;
    size_t add = size * n;
    if (!b)
        return add; /* discard */
    char *nb = realloc(b->data, b->len + add + 1);
    if (!nb)
        return 0;
    b->data = nb;
    memcpy(b->data + b->len, p, add);
    b->len += add;
    b->data[b->len] = '\0';
    return add;
}

/* One request; returns the HTTP status (0 on transport failure) and the body if b. */
static long request(const char *url, const char *post, body *b)
{
    CURL *c = curl_easy_init();
    if (!c)
        return 0;
    struct curl_slist *h = curl_slist_append(NULL, "Content-Type: application/json");
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, on_body);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, b);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    if (post) {
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, post);
        curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
    }
    long status = 0;
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &status);
    curl_slist_free_all(h);
    curl_easy_cleanup(c);
    return status;
}

typedef struct {
    const char *url;
    const char *accept;
    double until;
    double *lat;
    size_t n, cap;
    size_t errors;
    size_t bytes;
} client;

static size_t count_bytes(char *p, size_t size, size_t n, void *user)
{
    client *cl = user;
    cl->bytes += size * n;
    (void)p;
    return size * n;
}

static void *client_main(void *arg)
{
    client *cl = arg;
    CURL *c = curl_easy_init();
    if (!c)
        return NULL;
    struct curl_slist *h = cl->accept ? curl_slist_append(NULL, cl->accept) : NULL;
    curl_easy_setopt(c, CURLOPT_URL, cl->url);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, count_bytes);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, cl);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_TCP_NODELAY, 1L);
    if (h)
        curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
    while (now_s() < cl->until && cl->n < cl->cap) {
        double t0 = now_s();
        CURLcode rc = curl_easy_perform(c); /* a new connection each time: every reply closes */
        double dt = now_s() - t0;
        long status = 0;
        if (rc == CURLE_OK)
            curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &status);
        if (status != 200)
            cl->errors++;
        cl->lat[cl->n++] = dt;
    }
    curl_slist_free_all(h);
    curl_easy_cleanup(c);
    return NULL;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static pid_t start_daemon(const char *archsimd, const char *dir, const char *http_threads,
                          unsigned *port)
{
    char db[512], port_file[512], log[512];
    snprintf(db, sizeof db, "%s/bench.db", dir);
    snprintf(port_file, sizeof port_file, "%s/port", dir);
    snprintf(log, sizeof log, "%s/archsimd.log", dir);
    pid_t pid = fork();
    if (pid == 0) {
        if (!freopen(log, "w", stderr))
            _exit(127);
        execl(archsimd, archsimd, "--listen", "127.0.0.1:0", "--db", db, "--port-file", port_file,
              "--http-threads", http_threads, (char *)NULL);
        _exit(127);
    }
    for (int i = 0; pid > 0 && i < 400; ++i) {
        FILE *f = fopen(port_file, "r");
        if (f) {
            int ok = fscanf(f, "%u", port) == 1;
            fclose(f);
            if (ok)
                return pid;
        }
        struct timespec ts = {0, 25000000};
        nanosleep(&ts, NULL);
    }
    return -1;
}

int main(int argc, char **argv)
{
    const char *archsimd = NULL, *url = NULL, *key = NULL, *what = "result";
    const char *http_threads = "4";
    size_t clients = 32;
    double seconds = 10;
    for (int i = 1; i < argc; ++i) {
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(argv[i], "--clients") == 0 && v) {
            clients = (size_t)strtoul(v, NULL, 10);
            ++i;
        } else if (strcmp(argv[i], "--seconds") == 0 && v) {
            seconds = strtod(v, NULL);
            ++i;
        } else if (strcmp(argv[i], "--url") == 0 && v) {
            url = v;
            ++i;
        } else if (strcmp(argv[i], "--key") == 0 && v) {
            key = v;
            ++i;
        } else if (strcmp(argv[i], "--path") == 0 && v) {
            what = v;
            ++i;
        } else if (strcmp(argv[i], "--http-threads") == 0 && v) {
            http_threads = v;
            ++i;
        } else if (argv[i][0] != '-') {
            archsimd = argv[i];
        } else {
            fprintf(stderr,
                    "usage: load_get ARCHSIMD|--url URL --key KEY [--clients N] "
                    "[--seconds S] [--path result|waveform|csv|health] [--http-threads N]\n");
            return 2;
        }
    }
    char self_daemon[4096];
    if (!archsimd && !url) {
        /* Default: the archsimd of the same build tree (bench/../src/server/archsimd). */
        char exe[4000];
        ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
        if (n > 0) {
            exe[n] = '\0';
            char *slash = strrchr(exe, '/');
            if (slash) {
                *slash = '\0';
                snprintf(self_daemon, sizeof self_daemon, "%s/../src/server/archsimd", exe);
                if (access(self_daemon, X_OK) == 0)
                    archsimd = self_daemon;
            }
        }
    }
    if (clients < 1 || clients > MAX_CLIENTS || !(seconds > 0 && seconds <= 600) ||
        (!archsimd && !(url && key))) {
        fprintf(stderr, "load_get: need ARCHSIMD or --url and --key; 1..%d clients; 0..600 s\n",
                MAX_CLIENTS);
        return 2;
    }
    curl_global_init(CURL_GLOBAL_DEFAULT);
    char dir[] = "/tmp/archsim_load_get.XXXXXX";
    char base[128], keybuf[80];
    pid_t pid = -1;
    if (!url) {
        if (!mkdtemp(dir))
            return 1;
        unsigned port = 0;
        pid = start_daemon(archsimd, dir, http_threads, &port);
        if (pid <= 0) {
            fprintf(stderr, "load_get: archsimd did not start (log in %s)\n", dir);
            return 1;
        }
        snprintf(base, sizeof base, "http://127.0.0.1:%u", port);
        url = base;
        char submit[256];
        snprintf(submit, sizeof submit, "%s/v1/jobs", url);
        body b = {0};
        long st = request(
            submit, "{\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":1}}",
            &b);
        json_t *j = b.data ? json_loads(b.data, 0, NULL) : NULL;
        const char *k = json_string_value(json_object_get(j, "key"));
        json_int_t id = json_integer_value(json_object_get(j, "id"));
        snprintf(keybuf, sizeof keybuf, "%s", k ? k : "");
        json_decref(j);
        free(b.data);
        if ((st != 202 && st != 200) || !keybuf[0]) {
            fprintf(stderr, "load_get: submit failed (%ld)\n", st);
            kill(pid, SIGTERM);
            return 1;
        }
        char job[256];
        snprintf(job, sizeof job, "%s/v1/jobs/%lld", url, (long long)id);
        for (int i = 0; st == 202 && i < 1200; ++i) {
            body jb = {0};
            request(job, NULL, &jb);
            int done = jb.data && strstr(jb.data, "\"state\":\"COMPLETE\"");
            free(jb.data);
            if (done)
                break;
            struct timespec ts = {0, 50000000};
            nanosleep(&ts, NULL);
        }
        key = keybuf;
    }
    char target[512];
    const char *accept = NULL;
    if (strcmp(what, "health") == 0)
        snprintf(target, sizeof target, "%s/v1/health", url);
    else if (strcmp(what, "waveform") == 0 || strcmp(what, "csv") == 0)
        snprintf(target, sizeof target, "%s/v1/results/%s/waveform", url, key);
    else
        snprintf(target, sizeof target, "%s/v1/results/%s", url, key);
    if (strcmp(what, "csv") == 0)
        accept = "Accept: text/csv";

    client *cl = calloc(clients, sizeof *cl);
    pthread_t *th = calloc(clients, sizeof *th);
    size_t cap = (size_t)(seconds * 20000.0) + 16; /* >= 20k requests/s per client */
    if (cap > MAX_SAMPLES_PER_CLIENT)
        cap = MAX_SAMPLES_PER_CLIENT;
    double t0 = now_s();
    for (size_t i = 0; cl && th && i < clients; ++i) {
        cl[i] = (client){.url = target,
                         .accept = accept,
                         .until = t0 + seconds,
                         .lat = malloc(cap * sizeof(double)),
                         .cap = cap};
        if (!cl[i].lat || pthread_create(&th[i], NULL, client_main, &cl[i]) != 0)
            cl[i].cap = 0;
    }
    size_t total = 0, errors = 0, bytes = 0;
    for (size_t i = 0; cl && th && i < clients; ++i) {
        if (cl[i].cap)
            pthread_join(th[i], NULL);
        total += cl[i].n;
        errors += cl[i].errors;
        bytes += cl[i].bytes;
    }
    double wall = now_s() - t0;
    double *all = malloc((total ? total : 1) * sizeof *all);
    size_t k = 0;
    for (size_t i = 0; all && cl && i < clients; ++i) {
        memcpy(all + k, cl[i].lat, cl[i].n * sizeof *all);
        k += cl[i].n;
        free(cl[i].lat);
    }
    if (all && total) {
        qsort(all, total, sizeof *all, cmp_double);
        printf("GET %s\n", strcmp(what, "csv") == 0 ? "waveform (text/csv)" : what);
        printf("clients %zu, %.1f s: %zu requests, %zu errors, %.0f requests/s, %.1f MB/s\n",
               clients, wall, total, errors, (double)total / wall, (double)bytes / wall / 1e6);
        printf("latency ms: p50 %.3f  p90 %.3f  p99 %.3f  max %.3f\n", 1e3 * all[total / 2],
               1e3 * all[(size_t)(0.9 * (double)(total - 1))],
               1e3 * all[(size_t)(0.99 * (double)(total - 1))], 1e3 * all[total - 1]);
    } else {
        printf("no requests completed\n");
    }
    free(all);
    free(cl);
    free(th);
    if (pid > 0) {
        kill(pid, SIGTERM);
        waitpid(pid, NULL, 0);
        char cmd[128];
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
        if (system(cmd) != 0)
            fprintf(stderr, "load_get: could not remove %s\n", dir);
    }
    curl_global_cleanup();
    return errors ? 1 : 0;
}
