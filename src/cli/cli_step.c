/*
 * cli_step.c — one continuation step, found on disk or run (shared by `archsim chain` and
 * `archsim cusp`): its scene from a base scene, overrides and a parent's final state, its cache
 * key, DIR/<key>.json, and the next step's parent read back from that file.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

/* The result file at path, parsed once: its row, and when it ended ok and next is not NULL
 * its final state as the next step's parent. Returns 0, or -1 when the file is missing or not
 * a result (row status "io", error says why). */
static int load_step(const char *path, cli_step *s, codec_parent *next, int *parent_rc)
{
    char *text = NULL;
    size_t len = 0;
    struct stat sb;
    campaign_row *row = &s->row;
    *parent_rc = CLI_EXIT_OK;
    if (stat(path, &sb) != 0 || cli_read_file(path, &text, &len) != CLI_EXIT_OK) {
        cli_copy_text(row->status, sizeof row->status, "io");
        cli_copy_text(row->error, sizeof row->error, "no result file");
        return -1;
    }
    arch_error err;
    arch_error_clear(&err);
    json_t *root = codec_json_parse(text, len, &err);
    free(text);
    if (!root) {
        cli_copy_text(row->status, sizeof row->status, "io");
        snprintf(row->error, sizeof row->error, "unreadable result file: %s", err.message);
        return -1;
    }
    campaign_row_from_json(root, row);
    const json_t *pc = json_object_get(json_object_get(root, "metrics"), "period_change");
    s->period_change = json_is_number(pc) ? json_number_value(pc) : NAN;
    if (next && arch_status_named(row->status) == ARCH_OK) {
        arch_status ac = codec_parent_from_result(root, next, &err);
        if (ac != ARCH_OK) {
            cli_message("%s: not a result: %s", path, err.message);
            *parent_rc = ac == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
        }
    }
    json_decref(root);
    return 0;
}

/* A stored step worth reusing: read, and not cut short by a cancel or a wall budget (neither
 * is deterministic: arch_status_cut). */
static int stored_usable(const char *path, cli_step *s, codec_parent *next, int *parent_rc)
{
    return load_step(path, s, next, parent_rc) == 0 &&
           !arch_status_cut(arch_status_named(s->row.status));
}

int cli_step_do(const json_t *base, const char *const *sets, size_t n_sets,
                const codec_parent *parent, const char *steps_dir, int may_run,
                const arch_callbacks *cb, cli_step *s, codec_parent *next)
{
    arch_scene sc;
    arch_error err;
    arch_error_clear(&err);
    s->run = 1;
    if (parent)
        cli_copy_text(s->parent, sizeof s->parent, parent->key);
    arch_status st = codec_step_scene(parent, base, sets, n_sets, &sc, &err);
    if (st == ARCH_OK && (st = codec_cache_key(&sc, NULL, s->key)) != ARCH_OK)
        snprintf(err.message, sizeof err.message, "the cache key could not be made");
    if (st != ARCH_OK) {
        campaign_row_invalid(&s->row, &err);
        arch_scene_fini(&sc);
        return st == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
    }
    char *path = cli_key_path(steps_dir, s->key);
    if (!path) {
        arch_scene_fini(&sc);
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    int rc = CLI_EXIT_OK, prc = CLI_EXIT_OK;
    if (stored_usable(path, s, next, &prc)) {
        s->cached = 1;
    } else if (!may_run) {
        s->run = 0;
        campaign_row_init(&s->row);
        cli_copy_text(s->row.status, sizeof s->row.status, "not_run");
        rc = CLI_EXIT_FAILURE;
    } else {
        if (next) { /* a canceled or wall_budget file may have filled it: start again */
            codec_parent_fini(next);
            codec_parent_init(next);
        }
        campaign_row_init(&s->row);
        arch_result res;
        arch_result_init(&res);
        arch_run(&sc, cb, &res);
        if (res.status == ARCH_ECANCELED) {
            campaign_row_init(&s->row);
            cli_copy_text(s->row.status, sizeof s->row.status, "canceled");
            cli_copy_text(s->row.error, sizeof s->row.error, "interrupted");
            rc = CLI_EXIT_CANCELED; /* nothing stored: the step runs again next time */
        } else if ((rc = cli_save_result(steps_dir, s->key, &sc, &res)) == CLI_EXIT_OK &&
                   load_step(path, s, next, &prc) != 0) {
            rc = CLI_EXIT_IO;
        }
        arch_result_fini(&res);
    }
    arch_scene_fini(&sc);
    arch_status how = arch_status_named(s->row.status);
    if (rc == CLI_EXIT_OK && how == ARCH_OK) {
        rc = prc;
    } else if (rc == CLI_EXIT_OK) {
        rc = cli_exit_code(how == ARCH_STATUS_COUNT ? ARCH_EINTERNAL : how);
        if (rc == CLI_EXIT_OK)
            rc = CLI_EXIT_INTERNAL;
    }
    free(path);
    return rc;
}
