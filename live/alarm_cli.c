/* alarm_cli.c - `fdi alarm`: an operator station's two acts over LCM, sending a command to a
 * live diagram's alarm block and listing the alarms it publishes (fdi/live.h). */
#define _POSIX_C_SOURCE 200809L
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "auth.h"
#include "fdi/alarms.h"
#include "fdi/live.h"
#include "fdi_alarm_command_t.h"
#include "fdi_alarm_reply_t.h"
#include "fdi_alarm_t.h"
#include "fdi_write_command_t.h"
#include "fdi_write_reply_t.h"
#include "wire.h"

/* The station's key file: the one given, else $FDI_LCM_KEYS; NULL none. */
static const char *keys_path(const char *keys) {
  const char *env = getenv("FDI_LCM_KEYS");
  return keys ? keys : env && *env ? env : NULL;
}

fdi_status fdi_live_keygen(const char *path, const char *const *names, int n, char *err,
                           size_t len) {
  return fdi_auth_keygen(path, names, n, err, len) ? FDI_ERR_IO : FDI_OK;
}

static lcm_t *open_lcm(const char *url, char *err, size_t len) {
  lcm_t *lcm = lcm_create(url);
  if (!lcm)
    snprintf(err, len, "cannot open LCM at %s (udpm needs a multicast route: see docs/live.md)",
             url ? url : "the default URL");
  return lcm;
}

/* What fdi alarm waits for: the diagram's answer to its one command. */
typedef struct {
  const char *who;
  int64_t epoch;
  const fdi_auth *auth;
  int got, applied, verified;
  double t;
  char reason[FDI_WIRE_MAX_STRING + 1], sender[FDI_WIRE_MAX_SENDER + 1];
} reply_wait;

static void on_reply(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  reply_wait *w = user;
  fdi_wire_alarm_reply r;
  if (fdi_wire_decode_alarm_reply(rb->data, rb->data_size, __fdi_alarm_reply_t_get_hash(), &r) !=
      FDI_WIRE_OK)
    return;
  if (strcmp(r.operator_id, w->who) != 0 || r.command_epoch != w->epoch) return; /* another's */
  int verified = 0;
  if (w->auth && fdi_auth_has_key(w->auth, r.auth.sender)) {
    if (fdi_auth_verify(w->auth, channel, rb->data, &r.auth) != FDI_AUTH_OK) return; /* forged */
    verified = 1;
  }
  if (w->got && w->verified && !verified) return; /* a verified answer is not replaced */
  w->got = 1, w->applied = r.applied != 0, w->verified = verified, w->t = r.t;
  snprintf(w->reason, sizeof w->reason, "%s", r.reason);
  snprintf(w->sender, sizeof w->sender, "%s", r.auth.sender);
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A note for the operator: to the host's report function, else standard error. */
static void note(fdi_live_report_fn report, void *user, const char *line) {
  if (report)
    report(user, FDI_LIVE_EVENT, line);
  else
    fprintf(stderr, "%s\n", line);
}

/* A station for one message: the sender's name checked, its key loaded (none: said, unsigned),
 * LCM opened. *who gets the name; NULL with err and *st set when it cannot be. tool: "fdi alarm",
 * "fdi set"; what: "command", "write". */
static lcm_t *open_station(const char *url, const char *operator_id, const char *keys,
                           const char *tool, const char *what, fdi_live_report_fn report,
                           void *user, const char **who, fdi_auth **auth, fdi_status *st, char *err,
                           size_t len) {
  *who = operator_id && *operator_id ? operator_id : "operator";
  *auth = NULL;
  *st = FDI_ERR_ARG;
  if (strlen(*who) > FDI_WIRE_MAX_SENDER) {
    snprintf(err, len, "a sender's name is at most %d characters", FDI_WIRE_MAX_SENDER);
    return NULL;
  }
  /* signed with the sender's own key, so that the diagram knows who acted */
  *st = FDI_ERR_IO;
  if (keys_path(keys) && !(*auth = fdi_auth_load(keys_path(keys), *who, err, len)))
    return NULL; /* not sent */
  if (!*auth) {
    char line[256];
    snprintf(line, sizeof line,
             "%s: no key file (--keys, FDI_LCM_KEYS): the %s goes unsigned, and a diagram with a "
             "key refuses it (docs/security.md)",
             tool, what);
    note(report, user, line);
  }
  lcm_t *lcm = open_lcm(url, err, len);
  if (!lcm) fdi_auth_free(*auth), *auth = NULL;
  return lcm;
}

/* A station's one message, encoded in buf (n bytes, or n <= 0: could not be encoded): signed,
 * published on ch, and waited for until *got or `wait` s; lcm and auth are released. 1: answered;
 * 0: sent, not waiting (err says so); -1: not sent or no answer (err says which, *st the status).
 */
static int send_and_wait(lcm_t *lcm, fdi_auth *auth, const char *ch, const char *reply_ch,
                         unsigned char *buf, int n, double wait, const int *got, const char *what,
                         fdi_status *st, char *err, size_t len) {
  int rc = -1;
  if (buf && n > 0) {
    fdi_auth_sign(auth, ch, buf, (size_t)n);
    rc = lcm_publish(lcm, ch, buf, (unsigned)n);
  }
  for (double end = now_s() + wait, now; rc == 0 && !*got && (now = now_s()) < end;)
    lcm_handle_timeout(lcm, (int)fmax(1.0, fmin(100.0, (end - now) * 1000.0)));
  lcm_destroy(lcm);
  fdi_auth_free(auth);
  *st = FDI_ERR_IO;
  if (rc != 0) {
    snprintf(err, len, "could not publish the %s (LCM error %d)", what, rc);
    return -1;
  }
  if (!(wait > 0.0)) {
    snprintf(err, len, "sent (not waiting for an answer)");
    *st = FDI_OK;
    return 0;
  }
  if (!*got) {
    snprintf(err, len,
             "no answer on %s within %g s: no diagram takes %ss on %s, or it refused this one "
             "unheard (unsigned, or not authenticated: its log says which)",
             reply_ch, wait, what, ch);
    return -1;
  }
  return 1;
}

fdi_status fdi_live_send_alarm_command(const char *url, const char *channel, const char *block,
                                       const char *alarm, const char *command, double duration,
                                       const char *operator_id, const char *keys, double wait,
                                       fdi_live_report_fn report, void *user, char *err,
                                       size_t len) {
  static const char *const verbs[] = {"ack", "reset", "shelve", "unshelve", "remove", "restore"};
  int known = 0;
  for (size_t i = 0; i < sizeof verbs / sizeof verbs[0]; i++)
    known |= command && strcmp(command, verbs[i]) == 0;
  if (!known) {
    snprintf(err, len, "unknown alarm command '%s': ack, reset, shelve, unshelve, remove, restore",
             command ? command : "");
    return FDI_ERR_ARG;
  }
  if (!(duration >= 0.0)) {
    snprintf(err, len, "a shelve duration is 0 or more seconds, not %g", duration);
    return FDI_ERR_ARG;
  }
  const char *who;
  fdi_auth *auth;
  fdi_status st;
  lcm_t *lcm = open_station(url, operator_id, keys, "fdi alarm", "command", report, user, &who,
                            &auth, &st, err, len);
  if (!lcm) return st;
  const char *ch = channel ? channel : "FDI_ALARM_COMMANDS";
  char reply_ch[160];
  snprintf(reply_ch, sizeof reply_ch, "%s_REPLY", ch);
  reply_wait w = {.who = who, .auth = auth};
  if (wait > 0.0) lcm_subscribe(lcm, reply_ch, on_reply, &w); /* before the command leaves */
  fdi_alarm_command_t c = {.utime = fdi_auth_now_us(),
                           .block = (char *)block,
                           .alarm = (char *)(alarm ? alarm : "*"),
                           .command = (char *)command,
                           .duration = duration,
                           .operator_id = (char *)who};
  /* a station's run is one command: its epoch is the moment, its counter 1 */
  c.auth = (fdi_auth_t){.sender = (char *)who, .epoch = c.utime, .counter = 1};
  w.epoch = c.auth.epoch;
  int n = fdi_alarm_command_t_encoded_size(&c);
  unsigned char *buf = n > 0 ? malloc((size_t)n) : NULL;
  if (buf && fdi_alarm_command_t_encode(buf, 0, n, &c) != n) n = 0;
  int answered =
      send_and_wait(lcm, auth, ch, reply_ch, buf, n, wait, &w.got, "command", &st, err, len);
  free(buf);
  if (answered <= 0) return st;
  snprintf(err, len, "%s at t = %.2f s%s%s (answered by '%s'%s)", w.applied ? "applied" : "refused",
           w.t, w.applied ? "" : ": ", w.reason, w.sender,
           w.verified ? ", authenticated" : ", NOT authenticated: no key for it here");
  return w.applied ? FDI_OK : FDI_ERR_RUNTIME; /* RUNTIME: the diagram refused it */
}

/* What fdi set and fdi get wait for: the diagram's answer to their one write. */
typedef struct {
  const char *who;
  int64_t epoch;
  const fdi_auth *auth;
  int got, verified;
  fdi_live_write_answer *a;
} write_wait;

static void on_write_reply(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  write_wait *w = user;
  fdi_wire_write_reply r;
  if (fdi_wire_decode_write_reply(rb->data, rb->data_size, __fdi_write_reply_t_get_hash(), &r) !=
      FDI_WIRE_OK)
    return;
  if (strcmp(r.operator_id, w->who) != 0 || r.command_epoch != w->epoch) return; /* another's */
  int verified = 0;
  if (w->auth && fdi_auth_has_key(w->auth, r.auth.sender)) {
    if (fdi_auth_verify(w->auth, channel, rb->data, &r.auth) != FDI_AUTH_OK) return; /* forged */
    verified = 1;
  }
  if (w->got && w->verified && !verified) return; /* a verified answer is not replaced */
  w->got = 1, w->verified = verified;
  fdi_live_write_answer *a = w->a;
  a->applied = r.applied != 0, a->verified = verified, a->t = r.t, a->scan = r.scan;
  snprintf(a->reason, sizeof a->reason, "%s", r.reason);
  snprintf(a->old, sizeof a->old, "%s", r.old);
  snprintf(a->now, sizeof a->now, "%s", r.now);
  snprintf(a->role, sizeof a->role, "%s", r.role);
  snprintf(a->sender, sizeof a->sender, "%s", r.auth.sender);
}

fdi_status fdi_live_send_write(const char *url, const char *channel, const char *target,
                               const char *value, const char *operator_id, const char *keys,
                               double wait, fdi_live_report_fn report, void *user,
                               fdi_live_write_answer *answer, char *err, size_t len) {
  fdi_live_write_answer scratch;
  fdi_live_write_answer *a = answer ? answer : &scratch;
  memset(a, 0, sizeof *a);
  const char *dot = target ? strchr(target, '.') : NULL;
  if (!dot || dot == target || !dot[1] || strchr(target, '=')) {
    snprintf(err, len, "'%s': name block.param", target ? target : "");
    return FDI_ERR_ARG;
  }
  if ((size_t)(dot - target) > FDI_WIRE_MAX_STRING || strlen(dot + 1) > FDI_WIRE_MAX_STRING ||
      (value && strlen(value) > FDI_WIRE_MAX_STRING)) {
    snprintf(err, len, "a block, parameter or value is at most %d characters", FDI_WIRE_MAX_STRING);
    return FDI_ERR_ARG;
  }
  const char *who;
  fdi_auth *auth;
  fdi_status st;
  lcm_t *lcm = open_station(url, operator_id, keys, "fdi set", "write", report, user, &who, &auth,
                            &st, err, len);
  if (!lcm) return st;
  const char *ch = channel ? channel : "FDI_WRITES";
  char reply_ch[160], block[FDI_WIRE_MAX_STRING + 1];
  snprintf(reply_ch, sizeof reply_ch, "%s_REPLY", ch);
  snprintf(block, sizeof block, "%.*s", (int)(dot - target), target);
  write_wait w = {.who = who, .auth = auth, .a = a};
  if (wait > 0.0) lcm_subscribe(lcm, reply_ch, on_write_reply, &w); /* before the write leaves */
  fdi_write_command_t c = {.utime = fdi_auth_now_us(),
                           .block = block,
                           .param = (char *)(dot + 1),
                           .value = (char *)(value ? value : ""),
                           .operator_id = (char *)who};
  c.auth = (fdi_auth_t){.sender = (char *)who, .epoch = c.utime, .counter = 1};
  w.epoch = c.auth.epoch;
  int n = fdi_write_command_t_encoded_size(&c);
  unsigned char *buf = n > 0 ? malloc((size_t)n) : NULL;
  if (buf && fdi_write_command_t_encode(buf, 0, n, &c) != n) n = 0;
  int answered =
      send_and_wait(lcm, auth, ch, reply_ch, buf, n, wait, &w.got, "write", &st, err, len);
  free(buf);
  if (answered <= 0) return st;
  if (a->applied)
    snprintf(err, len, "%s = %s (was %s) at t = %.2f s, from scan %lld, as %s (answered by '%s'%s)",
             target, a->now, a->old, a->t, (long long)a->scan, a->role, a->sender,
             a->verified ? ", authenticated" : ", NOT authenticated: no key for it here");
  else
    snprintf(err, len, "refused at t = %.2f s: %s (answered by '%s'%s)", a->t, a->reason, a->sender,
             a->verified ? ", authenticated" : ", NOT authenticated: no key for it here");
  return a->applied ? FDI_OK : FDI_ERR_RUNTIME;
}

/* The latest message of each alarm heard, by block and index. */
typedef struct {
  char block[128], name[128];
  int index, state, priority, active;
  double t, t_raised, shelved_until;
} heard_alarm;

typedef struct {
  heard_alarm *a;
  int n, cap;
  fdi_auth *auth;  /* with a key file: only alarms whose tag verifies are listed */
  fdi_replay seen; /* and no alarm is taken twice */
  long malformed, unauthenticated;
} heard_list;

static void on_alarm(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  heard_list *h = user;
  fdi_wire_alarm m;
  int32_t cand[64];
  if (fdi_wire_decode_alarm(rb->data, rb->data_size, __fdi_alarm_t_get_hash(), &m, cand, 64) !=
      FDI_WIRE_OK) {
    h->malformed++;
    return;
  }
  if (h->auth) {
    int first;
    double skew = 1e-6 * fabs((double)m.utime - (double)fdi_auth_now_us());
    if (fdi_auth_verify(h->auth, channel, rb->data, &m.auth) != FDI_AUTH_OK ||
        !(skew <= FDI_AUTH_MAX_SKEW)) {
      h->unauthenticated++;
      return;
    }
    fdi_replay_verdict v =
        fdi_replay_admit(&h->seen, m.auth.sender, m.auth.epoch, m.auth.counter, &first);
    if (v != FDI_REPLAY_FRESH && v != FDI_REPLAY_NEW_EPOCH) {
      h->unauthenticated++;
      return;
    }
  }
  int k;
  for (k = 0; k < h->n; k++)
    if (h->a[k].index == m.index && strcmp(h->a[k].block, m.block) == 0 &&
        (m.index >= 0 || strcmp(h->a[k].name, m.name) == 0))
      break;
  if (k == h->n && h->n < h->cap) h->n++;
  if (k < h->n && (h->a[k].block[0] == '\0' || m.t >= h->a[k].t)) {
    heard_alarm *a = &h->a[k];
    snprintf(a->block, sizeof a->block, "%s", m.block);
    snprintf(a->name, sizeof a->name, "%s", m.name);
    a->index = m.index, a->state = m.state, a->priority = m.priority, a->active = m.active;
    a->t = m.t, a->t_raised = m.t_raised, a->shelved_until = m.shelved_until;
  }
}

fdi_status fdi_live_list_alarms(const char *url, const char *channel, const char *keys, double wait,
                                FILE *out, int *heard, fdi_live_report_fn report, void *user,
                                char *err, size_t len) {
  *heard = 0;
  heard_list h = {.cap = 1024};
  if (keys_path(keys) && !(h.auth = fdi_auth_load(keys_path(keys), NULL, err, len)))
    return FDI_ERR_IO;
  lcm_t *lcm = open_lcm(url, err, len);
  if (!lcm) {
    fdi_auth_free(h.auth);
    return FDI_ERR_IO;
  }
  h.a = calloc(1024, sizeof(heard_alarm));
  if (!h.a) {
    lcm_destroy(lcm);
    fdi_auth_free(h.auth);
    snprintf(err, len, "out of memory");
    return FDI_ERR_NOMEM;
  }
  lcm_subscribe(lcm, channel ? channel : "FDI_ALARMS", on_alarm, &h);
  for (double end = now_s() + wait, now; (now = now_s()) < end;)
    lcm_handle_timeout(lcm, (int)fmax(1.0, fmin(100.0, (end - now) * 1000.0)));
  lcm_destroy(lcm);
  fprintf(out, "%-12s %-5s %-32s %-9s %-15s %-6s %10s  %s\n", "block", "index", "alarm", "priority",
          "state", "active", "raised", "as of");
  for (int k = 0; k < h.n; k++) {
    const heard_alarm *a = &h.a[k];
    char raised[32] = "-";
    if (a->t_raised >= 0.0) snprintf(raised, sizeof raised, "%.2f s", a->t_raised);
    fprintf(out, "%-12s %-5d %-32s %-9s %-15s %-6s %10s  t = %.2f s%s\n", a->block, a->index,
            a->name, fdi_alarm_priority_str(a->priority), fdi_alarm_state_str(a->state),
            a->active ? "yes" : "no", raised, a->t, a->shelved_until >= 0.0 ? " (shelved)" : "");
  }
  if (h.malformed || h.unauthenticated) {
    char line[160];
    snprintf(line, sizeof line,
             "fdi alarm: %ld malformed and %ld unauthenticated or replayed messages ignored",
             h.malformed, h.unauthenticated);
    note(report, user, line);
  }
  if (!h.auth)
    note(report, user,
         "fdi alarm: no key file (FDI_LCM_KEYS, --keys): the list is not authenticated");
  *heard = h.n;
  free(h.a);
  fdi_auth_free(h.auth);
  return FDI_OK;
}
