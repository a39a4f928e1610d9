/*
 * slurm.c — Slurm's commands run from C (contract in slurm.h).
 *
 * DESIGN. A command runs in a forked child with stdout and stderr on two pipes; the parent polls
 * both (so neither can fill up and block the child) until both close, then reaps the child. A
 * deadline kills it (SIGKILL) so that a controller that does not answer cannot hang the caller.
 * Output is parsed the way Slurm documents it for scripts: `sbatch --parsable` prints
 * "jobid[;cluster]", `scontrol show job -o` one line of Key=Value pairs per job or task,
 * `scontrol show config` lines "Key = Value".
 */
#define _POSIX_C_SOURCE 200809L

#include "slurm.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static const char *const state_names[] = {
#define SLURM_X_NAME(name, text) text,
    SLURM_STATE_TABLE(SLURM_X_NAME)
#undef SLURM_X_NAME
};

const char *slurm_state_name(slurm_state s)
{
    return (unsigned)s < SLURM_STATE_COUNT ? state_names[s] : "OTHER";
}

slurm_state slurm_state_parse(const char *text)
{
    size_t n = strcspn(text, " +\t\n");
    for (int s = 0; s < SLURM_STATE_COUNT; ++s)
        if (strlen(state_names[s]) == n && strncmp(state_names[s], text, n) == 0)
            return (slurm_state)s;
    if (n == 2 && strncmp(text, "CG", 2) == 0)
        return SLURM_COMPLETING;
    return SLURM_OTHER;
}

int slurm_state_is_final(slurm_state s)
{
    return s != SLURM_PENDING && s != SLURM_RUNNING && s != SLURM_COMPLETING &&
           s != SLURM_SUSPENDED && s != SLURM_OTHER;
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

int slurm_find(const char *name, char *out, size_t cap, char *err, size_t errcap)
{
    const char *path = getenv("PATH");
    if (strchr(name, '/')) {
        snprintf(out, cap, "%s", name);
        return access(out, X_OK) == 0 ? 0 : (snprintf(err, errcap, "%s: not executable", name), -1);
    }
    for (const char *p = path ? path : ""; *p;) {
        size_t n = strcspn(p, ":");
        if (n > 0 && (size_t)snprintf(out, cap, "%.*s/%s", (int)n, p, name) < cap) {
            struct stat sb;
            if (stat(out, &sb) == 0 && S_ISREG(sb.st_mode) && access(out, X_OK) == 0)
                return 0;
        }
        p += n;
        if (*p == ':')
            ++p;
    }
    snprintf(err, errcap, "%s not found on PATH: is Slurm installed here (or this a login node)?",
             name);
    return -1;
}

/* Append buf[0..n) to the growing string *s (length *len). -1 when out of memory. */
static int append(char **s, size_t *len, const char *buf, size_t n)
{
    char *t = realloc(*s, *len + n + 1);
    if (!t)
        return -1;
    memcpy(t + *len, buf, n);
    *len += n;
    t[*len] = '\0';
    *s = t;
    return 0;
}

static double mono_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The first non-empty line of text into err, after "what: ". */
static void first_line(char *err, size_t errcap, const char *what, const char *text)
{
    while (text && (*text == '\n' || *text == ' '))
        ++text;
    if (!text || !*text) {
        snprintf(err, errcap, "%s", what);
        return;
    }
    snprintf(err, errcap, "%s: %.*s", what, (int)strcspn(text, "\n"), text);
}

int slurm_command(char *const argv[], char **out, char *err, size_t errcap)
{
    int po[2] = {-1, -1}, pe[2] = {-1, -1};
    char *so = NULL, *se = NULL;
    size_t lo = 0, le = 0;
    int rc = -1, ws = 0, killed = 0;
    const char *name = base_name(argv[0]);
    if (out)
        *out = NULL;
    if (pipe(po) != 0 || pipe(pe) != 0) {
        snprintf(err, errcap, "%s: pipe: %s", name, strerror(errno));
        goto done;
    }
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0) {
        snprintf(err, errcap, "%s: fork: %s", name, strerror(errno));
        goto done;
    }
    if (pid == 0) {
        dup2(po[1], STDOUT_FILENO);
        dup2(pe[1], STDERR_FILENO);
        close(po[0]);
        close(po[1]);
        close(pe[0]);
        close(pe[1]);
        int devnull = open("/dev/null", O_RDONLY);
        if (devnull >= 0)
            dup2(devnull, STDIN_FILENO);
        execv(argv[0], argv);
        static const char msg[] = "cannot run the command\n"; /* async-signal-safe only */
        ssize_t w = write(STDERR_FILENO, msg, sizeof msg - 1);
        (void)w;
        _exit(127);
    }
    close(po[1]);
    close(pe[1]);
    po[1] = pe[1] = -1;
    double deadline = mono_now() + SLURM_CMD_TIMEOUT_S;
    struct pollfd fds[2] = {{.fd = po[0], .events = POLLIN}, {.fd = pe[0], .events = POLLIN}};
    int open_fds = 2, oom = 0;
    while (open_fds > 0) {
        double left = deadline - mono_now();
        if (left <= 0) {
            kill(pid, SIGKILL);
            killed = 1;
            break;
        }
        int r = poll(fds, 2, (int)(left * 1e3) + 1);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            break;
        for (int k = 0; k < 2; ++k) {
            if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR)))
                continue;
            char buf[4096];
            ssize_t n = read(fds[k].fd, buf, sizeof buf);
            if (n < 0 && errno == EINTR)
                continue;
            if (n <= 0) {
                fds[k].fd = -1;
                --open_fds;
                continue;
            }
            oom |= k == 0 ? append(&so, &lo, buf, (size_t)n) : append(&se, &le, buf, (size_t)n);
        }
    }
    while (waitpid(pid, &ws, 0) < 0 && errno == EINTR)
        ;
    if (killed) {
        snprintf(err, errcap, "%s did not answer within %.0f s (is slurmctld reachable?)", name,
                 SLURM_CMD_TIMEOUT_S);
    } else if (oom) {
        snprintf(err, errcap, "%s: out of memory reading its output", name);
    } else if (WIFEXITED(ws) && WEXITSTATUS(ws) == 0) {
        rc = 0;
    } else {
        char what[96];
        if (WIFEXITED(ws))
            snprintf(what, sizeof what, "%s failed (exit %d)", name, WEXITSTATUS(ws));
        else
            snprintf(what, sizeof what, "%s killed by signal %d", name, WTERMSIG(ws));
        first_line(err, errcap, what, se);
    }
done:
    for (int k = 0; k < 2; ++k) {
        if (po[k] >= 0)
            close(po[k]);
        if (pe[k] >= 0)
            close(pe[k]);
    }
    free(se);
    if (out && rc == 0 && !so)
        so = calloc(1, 1);
    if (out && rc == 0)
        *out = so;
    else
        free(so);
    if (out && rc == 0 && !*out) {
        snprintf(err, errcap, "%s: out of memory", name);
        rc = -1;
    }
    return rc;
}

int slurm_max_array_size(const char *scontrol, size_t *max_array, char *err, size_t errcap)
{
    char *argv[] = {(char *)scontrol, "show", "config", NULL};
    char *text = NULL;
    if (slurm_command(argv, &text, err, errcap) != 0)
        return -1;
    int rc = -1;
    for (const char *line = text; line && *line;) {
        size_t n = strcspn(line, "\n");
        if (strncmp(line, "MaxArraySize", 12) == 0) {
            const char *eq = memchr(line, '=', n);
            char *end;
            long v = eq ? strtol(eq + 1, &end, 10) : 0;
            if (eq && v > 0) {
                *max_array = (size_t)v;
                rc = 0;
            }
            break;
        }
        line += n + (line[n] == '\n');
    }
    if (rc != 0)
        snprintf(err, errcap, "scontrol show config: no MaxArraySize in its output");
    free(text);
    return rc;
}

int slurm_submit(const slurm_submit_opts *o, char jobid[SLURM_JOBID_MAX], char *err, size_t errcap)
{
    char array[64], dep[4096], part[256], tlim[96], name[160], output[4200];
    char *argv[16];
    size_t a = 0;
    argv[a++] = (char *)o->sbatch;
    argv[a++] = "--parsable";
    if (o->array_n > 0) {
        if (o->throttle > 0)
            snprintf(array, sizeof array, "--array=0-%zu%%%zu", o->array_n - 1, o->throttle);
        else
            snprintf(array, sizeof array, "--array=0-%zu", o->array_n - 1);
        argv[a++] = array;
    }
    if (o->dependency) {
        if ((size_t)snprintf(dep, sizeof dep, "--dependency=%s", o->dependency) >= sizeof dep) {
            snprintf(err, errcap, "sbatch: dependency list too long");
            return -1;
        }
        argv[a++] = dep;
    }
    if (o->partition) {
        snprintf(part, sizeof part, "--partition=%s", o->partition);
        argv[a++] = part;
    }
    if (o->time_limit) {
        snprintf(tlim, sizeof tlim, "--time=%s", o->time_limit);
        argv[a++] = tlim;
    }
    if (o->job_name) {
        snprintf(name, sizeof name, "--job-name=%s", o->job_name);
        argv[a++] = name;
    }
    if (o->output) {
        snprintf(output, sizeof output, "--output=%s", o->output);
        argv[a++] = output;
    }
    argv[a++] = (char *)o->script;
    if (o->script_arg)
        argv[a++] = (char *)o->script_arg;
    argv[a] = NULL;
    char *text = NULL;
    if (slurm_command(argv, &text, err, errcap) != 0)
        return -1;
    size_t n = strcspn(text, ";\n ");
    int ok = n > 0 && n < SLURM_JOBID_MAX && strspn(text, "0123456789") == n;
    if (ok) {
        memcpy(jobid, text, n);
        jobid[n] = '\0';
    } else {
        first_line(err, errcap, "sbatch: no job id in its answer", text);
    }
    free(text);
    return ok ? 0 : -1;
}

int slurm_cancel(const char *scancel, const char *const *jobids, size_t n, char *err,
                 size_t errcap)
{
    char **argv = calloc(n + 2, sizeof *argv);
    if (!argv) {
        snprintf(err, errcap, "scancel: out of memory");
        return -1;
    }
    argv[0] = (char *)scancel;
    for (size_t i = 0; i < n; ++i)
        argv[i + 1] = (char *)jobids[i];
    int rc = slurm_command(argv, NULL, err, errcap);
    free(argv);
    return rc;
}

/* Value of "Key=" in one `scontrol -o` line (up to the next space) into out; 0 or -1. */
static int field(const char *line, size_t len, const char *key, char *out, size_t cap)
{
    size_t k = strlen(key);
    for (size_t i = 0; i + k < len; ++i) {
        if ((i == 0 || line[i - 1] == ' ') && strncmp(line + i, key, k) == 0 &&
            line[i + k] == '=') {
            const char *v = line + i + k + 1;
            size_t n = 0;
            while (v + n < line + len && v[n] != ' ')
                ++n;
            snprintf(out, cap, "%.*s", (int)n, v);
            return 0;
        }
    }
    return -1;
}

int slurm_job_query(const char *scontrol, const char *job, slurm_job_fn fn, void *user, size_t *n,
                    char *err, size_t errcap)
{
    char *argv[] = {(char *)scontrol, "show", "job", "-o", (char *)job, NULL};
    char *text = NULL;
    *n = 0;
    if (slurm_command(argv, &text, err, errcap) != 0) {
        /* A job that has left slurmctld's memory (MinJobAge) is not an error here. */
        if (strstr(err, "Invalid job id"))
            return 0;
        return -1;
    }
    for (const char *line = text; *line;) {
        size_t len = strcspn(line, "\n");
        char v[128];
        slurm_job_info info = {.array_task = -1, .exit_code = -1, .exit_signal = -1};
        if (field(line, len, "JobId", info.job_id, sizeof info.job_id) == 0) {
            if (field(line, len, "ArrayTaskId", v, sizeof v) == 0 && v[0] &&
                strspn(v, "0123456789") == strlen(v))
                info.array_task = strtol(v, NULL, 10);
            info.state = field(line, len, "JobState", v, sizeof v) == 0 ? slurm_state_parse(v)
                                                                        : SLURM_OTHER;
            if (field(line, len, "Reason", v, sizeof v) == 0 && strcmp(v, "None") != 0)
                snprintf(info.reason, sizeof info.reason, "%s", v);
            if (field(line, len, "ExitCode", v, sizeof v) == 0 && strchr(v, ':')) {
                info.exit_code = (int)strtol(v, NULL, 10);
                info.exit_signal = (int)strtol(strchr(v, ':') + 1, NULL, 10);
            }
            fn(user, &info);
            ++*n;
        }
        line += len + (line[len] == '\n');
    }
    free(text);
    return 0;
}

int slurm_acct_query(const char *sacct, const char *job, slurm_job_fn fn, void *user, size_t *n,
                     char *err, size_t errcap)
{
    char *argv[] = {(char *)sacct, "-n", "-P", "-X", "-j", (char *)job,
                    "-o", "JobID,State,ExitCode", NULL};
    char *text = NULL;
    *n = 0;
    if (slurm_command(argv, &text, err, errcap) != 0)
        return -1;
    for (const char *line = text; *line;) {
        size_t len = strcspn(line, "\n");
        char id[SLURM_JOBID_MAX], state[64];
        int code = -1, sig = -1;
        slurm_job_info info = {.array_task = -1, .exit_code = -1, .exit_signal = -1};
        /* JobID|State|ExitCode: "1234_5|CANCELLED by 0|0:15"; pending ranges "1234_[6-9]". */
        if (len < 256 && sscanf(line, "%31[^|]|%63[^|]|%d:%d", id, state, &code, &sig) >= 2) {
            char *us = strchr(id, '_');
            if (us && us[1] && strspn(us + 1, "0123456789") == strlen(us + 1))
                info.array_task = strtol(us + 1, NULL, 10);
            snprintf(info.job_id, sizeof info.job_id, "%s", id);
            info.state = slurm_state_parse(state);
            info.exit_code = code;
            info.exit_signal = sig;
            fn(user, &info);
            ++*n;
        }
        line += len + (line[len] == '\n');
    }
    free(text);
    return 0;
}

int slurm_job_by_name(const char *squeue, const char *name, char id[SLURM_JOBID_MAX], char *err,
                      size_t errcap)
{
    char *argv[] = {(char *)squeue, "-h", "-t", "all", "-n", (char *)name, "-o", "%F", NULL};
    char *text = NULL;
    if (slurm_command(argv, &text, err, errcap) != 0)
        return -1;
    size_t k = strspn(text, " \n");
    size_t m = strspn(text + k, "0123456789");
    int rc = m > 0 && m < SLURM_JOBID_MAX ? 0 : 1;
    if (rc == 0) {
        memcpy(id, text + k, m);
        id[m] = '\0';
    }
    free(text);
    return rc;
}
