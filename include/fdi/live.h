/*
 * fdi/live.h - a diagram or a plant run live over LCM: the bridge of libfdi-lcm (live/live.c),
 * which `fdi run` and `fdi plant` are a front to. A host links it with
 * `pkg-config --libs fdi-lcm` (and fdi-sim for a plant) and calls fdi_live_main.
 */
#ifndef FDI_LIVE_H
#define FDI_LIVE_H

#include "export.h"

#include <signal.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "fdi.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  const char *config;
  const char *url;     /* NULL: the config's lcm.url, else udpm on loopback */
  int lockstep;        /* 1 lockstep, 0 real time */
  double speed;        /* real time: 1 = wall clock, 2 = twice as fast */
  double pace;         /* plant in lockstep: at most this many times real time (0: no limit) */
  uint64_t ticks;      /* 0: the config's sim.ticks, else until stopped */
  double timeout;      /* > 0 overrides lcm.timeout */
  double peer_timeout; /* > 0 overrides lcm.peer_timeout */
  const char *record;  /* CSV of sim.record, one row per tick */
  const char *const *overrides;
  int n_overrides;
  int use_seed;
  uint64_t seed;
  const char *const *status; /* signals shown on the status line */
  int n_status;
  int status_every; /* ticks between status lines, 0 none */
  const int *drop;  /* plant: samples not published (to test loss handling) */
  int n_drop;
  double loss;  /* plant: fraction of samples not sent, at random (seeded): real-time loss */
  double onset; /* a fault's known onset, s, for the summary (NAN or 0 with has_onset 0) */
  int has_onset;
  int view; /* terminal view: -1 when stdout is a terminal, 0 off, 1 on */
  /* Security (docs/security.md): the key file (NULL: $FDI_LCM_KEYS, else lcm.security.keys),
   * the name this process signs as (NULL: $FDI_LCM_IDENTITY, else lcm.security.identity, else
   * "plant" or "diagram"), and whether a run without a key takes commands anyway. */
  const char *keys;
  const char *identity;
  int insecure;
  /* Types beyond the built-ins the config may name (fdi_sim_add_types for plants), as
   * fdi_load_options.add_types; NULL: the built-ins only. */
  fdi_status (*add_types)(fdi_registry *reg);
  /* The host's stop request: when it becomes non-zero (the host's SIGINT or SIGTERM handler
   * sets it) the run stops cleanly after the current sample. The library installs no signal
   * handler of its own. NULL: runs until done or the peer is lost. */
  const volatile sig_atomic_t *stop;
} fdi_live_options;

/* Runs a plant (is_plant) or a diagram until its ticks are done, the peer is lost or a signal
 * stops it. Returns the exit status: 0, 1 (run failed, peer lost), 2 (usage), 3 (config). */
FDI_API int fdi_live_main(int is_plant, const fdi_live_options *o);

/* An operator's command to a live diagram's alarm block (`fdi alarm`): publishes one
 * fdi.alarm_command_t on channel (NULL: FDI_ALARM_COMMANDS) at url (NULL: LCM's default) and
 * waits up to `wait` seconds for the diagram's fdi.alarm_reply_t on channel + "_REPLY" (0: does
 * not wait). alarm: a name or 0-based index, NULL or "*" for all. keys: the station's key file,
 * signed with operator_id's key (NULL: $FDI_LCM_KEYS; none: sent unsigned, and a diagram with a
 * key refuses it). Returns 0 applied (or sent,
 * not waiting), 1 refused by the diagram, -1 not sent or no answer; err says which, and why. */
FDI_API int fdi_live_send_alarm_command(const char *url, const char *channel, const char *block,
                                        const char *alarm, const char *command, double duration,
                                        const char *operator_id, const char *keys, double wait,
                                        char *err, size_t len);

/* Listens on channel (NULL: FDI_ALARMS) for wait seconds and prints the latest state of every
 * alarm heard, one line each: with a key file (keys, else $FDI_LCM_KEYS), only alarms whose tag
 * verifies (the others are
 * counted on standard error). Returns how many were heard, or -1 with a message in err. */
FDI_API int fdi_live_list_alarms(const char *url, const char *channel, const char *keys,
                                 double wait, FILE *out, char *err, size_t len);

/* Writes a new key file at path (mode 0600, never over an existing file) with a random 32-byte
 * key for each of the n names (`fdi keygen`). 0, or -1 with a message in err. */
FDI_API int fdi_live_keygen(const char *path, const char *const *names, int n, char *err,
                            size_t len);

#ifdef __cplusplus
}
#endif
#endif
