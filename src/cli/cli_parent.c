/*
 * cli_parent.c — the parent of a continuation (`archsim run --from`, `archsim chain --from`):
 * a result file, or a cache key looked up in a result database (docs/cache.md).
 */
#define _POSIX_C_SOURCE 200809L

#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

#ifdef ARCHSIM_HAVE_STORE
#include "store.h"
#endif

static int parent_from_db(const char *key, const char *db, codec_parent *p)
{
#ifdef ARCHSIM_HAVE_STORE
    store_config cfg = {.path = db, .read_only = 1, .busy_timeout_ms = 0};
    store *st = NULL;
    store_error serr;
    struct stat sb;
    if (stat(db, &sb) != 0) {
        cli_message("--from %s: no result file of that name, and no database %s to look the key "
                    "up in (give one with --db)",
                    key, db);
        return CLI_EXIT_USAGE;
    }
    if (store_open(&cfg, &st, &serr) != STORE_OK) {
        cli_message("--from: cannot open %s: %s", db, serr.message);
        return CLI_EXIT_IO;
    }
    store_result row;
    store_status sr = store_result_get(st, key, 0, &row, &serr);
    int rc = CLI_EXIT_OK;
    if (sr == STORE_ENOTFOUND) {
        cli_message("--from %s: no result with this key in %s", key, db);
        rc = CLI_EXIT_USAGE;
    } else if (sr != STORE_OK) {
        cli_message("--from: reading %s: %s", db, serr.message);
        rc = CLI_EXIT_IO;
    } else {
        arch_error err;
        arch_error_clear(&err);
        arch_status ac = codec_parent_from_stored(row.key, row.scene, row.status,
                                                  row.final_state, p, &err);
        if (ac != ARCH_OK) {
            cli_message("--from %s: the stored result does not decode: %s", key, err.message);
            rc = ac == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
        }
        store_result_fini(&row);
    }
    store_close(st);
    return rc;
#else
    (void)p;
    cli_message("--from %s: this archsim was built without the result store; give a result file",
                key);
    (void)db;
    return CLI_EXIT_USAGE;
#endif
}

int cli_load_parent(const char *from, const char *db, codec_parent *p)
{
    struct stat sb;
    if (arch_key_form_valid(from) && stat(from, &sb) != 0)
        return parent_from_db(from, db ? db : CLI_DEFAULT_DB, p);
    char *text = NULL;
    size_t len = 0;
    int rc = cli_read_file(from, &text, &len);
    if (rc != CLI_EXIT_OK)
        return rc;
    arch_error err;
    arch_error_clear(&err);
    json_t *root = codec_json_parse(text, len, &err);
    free(text);
    arch_status ac = root ? codec_parent_from_result(root, p, &err) : err.code;
    json_decref(root);
    if (ac != ARCH_OK) {
        cli_message("--from %s: not a result: %s", from, err.message);
        return ac == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
    }
    return CLI_EXIT_OK;
}

int cli_load_child(const codec_parent *p, const cli_scene_source *src, arch_scene *sc)
{
    json_t *base = NULL;
    int rc;
    arch_scene_init(sc);
    if (src->path || src->defaults) {
        cli_scene_source plain = *src;
        plain.n_sets = 0; /* codec_continue applies them, after the initial shape is dropped */
        if ((rc = cli_scene_root(&plain, &base)) != CLI_EXIT_OK)
            return rc;
    }
    arch_error err;
    arch_error_clear(&err);
    arch_scene_fini(sc);
    arch_status ac = codec_continue(p, base, src->sets, src->n_sets, sc, &err);
    json_decref(base);
    if (ac == ARCH_OK)
        return CLI_EXIT_OK;
    cli_print_error(&err);
    return ac == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
}
