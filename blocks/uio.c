/*
 * uio - unknown-input observer (Chen and Patton's full-order form; docs/blocks/uio.md; SPEC
 * section 10): for x(k+1) = A x + B u + E d, y = C x + D u, with d unknown (a disturbance, or
 * the fault of an actuator the residual must not see),
 *
 *   z(k+1) = F z + T B u + K y,   xhat = z + H y,   R = y - C xhat     (y, u: y - D u - y_op, U -
 * u_op) (H C - I) E = 0:  H = E ((C E)' (C E))^-1 (C E)',   T = I - H C, F = T A - K1 C stable,   K
 * = K1 + F H
 *
 * so that the estimation error obeys e(k+1) = F e(k) whatever d does, and R = C e decays to zero
 * for any d: the residual is decoupled from the directions E. It exists when rank(C E) =
 * rank(E) and (C, T A) is detectable; init checks both and says which fails. K1 is given, or
 * designed at init as the steady-state Kalman predictor gain of (T A, C) with unit covariances.
 *
 * Quality: a BAD Y[i] is replaced by the observer's own prediction of it (R[i] BAD, the others
 * UNCERTAIN); a BAD U drives the observer with the last good input (R UNCERTAIN).
 */
#include <math.h>
#include <string.h>

#include "builtin.h"
#include "linalg.h"

enum {
  P_STATES,
  P_INPUTS,
  P_OUTPUTS,
  P_UNKNOWNS,
  P_A,
  P_B,
  P_C,
  P_D,
  P_E,
  P_K1,
  P_X0,
  P_UOP,
  P_YOP,
  P_Q,
  P_R
};
enum { MAX = FDI_LINALG_MAX };
enum { IN_U, IN_Y };
enum { OUT_R, OUT_X, OUT_YHAT };

static const double zero[] = {0.0};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_STATES, "states", 1, "model order n (the X width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX),
    FDI_INT_PARAM(P_INPUTS, "inputs", 1, "number of known inputs m (the U width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX),
    FDI_INT_PARAM(P_OUTPUTS, "outputs", 1, "number of measured outputs p (the Y and R width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX),
    FDI_INT_PARAM(P_UNKNOWNS, "unknowns", 1,
                  "number of unknown-input directions q (columns of E), at most p",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX),
    FDI_MATRIX_PARAM(P_A, "A", fdi_zero_default, "n x n, row-major"),
    FDI_MATRIX_PARAM(P_B, "B", fdi_zero_default, "n x m, row-major (one 0 for none)"),
    FDI_MATRIX_PARAM(P_C, "C", fdi_zero_default, "p x n, row-major"),
    FDI_MATRIX_PARAM(P_D, "D", fdi_zero_default, "p x m, row-major (one 0 for none)"),
    FDI_MATRIX_PARAM(P_E, "E", fdi_zero_default,
                     "n x q, row-major: the directions the residual must not see"),
    FDI_MATRIX_PARAM(P_K1, "K1", fdi_zero_default,
                     "n x p, row-major: F = T A - K1 C (one 0: designed at init)"),
    FDI_ONE_OR_N_PARAM(P_X0, "x0", zero, 0, 0, 0, NULL,
                       "initial estimate, z(0) = x0 - H y(0) (one value, or one per state)"),
    FDI_ONE_OR_N_PARAM(P_UOP, "u_op", zero, 0, 0, 0, NULL,
                       "operating point of U: one value, or one per input"),
    FDI_ONE_OR_N_PARAM(P_YOP, "y_op", zero, 0, 0, 0, NULL,
                       "operating point of Y: one value, or one per output"),
    FDI_MATRIX_PARAM(P_Q, "Q", fdi_zero_default,
                     "the plant's process noise covariance (n x n, n diagonal values or one "
                     "value; one 0: not given): with R, K1 minimises the error covariance, an "
                     "unknown-input Kalman filter"),
    FDI_MATRIX_PARAM(P_R, "R", fdi_zero_default,
                     "the measurement noise covariance (p x p, p diagonal values or one value; "
                     "one 0: not given)"),
};

static const fdi_port_desc inputs[] = {
    {.name = "U",
     .width_param = "inputs",
     .optional = 1,
     .description = "known plant inputs, as applied (unconnected: u_op)"},
    {.name = "Y", .width_param = "outputs", .description = "measured plant outputs"},
};
static const fdi_port_desc outputs[] = {
    {.name = "R", .width_param = "outputs", .description = "residuals y - C xhat, blind to E d"},
    {.name = "X", .width_param = "states", .description = "state estimate xhat = z + H y"},
    {.name = "YHAT", .width_param = "outputs", .description = "y_op + C xhat + D u"},
};

typedef struct {
  int n, m, p, started;
  double A[MAX * MAX], B[MAX * MAX], C[MAX * MAX], D[MAX * MAX];
  double F[MAX * MAX], TB[MAX * MAX], K[MAX * MAX], H[MAX * MAX];
  double x0[MAX], u_op[MAX], y_op[MAX];
  double z[MAX], u[MAX]; /* the observer's state; the last good input (deviation) */
  double ypred[MAX];     /* its prediction of the next y (deviation), for a lost sample */
} uio_state;

/* H = E ((C E)' (C E))^-1 (C E)', T A; refuses E that C cannot see whole. */
static fdi_status design(uio_state *s, fdi_init_ctx *ctx, const double *E, int q, double *TA,
                         double *T) {
  int n = s->n, p = s->p;
  double CE[MAX * MAX], G[MAX * MAX], L[MAX * MAX], EtE[MAX * MAX];
  /* E of full column rank: E'E positive definite */
  for (int a = 0; a < q; a++)
    for (int b = 0; b < q; b++) {
      double v = 0.0;
      for (int i = 0; i < n; i++) v += E[i * q + a] * E[i * q + b];
      EtE[a * q + b] = v;
    }
  if (fdi_chol(EtE, L, q) != 0)
    return fdi_param_error(ctx, P_E, "its %d columns are not independent (rank(E) < %d)", q, q);
  fdi_mat_mul(s->C, E, CE, p, n, q);
  for (int a = 0; a < q; a++)
    for (int b = 0; b < q; b++) {
      double v = 0.0;
      for (int i = 0; i < p; i++) v += CE[i * q + a] * CE[i * q + b];
      G[a * q + b] = v;
    }
  /* rank(C E) = rank(E): (C E)'(C E) positive definite, relative to E'E's scale */
  double scale = 0.0, cscale = 0.0;
  for (int a = 0; a < q; a++) scale = fmax(scale, EtE[a * q + a]);
  for (int i = 0; i < p * n; i++) cscale = fmax(cscale, fabs(s->C[i]));
  int ok = fdi_chol(G, L, q) == 0;
  for (int a = 0; ok && a < q; a++)
    ok = L[a * q + a] * L[a * q + a] > 1e-10 * scale * cscale * cscale;
  if (!ok)
    return fdi_param_error(ctx, P_E,
                           "rank(C E) < rank(E): the outputs do not see every unknown-input "
                           "direction, so no observer can be blind to them (measure more, or "
                           "decouple fewer)");
  /* H = E G^-1 (C E)': row i of H is (G^-1 E_i')' (C E)' */
  for (int i = 0; i < n; i++) {
    double r[MAX];
    for (int a = 0; a < q; a++) r[a] = E[i * q + a];
    fdi_chol_forward(L, r, q);
    fdi_chol_backward(L, r, q);
    for (int j = 0; j < p; j++) {
      double v = 0.0;
      for (int a = 0; a < q; a++) v += r[a] * CE[j * q + a];
      s->H[i * p + j] = v;
    }
  }
  double HC[MAX * MAX];
  fdi_mat_mul(s->H, s->C, HC, n, p, n);
  for (int i = 0; i < n * n; i++) T[i] = (i / n == i % n) - HC[i];
  fdi_mat_mul(T, s->A, TA, n, n, n);
  fdi_mat_mul(T, s->B, s->TB, n, n, s->m);
  return FDI_OK;
}

/* K1 from the plant's noise: with e~ = T x - z the error obeys
 *   e~(k+1) = (T A - K1 C) e~ + (T w - T A H v) - K1 Pi v,   R = C e~ + Pi v,   Pi = I - C H,
 * and Pi v has covariance Pi R Pi', of rank p - q (the decoupled directions carry nothing). So K1
 * = K1r N with N (p - q rows) an orthonormal basis of Pi's range, and K1r the steady-state
 * predictor gain for the measurement N C e~ + N v, the state noise T Q T' + T A H R H' A' T' and
 * their cross-covariance -T A H R N' (by decorrelation, as the kalman block's `cross`). */
static fdi_status noise_design(uio_state *s, fdi_init_ctx *ctx, const double *TA, const double *T,
                               int q, double *K1) {
  int n = s->n, p = s->p, r = p - q;
  double Q[MAX * MAX], R[MAX * MAX], Pi[MAX * MAX], N[MAX * MAX], CH[MAX * MAX];
  fdi_status st;
  if ((st = fdi_take_covariance(ctx, P_Q, Q, n, 0)) != FDI_OK ||
      (st = fdi_take_covariance(ctx, P_R, R, p, 1)) != FDI_OK)
    return st;
  if (r == 0)
    return fdi_param_error(ctx, P_UNKNOWNS,
                           "equals outputs: the residual carries nothing for Q and "
                           "R to shape");
  fdi_mat_mul(s->C, s->H, CH, p, n, p);
  for (int i = 0; i < p * p; i++) Pi[i] = (i / p == i % p) - CH[i];
  int got = 0; /* Gram-Schmidt over Pi's columns: its range */
  for (int c = 0; c < p && got < r; c++) {
    double v[MAX];
    for (int i = 0; i < p; i++) v[i] = Pi[i * p + c];
    for (int g = 0; g < got; g++) {
      double d = 0.0;
      for (int i = 0; i < p; i++) d += N[g * p + i] * v[i];
      for (int i = 0; i < p; i++) v[i] -= d * N[g * p + i];
    }
    double norm = 0.0;
    for (int i = 0; i < p; i++) norm += v[i] * v[i];
    if (!(sqrt(norm) > 1e-9)) continue;
    for (int i = 0; i < p; i++) N[got * p + i] = v[i] / sqrt(norm);
    got++;
  }
  if (got != r)
    return fdi_param_error(ctx, P_E, "the residual's informative part has not rank p - q");
  double Cr[MAX * MAX], NR[MAX * MAX], Rr[MAX * MAX], TAH[MAX * MAX], TQ[MAX * MAX];
  double Qe[MAX * MAX], Sc[MAX * MAX], L[MAX * MAX], J[MAX * MAX], Ab[MAX * MAX], Qb[MAX * MAX];
  double X[MAX * MAX], P[MAX * MAX];
  fdi_mat_mul(N, s->C, Cr, r, p, n);
  fdi_mat_mul(N, R, NR, r, p, p);
  fdi_mat_mul_bt(NR, N, Rr, r, p, r);
  if (fdi_chol(Rr, L, r) != 0) return fdi_param_error(ctx, P_R, "is not positive definite");
  fdi_mat_mul(TA, s->H, TAH, n, n, p);
  fdi_mat_mul(T, Q, TQ, n, n, n);
  fdi_mat_mul_bt(TQ, T, Qe, n, n, n);
  fdi_mat_mul(TAH, R, X, n, p, p);    /* T A H R */
  fdi_mat_mul_bt(X, TAH, P, n, p, n); /* T A H R H' A' T' */
  for (int i = 0; i < n * n; i++) Qe[i] += P[i];
  fdi_mat_mul_bt(X, N, Sc, n, p, r); /* T A H R N', the cross-covariance's negative */
  for (int i = 0; i < n * r; i++) Sc[i] = -Sc[i];
  for (int i = 0; i < n; i++) { /* J = Sc Rr^-1, row by row */
    double v[MAX];
    for (int j = 0; j < r; j++) v[j] = Sc[i * r + j];
    fdi_chol_forward(L, v, r);
    fdi_chol_backward(L, v, r);
    for (int j = 0; j < r; j++) J[i * r + j] = v[j];
  }
  fdi_mat_mul(J, Cr, X, n, r, n);
  for (int i = 0; i < n * n; i++) Ab[i] = TA[i] - X[i];
  fdi_mat_mul_bt(J, Sc, X, n, r, n);
  for (int i = 0; i < n * n; i++) Qb[i] = Qe[i] - X[i];
  fdi_mat_symmetrise(Qb, n);
  if (fdi_dare_filter(Ab, Cr, Qb, Rr, n, r, P) != 0)
    return fdi_param_error(ctx, P_E,
                           "(C, T A) is not detectable with these noise covariances: no stable "
                           "observer is blind to these directions");
  /* K1r = Ab P Cr' (Cr P Cr' + Rr)^-1 + J; K1 = K1r N */
  double CP[MAX * MAX], S[MAX * MAX], PCt[MAX * MAX], APCt[MAX * MAX], K1r[MAX * MAX];
  fdi_mat_mul(Cr, P, CP, r, n, n);
  fdi_mat_mul_bt(CP, Cr, S, r, n, r);
  for (int i = 0; i < r * r; i++) S[i] += Rr[i];
  if (fdi_chol(S, L, r) != 0) return fdi_param_error(ctx, P_E, "the observer design failed");
  fdi_mat_mul_bt(P, Cr, PCt, n, n, r);
  fdi_mat_mul(Ab, PCt, APCt, n, n, r);
  for (int i = 0; i < n; i++) {
    double v[MAX];
    for (int j = 0; j < r; j++) v[j] = APCt[i * r + j];
    fdi_chol_forward(L, v, r);
    fdi_chol_backward(L, v, r);
    for (int j = 0; j < r; j++) K1r[i * r + j] = v[j] + J[i * r + j];
  }
  fdi_mat_mul(K1r, N, K1, n, r, p);
  return FDI_OK;
}

static void uio_reset(void *state) {
  uio_state *s = state;
  s->started = 0;
  memset(s->u, 0, sizeof s->u);
  memset(s->z, 0, sizeof s->z);
  memset(s->ypred, 0, sizeof s->ypred);
}

static fdi_status uio_init(void *state, fdi_init_ctx *ctx) {
  uio_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->n = (int)p[P_STATES].integer, s->m = (int)p[P_INPUTS].integer;
  s->p = (int)p[P_OUTPUTS].integer;
  int n = s->n, m = s->m, q = (int)p[P_UNKNOWNS].integer, np = s->p;
  if (q > np)
    return fdi_param_error(ctx, P_UNKNOWNS,
                           "is %d: at most outputs = %d directions can be "
                           "decoupled",
                           q, np);
  double E[MAX * MAX], TA[MAX * MAX], T[MAX * MAX], K1[MAX * MAX];
  fdi_status st;
  if ((st = fdi_take_matrix(ctx, P_A, s->A, n, n, 0, "n x n")) != FDI_OK ||
      (st = fdi_take_matrix(ctx, P_B, s->B, n, m, 1, "n x m")) != FDI_OK ||
      (st = fdi_take_matrix(ctx, P_C, s->C, np, n, 0, "p x n")) != FDI_OK ||
      (st = fdi_take_matrix(ctx, P_D, s->D, np, m, 1, "p x m")) != FDI_OK ||
      (st = fdi_take_matrix(ctx, P_E, E, n, q, 0, "n x q")) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_X0, n)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_UOP, m)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_YOP, np)) != FDI_OK ||
      (st = design(s, ctx, E, q, TA, T)) != FDI_OK)
    return st;
  for (int i = 0; i < n; i++) s->x0[i] = fdi_param_elem(&p[P_X0], i);
  for (int j = 0; j < m; j++) s->u_op[j] = fdi_param_elem(&p[P_UOP], j);
  for (int i = 0; i < np; i++) s->y_op[i] = fdi_param_elem(&p[P_YOP], i);
  const fdi_param_value *k1 = &p[P_K1], *pq = &p[P_Q], *pr = &p[P_R];
  int noisy = !(pq->len == 1 && pq->array[0] == 0.0) || !(pr->len == 1 && pr->array[0] == 0.0);
  int q_given = !(pq->len == 1 && pq->array[0] == 0.0),
      r_given = !(pr->len == 1 && pr->array[0] == 0.0);
  if (noisy && !(q_given && r_given))
    return fdi_param_error(ctx, q_given ? P_R : P_Q, "is needed with %s: the design takes both",
                           q_given ? "Q" : "R");
  if (noisy && !(k1->len == 1 && k1->array[0] == 0.0))
    return fdi_param_error(ctx, P_K1, "is designed from Q and R: give one or the other");
  if (noisy) {
    if ((st = noise_design(s, ctx, TA, T, q, K1)) != FDI_OK) return st;
  } else if (k1->len == 1 && k1->array[0] == 0.0) {
    /* the Kalman predictor gain of (T A, C) with Q = I, R = I: F = T A - K1 C is then stable */
    double I_n[MAX * MAX] = {0}, I_p[MAX * MAX] = {0}, P[MAX * MAX], CP[MAX * MAX], S[MAX * MAX];
    double L[MAX * MAX], APCt[MAX * MAX], PCt[MAX * MAX];
    for (int i = 0; i < n; i++) I_n[i * n + i] = 1.0;
    for (int i = 0; i < np; i++) I_p[i * np + i] = 1.0;
    if (fdi_dare_filter(TA, s->C, I_n, I_p, n, np, P) != 0)
      return fdi_param_error(ctx, P_E,
                             "(C, T A) is not detectable: no stable observer is blind to these "
                             "directions (T = I - H C)");
    fdi_mat_mul(s->C, P, CP, np, n, n);
    fdi_mat_mul_bt(CP, s->C, S, np, n, np);
    for (int i = 0; i < np; i++) S[i * np + i] += 1.0;
    if (fdi_chol(S, L, np) != 0) return fdi_param_error(ctx, P_E, "the observer design failed");
    fdi_mat_mul_bt(P, s->C, PCt, n, n, np);
    fdi_mat_mul(TA, PCt, APCt, n, n, np);
    for (int i = 0; i < n; i++) { /* K1 = T A P C' S^-1 */
      double r[MAX];
      for (int j = 0; j < np; j++) r[j] = APCt[i * np + j];
      fdi_chol_forward(L, r, np);
      fdi_chol_backward(L, r, np);
      for (int j = 0; j < np; j++) K1[i * np + j] = r[j];
    }
  } else if ((st = fdi_take_matrix(ctx, P_K1, K1, n, np, 0, "n x p")) != FDI_OK) {
    return st;
  }
  double K1C[MAX * MAX], FH[MAX * MAX], W[MAX * MAX] = {0}, X[MAX * MAX];
  fdi_mat_mul(K1, s->C, K1C, n, np, n);
  for (int i = 0; i < n * n; i++) s->F[i] = TA[i] - K1C[i];
  for (int i = 0; i < n; i++) W[i * n + i] = 1.0;
  if (fdi_dlyap(s->F, W, n, X) != 0)
    return fdi_param_error(ctx, P_K1, "F = T A - K1 C is not stable: the error would not decay");
  fdi_mat_mul(s->F, s->H, FH, n, n, np);
  for (int i = 0; i < n * np; i++) s->K[i] = K1[i] + FH[i];
  uio_reset(s);
  return FDI_OK;
}

static void uio_step(void *state, const fdi_io *io) {
  uio_state *s = state;
  int n = s->n, m = s->m, p = s->p;
  const fdi_signal *U = io->in[IN_U], *Y = io->in[IN_Y];
  uint8_t in_q = FDI_GOOD, y_q = FDI_GOOD;
  if (io->in_connected[IN_U])
    for (int j = 0; j < m; j++) {
      if (fdi_usable(&U[j])) {
        s->u[j] = U[j].v - s->u_op[j];
        in_q = fdi_worst(in_q, U[j].q);
      } else {
        in_q = FDI_UNCERTAIN;
      }
    }
  double y[MAX], xh[MAX];
  int lost[MAX], any_lost = 0;
  for (int i = 0; i < p; i++) {
    double du = 0.0;
    for (int j = 0; j < m; j++) du += s->D[i * m + j] * s->u[j];
    lost[i] = !fdi_usable(&Y[i]);
    if (!lost[i]) {
      y[i] = Y[i].v - s->y_op[i] - du;
      y_q = fdi_worst(y_q, Y[i].q);
    } else {
      y[i] = s->ypred[i]; /* the observer's own prediction stands in */
      any_lost = 1;
    }
  }
  if (!s->started) { /* z(0) = x0 - H y(0) */
    for (int i = 0; i < n; i++) {
      double v = s->x0[i];
      for (int j = 0; j < p; j++) v -= s->H[i * p + j] * y[j];
      s->z[i] = v;
    }
    s->started = 1;
  }
  for (int i = 0; i < n; i++) {
    double v = s->z[i];
    for (int j = 0; j < p; j++) v += s->H[i * p + j] * y[j];
    xh[i] = v;
  }
  uint8_t r_q = fdi_worst(in_q, fdi_worst(y_q, any_lost ? FDI_UNCERTAIN : FDI_GOOD));
  for (int i = 0; i < p; i++) {
    double cx = 0.0, du = 0.0;
    for (int k = 0; k < n; k++) cx += s->C[i * n + k] * xh[k];
    for (int j = 0; j < m; j++) du += s->D[i * m + j] * s->u[j];
    if (lost[i])
      io->out[OUT_R][i].q = FDI_BAD;
    else
      fdi_set(&io->out[OUT_R][i], y[i] - cx, r_q);
    fdi_set(&io->out[OUT_YHAT][i], s->y_op[i] + cx + du,
            fdi_worst(in_q, any_lost ? FDI_UNCERTAIN : FDI_GOOD));
  }
  for (int i = 0; i < n; i++) fdi_set(&io->out[OUT_X][i], xh[i], r_q);
  /* z(k+1) = F z + T B u + K y, and the prediction of y(k+1) from it (for a lost sample) */
  double zn[MAX];
  for (int i = 0; i < n; i++) {
    double v = 0.0;
    for (int k = 0; k < n; k++) v += s->F[i * n + k] * s->z[k];
    for (int j = 0; j < m; j++) v += s->TB[i * m + j] * s->u[j];
    for (int j = 0; j < p; j++) v += s->K[i * p + j] * y[j];
    zn[i] = v;
  }
  int finite = 1;
  for (int i = 0; i < n; i++) finite &= isfinite(zn[i]);
  if (!finite) { /* an absurd input: start again rather than carry it for ever */
    uio_reset(s);
    return;
  }
  memcpy(s->z, zn, (size_t)n * sizeof *zn);
  for (int i = 0; i < p; i++) { /* y(k+1) ~ C (A xhat + B u) */
    double v = 0.0;
    for (int k = 0; k < n; k++) {
      double ax = 0.0;
      for (int a = 0; a < n; a++) ax += s->A[k * n + a] * xh[a];
      for (int j = 0; j < m; j++) ax += s->B[k * m + j] * s->u[j];
      v += s->C[i * n + k] * ax;
    }
    s->ypred[i] = v;
  }
}

const fdi_block_type fdi_type_uio = {
    .name = "uio",
    .summary = "Unknown-input observer: residuals decoupled from chosen disturbance or fault "
               "directions",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(uio_state),
    .init = uio_init,
    .step = uio_step,
    .reset = uio_reset,
};
