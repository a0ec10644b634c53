/*
 * lead_lag - K (T1 s + 1) / (T2 s + 1), discretised exactly for a piecewise-constant input: as
 * K [T1/T2 + (1 - T1/T2) / (T2 s + 1)], a direct term and a lag,
 *
 *   a = exp(-Ts / T2),  x(k+1) = a x(k) + (1 - a) IN(k),  OUT(k) = K [T1/T2 IN(k) + (1 - T1/T2)
 * x(k)]
 *
 * so a sampled step response equals the continuous one, K [1 - (1 - T1/T2) exp(-t / T2)]. The
 * state starts at rest with the first good input (no start-up transient). A BAD or non-finite
 * input freezes x and marks OUT BAD; the state is never fed a bad value.
 */
#include "builtin.h"

enum { P_K, P_T1, P_T2 };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_K, "K", 1.0, "static gain"),
    FDI_REAL_PARAM(P_T1, "T1", 0.0, "lead time constant (0: a plain lag)", .limits = FDI_HAS_MIN,
                   .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_T2, "T2", 0, "lag time constant", .required = 1,
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "s"),
};

static const fdi_port_desc inputs[] = {{.name = "IN", .description = "input"}};
static const fdi_port_desc outputs[] = {{.name = "OUT", .description = "lead-lag output"}};

typedef struct {
  double K, r, a; /* r = T1 / T2 */
  double x;
  int primed;
} lead_lag_state;

static fdi_status lead_lag_init(void *state, fdi_init_ctx *ctx) {
  lead_lag_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->K = p[P_K].real;
  s->r = p[P_T1].real / p[P_T2].real;
  s->a = exp(-ctx->dt / p[P_T2].real);
  s->x = 0.0;
  s->primed = 0;
  return FDI_OK;
}

static void lead_lag_reset(void *state) { ((lead_lag_state *)state)->primed = 0; }

static void lead_lag_step(void *state, const fdi_io *io) {
  lead_lag_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  fdi_signal *y = &io->out[0][0];
  if (!fdi_usable(u)) {
    y->q = FDI_BAD;
    return;
  }
  if (!s->primed) s->x = u->v, s->primed = 1; /* at rest with the first input */
  fdi_set(y, s->K * (s->r * u->v + (1.0 - s->r) * s->x), u->q);
  double next = s->a * s->x + (1.0 - s->a) * u->v;
  if (isfinite(next)) s->x = next;
}

const fdi_block_type fdi_type_lead_lag = {
    .name = "lead_lag",
    .summary = "Lead-lag K (T1 s + 1) / (T2 s + 1), exact for a piecewise-constant input",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(lead_lag_state),
    .init = lead_lag_init,
    .step = lead_lag_step,
    .reset = lead_lag_reset,
};
