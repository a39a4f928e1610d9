/*
 * linalg.c — the engine's thin layer over LAPACK/BLAS (OpenBLAS): dense LU, solves, products
 * and the condition estimate. All matrices are column-major. LAPACK's info is translated into
 * arch_status here, at the boundary.
 */
#include <math.h>
#include <stdio.h>

#include "arch_int.h"

/* Fortran LAPACK/BLAS (gfortran ABI: hidden size_t lengths for character arguments). */
extern void dgetrf_(const int *m, const int *n, double *a, const int *lda, int *ipiv, int *info);
extern void dgetrs_(const char *trans, const int *n, const int *nrhs, const double *a,
                    const int *lda, const int *ipiv, double *b, const int *ldb, int *info, size_t);
extern void dgecon_(const char *norm, const int *n, const double *a, const int *lda,
                    const double *anorm, double *rcond, double *work, int *iwork, int *info, size_t);
extern double dlange_(const char *norm, const int *m, const int *n, const double *a, const int *lda,
                      double *work, size_t);
extern void dgemm_(const char *ta, const char *tb, const int *m, const int *n, const int *k,
                   const double *alpha, const double *a, const int *lda, const double *b,
                   const int *ldb, const double *beta, double *c, const int *ldc, size_t, size_t);

arch_status arch_lu_factor(double *A, size_t n, size_t lda, int *ipiv, arch_error *err)
{
    int nn = (int)n, ld = (int)lda, info = 0;
    dgetrf_(&nn, &nn, A, &ld, ipiv, &info);
    if (info != 0) {
        if (err) {
            err->code = ARCH_ESINGULAR;
            err->foreign = info;
            if (info > 0)
                snprintf(err->message, sizeof err->message,
                         "LU factorisation: exactly zero pivot %d of a %zu x %zu system", info, n, n);
            else
                snprintf(err->message, sizeof err->message,
                         "LU factorisation: illegal argument %d (n = %zu)", -info, n);
        }
        return info > 0 ? ARCH_ESINGULAR : ARCH_EINTERNAL;
    }
    return ARCH_OK;
}

void arch_lu_apply(const double *LU, size_t n, size_t lda, const int *ipiv, double *B, size_t nrhs,
                   size_t ldb)
{
    if (nrhs == 0)
        return;
    int nn = (int)n, ld = (int)lda, nr = (int)nrhs, lb = (int)ldb, info = 0;
    dgetrs_("N", &nn, &nr, LU, &ld, ipiv, B, &lb, &info, 1);
}

arch_status arch_lu_solve(double *A, size_t n, double *B, size_t nrhs, int *ipiv, arch_error *err)
{
    arch_status rc = arch_lu_factor(A, n, n, ipiv, err);
    if (rc == ARCH_OK)
        arch_lu_apply(A, n, n, ipiv, B, nrhs, n);
    return rc;
}

double arch_norm1(const double *A, size_t m, size_t n, size_t lda)
{
    int mm = (int)m, nn = (int)n, ld = (int)lda;
    return dlange_("1", &mm, &nn, A, &ld, NULL, 1);
}

double arch_lu_rcond(const double *LU, size_t n, size_t lda, double anorm, double *work, int *iwork)
{
    int nn = (int)n, ld = (int)lda, info = 0;
    double rcond = 0.0;
    dgecon_("1", &nn, LU, &ld, &anorm, &rcond, work, iwork, &info, 1);
    return info == 0 ? rcond : NAN;
}

void arch_gemm(int ta, int tb, size_t m, size_t n, size_t k, double alpha, const double *A,
               size_t lda, const double *B, size_t ldb, double beta, double *C, size_t ldc)
{
    if (m == 0 || n == 0)
        return;
    int mm = (int)m, nn = (int)n, kk = (int)k, la = (int)lda, lb = (int)ldb, lc = (int)ldc;
    dgemm_(ta ? "T" : "N", tb ? "T" : "N", &mm, &nn, &kk, &alpha, A, &la, B, &lb, &beta, C, &lc, 1,
           1);
}
