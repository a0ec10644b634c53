/*
 * alarm - alarm management as ISA-18.2 / IEC 62682 describe it, one alarm per element of IN, each
 * with its own state (fdi/alarms.h: A normal, B unacknowledged, C acknowledged, D returned
 * unacknowledged, E latched, F shelved, G suppressed by design, H out of service):
 *
 *   condition      IN[i] != 0, after on_delay (s it must hold before it counts) and off_delay
 *                  (s it must stay clear): chattering control
 *   A -> B         the condition becomes active: the alarm is annunciated (COUNT, T_RAISED)
 *   B -> C         acknowledged (ACK: all, ACK_EACH[i]: this one, or an operator command)
 *   B -> D         the condition clears before anyone acknowledged it
 *   C -> A         it clears after acknowledgement; a latching alarm goes to E instead and
 *                  waits for a reset (another acknowledgement)
 *   D, E -> A      acknowledged; D, E -> B when the condition returns
 *   F, G, H        shelved (SHELVE[i] or a command, for at most shelve_time s), suppressed
 *                  while SUPPRESS is nonzero (alarms with suppressible = 1), out of service
 *                  (a command, or out_of_service = 1): not annunciated; leaving them, the alarm
 *                  is judged afresh and annunciated again if its condition is active
 *
 * An acknowledgement applies to the state shown before the scan, so an alarm that rises in the
 * scan of an ACK stays unacknowledged. A BAD condition neither raises nor clears its alarm (the
 * channel holds, marked UNCERTAIN) and, with bad_alarm, raises the channel's bad-quality alarm,
 * a second alarm with its own state (index width + i, name "<name> bad quality"), once the
 * channel has had a usable value: a diagram starting up (filters filling, estimators in their
 * first batch) is not a failed instrument.
 *
 * FIRST_OUT (1-based, 0 none) is the first alarm annunciated since none was in B-E; kept until
 * all are back in A (or F-H). The EEMUA 191 figures (fdi/alarms.h fdi_alarm_metrics) are kept
 * as the run goes: RATE is the annunciations of the last 10 minutes (at most 128), FLOOD is 1
 * from more than flood_on of them until fewer than flood_off, STANDING counts the alarms active
 * for standing_time or longer, CHATTER[i] is 1 while alarm i has been annunciated chatter_n
 * times within chatter_window s.
 */
#include <stdio.h>
#include <string.h>

#include "alarm.h"
#include "builtin.h"

enum {
  P_WIDTH,
  P_NAMES,
  P_PRIORITY,
  P_LATCHING,
  P_ON_DELAY,
  P_OFF_DELAY,
  P_SHELVE_TIME,
  P_BAD_ALARM,
  P_SUPPRESSIBLE,
  P_OUT_OF_SERVICE,
  P_STANDING,
  P_CHATTER_N,
  P_CHATTER_WINDOW,
  P_FLOOD_ON,
  P_FLOOD_OFF
};
enum { I_IN, I_ACK, I_ACK_EACH, I_SHELVE, I_SUPPRESS };
enum {
  O_ALARM,
  O_UNACK,
  O_FIRST_OUT,
  O_T_RAISED,
  O_COUNT,
  O_STATE,
  O_BAD_STATE,
  O_CHATTER,
  O_RATE,
  O_FLOOD,
  O_STANDING
};

#define RATE_WINDOW 600.0 /* s: EEMUA 191 counts alarms per 10 minutes */

static const double zero[] = {0.0}, one[] = {1.0}, medium[] = {FDI_PRIORITY_MEDIUM};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_WIDTH, "width", 1, "number of alarms", .limits = FDI_HAS_MIN | FDI_HAS_MAX,
                  .min = 1, .max = 256),
    [P_NAMES] = {.name = "names",
                 .kind = FDI_PARAM_STRING_ARRAY,
                 .description = "one name per alarm (\"LT-101 level high\"); default block[i]"},
    FDI_ONE_OR_N_PARAM(P_PRIORITY, "priority", medium, FDI_HAS_MIN | FDI_HAS_MAX, 1, 4, NULL,
                       "1 critical, 2 high, 3 medium, 4 low: one, or one per alarm"),
    FDI_ONE_OR_N_PARAM(P_LATCHING, "latching", zero, FDI_HAS_MIN | FDI_HAS_MAX, 0, 1, NULL,
                       "1: stays latched after it clears until reset (one or per alarm)"),
    FDI_ONE_OR_N_PARAM(P_ON_DELAY, "on_delay", zero, FDI_HAS_MIN, 0, 0, "s",
                       "the condition must hold this long to count (one or per alarm)"),
    FDI_ONE_OR_N_PARAM(P_OFF_DELAY, "off_delay", zero, FDI_HAS_MIN, 0, 0, "s",
                       "it must stay clear this long to clear (one or per alarm)"),
    FDI_REAL_PARAM(P_SHELVE_TIME, "shelve_time", 3600.0,
                   "how long a shelve lasts, and the most a command may ask",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0, .unit = "s"),
    FDI_BOOL_PARAM(P_BAD_ALARM, "bad_alarm", 1,
                   "a bad-quality alarm per channel, raised while IN[i] is BAD"),
    FDI_ONE_OR_N_PARAM(P_SUPPRESSIBLE, "suppressible", one, FDI_HAS_MIN | FDI_HAS_MAX, 0, 1, NULL,
                       "1: suppressed while SUPPRESS is nonzero (one or per alarm)"),
    FDI_ONE_OR_N_PARAM(P_OUT_OF_SERVICE, "out_of_service", zero, FDI_HAS_MIN | FDI_HAS_MAX, 0, 1,
                       NULL, "1: starts out of service (one or per alarm)"),
    FDI_REAL_PARAM(P_STANDING, "standing_time", 86400.0,
                   "an alarm active this long is standing (EEMUA 191: 24 h)",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0, .unit = "s"),
    FDI_INT_PARAM(P_CHATTER_N, "chatter_n", 3,
                  "annunciations within chatter_window that make it chatter",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 2, .max = FDI_ALARM_CHATTER_MAX),
    FDI_REAL_PARAM(P_CHATTER_WINDOW, "chatter_window", 60.0,
                   "window for chattering (ISA-18.2: 3 in 60 s)",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0, .unit = "s"),
    FDI_INT_PARAM(P_FLOOD_ON, "flood_on", 10, "a flood starts above this many alarms in 10 minutes",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = FDI_ALARM_RING - 1),
    FDI_INT_PARAM(P_FLOOD_OFF, "flood_off", 5, "and ends below this many",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = FDI_ALARM_RING - 1),
};

static const fdi_port_desc inputs[] = {
    [I_IN] = {.name = "IN",
              .width_param = "width",
              .description = "alarm conditions (nonzero = in alarm)"},
    [I_ACK] = {.name = "ACK", .optional = 1, .description = "rising edge: acknowledge every alarm"},
    [I_ACK_EACH] = {.name = "ACK_EACH",
                    .width_param = "width",
                    .optional = 1,
                    .description = "rising edge of element i: acknowledge alarm i"},
    [I_SHELVE] = {.name = "SHELVE",
                  .width_param = "width",
                  .optional = 1,
                  .description = "rising edge of element i: shelve alarm i for shelve_time"},
    [I_SUPPRESS] = {.name = "SUPPRESS",
                    .optional = 1,
                    .description = "nonzero: suppress the suppressible alarms (e.g. start-up)"},
};
static const fdi_port_desc outputs[] = {
    [O_ALARM] = {.name = "ALARM",
                 .width_param = "width",
                 .description = "1 while it needs the operator (states B-E)"},
    [O_UNACK] = {.name = "UNACK",
                 .width_param = "width",
                 .description = "1 until acknowledged (B, D)"},
    [O_FIRST_OUT] = {.name = "FIRST_OUT",
                     .description = "first alarm annunciated since none was in B-E (1-based), 0"},
    [O_T_RAISED] = {.name = "T_RAISED",
                    .width_param = "width",
                    .unit = "s",
                    .description = "time of the latest annunciation, -1 never"},
    [O_COUNT] = {.name = "COUNT", .width_param = "width", .description = "annunciations"},
    [O_STATE] = {.name = "STATE",
                 .width_param = "width",
                 .description = "0 normal, 1 unack, 2 acked, 3 rtn-unack, 4 latched, 5 shelved, "
                                "6 suppressed, 7 out of service"},
    [O_BAD_STATE] = {.name = "BAD_STATE",
                     .width_param = "width",
                     .description = "state of the channel's bad-quality alarm"},
    [O_CHATTER] = {.name = "CHATTER", .width_param = "width", .description = "1 while chattering"},
    [O_RATE] = {.name = "RATE", .description = "annunciations in the last 10 minutes"},
    [O_FLOOD] = {.name = "FLOOD", .description = "1 during an alarm flood"},
    [O_STANDING] = {.name = "STANDING", .description = "alarms active for standing_time or more"},
};

static size_t alarm_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  size_t n = (size_t)p[P_WIDTH].integer, records = p[P_BAD_ALARM].integer ? 2 * n : n;
  /* the records (a bad-quality alarm per channel only when bad_alarm is on), then two edge
   * detectors per channel (ACK_EACH, SHELVE) */
  return records * sizeof(alarm_record) + 2 * n * sizeof(double);
}

static void alarm_reset(void *state) {
  alarm_state *s = state;
  for (int i = 0; i < s->n_total; i++) {
    alarm_record *r = &s->rec[i];
    r->removed = r->removed_cfg;
    r->state = r->removed ? FDI_ALARM_OUT_OF_SERVICE : FDI_ALARM_NORMAL;
    r->raw = r->active = r->shelved = r->chattering = r->seen = 0;
    r->pending = 0;
    r->t_raw = r->t_changed = 0.0;
    r->t_raised = r->t_active = -1.0;
    r->count = r->chatter_episodes = 0.0;
    r->n_recent = 0;
  }
  for (int i = 0; i < 2 * s->n; i++) s->last_edge[i] = 0.0;
  s->first_out = 0;
  s->last_ack = 0.0;
  s->ring_head = s->ring_count = 0;
  s->m = (fdi_alarm_metrics){0};
  s->period_count = s->in_flood = s->started = 0;
}

static fdi_status alarm_init(void *state, fdi_init_ctx *ctx) {
  alarm_state *s = state;
  const fdi_param_value *p = ctx->params;
  int n = (int)p[P_WIDTH].integer;
  static const int per_alarm[] = {P_PRIORITY,  P_LATCHING,     P_ON_DELAY,
                                  P_OFF_DELAY, P_SUPPRESSIBLE, P_OUT_OF_SERVICE};
  for (size_t k = 0; k < sizeof per_alarm / sizeof per_alarm[0]; k++)
    if (fdi_param_one_or_n(ctx, per_alarm[k], n) != FDI_OK) return FDI_ERR_PARAM;
  if (p[P_NAMES].len != 0 && p[P_NAMES].len != n)
    return fdi_param_error(ctx, P_NAMES, "needs one name per alarm (%d), not %d", n,
                           p[P_NAMES].len);
  if (p[P_FLOOD_OFF].integer > p[P_FLOOD_ON].integer)
    return fdi_param_error(ctx, P_FLOOD_OFF, "must not exceed flood_on (%ld)",
                           p[P_FLOOD_ON].integer);
  memset(s, 0, sizeof *s);
  s->n = n;
  s->n_total = p[P_BAD_ALARM].integer ? 2 * n : n;
  s->rec = ctx->extra;
  s->last_edge = (double *)(s->rec + s->n_total);
  s->on_delay = &p[P_ON_DELAY], s->off_delay = &p[P_OFF_DELAY];
  s->suppressible = &p[P_SUPPRESSIBLE];
  s->shelve_time = p[P_SHELVE_TIME].real;
  s->standing_time = p[P_STANDING].real;
  s->chatter_n = (int)p[P_CHATTER_N].integer;
  s->chatter_window = p[P_CHATTER_WINDOW].real;
  s->flood_on = (int)p[P_FLOOD_ON].integer;
  s->flood_off = (int)p[P_FLOOD_OFF].integer;
  for (int i = 0; i < s->n_total; i++) {
    alarm_record *r = &s->rec[i];
    int ch = i % n;
    if (p[P_NAMES].len)
      snprintf(r->name, sizeof r->name, "%s", p[P_NAMES].strings[ch]);
    else
      snprintf(r->name, sizeof r->name, "%s[%d]", ctx->instance, ch);
    if (i >= n) {
      size_t used = strlen(r->name);
      snprintf(r->name + used, sizeof r->name - used, " bad quality");
    }
    r->quality = i >= n;
    r->priority = (int)fdi_param_elem(&p[P_PRIORITY], ch);
    r->latching = !r->quality && fdi_param_elem(&p[P_LATCHING], ch) != 0.0;
    r->removed_cfg = fdi_param_elem(&p[P_OUT_OF_SERVICE], ch) != 0.0;
  }
  alarm_reset(s);
  return FDI_OK;
}

void fdi_alarm_queue(alarm_state *s, int i, unsigned cmd, double duration) {
  for (int k = i < 0 ? 0 : i; k < (i < 0 ? s->n_total : i + 1); k++) {
    alarm_record *r = &s->rec[k];
    if (cmd & ALARM_CMD_SHELVE) r->pending &= ~(unsigned)ALARM_CMD_UNSHELVE;
    if (cmd & ALARM_CMD_UNSHELVE) r->pending &= ~(unsigned)ALARM_CMD_SHELVE;
    if (cmd & ALARM_CMD_REMOVE) r->pending &= ~(unsigned)ALARM_CMD_RESTORE;
    if (cmd & ALARM_CMD_RESTORE) r->pending &= ~(unsigned)ALARM_CMD_REMOVE;
    r->pending |= cmd;
    if (cmd & ALARM_CMD_SHELVE) r->pending_shelve = duration;
  }
}

/* Times are multiples of the base tick; a tolerance keeps a delay of k periods exact. */
static int elapsed(double t, double since, double delay) {
  return t - since >= delay - 1e-9 * (1.0 + delay);
}

static void set_state(alarm_record *r, int st, double t) {
  if (r->state == st) return;
  r->state = (uint8_t)st;
  r->t_changed = t;
}

static void annunciate(alarm_state *s, alarm_record *r, double t, int index, int *first) {
  set_state(r, FDI_ALARM_UNACK, t);
  r->count += 1.0;
  r->t_raised = t;
  s->m.annunciated += 1.0;
  s->period_count++;
  if (*first == 0) *first = index + 1;
  /* chattering: the last chatter_n annunciations within the window */
  if (r->n_recent == s->chatter_n) {
    memmove(r->recent, r->recent + 1, (size_t)(s->chatter_n - 1) * sizeof r->recent[0]);
    r->n_recent--;
  }
  r->recent[r->n_recent++] = t;
  int was = r->chattering;
  r->chattering = r->n_recent == s->chatter_n && t - r->recent[0] <= s->chatter_window;
  if (r->chattering) {
    s->m.chatter_events += 1.0;
    if (!was && r->chatter_episodes == 0.0) s->m.chattering += 1.0;
    if (!was) r->chatter_episodes += 1.0;
  }
  /* rolling 10-minute window */
  if (s->ring_count == FDI_ALARM_RING) {
    s->ring_head = (s->ring_head + 1) % FDI_ALARM_RING;
    s->ring_count--;
  }
  s->ring[(s->ring_head + s->ring_count) % FDI_ALARM_RING] = t;
  s->ring_count++;
}

static void step_record(alarm_state *s, int i, double t, int ack, int suppress, int *first) {
  alarm_record *r = &s->rec[i];
  unsigned cmd = r->pending;
  r->pending = 0;
  if (cmd & ALARM_CMD_REMOVE) r->removed = 1;
  if (cmd & ALARM_CMD_RESTORE) r->removed = 0;
  if (cmd & ALARM_CMD_SHELVE) {
    double d = r->pending_shelve;
    r->shelved = 1;
    r->shelved_until = t + (d > 0.0 && d < s->shelve_time ? d : s->shelve_time);
    s->m.shelved += 1.0;
  }
  if (cmd & ALARM_CMD_UNSHELVE) r->shelved = 0;
  if (r->shelved && t >= r->shelved_until - 1e-9 * (1.0 + fabs(t))) r->shelved = 0;
  ack |= (cmd & ALARM_CMD_ACK) != 0;

  int st = r->state;
  if (r->removed) {
    set_state(r, FDI_ALARM_OUT_OF_SERVICE, t);
  } else if (suppress) {
    set_state(r, FDI_ALARM_SUPPRESSED, t);
  } else if (r->shelved) {
    set_state(r, FDI_ALARM_SHELVED, t);
  } else if (st >= FDI_ALARM_SHELVED) {
    /* back from F-H: judged afresh */
    if (r->active)
      annunciate(s, r, t, i, first);
    else
      set_state(r, FDI_ALARM_NORMAL, t);
  } else {
    if (ack) { /* what the operator saw before this scan */
      int to = st == FDI_ALARM_UNACK                                  ? FDI_ALARM_ACKED
               : st == FDI_ALARM_RTN_UNACK || st == FDI_ALARM_LATCHED ? FDI_ALARM_NORMAL
                                                                      : st;
      if (to != st) s->m.acknowledged += 1.0;
      set_state(r, to, t);
      st = to;
    }
    switch (st) {
    case FDI_ALARM_NORMAL:
    case FDI_ALARM_RTN_UNACK:
    case FDI_ALARM_LATCHED:
      if (r->active) annunciate(s, r, t, i, first);
      break;
    case FDI_ALARM_UNACK:
      if (!r->active) set_state(r, FDI_ALARM_RTN_UNACK, t);
      break;
    case FDI_ALARM_ACKED:
      if (!r->active) set_state(r, r->latching ? FDI_ALARM_LATCHED : FDI_ALARM_NORMAL, t);
      break;
    default: break;
    }
  }
  if (r->chattering && t - r->recent[0] > s->chatter_window) r->chattering = 0;
}

/* The condition after the delays: active once raw has held on_delay, clear once it has been off
 * for off_delay. */
static void filter(alarm_record *r, int raw, double t, double on_delay, double off_delay) {
  if (raw != r->raw) {
    r->raw = (uint8_t)raw;
    r->t_raw = t;
  }
  if (r->raw && !r->active && elapsed(t, r->t_raw, on_delay)) {
    r->active = 1;
    r->t_active = t;
  } else if (!r->raw && r->active && elapsed(t, r->t_raw, off_delay)) {
    r->active = 0;
    r->t_active = -1.0;
  }
}

static int rising(double *last, const fdi_io *io, int port, int i) {
  if (!io->in_connected[port] || !fdi_usable(&io->in[port][i])) return 0;
  double v = io->in[port][i].v;
  int edge = v > 0.5 && *last <= 0.5;
  *last = v;
  return edge;
}

static void metrics_step(alarm_state *s, double t, double dt) {
  if (!s->started) {
    s->started = 1;
    s->t_first = s->period_start = t;
  }
  s->m.duration = t - s->t_first + dt;
  while (t >= s->period_start + RATE_WINDOW - 1e-9) {
    s->m.periods += 1.0;
    if (s->period_count > s->m.peak_10min) s->m.peak_10min = s->period_count;
    if (s->period_count > s->flood_on) s->m.flood_periods += 1.0;
    s->period_count = 0;
    s->period_start += RATE_WINDOW;
  }
}

static void alarm_step(void *state, const fdi_io *io) {
  alarm_state *s = state;
  double t = io->t;
  metrics_step(s, t, io->dt);
  int ack_all = rising(&s->last_ack, io, I_ACK, 0);
  int suppress = io->in_connected[I_SUPPRESS] && fdi_usable(&io->in[I_SUPPRESS][0]) &&
                 io->in[I_SUPPRESS][0].v != 0.0;
  int all_clear = 1;
  for (int i = 0; i < s->n_total; i++) all_clear &= !fdi_alarm_on_board(s->rec[i].state);
  int first = 0;
  for (int i = 0; i < s->n; i++) {
    const fdi_signal *in = &io->in[I_IN][i];
    int usable = fdi_usable(in);
    double on = fdi_param_elem(s->on_delay, i), off = fdi_param_elem(s->off_delay, i);
    alarm_record *r = &s->rec[i];
    filter(r, usable ? in->v != 0.0 : r->raw, t, on, off);
    int ack = ack_all | rising(&s->last_edge[2 * i], io, I_ACK_EACH, i);
    if (rising(&s->last_edge[2 * i + 1], io, I_SHELVE, i))
      fdi_alarm_queue(s, i, ALARM_CMD_SHELVE, 0);
    int sup = suppress && fdi_param_elem(s->suppressible, i) != 0.0;
    step_record(s, i, t, ack, sup, &first);
    r->seen |= (uint8_t)usable;
    if (s->n_total > s->n) {
      filter(&s->rec[s->n + i], !usable && r->seen, t, on, off);
      step_record(s, s->n + i, t, ack, sup, &first);
    }
    uint8_t q = usable ? in->q : (uint8_t)FDI_UNCERTAIN;
    io->out[O_ALARM][i] = (fdi_signal){.v = fdi_alarm_on_board(r->state), .q = q};
    io->out[O_UNACK][i] = (fdi_signal){.v = fdi_alarm_unacked(r->state), .q = q};
    io->out[O_STATE][i] = (fdi_signal){.v = r->state, .q = q};
    io->out[O_BAD_STATE][i] =
        (fdi_signal){.v = s->n_total > s->n ? s->rec[s->n + i].state : 0, .q = FDI_GOOD};
    io->out[O_T_RAISED][i] = (fdi_signal){.v = r->t_raised, .q = FDI_GOOD};
    io->out[O_COUNT][i] = (fdi_signal){.v = r->count, .q = FDI_GOOD};
    io->out[O_CHATTER][i] = (fdi_signal){.v = r->chattering, .q = FDI_GOOD};
  }
  if (all_clear && !s->first_out) s->first_out = first;
  int any = 0, standing = 0;
  for (int i = 0; i < s->n_total; i++) {
    const alarm_record *r = &s->rec[i];
    any |= fdi_alarm_on_board(r->state);
    standing += (r->state == FDI_ALARM_UNACK || r->state == FDI_ALARM_ACKED) && r->active &&
                elapsed(t, r->t_active, s->standing_time);
  }
  if (!any) s->first_out = 0;
  /* the rolling window: annunciations of the last 10 minutes */
  while (s->ring_count && t - s->ring[s->ring_head] >= RATE_WINDOW - 1e-9) {
    s->ring_head = (s->ring_head + 1) % FDI_ALARM_RING;
    s->ring_count--;
  }
  if (!s->in_flood && s->ring_count > s->flood_on) {
    s->in_flood = 1;
    s->flood_start = t;
    s->m.floods += 1.0;
  } else if (s->in_flood && s->ring_count < s->flood_off) {
    s->in_flood = 0;
    s->m.flood_time += t - s->flood_start;
  }
  s->m.standing = standing;
  if (standing > s->m.standing_max) s->m.standing_max = standing;
  io->out[O_FIRST_OUT][0] = (fdi_signal){.v = s->first_out, .q = FDI_GOOD};
  io->out[O_RATE][0] = (fdi_signal){.v = s->ring_count, .q = FDI_GOOD};
  io->out[O_FLOOD][0] = (fdi_signal){.v = s->in_flood, .q = FDI_GOOD};
  io->out[O_STANDING][0] = (fdi_signal){.v = standing, .q = FDI_GOOD};
}

void fdi_alarm_metrics_of(const alarm_state *s, double t_now, fdi_alarm_metrics *m) {
  *m = s->m;
  if (!s->started) return;
  m->periods += 1.0;
  if (s->period_count > m->peak_10min) m->peak_10min = s->period_count;
  if (s->period_count > s->flood_on) m->flood_periods += 1.0;
  if (s->in_flood) m->flood_time += t_now - s->flood_start;
  m->per_10min = m->duration > 0.0 ? m->annunciated * RATE_WINDOW / m->duration : 0.0;
}

/* ---- The alarm-board capability (fdi/block.h): what fdi/alarms.h asks of the block -------- */

static int board_count(const void *state) { return ((const alarm_state *)state)->n_total; }

static fdi_status board_get(const void *state, int i, fdi_alarm_info *info) {
  const alarm_state *s = state;
  if (i < 0 || i >= s->n_total) return FDI_ERR_NOT_FOUND;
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

static void board_metrics(const void *state, double t, fdi_alarm_metrics *m) {
  fdi_alarm_metrics_of(state, t, m);
}

static fdi_status board_command(void *state, const char *verb, int i, double duration, char *err,
                                size_t len) {
  static const struct {
    const char *verb;
    unsigned cmd;
  } verbs[] = {{"ack", ALARM_CMD_ACK},       {"reset", ALARM_CMD_ACK},
               {"shelve", ALARM_CMD_SHELVE}, {"unshelve", ALARM_CMD_UNSHELVE},
               {"remove", ALARM_CMD_REMOVE}, {"restore", ALARM_CMD_RESTORE}};
  alarm_state *s = state;
  if (i < -1 || i >= s->n_total) {
    snprintf(err, len, "the board has alarms 0 to %d, not %d", s->n_total - 1, i);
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

static const fdi_alarm_board_ops board_ops = {
    .count = board_count, .get = board_get, .metrics = board_metrics, .command = board_command};

const fdi_block_type fdi_type_alarm = {
    .name = "alarm",
    .summary = "Alarm management (ISA-18.2): per-alarm states, acknowledgement, shelving, "
               "suppression, delays, EEMUA 191 metrics",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(alarm_state),
    .extra_size = alarm_extra,
    .init = alarm_init,
    .step = alarm_step,
    .reset = alarm_reset,
    .alarm_board = &board_ops,
};
