/*
 * limit_alarm - HH, H, L and LL limit alarm conditions on a process value, per element of PV:
 *
 *   H  raised when PV > h,  cleared when PV < h - deadband      (HH likewise with hh)
 *   L  raised when PV < l,  cleared when PV > l + deadband      (LL likewise with ll)
 *
 * A limit left at its default (+inf for hh and h, -inf for l and ll) is not used. The deadband,
 * in the PV's units, keeps a noisy value near a limit from chattering; on- and off-delays belong
 * to the alarm block the conditions feed (docs/blocks/alarm.md). LEVEL is +2 (HH), +1 (H), 0,
 * -1 (L) or -2 (LL): the most severe condition raised. A BAD PV moves nothing: the conditions
 * hold, marked BAD (an alarm block then raises its bad-quality alarm), and INVALID is 1 (GOOD),
 * so the bad value can be wired to an alarm of its own.
 */
#include "builtin.h"

enum { P_WIDTH, P_HH, P_H, P_L, P_LL, P_DEADBAND };
enum { O_HH, O_H, O_L, O_LL, O_LEVEL, O_INVALID };

static const double plus_inf[] = {INFINITY}, minus_inf[] = {-INFINITY}, zero[] = {0.0};

#define LIMIT(id, nm, def, what)                                                                   \
  FDI_ONE_OR_N_PARAM(id, nm, def, 0, 0, 0, NULL, what, .tunable = FDI_TUNE_ENGINEER)

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_WIDTH, "width", 1, "number of process values",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 256),
    LIMIT(P_HH, "hh", plus_inf, "high-high limit (one, or one per PV; +inf: none)"),
    LIMIT(P_H, "h", plus_inf, "high limit (+inf: none)"),
    LIMIT(P_L, "l", minus_inf, "low limit (-inf: none)"),
    LIMIT(P_LL, "ll", minus_inf, "low-low limit (-inf: none)"),
    FDI_ONE_OR_N_PARAM(P_DEADBAND, "deadband", zero, FDI_HAS_MIN, 0.0, 0, NULL,
                       "a condition clears this far back inside its limit (PV units)",
                       .tunable = FDI_TUNE_ENGINEER),
};

static const fdi_port_desc inputs[] = {
    {.name = "PV", .width_param = "width", .description = "process values"},
};
static const fdi_port_desc outputs[] = {
    [O_HH] = {.name = "HH", .width_param = "width", .description = "1 while above hh"},
    [O_H] = {.name = "H", .width_param = "width", .description = "1 while above h"},
    [O_L] = {.name = "L", .width_param = "width", .description = "1 while below l"},
    [O_LL] = {.name = "LL", .width_param = "width", .description = "1 while below ll"},
    [O_LEVEL] = {.name = "LEVEL",
                 .width_param = "width",
                 .description = "+2 HH, +1 H, 0, -1 L, -2 LL: the most severe raised"},
    [O_INVALID] = {.name = "INVALID", .width_param = "width", .description = "1 while PV is BAD"},
};

typedef struct {
  int n;
  const fdi_param_value *p;
  uint8_t *on; /* 4 conditions per PV */
} limit_alarm_state;

static size_t limit_alarm_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  return 4 * (size_t)p[P_WIDTH].integer;
}

static void limit_alarm_reset(void *state) {
  limit_alarm_state *s = state;
  for (int i = 0; i < 4 * s->n; i++) s->on[i] = 0;
}

static fdi_status limit_alarm_init(void *state, fdi_init_ctx *ctx) {
  limit_alarm_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->n = (int)p[P_WIDTH].integer;
  s->p = p;
  s->on = ctx->extra;
  for (int k = P_HH; k <= P_DEADBAND; k++)
    if (fdi_param_one_or_n(ctx, k, s->n) != FDI_OK) return FDI_ERR_PARAM;
  for (int i = 0; i < s->n; i++) {
    double hh = fdi_param_elem(&p[P_HH], i), h = fdi_param_elem(&p[P_H], i);
    double l = fdi_param_elem(&p[P_L], i), ll = fdi_param_elem(&p[P_LL], i);
    if (isfinite(hh) && isfinite(h) && hh < h)
      return fdi_param_error(ctx, P_HH, "hh (%g) is below h (%g) for PV %d", hh, h, i);
    if (isfinite(ll) && isfinite(l) && ll > l)
      return fdi_param_error(ctx, P_LL, "ll (%g) is above l (%g) for PV %d", ll, l, i);
    if (isfinite(h) && isfinite(l) && l >= h)
      return fdi_param_error(ctx, P_L, "l (%g) is not below h (%g) for PV %d", l, h, i);
  }
  limit_alarm_reset(s);
  for (int i = 0; i < s->n; i++)
    for (int o = 0; o <= O_INVALID; o++) ctx->out[o][i] = (fdi_signal){.v = 0.0, .q = FDI_GOOD};
  return FDI_OK;
}

/* A limit or the deadband written while running: checked as init checks them (one value or
 * one per PV, the limits in order); the step reads them from the engine's parameters, so the
 * new value is in force from the next scan, and a raised condition clears by the new limit's
 * deadband rule. */
static fdi_status limit_alarm_retune(void *state, fdi_init_ctx *ctx, int changed) {
  (void)state, (void)changed;
  limit_alarm_state t;
  return limit_alarm_init(&t, ctx); /* its conditions in the scratch memory ctx gives */
}

/* One high (sign +1) or low (sign -1) condition with its deadband. */
static uint8_t judge(uint8_t on, double v, double limit, double deadband, double sign) {
  if (!isfinite(limit)) return 0;
  double x = sign * (v - limit); /* > 0 beyond the limit */
  /* ISA-18.2: raised beyond the limit, back to normal only once beyond the deadband (strictly:
   * at exactly limit - deadband it stays) */
  return on ? x >= -deadband : x > 0.0;
}

static void limit_alarm_step(void *state, const fdi_io *io) {
  limit_alarm_state *s = state;
  const fdi_param_value *p = s->p;
  for (int i = 0; i < s->n; i++) {
    const fdi_signal *pv = &io->in[0][i];
    uint8_t *on = &s->on[4 * i];
    int usable = fdi_usable(pv);
    if (usable) {
      double v = pv->v, db = fdi_param_elem(&p[P_DEADBAND], i);
      on[0] = judge(on[0], v, fdi_param_elem(&p[P_HH], i), db, 1.0);
      on[1] = judge(on[1], v, fdi_param_elem(&p[P_H], i), db, 1.0);
      on[2] = judge(on[2], v, fdi_param_elem(&p[P_L], i), db, -1.0);
      on[3] = judge(on[3], v, fdi_param_elem(&p[P_LL], i), db, -1.0);
    }
    uint8_t q = usable ? pv->q : (uint8_t)FDI_BAD;
    for (int k = 0; k < 4; k++) io->out[O_HH + k][i] = (fdi_signal){.v = on[k], .q = q};
    int level = on[0] ? 2 : on[1] ? 1 : on[3] ? -2 : on[2] ? -1 : 0;
    io->out[O_LEVEL][i] = (fdi_signal){.v = level, .q = q};
    io->out[O_INVALID][i] = (fdi_signal){.v = !usable, .q = FDI_GOOD};
  }
}

const fdi_block_type fdi_type_limit_alarm = {
    .name = "limit_alarm",
    .summary = "HH/H/L/LL limit alarm conditions with a deadband, and a bad-value condition",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(limit_alarm_state),
    .extra_size = limit_alarm_extra,
    .init = limit_alarm_init,
    .retune = limit_alarm_retune,
    .step = limit_alarm_step,
    .reset = limit_alarm_reset,
};
