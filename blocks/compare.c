/*
 * compare - comparison blocks with hysteresis, Q = 0 or 1 (logic.h), B from the input when wired
 * else the parameter b:
 *   gt  Q rises when A > B, falls when A <= B - hysteresis      ge: A >= B, falls when A < B - h
 *   lt  Q rises when A < B, falls when A >= B + hysteresis      le: A <= B, falls when A > B + h
 *   eq  Q = 1 while |A - B| <= tol, falls when |A - B| > tol + hysteresis;   ne: NOT eq
 * With hysteresis 0 they are IEC 61131-3's GT, GE, LT, LE, EQ, NE. Q starts at 0. A BAD input
 * gives Q BAD and keeps the state.
 */
#include "builtin.h"
#include "logic.h"

enum { P_B, P_HYST, P_TOL };
enum { C_GT, C_GE, C_LT, C_LE, C_EQ, C_NE };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_B, "b", 0.0, "B when the B input is unwired"),
    FDI_REAL_PARAM(P_HYST, "hysteresis", 0.0, "how far back A must come before Q falls",
                   .limits = FDI_HAS_MIN, .min = 0.0),
    FDI_REAL_PARAM(P_TOL, "tol", 0.0, "eq, ne: |A - B| counted as equal", .limits = FDI_HAS_MIN,
                   .min = 0.0),
};
static const fdi_port_desc inputs[] = {
    {.name = "A", .description = "left operand"},
    {.name = "B", .optional = 1, .description = "right operand (else b)"}};
static const fdi_port_desc outputs[] = {{.name = "Q", .description = "0 or 1"}};

typedef struct {
  double b, h, tol;
  int q;
} compare_state;

static fdi_status compare_init(void *state, fdi_init_ctx *ctx) {
  compare_state *s = state;
  const fdi_param_value *p = ctx->params;
  *s = (compare_state){.b = p[P_B].real, .h = p[P_HYST].real, .tol = p[P_TOL].real};
  return FDI_OK;
}

static void compare_reset(void *state) { ((compare_state *)state)->q = 0; }

static void compare_eval(compare_state *s, const fdi_io *io, int op) {
  const fdi_signal *a = &io->in[0][0], *bi = io->in_connected[1] ? &io->in[1][0] : NULL;
  if (!fdi_usable(a) || (bi && !fdi_usable(bi))) {
    io->out[0][0].q = FDI_BAD;
    return;
  }
  double x = a->v, b = bi ? bi->v : s->b, h = s->h, d = fabs(x - b);
  int on, off;
  switch (op) {
  case C_GT: on = x > b, off = x <= b - h; break;
  case C_GE: on = x >= b, off = x < b - h; break;
  case C_LT: on = x < b, off = x >= b + h; break;
  case C_LE: on = x <= b, off = x > b + h; break;
  default: on = d <= s->tol, off = d > s->tol + h; /* eq; ne inverts below */
  }
  if (on)
    s->q = 1;
  else if (off)
    s->q = 0;
  fdi_set_bool(&io->out[0][0], op == C_NE ? !s->q : s->q, bi ? fdi_worst(a->q, bi->q) : a->q);
}

static void gt_step(void *s, const fdi_io *io) { compare_eval(s, io, C_GT); }
static void ge_step(void *s, const fdi_io *io) { compare_eval(s, io, C_GE); }
static void lt_step(void *s, const fdi_io *io) { compare_eval(s, io, C_LT); }
static void le_step(void *s, const fdi_io *io) { compare_eval(s, io, C_LE); }
static void eq_step(void *s, const fdi_io *io) { compare_eval(s, io, C_EQ); }
static void ne_step(void *s, const fdi_io *io) { compare_eval(s, io, C_NE); }

#define COMPARE_TYPE(id, nm, sum, stepfn)                                                          \
  const fdi_block_type id = {.name = nm,                                                           \
                             .summary = sum,                                                       \
                             .inputs = inputs,                                                     \
                             .n_inputs = FDI_COUNT(inputs),                                        \
                             .outputs = outputs,                                                   \
                             .n_outputs = 1,                                                       \
                             .params = params,                                                     \
                             .n_params = FDI_COUNT(params),                                        \
                             .state_size = sizeof(compare_state),                                  \
                             .init = compare_init,                                                 \
                             .step = stepfn,                                                       \
                             .reset = compare_reset}

COMPARE_TYPE(fdi_type_gt, "gt", "A > B, with hysteresis", gt_step);
COMPARE_TYPE(fdi_type_ge, "ge", "A >= B, with hysteresis", ge_step);
COMPARE_TYPE(fdi_type_lt, "lt", "A < B, with hysteresis", lt_step);
COMPARE_TYPE(fdi_type_le, "le", "A <= B, with hysteresis", le_step);
COMPARE_TYPE(fdi_type_eq, "eq", "|A - B| <= tol, with hysteresis", eq_step);
COMPARE_TYPE(fdi_type_ne, "ne", "|A - B| > tol, with hysteresis", ne_step);
