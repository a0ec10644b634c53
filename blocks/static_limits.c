/*
 * static_limits - learnt limit curves of one measurement against another (seed 003 section 3.1,
 * figure 5): in steady state a plant ties Y to X (a level to a pump flow, a flow to a level), so
 * a point (X, Y) outside the band of normal operation is a symptom even when X and Y are each
 * well inside their own ranges.
 *
 * Learning: `bins` equal bins over [x_min, x_max]; per bin the least-squares line of Y on X
 * and the standard deviation about it (means and co-moments by Welford's update) from the
 * settled samples, while LEARN >= 0.5 (when wired) or for the first `learn` settled samples, so
 * that the band follows the curve's slope inside a bin. At X, the lines of the two nearest bins
 * are blended linearly between the bin centres (the outer half-bins use their own line):
 *   c(X) = centre, w(X) = k max(sd, min_sigma), blended likewise
 *
 *   UPPER(X) = c(X) + w(X),   LOWER(X) = c(X) - w(X),   DEV = (Y - c(X)) / w(X)
 *   OUT = 1 when settled and |DEV| > 1
 *
 * Settled: over the last `settle_time` seconds no S input (the plant's inputs, the setpoints)
 * moved by more than `band_s`, and X by no more than `band_x` (0: X not checked), and the
 * samples are all good. Transients are neither learnt nor judged (OUT 0, quality UNCERTAIN).
 *
 * A bin with fewer than `min_count` learnt samples has no curve: X there (or outside
 * [x_min, x_max]) gives UNCERTAIN outputs and no symptom. BAD inputs: outputs BAD, settling
 * restarts. Memory: a ring of settle_time / Ts samples per watched signal (load time), and
 * for each a window maximum and minimum kept as monotonic queues (each sample enters and leaves
 * each queue once), so a scan costs the same for a settling window of 5 samples or 5000.
 */
#include <stdint.h>
#include <string.h>

#include "builtin.h"

enum { MAX_BINS = 64, MAX_S = 8 };
enum {
  P_XMIN,
  P_XMAX,
  P_BINS,
  P_K,
  P_MIN_SIGMA,
  P_MIN_COUNT,
  P_LEARN,
  P_SETTLE,
  P_BAND_S,
  P_BAND_X,
  P_WATCH
};

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_XMIN, "x_min", 0, "lower end of the X range the curves cover", .required = 1),
    FDI_REAL_PARAM(P_XMAX, "x_max", 0, "upper end of the X range", .required = 1),
    FDI_INT_PARAM(P_BINS, "bins", 10, "equal bins over [x_min, x_max]",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_BINS),
    FDI_REAL_PARAM(P_K, "k", 4.0, "half-width of the band in standard deviations of Y in the bin",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
    FDI_REAL_PARAM(P_MIN_SIGMA, "min_sigma", 1e-9, "floor on a bin's standard deviation (Y units)",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
    FDI_INT_PARAM(P_MIN_COUNT, "min_count", 10, "learnt samples a bin needs to have a curve",
                  .limits = FDI_HAS_MIN, .min = 2),
    FDI_INT_PARAM(P_LEARN, "learn", 0,
                  "settled samples learnt from the start (0: learn while LEARN is high)",
                  .limits = FDI_HAS_MIN, .min = 0),
    FDI_REAL_PARAM(P_SETTLE, "settle_time", 0.0, "how long S (and X) must have held still",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_ONE_OR_N_PARAM(P_BAND_S, "band_s", (const double[]){0.0}, FDI_HAS_MIN, 0.0, 0, NULL,
                       "largest move of each S over settle_time (one value or one per S)"),
    FDI_REAL_PARAM(P_BAND_X, "band_x", 0.0, "largest move of X over settle_time (0: X not checked)",
                   .limits = FDI_HAS_MIN, .min = 0.0),
    FDI_INT_PARAM(P_WATCH, "settle_inputs", 0,
                  "number of S inputs watched for settling (width of S)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0, .max = MAX_S),
};

static int s_width(const fdi_param_value *p) {
  return p[P_WATCH].integer > 0 ? (int)p[P_WATCH].integer : 1;
}

static const fdi_port_desc inputs[] = {
    {.name = "X", .description = "the measurement the curves are a function of"},
    {.name = "Y", .description = "the measurement judged against them"},
    {.name = "S",
     .width_of = s_width,
     .optional = 1,
     .description = "signals that must hold still for a point to count (settle_inputs wide)"},
    {.name = "LEARN", .optional = 1, .description = ">= 0.5: learn (when learn = 0)"},
};
static const fdi_port_desc outputs[] = {
    {.name = "UPPER", .description = "upper limit curve at X"},
    {.name = "LOWER", .description = "lower limit curve at X"},
    {.name = "DEV", .description = "(Y - centre) / half-width: |DEV| > 1 is outside"},
    {.name = "OUT", .description = "1 when settled and outside the band"},
    {.name = "SETTLED", .description = "1 when the settling condition holds"},
    {.name = "LEARNING", .description = "1 while learning"},
};

/* A monotonic queue of ring slots: the window's samples that may still become its maximum
 * (values decreasing from the front) or minimum (increasing); the front is the extreme. */
typedef struct {
  int head, len;
} slot_queue;

typedef struct {
  double xmin, xmax, k, min_sigma, band_x, band_s[MAX_S];
  int bins, min_count, learn, ns, n_ring;
  double *ring;  /* n_ring x (1 + ns): X then S, oldest overwritten (extra memory) */
  int32_t *slot; /* 2 (1 + ns) queues of n_ring slots: the max and min of each signal */
  slot_queue q[2 * (1 + MAX_S)];
  long filled, pos;
  long count[MAX_BINS];
  double mx[MAX_BINS], my[MAX_BINS], cxx[MAX_BINS], cxy[MAX_BINS], cyy[MAX_BINS]; /* co-moments */
  long learnt;
  int learning;
} sl_state;

static int ring_len(const fdi_param_value *p, double dt) {
  double n = dt > 0.0 ? p[P_SETTLE].real / dt : 0.0;
  return n > 1e6 ? 1000000 : (int)ceil(n - 1e-9) + 1;
}

static size_t sl_extra(const fdi_param_value *p, double dt) {
  size_t per_sample = (size_t)(1 + p[P_WATCH].integer) * (sizeof(double) + 2 * sizeof(int32_t));
  return (size_t)ring_len(p, dt) * per_sample;
}

static void empty_window(sl_state *s) {
  s->filled = 0;
  memset(s->q, 0, sizeof s->q);
}

static void sl_reset(void *state) {
  sl_state *s = state;
  empty_window(s);
  s->pos = 0;
  memset(s->count, 0, sizeof s->count);
  memset(s->mx, 0, sizeof s->mx);
  memset(s->my, 0, sizeof s->my);
  memset(s->cxx, 0, sizeof s->cxx);
  memset(s->cxy, 0, sizeof s->cxy);
  memset(s->cyy, 0, sizeof s->cyy);
  s->learnt = 0;
  s->learning = s->learn > 0;
}

static fdi_status sl_init(void *state, fdi_init_ctx *ctx) {
  sl_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->xmin = p[P_XMIN].real, s->xmax = p[P_XMAX].real;
  if (!(s->xmax > s->xmin))
    return fdi_param_error(ctx, P_XMAX, "is %g; it must exceed x_min (%g)", s->xmax, s->xmin);
  s->bins = (int)p[P_BINS].integer;
  s->k = p[P_K].real;
  s->min_sigma = p[P_MIN_SIGMA].real;
  s->min_count = (int)p[P_MIN_COUNT].integer;
  s->learn = (int)p[P_LEARN].integer;
  s->band_x = p[P_BAND_X].real;
  s->ns = (int)p[P_WATCH].integer;
  if (fdi_param_one_or_n(ctx, P_BAND_S, s->ns > 0 ? s->ns : 1) != FDI_OK) return FDI_ERR_PARAM;
  for (int i = 0; i < s->ns; i++) s->band_s[i] = fdi_param_elem(&p[P_BAND_S], i);
  s->n_ring = ring_len(p, ctx->dt);
  s->ring = ctx->extra;
  s->slot = (int32_t *)(s->ring + (size_t)s->n_ring * (size_t)(1 + s->ns));
  sl_reset(s);
  return FDI_OK;
}

/* The slots of signal c's queue m (0: its maximum's, 1: its minimum's). */
static int32_t *queue_slots(const sl_state *s, int c, int m) {
  return s->slot + (size_t)(2 * c + m) * (size_t)s->n_ring;
}

/* The sample just written at slot pos enters the queues of each signal. `full`: that slot held
 * the window's oldest sample, which leaves (if still queued it is at the front: every later
 * sample entered after it). Entries the new value dominates leave from the back: they can no
 * longer be the window's extreme. */
static void window_push(sl_state *s, int full) {
  const int w = 1 + s->ns, n = s->n_ring, pos = (int)s->pos;
  for (int c = 0; c < w; c++) {
    double v = s->ring[pos * w + c];
    for (int m = 0; m < 2; m++) {
      slot_queue *q = &s->q[2 * c + m];
      int32_t *slot = queue_slots(s, c, m);
      if (full && q->len > 0 && slot[q->head] == pos)
        q->head = q->head + 1 < n ? q->head + 1 : 0, q->len--;
      while (q->len > 0) {
        int back = q->head + q->len - 1;
        double b = s->ring[slot[back < n ? back : back - n] * w + c];
        if (m == 0 ? b > v : b < v) break;
        q->len--;
      }
      int at = q->head + q->len;
      slot[at < n ? at : at - n] = pos;
      q->len++;
    }
  }
}

/* The window's extreme of signal c: m = 0 its maximum, 1 its minimum. */
static double window_extreme(const sl_state *s, int c, int m) {
  return s->ring[queue_slots(s, c, m)[s->q[2 * c + m].head] * (1 + s->ns) + c];
}

/* Whether every watched signal stayed within its band over the ring (full). */
static int settled(const sl_state *s) {
  if (s->filled < s->n_ring) return 0;
  for (int c = 0; c < 1 + s->ns; c++) {
    double band = c == 0 ? s->band_x : s->band_s[c - 1];
    if (c == 0 && band <= 0.0) continue;
    if (window_extreme(s, c, 0) - window_extreme(s, c, 1) > band) return 0;
  }
  return 1;
}

/* Bin b's straight line at x: y = my + slope (x - mx), and the standard deviation about it. */
static void line_of(const sl_state *s, int b, double x, double *c, double *sd) {
  long n = s->count[b];
  double slope = s->cxx[b] > 1e-12 * (1.0 + s->mx[b] * s->mx[b]) * n ? s->cxy[b] / s->cxx[b] : 0.0;
  double res = s->cyy[b] - slope * s->cxy[b];
  *c = s->my[b] + slope * (x - s->mx[b]);
  *sd = sqrt(fmax(res, 0.0) / (double)(n > 2 ? n - 2 : 1));
}

/* Centre and half-width at x: the two nearest bins' lines at x, blended linearly between the
 * bin centres; 0 when those bins have too few samples or x is outside the range. */
static int curve_at(const sl_state *s, double x, double *c, double *w) {
  if (!(x >= s->xmin && x <= s->xmax)) return 0;
  double width = (s->xmax - s->xmin) / s->bins, f = (x - s->xmin) / width - 0.5;
  int b0 = (int)floor(f);
  double t = f - b0;
  if (b0 < 0) b0 = 0, t = 0.0;
  if (b0 > s->bins - 1) b0 = s->bins - 1;
  int b1 = b0 + 1 < s->bins ? b0 + 1 : b0;
  if (b1 == b0) t = 0.0;
  double cc[2], ww[2];
  const int b[2] = {b0, b1};
  for (int i = 0; i < 2; i++) {
    if (s->count[b[i]] < s->min_count) return 0;
    double sd;
    line_of(s, b[i], x, &cc[i], &sd);
    ww[i] = s->k * fmax(sd, s->min_sigma);
  }
  *c = cc[0] + t * (cc[1] - cc[0]);
  *w = ww[0] + t * (ww[1] - ww[0]);
  return 1;
}

static void sl_step(void *state, const fdi_io *io) {
  sl_state *s = state;
  const fdi_signal *x = &io->in[0][0], *y = &io->in[1][0], *S = io->in[2];
  fdi_signal *upper = &io->out[0][0], *lower = &io->out[1][0], *dev = &io->out[2][0];
  fdi_signal *out = &io->out[3][0], *set = &io->out[4][0], *lrn = &io->out[5][0];
  uint8_t q = fdi_worst(fdi_effective_quality(x), fdi_effective_quality(y)), qs = FDI_GOOD;
  int have_s = s->ns > 0 && io->in_connected[2];
  if (have_s && !fdi_all_usable(S, s->ns, &qs)) qs = FDI_BAD;
  if (q == FDI_BAD || qs == FDI_BAD) {
    empty_window(s); /* settling starts again after the gap */
    upper->q = lower->q = dev->q = out->q = FDI_BAD;
    fdi_set(set, 0.0, FDI_GOOD);
    fdi_set(lrn, s->learning, FDI_GOOD);
    return;
  }
  q = fdi_worst(q, qs);
  const int w = 1 + s->ns, full = s->filled == s->n_ring;
  double *slot = s->ring + s->pos * w;
  slot[0] = x->v;
  for (int i = 0; i < s->ns; i++) slot[1 + i] = have_s ? S[i].v : 0.0;
  window_push(s, full);
  s->pos = (s->pos + 1) % s->n_ring;
  if (!full) s->filled++;
  int steady = settled(s);
  /* learning: the first `learn` settled samples, or while LEARN is high */
  if (s->learn == 0)
    s->learning = io->in_connected[3] && fdi_usable(&io->in[3][0]) && io->in[3][0].v >= 0.5;
  if (s->learning && steady && x->v >= s->xmin && x->v <= s->xmax) {
    int b = (int)((x->v - s->xmin) / (s->xmax - s->xmin) * s->bins);
    if (b >= s->bins) b = s->bins - 1;
    /* Welford's update of the means and co-moments */
    long n = ++s->count[b];
    double dx = x->v - s->mx[b], dy = y->v - s->my[b];
    s->mx[b] += dx / n, s->my[b] += dy / n;
    s->cxx[b] += dx * (x->v - s->mx[b]);
    s->cxy[b] += dx * (y->v - s->my[b]);
    s->cyy[b] += dy * (y->v - s->my[b]);
    if (s->learn > 0 && ++s->learnt >= s->learn) s->learning = 0;
  }
  fdi_set(set, steady, FDI_GOOD);
  fdi_set(lrn, s->learning, FDI_GOOD);
  double c, hw;
  if (!curve_at(s, x->v, &c, &hw)) { /* no curve here (yet) */
    upper->q = lower->q = dev->q = FDI_UNCERTAIN;
    fdi_set(out, 0.0, FDI_UNCERTAIN);
    return;
  }
  uint8_t qo = steady && !s->learning ? q : fdi_worst(q, FDI_UNCERTAIN);
  double z = (y->v - c) / hw;
  fdi_set(upper, c + hw, q);
  fdi_set(lower, c - hw, q);
  fdi_set(dev, z, qo);
  fdi_set(out, steady && !s->learning && fabs(z) > 1.0, qo);
}

const fdi_block_type fdi_type_static_limits = {
    .name = "static_limits",
    .summary = "Learnt limit curves of Y against X in steady state; a settled point outside is a "
               "symptom (seed 003)",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(sl_state),
    .extra_size = sl_extra,
    .init = sl_init,
    .step = sl_step,
    .reset = sl_reset,
};
