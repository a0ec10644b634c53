/* alarm_watch.c - a run's alarms as the host follows them (alarm_watch.h). */
#include "fdi/alarm_watch.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  int block, n;
  unsigned char *state, *active; /* as last seen */
  double *count;
} board;

struct fdi_alarm_watch {
  const fdi_engine *e;
  double onset, base_tick;
  int n_boards;
  board *b;
  /* the first annunciation, and the first at or after the onset */
  int first_block, first_index, detect_block, detect_index;
  double t_first, t_detect;
  long false_alarms; /* annunciations before the onset */
  long raised;       /* annunciations seen */
};

fdi_alarm_watch *fdi_alarm_watch_new(const fdi_engine *e, double onset) {
  fdi_alarm_watch *w = calloc(1, sizeof *w);
  if (!w) return NULL;
  *w = (fdi_alarm_watch){.e = e,
                         .onset = onset,
                         .base_tick = fdi_engine_base_tick(e),
                         .first_block = -1,
                         .detect_block = -1};
  int n = 0;
  for (int i = 0; i < fdi_engine_block_count(e); i++) n += fdi_alarm_count(e, i) >= 0;
  w->b = calloc((size_t)(n ? n : 1), sizeof *w->b);
  if (!w->b) return free(w), NULL;
  for (int i = 0; i < fdi_engine_block_count(e); i++) {
    int m = fdi_alarm_count(e, i);
    if (m < 0) continue;
    board *b = &w->b[w->n_boards++];
    b->block = i, b->n = m;
    b->state = calloc((size_t)m, 1);
    b->active = calloc((size_t)m, 1);
    b->count = calloc((size_t)m, sizeof *b->count);
    if (!b->state || !b->active || !b->count) return fdi_alarm_watch_free(w), NULL;
    for (int k = 0; k < m; k++) {
      fdi_alarm_info a;
      fdi_alarm_get(e, i, k, &a);
      b->state[k] = (unsigned char)a.state;
    }
  }
  return w;
}

void fdi_alarm_watch_free(fdi_alarm_watch *w) {
  if (!w) return;
  for (int i = 0; i < w->n_boards; i++)
    free(w->b[i].state), free(w->b[i].active), free(w->b[i].count);
  free(w->b);
  free(w);
}

int fdi_alarm_watch_boards(const fdi_alarm_watch *w) { return w ? w->n_boards : 0; }
long fdi_alarm_watch_raised(const fdi_alarm_watch *w) { return w ? w->raised : 0; }

void fdi_alarm_watch_scan(fdi_alarm_watch *w, double t, fdi_alarm_change_fn fn, void *user) {
  if (!w) return;
  for (int i = 0; i < w->n_boards; i++) {
    board *b = &w->b[i];
    for (int k = 0; k < b->n; k++) {
      fdi_alarm_info a;
      if (fdi_alarm_get(w->e, b->block, k, &a) != FDI_OK) continue;
      if (a.count > b->count[k]) { /* annunciated in this scan */
        w->raised++;
        if (w->first_block < 0) w->first_block = b->block, w->first_index = k, w->t_first = t;
        if (isfinite(w->onset) && t < w->onset - 1e-9) w->false_alarms++;
        if (isfinite(w->onset) && t >= w->onset - 1e-9 && w->detect_block < 0)
          w->detect_block = b->block, w->detect_index = k, w->t_detect = t;
      }
      if (fn && (a.state != b->state[k] || a.active != b->active[k] || a.count > b->count[k]))
        fn(user, b->block, k, &a, t);
      b->state[k] = (unsigned char)a.state;
      b->active[k] = (unsigned char)a.active;
      b->count[k] = a.count;
    }
  }
}

static const char *alarm_name(const fdi_alarm_watch *w, int block, int k) {
  fdi_alarm_info a;
  return fdi_alarm_get(w->e, block, k, &a) == FDI_OK ? a.name : "?";
}

void fdi_alarm_watch_report(const fdi_alarm_watch *w, FILE *out, const char *prefix) {
  if (!w || !w->n_boards) return;
  if (w->first_block < 0 && !isfinite(w->onset))
    fprintf(out, "%sno alarm was raised\n", prefix);
  else if (!isfinite(w->onset))
    fprintf(out, "%sfirst alarm '%s' (%s) at t = %.2f s\n", prefix,
            alarm_name(w, w->first_block, w->first_index),
            fdi_engine_block_name(w->e, w->first_block), w->t_first);
  if (isfinite(w->onset)) {
    if (w->detect_block >= 0) {
      double d = w->t_detect - w->onset;
      double samples = floor(d / w->base_tick + 0.5);
      fprintf(out,
              "%sfirst alarm after the onset at %.2f s: '%s' (%s) at t = %.2f s, %.2f s (%.0f "
              "sample%s) later\n",
              prefix, w->onset, alarm_name(w, w->detect_block, w->detect_index),
              fdi_engine_block_name(w->e, w->detect_block), w->t_detect, d, samples,
              samples == 1.0 ? "" : "s");
    } else {
      fprintf(out, "%sno alarm after the onset at %.2f s: the fault was missed\n", prefix,
              w->onset);
    }
    if (w->false_alarms)
      fprintf(out, "%s%ld false alarm%s before the onset, the first '%s' at t = %.2f s\n", prefix,
              w->false_alarms, w->false_alarms == 1 ? "" : "s",
              alarm_name(w, w->first_block, w->first_index), w->t_first);
    else
      fprintf(out, "%sno false alarm before the onset\n", prefix);
  }
  for (int i = 0; i < w->n_boards; i++) {
    fdi_alarm_metrics m;
    if (fdi_alarm_get_metrics(w->e, w->b[i].block, &m) != FDI_OK) continue;
    int shown = 0;
    for (int k = 0; k < w->b[i].n; k++) {
      fdi_alarm_info a;
      fdi_alarm_get(w->e, w->b[i].block, k, &a);
      shown += fdi_alarm_on_board(a.state);
    }
    fprintf(out,
            "%salarms of '%s': %.0f annunciated in %.0f s (%.2f per 10 min, peak %.0f in a 10-min "
            "period), %.0f of %.0f periods over the flood rate, %.0f flood%s, %.0f chattering, "
            "%d standing, %d on the board at the end\n",
            prefix, fdi_engine_block_name(w->e, w->b[i].block), m.annunciated, m.duration,
            m.per_10min, m.peak_10min, m.flood_periods, m.periods, m.floods,
            m.floods == 1.0 ? "" : "s", m.chattering, (int)m.standing, shown);
  }
}
