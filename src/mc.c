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
 *   alarms = "board";                      # optional: an alarm block's load per run (EEMUA 191)
 *   set = ["est.eta_max=10"];              # optional: parameters set in every run (as --set)
 *   window = 0.68;                         # optional, s: only events up to onset + window
 *                                          # count as detections (a later one is a miss)
 *   grid = ( ["stat.delta=4"], ["cusum.cusum_k=1", "cusum.arl0=1e5"] );
 *                                          # optional: the study once per entry (a sweep)
 *   (`fault = N;` in a scenario names the expected fault when it is not the block's index there:
 *   one scenario per fault case, each with its own block)
 *
 * Every rate comes with its 95 % Wilson score interval (the last column).
 * A method's decision signal is a signature block's FAULT output: its first nonzero value in a
 * run is the event. Before the onset (or in a fault-free cell) it is a false alarm; after it, a
 * detection, with a delay from the onset. The isolation is the first fault the output names
 * after the onset (a positive value: -1 ambiguous and -2 unknown patterns are not decisions, so
 * a ramp whose symptoms appear one after the other is isolated when its pattern is complete);
 * it is correct when it names the cell's fault, with its own delay (the CSV's `named`: the first
 * fault named after the onset, 0 none). Missed: a fault run not detected, with no event at all
 * or only one before the onset. --table8 adds seed 002's table 8 (print_tables).
 *
 * A study with `@include "other.study"` takes the other's keys (paths relative to the study's
 * folder) and adds its own: a variant of a study in three lines.
 *
 * Sharding: --shard I/N runs the jobs j (cell x seed, numbered as in the CSV) with j mod N =
 * I - 1 and writes their rows; --merge reads the shards' CSVs, checks that every job is there
 * once and belongs to this study, and prints the summary one whole run prints.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <libconfig.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fdi/fdi.h"
#include "fdi/sim.h"
#include "mc.h"

enum {
  MAX_METHODS = FDI_MC_MAX_METHODS,
  MAX_CELLS = FDI_MC_MAX_CELLS,
  MAX_WORKERS = 64,
  MAX_SYMPTOMS = 64,
  MAX_SETS = 32, /* settings per grid entry, or in `set` */
  MAX_GRID = 64  /* grid entries */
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
  char alarm_block[64]; /* optional: an alarm block whose load is recorded per run */
  int has_window;
  double window; /* s after the onset in which an event is a detection */
  char sets[MAX_SETS][160];
  int n_sets;
  char grid[MAX_GRID][MAX_SETS][160];
  int grid_n[MAX_GRID], n_grid;
  cell cells[MAX_CELLS];
} study;

/* Reads a list of "B.P=V" strings into out; -1 with err when malformed. */
static int read_sets(const config_setting_t *g, char (*out)[160], int *n, const char *path,
                     char *err, size_t len) {
  *n = 0;
  if (!config_setting_is_array(g) && !config_setting_is_list(g)) {
    snprintf(err, len, "%s:%d: '%s' wants a list of \"BLOCK.PARAM=VALUE\" strings", path,
             config_setting_source_line(g),
             config_setting_name(g) ? config_setting_name(g) : "grid");
    return -1;
  }
  for (int i = 0; i < config_setting_length(g); i++) {
    const char *v = config_setting_get_string_elem(g, (unsigned)i);
    if (!v || !strchr(v, '=') || !strchr(v, '.')) {
      snprintf(err, len, "%s:%d: setting %d is not \"BLOCK.PARAM=VALUE\"", path,
               config_setting_source_line(g), i + 1);
      return -1;
    }
    if (*n == MAX_SETS) {
      snprintf(err, len, "%s:%d: at most %d settings", path, config_setting_source_line(g),
               MAX_SETS);
      return -1;
    }
    snprintf(out[(*n)++], 160, "%s", v);
  }
  return 0;
}

static int load_study(const char *path, study *s, char *err, size_t len) {
  config_t cfg;
  config_init(&cfg);
  int rc = -1;
  char dir[4096] = ".";
  const char *last = strrchr(path, '/');
  if (last) snprintf(dir, sizeof dir, "%.*s", (int)(last - path), path);
  config_set_include_dir(&cfg, dir);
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
  s->has_window = config_lookup_float(&cfg, "window", &s->window) == CONFIG_TRUE;
  if (s->has_window && s->window < 0.0) {
    snprintf(err, len, "%s: window must be >= 0 s (got %g)", path, s->window);
    goto out;
  }
  const config_setting_t *st = config_lookup(&cfg, "set");
  if (st && read_sets(st, s->sets, &s->n_sets, path, err, len)) goto out;
  const config_setting_t *gr = config_lookup(&cfg, "grid");
  for (int i = 0; gr && i < config_setting_length(gr); i++) {
    if (i == MAX_GRID) {
      snprintf(err, len, "%s: at most %d grid entries", path, MAX_GRID);
      goto out;
    }
    if (read_sets(config_setting_get_elem(gr, (unsigned)i), s->grid[i], &s->grid_n[i], path, err,
                  len))
      goto out;
    s->n_grid = i + 1;
  }
  const char *sym;
  if (config_lookup_string(&cfg, "symptoms", &sym))
    snprintf(s->symptom_signal, sizeof s->symptom_signal, "%s", sym);
  if (config_lookup_string(&cfg, "alarms", &sym))
    snprintf(s->alarm_block, sizeof s->alarm_block, "%s", sym);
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

/* The runs of a cell differ in their seed only: the engine of a process's last run is kept and
 * reused for the next run of the same cell, drawn again with that run's seed (fdi_engine_reseed:
 * the same run as a fresh load's, without the load's cost). The key is what the load reads: the
 * config's path and every assignment, in order. */
static fdi_engine *kept;
static char kept_key[8192];

static void drop_kept_engine(void) {
  fdi_engine_free(kept);
  kept = NULL;
}

/* One run: for each method, the first event's time and value (0 when none). */
/* `o` carries the command line's overrides, applied to every run before the cell's own. */
/* The order: the study's `set`, the command line's, the grid entry's (`extra`), the cell's. */
/* `check`: the load, the lookups and the first scan only (the parent's check before forking). */
static int run_one(const study *s, const fdi_mc_options *o, int grid, const cell *c, int seed,
                   int check, double *t_event, int *v_event, double *t_iso, int *v_iso,
                   int *symptom, fdi_alarm_metrics *alarms, char *err, size_t len) {
  char set[256];
  const char *sets[2 * MAX_SETS + FDI_MC_MAX_OVERRIDES + 1];
  int n = 0;
  for (int i = 0; i < s->n_sets; i++) sets[n++] = s->sets[i];
  for (int i = 0; i < o->n_overrides; i++) sets[n++] = o->overrides[i];
  for (int i = 0; grid >= 0 && i < s->grid_n[grid]; i++) sets[n++] = s->grid[grid][i];
  snprintf(set, sizeof set, "%s.%s=%.17g", c->block, c->param, c->value);
  if (c->fault) sets[n++] = set;
  /* One registry for every run of this process: building one registers every type (a tenth of a
   * short run's cost); the loader knows a plugin it has opened already. */
  static fdi_registry *registry;
  if (!registry) {
    registry = fdi_registry_new();
    if (registry && fdi_sim_add_types(registry) != FDI_OK)
      fdi_registry_free(registry), registry = NULL;
  }
  fdi_load_options lo = {.registry = registry,
                         .use_seed = 1,
                         .seed = (uint64_t)seed,
                         .overrides = sets,
                         .n_overrides = n};
  char key[sizeof kept_key];
  size_t used = (size_t)snprintf(key, sizeof key, "%s", s->config);
  for (int i = 0; i < n && used < sizeof key; i++)
    used += (size_t)snprintf(key + used, sizeof key - used, "\n%s", sets[i]);
  int keyed = used < sizeof key;
  fdi_engine *e = NULL;
  if (kept && keyed && strcmp(key, kept_key) == 0 &&
      fdi_engine_reseed(kept, (uint64_t)seed) == FDI_OK)
    e = kept, kept = NULL; /* taken: kept again only after a run that went well */
  drop_kept_engine();      /* another cell's, or one that could not be drawn again */
  if (!e && !(e = fdi_engine_load(s->config, &lo, err, len))) return -1;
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
  int board = s->alarm_block[0] ? fdi_engine_find_block(e, s->alarm_block) : -1;
  if (s->alarm_block[0] && fdi_alarm_count(e, board) < 0) {
    snprintf(err, len, "%.200s: alarms: '%.60s' is not an alarm block of the config", s->config,
             s->alarm_block);
    fdi_engine_free(e);
    return -1;
  }
  uint64_t ticks = check ? 1 : s->ticks ? s->ticks : fdi_engine_sim_ticks(e);
  for (uint64_t k = 0; k < ticks; k++) {
    double t = fdi_engine_time(e);
    /* an evaluation window ends the observation, in fault-free cells too (the same span) */
    if (s->has_window && t > s->onset + s->window + 1e-9) break;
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
  *alarms = (fdi_alarm_metrics){0};
  if (board >= 0) fdi_alarm_get_metrics(e, board, alarms);
  if (keyed) {
    kept = e;
    memcpy(kept_key, key, used + 1);
  } else {
    fdi_engine_free(e);
  }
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

/* One CSV row of a run and method, kept with its place for the job order. */
typedef struct {
  long job;
  int method;
  char *text; /* the row, newline included */
} mc_row;

static int cmp_rows(const void *a, const void *b) {
  const mc_row *x = a, *y = b;
  if (x->job != y->job) return (x->job > y->job) - (x->job < y->job);
  return (x->method > y->method) - (x->method < y->method);
}

static void free_rows(mc_row *rows, long n) {
  for (long i = 0; rows && i < n; i++) free(rows[i].text);
  free(rows);
}

/* The columns every row has, before the symptoms and the alarm load (csv_header). */
enum { RUN_COLUMNS = 14 };

static void csv_header(const study *s, FILE *f) {
  fprintf(f, "job,scenario,block,value,fault,seed,method,detected,isolated,false_alarm,t_event,"
             "delay,isolation_delay,named");
  for (int i = 0; i < s->n_symptoms; i++) fprintf(f, ",symptom_%d", i + 1);
  if (s->alarm_block[0])
    fprintf(f, ",alarms_annunciated,alarms_duration,alarms_floods,alarms_chattering,"
               "alarms_standing_max");
  fputc('\n', f);
}

static int in_shard(const fdi_mc_options *o, long job) {
  return o->shard_n <= 0 || job % o->shard_n == o->shard_i - 1;
}

/* A worker that cannot go on says so on the progress pipe ('!'), so that the parent stops the
 * others at once, and exits. */
static void worker_failed(int progress) {
  ssize_t said = write(progress, "!", 1);
  (void)said;
  _exit(1);
}

/* Runs the study's jobs (this shard's, with grid entry `grid`, -1 none) on all workers; the
 * rows in job and method order. NULL on failure (the message printed). */
static mc_row *run_jobs(const study *s, const fdi_mc_options *o, int grid, long *n_rows) {
  char err[FDI_ERR_LEN];
  int workers = o->workers > 0 ? o->workers : (int)sysconf(_SC_NPROCESSORS_ONLN);
  if (workers < 1) workers = 1;
  if (workers > MAX_WORKERS) workers = MAX_WORKERS;
  long jobs = (long)s->n_cells * s->runs, mine = 0;
  for (long j = 0; j < jobs; j++) mine += in_shard(o, j);
  /* Check the config once in this process, for a clear error before forking. */
  {
    double t[MAX_METHODS], ti[MAX_METHODS];
    int v[MAX_METHODS], vi[MAX_METHODS], sy[MAX_SYMPTOMS];
    fdi_alarm_metrics al;
    if (run_one(s, o, grid, &s->cells[0], 1, 1, t, v, ti, vi, sy, &al, err, sizeof err)) {
      fprintf(stderr, "%s\n", err);
      return NULL;
    }
    drop_kept_engine(); /* the workers load their own */
  }
  int progress[2];
  if (pipe(progress)) return NULL;
  char tmpl[MAX_WORKERS][64];
  pid_t pids[MAX_WORKERS];
  fflush(stdout);
  for (int w = 0; w < workers; w++) {
    snprintf(tmpl[w], sizeof tmpl[w], "/tmp/fdi_mc_%d_%d.csv", (int)getpid(), w);
    pids[w] = fork();
    if (pids[w] == 0) {
      close(progress[0]);
      FILE *f = fopen(tmpl[w], "w");
      if (!f) worker_failed(progress[1]);
      long k = 0; /* this shard's jobs, dealt round-robin to the workers */
      for (long j = 0; j < jobs; j++) {
        if (!in_shard(o, j) || k++ % workers != w) continue;
        const cell *c = &s->cells[j / s->runs];
        int seed = (int)(j % s->runs) + 1, v[MAX_METHODS], vi[MAX_METHODS], sy[MAX_SYMPTOMS];
        double t[MAX_METHODS], ti[MAX_METHODS];
        fdi_alarm_metrics al;
        if (run_one(s, o, grid, c, seed, 0, t, v, ti, vi, sy, &al, err, sizeof err)) {
          /* which run: the parent's check scanned once only, a later failure is found here */
          char cell_of[256] = "";
          if (c->fault)
            snprintf(cell_of, sizeof cell_of, " (%s.%s = %.6g)", c->block, c->param, c->value);
          fprintf(stderr, "fdi mc: scenario '%s'%s, seed %d: %s\n", c->scenario, cell_of, seed,
                  err);
          worker_failed(progress[1]);
        }
        for (int m = 0; m < s->n_methods; m++) {
          int fa = v[m] && (c->fault == 0 || t[m] < s->onset - 1e-9);
          int det = v[m] && !fa, iso = det && vi[m] == c->fault;
          fprintf(f, "%ld,%s,%s,%.6g,%d,%d,%s,%d,%d,%d,%.6g,%.6g,%.6g,%d", j, c->scenario,
                  c->block[0] ? c->block : "-", c->fault ? c->value : 0.0, c->fault, seed,
                  s->method_name[m], det, iso, fa, v[m] ? t[m] : -1.0, det ? t[m] - s->onset : -1.0,
                  iso ? ti[m] - s->onset : -1.0, ti[m] >= 0.0 ? vi[m] : 0);
          for (int i = 0; i < s->n_symptoms; i++) fprintf(f, ",%d", sy[i]);
          if (s->alarm_block[0])
            fprintf(f, ",%.0f,%.6g,%.0f,%.0f,%.0f", al.annunciated, al.duration, al.floods,
                    al.chattering, al.standing_max);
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
  int stopped = 0;
  while (!stopped && (n = read(progress[0], buf, sizeof buf)) > 0) {
    for (ssize_t i = 0; i < n; i++) stopped |= buf[i] == '!';
    if (stopped) { /* a run failed: the study has no summary, so the other workers stop now */
      for (int w = 0; w < workers; w++)
        if (pids[w] > 0) kill(pids[w], SIGTERM);
      break;
    }
    done += n;
    int pct = (int)(100 * done / (mine ? mine : 1));
    if (tty) {
      int bar = pct / 4;
      fprintf(stderr, "\r[%.*s%*s] %3d %% (%ld of %ld runs, %d workers)", bar,
              "#########################", 25 - bar, "", pct, done, mine, workers);
    } else if (pct / 10 != last_pct / 10) {
      fprintf(stderr, "fdi mc: %d %% (%ld of %ld runs)\n", pct, done, mine);
    }
    last_pct = pct;
  }
  if (tty) fputc('\n', stderr);
  close(progress[0]);
  int failed = 0;
  for (int w = 0; w < workers; w++) {
    int st;
    if (pids[w] <= 0 || waitpid(pids[w], &st, 0) != pids[w]) { /* a worker that never started */
      failed = 1;
      continue;
    }
    failed |= !WIFEXITED(st) || WEXITSTATUS(st) != 0;
  }
  long want = mine * s->n_methods, nrows = 0;
  mc_row *rows = calloc((size_t)want + 1, sizeof *rows);
  for (int w = 0; w < workers && rows; w++) {
    FILE *f = fopen(tmpl[w], "r");
    char line[1024];
    while (f && fgets(line, sizeof line, f) && nrows < want) {
      rows[nrows] =
          (mc_row){.job = atol(line), .method = (int)(nrows % s->n_methods), .text = strdup(line)};
      nrows++;
    }
    if (f) fclose(f);
    remove(tmpl[w]);
  }
  if (failed || !rows || nrows != want) {
    fprintf(stderr, "fdi mc: a worker failed (%ld of %ld rows)\n", nrows, want);
    free_rows(rows, nrows);
    return NULL;
  }
  qsort(rows, (size_t)nrows, sizeof *rows, cmp_rows);
  *n_rows = nrows;
  return rows;
}

/* Reads the shards' CSVs: every job of the study once, with every method, each row naming the
 * cell and seed the study gives that job. NULL on failure (the message names file and line). */
static mc_row *read_shards(const study *s, const fdi_mc_options *o, long *n_rows) {
  long jobs = (long)s->n_cells * s->runs, want = jobs * s->n_methods, nrows = 0;
  mc_row *rows = calloc((size_t)want + 1, sizeof *rows);
  char *seen = calloc((size_t)want + 1, 1);
  char header[4096];
  FILE *mem = fmemopen(header, sizeof header, "w");
  if (!rows || !seen || !mem) goto fail;
  csv_header(s, mem);
  fclose(mem);
  for (int i = 0; i < o->n_inputs; i++) {
    const char *path = o->inputs[i];
    FILE *f = fopen(path, "r");
    if (!f) {
      fprintf(stderr, "fdi mc: %s: %s\n", path, strerror(errno));
      goto fail;
    }
    char line[1024];
    int lineno = 0;
    while (fgets(line, sizeof line, f)) {
      lineno++;
      if (lineno == 1) {
        if (strcmp(line, header)) {
          fprintf(stderr, "fdi mc: %s:1: not a CSV of fdi mc -o for %s (the header differs)\n",
                  path, o->study);
          fclose(f);
          goto fail;
        }
        continue;
      }
      char scen[64], block[64], method[64];
      long job;
      int fault, seed, m;
      if (sscanf(line, "%ld,%63[^,],%63[^,],%*[^,],%d,%d,%63[^,],", &job, scen, block, &fault,
                 &seed, method) != 6 ||
          job < 0 || job >= jobs) {
        fprintf(stderr, "fdi mc: %s:%d: not a run of %s (%ld jobs)\n", path, lineno, o->study,
                jobs);
        fclose(f);
        goto fail;
      }
      const cell *c = &s->cells[job / s->runs];
      for (m = 0; m < s->n_methods && strcmp(method, s->method_name[m]); m++) {
      }
      if (m == s->n_methods || strcmp(scen, c->scenario) ||
          strcmp(block, c->block[0] ? c->block : "-") || seed != (int)(job % s->runs) + 1) {
        fprintf(stderr,
                "fdi mc: %s:%d: job %ld is %s %s seed %ld in %s; the row says %s %s seed %d "
                "method %s (the shards ran with the same -n?)\n",
                path, lineno, job, c->scenario, c->block[0] ? c->block : "-", job % s->runs + 1,
                o->study, scen, block, seed, method);
        fclose(f);
        goto fail;
      }
      if (seen[job * s->n_methods + m]++) {
        fprintf(stderr, "fdi mc: %s:%d: job %ld method %s is in the shards twice\n", path, lineno,
                job, method);
        fclose(f);
        goto fail;
      }
      rows[nrows++] = (mc_row){.job = job, .method = m, .text = strdup(line)};
    }
    fclose(f);
  }
  for (long j = 0; j < want; j++)
    if (!seen[j]) {
      fprintf(stderr, "fdi mc: job %ld (%s seed %ld, method %s) is in none of the %d shards\n",
              j / s->n_methods, s->cells[j / s->n_methods / s->runs].scenario,
              j / s->n_methods % s->runs + 1, s->method_name[j % s->n_methods], o->n_inputs);
      goto fail;
    }
  free(seen);
  qsort(rows, (size_t)nrows, sizeof *rows, cmp_rows);
  *n_rows = nrows;
  return rows;
fail:
  free(seen);
  free_rows(rows, nrows);
  return NULL;
}

/* Per cell and method: detected, isolated, false alarms, and the delays' sums; for table 8 the
 * detections that named another fault than the cell's, and their delays' sum. */
typedef struct {
  long det, iso, fa, niso, other;
  double delay, idelay, other_delay;
} mc_count;

static void count_rows(const study *s, const mc_row *rows, long nrows, mc_count (*k)[MAX_METHODS]) {
  memset(k, 0, sizeof(mc_count) * MAX_CELLS * MAX_METHODS);
  for (long i = 0; i < nrows; i++) {
    int d, is, f, named;
    double te, dl, il = -1.0;
    /* after job,scenario,block,value,fault,seed,method: detected,isolated,false_alarm,t,delay,
     * isolation_delay,named */
    const char *p = rows[i].text;
    for (int skip = 0; skip < 7; skip++) p = strchr(p, ',') + 1;
    if (sscanf(p, "%d,%d,%d,%lf,%lf,%lf,%d", &d, &is, &f, &te, &dl, &il, &named) != 7) continue;
    int cell_index = (int)(rows[i].job / s->runs);
    mc_count *c = &k[cell_index][rows[i].method];
    c->det += d, c->iso += is, c->fa += f;
    int other = d && named > 0 && named != s->cells[cell_index].fault;
    c->other += other;
    if (d) c->delay += dl;
    if (other) c->other_delay += dl;
    if (il >= 0.0) c->idelay += il, c->niso++;
  }
}

/* Per cell: the alarm block's load summed over the runs (from method 0's rows: one a run). */
typedef struct {
  long runs, flood_runs, chatter_runs;
  double annunciated, duration, standing_max;
} mc_alarm_count;

static void count_alarms(const study *s, const mc_row *rows, long nrows, mc_alarm_count *a) {
  memset(a, 0, sizeof(mc_alarm_count) * MAX_CELLS);
  for (long i = 0; i < nrows; i++) {
    if (rows[i].method != 0) continue;
    const char *p = rows[i].text; /* after the run's columns and the symptoms */
    for (int skip = 0; p && skip < RUN_COLUMNS + s->n_symptoms; skip++)
      p = strchr(p, ','), p = p ? p + 1 : NULL;
    double n, d, fl, ch, st;
    if (!p || sscanf(p, "%lf,%lf,%lf,%lf,%lf", &n, &d, &fl, &ch, &st) != 5) continue;
    mc_alarm_count *c = &a[rows[i].job / s->runs];
    c->runs++, c->annunciated += n, c->duration += d, c->standing_max += st;
    c->flood_runs += fl > 0.0, c->chatter_runs += ch > 0.0;
  }
}

/* The alarm load per cell: what an operator would see from the board over these runs. */
static void print_alarm_table(const study *s, const mc_alarm_count *a) {
  printf("\n| scenario | block | value | alarms of '%s' annunciated per run | per 10 min | runs "
         "with a flood %% | runs with a chattering alarm %% | most standing alarms, mean | 95 %% "
         "Wilson: flood; chattering |\n|---|---|---|---|---|---|---|---|---|\n",
         s->alarm_block);
  for (int c = 0; c < s->n_cells; c++) {
    const cell *x = &s->cells[c];
    const mc_alarm_count *n = &a[c];
    char val[32] = "-";
    if (x->fault) snprintf(val, sizeof val, "%g", x->value);
    long runs = n->runs > 0 ? n->runs : 1;
    double ci[2][2];
    wilson(n->flood_runs, n->runs, &ci[0][0], &ci[0][1]);
    wilson(n->chatter_runs, n->runs, &ci[1][0], &ci[1][1]);
    printf("| %s | %s | %s | %.2f | %.2f | %.1f | %.1f | %.2f | %.1f-%.1f; %.1f-%.1f |\n",
           x->scenario, x->block[0] ? x->block : "-", val, n->annunciated / runs,
           n->duration > 0.0 ? 600.0 * n->annunciated / n->duration : 0.0,
           100.0 * n->flood_runs / runs, 100.0 * n->chatter_runs / runs, n->standing_max / runs,
           ci[0][0], ci[0][1], ci[1][0], ci[1][1]);
  }
}

static void fill_summary(const study *s, mc_count (*k)[MAX_METHODS], fdi_mc_summary *sum) {
  sum->n_cells = s->n_cells, sum->n_methods = s->n_methods, sum->runs = s->runs;
  for (int m = 0; m < s->n_methods; m++)
    snprintf(sum->method[m], sizeof sum->method[m], "%s", s->method_name[m]);
  for (int c = 0; c < s->n_cells; c++) {
    sum->fault[c] = s->cells[c].fault;
    for (int m = 0; m < s->n_methods; m++)
      sum->detected[c][m] = k[c][m].det, sum->isolated[c][m] = k[c][m].iso,
      sum->false_alarms[c][m] = k[c][m].fa;
  }
}

static void print_tables(const study *s, const fdi_mc_options *o, mc_count (*k)[MAX_METHODS]) {
  printf("| scenario | block | value | method | detected %% | isolated %% | false alarms %% | "
         "missed %% | mean delay (s) | mean isolation delay (s) | 95 %% Wilson: detected; "
         "isolated; false alarms |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int c = 0; c < s->n_cells; c++)
    for (int m = 0; m < s->n_methods; m++) {
      const cell *x = &s->cells[c];
      const mc_count *n = &k[c][m];
      char val[32] = "-", dl[32] = "-", il[32] = "-", miss[32] = "-";
      if (x->fault) snprintf(val, sizeof val, "%g", x->value);
      if (x->fault)
        /* every fault run not detected: with no event, or whose only event came before the
         * onset (a false alarm, which is no detection of the fault that followed) */
        snprintf(miss, sizeof miss, "%.1f", 100.0 * (s->runs - n->det) / s->runs);
      if (n->det) snprintf(dl, sizeof dl, "%.2f", n->delay / n->det);
      if (n->niso) snprintf(il, sizeof il, "%.2f", n->idelay / n->niso);
      double ci[3][2];
      wilson(n->det, s->runs, &ci[0][0], &ci[0][1]);
      wilson(n->iso, s->runs, &ci[1][0], &ci[1][1]);
      wilson(n->fa, s->runs, &ci[2][0], &ci[2][1]);
      printf("| %s | %s | %s | %s | %.1f | %.1f | %.1f | %s | %s | %s | %.1f-%.1f; %.1f-%.1f; "
             "%.1f-%.1f |\n",
             x->scenario, x->block[0] ? x->block : "-", val, s->method_name[m],
             100.0 * n->det / s->runs, 100.0 * n->iso / s->runs, 100.0 * n->fa / s->runs, miss, dl,
             il, ci[0][0], ci[0][1], ci[1][0], ci[1][1], ci[2][0], ci[2][1]);
    }
  if (!o->table8) return;
  /* Seed 002's table 8 (section 6.5), per fault cell: r_fa the wrongly detected faults over the
   * cell's runs (an alarm before the onset, or a detection whose first named fault is another
   * case's), r_td the runs correctly detected (an alarm after the onset that named no other
   * fault), r_mf = 1 - r_td, r_ti the runs isolated; the mean delays after the onset of those
   * correct detections (tau_md) and of the isolations (tau_mi). The last
   * columns split r_fa and give the fault-free cells' false-alarm rate (when the study has them).
   */
  long ff_fa[MAX_METHODS] = {0}, ff_runs = 0;
  for (int z = 0; z < s->n_cells; z++)
    if (!s->cells[z].fault) {
      ff_runs += s->runs;
      for (int m = 0; m < s->n_methods; m++) ff_fa[m] += k[z][m].fa;
    }
  printf("\n| scenario | block | value | method | r_fa | r_mf | r_td | r_ti | tau_md (s) | "
         "tau_mi (s) | wrong: before the onset | wrong: another fault named | r_fa of the "
         "fault-free cells |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int c = 0; c < s->n_cells; c++) {
    const cell *x = &s->cells[c];
    if (!x->fault) continue;
    for (int m = 0; m < s->n_methods; m++) {
      const mc_count *n = &k[c][m];
      double runs = s->runs, rtd = (n->det - n->other) / runs;
      char md[32] = "-", mi[32] = "-", ff[32] = "-";
      if (n->det > n->other)
        snprintf(md, sizeof md, "%.2f", (n->delay - n->other_delay) / (double)(n->det - n->other));
      if (n->niso) snprintf(mi, sizeof mi, "%.2f", n->idelay / n->niso);
      if (ff_runs) snprintf(ff, sizeof ff, "%.3f", (double)ff_fa[m] / ff_runs);
      printf("| %s | %s | %g | %s | %.3f | %.3f | %.3f | %.3f | %s | %s | %.3f | %.3f | %s |\n",
             x->scenario, x->block, x->value, s->method_name[m], (n->fa + n->other) / runs,
             1.0 - rtd, rtd, n->iso / runs, md, mi, n->fa / runs, n->other / runs, ff);
    }
  }
}

static int write_csv(const study *s, const char *path, const mc_row *rows, long nrows) {
  int to_stdout = !strcmp(path, "-");
  FILE *out = to_stdout ? stdout : fopen(path, "w");
  if (!out) {
    fprintf(stderr, "fdi mc: %s: %s\n", path, strerror(errno));
    return -1;
  }
  csv_header(s, out);
  for (long i = 0; i < nrows; i++) fputs(rows[i].text, out);
  if (to_stdout) return fflush(out) ? -1 : 0;
  return fclose(out) ? -1 : 0;
}

/* A sweep: the study once per grid entry (or --roc value); per entry and method the false
 * alarms of the fault-free cells against the mean detection and isolation rates of the fault
 * cells, a receiver operating characteristic of the swept settings. */
/* With -o, one CSV of every entry's runs: the columns of a study's CSV after grid (the entry's
 * index, from 0) and its setting. */
static int sweep(study *s, const fdi_mc_options *o, const char *label) {
  int load = s->alarm_block[0] != 0; /* a column for the board's load without faults */
  printf("| %s | method | false alarms %% | detected %% (mean over fault cells) | isolated %% |%s"
         "\n|---|---|---|---|---|%s\n",
         label, load ? " alarms per 10 min (fault-free) |" : "", load ? "---|" : "");
  FILE *csv = NULL;
  if (o->output) {
    csv = strcmp(o->output, "-") ? fopen(o->output, "w") : stdout; /* -: standard output */
    if (!csv) {
      fprintf(stderr, "fdi mc: %s: %s\n", o->output, strerror(errno));
      return 1;
    }
    fputs("grid,setting,", csv);
    csv_header(s, csv);
  }
  static mc_count k[MAX_CELLS][MAX_METHODS];
  static mc_alarm_count a[MAX_CELLS];
  for (int g = 0; g < s->n_grid; g++) {
    long nrows = 0;
    mc_row *rows = run_jobs(s, o, g, &nrows);
    if (!rows) {
      if (csv && csv != stdout) fclose(csv);
      return 1;
    }
    count_rows(s, rows, nrows, k);
    count_alarms(s, rows, nrows, a);
    for (long i = 0; csv && i < nrows; i++) {
      /* the setting quoted (an array value has commas), a quote in it doubled (RFC 4180) */
      fprintf(csv, "%d,\"", g);
      for (int j = 0; j < s->grid_n[g]; j++) {
        if (j) fputc(' ', csv);
        for (const char *c = s->grid[g][j]; *c; c++) {
          if (*c == '"') fputc('"', csv);
          fputc(*c, csv);
        }
      }
      fprintf(csv, "\",%s", rows[i].text);
    }
    free_rows(rows, nrows);
    char name[MAX_SETS * 160] = "", *p = name;
    for (int i = 0; i < s->grid_n[g]; i++) {
      const char *v = s->grid[g][i];
      if (o->roc) v = strchr(v, '=') + 1; /* --roc: the value alone */
      p += snprintf(p, sizeof name - (size_t)(p - name), "%s%s", i ? " " : "", v);
    }
    for (int m = 0; m < s->n_methods; m++) {
      long fa = -1, det = 0, iso = 0, cells = 0;
      for (int c = 0; c < s->n_cells; c++) {
        if (!s->cells[c].fault) {
          fa = k[c][m].fa;
          continue;
        }
        det += k[c][m].det, iso += k[c][m].iso, cells++;
      }
      char fas[32] = "-";
      if (fa >= 0) snprintf(fas, sizeof fas, "%.1f", 100.0 * fa / s->runs);
      double runs = (double)cells * s->runs;
      printf("| %s | %s | %s | %.1f | %.1f |", name, s->method_name[m], fas,
             cells ? 100.0 * det / runs : 0.0, cells ? 100.0 * iso / runs : 0.0);
      if (load) {
        double n = 0.0, t = 0.0;
        for (int c = 0; c < s->n_cells; c++)
          if (!s->cells[c].fault) n += a[c].annunciated, t += a[c].duration;
        if (t > 0.0)
          printf(" %.2f |", 600.0 * n / t);
        else
          printf(" - |");
      }
      putchar('\n');
    }
    fflush(stdout);
  }
  if (csv && (csv == stdout ? fflush(csv) : fclose(csv))) return 1;
  return 0;
}

fdi_exit fdi_mc_main(const fdi_mc_options *o) {
  static study s;
  char err[FDI_ERR_LEN];
  if (o->n_overrides > FDI_MC_MAX_OVERRIDES) {
    fprintf(stderr, "fdi mc: at most %d --set, not %d\n", FDI_MC_MAX_OVERRIDES, o->n_overrides);
    return FDI_EXIT_USAGE;
  }
  memset(&s, 0, sizeof s);
  if (load_study(o->study, &s, err, sizeof err)) {
    fprintf(stderr, "%s\n", err);
    return FDI_EXIT_CONFIG;
  }
  if (o->runs > 0) s.runs = o->runs;
  if (o->roc) { /* --roc B.P=V1,V2,..: a grid of one parameter, in place of the study's */
    const char *eq = strchr(o->roc, '=');
    if (!eq || eq == o->roc || !eq[1]) {
      fprintf(stderr, "fdi mc: --roc wants BLOCK.PARAM=V1,V2,.. (got '%s')\n", o->roc);
      return FDI_EXIT_USAGE;
    }
    char values[1024];
    snprintf(values, sizeof values, "%s", eq + 1);
    s.n_grid = 0;
    char *save = NULL;
    for (char *v = strtok_r(values, ",", &save); v && s.n_grid < MAX_GRID;
         v = strtok_r(NULL, ",", &save)) {
      snprintf(s.grid[s.n_grid][0], 160, "%.*s=%s", (int)(eq - o->roc), o->roc, v);
      s.grid_n[s.n_grid++] = 1;
    }
  }
  if (s.n_grid && (o->shard_n > 0 || o->n_inputs || o->summary)) {
    fprintf(stderr,
            "fdi mc: %s: a sweep (grid or --roc) runs whole: shard or merge the "
            "study of one entry instead\n",
            o->study);
    return FDI_EXIT_USAGE;
  }
  if (o->shard_n > 0 && !o->output) {
    fprintf(stderr, "fdi mc: --shard writes its rows with -o FILE (for --merge)\n");
    return FDI_EXIT_USAGE;
  }
  if (s.symptom_signal[0]) { /* the symptom port's width, from the config once */
    fdi_load_options plants = {.add_types = fdi_sim_add_types};
    fdi_engine *e = fdi_engine_load(s.config, &plants, err, sizeof err);
    fdi_ref r;
    if (!e) {
      fprintf(stderr, "%s\n", err);
      return FDI_EXIT_CONFIG;
    }
    if (fdi_engine_find(e, s.symptom_signal, &r) != FDI_OK) {
      fprintf(stderr, "%s: symptoms: %s\n", o->study, fdi_engine_error(e));
      fdi_engine_free(e);
      return FDI_EXIT_CONFIG;
    }
    s.n_symptoms = fdi_engine_port_width(e, r);
    fdi_engine_free(e);
    if (s.n_symptoms > MAX_SYMPTOMS) {
      fprintf(stderr, "%s: symptoms: %d elements, at most %d\n", o->study, s.n_symptoms,
              MAX_SYMPTOMS);
      return FDI_EXIT_CONFIG;
    }
  }
  if (s.n_grid) {
    char label[160];
    snprintf(label, sizeof label, "%.*s", o->roc ? (int)(strchr(o->roc, '=') - o->roc) : 7,
             o->roc ? o->roc : "setting");
    return sweep(&s, o, label) ? FDI_EXIT_RUN : FDI_EXIT_OK;
  }
  long nrows = 0;
  mc_row *rows = o->n_inputs ? read_shards(&s, o, &nrows) : run_jobs(&s, o, -1, &nrows);
  if (!rows) return o->n_inputs ? FDI_EXIT_CONFIG : FDI_EXIT_RUN;
  if (o->output && write_csv(&s, o->output, rows, nrows)) {
    free_rows(rows, nrows);
    return FDI_EXIT_RUN;
  }
  if (o->shard_n > 0) { /* a share: its rows only, the summary comes from --merge */
    fprintf(stderr, "fdi mc: shard %d/%d: %ld rows written to %s\n", o->shard_i, o->shard_n, nrows,
            o->output);
    free_rows(rows, nrows);
    return FDI_EXIT_OK;
  }
  static mc_count k[MAX_CELLS][MAX_METHODS];
  static mc_alarm_count a[MAX_CELLS];
  count_rows(&s, rows, nrows, k);
  count_alarms(&s, rows, nrows, a);
  free_rows(rows, nrows);
  if (o->summary)
    fill_summary(&s, k, o->summary);
  else if (!(o->output && !strcmp(o->output, "-"))) {
    print_tables(&s, o, k);
    if (s.alarm_block[0]) print_alarm_table(&s, a);
  }
  return FDI_EXIT_OK;
}
