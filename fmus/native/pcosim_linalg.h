/* Small dense real linear algebra for the native pcosim models (C99, libm only).
 *
 * Matrices are row-major arrays of double with explicit dimensions: element (i, j) of an
 * m x n matrix A is A[i * n + j]. No function keeps state between calls or allocates
 * memory by itself: scratch space is passed in, or taken from a PcAlloc (the *_a
 * variants), so calls on different data are independent and thread-safe.
 */
#ifndef PCOSIM_LINALG_H
#define PCOSIM_LINALG_H

#include <stddef.h>

#include "pcosim_model.h"

/* C = A B with A m x k, B k x n, C m x n; C must not overlap A or B. */
void pc_matmul(int m, int k, int n, const double *A, const double *B, double *C);

/* y = A x with A m x n; y must not overlap A or x. */
void pc_matvec(int m, int n, const double *A, const double *x, double *y);

/* The 1-norm (largest column sum of absolute values) of the m x n matrix A; NaN if an
 * element is NaN. */
double pc_norm1(int m, int n, const double *A);

/* LU factorisation with partial pivoting of the n x n matrix A, in place: P A = L U with L
 * unit lower triangular (below the diagonal) and U upper triangular; piv[i] is the row
 * swapped with row i at stage i. Returns 0, or k + 1 if the pivot of stage k is zero or not
 * finite (the factors are then unusable). */
int pc_lu_factor(int n, double *A, int *piv);

/* Solve A X = B in place (B n x nrhs, overwritten by X) with the factors of pc_lu_factor. */
void pc_lu_solve(int n, const double *LU, const int *piv, int nrhs, double *B);

/* Solve A X = B (A n x n, B n x nrhs overwritten by X); A is overwritten by its factors.
 * Returns as pc_lu_factor (B unchanged on failure). */
int pc_solve(int n, double *A, int *piv, int nrhs, double *B);

/* The number of doubles of scratch pc_expm needs for an n x n matrix (as a constant
 * expression, for fixed-size arrays: PC_EXPM_WORK(n)). */
#define PC_EXPM_WORK(n) (8 * (n) * (n) + (n))
size_t pc_expm_work_size(int n);

/* E = exp(A) for the n x n matrix A: the [m/m] Pade approximant of degree m = 3, 5, 7, 9 or
 * 13 chosen by the 1-norm, with scaling and squaring for degree 13 (Higham, SIAM J. Matrix
 * Anal. Appl. 26 (2005) 1179-1193, Algorithm 2.3), after an exact balancing by powers of 2
 * that is kept only if it lowers the 1-norm. work holds pc_expm_work_size(n) doubles, piv n
 * ints; E must not overlap A or work. Returns 0, or nonzero (E filled with NaN) if A is not
 * finite or the Pade denominator cannot be factorised. */
int pc_expm(int n, const double *A, double *E, double *work, int *piv);

/* pc_expm with its scratch taken from mem (and given back). Returns 0, nonzero on failure
 * (also when the memory cannot be had; E is then filled with NaN). */
int pc_expm_a(const PcAlloc *mem, int n, const double *A, double *E);

#endif
