/*
 * store_int.h — what the store's files share and nobody outside src/store includes: the handle,
 * the statements every handle prepares once, the error helpers and the row loop.
 *
 * Files (each one concern; the contract of every public function is in store.h):
 *   store_core.c     vocabulary (status and state names), errors, the row loop, transactions
 *   store_open.c     the schema and its migrations, store_open / store_close, the owner lock
 *   store_jobs.c     the job queue: submit, claim, requeue, cancel, progress, finish, list
 *   store_results.c  the result cache: put, get, list
 *   store_runs.c     what studies, chains and campaigns share: their member runs (submit, read,
 *                    the state rule and counts, cancel sparing a shared job), the paged list
 *   store_studies.c  studies (POST /v1/studies)
 *   store_chains.c   chains of continuation steps (POST /v1/chains)
 *   store_campaigns.c campaigns of a kind: sweeps (POST /v1/sweeps)
 *   store_maint.c    stats, queue length, merge, vacuum, integrity check (`archsim db`)
 *
 * Threads: like the handle, nothing here is thread-safe; every function works on one handle
 * from one thread. Errors: the helpers that take a store_error fill it as store.h says and
 * return the store code; the ones returning an int return an SQLite rc for the caller to map.
 */
#ifndef STORE_INT_H
#define STORE_INT_H

#include <sqlite3.h>
#include <stddef.h>
#include <stdint.h>

#include "arch.h"
#include "store.h"

#define LIST_PAGE_MAX 1000 /* the largest page store_study_list / store_chain_list read */

#define JOB_COLS                                                                                   \
    "id, key, state, scene, lineage, progress, cancel_requested, attempts, created, started, "     \
    "finished, error_code, error_message, error_field"
#define STUDY_COLS "id, key, spec, cancel_requested, final_state, created, finished"
#define STUDY_OUTPUTS                                                                              \
    "CASE WHEN ?2 THEN report END, CASE WHEN ?2 THEN accuracy_csv END, "                          \
    "CASE WHEN ?2 THEN orders_csv END, CASE WHEN ?2 THEN work_precision_svg END"
#define RES_COLS                                                                                   \
    "key, scene, model_version, lineage, status, error, S, rho, M, kappa_c, metrics, cost, "       \
    "waveform_format, created, t_final, final_state, extra"

/* A results row of the current model version: the only rows that answer a submit or make a
 * member run COMPLETE (rows of other versions, merged for the record, answer neither; store.md). */
#define STORE_STR_(x) #x
#define STORE_STR(x) STORE_STR_(x)
#define RES_CURRENT(alias) alias "model_version = " STORE_STR(ARCH_MODEL_VERSION)

/* Whether job ?1 is a member of another open campaign: each statement below asking it counts
 * the members of every kind (studies not finalised, chains and campaigns not canceled; a
 * member whose job is active belongs to an open one), its own kind's except its own (?2). */
#define JOB_SHARED_STUDIES                                                                         \
    "(SELECT count(*) FROM study_runs AS o JOIN studies AS s ON s.id = o.study_id "               \
    " WHERE o.job_id = ?1 AND s.final_state IS NULL AND s.cancel_requested = 0)"
#define JOB_SHARED_CHAINS(not_self)                                                                \
    "(SELECT count(*) FROM chain_steps AS o JOIN chains AS c ON c.id = o.chain_id "               \
    " WHERE o.job_id = ?1 AND c.cancel_requested = 0" JOB_SHARED_SELF(not_self, "o.chain_id") ")"
#define JOB_SHARED_CAMPAIGNS(not_self)                                                             \
    "(SELECT count(*) FROM campaign_runs AS o JOIN campaigns AS c ON c.id = o.campaign_id "       \
    " WHERE o.job_id = ?1 AND c.cancel_requested = 0" JOB_SHARED_SELF(not_self, "o.campaign_id") ")"
#define JOB_SHARED_SELF(not_self, col) JOB_SHARED_SELF_##not_self(col)
#define JOB_SHARED_SELF_0(col) ""
#define JOB_SHARED_SELF_1(col) " AND " col " <> ?2"

/* Statements prepared once per handle (store_open); append new ones in their concern's group. */
#define STMT_TABLE(X)                                                                              \
    X(S_BEGIN, "BEGIN IMMEDIATE")                                                                  \
    X(S_COMMIT, "COMMIT")                                                                          \
    X(S_ROLLBACK, "ROLLBACK")                                                                      \
    X(S_RES_HIT,                                                                                   \
      "SELECT 1 FROM results WHERE key = ?1 AND status = 'ok' AND " RES_CURRENT(""))               \
    X(S_JOB_ACTIVE,                                                                                \
      "SELECT " JOB_COLS " FROM jobs WHERE key = ?1 AND state IN ('QUEUED','RUNNING')")            \
    X(S_JOB_NQUEUED, "SELECT queued FROM queue_count")                                             \
    X(S_JOB_INSERT, "INSERT INTO jobs (key, scene, lineage, state, created) "                      \
                    "VALUES (?1, ?2, ?3, 'QUEUED', ?4) RETURNING " JOB_COLS)                       \
    X(S_JOB_CLAIM, "UPDATE jobs SET state = 'RUNNING', started = ?1, attempts = attempts + 1 "     \
                   "WHERE id = (SELECT id FROM jobs WHERE state = 'QUEUED' ORDER BY id LIMIT 1) "  \
                   "RETURNING " JOB_COLS)                                                          \
    X(S_JOB_REQUEUE_EXHAUSTED,                                                                     \
      "UPDATE jobs SET state = 'SYSTEM_ERROR', finished = ?1, error_code = 'attempts', "           \
      "error_message = printf('the process running this job died %d times (the limit is %d "       \
      "attempts, --max-attempts); it is not retried', attempts, ?2) "                              \
      "WHERE state = 'RUNNING' AND cancel_requested = 0 AND ?2 > 0 AND attempts >= ?2 "           \
      "AND id NOT IN (SELECT value FROM json_each(?3))")                                           \
    X(S_JOB_REQUEUE, "UPDATE jobs SET state = 'QUEUED' "                                           \
                     "WHERE state = 'RUNNING' AND cancel_requested = 0 "                           \
                     "AND id NOT IN (SELECT value FROM json_each(?3))")                            \
    X(S_JOB_REQUEUE_CANCELED, "UPDATE jobs SET state = 'CANCELED', finished = ?1, "                \
                              "error_code = 'canceled', error_message = 'canceled by request' "    \
                              "WHERE state = 'RUNNING' AND cancel_requested = 1 "                  \
                              "AND id NOT IN (SELECT value FROM json_each(?3))")                   \
    X(S_JOB_GET, "SELECT " JOB_COLS " FROM jobs WHERE id = ?1")                                    \
    X(S_JOB_CANCEL_QUEUED,                                                                         \
      "UPDATE jobs SET state = 'CANCELED', finished = ?2, cancel_requested = 1, "                  \
      "error_code = 'canceled', error_message = 'canceled by request' "                            \
      "WHERE id = ?1 AND state = 'QUEUED'")                                                        \
    X(S_JOB_CANCEL_RUNNING, "UPDATE jobs SET cancel_requested = 1 "                                \
                            "WHERE id = ?1 AND state = 'RUNNING'")                                 \
    X(S_JOB_PROGRESS, "UPDATE jobs SET progress = ?2 WHERE id = ?1 AND state = 'RUNNING' "         \
                      "RETURNING cancel_requested")                                                \
    X(S_JOB_FINISH, "UPDATE jobs SET state = ?2, finished = ?3, error_code = ?4, "                 \
                    "error_message = ?5, error_field = ?6 WHERE id = ?1 AND state = 'RUNNING'")    \
    X(S_JOB_BACK, "UPDATE jobs SET state = 'QUEUED' WHERE id = ?1 AND state = 'RUNNING'")          \
    X(S_JOB_LIST, "SELECT " JOB_COLS " FROM jobs WHERE id > ?1 AND (?2 IS NULL OR state = ?2) "    \
                  "ORDER BY id LIMIT ?3")                                                          \
    X(S_RES_PUT,                                                                                   \
      "INSERT INTO results (" RES_COLS ", waveform) VALUES "                                       \
      "(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18) "         \
      "ON CONFLICT (key) DO UPDATE SET scene = excluded.scene, "                                   \
      "model_version = excluded.model_version, lineage = excluded.lineage, "                       \
      "status = excluded.status, error = excluded.error, S = excluded.S, "                         \
      "rho = excluded.rho, M = excluded.M, kappa_c = excluded.kappa_c, "                           \
      "metrics = excluded.metrics, cost = excluded.cost, "                                         \
      "waveform_format = excluded.waveform_format, waveform = excluded.waveform, "                 \
      "created = excluded.created, t_final = excluded.t_final, "                                   \
      "final_state = excluded.final_state, extra = excluded.extra "                                \
      "WHERE results.status <> 'ok' OR NOT " RES_CURRENT("results."))                              \
    X(S_RES_GET,                                                                                   \
      "SELECT " RES_COLS ", CASE WHEN ?2 THEN waveform END FROM results WHERE key = ?1")           \
    X(S_RES_WAVE_BYTES, "SELECT coalesce(length(waveform), 0) FROM results WHERE key = ?1")      \
    X(S_RES_LIST, "SELECT " RES_COLS ", CASE WHEN ?7 THEN waveform END FROM results "              \
                  "WHERE key > ?1 AND (?2 IS NULL OR S = ?2) AND (?3 IS NULL OR rho = ?3) "        \
                  "AND (?4 IS NULL OR M = ?4) AND (?5 IS NULL OR kappa_c = ?5) "                   \
                  "ORDER BY key LIMIT ?6")                                                         \
    X(S_STATS_JOBS, "SELECT state, count(*) FROM jobs GROUP BY state")                             \
    X(S_STATS_RES, "SELECT count(*), coalesce(sum(status = 'ok'), 0), "                            \
                   "coalesce(sum(length(waveform)), 0) FROM results")                              \
    X(S_PAGE_COUNT, "PRAGMA page_count")                                                           \
    X(S_PAGE_SIZE, "PRAGMA page_size")                                                             \
    X(S_STUDY_GET, "SELECT " STUDY_COLS ", " STUDY_OUTPUTS " FROM studies WHERE id = ?1")          \
    X(S_STUDY_BY_KEY, "SELECT id FROM studies WHERE key = ?1")                                     \
    X(S_STUDY_INSERT, "INSERT INTO studies (key, spec, created) VALUES (?1, ?2, ?3) RETURNING id") \
    X(S_STUDY_RUNS,                                                                                \
      "SELECT r.key, r.label, r.job_id, j.state, j.cancel_requested, j.error_code, res.status, "  \
      "j.finished FROM study_runs AS r LEFT JOIN jobs AS j ON j.id = r.job_id "                   \
      "LEFT JOIN results AS res ON res.key = r.key AND " RES_CURRENT("res.")                       \
      " WHERE r.study_id = ?1 ORDER BY r.idx")                                                     \
    X(S_STUDY_RUN_INSERT, "INSERT INTO study_runs (study_id, idx, key, label, job_id) "           \
                          "VALUES (?1, ?2, ?3, ?4, ?5)")                                           \
    X(S_STUDY_RUN_SET_JOB, "UPDATE study_runs SET job_id = ?3 WHERE study_id = ?1 AND idx = ?2")  \
    X(S_STUDY_REOPEN, "UPDATE studies SET cancel_requested = 0, final_state = NULL, "             \
                      "finished = NULL, report = NULL, accuracy_csv = NULL, orders_csv = NULL, "  \
                      "work_precision_svg = NULL WHERE id = ?1")                                   \
    X(S_STUDY_CANCEL, "UPDATE studies SET cancel_requested = 1 WHERE id = ?1")                     \
    X(S_STUDY_JOB_SHARED,                                                                          \
      "SELECT (SELECT count(*) FROM study_runs AS o JOIN studies AS s ON s.id = o.study_id "      \
      "        WHERE o.job_id = ?1 AND o.study_id <> ?2 AND s.final_state IS NULL "               \
      "        AND s.cancel_requested = 0) + " JOB_SHARED_CHAINS(0) " + " JOB_SHARED_CAMPAIGNS(0))  \
    X(S_STUDY_FINALISE, "UPDATE studies SET final_state = ?2, finished = ?3, report = ?4, "       \
                        "accuracy_csv = ?5, orders_csv = ?6, work_precision_svg = ?7 "            \
                        "WHERE id = ?1 AND final_state IS NULL")                                   \
    X(S_STUDY_LIST, "SELECT id FROM studies WHERE id > ?1 ORDER BY id LIMIT ?2")                \
    X(S_CHAIN_GET, "SELECT id, key, spec, n_steps, cancel_requested, created FROM chains "         \
                   "WHERE id = ?1")                                                                \
    X(S_CHAIN_BY_KEY, "SELECT id FROM chains WHERE key = ?1")                                      \
    X(S_CHAIN_INSERT, "INSERT INTO chains (key, spec, n_steps, created) VALUES (?1, ?2, ?3, ?4) "  \
                      "RETURNING id")                                                              \
    X(S_CHAIN_STEPS,                                                                               \
      "SELECT r.key, r.label, r.job_id, j.state, j.cancel_requested, j.error_code, res.status, "  \
      "j.finished FROM chain_steps AS r LEFT JOIN jobs AS j ON j.id = r.job_id "                  \
      "LEFT JOIN results AS res ON res.key = r.key AND " RES_CURRENT("res.")                       \
      " WHERE r.chain_id = ?1 ORDER BY r.idx")                                                     \
    X(S_CHAIN_STEP_INSERT, "INSERT INTO chain_steps (chain_id, idx, key, label, job_id) "         \
                           "VALUES (?1, ?2, ?3, ?4, ?5)")                                          \
    X(S_CHAIN_REOPEN, "UPDATE chains SET cancel_requested = 0 WHERE id = ?1")                      \
    X(S_CHAIN_TRUNCATE, "DELETE FROM chain_steps WHERE chain_id = ?1 AND idx >= ?2")               \
    X(S_CHAIN_CANCEL, "UPDATE chains SET cancel_requested = 1 WHERE id = ?1")                      \
    X(S_CHAIN_JOB_SHARED,                                                                          \
      "SELECT " JOB_SHARED_CHAINS(1) " + " JOB_SHARED_STUDIES " + " JOB_SHARED_CAMPAIGNS(0))     \
    X(S_CHAIN_LIST, "SELECT id FROM chains WHERE id > ?1 ORDER BY id LIMIT ?2")                    \
    X(S_CHAIN_OPEN, "SELECT c.id FROM chains AS c WHERE c.cancel_requested = 0 AND c.n_steps > "  \
                    "(SELECT count(*) FROM chain_steps AS r WHERE r.chain_id = c.id) "            \
                    "ORDER BY c.id LIMIT ?1") \
    X(S_CAMPAIGN_GET, "SELECT id, kind, key, CASE WHEN ?3 THEN spec END, cancel_requested, "       \
                      "created, revision, final_state, finished, CASE WHEN ?2 THEN plan END "      \
                      "FROM campaigns WHERE id = ?1")                                              \
    X(S_CAMPAIGN_ADVANCE, "UPDATE campaigns SET plan = ?3, revision = revision + 1, "              \
                          "final_state = ?4, finished = ?5 "                                       \
                          "WHERE id = ?1 AND revision = ?2 AND final_state IS NULL "               \
                          "AND cancel_requested = 0")                                              \
    X(S_CAMPAIGN_INSERT, "INSERT INTO campaigns (kind, key, spec, plan, created) "                 \
                         "VALUES (?1, ?2, ?3, ?4, ?5) RETURNING id")                               \
    X(S_CAMPAIGN_RUNS,                                                                             \
      "SELECT r.key, r.label, r.job_id, j.state, j.cancel_requested, j.error_code, res.status, "  \
      "j.finished FROM campaign_runs AS r LEFT JOIN jobs AS j ON j.id = r.job_id "                \
      "LEFT JOIN results AS res ON res.key = r.key AND " RES_CURRENT("res.")                       \
      " WHERE r.campaign_id = ?1 ORDER BY r.idx")                                                  \
    X(S_CAMPAIGN_RUN_INSERT, "INSERT INTO campaign_runs (campaign_id, idx, key, label, job_id) "  \
                             "VALUES (?1, ?2, ?3, ?4, ?5)")                                        \
    X(S_CAMPAIGN_RUN_SET_JOB,                                                                      \
      "UPDATE campaign_runs SET job_id = ?3 WHERE campaign_id = ?1 AND idx = ?2")                 \
    X(S_CAMPAIGN_REOPEN, "UPDATE campaigns SET cancel_requested = 0 WHERE id = ?1")                \
    X(S_CAMPAIGN_CANCEL, "UPDATE campaigns SET cancel_requested = 1 WHERE id = ?1")                \
    X(S_CAMPAIGN_JOB_SHARED,                                                                       \
      "SELECT " JOB_SHARED_CAMPAIGNS(1) " + " JOB_SHARED_STUDIES " + " JOB_SHARED_CHAINS(0))     \
    X(S_SWEEP_BY_KEY, "SELECT id FROM campaigns WHERE kind = 'sweep' AND key = ?1")                \
    X(S_SWEEP_LIST, "SELECT id FROM campaigns WHERE kind = 'sweep' AND id > ?1 "                  \
                    "ORDER BY id LIMIT ?2")                                                        \
    X(S_FIT_BY_KEY, "SELECT id FROM campaigns WHERE kind = 'fit' AND key = ?1")                    \
    X(S_FIT_LIST, "SELECT id FROM campaigns WHERE kind = 'fit' AND id > ?1 ORDER BY id LIMIT ?2")  \
    X(S_FIT_OPEN, "SELECT id FROM campaigns WHERE kind = 'fit' AND final_state IS NULL "           \
                  "AND cancel_requested = 0 ORDER BY id LIMIT ?1")                          \
    X(S_FIT_READY, "SELECT c.id FROM campaigns AS c WHERE c.kind = 'fit' "                         \
                   "AND c.final_state IS NULL AND c.cancel_requested = 0 AND NOT EXISTS "          \
                   "(SELECT 1 FROM campaign_runs AS r JOIN jobs AS j ON j.id = r.job_id "          \
                   " WHERE r.campaign_id = c.id AND j.state IN ('QUEUED','RUNNING')) "             \
                   "ORDER BY c.id LIMIT ?1")

/* The statement ids: S_BEGIN … (the SQL text is in store_open.c, which prepares them). */
enum {
#define STMT_X_ENUM(name, sql) name,
    STMT_TABLE(STMT_X_ENUM)
#undef STMT_X_ENUM
        N_STMT
};

struct store {
    sqlite3 *db;
    sqlite3_stmt *stmt[N_STMT];
};

/* ---------------------------------------------------------------------------------------------
 * Errors (store_core.c). Each returns the code it recorded; err may be NULL.
 * ------------------------------------------------------------------------------------------- */
/* An SQLite failure of what: sqlite3_errmsg (or the rc's text without db) copied at once. */
store_status store_sql_fail(sqlite3 *db, store_error *err, int rc, const char *what);
/* One of the store's own failures, with message. */
store_status store_fail(store_error *err, store_status code, const char *message);
/* STORE_ECONFLICT "<what> <id> is already <state>" (a cancel of something that has ended). */
store_status store_fail_ended(store_error *err, const char *what, int64_t id,
                              store_job_state state);
/* Set err to STORE_OK (every public function starts with this). */
void store_err_clear(store_error *err);

/* ---------------------------------------------------------------------------------------------
 * Statements and rows (store_core.c).
 * ------------------------------------------------------------------------------------------- */
/* The handle's statement which, reset and with its bindings cleared. */
sqlite3_stmt *store_stmt(store *st, int which);
/* Step a statement that returns no rows and reset it: SQLITE_OK or the failing rc. */
int store_step_done(sqlite3_stmt *s);
/* Bind text (copied) or NULL. Returns the SQLite rc. */
int store_bind_text(sqlite3_stmt *s, int i, const char *text);
/* Column i as malloc'ed text (NULL for SQL NULL); *oom set on allocation failure. */
char *store_col_dup(sqlite3_stmt *s, int i, int *oom);
/* A 64-char key column into dst ("" for NULL). */
void store_copy_key(char dst[65], const unsigned char *src);
/* 1 if key is 64 lower-case hex characters. */
int store_key_ok(const char *key);

/* Reads the current row of s into the caller's record (user). Returns STORE_OK, or a failure
 * recorded in err that ends the walk; sets *stop to end the walk early without failure. */
typedef store_status (*store_row_fn)(sqlite3_stmt *s, void *user, int *stop, store_error *err);

/* THE row loop: step s (prepared and bound by the caller) until SQLITE_DONE, handing each row to
 * row (NULL: rows are stepped over) until it stops or fails, then reset s. *n_rows (may be NULL)
 * counts the rows row accepted. Returns STORE_OK, row's failure, or the step's failure recorded
 * by store_sql_fail with what (before the reset, so the message is the step's). */
store_status store_rows(sqlite3_stmt *s, store_row_fn row, void *user, size_t *n_rows,
                        const char *what, store_error *err);
/* store_rows for a statement of at most one row: row reads the first, later rows are stepped
 * over (an UPDATE … RETURNING completes only at SQLITE_DONE). No row: STORE_ENOTFOUND with
 * message none, or STORE_OK when none is NULL. On a failure after row read, the record is the
 * caller's to release (found tells whether row accepted one; may be NULL). */
store_status store_row(sqlite3_stmt *s, store_row_fn row, void *user, int *found, const char *none,
                       const char *what, store_error *err);
/* A store_row_fn reading integer column 0 into *(int64_t *)user. */
store_status store_read_int64(sqlite3_stmt *s, void *user, int *stop, store_error *err);
/* store_row reading integer column 0 into *out (left alone when there is no row). */
store_status store_row_int64(sqlite3_stmt *s, int64_t *out, const char *none, const char *what,
                             store_error *err);
/* Run the handle's statement which, which returns no rows, bound to ?1 = id1 and, when n_ids
 * is 2, ?2 = id2. */
store_status store_exec_ids(store *st, int which, int n_ids, int64_t id1, int64_t id2,
                            const char *what, store_error *err);
/* store_rows reading integer column 0 of up to cap rows into ids; *n of them read. */
store_status store_read_ids(sqlite3_stmt *s, int64_t *ids, size_t cap, size_t *n,
                            const char *what, store_error *err);
/* Prepare sql on db, store_rows it, finalize it. */
store_status store_sql_rows(sqlite3 *db, const char *sql, store_row_fn row, void *user,
                            size_t *n_rows, const char *what, store_error *err);
/* Run a statement of one text value (a PRAGMA) and copy the value into out ("" if no row). */
store_status store_pragma_text(sqlite3 *db, const char *sql, char *out, size_t cap,
                               const char *what, store_error *err);

/* ---------------------------------------------------------------------------------------------
 * Transactions (store_core.c).
 * ------------------------------------------------------------------------------------------- */
/* BEGIN IMMEDIATE / COMMIT on the handle's statements. */
store_status store_tx_begin(store *st, store_error *err);
store_status store_tx_commit(store *st, store_error *err);
/* Roll back if a transaction is open; errors here are secondary and not reported (the first
 * failure is already in err). */
void store_tx_rollback(store *st);
/* A read snapshot (BEGIN), ended by store_read_end: COMMIT when code is STORE_OK, else
 * ROLLBACK; store_read_end returns code. */
store_status store_read_begin(store *st, store_error *err);
store_status store_read_end(store *st, store_status code);

/* ---------------------------------------------------------------------------------------------
 * Shared across concerns. "_locked": runs inside the caller's transaction or read snapshot.
 * ------------------------------------------------------------------------------------------- */
/* store_jobs.c. Fill a job from a row in JOB_COLS order (job zeroed first). STORE_OK, or
 * STORE_ENOMEM with job fini'd. */
store_status store_job_from_row(sqlite3_stmt *s, store_job *job, store_error *err);
/* The body of store_job_submit. On STORE_OK *outcome says which; *job is filled except for a
 * cache hit. */
store_status store_job_submit_locked(store *st, const char *key, const char *scene,
                                     const char *lineage, size_t queue_max,
                                     store_submit_outcome *outcome, store_job *job,
                                     store_error *err);
/* Cancel job job_id, QUEUED (queued != 0: it ends CANCELED now) or RUNNING (its cancel flag is
 * set; the worker ends it). what names the step in an error. */
store_status store_job_cancel_locked(store *st, int64_t job_id, int queued, const char *what,
                                     store_error *err);

/* store_results.c. Fill a result from a row in RES_COLS order plus the waveform column at
 * index 17 (res zeroed first). STORE_OK, or STORE_ENOMEM with res fini'd. */
store_status store_result_from_row(sqlite3_stmt *s, store_result *res, store_error *err);
/* Insert or replace (rule in store.h). */
store_status store_result_put_locked(store *st, const store_result *r, store_error *err);

/* store_runs.c. Read the runs of a study or the steps of a chain (statement which, bound to
 * id) into *runs / *n_runs (appended; released by store_runs_free even on failure). */
store_status store_runs_read_locked(store *st, int which, int64_t id, store_study_run **runs,
                                    size_t *n_runs, store_error *err);
void store_runs_free(store_study_run *runs, size_t n_runs);

/* The id of the study or chain with key (statement which) into *id, 0 when there is none. */
store_status store_find_by_key(store *st, int which, const char *key, int64_t *id,
                               const char *what, store_error *err);
/* Submit the job of a member run (as store_job_submit): *job_id its job (0 for a cache hit),
 * *created 1 when the job is new. */
store_status store_member_submit_locked(store *st, const char *key, const char *scene,
                                        const char *lineage, size_t queue_max, int64_t *job_id,
                                        int *created, store_error *err);
/* Insert a member row (statement which: owner ?1, idx ?2, key ?3, label ?4, job ?5 or NULL). */
store_status store_run_insert(store *st, int which, int64_t owner_id, size_t idx, const char *key,
                              const char *label, int64_t job_id, const char *what,
                              store_error *err);
/* Whether another open study or chain shares job_id (statement which: job ?1, owner ?2). */
store_status store_job_shared_locked(store *st, int which, int64_t job_id, int64_t owner_id,
                                     int *shared, const char *what, store_error *err);

/* The state of a set of member runs by the study rule (store.h) and their counts: state and
 * finished (the last run's end, or created; 0 while a run is active). */
typedef struct {
    store_job_state state;
    int64_t finished;
    size_t n_queued, n_running, n_complete, n_failed, n_cached;
    size_t n_done; /* runs in a terminal state */
} store_runs_summary;
void store_runs_derive(const store_study_run *runs, size_t n, int cancel_requested,
                       int64_t created, store_runs_summary *out);
/* Submit member run idx of owner_id (as store_job_submit, bounded by queue_max when > 0) and
 * record it: a new row (insert_stmt, as store_run_insert) when insert, else its job updated
 * (set_job_stmt: owner ?1, idx ?2, job ?3 or NULL). *n_new counts the jobs created. */
store_status store_run_submit_locked(store *st, int insert_stmt, int set_job_stmt,
                                     int64_t owner_id, size_t idx, const store_study_run_in *run,
                                     int insert, size_t queue_max, size_t *n_new,
                                     store_error *err);
/* Cancel the QUEUED and RUNNING jobs of runs[0..n) that no other open campaign shares
 * (statement shared: job ?1, owner ?2 = owner_id), as store_job_cancel does. */
store_status store_runs_cancel_locked(store *st, int shared, int64_t owner_id,
                                      const store_study_run *runs, size_t n, store_error *err);

/* One record of a list walk: read id, hand it to the caller's callback, release it. */
typedef store_status (*store_visit_fn)(store *st, int64_t id, void *user, int *stop,
                                       store_error *err);
/* The list of studies or chains (statement which: ids > ?1, at most ?2): the page's ids first,
 * then each record, in one read snapshot. Arguments and n_seen as store_study_list. */
store_status store_list_walk(store *st, int which, int64_t after_id, size_t limit,
                             store_visit_fn visit, void *user, size_t *n_seen, store_error *err);

#endif
