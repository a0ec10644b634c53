/*
 * threshold - residual evaluation: turns residuals R into symptoms, per channel i.
 *
 *   fixed        symptom candidate when |R| > t,                 RN = R / t
 *   statistical  candidate when |R - mu| > delta sigma,          RN = (R - mu) / (3 sigma)
 *                mu, sigma learned over `learn` fault-free samples (Welford), then frozen;
 *                a rising LEARN input learns them again; learn = 0 takes the given mu, sigma
 *   cusum        two-sided CUSUM of z = (R - mu) / sigma:
 *                  S+ = max(0, S+ + z - k),  S- = max(0, S- - z - k),  candidate when
 *                  max(S+, S-) > h,  RN = max(S+, S-) / h; each sum capped at 2 h
 *                h from the target in-control average run length arl0 (Siegmund's
 *                approximation) unless given; k is half the shift to detect, in sigmas
 *
 * Bounds may be asymmetric (a residual that may swing further one way than the other in normal
 * operation): t_low, delta_low and cusum_h_low bound the negative side (R < 0, R - mu < 0, S-);
 * left at 0 they take t, delta and the CUSUM h. RN is then R / t_low on the negative side, so
 * |RN| > 1 still means beyond the bound.
 *
 * A symptom is raised after n_on consecutive candidate samples and cleared after n_off
 * consecutive samples back inside clear_ratio times the bound (hysteresis); CUSUM sums restart
 * at zero when a symptom clears. T_DETECT holds the time the symptom was last raised (-1 before).
 * A BAD or non-finite R element raises no symptom and advances no counter: its SYMPTOM and RN
 * keep their values and are marked BAD; with uncertain = "hold" an UNCERTAIN one is treated
 * the same way (marked UNCERTAIN), so a residual whose filter is still filling raises nothing.
 * While learning, SYMPTOM is 0 and marked UNCERTAIN.
 *
 * track > 0 (seed 003 section 3.1: under model error only a residual's dynamic evolution is
 * trustworthy, its mean drifts): every method judges R - CENTRE, CENTRE the exponential mean of
 * R with time constant `track`. A step (an offset) stands out at its onset and is then taken into
 * the centre (the symptom clears: latch it with an alarm); a change slower than `track` is
 * followed, and not seen. (Freezing the centre while a symptom is raised was tried and dropped:
 * under a drifting mean it locked the symptom on for good.)
 */
#include "builtin.h"
#include "threshold.h"

enum {
  P_WIDTH,
  P_METHOD,
  P_T,
  P_DELTA,
  P_LEARN,
  P_MU,
  P_SIGMA,
  P_N_ON,
  P_N_OFF,
  P_CLEAR,
  P_K,
  P_H,
  P_ARL0,
  P_UNCERTAIN,
  P_TRACK,
  P_T_LOW,
  P_DELTA_LOW,
  P_H_LOW
};
static const char *const uncertain_modes[] = {"evaluate", "hold", 0};

#define CUSUM_CAP 2.0
/* track > 0: a sample joins the centre at most CENTRE_CAP bounds from it, so that a finite
 * glitch (3 s of 1e308) moves the centre by at most CENTRE_CAP bounds x alpha a scan instead of
 * staying in it for hundreds of `track`s; a genuine offset is still taken in, if more slowly. */
#define CENTRE_CAP 3.0

static const char *const methods[] = {"fixed", "statistical", "cusum", 0};
enum { M_FIXED, M_STAT, M_CUSUM };
static const double zero[] = {0.0}, one[] = {1.0};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_WIDTH, "width", 1, "number of residual channels", .limits = FDI_HAS_MIN,
                  .min = 1),
    FDI_ENUM_PARAM(P_METHOD, "method", "statistical", methods, "fixed, statistical or cusum"),
    FDI_ONE_OR_N_PARAM(P_T, "t", one, FDI_HAS_MIN | FDI_MIN_OPEN, 0.0, 0, NULL,
                       "fixed threshold: one value, or one per channel"),
    FDI_REAL_PARAM(P_DELTA, "delta", 3.0, "statistical bound, in standard deviations",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
    FDI_INT_PARAM(P_LEARN, "learn", 100,
                  "fault-free samples to learn mu and sigma from (0: use the given ones)",
                  .limits = FDI_HAS_MIN, .min = 0),
    FDI_ONE_OR_N_PARAM(P_MU, "mu", zero, 0, 0, 0, NULL,
                       "nominal mean when learn = 0: one value, or one per channel"),
    FDI_ONE_OR_N_PARAM(P_SIGMA, "sigma", one, FDI_HAS_MIN | FDI_MIN_OPEN, 0.0, 0, NULL,
                       "nominal standard deviation when learn = 0"),
    FDI_INT_PARAM(P_N_ON, "n_on", 1, "consecutive samples beyond the bound to raise a symptom",
                  .limits = FDI_HAS_MIN, .min = 1),
    FDI_INT_PARAM(P_N_OFF, "n_off", 1, "consecutive samples inside to clear it",
                  .limits = FDI_HAS_MIN, .min = 1),
    FDI_REAL_PARAM(P_CLEAR, "clear_ratio", 1.0,
                   "a symptom clears inside this fraction of the bound",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX | FDI_MIN_OPEN, .min = 0.0, .max = 1.0),
    FDI_REAL_PARAM(P_K, "cusum_k", 0.25, "CUSUM allowance, in sigmas (half the shift to detect)",
                   .limits = FDI_HAS_MIN, .min = 0.0),
    FDI_REAL_PARAM(P_H, "cusum_h", 0.0, "CUSUM decision interval in sigmas (0: from arl0)",
                   .limits = FDI_HAS_MIN, .min = 0.0),
    FDI_REAL_PARAM(P_ARL0, "arl0", 1000.0, "CUSUM target mean samples between false alarms",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 1.0),
    FDI_ENUM_PARAM(P_UNCERTAIN, "uncertain", "evaluate", uncertain_modes,
                   "an UNCERTAIN residual: evaluate it, or hold (no counter moves, as for BAD; "
                   "e.g. a filter still filling)"),
    FDI_REAL_PARAM(
        P_TRACK, "track", 0.0,
        "> 0: judge R - CENTRE, CENTRE an exponential mean of R with this time constant (for "
        "residuals whose mean drifts with model error; a step is seen at its onset only; 0: off)",
        .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_ONE_OR_N_PARAM(P_T_LOW, "t_low", zero, FDI_HAS_MIN, 0.0, 0, NULL,
                       "fixed: the bound below zero, R < -t_low (0: t; one or per channel)"),
    FDI_REAL_PARAM(P_DELTA_LOW, "delta_low", 0.0,
                   "statistical: the bound below mu, in sigmas (0: delta)", .limits = FDI_HAS_MIN,
                   .min = 0.0),
    FDI_REAL_PARAM(P_H_LOW, "cusum_h_low", 0.0,
                   "cusum: decision interval of the downward sum S- (0: as S+)",
                   .limits = FDI_HAS_MIN, .min = 0.0),
};

static const fdi_port_desc inputs[] = {
    {.name = "R", .width_param = "width", .description = "residuals"},
    {.name = "LEARN", .optional = 1, .description = "rising edge: learn mu and sigma again"},
};
static const fdi_port_desc outputs[] = {
    {.name = "SYMPTOM", .width_param = "width", .description = "1 while a symptom is raised"},
    {.name = "RN",
     .width_param = "width",
     .description = "normalised residual (|RN| > 1 beyond the bound for fixed and cusum)"},
    {.name = "T_DETECT",
     .width_param = "width",
     .unit = "s",
     .description = "time the symptom was raised, -1 before"},
    {.name = "LEARNING", .description = "1 while mu and sigma are being learned"},
    {.name = "CENTRE",
     .width_param = "width",
     .description = "track > 0: the tracked mean R is judged against (0 otherwise)"},
};

typedef struct {
  double mu, sigma, t;  /* bound parameters */
  double t_low;         /* fixed: the bound below zero */
  double mean, m2;      /* Welford accumulators while learning */
  long count;           /* samples learned */
  double sp, sn;        /* CUSUM sums */
  int on, off, symptom; /* consecutive counters and state */
  double centre;        /* track > 0: the exponential mean of R */
  int tracking;         /* centre initialised */
} channel;

typedef struct {
  int n, method, learn, n_on, n_off, hold_uncertain;
  double delta, clear, k, h;
  double delta_low, h_low; /* the negative side's bounds */
  double alpha;            /* track > 0: the exponential mean's weight per scan */
  int learning;
  double last_learn;
  const fdi_param_value *p; /* for reset */
  channel *ch;
} threshold_state;

static size_t threshold_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  return (size_t)p[P_WIDTH].integer * sizeof(channel);
}

/* Siegmund's approximation of the one-sided CUSUM average run length for a mean shift d,
 * allowance k and decision interval h, all in sigmas. */
static double arl_one_sided(double d, double k, double h) {
  double D = d - k, b = h + 1.166;
  if (fabs(D) < 1e-9) return b * b;
  return (exp(-2.0 * D * b) + 2.0 * D * b - 1.0) / (2.0 * D * D);
}

/* Two-sided: the two one-sided schemes race, 1/ARL = 1/ARL+ + 1/ARL-. */
double fdi_cusum_arl(double d, double k, double h) {
  return 1.0 / (1.0 / arl_one_sided(d, k, h) + 1.0 / arl_one_sided(-d, k, h));
}

/* The h whose in-control ARL is arl0, by bisection (the ARL grows with h). */
static double cusum_h_for(double arl0, double k) {
  double lo = 0.0, hi = 1.0;
  while (fdi_cusum_arl(0.0, k, hi) < arl0 && hi < 1e3) hi *= 2.0;
  for (int i = 0; i < 100; i++) {
    double mid = 0.5 * (lo + hi);
    if (fdi_cusum_arl(0.0, k, mid) < arl0)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

static void start(threshold_state *s) {
  const fdi_param_value *p = s->p;
  for (int i = 0; i < s->n; i++) {
    channel *c = &s->ch[i];
    *c = (channel){.mu = fdi_param_elem(&p[P_MU], i),
                   .sigma = fdi_param_elem(&p[P_SIGMA], i),
                   .t = fdi_param_elem(&p[P_T], i),
                   .t_low = fdi_param_elem(&p[P_T_LOW], i)};
    if (c->t_low == 0.0) c->t_low = c->t;
  }
  s->learning = s->method != M_FIXED && s->learn > 0;
  s->last_learn = 0.0;
}

static fdi_status threshold_init(void *state, fdi_init_ctx *ctx) {
  threshold_state *s = state;
  const fdi_param_value *p = ctx->params;
  *s = (threshold_state){.n = (int)p[P_WIDTH].integer,
                         .method = (int)p[P_METHOD].integer,
                         .learn = (int)p[P_LEARN].integer,
                         .n_on = (int)p[P_N_ON].integer,
                         .n_off = (int)p[P_N_OFF].integer,
                         .hold_uncertain = p[P_UNCERTAIN].integer == 1,
                         .delta = p[P_DELTA].real,
                         .clear = p[P_CLEAR].real,
                         .k = p[P_K].real,
                         .p = p,
                         .ch = ctx->extra};
  const int arrays[] = {P_T, P_MU, P_SIGMA, P_T_LOW};
  for (int a = 0; a < 4; a++) {
    fdi_status st = fdi_param_one_or_n(ctx, arrays[a], s->n);
    if (st != FDI_OK) return st;
  }
  s->h = p[P_H].real > 0.0 ? p[P_H].real : cusum_h_for(p[P_ARL0].real, s->k);
  s->h_low = p[P_H_LOW].real > 0.0 ? p[P_H_LOW].real : s->h;
  s->delta_low = p[P_DELTA_LOW].real > 0.0 ? p[P_DELTA_LOW].real : s->delta;
  s->alpha = p[P_TRACK].real > 0.0 ? ctx->dt / (p[P_TRACK].real + ctx->dt) : 0.0;
  start(s);
  for (int i = 0; i < s->n; i++) {
    ctx->out[0][i] = (fdi_signal){.v = 0.0, .q = FDI_UNCERTAIN};
    ctx->out[2][i] = (fdi_signal){.v = -1.0, .q = FDI_GOOD};
  }
  return FDI_OK;
}

static void threshold_reset(void *state) { start(state); }

/* Learns one sample; returns 1 when every channel has its window. */
static int learn_sample(threshold_state *s, const fdi_signal *r) {
  int done = 1;
  for (int i = 0; i < s->n; i++) {
    channel *c = &s->ch[i];
    if (c->count < s->learn && fdi_usable(&r[i])) {
      c->count++;
      double d = r[i].v - c->mean;
      c->mean += d / (double)c->count;
      c->m2 += d * (r[i].v - c->mean);
    }
    done &= c->count >= s->learn;
  }
  if (!done) return 0;
  for (int i = 0; i < s->n; i++) {
    channel *c = &s->ch[i];
    c->mu = c->mean;
    c->sigma = c->count > 1 ? sqrt(c->m2 / (double)(c->count - 1)) : 0.0;
    if (!(c->sigma > 0.0)) c->sigma = 1e-300; /* a constant residual: any change is a symptom */
  }
  return 1;
}

static void threshold_step(void *state, const fdi_io *io) {
  threshold_state *s = state;
  const fdi_signal *r = io->in[0];
  fdi_signal *sym = io->out[0], *rn = io->out[1], *td = io->out[2];
  if (io->in_connected[1] && fdi_usable(&io->in[1][0])) {
    double l = io->in[1][0].v;
    if (l > 0.5 && s->last_learn <= 0.5 && s->method != M_FIXED && s->learn > 0) {
      for (int i = 0; i < s->n; i++) s->ch[i] = (channel){.t = s->ch[i].t, .t_low = s->ch[i].t_low};
      s->learning = 1;
    }
    s->last_learn = l;
  }
  if (s->learning) {
    s->learning = !learn_sample(s, r);
    io->out[3][0] = (fdi_signal){.v = s->learning, .q = FDI_GOOD};
    for (int i = 0; i < s->n; i++) {
      sym[i] = (fdi_signal){.v = 0.0, .q = FDI_UNCERTAIN};
      rn[i].q = FDI_UNCERTAIN;
    }
    if (s->learning) return;
  }
  io->out[3][0] = (fdi_signal){.v = 0.0, .q = FDI_GOOD};
  for (int i = 0; i < s->n; i++) {
    channel *c = &s->ch[i];
    if (!fdi_usable(&r[i])) {
      sym[i].q = rn[i].q = FDI_BAD;
      continue;
    }
    if (s->hold_uncertain && r[i].q == FDI_UNCERTAIN) {
      sym[i].q = rn[i].q = FDI_UNCERTAIN;
      continue;
    }
    double v = r[i].v, level, norm; /* level: |statistic| / bound */
    if (s->alpha > 0.0) {           /* judged against the mean so far; the sample joins it below */
      if (!c->tracking) c->centre = v, c->tracking = 1;
      v -= c->centre;
    }
    switch (s->method) {
    case M_FIXED:
      norm = v / (v < 0.0 ? c->t_low : c->t);
      level = fabs(norm);
      break;
    case M_STAT:
      norm = (v - c->mu) / (3.0 * c->sigma);
      level = fabs(v - c->mu) / ((v < c->mu ? s->delta_low : s->delta) * c->sigma);
      break;
    default: {
      /* Each sum is capped at CUSUM_CAP h: past h it has raised the symptom already, and the
       * cap bounds the time to clear once the residual is back ((CUSUM_CAP - clear) h / k
       * samples) however long or wild the excursion was (one 1e308 sample otherwise kept it
       * raised for ever). */
      double z = (v - c->mu) / c->sigma, cap = CUSUM_CAP * s->h, cap_low = CUSUM_CAP * s->h_low;
      c->sp = fmin(cap, fmax(0.0, c->sp + fmin(z, cap) - s->k));
      c->sn = fmin(cap_low, fmax(0.0, c->sn - fmax(z, -cap_low) - s->k));
      level = norm = fmax(c->sp / s->h, c->sn / s->h_low);
    }
    }
    if (!c->symptom) {
      c->on = level > 1.0 ? c->on + 1 : 0;
      if (c->on >= s->n_on) {
        c->symptom = 1;
        c->off = 0;
        td[i] = (fdi_signal){.v = io->t, .q = FDI_GOOD};
      }
    } else {
      c->off = level <= s->clear ? c->off + 1 : 0;
      if (c->off >= s->n_off) {
        c->symptom = 0;
        c->on = 0;
        c->sp = c->sn = 0.0;
      }
    }
    sym[i] = (fdi_signal){.v = c->symptom, .q = r[i].q};
    fdi_set(&rn[i], norm, r[i].q);
    if (s->alpha > 0.0) {
      double bound = s->method == M_FIXED  ? fmax(fabs(c->t), fabs(c->t_low))
                     : s->method == M_STAT ? fmax(s->delta, s->delta_low) * c->sigma
                                           : fmax(s->h, s->h_low) * c->sigma,
             cap = CENTRE_CAP * bound, step = r[i].v - c->centre;
      c->centre += s->alpha * (cap > 0.0 ? fmin(fmax(step, -cap), cap) : step);
    }
    fdi_set(&io->out[4][i], c->centre, r[i].q);
  }
}

const fdi_block_type fdi_type_threshold = {
    .name = "threshold",
    .summary = "Residual evaluation: fixed, statistical (mu +/- delta sigma) or CUSUM, with "
               "consecutive-sample and hysteresis rules",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(threshold_state),
    .extra_size = threshold_extra,
    .init = threshold_init,
    .step = threshold_step,
    .reset = threshold_reset,
};
