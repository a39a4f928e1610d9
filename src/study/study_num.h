/*
 * study_num.h — the numerical helpers of the accuracy study (src/study/study.c): linear
 * interpolation onto a reference grid, the relative L2 difference of two profiles, the body-frame
 * shape of a sampled run at a given time, and the least-squares order of convergence.
 *
 * Pure functions of their arguments: no I/O, no allocation except where stated, reentrant.
 * Grids are strictly increasing. Every function returns NaN (or -1 for the fit) when its input
 * cannot give an answer, never aborts. tests/unit/test_study_num.c checks each against known
 * answers.
 */
#ifndef ARCHSIM_STUDY_NUM_H
#define ARCHSIM_STUDY_NUM_H

#include <stddef.h>

#include "arch.h"

/* y(xq) by linear interpolation of (x[i], y[i]), i < n (n >= 1, x strictly increasing); constant
 * beyond the ends (the end value). NaN for n == 0. */
double study_interp(const double *x, const double *y, size_t n, double xq);

/* Relative L2 difference over s of a profile f(s) (n points at s) against a reference fr(s)
 * (nr points at sr): f is interpolated linearly onto sr, and
 *   sqrt( int (f - fr)^2 ds ) / sqrt( int fr^2 ds )
 * with both integrals by the trapezoid rule on sr. NaN when nr < 2 or the reference is zero. */
double study_l2_rel(const double *s, const double *f, size_t n, const double *sr, const double *fr,
                    size_t nr);

/* Body-frame shape psi_k(t) = theta_k(t) - theta_1(t), k = 1..Q, of the samples at time t,
 * linearly interpolated between the two samples that bracket t, into psi[Q]. Returns 0, or -1
 * when t lies outside [t_0, t_{n-1}] or there are no samples (psi untouched). */
int study_shape_at(const arch_samples *s, double t, double *psi);

/* Largest |psi(s) - psi_ref(s)| over the reference's segment midpoints s = (k - 1/2)/Q_ref, with
 * psi (Q values at (k - 1/2)/Q) interpolated linearly in s (rad). */
double study_shape_diff(const double *psi, size_t Q, const double *psi_ref, size_t Q_ref);

/* Least-squares line log(err) = log(C) + p log(h) through the n points. Points with h <= 0,
 * err <= 0 or a non-finite value are skipped. Returns the number of points used; *p and *logC
 * are set when that is at least 2 and the h differ (otherwise they are NaN and -1 is returned). */
int study_order_fit(const double *h, const double *err, size_t n, double *p, double *logC);

#endif
