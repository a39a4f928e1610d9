/*
 * srv.h — archsimd, the HTTP/JSON simulation daemon (internal header of src/server).
 *
 * Pieces
 *   srv_main     flags, signals, start-up and shutdown order (main.c); archsimd's main() and
 *                `archsim serve` both call it.
 *   srv_pool     the worker pool: a fixed number of threads that claim jobs from the persistent
 *                queue in the database and run them through arch_run (pool.c).
 *   srv_dbpool   a fixed set of store connections lent to the HTTP threads (dbpool.c).
 *   srv_metrics  counters for GET /metrics (metrics.c).
 *   srv_http     libmicrohttpd glue: per-request state, body cap, auth, sending replies
 *                (http.c); routing and the endpoint handlers are in api.c, which hands the
 *                campaign paths to the campaign kinds (kinds.c; below).
 *   srv_reply    the reply type, the error table and reply helpers (reply.c, srv_reply.h) and
 *                the request-reading helpers (query.c, below): leaves that the endpoint files
 *                and http.c call, never the other way round.
 *
 * Threads and locks (the lock order — no lock is ever held while taking another):
 *   - srv_pool.mu   guards the pool's slots and its stop flag; leaf lock. Never held while
 *                   calling SQLite or the engine.
 *   - srv_dbpool.mu guards the free list of connections; leaf lock, held only to pop/push.
 *   - srv_metrics.mu guards the counters; leaf lock.
 *   SQLite's own file locks are taken only with none of these held. Each thread that touches the
 *   database uses a connection nobody else uses at that moment (a worker its own, an HTTP thread
 *   one borrowed from srv_dbpool for the length of one request).
 *   Simulations run only on worker threads, never on libmicrohttpd's threads.
 *
 * Errors: see srv_reply.h.
 */
#ifndef SRV_H
#define SRV_H

#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <time.h>

#include <jansson.h>

#include "arch.h"
#include "archsimd.h"
#include "srv_reply.h"
#include "store.h"

/* ---------------------------------------------------------------------------------------------
 * Configuration (flags of archsimd; defaults in srv_config_init).
 * ------------------------------------------------------------------------------------------- */
/* Fixed limits of a request head (srv_gate.h; docs/service.md "Limits"). The memory pool of one
 * libmicrohttpd connection holds a head that passed them with room to spare. */
#define SRV_HEAD_MAX 16384      /* bytes of request line + headers */
#define SRV_URI_MAX 4096        /* bytes of the request target */
#define SRV_HEADERS_MAX 64      /* header lines */
#define SRV_MHD_POOL_BYTES 131072 /* libmicrohttpd's memory per connection */
#define SRV_IDLE_TIMEOUT_S 60   /* libmicrohttpd's idle timeout while a reply is read */
#define SRV_BODY_GRACE_S 5      /* on a body: idle timeout = the gate's deadline + this */

/* Per-scene limits (limits.c). A JSON number of a sample is at most 24 characters plus its
 * separator. The default work limit is 16 times the accurate preset's (Q 160, head_nf 4) over
 * the default t_end of 300: (160 + 96)^2 * 300 * 16. */
#define SRV_RESULT_BYTES_PER_VALUE 25.0
#define SRV_WORK_MAX_DEFAULT (16.0 * 256.0 * 256.0 * 300.0)

#define SRV_TOKEN_MIN 16   /* characters of a bearer token, at least */
#define SRV_TOKEN_MAX 1024 /* and at most (a longer one is refused, not cut) */

/* The Slurm executor (slurm_exec.c, docs/slurm.md): with it, the pool runs no simulation
 * itself but submits the jobs it claims as Slurm array tasks. */
typedef struct {
    const char *dir;        /* work directory the compute nodes see (job files, shards, logs) */
    const char *archsim;    /* the archsim program the tasks run (`archsim _job-task`) */
    const char *partition;  /* NULL: the cluster's default */
    const char *time_limit; /* NULL: the partition's default */
    size_t throttle;        /* tasks in flight at most */
} srv_slurm_config;

typedef struct {
    char listen_host[64];    /* IPv4 or IPv6 address to bind; "127.0.0.1" (and then also ::1) */
    unsigned port;           /* 8080; 0 = ephemeral (printed on stderr, written to port_file) */
    const char *db_path;     /* "archsim.db" */
    size_t workers;          /* simulation threads; 2 */
    size_t queue_max;        /* QUEUED jobs accepted before 503; 64 */
    size_t http_threads;     /* libmicrohttpd thread pool; 4 */
    size_t body_max;         /* bytes of request body before 413; 1 MiB */
    const char *token_file;  /* file holding the bearer token; NULL = no auth */
    const char *port_file;   /* write the bound port here; NULL = no */
    double progress_write_s; /* seconds between progress writes to the db; 1.0 */
    double poll_s;           /* idle workers look at the queue at least this often; 1.0 */
    size_t conn_max;         /* connections open at once before 503; 4000 */
    size_t per_ip_max;       /* connections from one address before 429; 64 */
    double header_timeout_s; /* accept → complete request head (a deadline); 10 */
    unsigned body_timeout_s; /* head → complete body (a deadline); 30 */
    size_t body_budget;      /* bytes of request bodies in flight, all connections; 64 MiB */
    size_t result_max;       /* worst-case JSON bytes of a result's samples; 128 MiB */
    double work_max;         /* (Q + 6 head_nf^2)^2 t_end of a scene; SRV_WORK_MAX_DEFAULT */
    double job_wall_max;     /* wall seconds a service job may run (caps run.wall_budget); 3600 */
    int max_attempts;        /* claims before a job found RUNNING at start-up fails; 3, 0 = off */
    int insecure_no_token;   /* --insecure-no-token: a non-loopback bind without a token */
    int executor_slurm;      /* --executor slurm (default local: the worker threads) */
    srv_slurm_config slurm;  /* --slurm-dir (DB.slurm), --slurm-archsim, --slurm-partition,
                                --slurm-time, --slurm-throttle (64) */
    char token[SRV_TOKEN_MAX + 1]; /* loaded from token_file; "" = none */
} srv_config;

void srv_config_init(srv_config *cfg);
/* What a scene may cost (limits.c). Stored samples of a run to t_end, their values (samples x
 * state size), and the work estimate (Q + 6 head_nf^2)^2 t_end. */
double srv_scene_samples(const arch_scene *sc);
double srv_scene_values(const arch_scene *sc);
double srv_scene_work(const arch_scene *sc);
/* 0, or -1 after filling reply with a 400 naming the field (prefix + "run.output_dt" for the
 * result size, prefix + "run.t_end" for the work) and the limit. */
int srv_scene_check_limits(const arch_scene *sc, const srv_config *cfg, const char *prefix,
                           srv_reply *reply);
/* The wall budget a job runs with: the scene's run.wall_budget capped by --job-wall-max (a
 * scene budget of 0 means the cap). */
double srv_job_wall_budget(double scene_budget, const srv_config *cfg);

/* 1 if host (an IPv4 or IPv6 literal) is a loopback address (127.0.0.0/8, ::1). */
int srv_listen_is_loopback(const char *host);

/* Parse flags (argv[0] is the program name). Returns 0 and fills cfg, 1 after printing help,
 * or -1 after writing a message to stderr. cfg points into argv (borrowed). */
int srv_config_parse(srv_config *cfg, int argc, char **argv);

/* ---------------------------------------------------------------------------------------------
 * Metrics. Thread-safe (mu).
 * ------------------------------------------------------------------------------------------- */
#define SRV_WALL_BUCKETS 10

typedef struct {
    uint64_t cache_hits, cache_misses, deduplicated;
    uint64_t jobs_finished[STORE_JOB_STATE_COUNT];
    uint64_t wall_bucket[SRV_WALL_BUCKETS + 1]; /* cumulative counts come from these; last = +Inf */
    double wall_sum;
    uint64_t wall_count;
    uint64_t http_requests, http_errors;
} srv_counters;

typedef struct {
    pthread_mutex_t mu;
    srv_counters c; /* guarded by mu */
} srv_metrics;

int srv_metrics_init(srv_metrics *m);
void srv_metrics_fini(srv_metrics *m);
void srv_metrics_submit(srv_metrics *m, store_submit_outcome outcome);
void srv_metrics_job_done(srv_metrics *m, store_job_state state, double wall_s);
void srv_metrics_http(srv_metrics *m, unsigned status);
/* Prometheus text exposition (malloc'ed). stats from the store, busy from the pool. */
char *srv_metrics_render(srv_metrics *m, const store_stats *stats, size_t workers, size_t busy);

/* ---------------------------------------------------------------------------------------------
 * Connection pool for the HTTP threads. Thread-safe (mu, cv).
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    store **conns; /* all connections, owned */
    store **free;  /* stack of free ones */
    size_t n, n_free;
} srv_dbpool;

/* Open n connections to path. Returns 0, or -1 with err filled. */
int srv_dbpool_init(srv_dbpool *p, const char *path, size_t n, store_error *err);
void srv_dbpool_fini(srv_dbpool *p);
store *srv_dbpool_borrow(srv_dbpool *p); /* blocks until one is free */
void srv_dbpool_return(srv_dbpool *p, store *st);

/* ---------------------------------------------------------------------------------------------
 * Worker pool.
 *
 * The pool's queue is the jobs table (persistent, bounded by queue_max at submit time in one
 * transaction); the pool itself holds only a wake-up counter and one slot per worker naming the
 * job it runs and its cancel flag. A claimed job belongs to its worker until the worker has
 * written its terminal state; the worker step cannot fail — every error ends up in the job row.
 * Shutdown: stop flag, every running job flagged "shutdown" (its worker returns it to QUEUED, so
 * the next start resumes it), wake everyone, join.
 * ------------------------------------------------------------------------------------------- */
typedef struct srv_pool srv_pool;

typedef struct {
    const char *db_path;
    size_t workers;
    double progress_write_s;
    double poll_s;
    srv_metrics *metrics; /* borrowed, outlives the pool */
    const srv_config *daemon; /* borrowed: the job wall budget (srv_job_wall_budget) */
    /* Called by a worker after each job it ended (NULL = none), with the pool and the worker's
     * own store connection: chains submit their next step here. */
    void (*on_job_end)(void *user, srv_pool *pool, store *st);
    void *on_job_end_user;
    const srv_slurm_config *slurm; /* NULL: run jobs on the worker threads; else in Slurm */
} srv_pool_config;

/* What the two executors (the worker threads, the Slurm dispatcher) share (job.c). */
/* The monotonic clock (seconds), the absolute CLOCK_MONOTONIC time `seconds` from now (<= 0:
 * 1 s) for pthread_cond_timedwait, and a condition variable that waits on that clock: the pool's
 * workers and the Slurm dispatcher wait for work with these. */
double srv_mono_now(void);
struct timespec srv_deadline_after(double seconds);
void srv_cond_init_monotonic(pthread_cond_t *cv);
/* End a RUNNING job (store_job_finish) with row (may be NULL); when the row cannot be stored the
 * job still ends, SYSTEM_ERROR "store". Failures are reported on stderr. */
void srv_job_finish(store *st, int64_t id, store_job_state state, const store_result *row,
                    const char *code, const char *message, const char *field);
/* The start-up requeue's counts on stderr (store_job_requeue_running: main.c, slurm_exec.c). */
void srv_requeue_report(size_t requeued, size_t exhausted, int max_attempts);

typedef struct srv_slurm srv_slurm;
/* Check that Slurm answers, write DIR/task.sh, adopt the Slurm tasks an earlier daemon left
 * (DIR/batches) and requeue its other RUNNING jobs, and start the dispatcher thread; -1 with
 * errbuf when Slurm or the archsim program is missing (nothing left running, nothing requeued).
 * pool is the facade passed to on_job_end. */
int srv_slurm_create(const srv_pool_config *pcfg, const srv_slurm_config *scfg, srv_pool *pool,
                     srv_slurm **out, char *errbuf, size_t errcap);
void srv_slurm_destroy(srv_slurm *s); /* tasks in flight are scancel'ed, their jobs QUEUED */
void srv_slurm_notify(srv_slurm *s);
size_t srv_slurm_busy(srv_slurm *s); /* tasks in flight */

/* Start the workers (each opens its own store connection first). Returns 0, or -1 with a
 * message in errbuf (nothing left running). */
int srv_pool_create(const srv_pool_config *cfg, srv_pool **out, char *errbuf, size_t errcap);
/* Stop and join (see above). Accepts NULL. */
void srv_pool_destroy(srv_pool *pool);
/* A job was queued: wake one idle worker. */
void srv_pool_notify(srv_pool *pool);
/* Ask the worker running job id to stop (canceled by request). Returns 1 if one was. */
int srv_pool_cancel(srv_pool *pool, int64_t id);
/* Workers currently running a job. */
size_t srv_pool_busy(srv_pool *pool);
size_t srv_pool_size(const srv_pool *pool);

/* ---------------------------------------------------------------------------------------------
 * HTTP.
 * ------------------------------------------------------------------------------------------- */

/* Shared state of a running daemon, read-only after start except through the locked members. */
typedef struct {
    const srv_config *cfg;
    srv_pool *pool;
    srv_dbpool *db;
    srv_metrics *metrics;
    atomic_int stopping;
    atomic_size_t large_replies; /* waveform and plot replies in progress (stream.c) */
    atomic_size_t body_bytes; /* request body bytes reserved against cfg->body_budget */
} srv_ctx;

/* One request as the handlers see it. */
typedef struct {
    srv_ctx *ctx;
    struct MHD_Connection *conn;
    const char *method;
    const char *path;
    const char *body;
    size_t body_len;
} srv_request;

/* Route and answer one complete request (api.c). Never fails: errors are replies. */
void srv_api_dispatch(const srv_request *req, srv_reply *reply);

/* Helpers of the endpoint handlers (api.c), shared with the campaign kinds. Each "returns 0,
 * or -1 after filling reply" where it can fail. */
#define SRV_LIST_LIMIT_DEFAULT 100
#define SRV_LIST_LIMIT_MAX 1000
#define SRV_MAX_QUERY_ARGS 16

/* Query arguments, collected once, checked against the endpoint's allowed names. Borrowed from
 * the connection for the length of the request. */
typedef struct {
    const char *name[SRV_MAX_QUERY_ARGS];
    const char *value[SRV_MAX_QUERY_ARGS];
    size_t n;
    int overflow;
} srv_query;

extern const char *const srv_no_args[]; /* an endpoint that takes no query parameters */
/* Collect and check: every name in allowed (NULL-terminated), none twice, each with a value. */
int srv_query_parse(const srv_request *req, const char *const *allowed, srv_query *q,
                    srv_reply *reply);
const char *srv_query_get(const srv_query *q, const char *name); /* NULL if absent */
/* Parameter name as a finite decimal number: 0 with *has = 0 when absent, 0 with *has = 1 and
 * *out, or -1 after filling reply. */
int srv_query_real(const srv_query *q, const char *name, int *has, double *out, srv_reply *reply);
/* limit: 1..SRV_LIST_LIMIT_MAX, default SRV_LIST_LIMIT_DEFAULT. */
int srv_query_limit(const srv_query *q, size_t *limit, srv_reply *reply);
/* 405 with Allow unless the method is one of allowed (SRV_M_* bits; HEAD counts as GET).
 * Returns 1 if allowed. */
enum { SRV_M_GET = 1, SRV_M_POST = 2 };
int srv_method_ok(const srv_request *req, unsigned allowed, srv_reply *reply);
/* limit and cursor (a next_cursor of an earlier page of an id-ordered list; 0 = the start). */
int srv_query_id_page(const srv_query *q, size_t *limit, int64_t *cursor, srv_reply *reply);
/* A positive decimal integer of at most 18 digits: 1 and *out, else 0. */
int srv_parse_id(const char *s, size_t len, int64_t *out);
/* What every POST of a body checks first: no query parameters, Content-Type application/json
 * (415 naming what, "scene" or "study"), the daemon not stopping (503). */
int srv_submit_check(const srv_request *req, const char *what, srv_reply *reply);
/* Content type application/json, parameters allowed (charset). */
int srv_is_json_type(const char *ct);

/* The dashboard (dashboard.c): GET /, /dashboard.js, /dashboard.css and /favicon.svg, compiled in.
 * srv_dashboard_path: 1 if path is one of them (they need no token). */
int srv_dashboard_path(const char *path);
void srv_api_dashboard(const srv_request *req, srv_reply *reply);

/* ---------------------------------------------------------------------------------------------
 * Campaign kinds. A campaign (study, chain, sweep, fit) is a set of member jobs with a state,
 * progress and cancel. Each kind is one file (studies.c, chains.c, sweeps.c, fits.c) that fills
 * one srv_campaign_kind and uses the helpers of campaign.c; kinds.c holds the table of kinds and
 * is the only file that names them: the router (srv_campaign_dispatch, called by api.c) and the
 * job-end hook (srv_campaigns_job_ended, the pool's on_job_end) reach a kind only through it.
 * A new kind is a new file and its row in that table.
 * ------------------------------------------------------------------------------------------- */
/* GET /v1/NAME?limit=&cursor=: list(st, after, limit, arr, &n, err) appends up to limit
 * summaries to arr; the reply is the page {NAME: [...], next_cursor}. */
typedef store_status (*srv_campaign_list_fn)(store *st, int64_t after, size_t limit, json_t *arr,
                                             size_t *n, store_error *err);

typedef struct {
    const char *name;         /* "chains": the collection /v1/NAME and its list page's member */
    const char *what;         /* "chain": one of them, in messages ("chain id must be ...") */
    const char *const *files; /* FILE of GET /v1/NAME/{id}/FILE, NULL-terminated; NULL: none */
    /* POST /v1/NAME (the body unread: srv_campaign_body). */
    void (*submit)(const srv_request *req, srv_reply *reply);
    srv_campaign_list_fn list; /* GET /v1/NAME */
    /* GET /v1/NAME/{id} (file NULL) or /v1/NAME/{id}/FILE (file one of files), no query
     * parameters allowed: the handler checks them (srv_query_parse with srv_no_args). */
    void (*get)(const srv_request *req, srv_reply *reply, int64_t id, const char *file);
    /* POST /v1/NAME/{id}:cancel (srv_campaign_cancel for a kind of the campaigns table). */
    void (*cancel)(const srv_request *req, srv_reply *reply, int64_t id);
    /* After a job ended, on the caller's store connection, and at start-up: move on every open
     * campaign of the kind that waits for one (submit a chain's next step, a fit's next round).
     * user is the srv_config (its queue_max). NULL: the kind's runs are all submitted with it. */
    void (*job_ended)(void *user, srv_pool *pool, store *st);
} srv_campaign_kind;

/* The router's part (kinds.c): if req->path is /v1/NAME or /v1/NAME/... of a kind, answer it
 * and return 1 (the id and the method checked: POST for {id}:cancel, GET otherwise; 404 for a
 * FILE the kind does not have); else 0 with reply untouched. */
int srv_campaign_dispatch(const srv_request *req, srv_reply *reply);
/* The pool's on_job_end, and at start-up: every kind's job_ended, in the table's order. user is
 * the srv_config. */
void srv_campaigns_job_ended(void *user, srv_pool *pool, store *st);

/* What the kinds share (campaign.c). */
/* A member run as JSON: label, key, job_id (null: answered from the cache), state, error_code,
 * result_status, result (link, null without a result). New reference or NULL. */
json_t *srv_campaign_run_json(const store_study_run *r);
/* After a store cancel: tell the workers running the members whose cancel was requested.
 * Returns 202 when one was told (they stop within a second), else 200. */
unsigned srv_campaign_stop_running(srv_ctx *ctx, const store_study_run *runs, size_t n);
/* The body of a campaign POST as JSON (srv_submit_check first, what naming the body for a 415):
 * a new reference, or NULL with reply filled (400 body, 415, 503). */
json_t *srv_campaign_body(const srv_request *req, const char *what, srv_reply *reply);
/* POST /v1/KIND/{id}:cancel for a campaign of kind (store_campaign_cancel; running members
 * told to stop): 200 or 202 with summary(c), 404, 409 once it has ended. */
void srv_campaign_cancel(const srv_request *req, srv_reply *reply, store_campaign_kind kind,
                         int64_t id, json_t *(*summary)(const store_campaign *c));

typedef struct srv_http srv_http;
/* Bind and start serving. Returns 0 and the bound port, or -1 with errbuf. */
int srv_http_start(srv_ctx *ctx, srv_http **out, unsigned *bound_port, char *errbuf, size_t errcap);
/* Stop accepting, finish in-flight requests, free. Accepts NULL. */
void srv_http_stop(srv_http *http);


/* ---------------------------------------------------------------------------------------------
 * Plots (plots.c): the SVG pictures of stored results, drawn by src/render. Reentrant.
 * ------------------------------------------------------------------------------------------- */
typedef enum {
    SRV_PLOT_OK = 0,  /* *svg is malloc'ed SVG text (caller frees) */
    SRV_PLOT_UNKNOWN, /* no plot of that name */
    SRV_PLOT_NO_DATA, /* the result has no samples this plot can use */
    SRV_PLOT_FAILED   /* out of memory, or the stored row does not decode */
} srv_plot_status;

/* ---------------------------------------------------------------------------------------------
 * Large replies (stream.c): waveform bodies streamed in chunks, and the budget of large replies
 * in progress (half the HTTP threads, at least one).
 * ------------------------------------------------------------------------------------------- */
#define SRV_STREAM_CHUNK (64 * 1024)
#define SRV_LARGE_BYTES (1024 * 1024) /* a stored waveform this big makes a large reply */

size_t srv_large_budget(const srv_config *cfg);
/* For a row (read with its waveform) of SRV_LARGE_BYTES or more, take a token of the budget:
 * 0 (also for a small row, which needs none), or -1 with reply set to 503 (Retry-After 1).
 * release gives back what acquire took for the same row. */
int srv_large_acquire(srv_ctx *ctx, const store_result *row, srv_reply *reply);
/* Before a row is loaded: -1 with the same 503 in reply when a waveform of bytes would be large
 * and the budget is spent now, so that the refusal costs no blob read; else 0 (the token is
 * still taken by srv_large_acquire once the row is in). */
int srv_large_full(srv_ctx *ctx, size_t bytes, srv_reply *reply);
void srv_large_release(srv_ctx *ctx, const store_result *row);
/* Answer with the waveform of row (read with it; taken and released here) as the JSON samples
 * object or (csv) the waveform CSV table, streamed; the caller's token (srv_large_acquire on
 * row) is released when the stream ends, or here on failure (reply then holds the error). */
void srv_reply_waveform(srv_ctx *ctx, store_result *row, int csv, srv_reply *reply);
/* A stored row that does not decode: 500 naming the result and the field. */
void srv_reply_stored_error(srv_reply *reply, const char *key, const arch_error *err);

/* Draw plot name ("waveform", "track", "limit_cycle", "kymograph") of a stored row read with
 * its waveform. */
srv_plot_status srv_plot_render(const store_result *row, const char *name, char **svg,
                                size_t *svg_len);
/* The plot names, comma-separated, for messages. */
const char *srv_plot_names(void);

#endif /* SRV_H */
