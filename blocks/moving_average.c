/*
 * moving_average - mean of the last `window` usable samples:
 *   OUT(k) = (1/n) sum_{i<n} IN(k-i),  n = min(window, samples received)
 * The running sum is recomputed from the window each time the ring wraps, so rounding error
 * cannot accumulate over long runs. A BAD or non-finite sample is not entered into the window;
 * OUT then keeps its value and is marked BAD. UNCERTAIN samples make OUT UNCERTAIN while they
 * are in the window.
 */
#include "builtin.h"

enum { P_WINDOW };

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_WINDOW, "window", 0, "samples averaged", .required = 1, .limits = FDI_HAS_MIN,
                  .min = 1),
};

static const fdi_port_desc inputs[] = {
    {.name = "IN", .description = "input"},
};
static const fdi_port_desc outputs[] = {
    {.name = "OUT", .description = "mean of the window"},
};

typedef struct {
  int window, count, head, uncertain; /* uncertain: UNCERTAIN samples in the window */
  double sum;
  double *x;
  uint8_t *q;
} mavg_state;

static size_t mavg_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  return (size_t)p[P_WINDOW].integer * (sizeof(double) + sizeof(uint8_t));
}

static void mavg_reset(void *state) {
  mavg_state *s = state;
  s->count = s->head = s->uncertain = 0;
  s->sum = 0.0;
}

static fdi_status mavg_init(void *state, fdi_init_ctx *ctx) {
  mavg_state *s = state;
  s->window = (int)ctx->params[P_WINDOW].integer;
  s->x = ctx->extra;
  s->q = (uint8_t *)(s->x + s->window);
  mavg_reset(s);
  return FDI_OK;
}

static void mavg_step(void *state, const fdi_io *io) {
  mavg_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  fdi_signal *y = &io->out[0][0];
  if (!fdi_usable(u)) {
    y->q = FDI_BAD;
    return;
  }
  if (s->count == s->window) { /* drop the oldest */
    s->sum -= s->x[s->head];
    s->uncertain -= s->q[s->head] != FDI_GOOD;
  } else {
    s->count++;
  }
  s->x[s->head] = u->v;
  s->q[s->head] = u->q;
  s->sum += u->v;
  s->uncertain += u->q != FDI_GOOD;
  s->head = (s->head + 1) % s->window;
  if (s->head == 0) { /* wrapped: refresh the sum exactly */
    double acc = 0.0;
    for (int i = 0; i < s->count; i++) acc += s->x[i];
    s->sum = acc;
  }
  fdi_set(y, s->sum / s->count, s->uncertain ? FDI_UNCERTAIN : FDI_GOOD);
}

const fdi_block_type fdi_type_moving_average = {
    .name = "moving_average",
    .summary = "Mean of the last n samples",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(mavg_state),
    .extra_size = mavg_extra,
    .init = mavg_init,
    .step = mavg_step,
    .reset = mavg_reset,
};
