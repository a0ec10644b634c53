/*
 * integrator - a totaliser: OUT accumulates k IN dt, by the trapezoidal rule (exact for an input
 * linear between samples) or the rectangle rule (IN held over the period), with
 *   RESET >= 0.5  OUT = initial (and the next scan starts afresh from it),
 *   HOLD >= 0.5   OUT frozen, IN not counted;
 * optional limits lo, hi (a batch quantity cannot go negative, a tank cannot overfill): OUT is
 * clamped and LIMITED says so. A BAD input is not counted: OUT holds, marked UNCERTAIN (a
 * totaliser that missed samples is no longer exact), until RESET.
 */
#include "builtin.h"

enum { P_K, P_INITIAL, P_METHOD, P_LO, P_HI };
enum { I_IN, I_RESET, I_HOLD };
enum { O_OUT, O_LIMITED };

static const char *const methods[] = {"trapezoid", "rectangle", 0};

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_K, "k", 1.0, "gain (e.g. 1/3600 for a flow per hour totalised in seconds)"),
    FDI_REAL_PARAM(P_INITIAL, "initial", 0.0, "OUT at the start and after RESET"),
    FDI_ENUM_PARAM(P_METHOD, "method", "trapezoid", methods,
                   "trapezoid (exact for a ramp) or rectangle (IN held)"),
    FDI_REAL_PARAM(P_LO, "lo", -INFINITY, "low limit of OUT (default: none)"),
    FDI_REAL_PARAM(P_HI, "hi", INFINITY, "high limit of OUT (default: none)"),
};

static const fdi_port_desc inputs[] = {
    [I_IN] = {.name = "IN", .description = "rate to integrate"},
    [I_RESET] = {.name = "RESET", .optional = 1, .description = ">= 0.5: OUT = initial"},
    [I_HOLD] = {.name = "HOLD", .optional = 1, .description = ">= 0.5: freeze OUT"},
};
static const fdi_port_desc outputs[] = {
    [O_OUT] = {.name = "OUT", .description = "the total"},
    [O_LIMITED] = {.name = "LIMITED", .description = "-1 at lo, +1 at hi, 0 between"},
};

typedef struct {
  double k, initial, lo, hi, dt;
  double out, prev; /* total; last counted input */
  int trapezoid, have_prev;
  uint8_t q; /* UNCERTAIN once a sample was missed, until RESET */
} integrator_state;

static void restart(integrator_state *s) {
  s->out = s->initial;
  s->have_prev = 0;
  s->q = FDI_GOOD;
}

static fdi_status integrator_init(void *state, fdi_init_ctx *ctx) {
  integrator_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->k = p[P_K].real, s->initial = p[P_INITIAL].real;
  s->lo = p[P_LO].real, s->hi = p[P_HI].real, s->dt = ctx->dt;
  s->trapezoid = p[P_METHOD].integer == 0;
  if (!(s->hi > s->lo)) return fdi_param_error(ctx, P_HI, "hi must exceed lo");
  if (s->initial < s->lo || s->initial > s->hi)
    return fdi_param_error(ctx, P_INITIAL, "initial = %g is outside [lo, hi]", s->initial);
  restart(s);
  return FDI_OK;
}

static void integrator_reset(void *state) { restart(state); }

static int on(const fdi_io *io, int port) {
  return io->in_connected[port] && fdi_usable(&io->in[port][0]) && io->in[port][0].v >= 0.5;
}

static void integrator_step(void *state, const fdi_io *io) {
  integrator_state *s = state;
  const fdi_signal *u = &io->in[I_IN][0];
  if (on(io, I_RESET)) {
    restart(s);
  } else if (on(io, I_HOLD)) {
    s->have_prev = 0; /* the held time is not counted: the next sample starts afresh */
  } else if (!fdi_usable(u)) {
    s->have_prev = 0, s->q = FDI_UNCERTAIN;
  } else {
    /* trapezoid: the area since the last counted sample; the first sample after a start,
     * reset or gap opens the next interval */
    double area =
        s->trapezoid ? (s->have_prev ? 0.5 * (s->prev + u->v) * s->dt : 0.0) : u->v * s->dt;
    double next = fmin(fmax(s->out + s->k * area, s->lo), s->hi);
    if (isfinite(next)) s->out = next;
    s->prev = u->v, s->have_prev = 1;
    s->q = fdi_worst(s->q, u->q);
  }
  io->out[O_OUT][0] = (fdi_signal){.v = s->out, .q = s->q};
  io->out[O_LIMITED][0] = (fdi_signal){.v = s->out <= s->lo   ? -1.0
                                            : s->out >= s->hi ? 1.0
                                                              : 0.0,
                                       .q = s->q};
}

const fdi_block_type fdi_type_integrator = {
    .name = "integrator",
    .summary = "Integrator / totaliser (trapezoid or rectangle) with reset, hold and limits",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(integrator_state),
    .init = integrator_init,
    .step = integrator_step,
    .reset = integrator_reset,
};
