/*
 * cusp.h — the branch structure of the cusp surface (paper Fig. 3a/b) from continuation paths at
 * one value of the other parameter (M): the kappa_c values with two coexisting beats, the two
 * fold positions, and which sheet (arch_branch) each step is on. Used by `archsim cusp`
 * (docs/cusp.md); pure, no I/O.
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

#endif
