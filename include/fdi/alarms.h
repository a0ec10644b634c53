/*
 * fdi/alarms.h - alarm management (ISA-18.2 / IEC 62682): the states of an alarm, the EEMUA 191
 * metrics of a run, and the API a host uses to list a diagram's alarms and to act on them as an
 * operator (acknowledge, shelve, remove from service). The alarm block (docs/blocks/alarm.md)
 * keeps the states; commands given here are applied at the block's next scan.
 *
 *   int b = fdi_engine_find_block(e, "board");
 *   for (int i = 0; i < fdi_alarm_count(e, b); i++) {
 *     fdi_alarm_info a;
 *     fdi_alarm_get(e, b, i, &a);
 *     printf("%s %s\n", a.name, fdi_alarm_state_str(a.state));
 *   }
 *   fdi_alarm_command(e, b, "ack", -1, 0.0, err, sizeof err);   // acknowledge all
 */
#ifndef FDI_ALARMS_H
#define FDI_ALARMS_H

#include "block.h" /* fdi_status */
#include "export.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ISA-18.2's alarm states (its figure of the alarm state transitions, letters A-H). */
typedef enum {
  FDI_ALARM_NORMAL = 0,         /* A: condition clear, acknowledged */
  FDI_ALARM_UNACK = 1,          /* B: condition active, unacknowledged (annunciated) */
  FDI_ALARM_ACKED = 2,          /* C: condition active, acknowledged */
  FDI_ALARM_RTN_UNACK = 3,      /* D: returned to normal, not yet acknowledged */
  FDI_ALARM_LATCHED = 4,        /* E: a latching alarm, clear and acknowledged, awaiting reset */
  FDI_ALARM_SHELVED = 5,        /* F: shelved by the operator, until a timeout */
  FDI_ALARM_SUPPRESSED = 6,     /* G: suppressed by design (a plant-state condition) */
  FDI_ALARM_OUT_OF_SERVICE = 7, /* H: removed from service */
  FDI_ALARM_N_STATES
} fdi_alarm_state;

/* On the board: the alarm needs the operator (B-E). */
static inline int fdi_alarm_on_board(int state) {
  return state >= FDI_ALARM_UNACK && state <= FDI_ALARM_LATCHED;
}
/* Not yet acknowledged (B, D). */
static inline int fdi_alarm_unacked(int state) {
  return state == FDI_ALARM_UNACK || state == FDI_ALARM_RTN_UNACK;
}

/* Priorities, ISA-18.2 style: 1 is the most urgent. */
enum { FDI_PRIORITY_CRITICAL = 1, FDI_PRIORITY_HIGH, FDI_PRIORITY_MEDIUM, FDI_PRIORITY_LOW };

/* Alarm performance over a run (EEMUA 191, ISA-18.2 section 16), from the first scan on. */
typedef struct fdi_alarm_metrics {
  double annunciated;    /* alarms annunciated (each transition into UNACK) */
  double duration;       /* s observed */
  double per_10min;      /* average annunciation rate per 10 minutes */
  double peak_10min;     /* most annunciations within one fixed 10-minute period */
  double periods;        /* fixed 10-minute periods completed (the last partial one counts) */
  double flood_periods;  /* of those, periods with more than flood_on annunciations */
  double floods;         /* flood episodes: rolling 10-minute count above flood_on, until it
                            falls below flood_off */
  double flood_time;     /* s spent in floods */
  double chattering;     /* alarms that chattered (chatter_n annunciations within the window) */
  double chatter_events; /* annunciations that came while their alarm was chattering */
  double standing;       /* alarms active for longer than standing_time now */
  double standing_max;   /* most standing alarms at any scan */
  double acknowledged;   /* operator acknowledgements that changed a state */
  double shelved;        /* shelve actions */
} fdi_alarm_metrics;

typedef struct fdi_alarm_info {
  const char *name;
  fdi_alarm_state state;
  int priority;
  int active;  /* the condition, after on- and off-delay */
  int quality; /* 1: a bad-quality alarm (its channel's input is BAD) */
  int latching;
  int chattering;   /* 1 while it chatters */
  double t_raised;  /* last annunciation, s; -1 never */
  double t_changed; /* last state change, s */
  double shelved_until;
  double count; /* annunciations */
} fdi_alarm_info;

/* "normal", "unack", ... ; "?" when out of range */
FDI_API const char *fdi_alarm_state_str(int state);
/* "critical", "high", "medium", "low" */
FDI_API const char *fdi_alarm_priority_str(int priority);

struct fdi_engine;
/* Alarms of block `block` (fdi_engine_find_block), -1 when it is not an alarm board (a type
 * without the alarm_board capability of fdi/block.h). */
FDI_API int fdi_alarm_count(const struct fdi_engine *e, int block);
/* Index of the alarm called name in block `block`, or named by its 0-based index ("2"), -1. */
FDI_API int fdi_alarm_find(const struct fdi_engine *e, int block, const char *name);
FDI_API fdi_status fdi_alarm_get(const struct fdi_engine *e, int block, int i,
                                 fdi_alarm_info *info);
FDI_API fdi_status fdi_alarm_get_metrics(const struct fdi_engine *e, int block,
                                         fdi_alarm_metrics *m);
/* An operator's command to alarm i (-1: every alarm of the block): "ack" (acknowledge; resets a
 * latched alarm), "shelve" (for duration s, 0 the block's shelve_time; at most that), "unshelve",
 * "remove" (out of service), "restore". Applied at the block's next scan. FDI_OK, else the
 * reason in err (FDI_ERR_NOT_FOUND: no such board or alarm; FDI_ERR_ARG: an unknown verb). */
FDI_API fdi_status fdi_alarm_command(struct fdi_engine *e, int block, const char *verb, int i,
                                     double duration, char *err, size_t len);

#ifdef __cplusplus
}
#endif
#endif
