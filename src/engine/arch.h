/*
 * arch.h — public interface of libarchsim_engine, the ARCH sperm-flagellum solver.
 *
 * The engine integrates the ARCH model (Gallagher, Kirkman-Brown & Smith, PNAS Nexus 2023) as
 * specified in docs/model.md: a planar, inextensible, tapered elastic flagellum driven
 * by a curvature-switched active moment, an ellipsoidal head clamped to its base, and nonlocal
 * Stokes flow by regularised stokeslets (analytic segments for the flagellum, NEAREST for the
 * head), integrated with SUNDIALS CVODE (BDF, Newton, structured Jacobian).
 *
 * Contract
 *   - Pure library: no I/O, no printing, no environment reads, no globals that change, no threads,
 *     no exit/abort. Every run owns its own SUNContext and workspaces; distinct runs may go in
 *     distinct threads at once. One arch_sim must not be used by two threads at once.
 *   - Errors: every function that can fail returns an arch_status and, when the caller passes a
 *     non-NULL arch_error, fills it with the detail (field path, foreign code, time, message).
 *   - Ownership: structs the caller owns are initialised with *_init / filled by the engine and
 *     released with *_fini; heap objects come from *_create and go back through *_destroy, which
 *     accept NULL.
 *   - Units: everything is dimensionless (lengths in flagellum lengths L, time in switching times
 *     tau_d, moments in units of E_d / L), as in the paper.
 */
#ifndef ARCH_H
#define ARCH_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped by hand whenever a change to the engine would change any result (cache invalidation).
 * 2: CVODE's first step scaled by run.output_dt instead of run.t_end (results move within the
 *    integration tolerance; docs/engine.md).
 * 3: the engine-speed changes of issue 11 (docs/performance.md).
 * 4: metrics.casa (CASA kinematics of the head track) in every result; the beat class from the
 *    published hyperactivation criteria and the measured step (docs/metrics.md section 4).
 * 5: the repulsion by quadrature (docs/effects.md).
 * 6: numerics.switch_events runs restart with an output time ahead of t (they failed at their
 *    first located switch; other runs unchanged).
 * 7: numerics.m_scale: the active moments' tolerance in CVODE's error test is absolute,
 *    rtol m_scale + atol with m_scale = 1 (fast, default), instead of relative (rtol |m| + atol,
 *    which shrinks to atol wherever m crosses zero; accurate keeps it, m_scale 0); results move
 *    within the integration tolerance (docs/accuracy.md, docs/performance.md). */
#define ARCH_MODEL_VERSION 7

/* ---------------------------------------------------------------------------------------------
 * Errors: one table generates the enum, arch_strerror() and each status's class.
 * ------------------------------------------------------------------------------------------- */
/* What kind of end a status is: a run that succeeded, a refused scene or argument, a failure of
 * the process (memory, a bug), a numerical failure of the run (a job ends NUMERICAL_ERROR), a
 * run canceled by its caller. ARCH_KIND_UNKNOWN is the kind of no status (ARCH_STATUS_COUNT). */
typedef enum {
    ARCH_KIND_OK = 0,
    ARCH_KIND_CALLER,
    ARCH_KIND_SYSTEM,
    ARCH_KIND_NUMERICAL,
    ARCH_KIND_CANCELED,
    ARCH_KIND_UNKNOWN
} arch_status_kind;

/* X(name, slug, kind, cut, message). cut: the run was cut short from outside its scene, by the
 * wall clock (the machine's speed) or by its caller, so the same scene need not end the same
 * way and a stored result that ended so is never served again (docs/cache.md); every other
 * end, numerical failures included, is the scene's own. */
#define ARCH_STATUS_TABLE(X)                                                                      \
    X(ARCH_OK, "ok", ARCH_KIND_OK, 0, "success")                                                  \
    X(ARCH_EINVAL, "invalid", ARCH_KIND_CALLER, 0, "invalid scene or argument")                   \
    X(ARCH_ENOMEM, "nomem", ARCH_KIND_SYSTEM, 0, "out of memory")                                 \
    X(ARCH_ECVODE, "cvode", ARCH_KIND_NUMERICAL, 0, "CVODE integrator failure")                   \
    X(ARCH_ESINGULAR, "singular", ARCH_KIND_NUMERICAL, 0, "singular elastohydrodynamic system")   \
    X(ARCH_ENONFINITE, "nonfinite", ARCH_KIND_NUMERICAL, 0, "non-finite value in the state")      \
    X(ARCH_ESTEPS, "step_budget", ARCH_KIND_NUMERICAL, 0, "step budget exhausted")                \
    X(ARCH_EWALL, "wall_budget", ARCH_KIND_NUMERICAL, 1, "wall-clock budget exhausted")           \
    X(ARCH_ECANCELED, "canceled", ARCH_KIND_CANCELED, 1, "canceled by the caller")                \
    X(ARCH_ECONTACT, "self_contact", ARCH_KIND_NUMERICAL, 0,                                      \
      "self-contact: repulsion could not keep the flagellum apart")                               \
    X(ARCH_EINTERNAL, "internal", ARCH_KIND_SYSTEM, 0, "internal error")

typedef enum {
#define ARCH_X_ENUM(name, slug, kind, cut, msg) name,
    ARCH_STATUS_TABLE(ARCH_X_ENUM)
#undef ARCH_X_ENUM
        ARCH_STATUS_COUNT
} arch_status;

/* Fixed message for a status; never NULL. */
const char *arch_strerror(arch_status code);
/* Stable lower-case slug of a status ("cvode"), for JSON and job error codes. Never changes. */
const char *arch_status_name(arch_status code);
/* The status whose slug is name (stored and result-file statuses are slugs); ARCH_STATUS_COUNT
 * for NULL or a name not in the table. */
arch_status arch_status_named(const char *name);
/* The status's kind from the table; ARCH_KIND_UNKNOWN out of range. */
arch_status_kind arch_status_kind_of(arch_status code);
/* 1 if a run that ended with code was cut short from outside its scene (the table's column);
 * 0 out of range. */
int arch_status_cut(arch_status code);

/* Caller-owned error record. */
typedef struct {
    arch_status code;
    int foreign;         /* CVODE flag, LAPACK info, ...; 0 if none */
    double t;            /* simulated time at failure, NaN if not applicable */
    char field[128];     /* JSON path of the offending scene field ("params.S"), or "" */
    char message[384];   /* one line of detail, no trailing newline */
} arch_error;

void arch_error_clear(arch_error *err);
/* Report one failure: err (may be NULL) cleared, then code, field (the JSON path, NULL for "")
 * and the message from the printf format fmt. Returns code, so a function reports and returns
 * in one statement. The one filler of an arch_error for every module. */
arch_status arch_error_set(arch_error *err, arch_status code, const char *field, const char *fmt,
                           ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* ---------------------------------------------------------------------------------------------
 * The scene: what to simulate and how accurately. Every field has a default, a unit and a valid
 * range, all listed in the descriptor table returned by arch_scene_fields(); docs/scene.md is
 * written from the same table.
 * ------------------------------------------------------------------------------------------- */
typedef enum { ARCH_HYDRO_NONLOCAL = 0, ARCH_HYDRO_LOCAL } arch_hydro;
typedef enum { ARCH_HEAD_ELLIPSOID = 0, ARCH_HEAD_NONE } arch_head;
typedef enum { ARCH_ANCHOR_FREE = 0, ARCH_ANCHOR_CLAMPED } arch_anchor;
typedef enum { ARCH_REPULSION_ON = 0, ARCH_REPULSION_OFF, ARCH_REPULSION_AUTO } arch_repulsion;
typedef enum {
    ARCH_ACTIVE_ARCH = 0,   /* the paper's curvature-switched law */
    ARCH_ACTIVE_PASSIVE,    /* no active moment, no m state (relaxation studies) */
    ARCH_ACTIVE_CONSTANT,   /* m frozen at its initial value (static checks, model.md 6.6) */
    ARCH_ACTIVE_ARCH_ASYMMETRIC /* separate thresholds kappa_c (m > 0) and kappa_c_neg (m < 0) */
} arch_active;
typedef enum { ARCH_STIFFNESS_TAPERED = 0, ARCH_STIFFNESS_UNIFORM } arch_stiffness;
typedef enum { ARCH_REP_HEAD_PER_POINT = 0, ARCH_REP_HEAD_AREA } arch_rep_head_weight;
/* How the repulsion is discretised: the paper's integrals by quadrature (segment against
 * segment, the head by its local analytic form; docs/engine.md), or the point-sampled forms:
 * midpoint to closest point of the other segment (model.md 0 D4), closest points of the two
 * segments. */
typedef enum { ARCH_REP_DIST_QUADRATURE = 0, ARCH_REP_DIST_MIDPOINT, ARCH_REP_DIST_SEGMENT } arch_rep_distance;
typedef enum { ARCH_INITIAL_PARABOLA = 0, ARCH_INITIAL_PARABOLA_SECTION, ARCH_INITIAL_USER } arch_initial;
typedef enum { ARCH_JACOBIAN_STRUCTURED = 0, ARCH_JACOBIAN_FD } arch_jacobian;
/* numerics.accuracy: a named preset fixes the numerics fields of ARCH_PRESET_FIELDS
 * (docs/accuracy.md); custom leaves them to the scene. */
typedef enum { ARCH_ACCURACY_DEFAULT = 0, ARCH_ACCURACY_FAST, ARCH_ACCURACY_ACCURATE, ARCH_ACCURACY_CUSTOM } arch_accuracy;
/* The six fields a named preset fixes, X(member of arch_numerics, its C type): the one list
 * behind the presets' values, arch_accuracy_apply, arch_accuracy_of and
 * arch_accuracy_controls ("numerics.<member>"). */
#define ARCH_PRESET_FIELDS(X)                                                                     \
    X(Q, size_t) X(head_nf, size_t) X(head_nq, size_t) X(rtol, double) X(atol, double)            \
    X(m_scale, double)

typedef struct {
    double S;         /* swimming parameter (dimensionless), paper range 12..18 */
    double rho;       /* proximal/distal stiffness ratio (dimensionless) */
    double M;         /* active moment parameter (dimensionless) */
    double kappa_c;   /* critical curvature (dimensionless, per flagellum length) */
    double kappa_c_neg; /* critical curvature for m < 0 with effects.active = arch_asymmetric */
    double d;         /* taper length (fraction of flagellum) [model.md 9.4] */
    double ell;       /* start of the inactive end piece (fraction of flagellum) */
    double head_a1;   /* head semi-axis along the flagellum tangent */
    double head_a2;   /* head semi-axis in the beat plane */
    double head_a3;   /* head semi-axis normal to the beat plane */
    double rep_A;     /* repulsion strength A [model.md 5] */
    double rep_B_eps; /* B = rep_B_eps / eps_flag */
    double rep_cutoff_eps;    /* pairs farther apart than rep_cutoff_eps * eps_flag feel nothing */
    double rep_exclusion_eps; /* arclength window delta = rep_exclusion_eps * eps_flag (whole segments) */
    int rep_head_weight;      /* arch_rep_head_weight */
    int rep_distance;         /* arch_rep_distance */
    double rep_head_points;   /* per_point head weight: rep_head_points / head area per unit area */
} arch_params;

typedef struct {
    int hydrodynamics; /* arch_hydro */
    int head;          /* arch_head */
    int anchor;        /* arch_anchor */
    int repulsion;     /* arch_repulsion */
    int active;        /* arch_active */
    int stiffness;     /* arch_stiffness */
    int end_piece;     /* bool: active moment switched off on s > ell */
} arch_effects;

typedef struct {
    int accuracy;      /* arch_accuracy */
    size_t Q;          /* flagellum segments; multiple of 20 when the end piece is on */
    size_t head_nf;    /* cube-sphere subdivisions per face, head force points (6 n^2 points) */
    size_t head_nq;    /* cube-sphere subdivisions per face, head quadrature points */
    double eps_flag;   /* regularisation length of flagellum segments and repulsion */
    double eps_head;   /* regularisation length of head stokeslets */
    double rtol;       /* CVODE relative tolerance */
    double atol;       /* CVODE absolute tolerance (theta, m, X0) */
    double m_scale;    /* scale of the active moments m in the error test: absolute tolerance
                        * rtol m_scale + atol; 0: relative like theta, rtol min(|m|, 1) + atol */
    int jacobian;      /* arch_jacobian */
    size_t max_order;  /* BDF maximum order 1..5 */
    int head_symmetry; /* bool: solve for the upper half of the head only (mirror reduction) */
    size_t max_err_test_fails; /* CVODE error-test failures allowed in one step */
    size_t max_conv_fails;     /* CVODE nonlinear convergence failures allowed in one step */
    double rft_q;      /* length q in the resistive-force coefficients' log ln(2q/eps_flag) */
    int switch_events; /* bool: locate the ARCH law's switches by root finding, restart there */
    double rep_nodes;  /* repulsion quadrature: outer Gauss nodes per decay length 1/B */
} arch_numerics;

typedef struct {
    double t_end;       /* simulated time at which the run stops (tau_d) */
    double output_dt;   /* spacing of the stored samples (tau_d) */
    double wall_budget; /* wall-clock seconds before the run stops with ARCH_EWALL; 0 = none */
    size_t max_steps;   /* CVODE step budget for the whole run; 0 = none */
    int initial;        /* arch_initial */
    double parabola_a;  /* y = a x^2 before rescaling to unit arclength [model.md 0 D9] */
    double m0;          /* initial active moment at every node (non-zero) */
    /* Stop rules (model.md 4.2; docs/metrics.md): the run ends when the beat is periodic, when
     * the swimmer has come to rest (no beat), after max_beats beats, or at t_end. */
    int stop_when_periodic;   /* bool */
    int stop_on_contact;      /* bool: end with ARCH_ECONTACT when the flagellum crosses itself or
                                 enters the head */
    size_t stable_beats;      /* N_b beats that must repeat */
    double period_tol;        /* relative period change allowed between consecutive beats */
    double periodicity_tol;   /* body-frame shape residual at equal phase (rad) */
    double amplitude_tol;     /* relative RMS change of the phase signal between beats */
    size_t max_beats;         /* 0 = no cap */
    int phase_signal;         /* arch_phase_signal: kappa or m */
    double phase_s;           /* arclength where the phase signal is read */
    double still_window;      /* no-beat window Delta (tau_d) */
    double still_psi_tol;     /* rad */
    double still_m_tol;       /* dimensionless */
    double still_x0_tol;      /* L */
} arch_run_opts;

/* User-supplied initial shape (run.initial = "user"). Owned by the scene. */
typedef struct {
    double *theta;   /* Q tangent angles, or NULL */
    size_t n_theta;
    double *m;       /* P initial active moments (nodes 2..J_ell), or NULL for m0 everywhere */
    size_t n_m;
    double x0[2];    /* joint position */
    /* Continuation provenance: the cache key (64 lower-case hex digits) of the stored result
     * whose final state these arrays are (model.md 0 D7), or "" for a shape of the user's own.
     * The engine does not read it; the codec writes it and derives the cache key's lineage
     * "result:<parent>" from it (docs/cache.md). */
    char parent[65];
} arch_initial_shape;

/* Dimensional scales of the reported kinematics (docs/metrics.md section 3.1): they turn the
 * engine's L and tau_d into micrometres and seconds for the CASA kinematics and the published
 * criteria the beat class uses. The dynamics never read them. */
typedef struct {
    double length_um;  /* flagellum length l: micrometres per L */
    double tau_d;      /* switching time tau_d: seconds per time unit */
    double frame_rate; /* frame rate of the CASA track (Hz); 0 = every stored sample */
} arch_units;

typedef struct {
    arch_params params;
    arch_effects effects;
    arch_numerics numerics;
    arch_run_opts run;
    arch_units units;
    arch_initial_shape initial;
} arch_scene;

/* Fill every field with its documented default (the paper's Fig. 1 scene). */
void arch_scene_init(arch_scene *sc);
/* Release the initial-shape arrays; leaves the scene re-initialisable. Accepts NULL. */
void arch_scene_fini(arch_scene *sc);
/* Deep copy; dst must be fini'd by the caller. Returns ARCH_ENOMEM on failure. */
arch_status arch_scene_copy(arch_scene *dst, const arch_scene *src);
/* Check every range and every cross-field rule; err->field names the first offending field. */
arch_status arch_scene_validate(const arch_scene *sc, arch_error *err);

/* Set the fields a named accuracy preset fixes (ARCH_PRESET_FIELDS) and numerics.accuracy
 * itself. ARCH_EINVAL for ARCH_ACCURACY_CUSTOM or an unknown value. */
arch_status arch_accuracy_apply(arch_scene *sc, int preset);
/* The effective accuracy label: numerics.accuracy if the preset fields hold that preset's values,
 * else the preset whose values they hold, else ARCH_ACCURACY_CUSTOM. One set of values has one
 * label, so it has one canonical text and one cache key. */
int arch_accuracy_of(const arch_scene *sc);
/* 1 if the field at JSON path `path` is fixed by accuracy presets. */
int arch_accuracy_controls(const char *path);

/* Continuation (model.md 0 D7): make sc start from the final state z[0..n) of a run of the
 * scene `parent` (the layout of arch_result.z_final: X0, theta_1..theta_Q, m_2..m_{J_ell}).
 * theta and m are copied exactly, X0 is reset to (0, 0), run.initial becomes "user" and
 * initial.parent = parent_key (64 lower-case hex digits, or NULL / "" for none). Everything
 * else in sc is the caller's: only the fields it changed differ from the parent. Both scenes
 * must be valid. The state must keep its size: ARCH_EINVAL with err->field naming the first
 * field whose difference changes it (numerics.Q, effects.active, effects.end_piece,
 * params.ell), or "z_final" when n is not the parent's state size, or "initial.parent" for a
 * malformed key; sc is unchanged on error. ARCH_ENOMEM leaves sc unchanged too. */
arch_status arch_scene_continue(arch_scene *sc, const arch_scene *parent, const double *z,
                                size_t n, const char *parent_key, arch_error *err);

/* 1 if s is the form of a cache key: exactly 64 lower-case hex digits (docs/cache.md). */
int arch_key_form_valid(const char *s);

/* Derived sizes for a (valid) scene. */
size_t arch_scene_n_m(const arch_scene *sc);     /* P: number of m nodes (0 when passive) */
size_t arch_scene_n_state(const arch_scene *sc); /* 2 + Q + P */

/* Descriptor of one scalar scene field. The table is static and immutable. */
typedef enum { ARCH_FIELD_REAL, ARCH_FIELD_COUNT, ARCH_FIELD_ENUM, ARCH_FIELD_BOOL } arch_field_type;
typedef struct {
    const char *path;          /* JSON path: "params.S" */
    arch_field_type type;
    size_t offset;             /* byte offset in arch_scene (double, size_t or int) */
    double def, min, max;      /* default and closed valid range (REAL, COUNT) */
    int min_open;              /* 1 if the range excludes min */
    const char *const *names;  /* ENUM: NULL-terminated names, index = value */
    const char *unit;          /* "dimensionless", "tau_d", "s", ... */
    const char *doc;           /* one sentence */
} arch_field;

const arch_field *arch_scene_fields(size_t *count);

/* ---------------------------------------------------------------------------------------------
 * Progress and cancellation.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    double t;           /* simulated time reached */
    double t_end;
    long steps;         /* CVODE steps so far */
    double wall;        /* wall seconds so far */
    size_t beats;       /* complete beats so far */
    size_t max_beats;   /* run.max_beats (0 = no cap) */
    double residual;    /* current periodicity residual (rad), NaN before two beats */
} arch_progress;

/* Called after every accepted CVODE step (at most every progress_interval wall seconds) and at
 * the end. Return 0 to continue, non-zero to cancel (the run ends with ARCH_ECANCELED, the
 * samples so far kept). Runs on the caller's thread. */
typedef int (*arch_progress_fn)(void *user, const arch_progress *p);

/* A clock in seconds that never jumps (e.g. POSIX CLOCK_MONOTONIC), read by the run loop for
 * run.wall_budget, progress_interval and cost.wall. The engine cannot read one itself (C17 has
 * only the calendar clock, which jumps when the system time is set), so callers supply it. */
typedef double (*arch_clock_fn)(void *user);

typedef struct {
    arch_progress_fn progress;
    void *user;
    double progress_interval; /* wall seconds between calls; 0 = every step */
    arch_clock_fn clock;      /* called with user; NULL: the calendar clock (TIME_UTC), which can
                                 jump, so a budget or cost.wall may be off across a time change */
} arch_callbacks;

/* ---------------------------------------------------------------------------------------------
 * Results.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    double wall;            /* total wall seconds in arch_run */
    double wall_setup;      /* head operators, factorisation of the head block */
    double wall_assembly;   /* kernel and matrix assembly inside RHS evaluations */
    double wall_solve;      /* LU factorisations and solves inside RHS/Jacobian */
    double wall_jacobian;   /* Jacobian evaluations (excluding their solves) */
    /* What each effect costs (cost.effects): parts of wall_assembly and of the RHS. */
    double wall_elastic;         /* kinematics, lever arms, force/moment rows (always) */
    double wall_flagellum_hydro; /* flagellum hydrodynamics: segment integrals, or RFT */
    double wall_head_hydro;      /* head coupling: NEAREST blocks and Schur complement */
    double wall_repulsion;       /* repulsion forces and moments */
    double wall_active;          /* active moment integrals, elastic right-hand side */
    double wall_integrator;      /* CVODE itself: wall minus RHS, Jacobian and set-up */
    long steps;             /* CVODE steps */
    long rhs_evals;         /* RHS evaluations (ours, including those CVODE asked for) */
    long jac_evals;         /* Jacobian evaluations */
    long lin_solves;        /* dense LU back-substitution calls (one per right-hand side) */
    long factorizations;    /* LU factorisations of the reduced system */
    long err_test_fails;
    long nonlin_conv_fails;
    long nonlin_iters;
    double last_step;       /* last step size */
    long switch_events;     /* switching-surface crossings located (numerics.switch_events) */
} arch_cost;

/* Sampled trajectory. Arrays are row-major by sample: theta[i*Q + k]. */
typedef struct {
    size_t n;          /* samples stored */
    size_t cap;        /* allocated capacity */
    size_t Q;          /* segments */
    size_t n_m;        /* m nodes in the state (P) */
    double *t;         /* [n] */
    double *x0;        /* [n] joint (head-flagellum junction) x */
    double *y0;        /* [n] joint y */
    double *phi;       /* [n] head angle = theta_1 */
    double *theta;     /* [n*Q] tangent angle of each segment (unwrapped) */
    double *m;         /* [n*(Q-1)] active moment at interior joints 2..Q (0 where no node) */
    double *kappa;     /* [n*(Q-1)] curvature (theta_j - theta_{j-1})/ds at joints 2..Q */
    double *x;         /* [n*(Q+1)] joint positions, lab frame */
    double *y;         /* [n*(Q+1)] */
} arch_samples;

/* The arrays of a sample in arch_samples' order, X(member, a, b), each with a row of a Q + b
 * values: the one definition behind the engine's storage, the result JSON's "samples" and the
 * daemon's estimate of a result's size. */
#define ARCH_SAMPLE_ARRAY_TABLE(X)                                                                \
    X(t, 0, 1) X(x0, 0, 1) X(y0, 0, 1) X(phi, 0, 1) X(theta, 1, 0) X(m, 1, -1) X(kappa, 1, -1)    \
    X(x, 1, 1) X(y, 1, 1)
/* The row width a Q + b of a table entry (Q >= 1). */
#define ARCH_SAMPLE_ROW(a, b, Q) ((size_t)((long long)(a) * (long long)(Q) + (long long)(b)))
/* Values in one sample of a Q-segment flagellum: the table's rows summed (5 Q + 4). */
size_t arch_sample_width(size_t Q);

/* Numerical health of a run (issue 5): balance residuals, proximity, conditioning. */
typedef struct {
    double max_force_imbalance;  /* max over RHS evaluations of |total hydrodynamic force| */
    double max_moment_imbalance; /* max of |total z-moment about X0| */
    /* The same at accepted steps only: the balance at the last RHS of each accepted step (the
     * corrector's last iterate, within the error test's tolerance of the accepted state). Trial
     * states (Newton iterates of failed steps) may be far from balanced where the system is
     * nearly singular; an accepted state never may. NaN for a clamped base. */
    double accepted_force_imbalance;
    double accepted_moment_imbalance;
    double min_dist_flag;        /* min distance between non-neighbouring flagellum points */
    double min_dist_head;        /* min distance of a flagellum midpoint (s > delta) to the head */
    double rcond;                /* LAPACK dgecon reciprocal condition of the reduced system, last RHS */
    long repulsion_pairs;        /* pair distances the repulsion evaluated (0 when it never looked) */
    /* Contact (two segments crossing, or the flagellum inside the head), checked after every
     * accepted step whether or not run.stop_on_contact ends the run there: */
    double contact_t_first;      /* the first accepted step in contact (tau_d); NaN: never */
    long contact_episodes;       /* entries into contact from a step out of it */
    long contact_steps;          /* accepted steps in contact */
} arch_diagnostics;

typedef struct arch_result arch_result; /* defined after the analysis section */

void arch_result_init(arch_result *res);
void arch_result_fini(arch_result *res);

/* ---------------------------------------------------------------------------------------------
 * Running. arch_sim holds the workspaces of one run: operators, CVODE memory, buffers.
 * ------------------------------------------------------------------------------------------- */
typedef struct arch_sim arch_sim;

/* Validate the scene, build the constant operators (head block and its factorisation), the
 * initial state and the integrator. The scene is copied. On failure *out is NULL. */
arch_status arch_sim_create(const arch_scene *sc, arch_sim **out, arch_error *err);
void arch_sim_destroy(arch_sim *sim);

/* Integrate from t = 0 to run.t_end (or the first failure), storing samples every output_dt.
 * res must be arch_result_init'ed; it is filled even on failure (partial result). Returns
 * res->status. Callable once per arch_sim. */
arch_status arch_sim_run(arch_sim *sim, const arch_callbacks *cb, arch_result *res);

/* Recompute res->stop_reason and res->metrics from res->samples with the scene's stop rules,
 * exactly as the run loop decides them (for results stored without metrics, or to analyse a
 * saved result again). Returns ARCH_OK, ARCH_EINVAL (fewer than 2 samples) or ARCH_ENOMEM. */
arch_status arch_result_analyse(const arch_scene *sc, arch_result *res, arch_error *err);

/* Convenience: create, run, destroy. */
arch_status arch_run(const arch_scene *sc, const arch_callbacks *cb, arch_result *res);

/* Library version string ("0.1.0") and model version. */
const char *arch_version(void);
int arch_model_version(void);

/* =============================================================================================
 * Analysis: beat detection, metrics
 *
 * What the paper measures, computed from an arch_samples trajectory (docs/metrics.md has every
 * definition with its formula). Three parts:
 *   - arch_beat_tracker: an incremental detector the run loop feeds with every stored sample; it
 *     counts beats (upward zero crossings of a phase signal), measures how periodic the last beats
 *     are, and recognises an equilibrium (no beat) [model.md 4.2].
 *   - arch_metrics_compute: period, velocities, amplitudes, wavenumber, the time-averaged |kappa|
 *     profile and the beat class of the final stable beats, from the samples alone (so a saved
 *     result can be analysed again).
 * Pictures and tables of these are drawn above the engine, in src/render (render.h).
 * Contract: pure functions of their arguments; no I/O, no globals; reentrant. The tracker is
 * caller-owned and must not be shared between threads while in use. Units are the
 * engine's (flagellum lengths L, switching times tau_d, radians).
 * =========================================================================================== */

/* Longest window of beats the stable-beat test can look at (bound on arch_beat_opts.stable_beats). */
#define ARCH_BEAT_MAX_WINDOW 16

typedef enum {
    ARCH_PHASE_KAPPA = 0, /* curvature kappa(s*, t) (default) */
    ARCH_PHASE_M          /* active moment m(s*, t) */
} arch_phase_signal;

/* Options of beat detection, metrics and classification. Defaults (arch_beat_opts_init) follow
 * model.md 4.2; each field will become a scene field (run.periodicity_tol, run.max_beats, ...). */
typedef struct {
    int phase_signal;          /* arch_phase_signal; default ARCH_PHASE_KAPPA */
    double phase_s;            /* s* where the phase signal is read (fraction of L); default 0.5 */
    double phase_hysteresis;   /* h >= 0: a crossing counts only if the signal fell below -h since
                                  the last one (signal units); default 0 */
    size_t stable_beats;       /* N_b: beats in the stable-beat window, 2..ARCH_BEAT_MAX_WINDOW;
                                  also the beats metrics average over; default 3 */
    double period_tol;         /* max |T_i - T_{i-1}| / T_i in the window (dimensionless); 1e-2 */
    double periodicity_tol;    /* max body-frame shape difference at equal phase (rad); 0.05 */
    double amplitude_tol;      /* max relative change of the phase signal's RMS per beat; 1e-2 */
    size_t max_beats;          /* stop after this many beats without a stable one; 0 = none; 100 */
    double still_window;       /* Delta of the no-beat rule (tau_d); default 5 */
    double still_psi_tol;      /* max_k |psi_k(t) - psi_k(t - Delta)| (rad); default 1e-4 */
    double still_m_tol;        /* max_j |m_j(t) - m_j(t - Delta)| (dimensionless); default 1e-3 */
    double still_x0_tol;       /* |X0(t) - X0(t - Delta)| (L); default 1e-4 */
    size_t still_windows;      /* consecutive still windows that make a no_beat; default 3 */
    double sustain_periods;    /* a beat is sustained only if the last crossing is at most this
                                  many periods before the last sample; default 2 */
    /* CASA kinematics (docs/metrics.md section 3.1) */
    double head_offset;        /* tracked point X0 - head_offset (cos phi, sin phi): the head
                                  centroid for an ellipsoid head (head_a1), X0 without a head (0)
                                  (L); default 0.04 */
    double length_um;          /* micrometres per L; default 50 */
    double tau_d;              /* seconds per tau_d; default 0.01 */
    double frame_rate;         /* Hz; 0 = every stored sample; default 60 */
    double casa_cross_tol;     /* BCF: a riser sign counts once |riser| exceeds this (L); 1e-6 */
    /* Beat class (docs/metrics.md section 4) */
    double class_hyper_vcl;    /* hyperactivated needs vcl >= this (um/s); 150 */
    double class_hyper_lin;    /* ... and lin <= this; 0.5 */
    double class_hyper_alh;    /* ... and alh >= this (um); 7 */
    double class_rapid_vap;    /* WHO rapidly progressive: vap >= this (um/s); 25 */
    double class_progressive_vap; /* WHO slowly progressive: vap >= this (um/s); 5 */
    int branch;                /* arch_branch: the cusp branch when known (continuation) */
    double class_penetrative_wavenumber; /* provisional, branch unknown: penetrative needs
                                            wavenumber >= this (waves/L); 1.5 */
    double class_penetrative_yaw;        /* ... and yaw < this (rad); 0.45 */
} arch_beat_opts;

/* Which branch of the cusp surface (paper Fig. 3) a run belongs to, when a continuation path
 * has established it: the lower (penetrative) or the upper (activated) sheet. */
typedef enum { ARCH_BRANCH_UNKNOWN = 0, ARCH_BRANCH_LOWER, ARCH_BRANCH_UPPER } arch_branch;

/* Fill every field with its documented default: arch_scene_beat_opts of the default scene (the
 * stop rules, units and head offset are scene fields; their defaults live in its field table). */
void arch_beat_opts_init(arch_beat_opts *opts);
/* The options a run of sc uses: its stop rules (run.*), classification thresholds at their
 * documented defaults (docs/metrics.md). */
void arch_scene_beat_opts(const arch_scene *sc, arch_beat_opts *opts);
/* ARCH_OK or ARCH_EINVAL with err->field naming the offending member ("periodicity_tol"). */
arch_status arch_beat_opts_validate(const arch_beat_opts *opts, arch_error *err);

typedef enum {
    ARCH_BEAT_CONTINUE = 0, /* keep integrating */
    ARCH_BEAT_PERIODIC,     /* the last stable_beats beats repeat to the tolerances */
    ARCH_BEAT_NO_BEAT,      /* shape, m and X0 have stopped changing: an equilibrium */
    ARCH_BEAT_MAX_BEATS     /* max_beats beats completed without a stable beat */
} arch_beat_state;

/* What the tracker knows after the last push (for progress: "beat 7/<=100, residual 3e-3"). */
typedef struct {
    size_t beats;            /* complete beats (periods between upward crossings) so far */
    double period;           /* the last period (tau_d); NaN before the first complete beat */
    double residual;         /* max shape residual (rad) over the comparisons in the window; NaN
                                before two beats */
    double period_change;    /* max relative period change over the same comparisons; NaN */
    double amplitude_change; /* max relative RMS change over the same comparisons; NaN */
    double t_crossing;       /* time of the last upward crossing; NaN if none */
    double t_still;          /* length of the current unbroken run of still checks (tau_d) */
} arch_beat_info;

/* Incremental beat tracker. Caller-owned; members are private (read them through
 * arch_beat_tracker_state). It keeps no copy of the samples: at each push it reads the
 * caller's arch_samples, whose rows 0..i must be unchanged since they were pushed (the run loop
 * only appends). It never allocates. */
typedef struct {
    arch_beat_opts opts;
    size_t next;               /* index the next push must carry */
    double sig_prev;           /* phase signal at sample next-1 */
    int armed;                 /* signal fell below -h since the last crossing */
    size_t n_cross;            /* upward crossings seen */
    double cross_t[ARCH_BEAT_MAX_WINDOW + 1]; /* last crossings, oldest first */
    size_t beat_start;         /* first sample at or after the last crossing */
    int periodic;              /* the window passed the stable-beat test at the last crossing */
    double sq_acc;             /* integral of signal^2 since the last crossing */
    double rms_prev;           /* RMS of the phase signal over the last complete beat */
    size_t n_cmp;              /* comparisons stored (<= ARCH_BEAT_MAX_WINDOW) */
    double cmp_resid[ARCH_BEAT_MAX_WINDOW];  /* beat vs previous beat, newest last */
    double cmp_period[ARCH_BEAT_MAX_WINDOW];
    double cmp_amp[ARCH_BEAT_MAX_WINDOW];
    size_t lag;                /* sample just before t - still_window */
    int still;                 /* in an unbroken run of still checks */
    double still_since;        /* time that run began */
    arch_beat_state state;
    arch_beat_info info;
} arch_beat_tracker;

/* Start a tracker with a copy of opts (NULL = defaults). ARCH_EINVAL for invalid opts. */
arch_status arch_beat_tracker_init(arch_beat_tracker *tr, const arch_beat_opts *opts,
                                   arch_error *err);
/* Nothing to release (kept for the init/fini pairing); accepts NULL. */
void arch_beat_tracker_fini(arch_beat_tracker *tr);
/* Feed sample i of s (borrowed for the call). Pushes must come in order i = 0, 1, 2, ... with
 * strictly increasing t and the same Q. Returns ARCH_OK, ARCH_EINVAL (out of order, bad sample
 * sizes) or ARCH_ENONFINITE (non-finite phase signal); the state is unchanged on error. */
arch_status arch_beat_tracker_push(arch_beat_tracker *tr, const arch_samples *s, size_t i,
                                   arch_error *err);
/* Current state; fills *info when non-NULL. Precedence NO_BEAT > PERIODIC > MAX_BEATS. */
arch_beat_state arch_beat_tracker_state(const arch_beat_tracker *tr, arch_beat_info *info);

/* Why a run stopped. */
#define ARCH_STOP_TABLE(X)                                                                        \
    X(ARCH_STOP_PERIODIC, "periodic")                                                             \
    X(ARCH_STOP_NO_BEAT, "no_beat")                                                               \
    X(ARCH_STOP_MAX_BEATS, "max_beats")                                                           \
    X(ARCH_STOP_T_END, "t_end")                                                                   \
    X(ARCH_STOP_SELF_CONTACT, "self_contact")                                                     \
    X(ARCH_STOP_WALL_BUDGET, "wall_budget")                                                       \
    X(ARCH_STOP_NUMERICAL_FAILURE, "numerical_failure")                                           \
    X(ARCH_STOP_CANCELED, "canceled")

typedef enum {
#define ARCH_X_ENUM(name, slug) name,
    ARCH_STOP_TABLE(ARCH_X_ENUM)
#undef ARCH_X_ENUM
        ARCH_STOP_COUNT
} arch_stop_reason;

/* Stable slug ("no_beat"); "unknown" out of range. */
const char *arch_stop_reason_name(arch_stop_reason r);
/* Slug to value; ARCH_EINVAL if unknown. */
arch_status arch_stop_reason_from_name(const char *name, arch_stop_reason *out);
/* The stop reason of a run that ended with status st while the tracker was in state bs:
 * ARCH_OK maps by bs (CONTINUE = t_end); ECONTACT self_contact; EWALL wall_budget; ECANCELED
 * canceled; every other failure (CVODE, singular, non-finite, step budget, ...) numerical_failure. */
arch_stop_reason arch_stop_reason_from(arch_status st, arch_beat_state bs);

#define ARCH_BEAT_CLASS_TABLE(X)                                                                  \
    X(ARCH_CLASS_NONE, "none")                                                                    \
    X(ARCH_CLASS_PENETRATIVE, "penetrative")                                                      \
    X(ARCH_CLASS_ACTIVATED, "activated")                                                          \
    X(ARCH_CLASS_HYPERACTIVATED, "hyperactivated")

typedef enum {
#define ARCH_X_ENUM(name, slug) name,
    ARCH_BEAT_CLASS_TABLE(ARCH_X_ENUM)
#undef ARCH_X_ENUM
        ARCH_CLASS_COUNT
} arch_beat_class;

const char *arch_beat_class_name(arch_beat_class c);
arch_status arch_beat_class_from_name(const char *name, arch_beat_class *out);
/* The class of a beat classed c with the branch unknown, once its cusp branch (arch_branch) is
 * known: none and hyperactivated stay (their tests come first, docs/metrics.md section 4), a
 * lower branch is penetrative, an upper activated, an unknown branch leaves c. The rule the
 * classifier applies to arch_beat_opts.branch; `archsim cusp` applies it to the branches its
 * continuation paths establish. */
arch_beat_class arch_beat_class_on_branch(arch_beat_class c, int branch);

/* WHO laboratory manual (6th ed., 2021) motility categories, from the CASA vap. */
#define ARCH_MOTILITY_TABLE(X)                                                                    \
    X(ARCH_MOTILITY_UNDETERMINED, "undetermined")                                                 \
    X(ARCH_MOTILITY_IMMOTILE, "immotile")                                                         \
    X(ARCH_MOTILITY_NON_PROGRESSIVE, "non_progressive")                                           \
    X(ARCH_MOTILITY_SLOW_PROGRESSIVE, "slow_progressive")                                         \
    X(ARCH_MOTILITY_RAPID_PROGRESSIVE, "rapid_progressive")

typedef enum {
#define ARCH_X_ENUM(name, slug) name,
    ARCH_MOTILITY_TABLE(ARCH_X_ENUM)
#undef ARCH_X_ENUM
        ARCH_MOTILITY_COUNT
} arch_motility;

const char *arch_motility_name(arch_motility c);
arch_status arch_motility_from_name(const char *name, arch_motility *out);

/* CASA kinematics of the head track over the final beats (docs/metrics.md section 3.1): the
 * quantities clinics and labs measure on real sperm, per beat and per L and, with the scene's
 * units, in micrometres and seconds. NaN when there is no beat window. */
typedef struct {
    double t_begin, t_end;   /* the track window (tau_d): the averaged beats, half a period back */
    size_t points;           /* track points used (frames, or stored samples) */
    double vcl, vap, vsl;    /* curvilinear, average-path, straight-line path length (L/beat) */
    double lin, str, wob;    /* vsl/vcl, vsl/vap, vap/vcl */
    double alh;              /* lateral head displacement: 2 x max riser per beat, mean (L) */
    double bcf;              /* crossings of the average path per beat */
    double beat_frequency_hz;
    double vcl_um_s, vap_um_s, vsl_um_s; /* um/s */
    double alh_um;           /* um */
    double bcf_hz;           /* crossings per second */
    int motility;            /* arch_motility */
} arch_casa;

/* Progression of a rotating or irregular track over a window of whole beats (docs/metrics.md
 * section 3.2): the rotation of the swimming direction and the net displacement over whole
 * turns, so that a circle or a star reads about 0 and a straight beat its vsl_per_beat. NaN
 * without beats. */
typedef struct {
    size_t beats;             /* beats in the progress window (the last ones of the window given) */
    double rotation_per_beat; /* mean head-angle change per beat over the window given (rad) */
    double chord_per_beat;    /* mean |X0(c_{b+1}) - X0(c_b)| (L) */
    double track_curvature;   /* 2 sin(|rotation|/2) / chord: 1/radius of the track (1/L) */
    double progress_per_beat; /* net X0 displacement over the progress window, per beat (L) */
    double straightness;      /* progress_per_beat / chord_per_beat (dimensionless) */
    double turns;             /* rotation over the progress window / 2 pi (signed) */
} arch_progression;

/* Beat by beat, every complete beat of the record (docs/metrics.md section 3.3): the evidence
 * behind a stop. Beat b runs from crossing c_b to c_{b+1}; its comparisons are with beat b - 1,
 * by the tracker's tests (NaN for b = 0). n arrays of n entries in one block that t owns. */
typedef struct {
    size_t n;                 /* complete beats (= beats_simulated) */
    double *t;                /* c_b, the beat's first crossing (tau_d); owns the block */
    double *period;           /* c_{b+1} - c_b (tau_d) */
    double *residual;         /* body-frame shape against beat b - 1 at equal phase (rad) */
    double *period_change;    /* |T_b - T_{b-1}| / T_b */
    double *amplitude_change; /* |A_b - A_{b-1}| / A_b, A the RMS of the phase signal over a beat */
    double *rotation;         /* phi(c_{b+1}) - phi(c_b): turn of the swimming direction (rad) */
    double *dx, *dy;          /* X0(c_{b+1}) - X0(c_b), lab frame (L): the beat's displacement */
} arch_beat_series;

#define ARCH_BEAT_SERIES_ARRAYS 8 /* t .. dy, in this order in the block */

/* Metrics of the final stable beats (docs/metrics.md). Caller-owned: arch_metrics_init, then
 * arch_metrics_compute (any number of times), then arch_metrics_fini. Quantities that do not
 * exist for the run (no complete beat) are NaN. */
typedef struct {
    int beating;              /* bool: a sustained beat (see docs/metrics.md) */
    double period;            /* mean period of the averaged beats (tau_d), phase-signal crossings */
    double frequency;         /* 1/period (1/tau_d) */
    double vsl_per_beat;      /* straight-line displacement of X0 per beat (L) */
    double vap_per_beat;      /* path length of the one-period moving average of X0, per beat (L) */
    double yaw;               /* head-angle amplitude, half peak-to-peak per beat (rad) */
    double lateral_amplitude; /* X0 half peak-to-peak normal to the beat's net displacement (L) */
    double amplitude;         /* tip half peak-to-peak across the head axis, body frame (L) */
    double wavenumber;        /* waves per L, > 0 for waves travelling base to tip */
    double *mean_abs_curvature; /* [n_curvature] time-averaged |kappa| at s_j = j/Q, j = 0..Q
                                   (model.md 0 D10 for the ends); owned */
    size_t n_curvature;       /* Q + 1 */
    int beat_class;           /* arch_beat_class */
    double periodicity_residual; /* max body-frame shape difference between consecutive averaged
                                    beats at equal phase (rad) */
    double period_change;     /* max relative period change between consecutive averaged beats */
    size_t beats_simulated;   /* complete beats in the record */
    size_t beats_averaged;    /* N: beats the metrics average over (<= stable_beats) */
    int stop_reason;          /* arch_stop_reason, as passed in */
    double t_begin, t_end;    /* the averaged window [first, last crossing] (tau_d); NaN if none */
    arch_casa casa;           /* CASA kinematics of the head track */
    arch_beat_series per_beat; /* every complete beat (owned) */
} arch_metrics;

void arch_metrics_init(arch_metrics *m);
void arch_metrics_fini(arch_metrics *m); /* accepts NULL */
/* Compute the metrics of s (borrowed) over its final min(stable_beats, beats found) beats, with
 * opts (NULL = defaults) and the run's stop reason (recorded; no_beat forces beating = 0).
 * Returns ARCH_OK, ARCH_EINVAL (fewer than 2 samples, Q < 2, bad opts) or ARCH_ENOMEM;
 * *out is reset on every call. */
arch_status arch_metrics_compute(const arch_samples *s, const arch_beat_opts *opts,
                                 arch_stop_reason stop, arch_metrics *out, arch_error *err);

/* The same metrics over the beats that end with complete beat `beats` (1-based, counted from
 * the start of the record) instead of the record's final beats: the window is beats
 * beats - N + 1 .. beats, N = min(stable_beats, beats). Two runs of one scene from one initial
 * shape pass through the same transient, so comparing them over the same beats removes the part
 * of their difference that comes from stopping at different beats (docs/accuracy.md).
 * ARCH_EINVAL (field "beats") if the record has fewer complete beats or beats = 0; otherwise as
 * arch_metrics_compute. */
arch_status arch_metrics_at_beat(const arch_samples *s, const arch_beat_opts *opts, size_t beats,
                                 arch_stop_reason stop, arch_metrics *out, arch_error *err);

/* Two reading helpers of a sampled trajectory, for the renderers (src/render) and the tests:
 * the index i with t[i] <= tq < t[i+1], clamped to [0, n-2] (n >= 2; t strictly increasing),
 * and the value at joint position u = s Q in [0, Q] of an interior-joint row v[0..Q-2] (v[j-2]
 * at joint j, s_j = (j-1)/Q) with the model.md 0 D10 ends v(0) := v_2, v(Q) := 0, linear in
 * between. */
size_t arch_an_interval(const double *t, size_t n, double tq);
double arch_an_profile(const double *v, size_t Q, double u);
/* ============================ end of Analysis: beat detection, metrics ======================= */

/* Result of one run (declared above as arch_result). Owned by the caller: arch_result_init,
 * filled by arch_sim_run / arch_run, released by arch_result_fini. */
struct arch_result {
    arch_status status;     /* ARCH_OK or the failure that ended the run */
    arch_error error;       /* detail when status != ARCH_OK */
    double t_final;         /* time reached */
    arch_samples samples;   /* always the samples up to the failure */
    double *z_final;        /* [n_state] last state (continuation), owned */
    size_t n_state;
    arch_cost cost;
    arch_diagnostics diag;
    int stop_reason;        /* arch_stop_reason */
    arch_metrics metrics;   /* of the final stable beats (computed for every run, also partial) */
};


#ifdef __cplusplus
}
#endif
#endif /* ARCH_H */
