/* alarms.c - the host's view of a diagram's alarm blocks (fdi/alarms.h): list, read, command. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/alarms.h"
#include "fdi/fdi.h"

const char *fdi_alarm_state_str(int state) {
  static const char *const names[] = {"normal",  "unack",   "acked",      "rtn-unack",
                                      "latched", "shelved", "suppressed", "out-of-service"};
  return state >= 0 && state < FDI_ALARM_N_STATES ? names[state] : "?";
}

const char *fdi_alarm_priority_str(int priority) {
  static const char *const names[] = {"critical", "high", "medium", "low"};
  return priority >= 1 && priority <= 4 ? names[priority - 1] : "?";
}

/* The board's capability and state, or NULL when block is not an alarm board. */
static const fdi_alarm_board_ops *board_of(const fdi_engine *e, int block, void **state) {
  const fdi_block_type *t = e ? fdi_engine_block_type(e, block) : NULL;
  if (!t || !t->alarm_board) return NULL;
  *state = fdi_engine_block_state(e, block);
  return t->alarm_board;
}

int fdi_alarm_count(const fdi_engine *e, int block) {
  void *s;
  const fdi_alarm_board_ops *b = board_of(e, block, &s);
  return b && b->count ? b->count(s) : -1;
}

int fdi_alarm_find(const fdi_engine *e, int block, const char *name) {
  void *s;
  const fdi_alarm_board_ops *b = board_of(e, block, &s);
  if (!b || !b->count || !b->get || !name) return -1;
  int n = b->count(s);
  fdi_alarm_info a;
  for (int i = 0; i < n; i++)
    if (b->get(s, i, &a) == FDI_OK && a.name && strcmp(a.name, name) == 0) return i;
  char *end;
  long i = strtol(name, &end, 10);
  return *name && !*end && i >= 0 && i < n ? (int)i : -1;
}

fdi_status fdi_alarm_get(const fdi_engine *e, int block, int i, fdi_alarm_info *info) {
  void *s;
  const fdi_alarm_board_ops *b = board_of(e, block, &s);
  return b && b->get ? b->get(s, i, info) : FDI_ERR_NOT_FOUND;
}

fdi_status fdi_alarm_get_metrics(const fdi_engine *e, int block, fdi_alarm_metrics *m) {
  void *s;
  const fdi_alarm_board_ops *b = board_of(e, block, &s);
  if (!b || !b->metrics) return FDI_ERR_NOT_FOUND;
  /* the time of the last scan: the engine's clock is already at the next tick */
  b->metrics(s, fdi_engine_time(e) - fdi_engine_base_tick(e), m);
  return FDI_OK;
}

fdi_status fdi_alarm_command(fdi_engine *e, int block, const char *verb, int i, double duration,
                             char *err, size_t len) {
  void *s;
  const fdi_alarm_board_ops *b = board_of(e, block, &s);
  if (!b || !b->command) {
    snprintf(err, len, "block '%s' is not an alarm block",
             e && fdi_engine_block_name(e, block) ? fdi_engine_block_name(e, block) : "?");
    return FDI_ERR_NOT_FOUND;
  }
  int n = b->count ? b->count(s) : 0;
  if (i < -1 || i >= n) {
    snprintf(err, len, "block '%s' has alarms 0 to %d, not %d", fdi_engine_block_name(e, block),
             n - 1, i);
    return FDI_ERR_NOT_FOUND;
  }
  return b->command(s, verb, i, duration, err, len);
}
