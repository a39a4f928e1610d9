/*
 * store_open.c — a handle's life: the schema and its forward migrations, opening (flags, WAL,
 * pragmas, every statement prepared once) and closing, and the owner lock that keeps one daemon
 * per database file. Contracts in store.h; the schema is documented in docs/store.md.
 *
 * DESIGN
 *   One handle = one connection + every statement it will ever run (STMT_TABLE in store_int.h),
 *   prepared here with SQLITE_PREPARE_PERSISTENT; maintenance paths (merge, integrity check)
 *   prepare their one-off statements locally. migrations[i] takes user_version i to i + 1 and
 *   the whole climb runs in one transaction, so a database is never left half-migrated.
 */
#define _POSIX_C_SOURCE 200809L
#include "store_int.h"
#include "store_codec.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <unistd.h>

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
    /* 4 → 5: campaigns of a kind (POST /v1/sweeps), their runs submitted with them */
    "CREATE TABLE campaigns ("
    "  id INTEGER PRIMARY KEY AUTOINCREMENT,"
    "  kind TEXT NOT NULL CHECK (length(kind) BETWEEN 1 AND 15),"
    "  key TEXT NOT NULL CHECK (length(key) = 64),"
    "  spec TEXT NOT NULL,"
    "  cancel_requested INTEGER NOT NULL DEFAULT 0,"
    "  created INTEGER NOT NULL,"
    "  UNIQUE (kind, key));"
    "CREATE INDEX campaigns_kind ON campaigns (kind, id);"
    "CREATE TABLE campaign_runs ("
    "  campaign_id INTEGER NOT NULL REFERENCES campaigns (id),"
    "  idx INTEGER NOT NULL,"
    "  key TEXT NOT NULL CHECK (length(key) = 64),"
    "  label TEXT NOT NULL,"
    "  job_id INTEGER REFERENCES jobs (id),"
    "  PRIMARY KEY (campaign_id, idx));"
    "CREATE INDEX campaign_runs_job ON campaign_runs (job_id);",
    /* 5 → 6: campaigns that plan their runs as they go (fits, POST /v1/fits): the driver's
     * plan, its revision (one writer wins), and the state the driver ended it with */
    "ALTER TABLE campaigns ADD COLUMN plan TEXT;"
    "ALTER TABLE campaigns ADD COLUMN revision INTEGER NOT NULL DEFAULT 0;"
    "ALTER TABLE campaigns ADD COLUMN final_state TEXT CHECK (final_state IS NULL OR "
    "  final_state IN ('COMPLETE','NUMERICAL_ERROR','SYSTEM_ERROR','CANCELED'));"
    "ALTER TABLE campaigns ADD COLUMN finished INTEGER;"
    "CREATE INDEX campaigns_open ON campaigns (kind, id) "
    "  WHERE final_state IS NULL AND cancel_requested = 0;",
    /* 6 → 7: the lineage the key was made from, where the daemon stored a bare "user" for a
     * run.initial "user" scene (its key was always made from "user:<sha256>" or
     * "result:<key>", so the key stays); archsim_lineage is lineage_sql below */
    "UPDATE results SET lineage = archsim_lineage(scene, lineage) WHERE lineage = 'user';"
    "UPDATE jobs SET lineage = archsim_lineage(scene, lineage) WHERE lineage = 'user';",
};
#define N_MIGRATIONS (sizeof migrations / sizeof migrations[0])
_Static_assert(N_MIGRATIONS == STORE_SCHEMA_VERSION, "one migration per schema version");

static const char *const stmt_sql[] = {
#define STMT_X_SQL(name, sql) sql,
    STMT_TABLE(STMT_X_SQL)
#undef STMT_X_SQL
};

/* archsim_lineage(scene, old): the lineage of the canonical scene text (store_scene_lineage),
 * or old where the text does not decode (such a row never merges anyway). */
static void lineage_sql(sqlite3_context *ctx, int argc, sqlite3_value **argv)
{
    (void)argc;
    const unsigned char *scene = sqlite3_value_text(argv[0]);
    char lineage[72];
    arch_status rc = scene ? store_scene_lineage((const char *)scene, lineage) : ARCH_EINVAL;
    if (rc == ARCH_ENOMEM)
        sqlite3_result_error_nomem(ctx);
    else if (rc != ARCH_OK)
        sqlite3_result_value(ctx, argv[1]);
    else
        sqlite3_result_text(ctx, lineage, -1, SQLITE_TRANSIENT);
}

/* Bring the schema to STORE_SCHEMA_VERSION in one transaction. */
static store_status migrate(sqlite3 *db, int read_only, store_error *err)
{
    char buf[32];
    int rc = sqlite3_create_function(db, "archsim_lineage", 2,
                                     SQLITE_UTF8 | SQLITE_DETERMINISTIC | SQLITE_DIRECTONLY, NULL,
                                     lineage_sql, NULL, NULL);
    if (rc != SQLITE_OK)
        return store_sql_fail(db, err, rc, "migration function");
    rc = sqlite3_exec(db, read_only ? "BEGIN" : "BEGIN IMMEDIATE", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return store_sql_fail(db, err, rc, "begin migration");
    store_status out = STORE_OK;
    out = store_pragma_text(db, "PRAGMA user_version", buf, sizeof buf, "read user_version", err);
    if (out != STORE_OK)
        goto done;
    long version = strtol(buf, NULL, 10);
    if (version > STORE_SCHEMA_VERSION || version < 0) {
        char msg[128];
        snprintf(msg, sizeof msg, "database schema version %ld, this program knows up to %d",
                 version, STORE_SCHEMA_VERSION);
        out = store_fail(err, STORE_ESCHEMA, msg);
        goto done;
    }
    if (version < STORE_SCHEMA_VERSION && read_only) {
        out = store_fail(err, STORE_ESCHEMA, "read-only database has an older schema version");
        goto done;
    }
    for (size_t v = (size_t)version; v < N_MIGRATIONS; ++v) {
        rc = sqlite3_exec(db, migrations[v], NULL, NULL, NULL);
        if (rc != SQLITE_OK) {
            out = store_sql_fail(db, err, rc, "migration");
            goto done;
        }
        char sql[64];
        snprintf(sql, sizeof sql, "PRAGMA user_version = %zu", v + 1);
        rc = sqlite3_exec(db, sql, NULL, NULL, NULL);
        if (rc != SQLITE_OK) {
            out = store_sql_fail(db, err, rc, "set user_version");
            goto done;
        }
    }
    rc = sqlite3_exec(db, "COMMIT", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        out = store_sql_fail(db, err, rc, "commit migration");
done:
    if (out != STORE_OK && !sqlite3_get_autocommit(db))
        (void)sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
    return out;
}

store_status store_open(const store_config *cfg, store **out, store_error *err)
{
    store_err_clear(err);
    if (!out)
        return store_fail(err, STORE_EINVAL, "store_open: out is NULL");
    *out = NULL;
    if (!cfg || !cfg->path || !cfg->path[0])
        return store_fail(err, STORE_EINVAL, "store_open: no database path");

    if (!sqlite3_threadsafe())
        return store_fail(err, STORE_EINVAL, "SQLite was built without thread support");
    store_status code = STORE_OK;
    store *st = calloc(1, sizeof *st);
    if (!st)
        return store_fail(err, STORE_ENOMEM, "store_open: out of memory");

    int flags =
        SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_PRIVATECACHE |
        (cfg->read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    int rc = sqlite3_open_v2(cfg->path, &st->db, flags, NULL);
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "open");
        goto fail;
    }
    (void)sqlite3_extended_result_codes(st->db, 1);
    rc = sqlite3_busy_timeout(st->db, cfg->busy_timeout_ms > 0 ? cfg->busy_timeout_ms : 5000);
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "busy_timeout");
        goto fail;
    }
    if (!cfg->read_only) {
        char mode[16];
        code = store_pragma_text(st->db, "PRAGMA journal_mode = WAL", mode, sizeof mode,
                                 "journal_mode", err);
        if (code != STORE_OK)
            goto fail;
        if (strcmp(mode, "wal") != 0) {
            code = store_fail(err, STORE_ESQL, "could not switch the database to WAL mode");
            goto fail;
        }
    }
    rc = sqlite3_exec(st->db, "PRAGMA synchronous = FULL; PRAGMA foreign_keys = ON", NULL, NULL,
                      NULL);
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "pragmas");
        goto fail;
    }
    code = migrate(st->db, cfg->read_only, err);
    if (code != STORE_OK)
        goto fail;
    for (int i = 0; i < N_STMT; ++i) {
        rc = sqlite3_prepare_v3(st->db, stmt_sql[i], -1, SQLITE_PREPARE_PERSISTENT, &st->stmt[i],
                                NULL);
        if (rc != SQLITE_OK) {
            code = store_sql_fail(st->db, err, rc, "prepare");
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

store_status store_owner_lock(const char *path, int *fd, store_error *err)
{
    store_err_clear(err);
    if (!path || !path[0] || !fd)
        return store_fail(err, STORE_EINVAL, "store_owner_lock: bad argument");
    *fd = -1;
    int f = open(path, O_RDWR | O_CREAT | O_CLOEXEC | O_NOCTTY, 0644);
    if (f < 0) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "cannot open the database file: %s", strerror(errno));
        return store_fail(err, STORE_EIO, msg);
    }
    if (flock(f, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        close(f);
        if (e == EWOULDBLOCK)
            return store_fail(err, STORE_EBUSY,
                              "another archsimd already serves this database (one daemon per "
                              "database; stop it first, or give this one another --db)");
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "cannot lock the database file: %s", strerror(e));
        return store_fail(err, STORE_EIO, msg);
    }
    *fd = f;
    return STORE_OK;
}

void store_owner_unlock(int fd)
{
    if (fd >= 0)
        close(fd); /* releases the flock */
}
