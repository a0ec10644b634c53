/*
 * lq_servo - linear-quadratic state feedback with integral action (an LQ servo), for plants
 * whose state is measured (Y = the state in output units):
 *
 *   e(k)   = Y(k) - SP(k)
 *   U(k)   = sat( u_op - Kx (Y(k) - y_op) - Ki z(k) )
 *   z(k+1) = z(k) + Ts e(k)           for the outputs `integrate` selects, and only while no
 *                                     element of U saturates (anti-windup)
 *
 * A plant with fewer inputs than outputs can hold only as many outputs at their setpoints as it
 * has inputs (the three-tank: h1 and h3 with two pumps); the others follow.
 * Kx and Ki (nu x ny, row-major) come from the config; scripts/lq_design.py computes them for
 * the plant linearised at the operating point (docs/plants.md). SP defaults to y_op when left
 * unconnected. A BAD or non-finite Y or SP element holds U and z and marks U UNCERTAIN: the
 * last command stays valid for the actuator, but no new one is computed from a bad measurement.
 * So does a Y outside [y_lo, y_hi], the outputs' engineering range (a level above the tank's
 * top); an SP element outside it (1000 mm for a 620 mm tank) is not taken, the last one in range
 * is kept (y_op before any). A finite glitch so never reaches the integrators, which conditional
 * integration alone does not keep from winding (they moved wherever a step did not push a
 * saturated command further).
 */
#include <string.h>

#include "builtin.h"

enum { P_Y_OP, P_U_OP, P_KX, P_KI, P_INTEGRATE, P_U_MIN, P_U_MAX, P_Y_LO, P_Y_HI };

static const double no_min[] = {-INFINITY}, no_max[] = {INFINITY}, all_outputs[] = {1.0};

static const fdi_param_desc params[] = {
    [P_Y_OP] = {.name = "y_op",
                .kind = FDI_PARAM_REAL_ARRAY,
                .required = 1,
                .min_len = 1,
                .description = "operating point of the measured outputs (sets the Y width)"},
    [P_U_OP] = {.name = "u_op",
                .kind = FDI_PARAM_REAL_ARRAY,
                .required = 1,
                .min_len = 1,
                .description = "inputs at the operating point (sets the U width)"},
    [P_KX] = {.name = "kx",
              .kind = FDI_PARAM_REAL_ARRAY,
              .required = 1,
              .min_len = 1,
              .description = "state-feedback gain, nu x ny, row-major"},
    [P_KI] = {.name = "ki",
              .kind = FDI_PARAM_REAL_ARRAY,
              .required = 1,
              .min_len = 1,
              .description = "integral gain, nu x ny, row-major"},
    FDI_ONE_OR_N_PARAM(P_INTEGRATE, "integrate", all_outputs, FDI_HAS_MIN | FDI_HAS_MAX, 0.0, 1.0,
                       NULL, "1 for each output with integral action, 0 without (one value: all)"),
    FDI_ONE_OR_N_PARAM(P_U_MIN, "u_min", no_min, 0, 0, 0, NULL,
                       "lower limit of U: one value, or one per input"),
    FDI_ONE_OR_N_PARAM(P_U_MAX, "u_max", no_max, 0, 0, 0, NULL,
                       "upper limit of U: one value, or one per input"),
    FDI_ONE_OR_N_PARAM(P_Y_LO, "y_lo", no_min, 0, 0, 0, NULL,
                       "engineering range of Y and SP, low end: one value, or one per output "
                       "(outside it: BAD, U and Z held)"),
    FDI_ONE_OR_N_PARAM(P_Y_HI, "y_hi", no_max, 0, 0, 0, NULL,
                       "engineering range of Y and SP, high end: one value, or one per output"),
};

static const fdi_port_desc inputs[] = {
    {.name = "Y", .width_param = "y_op", .description = "measured outputs (the state)"},
    {.name = "SP", .width_param = "y_op", .optional = 1, .description = "setpoints (default y_op)"},
};
static const fdi_port_desc outputs[] = {
    {.name = "U", .width_param = "u_op", .description = "plant inputs"},
    {.name = "Z", .width_param = "y_op", .description = "integrated error, for monitoring"},
};

enum { MAX_DIM = 16 };

typedef struct {
  int ny, nu;
  const double *y_op, *u_op, *kx, *ki;
  const fdi_param_value *u_min, *u_max, *integrate; /* one value, or one per element */
  const fdi_param_value *y_lo, *y_hi;
  double sp_last[MAX_DIM]; /* the last SP in range, per element */
  double z[MAX_DIM];
} lq_state;

static fdi_status lq_init(void *state, fdi_init_ctx *ctx) {
  lq_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->ny = p[P_Y_OP].len;
  s->nu = p[P_U_OP].len;
  if (s->ny > MAX_DIM) return fdi_param_error(ctx, P_Y_OP, "at most %d outputs", MAX_DIM);
  if (s->nu > MAX_DIM) return fdi_param_error(ctx, P_U_OP, "at most %d inputs", MAX_DIM);
  int need = s->nu * s->ny;
  if (p[P_KX].len != need)
    return fdi_param_error(ctx, P_KX, "has %d elements; nu x ny = %d x %d needs %d", p[P_KX].len,
                           s->nu, s->ny, need);
  if (p[P_KI].len != need)
    return fdi_param_error(ctx, P_KI, "has %d elements; nu x ny = %d x %d needs %d", p[P_KI].len,
                           s->nu, s->ny, need);
  fdi_status st;
  if ((st = fdi_param_one_or_n(ctx, P_INTEGRATE, s->ny)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_U_MIN, s->nu)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_U_MAX, s->nu)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_Y_LO, s->ny)) != FDI_OK ||
      (st = fdi_param_one_or_n(ctx, P_Y_HI, s->ny)) != FDI_OK)
    return st;
  s->y_lo = &p[P_Y_LO];
  s->y_hi = &p[P_Y_HI];
  for (int i = 0; i < s->ny; i++)
    if (!(fdi_param_elem(s->y_hi, i) > fdi_param_elem(s->y_lo, i)))
      return fdi_param_error(ctx, P_Y_HI, "y_hi[%d] must exceed y_lo", i);
  s->integrate = &p[P_INTEGRATE];
  s->y_op = p[P_Y_OP].array;
  s->u_op = p[P_U_OP].array;
  s->kx = p[P_KX].array;
  s->ki = p[P_KI].array;
  s->u_min = &p[P_U_MIN];
  s->u_max = &p[P_U_MAX];
  for (int j = 0; j < s->nu; j++) {
    double lo = fdi_param_elem(s->u_min, j), hi = fdi_param_elem(s->u_max, j);
    if (!(hi > lo)) return fdi_param_error(ctx, P_U_MAX, "u_max[%d] must exceed u_min", j);
    ctx->out[0][j] = (fdi_signal){.v = fmin(fmax(s->u_op[j], lo), hi), .q = FDI_BAD};
  }
  memset(s->z, 0, sizeof s->z);
  for (int i = 0; i < s->ny; i++) s->sp_last[i] = s->y_op[i];
  return FDI_OK;
}

static void lq_reset(void *state) {
  lq_state *s = state;
  memset(s->z, 0, sizeof s->z);
  for (int i = 0; i < s->ny; i++) s->sp_last[i] = s->y_op[i];
}

/* The unclamped command u_j for integrator states z. */
static double control(const lq_state *s, const fdi_signal *y, const double *z, int j) {
  double v = s->u_op[j];
  for (int i = 0; i < s->ny; i++)
    v -= s->kx[j * s->ny + i] * (y[i].v - s->y_op[i]) + s->ki[j * s->ny + i] * z[i];
  return v;
}

/* Every element within the engineering range. */
static int in_range(const lq_state *s, const fdi_signal *x) {
  for (int i = 0; i < s->ny; i++)
    if (!(x[i].v >= fdi_param_elem(s->y_lo, i) && x[i].v <= fdi_param_elem(s->y_hi, i))) return 0;
  return 1;
}

static void lq_step(void *state, const fdi_io *io) {
  lq_state *s = state;
  const fdi_signal *y = io->in[0], *sp = io->in[1];
  int have_sp = io->in_connected[1];
  uint8_t q = FDI_GOOD, qs = FDI_GOOD;
  if (!fdi_all_usable(y, s->ny, &q) || (have_sp && !fdi_all_usable(sp, s->ny, &qs)) ||
      !in_range(s, y)) {
    for (int j = 0; j < s->nu; j++) io->out[0][j].q = FDI_UNCERTAIN;
    for (int i = 0; i < s->ny; i++) io->out[1][i].q = FDI_UNCERTAIN;
    return;
  }
  q = fdi_worst(q, qs);
  for (int i = 0; have_sp && i < s->ny; i++)
    if (sp[i].v >= fdi_param_elem(s->y_lo, i) && sp[i].v <= fdi_param_elem(s->y_hi, i))
      s->sp_last[i] = sp[i].v;
  double u[MAX_DIM], excess[MAX_DIM];
  int saturated = 0;
  for (int j = 0; j < s->nu; j++) {
    double v = control(s, y, s->z, j), lo = fdi_param_elem(s->u_min, j),
           hi = fdi_param_elem(s->u_max, j);
    excess[j] = fmax(0.0, fmax(lo - v, v - hi));
    saturated |= excess[j] > 0.0;
    u[j] = fmin(fmax(v, lo), hi);
  }
  for (int j = 0; j < s->nu; j++) fdi_set(&io->out[0][j], u[j], q);
  /* Anti-windup by conditional integration: the integrators move unless a command is on a
   * limit and the step would push it further beyond. A step that brings a saturated command
   * back is taken, so a wound-up integrator (a setpoint glitch) unwinds once the error turns. */
  double z[MAX_DIM];
  for (int i = 0; i < s->ny; i++)
    z[i] = s->z[i] +
           (fdi_param_elem(s->integrate, i) != 0.0 ? io->dt * (y[i].v - s->sp_last[i]) : 0.0);
  int take = 1;
  for (int j = 0; j < s->nu && saturated && take; j++) {
    double v = control(s, y, z, j), lo = fdi_param_elem(s->u_min, j),
           hi = fdi_param_elem(s->u_max, j);
    take = fmax(0.0, fmax(lo - v, v - hi)) <= excess[j];
  }
  for (int i = 0; i < s->ny && take; i++)
    if (isfinite(z[i])) s->z[i] = z[i];
  for (int i = 0; i < s->ny; i++) fdi_set(&io->out[1][i], s->z[i], q);
}

const fdi_block_type fdi_type_lq_servo = {
    .name = "lq_servo",
    .summary = "LQ state feedback with integral action and anti-windup",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(lq_state),
    .init = lq_init,
    .step = lq_step,
    .reset = lq_reset,
};
