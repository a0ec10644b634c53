/* bad_tables.c - a plugin whose entry hands back a type count with no table of types (and,
 * through FDI_TEST_BAD_PLUGIN, other broken tables): the loader must refuse it, not crash. */
#include <stdlib.h>
#include <string.h>

#include <fdi/plugin.h>

static void step(void *state, const fdi_io *io) {
  (void)state;
  (void)io;
}
static fdi_status init(void *state, fdi_init_ctx *ctx) {
  (void)state;
  (void)ctx;
  return FDI_OK;
}

static const fdi_port_desc unnamed_port[] = {{.name = NULL}};
static const fdi_block_type unnamed_output = {.name = "bad.unnamed_output",
                                              .outputs = unnamed_port,
                                              .n_outputs = 1,
                                              .init = init,
                                              .step = step};
static const fdi_block_type *const one_type[] = {&unnamed_output};

static const fdi_plugin no_table = {.abi_version = FDI_ABI_VERSION, .name = "bad", .n_types = 1};
static const fdi_plugin negative = {
    .abi_version = FDI_ABI_VERSION, .name = "bad", .types = one_type, .n_types = -3};
static const fdi_plugin port = {
    .abi_version = FDI_ABI_VERSION, .name = "bad", .types = one_type, .n_types = 1};

FDI_PLUGIN_EXPORT const fdi_plugin *fdi_plugin_entry(void);
FDI_PLUGIN_EXPORT const fdi_plugin *fdi_plugin_entry(void) {
  const char *which = getenv("FDI_TEST_BAD_PLUGIN");
  if (which && strcmp(which, "negative") == 0) return &negative;
  if (which && strcmp(which, "port") == 0) return &port;
  return &no_table;
}
