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

/* The ranking as JSON: {"rank": "ssd", "l_range_um": [lo, hi], "tracked": {"n", "s_max_um"},
 * "searched": {rows, candidates, skipped_*}, "candidates": [{"rank", "key", "S", "rho", "M",
 * "kappa_c", "l_um", "ssd", "rbar", "n_used", "refined"}, ...]} with at most top candidates
 * (0 = all). New reference or NULL (ENOMEM). */
json_t *fit_ranking_to_json(const fit_ranking *r, const fit_profile *exp, const fit_opts *o,
                            size_t top);

/* The candidates as CSV: FIT_RANKING_CSV_HEADER, one row each, at most top (0 = all). */
#define FIT_RANKING_CSV_HEADER "rank,S,rho,M,kappa_c,l_um,ssd,rbar,n_used,refined,key\n"
arch_status fit_ranking_csv(const fit_ranking *r, size_t top, codec_buf *out);

#endif
