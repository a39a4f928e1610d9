/*
 * cusp.h — the cusp surface (paper Fig. 3a/b, docs/cusp.md) as a campaign, a second public
 * header of src/campaign: the branch structure from continuation paths at one value of the
 * other parameter (M) — the kappa_c values with two coexisting beats, the two fold positions,
 * and which sheet (arch_branch) each step is on (campaign_cusp.c) —, and the surface over a
 * list of M (below, "The surface"): which steps to make in which order from which parent, the
 * second pass near the folds, and its tables and picture. `archsim cusp` makes the steps in
 * its own process; a daemon could make them as jobs, continuing each from its parent's stored
 * result, and get the same keys and tables. Pure, no I/O: text goes into a caller's codec_buf.
 *
 * Definitions (docs/cusp.md, "Branches and folds"):
 *   - the step of a direction at kappa is its point of the highest pass there (the finer
 *     second pass supersedes the coarse path where both visited kappa); a path restarted fresh
 *     after a failed step goes on from the restart, so no point says which segment it is on;
 *   - two beats at kappa: the up step and the down step at that kappa both ended ok with a period,
 *     and their periods differ by more than a tolerance relative to the smaller: same_tol
 *     (archsim cusp passes twice the scene's run.period_tol: each periodic run's period is
 *     within its stop rule's tolerance of its limit cycle, so one cycle reached from two sides
 *     agrees to that), or the sum of the two runs' own period_change when that is larger (a
 *     run stopped at t_end, still drifting, is only as sure as its drift);
 *   - at such a kappa the lower sheet is the beat with the smaller vsl per beat;
 *   - a loop is a maximal run of kappa with two beats among the kappa visited both ways (a
 *     kappa between them with one beat ends it); the cusp's loop (the penetrative-activated
 *     fold) is the loop with the largest period ratio (longer over shorter period), the others
 *     are reported (other_lo/other_hi);
 *   - two_lo and two_hi are the cusp's loop's ends; the fold of the up branch lies between
 *     two_hi and the next kappa the up path visited above it; the fold of the down branch
 *     between two_lo and the next kappa the down path visited below it;
 *   - branches, when there is a loop and in the cusp's loop the up beat is the slower one at
 *     each kappa (else reversed, no branch): an up step is lower at kappa <= two_hi and upper
 *     above; a down step upper at kappa >= two_lo and lower below (so both beats of another
 *     loop are on one side). Any other point (a coarse point superseded by the second pass, or
 *     a fresh-start map cell) is on the sheet of the continuation step at its kappa that it
 *     equals (to same_tol), CUSP_BRANCH_OTHER when it equals none of them.
 */
#ifndef ARCHSIM_CUSP_H
#define ARCHSIM_CUSP_H

#include <stddef.h>

#include "arch.h"
#include "campaign.h"
#include "codec.h"
#include "render.h"

typedef enum { CUSP_UP = 0, CUSP_DOWN, CUSP_FRESH } cusp_dir;

/* A point that is not a path's step (a superseded coarse step, a fresh-start cell) whose beat is
 * none of the continuation beats at its kappa; the other values are arch_branch. */
#define CUSP_BRANCH_OTHER 3

typedef struct {
    double kappa;  /* the stepped parameter */
    int dir;       /* cusp_dir */
    int pass;      /* 0 the coarse paths, 1 the finer second pass near the folds: at one
                      kappa and direction the highest pass is the path's step */
    int ok;        /* ended ok (its metrics describe a beat or its absence) */
    double period; /* tau_d; NaN without a complete beat */
    double vsl;    /* vsl per beat (L) */
    double period_change; /* the run's own period drift over its last beats (metrics
                             period_change); NaN unknown, taken as 0 */
    int branch;    /* out: arch_branch or CUSP_BRANCH_OTHER */
} cusp_point;

#define CUSP_MAX_LOOPS 8

typedef struct {
    size_t n_two;          /* kappa values with two beats (all loops) */
    size_t loops;          /* runs of them (see above) */
    double two_lo, two_hi; /* the cusp's loop (NaN when there is none) */
    int reversed;          /* in it the up beat is the faster one somewhere: no branches */
    size_t n_other;        /* the other loops (at most CUSP_MAX_LOOPS kept) */
    double other_lo[CUSP_MAX_LOOPS], other_hi[CUSP_MAX_LOOPS];
    double up_from, up_to;     /* the up branch's fold lies in (up_from, up_to); NaN unknown */
    double down_from, down_to; /* the down branch's fold in (down_to, down_from); NaN unknown */
} cusp_folds;

/* Two beats whose periods a, b differ by more than tol relative to the smaller: 1, else 0 (0
 * also when either is not finite). */
int cusp_distinct(double a, double b, double tol);

/* Analyse the n points of one M (any order) and set each point's branch. */
void cusp_analyse(cusp_point *p, size_t n, double same_tol, cusp_folds *f);

/* The step of a path (values in the order run, n of them) with the largest |log(T[i+1]/T[i])|
 * over consecutive finite periods: returns i (the jump is from step i to i + 1), or n when no
 * two consecutive steps have finite periods. */
size_t cusp_largest_jump(const double *period, size_t n);

/* "lower", "upper", "other" or "unknown". */
const char *cusp_branch_name(int branch);

/* ---------------------------------------------------------------------------------------------
 * The surface (campaign_cusp_plan.c, campaign_cusp_table.c).
 *
 * For each M, in this order: the up path over the kappa_c values (ascending) from a fresh
 * start, the down path over them descending from a fresh start, and with refine H > 0 the
 * second pass: the largest relative period change between consecutive steps of each coarse
 * path (cusp_largest_jump) marks where it jumps; over the union of the two jump intervals
 * (lo, hi) an up path from the up step at lo and a down path from the down step at hi visit
 * lo + H, ..., hi - H, the same kappa_c both ways. A step that does not end ok is recorded; a
 * coarse path then starts afresh at its next kappa_c in a new segment, a fine path stops. A
 * step that cannot be made (not stored, and nothing may run) ends its path: the rest of it is
 * not_run.
 *
 * The caller drives it: cusp_surface_next hands out the next step to make (its M and kappa_c,
 * and the step whose final state it starts from, or none), the caller makes it, fills the
 * step's outcome (cusp_step.step) and says how it ended with cusp_surface_ended, and so on
 * until CUSP_NEXT_DONE (cusp_surface_stop: the rest not_run, nothing more handed out); CUSP_NEXT_M_DONE between two M says one M's steps are all made (a
 * moment to write the tables so far). Then cusp_surface_analyse and the table writers.
 * ------------------------------------------------------------------------------------------- */
#define CUSP_MAX_KAPPA 1024 /* kappa_c values of a coarse path, at most */
#define CUSP_NO_STEP ((size_t)-1)

typedef struct {
    size_t m;        /* index into the surface's M values */
    char kappa[64];  /* kappa_c as the values spelt it */
    double k;        /* its value */
    int dir;         /* cusp_dir */
    int pass;        /* 0 a coarse path (or a fresh-start cell), 1 the second pass */
    size_t order;    /* position in its path; a fresh-start cell: its row of the table - 1 */
    int segment;     /* a coarse path restarted fresh after a failed step goes on in the next */
    int branch;      /* arch_branch or CUSP_BRANCH_OTHER (cusp_surface_analyse) */
    campaign_step step; /* how it ended (the caller's, through cusp_surface_ended); "not_run" */
} cusp_step;

/* How a step the caller was handed ended. */
typedef enum {
    CUSP_STEP_OK = 0,  /* ended ok: the path's next step continues from it */
    CUSP_STEP_FAILED,  /* made (run, found or refused) and not ok: a coarse path restarts fresh
                          at its next kappa_c, a fine path stops */
    CUSP_STEP_MISSING  /* not made (not stored, nothing may run): the rest of its path is not_run */
} cusp_step_end;

typedef enum { CUSP_NEXT_STEP = 0, CUSP_NEXT_M_DONE, CUSP_NEXT_DONE } cusp_next_kind;

typedef struct {
    cusp_next_kind kind;
    size_t m;          /* the M index (CUSP_NEXT_STEP, CUSP_NEXT_M_DONE) */
    size_t step;       /* CUSP_NEXT_STEP: the step to make, s->steps[step] */
    size_t from;       /* the step whose final state it starts from; CUSP_NO_STEP: fresh */
    const char *m_value, *kappa; /* the overrides params.M and params.kappa_c, as text (valid
                                    until the next call) */
} cusp_next;

typedef struct {
    campaign_axis ms, ks; /* the M values and the coarse kappa_c values (taken at init) */
    double *mv;           /* [ms.n] the M values as numbers */
    double refine;        /* H of the second pass; 0: none */
    double same_tol;      /* cusp_analyse's tolerance (archsim cusp: 2 run.period_tol) */
    cusp_step *steps;     /* [n] in the order they were handed out (fresh cells last) */
    size_t n, cap;
    cusp_folds *folds;         /* [ms.n] from cusp_surface_analyse */
    double *fine_lo, *fine_hi; /* [ms.n] the second pass's interval (NaN: none) */
    /* where the plan stands (cusp_surface_next) */
    int stopping;        /* cusp_surface_stop: every step from now on is not_run */
    size_t at_m;
    int phase, dir, pass, have, stuck, segment;
    double lo, hi;       /* the second pass's interval at this M */
    char **vals;         /* the path's kappa_c values */
    size_t n_vals, i;    /* and the next one */
    size_t start, cur;   /* the path's first parent; the step it continues from */
    size_t pending;      /* the step handed out and not yet ended */
    char **down;         /* [ks.n] the coarse values descending (borrowed from ks) */
    campaign_axis fine;  /* the second pass's values at this M */
    char **fine_down;    /* [fine.n] descending */
} cusp_surface;

/* The coarse kappa_c values are usable: at least two, at most CUSP_MAX_KAPPA, increasing.
 * ARCH_OK, or ARCH_EINVAL with err's message saying what is wrong (field "kappa"). */
arch_status cusp_kappa_check(const campaign_axis *ks, arch_error *err);
/* Take the axes ms (params.M values) and ks (the coarse params.kappa_c values, cusp_kappa_check
 * passed): both are the surface's after any return (the caller's zeroed). ARCH_OK or
 * ARCH_ENOMEM. s is cusp_surface_fini-able after any return. */
arch_status cusp_surface_init(cusp_surface *s, campaign_axis *ms, campaign_axis *ks,
                              double refine, double same_tol, arch_error *err);
void cusp_surface_fini(cusp_surface *s); /* accepts a zeroed surface */
/* The next thing to do, into *next (see above). A step handed out must be ended
 * (cusp_surface_ended) before the next call. ARCH_OK; ARCH_ENOMEM; ARCH_EINVAL when the second
 * pass's values cannot be made (err says why; not expected). */
arch_status cusp_surface_next(cusp_surface *s, cusp_next *next, arch_error *err);
/* The step handed out ended so (its step member filled by the caller). */
void cusp_surface_ended(cusp_surface *s, cusp_step_end how);
/* Stopped by request: every step not yet handed out is not_run (the paths and the second pass
 * still list them), so cusp_surface_next hands out no more steps. */
void cusp_surface_stop(cusp_surface *s);

/* Fresh-start cells from a sweep's table (row 0 the header; columns params.M, params.kappa_c,
 * status and period_tau_d needed, stop_reason, beat_class, key, vsl_per_beat_L,
 * wavenumber_per_L, yaw_rad, amplitude_L, beats_simulated and wall_s read when present), the
 * rows at one of the surface's M values. ARCH_OK, ARCH_EINVAL (a needed column missing; err
 * says which are needed), ARCH_ENOMEM. */
arch_status cusp_surface_add_fresh(cusp_surface *s, const render_table *t, arch_error *err);

/* Branches and folds of every M (cusp_analyse over each M's steps): each step's branch, folds.
 * ARCH_OK or ARCH_ENOMEM. */
arch_status cusp_surface_analyse(cusp_surface *s);
/* A malloc'ed copy of the steps in table order (M, then up by kappa_c ascending, down
 * descending, fresh ascending; at one kappa_c and direction the coarse step first), freed by
 * the caller; NULL when out of memory. */
cusp_step *cusp_surface_sorted(const cusp_surface *s);
/* "up", "down", "fresh". */
const char *cusp_dir_name(int dir);
/* cusp.csv: one line per step of sorted (n of them), columns in docs/cli.md "cusp". */
void cusp_table_csv(const cusp_surface *s, const cusp_step *sorted, size_t n, codec_buf *b);
/* folds.csv: one line per M. */
void cusp_folds_csv(const cusp_surface *s, codec_buf *b);
/* cusp.svg (render_cusp_svg): ARCH_OK, ARCH_EINVAL when there is nothing to draw yet, else
 * render's status (err filled). */
arch_status cusp_surface_svg(const cusp_surface *s, const cusp_step *sorted, size_t n,
                             const char *title, codec_buf *b, arch_error *err);
/* The Markdown summary: per M the folds and the coexisting beats, then, when there are
 * fresh-start cells, the sheet each is on. */
void cusp_markdown(const cusp_surface *s, const cusp_step *sorted, size_t n, codec_buf *b);

#endif
