/*
 * delay - delay by n samples: OUT(k) = IN(k - n), OUT = initial for the first n scans.
 * Values and qualities travel together. The block has no direct feedthrough: the engine runs
 * its step (publish the oldest sample) in data-flow order and its update (store IN) at the end
 * of the scan, so a delay may close a feedback loop.
 */
#include <string.h>

#include "builtin.h"

enum { P_SAMPLES, P_WIDTH, P_INITIAL };

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_SAMPLES, "samples", 1, "delay in samples of the task period",
                  .limits = FDI_HAS_MIN, .min = 1),
    FDI_INT_PARAM(P_WIDTH, "width", 1, "number of elements", .limits = FDI_HAS_MIN, .min = 1),
    FDI_REAL_PARAM(P_INITIAL, "initial", 0.0, "output before n samples have passed (quality GOOD)"),
};

static const fdi_port_desc inputs[] = {
    {.name = "IN", .width_param = "width", .description = "input"},
};
static const fdi_port_desc outputs[] = {
    {.name = "OUT", .width_param = "width", .description = "IN delayed by n samples"},
};

typedef struct {
  int n, width, head; /* ring of n slots of `width` signals; head = oldest */
  double initial;
  fdi_signal *ring;
} delay_state;

static size_t delay_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  return (size_t)p[P_SAMPLES].integer * (size_t)p[P_WIDTH].integer * sizeof(fdi_signal);
}

static void delay_reset(void *state) {
  delay_state *s = state;
  for (int i = 0; i < s->n * s->width; i++) {
    s->ring[i].v = s->initial;
    s->ring[i].q = FDI_GOOD;
  }
  s->head = 0;
}

static fdi_status delay_init(void *state, fdi_init_ctx *ctx) {
  delay_state *s = state;
  s->n = (int)ctx->params[P_SAMPLES].integer;
  s->width = (int)ctx->params[P_WIDTH].integer;
  s->initial = ctx->params[P_INITIAL].real;
  s->ring = ctx->extra;
  delay_reset(s);
  return FDI_OK;
}

static void delay_step(void *state, const fdi_io *io) {
  const delay_state *s = state;
  memcpy(io->out[0], &s->ring[s->head * s->width], (size_t)s->width * sizeof(fdi_signal));
}

static void delay_update(void *state, const fdi_io *io) {
  delay_state *s = state;
  fdi_signal *slot = &s->ring[s->head * s->width];
  for (int i = 0; i < s->width; i++) {
    slot[i].v = io->in[0][i].v;
    slot[i].q = fdi_effective_quality(&io->in[0][i]);
  }
  s->head = (s->head + 1) % s->n;
}

const fdi_block_type fdi_type_delay = {
    .name = "delay",
    .summary = "Delay by n samples (unit delay by default); may close a loop",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(delay_state),
    .extra_size = delay_extra,
    .init = delay_init,
    .step = delay_step,
    .update = delay_update,
    .reset = delay_reset,
};
