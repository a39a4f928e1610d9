/*
 * slurm_task.c — the Slurm task protocol (contract in slurm_task.h): a daemon job's files, the
 * batch line that names a task's job, node-local scratch, and one run into a database shard.
 *
 * DESIGN. The two sides of each file are written next to each other, so the daemon
 * (slurm_exec.c) and the tasks (`archsim _job-task`, `_sweep-task`) cannot drift apart. A shard
 * is written on node-local scratch and copied into place whole (.part, fsync, rename): the
 * reader never opens a half-written database, and SQLite never runs over a network file
 * system. A progress file is replaced whole the same way, so a reader sees the last complete
 * object.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "codec.h"
#include "exec.h"
#include "slurm_task.h"
#include "store_codec.h"

int slurm_task_path(const char *dir, long long id, slurm_task_file which, char *out, size_t cap)
{
    static const char *const ext[] = {"json", "db", "progress"};
    return (size_t)snprintf(out, cap, "%s/jobs/%lld.%s", dir, id, ext[which]) < cap ? 0 : -1;
}

int slurm_task_write_file(const char *path, const char *text, mode_t mode)
{
    char tmp[PATH_MAX + 8];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *fp = fopen(tmp, "w");
    if (!fp)
        return -1;
    int bad = fputs(text, fp) < 0;
    bad |= fclose(fp) != 0;
    if (bad || chmod(tmp, mode) != 0 || rename(tmp, path) != 0) {
        unlink(tmp);
        return -1;
    }
    return 0;
}

/* ---------------------------------------------------------------------------------------------
 * The submitter's side.
 * ------------------------------------------------------------------------------------------- */
int slurm_task_script_write(const char *dir, const char *archsim, char *err, size_t cap)
{
    char task[PATH_MAX + 16], text[2 * PATH_MAX + 256];
    snprintf(task, sizeof task, "%s/task.sh", dir);
    snprintf(text, sizeof text,
             "#!/bin/sh\n# One job of archsimd --executor slurm: line SLURM_ARRAY_TASK_ID of the "
             "batch file $1 names it.\nexec '%s' _job-task '%s' \"$1\"\n",
             archsim, dir);
    if (strchr(archsim, '\'') || strchr(dir, '\'') || slurm_task_write_file(task, text, 0755)) {
        snprintf(err, cap, "cannot write %s", task);
        return -1;
    }
    return 0;
}

int slurm_task_spec_write(const char *dir, long long id, const char *key, const char *scene,
                          const char *lineage, double wall_budget, char *err, size_t cap)
{
    char path[PATH_MAX], shard[PATH_MAX], prog[PATH_MAX];
    json_t *o = json_pack("{s:I,s:s,s:s,s:s,s:f}", "id", (json_int_t)id, "key", key, "scene",
                          scene, "lineage", lineage, "wall_budget", wall_budget);
    char *text = o ? json_dumps(o, JSON_COMPACT) : NULL;
    json_decref(o);
    int rc = -1;
    if (text && slurm_task_path(dir, id, SLURM_TASK_SPEC, path, sizeof path) == 0 &&
        slurm_task_path(dir, id, SLURM_TASK_SHARD, shard, sizeof shard) == 0 &&
        slurm_task_path(dir, id, SLURM_TASK_PROGRESS, prog, sizeof prog) == 0) {
        unlink(shard); /* an earlier attempt's */
        unlink(prog);
        rc = slurm_task_write_file(path, text, 0644);
        if (rc != 0)
            snprintf(err, cap, "%.300s: %s", path, strerror(errno));
    } else {
        snprintf(err, cap, "out of memory");
    }
    free(text);
    return rc;
}

int slurm_task_shard_read(const char *dir, long long id, const char *key, store_result *row,
                          char *err, size_t cap)
{
    char path[PATH_MAX];
    memset(row, 0, sizeof *row);
    if (slurm_task_path(dir, id, SLURM_TASK_SHARD, path, sizeof path) != 0 ||
        access(path, F_OK) != 0)
        return 0;
    store *sh = NULL;
    store_config cfg = {.path = path, .read_only = 1};
    store_error serr;
    int rc = -1;
    if (store_open(&cfg, &sh, &serr) != STORE_OK ||
        store_result_get(sh, key, 1, row, &serr) != STORE_OK) {
        snprintf(err, cap, "shard %.200s: %.250s", path, serr.message);
    } else {
        arch_error aerr;
        arch_error_clear(&aerr);
        if (store_result_check(row, &aerr) != ARCH_OK)
            snprintf(err, cap, "shard %.200s: %.100s: %.200s", path, aerr.field, aerr.message);
        else
            rc = 1;
    }
    store_close(sh);
    if (rc != 1)
        store_result_fini(row);
    return rc;
}

int slurm_task_progress_read(const char *dir, long long id, struct timespec *mtime, char *text,
                             size_t cap)
{
    char path[PATH_MAX];
    struct stat sb;
    if (cap < 2 || slurm_task_path(dir, id, SLURM_TASK_PROGRESS, path, sizeof path) != 0 ||
        stat(path, &sb) != 0 ||
        (sb.st_mtim.tv_sec == mtime->tv_sec && sb.st_mtim.tv_nsec == mtime->tv_nsec))
        return 0;
    *mtime = sb.st_mtim;
    FILE *fp = fopen(path, "r");
    size_t len = fp ? fread(text, 1, cap - 1, fp) : 0;
    if (fp)
        fclose(fp);
    text[len] = '\0';
    json_t *o = len > 0 && len < cap - 1 ? json_loadb(text, len, 0, NULL) : NULL;
    int ok = json_is_object(o);
    json_decref(o);
    return ok;
}

/* ---------------------------------------------------------------------------------------------
 * The task's side.
 * ------------------------------------------------------------------------------------------- */
long long slurm_task_batch_job(const char *path, long task)
{
    FILE *fp = fopen(path, "r");
    char line[64] = "";
    for (long k = 0; fp && k <= task; ++k)
        if (!fgets(line, sizeof line, fp))
            line[0] = '\0';
    if (fp)
        fclose(fp);
    long long job = strtoll(line, NULL, 10);
    return job > 0 ? job : 0;
}

int slurm_task_spec_read(const char *dir, long long id, slurm_task_spec *spec, char *err,
                         size_t cap)
{
    char path[PATH_MAX];
    memset(spec, 0, sizeof *spec);
    if (slurm_task_path(dir, id, SLURM_TASK_SPEC, path, sizeof path) != 0) {
        snprintf(err, cap, "%s/jobs: path too long", dir);
        return -1;
    }
    json_error_t jerr;
    spec->root = json_load_file(path, 0, &jerr);
    spec->key = json_string_value(json_object_get(spec->root, "key"));
    spec->scene = json_string_value(json_object_get(spec->root, "scene"));
    spec->lineage = json_string_value(json_object_get(spec->root, "lineage"));
    json_t *budget = json_object_get(spec->root, "wall_budget");
    if (!spec->key || !spec->scene || !spec->lineage || !json_is_number(budget)) {
        snprintf(err, cap, "%s: %s", path,
                 spec->root ? "not a job of archsimd --executor slurm" : jerr.text);
        return -1;
    }
    spec->wall_budget = json_number_value(budget);
    return 0;
}

void slurm_task_spec_fini(slurm_task_spec *spec)
{
    json_decref(spec->root);
    memset(spec, 0, sizeof *spec);
}

void slurm_task_scratch_path(char *out, size_t cap, const char *what, size_t i)
{
    const char *tmp = getenv("TMPDIR");
    const char *job = getenv("SLURM_JOB_ID");
    snprintf(out, cap, "%s/archsim-%s-%s-%ld-%zu.db", tmp && *tmp ? tmp : "/tmp", what,
             job ? job : "nojob", (long)getpid(), i);
}

void slurm_task_scratch_remove(const char *path)
{
    static const char *const tails[] = {"", "-wal", "-shm", "-journal"};
    for (size_t k = 0; k < sizeof tails / sizeof tails[0]; ++k) {
        char p[PATH_MAX + 16];
        snprintf(p, sizeof p, "%s%s", path, tails[k]);
        unlink(p);
    }
}

int slurm_task_copy_file(const char *src, const char *dst, char *err, size_t cap)
{
    size_t n = strlen(dst) + sizeof ".part";
    char *part = malloc(n);
    int in = open(src, O_RDONLY), out = -1, rc = -1;
    if (!part || in < 0)
        goto done;
    snprintf(part, n, "%s.part", dst);
    out = open(part, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out < 0)
        goto done;
    char buf[65536];
    ssize_t r;
    while ((r = read(in, buf, sizeof buf)) > 0 || (r < 0 && errno == EINTR)) {
        for (ssize_t off = 0; r > 0 && off < r;) {
            ssize_t w = write(out, buf + off, (size_t)(r - off));
            if (w < 0 && errno == EINTR)
                continue;
            if (w <= 0)
                goto done;
            off += w;
        }
    }
    if (r == 0 && fsync(out) == 0 && close(out) == 0) {
        out = -1;
        if (rename(part, dst) == 0)
            rc = 0;
    }
done:
    if (rc != 0)
        snprintf(err, cap, "copying %s to %s: %s", src, dst, strerror(errno ? errno : EIO));
    if (out >= 0)
        close(out);
    if (in >= 0)
        close(in);
    if (rc != 0 && part)
        unlink(part);
    free(part);
    return rc;
}

/* The progress file of a run (NULL path: none), rewritten at most every SLURM_TASK_PROGRESS_S
 * of its wall time. */
typedef struct {
    const char *path;
    double wall_budget; /* reported in the progress object */
    double last;        /* p->wall of the last write, < 0 before the first */
} progress_file;

static void progress_write(progress_file *pf, const arch_progress *p)
{
    char json[448], tmp[PATH_MAX + 8];
    if (codec_progress_json(p, pf->wall_budget, json, sizeof json) == 0 ||
        (size_t)snprintf(tmp, sizeof tmp, "%s.tmp", pf->path) >= sizeof tmp)
        return;
    FILE *fp = fopen(tmp, "w");
    if (!fp)
        return; /* a progress file that cannot be written is not a reason to stop the run */
    int bad = fputs(json, fp) < 0;
    bad |= fclose(fp) != 0;
    if (bad || rename(tmp, pf->path) != 0)
        unlink(tmp);
}

static int run_progress(void *user, const arch_progress *p)
{
    progress_file *pf = user;
    if (pf && pf->path && (pf->last < 0 || p->wall - pf->last >= SLURM_TASK_PROGRESS_S)) {
        pf->last = p->wall;
        progress_write(pf, p);
    }
    return exec_stop_requested() ? 1 : 0; /* SIGTERM: scancel, or the time limit (Slurm first) */
}

static double monotonic_clock(void *user)
{
    (void)user;
    struct timespec ts;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0)
        return 0.0;
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The result row of the run into a fresh database at scratch. */
static slurm_task_status shard_write(const char *scratch, const char *key, const char *canon,
                                     const char *lineage, const arch_scene *sc,
                                     const arch_result *res, char *err, size_t cap)
{
    store_result row;
    store *st = NULL;
    store_error serr;
    slurm_task_status rc = SLURM_TASK_EINTERNAL;
    memset(&row, 0, sizeof row);
    if (store_result_build(key, canon, lineage, sc, res, &row) != ARCH_OK) {
        snprintf(err, cap, "the result could not be encoded");
        goto done;
    }
    slurm_task_scratch_remove(scratch);
    store_config cfg = {.path = scratch};
    if (store_open(&cfg, &st, &serr) != STORE_OK || store_result_put(st, &row, &serr) != STORE_OK) {
        snprintf(err, cap, "%s: %s", scratch, serr.message);
        rc = SLURM_TASK_EIO;
        goto done;
    }
    rc = SLURM_TASK_OK;
done:
    store_close(st); /* checkpoints the WAL: one file left */
    store_result_fini(&row);
    return rc;
}

slurm_task_status slurm_task_run_into_shard(arch_scene *sc, const char *key, const char *canon,
                                            const char *lineage, const char *what, size_t i,
                                            const char *dst, const char *progress,
                                            arch_status *run_status, double *t_final, char *err,
                                            size_t cap)
{
    char scratch[PATH_MAX];
    arch_result res;
    arch_result_init(&res);
    progress_file pf = {.path = progress, .wall_budget = sc->run.wall_budget, .last = -1};
    arch_callbacks cb = {.progress = run_progress,
                         .user = &pf,
                         .progress_interval = 0.5,
                         .clock = monotonic_clock};
    arch_run(sc, &cb, &res);
    slurm_task_scratch_path(scratch, sizeof scratch, what, i);
    slurm_task_status rc = shard_write(scratch, key, canon, lineage, sc, &res, err, cap);
    if (rc == SLURM_TASK_OK && slurm_task_copy_file(scratch, dst, err, cap) != 0)
        rc = SLURM_TASK_EIO;
    slurm_task_scratch_remove(scratch);
    *run_status = res.status;
    *t_final = res.t_final;
    arch_result_fini(&res);
    return rc;
}
