/*
 * lag - first-order lag K / (T s + 1), discretised exactly for a piecewise-constant input
 * (zero-order hold), so a sampled step response equals the continuous one:
 *
 *   a = exp(-Ts / T)
 *   OUT(k) = x(k),   x(k+1) = a x(k) + K (1 - a) IN(k)
 *
 * OUT(k) depends on inputs up to k-1 only. A BAD or non-finite input freezes x (the lag holds
 * its last state) and marks OUT BAD; the state is never fed a bad value.
 */
#include "builtin.h"

enum { P_K, P_T, P_INITIAL };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_K, "K", 1.0, "static gain"),
    FDI_REAL_PARAM(P_T, "T", 0, "time constant", .required = 1,
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_INITIAL, "initial", 0.0, "initial output"),
};

static const fdi_port_desc inputs[] = {
    {.name = "IN", .description = "input"},
};
static const fdi_port_desc outputs[] = {
    {.name = "OUT", .description = "lagged output"},
};

typedef struct {
  double a, b; /* x(k+1) = a x(k) + b u(k) */
  double x, x0;
  uint8_t q; /* quality of the input that produced x */
} lag_state;

static fdi_status lag_init(void *state, fdi_init_ctx *ctx) {
  lag_state *s = state;
  double T = ctx->params[P_T].real;
  s->a = exp(-ctx->dt / T);
  s->b = ctx->params[P_K].real * (1.0 - s->a);
  s->x = s->x0 = ctx->params[P_INITIAL].real;
  s->q = FDI_GOOD;
  return FDI_OK;
}

static void lag_reset(void *state) {
  lag_state *s = state;
  s->x = s->x0;
  s->q = FDI_GOOD;
}

static void lag_step(void *state, const fdi_io *io) {
  lag_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  fdi_signal *y = &io->out[0][0];
  if (!fdi_usable(u)) {
    y->v = s->x;
    y->q = FDI_BAD;
    return;
  }
  y->v = s->x;
  y->q = fdi_worst(s->q, u->q);
  double next = s->a * s->x + s->b * u->v;
  if (isfinite(next)) {
    s->x = next;
    s->q = u->q;
  }
}

const fdi_block_type fdi_type_lag = {
    .name = "lag",
    .summary = "First-order lag K/(Ts+1), exact zero-order-hold discretisation",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(lag_state),
    .init = lag_init,
    .step = lag_step,
    .reset = lag_reset,
};
