/* alarms.c - the host's view of a diagram's alarm blocks (fdi/alarms.h): list, read, command. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../blocks/alarm.h"
#include "../blocks/builtin.h"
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

static alarm_state *state_of(const fdi_engine *e, int block) {
  if (!e || fdi_engine_block_type(e, block) != &fdi_type_alarm) return NULL;
  return fdi_engine_block_state(e, block);
}

int fdi_alarm_count(const fdi_engine *e, int block) {
  const alarm_state *s = state_of(e, block);
  return s ? s->n_total : -1;
}

int fdi_alarm_find(const fdi_engine *e, int block, const char *name) {
  const alarm_state *s = state_of(e, block);
  if (!s || !name) return -1;
  for (int i = 0; i < s->n_total; i++)
    if (strcmp(s->rec[i].name, name) == 0) return i;
  char *end;
  long i = strtol(name, &end, 10);
  return *name && !*end && i >= 0 && i < s->n_total ? (int)i : -1;
}

int fdi_alarm_get(const fdi_engine *e, int block, int i, fdi_alarm_info *info) {
  const alarm_state *s = state_of(e, block);
  if (!s || i < 0 || i >= s->n_total) return FDI_ERR_NOT_FOUND;
  const alarm_record *r = &s->rec[i];
  *info = (fdi_alarm_info){.name = r->name,
                           .state = (fdi_alarm_state)r->state,
                           .priority = r->priority,
                           .active = r->active,
                           .quality = r->quality,
                           .latching = r->latching,
                           .chattering = r->chattering,
                           .t_raised = r->t_raised,
                           .t_changed = r->t_changed,
                           .shelved_until = r->shelved ? r->shelved_until : -1.0,
                           .count = r->count};
  return FDI_OK;
}

int fdi_alarm_get_metrics(const fdi_engine *e, int block, fdi_alarm_metrics *m) {
  const alarm_state *s = state_of(e, block);
  if (!s) return FDI_ERR_NOT_FOUND;
  /* the time of the last scan: the engine's clock is already at the next tick */
  fdi_alarm_metrics_of(s, fdi_engine_time(e) - fdi_engine_base_tick(e), m);
  return FDI_OK;
}

int fdi_alarm_command(fdi_engine *e, int block, const char *verb, int i, double duration, char *err,
                      size_t len) {
  static const struct {
    const char *verb;
    unsigned cmd;
  } verbs[] = {{"ack", ALARM_CMD_ACK},       {"reset", ALARM_CMD_ACK},
               {"shelve", ALARM_CMD_SHELVE}, {"unshelve", ALARM_CMD_UNSHELVE},
               {"remove", ALARM_CMD_REMOVE}, {"restore", ALARM_CMD_RESTORE}};
  alarm_state *s = state_of(e, block);
  if (!s) {
    snprintf(err, len, "block '%s' is not an alarm block",
             e && fdi_engine_block_name(e, block) ? fdi_engine_block_name(e, block) : "?");
    return FDI_ERR_NOT_FOUND;
  }
  if (i < -1 || i >= s->n_total) {
    snprintf(err, len, "block '%s' has alarms 0 to %d, not %d", fdi_engine_block_name(e, block),
             s->n_total - 1, i);
    return FDI_ERR_NOT_FOUND;
  }
  for (size_t k = 0; k < sizeof verbs / sizeof verbs[0]; k++)
    if (verb && strcmp(verb, verbs[k].verb) == 0) {
      if (!(duration >= 0.0)) {
        snprintf(err, len, "a shelve duration must be 0 or more seconds, not %g", duration);
        return FDI_ERR_ARG;
      }
      fdi_alarm_queue(s, i, verbs[k].cmd, duration);
      return FDI_OK;
    }
  snprintf(err, len, "unknown alarm command '%s': ack, reset, shelve, unshelve, remove, restore",
           verb ? verb : "");
  return FDI_ERR_ARG;
}
