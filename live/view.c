/* view.c - the live terminal view (view.h). */
#define _POSIX_C_SOURCE 200809L
#include "view.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

enum { MAX_ROWS = 64, ALARM_ROWS = 16, EVENT_ROWS = 6, BAR = 20 };

typedef struct {
  char label[64];
  char unit[24]; /* from the config's labels (h1 [mm]: mm), "" none */
  fdi_ref ref, symptom;
  double bound;
  int has_symptom;
} row;

struct fdi_view {
  FILE *tty;
  const fdi_engine *e;
  char title[256];
  row sig[MAX_ROWS], res[MAX_ROWS];
  int n_sig, n_res;
  FILE *log; /* memory stream of the host's messages */
  char *log_buf;
  size_t log_len;
  double last_draw;
};

/* SGR colours: what an operator station uses, by state */
#define RESET   "\x1b[0m"
#define BOLD    "\x1b[1m"
#define DIM     "\x1b[2m"
#define RED     "\x1b[1;31m"
#define YELLOW  "\x1b[33m"
#define CYAN    "\x1b[36m"
#define INVERSE "\x1b[7m"
#define EOL     "\x1b[K\n" /* clear the rest of the line */

static double wall_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

fdi_view *fdi_view_new(FILE *tty, const fdi_engine *e, const char *title) {
  fdi_view *v = calloc(1, sizeof *v);
  if (!v) return NULL;
  v->tty = tty, v->e = e, v->last_draw = -1e9;
  snprintf(v->title, sizeof v->title, "%s", title);
  v->log = open_memstream(&v->log_buf, &v->log_len);
  if (!v->log) return free(v), NULL;
  fputs("\x1b[H\x1b[2J", tty); /* home, clear the screen once */
  return v;
}

void fdi_view_add_signal(fdi_view *v, const char *label, fdi_ref ref) {
  if (!v || v->n_sig == MAX_ROWS) return;
  row *r = &v->sig[v->n_sig++];
  /* a status-line label may carry separators for that line ("| r'1", "(t' 0.1) | alarm"): the
   * view has its own layout, so only the name after the last '|' is kept */
  const char *bar = strrchr(label, '|');
  if (bar) label = bar + 1;
  while (*label == ' ') label++;
  snprintf(r->label, sizeof r->label, "%s", label);
  r->ref = ref;
  /* the unit the config gives the signal (labels = ( { ...; unit = "mm"; } )): "h1 [mm]" */
  r->unit[0] = '\0';
  const char *full = fdi_engine_label(v->e, ref), *open = full ? strrchr(full, '[') : NULL;
  size_t n = open ? strcspn(open + 1, "]") : 0;
  if (open && open[1 + n] == ']' && n > 0)
    snprintf(r->unit, sizeof r->unit, "%.*s", (int)n, open + 1);
}

void fdi_view_add_residual(fdi_view *v, const char *name, fdi_ref value, double bound,
                           int has_symptom, fdi_ref symptom) {
  if (!v || v->n_res == MAX_ROWS) return;
  row *r = &v->res[v->n_res++];
  snprintf(r->label, sizeof r->label, "%s", name);
  r->ref = value, r->bound = bound, r->has_symptom = has_symptom, r->symptom = symptom;
}

FILE *fdi_view_log(fdi_view *v) { return v ? v->log : NULL; }

static const char *quality_mark(fdi_signal s) {
  return s.q == FDI_BAD ? " BAD" : s.q == FDI_UNCERTAIN ? " ?" : "";
}

/* |value| against the bound: the bar's end at the bound is '|', full at twice the bound. */
static void draw_bar(FILE *f, double value, double bound) {
  char bar[BAR + 1];
  int fill = isfinite(value) && bound > 0.0 ? (int)fmin(BAR, fabs(value) / (2.0 * bound) * BAR) : 0;
  for (int i = 0; i < BAR; i++) bar[i] = i < fill ? '#' : i == BAR / 2 ? '|' : '.';
  bar[BAR] = '\0';
  fprintf(f, "[%s]", bar);
}

static const char *state_colour(int st) {
  switch (st) {
  case FDI_ALARM_UNACK: return RED;
  case FDI_ALARM_ACKED: return YELLOW;
  case FDI_ALARM_RTN_UNACK:
  case FDI_ALARM_LATCHED: return CYAN;
  default: return DIM;
  }
}

/* Prints the alarms on the board (on_board) of priority prio (0: any), or the others, up to
 * ALARM_ROWS rows in all; returns the rows printed so far. */
static int draw_alarm_rows(const fdi_view *v, FILE *f, int on_board, int prio, int rows) {
  for (int b = 0; b < fdi_engine_block_count(v->e); b++)
    for (int i = 0; i < fdi_alarm_count(v->e, b) && rows < ALARM_ROWS; i++) {
      fdi_alarm_info a;
      fdi_alarm_get(v->e, b, i, &a);
      if (fdi_alarm_on_board(a.state) != on_board || (prio && a.priority != prio)) continue;
      char raised[32] = "-";
      if (a.t_raised >= 0.0) snprintf(raised, sizeof raised, "%.2f s", a.t_raised);
      fprintf(f, "  %s%-9s %-15s %-32.32s %10s %6.0f%s" RESET EOL, state_colour(a.state),
              fdi_alarm_priority_str(a.priority), fdi_alarm_state_str(a.state), a.name, raised,
              a.count, a.chattering ? " chattering" : "");
      rows++;
    }
  return rows;
}

static void draw_alarms(fdi_view *v, FILE *f) {
  int total = 0, shown = 0, unack = 0;
  for (int b = 0; b < fdi_engine_block_count(v->e); b++)
    for (int i = 0; i < fdi_alarm_count(v->e, b); i++) {
      fdi_alarm_info a;
      fdi_alarm_get(v->e, b, i, &a);
      total++;
      shown += fdi_alarm_on_board(a.state);
      unack += fdi_alarm_unacked(a.state);
    }
  if (!total) return;
  fprintf(f, BOLD "ALARMS" RESET "  %d on the board, %d unacknowledged, of %d" EOL, shown, unack,
          total);
  fprintf(f, "  %-9s %-15s %-32s %10s %6s" EOL, "priority", "state", "alarm", "raised", "count");
  /* the ones needing the operator first, most urgent first; then the rest in order */
  int rows = 0;
  for (int prio = FDI_PRIORITY_CRITICAL; prio <= FDI_PRIORITY_LOW; prio++)
    rows = draw_alarm_rows(v, f, 1, prio, rows);
  rows = draw_alarm_rows(v, f, 0, 0, rows);
  if (rows < total) fprintf(f, DIM "  ... %d more" RESET EOL, total - rows);
}

static void draw_events(fdi_view *v, FILE *f) {
  fflush(v->log);
  if (!v->log_len) return;
  /* the last EVENT_ROWS lines of the messages */
  size_t start = v->log_len;
  for (int lines = 0; start > 0; start--)
    if (v->log_buf[start - 1] == '\n' && start != v->log_len && ++lines == EVENT_ROWS) break;
  fprintf(f, BOLD "MESSAGES" RESET EOL);
  const char *p = v->log_buf + start;
  while (*p) {
    size_t n = strcspn(p, "\n");
    fprintf(f, "  %.*s" EOL, (int)(n > 120 ? 120 : n), p);
    p += n + (p[n] == '\n');
  }
}

void fdi_view_update(fdi_view *v, double t, int force) {
  if (!v) return;
  double now = wall_s();
  if (!force && now - v->last_draw < 0.1) return;
  v->last_draw = now;
  FILE *f = v->tty;
  fputs("\x1b[H", f); /* home: redraw in place */
  fprintf(f, BOLD "%s" RESET "   t = %.2f s" EOL EOL, v->title, t);
  if (v->n_sig) {
    fprintf(f, BOLD "SIGNALS" RESET EOL);
    for (int i = 0; i < v->n_sig; i++) {
      fdi_signal s = fdi_engine_read(v->e, v->sig[i].ref);
      fprintf(f, "  %-24s %12.4g %-6s%s" EOL, v->sig[i].label, s.v, v->sig[i].unit,
              quality_mark(s));
    }
    fputs(EOL, f);
  }
  if (v->n_res) {
    fprintf(f, BOLD "RESIDUALS" RESET "%*s  %10s %10s" EOL, 19, "", "value", "bound");
    for (int i = 0; i < v->n_res; i++) {
      const row *r = &v->res[i];
      fdi_signal s = fdi_engine_read(v->e, r->ref);
      int on = r->has_symptom && fdi_engine_read(v->e, r->symptom).v != 0.0;
      fprintf(f, "  %-24s %10.4g %10.4g  ", r->label, s.v, r->bound);
      draw_bar(f, s.v, r->bound);
      fprintf(f, "%s%s" EOL, on ? "  " INVERSE " SYMPTOM " RESET : "", quality_mark(s));
    }
    fputs(EOL, f);
  }
  draw_alarms(v, f);
  fputs(EOL, f);
  draw_events(v, f);
  fputs("\x1b[J", f); /* clear below */
  fflush(f);
}

void fdi_view_close(fdi_view *v, double t, FILE *rest) {
  if (!v) return;
  fdi_view_update(v, t, 1);
  fclose(v->log);
  if (rest && v->log_len) {
    fputs("\n", rest);
    fwrite(v->log_buf, 1, v->log_len, rest);
  }
  free(v->log_buf);
  free(v);
}
