/*
 * characteriser - a piecewise-linear function from a table of points [x0, y0, x1, y1, ...]
 * with x strictly increasing (a valve characteristic, a sensor linearisation, a tank's strapping
 * table): OUT = the linear interpolation between the two points around IN. Outside the table
 * OUT holds the end value (beyond = "clamp", and OUT is UNCERTAIN: the table does not say) or
 * continues the end segment (beyond = "extrapolate"). A BAD input gives a BAD output.
 */
#include "builtin.h"

enum { P_POINTS, P_BEYOND };

static const char *const beyond[] = {"clamp", "extrapolate", 0};
static const double default_points[] = {0.0, 0.0, 1.0, 1.0};

static const fdi_param_desc params[] = {
    [P_POINTS] = {.name = "points",
                  .kind = FDI_PARAM_REAL_ARRAY,
                  .def_array = default_points,
                  .def_array_len = 4,
                  .min_len = 4,
                  .max_len = 512,
                  .description = "the table x0, y0, x1, y1, ... (x strictly increasing)"},
    FDI_ENUM_PARAM(P_BEYOND, "beyond", "clamp", beyond,
                   "outside the table: clamp (end value, UNCERTAIN) or extrapolate"),
};

static const fdi_port_desc inputs[] = {{.name = "IN", .description = "input x"}};
static const fdi_port_desc outputs[] = {{.name = "OUT", .description = "f(x) from the table"}};

typedef struct {
  const double *p;          /* the parameter array: lives as long as the engine */
  int n, extrapolate, last; /* points; the last segment used (the next search starts there) */
} characteriser_state;

static fdi_status characteriser_init(void *state, fdi_init_ctx *ctx) {
  characteriser_state *s = state;
  const fdi_param_value *v = &ctx->params[P_POINTS];
  if (v->len % 2)
    return fdi_param_error(ctx, P_POINTS, "points are x, y pairs: %d values is not even", v->len);
  s->p = v->array, s->n = v->len / 2;
  for (int i = 1; i < s->n; i++)
    if (!(s->p[2 * i] > s->p[2 * i - 2]))
      return fdi_param_error(ctx, P_POINTS, "x must increase strictly: x%d = %g after x%d = %g", i,
                             s->p[2 * i], i - 1, s->p[2 * i - 2]);
  s->extrapolate = ctx->params[P_BEYOND].integer == 1;
  s->last = 0;
  return FDI_OK;
}

static void characteriser_step(void *state, const fdi_io *io) {
  characteriser_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  fdi_signal *y = &io->out[0][0];
  if (!fdi_usable(u)) {
    y->q = FDI_BAD;
    return;
  }
  const double *p = s->p, x = u->v;
  uint8_t q = u->q;
  /* the segment [i, i+1] around x: from the last one, moving as far as needed (a slowly
   * changing input costs O(1)) */
  int i = s->last;
  while (i > 0 && x < p[2 * i]) i--;
  while (i < s->n - 2 && x > p[2 * i + 2]) i++;
  s->last = i;
  if (!s->extrapolate && (x < p[0] || x > p[2 * s->n - 2])) {
    fdi_set(y, x < p[0] ? p[1] : p[2 * s->n - 1], fdi_worst(q, FDI_UNCERTAIN));
    return;
  }
  double x0 = p[2 * i], y0 = p[2 * i + 1], x1 = p[2 * i + 2], y1 = p[2 * i + 3];
  fdi_set(y, y0 + (y1 - y0) * (x - x0) / (x1 - x0), q);
}

const fdi_block_type fdi_type_characteriser = {
    .name = "characteriser",
    .summary = "Piecewise-linear function from a table of points (valve or sensor "
               "characteristic)",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(characteriser_state),
    .init = characteriser_init,
    .step = characteriser_step,
};
