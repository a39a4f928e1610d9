/*
 * lsolver.c — CVODE's linear solver for the Newton matrix M = I - gamma J: LAPACK (OpenBLAS)
 * instead of SUNDIALS' unblocked dense LU, which Debian's SUNDIALS offers as its only dense
 * solver (it is built without the LAPACK ones).
 *
 * DESIGN. The state is z = [X0, theta_1..Q, m_1..P]. With the structured Jacobian the ARCH law
 * makes each m row of J diagonal (its Heaviside has zero derivative almost everywhere,
 * model.md 7.3), so M is block upper triangular,
 *     M = [ M_tt  M_tm ]      rows/columns t = X0 and theta (2 + Q), m = the P moments,
 *         [  0    D_m  ]      D_m diagonal,
 * and M x = b is x_m = b_m / D_m, then M_tt x_t = b_t - M_tm x_m: an LU of the (2 + Q)-square
 * block instead of the whole nz-square matrix. Setup checks the structure on the matrix it is
 * given (the m rows off the diagonal exactly zero) and falls back to the LU of all of M when it
 * does not hold (CVODE's difference-quotient Jacobian, numerics.jacobian = fd).
 */
#include <stdlib.h>
#include <string.h>

#include <sundials/sundials_linearsolver.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "arch_int.h"
#include "lsolver.h"

typedef struct {
    size_t nz, nt;  /* whole system; the leading block that the structure leaves to factorise */
    int *piv;       /* [nz] */
    int blocked;    /* the last setup factorised the leading block only */
    long last_flag;
} lsol;

#define LSOL(S) ((lsol *)(S)->content)

static SUNLinearSolver_Type ls_type(SUNLinearSolver S)
{
    (void)S;
    return SUNLINEARSOLVER_DIRECT;
}

static SUNLinearSolver_ID ls_id(SUNLinearSolver S)
{
    (void)S;
    return SUNLINEARSOLVER_CUSTOM;
}

static int ls_init(SUNLinearSolver S)
{
    LSOL(S)->last_flag = 0;
    return SUNLS_SUCCESS;
}

/* 1 if rows nt..nz-1 of the column-major M vanish off the diagonal and the diagonal does not.
 * Each column's test is a branch-free reduction (vectorised), its diagonal entry left out. */
static int block_triangular(const double *M, size_t nz, size_t nt)
{
    for (size_t c = 0; c < nz; ++c) {
        const double *col = M + c * nz;
        const size_t d = c < nt ? nz : c; /* the diagonal's row, if in rows nt.. */
        int nonzero = 0;
        for (size_t r = nt; r < d; ++r)
            nonzero |= col[r] != 0.0;
        for (size_t r = d + 1; r < nz; ++r)
            nonzero |= col[r] != 0.0;
        if (nonzero)
            return 0;
    }
    for (size_t r = nt; r < nz; ++r)
        if (M[r + r * nz] == 0.0)
            return 0;
    return 1;
}

static int ls_setup(SUNLinearSolver S, SUNMatrix A)
{
    lsol *ls = LSOL(S);
    double *M = SUNDenseMatrix_Data(A);
    ls->blocked = ls->nt < ls->nz && block_triangular(M, ls->nz, ls->nt);
    const size_t nf = ls->blocked ? ls->nt : ls->nz;
    arch_error err;
    arch_error_clear(&err);
    if (arch_lu_factor(M, nf, ls->nz, ls->piv, &err) != ARCH_OK) {
        ls->last_flag = err.foreign;
        return err.foreign > 0 ? SUNLS_LUFACT_FAIL : SUNLS_PACKAGE_FAIL_UNREC;
    }
    ls->last_flag = 0;
    return SUNLS_SUCCESS;
}

static int ls_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype tol)
{
    (void)tol;
    lsol *ls = LSOL(S);
    const size_t nz = ls->nz, nt = ls->nt;
    const double *M = SUNDenseMatrix_Data(A);
    double *xx = N_VGetArrayPointer(x);
    if (x != b)
        memcpy(xx, N_VGetArrayPointer(b), nz * sizeof(double));
    if (!ls->blocked) {
        arch_lu_apply(M, nz, nz, ls->piv, xx, 1, nz);
        ls->last_flag = 0;
        return SUNLS_SUCCESS;
    }
    for (size_t r = nt; r < nz; ++r)
        xx[r] /= M[r + r * nz];
    for (size_t c = nt; c < nz; ++c) {
        const double *col = M + c * nz, xc = xx[c];
        for (size_t r = 0; r < nt; ++r)
            xx[r] -= col[r] * xc;
    }
    arch_lu_apply(M, nt, nz, ls->piv, xx, 1, nz);
    ls->last_flag = 0;
    return SUNLS_SUCCESS;
}

static sunindextype ls_lastflag(SUNLinearSolver S)
{
    return (sunindextype)LSOL(S)->last_flag;
}

static int ls_space(SUNLinearSolver S, long *lrw, long *liw)
{
    *lrw = 0;
    *liw = (long)LSOL(S)->nz + 4;
    return SUNLS_SUCCESS;
}

static int ls_free(SUNLinearSolver S)
{
    if (!S)
        return SUNLS_SUCCESS;
    if (S->content) {
        free(LSOL(S)->piv);
        free(S->content);
        S->content = NULL;
    }
    SUNLinSolFreeEmpty(S);
    return SUNLS_SUCCESS;
}

/* ---- the Newton matrix's operations -------------------------------------------------------
 * CVODE forms M = I - gamma J at every set-up by SUNMatCopy (saved J into M, or a fresh J into
 * the saved copy) and SUNMatScaleAddI. SUNDIALS' dense versions run element by element, the
 * latter with the diagonal test inside its loop, which the compiler cannot vectorise (3 % of a
 * run's instructions at the fast preset). These do the same operations on every entry (a copy;
 * c a, then + 1 on the diagonal), so M is the same to the bit, in loops that vectorise. */
static int mat_same_shape(SUNMatrix A, SUNMatrix B)
{
    return SUNMatGetID(A) == SUNMATRIX_DENSE && SUNMatGetID(B) == SUNMATRIX_DENSE &&
           SUNDenseMatrix_Rows(A) == SUNDenseMatrix_Rows(B) &&
           SUNDenseMatrix_Columns(A) == SUNDenseMatrix_Columns(B);
}

static int mat_copy(SUNMatrix A, SUNMatrix B)
{
    if (!mat_same_shape(A, B))
        return SUNMAT_ILL_INPUT;
    memcpy(SUNDenseMatrix_Data(B), SUNDenseMatrix_Data(A),
           (size_t)SUNDenseMatrix_LData(A) * sizeof(double));
    return SUNMAT_SUCCESS;
}

static int mat_scale_add_identity(sunrealtype c, SUNMatrix A)
{
    const size_t m = (size_t)SUNDenseMatrix_Rows(A), n = (size_t)SUNDenseMatrix_Columns(A);
    double *a = SUNDenseMatrix_Data(A);
    for (size_t i = 0; i < m * n; ++i)
        a[i] *= c;
    for (size_t j = 0; j < n && j < m; ++j)
        a[j + j * m] += 1.0;
    return SUNMAT_SUCCESS;
}

static SUNMatrix mat_clone(SUNMatrix A)
{
    SUNMatrix B = SUNDenseMatrix(SUNDenseMatrix_Rows(A), SUNDenseMatrix_Columns(A), A->sunctx);
    if (B)
        arch_lsolver_matrix_ops(B);
    return B;
}

void arch_lsolver_matrix_ops(SUNMatrix A)
{
    A->ops->clone = mat_clone;
    A->ops->copy = mat_copy;
    A->ops->scaleaddi = mat_scale_add_identity;
}

SUNLinearSolver arch_lsolver_create(SUNContext ctx, size_t nz, size_t nt)
{
    SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
    if (!S)
        return NULL;
    lsol *ls = calloc(1, sizeof *ls);
    if (ls)
        ls->piv = malloc((nz ? nz : 1) * sizeof(int));
    if (!ls || !ls->piv) {
        if (ls)
            free(ls);
        SUNLinSolFreeEmpty(S);
        return NULL;
    }
    ls->nz = nz;
    ls->nt = nt;
    S->content = ls;
    S->ops->gettype = ls_type;
    S->ops->getid = ls_id;
    S->ops->initialize = ls_init;
    S->ops->setup = ls_setup;
    S->ops->solve = ls_solve;
    S->ops->lastflag = ls_lastflag;
    S->ops->space = ls_space;
    S->ops->free = ls_free;
    return S;
}
