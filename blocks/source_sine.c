/*
 * source.sine - OUT = offset + amplitude * sin(2 pi f t + phase).
 */
#include "builtin.h"

enum { P_AMPLITUDE, P_FREQUENCY, P_PHASE, P_OFFSET };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_AMPLITUDE, "amplitude", 1.0, "peak amplitude"),
    FDI_REAL_PARAM(P_FREQUENCY, "frequency", 0, "frequency", .required = 1, .limits = FDI_HAS_MIN,
                   .min = 0.0, .unit = "Hz"),
    FDI_REAL_PARAM(P_PHASE, "phase", 0.0, "phase at t = 0", .unit = "rad"),
    FDI_REAL_PARAM(P_OFFSET, "offset", 0.0, "mean value"),
};

static const fdi_port_desc outputs[] = {
    {.name = "OUT", .description = "sine signal"},
};

typedef struct {
  double amplitude, omega, phase, offset;
} sine_state;

static fdi_status sine_init(void *state, fdi_init_ctx *ctx) {
  sine_state *s = state;
  s->amplitude = ctx->params[P_AMPLITUDE].real;
  s->omega = 6.283185307179586476925286766559 * ctx->params[P_FREQUENCY].real;
  s->phase = ctx->params[P_PHASE].real;
  s->offset = ctx->params[P_OFFSET].real;
  if (ctx->params[P_FREQUENCY].real * ctx->dt > 0.5)
    return fdi_param_error(ctx, P_FREQUENCY,
                           "frequency %g Hz is above the Nyquist frequency %g Hz of the task",
                           ctx->params[P_FREQUENCY].real, 0.5 / ctx->dt);
  return FDI_OK;
}

static void sine_step(void *state, const fdi_io *io) {
  const sine_state *s = state;
  /* fdi_set: offset + amplitude can overflow, a huge omega t loses all meaning (sin(Inf)). */
  fdi_set(&io->out[0][0], s->offset + s->amplitude * sin(s->omega * io->t + s->phase), FDI_GOOD);
}

const fdi_block_type fdi_type_source_sine = {
    .name = "source.sine",
    .summary = "Sine wave",
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(sine_state),
    .init = sine_init,
    .step = sine_step,
};
