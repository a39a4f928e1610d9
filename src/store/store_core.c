/*
 * store_core.c — what every part of the store stands on: the status and job-state vocabulary,
 * the error record, the row loop and the transactions (declarations in store_int.h, public
 * contracts in store.h).
 *
 * DESIGN
 *   Every rc is checked; on failure the message is copied out of sqlite3_errmsg before anything
 *   else touches the connection (store_rows fails before it resets). Each public function either
 *   runs one statement (atomic by itself) or wraps its statements in BEGIN IMMEDIATE … COMMIT,
 *   so that a writer takes the write lock before it reads and never has to upgrade a read
 *   snapshot (which, in WAL mode, can fail with SQLITE_BUSY_SNAPSHOT regardless of the busy
 *   timeout); readers that need several statements to agree take one BEGIN … COMMIT snapshot.
 */
#define _POSIX_C_SOURCE 200809L
#include "store_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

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

/* ---------------------------------------------------------------------------------------------
 * Errors.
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

store_status store_sql_fail(sqlite3 *db, store_error *err, int rc, const char *what)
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

store_status store_fail(store_error *err, store_status code, const char *message)
{
    if (err) {
        err->code = code;
        err->sqlite_rc = 0;
        snprintf(err->message, sizeof err->message, "%s", message);
    }
    return code;
}

store_status store_fail_ended(store_error *err, const char *what, int64_t id, store_job_state state)
{
    char msg[96];
    snprintf(msg, sizeof msg, "%s %lld is already %s", what, (long long)id,
             store_job_state_name(state));
    return store_fail(err, STORE_ECONFLICT, msg);
}

void store_err_clear(store_error *err)
{
    if (err) {
        err->code = STORE_OK;
        err->sqlite_rc = 0;
        err->message[0] = '\0';
    }
}

/* ---------------------------------------------------------------------------------------------
 * Statements and rows.
 * ------------------------------------------------------------------------------------------- */
sqlite3_stmt *store_stmt(store *st, int which)
{
    sqlite3_stmt *s = st->stmt[which];
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    return s;
}

int store_step_done(sqlite3_stmt *s)
{
    int rc = sqlite3_step(s);
    sqlite3_reset(s);
    return rc == SQLITE_DONE ? SQLITE_OK : rc;
}

int store_bind_text(sqlite3_stmt *s, int i, const char *text)
{
    return text ? sqlite3_bind_text(s, i, text, -1, SQLITE_TRANSIENT) : sqlite3_bind_null(s, i);
}

char *store_col_dup(sqlite3_stmt *s, int i, int *oom)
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

void store_copy_key(char dst[65], const unsigned char *src)
{
    snprintf(dst, 65, "%s", src ? (const char *)src : "");
}

int store_key_ok(const char *key)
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

store_status store_rows(sqlite3_stmt *s, store_row_fn row, void *user, size_t *n_rows,
                        const char *what, store_error *err)
{
    store_status code = STORE_OK;
    size_t n = 0;
    int rc = SQLITE_DONE, stop = 0;
    while (!stop && (rc = sqlite3_step(s)) == SQLITE_ROW) {
        if (row && (code = row(s, user, &stop, err)) != STORE_OK)
            break;
        ++n;
    }
    if (code == STORE_OK && !stop && rc != SQLITE_DONE)
        code = store_sql_fail(sqlite3_db_handle(s), err, rc, what);
    sqlite3_reset(s);
    if (n_rows)
        *n_rows = n;
    return code;
}

typedef struct {
    store_row_fn row;
    void *user;
    size_t seen;
} first_row_ctx;

/* Hand the first row to the caller's reader and step over the rest. */
static store_status first_row(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    first_row_ctx *c = user;
    if (c->seen)
        return STORE_OK;
    store_status code = c->row ? c->row(s, c->user, stop, err) : STORE_OK;
    c->seen = code == STORE_OK;
    *stop = 0; /* step on to SQLITE_DONE */
    return code;
}

store_status store_row(sqlite3_stmt *s, store_row_fn row, void *user, int *found, const char *none,
                       const char *what, store_error *err)
{
    first_row_ctx c = {row, user, 0};
    store_status code = store_rows(s, first_row, &c, NULL, what, err);
    if (found)
        *found = c.seen != 0;
    if (code == STORE_OK && !c.seen && none)
        code = store_fail(err, STORE_ENOTFOUND, none);
    return code;
}

store_status store_read_int64(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    (void)err;
    *(int64_t *)user = sqlite3_column_int64(s, 0);
    return STORE_OK;
}

store_status store_row_int64(sqlite3_stmt *s, int64_t *out, const char *none, const char *what,
                             store_error *err)
{
    return store_row(s, store_read_int64, out, NULL, none, what, err);
}

store_status store_exec_ids(store *st, int which, int n_ids, int64_t id1, int64_t id2,
                            const char *what, store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, which);
    int rc = sqlite3_bind_int64(s, 1, id1);
    if (rc == SQLITE_OK && n_ids > 1)
        rc = sqlite3_bind_int64(s, 2, id2);
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    return rc == SQLITE_OK ? STORE_OK : store_sql_fail(st->db, err, rc, what);
}

store_status store_sql_rows(sqlite3 *db, const char *sql, store_row_fn row, void *user,
                            size_t *n_rows, const char *what, store_error *err)
{
    if (n_rows)
        *n_rows = 0;
    sqlite3_stmt *s = NULL;
    int rc = sqlite3_prepare_v2(db, sql, -1, &s, NULL);
    store_status code = rc == SQLITE_OK ? store_rows(s, row, user, n_rows, what, err)
                                        : store_sql_fail(db, err, rc, what);
    sqlite3_finalize(s);
    return code;
}

typedef struct {
    int64_t *ids;
    size_t cap, n;
} ids_ctx;

static store_status read_id(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)err;
    ids_ctx *c = user;
    c->ids[c->n++] = sqlite3_column_int64(s, 0);
    *stop = c->n == c->cap;
    return STORE_OK;
}

store_status store_read_ids(sqlite3_stmt *s, int64_t *ids, size_t cap, size_t *n, const char *what,
                            store_error *err)
{
    ids_ctx c = {ids, cap, 0};
    store_status code = cap ? store_rows(s, read_id, &c, NULL, what, err) : STORE_OK;
    if (!cap)
        sqlite3_reset(s);
    *n = c.n;
    return code;
}

typedef struct {
    char *out;
    size_t cap;
} text_ctx;

/* The first row's text column 0 into the caller's buffer; the rest are not read. */
static store_status read_text(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)err;
    text_ctx *c = user;
    const unsigned char *t = sqlite3_column_text(s, 0);
    snprintf(c->out, c->cap, "%s", t ? (const char *)t : "");
    *stop = 1;
    return STORE_OK;
}

store_status store_pragma_text(sqlite3 *db, const char *sql, char *out, size_t cap,
                               const char *what, store_error *err)
{
    text_ctx c = {out, cap};
    out[0] = '\0';
    return store_sql_rows(db, sql, read_text, &c, NULL, what, err);
}

/* ---------------------------------------------------------------------------------------------
 * Transactions.
 * ------------------------------------------------------------------------------------------- */
store_status store_tx_begin(store *st, store_error *err)
{
    int rc = store_step_done(store_stmt(st, S_BEGIN));
    return rc == SQLITE_OK ? STORE_OK : store_sql_fail(st->db, err, rc, "begin");
}

store_status store_tx_commit(store *st, store_error *err)
{
    int rc = store_step_done(store_stmt(st, S_COMMIT));
    return rc == SQLITE_OK ? STORE_OK : store_sql_fail(st->db, err, rc, "commit");
}

void store_tx_rollback(store *st)
{
    if (!sqlite3_get_autocommit(st->db))
        (void)store_step_done(store_stmt(st, S_ROLLBACK));
}

store_status store_read_begin(store *st, store_error *err)
{
    int rc = sqlite3_exec(st->db, "BEGIN", NULL, NULL, NULL);
    return rc == SQLITE_OK ? STORE_OK : store_sql_fail(st->db, err, rc, "begin");
}

store_status store_read_end(store *st, store_status code)
{
    (void)sqlite3_exec(st->db, code == STORE_OK ? "COMMIT" : "ROLLBACK", NULL, NULL, NULL);
    return code;
}
