/*
 * gain - OUT[i] = k * IN[i].
 * A BAD or non-finite input keeps the last output value and marks it BAD.
 */
#include "builtin.h"

enum { P_K, P_WIDTH };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_K, "k", 1.0, "gain", .tunable = FDI_TUNE_ENGINEER),
    FDI_INT_PARAM(P_WIDTH, "width", 1, "number of elements", .limits = FDI_HAS_MIN, .min = 1),
};

static const fdi_port_desc inputs[] = {
    {.name = "IN", .width_param = "width", .description = "input"},
};
static const fdi_port_desc outputs[] = {
    {.name = "OUT", .width_param = "width", .description = "k * IN"},
};

typedef struct {
  double k;
} gain_state;

static fdi_status gain_init(void *state, fdi_init_ctx *ctx) {
  ((gain_state *)state)->k = ctx->params[P_K].real;
  return FDI_OK;
}

static fdi_status gain_retune(void *state, fdi_init_ctx *ctx, int changed) {
  (void)changed;
  return gain_init(state, ctx);
}

static void gain_step(void *state, const fdi_io *io) {
  const gain_state *s = state;
  for (int i = 0; i < io->out_width[0]; i++) {
    const fdi_signal *u = &io->in[0][i];
    if (fdi_usable(u))
      fdi_set(&io->out[0][i], s->k * u->v, u->q);
    else
      io->out[0][i].q = FDI_BAD;
  }
}

const fdi_block_type fdi_type_gain = {
    .name = "gain",
    .summary = "Multiply by a constant",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(gain_state),
    .init = gain_init,
    .retune = gain_retune,
    .step = gain_step,
};
