/*
 * sum - weighted sum of the elements of IN: OUT = sum_i signs[i] * IN[i] (+ bias).
 * signs = [1, -1] makes a difference (e.g. SP - PV). The output quality is the worst input
 * quality; any BAD or non-finite input keeps the last output value and marks it BAD.
 */
#include "builtin.h"

enum { P_SIGNS, P_BIAS };

static const double default_signs[] = {1.0, 1.0};

static const fdi_param_desc params[] = {
    [P_SIGNS] = {.name = "signs",
                 .kind = FDI_PARAM_REAL_ARRAY,
                 .def_array = default_signs,
                 .def_array_len = 2,
                 .min_len = 1,
                 .description = "weight of each input element; its length sets the IN width"},
    FDI_REAL_PARAM(P_BIAS, "bias", 0.0, "added"),
};

static const fdi_port_desc inputs[] = {
    {.name = "IN", .width_param = "signs", .description = "terms"},
};
static const fdi_port_desc outputs[] = {
    {.name = "OUT", .description = "bias + sum of signs[i] * IN[i]"},
};

typedef struct {
  const double *signs;
  int n;
  double bias;
} sum_state;

static fdi_status sum_init(void *state, fdi_init_ctx *ctx) {
  sum_state *s = state;
  s->signs = ctx->params[P_SIGNS].array;
  s->n = ctx->params[P_SIGNS].len;
  s->bias = ctx->params[P_BIAS].real;
  return FDI_OK;
}

static void sum_step(void *state, const fdi_io *io) {
  const sum_state *s = state;
  uint8_t q;
  if (!fdi_all_usable(io->in[0], s->n, &q)) {
    io->out[0][0].q = FDI_BAD;
    return;
  }
  double acc = s->bias;
  for (int i = 0; i < s->n; i++) acc += s->signs[i] * io->in[0][i].v;
  fdi_set(&io->out[0][0], acc, q);
}

const fdi_block_type fdi_type_sum = {
    .name = "sum",
    .summary = "Weighted sum of the input elements",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(sum_state),
    .init = sum_init,
    .step = sum_step,
};
