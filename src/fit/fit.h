/*
 * fit.h — fitting a tracked cell against simulated beats (issue 12 item 3; the paper's
 * "Fitting procedure for comparing simulation and experiment" and Fig. 4): `archsim fit` and
 * archsimd's POST /v1/fits are both built on it.
 *
 * What it does
 *   - Reads a tracked cell: either its mean |kappa| profile (CSV `s_um,mean_abs_kappa_per_um`)
 *     or its tracked flagellum shapes (CSV `frame,point,x_um,y_um`, one row per point, frames
 *     in order) from which it computes the profile with a stated smoothing (fit_shapes_profile:
 *     a least-squares line through the tangent angle over a window of arclength). Every refusal
 *     names the line and the column.
 *   - Scores a simulated mean |kappa| profile (arclength in flagellum lengths L, curvature in
 *     1/L) against the tracked one for a flagellum length l: the simulation is scaled to um
 *     (s l, kappa / l), interpolated linearly onto the tracked points, and compared only there
 *     (the distal end the tracking lost is not compared). ssd = sum (|k_sim| - |k_exp|)^2,
 *     rbar = sqrt(ssd) / sqrt(sum |k_sim|^2) (Fig. 4 caption). The length is minimised over
 *     [l_min, l_max] (default the paper's [30, 60] um) by a scan and a golden-section step.
 *   - Ranks candidates and plans refinement runs (fit_plan_neighbours) around the best one.
 *     Searching the result database is fit_search.h (it needs the store).
 *
 * Contract: pure functions of their arguments, no I/O, reentrant; inputs borrowed; records
 * caller-owned with init/fini (fini accepts zeroed records and may be called twice). Errors are
 * ARCH_EINVAL (bad input: err->field names the column, the message starts with the line) or
 * ARCH_ENOMEM.
 */
#ifndef ARCHSIM_FIT_H
#define ARCHSIM_FIT_H

#include <stddef.h>

#include "arch.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FIT_PROFILE_HEADER "s_um,mean_abs_kappa_per_um"
#define FIT_SHAPES_HEADER "frame,point,x_um,y_um"
#define FIT_MIN_POINTS 4        /* a profile or a frame needs at least this many points */
#define FIT_MAX_ROWS 2000000    /* rows of an input CSV (a refusal, not a cut) */
#define FIT_L_MIN_UM 30.0       /* the paper's range of the flagellum length l */
#define FIT_L_MAX_UM 60.0

/* A mean |kappa| profile in um: s_um strictly increasing, >= 0; kappa_per_um >= 0, finite. */
typedef struct {
    size_t n;
    double *s_um;
    double *kappa_per_um;
} fit_profile;

void fit_profile_init(fit_profile *p);
void fit_profile_fini(fit_profile *p);

/* Parse a profile CSV (len bytes): the header FIT_PROFILE_HEADER, then one row per point. Lines
 * end with \n or \r\n; blank lines at the end are allowed. Refused (ARCH_EINVAL, field = column,
 * message "line N: ..."): another header (a simulation's `s_L,mean_abs_kappa_per_L` is named as
 * such: the fit needs um), a ragged row, a cell that is not a finite number, a negative
 * arclength or curvature, an arclength not greater than the previous one, fewer than
 * FIT_MIN_POINTS rows. p is fit_profile_init'ed here (and left empty on failure). */
arch_status fit_profile_parse_csv(const char *text, size_t len, fit_profile *p, arch_error *err);

/* Tracked shapes: frame f has points [start[f], start[f+1]) of x_um, y_um, in order along the
 * flagellum from the head (point 0) towards the tip. */
typedef struct {
    size_t n_frames, n_points;
    size_t *start;   /* [n_frames + 1] */
    long *frame_id;  /* [n_frames] the CSV's frame numbers */
    double *x_um, *y_um;
} fit_shapes;

void fit_shapes_init(fit_shapes *sh);
void fit_shapes_fini(fit_shapes *sh);

/* Parse a shapes CSV: header FIT_SHAPES_HEADER; frame an integer >= 0, non-decreasing; point
 * 0, 1, 2, ... within each frame; x_um, y_um finite; two consecutive points of a frame must
 * not coincide; every frame at least FIT_MIN_POINTS points. Refusals as for the profile. */
arch_status fit_shapes_parse_csv(const char *text, size_t len, fit_shapes *sh, arch_error *err);

/* How curvature is computed from shapes (docs/fit.md "From shapes"). */
typedef struct {
    double window_um; /* full width of the tangent-angle fit window (default 5 um) */
    double ds_um;     /* spacing of the profile's arclength grid (default 1 um) */
    double min_cover; /* a grid point is kept while at least this fraction of the frames reach
                         it (default 0.5) */
} fit_curvature_opts;

void fit_curvature_opts_default(fit_curvature_opts *o);

/* Signed curvature of one tracked curve of n points (x, y in um) at arclengths s[0..m): the
 * tangent angle phi is taken on each chord (at the chord's mid-arclength, unwrapped), and
 * kappa(s) is the slope of the least-squares line through the (s_mid, phi) pairs with
 * |s_mid - s| <= window_um / 2 (NaN when fewer than 3 chords fall in the window). Arclength is
 * the cumulative chord length from point 0. kappa[0..m) is written; ARCH_EINVAL for n < 3 or a
 * zero-length chord. */
arch_status fit_curve_curvature(const double *x, const double *y, size_t n, double window_um,
                                const double *s, size_t m, double *kappa, arch_error *err);

/* Tracked length (cumulative chord length) of a curve. */
double fit_curve_length(const double *x, const double *y, size_t n);

/* The mean |kappa| profile of shapes: on the grid s = 0, ds, 2 ds, ..., the mean over the
 * frames that reach s of |kappa| (fit_curve_curvature), over the run of grid points covered
 * by at least min_cover of the frames: from the first covered point (a window with fewer than
 * 3 chords leaves the first points out) to the last one before a gap. out is fit_profile_init'ed here. ARCH_EINVAL (field
 * "window_um", "ds_um", "min_cover" or "frame") when the options are out of range or fewer
 * than FIT_MIN_POINTS grid points are covered. */
arch_status fit_shapes_profile(const fit_shapes *sh, const fit_curvature_opts *o,
                               fit_profile *out, arch_error *err);

/* Ranking objective. SSD is the paper's (the fit minimises the sum squared difference); RBAR
 * ranks by the reported error measure itself. */
typedef enum { FIT_RANK_SSD = 0, FIT_RANK_RBAR = 1 } fit_rank;

/* Parse "ssd" / "rbar": 0, or -1. */
int fit_rank_parse(const char *name, fit_rank *out);
const char *fit_rank_name(fit_rank r);

typedef struct {
    double l_min_um, l_max_um; /* the length range searched */
    fit_rank rank;
} fit_opts;

void fit_opts_default(fit_opts *o);
/* ARCH_EINVAL naming "l_min_um" / "l_max_um" unless 0 < l_min <= l_max, finite. */
arch_status fit_opts_validate(const fit_opts *o, arch_error *err);

typedef struct {
    double l_um;   /* flagellum length of the best match */
    double ssd;    /* sum over the tracked points of (|k_sim| - |k_exp|)^2, 1/um^2 */
    double rbar;   /* sqrt(ssd) / sqrt(sum k_sim^2) */
    size_t n_used; /* tracked points compared (all of them) */
} fit_score;

/* Score a simulated profile (s_L[0..n) increasing in [0, 1], kappa_per_L >= 0) at length l:
 * 0 and *out, or -1 when the tracked profile is longer than the simulated flagellum at l
 * (s_um beyond s_L[n-1] l) or the simulated profile is all zero there. */
int fit_score_at(const double *s_L, const double *kappa_per_L, size_t n, const fit_profile *exp,
                 double l_um, fit_score *out);

/* The best length in [o->l_min_um, o->l_max_um] by o->rank: a scan at 0.1 um, then a golden
 * section search within one scan step either side of the best scan point. 0 and *out, or -1
 * when no length is feasible (fit_score_at). */
int fit_score_best(const double *s_L, const double *kappa_per_L, size_t n,
                   const fit_profile *exp, const fit_opts *o, fit_score *out);

/* The objective value of a score under rank (ssd or rbar). */
double fit_score_value(const fit_score *s, fit_rank rank);

/* One ranked candidate: a stored result and its best score. */
typedef struct {
    char key[65];
    double S, rho, M, kappa_c; /* dimensionless, from the scene */
    fit_score score;
    double objective;          /* fit_score_value of score under the ranking (set by the sort) */
    int refined;               /* 1 when the fit scheduled this run */
    char family[65];           /* hash of the scene with M and kappa_c cleared: candidates of
                                  one family differ only in (M, kappa_c) */
} fit_candidate;

/* Sort ascending by the objective under rank (ties by key); sets each objective. */
void fit_candidates_sort(fit_candidate *c, size_t n, fit_rank rank);

/* Refinement around candidate c[best] in its family: the eight points (M + i dM, kappa_c + j dk)
 * for i, j in {-1, 0, 1} except (0, 0), where dM and dk are half the distance from the best
 * value to the nearest other value of that axis in the family (the grid's bisection), or
 * default_dM / default_dk when the family has no other value on that axis. No family member
 * can sit at one of these points (it would have made the gap smaller), so all eight are new to
 * the family (the caller still checks the cache by key: another family may hold the scene).
 * Because the points run become family members, the next call around the same best value
 * bisects again: the steps halve round by round (a pattern search). out[0..8) and *n_out;
 * *dM_out, *dk_out (may be NULL) the steps used. */
typedef struct {
    double M, kappa_c;
} fit_point;

void fit_plan_neighbours(const fit_candidate *c, size_t n, size_t best, double default_dM,
                         double default_dk, fit_point out[8], size_t *n_out,
                         double *dM_out, double *dk_out);

#ifdef __cplusplus
}
#endif
#endif /* ARCHSIM_FIT_H */
