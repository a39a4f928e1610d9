/*
 * slurm_task.h — the Slurm task protocol of the exec layer (docs/slurm.md): the files through
 * which a Slurm task and whoever submitted it talk, and the running of one scene into a
 * one-row database shard. Both sides use it: `archsimd --executor slurm` writes a job's file
 * and reads its shard and progress back (src/server/slurm_exec.c); the task it submits,
 * `archsim _job-task`, reads the job file, runs, and writes the shard and the progress; the
 * array tasks of `archsim sweep --slurm` (`archsim _sweep-task`) and its merge job use the
 * shard writing and the node-local copies. A third public header of src/exec, built with the
 * store (ARCHSIM_BUILD_SERVER).
 *
 * The daemon's job ID in its work directory DIR (--slurm-dir):
 *   DIR/task.sh          the batch script: `exec ARCHSIM _job-task DIR "$1"` ($1 a batch file)
 *   DIR/jobs/ID.json     what to run: {id, key, scene (canonical text), lineage, wall_budget
 *                        (the daemon's cap, not part of the key)}
 *   DIR/jobs/ID.db       its result: one row, written on node-local scratch and copied whole
 *   DIR/jobs/ID.progress its progress object (codec_progress_json), rewritten whole (tmp +
 *                        rename) at most every SLURM_TASK_PROGRESS_S of the run's wall time
 *   a batch file         one job ID per line; line SLURM_ARRAY_TASK_ID names the task's job
 *
 * Errors: functions return 0 (or what they say) and, on failure, write one line into err (cap
 * bytes), as slurm.h does; slurm_task_run_into_shard says which kind of failure it was.
 * Single-threaded use per call; no global state beyond exec's stop flag (exec.h), which cancels
 * a run in progress.
 */
#ifndef ARCHSIM_SLURM_TASK_H
#define ARCHSIM_SLURM_TASK_H

#include <stddef.h>
#include <sys/types.h>
#include <time.h>

#include <jansson.h>

#include "arch.h"
#include "store.h"

#define SLURM_TASK_PROGRESS_S 1.0 /* seconds of a run's wall time between progress writes */

/* The files of job id in dir. */
typedef enum { SLURM_TASK_SPEC = 0, SLURM_TASK_SHARD, SLURM_TASK_PROGRESS } slurm_task_file;

/* "DIR/jobs/ID.json" (.db, .progress) into out: 0, or -1 when it does not fit in cap. */
int slurm_task_path(const char *dir, long long id, slurm_task_file which, char *out, size_t cap);

/* Write text to path whole: path.tmp written, chmod'ed to mode, renamed; 0, or -1 (errno set,
 * nothing left behind). */
int slurm_task_write_file(const char *path, const char *text, mode_t mode);

/* ---------------------------------------------------------------------------------------------
 * The submitter's side (the daemon).
 * ------------------------------------------------------------------------------------------- */
/* DIR/task.sh for the program archsim (absolute; neither it nor dir may hold a single quote):
 * 0, or -1 with err. */
int slurm_task_script_write(const char *dir, const char *archsim, char *err, size_t cap);
/* DIR/jobs/ID.json for a claimed job, after removing an earlier attempt's shard and progress:
 * 0, or -1 with err. */
int slurm_task_spec_write(const char *dir, long long id, const char *key, const char *scene,
                          const char *lineage, double wall_budget, char *err, size_t cap);
/* The result row of job id from DIR/jobs/ID.db, read with its waveform and checked
 * (store_result_check: decoded strictly, key and scene consistent): 1 (row filled, the
 * caller's to store_result_fini), 0 (no shard), -1 (a shard without a valid row for key: err). */
int slurm_task_shard_read(const char *dir, long long id, const char *key, store_result *row,
                          char *err, size_t cap);
/* DIR/jobs/ID.progress when it changed since *mtime (updated): 1 with text (cap bytes) holding
 * a JSON object shorter than cap - 1, else 0 (none, unchanged, or not an object of sane size). */
int slurm_task_progress_read(const char *dir, long long id, struct timespec *mtime, char *text,
                             size_t cap);

/* ---------------------------------------------------------------------------------------------
 * The task's side.
 * ------------------------------------------------------------------------------------------- */
/* The job named by line task (0-based) of the batch file at path: its ID (> 0), or 0. */
long long slurm_task_batch_job(const char *path, long task);

/* A job file read back; the strings point into root. */
typedef struct {
    json_t *root;
    const char *key, *scene, *lineage;
    double wall_budget;
} slurm_task_spec;

/* Read DIR/jobs/ID.json into spec: 0, or -1 with err ("PATH: why"). spec is
 * slurm_task_spec_fini-able after any return. */
int slurm_task_spec_read(const char *dir, long long id, slurm_task_spec *spec, char *err,
                         size_t cap);
void slurm_task_spec_fini(slurm_task_spec *spec);

/* Node-local scratch ($TMPDIR, else /tmp; SQLite never runs over a network file system): the
 * path of a database file for what ("shard", "merge") number i of this process and Slurm job,
 * and the removal of it with its -wal, -shm and -journal. */
void slurm_task_scratch_path(char *out, size_t cap, const char *what, size_t i);
void slurm_task_scratch_remove(const char *path);
/* Copy the closed file src into dst whole: dst.part written, synced, renamed. 0, or -1 with
 * err ("copying SRC to DST: why"). */
int slurm_task_copy_file(const char *src, const char *dst, char *err, size_t cap);

typedef enum {
    SLURM_TASK_OK = 0, /* the run ended (any status) and its shard is at dst */
    SLURM_TASK_EIO,    /* the shard could not be written or copied */
    SLURM_TASK_EINTERNAL /* the result could not be encoded */
} slurm_task_status;

/* Run sc (exec_stop_requested cancels it: SIGTERM from scancel or the time limit; progress
 * into the file at progress, if not NULL), write its row (key, the canonical scene text canon
 * and lineage, as the store keeps them) into a shard on scratch (what, i name it) and copy that
 * to dst. *run_status and *t_final: how the run ended. */
slurm_task_status slurm_task_run_into_shard(arch_scene *sc, const char *key, const char *canon,
                                            const char *lineage, const char *what, size_t i,
                                            const char *dst, const char *progress,
                                            arch_status *run_status, double *t_final, char *err,
                                            size_t cap);

#endif
