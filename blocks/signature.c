/*
 * signature - fault isolation by a fault-signature matrix (seed 002 table 1, seed 000 table 2).
 *
 * matrix is n_symptoms x n_faults, row-major: 1 where fault j raises symptom i, 0 where it
 * does not, -1 where it may or may not (don't care). The symptom vector S matches column j
 * when every non-don't-care entry equals S. Outputs:
 *
 *   FAULT       0 no symptom; j (1-based) when exactly one column matches; -1 ambiguous (several
 *               columns match); -2 unknown pattern (symptoms, but no column matches); with
 *               confirm > 0, a decision is output once it has held `confirm` seconds (-3 while
 *               symptoms wait for it) and the last confirmed one is kept meanwhile
 *   CANDIDATES  1 for every matching column
 *   N_SYMPTOMS  number of active symptoms
 *
 * Seed 000's rule "exactly one residual above its threshold names that sensor" is the identity
 * matrix. A generalised-observer bank (the i-th estimator ignores input i) has the pattern "all
 * ones but a zero on the diagonal". A BAD symptom makes the diagnosis BAD (held): isolating from
 * an incomplete pattern would name the wrong fault.
 */
#include "builtin.h"

enum { P_SYMPTOMS, P_FAULTS, P_MATRIX, P_CONFIRM };

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_SYMPTOMS, "symptoms", 0, "number of symptoms (rows)", .required = 1,
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 64),
    FDI_INT_PARAM(P_FAULTS, "faults", 0, "number of faults (columns); sizes CANDIDATES",
                  .required = 1, .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 64),
    [P_MATRIX] = {.name = "matrix",
                  .kind = FDI_PARAM_REAL_ARRAY,
                  .required = 1,
                  .min_len = 1,
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX,
                  .min = -1.0,
                  .max = 1.0,
                  .description =
                      "signatures, symptoms x faults, row-major: 1, 0, or -1 (don't care)"},
    FDI_REAL_PARAM(P_CONFIRM, "confirm", 0.0,
                   "a fault is named once its pattern has held this long (incipient faults raise "
                   "their symptoms one by one); until then FAULT is -3, or the last fault named",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
};

static const fdi_port_desc inputs[] = {
    {.name = "S", .width_param = "symptoms", .description = "symptoms (nonzero = active)"},
};
static const fdi_port_desc outputs[] = {
    {.name = "FAULT",
     .description = "isolated fault (1-based), 0 none, -1 ambiguous, -2 unknown, -3 unconfirmed"},
    {.name = "CANDIDATES",
     .width_param = "faults",
     .description = "1 for each fault whose signature matches"},
    {.name = "N_SYMPTOMS", .description = "active symptoms"},
};

typedef struct {
  int ns, nf;
  const double *m;
  double confirm;
  fdi_confirmation decision;
} signature_state;

static fdi_status signature_init(void *state, fdi_init_ctx *ctx) {
  signature_state *s = state;
  s->ns = (int)ctx->params[P_SYMPTOMS].integer;
  s->nf = (int)ctx->params[P_FAULTS].integer;
  int len = ctx->params[P_MATRIX].len;
  if (len != s->ns * s->nf)
    return fdi_param_error(ctx, P_MATRIX, "has %d entries; symptoms x faults = %d x %d needs %d",
                           len, s->ns, s->nf, s->ns * s->nf);
  s->m = ctx->params[P_MATRIX].array;
  s->confirm = ctx->params[P_CONFIRM].real;
  s->decision = (fdi_confirmation){0};
  for (int i = 0; i < len; i++)
    if (s->m[i] != 0.0 && s->m[i] != 1.0 && s->m[i] != -1.0)
      return fdi_param_error(ctx, P_MATRIX, "entry %d is %g: use 1, 0 or -1", i, s->m[i]);
  return FDI_OK;
}

static void signature_reset(void *state) {
  signature_state *s = state;
  s->decision = (fdi_confirmation){0};
}

static void signature_step(void *state, const fdi_io *io) {
  signature_state *s = state;
  const fdi_signal *S = io->in[0];
  uint8_t q;
  if (!fdi_all_usable(S, s->ns, &q)) {
    io->out[0][0].q = io->out[2][0].q = FDI_BAD;
    for (int j = 0; j < s->nf; j++) io->out[1][j].q = FDI_BAD;
    return;
  }
  int active = 0, matches = 0, which = 0;
  for (int i = 0; i < s->ns; i++) active += S[i].v != 0.0;
  for (int j = 0; j < s->nf; j++) {
    int ok = 1;
    for (int i = 0; i < s->ns && ok; i++) {
      double e = s->m[i * s->nf + j];
      ok = e < 0.0 || (e != 0.0) == (S[i].v != 0.0);
    }
    ok &= active > 0;
    io->out[1][j] = (fdi_signal){.v = ok, .q = q};
    if (ok) matches++, which = j + 1;
  }
  double fault = active == 0 ? 0.0 : matches == 1 ? which : matches > 1 ? -1.0 : -2.0;
  fault = fdi_confirm(&s->decision, fault, s->confirm, io->t, io->dt);
  io->out[0][0] = (fdi_signal){.v = fault, .q = q};
  io->out[2][0] = (fdi_signal){.v = active, .q = q};
}

const fdi_block_type fdi_type_signature = {
    .name = "signature",
    .summary = "Fault isolation by a fault-signature matrix (with don't-care entries)",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(signature_state),
    .init = signature_init,
    .step = signature_step,
    .reset = signature_reset,
};
