/* board_plugin.c - a plugin whose block type provides an alarm board (the alarm_board capability
 * of fdi/block.h): one alarm on its input, acknowledged through fdi/alarms.h as the built-in
 * board is. It shows that the host asks a type what it can do, not who it is. */
#include <stdio.h>
#include <string.h>

#include <fdi/alarms.h>
#include <fdi/plugin.h>

typedef struct {
  int active, state; /* fdi_alarm_state: NORMAL, UNACK, ACKED, RTN_UNACK */
  int ack_queued;
  double t_raised, t_changed, count;
} one_alarm;

static fdi_status init(void *state, fdi_init_ctx *ctx) {
  (void)ctx;
  memset(state, 0, sizeof(one_alarm));
  ((one_alarm *)state)->t_raised = -1.0;
  return FDI_OK;
}

static void step(void *state, const fdi_io *io) {
  one_alarm *a = state;
  int on = fdi_usable(&io->in[0][0]) && io->in[0][0].v > 0.5;
  if (a->ack_queued) { /* an acknowledgement: unack -> acked, rtn-unack -> normal */
    a->state = a->state == FDI_ALARM_UNACK       ? FDI_ALARM_ACKED
               : a->state == FDI_ALARM_RTN_UNACK ? FDI_ALARM_NORMAL
                                                 : a->state;
    a->ack_queued = 0, a->t_changed = io->t;
  }
  if (on && !a->active) a->state = FDI_ALARM_UNACK, a->t_raised = a->t_changed = io->t, a->count++;
  if (!on && a->active)
    a->state = a->state == FDI_ALARM_ACKED ? FDI_ALARM_NORMAL : FDI_ALARM_RTN_UNACK,
    a->t_changed = io->t;
  a->active = on;
  io->out[0][0] = (fdi_signal){.v = a->state, .q = FDI_GOOD};
}

static int count(const void *state) {
  (void)state;
  return 1;
}

static fdi_status get(const void *state, int i, fdi_alarm_info *info) {
  const one_alarm *a = state;
  if (i != 0) return FDI_ERR_NOT_FOUND;
  *info = (fdi_alarm_info){.name = "door open",
                           .state = (fdi_alarm_state)a->state,
                           .priority = FDI_PRIORITY_LOW,
                           .active = a->active,
                           .t_raised = a->t_raised,
                           .t_changed = a->t_changed,
                           .shelved_until = -1.0,
                           .count = a->count};
  return FDI_OK;
}

static fdi_status command(void *state, const char *verb, int i, double duration, char *err,
                          size_t len) {
  (void)i, (void)duration;
  if (!verb || strcmp(verb, "ack") != 0) {
    snprintf(err, len, "this board only acknowledges, not '%s'", verb ? verb : "");
    return FDI_ERR_ARG;
  }
  ((one_alarm *)state)->ack_queued = 1;
  return FDI_OK;
}

static const fdi_alarm_board_ops board = {.count = count, .get = get, .command = command};
static const fdi_port_desc in[] = {{.name = "IN", .description = "the door's switch"}};
static const fdi_port_desc out[] = {{.name = "STATE", .description = "the alarm's state"}};
static const fdi_block_type door = {.name = "acme.door",
                                    .summary = "one alarm, as a board of its own",
                                    .inputs = in,
                                    .n_inputs = 1,
                                    .outputs = out,
                                    .n_outputs = 1,
                                    .state_size = sizeof(one_alarm),
                                    .init = init,
                                    .step = step,
                                    .alarm_board = &board};
static const fdi_block_type *const types[] = {&door};
static const fdi_plugin plugin = {
    .abi_version = FDI_ABI_VERSION, .name = "acme", .types = types, .n_types = 1};

FDI_PLUGIN_EXPORT const fdi_plugin *fdi_plugin_entry(void);
FDI_PLUGIN_EXPORT const fdi_plugin *fdi_plugin_entry(void) { return &plugin; }
