/*
 * select - high, low, median or average selection among n redundant or competing signals that
 * uses quality: a BAD (or non-finite) input is left out and the choice is made among the rest.
 * OUT's quality says how many took part: GOOD with all n, UNCERTAIN with fewer but at least
 * min_good, BAD below that (the last value held). SELECTED is the 1-based input chosen (high, low,
 * and median of an odd count; 0 for an average or an even median, which mix inputs), COUNT the
 * inputs used. For redundant transmitters that may drift, `voter` also judges deviation.
 */
#include "builtin.h"

enum { P_N, P_MODE, P_MIN_GOOD };
enum { O_OUT, O_SELECTED, O_COUNT };
enum { SEL_HIGH, SEL_LOW, SEL_MEDIAN, SEL_AVERAGE };
enum { MAX_N = 16 };

static const char *const modes[] = {"high", "low", "median", "average", 0};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_N, "n", 3, "number of inputs (the IN width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 2, .max = MAX_N),
    FDI_ENUM_PARAM(P_MODE, "mode", "median", modes,
                   "high, low, median or average of the usable inputs"),
    FDI_INT_PARAM(P_MIN_GOOD, "min_good", 1, "fewest usable inputs for a usable OUT",
                  .limits = FDI_HAS_MIN, .min = 1),
};

static const fdi_port_desc inputs[] = {{.name = "IN", .width_param = "n", .description = "inputs"}};
static const fdi_port_desc outputs[] = {
    [O_OUT] = {.name = "OUT", .description = "the selected value"},
    [O_SELECTED] = {.name = "SELECTED", .description = "1-based input chosen (0: a mix)"},
    [O_COUNT] = {.name = "COUNT", .description = "inputs that took part"},
};

typedef struct {
  int n, mode, min_good;
  double last;
} select_state;

static fdi_status select_init(void *state, fdi_init_ctx *ctx) {
  select_state *s = state;
  s->n = (int)ctx->params[P_N].integer;
  s->mode = (int)ctx->params[P_MODE].integer;
  s->min_good = (int)ctx->params[P_MIN_GOOD].integer;
  if (s->min_good > s->n)
    return fdi_param_error(ctx, P_MIN_GOOD, "min_good = %d exceeds n = %d", s->min_good, s->n);
  s->last = 0.0;
  return FDI_OK;
}

/* The usable inputs' indices sorted by value (insertion sort: n <= 16). */
static int sorted_usable(const fdi_signal *in, int n, int *idx, uint8_t *q) {
  int m = 0;
  *q = FDI_GOOD;
  for (int i = 0; i < n; i++) {
    if (!fdi_usable(&in[i])) continue;
    *q = fdi_worst(*q, in[i].q);
    int j = m++;
    while (j > 0 && in[idx[j - 1]].v > in[i].v) idx[j] = idx[j - 1], j--;
    idx[j] = i;
  }
  return m;
}

static void select_step(void *state, const fdi_io *io) {
  select_state *s = state;
  const fdi_signal *in = io->in[0];
  int idx[MAX_N];
  uint8_t q;
  int m = sorted_usable(in, s->n, idx, &q);
  io->out[O_COUNT][0] = (fdi_signal){.v = m, .q = FDI_GOOD};
  if (m < s->min_good || m == 0) {
    io->out[O_OUT][0] = (fdi_signal){.v = s->last, .q = FDI_BAD};
    io->out[O_SELECTED][0] = (fdi_signal){.v = 0.0, .q = FDI_BAD};
    return;
  }
  double v;
  int chosen = 0;
  switch (s->mode) {
  case SEL_HIGH: chosen = idx[m - 1] + 1, v = in[idx[m - 1]].v; break;
  case SEL_LOW: chosen = idx[0] + 1, v = in[idx[0]].v; break;
  case SEL_MEDIAN:
    if (m % 2)
      chosen = idx[m / 2] + 1, v = in[idx[m / 2]].v;
    else
      v = 0.5 * (in[idx[m / 2 - 1]].v + in[idx[m / 2]].v);
    break;
  default:
    v = 0.0;
    for (int i = 0; i < m; i++) v += in[idx[i]].v / m;
  }
  if (m < s->n) q = fdi_worst(q, FDI_UNCERTAIN);
  fdi_set(&io->out[O_OUT][0], v, q);
  if (io->out[O_OUT][0].q != FDI_BAD) s->last = io->out[O_OUT][0].v;
  io->out[O_SELECTED][0] = (fdi_signal){.v = chosen, .q = FDI_GOOD};
}

const fdi_block_type fdi_type_select = {
    .name = "select",
    .summary = "High, low, median or average selector that leaves BAD inputs out",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(select_state),
    .init = select_init,
    .step = select_step,
};
