/*
 * kalman - discrete linear Kalman filter (docs/blocks/kalman.md; SPEC section 10):
 *
 *   x(k+1) = A x(k) + B u(k) + w,   y(k) = C x(k) + D u(k) + v,   w ~ N(0, Q), v ~ N(0, R)
 *
 * Each scan, with the prediction x- = x(k|k-1) and its covariance P-:
 *   e = y - y_op - C x- - D u          innovation (u = U - u_op)
 *   S = C P- C' + R,  K = P- C' S^-1    its covariance, the gain
 *   x = x- + K e                        X, the filtered estimate x(k|k)
 *   P = (I - K C) P- (I - K C)' + K R K'   (Joseph form: symmetric positive definite for ever)
 *   x- = A x + B u,  P- = A P A' + Q    the prediction for the next scan
 * time_varying runs all of it; steady_state uses the limit gain, from the discrete Riccati
 * equation at init (or the `gain` given, whose S then comes from the Lyapunov equation of its
 * error). Outputs: X, YHAT = y_op + C x- + D u (the a priori prediction), E, S (p x p,
 * row-major), Z = L^-1 e with L L' = S (fault-free ~ N(0, I)) and NIS = e' S^-1 e (fault-free
 * chi-square with `outputs` degrees of freedom): the residuals to test.
 *
 * Quality: a BAD or non-finite Y[i] is left out of the update (the others still correct the
 * estimate; E[i] and Z[i] are BAD); with none left the update is skipped, the filter keeps
 * predicting and P- grows by A P A' + Q as it should. X is UNCERTAIN whenever a measurement was
 * left out. A BAD U predicts with the last good input and marks X, YHAT UNCERTAIN.
 * steady_state's fixed gain fits only the whole measurement: with any Y[i] left out it skips
 * the update.
 */
#include <math.h>
#include <string.h>

#include "builtin.h"
#include "linalg.h"

enum {
  P_STATES,
  P_INPUTS,
  P_OUTPUTS,
  P_A,
  P_B,
  P_C,
  P_D,
  P_Q,
  P_R,
  P_X0,
  P_P0,
  P_UOP,
  P_YOP,
  P_MODE,
  P_GAIN,
  P_CROSS
};
enum { MAX = FDI_LINALG_MAX, SM = 4 /* small_scan's bound on n and p */ };
/* small_scan inlined into each size it is instantiated for (below): a hint where the compiler
 * takes one, plain static elsewhere */
#if defined(__GNUC__)
#define FDI_KALMAN_INLINE inline __attribute__((always_inline))
#else
#define FDI_KALMAN_INLINE inline
#endif
enum { IN_U, IN_Y };
#define GATE 1e6 /* innovations beyond GATE standard deviations are not used (below) */
enum { OUT_X, OUT_YHAT, OUT_E, OUT_S, OUT_Z, OUT_NIS };

static const double zero[] = {0.0}, one[] = {1.0};
static const char *const modes[] = {"time_varying", "steady_state", 0};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_STATES, "states", 1, "model order n (the X width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX),
    FDI_INT_PARAM(P_INPUTS, "inputs", 1, "number of inputs m (the U width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX),
    FDI_INT_PARAM(P_OUTPUTS, "outputs", 1, "number of measured outputs p (the Y width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX),
    FDI_MATRIX_PARAM(P_A, "A", fdi_zero_default, "n x n, row-major"),
    FDI_MATRIX_PARAM(P_B, "B", fdi_zero_default, "n x m, row-major (one 0 for none)"),
    FDI_MATRIX_PARAM(P_C, "C", fdi_zero_default, "p x n, row-major"),
    FDI_MATRIX_PARAM(P_D, "D", fdi_zero_default, "p x m, row-major (one 0 for none)"),
    FDI_MATRIX_PARAM(P_Q, "Q", one,
                     "process noise covariance: n x n, n (diagonal) or one value (q I)"),
    FDI_MATRIX_PARAM(P_R, "R", one,
                     "measurement noise covariance: p x p, p (diagonal) or one value (r I)"),
    FDI_ONE_OR_N_PARAM(P_X0, "x0", zero, 0, 0, 0, NULL,
                       "initial state estimate x(0|-1) (one value, or one per state)"),
    FDI_MATRIX_PARAM(P_P0, "P0", one, "its covariance: n x n, n (diagonal) or one value"),
    FDI_ONE_OR_N_PARAM(P_UOP, "u_op", zero, 0, 0, 0, NULL,
                       "operating point of U (the model's inputs are U - u_op): one value, or "
                       "one per input"),
    FDI_ONE_OR_N_PARAM(P_YOP, "y_op", zero, 0, 0, 0, NULL,
                       "operating point of Y (the model's outputs are Y - y_op): one value, or "
                       "one per output"),
    FDI_ENUM_PARAM(P_MODE, "mode", "time_varying", modes,
                   "time_varying (P and K every scan) or steady_state (the limit gain)"),
    FDI_MATRIX_PARAM(
        P_CROSS, "cross", fdi_zero_default,
        "E[w v']: the cross-covariance of process and measurement noise, n x p (one 0: none; "
        "an innovation-form model's K S)"),
    FDI_MATRIX_PARAM(P_GAIN, "gain", fdi_zero_default,
                     "steady_state: the gain K, n x p (one 0: from the Riccati equation)"),
};

static int s_width(const fdi_param_value *p) {
  return (int)(p[P_OUTPUTS].integer * p[P_OUTPUTS].integer);
}

static const fdi_port_desc inputs[] = {
    {.name = "U",
     .width_param = "inputs",
     .optional = 1,
     .description = "plant inputs, as applied (unconnected: u_op)"},
    {.name = "Y", .width_param = "outputs", .description = "measured plant outputs"},
};
static const fdi_port_desc outputs[] = {
    {.name = "X", .width_param = "states", .description = "state estimate x(k|k)"},
    {.name = "YHAT",
     .width_param = "outputs",
     .description = "predicted outputs, y_op + C x(k|k-1) + D u"},
    {.name = "E", .width_param = "outputs", .description = "innovations y - YHAT"},
    {.name = "S", .width_of = s_width, .description = "innovation covariance, p x p row-major"},
    {.name = "Z",
     .width_param = "outputs",
     .description = "normalised innovations L^-1 e, L L' = S"},
    {.name = "NIS",
     .description = "e' S^-1 e: chi-square with p degrees of freedom when fault-free"},
};

typedef struct {
  int n, m, p, steady;
  double A[MAX * MAX], B[MAX * MAX], C[MAX * MAX], D[MAX * MAX], Q[MAX * MAX], R[MAX * MAX];
  double x0[MAX], P0[MAX * MAX], u_op[MAX], y_op[MAX];
  double xp[MAX], Pp[MAX * MAX]; /* the prediction x(k|k-1) and its covariance */
  double u[MAX];                 /* the last good input, as a deviation from u_op */
  double K[MAX * MAX], S[MAX * MAX], L[MAX * MAX]; /* steady_state: gain, S and its factor */
  /* correlated noise (cross = E[w v']): the filter predicts with A - J C, B - J D, J y and
   * Q - J cross', J = cross R^-1; without it these are A, B, 0 and Q */
  double Af[MAX * MAX], Bf[MAX * MAX], Qf[MAX * MAX], J[MAX * MAX];
  int correlated; /* cross given: J != 0 */
  int small;      /* n, p <= SM: small_scan with the model below */
  struct {
    double A[SM][SM], C[SM][SM], J[SM][SM], Q[SM][SM], R[SM][SM], K[SM][SM], Li[SM][SM];
    double B[SM][MAX], D[SM][MAX];
  } sm;
  double gate[MAX]; /* steady_state: GATE sqrt(S_ii), the largest innovation used */
  /* the scan's work space (here, not on the stack: a controller's stack is small) */
  struct {
    double S[MAX * MAX], L[MAX * MAX], CP[MAX * MAX], Ss[MAX * MAX], P[MAX * MAX], K[MAX * MAX];
    double IKC[MAX * MAX], T[MAX * MAX], KR[MAX * MAX], Rs[MAX * MAX], AP[MAX * MAX];
  } w;
} kalman_state;

/* steady_state: K = P C' S^-1 with S = C P C' + R for the a priori P. */
static int gain_from(kalman_state *s, const double *P) {
  int n = s->n, p = s->p;
  double CP[MAX * MAX], PCt[MAX * MAX];
  fdi_mat_mul(s->C, P, CP, p, n, n);
  fdi_mat_mul_bt(CP, s->C, s->S, p, n, p);
  for (int i = 0; i < p * p; i++) s->S[i] += s->R[i];
  fdi_mat_symmetrise(s->S, p);
  if (fdi_chol(s->S, s->L, p) != 0) return -1;
  fdi_mat_mul_bt(P, s->C, PCt, n, n, p);
  for (int i = 0; i < n; i++) { /* row i of K: S^-1 (row i of P C') */
    double r[MAX];
    for (int j = 0; j < p; j++) r[j] = PCt[i * p + j];
    fdi_chol_forward(s->L, r, p);
    fdi_chol_backward(s->L, r, p);
    for (int j = 0; j < p; j++) s->K[i * p + j] = r[j];
  }
  return 0;
}

/* steady_state with a given gain: the a priori error e- (k+1) = A (I - K C) e- + w - A K v, so
 * P = F P F' + Q + A K R K' A' with F = A (I - K C); S = C P C' + R. */
static fdi_status given_gain(kalman_state *s, fdi_init_ctx *ctx) {
  int n = s->n, p = s->p;
  if (fdi_take_matrix(ctx, P_GAIN, s->K, n, p, 0, "n x p") != FDI_OK) return FDI_ERR_PARAM;
  double KC[MAX * MAX], IKC[MAX * MAX], F[MAX * MAX], AK[MAX * MAX], AKR[MAX * MAX], W[MAX * MAX];
  double P[MAX * MAX];
  fdi_mat_mul(s->K, s->C, KC, n, p, n);
  for (int i = 0; i < n * n; i++) IKC[i] = (i / n == i % n) - KC[i];
  fdi_mat_mul(s->Af, IKC, F, n, n, n);
  fdi_mat_mul(s->Af, s->K, AK, n, n, p);
  fdi_mat_mul(AK, s->R, AKR, n, p, p);
  fdi_mat_mul_bt(AKR, AK, W, n, p, n);
  for (int i = 0; i < n * n; i++) W[i] += s->Qf[i];
  if (fdi_dlyap(F, W, n, P) != 0)
    return fdi_param_error(ctx, P_GAIN,
                           "A (I - K C) is not stable: the filter with this gain "
                           "diverges");
  double K[MAX * MAX];
  memcpy(K, s->K, sizeof K);
  if (gain_from(s, P) != 0) return fdi_param_error(ctx, P_R, "C P C' + R is not positive definite");
  memcpy(s->K, K, sizeof K); /* keep the gain given; S and its factor are P's */
  return FDI_OK;
}

/* cross = E[w v'] given: w = J v + w' with J = cross R^-1 and w' uncorrelated with v, so the
 * filter predicts with A - J C, B - J D and the measured J y, and Q' = Q - J cross'. */
static fdi_status correlated_noise(kalman_state *s, fdi_init_ctx *ctx) {
  int n = s->n, m = s->m, p = s->p;
  memcpy(s->Af, s->A, sizeof s->Af);
  memcpy(s->Bf, s->B, sizeof s->Bf);
  memcpy(s->Qf, s->Q, sizeof s->Qf);
  memset(s->J, 0, sizeof s->J);
  s->correlated = 0;
  double X[MAX * MAX], L[MAX * MAX];
  fdi_status st = fdi_take_matrix(ctx, P_CROSS, X, n, p, 1, "n x p");
  if (st != FDI_OK) return st;
  int any = 0;
  for (int i = 0; i < n * p; i++) any |= X[i] != 0.0;
  if (!any) return FDI_OK;
  if (fdi_chol(s->R, L, p) != 0) return fdi_param_error(ctx, P_R, "is not positive definite");
  for (int i = 0; i < n; i++) { /* row i of J = R^-1 (row i of cross) */
    double r[MAX];
    for (int j = 0; j < p; j++) r[j] = X[i * p + j];
    fdi_chol_forward(L, r, p);
    fdi_chol_backward(L, r, p);
    for (int j = 0; j < p; j++) s->J[i * p + j] = r[j];
  }
  double JC[MAX * MAX], JD[MAX * MAX], JX[MAX * MAX], M[MAX * MAX];
  fdi_mat_mul(s->J, s->C, JC, n, p, n);
  fdi_mat_mul(s->J, s->D, JD, n, p, m);
  fdi_mat_mul_bt(s->J, X, JX, n, p, n);
  for (int i = 0; i < n * n; i++) s->Af[i] = s->A[i] - JC[i], s->Qf[i] = s->Q[i] - JX[i];
  for (int i = 0; i < n * m; i++) s->Bf[i] = s->B[i] - JD[i];
  fdi_mat_symmetrise(s->Qf, n);
  s->correlated = 1;
  /* [Q cross; cross' R] must be a covariance: Q - cross R^-1 cross' semidefinite */
  double scale = 0.0;
  for (int i = 0; i < n; i++) scale = fmax(scale, fabs(s->Q[i * n + i]));
  memcpy(M, s->Qf, sizeof M);
  for (int i = 0; i < n; i++) M[i * n + i] += 1e-9 * (scale > 0.0 ? scale : 1.0);
  if (fdi_chol(M, L, n) != 0)
    return fdi_param_error(ctx, P_CROSS,
                           "is too large for Q and R: Q - cross R^-1 cross' is not positive "
                           "semidefinite, so [Q cross; cross' R] is no covariance");
  return FDI_OK;
}

/* Back to the first prediction x0, P0 (keeping the last good input). */
static void kalman_reset_estimate(kalman_state *s) {
  memcpy(s->xp, s->x0, sizeof s->xp);
  memcpy(s->Pp, s->P0, sizeof s->Pp);
}

static void kalman_reset(void *state) {
  kalman_state *s = state;
  kalman_reset_estimate(s);
  memset(s->u, 0, sizeof s->u);
}

/* The fixed-size scan, for n and p up to SM: the model in SM x SM arrays (a constant stride),
 * and small_scan_at instantiates the scan for the common sizes with n and p as constants, so the
 * compiler unrolls every loop. It covers the common scan (every input and measurement usable,
 * none gated, S positive definite) and returns 0, having changed nothing, for any other:
 * kalman_step's general path then runs, with the same arithmetic. */
static void small_model(kalman_state *s) {
  int n = s->n, m = s->m, q = s->p;
  s->small = n <= SM && q <= SM;
  if (!s->small) return;
  memset(&s->sm, 0, sizeof s->sm);
  for (int i = 0; i < n; i++) {
    for (int k = 0; k < n; k++) s->sm.A[i][k] = s->Af[i * n + k], s->sm.Q[i][k] = s->Qf[i * n + k];
    for (int j = 0; j < m; j++) s->sm.B[i][j] = s->Bf[i * m + j];
    for (int j = 0; j < q; j++) s->sm.J[i][j] = s->J[i * q + j], s->sm.K[i][j] = s->K[i * q + j];
  }
  for (int i = 0; i < q; i++) {
    for (int k = 0; k < n; k++) s->sm.C[i][k] = s->C[i * n + k];
    for (int j = 0; j < m; j++) s->sm.D[i][j] = s->D[i * m + j];
    for (int j = 0; j < q; j++) s->sm.R[i][j] = s->R[i * q + j];
  }
  if (s->steady) { /* Li = L^-1, column by column, so that z = Li e is one product */
    for (int j = 0; j < q; j++) {
      double c[MAX] = {0};
      c[j] = 1.0;
      fdi_chol_forward(s->L, c, q);
      for (int i = 0; i < q; i++) s->sm.Li[i][j] = c[i];
    }
  }
}

/* L L' = S over the first Q rows; 0 when S is not positive definite (the rule of fdi_chol). */
static FDI_KALMAN_INLINE int small_chol(double S[SM][SM], double L[SM][SM], const int Q) {
  for (int i = 0; i < Q; i++)
    for (int k = 0; k <= i; k++) {
      double sum = S[i][k];
      for (int j = 0; j < k; j++) sum -= L[i][j] * L[k][j];
      if (k == i) {
        if (!(sum > 1e-14 * fabs(S[i][i])) || !(sum > 0.0)) return 0;
        L[i][i] = sqrt(sum);
      } else {
        L[i][k] = sum / L[k][k];
      }
    }
  return 1;
}

/* The scan at N states and Q outputs (constants where small_scan_at instantiates it). */
static FDI_KALMAN_INLINE int small_scan(kalman_state *s, const fdi_io *io, const int N,
                                        const int Q) {
  const int m = s->m, steady = s->steady, correlated = s->correlated;
  const fdi_signal *U = io->in[IN_U], *Y = io->in[IN_Y];
  double u[MAX], dy[SM], yhat[SM], e[SM], x[SM], z[SM], L[SM][SM], Ld[SM] = {0};
  double P[SM][SM] = {{0}}, S[SM][SM], CP[SM][SM], K[SM][SM];
  uint8_t in_q = FDI_GOOD, y_q = FDI_GOOD;
  for (int j = 0; j < m; j++) u[j] = s->u[j];
  if (io->in_connected[IN_U])
    for (int j = 0; j < m; j++) {
      if (!fdi_usable(&U[j])) return 0;
      u[j] = U[j].v - s->u_op[j];
      in_q = fdi_worst(in_q, U[j].q);
    }
  for (int i = 0; i < Q; i++) {
    if (!fdi_usable(&Y[i])) return 0;
    dy[i] = Y[i].v - s->y_op[i];
    y_q = fdi_worst(y_q, Y[i].q);
  }
  const double *xp = s->xp;
  for (int i = 0; i < Q; i++) { /* e = (Y - y_op) - (C x- + D u) */
    double v = 0.0;
    for (int k = 0; k < N; k++) v += s->sm.C[i][k] * xp[k];
    for (int j = 0; j < m; j++) v += s->sm.D[i][j] * u[j];
    yhat[i] = v, e[i] = dy[i] - v;
  }
  if (steady) {
    for (int i = 0; i < Q; i++)
      if (!(fabs(e[i]) <= s->gate[i])) return 0;
    for (int i = 0; i < N; i++)
      for (int a = 0; a < Q; a++) K[i][a] = s->sm.K[i][a];
  } else {
    for (int i = 0; i < N; i++)
      for (int k = 0; k < N; k++) P[i][k] = s->Pp[i * N + k];
    for (int i = 0; i < Q; i++) /* S = C P- C' + R */
      for (int k = 0; k < N; k++) {
        double v = 0.0;
        for (int j = 0; j < N; j++) v += s->sm.C[i][j] * P[j][k];
        CP[i][k] = v;
      }
    for (int i = 0; i < Q; i++)
      for (int k = i; k < Q; k++) {
        double v = s->sm.R[i][k];
        for (int j = 0; j < N; j++) v += CP[i][j] * s->sm.C[k][j];
        S[i][k] = S[k][i] = v;
      }
    for (int i = 0; i < Q; i++)
      if (!(fabs(e[i]) <= GATE * sqrt(S[i][i]))) return 0;
    if (!small_chol(S, L, Q)) return 0;
    for (int a = 0; a < Q; a++) Ld[a] = 1.0 / L[a][a];
    for (int i = 0; i < N; i++) { /* row i of K = S^-1 (column i of C P-) */
      double r[SM];
      for (int a = 0; a < Q; a++) {
        double v = CP[a][i];
        for (int b = 0; b < a; b++) v -= L[a][b] * r[b];
        r[a] = v * Ld[a];
      }
      for (int a = Q - 1; a >= 0; a--) {
        double v = r[a];
        for (int b = a + 1; b < Q; b++) v -= L[b][a] * r[b];
        r[a] = v * Ld[a];
      }
      for (int a = 0; a < Q; a++) K[i][a] = r[a];
    }
  }
  for (int i = 0; i < N; i++) {
    double v = xp[i];
    for (int a = 0; a < Q; a++) v += K[i][a] * e[a];
    x[i] = v;
  }
  if (steady) {
    for (int i = 0; i < Q; i++) {
      double v = 0.0;
      for (int a = 0; a <= i; a++) v += s->sm.Li[i][a] * e[a];
      z[i] = v;
    }
  } else {
    for (int a = 0; a < Q; a++) {
      double v = e[a];
      for (int b = 0; b < a; b++) v -= L[a][b] * z[b];
      z[a] = v * Ld[a];
    }
    /* the Joseph form as in the general path: T = P- - K C P-, G = K R - T C', P = T + G K' */
    double T[SM][SM], G[SM][SM];
    for (int i = 0; i < N; i++)
      for (int k = 0; k < N; k++) {
        double v = P[i][k];
        for (int a = 0; a < Q; a++) v -= K[i][a] * CP[a][k];
        T[i][k] = v;
      }
    for (int i = 0; i < N; i++)
      for (int a = 0; a < Q; a++) {
        double tc = 0.0, kr = 0.0;
        for (int k = 0; k < N; k++) tc += T[i][k] * s->sm.C[a][k];
        for (int b = 0; b < Q; b++) kr += K[i][b] * s->sm.R[b][a];
        G[i][a] = kr - tc;
      }
    for (int i = 0; i < N; i++)
      for (int j = i; j < N; j++) {
        double gi = 0.0, gj = 0.0;
        for (int a = 0; a < Q; a++) gi += G[i][a] * K[j][a], gj += G[j][a] * K[i][a];
        P[i][j] = P[j][i] = 0.5 * (T[i][j] + gi + T[j][i] + gj);
      }
  }
  /* the prediction for the next scan, by the decorrelated model with the measurement */
  double xn[SM], Pn[SM][SM], AP[SM][SM];
  int finite = 1;
  for (int i = 0; i < N; i++) {
    double v = 0.0;
    for (int k = 0; k < N; k++) v += s->sm.A[i][k] * x[k];
    for (int k = 0; correlated && k < Q; k++) v += s->sm.J[i][k] * dy[k];
    for (int j = 0; j < m; j++) v += s->sm.B[i][j] * u[j];
    xn[i] = v;
    finite &= isfinite(v);
  }
  if (!steady) {
    for (int i = 0; i < N; i++)
      for (int k = 0; k < N; k++) {
        double v = 0.0;
        for (int j = 0; j < N; j++) v += s->sm.A[i][j] * P[j][k];
        AP[i][k] = v;
      }
    for (int i = 0; i < N; i++)
      for (int j = i; j < N; j++) {
        double v = s->sm.Q[i][j];
        for (int k = 0; k < N; k++) v += AP[i][k] * s->sm.A[j][k];
        Pn[i][j] = Pn[j][i] = v;
        finite &= isfinite(v);
      }
  }
  /* outputs */
  uint8_t x_q = fdi_worst(in_q, y_q);
  double nis = 0.0;
  for (int i = 0; i < N; i++) fdi_set(&io->out[OUT_X][i], x[i], x_q);
  for (int i = 0; i < Q; i++) {
    nis += z[i] * z[i];
    fdi_set(&io->out[OUT_YHAT][i], s->y_op[i] + yhat[i], in_q);
    fdi_set(&io->out[OUT_E][i], e[i], fdi_worst(in_q, Y[i].q));
    fdi_set(&io->out[OUT_Z][i], z[i], fdi_worst(in_q, Y[i].q));
  }
  for (int i = 0; i < Q; i++)
    for (int k = 0; k < Q; k++)
      fdi_set(&io->out[OUT_S][i * Q + k], steady ? s->S[i * Q + k] : S[i][k], in_q);
  fdi_set(&io->out[OUT_NIS][0], nis, x_q);
  for (int j = 0; j < m; j++) s->u[j] = u[j];
  if (!finite) { /* an absurd input would poison every later scan: start again from x0, P0 */
    kalman_reset_estimate(s);
    return 1;
  }
  for (int i = 0; i < N; i++) s->xp[i] = xn[i];
  if (!steady)
    for (int i = 0; i < N; i++)
      for (int k = 0; k < N; k++) s->Pp[i * N + k] = Pn[i][k];
  return 1;
}

/* small_scan with n and p as constants, so that every loop is unrolled, for the common sizes;
 * the others with them as variables. */
static int small_scan_at(kalman_state *s, const fdi_io *io) {
  switch (s->n * SM + s->p) {
  case 1 * SM + 1: return small_scan(s, io, 1, 1);
  case 2 * SM + 1: return small_scan(s, io, 2, 1);
  case 2 * SM + 2: return small_scan(s, io, 2, 2);
  case 3 * SM + 1: return small_scan(s, io, 3, 1);
  case 3 * SM + 2: return small_scan(s, io, 3, 2);
  case 3 * SM + 3: return small_scan(s, io, 3, 3);
  case 4 * SM + 1: return small_scan(s, io, 4, 1);
  case 4 * SM + 2: return small_scan(s, io, 4, 2);
  default: return small_scan(s, io, s->n, s->p);
  }
}

static fdi_status kalman_init(void *state, fdi_init_ctx *ctx) {
  kalman_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->n = (int)p[P_STATES].integer, s->m = (int)p[P_INPUTS].integer;
  s->p = (int)p[P_OUTPUTS].integer, s->steady = p[P_MODE].integer == 1;
  int n = s->n, m = s->m, q = s->p;
  fdi_status st;
  if ((st = fdi_take_matrix(ctx, P_A, s->A, n, n, 0, "n x n")) != FDI_OK ||
      (st = fdi_take_matrix(ctx, P_B, s->B, n, m, 1, "n x m")) != FDI_OK ||
      (st = fdi_take_matrix(ctx, P_C, s->C, q, n, 0, "p x n")) != FDI_OK ||
      (st = fdi_take_matrix(ctx, P_D, s->D, q, m, 1, "p x m")) != FDI_OK ||
      (st = fdi_take_covariance(ctx, P_Q, s->Q, n, 0)) != FDI_OK ||
      (st = fdi_take_covariance(ctx, P_R, s->R, q, 1)) != FDI_OK ||
      (st = fdi_take_covariance(ctx, P_P0, s->P0, n, 0)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_X0, n)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_UOP, m)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_YOP, q)) != FDI_OK)
    return st;
  for (int i = 0; i < n; i++) s->x0[i] = fdi_param_elem(&p[P_X0], i);
  for (int j = 0; j < m; j++) s->u_op[j] = fdi_param_elem(&p[P_UOP], j);
  for (int i = 0; i < q; i++) s->y_op[i] = fdi_param_elem(&p[P_YOP], i);
  if ((st = correlated_noise(s, ctx)) != FDI_OK) return st;
  if (s->steady) {
    const fdi_param_value *g = &p[P_GAIN];
    if (!(g->len == 1 && g->array[0] == 0.0)) {
      if ((st = given_gain(s, ctx)) != FDI_OK) return st;
    } else {
      double P[MAX * MAX] = {0}; /* the solver fills n x n of it; all of it is copied below */
      if (fdi_dare_filter(s->Af, s->C, s->Qf, s->R, n, q, P) != 0 || gain_from(s, P) != 0)
        return fdi_param_error(ctx, P_MODE,
                               "steady_state: the Riccati equation has no stabilising solution: "
                               "(A, C) must be detectable and (A, Q^1/2) have no uncontrollable "
                               "mode on the unit circle");
      memcpy(s->P0, P, sizeof s->P0); /* the P- it stands for */
    }
  } else if (p[P_GAIN].len != 1 || p[P_GAIN].array[0] != 0.0) {
    return fdi_param_error(ctx, P_GAIN, "is for mode = \"steady_state\"");
  }
  for (int i = 0; i < s->p; i++) s->gate[i] = GATE * sqrt(s->S[i * s->p + i]);
  small_model(s);
  kalman_reset(s);
  return FDI_OK;
}

/* x- = A x + B u for the next scan; with correlated noise and the whole measurement, by the
 * decorrelated model (A - J C, B - J D and the measured J y). 0 when it went non-finite (an
 * absurd input): the estimate has then started again from x0, P0. */
static int predict_state(kalman_state *s, const double *x, const double *u, const fdi_signal *Y,
                         int full) {
  int n = s->n, m = s->m, q = s->p;
  const double *Ap = full ? s->Af : s->A, *Bp = full ? s->Bf : s->B;
  for (int i = 0; i < n; i++) {
    double v = 0.0;
    for (int k = 0; k < n; k++) v += Ap[i * n + k] * x[k];
    for (int j = 0; j < m; j++) v += Bp[i * m + j] * u[j];
    for (int j = 0; full && s->correlated && j < q; j++)
      v += s->J[i * q + j] * (Y[j].v - s->y_op[j]);
    s->xp[i] = v;
  }
  for (int i = 0; i < n; i++)
    if (!isfinite(s->xp[i])) {
      kalman_reset_estimate(s);
      return 0;
    }
  return 1;
}

static void kalman_step(void *state, const fdi_io *io) {
  kalman_state *s = state;
  if (s->small && small_scan_at(s, io)) return;
  int n = s->n, m = s->m, q = s->p;
  const fdi_signal *U = io->in[IN_U], *Y = io->in[IN_Y];
  uint8_t in_q = FDI_GOOD;
  if (io->in_connected[IN_U])
    for (int j = 0; j < m; j++) {
      if (fdi_usable(&U[j])) {
        s->u[j] = U[j].v - s->u_op[j];
        in_q = fdi_worst(in_q, U[j].q);
      } else {
        in_q = FDI_UNCERTAIN; /* the last good input */
      }
    }
  /* the prediction of every output, and which measurements take part */
  int used[MAX], nu = 0;
  double yhat[MAX], e[MAX];
  for (int i = 0; i < q; i++) {
    double y = s->y_op[i];
    for (int k = 0; k < n; k++) y += s->C[i * n + k] * s->xp[k];
    for (int j = 0; j < m; j++) y += s->D[i * m + j] * s->u[j];
    yhat[i] = y;
    if (fdi_usable(&Y[i])) {
      e[i] = Y[i].v - y;
      used[nu++] = i;
    }
  }

  double x[MAX], z[MAX], *S = s->w.S, *L = s->w.L, *CP = s->w.CP;
  /* S over every output (its submatrix serves the subset) */
  if (s->steady) {
    memcpy(S, s->S, (size_t)(q * q) * sizeof *S);
  } else {
    fdi_mat_mul(s->C, s->Pp, CP, q, n, n);
    fdi_mat_mul_bt(CP, s->C, S, q, n, q);
    for (int i = 0; i < q * q; i++) S[i] += s->R[i];
    fdi_mat_symmetrise(S, q);
  }
  /* A measurement a million standard deviations off is no measurement (an overflowed or
   * absurd value): it is reported, but it does not correct the estimate, which would take
   * thousands of scans to forget it. */
  int gated[MAX] = {0}, kept = 0;
  for (int a = 0; a < nu; a++) {
    int i = used[a];
    if (!(fabs(e[i]) <= GATE * sqrt(S[i * q + i])))
      gated[i] = 1;
    else
      used[kept++] = i;
  }
  /* every measurement gated: the prediction itself is absurd (an absurd input drove it), and
   * the filter starts again from x0, P0 rather than coast on it */
  int diverged = nu > 0 && kept == 0;
  nu = kept;
  uint8_t y_q = FDI_GOOD;
  for (int a = 0; a < nu; a++) y_q = fdi_worst(y_q, Y[used[a]].q);
  int update = nu > 0 && (!s->steady || nu == q), factored = 0;
  double *Ss = s->w.Ss;
  if (!(s->steady && nu == q))
    for (int a = 0; a < nu; a++)
      for (int b = 0; b < nu; b++) Ss[a * nu + b] = S[used[a] * q + used[b]];
  const double *Lf = L; /* the factor of Ss: steady_state's own when every output is there */
  if (nu > 0) {
    if (s->steady && nu == q) {
      Lf = s->L;
      factored = 1;
    } else {
      factored = fdi_chol(Ss, L, nu) == 0;
    }
  }
  update &= factored;
  memcpy(x, s->xp, (size_t)n * sizeof *x);
  double *P = s->w.P;
  if (!s->steady) memcpy(P, s->Pp, (size_t)(n * n) * sizeof *P);
  if (update) {
    double *Kw = s->w.K, es[MAX];
    const double *K = s->steady ? s->K : Kw;
    for (int a = 0; a < nu; a++) es[a] = e[used[a]];
    if (!s->steady) {
      /* K = P- Cs' Ss^-1 row by row; P- Cs' is (Cs P-)', whose rows CP already holds */
      for (int i = 0; i < n; i++) {
        double r[MAX];
        for (int a = 0; a < nu; a++) r[a] = CP[used[a] * n + i];
        fdi_chol_forward(L, r, nu);
        fdi_chol_backward(L, r, nu);
        for (int a = 0; a < nu; a++) Kw[i * nu + a] = r[a];
      }
    }
    for (int i = 0; i < n; i++)
      for (int a = 0; a < nu; a++) x[i] += K[i * nu + a] * es[a];
    if (!s->steady) {
      /* The Joseph form (I - K Cs) P- (I - K Cs)' + K Rs K', evaluated as T + G K' with
       * T = P- - K Cs P- and G = K Rs - T Cs': the same expression, in a third of the work. */
      double *T = s->w.T, *G = s->w.KR, *TC = s->w.IKC;
      for (int i = 0; i < n; i++)
        for (int k = 0; k < n; k++) {
          double sum = s->Pp[i * n + k];
          for (int a = 0; a < nu; a++) sum -= K[i * nu + a] * CP[used[a] * n + k];
          T[i * n + k] = sum;
        }
      for (int i = 0; i < n; i++)
        for (int a = 0; a < nu; a++) {
          double tc = 0.0, kr = 0.0;
          for (int k = 0; k < n; k++) tc += T[i * n + k] * s->C[used[a] * n + k];
          for (int b = 0; b < nu; b++) kr += K[i * nu + b] * s->R[used[b] * q + used[a]];
          TC[i * nu + a] = tc;
          G[i * nu + a] = kr - tc;
        }
      for (int i = 0; i < n; i++)
        for (int j = i; j < n; j++) {
          double gi = 0.0, gj = 0.0;
          for (int a = 0; a < nu; a++)
            gi += G[i * nu + a] * K[j * nu + a], gj += G[j * nu + a] * K[i * nu + a];
          /* the mean of (i, j) and (j, i): P symmetric whatever the rounding */
          P[i * n + j] = P[j * n + i] = 0.5 * (T[i * n + j] + gi + T[j * n + i] + gj);
        }
    }
  }
  /* outputs */
  uint8_t x_q = fdi_worst(in_q, nu == q && update ? y_q : FDI_UNCERTAIN);
  for (int i = 0; i < n; i++) fdi_set(&io->out[OUT_X][i], x[i], x_q);
  for (int i = 0; i < q; i++) {
    fdi_set(&io->out[OUT_YHAT][i], yhat[i], in_q);
    io->out[OUT_E][i].q = FDI_BAD;
    io->out[OUT_Z][i].q = FDI_BAD;
  }
  for (int a = 0; a < nu; a++)
    fdi_set(&io->out[OUT_E][used[a]], e[used[a]], fdi_worst(in_q, Y[used[a]].q));
  for (int i = 0; i < q; i++)
    if (gated[i]) fdi_set(&io->out[OUT_E][i], e[i], FDI_UNCERTAIN);
  for (int i = 0; i < q * q; i++) fdi_set(&io->out[OUT_S][i], S[i], in_q);
  io->out[OUT_NIS][0].q = FDI_BAD;
  if (factored) {
    for (int a = 0; a < nu; a++) z[a] = e[used[a]];
    fdi_chol_forward(Lf, z, nu);
    double nis = 0.0;
    for (int a = 0; a < nu; a++) {
      nis += z[a] * z[a];
      fdi_set(&io->out[OUT_Z][used[a]], z[a], fdi_worst(in_q, Y[used[a]].q));
    }
    /* over fewer outputs it has fewer degrees of freedom: UNCERTAIN against the usual bound */
    fdi_set(&io->out[OUT_NIS][0], nis,
            fdi_worst(fdi_worst(in_q, y_q), nu == q ? FDI_GOOD : FDI_UNCERTAIN));
  }
  if (diverged) {
    kalman_reset_estimate(s);
    return;
  }
  /* the prediction for the next scan: by the decorrelated model with the whole measurement
   * (predict_state), and P- = A P A' + Q (Q' then), its upper triangle mirrored */
  int full = nu == q && update;
  if (!predict_state(s, x, s->u, Y, full) || s->steady) return;
  const double *Ap = full ? s->Af : s->A, *Qp = full ? s->Qf : s->Q;
  double *AP = s->w.AP;
  fdi_mat_mul(Ap, P, AP, n, n, n);
  for (int i = 0; i < n; i++)
    for (int j = i; j < n; j++) {
      double v = Qp[i * n + j];
      for (int k = 0; k < n; k++) v += AP[i * n + k] * Ap[j * n + k];
      s->Pp[i * n + j] = s->Pp[j * n + i] = v;
    }
  for (int i = 0; i < n * n; i++) /* an absurd input would poison every later scan */
    if (!isfinite(s->Pp[i])) {
      kalman_reset_estimate(s);
      break;
    }
}

const fdi_block_type fdi_type_kalman = {
    .name = "kalman",
    .summary = "Discrete Kalman filter: state estimate, innovations and their normalised form for "
               "fault detection",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(kalman_state),
    .init = kalman_init,
    .step = kalman_step,
    .reset = kalman_reset,
};
