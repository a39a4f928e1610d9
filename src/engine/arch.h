/*
 * arch.h — public interface of libarchsim_engine, the ARCH sperm-flagellum solver.
 *
 * The engine integrates the ARCH model (Gallagher, Kirkman-Brown & Smith, PNAS Nexus 2023) as
 * specified in shared/design/model.md: a planar, inextensible, tapered elastic flagellum driven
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

/* Bumped by hand whenever a change to the engine would change any result (cache invalidation). */
#define ARCH_MODEL_VERSION 1

/* ---------------------------------------------------------------------------------------------
 * Errors: one table generates the enum and arch_strerror().
 * ------------------------------------------------------------------------------------------- */
#define ARCH_STATUS_TABLE(X)                                                                      \
    X(ARCH_OK, "ok", "success")                                                                         \
    X(ARCH_EINVAL, "invalid", "invalid scene or argument")                                                   \
    X(ARCH_ENOMEM, "nomem", "out of memory")                                                               \
    X(ARCH_ECVODE, "cvode", "CVODE integrator failure")                                                    \
    X(ARCH_ESINGULAR, "singular", "singular elastohydrodynamic system")                                       \
    X(ARCH_ENONFINITE, "nonfinite", "non-finite value in the state")                                           \
    X(ARCH_ESTEPS, "step_budget", "step budget exhausted")                                                       \
    X(ARCH_EWALL, "wall_budget", "wall-clock budget exhausted")                                                  \
    X(ARCH_ECANCELED, "canceled", "canceled by the caller")                                                   \
    X(ARCH_ECONTACT, "self_contact", "self-contact: repulsion could not keep the flagellum apart")                \
    X(ARCH_EINTERNAL, "internal", "internal error")

typedef enum {
#define ARCH_X_ENUM(name, slug, msg) name,
    ARCH_STATUS_TABLE(ARCH_X_ENUM)
#undef ARCH_X_ENUM
        ARCH_STATUS_COUNT
} arch_status;

/* Fixed message for a status; never NULL. */
const char *arch_strerror(arch_status code);
/* Stable lower-case slug of a status ("cvode"), for JSON and job error codes. Never changes. */
const char *arch_status_name(arch_status code);

/* Caller-owned error record. */
typedef struct {
    arch_status code;
    int foreign;         /* CVODE flag, LAPACK info, ...; 0 if none */
    double t;            /* simulated time at failure, NaN if not applicable */
    char field[128];     /* JSON path of the offending scene field ("params.S"), or "" */
    char message[384];   /* one line of detail, no trailing newline */
} arch_error;

void arch_error_clear(arch_error *err);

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
    ARCH_ACTIVE_CONSTANT    /* m frozen at its initial value (static checks, model.md 6.6) */
} arch_active;
typedef enum { ARCH_STIFFNESS_TAPERED = 0, ARCH_STIFFNESS_UNIFORM } arch_stiffness;
typedef enum { ARCH_REP_HEAD_PER_POINT = 0, ARCH_REP_HEAD_AREA } arch_rep_head_weight;
typedef enum { ARCH_INITIAL_PARABOLA = 0, ARCH_INITIAL_PARABOLA_SECTION, ARCH_INITIAL_USER } arch_initial;
typedef enum { ARCH_JACOBIAN_STRUCTURED = 0, ARCH_JACOBIAN_FD } arch_jacobian;

typedef struct {
    double S;         /* swimming parameter (dimensionless), paper range 12..18 */
    double rho;       /* proximal/distal stiffness ratio (dimensionless) */
    double M;         /* active moment parameter (dimensionless) */
    double kappa_c;   /* critical curvature (dimensionless, per flagellum length) */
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
    size_t Q;          /* flagellum segments; multiple of 20 when the end piece is on */
    size_t head_nf;    /* cube-sphere subdivisions per face, head force points (6 n^2 points) */
    size_t head_nq;    /* cube-sphere subdivisions per face, head quadrature points */
    double eps_flag;   /* regularisation length of flagellum segments and repulsion */
    double eps_head;   /* regularisation length of head stokeslets */
    double rtol;       /* CVODE relative tolerance */
    double atol;       /* CVODE absolute tolerance (theta, m, X0) */
    int jacobian;      /* arch_jacobian */
    size_t max_order;  /* BDF maximum order 1..5 */
} arch_numerics;

typedef struct {
    double t_end;       /* simulated time at which the run stops (tau_d) */
    double output_dt;   /* spacing of the stored samples (tau_d) */
    double wall_budget; /* wall-clock seconds before the run stops with ARCH_EWALL; 0 = none */
    size_t max_steps;   /* CVODE step budget for the whole run; 0 = none */
    int initial;        /* arch_initial */
    double parabola_a;  /* y = a x^2 before rescaling to unit arclength [model.md 0 D9] */
    double m0;          /* initial active moment at every node (non-zero) */
} arch_run_opts;

/* User-supplied initial shape (run.initial = "user"). Owned by the scene. */
typedef struct {
    double *theta;   /* Q tangent angles, or NULL */
    size_t n_theta;
    double *m;       /* P initial active moments (nodes 2..J_ell), or NULL for m0 everywhere */
    size_t n_m;
    double x0[2];    /* joint position */
} arch_initial_shape;

typedef struct {
    arch_params params;
    arch_effects effects;
    arch_numerics numerics;
    arch_run_opts run;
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
} arch_progress;

/* Called after every accepted CVODE step (at most every progress_interval wall seconds) and at
 * the end. Return 0 to continue, non-zero to cancel (the run ends with ARCH_ECANCELED, the
 * samples so far kept). Runs on the caller's thread. */
typedef int (*arch_progress_fn)(void *user, const arch_progress *p);

typedef struct {
    arch_progress_fn progress;
    void *user;
    double progress_interval; /* wall seconds between calls; 0 = every step */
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
    long steps;             /* CVODE steps */
    long rhs_evals;         /* RHS evaluations (ours, including those CVODE asked for) */
    long jac_evals;         /* Jacobian evaluations */
    long lin_solves;        /* dense LU back-substitution calls (one per right-hand side) */
    long factorizations;    /* LU factorisations of the reduced system */
    long err_test_fails;
    long nonlin_conv_fails;
    long nonlin_iters;
    double last_step;       /* last step size */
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

typedef struct {
    arch_status status;     /* ARCH_OK or the failure that ended the run */
    arch_error error;       /* detail when status != ARCH_OK */
    double t_final;         /* time reached */
    arch_samples samples;   /* always the samples up to the failure */
    double *z_final;        /* [n_state] last state (continuation), owned */
    size_t n_state;
    arch_cost cost;
} arch_result;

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

/* Convenience: create, run, destroy. */
arch_status arch_run(const arch_scene *sc, const arch_callbacks *cb, arch_result *res);

/* Library version string ("0.1.0") and model version. */
const char *arch_version(void);
int arch_model_version(void);

#ifdef __cplusplus
}
#endif
#endif /* ARCH_H */
