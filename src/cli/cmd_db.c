/*
 * cmd_db.c — `archsim db`: maintenance of a result database (the lab's, or a cluster task's).
 *
 *   archsim db [--db PATH] merge OTHER.db...   fold other databases' results in (by key)
 *   archsim db [--db PATH] import RESULT.json...   store result files (run --out, sweep points)
 *   archsim db [--db PATH] export [--waveform] [-o FILE]   results as JSON Lines
 *   archsim db [--db PATH] stats                one JSON object: jobs by state, sizes
 *   archsim db [--db PATH] vacuum               checkpoint, VACUUM, integrity check
 *   archsim db [--db PATH] check                PRAGMA integrity_check
 *
 * PATH defaults to archsim.db, the daemon's default. Everything goes through src/store.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#ifdef ARCHSIM_HAVE_STORE
#include "store.h"
#include "store_codec.h"

static const char db_usage[] =
    "usage: archsim db [--db PATH] COMMAND\n"
    "  merge OTHER.db...              add the results of other archsim databases; a key already\n"
    "                                 here is kept unless its run failed and the other's did not\n"
    "  import RESULT.json...          store result files (archsim run --out, a sweep's\n"
    "                                 DIR/points/*.json) under their cache keys, as a daemon's\n"
    "                                 worker would; an ok row already stored is kept\n"
    "  export [--waveform] [-o FILE]  one JSON object per result and line (samples with\n"
    "                                 --waveform)\n"
    "  stats                          jobs by state, result count and sizes, as JSON\n"
    "  vacuum                         checkpoint the WAL, VACUUM, then check integrity\n"
    "  check                          PRAGMA integrity_check\n"
    "PATH defaults to archsim.db.\n";

static int open_store(const char *path, int read_only, store **st)
{
    store_config cfg = {.path = path, .read_only = read_only};
    store_error err;
    if (store_open(&cfg, st, &err) != STORE_OK) {
        cli_message("db: %s: %s", path, err.message);
        return err.code == STORE_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_IO;
    }
    return CLI_EXIT_OK;
}

static int db_merge(store *st, int argc, char **argv)
{
    if (argc < 1) {
        cli_message("db merge: name at least one OTHER.db");
        return CLI_EXIT_USAGE;
    }
    for (int i = 0; i < argc; ++i) {
        store_merge_stats ms;
        store_error err;
        if (store_merge(st, argv[i], &ms, &err) != STORE_OK) {
            cli_message("db merge: %s: %s", argv[i], err.message);
            return CLI_EXIT_IO;
        }
        cli_message("merged %s: %zu new, %zu replaced, %zu kept", argv[i], ms.inserted, ms.replaced,
                    ms.kept);
    }
    return CLI_EXIT_OK;
}

/* One result file into the store: decoded strictly, keyed by its scene and lineage. */
static int import_one(store *st, const char *path, int *inserted)
{
    char *text = NULL;
    size_t len = 0;
    int rc = cli_read_file(path, &text, &len);
    if (rc != CLI_EXIT_OK)
        return rc;
    arch_error err;
    arch_error_clear(&err);
    arch_scene sc;
    arch_result res;
    json_t *root = codec_json_parse(text, len, &err);
    free(text);
    arch_status as = root ? codec_result_from_json(root, &sc, &res, &err) : err.code;
    json_decref(root);
    if (as != ARCH_OK) {
        cli_message("db import: %s: %s%s%s", path, err.field[0] ? err.field : "",
                    err.field[0] ? ": " : "", err.message);
        return as == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
    }
    char key[65], lineage[72];
    char *scene = NULL;
    store_result row;
    as = codec_scene_lineage(&sc, lineage);
    if (as == ARCH_OK)
        as = codec_cache_key(&sc, NULL, key);
    if (as == ARCH_OK && !(scene = codec_scene_canonical(&sc)))
        as = ARCH_ENOMEM;
    if (as == ARCH_OK)
        as = store_result_build(key, scene, lineage, &sc, &res, &row);
    rc = as == ARCH_OK ? CLI_EXIT_OK : as == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
    if (rc != CLI_EXIT_OK)
        cli_message("db import: %s: %s", path, as == ARCH_ENOMEM ? "out of memory"
                                                                 : "samples inconsistent with the scene");
    if (rc == CLI_EXIT_OK) {
        store_result have;
        store_error serr;
        int had_ok = 0;
        if (store_result_get(st, key, 0, &have, &serr) == STORE_OK) {
            had_ok = arch_status_named(have.status) == ARCH_OK;
            store_result_fini(&have);
        }
        if (store_result_put(st, &row, &serr) != STORE_OK) {
            cli_message("db import: %s: %s", path, serr.message);
            rc = CLI_EXIT_IO;
        } else {
            *inserted += !had_ok;
        }
        store_result_fini(&row);
    }
    free(scene);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return rc;
}

static int db_import(store *st, int argc, char **argv)
{
    if (argc < 1) {
        cli_message("db import: name at least one RESULT.json");
        return CLI_EXIT_USAGE;
    }
    int inserted = 0;
    for (int i = 0; i < argc; ++i) {
        int rc = import_one(st, argv[i], &inserted);
        if (rc != CLI_EXIT_OK)
            return rc;
    }
    cli_message("imported %d file%s: %d stored, %d kept (an ok row with that key was there)",
                argc, argc == 1 ? "" : "s", inserted, argc - inserted);
    return CLI_EXIT_OK;
}

typedef struct {
    cli_output *out;
    int with_waveform;
    int failed;
    char last_key[65]; /* the last key written: where the next page starts */
} export_ctx;

static json_t *parsed_or_null(const char *text)
{
    json_t *v = text ? json_loads(text, JSON_DECODE_ANY, NULL) : NULL;
    return v ? v : json_null();
}

static int export_one(void *user, const store_result *r)
{
    export_ctx *c = user;
    memcpy(c->last_key, r->key, sizeof c->last_key);
    json_t *o =
        json_pack("{s:s,s:s,s:i,s:s,s:{s:f,s:f,s:f,s:f},s:I,s:f,s:o,s:o,s:o,s:o}", "key", r->key,
                  "status", r->status ? r->status : "", "model_version", r->model_version,
                  "lineage", r->lineage ? r->lineage : "", "params", "S", r->S, "rho", r->rho, "M",
                  r->M, "kappa_c", r->kappa_c, "created_ms", (json_int_t)r->created, "t_final",
                  r->t_final, "scene", parsed_or_null(r->scene), "error", parsed_or_null(r->error),
                  "metrics", parsed_or_null(r->metrics), "cost", parsed_or_null(r->cost));
    char *text = o ? codec_dumps(o, 0, 1) : NULL;
    json_decref(o);
    if (!text) {
        c->failed = CLI_EXIT_INTERNAL;
        return 1;
    }
    size_t n = strlen(text);
    int rc = 0;
    if (c->with_waveform && r->waveform) {
        /* The blob is the samples JSON object: splice it in without re-encoding. */
        rc |= cli_output_write(c->out, text, n - 1);
        rc |= cli_output_write(c->out, ",\"samples\":", 11);
        rc |= cli_output_write(c->out, (const char *)r->waveform, r->waveform_len);
        rc |= cli_output_write(c->out, "}\n", 2);
    } else {
        rc |= cli_output_write(c->out, text, n);
        rc |= cli_output_write(c->out, "\n", 1);
    }
    free(text);
    if (rc) {
        c->failed = CLI_EXIT_IO;
        return 1;
    }
    return 0;
}

static int db_export(store *st, int argc, char **argv)
{
    const char *out_path = NULL;
    int with_waveform = 0;
    for (int i = 0; i < argc; ++i) {
        const char *v = NULL;
        int m = cli_option(argc, argv, &i, "-o", &v);
        if (m < 0)
            return CLI_EXIT_USAGE;
        if (m > 0) {
            out_path = v;
        } else if (strcmp(argv[i], "--waveform") == 0) {
            with_waveform = 1;
        } else {
            cli_message("db export: unknown argument '%s'", argv[i]);
            return CLI_EXIT_USAGE;
        }
    }
    cli_output out;
    int rc = cli_output_open(&out, out_path);
    if (rc != CLI_EXIT_OK)
        return rc;
    export_ctx ctx = {.out = &out, .with_waveform = with_waveform};
    /* Page through by key so that memory stays bounded by one page of rows. */
    char cursor[65] = "";
    /* A page of rows with samples can be megabytes each: keep those pages short. */
    store_result_query q = {.limit = with_waveform ? 8 : 256, .with_waveform = with_waveform};
    for (;;) {
        size_t n = 0;
        store_error err;
        q.after_key = cursor;
        if (store_result_list(st, &q, export_one, &ctx, &n, &err) != STORE_OK) {
            cli_message("db export: %s", err.message);
            cli_output_abort(&out);
            return CLI_EXIT_IO;
        }
        if (ctx.failed) {
            cli_output_abort(&out);
            return ctx.failed;
        }
        if (n < q.limit)
            break;
        memcpy(cursor, ctx.last_key, sizeof cursor);
    }
    return cli_output_commit(&out);
}

static int db_stats(store *st)
{
    store_stats s;
    store_error err;
    if (store_get_stats(st, &s, &err) != STORE_OK) {
        cli_message("db stats: %s", err.message);
        return CLI_EXIT_IO;
    }
    json_t *jobs = json_object();
    for (int i = 0; jobs && i < STORE_JOB_STATE_COUNT; ++i)
        json_object_set_new(jobs, store_job_state_name((store_job_state)i),
                            json_integer((json_int_t)s.jobs[i]));
    json_t *o = json_pack("{s:i,s:o,s:I,s:I,s:I,s:I}", "schema_version", s.schema_version, "jobs",
                          jobs, "results", (json_int_t)s.results, "results_ok",
                          (json_int_t)s.results_ok, "waveform_bytes", (json_int_t)s.waveform_bytes,
                          "file_bytes", (json_int_t)s.file_bytes);
    char *text = o ? codec_dumps(o, 2, 0) : NULL;
    json_decref(o);
    if (!text)
        return CLI_EXIT_INTERNAL;
    int ok = printf("%s\n", text) > 0 && fflush(stdout) == 0;
    free(text);
    return ok ? CLI_EXIT_OK : CLI_EXIT_IO;
}

static int db_vacuum(store *st, int check_only)
{
    store_error err;
    if (!check_only && store_vacuum(st, &err) != STORE_OK) {
        cli_message("db vacuum: %s", err.message);
        return CLI_EXIT_IO;
    }
    if (store_check(st, &err) != STORE_OK) {
        cli_message("db %s: integrity check failed: %s", check_only ? "check" : "vacuum",
                    err.message);
        return CLI_EXIT_FAILURE;
    }
    cli_message("integrity check ok");
    return CLI_EXIT_OK;
}

int cli_cmd_db(int argc, char **argv)
{
    const char *path = "archsim.db";
    int i = 1;
    for (; i < argc; ++i) {
        const char *v = NULL;
        int m = cli_option(argc, argv, &i, "--db", &v);
        if (m < 0)
            return CLI_EXIT_USAGE;
        if (m > 0) {
            path = v;
            continue;
        }
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(db_usage, stdout);
            return CLI_EXIT_OK;
        }
        break;
    }
    if (i >= argc) {
        fputs(db_usage, stderr);
        return CLI_EXIT_USAGE;
    }
    const char *sub = argv[i];
    int sub_argc = argc - i - 1;
    char **sub_argv = argv + i + 1;
    int read_only =
        strcmp(sub, "export") == 0 || strcmp(sub, "stats") == 0 || strcmp(sub, "check") == 0;
    if (!read_only && strcmp(sub, "merge") != 0 && strcmp(sub, "vacuum") != 0 &&
        strcmp(sub, "import") != 0) {
        cli_message("db: unknown command '%s' (try 'archsim db --help')", sub);
        return CLI_EXIT_USAGE;
    }
    if ((strcmp(sub, "stats") == 0 || strcmp(sub, "vacuum") == 0 || strcmp(sub, "check") == 0) &&
        sub_argc > 0) {
        cli_message("db %s: takes no arguments", sub);
        return CLI_EXIT_USAGE;
    }
    store *st = NULL;
    int rc = open_store(path, read_only, &st);
    if (rc != CLI_EXIT_OK)
        return rc;
    if (strcmp(sub, "merge") == 0)
        rc = db_merge(st, sub_argc, sub_argv);
    else if (strcmp(sub, "import") == 0)
        rc = db_import(st, sub_argc, sub_argv);
    else if (strcmp(sub, "export") == 0)
        rc = db_export(st, sub_argc, sub_argv);
    else if (strcmp(sub, "stats") == 0)
        rc = db_stats(st);
    else
        rc = db_vacuum(st, strcmp(sub, "check") == 0);
    store_close(st);
    return rc;
}

#else /* built without the store (ARCHSIM_BUILD_SERVER=OFF) */

int cli_cmd_db(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    cli_message("db: this archsim was built without the result store (ARCHSIM_BUILD_SERVER=OFF)");
    return CLI_EXIT_FAILURE;
}

#endif
