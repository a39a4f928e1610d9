/*
 * arch_int.h — engine-internal declarations shared between the engine's .c files and its unit
 * tests. Nothing outside src/engine and tests/ includes this header.
 */
#ifndef ARCH_INT_H
#define ARCH_INT_H

#include "arch.h"

#define ARCH_PI 3.14159265358979323846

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

/* ---- head.c: cube-sphere points and NEAREST (model.md 2.2, 3.3) --------------------------- */
typedef struct {
    size_t nf, nq;   /* force (collocation) and quadrature point counts */
    double *xf;      /* [3 nf] force points, interleaved x,y,z, body frame */
    double *yq;      /* [3 nq] quadrature points */
    size_t *nu;      /* [nq] nearest force point of each quadrature point */
    double *count;   /* [nf] c_n = number of quadrature points of force point n */
    double *lever;   /* [2 nf] sum over those quadrature points of (Y_x, Y_y) (moment lever) */
    double area;     /* ellipsoid surface area */
} arch_head_geom;

/* 6 n^2 unit-sphere points, interleaved, in the NEAREST reference order. */
void arch_cube_sphere(size_t n, double *pts);
/* Points scaled by axes and shifted by centre; nearest-neighbour map; counts; levers. */
arch_status arch_head_geom_build(arch_head_geom *g, size_t nf_face, size_t nq_face,
                                 const double axes[3], const double centre[3]);
void arch_head_geom_fini(arch_head_geom *g);
/* A (column-major, leading dimension lda): rows rows_per_point*ncol (velocity components 0..rows-1
 * at each field point xcol[a]), columns 3 nf (strength components of each force point). */
void arch_nearest_operator(const arch_head_geom *g, double eps, const double *xcol, size_t ncol,
                           int rows_per_point, double *A, size_t lda);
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

#endif
