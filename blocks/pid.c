/*
 * pid - the PID controller as a DCS engineer configures it (Astrom and Hagglund, Advanced PID
 * Control, 2006, chapter 3; docs/blocks/pid.md).
 *
 * Forms, with e = SP - PV (action reverse; direct: PV - SP) and setpoint weights b, c:
 *   isa       u = K [ (b SP - PV) + 1/Ti int e dt + Td d/dt (c SP - PV)_f ]
 *   parallel  u = K (b SP - PV) + Ki int e dt + Kd d/dt (c SP - PV)_f
 * (the parallel gains are kp = K, ki = Ki, kd = Kd; isa's are kp = K, ki = K / Ti, kd = K Td).
 * The derivative acts on c SP - PV (c = 0: on PV alone, no kick on a setpoint step) through a
 * first-order filter Tf = Td / N (or the parameter Tf), by backward difference:
 *   D(k) = Tf / (Tf + Ts) D(k-1) + kd / (Tf + Ts) [ed(k) - ed(k-1)]
 * v = P + I + D + ff_gain FF; OUT = v clamped to [out_min, out_max] and to out_rate per second.
 * The integral, forward: I(k+1) = I(k) + ki Ts e(k) + aw, with anti-windup
 *   back_calculation  aw = Ts / Tt (OUT - v): the integral is pulled back while OUT is limited
 *                     (Tt default: sqrt(Ti Td), or Ti for a PI);
 *   conditional       aw = 0, and no integration while OUT is limited and e pushes further;
 *   none              aw = 0 (for comparison: the integral winds up).
 *
 * Modes, setpoint and limits are pfc's (loop_mode.h): MAN, AUTO, CAS with shedding, IMAN while
 * a slave does not follow (BKCAL_IN UNCERTAIN). Whenever OUT does not come from the law (MAN,
 * IMAN, output tracking with TRK_IN >= 0.5, the first good scan after a bad PV), the integral
 * is set to OUT - P - D - FF, so the law takes over from the OUT applied without a bump.
 * BKCAL_IN GOOD and not the OUT sent (a slave limited) counts as OUT limited for the anti-windup.
 * BKCAL_OUT: SP_USED while OUT is the law's own, else the setpoint whose law would give the OUT
 * applied (for a master's back-calculation); GOOD in CAS, UNCERTAIN otherwise.
 *
 * The integral starts at out0 (the operating point, a P-only controller's bias).
 * A BAD PV holds OUT (UNCERTAIN) with the integral and filter frozen, or drops to MAN (bad_pv =
 * manual); a non-finite result never reaches the state.
 */
#include <string.h>

#include "builtin.h"
#include "loop_mode.h"

enum {
  P_FORM,
  P_ACTION,
  P_K,
  P_TI,
  P_TD,
  P_KI,
  P_KD,
  P_N,
  P_TF,
  P_B,
  P_C,
  P_OUT_MIN,
  P_OUT_MAX,
  P_RATE,
  P_AW,
  P_TT,
  P_FF_GAIN,
  P_OUT0,
  P_MODE,
  P_SP,
  P_PV_TRACK,
  P_BAD_PV,
  P_PV_LO,
  P_PV_HI,
  P_SP_LO,
  P_SP_HI,
  P_MAN_OUT
};
enum { I_PV, I_SP, I_CAS, I_MODE, I_MAN, I_FF, I_BKCAL, I_TRK_VAL, I_TRK_IN };
enum { O_OUT, O_SP, O_MODE, O_BKCAL, O_ERR, O_LIMITED };
enum { AW_BACK, AW_COND, AW_NONE };

static const char *const forms[] = {"isa", "parallel", 0};
static const char *const actions[] = {"reverse", "direct", 0};
static const char *const windups[] = {"back_calculation", "conditional", "none", 0};

static const fdi_param_desc params[] = {
    FDI_ENUM_PARAM(P_FORM, "form", "isa", forms,
                   "isa: K (e + 1/Ti int e + Td de/dt); parallel: K e + Ki int e + Kd de/dt"),
    FDI_ENUM_PARAM(P_ACTION, "action", "reverse", actions,
                   "reverse: e = SP - PV (OUT rises when PV is low); direct: PV - SP"),
    FDI_REAL_PARAM(P_K, "K", 1.0, "proportional gain (controller gain Kc)", .limits = FDI_HAS_MIN,
                   .min = 0.0, .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_TI, "Ti", 0.0, "isa: integral time (0: no integral action)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_TD, "Td", 0.0, "isa: derivative time (0: none)", .limits = FDI_HAS_MIN,
                   .min = 0.0, .unit = "s", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_KI, "Ki", 0.0, "parallel: integral gain", .limits = FDI_HAS_MIN, .min = 0.0,
                   .unit = "1/s", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_KD, "Kd", 0.0, "parallel: derivative gain", .limits = FDI_HAS_MIN, .min = 0.0,
                   .unit = "s", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_N, "N", 10.0, "derivative filter: Tf = Td / N (parallel: Kd / (K N))",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_TF, "Tf", 0.0, "derivative filter time constant (0: from N)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_B, "b", 1.0, "setpoint weight of the proportional term",
                   .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_C, "c", 0.0, "setpoint weight of the derivative term (0: derivative on PV)",
                   .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_OUT_MIN, "out_min", 0.0, "OUT low limit", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_OUT_MAX, "out_max", 100.0, "OUT high limit", .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_RATE, "out_rate", 0.0, "OUT rate limit, units per second (0: none)",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "1/s", .tunable = FDI_TUNE_ENGINEER),
    FDI_ENUM_PARAM(P_AW, "antiwindup", "back_calculation", windups,
                   "back_calculation (tracking time Tt), conditional integration, or none"),
    FDI_REAL_PARAM(
        P_TT, "Tt", 0.0,
        "back-calculation tracking time (0: sqrt(Ti Td), or Ti for a PI); at least the task period",
        .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_FF_GAIN, "ff_gain", 1.0,
                   "feedforward: ff_gain x FF is added to OUT before the limits",
                   .tunable = FDI_TUNE_ENGINEER),
    FDI_REAL_PARAM(P_OUT0, "out0", 0.0,
                   "operating point: OUT before the first scan and the integral's start (OUT(0) = "
                   "out0 + P + D)"),
    [P_MODE] = FDI_LOOP_PARAM_MODE,
    [P_SP] = FDI_LOOP_PARAM_SP,
    [P_PV_TRACK] = FDI_LOOP_PARAM_PV_TRACKING,
    [P_BAD_PV] = FDI_LOOP_PARAM_BAD_PV,
    [P_PV_LO] = FDI_LOOP_PARAM_PV_LO,
    [P_PV_HI] = FDI_LOOP_PARAM_PV_HI,
    [P_SP_LO] = FDI_LOOP_PARAM_SP_LO,
    [P_SP_HI] = FDI_LOOP_PARAM_SP_HI,
    [P_MAN_OUT] = FDI_LOOP_PARAM_MAN_OUT,
};

static const fdi_port_desc inputs[] = {
    [I_PV] = {.name = "PV", .description = "process value"},
    [I_SP] = FDI_LOOP_IN_SP,
    [I_CAS] = FDI_LOOP_IN_CAS,
    [I_MODE] = FDI_LOOP_IN_MODE,
    [I_MAN] = FDI_LOOP_IN_MAN,
    [I_FF] = {.name = "FF", .optional = 1, .description = "feedforward, added as ff_gain x FF"},
    [I_BKCAL] = {.name = "BKCAL_IN",
                 .optional = 1,
                 .description = "what the previous OUT achieved downstream (a slave's BKCAL_OUT "
                                "through a unit delay); UNCERTAIN: the slave does not follow"},
    [I_TRK_VAL] = {.name = "TRK_VAL", .optional = 1, .description = "output tracking value"},
    [I_TRK_IN] = {.name = "TRK_IN",
                  .optional = 1,
                  .description = ">= 0.5: OUT = TRK_VAL (clamped), the integral follows"},
};
static const fdi_port_desc outputs[] = {
    [O_OUT] = {.name = "OUT", .description = "controller output"},
    [O_SP] = FDI_LOOP_OUT_SP,
    [O_MODE] = FDI_LOOP_OUT_MODE,
    [O_BKCAL] = {.name = "BKCAL_OUT",
                 .description = "the setpoint the applied OUT answers (for a master's "
                                "BKCAL_IN); UNCERTAIN unless in CAS"},
    [O_ERR] = {.name = "ERR", .description = "control error SP - PV (direct: PV - SP)"},
    [O_LIMITED] = {.name = "LIMITED", .description = "-1 OUT at a low limit, +1 high, 0 free"},
};

typedef struct {
  fdi_loop loop;
  double kp, ki, kd, ad, bd, b, c, sign, aw_gain, ff_gain, Ts;
  int aw;
  double I, D, ed_prev, out; /* integral, filtered derivative, last c SP - PV, last OUT */
  double out0;
  int have_ed;  /* ed_prev holds a good sample */
  int resync;   /* the next law scan starts from OUT (after a hold) */
  int last_law; /* the last OUT came from the law */
} pid_state;

static fdi_status pid_init(void *state, fdi_init_ctx *ctx) {
  pid_state *s = state;
  const fdi_param_value *p = ctx->params;
  double Ts = ctx->dt;
  memset(s, 0, sizeof *s);
  int parallel = p[P_FORM].integer == 1;
  double K = p[P_K].real;
  if (parallel) {
    s->kp = K, s->ki = p[P_KI].real, s->kd = p[P_KD].real;
    if (p[P_TI].real > 0.0 || p[P_TD].real > 0.0)
      return fdi_param_error(ctx, p[P_TI].real > 0.0 ? P_TI : P_TD,
                             "Ti and Td belong to the isa form; the parallel form takes Ki and Kd");
  } else {
    if (p[P_KI].real > 0.0 || p[P_KD].real > 0.0)
      return fdi_param_error(ctx, p[P_KI].real > 0.0 ? P_KI : P_KD,
                             "Ki and Kd belong to the parallel form; the isa form takes Ti and Td");
    s->kp = K, s->ki = p[P_TI].real > 0.0 ? K / p[P_TI].real : 0.0, s->kd = K * p[P_TD].real;
  }
  if (s->kp == 0.0 && s->ki == 0.0 && s->kd == 0.0)
    return fdi_param_error(ctx, P_K, "no action: K, the integral and the derivative are all 0");
  double Td = s->kp > 0.0 ? s->kd / s->kp : 0.0, Tf = p[P_TF].real;
  if (!(Tf > 0.0) && s->kd > 0.0) {
    if (!(Td > 0.0))
      return fdi_param_error(ctx, P_TF, "a derivative without proportional gain needs Tf");
    Tf = Td / p[P_N].real;
  }
  s->ad = Tf / (Tf + Ts);
  s->bd = s->kd / (Tf + Ts);
  s->b = p[P_B].real, s->c = p[P_C].real;
  s->sign = p[P_ACTION].integer == 1 ? -1.0 : 1.0;
  s->aw = (int)p[P_AW].integer;
  double Ti = s->ki > 0.0 && s->kp > 0.0 ? s->kp / s->ki : 0.0, Tt = p[P_TT].real;
  if (!(Tt > 0.0) && s->aw == AW_BACK && s->ki > 0.0 && !(Ti > 0.0))
    return fdi_param_error(ctx, P_TT,
                           "an integral without proportional gain needs Tt for "
                           "back_calculation");
  if (!(Tt > 0.0)) Tt = Td > 0.0 && Ti > 0.0 ? sqrt(Ti * Td) : Ti > 0.0 ? Ti : 1.0;
  if (Tt < Ts) Tt = Ts; /* a tracking time below the period would overshoot the correction */
  s->aw_gain = Ts / Tt;
  s->ff_gain = p[P_FF_GAIN].real;
  s->Ts = Ts;
  if (!(p[P_OUT_MAX].real > p[P_OUT_MIN].real))
    return fdi_param_error(ctx, P_OUT_MAX, "out_max must exceed out_min");
  fdi_loop_init(&s->loop, p[P_MODE].integer, p[P_PV_TRACK].integer, p[P_BAD_PV].integer,
                p[P_SP].real, p[P_OUT_MIN].real, p[P_OUT_MAX].real, p[P_RATE].real, Ts);
  fdi_status rs = fdi_loop_init_ranges(&s->loop, ctx, P_PV_LO); /* PV_LO .. SP_HI in order */
  if (rs != FDI_OK) return rs;
  s->out = p[P_OUT0].real;
  if (s->out < s->loop.out_min || s->out > s->loop.out_max)
    return fdi_param_error(ctx, P_OUT0, "out0 = %g is outside [out_min, out_max]", s->out);
  s->out0 = s->I = s->out; /* the integral starts as the bias: OUT(0) = out0 + P + D */
  ctx->out[O_OUT][0] = (fdi_signal){.v = s->out, .q = FDI_GOOD};
  return FDI_OK;
}

/* A tuning, limit, setpoint or mode written while running: the gains and filters as init makes
 * them from the new parameters, the integral kept; after a tuning change the next law scan
 * starts from the OUT applied (the resync of a return to AUTO), so that a new K, Ti or Td does
 * not kick OUT. */
static fdi_status pid_retune(void *state, fdi_init_ctx *ctx, int changed) {
  pid_state *s = state, t;
  if (changed == P_MAN_OUT) return fdi_loop_write_manual(&s->loop, ctx, P_MAN_OUT);
  fdi_status st = pid_init(&t, ctx);
  if (st != FDI_OK) return st;
  s->kp = t.kp, s->ki = t.ki, s->kd = t.kd, s->ad = t.ad, s->bd = t.bd, s->b = t.b, s->c = t.c;
  s->aw_gain = t.aw_gain, s->ff_gain = t.ff_gain;
  fdi_loop_retune(&s->loop, &t.loop, changed == P_SP, changed == P_MODE);
  /* a new setpoint acts as a wired one does (the b weighting decides its kick); a mode has its
   * own bumpless transfer */
  if (changed != P_SP && changed != P_MODE) s->resync = 1;
  return FDI_OK;
}

static void pid_reset(void *state) {
  pid_state *s = state;
  fdi_loop_reset(&s->loop);
  s->I = s->out = s->out0;
  s->D = 0.0;
  s->have_ed = s->resync = s->last_law = 0;
}

static const fdi_signal *wired(const fdi_io *io, int port) {
  return io->in_connected[port] ? &io->in[port][0] : NULL;
}

static void pid_step(void *state, const fdi_io *io) {
  pid_state *s = state;
  fdi_loop *l = &s->loop;
  const fdi_signal *pv = &io->in[I_PV][0], *bkcal = wired(io, I_BKCAL);
  if (bkcal && !fdi_loop_bkcal_ok(l, bkcal)) bkcal = NULL; /* implausible: as if unwired */
  int pv_ok = fdi_loop_pv_ok(l, pv);
  double sp =
      fdi_loop_begin(l, wired(io, I_MODE), wired(io, I_SP), wired(io, I_CAS), bkcal, pv, pv_ok);
  if (pv_ok) {
    /* Plausibility derived from the tuning: an error whose proportional, integral and
     * derivative effect in one scan is more than FDI_LOOP_PLAUSIBLE_SPANS output spans is a
     * glitch, not a process: BAD for the law, the integral and the derivative filter, so that
     * no finite burst leaves the loop wound up. */
    double e_try = s->sign * (sp - pv->v), gain = s->kp + s->ki * s->Ts + s->bd;
    if (!(fabs(e_try) * gain <= FDI_LOOP_PLAUSIBLE_SPANS * (l->out_max - l->out_min))) pv_ok = 0;
  }
  /* A slave that is GOOD (following) but achieved another value than the OUT sent is limited:
   * the last integral step is redone with what it achieved (back-calculation), and the law moves
   * on from there. */
  double slave_gap = 0.0;
  if (bkcal && fdi_usable(bkcal) && bkcal->q == FDI_GOOD && bkcal->v != s->out && s->last_law) {
    slave_gap = bkcal->v - s->out;
    if (s->aw == AW_BACK && s->ki > 0.0 && isfinite(s->I + s->aw_gain * slave_gap))
      s->I += s->aw_gain * slave_gap;
    s->out = bkcal->v;
  }
  double ff = 0.0;
  const fdi_signal *ffin = wired(io, I_FF);
  if (ffin && fdi_usable(ffin)) ff = s->ff_gain * ffin->v;
  const fdi_signal *trk = wired(io, I_TRK_IN), *trk_val = wired(io, I_TRK_VAL);
  int tracking = trk && fdi_usable(trk) && trk->v >= 0.5 && trk_val && fdi_usable(trk_val);

  uint8_t q = FDI_GOOD;
  double out = s->out, e = 0.0, P = 0.0, v = out;
  int from_law = 0;
  if (pv_ok) {
    e = s->sign * (sp - pv->v);
    P = s->kp * s->sign * (s->b * sp - pv->v);
    double ed = s->sign * (s->c * sp - pv->v);
    if (s->have_ed) {
      double D = s->ad * s->D + s->bd * (ed - s->ed_prev);
      if (isfinite(D)) s->D = D;
    }
    s->ed_prev = ed, s->have_ed = 1;
  }
  if (l->iman) {
    out = fdi_loop_clamp(l, bkcal->v); /* follow what the slave uses */
  } else if (tracking) {
    out = fdi_loop_clamp(l, trk_val->v);
  } else if (l->mode == FDI_LOOP_MAN) {
    out = fdi_loop_manual(l, wired(io, I_MAN), s->out);
    if (!pv_ok) q = FDI_UNCERTAIN;
  } else if (!pv_ok) {
    q = FDI_UNCERTAIN; /* hold: no OUT from a bad measurement; the state is frozen */
    s->resync = 1, s->have_ed = 0;
  } else {
    if (s->resync) { /* start from the OUT applied: no bump */
      double I = s->out - P - s->D - ff;
      if (isfinite(I)) s->I = I;
      s->resync = 0;
    }
    v = P + s->I + s->D + ff;
    if (isfinite(v)) out = fdi_loop_limit(l, s->out, v);
    from_law = 1;
    q = pv->q;
  }
  double I_used = s->I;
  if (pv_ok && !from_law) { /* the law follows OUT, for a bumpless return */
    double I = out - P - s->D - ff;
    if (isfinite(I)) s->I = I_used = I;
    /* and the first law scan starts from OUT again, with the setpoint it then uses (MAN may
     * have tracked PV while AUTO takes a wired SP): no bump whatever changed meanwhile */
    s->resync = 1;
  } else if (from_law && isfinite(v) && s->ki > 0.0) {
    /* The integral for the next scan, with the anti-windup of the limits (and, for conditional
     * integration, of a slave that stopped short). */
    double dI = s->ki * s->Ts * e;
    if (s->aw == AW_BACK)
      dI += s->aw_gain * (out - v);
    else if (s->aw == AW_COND && ((out != v && (out - v) * dI < 0.0) || slave_gap * dI < 0.0))
      dI = 0.0; /* limited and e pushes further into the limit */
    if (isfinite(s->I + dI)) s->I += dI;
  }
  s->last_law = from_law;
  s->out = out;
  io->out[O_OUT][0] = (fdi_signal){.v = out, .q = q};
  io->out[O_SP][0] = (fdi_signal){.v = sp, .q = l->shed ? FDI_UNCERTAIN : FDI_GOOD};
  io->out[O_MODE][0] = (fdi_signal){.v = fdi_loop_mode_out(l), .q = FDI_GOOD};
  if (pv_ok) {
    fdi_set(&io->out[O_ERR][0], e, pv->q);
    /* BKCAL_OUT: SP_USED while OUT is the law's own; else the SP that would give OUT (the law
     * solved for SP through its proportional term). */
    double bk = sp;
    if (!(from_law && out == v) && s->kp * s->b != 0.0)
      bk = ((out - I_used - s->D - ff) / (s->kp * s->sign) + pv->v) / s->b;
    fdi_set(&io->out[O_BKCAL][0], bk, fdi_loop_bkcal_quality(l));
  } else {
    io->out[O_ERR][0].q = FDI_BAD;
    io->out[O_BKCAL][0].q = FDI_BAD;
  }
  double lim = out <= l->out_min ? -1.0 : out >= l->out_max ? 1.0 : 0.0;
  io->out[O_LIMITED][0] = (fdi_signal){.v = lim, .q = FDI_GOOD};
}

const fdi_block_type fdi_type_pid = {
    .name = "pid",
    .summary = "PID controller: ISA or parallel form, setpoint weights, filtered derivative on PV, "
               "anti-windup, MAN/AUTO/CAS, tracking, feedforward",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(pid_state),
    .init = pid_init,
    .step = pid_step,
    .retune = pid_retune,
    .reset = pid_reset,
};
