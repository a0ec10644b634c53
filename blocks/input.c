/*
 * input - an external input: its outputs are written by the host through the embedding API
 * (fdi_engine_write), by the live runs from LCM messages, or by a communication block. The
 * block itself computes nothing. Until the host writes, OUT holds `initial` with quality BAD: no
 * value has arrived yet.
 *
 * What the host writes is checked on the way in (fdi_engine_write calls fdi_input_refuses): a
 * value that is not finite, or outside [lo, hi] (a sensor's plausible range: 1e300 from a
 * broken transmitter), is stored BAD, so no block downstream ever takes it as a measurement.
 */
#include "builtin.h"

enum { P_WIDTH, P_INITIAL, P_LO, P_HI };

static const double minus_inf[] = {-INFINITY}, plus_inf[] = {INFINITY};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_WIDTH, "width", 1, "number of elements", .limits = FDI_HAS_MIN | FDI_HAS_MAX,
                  .min = 1, .max = 1 << 16),
    FDI_REAL_PARAM(P_INITIAL, "initial", 0.0, "value before the first write (quality BAD)"),
    FDI_ONE_OR_N_PARAM(P_LO, "lo", minus_inf, 0, 0, 0, NULL,
                       "lowest plausible value, one for all elements or one each: below it a "
                       "written value is stored BAD (default: none)"),
    FDI_ONE_OR_N_PARAM(P_HI, "hi", plus_inf, 0, 0, 0, NULL,
                       "highest plausible value, one for all elements or one each (default: none)"),
};

static const fdi_port_desc outputs[] = {
    {.name = "OUT", .width_param = "width", .description = "the values the host wrote"},
};

static fdi_status input_init(void *state, fdi_init_ctx *ctx) {
  (void)state;
  int n = ctx->out_width[0];
  fdi_status st;
  if ((st = fdi_param_one_or_n(ctx, P_LO, n)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_HI, n)) != FDI_OK)
    return st;
  for (int i = 0; i < n; i++) {
    if (!(fdi_param_elem(&ctx->params[P_LO], i) < fdi_param_elem(&ctx->params[P_HI], i)))
      return fdi_param_error(ctx, P_HI, "hi[%d] must exceed lo[%d]", i, i);
    ctx->out[0][i].v = ctx->params[P_INITIAL].real;
    ctx->out[0][i].q = FDI_BAD;
  }
  return FDI_OK;
}

int fdi_input_refuses(const fdi_param_value *p, int elem, double v) {
  return !isfinite(v) || !(v >= fdi_param_elem(&p[P_LO], elem)) ||
         !(v <= fdi_param_elem(&p[P_HI], elem));
}

static void input_step(void *state, const fdi_io *io) {
  (void)state;
  (void)io; /* the host writes OUT between scans */
}

const fdi_block_type fdi_type_input = {
    .name = "input",
    .summary = "External input written by the host program (embedding API, LCM), range-checked",
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = 0,
    .init = input_init,
    .step = input_step,
    .host_input = &(const fdi_host_input_ops){.refuses = fdi_input_refuses},
};
