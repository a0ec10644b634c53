/*
 * scale - linear scaling to engineering units: OUT = out_lo + (IN - in_lo) (out_hi - out_lo) /
 * (in_hi - in_lo), e.g. a 4-20 mA transmitter to 0-250 degC, with the unit named for the docs and
 * the CSV. A live-zero signal outside its healthy range is a sensor fault, not a value (NAMUR
 * NE 43: below 3.6 mA or above 21 mA): IN below bad_below or above bad_above gives OUT BAD, with
 * the last good value held. clamp = true limits OUT to [out_lo, out_hi] (marked UNCERTAIN when it
 * does).
 */
#include "builtin.h"

enum { P_IN_LO, P_IN_HI, P_OUT_LO, P_OUT_HI, P_UNIT, P_BAD_BELOW, P_BAD_ABOVE, P_CLAMP };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_IN_LO, "in_lo", 0.0, "IN at the bottom of the range (4 for 4-20 mA)"),
    FDI_REAL_PARAM(P_IN_HI, "in_hi", 1.0, "IN at the top of the range (20 for 4-20 mA)"),
    FDI_REAL_PARAM(P_OUT_LO, "out_lo", 0.0, "OUT at in_lo, engineering units"),
    FDI_REAL_PARAM(P_OUT_HI, "out_hi", 1.0, "OUT at in_hi, engineering units"),
    FDI_STRING_PARAM(P_UNIT, "unit", "", "engineering unit of OUT (documentation)"),
    FDI_REAL_PARAM(P_BAD_BELOW, "bad_below", -INFINITY,
                   "IN below this is a sensor fault: OUT BAD (3.6 for NE 43)"),
    FDI_REAL_PARAM(P_BAD_ABOVE, "bad_above", INFINITY,
                   "IN above this is a sensor fault: OUT BAD (21 for NE 43)"),
    FDI_BOOL_PARAM(P_CLAMP, "clamp", 0, "limit OUT to [out_lo, out_hi] (UNCERTAIN when limited)"),
};

static const fdi_port_desc inputs[] = {{.name = "IN", .description = "raw signal"}};
static const fdi_port_desc outputs[] = {{.name = "OUT", .description = "engineering value"}};

typedef struct {
  double in_lo, gain, out_lo, lo, hi, bad_below, bad_above, last;
  int clamp;
} scale_state;

static fdi_status scale_init(void *state, fdi_init_ctx *ctx) {
  scale_state *s = state;
  const fdi_param_value *p = ctx->params;
  if (p[P_IN_HI].real == p[P_IN_LO].real)
    return fdi_param_error(ctx, P_IN_HI, "in_hi must differ from in_lo");
  s->in_lo = p[P_IN_LO].real, s->out_lo = p[P_OUT_LO].real;
  s->gain = (p[P_OUT_HI].real - p[P_OUT_LO].real) / (p[P_IN_HI].real - p[P_IN_LO].real);
  s->lo = fmin(p[P_OUT_LO].real, p[P_OUT_HI].real),
  s->hi = fmax(p[P_OUT_LO].real, p[P_OUT_HI].real);
  s->bad_below = p[P_BAD_BELOW].real, s->bad_above = p[P_BAD_ABOVE].real;
  if (!(s->bad_above > s->bad_below))
    return fdi_param_error(ctx, P_BAD_ABOVE, "bad_above must exceed bad_below");
  s->clamp = p[P_CLAMP].integer != 0;
  s->last = s->out_lo;
  return FDI_OK;
}

static void scale_step(void *state, const fdi_io *io) {
  scale_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  fdi_signal *y = &io->out[0][0];
  if (!fdi_usable(u) || u->v < s->bad_below || u->v > s->bad_above) {
    *y = (fdi_signal){.v = s->last, .q = FDI_BAD};
    return;
  }
  double v = s->out_lo + (u->v - s->in_lo) * s->gain;
  uint8_t q = u->q;
  if (s->clamp && (v < s->lo || v > s->hi))
    v = fmin(fmax(v, s->lo), s->hi), q = fdi_worst(q, FDI_UNCERTAIN);
  fdi_set(y, v, q);
  if (y->q != FDI_BAD) s->last = y->v;
}

const fdi_block_type fdi_type_scale = {
    .name = "scale",
    .summary = "Linear scaling to engineering units, with live-zero fault detection (NAMUR NE 43)",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(scale_state),
    .init = scale_init,
    .step = scale_step,
};
