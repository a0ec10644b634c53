/*
 * mc.c - `fdi mc STUDY`: Monte-Carlo runs of a config over fault scenarios and seeds, on all
 * cores, one CSV row per run and a summary table per cell and decision method.
 *
 *   config = "three_tank_study.cfg";       # relative to the study file
 *   runs = 100;                            # per cell, seeds 1..runs
 *   ticks = 110;                           # samples per run
 *   onset = 6.8;                           # s: when faults start (before it, an event is false)
 *   methods = ( { name = "fuzzy"; fault = "isolate.FAULT"; }, ... );   # decision signals
 *   scenarios = (
 *     { name = "none"; },                  # fault-free: every event is a false alarm
 *     { name = "bias"; blocks = ["bias1", "bias2", "bias3"]; param = "bias";
 *       values = [-4.0, -8.0]; } );        # one cell per value and block; fault = block index
 *   symptoms = "symptoms.OUT";             # optional: recorded per run, a 0/1 column each
 *   (`fault = N;` in a scenario names the expected fault when it is not the block's index there:
 *   one scenario per fault case, each with its own block)
 *
 * Every rate comes with its 95 % Wilson score interval (the last column).
 * A method's decision signal is a signature block's FAULT output: its first nonzero value in a
 * run is the event. Before the onset (or in a fault-free cell) it is a false alarm; after it, a
 * detection, with a delay from the onset. The isolation is the first fault the output names
 * after the onset (a positive value: -1 ambiguous and -2 unknown patterns are not decisions, so
 * a ramp whose symptoms appear one after the other is isolated when its pattern is complete);
 * it is correct when it names the cell's fault, with its own delay. Missed: a fault cell with
 * no event at all.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <libconfig.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fdi/fdi.h"
#include "mc.h"

enum {
  MAX_METHODS = FDI_MC_MAX_METHODS,
  MAX_CELLS = FDI_MC_MAX_CELLS,
  MAX_WORKERS = 64,
  MAX_SYMPTOMS = 64
};

typedef struct {
  char scenario[64], block[64], param[64];
  double value;
  int fault; /* expected: 1-based block index, 0 none */
} cell;

typedef struct {
  char config[4096];
  int runs, n_methods, n_cells;
  uint64_t ticks;
  double onset;
  char method_name[MAX_METHODS][64], method_signal[MAX_METHODS][128];
  char symptom_signal[128]; /* optional: a vector port whose elements are recorded per run */
  int n_symptoms;
  cell cells[MAX_CELLS];
} study;

static int load_study(const char *path, study *s, char *err, size_t len) {
  config_t cfg;
  config_init(&cfg);
  int rc = -1;
  if (config_read_file(&cfg, path) != CONFIG_TRUE) {
    snprintf(err, len, "%s:%d: %s", path, config_error_line(&cfg), config_error_text(&cfg));
    goto out;
  }
  const char *c;
  if (!config_lookup_string(&cfg, "config", &c)) {
    snprintf(err, len, "%s: a study needs config = \"file.cfg\"", path);
    goto out;
  }
  const char *slash = strrchr(path, '/');
  if (c[0] != '/' && slash)
    snprintf(s->config, sizeof s->config, "%.*s/%s", (int)(slash - path), path, c);
  else
    snprintf(s->config, sizeof s->config, "%s", c);
  int runs = 100, ticks = 0;
  double onset = 0.0;
  config_lookup_int(&cfg, "runs", &runs);
  config_lookup_int(&cfg, "ticks", &ticks);
  config_lookup_float(&cfg, "onset", &onset);
  s->runs = runs, s->ticks = (uint64_t)(ticks > 0 ? ticks : 0), s->onset = onset;
  const config_setting_t *m = config_lookup(&cfg, "methods");
  for (int i = 0; m && i < config_setting_length(m) && i < MAX_METHODS; i++) {
    const config_setting_t *g = config_setting_get_elem(m, (unsigned)i);
    const char *name, *sig;
    if (!config_setting_lookup_string(g, "name", &name) ||
        !config_setting_lookup_string(g, "fault", &sig)) {
      snprintf(err, len, "%s:%d: a method needs name and fault", path,
               config_setting_source_line(g));
      goto out;
    }
    snprintf(s->method_name[i], 64, "%s", name);
    snprintf(s->method_signal[i], 128, "%s", sig);
    s->n_methods = i + 1;
  }
  const char *sym;
  if (config_lookup_string(&cfg, "symptoms", &sym))
    snprintf(s->symptom_signal, sizeof s->symptom_signal, "%s", sym);
  const config_setting_t *sc = config_lookup(&cfg, "scenarios");
  for (int i = 0; sc && i < config_setting_length(sc); i++) {
    const config_setting_t *g = config_setting_get_elem(sc, (unsigned)i);
    const char *name = "?", *param = NULL;
    config_setting_lookup_string(g, "name", &name);
    const config_setting_t *blocks = config_setting_get_member(g, "blocks");
    const config_setting_t *values = config_setting_get_member(g, "values");
    if (!blocks) {
      if (s->n_cells == MAX_CELLS) break;
      cell *k = &s->cells[s->n_cells++];
      *k = (cell){.fault = 0};
      snprintf(k->scenario, sizeof k->scenario, "%s", name);
      continue;
    }
    if (!values || !config_setting_lookup_string(g, "param", &param)) {
      snprintf(err, len, "%s:%d: scenario '%s' needs param and values", path,
               config_setting_source_line(g), name);
      goto out;
    }
    /* `fault = N` names the expected fault when the scenario's blocks are not numbered as the
     * isolation's faults (one scenario per fault case, each with its own block). */
    int fixed_fault = 0;
    config_setting_lookup_int(g, "fault", &fixed_fault);
    for (int v = 0; v < config_setting_length(values); v++)
      for (int b = 0; b < config_setting_length(blocks); b++) {
        if (s->n_cells == MAX_CELLS) break;
        cell *k = &s->cells[s->n_cells++];
        *k = (cell){.value = config_setting_get_float_elem(values, v),
                    .fault = fixed_fault > 0 ? fixed_fault : b + 1};
        snprintf(k->scenario, sizeof k->scenario, "%s", name);
        snprintf(k->block, sizeof k->block, "%s", config_setting_get_string_elem(blocks, b));
        snprintf(k->param, sizeof k->param, "%s", param);
      }
  }
  if (!s->n_methods || !s->n_cells) {
    snprintf(err, len, "%s: a study needs methods and scenarios", path);
    goto out;
  }
  rc = 0;
out:
  config_destroy(&cfg);
  return rc;
}

/* One run: for each method, the first event's time and value (0 when none). */
/* `o` carries the command line's overrides, applied to every run before the cell's own. */
static int run_one(const study *s, const fdi_mc_options *o, const cell *c, int seed,
                   double *t_event, int *v_event, double *t_iso, int *v_iso, int *symptom,
                   char *err, size_t len) {
  char set[256];
  const char *sets[65];
  int n = 0;
  for (int i = 0; i < o->n_overrides && n < 64; i++) sets[n++] = o->overrides[i];
  snprintf(set, sizeof set, "%s.%s=%.17g", c->block, c->param, c->value);
  if (c->fault) sets[n++] = set;
  fdi_load_options lo = {
      .use_seed = 1, .seed = (uint64_t)seed, .overrides = sets, .n_overrides = n};
  fdi_engine *e = fdi_engine_load(s->config, &lo, err, len);
  if (!e) return -1;
  fdi_ref refs[MAX_METHODS];
  for (int m = 0; m < s->n_methods; m++) {
    if (fdi_engine_find(e, s->method_signal[m], &refs[m]) != FDI_OK) {
      snprintf(err, len, "%.200s: method %.60s: %.200s", s->config, s->method_name[m],
               fdi_engine_error(e));
      fdi_engine_free(e);
      return -1;
    }
    t_event[m] = -1.0, v_event[m] = 0, t_iso[m] = -1.0, v_iso[m] = 0;
  }
  /* the symptoms: each element of the port, active (> 0.5, not BAD) at some scan after the
   * onset (at any scan in a fault-free cell) */
  fdi_ref srefs[MAX_SYMPTOMS];
  for (int i = 0; i < s->n_symptoms; i++) {
    char name[160];
    snprintf(name, sizeof name, "%s[%d]", s->symptom_signal, i);
    if (fdi_engine_find(e, name, &srefs[i]) != FDI_OK) {
      snprintf(err, len, "%.200s: symptoms: %.200s", s->config, fdi_engine_error(e));
      fdi_engine_free(e);
      return -1;
    }
    symptom[i] = 0;
  }
  uint64_t ticks = s->ticks ? s->ticks : fdi_engine_sim_ticks(e);
  for (uint64_t k = 0; k < ticks; k++) {
    double t = fdi_engine_time(e);
    if (fdi_engine_tick(e) != FDI_OK) {
      snprintf(err, len, "%s", fdi_engine_error(e));
      fdi_engine_free(e);
      return -1;
    }
    for (int m = 0; m < s->n_methods; m++) {
      if (v_event[m] && t_iso[m] >= 0.0) continue;
      fdi_signal f = fdi_engine_read(e, refs[m]);
      if (f.q == FDI_BAD || f.v == 0.0) continue;
      if (!v_event[m]) t_event[m] = t, v_event[m] = (int)f.v;
      /* isolation: the first fault named (FAULT > 0; -1 ambiguous and -2 unknown are not
       * decisions) after the onset; right or wrong is judged by the caller */
      if (t_iso[m] < 0.0 && f.v > 0.0 && t >= s->onset - 1e-9) t_iso[m] = t, v_iso[m] = (int)f.v;
    }
    if (c->fault == 0 || t >= s->onset - 1e-9)
      for (int i = 0; i < s->n_symptoms; i++) {
        fdi_signal v = fdi_engine_read(e, srefs[i]);
        if (v.q != FDI_BAD && v.v > 0.5) symptom[i] = 1;
      }
  }
  fdi_engine_free(e);
  return 0;
}

/* The 95 % Wilson score interval of k successes in n trials, in per cent. */
static void wilson(long k, long n, double *lo, double *hi) {
  const double z = 1.959963984540054;
  if (n <= 0) {
    *lo = 0.0, *hi = 100.0;
    return;
  }
  double p = (double)k / n, z2 = z * z / n, c = (p + z2 / 2) / (1 + z2);
  double h = z * sqrt(p * (1 - p) / n + z2 / (4.0 * n)) / (1 + z2);
  *lo = 100.0 * fmax(0.0, c - h), *hi = 100.0 * fmin(1.0, c + h);
}

static int cmp_rows(const void *a, const void *b) {
  long x = atol(*(char *const *)a), y = atol(*(char *const *)b);
  return (x > y) - (x < y);
}

int fdi_mc_main(const fdi_mc_options *o) {
  static study s;
  char err[FDI_ERR_LEN];
  memset(&s, 0, sizeof s);
  if (load_study(o->study, &s, err, sizeof err)) {
    fprintf(stderr, "%s\n", err);
    return 3;
  }
  if (o->runs > 0) s.runs = o->runs;
  if (s.symptom_signal[0]) { /* the symptom port's width, from the config once */
    fdi_engine *e = fdi_engine_load(s.config, NULL, err, sizeof err);
    fdi_ref r;
    if (!e) {
      fprintf(stderr, "%s\n", err);
      return 3;
    }
    if (fdi_engine_find(e, s.symptom_signal, &r) != FDI_OK) {
      fprintf(stderr, "%s: symptoms: %s\n", o->study, fdi_engine_error(e));
      fdi_engine_free(e);
      return 3;
    }
    s.n_symptoms = fdi_engine_port_width(e, r);
    fdi_engine_free(e);
    if (s.n_symptoms > MAX_SYMPTOMS) {
      fprintf(stderr, "%s: symptoms: %d elements, at most %d\n", o->study, s.n_symptoms,
              MAX_SYMPTOMS);
      return 3;
    }
  }
  int workers = o->workers > 0 ? o->workers : (int)sysconf(_SC_NPROCESSORS_ONLN);
  if (workers < 1) workers = 1;
  if (workers > MAX_WORKERS) workers = MAX_WORKERS;
  long jobs = (long)s.n_cells * s.runs;
  /* Check the config once in this process, for a clear error before forking. */
  {
    double t[MAX_METHODS], ti[MAX_METHODS];
    int v[MAX_METHODS], vi[MAX_METHODS], sy[MAX_SYMPTOMS];
    if (run_one(&s, o, &s.cells[0], 1, t, v, ti, vi, sy, err, sizeof err)) {
      fprintf(stderr, "%s\n", err);
      return 3;
    }
  }
  int progress[2];
  if (pipe(progress)) return 1;
  char tmpl[MAX_WORKERS][64];
  pid_t pids[MAX_WORKERS];
  for (int w = 0; w < workers; w++) {
    snprintf(tmpl[w], sizeof tmpl[w], "/tmp/fdi_mc_%d_%d.csv", (int)getpid(), w);
    pids[w] = fork();
    if (pids[w] == 0) {
      close(progress[0]);
      FILE *f = fopen(tmpl[w], "w");
      if (!f) _exit(1);
      for (long j = w; j < jobs; j += workers) {
        const cell *c = &s.cells[j / s.runs];
        int seed = (int)(j % s.runs) + 1, v[MAX_METHODS], vi[MAX_METHODS], sy[MAX_SYMPTOMS];
        double t[MAX_METHODS], ti[MAX_METHODS];
        if (run_one(&s, o, c, seed, t, v, ti, vi, sy, err, sizeof err)) {
          fprintf(stderr, "%s\n", err);
          _exit(1);
        }
        for (int m = 0; m < s.n_methods; m++) {
          int fa = v[m] && (c->fault == 0 || t[m] < s.onset - 1e-9);
          int det = v[m] && !fa, iso = det && vi[m] == c->fault;
          fprintf(f, "%ld,%s,%s,%.6g,%d,%d,%s,%d,%d,%d,%.6g,%.6g,%.6g", j, c->scenario,
                  c->block[0] ? c->block : "-", c->fault ? c->value : 0.0, c->fault, seed,
                  s.method_name[m], det, iso, fa, v[m] ? t[m] : -1.0, det ? t[m] - s.onset : -1.0,
                  iso ? ti[m] - s.onset : -1.0);
          for (int i = 0; i < s.n_symptoms; i++) fprintf(f, ",%d", sy[i]);
          fputc('\n', f);
        }
        if (write(progress[1], "x", 1) != 1) _exit(1);
      }
      fclose(f);
      _exit(0);
    }
  }
  close(progress[1]);
  long done = 0;
  int last_pct = -1, tty = isatty(2);
  char buf[256];
  ssize_t n;
  while ((n = read(progress[0], buf, sizeof buf)) > 0) {
    done += n;
    int pct = (int)(100 * done / jobs);
    if (tty) {
      int bar = pct / 4;
      fprintf(stderr, "\r[%.*s%*s] %3d %% (%ld of %ld runs, %d workers)", bar,
              "#########################", 25 - bar, "", pct, done, jobs, workers);
    } else if (pct / 10 != last_pct / 10) {
      fprintf(stderr, "fdi mc: %d %% (%ld of %ld runs)\n", pct, done, jobs);
    }
    last_pct = pct;
  }
  if (tty) fputc('\n', stderr);
  close(progress[0]);
  int failed = 0;
  for (int w = 0; w < workers; w++) {
    int st;
    waitpid(pids[w], &st, 0);
    failed |= !WIFEXITED(st) || WEXITSTATUS(st) != 0;
  }
  /* Merge the rows in job order, then summarise per cell and method. */
  char **rows = calloc((size_t)(jobs * s.n_methods + 1), sizeof *rows);
  long nrows = 0;
  for (int w = 0; w < workers && rows; w++) {
    FILE *f = fopen(tmpl[w], "r");
    char line[1024];
    while (f && fgets(line, sizeof line, f) && nrows < jobs * s.n_methods)
      rows[nrows++] = strdup(line);
    if (f) fclose(f);
    remove(tmpl[w]);
  }
  if (failed || !rows || nrows != jobs * s.n_methods) {
    fprintf(stderr, "fdi mc: a worker failed (%ld of %ld rows)\n", nrows, jobs * (long)s.n_methods);
    return 1;
  }
  qsort(rows, (size_t)nrows, sizeof *rows, cmp_rows);
  FILE *out = o->output ? fopen(o->output, "w") : NULL;
  if (o->output && !out) {
    fprintf(stderr, "fdi mc: %s: %s\n", o->output, strerror(errno));
    return 1;
  }
  if (out) {
    fprintf(
        out,
        "job,scenario,block,value,fault,seed,method,detected,isolated,false_alarm,t_event,delay,"
        "isolation_delay");
    for (int i = 0; i < s.n_symptoms; i++) fprintf(out, ",symptom_%d", i + 1);
    fputc('\n', out);
    for (long i = 0; i < nrows; i++) fputs(rows[i], out);
    fclose(out);
  }
  /* per cell and method: detected, isolated, false alarms, and the delays' sums */
  static long tdet[MAX_CELLS][MAX_METHODS], tiso[MAX_CELLS][MAX_METHODS],
      tfa[MAX_CELLS][MAX_METHODS];
  static double tdel[MAX_CELLS][MAX_METHODS], tidel[MAX_CELLS][MAX_METHODS];
  static long tniso[MAX_CELLS][MAX_METHODS];
  fdi_mc_summary *sum = o->summary;
  if (sum) {
    sum->n_cells = s.n_cells, sum->n_methods = s.n_methods, sum->runs = s.runs;
    for (int m = 0; m < s.n_methods; m++)
      snprintf(sum->method[m], sizeof sum->method[m], "%s", s.method_name[m]);
  } else {
    printf("| scenario | block | value | method | detected %% | isolated %% | false alarms %% | "
           "missed %% | mean delay (s) | mean isolation delay (s) | 95 %% Wilson: detected; "
           "isolated; false alarms |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  }
  for (int c = 0; c < s.n_cells; c++)
    for (int m = 0; m < s.n_methods; m++) {
      long det = 0, iso = 0, fa = 0, niso = 0;
      double delay = 0.0, idelay = 0.0;
      for (long i = 0; i < nrows; i++) {
        long job = atol(rows[i]);
        if (job / s.runs != c) continue;
        char method[64];
        int d, is, f;
        double te, dl, il = -1.0;
        /* fields after the job:
         * scenario,block,value,fault,seed,method,detected,isolated,false_alarm,t,delay */
        const char *p = rows[i];
        for (int skip = 0; skip < 6; skip++) p = strchr(p, ',') + 1;
        if (sscanf(p, "%63[^,],%d,%d,%d,%lf,%lf,%lf", method, &d, &is, &f, &te, &dl, &il) != 7)
          continue;
        if (strcmp(method, s.method_name[m])) continue;
        det += d, iso += is, fa += f;
        if (d) delay += dl;
        if (il >= 0.0) idelay += il, niso++;
      }
      tdet[c][m] = det, tiso[c][m] = iso, tfa[c][m] = fa, tdel[c][m] = delay;
      tidel[c][m] = idelay, tniso[c][m] = niso;
      if (sum) {
        sum->fault[c] = s.cells[c].fault;
        sum->detected[c][m] = det, sum->isolated[c][m] = iso, sum->false_alarms[c][m] = fa;
        continue;
      }
      const cell *k = &s.cells[c];
      char val[32] = "-", dl[32] = "-", il[32] = "-", miss[32] = "-";
      if (k->fault) snprintf(val, sizeof val, "%g", k->value);
      if (k->fault) snprintf(miss, sizeof miss, "%.1f", 100.0 * (s.runs - det - fa) / s.runs);
      if (det) snprintf(dl, sizeof dl, "%.2f", delay / det);
      if (niso) snprintf(il, sizeof il, "%.2f", idelay / niso);
      double ci[3][2];
      wilson(det, s.runs, &ci[0][0], &ci[0][1]);
      wilson(iso, s.runs, &ci[1][0], &ci[1][1]);
      wilson(fa, s.runs, &ci[2][0], &ci[2][1]);
      printf("| %s | %s | %s | %s | %.1f | %.1f | %.1f | %s | %s | %s | %.1f-%.1f; %.1f-%.1f; "
             "%.1f-%.1f |\n",
             k->scenario, k->block[0] ? k->block : "-", val, s.method_name[m], 100.0 * det / s.runs,
             100.0 * iso / s.runs, 100.0 * fa / s.runs, miss, dl, il, ci[0][0], ci[0][1], ci[1][0],
             ci[1][1], ci[2][0], ci[2][1]);
    }
  if (o->table8 && !sum) {
    /* Seed 002's table 8: r_fa from the fault-free cell (when the study has one, else the
     * cell's own alarms before the onset), r_mf, r_td, r_ti per fault cell, delays in s */
    printf("\n| scenario | block | value | method | r_fa | r_mf | r_td | r_ti | tau_md (s) | "
           "tau_mi (s) |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for (int c = 0; c < s.n_cells; c++) {
      const cell *k = &s.cells[c];
      if (!k->fault) continue;
      for (int m = 0; m < s.n_methods; m++) {
        double rfa = (double)tfa[c][m] / s.runs;
        for (int z = 0; z < s.n_cells; z++)
          if (!s.cells[z].fault) rfa = (double)tfa[z][m] / s.runs;
        char md[32] = "-", mi[32] = "-";
        if (tdet[c][m]) snprintf(md, sizeof md, "%.2f", tdel[c][m] / tdet[c][m]);
        if (tniso[c][m]) snprintf(mi, sizeof mi, "%.2f", tidel[c][m] / tniso[c][m]);
        printf("| %s | %s | %g | %s | %.3f | %.3f | %.3f | %.3f | %s | %s |\n", k->scenario,
               k->block, k->value, s.method_name[m], rfa,
               (double)(s.runs - tdet[c][m] - tfa[c][m]) / s.runs, (double)tdet[c][m] / s.runs,
               (double)tiso[c][m] / s.runs, md, mi);
      }
    }
  }
  for (long i = 0; i < nrows; i++) free(rows[i]);
  free(rows);
  return 0;
}
