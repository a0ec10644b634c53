/*
 * source.profile - a drive profile: a sequence of working points (rows of `columns` values:
 * speed, fuelling, actuator commands, ...), each held for `hold` s (spread at random by
 * hold_spread) and joined by linear ramps of `ramp` s, visited in order or at random, with a
 * seeded step dither on every channel (a new uniform value in [-dither, dither] every
 * dither_period s) so that identification data excite the dynamics around each point:
 *
 *   OUT(t) = point(t) + d(t)
 *
 * The sequence is a function of the run seed and the instance name only, so a Monte-Carlo run
 * with seed s repeats exactly, and each seed is a different "driving cycle".
 */
#include "builtin.h"
#include "fdi/rng.h"

enum { MAX_COLUMNS = 16 };
enum { P_COLUMNS, P_POINTS, P_HOLD, P_SPREAD, P_RAMP, P_ORDER, P_DITHER, P_DPERIOD, P_LO, P_HI };

static const char *const orders[] = {"sequential", "random", 0};
static const double zero = 0.0;

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_COLUMNS, "columns", 0, "signals per working point (width of OUT)",
                  .required = 1, .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_COLUMNS),
    [P_POINTS] = {.name = "points",
                  .kind = FDI_PARAM_REAL_ARRAY,
                  .required = 1,
                  .min_len = 1,
                  .description = "working points, row-major: columns values per point"},
    FDI_REAL_PARAM(P_HOLD, "hold", 60.0, "time at each working point",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_SPREAD, "hold_spread", 0.0,
                   "each hold drawn uniformly in hold * (1 +/- hold_spread)",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX | FDI_MAX_OPEN, .min = 0.0, .max = 1.0),
    FDI_REAL_PARAM(P_RAMP, "ramp", 5.0, "duration of the linear transition between points",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_ENUM_PARAM(P_ORDER, "order", "sequential", orders,
                   "sequential (cyclic) or random (any other point next)"),
    FDI_ONE_OR_N_PARAM(P_DITHER, "dither", &zero, FDI_HAS_MIN, 0.0, 0, NULL,
                       "step dither amplitude per channel (one value, or columns)"),
    FDI_REAL_PARAM(P_DPERIOD, "dither_period", 2.0, "time between dither steps",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "s"),
    FDI_ONE_OR_N_PARAM(P_LO, "lo", &(const double){-INFINITY}, 0, 0, 0, NULL,
                       "lower limit per channel, dither included (one value, or columns)"),
    FDI_ONE_OR_N_PARAM(P_HI, "hi", &(const double){INFINITY}, 0, 0, 0, NULL,
                       "upper limit per channel (one value, or columns)"),
};

static const fdi_port_desc outputs[] = {
    {.name = "OUT", .width_param = "columns", .description = "working point plus dither"},
    {.name = "POINT", .description = "index of the working point held or ramped to (0-based)"},
};

typedef struct {
  int c, n_points, random;
  const double *points;
  double hold, spread, ramp, dperiod;
  double dither[MAX_COLUMNS], lo[MAX_COLUMNS], hi[MAX_COLUMNS];
  uint64_t seed;
  /* the current segment: hold at `from` until t_ramp, then ramp to `to` until t_next */
  int from, to;
  double t_ramp, t_next, t_dither;
  double d[MAX_COLUMNS];
  fdi_rng rng;
} profile_state;

static int next_point(profile_state *s, int from) {
  if (s->n_points == 1) return 0;
  if (!s->random) return (from + 1) % s->n_points;
  int k = (int)(fdi_rng_uniform(&s->rng) * (s->n_points - 1)); /* uniform in [0, n - 1] */
  if (k >= s->n_points - 1) k = s->n_points - 2;
  return k >= from ? k + 1 : k; /* any point but `from` */
}

static double hold_time(profile_state *s) {
  return s->hold * (1.0 + s->spread * (2.0 * fdi_rng_uniform(&s->rng) - 1.0));
}

static void profile_reset(void *state) {
  profile_state *s = state;
  fdi_rng_seed(&s->rng, s->seed);
  s->from = 0;
  s->to = next_point(s, 0);
  s->t_ramp = hold_time(s);
  s->t_next = s->t_ramp + s->ramp;
  s->t_dither = 0.0;
  for (int j = 0; j < s->c; j++) s->d[j] = 0.0;
}

static fdi_status profile_init(void *state, fdi_init_ctx *ctx) {
  profile_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->c = (int)p[P_COLUMNS].integer;
  if (p[P_POINTS].len % s->c)
    return fdi_param_error(ctx, P_POINTS, "has %d values, not a multiple of columns = %d",
                           p[P_POINTS].len, s->c);
  for (int k = P_DITHER; k <= P_HI; k++)
    if (k != P_DPERIOD && fdi_param_one_or_n(ctx, k, s->c) != FDI_OK) return FDI_ERR_PARAM;
  s->n_points = p[P_POINTS].len / s->c;
  s->points = p[P_POINTS].array;
  s->hold = p[P_HOLD].real;
  s->spread = p[P_SPREAD].real;
  s->ramp = p[P_RAMP].real;
  s->dperiod = p[P_DPERIOD].real;
  s->random = p[P_ORDER].integer == 1;
  for (int j = 0; j < s->c; j++) {
    s->dither[j] = fdi_param_elem(&p[P_DITHER], j);
    s->lo[j] = fdi_param_elem(&p[P_LO], j);
    s->hi[j] = fdi_param_elem(&p[P_HI], j);
    if (!(s->hi[j] >= s->lo[j]))
      return fdi_param_error(ctx, P_HI, "hi[%d] = %g is below lo[%d] = %g", j, s->hi[j], j,
                             s->lo[j]);
  }
  s->seed = ctx->seed;
  profile_reset(s);
  return FDI_OK;
}

static void profile_step(void *state, const fdi_io *io) {
  profile_state *s = state;
  /* Advance the segments and the dither up to this scan's time (a scan may cross several). */
  while (io->t >= s->t_next) {
    s->from = s->to;
    s->to = next_point(s, s->from);
    s->t_ramp = s->t_next + hold_time(s);
    s->t_next = s->t_ramp + s->ramp;
  }
  while (io->t >= s->t_dither) {
    for (int j = 0; j < s->c; j++) s->d[j] = s->dither[j] * (2.0 * fdi_rng_uniform(&s->rng) - 1.0);
    s->t_dither += s->dperiod;
  }
  double w = io->t <= s->t_ramp ? 0.0 : (io->t - s->t_ramp) / (s->t_next - s->t_ramp);
  const double *a = s->points + s->from * s->c, *b = s->points + s->to * s->c;
  for (int j = 0; j < s->c; j++) {
    double v = a[j] + w * (b[j] - a[j]) + s->d[j];
    fdi_set(&io->out[0][j], v < s->lo[j] ? s->lo[j] : v > s->hi[j] ? s->hi[j] : v, FDI_GOOD);
  }
  fdi_set(&io->out[1][0], w > 0.0 ? s->to : s->from, FDI_GOOD);
}

const fdi_block_type fdi_type_source_profile = {
    .name = "source.profile",
    .summary = "Drive profile: working points held and ramped, seeded order and step dither",
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(profile_state),
    .init = profile_init,
    .step = profile_step,
    .reset = profile_reset,
};
