/* linalg.c - small dense matrices for the estimator blocks (linalg.h). */
#include "linalg.h"

#include <math.h>
#include <string.h>

enum { MAX = FDI_LINALG_MAX };

void fdi_mat_mul(const double *A, const double *B, double *C, int r, int k, int c) {
  for (int i = 0; i < r; i++)
    for (int j = 0; j < c; j++) {
      double s = 0.0;
      for (int m = 0; m < k; m++) s += A[i * k + m] * B[m * c + j];
      C[i * c + j] = s;
    }
}

void fdi_mat_mul_bt(const double *A, const double *B, double *C, int r, int k, int c) {
  for (int i = 0; i < r; i++)
    for (int j = 0; j < c; j++) {
      double s = 0.0;
      for (int m = 0; m < k; m++) s += A[i * k + m] * B[j * k + m];
      C[i * c + j] = s;
    }
}

void fdi_mat_symmetrise(double *M, int n) {
  for (int i = 0; i < n; i++)
    for (int j = 0; j < i; j++) M[i * n + j] = M[j * n + i] = 0.5 * (M[i * n + j] + M[j * n + i]);
}

int fdi_chol(const double *S, double *L, int n) {
  for (int i = 0; i < n; i++)
    for (int k = 0; k < n; k++) {
      if (k > i) {
        L[i * n + k] = 0.0;
        continue;
      }
      double sum = S[i * n + k];
      for (int m = 0; m < k; m++) sum -= L[i * n + m] * L[k * n + m];
      if (i == k) {
        /* relative to the diagonal it started from: a pivot lost to rounding is not PD */
        if (!(sum > 1e-14 * fabs(S[i * n + i])) || !(sum > 0.0)) return -1;
        L[i * n + i] = sqrt(sum);
      } else {
        L[i * n + k] = sum / L[k * n + k];
      }
    }
  return 0;
}

void fdi_chol_forward(const double *L, double *b, int n) {
  for (int i = 0; i < n; i++) {
    double s = b[i];
    for (int m = 0; m < i; m++) s -= L[i * n + m] * b[m];
    b[i] = s / L[i * n + i];
  }
}

void fdi_chol_backward(const double *L, double *b, int n) {
  for (int i = n - 1; i >= 0; i--) {
    double s = b[i];
    for (int m = i + 1; m < n; m++) s -= L[m * n + i] * b[m];
    b[i] = s / L[i * n + i];
  }
}

int fdi_lu_solve(double *A, double *B, int n, int c) {
  double scale = 0.0;
  for (int i = 0; i < n * n; i++) scale = fmax(scale, fabs(A[i]));
  if (!(scale > 0.0)) return -1;
  for (int col = 0; col < n; col++) {
    int piv = col;
    for (int r = col + 1; r < n; r++)
      if (fabs(A[r * n + col]) > fabs(A[piv * n + col])) piv = r;
    if (!(fabs(A[piv * n + col]) > 1e-14 * scale)) return -1;
    if (piv != col) {
      for (int k = 0; k < n; k++) {
        double t = A[col * n + k];
        A[col * n + k] = A[piv * n + k], A[piv * n + k] = t;
      }
      for (int k = 0; k < c; k++) {
        double t = B[col * c + k];
        B[col * c + k] = B[piv * c + k], B[piv * c + k] = t;
      }
    }
    for (int r = col + 1; r < n; r++) {
      double f = A[r * n + col] / A[col * n + col];
      if (f == 0.0) continue;
      for (int k = col; k < n; k++) A[r * n + k] -= f * A[col * n + k];
      for (int k = 0; k < c; k++) B[r * c + k] -= f * B[col * c + k];
    }
  }
  for (int i = n - 1; i >= 0; i--)
    for (int k = 0; k < c; k++) {
      double s = B[i * c + k];
      for (int m = i + 1; m < n; m++) s -= A[i * n + m] * B[m * c + k];
      B[i * c + k] = s / A[i * n + i];
    }
  return 0;
}

static double max_abs(const double *M, int len) {
  double m = 0.0;
  for (int i = 0; i < len; i++) m = fmax(m, fabs(M[i]));
  return m;
}

static void transpose(const double *M, double *T, int r, int c) {
  for (int i = 0; i < r; i++)
    for (int j = 0; j < c; j++) T[j * r + i] = M[i * c + j];
}

/* The right-hand side of the filter Riccati equation at P, minus P: its residual. */
static double dare_residual(const double *A, const double *C, const double *Q, const double *R,
                            int n, int p, const double *P) {
  double AP[MAX * MAX], APAt[MAX * MAX], CP[MAX * MAX], S[MAX * MAX], L[MAX * MAX];
  double APCt[MAX * MAX], X[MAX * MAX];
  fdi_mat_mul(A, P, AP, n, n, n);
  fdi_mat_mul_bt(AP, A, APAt, n, n, n);
  fdi_mat_mul(C, P, CP, p, n, n);
  fdi_mat_mul_bt(CP, C, S, p, n, p);
  for (int i = 0; i < p * p; i++) S[i] += R[i];
  fdi_mat_mul_bt(AP, C, APCt, n, n, p); /* A P C' */
  if (fdi_chol(S, L, p) != 0) return INFINITY;
  /* X = S^-1 (A P C')' column by column: p x n */
  transpose(APCt, X, n, p);
  for (int j = 0; j < n; j++) {
    double col[MAX];
    for (int i = 0; i < p; i++) col[i] = X[i * n + j];
    fdi_chol_forward(L, col, p);
    fdi_chol_backward(L, col, p);
    for (int i = 0; i < p; i++) X[i * n + j] = col[i];
  }
  double res = 0.0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      double corr = 0.0;
      for (int m = 0; m < p; m++) corr += APCt[i * p + m] * X[m * n + j];
      res = fmax(res, fabs(APAt[i * n + j] - corr + Q[i * n + j] - P[i * n + j]));
    }
  return res;
}

int fdi_dare_filter(const double *A, const double *C, const double *Q, const double *R, int n,
                    int p, double *P) {
  if (n < 1 || n > MAX || p < 1 || p > MAX) return -1;
  double L[MAX * MAX], RiC[MAX * MAX];
  if (fdi_chol(R, L, p) != 0) return -1;
  /* The filter equation is the control one for (A', C'): A0 = A', G0 = C' R^-1 C, H0 = Q. */
  double Ak[MAX * MAX], Gk[MAX * MAX], Hk[MAX * MAX], W[MAX * MAX], X1[MAX * MAX], X2[MAX * MAX];
  double T[MAX * MAX], U[MAX * MAX];
  transpose(A, Ak, n, n);
  for (int j = 0; j < n; j++) { /* R^-1 C, column by column */
    double col[MAX];
    for (int i = 0; i < p; i++) col[i] = C[i * n + j];
    fdi_chol_forward(L, col, p);
    fdi_chol_backward(L, col, p);
    for (int i = 0; i < p; i++) RiC[i * n + j] = col[i];
  }
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      double s = 0.0;
      for (int m = 0; m < p; m++) s += C[m * n + i] * RiC[m * n + j];
      Gk[i * n + j] = s;
    }
  memcpy(Hk, Q, (size_t)(n * n) * sizeof *Hk);
  int converged = 0;
  for (int it = 0; it < 100 && !converged; it++) {
    /* W = I + G H; X1 = W^-1 A; X2 = W^-1 G */
    fdi_mat_mul(Gk, Hk, W, n, n, n);
    for (int i = 0; i < n; i++) W[i * n + i] += 1.0;
    memcpy(T, W, (size_t)(n * n) * sizeof *T);
    memcpy(X1, Ak, (size_t)(n * n) * sizeof *X1);
    if (fdi_lu_solve(T, X1, n, n) != 0) return -1;
    memcpy(T, W, (size_t)(n * n) * sizeof *T);
    memcpy(X2, Gk, (size_t)(n * n) * sizeof *X2);
    if (fdi_lu_solve(T, X2, n, n) != 0) return -1;
    /* H += A' H X1 */
    double AtH[MAX * MAX], At[MAX * MAX], dH[MAX * MAX];
    transpose(Ak, At, n, n);
    fdi_mat_mul(At, Hk, AtH, n, n, n);
    fdi_mat_mul(AtH, X1, dH, n, n, n);
    /* G += A X2 A' */
    fdi_mat_mul(Ak, X2, T, n, n, n);
    fdi_mat_mul_bt(T, Ak, U, n, n, n);
    /* A = A X1 */
    fdi_mat_mul(Ak, X1, T, n, n, n);
    memcpy(Ak, T, (size_t)(n * n) * sizeof *Ak);
    for (int i = 0; i < n * n; i++) Hk[i] += dH[i], Gk[i] += U[i];
    fdi_mat_symmetrise(Hk, n);
    fdi_mat_symmetrise(Gk, n);
    if (!(max_abs(Hk, n * n) < 1e150)) return -1; /* diverging: no stabilising solution */
    converged = max_abs(dH, n * n) <= 1e-15 * max_abs(Hk, n * n) && max_abs(Ak, n * n) < 1e-12;
  }
  if (!converged) return -1;
  memcpy(P, Hk, (size_t)(n * n) * sizeof *P);
  double scale = max_abs(P, n * n) + max_abs(Q, n * n);
  return dare_residual(A, C, Q, R, n, p, P) <= 1e-9 * scale ? 0 : -1;
}

int fdi_dlyap(const double *F, const double *W, int n, double *P) {
  if (n < 1 || n > MAX) return -1;
  double Fk[MAX * MAX], T[MAX * MAX], U[MAX * MAX];
  memcpy(Fk, F, (size_t)(n * n) * sizeof *Fk);
  memcpy(P, W, (size_t)(n * n) * sizeof *P);
  for (int it = 0; it < 100; it++) {
    /* P += Fk P Fk'; Fk = Fk^2 */
    fdi_mat_mul(Fk, P, T, n, n, n);
    fdi_mat_mul_bt(T, Fk, U, n, n, n);
    for (int i = 0; i < n * n; i++) P[i] += U[i];
    fdi_mat_symmetrise(P, n);
    fdi_mat_mul(Fk, Fk, T, n, n, n);
    memcpy(Fk, T, (size_t)(n * n) * sizeof *Fk);
    double f = max_abs(Fk, n * n);
    if (!(f < 1e150) || !(max_abs(P, n * n) < 1e150)) return -1;
    if (f < 1e-17) return 0;
  }
  return -1;
}

int fdi_expm(const double *M, double *E, int n) {
  if (n < 1 || n > FDI_LINALG_MAX) return -1;
  /* scale by 2^-s until the norm is at most 1/2, Taylor to order 18 (its remainder below
   * 1e-22 there), square s times */
  double norm = 0.0;
  for (int i = 0; i < n; i++) {
    double row = 0.0;
    for (int j = 0; j < n; j++) row += fabs(M[i * n + j]);
    if (!(row < 1e300)) return -1; /* NaN or inf: fmax below would drop a NaN */
    norm = fmax(norm, row);
  }
  int s = 0;
  while (norm > 0.5 && s < 1000) norm *= 0.5, s++;
  double scale = ldexp(1.0, -s), A[FDI_LINALG_MAX * FDI_LINALG_MAX];
  double T[FDI_LINALG_MAX * FDI_LINALG_MAX], U[FDI_LINALG_MAX * FDI_LINALG_MAX];
  for (int i = 0; i < n * n; i++) A[i] = M[i] * scale, E[i] = 0.0, T[i] = 0.0;
  for (int i = 0; i < n; i++) E[i * n + i] = T[i * n + i] = 1.0;
  for (int k = 1; k <= 18; k++) { /* T = A^k / k! */
    fdi_mat_mul(T, A, U, n, n, n);
    for (int i = 0; i < n * n; i++) T[i] = U[i] / k, E[i] += T[i];
  }
  for (int k = 0; k < s; k++) {
    fdi_mat_mul(E, E, U, n, n, n);
    memcpy(E, U, (size_t)(n * n) * sizeof *E);
  }
  return 0;
}
