/*
 * lsolver.h — CVODE's linear solver over LAPACK (lsolver.c). Engine-internal.
 */
#ifndef ARCH_LSOLVER_H
#define ARCH_LSOLVER_H

#include <stddef.h>

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

/* A direct solver for CVODE's dense Newton matrix (nz-square): LU by LAPACK; when the rows from
 * nt on are diagonal (the structured Jacobian's m rows) only the leading nt block is factorised.
 * NULL when out of memory. */
SUNLinearSolver arch_lsolver_create(SUNContext ctx, size_t nz, size_t nt);

/* Replace the copy, clone and I + cA operations of the dense matrix A (an nz-square
 * SUNDenseMatrix given to CVODE) by equal ones that vectorise; clones carry them too. */
void arch_lsolver_matrix_ops(SUNMatrix A);

#endif
