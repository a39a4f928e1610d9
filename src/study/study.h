/*
 * study.h — the accuracy study (docs/accuracy.md) as a library, shared by `archsim study
 * accuracy` (src/cli/cmd_study.c, forked worker processes) and archsimd's POST /v1/studies
 * (src/server/studies.c, the job queue).
 *
 * What it does
 *   A study specification (study_spec: a scene, ladders of Q, head_nf:head_nq, eps and rtol, a
 *   reference, t_end, a wall budget, the quick set) is turned into a plan (study_create): the
 *   list of distinct runs, each an ordinary scene with its cache key, and the rungs that use
 *   them. The caller runs the runs however it likes, hands each result to its run
 *   (study_run_take_result, or study_run_set_missing with the reason there is none), and
 *   study_analyse computes every rung's errors against its reference and the observed orders.
 *   The writers give the same analysis as the stdout table, accuracy.csv, orders.csv, the
 *   work-precision SVG and a JSON report. A spec also has a canonical text and a SHA-256 key,
 *   so one study is one key.
 *
 *   Every rung is the base scene with one knob changed; the base is the spec's scene with, for
 *   the quick set, Q = 20 and head 2:6, and run.t_end = t_end, run.wall_budget = wall_budget.
 *   The reference is one run with the finest Q, head and rtol together and the scene's eps; the
 *   eps ladder is compared with its own smallest-eps rung (eps changes the regularised problem,
 *   not its discretisation). A run's key is codec_cache_key of its scene with run.wall_budget =
 *   0: a budget does not change a finished result.
 *
 * Ownership: a study_spec owns its scene (study_spec_fini); a study owns its runs' scenes and
 *   the results handed to it (study_destroy). Returned char * are malloc'ed (caller frees),
 *   returned json_t are new references.
 * Threads: no globals; distinct objects may be used from distinct threads at once.
 * Errors: functions return arch_status; JSON decoding fills an arch_error whose field is the
 *   JSON path of the offending member ("ladders.Q[1]", "scene.params.S", "reference.rtol").
 *   Nothing prints, forks, opens files or aborts.
 */
#ifndef ARCHSIM_STUDY_H
#define ARCHSIM_STUDY_H

#include <jansson.h>
#include <stddef.h>

#include "arch.h"

#ifdef __cplusplus
extern "C" {
#endif

#define STUDY_MAX_RUNGS 16 /* per knob */
#define STUDY_MAX_RUNS 80
#define STUDY_N_PHASES 4 /* waveform phases 0, 1/4, 1/2, 3/4 */

typedef enum {
    STUDY_KNOB_Q = 0,
    STUDY_KNOB_HEAD,
    STUDY_KNOB_EPS,
    STUDY_KNOB_RTOL,
    STUDY_KNOB_COUNT
} study_knob;

/* Errors of a rung. STUDY_ERR_WAVE is the largest of the four phases. The first
 * STUDY_ERR_MAIN are tabled, fitted and drawn. */
typedef enum {
    STUDY_ERR_FREQ = 0,
    STUDY_ERR_VSL,
    STUDY_ERR_CURV,
    STUDY_ERR_WAVE,
    STUDY_ERR_WAVE0,
    STUDY_ERR_WAVE1,
    STUDY_ERR_WAVE2,
    STUDY_ERR_WAVE3,
    STUDY_ERR_COUNT
} study_err;
#define STUDY_ERR_MAIN 4

const char *study_knob_name(study_knob k); /* "Q", "head", "eps", "rtol"; "?" out of range */
const char *study_err_name(study_err e);   /* "frequency", ..., "waveform_phase_0.75" */

/* ---------------------------------------------------------------------------------------------
 * The specification.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    arch_scene scene;                                 /* as given (defaults filled); owned */
    double ladder[STUDY_KNOB_COUNT][STUDY_MAX_RUNGS]; /* Q, head_nf, eps, rtol */
    size_t ladder_nq[STUDY_MAX_RUNGS];                /* head_nq of each head rung */
    size_t n_ladder[STUDY_KNOB_COUNT];                /* 0 = the knob is not varied */
    size_t ref_q, ref_nf, ref_nq;                     /* the reference's Q and head */
    double ref_rtol;                                  /* dimensionless; atol = rtol / 100 */
    double t_end;                                     /* run.t_end of every run (tau_d) */
    double wall_budget; /* run.wall_budget of every run (s), 0 = none */
    int quick;          /* the base scene at Q = 20, head 2:6 (the quick set) */
} study_spec;

/* The default ladders (quick == 0: Q 20..120 ref 160, head 2:6..6:16 ref 8:24, eps 0.02..0.005,
 * rtol 1e-3..1e-6 ref 1e-8, t_end 300) or the quick set (Q 20, 40 ref 60, head 2:6 ref 4:10,
 * eps 0.02, 0.01, rtol 1e-3, 1e-4 ref 1e-5, t_end 40, base Q 20 head 2:6); no wall budget; the
 * default scene. sp is caller-owned; call study_spec_fini when done. */
void study_spec_init(study_spec *sp, int quick);
void study_spec_fini(study_spec *sp); /* accepts NULL */

/* Replace the spec's scene by a copy of sc. ARCH_OK or ARCH_ENOMEM. */
arch_status study_spec_set_scene(study_spec *sp, const arch_scene *sc);

/* The base scene every rung starts from (quick values, t_end, wall budget applied) into *base
 * (initialised here; the caller finis it on ARCH_OK). ARCH_OK or ARCH_ENOMEM. */
arch_status study_spec_base(const study_spec *sp, arch_scene *base);

/* Decode a POST /v1/studies body:
 *   {"scene": {...}, "quick": false, "t_end": 300, "wall_budget": 0,
 *    "ladders": {"Q": [20, ...], "head": [{"head_nf": 2, "head_nq": 6}, ...],
 *                "eps": [0.02, ...], "rtol": [1e-3, ...]},
 *    "reference": {"Q": 160, "head_nf": 8, "head_nq": 24, "rtol": 1e-8}}
 * Every member is optional: missing ones take the CLI's defaults (the quick set's when quick is
 * true); an empty ladder leaves that knob alone. Unknown keys, wrong types, more than
 * STUDY_MAX_RUNGS rungs, counts that are not integers in 1..1e6, rtol, eps and t_end that are
 * not finite and > 0, a negative or non-finite wall budget are ARCH_EINVAL with err->field the
 * JSON path; scene errors keep the codec's path under "scene." sp is initialised here; on
 * failure it is left finalised. Whether the runs are valid scenes is study_create's check. */
arch_status study_spec_from_json(const json_t *root, study_spec *sp, arch_error *err);

/* The resolved spec as JSON: {"ladders", "reference", "scene" (the base scene, every default
 * filled), "t_end", "wall_budget"}; decoding it gives a spec with the same canonical text.
 * New reference, or NULL on ENOMEM. */
json_t *study_spec_to_json(const study_spec *sp);

/* Canonical text: study_spec_to_json with keys sorted, compact, shortest round-trip numbers
 * (so quick: true and the same values spelt out are one text). malloc'ed, or NULL on ENOMEM. */
char *study_spec_canonical(const study_spec *sp);

/* The version of the analysis and of its outputs (errors, orders, table, CSV, SVG, JSON
 * report). archsimd stores a study's outputs under its key, so bump this by hand whenever a
 * change to the analysis or to an output's format would change any stored output: every study
 * key changes (like ARCH_MODEL_VERSION for results), and submitting a study again analyses it
 * anew from the cached runs. */
#define STUDY_ANALYSIS_VERSION 1

/* Study key: lower-case hex SHA-256 of "archsim-study/1\n" model_version "\n"
 * STUDY_ANALYSIS_VERSION "\n" canonical text, into out[65]. ARCH_OK or ARCH_ENOMEM. */
arch_status study_spec_key(const study_spec *sp, char out[65]);

/* ---------------------------------------------------------------------------------------------
 * The plan, the outcomes and the analysis.
 * ------------------------------------------------------------------------------------------- */
/* One distinct run (rungs of different ladders share the scene's own values). */
typedef struct {
    arch_scene sc;  /* as run (t_end and wall budget set); owned */
    char key[65];   /* codec_cache_key of sc with run.wall_budget = 0 */
    char label[48]; /* "reference", "eps=0.005", "Q=60", ... */
    /* The outcome, set by study_run_take_result / study_run_set_missing: */
    int loaded;           /* res holds the run's result */
    arch_result res;      /* owned when loaded */
    char status[32];      /* arch status slug of the result, or the reason there is none */
    char stop[32];        /* stop reason slug when loaded */
    double wall_per_beat; /* wall s x period / simulated time; NaN without a beat */
} study_run;

typedef struct {
    study_knob knob;
    double value;    /* Q, head_nf, eps or rtol */
    size_t nq;       /* head_nq (STUDY_KNOB_HEAD) */
    char label[32];  /* "60", "4:10", "0.005", "1e-5" */
    double h;        /* 1/Q, 1/head_nf, eps, rtol */
    size_t run, ref; /* indices into runs */
    int is_ref;      /* the eps ladder's reference rung */
    int fitted;      /* bit e: entered the order fit of metric e */
    double err[STUDY_ERR_COUNT];
    /* The beats compared: both runs over the window that ends with complete beat `window`, the
     * last beat both have (arch_metrics_at_beat), so that stopping after different beats does not
     * enter the error (docs/accuracy.md); 0 when either run has no complete beat. */
    size_t window;
    /* Errors against the finest rung of the same ladder (the two runs differ in this knob
     * only; NaN for that rung itself): what the order fit uses when the ladder has 3 rungs or
     * more (study_order.own). */
    double own_err[STUDY_ERR_MAIN];
    double win_value[2], win_ref_value[2]; /* frequency, vsl_per_beat of the run and of its
                                              reference over that window; NaN without one */
} study_rung;

typedef struct {
    double p, logC;  /* fit over the selected rungs */
    double ref_est;  /* the reference's estimated error in this metric */
    int used;        /* rungs used (>= 2 for a fit) */
    int limited;     /* fewer than 2 rungs clear of 10x ref_est: the fit is over all rungs */
    int own;         /* the errors fitted are against the ladder's finest rung (3 rungs or
                        more), not against the reference; ref_est is then that rung's */
    char rungs[160]; /* their labels, space-separated */
} study_order;

typedef struct {
    study_spec spec; /* a copy; owned */
    arch_scene base; /* study_spec_base; owned */
    study_run runs[STUDY_MAX_RUNS];
    size_t n_runs;
    size_t ref_run; /* the main reference */
    study_rung rungs[STUDY_KNOB_COUNT * STUDY_MAX_RUNGS];
    size_t n_rungs; /* ladder order: Q, head, eps, rtol */
    study_order orders[STUDY_KNOB_COUNT][STUDY_ERR_MAIN];
    double ref_est[STUDY_ERR_MAIN]; /* the main reference's estimated error */
} study;

/* Why study_create refused a spec. */
typedef enum {
    STUDY_FAULT_NONE = 0,
    STUDY_FAULT_SCENE,    /* a run's scene is invalid: err names its field */
    STUDY_FAULT_KEY,      /* a run's cache key could not be made */
    STUDY_FAULT_TOO_MANY, /* more than STUDY_MAX_RUNS distinct runs */
    STUDY_FAULT_NOMEM
} study_fault_kind;

typedef struct {
    study_fault_kind kind;
    char label[48]; /* the run ("Q=30", "reference"), "" when not one run */
    char path[64];  /* the spec member that made it: "ladders.Q[1]", "reference.head_nq",
                       "t_end", "wall_budget" */
    arch_error err; /* the scene field and message (STUDY_FAULT_SCENE) */
} study_fault;

/* Plan the study of sp (copied). On ARCH_OK *out is a new study with every run's scene and
 * key, no outcomes yet (status "" and loaded 0); on failure *out is NULL and fault (may be
 * NULL) says why: ARCH_EINVAL (SCENE, KEY, TOO_MANY) or ARCH_ENOMEM. */
arch_status study_create(const study_spec *sp, study **out, study_fault *fault);
void study_destroy(study *st); /* accepts NULL */

/* Give run r its result: res is taken (moved; *res is left initialised and empty). Sets
 * loaded, status (arch_status_name), stop and wall_per_beat. A result already held is freed. */
void study_run_take_result(study_run *r, arch_result *res);
/* Record that run r has no result, and why ("crashed", "canceled", "io", ...; truncated to
 * fit status). A result already held is freed. */
void study_run_set_missing(study_run *r, const char *reason);

/* Errors of every rung against its reference, then the orders (docs/accuracy.md). Rungs whose
 * run or reference has no result keep NaN errors ("n/a"); a metric a run does not have (no
 * beat: NaN frequency, no averaged window) is NaN too. Never fails. */
void study_analyse(study *st);

/* The outputs of an analysed study (malloc'ed text, NULL on ENOMEM):
 *   study_table_text    the table `archsim study accuracy` prints on stdout
 *   study_accuracy_csv  one row per rung and metric (docs/accuracy.md "Output")
 *   study_orders_csv    one row per knob and main metric
 *   study_svg           the work-precision diagram, one log-log panel per main metric
 * and as JSON (new reference, NULL on ENOMEM):
 *   {"reference": {run, key, status, stop_reason, Q, head_nf, head_nq, rtol, atol, eps,
 *                  frequency, vsl_per_beat, wall_per_beat_s},
 *    "rows": [{knob, rung, h, run, key, reference, status, stop_reason, eps_reference,
 *              errors: {metric: error or null}, fitted: {metric: bool}, values, cost}],
 *    "orders": [{knob, h, metric, order, rungs_used, reference_limited,
 *                reference_error_estimate, rungs: [labels]}]}
 * with null for every number that is not defined (no result, no beat). */
char *study_table_text(const study *st);
char *study_accuracy_csv(const study *st);
char *study_orders_csv(const study *st);
char *study_svg(const study *st);
json_t *study_report_json(const study *st);

#ifdef __cplusplus
}
#endif
#endif /* ARCHSIM_STUDY_H */
