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

#define SWEEP_MAX_AXES 8
#define SWEEP_MAX_POINTS 100000
#define SWEEP_HANG_GRACE 60.0     /* seconds beyond twice the wall budget before a kill */

static const char usage[] =
    "usage: archsim sweep [SCENE.json|-] [--defaults] [--set path=value ...]\n"
    "                     --grid path=SPEC [--grid ...] [--jobs N] [--wall-budget S]\n"
    "                     [--out DIR] [--quiet]\n"
    "  Run the scene at every point of the cartesian product of the --grid axes (the last axis\n"
    "  varies fastest). SPEC is a comma list of values and ranges a:step:b (b included):\n"
    "  --grid params.M=100,500,900 --grid params.kappa_c=1:0.5:3,4,5 --grid effects.head=none.\n"
    "  Each point is the scene with --set overrides, then the grid values, then\n"
    "  run.wall_budget=S; it runs in one of N worker processes (default 1) and its result goes\n"
    "  to DIR/points/<cache key>.json (DIR defaults to sweep). Points with a stored result are\n"
    "  skipped, so an interrupted sweep resumes. DIR/table.csv: one row per point (grid values,\n"
    "  metrics, wall seconds, status). A point's failure is recorded in its row; exit 0 once\n"
    "  every point has a row, 15 when interrupted. Draw the M x kappa_c map with `archsim phase`.\n";

/* One grid axis: a field path and its values as text (passed to codec_scene_override). */
typedef struct {
    const char *path; /* borrowed from argv (the text before '=') */
    size_t path_len;
    char **values;    /* owned */
    size_t n;
} sweep_axis;

typedef enum { POINT_PENDING = 0, POINT_RUNNING, POINT_DONE } point_state;

/* One grid point and its table row. Text cells are "" when unknown, numbers NaN. */
typedef struct {
    point_state state;
    char key[65];       /* "" for a scene that does not decode */
    pid_t pid;
    double started;     /* monotonic seconds at fork */
    int skipped;        /* result found on disk */
    char status[24];    /* arch status slug, or invalid / crashed / killed / io / canceled */
    char stop_reason[24];
    char beat_class[24];
    double period, frequency, vsl, vap, yaw, amplitude, wavenumber, beats, wall;
    char error[520];  /* field (128) + ": " + message (384) */
} sweep_point;

typedef struct {
    sweep_axis axes[SWEEP_MAX_AXES];
    size_t n_axes;
    size_t n_points;
    sweep_point *points; /* [n_points] */
    json_t *base;        /* base scene object with the --set overrides applied */
    double wall_budget;  /* 0 = none */
    char budget_set[64]; /* "run.wall_budget=S" or "" */
    const char *dir;
    char *points_dir;
    size_t jobs;
    int quiet, tty;
} sweep;

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---------------------------------------------------------------------------------------------
 * Grid specification.
 * ------------------------------------------------------------------------------------------- */
static int axis_push(sweep_axis *ax, const char *text, size_t len)
{
    char **v = realloc(ax->values, (ax->n + 1) * sizeof *v);
    if (!v)
        return -1;
    ax->values = v;
    if (!(v[ax->n] = malloc(len + 1)))
        return -1;
    memcpy(v[ax->n], text, len);
    v[ax->n][len] = '\0';
    ax->n++;
    return 0;
}

static int parse_real(const char *s, double *out)
{
    char *end;
    errno = 0;
    *out = strtod(s, &end);
    return end != s && *end == '\0' && errno == 0 && isfinite(*out) ? 0 : -1;
}

/* Expand "a:step:b" (b included when it is reached to 1e-9 steps) into ax. The values are
 * rounded to 12 significant digits so that 1:0.1:2 gives 1.3, not 1.3000000000000003. */
static int axis_range(sweep_axis *ax, const char *item)
{
    char buf[128], *p1, *p2;
    double a, step, b;
    if (strlen(item) >= sizeof buf)
        return -1;
    strcpy(buf, item);
    if (!(p1 = strchr(buf, ':')) || !(p2 = strchr(p1 + 1, ':')) || strchr(p2 + 1, ':'))
        return -1;
    *p1++ = '\0';
    *p2++ = '\0';
    if (parse_real(buf, &a) || parse_real(p1, &step) || parse_real(p2, &b) || step == 0.0 ||
        (b - a) / step < 0.0)
        return -1;
    double count = floor((b - a) / step + 1e-9) + 1.0;
    if (count > SWEEP_MAX_POINTS)
        return -1;
    for (size_t i = 0; i < (size_t)count; ++i) {
        char tmp[40], out[CODEC_REAL_MAX];
        snprintf(tmp, sizeof tmp, "%.12g", a + (double)i * step);
        size_t n = codec_format_real(strtod(tmp, NULL), out);
        if (axis_push(ax, out, n))
            return -2;
    }
    return 0;
}

/* "path=v1,a:step:b,..." into ax. Returns CLI_EXIT_OK, CLI_EXIT_USAGE or CLI_EXIT_INTERNAL
 * (message printed). */
static int axis_parse(sweep_axis *ax, const char *spec)
{
    const char *eq = strchr(spec, '=');
    memset(ax, 0, sizeof *ax);
    if (!eq || eq == spec || eq[1] == '\0') {
        cli_message("sweep: --grid %s: expected path=values", spec);
        return CLI_EXIT_USAGE;
    }
    ax->path = spec;
    ax->path_len = (size_t)(eq - spec);
    for (const char *item = eq + 1; *item;) {
        const char *comma = strchr(item, ',');
        size_t len = comma ? (size_t)(comma - item) : strlen(item);
        char one[128];
        if (len == 0 || len >= sizeof one) {
            cli_message("sweep: --grid %s: empty or overlong value", spec);
            return CLI_EXIT_USAGE;
        }
        memcpy(one, item, len);
        one[len] = '\0';
        int r = strchr(one, ':') ? axis_range(ax, one) : axis_push(ax, one, len);
        if (r == -1 && strchr(one, ':')) {
            cli_message("sweep: --grid %s: '%s' is not a range a:step:b with b reachable from a",
                        spec, one);
            return CLI_EXIT_USAGE;
        }
        if (r != 0) {
            cli_message("out of memory");
            return CLI_EXIT_INTERNAL;
        }
        item += len + (comma ? 1 : 0);
        if (comma && *item == '\0') {
            cli_message("sweep: --grid %s: trailing comma", spec);
            return CLI_EXIT_USAGE;
        }
    }
    return CLI_EXIT_OK;
}

/* Index of point p along axis a (the last axis varies fastest). */
static size_t point_index(const sweep *sw, size_t p, size_t a)
{
    for (size_t b = sw->n_axes; b-- > a + 1;)
        p /= sw->axes[b].n;
    return p % sw->axes[a].n;
}

/* ---------------------------------------------------------------------------------------------
 * Scenes and result files.
 * ------------------------------------------------------------------------------------------- */

/* Decode the scene of point p into *sc (initialised here; fini'd by the caller on ARCH_OK). */
static arch_status point_scene(const sweep *sw, size_t p, arch_scene *sc, arch_error *err)
{
    json_t *root = json_deep_copy(sw->base);
    arch_status st = root ? ARCH_OK : ARCH_ENOMEM;
    for (size_t a = 0; a < sw->n_axes && st == ARCH_OK; ++a) {
        const sweep_axis *ax = &sw->axes[a];
        const char *v = ax->values[point_index(sw, p, a)];
        size_t n = ax->path_len + strlen(v) + 2;
        char *assign = malloc(n);
        if (!assign) {
            st = ARCH_ENOMEM;
            break;
        }
        snprintf(assign, n, "%.*s=%s", (int)ax->path_len, ax->path, v);
        st = codec_scene_override(root, assign, err);
        free(assign);
    }
    if (st == ARCH_OK && sw->budget_set[0])
        st = codec_scene_override(root, sw->budget_set, err);
    if (st == ARCH_OK)
        st = codec_scene_from_json(root, sc, err);
    if (st == ARCH_ENOMEM)
        snprintf(err->message, sizeof err->message, "out of memory");
    json_decref(root);
    return st;
}

static char *point_path(const sweep *sw, const sweep_point *pt)
{
    return cli_key_path(sw->points_dir, pt->key);
}

static void copy_text(char *dst, size_t cap, const char *src)
{
    snprintf(dst, cap, "%s", src ? src : "");
}

static double member_real(const json_t *obj, const char *name)
{
    const json_t *v = json_object_get(obj, name);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

/* Fill pt's row from its result file. Returns 0, or -1 when the file is missing or unreadable
 * (pt->status and error say which). */
static int point_read(const sweep *sw, sweep_point *pt)
{
    char *path = point_path(sw, pt);
    FILE *fp = path ? fopen(path, "rb") : NULL;
    json_error_t jerr;
    json_t *root = fp ? json_loadf(fp, 0, &jerr) : NULL;
    int rc = -1;
    if (!fp) {
        copy_text(pt->status, sizeof pt->status, "io");
        snprintf(pt->error, sizeof pt->error, "no result file: %s", strerror(errno));
    } else if (!root) {
        copy_text(pt->status, sizeof pt->status, "io");
        snprintf(pt->error, sizeof pt->error, "unreadable result file: line %d: %s", jerr.line,
                 jerr.text);
    } else {
        const json_t *m = json_object_get(root, "metrics");
        const json_t *e = json_object_get(root, "error");
        copy_text(pt->status, sizeof pt->status, json_string_value(json_object_get(root, "status")));
        copy_text(pt->stop_reason, sizeof pt->stop_reason,
                  json_string_value(json_object_get(root, "stop_reason")));
        copy_text(pt->beat_class, sizeof pt->beat_class,
                  json_string_value(json_object_get(m, "beat_class")));
        pt->period = member_real(m, "period");
        pt->frequency = member_real(m, "frequency");
        pt->vsl = member_real(m, "vsl_per_beat");
        pt->vap = member_real(m, "vap_per_beat");
        pt->yaw = member_real(m, "yaw");
        pt->amplitude = member_real(m, "amplitude");
        pt->wavenumber = member_real(m, "wavenumber");
        pt->beats = member_real(m, "beats_simulated");
        pt->wall = round(1e3 * member_real(json_object_get(root, "cost"), "wall")) / 1e3;
        copy_text(pt->error, sizeof pt->error, json_string_value(json_object_get(e, "message")));
        rc = 0;
    }
    json_decref(root);
    if (fp)
        fclose(fp);
    free(path);
    return rc;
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
    if (point_scene(sw, p, &sc, &err) != ARCH_OK) /* decoded once already: cannot fail but OOM */
        _exit(CLI_EXIT_INTERNAL);
    arch_callbacks cb = {.progress = worker_progress,
                         .user = NULL,
                         .progress_interval = 0.5,
                         .clock = cli_monotonic_clock};
    arch_run(&sc, &cb, &res);
    if (res.status == ARCH_ECANCELED) {
        rc = CLI_EXIT_CANCELED; /* nothing stored: the point runs again on resume */
    } else {
        rc = cli_save_result(sw->points_dir, sw->points[p].key, &sc, &res);
        if (rc == CLI_EXIT_OK)
            rc = cli_exit_code(res.status);
    }
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    fflush(stderr);
    _exit(rc);
}

/* ---------------------------------------------------------------------------------------------
 * The table and the progress line.
 * ------------------------------------------------------------------------------------------- */
static void csv_text(FILE *fp, const char *s)
{
    if (!strpbrk(s, ",\"\n\r")) {
        fputs(s, fp);
        return;
    }
    fputc('"', fp);
    for (; *s; ++s) {
        if (*s == '"')
            fputc('"', fp);
        fputc(*s == '\n' || *s == '\r' ? ' ' : *s, fp);
    }
    fputc('"', fp);
}

static void csv_real(FILE *fp, double v)
{
    char buf[CODEC_REAL_MAX];
    if (isfinite(v)) {
        codec_format_real(v, buf);
        fputs(buf, fp);
    }
}

/* Rewrite DIR/table.csv from the rows so far (pending points have an empty status). */
static int table_write(const sweep *sw)
{
    size_t n = strlen(sw->dir) + sizeof "/table.csv";
    char *path = malloc(n);
    cli_output out;
    if (!path) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    snprintf(path, n, "%s/table.csv", sw->dir);
    int rc = cli_output_open(&out, path);
    free(path);
    if (rc != CLI_EXIT_OK)
        return rc;
    FILE *fp = out.fp;
    for (size_t a = 0; a < sw->n_axes; ++a) {
        char name[160];
        snprintf(name, sizeof name, "%.*s", (int)sw->axes[a].path_len, sw->axes[a].path);
        csv_text(fp, name);
        fputc(',', fp);
    }
    fputs("stop_reason,beat_class,period_tau_d,frequency_per_tau_d,vsl_per_beat_L,vap_per_beat_L,"
          "yaw_rad,amplitude_L,wavenumber_per_L,beats_simulated,wall_s,status,key,error\n",
          fp);
    for (size_t p = 0; p < sw->n_points; ++p) {
        const sweep_point *pt = &sw->points[p];
        for (size_t a = 0; a < sw->n_axes; ++a) {
            csv_text(fp, sw->axes[a].values[point_index(sw, p, a)]);
            fputc(',', fp);
        }
        csv_text(fp, pt->stop_reason);
        fputc(',', fp);
        csv_text(fp, pt->beat_class);
        const double nums[] = {pt->period, pt->frequency, pt->vsl,  pt->vap, pt->yaw,
                               pt->amplitude, pt->wavenumber, pt->beats, pt->wall};
        for (size_t k = 0; k < sizeof nums / sizeof nums[0]; ++k) {
            fputc(',', fp);
            csv_real(fp, nums[k]);
        }
        fputc(',', fp);
        csv_text(fp, pt->state == POINT_DONE ? pt->status : "");
        fputc(',', fp);
        csv_text(fp, pt->key);
        fputc(',', fp);
        csv_text(fp, pt->error);
        fputc('\n', fp);
    }
    if (ferror(fp)) {
        out.failed = 1;
        out.errno_saved = errno;
    }
    return cli_output_commit(&out);
}

/* "M=900 kappa_c=1.5": the last path component of each axis and the point's value. */
static void point_label(const sweep *sw, size_t p, char *buf, size_t cap)
{
    size_t used = 0;
    buf[0] = '\0';
    for (size_t a = 0; a < sw->n_axes && used < cap; ++a) {
        const sweep_axis *ax = &sw->axes[a];
        const char *name = ax->path;
        for (size_t k = 0; k < ax->path_len; ++k)
            if (ax->path[k] == '.')
                name = ax->path + k + 1;
        int len = (int)(ax->path_len - (size_t)(name - ax->path));
        int w = snprintf(buf + used, cap - used, "%s%.*s=%s", a ? " " : "", len, name,
                         ax->values[point_index(sw, p, a)]);
        used += w > 0 ? (size_t)w : 0;
    }
}

static void progress_line(const sweep *sw, size_t last, double t0)
{
    size_t done = 0, skipped = 0, failed = 0, running = 0;
    for (size_t p = 0; p < sw->n_points; ++p) {
        const sweep_point *pt = &sw->points[p];
        running += pt->state == POINT_RUNNING;
        if (pt->state != POINT_DONE)
            continue;
        ++done;
        skipped += pt->skipped;
        failed += strcmp(pt->status, "ok") != 0;
    }
    if (sw->quiet)
        return;
    char label[256] = "";
    if (last < sw->n_points) {
        const sweep_point *pt = &sw->points[last];
        char where[160];
        point_label(sw, last, where, sizeof where);
        snprintf(label, sizeof label, "; %s: %s %s %s vsl %.3g", where, pt->status,
                 pt->stop_reason, pt->beat_class, pt->vsl);
    }
    fprintf(stderr, "%sarchsim: sweep %zu/%zu (%zu skipped, %zu not ok), %zu running, %.0f s%s%s",
            sw->tty ? "\r\033[K" : "", done, sw->n_points, skipped, failed, running,
            now_seconds() - t0, label, sw->tty ? "" : "\n");
    fflush(stderr);
}

/* ---------------------------------------------------------------------------------------------
 * The scheduler.
 * ------------------------------------------------------------------------------------------- */

/* A worker ended with wait status ws (canceled: a stop was requested meanwhile): fill its row. */
static void point_finish(const sweep *sw, sweep_point *pt, int ws, double now, int canceled)
{
    pt->state = POINT_DONE;
    pt->pid = 0;
    if (WIFSIGNALED(ws)) {
        copy_text(pt->status, sizeof pt->status, WTERMSIG(ws) == SIGKILL ? "killed" : "crashed");
        snprintf(pt->error, sizeof pt->error, "worker ended by signal %d after %.0f s",
                 WTERMSIG(ws), now - pt->started);
        pt->wall = round(1e3 * (now - pt->started)) / 1e3;
        return;
    }
    int code = WIFEXITED(ws) ? WEXITSTATUS(ws) : CLI_EXIT_INTERNAL;
    if (code == CLI_EXIT_CANCELED && canceled) {
        copy_text(pt->status, sizeof pt->status, "canceled");
        copy_text(pt->error, sizeof pt->error, "sweep interrupted");
        return;
    }
    if (point_read(sw, pt) != 0 && code != CLI_EXIT_OK)
        snprintf(pt->error, sizeof pt->error, "worker exit code %d, no result stored", code);
}

/* The pool's callbacks (exec.h): ctx is the sweep being run. */
typedef struct {
    sweep *sw;
    double t0;
    int rc; /* first failure to write the table */
} sweep_run_ctx;

static void pool_run(void *user, size_t p)
{
    worker_run(((sweep_run_ctx *)user)->sw, p);
}

static void pool_started(void *user, size_t p, pid_t pid)
{
    sweep_point *pt = &((sweep_run_ctx *)user)->sw->points[p];
    pt->state = POINT_RUNNING;
    pt->pid = pid;
    pt->started = now_seconds();
}

static void pool_done(void *user, const exec_outcome *o)
{
    sweep *sw = ((sweep_run_ctx *)user)->sw;
    sweep_point *pt = &sw->points[o->task];
    if (o->fork_errno) {
        copy_text(pt->status, sizeof pt->status, "internal");
        snprintf(pt->error, sizeof pt->error, "fork: %s", strerror(o->fork_errno));
        pt->state = POINT_DONE;
        return;
    }
    point_finish(sw, pt, o->wait_status, now_seconds(), o->canceled);
}

static void pool_tick(void *user, size_t last, size_t running)
{
    (void)running;
    sweep_run_ctx *ctx = user;
    int trc = table_write(ctx->sw);
    if (trc != CLI_EXIT_OK)
        ctx->rc = trc;
    progress_line(ctx->sw, last, ctx->t0);
}

static int sweep_execute(sweep *sw)
{
    sweep_run_ctx ctx = {.sw = sw, .t0 = now_seconds(), .rc = CLI_EXIT_OK};
    size_t todo = 0, invalid = 0;
    size_t *tasks = malloc((sw->n_points ? sw->n_points : 1) * sizeof *tasks);
    if (!tasks) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    for (size_t p = 0; p < sw->n_points; ++p) {
        if (sw->points[p].state == POINT_PENDING)
            tasks[todo++] = p;
        invalid += sw->points[p].state == POINT_DONE && !sw->points[p].skipped;
    }
    if (!sw->quiet)
        cli_message("sweep: %zu points, %zu stored already, %zu invalid, %zu to run on %zu "
                    "worker%s into %s",
                    sw->n_points, sw->n_points - todo - invalid, invalid, todo, sw->jobs,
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
    free(tasks);
    int trc = table_write(sw);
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
    for (size_t p = 0; p < sw->n_points; ++p) {
        sweep_point *pt = &sw->points[p];
        arch_scene sc;
        arch_error err;
        arch_error_clear(&err);
        pt->period = pt->frequency = pt->vsl = pt->vap = pt->yaw = NAN;
        pt->amplitude = pt->wavenumber = pt->beats = pt->wall = NAN;
        arch_status st = point_scene(sw, p, &sc, &err);
        if (st == ARCH_OK) {
            st = codec_cache_key(&sc, NULL, pt->key);
            arch_scene_fini(&sc);
        }
        if (st == ARCH_ENOMEM) {
            cli_message("out of memory");
            return CLI_EXIT_INTERNAL;
        }
        if (st != ARCH_OK) {
            pt->key[0] = '\0';
            pt->state = POINT_DONE;
            copy_text(pt->status, sizeof pt->status, "invalid");
            if (err.field[0] && strncmp(err.message, err.field, strlen(err.field)) != 0)
                snprintf(pt->error, sizeof pt->error, "%s: %s", err.field, err.message);
            else
                copy_text(pt->error, sizeof pt->error, err.message);
            continue;
        }
        char *path = point_path(sw, pt);
        if (!path) {
            cli_message("out of memory");
            return CLI_EXIT_INTERNAL;
        }
        struct stat stbuf;
        if (stat(path, &stbuf) == 0 && point_read(sw, pt) == 0 &&
            strcmp(pt->status, "canceled") != 0) {
            pt->state = POINT_DONE;
            pt->skipped = 1;
        } else {
            sweep_point fresh = {.state = POINT_PENDING};
            memcpy(fresh.key, pt->key, sizeof fresh.key);
            fresh.period = fresh.frequency = fresh.vsl = fresh.vap = fresh.yaw = NAN;
            fresh.amplitude = fresh.wavenumber = fresh.beats = fresh.wall = NAN;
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

static void sweep_fini(sweep *sw)
{
    for (size_t a = 0; a < sw->n_axes; ++a) {
        for (size_t k = 0; k < sw->axes[a].n; ++k)
            free(sw->axes[a].values[k]);
        free(sw->axes[a].values);
    }
    free(sw->points);
    free(sw->points_dir);
    json_decref(sw->base);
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
            else if (sw.n_axes == SWEEP_MAX_AXES) {
                cli_message("sweep: at most %d --grid axes", SWEEP_MAX_AXES);
                rc = CLI_EXIT_USAGE;
            } else
                rc = axis_parse(&sw.axes[sw.n_axes++], value);
        } else if ((m = cli_option(argc, argv, &i, "--jobs", &value)) != 0) {
            char *end;
            long j = m > 0 ? strtol(value, &end, 10) : 0;
            if (m < 0 || *value == '\0' || *end != '\0' || j < 1 || j > 256) {
                cli_message("sweep: --jobs takes a number of processes 1..256");
                rc = CLI_EXIT_USAGE;
            } else
                sw.jobs = (size_t)j;
        } else if ((m = cli_option(argc, argv, &i, "--wall-budget", &value)) != 0) {
            if (m < 0 || parse_real(value, &sw.wall_budget) || sw.wall_budget < 0) {
                cli_message("sweep: --wall-budget takes seconds >= 0");
                rc = CLI_EXIT_USAGE;
            } else if (sw.wall_budget > 0) {
                snprintf(sw.budget_set, sizeof sw.budget_set, "run.wall_budget=%s", value);
            }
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
    if (rc == CLI_EXIT_OK && sw.n_axes == 0) {
        cli_message("sweep: needs at least one --grid path=values\n%s", usage);
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK)
        rc = cli_scene_args_finish(&args, "sweep");
    if (rc == CLI_EXIT_OK && args.src.path && strcmp(args.src.path, "-") == 0) {
        cli_message("sweep: the scene must be a file or --defaults (it is read twice)");
        rc = CLI_EXIT_USAGE;
    }
    sw.n_points = 1;
    for (size_t a = 0; a < sw.n_axes && rc == CLI_EXIT_OK; ++a) {
        if (sw.n_points * sw.axes[a].n > SWEEP_MAX_POINTS) {
            cli_message("sweep: more than %d points", SWEEP_MAX_POINTS);
            rc = CLI_EXIT_USAGE;
        }
        sw.n_points *= sw.axes[a].n;
    }
    if (rc == CLI_EXIT_OK)
        rc = load_base(&args.src, &sw.base);
    if (rc == CLI_EXIT_OK) {
        size_t n = strlen(sw.dir) + sizeof "/points";
        sw.points = calloc(sw.n_points, sizeof *sw.points);
        sw.points_dir = malloc(n);
        if (!sw.points || !sw.points_dir) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
        } else {
            snprintf(sw.points_dir, n, "%s/points", sw.dir);
        }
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
