/*
 * voter - redundant measurements voted as a safety system votes them (2oo3 for n = 3): every
 * usable input is compared with the median of the inputs still voting; one further than
 * `deviation` from it for `delay` seconds running is flagged DEVIATING and left out, until it has
 * been back within the limit for `delay` seconds. An input is also left out while EXCLUDE[i] >= 0.5
 * (an FDI diagnosis naming that sensor: a drift found by a parity residual long before it reaches
 * the deviation limit). OUT is the median of the agreeing inputs (the mean of two).
 *
 * AGREE counts the agreeing inputs; OUT is GOOD when at least `votes` agree (2 of 3), UNCERTAIN
 * with fewer but one (the loop runs on, the redundancy is gone), BAD with none (last value held).
 * DISCREPANCY is 1 while some usable input is flagged or excluded: the alarm that a transmitter
 * needs attention.
 */
#include "builtin.h"

enum { P_N, P_DEVIATION, P_DELAY, P_VOTES };
enum { I_IN, I_EXCLUDE };
enum { O_OUT, O_AGREE, O_DEVIATING, O_DISCREPANCY };
enum { MAX_N = 16 };

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_N, "n", 3, "number of redundant inputs (the IN width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 2, .max = MAX_N),
    FDI_REAL_PARAM(P_DEVIATION, "deviation", 0,
                   "largest distance from the median an agreeing input may have", .required = 1,
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
    FDI_REAL_PARAM(
        P_DELAY, "delay", 0.0,
        "time beyond (or back within) the limit before an input is flagged (or accepted again)",
        .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_INT_PARAM(P_VOTES, "votes", 2, "agreeing inputs for a GOOD OUT (2 for 2oo3)",
                  .limits = FDI_HAS_MIN, .min = 1),
};

static const fdi_port_desc inputs[] = {
    [I_IN] = {.name = "IN", .width_param = "n", .description = "redundant measurements"},
    [I_EXCLUDE] = {.name = "EXCLUDE",
                   .width_param = "n",
                   .optional = 1,
                   .description = ">= 0.5: leave input i out (a diagnosis naming it)"},
};
static const fdi_port_desc outputs[] = {
    [O_OUT] = {.name = "OUT", .description = "the voted value"},
    [O_AGREE] = {.name = "AGREE", .description = "number of agreeing inputs"},
    [O_DEVIATING] = {.name = "DEVIATING",
                     .width_param = "n",
                     .description = "1 while input i is flagged for deviation"},
    [O_DISCREPANCY] = {.name = "DISCREPANCY", .description = "1 while a usable input is left out"},
};

typedef struct {
  int n, votes;
  double deviation, delay, last;
  double beyond[MAX_N], within[MAX_N]; /* seconds running beyond / back within the limit */
  int flagged[MAX_N];
} voter_state;

static fdi_status voter_init(void *state, fdi_init_ctx *ctx) {
  voter_state *s = state;
  const fdi_param_value *p = ctx->params;
  *s = (voter_state){.n = (int)p[P_N].integer,
                     .votes = (int)p[P_VOTES].integer,
                     .deviation = p[P_DEVIATION].real,
                     .delay = p[P_DELAY].real};
  if (s->votes > s->n)
    return fdi_param_error(ctx, P_VOTES, "votes = %d exceeds n = %d", s->votes, s->n);
  return FDI_OK;
}

static void voter_reset(void *state) {
  voter_state *s = state;
  for (int i = 0; i < s->n; i++) s->beyond[i] = s->within[i] = 0.0, s->flagged[i] = 0;
}

/* Median of v[idx[0..m-1]] (m >= 1), by insertion sort of the indices (m <= 16). */
static double median_of(const fdi_signal *v, int *idx, int m) {
  for (int a = 1; a < m; a++)
    for (int b = a; b > 0 && v[idx[b - 1]].v > v[idx[b]].v; b--) {
      int t = idx[b];
      idx[b] = idx[b - 1], idx[b - 1] = t;
    }
  return m % 2 ? v[idx[m / 2]].v : 0.5 * (v[idx[m / 2 - 1]].v + v[idx[m / 2]].v);
}

static void voter_step(void *state, const fdi_io *io) {
  voter_state *s = state;
  const fdi_signal *in = io->in[I_IN];
  const fdi_signal *ex = io->in_connected[I_EXCLUDE] ? io->in[I_EXCLUDE] : NULL;
  /* The reference: the median of the inputs still voting (usable, not excluded, not flagged);
   * when none is left, of the usable ones not excluded (with two in disagreement, their mean:
   * which of two is wrong cannot be told, and both end flagged). */
  int idx[MAX_N], m = 0, excluded[MAX_N];
  for (int i = 0; i < s->n; i++) {
    excluded[i] = ex && fdi_usable(&ex[i]) && ex[i].v >= 0.5;
    if (fdi_usable(&in[i]) && !excluded[i] && !s->flagged[i]) idx[m++] = i;
  }
  if (m == 0)
    for (int i = 0; i < s->n; i++)
      if (fdi_usable(&in[i]) && !excluded[i]) idx[m++] = i;
  double ref = m ? median_of(in, idx, m) : 0.0;
  for (int i = 0; i < s->n && m; i++) {
    if (!fdi_usable(&in[i]) || excluded[i]) continue; /* timers stand still while left out */
    if (fabs(in[i].v - ref) > s->deviation) {
      s->beyond[i] += io->dt, s->within[i] = 0.0;
      if (s->beyond[i] >= s->delay - 1e-9) s->flagged[i] = 1;
    } else {
      s->within[i] += io->dt, s->beyond[i] = 0.0;
      if (s->within[i] >= s->delay - 1e-9) s->flagged[i] = 0;
    }
  }
  int agree[MAX_N], k = 0, left_out = 0;
  uint8_t q = FDI_GOOD;
  for (int i = 0; i < s->n; i++) {
    if (!fdi_usable(&in[i])) continue;
    if (s->flagged[i] || excluded[i]) {
      left_out = 1;
      continue;
    }
    agree[k++] = i;
    q = fdi_worst(q, in[i].q);
  }
  for (int i = 0; i < s->n; i++)
    io->out[O_DEVIATING][i] = (fdi_signal){.v = s->flagged[i], .q = FDI_GOOD};
  io->out[O_AGREE][0] = (fdi_signal){.v = k, .q = FDI_GOOD};
  io->out[O_DISCREPANCY][0] = (fdi_signal){.v = left_out, .q = FDI_GOOD};
  if (k == 0) {
    io->out[O_OUT][0] = (fdi_signal){.v = s->last, .q = FDI_BAD};
    return;
  }
  if (k < s->votes) q = fdi_worst(q, FDI_UNCERTAIN);
  fdi_set(&io->out[O_OUT][0], median_of(in, agree, k), q);
  if (io->out[O_OUT][0].q != FDI_BAD) s->last = io->out[O_OUT][0].v;
}

const fdi_block_type fdi_type_voter = {
    .name = "voter",
    .summary = "Redundant-measurement voter (2oo3): median of the agreeing inputs, deviating ones "
               "flagged after a delay, exclusion by diagnosis",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(voter_state),
    .init = voter_init,
    .step = voter_step,
    .reset = voter_reset,
};
