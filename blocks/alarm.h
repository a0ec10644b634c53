/*
 * alarm.h - the alarm block's state, shared with the engine's alarm API (engine/alarms.c), which
 * reads the alarm list and queues operator commands for the next scan. Nothing here allocates.
 */
#ifndef FDI_BLOCKS_ALARM_H
#define FDI_BLOCKS_ALARM_H

#include <stdint.h>

#include "fdi/alarms.h"
#include "fdi/block.h"

#define FDI_ALARM_NAME_LEN    80
#define FDI_ALARM_RING        128 /* annunciations remembered for the rolling 10-minute rate */
#define FDI_ALARM_CHATTER_MAX 8

/* Operator commands waiting for the next scan (bits of alarm_record.pending). */
enum {
  ALARM_CMD_ACK = 1 << 0,
  ALARM_CMD_SHELVE = 1 << 1,
  ALARM_CMD_UNSHELVE = 1 << 2,
  ALARM_CMD_REMOVE = 1 << 3,
  ALARM_CMD_RESTORE = 1 << 4
};

typedef struct {
  char name[FDI_ALARM_NAME_LEN];
  uint8_t state;       /* fdi_alarm_state */
  uint8_t raw;         /* the condition as read (held while BAD) */
  uint8_t active;      /* the condition after on- and off-delay */
  uint8_t latching;    /* returns to normal only when reset (acknowledged) after it clears */
  uint8_t removed;     /* out of service */
  uint8_t removed_cfg; /* out_of_service as configured (what a reset returns to) */
  uint8_t shelved;     /* shelved until shelved_until */
  uint8_t chattering;  /* annunciated chatter_n times within chatter_window */
  uint8_t quality;     /* 1 for a channel's bad-quality alarm */
  uint8_t seen;        /* its input has been usable since the start (arms the bad alarm) */
  int priority;
  unsigned pending; /* ALARM_CMD_* */
  double pending_shelve;
  double t_raw;     /* when raw last changed */
  double t_raised;  /* last annunciation, -1 never */
  double t_changed; /* last state change */
  double t_active;  /* when the condition (after delay) became active, -1 inactive */
  double shelved_until;
  double count; /* annunciations */
  double chatter_episodes;
  double recent[FDI_ALARM_CHATTER_MAX]; /* the last annunciation times, for chattering */
  int n_recent;
} alarm_record;

typedef struct {
  int n;       /* process alarms; records n..2n-1 are their bad-quality alarms */
  int n_total; /* n, or 2n with bad-quality alarms */
  int first_out;
  double last_ack;
  double *last_edge; /* per-record previous ACK_EACH / SHELVE inputs, 2 per process alarm */
  alarm_record *rec;
  const fdi_param_value *on_delay, *off_delay; /* per process alarm (1 or n elements) */
  double shelve_time, standing_time, chatter_window;
  int chatter_n, flood_on, flood_off;
  const fdi_param_value *suppressible;
  /* rolling annunciation times (for the rate and floods), oldest first from head */
  double ring[FDI_ALARM_RING];
  int ring_head, ring_count;
  /* metrics */
  fdi_alarm_metrics m;
  double period_start; /* the fixed 10-minute period being counted */
  int period_count;
  int in_flood;
  double flood_start;
  double t_first;
  int started;
} alarm_state;

/* Queues command cmd (ALARM_CMD_*) for record i; shelve takes a duration in s (0: the block's
 * shelve_time). Applied at the next scan. */
void fdi_alarm_queue(alarm_state *s, int i, unsigned cmd, double duration);
/* The run's figures at time t_now, the current partial period and flood included. */
void fdi_alarm_metrics_of(const alarm_state *s, double t_now, fdi_alarm_metrics *m);

#endif
