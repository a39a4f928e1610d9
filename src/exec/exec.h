/*
 * exec.h — who runs the CLI's jobs (docs/architecture.md, "Layers"): a pool of forked worker
 * processes, one task each, at most `jobs` at a time. `archsim sweep` and `archsim study`
 * both run their points and rungs through it, so they behave alike on failure and signals.
 *
 * Behaviour
 *   - A task runs in a child process (cfg.run, which must end with _exit): a crash or a hang
 *     cannot take the parent with it, and the child's memory and OpenBLAS thread go with it.
 *   - A failed fork is reported for that task (done with fork_errno set) and the pool goes on.
 *   - A worker running longer than kill_after seconds (when > 0) is killed with SIGKILL.
 *   - SIGINT or SIGTERM during exec_pool_run: no new task starts, every running worker gets
 *     SIGTERM (a worker cancels through exec_stop_requested(), which is also true in the child),
 *     the pool waits for them and returns EXEC_CANCELED. The handlers are the pool's only for
 *     the duration of the call (exec_stop_catch / exec_stop_release around it).
 *   - done is called in the parent once per task, in the order tasks end; tick (optional) after
 *     each round in which at least one ended, with the last one.
 * Single-threaded, like the CLI; not reentrant (one pool at a time: the signal flag is global).
 */
#ifndef ARCHSIM_EXEC_H
#define ARCHSIM_EXEC_H

#include <stddef.h>
#include <sys/types.h>

typedef enum { EXEC_OK = 0, EXEC_CANCELED = 1 } exec_status;

typedef struct {
    size_t task;
    int fork_errno;   /* non-zero: no worker was started (errno of fork) */
    int wait_status;  /* waitpid status when a worker ran */
    int hung;         /* killed after kill_after */
    int canceled;     /* a stop was requested while it ran */
    double seconds;   /* wall time of the worker */
} exec_outcome;

typedef struct {
    size_t jobs;       /* workers at once, >= 1 */
    double kill_after; /* seconds before a worker is killed; 0 = never */
    void (*run)(void *user, size_t task);                      /* in the child; never returns */
    void (*started)(void *user, size_t task, pid_t pid);       /* optional, in the parent */
    void (*done)(void *user, const exec_outcome *o);           /* in the parent */
    void (*tick)(void *user, size_t last_task, size_t running); /* optional, in the parent */
    void *user;
} exec_pool_config;

/* Run tasks[0..n) (task numbers passed back to the callbacks). EXEC_OK when every task ended,
 * EXEC_CANCELED after a signal (see above). */
exec_status exec_pool_run(const exec_pool_config *cfg, const size_t *tasks, size_t n);

/* The process's one stop flag, for everything the command line runs (a pool, `archsim run`, a
 * chain, a Slurm task): exec_stop_catch clears it and installs SIGINT and SIGTERM handlers that
 * set it, keeping the ones it found for exec_stop_release (not nested; once: the handlers are
 * reset by their first signal, so a second one is not caught). exec_stop_requested is non-zero
 * once a signal arrived, in the parent and in workers forked after it. */
void exec_stop_catch(int once);
void exec_stop_release(void);
int exec_stop_requested(void);

#endif
