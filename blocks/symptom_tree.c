/*
 * symptom_tree - weighted symptom tree (seed 003, fig. 6): ranks candidate faults when a
 * symptom pattern is incomplete or shared.
 *
 * weights is n_symptoms x n_faults, row-major: W_ij >= 0 is the strength of the relation
 * "fault j shows symptom i" (0: none), learned from training runs or given by experts. With the
 * set A of active symptoms, fault j scores
 *
 *   SCORE_j = sum_{i in A} W_ij / sum_{i in A} sum_j' W_ij'
 *
 * its share of the evidence, so the scores of the candidates sum to 1. BEST is the fault with
 * the highest score (1-based; ties go to the fault listed first), 0 with no active symptom or
 * no fault related to the active ones. COVERAGE_j = sum_{i in A} W_ij / sum_i W_ij tells how
 * much of fault j's full pattern is present. A BAD symptom holds the outputs and marks them BAD.
 */
#include "builtin.h"

enum { P_SYMPTOMS, P_FAULTS, P_WEIGHTS };

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_SYMPTOMS, "symptoms", 0, "number of symptoms (rows)", .required = 1,
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 64),
    FDI_INT_PARAM(P_FAULTS, "faults", 0, "number of faults (columns)", .required = 1,
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 64),
    [P_WEIGHTS] = {.name = "weights",
                   .kind = FDI_PARAM_REAL_ARRAY,
                   .required = 1,
                   .min_len = 1,
                   .limits = FDI_HAS_MIN,
                   .min = 0.0,
                   .description = "W_ij >= 0, symptoms x faults, row-major"},
};

static const fdi_port_desc inputs[] = {
    {.name = "S", .width_param = "symptoms", .description = "symptoms (nonzero = active)"},
};
static const fdi_port_desc outputs[] = {
    {.name = "BEST", .description = "most probable fault (1-based), 0 none"},
    {.name = "SCORE", .width_param = "faults", .description = "share of the evidence per fault"},
    {.name = "COVERAGE",
     .width_param = "faults",
     .description = "fraction of each fault's pattern present"},
};

typedef struct {
  int ns, nf;
  const double *w;
} tree_state;

static fdi_status tree_init(void *state, fdi_init_ctx *ctx) {
  tree_state *s = state;
  s->ns = (int)ctx->params[P_SYMPTOMS].integer;
  s->nf = (int)ctx->params[P_FAULTS].integer;
  s->w = ctx->params[P_WEIGHTS].array;
  if (ctx->params[P_WEIGHTS].len != s->ns * s->nf)
    return fdi_param_error(ctx, P_WEIGHTS, "has %d entries; symptoms x faults = %d x %d needs %d",
                           ctx->params[P_WEIGHTS].len, s->ns, s->nf, s->ns * s->nf);
  for (int j = 0; j < s->nf; j++) {
    double col = 0.0;
    for (int i = 0; i < s->ns; i++) col += s->w[i * s->nf + j];
    if (!(col > 0.0)) return fdi_param_error(ctx, P_WEIGHTS, "fault %d has no symptom", j + 1);
  }
  return FDI_OK;
}

static void tree_step(void *state, const fdi_io *io) {
  const tree_state *s = state;
  const fdi_signal *S = io->in[0];
  uint8_t q;
  if (!fdi_all_usable(S, s->ns, &q)) {
    io->out[0][0].q = FDI_BAD;
    for (int j = 0; j < s->nf; j++) io->out[1][j].q = io->out[2][j].q = FDI_BAD;
    return;
  }
  double total = 0.0;
  for (int i = 0; i < s->ns; i++)
    if (S[i].v != 0.0)
      for (int j = 0; j < s->nf; j++) total += s->w[i * s->nf + j];
  int best = 0;
  double best_score = 0.0;
  for (int j = 0; j < s->nf; j++) {
    double got = 0.0, all = 0.0;
    for (int i = 0; i < s->ns; i++) {
      all += s->w[i * s->nf + j];
      if (S[i].v != 0.0) got += s->w[i * s->nf + j];
    }
    double score = total > 0.0 ? got / total : 0.0;
    io->out[1][j] = (fdi_signal){.v = score, .q = q};
    io->out[2][j] = (fdi_signal){.v = got / all, .q = q};
    if (score > best_score) best_score = score, best = j + 1;
  }
  io->out[0][0] = (fdi_signal){.v = best, .q = q};
}

const fdi_block_type fdi_type_symptom_tree = {
    .name = "symptom_tree",
    .summary = "Weighted symptom tree: ranks candidate faults by the weights of active symptoms",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(tree_state),
    .init = tree_init,
    .step = tree_step,
};
