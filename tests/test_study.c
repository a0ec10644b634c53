/* test_study.c - a small version of seed 000's study (20 runs a cell) against the full study's
 * figures published in docs/results.md (100 runs a cell), within statistical tolerance: the page
 * cannot drift from what the code gives. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "support.h"

enum { MAX_ROWS = 256 };

typedef struct {
  char key[160]; /* "bias bias1 -4 fuzzy" */
  double detected, isolated, false_alarms;
} row;

/* The standard error of a binomial proportion p over n runs, p(1 - p) floored at that of 5 %:
 * a rate published as 0 or 100 % is not known to be exactly that from a finite study. */
static double binomial_se(double p, double n) { return sqrt(fmax(p * (1.0 - p), 0.05 * 0.95) / n); }

/* Parses the table `fdi mc` prints. */
static int parse_mc(const char *text, row *rows) {
  int n = 0;
  for (const char *p = text; p && *p && n < MAX_ROWS; p = strchr(p, '\n'), p = p ? p + 1 : NULL) {
    char scen[32], block[32], value[32], method[32];
    double det, iso, fa;
    if (sscanf(p, "| %31s | %31s | %31s | %31s | %lf | %lf | %lf |", scen, block, value, method,
               &det, &iso, &fa) != 7)
      continue;
    snprintf(rows[n].key, sizeof rows[n].key, "%s %s %s %s", scen, block, value, method);
    rows[n].detected = det / 100.0;
    rows[n].isolated = iso / 100.0;
    rows[n].false_alarms = fa / 100.0;
    n++;
  }
  return n;
}

/* Each row of a small study against the row of the same key on its page: detected and false
 * alarms within 4 binomial standard errors of the published rates, `runs` runs a cell. */
static void assert_rows_agree(const row *rows, int n, const row *published_rows, int np,
                              double runs, const char *page) {
  for (int i = 0; i < n; i++) {
    const row *full = NULL;
    for (int j = 0; j < np; j++)
      if (!strcmp(published_rows[j].key, rows[i].key)) full = &published_rows[j];
    if (!full) fail_msg("%s: not in %s", rows[i].key, page);
    const double got[3] = {rows[i].detected, rows[i].isolated, rows[i].false_alarms};
    const double want[3] = {full->detected, full->isolated, full->false_alarms};
    static const char *const what[3] = {"detected", "isolated", "false alarms"};
    for (int k = 0; k < 3; k++)
      if (fabs(got[k] - want[k]) > 4.0 * binomial_se(want[k], runs))
        fail_msg("%s: %s %.1f %% in %g runs, %.1f %% published in %s (stale page? make study)",
                 rows[i].key, what[k], 100 * got[k], runs, 100 * want[k], page);
  }
}

/* Parses the table `fdi mc` prints for a grid study: "| setting | method | false alarms % |
 * detected % (mean over fault cells) | isolated % |", keyed "setting method". */
static int parse_grid(const char *text, row *rows) {
  int n = 0;
  for (const char *p = text; p && *p && n < MAX_ROWS; p = strchr(p, '\n'), p = p ? p + 1 : NULL) {
    const char *end = strchr(p, '\n');
    char line[512], *f[6];
    int nf = 0;
    snprintf(line, sizeof line, "%.*s", (int)(end ? end - p : (long)strlen(p)), p);
    if (line[0] != '|') continue;
    for (char *t = strtok(line + 1, "|"); t && nf < 6; t = strtok(NULL, "|")) {
      while (*t == ' ') t++;
      for (char *e = t + strlen(t); e > t && e[-1] == ' ';) *--e = '\0';
      f[nf++] = t;
    }
    char *e1, *e2, *e3;
    double fa = nf == 5 ? strtod(f[2], &e1) : 0, det = nf == 5 ? strtod(f[3], &e2) : 0,
           iso = nf == 5 ? strtod(f[4], &e3) : 0;
    if (nf != 5 || e1 == f[2] || e2 == f[3] || e3 == f[4]) continue;
    snprintf(rows[n].key, sizeof rows[n].key, "%s %s", f[0], f[1]);
    rows[n].false_alarms = fa / 100.0, rows[n].detected = det / 100.0;
    rows[n].isolated = iso / 100.0;
    n++;
  }
  return n;
}

/* The section of page (read_text's, changed in place) from `heading` to `until` (NULL: the next
 * "## " heading). */
static char *page_section(char *page, const char *path, const char *heading, const char *until) {
  char *start = strstr(page, heading);
  if (!start) fail_msg("%s: no section '%s'", path, heading);
  char *end = until ? strstr(start, until) : strstr(start + 3, "\n## ");
  if (end) *end = '\0';
  return start;
}

/* `fdi mc -n runs STUDY` against the rows its page publishes between `heading` and `until` (NULL:
 * the next "## " heading), both read by `parse` (parse_mc: a study's table; parse_grid: a grid
 * study's): want_rows rows, each within 4 binomial standard errors of its published rates.
 * Leaves the small study's rows in rows[] (MAX_ROWS) and returns their count. */
static int page_agrees(const char *page_path, const char *heading, const char *until,
                       const char *study, int runs, int want_rows, row *rows,
                       int (*parse)(const char *, row *)) {
  char *page = read_text(page_path);
  const char *section = page_section(page, page_path, heading, until);
  static char out[1 << 16];
  char cmd[1024];
  snprintf(cmd, sizeof cmd, "%s/fdi mc -n %d %s 2>/dev/null", build_dir(), runs, study);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  static row published_rows[MAX_ROWS];
  int n = parse(out, rows), np = parse(section, published_rows);
  assert_int_equal(n, want_rows);
  char where[256];
  snprintf(where, sizeof where, "%s (%s)", page_path, heading);
  assert_rows_agree(rows, n, published_rows, np, (double)runs, where);
  free(page);
  return n;
}

static int study_agrees_with_page(const char *page_path, const char *heading, const char *until,
                                  const char *study, int runs, int want_rows, row *rows) {
  return page_agrees(page_path, heading, until, study, runs, want_rows, rows, parse_mc);
}

/* The published figures: "paper / **ours** (isolated, delay)" cells of docs/results.md. */
static double published(const char *results, const char *scen, int sensor, int column,
                        const char *method) {
  const char *table = strstr(results, strcmp(scen, "bias") == 0 ? "## Table 3" : "## Table 4");
  char start[64];
  snprintf(start, sizeof start, "| %s | h%d |", method, sensor);
  const char *line = table ? strstr(table, start) : NULL;
  if (!line) return NAN;
  const char *p = line + strlen(start);
  for (int c = 1; c < column; c++) p = strchr(p + 1, '|');
  const char *bold = strstr(p, "**");
  return bold ? atof(bold + 2) / 100.0 : NAN;
}

static void test_small_study_agrees_with_the_published_one(void **state) {
  (void)state;
  char *results = read_text("docs/results.md");
  /* The study as shipped, no --set: its config holds the tuning the page's grid chose. */
  assert_non_null(strstr(results, "Chosen: `"));
  static char out[1 << 17];
  char cmd[1024];
  snprintf(cmd, sizeof cmd, "%s/fdi mc -n 20 configs/study/three_tank.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  static row rows[MAX_ROWS];
  int n = parse_mc(out, rows);
  assert_int_equal(n, 112); /* 28 cells, 4 methods */
  const double bias[] = {-4, -5, -6, -7, -8}, gamma[] = {0.99, 0.98, 0.97, 0.96};
  int compared = 0;
  for (int i = 0; i < n; i++) {
    char scen[32], block[32], value[32], method[32];
    sscanf(rows[i].key, "%31s %31s %31s %31s", scen, block, value, method);
    if (!strcmp(scen, "none")) continue; /* false alarms: checked below against the page */
    double v = atof(value);
    int column = -1;
    const double *vals = strcmp(scen, "bias") == 0 ? bias : gamma;
    for (int c = 0; c < (strcmp(scen, "bias") == 0 ? 5 : 4); c++)
      if (fabs(vals[c] - v) < 1e-9) column = c + 1;
    assert_true(column > 0);
    double full = published(results, scen, block[strlen(block) - 1] - '0', column, method);
    assert_false(isnan(full));
    /* 20 runs against 100 with the first 20 seeds in common: the difference is the mean of the
     * other 80 runs against these 20; 4 standard errors of a binomial proportion on 20 runs. */
    double sd = binomial_se(full, 20.0);
    if (fabs(rows[i].detected - full) > 4.0 * sd)
      fail_msg("%s: %.0f %% in 20 runs, %.0f %% published (docs/results.md stale? run make study)",
               rows[i].key, 100 * rows[i].detected, 100 * full);
    compared++;
  }
  assert_int_equal(compared, 108);
  /* False alarms: the published rate of each method, within 4 standard errors. */
  const char *methods[] = {"classical", "fuzzy", "statistical", "cusum"};
  for (int m = 0; m < 4; m++) {
    char key[64], line[64];
    snprintf(key, sizeof key, "none - - %s", methods[m]);
    snprintf(line, sizeof line, "| %s | ", methods[m]);
    const char *fa_table = strstr(results, "| method | false alarms % |");
    const char *at = fa_table ? strstr(fa_table, line) : NULL;
    assert_non_null(at);
    double full = atof(at + strlen(line)) / 100.0;
    for (int i = 0; i < n; i++)
      if (!strcmp(rows[i].key, key)) {
        double sd = binomial_se(full, 20.0);
        if (fabs(rows[i].false_alarms - full) > 4.0 * sd)
          fail_msg("%s: false alarms %.0f %% in 20 runs, %.0f %% published", methods[m],
                   100 * rows[i].false_alarms, 100 * full);
      }
  }
  free(results);
}

/* Seed 002's table 8 (docs/results-diesel.md, 500 drive cycles a cell) against 12 cycles of the
 * same study: detection, isolation and false-alarm rates within 4 binomial standard errors. */
static void test_diesel_study_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  /* table 8 only, not the sweep after it; then the TVA open-loop bank's */
  study_agrees_with_page("docs/results-diesel.md", "## Table 8:", NULL,
                         "configs/study/diesel_bank.study", 12, 4, rows);
  study_agrees_with_page("docs/results-diesel.md", "## Table 8 with the TVA open loop", NULL,
                         "configs/study/diesel_bank_open_loop.study", 12, 4, rows);
}

/* Seed 002's table 7 (docs/results-diesel.md: the linear Kalman bank, 40 cycles a cell) against
 * 6 cycles; and its reading: at the rate the fuzzy bank finds case 1 in every cycle (10 %/h),
 * the linear bank detects it in none. */
static void test_diesel_kalman_study_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  int n = study_agrees_with_page("docs/results-diesel.md", "## Table 7", NULL,
                                 "configs/study/diesel_kalman_rates.study", 6, 9, rows);
  for (int i = 0; i < n; i++)
    if (!strcmp(rows[i].key, "case1 fouling -10 kalman")) assert_true(rows[i].detected == 0.0);
  /* its table 8, 100 cycles a cell, against 6; up to the --table8 table, whose keys are the same */
  study_agrees_with_page("docs/results-diesel.md", "## Table 8 for the linear bank", "| r_fa |",
                         "configs/study/diesel_kalman_bank.study", 6, 4, rows);
}

/* Seed 001's oversteer and lap studies (docs/results-vehicle.md, 200 and 1000 runs) against 40
 * and 200 runs, for both cars (without and with steering and tyre lag), the seed's own rule
 * (persist 1) against 40, the laps per persist against 60: detection and false-alarm rates within 4
 * binomial standard errors; each observer and the two combined (the diagnosis block). And the
 * reading: combined, no false alarm where each alone has some. */
static void test_vehicle_studies_agree_with_their_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  const char *page = "docs/results-vehicle.md", *raw = "## The studies as `fdi mc` prints them",
             *rule = "### The seed's rule as", *grid = "### The laps per `persist`";
  study_agrees_with_page(page, raw, rule, "configs/study/vehicle_oversteer.study", 40, 9, rows);
  study_agrees_with_page(page, raw, rule, "configs/study/vehicle_laps.study", 200, 3, rows);
  study_agrees_with_page(page, rule, grid, "configs/study/vehicle_oversteer_persist1.study", 40, 3,
                         rows);
  int n = page_agrees(page, grid, "## The car with steering and tyre lag",
                      "configs/study/vehicle_laps_persist.study", 60, 9, rows, parse_grid);
  double fa[3][3] = {{0}}; /* persist 1..3 x yaw, ay, combined */
  for (int i = 0; i < n; i++)
    for (int p = 1; p <= 3; p++) {
      char key[96];
      static const char *const m[3] = {"yaw_rate", "lateral_acc", "combined"};
      for (int k = 0; k < 3; k++) {
        snprintf(key, sizeof key, "yaw_obs.persist=%d ay_obs.persist=%d %s", p, p, m[k]);
        if (!strcmp(rows[i].key, key)) fa[p - 1][k] = rows[i].false_alarms;
      }
    }
  /* the car with steering and tyre lag (configs/vehicle_lag) */
  const char *lag = "### The lagging car's studies as", *end = "## Where this falls short";
  study_agrees_with_page(page, lag, end, "configs/study/vehicle_lag_oversteer.study", 40, 9, rows);
  study_agrees_with_page(page, lag, end, "configs/study/vehicle_lag_laps.study", 200, 3, rows);
  for (int p = 0; p < 3; p++)
    if (!(fa[p][2] <= fmin(fa[p][0], fa[p][1])))
      fail_msg("persist %d: combined false alarms %.3f above an observer's (%.3f, %.3f)", p + 1,
               fa[p][2], fa[p][0], fa[p][1]);
}

/* The study's estimators start from a theta0 pasted in its config; the config names the run
 * that gives it (the last row of 300 samples of three_tank_fuzzy_rls.cfg). Rerun it. */
static void test_the_study_theta0_comes_from_the_run_it_names(void **state) {
  (void)state;
  char *cfg = read_text("configs/study/three_tank_study.cfg");
  const char *p = strstr(cfg, "theta0 = [");
  assert_non_null(p);
  p += strlen("theta0 = [");
  double pasted[18];
  for (int i = 0; i < 18; i++) {
    char *end;
    pasted[i] = strtod(p, &end);
    assert_true(end != p);
    p = end + strspn(end, ", \n");
  }
  free(cfg);
  fdi_engine *e = load_file_ok("configs/three_tank_fuzzy_rls.cfg", NULL);
  for (int k = 0; k < 300; k++) fdi_engine_tick(e);
  for (int i = 0; i < 18; i++) {
    char name[32];
    snprintf(name, sizeof name, "est.THETA[%d]", i);
    double v = value_of(e, name);
    if (fabs(v - pasted[i]) > 1e-8 * fmax(1.0, fabs(v)))
      fail_msg("theta0[%d] = %.10g in the study config, the run gives %.10g", i, pasted[i], v);
  }
  fdi_engine_free(e);
}

/* Every rate of the summary has its 95 % Wilson interval: checked against the score formula
 * for the false-alarm counts of a short study, and against the textbook 0 of 20 (0-16.1 %). */
static void test_mc_prints_wilson_intervals(void **state) {
  (void)state;
  static char out[1 << 14];
  char cmd[512];
  snprintf(cmd, sizeof cmd, "%s/fdi mc -n 20 configs/study/vehicle_laps.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  int rows = 0;
  for (const char *p = strstr(out, "| none |"); p; p = strstr(p + 1, "| none |")) {
    double det, iso, fa, lo[3], hi[3];
    char method[32];
    assert_int_equal(sscanf(p,
                            "| none | - | - | %31s | %lf | %lf | %lf | - | - | - | %lf-%lf; "
                            "%lf-%lf; %lf-%lf |",
                            method, &det, &iso, &fa, &lo[0], &hi[0], &lo[1], &hi[1], &lo[2],
                            &hi[2]),
                     10);
    assert_near(lo[0], 0.0, 0.0);
    assert_near(hi[0], 16.1, 0.05);
    double n = 20, k = fa / 100.0 * n, z = 1.96, ph = k / n;
    double centre = (ph + z * z / (2 * n)) / (1 + z * z / n);
    double half = z / (1 + z * z / n) * sqrt(ph * (1 - ph) / n + z * z / (4 * n * n));
    assert_near(lo[2], 100.0 * fmax(0.0, centre - half), 0.06);
    assert_near(hi[2], 100.0 * (centre + half), 0.06);
    rows++;
  }
  assert_int_equal(rows, 3); /* the two observers and their combination */
}

/* One run's alarm load as fdi sim's summary says it: annunciated, floods, chattering alarms. */
static void sim_alarm_load(const char *set, int seed, double *n, double *floods, double *chatter) {
  static char out[1 << 14];
  char cmd[512];
  snprintf(cmd, sizeof cmd,
           "%s/fdi sim -q -s %d %s --onset 100 tests/data/alarm_load.cfg board.STATE 2>&1 "
           ">/dev/null",
           build_dir(), seed, set);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  const char *p = strstr(out, "alarms of 'board': ");
  assert_non_null(p);
  assert_int_equal(sscanf(p, "alarms of 'board': %lf annunciated", n), 1);
  p = strstr(p, "periods over the flood rate, ");
  assert_non_null(p);
  assert_int_equal(sscanf(p, "periods over the flood rate, %lf flood", floods), 1);
  p = strchr(p + strlen("periods over the flood rate, "), ','); /* "1 flood, " or "0 floods, " */
  assert_non_null(p);
  assert_int_equal(sscanf(p, ", %lf chattering", chatter), 1);
}

/* `fdi mc -o` of a study: its per-run CSV (build/tests/NAME), read whole; what it printed in
 * out. */
static char *mc_runs_csv(const char *study, const char *name, char *out, size_t len) {
  char cmd[512], csv[256];
  snprintf(csv, sizeof csv, "%s/tests/%s", build_dir(), name);
  snprintf(cmd, sizeof cmd, "%s/fdi mc -o %s %s 2>/dev/null", build_dir(), csv, study);
  assert_int_equal(run_command(cmd, out, len), 0);
  char *text = read_text(csv);
  assert_non_null(text);
  return text;
}

/* A grid setting with a string value: the CSV quotes the setting and doubles its quotes, so a
 * CSV reader gets the setting back whole (Python's csv module reads it in study_report.py). */
static void test_mc_csv_quotes_a_string_setting(void **state) {
  (void)state;
  static char out[1 << 14];
  char *text = mc_runs_csv("tests/data/quoted_grid.study", "quoted_grid_runs.csv", out, sizeof out);
  int rows = 0;
  for (const char *p = strchr(text, '\n') + 1; *p; p = strchr(p, '\n') + 1, rows++) {
    /* field 2, read by RFC 4180: between quotes, "" is one quote */
    const char *q = strchr(p, ',') + 1;
    assert_int_equal(*q, '"');
    char field[256];
    size_t n = 0;
    for (q++; !(q[0] == '"' && q[1] != '"'); q++) {
      if (q[0] == '"') q++; /* the second of a doubled quote */
      field[n++] = *q;
    }
    field[n] = '\0';
    assert_int_equal(q[1], ',');
    int g = atoi(p);
    assert_string_equal(field,
                        g == 0 ? "high.method=\"fixed\" high.t=2.5" : "isolate.matrix=[1.0]");
    int commas = 0; /* the rest: the same fields as any row */
    for (const char *r = q + 1; *r && *r != '\n'; r++) commas += *r == ',';
    assert_int_equal(commas, 14);
  }
  assert_int_equal(rows, 4); /* 2 entries x 2 runs */
  free(text);
}

/* `alarms = "board"`: the board's load per run in the CSV, each run's figures those fdi sim's
 * summary gives for the same seed and settings, and the table's per-cell figures the means of
 * the CSV's (annunciations per run and per 10 minutes, runs with a flood and with a chattering
 * alarm, the most standing alarms); a sweep's fault-free load per setting. A block that is not
 * an alarm block is refused by name. */
static void test_mc_alarm_load_per_run_and_per_cell(void **state) {
  (void)state;
  static char out[1 << 14];
  char cmd[512];
  char *text = mc_runs_csv("tests/data/alarm_load.study", "alarm_load_runs.csv", out, sizeof out);
  assert_non_null(strstr(text, ",alarms_annunciated,alarms_duration,alarms_floods,"
                               "alarms_chattering,alarms_standing_max\n"));
  /* per cell: sums over its 12 runs */
  double sum[2][5] = {{0}}, flood_runs[2] = {0}, chatter_runs[2] = {0};
  int runs[2] = {0, 0}, checked = 0;
  for (const char *p = strchr(text, '\n') + 1; *p; p = strchr(p, '\n') + 1) {
    long job;
    int seed;
    char scen[32];
    double v[5];
    assert_int_equal(sscanf(p, "%ld,%31[^,],%*[^,],%*[^,],%*d,%d,", &job, scen, &seed), 3);
    const char *q = p;
    for (int c = 0; c < 14; c++) q = strchr(q, ',') + 1;
    assert_int_equal(sscanf(q, "%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4]), 5);
    int cell = strcmp(scen, "none") != 0;
    for (int i = 0; i < 5; i++) sum[cell][i] += v[i];
    flood_runs[cell] += v[2] > 0, chatter_runs[cell] += v[3] > 0, runs[cell]++;
    assert_near(v[1], 600.0, 1e-9); /* observed: the whole run */
    if (seed <= 2) {                /* the same run through fdi sim */
      double n, floods, chatter;
      sim_alarm_load(cell ? "--set shift.bias=2.5" : "", seed, &n, &floods, &chatter);
      assert_near(v[0], n, 0.0);
      assert_near(v[2], floods, 0.0);
      assert_near(v[3], chatter, 0.0);
      checked++;
    }
  }
  free(text);
  assert_int_equal(checked, 4);
  assert_int_equal(runs[0], 12);
  assert_int_equal(runs[1], 12);
  const char *scen[2] = {"| none | - | - | ", "| shift | shift | 2.5 | "};
  for (int c = 0; c < 2; c++) {
    const char *p = strstr(out, "alarms of 'board' annunciated per run");
    assert_non_null(p);
    p = strstr(p, scen[c]);
    assert_non_null(p);
    double per_run, per_10, flood, chatter, standing;
    assert_int_equal(sscanf(p + strlen(scen[c]), "%lf | %lf | %lf | %lf | %lf |", &per_run, &per_10,
                            &flood, &chatter, &standing),
                     5);
    assert_near(per_run, sum[c][0] / 12, 0.005);
    assert_near(per_10, 600.0 * sum[c][0] / sum[c][1], 0.005);
    assert_near(flood, 100.0 * flood_runs[c] / 12, 0.05);
    assert_near(chatter, 100.0 * chatter_runs[c] / 12, 0.05);
    assert_near(standing, sum[c][4] / 12, 0.005);
  }
  /* a sweep gives the fault-free load per setting beside its false alarms: at the study's own
   * limit, the figure above */
  snprintf(cmd, sizeof cmd, "%s/fdi mc --roc high.t=2.5 tests/data/alarm_load.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, "| alarms per 10 min (fault-free) |"));
  const char *line = strstr(out, "| 2.5 | limit | ");
  assert_non_null(line);
  double fa, det, iso, load;
  assert_int_equal(sscanf(line, "| 2.5 | limit | %lf | %lf | %lf | %lf |", &fa, &det, &iso, &load),
                   4);
  assert_near(load, 600.0 * sum[0][0] / sum[0][1], 0.005);
  /* the fault raises the load: more annunciations, floods and standing alarms than without */
  assert_true(sum[1][0] > 5 * sum[0][0] && flood_runs[1] > flood_runs[0] && sum[1][4] > 0);
  char study[256];
  snprintf(study, sizeof study, "%s/tests/alarm_not_board.study", build_dir());
  write_text(study,
             "config = \"%s/tests/data/alarm_load.cfg\"; runs = 2; onset = 100.0;\n"
             "methods = ( { name = \"limit\"; fault = \"isolate.FAULT\"; } );\n"
             "scenarios = ( { name = \"none\"; } ); alarms = \"isolate\";\n",
             getcwd(cmd, sizeof cmd));
  snprintf(cmd, sizeof cmd, "%s/fdi mc %s 2>&1", build_dir(), study);
  assert_int_not_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, "alarms: 'isolate' is not an alarm block of the config"));
}

/* The parity study (docs/results.md, 1000 runs a cell) against 60 runs: detection and false
 * alarms within 4 binomial standard errors. */
static void test_parity_study_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  study_agrees_with_page("docs/results.md", "## The parallel-model parity residual", NULL,
                         "configs/study/three_tank_parity.study", 60, 22, rows);
}

/* The pumps' faults beside the sensors' (docs/results.md, 100 runs a cell) against 20 runs; and
 * the page's reading: a CUSUM finds pump 1 at half its flow in every run and names h1, while the
 * fuzzy test misses it in most runs. */
static void test_actuator_study_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  int n = study_agrees_with_page("docs/results.md", "## Actuator faults", NULL,
                                 "configs/study/three_tank_actuator.study", 20, 36, rows);
  int checked = 0;
  for (int i = 0; i < n; i++) {
    if (!strcmp(rows[i].key, "pump1 pump1 0.5 cusum"))
      assert_true(rows[i].detected >= 0.9 && rows[i].isolated >= 0.9), checked++;
    if (!strcmp(rows[i].key, "pump1 pump1 0.5 fuzzy"))
      assert_true(rows[i].detected <= 0.4), checked++;
  }
  assert_int_equal(checked, 2);
}

/* Seed 000's fuzzy column searched (docs/results-fuzzy-search.md): the best set-up's study, shipped
 * as a variant study the search writes, against 20 runs a cell. */
static void test_fuzzy_search_best_study_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  study_agrees_with_page("docs/results-fuzzy-search.md", "## The best set-up as `fdi mc`", NULL,
                         "configs/study/three_tank_fuzzy_best.study", 20, 56, rows);
}

/* The noise study (docs/results.md: sigma 0.5 to 3 mm, breakpoints in mm or in noise units, 100
 * runs a cell) against 20 runs; and its reading: at 3 mm of noise the breakpoints in mm fire in
 * most fault-free runs, those set from the noise in almost none. Then the noise doubling during
 * a run, against 20 runs. */
static void test_noise_study_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  /* 4 noise levels x 2 breakpoint units x 2 methods, up to the subsection */
  int n = page_agrees("docs/results.md", "## The sensor noise changes", "### The noise grows",
                      "configs/study/three_tank_noise.study", 20, 16, rows, parse_grid);
  int checked = 0;
  for (int i = 0; i < n; i++) {
    if (!strstr(rows[i].key, "noise3.sigma=3 ") || !strstr(rows[i].key, " fuzzy")) continue;
    if (strstr(rows[i].key, "eta_unit"))
      assert_true(rows[i].false_alarms <= 0.1);
    else
      assert_true(rows[i].false_alarms >= 0.8);
    checked++;
  }
  assert_int_equal(checked, 2);
  /* the noise doubling during a run (its subsection): 5 entries x 2 methods */
  page_agrees("docs/results.md", "### The noise grows during a run", NULL,
              "configs/study/three_tank_noise_step.study", 20, 10, rows, parse_grid);
}

/* The lower limit of model quality (docs/results-seed003.md, 100 runs a cell) against 20 runs,
 * and its reading: the fixed bound quiet at 0.5 % of outlet mismatch and alarming in most runs
 * at 1 %, the tracked bound quiet up to 10 % and alarming in most runs at 30 %. */
static void test_model_quality_study_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  int n = page_agrees("docs/results-seed003.md", "## The lower limit of model quality", NULL,
                      "configs/study/three_tank_model_quality.study", 20, 26, rows, parse_grid);
  static const struct {
    const char *key;
    int quiet;
  } reading[] = {{"tank.az3=0.678375 fixed_bound", 1},
                 {"tank.az3=0.68175 fixed_bound", 0},
                 {"tank.az3=0.7425 tracked_bound", 1},
                 {"tank.az3=0.6075 tracked_bound", 1},
                 {"tank.az3=0.8775 tracked_bound", 0}};
  for (size_t r = 0; r < sizeof reading / sizeof reading[0]; r++) {
    int found = 0;
    for (int i = 0; i < n; i++) {
      if (strcmp(rows[i].key, reading[r].key)) continue;
      found = 1;
      if (reading[r].quiet ? rows[i].false_alarms > 0.1 : rows[i].false_alarms < 0.8)
        fail_msg("%s: false alarms %.0f %%", rows[i].key, 100 * rows[i].false_alarms);
    }
    if (!found) fail_msg("%s: not in the study's rows", reading[r].key);
  }
}

/* The Kalman-innovation study (docs/results.md, 1000 runs a cell) against 60 runs; and the
 * page's reading of Q: a filter with Q = 0.01 follows a 2 mm bias and misses it in most runs,
 * one with Q = 1e-6 (near the parallel model) finds it in every run. */
static void test_kalman_study_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  study_agrees_with_page("docs/results.md", "## A Kalman-innovation detector beside it", NULL,
                         "configs/study/three_tank_kalman.study", 60, 22, rows);
  static char out[1 << 16];
  char cmd[1024];
  double worst[2] = {1.0, 1.0};
  const char *q[2] = {"0.01", "1e-06"};
  for (int i = 0; i < 2; i++) {
    snprintf(cmd, sizeof cmd,
             "%s/fdi mc -n 40 --set model.Q=%s configs/study/three_tank_kalman.study 2>/dev/null",
             build_dir(), q[i]);
    assert_int_equal(run_command(cmd, out, sizeof out), 0);
    int m = parse_mc(out, rows);
    for (int k = 0; k < m; k++)
      if (strstr(rows[k].key, "bias bias") &&
          (strstr(rows[k].key, " 2 ") || strstr(rows[k].key, " -2 ")))
        worst[i] = fmin(worst[i], rows[k].detected);
  }
  assert_true(worst[0] < 0.6);
  assert_true(worst[1] == 1.0);
}

/* The generalised observer scheme (docs/results.md, 1000 runs a cell) against 60 runs. */
static void test_gos_study_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  int n = study_agrees_with_page("docs/results.md", "## The generalised observer scheme", NULL,
                                 "configs/study/three_tank_gos.study", 60, 22, rows);
  for (int i = 0; i < n; i++) /* every fault isolated: the quiet observer names the sensor */
    if (strncmp(rows[i].key, "none", 4) != 0) assert_true(rows[i].isolated > 0.9);
}

/* --table8: seed 002's metrics per fault cell, the same runs as the summary: r_fa at least the
 * cell's alarms before the onset (and those plus the wrongly named detections), r_td at most its
 * detection rate, r_mf = 1 - r_td, r_ti its isolation rate, the fault-free cell's rate in the
 * last column. */
static void test_mc_table8_matches_the_summary(void **state) {
  (void)state;
  static char out[1 << 16];
  char cmd[512];
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc -n 30 --table8 configs/study/three_tank_parity.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  const char *t8 = strstr(out, "| r_fa |");
  assert_non_null(t8);
  static row rows[MAX_ROWS];
  static char summary[1 << 16];
  snprintf(summary, sizeof summary, "%.*s", (int)(t8 - out), out); /* the summary alone */
  int n = parse_mc(summary, rows);
  double fa_none = -1.0;
  for (int i = 0; i < n; i++)
    if (!strncmp(rows[i].key, "none ", 5)) fa_none = rows[i].false_alarms;
  assert_true(fa_none >= 0.0);
  int checked = 0;
  for (const char *p = strchr(t8, '\n'); p && p[1]; p = strchr(p + 1, '\n')) {
    char scen[32], block[32], value[32], method[32];
    double rfa, rmf, rtd, rti, before, other, ff;
    if (sscanf(
            p + 1,
            "| %31s | %31s | %31s | %31s | %lf | %lf | %lf | %lf | %*s | %*s | %lf | %lf | %lf |",
            scen, block, value, method, &rfa, &rmf, &rtd, &rti, &before, &other, &ff) != 11)
      continue;
    char key[160];
    snprintf(key, sizeof key, "%s %s %s %s", scen, block, value, method);
    const row *r = NULL;
    for (int i = 0; i < n; i++)
      if (!strcmp(rows[i].key, key)) r = &rows[i];
    if (!r) fail_msg("%s: in table 8, not in the summary", key);
    assert_near(ff, fa_none, 0.0006);
    assert_near(before, r->false_alarms, 0.0006);
    assert_near(rfa, before + other, 0.0011);
    assert_near(rtd, r->detected - other, 0.0011);
    assert_near(rmf, 1.0 - rtd, 0.0006);
    assert_near(rti, r->isolated, 0.0006);
    checked++;
  }
  assert_int_equal(checked, 21);
}

/* --roc: one row per value and method, each the study run with that value set: checked against
 * the plain summary with --set, and false alarms falling as the CUSUM's ARL0 grows. */
static void test_mc_roc_rows_are_the_studies(void **state) {
  (void)state;
  static char out[1 << 14], one[1 << 16];
  char cmd[512];
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc -n 20 --roc steps.arl0=300,100000 configs/study/three_tank_parity.study "
           "2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  double fa[2], det[2], iso[2];
  const char *p = strstr(out, "| 300 | parity |");
  assert_non_null(p);
  assert_int_equal(sscanf(p, "| 300 | parity | %lf | %lf | %lf |", &fa[0], &det[0], &iso[0]), 3);
  p = strstr(out, "| 100000 | parity |");
  assert_non_null(p);
  assert_int_equal(sscanf(p, "| 100000 | parity | %lf | %lf | %lf |", &fa[1], &det[1], &iso[1]), 3);
  assert_true(fa[0] > fa[1]);
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc -n 20 --set steps.arl0=300 configs/study/three_tank_parity.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, one, sizeof one), 0);
  static row rows[MAX_ROWS];
  int n = parse_mc(one, rows), faulty = 0;
  double sum = 0.0;
  for (int i = 0; i < n; i++) {
    if (!strncmp(rows[i].key, "none ", 5))
      assert_near(100.0 * rows[i].false_alarms, fa[0], 0.05);
    else
      sum += rows[i].detected, faulty++;
  }
  assert_near(100.0 * sum / faulty, det[0], 0.05);
}

/* Seed 003's model-error study (docs/results-seed003.md, 100 runs a cell) against 30 runs. */
static void test_model_error_study_agrees_with_its_page(void **state) {
  (void)state;
  char *page = read_text("docs/results-seed003.md");
  const char *section = strstr(page, "## Parity residuals under model error");
  assert_non_null(section);
  static char out[1 << 16];
  char cmd[1024];
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc -n 30 configs/study/three_tank_model_error.study 2>/dev/null", build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  static row rows[MAX_ROWS], published_rows[MAX_ROWS];
  int n = parse_mc(out, rows), np = parse_mc(section, published_rows);
  assert_int_equal(n, 8);
  assert_rows_agree(rows, n, published_rows, np, 30.0, "docs/results-seed003.md");
  free(page);
}

/* --shard I/N and --merge: three shards (run with different worker counts) merged in another
 * order give the whole run's CSV and summary byte for byte; a missing shard, a shard twice, a
 * different -n and a foreign CSV are refused with the file, line or job. */
static void test_mc_shards_merge_to_the_whole_run(void **state) {
  (void)state;
  const char *study = "configs/study/three_tank_parity.study";
  const char *b = build_dir();
  static char whole[1 << 16], merged[1 << 16], out[1 << 12];
  char cmd[2048];
  snprintf(cmd, sizeof cmd, "%s/fdi mc -n 5 --table8 -o %s/tests/mc_whole.csv %s 2>/dev/null", b, b,
           study);
  assert_int_equal(run_command(cmd, whole, sizeof whole), 0);
  for (int i = 1; i <= 3; i++) {
    snprintf(cmd, sizeof cmd,
             "%s/fdi mc -n 5 -j %d --shard %d/3 -o %s/tests/mc_shard%d.csv %s 2>/dev/null", b, i, i,
             b, i, study);
    assert_int_equal(run_command(cmd, out, sizeof out), 0);
    assert_int_equal(strlen(out), 0); /* a shard prints no summary */
  }
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc --merge -n 5 --table8 -o %s/tests/mc_merged.csv %s %s/tests/mc_shard3.csv "
           "%s/tests/mc_shard1.csv %s/tests/mc_shard2.csv",
           b, b, study, b, b, b);
  assert_int_equal(run_command(cmd, merged, sizeof merged), 0);
  assert_string_equal(merged, whole);
  char path[512];
  snprintf(path, sizeof path, "%s/tests/mc_whole.csv", b);
  char *a = read_text(path);
  snprintf(path, sizeof path, "%s/tests/mc_merged.csv", b);
  char *m = read_text(path);
  assert_string_equal(a, m);
  snprintf(path, sizeof path, "%s/tests/mc_shard1.csv", b);
  char *s1 = read_text(path);
  assert_true(strlen(s1) < strlen(a) / 2);
  static char piped[1 << 16];
  snprintf(cmd, sizeof cmd, "%s/fdi mc -n 5 -o - %s 2>/dev/null", b, study); /* -o -: stdout */
  assert_int_equal(run_command(cmd, piped, sizeof piped), 0);
  assert_string_equal(piped, a);
  free(a), free(m), free(s1);
  snprintf(path, sizeof path, "%s/tests/mc_foreign.csv", b);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs("t,h1\n0,400\n", f);
  fclose(f);
  static const struct {
    const char *args, *message;
  } bad[] = {
      {"-n 5 %s %s/tests/mc_shard1.csv %s/tests/mc_shard2.csv", "is in none of the 2 shards"},
      {"-n 5 %s %s/tests/mc_shard1.csv %s/tests/mc_shard1.csv", "mc_shard1.csv:2: job 0 method"},
      {"-n 6 %s %s/tests/mc_shard1.csv %s/tests/mc_shard2.csv", "the same -n"},
      {"-n 5 %s %s/tests/mc_shard1.csv %s/tests/mc_foreign.csv",
       "foreign.csv:1: not a CSV of fdi mc"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char args[1024];
    snprintf(args, sizeof args, bad[i].args, study, b, b);
    snprintf(cmd, sizeof cmd, "%s/fdi mc --merge %s 2>&1", b, args);
    int rc = run_command(cmd, out, sizeof out);
    /* 3, as fdi help mc documents for shards that do not make the study */
    if (rc != 3 || !strstr(out, bad[i].message))
      fail_msg("fdi mc --merge %s: exit %d, '%s' (want 3 and '%s')", args, rc, out, bad[i].message);
  }
  snprintf(cmd, sizeof cmd, "%s/fdi help mc", b);
  run_command(cmd, out, sizeof out);
  assert_non_null(strstr(out, "3 an\ninvalid study or config, and --merge's shards"));
  snprintf(cmd, sizeof cmd, "%s/fdi mc --shard 4/3 -o x.csv %s 2>&1", b, study);
  assert_int_not_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, "1 <= I <= N"));
  snprintf(cmd, sizeof cmd, "%s/fdi mc --shard 1/3 %s 2>&1", b, study);
  assert_int_not_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, "with -o FILE"));
}

/* `fdi mc --merge` of hand-made rows (the CSV's data lines) for a three-tank study of `runs`
 * runs a cell and these `scenarios`; its output in out. */
static void merge_hand_made_rows(const char *name, int runs, const char *scenarios,
                                 const char *lines, const char *options, char *out, size_t len) {
  const char *b = build_dir();
  char cwd[2048], cfg[4096], study[512], rows[512], cmd[2048];
  assert_non_null(getcwd(cwd, sizeof cwd));
  snprintf(cfg, sizeof cfg, "%s/configs/study/three_tank_study.cfg", cwd);
  snprintf(study, sizeof study, "%s/tests/%s.study", b, name);
  snprintf(rows, sizeof rows, "%s/tests/%s_rows.csv", b, name);
  write_text(study,
             "config = \"%s\";\nruns = %d;\nticks = 20;\nonset = 6.8;\n"
             "methods = ( { name = \"fuzzy\"; fault = \"isolate.FAULT\"; } );\n"
             "scenarios = ( %s );\n",
             cfg, runs, scenarios);
  write_text(rows,
             "job,scenario,block,value,fault,seed,method,detected,isolated,false_alarm,t_event,"
             "delay,isolation_delay,named\n%s",
             lines);
  snprintf(cmd, sizeof cmd, "%s/fdi mc --merge %s %s %s 2>&1", b, options, study, rows);
  assert_int_equal(run_command(cmd, out, len), 0);
}

/* The summary's "missed" counts every fault run not detected: one whose only alarm came before
 * the onset is missed (it was neither detected nor missed before). Hand-made rows, merged. */
static void test_missed_counts_a_run_whose_only_alarm_was_before_the_onset(void **state) {
  (void)state;
  static char out[1 << 14];
  /* run 1 detected at the onset; run 2 alarmed at 3.4 s, before it, and never after; run 3
   * silent */
  merge_hand_made_rows("missed", 3,
                       "{ name = \"bias\"; blocks = [\"bias1\"]; param = \"bias\"; values = "
                       "[-8.0]; }",
                       "0,bias,bias1,-8,1,1,fuzzy,1,1,0,6.8,0,0,1\n"
                       "1,bias,bias1,-8,1,2,fuzzy,0,0,1,3.4,-1,-1,0\n"
                       "2,bias,bias1,-8,1,3,fuzzy,0,0,0,-1,-1,-1,0\n",
                       "", out, sizeof out);
  /* detected 1 of 3, false alarms 1 of 3, missed 2 of 3 */
  if (!strstr(out, "| bias | bias1 | -8 | fuzzy | 33.3 | 33.3 | 33.3 | 66.7 |"))
    fail_msg("%s", out);
}

/* Table 8 as seed 002 section 6.5 defines it, on hand-made rows: five runs of one fault case
 * (detected and named right; an alarm before the onset only; detected but another fault named;
 * detected, nothing named yet; silent) and five fault-free runs, one of them alarmed. */
static void test_table8_counts_wrong_detections_per_case(void **state) {
  (void)state;
  static char out[1 << 14];
  merge_hand_made_rows("table8", 5,
                       "{ name = \"none\"; }, { name = \"bias\"; blocks = [\"bias1\"]; param = "
                       "\"bias\"; values = [-8.0]; }",
                       "0,none,-,0,0,1,fuzzy,0,0,0,-1,-1,-1,0\n"
                       "1,none,-,0,0,2,fuzzy,0,0,1,9.1,-1,-1,0\n"
                       "2,none,-,0,0,3,fuzzy,0,0,0,-1,-1,-1,0\n"
                       "3,none,-,0,0,4,fuzzy,0,0,0,-1,-1,-1,0\n"
                       "4,none,-,0,0,5,fuzzy,0,0,0,-1,-1,-1,0\n"
                       "5,bias,bias1,-8,1,1,fuzzy,1,1,0,7.8,1,2,1\n"
                       "6,bias,bias1,-8,1,2,fuzzy,0,0,1,3.4,-1,-1,0\n"
                       "7,bias,bias1,-8,1,3,fuzzy,1,0,0,11.8,5,-1,2\n"
                       "8,bias,bias1,-8,1,4,fuzzy,1,0,0,9.8,3,-1,0\n"
                       "9,bias,bias1,-8,1,5,fuzzy,0,0,0,-1,-1,-1,0\n",
                       "--table8", out, sizeof out);
  /* r_fa 2/5 (one before the onset, one naming case 2), r_mf 3/5, r_td 2/5 (runs 1 and 4), r_ti
   * 1/5; tau_md over the two correct detections (1 and 3 s: 2 s; the wrongly named one's 5 s
   * left out), tau_mi over the one isolation (2 s); the fault-free cells' 1 of 5 */
  if (!strstr(out, "| bias | bias1 | -8 | fuzzy | 0.400 | 0.600 | 0.400 | 0.200 | 2.00 | 2.00 | "
                   "0.200 | 0.200 | 0.200 |"))
    fail_msg("%s", out);
}

/* The grid study: one row per entry and method, each the study with that entry set (checked
 * against plain runs with --set), and the page's grid (100 runs) within binomial error of 20. */
static void test_grid_study_agrees_with_the_page(void **state) {
  (void)state;
  static char out[1 << 16], one[1 << 17];
  char cmd[1024];
  snprintf(cmd, sizeof cmd, "%s/fdi mc -n 20 configs/study/three_tank_grid.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  char *page = read_text("docs/results.md");
  const char *grid = strstr(page, "## The grid of seed 002's evaluations");
  assert_non_null(grid);
  int checked = 0;
  for (const char *p = strstr(grid, "\n| "); p && p[1] == '|'; p = strchr(p + 1, '\n')) {
    char method[32], setting[128];
    double fa_page, score_page, fa, det, iso;
    if (sscanf(p + 1, "| %31s | `%127[^`]` | %lf | %lf |", method, setting, &fa_page,
               &score_page) != 4)
      continue; /* the header and its rule */
    char want[256];
    snprintf(want, sizeof want, "| %s | %s | ", setting, method);
    const char *r = strstr(out, want);
    if (!r) fail_msg("grid study: no row '%s'", want);
    assert_int_equal(sscanf(r + strlen(want), "%lf | %lf | %lf", &fa, &det, &iso), 3);
    /* the page's score is false alarms + mean missed = fa + 100 - mean detected */
    double det_page = fa_page + 100.0 - score_page;
    double sd_fa = 100.0 * binomial_se(fa_page / 100, 20.0);
    double sd_det = 100.0 * binomial_se(det_page / 100, 20.0);
    if (fabs(fa - fa_page) > 4.0 * sd_fa || fabs(det - det_page) > 4.0 * sd_det)
      fail_msg("%s %s: false alarms %.1f %%, detected %.1f %% in 20 runs; the page %.1f, %.1f",
               method, setting, fa, det, fa_page, det_page);
    checked++;
  }
  free(page);
  assert_int_equal(checked, 17);
  /* one entry against the study run with --set */
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc -n 20 --set cusum.cusum_k=1 --set cusum.arl0=100000 "
           "configs/study/three_tank.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, one, sizeof one), 0);
  static row rows[MAX_ROWS];
  int n = parse_mc(one, rows), faulty = 0;
  double sum = 0.0, fa_one = -1.0;
  for (int i = 0; i < n; i++) {
    if (!strstr(rows[i].key, " cusum")) continue;
    if (!strncmp(rows[i].key, "none ", 5))
      fa_one = 100.0 * rows[i].false_alarms;
    else
      sum += rows[i].detected, faulty++;
  }
  double fa, det, iso;
  const char *r = strstr(out, "| cusum.cusum_k=1 cusum.arl0=100000 | cusum | ");
  assert_non_null(r);
  assert_int_equal(sscanf(strchr(r + 2, '|') + 10, "%lf | %lf | %lf", &fa, &det, &iso), 3);
  assert_near(fa, fa_one, 0.05);
  assert_near(det, 100.0 * sum / faulty, 0.05);
}

/* Study keys: `window = 0` counts only a decision at the onset sample (every delay 0), `set`
 * is --set in the study (the eta_max variant prints what --set est.eta_max=10 prints), and
 * malformed keys are refused with the file and line. */
static void test_study_window_and_set_keys(void **state) {
  (void)state;
  static char out[1 << 16], other[1 << 16];
  char cmd[1024];
  snprintf(cmd, sizeof cmd, "%s/fdi mc -n 10 configs/study/three_tank_onset.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  int detected = 0;
  for (const char *p = strstr(out, "\n| bias"); p; p = strstr(p + 1, "\n| ")) {
    char delay[32];
    /* | scenario | block | value | method | det | iso | fa | missed | delay | */
    const char *q = p + 1;
    for (int bar = 0; bar < 9; bar++) q = strchr(q + 1, '|');
    if (sscanf(q, "| %31s", delay) != 1) break;
    if (strcmp(delay, "-")) {
      if (strcmp(delay, "0.00")) fail_msg("window 0: a delay of %s s", delay);
      detected++;
    }
  }
  assert_true(detected > 20);
  snprintf(cmd, sizeof cmd, "%s/fdi mc -n 5 configs/study/three_tank_eta10.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc -n 5 --set est.eta_max=10 configs/study/three_tank.study 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, other, sizeof other), 0);
  assert_string_equal(out, other);
  char here[4096];
  assert_non_null(getcwd(here, sizeof here));
  static const struct {
    const char *keys, *message;
  } bad[] = {
      {"window = -1.0;", "window must be >= 0 s"},
      {"set = [\"est.eta_max\"];", ":5: setting 1 is not \"BLOCK.PARAM=VALUE\""},
      {"set = 3;", ":5: 'set' wants a list"},
      {"grid = ( [\"stat.delta=4\"], [\"nodot=1\"] );", ":5: setting 1 is not"},
  };
  char path[512];
  snprintf(path, sizeof path, "%s/tests/bad.study", build_dir());
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f,
            "config = \"%s/configs/study/three_tank_study.cfg\";\nruns = 2;\nmethods = ( { name "
            "= \"c\"; fault = \"classic_iso.FAULT\"; } );\nscenarios = ( { name = \"none\"; } "
            ");\n%s\n",
            here, bad[i].keys);
    fclose(f);
    snprintf(cmd, sizeof cmd, "%s/fdi mc %s 2>&1", build_dir(), path);
    int rc = run_command(cmd, out, sizeof out);
    if (rc == 0 || !strstr(out, bad[i].message) || !strstr(out, "bad.study"))
      fail_msg("%s: exit %d, '%s' (want '%s')", bad[i].keys, rc, out, bad[i].message);
  }
}

/* The symptom tree of docs/results-seed003.md: the whole tree study (3 s, deterministic) and
 * fdi tree --split 50 give the page's weights and counts exactly. */
static void test_tree_study_gives_its_page(void **state) {
  (void)state;
  static char out[1 << 12];
  char cmd[1024];
  const char *b = build_dir();
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc -o %s/tests/tree_runs.csv configs/study/three_tank_tree.study >/dev/null "
           "2>&1 && %s/fdi tree --split 50 -o %s/tests/tree.inc %s/tests/tree_runs.csv 2>&1",
           b, b, b, b, b);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  long full, full_ok, inc, inc_ok, sig_full, sig_inc, none, runs;
  const char *p = strstr(out, "named right: full patterns");
  assert_non_null(p);
  assert_int_equal(sscanf(p,
                          "named right: full patterns %ld of %ld (%*f %%), one symptom dropped %ld "
                          "of %ld (%*f %%); the binary signature: %ld and %ld; %ld of %ld",
                          &full_ok, &full, &inc_ok, &inc, &sig_full, &sig_inc, &none, &runs),
                   8);
  char *page = read_text("docs/results-seed003.md");
  const char *sec = strstr(page, "## The weighted symptom tree, learnt");
  assert_non_null(sec);
  char want[256];
  snprintf(want, sizeof want, "| full patterns (the runs with a symptom) | %ld | %ld (", full,
           full_ok);
  if (!strstr(sec, want)) fail_msg("page lacks '%s'", want);
  snprintf(want, sizeof want, "| %ld (", sig_full);
  assert_non_null(strstr(strstr(sec, "| full patterns"), want));
  snprintf(want, sizeof want, "| one active symptom dropped (incomplete) | %ld | %ld (", inc,
           inc_ok);
  if (!strstr(sec, want)) fail_msg("page lacks '%s'", want);
  snprintf(want, sizeof want, "| %ld (", sig_inc);
  assert_non_null(strstr(strstr(sec, "| one active symptom dropped"), want));
  snprintf(want, sizeof want, "| runs with no symptom at all | %ld of %ld |", none, runs);
  if (!strstr(sec, want)) fail_msg("page lacks '%s'", want);
  /* the weights, row by row, to the page's three decimals */
  char path[512];
  snprintf(path, sizeof path, "%s/tests/tree.inc", b);
  char *frag = read_text(path);
  const char *w = strstr(frag, "weights = [");
  assert_non_null(w);
  w += strlen("weights = [");
  const char *line = strstr(sec, "| symptom on residual 1 |");
  assert_non_null(line);
  for (int i = 0; i < 3; i++) {
    double pw[3];
    snprintf(want, sizeof want, "| symptom on residual %d | %%lf | %%lf | %%lf |", i + 1);
    line = strstr(line, "| symptom on residual");
    assert_int_equal(sscanf(line, want, &pw[0], &pw[1], &pw[2]), 3);
    line++;
    for (int j = 0; j < 3; j++) {
      char *end;
      double v = strtod(w, &end);
      assert_true(end != w);
      w = end + strspn(end, ", \n");
      assert_near(v, pw[j], 0.0005 + 1e-12);
    }
  }
  free(frag);
  free(page);
}

/* The drift table of docs/blocks/parity.md (100 seeds a cell) against 20 seeds: every cell
 * detected as the page says, the sensor named within binomial error, the mean delay within 4
 * standard errors (from the runs' own spread) of the page's range, and the false alarms. */
static void test_drift_study_agrees_with_the_parity_page(void **state) {
  (void)state;
  static char out[1 << 14];
  char cmd[1024], path[512];
  const char *b = build_dir();
  snprintf(path, sizeof path, "%s/tests/drift_runs.csv", b);
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc -n 20 -o %s configs/study/three_tank_drift.study 2>/dev/null", b, path);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  char *page = read_text("docs/blocks/parity.md");
  const char *table = strstr(page, "| drift on any one sensor |");
  assert_non_null(table);
  /* per cell (value, block): runs, detected, named, delay sum and sum of squares */
  double val[16], n[16] = {0}, det[16] = {0}, iso[16] = {0}, s1[16] = {0}, s2[16] = {0};
  int blk[16], cells = 0;
  long fa = 0, fa_runs = 0;
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  char line[512];
  assert_non_null(fgets(line, sizeof line, f)); /* header */
  while (fgets(line, sizeof line, f)) {
    char scen[32], block[32], method[32];
    double v, te, dl, il;
    int fault, seed, d, is, fal;
    if (sscanf(line, "%*d,%31[^,],%31[^,],%lf,%d,%d,%31[^,],%d,%d,%d,%lf,%lf,%lf", scen, block, &v,
               &fault, &seed, method, &d, &is, &fal, &te, &dl, &il) != 12)
      fail_msg("drift runs: '%s'", line);
    if (!strcmp(scen, "none")) {
      fa += fal, fa_runs++;
      continue;
    }
    int c;
    for (c = 0; c < cells && !(val[c] == v && blk[c] == fault); c++) {
    }
    if (c == cells) val[c] = v, blk[c] = fault, cells++;
    n[c]++, det[c] += d, iso[c] += is;
    if (d) s1[c] += dl, s2[c] += dl * dl;
  }
  fclose(f);
  assert_int_equal(cells, 15);
  for (int c = 0; c < cells; c++) {
    /* the page's row: "| 0.002 mm/s ..." or "| 0.01 mm/s, either sign" for +-0.01 */
    char key[64];
    snprintf(key, sizeof key, "| %g mm/s", fabs(val[c]));
    const char *r = strstr(table, key);
    if (!r) fail_msg("drift %g: no row on the page", val[c]);
    r = strchr(r + 1, '|');
    double pdet, piso_lo, piso_hi, dlo, dhi;
    char iso_text[32];
    assert_int_equal(sscanf(r, "| %lf | %31[^|]| %lf to %lf s |", &pdet, iso_text, &dlo, &dhi), 4);
    if (sscanf(iso_text, "%lf to %lf", &piso_lo, &piso_hi) != 2) piso_lo = piso_hi = atof(iso_text);
    double got_det = det[c] / n[c], got_iso = iso[c] / n[c];
    double sd_det = binomial_se(pdet / 100, n[c]);
    double sd_iso = binomial_se(piso_lo / 100, n[c]);
    if (fabs(got_det - pdet / 100) > 4 * sd_det || got_iso < piso_lo / 100 - 4 * sd_iso ||
        got_iso > piso_hi / 100 + 4 * sd_iso)
      fail_msg("drift %g on h%d: detected %.0f %%, named %.0f %% in %.0f runs; page %g, %s", val[c],
               blk[c], 100 * got_det, 100 * got_iso, n[c], pdet, iso_text);
    double mean = s1[c] / det[c], sd = sqrt(fmax(s2[c] / det[c] - mean * mean, 0.0));
    double se = sd / sqrt(det[c]);
    if (mean < dlo - 0.5 - 4 * se || mean > dhi + 0.5 + 4 * se)
      fail_msg("drift %g on h%d: mean delay %.1f s (se %.1f) in 20 runs; page %g to %g s", val[c],
               blk[c], mean, se, dlo, dhi);
  }
  double pfa;
  const char *q = strstr(page, "Fault-free runs of the same 1000 samples: ");
  assert_non_null(q);
  assert_int_equal(sscanf(q, "Fault-free runs of the same 1000 samples: %lf %%", &pfa), 1);
  double sd = binomial_se(pfa / 100, (double)fa_runs);
  if (fabs((double)fa / fa_runs - pfa / 100) > 4 * sd)
    fail_msg("drift study: %ld false alarms in %ld runs; the page %g %%", fa, fa_runs, pfa);
  free(page);
}

/* The variant studies of seed 000's unstated assumptions ("Which assumption leaves which gap" on
 * docs/results.md, 100 runs a cell) against 20 runs each: every bias cell of the classical and
 * fuzzy tests within binomial error of the page's detailed table. */
static void test_variant_studies_agree_with_the_page(void **state) {
  (void)state;
  static const char *const variant[] = {"onset", "eta10", "symmetric", "switch", "positive"};
  char *page = read_text("docs/results.md");
  const char *table = strstr(page, "| method | sensor | beta | paper | shipped | onset only |");
  assert_non_null(table);
  static char out[1 << 17];
  static row rows[MAX_ROWS];
  int checked = 0;
  for (int v = 0; v < 5; v++) {
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s/fdi mc -n 20 configs/study/three_tank_%s.study 2>/dev/null",
             build_dir(), variant[v]);
    assert_int_equal(run_command(cmd, out, sizeof out), 0);
    int n = parse_mc(out, rows);
    for (const char *p = strstr(table, "\n| "); p && p[1] == '|'; p = strchr(p + 1, '\n')) {
      char method[32];
      int sensor, beta;
      double col[7];
      if (sscanf(p + 1, "| %31s | h%d | %d | %*d | %lf | %lf | %lf | %lf | %lf | %lf |", method,
                 &sensor, &beta, &col[0], &col[1], &col[2], &col[3], &col[4], &col[5]) != 9)
        continue;
      char key[160];
      snprintf(key, sizeof key, "bias bias%d %d %s", sensor, v == 4 ? beta : -beta, method);
      const row *r = NULL;
      for (int i = 0; i < n; i++)
        if (!strcmp(rows[i].key, key)) r = &rows[i];
      if (!r) fail_msg("%s: no cell %s", variant[v], key);
      double want = col[v + 1] / 100.0;
      double sd = binomial_se(want, 20.0);
      if (fabs(r->detected - want) > 4.0 * sd)
        fail_msg("%s %s: detected %.0f %% in 20 runs, the page %.0f %%", variant[v], key,
                 100 * r->detected, 100 * want);
      checked++;
    }
  }
  free(page);
  assert_int_equal(checked, 5 * 30);
}

/* Seed 002's table 1 (docs/results-diesel.md): scripts/diesel-fmea.sh's rows are on the page as
 * it prints them, for the TVA loop closed and open; closed, the table is the paper's row by row
 * (case 1 on y, case 2 on u4, case 3 on u6), open, case 3 falls on y instead. */
static void diesel_table1(const char *variant, const char *page_table, const int want[7][3]) {
  static char out[1 << 13];
  char cmd[1024];
  snprintf(cmd, sizeof cmd, "scripts/diesel-fmea.sh %s %s/fdi 2>&1", variant, build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  static const char *const names[7] = {"u1", "u2", "u3", "u4", "u5", "u6", "y"};
  for (int i = 0; i < 7; i++) {
    char start[32];
    snprintf(start, sizeof start, "| %s.OUT |", names[i]);
    const char *line = strstr(out, start);
    if (!line) fail_msg("%s: no row %s in\n%s", variant, start, out);
    char text[256];
    snprintf(text, sizeof text, "%.*s", (int)(strchr(line, '\n') - line), line);
    if (!strstr(page_table, text)) fail_msg("%s: '%s' is not on the page", variant, text);
    int bit[3];
    if (sscanf(text, "| %*s | %*s | %d | %*s | %d | %*s | %d |", &bit[0], &bit[1], &bit[2]) != 3)
      fail_msg("%s", text);
    for (int c = 0; c < 3; c++)
      if (bit[c] != want[i][c])
        fail_msg("%s: %s, case %d: %d, want %d", variant, names[i], c + 1, bit[c], want[i][c]);
  }
}

static void test_diesel_table1_agrees_with_the_page_and_the_paper(void **state) {
  (void)state;
  char *page = read_text("docs/results-diesel.md");
  const char *section = page_section(page, "docs/results-diesel.md", "## Table 1", NULL);
  /* the paper's table 1: rows u1..u6, y; columns cases 1..3 */
  static const int paper[7][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 1, 0},
                                  {0, 0, 0}, {0, 0, 1}, {1, 0, 0}};
  static const int open[7][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 1, 0},
                                 {0, 0, 0}, {0, 0, 0}, {1, 0, 1}};
  diesel_table1("", section, paper);
  diesel_table1("--variant open_loop", section, open);
  free(page);
}

/* Seed 002's table 5 (docs/results-diesel.md): scripts/diesel-frisch.py's rows, from cycles it
 * records afresh, are on the page as it prints them (with the OpenBLAS kernels it names, as the
 * page's noise-free floor moves with them); and the noise the scheme finds for the
 * output and u1..u4 is within 1 point of the noise injected (u5 and u6 are the page's gap). */
static void test_diesel_table5_agrees_with_the_page(void **state) {
  (void)state;
  static char out[1 << 13];
  char cmd[1024];
  snprintf(cmd, sizeof cmd,
           "rm -rf %s/tests/frisch_diesel && scripts/diesel-frisch.py --fdi %s/fdi --data "
           "%s/tests/frisch_diesel 2>&1",
           build_dir(), build_dir(), build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  char *page = read_text("docs/results-diesel.md");
  const char *table = page_section(page, "docs/results-diesel.md", "## Table 5", NULL);
  int rows = 0;
  for (const char *p = strstr(out, "\n| "); p; p = strstr(p + 1, "\n| ")) {
    char text[512];
    const char *e = strchr(p + 1, '\n');
    snprintf(text, sizeof text, "%.*s", (int)(e ? e - p - 1 : (long)strlen(p + 1)), p + 1);
    if (text[2] == '-') continue; /* the rule */
    if (!strstr(table, text)) fail_msg("'%s' is not on the page's table 5", text);
    char name[64];
    double injected, r2 = -1.0, r3 = -1.0;
    if (sscanf(text, "| %63[^|] | %*s %% | %lf |", name, &injected) == 2) {
      const char *c = strchr(strchr(strchr(text + 1, '|') + 1, '|') + 1, '|') + 1;
      sscanf(c, " %lf", &r2);
      c = strchr(c, '|') + 1;
      sscanf(c, " %lf", &r3);
      double est = r2 >= 0.0 ? r2 : r3;
      if (strncmp(name, "u5", 2) && strncmp(name, "u6", 2) && fabs(est - injected) > 1.0)
        fail_msg("%s: %.2f %% estimated, %.2f %% injected", name, est, injected);
      rows++;
    }
  }
  assert_int_equal(rows, 7);
  free(page);
}

/* The detectability bound of docs/results-diesel.md (20 drive cycles) against 6: the smallest
 * detectable rates of cases 1 and 3 by the run's end within 25 % of the page's (measured: 2.09
 * against 1.93 %/h, 129 against 133 %/h). */
static void test_diesel_bound_agrees_with_its_page(void **state) {
  (void)state;
  if (system("/usr/bin/python3 -c 'import numpy, scipy' 2> /dev/null") != 0) skip();
  char *page = read_text("docs/results-diesel.md");
  const char *section = strstr(page, "## The detectability bound");
  assert_non_null(section);
  static const char *const cases[2][2] = {{"case1", "case1:fouling.rate=-2"},
                                          {"case3", "case3:tva_wear.rate=150"}};
  for (int c = 0; c < 2; c++) {
    char want[64], cmd[1024];
    static char out[1 << 13];
    snprintf(want, sizeof want, "| %s | 1300 | ", cases[c][0]);
    const char *line = strstr(section, want);
    assert_non_null(line);
    double published = atof(line + strlen(want));
    snprintf(cmd, sizeof cmd,
             "scripts/detectability.py --fdi %s/fdi --config configs/diesel/diesel_bank.cfg "
             "--residuals r1.R,r2.R,r3.R --onset 850 --case %s --horizon 1300 --cycles 6 2>&1",
             build_dir(), cases[c][1]);
    assert_int_equal(run_command(cmd, out, sizeof out), 0);
    const char *got = strstr(out, want);
    if (!got) fail_msg("%s", out);
    double rate = atof(got + strlen(want));
    if (fabs(rate - published) > 0.25 * fabs(published))
      fail_msg("%s: %g in 6 cycles, %g on the page", cases[c][0], rate, published);
  }
  /* Case 2's gap: fault-free, r2 moves along the fault's own signature far more than the noise
   * model allows (kappa, the column after the signature before the onset: about 250 on the
   * page, 1 if the model held). */
  char cmd[1024];
  static char out[1 << 13];
  snprintf(cmd, sizeof cmd,
           "scripts/detectability.py --fdi %s/fdi --config configs/diesel/diesel_bank.cfg "
           "--residuals r1.R,r2.R,r3.R --onset 850 --case case2:oil_decal.rate=5 --horizon 1300 "
           "--cycles 6 2>&1",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  const char *line = strstr(out, "| case2 | 1300 | ");
  if (!line) fail_msg("%s", out);
  double col[9] = {0};
  const char *p = line;
  for (int i = 0; i < 9 && (p = strchr(p + 1, '|')) != NULL; i++) col[i] = atof(p + 1);
  if (!(col[6] > 20.0)) fail_msg("case 2's kappa is %g in 6 cycles: %s", col[6], line);
  free(page);
}

/* The rate sweeps of docs/results-diesel.md (40 drive cycles a cell), the TVA loop closed and
 * open, against 8 cycles: detected, isolated and false alarms within 4 binomial standard errors
 * in every cell. */
static void test_diesel_rate_sweep_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  study_agrees_with_page("docs/results-diesel.md", "## How small a fault: the rate sweep", NULL,
                         "configs/study/diesel_rates.study", 8, 13, rows);
  study_agrees_with_page("docs/results-diesel.md", "## The rate sweep with the TVA open loop", NULL,
                         "configs/study/diesel_rates_open_loop.study", 8, 11, rows);
}

/* The likelihood-ratio test of docs/results-diesel.md beside the bank's level thresholds, in the
 * same cycles: its rate sweep (40 cycles a cell) against 6 cycles and its table 8 (500 cycles a
 * cell) against 12, detected, isolated and false alarms within 4 binomial standard errors in
 * every cell of both methods. */
static void test_diesel_glr_agrees_with_its_page(void **state) {
  (void)state;
  static row rows[MAX_ROWS];
  study_agrees_with_page("docs/results-diesel.md", "## Nearer the bound", NULL,
                         "configs/study/diesel_glr_rates.study", 6, 28, rows);
  study_agrees_with_page("docs/results-diesel.md", "## Table 8 for the likelihood-ratio test",
                         "In the paper's terms", "configs/study/diesel_glr.study", 12, 8, rows);
}

/* bench/parity_study_numpy.py, the parity study written again in numpy (bench/ compares its
 * speed with fdi mc's): an independent implementation of the protocol (plant, LQ loop, noise,
 * faults, parity residual, CUSUMs, isolation, the judging of first events) agrees with fdi mc
 * cell by cell within the sampling error (detections and false alarms within 4 standard
 * deviations of the difference of two binomial counts, mean delays within 4 standard errors),
 * and the same comparison catches a changed CUSUM (arl0 2000 instead of 200 000: earlier
 * detections, false alarms). */
static void test_numpy_parity_study_agrees_with_fdi_mc(void **state) {
  (void)state;
  const char *b = build_dir(), *study = "configs/study/three_tank_parity.study";
  static char out[1 << 14];
  char cmd[1024];
  const char *sets[2] = {"", "--set steps.arl0=2000"};
  for (int changed = 0; changed < 2; changed++) {
    snprintf(cmd, sizeof cmd, "%s/fdi mc -n 50 %s -o %s/tests/numpy_runs.csv %s > /dev/null 2>&1",
             b, sets[changed], b, study);
    assert_int_equal(run_command(cmd, out, sizeof out), 0);
    snprintf(cmd, sizeof cmd,
             "bench/parity_study_numpy.py -n 50 --all --compare %s/tests/numpy_runs.csv 2>&1", b);
    int rc = run_command(cmd, out, sizeof out);
    const char *last = strstr(out, "compare: ");
    if (!last) fail_msg("%s: %s", cmd, out);
    print_message("%s%s", changed ? "with arl0 = 2000: " : "", last);
    if (!changed && rc != 0) fail_msg("numpy and fdi mc disagree:\n%s", out);
    if (changed && rc == 0) fail_msg("a changed CUSUM was not noticed:\n%s", out);
  }
  assert_non_null(strstr(out, "DIFFERS"));
}

/* Two groups: the mechanics of fdi mc and the study files (make test), and the results pages
 * rerun from the shipped studies (`test_study --pages`, make check-pages, which CI runs after
 * make test): minutes of Monte-Carlo runs, kept out of the quick suite, not out of CI. */
int main(int argc, char **argv) {
  const struct CMUnitTest quick[] = {
      cmocka_unit_test(test_the_study_theta0_comes_from_the_run_it_names),
      cmocka_unit_test(test_mc_prints_wilson_intervals),
      cmocka_unit_test(test_mc_alarm_load_per_run_and_per_cell),
      cmocka_unit_test(test_mc_csv_quotes_a_string_setting),
      cmocka_unit_test(test_mc_table8_matches_the_summary),
      cmocka_unit_test(test_table8_counts_wrong_detections_per_case),
      cmocka_unit_test(test_mc_roc_rows_are_the_studies),
      cmocka_unit_test(test_mc_shards_merge_to_the_whole_run),
      cmocka_unit_test(test_missed_counts_a_run_whose_only_alarm_was_before_the_onset),
      cmocka_unit_test(test_study_window_and_set_keys),
      cmocka_unit_test(test_numpy_parity_study_agrees_with_fdi_mc),
  };
  const struct CMUnitTest pages[] = {
      cmocka_unit_test(test_small_study_agrees_with_the_published_one),
      cmocka_unit_test(test_diesel_study_agrees_with_its_page),
      cmocka_unit_test(test_diesel_kalman_study_agrees_with_its_page),
      cmocka_unit_test(test_vehicle_studies_agree_with_their_page),
      cmocka_unit_test(test_parity_study_agrees_with_its_page),
      cmocka_unit_test(test_kalman_study_agrees_with_its_page),
      cmocka_unit_test(test_noise_study_agrees_with_its_page),
      cmocka_unit_test(test_actuator_study_agrees_with_its_page),
      cmocka_unit_test(test_fuzzy_search_best_study_agrees_with_its_page),
      cmocka_unit_test(test_gos_study_agrees_with_its_page),
      cmocka_unit_test(test_model_error_study_agrees_with_its_page),
      cmocka_unit_test(test_grid_study_agrees_with_the_page),
      cmocka_unit_test(test_tree_study_gives_its_page),
      cmocka_unit_test(test_drift_study_agrees_with_the_parity_page),
      cmocka_unit_test(test_variant_studies_agree_with_the_page),
      cmocka_unit_test(test_diesel_rate_sweep_agrees_with_its_page),
      cmocka_unit_test(test_diesel_glr_agrees_with_its_page),
      cmocka_unit_test(test_model_quality_study_agrees_with_its_page),
      cmocka_unit_test(test_diesel_table1_agrees_with_the_page_and_the_paper),
      cmocka_unit_test(test_diesel_table5_agrees_with_the_page),
      cmocka_unit_test(test_diesel_bound_agrees_with_its_page),
  };
  if (argc > 1 && strcmp(argv[1], "--pages") == 0)
    return cmocka_run_group_tests_name("study pages", pages, NULL, NULL);
  if (argc > 1) {
    fprintf(stderr, "usage: test_study [--pages]\n");
    return 2;
  }
  return cmocka_run_group_tests_name("study", quick, NULL, NULL);
}
