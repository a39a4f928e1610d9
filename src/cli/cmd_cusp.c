/*
 * cmd_cusp.c — `archsim cusp`: the cusp surface (paper Fig. 3a/b) by continuation. For each M of
 * a list, the path up in kappa_c and the path down, each step from the previous step's final
 * state (the steps of `archsim chain`), optionally a finer second pass over the kappa_c where
 * the paths jump, then the branches and folds and the table and picture: the surface is
 * planned, analysed and tabulated by src/campaign (cusp.h); this file makes its steps.
 *
 *   archsim cusp SCENE.json|--defaults [--set path=value ...] --m LIST [--kappa SPEC]
 *                [--refine H] [--fresh TABLE.csv] [--no-run] [--wall-budget S] [--out DIR]
 *                [--title TEXT] [--markdown] [--quiet]
 *
 * DESIGN. The order of the steps, their parents and what a failed step does to its path are
 * the surface's (cusp.h, "The surface"): per M the up path over the --kappa values, the down
 * path, and with --refine H the second pass near the folds. This file makes each step it is
 * handed in process (cli_step_do): every step is cached in DIR/steps/<key>.json by its
 * lineage key, so two processes given different M lists share DIR, and `--no-run` assembles
 * the table from what is stored without running anything (a step not stored is not_run, and
 * its path cannot go on past it). A step continues from the step just made through its final
 * state in memory, from an earlier one (the second pass's start) through that step's file.
 *
 * Outputs, rewritten after every M: DIR/cusp.csv (one row per step, and per fresh-start cell of
 * --fresh, with the branch and the class by branch), DIR/folds.csv (one row per M) and
 * DIR/cusp.svg (render_cusp_svg).
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"
#include "cli.h"
#include "cusp.h"
#include "render.h"

static const char usage[] =
    "usage: archsim cusp [SCENE.json] [--defaults] [--set path=value ...] --m LIST\n"
    "                    [--kappa SPEC] [--refine H] [--fresh TABLE.csv] [--no-run]\n"
    "                    [--wall-budget S] [--out DIR] [--title TEXT] [--markdown] [--quiet]\n"
    "  For each params.M of LIST (a --grid list: 100:200:1900,2000), run params.kappa_c up over\n"
    "  SPEC (default 1:0.5:10) and down again, each step from the previous step's final state,\n"
    "  and with --refine H a second pass at step H between the kappa_c where the two paths\n"
    "  jump. Steps are cached in DIR/steps (DIR defaults to cusp); --no-run only reads them.\n"
    "  Writes DIR/cusp.csv (every step, its branch and class by branch), DIR/folds.csv (the two\n"
    "  folds per M) and DIR/cusp.svg. --fresh adds the cells of a sweep table.csv (fresh starts)\n"
    "  and the branch each is on. --markdown prints the folds and coexisting beats.\n";

typedef struct {
    cusp_surface s;
    json_t *base;
    const char *dir;
    char *steps_dir;
    char budget_set[64];
    int may_run, quiet;
    const char *title;
    size_t runs; /* steps computed by this process */
    codec_parent held; /* the final state of the step just made, when it ended ok */
    size_t held_step;  /* which step that is; CUSP_NO_STEP: none */
} cusp_job;

/* Make the step nx hands out: from its parent's final state (none: a fresh start), found in
 * DIR/steps or run. Returns CLI_EXIT_OK (the surface told how it ended), or CLI_EXIT_CANCELED
 * / IO / INTERNAL, which end the command. */
static int make_step(cusp_job *j, const cusp_next *nx)
{
    codec_parent loaded, next;
    codec_parent_init(&loaded);
    codec_parent_init(&next);
    const codec_parent *from = NULL;
    int rc = CLI_EXIT_OK;
    if (nx->from != CUSP_NO_STEP && nx->from == j->held_step) {
        from = &j->held;
    } else if (nx->from != CUSP_NO_STEP) {
        char *path = cli_key_path(j->steps_dir, j->s.steps[nx->from].step.key);
        rc = path ? cli_load_parent(path, NULL, &loaded) : CLI_EXIT_INTERNAL;
        free(path);
        from = &loaded;
        if (rc != CLI_EXIT_OK) { /* read a moment ago: the command ends */
            codec_parent_fini(&loaded);
            return rc;
        }
    }
    cusp_step *r = &j->s.steps[nx->step];
    char mset[192], kset[192];
    snprintf(mset, sizeof mset, "params.M=%s", nx->m_value);
    snprintf(kset, sizeof kset, "params.kappa_c=%s", nx->kappa);
    const char *sets[3] = {mset, kset, j->budget_set};
    arch_callbacks cb = {.progress = cli_stop_progress,
                         .progress_interval = 0.2,
                         .clock = cli_monotonic_clock};
    double t0 = cli_monotonic_clock(NULL);
    int src = cli_step_do(j->base, sets, j->budget_set[0] ? 3 : 2, from, j->steps_dir,
                          j->may_run, &cb, &r->step, &next);
    if (r->step.run && !r->step.cached && src != CLI_EXIT_USAGE)
        ++j->runs;
    if (src == CLI_EXIT_CANCELED || src == CLI_EXIT_IO || src == CLI_EXIT_INTERNAL) {
        rc = src;
    } else if (src == CLI_EXIT_FAILURE && !r->step.run) {
        cusp_surface_ended(&j->s, CUSP_STEP_MISSING); /* not stored: the path stops here */
    } else {
        if (!j->quiet && !r->step.cached)
            cli_message("cusp M=%s %s%s kappa_c=%s: %s %s %s vsl %.4g T %.4g, %.1f s",
                        nx->m_value, cusp_dir_name(r->dir), r->pass ? " (fine)" : "",
                        nx->kappa, r->step.row.status, r->step.row.stop_reason,
                        r->step.row.beat_class, r->step.row.vsl, r->step.row.period,
                        cli_monotonic_clock(NULL) - t0);
        codec_parent_fini(&j->held);
        codec_parent_init(&j->held);
        j->held_step = CUSP_NO_STEP;
        if (src == CLI_EXIT_OK) {
            j->held = next; /* taken */
            codec_parent_init(&next);
            j->held_step = nx->step;
        }
        cusp_surface_ended(&j->s, src == CLI_EXIT_OK ? CUSP_STEP_OK : CUSP_STEP_FAILED);
    }
    codec_parent_fini(&next);
    codec_parent_fini(&loaded);
    return rc;
}

/* Fresh-start cells of a sweep table at the M values of the job. */
static int add_fresh(cusp_job *j, const char *path)
{
    char *text = NULL;
    size_t len = 0;
    int rc = cli_read_file(path, &text, &len);
    if (rc != CLI_EXIT_OK)
        return rc;
    render_table c;
    rc = cli_table_parse(text, path, &c);
    free(text);
    arch_error err;
    arch_status st = rc == CLI_EXIT_OK ? cusp_surface_add_fresh(&j->s, &c, &err) : ARCH_OK;
    if (st == ARCH_EINVAL) {
        cli_message("cusp: --fresh %s %s", path, err.message);
        rc = CLI_EXIT_USAGE;
    } else if (st != ARCH_OK) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
    }
    render_table_fini(&c);
    return rc;
}

/* Write b to DIR/name atomically (b finalised here). */
static int write_file(const cusp_job *j, const char *name, codec_buf *b)
{
    int rc = CLI_EXIT_OK;
    size_t len = strlen(j->dir) + strlen(name) + 2;
    char *path = malloc(len);
    cli_output out;
    if (!path || codec_buf_status(b) != ARCH_OK) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
    } else {
        snprintf(path, len, "%s/%s", j->dir, name);
        if ((rc = cli_output_open(&out, path)) == CLI_EXIT_OK) {
            cli_output_write(&out, b->data ? b->data : "", b->len);
            rc = cli_output_commit(&out);
        }
    }
    free(path);
    codec_buf_fini(b);
    return rc;
}

/* Analyse every M and write the tables and the picture, and the Markdown summary to md. */
static int write_outputs(cusp_job *j, FILE *md)
{
    int rc = CLI_EXIT_OK;
    if (cusp_surface_analyse(&j->s) != ARCH_OK) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
    }
    cusp_step *rs = cusp_surface_sorted(&j->s);
    if (!rs) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    size_t n = j->s.n;
    codec_buf b;
    if (rc == CLI_EXIT_OK) {
        codec_buf_init(&b, NULL, NULL);
        cusp_table_csv(&j->s, rs, n, &b);
        rc = write_file(j, "cusp.csv", &b);
    }
    if (rc == CLI_EXIT_OK) {
        codec_buf_init(&b, NULL, NULL);
        cusp_folds_csv(&j->s, &b);
        rc = write_file(j, "folds.csv", &b);
    }
    if (rc == CLI_EXIT_OK) {
        codec_buf_init(&b, NULL, NULL);
        arch_error err;
        arch_status st = cusp_surface_svg(&j->s, rs, n, j->title, &b, &err);
        if (st == ARCH_OK) {
            rc = write_file(j, "cusp.svg", &b);
        } else {
            if (st != ARCH_EINVAL) { /* EINVAL: nothing to draw yet */
                cli_message("cusp: the picture: %s", err.message);
                rc = CLI_EXIT_INTERNAL;
            }
            codec_buf_fini(&b);
        }
    }
    if (rc == CLI_EXIT_OK && md) {
        codec_buf_init(&b, NULL, NULL);
        cusp_markdown(&j->s, rs, n, &b);
        if (codec_buf_status(&b) == ARCH_OK) {
            fwrite(b.data ? b.data : "", 1, b.len, md);
        } else {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
        }
        codec_buf_fini(&b);
    }
    free(rs);
    return rc;
}

static void m_done(const cusp_job *j, size_t mi, double t0)
{
    if (!j->quiet)
        cli_message("cusp: M=%s done (%zu of %zu), %zu steps run, %.0f s", j->s.ms.values[mi],
                    mi + 1, j->s.ms.n, j->runs, cli_monotonic_clock(NULL) - t0);
}

/* Make the surface's steps, M by M (the tables rewritten after each), then the fresh cells
 * and the outputs. */
static int execute(cusp_job *j, const char *fresh, FILE *md)
{
    int rc = CLI_EXIT_OK;
    double t0 = cli_monotonic_clock(NULL);
    for (;;) {
        if (cli_stop_requested())
            cusp_surface_stop(&j->s);
        cusp_next nx;
        arch_error err;
        size_t mi = j->s.at_m;
        arch_status st = cusp_surface_next(&j->s, &nx, &err);
        if (st == ARCH_EINVAL) {
            cli_message("cusp: --refine %s", err.message);
            rc = CLI_EXIT_USAGE;
        } else if (st != ARCH_OK) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
        } else if (nx.kind == CUSP_NEXT_STEP) {
            rc = make_step(j, &nx);
        } else if (nx.kind == CUSP_NEXT_M_DONE) {
            if (nx.m + 1 < j->s.ms.n)
                rc = write_outputs(j, NULL);
            m_done(j, nx.m, t0);
            if (rc != CLI_EXIT_OK)
                break;
            continue;
        }
        if (st != ARCH_OK || rc != CLI_EXIT_OK) {
            m_done(j, mi, t0); /* the M it stopped in */
            break;
        }
        if (nx.kind == CUSP_NEXT_DONE)
            break;
    }
    if (rc == CLI_EXIT_OK && fresh)
        rc = add_fresh(j, fresh);
    int wrc = write_outputs(j, md);
    if (cli_stop_requested() && rc == CLI_EXIT_OK)
        rc = CLI_EXIT_CANCELED;
    return rc != CLI_EXIT_OK ? rc : wrc;
}

static void job_fini(cusp_job *j)
{
    cusp_surface_fini(&j->s);
    codec_parent_fini(&j->held);
    free(j->steps_dir);
    json_decref(j->base);
}

int cli_cmd_cusp(int argc, char **argv)
{
    cli_scene_args args;
    cusp_job j;
    campaign_axis ms, ks;
    double refine = 0; /* 0: no second pass */
    const char *value, *m_list = NULL, *k_list = "1:0.5:10", *fresh = NULL;
    int rc = CLI_EXIT_OK, md = 0;
    memset(&j, 0, sizeof j);
    memset(&ms, 0, sizeof ms);
    memset(&ks, 0, sizeof ks);
    codec_parent_init(&j.held);
    j.held_step = CUSP_NO_STEP;
    j.dir = "cusp";
    j.may_run = 1;
    j.title = "Velocity by continuation: up (solid) and down (dashed) in kappa_c, per M";
    cli_scene_args_init(&args);
    for (int i = 1; i < argc && rc == CLI_EXIT_OK; ++i) {
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--quiet") == 0 || strcmp(argv[i], "-q") == 0) {
            j.quiet = 1;
        } else if (strcmp(argv[i], "--no-run") == 0) {
            j.may_run = 0;
        } else if (strcmp(argv[i], "--markdown") == 0) {
            md = 1;
        } else if ((m = cli_option(argc, argv, &i, "--m", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            m_list = value;
        } else if ((m = cli_option(argc, argv, &i, "--kappa", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            k_list = value;
        } else if ((m = cli_option(argc, argv, &i, "--refine", &value)) != 0) {
            if (m < 0 || campaign_parse_real(value, &refine) || !(refine > 0)) {
                cli_message("cusp: --refine takes a kappa_c step > 0");
                rc = CLI_EXIT_USAGE;
            }
        } else if ((m = cli_option(argc, argv, &i, "--fresh", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            fresh = value;
        } else if ((m = cli_option(argc, argv, &i, "--title", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            j.title = value;
        } else if ((m = cli_option(argc, argv, &i, "--wall-budget", &value)) != 0) {
            double wb = 0;
            if (m < 0 || campaign_parse_real(value, &wb) || wb < 0) {
                cli_message("cusp: --wall-budget takes seconds >= 0");
                rc = CLI_EXIT_USAGE;
            } else if (wb > 0) {
                snprintf(j.budget_set, sizeof j.budget_set, "run.wall_budget=%s", value);
            }
        } else if ((m = cli_option(argc, argv, &i, "--out", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            j.dir = value;
        } else if ((m = cli_scene_arg(&args, "cusp", argc, argv, &i)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
        } else {
            cli_message("cusp: unknown option %s\n%s", argv[i], usage);
            rc = CLI_EXIT_USAGE;
        }
    }
    if (rc == CLI_EXIT_OK && !m_list) {
        cli_message("cusp: needs --m LIST (the params.M values)\n%s", usage);
        rc = CLI_EXIT_USAGE;
    }
    char mspec[4096], kspec[4096]; /* the axes borrow them */
    if (rc == CLI_EXIT_OK) {
        snprintf(mspec, sizeof mspec, "params.M=%s", m_list);
        rc = cli_axis_parse(&ms, mspec, "cusp: --m");
    }
    if (rc == CLI_EXIT_OK) {
        snprintf(kspec, sizeof kspec, "params.kappa_c=%s", k_list);
        rc = cli_axis_parse(&ks, kspec, "cusp: --kappa");
    }
    if (rc == CLI_EXIT_OK) {
        arch_error err;
        if (cusp_kappa_check(&ks, &err) != ARCH_OK) {
            cli_message("cusp: --kappa %s", err.message);
            rc = CLI_EXIT_USAGE;
        }
    }
    if (rc == CLI_EXIT_OK)
        rc = cli_scene_args_finish(&args, "cusp");
    if (rc == CLI_EXIT_OK && args.src.path && strcmp(args.src.path, "-") == 0) {
        cli_message("cusp: the scene must be a file or --defaults");
        rc = CLI_EXIT_USAGE;
    }
    double same_tol = 0;
    if (rc == CLI_EXIT_OK) {
        arch_scene sc;
        if ((rc = cli_load_scene(&args.src, &sc)) == CLI_EXIT_OK) {
            same_tol = 2.0 * sc.run.period_tol;
            rc = cli_scene_root(&args.src, &j.base);
        }
        arch_scene_fini(&sc);
    }
    if (rc == CLI_EXIT_OK) {
        size_t n = strlen(j.dir) + sizeof "/steps";
        j.steps_dir = malloc(n);
        if (!j.steps_dir ||
            cusp_surface_init(&j.s, &ms, &ks, refine, same_tol, NULL) != ARCH_OK) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
        } else {
            snprintf(j.steps_dir, n, "%s/steps", j.dir);
        }
    }
    if (rc == CLI_EXIT_OK && (rc = cli_make_dir(j.dir)) == CLI_EXIT_OK)
        rc = cli_make_dir(j.steps_dir);
    if (rc == CLI_EXIT_OK) {
        cli_stop_catch();
        rc = execute(&j, fresh, md ? stdout : NULL);
        cli_stop_release();
    }
    job_fini(&j);
    campaign_axis_fini(&ms);
    campaign_axis_fini(&ks);
    return rc;
}
