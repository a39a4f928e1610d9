/*
 * cmd_sweep.c — `archsim sweep`: one scene over a grid of field values, each point run in its
 * own worker process, every result kept on disk, the sweep resumable.
 *
 *   archsim sweep SCENE.json --grid params.M=100,500,900 --grid params.kappa_c=1:0.5:5
 *                 [--set path=value ...] [--jobs N] [--wall-budget S] [--out DIR] [--quiet]
 *
 * Each grid point is the base scene (file or --defaults, then the --set overrides in order),
 * then one "path=value" override per grid axis, then run.wall_budget = S if --wall-budget was
 * given: exactly what `archsim run ... --set ...` would simulate. Its result goes to
 * DIR/points/<cache key>.json (codec_cache_key of the point's scene), so a second sweep over the
 * same or an overlapping grid skips every point that already has a result. DIR/table.csv has one
 * row per grid point (rewritten after every finished point, so it can be watched).
 *
 * DESIGN. Points run in forked worker processes (the process pool, src/exec), at most --jobs at
 * a time, rather than threads:
 * a point that crashes or hangs cannot take the sweep with it (a hung one is killed at twice its
 * wall budget plus a minute), each worker's single OpenBLAS thread and memory go away with it,
 * and the CLI stays single-threaded (cli.h). The parent never simulates; it decodes each
 * point's scene once up front (to get the key and to record a bad point without forking),
 * forks, and reads the finished point's result file back for the table, the same path as a
 * skipped point. Errors of one point (bad scene, numerical failure, crash, unwritable file) go
 * into its row and never stop the sweep. A point whose stored result was `canceled` is run again.
 * SIGINT/SIGTERM stop the launching of points and cancel the running ones (through the engine's
 * progress callback; nothing is stored for them), the table is written, and the exit code is 15.
 * Two sweeps over one DIR share the work through per-point claim files (below): a point
 * claimed by the other sweep is waited for, not run twice.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "exec.h"
#include "sweep.h"

#define SWEEP_HANG_GRACE 60.0     /* seconds beyond twice the wall budget before a kill */
#define SWEEP_EXIT_ELSEWHERE 64   /* a worker's exit: the point is claimed by another sweep */
#define SWEEP_EXIT_STORED 65      /* a worker's exit: another sweep has stored the point */
#define SWEEP_RECHECK 5.0         /* seconds between looks at points running elsewhere */

static const char usage[] =
    "usage: archsim sweep [SCENE.json|-] [--defaults] [--set path=value ...]\n"
    "                     --grid path=SPEC [--grid ...] [--jobs N] [--wall-budget S]\n"
    "                     [--out DIR] [--quiet] [--slurm ...]\n"
    "  Run the scene at every point of the cartesian product of the --grid axes (the last axis\n"
    "  varies fastest). SPEC is a comma list of values and ranges a:step:b (b included):\n"
    "  --grid params.M=100,500,900 --grid params.kappa_c=1:0.5:3,4,5 --grid effects.head=none.\n"
    "  Each point is the scene with --set overrides, then the grid values, then\n"
    "  run.wall_budget=S; it runs in one of N worker processes (default 1) and its result goes\n"
    "  to DIR/points/<cache key>.json (DIR defaults to sweep). Points with a stored result are\n"
    "  skipped, so an interrupted sweep resumes. DIR/table.csv: one row per point (grid values,\n"
    "  metrics, CASA kinematics, wall seconds, status). A point's failure is recorded in its\n"
    "  row; exit 0 once every point has a row, 15 when interrupted. Draw the M x kappa_c map\n"
    "  with `archsim phase`.\n"
    "  --slurm [--slurm-throttle N] [--slurm-partition P] [--slurm-time T] [--db LAB.db]\n"
    "          [--slurm-wait]\n"
    "  Submit the points as Slurm job arrays instead (one point per array task, at most N at\n"
    "  once, each writing its own database shard) and a job that merges the shards into LAB.db\n"
    "  (default archsim.db) and writes DIR/table.csv when the arrays end. Points LAB.db holds\n"
    "  are skipped. Prints the merge job's id; --slurm-wait waits for it (docs/slurm.md).\n";

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---------------------------------------------------------------------------------------------
 * Scenes and result files.
 * ------------------------------------------------------------------------------------------- */

static char *point_path(const sweep *sw, const campaign_sweep_point *pt)
{
    return cli_key_path(sw->points_dir, pt->key);
}

/* Fill pt's row from its result file. Returns 0, or -1 when the file is missing or unreadable
 * (the row's status and error say which). */
static int point_read(const sweep *sw, campaign_sweep_point *pt)
{
    char *path = point_path(sw, pt);
    int rc = path ? cli_row_read(path, &pt->row) : -1;
    free(path);
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * Claims: two sweeps over one DIR (the same command started twice, on one machine, to share the
 * work) run each point once. A worker first looks for the point's result (stored since this
 * sweep started), then claims the point by link()ing a file holding its pid to
 * DIR/points/<key>.claim (atomic, refused if it exists); the claim goes when the point is
 * stored or canceled. A claim whose pid no longer exists (a crashed or killed sweep) is stale
 * and is taken over.
 * ------------------------------------------------------------------------------------------- */
static char *claim_path(const sweep *sw, const campaign_sweep_point *pt, const char *suffix)
{
    size_t n = strlen(sw->points_dir) + strlen(pt->key) + strlen(suffix) + 2;
    char *path = malloc(n);
    if (path)
        snprintf(path, n, "%s/%s%s", sw->points_dir, pt->key, suffix);
    return path;
}

/* The pid in the claim at path if that process is alive, else 0 (no claim, or a stale one). */
static pid_t claim_holder(const char *path)
{
    FILE *fp = fopen(path, "r");
    long pid = 0;
    if (!fp)
        return 0;
    if (fscanf(fp, "%ld", &pid) != 1)
        pid = 0;
    fclose(fp);
    if (pid > 0 && (kill((pid_t)pid, 0) == 0 || errno == EPERM))
        return (pid_t)pid;
    return 0;
}

/* Claim pt for this process: 1 claimed, 0 held by a live process, -1 could not (errno). */
static int claim_take(const sweep *sw, const campaign_sweep_point *pt)
{
    char pid_suffix[40];
    snprintf(pid_suffix, sizeof pid_suffix, ".claim.%ld", (long)getpid());
    char *path = claim_path(sw, pt, ".claim"), *tmp = claim_path(sw, pt, pid_suffix);
    int rc = -1;
    FILE *fp = tmp ? fopen(tmp, "w") : NULL;
    if (fp) {
        int bad = fprintf(fp, "%ld\n", (long)getpid()) < 0;
        bad |= fclose(fp) != 0;
        for (int attempt = 0; !bad && path && attempt < 2 && rc < 0; ++attempt) {
            if (link(tmp, path) == 0)
                rc = 1;
            else if (errno != EEXIST)
                break;
            else if (claim_holder(path) != 0)
                rc = 0;
            else
                unlink(path); /* stale: its sweep is gone */
        }
        unlink(tmp);
    }
    free(path);
    free(tmp);
    return rc;
}

static void claim_drop(const sweep *sw, const campaign_sweep_point *pt)
{
    char *path = claim_path(sw, pt, ".claim");
    if (path)
        unlink(path);
    free(path);
}

/* ---------------------------------------------------------------------------------------------
 * The worker: runs in the forked child, never returns.
 * ------------------------------------------------------------------------------------------- */
static int worker_progress(void *user, const arch_progress *p)
{
    (void)user;
    (void)p;
    return exec_stop_requested() ? 1 : 0; /* SIGTERM from the pool (exec.h) */
}

static void worker_run(const sweep *sw, size_t p)
{
    arch_scene sc;
    arch_result res;
    arch_error err;
    int rc;
    arch_error_clear(&err);
    arch_result_init(&res);
    if (campaign_sweep_scene(&sw->grid, p, &sc, &err) != ARCH_OK) /* decoded once already: cannot fail but OOM */
        _exit(CLI_EXIT_INTERNAL);
    char *stored = point_path(sw, &sw->grid.points[p]);
    if (!stored)
        _exit(CLI_EXIT_INTERNAL);
    if (access(stored, F_OK) == 0) /* stored since this sweep started (another sweep's) */
        _exit(SWEEP_EXIT_STORED);
    int claim = claim_take(sw, &sw->grid.points[p]);
    if (claim == 0)
        _exit(SWEEP_EXIT_ELSEWHERE);
    if (claim < 0) {
        cli_message("sweep: cannot claim %s in %s: %s", sw->grid.points[p].key, sw->points_dir,
                    strerror(errno));
        _exit(CLI_EXIT_IO);
    }
    /* A sweep stores a point before it drops the claim: one that finished between the look
     * above and the claim has left the result. */
    if (access(stored, F_OK) == 0) {
        claim_drop(sw, &sw->grid.points[p]);
        _exit(SWEEP_EXIT_STORED);
    }
    free(stored);
    arch_callbacks cb = {.progress = worker_progress,
                         .user = NULL,
                         .progress_interval = 0.5,
                         .clock = cli_monotonic_clock};
    arch_run(&sc, &cb, &res);
    if (res.status == ARCH_ECANCELED) {
        rc = CLI_EXIT_CANCELED; /* nothing stored: the point runs again on resume */
    } else {
        rc = cli_save_result(sw->points_dir, sw->grid.points[p].key, &sc, &res);
        if (rc == CLI_EXIT_OK)
            rc = cli_exit_code(res.status);
    }
    claim_drop(sw, &sw->grid.points[p]);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    fflush(stderr);
    _exit(rc);
}

/* ---------------------------------------------------------------------------------------------
 * The progress line.
 * ------------------------------------------------------------------------------------------- */
static void progress_line(const sweep *sw, size_t last, double t0)
{
    size_t done = 0, skipped = 0, failed = 0, running = 0;
    for (size_t p = 0; p < sw->grid.n_points; ++p) {
        const campaign_sweep_point *pt = &sw->grid.points[p];
        running += pt->state == CAMPAIGN_POINT_RUNNING;
        if (pt->state != CAMPAIGN_POINT_DONE)
            continue;
        ++done;
        skipped += pt->skipped;
        failed += arch_status_named(pt->row.status) != ARCH_OK;
    }
    if (sw->quiet)
        return;
    char label[256] = "";
    if (last < sw->grid.n_points) {
        const campaign_sweep_point *pt = &sw->grid.points[last];
        char where[160];
        campaign_sweep_label(&sw->grid, last, where, sizeof where);
        snprintf(label, sizeof label, "; %s: %s %s %s vsl %.3g", where, pt->row.status,
                 pt->row.stop_reason, pt->row.beat_class, pt->row.vsl);
    }
    fprintf(stderr, "%sarchsim: sweep %zu/%zu (%zu skipped, %zu not ok), %zu running, %.0f s%s%s",
            sw->tty ? "\r\033[K" : "", done, sw->grid.n_points, skipped, failed, running,
            now_seconds() - t0, label, sw->tty ? "" : "\n");
    fflush(stderr);
}

/* ---------------------------------------------------------------------------------------------
 * The scheduler.
 * ------------------------------------------------------------------------------------------- */

/* A worker ended with wait status ws (canceled: a stop was requested meanwhile): fill its row. */
static void point_finish(const sweep *sw, campaign_sweep_point *pt, int ws, double now, int canceled)
{
    pt->state = CAMPAIGN_POINT_DONE;
    campaign_row *row = &pt->row;
    if (WIFSIGNALED(ws)) {
        cli_copy_text(row->status, sizeof row->status,
                      WTERMSIG(ws) == SIGKILL ? "killed" : "crashed");
        snprintf(row->error, sizeof row->error, "worker ended by signal %d after %.0f s",
                 WTERMSIG(ws), now - pt->started);
        row->wall = round(1e3 * (now - pt->started)) / 1e3;
        return;
    }
    int code = WIFEXITED(ws) ? WEXITSTATUS(ws) : CLI_EXIT_INTERNAL;
    if (code == SWEEP_EXIT_ELSEWHERE) {
        pt->state = CAMPAIGN_POINT_ELSEWHERE; /* looked at again once the pool is through */
        cli_copy_text(row->status, sizeof row->status, "elsewhere");
        return;
    }
    if (code == SWEEP_EXIT_STORED) {
        pt->skipped = 1;
        code = CLI_EXIT_OK;
    }
    if (code == CLI_EXIT_CANCELED && canceled) {
        cli_copy_text(row->status, sizeof row->status, "canceled");
        cli_copy_text(row->error, sizeof row->error, "sweep interrupted");
        return;
    }
    if (point_read(sw, pt) != 0 && code != CLI_EXIT_OK)
        snprintf(row->error, sizeof row->error, "worker exit code %d, no result stored", code);
}

/* The pool's callbacks (exec.h): ctx is the sweep being run. */
typedef struct {
    sweep *sw;
    double t0;
    int rc; /* first failure to write the table */
} sweep_run_ctx;

/* The task number n_points is a pause: a worker that sleeps SWEEP_RECHECK seconds (or until a
 * stop is requested), so that waiting for points running elsewhere is interruptible like the
 * rest of the sweep. */
static void pool_run(void *user, size_t p)
{
    const sweep *sw = ((sweep_run_ctx *)user)->sw;
    if (p == sw->grid.n_points) {
        for (int k = 0; k < (int)(10 * SWEEP_RECHECK) && !exec_stop_requested(); ++k)
            nanosleep(&(struct timespec){.tv_sec = 0, .tv_nsec = 100000000L}, NULL);
        _exit(CLI_EXIT_OK);
    }
    worker_run(sw, p);
}

static void pool_started(void *user, size_t p, pid_t pid)
{
    if (p == ((sweep_run_ctx *)user)->sw->grid.n_points)
        return;
    campaign_sweep_point *pt = &((sweep_run_ctx *)user)->sw->grid.points[p];
    pt->state = CAMPAIGN_POINT_RUNNING;
    (void)pid;
    pt->started = now_seconds();
}

static void pool_done(void *user, const exec_outcome *o)
{
    sweep *sw = ((sweep_run_ctx *)user)->sw;
    if (o->task == sw->grid.n_points)
        return;
    campaign_sweep_point *pt = &sw->grid.points[o->task];
    if (o->fork_errno) {
        cli_copy_text(pt->row.status, sizeof pt->row.status, "internal");
        snprintf(pt->row.error, sizeof pt->row.error, "fork: %s", strerror(o->fork_errno));
        pt->state = CAMPAIGN_POINT_DONE;
        return;
    }
    point_finish(sw, pt, o->wait_status, now_seconds(), o->canceled);
}

static void pool_tick(void *user, size_t last, size_t running)
{
    (void)running;
    sweep_run_ctx *ctx = user;
    if (last == ctx->sw->grid.n_points)
        return;
    int trc = sweep_table_write(ctx->sw);
    if (trc != CLI_EXIT_OK)
        ctx->rc = trc;
    progress_line(ctx->sw, last, ctx->t0);
}

static int sweep_execute(sweep *sw)
{
    sweep_run_ctx ctx = {.sw = sw, .t0 = now_seconds(), .rc = CLI_EXIT_OK};
    size_t todo = 0, invalid = 0;
    size_t *tasks = malloc((sw->grid.n_points ? sw->grid.n_points : 1) * sizeof *tasks);
    if (!tasks) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    for (size_t p = 0; p < sw->grid.n_points; ++p) {
        if (sw->grid.points[p].state == CAMPAIGN_POINT_PENDING)
            tasks[todo++] = p;
        invalid += sw->grid.points[p].state == CAMPAIGN_POINT_DONE && !sw->grid.points[p].skipped;
    }
    if (!sw->quiet)
        cli_message("sweep: %zu points, %zu stored already, %zu invalid, %zu to run on %zu "
                    "worker%s into %s",
                    sw->grid.n_points, sw->grid.n_points - todo - invalid, invalid, todo, sw->jobs,
                    sw->jobs == 1 ? "" : "s", sw->dir);
    exec_pool_config pc = {.jobs = sw->jobs,
                           .kill_after = sw->wall_budget > 0
                                             ? 2.0 * sw->wall_budget + SWEEP_HANG_GRACE
                                             : 0.0,
                           .run = pool_run,
                           .started = pool_started,
                           .done = pool_done,
                           .tick = pool_tick,
                           .user = &ctx};
    exec_status es = exec_pool_run(&pc, tasks, todo);
    /* Points another sweep was running: read them once stored, run them once their claim is
     * gone (that sweep stopped first), else pause and look again. */
    while (es == EXEC_OK) {
        size_t elsewhere = 0;
        todo = 0;
        for (size_t p = 0; p < sw->grid.n_points; ++p) {
            campaign_sweep_point *pt = &sw->grid.points[p];
            if (pt->state != CAMPAIGN_POINT_ELSEWHERE)
                continue;
            char *path = point_path(sw, pt), *claim = claim_path(sw, pt, ".claim");
            if (!path || !claim) {
                free(path);
                free(claim);
                free(tasks);
                cli_message("out of memory");
                return CLI_EXIT_INTERNAL;
            }
            campaign_row_init(&pt->row);
            if (access(path, F_OK) == 0) {
                point_read(sw, pt);
                pt->state = CAMPAIGN_POINT_DONE;
                pt->skipped = 1;
                progress_line(sw, p, ctx.t0);
            } else if (claim_holder(claim) == 0) {
                pt->state = CAMPAIGN_POINT_PENDING;
                tasks[todo++] = p;
            } else {
                cli_copy_text(pt->row.status, sizeof pt->row.status, "elsewhere");
                ++elsewhere;
            }
            free(path);
            free(claim);
        }
        if (todo == 0 && elsewhere == 0)
            break;
        if (sweep_table_write(sw) != CLI_EXIT_OK)
            ctx.rc = CLI_EXIT_IO;
        if (todo == 0)
            tasks[todo++] = sw->grid.n_points; /* the pause */
        es = exec_pool_run(&pc, tasks, todo);
    }
    free(tasks);
    int trc = sweep_table_write(sw);
    if (sw->tty && !sw->quiet)
        fputc('\n', stderr);
    int rc = ctx.rc;
    if (rc == CLI_EXIT_OK)
        rc = trc;
    return rc == CLI_EXIT_OK && es == EXEC_CANCELED ? CLI_EXIT_CANCELED : rc;
}

/* Decode every point's scene once: its key, or its row as `invalid`; a stored result makes it
 * skipped. */
static int sweep_prepare(sweep *sw)
{
    for (size_t p = 0; p < sw->grid.n_points; ++p) {
        campaign_sweep_point *pt = &sw->grid.points[p];
        if (campaign_sweep_decode(&sw->grid, p) != ARCH_OK) {
            cli_message("out of memory");
            return CLI_EXIT_INTERNAL;
        }
        if (pt->state == CAMPAIGN_POINT_DONE)
            continue;
        char *path = point_path(sw, pt);
        if (!path) {
            cli_message("out of memory");
            return CLI_EXIT_INTERNAL;
        }
        struct stat stbuf;
        if (stat(path, &stbuf) == 0 && point_read(sw, pt) == 0 &&
            arch_status_named(pt->row.status) != ARCH_ECANCELED) {
            pt->state = CAMPAIGN_POINT_DONE;
            pt->skipped = 1;
        } else {
            campaign_sweep_point fresh = {.state = CAMPAIGN_POINT_PENDING};
            memcpy(fresh.key, pt->key, sizeof fresh.key);
            campaign_row_init(&fresh.row);
            *pt = fresh;
        }
        free(path);
    }
    return CLI_EXIT_OK;
}

/* The base scene object: the file (or {} for --defaults) with the --set overrides applied, as
 * cli_load_scene does before decoding. Decoded once here so that a bad base scene is a usage
 * error before any point runs. */
static int load_base(const cli_scene_source *src, json_t **out)
{
    arch_scene sc;
    int rc = cli_load_scene(src, &sc); /* prints the scene's own errors */
    if (rc != CLI_EXIT_OK)
        return rc;
    arch_scene_fini(&sc);
    arch_error err;
    arch_error_clear(&err);
    json_t *root = NULL;
    if (src->defaults) {
        root = json_object();
    } else {
        char *text = NULL;
        size_t len = 0;
        if ((rc = cli_read_file(src->path, &text, &len)) != CLI_EXIT_OK)
            return rc;
        root = codec_json_parse(text, len, &err);
        free(text);
    }
    for (size_t i = 0; root && i < src->n_sets; ++i)
        if (codec_scene_override(root, src->sets[i], &err) != ARCH_OK) {
            json_decref(root);
            root = NULL;
        }
    if (!root) {
        cli_message("sweep: cannot re-read the scene (was stdin consumed?)");
        return CLI_EXIT_USAGE;
    }
    *out = root;
    return CLI_EXIT_OK;
}

int cli_cmd_sweep(int argc, char **argv)
{
    cli_scene_args args;
    sweep sw;
    const char *value;
    int rc = CLI_EXIT_OK;
    memset(&sw, 0, sizeof sw);
    sw.dir = "sweep";
    sw.jobs = 1;
    cli_scene_args_init(&args);
    for (int i = 1; i < argc && rc == CLI_EXIT_OK; ++i) {
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            sweep_fini(&sw);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--quiet") == 0 || strcmp(argv[i], "-q") == 0) {
            sw.quiet = 1;
        } else if ((m = cli_option(argc, argv, &i, "--grid", &value)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
            else if (sw.grid.n_axes == CAMPAIGN_SWEEP_MAX_AXES) {
                cli_message("sweep: at most %d --grid axes", CAMPAIGN_SWEEP_MAX_AXES);
                rc = CLI_EXIT_USAGE;
            } else
                rc = cli_axis_parse(&sw.grid.axes[sw.grid.n_axes++], value, "sweep: --grid");
        } else if ((m = cli_option(argc, argv, &i, "--jobs", &value)) != 0) {
            char *end;
            long j = m > 0 ? strtol(value, &end, 10) : 0;
            if (m < 0 || *value == '\0' || *end != '\0' || j < 1 || j > 256) {
                cli_message("sweep: --jobs takes a number of processes 1..256");
                rc = CLI_EXIT_USAGE;
            } else
                sw.jobs = (size_t)j;
        } else if ((m = cli_option(argc, argv, &i, "--wall-budget", &value)) != 0) {
            if (m < 0 || campaign_parse_real(value, &sw.wall_budget) || sw.wall_budget < 0) {
                cli_message("sweep: --wall-budget takes seconds >= 0");
                rc = CLI_EXIT_USAGE;
            } else if (sw.wall_budget > 0) {
                snprintf(sw.grid.budget_set, sizeof sw.grid.budget_set, "run.wall_budget=%s", value);
            }
        } else if (strcmp(argv[i], "--slurm") == 0) {
            sw.slurm.on = 1;
        } else if (strcmp(argv[i], "--slurm-wait") == 0) {
            sw.slurm.wait = 1;
        } else if ((m = cli_option(argc, argv, &i, "--slurm-throttle", &value)) != 0) {
            char *end;
            long t = m > 0 ? strtol(value, &end, 10) : 0;
            if (m < 0 || *value == '\0' || *end != '\0' || t < 1 || t > CAMPAIGN_SWEEP_MAX_POINTS) {
                cli_message("sweep: --slurm-throttle takes a number of array tasks at once >= 1");
                rc = CLI_EXIT_USAGE;
            } else
                sw.slurm.throttle = (size_t)t;
        } else if ((m = cli_option(argc, argv, &i, "--slurm-partition", &value)) != 0) {
            if (m < 0 || !*value || strpbrk(value, " \t\n,=")) {
                cli_message("sweep: --slurm-partition takes one partition name");
                rc = CLI_EXIT_USAGE;
            } else
                sw.slurm.partition = value;
        } else if ((m = cli_option(argc, argv, &i, "--slurm-time", &value)) != 0) {
            /* Slurm's forms: M, M:S, H:M:S, D-H, D-H:M, D-H:M:S. */
            if (m < 0 || !*value || strspn(value, "0123456789:-") != strlen(value) ||
                !strchr("0123456789", value[0]) || strlen(value) > 32) {
                cli_message("sweep: --slurm-time takes a Slurm time limit (minutes, M:S, H:M:S "
                            "or D-H:M:S)");
                rc = CLI_EXIT_USAGE;
            } else
                sw.slurm.time_limit = value;
        } else if ((m = cli_option(argc, argv, &i, "--db", &value)) != 0) {
            if (m < 0 || !*value)
                rc = CLI_EXIT_USAGE;
            else
                sw.slurm.db = value;
        } else if ((m = cli_option(argc, argv, &i, "--out", &value)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
            else
                sw.dir = value;
        } else if ((m = cli_scene_arg(&args, "sweep", argc, argv, &i)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
        } else {
            cli_message("sweep: unknown option %s\n%s", argv[i], usage);
            rc = CLI_EXIT_USAGE;
        }
    }
    if (rc == CLI_EXIT_OK && sw.grid.n_axes == 0) {
        cli_message("sweep: needs at least one --grid path=values\n%s", usage);
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK && !sw.slurm.on &&
        (sw.slurm.wait || sw.slurm.throttle || sw.slurm.partition || sw.slurm.time_limit ||
         sw.slurm.db)) {
        cli_message("sweep: --slurm-throttle, --slurm-partition, --slurm-time, --slurm-wait and "
                    "--db go with --slurm");
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK && sw.slurm.on && sw.jobs != 1) {
        cli_message("sweep: --jobs is for a local sweep; with --slurm use --slurm-throttle");
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK)
        rc = cli_scene_args_finish(&args, "sweep");
    if (rc == CLI_EXIT_OK && args.src.path && strcmp(args.src.path, "-") == 0) {
        cli_message("sweep: the scene must be a file or --defaults (it is read twice)");
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK && campaign_grid_size(sw.grid.axes, sw.grid.n_axes, CAMPAIGN_SWEEP_MAX_POINTS,
                                                &sw.grid.n_points) != ARCH_OK) {
        cli_message("sweep: more than %d points", CAMPAIGN_SWEEP_MAX_POINTS);
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK)
        rc = load_base(&args.src, &sw.grid.base);
    if (rc == CLI_EXIT_OK) {
        size_t n = strlen(sw.dir) + sizeof "/points";
        sw.grid.points = calloc(sw.grid.n_points, sizeof *sw.grid.points);
        sw.points_dir = malloc(n);
        if (!sw.grid.points || !sw.points_dir) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
        } else {
            snprintf(sw.points_dir, n, "%s/points", sw.dir);
        }
    }
    if (rc == CLI_EXIT_OK && sw.slurm.on) {
        rc = sweep_slurm_run(&sw); /* its own directories, after Slurm has answered */
        sweep_fini(&sw);
        return rc;
    }
    if (rc == CLI_EXIT_OK && (rc = cli_make_dir(sw.dir)) == CLI_EXIT_OK)
        rc = cli_make_dir(sw.points_dir);
    if (rc == CLI_EXIT_OK)
        rc = sweep_prepare(&sw);
    if (rc == CLI_EXIT_OK) {
        sw.tty = isatty(STDERR_FILENO);
        rc = sweep_execute(&sw); /* SIGINT/SIGTERM are the pool's while it runs (exec.h) */
    }
    sweep_fini(&sw);
    return rc;
}
