/*
 * sweep.h — the grid of `archsim sweep`, shared by the local run (cmd_sweep.c) and the Slurm
 * submission, its array tasks and its merge job (cmd_sweep_slurm.c): one set of points, one way
 * to make a point's scene, one table writer. Internal to src/cli.
 */
#ifndef ARCHSIM_CLI_SWEEP_H
#define ARCHSIM_CLI_SWEEP_H

#include <sys/types.h>

#include "cli.h"

/* ELSEWHERE: another sweep over the same DIR holds the point's claim; looked at again later. */
typedef enum { POINT_PENDING = 0, POINT_RUNNING, POINT_DONE, POINT_ELSEWHERE } point_state;

/* One grid point and its table row. Text cells are "" when unknown, numbers NaN. */
typedef struct {
    point_state state;
    char key[65];       /* "" for a scene that does not decode */
    pid_t pid;
    double started;     /* monotonic seconds at fork */
    int skipped;        /* result found on disk (or in the lab database) */
    campaign_row row;   /* status: also invalid / crashed / killed / io / canceled / missing */
} sweep_point;

/* The Slurm options of `archsim sweep --slurm` (docs/slurm.md). */
typedef struct {
    int on;
    size_t throttle;        /* 0: none */
    const char *partition;  /* NULL: the cluster's default */
    const char *time_limit; /* NULL: the partition's default */
    const char *db;         /* the lab database the merge job folds the shards into */
    int wait;               /* wait for the merge job and exit with its code */
} sweep_slurm_opts;

typedef struct {
    campaign_axis axes[CAMPAIGN_SWEEP_MAX_AXES];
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
    sweep_slurm_opts slurm;
    json_t *plan; /* a Slurm plan read back (owns the axes' path strings), or NULL */
} sweep;

/* Index of point p along axis a (the last axis varies fastest). */
size_t sweep_point_index(const sweep *sw, size_t p, size_t a);
/* Decode the scene of point p into *sc (initialised here; fini'd by the caller on ARCH_OK). */
arch_status sweep_point_scene(const sweep *sw, size_t p, arch_scene *sc, arch_error *err);
/* Point p's key, or its row as `invalid` (state POINT_DONE); the point is reset first. Returns
 * CLI_EXIT_OK or CLI_EXIT_INTERNAL (out of memory, message printed). */
int sweep_point_decode(sweep *sw, size_t p);
/* Rewrite DIR/table.csv from the rows so far (pending points have an empty status). */
int sweep_table_write(const sweep *sw);
/* Releases what sw owns (axes, points, base, plan); sw itself is the caller's. */
void sweep_fini(sweep *sw);

/* `archsim sweep --slurm`: sw parsed, its base loaded and points allocated (cmd_sweep_slurm.c). */
int sweep_slurm_run(sweep *sw);

#endif
