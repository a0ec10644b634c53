/*
 * pfc - predictive functional control (Richalet; seed 003 section 1.1, SPEC.md section 1), as a
 * DCS engineer configures and operates it.
 *
 * Internal model (independent: fed with the MV actually applied, in deviations from the
 * operating point mv0, pv0), one of
 *   first_order   K / (T1 s + 1)                   ym(k+1) = a ym(k) + K (1 - a) MV(k)
 *   second_order  K / ((T1 s + 1)(T2 s + 1))       two such lags in series
 *   integrating   K / s                            ym(k+1) = ym(k) + K Ts MV(k)
 *   transfer      (b1 q^-1 + .. + bm q^-m) / (1 + a1 q^-1 + .. + an q^-n), at the task period
 *   state_space   x(k+1) = A x + B MV, ym = C x (up to 8 states)
 * with a dead time of d = round(dead_time / Ts) samples at its output. As a state-space model
 * x(k+1) = Ad x(k) + bd MV(k), ym = c x (the transfer function in observable canonical form),
 * over a horizon of h samples with MV held:
 *   ym(k+h) = c Ad^h x(k) + S_h MV,    S_h = the model's step response at h samples
 *
 * Reference trajectory: beta = exp(-Ts / tau_ref), tau_ref = CLTR / 3 (CLTR: closed-loop time to
 * 95 %). The error eps = SP - CV' uses the delay-free CV' = PV + ym(k) - ym(k - d) (dead-time
 * correction). Asking the predicted CV increment over h to equal the reference's, (1 - beta^h) eps,
 * gives with one step basis function the closed form
 *
 *   MV(k) = mv0 + [ (1 - beta^h) eps(k) + ym(k) - (Ad^h x(k))_2 - ff(k) ] / S_h
 *
 * which for a first-order model is SPEC.md's MV = [(1 - beta^h) eps + (1 - a^h) ym] / [K (1 -
 * a^h)]. With basis = "ramp" the MV over the horizon is mu0 + mu1 i (Richalet's polynomial
 * basis, step and ramp) and the prediction meets the reference at two coincidence points h and
 * h2, the setpoint extrapolated along its last change, SP(k + h) = SP(k) + h r:
 *   S_hj mu0 + R_hj mu1 = (1 - beta^hj) eps + hj r + ym(k) - c Ad^hj x(k) - ff_j,   j = 1, 2
 * (R_h the model's response to a unit ramp); MV(k) = mv0 + mu0. With it a ramping setpoint is
 * followed without a lag once the reference has converged. basis = "parabola" adds mu2 i^2 and a
 * third point h3, the setpoint extrapolated along its last two changes (r the last, a = r - the
 * one before): SP(k + h) = SP(k) + h (r + a / 2) + h^2 a / 2, exact for a parabola, which is then
 * followed without a lag. ff is the predicted effect of the
 * measured disturbance DV over h (a first-order model, gain dv_gain and lag dv_tau). MV is clamped
 * to [mv_min, mv_max] and to mv_rate per second; the model is fed the clamped value, so nothing
 * winds up.
 *
 * Modes (MODE input, else the `mode` parameter): 0 MAN - OUT = MAN_OUT (held when unwired), the
 * model tracks the applied MV and, with pv_tracking, SP follows PV, so that the switch to AUTO is
 * bumpless; 1 AUTO - SP from the SP input (else `sp`); 2 CAS - SP from CAS_SP (another block),
 * which the local SP tracks: when CAS_SP is BAD or unwired the block sheds to AUTO on the last
 * remote SP (MODE_OUT 1, SP_USED UNCERTAIN) and returns to CAS when it is good again.
 * A BAD PV holds OUT, marked UNCERTAIN (bad_pv = hold), or drops to MAN (bad_pv = manual); the MV
 * is never computed from a bad measurement.
 *
 * Outputs: OUT (MV), YM (model output delayed by d, comparable with PV), RES = PV - YM (the
 * residual the FDI blocks can use: seed 003's point), SP_USED, MODE_OUT.
 */
#include <string.h>

#include "builtin.h"
#include "linalg.h"
#include "loop_mode.h"

enum {
  P_MODEL,
  P_K,
  P_T1,
  P_T2,
  P_DEAD,
  P_CLTR,
  P_TAU_REF,
  P_H,
  P_MV_MIN,
  P_MV_MAX,
  P_RATE,
  P_MODE,
  P_SP,
  P_PV_TRACK,
  P_BAD_PV,
  P_MV0,
  P_PV0,
  P_DV_GAIN,
  P_DV_TAU,
  P_PV_LO,
  P_PV_HI,
  P_SP_LO,
  P_SP_HI,
  P_DV_LO,
  P_DV_HI,
  P_NUM,
  P_DEN,
  P_A,
  P_B,
  P_C,
  P_BASIS,
  P_H2,
  P_H3,
  P_MAN_OUT
};
enum { I_PV, I_SP, I_CAS, I_MODE, I_MAN, I_DV, I_BKCAL };
enum { O_OUT, O_YM, O_RES, O_SP, O_MODE, O_BKCAL };
enum { MAX_DEAD = 1 << 22 }; /* samples of dead time: 32 MB of history at most */

static const char *const models[] = {"first_order", "second_order", "integrating",
                                     "transfer",    "state_space",  0};
static const char *const bases[] = {"step", "ramp", "parabola", 0};
enum { PFC_MAX_N = 8 }; /* states of the internal model */
static const double one_default[1] = {1.0};

static const fdi_param_desc params[] = {
    FDI_ENUM_PARAM(P_MODEL, "model", "first_order", models, "internal model structure"),
    FDI_REAL_PARAM(P_K, "K", 0,
                   "model gain (integrating: PV units per second per MV unit); first_order, "
                   "second_order and integrating"),
    FDI_REAL_PARAM(P_T1, "T1", 1.0, "model time constant (first lag)",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_T2, "T2", 1.0, "second lag (second_order)",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_DEAD, "dead_time", 0.0, "model dead time (rounded to samples)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_CLTR, "cltr", 0.0,
                   "closed-loop response time to 95 % (3 tau_ref); give it or tau_ref",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_TAU_REF, "tau_ref", 0.0,
                   "reference trajectory time constant (CLTR / 3); or give cltr",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s", .tunable = FDI_TUNE_ENGINEER),
    FDI_INT_PARAM(P_H, "h", 1, "coincidence horizon, samples", .limits = FDI_HAS_MIN | FDI_HAS_MAX,
                  .min = 1, .max = 10000),
    FDI_REAL_PARAM(P_MV_MIN, "mv_min", 0.0, "MV low limit", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_MV_MAX, "mv_max", 100.0, "MV high limit", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_RATE, "mv_rate", 0.0, "MV rate limit, units per second (0: none)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "1/s", .tunable = FDI_TUNE_ENGINEER),
    [P_MODE] = FDI_LOOP_PARAM_MODE,
    [P_SP] = FDI_LOOP_PARAM_SP,
    [P_PV_TRACK] = FDI_LOOP_PARAM_PV_TRACKING,
    [P_BAD_PV] = FDI_LOOP_PARAM_BAD_PV,
    FDI_REAL_PARAM(P_MV0, "mv0", 0.0, "operating point: initial MV, the model at rest with it"),
    FDI_REAL_PARAM(P_PV0, "pv0", 0.0, "operating point: the PV at rest with mv0 (YM = pv0 there)"),
    FDI_REAL_PARAM(P_DV_GAIN, "dv_gain", 0.0, "feedforward: gain from DV to PV"),
    FDI_REAL_PARAM(P_DV_TAU, "dv_tau", 1.0, "feedforward: lag from DV to PV",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "s"),
    [P_PV_LO] = FDI_LOOP_PARAM_PV_LO,
    [P_PV_HI] = FDI_LOOP_PARAM_PV_HI,
    [P_SP_LO] = FDI_LOOP_PARAM_SP_LO,
    [P_SP_HI] = FDI_LOOP_PARAM_SP_HI,
    FDI_REAL_PARAM(P_DV_LO, "dv_lo", -INFINITY,
                   "DV engineering range, low end: a DV below it is not fed forward"),
    FDI_REAL_PARAM(P_DV_HI, "dv_hi", INFINITY,
                   "DV engineering range, high end: a DV above it is not fed forward"),
    [P_NUM] = {.name = "num",
               .kind = FDI_PARAM_REAL_ARRAY,
               .min_len = 1,
               .def_array = fdi_zero_default,
               .def_array_len = 1,
               .description = "transfer: b1 .. bm, the numerator's coefficients of q^-1 .. q^-m"},
    [P_DEN] = {.name = "den",
               .kind = FDI_PARAM_REAL_ARRAY,
               .min_len = 1,
               .def_array = one_default,
               .def_array_len = 1,
               .description =
                   "transfer: 1, a1 .. an, the denominator's coefficients of q^0 .. q^-n"},
    FDI_MATRIX_PARAM(P_A, "A", fdi_zero_default, "state_space: A, n x n row-major"),
    FDI_MATRIX_PARAM(P_B, "B", fdi_zero_default, "state_space: B, n (its length sets n)"),
    FDI_MATRIX_PARAM(P_C, "C", fdi_zero_default, "state_space: C, n (ym = C x)"),
    FDI_ENUM_PARAM(P_BASIS, "basis", "step", bases,
                   "MV over the horizon: step (one coincidence point, h), ramp (step and ramp, "
                   "points h and h2: a ramping setpoint without lag) or parabola (step, ramp and "
                   "parabola, points h, h2, h3: a parabolic setpoint without lag)"),
    FDI_INT_PARAM(P_H2, "h2", 0, "second coincidence point, samples (ramp, parabola; 0: 2 h)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0, .max = 10000),
    FDI_INT_PARAM(P_H3, "h3", 0, "third coincidence point, samples (parabola; 0: 3 h)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0, .max = 10000),
    [P_MAN_OUT] = FDI_LOOP_PARAM_MAN_OUT,
};

static const fdi_port_desc inputs[] = {
    [I_PV] = {.name = "PV", .description = "process value (the CV)"},
    [I_SP] = FDI_LOOP_IN_SP,
    [I_CAS] = FDI_LOOP_IN_CAS,
    [I_MODE] = FDI_LOOP_IN_MODE,
    [I_MAN] = FDI_LOOP_IN_MAN,
    [I_DV] = {.name = "DV", .optional = 1, .description = "measured disturbance (feedforward)"},
    [I_BKCAL] = {.name = "BKCAL_IN",
                 .optional = 1,
                 .description = "what the previous OUT achieved downstream (a slave's BKCAL_OUT "
                                "through a unit delay): the model is fed with it"},
};
static const fdi_port_desc outputs[] = {
    [O_OUT] = {.name = "OUT", .description = "manipulated variable MV"},
    [O_YM] = {.name = "YM", .description = "model output, delayed by the dead time"},
    [O_RES] = {.name = "RES", .description = "PV - YM: model residual for FDI"},
    [O_SP] = FDI_LOOP_OUT_SP,
    [O_MODE] = FDI_LOOP_OUT_MODE,
    [O_BKCAL] = {.name = "BKCAL_OUT",
                 .description = "the setpoint the applied OUT answers: SP_USED unless OUT is "
                                "limited or in MAN (for a master's BKCAL_IN); UNCERTAIN "
                                "unless in CAS"},
};

typedef struct {
  int n;               /* model states; the model's arrays are in the block's memory, sized by n */
  double *Ad, *bd, *c; /* n x n, n, n */
  double *Mh, Sh;      /* c Ad^h (n) and the step response at h */
  double beta_h, mv0, pv0;
  int nb;                            /* basis functions: 1 step, 2 and ramp, 3 and parabola */
  double *Mhj[3];                    /* c Ad^hj for the coincidence points (Mhj[0] = Mh) */
  double beta_hj[3], ffhj[3], hj[3]; /* beta^hj, the DV's factor, hj in samples */
  double g[3];    /* nb > 1: mu0 = g . rhs (the first row of the basis matrix's inverse) */
  double dmu_dsp; /* d mu0 / d SP: the law's inverse (BKCAL_OUT) */
  /* a CLTR written while running: the old trajectory's factors until the next law scan, which
   * turns the difference into a bump that decays along the new trajectory (no kick) */
  int retuned;
  double old_beta_h, old_beta_hj[3], old_dmu_dsp, bump, bump_decay;
  double sp_prev, dsp_prev; /* the last SP used and its last change (NAN: none) */
  double ad, kd, ffh;       /* disturbance model: lag, gain, its h-step factor */
  double dv_lo, dv_hi;      /* DV engineering range */
  double dv_last;           /* the last DV fed forward (NAN before one) */
  int d;
  double *x, xd, mv; /* model states (n), applied MV */
  double *x_prev;    /* the states before the last update, to redo it (BKCAL_IN) */
  double *hist;      /* ym history for the dead time: d + 1 slots of extra memory */
  int head, stepped; /* hist[head] is ym(k - d); the newest entry is the slot before it */
  fdi_loop loop;     /* modes, setpoint, MV limits (shared with pid) */
} pfc_state;

/* c = a b, n x n (c may alias a or b). */
static void mat_mul(const double *a, const double *b, double *c, int n) {
  double r[PFC_MAX_N * PFC_MAX_N];
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      double sum = 0.0;
      for (int k = 0; k < n; k++) sum += a[i * n + k] * b[k * n + j];
      r[i * n + j] = sum;
    }
  memcpy(c, r, sizeof(double) * (size_t)(n * n));
}

/* y = Ad x + bd u, the model's step (y may not alias x). */
static void model_step(const pfc_state *s, const double *x, double u, double *y) {
  for (int i = 0; i < s->n; i++) {
    double sum = 0.0;
    for (int j = 0; j < s->n; j++) sum += s->Ad[i * s->n + j] * x[j];
    y[i] = sum + s->bd[i] * u;
  }
}

static double dot(const double *a, const double *b, int n) {
  double sum = 0.0;
  for (int i = 0; i < n; i++) sum += a[i] * b[i];
  return sum;
}

/* c Ad^h (a row), and the responses at h to the basis functions from rest: resp[0] a unit step,
 * resp[1] a unit ramp (u(i) = i), resp[2] a parabola (u(i) = i^2). */
static void horizon(const pfc_state *s, int h, double *row, double *resp) {
  int n = s->n;
  double M[PFC_MAX_N * PFC_MAX_N] = {0}, P[PFC_MAX_N * PFC_MAX_N];
  for (int i = 0; i < n; i++) M[i * n + i] = 1.0;
  memcpy(P, s->Ad, sizeof(double) * (size_t)(n * n));
  for (int e = h; e > 0; e >>= 1) { /* Ad^h by squaring */
    if (e & 1) mat_mul(M, P, M, n);
    mat_mul(P, P, P, n);
  }
  for (int j = 0; j < n; j++) {
    row[j] = 0.0;
    for (int i = 0; i < n; i++) row[j] += s->c[i] * M[i * n + j];
  }
  /* sum_{i<h} u(h - 1 - i) c Ad^i bd for u = 1, j, j^2 */
  double v[PFC_MAX_N], t[PFC_MAX_N], sum = 0.0, rsum = 0.0, psum = 0.0;
  memcpy(v, s->bd, sizeof(double) * (size_t)n);
  for (int i = 0; i < h; i++) {
    double y = dot(s->c, v, n), j = (double)(h - 1 - i);
    sum += y;
    rsum += j * y;
    psum += j * j * y;
    for (int r = 0; r < n; r++) t[r] = dot(&s->Ad[r * n], v, n);
    memcpy(v, t, sizeof(double) * (size_t)n);
  }
  resp[0] = sum, resp[1] = rsum, resp[2] = psum;
}

/* Model at rest at the operating point: deviations zero, MV = mv0, and the delay line. */
static void rest(pfc_state *s) {
  s->mv = s->mv0;
  memset(s->x, 0, sizeof(double) * (size_t)s->n);
  s->xd = 0.0;
  s->dv_last = NAN;
  s->sp_prev = s->dsp_prev = NAN;
  s->bump = 0.0, s->retuned = 0;
  for (int i = 0; i <= s->d; i++) s->hist[i] = 0.0; /* ym at rest */
  s->head = s->stepped = 0;
  fdi_loop_reset(&s->loop);
}

/* Dead time in samples of the task period, as init and the memory size both need it. */
static long dead_samples(const fdi_param_value *p, double dt) {
  double d = floor(p[P_DEAD].real / dt + 0.5);
  return d > MAX_DEAD ? MAX_DEAD + 1L : (long)d;
}

/* The model's order as its parameters give it, within 1 .. PFC_MAX_N (init refuses others). */
static int model_order(const fdi_param_value *p) {
  int model = (int)p[P_MODEL].integer, n = 2;
  if (model == 3) n = p[P_DEN].len - 1 > p[P_NUM].len ? p[P_DEN].len - 1 : p[P_NUM].len;
  if (model == 4) n = p[P_B].len;
  return n < 1 ? 1 : n > PFC_MAX_N ? PFC_MAX_N : n;
}

/* The memory: the dead time's ym history (d + 1), then Ad, bd, c, Mh, x, x_prev and a row
 * c Ad^hj for each further coincidence point of the basis. */
static size_t pfc_extra(const fdi_param_value *p, double dt) {
  long d = dead_samples(p, dt);
  int n = model_order(p), rows = 5 + (int)p[P_BASIS].integer;
  return ((size_t)(d > MAX_DEAD ? 1 : d + 1) + (size_t)(n * n + rows * n)) * sizeof(double);
}

static fdi_status pfc_init(void *state, fdi_init_ctx *ctx) {
  pfc_state *s = state;
  const fdi_param_value *p = ctx->params;
  double Ts = ctx->dt, K = p[P_K].real;
  memset(s, 0, sizeof *s);
  long d = dead_samples(p, Ts);
  if (d > MAX_DEAD)
    return fdi_param_error(ctx, P_DEAD,
                           "dead time of %g s is more than %d samples of the %g s period",
                           p[P_DEAD].real, MAX_DEAD, Ts);
  s->d = (int)d;
  int nmax = model_order(p);
  double *mem = ctx->extra;
  s->hist = mem, mem += s->d + 1;
  int rows = 5 + (int)p[P_BASIS].integer;
  memset(mem, 0, sizeof(double) * (size_t)(nmax * nmax + rows * nmax));
  s->Ad = mem, mem += nmax * nmax;
  s->bd = mem, mem += nmax;
  s->c = mem, mem += nmax;
  s->Mh = mem, mem += nmax;
  s->x = mem, mem += nmax;
  s->x_prev = mem, mem += nmax;
  s->Mhj[0] = s->Mh;
  for (int j = 1; j < rows - 4; j++) s->Mhj[j] = mem, mem += nmax;
  int model = (int)p[P_MODEL].integer;
  double scale = fabs(K); /* the size of the model's response, for the check on S_h */
  if (model <= 2) {
    if (K == 0.0) return fdi_param_error(ctx, P_K, "the model gain must not be 0");
    double a1 = exp(-Ts / p[P_T1].real), a2 = exp(-Ts / p[P_T2].real);
    s->n = 2, s->c[1] = 1.0; /* ym = x2 */
    switch (model) {
    case 0: /* first order: x2 only */
      s->Ad[3] = a1;
      s->bd[1] = K * (1.0 - a1);
      break;
    case 1: /* x1 = first lag (gain K), x2 = second lag of x1 */
      s->Ad[0] = a1, s->Ad[2] = 1.0 - a2, s->Ad[3] = a2;
      s->bd[0] = K * (1.0 - a1);
      break;
    default: /* integrating */ s->Ad[3] = 1.0; s->bd[1] = K * Ts;
    }
  } else if (model == 3) {
    /* transfer: observable canonical form, x1(k+1) = -a1 x1 + x2 + b1 u, .., y = x1 */
    const fdi_param_value *num = &p[P_NUM], *den = &p[P_DEN];
    int n = den->len - 1 > num->len ? den->len - 1 : num->len;
    if (den->array[0] != 1.0)
      return fdi_param_error(ctx, P_DEN, "must start with 1 (the coefficient of q^0), not %g",
                             den->array[0]);
    if (n < 1 || n > PFC_MAX_N)
      return fdi_param_error(ctx, n < 1 ? P_NUM : P_DEN,
                             "gives a model of order %d: 1 to %d is supported", n, PFC_MAX_N);
    s->n = n, s->c[0] = 1.0, scale = 0.0;
    for (int i = 0; i < n; i++) {
      s->Ad[i * n] = i + 1 < den->len ? -den->array[i + 1] : 0.0;
      if (i + 1 < n) s->Ad[i * n + i + 1] = 1.0;
      s->bd[i] = i < num->len ? num->array[i] : 0.0;
      scale += fabs(s->bd[i]);
    }
    if (scale == 0.0) return fdi_param_error(ctx, P_NUM, "is zero: the model does not respond");
  } else {
    int n = p[P_B].len;
    if (n > PFC_MAX_N)
      return fdi_param_error(ctx, P_B, "has %d states: up to %d are supported", n, PFC_MAX_N);
    s->n = n;
    fdi_status st = fdi_take_matrix(ctx, P_A, s->Ad, n, n, 0, "n x n");
    if (st == FDI_OK) st = fdi_take_matrix(ctx, P_C, s->c, 1, n, 0, "1 x n");
    if (st != FDI_OK) return st;
    memcpy(s->bd, p[P_B].array, sizeof(double) * (size_t)n);
    scale = sqrt(dot(s->bd, s->bd, n) * dot(s->c, s->c, n));
    if (scale == 0.0)
      return fdi_param_error(ctx, P_B, "B or C is zero: the model does not respond");
  }
  int h = (int)p[P_H].integer;
  double resp[3][3]; /* resp[j][k]: basis k's response at the coincidence point j */
  horizon(s, h, s->Mh, resp[0]);
  s->Sh = resp[0][0];
  if (!(fabs(s->Sh) > 1e-12 * scale))
    return fdi_param_error(ctx, P_H, "the model barely responds within h = %d samples: raise h", h);
  double cltr = p[P_CLTR].real, tau_ref = p[P_TAU_REF].real;
  if (cltr > 0.0 && tau_ref > 0.0)
    return fdi_param_error(ctx, P_TAU_REF, "give cltr or tau_ref, not both (cltr = 3 tau_ref)");
  if (!(cltr > 0.0) && !(tau_ref > 0.0))
    return fdi_param_error(ctx, P_CLTR,
                           "give the closed-loop response time cltr (to 95 %%) or its time "
                           "constant tau_ref");
  if (!(tau_ref > 0.0)) tau_ref = cltr / 3.0;
  s->beta_h = pow(exp(-Ts / tau_ref), h);
  s->nb = (int)p[P_BASIS].integer + 1;
  if (s->nb > 1) {
    /* nb coincidence points: sum_k resp[j][k] mu_k = rhs_j; mu0 = g . rhs */
    int pts[3] = {h, p[P_H2].integer > 0 ? (int)p[P_H2].integer : 2 * h,
                  p[P_H3].integer > 0 ? (int)p[P_H3].integer : 3 * h};
    if (pts[1] == h)
      return fdi_param_error(ctx, P_H2, "equals h: the %s basis needs distinct coincidence points",
                             bases[s->nb - 1]);
    if (s->nb == 3 && (pts[2] == h || pts[2] == pts[1]))
      return fdi_param_error(ctx, P_H3,
                             "is %d, as h or h2: the parabola basis needs three "
                             "distinct coincidence points",
                             pts[2]);
    for (int j = 1; j < s->nb; j++) horizon(s, pts[j], s->Mhj[j], resp[j]);
    int ok;
    if (s->nb == 2) { /* the 2 x 2 inverse's first row */
      double det = resp[0][0] * resp[1][1] - resp[1][0] * resp[0][1];
      ok = fabs(det) > 1e-9 * fabs(resp[0][0] * resp[1][1]);
      if (ok) s->g[0] = resp[1][1] / det, s->g[1] = -resp[0][1] / det;
    } else { /* G' g = e1: g is the first row of G^-1 */
      double Gt[9], e1[3] = {1.0, 0.0, 0.0};
      for (int j = 0; j < 3; j++)
        for (int k = 0; k < 3; k++) Gt[k * 3 + j] = resp[j][k];
      ok = fdi_lu_solve(Gt, e1, 3, 1) == 0;
      double check = 0.0; /* a nearly singular G leaves g huge against the step's 1 / S_h */
      for (int j = 0; j < 3; j++) s->g[j] = e1[j], check += fabs(e1[j]);
      ok = ok && check * fabs(s->Sh) < 1e9;
    }
    if (!ok)
      return fdi_param_error(ctx, s->nb == 2 ? P_H2 : P_H3,
                             "the coincidence points %d, %d%s give the basis functions the same "
                             "shape: choose them further apart",
                             pts[0], pts[1], s->nb == 3 ? " and h3" : "");
    s->dmu_dsp = 0.0;
    for (int j = 0; j < s->nb; j++) {
      s->hj[j] = pts[j];
      s->beta_hj[j] = pow(exp(-Ts / tau_ref), pts[j]);
      /* through eps only: the setpoint's extrapolated change is held, so that at rest on a
       * limit BKCAL_OUT is the PV the loop can hold, as with the step basis (a master reading
       * a setpoint jump as a ramp would see its slave nearly keep up) */
      s->dmu_dsp += s->g[j] * (1.0 - s->beta_hj[j]);
    }
  }
  if (!(p[P_MV_MAX].real > p[P_MV_MIN].real))
    return fdi_param_error(ctx, P_MV_MAX, "mv_max must exceed mv_min");
  fdi_loop_init(&s->loop, p[P_MODE].integer, p[P_PV_TRACK].integer, p[P_BAD_PV].integer,
                p[P_SP].real, p[P_MV_MIN].real, p[P_MV_MAX].real, p[P_RATE].real, Ts);
  fdi_status rs = fdi_loop_init_ranges(&s->loop, ctx, P_PV_LO); /* PV_LO .. SP_HI in order */
  if (rs != FDI_OK) return rs;
  if (!(p[P_DV_LO].real < p[P_DV_HI].real))
    return fdi_param_error(ctx, P_DV_HI, "dv_hi must exceed dv_lo");
  s->dv_lo = p[P_DV_LO].real, s->dv_hi = p[P_DV_HI].real;
  s->mv0 = p[P_MV0].real;
  s->pv0 = p[P_PV0].real;
  if (s->mv0 < s->loop.out_min || s->mv0 > s->loop.out_max)
    return fdi_param_error(ctx, P_MV0, "mv0 = %g is outside [mv_min, mv_max]", s->mv0);
  s->ad = exp(-Ts / p[P_DV_TAU].real);
  s->kd = p[P_DV_GAIN].real;
  s->ffh = 1.0 - pow(s->ad, h);
  for (int j = 0; j < s->nb && s->nb > 1; j++) s->ffhj[j] = 1.0 - pow(s->ad, s->hj[j]);
  rest(s);
  ctx->out[O_OUT][0] = (fdi_signal){.v = s->mv, .q = FDI_GOOD};
  return FDI_OK;
}

static void pfc_reset(void *state) { rest(state); }

/* The closed-loop response time, the MV limits, the setpoint, the mode or the manual output
 * written while running: the reference trajectory's factors as init computes them, the model
 * and its state untouched. A new CLTR is made bumpless at the next law scan: the MV the old
 * trajectory would give there, the difference then decaying along the new one (pfc_step). */
static fdi_status pfc_retune(void *state, fdi_init_ctx *ctx, int changed) {
  pfc_state *s = state, t;
  if (changed == P_MAN_OUT) return fdi_loop_write_manual(&s->loop, ctx, P_MAN_OUT);
  fdi_status st = pfc_init(&t, ctx); /* its arrays in the scratch memory ctx gives */
  if (st != FDI_OK) return st;
  if ((changed == P_CLTR || changed == P_TAU_REF) && !s->retuned) {
    s->retuned = 1; /* the law as it was, for the next scan's bump */
    s->old_beta_h = s->beta_h, s->old_dmu_dsp = s->dmu_dsp;
    memcpy(s->old_beta_hj, s->beta_hj, sizeof s->beta_hj);
  }
  /* the bump decays as the new reference trajectory does: beta per sample */
  s->bump_decay = pow(t.beta_h, 1.0 / (double)ctx->params[P_H].integer);
  s->beta_h = t.beta_h, s->dmu_dsp = t.dmu_dsp;
  memcpy(s->beta_hj, t.beta_hj, sizeof s->beta_hj);
  fdi_loop_retune(&s->loop, &t.loop, changed == P_SP, changed == P_MODE);
  return FDI_OK;
}

/* A DV that may be fed forward: usable, within its range, and its feedforward's effect on the
 * MV within FDI_LOOP_PLAUSIBLE_SPANS output spans (derived from the tuning): a finite glitch
 * would otherwise stay in the feedforward's lag for hundreds of dv_tau. */
static int dv_ok(const pfc_state *s, const fdi_signal *dv) {
  if (!fdi_usable(dv) || !(dv->v >= s->dv_lo && dv->v <= s->dv_hi)) return 0;
  double span = s->loop.out_max - s->loop.out_min;
  return fabs(s->kd * dv->v - s->xd) / fabs(s->Sh) <= FDI_LOOP_PLAUSIBLE_SPANS * span;
}

/* The polynomial basis's prediction terms at the coincidence points, and its mu0 (MV - mv0):
 * their equations solved (g, at init). The setpoint's change over hj extrapolated from its last
 * change r (ramp) and its last two (parabola: a = r - r_prev). */
typedef struct {
  double free[3], ff[3], r, a;
} pfc_terms;

static double pfc_poly_mu0(const pfc_state *s, const pfc_terms *t, double sp, double cv,
                           double ym) {
  double mu0 = 0.0;
  for (int j = 0; j < s->nb; j++) {
    double h = s->hj[j], inc = s->nb == 2 ? h * t->r : h * (t->r + 0.5 * t->a) + 0.5 * h * h * t->a;
    mu0 += s->g[j] * ((1.0 - s->beta_hj[j]) * (sp - cv) + inc + ym - t->free[j] - t->ff[j]);
  }
  return mu0;
}

/* The law's MV (before the limits and any bump): the polynomial basis's, or the step basis's
 * closed form. */
static double pfc_law(const pfc_state *s, const pfc_terms *t, double sp, double cv, double ym,
                      double free, double ff) {
  return s->nb > 1 ? s->mv0 + pfc_poly_mu0(s, t, sp, cv, ym)
                   : s->mv0 + ((1.0 - s->beta_h) * (sp - cv) + ym - free - ff) / s->Sh;
}

static void pfc_step(void *state, const fdi_io *io) {
  pfc_state *s = state;
  const fdi_signal *pv = &io->in[I_PV][0];
  fdi_loop *l = &s->loop;
  int pv_ok = fdi_loop_pv_ok(l, pv);
  const fdi_signal *bkcal = io->in_connected[I_BKCAL] ? &io->in[I_BKCAL][0] : NULL;
  if (bkcal && !fdi_loop_bkcal_ok(l, bkcal)) bkcal = NULL; /* implausible: as if unwired */
  /* a DV that may not be fed forward leaves the last one that was in its place */
  if (io->in_connected[I_DV] && dv_ok(s, &io->in[I_DV][0])) s->dv_last = io->in[I_DV][0].v;
  int have_dv = io->in_connected[I_DV] && isfinite(s->dv_last);
  double dv = s->dv_last;
  /* Back-calculation: when the previous OUT was not achieved downstream (a slave limited or in
   * MAN), redo the model's last step with what was, and move on from there: no windup. */
  if (s->stepped && bkcal && io->in[I_BKCAL][0].v != s->mv) {
    double xn[PFC_MAX_N];
    model_step(s, s->x_prev, io->in[I_BKCAL][0].v - s->mv0, xn);
    double ym = dot(s->c, xn, s->n);
    if (isfinite(ym)) {
      memcpy(s->x, xn, sizeof(double) * (size_t)s->n);
      s->hist[(s->head + s->d) % (s->d + 1)] = ym; /* the newest entry */
      s->mv = io->in[I_BKCAL][0].v;
    }
  }
  double ym_now = dot(s->c, s->x, s->n), ym_delayed = s->hist[s->head];
  double sp = fdi_loop_begin(l, io->in_connected[I_MODE] ? &io->in[I_MODE][0] : NULL,
                             io->in_connected[I_SP] ? &io->in[I_SP][0] : NULL,
                             io->in_connected[I_CAS] ? &io->in[I_CAS][0] : NULL, bkcal, pv, pv_ok);
  /* The prediction terms, whenever the PV allows them: the law in AUTO and CAS, its inverse
   * (BKCAL_OUT) in every mode. */
  double cv = 0.0, free = 0.0, ff = 0.0;
  pfc_terms t;
  memset(&t, 0, sizeof t);
  if (pv_ok) {
    cv = pv->v + ym_now - ym_delayed; /* dead-time correction (deviations cancel) */
    free = dot(s->Mh, s->x, s->n);
    if (have_dv && s->kd != 0.0) ff = s->ffh * (s->kd * dv - s->xd);
    for (int j = 0; j < s->nb && s->nb > 1; j++) {
      t.free[j] = dot(s->Mhj[j], s->x, s->n);
      if (have_dv && s->kd != 0.0) t.ff[j] = s->ffhj[j] * (s->kd * dv - s->xd);
    }
    if (s->nb > 1 && isfinite(s->sp_prev)) t.r = sp - s->sp_prev; /* per sample */
    if (s->nb > 2 && isfinite(s->dsp_prev)) t.a = t.r - s->dsp_prev;
  }
  uint8_t q = FDI_GOOD;
  double mv = s->mv;
  int unlimited = 0; /* the law's own MV went out: BKCAL_OUT is the SP itself */
  /* Initialisation (IMAN): the slave says, by an UNCERTAIN BKCAL_IN, that it does not follow
   * this OUT (it is in MAN or AUTO). OUT tracks what the slave uses, so that its return to CAS
   * is bumpless (the setpoint tracks the PV, with pv_tracking). */
  if (l->iman) {
    mv = bkcal->v;
  } else if (l->mode == FDI_LOOP_MAN) {
    mv = fdi_loop_manual(l, io->in_connected[I_MAN] ? &io->in[I_MAN][0] : NULL, mv);
    if (!pv_ok) q = FDI_UNCERTAIN;
  } else if (!pv_ok) {
    q = FDI_UNCERTAIN; /* hold: no MV from a bad measurement */
  } else {
    double raw = pfc_law(s, &t, sp, cv, ym_now, free, ff), span = l->out_max - l->out_min;
    if (s->retuned) { /* the first law scan after a new CLTR: no kick, the bump then decays */
      pfc_state old = *s;
      old.beta_h = s->old_beta_h, old.dmu_dsp = s->old_dmu_dsp;
      memcpy(old.beta_hj, s->old_beta_hj, sizeof old.beta_hj);
      double was = pfc_law(&old, &t, sp, cv, ym_now, free, ff);
      if (isfinite(was - raw)) s->bump += was - raw;
      s->retuned = 0;
    }
    raw += s->bump;
    if (fabs(raw - fdi_loop_clamp(l, raw)) <= FDI_LOOP_PLAUSIBLE_SPANS * span) {
      mv = fdi_loop_limit(l, s->mv, raw);
      unlimited = mv == raw;
      q = pv->q;
    } else {
      /* a law that asks for more than a hundred spans: a glitch in PV or SP; hold */
      q = FDI_UNCERTAIN;
    }
  }
  s->mv = mv;
  s->bump *= s->bump_decay; /* 0 until a CLTR is written; then along the new trajectory */
  if (!(fabs(s->bump) >= 1e-300)) s->bump = 0.0;
  /* Outputs, then the model advances with the MV applied. */
  io->out[O_OUT][0] = (fdi_signal){.v = mv, .q = q};
  double ym_pv = s->pv0 + ym_delayed + s->xd; /* in PV units */
  io->out[O_YM][0] = (fdi_signal){.v = ym_pv, .q = FDI_GOOD};
  if (pv_ok)
    fdi_set(&io->out[O_RES][0], pv->v - ym_pv, pv->q);
  else
    io->out[O_RES][0].q = FDI_BAD;
  io->out[O_SP][0] = (fdi_signal){.v = sp, .q = l->shed ? FDI_UNCERTAIN : FDI_GOOD};
  io->out[O_MODE][0] = (fdi_signal){.v = fdi_loop_mode_out(l), .q = FDI_GOOD};
  /* BKCAL_OUT: the setpoint for which the law gives the MV applied (the law solved for SP);
   * GOOD while in CAS, UNCERTAIN otherwise: "I do not follow your OUT" (the master's IMAN). */
  uint8_t qb = fdi_loop_bkcal_quality(l);
  if (pv_ok && unlimited)
    fdi_set(&io->out[O_BKCAL][0], sp, qb);
  else if (pv_ok && s->nb > 1) /* mu0 is linear in SP: move SP by what the MV lacks */
    fdi_set(&io->out[O_BKCAL][0],
            sp + (mv - s->bump - s->mv0 - pfc_poly_mu0(s, &t, sp, cv, ym_now)) / s->dmu_dsp, qb);
  else if (pv_ok)
    fdi_set(&io->out[O_BKCAL][0],
            cv + (s->Sh * (mv - s->bump - s->mv0) - ym_now + free + ff) / (1.0 - s->beta_h), qb);
  else
    io->out[O_BKCAL][0].q = FDI_BAD;
  double xn[PFC_MAX_N];
  model_step(s, s->x, mv - s->mv0, xn);
  int finite = 1;
  for (int i = 0; i < s->n; i++) finite &= isfinite(xn[i]);
  if (finite) {
    memcpy(s->x_prev, s->x, sizeof(double) * (size_t)s->n);
    memcpy(s->x, xn, sizeof(double) * (size_t)s->n);
  }
  if (pv_ok) {
    s->dsp_prev = isfinite(s->sp_prev) ? sp - s->sp_prev : NAN;
    s->sp_prev = sp;
  }
  if (have_dv) s->xd = s->ad * s->xd + (1.0 - s->ad) * s->kd * dv;
  /* Delay line: hist[head] is ym(k - d) at the next scan. */
  s->hist[s->head] = dot(s->c, s->x, s->n);
  s->head = (s->head + 1) % (s->d + 1);
  s->stepped = 1;
}

const fdi_block_type fdi_type_pfc = {
    .name = "pfc",
    .summary = "Predictive functional control: first/second-order, integrating, transfer-function "
               "or state-space model, step or ramp basis, dead time, MV limits and rate, "
               "MAN/AUTO/CAS",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(pfc_state),
    .extra_size = pfc_extra,
    .init = pfc_init,
    .step = pfc_step,
    .reset = pfc_reset,
    .retune = pfc_retune,
};
