/*
 * source.step - OUT = initial for t < t0, final from t0 on (t0 on the scan grid, timing.h).
 */
#include "builtin.h"
#include "timing.h"

enum { P_T0, P_INITIAL, P_FINAL };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_T0, "t0", 0.0, "time of the step", .unit = "s"),
    FDI_REAL_PARAM(P_INITIAL, "initial", 0.0, "value before t0"),
    FDI_REAL_PARAM(P_FINAL, "final", 1.0, "value from t0 on"),
};

static const fdi_port_desc outputs[] = {
    {.name = "OUT", .description = "step signal"},
};

typedef struct {
  double t0, initial, final;
} step_state;

static fdi_status step_init(void *state, fdi_init_ctx *ctx) {
  step_state *s = state;
  s->t0 = ctx->params[P_T0].real;
  s->initial = ctx->params[P_INITIAL].real;
  s->final = ctx->params[P_FINAL].real;
  return FDI_OK;
}

static void step_step(void *state, const fdi_io *io) {
  const step_state *s = state;
  io->out[0][0].v = fdi_reached(io->t, s->t0, io->dt) ? s->final : s->initial;
  io->out[0][0].q = FDI_GOOD;
}

const fdi_block_type fdi_type_source_step = {
    .name = "source.step",
    .summary = "Step from `initial` to `final` at t0",
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(step_state),
    .init = step_init,
    .step = step_step,
};
