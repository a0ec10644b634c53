/*
 * diagnosis - detectors' flags combined into one diagnosis (seed 001 sections 3 and 5: two fuzzy
 * observers of one car, one more reliable than the other), with a confirmation time and the
 * operator's reset policy, as a DCS engineer configures it once and an operator lives with it.
 *
 *   VOTE = sum of weights[i] over the raised flags (FLAG[i] >= 0.5)
 *   the cause holds while VOTE >= need; DIAG rises once it has held `confirm` seconds
 *   (PENDING meanwhile), and FIRST names the flag that rose first in the episode (1-based)
 *
 * Reset policy: "auto" - DIAG falls once the cause has been gone `release` seconds; "latched" -
 * DIAG stays until the operator resets it (a rising RESET) after the cause has gone: a reset
 * while the cause holds changes nothing (REFUSED counts it), as a DCS trip latch does.
 *
 * A flag that is BAD (or not finite) counts as not raised, and makes DIAG UNCERTAIN when it could
 * change the decision: when its weight would take VOTE across `need`.
 */
#include "builtin.h"

enum { P_N, P_WEIGHTS, P_NEED, P_CONFIRM, P_POLICY, P_RELEASE };
enum { MAX_FLAGS = 64 };
enum { POLICY_AUTO, POLICY_LATCHED };

static const char *const policies[] = {"auto", "latched", 0};
static const double one[1] = {1.0};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_N, "n", 2, "number of flags (the FLAG width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_FLAGS),
    FDI_ONE_OR_N_PARAM(P_WEIGHTS, "weights", one, FDI_HAS_MIN, 0.0, 0, "",
                       "each flag's weight in the vote (one for all, or one per flag)"),
    FDI_REAL_PARAM(P_NEED, "need", 1.0,
                   "the vote that makes a cause: 1 with unit weights is any flag, n all of them",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0),
    FDI_REAL_PARAM(P_CONFIRM, "confirm", 0.0, "the cause must hold this long before DIAG rises",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    FDI_ENUM_PARAM(P_POLICY, "policy", "auto", policies,
                   "auto (DIAG falls `release` s after the cause) or latched (until an operator "
                   "RESET after the cause has gone)"),
    FDI_REAL_PARAM(P_RELEASE, "release", 0.0, "auto: the cause gone this long clears DIAG",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
};

static const fdi_port_desc inputs[] = {
    {.name = "FLAG", .width_param = "n", .description = "detectors' flags (>= 0.5 raised)"},
    {.name = "RESET",
     .optional = 1,
     .description = "latched: the operator's reset (a rising edge), taken once the cause is gone"},
};
static const fdi_port_desc outputs[] = {
    {.name = "DIAG", .description = "1 while the diagnosis stands"},
    {.name = "VOTE", .description = "the weighted vote of the raised flags"},
    {.name = "PENDING", .description = "1 while the cause holds but is not yet confirmed"},
    {.name = "FIRST", .description = "the flag (1-based) that rose first in the episode, 0 none"},
    {.name = "REFUSED", .description = "resets refused because the cause still held"},
};

typedef struct {
  int n, policy;
  long confirm_scans, release_scans;
  double w[MAX_FLAGS], need;
  long held, gone; /* consecutive scans with the cause, without it */
  int diag, first, reset_was;
  long refused;
} diagnosis_state;

/* scans for a duration: at least one (a cause must be seen once) */
static long scans_for(double seconds, double dt) {
  double k = dt > 0.0 ? ceil(seconds / dt - 1e-9) : 0.0;
  return k < 1.0 ? 1 : k > 1e15 ? (long)1e15 : (long)k;
}

static void diagnosis_reset(void *state) {
  diagnosis_state *s = state;
  s->held = s->gone = 0;
  s->diag = s->first = s->reset_was = 0;
  s->refused = 0;
}

static fdi_status diagnosis_init(void *state, fdi_init_ctx *ctx) {
  diagnosis_state *s = state;
  const fdi_param_value *p = ctx->params;
  s->n = (int)p[P_N].integer;
  fdi_status st = fdi_param_one_or_n(ctx, P_WEIGHTS, s->n);
  if (st != FDI_OK) return st;
  double total = 0.0;
  for (int i = 0; i < s->n; i++) total += s->w[i] = fdi_param_elem(&p[P_WEIGHTS], i);
  s->need = p[P_NEED].real;
  if (s->need > total)
    return fdi_param_error(ctx, P_NEED, "is %g; the weights sum to %g: no vote reaches it", s->need,
                           total);
  s->policy = (int)p[P_POLICY].integer;
  /* the cause counts on its own scan: confirm = 0 and one scan's worth are the same */
  s->confirm_scans = scans_for(p[P_CONFIRM].real, ctx->dt);
  s->release_scans = scans_for(p[P_RELEASE].real, ctx->dt);
  diagnosis_reset(s);
  return FDI_OK;
}

static void diagnosis_step(void *state, const fdi_io *io) {
  diagnosis_state *s = state;
  const fdi_signal *f = io->in[0];
  double vote = 0.0, unknown = 0.0;
  uint8_t q = FDI_GOOD;
  int rose = 0;
  for (int i = 0; i < s->n; i++) {
    if (!fdi_usable(&f[i])) {
      unknown += s->w[i];
      continue;
    }
    q = fdi_worst(q, f[i].q);
    if (f[i].v >= 0.5) {
      vote += s->w[i];
      if (!rose) rose = i + 1;
    }
  }
  int cause = vote >= s->need;
  /* the flags that cannot be read could have turned the decision */
  if (unknown > 0.0 && !cause && vote + unknown >= s->need) q = FDI_UNCERTAIN;
  if (cause) {
    if (s->held == 0 && !s->diag) s->first = rose;
    s->held++, s->gone = 0;
    if (s->held >= s->confirm_scans) s->diag = 1;
  } else {
    s->held = 0, s->gone++;
    if (s->diag && s->policy == POLICY_AUTO && s->gone >= s->release_scans) s->diag = 0;
    if (!s->diag) s->first = 0;
  }
  const fdi_signal *r = io->in_connected[1] ? &io->in[1][0] : NULL;
  int reset_now = r && fdi_usable(r) && r->v >= 0.5;
  if (reset_now && !s->reset_was && s->policy == POLICY_LATCHED && s->diag) {
    if (cause)
      s->refused++;
    else
      s->diag = 0, s->first = 0;
  }
  s->reset_was = reset_now;
  int pending = cause && !s->diag;
  fdi_set(&io->out[0][0], s->diag, q);
  fdi_set(&io->out[1][0], vote, unknown > 0.0 ? FDI_UNCERTAIN : q);
  fdi_set(&io->out[2][0], pending, q);
  fdi_set(&io->out[3][0], s->first, q);
  fdi_set(&io->out[4][0], (double)s->refused, FDI_GOOD);
}

const fdi_block_type fdi_type_diagnosis = {
    .name = "diagnosis",
    .summary = "Detectors' flags combined by a weighted vote into one diagnosis, with a "
               "confirmation time and an auto or latched reset policy (seed 001)",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(diagnosis_state),
    .init = diagnosis_init,
    .step = diagnosis_step,
    .reset = diagnosis_reset,
};
