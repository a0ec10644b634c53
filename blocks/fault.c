/*
 * fault.* - sensor and actuator fault injectors. Each sits in a signal path, IN -> OUT, and is
 * healthy (OUT = IN) outside its active window [t_start, t_end):
 *
 *   fault.bias   OUT = IN + bias
 *   fault.gain   OUT = gamma * IN                      (calibration error)
 *   fault.drift  OUT = IN + rate * (t - t_start)       (incipient drift)
 *   fault.ramp_rel  OUT = IN * (1 + rate * (t - t_start)), rate in % per hour (seed 002's
 *                incipient faults: fouling, decalibration, an actuator slowing down; wired to a
 *                constant 1 it makes a growing factor for a plant's COMP_FLOW or TVA_LAG input)
 *   fault.stuck  OUT = IN(t_start^-) (mode hold) or `value` (mode value)
 *   fault.noise  OUT = IN + sigma * n(k),  n ~ N(0,1) from the run's seed and the instance name
 *
 * A faulty sensor reports GOOD, so OUT carries the quality of IN; a BAD or non-finite IN keeps
 * the last output and marks it BAD. The five share one module because they share their
 * parameters, state and quality handling; they differ only in the formula.
 */
#include "builtin.h"
#include "fdi/rng.h"
#include "timing.h"

typedef enum { F_BIAS, F_GAIN, F_DRIFT, F_RAMP_REL, F_STUCK, F_NOISE } fault_kind;

/* Parameter 0 is the magnitude, 1 and 2 the window; stuck has its mode as parameter 3. */
enum { P_MAG, P_T_START, P_T_END, P_MODE };

#define WINDOW_PARAMS(start_default)                                                               \
  [P_T_START] = {.name = "t_start",                                                                \
                 .kind = FDI_PARAM_REAL,                                                           \
                 .def = (start_default),                                                           \
                 .unit = "s",                                                                      \
                 .description = "fault onset"},                                                    \
  [P_T_END] = {.name = "t_end",                                                                    \
               .kind = FDI_PARAM_REAL,                                                             \
               .def = INFINITY,                                                                    \
               .unit = "s",                                                                        \
               .description = "end of the fault (healthy again from then)"}

static const fdi_param_desc bias_params[] = {
    FDI_REAL_PARAM(P_MAG, "bias", 0, "offset added to the signal", .required = 1),
    WINDOW_PARAMS(0.0),
};
static const fdi_param_desc gain_params[] = {
    FDI_REAL_PARAM(P_MAG, "gamma", 0, "calibration factor (0.98 = reads 2 % low)", .required = 1),
    WINDOW_PARAMS(0.0),
};
static const fdi_param_desc drift_params[] = {
    FDI_REAL_PARAM(P_MAG, "rate", 0, "drift rate, signal units per second", .required = 1,
                   .unit = "1/s"),
    WINDOW_PARAMS(0.0),
};
static const fdi_param_desc ramp_rel_params[] = {
    FDI_REAL_PARAM(P_MAG, "rate", 0,
                   "relative rate: per cent of the signal per hour (negative: falls)",
                   .required = 1, .unit = "%/h"),
    WINDOW_PARAMS(0.0),
};
static const char *const stuck_modes[] = {"hold", "value", 0};
static const fdi_param_desc stuck_params[] = {
    FDI_REAL_PARAM(P_MAG, "value", 0.0, "stuck value (mode value)"),
    WINDOW_PARAMS(0.0),
    FDI_ENUM_PARAM(P_MODE, "mode", "hold", stuck_modes,
                   "hold: freeze the last healthy value; value: read `value`"),
};
static const fdi_param_desc noise_params[] = {
    FDI_REAL_PARAM(P_MAG, "sigma", 0, "standard deviation of the added noise", .required = 1,
                   .limits = FDI_HAS_MIN, .min = 0.0),
    WINDOW_PARAMS(0.0),
};

static const fdi_port_desc inputs[] = {
    {.name = "IN", .description = "healthy signal"},
};
static const fdi_port_desc outputs[] = {
    {.name = "OUT", .description = "signal with the fault applied"},
};

typedef struct {
  fault_kind kind;
  double mag, t_start, t_end;
  int hold_last; /* stuck: freeze the last healthy value */
  double held;   /* stuck: last healthy value */
  uint8_t held_q;
  uint64_t seed;
  fdi_rng rng;
} fault_state;

static fdi_status fault_init(fault_state *s, fault_kind kind, fdi_init_ctx *ctx) {
  s->kind = kind;
  s->mag = ctx->params[P_MAG].real;
  s->t_start = ctx->params[P_T_START].real;
  s->t_end = ctx->params[P_T_END].real;
  s->hold_last = kind == F_STUCK && ctx->params[P_MODE].integer == 0;
  s->held = 0.0;
  s->held_q = FDI_BAD;
  s->seed = ctx->seed;
  fdi_rng_seed(&s->rng, s->seed);
  if (!(s->t_end > s->t_start))
    return fdi_param_error(ctx, P_T_END, "t_end (%g) must be after t_start (%g)", s->t_end,
                           s->t_start);
  return FDI_OK;
}

static void fault_reset(void *state) {
  fault_state *s = state;
  s->held = 0.0;
  s->held_q = FDI_BAD;
  fdi_rng_seed(&s->rng, s->seed);
}

static void fault_step(void *state, const fdi_io *io) {
  fault_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  fdi_signal *y = &io->out[0][0];
  int active = fdi_fault_active(io->t, s->t_start, s->t_end, io->dt);
  /* Draw every scan, active or not, so the noise sequence does not depend on the window. */
  double n = s->kind == F_NOISE ? fdi_rng_normal(&s->rng) : 0.0;
  if (s->kind == F_STUCK && active) {
    y->v = s->hold_last ? s->held : s->mag;
    y->q = s->hold_last ? s->held_q : FDI_GOOD;
    return;
  }
  if (!fdi_usable(u)) {
    y->q = FDI_BAD;
    return;
  }
  double v = u->v;
  if (active) {
    switch (s->kind) {
    case F_BIAS: v += s->mag; break;
    case F_GAIN: v *= s->mag; break;
    case F_DRIFT: v += s->mag * (io->t - s->t_start); break;
    case F_RAMP_REL: v *= 1.0 + s->mag / 100.0 / 3600.0 * (io->t - s->t_start); break;
    case F_NOISE: v += s->mag * n; break;
    case F_STUCK: break;
    }
  } else if (s->kind == F_STUCK) {
    s->held = u->v;
    s->held_q = u->q;
  }
  fdi_set(y, v, u->q);
}

#define FAULT_TYPE(ident, kind_, type_name, text, table)                                           \
  static fdi_status ident##_init(void *state, fdi_init_ctx *ctx) {                                 \
    return fault_init(state, kind_, ctx);                                                          \
  }                                                                                                \
  const fdi_block_type fdi_type_##ident = {                                                        \
      .name = type_name,                                                                           \
      .summary = text,                                                                             \
      .inputs = inputs,                                                                            \
      .n_inputs = FDI_COUNT(inputs),                                                               \
      .outputs = outputs,                                                                          \
      .n_outputs = FDI_COUNT(outputs),                                                             \
      .params = table,                                                                             \
      .n_params = FDI_COUNT(table),                                                                \
      .state_size = sizeof(fault_state),                                                           \
      .init = ident##_init,                                                                        \
      .step = fault_step,                                                                          \
      .reset = fault_reset,                                                                        \
  };

FAULT_TYPE(fault_bias, F_BIAS, "fault.bias", "Sensor fault: additive bias from t_start",
           bias_params)
FAULT_TYPE(fault_gain, F_GAIN, "fault.gain", "Sensor fault: calibration gain from t_start",
           gain_params)
FAULT_TYPE(fault_drift, F_DRIFT, "fault.drift", "Sensor fault: drift ramp from t_start",
           drift_params)
FAULT_TYPE(fault_ramp_rel, F_RAMP_REL, "fault.ramp_rel",
           "Incipient fault: relative ramp IN (1 + r (t - t_start)), r in %/h", ramp_rel_params)
FAULT_TYPE(fault_stuck, F_STUCK, "fault.stuck", "Sensor fault: stuck at a value from t_start",
           stuck_params)
FAULT_TYPE(fault_noise, F_NOISE, "fault.noise", "Additive Gaussian noise from a seeded generator",
           noise_params)
