/*
 * logic - IEC 61131-3's AND, OR, XOR (n inputs; XOR true for an odd number of TRUE inputs, as
 * the standard extends it) and NOT, on the boolean convention of logic.h. Any BAD input: OUT BAD,
 * its last value held; otherwise OUT's quality is the worst of the inputs'.
 */
#include "builtin.h"
#include "logic.h"

enum { P_N };
enum { OP_AND, OP_OR, OP_XOR, OP_NOT };

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_N, "n", 2, "number of inputs (the IN width)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 64),
};

static const fdi_port_desc n_in[] = {
    {.name = "IN", .width_param = "n", .description = "boolean inputs"}};
static const fdi_port_desc one_in[] = {{.name = "IN", .description = "boolean input"}};
static const fdi_port_desc outputs[] = {{.name = "OUT", .description = "0 or 1"}};

typedef struct {
  int op;
} logic_state;

static fdi_status logic_init(void *state, fdi_init_ctx *ctx) {
  (void)ctx;
  (void)state;
  return FDI_OK;
}

static void logic_eval(const fdi_io *io, int op) {
  const fdi_signal *in = io->in[0];
  fdi_signal *y = &io->out[0][0];
  uint8_t q;
  if (!fdi_all_usable(in, io->in_width[0], &q)) {
    y->q = FDI_BAD;
    return;
  }
  int count = 0;
  for (int i = 0; i < io->in_width[0]; i++) count += fdi_true(&in[i]);
  int b = op == OP_AND   ? count == io->in_width[0]
          : op == OP_OR  ? count > 0
          : op == OP_XOR ? count % 2
                         : !count;
  fdi_set_bool(y, b, q);
}

static void and_step(void *state, const fdi_io *io) { (void)state, logic_eval(io, OP_AND); }
static void or_step(void *state, const fdi_io *io) { (void)state, logic_eval(io, OP_OR); }
static void xor_step(void *state, const fdi_io *io) { (void)state, logic_eval(io, OP_XOR); }
static void not_step(void *state, const fdi_io *io) { (void)state, logic_eval(io, OP_NOT); }

#define LOGIC_TYPE(id, nm, sum, ins, stepfn, np)                                                   \
  const fdi_block_type id = {.name = nm,                                                           \
                             .summary = sum,                                                       \
                             .inputs = ins,                                                        \
                             .n_inputs = 1,                                                        \
                             .outputs = outputs,                                                   \
                             .n_outputs = 1,                                                       \
                             .params = params,                                                     \
                             .n_params = np,                                                       \
                             .state_size = sizeof(logic_state),                                    \
                             .init = logic_init,                                                   \
                             .step = stepfn}

LOGIC_TYPE(fdi_type_and, "and", "IEC AND of n boolean inputs", n_in, and_step, 1);
LOGIC_TYPE(fdi_type_or, "or", "IEC OR of n boolean inputs", n_in, or_step, 1);
LOGIC_TYPE(fdi_type_xor, "xor", "IEC XOR of n boolean inputs (odd number TRUE)", n_in, xor_step, 1);
LOGIC_TYPE(fdi_type_not, "not", "IEC NOT", one_in, not_step, 0);
