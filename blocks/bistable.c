/*
 * bistable - IEC 61131-3's SR (set dominant: Q1 = S1 OR (NOT R AND Q1)) and RS (reset dominant:
 * Q1 = NOT R1 AND (S OR Q1)). Q1 starts FALSE. A BAD input gives Q1 BAD and keeps the state.
 */
#include "builtin.h"
#include "logic.h"

static const fdi_port_desc sr_inputs[] = {{.name = "S1", .description = "set (dominant)"},
                                          {.name = "R", .description = "reset"}};
static const fdi_port_desc rs_inputs[] = {{.name = "S", .description = "set"},
                                          {.name = "R1", .description = "reset (dominant)"}};
static const fdi_port_desc outputs[] = {{.name = "Q1", .description = "the stored bit"}};

typedef struct {
  int q;
} bistable_state;

static fdi_status bistable_init(void *state, fdi_init_ctx *ctx) {
  (void)ctx;
  ((bistable_state *)state)->q = 0;
  return FDI_OK;
}

static void bistable_reset(void *state) { ((bistable_state *)state)->q = 0; }

static void bistable_eval(bistable_state *s, const fdi_io *io, int set_dominant) {
  const fdi_signal *a = &io->in[0][0], *b = &io->in[1][0];
  if (!fdi_usable(a) || !fdi_usable(b)) {
    io->out[0][0].q = FDI_BAD;
    return;
  }
  int set = fdi_true(a), rst = fdi_true(b);
  s->q = set_dominant ? set || (!rst && s->q) : !rst && (set || s->q);
  fdi_set_bool(&io->out[0][0], s->q, fdi_worst(a->q, b->q));
}

static void sr_step(void *state, const fdi_io *io) { bistable_eval(state, io, 1); }
static void rs_step(void *state, const fdi_io *io) { bistable_eval(state, io, 0); }

const fdi_block_type fdi_type_sr = {.name = "sr",
                                    .summary = "IEC set-dominant bistable SR",
                                    .inputs = sr_inputs,
                                    .n_inputs = 2,
                                    .outputs = outputs,
                                    .n_outputs = 1,
                                    .state_size = sizeof(bistable_state),
                                    .init = bistable_init,
                                    .step = sr_step,
                                    .reset = bistable_reset};
const fdi_block_type fdi_type_rs = {.name = "rs",
                                    .summary = "IEC reset-dominant bistable RS",
                                    .inputs = rs_inputs,
                                    .n_inputs = 2,
                                    .outputs = outputs,
                                    .n_outputs = 1,
                                    .state_size = sizeof(bistable_state),
                                    .init = bistable_init,
                                    .step = rs_step,
                                    .reset = bistable_reset};
