/*
 * split_range - one controller output driving two actuators in sequence (a heating and a cooling
 * valve, a small and a large valve): over IN in [in_lo, split] OUT_A goes linearly from a_start
 * to a_end, over [split, in_hi] OUT_B from b_start to b_end; each holds its end value outside its
 * range. With the defaults, 0-50 % opens A fully and 50-100 % opens B. BKCAL_OUT is IN clamped
 * to [in_lo, in_hi], the part of the controller's output the pair answers (wire it, through a
 * unit delay, to the controller's BKCAL_IN: its integral then stops at the ends). A BAD input
 * gives BAD outputs.
 */
#include "builtin.h"

enum { P_IN_LO, P_IN_HI, P_SPLIT, P_A_START, P_A_END, P_B_START, P_B_END };
enum { O_A, O_B, O_BKCAL };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_IN_LO, "in_lo", 0.0, "IN at the start of A's range"),
    FDI_REAL_PARAM(P_IN_HI, "in_hi", 100.0, "IN at the end of B's range"),
    FDI_REAL_PARAM(P_SPLIT, "split", 50.0, "IN where A's range ends and B's begins"),
    FDI_REAL_PARAM(P_A_START, "a_start", 0.0, "OUT_A at in_lo"),
    FDI_REAL_PARAM(P_A_END, "a_end", 100.0, "OUT_A at split (and above)"),
    FDI_REAL_PARAM(P_B_START, "b_start", 0.0, "OUT_B at split (and below)"),
    FDI_REAL_PARAM(P_B_END, "b_end", 100.0, "OUT_B at in_hi"),
};

static const fdi_port_desc inputs[] = {{.name = "IN", .description = "controller output"}};
static const fdi_port_desc outputs[] = {
    [O_A] = {.name = "OUT_A", .description = "first actuator"},
    [O_B] = {.name = "OUT_B", .description = "second actuator"},
    [O_BKCAL] = {.name = "BKCAL_OUT", .description = "IN clamped to [in_lo, in_hi]"},
};

typedef struct {
  double lo, hi, split, a0, a1, b0, b1;
} split_state;

static fdi_status split_init(void *state, fdi_init_ctx *ctx) {
  split_state *s = state;
  const fdi_param_value *p = ctx->params;
  *s = (split_state){p[P_IN_LO].real, p[P_IN_HI].real,   p[P_SPLIT].real, p[P_A_START].real,
                     p[P_A_END].real, p[P_B_START].real, p[P_B_END].real};
  if (!(s->split > s->lo && s->hi > s->split))
    return fdi_param_error(ctx, P_SPLIT,
                           "split = %g must lie strictly inside (in_lo, in_hi) = "
                           "(%g, %g)",
                           s->split, s->lo, s->hi);
  return FDI_OK;
}

static double ramp(double x, double x0, double x1, double y0, double y1) {
  double f = fmin(fmax((x - x0) / (x1 - x0), 0.0), 1.0);
  return y0 + f * (y1 - y0);
}

static void split_step(void *state, const fdi_io *io) {
  const split_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  if (!fdi_usable(u)) {
    for (int o = 0; o < 3; o++) io->out[o][0].q = FDI_BAD;
    return;
  }
  fdi_set(&io->out[O_A][0], ramp(u->v, s->lo, s->split, s->a0, s->a1), u->q);
  fdi_set(&io->out[O_B][0], ramp(u->v, s->split, s->hi, s->b0, s->b1), u->q);
  fdi_set(&io->out[O_BKCAL][0], fmin(fmax(u->v, s->lo), s->hi), u->q);
}

const fdi_block_type fdi_type_split_range = {
    .name = "split_range",
    .summary = "Split range: one output to two actuators in sequence",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(split_state),
    .init = split_init,
    .step = split_step,
};
