/*
 * store.c — SQLite result cache and job queue (contract in store.h, schema in docs/store.md).
 *
 * DESIGN
 *   One handle = one connection + every statement it will ever run, prepared in store_open
 *   (maintenance paths — merge, vacuum, integrity check — prepare their one-off statements
 *   locally). Each public function either runs one statement (atomic by itself) or wraps its
 *   statements in BEGIN IMMEDIATE … COMMIT, so that a writer takes the write lock before it
 *   reads and never has to upgrade a read snapshot (which, in WAL mode, can fail with
 *   SQLITE_BUSY_SNAPSHOT regardless of the busy timeout). Every rc is checked; on failure the
 *   message is copied out of sqlite3_errmsg before anything else touches the connection, then
 *   the transaction is rolled back.
 */
#define _POSIX_C_SOURCE 200809L
#include "store.h"
#include "store_codec.h"

#include <errno.h>
#include <fcntl.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <time.h>
#include <unistd.h>

/* ---------------------------------------------------------------------------------------------
 * Vocabulary.
 * ------------------------------------------------------------------------------------------- */
static const char *const status_messages[] = {
#define STORE_X_MSG(name, slug, msg) msg,
    STORE_STATUS_TABLE(STORE_X_MSG)
#undef STORE_X_MSG
};
static const char *const status_slugs[] = {
#define STORE_X_SLUG(name, slug, msg) slug,
    STORE_STATUS_TABLE(STORE_X_SLUG)
#undef STORE_X_SLUG
};
static const char *const state_names[] = {
#define STORE_X_NAME(name, text) text,
    STORE_JOB_STATE_TABLE(STORE_X_NAME)
#undef STORE_X_NAME
};

const char *store_strerror(store_status code)
{
    if ((int)code < 0 || code >= STORE_STATUS_COUNT)
        return "unknown store status";
    return status_messages[code];
}

const char *store_status_name(store_status code)
{
    if ((int)code < 0 || code >= STORE_STATUS_COUNT)
        return "unknown";
    return status_slugs[code];
}

const char *store_job_state_name(store_job_state s)
{
    if ((int)s < 0 || s >= STORE_JOB_STATE_COUNT)
        return "UNKNOWN";
    return state_names[s];
}

int store_job_state_parse(const char *text, store_job_state *out)
{
    for (int i = 0; text && i < STORE_JOB_STATE_COUNT; ++i) {
        if (strcmp(text, state_names[i]) == 0) {
            *out = (store_job_state)i;
            return 0;
        }
    }
    return -1;
}

int store_job_state_is_terminal(store_job_state s)
{
    return s == STORE_JOB_COMPLETE || s == STORE_JOB_NUMERICAL_ERROR ||
           s == STORE_JOB_SYSTEM_ERROR || s == STORE_JOB_CANCELED;
}

int64_t store_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

void store_job_fini(store_job *job)
{
    if (!job)
        return;
    free(job->scene);
    free(job->lineage);
    free(job->progress);
    free(job->error_code);
    free(job->error_message);
    free(job->error_field);
    memset(job, 0, sizeof *job);
}

void store_result_fini(store_result *res)
{
    if (!res)
        return;
    free(res->scene);
    free(res->lineage);
    free(res->status);
    free(res->error);
    free(res->metrics);
    free(res->cost);
    free(res->waveform_format);
    free(res->waveform);
    free(res->final_state);
    free(res->extra);
    memset(res, 0, sizeof *res);
}

/* ---------------------------------------------------------------------------------------------
 * Schema. migrations[i] takes user_version i to i + 1. Append, never edit.
 * ------------------------------------------------------------------------------------------- */
static const char *const migrations[] = {
    /* 0 → 1 */
    "CREATE TABLE results ("
    "  key TEXT PRIMARY KEY NOT NULL CHECK (length(key) = 64),"
    "  scene TEXT NOT NULL,"
    "  model_version INTEGER NOT NULL,"
    "  lineage TEXT NOT NULL,"
    "  status TEXT NOT NULL,"
    "  error TEXT,"
    "  S REAL, rho REAL, M REAL, kappa_c REAL,"
    "  metrics TEXT,"
    "  cost TEXT,"
    "  waveform_format TEXT NOT NULL,"
    "  waveform BLOB,"
    "  t_final REAL,"
    "  final_state TEXT,"
    "  extra TEXT,"
    "  created INTEGER NOT NULL);"
    "CREATE INDEX results_params ON results (S, rho, M, kappa_c);"
    "CREATE TABLE jobs ("
    "  id INTEGER PRIMARY KEY AUTOINCREMENT,"
    "  key TEXT NOT NULL CHECK (length(key) = 64),"
    "  scene TEXT NOT NULL,"
    "  lineage TEXT NOT NULL,"
    "  state TEXT NOT NULL CHECK (state IN ('QUEUED','RUNNING','COMPLETE','NUMERICAL_ERROR',"
    "                                        'SYSTEM_ERROR','CANCELED')),"
    "  cancel_requested INTEGER NOT NULL DEFAULT 0,"
    "  attempts INTEGER NOT NULL DEFAULT 0,"
    "  progress TEXT,"
    "  created INTEGER NOT NULL,"
    "  started INTEGER,"
    "  finished INTEGER,"
    "  error_code TEXT,"
    "  error_message TEXT,"
    "  error_field TEXT);"
    "CREATE INDEX jobs_state ON jobs (state, id);"
    "CREATE UNIQUE INDEX jobs_active_key ON jobs (key) WHERE state IN ('QUEUED','RUNNING');",
    /* 1 → 2: studies (POST /v1/studies) */
    "CREATE TABLE studies ("
    "  id INTEGER PRIMARY KEY AUTOINCREMENT,"
    "  key TEXT NOT NULL UNIQUE CHECK (length(key) = 64),"
    "  spec TEXT NOT NULL,"
    "  cancel_requested INTEGER NOT NULL DEFAULT 0,"
    "  final_state TEXT CHECK (final_state IS NULL OR final_state IN ('COMPLETE',"
    "                          'NUMERICAL_ERROR','SYSTEM_ERROR','CANCELED')),"
    "  created INTEGER NOT NULL,"
    "  finished INTEGER,"
    "  report TEXT,"
    "  accuracy_csv TEXT,"
    "  orders_csv TEXT,"
    "  work_precision_svg TEXT);"
    "CREATE TABLE study_runs ("
    "  study_id INTEGER NOT NULL REFERENCES studies (id),"
    "  idx INTEGER NOT NULL,"
    "  key TEXT NOT NULL CHECK (length(key) = 64),"
    "  label TEXT NOT NULL,"
    "  job_id INTEGER REFERENCES jobs (id),"
    "  PRIMARY KEY (study_id, idx));"
    "CREATE INDEX study_runs_job ON study_runs (job_id);",
    /* 2 → 3: the number of QUEUED jobs kept by triggers, so that submit and health read one
     * row instead of counting the queue on every call. */
    "CREATE TABLE queue_count (one INTEGER PRIMARY KEY CHECK (one = 1), queued INTEGER NOT NULL);"
    "INSERT INTO queue_count VALUES (1, (SELECT count(*) FROM jobs WHERE state = 'QUEUED'));"
    "CREATE TRIGGER jobs_queued_insert AFTER INSERT ON jobs WHEN new.state = 'QUEUED' "
    "BEGIN UPDATE queue_count SET queued = queued + 1; END;"
    "CREATE TRIGGER jobs_queued_update AFTER UPDATE OF state ON jobs "
    "WHEN (old.state = 'QUEUED') <> (new.state = 'QUEUED') "
    "BEGIN UPDATE queue_count SET queued = queued + (new.state = 'QUEUED') - "
    "(old.state = 'QUEUED'); END;"
    "CREATE TRIGGER jobs_queued_delete AFTER DELETE ON jobs WHEN old.state = 'QUEUED' "
    "BEGIN UPDATE queue_count SET queued = queued - 1; END;",
    /* 3 → 4: chains (POST /v1/chains): steps are added one by one as the chain advances */
    "CREATE TABLE chains ("
    "  id INTEGER PRIMARY KEY AUTOINCREMENT,"
    "  key TEXT NOT NULL UNIQUE CHECK (length(key) = 64),"
    "  spec TEXT NOT NULL,"
    "  n_steps INTEGER NOT NULL CHECK (n_steps > 0),"
    "  cancel_requested INTEGER NOT NULL DEFAULT 0,"
    "  created INTEGER NOT NULL);"
    "CREATE TABLE chain_steps ("
    "  chain_id INTEGER NOT NULL REFERENCES chains (id),"
    "  idx INTEGER NOT NULL,"
    "  key TEXT NOT NULL CHECK (length(key) = 64),"
    "  label TEXT NOT NULL,"
    "  job_id INTEGER REFERENCES jobs (id),"
    "  PRIMARY KEY (chain_id, idx));"
    "CREATE INDEX chain_steps_job ON chain_steps (job_id);",
};
#define N_MIGRATIONS (sizeof migrations / sizeof migrations[0])
#define LIST_PAGE_MAX 1000 /* the largest page store_study_list reads */
_Static_assert(N_MIGRATIONS == STORE_SCHEMA_VERSION, "one migration per schema version");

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

/* Statements prepared once per handle. */
#define STMT_TABLE(X)                                                                              \
    X(S_BEGIN, "BEGIN IMMEDIATE")                                                                  \
    X(S_COMMIT, "COMMIT")                                                                          \
    X(S_ROLLBACK, "ROLLBACK")                                                                      \
    X(S_RES_HIT, "SELECT 1 FROM results WHERE key = ?1 AND status = 'ok'")                         \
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
      "WHERE state = 'RUNNING' AND cancel_requested = 0 AND ?2 > 0 AND attempts >= ?2")            \
    X(S_JOB_REQUEUE, "UPDATE jobs SET state = 'QUEUED' "                                           \
                     "WHERE state = 'RUNNING' AND cancel_requested = 0")                           \
    X(S_JOB_REQUEUE_CANCELED, "UPDATE jobs SET state = 'CANCELED', finished = ?1, "                \
                              "error_code = 'canceled', error_message = 'canceled by request' "    \
                              "WHERE state = 'RUNNING' AND cancel_requested = 1")                  \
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
      "WHERE results.status <> 'ok'")                                                              \
    X(S_RES_GET,                                                                                   \
      "SELECT " RES_COLS ", CASE WHEN ?2 THEN waveform END FROM results WHERE key = ?1")           \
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
      "LEFT JOIN results AS res ON res.key = r.key WHERE r.study_id = ?1 ORDER BY r.idx")         \
    X(S_STUDY_RUN_INSERT, "INSERT INTO study_runs (study_id, idx, key, label, job_id) "           \
                          "VALUES (?1, ?2, ?3, ?4, ?5)")                                           \
    X(S_STUDY_RUN_SET_JOB, "UPDATE study_runs SET job_id = ?3 WHERE study_id = ?1 AND idx = ?2")  \
    X(S_STUDY_REOPEN, "UPDATE studies SET cancel_requested = 0, final_state = NULL, "             \
                      "finished = NULL, report = NULL, accuracy_csv = NULL, orders_csv = NULL, "  \
                      "work_precision_svg = NULL WHERE id = ?1")                                   \
    X(S_STUDY_CANCEL, "UPDATE studies SET cancel_requested = 1 WHERE id = ?1")                     \
    X(S_STUDY_JOB_SHARED,                                                                          \
      "SELECT count(*) FROM study_runs AS o JOIN studies AS s ON s.id = o.study_id "              \
      "WHERE o.job_id = ?1 AND o.study_id <> ?2 AND s.final_state IS NULL "                       \
      "AND s.cancel_requested = 0")                                                               \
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
      "LEFT JOIN results AS res ON res.key = r.key WHERE r.chain_id = ?1 ORDER BY r.idx")         \
    X(S_CHAIN_STEP_INSERT, "INSERT INTO chain_steps (chain_id, idx, key, label, job_id) "         \
                           "VALUES (?1, ?2, ?3, ?4, ?5)")                                          \
    X(S_CHAIN_REOPEN, "UPDATE chains SET cancel_requested = 0 WHERE id = ?1")                      \
    X(S_CHAIN_TRUNCATE, "DELETE FROM chain_steps WHERE chain_id = ?1 AND idx >= ?2")               \
    X(S_CHAIN_CANCEL, "UPDATE chains SET cancel_requested = 1 WHERE id = ?1")                      \
    X(S_CHAIN_JOB_SHARED,                                                                          \
      "SELECT (SELECT count(*) FROM chain_steps AS o JOIN chains AS c ON c.id = o.chain_id "      \
      "        WHERE o.job_id = ?1 AND o.chain_id <> ?2 AND c.cancel_requested = 0) + "           \
      "       (SELECT count(*) FROM study_runs AS o JOIN studies AS s ON s.id = o.study_id "      \
      "        WHERE o.job_id = ?1 AND s.final_state IS NULL AND s.cancel_requested = 0)")        \
    X(S_CHAIN_LIST, "SELECT id FROM chains WHERE id > ?1 ORDER BY id LIMIT ?2")                    \
    X(S_CHAIN_OPEN, "SELECT c.id FROM chains AS c WHERE c.cancel_requested = 0 AND c.n_steps > "  \
                    "(SELECT count(*) FROM chain_steps AS r WHERE r.chain_id = c.id) "            \
                    "ORDER BY c.id LIMIT ?1")

enum {
#define STMT_X_ENUM(name, sql) name,
    STMT_TABLE(STMT_X_ENUM)
#undef STMT_X_ENUM
        N_STMT
};
static const char *const stmt_sql[] = {
#define STMT_X_SQL(name, sql) sql,
    STMT_TABLE(STMT_X_SQL)
#undef STMT_X_SQL
};

struct store {
    sqlite3 *db;
    sqlite3_stmt *stmt[N_STMT];
};

/* ---------------------------------------------------------------------------------------------
 * Error helpers.
 * ------------------------------------------------------------------------------------------- */
static store_status code_from_rc(int rc)
{
    switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
        return STORE_EBUSY;
    case SQLITE_NOMEM:
        return STORE_ENOMEM;
    case SQLITE_NOTADB:
        return STORE_ESCHEMA;
    default:
        return STORE_ESQL;
    }
}

/* Record an SQLite failure: copies sqlite3_errmsg at once. Returns the store code. */
static store_status sql_fail(sqlite3 *db, store_error *err, int rc, const char *what)
{
    store_status code = code_from_rc(rc);
    if (err) {
        err->code = code;
        err->sqlite_rc = db ? sqlite3_extended_errcode(db) : rc;
        snprintf(err->message, sizeof err->message, "%s: %s", what,
                 db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
    }
    return code;
}

/* Record one of our own failures. */
static store_status own_fail(store_error *err, store_status code, const char *message)
{
    if (err) {
        err->code = code;
        err->sqlite_rc = 0;
        snprintf(err->message, sizeof err->message, "%s", message);
    }
    return code;
}

static void err_ok(store_error *err)
{
    if (err) {
        err->code = STORE_OK;
        err->sqlite_rc = 0;
        err->message[0] = '\0';
    }
}

static sqlite3_stmt *stmt_get(store *st, int which)
{
    sqlite3_stmt *s = st->stmt[which];
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    return s;
}

/* Step a statement that returns no rows. */
static int step_done(sqlite3_stmt *s)
{
    int rc = sqlite3_step(s);
    sqlite3_reset(s);
    return rc == SQLITE_DONE ? SQLITE_OK : rc;
}

static store_status tx_begin(store *st, store_error *err)
{
    int rc = step_done(stmt_get(st, S_BEGIN));
    return rc == SQLITE_OK ? STORE_OK : sql_fail(st->db, err, rc, "begin");
}

static store_status tx_commit(store *st, store_error *err)
{
    int rc = step_done(stmt_get(st, S_COMMIT));
    return rc == SQLITE_OK ? STORE_OK : sql_fail(st->db, err, rc, "commit");
}

/* Roll back if a transaction is open; errors here are secondary and not reported (the first
 * failure is already in err). */
static void tx_rollback(store *st)
{
    if (!sqlite3_get_autocommit(st->db))
        (void)step_done(stmt_get(st, S_ROLLBACK));
}

/* Bind text or NULL. */
static int bind_text(sqlite3_stmt *s, int i, const char *text)
{
    return text ? sqlite3_bind_text(s, i, text, -1, SQLITE_TRANSIENT) : sqlite3_bind_null(s, i);
}

/* Column as malloc'ed text (NULL for SQL NULL). *oom set on allocation failure. */
static char *col_dup(sqlite3_stmt *s, int i, int *oom)
{
    const unsigned char *t = sqlite3_column_text(s, i);
    if (!t) {
        if (sqlite3_column_type(s, i) != SQLITE_NULL)
            *oom = 1;
        return NULL;
    }
    size_t n = (size_t)sqlite3_column_bytes(s, i);
    char *out = malloc(n + 1);
    if (!out) {
        *oom = 1;
        return NULL;
    }
    memcpy(out, t, n + 1);
    return out;
}

static void copy_key(char dst[65], const unsigned char *src)
{
    snprintf(dst, 65, "%s", src ? (const char *)src : "");
}

/* Fill a job from a row in JOB_COLS order. Returns STORE_OK or STORE_ENOMEM (job fini'd). */
static store_status job_from_row(sqlite3_stmt *s, store_job *job, store_error *err)
{
    int oom = 0;
    memset(job, 0, sizeof *job);
    job->id = sqlite3_column_int64(s, 0);
    copy_key(job->key, sqlite3_column_text(s, 1));
    store_job_state state = STORE_JOB_SYSTEM_ERROR;
    (void)store_job_state_parse((const char *)sqlite3_column_text(s, 2), &state);
    job->state = state;
    job->scene = col_dup(s, 3, &oom);
    job->lineage = col_dup(s, 4, &oom);
    job->progress = col_dup(s, 5, &oom);
    job->cancel_requested = sqlite3_column_int(s, 6);
    job->attempts = sqlite3_column_int(s, 7);
    job->created = sqlite3_column_int64(s, 8);
    job->started = sqlite3_column_int64(s, 9);
    job->finished = sqlite3_column_int64(s, 10);
    job->error_code = col_dup(s, 11, &oom);
    job->error_message = col_dup(s, 12, &oom);
    job->error_field = col_dup(s, 13, &oom);
    if (oom) {
        store_job_fini(job);
        return own_fail(err, STORE_ENOMEM, "out of memory reading a job");
    }
    return STORE_OK;
}

/* Fill a result from a row in RES_COLS order plus the waveform column at index 17. */
static store_status result_from_row(sqlite3_stmt *s, store_result *res, store_error *err)
{
    int oom = 0;
    memset(res, 0, sizeof *res);
    copy_key(res->key, sqlite3_column_text(s, 0));
    res->scene = col_dup(s, 1, &oom);
    res->model_version = sqlite3_column_int(s, 2);
    res->lineage = col_dup(s, 3, &oom);
    res->status = col_dup(s, 4, &oom);
    res->error = col_dup(s, 5, &oom);
    res->S = sqlite3_column_double(s, 6);
    res->rho = sqlite3_column_double(s, 7);
    res->M = sqlite3_column_double(s, 8);
    res->kappa_c = sqlite3_column_double(s, 9);
    res->metrics = col_dup(s, 10, &oom);
    res->cost = col_dup(s, 11, &oom);
    res->waveform_format = col_dup(s, 12, &oom);
    res->created = sqlite3_column_int64(s, 13);
    res->t_final = sqlite3_column_double(s, 14);
    res->final_state = col_dup(s, 15, &oom);
    res->extra = col_dup(s, 16, &oom);
    const void *blob = sqlite3_column_blob(s, 17);
    size_t n = (size_t)sqlite3_column_bytes(s, 17);
    if (blob && n > 0) {
        res->waveform = malloc(n);
        if (res->waveform) {
            memcpy(res->waveform, blob, n);
            res->waveform_len = n;
        } else {
            oom = 1;
        }
    }
    if (oom) {
        store_result_fini(res);
        return own_fail(err, STORE_ENOMEM, "out of memory reading a result");
    }
    return STORE_OK;
}

/* ---------------------------------------------------------------------------------------------
 * Lifecycle.
 * ------------------------------------------------------------------------------------------- */
/* Run a PRAGMA that returns one text value; copy it into out. */
static int pragma_text(sqlite3 *db, const char *sql, char *out, size_t cap)
{
    sqlite3_stmt *s = NULL;
    int rc = sqlite3_prepare_v2(db, sql, -1, &s, NULL);
    if (rc == SQLITE_OK) {
        rc = sqlite3_step(s);
        if (rc == SQLITE_ROW) {
            const unsigned char *t = sqlite3_column_text(s, 0);
            snprintf(out, cap, "%s", t ? (const char *)t : "");
            rc = SQLITE_OK;
        } else if (rc == SQLITE_DONE) {
            out[0] = '\0';
            rc = SQLITE_OK;
        }
    }
    sqlite3_finalize(s);
    return rc;
}

/* Bring the schema to STORE_SCHEMA_VERSION in one transaction. */
static store_status migrate(sqlite3 *db, int read_only, store_error *err)
{
    char buf[32];
    int rc = sqlite3_exec(db, read_only ? "BEGIN" : "BEGIN IMMEDIATE", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return sql_fail(db, err, rc, "begin migration");
    store_status out = STORE_OK;
    rc = pragma_text(db, "PRAGMA user_version", buf, sizeof buf);
    if (rc != SQLITE_OK) {
        out = sql_fail(db, err, rc, "read user_version");
        goto done;
    }
    long version = strtol(buf, NULL, 10);
    if (version > STORE_SCHEMA_VERSION || version < 0) {
        char msg[128];
        snprintf(msg, sizeof msg, "database schema version %ld, this program knows up to %d",
                 version, STORE_SCHEMA_VERSION);
        out = own_fail(err, STORE_ESCHEMA, msg);
        goto done;
    }
    if (version < STORE_SCHEMA_VERSION && read_only) {
        out = own_fail(err, STORE_ESCHEMA, "read-only database has an older schema version");
        goto done;
    }
    for (size_t v = (size_t)version; v < N_MIGRATIONS; ++v) {
        rc = sqlite3_exec(db, migrations[v], NULL, NULL, NULL);
        if (rc != SQLITE_OK) {
            out = sql_fail(db, err, rc, "migration");
            goto done;
        }
        char sql[64];
        snprintf(sql, sizeof sql, "PRAGMA user_version = %zu", v + 1);
        rc = sqlite3_exec(db, sql, NULL, NULL, NULL);
        if (rc != SQLITE_OK) {
            out = sql_fail(db, err, rc, "set user_version");
            goto done;
        }
    }
    rc = sqlite3_exec(db, "COMMIT", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        out = sql_fail(db, err, rc, "commit migration");
done:
    if (out != STORE_OK && !sqlite3_get_autocommit(db))
        (void)sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
    return out;
}

store_status store_open(const store_config *cfg, store **out, store_error *err)
{
    err_ok(err);
    if (!out)
        return own_fail(err, STORE_EINVAL, "store_open: out is NULL");
    *out = NULL;
    if (!cfg || !cfg->path || !cfg->path[0])
        return own_fail(err, STORE_EINVAL, "store_open: no database path");

    if (!sqlite3_threadsafe())
        return own_fail(err, STORE_EINVAL, "SQLite was built without thread support");
    store_status code = STORE_OK;
    store *st = calloc(1, sizeof *st);
    if (!st)
        return own_fail(err, STORE_ENOMEM, "store_open: out of memory");

    int flags =
        SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_PRIVATECACHE |
        (cfg->read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    int rc = sqlite3_open_v2(cfg->path, &st->db, flags, NULL);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "open");
        goto fail;
    }
    (void)sqlite3_extended_result_codes(st->db, 1);
    rc = sqlite3_busy_timeout(st->db, cfg->busy_timeout_ms > 0 ? cfg->busy_timeout_ms : 5000);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "busy_timeout");
        goto fail;
    }
    if (!cfg->read_only) {
        char mode[16];
        rc = pragma_text(st->db, "PRAGMA journal_mode = WAL", mode, sizeof mode);
        if (rc != SQLITE_OK) {
            code = sql_fail(st->db, err, rc, "journal_mode");
            goto fail;
        }
        if (strcmp(mode, "wal") != 0) {
            code = own_fail(err, STORE_ESQL, "could not switch the database to WAL mode");
            goto fail;
        }
    }
    rc = sqlite3_exec(st->db, "PRAGMA synchronous = FULL; PRAGMA foreign_keys = ON", NULL, NULL,
                      NULL);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "pragmas");
        goto fail;
    }
    code = migrate(st->db, cfg->read_only, err);
    if (code != STORE_OK)
        goto fail;
    for (int i = 0; i < N_STMT; ++i) {
        rc = sqlite3_prepare_v3(st->db, stmt_sql[i], -1, SQLITE_PREPARE_PERSISTENT, &st->stmt[i],
                                NULL);
        if (rc != SQLITE_OK) {
            code = sql_fail(st->db, err, rc, "prepare");
            goto fail;
        }
    }
    *out = st;
    return STORE_OK;
fail:
    store_close(st);
    return code;
}

void store_close(store *st)
{
    if (!st)
        return;
    for (int i = 0; i < N_STMT; ++i)
        sqlite3_finalize(st->stmt[i]);
    sqlite3_close(st->db); /* every statement is finalised: this cannot be BUSY */
    free(st);
}

/* ---------------------------------------------------------------------------------------------
 * Jobs.
 * ------------------------------------------------------------------------------------------- */
static int key_ok(const char *key)
{
    if (!key || strlen(key) != 64)
        return 0;
    for (size_t i = 0; i < 64; ++i) {
        char c = key[i];
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f')))
            return 0;
    }
    return 1;
}

/* Step a statement expected to return one job row into *job. SQLITE_DONE → ENOTFOUND. */
static store_status step_job(store *st, sqlite3_stmt *s, store_job *job, const char *what,
                             store_error *err)
{
    int rc = sqlite3_step(s);
    store_status code;
    if (rc == SQLITE_ROW) {
        code = job_from_row(s, job, err);
        /* Drain so that an UPDATE … RETURNING completes before reset. */
        while (code == STORE_OK && (rc = sqlite3_step(s)) == SQLITE_ROW) {
        }
        if (code == STORE_OK && rc != SQLITE_DONE) {
            code = sql_fail(st->db, err, rc, what);
            store_job_fini(job);
        }
    } else if (rc == SQLITE_DONE) {
        code = own_fail(err, STORE_ENOTFOUND, "no such job");
    } else {
        code = sql_fail(st->db, err, rc, what);
    }
    sqlite3_reset(s);
    return code;
}

/* The body of store_job_submit inside the caller's transaction. On STORE_OK *outcome says
 * which; *job is filled except for a cache hit. */
static store_status job_submit_locked(store *st, const char *key, const char *scene,
                                      const char *lineage, size_t queue_max,
                                      store_submit_outcome *outcome, store_job *job,
                                      store_error *err)
{
    sqlite3_stmt *s = stmt_get(st, S_RES_HIT);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_step(s);
    sqlite3_reset(s);
    if (rc == SQLITE_ROW) {
        *outcome = STORE_SUBMIT_CACHED;
        return STORE_OK;
    }
    if (rc != SQLITE_DONE)
        return sql_fail(st->db, err, rc, "cache lookup");

    s = stmt_get(st, S_JOB_ACTIVE);
    rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    store_status code = step_job(st, s, job, "active job lookup", err);
    if (code == STORE_OK) {
        *outcome = STORE_SUBMIT_DUPLICATE;
        return STORE_OK;
    }
    if (code != STORE_ENOTFOUND)
        return code;
    err_ok(err);

    if (queue_max > 0) {
        s = stmt_get(st, S_JOB_NQUEUED);
        rc = sqlite3_step(s);
        sqlite3_int64 n = rc == SQLITE_ROW ? sqlite3_column_int64(s, 0) : 0;
        sqlite3_reset(s);
        if (rc != SQLITE_ROW)
            return sql_fail(st->db, err, rc, "queue length");
        if ((size_t)n >= queue_max)
            return own_fail(err, STORE_EFULL, "the job queue is full");
    }

    s = stmt_get(st, S_JOB_INSERT);
    rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, scene, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 3, lineage, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 4, store_now_ms());
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    code = step_job(st, s, job, "insert job", err);
    if (code == STORE_OK)
        *outcome = STORE_SUBMIT_CREATED;
    return code;
}

store_status store_job_submit(store *st, const char *key, const char *scene, const char *lineage,
                              size_t queue_max, store_submit_outcome *outcome, store_job *job,
                              store_error *err)
{
    err_ok(err);
    if (!st || !key_ok(key) || !scene || !lineage || !outcome || !job)
        return own_fail(err, STORE_EINVAL, "store_job_submit: bad argument");
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    code = job_submit_locked(st, key, scene, lineage, queue_max, outcome, job, err);
    if (code == STORE_OK) {
        code = tx_commit(st, err);
        if (code != STORE_OK && *outcome != STORE_SUBMIT_CACHED)
            store_job_fini(job);
    }
    if (code != STORE_OK)
        tx_rollback(st);
    return code;
}

store_status store_job_claim(store *st, store_job *job, store_error *err)
{
    err_ok(err);
    if (!st || !job)
        return own_fail(err, STORE_EINVAL, "store_job_claim: bad argument");
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    sqlite3_stmt *s = stmt_get(st, S_JOB_CLAIM);
    int rc = sqlite3_bind_int64(s, 1, store_now_ms());
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "bind");
        goto done;
    }
    code = step_job(st, s, job, "claim job", err);
    if (code != STORE_OK)
        goto done;
    code = tx_commit(st, err);
    if (code != STORE_OK)
        store_job_fini(job);
done:
    if (code != STORE_OK)
        tx_rollback(st);
    return code;
}

store_status store_job_requeue_running(store *st, int max_attempts, size_t *n_requeued,
                                       size_t *n_failed, store_error *err)
{
    err_ok(err);
    if (!st || max_attempts < 0)
        return own_fail(err, STORE_EINVAL, "store_job_requeue_running: bad argument");
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    int64_t now = store_now_ms();
    sqlite3_stmt *s = stmt_get(st, S_JOB_REQUEUE_CANCELED);
    int rc = sqlite3_bind_int64(s, 1, now);
    if (rc == SQLITE_OK)
        rc = step_done(s);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "cancel requested jobs");
        goto done;
    }
    s = stmt_get(st, S_JOB_REQUEUE_EXHAUSTED);
    rc = sqlite3_bind_int64(s, 1, now);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 2, max_attempts);
    if (rc == SQLITE_OK)
        rc = step_done(s);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "fail exhausted jobs");
        goto done;
    }
    size_t failed = (size_t)sqlite3_changes(st->db);
    rc = step_done(stmt_get(st, S_JOB_REQUEUE));
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "requeue");
        goto done;
    }
    size_t n = (size_t)sqlite3_changes(st->db);
    code = tx_commit(st, err);
    if (code == STORE_OK && n_requeued)
        *n_requeued = n;
    if (code == STORE_OK && n_failed)
        *n_failed = failed;
done:
    if (code != STORE_OK)
        tx_rollback(st);
    return code;
}

store_status store_owner_lock(const char *path, int *fd, store_error *err)
{
    err_ok(err);
    if (!path || !path[0] || !fd)
        return own_fail(err, STORE_EINVAL, "store_owner_lock: bad argument");
    *fd = -1;
    int f = open(path, O_RDWR | O_CREAT | O_CLOEXEC | O_NOCTTY, 0644);
    if (f < 0) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "cannot open the database file: %s", strerror(errno));
        return own_fail(err, STORE_EIO, msg);
    }
    if (flock(f, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        close(f);
        if (e == EWOULDBLOCK)
            return own_fail(err, STORE_EBUSY,
                            "another archsimd already serves this database (one daemon per "
                            "database; stop it first, or give this one another --db)");
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "cannot lock the database file: %s", strerror(e));
        return own_fail(err, STORE_EIO, msg);
    }
    *fd = f;
    return STORE_OK;
}

void store_owner_unlock(int fd)
{
    if (fd >= 0)
        close(fd); /* releases the flock */
}

/* Fetch a job inside an open transaction (no err_ok). */
static store_status job_get_locked(store *st, int64_t id, store_job *job, store_error *err)
{
    sqlite3_stmt *s = stmt_get(st, S_JOB_GET);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    return step_job(st, s, job, "get job", err);
}

store_status store_job_cancel(store *st, int64_t id, store_job *job, store_error *err)
{
    err_ok(err);
    if (!st)
        return own_fail(err, STORE_EINVAL, "store_job_cancel: bad argument");
    store_job cur = {0};
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    code = job_get_locked(st, id, &cur, err);
    if (code != STORE_OK)
        goto done;
    if (store_job_state_is_terminal(cur.state)) {
        char msg[96];
        snprintf(msg, sizeof msg, "job %lld is already %s", (long long)id,
                 store_job_state_name(cur.state));
        code = own_fail(err, STORE_ECONFLICT, msg);
        goto done;
    }
    sqlite3_stmt *s =
        stmt_get(st, cur.state == STORE_JOB_QUEUED ? S_JOB_CANCEL_QUEUED : S_JOB_CANCEL_RUNNING);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK && cur.state == STORE_JOB_QUEUED)
        rc = sqlite3_bind_int64(s, 2, store_now_ms());
    if (rc == SQLITE_OK)
        rc = step_done(s);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "cancel");
        goto done;
    }
    store_job_fini(&cur);
    code = job_get_locked(st, id, &cur, err);
    if (code != STORE_OK)
        goto done;
    code = tx_commit(st, err);
done:
    if (code != STORE_OK)
        tx_rollback(st);
    if (code == STORE_OK && job)
        *job = cur;
    else
        store_job_fini(&cur);
    return code;
}

store_status store_job_progress(store *st, int64_t id, const char *progress_json,
                                int *cancel_requested, store_error *err)
{
    err_ok(err);
    if (!st || !progress_json)
        return own_fail(err, STORE_EINVAL, "store_job_progress: bad argument");
    sqlite3_stmt *s = stmt_get(st, S_JOB_PROGRESS);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, progress_json, -1, SQLITE_TRANSIENT);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    store_status code = STORE_OK;
    rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) {
        if (cancel_requested)
            *cancel_requested = sqlite3_column_int(s, 0);
        rc = sqlite3_step(s);
        if (rc != SQLITE_DONE)
            code = sql_fail(st->db, err, rc, "progress");
    } else if (rc == SQLITE_DONE) {
        code = own_fail(err, STORE_ENOTFOUND, "job is not running");
    } else {
        code = sql_fail(st->db, err, rc, "progress");
    }
    sqlite3_reset(s);
    return code;
}

/* Insert or replace (rule in store.h) inside the caller's transaction. */
static store_status result_put_locked(store *st, const store_result *r, store_error *err)
{
    if (!key_ok(r->key) || !r->scene || !r->lineage || !r->status || !r->waveform_format)
        return own_fail(err, STORE_EINVAL, "store_result_put: bad result record");
    sqlite3_stmt *s = stmt_get(st, S_RES_PUT);
    int rc = sqlite3_bind_text(s, 1, r->key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, r->scene, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 3, r->model_version);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 4, r->lineage, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 5, r->status, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = bind_text(s, 6, r->error);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 7, r->S);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 8, r->rho);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 9, r->M);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 10, r->kappa_c);
    if (rc == SQLITE_OK)
        rc = bind_text(s, 11, r->metrics);
    if (rc == SQLITE_OK)
        rc = bind_text(s, 12, r->cost);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 13, r->waveform_format, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 14, r->created ? r->created : store_now_ms());
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 15, r->t_final);
    if (rc == SQLITE_OK)
        rc = bind_text(s, 16, r->final_state);
    if (rc == SQLITE_OK)
        rc = bind_text(s, 17, r->extra);
    if (rc == SQLITE_OK)
        rc = r->waveform ? sqlite3_bind_blob64(s, 18, r->waveform, r->waveform_len, SQLITE_STATIC)
                         : sqlite3_bind_null(s, 18);
    if (rc == SQLITE_OK)
        rc = step_done(s);
    sqlite3_clear_bindings(s); /* the blob was bound SQLITE_STATIC: drop it now */
    return rc == SQLITE_OK ? STORE_OK : sql_fail(st->db, err, rc, "put result");
}

store_status store_job_finish(store *st, int64_t id, store_job_state state, const store_result *res,
                              const char *error_code, const char *error_message,
                              const char *error_field, store_error *err)
{
    err_ok(err);
    if (!st || state == STORE_JOB_RUNNING || (int)state < 0 || state >= STORE_JOB_STATE_COUNT)
        return own_fail(err, STORE_EINVAL, "store_job_finish: bad argument");
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if (res) {
        code = result_put_locked(st, res, err);
        if (code != STORE_OK)
            goto done;
    }
    sqlite3_stmt *s;
    int rc;
    if (state == STORE_JOB_QUEUED) {
        s = stmt_get(st, S_JOB_BACK);
        rc = sqlite3_bind_int64(s, 1, id);
    } else {
        s = stmt_get(st, S_JOB_FINISH);
        rc = sqlite3_bind_int64(s, 1, id);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_text(s, 2, store_job_state_name(state), -1, SQLITE_STATIC);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_int64(s, 3, store_now_ms());
        if (rc == SQLITE_OK)
            rc = bind_text(s, 4, error_code);
        if (rc == SQLITE_OK)
            rc = bind_text(s, 5, error_message);
        if (rc == SQLITE_OK)
            rc = bind_text(s, 6, error_field);
    }
    if (rc == SQLITE_OK)
        rc = step_done(s);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "finish job");
        goto done;
    }
    if (sqlite3_changes(st->db) != 1) {
        code = own_fail(err, STORE_ENOTFOUND, "job is not running");
        goto done;
    }
    code = tx_commit(st, err);
done:
    if (code != STORE_OK)
        tx_rollback(st);
    return code;
}

store_status store_job_get(store *st, int64_t id, store_job *job, store_error *err)
{
    err_ok(err);
    if (!st || !job)
        return own_fail(err, STORE_EINVAL, "store_job_get: bad argument");
    return job_get_locked(st, id, job, err);
}

store_status store_job_list(store *st, int filter_state, int64_t after_id, size_t limit,
                            store_job_fn fn, void *user, size_t *n_seen, store_error *err)
{
    err_ok(err);
    if (n_seen)
        *n_seen = 0;
    if (!st || !fn || limit == 0 || filter_state >= STORE_JOB_STATE_COUNT)
        return own_fail(err, STORE_EINVAL, "store_job_list: bad argument");
    sqlite3_stmt *s = stmt_get(st, S_JOB_LIST);
    int rc = sqlite3_bind_int64(s, 1, after_id);
    if (rc == SQLITE_OK && filter_state >= 0)
        rc = sqlite3_bind_text(s, 2, store_job_state_name((store_job_state)filter_state), -1,
                               SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 3, limit > INT64_MAX ? INT64_MAX : (sqlite3_int64)limit);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    store_status code = STORE_OK;
    size_t n = 0;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
        store_job job;
        code = job_from_row(s, &job, err);
        if (code != STORE_OK)
            break;
        ++n;
        int stop = fn(user, &job);
        store_job_fini(&job);
        if (stop)
            break;
    }
    if (code == STORE_OK && rc != SQLITE_ROW && rc != SQLITE_DONE)
        code = sql_fail(st->db, err, rc, "list jobs");
    sqlite3_reset(s);
    if (n_seen)
        *n_seen = n;
    return code;
}

/* ---------------------------------------------------------------------------------------------
 * Results.
 * ------------------------------------------------------------------------------------------- */
store_status store_result_put(store *st, const store_result *res, store_error *err)
{
    err_ok(err);
    if (!st || !res)
        return own_fail(err, STORE_EINVAL, "store_result_put: bad argument");
    return result_put_locked(st, res, err);
}

store_status store_result_get(store *st, const char *key, int with_waveform, store_result *res,
                              store_error *err)
{
    err_ok(err);
    if (!st || !key || !res)
        return own_fail(err, STORE_EINVAL, "store_result_get: bad argument");
    sqlite3_stmt *s = stmt_get(st, S_RES_GET);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 2, with_waveform ? 1 : 0);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    store_status code;
    rc = sqlite3_step(s);
    if (rc == SQLITE_ROW)
        code = result_from_row(s, res, err);
    else if (rc == SQLITE_DONE)
        code = own_fail(err, STORE_ENOTFOUND, "no such result");
    else
        code = sql_fail(st->db, err, rc, "get result");
    sqlite3_reset(s);
    return code;
}

store_status store_result_list(store *st, const store_result_query *q, store_result_fn fn,
                               void *user, size_t *n_seen, store_error *err)
{
    err_ok(err);
    if (n_seen)
        *n_seen = 0;
    if (!st || !q || !fn || q->limit == 0)
        return own_fail(err, STORE_EINVAL, "store_result_list: bad argument");
    sqlite3_stmt *s = stmt_get(st, S_RES_LIST);
    int rc = sqlite3_bind_text(s, 1, q->after_key ? q->after_key : "", -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK && q->has_S)
        rc = sqlite3_bind_double(s, 2, q->S);
    if (rc == SQLITE_OK && q->has_rho)
        rc = sqlite3_bind_double(s, 3, q->rho);
    if (rc == SQLITE_OK && q->has_M)
        rc = sqlite3_bind_double(s, 4, q->M);
    if (rc == SQLITE_OK && q->has_kappa_c)
        rc = sqlite3_bind_double(s, 5, q->kappa_c);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 6, q->limit > INT64_MAX ? INT64_MAX : (sqlite3_int64)q->limit);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 7, q->with_waveform ? 1 : 0);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    store_status code = STORE_OK;
    size_t n = 0;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
        store_result res;
        code = result_from_row(s, &res, err);
        if (code != STORE_OK)
            break;
        ++n;
        int stop = fn(user, &res);
        store_result_fini(&res);
        if (stop)
            break;
    }
    if (code == STORE_OK && rc != SQLITE_ROW && rc != SQLITE_DONE)
        code = sql_fail(st->db, err, rc, "list results");
    sqlite3_reset(s);
    if (n_seen)
        *n_seen = n;
    return code;
}

/* ---------------------------------------------------------------------------------------------
 * Studies.
 * ------------------------------------------------------------------------------------------- */
static int step_int64(sqlite3_stmt *s, int col, sqlite3_int64 *out);

void store_study_fini(store_study *s)
{
    if (!s)
        return;
    for (size_t i = 0; s->runs && i < s->n_runs; ++i) {
        free(s->runs[i].label);
        free(s->runs[i].error_code);
        free(s->runs[i].result_status);
    }
    free(s->runs);
    free(s->spec);
    free(s->report);
    free(s->accuracy_csv);
    free(s->orders_csv);
    free(s->work_precision_svg);
    memset(s, 0, sizeof *s);
}

/* The run's state by the rule in store.h. */
static store_job_state run_state(const store_study_run *r, int has_job_state,
                                 store_job_state job_state)
{
    if (r->result_status && strcmp(r->result_status, "ok") == 0)
        return STORE_JOB_COMPLETE;
    return r->job_id && has_job_state ? job_state : STORE_JOB_SYSTEM_ERROR;
}

/* The study's state from its runs (rule in store.h), and finished, n_done. */
static void study_derive(store_study *sd)
{
    size_t active = 0, running = 0, sys = 0, num = 0;
    int64_t last = 0;
    sd->n_done = 0;
    for (size_t i = 0; i < sd->n_runs; ++i) {
        const store_study_run *r = &sd->runs[i];
        if (r->finished > last)
            last = r->finished;
        switch (r->state) {
        case STORE_JOB_QUEUED:
            ++active;
            break;
        case STORE_JOB_RUNNING:
            ++active;
            ++running;
            break;
        case STORE_JOB_SYSTEM_ERROR:
        case STORE_JOB_CANCELED:
            ++sys;
            break;
        case STORE_JOB_NUMERICAL_ERROR:
            ++num;
            break;
        default:
            break;
        }
    }
    sd->n_done = sd->n_runs - active;
    if (sd->finalised)
        return;
    sd->finished = 0;
    if (active) {
        sd->state = running || sd->n_done ? STORE_JOB_RUNNING : STORE_JOB_QUEUED;
        return;
    }
    sd->finished = last ? last : sd->created;
    sd->state = sd->cancel_requested ? STORE_JOB_CANCELED
                : sys                ? STORE_JOB_SYSTEM_ERROR
                : num                ? STORE_JOB_NUMERICAL_ERROR
                                     : STORE_JOB_COMPLETE;
}

/* Read the runs of a study or the steps of a chain (statement which, bound to id) into
 * *runs / *n_runs (appended; the caller frees them with the record). */
static store_status runs_read_locked(store *st, int which, int64_t id, store_study_run **runs,
                                     size_t *n_runs, store_error *err)
{
    sqlite3_stmt *s = stmt_get(st, which);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    store_status code = STORE_OK;
    size_t cap = 0;
    int oom = 0;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
        if (*n_runs == cap) {
            size_t nc = cap ? 2 * cap : 16;
            store_study_run *nr = realloc(*runs, nc * sizeof *nr);
            if (!nr) {
                oom = 1;
                break;
            }
            *runs = nr;
            cap = nc;
        }
        store_study_run *r = &(*runs)[(*n_runs)++];
        memset(r, 0, sizeof *r);
        copy_key(r->key, sqlite3_column_text(s, 0));
        r->label = col_dup(s, 1, &oom);
        r->job_id = sqlite3_column_int64(s, 2);
        store_job_state js = STORE_JOB_SYSTEM_ERROR;
        int has_js = store_job_state_parse((const char *)sqlite3_column_text(s, 3), &js) == 0;
        r->cancel_requested = sqlite3_column_int(s, 4);
        r->error_code = col_dup(s, 5, &oom);
        r->result_status = col_dup(s, 6, &oom);
        r->finished = sqlite3_column_int64(s, 7);
        r->state = run_state(r, has_js, js);
        if (oom)
            break;
    }
    if (oom)
        code = own_fail(err, STORE_ENOMEM, "out of memory reading runs");
    else if (rc != SQLITE_DONE)
        code = sql_fail(st->db, err, rc, "runs");
    sqlite3_reset(s);
    return code;
}

/* Read the runs of study sd->id into sd. */
static store_status study_runs_locked(store *st, store_study *sd, store_error *err)
{
    return runs_read_locked(st, S_STUDY_RUNS, sd->id, &sd->runs, &sd->n_runs, err);
}

/* Read study id (its runs, its state; outputs when asked) inside the caller's transaction or
 * read. On failure *sd is fini'd. */
static store_status study_get_locked(store *st, int64_t id, int with_outputs, store_study *sd,
                                     store_error *err)
{
    memset(sd, 0, sizeof *sd);
    sqlite3_stmt *s = stmt_get(st, S_STUDY_GET);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 2, with_outputs ? 1 : 0);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    store_status code = STORE_OK;
    int oom = 0;
    rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) {
        sd->id = sqlite3_column_int64(s, 0);
        copy_key(sd->key, sqlite3_column_text(s, 1));
        sd->spec = col_dup(s, 2, &oom);
        sd->cancel_requested = sqlite3_column_int(s, 3);
        store_job_state fs;
        if (store_job_state_parse((const char *)sqlite3_column_text(s, 4), &fs) == 0) {
            sd->finalised = 1;
            sd->state = fs;
        }
        sd->created = sqlite3_column_int64(s, 5);
        sd->finished = sqlite3_column_int64(s, 6);
        sd->report = col_dup(s, 7, &oom);
        sd->accuracy_csv = col_dup(s, 8, &oom);
        sd->orders_csv = col_dup(s, 9, &oom);
        sd->work_precision_svg = col_dup(s, 10, &oom);
        if (oom)
            code = own_fail(err, STORE_ENOMEM, "out of memory reading a study");
    } else if (rc == SQLITE_DONE) {
        code = own_fail(err, STORE_ENOTFOUND, "no such study");
    } else {
        code = sql_fail(st->db, err, rc, "get study");
    }
    sqlite3_reset(s);
    if (code == STORE_OK)
        code = study_runs_locked(st, sd, err);
    if (code == STORE_OK)
        study_derive(sd);
    else
        store_study_fini(sd);
    return code;
}

/* Submit run i of a study (as store_job_submit) and record its job in study_runs: inserted
 * when insert, else updated. *n_new counts new jobs. */
static store_status study_run_submit(store *st, int64_t study_id, size_t i,
                                     const store_study_run_in *run, int insert, size_t queue_max,
                                     size_t *n_new, store_error *err)
{
    if (!key_ok(run->key) || !run->scene || !run->lineage || !run->label)
        return own_fail(err, STORE_EINVAL, "store_study_submit: bad run");
    store_submit_outcome oc;
    store_job job;
    memset(&job, 0, sizeof job);
    store_status code = job_submit_locked(st, run->key, run->scene, run->lineage, queue_max, &oc,
                                          &job, err);
    if (code != STORE_OK)
        return code;
    int64_t job_id = oc == STORE_SUBMIT_CACHED ? 0 : job.id;
    if (oc == STORE_SUBMIT_CREATED)
        ++*n_new;
    store_job_fini(&job);
    sqlite3_stmt *s = stmt_get(st, insert ? S_STUDY_RUN_INSERT : S_STUDY_RUN_SET_JOB);
    int rc = sqlite3_bind_int64(s, 1, study_id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 2, (sqlite3_int64)i);
    if (rc == SQLITE_OK && insert) {
        rc = sqlite3_bind_text(s, 3, run->key, -1, SQLITE_TRANSIENT);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_text(s, 4, run->label, -1, SQLITE_TRANSIENT);
        if (rc == SQLITE_OK)
            rc = job_id ? sqlite3_bind_int64(s, 5, job_id) : sqlite3_bind_null(s, 5);
    } else if (rc == SQLITE_OK) {
        rc = job_id ? sqlite3_bind_int64(s, 3, job_id) : sqlite3_bind_null(s, 3);
    }
    if (rc == SQLITE_OK)
        rc = step_done(s);
    return rc == SQLITE_OK ? STORE_OK : sql_fail(st->db, err, rc, "study run");
}

/* The id of the study with key into *id (0 when there is none). */
static store_status study_find_locked(store *st, const char *key, int64_t *id, store_error *err)
{
    sqlite3_stmt *s = stmt_get(st, S_STUDY_BY_KEY);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_step(s);
    *id = rc == SQLITE_ROW ? sqlite3_column_int64(s, 0) : 0;
    sqlite3_reset(s);
    return rc == SQLITE_ROW || rc == SQLITE_DONE ? STORE_OK
                                                 : sql_fail(st->db, err, rc, "find study");
}

static store_status study_insert_locked(store *st, const char *key, const char *spec,
                                        int64_t *id, store_error *err)
{
    sqlite3_stmt *s = stmt_get(st, S_STUDY_INSERT);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, spec, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 3, store_now_ms());
    if (rc == SQLITE_OK)
        rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) {
        *id = sqlite3_column_int64(s, 0);
        rc = sqlite3_step(s) == SQLITE_DONE ? SQLITE_OK : sqlite3_errcode(st->db);
    }
    sqlite3_reset(s);
    return rc == SQLITE_OK ? STORE_OK : sql_fail(st->db, err, rc, "insert study");
}

store_status store_study_submit(store *st, const char *key, const char *spec,
                                const store_study_run_in *runs, size_t n, size_t queue_max,
                                store_study_outcome *outcome, store_study *study, size_t *n_new,
                                store_error *err)
{
    err_ok(err);
    size_t created = 0;
    if (n_new)
        *n_new = 0;
    if (!st || !key_ok(key) || !spec || (n && !runs) || !outcome || !study)
        return own_fail(err, STORE_EINVAL, "store_study_submit: bad argument");
    memset(study, 0, sizeof *study);
    store_study cur;
    memset(&cur, 0, sizeof cur);
    int64_t id = 0;
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = study_find_locked(st, key, &id, err)) != STORE_OK)
        goto done;
    if (id == 0) {
        if ((code = study_insert_locked(st, key, spec, &id, err)) != STORE_OK)
            goto done;
        for (size_t i = 0; i < n && code == STORE_OK; ++i)
            code = study_run_submit(st, id, i, &runs[i], 1, queue_max, &created, err);
        if (code != STORE_OK)
            goto done;
        *outcome = STORE_STUDY_CREATED;
    } else {
        if ((code = study_get_locked(st, id, 0, &cur, err)) != STORE_OK)
            goto done;
        int open = !store_job_state_is_terminal(cur.state);
        if (open || cur.state == STORE_JOB_COMPLETE) {
            *outcome = STORE_STUDY_EXISTING;
        } else {
            if (cur.n_runs != n) {
                code = own_fail(err, STORE_EINVAL, "store_study_submit: the runs differ from "
                                                   "the stored study's");
                goto done;
            }
            for (size_t i = 0; i < n && code == STORE_OK; ++i)
                if (cur.runs[i].state != STORE_JOB_COMPLETE)
                    code = study_run_submit(st, id, i, &runs[i], 0, queue_max, &created, err);
            if (code != STORE_OK)
                goto done;
            sqlite3_stmt *s = stmt_get(st, S_STUDY_REOPEN);
            int rc = sqlite3_bind_int64(s, 1, id);
            if (rc == SQLITE_OK)
                rc = step_done(s);
            if (rc != SQLITE_OK) {
                code = sql_fail(st->db, err, rc, "reopen study");
                goto done;
            }
            *outcome = STORE_STUDY_REOPENED;
        }
    }
    if ((code = study_get_locked(st, id, 0, study, err)) != STORE_OK)
        goto done;
    code = tx_commit(st, err);
    if (code != STORE_OK)
        store_study_fini(study);
done:
    store_study_fini(&cur);
    if (code != STORE_OK)
        tx_rollback(st);
    else if (n_new)
        *n_new = created;
    return code;
}

store_status store_study_get(store *st, int64_t id, int with_outputs, store_study *study,
                             store_error *err)
{
    err_ok(err);
    if (!st || !study)
        return own_fail(err, STORE_EINVAL, "store_study_get: bad argument");
    /* One read snapshot: the study row and its runs' jobs and results agree. */
    int rc = sqlite3_exec(st->db, "BEGIN", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "begin");
    store_status code = study_get_locked(st, id, with_outputs, study, err);
    (void)sqlite3_exec(st->db, code == STORE_OK ? "COMMIT" : "ROLLBACK", NULL, NULL, NULL);
    return code;
}

/* One record of a list walk: read id, hand it to the caller's callback, release it. */
typedef store_status (*visit_fn)(store *st, int64_t id, void *user, int *stop, store_error *err);

/* The list of studies or chains (statement which: ids > ?1, at most ?2): the page's ids first,
 * then each record (its statements are reset per record), in one read snapshot. */
static store_status list_walk(store *st, int which, int64_t after_id, size_t limit,
                              visit_fn visit, void *user, size_t *n_seen, store_error *err)
{
    err_ok(err);
    if (n_seen)
        *n_seen = 0;
    if (!st || limit == 0 || limit > LIST_PAGE_MAX)
        return own_fail(err, STORE_EINVAL, "list: bad argument");
    int rc = sqlite3_exec(st->db, "BEGIN", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "begin");
    int64_t ids[LIST_PAGE_MAX];
    size_t n_ids = 0, n = 0;
    sqlite3_stmt *s = stmt_get(st, which);
    rc = sqlite3_bind_int64(s, 1, after_id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 2, (sqlite3_int64)limit);
    while (rc == SQLITE_OK && (rc = sqlite3_step(s)) == SQLITE_ROW && n_ids < limit) {
        ids[n_ids++] = sqlite3_column_int64(s, 0);
        rc = SQLITE_OK;
    }
    sqlite3_reset(s);
    store_status code = STORE_OK;
    if (rc != SQLITE_OK && rc != SQLITE_DONE && rc != SQLITE_ROW)
        code = sql_fail(st->db, err, rc, "list");
    for (size_t i = 0; code == STORE_OK && i < n_ids; ++i) {
        int stop = 0;
        code = visit(st, ids[i], user, &stop, err);
        n += code == STORE_OK;
        if (stop)
            break;
    }
    (void)sqlite3_exec(st->db, code == STORE_OK ? "COMMIT" : "ROLLBACK", NULL, NULL, NULL);
    if (n_seen)
        *n_seen = n;
    return code;
}

typedef struct {
    store_study_fn fn;
    void *user;
} study_visit_ctx;

static store_status study_visit(store *st, int64_t id, void *user, int *stop, store_error *err)
{
    study_visit_ctx *c = user;
    store_study sd;
    store_status code = study_get_locked(st, id, 0, &sd, err);
    if (code == STORE_OK) {
        *stop = c->fn(c->user, &sd);
        store_study_fini(&sd);
    }
    return code;
}

store_status store_study_list(store *st, int64_t after_id, size_t limit, store_study_fn fn,
                              void *user, size_t *n_seen, store_error *err)
{
    if (!fn)
        return own_fail(err, STORE_EINVAL, "store_study_list: bad argument");
    study_visit_ctx c = {fn, user};
    return list_walk(st, S_STUDY_LIST, after_id, limit, study_visit, &c, n_seen, err);
}

/* Whether another open study shares job_id. */
static store_status job_shared_locked(store *st, int64_t job_id, int64_t study_id, int *shared,
                                      store_error *err)
{
    sqlite3_stmt *s = stmt_get(st, S_STUDY_JOB_SHARED);
    int rc = sqlite3_bind_int64(s, 1, job_id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 2, study_id);
    sqlite3_int64 v = 0;
    if (rc == SQLITE_OK)
        rc = step_int64(s, 0, &v);
    *shared = v > 0;
    return rc == SQLITE_OK ? STORE_OK : sql_fail(st->db, err, rc, "shared job");
}

store_status store_study_cancel(store *st, int64_t id, store_study *study, store_error *err)
{
    err_ok(err);
    if (!st)
        return own_fail(err, STORE_EINVAL, "store_study_cancel: bad argument");
    store_study cur;
    memset(&cur, 0, sizeof cur);
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = study_get_locked(st, id, 0, &cur, err)) != STORE_OK)
        goto done;
    if (store_job_state_is_terminal(cur.state)) {
        char msg[96];
        snprintf(msg, sizeof msg, "study %lld is already %s", (long long)id,
                 store_job_state_name(cur.state));
        code = own_fail(err, STORE_ECONFLICT, msg);
        goto done;
    }
    sqlite3_stmt *s = stmt_get(st, S_STUDY_CANCEL);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = step_done(s);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "cancel study");
        goto done;
    }
    for (size_t i = 0; i < cur.n_runs; ++i) {
        const store_study_run *r = &cur.runs[i];
        int queued = r->state == STORE_JOB_QUEUED;
        if (!r->job_id || (!queued && r->state != STORE_JOB_RUNNING))
            continue;
        int shared = 0;
        if ((code = job_shared_locked(st, r->job_id, id, &shared, err)) != STORE_OK)
            goto done;
        if (shared)
            continue;
        s = stmt_get(st, queued ? S_JOB_CANCEL_QUEUED : S_JOB_CANCEL_RUNNING);
        rc = sqlite3_bind_int64(s, 1, r->job_id);
        if (rc == SQLITE_OK && queued)
            rc = sqlite3_bind_int64(s, 2, store_now_ms());
        if (rc == SQLITE_OK)
            rc = step_done(s);
        if (rc != SQLITE_OK) {
            code = sql_fail(st->db, err, rc, "cancel run");
            goto done;
        }
    }
    store_study_fini(&cur);
    if ((code = study_get_locked(st, id, 0, &cur, err)) != STORE_OK)
        goto done;
    code = tx_commit(st, err);
done:
    if (code != STORE_OK)
        tx_rollback(st);
    if (code == STORE_OK && study)
        *study = cur;
    else
        store_study_fini(&cur);
    return code;
}

store_status store_study_finalise(store *st, int64_t id, store_job_state state, const char *report,
                                  const char *accuracy_csv, const char *orders_csv,
                                  const char *work_precision_svg, store_error *err)
{
    err_ok(err);
    if (!st || !store_job_state_is_terminal(state))
        return own_fail(err, STORE_EINVAL, "store_study_finalise: bad argument");
    store_study cur;
    memset(&cur, 0, sizeof cur);
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = study_get_locked(st, id, 0, &cur, err)) != STORE_OK)
        goto done;
    if (cur.finalised || cur.state != state) {
        char msg[128];
        snprintf(msg, sizeof msg, "study %lld is %s%s, not %s", (long long)id,
                 cur.finalised ? "already " : "", store_job_state_name(cur.state),
                 store_job_state_name(state));
        code = own_fail(err, STORE_ECONFLICT, msg);
        goto done;
    }
    sqlite3_stmt *s = stmt_get(st, S_STUDY_FINALISE);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, store_job_state_name(state), -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 3, cur.finished);
    if (rc == SQLITE_OK)
        rc = bind_text(s, 4, report);
    if (rc == SQLITE_OK)
        rc = bind_text(s, 5, accuracy_csv);
    if (rc == SQLITE_OK)
        rc = bind_text(s, 6, orders_csv);
    if (rc == SQLITE_OK)
        rc = bind_text(s, 7, work_precision_svg);
    if (rc == SQLITE_OK)
        rc = step_done(s);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "finalise study");
        goto done;
    }
    code = tx_commit(st, err);
done:
    store_study_fini(&cur);
    if (code != STORE_OK)
        tx_rollback(st);
    return code;
}

/* ---------------------------------------------------------------------------------------------
 * Chains.
 * ------------------------------------------------------------------------------------------- */
void store_chain_fini(store_chain *c)
{
    if (!c)
        return;
    for (size_t i = 0; c->runs && i < c->n_runs; ++i) {
        free(c->runs[i].label);
        free(c->runs[i].error_code);
        free(c->runs[i].result_status);
    }
    free(c->runs);
    free(c->spec);
    memset(c, 0, sizeof *c);
}

/* The chain's state from its steps (rule in store.h). */
static void chain_derive(store_chain *c)
{
    c->n_done = 0;
    c->failed_step = -1;
    c->finished = 0;
    while (c->n_done < c->n_runs && c->runs[c->n_done].state == STORE_JOB_COMPLETE)
        ++c->n_done;
    int64_t last = c->n_runs ? c->runs[c->n_runs - 1].finished : 0;
    if (c->n_done < c->n_runs) {
        const store_study_run *r = &c->runs[c->n_done];
        if (store_job_state_is_terminal(r->state)) {
            c->failed_step = (long)c->n_done;
            c->state = c->cancel_requested ? STORE_JOB_CANCELED : r->state;
            c->finished = r->finished ? r->finished : c->created;
        } else {
            c->state = r->state == STORE_JOB_QUEUED && c->n_runs == 1 ? STORE_JOB_QUEUED
                                                                      : STORE_JOB_RUNNING;
        }
        return;
    }
    if (c->n_done == c->n_steps) {
        c->state = STORE_JOB_COMPLETE;
        c->finished = last ? last : c->created;
    } else if (c->cancel_requested) {
        c->state = STORE_JOB_CANCELED;
        c->finished = last ? last : c->created;
    } else {
        c->state = c->n_runs ? STORE_JOB_RUNNING : STORE_JOB_QUEUED;
    }
}

static store_status chain_get_locked(store *st, int64_t id, store_chain *c, store_error *err)
{
    memset(c, 0, sizeof *c);
    sqlite3_stmt *s = stmt_get(st, S_CHAIN_GET);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "bind");
    store_status code = STORE_OK;
    int oom = 0;
    rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) {
        c->id = sqlite3_column_int64(s, 0);
        copy_key(c->key, sqlite3_column_text(s, 1));
        c->spec = col_dup(s, 2, &oom);
        c->n_steps = (size_t)sqlite3_column_int64(s, 3);
        c->cancel_requested = sqlite3_column_int(s, 4);
        c->created = sqlite3_column_int64(s, 5);
        if (oom)
            code = own_fail(err, STORE_ENOMEM, "out of memory reading a chain");
    } else if (rc == SQLITE_DONE) {
        code = own_fail(err, STORE_ENOTFOUND, "no such chain");
    } else {
        code = sql_fail(st->db, err, rc, "get chain");
    }
    sqlite3_reset(s);
    if (code == STORE_OK)
        code = runs_read_locked(st, S_CHAIN_STEPS, id, &c->runs, &c->n_runs, err);
    if (code == STORE_OK)
        chain_derive(c);
    else
        store_chain_fini(c);
    return code;
}

/* Run a one-shot statement bound to (id) or (id, idx). */
static store_status chain_exec(store *st, int which, int64_t id, int64_t idx, int with_idx,
                               const char *what, store_error *err)
{
    sqlite3_stmt *s = stmt_get(st, which);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK && with_idx)
        rc = sqlite3_bind_int64(s, 2, idx);
    if (rc == SQLITE_OK)
        rc = step_done(s);
    return rc == SQLITE_OK ? STORE_OK : sql_fail(st->db, err, rc, what);
}

store_status store_chain_submit(store *st, const char *key, const char *spec, size_t n_steps,
                                store_study_outcome *outcome, store_chain *chain,
                                store_error *err)
{
    err_ok(err);
    if (!st || !key_ok(key) || !spec || n_steps == 0 || !outcome || !chain)
        return own_fail(err, STORE_EINVAL, "store_chain_submit: bad argument");
    memset(chain, 0, sizeof *chain);
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    int64_t id = 0;
    sqlite3_stmt *s = stmt_get(st, S_CHAIN_BY_KEY);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_step(s);
    id = rc == SQLITE_ROW ? sqlite3_column_int64(s, 0) : 0;
    sqlite3_reset(s);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
        code = sql_fail(st->db, err, rc, "find chain");
        goto done;
    }
    if (id == 0) {
        s = stmt_get(st, S_CHAIN_INSERT);
        rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_text(s, 2, spec, -1, SQLITE_TRANSIENT);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_int64(s, 3, (sqlite3_int64)n_steps);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_int64(s, 4, store_now_ms());
        if (rc == SQLITE_OK)
            rc = sqlite3_step(s);
        if (rc == SQLITE_ROW) {
            id = sqlite3_column_int64(s, 0);
            rc = sqlite3_step(s) == SQLITE_DONE ? SQLITE_OK : sqlite3_errcode(st->db);
        }
        sqlite3_reset(s);
        if (rc != SQLITE_OK) {
            code = sql_fail(st->db, err, rc, "insert chain");
            goto done;
        }
        *outcome = STORE_STUDY_CREATED;
    } else {
        store_chain cur;
        if ((code = chain_get_locked(st, id, &cur, err)) != STORE_OK)
            goto done;
        /* A wall-budget end is not deterministic either (docs/cache.md): run it again. */
        const char *why = cur.failed_step >= 0 ? cur.runs[cur.failed_step].result_status : NULL;
        int reopen = cur.state == STORE_JOB_CANCELED || cur.state == STORE_JOB_SYSTEM_ERROR ||
                     (why && strcmp(why, "wall_budget") == 0);
        size_t from = cur.failed_step >= 0 ? (size_t)cur.failed_step : cur.n_runs;
        store_chain_fini(&cur);
        *outcome = STORE_STUDY_EXISTING;
        if (reopen) {
            code = chain_exec(st, S_CHAIN_REOPEN, id, 0, 0, "reopen chain", err);
            if (code == STORE_OK)
                code = chain_exec(st, S_CHAIN_TRUNCATE, id, (int64_t)from, 1, "reopen chain",
                                  err);
            if (code != STORE_OK)
                goto done;
            *outcome = STORE_STUDY_REOPENED;
        }
    }
    if ((code = chain_get_locked(st, id, chain, err)) != STORE_OK)
        goto done;
    code = tx_commit(st, err);
    if (code != STORE_OK)
        store_chain_fini(chain);
done:
    if (code != STORE_OK)
        tx_rollback(st);
    return code;
}

store_status store_chain_step_submit(store *st, int64_t id, size_t idx, const char *key,
                                     const char *scene, const char *lineage, const char *label,
                                     size_t queue_max, int *new_job, store_error *err)
{
    err_ok(err);
    if (new_job)
        *new_job = 0;
    if (!st || !key_ok(key) || !scene || !lineage || !label)
        return own_fail(err, STORE_EINVAL, "store_chain_step_submit: bad argument");
    store_chain cur;
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = chain_get_locked(st, id, &cur, err)) != STORE_OK)
        goto done;
    int ready = !cur.cancel_requested && idx == cur.n_runs && idx < cur.n_steps &&
                (idx == 0 || cur.runs[idx - 1].state == STORE_JOB_COMPLETE);
    store_chain_fini(&cur);
    if (!ready) {
        code = own_fail(err, STORE_ECONFLICT, "the chain is not waiting for this step");
        goto done;
    }
    store_submit_outcome oc;
    store_job job;
    memset(&job, 0, sizeof job);
    code = job_submit_locked(st, key, scene, lineage, queue_max, &oc, &job, err);
    if (code != STORE_OK)
        goto done;
    int64_t job_id = oc == STORE_SUBMIT_CACHED ? 0 : job.id;
    store_job_fini(&job);
    sqlite3_stmt *s = stmt_get(st, S_CHAIN_STEP_INSERT);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 2, (sqlite3_int64)idx);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 3, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 4, label, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = job_id ? sqlite3_bind_int64(s, 5, job_id) : sqlite3_bind_null(s, 5);
    if (rc == SQLITE_OK)
        rc = step_done(s);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "chain step");
        goto done;
    }
    code = tx_commit(st, err);
    if (code == STORE_OK && new_job)
        *new_job = oc == STORE_SUBMIT_CREATED;
done:
    if (code != STORE_OK)
        tx_rollback(st);
    return code;
}

store_status store_chain_get(store *st, int64_t id, store_chain *chain, store_error *err)
{
    err_ok(err);
    if (!st || !chain)
        return own_fail(err, STORE_EINVAL, "store_chain_get: bad argument");
    int rc = sqlite3_exec(st->db, "BEGIN", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "begin");
    store_status code = chain_get_locked(st, id, chain, err);
    (void)sqlite3_exec(st->db, code == STORE_OK ? "COMMIT" : "ROLLBACK", NULL, NULL, NULL);
    return code;
}

typedef struct {
    store_chain_fn fn;
    void *user;
} chain_visit_ctx;

static store_status chain_visit(store *st, int64_t id, void *user, int *stop, store_error *err)
{
    chain_visit_ctx *v = user;
    store_chain c;
    store_status code = chain_get_locked(st, id, &c, err);
    if (code == STORE_OK) {
        *stop = v->fn(v->user, &c);
        store_chain_fini(&c);
    }
    return code;
}

store_status store_chain_list(store *st, int64_t after_id, size_t limit, store_chain_fn fn,
                              void *user, size_t *n_seen, store_error *err)
{
    if (!fn)
        return own_fail(err, STORE_EINVAL, "store_chain_list: bad argument");
    chain_visit_ctx c = {fn, user};
    return list_walk(st, S_CHAIN_LIST, after_id, limit, chain_visit, &c, n_seen, err);
}

store_status store_chain_open_ids(store *st, int64_t *ids, size_t cap, size_t *n,
                                  store_error *err)
{
    err_ok(err);
    if (!st || !ids || !n || cap == 0)
        return own_fail(err, STORE_EINVAL, "store_chain_open_ids: bad argument");
    sqlite3_stmt *s = stmt_get(st, S_CHAIN_OPEN);
    int rc = sqlite3_bind_int64(s, 1, (sqlite3_int64)cap);
    *n = 0;
    while (rc == SQLITE_OK && (rc = sqlite3_step(s)) == SQLITE_ROW && *n < cap) {
        ids[(*n)++] = sqlite3_column_int64(s, 0);
        rc = SQLITE_OK;
    }
    sqlite3_reset(s);
    return rc == SQLITE_OK || rc == SQLITE_DONE || rc == SQLITE_ROW
               ? STORE_OK
               : sql_fail(st->db, err, rc, "open chains");
}

store_status store_chain_cancel(store *st, int64_t id, store_chain *chain, store_error *err)
{
    err_ok(err);
    if (!st)
        return own_fail(err, STORE_EINVAL, "store_chain_cancel: bad argument");
    store_chain cur;
    memset(&cur, 0, sizeof cur);
    store_status code = tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = chain_get_locked(st, id, &cur, err)) != STORE_OK)
        goto done;
    if (store_job_state_is_terminal(cur.state)) {
        char msg[96];
        snprintf(msg, sizeof msg, "chain %lld is already %s", (long long)id,
                 store_job_state_name(cur.state));
        code = own_fail(err, STORE_ECONFLICT, msg);
        goto done;
    }
    if ((code = chain_exec(st, S_CHAIN_CANCEL, id, 0, 0, "cancel chain", err)) != STORE_OK)
        goto done;
    const store_study_run *r = cur.n_runs ? &cur.runs[cur.n_runs - 1] : NULL;
    int queued = r && r->state == STORE_JOB_QUEUED;
    if (r && r->job_id && (queued || r->state == STORE_JOB_RUNNING)) {
        sqlite3_stmt *s = stmt_get(st, S_CHAIN_JOB_SHARED);
        int rc = sqlite3_bind_int64(s, 1, r->job_id);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_int64(s, 2, id);
        sqlite3_int64 shared = 0;
        if (rc == SQLITE_OK)
            rc = step_int64(s, 0, &shared);
        if (rc == SQLITE_OK && shared == 0) {
            s = stmt_get(st, queued ? S_JOB_CANCEL_QUEUED : S_JOB_CANCEL_RUNNING);
            rc = sqlite3_bind_int64(s, 1, r->job_id);
            if (rc == SQLITE_OK && queued)
                rc = sqlite3_bind_int64(s, 2, store_now_ms());
            if (rc == SQLITE_OK)
                rc = step_done(s);
        }
        if (rc != SQLITE_OK) {
            code = sql_fail(st->db, err, rc, "cancel step");
            goto done;
        }
    }
    store_chain_fini(&cur);
    if ((code = chain_get_locked(st, id, &cur, err)) != STORE_OK)
        goto done;
    code = tx_commit(st, err);
done:
    if (code != STORE_OK)
        tx_rollback(st);
    if (code == STORE_OK && chain)
        *chain = cur;
    else
        store_chain_fini(&cur);
    return code;
}

/* ---------------------------------------------------------------------------------------------
 * Maintenance.
 * ------------------------------------------------------------------------------------------- */
/* Step a prepared one-row statement and read an integer column. */
static int step_int64(sqlite3_stmt *s, int col, sqlite3_int64 *out)
{
    int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) {
        *out = sqlite3_column_int64(s, col);
        rc = SQLITE_OK;
    }
    sqlite3_reset(s);
    return rc;
}

store_status store_get_stats(store *st, store_stats *stats, store_error *err)
{
    err_ok(err);
    if (!st || !stats)
        return own_fail(err, STORE_EINVAL, "store_get_stats: bad argument");
    memset(stats, 0, sizeof *stats);
    stats->schema_version = STORE_SCHEMA_VERSION;
    /* One read transaction so the figures are one snapshot. */
    int rc = sqlite3_exec(st->db, "BEGIN", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "begin");
    store_status code = STORE_OK;
    sqlite3_stmt *s = stmt_get(st, S_STATS_JOBS);
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
        store_job_state state;
        if (store_job_state_parse((const char *)sqlite3_column_text(s, 0), &state) == 0)
            stats->jobs[state] = (size_t)sqlite3_column_int64(s, 1);
    }
    sqlite3_reset(s);
    if (rc != SQLITE_DONE) {
        code = sql_fail(st->db, err, rc, "job stats");
        goto done;
    }
    s = stmt_get(st, S_STATS_RES);
    rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) {
        stats->results = (size_t)sqlite3_column_int64(s, 0);
        stats->results_ok = (size_t)sqlite3_column_int64(s, 1);
        stats->waveform_bytes = (uint64_t)sqlite3_column_int64(s, 2);
        rc = SQLITE_OK;
    }
    sqlite3_reset(s);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "result stats");
        goto done;
    }
    sqlite3_int64 pages = 0, page_size = 0;
    rc = step_int64(stmt_get(st, S_PAGE_COUNT), 0, &pages);
    if (rc == SQLITE_OK)
        rc = step_int64(stmt_get(st, S_PAGE_SIZE), 0, &page_size);
    if (rc != SQLITE_OK) {
        code = sql_fail(st->db, err, rc, "page count");
        goto done;
    }
    stats->file_bytes = (uint64_t)pages * (uint64_t)page_size;
done:
    (void)sqlite3_exec(st->db, code == STORE_OK ? "COMMIT" : "ROLLBACK", NULL, NULL, NULL);
    return code;
}

store_status store_queue_length(store *st, size_t *n, store_error *err)
{
    err_ok(err);
    if (!st || !n)
        return own_fail(err, STORE_EINVAL, "store_queue_length: bad argument");
    sqlite3_int64 v = 0;
    int rc = step_int64(stmt_get(st, S_JOB_NQUEUED), 0, &v);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "queue length");
    *n = (size_t)v;
    return STORE_OK;
}

/* Count the rows one merge statement touched. */
static store_status merge_exec(store *st, const char *sql, size_t *count, store_error *err)
{
    int rc = sqlite3_exec(st->db, sql, NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "merge");
    if (count)
        *count = (size_t)sqlite3_changes(st->db);
    return STORE_OK;
}

/* "file:" URI of a path opened read-only: every byte outside [A-Za-z0-9/._~-] percent-encoded,
 * so that '?', '#' and '%' in a file name are part of the name (sqlite3_free the result). */
static char *readonly_uri(const char *path)
{
    static const char hex[] = "0123456789ABCDEF";
    size_t n = strlen(path);
    char *uri = sqlite3_malloc64(5 + 3 * (sqlite3_uint64)n + 9 + 1);
    if (!uri)
        return NULL;
    char *p = uri;
    memcpy(p, "file:", 5);
    p += 5;
    for (const unsigned char *c = (const unsigned char *)path; *c; ++c) {
        if ((*c >= 'A' && *c <= 'Z') || (*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') ||
            *c == '/' || *c == '.' || *c == '_' || *c == '~' || *c == '-') {
            *p++ = (char)*c;
        } else {
            *p++ = '%';
            *p++ = hex[*c >> 4];
            *p++ = hex[*c & 15];
        }
    }
    memcpy(p, "?mode=ro", 9);
    return uri;
}

/* Decode every row of merge_src.results through the codec (store_result_check). STORE_OK, or
 * STORE_EINVAL naming the first bad row's key and the count of bad rows. */
static store_status merge_check_rows(store *st, store_error *err)
{
    sqlite3_stmt *sel = NULL;
    int rc = sqlite3_prepare_v2(st->db,
                                "SELECT " RES_COLS ", waveform FROM merge_src.results ORDER BY key",
                                -1, &sel, NULL);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "merge check");
    store_status code = STORE_OK;
    size_t bad = 0, rows = 0;
    char first[sizeof err->message] = "";
    while (code == STORE_OK && (rc = sqlite3_step(sel)) == SQLITE_ROW) {
        store_result row;
        code = result_from_row(sel, &row, err);
        if (code != STORE_OK)
            break;
        ++rows;
        arch_error aerr;
        arch_error_clear(&aerr);
        arch_status ar = store_result_check(&row, &aerr);
        if (ar == ARCH_ENOMEM) {
            code = own_fail(err, STORE_ENOMEM, "out of memory checking a merged row");
        } else if (ar != ARCH_OK && bad++ == 0) {
            snprintf(first, sizeof first, "row %s: %.60s%s%.120s", row.key, aerr.field,
                     aerr.field[0] ? ": " : "", aerr.message);
        }
        store_result_fini(&row);
    }
    if (code == STORE_OK && rc != SQLITE_DONE)
        code = sql_fail(st->db, err, rc, "merge check");
    sqlite3_finalize(sel);
    if (code == STORE_OK && bad > 0) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "%zu of %zu rows do not decode, nothing merged; %.180s", bad,
                 rows, first);
        code = own_fail(err, STORE_EINVAL, msg);
    }
    return code;
}

store_status store_merge(store *st, const char *other_path, store_merge_stats *ms, store_error *err)
{
    err_ok(err);
    if (!st || !other_path || !ms)
        return own_fail(err, STORE_EINVAL, "store_merge: bad argument");
    memset(ms, 0, sizeof *ms);

    /* Check the other file through the public path: opens read-only, refuses other schemas. */
    store *other = NULL;
    store_config ocfg = {.path = other_path, .read_only = 1};
    store_status code = store_open(&ocfg, &other, err);
    store_close(other);
    if (code != STORE_OK)
        return code;

    char *uri = readonly_uri(other_path);
    if (!uri)
        return own_fail(err, STORE_ENOMEM, "store_merge: out of memory");
    sqlite3_stmt *att = NULL;
    int rc = sqlite3_prepare_v2(st->db, "ATTACH DATABASE ?1 AS merge_src", -1, &att, NULL);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(att, 1, uri, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_step(att) == SQLITE_DONE ? SQLITE_OK : sqlite3_errcode(st->db);
    sqlite3_finalize(att);
    sqlite3_free(uri);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "attach");

    size_t total = 0, ours_before = 0;
    code = tx_begin(st, err);
    if (code != STORE_OK)
        goto detach;
    {
        sqlite3_stmt *cnt = NULL;
        sqlite3_int64 v = 0;
        rc = sqlite3_prepare_v2(st->db,
                                "SELECT count(*) FROM merge_src.results WHERE key IN "
                                "(SELECT key FROM main.results)",
                                -1, &cnt, NULL);
        if (rc == SQLITE_OK)
            rc = step_int64(cnt, 0, &v);
        sqlite3_finalize(cnt);
        if (rc != SQLITE_OK) {
            code = sql_fail(st->db, err, rc, "merge count");
            goto rollback;
        }
        ours_before = (size_t)v;
    }
    code = merge_check_rows(st, err);
    if (code != STORE_OK)
        goto rollback;
    code = merge_exec(st,
                      "UPDATE main.results AS r SET scene = o.scene, model_version = "
                      "o.model_version, lineage = o.lineage, status = o.status, error = o.error, "
                      "S = o.S, rho = o.rho, M = o.M, kappa_c = o.kappa_c, metrics = o.metrics, "
                      "cost = o.cost, waveform_format = o.waveform_format, waveform = o.waveform, "
                      "created = o.created, t_final = o.t_final, final_state = o.final_state, "
                      "extra = o.extra "
                      "FROM merge_src.results AS o "
                      "WHERE r.key = o.key AND r.status <> 'ok' AND o.status = 'ok'",
                      &ms->replaced, err);
    if (code != STORE_OK)
        goto rollback;
    code = merge_exec(st,
                      "INSERT INTO main.results (" RES_COLS ", waveform) SELECT " RES_COLS
                      ", waveform FROM merge_src.results WHERE key NOT IN "
                      "(SELECT key FROM main.results)",
                      &total, err);
    if (code != STORE_OK)
        goto rollback;
    ms->inserted = total;
    ms->kept = ours_before - ms->replaced;
    code = tx_commit(st, err);
    if (code == STORE_OK)
        goto detach;
rollback:
    tx_rollback(st);
    memset(ms, 0, sizeof *ms);
detach:
    rc = sqlite3_exec(st->db, "DETACH DATABASE merge_src", NULL, NULL, NULL);
    if (rc != SQLITE_OK && code == STORE_OK)
        code = sql_fail(st->db, err, rc, "detach");
    return code;
}

store_status store_vacuum(store *st, store_error *err)
{
    err_ok(err);
    if (!st)
        return own_fail(err, STORE_EINVAL, "store_vacuum: bad argument");
    int rc = sqlite3_exec(st->db, "VACUUM", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "vacuum");
    rc = sqlite3_wal_checkpoint_v2(st->db, NULL, SQLITE_CHECKPOINT_TRUNCATE, NULL, NULL);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "checkpoint");
    return STORE_OK;
}

store_status store_check(store *st, store_error *err)
{
    err_ok(err);
    if (!st)
        return own_fail(err, STORE_EINVAL, "store_check: bad argument");
    char first[200];
    int rc = pragma_text(st->db, "PRAGMA integrity_check", first, sizeof first);
    if (rc != SQLITE_OK)
        return sql_fail(st->db, err, rc, "integrity_check");
    if (strcmp(first, "ok") != 0)
        return own_fail(err, STORE_ESQL, first);
    return STORE_OK;
}
