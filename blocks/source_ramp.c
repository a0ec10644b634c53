/*
 * source.ramp - OUT = initial + slope * (t - t0) for t0 <= t < t0 + duration, held after it,
 * initial before t0.
 */
#include "builtin.h"
#include "timing.h"

enum { P_T0, P_SLOPE, P_INITIAL, P_DURATION };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_T0, "t0", 0.0, "start of the ramp", .unit = "s"),
    FDI_REAL_PARAM(P_SLOPE, "slope", 0, "rate of change (output units per second)", .required = 1,
                   .unit = "1/s"),
    FDI_REAL_PARAM(P_INITIAL, "initial", 0.0, "value before t0"),
    FDI_REAL_PARAM(P_DURATION, "duration", INFINITY,
                   "length of the ramp; the output holds after it", .limits = FDI_HAS_MIN,
                   .min = 0.0, .unit = "s"),
};

static const fdi_port_desc outputs[] = {
    {.name = "OUT", .description = "ramp signal"},
};

typedef struct {
  double t0, slope, initial, duration;
} ramp_state;

static fdi_status ramp_init(void *state, fdi_init_ctx *ctx) {
  ramp_state *s = state;
  s->t0 = ctx->params[P_T0].real;
  s->slope = ctx->params[P_SLOPE].real;
  s->initial = ctx->params[P_INITIAL].real;
  s->duration = ctx->params[P_DURATION].real;
  return FDI_OK;
}

static void ramp_step(void *state, const fdi_io *io) {
  const ramp_state *s = state;
  double dt = 0.0;
  if (fdi_reached(io->t, s->t0, io->dt)) dt = fmin(fmax(io->t - s->t0, 0.0), s->duration);
  /* fdi_set: parameters near the double's limits can overflow (initial + slope dt = Inf). */
  fdi_set(&io->out[0][0], s->initial + s->slope * dt, FDI_GOOD);
}

const fdi_block_type fdi_type_source_ramp = {
    .name = "source.ramp",
    .summary = "Ramp starting at t0, optionally held after a duration",
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(ramp_state),
    .init = ramp_init,
    .step = ramp_step,
};
