/*
 * sweep.h — `archsim sweep` in the command line: the grid and its points are the campaign's
 * (campaign_sweep, campaign.h); this adds where the points live on disk, how many workers run
 * them, the Slurm options, and what the local run (cmd_sweep.c) and the Slurm submission, its
 * array tasks and its merge job (cmd_sweep_slurm.c) share: the table file and the release of a
 * sweep (cli_sweep.c). Internal to src/cli.
 */
#ifndef ARCHSIM_CLI_SWEEP_H
#define ARCHSIM_CLI_SWEEP_H

#include "cli.h"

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
    campaign_sweep grid; /* axes, points, base scene (--set applied), wall-budget override */
    double wall_budget;  /* 0 = none */
    const char *dir;
    char *points_dir;
    size_t jobs;
    int quiet, tty;
    sweep_slurm_opts slurm;
    json_t *plan; /* a Slurm plan read back (owns the axes' path strings), or NULL */
} sweep;

/* Rewrite DIR/table.csv from the rows so far (pending points have an empty status). */
int sweep_table_write(const sweep *sw);
/* Releases what sw owns (the grid, points_dir, plan); sw itself is the caller's. */
void sweep_fini(sweep *sw);

/* `archsim sweep --slurm`: sw parsed, its base loaded and points allocated (cmd_sweep_slurm.c). */
int sweep_slurm_run(sweep *sw);

#endif
