/*
 * product - OUT = prod_i IN[i]. Quality as in sum: the worst input quality; a BAD or
 * non-finite input (or an overflowing product) keeps the last output value and marks it BAD.
 */
#include "builtin.h"

enum { P_N };

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_N, "n", 2, "number of factors (the IN width)", .limits = FDI_HAS_MIN, .min = 1),
};

static const fdi_port_desc inputs[] = {
    {.name = "IN", .width_param = "n", .description = "factors"},
};
static const fdi_port_desc outputs[] = {
    {.name = "OUT", .description = "product of the IN elements"},
};

static fdi_status product_init(void *state, fdi_init_ctx *ctx) {
  (void)state;
  (void)ctx;
  return FDI_OK;
}

static void product_step(void *state, const fdi_io *io) {
  (void)state;
  uint8_t q;
  if (!fdi_all_usable(io->in[0], io->in_width[0], &q)) {
    io->out[0][0].q = FDI_BAD;
    return;
  }
  double acc = 1.0;
  for (int i = 0; i < io->in_width[0]; i++) acc *= io->in[0][i].v;
  fdi_set(&io->out[0][0], acc, q);
}

const fdi_block_type fdi_type_product = {
    .name = "product",
    .summary = "Product of the input elements",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = 0,
    .init = product_init,
    .step = product_step,
};
