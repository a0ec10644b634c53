/*
 * live.c - `fdi plant` and `fdi run`: a config's diagram exchanging signals over LCM with its
 * peer process, in lockstep or in real time. The `lcm` group of the config says what goes where:
 *
 *   lcm = {
 *     url = "udpm://239.255.76.67:7667?ttl=0";    # default; --lcm overrides
 *     timeout = 1.0;          # s: a sample not received in time -> inputs BAD, comm alarm
 *     peer_timeout = 5.0;     # s: nothing from the peer at all -> exit 1
 *     subscribe = ( { channel = "FDI_SENSORS"; block = "meas"; } );     # into an `input` block
 *     publish = (
 *       { channel = "FDI_COMMANDS"; type = "commands"; signals = ["lq.U[0]", "lq.U[1]"]; },
 *       { channel = "FDI_RESIDUALS"; type = "residuals"; signals = [...]; symptoms = [...];
 *         thresholds = [0.1, 0.1, 0.1]; },
 *       { channel = "FDI_DIAGNOSIS"; type = "alarm"; fault = "isolate.FAULT";
 *         candidates = "isolate.CANDIDATES"; names = ["h1 sensor", ...]; },
 *       { channel = "FDI_ALARMS"; type = "alarm"; board = "board"; refresh = 10.0; } );
 *     alarm_commands = "FDI_ALARM_COMMANDS";   # operators' ack/shelve/... (fdi alarm)
 *     receiver = "direct";    # udpm read on the scan's thread (udpm_rx.h); "lcm": LCM's thread
 *     spin = 200e-6;          # lockstep: s of polling for the peer's message before sleeping
 *   };
 *
 * Lockstep: the plant runs the first half of tick k (its outputs), publishes them as sample k,
 * waits for the commands answering sample k, then finishes the tick (integrates). The diagram
 * waits for sample k, runs its tick and answers. Both sides are deterministic and the result is
 * bit-identical to one process running both configs' blocks. Real time: the plant is paced by
 * the wall clock and applies the latest commands; the diagram runs on each sample.
 *
 * Everything here is the host's work (I/O between scans); the blocks stay free of it.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <libconfig.h>
#include <lcm/lcm.h>
#include <math.h>
#include <sched.h>
#include <unistd.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fdi/alarm_watch.h"
#include "fdi/csv.h"
#include "fdi/fdi.h"
#include "fdi_alarm_command_t.h"
#include "fdi_write_command_t.h"
#include "fdi_write_reply_t.h"
#include "fdi_alarm_reply_t.h"
#include "fdi_alarm_t.h"
#include "fdi_commands_t.h"
#include "fdi_residuals_t.h"
#include "fdi_signals_t.h"
#include "fdi/rng.h"
#include "fdi/live.h"
#include "auth.h"
#include "udpm_rx.h"
#include "view.h"
#include "wire.h"

enum { MAX_LINKS = 16, MAX_SIG = 64, RING = 1024, MAX_REJECT_LINES = 10 };
enum { T_SIGNALS, T_COMMANDS, T_RESIDUALS, T_ALARM };

typedef struct {
  int type;
  char channel[128];
  int n;
  fdi_ref ref[MAX_SIG];
  char *names[MAX_SIG];
  /* residuals */
  int n_sym;
  fdi_ref sym[MAX_SIG];
  double thr[MAX_SIG];
  /* alarm */
  fdi_ref fault, cand[MAX_SIG];
  int n_cand, n_fault_names, last_fault;
  char *fault_names[MAX_SIG];
  char block[128];
  int board;      /* an alarm block's alarms (board = "..."), -1 for a diagnosis */
  double refresh; /* wall-clock s between full lists of the board's alarms, 0 none */
  double last_refresh;
  int64_t counter; /* the last auth counter sent on this channel (auth_t) */
} pub_link;

typedef struct live live;

typedef struct {
  live *L;
  int type; /* T_SIGNALS or T_COMMANDS */
  char channel[128];
  int block, width;
  fdi_ref ref[MAX_SIG];
  /* Samples by sequence number: slot seq % RING holds sample seq, or -1 (ring_seq). */
  int64_t *ring_seq;
  double *ring_v; /* RING x width */
  uint8_t *ring_q;
  int64_t next;    /* the next sample to consume: older ones are duplicates or late */
  int64_t newest;  /* the newest accepted, -1 before */
  int64_t applied; /* plant: the sample whose commands were applied last, -1 before */
  int64_t skip_to; /* diagram: scans before this were skipped to catch up */
  int64_t far_seq; /* the last sequence number far ahead of `next` */
  int far_count;   /* how many of those in a row */
  double held_v[MAX_SIG];
  uint8_t held_q[MAX_SIG];
  double fallback[MAX_SIG]; /* plant: commands applied once the held ones are too old */
  int n_fallback;
  double last_rx; /* wall time of the last accepted message */
  long accepted, rejected, lost, duplicates, skipped, out_of_range, stale, comm_alarms;
  int in_alarm;
  int repeat; /* the peer sent a sample we had answered already: it missed our answer */
  /* Who may send here (lcm.subscribe's `from`), and the epochs and counters heard (auth.h). */
  char from[FDI_AUTH_MAX_SENDERS][FDI_WIRE_MAX_SENDER + 1];
  int n_from;
  fdi_replay replay;
  int64_t offset; /* diagram: this scan = the peer's seq + offset (a peer that joined mid-run) */
  long unauthenticated, replayed, ahead, rejoined;
} sub_link;

struct live {
  fdi_engine *e;
  lcm_t *lcm;
  fdi_udpm_rx *rx;     /* udpm received on this thread (lcm.receiver = "direct"), or NULL */
  int receiver_direct; /* lcm.receiver: 1 direct (default), 0 LCM's own receive thread */
  double spin;         /* lcm.spin: lockstep, s of polling before sleeping for a message */
  const char *path;
  double timeout, peer_timeout;
  int lockstep, readonly;
  double speed;
  double pace; /* lockstep plant: at most this many times real time, 0 none */
  pub_link pub[MAX_LINKS];
  int n_pub;
  sub_link sub[MAX_LINKS];
  int n_sub;
  FILE *log;                 /* the terminal view's log pane while the view is up, else NULL */
  fdi_live_report_fn report; /* the host's, or NULL: standard error */
  void *report_user;
  int64_t last_done;    /* diagram: the last sample answered, -1 before */
  int64_t current;      /* the sample of the scan under way */
  int64_t first_seq;    /* diagram: the scan this process started at (a restored snapshot's tick) */
  const char *snapshot; /* diagram: where its snapshots go, NULL none */
  double snapshot_every, next_snapshot; /* s of run time; the next one due */
  volatile sig_atomic_t *snapshot_request;
  long snapshots;
  int is_plant;
  long overruns, not_sent;
  double worst_late;
  /* Lockstep: the time from the peer's message being complete (the wait over) to this
   * process's answer sent, summed over the samples answered: this process's share of each
   * sample's round trip (summary). answer_from: the wait's end, 0 when none is open. */
  double answer_from, answer_sum;
  long answers;
  double last_t;
  int status_every;
  fdi_ref status[MAX_SIG];
  char status_label[MAX_SIG][64];
  int n_status;
  fdi_alarm_watch *watch;
  char alarm_commands[128]; /* channel of operators' alarm commands, "" none */
  char alarm_replies[128];  /* where each command is answered (alarm_reply_t) */
  char writes[128];         /* channel of parameter writes (write_command_t), "" none */
  char write_replies[128];  /* where each is answered and audited (write_reply_t) */
  char engineers[FDI_AUTH_MAX_SENDERS][FDI_WIRE_MAX_SENDER + 1]; /* the engineer role */
  int n_engineers;
  fdi_replay write_replay;
  int64_t write_counter;
  long writes_applied, writes_refused;
  /* a replayed log: the writes the recorded run applied (its answers), to make at their scans */
  struct replay_write {
    int64_t scan;
    char text[3 * FDI_WIRE_MAX_STRING + 4];
  } replay_writes[64];
  int n_replay_writes;
  int64_t reply_counter;
  long commands_applied, commands_refused;
  fdi_view *view;
  const volatile sig_atomic_t
      *stop; /* set by the host (its signal handler): stop after this scan */
  /* Security (docs/security.md): the key file, this process's name and run, the senders whose
   * operator commands are taken, the replay window of that channel. */
  fdi_auth *auth;
  int insecure;    /* no key: take commands anyway (--insecure) */
  double max_skew; /* s: a message sent further from this clock is refused */
  char identity[FDI_WIRE_MAX_SENDER + 1];
  int64_t epoch;
  int64_t comm_counter; /* FDI_COMM_ALARMS */
  char operators[FDI_AUTH_MAX_SENDERS][FDI_WIRE_MAX_SENDER + 1];
  int n_operators; /* 0: every key holder that is neither this process nor a subscription's peer */
  fdi_replay cmd_replay;
  unsigned char *tx; /* one encoded message, signed in place */
  size_t tx_cap;
  long not_encoded;
  /* Real time: the diagram's scan k is due at anchor + k P (its clock: a window on the samples
   * it accepts); the plant re-anchors after a stall. */
  double anchor, P;
  long stalls;
  double stalled_for;
};

/* The host asks a run to stop through fdi_live_options.stop (its signal handler sets it): the
 * library installs no handler and keeps no flag of its own. */
static const volatile sig_atomic_t never_stop = 0;

/* Every line the run has to say goes through here: to the host's report function when it gave
 * one, into the terminal view's log pane while the view is up, else to standard error. */
static void say(const live *L, fdi_live_report kind, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void say(const live *L, fdi_live_report kind, const char *fmt, ...) {
  char line[2048];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  if (L->report) L->report(L->report_user, kind, line);
  if (L->log) {
    fprintf(L->log, "%s\n", line);
    fflush(L->log);
  } else if (!L->report) {
    fprintf(stderr, "%s\n", line);
  }
}

static double wall(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- Config ----------------------------------------------------------------------------- */

static int fail(char *err, size_t len, const char *path, int line, const char *msg,
                const char *what) {
  snprintf(err, len, "%s:%d: lcm: %s%s%s", path, line, msg, what ? " " : "", what ? what : "");
  return -1;
}

/* A channel LCM can carry: 1 to 63 characters (LCM_MAX_CHANNEL_NAME_LENGTH). */
static int bad_channel(const char *ch, char *err, size_t len, const char *path, int line) {
  if (strlen(ch) >= 1 && strlen(ch) <= LCM_MAX_CHANNEL_NAME_LENGTH) return 0;
  char msg[160];
  snprintf(msg, sizeof msg, "channel names are 1 to %d characters (LCM's limit), not %zu:",
           LCM_MAX_CHANNEL_NAME_LENGTH, strlen(ch));
  return fail(err, len, path, line, msg, ch);
}

static int take_refs(live *L, const config_setting_t *arr, fdi_ref *refs, char **names, int *n,
                     char *err, size_t len) {
  if (!arr || !config_setting_is_aggregate(arr))
    return fail(err, len, L->path, arr ? (int)config_setting_source_line(arr) : 0,
                "expected an array of signal names", NULL);
  *n = config_setting_length(arr);
  if (*n > MAX_SIG)
    return fail(err, len, L->path, (int)config_setting_source_line(arr), "too many signals", NULL);
  for (int i = 0; i < *n; i++) {
    const config_setting_t *el = config_setting_get_elem(arr, (unsigned)i);
    const char *s = config_setting_get_string(el);
    if (!s || fdi_engine_find(L->e, s, &refs[i]) != FDI_OK)
      return fail(err, len, L->path, (int)config_setting_source_line(el),
                  s ? fdi_engine_error(L->e) : "signal names are strings", NULL);
    const char *label = fdi_engine_label(L->e, refs[i]); /* the config's labels = (...) */
    if (names) names[i] = strdup(label ? label : s);
  }
  return 0;
}

/* A list of at least min and at most FDI_AUTH_MAX_SENDERS sender names (`from`, `operators`). */
static int take_senders(live *L, const config_setting_t *list, const char *what, int min,
                        char (*names)[FDI_WIRE_MAX_SENDER + 1], int *n_out, char *err, size_t len) {
  int line = (int)config_setting_source_line(list);
  int n = config_setting_is_aggregate(list) ? config_setting_length(list) : -1;
  char msg[160];
  snprintf(msg, sizeof msg, "%s is a list of %d to %d sender names (the key file's)", what, min,
           FDI_AUTH_MAX_SENDERS);
  if (n < min || n > FDI_AUTH_MAX_SENDERS) return fail(err, len, L->path, line, msg, NULL);
  for (int j = 0; j < n; j++) {
    const char *nm = config_setting_get_string(config_setting_get_elem(list, (unsigned)j));
    if (!nm || !*nm || strlen(nm) > FDI_WIRE_MAX_SENDER)
      return fail(err, len, L->path, line, "sender names are strings of 1 to 63 characters:", what);
    snprintf(names[j], sizeof names[j], "%s", nm);
  }
  *n_out = n;
  return 0;
}

static int parse_links(live *L, const config_setting_t *g, char *err, size_t len) {
  const config_setting_t *subs = config_setting_get_member(g, "subscribe");
  for (int i = 0; subs && i < config_setting_length(subs); i++) {
    const config_setting_t *s = config_setting_get_elem(subs, (unsigned)i);
    const char *ch = NULL, *blk = NULL, *type = "signals";
    int line = (int)config_setting_source_line(s);
    if (L->n_sub == MAX_LINKS) return fail(err, len, L->path, line, "too many subscriptions", NULL);
    if (!config_setting_lookup_string(s, "channel", &ch) ||
        !config_setting_lookup_string(s, "block", &blk))
      return fail(err, len, L->path, line, "a subscription needs channel and block", NULL);
    if (bad_channel(ch, err, len, L->path, line)) return -1;
    config_setting_lookup_string(s, "type", &type);
    sub_link *k = &L->sub[L->n_sub];
    *k = (sub_link){.L = L, .newest = -1, .applied = -1, .far_seq = -1};
    snprintf(k->channel, sizeof k->channel, "%s", ch);
    k->type = strcmp(type, "commands") == 0 ? T_COMMANDS : T_SIGNALS;
    if (strcmp(type, "commands") && strcmp(type, "signals"))
      return fail(err, len, L->path, line, "subscription type must be signals or commands, not",
                  type);
    const config_setting_t *from = config_setting_get_member(s, "from");
    if (from) {
      if (take_senders(L, from, "from", 1, k->from, &k->n_from, err, len)) return -1;
    } else {
      /* the peer's own default name: a diagram takes samples from "plant", a plant commands
       * from "diagram" */
      snprintf(k->from[0], sizeof k->from[0], "%s", L->is_plant ? "diagram" : "plant");
      k->n_from = 1;
    }
    k->block = fdi_engine_find_block(L->e, blk);
    const fdi_block_type *t = fdi_engine_block_type(L->e, k->block);
    if (!t || !t->host_input)
      return fail(err, len, L->path, line,
                  "a subscription feeds an `input` block; no such block:", blk);
    for (int j = 0; j < MAX_SIG; j++) {
      char name[160];
      snprintf(name, sizeof name, "%s.OUT[%d]", blk, j);
      if (fdi_engine_find(L->e, name, &k->ref[j]) != FDI_OK) break;
      k->width = j + 1;
    }
    L->n_sub++;
    k->ring_seq = malloc(RING * sizeof *k->ring_seq);
    k->ring_v = malloc((size_t)RING * (size_t)k->width * sizeof *k->ring_v);
    k->ring_q = malloc((size_t)RING * (size_t)k->width);
    if (!k->ring_seq || !k->ring_v || !k->ring_q)
      return fail(err, len, L->path, line, "out of memory", NULL);
    for (int j = 0; j < RING; j++) k->ring_seq[j] = -1;
    const config_setting_t *fb = config_setting_get_member(s, "fallback");
    if (fb) {
      int n = config_setting_is_array(fb) ? config_setting_length(fb) : -1;
      if (n != k->width)
        return fail(err, len, L->path, (int)config_setting_source_line(fb),
                    "fallback must be an array with one number per element of the input block",
                    blk);
      for (int j = 0; j < n; j++) {
        const config_setting_t *el = config_setting_get_elem(fb, (unsigned)j);
        int et = config_setting_type(el);
        double x = et == CONFIG_TYPE_FLOAT ? config_setting_get_float(el)
                   : et == CONFIG_TYPE_INT ? config_setting_get_int(el)
                                           : NAN;
        if (!isfinite(x))
          return fail(err, len, L->path, (int)config_setting_source_line(el),
                      "fallback values must be finite numbers", NULL);
        k->fallback[j] = x;
      }
      k->n_fallback = n;
    }
  }
  const config_setting_t *pubs = config_setting_get_member(g, "publish");
  for (int i = 0; pubs && i < config_setting_length(pubs); i++) {
    const config_setting_t *s = config_setting_get_elem(pubs, (unsigned)i);
    const char *ch = NULL, *type = "signals";
    int line = (int)config_setting_source_line(s);
    if (L->n_pub == MAX_LINKS) return fail(err, len, L->path, line, "too many publications", NULL);
    if (!config_setting_lookup_string(s, "channel", &ch))
      return fail(err, len, L->path, line, "a publication needs a channel", NULL);
    if (bad_channel(ch, err, len, L->path, line)) return -1;
    config_setting_lookup_string(s, "type", &type);
    pub_link *p = &L->pub[L->n_pub];
    memset(p, 0, sizeof *p);
    snprintf(p->channel, sizeof p->channel, "%s", ch);
    if (!strcmp(type, "signals"))
      p->type = T_SIGNALS;
    else if (!strcmp(type, "commands"))
      p->type = T_COMMANDS;
    else if (!strcmp(type, "residuals"))
      p->type = T_RESIDUALS;
    else if (!strcmp(type, "alarm"))
      p->type = T_ALARM;
    else
      return fail(err, len, L->path, line,
                  "publication type must be signals, commands, residuals or alarm, not", type);
    p->board = -1;
    const char *board = NULL;
    if (p->type == T_ALARM && config_setting_lookup_string(s, "board", &board)) {
      p->board = fdi_engine_find_block(L->e, board);
      if (fdi_alarm_count(L->e, p->board) < 0)
        return fail(err, len, L->path, line,
                    "board must name an alarm block; no such block:", board);
      snprintf(p->block, sizeof p->block, "%s", board);
      p->refresh = 10.0;
      double x;
      if (config_setting_lookup_float(s, "refresh", &x)) p->refresh = x;
      if (!(p->refresh >= 0.0))
        return fail(err, len, L->path, line, "refresh must be 0 (never) or more seconds", NULL);
      p->last_refresh = -INFINITY;
    } else if (p->type == T_ALARM) {
      const char *fault = NULL, *cand = NULL;
      if (!config_setting_lookup_string(s, "fault", &fault) ||
          fdi_engine_find(L->e, fault, &p->fault) != FDI_OK)
        return fail(err, len, L->path, line,
                    "an alarm publication needs board = \"an alarm block\" or fault = "
                    "\"block.FAULT\"",
                    NULL);
      snprintf(p->block, sizeof p->block, "%.*s", (int)(strchr(fault, '.') - fault), fault);
      if (config_setting_lookup_string(s, "candidates", &cand)) {
        for (int j = 0; j < MAX_SIG; j++) {
          char name[200];
          snprintf(name, sizeof name, "%s[%d]", cand, j);
          if (fdi_engine_find(L->e, name, &p->cand[j]) != FDI_OK) break;
          p->n_cand = j + 1;
        }
      }
      const config_setting_t *names = config_setting_get_member(s, "names");
      for (int j = 0; names && j < config_setting_length(names) && j < MAX_SIG; j++) {
        const char *nm = config_setting_get_string(config_setting_get_elem(names, (unsigned)j));
        p->fault_names[j] = strdup(nm ? nm : "?");
        p->n_fault_names = j + 1;
      }
    } else {
      if (take_refs(L, config_setting_get_member(s, "signals"), p->ref, p->names, &p->n, err, len))
        return -1;
      /* names = [...]: what the message calls each element (h1 [mm]) instead of the port it
       * is read from (fault1.OUT); one per signal */
      const config_setting_t *nm = config_setting_get_member(s, "names");
      if (nm) {
        if (!config_setting_is_aggregate(nm) || config_setting_length(nm) != p->n) {
          char what[64];
          snprintf(what, sizeof what, "(%d signals)", p->n);
          return fail(err, len, L->path, (int)config_setting_source_line(nm),
                      "names must be a list of one string per signal", what);
        }
        for (int j = 0; j < p->n; j++) {
          const char *label = config_setting_get_string(config_setting_get_elem(nm, (unsigned)j));
          if (!label)
            return fail(err, len, L->path, (int)config_setting_source_line(nm), "names are strings",
                        NULL);
          free(p->names[j]);
          p->names[j] = strdup(label);
        }
      }
      if (p->type == T_RESIDUALS) {
        const config_setting_t *sym = config_setting_get_member(s, "symptoms");
        if (sym && take_refs(L, sym, p->sym, NULL, &p->n_sym, err, len)) return -1;
        const config_setting_t *thr = config_setting_get_member(s, "thresholds");
        for (int j = 0; j < p->n; j++) {
          const config_setting_t *el =
              thr ? config_setting_get_elem(thr,
                                            (unsigned)(config_setting_length(thr) == 1 ? 0 : j))
                  : NULL;
          p->thr[j] = el ? config_setting_get_float(el) : NAN;
        }
      }
    }
    L->n_pub++;
  }
  return 0;
}

/* lcm.writes = "CHANNEL" (parameters written while running, docs/live.md) and its replies
 * (lcm.write_replies, else the channel with _REPLY). */
static int parse_writes_channel(live *L, const config_setting_t *g, char *err, size_t len) {
  const config_setting_t *c = config_setting_get_member(g, "writes");
  if (!c) return 0;
  const char *ch = config_setting_get_string(c);
  int line = (int)config_setting_source_line(c);
  if (!ch || !*ch)
    return fail(err, len, L->path, line, "writes is the channel parameter writes come on, a string",
                NULL);
  if (bad_channel(ch, err, len, L->path, line)) return -1;
  snprintf(L->writes, sizeof L->writes, "%s", ch);
  const config_setting_t *r = config_setting_get_member(g, "write_replies");
  const char *rc = r ? config_setting_get_string(r) : NULL;
  if (r && !rc)
    return fail(err, len, L->path, (int)config_setting_source_line(r),
                "write_replies is the channel writes are answered on, a string", NULL);
  if (rc)
    snprintf(L->write_replies, sizeof L->write_replies, "%s", rc);
  else
    snprintf(L->write_replies, sizeof L->write_replies, "%s_REPLY", ch);
  return bad_channel(L->write_replies, err, len, L->path,
                     r ? (int)config_setting_source_line(r) : line)
             ? -1
             : 0;
}

static int parse_commands_channel(live *L, const config_setting_t *g, char *err, size_t len) {
  const config_setting_t *c = config_setting_get_member(g, "alarm_commands");
  if (!c) return 0;
  const char *ch = config_setting_get_string(c);
  if (!ch || !*ch)
    return fail(err, len, L->path, (int)config_setting_source_line(c),
                "alarm_commands is the channel operators' alarm commands come on, a string", NULL);
  if (bad_channel(ch, err, len, L->path, (int)config_setting_source_line(c))) return -1;
  int boards = 0;
  for (int i = 0; i < fdi_engine_block_count(L->e); i++) boards += fdi_alarm_count(L->e, i) >= 0;
  if (!boards)
    return fail(err, len, L->path, (int)config_setting_source_line(c),
                "alarm_commands given, but the diagram has no alarm block to take them", NULL);
  snprintf(L->alarm_commands, sizeof L->alarm_commands, "%s", ch);
  /* the answers: lcm.alarm_replies, else the command channel with _REPLY */
  const config_setting_t *r = config_setting_get_member(g, "alarm_replies");
  if (r) {
    const char *rc = config_setting_get_string(r);
    if (!rc || bad_channel(rc, err, len, L->path, (int)config_setting_source_line(r)))
      return rc ? -1
                : fail(err, len, L->path, (int)config_setting_source_line(r),
                       "alarm_replies is the channel the commands are answered on, a string", NULL);
    snprintf(L->alarm_replies, sizeof L->alarm_replies, "%s", rc);
  } else {
    snprintf(L->alarm_replies, sizeof L->alarm_replies, "%s_REPLY", ch);
    if (bad_channel(L->alarm_replies, err, len, L->path, (int)config_setting_source_line(c)))
      return -1;
  }
  return 0;
}

/* lcm.security = { keys = "FILE"; identity = "NAME"; max_skew = S; operators = [...];
 * insecure = false; }: what docs/security.md describes. keys_out gets the key file's path. */
static int parse_security(live *L, const config_setting_t *g, char *keys_out, size_t keys_len,
                          char *err, size_t len) {
  const config_setting_t *sec = config_setting_get_member(g, "security");
  L->max_skew = FDI_AUTH_MAX_SKEW;
  if (!sec) return 0;
  int line = (int)config_setting_source_line(sec);
  if (!config_setting_is_group(sec))
    return fail(err, len, L->path, line, "security is a group: { keys = \"FILE\"; ... }", NULL);
  static const char *const known[] = {"keys",      "identity", "max_skew",
                                      "operators", "insecure", "engineers"};
  for (int i = 0; i < config_setting_length(sec); i++) {
    const char *nm = config_setting_name(config_setting_get_elem(sec, (unsigned)i));
    int ok = 0;
    for (size_t j = 0; j < sizeof known / sizeof known[0]; j++) ok |= !strcmp(nm, known[j]);
    if (!ok)
      return fail(err, len, L->path,
                  (int)config_setting_source_line(config_setting_get_elem(sec, (unsigned)i)),
                  "security has keys, identity, max_skew, operators, engineers and insecure; not",
                  nm);
  }
  const char *v;
  if (config_setting_lookup_string(sec, "keys", &v)) snprintf(keys_out, keys_len, "%s", v);
  if (config_setting_lookup_string(sec, "identity", &v)) {
    if (!*v || strlen(v) > FDI_WIRE_MAX_SENDER)
      return fail(err, len, L->path, line, "identity is a name of 1 to 63 characters", NULL);
    snprintf(L->identity, sizeof L->identity, "%s", v);
  }
  const config_setting_t *ms = config_setting_get_member(sec, "max_skew");
  if (ms) {
    double x = config_setting_type(ms) == CONFIG_TYPE_FLOAT ? config_setting_get_float(ms)
               : config_setting_type(ms) == CONFIG_TYPE_INT ? config_setting_get_int(ms)
                                                            : NAN;
    if (!(x > 0.0 && x <= 86400.0))
      return fail(err, len, L->path, (int)config_setting_source_line(ms),
                  "max_skew is the most seconds (0 to 86400) a message's send time may differ "
                  "from this host's clock",
                  NULL);
    L->max_skew = x;
  }
  int b;
  if (config_setting_lookup_bool(sec, "insecure", &b)) L->insecure = b;
  const config_setting_t *ops = config_setting_get_member(sec, "operators");
  if (ops) {
    if (take_senders(L, ops, "operators", 0, L->operators, &L->n_operators, err, len)) return -1;
    if (L->n_operators == 0) L->n_operators = -1; /* an empty list: nobody */
  }
  const config_setting_t *eng = config_setting_get_member(sec, "engineers");
  if (eng && take_senders(L, eng, "engineers", 0, L->engineers, &L->n_engineers, err, len))
    return -1;
  return 0;
}

/* How messages are taken: lcm.receiver (direct or LCM's thread) and lcm.spin (lockstep). */
static int parse_receiving(live *L, const config_setting_t *g, char *err, size_t len) {
  L->receiver_direct = 1;
  L->spin = 200e-6;
  const config_setting_t *sp = config_setting_get_member(g, "spin");
  if (sp) {
    double v = config_setting_get_float(sp);
    if (config_setting_type(sp) != CONFIG_TYPE_FLOAT || !(v >= 0.0 && v <= 0.01))
      return fail(err, len, L->path, (int)config_setting_source_line(sp),
                  "spin is 0 (sleep at once) to 0.01 s of polling for the peer's message before "
                  "sleeping, in lockstep",
                  NULL);
    L->spin = v;
  }
  const config_setting_t *r = config_setting_get_member(g, "receiver");
  if (r) {
    const char *v = config_setting_get_string(r);
    if (!v || (strcmp(v, "direct") != 0 && strcmp(v, "lcm") != 0))
      return fail(err, len, L->path, (int)config_setting_source_line(r),
                  "receiver is \"direct\" (udpm read on the scan's thread) or \"lcm\" (LCM's "
                  "receive thread)",
                  NULL);
    L->receiver_direct = strcmp(v, "direct") == 0;
  }
  return 0;
}

static int load_lcm_section(live *L, const char *path, const char *url_override, char *url,
                            size_t url_len, char *keys, size_t keys_len, char *err, size_t len) {
  config_t cfg;
  config_init(&cfg);
  if (config_read_file(&cfg, path) != CONFIG_TRUE) {
    snprintf(err, len, "%s:%d: %s", path, config_error_line(&cfg), config_error_text(&cfg));
    config_destroy(&cfg);
    return -1;
  }
  const config_setting_t *g = config_lookup(&cfg, "lcm");
  int rc = 0;
  snprintf(url, url_len, "%s", "udpm://239.255.76.67:7667?ttl=0");
  L->timeout = 1.0;
  L->peer_timeout = 5.0;
  if (!g) {
    snprintf(err, len, "%s: no `lcm` group: say what to subscribe to and publish (docs/live.md)",
             path);
    rc = -1;
  } else {
    const char *u;
    double x;
    if (config_setting_lookup_string(g, "url", &u)) snprintf(url, url_len, "%s", u);
    if (config_setting_lookup_float(g, "timeout", &x)) L->timeout = x;
    if (config_setting_lookup_float(g, "peer_timeout", &x)) L->peer_timeout = x;
    rc = parse_receiving(L, g, err, len);
    if (!rc) rc = parse_security(L, g, keys, keys_len, err, len);
    if (!rc) rc = parse_links(L, g, err, len);
    if (!rc) rc = parse_commands_channel(L, g, err, len);
    if (!rc) rc = parse_writes_channel(L, g, err, len);
  }
  if (url_override) snprintf(url, url_len, "%s", url_override);
  config_destroy(&cfg);
  return rc;
}

/* ---- Receiving ---------------------------------------------------------------------------- */

static void reject(sub_link *k, size_t size, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void reject(sub_link *k, size_t size, const char *fmt, ...) {
  k->rejected++;
  /* Say what each of the first rejections was, then only count them: a flood of garbage must
   * not flood the operator's log. */
  if (k->rejected > MAX_REJECT_LINES) return;
  char why[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(why, sizeof why, fmt, ap);
  va_end(ap);
  say(k->L, FDI_LIVE_REJECTED, "lcm: %s: rejected a message (%zu bytes): %s", k->channel, size,
      why);
  if (k->rejected == MAX_REJECT_LINES)
    say(k->L, FDI_LIVE_REJECTED, "lcm: %s: further rejections are counted, not shown", k->channel);
}

enum { ADMITTED, NOT_AUTHENTIC, REPLAYED };

/* Whether a decoded message may be taken (docs/security.md): with a key, its sender is one of
 * `from`, its tag verifies under that sender's key, it was sent within max_skew of this clock;
 * always, its (epoch, counter) is new on this channel. A replayed log (file://) is the user's
 * own file and is not checked for tags. *new_epoch: the sender (re)started; *first: heard here
 * for the first time. On refusal, why says why. */
static int admit(live *L, const char *channel, const void *data, int64_t utime,
                 const fdi_wire_auth *w, char (*from)[FDI_WIRE_MAX_SENDER + 1], int n_from,
                 fdi_replay *rp, int *new_epoch, int *first, char *why, size_t wl) {
  *new_epoch = *first = 0;
  if (L->auth && !L->readonly) {
    int allowed = 0;
    for (int i = 0; i < n_from; i++) allowed |= strcmp(from[i], w->sender) == 0;
    if (!allowed) {
      snprintf(why, wl, "sender '%.63s' may not send on this channel", w->sender);
      return NOT_AUTHENTIC;
    }
    fdi_auth_result r = fdi_auth_verify(L->auth, channel, data, w);
    if (r != FDI_AUTH_OK) {
      snprintf(why, wl, "%s '%.63s'",
               r == FDI_AUTH_UNKNOWN_SENDER ? "no key for its sender"
                                            : "its tag does not verify (forged, altered, moved "
                                              "from another channel or signed with another key): "
                                              "sender",
               w->sender);
      return NOT_AUTHENTIC;
    }
    double skew = 1e-6 * fabs((double)utime - (double)fdi_auth_now_us());
    if (!(skew <= L->max_skew)) {
      snprintf(why, wl,
               "sent %.3g s away from this host's clock (max_skew %g s): replayed, or the two "
               "clocks disagree",
               skew, L->max_skew);
      return NOT_AUTHENTIC;
    }
  }
  fdi_replay_verdict v = fdi_replay_admit(rp, w->sender, w->epoch, w->counter, first);
  if (v != FDI_REPLAY_FRESH && v != FDI_REPLAY_NEW_EPOCH) {
    snprintf(why, wl, "%s (sender '%.63s')", fdi_replay_text(v), w->sender);
    return REPLAYED;
  }
  *new_epoch = v == FDI_REPLAY_NEW_EPOCH;
  return ADMITTED;
}

/* Diagram: the peer (re)joined with its sample peer_seq: that sample is the scan now due, and
 * what came before from an earlier run of it is dropped. A rejoin after a restart leaves the
 * scans it missed BAD (lost) and is logged. */
static void rejoin(live *L, sub_link *k, int64_t peer_seq, int first) {
  int64_t here = L->last_done + 1;
  int64_t offset = here - peer_seq;
  if (first && offset == 0) return; /* the usual start: the peer's sample 0 is scan 0 */
  k->offset = offset;
  for (int i = 0; i < RING; i++) k->ring_seq[i] = -1;
  k->next = here;
  k->newest = here - 1;
  k->far_count = 0;
  if (!first) k->rejoined++;
  say(L, FDI_LIVE_EVENT, "t = %.2f s: %s: %s: its sample %lld is scan %lld from now on",
      fdi_engine_time(L->e), k->channel,
      first ? "the peer was already running" : "the peer restarted (a new run epoch)",
      (long long)peer_seq, (long long)here);
}

/* The newest sample the peer can have sent by now: lockstep, the one after the last answered;
 * real time, what the diagram's clock allows, with a margin of a few samples. A sample beyond
 * it is forged or from a confused peer: refused, never a new time base. */
static int64_t newest_possible(const live *L) {
  if (L->lockstep || L->anchor <= 0.0) return L->last_done + 1;
  double k = (wall() - L->anchor) / L->P;
  return L->first_seq + (int64_t)(k + 4.0 + 1e-3 * k);
}

/* Diagram, between two scans: a snapshot when one is due or asked for. Written whole or not at
 * all; a failure is said and the run goes on (the last good snapshot stays). */
static void maybe_snapshot(live *L, int at_end) {
  if (!L->snapshot) return;
  int asked = L->snapshot_request && *L->snapshot_request;
  double t = fdi_engine_time(L->e);
  int due = L->snapshot_every > 0.0 && t >= L->next_snapshot - 1e-9 * fdi_engine_base_tick(L->e);
  if (!asked && !due && !at_end) return;
  if (asked) *L->snapshot_request = 0;
  while (due && L->next_snapshot <= t + 1e-9 * fdi_engine_base_tick(L->e))
    L->next_snapshot += L->snapshot_every;
  char err[FDI_ERR_LEN];
  if (fdi_engine_snapshot_file(L->e, L->snapshot, err, sizeof err) != FDI_OK) {
    say(L, FDI_LIVE_ERROR, "t = %.2f s: snapshot %s not written: %s", t, L->snapshot, err);
    return;
  }
  L->snapshots++;
  if (asked || at_end)
    say(L, FDI_LIVE_EVENT, "t = %.2f s: snapshot written to %s%s", t, L->snapshot,
        asked ? " (asked for)" : "");
}

/* Raw handler: our own checked decoder (wire.c), so that no length field from the network is
 * trusted. A sample is placed in the ring by its sequence number: a lost sample leaves a gap
 * there, a late one still finds its place, a duplicate is recognised. */
static void on_message(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  (void)channel;
  sub_link *k = user;
  live *L = k->L;
  double v[MAX_SIG];
  int8_t q[MAX_SIG];
  fdi_wire_vector m;
  int64_t hash = k->type == T_SIGNALS ? __fdi_signals_t_get_hash() : __fdi_commands_t_get_hash();
  fdi_wire_error we = fdi_wire_decode_vector(rb->data, rb->data_size, hash, MAX_SIG, &m, v, q);
  if (we == FDI_WIRE_COUNT && m.n >= 0)
    return reject(k, rb->data_size, "n = %d values; at most %d are carried", (int)m.n, MAX_SIG);
  if (we != FDI_WIRE_OK) return reject(k, rb->data_size, "%s", fdi_wire_error_text(we));
  if (m.n != k->width)
    return reject(k, rb->data_size, "wrong number of values: %d, the input block has %d", (int)m.n,
                  k->width);
  char why[256];
  int new_epoch, first;
  int ad = admit(L, k->channel, rb->data, m.utime, &m.auth, k->from, k->n_from, &k->replay,
                 &new_epoch, &first, why, sizeof why);
  if (ad == NOT_AUTHENTIC) {
    k->unauthenticated++;
    return reject(k, rb->data_size, "not authenticated: %s", why);
  }
  if (ad == REPLAYED) {
    k->replayed++;
    return reject(k, rb->data_size, "%s", why);
  }
  /* a sender heard for the first time is a new epoch too (fdi_replay_admit) */
  if (!L->is_plant && new_epoch) rejoin(L, k, m.seq, first);
  int64_t seq = k->offset > 0 && m.seq > INT64_MAX - k->offset ? INT64_MAX : m.seq + k->offset;
  if (!L->is_plant && seq > newest_possible(L)) {
    k->ahead++;
    return reject(k, rb->data_size,
                  "sample %lld is ahead of any the peer can have sent yet (at most %lld): "
                  "refused, not taken as a new time base",
                  (long long)seq, (long long)newest_possible(L));
  }
  if (seq < k->next) {
    /* Older than what was consumed. A repeat of the sample we answered last means the peer
     * missed our answer (lockstep): answer again. */
    if (seq == L->last_done) k->repeat = 1;
    k->duplicates++;
    return;
  }
  if (L->is_plant && seq > L->current) {
    /* Commands answer samples: one for a sample not yet sent is forged or from another run. */
    return reject(k, rb->data_size, "answers sample %lld, not yet sent (the current one is %lld)",
                  (long long)seq, (long long)L->current);
  }
  if (seq - k->next >= RING) {
    /* Far ahead of what we expect. In real time a stalled diagram sees this when it resumes:
     * after three consecutive such samples it skips ahead (the skipped scans are overruns).
     * In lockstep the peer cannot be ahead, and a single forged number changes nothing. */
    k->far_count = k->far_seq < INT64_MAX && seq == k->far_seq + 1 ? k->far_count + 1 : 1;
    k->far_seq = seq;
    if (L->lockstep || k->far_count < 3)
      return reject(k, rb->data_size, "sequence number %lld far from the expected %lld",
                    (long long)seq, (long long)k->next);
    k->skip_to = seq;
    k->next = seq;
    for (int i = 0; i < RING; i++) k->ring_seq[i] = -1;
  }
  int slot = (int)(seq % RING);
  if (k->ring_seq[slot] == seq) {
    k->duplicates++;
    return;
  }
  k->ring_seq[slot] = seq;
  for (int i = 0; i < k->width; i++) {
    k->ring_v[slot * k->width + i] = v[i];
    k->ring_q[slot * k->width + i] = (uint8_t)(q[i] >= 0 && q[i] <= 2 ? q[i] : FDI_BAD);
  }
  if (seq > k->newest) k->newest = seq;
  k->accepted++;
  k->last_rx = wall();
}

static int has_sample(const sub_link *k, int64_t seq) {
  return seq >= 0 && k->ring_seq[seq % RING] == seq;
}

static void publish_all(live *L, int64_t seq, double t);

/* Handles what has come, waiting up to ms for something when nothing has; < 0 on failure. */
static int handle_messages(live *L, int ms) {
  return L->rx ? fdi_udpm_rx_handle(L->rx, ms) : lcm_handle_timeout(L->lcm, ms);
}

/* Handles messages until `ready(L, seq)` or until `deadline`. With a gap window, a sample that
 * is still missing when a later one has been there for `gap` seconds is given up (lost, or so
 * late that its scan is due). A repeated sample means the peer missed our answer: answer it. */
static void wait_for(live *L, int (*ready)(live *, int64_t), int64_t seq, double deadline,
                     double gap) {
  double gap_deadline = 0.0;
  for (;;) {
    int repeat = 0;
    for (int i = 0; i < L->n_sub; i++) repeat |= L->sub[i].repeat, L->sub[i].repeat = 0;
    if (repeat && L->last_done >= 0) publish_all(L, L->last_done, L->last_t);
    if ((ready && ready(L, seq)) || *L->stop) return;
    double now = wall();
    if (gap > 0.0 && gap_deadline == 0.0)
      for (int i = 0; i < L->n_sub; i++)
        if (L->sub[i].newest > seq) gap_deadline = now + gap;
    double until = gap_deadline > 0.0 ? fmin(deadline, gap_deadline) : deadline;
    if (now >= until) return;
    if (L->lockstep && L->spin > 0.0 && ready) {
      /* The peer answers within microseconds: look again without sleeping for a while, so that
       * neither side waits for a wake-up across processors (a fifth of a sample's cost became
       * five here); yielding between looks lets a peer on the same processor run at once. */
      double spin_until = fmin(until, now + L->spin);
      int got = 0;
      while (!got && !*L->stop && wall() < spin_until) {
        got = handle_messages(L, 0);
        if (!got) sched_yield(); /* a peer on this same processor runs at once */
      }
      if (got < 0) return;
      if (got > 0) continue;
    }
    int ms = (int)fmin((until - now) * 1000.0 + 1.0, 100.0);
    if (handle_messages(L, ms) < 0) return;
  }
}

/* Every subscription has sample seq, or has given it up (skipped past it). */
static int all_have(live *L, int64_t seq) {
  for (int i = 0; i < L->n_sub; i++)
    if (!has_sample(&L->sub[i], seq) && seq >= L->sub[i].next) return 0;
  return 1;
}

/* This process's trailer for the next message on a channel whose last counter is *counter. */
static fdi_auth_t auth_trailer(live *L, int64_t *counter) {
  fdi_auth_t a = {.sender = L->identity, .epoch = L->epoch, .counter = ++*counter};
  return a; /* tag zero: fdi_auth_sign fills it in place */
}

/* Publishes the n encoded bytes in L->tx on channel, signed when the run has a key. */
static void send_datagram(live *L, const char *channel, int n) {
  if (L->auth) fdi_auth_sign(L->auth, channel, L->tx, (size_t)n);
  lcm_publish(L->lcm, channel, L->tx, (unsigned)n);
}

/* Encodes msg of lcm-gen type `type` with this process's trailer, signs it and publishes it;
 * one too large for the buffer (never for the sizes the config allows) is counted. */
#define SEND_SIGNED(L, channel, counter, type, msg)                                                \
  do {                                                                                             \
    (msg)->auth = auth_trailer((L), (counter));                                                    \
    int n_ = type##_encoded_size(msg);                                                             \
    if (n_ > 0 && (size_t)n_ <= (L)->tx_cap && type##_encode((L)->tx, 0, n_, (msg)) == n_)         \
      send_datagram((L), (channel), n_);                                                           \
    else                                                                                           \
      (L)->not_encoded++;                                                                          \
  } while (0)

static void comm_alarm(live *L, sub_link *k, int64_t seq, double t, const char *what) {
  k->in_alarm = 1;
  k->comm_alarms++;
  say(L, FDI_LIVE_EVENT, "t = %.2f s: COMMUNICATION ALARM: %s: %s", t, k->channel, what);
  fdi_alarm_t a = {.utime = fdi_auth_now_us(),
                   .seq = seq,
                   .t = t,
                   .block = k->channel,
                   .index = -1,
                   .name = "communication lost",
                   .state = FDI_ALARM_UNACK,
                   .priority = FDI_PRIORITY_HIGH,
                   .active = 1,
                   .t_raised = t,
                   .shelved_until = -1.0,
                   .fault_id = -100,
                   .n_candidates = 0,
                   .candidates = NULL};
  if (!L->readonly) SEND_SIGNED(L, "FDI_COMM_ALARMS", &L->comm_counter, fdi_alarm_t, &a);
}

/* One alarm of a board, as the message carries it. */
static void publish_board_alarm(live *L, pub_link *p, int i, const fdi_alarm_info *a, int64_t seq,
                                double t) {
  fdi_alarm_t m = {.utime = fdi_auth_now_us(),
                   .seq = seq,
                   .t = t,
                   .block = (char *)p->block,
                   .index = i,
                   .name = (char *)a->name,
                   .state = (int8_t)a->state,
                   .priority = (int8_t)a->priority,
                   .active = (int8_t)a->active,
                   .t_raised = a->t_raised,
                   .shelved_until = a->shelved_until,
                   .fault_id = 0,
                   .n_candidates = 0,
                   .candidates = NULL};
  if (!L->readonly) SEND_SIGNED(L, p->channel, &p->counter, fdi_alarm_t, &m);
}

/* The watch saw alarm i of block change: publish it on the board's channels and tell the
 * operator. */
static void on_alarm_change(void *user, int block, int i, const fdi_alarm_info *a, double t) {
  live *L = user;
  for (int k = 0; k < L->n_pub; k++)
    if (L->pub[k].type == T_ALARM && L->pub[k].board == block)
      publish_board_alarm(L, &L->pub[k], i, a, L->current, t);
  say(L, FDI_LIVE_EVENT, "t = %.2f s: alarm '%s' (%s, %s): %s%s", t, a->name,
      fdi_engine_block_name(L->e, block), fdi_alarm_priority_str(a->priority),
      fdi_alarm_state_str(a->state), a->active ? ", active" : "");
}

/* Refuses an operator's command: counted always, said for the first few (a flood of forged
 * commands must not flood the log). */
static void refuse_command(live *L, const char *channel, size_t size, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static void refuse_command(live *L, const char *channel, size_t size, const char *fmt, ...) {
  int is_write = L->writes[0] && strcmp(channel, L->writes) == 0;
  long *count = is_write ? &L->writes_refused : &L->commands_refused;
  if (++*count > MAX_REJECT_LINES) return;
  char why[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(why, sizeof why, fmt, ap);
  va_end(ap);
  say(L, FDI_LIVE_REJECTED, "t = %.2f s: lcm: %s: refused %s (%zu bytes): %s",
      fdi_engine_time(L->e), channel, is_write ? "a parameter write" : "an alarm command", size,
      why);
  if (*count == MAX_REJECT_LINES)
    say(L, FDI_LIVE_REJECTED, "lcm: %s: further refused commands are counted, not shown", channel);
}

/* The answer to an admitted command, on the reply channel: applied, or refused and why. */
static void reply_command(live *L, const fdi_wire_alarm_command *c, int applied, const char *why) {
  if (L->readonly) return;
  char reason[FDI_WIRE_MAX_STRING + 1];
  snprintf(reason, sizeof reason, "%.255s", applied ? "" : why); /* the reply's bound */
  fdi_alarm_reply_t r = {.utime = fdi_auth_now_us(),
                         .operator_id = (char *)c->operator_id,
                         .command_epoch = c->auth.epoch,
                         .block = (char *)c->block,
                         .alarm = (char *)c->alarm,
                         .command = (char *)c->command,
                         .applied = (int8_t)(applied != 0),
                         .reason = reason,
                         .t = fdi_engine_time(L->e)};
  SEND_SIGNED(L, L->alarm_replies, &L->reply_counter, fdi_alarm_reply_t, &r);
}

/* A station's command past the checks every kind shares: a key here (or --insecure, or a
 * replayed log), its sender allowed, authentic and not replayed, and naming itself. 1:
 * admitted; 0: refused and said. what: "commands", "writes". */
static int admit_station(live *L, const char *channel, const lcm_recv_buf_t *rb, int64_t utime,
                         const fdi_wire_auth *auth, const char *who,
                         char (*allow)[FDI_WIRE_MAX_SENDER + 1], int n_allow, fdi_replay *rp,
                         const char *what) {
  char why[FDI_ERR_LEN] = "";
  if (!L->auth && !L->insecure && !L->readonly) {
    refuse_command(L, channel, rb->data_size,
                   "this run has no key, and %s from the network are not taken unauthenticated "
                   "(docs/security.md; --insecure takes them)",
                   what);
    return 0;
  }
  int new_epoch, first;
  int ad = admit(L, channel, rb->data, utime, auth, allow, n_allow, rp, &new_epoch, &first, why,
                 sizeof why);
  if (ad != ADMITTED) {
    refuse_command(L, channel, rb->data_size, "%s%s",
                   ad == NOT_AUTHENTIC ? "not authenticated: " : "", why);
    return 0;
  }
  if (L->auth && strcmp(who, auth->sender) != 0) {
    refuse_command(L, channel, rb->data_size, "it names '%s' but is signed by '%s'", who,
                   auth->sender);
    return 0;
  }
  return 1;
}

/* An operator's command (fdi alarm, or any station): decoded by the checked decoder,
 * authenticated, applied at the next scan, logged with who sent it, and answered. */
static void on_alarm_command(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  live *L = user;
  fdi_wire_alarm_command c;
  char why[FDI_ERR_LEN] = "";
  fdi_wire_error we =
      fdi_wire_decode_alarm_command(rb->data, rb->data_size, __fdi_alarm_command_t_get_hash(), &c);
  if (we != FDI_WIRE_OK)
    return refuse_command(L, channel, rb->data_size, "not an alarm command: %s",
                          fdi_wire_error_text(we));
  if (!admit_station(L, channel, rb, c.utime, &c.auth, c.operator_id, L->operators,
                     L->n_operators > 0 ? L->n_operators : 0, &L->cmd_replay, "commands"))
    return;
  /* A shelve's duration is the operator's wall clock: in real time at X times it lasts X times
   * as many seconds of the run (in lockstep, with no pace, it is run time). */
  double duration = c.duration, scale = !L->lockstep && L->speed > 0.0 ? L->speed : 1.0;
  if (duration > 0.0) duration *= scale;
  char for_text[128] = "";
  if (duration > 0.0)
    snprintf(for_text, sizeof for_text, " for %g s of run time (%g s of wall clock at %gx)",
             duration, c.duration, scale);
  int b = fdi_engine_find_block(L->e, c.block), i = -1;
  if (fdi_alarm_count(L->e, b) < 0)
    snprintf(why, sizeof why, "no alarm block '%s'", c.block);
  else if (c.alarm[0] && strcmp(c.alarm, "*") != 0 && (i = fdi_alarm_find(L->e, b, c.alarm)) < 0)
    snprintf(why, sizeof why, "block '%s' has no alarm '%s'", c.block, c.alarm);
  else if (fdi_alarm_command(L->e, b, c.command, i, duration, why, sizeof why) != FDI_OK && !why[0])
    snprintf(why, sizeof why, "not applied");
  int ok = !why[0];
  if (ok)
    L->commands_applied++;
  else
    L->commands_refused++;
  reply_command(L, &c, ok, why);
  int all = !c.alarm[0] || strcmp(c.alarm, "*") == 0;
  say(L, FDI_LIVE_EVENT, "t = %.2f s: operator '%s' (%s): %s %s%s%s (%s)%s%s%s",
      fdi_engine_time(L->e), c.operator_id,
      L->auth && !L->readonly ? "authenticated" : "NOT authenticated", c.command,
      all ? "every alarm" : "'", all ? "" : c.alarm, all ? "" : "'", c.block, for_text,
      ok ? "" : ": refused: ", why);
}

/* The role a write's sender has: an engineer when lcm.security.engineers names it, else an
 * operator; without a key (--insecure: a trusted network) any. */
static int role_of(const live *L, const char *sender) {
  if (!L->auth) return 0;
  for (int i = 0; i < L->n_engineers; i++)
    if (strcmp(L->engineers[i], sender) == 0) return FDI_TUNE_ENGINEER;
  return FDI_TUNE_OPERATOR;
}

static const char *role_name(int role) {
  return role == FDI_TUNE_ENGINEER ? "engineer" : role == FDI_TUNE_OPERATOR ? "operator" : "any";
}

/* A parameter write (fdi set) or read (fdi get, an empty value): decoded by the checked
 * decoder, authenticated, the sender's role from lcm.security, made between two scans (it
 * takes effect at the next), answered on the reply channel with the value before and after
 * (the read-back and the audit record lcm-logger keeps), and logged. */
static void on_write_command(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  live *L = user;
  fdi_wire_write_command c;
  char why[FDI_ERR_LEN] = "";
  fdi_wire_error we =
      fdi_wire_decode_write_command(rb->data, rb->data_size, __fdi_write_command_t_get_hash(), &c);
  if (we != FDI_WIRE_OK)
    return refuse_command(L, channel, rb->data_size, "not a parameter write: %s",
                          fdi_wire_error_text(we));
  /* who may write: the operators and the engineers */
  char allow[2 * FDI_AUTH_MAX_SENDERS][FDI_WIRE_MAX_SENDER + 1];
  int n_allow = 0;
  for (int i = 0; i < L->n_operators && n_allow < 2 * FDI_AUTH_MAX_SENDERS; i++)
    snprintf(allow[n_allow++], sizeof allow[0], "%s", L->operators[i]);
  for (int i = 0; i < L->n_engineers && n_allow < 2 * FDI_AUTH_MAX_SENDERS; i++)
    snprintf(allow[n_allow++], sizeof allow[0], "%s", L->engineers[i]);
  if (!admit_station(L, channel, rb, c.utime, &c.auth, c.operator_id, allow, n_allow,
                     &L->write_replay, "writes"))
    return;
  int role = role_of(L, c.auth.sender);
  char target[2 * FDI_WIRE_MAX_STRING + 2], assignment[3 * FDI_WIRE_MAX_STRING + 4];
  char old[FDI_WIRE_MAX_STRING + 1] = "", now[FDI_WIRE_MAX_STRING + 1] = "";
  snprintf(target, sizeof target, "%s.%s", c.block, c.param);
  int reading = !c.value[0], ok;
  if (reading) {
    ok = fdi_engine_get_param(L->e, target, now, sizeof now) == FDI_OK;
    if (!ok) snprintf(why, sizeof why, "%s", now), now[0] = '\0';
    snprintf(old, sizeof old, "%s", now);
  } else {
    snprintf(assignment, sizeof assignment, "%s=%s", target, c.value);
    ok = fdi_engine_set_param(L->e, assignment, role, old, sizeof old, why, sizeof why) == FDI_OK;
    if (ok) fdi_engine_get_param(L->e, target, now, sizeof now);
    if (ok)
      L->writes_applied++;
    else
      L->writes_refused++;
  }
  if (!L->readonly) {
    char reason[FDI_WIRE_MAX_STRING + 1];
    snprintf(reason, sizeof reason, "%.255s", ok ? "" : why);
    fdi_write_reply_t r = {.utime = fdi_auth_now_us(),
                           .operator_id = (char *)c.operator_id,
                           .role = (char *)role_name(role),
                           .command_epoch = c.auth.epoch,
                           .block = (char *)c.block,
                           .param = (char *)c.param,
                           .value = (char *)c.value,
                           .applied = (int8_t)(ok != 0),
                           .reason = reason,
                           .old = old,
                           .now = now,
                           .t = fdi_engine_time(L->e),
                           .scan = L->last_done + 1};
    SEND_SIGNED(L, L->write_replies, &L->write_counter, fdi_write_reply_t, &r);
  }
  if (reading) return; /* a read changes nothing: the reply is its record */
  say(L, FDI_LIVE_EVENT, "t = %.2f s: %s '%s' (%s): %s = %s%s%s%s%s", fdi_engine_time(L->e),
      role_name(role), c.operator_id, L->auth ? "authenticated" : "NOT authenticated", target,
      c.value, ok ? " (was " : ": refused: ", ok ? old : why, ok ? ")" : "",
      ok ? ", from the next scan" : "");
}

/* A replayed log (readonly): the recorded run's answers to its writes say what it applied and
 * from which scan; the replay makes exactly those again there (not the raw commands, which the
 * recorded run judged by keys and roles the replay does not have). */
static void on_replayed_write(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  (void)channel;
  live *L = user;
  fdi_wire_write_reply r;
  if (fdi_wire_decode_write_reply(rb->data, rb->data_size, __fdi_write_reply_t_get_hash(), &r) !=
          FDI_WIRE_OK ||
      !r.applied || !r.value[0])
    return;
  if (L->n_replay_writes >= (int)(sizeof L->replay_writes / sizeof L->replay_writes[0])) {
    say(L, FDI_LIVE_ERROR, "replay: more than 64 writes pending; %s.%s = %s dropped", r.block,
        r.param, r.value);
    return;
  }
  struct replay_write *w = &L->replay_writes[L->n_replay_writes++];
  w->scan = r.scan;
  snprintf(w->text, sizeof w->text, "%s.%s=%s", r.block, r.param, r.value);
}

/* Before scan seq of a replay: the recorded writes due by then, in their order. */
static void make_replayed_writes(live *L, int64_t seq) {
  int kept = 0;
  for (int i = 0; i < L->n_replay_writes; i++) {
    struct replay_write *w = &L->replay_writes[i];
    if (w->scan > seq) {
      L->replay_writes[kept++] = *w;
      continue;
    }
    char old[FDI_WIRE_MAX_STRING + 1], why[FDI_ERR_LEN];
    if (fdi_engine_set_param(L->e, w->text, 0, old, sizeof old, why, sizeof why) == FDI_OK) {
      L->writes_applied++;
      say(L, FDI_LIVE_EVENT, "t = %.2f s: replayed write: %s (was %s), from scan %lld%s",
          fdi_engine_time(L->e), w->text, old, (long long)seq,
          w->scan < seq ? " (its answer came late in the log)" : "");
    } else {
      L->writes_refused++;
      say(L, FDI_LIVE_ERROR, "t = %.2f s: replayed write %s refused: %s", fdi_engine_time(L->e),
          w->text, why);
    }
  }
  L->n_replay_writes = kept;
}

/* Writes values into the input block; a value the block refuses (outside its lo/hi, or not
 * finite) is stored BAD by fdi_engine_write: say so for the first few, count them all. */
static void write_inputs(live *L, sub_link *k, const double *v, const uint8_t *q, uint8_t worst,
                         int64_t seq, double t) {
  for (int j = 0; j < k->width; j++) {
    uint8_t qj = fdi_worst(q ? q[j] : FDI_GOOD, worst);
    fdi_engine_write(L->e, k->ref[j], v[j], (fdi_quality)qj);
    if (qj != FDI_BAD && fdi_engine_read(L->e, k->ref[j]).q == FDI_BAD) {
      k->out_of_range++;
      if (k->out_of_range <= MAX_REJECT_LINES)
        say(L, FDI_LIVE_EVENT,
            "t = %.2f s: %s: sample %lld: element %d = %g refused by '%s' (outside its "
            "lo/hi, or not finite): BAD",
            t, k->channel, (long long)seq, j, v[j], fdi_engine_block_name(L->e, k->block));
    }
  }
}

/* Diagram: writes sample seq into the input blocks; a missing sample is a gap, written BAD with
 * a communication alarm. The sample is consumed. */
static void apply_sample(live *L, int64_t seq, double t) {
  for (int i = 0; i < L->n_sub; i++) {
    sub_link *k = &L->sub[i];
    int fresh = has_sample(k, seq);
    int slot = (int)(seq % RING);
    if (fresh) {
      write_inputs(L, k, &k->ring_v[slot * k->width], &k->ring_q[slot * k->width], FDI_GOOD, seq,
                   t);
      k->ring_seq[slot] = -1;
      if (k->in_alarm) {
        k->in_alarm = 0;
        say(L, FDI_LIVE_EVENT, "t = %.2f s: communication on %s restored", t, k->channel);
      }
    } else {
      for (int j = 0; j < k->width; j++)
        fdi_engine_write(L->e, k->ref[j], fdi_engine_read(L->e, k->ref[j]).v, FDI_BAD);
      if (seq < k->skip_to)
        k->skipped++;
      else
        k->lost++;
      if (!k->in_alarm) {
        char what[256];
        snprintf(what, sizeof what, "sample %lld missing, inputs of '%s' BAD", (long long)seq,
                 fdi_engine_block_name(L->e, k->block));
        comm_alarm(L, k, seq, t, what);
      }
    }
    if (seq + 1 > k->next) k->next = seq + 1;
  }
}

/* Plant: applies the newest commands (lockstep: those answering sample seq). Real time: the
 * commands answering the previous sample are fresh; older ones are held as UNCERTAIN while they
 * are at most `timeout` old, then replaced by the subscription's fallback (UNCERTAIN) or, with
 * none, written BAD: the plant model then holds its last good command and marks its outputs
 * UNCERTAIN. */
static void apply_commands(live *L, int64_t seq, double t) {
  for (int i = 0; i < L->n_sub; i++) {
    sub_link *k = &L->sub[i];
    if (k->newest >= k->next && has_sample(k, k->newest)) {
      int slot = (int)(k->newest % RING);
      write_inputs(L, k, &k->ring_v[slot * k->width], &k->ring_q[slot * k->width], FDI_GOOD,
                   k->newest, t);
      memcpy(k->held_v, &k->ring_v[slot * k->width], (size_t)k->width * sizeof(double));
      memcpy(k->held_q, &k->ring_q[slot * k->width], (size_t)k->width);
      k->applied = k->newest;
      k->next = k->newest + 1;
      if (k->in_alarm) {
        k->in_alarm = 0;
        say(L, FDI_LIVE_EVENT, "t = %.2f s: communication on %s restored", t, k->channel);
      }
      continue;
    }
    if (L->lockstep) continue; /* lockstep waited for them: only the end of a run gets here */
    int64_t age = k->applied < 0 ? seq : seq - 1 - k->applied; /* samples behind */
    if (age <= 0) continue;
    k->stale++;
    if ((double)age * fdi_engine_base_tick(L->e) <= L->timeout) {
      if (k->applied >= 0) write_inputs(L, k, k->held_v, k->held_q, FDI_UNCERTAIN, seq, t);
      continue;
    }
    if (k->n_fallback)
      write_inputs(L, k, k->fallback, NULL, FDI_UNCERTAIN, seq, t);
    else
      write_inputs(L, k, k->held_v, NULL, FDI_BAD, seq, t);
    if (!k->in_alarm) {
      char what[256];
      snprintf(what, sizeof what, "commands stale: the newest answers sample %lld, %.3g s ago; %s",
               (long long)k->applied, (double)age * fdi_engine_base_tick(L->e),
               k->n_fallback ? "fallback applied" : "written BAD: the plant holds its last good");
      comm_alarm(L, k, seq, t, what);
    }
  }
}

/* ---- Publishing --------------------------------------------------------------------------- */

/* Publishes every link; in a replay (readonly) only the alarm events are reported. */
static void publish_all(live *L, int64_t seq, double t) {
  int64_t ut =
      fdi_auth_now_us(); /* when it leaves: the convention of LCM's tools; t is the run's time */
  for (int i = 0; i < L->n_pub; i++) {
    pub_link *p = &L->pub[i];
    double v[MAX_SIG], th[MAX_SIG];
    int8_t q[MAX_SIG], sy[MAX_SIG];
    for (int j = 0; j < p->n; j++) {
      fdi_signal s = fdi_engine_read(L->e, p->ref[j]);
      v[j] = s.v, q[j] = (int8_t)s.q;
      th[j] = p->thr[j];
      sy[j] = j < p->n_sym ? (int8_t)(fdi_engine_read(L->e, p->sym[j]).v != 0.0) : 0;
    }
    if (L->readonly && p->type != T_ALARM) continue;
    if (p->type == T_SIGNALS) {
      fdi_signals_t m = {
          .utime = ut, .seq = seq, .t = t, .n = p->n, .values = v, .quality = q, .names = p->names};
      SEND_SIGNED(L, p->channel, &p->counter, fdi_signals_t, &m);
    } else if (p->type == T_COMMANDS) {
      /* the peer's own sample number: it may have joined mid-run (rejoin) */
      fdi_commands_t m = {.utime = ut,
                          .answers = seq - (L->n_sub ? L->sub[0].offset : 0),
                          .t = t,
                          .n = p->n,
                          .values = v,
                          .quality = q,
                          .names = p->names};
      SEND_SIGNED(L, p->channel, &p->counter, fdi_commands_t, &m);
    } else if (p->type == T_RESIDUALS) {
      fdi_residuals_t m = {.utime = ut,
                           .seq = seq,
                           .t = t,
                           .n = p->n,
                           .values = v,
                           .thresholds = th,
                           .symptoms = sy,
                           .names = p->names};
      SEND_SIGNED(L, p->channel, &p->counter, fdi_residuals_t, &m);
    } else if (p->board >= 0) {
      /* changes go out as they happen (on_alarm_change); the whole list now and then, for a
       * station that joined late: every `refresh` s of its clock, the wall clock (a lockstep
       * run may go a thousand times faster than real time, and the list would be most of the
       * traffic) */
      double now = wall();
      if (!(p->refresh > 0.0) || now - p->last_refresh < p->refresh) continue;
      p->last_refresh = now;
      for (int j = 0; j < fdi_alarm_count(L->e, p->board); j++) {
        fdi_alarm_info a;
        if (fdi_alarm_get(L->e, p->board, j, &a) == FDI_OK)
          publish_board_alarm(L, p, j, &a, seq, t);
      }
    } else {
      int fault = (int)fdi_engine_read(L->e, p->fault).v;
      if (fault == p->last_fault) continue; /* alarms are events: publish changes only */
      p->last_fault = fault;
      if (fault == 0) continue;
      int32_t cands[MAX_SIG];
      int nc = 0;
      for (int j = 0; j < p->n_cand; j++)
        if (fdi_engine_read(L->e, p->cand[j]).v != 0.0) cands[nc++] = j + 1;
      char name[160];
      if (fault > 0 && fault <= p->n_fault_names)
        snprintf(name, sizeof name, "%s", p->fault_names[fault - 1]);
      else
        snprintf(name, sizeof name, "%s",
                 fault == -1   ? "ambiguous"
                 : fault == -2 ? "unknown pattern"
                               : "fault");
      fdi_alarm_t m = {.utime = ut,
                       .seq = seq,
                       .t = t,
                       .block = p->block,
                       .index = -1,
                       .name = name,
                       .state = FDI_ALARM_UNACK,
                       .priority = FDI_PRIORITY_HIGH,
                       .active = 1,
                       .t_raised = t,
                       .shelved_until = -1.0,
                       .fault_id = fault,
                       .n_candidates = nc,
                       .candidates = cands};
      if (!L->readonly) SEND_SIGNED(L, p->channel, &p->counter, fdi_alarm_t, &m);
      say(L, FDI_LIVE_EVENT, "t = %.2f s: ALARM from %s: fault %d (%s)", t, p->block, fault, name);
    }
  }
}

/* ---- Security ----------------------------------------------------------------------------- */

static int is_peer_name(const live *L, const char *name) {
  for (int i = 0; i < L->n_sub; i++)
    for (int j = 0; j < L->sub[i].n_from; j++)
      if (!strcmp(L->sub[i].from[j], name)) return 1;
  return 0;
}

/* The key (--keys, $FDI_LCM_KEYS, lcm.security.keys), the name this process signs as, its run
 * epoch, and who may send operator commands; says at the start what a run without a key
 * gives up. A plant takes actuator commands from the network: without a key it does not start
 * unless told to (--insecure, lcm.security.insecure). */
static int setup_security(live *L, const fdi_live_options *o, char *keys, size_t keys_len,
                          int is_plant) {
  char err[FDI_ERR_LEN];
  const char *env = getenv("FDI_LCM_KEYS");
  if (o->keys)
    snprintf(keys, keys_len, "%s", o->keys);
  else if (env && *env)
    snprintf(keys, keys_len, "%s", env);
  const char *id = o->identity ? o->identity : getenv("FDI_LCM_IDENTITY");
  if (id && *id) snprintf(L->identity, sizeof L->identity, "%.63s", id);
  if (!L->identity[0])
    snprintf(L->identity, sizeof L->identity, "%s", is_plant ? "plant" : "diagram");
  L->insecure |= o->insecure;
  L->epoch = fdi_auth_now_us();
  L->tx_cap = 1 << 16; /* LCM's fragments carry more, but no message of ours comes near */
  L->tx = malloc(L->tx_cap);
  if (!L->tx) {
    say(L, FDI_LIVE_ERROR, "fdi: out of memory");
    return -1;
  }
  const char *who = is_plant ? "fdi plant" : "fdi run";
  if (L->readonly) return 0; /* a log replayed from a file: the user's own, nothing to check */
  if (keys[0]) {
    L->auth = fdi_auth_load(keys, L->identity, err, sizeof err);
    if (!L->auth) {
      say(L, FDI_LIVE_ERROR, "%s: %s", who, err);
      return -1;
    }
    for (int i = 0; i < L->n_sub; i++)
      for (int j = 0; j < L->sub[i].n_from; j++)
        if (!fdi_auth_has_key(L->auth, L->sub[i].from[j])) {
          say(L, FDI_LIVE_ERROR,
              "%s: %s: %s takes messages from '%s', who has no key in %s "
              "(lcm.subscribe's `from`, docs/security.md)",
              who, o->config, L->sub[i].channel, L->sub[i].from[j], keys);
          return -1;
        }
    if ((L->alarm_commands[0] || L->writes[0]) && L->n_operators == 0) {
      /* by default every key holder that is neither this process nor a peer it takes samples
       * or commands from */
      for (int i = 0; i < fdi_auth_key_count(L->auth) && L->n_operators < FDI_AUTH_MAX_SENDERS;
           i++) {
        const char *nm = fdi_auth_key_name(L->auth, i);
        if (strcmp(nm, L->identity) != 0 && !is_peer_name(L, nm))
          snprintf(L->operators[L->n_operators++], sizeof L->operators[0], "%s", nm);
      }
    }
    say(L, FDI_LIVE_EVENT, "%s: messages signed as '%s' and checked with the keys of %s", who,
        L->identity, keys);
    return 0;
  }
  int takes_commands = 0;
  for (int i = 0; i < L->n_sub; i++) takes_commands |= L->sub[i].type == T_COMMANDS;
  if (takes_commands && !L->insecure) {
    say(L, FDI_LIVE_ERROR,
        "%s: no key file (--keys, FDI_LCM_KEYS or lcm.security.keys): actuator commands "
        "from the network would be taken from anyone who can reach the port. Make one with "
        "`fdi keygen FILE plant diagram`, or run with --insecure on a network you trust "
        "(docs/security.md)",
        who);
    return -1;
  }
  say(L, FDI_LIVE_EVENT,
      "%s: WARNING: no key file: messages are sent unsigned and taken unchecked "
      "(docs/security.md)%s",
      who,
      L->alarm_commands[0] && !L->insecure
          ? "; operator commands over the network are refused (--insecure takes them)"
          : "");
  return 0;
}

/* The alarm summary (first alarm, delay, EEMUA 191), line by line through say(). */
static void say_alarm_summary(const live *L, const char *prefix) {
  char *text = NULL;
  size_t len = 0;
  FILE *m = open_memstream(&text, &len);
  if (!m) return;
  fdi_alarm_watch_report(L->watch, m, prefix);
  if (fclose(m) != 0) return;
  for (char *line = text, *nl; line && *line; line = nl ? nl + 1 : NULL) {
    nl = strchr(line, '\n');
    if (nl) *nl = '\0';
    say(L, FDI_LIVE_SUMMARY, "%s", line);
  }
  free(text);
}

/* ---- Main loops --------------------------------------------------------------------------- */

static void print_status(live *L, double t) {
  char line[2048];
  size_t n = (size_t)snprintf(line, sizeof line, "t = %8.2f s", t);
  for (int i = 0; i < L->n_status && n < sizeof line; i++) {
    fdi_signal s = fdi_engine_read(L->e, L->status[i]);
    n += (size_t)snprintf(line + n, sizeof line - n, "  %s %.3f%s", L->status_label[i], s.v,
                          s.q == FDI_BAD         ? " (BAD)"
                          : s.q == FDI_UNCERTAIN ? " (?)"
                                                 : "");
  }
  say(L, FDI_LIVE_STATUS, "%s", line);
}

static int all_commands_for(live *L, int64_t seq) {
  for (int i = 0; i < L->n_sub; i++)
    if (!has_sample(&L->sub[i], seq)) return 0;
  return 1;
}

/* A scan that ends later than `due + P` is an overrun: counted, the worst kept, the first few
 * said. `slack` allows for the transport between the two processes. */
static void check_overrun(live *L, double due, double P, int64_t seq, double t) {
  double late = wall() - (due + P);
  if (late <= 0.0) return;
  L->overruns++;
  if (late > L->worst_late) L->worst_late = late;
  if (L->overruns <= MAX_REJECT_LINES)
    say(L, FDI_LIVE_EVENT, "t = %.2f s: OVERRUN: sample %lld finished %.3g s after its period", t,
        (long long)seq, late);
}

static fdi_status run_loop(live *L, int is_plant, uint64_t ticks, FILE *csv, const fdi_ref *rec,
                           int n_rec, const fdi_live_options *o) {
  double start = wall(), last_peer = start,
         P = fdi_engine_base_tick(L->e) / (L->speed > 0 ? L->speed : 1.0);
  /* Lockstep with --pace: at least Pmin between samples, so that a logger keeps up. */
  double Pmin = L->lockstep && L->pace > 0 ? fdi_engine_base_tick(L->e) / L->pace : 0.0,
         last_release = start;
  /* Real time, diagram: sample k is due at anchor + k P (the plant starts its clock when the
   * answer to sample 0 reaches it); allow a twentieth of a period for the transport. */
  double slack = 0.05 * P;
  L->P = P;
  fdi_rng loss_rng;
  fdi_rng_seed(&loss_rng, fdi_engine_seed(L->e) ^ 0x6c6f7373ull); /* "loss": its own stream */
  for (uint64_t k = 0; k < ticks && !*L->stop; k++) {
    if (!is_plant) maybe_snapshot(L, 0);
    double t = fdi_engine_time(L->e);
    int64_t seq = L->first_seq + (int64_t)k;
    L->current = seq;
    if (is_plant) {
      double release = wall();
      if (!L->lockstep && k > 0) {
        release = start + (double)k * P;
        double behind = wall() - release;
        if (behind > 2.0 * P) {
          /* Stalled (stopped, swapped out, starved): the samples it missed are not run back to
           * back on stale commands; the schedule starts again from now. */
          L->stalls++;
          L->stalled_for += behind;
          if (L->stalls <= MAX_REJECT_LINES)
            say(L, FDI_LIVE_EVENT,
                "t = %.2f s: STALL: %.3g s (%.0f samples) behind the schedule: re-anchored "
                "to the wall clock, no burst",
                t, behind, behind / P);
          start = wall() - (double)k * P;
          release = wall();
        }
        if (release > wall()) wait_for(L, NULL, seq, release, 0.0); /* pace, taking commands */
      } else if (Pmin > 0 && k > 0) {
        release = last_release + Pmin;
        if (release > wall()) wait_for(L, NULL, seq, release, 0.0);
      }
      last_release = wall();
      if (fdi_engine_tick_begin(L->e) != FDI_OK) goto fault;
      int skip = 0;
      for (int i = 0; i < o->n_drop; i++) skip |= o->drop[i] == (int)k;
      /* --loss: this sample is never sent, in real time a true loss */
      if (o->loss > 0.0 && fdi_rng_uniform(&loss_rng) < o->loss && k > 0) skip = 1;
      if (!skip)
        publish_all(L, seq, t);
      else if (o->n_drop)
        say(L, FDI_LIVE_EVENT, "t = %.2f s: sample %lld not sent (--drop)", t, (long long)seq);
      if (skip) L->not_sent++;
      if (L->answer_from > 0.0 && !skip) L->answer_sum += wall() - L->answer_from, L->answers++;
      L->answer_from = 0.0;
      if (L->lockstep || k == 0) {
        /* Until the commands for sample k arrive, say it again every 0.1 s: a message may be
         * lost. The first sample is said again after 2 ms, then 4 and 8, then every 10 ms: the
         * diagram may start after us, and one started beside us listens within milliseconds;
         * the run starts then, not up to a tenth of a second later. In real time only the
         * first sample waits, so that both sides start on the same sample; the clock starts
         * then. */
        double deadline = wall() + L->peer_timeout, again = k == 0 ? 0.002 : 0.1,
               most = k == 0 ? 0.01 : 0.1;
        for (;;) {
          wait_for(L, all_commands_for, seq, fmin(wall() + again, deadline), 0.0);
          if (all_commands_for(L, seq) || *L->stop || wall() >= deadline) break;
          if (!skip) publish_all(L, seq, t);
          again = fmin(2.0 * again, most);
        }
        for (int i = 0; i < L->n_sub; i++)
          if (!has_sample(&L->sub[i], seq) && !*L->stop) {
            say(L, FDI_LIVE_ERROR,
                "fdi plant: no commands for sample %lld on %s within %g s: peer lost",
                (long long)seq, L->sub[i].channel, L->peer_timeout);
            return FDI_ERR_IO;
          }
        if (L->lockstep && k > 0) L->answer_from = wall();
        apply_commands(L, seq, t);
        if (!L->lockstep) start = wall(); /* the pace counts from the handshake */
      } else {
        handle_messages(L, 0);
        for (int i = 0; i < L->n_sub; i++)
          if (L->sub[i].accepted) last_peer = fmax(last_peer, L->sub[i].last_rx);
        apply_commands(L, seq, t);
        if (wall() - last_peer > L->peer_timeout) {
          say(L, FDI_LIVE_ERROR, "fdi plant: no commands for %g s: peer lost", L->peer_timeout);
          return FDI_ERR_IO;
        }
      }
      if (fdi_engine_tick_end(L->e) != FDI_OK) goto fault;
      fdi_alarm_watch_scan(L->watch, t, on_alarm_change, L);
      if (!L->lockstep && k > 0) check_overrun(L, release, P, seq, t);
    } else {
      /* Diagram: wait for sample k. Lost (a later one came and k did not follow within a
       * quarter period) or late beyond `timeout`: the scan runs with the inputs BAD. */
      double deadline = wall() + (k == 0 ? L->peer_timeout : L->timeout);
      wait_for(L, all_have, seq, deadline, L->lockstep || k == 0 ? 0.0 : 0.25 * P);
      double waited = wall();
      int any = 0;
      for (int i = 0; i < L->n_sub; i++) {
        any |= has_sample(&L->sub[i], seq) || L->sub[i].newest > seq;
        if (L->sub[i].accepted) last_peer = fmax(last_peer, L->sub[i].last_rx);
      }
      if (!any && wall() - last_peer > L->peer_timeout) {
        say(L, FDI_LIVE_ERROR, "fdi run: nothing received for %g s: peer lost", L->peer_timeout);
        return FDI_ERR_IO;
      }
      int complete = all_have(L, seq);
      if (L->readonly) make_replayed_writes(L, seq);
      apply_sample(L, seq, t);
      if (fdi_engine_tick(L->e) != FDI_OK) goto fault;
      fdi_alarm_watch_scan(L->watch, t, on_alarm_change, L);
      publish_all(L, seq, t);
      if (L->lockstep && k > 0) L->answer_sum += wall() - waited, L->answers++;
      L->last_done = seq;
      L->last_t = t;
      if (!L->lockstep && k == 0) L->anchor = wall();
      if (!L->lockstep && k > 0 && complete) {
        check_overrun(L, L->anchor + (double)k * P + slack, P, seq, t);
        double behind = wall() - (L->anchor + (double)(k + 1) * P);
        int backlog = 0; /* the diagram itself fell behind: it catches up instead */
        for (int i = 0; i < L->n_sub; i++) backlog |= L->sub[i].newest > seq;
        if (behind > 2.0 * P && !backlog) {
          /* The peer re-anchored after a stall: its samples now come this much later; follow
           * its schedule (with a quarter period for jitter) rather than count every scan late. */
          L->anchor += behind + 0.25 * P;
          say(L, FDI_LIVE_EVENT,
              "t = %.2f s: the peer's samples come %.3g s later than the schedule: "
              "re-anchored to them",
              t, behind);
        }
      }
    }
    if (csv) {
      char num[32];
      fputs(fdi_shortest(num, t), csv);
      for (int i = 0; i < n_rec; i++) {
        fdi_signal s = fdi_engine_read(L->e, rec[i]);
        fprintf(csv, ",%s,%d", fdi_shortest(num, s.v), s.q);
      }
      fputc('\n', csv);
    }
    if (L->view)
      fdi_view_update(L->view, t, 0);
    else if (L->status_every > 0 && k % (uint64_t)L->status_every == 0)
      print_status(L, t);
  }
  return FDI_OK;
fault:
  say(L, FDI_LIVE_ERROR, "fdi %s: %s", is_plant ? "plant" : "run", fdi_engine_error(L->e));
  return FDI_ERR_RUNTIME;
}

fdi_status fdi_live_run(int is_plant, const fdi_live_options *o) {
  char err[FDI_ERR_LEN], url[512];
  live L = {.path = o->config,
            .lockstep = o->lockstep,
            .speed = o->speed,
            .pace = o->pace,
            .report = o->report,
            .report_user = o->report_user,
            .status_every = o->status_every,
            .is_plant = is_plant,
            .last_done = -1,
            .stop = o->stop ? o->stop : &never_stop};
  fdi_load_options lo = {.add_types = o->add_types,
                         .overrides = o->overrides,
                         .n_overrides = o->n_overrides,
                         .use_seed = o->use_seed,
                         .seed = o->seed};
  L.e = fdi_engine_load(o->config, &lo, err, sizeof err);
  if (!L.e) {
    say(&L, FDI_LIVE_ERROR, "%s", err);
    return FDI_ERR_CONFIG;
  }
  fdi_status rc = FDI_OK;
  FILE *csv = NULL;
  fdi_ref rec[MAX_SIG];
  int n_rec = 0;
  char keys[4096] = "";
  if (load_lcm_section(&L, o->config, o->url, url, sizeof url, keys, sizeof keys, err,
                       sizeof err)) {
    say(&L, FDI_LIVE_ERROR, "%s", err);
    rc = FDI_ERR_CONFIG;
    goto done;
  }
  if (o->timeout > 0.0) L.timeout = o->timeout;
  if (o->peer_timeout > 0.0) L.peer_timeout = o->peer_timeout;
  for (int i = 0; i < o->n_status && i < MAX_SIG; i++) {
    /* "label=block.PORT[i]" or just the signal */
    const char *eq = strchr(o->status[i], '='), *sig = eq ? eq + 1 : o->status[i];
    if (fdi_engine_find(L.e, sig, &L.status[i]) != FDI_OK) {
      say(&L, FDI_LIVE_ERROR, "fdi: --show %s: %s", o->status[i], fdi_engine_error(L.e));
      rc = FDI_ERR_ARG;
      goto done;
    }
    snprintf(L.status_label[i], sizeof L.status_label[i], "%.*s",
             eq ? (int)(eq - o->status[i]) : (int)strlen(sig), o->status[i]);
    L.n_status = i + 1;
  }
  if ((o->restore || o->snapshot) && is_plant) {
    say(&L, FDI_LIVE_ERROR,
        "fdi plant: --snapshot and --restore are the diagram's (fdi run): a plant restarts from "
        "its initial state");
    rc = FDI_ERR_ARG;
    goto done;
  }
  if (o->restore) {
    FILE *f = fopen(o->restore, "rb");
    fdi_status st = f ? fdi_engine_restore(L.e, f, err, sizeof err) : FDI_ERR_IO;
    if (!f) snprintf(err, sizeof err, "%s", strerror(errno));
    if (f) fclose(f);
    if (st != FDI_OK) {
      say(&L, FDI_LIVE_ERROR, "fdi run: %s: %s", o->restore, err);
      rc = FDI_ERR_CONFIG;
      goto done;
    }
    /* the restored tick is the next scan: the plant's next sample is mapped onto it (rejoin) */
    L.first_seq = (int64_t)llround(fdi_engine_time(L.e) / fdi_engine_base_tick(L.e));
    L.last_done = L.first_seq - 1;
    say(&L, FDI_LIVE_EVENT, "t = %.2f s: restored from %s: carrying on from scan %lld",
        fdi_engine_time(L.e), o->restore, (long long)L.first_seq);
  }
  L.snapshot = o->snapshot;
  L.snapshot_every = o->snapshot_every;
  L.next_snapshot = fdi_engine_time(L.e) + o->snapshot_every;
  L.snapshot_request = o->snapshot_request;
  L.watch = fdi_alarm_watch_new(L.e, o->has_onset ? o->onset : NAN);
  if (!L.watch) {
    say(&L, FDI_LIVE_ERROR, "fdi: out of memory");
    rc = FDI_ERR_NOMEM;
    goto done;
  }
  L.readonly = strncmp(url, "file://", 7) == 0;
  if (setup_security(&L, o, keys, sizeof keys, is_plant)) {
    rc = FDI_ERR_CONFIG;
    goto done;
  }
  L.lcm = lcm_create(url);
  if (!L.lcm) {
    if (L.readonly) { /* a log: say what is wrong with the file, not the network */
      char path[4096];
      snprintf(path, sizeof path, "%.*s", (int)strcspn(url + 7, "?"), url + 7);
      int writing = strstr(url, "mode=w") != NULL;
      const char *why = "lcm could not read it as a log";
      if (!writing && access(path, F_OK) != 0)
        why = "no such file (a file:// URL replays a log that lcm-logger or `fdi plant` wrote)";
      else if (!writing && access(path, R_OK) != 0)
        why = strerror(errno);
      else if (writing)
        why = "it cannot be created (is the folder there and writable?)";
      say(&L, FDI_LIVE_ERROR, "fdi: cannot open the LCM log %s: %s", path, why);
    } else {
      say(&L, FDI_LIVE_ERROR,
          "fdi: cannot open LCM at %s (udpm needs a multicast route: see docs/live.md)", url);
    }
    rc = FDI_ERR_IO;
    goto done;
  }
  if (L.receiver_direct && fdi_udpm_rx_applies(url)) {
    /* udpm: read on this thread, not handed over from LCM's (udpm_rx.h); published by LCM */
    L.rx = fdi_udpm_rx_open(url, L.lcm, err, sizeof err);
    if (!L.rx) {
      say(&L, FDI_LIVE_ERROR, "fdi: cannot receive on %s (lcm.receiver = \"lcm\" uses LCM's own)",
          err);
      rc = FDI_ERR_IO;
      goto done;
    }
    for (int i = 0; i < L.n_sub; i++) /* names checked against LCM's limit with the config */
      fdi_udpm_rx_subscribe(L.rx, L.sub[i].channel, on_message, &L.sub[i]);
    if (L.alarm_commands[0]) fdi_udpm_rx_subscribe(L.rx, L.alarm_commands, on_alarm_command, &L);
    if (L.writes[0] && !L.readonly) fdi_udpm_rx_subscribe(L.rx, L.writes, on_write_command, &L);
  } else {
    for (int i = 0; i < L.n_sub; i++) {
      lcm_subscription_t *sub = lcm_subscribe(L.lcm, L.sub[i].channel, on_message, &L.sub[i]);
      /* A log replayed at full speed arrives faster than we take it: queue, do not drop. In a
       * live run the queue stays short; lockstep waits for every sample anyway. */
      if (sub) lcm_subscription_set_queue_capacity(sub, L.readonly ? 1000000 : 1000);
    }
    if (L.alarm_commands[0]) lcm_subscribe(L.lcm, L.alarm_commands, on_alarm_command, &L);
    if (L.writes[0] && !L.readonly) lcm_subscribe(L.lcm, L.writes, on_write_command, &L);
    if (L.writes[0] && L.readonly) lcm_subscribe(L.lcm, L.write_replies, on_replayed_write, &L);
  }
  if (o->view > 0 || (o->view < 0 && isatty(STDOUT_FILENO))) {
    char title[512];
    snprintf(title, sizeof title, "fdi %s: %s", is_plant ? "plant" : "run", o->config);
    L.view = fdi_view_new(stdout, L.e, title);
    for (int i = 0; L.view && i < L.n_status; i++)
      fdi_view_add_signal(L.view, L.status_label[i], L.status[i]);
    for (int i = 0; L.view && i < L.n_pub; i++) {
      const pub_link *p = &L.pub[i];
      if (p->type != T_RESIDUALS) continue;
      for (int j = 0; j < p->n; j++)
        fdi_view_add_residual(L.view, p->names[j], p->ref[j], p->thr[j], j < p->n_sym,
                              j < p->n_sym ? p->sym[j] : p->ref[j]);
    }
    if (L.view) L.log = fdi_view_log(L.view);
  }
  if (o->record) {
    n_rec = fdi_engine_record_count(L.e);
    csv = fdi_open_out(o->record);
    if (!csv) {
      say(&L, FDI_LIVE_ERROR, "fdi: %s: %s", o->record, strerror(errno));
      rc = FDI_ERR_IO;
      goto done;
    }
    fprintf(csv, "t");
    for (int i = 0; i < n_rec && i < MAX_SIG; i++) {
      fdi_engine_find(L.e, fdi_engine_record_name(L.e, i), &rec[i]);
      const char *label = fdi_engine_label(L.e, rec[i]);
      if (!label) label = fdi_engine_record_name(L.e, i);
      fprintf(csv, ",%s,%s.q", label, label);
    }
    fputc('\n', csv);
  }
  uint64_t ticks = o->ticks ? o->ticks : fdi_engine_sim_ticks(L.e);
  if (!ticks) ticks = UINT64_MAX;
  /* restored: up to the config's end (--ticks counts from the snapshot) */
  if (!o->ticks && ticks != UINT64_MAX)
    ticks = ticks > (uint64_t)L.first_seq ? ticks - (uint64_t)L.first_seq : 0;
  rc = run_loop(&L, is_plant, ticks, csv, rec, n_rec, o);
  if (rc == FDI_OK && !is_plant) maybe_snapshot(&L, 1);
  if (L.view) {
    /* the view's log pane again below it, unless the host has had every line already */
    fdi_view_close(L.view, fdi_engine_time(L.e) - fdi_engine_base_tick(L.e),
                   L.report ? NULL : stderr);
    L.view = NULL;
    L.log = NULL;
  }
  long lost = 0, rejected = 0, alarms = 0, dup = 0, refused = 0, stale = 0, skipped = 0;
  long unauth = 0, replayed = 0, ahead = 0, rejoined = 0;
  for (int i = 0; i < L.n_sub; i++) {
    const sub_link *k = &L.sub[i];
    lost += k->lost, rejected += k->rejected, alarms += k->comm_alarms, dup += k->duplicates;
    refused += k->out_of_range, stale += k->stale, skipped += k->skipped;
    unauth += k->unauthenticated, replayed += k->replayed, ahead += k->ahead;
    rejoined += k->rejoined;
  }
  say(&L, FDI_LIVE_SUMMARY,
      "fdi %s: %s after %.2f s of process time: %ld messages lost, %ld rejected, %ld "
      "communication alarms",
      is_plant ? "plant" : "run", *L.stop ? "stopped" : "ended", fdi_engine_time(L.e), lost,
      rejected, alarms);
  if (is_plant)
    say(&L, FDI_LIVE_SUMMARY,
        "fdi plant: %ld samples not sent, %ld on stale commands, %ld duplicate or late, %ld "
        "values refused, %ld overruns (worst %.3g s late)",
        L.not_sent, stale, dup, refused, L.overruns, L.worst_late);
  else
    say(&L, FDI_LIVE_SUMMARY,
        "fdi run: %ld duplicate or late, %ld values refused, %ld overruns (worst %.3g s "
        "late), %ld scans skipped to catch up",
        dup, refused, L.overruns, L.worst_late, skipped);
  if (L.rx && fdi_udpm_rx_discarded(L.rx) > 0) /* garbage on the group, or a message cut short */
    say(&L, FDI_LIVE_SUMMARY,
        "fdi %s: %ld datagrams on the group were not LCM messages or not whole ones "
        "(skipped)",
        is_plant ? "plant" : "run", fdi_udpm_rx_discarded(L.rx));
  if (unauth || replayed || ahead || rejoined || L.auth)
    say(&L, FDI_LIVE_SUMMARY,
        "fdi %s: of the rejected, %ld not authenticated, %ld replayed, %ld ahead of what "
        "the peer can have sent; %ld rejoins of a restarted peer",
        is_plant ? "plant" : "run", unauth, replayed, ahead, rejoined);
  if (L.answers > 0)
    say(&L, FDI_LIVE_SUMMARY,
        "fdi %s: %.1f us a sample from the peer's message to this process's answer (%ld "
        "samples: decoding, checking, the scan, encoding, signing, sending)",
        is_plant ? "plant" : "run", L.answer_sum / (double)L.answers * 1e6, L.answers);
  if (L.stalls)
    say(&L, FDI_LIVE_SUMMARY,
        "fdi plant: %ld stalls (%.3g s in all): re-anchored to the wall clock", L.stalls,
        L.stalled_for);
  if (L.not_encoded)
    say(&L, FDI_LIVE_SUMMARY, "fdi %s: %ld messages too large to send", is_plant ? "plant" : "run",
        L.not_encoded);
  if (L.alarm_commands[0])
    say(&L, FDI_LIVE_SUMMARY, "fdi %s: %ld operator alarm commands applied, %ld refused",
        is_plant ? "plant" : "run", L.commands_applied, L.commands_refused);
  if (L.writes[0])
    say(&L, FDI_LIVE_SUMMARY, "fdi run: %ld parameter writes applied, %ld refused",
        L.writes_applied, L.writes_refused);
  say_alarm_summary(&L, is_plant ? "fdi plant: " : "fdi run: ");
done:
  if (L.view) fdi_view_close(L.view, fdi_engine_time(L.e), L.report ? NULL : stderr);
  fdi_alarm_watch_free(L.watch);
  if (csv) fdi_close_out(csv);
  fdi_udpm_rx_close(L.rx);
  if (L.lcm) lcm_destroy(L.lcm);
  fdi_auth_free(L.auth);
  free(L.tx);
  for (int i = 0; i < L.n_pub; i++) {
    for (int j = 0; j < L.pub[i].n; j++) free(L.pub[i].names[j]);
    for (int j = 0; j < L.pub[i].n_fault_names; j++) free(L.pub[i].fault_names[j]);
  }
  for (int i = 0; i < L.n_sub; i++)
    free(L.sub[i].ring_seq), free(L.sub[i].ring_v), free(L.sub[i].ring_q);
  fdi_engine_free(L.e);
  return rc;
}
