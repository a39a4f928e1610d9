/*
 * exec.c — the CLI's process pool (contract in exec.h).
 *
 * DESIGN. The parent forks up to `jobs` workers, then polls (waitpid WNOHANG and a short sleep,
 * so that a signal, a hang deadline and new launches are looked at every SWEEP of the loop).
 * The stop flag is set by the signal handler only; the loop turns it into SIGTERM for every
 * running worker once and then waits for them to end.
 */
#define _POSIX_C_SOURCE 200809L

#include "exec.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define EXEC_POLL_NS 50000000L /* 50 ms between looks at the workers */

static volatile sig_atomic_t stop_flag = 0;
static struct sigaction stop_old_int, stop_old_term;

static void on_signal(int sig)
{
    (void)sig;
    stop_flag = 1;
}

void exec_stop_catch(int once)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sa.sa_flags = once ? SA_RESETHAND : 0;
    sigemptyset(&sa.sa_mask);
    stop_flag = 0;
    sigaction(SIGINT, &sa, &stop_old_int);
    sigaction(SIGTERM, &sa, &stop_old_term);
}

void exec_stop_release(void)
{
    sigaction(SIGINT, &stop_old_int, NULL);
    sigaction(SIGTERM, &stop_old_term, NULL);
}

int exec_stop_requested(void)
{
    return stop_flag != 0;
}

static double mono_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
    pid_t pid; /* 0: free */
    size_t task;
    double started;
    int hung, termed;
} slot;

exec_status exec_pool_run(const exec_pool_config *cfg, const size_t *tasks, size_t n)
{
    size_t jobs = cfg->jobs ? cfg->jobs : 1;
    slot *slots = calloc(jobs, sizeof *slots);
    if (!slots) { /* run them one by one in the parent's stead is not an option: report */
        for (size_t k = 0; k < n; ++k) {
            exec_outcome o = {.task = tasks[k], .fork_errno = ENOMEM};
            cfg->done(cfg->user, &o);
        }
        return EXEC_OK;
    }
    exec_stop_catch(0);

    size_t next = 0, running = 0;
    for (;;) {
        while (!stop_flag && running < jobs && next < n) {
            size_t s = 0;
            while (slots[s].pid)
                ++s;
            size_t task = tasks[next++];
            fflush(NULL);
            pid_t pid = fork();
            if (pid == 0)
                cfg->run(cfg->user, task); /* never returns */
            if (pid < 0) {
                exec_outcome o = {.task = task, .fork_errno = errno ? errno : EAGAIN};
                cfg->done(cfg->user, &o);
                continue;
            }
            slots[s] = (slot){.pid = pid, .task = task, .started = mono_now()};
            ++running;
            if (cfg->started)
                cfg->started(cfg->user, task, pid);
        }
        if (running == 0 && (stop_flag || next >= n))
            break;
        int ended = 0;
        size_t last = 0;
        int ws;
        pid_t pid;
        while (running > 0 && (pid = waitpid(-1, &ws, WNOHANG)) > 0) {
            for (size_t s = 0; s < jobs; ++s) {
                if (slots[s].pid != pid)
                    continue;
                exec_outcome o = {.task = slots[s].task,
                                  .wait_status = ws,
                                  .hung = slots[s].hung,
                                  .canceled = stop_flag != 0,
                                  .seconds = mono_now() - slots[s].started};
                slots[s].pid = 0;
                --running;
                cfg->done(cfg->user, &o);
                ended = 1;
                last = o.task;
                break;
            }
        }
        double now = mono_now();
        for (size_t s = 0; s < jobs; ++s) {
            if (!slots[s].pid)
                continue;
            if (stop_flag && !slots[s].termed) {
                kill(slots[s].pid, SIGTERM);
                slots[s].termed = 1;
            } else if (cfg->kill_after > 0 && !slots[s].hung &&
                       now - slots[s].started > cfg->kill_after) {
                kill(slots[s].pid, SIGKILL);
                slots[s].hung = 1;
            }
        }
        if (ended && cfg->tick)
            cfg->tick(cfg->user, last, running);
        struct timespec nap = {0, EXEC_POLL_NS};
        nanosleep(&nap, NULL);
    }
    exec_stop_release();
    free(slots);
    return stop_flag ? EXEC_CANCELED : EXEC_OK;
}
