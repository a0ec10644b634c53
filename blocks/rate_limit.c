/*
 * rate_limit - OUT follows IN moving at most rise per second up and fall per second down (0: no
 * limit that way); the first good input passes unchanged. RAMPING is 1 while OUT is held back.
 * With TRK_IN >= 0.5 OUT takes TRK_VAL at once (and ramps from there when released). A BAD input
 * holds OUT, marked UNCERTAIN (the ramp resumes from where it stood).
 *
 * ramp_sp - the same as a setpoint ramp: the operator's target SP_TARGET, the working setpoint OUT
 * ramping to it at `rate` per second both ways, RAMPING, and TRK_IN / TRK_VAL to start the ramp
 * from the PV (so a loop returning to AUTO ramps from where the process is).
 */
#include "builtin.h"

enum { P_RISE, P_FALL };
enum { P_RATE };
enum { I_IN, I_TRK_VAL, I_TRK_IN };
enum { O_OUT, O_RAMPING };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_RISE, "rise", 0.0, "largest rise per second (0: none)", .limits = FDI_HAS_MIN,
                   .min = 0.0, .unit = "1/s"),
    FDI_REAL_PARAM(P_FALL, "fall", 0.0, "largest fall per second (0: none)", .limits = FDI_HAS_MIN,
                   .min = 0.0, .unit = "1/s"),
};
static const fdi_param_desc ramp_params[] = {
    FDI_REAL_PARAM(P_RATE, "rate", 0, "setpoint ramp rate, units per second, both ways",
                   .required = 1, .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "1/s"),
};

static const fdi_port_desc inputs[] = {
    [I_IN] = {.name = "IN", .description = "input"},
    [I_TRK_VAL] = {.name = "TRK_VAL", .optional = 1, .description = "tracking value"},
    [I_TRK_IN] = {.name = "TRK_IN", .optional = 1, .description = ">= 0.5: OUT = TRK_VAL"},
};
static const fdi_port_desc ramp_inputs[] = {
    [I_IN] = {.name = "SP_TARGET", .description = "target setpoint"},
    [I_TRK_VAL] = {.name = "TRK_VAL", .optional = 1, .description = "tracking value (the PV)"},
    [I_TRK_IN] = {.name = "TRK_IN", .optional = 1, .description = ">= 0.5: OUT = TRK_VAL"},
};
static const fdi_port_desc outputs[] = {
    [O_OUT] = {.name = "OUT", .description = "rate-limited output"},
    [O_RAMPING] = {.name = "RAMPING", .description = "1 while OUT is held back by the rate"},
};

typedef struct {
  double up, down; /* per scan; 0: none */
  double out;
  int primed;
} rate_state;

static fdi_status rate_limit_init(void *state, fdi_init_ctx *ctx) {
  rate_state *s = state;
  s->up = ctx->params[P_RISE].real * ctx->dt;
  s->down = ctx->params[P_FALL].real * ctx->dt;
  s->primed = 0;
  return FDI_OK;
}

static fdi_status ramp_sp_init(void *state, fdi_init_ctx *ctx) {
  rate_state *s = state;
  s->up = s->down = ctx->params[P_RATE].real * ctx->dt;
  s->primed = 0;
  return FDI_OK;
}

static void rate_reset(void *state) { ((rate_state *)state)->primed = 0; }

static void rate_step(void *state, const fdi_io *io) {
  rate_state *s = state;
  const fdi_signal *u = &io->in[I_IN][0];
  const fdi_signal *trk = io->in_connected[I_TRK_IN] ? &io->in[I_TRK_IN][0] : NULL;
  const fdi_signal *tv = io->in_connected[I_TRK_VAL] ? &io->in[I_TRK_VAL][0] : NULL;
  fdi_signal *y = &io->out[O_OUT][0], *ramping = &io->out[O_RAMPING][0];
  if (trk && fdi_usable(trk) && trk->v >= 0.5 && tv && fdi_usable(tv)) {
    s->out = tv->v, s->primed = 1;
    *y = (fdi_signal){.v = s->out, .q = tv->q};
    *ramping = (fdi_signal){.v = 0.0, .q = FDI_GOOD};
    return;
  }
  if (!fdi_usable(u)) {
    *y = (fdi_signal){.v = s->out, .q = s->primed ? FDI_UNCERTAIN : FDI_BAD};
    ramping->q = FDI_UNCERTAIN;
    return;
  }
  double target = u->v, next = target;
  if (!s->primed) {
    s->primed = 1;
  } else {
    if (s->up > 0.0 && next > s->out + s->up) next = s->out + s->up;
    if (s->down > 0.0 && next < s->out - s->down) next = s->out - s->down;
  }
  if (isfinite(next)) s->out = next;
  *y = (fdi_signal){.v = s->out, .q = u->q};
  *ramping = (fdi_signal){.v = s->out != target, .q = u->q};
}

const fdi_block_type fdi_type_rate_limit = {
    .name = "rate_limit",
    .summary = "Rate limiter: OUT follows IN at most rise / fall per second, with tracking",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(rate_state),
    .init = rate_limit_init,
    .step = rate_step,
    .reset = rate_reset,
};

const fdi_block_type fdi_type_ramp_sp = {
    .name = "ramp_sp",
    .summary = "Setpoint ramp: the working setpoint moves to the target at a rate, from the PV "
               "when tracking",
    .inputs = ramp_inputs,
    .n_inputs = FDI_COUNT(ramp_inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = ramp_params,
    .n_params = FDI_COUNT(ramp_params),
    .state_size = sizeof(rate_state),
    .init = ramp_sp_init,
    .step = rate_step,
    .reset = rate_reset,
};
