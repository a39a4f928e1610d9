/*
 * arch_int.h — engine-internal declarations shared between the engine's .c files and its unit
 * tests. Nothing outside src/engine and tests/ includes this header.
 */
#ifndef ARCH_INT_H
#define ARCH_INT_H

#include "arch.h"

#define ARCH_PI 3.14159265358979323846

/* The assembly's vectorised loops, compiled also for AVX2 and chosen at load time (GCC's
 * function multi-versioning). AVX2 brings no FMA and the engine keeps -ffp-contract=off, so both
 * versions compute the same values. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define ARCH_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define ARCH_VECTOR_CLONES
#endif

/* ---- scene.c ---------------------------------------------------------------------------- */
/* Index (1-based) of the last joint that carries an active moment [model.md 0 D2]. */
size_t arch_scene_j_ell(const arch_scene *sc);

/* ---- kernels.c: regularised stokeslets (model.md 3.1, 3.2) ------------------------------- */
/* S = regularised stokeslet at separation r (field minus source), 3x3 row-major, with 1/(8 pi). */
void arch_stokeslet(const double r[3], double eps, double S[9]);
/* D = integral of the stokeslet over the in-plane segment with centre xc, tangent angle theta and
 * half-length h, at field point x; velocity = D f for a uniform force per length f. Row-major. */
void arch_segment_integral(const double xc[3], double theta, double h, double eps,
                           const double x[3], double D[9]);
/* The same for the segment (centre (xc, yc, 0), tangent (c, s) = (cos, sin) theta, half-length
 * h) at n field points in the beat plane (x[k], y[k], 0), in-plane block only, SUBTRACTED from
 * two interleaved columns: colx[2k] -= D_00, colx[2k+1] -= D_10, coly[2k] -= D_01,
 * coly[2k+1] -= D_11. Equal to arch_segment_integral up to rounding. */
void arch_segment_plane_sub(double xc, double yc, double c, double s, double h, double eps,
                            const double *x, const double *y, size_t n, double *colx,
                            double *coly);
/* The same at n field points xyz (interleaved x, y, z), the force in the plane: colx[3k + i] =
 * D_i0, coly[3k + i] = D_i1 (i = 0, 1, 2), written. */
void arch_segment_cols(double xc, double yc, double c, double s, double h, double eps,
                       const double *xyz, size_t n, double *colx, double *coly);

/* ---- head.c: cube-sphere points and NEAREST (model.md 2.2, 3.3) --------------------------- */
typedef struct {
    size_t nf, nq;   /* force (collocation) and quadrature point counts */
    double *xf;      /* [3 nf] force points, interleaved x,y,z, body frame */
    double *yq;      /* [3 nq] quadrature points */
    size_t *nu;      /* [nq] nearest force point of each quadrature point */
    double *count;   /* [nf] c_n = number of quadrature points of force point n */
    double *lever;   /* [2 nf] sum over those quadrature points of (Y_x, Y_y) (moment lever) */
    double area;     /* ellipsoid surface area */
    /* Mirror reduction about the beat plane z = 0 (model.md 3.5), set by arch_head_geom_mirror:
     * the unknowns are the strengths of the upper points (z > 0) only; an image point carries
     * (g_x, g_y, -g_z) of its partner. */
    int mirrored;
    size_t nu_f;     /* force points carrying unknowns: nf, or nf/2 when mirrored */
    size_t *col;     /* [nf] unknown block of force point n */
    double *zsign;   /* [nf] +1, or -1 for an image point */
    double *xu;      /* [3 nu_f] the force points carrying unknowns (collocation points) */
    /* The quadrature points ordered by unknown block (stable), for arch_nearest_plane; set by
     * arch_head_geom_plane after any mirror reduction. */
    double *px, *py, *pz, *psz; /* [nq] Y_x, Y_y, -Y_z and zsign of the point's force point */
    size_t *pofs;               /* [nu_f + 1] block b holds sorted points pofs[b] .. pofs[b+1]-1 */
} arch_head_geom;

/* 6 n^2 unit-sphere points, interleaved, in the NEAREST reference order. */
void arch_cube_sphere(size_t n, double *pts);
/* Points scaled by axes and shifted by centre; nearest-neighbour map; counts; levers. */
arch_status arch_head_geom_build(arch_head_geom *g, size_t nf_face, size_t nq_face,
                                 const double axes[3], const double centre[3]);
void arch_head_geom_fini(arch_head_geom *g);
/* Pair every point with its mirror image in z = 0 and switch the operator to the half set.
 * ARCH_EINVAL if a point lies on the plane, has no image, or the nearest-neighbour map is not
 * mirror-symmetric (ties). */
arch_status arch_head_geom_mirror(arch_head_geom *g, arch_error *err);
/* A (column-major, leading dimension lda): rows rows_per_point*ncol (velocity components 0..rows-1
 * at each field point xcol[a]), columns 3 nu_f (strength components of each unknown block). */
void arch_nearest_operator(const arch_head_geom *g, double eps, const double *xcol, size_t ncol,
                           int rows_per_point, double *A, size_t lda);
/* Order the quadrature points by unknown block (call after arch_head_geom_mirror, if any). */
arch_status arch_head_geom_plane(arch_head_geom *g);
/* arch_nearest_operator with rows_per_point = 2 at n field points in the beat plane
 * (x[a], y[a], 0), bit for bit, loops ordered for the vectoriser; acc: 5 n scratch. */
void arch_nearest_plane(const arch_head_geom *g, double eps, const double *x, const double *y,
                        size_t n, double *A, size_t lda, double *acc);
/* Exact resistance of an ellipsoid with semi-axes a (mu = 1) from the ellipsoid integrals
 * (model.md 6.3): Rt[i] translation along e_i, Rr[i] rotation about e_i. */
void arch_ellipsoid_resistance(const double a[3], double Rt[3], double Rr[3]);
/* Rigid-body resistance of the point set alone (centred body, mu = 1): F[i] = drag for unit
 * translation along e_i, Mrot[i] = torque for unit rotation about e_i (through the origin). */
arch_status arch_nearest_resistance(const arch_head_geom *g, double eps, double F[3],
                                    double Mrot[3], arch_error *err);

/* ---- linalg.c: LAPACK/BLAS at the boundary ------------------------------------------------ */
arch_status arch_lu_factor(double *A, size_t n, size_t lda, int *ipiv, arch_error *err);
void arch_lu_apply(const double *LU, size_t n, size_t lda, const int *ipiv, double *B, size_t nrhs,
                   size_t ldb);
arch_status arch_lu_solve(double *A, size_t n, double *B, size_t nrhs, int *ipiv, arch_error *err);
double arch_norm1(const double *A, size_t m, size_t n, size_t lda);
/* Reciprocal condition number in the 1-norm from an LU; work[4n], iwork[n]. */
double arch_lu_rcond(const double *LU, size_t n, size_t lda, double anorm, double *work, int *iwork);
/* C = alpha op(A) op(B) + beta C (ta/tb non-zero: transpose). */
void arch_gemm(int ta, int tb, size_t m, size_t n, size_t k, double alpha, const double *A,
               size_t lda, const double *B, size_t ldb, double beta, double *C, size_t ldc);

/* ---- model.c: the elastohydrodynamic system (model.md 2, 5, 7.3) -------------------------- */
typedef struct {
    double max_force_imbalance;  /* max |total hydrodynamic force| seen at an RHS */
    double max_moment_imbalance; /* max |total z-moment about X0| */
    double min_dist_flag;        /* min distance between non-neighbouring flagellum points */
    double min_dist_head;        /* min distance from a flagellum midpoint (s > delta) to the head */
    double last_force_imbalance; /* the same at the last RHS */
    double last_moment_imbalance;
    double acc_force_imbalance;  /* max of last_force_imbalance read after each accepted step */
    double acc_moment_imbalance;
    double anorm;                /* 1-norm of the reduced system (set by arch_model_rcond) */
    int contact;                 /* 1 if repulsion acted at the last RHS */
    long rep_pairs;              /* repulsion pair distances evaluated (cost of the effect) */
    int last_fail;               /* reason of the last recoverable RHS failure (ARCH_ESINGULAR,
                                  * ARCH_ENONFINITE) or ARCH_OK */
} arch_model_diag;

typedef struct {
    /* sizes and constants */
    size_t Q, P, J_ell, nz, n, nh;
    double ds, S4, M, kappa_c, kappa_c_neg;
    int local, clamped;    /* effects: local hydrodynamics, clamped anchor */
    double xi_par, xi_perp; /* resistive-force coefficients (local) */
    double head_R[3];      /* exact head resistance: translation e1, e2, rotation e3 (local) */
    double t_mark;         /* timing scratch */
    double eps_f, eps_h;
    int active, has_head, repulsion;
    double rep_A, rep_B, rep_cut;
    size_t rep_excl;       /* exclusion window in whole segments (midpoint, segment) */
    int rep_segment;       /* params.rep_distance = segment */
    int rep_quad;          /* params.rep_distance = quadrature (repulsion.c) */
    double rep_w;          /* head repulsion weight per quadrature point (midpoint, segment) */
    double rep_rhoH;       /* head repulsion weight per unit area (quadrature) */
    double rep_delta;      /* exclusion window in arclength (quadrature) */
    double rep_phic, rep_dphic; /* phi and phi' at the cut-off (the shift) */
    double rep_g8x[8], rep_g8w[8]; /* 8-point Gauss-Legendre on [-1, 1] */
    size_t rep_no;         /* outer Gauss nodes per segment */
    double *rep_xo, *rep_wo; /* [rep_no] outer nodes and weights on [0, 1] */
    double *rep_fs;        /* [3Q] per segment: repulsion force and z-moment about X0 */
    double *rep_dfs;       /* [3Q Q + 3Q] their derivatives in alpha, and suffix sums */
    double *rep_t;         /* [2Q] unit tangents (cos, sin of alpha) */
    double head_a3;        /* head semi-axis normal to the beat plane */
    double head_reach;     /* max semi-axis, for the head repulsion early-out */
    double head_centre[2]; /* body-frame head centre */
    double head_a1, head_a2; /* in-plane semi-axes */
    double *E;             /* [Q+1] stiffness at joints 1..Q+1 */
    double *wI;            /* [(Q-1) x P] I_j = sum_p wI[(j-2) + p] m_p (column-major) */
    /* head constants (body frame) */
    arch_head_geom head;
    double *H;             /* [nh x nh] S_hh^{-1} (the LU while build_head runs) */
    int *Hpiv;
    double *GK;            /* [nh x 3] S_hh^{-1} K_h */
    double *crow;          /* [3 x nh] rows C_x, C_y, L_h (force and moment of the strengths) */
    double CG[9];          /* [3 x 3] crow GK, column-major */
    /* workspaces, allocated once */
    double *jx, *jy, *mx, *my, *alpha;
    double *ca, *sa;       /* [Q] cos, sin alpha_k */
    double *hacc;          /* [5 Q] arch_nearest_plane scratch */
    double *xmid3;         /* [3 Q] midpoints as 3-vectors */
    double *Dhf;           /* [nh x 2Q] D_hf */
    double *Sfh;           /* [2Q x nh] */
    double *SG;            /* [2Q x 3] Sfh GK */
    double *SH;            /* [(3 + 2Q) x nh] rows -crow S_hh^{-1} (constant), S_fh S_hh^{-1} */
    double *A;             /* [n x n] reduced system, then its LU */
    int *piv;
    double *u;             /* [n] solution / right-hand side */
    double *frep;          /* [2Q] repulsion force per length at midpoints */
    double *brep;          /* repulsion moments, and a copy for the Jacobian */
    double *brep2;
    double *Bj;            /* [n x (Q+P)] Jacobian right-hand sides */
    double *gvec;          /* [nh] head strengths (diagnostics) */
    double *zfact;         /* [nz] state whose LU A holds */
    int fact_valid;
    double *work;          /* [4n] dgecon */
    int *iwork;            /* [n] */
    arch_model_diag diag;
    arch_cost *cost;       /* borrowed: statistics accumulate here */
    arch_error *err;       /* borrowed: where callbacks write the reason for failing */
} arch_model;

arch_status arch_model_init(arch_model *mo, const arch_scene *sc, arch_cost *cost, arch_error *err);
void arch_model_fini(arch_model *mo);
/* zdot = F(z). Returns 0, >0 (recoverable: singular system or non-finite), <0 fatal. */
int arch_model_rhs(arch_model *mo, const double *z, double *zdot);
/* Structured Jacobian (model.md 7.3) at z into J (column-major nz x nz). Same return codes. */
int arch_model_jac(arch_model *mo, const double *z, double *J, size_t ldj);
/* Initial state z0[nz] for the scene (model.md 0 D9). */
arch_status arch_model_initial_state(const arch_model *mo, const arch_scene *sc, double *z0,
                                     arch_error *err);
/* Repulsion (repulsion.c, model.md 5): constants and workspaces; head weights once the head's
 * area is known; moments about joints 2..Q into brep (returns 1 if any force acted). */
arch_status arch_repulsion_init(arch_model *mo, const arch_scene *sc);
void arch_repulsion_head_weights(arch_model *mo, const arch_scene *sc);
void arch_repulsion_fini(arch_model *mo);
int arch_repulsion_moments(arch_model *mo, double *brep);
/* The quadrature repulsion at the current geometry; with B != NULL also adds d brep/d theta to
 * rows 0..Q-2, columns 0..Q-1 of B (leading dimension ldb). */
int arch_rep_quadrature(arch_model *mo, double *brep, double *B, size_t ldb);
/* Building blocks, exposed for the unit tests: the force at p = X - R from the piece [ta, tb]
 * of the segment R + tau v, with derivatives in X and v; the head force at a body-frame point
 * of the beat plane with its gradient; closest points of two segments. */
void arch_rep_line(const arch_model *mo, double px, double py, double vx, double vy, double ta,
                   double tb, int grad, double I[2], double GX[4], double GV[4]);
int arch_rep_head(const arch_model *mo, double x, double y, double F[2], double G[4]);
void arch_segment_closest(double px, double py, double ux, double uy, double qx, double qy,
                          double vx, double vy, double *s_out, double *t_out);
/* Self-contact check on lab-frame joint positions x, y (Q+1, from arch_model_positions) of state
 * z: two segments at least two apart that properly cross (the curve passes through itself), or
 * a segment beyond the repulsion window with a point inside the head's outline in the beat plane
 * (the curve passes into the head). Touching or near approach is not contact. Returns 1 and a
 * description in msg, else 0. */
int arch_model_contact(const arch_model *mo, const double *z, const double *x, const double *y,
                       char *msg, size_t len);
/* Fold the minimum distances of the configuration (x, y from arch_model_positions) into diag:
 * non-neighbouring flagellum points (window delta) and flagellum midpoints beyond delta to the
 * head's quadrature points. O(Q^2 + Q N_q); called per stored sample, not per RHS. */
void arch_model_track_distances(arch_model *mo, const double *z, const double *x, const double *y);
/* Joint positions in the lab frame from a state. x, y have Q+1 entries. */
void arch_model_positions(const arch_model *mo, const double *z, double *x, double *y);
/* Reciprocal 1-norm condition estimate (dgecon) of the last factorised reduced system. */
double arch_model_rcond(arch_model *mo);
/* The calendar clock in seconds (C11 timespec_get, TIME_UTC; it jumps when the system time is
 * set): the run loop's fallback when the caller gives no arch_callbacks.clock, and the cost
 * breakdown's timers. */
double arch_wall_clock(void);
/* Stiffness E(s) of the scene (model.md 1). */
double arch_stiffness_at(const arch_scene *sc, double s);
/* CVODE's error weights for the state y[nz] of a model with Q segments (model.md 0 D6, departed
 * from for m when nu->m_scale > 0): X0 and theta 1/(rtol min(|y_i|, 1) + atol); the active
 * moments 1/(rtol m_scale + atol), or like theta when m_scale is 0. */
void arch_error_weights(const arch_numerics *nu, size_t Q, size_t nz, const double *y, double *w);
/* ARCH rate law at one node (model.md 1, 2.6): sgn(0) = 0, H(0) = 0. */
double arch_law_rate(double m, double kappa, double kappa_c);

#endif
