/*
 * cmd_sweep_slurm.c — `archsim sweep --slurm`: the grid of a sweep run as Slurm job arrays, each
 * task writing its own database shard, and a dependent job merging the shards into the lab
 * database and writing the sweep table (docs/slurm.md).
 *
 *   archsim sweep SCENE.json --grid ... --slurm [--slurm-throttle N] [--slurm-partition P]
 *                 [--slurm-time T] [--db LAB.db] [--slurm-wait] [--out DIR]
 *
 * Files: DIR/table.csv (the table, as a local sweep's) and one directory per submission,
 * DIR/slurm/run-<UTC time>-<pid>/ (RUN):
 *   plan.json    the sweep (base scene, axes, wall-budget override, lab database) and the point
 *                of every array task; the tasks and the merge job rebuild the grid from it with
 *                the same functions as a local sweep (sweep.h), so a point's scene and key are
 *                the ones `archsim run --set ...` and `archsim scene --key` give;
 *   task.sh      the array tasks' batch script: `archsim _sweep-task RUN OFFSET` (OFFSET: the
 *                first plan task of that array, one array per MaxArraySize tasks);
 *   merge.sh     the merge job's: `archsim _sweep-collect RUN`;
 *   jobs.txt     "array ID OFFSET COUNT" per array and "merge ID", written as they are
 *                submitted;
 *   shards/I.db  plan task I's database (one result row), written on node-local scratch
 *                ($TMPDIR, else /tmp: SQLite never runs over a network file system) and copied
 *                here whole (a .part file renamed) once closed;
 *   logs/        Slurm's output of every task (ARRAYID_TASK.out) and of the merge job;
 *   collect.json what the merge job did (merged, missing, exit code).
 *
 * DESIGN. Nothing is submitted until Slurm has answered (`scontrol show config`, which also
 * gives MaxArraySize) and every file of the run is written; a failed sbatch cancels the arrays
 * already submitted and removes RUN, so a failure leaves DIR as it was (plus the empty
 * DIR/slurm). With --slurm-throttle N the arrays run one after another (each depends on the one
 * before with afterany) so that at most N tasks run at once over the whole sweep. The merge job
 * depends on every array with afterany: it runs however the tasks ended. A point LAB.db holds
 * (any status but canceled, as a local sweep treats DIR/points) is not submitted again, so
 * running the same command after a failure submits only what is missing.
 */
#define _POSIX_C_SOURCE 200809L

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "exec.h"
#include "slurm.h"
#include "sweep.h"

#ifdef ARCHSIM_HAVE_STORE
#include "slurm_task.h"
#include "store.h"

#define PLAN_FORMAT "archsim-sweep-slurm/1"
#define WAIT_POLL_S 1

/* ---------------------------------------------------------------------------------------------
 * Small helpers.
 * ------------------------------------------------------------------------------------------- */
/* path made absolute against the working directory (malloc'ed; NULL when out of memory). */
static char *absolute(const char *path)
{
    if (path[0] == '/')
        return strdup(path);
    char cwd[PATH_MAX];
    if (!getcwd(cwd, sizeof cwd))
        return NULL;
    size_t n = strlen(cwd) + strlen(path) + 2;
    char *s = malloc(n);
    if (s)
        snprintf(s, n, "%s/%s", cwd, path);
    return s;
}

/* "a" + "/" + "b" (malloc'ed). */
static char *join(const char *a, const char *b)
{
    size_t n = strlen(a) + strlen(b) + 2;
    char *s = malloc(n);
    if (s)
        snprintf(s, n, "%s/%s", a, b);
    return s;
}

/* Write text to path whole (temporary + rename); mode for the file (0755 for a script). */
static int write_text(const char *path, const char *text, mode_t mode)
{
    cli_output out;
    int rc = cli_output_open(&out, path);
    if (rc != CLI_EXIT_OK)
        return rc;
    cli_output_write(&out, text, strlen(text));
    rc = cli_output_commit(&out);
    if (rc == CLI_EXIT_OK && chmod(path, mode) != 0) {
        cli_message("%s: chmod: %s", path, strerror(errno));
        rc = CLI_EXIT_IO;
    }
    return rc;
}

/* text single-quoted for sh. malloc'ed. */
static char *sh_quote(const char *text)
{
    size_t n = 3;
    for (const char *c = text; *c; ++c)
        n += *c == '\'' ? 4 : 1;
    char *s = malloc(n), *o = s;
    if (!s)
        return NULL;
    *o++ = '\'';
    for (const char *c = text; *c; ++c) {
        if (*c == '\'') {
            memcpy(o, "'\\''", 4);
            o += 4;
        } else {
            *o++ = *c;
        }
    }
    *o++ = '\'';
    *o = '\0';
    return s;
}

/* Remove RUN: the files submission wrote, and whatever a canceled task already put into
 * shards/ and logs/ (Slurm opens a task's log when it starts). 0 when RUN is gone. */
static int remove_run(const char *run)
{
    static const char *const files[] = {"plan.json", "task.sh", "merge.sh", "jobs.txt"};
    for (size_t k = 0; k < sizeof files / sizeof files[0]; ++k) {
        char *p = join(run, files[k]);
        if (p)
            unlink(p);
        free(p);
    }
    static const char *const dirs[] = {"shards", "logs"};
    for (size_t k = 0; k < sizeof dirs / sizeof dirs[0]; ++k) {
        char *d = join(run, dirs[k]);
        DIR *dp = d ? opendir(d) : NULL;
        struct dirent *e;
        while (dp && (e = readdir(dp)) != NULL) {
            if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
                continue;
            char *f = join(d, e->d_name);
            if (f)
                unlink(f);
            free(f);
        }
        if (dp)
            closedir(dp);
        if (d)
            rmdir(d);
        free(d);
    }
    return rmdir(run);
}

/* The table row of a key in the lab database: 1 (found, row filled), 0 (no such key), -1 (error,
 * message printed). */
static int row_from_db(store *st, const char *key, campaign_row *row)
{
    store_result r;
    store_error err;
    memset(&r, 0, sizeof r);
    store_status s = store_result_get(st, key, 0, &r, &err);
    if (s == STORE_ENOTFOUND)
        return 0;
    if (s != STORE_OK) {
        cli_message("%s: %s", key, err.message);
        return -1;
    }
    arch_status rc = campaign_row_from_store(&r, row);
    store_result_fini(&r);
    if (rc == ARCH_ENOMEM) {
        cli_message("%s: out of memory", key);
        return -1;
    }
    return 1; /* a row that does not decode is shown "unreadable", as the daemon does */
}

/* Decode every point once: its key, or an `invalid` row. With st (the lab database, may be
 * NULL), a point whose key it holds gets that row and is skipped (done) unless it was canceled. */
static int points_prepare(sweep *sw, store *st)
{
    for (size_t p = 0; p < sw->grid.n_points; ++p) {
        campaign_sweep_point *pt = &sw->grid.points[p];
        if (campaign_sweep_decode(&sw->grid, p) != ARCH_OK) {
            cli_message("out of memory");
            return CLI_EXIT_INTERNAL;
        }
        if (pt->state == CAMPAIGN_POINT_DONE)
            continue;
        if (!st)
            continue;
        int found = row_from_db(st, pt->key, &pt->row);
        if (found < 0)
            return CLI_EXIT_IO;
        if (found && arch_status_named(pt->row.status) != ARCH_ECANCELED) {
            pt->state = CAMPAIGN_POINT_DONE;
            pt->skipped = 1;
        } else {
            campaign_row_init(&pt->row);
        }
    }
    return CLI_EXIT_OK;
}

/* ---------------------------------------------------------------------------------------------
 * The plan: written by the submission, read by every task and by the merge job.
 * ------------------------------------------------------------------------------------------- */
static json_t *plan_build(const sweep *sw, const char *out_abs, const char *db_abs,
                          const size_t *tasks, size_t n_tasks)
{
    json_t *axes = json_array(), *jt = json_array();
    for (size_t a = 0; axes && a < sw->grid.n_axes; ++a) {
        json_t *vals = json_array();
        for (size_t k = 0; vals && k < sw->grid.axes[a].n; ++k)
            json_array_append_new(vals, json_string(sw->grid.axes[a].values[k]));
        json_array_append_new(axes, json_pack("{s:s%,s:o}", "path", sw->grid.axes[a].path,
                                              sw->grid.axes[a].path_len, "values", vals));
    }
    for (size_t i = 0; jt && i < n_tasks; ++i)
        json_array_append_new(jt, json_integer((json_int_t)tasks[i]));
    return json_pack("{s:s,s:s,s:s,s:O,s:s,s:o,s:o}", "format", PLAN_FORMAT, "out", out_abs, "db",
                     db_abs, "base", sw->grid.base, "budget_set", sw->grid.budget_set, "axes", axes, "tasks",
                     jt);
}

/* Rebuild the sweep of RUN/plan.json into sw (zeroed here). Returns CLI_EXIT_OK or an exit code
 * with a message printed. */
static int plan_load(const char *run, sweep *sw)
{
    memset(sw, 0, sizeof *sw);
    char *path = join(run, "plan.json");
    json_error_t jerr;
    json_t *plan = path ? json_load_file(path, 0, &jerr) : NULL;
    if (!plan) {
        cli_message("%s: %s", path ? path : run, path ? jerr.text : "out of memory");
        free(path);
        return CLI_EXIT_IO;
    }
    free(path);
    sw->plan = plan;
    const char *format = json_string_value(json_object_get(plan, "format"));
    json_t *axes = json_object_get(plan, "axes");
    const char *budget = json_string_value(json_object_get(plan, "budget_set"));
    sw->dir = json_string_value(json_object_get(plan, "out"));
    sw->grid.base = json_incref(json_object_get(plan, "base"));
    if (!format || strcmp(format, PLAN_FORMAT) != 0 || !json_is_array(axes) ||
        json_array_size(axes) == 0 || json_array_size(axes) > CAMPAIGN_SWEEP_MAX_AXES || !sw->dir ||
        !json_is_object(sw->grid.base) || !budget || strlen(budget) >= sizeof sw->grid.budget_set ||
        !json_is_array(json_object_get(plan, "tasks")) ||
        !json_string_value(json_object_get(plan, "db"))) {
        cli_message("%s/plan.json: not a plan of archsim sweep --slurm (%s)", run, PLAN_FORMAT);
        return CLI_EXIT_USAGE;
    }
    snprintf(sw->grid.budget_set, sizeof sw->grid.budget_set, "%s", budget);
    sw->grid.n_points = 1;
    for (size_t a = 0; a < json_array_size(axes); ++a) {
        json_t *ax = json_array_get(axes, a), *vals = json_object_get(ax, "values");
        const char *p = json_string_value(json_object_get(ax, "path"));
        size_t n = json_array_size(vals);
        if (!p || n == 0) {
            cli_message("%s/plan.json: axes[%zu] has no path or no values", run, a);
            return CLI_EXIT_USAGE;
        }
        campaign_axis *cx = &sw->grid.axes[sw->grid.n_axes++];
        cx->path = p;
        cx->path_len = strlen(p);
        cx->values = calloc(n, sizeof *cx->values);
        if (!cx->values)
            return CLI_EXIT_INTERNAL;
        for (size_t k = 0; k < n; ++k) {
            const char *v = json_string_value(json_array_get(vals, k));
            if (!v || !(cx->values[cx->n++] = strdup(v))) {
                cli_message("%s/plan.json: axes[%zu].values[%zu] is not text", run, a, k);
                return CLI_EXIT_USAGE;
            }
        }
        sw->grid.n_points *= n;
    }
    size_t n = strlen(sw->dir) + sizeof "/points";
    sw->grid.points = calloc(sw->grid.n_points, sizeof *sw->grid.points);
    sw->points_dir = malloc(n);
    if (!sw->grid.points || !sw->points_dir) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    snprintf(sw->points_dir, n, "%s/points", sw->dir);
    sw->quiet = 1;
    return CLI_EXIT_OK;
}

/* Point of plan task i, or (size_t)-1 when i is not a task of the plan. */
static size_t plan_task_point(const sweep *sw, size_t i)
{
    json_t *v = json_array_get(json_object_get(sw->plan, "tasks"), i);
    json_int_t p = json_is_integer(v) ? json_integer_value(v) : -1;
    return p >= 0 && (size_t)p < sw->grid.n_points ? (size_t)p : (size_t)-1;
}

/* ---------------------------------------------------------------------------------------------
 * Submission.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    char sbatch[PATH_MAX], scontrol[PATH_MAX], scancel[PATH_MAX];
    size_t max_array;
} slurm_tools;

static int tools_find(slurm_tools *t, int need_submit, char *err, size_t cap)
{
    if (need_submit && slurm_find("sbatch", t->sbatch, sizeof t->sbatch, err, cap) != 0)
        return -1;
    if (slurm_find("scontrol", t->scontrol, sizeof t->scontrol, err, cap) != 0)
        return -1;
    if (need_submit && slurm_find("scancel", t->scancel, sizeof t->scancel, err, cap) != 0)
        return -1;
    return 0;
}

/* The batch scripts: the array tasks' and the merge job's. */
static int write_scripts(const char *run, const char *exe)
{
    char *qexe = sh_quote(exe), *qrun = sh_quote(run);
    char *task = join(run, "task.sh"), *merge = join(run, "merge.sh");
    int rc = CLI_EXIT_INTERNAL;
    if (qexe && qrun && task && merge) {
        size_t n = 2 * strlen(qexe) + 2 * strlen(qrun) + 1024;
        char *text = malloc(n);
        if (text) {
            snprintf(text, n,
                     "#!/bin/sh\n"
                     "# One array task of archsim sweep --slurm: plan task $1 + "
                     "SLURM_ARRAY_TASK_ID of\n# %s/plan.json, its result into "
                     "shards/<task>.db. Written by archsim; submitted by it.\n"
                     "exec %s _sweep-task %s \"$1\"\n",
                     run, qexe, qrun);
            rc = write_text(task, text, 0755);
            if (rc == CLI_EXIT_OK) {
                snprintf(text, n,
                         "#!/bin/sh\n"
                         "# The merge job of archsim sweep --slurm: folds %s/shards/*.db into "
                         "the lab\n# database and writes the sweep table. Runs again by hand "
                         "the same way.\n"
                         "exec %s _sweep-collect %s\n",
                         run, qexe, qrun);
                rc = write_text(merge, text, 0755);
            }
            free(text);
        }
    }
    free(qexe);
    free(qrun);
    free(task);
    free(merge);
    return rc;
}

static void note_state(void *user, const slurm_job_info *info)
{
    *(slurm_job_info *)user = *info;
}

/* The exit code the merge job recorded in RUN/collect.json, or -1 when it wrote none. */
static int collect_exit(const char *run)
{
    char *path = join(run, "collect.json");
    json_t *c = path ? json_load_file(path, 0, NULL) : NULL;
    json_t *e = json_object_get(c, "exit");
    int rc = json_is_integer(e) ? (int)json_integer_value(e) : -1;
    json_decref(c);
    free(path);
    return rc;
}

/* Wait for the merge job to end (scontrol, every WAIT_POLL_S); its exit code. */
static int wait_merge(const slurm_tools *t, const char *run, const char *merge_id)
{
    int failures = 0;
    for (;;) {
        char err[512];
        size_t n = 0;
        slurm_job_info info = {.state = SLURM_OTHER};
        if (slurm_job_query(t->scontrol, merge_id, note_state, &info, &n, err, sizeof err) != 0) {
            if (++failures >= 5) {
                cli_message("sweep --slurm-wait: %s; the jobs go on: see %s/jobs.txt", err, run);
                return CLI_EXIT_FAILURE;
            }
        } else if (n == 0 || slurm_state_is_final(info.state)) {
            break;
        } else {
            failures = 0;
        }
        sleep(WAIT_POLL_S);
    }
    int rc = collect_exit(run);
    if (rc < 0) {
        cli_message("sweep --slurm-wait: merge job %s ended without writing %s/collect.json (see "
                    "%s/logs/merge-%s.out); run %s/merge.sh to merge by hand",
                    merge_id, run, run, merge_id, run);
        return CLI_EXIT_FAILURE;
    }
    return rc;
}

/* Submit the arrays and the merge job. On failure every array already submitted is canceled.
 * jobs.txt records each submission. */
static int submit_all(const sweep *sw, const slurm_tools *t, const char *run, size_t n_tasks,
                      char merge_id[SLURM_JOBID_MAX])
{
    size_t chunk = t->max_array < n_tasks ? t->max_array : n_tasks;
    size_t n_arrays = (n_tasks + chunk - 1) / chunk;
    char(*ids)[SLURM_JOBID_MAX] = calloc(n_arrays, sizeof *ids);
    char *dep = malloc(16 + n_arrays * (SLURM_JOBID_MAX + 1));
    char *task = join(run, "task.sh"), *merge = join(run, "merge.sh");
    char *jobs_path = join(run, "jobs.txt");
    char *task_out = join(run, "logs/%A_%a.out"), *merge_out = join(run, "logs/merge-%j.out");
    FILE *jobs = jobs_path ? fopen(jobs_path, "w") : NULL;
    size_t submitted = 0;
    int rc = CLI_EXIT_OK;
    char err[1024];
    if (!ids || !dep || !task || !merge || !task_out || !merge_out || !jobs) {
        cli_message("sweep --slurm: %s", jobs ? "out of memory" : strerror(errno));
        rc = CLI_EXIT_IO;
        goto done;
    }
    for (size_t k = 0; k < n_arrays && rc == CLI_EXIT_OK; ++k) {
        size_t offset = k * chunk, count = n_tasks - offset < chunk ? n_tasks - offset : chunk;
        char off[32], prev[SLURM_JOBID_MAX + 16];
        snprintf(off, sizeof off, "%zu", offset);
        /* Throttled: one array after the other, so that N is the bound over the whole sweep. */
        if (sw->slurm.throttle && k > 0)
            snprintf(prev, sizeof prev, "afterany:%s", ids[k - 1]);
        slurm_submit_opts o = {.sbatch = t->sbatch,
                               .script = task,
                               .script_arg = off,
                               .array_n = count,
                               .throttle = sw->slurm.throttle,
                               .dependency = sw->slurm.throttle && k > 0 ? prev : NULL,
                               .partition = sw->slurm.partition,
                               .time_limit = sw->slurm.time_limit,
                               .job_name = "archsim-sweep",
                               .output = task_out};
        if (slurm_submit(&o, ids[k], err, sizeof err) != 0) {
            cli_message("sweep --slurm: submitting array %zu of %zu: %s", k + 1, n_arrays, err);
            rc = CLI_EXIT_FAILURE;
            break;
        }
        ++submitted;
        fprintf(jobs, "array %s %zu %zu\n", ids[k], offset, count);
        fflush(jobs);
    }
    if (rc == CLI_EXIT_OK) {
        size_t used = (size_t)sprintf(dep, "afterany");
        for (size_t k = 0; k < n_arrays; ++k)
            used += (size_t)sprintf(dep + used, ":%s", ids[k]);
        slurm_submit_opts o = {.sbatch = t->sbatch,
                               .script = merge,
                               .dependency = dep,
                               .partition = sw->slurm.partition,
                               .job_name = "archsim-merge",
                               .output = merge_out};
        if (slurm_submit(&o, merge_id, err, sizeof err) != 0) {
            cli_message("sweep --slurm: submitting the merge job: %s", err);
            rc = CLI_EXIT_FAILURE;
        } else {
            fprintf(jobs, "merge %s\n", merge_id);
        }
    }
    if (fclose(jobs) != 0 && rc == CLI_EXIT_OK) {
        cli_message("%s: %s", jobs_path, strerror(errno));
        rc = CLI_EXIT_IO;
    }
    jobs = NULL;
    if (rc != CLI_EXIT_OK && submitted > 0) {
        const char **list = calloc(submitted, sizeof *list);
        for (size_t k = 0; list && k < submitted; ++k)
            list[k] = ids[k];
        /* An array whose tasks have all ended already is not an error here. */
        if (!list || (slurm_cancel(t->scancel, list, submitted, err, sizeof err) != 0 &&
                      !strstr(err, "already completing or completed")))
            cli_message("sweep --slurm: canceling the %zu array(s) submitted failed (%s): "
                        "scancel them by hand: see %s",
                        submitted, list ? err : "out of memory", jobs_path);
        else
            cli_message("sweep --slurm: canceled the %zu array(s) already submitted", submitted);
        free(list);
    }
done:
    if (jobs)
        fclose(jobs);
    free(ids);
    free(dep);
    free(task);
    free(merge);
    free(jobs_path);
    free(task_out);
    free(merge_out);
    return rc;
}

int sweep_slurm_run(sweep *sw)
{
    slurm_tools t;
    char err[1024], run_name[96], merge_id[SLURM_JOBID_MAX] = "";
    char *out_abs = NULL, *db_abs = NULL, *slurm_dir = NULL, *run = NULL, *sub = NULL;
    size_t *tasks = NULL, n_tasks = 0, invalid = 0, stored = 0;
    store *lab = NULL;
    json_t *plan = NULL;
    int rc = CLI_EXIT_OK;
    const char *db = sw->slurm.db ? sw->slurm.db : CLI_DEFAULT_DB;

    out_abs = absolute(sw->dir);
    db_abs = absolute(db);
    tasks = malloc(sw->grid.n_points * sizeof *tasks);
    if (!out_abs || !db_abs || !tasks) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
        goto done;
    }
    /* The lab database's results decide what is left to run. */
    if (access(db_abs, F_OK) == 0) {
        store_config cfg = {.path = db_abs, .read_only = 1};
        store_error serr;
        if (store_open(&cfg, &lab, &serr) != STORE_OK) {
            cli_message("sweep --slurm: %s: %s", db, serr.message);
            rc = CLI_EXIT_IO;
            goto done;
        }
    }
    if ((rc = points_prepare(sw, lab)) != CLI_EXIT_OK)
        goto done;
    store_close(lab);
    lab = NULL;
    for (size_t p = 0; p < sw->grid.n_points; ++p) {
        if (sw->grid.points[p].state == CAMPAIGN_POINT_PENDING)
            tasks[n_tasks++] = p;
        invalid += sw->grid.points[p].state == CAMPAIGN_POINT_DONE && !sw->grid.points[p].skipped;
        stored += sw->grid.points[p].skipped;
    }
    if (n_tasks == 0) { /* nothing for Slurm to do: the table from the lab database now */
        if ((rc = cli_make_dir(sw->dir)) == CLI_EXIT_OK && (rc = sweep_table_write(sw)) == 0 &&
            !sw->quiet)
            cli_message("sweep: %zu points, %zu stored already in %s, %zu invalid, nothing to "
                        "submit; %s/table.csv written",
                        sw->grid.n_points, stored, db, invalid, sw->dir);
        goto done;
    }
    /* Slurm must answer before anything is written. */
    if (tools_find(&t, 1, err, sizeof err) != 0) {
        cli_message("sweep --slurm: %s; nothing was written or submitted", err);
        rc = CLI_EXIT_FAILURE;
        goto done;
    }
    if (slurm_max_array_size(t.scontrol, &t.max_array, err, sizeof err) != 0) {
        cli_message("sweep --slurm: Slurm is not reachable: %s; nothing was written or submitted",
                    err);
        rc = CLI_EXIT_FAILURE;
        goto done;
    }
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len <= 0) {
        cli_message("sweep --slurm: cannot find this program's path: %s", strerror(errno));
        rc = CLI_EXIT_INTERNAL;
        goto done;
    }
    exe[len] = '\0';
    time_t now = time(NULL);
    struct tm tm;
    gmtime_r(&now, &tm);
    snprintf(run_name, sizeof run_name, "run-%04d%02d%02dT%02d%02d%02dZ-%ld", tm.tm_year + 1900,
             tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, (long)getpid());
    slurm_dir = join(out_abs, "slurm");
    run = slurm_dir ? join(slurm_dir, run_name) : NULL;
    if (!run) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
        goto done;
    }
    if ((rc = cli_make_dir(sw->dir)) != CLI_EXIT_OK || (rc = cli_make_dir(slurm_dir)) != 0 ||
        (rc = cli_make_dir(run)) != CLI_EXIT_OK)
        goto done;
    static const char *const subdirs[] = {"shards", "logs"};
    for (size_t k = 0; k < 2 && rc == CLI_EXIT_OK; ++k) {
        free(sub);
        sub = join(run, subdirs[k]);
        rc = sub ? cli_make_dir(sub) : CLI_EXIT_INTERNAL;
    }
    plan = plan_build(sw, out_abs, db_abs, tasks, n_tasks);
    char *plan_text = plan ? codec_dumps(plan, 1, 0) : NULL;
    char *plan_path = join(run, "plan.json");
    if (rc == CLI_EXIT_OK && (!plan_text || !plan_path))
        rc = CLI_EXIT_INTERNAL;
    if (rc == CLI_EXIT_OK)
        rc = write_text(plan_path, plan_text, 0644);
    free(plan_text);
    free(plan_path);
    if (rc == CLI_EXIT_OK)
        rc = write_scripts(run, exe);
    if (rc == CLI_EXIT_OK)
        rc = submit_all(sw, &t, run, n_tasks, merge_id);
    if (rc != CLI_EXIT_OK) {
        if (remove_run(run) == 0)
            cli_message("sweep --slurm: nothing is running; %s was removed, %s/table.csv and %s "
                        "are as they were. Run the same command again once Slurm answers.",
                        run, sw->dir, db);
        else
            cli_message("sweep --slurm: nothing is running; %s could not be removed entirely "
                        "(%s): delete it; %s/table.csv and %s are as they were. Run the same "
                        "command again once Slurm answers.",
                        run, strerror(errno), sw->dir, db);
        goto done;
    }
    /* The table now: stored rows filled, the submitted points pending. */
    if ((rc = sweep_table_write(sw)) != CLI_EXIT_OK)
        goto done;
    size_t chunk = t.max_array < n_tasks ? t.max_array : n_tasks;
    if (!sw->quiet) {
        char throttle[48] = "";
        if (sw->slurm.throttle)
            snprintf(throttle, sizeof throttle, ", at most %zu at once", sw->slurm.throttle);
        cli_message("sweep: %zu points, %zu stored already in %s, %zu invalid, %zu submitted as "
                    "%zu Slurm array(s) (MaxArraySize %zu%s); merge job %s writes %s and "
                    "%s/table.csv when they end; files in %s",
                    sw->grid.n_points, stored, db, invalid, n_tasks, (n_tasks + chunk - 1) / chunk,
                    t.max_array, throttle, merge_id, db, sw->dir, run);
    }
    printf("%s\n", merge_id);
    if (fflush(stdout) != 0)
        rc = CLI_EXIT_IO;
    if (rc == CLI_EXIT_OK && sw->slurm.wait)
        rc = wait_merge(&t, run, merge_id);
done:
    store_close(lab);
    json_decref(plan);
    free(out_abs);
    free(db_abs);
    free(tasks);
    free(slurm_dir);
    free(run);
    free(sub);
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * One array task: `archsim _sweep-task RUN OFFSET` (task.sh).
 * ------------------------------------------------------------------------------------------- */
/* Run sc into the shard dst (slurm_task.h: progress into the file progress names, if not
 * NULL) and say how it ended. Returns the exit code of `archsim run` for the run's status, or
 * CLI_EXIT_IO / _INTERNAL. */
static int run_into_shard(arch_scene *sc, const char *key, const char *canon, const char *lineage,
                          const char *what, size_t i, const char *dst, const char *progress)
{
    char err[1024];
    arch_status st = ARCH_OK;
    double t_final = 0;
    slurm_task_status rc = slurm_task_run_into_shard(sc, key, canon, lineage, what, i, dst,
                                                     progress, &st, &t_final, err, sizeof err);
    if (rc != SLURM_TASK_OK) {
        cli_message("%s", err);
        return rc == SLURM_TASK_EIO ? CLI_EXIT_IO : CLI_EXIT_INTERNAL;
    }
    cli_message("%s %zu: %s (%s) after %.3g tau_d, shard %s", what, i, arch_status_name(st),
                st == ARCH_ECANCELED ? "SIGTERM: scancel or the time limit" : "ended", t_final,
                dst);
    return cli_exit_code(st);
}

int cli_cmd_sweep_task(int argc, char **argv)
{
    const char *id_text = getenv("SLURM_ARRAY_TASK_ID");
    char *end = NULL;
    long offset = argc == 3 ? strtol(argv[2], &end, 10) : -1;
    long id = id_text ? strtol(id_text, NULL, 10) : -1;
    if (argc != 3 || !end || *end || offset < 0 || id < 0) {
        cli_message("_sweep-task RUN OFFSET: one task of archsim sweep --slurm, run by its batch "
                    "script with SLURM_ARRAY_TASK_ID set");
        return CLI_EXIT_USAGE;
    }
    exec_stop_catch(0);
    const char *run = argv[1];
    size_t i = (size_t)offset + (size_t)id;
    sweep sw;
    arch_scene sc;
    arch_error err;
    char key[65], name[64], label[256], lineage[72];
    int rc = plan_load(run, &sw), have_scene = 0;
    arch_error_clear(&err);
    size_t p = rc == CLI_EXIT_OK ? plan_task_point(&sw, i) : 0;
    if (rc == CLI_EXIT_OK && p == (size_t)-1) {
        cli_message("_sweep-task: task %zu is not in %s/plan.json", i, run);
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK) {
        arch_status st = campaign_sweep_scene(&sw.grid, p, &sc, &err);
        have_scene = st == ARCH_OK;
        if (st == ARCH_OK)
            st = codec_cache_key(&sc, NULL, key);
        if (st == ARCH_OK)
            st = codec_scene_lineage(&sc, lineage);
        if (st != ARCH_OK) {
            cli_print_error(&err);
            rc = CLI_EXIT_USAGE;
        }
    }
    if (rc == CLI_EXIT_OK) {
        campaign_sweep_label(&sw.grid, p, label, sizeof label);
        cli_message("task %zu: point %zu (%s), key %s", i, p, label, key);
        snprintf(name, sizeof name, "shards/%zu.db", i);
        char *dst = join(run, name);
        char *canon = codec_scene_canonical(&sc);
        rc = dst && canon ? run_into_shard(&sc, key, canon, lineage, "task", i, dst, NULL)
                          : CLI_EXIT_INTERNAL;
        free(canon);
        free(dst);
    }
    if (have_scene)
        arch_scene_fini(&sc);
    sweep_fini(&sw);
    return rc;
}

/* One job of archsimd --executor slurm: `archsim _job-task DIR BATCH` (DIR/task.sh). Line
 * SLURM_ARRAY_TASK_ID of BATCH names the job; DIR/jobs/ID.json holds its key, canonical scene,
 * lineage and the daemon's wall-budget cap; the result goes to DIR/jobs/ID.db and the run's
 * progress, every SLURM_TASK_PROGRESS_S, to DIR/jobs/ID.progress (the daemon serves it): the
 * files of the Slurm task protocol (slurm_task.h). */
int cli_cmd_job_task(int argc, char **argv)
{
    const char *id_text = getenv("SLURM_ARRAY_TASK_ID");
    long task = id_text ? strtol(id_text, NULL, 10) : -1;
    if (argc != 3 || task < 0) {
        cli_message("_job-task DIR BATCH: one job of archsimd --executor slurm, run by its batch "
                    "script with SLURM_ARRAY_TASK_ID set");
        return CLI_EXIT_USAGE;
    }
    exec_stop_catch(0);
    long long job = slurm_task_batch_job(argv[2], task);
    if (job <= 0) {
        cli_message("_job-task: %s has no line %ld", argv[2], task + 1);
        return CLI_EXIT_USAGE;
    }
    slurm_task_spec spec;
    char msg[1024], dst[PATH_MAX], progress[PATH_MAX];
    int rc = CLI_EXIT_OK;
    arch_scene sc;
    arch_error err;
    arch_error_clear(&err);
    if (slurm_task_spec_read(argv[1], job, &spec, msg, sizeof msg) != 0) {
        cli_message("%s", msg);
        rc = CLI_EXIT_IO;
    } else if (codec_scene_from_text(spec.scene, strlen(spec.scene), &sc, &err) != ARCH_OK) {
        cli_print_error(&err);
        rc = CLI_EXIT_USAGE;
    } else {
        sc.run.wall_budget = spec.wall_budget; /* the daemon's cap, not in the key */
        cli_message("job %lld: key %s", job, spec.key);
        if (slurm_task_path(argv[1], job, SLURM_TASK_SHARD, dst, sizeof dst) != 0 ||
            slurm_task_path(argv[1], job, SLURM_TASK_PROGRESS, progress, sizeof progress) != 0)
            rc = CLI_EXIT_INTERNAL;
        else
            rc = run_into_shard(&sc, spec.key, spec.scene, spec.lineage, "job", (size_t)job,
                                dst, progress);
        arch_scene_fini(&sc);
    }
    slurm_task_spec_fini(&spec);
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * The merge job: `archsim _sweep-collect RUN` (merge.sh).
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    slurm_state *states; /* [n_tasks], SLURM_OTHER when unknown */
    char (*job_ids)[2 * SLURM_JOBID_MAX]; /* "ARRAY_TASK", as squeue and scancel name it */
    char array_id[SLURM_JOBID_MAX];        /* of the array being read */
    size_t offset, count, n_tasks;
} task_states;

static void note_task(void *user, const slurm_job_info *info)
{
    task_states *ts = user;
    if (info->array_task < 0 || (size_t)info->array_task >= ts->count)
        return;
    size_t i = ts->offset + (size_t)info->array_task;
    if (i < ts->n_tasks) {
        ts->states[i] = info->state;
        snprintf(ts->job_ids[i], sizeof ts->job_ids[i], "%s_%ld", ts->array_id, info->array_task);
    }
}

/* What Slurm says each task of RUN/jobs.txt ended as (best effort: nothing when scontrol is not
 * there or the jobs have left its memory). */
static void read_states(const char *run, task_states *ts)
{
    slurm_tools t;
    char err[512];
    char *path = join(run, "jobs.txt");
    FILE *fp = path ? fopen(path, "r") : NULL;
    free(path);
    if (!fp)
        return;
    if (tools_find(&t, 0, err, sizeof err) != 0) {
        fclose(fp);
        return;
    }
    char line[256];
    while (fgets(line, sizeof line, fp)) {
        size_t n = 0;
        if (sscanf(line, "array %31s %zu %zu", ts->array_id, &ts->offset, &ts->count) != 3)
            continue;
        if (slurm_job_query(t.scontrol, ts->array_id, note_task, ts, &n, err, sizeof err) != 0)
            cli_message("Slurm states of array %s: %s", ts->array_id, err);
    }
    fclose(fp);
}

int cli_cmd_sweep_collect(int argc, char **argv)
{
    if (argc != 2) {
        cli_message("_sweep-collect RUN: the merge job of archsim sweep --slurm (RUN/merge.sh)");
        return CLI_EXIT_USAGE;
    }
    const char *run = argv[1];
    sweep sw;
    store *lab = NULL;
    store_error serr;
    size_t merged = 0, missing = 0, bad = 0, n_tasks = 0;
    task_states ts = {0};
    size_t *task_of = NULL; /* point -> plan task + 1 (0: not a task of this run) */
    int rc = plan_load(run, &sw);
    if (rc != CLI_EXIT_OK)
        goto done;
    n_tasks = json_array_size(json_object_get(sw.plan, "tasks"));
    ts.n_tasks = n_tasks;
    ts.states = calloc(n_tasks ? n_tasks : 1, sizeof *ts.states);
    ts.job_ids = calloc(n_tasks ? n_tasks : 1, sizeof *ts.job_ids);
    task_of = calloc(sw.grid.n_points, sizeof *task_of);
    if (!ts.states || !ts.job_ids || !task_of) {
        rc = CLI_EXIT_INTERNAL;
        goto done;
    }
    for (size_t i = 0; i < n_tasks; ++i) {
        ts.states[i] = SLURM_OTHER;
        size_t p = plan_task_point(&sw, i);
        if (p != (size_t)-1)
            task_of[p] = i + 1;
    }
    const char *db = json_string_value(json_object_get(sw.plan, "db"));
    store_config cfg = {.path = db};
    if (store_open(&cfg, &lab, &serr) != STORE_OK) {
        cli_message("%s: %s", db, serr.message);
        rc = CLI_EXIT_IO;
        goto done;
    }
    char scratch[PATH_MAX], msg[1024];
    slurm_task_scratch_path(scratch, sizeof scratch, "merge", 0);
    /* Every shard, one transaction each: a bad one is named and the others still merge. */
    for (size_t i = 0; i < n_tasks; ++i) {
        char name[64];
        snprintf(name, sizeof name, "shards/%zu.db", i);
        char *shard = join(run, name);
        store_merge_stats ms;
        if (shard && access(shard, F_OK) == 0) {
            /* Opened from a local copy: RUN may be on a network file system. */
            if (slurm_task_copy_file(shard, scratch, msg, sizeof msg) != 0) {
                cli_message("%s", msg);
                ++bad;
            } else if (store_merge(lab, scratch, &ms, &serr) == STORE_OK) {
                ++merged;
            } else {
                cli_message("merge %s: %s", shard, serr.message);
                ++bad;
            }
            slurm_task_scratch_remove(scratch);
        }
        free(shard);
    }
    read_states(run, &ts);
    if ((rc = points_prepare(&sw, NULL)) != CLI_EXIT_OK)
        goto done;
    for (size_t p = 0; p < sw.grid.n_points; ++p) {
        campaign_sweep_point *pt = &sw.grid.points[p];
        if (pt->state == CAMPAIGN_POINT_DONE) /* invalid */
            continue;
        pt->state = CAMPAIGN_POINT_DONE;
        int found = row_from_db(lab, pt->key, &pt->row);
        if (found < 0) {
            rc = CLI_EXIT_IO;
            goto done;
        }
        size_t i = task_of[p];
        if (!i)
            continue; /* stored before this run: the row as the database has it */
        --i;
        const char *sstate = slurm_state_name(ts.states[i]);
        if (!found) {
            ++missing;
            campaign_row_init(&pt->row);
            cli_copy_text(pt->row.status, sizeof pt->row.status, "missing");
            snprintf(pt->row.error, sizeof pt->row.error,
                     "no result: Slurm task %s (plan task %zu) ended %s without a shard; log in "
                     "%s/logs",
                     ts.job_ids[i][0] ? ts.job_ids[i] : "?", i,
                     ts.states[i] == SLURM_OTHER ? "(state unknown)" : sstate, run);
        } else if (ts.states[i] != SLURM_COMPLETED && ts.states[i] != SLURM_OTHER &&
                   ts.states[i] != SLURM_FAILED) {
            /* TIMEOUT, CANCELLED, NODE_FAIL, ...: say so next to the run's own message. */
            size_t used = strlen(pt->row.error);
            snprintf(pt->row.error + used, sizeof pt->row.error - used, "%sSlurm task %s: %s",
                     used ? "; " : "", ts.job_ids[i], sstate);
        }
    }
    rc = sweep_table_write(&sw);
done:
    if (sw.plan) {
        char *path = join(run, "collect.json");
        json_t *c = json_pack("{s:i,s:I,s:I,s:I,s:I}", "exit", rc, "tasks", (json_int_t)n_tasks,
                              "shards_merged", (json_int_t)merged, "shards_bad", (json_int_t)bad,
                              "missing", (json_int_t)missing);
        char *text = c ? codec_dumps(c, 0, 1) : NULL;
        if (!path || !text || write_text(path, text, 0644) != CLI_EXIT_OK)
            rc = rc == CLI_EXIT_OK ? CLI_EXIT_IO : rc;
        free(text);
        json_decref(c);
        free(path);
        cli_message("merge: %zu of %zu shards merged into %s (%zu refused), %zu points without a "
                    "result; %s/table.csv %s",
                    merged, n_tasks, json_string_value(json_object_get(sw.plan, "db")), bad,
                    missing, sw.dir ? sw.dir : "?", rc == CLI_EXIT_OK ? "written" : "NOT written");
    }
    store_close(lab);
    free(ts.states);
    free(ts.job_ids);
    free(task_of);
    sweep_fini(&sw);
    return rc;
}

#else /* built without the store (ARCHSIM_BUILD_SERVER=OFF) */

int sweep_slurm_run(sweep *sw)
{
    (void)sw;
    cli_message("sweep --slurm: this archsim was built without the result store "
                "(ARCHSIM_BUILD_SERVER=OFF)");
    return CLI_EXIT_FAILURE;
}

int cli_cmd_sweep_task(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    return sweep_slurm_run(NULL);
}

int cli_cmd_sweep_collect(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    return sweep_slurm_run(NULL);
}

int cli_cmd_job_task(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    return sweep_slurm_run(NULL);
}

#endif
