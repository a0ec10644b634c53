/*
 * fdi/live.h - a diagram or a plant run live over LCM: the bridge of libfdi-lcm (live/live.c),
 * which `fdi run` and `fdi plant` are a front to. A host links it with
 * `pkg-config --libs fdi-lcm` (and fdi-sim for a plant) and calls fdi_live_run. The library
 * installs no signal handler, never exits, and says what it has to say through the host's
 * report function (standard error when it gives none).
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

/* What a line the run reports is. */
typedef enum {
  FDI_LIVE_EVENT,    /* an operator's view of the run: an alarm, a communication alarm, a command */
  FDI_LIVE_STATUS,   /* a status line (--show, every status_every samples) */
  FDI_LIVE_REJECTED, /* a message refused: malformed, not authenticated, replayed, out of range */
  FDI_LIVE_ERROR,    /* why the run did not start or stopped */
  FDI_LIVE_SUMMARY   /* the run's summary at its end: counts, the alarm figures */
} fdi_live_report;

/* A line (no newline) the library reports; user is the host's pointer. */
typedef void (*fdi_live_report_fn)(void *user, fdi_live_report kind, const char *line);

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
  /* Warm restarts of a diagram (docs/live.md, "Warm restarts"): its state is written to
   * `snapshot` every `snapshot_every` seconds of run time (0: not periodically), when
   * *snapshot_request becomes non-zero (the host's SIGUSR1 handler sets it; the library clears
   * it) and when the run ends; `restore` carries on from one (the plant's next sample is its
   * next scan). A plant takes neither: it restarts from its initial state. */
  const char *snapshot;
  double snapshot_every;
  const char *restore;
  volatile sig_atomic_t *snapshot_request;
  /* Where the run's lines go (NULL: standard error); while the terminal view is up they also
   * show in its log pane. */
  fdi_live_report_fn report;
  void *report_user;
} fdi_live_options;

/* Runs a plant (is_plant) or a diagram until its ticks are done, the peer is lost or the host
 * asks it to stop (o->stop). FDI_OK; FDI_ERR_CONFIG (the config, its lcm group or the key file
 * refused, said with file and line), FDI_ERR_ARG (a --show signal that is not there),
 * FDI_ERR_IO (LCM would not open, the peer was lost, the record not written), FDI_ERR_RUNTIME
 * (a block fault stopped the run), FDI_ERR_NOMEM; the reason is reported as FDI_LIVE_ERROR. */
FDI_API fdi_status fdi_live_run(int is_plant, const fdi_live_options *o);

/* An operator's command to a live diagram's alarm block (`fdi alarm`): publishes one
 * fdi.alarm_command_t on channel (NULL: FDI_ALARM_COMMANDS) at url (NULL: LCM's default) and
 * waits up to `wait` seconds for the diagram's fdi.alarm_reply_t on channel + "_REPLY" (0: does
 * not wait). alarm: a name or 0-based index, NULL or "*" for all. keys: the station's key file,
 * signed with operator_id's key (NULL: $FDI_LCM_KEYS; none: sent unsigned, said through report,
 * and a diagram with a key refuses it). FDI_OK applied (or sent, not waiting; err says which),
 * FDI_ERR_RUNTIME refused by the diagram (err: its reason), FDI_ERR_ARG an unknown command or
 * a bad duration or name, FDI_ERR_IO not sent (no LCM, the key file refused) or no answer. */
FDI_API fdi_status fdi_live_send_alarm_command(const char *url, const char *channel,
                                               const char *block, const char *alarm,
                                               const char *command, double duration,
                                               const char *operator_id, const char *keys,
                                               double wait, fdi_live_report_fn report, void *user,
                                               char *err, size_t len);

/* A diagram's answer to a parameter write (fdi set) or read (fdi get). */
typedef struct {
  int applied, verified; /* applied (or read); the answer's tag checked with a key here */
  double t;              /* the run's time then, s */
  int64_t scan;          /* the scan it takes effect at */
  char old[256], now[256], reason[256], role[16], sender[64];
} fdi_live_write_answer;

/* Writes target ("block.param") of a live diagram to value (config syntax; "" or NULL reads
 * it): publishes one fdi.write_command_t on channel (NULL: FDI_WRITES), signed with
 * operator_id's key from keys (NULL: $FDI_LCM_KEYS), and waits up to `wait` seconds for the
 * fdi.write_reply_t on channel + "_REPLY" into answer (may be NULL). err gets a line for the
 * user either way. FDI_OK applied (or read), FDI_ERR_RUNTIME refused by the diagram (err: its
 * reason), FDI_ERR_ARG a malformed target, FDI_ERR_IO not sent or no answer. */
FDI_API fdi_status fdi_live_send_write(const char *url, const char *channel, const char *target,
                                       const char *value, const char *operator_id, const char *keys,
                                       double wait, fdi_live_report_fn report, void *user,
                                       fdi_live_write_answer *answer, char *err, size_t len);

/* Listens on channel (NULL: FDI_ALARMS) for wait seconds and writes the latest state of every
 * alarm heard to out, one line each, and how many to *heard: with a key file (keys, else
 * $FDI_LCM_KEYS), only alarms whose tag verifies (the others are counted, through report).
 * FDI_OK, or FDI_ERR_IO (no LCM, the key file refused) or FDI_ERR_NOMEM, the reason in err. */
FDI_API fdi_status fdi_live_list_alarms(const char *url, const char *channel, const char *keys,
                                        double wait, FILE *out, int *heard,
                                        fdi_live_report_fn report, void *user, char *err,
                                        size_t len);

/* Writes a new key file at path (mode 0600, never over an existing file) with a random 32-byte
 * key for each of the n names (`fdi keygen`). FDI_OK, or FDI_ERR_IO with a message in err. */
FDI_API fdi_status fdi_live_keygen(const char *path, const char *const *names, int n, char *err,
                                   size_t len);

#ifdef __cplusplus
}
#endif
#endif
