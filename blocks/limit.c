/*
 * limit - clamp to [lo, hi]: OUT = min(max(IN, lo), hi); LIMITED = -1 at the low limit,
 * +1 at the high limit, 0 inside. A BAD or non-finite input keeps the last output and marks
 * both outputs BAD.
 */
#include "builtin.h"

enum { P_LO, P_HI };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_LO, "lo", 0, "low limit", .required = 1),
    FDI_REAL_PARAM(P_HI, "hi", 0, "high limit", .required = 1),
};

static const fdi_port_desc inputs[] = {
    {.name = "IN", .description = "input"},
};
static const fdi_port_desc outputs[] = {
    {.name = "OUT", .description = "clamped input"},
    {.name = "LIMITED", .description = "-1 at lo, +1 at hi, 0 between"},
};

typedef struct {
  double lo, hi;
} limit_state;

static fdi_status limit_init(void *state, fdi_init_ctx *ctx) {
  limit_state *s = state;
  s->lo = ctx->params[P_LO].real;
  s->hi = ctx->params[P_HI].real;
  if (!(s->hi >= s->lo))
    return fdi_param_error(ctx, P_HI, "hi (%g) must not be below lo (%g)", s->hi, s->lo);
  return FDI_OK;
}

static void limit_step(void *state, const fdi_io *io) {
  const limit_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  fdi_signal *y = &io->out[0][0], *flag = &io->out[1][0];
  if (!fdi_usable(u)) {
    y->q = flag->q = FDI_BAD;
    return;
  }
  double v = u->v, f = 0.0;
  if (v <= s->lo) {
    v = s->lo;
    f = -1.0;
  } else if (v >= s->hi) {
    v = s->hi;
    f = 1.0;
  }
  y->v = v;
  flag->v = f;
  y->q = flag->q = u->q;
}

const fdi_block_type fdi_type_limit = {
    .name = "limit",
    .summary = "Clamp to [lo, hi], with a limit flag",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(limit_state),
    .init = limit_init,
    .step = limit_step,
};
