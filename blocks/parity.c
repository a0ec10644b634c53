/*
 * parity - parity-equation residual generator (seed 003, eqs. 9-19):
 *
 *   xm(k+1) = A xm(k) + B u(k),   yhat(k) = C xm(k) + D u(k)       P(q) = C (qI - A)^-1 B + D
 *   R(k)    = W(q) [ y(k) - yhat(k) ]
 *
 * A model linearised at an operating point works in deviations: u = U - u_op, and the
 * measured Y is compared with y_op + yhat (u_op, y_op default 0).
 *
 * A parallel model of the plant driven by the inputs actually applied; W(q) is a post-filter,
 * the same for every channel, given by its coefficients in powers of q^-1:
 *   W(q) = (b0 + b1 q^-1 + ...) / (a0 + a1 q^-1 + ...)     (default W = 1)
 * to amplify faults in chosen frequency bands and damp noise. A single-input single-output P
 * may be given as a transfer function instead (num, den in powers of q^-1; realised in
 * controllable canonical form).
 *
 * Directional residuals (eqs. 11-19): with `faults` fault directions (Bf into the state, Df into
 * the outputs) and `decouple` (residual i must not see fault j), init sets R = W(q) M (y - yhat),
 * each row of M the unit row e_i minus its projection on the steady-state signatures
 * G_j = C (I - A)^-1 Bf_j + Df_j of the faults residual i must not see: insensitive to them in
 * steady state, and at every frequency for a direction that is static (a sensor fault, Df only).
 * M = I without it.
 *
 * Observer form (L given, n x p): xm(k+1) = A xm + B u + L (y - yhat), the measured outputs
 * pulling the model (A - L C checked stable at init); with L = A K for a Kalman gain K, R is the
 * filter's innovation. The decoupling then uses the observer's steady-state signatures
 * C (I - A + L C)^-1 (Bf - L Df) + Df.
 *
 * Quality: a BAD input U drives the model with the last good input and marks R UNCERTAIN; a
 * BAD output Y[k] freezes W's state for the residuals that use it and marks them BAD.
 */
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
  P_NUM,
  P_DEN,
  P_X0,
  P_WNUM,
  P_WDEN,
  P_UOP,
  P_YOP,
  P_FAULTS,
  P_BF,
  P_DF,
  P_DECOUPLE,
  P_INJECT
};
enum { MAX_N = 32, MAX_IO = 16, MAX_W = 8 };

static const double zero[] = {0.0}, one[] = {1.0};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_STATES, "states", 0, "model order n (0: from num/den)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0, .max = MAX_N),
    FDI_INT_PARAM(P_INPUTS, "inputs", 1, "number of inputs m (the U width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_IO),
    FDI_INT_PARAM(P_OUTPUTS, "outputs", 1, "number of outputs p (the Y and R width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_IO),
    FDI_MATRIX_PARAM(P_A, "A", zero, "n x n, row-major"),
    FDI_MATRIX_PARAM(P_B, "B", zero, "n x m, row-major"),
    FDI_MATRIX_PARAM(P_C, "C", zero, "p x n, row-major"),
    FDI_MATRIX_PARAM(P_D, "D", zero, "p x m, row-major (one 0 for none)"),
    [P_NUM] = {.name = "num",
               .kind = FDI_PARAM_REAL_ARRAY,
               .def_array = zero,
               .def_array_len = 1,
               .min_len = 1,
               .max_len = MAX_N + 1,
               .description = "SISO form: numerator in powers of q^-1 (with states = 0)"},
    [P_DEN] = {.name = "den",
               .kind = FDI_PARAM_REAL_ARRAY,
               .def_array = one,
               .def_array_len = 1,
               .min_len = 1,
               .max_len = MAX_N + 1,
               .description = "SISO form: denominator in powers of q^-1, den[0] != 0"},
    FDI_ONE_OR_N_PARAM(P_X0, "x0", zero, 0, 0, 0, NULL, "initial model state (one value: all)"),
    [P_WNUM] = {.name = "w_num",
                .kind = FDI_PARAM_REAL_ARRAY,
                .def_array = one,
                .def_array_len = 1,
                .min_len = 1,
                .max_len = MAX_W,
                .description = "post-filter W numerator, powers of q^-1"},
    [P_WDEN] = {.name = "w_den",
                .kind = FDI_PARAM_REAL_ARRAY,
                .def_array = one,
                .def_array_len = 1,
                .min_len = 1,
                .max_len = MAX_W,
                .description = "post-filter W denominator, w_den[0] != 0"},
    FDI_ONE_OR_N_PARAM(P_UOP, "u_op", zero, 0, 0, 0, NULL,
                       "operating point of U (a linearised model's inputs are U - u_op): one "
                       "value, or one per input"),
    FDI_ONE_OR_N_PARAM(
        P_YOP, "y_op", zero, 0, 0, 0, NULL,
        "operating point of Y (yhat = y_op + C xm + D (U - u_op)): one value, or one per output"),
    FDI_INT_PARAM(P_FAULTS, "faults", 0,
                  "number of fault directions (columns of Bf, Df) for decouple",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0, .max = MAX_IO),
    FDI_MATRIX_PARAM(P_BF, "Bf", zero, "fault input directions, n x faults (one 0 for none)"),
    FDI_MATRIX_PARAM(P_DF, "Df", zero,
                     "fault output directions, p x faults (one 0 for none; a sensor "
                     "fault on output i is the unit column e_i)"),
    FDI_MATRIX_PARAM(P_DECOUPLE, "decouple", zero,
                     "p x faults of 0/1: 1 makes residual i insensitive to fault j "
                     "(in steady state; exactly for output directions)"),
    FDI_MATRIX_PARAM(P_INJECT, "L", zero,
                     "output injection, n x p: xm(k+1) = A xm + B u + L (y - yhat), an observer "
                     "instead of the parallel model (one 0: none)"),
};

static const fdi_port_desc inputs[] = {
    {.name = "U", .width_param = "inputs", .description = "plant inputs, as applied"},
    {.name = "Y", .width_param = "outputs", .description = "measured plant outputs"},
};
static const fdi_port_desc outputs[] = {
    {.name = "R", .width_param = "outputs", .description = "residuals W(q) M (y - yhat)"},
    {.name = "YHAT", .width_param = "outputs", .description = "model outputs"},
};

typedef struct {
  int n, m, p, nw;
  double A[MAX_N * MAX_N], B[MAX_N * MAX_IO], C[MAX_IO * MAX_N], D[MAX_IO * MAX_IO];
  double L[MAX_N * MAX_IO]; /* output injection (0: the parallel model) */
  int observer;
  double x[MAX_N], x0[MAX_N], u[MAX_IO]; /* u: last good input, as a deviation from u_op */
  double u_op[MAX_IO], y_op[MAX_IO];
  double wb[MAX_W], wa[MAX_W]; /* normalised, wa[0] = 1 */
  double wz[MAX_IO][MAX_W];    /* transposed direct form II state per channel */
  double M[MAX_IO * MAX_IO];   /* residual directions: R = W(q) M (y - yhat), M = I by default */
} parity_state;

/* Copies a row-major matrix parameter after checking its size. */
/* num/den in powers of q^-1 to controllable canonical form (strictly proper part in A, B, C,
 * the direct term in D): y = (b0 + b1 z^-1 + ... ) / (1 + a1 z^-1 + ...) u. */
static fdi_status from_transfer_function(parity_state *s, fdi_init_ctx *ctx) {
  const fdi_param_value *num = &ctx->params[P_NUM], *den = &ctx->params[P_DEN];
  if (s->m != 1 || s->p != 1)
    return fdi_param_error(ctx, P_NUM, "the transfer-function form is single-input single-output");
  if (den->array[0] == 0.0) return fdi_param_error(ctx, P_DEN, "den[0] must not be 0");
  int n = (num->len > den->len ? num->len : den->len) - 1;
  double a[MAX_N + 1] = {0}, b[MAX_N + 1] = {0};
  for (int i = 0; i < den->len; i++) a[i] = den->array[i] / den->array[0];
  for (int i = 0; i < num->len; i++) b[i] = num->array[i] / den->array[0];
  s->n = n;
  memset(s->A, 0, sizeof s->A);
  memset(s->B, 0, sizeof s->B);
  memset(s->C, 0, sizeof s->C);
  for (int j = 0; j < n; j++) s->A[j] = -a[j + 1];       /* first row */
  for (int i = 1; i < n; i++) s->A[i * n + i - 1] = 1.0; /* shift */
  if (n > 0) s->B[0] = 1.0;
  for (int j = 0; j < n; j++) s->C[j] = b[j + 1] - b[0] * a[j + 1];
  s->D[0] = b[0];
  return FDI_OK;
}

/* Solves A x = b (n x n, row-major, overwritten) by elimination with partial pivoting, x into b;
 * 0 when A is singular. Init only. */
static int solve(double *A, double *b, int n) {
  for (int c = 0; c < n; c++) {
    int piv = c;
    for (int r = c + 1; r < n; r++)
      if (fabs(A[r * n + c]) > fabs(A[piv * n + c])) piv = r;
    if (!(fabs(A[piv * n + c]) > 1e-12)) return 0;
    for (int k = 0; k < n && piv != c; k++) {
      double t = A[c * n + k];
      A[c * n + k] = A[piv * n + k], A[piv * n + k] = t;
    }
    double t = b[c];
    b[c] = b[piv], b[piv] = t;
    for (int r = c + 1; r < n; r++) {
      double f = A[r * n + c] / A[c * n + c];
      for (int k = c; k < n; k++) A[r * n + k] -= f * A[c * n + k];
      b[r] -= f * b[c];
    }
  }
  for (int i = n - 1; i >= 0; i--) {
    for (int k = i + 1; k < n; k++) b[i] -= A[i * n + k] * b[k];
    b[i] /= A[i * n + i];
  }
  return 1;
}

/* The observer form: L (n x p) with A - L C stable, or none. */
static fdi_status take_injection(parity_state *s, fdi_init_ctx *ctx) {
  int n = s->n, q = s->p;
  memset(s->L, 0, sizeof s->L);
  s->observer = 0;
  const fdi_param_value *v = &ctx->params[P_INJECT];
  if (v->len == 1 && v->array[0] == 0.0) return FDI_OK;
  if (n > FDI_LINALG_MAX)
    return fdi_param_error(ctx, P_INJECT, "the observer form takes at most %d states, not %d",
                           FDI_LINALG_MAX, n);
  fdi_status st = fdi_take_matrix(ctx, P_INJECT, s->L, n, q, 0, "n x p");
  if (st != FDI_OK) return st;
  double F[FDI_LINALG_MAX * FDI_LINALG_MAX], W[FDI_LINALG_MAX * FDI_LINALG_MAX] = {0};
  double X[FDI_LINALG_MAX * FDI_LINALG_MAX];
  for (int i = 0; i < n; i++) {
    W[i * n + i] = 1.0;
    for (int k = 0; k < n; k++) {
      double lc = 0.0;
      for (int j = 0; j < q; j++) lc += s->L[i * q + j] * s->C[j * n + k];
      F[i * n + k] = s->A[i * n + k] - lc;
    }
  }
  if (fdi_dlyap(F, W, n, X) != 0)
    return fdi_param_error(ctx, P_INJECT, "A - L C is not stable: the observer would diverge");
  s->observer = 1;
  return FDI_OK;
}

/* Directional residuals (seed 003 eqs. 11-19): the steady-state fault signatures
 * G = C (I - A)^-1 Bf + Df (p x nf), and for each residual i the row m_i = e_i minus its
 * projection on the signatures of the faults it must not see (Gram-Schmidt over them), so
 * that m_i G_j = 0 for those faults j. */
static fdi_status design_directions(parity_state *s, fdi_init_ctx *ctx) {
  const fdi_param_value *p = ctx->params;
  int nf = (int)p[P_FAULTS].integer, n = s->n, q = s->p;
  for (int i = 0; i < q; i++)
    for (int k = 0; k < q; k++) s->M[i * q + k] = i == k;
  if (nf == 0) return FDI_OK;
  double Bf[MAX_N * MAX_IO] = {0}, Df[MAX_IO * MAX_IO] = {0}, G[MAX_IO * MAX_IO] = {0};
  const fdi_param_value *bf = &p[P_BF], *df = &p[P_DF], *dc = &p[P_DECOUPLE];
  int no_bf = bf->len == 1 && bf->array[0] == 0.0, no_df = df->len == 1 && df->array[0] == 0.0;
  if (!no_bf && bf->len != n * nf)
    return fdi_param_error(ctx, P_BF, "has %d elements; n x faults = %d x %d needs %d", bf->len, n,
                           nf, n * nf);
  if (!no_df && df->len != q * nf)
    return fdi_param_error(ctx, P_DF, "has %d elements; p x faults = %d x %d needs %d", df->len, q,
                           nf, q * nf);
  if (dc->len != q * nf)
    return fdi_param_error(ctx, P_DECOUPLE, "has %d elements; p x faults = %d x %d needs %d",
                           dc->len, q, nf, q * nf);
  if (!no_bf) memcpy(Bf, bf->array, (size_t)(n * nf) * sizeof *Bf);
  if (!no_df) memcpy(Df, df->array, (size_t)(q * nf) * sizeof *Df);
  for (int j = 0; j < nf; j++) {
    /* column j: C (I - A)^-1 Bf_j + Df_j; for the observer form, whose error obeys
     * e(k+1) = (A - L C) e + (Bf - L Df) f, C (I - A + L C)^-1 (Bf_j - L Df_j) + Df_j */
    double IA[MAX_N * MAX_N], x[MAX_N];
    for (int a = 0; a < n; a++) {
      x[a] = Bf[a * nf + j];
      for (int k = 0; k < q; k++) x[a] -= s->L[a * q + k] * Df[k * nf + j];
      for (int b = 0; b < n; b++) {
        double lc = 0.0;
        for (int k = 0; k < q; k++) lc += s->L[a * q + k] * s->C[k * n + b];
        IA[a * n + b] = (a == b) - s->A[a * n + b] + lc;
      }
    }
    if (n > 0 && (!no_bf || s->observer) && !solve(IA, x, n))
      return fdi_param_error(ctx, P_BF,
                             "A has an eigenvalue at 1: a fault input has no steady "
                             "state to decouple");
    for (int i = 0; i < q; i++) {
      double v = Df[i * nf + j];
      for (int a = 0; a < n && (!no_bf || s->observer); a++) v += s->C[i * n + a] * x[a];
      G[i * nf + j] = v;
    }
  }
  for (int i = 0; i < q; i++) {
    double basis[MAX_IO][MAX_IO];
    int nb = 0;
    double *m = s->M + i * q;
    for (int j = 0; j < nf; j++) {
      if (dc->array[i * nf + j] == 0.0) continue;
      double v[MAX_IO], norm = 0.0;
      for (int k = 0; k < q; k++) v[k] = G[k * nf + j];
      for (int b = 0; b < nb; b++) { /* orthogonalise against the signatures taken so far */
        double d = 0.0;
        for (int k = 0; k < q; k++) d += v[k] * basis[b][k];
        for (int k = 0; k < q; k++) v[k] -= d * basis[b][k];
      }
      for (int k = 0; k < q; k++) norm += v[k] * v[k];
      if (!(norm > 1e-24)) continue; /* a signature already spanned (or zero) */
      norm = sqrt(norm);
      for (int k = 0; k < q; k++) basis[nb][k] = v[k] / norm;
      nb++;
    }
    for (int b = 0; b < nb; b++) {
      double d = 0.0;
      for (int k = 0; k < q; k++) d += m[k] * basis[b][k];
      for (int k = 0; k < q; k++) m[k] -= d * basis[b][k];
    }
    double left = 0.0;
    for (int k = 0; k < q; k++) left += m[k] * m[k];
    if (!(left > 1e-12))
      return fdi_param_error(
          ctx, P_DECOUPLE, "residual %d: insensitive to those faults it sees no output at all", i);
  }
  return FDI_OK;
}

static void parity_reset(void *state) {
  parity_state *s = state;
  memcpy(s->x, s->x0, sizeof s->x);
  memset(s->u, 0, sizeof s->u); /* at the operating point until a good input comes */
  memset(s->wz, 0, sizeof s->wz);
}

static fdi_status parity_init(void *state, fdi_init_ctx *ctx) {
  parity_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->n = (int)p[P_STATES].integer;
  s->m = (int)p[P_INPUTS].integer;
  s->p = (int)p[P_OUTPUTS].integer;
  fdi_status st = FDI_OK;
  if (s->n == 0) {
    st = from_transfer_function(s, ctx);
  } else {
    if ((st = fdi_take_matrix(ctx, P_A, s->A, s->n, s->n, 0, "n x n")) == FDI_OK &&
        (st = fdi_take_matrix(ctx, P_B, s->B, s->n, s->m, 0, "n x m")) == FDI_OK &&
        (st = fdi_take_matrix(ctx, P_C, s->C, s->p, s->n, 0, "p x n")) == FDI_OK)
      st = fdi_take_matrix(ctx, P_D, s->D, s->p, s->m, 1, "p x m");
  }
  if (st != FDI_OK) return st;
  if ((st = fdi_param_one_or_n(ctx, P_X0, s->n)) != FDI_OK) return st;
  for (int i = 0; i < s->n; i++) s->x0[i] = fdi_param_elem(&p[P_X0], i);
  if ((st = fdi_param_one_or_n(ctx, P_UOP, s->m)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_YOP, s->p)) != FDI_OK)
    return st;
  for (int j = 0; j < s->m; j++) s->u_op[j] = fdi_param_elem(&p[P_UOP], j);
  for (int i = 0; i < s->p; i++) s->y_op[i] = fdi_param_elem(&p[P_YOP], i);
  const fdi_param_value *wb = &p[P_WNUM], *wa = &p[P_WDEN];
  if (wa->array[0] == 0.0) return fdi_param_error(ctx, P_WDEN, "w_den[0] must not be 0");
  s->nw = wb->len > wa->len ? wb->len : wa->len;
  memset(s->wb, 0, sizeof s->wb);
  memset(s->wa, 0, sizeof s->wa);
  for (int i = 0; i < wb->len; i++) s->wb[i] = wb->array[i] / wa->array[0];
  for (int i = 0; i < wa->len; i++) s->wa[i] = wa->array[i] / wa->array[0];
  if ((st = take_injection(s, ctx)) != FDI_OK || (st = design_directions(s, ctx)) != FDI_OK)
    return st;
  parity_reset(s);
  return FDI_OK;
}

/* One sample through W for channel c (transposed direct form II). */
static double post_filter(parity_state *s, int c, double e) {
  double *z = s->wz[c], y = s->wb[0] * e + z[0];
  for (int i = 0; i + 1 < s->nw; i++) {
    double next = i + 2 < s->nw ? z[i + 1] : 0.0;
    z[i] = s->wb[i + 1] * e - s->wa[i + 1] * y + next;
  }
  return y;
}

static void parity_step(void *state, const fdi_io *io) {
  parity_state *s = state;
  const fdi_signal *U = io->in[0], *Y = io->in[1];
  uint8_t qu = FDI_GOOD;
  for (int j = 0; j < s->m; j++) {
    if (fdi_usable(&U[j])) {
      s->u[j] = U[j].v - s->u_op[j];
      qu = fdi_worst(qu, U[j].q);
    } else {
      qu = FDI_UNCERTAIN; /* the model goes on with the last good input */
    }
  }
  double e[MAX_IO];
  uint8_t qe[MAX_IO];
  for (int i = 0; i < s->p; i++) {
    double yh = s->y_op[i];
    for (int k = 0; k < s->n; k++) yh += s->C[i * s->n + k] * s->x[k];
    for (int j = 0; j < s->m; j++) yh += s->D[i * s->m + j] * s->u[j];
    fdi_set(&io->out[1][i], yh, qu);
    int ok = fdi_usable(&Y[i]);
    e[i] = ok ? Y[i].v - yh : 0.0;
    qe[i] = ok ? fdi_worst(qu, Y[i].q) : (uint8_t)FDI_BAD;
  }
  for (int i = 0; i < s->p; i++) { /* R_i = W(q) m_i (y - yhat): BAD if an output it uses is */
    double v = 0.0;
    uint8_t q = FDI_GOOD;
    for (int k = 0; k < s->p; k++)
      if (s->M[i * s->p + k] != 0.0) v += s->M[i * s->p + k] * e[k], q = fdi_worst(q, qe[k]);
    if (q == FDI_BAD) {
      io->out[0][i].q = FDI_BAD;
      continue;
    }
    fdi_set(&io->out[0][i], post_filter(s, i, v), q);
  }
  double next[MAX_N];
  for (int i = 0; i < s->n; i++) {
    double v = 0.0;
    for (int k = 0; k < s->n; k++) v += s->A[i * s->n + k] * s->x[k];
    for (int j = 0; j < s->m; j++) v += s->B[i * s->m + j] * s->u[j];
    /* the observer form: the measured outputs pull the model (a BAD one does not: e = 0) */
    for (int k = 0; s->observer && k < s->p; k++) v += s->L[i * s->p + k] * e[k];
    next[i] = v;
  }
  for (int i = 0; i < s->n; i++)
    if (!isfinite(next[i])) return; /* an unstable model must not poison the state */
  memcpy(s->x, next, (size_t)s->n * sizeof *next);
}

const fdi_block_type fdi_type_parity = {
    .name = "parity",
    .summary =
        "Parity-equation residuals W(q)[y - P(q)u] from a discrete model (A, B, C, D or num/den)",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(parity_state),
    .init = parity_init,
    .step = parity_step,
    .reset = parity_reset,
};
