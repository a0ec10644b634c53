/*
 * ts - MISO Takagi-Sugeno model with affine consequents (seed 002, eqs. 6-8), as a residual
 * generator:
 *
 *   x(k)  = [y(k-1) .. y(k-n), u_1(k-1) .. u_1(k-n), .., u_m(k-1) .. u_m(k-n)]     (p = n (m+1))
 *   yhat  = sum_i mu_i(x) (a_i^T x + b_i) / sum_i mu_i(x),     R = Y - yhat
 *
 * Memberships, as the identification (fdi identify ts) wrote them:
 *   gaussian          mu_i = exp(-1/2 sum_j ((x_j - v_ij) / s_ij)^2)   (centres, sigmas)
 *   inverse_distance  mu_i = 1 / sum_l (d_i / d_l)^(2 / (m - 1)),  d_i^2 = (x - v_i)^T A_i (x -
 * v_i) (Gustafson-Kessel's norm matrices `norms`, identity when not given) Gaussian memberships are
 * normalised in the log domain (the largest is 1), so a point far from every cluster still gives a
 * finite estimate; it is marked UNCERTAIN when the best rule's membership is below min_activation
 * (the model extrapolates).
 *
 * mode one_step feeds the measured Y into the regressor (a predictor); simulation feeds yhat (a
 * parallel model, which does not follow a faulty measurement); switched is seed 001's observer
 * switch (observer_switch.h): one step until |RN| > limit, then (1 - gamma_f) Y + gamma_f yhat
 * until RESET. The regressor is filled with the
 * first good sample (rest assumed) and the outputs are UNCERTAIN for the first n scans. A BAD or
 * non-finite input freezes the model and marks YHAT and R BAD; it starts again from the next good
 * sample, so a gap never enters the regressor.
 */
#include <stdio.h>
#include <string.h>

#include "builtin.h"
#include "observer_switch.h"

enum { MAX_ORDER = 8, MAX_INPUTS = 16, MAX_RULES = 32 };
enum { MAX_P = MAX_ORDER * (MAX_INPUTS + 1) };
enum {
  P_INPUTS,
  P_ORDER,
  P_RULES,
  P_MEMBERSHIP,
  P_CENTERS,
  P_SIGMAS,
  P_NORMS,
  P_FUZZINESS,
  P_THETA,
  P_MIN_ACT,
  P_MODE, /* and on: the observer switch */
  N_PARAMS = P_MODE + FDI_OBSERVER_SWITCH_N_PARAMS
};
enum { MF_GAUSSIAN, MF_INVERSE };

static const char *const memberships[] = {"gaussian", "inverse_distance", 0};

static const fdi_param_desc params[N_PARAMS] = {
    FDI_INT_PARAM(P_INPUTS, "inputs", 0, "number of inputs m (width of U)", .required = 1,
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_INPUTS),
    FDI_INT_PARAM(P_ORDER, "order", 0, "delays n of the output and of each input in the regressor",
                  .required = 1, .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_ORDER),
    FDI_INT_PARAM(P_RULES, "rules", 0, "number of rules K (clusters)", .required = 1,
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_RULES),
    FDI_ENUM_PARAM(P_MEMBERSHIP, "membership", "gaussian", memberships,
                   "gaussian (centres, sigmas) or inverse_distance (centres, norms, fuzziness)"),
    [P_CENTERS] = {.name = "centers",
                   .kind = FDI_PARAM_REAL_ARRAY,
                   .required = 1,
                   .min_len = 1,
                   .description = "cluster prototypes in the regressor space, rules x p"},
    [P_SIGMAS] = {.name = "sigmas",
                  .kind = FDI_PARAM_REAL_ARRAY,
                  .def_array = (const double[]){1.0},
                  .def_array_len = 1,
                  .limits = FDI_HAS_MIN | FDI_MIN_OPEN,
                  .min = 0.0,
                  .description = "gaussian: spreads, rules x p"},
    [P_NORMS] = {.name = "norms",
                 .kind = FDI_PARAM_REAL_ARRAY,
                 .def_array = (const double[]){0.0},
                 .def_array_len = 1,
                 .description = "inverse_distance: norm matrices A_i, rules x p x p (default I)"},
    FDI_REAL_PARAM(P_FUZZINESS, "fuzziness", 2.0,
                   "inverse_distance: fuzziness exponent m of the clustering",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 1.0),
    [P_THETA] = {.name = "theta",
                 .kind = FDI_PARAM_REAL_ARRAY,
                 .required = 1,
                 .min_len = 1,
                 .description = "consequents, rules x (p + 1): a_i^T then the offset b_i"},
    FDI_REAL_PARAM(P_MIN_ACT, "min_activation", 1e-6,
                   "gaussian: below this best membership the estimate is UNCERTAIN (outside the "
                   "identified region)",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0.0, .max = 1.0),
    FDI_OBSERVER_SWITCH_PARAMS(P_MODE),
};

static int rules_of(const fdi_param_value *p) { return (int)p[P_RULES].integer; }

static const fdi_port_desc inputs[] = {
    {.name = "Y", .description = "measured output"},
    {.name = "U", .width_param = "inputs", .description = "inputs u_1 .. u_m"},
    FDI_OBSERVER_SWITCH_RESET,
};
static const fdi_port_desc outputs[] = {
    {.name = "YHAT", .description = "estimated output"},
    {.name = "R", .description = "residual Y - YHAT"},
    {.name = "MU", .width_of = rules_of, .description = "normalised rule activations"},
    FDI_OBSERVER_SWITCH_OUTPUTS,
};

typedef struct {
  int m, n, K, p, mf;
  fdi_observer_switch sw;
  double expo; /* inverse distance: 1 / (fuzziness - 1) */
  double log_min_act;
  const double *v, *norms, *theta;
  int have_norms;
  double *inv_s; /* gaussian: 1 / sigma, rules x p (extra memory) */
  double x[MAX_P];
  int primed, warm;
} ts_state;

static size_t ts_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  return (size_t)rules_of(p) * (size_t)(p[P_ORDER].integer * (p[P_INPUTS].integer + 1)) *
         sizeof(double);
}

static fdi_status check_len(fdi_init_ctx *ctx, int param, int want, const char *shape) {
  int len = ctx->params[param].len;
  if (len != want)
    return fdi_param_error(ctx, param, "has %d values; %s needs %d", len, shape, want);
  return FDI_OK;
}

static fdi_status ts_init(void *state, fdi_init_ctx *ctx) {
  ts_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->m = (int)p[P_INPUTS].integer;
  s->n = (int)p[P_ORDER].integer;
  s->K = (int)p[P_RULES].integer;
  s->p = s->n * (s->m + 1);
  s->mf = (int)p[P_MEMBERSHIP].integer;
  if (fdi_observer_switch_check(ctx, P_MODE, 1) != FDI_OK) return FDI_ERR_PARAM;
  fdi_observer_switch_init(&s->sw, &p[P_MODE], 0);
  s->expo = 1.0 / (p[P_FUZZINESS].real - 1.0);
  s->log_min_act = p[P_MIN_ACT].real > 0.0 ? log(p[P_MIN_ACT].real) : -INFINITY;
  char shape[64];
  snprintf(shape, sizeof shape, "rules x p = %d x %d", s->K, s->p);
  if (check_len(ctx, P_CENTERS, s->K * s->p, shape) != FDI_OK) return FDI_ERR_PARAM;
  snprintf(shape, sizeof shape, "rules x (p + 1) = %d x %d", s->K, s->p + 1);
  if (check_len(ctx, P_THETA, s->K * (s->p + 1), shape) != FDI_OK) return FDI_ERR_PARAM;
  s->v = p[P_CENTERS].array;
  s->theta = p[P_THETA].array;
  s->inv_s = ctx->extra;
  if (s->mf == MF_GAUSSIAN) {
    snprintf(shape, sizeof shape, "rules x p = %d x %d", s->K, s->p);
    if (check_len(ctx, P_SIGMAS, s->K * s->p, shape) != FDI_OK) return FDI_ERR_PARAM;
    for (int i = 0; i < s->K * s->p; i++) s->inv_s[i] = 1.0 / p[P_SIGMAS].array[i];
  } else {
    s->have_norms = !(p[P_NORMS].len == 1 && p[P_NORMS].array[0] == 0.0);
    snprintf(shape, sizeof shape, "rules x p x p = %d x %d x %d", s->K, s->p, s->p);
    if (s->have_norms && check_len(ctx, P_NORMS, s->K * s->p * s->p, shape) != FDI_OK)
      return FDI_ERR_PARAM;
    s->norms = p[P_NORMS].array;
  }
  s->primed = 0;
  return FDI_OK;
}

static void ts_reset(void *state) {
  ts_state *s = state;
  s->primed = 0;
  fdi_observer_switch_reset(&s->sw);
}

/* Inverse-distance memberships of x into mu[], normalised (no extrapolation measure). The
 * Gaussian ones are computed in ts_step, in one pass with the consequents. */
static void memberships_of(const ts_state *s, const double *x, double *mu) {
  const int K = s->K, p = s->p;
  /* Inverse distance: mu_i = d_i^(-2e) / sum_l d_l^(-2e), e = 1 / (m - 1); a point on a
   * prototype belongs to it alone. */
  double d2min = INFINITY;
  for (int i = 0; i < K; i++) {
    const double *v = s->v + i * p;
    double d2 = 0.0;
    if (s->have_norms) {
      const double *A = s->norms + (size_t)i * p * p;
      for (int a = 0; a < p; a++) {
        double row = 0.0;
        for (int b = 0; b < p; b++) row += A[a * p + b] * (x[b] - v[b]);
        d2 += (x[a] - v[a]) * row;
      }
    } else {
      for (int j = 0; j < p; j++) d2 += (x[j] - v[j]) * (x[j] - v[j]);
    }
    mu[i] = d2 > 0.0 ? d2 : 0.0;
    if (mu[i] < d2min) d2min = mu[i];
  }
  double sum = 0.0;
  for (int i = 0; i < K; i++) {
    if (d2min <= 0.0)
      mu[i] = mu[i] <= 0.0 ? 1.0 : 0.0;
    else
      mu[i] = pow(d2min / mu[i], s->expo); /* in (0, 1], 1 for the nearest */
    sum += mu[i];
  }
  for (int i = 0; i < K; i++) mu[i] /= sum;
}

static void shift_in(ts_state *s, double y, const fdi_signal *u) {
  const int n = s->n;
  for (int g = 0; g <= s->m; g++) {
    double *lag = s->x + g * n;
    memmove(lag + 1, lag, (size_t)(n - 1) * sizeof *lag);
    lag[0] = g == 0 ? y : u[g - 1].v;
  }
}

static void ts_step(void *state, const fdi_io *io) {
  ts_state *s = state;
  const fdi_signal *y = &io->in[0][0], *u = io->in[1];
  const fdi_signal *reset = io->in_connected[2] ? &io->in[2][0] : NULL;
  fdi_signal *yhat = &io->out[0][0], *r = &io->out[1][0], *mu = io->out[2];
  fdi_signal *rn = &io->out[3][0], *gamma = &io->out[4][0], *flag = &io->out[5][0];
  uint8_t q;
  if (!fdi_usable(y) || !fdi_all_usable(u, s->m, &q)) {
    yhat->q = r->q = rn->q = FDI_BAD;
    fdi_observer_switch_hold(&s->sw, gamma, flag);
    for (int i = 0; i < s->K; i++) mu[i].q = FDI_BAD;
    s->primed = 0; /* start again from the next good sample */
    return;
  }
  q = fdi_worst(q, y->q);
  if (!s->primed) {
    for (int g = 0; g <= s->m; g++)
      for (int j = 0; j < s->n; j++) s->x[g * s->n + j] = g == 0 ? y->v : u[g - 1].v;
    s->primed = 1;
    s->warm = s->n;
  }
  double w[MAX_RULES], est = 0.0, best = 0.0; /* log of the best Gaussian membership */
  const int p = s->p;
  if (s->mf == MF_GAUSSIAN) {
    /* One pass over the regressor per rule for both its membership and its consequent. */
    double yl[MAX_RULES], sum = 0.0;
    best = -INFINITY;
    for (int i = 0; i < s->K; i++) {
      const double *v = s->v + i * p, *iw = s->inv_s + i * p, *th = s->theta + i * (p + 1);
      double d2 = 0.0, yi = th[p];
      for (int j = 0; j < p; j++) {
        double z = (s->x[j] - v[j]) * iw[j];
        d2 += z * z;
        yi += th[j] * s->x[j];
      }
      w[i] = -0.5 * d2, yl[i] = yi;
      if (w[i] > best) best = w[i];
    }
    for (int i = 0; i < s->K; i++) {
      /* exp(-37) = 8.5e-17 is below half an ulp of the best rule's weight 1: skipping such
       * rules changes the sums by less than their rounding, and saves most exponentials. */
      double d = w[i] - best;
      w[i] = d < -37.0 ? 0.0 : exp(d);
      sum += w[i];
      est += w[i] * yl[i];
    }
    double inv = 1.0 / sum;
    est *= inv;
    for (int i = 0; i < s->K; i++) w[i] *= inv;
  } else {
    memberships_of(s, s->x, w);
    for (int i = 0; i < s->K; i++) {
      const double *th = s->theta + i * (p + 1);
      double yi = th[p];
      for (int j = 0; j < p; j++) yi += th[j] * s->x[j];
      est += w[i] * yi;
    }
  }
  uint8_t qo = q;
  int settling = s->warm > 0;
  if (settling) {
    s->warm--;
    qo = fdi_worst(qo, FDI_UNCERTAIN);
  }
  if (best < s->log_min_act) qo = fdi_worst(qo, FDI_UNCERTAIN);
  if (!isfinite(est)) {
    yhat->q = r->q = rn->q = FDI_BAD;
    fdi_observer_switch_hold(&s->sw, gamma, flag);
    for (int i = 0; i < s->K; i++) mu[i].q = FDI_BAD;
    s->primed = 0;
    return;
  }
  fdi_set(yhat, est, qo);
  fdi_set(r, y->v - est, qo);
  for (int i = 0; i < s->K; i++) fdi_set(&mu[i], w[i], qo);
  fdi_observer_switch_step(&s->sw, y->v - est, qo, settling, reset, rn, gamma, flag);
  shift_in(s, fdi_observer_feedback(&s->sw, y->v, est), u);
}

const fdi_block_type fdi_type_ts = {
    .name = "ts",
    .summary = "Takagi-Sugeno fuzzy model (affine rules): estimate and residual of one output",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(ts_state),
    .extra_size = ts_extra,
    .init = ts_init,
    .step = ts_step,
    .reset = ts_reset,
};
