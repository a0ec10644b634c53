/*
 * deadband - two deadbands a DCS uses:
 *   zone  OUT = 0 while |IN - centre| <= width, else IN - centre -+ width (continuous): an error
 *         deadband, e.g. before a controller that must not act on noise;
 *   hold  OUT keeps its value until IN moves more than width away from it, then takes IN: a
 *         signal deadband against chatter and needless traffic.
 * A BAD input holds OUT, marked BAD.
 */
#include "builtin.h"

enum { P_WIDTH, P_CENTRE, P_MODE };

static const char *const modes[] = {"zone", "hold", 0};

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_WIDTH, "width", 0, "half-width of the band", .required = 1,
                   .limits = FDI_HAS_MIN, .min = 0.0),
    FDI_REAL_PARAM(P_CENTRE, "centre", 0.0, "zone: centre of the band"),
    FDI_ENUM_PARAM(P_MODE, "mode", "zone", modes,
                   "zone (0 inside, shifted outside) or hold (change only beyond width)"),
};

static const fdi_port_desc inputs[] = {{.name = "IN", .description = "input"}};
static const fdi_port_desc outputs[] = {{.name = "OUT", .description = "output"}};

typedef struct {
  double width, centre, out;
  int hold, primed;
} deadband_state;

static fdi_status deadband_init(void *state, fdi_init_ctx *ctx) {
  deadband_state *s = state;
  s->width = ctx->params[P_WIDTH].real;
  s->centre = ctx->params[P_CENTRE].real;
  s->hold = ctx->params[P_MODE].integer == 1;
  s->primed = 0;
  s->out = 0.0;
  return FDI_OK;
}

static void deadband_reset(void *state) { ((deadband_state *)state)->primed = 0; }

static void deadband_step(void *state, const fdi_io *io) {
  deadband_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  fdi_signal *y = &io->out[0][0];
  if (!fdi_usable(u)) {
    *y = (fdi_signal){.v = s->out, .q = FDI_BAD};
    return;
  }
  double v;
  if (s->hold) {
    v = !s->primed || fabs(u->v - s->out) > s->width ? u->v : s->out;
    s->primed = 1;
  } else {
    double d = u->v - s->centre;
    v = d > s->width ? d - s->width : d < -s->width ? d + s->width : 0.0;
  }
  if (isfinite(v)) s->out = v;
  *y = (fdi_signal){.v = s->out, .q = u->q};
}

const fdi_block_type fdi_type_deadband = {
    .name = "deadband",
    .summary = "Deadband: zero zone around a centre, or hold until IN moves beyond the width",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(deadband_state),
    .init = deadband_init,
    .step = deadband_step,
    .reset = deadband_reset,
};
