/*
 * rls - recursive least squares with a variable forgetting factor, MIMO (seed 000, SPEC.md
 * section 2): one MISO estimator and one forgetting factor per output j.
 *
 *   phi(k)     = [y(k+1-d) for d in y_delays; u(k+1-d) for d in u_delays; 1 if constant]
 *   yhat_j(k)  = theta_j^T phi(k-1),     e_j(k) = y_j(k) - yhat_j(k)
 *   K          = P phi / (lambda_j + phi^T P phi)
 *   theta_j   += m_j K e_j,   P = (P - K phi^T P) / lambda_j          (only when m_j = 1)
 *
 * P is kept as U D U^T (Bierman's UD factorisation: U unit upper triangular, D > 0), so it stays
 * symmetric and positive definite whatever the rounding; its trace is bounded by trace_max
 * (D scaled down when it would exceed it), and a rising RESET input restarts the
 * identification as after init (theta0, P = G I). A sample too large to square (1e150) is
 * skipped, and an update that would leave U, D or theta non-finite is dropped (theta kept, P
 * back to G I): a wild sample never makes the estimate NaN.
 *
 * Forgetting factor per output:
 *   constant     lambda = lambda0
 *   exponential  lambda(k+1) = lambda0 lambda(k) + (1 - lambda0)                 (eq. 14)
 *                from lambda(0) = lambda_start (default lambda0): 1 - (1 - lambda(0)) lambda0^k
 *   fuzzy        lambda(k+1) = Mamdani box(lambda(k), d_eps(k)),
 *                d_eps(k) = sign (e(k) - e(k-N)) / N                              (eq. 17)
 * The box (fuzzy.h): d_eps Negative / Null / Positive with breakpoints eta_min, eta_max;
 * lambda Small / Mean / Great on lambda_points = [0.8, 0.85, 0.9, 0.95, 1.0]; the rule table
 * `rules` (row d_eps, column lambda(k), entry lambda(k+1): 0 Small, 1 Mean, 2 Great) defaults
 * to the paper's table 1; centre of gravity, exact.
 *
 * Adaptation switch (eqs. 7-10), when su or sy > 0: m_j = 1 when some input moved,
 * |u_i(k) - u_i(k-1)| / u_max_i > su (su > 0), or the prediction missed, |e_j| / y_n_j > sy
 * (sy > 0); a criterion whose threshold is 0 is off. Otherwise theta_j and P_j are frozen (the
 * guard against covariance wind-up).
 *
 * theta(0) is theta0 (ny x n_theta, row-major) or, with batch > 0, the least-squares fit of the
 * first `batch` samples (normal equations accumulated on the fly, solved by Cholesky).
 *
 * Observer switch (seed 001, observer_switch.h), per output: RN = (E - mu) / (3 sigma), FLAG
 * once |RN| stays beyond the limit; mode switched then feeds (1 - gamma_f) y + gamma_f yhat back
 * into the regressor and stops that output's adaptation, so that the estimator learns the fault
 * neither through its regressor nor through theta, until ACK. one_step (the default) is the
 * estimator as it was, with RN and FLAG beside it.
 *
 * Quality: a BAD or non-finite Y or U freezes every update while it is in the regressor window
 * and marks the outputs BAD (held). Outputs: YHAT, E, LAMBDA, RPRIME = 1 - lambda (the fault
 * residual of seed 000, section 3.2), THETA (ny x n_theta), M (adaptation flags), TRACE, RN,
 * GAMMA, FLAG.
 */
#include <string.h>

#include "rls.h"

#include "builtin.h"
#include "fuzzy.h"
#include "observer_switch.h"

enum { MAX_Y = 8, MAX_U = 8, MAX_D = 8, MAX_THETA = 32, MAX_WIN = 64 };

enum {
  P_OUTPUTS,
  P_INPUTS,
  P_YD,
  P_UD,
  P_CONST,
  P_FORGET,
  P_LAMBDA0,
  P_G,
  P_THETA0,
  P_BATCH,
  P_TRACE,
  P_SU,
  P_SY,
  P_UMAX,
  P_YN,
  P_ETA_MIN,
  P_ETA_MAX,
  P_LPTS,
  P_RULES,
  P_SIGN,
  P_WINDOW,
  P_LSTART,
  P_ETA_UNIT,
  P_CALIB,
  P_NOISE_RATE,
  P_MODE, /* and on: the observer switch, per output */
  N_PARAMS = P_MODE + FDI_OBSERVER_SWITCH_N_PARAMS
};

static const char *const forgetting[] = {"constant", "exponential", "fuzzy", 0};
static const char *const eta_units[] = {"absolute", "noise", 0};
#define NOISE_GATE 4.0 /* noise_rate: a d_eps beyond 4 sigma is a change, not noise */
enum { F_CONST, F_EXP, F_FUZZY };
static const double one_delay[] = {1.0}, zero[] = {0.0}, one[] = {1.0};

static const fdi_param_desc params[N_PARAMS] = {
    FDI_INT_PARAM(P_OUTPUTS, "outputs", 1, "model outputs ny (the Y width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_Y),
    FDI_INT_PARAM(P_INPUTS, "inputs", 1, "model inputs nu (the U width; u_delays = [] for none)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_U),
    [P_YD] = {.name = "y_delays",
              .kind = FDI_PARAM_REAL_ARRAY,
              .def_array = one_delay,
              .def_array_len = 1,
              .min_len = 0,
              .max_len = MAX_D,
              .limits = FDI_HAS_MIN | FDI_HAS_MAX,
              .min = 1,
              .max = MAX_D,
              .description = "delays of all outputs in the regressor"},
    [P_UD] = {.name = "u_delays",
              .kind = FDI_PARAM_REAL_ARRAY,
              .def_array = one_delay,
              .def_array_len = 1,
              .min_len = 0,
              .max_len = MAX_D,
              .limits = FDI_HAS_MIN | FDI_HAS_MAX,
              .min = 1,
              .max = MAX_D,
              .description = "delays of all inputs in the regressor"},
    FDI_BOOL_PARAM(P_CONST, "constant", 0, "add a constant 1 to the regressor (an offset)"),
    FDI_ENUM_PARAM(P_FORGET, "forgetting", "fuzzy", forgetting, "constant, exponential or fuzzy"),
    FDI_REAL_PARAM(
        P_LAMBDA0, "lambda0", 0.96,
        "constant: lambda; exponential: the rate lambda0 (0.95 to 0.99); fuzzy: lambda(0)",
        .limits = FDI_HAS_MIN | FDI_HAS_MAX | FDI_MIN_OPEN, .min = 0.0, .max = 1.0),
    FDI_REAL_PARAM(P_G, "G", 0.1, "P(0) = G I", .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
    FDI_MATRIX_PARAM(P_THETA0, "theta0", zero,
                     "initial parameters, ny x n_theta row-major (one value: all)"),
    FDI_INT_PARAM(P_BATCH, "batch", 0,
                  "samples of a batch least-squares fit for theta(0) (0: theta0)",
                  .limits = FDI_HAS_MIN, .min = 0),
    FDI_REAL_PARAM(P_TRACE, "trace_max", 1e6, "bound on trace(P)",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
    FDI_REAL_PARAM(P_SU, "su", 0.0, "adaptation switch: input-move threshold S_u (0: off)",
                   .limits = FDI_HAS_MIN, .min = 0.0),
    FDI_REAL_PARAM(P_SY, "sy", 0.0, "adaptation switch: prediction-miss threshold S_y (0: off)",
                   .limits = FDI_HAS_MIN, .min = 0.0),
    FDI_ONE_OR_N_PARAM(P_UMAX, "u_max", one, FDI_HAS_MIN | FDI_MIN_OPEN, 0.0, 0, NULL,
                       "input scale of the switch: one value, or one per input"),
    FDI_ONE_OR_N_PARAM(P_YN, "y_n", one, FDI_HAS_MIN | FDI_MIN_OPEN, 0.0, 0, NULL,
                       "nominal outputs of the switch: one value, or one per output"),
    FDI_REAL_PARAM(P_ETA_MIN, "eta_min", 1.25, "fuzzy: d_eps is Null within +/- eta_min",
                   .limits = FDI_HAS_MIN, .min = 0.0),
    FDI_REAL_PARAM(P_ETA_MAX, "eta_max", 10.0,
                   "fuzzy: d_eps is fully Negative/Positive beyond +/- eta_max",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
    [P_LPTS] = {.name = "lambda_points",
                .kind = FDI_PARAM_REAL_ARRAY,
                .def_array = fdi_seed000_lambda_points,
                .def_array_len = 5,
                .min_len = 5,
                .max_len = 5,
                .limits = FDI_HAS_MIN | FDI_HAS_MAX,
                .min = 0.0,
                .max = 1.0,
                .description =
                    "fuzzy: Small 1 up to [1], Mean peak [2], Great 1 from [3]; universe [0]..[4]"},
    [P_RULES] = {.name = "rules",
                 .kind = FDI_PARAM_REAL_ARRAY,
                 .def_array = fdi_seed000_rules,
                 .def_array_len = 9,
                 .min_len = 9,
                 .max_len = 9,
                 .limits = FDI_HAS_MIN | FDI_HAS_MAX,
                 .min = 0.0,
                 .max = 2.0,
                 .description =
                     "fuzzy: 3 x 3, rows d_eps Neg/Null/Pos, columns lambda S/M/G; 0 S, 1 M, 2 G"},
    FDI_REAL_PARAM(P_SIGN, "error_sign", 1.0, "fuzzy: +1 e = y - yhat, -1 e = yhat - y",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = -1.0, .max = 1.0),
    FDI_INT_PARAM(P_WINDOW, "window", 5, "fuzzy: N of d_eps = (e(k) - e(k-N)) / N",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_WIN - 1),
    FDI_REAL_PARAM(P_LSTART, "lambda_start", 0.0,
                   "exponential and fuzzy: lambda(0) (0: lambda0); exponential then rises as 1 - "
                   "(1 - lambda(0)) lambda0^k",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0.0, .max = 1.0),
    FDI_ENUM_PARAM(P_ETA_UNIT, "eta_unit", "absolute", eta_units,
                   "fuzzy: eta_min and eta_max in the error's units (absolute), or in standard "
                   "deviations of d_eps measured over the first `calibrate` samples (noise)"),
    FDI_INT_PARAM(P_CALIB, "calibrate", 50,
                  "fuzzy: samples of d_eps whose RMS is its noise (NOISE); eta_unit = noise holds "
                  "lambda until then",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 2, .max = 1000000),
    FDI_REAL_PARAM(P_NOISE_RATE, "noise_rate", 0.0,
                   "fuzzy: after calibration, NOISE^2 follows d_eps^2 at this rate (samples within "
                   "4 NOISE only; 0: held)",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX | FDI_MAX_OPEN, .min = 0.0, .max = 1.0),
    FDI_OBSERVER_SWITCH_PARAMS(P_MODE),
};

/* n_theta = ny len(y_delays) + nu len(u_delays) + constant; THETA holds ny of them. */
static int n_theta(const fdi_param_value *p) {
  int nu = (int)p[P_INPUTS].integer;
  return (int)p[P_OUTPUTS].integer * p[P_YD].len + (nu > 0 ? nu * p[P_UD].len : 0) +
         (int)p[P_CONST].integer;
}
static int theta_width(const fdi_param_value *p) {
  int w = (int)p[P_OUTPUTS].integer * n_theta(p);
  return w > 0 ? w : 1;
}

static const fdi_port_desc inputs[] = {
    {.name = "Y", .width_param = "outputs", .description = "measured outputs"},
    {.name = "U", .width_param = "inputs", .optional = 1, .description = "inputs"},
    {.name = "RESET",
     .optional = 1,
     .description = "rising edge: restart the identification (theta0, P = G I, history cleared)"},
    FDI_OBSERVER_SWITCH_RESET_NAMED("ACK"),
};
static const fdi_port_desc outputs[] = {
    {.name = "YHAT", .width_param = "outputs", .description = "one-step predictions"},
    {.name = "E", .width_param = "outputs", .description = "prediction errors y - yhat"},
    {.name = "LAMBDA", .width_param = "outputs", .description = "forgetting factors"},
    {.name = "RPRIME", .width_param = "outputs", .description = "1 - lambda, the fuzzy residual"},
    {.name = "THETA",
     .width_of = theta_width,
     .description = "parameters, ny x n_theta, row-major"},
    {.name = "M", .width_param = "outputs", .description = "1 while adapting"},
    {.name = "TRACE",
     .width_param = "outputs",
     .description = "trace of P (covariance wind-up shows here)"},
    FDI_OBSERVER_SWITCH_OUTPUTS_OF("outputs"),
    {.name = "NOISE",
     .width_param = "outputs",
     .description = "fuzzy: the noise of d_eps (RMS; UNCERTAIN while calibrating)"},
};
enum { OUT_NOISE = 10 };

typedef struct {
  int ny, nu, nyd, nud, cst, nth, forget, window, batch, batch_left, depth;
  int yd[MAX_D], ud[MAX_D];
  double lambda0, lambda_start, G, trace_max, su, sy, sign;
  double umax[MAX_U], yn[MAX_Y];
  fdi_fis fis;
  fdi_fis_memo memo[MAX_Y]; /* per output: the box's last levels and lambda */
  /* history of y and u, newest first after push: hy[d][i] = y_i(k - d) */
  double hy[MAX_D + 1][MAX_Y], hu[MAX_D + 1][MAX_U];
  int filled, clean; /* samples in the history; samples since the last bad one */
  double phi[MAX_THETA];
  int have_phi;
  /* Per output j, in the extra memory sized from the parameters (rls_extra): */
  double *theta[MAX_Y], *theta0[MAX_Y]; /* n_theta each */
  double *U[MAX_Y], *D[MAX_Y];          /* P = U D U^T: n_theta^2 and n_theta */
  double *ering[MAX_Y];                 /* window + 1 errors */
  double *r[MAX_Y], *R;                 /* batch normal equations: n_theta, n_theta^2 shared */
  double lambda[MAX_Y];
  double trace[MAX_Y]; /* trace(P) of each output, kept as U and D change */
  int ecount;
  double last_reset;
  int batch_failed; /* the batch fit was singular: theta0 kept, outputs UNCERTAIN */
  fdi_observer_switch sw[MAX_Y];
  /* the noise of d_eps per output: sum of squares and samples while calibrating, then its RMS */
  int eta_noise, calib, noise_n[MAX_Y];
  double noise_rate, noise_sum[MAX_Y], noise[MAX_Y];
} rls_state;

/* Doubles of extra memory: per output theta, theta0, U, D, errors, r; and R once. */
static size_t extra_doubles(int ny, int nth, int window) {
  return (size_t)ny * ((size_t)nth * (4 + (size_t)nth) + (size_t)window + 1) +
         (size_t)nth * (size_t)nth;
}

static size_t rls_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  int nth = n_theta(p);
  if (nth < 1 || nth > MAX_THETA) return 0; /* init refuses it */
  return extra_doubles((int)p[P_OUTPUTS].integer, nth, (int)p[P_WINDOW].integer) * sizeof(double);
}

static void place(rls_state *s, double *mem) {
  int n = s->nth;
  for (int j = 0; j < s->ny; j++) {
    s->theta[j] = mem, mem += n;
    s->theta0[j] = mem, mem += n;
    s->U[j] = mem, mem += n * n;
    s->D[j] = mem, mem += n;
    s->ering[j] = mem, mem += s->window + 1;
    s->r[j] = mem, mem += n;
  }
  s->R = mem;
}

static double trace_of(const rls_state *s, int j);

static void reset_covariance(rls_state *s, int j) {
  for (int a = 0; a < s->nth; a++) {
    for (int b = 0; b < s->nth; b++) s->U[j][a * s->nth + b] = a == b;
    s->D[j][a] = s->G;
  }
  s->trace[j] = trace_of(s, j);
}

static void rls_reset(void *state) {
  rls_state *s = state;
  for (int j = 0; j < s->ny; j++) {
    memcpy(s->theta[j], s->theta0[j], (size_t)s->nth * sizeof(double));
    memset(s->ering[j], 0, (size_t)(s->window + 1) * sizeof(double));
    memset(s->r[j], 0, (size_t)s->nth * sizeof(double));
    reset_covariance(s, j);
    s->lambda[j] = s->forget != F_CONST && s->lambda_start > 0.0 ? s->lambda_start : s->lambda0;
    s->memo[j] = (fdi_fis_memo){.valid = 0};
    s->noise_n[j] = 0, s->noise_sum[j] = s->noise[j] = 0.0;
  }
  memset(s->hy, 0, sizeof s->hy);
  memset(s->hu, 0, sizeof s->hu);
  memset(s->R, 0, (size_t)(s->nth * s->nth) * sizeof(double));
  s->filled = s->clean = s->have_phi = s->ecount = 0;
  s->batch_left = s->batch;
  s->last_reset = 0.0;
  s->batch_failed = 0;
  for (int j = 0; j < s->ny; j++) fdi_observer_switch_reset(&s->sw[j]);
}

static void build_fis(rls_state *s, const fdi_param_value *p) {
  fdi_fis_forgetting_box(&s->fis, p[P_ETA_MIN].real, p[P_ETA_MAX].real, p[P_LPTS].array,
                         p[P_RULES].array);
}

static fdi_status rls_init(void *state, fdi_init_ctx *ctx) {
  rls_state *s = state;
  const fdi_param_value *p = ctx->params;
  memset(s, 0, sizeof *s);
  s->ny = (int)p[P_OUTPUTS].integer;
  s->nu = (int)p[P_INPUTS].integer;
  s->nyd = p[P_YD].len;
  s->nud = s->nu > 0 ? p[P_UD].len : 0;
  s->cst = (int)p[P_CONST].integer;
  s->nth = s->ny * s->nyd + s->nu * s->nud + s->cst;
  if (s->nth < 1) return fdi_param_error(ctx, P_YD, "the regressor is empty");
  if (s->nth > MAX_THETA)
    return fdi_param_error(ctx, P_YD, "the regressor has %d elements, at most %d", s->nth,
                           MAX_THETA);
  for (int i = 0; i < s->nyd; i++) {
    s->yd[i] = (int)p[P_YD].array[i];
    if (s->yd[i] != p[P_YD].array[i]) return fdi_param_error(ctx, P_YD, "delays are integers");
    if (s->yd[i] > s->depth) s->depth = s->yd[i];
  }
  for (int i = 0; i < s->nud; i++) {
    s->ud[i] = (int)p[P_UD].array[i];
    if (s->ud[i] != p[P_UD].array[i]) return fdi_param_error(ctx, P_UD, "delays are integers");
    if (s->ud[i] > s->depth) s->depth = s->ud[i];
  }
  if (s->nu > 0 && ctx->in_width[1] != s->nu)
    return fdi_param_error(ctx, P_INPUTS, "U has width %d", ctx->in_width[1]);
  s->forget = (int)p[P_FORGET].integer;
  s->lambda0 = p[P_LAMBDA0].real;
  s->lambda_start = p[P_LSTART].real;
  s->G = p[P_G].real;
  s->trace_max = p[P_TRACE].real;
  s->su = p[P_SU].real;
  s->sy = p[P_SY].real;
  s->sign = p[P_SIGN].real >= 0.0 ? 1.0 : -1.0;
  s->window = (int)p[P_WINDOW].integer;
  s->batch = (int)p[P_BATCH].integer;
  s->eta_noise = p[P_ETA_UNIT].integer == 1;
  s->calib = (int)p[P_CALIB].integer;
  s->noise_rate = p[P_NOISE_RATE].real;
  const int sized[] = {P_UMAX, P_YN};
  const int want[] = {s->nu, s->ny};
  for (int a = 0; a < 2; a++) {
    fdi_status st = fdi_param_one_or_n(ctx, sized[a], want[a]);
    if (st != FDI_OK) return st;
  }
  for (int i = 0; i < s->nu; i++) s->umax[i] = fdi_param_elem(&p[P_UMAX], i);
  for (int j = 0; j < s->ny; j++) s->yn[j] = fdi_param_elem(&p[P_YN], j);
  place(s, ctx->extra);
  const fdi_param_value *t0 = &p[P_THETA0];
  if (t0->len != 1 && t0->len != s->ny * s->nth)
    return fdi_param_error(ctx, P_THETA0, "needs 1 or ny x n_theta = %d x %d = %d elements, not %d",
                           s->ny, s->nth, s->ny * s->nth, t0->len);
  for (int j = 0; j < s->ny; j++)
    for (int a = 0; a < s->nth; a++) s->theta0[j][a] = t0->array[t0->len == 1 ? 0 : j * s->nth + a];
  const double *l = p[P_LPTS].array;
  for (int i = 1; i < 5; i++)
    if (!(l[i] > l[i - 1])) return fdi_param_error(ctx, P_LPTS, "must increase");
  if (!(p[P_ETA_MAX].real > p[P_ETA_MIN].real))
    return fdi_param_error(ctx, P_ETA_MAX, "eta_max must exceed eta_min");
  for (int i = 0; i < 9; i++)
    if (p[P_RULES].array[i] != floor(p[P_RULES].array[i]))
      return fdi_param_error(ctx, P_RULES, "entries are 0 (Small), 1 (Mean) or 2 (Great)");
  if (ctx->out_width[4] != s->ny * s->nth)
    return fdi_param_error(ctx, P_YD, "THETA width %d != ny x n_theta = %d", ctx->out_width[4],
                           s->ny * s->nth);
  if (fdi_observer_switch_check(ctx, P_MODE, s->ny) != FDI_OK) return FDI_ERR_PARAM;
  for (int j = 0; j < s->ny; j++) fdi_observer_switch_init(&s->sw[j], &p[P_MODE], j);
  build_fis(s, p);
  rls_reset(s);
  return FDI_OK;
}

/* phi from the history (hy[0] = newest sample): y(k+1-d) is hy[d-1]. */
static void build_phi(rls_state *s) {
  int n = 0;
  for (int a = 0; a < s->nyd; a++)
    for (int i = 0; i < s->ny; i++) s->phi[n++] = s->hy[s->yd[a] - 1][i];
  for (int a = 0; a < s->nud; a++)
    for (int i = 0; i < s->nu; i++) s->phi[n++] = s->hu[s->ud[a] - 1][i];
  if (s->cst) s->phi[n++] = 1.0;
}

/* trace(P) = sum_a D_a sum_b U_ba^2 for P = U D U^T. */
static double trace_of(const rls_state *s, int j) {
  int n = s->nth;
  double tr = 0.0;
  for (int a = 0; a < n; a++) {
    double col = 1.0;
    for (int b = 0; b < a; b++) col += s->U[j][a * n + b] * s->U[j][a * n + b];
    tr += s->D[j][a] * col;
  }
  return tr;
}

int fdi_rls_covariance(const void *state, int output, double *P) {
  const rls_state *s = state;
  if (output < 0 || output >= s->ny) return 0;
  int n = s->nth;
  const double *U = s->U[output], *D = s->D[output];
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++) {
      double v = 0.0;
      for (int k = 0; k < n; k++) {
        double ua = k == a ? 1.0 : k > a ? U[k * n + a] : 0.0; /* U_ak, kept by columns */
        double ub = k == b ? 1.0 : k > b ? U[k * n + b] : 0.0;
        v += ua * D[k] * ub;
      }
      P[a * n + b] = v;
    }
  return n;
}

#if defined(__GNUC__) && !defined(__clang__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#define UNROLL        _Pragma("GCC unroll 8")
#elif defined(__GNUC__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#define UNROLL
#else
#define ALWAYS_INLINE inline
#define UNROLL
#endif

/* Bierman's UD measurement update with forgetting; returns the gain in K, and the sum of U's
 * new entries and D times 0 (NaN when one is not finite: update_channel's check). U is kept by
 * columns (U[a n + b] = U_ba, b < a): the inner loops run over contiguous memory, and restrict
 * tells the compiler that the gain, U and D do not overlap, so they stay in registers. For the
 * small models (2 to 6 parameters) the loops are unrolled for each size: at 5 parameters the
 * loop overhead of its triangular loops was about a third of the update (callgrind). */
static ALWAYS_INLINE double ud_update_n(rls_state *s, int j, const double *restrict phi,
                                        double lambda, double *restrict K, const int n) {
  double *restrict U = s->U[j], *restrict D = s->D[j];
  double f[MAX_THETA], v[MAX_THETA];
  UNROLL for (int a = 0; a < n; a++) {
    const double *restrict ua = U + a * n;
    double t = phi[a];
    UNROLL for (int b = 0; b < a; b++) t += ua[b] * phi[b];
    f[a] = t; /* f = U^T phi */
    v[a] = D[a] * t;
  }
  /* beta_a = lambda + sum_{b<a} f_b v_b depends on f and v alone: its divisions are made first,
   * independent of each other, so that they overlap instead of waiting for the column updates
   * (the same quotients in the same order as one loop would make them). */
  double mu[MAX_THETA], scale_d[MAX_THETA], beta = lambda;
  UNROLL for (int a = 0; a < n; a++) {
    double prev = beta;
    beta += f[a] * v[a];
    scale_d[a] = prev / (beta * lambda);
    mu[a] = -f[a] / prev;
  }
  /* Column a of U and D[a] are final once step a is done: trace(P) = sum D_a (1 + sum U_ba^2)
   * is summed as they are, in the order trace_of sums it. */
  double tr = 0.0, col[MAX_THETA], nonfinite = 0.0;
  UNROLL for (int a = 0; a < n; a++) {
    double *restrict ua = U + a * n;
    const double va = v[a], ma = mu[a], d = D[a] * scale_d[a];
    double c = 1.0;
    UNROLL for (int b = 0; b < a; b++) {
      double u = ua[b], w = u + K[b] * ma;
      ua[b] = w;
      K[b] += u * va;
      c += w * w;
    }
    K[a] = va;
    D[a] = d;
    col[a] = c;
    /* c is 1 + sum w^2: not finite iff some w is not (or is beyond 1e154, as unusable) */
    nonfinite += (c + d) * 0.0;
    tr += d * c;
  }
  UNROLL for (int a = 0; a < n; a++) K[a] /= beta;
  if (tr > s->trace_max) { /* scaled: only D moves */
    double scale = s->trace_max / tr;
    tr = 0.0;
    UNROLL for (int a = 0; a < n; a++) {
      D[a] *= scale;
      tr += D[a] * col[a];
    }
  }
  s->trace[j] = tr; /* what TRACE shows: U and D do not change again this scan */
  return nonfinite;
}

static double ud_update(rls_state *s, int j, const double *restrict phi, double lambda,
                        double *restrict K) {
  switch (s->nth) {
  case 2: return ud_update_n(s, j, phi, lambda, K, 2);
  case 3: return ud_update_n(s, j, phi, lambda, K, 3);
  case 4: return ud_update_n(s, j, phi, lambda, K, 4);
  case 5: return ud_update_n(s, j, phi, lambda, K, 5);
  case 6: return ud_update_n(s, j, phi, lambda, K, 6);
  default: return ud_update_n(s, j, phi, lambda, K, s->nth);
  }
}

/* Samples at or beyond this magnitude are not used: their squares would overflow. */
#define HUGE_SAMPLE 1e150

/* The measurement update of channel j. When anything it produces is not finite (an
 * ill-conditioned covariance meeting a wild sample), theta is left as it was and the channel's
 * covariance goes back to G I, as a RESET would: no copy of U and D on every scan, and the
 * estimator adapts afresh. Returns 1 when the update was kept. */
static int update_channel(rls_state *s, int j, double e, double *restrict K) {
  const int n = s->nth;
  /* x * 0 is 0 for every finite x and NaN for an infinite or NaN one: one sum says whether all
   * of U's new entries, D and the new theta are finite, without a branch per element */
  double nonfinite = ud_update(s, j, s->phi, s->lambda[j], K);
  double *restrict theta = s->theta[j], *restrict D = s->D[j], next[MAX_THETA];
  int ok = 1;
  for (int a = 0; a < n; a++) {
    next[a] = theta[a] + K[a] * e;
    nonfinite += next[a] * 0.0;
    ok &= D[a] >= 0.0;
  }
  if (!ok || nonfinite != 0.0) {
    reset_covariance(s, j);
    return 0;
  }
  memcpy(theta, next, (size_t)n * sizeof *theta);
  return 1;
}

/* The noise of d_eps: the RMS of its first `calibrate` values (a calibration that saw no noise
 * at all starts again: there is nothing to scale by), then, with noise_rate, an exponential
 * mean of d_eps^2 over the samples within NOISE_GATE of it. 1 once calibrated. */
static int measure_noise(rls_state *s, int j, double de) {
  if (s->noise_n[j] < s->calib) {
    s->noise_sum[j] += de * de;
    if (++s->noise_n[j] < s->calib) return 0;
    s->noise[j] = sqrt(s->noise_sum[j] / s->calib);
    if (!(s->noise[j] > 0.0) || !isfinite(s->noise[j])) {
      s->noise_n[j] = 0, s->noise_sum[j] = s->noise[j] = 0.0;
      return 0;
    }
    return 1;
  }
  if (s->noise_rate > 0.0 && fabs(de) < NOISE_GATE * s->noise[j])
    s->noise[j] = sqrt((1.0 - s->noise_rate) * s->noise[j] * s->noise[j] + s->noise_rate * de * de);
  return 1;
}

static double next_lambda(rls_state *s, int j, double e) {
  double l = s->lambda[j];
  switch (s->forget) {
  case F_CONST: return s->lambda0;
  case F_EXP: return s->lambda0 * l + (1.0 - s->lambda0);
  default: {
    /* d_eps(k) = (e(k) - e(k-N)) / N once N + 1 errors are known; 0 before. */
    int N = s->window, pos = s->ecount % (N + 1);
    s->ering[j][pos] = e;
    double de = 0.0;
    if (s->ecount >= N) {
      de = s->sign * (e - s->ering[j][(pos + 1) % (N + 1)]) / N;
      if (!measure_noise(s, j, de) && s->eta_noise) return l; /* calibrating: lambda held */
    } else if (s->eta_noise) {
      return l;
    }
    if (s->eta_noise) de /= s->noise[j];
    return fdi_fis_centroid_memo(&s->fis, &s->memo[j], de, l);
  }
  }
}

/* Every output BAD (held), the switch's GAMMA and FLAG as they stand. */
static void outputs_bad(const rls_state *s, const fdi_io *io) {
  for (int p = 0; p < 8; p++)
    for (int i = 0; i < io->out_width[p]; i++) io->out[p][i].q = FDI_BAD;
  for (int j = 0; j < s->ny; j++) {
    fdi_observer_switch_hold(&s->sw[j], &io->out[8][j], &io->out[9][j]);
    io->out[OUT_NOISE][j].q = FDI_BAD;
  }
}

static void rls_step(void *state, const fdi_io *io) {
  rls_state *s = state;
  const fdi_signal *Y = io->in[0], *Uin = io->in[1];
  int have_u = s->nu > 0 && io->in_connected[1];
  uint8_t q = FDI_GOOD, qu = FDI_GOOD;
  int ok = fdi_all_usable(Y, s->ny, &q) && (!have_u || fdi_all_usable(Uin, s->nu, &qu));
  q = fdi_worst(q, qu);
  if (s->batch_failed) q = fdi_worst(q, FDI_UNCERTAIN);
  if (io->in_connected[2] && fdi_usable(&io->in[2][0])) {
    /* An operator's reset restarts the identification: theta0, P = G I, history cleared. */
    if (io->in[2][0].v > 0.5 && s->last_reset <= 0.5) {
      rls_reset(s);
      s->last_reset = 1.0;
      outputs_bad(s, io);
      return;
    }
    s->last_reset = io->in[2][0].v;
  }
  if (!ok) {
    s->clean = 0;
    outputs_bad(s, io);
    return;
  }
  /* Update with phi(k-1) and y(k), when the regressor holds only good samples. */
  int usable = s->have_phi && s->clean >= s->depth; /* phi(k-1) holds clean samples only */
  int moved = 0;
  for (int i = 0; i < s->nu && have_u; i++)
    moved |= fabs(Uin[i].v - s->hu[0][i]) / s->umax[i] > s->su;
  /* A sample whose square would overflow cannot enter the normal equations or the UD update:
   * it is skipped (the scan says UNCERTAIN), the state stays as it was. */
  int huge = 0;
  for (int a = 0; a < s->nth && usable; a++) huge |= !(fabs(s->phi[a]) < HUGE_SAMPLE);
  for (int j = 0; j < s->ny; j++) huge |= !(fabs(Y[j].v) < HUGE_SAMPLE);
  if (huge) usable = 0, q = fdi_worst(q, FDI_UNCERTAIN);
  int counted = 0;
  const fdi_signal *ack = io->in_connected[3] ? &io->in[3][0] : NULL;
  double yhat[MAX_Y];
  for (int j = 0; j < s->ny; j++) {
    double yh = 0.0;
    for (int a = 0; a < s->nth; a++) yh += s->theta[j][a] * s->phi[a];
    double e = Y[j].v - yh;
    yhat[j] = yh;
    /* The switch judges this sample before it can be learnt: a switched channel whose fault is
     * flagged stops adapting (seed 001's point for adaptive estimators, SPEC.md section 3). */
    fdi_observer_switch_step(&s->sw[j], e, s->have_phi ? q : (uint8_t)FDI_BAD, !usable, ack,
                             &io->out[7][j], &io->out[8][j], &io->out[9][j]);
    int frozen = s->sw[j].mode == FDI_OBS_SWITCHED && s->sw[j].flagged;
    int m = 0;
    if (usable && s->batch_left > 0) {
      /* Batch phase: accumulate the normal equations, no recursion yet. */
      if (j == 0)
        for (int a = 0; a < s->nth; a++)
          for (int b = 0; b < s->nth; b++) s->R[a * s->nth + b] += s->phi[a] * s->phi[b];
      for (int a = 0; a < s->nth; a++) s->r[j][a] += s->phi[a] * Y[j].v;
    } else if (usable) {
      /* a criterion with a threshold of 0 is off; with both off, always adapt */
      m = !frozen && ((s->su <= 0.0 && s->sy <= 0.0) || (s->su > 0.0 && moved) ||
                      (s->sy > 0.0 && fabs(e) / s->yn[j] > s->sy));
      double K[MAX_THETA];
      if (m && !update_channel(s, j, e, K)) q = fdi_worst(q, FDI_UNCERTAIN);
      double l = next_lambda(s, j, e);
      if (isfinite(l)) s->lambda[j] = l;
      counted = 1;
    }
    if (s->have_phi) {
      fdi_set(&io->out[0][j], yh, q);
      fdi_set(&io->out[1][j], e, q);
    } else { /* no regressor yet: no prediction to judge */
      io->out[0][j] = (fdi_signal){.v = 0.0, .q = FDI_BAD};
      io->out[1][j] = (fdi_signal){.v = 0.0, .q = FDI_BAD};
    }
    /* with eta in noise units, lambda means nothing until the noise is known */
    int calibrating = s->noise_n[j] < s->calib;
    uint8_t ql = s->eta_noise && calibrating ? fdi_worst(q, FDI_UNCERTAIN) : q;
    io->out[2][j] = (fdi_signal){.v = s->lambda[j], .q = ql};
    io->out[3][j] = (fdi_signal){.v = 1.0 - s->lambda[j], .q = ql};
    if (s->forget == F_FUZZY)
      io->out[OUT_NOISE][j] = (fdi_signal){.v = s->noise[j], .q = calibrating ? FDI_UNCERTAIN : q};
    else
      io->out[OUT_NOISE][j] = (fdi_signal){.v = 0.0, .q = FDI_BAD};
    io->out[5][j] = (fdi_signal){.v = m, .q = q};
    fdi_set(&io->out[6][j], s->trace[j], q);
  }
  if (counted) s->ecount++;
  if (usable && s->batch_left > 0 && --s->batch_left == 0)
    for (int j = 0; j < s->ny; j++) {
      double th[MAX_THETA];
      double L[MAX_THETA * MAX_THETA];
      if (fdi_cholesky_solve(s->R, s->r[j], th, s->nth, L) == 0)
        memcpy(s->theta[j], th, (size_t)s->nth * sizeof(double));
      else
        s->batch_failed = 1; /* not enough excitation for a fit: theta0 stays */
    }
  for (int j = 0; j < s->ny; j++)
    for (int a = 0; a < s->nth; a++) fdi_set(&io->out[4][j * s->nth + a], s->theta[j][a], q);
  /* Push y(k), u(k) and form phi(k) for the next scan. */
  /* only the rows and columns in use: the regressor reaches back `depth` samples */
  for (int d = s->depth; d > 0; d--) {
    memcpy(s->hy[d], s->hy[d - 1], (size_t)s->ny * sizeof s->hy[0][0]);
    memcpy(s->hu[d], s->hu[d - 1], (size_t)s->nu * sizeof s->hu[0][0]);
  }
  for (int i = 0; i < s->ny; i++)
    s->hy[0][i] = s->have_phi ? fdi_observer_feedback(&s->sw[i], Y[i].v, yhat[i]) : Y[i].v;
  for (int i = 0; i < s->nu; i++) s->hu[0][i] = have_u ? Uin[i].v : 0.0;
  if (s->filled <= s->depth) s->filled++;
  s->clean++;
  s->have_phi = s->filled >= s->depth;
  if (s->have_phi) build_phi(s);
}

const fdi_block_type fdi_type_rls = {
    .name = "rls",
    .summary = "Recursive least squares, MIMO, with constant, exponential or fuzzy forgetting",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(rls_state),
    .extra_size = rls_extra,
    .init = rls_init,
    .step = rls_step,
    .reset = rls_reset,
};
