/*
 * math - the arithmetic blocks a diagram needs beside gain, sum and product; one module because
 * they share one rule: an operation with no real answer gives BAD, never a NaN or an infinity.
 *   abs   OUT = |IN|
 *   min   OUT = the smallest of IN[0..n-1]    max: the largest (any BAD element: OUT BAD; to
 *         leave a bad input out and choose among the rest, use `select`)
 *   div   OUT = A / B; |B| <= eps gives BAD (the last good quotient held)
 *   sqrt  OUT = sqrt(IN); IN < -tol gives BAD, -tol <= IN < 0 gives 0 (a flow from a
 *         differential pressure that noise took just below zero), marked UNCERTAIN
 * OUT's quality is the worst of the inputs'.
 */
#include "builtin.h"

enum { P_N };
enum { P_EPS };
enum { P_TOL };

static const fdi_param_desc minmax_params[] = {
    FDI_INT_PARAM(P_N, "n", 2, "number of inputs (the IN width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 64),
};
static const fdi_param_desc div_params[] = {
    FDI_REAL_PARAM(P_EPS, "eps", 0.0, "|B| at or below which the quotient is BAD",
                   .limits = FDI_HAS_MIN, .min = 0.0),
};
static const fdi_param_desc sqrt_params[] = {
    FDI_REAL_PARAM(P_TOL, "tol", 0.0, "IN in [-tol, 0) gives 0 (UNCERTAIN); below -tol BAD",
                   .limits = FDI_HAS_MIN, .min = 0.0),
};

static const fdi_port_desc one_in[] = {{.name = "IN", .description = "input"}};
static const fdi_port_desc n_in[] = {{.name = "IN", .width_param = "n", .description = "inputs"}};
static const fdi_port_desc div_in[] = {{.name = "A", .description = "dividend"},
                                       {.name = "B", .description = "divisor"}};
static const fdi_port_desc one_out[] = {{.name = "OUT", .description = "result"}};

typedef struct {
  double p, last; /* eps or tol; the last good result */
} math_state;

static fdi_status math_init(void *state, fdi_init_ctx *ctx) {
  math_state *s = state;
  s->p = ctx->params[0].real; /* eps or tol; min and max read n through the port width */
  s->last = 0.0;
  return FDI_OK;
}

static fdi_status abs_init(void *state, fdi_init_ctx *ctx) {
  (void)ctx;
  *(math_state *)state = (math_state){0.0, 0.0};
  return FDI_OK;
}

/* OUT = v with quality q, or the last good value marked BAD. */
static void put(math_state *s, fdi_signal *y, double v, uint8_t q, int ok) {
  if (ok && isfinite(v)) {
    *y = (fdi_signal){.v = v, .q = q};
    s->last = v;
  } else {
    *y = (fdi_signal){.v = s->last, .q = FDI_BAD};
  }
}

static void abs_step(void *state, const fdi_io *io) {
  const fdi_signal *u = &io->in[0][0];
  put(state, &io->out[0][0], fabs(u->v), u->q, fdi_usable(u));
}

static void minmax(void *state, const fdi_io *io, int want_max) {
  const fdi_signal *u = io->in[0];
  uint8_t q;
  int ok = fdi_all_usable(u, io->in_width[0], &q);
  double v = ok ? u[0].v : 0.0;
  for (int i = 1; ok && i < io->in_width[0]; i++) v = want_max ? fmax(v, u[i].v) : fmin(v, u[i].v);
  put(state, &io->out[0][0], v, ok ? q : FDI_BAD, ok);
}
static void min_step(void *state, const fdi_io *io) { minmax(state, io, 0); }
static void max_step(void *state, const fdi_io *io) { minmax(state, io, 1); }

static void div_step(void *state, const fdi_io *io) {
  math_state *s = state;
  const fdi_signal *a = &io->in[0][0], *b = &io->in[1][0];
  int ok = fdi_usable(a) && fdi_usable(b) && fabs(b->v) > s->p; /* eps >= 0: 0 is never a divisor */
  put(s, &io->out[0][0], ok ? a->v / b->v : 0.0, fdi_worst(a->q, b->q), ok);
}

static void sqrt_step(void *state, const fdi_io *io) {
  math_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  int ok = fdi_usable(u) && u->v >= -s->p;
  uint8_t q = ok && u->v < 0.0 ? fdi_worst(u->q, FDI_UNCERTAIN) : u->q;
  put(s, &io->out[0][0], ok ? sqrt(fmax(u->v, 0.0)) : 0.0, q, ok);
}

#define MATH_TYPE(id, nm, sum, ins, pars, stepfn)                                                  \
  const fdi_block_type id = {                                                                      \
      .name = nm,                                                                                  \
      .summary = sum,                                                                              \
      .inputs = ins,                                                                               \
      .n_inputs = FDI_COUNT(ins),                                                                  \
      .outputs = one_out,                                                                          \
      .n_outputs = FDI_COUNT(one_out),                                                             \
      .params = pars,                                                                              \
      .n_params = FDI_COUNT(pars),                                                                 \
      .state_size = sizeof(math_state),                                                            \
      .init = math_init,                                                                           \
      .step = stepfn,                                                                              \
  }

const fdi_block_type fdi_type_abs = {
    .name = "abs",
    .summary = "Absolute value",
    .inputs = one_in,
    .n_inputs = FDI_COUNT(one_in),
    .outputs = one_out,
    .n_outputs = FDI_COUNT(one_out),
    .state_size = sizeof(math_state),
    .init = abs_init,
    .step = abs_step,
};
MATH_TYPE(fdi_type_min, "min", "Smallest of n inputs (any BAD: BAD)", n_in, minmax_params,
          min_step);
MATH_TYPE(fdi_type_max, "max", "Largest of n inputs (any BAD: BAD)", n_in, minmax_params, max_step);
MATH_TYPE(fdi_type_div, "div", "Quotient A / B; a divisor at or below eps gives BAD", div_in,
          div_params, div_step);
MATH_TYPE(fdi_type_sqrt, "sqrt", "Square root; a negative input gives BAD (0 within tol)", one_in,
          sqrt_params, sqrt_step);
