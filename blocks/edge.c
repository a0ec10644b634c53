/*
 * edge - IEC 61131-3's R_TRIG and F_TRIG: Q is 1 for the one scan in which CLK rises (r_trig) or
 * falls (f_trig). The memory starts FALSE, so a CLK TRUE on the first scan is a rising edge, as the
 * standard has it. A BAD CLK gives Q BAD and leaves the memory as it was (logic.h).
 */
#include "builtin.h"
#include "logic.h"

static const fdi_port_desc inputs[] = {{.name = "CLK", .description = "boolean input"}};
static const fdi_port_desc outputs[] = {{.name = "Q", .description = "1 on the edge's scan"}};

typedef struct {
  int m;
} edge_state;

static fdi_status edge_init(void *state, fdi_init_ctx *ctx) {
  (void)ctx;
  ((edge_state *)state)->m = 0;
  return FDI_OK;
}

static void edge_reset(void *state) { ((edge_state *)state)->m = 0; }

static void edge_eval(edge_state *s, const fdi_io *io, int rising) {
  const fdi_signal *c = &io->in[0][0];
  if (!fdi_usable(c)) {
    io->out[0][0].q = FDI_BAD;
    return;
  }
  int clk = fdi_true(c);
  fdi_set_bool(&io->out[0][0], rising ? clk && !s->m : !clk && s->m, c->q);
  s->m = clk;
}

static void r_step(void *state, const fdi_io *io) { edge_eval(state, io, 1); }
static void f_step(void *state, const fdi_io *io) { edge_eval(state, io, 0); }

#define EDGE_TYPE(id, nm, sum, stepfn)                                                             \
  const fdi_block_type id = {.name = nm,                                                           \
                             .summary = sum,                                                       \
                             .inputs = inputs,                                                     \
                             .n_inputs = 1,                                                        \
                             .outputs = outputs,                                                   \
                             .n_outputs = 1,                                                       \
                             .state_size = sizeof(edge_state),                                     \
                             .init = edge_init,                                                    \
                             .step = stepfn,                                                       \
                             .reset = edge_reset}

EDGE_TYPE(fdi_type_r_trig, "r_trig", "IEC rising-edge detector R_TRIG", r_step);
EDGE_TYPE(fdi_type_f_trig, "f_trig", "IEC falling-edge detector F_TRIG", f_step);
