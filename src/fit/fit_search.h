/*
 * fit_search.h — a tracked profile against the result database (the lab's shared cache), the
 * scenes of refinement runs, and the ranking as JSON and CSV. Shared by `archsim fit` and
 * archsimd's /v1/fits; the maths is fit.h.
 *
 * Which rows are candidates: status "ok", this engine's model version (ARCH_MODEL_VERSION:
 * rows of an older engine are other physics), a mean |kappa| profile of at least two finite
 * points, a beat (metrics.beating = 1; an equilibrium's profile is its last shape, not a mean
 * over beats) unless include_no_beat, and a length l in range at which the tracked profile fits
 * on the simulated flagellum. Rows that do not decode are counted, never fatal.
 *
 * Contract: a fit_ranking is caller-owned (init/fini); the store handle is the caller's (one
 * thread). Errors: store_status with store_error, arch_status with arch_error naming the field.
 */
#ifndef ARCHSIM_FIT_SEARCH_H
#define ARCHSIM_FIT_SEARCH_H

#include "codec.h"
#include "fit.h"
#include "store.h"

typedef struct {
    fit_candidate *c; /* [n] ranked after fit_candidates_sort */
    size_t n, cap;
    size_t rows;          /* rows read */
    size_t skipped_model; /* another model version */
    size_t skipped_status;/* status not "ok" */
    size_t skipped_beat;  /* no beat (metrics.beating = 0) */
    size_t skipped_fit;   /* no profile, or no length in range fits it */
    size_t bad_rows;      /* rows that do not decode */
    int include_no_beat;  /* set by the caller before searching */
} fit_ranking;

void fit_ranking_init(fit_ranking *r);
void fit_ranking_fini(fit_ranking *r);

/* Score one stored row (without its waveform) against exp and add it when it is a candidate
 * (rules above). A key already in r is replaced. Returns ARCH_OK (added or counted as skipped)
 * or ARCH_ENOMEM. */
arch_status fit_ranking_add_row(fit_ranking *r, const store_result *row, const fit_profile *exp,
                                const fit_opts *o);

/* Every row of st, a page at a time, through fit_ranking_add_row; then sorted by o->rank. */
store_status fit_search_store(store *st, const fit_profile *exp, const fit_opts *o,
                              fit_ranking *r, store_error *err);

/* The index of key in r, or r->n. */
size_t fit_ranking_find(const fit_ranking *r, const char *key);

/* The scene of a refinement run: the stored scene text of a candidate with params.M and
 * params.kappa_c replaced by p, validated. *canonical (malloc'ed), key and lineage (for the
 * store) on ARCH_OK; ARCH_EINVAL with the field when the point is out of the scene's range
 * (params.M, params.kappa_c) or the scene is a continuation ("initial.parent": its parent is
 * not this point's), ARCH_ENOMEM. */
arch_status fit_refine_scene(const char *scene_text, fit_point p, char **canonical, char key[65],
                             char lineage[72], arch_error *err);

/* ---------------------------------------------------------------------------------------------
 * Refinement rounds, shared by `archsim fit` (runs them in worker processes) and /v1/fits
 * (submits them as jobs): plan the runs around the ranking's best, run them by any means that
 * stores their results under their keys, then collect.
 * ------------------------------------------------------------------------------------------- */
/* Points visited by refinement (run, failed, or not a candidate) in addition to the ranking's
 * candidates: the grid gaps are read from both, so a neighbour that did not beat still counts as
 * a grid point. Caller-owned, zero-initialised; fit_visited_fini frees. */
typedef struct {
    fit_candidate *v;
    size_t n, cap;
} fit_visited;

void fit_visited_fini(fit_visited *vs);

#define FIT_ROUND_MAX 8 /* the neighbours of one round */

typedef struct {
    size_t n;                            /* runs to make */
    fit_point pts[FIT_ROUND_MAX];
    char *scenes[FIT_ROUND_MAX];         /* canonical scene text (owned) */
    char keys[FIT_ROUND_MAX][65];
    char lineages[FIT_ROUND_MAX][72];
    double dM, dk;                       /* the steps of this round */
    size_t cached;                       /* neighbours already stored "ok" (not rerun) */
    size_t out_of_range;                 /* neighbours outside a scene field's range */
    char stopped[400];                   /* non-empty: no round is possible, and why */
} fit_round;

void fit_round_fini(fit_round *rd); /* accepts a zeroed round, may be called twice */

/* Plan the next round around r->c[0] (r sorted, r->n > 0): its neighbours (fit_plan_neighbours
 * over r's candidates and vs, default steps step_M, step_kappa), each made a scene
 * (fit_refine_scene), at most budget of them; a neighbour whose key st holds with status "ok" is
 * counted in cached and not planned. Each planned point is added to vs. rd is zeroed here.
 * ARCH_OK (rd->n may be 0: nothing new; rd->stopped says when refinement cannot go on at all),
 * ARCH_ENOMEM, or ARCH_EINTERNAL when the store fails (err says why). */
arch_status fit_round_plan(store *st, const fit_ranking *r, fit_visited *vs, double step_M,
                           double step_kappa, size_t budget, fit_round *rd, arch_error *err);

/* After the round's runs ended: each stored row is added to r (fit_ranking_add_row) and marked
 * refined, then r is sorted. *n_missing (may be NULL) counts runs with no stored row (the run
 * failed before storing, or was canceled). */
arch_status fit_round_collect(store *st, const fit_round *rd, const fit_profile *exp,
                              const fit_opts *o, fit_ranking *r, size_t *n_missing);

/* The ranking as JSON: {"rank": "ssd", "l_range_um": [lo, hi], "tracked": {"n", "s_max_um"},
 * "searched": {rows, candidates, skipped_*}, "candidates": [{"rank", "key", "S", "rho", "M",
 * "kappa_c", "l_um", "ssd", "rbar", "n_used", "refined"}, ...]} with at most top candidates
 * (0 = all). New reference or NULL (ENOMEM). */
json_t *fit_ranking_to_json(const fit_ranking *r, const fit_profile *exp, const fit_opts *o,
                            size_t top);

/* Draw "profile.svg" or "waveforms.svg" (render.h, the fit pictures) of the ranking's best match
 * (read from st with its samples) against the tracked profile exp and, for waveforms, the
 * tracked frames sh (n_frames 0: none) into out. ARCH_EINVAL for another name or an empty
 * ranking; a stored row that does not decode is ARCH_EINVAL with err naming the field;
 * ARCH_EINTERNAL for a store failure; ARCH_ENOMEM. */
arch_status fit_draw(store *st, const fit_ranking *r, const fit_profile *exp,
                     const fit_shapes *sh, const char *name, codec_buf *out, arch_error *err);

/* The candidates as CSV: FIT_RANKING_CSV_HEADER, one row each, at most top (0 = all). */
#define FIT_RANKING_CSV_HEADER "rank,S,rho,M,kappa_c,l_um,ssd,rbar,n_used,refined,key\n"
arch_status fit_ranking_csv(const fit_ranking *r, size_t top, codec_buf *out);

#endif
