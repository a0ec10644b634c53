/*
 * counter - IEC 61131-3's CTU, CTD and CTUD, counting rising edges of CU / CD (R_EDGE, as the
 * standard defines the count inputs), preset PV (the parameter pv, or the PV input when wired):
 *   ctu   R: CV = 0; else a CU edge increments CV (up to pv_max); Q = CV >= PV
 *   ctd   LD: CV = PV; else a CD edge decrements CV (down to pv_min); Q = CV <= 0
 *   ctud  R first, then LD; else one edge alone counts (both at once cancel, as the standard's
 *         NOT (CU AND CD)); QU = CV >= PV, QD = CV <= 0
 * Unwired R and LD are FALSE. A BAD input freezes the counter and marks its outputs BAD; the edge
 * memory keeps the last usable value, so an edge is not counted twice across a BAD spell.
 */
#include "builtin.h"
#include "logic.h"

enum { P_PV, P_MIN, P_MAX };
enum { C_UP, C_DOWN, C_UPDOWN };

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_PV, "pv", 1, "preset value (else the PV input)"),
    FDI_INT_PARAM(P_MIN, "pv_min", -2147483647.0, "lowest count"),
    FDI_INT_PARAM(P_MAX, "pv_max", 2147483647.0, "highest count"),
};

enum { U_CU, U_R, U_PV };
static const fdi_port_desc ctu_in[] = {
    [U_CU] = {.name = "CU", .description = "count up on the rising edge"},
    [U_R] = {.name = "R", .optional = 1, .description = "reset: CV = 0"},
    [U_PV] = {.name = "PV", .optional = 1, .description = "preset (else parameter pv)"},
};
enum { D_CD, D_LD, D_PV };
static const fdi_port_desc ctd_in[] = {
    [D_CD] = {.name = "CD", .description = "count down on the rising edge"},
    [D_LD] = {.name = "LD", .optional = 1, .description = "load: CV = PV"},
    [D_PV] = {.name = "PV", .optional = 1, .description = "preset (else parameter pv)"},
};
enum { UD_CU, UD_CD, UD_R, UD_LD, UD_PV };
static const fdi_port_desc ctud_in[] = {
    [UD_CU] = {.name = "CU", .description = "count up on the rising edge"},
    [UD_CD] = {.name = "CD", .description = "count down on the rising edge"},
    [UD_R] = {.name = "R", .optional = 1, .description = "reset: CV = 0"},
    [UD_LD] = {.name = "LD", .optional = 1, .description = "load: CV = PV"},
    [UD_PV] = {.name = "PV", .optional = 1, .description = "preset (else parameter pv)"},
};
static const fdi_port_desc ctu_out[] = {{.name = "Q", .description = "CV >= PV"},
                                        {.name = "CV", .description = "count"}};
static const fdi_port_desc ctd_out[] = {{.name = "Q", .description = "CV <= 0"},
                                        {.name = "CV", .description = "count"}};
static const fdi_port_desc ctud_out[] = {{.name = "QU", .description = "CV >= PV"},
                                         {.name = "QD", .description = "CV <= 0"},
                                         {.name = "CV", .description = "count"}};

typedef struct {
  long pv, lo, hi, cv;
  int mu, md; /* edge memories of CU and CD */
} counter_state;

static fdi_status counter_init(void *state, fdi_init_ctx *ctx) {
  counter_state *s = state;
  const fdi_param_value *p = ctx->params;
  *s = (counter_state){.pv = p[P_PV].integer, .lo = p[P_MIN].integer, .hi = p[P_MAX].integer};
  if (!(s->hi > s->lo)) return fdi_param_error(ctx, P_MAX, "pv_max must exceed pv_min");
  return FDI_OK;
}

static void counter_reset(void *state) {
  counter_state *s = state;
  s->cv = 0, s->mu = s->md = 0;
}

/* A wired optional input: -1 BAD, else its boolean; unwired: 0. */
static int opt_bool(const fdi_io *io, int port, uint8_t *q) {
  if (!io->in_connected[port]) return 0;
  const fdi_signal *x = &io->in[port][0];
  if (!fdi_usable(x)) return -1;
  *q = fdi_worst(*q, x->q);
  return fdi_true(x);
}

static void counter_eval(counter_state *s, const fdi_io *io, int kind) {
  uint8_t q = FDI_GOOD;
  int up_port = kind == C_DOWN ? -1 : 0, down_port = kind == C_UP ? -1 : kind == C_DOWN ? 0 : 1;
  int r_port = kind == C_UP ? U_R : kind == C_UPDOWN ? UD_R : -1;
  int ld_port = kind == C_DOWN ? D_LD : kind == C_UPDOWN ? UD_LD : -1;
  int pv_port = kind == C_UP ? U_PV : kind == C_DOWN ? D_PV : UD_PV;
  int bad = 0, cu = 0, cd = 0, r = 0, ld = 0;
  if (up_port >= 0)
    bad |= !fdi_usable(&io->in[up_port][0]), cu = fdi_true(&io->in[up_port][0]),
                                             q = fdi_worst(q, io->in[up_port][0].q);
  if (down_port >= 0)
    bad |= !fdi_usable(&io->in[down_port][0]), cd = fdi_true(&io->in[down_port][0]),
                                               q = fdi_worst(q, io->in[down_port][0].q);
  if (r_port >= 0) r = opt_bool(io, r_port, &q), bad |= r < 0;
  if (ld_port >= 0) ld = opt_bool(io, ld_port, &q), bad |= ld < 0;
  long pv = s->pv;
  if (io->in_connected[pv_port]) {
    const fdi_signal *x = &io->in[pv_port][0];
    if (!fdi_usable(x) || fabs(x->v) > 2147483647.0)
      bad = 1;
    else
      pv = lround(x->v), q = fdi_worst(q, x->q);
  }
  int n_out = kind == C_UPDOWN ? 3 : 2;
  if (bad) {
    for (int o = 0; o < n_out; o++) io->out[o][0].q = FDI_BAD;
    return;
  }
  int eu = cu && !s->mu, ed = cd && !s->md;
  s->mu = cu, s->md = cd;
  if (r > 0)
    s->cv = 0;
  else if (ld > 0)
    s->cv = pv;
  else if (eu && !ed && s->cv < s->hi)
    s->cv++;
  else if (ed && !eu && s->cv > s->lo)
    s->cv--;
  if (kind == C_UPDOWN) {
    fdi_set_bool(&io->out[0][0], s->cv >= pv, q);
    fdi_set_bool(&io->out[1][0], s->cv <= 0, q);
  } else {
    fdi_set_bool(&io->out[0][0], kind == C_UP ? s->cv >= pv : s->cv <= 0, q);
  }
  io->out[n_out - 1][0] = (fdi_signal){.v = (double)s->cv, .q = q};
}

static void ctu_step(void *state, const fdi_io *io) { counter_eval(state, io, C_UP); }
static void ctd_step(void *state, const fdi_io *io) { counter_eval(state, io, C_DOWN); }
static void ctud_step(void *state, const fdi_io *io) { counter_eval(state, io, C_UPDOWN); }

#define COUNTER_TYPE(id, nm, sum, ins, outs, stepfn)                                               \
  const fdi_block_type id = {.name = nm,                                                           \
                             .summary = sum,                                                       \
                             .inputs = ins,                                                        \
                             .n_inputs = FDI_COUNT(ins),                                           \
                             .outputs = outs,                                                      \
                             .n_outputs = FDI_COUNT(outs),                                         \
                             .params = params,                                                     \
                             .n_params = FDI_COUNT(params),                                        \
                             .state_size = sizeof(counter_state),                                  \
                             .init = counter_init,                                                 \
                             .step = stepfn,                                                       \
                             .reset = counter_reset}

COUNTER_TYPE(fdi_type_ctu, "ctu", "IEC up counter CTU", ctu_in, ctu_out, ctu_step);
COUNTER_TYPE(fdi_type_ctd, "ctd", "IEC down counter CTD", ctd_in, ctd_out, ctd_step);
COUNTER_TYPE(fdi_type_ctud, "ctud", "IEC up-down counter CTUD", ctud_in, ctud_out, ctud_step);
