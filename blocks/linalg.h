/*
 * linalg.h - small dense matrices for the estimator blocks (kalman, uio): row-major, sizes the
 * caller bounds, no allocation, C standard library and libm only. The solvers return 0 on
 * success and -1 when the matrix is singular or not positive definite (to working precision).
 */
#ifndef FDI_BLOCKS_LINALG_H
#define FDI_BLOCKS_LINALG_H

/* The largest dimension (states, inputs, outputs) the solvers below take. */
#define FDI_LINALG_MAX 16

/* C (r x c) = A (r x k) B (k x c); C must not alias A or B. */
void fdi_mat_mul(const double *A, const double *B, double *C, int r, int k, int c);
/* C (r x c) = A (r x k) B' (B is c x k). */
void fdi_mat_mul_bt(const double *A, const double *B, double *C, int r, int k, int c);
/* M = (M + M') / 2, n x n: keeps a covariance symmetric against rounding. */
void fdi_mat_symmetrise(double *M, int n);

/* L L' = S (n x n symmetric positive definite), L lower triangular (its upper part zeroed). */
int fdi_chol(const double *S, double *L, int n);
/* b := L^-1 b, and b := L'^-1 b, for L from fdi_chol. */
void fdi_chol_forward(const double *L, double *b, int n);
void fdi_chol_backward(const double *L, double *b, int n);

/* Solves A X = B (A n x n, overwritten by its LU factors; B n x c, overwritten by X) with
 * partial pivoting. */
int fdi_lu_solve(double *A, double *B, int n, int c);

/* The stabilising solution P of the filter's discrete algebraic Riccati equation
 *   P = A P A' - A P C' (C P C' + R)^-1 C P A' + Q        (A n x n, C p x n, Q n x n, R p x p)
 * by the structure-preserving doubling algorithm (quadratic convergence), checked by its
 * residual (init only: its work arrays are on the stack). -1: no stabilising solution found
 * (for example (A, C) not detectable), or R not positive definite. */
int fdi_dare_filter(const double *A, const double *C, const double *Q, const double *R, int n,
                    int p, double *P);

/* The solution of the discrete Lyapunov equation P = F P F' + W (F n x n stable, W n x n) by
 * doubling. -1: F is not stable (the sum does not converge). */
int fdi_dlyap(const double *F, const double *W, int n, double *P);

/* E = exp(M) (n x n) by scaling and squaring of a Taylor series, to working precision for the
 * small, well-scaled matrices of a model's discretisation (the exact zero-order hold of
 * x' = A x + B u is the top rows of exp([A B; 0 0] Ts)). -1: n out of range or M not finite. */
int fdi_expm(const double *M, double *E, int n);

#endif
