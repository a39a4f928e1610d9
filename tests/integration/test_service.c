/*
 * test_service.c — integration tests of archsimd: the real daemon on port 0 against a temporary
 * database, driven with libcurl.
 *
 *   test_service PHASE ARCHSIMD_PATH OUT_DIR [OPENAPI_YAML]
 *
 * Phases (one ctest each, so they run in parallel): basic, dedupe, cancel, queue, restart,
 * kill9, malformed, auth, methods, dbcli (archsim db, path in $ARCHSIM_CLI), study (POST
 * /v1/studies: a tiny accuracy study run through the job queue, deduplicated, cached, shared with
 * /v1/jobs, canceled, failed rungs, a restart), large (a stored result of 10^4 samples whose
 * waveform is streamed while /v1/health answers within a second, the budget of large replies,
 * crafted rows that must not reach a reply undecoded), chain (POST /v1/chains: lineage, cache,
 * failed step, cancel), sweep (POST /v1/sweeps: a grid run as jobs, its table against the jobs
 * and the CLI's, an overlapping sweep running only its new tuples, bad input, cancel, a
 * restart), fit and fit_kill9 (POST /v1/fits: rounds queued by the daemon, cancel, the open
 * limit, a kill -9 mid-fit; their header below); and contract, which
 * runs after all of them (a ctest fixture) and checks that every path, method and status in
 * openapi.yaml was answered by the live daemon in some phase. Each phase appends "METHOD TEMPLATE
 * STATUS" lines to OUT_DIR/PHASE.seen.
 *
 * Scenes are tiny (Q = 20, head_nf = 2, head_nq = 4) so that runs take a fraction of a second.
 * No check depends on how fast anything runs (the suite runs under TSan and ASan on loaded
 * machines too): a phase that needs a job RUNNING (to cancel, kill, restart it, or to keep the
 * worker busy) uses endless_scene(), which cannot end by itself; every wait polls a state with
 * a generous timeout; no check bounds an elapsed time (where a bound only guards against a hang
 * it is a wait of tens of seconds, and the measured time is printed).
 */
#define _POSIX_C_SOURCE 200809L
#include <curl/curl.h>
#include <errno.h>
#include <jansson.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <math.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include "check.h"
#include "codec.h"
#include "store.h"
#include "store_codec.h"

static const char *archsimd_path;
static int use_cli_serve; /* daemon_start runs `$ARCHSIM_CLI serve` instead of archsimd */
static const char *out_dir;
static char tmp_dir[256];
static FILE *seen_file;
static long curl_timeout_s = 30; /* per request; the large phase's bodies take longer (TSan) */
static pthread_mutex_t seen_mu = PTHREAD_MUTEX_INITIALIZER;

/* ---------------------------------------------------------------------------------------------
 * Time.
 * ------------------------------------------------------------------------------------------- */
static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sleep_s(double s)
{
    struct timespec ts = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    nanosleep(&ts, NULL);
}

/* ---------------------------------------------------------------------------------------------
 * The daemon.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    pid_t pid;
    unsigned port;
    char db[320];
    char log[320];
    char base[64];
} daemon_t;

/* Start archsimd on port 0 with db_name in the temp dir and extra flags (NULL-terminated). */
static int daemon_start(daemon_t *d, const char *db_name, const char *const *extra)
{
    snprintf(d->db, sizeof d->db, "%s/%s", tmp_dir, db_name);
    snprintf(d->log, sizeof d->log, "%s/%s.log", tmp_dir, db_name);
    char port_file[340];
    snprintf(port_file, sizeof port_file, "%s/%s.port", tmp_dir, db_name);
    unlink(port_file);
    const char *argv[32];
    int n = 0;
    const char *binary = archsimd_path;
    if (use_cli_serve) { /* `archsim serve`, the same daemon under the CLI */
        binary = getenv("ARCHSIM_CLI");
        argv[n++] = binary;
        argv[n++] = "serve";
    } else {
        argv[n++] = binary;
    }
    argv[n++] = "--listen";
    argv[n++] = "127.0.0.1:0";
    argv[n++] = "--db";
    argv[n++] = d->db;
    argv[n++] = "--port-file";
    argv[n++] = port_file;
    for (int i = 0; extra && extra[i] && n < 31; ++i)
        argv[n++] = extra[i];
    argv[n] = NULL;
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        FILE *lf = freopen(d->log, "a", stderr);
        (void)lf;
        execv(binary, (char *const *)argv);
        _exit(127);
    }
    d->pid = pid;
    for (int i = 0; i < 2400; ++i) { /* 60 s: a sanitizer build on a loaded machine is slow */
        FILE *f = fopen(port_file, "r");
        if (f) {
            int ok = fscanf(f, "%u", &d->port) == 1;
            fclose(f);
            if (ok) {
                snprintf(d->base, sizeof d->base, "http://127.0.0.1:%u", d->port);
                return 0;
            }
        }
        int st;
        if (waitpid(pid, &st, WNOHANG) == pid) {
            fprintf(stderr, "archsimd exited at start-up; log %s\n", d->log);
            d->pid = 0;
            return -1;
        }
        sleep_s(0.025);
    }
    fprintf(stderr, "archsimd did not announce its port\n");
    return -1;
}

/* Send sig and wait (60 s: a sanitizer build on a loaded machine, a running job to put back);
 * returns the exit status (128 + signal if killed), -1 on timeout. */
static int daemon_stop(daemon_t *d, int sig)
{
    if (d->pid <= 0)
        return -1;
    kill(d->pid, sig);
    for (int i = 0; i < 2400; ++i) {
        int st;
        if (waitpid(d->pid, &st, WNOHANG) == d->pid) {
            d->pid = 0;
            return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        }
        sleep_s(0.025);
    }
    fprintf(stderr, "archsimd did not stop within 60 s of signal %d; log %s\n", sig, d->log);
    kill(d->pid, SIGKILL);
    waitpid(d->pid, NULL, 0);
    d->pid = 0;
    return -1;
}

static int log_contains(const daemon_t *d, const char *needle)
{
    FILE *f = fopen(d->log, "r");
    if (!f)
        return 0;
    char line[1024];
    int found = 0;
    while (!found && fgets(line, sizeof line, f))
        found = strstr(line, needle) != NULL;
    fclose(f);
    return found;
}

/* ---------------------------------------------------------------------------------------------
 * HTTP.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    long status;
    char *body;
    size_t len;
    char ctype[128];
    char retry_after[16];
    char allow[64];
    char etag[128];
    char csp[512]; /* Content-Security-Policy */
    json_t *json; /* parsed body if JSON */
    double seconds;
} resp;

static void resp_fini(resp *r)
{
    free(r->body);
    json_decref(r->json);
    memset(r, 0, sizeof *r);
}

static size_t on_body(char *p, size_t size, size_t n, void *user)
{
    resp *r = user;
    size_t add = size * n;
    char *nb = realloc(r->body, r->len + add + 1);
    if (!nb)
        return 0;
    r->body = nb;
    memcpy(r->body + r->len, p, add);
    r->len += add;
    r->body[r->len] = '\0';
    return add;
}

static void header_value(const char *line, size_t n, const char *name, char *out, size_t cap)
{
    size_t k = strlen(name);
    if (n > k + 1 && strncasecmp(line, name, k) == 0 && line[k] == ':') {
        const char *v = line + k + 1;
        while (*v == ' ')
            ++v;
        size_t len = n - (size_t)(v - line);
        while (len && (v[len - 1] == '\r' || v[len - 1] == '\n'))
            --len;
        snprintf(out, cap, "%.*s", (int)len, v);
    }
}

static size_t on_header(char *p, size_t size, size_t n, void *user)
{
    resp *r = user;
    size_t len = size * n;
    header_value(p, len, "Content-Type", r->ctype, sizeof r->ctype);
    header_value(p, len, "Retry-After", r->retry_after, sizeof r->retry_after);
    header_value(p, len, "Allow", r->allow, sizeof r->allow);
    header_value(p, len, "ETag", r->etag, sizeof r->etag);
    header_value(p, len, "Content-Security-Policy", r->csp, sizeof r->csp);
    return len;
}

static void record(const char *method, const char *tmpl, long status)
{
    if (!tmpl)
        return;
    pthread_mutex_lock(&seen_mu);
    if (seen_file) {
        fprintf(seen_file, "%s %s %ld\n", method, tmpl, status);
        fflush(seen_file);
    }
    pthread_mutex_unlock(&seen_mu);
}

/* One request. tmpl is the openapi path template it exercises (NULL = not an operation).
 * headers: NULL-terminated extra header lines. body NULL = no body; body_len < 0 = strlen. */
static int http(const daemon_t *d, const char *method, const char *tmpl, const char *path,
                const char *const *headers, const char *body, long body_len, resp *r)
{
    memset(r, 0, sizeof *r);
    CURL *c = curl_easy_init();
    if (!c)
        return -1;
    char url[4096];
    snprintf(url, sizeof url, "%s%s", d->base, path);
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, on_body);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, r);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, on_header);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, r);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, curl_timeout_s);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_PATH_AS_IS, 1L);
    if (strcmp(method, "HEAD") == 0)
        curl_easy_setopt(c, CURLOPT_NOBODY, 1L);
    else if (strcmp(method, "GET") != 0)
        curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
    if (body) {
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE,
                         (curl_off_t)(body_len < 0 ? (long)strlen(body) : body_len));
    } else if (strcmp(method, "POST") == 0) {
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, "");
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)0);
    }
    /* Small bodies go at once (no "Expect: 100-continue" round trip). A body over 1 MiB keeps
     * curl's Expect, as curl does by default: the daemon answers an oversized body with 413
     * before reading it and closes, and a client that had started the upload would see the
     * connection closed under it instead of the 413 (docs/service.md, --body-max). Wait for
     * that answer however slow the daemon is (TSan, a loaded machine), not curl's 1 s. */
    const long body_bytes = body ? (body_len < 0 ? (long)strlen(body) : body_len) : 0;
    curl_easy_setopt(c, CURLOPT_EXPECT_100_TIMEOUT_MS, 60000L);
    struct curl_slist *hl = body_bytes > (1L << 20) ? NULL : curl_slist_append(NULL, "Expect:");
    for (int i = 0; headers && headers[i]; ++i)
        hl = curl_slist_append(hl, headers[i]);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, hl);
    double t0 = now_s();
    CURLcode rc = curl_easy_perform(c);
    r->seconds = now_s() - t0;
    if (rc == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r->status);
    else
        fprintf(stderr, "curl %s %s: %s\n", method, path, curl_easy_strerror(rc));
    curl_slist_free_all(hl);
    curl_easy_cleanup(c);
    if (rc != CURLE_OK)
        return -1;
    if (r->body && strncmp(r->ctype, "application/json", 16) == 0)
        r->json = json_loadb(r->body, r->len, 0, NULL);
    record(method, tmpl, r->status);
    return 0;
}

static const char *const JSON_CT[] = {"Content-Type: application/json", NULL};

static long get(const daemon_t *d, const char *tmpl, const char *path, resp *r)
{
    if (http(d, "GET", tmpl, path, NULL, NULL, 0, r) != 0)
        return -1;
    return r->status;
}

static long post_json(const daemon_t *d, const char *tmpl, const char *path, const char *body,
                      resp *r)
{
    if (http(d, "POST", tmpl, path, JSON_CT, body, -1, r) != 0)
        return -1;
    return r->status;
}

static const char *jstr(const json_t *o, const char *key)
{
    return json_string_value(json_object_get(o, key));
}

static const char *err_field(const resp *r)
{
    return json_string_value(json_object_get(json_object_get(r->json, "error"), "field"));
}

static const char *err_code(const resp *r)
{
    return json_string_value(json_object_get(json_object_get(r->json, "error"), "code"));
}

/* A tiny scene; S picks a distinct cache key per test, t_end its length. */
static void scene(char *out, size_t cap, const char *S, const char *t_end)
{
    snprintf(out, cap,
             "{\"params\":{\"S\":%s},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},"
             "\"run\":{\"t_end\":%s}}",
             S, t_end);
}

/* A scene that cannot end by itself within a test (no periodic stop, no beat cap, the largest
 * t_end, sparse samples so the daemon's result limit accepts it): for phases that need a job
 * RUNNING until they kill or cancel it, however fast the engine is. */
static void endless_scene(char *out, size_t cap, const char *S)
{
    snprintf(out, cap,
             "{\"params\":{\"S\":%s},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},"
             "\"run\":{\"t_end\":100000,\"output_dt\":10,\"stop_when_periodic\":false,"
             "\"max_beats\":0}}",
             S);
}

/* Submit; returns the job id (0 on failure or cache hit). */
static long long submit(const daemon_t *d, const char *body, long expect_status)
{
    resp r;
    long st = post_json(d, "/v1/jobs", "/v1/jobs", body, &r);
    CHECK_INT_EQ(st, expect_status);
    long long id = (long long)json_integer_value(json_object_get(r.json, "id"));
    if (st != expect_status)
        fprintf(stderr, "  body: %s\n", r.body ? r.body : "");
    resp_fini(&r);
    return id;
}

/* Poll until the job is in state (or timeout); returns the final state name (static buffer). */
static const char *wait_state(const daemon_t *d, long long id, const char *state, double timeout)
{
    static char last[32];
    double t0 = now_s();
    char path[64];
    snprintf(path, sizeof path, "/v1/jobs/%lld", id);
    last[0] = '\0';
    while (now_s() - t0 < timeout) {
        resp r;
        if (get(d, "/v1/jobs/{id}", path, &r) == 200) {
            const char *s = jstr(r.json, "state");
            snprintf(last, sizeof last, "%s", s ? s : "");
        }
        resp_fini(&r);
        if (strcmp(last, state) == 0)
            return last;
        if (strcmp(state, "RUNNING") != 0 && strcmp(state, "QUEUED") != 0 && last[0] &&
            strcmp(last, "QUEUED") != 0 && strcmp(last, "RUNNING") != 0)
            return last; /* terminal but not the one wanted */
        sleep_s(0.02);
    }
    return last;
}

static json_t *job_json(const daemon_t *d, long long id)
{
    char path[64];
    snprintf(path, sizeof path, "/v1/jobs/%lld", id);
    resp r;
    get(d, "/v1/jobs/{id}", path, &r);
    json_t *j = json_incref(r.json);
    resp_fini(&r);
    return j;
}

static void check_healthy(const daemon_t *d)
{
    resp r;
    CHECK_INT_EQ(get(d, "/v1/health", "/v1/health", &r), 200);
    CHECK_STR_EQ(jstr(r.json, "status"), "ok");
    resp_fini(&r);
}

/* Cancel a job over HTTP (202, or 200 when it was still QUEUED). */
static void cancel_job(const daemon_t *d, long long id)
{
    char path[64];
    snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", id);
    resp r;
    CHECK_INT_EQ(http(d, "POST", "/v1/jobs/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    CHECK(r.status == 200 || r.status == 202);
    resp_fini(&r);
}

/* GET /v1/fields is the engine's field table, entry by entry: path, type, the default a scene
 * that leaves the field out gets (codec_scene_to_json of the default scene), range, unit, doc. */
static void check_fields(const daemon_t *d)
{
    resp r;
    CHECK_INT_EQ(get(d, "/v1/fields", "/v1/fields", &r), 200);
    const json_t *got = json_object_get(r.json, "fields");
    size_t n = 0;
    const arch_field *f = arch_scene_fields(&n);
    CHECK_INT_EQ(json_array_size(got), n);
    arch_scene def;
    arch_scene_init(&def);
    json_t *scene = codec_scene_to_json(&def);
    for (size_t i = 0; i < n && i < json_array_size(got); ++i) {
        const json_t *g = json_array_get(got, i);
        CHECK_STR_EQ(jstr(g, "path"), f[i].path);
        CHECK_STR_EQ(jstr(g, "unit"), f[i].unit);
        CHECK_STR_EQ(jstr(g, "doc"), f[i].doc);
        const char *dot = strchr(f[i].path, '.');
        char section[32];
        snprintf(section, sizeof section, "%.*s", (int)(dot - f[i].path), f[i].path);
        const json_t *want = json_object_get(json_object_get(scene, section), dot + 1);
        const json_t *have = json_object_get(g, "default");
        int same = json_is_number(want) ? json_is_number(have) && json_number_value(have) ==
                                                                      json_number_value(want)
                                        : json_equal(have, want);
        if (!same) {
            fprintf(stderr, "fields: %s: default differs from the default scene's\n", f[i].path);
            CHECK(0);
        }
        if (f[i].type == ARCH_FIELD_REAL || f[i].type == ARCH_FIELD_COUNT) {
            CHECK(json_number_value(json_object_get(g, "min")) == f[i].min);
            CHECK(json_number_value(json_object_get(g, "max")) == f[i].max);
            CHECK_INT_EQ(json_is_true(json_object_get(g, "min_open")), f[i].min_open);
        }
        if (f[i].type == ARCH_FIELD_ENUM) {
            const json_t *v = json_object_get(g, "values");
            for (size_t k = 0; f[i].names[k]; ++k)
                CHECK_STR_EQ(json_string_value(json_array_get(v, k)), f[i].names[k]);
        }
    }
    json_decref(scene);
    arch_scene_fini(&def);
    resp_fini(&r);
}

/* ---------------------------------------------------------------------------------------------
 * Phases.
 * ------------------------------------------------------------------------------------------- */
static void phase_basic(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "2", NULL};
    if (daemon_start(&d, "basic.db", flags) != 0) {
        CHECK(0);
        return;
    }
    resp r;
    check_healthy(&d);
    CHECK_INT_EQ(get(&d, "/v1/version", "/v1/version", &r), 200);
    CHECK(json_integer_value(json_object_get(r.json, "model_version")) >= 1);
    resp_fini(&r);
    check_fields(&d);
    CHECK_INT_EQ(get(&d, "/metrics", "/metrics", &r), 200);
    CHECK(r.body && strstr(r.body, "archsim_jobs{state=\"QUEUED\"}") != NULL);
    CHECK(strncmp(r.ctype, "text/plain", 10) == 0);
    resp_fini(&r);

    /* Submit and poll; then the cache answers 1.50 and 15e-1 for 1.5. */
    const char *s1 = "{\"params\":{\"S\":14.385,\"kappa_c\":1.5},\"numerics\":{\"Q\":20,"
                     "\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":0.5}}";
    const char *s2 =
        "{\"run\":{\"t_end\":0.50},\"numerics\":{\"head_nq\":4,\"Q\":20,\"head_nf\":2},"
        "\"params\":{\"kappa_c\":1.50,\"S\":14.3850}}";
    const char *s3 = "{\"params\":{\"S\":14385e-3,\"kappa_c\":15e-1},\"numerics\":{\"Q\":20,"
                     "\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":5e-1}}";
    CHECK_INT_EQ(post_json(&d, "/v1/jobs", "/v1/jobs", s1, &r), 202);
    long long id = (long long)json_integer_value(json_object_get(r.json, "id"));
    char key[65];
    snprintf(key, sizeof key, "%s", jstr(r.json, "key") ? jstr(r.json, "key") : "");
    CHECK_INT_EQ(strlen(key), 64);
    resp_fini(&r);
    CHECK_STR_EQ(wait_state(&d, id, "COMPLETE", 60), "COMPLETE");
    json_t *job = job_json(&d, id);
    CHECK(json_is_string(json_object_get(job, "finished")));
    CHECK(json_is_object(json_object_get(job, "progress")));
    CHECK(json_is_integer(json_object_get(json_object_get(job, "progress"), "beats")));
    CHECK(json_is_number(json_object_get(json_object_get(job, "progress"), "t")));
    json_decref(job);

    const char *again[] = {s2, s3};
    for (int i = 0; i < 2; ++i) {
        CHECK_INT_EQ(post_json(&d, "/v1/jobs", "/v1/jobs", again[i], &r), 200);
        CHECK_STR_EQ(jstr(r.json, "key"), key);
        CHECK_STR_EQ(jstr(r.json, "state"), "COMPLETE");
        CHECK(json_is_true(json_object_get(r.json, "cached")));
        CHECK(json_is_null(json_object_get(r.json, "id")));
        resp_fini(&r);
    }

    /* The result, its waveform as JSON and CSV, plots. */
    char path[256];
    snprintf(path, sizeof path, "/v1/results/%s", key);
    CHECK_INT_EQ(get(&d, "/v1/results/{key}", path, &r), 200);
    CHECK_STR_EQ(jstr(r.json, "status"), "ok");
    CHECK(json_is_object(json_object_get(r.json, "scene")));
    CHECK(json_is_object(json_object_get(r.json, "cost")));
    CHECK(json_is_object(json_object_get(r.json, "metrics")));
    CHECK(json_is_string(json_object_get(json_object_get(r.json, "metrics"), "stop_reason")));
    CHECK_NEAR(json_number_value(json_object_get(json_object_get(r.json, "params"), "S")), 14.385,
               0);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/results/%s/waveform", key);
    CHECK_INT_EQ(get(&d, "/v1/results/{key}/waveform", path, &r), 200);
    CHECK_INT_EQ(json_integer_value(json_object_get(r.json, "Q")), 20);
    size_t n_t = json_array_size(json_object_get(r.json, "t"));
    CHECK(n_t >= 2);
    resp_fini(&r);
    const char *csv_hdr[] = {"Accept: text/csv", NULL};
    CHECK_INT_EQ(http(&d, "GET", "/v1/results/{key}/waveform", path, csv_hdr, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 200);
    CHECK(strncmp(r.ctype, "text/csv", 8) == 0);
    /* The one waveform table of src/render, the same as `archsim export`'s waveform.csv. */
    static const char wave_head[] = "t_tau_d,s_L,x_L,y_L,theta_rad,kappa_per_L,m_dimensionless\n";
    CHECK(r.body && strncmp(r.body, wave_head, sizeof wave_head - 1) == 0);
    size_t lines = 0;
    for (size_t i = 0; r.body && i < r.len; ++i)
        lines += r.body[i] == '\n';
    CHECK_INT_EQ(lines, 1 + n_t * 21);
    resp_fini(&r);
    const char *xml_hdr[] = {"Accept: application/xml", NULL};
    CHECK_INT_EQ(http(&d, "GET", "/v1/results/{key}/waveform", path, xml_hdr, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 406);
    CHECK_STR_EQ(err_field(&r), "Accept");
    resp_fini(&r);
    /* Conditional GETs: an ok result never changes, so its ETag answers 304. */
    {
        char etag[128] = "", inm[160], rp[256];
        const char *urls[3][2] = {{"/v1/results/{key}", ""},
                                  {"/v1/results/{key}/waveform", "/waveform"},
                                  {"/v1/results/{key}/plots/{name}.svg", "/plots/track.svg"}};
        for (int u = 0; u < 3; ++u) {
            snprintf(rp, sizeof rp, "/v1/results/%s%s", key, urls[u][1]);
            CHECK_INT_EQ(http(&d, "GET", urls[u][0], rp, NULL, NULL, 0, &r), 0);
            CHECK_INT_EQ(r.status, 200);
            snprintf(etag, sizeof etag, "%s", r.etag);
            CHECK(etag[0] == '"' && strstr(etag, key) != NULL);
            resp_fini(&r);
            snprintf(inm, sizeof inm, "If-None-Match: %s", etag);
            const char *h[] = {inm, NULL};
            CHECK_INT_EQ(http(&d, "GET", urls[u][0], rp, h, NULL, 0, &r), 0);
            CHECK_INT_EQ(r.status, 304);
            CHECK_INT_EQ(r.len, 0);
            resp_fini(&r);
        }
        const char *csv_h[] = {"Accept: text/csv", NULL};
        snprintf(rp, sizeof rp, "/v1/results/%s/waveform", key);
        CHECK_INT_EQ(http(&d, "GET", "/v1/results/{key}/waveform", rp, csv_h, NULL, 0, &r), 0);
        CHECK(strstr(r.etag, "-csv") != NULL);
        resp_fini(&r);
    }
    static const char *const plot_names[] = {"waveform", "track", "limit_cycle", "kymograph"};
    for (size_t i = 0; i < 4; ++i) {
        snprintf(path, sizeof path, "/v1/results/%s/plots/%s.svg", key, plot_names[i]);
        CHECK_INT_EQ(get(&d, "/v1/results/{key}/plots/{name}.svg", path, &r), 200);
        CHECK_STR_EQ(r.ctype, "image/svg+xml");
        CHECK(r.body && strncmp(r.body, "<svg", 4) == 0);
        resp_fini(&r);
    }
    snprintf(path, sizeof path, "/v1/results/%s/plots/sunset.svg", key);
    CHECK_INT_EQ(get(&d, "/v1/results/{key}/plots/{name}.svg", path, &r), 404);
    CHECK_STR_EQ(err_field(&r), "name");
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/results/%s/plots/Bad!.svg", key);
    CHECK_INT_EQ(get(&d, "/v1/results/{key}/plots/{name}.svg", path, &r), 400);
    CHECK_STR_EQ(err_field(&r), "name");
    resp_fini(&r);
    const char *absent = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
    snprintf(path, sizeof path, "/v1/results/%s", absent);
    CHECK_INT_EQ(get(&d, "/v1/results/{key}", path, &r), 404);
    CHECK_STR_EQ(err_field(&r), "key");
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/results/%s/waveform", absent);
    CHECK_INT_EQ(get(&d, "/v1/results/{key}/waveform", path, &r), 404);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/results/%s/plots/waveform.svg", absent);
    CHECK_INT_EQ(get(&d, "/v1/results/{key}/plots/{name}.svg", path, &r), 404);
    CHECK_STR_EQ(err_field(&r), "key");
    resp_fini(&r);

    /* Lists and paging. */
    CHECK_INT_EQ(get(&d, "/v1/results", "/v1/results?S=14.385&kappa_c=1.5", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "results")), 1);
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/results", "/v1/results?S=16.125", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "results")), 0);
    resp_fini(&r);
    char sc[256];
    scene(sc, sizeof sc, "12.875", "0.25");
    long long id2 = submit(&d, sc, 202);
    CHECK_STR_EQ(wait_state(&d, id2, "COMPLETE", 60), "COMPLETE");
    CHECK_INT_EQ(get(&d, "/v1/jobs", "/v1/jobs?state=COMPLETE&limit=1", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "jobs")), 1);
    const char *cursor = jstr(r.json, "next_cursor");
    CHECK(cursor != NULL);
    snprintf(path, sizeof path, "/v1/jobs?state=COMPLETE&limit=5&cursor=%s", cursor ? cursor : "1");
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/jobs", path, &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "jobs")), 1);
    CHECK(json_is_null(json_object_get(r.json, "next_cursor")));
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/results", "/v1/results?limit=1", &r), 200);
    cursor = jstr(r.json, "next_cursor");
    CHECK(cursor != NULL);
    snprintf(path, sizeof path, "/v1/results?cursor=%s", cursor ? cursor : "");
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/results", path, &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "results")), 1);
    resp_fini(&r);

    /* Not found, conflict. */
    CHECK_INT_EQ(get(&d, "/v1/jobs/{id}", "/v1/jobs/987654", &r), 404);
    CHECK_STR_EQ(err_field(&r), "id");
    resp_fini(&r);
    CHECK_INT_EQ(
        http(&d, "POST", "/v1/jobs/{id}:cancel", "/v1/jobs/987654:cancel", NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 404);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", id);
    CHECK_INT_EQ(http(&d, "POST", "/v1/jobs/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 409);
    CHECK_STR_EQ(err_code(&r), "conflict");
    resp_fini(&r);

    /* Media type and body cap (declared length); a chunked body is refused (411: bodies come
     * with a Content-Length), whatever its size. */
    const char *text_ct[] = {"Content-Type: text/plain", NULL};
    CHECK_INT_EQ(http(&d, "POST", "/v1/jobs", "/v1/jobs", text_ct, "{}", -1, &r), 0);
    CHECK_INT_EQ(r.status, 415);
    CHECK_STR_EQ(err_field(&r), "Content-Type");
    resp_fini(&r);
    size_t big = (1u << 20) + 4096;
    char *huge = malloc(big + 1);
    CHECK(huge != NULL);
    if (huge) {
        memset(huge, ' ', big);
        huge[0] = '{';
        huge[big - 1] = '}';
        huge[big] = '\0';
        CHECK_INT_EQ(http(&d, "POST", "/v1/jobs", "/v1/jobs", JSON_CT, huge, (long)big, &r), 0);
        CHECK_INT_EQ(r.status, 413);
        CHECK_STR_EQ(err_field(&r), "body");
        resp_fini(&r);
        const char *chunked[] = {"Content-Type: application/json", "Transfer-Encoding: chunked",
                                 NULL};
        CHECK_INT_EQ(http(&d, "POST", "/v1/jobs", "/v1/jobs", chunked, huge, (long)big, &r), 0);
        CHECK_INT_EQ(r.status, 411);
        CHECK_STR_EQ(err_field(&r), "Transfer-Encoding");
        resp_fini(&r);
        CHECK_INT_EQ(http(&d, "POST", "/v1/jobs", "/v1/jobs", chunked, "{}", 2, &r), 0);
        CHECK_INT_EQ(r.status, 411);
        resp_fini(&r);
        free(huge);
    }
    check_healthy(&d);
    CHECK_INT_EQ(get(&d, "/metrics", "/metrics", &r), 200);
    CHECK(r.body && strstr(r.body, "archsim_cache_hits_total 2") != NULL);
    CHECK(r.body && strstr(r.body, "archsim_job_wall_seconds_count 2") != NULL);
    resp_fini(&r);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

typedef struct {
    const daemon_t *d;
    const char *body;
    pthread_barrier_t *barrier;
    long status;
    long long id;
    int deduplicated;
} dedupe_arg;

static void *dedupe_client(void *p)
{
    dedupe_arg *a = p;
    pthread_barrier_wait(a->barrier);
    resp r;
    a->status = post_json(a->d, "/v1/jobs", "/v1/jobs", a->body, &r);
    a->id = (long long)json_integer_value(json_object_get(r.json, "id"));
    a->deduplicated = json_is_true(json_object_get(r.json, "deduplicated"));
    resp_fini(&r);
    return NULL;
}

/* dedupe: eight clients submit one scene at once while the only worker is busy with an endless
 * job (so the scene's job is certainly still QUEUED when the last of them arrives, however fast
 * the engine is): all eight get 202 and the same id, one of them the fresh job; once the
 * blocker is canceled the job COMPLETEs and the scene again is a cache hit (200). */
static void phase_dedupe(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", "--http-threads", "4", NULL};
    if (daemon_start(&d, "dedupe.db", flags) != 0) {
        CHECK(0);
        return;
    }
    enum { N = 8 };
    char sc[256], blocker[256];
    endless_scene(blocker, sizeof blocker, "13.5");
    long long id_blocker = submit(&d, blocker, 202);
    CHECK_STR_EQ(wait_state(&d, id_blocker, "RUNNING", 90), "RUNNING");
    scene(sc, sizeof sc, "13.625", "1.5");
    pthread_barrier_t barrier;
    pthread_barrier_init(&barrier, NULL, N);
    pthread_t th[N];
    dedupe_arg args[N];
    for (int i = 0; i < N; ++i) {
        args[i] = (dedupe_arg){.d = &d, .body = sc, .barrier = &barrier};
        CHECK_INT_EQ(pthread_create(&th[i], NULL, dedupe_client, &args[i]), 0);
    }
    for (int i = 0; i < N; ++i)
        pthread_join(th[i], NULL);
    pthread_barrier_destroy(&barrier);
    int fresh = 0;
    for (int i = 0; i < N; ++i) {
        CHECK_INT_EQ(args[i].status, 202);
        CHECK_INT_EQ(args[i].id, args[0].id);
        fresh += !args[i].deduplicated;
    }
    CHECK_INT_EQ(fresh, 1);
    resp r;
    CHECK_INT_EQ(get(&d, "/v1/jobs", "/v1/jobs", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "jobs")), 2); /* the blocker and it */
    resp_fini(&r);
    cancel_job(&d, id_blocker);
    CHECK_STR_EQ(wait_state(&d, id_blocker, "CANCELED", 90), "CANCELED");
    CHECK_STR_EQ(wait_state(&d, args[0].id, "COMPLETE", 90), "COMPLETE");
    submit(&d, sc, 200);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* cancel: job A RUNNING (an endless scene: it cannot end before the cancel reaches it), B queued
 * behind it (one worker). Expected: B canceled at once (200 CANCELED); A's cancel is 202 and A
 * ends CANCELED with code canceled (waited for up to 60 s; the latency is printed, not bounded:
 * docs/service.md gives the measured figure), a second cancel is 409; A submitted again runs
 * again; SIGINT with it running stops the daemon with status 0 (daemon_stop's 60 s wait). */
static void phase_cancel(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", NULL};
    if (daemon_start(&d, "cancel.db", flags) != 0) {
        CHECK(0);
        return;
    }
    char a[256], b[256], path[64];
    endless_scene(a, sizeof a, "15.125");
    endless_scene(b, sizeof b, "15.375");
    long long ida = submit(&d, a, 202);
    CHECK_STR_EQ(wait_state(&d, ida, "RUNNING", 90), "RUNNING");
    long long idb = submit(&d, b, 202);
    resp r;
    /* Queued: canceled at once. */
    snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", idb);
    CHECK_INT_EQ(http(&d, "POST", "/v1/jobs/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 200);
    CHECK_STR_EQ(jstr(r.json, "state"), "CANCELED");
    resp_fini(&r);
    /* Running: stops (the sleep only lets the run get into its stride; A is endless). */
    sleep_s(0.3);
    snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", ida);
    double t0 = now_s();
    CHECK_INT_EQ(http(&d, "POST", "/v1/jobs/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 202);
    CHECK(json_is_true(json_object_get(r.json, "cancel_requested")));
    resp_fini(&r);
    CHECK_STR_EQ(wait_state(&d, ida, "CANCELED", 60), "CANCELED");
    fprintf(stderr, "cancel latency: %.3f s (a measurement, not a bound)\n", now_s() - t0);
    json_t *job = job_json(&d, ida);
    CHECK_STR_EQ(json_string_value(json_object_get(json_object_get(job, "error"), "code")),
                 "canceled");
    json_decref(job);
    CHECK_INT_EQ(http(&d, "POST", "/v1/jobs/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 409);
    resp_fini(&r);
    /* A canceled key runs again when submitted again. */
    long long ida2 = submit(&d, a, 202);
    CHECK(ida2 != ida);
    CHECK_STR_EQ(wait_state(&d, ida2, "RUNNING", 90), "RUNNING");
    check_healthy(&d);
    /* Shutdown with a running job completes (status 0 within daemon_stop's wait). */
    t0 = now_s();
    CHECK_INT_EQ(daemon_stop(&d, SIGINT), 0);
    fprintf(stderr, "SIGINT shutdown with a running job: %.3f s (a measurement)\n", now_s() - t0);
}

/* queue: one worker, --queue-max 2; four endless scenes (the first must still be running and the
 * next two queued when the fourth arrives, however fast the engine is). Expected: the fourth is
 * 503 queue_full with Retry-After, a duplicate of a queued job is still answered, health counts
 * two queued; once the three are canceled there is room again. */
static void phase_queue(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", "--queue-max", "2", NULL};
    if (daemon_start(&d, "queue.db", flags) != 0) {
        CHECK(0);
        return;
    }
    char sc[4][256];
    const char *S[4] = {"16.125", "16.375", "16.625", "16.875"};
    for (int i = 0; i < 4; ++i)
        endless_scene(sc[i], sizeof sc[i], S[i]);
    long long ids[3];
    ids[0] = submit(&d, sc[0], 202);
    CHECK_STR_EQ(wait_state(&d, ids[0], "RUNNING", 90), "RUNNING");
    ids[1] = submit(&d, sc[1], 202);
    ids[2] = submit(&d, sc[2], 202);
    resp r;
    CHECK_INT_EQ(post_json(&d, "/v1/jobs", "/v1/jobs", sc[3], &r), 503);
    CHECK_STR_EQ(err_code(&r), "queue_full");
    CHECK(atoi(r.retry_after) > 0);
    resp_fini(&r);
    /* A duplicate of a queued job is still answered. */
    CHECK_INT_EQ(post_json(&d, "/v1/jobs", "/v1/jobs", sc[1], &r), 202);
    CHECK_INT_EQ(json_integer_value(json_object_get(r.json, "id")), ids[1]);
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/health", "/v1/health", &r), 200);
    CHECK_INT_EQ(json_integer_value(json_object_get(r.json, "queue_length")), 2);
    resp_fini(&r);
    for (int i = 0; i < 3; ++i) {
        char path[64];
        snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", ids[i]);
        CHECK_INT_EQ(http(&d, "POST", "/v1/jobs/{id}:cancel", path, NULL, NULL, 0, &r), 0);
        CHECK(r.status == 200 || r.status == 202);
        resp_fini(&r);
    }
    /* Room again. */
    submit(&d, sc[3], 202);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* progress.t of job id as the database holds it (the daemon stopped), -1 when there is none. */
static double stored_progress_t(const char *db, long long id)
{
    store *st = NULL;
    store_config cfg = {.path = db};
    store_error err;
    store_job job;
    double t = -1;
    if (store_open(&cfg, &st, &err) == STORE_OK && store_job_get(st, id, &job, &err) == STORE_OK) {
        json_t *p = job.progress ? json_loads(job.progress, 0, NULL) : NULL;
        if (json_is_number(json_object_get(p, "t")))
            t = json_number_value(json_object_get(p, "t"));
        json_decref(p);
        store_job_fini(&job);
    }
    store_close(st);
    return t;
}

/* The job is RUNNING again in attempt `attempts` and its new run is moving: progress.t above 0
 * and no longer t_stop, what the interrupted attempt left (the claim keeps the old progress).
 * Polls states only: nothing here depends on how fast the run is. */
static void check_resumed(const daemon_t *d, long long id, int attempts, double t_stop)
{
    CHECK_STR_EQ(wait_state(d, id, "RUNNING", 90), "RUNNING");
    double t = t_stop;
    long long seen_attempts = 0;
    for (double t0 = now_s();
         now_s() - t0 < 90 && !(t > 0 && t != t_stop && seen_attempts == attempts);) {
        json_t *job = job_json(d, id);
        seen_attempts = json_integer_value(json_object_get(job, "attempts"));
        json_t *pt = json_object_get(json_object_get(job, "progress"), "t");
        t = json_is_number(pt) ? json_number_value(pt) : t_stop;
        json_decref(job);
        sleep_s(0.05);
    }
    CHECK_INT_EQ(seen_attempts, attempts);
    CHECK(t > 0 && t != t_stop);
}

/* restart: SIGTERM with job A mid-run (an endless scene: certainly still running) and B, C
 * queued behind it (one worker). Expected: A back to QUEUED ("back to QUEUED (shutdown)" in the
 * log), three QUEUED jobs in the database after the stop; after the start A runs again in its
 * second attempt (RUNNING, attempts 2, progress moving), and once it is canceled B and C, which
 * waited through the restart, COMPLETE. */
static void phase_restart(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", NULL};
    if (daemon_start(&d, "restart.db", flags) != 0) {
        CHECK(0);
        return;
    }
    char a[256], b[256], c[256];
    endless_scene(a, sizeof a, "17.125"); /* running at the stop, however fast the engine */
    scene(b, sizeof b, "17.375", "0.25");
    scene(c, sizeof c, "17.625", "0.25");
    long long ida = submit(&d, a, 202);
    CHECK_STR_EQ(wait_state(&d, ida, "RUNNING", 90), "RUNNING");
    long long idb = submit(&d, b, 202);
    long long idc = submit(&d, c, 202);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
    CHECK(log_contains(&d, "back to QUEUED (shutdown)"));
    {
        store *st = NULL;
        store_config cfg = {.path = d.db};
        store_error err;
        CHECK_INT_EQ(store_open(&cfg, &st, &err), STORE_OK);
        store_stats stats;
        CHECK_INT_EQ(store_get_stats(st, &stats, &err), STORE_OK);
        CHECK_INT_EQ(stats.jobs[STORE_JOB_QUEUED], 3);
        store_close(st);
    }
    double t_stop = stored_progress_t(d.db, ida);
    if (daemon_start(&d, "restart.db", flags) != 0) {
        CHECK(0);
        return;
    }
    check_resumed(&d, ida, 2, t_stop);
    cancel_job(&d, ida);
    CHECK_STR_EQ(wait_state(&d, ida, "CANCELED", 90), "CANCELED");
    CHECK_STR_EQ(wait_state(&d, idb, "COMPLETE", 90), "COMPLETE");
    CHECK_STR_EQ(wait_state(&d, idc, "COMPLETE", 90), "COMPLETE");
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* kill9: SIGKILL with job A mid-run (endless scene) and B queued. Expected: the restart puts
 * A back in the queue ("1 interrupted job(s) back in the queue"), A runs again (RUNNING,
 * attempts 2, progress moving); once A is canceled, B COMPLETEs; the database passes
 * store_check afterwards. */
static void phase_kill9(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", NULL};
    if (daemon_start(&d, "kill9.db", flags) != 0) {
        CHECK(0);
        return;
    }
    char a[256], b[256];
    endless_scene(a, sizeof a, "13.125"); /* running at the kill, however fast the engine */
    scene(b, sizeof b, "13.375", "0.25");
    long long ida = submit(&d, a, 202);
    CHECK_STR_EQ(wait_state(&d, ida, "RUNNING", 90), "RUNNING");
    long long idb = submit(&d, b, 202);
    CHECK_INT_EQ(daemon_stop(&d, SIGKILL), 128 + SIGKILL);
    double t_stop = stored_progress_t(d.db, ida);
    if (daemon_start(&d, "kill9.db", flags) != 0) {
        CHECK(0);
        return;
    }
    CHECK(log_contains(&d, "1 interrupted job(s) back in the queue"));
    check_resumed(&d, ida, 2, t_stop);
    cancel_job(&d, ida);
    CHECK_STR_EQ(wait_state(&d, ida, "CANCELED", 90), "CANCELED");
    CHECK_STR_EQ(wait_state(&d, idb, "COMPLETE", 90), "COMPLETE");
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
    store *st = NULL;
    store_config cfg = {.path = d.db};
    store_error err;
    CHECK_INT_EQ(store_open(&cfg, &st, &err), STORE_OK);
    CHECK_INT_EQ(store_check(st, &err), STORE_OK);
    store_close(st);
}

typedef struct {
    const char *method;
    const char *tmpl;
    const char *path;
    const char *ctype; /* NULL = none sent */
    const char *body;  /* NULL = none */
    long status;
    const char *field;
} bad_case;

/* Scenes within every field's range but over the daemon's limits together: 10^5 samples (up to
 * 260 MB as JSON, --result-max) and 16 times the accurate preset's work (--work-max). */
#define OVER_RESULT_MAX                                                                            \
    "{\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":10,\"output_dt\":1e-4}}"
#define OVER_WORK_MAX                                                                              \
    "{\"numerics\":{\"Q\":400,\"head_nf\":12,\"head_nq\":12},\"run\":{\"t_end\":1000,"          \
    "\"output_dt\":10}}"

static void phase_malformed(void)
{
    daemon_t d;
    if (daemon_start(&d, "malformed.db", NULL) != 0) {
        CHECK(0);
        return;
    }
    const char *J = "application/json";
    static const char nbsp[] = "{\"params\":{\"S\":\"\xc3\x28\"}}";
    static const char badkey[] = "{\"params\":{\"\xff\xfe\":1}}";
    const bad_case cases[] = {
        /* Bad JSON. */
        {"POST", "/v1/jobs", "/v1/jobs", J, "{", 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "[1,2", 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "", 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":}", 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{} trailing", 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "[]", 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "42", 400, "body"},
        /* Wrong types. */
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":{\"S\":\"fast\"}}", 400, "params.S"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":{\"S\":true}}", 400, "params.S"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"numerics\":{\"Q\":20.5}}", 400, "numerics.Q"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"numerics\":{\"Q\":\"20\"}}", 400, "numerics.Q"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"effects\":{\"head\":3}}", 400, "effects.head"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"effects\":{\"head\":\"cube\"}}", 400,
         "effects.head"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":[1,2]}", 400, "params"},
        /* NaN and infinities. */
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":{\"S\":NaN}}", 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":{\"S\":Infinity}}", 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":{\"S\":-Infinity}}", 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":{\"S\":1e999}}", 400, "body"},
        /* Out of range. */
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":{\"S\":-2.5}}", 400, "params.S"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"numerics\":{\"Q\":0}}", 400, "numerics.Q"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"numerics\":{\"Q\":30}}", 400, "numerics.Q"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"run\":{\"t_end\":-5}}", 400, "run.t_end"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"numerics\":{\"rtol\":0}}", 400, "numerics.rtol"},
        /* Unknown and duplicate keys. */
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"foo\":1}", 400, "foo"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":{\"SS\":1}}", 400, "params.SS"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"params\":{\"S\":14,\"S\":15}}", 400, "body"},
        /* Huge discretisation. */
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"numerics\":{\"Q\":100000}}", 400, "numerics.Q"},
        {"POST", "/v1/jobs", "/v1/jobs", J, "{\"numerics\":{\"head_nf\":1000}}", 400,
         "numerics.head_nf"},
        /* Within every field's range but too costly together (issue 14): months of work and a
         * 16 GB sample buffer; a 260 MB result; 16 times the accurate preset's work. */
        {"POST", "/v1/jobs", "/v1/jobs", J,
         "{\"numerics\":{\"Q\":400},\"run\":{\"t_end\":100000,\"stop_when_periodic\":false,"
         "\"max_beats\":0}}",
         400, "run.output_dt"},
        {"POST", "/v1/jobs", "/v1/jobs", J, OVER_RESULT_MAX, 400, "run.output_dt"},
        {"POST", "/v1/jobs", "/v1/jobs", J, OVER_WORK_MAX, 400, "run.t_end"},
        /* Invalid UTF-8. */
        {"POST", "/v1/jobs", "/v1/jobs", J, nbsp, 400, "body"},
        {"POST", "/v1/jobs", "/v1/jobs", J, badkey, 400, "body"},
        /* Media type, query on submit. */
        {"POST", "/v1/jobs", "/v1/jobs", "text/plain", "{}", 415, "Content-Type"},
        {"POST", "/v1/jobs", "/v1/jobs", NULL, "{}", 415, "Content-Type"},
        {"POST", "/v1/jobs", "/v1/jobs?x=1", J, "{}", 400, "x"},
        /* Bad ids and keys. */
        {"GET", "/v1/jobs/{id}", "/v1/jobs/abc", NULL, NULL, 400, "id"},
        {"GET", "/v1/jobs/{id}", "/v1/jobs/-1", NULL, NULL, 400, "id"},
        {"GET", "/v1/jobs/{id}", "/v1/jobs/0", NULL, NULL, 400, "id"},
        {"GET", "/v1/jobs/{id}", "/v1/jobs/99999999999999999999", NULL, NULL, 400, "id"},
        {"POST", "/v1/jobs/{id}:cancel", "/v1/jobs/1x:cancel", NULL, NULL, 400, "id"},
        {"GET", "/v1/results/{key}", "/v1/results/xyz", NULL, NULL, 400, "key"},
        {"GET", "/v1/results/{key}",
         "/v1/results/0123456789ABCDEF0123456789abcdef0123456789abcdef0123456789abcdef", NULL, NULL,
         400, "key"},
        {"GET", "/v1/results/{key}/waveform", "/v1/results/12/waveform", NULL, NULL, 400, "key"},
        {"GET", "/v1/results/{key}/plots/{name}.svg", "/v1/results/zz/plots/shape.svg", NULL, NULL,
         400, "key"},
        /* Bad query parameters. */
        {"GET", "/v1/jobs", "/v1/jobs?state=DONE", NULL, NULL, 400, "state"},
        {"GET", "/v1/jobs", "/v1/jobs?limit=0", NULL, NULL, 400, "limit"},
        {"GET", "/v1/jobs", "/v1/jobs?limit=abc", NULL, NULL, 400, "limit"},
        {"GET", "/v1/jobs", "/v1/jobs?limit=5000", NULL, NULL, 400, "limit"},
        {"GET", "/v1/jobs", "/v1/jobs?cursor=x", NULL, NULL, 400, "cursor"},
        {"GET", "/v1/jobs", "/v1/jobs?bogus=1", NULL, NULL, 400, "bogus"},
        {"GET", "/v1/jobs", "/v1/jobs?limit=1&limit=2", NULL, NULL, 400, "limit"},
        {"GET", "/v1/results", "/v1/results?S=abc", NULL, NULL, 400, "S"},
        {"GET", "/v1/results", "/v1/results?rho=nan", NULL, NULL, 400, "rho"},
        {"GET", "/v1/results", "/v1/results?M=inf", NULL, NULL, 400, "M"},
        {"GET", "/v1/results", "/v1/results?kappa_c=", NULL, NULL, 400, "kappa_c"},
        {"GET", "/v1/results", "/v1/results?cursor=zz", NULL, NULL, 400, "cursor"},
        {"GET", "/v1/health", "/v1/health?verbose=1", NULL, NULL, 400, "verbose"},
        {"GET", "/v1/version", "/v1/version?format=xml", NULL, NULL, 400, "format"},
        {"GET", "/v1/fields", "/v1/fields?path=params.S", NULL, NULL, 400, "path"},
        {"GET", "/metrics", "/metrics?name[]=x", NULL, NULL, 400, "name[]"},
        {"GET", "/v1/results/{key}/waveform",
         "/v1/results/0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef/"
         "waveform?fmt=csv",
         NULL, NULL, 400, "fmt"},
        /* Studies: the spec's JSON paths, the plan's runs, ids and queries. */
        {"POST", "/v1/studies", "/v1/studies", J, "{", 400, "body"},
        {"POST", "/v1/studies", "/v1/studies", J, "[]", 400, "body"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"bogus\":1}", 400, "bogus"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"quick\":1}", 400, "quick"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"t_end\":-4.5}", 400, "t_end"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"wall_budget\":\"x\"}", 400, "wall_budget"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"scene\":{\"params\":{\"S\":\"fast\"}}}", 400,
         "scene.params.S"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"scene\":[]}", 400, "scene"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"ladders\":{\"Q\":[20.5]}}", 400,
         "ladders.Q[0]"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"ladders\":{\"Q\":[20,30]}}", 400,
         "ladders.Q[1]"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"ladders\":{\"head\":[{\"head_nf\":2}]}}", 400,
         "ladders.head[0].head_nq"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"ladders\":{\"eps\":[0.01,-0.02]}}", 400,
         "ladders.eps[1]"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"ladders\":{\"rtol\":[1,1,1,1,1,1,1,1,1,1,"
         "1,1,1,1,1,1,1]}}", 400, "ladders.rtol"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"ladders\":{\"dt\":[1]}}", 400, "ladders.dt"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"reference\":{\"rtol\":0}}", 400,
         "reference.rtol"},
        {"POST", "/v1/studies", "/v1/studies", J, "{\"reference\":{\"head_nq\":7}}", 400,
         "reference.head_nq"},
        {"POST", "/v1/studies", "/v1/studies", "text/plain", "{}", 415, "Content-Type"},
        {"POST", "/v1/studies", "/v1/studies?x=1", J, "{}", 400, "x"},
        {"GET", "/v1/studies", "/v1/studies?limit=0", NULL, NULL, 400, "limit"},
        {"GET", "/v1/studies", "/v1/studies?cursor=x", NULL, NULL, 400, "cursor"},
        {"GET", "/v1/studies/{id}", "/v1/studies/abc", NULL, NULL, 400, "id"},
        {"GET", "/v1/studies/{id}", "/v1/studies/0", NULL, NULL, 400, "id"},
        {"GET", "/v1/studies/{id}/accuracy.csv", "/v1/studies/x1/accuracy.csv", NULL, NULL, 400,
         "id"},
        {"GET", "/v1/studies/{id}/orders.csv", "/v1/studies/-2/orders.csv", NULL, NULL, 400, "id"},
        {"GET", "/v1/studies/{id}/work_precision.svg", "/v1/studies/1.5/work_precision.svg", NULL,
         NULL, 400, "id"},
        {"POST", "/v1/studies/{id}:cancel", "/v1/studies/1x:cancel", NULL, NULL, 400, "id"},
        {"GET", NULL, "/v1/studies/1/table.txt", NULL, NULL, 404, "path"},
        {"POST", "/v1/chains", "/v1/chains", J, "{", 400, "body"},
        {"POST", "/v1/chains", "/v1/chains", J, "[]", 400, "body"},
        {"POST", "/v1/chains", "/v1/chains", J, "{\"bogus\":1,\"steps\":[{}]}", 400, "bogus"},
        {"POST", "/v1/chains", "/v1/chains", J, "{\"steps\":[]}", 400, "steps"},
        {"POST", "/v1/chains", "/v1/chains", J, "{\"steps\":{}}", 400, "steps"},
        {"POST", "/v1/chains", "/v1/chains", J, "{\"steps\":[{},3]}", 400, "steps[1]"},
        {"POST", "/v1/chains", "/v1/chains", J, "{\"steps\":[{\"params.S\":-1}]}", 400,
         "steps[0].params.S"},
        {"POST", "/v1/chains", "/v1/chains", J, "{\"steps\":[{\"params.nope\":1}]}", 400,
         "steps[0].params.nope"},
        {"POST", "/v1/chains", "/v1/chains", J, "{\"scene\":[],\"steps\":[{}]}", 400, "scene"},
        /* The limits of POST /v1/jobs, per step (issue 23 item 3: a chain skipped them). */
        {"POST", "/v1/chains", "/v1/chains", J,
         "{\"scene\":" OVER_RESULT_MAX ",\"steps\":[{}]}",
         400, "steps[0].run.output_dt"},
        {"POST", "/v1/chains", "/v1/chains", J,
         "{\"scene\":" OVER_WORK_MAX ",\"steps\":[{}]}",
         400, "steps[0].run.t_end"},
        {"POST", "/v1/chains", "/v1/chains", J,
         "{\"scene\":{\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":10,"
         "\"output_dt\":1}},\"steps\":[{},{\"run.output_dt\":1e-4}]}",
         400, "steps[1].run.output_dt"},
        {"POST", "/v1/chains", "/v1/chains", J, "{\"from\":\"abc\",\"steps\":[{}]}", 400, "from"},
        {"POST", "/v1/chains", "/v1/chains", "text/plain", "{}", 415, "Content-Type"},
        {"POST", "/v1/chains", "/v1/chains?x=1", J, "{}", 400, "x"},
        {"GET", "/v1/chains", "/v1/chains?limit=0", NULL, NULL, 400, "limit"},
        {"GET", "/v1/chains", "/v1/chains?cursor=x", NULL, NULL, 400, "cursor"},
        {"GET", "/v1/chains/{id}", "/v1/chains/abc", NULL, NULL, 400, "id"},
        {"GET", "/v1/chains/{id}", "/v1/chains/1?x=2", NULL, NULL, 400, "x"},
        {"POST", "/v1/chains/{id}:cancel", "/v1/chains/1x:cancel", NULL, NULL, 400, "id"},
        {"GET", NULL, "/v1/chains/1/steps", NULL, NULL, 404, "path"},
        {"POST", "/v1/fits", "/v1/fits", J, "{", 400, "body"},
        {"POST", "/v1/fits", "/v1/fits", J, "[]", 400, "body"},
        {"POST", "/v1/fits", "/v1/fits", J, "{\"bogus\":1}", 400, "bogus"},
        {"POST", "/v1/fits", "/v1/fits", J, "{}", 400, "profile_csv"},
        {"POST", "/v1/fits", "/v1/fits", J,
         "{\"profile_csv\":\"s_um,mean_abs_kappa_per_um\\n0,1\\n2,1\\n1,1\\n3,1\\n\"}", 400,
         "profile_csv"},
        {"POST", "/v1/fits", "/v1/fits", J,
         "{\"profile_csv\":\"s_um,mean_abs_kappa_per_um\\n0,1\\n1,nan\\n2,1\\n3,1\\n\"}", 400,
         "profile_csv"},
        {"POST", "/v1/fits", "/v1/fits", J,
         "{\"shapes_csv\":\"frame,point,x_um,y_um\\n0,1,0,0\\n\"}", 400, "shapes_csv"},
        {"POST", "/v1/fits", "/v1/fits", J, "{\"profile_csv\":\"x\",\"refine\":65}", 400,
         "refine"},
        {"POST", "/v1/fits", "/v1/fits", J, "{\"profile_csv\":\"x\",\"rank\":\"l2\"}", 400,
         "rank"},
        {"POST", "/v1/fits", "/v1/fits", J,
         "{\"profile_csv\":\"x\",\"l_min_um\":50,\"l_max_um\":40}", 400, "l_max_um"},
        {"POST", "/v1/fits", "/v1/fits", "text/plain", "{}", 415, "Content-Type"},
        {"POST", "/v1/fits", "/v1/fits?x=1", J, "{}", 400, "x"},
        {"GET", "/v1/fits", "/v1/fits?x=1", NULL, NULL, 400, "x"},
        {"GET", "/v1/fits/{id}", "/v1/fits/abc", NULL, NULL, 400, "id"},
        {"GET", "/v1/fits", "/v1/fits?cursor=x", NULL, NULL, 400, "cursor"},
        {"POST", "/v1/fits/{id}:cancel", "/v1/fits/0:cancel", NULL, NULL, 400, "id"},
        {"POST", "/v1/fits/{id}:cancel", "/v1/fits/1:cancel?x=1", NULL, NULL, 400, "x"},
        {"GET", "/v1/fits/{id}/ranking.csv", "/v1/fits/0/ranking.csv", NULL, NULL, 400, "id"},
        {"GET", "/v1/fits/{id}/profile.svg", "/v1/fits/x/profile.svg", NULL, NULL, 400, "id"},
        {"GET", "/v1/fits/{id}/waveforms.svg", "/v1/fits/-1/waveforms.svg", NULL, NULL, 400,
         "id"},
        {"GET", NULL, "/v1/fits/1/table.txt", NULL, NULL, 404, "path"},
        /* Unknown paths. */
        {"GET", NULL, "/v2/jobs", NULL, NULL, 404, "path"},
        {"GET", NULL,
         "/v1/results/0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef/x", NULL,
         NULL, 404, "path"},
        {"GET", NULL, "/v1/jobs/1/extra", NULL, NULL, 404, "path"},
    };
    size_t n = sizeof cases / sizeof cases[0];
    CHECK(n >= 30);
    for (size_t i = 0; i < n; ++i) {
        const bad_case *c = &cases[i];
        char ct[96];
        const char *hdr[2] = {NULL, NULL};
        if (c->ctype) {
            snprintf(ct, sizeof ct, "Content-Type: %s", c->ctype);
            hdr[0] = ct;
        }
        resp r;
        CHECK_INT_EQ(http(&d, c->method, c->tmpl, c->path, hdr, c->body, -1, &r), 0);
        if (r.status != c->status || !err_field(&r) || strcmp(err_field(&r), c->field) != 0)
            fprintf(stderr, "case %zu: %s %s %s -> %ld %s\n", i, c->method, c->path,
                    c->body ? c->body : "", r.status, r.body ? r.body : "");
        CHECK_INT_EQ(r.status, c->status);
        CHECK_STR_EQ(err_field(&r), c->field);
        CHECK(err_code(&r) != NULL);
        resp_fini(&r);
        check_healthy(&d);
    }
    check_healthy(&d);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* Write text to path with mode (the daemon refuses a token file group or others can read). */
static int write_file_mode(const char *path, const char *text, mode_t mode)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    int ok = fputs(text, f) >= 0;
    ok &= fclose(f) == 0;
    return ok && chmod(path, mode) == 0 ? 0 : -1;
}

/* Auth: every operation but health needs the token; the file's blanks are trimmed, the scheme
 * is case-insensitive, a long token is compared whole (not cut at 255 characters). */
static void phase_auth(void)
{
    char token_file[300];
    snprintf(token_file, sizeof token_file, "%s/token", tmp_dir);
    char long_token[400];
    memset(long_token, 'k', 300);
    long_token[300] = '\0';
    char long_file[300], long_text[420];
    snprintf(long_file, sizeof long_file, "%s/long_token", tmp_dir);
    snprintf(long_text, sizeof long_text, "%s\n", long_token);
    CHECK_INT_EQ(write_file_mode(token_file, " \ts3cr3t-t0ken-7f2a9c41 \r\n\n", 0600), 0);
    CHECK_INT_EQ(write_file_mode(long_file, long_text, 0400), 0);
    daemon_t d;
    const char *const flags[] = {"--token-file", token_file, NULL};
    if (daemon_start(&d, "auth.db", flags) != 0) {
        CHECK(0);
        return;
    }
    const char *K = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
    char pk[128], pw[160], pp[192];
    snprintf(pk, sizeof pk, "/v1/results/%s", K);
    snprintf(pw, sizeof pw, "/v1/results/%s/waveform", K);
    snprintf(pp, sizeof pp, "/v1/results/%s/plots/shape.svg", K);
    struct {
        const char *method, *tmpl, *path;
    } ops[] = {
        {"GET", "/v1/version", "/v1/version"},
        {"GET", "/v1/fields", "/v1/fields"},
        {"GET", "/metrics", "/metrics"},
        {"GET", "/v1/jobs", "/v1/jobs"},
        {"POST", "/v1/jobs", "/v1/jobs"},
        {"GET", "/v1/jobs/{id}", "/v1/jobs/1"},
        {"POST", "/v1/jobs/{id}:cancel", "/v1/jobs/1:cancel"},
        {"GET", "/v1/results", "/v1/results"},
        {"GET", "/v1/results/{key}", pk},
        {"GET", "/v1/results/{key}/waveform", pw},
        {"GET", "/v1/results/{key}/plots/{name}.svg", pp},
        {"GET", "/v1/studies", "/v1/studies"},
        {"POST", "/v1/studies", "/v1/studies"},
        {"GET", "/v1/studies/{id}", "/v1/studies/1"},
        {"POST", "/v1/studies/{id}:cancel", "/v1/studies/1:cancel"},
        {"GET", "/v1/studies/{id}/accuracy.csv", "/v1/studies/1/accuracy.csv"},
        {"GET", "/v1/studies/{id}/orders.csv", "/v1/studies/1/orders.csv"},
        {"GET", "/v1/studies/{id}/work_precision.svg", "/v1/studies/1/work_precision.svg"},
        {"GET", "/v1/chains", "/v1/chains"},
        {"POST", "/v1/chains", "/v1/chains"},
        {"GET", "/v1/chains/{id}", "/v1/chains/1"},
        {"POST", "/v1/chains/{id}:cancel", "/v1/chains/1:cancel"},
        {"GET", "/v1/sweeps", "/v1/sweeps"},
        {"POST", "/v1/sweeps", "/v1/sweeps"},
        {"GET", "/v1/sweeps/{id}", "/v1/sweeps/1"},
        {"POST", "/v1/sweeps/{id}:cancel", "/v1/sweeps/1:cancel"},
        {"GET", "/v1/sweeps/{id}/table", "/v1/sweeps/1/table"},
        {"GET", "/v1/sweeps/{id}/table.csv", "/v1/sweeps/1/table.csv"},
        {"GET", "/v1/sweeps/{id}/phase.svg", "/v1/sweeps/1/phase.svg"},
        {"GET", "/v1/fits", "/v1/fits"},
        {"POST", "/v1/fits", "/v1/fits"},
        {"GET", "/v1/fits/{id}", "/v1/fits/1"},
        {"POST", "/v1/fits/{id}:cancel", "/v1/fits/1:cancel"},
        {"GET", "/v1/fits/{id}/ranking.csv", "/v1/fits/1/ranking.csv"},
        {"GET", "/v1/fits/{id}/profile.svg", "/v1/fits/1/profile.svg"},
        {"GET", "/v1/fits/{id}/waveforms.svg", "/v1/fits/1/waveforms.svg"},
    };
    const char *wrong[] = {"Authorization: Bearer not-the-token-at-all",
                           "Content-Type: application/json", NULL};
    const char *right[] = {"Authorization: Bearer s3cr3t-t0ken-7f2a9c41", NULL};
    const char *lower[] = {"Authorization: bearer  s3cr3t-t0ken-7f2a9c41", NULL};
    const char *no_space[] = {"Authorization: Bearers3cr3t-t0ken-7f2a9c41", NULL};
    for (size_t i = 0; i < sizeof ops / sizeof ops[0]; ++i) {
        resp r;
        CHECK_INT_EQ(http(&d, ops[i].method, ops[i].tmpl, ops[i].path, NULL, NULL, 0, &r), 0);
        CHECK_INT_EQ(r.status, 401);
        CHECK_STR_EQ(err_field(&r), "Authorization");
        resp_fini(&r);
        CHECK_INT_EQ(http(&d, ops[i].method, ops[i].tmpl, ops[i].path, wrong, "{}", -1, &r), 0);
        CHECK_INT_EQ(r.status, 401);
        resp_fini(&r);
    }
    resp r;
    CHECK_INT_EQ(http(&d, "GET", "/v1/jobs", "/v1/jobs", right, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 200);
    resp_fini(&r);
    CHECK_INT_EQ(http(&d, "GET", "/v1/jobs", "/v1/jobs", lower, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 200);
    resp_fini(&r);
    CHECK_INT_EQ(http(&d, "GET", "/v1/jobs", "/v1/jobs", no_space, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 401);
    resp_fini(&r);
    check_healthy(&d); /* health needs no token */
    /* Nor do the dashboard's page and assets (they carry no data: the page's API calls carry
     * the token), each with its Content-Type and the Content-Security-Policy; a query parameter
     * is refused as anywhere, and a path beside them still needs the token. */
    static const struct {
        const char *path, *ctype;
    } pages[] = {{"/", "text/html; charset=utf-8"},
                 {"/dashboard.js", "text/javascript; charset=utf-8"},
                 {"/dashboard.css", "text/css; charset=utf-8"},
                 {"/favicon.svg", "image/svg+xml"}};
    for (size_t i = 0; i < sizeof pages / sizeof pages[0]; ++i) {
        CHECK_INT_EQ(http(&d, "GET", pages[i].path, pages[i].path, NULL, NULL, 0, &r), 0);
        CHECK_INT_EQ(r.status, 200);
        CHECK_STR_EQ(r.ctype, pages[i].ctype);
        CHECK(strstr(r.csp, "default-src 'none'") != NULL);
        CHECK(strstr(r.csp, "script-src 'self';") != NULL);
        CHECK(r.len > 100);
        resp_fini(&r);
        char q[64];
        snprintf(q, sizeof q, "%s?v=1", pages[i].path);
        CHECK_INT_EQ(http(&d, "GET", pages[i].path, q, NULL, NULL, 0, &r), 0);
        CHECK_INT_EQ(r.status, 400);
        CHECK_STR_EQ(err_field(&r), "v");
        resp_fini(&r);
    }
    CHECK_INT_EQ(http(&d, "GET", NULL, "/index.html", NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 401);
    resp_fini(&r);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);

    /* A 300-character token: the whole of it opens, its first 255 characters do not. */
    const char *const lflags[] = {"--token-file", long_file, NULL};
    if (daemon_start(&d, "auth_long.db", lflags) != 0) {
        CHECK(0);
        return;
    }
    char whole[440], cut[440];
    snprintf(whole, sizeof whole, "Authorization: Bearer %s", long_token);
    snprintf(cut, sizeof cut, "Authorization: Bearer %.255s", long_token);
    const char *hw[] = {whole, NULL}, *hc[] = {cut, NULL};
    CHECK_INT_EQ(http(&d, "GET", "/v1/jobs", "/v1/jobs", hw, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 200);
    resp_fini(&r);
    CHECK_INT_EQ(http(&d, "GET", "/v1/jobs", "/v1/jobs", hc, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 401);
    resp_fini(&r);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);

    /* The named opt-out starts an open bind without a token, and says so. */
    const char *const oflags[] = {"--listen", "0.0.0.0:0", "--insecure-no-token", NULL};
    if (daemon_start(&d, "auth_open.db", oflags) != 0) {
        CHECK(0);
        return;
    }
    check_healthy(&d);
    CHECK(log_contains(&d, "WARNING: --insecure-no-token"));
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* Run archsimd with args (NULL-terminated) to completion; returns its exit status, or -2 if it
 * was still running after 60 s (it started: killed; a refusal takes a moment even under a
 * sanitizer on a loaded machine, so only a daemon that started waits that long). */
static int run_archsimd(const char *const *args)
{
    const char *argv[16];
    int n = 0;
    argv[n++] = archsimd_path;
    for (int i = 0; args[i] && n < 15; ++i)
        argv[n++] = args[i];
    argv[n] = NULL;
    fflush(NULL);
    pid_t pid = fork();
    if (pid == 0) {
        if (!freopen("/dev/null", "w", stderr) || !freopen("/dev/null", "w", stdout))
            _exit(126);
        execv(archsimd_path, (char *const *)argv);
        _exit(127);
    }
    if (pid < 0)
        return -1;
    int st = 0;
    for (int i = 0; i < 2400; ++i) { /* 60 s: a daemon that started is killed and reported */
        if (waitpid(pid, &st, WNOHANG) == pid)
            return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        sleep_s(0.025);
    }
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
    return -2;
}

static void check_flags(void)
{
    char short_token[300], db[300];
    snprintf(short_token, sizeof short_token, "%s/short_token", tmp_dir);
    snprintf(db, sizeof db, "%s/flags.db", tmp_dir);
    CHECK_INT_EQ(write_file_mode(short_token, "abc\n", 0600), 0);
    char open_token[300], huge_token[300], blank_token[300];
    snprintf(open_token, sizeof open_token, "%s/open_token", tmp_dir);
    snprintf(huge_token, sizeof huge_token, "%s/huge_token", tmp_dir);
    snprintf(blank_token, sizeof blank_token, "%s/blank_token", tmp_dir);
    CHECK_INT_EQ(write_file_mode(open_token, "0123456789abcdef0123\n", 0644), 0);
    CHECK_INT_EQ(write_file_mode(blank_token, "0123456789 abcdef0123\n", 0600), 0);
    {
        static char huge[1100];
        memset(huge, 'h', 1025);
        huge[1025] = '\n';
        CHECK_INT_EQ(write_file_mode(huge_token, huge, 0600), 0);
    }
    const char *help[] = {"--help", NULL};
    CHECK_INT_EQ(run_archsimd(help), 0);
    const char *bad[][5] = {
        {"--workers", "0", NULL},
        {"--workers", "many", NULL},
        {"--queue-max", "-3", NULL},
        {"--listen", "127.0.0.1", NULL},
        {"--listen", "127.0.0.1:70000", NULL},
        {"--bogus", NULL},
        {"--db", NULL},
        {"--token-file", "/nonexistent/token", NULL},
        {"--token-file", short_token, NULL},
        {"--listen", "not-an-ip:0", "--db", db, NULL},
        /* A non-loopback bind needs a token; a token file others can read is refused, and so
         * is a token too long to keep whole or with a blank inside. */
        {"--listen", "0.0.0.0:0", "--db", db, NULL},
        {"--listen", "[::]:0", "--db", db, NULL},
        {"--token-file", open_token, "--db", db, NULL},
        {"--token-file", huge_token, "--db", db, NULL},
        {"--token-file", blank_token, "--db", db, NULL},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        int st = run_archsimd(bad[i]);
        if (st <= 0 || st >= 128)
            fprintf(stderr, "flags case %zu (%s %s) started or crashed (%d)\n", i, bad[i][0],
                    bad[i][1] ? bad[i][1] : "", st);
        CHECK(st > 0 && st < 128);
    }
}

static void phase_methods(void)
{
    check_flags();
    daemon_t d;
    if (daemon_start(&d, "methods.db", NULL) != 0) {
        CHECK(0);
        return;
    }
    const char *K = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
    char pk[128], pw[160], pp[192];
    snprintf(pk, sizeof pk, "/v1/results/%s", K);
    snprintf(pw, sizeof pw, "/v1/results/%s/waveform", K);
    snprintf(pp, sizeof pp, "/v1/results/%s/plots/shape.svg", K);
    struct {
        const char *method, *path, *allow;
    } cases[] = {
        {"DELETE", "/v1/health", "GET, HEAD"},
        {"POST", "/v1/version", "GET, HEAD"},
        {"PUT", "/metrics", "GET, HEAD"},
        {"DELETE", "/v1/jobs", "GET, HEAD, POST"},
        {"DELETE", "/v1/jobs/1", "GET, HEAD"},
        {"GET", "/v1/jobs/1:cancel", "POST"},
        {"POST", "/v1/results", "GET, HEAD"},
        {"DELETE", pk, "GET, HEAD"},
        {"PATCH", pw, "GET, HEAD"},
        {"POST", pp, "GET, HEAD"},
        {"DELETE", "/v1/studies", "GET, HEAD, POST"},
        {"DELETE", "/v1/studies/1", "GET, HEAD"},
        {"GET", "/v1/studies/1:cancel", "POST"},
        {"PUT", "/v1/studies/1/accuracy.csv", "GET, HEAD"},
        {"DELETE", "/v1/chains", "GET, HEAD, POST"},
        {"DELETE", "/v1/chains/1", "GET, HEAD"},
        {"GET", "/v1/chains/1:cancel", "POST"},
        {"POST", "/", "GET, HEAD"},
        {"PUT", "/dashboard.js", "GET, HEAD"},
        {"DELETE", "/v1/sweeps", "GET, HEAD, POST"},
        {"DELETE", "/v1/sweeps/1", "GET, HEAD"},
        {"GET", "/v1/sweeps/1:cancel", "POST"},
        {"POST", "/v1/sweeps/1/table.csv", "GET, HEAD"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        resp r;
        CHECK_INT_EQ(http(&d, cases[i].method, NULL, cases[i].path, NULL, NULL, 0, &r), 0);
        CHECK_INT_EQ(r.status, 405);
        CHECK_STR_EQ(r.allow, cases[i].allow);
        CHECK_STR_EQ(err_code(&r), "method_not_allowed");
        resp_fini(&r);
    }
    resp r;
    CHECK_INT_EQ(http(&d, "HEAD", NULL, "/v1/health", NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 200);
    resp_fini(&r);
    check_healthy(&d);
    /* The default loopback bind answers on [::1] too (where the host has IPv6). */
    if (log_contains(&d, "serving IPv4 loopback only")) {
        fprintf(stderr, "note: no IPv6 loopback on this host; [::1] not checked\n");
    } else {
        daemon_t d6 = d;
        snprintf(d6.base, sizeof d6.base, "http://[::1]:%u", d.port);
        check_healthy(&d6);
    }
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* archsim db: two databases with one result in common, merged twice, exported, vacuumed. */
static int run_cli(const char *args)
{
    const char *cli = getenv("ARCHSIM_CLI");
    if (!cli)
        return -1;
    char cmd[1400];
    snprintf(cmd, sizeof cmd, "'%s' %s", cli, args);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static size_t count_results(const char *db)
{
    store *st = NULL;
    store_config cfg = {.path = db, .read_only = 1};
    store_error err;
    store_stats stats = {0};
    if (store_open(&cfg, &st, &err) == STORE_OK)
        store_get_stats(st, &stats, &err);
    store_close(st);
    return stats.results;
}

static void phase_dbcli(void)
{
    if (!getenv("ARCHSIM_CLI")) {
        fprintf(stderr, "ARCHSIM_CLI not set\n");
        CHECK(0);
        return;
    }
    daemon_t a, b;
    char s1[256], s2[256], s3[256];
    scene(s1, sizeof s1, "14.125", "0.25");
    scene(s2, sizeof s2, "14.625", "0.25");
    scene(s3, sizeof s3, "14.875", "0.25");
    if (daemon_start(&a, "lab.db", NULL) != 0) {
        CHECK(0);
        return;
    }
    long long i1 = submit(&a, s1, 202), i2 = submit(&a, s2, 202);
    CHECK_STR_EQ(wait_state(&a, i1, "COMPLETE", 60), "COMPLETE");
    CHECK_STR_EQ(wait_state(&a, i2, "COMPLETE", 60), "COMPLETE");
    CHECK_INT_EQ(daemon_stop(&a, SIGTERM), 0);
    if (daemon_start(&b, "task.db", NULL) != 0) {
        CHECK(0);
        return;
    }
    long long j1 = submit(&b, s2, 202), j2 = submit(&b, s3, 202);
    CHECK_STR_EQ(wait_state(&b, j1, "COMPLETE", 60), "COMPLETE");
    CHECK_STR_EQ(wait_state(&b, j2, "COMPLETE", 60), "COMPLETE");
    CHECK_INT_EQ(daemon_stop(&b, SIGTERM), 0);

    char args[1200];
    snprintf(args, sizeof args, "db --db '%s' merge '%s'", a.db, b.db);
    CHECK_INT_EQ(run_cli(args), 0);
    CHECK_INT_EQ(count_results(a.db), 3);
    CHECK_INT_EQ(run_cli(args), 0); /* again: nothing duplicated */
    CHECK_INT_EQ(count_results(a.db), 3);
    char out[400];
    snprintf(out, sizeof out, "%s/export.jsonl", tmp_dir);
    snprintf(args, sizeof args, "db --db '%s' export --waveform -o '%s'", a.db, out);
    CHECK_INT_EQ(run_cli(args), 0);
    FILE *f = fopen(out, "r");
    size_t lines = 0;
    char *line = NULL;
    size_t cap = 0;
    while (f && getline(&line, &cap, f) > 0) {
        json_t *o = json_loads(line, 0, NULL);
        CHECK(json_is_object(json_object_get(o, "samples")));
        CHECK_INT_EQ(strlen(json_string_value(json_object_get(o, "key"))
                                ? json_string_value(json_object_get(o, "key"))
                                : ""),
                     64);
        json_decref(o);
        ++lines;
    }
    free(line);
    if (f)
        fclose(f);
    CHECK_INT_EQ(lines, 3);
    snprintf(args, sizeof args, "db --db '%s' stats > /dev/null", a.db);
    CHECK_INT_EQ(run_cli(args), 0);
    snprintf(args, sizeof args, "db --db '%s' vacuum 2>/dev/null", a.db);
    CHECK_INT_EQ(run_cli(args), 0);
    snprintf(args, sizeof args, "db --db '%s' merge '%s/absent.db' 2>/dev/null", a.db, tmp_dir);
    CHECK(run_cli(args) != 0);
    snprintf(args, sizeof args, "db --db '%s' frobnicate 2>/dev/null", a.db);
    CHECK_INT_EQ(run_cli(args), 2);
    /* The merged database serves the other task's result as a cache hit (through the
     * `archsim serve` alias this time). */
    use_cli_serve = 1;
    int started = daemon_start(&a, "lab.db", NULL);
    use_cli_serve = 0;
    if (started != 0) {
        CHECK(0);
        return;
    }
    submit(&a, s3, 200);
    CHECK_INT_EQ(daemon_stop(&a, SIGTERM), 0);
}


/* ---------------------------------------------------------------------------------------------
 * Studies. The studies are tiny: the scene at Q = 20, head 2:4, t_end 0.2 (no complete beat, so
 * every frequency error is null: "n/a"), Q ladder 20, 40, head 2:4, reference Q = 40 rtol 1e-4:
 * three runs of a fraction of a second each.
 * ------------------------------------------------------------------------------------------- */
#define STUDY_SCENE "{\"params\":{\"S\":14.375},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4}}"
/* The same scene made endless for a study whose runs must still be running (or queued) when the
 * phase looks: no periodic stop, no beat cap, sparse samples (the study sets t_end: 50000, hours
 * of work for the Q = 40 reference, within the daemon's --work-max and --result-max). */
#define STUDY_ENDLESS_SCENE                                                                       \
    "{\"params\":{\"S\":14.375},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},"         \
    "\"run\":{\"output_dt\":10,\"stop_when_periodic\":false,\"max_beats\":0}}"
static const char study_tiny[] =
    "{\"scene\":" STUDY_SCENE ",\"t_end\":0.2,\"ladders\":{\"Q\":[20,40],\"head\":[{\"head_nf\":2,"
    "\"head_nq\":4}],\"eps\":[],\"rtol\":[]},\"reference\":{\"Q\":40,\"head_nf\":2,\"head_nq\":4,"
    "\"rtol\":1e-4}}";
/* The same study spelt otherwise: keys reordered, 1e-4 as 0.0001, 0.2 as 2e-1, defaults given. */
static const char study_tiny_again[] =
    "{\"reference\":{\"rtol\":0.0001,\"head_nq\":4,\"head_nf\":2,\"Q\":40},\"quick\":false,"
    "\"wall_budget\":0,\"ladders\":{\"rtol\":[],\"eps\":[],\"head\":[{\"head_nq\":4,\"head_nf\":2}],"
    "\"Q\":[20,40]},\"t_end\":2e-1,\"scene\":{\"numerics\":{\"head_nq\":4,\"Q\":20,\"head_nf\":2},"
    "\"params\":{\"S\":14.3750}}}";

static json_t *study_get_json(const daemon_t *d, long long id)
{
    char path[64];
    snprintf(path, sizeof path, "/v1/studies/%lld", id);
    resp r;
    get(d, "/v1/studies/{id}", path, &r);
    json_t *j = json_incref(r.json);
    resp_fini(&r);
    return j;
}

/* Poll until the study leaves QUEUED and RUNNING (or timeout); its final state (static). */
static const char *wait_study(const daemon_t *d, long long id, double timeout)
{
    static char last[32];
    double t0 = now_s();
    last[0] = '\0';
    while (now_s() - t0 < timeout) {
        json_t *j = study_get_json(d, id);
        const char *s = jstr(j, "state");
        snprintf(last, sizeof last, "%s", s ? s : "");
        json_decref(j);
        if (last[0] && strcmp(last, "QUEUED") != 0 && strcmp(last, "RUNNING") != 0)
            return last;
        sleep_s(0.05);
    }
    return last;
}

static size_t count_lines(const resp *r)
{
    size_t n = 0;
    for (size_t i = 0; r->body && i < r->len; ++i)
        n += r->body[i] == '\n';
    return n;
}

/* The study's row for (knob, rung) in its table, borrowed from j. */
static const json_t *study_row(const json_t *j, const char *knob, const char *rung)
{
    const json_t *rows = json_object_get(json_object_get(j, "table"), "rows");
    size_t i;
    const json_t *row;
    json_array_foreach(rows, i, row)
    {
        if (strcmp(jstr(row, "knob") ? jstr(row, "knob") : "", knob) == 0 &&
            strcmp(jstr(row, "rung") ? jstr(row, "rung") : "", rung) == 0)
            return row;
    }
    return NULL;
}

static void phase_study(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", "--queue-max", "6", NULL};
    if (daemon_start(&d, "study.db", flags) != 0) {
        CHECK(0);
        return;
    }
    resp r;
    /* A study; the same study spelt otherwise is the same study. */
    CHECK_INT_EQ(post_json(&d, "/v1/studies", "/v1/studies", study_tiny, &r), 202);
    long long id = (long long)json_integer_value(json_object_get(r.json, "id"));
    char key[65];
    snprintf(key, sizeof key, "%s", jstr(r.json, "key") ? jstr(r.json, "key") : "");
    CHECK_INT_EQ(strlen(key), 64);
    CHECK(json_is_false(json_object_get(r.json, "deduplicated")));
    CHECK_INT_EQ(json_integer_value(json_object_get(json_object_get(r.json, "progress"),
                                                    "runs_total")),
                 3);
    resp_fini(&r);
    long st = post_json(&d, "/v1/studies", "/v1/studies", study_tiny_again, &r);
    CHECK(st == 202 || st == 200); /* 200 if it has finished already */
    CHECK_INT_EQ(json_integer_value(json_object_get(r.json, "id")), id);
    CHECK_STR_EQ(jstr(r.json, "key"), key);
    resp_fini(&r);
    CHECK_STR_EQ(wait_study(&d, id, 120), "COMPLETE");
    json_t *j = study_get_json(&d, id);
    const json_t *prog = json_object_get(j, "progress");
    CHECK_INT_EQ(json_integer_value(json_object_get(prog, "runs_done")), 3);
    CHECK_INT_EQ(json_array_size(json_object_get(prog, "runs")), 3);
    const json_t *run0 = json_array_get(json_object_get(prog, "runs"), 0);
    CHECK_STR_EQ(jstr(run0, "label"), "reference");
    CHECK_STR_EQ(jstr(run0, "state"), "COMPLETE");
    CHECK(json_is_integer(json_object_get(run0, "job_id")));
    CHECK(json_is_string(json_object_get(j, "finished")));
    CHECK_INT_EQ(json_integer_value(json_object_get(
                     json_object_get(json_object_get(j, "spec"), "reference"), "Q")),
                 40);
    /* The table: one row per rung, errors null without a beat ("n/a"), 16 orders. */
    const json_t *table = json_object_get(j, "table");
    CHECK_INT_EQ(json_array_size(json_object_get(table, "rows")), 3);
    CHECK_INT_EQ(json_array_size(json_object_get(table, "orders")), 16);
    const json_t *q20 = study_row(j, "Q", "20");
    CHECK(q20 != NULL);
    CHECK_STR_EQ(jstr(q20, "status"), "ok");
    CHECK(json_is_null(json_object_get(json_object_get(q20, "errors"), "frequency")));
    CHECK(json_is_integer(json_object_get(json_object_get(q20, "cost"), "steps")));
    CHECK(study_row(j, "head", "2:4") != NULL);
    json_decref(j);
    /* The CLI's files. */
    char path[128];
    snprintf(path, sizeof path, "/v1/studies/%lld/accuracy.csv", id);
    CHECK_INT_EQ(get(&d, "/v1/studies/{id}/accuracy.csv", path, &r), 200);
    CHECK(strncmp(r.ctype, "text/csv", 8) == 0);
    CHECK(r.body && strncmp(r.body, "knob,rung,h,metric,", 19) == 0);
    CHECK_INT_EQ(count_lines(&r), 1 + 3 * 8);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/studies/%lld/orders.csv", id);
    CHECK_INT_EQ(get(&d, "/v1/studies/{id}/orders.csv", path, &r), 200);
    CHECK_INT_EQ(count_lines(&r), 1 + 16);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/studies/%lld/work_precision.svg", id);
    CHECK_INT_EQ(get(&d, "/v1/studies/{id}/work_precision.svg", path, &r), 200);
    CHECK_STR_EQ(r.ctype, "image/svg+xml");
    CHECK(r.body && strstr(r.body, "<svg") != NULL && strstr(r.body, "</svg>\n") != NULL);
    resp_fini(&r);
    /* Done: the same study again is answered from the store; its runs are cache hits for
     * /v1/jobs too (the Q = 20 rung is the scene itself). */
    CHECK_INT_EQ(post_json(&d, "/v1/studies", "/v1/studies", study_tiny, &r), 200);
    CHECK(json_is_true(json_object_get(r.json, "cached")));
    CHECK_INT_EQ(json_integer_value(json_object_get(r.json, "id")), id);
    resp_fini(&r);
    CHECK_INT_EQ(post_json(&d, "/v1/jobs", "/v1/jobs",
                           "{\"params\":{\"S\":14.375},\"numerics\":{\"Q\":20,\"head_nf\":2,"
                           "\"head_nq\":4},\"run\":{\"t_end\":0.2}}",
                           &r),
                 200);
    CHECK(json_is_true(json_object_get(r.json, "cached")));
    resp_fini(&r);
    /* A study that shares two runs with the first: nothing is recomputed for them. */
    const char *shared = "{\"scene\":" STUDY_SCENE ",\"t_end\":0.2,\"ladders\":{\"Q\":[20],"
                         "\"head\":[],\"eps\":[],\"rtol\":[1e-4]},\"reference\":{\"Q\":40,"
                         "\"head_nf\":2,\"head_nq\":4,\"rtol\":1e-4}}";
    CHECK_INT_EQ(post_json(&d, "/v1/studies", "/v1/studies", shared, &r), 202);
    long long id_shared = (long long)json_integer_value(json_object_get(r.json, "id"));
    resp_fini(&r);
    CHECK_STR_EQ(wait_study(&d, id_shared, 120), "COMPLETE");
    j = study_get_json(&d, id_shared);
    size_t no_job = 0;
    size_t i;
    const json_t *run;
    json_array_foreach(json_object_get(json_object_get(j, "progress"), "runs"), i, run)
        no_job += json_is_null(json_object_get(run, "job_id"));
    CHECK_INT_EQ(no_job, 2); /* the reference and Q = 20 came from the cache */
    json_decref(j);

    /* Failed rungs: a wall budget no run can meet (another S: the runs above are cached, and a
     * budget does not change a finished result). Each run ends wall_budget (NUMERICAL_ERROR);
     * the table is there, every row saying so. */
    const char *walled = "{\"scene\":{\"params\":{\"S\":14.125},\"numerics\":{\"Q\":20,"
                         "\"head_nf\":2,\"head_nq\":4}},\"t_end\":0.2,\"wall_budget\":1e-6,"
                         "\"ladders\":{\"Q\":[20],\"head\":[],\"eps\":[],\"rtol\":[]},"
                         "\"reference\":{\"Q\":40,\"head_nf\":2,\"head_nq\":4,\"rtol\":1e-4}}";
    CHECK_INT_EQ(post_json(&d, "/v1/studies", "/v1/studies", walled, &r), 202);
    long long id_wall = (long long)json_integer_value(json_object_get(r.json, "id"));
    resp_fini(&r);
    CHECK_STR_EQ(wait_study(&d, id_wall, 120), "NUMERICAL_ERROR");
    j = study_get_json(&d, id_wall);
    const json_t *wrow = study_row(j, "Q", "20");
    CHECK(wrow != NULL);
    CHECK_STR_EQ(jstr(wrow, "status"), "wall_budget");
    CHECK_STR_EQ(jstr(json_object_get(json_object_get(j, "table"), "reference"), "status"),
                 "wall_budget");
    json_decref(j);

    /* A study that cannot end by itself: its files are not made yet (409); one run (queued
     * behind the running reference) canceled through /v1/jobs, then the study canceled; its
     * rows say canceled. */
    const char *too_long = "{\"scene\":" STUDY_SCENE ",\"t_end\":5000,\"ladders\":{\"Q\":[20],"
                           "\"head\":[],\"eps\":[],\"rtol\":[]},\"reference\":{\"Q\":40,"
                           "\"head_nf\":2,\"head_nq\":4,\"rtol\":1e-4}}";
    /* Its reference run would store 50001 samples of 204 values: past --result-max. */
    CHECK_INT_EQ(post_json(&d, "/v1/studies", "/v1/studies", too_long, &r), 400);
    CHECK_STR_EQ(err_field(&r), "runs[reference].run.output_dt");
    resp_fini(&r);
    const char *longer = "{\"scene\":" STUDY_ENDLESS_SCENE ",\"t_end\":50000,\"ladders\":{"
                         "\"Q\":[20],\"head\":[],\"eps\":[],\"rtol\":[]},\"reference\":{"
                         "\"Q\":40,\"head_nf\":2,\"head_nq\":4,\"rtol\":1e-4}}";
    CHECK_INT_EQ(post_json(&d, "/v1/studies", "/v1/studies", longer, &r), 202);
    long long id_long = (long long)json_integer_value(json_object_get(r.json, "id"));
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/studies/%lld/accuracy.csv", id_long);
    CHECK_INT_EQ(get(&d, "/v1/studies/{id}/accuracy.csv", path, &r), 409);
    CHECK_STR_EQ(err_field(&r), "id");
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/studies/%lld/orders.csv", id_long);
    CHECK_INT_EQ(get(&d, "/v1/studies/{id}/orders.csv", path, &r), 409);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/studies/%lld/work_precision.svg", id_long);
    CHECK_INT_EQ(get(&d, "/v1/studies/{id}/work_precision.svg", path, &r), 409);
    resp_fini(&r);
    j = study_get_json(&d, id_long);
    json_t *runs = json_object_get(json_object_get(j, "progress"), "runs");
    long long ref_job = (long long)json_integer_value(json_object_get(json_array_get(runs, 0), "job_id"));
    long long q20_job = (long long)json_integer_value(json_object_get(json_array_get(runs, 1), "job_id"));
    CHECK(json_is_null(json_object_get(j, "table")));
    json_decref(j);
    CHECK_STR_EQ(wait_state(&d, ref_job, "RUNNING", 90), "RUNNING");
    snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", q20_job); /* still queued */
    CHECK_INT_EQ(http(&d, "POST", "/v1/jobs/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 200);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/studies/%lld:cancel", id_long);
    CHECK_INT_EQ(http(&d, "POST", "/v1/studies/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 202); /* the reference is running */
    CHECK(json_is_true(json_object_get(r.json, "cancel_requested")));
    resp_fini(&r);
    CHECK_STR_EQ(wait_study(&d, id_long, 60), "CANCELED");
    CHECK_INT_EQ(http(&d, "POST", "/v1/studies/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 409);
    CHECK_STR_EQ(err_code(&r), "conflict");
    resp_fini(&r);
    j = study_get_json(&d, id_long);
    CHECK_STR_EQ(jstr(study_row(j, "Q", "20"), "status"), "canceled");
    json_decref(j);
    /* A queued study canceled at once: the only worker is busy with an endless single job. */
    char busy[256];
    endless_scene(busy, sizeof busy, "14.625");
    long long busy_id = submit(&d, busy, 202);
    CHECK_STR_EQ(wait_state(&d, busy_id, "RUNNING", 90), "RUNNING");
    CHECK_INT_EQ(post_json(&d, "/v1/studies", "/v1/studies", longer, &r), 202); /* reopened */
    CHECK_INT_EQ(json_integer_value(json_object_get(r.json, "id")), id_long);
    CHECK_STR_EQ(jstr(r.json, "state"), "QUEUED");
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/studies/%lld:cancel", id_long);
    CHECK_INT_EQ(http(&d, "POST", "/v1/studies/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 200);
    CHECK_STR_EQ(jstr(r.json, "state"), "CANCELED");
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", busy_id);
    CHECK_INT_EQ(http(&d, "POST", "/v1/jobs/{id}:cancel", path, NULL, NULL, 0, &r), 0);
    resp_fini(&r);

    /* The default study plans more new runs than --queue-max 6 leaves room for: 503, nothing
     * written. */
    CHECK_INT_EQ(post_json(&d, "/v1/studies", "/v1/studies", "{}", &r), 503);
    CHECK_STR_EQ(err_code(&r), "queue_full");
    CHECK(atoi(r.retry_after) > 0);
    resp_fini(&r);
    /* Not found. */
    CHECK_INT_EQ(get(&d, "/v1/studies/{id}", "/v1/studies/987654", &r), 404);
    CHECK_STR_EQ(err_field(&r), "id");
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/studies/{id}/accuracy.csv", "/v1/studies/987654/accuracy.csv", &r),
                 404);
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/studies/{id}/orders.csv", "/v1/studies/987654/orders.csv", &r), 404);
    resp_fini(&r);
    CHECK_INT_EQ(
        get(&d, "/v1/studies/{id}/work_precision.svg", "/v1/studies/987654/work_precision.svg", &r),
        404);
    resp_fini(&r);
    CHECK_INT_EQ(http(&d, "POST", "/v1/studies/{id}:cancel", "/v1/studies/987654:cancel", NULL,
                      NULL, 0, &r),
                 0);
    CHECK_INT_EQ(r.status, 404);
    resp_fini(&r);

    /* A restart loses nothing: the same studies, states and tables. */
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
    if (daemon_start(&d, "study.db", flags) != 0) {
        CHECK(0);
        return;
    }
    j = study_get_json(&d, id);
    CHECK_STR_EQ(jstr(j, "state"), "COMPLETE");
    CHECK_INT_EQ(json_array_size(json_object_get(json_object_get(j, "table"), "rows")), 3);
    json_decref(j);
    CHECK_INT_EQ(get(&d, "/v1/studies", "/v1/studies", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "studies")), 4);
    CHECK(json_is_null(json_object_get(r.json, "next_cursor")));
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/studies", "/v1/studies?limit=3", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "studies")), 3);
    const char *cursor = jstr(r.json, "next_cursor");
    snprintf(path, sizeof path, "/v1/studies?limit=3&cursor=%s", cursor ? cursor : "1");
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/studies", path, &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "studies")), 1);
    CHECK_STR_EQ(jstr(json_array_get(json_object_get(r.json, "studies"), 0), "state"), "CANCELED");
    resp_fini(&r);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* ---------------------------------------------------------------------------------------------
 * Contract: every (method, path, status) in openapi.yaml was answered by the live daemon.
 * The parser knows the file's layout: paths at indent 2, methods at 4, statuses at 8.
 * ------------------------------------------------------------------------------------------- */
/* ---------------------------------------------------------------------------------------------
 * large: big bodies are streamed and do not block the daemon; stored rows are decoded.
 * ------------------------------------------------------------------------------------------- */
#define SRV_CHUNK_TEST 65536 /* the daemon's chunk (SRV_STREAM_CHUNK) */
#define LARGE_N 6000 /* samples of the big row: its CSV is about 9 MB (more than the 4 MB a socket
                        * may buffer), its blob about 10 MB */
static const char large_scene[] =
    "{\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":100}}";

/* Put into db a valid row of n samples of large_scene (smooth made-up numbers: the daemon only
 * decodes and re-encodes them) with key tag (0: its cache key) and return the key; crafted adds
 * the crafted rows below. */
static void put_large_row(const char *db, size_t n, unsigned tag, int crafted_rows, char key[65])
{
    arch_scene sc;
    arch_result res;
    arch_error err;
    CHECK_INT_EQ(codec_scene_from_text(large_scene, strlen(large_scene), &sc, &err), ARCH_OK);
    arch_result_init(&res);
    const size_t Q = sc.numerics.Q;
    arch_samples *S = &res.samples;
    S->n = S->cap = n;
    S->Q = Q;
    S->n_m = arch_scene_n_m(&sc);
    double **one[] = {&S->t, &S->x0, &S->y0, &S->phi};
    for (size_t k = 0; k < 4; ++k)
        *one[k] = calloc(n, sizeof(double));
    S->theta = calloc(n * Q, sizeof(double));
    S->m = calloc(n * (Q - 1), sizeof(double));
    S->kappa = calloc(n * (Q - 1), sizeof(double));
    S->x = calloc(n * (Q + 1), sizeof(double));
    S->y = calloc(n * (Q + 1), sizeof(double));
    CHECK(S->t && S->x0 && S->y0 && S->phi && S->theta && S->m && S->kappa && S->x && S->y);
    for (size_t i = 0; S->y && i < n; ++i) {
        S->t[i] = 0.01 * (double)i;
        S->x0[i] = -1e-3 * (double)i;
        for (size_t k = 0; k < Q; ++k)
            S->theta[i * Q + k] = 0.3 * sin(0.7 * (double)k - 0.05 * (double)i);
        for (size_t j = 0; j + 1 < Q; ++j) {
            S->kappa[i * (Q - 1) + j] = cos(0.7 * (double)j - 0.05 * (double)i);
            S->m[i * (Q - 1) + j] = sin(0.3 * (double)j + 0.05 * (double)i);
        }
        for (size_t j = 0; j <= Q; ++j) {
            S->x[i * (Q + 1) + j] = S->x0[i] + (double)j / (double)Q;
            S->y[i * (Q + 1) + j] = 0.01 * sin(0.7 * (double)j - 0.05 * (double)i);
        }
    }
    res.t_final = S->t[n - 1];
    char *canonical = codec_scene_canonical(&sc);
    CHECK_INT_EQ(codec_cache_key(&sc, NULL, key), ARCH_OK);
    if (tag)
        snprintf(key, 65, "%063x%u", 0, tag);
    store_result row;
    CHECK_INT_EQ(store_result_build(key, canonical, "parabola", &sc, &res, &row), ARCH_OK);
    store_config cfg = {.path = db};
    store *st = NULL;
    store_error serr;
    CHECK_INT_EQ(store_open(&cfg, &st, &serr), STORE_OK);
    CHECK_INT_EQ(store_result_put(st, &row, &serr), STORE_OK);
    /* Crafted rows, as a merge used to let in: each must be refused when served. */
    static const struct {
        unsigned tag;
        const char *extra, *waveform;
    } crafted_all[] = {
        {1, "{\"status\":\"pwned\",\"stop_reason\":\"t_end\"}", NULL},
        {2, NULL, "{\"Q\":5000000,\"n_m\":41,\"t\":[0,1],\"x0\":[0,0.5]}"},
        {3, NULL, "not JSON at all"},
    };
    for (size_t c = 0; crafted_rows && c < sizeof crafted_all / sizeof crafted_all[0]; ++c) {
        store_result x = row;
        snprintf(x.key, sizeof x.key, "%063x%u", 0, crafted_all[c].tag);
        if (crafted_all[c].extra)
            x.extra = (char *)crafted_all[c].extra;
        if (crafted_all[c].waveform) {
            x.waveform = (unsigned char *)crafted_all[c].waveform;
            x.waveform_len = strlen(crafted_all[c].waveform);
        }
        CHECK_INT_EQ(store_result_put(st, &x, &serr), STORE_OK);
    }
    store_close(st);
    store_result_fini(&row);
    free(canonical);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
}

/* Open a connection, send a GET of path with extra header lines, read the status line and leave
 * the body unread (the daemon's send buffer fills, the reply stays in progress). Returns the
 * socket (fd) and the status in *status, or -1. */
static int raw_get_hold(const daemon_t *d, const char *path, const char *headers, long *status)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0)
        return -1;
    int small = 4096; /* a small receive buffer: the reply cannot end by filling ours */
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    struct sockaddr_in sa;
    memset(&sa, 0, sizeof sa);
    sa.sin_family = AF_INET;
    sa.sin_port = htons((uint16_t)d->port);
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, (struct sockaddr *)&sa, sizeof sa) != 0) {
        close(fd);
        return -1;
    }
    char req[512];
    int n = snprintf(req, sizeof req, "GET %s HTTP/1.1\r\nHost: 127.0.0.1\r\n%sConnection: close\r\n\r\n",
                     path, headers);
    if (write(fd, req, (size_t)n) != n) {
        close(fd);
        return -1;
    }
    char buf[16];
    size_t got = 0;
    while (got < 12) {
        ssize_t k = read(fd, buf + got, 12 - got);
        if (k <= 0)
            break;
        got += (size_t)k;
    }
    buf[got] = '\0';
    *status = got == 12 ? strtol(buf + 9, NULL, 10) : -1;
    return fd;
}

static void phase_large(void)
{
    daemon_t d;
    char key[65], db[400];
    snprintf(db, sizeof db, "%s/large.db", tmp_dir);
    char small_key[65];
    put_large_row(db, LARGE_N, 0, 1, key);
    put_large_row(db, 400, 9, 0, small_key); /* about 600 kB of CSV: ten chunks */
    static const char *const flags[] = {"--http-threads", "4", "--workers", "1", NULL};
    curl_timeout_s = 400; /* a 9 MB body under TSan on a loaded machine */
    if (daemon_start(&d, "large.db", flags) != 0) {
        CHECK(0);
        return;
    }
    char wpath[128], ppath[160];
    snprintf(wpath, sizeof wpath, "/v1/results/%s/waveform", key);
    snprintf(ppath, sizeof ppath, "/v1/results/%s/plots/track.svg", key);

    /* Three big CSV GETs read no further than their status line: two stream (the budget is
     * half of the 4 HTTP threads), the third is 503 at once with Retry-After. */
    int fds[3];
    long st[3];
    int n200 = 0, n503 = 0;
    for (int k = 0; k < 3; ++k) {
        double tk = now_s();
        fds[k] = raw_get_hold(&d, wpath, "Accept: text/csv\r\n", &st[k]);
        if (st[k] == 503) /* refused before the blob is read (issue 23 item 8); printed only */
            fprintf(stderr, "over-budget waveform: 503 after %.3f s\n", now_s() - tk);
        CHECK(fds[k] >= 0);
        n200 += st[k] == 200;
        n503 += st[k] == 503;
        record("GET", "/v1/results/{key}/waveform", st[k]);
    }
    CHECK_INT_EQ(n200, 2);
    CHECK_INT_EQ(n503, 1);
    resp r;
    /* While they are held: a plot of the big row is over budget too, and health and a small
     * request are answered. Held replies would only free their threads at the daemon's idle
     * timeout (SRV_IDLE_TIMEOUT_S, 60 s), so a request blocked behind them is caught by a
     * 30 s patience; how long each took is printed, not bounded. */
    CHECK_INT_EQ(get(&d, "/v1/results/{key}/plots/{name}.svg", ppath, &r), 503);
    CHECK_STR_EQ(err_code(&r), "unavailable");
    CHECK(strstr(r.retry_after, "1") != NULL);
    resp_fini(&r);
    curl_timeout_s = 30;
    for (int k = 0; k < 5; ++k) {
        CHECK_INT_EQ(get(&d, "/v1/health", "/v1/health", &r), 200);
        fprintf(stderr, "health beside two held streams: %.3f s\n", r.seconds);
        resp_fini(&r);
    }
    char rpath[128];
    snprintf(rpath, sizeof rpath, "/v1/results/%s", key);
    CHECK_INT_EQ(get(&d, "/v1/results/{key}", rpath, &r), 200);
    fprintf(stderr, "a small result beside two held streams: %.3f s\n", r.seconds);
    CHECK(r.json && json_is_object(json_object_get(r.json, "metrics")));
    resp_fini(&r);
    curl_timeout_s = 400;
    for (int k = 0; k < 3; ++k)
        if (fds[k] >= 0)
            close(fds[k]);

    /* A whole table streamed (a smaller row: the same path, ten chunks): the header, (Q + 1)
     * rows per sample, whole lines; then the JSON samples, decoded and written again. */
    char spath[128];
    snprintf(spath, sizeof spath, "/v1/results/%s/waveform", small_key);
    const char *csv_h[] = {"Accept: text/csv", NULL};
    CHECK_INT_EQ(http(&d, "GET", "/v1/results/{key}/waveform", spath, csv_h, NULL, 0, &r), 0);
    CHECK_INT_EQ(r.status, 200);
    static const char wave_head[] = "t_tau_d,s_L,x_L,y_L,theta_rad,kappa_per_L,m_dimensionless\n";
    CHECK(r.body && strncmp(r.body, wave_head, sizeof wave_head - 1) == 0);
    CHECK_INT_EQ(count_lines(&r), 1 + (size_t)400 * 21);
    CHECK(r.len > (size_t)5 * SRV_CHUNK_TEST && r.body[r.len - 1] == '\n');
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/results/{key}/waveform", spath, &r), 200);
    CHECK(r.json && json_array_size(json_object_get(r.json, "t")) == 400);
    CHECK(r.json && json_integer_value(json_object_get(r.json, "Q")) == 20);
    resp_fini(&r);

    /* Crafted rows: an error naming the stored field, valid JSON, nothing injected. */
    static const struct {
        unsigned tag;
        const char *suffix, *field;
    } bad[] = {{1, "", "extra.status"}, {2, "/waveform", "samples.Q"}, {3, "/waveform", "samples"}};
    for (size_t c = 0; c < sizeof bad / sizeof bad[0]; ++c) {
        char k2[65], path[160];
        snprintf(k2, sizeof k2, "%063x%u", 0, bad[c].tag);
        snprintf(path, sizeof path, "/v1/results/%s%s", k2, bad[c].suffix);
        const char *tmpl = bad[c].suffix[0] ? "/v1/results/{key}/waveform" : "/v1/results/{key}";
        CHECK_INT_EQ(http(&d, "GET", tmpl, path, csv_h, NULL, 0, &r), 0);
        CHECK_INT_EQ(r.status, 500);
        CHECK(r.json != NULL);
        CHECK_STR_EQ(err_code(&r), "internal");
        CHECK_STR_EQ(err_field(&r), bad[c].field);
        CHECK(r.body && !strstr(r.body, "pwned"));
        CHECK(r.len < 4096);
        resp_fini(&r);
    }
    check_healthy(&d);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* ---------------------------------------------------------------------------------------------
 * Reliability (issue 14).
 * ------------------------------------------------------------------------------------------- */
/* One daemon per database: a second archsimd on the same file is refused at start-up with a
 * clear message and the first one's running job is left alone (still RUNNING, one attempt);
 * archsim db's read-only commands work beside the live daemon. */
static void phase_owner(void)
{
    daemon_t a, b;
    const char *const flags[] = {"--workers", "1", NULL};
    if (daemon_start(&a, "owner.db", flags) != 0) {
        CHECK(0);
        return;
    }
    char s1[256];
    endless_scene(s1, sizeof s1, "12.125"); /* running throughout: cancelled at the end */
    long long id = submit(&a, s1, 202);
    CHECK_STR_EQ(wait_state(&a, id, "RUNNING", 90), "RUNNING");
    CHECK_INT_EQ(daemon_start(&b, "owner.db", flags), -1);
    CHECK(log_contains(&b, "another archsimd already serves this database"));
    json_t *job = job_json(&a, id);
    CHECK_STR_EQ(jstr(job, "state"), "RUNNING");
    CHECK_INT_EQ(json_integer_value(json_object_get(job, "attempts")), 1);
    json_decref(job);
    check_healthy(&a);
    char args[800];
    snprintf(args, sizeof args, "db --db '%s' stats > /dev/null", a.db);
    CHECK_INT_EQ(run_cli(args), 0);
    snprintf(args, sizeof args, "db --db '%s' export -o /dev/null", a.db);
    CHECK_INT_EQ(run_cli(args), 0);
    CHECK_INT_EQ(daemon_stop(&a, SIGTERM), 0);
    /* Once the first has stopped, the next daemon takes the file. */
    if (daemon_start(&b, "owner.db", flags) != 0) {
        CHECK(0);
        return;
    }
    resp r;
    char path[64];
    snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", id);
    CHECK(post_json(&b, "/v1/jobs/{id}:cancel", path, "", &r) == 200 || r.status == 202);
    resp_fini(&r);
    CHECK_INT_EQ(daemon_stop(&b, SIGTERM), 0);
}

/* A job the daemon dies under is retried at the next start until --max-attempts claims, then
 * ends SYSTEM_ERROR with code "attempts" and a message naming the count. */
static void phase_attempts(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", "--max-attempts", "2", NULL};
    char s1[256];
    endless_scene(s1, sizeof s1, "12.375"); /* running until each kill */
    long long id = 0;
    for (int life = 1; life <= 3; ++life) {
        if (daemon_start(&d, "attempts.db", flags) != 0) {
            CHECK(0);
            return;
        }
        if (life == 1)
            id = submit(&d, s1, 202);
        if (life < 3) {
            CHECK_STR_EQ(wait_state(&d, id, "RUNNING", 90), "RUNNING");
            CHECK_INT_EQ(daemon_stop(&d, SIGKILL), 128 + SIGKILL);
        }
    }
    CHECK(log_contains(&d, "1 interrupted job(s) ended SYSTEM_ERROR after 2 attempts"));
    json_t *job = job_json(&d, id);
    CHECK_STR_EQ(jstr(job, "state"), "SYSTEM_ERROR");
    CHECK_INT_EQ(json_integer_value(json_object_get(job, "attempts")), 2);
    const json_t *e = json_object_get(job, "error");
    CHECK_STR_EQ(jstr(e, "code"), "attempts");
    CHECK(jstr(e, "message") && strstr(jstr(e, "message"), "died 2 times") != NULL);
    json_decref(job);
    check_healthy(&d);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* A TCP connection to the daemon from source address src (NULL = any), blocking. -1 on
 * failure. */
static int raw_connect(const daemon_t *d, const char *src)
{
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return -1;
    struct sockaddr_in sa = {.sin_family = AF_INET};
    if (src) {
        inet_pton(AF_INET, src, &sa.sin_addr);
        if (bind(fd, (struct sockaddr *)&sa, sizeof sa) != 0) {
            close(fd);
            return -1;
        }
    }
    sa.sin_port = htons((uint16_t)d->port);
    inet_pton(AF_INET, "127.0.0.1", &sa.sin_addr);
    if (connect(fd, (struct sockaddr *)&sa, sizeof sa) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

/* Read until the peer closes or timeout; the bytes in out (NUL-terminated). *closed (if not
 * NULL) says whether the peer closed (or reset) the connection within the timeout. */
static size_t raw_read_all(int fd, char *out, size_t cap, double timeout, int *closed)
{
    size_t n = 0;
    int ended = 0;
    double t0 = now_s();
    while (n + 1 < cap && now_s() - t0 < timeout) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 100) <= 0)
            continue;
        ssize_t k = recv(fd, out + n, cap - 1 - n, 0);
        if (k <= 0) {
            ended = 1;
            break;
        }
        n += (size_t)k;
    }
    out[n] = '\0';
    if (closed)
        *closed = ended;
    return n;
}

/* Send raw bytes on a fresh connection and read the reply: its status (0 if none arrived within
 * timeout) and, if the body is JSON, its error field in field (or ""); *closed whether the
 * daemon closed the connection within timeout. */
static int raw_exchange(const daemon_t *d, const char *req, size_t len, char *field,
                        size_t field_cap, double timeout, int *closed)
{
    field[0] = '\0';
    int fd = raw_connect(d, NULL);
    if (fd < 0)
        return -1;
    size_t off = 0;
    while (off < len) {
        ssize_t k = send(fd, req + off, len - off, MSG_NOSIGNAL);
        if (k <= 0)
            break;
        off += (size_t)k;
    }
    static char buf[65536];
    raw_read_all(fd, buf, sizeof buf, timeout, closed);
    close(fd);
    int status = 0;
    if (sscanf(buf, "HTTP/1.%*d %d", &status) != 1)
        return 0;
    const char *body = strstr(buf, "\r\n\r\n");
    int is_json = strstr(buf, "Content-Type: application/json") != NULL;
    json_t *j = body && is_json ? json_loads(body + 4, 0, NULL) : NULL;
    const char *f =
        json_string_value(json_object_get(json_object_get(j, "error"), "field"));
    if (!is_json || (status >= 400 && !json_object_get(j, "error")))
        snprintf(field, field_cap, "<not the JSON error shape>");
    else
        snprintf(field, field_cap, "%s", f ? f : "");
    json_decref(j);
    return status;
}

/* The daemon's own refusals of malformed HTTP are JSON errors naming what was wrong, sent at
 * once: hundreds of query parameters, two different Content-Lengths, %00 in a path or a query
 * value, a hexadecimal number where the docs say decimal, bad versions, oversized heads and
 * targets, chunked bodies. "At once", without a bound on time: each reply comes and the
 * connection is closed within 30 s while the daemon's own header deadline is 120 s, so a reply
 * that only a deadline would have produced is caught (the time each took is printed). */
static void phase_edges(void)
{
    daemon_t d;
    const char *const flags[] = {"--header-timeout", "120", "--body-timeout", "120", NULL};
    if (daemon_start(&d, "edges.db", flags) != 0) {
        CHECK(0);
        return;
    }
    static char many[8192], long_target[6000], big_head[20000], many_headers[4000];
    int n = snprintf(many, sizeof many, "GET /v1/jobs?");
    for (int i = 0; i < 500; ++i)
        n += snprintf(many + n, sizeof many - (size_t)n, "%sa%d=1", i ? "&" : "", i);
    snprintf(many + n, sizeof many - (size_t)n, " HTTP/1.1\r\nHost: x\r\n\r\n");
    n = snprintf(long_target, sizeof long_target, "GET /v1/health?");
    memset(long_target + n, 'a', 5000);
    snprintf(long_target + n + 5000, sizeof long_target - (size_t)n - 5000,
             " HTTP/1.1\r\nHost: x\r\n\r\n");
    n = snprintf(big_head, sizeof big_head, "GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Pad: ");
    memset(big_head + n, 'p', 17000);
    snprintf(big_head + n + 17000, sizeof big_head - (size_t)n - 17000, "\r\n\r\n");
    n = snprintf(many_headers, sizeof many_headers, "GET /v1/health HTTP/1.1\r\n");
    for (int i = 0; i < 80; ++i)
        n += snprintf(many_headers + n, sizeof many_headers - (size_t)n, "X-H%d: v\r\n", i);
    snprintf(many_headers + n, sizeof many_headers - (size_t)n, "\r\n");
    const char *const post = "POST /v1/jobs HTTP/1.1\r\nHost: x\r\n"
                             "Content-Type: application/json\r\n";
    char dup_cl[256], same_cl[256], bad_cl[256], te[256], huge_cl[256];
    snprintf(dup_cl, sizeof dup_cl, "%sContent-Length: 2\r\nContent-Length: 5\r\n\r\n{}", post);
    snprintf(same_cl, sizeof same_cl,
             "%sContent-Length: 19\r\nContent-Length: 19\r\n\r\n{\"params\":{\"S\":-1}}", post);
    snprintf(bad_cl, sizeof bad_cl, "%sContent-Length: 2x\r\n\r\n{}", post);
    snprintf(huge_cl, sizeof huge_cl, "%sContent-Length: 99999999999\r\n\r\n{}", post);
    snprintf(te, sizeof te, "%sTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n", post);
    struct {
        const char *req;
        int status;
        const char *field;
    } cases[] = {
        {many, 400, "query"},
        {dup_cl, 400, "Content-Length"},
        {same_cl, 400, "params.S"}, /* identical repeats are one length (RFC 9112): body read */
        {bad_cl, 400, "Content-Length"},
        {huge_cl, 413, "body"},
        {te, 411, "Transfer-Encoding"},
        {"GET /v1/health%00x HTTP/1.1\r\nHost: x\r\n\r\n", 400, "path"},
        {"GET /v1/jobs?state=QUEUED%00x HTTP/1.1\r\nHost: x\r\n\r\n", 400, "query"},
        {"GET /v1/results?S=0x12 HTTP/1.1\r\nHost: x\r\n\r\n", 400, "S"},
        {"GET /v1/results?S=inf HTTP/1.1\r\nHost: x\r\n\r\n", 400, "S"},
        {"GET /v1/results?S=1e1 HTTP/1.1\r\nHost: x\r\n\r\n", 200, ""},
        {"GET /v1/health HTTP/2.0\r\nHost: x\r\n\r\n", 505, "version"},
        {"GET /v1/health HTTP/1.2\r\nHost: x\r\n\r\n", 505, "version"},
        {"GET /v1/health HTTP/1.1\nHost: x\n\n", 400, "request"},
        {"GARBAGE\r\n\r\n", 400, "request"},
        {"GET /v1/health HTTP/1.1\r\nHost : x\r\n\r\n", 400, "headers"},
        {"GET /v1/health HTTP/1.1\r\nHost: x\r\n folded\r\n\r\n", 400, "headers"},
        {long_target, 414, "path"},
        {big_head, 431, "headers"},
        {many_headers, 431, "headers"},
        {"GET /v1/health HTTP/1.0\r\n\r\n", 200, ""},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        char field[64];
        int closed = 0;
        double t0 = now_s();
        int st = raw_exchange(&d, cases[i].req, strlen(cases[i].req), field, sizeof field, 30,
                              &closed);
        double dt = now_s() - t0;
        if (st != cases[i].status || strcmp(field, cases[i].field) != 0 || !closed)
            fprintf(stderr, "edge case %zu: %d field '%s' (want %d '%s'), %s after %.3f s\n", i,
                    st, field, cases[i].status, cases[i].field,
                    closed ? "closed" : "still open", dt);
        CHECK_INT_EQ(st, cases[i].status);
        CHECK_STR_EQ(field, cases[i].field);
        CHECK(closed); /* answered and closed, not left to a deadline */
    }
    check_healthy(&d);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* ---------------------------------------------------------------------------------------------
 * Chains (continuation, POST /v1/chains). Tiny scene as for the studies, t_end 0.2: each step a
 * fraction of a second. Expected: the lineage (each step's parent is the step before; the same
 * step from two parents has two keys; the same step from the same parent, in another chain or
 * through "from", has one key and is a cache hit), a repeated chain answered from the cache
 * (200, cached), a prefix reused, a missing or incompatible parent 400 naming the field, a failed
 * step stopping the chain (failed_step), cancel of a queued (200) and a running (202) chain, 409
 * for an ended one, 404 for an unknown id.
 * ------------------------------------------------------------------------------------------- */
#define CHAIN_SCENE "\"scene\":{\"params\":{\"S\":15.125},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":0.2}}"
/* GET /v1/KIND/{id}SUB as JSON (a new reference; *status the HTTP status when not NULL). */
static json_t *campaign_get_json(const daemon_t *d, const char *kind, long long id,
                                 const char *sub, long *status)
{
    char path[128], tmpl[96];
    snprintf(path, sizeof path, "/v1/%s/%lld%s", kind, id, sub);
    snprintf(tmpl, sizeof tmpl, "/v1/%s/{id}%s", kind, sub);
    resp r;
    long st = get(d, tmpl, path, &r);
    if (status)
        *status = st;
    json_t *j = json_incref(r.json);
    resp_fini(&r);
    return j;
}

/* Poll campaign KIND id until it is in state want, or has ended (or timeout); its state
 * (static). */
static const char *wait_campaign(const daemon_t *d, const char *kind, long long id,
                                 const char *want, double timeout)
{
    static char last[32];
    double t0 = now_s();
    last[0] = '\0';
    while (now_s() - t0 < timeout) {
        json_t *j = campaign_get_json(d, kind, id, "", NULL);
        const char *s = jstr(j, "state");
        snprintf(last, sizeof last, "%s", s ? s : "");
        json_decref(j);
        if (strcmp(last, want) == 0 ||
            (last[0] && strcmp(last, "QUEUED") != 0 && strcmp(last, "RUNNING") != 0))
            return last;
        sleep_s(0.05);
    }
    return last;
}

static json_t *chain_get_json(const daemon_t *d, long long id, long *status)
{
    return campaign_get_json(d, "chains", id, "", status);
}

static const char *wait_chain(const daemon_t *d, long long id, const char *want, double timeout)
{
    return wait_campaign(d, "chains", id, want, timeout);
}

static const char *step_str(const json_t *chain, size_t i, const char *name)
{
    return jstr(json_array_get(json_object_get(chain, "steps"), i), name);
}

/* POST /v1/KIND with body, expecting status want; the id (and the reply in *out when not NULL). */
static long long campaign_post(const daemon_t *d, const char *kind, const char *body, long want,
                               json_t **out)
{
    char path[64];
    snprintf(path, sizeof path, "/v1/%s", kind);
    resp r;
    long st = post_json(d, path, path, body, &r);
    CHECK_INT_EQ(st, want);
    if (st != want)
        fprintf(stderr, "  %s %s -> %s\n", kind, body, r.body ? r.body : "");
    long long id = (long long)json_integer_value(json_object_get(r.json, "id"));
    if (out)
        *out = json_incref(r.json);
    resp_fini(&r);
    return id;
}

static long long chain_post(const daemon_t *d, const char *body, long want, json_t **out)
{
    return campaign_post(d, "chains", body, want, out);
}

static void phase_chain(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", NULL};
    if (daemon_start(&d, "chain.db", flags) != 0) {
        CHECK(0);
        return;
    }
    /* Up and down: 2.5 3 2.5. */
    static const char up_down[] = "{" CHAIN_SCENE ",\"steps\":[{\"params.kappa_c\":2.5},"
                                  "{\"params.kappa_c\":3},{\"params.kappa_c\":2.5}]}";
    json_t *j = NULL;
    long long a = chain_post(&d, up_down, 202, &j);
    CHECK(json_is_false(json_object_get(j, "cached")));
    CHECK_INT_EQ(json_integer_value(json_object_get(json_object_get(j, "progress"), "steps_total")),
                 3);
    json_decref(j);
    CHECK_STR_EQ(wait_chain(&d, a, "COMPLETE", 120), "COMPLETE");
    j = chain_get_json(&d, a, NULL);
    CHECK_INT_EQ(json_integer_value(json_object_get(json_object_get(j, "progress"), "steps_done")),
                 3);
    char k[3][65];
    for (size_t i = 0; i < 3; ++i)
        snprintf(k[i], sizeof k[i], "%s", step_str(j, i, "key") ? step_str(j, i, "key") : "");
    CHECK(json_is_null(json_object_get(json_array_get(json_object_get(j, "steps"), 0), "parent")));
    CHECK_STR_EQ(step_str(j, 1, "parent"), k[0]);
    CHECK_STR_EQ(step_str(j, 2, "parent"), k[1]);
    CHECK(strcmp(k[0], k[2]) != 0); /* kappa_c 2.5 from two parents: two keys */
    CHECK_STR_EQ(step_str(j, 2, "label"), "params.kappa_c=2.5");
    CHECK(json_is_object(json_object_get(json_array_get(json_object_get(j, "steps"), 2), "metrics")));
    CHECK(json_is_null(json_object_get(j, "failed_step")));
    json_decref(j);
    /* The stored step 2 names its parent in its scene. */
    char path[128];
    snprintf(path, sizeof path, "/v1/results/%s", k[2]);
    resp r;
    CHECK_INT_EQ(get(&d, "/v1/results/{key}", path, &r), 200);
    CHECK_STR_EQ(json_string_value(json_object_get(
                     json_object_get(json_object_get(r.json, "scene"), "initial"), "parent")),
                 k[1]);
    resp_fini(&r);
    /* Repeated (spelt otherwise): the same chain, answered from the cache. */
    static const char again[] = "{\"steps\":[{\"params.kappa_c\":2.50},{\"params.kappa_c\":3.0},"
                                "{\"params.kappa_c\":25e-1}]," CHAIN_SCENE "}";
    CHECK_INT_EQ(chain_post(&d, again, 200, &j), a);
    CHECK(json_is_true(json_object_get(j, "cached")));
    json_decref(j);
    /* A chain sharing the prefix: its first two steps are cache hits at once (no job). */
    static const char prefix[] = "{" CHAIN_SCENE ",\"steps\":[{\"params.kappa_c\":2.5},"
                                 "{\"params.kappa_c\":3},{\"params.kappa_c\":2}]}";
    long long b = chain_post(&d, prefix, 202, &j);
    CHECK(b != a);
    CHECK(json_integer_value(json_object_get(json_object_get(j, "progress"), "steps_submitted")) >=
          3);
    CHECK_STR_EQ(step_str(j, 1, "key"), k[1]);
    CHECK(json_is_null(json_object_get(json_array_get(json_object_get(j, "steps"), 0), "job_id")));
    json_decref(j);
    CHECK_STR_EQ(wait_chain(&d, b, "COMPLETE", 120), "COMPLETE");
    j = chain_get_json(&d, b, NULL);
    char k_b2[65];
    snprintf(k_b2, sizeof k_b2, "%s", step_str(j, 2, "key") ? step_str(j, 2, "key") : "");
    json_decref(j);
    /* From a stored parent: the same step from the same parent has the same key, cached. */
    char body[512];
    snprintf(body, sizeof body, "{\"from\":\"%s\",\"steps\":[{\"params.kappa_c\":2}]}", k[1]);
    chain_post(&d, body, 200, &j);
    CHECK_STR_EQ(step_str(j, 0, "key"), k_b2);
    CHECK_STR_EQ(step_str(j, 0, "parent"), k[1]); /* step 0's parent is "from" */
    json_decref(j);
    /* A missing parent, an incompatible parent, an incompatible step: 400 naming the field. */
    snprintf(body, sizeof body,
             "{\"from\":\"0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef\","
             "\"steps\":[{}]}");
    CHECK_INT_EQ(post_json(&d, "/v1/chains", "/v1/chains", body, &r), 400);
    CHECK_STR_EQ(err_field(&r), "from");
    resp_fini(&r);
    snprintf(body, sizeof body,
             "{\"from\":\"%s\",\"steps\":[{\"numerics.accuracy\":\"custom\",\"numerics.Q\":40}]}",
             k[1]);
    CHECK_INT_EQ(post_json(&d, "/v1/chains", "/v1/chains", body, &r), 400);
    CHECK_STR_EQ(err_field(&r), "steps[0].numerics.Q");
    resp_fini(&r);
    CHECK_INT_EQ(post_json(&d, "/v1/chains", "/v1/chains",
                           "{" CHAIN_SCENE ",\"steps\":[{},{\"numerics.Q\":40}]}", &r),
                 400);
    CHECK_STR_EQ(err_field(&r), "steps[1].numerics.Q");
    resp_fini(&r);
    /* A failed step stops the chain there and says which (its step cannot end by itself
     * before its 1 ms budget: no periodic stop, 1000 tau_d). */
    long long f = chain_post(&d,
                             "{" CHAIN_SCENE ",\"steps\":[{\"params.kappa_c\":2.5},"
                             "{\"run.t_end\":1000,\"run.stop_when_periodic\":false,"
                             "\"run.wall_budget\":0.001},{}]}",
                             202, NULL);
    CHECK_STR_EQ(wait_chain(&d, f, "NUMERICAL_ERROR", 120), "NUMERICAL_ERROR");
    j = chain_get_json(&d, f, NULL);
    const json_t *failed = json_object_get(j, "failed_step");
    CHECK_INT_EQ(json_integer_value(json_object_get(failed, "index")), 1);
    CHECK_STR_EQ(jstr(failed, "result_status"), "wall_budget");
    CHECK_INT_EQ(
        json_integer_value(json_object_get(json_object_get(j, "progress"), "steps_submitted")), 2);
    json_decref(j);
    /* Cancel: a running chain (202), a queued one behind it (200), an ended one (409). Their
     * steps cannot end by themselves (no periodic stop, t_end 1e5, sparse samples), so the
     * first is still running and the second still queued or running when canceled. */
#define CHAIN_ENDLESS_STEP(t_end)                                                                 \
    "{" CHAIN_SCENE ",\"steps\":[{\"run.t_end\":" t_end ",\"run.output_dt\":10,"                 \
    "\"run.stop_when_periodic\":false,\"run.max_beats\":0}]}"
    long st = 0;
    long long l1 = chain_post(&d, CHAIN_ENDLESS_STEP("100000"), 202, NULL);
    CHECK_STR_EQ(wait_chain(&d, l1, "RUNNING", 90), "RUNNING");
    long long l2 = chain_post(&d, CHAIN_ENDLESS_STEP("99999"), 202, NULL);
    snprintf(path, sizeof path, "/v1/chains/%lld:cancel", l2);
    CHECK_INT_EQ(post_json(&d, "/v1/chains/{id}:cancel", path, "", &r), 200);
    CHECK_STR_EQ(jstr(r.json, "state"), "CANCELED");
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/chains/%lld:cancel", l1);
    CHECK_INT_EQ(post_json(&d, "/v1/chains/{id}:cancel", path, "", &r), 202);
    resp_fini(&r);
    CHECK_STR_EQ(wait_chain(&d, l1, "CANCELED", 60), "CANCELED");
    CHECK_INT_EQ(post_json(&d, "/v1/chains/{id}:cancel", path, "", &r), 409);
    resp_fini(&r);
    /* A canceled chain submitted again is reopened. */
    CHECK_INT_EQ(chain_post(&d, CHAIN_ENDLESS_STEP("99999"), 202, &j), l2);
    CHECK_STR_EQ(jstr(j, "state"), "QUEUED");
    json_decref(j);
    snprintf(path, sizeof path, "/v1/chains/%lld:cancel", l2);
    st = post_json(&d, "/v1/chains/{id}:cancel", path, "", &r);
    CHECK(st == 200 || st == 202); /* 202 if the worker took it meanwhile */
    resp_fini(&r);
    CHECK_STR_EQ(wait_chain(&d, l2, "CANCELED", 60), "CANCELED");
    /* List and lookups. */
    CHECK_INT_EQ(get(&d, "/v1/chains", "/v1/chains?limit=2", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "chains")), 2);
    CHECK(json_is_string(json_object_get(r.json, "next_cursor")));
    resp_fini(&r);
    json_decref(chain_get_json(&d, 999, &st));
    CHECK_INT_EQ(st, 404);
    CHECK_INT_EQ(post_json(&d, "/v1/chains/{id}:cancel", "/v1/chains/999:cancel", "", &r), 404);
    resp_fini(&r);
    check_healthy(&d);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* ---------------------------------------------------------------------------------------------
 * Sweeps (POST /v1/sweeps). Tiny scene (Q = 20, head 2:4, t_end 30: two beats, 0.4 s of one core
 * at load 12). Expected: a 2 x 2 grid completes, its table (JSON and CSV) has the CLI's columns in grid
 * order and each row is its tuple's job and stored result (the CLI's `archsim sweep` of the same
 * grid gives the same header, keys and statuses); an overlapping sweep creates jobs only for its
 * new tuples (the job count grows by 2, 2 tuples cached); the same sweep spelt otherwise is the
 * same sweep (200, cached); a list of points all in the cache is COMPLETE at once; bad input is
 * 400 naming the field (unknown member, neither or both of grid and points, an unknown path, a
 * range that does not reach its end, a value out of range, an invalid point, a grid larger than
 * the queue admits naming the limit and the size, a grid over 100000 points, a tuple over the
 * work limit) and leaves no sweep and no job behind; 503 when the queue has no room now; cancel
 * spares a job another open sweep shares (the canceled sweep stays RUNNING until that job ends),
 * 202 with running tuples, 200 with queued ones only, 409 once ended, and a canceled sweep
 * submitted again is reopened under its id; the phase map
 * and its x/y errors; a restart mid-sweep (SIGTERM, and kill -9) loses nothing.
 * ------------------------------------------------------------------------------------------- */
#define SWEEP_SCENE "{\"params\":{\"S\":13.375},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":30}}"
#define SWEEP_ENDLESS "{\"params\":{\"S\":13.625},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":100000,\"output_dt\":10,\"stop_when_periodic\":false,\"max_beats\":0}}"

static json_t *sweep_get_json(const daemon_t *d, long long id, const char *sub, long *status)
{
    return campaign_get_json(d, "sweeps", id, sub, status);
}

static const char *wait_sweep(const daemon_t *d, long long id, const char *want, double timeout)
{
    return wait_campaign(d, "sweeps", id, want, timeout);
}

static long long sweep_post(const daemon_t *d, const char *body, long want, json_t **out)
{
    return campaign_post(d, "sweeps", body, want, out);
}

static json_int_t progress_of(const json_t *sw, const char *name)
{
    return json_integer_value(json_object_get(json_object_get(sw, "progress"), name));
}

/* Jobs and sweeps the daemon holds (one page of up to 1000 each). */
static size_t count_of(const daemon_t *d, const char *tmpl, const char *path, const char *member)
{
    resp r;
    get(d, tmpl, path, &r);
    size_t n = json_array_size(json_object_get(r.json, member));
    resp_fini(&r);
    return n;
}

/* Line i (0 = header) of text, copied into out. */
static void nth_line(const char *text, size_t i, char *out, size_t cap)
{
    const char *p = text ? text : "";
    for (size_t k = 0; k < i && p; ++k) {
        p = strchr(p, '\n');
        p = p ? p + 1 : NULL;
    }
    size_t n = p ? strcspn(p, "\n") : 0;
    snprintf(out, cap, "%.*s", (int)n, p ? p : "");
}

/* Cell col of a CSV line without quoted cells. */
static void csv_cell(const char *line, size_t col, char *out, size_t cap)
{
    const char *p = line;
    for (size_t k = 0; k < col && p; ++k) {
        p = strchr(p, ',');
        p = p ? p + 1 : NULL;
    }
    size_t n = p ? strcspn(p, ",") : 0;
    snprintf(out, cap, "%.*s", (int)n, p ? p : "");
}

/* Two endless jobs (S = Sa, Sb) holding both of the sweep phase's workers: RUNNING, ids in out. */
static void sweep_hold_workers(const daemon_t *d, const char *Sa, const char *Sb, long long out[2])
{
    char body[256];
    const char *S[2] = {Sa, Sb};
    for (int k = 0; k < 2; ++k) {
        endless_scene(body, sizeof body, S[k]);
        out[k] = submit(d, body, 202);
    }
    for (int k = 0; k < 2; ++k)
        CHECK_STR_EQ(wait_state(d, out[k], "RUNNING", 90), "RUNNING");
}

static void phase_sweep(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "2", "--queue-max", "8", NULL};
    if (daemon_start(&d, "sweep.db", flags) != 0) {
        CHECK(0);
        return;
    }
    resp r;
    json_t *j = NULL;
    char path[256];
    /* A 2 x 2 grid: four new jobs. */
    static const char grid_a[] = "{\"scene\":" SWEEP_SCENE ",\"grid\":[\"params.kappa_c=2,2.5\","
                                 "\"params.M=500:400:900\"]}";
    size_t jobs0 = count_of(&d, "/v1/jobs", "/v1/jobs?limit=1000", "jobs");
    long long a = sweep_post(&d, grid_a, 202, &j);
    CHECK_INT_EQ(progress_of(j, "tuples_total"), 4);
    CHECK_INT_EQ(json_integer_value(json_object_get(j, "new_jobs")), 4);
    CHECK(json_is_false(json_object_get(j, "cached")));
    json_decref(j);
    CHECK_INT_EQ(count_of(&d, "/v1/jobs", "/v1/jobs?limit=1000", "jobs"), jobs0 + 4);
    /* The table of a running sweep: every row, the pending ones without a status. */
    snprintf(path, sizeof path, "/v1/sweeps/%lld/table.csv", a);
    CHECK_INT_EQ(get(&d, "/v1/sweeps/{id}/table.csv", path, &r), 200);
    CHECK_INT_EQ(count_lines(&r), 5);
    resp_fini(&r);
    CHECK_STR_EQ(wait_sweep(&d, a, "COMPLETE", 120), "COMPLETE");
    j = sweep_get_json(&d, a, "", NULL);
    CHECK_INT_EQ(progress_of(j, "done"), 4);
    CHECK_INT_EQ(progress_of(j, "failed"), 0);
    CHECK_INT_EQ(progress_of(j, "cached"), 0);
    const json_t *pts = json_object_get(j, "points");
    CHECK_INT_EQ(json_array_size(pts), 4);
    /* Grid order, the last axis fastest. */
    static const char *const want_vals[4][2] = {{"2", "500"}, {"2", "900"}, {"2.5", "500"},
                                                {"2.5", "900"}};
    char keys[4][65];
    for (size_t i = 0; i < 4; ++i) {
        const json_t *pt = json_array_get(pts, i);
        const json_t *vals = json_object_get(pt, "values");
        CHECK_STR_EQ(jstr(vals, "params.kappa_c"), want_vals[i][0]);
        CHECK_STR_EQ(jstr(vals, "params.M"), want_vals[i][1]);
        snprintf(keys[i], sizeof keys[i], "%s", jstr(pt, "key") ? jstr(pt, "key") : "");
        /* Each tuple is an ordinary job of that key. */
        json_t *job = job_json(&d, (long long)json_integer_value(json_object_get(pt, "job_id")));
        CHECK_STR_EQ(jstr(job, "key"), keys[i]);
        CHECK_STR_EQ(jstr(job, "state"), "COMPLETE");
        json_decref(job);
    }
    json_decref(j);
    /* The CSV: the CLI's columns, one row per tuple, each row its stored result. */
    CHECK_INT_EQ(get(&d, "/v1/sweeps/{id}/table.csv", path, &r), 200);
    CHECK(strncmp(r.ctype, "text/csv", 8) == 0);
    char line[2048], c[128];
    nth_line(r.body, 0, line, sizeof line);
    /* The swept paths first, then the row's columns, status, key, error last. */
    static const char head[] = "params.kappa_c,params.M,stop_reason,beat_class,period_tau_d,";
    CHECK(strncmp(line, head, sizeof head - 1) == 0);
    size_t n_cols = 1;
    for (const char *q = line; *q; ++q)
        n_cols += *q == ',';
    CHECK(n_cols > 16);
    CHECK(strlen(line) > 17 && strcmp(line + strlen(line) - 17, ",status,key,error") == 0);
    size_t col_vsl = 0, col_beats = 0, col_status = n_cols - 3, col_key = n_cols - 2;
    for (size_t k = 0; k < n_cols; ++k) {
        csv_cell(line, k, c, sizeof c);
        col_vsl = strcmp(c, "vsl_per_beat_L") == 0 ? k : col_vsl;
        col_beats = strcmp(c, "beats_simulated") == 0 ? k : col_beats;
    }
    CHECK(col_vsl == 6 && col_beats > col_vsl);
    CHECK_INT_EQ(count_lines(&r), 5);
    for (size_t i = 0; i < 4; ++i) {
        nth_line(r.body, i + 1, line, sizeof line);
        csv_cell(line, col_key, c, sizeof c);
        CHECK_STR_EQ(c, keys[i]);
        csv_cell(line, col_status, c, sizeof c);
        CHECK_STR_EQ(c, "ok");
        csv_cell(line, 0, c, sizeof c);
        CHECK_STR_EQ(c, want_vals[i][0]);
        /* The row's metrics are the stored result's, to the last digit. */
        char rp[320];
        snprintf(rp, sizeof rp, "/v1/results/%s", keys[i]);
        resp rr;
        CHECK_INT_EQ(get(&d, "/v1/results/{key}", rp, &rr), 200);
        const json_t *m = json_object_get(rr.json, "metrics");
        csv_cell(line, col_beats, c, sizeof c);
        CHECK(c[0] && strtod(c, NULL) ==
                          json_number_value(json_object_get(m, "beats_simulated")));
        csv_cell(line, col_vsl, c, sizeof c);
        CHECK(c[0] && strtod(c, NULL) == json_number_value(json_object_get(m, "vsl_per_beat")));
        csv_cell(line, 2, c, sizeof c);
        CHECK_STR_EQ(c, jstr(rr.json, "stop_reason"));
        resp_fini(&rr);
    }
    char csv_a[16384];
    snprintf(csv_a, sizeof csv_a, "%s", r.body ? r.body : "");
    resp_fini(&r);
    /* The same table as JSON. */
    j = sweep_get_json(&d, a, "/table", NULL);
    CHECK_INT_EQ(json_array_size(json_object_get(j, "columns")), n_cols);
    CHECK_INT_EQ(json_array_size(json_object_get(j, "rows")), 4);
    CHECK_STR_EQ(jstr(json_array_get(json_object_get(j, "rows"), 3), "key"), keys[3]);
    CHECK(json_is_number(json_object_get(json_array_get(json_object_get(j, "rows"), 3),
                                         "beats_simulated")));
    json_decref(j);
    /* `archsim sweep` of the same grid: the same header, keys and statuses. */
    const char *cli = getenv("ARCHSIM_CLI");
    if (cli) {
        char scene_file[400], out[400], cmd[1600];
        snprintf(scene_file, sizeof scene_file, "%s/sweep_scene.json", tmp_dir);
        snprintf(out, sizeof out, "%s/sweep_cli", tmp_dir);
        FILE *f = fopen(scene_file, "w");
        if (f) {
            fputs(SWEEP_SCENE, f);
            fclose(f);
        }
        snprintf(cmd, sizeof cmd,
                 "'%s' sweep '%s' --grid params.kappa_c=2,2.5 --grid params.M=500:400:900 "
                 "--quiet --out '%s'",
                 cli, scene_file, out);
        CHECK_INT_EQ(system(cmd), 0);
        char table[440];
        snprintf(table, sizeof table, "%s/table.csv", out);
        f = fopen(table, "r");
        CHECK(f != NULL);
        char cli_text[16384] = "";
        if (f) {
            size_t n = fread(cli_text, 1, sizeof cli_text - 1, f);
            cli_text[n] = '\0';
            fclose(f);
        }
        for (size_t i = 0; i < 5; ++i) {
            char l1[2048], l2[2048], c1[128], c2[128];
            nth_line(csv_a, i, l1, sizeof l1);
            nth_line(cli_text, i, l2, sizeof l2);
            for (size_t col = 0; col < n_cols; ++col) {
                if (col == n_cols - 4) /* wall_s: the run's own wall time */
                    continue;
                csv_cell(l1, col, c1, sizeof c1);
                csv_cell(l2, col, c2, sizeof c2);
                if (strcmp(c1, c2) != 0)
                    fprintf(stderr, "sweep table line %zu column %zu: daemon '%s', CLI '%s'\n",
                            i, col, c1, c2);
                CHECK_STR_EQ(c1, c2);
            }
        }
    }
    /* The phase map (x kappa_c, y M), and its column errors. */
    snprintf(path, sizeof path, "/v1/sweeps/%lld/phase.svg", a);
    CHECK_INT_EQ(get(&d, "/v1/sweeps/{id}/phase.svg", path, &r), 200);
    CHECK_STR_EQ(r.ctype, "image/svg+xml");
    CHECK(r.body && strncmp(r.body, "<svg", 4) == 0 && strstr(r.body, ">900<") != NULL);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/sweeps/%lld/phase.svg?x=params.S", a);
    CHECK_INT_EQ(get(&d, "/v1/sweeps/{id}/phase.svg", path, &r), 400);
    CHECK_STR_EQ(err_field(&r), "x");
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/sweeps/%lld/phase.svg?z=1", a);
    CHECK_INT_EQ(get(&d, "/v1/sweeps/{id}/phase.svg", path, &r), 400);
    resp_fini(&r);

    /* Overlap: kappa_c 2.5 is cached, 3 is new — two jobs, not four. */
    static const char grid_b[] = "{\"scene\":" SWEEP_SCENE ",\"grid\":[\"params.kappa_c=2.5,3\","
                                 "\"params.M=500,900\"]}";
    size_t jobs1 = count_of(&d, "/v1/jobs", "/v1/jobs?limit=1000", "jobs");
    long long b = sweep_post(&d, grid_b, 202, &j);
    CHECK(b != a);
    CHECK_INT_EQ(json_integer_value(json_object_get(j, "new_jobs")), 2);
    CHECK_INT_EQ(progress_of(j, "cached"), 2);
    json_decref(j);
    CHECK_INT_EQ(count_of(&d, "/v1/jobs", "/v1/jobs?limit=1000", "jobs"), jobs1 + 2);
    CHECK_STR_EQ(wait_sweep(&d, b, "COMPLETE", 120), "COMPLETE");
    j = sweep_get_json(&d, b, "", NULL);
    CHECK(json_is_true(json_object_get(json_array_get(json_object_get(j, "points"), 0), "cached")));
    CHECK(json_is_null(json_object_get(json_array_get(json_object_get(j, "points"), 0), "job_id")));
    CHECK_STR_EQ(jstr(json_array_get(json_object_get(j, "points"), 0), "key"), keys[2]);
    CHECK(json_is_false(json_object_get(json_array_get(json_object_get(j, "points"), 2), "cached")));
    json_decref(j);
    /* The same sweep spelt otherwise (a range for the list): the same sweep, from the cache. */
    static const char grid_b2[] = "{\"grid\":[\"params.kappa_c=2.5:0.5:3\",\"params.M=500,900\"],"
                                  "\"scene\":" SWEEP_SCENE "}";
    CHECK_INT_EQ(sweep_post(&d, grid_b2, 200, &j), b);
    CHECK(json_is_true(json_object_get(j, "cached")));
    CHECK_INT_EQ(json_integer_value(json_object_get(j, "new_jobs")), 0);
    json_decref(j);
    /* A list of points, all cached: COMPLETE at once, no job. */
    static const char pts_c[] = "{\"scene\":" SWEEP_SCENE ",\"points\":[{\"params.kappa_c\":2,"
                                "\"params.M\":500},{\"params.M\":900,\"params.kappa_c\":3}]}";
    long long pc = sweep_post(&d, pts_c, 200, &j);
    CHECK_STR_EQ(jstr(j, "state"), "COMPLETE");
    CHECK_INT_EQ(progress_of(j, "cached"), 2);
    json_decref(j);
    j = sweep_get_json(&d, pc, "", NULL);
    CHECK_STR_EQ(jstr(json_array_get(json_object_get(j, "points"), 0), "key"), keys[0]);
    CHECK_STR_EQ(json_string_value(json_array_get(json_object_get(j, "columns"), 0)), "params.M");
    json_decref(j);
    /* A one-column sweep has no phase map. */
    long long one = sweep_post(&d, "{\"scene\":" SWEEP_SCENE ",\"grid\":[\"params.kappa_c=2\"]}",
                               200, NULL);
    snprintf(path, sizeof path, "/v1/sweeps/%lld/phase.svg", one);
    CHECK_INT_EQ(get(&d, "/v1/sweeps/{id}/phase.svg", path, &r), 400);
    CHECK_STR_EQ(err_field(&r), "y");
    resp_fini(&r);

    /* Bad input: 400 naming the field, and nothing stored. */
    size_t jobs2 = count_of(&d, "/v1/jobs", "/v1/jobs?limit=1000", "jobs");
    size_t sweeps2 = count_of(&d, "/v1/sweeps", "/v1/sweeps?limit=1000", "sweeps");
    static const struct {
        const char *body, *field, *needle;
    } bad[] = {
        {"{\"grid\":[\"params.M=1,2\"],\"foo\":1}", "foo", "foo"},
        {"{\"scene\":{}}", "grid", "neither"},
        {"{\"grid\":[\"params.M=1\"],\"points\":[{}]}", "points", "both"},
        {"{\"grid\":[]}", "grid", "grid"},
        {"{\"grid\":[\"params.nope=1,2\"]}", "grid[0]", "nope"},
        /* an axis whose path is unknown above its last member (issue 23 item 7: scene.bogus) */
        {"{\"grid\":[\"bogus.path=1\"]}", "grid[0]", "bogus"},
        {"{\"grid\":[\"params.M=500\",\"run.bogus.deeper=1\"]}", "grid[1]", "bogus"},
        {"{\"points\":[{\"params.M\":500},{\"bogus.path\":1}]}", "points[1].bogus.path", "bogus"},
        {"{\"grid\":[\"params.M=500\",\"params.M=900\"]}", "grid[1]", "swept"},
        {"{\"grid\":[\"params.M=900:100:500\"]}", "grid[0]", "range"},
        {"{\"grid\":[\"params.M=1,\"]}", "grid[0]", "trailing"},
        {"{\"grid\":[\"params.M=-5,500\"]}", "grid[0]", "params.M"},
        {"{\"grid\":[\"params.kappa_c=1:0.1:2\",\"params.M=100:100:900\"]," "\"scene\":" SWEEP_SCENE "}",
         "grid", "99 tuples of which 97 need a new job, more than the queue admits (--queue-max 8)"},
        {"{\"grid\":[\"params.M=1:1:1000\",\"params.kappa_c=1:1:1000\"]}", "grid", "100000"},
        {"{\"scene\":{\"numerics\":{\"Q\":40,\"head_nf\":2,\"head_nq\":4},\"run\":{\"output_dt\":10}},"
         "\"grid\":[\"run.t_end=30,100000\"]}", "points[1].run.t_end", "--work-max"},
        {"{\"scene\":" SWEEP_SCENE ",\"grid\":[\"run.t_end=30,1e9\"]}", "grid[0]", "run.t_end"},
        {"{\"scene\":" SWEEP_SCENE ",\"points\":[{\"params.S\":14},{\"params.S\":-3}]}",
         "points[1].params.S", "point 1"},
        {"{\"scene\":{\"params\":{\"S\":-1}},\"grid\":[\"params.M=500\"]}", "scene.params.S", "S"},
        {"{\"points\":[3]}", "points[0]", "object"},
        {"[1]", "body", "object"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        CHECK_INT_EQ(post_json(&d, "/v1/sweeps", "/v1/sweeps", bad[i].body, &r), 400);
        const char *msg = jstr(json_object_get(r.json, "error"), "message");
        if (!err_field(&r) || strcmp(err_field(&r), bad[i].field) != 0 || !msg ||
            !strstr(msg, bad[i].needle))
            fprintf(stderr, "bad sweep %zu: %s -> %s\n", i, bad[i].body, r.body ? r.body : "");
        CHECK_STR_EQ(err_field(&r), bad[i].field);
        CHECK(msg && strstr(msg, bad[i].needle) != NULL);
        resp_fini(&r);
    }
    const char *text_ct[] = {"Content-Type: text/plain", NULL};
    CHECK_INT_EQ(http(&d, "POST", "/v1/sweeps", "/v1/sweeps", text_ct, "{}", -1, &r), 0);
    CHECK_INT_EQ(r.status, 415);
    resp_fini(&r);
    CHECK_INT_EQ(count_of(&d, "/v1/jobs", "/v1/jobs?limit=1000", "jobs"), jobs2);
    CHECK_INT_EQ(count_of(&d, "/v1/sweeps", "/v1/sweeps?limit=1000", "sweeps"), sweeps2);

    /* Cancel. Sweep E: six tuples that cannot end by themselves (two run, four queue); sweep F
     * shares E's last tuple. A sweep needing six more new jobs has no room now: 503, nothing. */
    static const char grid_e[] = "{\"scene\":" SWEEP_ENDLESS ",\"grid\":[\"params.kappa_c=2:0.25:3.25\"]}";
    static const char grid_f[] = "{\"scene\":" SWEEP_ENDLESS ",\"grid\":[\"params.kappa_c=3.25,3.5\"]}";
    static const char grid_g[] = "{\"scene\":" SWEEP_ENDLESS ",\"grid\":[\"params.kappa_c=4:0.25:5.25\"]}";
    long long e = sweep_post(&d, grid_e, 202, NULL);
    long long f = sweep_post(&d, grid_f, 202, &j);
    CHECK_INT_EQ(json_integer_value(json_object_get(j, "new_jobs")), 1);
    json_decref(j);
    size_t jobs3 = count_of(&d, "/v1/jobs", "/v1/jobs?limit=1000", "jobs");
    sweeps2 = count_of(&d, "/v1/sweeps", "/v1/sweeps?limit=1000", "sweeps");
    CHECK_INT_EQ(post_json(&d, "/v1/sweeps", "/v1/sweeps", grid_g, &r), 503);
    CHECK_STR_EQ(err_code(&r), "queue_full");
    CHECK(r.retry_after[0] != '\0');
    resp_fini(&r);
    CHECK_INT_EQ(count_of(&d, "/v1/jobs", "/v1/jobs?limit=1000", "jobs"), jobs3);
    CHECK_INT_EQ(count_of(&d, "/v1/sweeps", "/v1/sweeps?limit=1000", "sweeps"), sweeps2);
    CHECK_STR_EQ(wait_sweep(&d, e, "RUNNING", 60), "RUNNING");
    double t0 = now_s();
    while (now_s() - t0 < 60) { /* both workers busy with E's first tuples */
        j = sweep_get_json(&d, e, "", NULL);
        json_int_t running = progress_of(j, "running");
        json_decref(j);
        if (running == 2)
            break;
        sleep_s(0.05);
    }
    snprintf(path, sizeof path, "/v1/sweeps/%lld:cancel", e);
    CHECK_INT_EQ(post_json(&d, "/v1/sweeps/{id}:cancel", path, "", &r), 202);
    resp_fini(&r);
    /* Five of E's tuples end CANCELED; the sixth is F's too and F is open, so it goes on and E
     * stays RUNNING (cancel_requested) until it ends. */
    t0 = now_s();
    json_int_t failed = 0;
    while (now_s() - t0 < 60 && failed != 5) {
        j = sweep_get_json(&d, e, "", NULL);
        failed = progress_of(j, "failed");
        json_decref(j);
        if (failed != 5)
            sleep_s(0.05);
    }
    CHECK_INT_EQ(failed, 5);
    j = sweep_get_json(&d, e, "", NULL);
    CHECK_STR_EQ(jstr(j, "state"), "RUNNING");
    CHECK(json_is_true(json_object_get(j, "cancel_requested")));
    json_t *shared = json_incref(json_array_get(json_object_get(j, "points"), 5));
    json_decref(j);
    CHECK(strcmp(jstr(shared, "state") ? jstr(shared, "state") : "", "CANCELED") != 0);
    json_decref(shared);
    snprintf(path, sizeof path, "/v1/sweeps/%lld:cancel", f);
    long cst = post_json(&d, "/v1/sweeps/{id}:cancel", path, "", &r);
    CHECK(cst == 200 || cst == 202);
    resp_fini(&r);
    CHECK_STR_EQ(wait_sweep(&d, f, "CANCELED", 60), "CANCELED");
    CHECK_STR_EQ(wait_sweep(&d, e, "CANCELED", 60), "CANCELED");
    snprintf(path, sizeof path, "/v1/sweeps/%lld:cancel", e);
    CHECK_INT_EQ(post_json(&d, "/v1/sweeps/{id}:cancel", path, "", &r), 409);
    resp_fini(&r);
    /* A queued-only sweep is canceled at once (200). */
    long long g = sweep_post(&d, grid_g, 202, NULL);
    snprintf(path, sizeof path, "/v1/sweeps/%lld:cancel", g);
    cst = post_json(&d, "/v1/sweeps/{id}:cancel", path, "", &r);
    CHECK(cst == 200 || cst == 202);
    resp_fini(&r);
    CHECK_STR_EQ(wait_sweep(&d, g, "CANCELED", 60), "CANCELED");
    {   /* a sweep of queued tuples behind running ones: 200 */
        long long busy_ids[2];
        sweep_hold_workers(&d, "13.875", "13.9375", busy_ids);
        long long q = sweep_post(&d, "{\"scene\":" SWEEP_SCENE ",\"grid\":[\"params.kappa_c=4,4.5\"]}",
                                 202, NULL);
        snprintf(path, sizeof path, "/v1/sweeps/%lld:cancel", q);
        CHECK_INT_EQ(post_json(&d, "/v1/sweeps/{id}:cancel", path, "", &r), 200);
        CHECK_STR_EQ(jstr(r.json, "state"), "CANCELED");
        resp_fini(&r);
        /* Submitted again, a canceled sweep is reopened under its id. */
        CHECK_INT_EQ(sweep_post(&d, "{\"scene\":" SWEEP_SCENE ",\"grid\":[\"params.kappa_c=4,4.5\"]}",
                                202, &j), q);
        CHECK_INT_EQ(json_integer_value(json_object_get(j, "new_jobs")), 2);
        json_decref(j);
        for (size_t k = 0; k < 2; ++k) {
            snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", busy_ids[k]);
            CHECK_INT_EQ(http(&d, "POST", "/v1/jobs/{id}:cancel", path, NULL, NULL, 0, &r), 0);
            resp_fini(&r);
        }
        CHECK_STR_EQ(wait_sweep(&d, q, "COMPLETE", 120), "COMPLETE");
    }

    /* Lists and lookups. */
    CHECK_INT_EQ(get(&d, "/v1/sweeps", "/v1/sweeps?limit=2", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "sweeps")), 2);
    CHECK(json_is_string(json_object_get(r.json, "next_cursor")));
    CHECK(json_is_object(json_object_get(json_array_get(json_object_get(r.json, "sweeps"), 0),
                                         "progress")));
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/sweeps", "/v1/sweeps?limit=0", &r), 400);
    CHECK_STR_EQ(err_field(&r), "limit");
    resp_fini(&r);
    long st = 0;
    json_decref(sweep_get_json(&d, 999, "", &st));
    CHECK_INT_EQ(st, 404);
    json_decref(sweep_get_json(&d, 999, "/table", &st));
    CHECK_INT_EQ(st, 404);
    json_decref(sweep_get_json(&d, 999, "/table.csv", &st));
    CHECK_INT_EQ(st, 404);
    json_decref(sweep_get_json(&d, 999, "/phase.svg", &st));
    CHECK_INT_EQ(st, 404);
    CHECK_INT_EQ(get(&d, "/v1/sweeps/{id}", "/v1/sweeps/x1", &r), 400);
    CHECK_STR_EQ(err_field(&r), "id");
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, NULL, "/v1/sweeps/1/nope", &r), 404);
    resp_fini(&r);
    CHECK_INT_EQ(post_json(&d, "/v1/sweeps/{id}:cancel", "/v1/sweeps/999:cancel", "", &r), 404);
    resp_fini(&r);
    CHECK_INT_EQ(post_json(&d, "/v1/sweeps/{id}:cancel", "/v1/sweeps/0:cancel", "", &r), 400);
    resp_fini(&r);

    /* Restart mid-sweep: stopped with its tuples waiting behind two endless jobs that hold both
     * workers (so that no tuple can have ended before the stop, however fast the engine is; the
     * running endless jobs go back to the queue with it, as a running tuple would: phase
     * restart), the sweep completes after the restart, once they are canceled, under its id,
     * every tuple done, none lost. */
    static const char grid_r[] = "{\"scene\":{\"params\":{\"S\":13.125},\"numerics\":{\"Q\":20,"
                                 "\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":3}},"
                                 "\"grid\":[\"params.kappa_c=2:0.5:3.5\"]}";
    long long hold[2];
    sweep_hold_workers(&d, "13.0625", "13.1875", hold);
    long long rs = sweep_post(&d, grid_r, 202, NULL);
    CHECK_STR_EQ(wait_sweep(&d, rs, "QUEUED", 60), "QUEUED");
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
    if (daemon_start(&d, "sweep.db", flags) != 0) {
        CHECK(0);
        return;
    }
    j = sweep_get_json(&d, rs, "", NULL);
    CHECK_INT_EQ(progress_of(j, "done"), 0); /* nothing ran before the stop */
    json_decref(j);
    cancel_job(&d, hold[0]);
    cancel_job(&d, hold[1]);
    CHECK_STR_EQ(wait_sweep(&d, rs, "COMPLETE", 180), "COMPLETE");
    j = sweep_get_json(&d, rs, "", NULL);
    CHECK_INT_EQ(progress_of(j, "done"), 4);
    CHECK_INT_EQ(progress_of(j, "tuples_total"), 4);
    json_decref(j);
    /* And killed (-9) mid-sweep: the same after the restart. */
    static const char grid_k[] = "{\"scene\":{\"params\":{\"S\":13.125},\"numerics\":{\"Q\":20,"
                                 "\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":3}},"
                                 "\"grid\":[\"params.kappa_c=4:0.5:5.5\"]}";
    sweep_hold_workers(&d, "13.3125", "13.4375", hold);
    long long ks = sweep_post(&d, grid_k, 202, NULL);
    CHECK_STR_EQ(wait_sweep(&d, ks, "QUEUED", 60), "QUEUED");
    CHECK_INT_EQ(daemon_stop(&d, SIGKILL), 128 + SIGKILL);
    if (daemon_start(&d, "sweep.db", flags) != 0) {
        CHECK(0);
        return;
    }
    cancel_job(&d, hold[0]);
    cancel_job(&d, hold[1]);
    CHECK_STR_EQ(wait_sweep(&d, ks, "COMPLETE", 180), "COMPLETE");
    j = sweep_get_json(&d, ks, "", NULL);
    CHECK_INT_EQ(progress_of(j, "done"), 4);
    json_decref(j);
    check_healthy(&d);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* A scene with its own initial shape (run.initial "user"), submitted as a job and as a sweep's
 * base, is stored with the lineage its key was made from ("user:<sha256>", docs/cache.md), so
 * that `archsim db merge` takes the database (a bare "user" made merge refuse all of it). */
static void phase_lineage(void)
{
    if (!getenv("ARCHSIM_CLI")) {
        fprintf(stderr, "ARCHSIM_CLI not set\n");
        CHECK(0);
        return;
    }
    char theta[512] = "", user[1024];
    for (int i = 0; i < 20; ++i)
        snprintf(theta + strlen(theta), sizeof theta - strlen(theta), "%s%.3f", i ? "," : "",
                 0.005 * i);
    snprintf(user, sizeof user,
             "{\"params\":{\"S\":14.25},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},"
             "\"run\":{\"t_end\":0.25,\"initial\":\"user\"},\"initial\":{\"theta\":[%s]}}",
             theta);
    daemon_t a;
    if (daemon_start(&a, "lab.db", NULL) != 0) {
        CHECK(0);
        return;
    }
    long long id = submit(&a, user, 202);
    CHECK_STR_EQ(wait_state(&a, id, "COMPLETE", 60), "COMPLETE");
    json_t *job = job_json(&a, id);
    char key[65];
    snprintf(key, sizeof key, "%s", jstr(job, "key") ? jstr(job, "key") : "");
    json_decref(job);
    char body[1400], path[400];
    snprintf(body, sizeof body, "{\"scene\":%s,\"grid\":[\"params.kappa_c=2.5\"]}", user);
    json_t *j = NULL;
    long long sw = campaign_post(&a, "sweeps", body, 202, &j);
    json_decref(j);
    CHECK_STR_EQ(wait_campaign(&a, "sweeps", sw, "COMPLETE", 60), "COMPLETE");
    /* The job's result names its lineage: the initial shape's hash. */
    resp r;
    snprintf(path, sizeof path, "/v1/results/%s", key);
    CHECK_INT_EQ(get(&a, "/v1/results/{key}", path, &r), 200);
    const char *lineage = jstr(r.json, "lineage");
    CHECK(lineage && strncmp(lineage, "user:", 5) == 0 && strlen(lineage) == 69);
    resp_fini(&r);
    CHECK_INT_EQ(daemon_stop(&a, SIGTERM), 0);
    /* Shared: another database takes both results. */
    char args[1200];
    snprintf(args, sizeof args, "db --db '%s/shared.db' merge '%s'", tmp_dir, a.db);
    CHECK_INT_EQ(run_cli(args), 0);
    snprintf(path, sizeof path, "%s/shared.db", tmp_dir);
    CHECK_INT_EQ(count_results(path), 2);
}

/* Connections, on two daemons. The first (--header-timeout 2, --conn-per-ip 5): a head trickled
 * a byte every 0.2 s is cut at the deadline however often bytes arrive (408, JSON; it would
 * last a minute, the patience is 30 s); idle connections are cut at the deadline too (408) and
 * free their address's slots (a new connection from it is served). The second
 * (--header-timeout 120, so that nothing is cut while the phase looks): one address gets
 * --conn-per-ip 50 connections and then 429; health from another address is answered while
 * 250 idle connections are open (curl's 30 s patience, well inside the 120 s deadline they
 * would otherwise be waited out by; the time is printed), and they are all still open after.
 * The thousands-of-connections run is `test_service load` (docs/service.md). */
static int still_open(int fd)
{
    struct pollfd p = {.fd = fd, .events = POLLIN};
    return poll(&p, 1, 0) == 0;
}

static void phase_conns(void)
{
    daemon_t d;
    const char *const flags[] = {"--header-timeout", "2", "--body-timeout", "2", "--conn-per-ip",
                                 "5", NULL};
    if (daemon_start(&d, "conns.db", flags) != 0) {
        CHECK(0);
        return;
    }
    /* Trickle: a byte every 0.2 s of "GET /v1/health HTTP/1.1\r\nX-Slow: aaaa…" (300 a's). */
    int fd = raw_connect(&d, NULL);
    CHECK(fd >= 0);
    char slow[400];
    int ns = snprintf(slow, sizeof slow, "GET /v1/health HTTP/1.1\r\nX-Slow: ");
    memset(slow + ns, 'a', 300);
    slow[ns + 300] = '\0';
    double t0 = now_s();
    int cut = 0;
    for (size_t i = 0; fd >= 0 && i < strlen(slow) && now_s() - t0 < 30; ++i) {
        if (send(fd, slow + i, 1, MSG_NOSIGNAL) != 1) {
            cut = 1;
            break;
        }
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 200) > 0) {
            cut = 1;
            break;
        }
    }
    fprintf(stderr, "trickled head cut after %.3f s (--header-timeout 2)\n", now_s() - t0);
    char buf[2048];
    if (fd >= 0) {
        raw_read_all(fd, buf, sizeof buf, 30, NULL);
        close(fd);
        CHECK(strstr(buf, "408") != NULL && strstr(buf, "\"request_timeout\"") != NULL);
    }
    CHECK(cut);
    /* A body that stalls (none of its 10 bytes) or trickles (a byte every 0.2 s of 300) gets the
     * documented 408, field body, at the --body-timeout deadline (issue 23 item 5: 0 bytes). */
    for (int trickle = 0; trickle < 2; ++trickle) {
        int b = raw_connect(&d, NULL);
        CHECK(b >= 0);
        if (b < 0)
            continue;
        char head[200];
        int hn = snprintf(head, sizeof head,
                          "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                          "Content-Length: %d\r\n\r\n",
                          trickle ? 300 : 10);
        CHECK(send(b, head, (size_t)hn, MSG_NOSIGNAL) == hn);
        double tb = now_s();
        for (int i = 0; trickle && i < 300 && now_s() - tb < 30; ++i) {
            struct pollfd p = {.fd = b, .events = POLLIN};
            if (poll(&p, 1, 200) > 0 || send(b, " ", 1, MSG_NOSIGNAL) != 1)
                break;
        }
        char out[2048] = "";
        raw_read_all(b, out, sizeof out, 30, NULL);
        close(b);
        fprintf(stderr, "%s body answered after %.3f s (--body-timeout 2)\n",
                trickle ? "trickled" : "stalled", now_s() - tb);
        if (strncmp(out, "HTTP/1.1 408", 12) != 0)
            fprintf(stderr, "%s body: [%s]\n", trickle ? "trickled" : "stalled", out);
        CHECK(strncmp(out, "HTTP/1.1 408", 12) == 0);
        CHECK(strstr(out, "\"request_timeout\"") != NULL && strstr(out, "\"body\"") != NULL);
    }
    /* Idle connections from 127.0.0.7 (its five slots): each cut at the deadline with 408, and
     * then the address is served again. */
    int few[5];
    for (int i = 0; i < 5; ++i)
        few[i] = raw_connect(&d, "127.0.0.7");
    t0 = now_s();
    size_t cut_idle = 0;
    for (int i = 0; i < 5; ++i) {
        int closed = 0;
        if (few[i] < 0)
            continue;
        raw_read_all(few[i], buf, sizeof buf, 30, &closed);
        cut_idle += closed && strstr(buf, "408") != NULL;
        close(few[i]);
    }
    fprintf(stderr, "5 idle connections cut within %.3f s\n", now_s() - t0);
    CHECK_INT_EQ(cut_idle, 5);
    int served = 0;
    for (t0 = now_s(); !served && now_s() - t0 < 30; sleep_s(0.05)) {
        int c = raw_connect(&d, "127.0.0.7");
        static const char req[] = "GET /v1/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
        if (c >= 0 && send(c, req, sizeof req - 1, MSG_NOSIGNAL) == (ssize_t)(sizeof req - 1)) {
            raw_read_all(c, buf, sizeof buf, 30, NULL);
            served = strncmp(buf, "HTTP/1.1 200", 12) == 0;
        }
        if (c >= 0)
            close(c);
    }
    CHECK(served);
    check_healthy(&d);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);

    /* Idle connections from 127.0.0.2: 50 accepted, the 51st gets 429; 200 more from
     * 127.0.0.3..6 stay idle while health is asked from 127.0.0.1. */
    const char *const iflags[] = {"--header-timeout", "120", "--conn-per-ip", "50", NULL};
    if (daemon_start(&d, "conns_idle.db", iflags) != 0) {
        CHECK(0);
        return;
    }
    enum { N_IDLE = 250 };
    int idle[N_IDLE];
    size_t n_idle = 0;
    for (int i = 0; i < 50; ++i) {
        int c = raw_connect(&d, "127.0.0.2");
        if (c >= 0)
            idle[n_idle++] = c;
    }
    CHECK_INT_EQ(n_idle, 50);
    int extra = raw_connect(&d, "127.0.0.2");
    CHECK(extra >= 0);
    if (extra >= 0) {
        raw_read_all(extra, buf, sizeof buf, 30, NULL);
        CHECK(strstr(buf, "HTTP/1.1 429") == buf);
        CHECK(strstr(buf, "\"too_many_connections\"") != NULL);
        close(extra);
    }
    for (int a = 3; a <= 6; ++a) {
        char src[32];
        snprintf(src, sizeof src, "127.0.0.%d", a);
        for (int i = 0; i < 50 && n_idle < N_IDLE; ++i) {
            int c = raw_connect(&d, src);
            if (c >= 0)
                idle[n_idle++] = c;
        }
    }
    CHECK_INT_EQ(n_idle, N_IDLE);
    for (int i = 0; i < 5; ++i) {
        resp r;
        CHECK_INT_EQ(get(&d, "/v1/health", "/v1/health", &r), 200);
        fprintf(stderr, "health beside %zu idle connections: %.3f s\n", n_idle, r.seconds);
        resp_fini(&r);
    }
    size_t open_after = 0;
    for (size_t i = 0; i < n_idle; ++i) {
        open_after += still_open(idle[i]);
        close(idle[i]);
    }
    CHECK_INT_EQ(open_after, n_idle); /* they were all open while health was answered */
    check_healthy(&d);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* Load (not in the default suite): N idle connections (env ARCHSIM_LOAD_CONNS, default 3000)
 * from 127.0.1.10.. in groups of 60 (--conn-per-ip 60, --conn-max N + 100), and health timed
 * from 127.0.0.1 while they are open: the times are printed (a benchmark), each request must
 * only be answered (curl's 30 s patience, inside the 60 s header deadline). */
static void phase_load(void)
{
    const char *env = getenv("ARCHSIM_LOAD_CONNS");
    size_t want = env ? (size_t)atol(env) : 3000;
    struct rlimit rl;
    getrlimit(RLIMIT_NOFILE, &rl);
    if (want + 64 > rl.rlim_cur) {
        fprintf(stderr, "load: nofile %ld is too small for %zu connections\n", (long)rl.rlim_cur,
                want);
        CHECK(0);
        return;
    }
    daemon_t d;
    char conn_max[32];
    snprintf(conn_max, sizeof conn_max, "%zu", want + 100);
    const char *const flags[] = {"--header-timeout", "60", "--conn-per-ip", "60",
                                 "--conn-max",       conn_max, NULL};
    if (daemon_start(&d, "load.db", flags) != 0) {
        CHECK(0);
        return;
    }
    int *fds = calloc(want, sizeof *fds);
    size_t n = 0;
    double t0 = now_s();
    for (size_t i = 0; fds && i < want; ++i) {
        char src[32];
        snprintf(src, sizeof src, "127.0.%zu.%zu", 1 + (i / 60) / 250, 10 + (i / 60) % 250);
        int c = raw_connect(&d, src);
        if (c >= 0)
            fds[n++] = c;
    }
    double t_open = now_s() - t0, worst = 0, sum = 0;
    for (int i = 0; i < 20; ++i) {
        resp r;
        CHECK_INT_EQ(get(&d, "/v1/health", "/v1/health", &r), 200);
        worst = r.seconds > worst ? r.seconds : worst;
        sum += r.seconds;
        resp_fini(&r);
    }
    printf("load: %zu idle connections open in %.2f s; health x20: mean %.4f s, worst %.4f s\n", n,
           t_open, sum / 20, worst);
    CHECK_INT_EQ(n, want);
    for (size_t i = 0; i < n; ++i)
        close(fds[i]);
    free(fds);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* A job runs under the daemon's wall budget (--job-wall-max caps run.wall_budget), shown in its
 * progress; reaching it ends the job NUMERICAL_ERROR with code wall_budget. */
static void phase_budget(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", "--job-wall-max", "1", NULL};
    if (daemon_start(&d, "budget.db", flags) != 0) {
        CHECK(0);
        return;
    }
    /* A run that cannot end by itself: only the 1 s budget ends it, however fast the engine. */
    char s1[256];
    endless_scene(s1, sizeof s1, "12.625");
    long long id = submit(&d, s1, 202);
    CHECK_STR_EQ(wait_state(&d, id, "NUMERICAL_ERROR", 90), "NUMERICAL_ERROR");
    json_t *job = job_json(&d, id);
    CHECK_STR_EQ(jstr(json_object_get(job, "error"), "code"), "wall_budget");
    CHECK(json_number_value(json_object_get(json_object_get(job, "progress"), "wall_budget")) ==
          1.0);
    json_decref(job);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
    const char *const wflags[] = {"--workers", "1", NULL};
    if (daemon_start(&d, "wall.db", wflags) != 0) {
        CHECK(0);
        return;
    }

    /* The job's wall time counts encoding and storing its result: a 5001-sample result (about
     * 10 MB of JSON) is reported no shorter than started → finished of its row (the wall time
     * begins before the claim that stamps started, so no delay of the claim's commit on a
     * loaded machine can put started before it). */
    const char *big = "{\"params\":{\"S\":12.875},\"numerics\":{\"Q\":20,\"head_nf\":2,"
                      "\"head_nq\":4},\"run\":{\"t_end\":1,\"output_dt\":2e-4}}";
    long long idb = submit(&d, big, 202);
    CHECK_STR_EQ(wait_state(&d, idb, "COMPLETE", 150), "COMPLETE");
    store *st = NULL;
    store_config cfg = {.path = d.db, .read_only = 1};
    store_error err;
    store_job row;
    double logged = -1;
    if (store_open(&cfg, &st, &err) == STORE_OK && store_job_get(st, idb, &row, &err) == STORE_OK) {
        char line[512], want[64];
        snprintf(want, sizeof want, "job %lld COMPLETE in %%lf s", idb);
        for (int tries = 0; logged < 0 && tries < 200; ++tries) { /* logged after the commit */
            FILE *f = fopen(d.log, "r");
            while (f && logged < 0 && fgets(line, sizeof line, f)) {
                const char *p = strstr(line, "job ");
                if (p && sscanf(p, want, &logged) != 1)
                    logged = -1;
            }
            if (f)
                fclose(f);
            if (logged < 0)
                sleep_s(0.05);
        }
        double row_s = (double)(row.finished - row.started) * 1e-3;
        printf("big result: job wall %.3f s, row started → finished %.3f s\n", logged, row_s);
        CHECK(logged >= row_s - 0.01); /* the row's times are whole milliseconds */
        store_job_fini(&row);
    } else {
        CHECK(0);
    }
    store_close(st);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}


/* ---------------------------------------------------------------------------------------------
 * fit: POST /v1/fits against two cached quick runs (M = 900 and 1300 at kappa_c = 1.5), daemon
 * with --queue-max 2 so that a round holds two runs. Expected: the M = 900 run's own profile at
 * l = 45 um, its distal 30 % cut, ranks it first with l = 45 and R ~ 0 in the 202; the fit,
 * only ever read (a GET never advances it), completes by itself: two rounds of two refinement
 * jobs, each an ordinary job whose result is in the cache, the round-2 jobs queued by the
 * daemon after the round-1 jobs ended; the CSV and the two SVGs served; the list pages; 404 for
 * an unknown fit, 400 for a bad id, 409 for a cancel of a COMPLETE fit. Cancel: with the only
 * worker busy, a fit's queued round is canceled with it (200, fit and jobs CANCELED; again:
 * 409). The limit: 64 open fits are accepted, the 65th is 409 conflict; once the worker is
 * free they all complete, sharing the same two jobs. A fit with nothing to refine is COMPLETE at
 * once (200); canceled with a refinement job running: 202, then CANCELED.
 *
 * fit_kill9: the same cached runs in two databases; one fit runs uninterrupted in the first,
 * the same fit in the second is killed (SIGKILL) with a refinement job running. Expected: after
 * the restart the fit (same id) completes with the same ranking — every candidate's key, l, R
 * and refined flag equal, in the same order — and the same refinement; no refinement key got a
 * second job.
 * ------------------------------------------------------------------------------------------- */
#define FIT_SCENE "{\"params\":{\"M\":%d,\"kappa_c\":1.5},\"numerics\":{\"Q\":20,\"head_nf\":2," \
                  "\"head_nq\":4},\"run\":{\"t_end\":80}}"

static json_t *fit_get_json(const daemon_t *d, long long id)
{
    char path[64];
    snprintf(path, sizeof path, "/v1/fits/%lld", id);
    resp r;
    CHECK_INT_EQ(get(d, "/v1/fits/{id}", path, &r), 200);
    json_t *j = json_incref(r.json);
    resp_fini(&r);
    return j;
}

/* Poll fit id (reads only) until it has ended; its state (static). */
static const char *wait_fit(const daemon_t *d, long long id, const char *want, double timeout)
{
    return wait_campaign(d, "fits", id, want, timeout);
}

/* The two cached runs of the fit phases, and the tracked profile: the M = 900 run's mean |kappa|
 * at l = 45 um, the distal 30 % cut. Returns the CSV (malloc'ed) or NULL. */
static char *fit_base_runs(const daemon_t *d)
{
    char body[512];
    long long ids[2];
    const int Ms[2] = {900, 1300};
    for (int i = 0; i < 2; ++i) {
        snprintf(body, sizeof body, FIT_SCENE, Ms[i]);
        ids[i] = submit(d, body, 202);
    }
    for (int i = 0; i < 2; ++i) /* t_end 80 each, one after the other: minutes under TSan */
        CHECK_STR_EQ(wait_state(d, ids[i], "COMPLETE", 300), "COMPLETE");
    json_t *job = job_json(d, ids[0]);
    char path[160];
    snprintf(path, sizeof path, "/v1/results/%s", jstr(job, "key") ? jstr(job, "key") : "");
    json_decref(job);
    resp r;
    CHECK_INT_EQ(get(d, "/v1/results/{key}", path, &r), 200);
    json_t *prof = json_object_get(json_object_get(r.json, "metrics"), "mean_abs_curvature");
    size_t n = json_array_size(prof);
    CHECK_INT_EQ(n, 21);
    char *csv = malloc(4096);
    if (!csv) {
        resp_fini(&r);
        return NULL;
    }
    size_t k = (size_t)snprintf(csv, 4096, "s_um,mean_abs_kappa_per_um\n");
    for (size_t j = 0; j < n && 10 * j <= 7 * (n - 1); ++j)
        k += (size_t)snprintf(csv + k, 4096 - k, "%.17g,%.17g\n",
                              45.0 * (double)j / (double)(n - 1),
                              json_number_value(json_array_get(prof, j)) / 45.0);
    resp_fini(&r);
    return csv;
}

static char *fit_body(const char *csv, int refine, int rounds, int top)
{
    json_t *spec = json_pack("{s:s,s:i,s:i,s:i}", "profile_csv", csv, "refine", refine, "rounds",
                             rounds, "top", top);
    char *text = json_dumps(spec, JSON_COMPACT);
    json_decref(spec);
    return text;
}

static const json_t *fit_runs(const json_t *fit)
{
    return json_object_get(json_object_get(fit, "refinement"), "jobs");
}

static long fit_cancel_post(const daemon_t *d, long long id, resp *r)
{
    char path[64];
    snprintf(path, sizeof path, "/v1/fits/%lld:cancel", id);
    return post_json(d, "/v1/fits/{id}:cancel", path, "", r);
}

static void phase_fit(void)
{
    daemon_t d;
    const char *const flags[] = {"--workers", "1", "--queue-max", "2", NULL};
    if (daemon_start(&d, "fit.db", flags) != 0) {
        CHECK(0);
        return;
    }
    char *csv = fit_base_runs(&d);
    if (!csv) {
        CHECK(0);
        return;
    }
    char *text = fit_body(csv, 4, 2, 0);
    resp r;
    CHECK_INT_EQ(post_json(&d, "/v1/fits", "/v1/fits", text, &r), 202);
    free(text);
    long long fid = (long long)json_integer_value(json_object_get(r.json, "id"));
    const json_t *c0 = json_array_get(json_object_get(r.json, "candidates"), 0);
    CHECK_NEAR(json_number_value(json_object_get(c0, "M")), 900, 0);
    CHECK_NEAR(json_number_value(json_object_get(c0, "l_um")), 45.0, 0.01);
    CHECK_NEAR(json_number_value(json_object_get(c0, "rbar")), 0.0, 1e-6);
    CHECK_INT_EQ(json_array_size(fit_runs(r.json)), 2); /* round 1: the queue holds two */
    CHECK(strcmp(jstr(r.json, "state"), "QUEUED") == 0 ||
          strcmp(jstr(r.json, "state"), "RUNNING") == 0);
    resp_fini(&r);
    /* only read from here on: the daemon moves the fit on when its jobs end */
    CHECK_STR_EQ(wait_fit(&d, fid, "COMPLETE", 400), "COMPLETE");
    json_t *j = fit_get_json(&d, fid);
    const json_t *ref = json_object_get(j, "refinement");
    CHECK_INT_EQ(json_integer_value(json_object_get(ref, "runs")), 4);
    CHECK_INT_EQ(json_integer_value(json_object_get(ref, "failed")), 0);
    CHECK_INT_EQ(json_array_size(json_object_get(ref, "rounds")), 2);
    CHECK_INT_EQ(json_integer_value(json_object_get(json_object_get(j, "progress"), "round")), 2);
    CHECK(json_object_get(j, "finished") && !json_is_null(json_object_get(j, "finished")));
    const json_t *runs = fit_runs(j);
    CHECK_INT_EQ(json_array_size(runs), 4);
    for (size_t i = 0; i < json_array_size(runs); ++i) {
        const json_t *e = json_array_get(runs, i);
        CHECK_STR_EQ(jstr(e, "state"), "COMPLETE");
        CHECK_INT_EQ(json_integer_value(json_object_get(e, "round")), (json_int_t)(1 + i / 2));
        CHECK(json_integer_value(json_object_get(e, "job_id")) > 0);
        char path[160];
        snprintf(path, sizeof path, "/v1/results/%s", jstr(e, "key") ? jstr(e, "key") : "");
        CHECK_INT_EQ(get(&d, "/v1/results/{key}", path, &r), 200); /* in the cache */
        resp_fini(&r);
    }
    size_t refined = 0;
    json_t *cands = json_object_get(j, "candidates");
    for (size_t i = 0; i < json_array_size(cands); ++i)
        refined += json_is_true(json_object_get(json_array_get(cands, i), "refined"));
    CHECK_INT_EQ(refined, 4);
    json_decref(j);
    char path[160];
    snprintf(path, sizeof path, "/v1/fits/%lld/ranking.csv", fid);
    CHECK_INT_EQ(get(&d, "/v1/fits/{id}/ranking.csv", path, &r), 200);
    CHECK(r.body && strncmp(r.body, "rank,S,rho,M,kappa_c,l_um", 25) == 0);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/fits/%lld/profile.svg", fid);
    CHECK_INT_EQ(get(&d, "/v1/fits/{id}/profile.svg", path, &r), 200);
    CHECK(r.body && strstr(r.body, "</svg>") && strstr(r.ctype, "image/svg+xml"));
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/fits/%lld/waveforms.svg", fid);
    CHECK_INT_EQ(get(&d, "/v1/fits/{id}/waveforms.svg", path, &r), 200);
    CHECK(r.body && strstr(r.body, "</svg>"));
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/fits", "/v1/fits", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "fits")), 1);
    CHECK_STR_EQ(jstr(json_array_get(json_object_get(r.json, "fits"), 0), "state"), "COMPLETE");
    resp_fini(&r);
    CHECK_INT_EQ(fit_cancel_post(&d, fid, &r), 409); /* it has ended */
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/fits/{id}", "/v1/fits/99", &r), 404);
    CHECK_STR_EQ(err_field(&r), "id");
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/fits/{id}", "/v1/fits/x1", &r), 400);
    CHECK_STR_EQ(err_field(&r), "id");
    resp_fini(&r);
    CHECK_INT_EQ(fit_cancel_post(&d, 99, &r), 404);
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/fits/{id}/ranking.csv", "/v1/fits/99/ranking.csv", &r), 404);
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/fits/{id}/profile.svg", "/v1/fits/99/profile.svg", &r), 404);
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/fits/{id}/waveforms.svg", "/v1/fits/99/waveforms.svg", &r), 404);
    resp_fini(&r);

    /* Cancel: the only worker busy with an endless job, a fit's round waits in the queue. */
    char body[512];
    endless_scene(body, sizeof body, "13.25");
    long long endless = submit(&d, body, 202);
    CHECK_STR_EQ(wait_state(&d, endless, "RUNNING", 90), "RUNNING");
    text = fit_body(csv, 2, 1, 5);
    CHECK_INT_EQ(post_json(&d, "/v1/fits", "/v1/fits", text, &r), 202);
    long long f2 = (long long)json_integer_value(json_object_get(r.json, "id"));
    CHECK_STR_EQ(jstr(r.json, "state"), "QUEUED");
    CHECK_INT_EQ(json_array_size(fit_runs(r.json)), 2);
    long long jobs2[2] = {0, 0};
    for (size_t i = 0; i < 2; ++i)
        jobs2[i] = (long long)json_integer_value(
            json_object_get(json_array_get(fit_runs(r.json), i), "job_id"));
    resp_fini(&r);
    CHECK_INT_EQ(fit_cancel_post(&d, f2, &r), 200);
    CHECK_STR_EQ(jstr(r.json, "state"), "CANCELED");
    CHECK(json_is_true(json_object_get(r.json, "cancel_requested")));
    resp_fini(&r);
    for (size_t i = 0; i < 2; ++i)
        CHECK_STR_EQ(wait_state(&d, jobs2[i], "CANCELED", 60), "CANCELED");
    CHECK_INT_EQ(fit_cancel_post(&d, f2, &r), 409);
    resp_fini(&r);
    j = fit_get_json(&d, f2);
    CHECK_STR_EQ(jstr(j, "state"), "CANCELED");
    json_decref(j);

    /* The limit: 64 open fits (their rounds share two queued jobs), the 65th refused. */
    long long first = 0, last = 0;
    for (int i = 0; i < 64; ++i) {
        CHECK_INT_EQ(post_json(&d, "/v1/fits", "/v1/fits", text, &r), 202);
        last = (long long)json_integer_value(json_object_get(r.json, "id"));
        if (!first)
            first = last;
        resp_fini(&r);
    }
    CHECK_INT_EQ(post_json(&d, "/v1/fits", "/v1/fits", text, &r), 409);
    CHECK_STR_EQ(err_code(&r), "conflict");
    CHECK(r.body && strstr(r.body, "64 fits are open"));
    resp_fini(&r);
    free(text);
    CHECK_INT_EQ(get(&d, "/v1/fits", "/v1/fits?limit=10", &r), 200);
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "fits")), 10);
    CHECK(json_is_string(json_object_get(r.json, "next_cursor")));
    resp_fini(&r);
    CHECK_INT_EQ(get(&d, "/v1/fits", "/v1/fits?limit=0", &r), 400);
    resp_fini(&r);
    snprintf(path, sizeof path, "/v1/jobs/%lld:cancel", endless);
    CHECK_INT_EQ(post_json(&d, "/v1/jobs/{id}:cancel", path, "", &r), 202);
    resp_fini(&r);
    CHECK_STR_EQ(wait_fit(&d, last, "COMPLETE", 400), "COMPLETE");
    CHECK_STR_EQ(wait_fit(&d, first, "COMPLETE", 60), "COMPLETE");
    j = fit_get_json(&d, first);
    CHECK_INT_EQ(json_integer_value(json_object_get(json_object_get(j, "refinement"), "runs")), 2);
    json_decref(j);

    /* Nothing to refine: COMPLETE at once (200). */
    text = fit_body(csv, 0, 1, 3);
    CHECK_INT_EQ(post_json(&d, "/v1/fits", "/v1/fits", text, &r), 200);
    CHECK_STR_EQ(jstr(r.json, "state"), "COMPLETE");
    CHECK_INT_EQ(json_array_size(json_object_get(r.json, "candidates")), 3);
    resp_fini(&r);
    free(text);
    /* Cancel with a refinement job running: 202, CANCELED once it has stopped. */
    text = fit_body(csv, 6, 1, 3);
    CHECK_INT_EQ(post_json(&d, "/v1/fits", "/v1/fits", text, &r), 202);
    long long f4 = (long long)json_integer_value(json_object_get(r.json, "id"));
    long long j4 = (long long)json_integer_value(
        json_object_get(json_array_get(fit_runs(r.json), 0), "job_id"));
    resp_fini(&r);
    free(text);
    CHECK_STR_EQ(wait_state(&d, j4, "RUNNING", 60), "RUNNING");
    CHECK_INT_EQ(fit_cancel_post(&d, f4, &r), 202);
    resp_fini(&r);
    CHECK_STR_EQ(wait_fit(&d, f4, "CANCELED", 60), "CANCELED");
    free(csv);
    check_healthy(&d);
    CHECK_INT_EQ(daemon_stop(&d, SIGTERM), 0);
}

/* Every job's key of daemon d (at most 1000) into keys; their number. */
static size_t job_keys(const daemon_t *d, char keys[][65], size_t cap)
{
    resp r;
    size_t n = 0;
    CHECK_INT_EQ(get(d, "/v1/jobs", "/v1/jobs?limit=1000", &r), 200);
    const json_t *arr = json_object_get(r.json, "jobs");
    for (size_t i = 0; i < json_array_size(arr) && n < cap; ++i) {
        const char *k = jstr(json_array_get(arr, i), "key");
        snprintf(keys[n++], 65, "%s", k ? k : "");
    }
    resp_fini(&r);
    return n;
}

static void phase_fit_kill9(void)
{
    daemon_t a, b;
    const char *const flags[] = {"--workers", "1", "--queue-max", "2", NULL};
    if (daemon_start(&a, "fitu.db", flags) != 0) {
        CHECK(0);
        return;
    }
    char *csv = fit_base_runs(&a);
    CHECK_INT_EQ(daemon_stop(&a, SIGTERM), 0);
    char cmd[1400];
    snprintf(cmd, sizeof cmd, "cp '%s/fitu.db' '%s/fitk.db'", tmp_dir, tmp_dir);
    CHECK_INT_EQ(system(cmd), 0);
    if (!csv || daemon_start(&a, "fitu.db", flags) != 0 ||
        daemon_start(&b, "fitk.db", flags) != 0) {
        CHECK(0);
        free(csv);
        return;
    }
    char *text = fit_body(csv, 4, 2, 0);
    resp r;
    CHECK_INT_EQ(post_json(&a, "/v1/fits", "/v1/fits", text, &r), 202);
    long long fa = (long long)json_integer_value(json_object_get(r.json, "id"));
    resp_fini(&r);
    CHECK_INT_EQ(post_json(&b, "/v1/fits", "/v1/fits", text, &r), 202);
    long long fb = (long long)json_integer_value(json_object_get(r.json, "id"));
    resp_fini(&r);
    free(text);
    /* kill -9 while one of its refinement jobs runs */
    int running = 0;
    double t0 = now_s();
    while (!running && now_s() - t0 < 120) {
        json_t *j = fit_get_json(&b, fb);
        const json_t *runs = fit_runs(j);
        for (size_t i = 0; i < json_array_size(runs); ++i)
            running |= strcmp(jstr(json_array_get(runs, i), "state"), "RUNNING") == 0;
        json_decref(j);
        if (!running)
            sleep_s(0.02);
    }
    CHECK(running);
    CHECK_INT_EQ(daemon_stop(&b, SIGKILL), 128 + SIGKILL);
    if (daemon_start(&b, "fitk.db", flags) != 0) {
        CHECK(0);
        daemon_stop(&a, SIGTERM);
        free(csv);
        return;
    }
    CHECK_STR_EQ(wait_fit(&a, fa, "COMPLETE", 400), "COMPLETE");
    CHECK_STR_EQ(wait_fit(&b, fb, "COMPLETE", 400), "COMPLETE");
    json_t *ja = fit_get_json(&a, fa), *jb = fit_get_json(&b, fb);
    const json_t *ca = json_object_get(ja, "candidates"), *cb = json_object_get(jb, "candidates");
    CHECK_INT_EQ(json_array_size(ca), json_array_size(cb));
    CHECK(json_array_size(ca) >= 6);
    for (size_t i = 0; i < json_array_size(ca) && i < json_array_size(cb); ++i) {
        const json_t *x = json_array_get(ca, i), *y = json_array_get(cb, i);
        CHECK_STR_EQ(jstr(x, "key"), jstr(y, "key"));
        CHECK(json_number_value(json_object_get(x, "l_um")) ==
              json_number_value(json_object_get(y, "l_um")));
        CHECK(json_number_value(json_object_get(x, "rbar")) ==
              json_number_value(json_object_get(y, "rbar")));
        CHECK_INT_EQ(json_is_true(json_object_get(x, "refined")),
                     json_is_true(json_object_get(y, "refined")));
    }
    const json_t *ra = json_object_get(ja, "refinement"), *rb = json_object_get(jb, "refinement");
    CHECK_INT_EQ(json_integer_value(json_object_get(ra, "runs")), 4);
    CHECK_INT_EQ(json_integer_value(json_object_get(rb, "runs")), 4);
    CHECK_INT_EQ(json_integer_value(json_object_get(rb, "failed")), 0);
    CHECK_INT_EQ(json_array_size(json_object_get(rb, "rounds")), 2);
    json_decref(ja);
    json_decref(jb);
    /* nothing run twice: one job per key, as many as uninterrupted */
    static char ka[64][65], kb[64][65];
    size_t na = job_keys(&a, ka, 64), nb = job_keys(&b, kb, 64);
    CHECK_INT_EQ(na, 6);
    CHECK_INT_EQ(nb, na);
    for (size_t i = 0; i < nb; ++i)
        for (size_t k = i + 1; k < nb; ++k)
            CHECK(strcmp(kb[i], kb[k]) != 0);
    check_healthy(&b);
    free(csv);
    CHECK_INT_EQ(daemon_stop(&a, SIGTERM), 0);
    CHECK_INT_EQ(daemon_stop(&b, SIGTERM), 0);
}

static int seen_has(char **lines, size_t n, const char *want)
{
    for (size_t i = 0; i < n; ++i)
        if (strcmp(lines[i], want) == 0)
            return 1;
    return 0;
}

static void phase_contract(const char *yaml_path)
{
    static const char *const phases[] = {"basic", "dedupe",    "cancel", "queue",   "restart",
                                         "kill9", "malformed", "auth",   "methods", "dbcli",
                                         "study", "large", "chain", "sweep", "fit",
                                         "fit_kill9"};
    char **seen = NULL;
    size_t n_seen = 0, cap = 0;
    for (size_t p = 0; p < sizeof phases / sizeof phases[0]; ++p) {
        char path[600];
        snprintf(path, sizeof path, "%s/%s.seen", out_dir, phases[p]);
        FILE *f = fopen(path, "r");
        if (!f) {
            fprintf(stderr, "contract: %s missing: run the whole integration label\n", path);
            CHECK(0);
            continue;
        }
        char line[512];
        while (fgets(line, sizeof line, f)) {
            line[strcspn(line, "\n")] = '\0';
            if (n_seen == cap) {
                cap = cap ? cap * 2 : 256;
                char **ns = realloc(seen, cap * sizeof *seen);
                if (!ns)
                    break;
                seen = ns;
            }
            seen[n_seen++] = strdup(line);
        }
        fclose(f);
    }
    FILE *y = fopen(yaml_path, "r");
    CHECK(y != NULL);
    size_t documented = 0;
    if (y) {
        char line[512], cur_path[256] = "", cur_method[16] = "";
        int in_paths = 0;
        while (fgets(line, sizeof line, y)) {
            line[strcspn(line, "\r\n")] = '\0';
            if (line[0] && line[0] != ' ' && line[0] != '#') {
                in_paths = strcmp(line, "paths:") == 0;
                continue;
            }
            if (!in_paths)
                continue;
            if (strncmp(line, "  /", 3) == 0 && line[strlen(line) - 1] == ':') {
                snprintf(cur_path, sizeof cur_path, "%.*s", (int)strlen(line) - 3, line + 2);
                if (cur_path[0] == '\'' || cur_path[0] == '"')
                    memmove(cur_path, cur_path + 1, strlen(cur_path));
                size_t l = strlen(cur_path);
                if (l && (cur_path[l - 1] == '\'' || cur_path[l - 1] == '"'))
                    cur_path[l - 1] = '\0';
                cur_method[0] = '\0';
            } else if (strncmp(line, "    ", 4) == 0 && line[4] != ' ') {
                const char *m = line + 4;
                if (strcmp(m, "get:") == 0)
                    strcpy(cur_method, "GET");
                else if (strcmp(m, "post:") == 0)
                    strcpy(cur_method, "POST");
                else
                    cur_method[0] = '\0';
            } else if (strncmp(line, "        '", 9) == 0 && cur_method[0]) {
                int status = atoi(line + 9);
                if (status < 100)
                    continue;
                char want[320];
                snprintf(want, sizeof want, "%s %s %d", cur_method, cur_path, status);
                ++documented;
                if (!seen_has(seen, n_seen, want)) {
                    fprintf(stderr, "contract: documented but never exercised: %s\n", want);
                    CHECK(0);
                }
            }
        }
        fclose(y);
    }
    fprintf(stderr, "contract: %zu documented responses, %zu requests recorded\n", documented,
            n_seen);
    CHECK(documented >= 30);
    /* And the other way: every status the daemon gave on an operation is documented. */
    for (size_t i = 0; i < n_seen; ++i) {
        char method[16], tmpl[256];
        int status;
        if (sscanf(seen[i], "%15s %255s %d", method, tmpl, &status) != 3)
            continue;
        y = fopen(yaml_path, "r");
        int found = 0;
        if (y) {
            char line[512], cur[320] = "";
            char want_path[300], want_method[16], want_status[16];
            snprintf(want_path, sizeof want_path, "  %s:", tmpl);
            snprintf(want_method, sizeof want_method,
                     "    %s:", strcmp(method, "GET") == 0 ? "get" : "post");
            snprintf(want_status, sizeof want_status, "        '%d':", status);
            int in_path = 0, in_method = 0;
            while (!found && fgets(line, sizeof line, y)) {
                line[strcspn(line, "\r\n")] = '\0';
                if (strncmp(line, "  /", 3) == 0)
                    in_path = strcmp(line, want_path) == 0, in_method = 0;
                else if (in_path && strncmp(line, "    ", 4) == 0 && line[4] != ' ')
                    in_method = strcmp(line, want_method) == 0;
                else if (in_path && in_method && strcmp(line, want_status) == 0)
                    found = 1;
            }
            (void)cur;
            fclose(y);
        }
        if (!found) {
            fprintf(stderr, "contract: answered but not documented: %s\n", seen[i]);
            CHECK(0);
        }
    }
    for (size_t i = 0; i < n_seen; ++i)
        free(seen[i]);
    free(seen);
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: test_service PHASE ARCHSIMD OUT_DIR [OPENAPI]\n");
        return 2;
    }
    const char *phase = argv[1];
    archsimd_path = argv[2];
    out_dir = argv[3];
    mkdir(out_dir, 0755);
    if (strcmp(phase, "contract") == 0) {
        if (argc < 5)
            return 2;
        phase_contract(argv[4]);
        return check_exit();
    }
    snprintf(tmp_dir, sizeof tmp_dir, "/tmp/archsim_service_%s.XXXXXX", phase);
    if (!mkdtemp(tmp_dir)) {
        perror("mkdtemp");
        return 1;
    }
    char seen_path[600];
    snprintf(seen_path, sizeof seen_path, "%s/%s.seen", out_dir, phase);
    seen_file = fopen(seen_path, "w");
    curl_global_init(CURL_GLOBAL_DEFAULT);
    struct {
        const char *name;
        void (*fn)(void);
    } table[] = {
        {"basic", phase_basic},         {"dedupe", phase_dedupe},   {"cancel", phase_cancel},
        {"queue", phase_queue},         {"restart", phase_restart}, {"kill9", phase_kill9},
        {"malformed", phase_malformed}, {"auth", phase_auth},       {"methods", phase_methods},
        {"dbcli", phase_dbcli},         {"lineage", phase_lineage},
        {"study", phase_study},     {"large", phase_large},
        {"owner", phase_owner},         {"attempts", phase_attempts},
        {"edges", phase_edges},         {"conns", phase_conns},     {"load", phase_load},
        {"budget", phase_budget},
        {"chain", phase_chain},         {"sweep", phase_sweep},
        {"fit", phase_fit},             {"fit_kill9", phase_fit_kill9},
    };
    int found = 0;
    for (size_t i = 0; i < sizeof table / sizeof table[0]; ++i) {
        if (strcmp(table[i].name, phase) == 0) {
            table[i].fn();
            found = 1;
        }
    }
    curl_global_cleanup();
    if (seen_file)
        fclose(seen_file);
    if (!found) {
        fprintf(stderr, "unknown phase %s\n", phase);
        return 2;
    }
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp_dir);
    if (check_failures_ == 0 && system(cmd) != 0)
        fprintf(stderr, "note: could not remove %s\n", tmp_dir);
    else if (check_failures_)
        fprintf(stderr, "daemon logs kept in %s\n", tmp_dir);
    return check_exit();
}
