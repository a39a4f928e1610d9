/*
 * store.h — the result cache and the job queue of archsim, in one SQLite database.
 *
 * What it does
 *   The store is the only module that speaks SQL. It keeps these tables (docs/store.md has the
 *   schema and the blob formats):
 *     results  one row per cache key (64 hex chars, made by codec_cache_key): the canonical scene
 *              text, model version, initial-condition lineage, how the run ended, metrics and
 *              cost (JSON text), the sampled waveform (a blob, format named in the row) and the
 *              creation time;
 *     jobs     the persistent queue: id, key, the scene to run, state (QUEUED RUNNING COMPLETE
 *              NUMERICAL_ERROR SYSTEM_ERROR CANCELED), progress (JSON text), created / started /
 *              finished times and an error code, message and field;
 *     studies      one row per study key (an accuracy study, src/study): the canonical study
 *     study_runs   text, a cancel flag, and once every run has ended its final state and its
 *                  outputs (report JSON, accuracy.csv, orders.csv, the work-precision SVG); one
 *                  study_runs row per run: its cache key, label and the job that computes it;
 *     chains       one row per chain key (a path of continuation steps, POST /v1/chains): the
 *     chain_steps  canonical chain text, its number of steps and a cancel flag; one chain_steps
 *                  row per step submitted so far (a step's key needs the previous step's result),
 *                  with its cache key, label and job.
 *   The schema is versioned with PRAGMA user_version and migrated forward inside store_open; a
 *   database newer than this code is refused (STORE_ESCHEMA), never rewritten.
 *
 * Durability
 *   WAL journal, synchronous=FULL: once a call that changes jobs returns STORE_OK the change
 *   survives a crash of the process (kill -9) and of the machine. Every change of more than one
 *   row runs inside one BEGIN IMMEDIATE transaction, so a job never appears COMPLETE without its
 *   result, and a submit never creates two active jobs for one key (a partial unique index backs
 *   this up). SQLite is never to be opened over a network file system (WAL needs shared memory).
 *
 * Threads
 *   A store handle is ONE SQLite connection with its prepared statements; it is NOT thread-safe.
 *   Each thread opens its own handle (store_open) — the recommended and only supported way;
 *   handles to one file in one process or several processes may be used at once, SQLite's file
 *   locks and busy_timeout serialise the writers. The connection is opened with
 *   SQLITE_OPEN_NOMUTEX (no connection mutex: the handle is never shared).
 *
 * Errors
 *   Every function returns a store_status and, when err is non-NULL, fills it: the SQLite result
 *   code (sqlite_rc) and sqlite3_errmsg copied at once into message. Nothing aborts or prints.
 *
 * Ownership
 *   Strings passed in are borrowed for the duration of the call. Records handed out
 *   (store_job, store_result, store_study) own their strings; release them with store_job_fini
 *   / store_result_fini / store_study_fini (each accepts zeroed records and may be called
 *   twice).
 *
 * Time
 *   Timestamps are milliseconds since the Unix epoch (UTC), 0 meaning "not yet".
 */
#ifndef STORE_H
#define STORE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Schema version this code writes (PRAGMA user_version after store_open). */
#define STORE_SCHEMA_VERSION 7

/* Format tag of the waveform blob written by this code (docs/store.md). */
#define STORE_WAVEFORM_JSON "samples-json/1"

#define STORE_STATUS_TABLE(X)                                                                      \
    X(STORE_OK, "ok", "success")                                                                   \
    X(STORE_ENOTFOUND, "not_found", "no such row")                                                 \
    X(STORE_ECONFLICT, "conflict", "the row is not in a state that allows this")                   \
    X(STORE_EFULL, "queue_full", "the job queue is full")                                          \
    X(STORE_EINVAL, "invalid", "invalid argument")                                                 \
    X(STORE_ENOMEM, "nomem", "out of memory")                                                      \
    X(STORE_EBUSY, "busy", "database busy or locked past the busy timeout")                        \
    X(STORE_ESCHEMA, "schema", "database schema is newer than this program or not an archsim db")  \
    X(STORE_ESQL, "sql", "SQLite error")                                                           \
    X(STORE_EIO, "io", "cannot open or lock the database file")

typedef enum {
#define STORE_X_ENUM(name, slug, msg) name,
    STORE_STATUS_TABLE(STORE_X_ENUM)
#undef STORE_X_ENUM
        STORE_STATUS_COUNT
} store_status;

const char *store_strerror(store_status code);    /* fixed message, never NULL */
const char *store_status_name(store_status code); /* stable slug, never NULL */

typedef struct {
    store_status code;
    int sqlite_rc;     /* extended SQLite result code, 0 if none */
    char message[256]; /* sqlite3_errmsg or our own detail; one line */
} store_error;

/* Job states after GA4GH TES. The numeric values are not stored (the column holds the name). */
#define STORE_JOB_STATE_TABLE(X)                                                                   \
    X(STORE_JOB_QUEUED, "QUEUED")                                                                  \
    X(STORE_JOB_RUNNING, "RUNNING")                                                                \
    X(STORE_JOB_COMPLETE, "COMPLETE")                                                              \
    X(STORE_JOB_NUMERICAL_ERROR, "NUMERICAL_ERROR")                                                \
    X(STORE_JOB_SYSTEM_ERROR, "SYSTEM_ERROR")                                                      \
    X(STORE_JOB_CANCELED, "CANCELED")

typedef enum {
#define STORE_X_STATE(name, text) name,
    STORE_JOB_STATE_TABLE(STORE_X_STATE)
#undef STORE_X_STATE
        STORE_JOB_STATE_COUNT
} store_job_state;

const char *store_job_state_name(store_job_state s); /* "QUEUED", ...; "UNKNOWN" if out of range */
/* Parse a state name (exact, upper case). Returns 0 and sets *out, or -1 if unknown. */
int store_job_state_parse(const char *text, store_job_state *out);
/* 1 for COMPLETE, NUMERICAL_ERROR, SYSTEM_ERROR, CANCELED. */
int store_job_state_is_terminal(store_job_state s);

typedef struct {
    int64_t id;
    char key[65];
    store_job_state state;
    char *scene; /* canonical scene text to run */
    char *lineage;
    char *progress;       /* JSON text or NULL */
    int cancel_requested; /* a cancel arrived while RUNNING */
    int attempts;         /* times the job was claimed (restarts count) */
    int64_t created, started, finished;
    char *error_code; /* stable slug or NULL */
    char *error_message;
    char *error_field;
} store_job;

void store_job_fini(store_job *job);

/* One cached result. On insert every pointer may be NULL except scene, lineage, status and
 * waveform_format; on read, waveform is filled only when asked for. */
typedef struct {
    char key[65];
    char *scene; /* canonical scene text */
    int model_version;
    char *lineage;
    char *status;              /* arch_status_name of how the run ended ("ok", "cvode", ...) */
    char *error;               /* JSON error object text or NULL */
    double S, rho, M, kappa_c; /* copied from the scene for queries (dimensionless) */
    char *metrics;             /* JSON text or NULL */
    char *cost;                /* JSON text or NULL */
    char *waveform_format;     /* STORE_WAVEFORM_JSON */
    unsigned char *waveform;
    size_t waveform_len;
    double t_final;    /* simulated time reached (tau_d) */
    char *final_state; /* JSON array of the last state (continuation), or NULL */
    char *extra;       /* JSON object of the result's other top-level members, or NULL */
    int64_t created;
} store_result;

void store_result_fini(store_result *res);

/* ---------------------------------------------------------------------------------------------
 * Lifecycle.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    const char *path;    /* database file; created if absent unless read_only */
    int read_only;       /* open SQLITE_OPEN_READONLY; no migration (ESCHEMA if not current) */
    int busy_timeout_ms; /* wait this long for a lock; 0 = 5000 */
} store_config;

typedef struct store store;

/* Open (creating and migrating as needed). On failure *out is NULL and err says why. */
store_status store_open(const store_config *cfg, store **out, store_error *err);
/* Finalise every statement and close the connection. Accepts NULL. */
void store_close(store *st);

/* ---------------------------------------------------------------------------------------------
 * Jobs.
 * ------------------------------------------------------------------------------------------- */
typedef enum {
    STORE_SUBMIT_CREATED = 0, /* a new QUEUED job; *job is it */
    STORE_SUBMIT_DUPLICATE,   /* a QUEUED or RUNNING job with this key existed; *job is it */
    STORE_SUBMIT_CACHED       /* results holds this key with status "ok" and the current model
                                 version (rows of other versions never answer); *job untouched */
} store_submit_outcome;

/* In one transaction: a cache hit, or the active job with this key, or a new QUEUED job.
 * queue_max > 0 bounds the number of QUEUED jobs: a new job beyond it is STORE_EFULL (a cache
 * hit or a duplicate is still answered). job is filled (caller finis it) except for a cache hit. */
store_status store_job_submit(store *st, const char *key, const char *scene, const char *lineage,
                              size_t queue_max, store_submit_outcome *outcome, store_job *job,
                              store_error *err);

/* Claim the oldest QUEUED job: state RUNNING, started = now, attempts + 1, atomically (two
 * claimers never get one job). STORE_ENOTFOUND when the queue is empty. */
store_status store_job_claim(store *st, store_job *job, store_error *err);

/* At start-up: every RUNNING job (its process died under it) back to QUEUED, progress and cancel
 * flag kept. A job whose cancel was requested becomes CANCELED instead, and a job already
 * claimed max_attempts times (0 = no limit) ends SYSTEM_ERROR with error code "attempts" and a
 * message naming the count, so a job that kills its process is not retried forever.
 * *n_requeued and *n_failed (each may be NULL) count the requeued and the failed jobs. */
store_status store_job_requeue_running(store *st, int max_attempts, size_t *n_requeued,
                                       size_t *n_failed, store_error *err);
/* The same for every RUNNING job but keep[0..n_keep): jobs whose run is still alive elsewhere
 * (archsimd --executor slurm adopts its Slurm tasks that outlived the daemon). */
store_status store_job_requeue_running_except(store *st, int max_attempts, const int64_t *keep,
                                              size_t n_keep, size_t *n_requeued, size_t *n_failed,
                                              store_error *err);

/* Cancel: QUEUED → CANCELED at once; RUNNING → cancel_requested = 1 (the worker ends it);
 * terminal → STORE_ECONFLICT. *job (may be NULL) receives the row after the change. */
store_status store_job_cancel(store *st, int64_t id, store_job *job, store_error *err);

/* Record progress of a RUNNING job (progress_json borrowed). *cancel_requested (may be NULL)
 * reports the cancel flag; STORE_ENOTFOUND if the job is not RUNNING. */
store_status store_job_progress(store *st, int64_t id, const char *progress_json,
                                int *cancel_requested, store_error *err);

/* Finish a RUNNING job in one transaction: store res (may be NULL; an existing row with the
 * same key is replaced only if it is not status "ok") and set the terminal state, finished =
 * now and the error triple (each may be NULL). state QUEUED puts the job back in the queue
 * (shutdown); RUNNING is STORE_EINVAL. STORE_ENOTFOUND if the job is not RUNNING. */
store_status store_job_finish(store *st, int64_t id, store_job_state state, const store_result *res,
                              const char *error_code, const char *error_message,
                              const char *error_field, store_error *err);

store_status store_job_get(store *st, int64_t id, store_job *job, store_error *err);

/* Jobs with id > after_id (0 = from the start), optionally only one state (filter_state < 0 =
 * all), ascending id, at most limit (>= 1). fn is called once per job (borrowed record, valid
 * during the call); a non-zero return stops the walk. *n_seen (may be NULL) counts calls. */
typedef int (*store_job_fn)(void *user, const store_job *job);
store_status store_job_list(store *st, int filter_state, int64_t after_id, size_t limit,
                            store_job_fn fn, void *user, size_t *n_seen, store_error *err);

/* ---------------------------------------------------------------------------------------------
 * Results.
 * ------------------------------------------------------------------------------------------- */
/* Insert or replace per the rule of store_job_finish (keep an "ok" row). */
store_status store_result_put(store *st, const store_result *res, store_error *err);

/* Fetch by key; waveform only if with_waveform. STORE_ENOTFOUND if absent. */
store_status store_result_get(store *st, const char *key, int with_waveform, store_result *res,
                              store_error *err);
/* The size in bytes of the waveform blob stored under key (0 without one), read without the
 * blob: what a reply will cost before it is loaded. STORE_ENOTFOUND when there is no row. */
store_status store_result_waveform_bytes(store *st, const char *key, size_t *bytes,
                                         store_error *err);

/* Query the cache: each has_* selects an exact match on that parameter; keys > after_key ("" =
 * from the start) ascending, at most limit. The waveform is never filled here. */
typedef struct {
    int has_S, has_rho, has_M, has_kappa_c;
    double S, rho, M, kappa_c;
    const char *after_key;
    size_t limit;
    int with_waveform; /* for export */
} store_result_query;

typedef int (*store_result_fn)(void *user, const store_result *res);
store_status store_result_list(store *st, const store_result_query *q, store_result_fn fn,
                               void *user, size_t *n_seen, store_error *err);

/* ---------------------------------------------------------------------------------------------
 * Studies: a set of runs submitted, followed and canceled together.
 *
 * A run's state: COMPLETE when results holds an "ok" row with its key; otherwise the state of
 * its job; SYSTEM_ERROR when it has neither. A study's state, until it is finalised: QUEUED
 * while every run is QUEUED; RUNNING while some run is QUEUED or RUNNING and some run has
 * started or ended; then CANCELED if its cancel was requested, else SYSTEM_ERROR if a run is
 * SYSTEM_ERROR or CANCELED, else NUMERICAL_ERROR if a run is, else COMPLETE. Finalising stores
 * that terminal state with the study's outputs; it then no longer changes (until a reopen).
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    const char *key;     /* the run's cache key */
    const char *scene;   /* canonical scene text to run */
    const char *lineage; /* as for store_job_submit */
    const char *label;   /* "reference", "Q=60", ... */
} store_study_run_in;

typedef struct {
    char key[65];
    char *label;
    int64_t job_id;        /* 0: no job (the result was cached when the run was submitted) */
    store_job_state state; /* the run's state (rule above) */
    int cancel_requested;  /* its job's cancel flag */
    char *error_code;      /* its job's error code, NULL if none */
    char *result_status;   /* status of the results row with this key, NULL if there is none */
    int64_t finished;      /* its job's finished time, 0 if none */
} store_study_run;

typedef struct {
    int64_t id;
    char key[65];
    char *spec;            /* canonical study text */
    store_job_state state; /* derived, or final once finalised */
    int finalised;
    int cancel_requested;
    int64_t created, finished; /* finished: the last run's end, 0 while the study is open */
    size_t n_runs, n_done;     /* runs, and runs in a terminal state */
    store_study_run *runs;     /* n_runs, in submission order */
    /* Outputs, filled only when asked for and finalised (else NULL): */
    char *report;              /* JSON text */
    char *accuracy_csv, *orders_csv, *work_precision_svg;
} store_study;

void store_study_fini(store_study *s); /* accepts zeroed records, may be called twice */

typedef enum {
    STORE_STUDY_CREATED = 0, /* a new study; its runs were submitted */
    STORE_STUDY_EXISTING,    /* the study exists and is open or COMPLETE; nothing changed */
    STORE_STUDY_REOPENED     /* it had ended otherwise than COMPLETE: its cancel flag and outputs
                                were cleared and every run not COMPLETE submitted again */
} store_study_outcome;

/* In one transaction: find the study with key, or create it (spec, and runs[0..n) each
 * submitted as by store_job_submit: a cache hit needs no job, an active job with the run's key
 * is shared, else a new QUEUED job); reopen it as above when it ended otherwise than COMPLETE.
 * queue_max > 0 bounds the QUEUED jobs after the submit: a study whose new jobs would pass it
 * is STORE_EFULL and nothing is written. A reopen needs the same n runs in the same order
 * (the same key plans the same runs), else STORE_EINVAL. *n_new (may be NULL) counts the jobs
 * created. *study is filled (caller finis it), without outputs. */
store_status store_study_submit(store *st, const char *key, const char *spec,
                                const store_study_run_in *runs, size_t n, size_t queue_max,
                                store_study_outcome *outcome, store_study *study, size_t *n_new,
                                store_error *err);

/* The study with this id (outputs too when with_outputs). STORE_ENOTFOUND if absent. */
store_status store_study_get(store *st, int64_t id, int with_outputs, store_study *study,
                             store_error *err);

/* Studies with id > after_id, ascending, at most limit (1..1000, else STORE_EINVAL), without
 * outputs, in one read snapshot. fn as for store_job_list (borrowed record; non-zero stops the walk). */
typedef int (*store_study_fn)(void *user, const store_study *study);
store_status store_study_list(store *st, int64_t after_id, size_t limit, store_study_fn fn,
                              void *user, size_t *n_seen, store_error *err);

/* Cancel an open study in one transaction: its cancel flag is set, and each of its runs' jobs
 * that no other open study shares is canceled as by store_job_cancel (QUEUED → CANCELED,
 * RUNNING → cancel_requested; the caller tells the worker). A study already in a terminal state
 * is STORE_ECONFLICT. *study (may be NULL) receives it after the change. */
store_status store_study_cancel(store *st, int64_t id, store_study *study, store_error *err);

/* Store the outputs of a study whose every run has ended, with its final state, in one
 * transaction. state must be the study's derived state at that moment and terminal, and the
 * study not yet finalised: otherwise STORE_ECONFLICT (it changed meanwhile; read it again).
 * Text arguments are borrowed; any may be NULL. */
store_status store_study_finalise(store *st, int64_t id, store_job_state state, const char *report,
                                  const char *accuracy_csv, const char *orders_csv,
                                  const char *work_precision_svg, store_error *err);

/* ---------------------------------------------------------------------------------------------
 * Chains: an ordered list of steps, each a continuation of the previous step's result, so a
 * step can be submitted only once the step before it is COMPLETE. The store keeps the steps
 * submitted so far (each a run as in a study: a cache hit, a shared job or a new one); the
 * caller (the daemon) builds and submits the next step. A step's state follows the study-run
 * rule. A chain's state: QUEUED while its only step is QUEUED; CANCELED once its cancel was
 * requested and no step is active, or when a step was canceled; SYSTEM_ERROR or NUMERICAL_ERROR
 * when a step ended so (failed_step says which; the chain stops there); COMPLETE when all
 * n_steps are; else RUNNING (a step active, or the next one not yet submitted).
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    int64_t id;
    char key[65];
    char *spec;            /* canonical chain text */
    size_t n_steps;        /* steps planned */
    int cancel_requested;
    int64_t created, finished; /* finished: the end of the last step run, 0 while open */
    store_job_state state; /* derived (rule above) */
    size_t n_done;         /* leading steps COMPLETE */
    long failed_step;      /* index of the step the chain stopped at, -1 if none */
    size_t n_runs;         /* steps submitted so far (<= n_steps) */
    store_study_run *runs; /* [n_runs] in order; label = the step's overrides */
} store_chain;

void store_chain_fini(store_chain *c); /* accepts zeroed records, may be called twice */

/* In one transaction: find the chain with key, or create it (no steps yet: the caller submits
 * step 0 with store_chain_step_submit). A chain that ended CANCELED or SYSTEM_ERROR, or whose
 * failed step's result ended on its wall budget (not deterministic), is reopened:
 * its cancel flag cleared and its steps from the failed one on dropped (they are submitted
 * again). outcome: STORE_STUDY_CREATED, _EXISTING or _REOPENED. *chain is filled (caller finis). */
store_status store_chain_submit(store *st, const char *key, const char *spec, size_t n_steps,
                                store_study_outcome *outcome, store_chain *chain,
                                store_error *err);

/* In one transaction: submit step idx of chain id (as store_job_submit) and record it. idx must
 * be the number of steps submitted so far, the step before it COMPLETE and the chain not
 * canceled: otherwise STORE_ECONFLICT (another thread advanced it, or it stopped; read it
 * again). STORE_EFULL when a new job would pass queue_max. *new_job (may be NULL) is 1 when a
 * new job was queued. */
store_status store_chain_step_submit(store *st, int64_t id, size_t idx, const char *key,
                                     const char *scene, const char *lineage, const char *label,
                                     size_t queue_max, int *new_job, store_error *err);

store_status store_chain_get(store *st, int64_t id, store_chain *chain, store_error *err);

/* Chains with id > after_id, ascending, at most limit (1..1000), in one read snapshot. */
typedef int (*store_chain_fn)(void *user, const store_chain *chain);
store_status store_chain_list(store *st, int64_t after_id, size_t limit, store_chain_fn fn,
                              void *user, size_t *n_seen, store_error *err);

/* The ids of chains that may need their next step submitted (not canceled, fewer steps
 * submitted than planned), ascending, at most cap. */
store_status store_chain_open_ids(store *st, int64_t *ids, size_t cap, size_t *n,
                                  store_error *err);

/* Cancel an open chain: its flag set, and its active step's job canceled as by store_job_cancel
 * unless another open chain or study shares it. A chain in a terminal state is STORE_ECONFLICT.
 * *chain (may be NULL) receives it after the change. */
store_status store_chain_cancel(store *st, int64_t id, store_chain *chain, store_error *err);

/* ---------------------------------------------------------------------------------------------
 * Campaigns: a set of member runs of one kind (sweeps: POST /v1/sweeps) submitted in one
 * transaction, followed and canceled together (docs/architecture.md, "Layers"). A run is as in a
 * study (a cache hit without a job, a shared active job, or a new one) and its state follows the
 * study-run rule; the campaign's state follows the study rule (never finalised: always derived
 * from its runs). Progress counts the runs by state; n_cached counts the COMPLETE ones answered
 * from the cache when they were submitted (no job). The store keeps campaigns in the tables
 * campaigns (one row per kind and key) and campaign_runs (docs/store.md).
 * ------------------------------------------------------------------------------------------- */
typedef enum {
    STORE_CAMPAIGN_SWEEP = 0, /* "sweep": every run submitted with the campaign */
    STORE_CAMPAIGN_FIT,       /* "fit": planned, runs added round by round (below) */
    STORE_CAMPAIGN_KIND_COUNT
} store_campaign_kind;

const char *store_campaign_kind_name(store_campaign_kind kind);

typedef struct {
    int64_t id;
    store_campaign_kind kind;
    char key[65];
    char *spec;            /* the canonical campaign text the caller stored */
    int cancel_requested;
    int64_t created, finished; /* finished: the last run's end, 0 while open */
    store_job_state state;     /* derived (rule above) */
    size_t n_runs;
    size_t n_queued, n_running; /* runs QUEUED, RUNNING */
    size_t n_complete;          /* runs COMPLETE (cached ones included) */
    size_t n_failed;            /* runs ended otherwise: NUMERICAL_ERROR, SYSTEM_ERROR, CANCELED */
    size_t n_cached;            /* COMPLETE runs that needed no job */
    store_study_run *runs;      /* [n_runs] in submission order */
    /* Planned kinds (fits) only: */
    int64_t revision;           /* bumped by every store_campaign_advance */
    int finalised;              /* the driver ended it: state is the final state */
    char *plan;                 /* the driver's plan text (store_campaign_get_plan), else NULL */
} store_campaign;

void store_campaign_fini(store_campaign *c); /* accepts zeroed records, may be called twice */

/* In one transaction: find the campaign of kind with key, or create it (spec, and runs[0..n),
 * n >= 1, each submitted as by store_job_submit); one that ended otherwise than COMPLETE is
 * reopened (its cancel flag cleared, every run not COMPLETE submitted again; the same n runs in
 * the same order are needed, else STORE_EINVAL). outcome: STORE_STUDY_CREATED, _EXISTING (open
 * or COMPLETE: nothing changed) or _REOPENED. queue_max > 0 bounds the QUEUED jobs after the
 * submit: a campaign whose new jobs would pass it is STORE_EFULL and nothing is written — all
 * of its jobs or none. *n_new (may be NULL) counts the jobs created, and on STORE_EFULL the new
 * jobs the campaign needed. *campaign is filled (caller finis it). */
store_status store_campaign_submit(store *st, store_campaign_kind kind, const char *key,
                                   const char *spec, const store_study_run_in *runs, size_t n,
                                   size_t queue_max, store_study_outcome *outcome,
                                   store_campaign *campaign, size_t *n_new, store_error *err);

/* The campaign of kind with this id (one of another kind is STORE_ENOTFOUND). */
store_status store_campaign_get(store *st, store_campaign_kind kind, int64_t id,
                                store_campaign *campaign, store_error *err);

/* Campaigns of kind with id > after_id, ascending, at most limit (1..1000), in one read
 * snapshot; fn as for store_study_list. The records carry no spec (NULL) and no plan. */
typedef int (*store_campaign_fn)(void *user, const store_campaign *campaign);
store_status store_campaign_list(store *st, store_campaign_kind kind, int64_t after_id,
                                 size_t limit, store_campaign_fn fn, void *user, size_t *n_seen,
                                 store_error *err);

/* Planned campaigns (STORE_CAMPAIGN_FIT): the runs are not known in advance — the caller's
 * driver plans each round from the results of the one before — so the campaign is created with
 * no runs and a plan text (the driver's own state), and each change of the driver is one
 * store_campaign_advance transaction: the plan rewritten, the round's runs added (submitted as
 * store_job_submit does, all of its new jobs under queue_max or none: STORE_EFULL, nothing
 * written), optionally the final state set. The write names the revision it was planned from:
 * a campaign advanced meanwhile by another thread, canceled or finalised is STORE_ECONFLICT and
 * nothing is written, so two drivers racing on one campaign advance it once. State of a planned
 * campaign: its final state once finalised (finished: when); canceled, by the study rule (so
 * CANCELED once its active runs ended); else QUEUED while it has no run or every run is QUEUED,
 * RUNNING otherwise (also between rounds, all runs ended). store_campaign_submit refuses a
 * planned kind (STORE_EINVAL); get, list and cancel are as for any kind. */
store_status store_campaign_create(store *st, store_campaign_kind kind, const char *key,
                                   const char *spec, const char *plan, store_campaign *campaign,
                                   store_error *err);
/* final_state: a terminal store_job_state, or -1 to leave the campaign open. */
store_status store_campaign_advance(store *st, store_campaign_kind kind, int64_t id,
                                    int64_t revision, const char *plan,
                                    const store_study_run_in *runs, size_t n, int final_state,
                                    size_t queue_max, size_t *n_new, store_error *err);
/* store_campaign_get with the plan text read too. */
store_status store_campaign_get_plan(store *st, store_campaign_kind kind, int64_t id,
                                     store_campaign *campaign, store_error *err);
/* Up to cap ids of open campaigns of a planned kind (not finalised, not canceled), ascending;
 * with ready only those none of whose runs has a QUEUED or RUNNING job (the driver's turn). */
store_status store_campaign_open_ids(store *st, store_campaign_kind kind, int ready,
                                     int64_t *ids, size_t cap, size_t *n, store_error *err);

/* Cancel an open campaign in one transaction: its flag set, and each of its runs' QUEUED or
 * RUNNING jobs canceled as by store_job_cancel unless another open study, chain or campaign
 * shares it (the caller tells the workers of RUNNING ones flagged). One in a terminal state is
 * STORE_ECONFLICT. *campaign (may be NULL) receives it after the change. */
store_status store_campaign_cancel(store *st, store_campaign_kind kind, int64_t id,
                                   store_campaign *campaign, store_error *err);

/* ---------------------------------------------------------------------------------------------
 * Maintenance (archsim db ...).
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    size_t jobs[STORE_JOB_STATE_COUNT]; /* jobs by state */
    size_t results;                     /* rows in results */
    size_t results_ok;                  /* of which status "ok" */
    uint64_t waveform_bytes;            /* sum of waveform blob sizes */
    uint64_t file_bytes;                /* page_count * page_size */
    int schema_version;
} store_stats;

store_status store_get_stats(store *st, store_stats *stats, store_error *err);

/* Number of QUEUED jobs only (cheap: an index range count), for health checks. */
store_status store_queue_length(store *st, size_t *n, store_error *err);

typedef struct {
    size_t inserted; /* keys new to this database */
    size_t replaced; /* keys whose non-"ok" row was replaced by an "ok" one */
    size_t kept;     /* keys already here and kept */
} store_merge_stats;

/* Fold the results of another archsim database (path) into this one in one transaction:
 * a key is never duplicated; on conflict the row here is kept unless it is not "ok" and the
 * other one is. Jobs and studies are not merged (the queue is local to each database). The
 * other file (path taken as a file name: '?', '#', '%' are part of it) is opened read-only; it
 * must have this schema version (else STORE_ESCHEMA). Every row of the other file is decoded
 * through the codec first (store_result_check, store_codec.h: among the rest, its key is
 * re-derived from its own scene, model version and lineage, whatever the version): if any fails,
 * nothing is merged and the result is STORE_EINVAL with a message naming the first bad row's key
 * and field and the number of bad rows. Rows of other model versions are kept for the record
 * and never answer a submit (docs/store.md). */
store_status store_merge(store *st, const char *other_path, store_merge_stats *ms,
                         store_error *err);

/* Checkpoint the WAL and VACUUM the file. */
store_status store_vacuum(store *st, store_error *err);

/* PRAGMA integrity_check: STORE_OK if "ok", else STORE_ESQL with the first message. */
store_status store_check(store *st, store_error *err);

/* Milliseconds since the epoch (the clock the store stamps rows with). */
int64_t store_now_ms(void);

/* ---------------------------------------------------------------------------------------------
 * Ownership of a database by one long-running process (archsimd).
 *
 * store_owner_lock takes an exclusive, non-blocking flock(2) on the database file itself
 * (creating an empty file if there is none, which SQLite then initialises), so that a second
 * daemon on the same file — by any path to it — is refused instead of requeueing the first
 * one's running jobs. The lock is independent of SQLite's own locks: other processes (archsim
 * db, readers) open the file as usual. It is released when *fd is closed by store_owner_unlock
 * or when the process dies (kill -9 included). *fd must stay open until every store handle of
 * the process on that file is closed (closing another descriptor of the file would drop
 * SQLite's POSIX locks). STORE_EBUSY when another process holds it; STORE_EIO when the file
 * cannot be opened. Not for network file systems (nor is SQLite's WAL mode).
 * ------------------------------------------------------------------------------------------- */
store_status store_owner_lock(const char *path, int *fd, store_error *err);
void store_owner_unlock(int fd); /* accepts -1 */

#ifdef __cplusplus
}
#endif
#endif /* STORE_H */
