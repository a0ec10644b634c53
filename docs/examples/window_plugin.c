/*
 * window_plugin.c - a complete plugin: one block type, `acme.window`, OUT = 1 while lo <= IN <=
 * hi, else 0 (the boolean convention of docs/engine.md), with a check at init that only code can
 * make (lo below hi). docs/writing-blocks.md builds it from a checkout with
 *
 *   cc -std=c11 -shared -fPIC -Iinclude docs/examples/window_plugin.c -o build/acme_window.so
 *
 * and after `make install` with `cc -shared -fPIC $(pkg-config --cflags fdi) ...`. It uses
 * nothing but <fdi/plugin.h>: the helpers there are inline, so it loads into any host, including
 * one linked statically against libfdi.a without -rdynamic.
 */
#include <fdi/plugin.h>

enum { P_LO, P_HI };

static const fdi_param_desc params[] = {
    FDI_REAL_PARAM(P_LO, "lo", 0.0, "low end", .required = 1),
    FDI_REAL_PARAM(P_HI, "hi", 0.0, "high end", .required = 1),
};
static const fdi_port_desc inputs[] = {{.name = "IN", .description = "signal"}};
static const fdi_port_desc outputs[] = {{.name = "OUT", .description = "1 inside [lo, hi]"}};

typedef struct {
  double lo, hi;
} window_state;

/* init: the state is zeroed and owned by the engine; ctx holds the validated parameters, the
 * task period ctx->dt and the outputs to preset. A failure names its parameter. */
static fdi_status window_init(void *state, fdi_init_ctx *ctx) {
  window_state *s = state;
  s->lo = ctx->params[P_LO].real;
  s->hi = ctx->params[P_HI].real;
  if (!(s->lo < s->hi))
    return fdi_param_error(ctx, P_HI, "hi = %g must exceed lo = %g", s->hi, s->lo);
  return FDI_OK;
}

/* step: once per scan, inputs in io->in[port][element], outputs in io->out; it never fails: a
 * bad input makes a BAD output. */
static void window_step(void *state, const fdi_io *io) {
  const window_state *s = state;
  const fdi_signal *u = &io->in[0][0];
  if (!fdi_usable(u)) {
    io->out[0][0].q = FDI_BAD;
    return;
  }
  io->out[0][0] = (fdi_signal){.v = u->v >= s->lo && u->v <= s->hi, .q = u->q};
}

static const fdi_block_type window = {
    .name = "acme.window",
    .summary = "1 while the input is inside [lo, hi]",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(window_state),
    .init = window_init,
    .step = window_step,
};

static const fdi_block_type *const types[] = {&window};
static const fdi_plugin plugin = {
    .abi_version = FDI_ABI_VERSION, .name = "acme", .types = types, .n_types = 1};

FDI_PLUGIN_EXPORT const fdi_plugin *fdi_plugin_entry(void) { return &plugin; }
