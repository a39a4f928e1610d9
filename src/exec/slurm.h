/*
 * slurm.h — the Slurm client side of the exec layer (docs/architecture.md, "Layers"): find the
 * Slurm commands, ask the cluster for its limits, submit batch scripts and job arrays, cancel them
 * and read their states. Everything goes through Slurm's own commands (sbatch, scontrol, squeue,
 * scancel) found on PATH, with SLURM_CONF and the rest of the environment as the caller's, so
 * it works against any cluster the user's shell can reach; nothing links against libslurm.
 *
 * Behaviour
 *   - Each call runs one command (fork + execv, no shell: arguments are passed as they are),
 *     captures its stdout and stderr, and kills it after SLURM_CMD_TIMEOUT_S seconds: an
 *     unreachable controller is an error, never a hang.
 *   - Errors: every function returns 0 or -1 and, on -1, writes one line into err (cap bytes):
 *     which command failed and the first line Slurm wrote ("sbatch: error: Batch job submission
 *     failed: Unable to contact slurm controller (connect failure)").
 *   - States: slurm_state_parse maps Slurm's job state names (COMPLETED, TIMEOUT, NODE_FAIL,
 *     CANCELLED, FAILED, OUT_OF_MEMORY, PREEMPTED, BOOT_FAIL, DEADLINE, and the active ones) to
 *     slurm_state; slurm_state_name gives the name back.
 * Single-threaded use per call; no global state. Not async-signal-safe.
 */
#ifndef ARCHSIM_SLURM_H
#define ARCHSIM_SLURM_H

#include <stddef.h>

#define SLURM_CMD_TIMEOUT_S 60.0 /* a Slurm command that has not answered by then is killed */
#define SLURM_JOBID_MAX 32

/* Slurm job (or array task) states, as Slurm names them. */
#define SLURM_STATE_TABLE(X)                                                                      \
    X(SLURM_PENDING, "PENDING")                                                                   \
    X(SLURM_RUNNING, "RUNNING")                                                                   \
    X(SLURM_COMPLETING, "COMPLETING")                                                             \
    X(SLURM_COMPLETED, "COMPLETED")                                                               \
    X(SLURM_FAILED, "FAILED")                                                                     \
    X(SLURM_TIMEOUT, "TIMEOUT")                                                                   \
    X(SLURM_CANCELLED, "CANCELLED")                                                               \
    X(SLURM_NODE_FAIL, "NODE_FAIL")                                                               \
    X(SLURM_OUT_OF_MEMORY, "OUT_OF_MEMORY")                                                       \
    X(SLURM_PREEMPTED, "PREEMPTED")                                                               \
    X(SLURM_BOOT_FAIL, "BOOT_FAIL")                                                               \
    X(SLURM_DEADLINE, "DEADLINE")                                                                 \
    X(SLURM_SUSPENDED, "SUSPENDED")                                                               \
    X(SLURM_OTHER, "OTHER")

typedef enum {
#define SLURM_X_ENUM(name, text) name,
    SLURM_STATE_TABLE(SLURM_X_ENUM)
#undef SLURM_X_ENUM
        SLURM_STATE_COUNT
} slurm_state;

const char *slurm_state_name(slurm_state s);
/* "CANCELLED by 0" and "CANCELLED+" parse as CANCELLED; an unknown name is SLURM_OTHER. */
slurm_state slurm_state_parse(const char *text);
/* 1 for a state the job can no longer leave (COMPLETED, FAILED, TIMEOUT, ...). */
int slurm_state_is_final(slurm_state s);

/* Absolute path of command name on PATH into out (cap bytes): 0, or -1 (err says so). */
int slurm_find(const char *name, char *out, size_t cap, char *err, size_t errcap);

/* Run argv (argv[0] a path, NULL-terminated). *out gets stdout (malloc'ed, NUL-terminated; the
 * caller frees; may be NULL on failure). Returns 0 when the command exited 0; -1 otherwise, err
 * naming argv[0]'s base name and Slurm's first line of stderr. */
int slurm_command(char *const argv[], char **out, char *err, size_t errcap);

/* The cluster's MaxArraySize from `scontrol show config` (array task ids must be below it):
 * this also proves the controller answers. 0 or -1 (err: not reachable, or not in the output). */
int slurm_max_array_size(const char *scontrol, size_t *max_array, char *err, size_t errcap);

/* One sbatch submission. Fields NULL or 0 are not passed. */
typedef struct {
    const char *sbatch;     /* path of sbatch */
    const char *script;     /* batch script path */
    const char *script_arg; /* one argument passed to the script, or NULL */
    size_t array_n;         /* > 0: --array=0-(array_n-1) */
    size_t throttle;        /* > 0 with array_n: "%throttle" */
    const char *dependency; /* --dependency=..., e.g. "afterany:12:13" */
    const char *partition;  /* --partition */
    const char *time_limit; /* --time */
    const char *job_name;   /* --job-name */
    const char *output;     /* --output pattern (%A, %a, %j) */
} slurm_submit_opts;

/* Submit; the job id (an array's ArrayJobId) into jobid. 0 or -1. */
int slurm_submit(const slurm_submit_opts *o, char jobid[SLURM_JOBID_MAX], char *err, size_t errcap);

/* scancel of the given job ids (n of them); 0 or -1. */
int slurm_cancel(const char *scancel, const char *const *jobids, size_t n, char *err,
                 size_t errcap);

/* One job or array task as `scontrol show job -o` reports it. */
typedef struct {
    char job_id[SLURM_JOBID_MAX]; /* the task's own JobId */
    long array_task;              /* ArrayTaskId, -1 when not an array task (or still pending
                                     as a range) */
    slurm_state state;
    char reason[64]; /* Reason=..., "" for None */
    int exit_code;   /* ExitCode=N:S → N, -1 unknown */
    int exit_signal; /* → S */
} slurm_job_info;

/* The tasks of job (an array's id or a plain job id) by `scontrol show job -o`: fn once per
 * task. A job Slurm no longer knows (purged after MinJobAge) is *n = 0 and returns 0. Pending
 * array tasks still held as one range ("ArrayTaskId=3-9%2") are reported once with array_task -1
 * and state PENDING. */
typedef void (*slurm_job_fn)(void *user, const slurm_job_info *info);
int slurm_job_query(const char *scontrol, const char *job, slurm_job_fn fn, void *user, size_t *n,
                    char *err, size_t errcap);

/* The same from Slurm's accounting (`sacct -n -P -X -j JOB -o JobID,State,ExitCode`), for a job
 * slurmctld no longer holds: fn once per task or job line (array_task -1 for a pending range);
 * exit_code and exit_signal from ExitCode. -1 when sacct fails (accounting disabled: err says
 * so); a job accounting does not know is *n = 0. */
int slurm_acct_query(const char *sacct, const char *job, slurm_job_fn fn, void *user, size_t *n,
                     char *err, size_t errcap);

/* The job id (an array's ArrayJobId) of a job named name that slurmctld still holds, in any
 * state (`squeue -h -t all -n NAME -o %F`, the first line): 0 found, 1 none, -1 squeue failed. */
int slurm_job_by_name(const char *squeue, const char *name, char id[SLURM_JOBID_MAX], char *err,
                      size_t errcap);

#endif
