/*
 * glr - a generalised likelihood-ratio test for incipient faults: a change that grows from an
 * unknown onset at an unknown rate along a known direction of whitened residuals (Willsky and
 * Jones 1976; Basseville and Nikiforov 1993, section 7.2). The test the detectability bound of
 * docs/results-diesel.md assumes, less what a running test cannot know: the onset and the rate.
 *
 * Model, on samples z(n) (the mean of `decimate` scans of R): the fault-free residuals are a
 * Gaussian vector autoregression with the regressors as exogenous inputs (B = `phi_gain`, the
 * share of the residuals a model error ties to them; 0 by default)
 *   z(n) - mu = sum_{j=1..p} A_j (z(n-j) - mu) + B phi(n) + w(n),   w ~ N(0, S),
 * and fault f from onset k adds  v_f theta (n - k) phi_f(n)  (v_f column f of `directions`,
 * phi_f the input PHI[f], 1 when unwired: a ramp in the mean; a regressor such as the model's
 * estimate turns it into a relative change). Whitening,
 *   e(n) = L^-1 (z - mu - sum A_j (z(n-j) - mu) - B phi(n)),   S = L L',
 * maps the signature to theta ((n - k) alpha(n) + gamma(n)) with
 *   alpha = L^-1 (v phi(n) - sum_j A_j v phi(n-j)),   gamma = L^-1 sum_j j A_j v phi(n-j),
 * neither of which depends on k once n - k >= p (a younger candidate sees only the lags since
 * its onset), so each candidate onset keeps two sums,
 *   b = sum (u alpha + gamma)' e,   M = sum |u alpha + gamma|^2,   u = n - k,
 * and G_f = max over candidates of b^2 / M = 2 ln of the likelihood ratio maximised over theta
 * (chi-square with one degree of freedom for one candidate without a fault). The candidates are
 * `spacing` s apart over the last `window` s; the cost per sample of the test is about
 * faults x (p width + window / spacing). Residuals whose innovations have heavier tails than
 * Gaussian (a model's error bursts at some operating points) can be given `clip`: each whitened
 * innovation is limited to +/- clip (Huber's bounded-influence score).
 *
 * Decision: DETECT when some G_f >= h_f, cleared once every G_f < clear_ratio h_f; FAULT the
 * hypothesis with the largest G_f / h_f once DETECT has held `confirm` s (-3 until then, as in
 * the signature block), 0 when nothing is detected. An innovation beyond `outlier` in any whitened
 * channel is a glitch or an abrupt fault, not an incipient one: that sample enters neither the sums
 * nor the autoregression's past (the prediction stands in for it), the outputs turn UNCERTAIN and
 * OUTLIERS counts the run of them, so one wild sample cannot hold a symptom for a window (a
 * threshold block on the same residuals catches abrupt faults). A BAD or non-finite residual
 * or regressor is left out of its sample; a sample with none restarts the whitening (its p
 * samples of past), the outputs marked BAD meanwhile.
 */
#include <math.h>
#include <string.h>

#include "builtin.h"
#include "linalg.h"

#define GLR_MAX_WIDTH      8
#define GLR_MAX_FAULTS     8
#define GLR_MAX_ORDER      64
#define GLR_MAX_CANDIDATES 65536

enum {
  P_WIDTH,
  P_FAULTS,
  P_ORDER,
  P_AR,
  P_NOISE,
  P_MU,
  P_DIRECTIONS,
  P_DECIMATE,
  P_WINDOW,
  P_SPACING,
  P_H,
  P_CLEAR,
  P_CONFIRM,
  P_OUTLIER,
  P_SETTLE,
  P_PHI_GAIN,
  P_CLIP
};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_WIDTH, "width", 1, "residual channels", .limits = FDI_HAS_MIN | FDI_HAS_MAX,
                  .min = 1, .max = GLR_MAX_WIDTH),
    FDI_INT_PARAM(P_FAULTS, "faults", 1, "fault hypotheses (columns of directions); sizes G",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = GLR_MAX_FAULTS),
    FDI_INT_PARAM(P_ORDER, "order", 0, "order p of the noise autoregression (0: white noise)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0, .max = GLR_MAX_ORDER),
    FDI_MATRIX_PARAM(P_AR, "ar", fdi_zero_default,
                     "A_1 .. A_p, each width x width row-major (A_j[i][l]: channel l, j samples "
                     "back, in channel i); [0] when order = 0"),
    [P_NOISE] = {.name = "noise",
                 .kind = FDI_PARAM_REAL_ARRAY,
                 .min_len = 1,
                 .required = 1,
                 .description = "covariance S of the autoregression's innovations: width x "
                                "width, its diagonal, or one variance"},
    FDI_ONE_OR_N_PARAM(P_MU, "mu", fdi_zero_default, 0, 0.0, 0.0, NULL,
                       "fault-free mean of each residual"),
    [P_DIRECTIONS] = {.name = "directions",
                      .kind = FDI_PARAM_REAL_ARRAY,
                      .min_len = 1,
                      .required = 1,
                      .description = "fault directions v_f, width x faults row-major (column f "
                                     "is fault f's effect on each residual)"},
    FDI_INT_PARAM(P_DECIMATE, "decimate", 1, "scans averaged into one sample of the test",
                  .limits = FDI_HAS_MIN, .min = 1),
    FDI_REAL_PARAM(P_WINDOW, "window", 0.0, "oldest onset considered, before now", .required = 1,
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_SPACING, "spacing", 0.0,
                   "time between candidate onsets (0: every sample of the test)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_ONE_OR_N_REQUIRED(P_H, "h", FDI_HAS_MIN | FDI_MIN_OPEN, 0.0, 0.0, NULL,
                          "threshold on G (2 ln of the likelihood ratio): one, or one per fault"),
    FDI_REAL_PARAM(P_SETTLE, "settle", 0.0,
                   "no candidate onset before this time (estimators settling after a start)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_CLEAR, "clear_ratio", 0.5, "DETECT clears once every G_f < clear_ratio h_f",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0.0, .max = 1.0),
    FDI_REAL_PARAM(P_CONFIRM, "confirm", 0.0,
                   "FAULT is named once DETECT has held this long (-3 until then)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_MATRIX_PARAM(P_PHI_GAIN, "phi_gain", fdi_zero_default,
                     "B, width x faults row-major: the fault-free share B PHI of the residuals "
                     "(an exogenous term of the autoregression)"),
    FDI_REAL_PARAM(P_CLIP, "clip", 0.0,
                   "whitened innovations are clipped to +/- this many sigmas (Huber; 0: off)",
                   .limits = FDI_HAS_MIN, .min = 0.0),
    FDI_REAL_PARAM(P_OUTLIER, "outlier", 10.0,
                   "a whitened innovation beyond this many sigmas is left out (a glitch)",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
};

enum { I_R, I_PHI, I_RESET };
static const fdi_port_desc inputs[] = {
    [I_R] = {.name = "R", .width_param = "width", .description = "residuals"},
    [I_PHI] = {.name = "PHI",
               .width_param = "faults",
               .optional = 1,
               .description = "regressor of each fault's signature (1 when unwired)"},
    [I_RESET] = {.name = "RESET",
                 .optional = 1,
                 .description = "rising edge: forget every candidate (after a repair)"},
};

enum { O_DETECT, O_FAULT, O_G, O_ONSET, O_SLOPE, O_OUTLIERS };
static const fdi_port_desc outputs[] = {
    [O_DETECT] = {.name = "DETECT", .description = "1 while some G_f >= h_f (hysteresis below)"},
    [O_FAULT] = {.name = "FAULT",
                 .description =
                     "hypothesis with the largest G / h (1-based) once confirmed, 0 none, "
                     "-3 detected but not yet confirmed"},
    [O_G] = {.name = "G",
             .width_param = "faults",
             .description = "per hypothesis: max over candidate onsets of 2 ln LR"},
    [O_ONSET] = {.name = "ONSET",
                 .unit = "s",
                 .description = "onset of the best candidate of the leading hypothesis"},
    [O_SLOPE] = {.name = "SLOPE",
                 .width_param = "faults",
                 .description = "per hypothesis: theta at its best candidate, per s"},
    [O_OUTLIERS] = {.name = "OUTLIERS", .description = "consecutive samples left out as glitches"},
};

typedef struct {
  int q, nf, p, decimate, stride, nc;
  double h[GLR_MAX_FAULTS], clear, confirm, outlier, clip, settle, ts; /* ts: a sample, s */
  double B[GLR_MAX_WIDTH * GLR_MAX_FAULTS];
  const double *A; /* p x q x q */
  double L[GLR_MAX_WIDTH * GLR_MAX_WIDTH];
  double mu[GLR_MAX_WIDTH];
  double v[GLR_MAX_FAULTS][GLR_MAX_WIDTH];
  /* av[(f p + j) q + i]: (A_{j+1} v_f)_i, so that alpha and gamma cost p q per fault */
  double *av;
  /* the decimation in progress */
  double acc_r[GLR_MAX_WIDTH], acc_phi[GLR_MAX_FAULTS];
  int acc_n, scan, bad_group;
  /* the past: z - mu and phi, newest first; how many samples of it are valid */
  double zh[GLR_MAX_ORDER][GLR_MAX_WIDTH], ph[GLR_MAX_ORDER + 1][GLR_MAX_FAULTS];
  int nhist;
  /* candidates: a ring of nc onsets (sample index, -1 unused), b and M per hypothesis */
  long long n, *onset;
  double *b, *M;
  int next, until_next; /* the ring's next slot; samples until the next candidate */
  /* decision */
  int detect, outliers, reset_prev;
  double g[GLR_MAX_FAULTS], slope[GLR_MAX_FAULTS], best_onset[GLR_MAX_FAULTS]; /* onset, s */
  fdi_confirmation decision;
} glr_state;

static int glr_candidates(const fdi_param_value *p, double dt, int *stride) {
  double ts = (double)p[P_DECIMATE].integer * dt;
  int s = p[P_SPACING].real > 0.0 ? (int)lround(p[P_SPACING].real / ts) : 1;
  if (s < 1) s = 1;
  if (stride) *stride = s;
  double n = ceil(p[P_WINDOW].real / (ts * s) - 1e-9);
  return n < 1.0 ? 1 : n > GLR_MAX_CANDIDATES ? GLR_MAX_CANDIDATES + 1 : (int)n;
}

static size_t glr_extra(const fdi_param_value *p, double dt) {
  int nc = glr_candidates(p, dt, NULL);
  if (nc > GLR_MAX_CANDIDATES) return 0; /* refused at init */
  return (size_t)nc * (sizeof(long long) + 2 * (size_t)p[P_FAULTS].integer * sizeof(double)) +
         (size_t)(p[P_FAULTS].integer * p[P_ORDER].integer * p[P_WIDTH].integer) * sizeof(double);
}

static void glr_reset(void *state) {
  glr_state *s = state;
  s->acc_n = s->scan = s->bad_group = 0;
  memset(s->acc_r, 0, sizeof s->acc_r);
  memset(s->acc_phi, 0, sizeof s->acc_phi);
  s->nhist = 0;
  s->n = 0;
  s->next = s->until_next = 0;
  for (int c = 0; c < s->nc; c++) s->onset[c] = -1;
  s->detect = s->outliers = s->reset_prev = 0;
  for (int f = 0; f < s->nf; f++) s->g[f] = s->slope[f] = 0.0, s->best_onset[f] = 0.0;
  s->decision = (fdi_confirmation){0};
}

static fdi_status glr_init(void *state, fdi_init_ctx *ctx) {
  glr_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->q = (int)p[P_WIDTH].integer;
  s->nf = (int)p[P_FAULTS].integer;
  s->p = (int)p[P_ORDER].integer;
  s->decimate = (int)p[P_DECIMATE].integer;
  s->ts = s->decimate * ctx->dt;
  s->settle = p[P_SETTLE].real;
  s->clear = p[P_CLEAR].real;
  s->confirm = p[P_CONFIRM].real;
  s->outlier = p[P_OUTLIER].real;
  s->clip = p[P_CLIP].real;
  s->nc = glr_candidates(p, ctx->dt, &s->stride);
  if (s->nc > GLR_MAX_CANDIDATES)
    return fdi_param_error(ctx, P_WINDOW,
                           "%g s with a candidate every %g s is more than %d candidate onsets: "
                           "widen spacing",
                           p[P_WINDOW].real, s->stride * s->ts, GLR_MAX_CANDIDATES);
  int q = s->q;
  if (s->p == 0) {
    if (!(p[P_AR].len == 1 && p[P_AR].array[0] == 0.0))
      return fdi_param_error(ctx, P_AR, "is given but order = 0");
  } else if (p[P_AR].len != s->p * q * q) {
    return fdi_param_error(ctx, P_AR,
                           "has %d elements; order x width x width = %d x %d x %d needs %d",
                           p[P_AR].len, s->p, q, q, s->p * q * q);
  }
  s->A = p[P_AR].array;
  double S[GLR_MAX_WIDTH * GLR_MAX_WIDTH];
  fdi_status st = fdi_take_covariance(ctx, P_NOISE, S, q, 1);
  if (st != FDI_OK) return st;
  if (fdi_chol(S, s->L, q) != 0) return fdi_param_error(ctx, P_NOISE, "is not positive definite");
  if ((st = fdi_param_one_or_n(ctx, P_MU, q)) != FDI_OK) return st;
  if ((st = fdi_param_one_or_n(ctx, P_H, s->nf)) != FDI_OK) return st;
  for (int f = 0; f < s->nf; f++) s->h[f] = fdi_param_elem(&p[P_H], f);
  for (int i = 0; i < q; i++) s->mu[i] = fdi_param_elem(&p[P_MU], i);
  double dir[GLR_MAX_WIDTH * GLR_MAX_FAULTS];
  if ((st = fdi_take_matrix(ctx, P_DIRECTIONS, dir, q, s->nf, 0, "width x faults")) != FDI_OK)
    return st;
  for (int f = 0; f < s->nf; f++) {
    double norm = 0.0;
    for (int i = 0; i < q; i++) {
      s->v[f][i] = dir[i * s->nf + f];
      norm += s->v[f][i] * s->v[f][i];
    }
    if (!(norm > 0.0))
      return fdi_param_error(ctx, P_DIRECTIONS, "column %d is zero: fault %d has no direction",
                             f + 1, f + 1);
  }
  if ((st = fdi_take_matrix(ctx, P_PHI_GAIN, s->B, q, s->nf, 1, "width x faults")) != FDI_OK)
    return st;
  char *extra = ctx->extra;
  s->onset = (long long *)extra;
  s->b = (double *)(extra + (size_t)s->nc * sizeof(long long));
  s->M = s->b + (size_t)s->nc * s->nf;
  s->av = s->M + (size_t)s->nc * s->nf;
  for (int f = 0; f < s->nf; f++)
    for (int j = 0; j < s->p; j++)
      for (int i = 0; i < q; i++) {
        double sum = 0.0;
        for (int l = 0; l < q; l++) sum += s->A[(j * q + i) * q + l] * s->v[f][l];
        s->av[(f * s->p + j) * q + i] = sum;
      }
  glr_reset(s);
  return FDI_OK;
}

static void glr_write(glr_state *s, const fdi_io *io, uint8_t q) {
  double onset = 0.0, lead_ratio = 0.0;
  int lead = 0;
  for (int f = 0; f < s->nf; f++) {
    io->out[O_G][f] = (fdi_signal){.v = s->g[f], .q = q};
    io->out[O_SLOPE][f] = (fdi_signal){.v = s->slope[f], .q = q};
    if (s->g[f] / s->h[f] > lead_ratio)
      lead_ratio = s->g[f] / s->h[f], lead = f + 1, onset = s->best_onset[f];
  }
  io->out[O_ONSET][0] = (fdi_signal){.v = onset, .q = q};
  io->out[O_DETECT][0] = (fdi_signal){.v = s->detect, .q = q};
  double fault = s->detect ? lead : 0.0;
  fault = fdi_confirm(&s->decision, fault, s->confirm, io->t, io->dt);
  io->out[O_FAULT][0] = (fdi_signal){.v = fault, .q = q};
  io->out[O_OUTLIERS][0] = (fdi_signal){.v = s->outliers, .q = q};
}

/* One sample of the test: z (minus mu) and phi, the decimated inputs. */
static uint8_t glr_sample(glr_state *s, const double *z, const double *phi, double t) {
  int q = s->q, p = s->p;
  s->n++;
  if (s->nhist < p) { /* priming the autoregression's past */
    memmove(s->zh[1], s->zh[0], sizeof(s->zh[0]) * (size_t)(GLR_MAX_ORDER - 1));
    memmove(s->ph[1], s->ph[0], sizeof(s->ph[0]) * (size_t)GLR_MAX_ORDER);
    memcpy(s->zh[0], z, sizeof(double) * (size_t)q);
    memcpy(s->ph[0], phi, sizeof(double) * (size_t)s->nf);
    s->nhist++;
    return FDI_UNCERTAIN;
  }
  double pred[GLR_MAX_WIDTH], e[GLR_MAX_WIDTH];
  for (int i = 0; i < q; i++) {
    double sum = 0.0;
    for (int j = 0; j < p; j++)
      for (int l = 0; l < q; l++) sum += s->A[(j * q + i) * q + l] * s->zh[j][l];
    for (int f = 0; f < s->nf; f++) sum += s->B[i * s->nf + f] * phi[f];
    pred[i] = sum;
    e[i] = z[i] - sum;
  }
  fdi_chol_forward(s->L, e, q);
  int glitch = 0;
  for (int i = 0; i < q; i++) glitch |= !(fabs(e[i]) <= s->outlier);
  if (s->clip > 0.0) /* bounded influence: a model error's burst weighs as a 'clip' sigma one */
    for (int i = 0; i < q; i++) e[i] = fmax(-s->clip, fmin(s->clip, e[i]));
  if (p > 0) {
    memmove(s->zh[1], s->zh[0], sizeof(s->zh[0]) * (size_t)(p - 1));
    memcpy(s->zh[0], glitch ? pred : z, sizeof(double) * (size_t)q);
  }
  memmove(s->ph[1], s->ph[0], sizeof(s->ph[0]) * (size_t)p);
  memcpy(s->ph[0], phi, sizeof(double) * (size_t)s->nf);
  if (glitch) {
    s->outliers++;
    return FDI_UNCERTAIN;
  }
  s->outliers = 0;
  /* a new candidate onset every `stride` samples, replacing the oldest */
  if (t >= s->settle - 1e-9 && s->until_next-- == 0) {
    s->until_next = s->stride - 1;
    int c = s->next;
    s->next = (s->next + 1) % s->nc;
    s->onset[c] = s->n;
    for (int f = 0; f < s->nf; f++) s->b[c * s->nf + f] = s->M[c * s->nf + f] = 0.0;
  }
  for (int f = 0; f < s->nf; f++) {
    /* The signature's past within the autoregression's reach, lag by lag: wa[u] = sum_{j<=u}
     * A_j v phi(n-j) and wc[u] = sum_{j<=u} j A_j v phi(n-j). A candidate u samples old sees
     * the lags j <= min(u, p) (the ramp is zero before its onset). */
    double wa[GLR_MAX_ORDER + 1][GLR_MAX_WIDTH], wc[GLR_MAX_ORDER + 1][GLR_MAX_WIDTH];
    for (int i = 0; i < q; i++) wa[0][i] = wc[0][i] = 0.0;
    for (int j = 1; j <= p; j++)
      for (int i = 0; i < q; i++) {
        /* ph[0] is phi now, ph[j] j samples back */
        double w = s->av[(f * p + j - 1) * q + i] * s->ph[j][f];
        wa[j][i] = wa[j - 1][i] + w;
        wc[j][i] = wc[j - 1][i] + j * w;
      }
    double dots[GLR_MAX_ORDER + 1][5]; /* per age u <= p: a'e, c'e, a'a, a'c, c'c */
    int ready[GLR_MAX_ORDER + 1] = {0};
    double best = 0.0, best_slope = 0.0, best_onset = 0.0;
    for (int c = 0; c < s->nc; c++) {
      if (s->onset[c] < 0) continue;
      long long age = s->n - s->onset[c];
      int k = age < p ? (int)age : p;
      if (!ready[k]) { /* alpha = L^-1 (v phi - wa[k]), gamma = L^-1 wc[k] */
        double al[GLR_MAX_WIDTH], ga[GLR_MAX_WIDTH];
        for (int i = 0; i < q; i++) al[i] = s->v[f][i] * phi[f] - wa[k][i], ga[i] = wc[k][i];
        fdi_chol_forward(s->L, al, q);
        fdi_chol_forward(s->L, ga, q);
        double *d = dots[k];
        d[0] = d[1] = d[2] = d[3] = d[4] = 0.0;
        for (int i = 0; i < q; i++) {
          d[0] += al[i] * e[i], d[1] += ga[i] * e[i];
          d[2] += al[i] * al[i], d[3] += al[i] * ga[i], d[4] += ga[i] * ga[i];
        }
        ready[k] = 1;
      }
      const double *d = dots[k];
      double u = (double)age;
      double *b = &s->b[c * s->nf + f], *M = &s->M[c * s->nf + f];
      *b += u * d[0] + d[1];
      *M += u * u * d[2] + 2.0 * u * d[3] + d[4];
      if (*M > 0.0 && *b * *b > best * *M) {
        best = *b * *b / *M;
        best_slope = *b / *M / s->ts;
        best_onset = u;
      }
    }
    s->g[f] = best;
    s->slope[f] = best_slope;
    s->best_onset[f] = t - best_onset * s->ts; /* the best candidate's onset, s */
  }
  double ratio = 0.0; /* the largest G_f / h_f */
  for (int f = 0; f < s->nf; f++) ratio = fmax(ratio, s->g[f] / s->h[f]);
  if (ratio >= 1.0)
    s->detect = 1;
  else if (ratio < s->clear)
    s->detect = 0;
  return FDI_GOOD;
}

static void glr_step(void *state, const fdi_io *io) {
  glr_state *s = state;
  const fdi_signal *R = io->in[I_R];
  if (io->in_connected[I_RESET]) {
    const fdi_signal *r = &io->in[I_RESET][0];
    int on = fdi_usable(r) && r->v != 0.0;
    if (on && !s->reset_prev) {
      glr_reset(s);
      s->reset_prev = 1;
    }
    s->reset_prev = on;
  }
  uint8_t worst = FDI_GOOD;
  int ok = fdi_all_usable(R, s->q, &worst);
  double phi[GLR_MAX_FAULTS];
  for (int f = 0; f < s->nf; f++) {
    phi[f] = 1.0;
    if (io->in_connected[I_PHI]) {
      const fdi_signal *x = &io->in[I_PHI][f];
      if (!fdi_usable(x))
        ok = 0;
      else
        phi[f] = x->v, worst = x->q > worst ? x->q : worst;
    }
  }
  if (ok && worst == FDI_GOOD) {
    for (int i = 0; i < s->q; i++) s->acc_r[i] += R[i].v - s->mu[i];
    for (int f = 0; f < s->nf; f++) s->acc_phi[f] += phi[f];
    s->acc_n++;
  } else {
    s->bad_group = 1;
  }
  if (++s->scan < s->decimate) {
    glr_write(s, io, s->bad_group ? FDI_UNCERTAIN : (uint8_t)FDI_GOOD);
    return;
  }
  uint8_t q;
  if (s->acc_n == 0) { /* no usable scan in this sample: the past restarts */
    s->nhist = 0;
    s->n++;
    q = FDI_BAD;
  } else {
    double z[GLR_MAX_WIDTH], ph[GLR_MAX_FAULTS];
    for (int i = 0; i < s->q; i++) z[i] = s->acc_r[i] / s->acc_n;
    for (int f = 0; f < s->nf; f++) ph[f] = s->acc_phi[f] / s->acc_n;
    q = glr_sample(s, z, ph, io->t);
    if (s->bad_group && q == FDI_GOOD) q = FDI_UNCERTAIN;
  }
  s->scan = s->acc_n = s->bad_group = 0;
  memset(s->acc_r, 0, sizeof s->acc_r);
  memset(s->acc_phi, 0, sizeof s->acc_phi);
  glr_write(s, io, q);
}

const fdi_block_type fdi_type_glr = {
    .name = "glr",
    .summary = "Likelihood-ratio test for a fault growing along known directions of residuals",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(glr_state),
    .extra_size = glr_extra,
    .init = glr_init,
    .step = glr_step,
    .reset = glr_reset,
};
