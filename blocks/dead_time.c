/*
 * dead_time - a transport delay given in seconds: OUT(k) = IN(k - d), d = round(T / Ts) samples
 * of the task period, the history sized from it at load (no allocation in the scan). Values and
 * qualities travel together, so a BAD (or non-finite) sample comes out BAD d samples later. Before
 * d samples have passed OUT is `initial` (GOOD). The delay changes neither value nor quality
 * otherwise; it passes IN through unchanged when d = 0. It has direct feedthrough: to close a loop
 * use `delay`.
 */
#include <string.h>

#include "builtin.h"

enum { P_T, P_INITIAL };
enum { MAX_SAMPLES = 1 << 22 }; /* 64 MB of history at most */

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_T, "T", 0, "dead time (rounded to samples of the task period)", .required = 1,
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_INITIAL, "initial", 0.0, "output until T has passed"),
};

static const fdi_port_desc inputs[] = {{.name = "IN", .description = "input"}};
static const fdi_port_desc outputs[] = {{.name = "OUT", .description = "IN delayed by T"}};

typedef struct {
  fdi_signal *ring; /* d slots; ring[head] is IN(k - d) */
  long d, head;
  double initial;
} dead_time_state;

static long samples_of(const fdi_param_value *p, double dt) {
  double d = floor(p[P_T].real / dt + 0.5);
  return d > MAX_SAMPLES ? MAX_SAMPLES + 1L : (long)d;
}

static size_t dead_time_extra(const fdi_param_value *p, double dt) {
  long d = samples_of(p, dt);
  return (size_t)(d > MAX_SAMPLES || d < 1 ? 1 : d) * sizeof(fdi_signal);
}

static void fill(dead_time_state *s) {
  for (long i = 0; i < s->d; i++) s->ring[i] = (fdi_signal){.v = s->initial, .q = FDI_GOOD};
  s->head = 0;
}

static fdi_status dead_time_init(void *state, fdi_init_ctx *ctx) {
  dead_time_state *s = state;
  long d = samples_of(ctx->params, ctx->dt);
  if (d > MAX_SAMPLES)
    return fdi_param_error(ctx, P_T,
                           "a dead time of %g s is more than %d samples of the %g s period",
                           ctx->params[P_T].real, MAX_SAMPLES, ctx->dt);
  s->d = d;
  s->ring = ctx->extra;
  s->initial = ctx->params[P_INITIAL].real;
  fill(s);
  return FDI_OK;
}

static void dead_time_reset(void *state) { fill(state); }

static void dead_time_step(void *state, const fdi_io *io) {
  dead_time_state *s = state;
  fdi_signal in = io->in[0][0];
  if (!isfinite(in.v)) in = (fdi_signal){.v = 0.0, .q = FDI_BAD}; /* a NaN travels as BAD */
  if (s->d == 0) {
    io->out[0][0] = in;
    return;
  }
  io->out[0][0] = s->ring[s->head];
  s->ring[s->head] = in;
  s->head = (s->head + 1) % s->d;
}

const fdi_block_type fdi_type_dead_time = {
    .name = "dead_time",
    .summary = "Transport delay in seconds, the history sized from the task period",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(dead_time_state),
    .extra_size = dead_time_extra,
    .init = dead_time_init,
    .step = dead_time_step,
    .reset = dead_time_reset,
};
