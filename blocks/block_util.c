/* block_util.c - helpers shared by blocks: a small linear solve, matrix parameters. (Parameter
 * errors are inline in fdi/block.h, for plugins.) */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#include <string.h>

#include "builtin.h"
#include "linalg.h"

const double fdi_zero_default[1] = {0.0};

fdi_status fdi_take_matrix(fdi_init_ctx *ctx, int param, double *dst, int rows, int cols,
                           int may_be_empty, const char *shape) {
  const fdi_param_value *v = &ctx->params[param];
  memset(dst, 0, (size_t)(rows * cols) * sizeof *dst);
  if (may_be_empty && v->len == 1 && v->array[0] == 0.0) return FDI_OK;
  if (v->len != rows * cols)
    return fdi_param_error(ctx, param, "has %d elements; %s = %d x %d needs %d", v->len, shape,
                           rows, cols, rows * cols);
  memcpy(dst, v->array, (size_t)(rows * cols) * sizeof *dst);
  return FDI_OK;
}

int fdi_cholesky_solve(const double *R, const double *r, double *x, int n, double *L) {
  for (int i = 0; i < n; i++)
    for (int k = 0; k <= i; k++) {
      double sum = R[i * n + k];
      for (int m = 0; m < k; m++) sum -= L[i * n + m] * L[k * n + m];
      if (i == k) {
        if (!(sum > 1e-12 * (fabs(R[i * n + i]) + 1e-300))) return -1;
        L[i * n + i] = sqrt(sum);
      } else {
        L[i * n + k] = sum / L[k * n + k];
      }
    }
  for (int i = 0; i < n; i++) {
    double sum = r[i];
    for (int m = 0; m < i; m++) sum -= L[i * n + m] * x[m];
    x[i] = sum / L[i * n + i];
  }
  for (int i = n - 1; i >= 0; i--) {
    double sum = x[i];
    for (int m = i + 1; m < n; m++) sum -= L[m * n + i] * x[m];
    x[i] = sum / L[i * n + i];
  }
  return 0;
}

/* A covariance: full (n x n, symmetric), diagonal (n) or one value (times I); positive definite
 * (strict) or semidefinite. */
fdi_status fdi_take_covariance(fdi_init_ctx *ctx, int param, double *dst, int n, int strict) {
  const fdi_param_value *v = &ctx->params[param];
  memset(dst, 0, (size_t)(n * n) * sizeof *dst);
  if (v->len == n * n && n > 1) {
    memcpy(dst, v->array, (size_t)(n * n) * sizeof *dst);
    for (int i = 0; i < n; i++)
      for (int j = 0; j < i; j++)
        if (fabs(dst[i * n + j] - dst[j * n + i]) > 1e-12 * (fabs(dst[i * n + j]) + 1e-300))
          return fdi_param_error(ctx, param,
                                 "is not symmetric: element (%d, %d) = %g, (%d, %d) = %g", i + 1,
                                 j + 1, dst[i * n + j], j + 1, i + 1, dst[j * n + i]);
  } else if (v->len == n || v->len == 1) {
    for (int i = 0; i < n; i++) dst[i * n + i] = fdi_param_elem(v, i);
  } else {
    return fdi_param_error(ctx, param, "has %d elements; %d x %d, %d (diagonal) or 1 value", v->len,
                           n, n, n);
  }
  double L[FDI_LINALG_MAX * FDI_LINALG_MAX], M[FDI_LINALG_MAX * FDI_LINALG_MAX];
  memcpy(M, dst, (size_t)(n * n) * sizeof *M);
  double scale = 0.0;
  for (int i = 0; i < n; i++) scale = fmax(scale, fabs(M[i * n + i]));
  if (!strict) /* semidefinite: positive definite once a hair is added to the diagonal */
    for (int i = 0; i < n; i++) M[i * n + i] += 1e-12 * (scale > 0.0 ? scale : 1.0);
  if (fdi_chol(M, L, n) != 0)
    return fdi_param_error(ctx, param, "is not positive %s", strict ? "definite" : "semidefinite");
  return FDI_OK;
}

double fdi_confirm(fdi_confirmation *c, double fault, double confirm, double t, double dt) {
  if (confirm <= 0.0) return fault;
  if (fault != c->pattern) c->pattern = fault, c->since = t;
  if (t - c->since >= confirm - 1e-6 * dt)
    c->named = fault;
  else if (fault != 0.0 && c->named == 0.0)
    fault = -3.0; /* symptoms, not yet confirmed */
  if (c->named != 0.0 || fault == 0.0) fault = c->named;
  return fault;
}
