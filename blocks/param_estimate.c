/*
 * param_estimate - the continuous-time parameters Theta = [K, T1, T2] of seed 003's eq. 22,
 *
 *   G(s) = K e^(-s Td) / ((T1 s + 1) (T2 s + 1)),
 *
 * from the input U (the valve) and the output Y (the measured temperature), and their distance
 * from the nominal parameters (section 3.2, eqs. 24-25, figures 7-8).
 *
 * The samples of one batch (mode batch: while TRIGGER >= 0.5, estimated when it falls; at most
 * max_samples of them) or the last `window` samples (mode moving: every `every` scans, while
 * TRIGGER is high or unconnected) are fitted, by method
 *
 *   output_error  the simulation error of the exact ZOH discretisation of G(s) with an output
 *                 offset y0 and the two initial states, sum (y - y0 - K g_u - xj0 g_j - xr0 g_r)^2:
 *                 for given (T1, T2) that is linear in (K, y0, xj0, xr0), solved exactly
 *                 (variable projection); (ln T1, ln T2) by Levenberg-Marquardt from the last
 *                 estimate (the first from `guess`). Consistent under measurement noise;
 *   arx           least squares on y(k) = -a1 y(k-1) - a2 y(k-2) + b1 u(k-1-d) + b2 u(k-2-d) + c,
 *                 mapped back through the poles (T_i = -Ts / ln z_i, K = B(1) / A(1)): exact on
 *                 noise-free second-order data, biased by noise and by unmodelled lags.
 *
 * THETA is [K, T_fast, T_slow]. The first `learn` estimates give Theta_0 (their mean) and their
 * spread (covariance); then DTHETA = Theta_hat - Theta_0 (eq. 24), DIST = the Mahalanobis
 * distance sqrt(DTHETA^T S^-1 DTHETA) (distance = "mahalanobis") or the weighted one
 * sqrt(sum (DTHETA_i / s_i)^2) ("weighted"), SYMPTOM = DIST > limit. theta0 and spread given as
 * parameters replace the learning.
 *
 * Back to physical parameters (eq. 21): with `known_lag` > 0 (a lag the design knows, the
 * jacket's), the same samples are also fitted by output error to the physical structure
 *
 *   G_p(s) = K e^(-s Td) / ((T_known s + 1) (T_a s + 1) (T_b s + 1)),
 *
 * PHYS = [K, T_slow, T_fast] of the two unknown lags (for the reactor: the holdup's lag, its
 * heat capacity over the heat-transfer conductance, and the sensor's lag), DPHYS = PHYS - PHYS_0
 * in those units. Theta = f(p) has no closed-form inverse when the second-order model is short
 * of the plant's order, so eq. 21 is solved as the least squares of the data against G_p; the
 * distance stays on Theta, as in the seed.
 *
 * STATUS says what the last estimate did: 0 an estimate, 1 learning Theta_0, 2 no TRIGGER wired
 * (batch mode needs it), 3 no second-order lag fits (arx: no two real poles in (0, 1);
 * output_error: no convergence), 4 too few samples or no excitation, 5 the learnt spread is
 * singular, 6 the batch was longer than max_samples (its first max_samples used), 7 THETA is
 * new but the physical fit failed (PHYS the last one, UNCERTAIN). A BAD or
 * non-finite input ends the samples' continuity: what came before the gap is dropped.
 * The estimate runs on the scan that closes the batch: O(max_samples x iterations), bounded.
 */
#include <string.h>

#include "builtin.h"
#include "linalg.h"

enum { MAX_DEAD = 10000 };
enum {
  P_DEAD,
  P_MODE,
  P_METHOD,
  P_WINDOW,
  P_EVERY,
  P_MAX_SAMPLES,
  P_MIN_SAMPLES,
  P_GUESS,
  P_ITER,
  P_LEARN,
  P_THETA0,
  P_SPREAD,
  P_DISTANCE,
  P_LIMIT,
  P_KNOWN_LAG,
  P_PHYS0
};
enum { MODE_BATCH, MODE_MOVING };
enum { M_OE, M_ARX };
enum { D_MAHALANOBIS, D_WEIGHTED };
enum {
  ST_OK,
  ST_LEARNING,
  ST_NO_TRIGGER,
  ST_NOT_SECOND_ORDER,
  ST_SINGULAR,
  ST_SPREAD,
  ST_TRUNCATED,
  ST_PHYS_FAILED
};

static const char *const modes[] = {"batch", "moving", 0};
static const char *const methods[] = {"output_error", "arx", 0};
static const char *const distances[] = {"mahalanobis", "weighted", 0};
static const double zero = 0.0, default_guess[3] = {1.0, 10.0, 100.0};

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_DEAD, "dead_time", 0.0,
                   "dead time Td of the model (rounded to whole task periods)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_ENUM_PARAM(P_MODE, "mode", "batch", modes,
                   "batch (the samples while TRIGGER is high, estimated when it falls) or moving "
                   "(the last `window` samples, every `every` scans)"),
    FDI_ENUM_PARAM(P_METHOD, "method", "output_error", methods,
                   "output_error (simulation error, variable projection and Levenberg-Marquardt) "
                   "or arx (least squares, mapped back)"),
    FDI_INT_PARAM(P_WINDOW, "window", 360, "moving: samples in the window",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 10, .max = 100000),
    FDI_INT_PARAM(P_EVERY, "every", 0, "moving: scans between estimates (0: the window length)",
                  .limits = FDI_HAS_MIN, .min = 0),
    FDI_INT_PARAM(P_MAX_SAMPLES, "max_samples", 2000, "batch: most samples kept of a batch",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 10, .max = 100000),
    FDI_INT_PARAM(P_MIN_SAMPLES, "min_samples", 20, "fewest samples for an estimate",
                  .limits = FDI_HAS_MIN, .min = 10),
    [P_GUESS] = {.name = "guess",
                 .kind = FDI_PARAM_REAL_ARRAY,
                 .def_array = default_guess,
                 .def_array_len = 3,
                 .min_len = 3,
                 .max_len = 3,
                 .description = "output_error: [K, T1, T2] the first fit starts from (s); later "
                                "fits start from the last estimate"},
    FDI_INT_PARAM(P_ITER, "iterations", 40,
                  "output_error: most Levenberg-Marquardt steps per estimate",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 1000),
    FDI_INT_PARAM(P_LEARN, "learn", 5, "first estimates that give Theta_0 and its spread",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 2, .max = 1000),
    [P_THETA0] = {.name = "theta0",
                  .kind = FDI_PARAM_REAL_ARRAY,
                  .def_array = &zero,
                  .def_array_len = 1,
                  .description = "nominal [K, T_fast, T_slow] given instead of learnt (with "
                                 "spread)"},
    [P_SPREAD] = {.name = "spread",
                  .kind = FDI_PARAM_REAL_ARRAY,
                  .def_array = &zero,
                  .def_array_len = 1,
                  .description = "with theta0: standard deviations of K, T_fast, T_slow"},
    FDI_ENUM_PARAM(P_DISTANCE, "distance", "mahalanobis", distances,
                   "mahalanobis (the learnt covariance) or weighted (each parameter by its "
                   "standard deviation)"),
    FDI_REAL_PARAM(P_LIMIT, "limit", 4.0, "DIST above which SYMPTOM is 1",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
    FDI_REAL_PARAM(P_KNOWN_LAG, "known_lag", 0.0,
                   "output_error: a lag known from design (> 0: also fit the physical "
                   "third-order structure with it, PHYS; 0: no physical fit)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    [P_PHYS0] = {.name = "phys0",
                 .kind = FDI_PARAM_REAL_ARRAY,
                 .def_array = &zero,
                 .def_array_len = 1,
                 .description = "nominal [K, T_slow, T_fast] of the physical fit given instead "
                                "of learnt"},
};

static const fdi_port_desc inputs[] = {
    {.name = "U", .description = "model input (valve position)"},
    {.name = "Y", .description = "model output (measured temperature)"},
    {.name = "TRIGGER",
     .optional = 1,
     .description = "batch: high during the batch, the estimate when it falls; moving: "
                    "estimates only while high (when wired)"},
};
static const fdi_port_desc outputs[] = {
    {.name = "THETA", .width = 3, .description = "estimated [K, T_fast, T_slow]"},
    {.name = "DTHETA", .width = 3, .description = "Theta_hat - Theta_0 (eq. 24)"},
    {.name = "DIST", .description = "distance of Theta_hat from Theta_0 against the spread"},
    {.name = "SYMPTOM", .description = "1 when DIST > limit"},
    {.name = "STATUS",
     .description = "0 ok, 1 learning, 2 no trigger, 3 no fit, 4 singular, "
                    "5 singular spread, 6 batch truncated, 7 physical fit failed"},
    {.name = "COUNT", .description = "estimates so far"},
    {.name = "PHYS",
     .width = 3,
     .description = "known_lag: physical [K, T_slow, T_fast] beside the known lag"},
    {.name = "DPHYS", .width = 3, .description = "known_lag: PHYS - PHYS_0, in its units"},
};

typedef struct {
  int d, mode, method, cap, every, learn, metric, min_samples, iters, given;
  double limit, dt;
  /* samples: a ring of `cap` (u, y) pairs (extra memory), and the fit's work arrays */
  double *su, *sy, *w; /* cap, cap, 10 cap */
  long pushed, since;
  int was_high, truncated;
  double guess[3], last[3]; /* where the next output-error fit starts: K, T1, T2 */
  int have_last;
  /* Theta_0 and the spread */
  double sum[3], sum2[9], theta0[3], Sinv[9], sd[3];
  int learnt, have_ref;
  long estimates;
  double theta[3], dtheta[3], dist;
  int status, symptom;
  /* the physical fit (known > 0): its nominal learnt like Theta_0's */
  double known, phys[3], phys0[3], phys_sum[3], dphys[3];
  int phys_given, phys_learnt, phys_have_ref, phys_estimates, phys_failed;
} pe_state;

static int dead_samples(const fdi_param_value *p, double dt) {
  double d = dt > 0.0 ? p[P_DEAD].real / dt : 0.0;
  return d > MAX_DEAD ? MAX_DEAD : (int)floor(d + 0.5);
}

static int capacity(const fdi_param_value *p) {
  return (int)(p[P_MODE].integer == MODE_MOVING ? p[P_WINDOW].integer : p[P_MAX_SAMPLES].integer);
}

static size_t pe_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  /* the samples (2), the fit's work arrays (8) and an unrolled window (2) */
  return (size_t)capacity(p) * 12 * sizeof(double);
}

/* Inverse of the symmetric 3 x 3 matrix S into Si; 0 when singular. */
static int inverse3(const double *S, double *Si) {
  double c00 = S[4] * S[8] - S[5] * S[7], c01 = S[5] * S[6] - S[3] * S[8];
  double c02 = S[3] * S[7] - S[4] * S[6];
  double det = S[0] * c00 + S[1] * c01 + S[2] * c02;
  double scale = fabs(S[0] * S[4] * S[8]) + 1e-300;
  if (!(fabs(det) > 1e-12 * scale)) return 0;
  Si[0] = c00 / det, Si[1] = (S[2] * S[7] - S[1] * S[8]) / det;
  Si[2] = (S[1] * S[5] - S[2] * S[4]) / det;
  Si[3] = c01 / det, Si[4] = (S[0] * S[8] - S[2] * S[6]) / det;
  Si[5] = (S[2] * S[3] - S[0] * S[5]) / det;
  Si[6] = c02 / det, Si[7] = (S[1] * S[6] - S[0] * S[7]) / det;
  Si[8] = (S[0] * S[4] - S[1] * S[3]) / det;
  return 1;
}

static void pe_reset(void *state) {
  pe_state *s = state;
  s->pushed = 0, s->since = 0, s->was_high = 0, s->truncated = 0, s->have_last = 0;
  s->learnt = 0, s->have_ref = s->given, s->estimates = 0;
  memset(s->sum, 0, sizeof s->sum);
  memset(s->sum2, 0, sizeof s->sum2);
  s->status = ST_LEARNING, s->symptom = 0, s->dist = 0.0;
  s->phys_learnt = 0, s->phys_have_ref = s->phys_given, s->phys_estimates = 0;
  s->phys_failed = 0;
  memset(s->phys_sum, 0, sizeof s->phys_sum);
}

static fdi_status pe_init(void *state, fdi_init_ctx *ctx) {
  pe_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->dt = ctx->dt;
  s->d = dead_samples(p, ctx->dt);
  s->mode = (int)p[P_MODE].integer;
  s->method = (int)p[P_METHOD].integer;
  s->cap = capacity(p);
  s->every = p[P_EVERY].integer > 0 ? (int)p[P_EVERY].integer : s->cap;
  s->learn = (int)p[P_LEARN].integer;
  s->metric = (int)p[P_DISTANCE].integer;
  s->limit = p[P_LIMIT].real;
  s->min_samples = (int)p[P_MIN_SAMPLES].integer;
  s->iters = (int)p[P_ITER].integer;
  if (s->min_samples > s->cap)
    return fdi_param_error(ctx, P_MIN_SAMPLES, "is %d; at most %d samples are kept", s->min_samples,
                           s->cap);
  if (s->d + 3 >= s->min_samples)
    return fdi_param_error(ctx, P_MIN_SAMPLES, "is %d; the dead time alone is %d samples",
                           s->min_samples, s->d);
  for (int i = 0; i < 3; i++) {
    s->guess[i] = p[P_GUESS].array[i];
    if (i > 0 && !(s->guess[i] > 0.0))
      return fdi_param_error(ctx, P_GUESS, "time constants are > 0 (element %d is %g)", i,
                             s->guess[i]);
  }
  s->su = ctx->extra;
  s->sy = s->su + s->cap;
  s->w = s->sy + s->cap;
  const fdi_param_value *t0 = &p[P_THETA0], *sp = &p[P_SPREAD];
  s->given = !(t0->len == 1 && t0->array[0] == 0.0);
  if (s->given) {
    if (t0->len != 3)
      return fdi_param_error(ctx, P_THETA0, "has %d values; [K, T_fast, T_slow] needs 3", t0->len);
    if (sp->len != 3)
      return fdi_param_error(ctx, P_SPREAD,
                             "has %d values; with theta0 it needs 3 standard deviations", sp->len);
    memset(s->Sinv, 0, sizeof s->Sinv);
    for (int i = 0; i < 3; i++) {
      if (!(sp->array[i] > 0.0))
        return fdi_param_error(ctx, P_SPREAD, "element %d is %g; standard deviations are > 0", i,
                               sp->array[i]);
      s->theta0[i] = t0->array[i], s->sd[i] = sp->array[i];
      s->Sinv[i * 4] = 1.0 / (s->sd[i] * s->sd[i]);
    }
  }
  s->known = p[P_KNOWN_LAG].real;
  if (s->known > 0.0 && s->method != M_OE)
    return fdi_param_error(ctx, P_KNOWN_LAG,
                           "is %g; the physical fit is by output error (method = \"arx\")",
                           s->known);
  const fdi_param_value *p0 = &p[P_PHYS0];
  s->phys_given = !(p0->len == 1 && p0->array[0] == 0.0);
  if (s->phys_given) {
    if (p0->len != 3)
      return fdi_param_error(ctx, P_PHYS0, "has %d values; [K, T_slow, T_fast] needs 3", p0->len);
    if (!(s->known > 0.0))
      return fdi_param_error(ctx, P_PHYS0, "is given but known_lag is 0 (no physical fit)");
    memcpy(s->phys0, p0->array, sizeof s->phys0);
  }
  pe_reset(s);
  return FDI_OK;
}

/* ---- the fits, on n samples u[0..n-1], y[0..n-1] ------------------------------------------- */

/* arx: least squares of the ARX(2, 2) with an offset, mapped to [K, T1, T2]. */
static int fit_arx(const pe_state *s, const double *u, const double *y, long n, double *theta) {
  enum { NP = 5 };
  double A[NP * NP] = {0}, b[NP] = {0}, x[NP], L[NP * NP];
  long rows = 0;
  for (long k = s->d + 2; k < n; k++, rows++) {
    const double phi[NP] = {-y[k - 1], -y[k - 2], u[k - 1 - s->d], u[k - 2 - s->d], 1.0};
    for (int i = 0; i < NP; i++) {
      b[i] += phi[i] * y[k];
      for (int j = 0; j < NP; j++) A[i * NP + j] += phi[i] * phi[j];
    }
  }
  if (rows < s->min_samples || fdi_cholesky_solve(A, b, x, NP, L) != 0) return ST_SINGULAR;
  double a1 = x[0], a2 = x[1], disc = a1 * a1 - 4.0 * a2;
  if (!(disc >= 0.0)) return ST_NOT_SECOND_ORDER;
  double r = sqrt(disc), z1 = 0.5 * (-a1 + r), z2 = 0.5 * (-a1 - r);
  if (!(z1 > 0.0 && z1 < 1.0 && z2 > 0.0 && z2 < 1.0)) return ST_NOT_SECOND_ORDER;
  theta[0] = (x[2] + x[3]) / (1.0 + a1 + a2);
  theta[1] = -s->dt / log(z2), theta[2] = -s->dt / log(z1); /* z1 >= z2: z1 the slow pole */
  return ST_OK;
}

/* For time constants (T1, T2): the exactly discretised responses g_u (K = 1, from rest, to
 * u - u[0]), g_j and g_r (free responses to a unit jacket and reactor state), the linear least
 * squares for (y0, K, xj0, xr0), and the residuals into r. The outputs are y[d..n-1], driven by
 * u[0..n-1-d]: the first d outputs answer inputs from before the samples, unknown, and the free
 * states start at sample d. Returns the sum of squares over n - d samples, or -1 when the
 * linear part is singular. */
static double project(const pe_state *s, const double *u, const double *y, long n, double T1,
                      double T2, double *lin, double *r) {
  double a1 = exp(-s->dt / T1), a2 = exp(-s->dt / T2), p21, g2;
  if (fabs(T1 - T2) > 1e-9 * (T1 + T2)) {
    p21 = (a1 - a2) * T1 / (T1 - T2);
    g2 = 1.0 - (T1 * a1 - T2 * a2) / (T1 - T2);
  } else { /* the confluent limit */
    p21 = s->dt / T2 * a2;
    g2 = 1.0 - a2 - s->dt / T2 * a2;
  }
  double *gu = s->w, *gj = s->w + s->cap, *gr = s->w + 2 * s->cap;
  double xu[2] = {0, 0}, xj[2] = {1, 0}, xr[2] = {0, 1};
  double M[16] = {0}, b[4] = {0};
  const long m = n - s->d;
  y += s->d;
  for (long k = 0; k < m; k++) {
    gu[k] = xu[1], gj[k] = xj[1], gr[k] = xr[1];
    const double basis[4] = {1.0, gu[k], gj[k], gr[k]};
    for (int i = 0; i < 4; i++) {
      b[i] += basis[i] * y[k];
      for (int j = 0; j < 4; j++) M[i * 4 + j] += basis[i] * basis[j];
    }
    double v = u[k] - u[0];
    double *xs[3] = {xu, xj, xr};
    for (int c = 0; c < 3; c++) {
      double j0 = xs[c][0], r0 = xs[c][1], in = c == 0 ? v : 0.0;
      xs[c][0] = a1 * j0 + (1.0 - a1) * in;
      xs[c][1] = p21 * j0 + a2 * r0 + g2 * in;
    }
  }
  double L[16];
  if (fdi_cholesky_solve(M, b, lin, 4, L) != 0) return -1.0;
  double sse = 0.0;
  for (long k = 0; k < m; k++) {
    r[k] = y[k] - lin[0] - lin[1] * gu[k] - lin[2] * gj[k] - lin[3] * gr[k];
    sse += r[k] * r[k];
  }
  return sse;
}

/* The physical structure's counterpart of project(): three lags in cascade, the known one first,
 * then Ta and Tb, exactly discretised through the matrix exponential of the augmented system
 * (no confluent special case needed), the output the last lag's state. The linear part is
 * (y0, K, x1(0), x2(0), x3(0)); the free responses are the rows e3' Phi^k. */
static double project3(const pe_state *s, const double *u, const double *y, long n, double Ta,
                       double Tb, double *lin, double *r) {
  const double T[3] = {s->known, Ta, Tb};
  double M[16] = {0}, E[16];
  for (int i = 0; i < 3; i++) {
    M[i * 4 + i] = -s->dt / T[i];
    if (i > 0) M[i * 4 + i - 1] = s->dt / T[i];
  }
  M[3] = s->dt / T[0];
  if (fdi_expm(M, E, 4) != 0) return -1.0;
  double *gu = s->w, *f0 = s->w + s->cap, *f1 = s->w + 2 * s->cap, *f2 = s->w + 3 * s->cap;
  double x[3] = {0, 0, 0}, h[3] = {0, 0, 1}, N[25] = {0}, b[5] = {0};
  const long m = n - s->d;
  y += s->d;
  for (long k = 0; k < m; k++) {
    gu[k] = x[2], f0[k] = h[0], f1[k] = h[1], f2[k] = h[2];
    const double basis[5] = {1.0, gu[k], f0[k], f1[k], f2[k]};
    for (int i = 0; i < 5; i++) {
      b[i] += basis[i] * y[k];
      for (int j = 0; j < 5; j++) N[i * 5 + j] += basis[i] * basis[j];
    }
    double v = u[k] - u[0], xn[3], hn[3];
    for (int i = 0; i < 3; i++) {
      xn[i] = E[i * 4 + 3] * v, hn[i] = 0.0;
      for (int j = 0; j < 3; j++) xn[i] += E[i * 4 + j] * x[j], hn[i] += h[j] * E[j * 4 + i];
    }
    memcpy(x, xn, sizeof x);
    memcpy(h, hn, sizeof h);
  }
  double L[25];
  if (fdi_cholesky_solve(N, b, lin, 5, L) != 0) return -1.0;
  double sse = 0.0;
  for (long k = 0; k < m; k++) {
    r[k] = y[k] - lin[0] - lin[1] * gu[k] - lin[2] * f0[k] - lin[3] * f1[k] - lin[4] * f2[k];
    sse += r[k] * r[k];
  }
  return sse;
}

typedef double (*project_fn)(const pe_state *, const double *, const double *, long, double, double,
                             double *, double *);

/* Levenberg-Marquardt on q = (ln Ta, ln Tb), the linear part (at most 5) by `proj`; q and lin
 * are the minimum found. Returns ST_OK, or ST_SINGULAR when the linear part is. */
static int levenberg(pe_state *s, project_fn proj, const double *u, const double *y, long n,
                     double *q, double *lin) {
  double *r0 = s->w + 4 * s->cap, *r1 = s->w + 5 * s->cap, *r2 = s->w + 6 * s->cap;
  double *rt = s->w + 7 * s->cap;
  double sse = proj(s, u, y, n, exp(q[0]), exp(q[1]), lin, r0);
  if (sse < 0.0) return ST_SINGULAR;
  double mu = 1e-3;
  const double h = 1e-6;
  for (int it = 0; it < s->iters; it++) {
    double tmp[5] = {0};
    if (proj(s, u, y, n, exp(q[0] + h), exp(q[1]), tmp, r1) < 0.0 ||
        proj(s, u, y, n, exp(q[0]), exp(q[1] + h), tmp, r2) < 0.0)
      return ST_SINGULAR;
    double JJ[3] = {0, 0, 0}, Jr[2] = {0, 0}; /* J = -(dr/dq) */
    for (long k = 0; k < n - s->d; k++) {
      double j0 = -(r1[k] - r0[k]) / h, j1 = -(r2[k] - r0[k]) / h;
      JJ[0] += j0 * j0, JJ[1] += j0 * j1, JJ[2] += j1 * j1;
      Jr[0] += j0 * r0[k], Jr[1] += j1 * r0[k];
    }
    int improved = 0;
    while (!improved && mu < 1e12) {
      double a = JJ[0] * (1.0 + mu), c = JJ[2] * (1.0 + mu), bb = JJ[1];
      double det = a * c - bb * bb;
      if (!(fabs(det) > 0.0)) {
        mu *= 10.0;
        continue;
      }
      double dq0 = (c * Jr[0] - bb * Jr[1]) / det, dq1 = (a * Jr[1] - bb * Jr[0]) / det;
      double t0 = q[0] + dq0, t1 = q[1] + dq1, lt[5] = {0};
      double st =
          fabs(dq0) < 5.0 && fabs(dq1) < 5.0 ? proj(s, u, y, n, exp(t0), exp(t1), lt, rt) : -1.0;
      if (st >= 0.0 && st < sse) {
        q[0] = t0, q[1] = t1, sse = st;
        memcpy(lin, lt, sizeof lt);
        memcpy(r0, rt, (size_t)(n - s->d) * sizeof *r0);
        mu = fmax(mu * 0.3, 1e-9);
        improved = 1;
        if (fabs(dq0) < 1e-9 && fabs(dq1) < 1e-9) it = s->iters; /* converged */
      } else {
        mu *= 10.0;
      }
    }
    if (!improved) break; /* no step lowers the error: a minimum */
  }
  return ST_OK;
}

/* output_error: Levenberg-Marquardt on (ln T1, ln T2), the rest by projection. */
static int fit_oe(pe_state *s, const double *u, const double *y, long n, double *theta) {
  if (n < s->min_samples) return ST_SINGULAR;
  const double *start = s->have_last ? s->last : s->guess;
  double q[2] = {log(start[1]), log(start[2])}, lin[5];
  int st = levenberg(s, project, u, y, n, q, lin);
  if (st != ST_OK) return st;
  double T1 = exp(q[0]), T2 = exp(q[1]);
  if (!(isfinite(T1) && isfinite(T2) && isfinite(lin[1]))) return ST_NOT_SECOND_ORDER;
  theta[0] = lin[1];
  theta[1] = fmin(T1, T2), theta[2] = fmax(T1, T2);
  s->last[0] = lin[1], s->last[1] = T1, s->last[2] = T2, s->have_last = 1;
  return ST_OK;
}

/* The physical fit, started where the second-order estimate theta puts it: the slow lag the
 * same, the fast one what is left of theta's fast lag beside the known one. */
static int fit_physical(pe_state *s, const double *u, const double *y, long n, const double *theta,
                        double *phys) {
  double q[2] = {log(theta[2]), log(fmax(theta[1] - s->known, 0.5 * s->dt))}, lin[5];
  if (levenberg(s, project3, u, y, n, q, lin) != ST_OK) return 0;
  double Ta = exp(q[0]), Tb = exp(q[1]);
  if (!(isfinite(Ta) && isfinite(Tb) && isfinite(lin[1]))) return 0;
  phys[0] = lin[1], phys[1] = fmax(Ta, Tb), phys[2] = fmin(Ta, Tb);
  return 1;
}

/* ---- Theta_0, the distance, the outputs ----------------------------------------------------- */

static void judge(pe_state *s, const double *theta) {
  memcpy(s->theta, theta, sizeof s->theta);
  s->estimates++;
  if (!s->have_ref) {
    for (int i = 0; i < 3; i++) {
      s->sum[i] += theta[i];
      for (int j = 0; j < 3; j++) s->sum2[i * 3 + j] += theta[i] * theta[j];
    }
    s->status = ST_LEARNING;
    if (++s->learnt < s->learn) return;
    double n = s->learn, S[9];
    for (int i = 0; i < 3; i++) s->theta0[i] = s->sum[i] / n;
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        S[i * 3 + j] = (s->sum2[i * 3 + j] - n * s->theta0[i] * s->theta0[j]) / (n - 1.0);
    for (int i = 0; i < 3; i++) s->sd[i] = sqrt(fmax(S[i * 4], 0.0));
    int ok = s->metric == D_MAHALANOBIS ? inverse3(S, s->Sinv)
                                        : s->sd[0] > 0 && s->sd[1] > 0 && s->sd[2] > 0;
    s->learnt = 0;
    memset(s->sum, 0, sizeof s->sum);
    memset(s->sum2, 0, sizeof s->sum2);
    if (!ok) { /* learn again from the next estimates */
      s->status = ST_SPREAD;
      return;
    }
    if (s->metric == D_WEIGHTED) {
      memset(s->Sinv, 0, sizeof s->Sinv);
      for (int i = 0; i < 3; i++) s->Sinv[i * 4] = 1.0 / (s->sd[i] * s->sd[i]);
    }
    s->have_ref = 1;
  }
  double q = 0.0;
  for (int i = 0; i < 3; i++) s->dtheta[i] = theta[i] - s->theta0[i];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) q += s->dtheta[i] * s->Sinv[i * 3 + j] * s->dtheta[j];
  s->dist = sqrt(fmax(q, 0.0));
  s->symptom = s->dist > s->limit;
  s->status = ST_OK;
}

/* A physical estimate: PHYS_0 is the mean of the first `learn` (or phys0), DPHYS from it. */
static void judge_physical(pe_state *s, const double *phys) {
  memcpy(s->phys, phys, sizeof s->phys);
  s->phys_estimates++;
  if (!s->phys_have_ref) {
    for (int i = 0; i < 3; i++) s->phys_sum[i] += phys[i];
    if (++s->phys_learnt < s->learn) return;
    for (int i = 0; i < 3; i++) s->phys0[i] = s->phys_sum[i] / s->learn;
    s->phys_have_ref = 1;
  }
  for (int i = 0; i < 3; i++) s->dphys[i] = phys[i] - s->phys0[i];
}

static void publish(const pe_state *s, const fdi_io *io) {
  /* after a failed estimate the last good one stands, UNCERTAIN */
  uint8_t failed =
      s->status >= ST_NO_TRIGGER && s->status != ST_PHYS_FAILED ? FDI_UNCERTAIN : FDI_GOOD;
  uint8_t q = s->estimates > 0 ? failed : FDI_BAD;
  uint8_t qd = s->estimates > 0 && s->have_ref ? failed : FDI_BAD;
  for (int i = 0; i < 3; i++) {
    fdi_set(&io->out[0][i], s->theta[i], q);
    fdi_set(&io->out[1][i], s->dtheta[i], qd);
  }
  fdi_set(&io->out[2][0], s->dist, qd);
  fdi_set(&io->out[3][0], s->symptom, qd);
  fdi_set(&io->out[4][0], s->status, FDI_GOOD);
  fdi_set(&io->out[5][0], (double)s->estimates, FDI_GOOD);
  uint8_t pq = s->phys_estimates == 0 ? FDI_BAD : s->phys_failed ? FDI_UNCERTAIN : FDI_GOOD;
  uint8_t pdq = s->phys_have_ref && s->phys_estimates > 0 ? pq : FDI_BAD;
  for (int i = 0; i < 3; i++) {
    fdi_set(&io->out[6][i], s->phys[i], pq);
    fdi_set(&io->out[7][i], s->dphys[i], pdq);
  }
}

/* Fits n samples u, y and judges the estimate. */
static void fit(pe_state *s, const double *u, const double *y, long n) {
  double theta[3];
  int st = s->method == M_ARX ? fit_arx(s, u, y, n, theta) : fit_oe(s, u, y, n, theta);
  if (st == ST_OK)
    judge(s, theta);
  else
    s->status = st;
  if (s->known > 0.0 && st == ST_OK) {
    double phys[3];
    s->phys_failed = !fit_physical(s, u, y, n, theta, phys);
    if (!s->phys_failed)
      judge_physical(s, phys);
    else if (s->status <= ST_LEARNING)
      s->status = ST_PHYS_FAILED;
  }
}

static void pe_step(void *state, const fdi_io *io) {
  pe_state *s = state;
  const fdi_signal *u = &io->in[0][0], *y = &io->in[1][0];
  int wired = io->in_connected[2];
  int high = wired && fdi_usable(&io->in[2][0]) && io->in[2][0].v >= 0.5;
  int collect = s->mode == MODE_BATCH ? high : !wired || high;
  if (s->mode == MODE_BATCH && !wired) {
    s->status = ST_NO_TRIGGER;
    publish(s, io);
    return;
  }
  if (!fdi_usable(u) || !fdi_usable(y)) {
    s->pushed = 0; /* a gap: the samples before it are dropped */
  } else if (collect) {
    if (s->mode == MODE_MOVING || s->pushed < s->cap) {
      long at = s->pushed % s->cap;
      s->su[at] = u->v, s->sy[at] = y->v;
    } else {
      s->truncated = 1;
    }
    s->pushed++;
  }
  if (s->mode == MODE_BATCH) {
    if (s->was_high && !high) { /* the batch ended */
      long n = s->pushed < s->cap ? s->pushed : s->cap;
      fit(s, s->su, s->sy, n);
      if (s->truncated && s->status <= ST_LEARNING) s->status = ST_TRUNCATED;
      s->pushed = 0, s->truncated = 0;
    }
    s->was_high = high;
  } else if (collect && ++s->since >= s->every && s->pushed >= s->min_samples) {
    /* the window, oldest first, into the work arrays */
    long n = s->pushed < s->cap ? s->pushed : s->cap, first = s->pushed - n;
    double *uu = s->w + 8 * s->cap, *yy = s->w + 9 * s->cap;
    for (long k = 0; k < n; k++) {
      long at = (first + k) % s->cap;
      uu[k] = s->su[at], yy[k] = s->sy[at];
    }
    fit(s, uu, yy, n);
    s->since = 0;
  }
  publish(s, io);
}

const fdi_block_type fdi_type_param_estimate = {
    .name = "param_estimate",
    .summary = "K, T1, T2 of a second-order lag per batch or moving window, and their distance "
               "from nominal (seed 003)",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(pe_state),
    .extra_size = pe_extra,
    .init = pe_init,
    .step = pe_step,
    .reset = pe_reset,
};
