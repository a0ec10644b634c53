/*
 * fdi/live.h - a diagram or a plant run live over LCM: the bridge of libfdi-lcm (live/live.c),
 * which `fdi run` and `fdi plant` are a front to. A host links it with
 * `pkg-config --libs fdi-lcm` (and fdi-sim for a plant) and calls fdi_live_main.
 */
#ifndef FDI_LIVE_H
#define FDI_LIVE_H

#include <stdint.h>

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
  double loss; /* plant: fraction of samples not sent, at random (seeded): real-time loss */
} fdi_live_options;

/* Runs a plant (is_plant) or a diagram until its ticks are done, the peer is lost or a signal
 * stops it. Returns the exit status: 0, 1 (run failed, peer lost), 2 (usage), 3 (config). */
int fdi_live_main(int is_plant, const fdi_live_options *o);

#endif
