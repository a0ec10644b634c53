/*
 * constant - a fixed value (or vector).
 *   OUT[i] = value[i], always GOOD.
 */
#include "builtin.h"

enum { P_VALUE };

static const fdi_param_desc params[] = {
    [P_VALUE] = {.name = "value",
                 .kind = FDI_PARAM_REAL_ARRAY,
                 .required = 1,
                 .min_len = 1,
                 .description = "the value; an array gives a vector output",
                 .tunable = FDI_TUNE_ENGINEER},
};

static const fdi_port_desc outputs[] = {
    {.name = "OUT", .width_param = "value", .description = "the constant"},
};

typedef struct {
  const double *value;
  int n;
} constant_state;

static fdi_status constant_init(void *state, fdi_init_ctx *ctx) {
  constant_state *s = state;
  s->value = ctx->params[P_VALUE].array;
  s->n = ctx->params[P_VALUE].len;
  return FDI_OK;
}

/* A new value while running, of the same width (the output's is fixed at load). */
static fdi_status constant_retune(void *state, fdi_init_ctx *ctx, int changed) {
  constant_state *s = state;
  (void)changed;
  if (ctx->params[P_VALUE].len != s->n)
    return fdi_param_error(ctx, P_VALUE, "has %d elements; the output has %d, fixed at load",
                           ctx->params[P_VALUE].len, s->n);
  s->value = ctx->params[P_VALUE].array;
  return FDI_OK;
}

static void constant_step(void *state, const fdi_io *io) {
  const constant_state *s = state;
  for (int i = 0; i < s->n; i++) {
    io->out[0][i].v = s->value[i];
    io->out[0][i].q = FDI_GOOD;
  }
}

const fdi_block_type fdi_type_constant = {
    .name = "constant",
    .summary = "Constant value or vector",
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(constant_state),
    .init = constant_init,
    .step = constant_step,
    .retune = constant_retune,
};
