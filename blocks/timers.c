/*
 * timers - IEC 61131-3's TON, TOF and TP, preset PT in seconds, elapsed time ET counted in task
 * periods (the scan of the rising edge has ET = 0, the next one period, ...):
 *   ton  Q rises once IN has been TRUE for PT; IN FALSE: Q = 0, ET = 0 (a pulse shorter than PT
 *        never reaches Q);
 *   tof  Q = 1 while IN is TRUE and for PT after it falls; ET counts from the falling edge, and
 *        IN TRUE again restarts (Q stays 1);
 *   tp   a rising edge of IN while no pulse runs starts a pulse of exactly PT (Q = 1 while
 *        ET < PT; edges during it are ignored); ET holds PT while IN stays TRUE, 0 once FALSE.
 * A BAD IN freezes the timer (ET stands still) and marks Q and ET BAD (logic.h).
 */
#include "builtin.h"
#include "logic.h"

enum { P_PT };
enum { O_Q, O_ET };
enum { T_ON, T_OFF, T_PULSE };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_PT, "PT", 0, "preset time", .required = 1, .limits = FDI_HAS_MIN, .min = 0.0,
                   .unit = "s"),
};
static const fdi_port_desc inputs[] = {{.name = "IN", .description = "boolean input"}};
static const fdi_port_desc outputs[] = {
    [O_Q] = {.name = "Q", .description = "timer output, 0 or 1"},
    [O_ET] = {.name = "ET", .unit = "s", .description = "elapsed time, at most PT"},
};

typedef struct {
  double pt, et;
  int running, q, last_in;
} timer_state;

static fdi_status timer_init(void *state, fdi_init_ctx *ctx) {
  timer_state *s = state;
  *s = (timer_state){.pt = ctx->params[P_PT].real};
  return FDI_OK;
}

static void timer_reset(void *state) {
  timer_state *s = state;
  *s = (timer_state){.pt = s->pt};
}

/* Elapsed time after one more period, within PT (PT reached to 1e-9 s counts as reached). */
static double advance(double et, double dt, double pt) {
  et += dt;
  return et >= pt - 1e-9 ? pt : et;
}

static void timer_eval(timer_state *s, const fdi_io *io, int kind) {
  const fdi_signal *u = &io->in[0][0];
  if (!fdi_usable(u)) {
    io->out[O_Q][0].q = io->out[O_ET][0].q = FDI_BAD;
    return;
  }
  int in = fdi_true(u), rising = in && !s->last_in, falling = !in && s->last_in;
  switch (kind) {
  case T_ON:
    if (!in) {
      s->et = 0.0, s->running = 0;
    } else if (rising) {
      s->et = 0.0, s->running = 1;
    } else if (s->running) {
      s->et = advance(s->et, io->dt, s->pt);
    }
    s->q = in && s->et >= s->pt;
    break;
  case T_OFF:
    if (in) {
      s->et = 0.0, s->running = 0, s->q = 1;
    } else if (falling) {
      s->et = 0.0, s->running = 1;
    } else if (s->running) {
      s->et = advance(s->et, io->dt, s->pt);
    }
    if (!in) s->q = s->running && s->et < s->pt;
    break;
  default: /* T_PULSE */
    if (s->running) {
      s->et = advance(s->et, io->dt, s->pt);
      if (s->et >= s->pt) s->running = 0;
    } else if (rising) {
      s->et = 0.0, s->running = s->pt > 0.0;
    } else if (!in) {
      s->et = 0.0;
    }
    s->q = s->running;
  }
  s->last_in = in;
  fdi_set_bool(&io->out[O_Q][0], s->q, u->q);
  io->out[O_ET][0] = (fdi_signal){.v = s->et, .q = u->q};
}

static void ton_step(void *state, const fdi_io *io) { timer_eval(state, io, T_ON); }
static void tof_step(void *state, const fdi_io *io) { timer_eval(state, io, T_OFF); }
static void tp_step(void *state, const fdi_io *io) { timer_eval(state, io, T_PULSE); }

#define TIMER_TYPE(id, nm, sum, stepfn)                                                            \
  const fdi_block_type id = {.name = nm,                                                           \
                             .summary = sum,                                                       \
                             .inputs = inputs,                                                     \
                             .n_inputs = FDI_COUNT(inputs),                                        \
                             .outputs = outputs,                                                   \
                             .n_outputs = FDI_COUNT(outputs),                                      \
                             .params = params,                                                     \
                             .n_params = FDI_COUNT(params),                                        \
                             .state_size = sizeof(timer_state),                                    \
                             .init = timer_init,                                                   \
                             .step = stepfn,                                                       \
                             .reset = timer_reset}

TIMER_TYPE(fdi_type_ton, "ton", "IEC on-delay timer TON", ton_step);
TIMER_TYPE(fdi_type_tof, "tof", "IEC off-delay timer TOF", tof_step);
TIMER_TYPE(fdi_type_tp, "tp", "IEC pulse timer TP", tp_step);
