/*
 * test_symptom_learning.c - seed 003 figure 6, learnt: `fdi tree` against hand counts on a
 * per-run CSV written here (weights, the full and incomplete patterns named right, one row per
 * run whatever the number of methods, --split), the tree it writes loaded into a symptom_tree
 * block that names the same fault for every pattern, errors named; and `fdi mc` recording a
 * study's symptoms per run.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "support.h"

/* Runs of 2 faults over 3 symptoms, each run twice (two methods), seeds 1..4:
 *   fault 1: S1 S2 (seeds 1, 2), S1 (3), S1 S3 (4)      -> W_.1 = 1, 0.5, 0.25
 *   fault 2: S2 S3 (1, 2, 3), none (4)                  -> W_.2 = 0, 0.75, 0.75
 * and a fault-free run with S3 (ignored). */
static const char *write_runs(const char *name) {
  static char path[512];
  snprintf(path, sizeof path, "%s/%s", build_dir(), name);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "job,scenario,block,value,fault,seed,method,detected,isolated,false_alarm,t_event,"
             "delay,isolation_delay,named,symptom_1,symptom_2,symptom_3\n");
  const int rows[][5] = {{1, 1, 1, 1, 0}, {1, 2, 1, 1, 0}, {1, 3, 1, 0, 0},
                         {1, 4, 1, 0, 1}, {2, 1, 0, 1, 1}, {2, 2, 0, 1, 1},
                         {2, 3, 0, 1, 1}, {2, 4, 0, 0, 0}, {0, 1, 0, 0, 1}};
  for (int r = 0; r < 9; r++)
    for (int m = 0; m < 2; m++)
      fprintf(f, "%d,s,b,1,%d,%d,m%d,1,1,0,1,1,1,1,%d,%d,%d\n", r, rows[r][0], rows[r][1], m,
              rows[r][2], rows[r][3], rows[r][4]);
  fclose(f);
  return path;
}

static void test_weights_and_ranking_by_hand(void **state) {
  (void)state;
  const char *runs = write_runs("tree_runs.csv"), *dir = build_dir();
  char cmd[2048], out[4096], path[512];
  snprintf(path, sizeof path, "%s/tree.inc", dir);
  snprintf(cmd, sizeof cmd, "%s/fdi tree -o %s %s 2>&1", dir, path, runs);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  /* Judged on the same runs: full patterns of fault 1 (S1 S2) x2 -> F1 (1.5 vs 0.75), (S1) -> F1,
   * (S1 S3) -> F1 (1.25 vs 0.75): 4 of 4; fault 2 (S2 S3) x3 -> F2 (1.5 vs 0.75): 3 of 3.
   * Dropped: (S1 S2) -> S2 alone -> F2, wrong; S1 alone -> F1 (x2: 2 of 4); (S1 S3) -> S3 -> F2
   * wrong, S1 -> F1 (1 of 2); (S2 S3) -> S3 -> F2, S2 -> F2 (x3: 6 of 6). */
  assert_non_null(strstr(out, "full patterns 7 of 7"));
  assert_non_null(strstr(out, "one symptom dropped 9 of 12"));
  assert_non_null(strstr(out, "1 of 8 runs without a symptom"));
  char *frag = read_text(path);
  const char *w = strstr(frag, "weights = [");
  assert_non_null(w);
  double W[6];
  assert_int_equal(sscanf(w, "weights = [ %lf, %lf, %lf, %lf, %lf, %lf", &W[0], &W[1], &W[2], &W[3],
                          &W[4], &W[5]),
                   6);
  const double want[6] = {1.0, 0.0, 0.5, 0.75, 0.25, 0.75};
  for (int i = 0; i < 6; i++) assert_near(W[i], want[i], 1e-15);
  free(frag);
  /* the tool's ranking is the block's: every pattern through a symptom_tree with these weights */
  snprintf(path, sizeof path, "%s/tree_check.cfg", dir);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "blocks = ( { name = \"s\"; type = \"input\"; width = 3; },\n"
             "  { name = \"rank\"; type = \"symptom_tree\";\n@include \"tree.inc\"\n  } );\n"
             "connections = [ \"s.OUT -> rank.S\" ];\n"
             "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"s\", \"rank\"]; } );\n");
  fclose(f);
  fdi_engine *e = load_file_ok(path, NULL);
  fdi_ref s = ref_of(e, "s.OUT");
  const int best[8] = {0, 1, 2, 1, 2, 1, 2, 1}; /* by hand, pattern bits S1 S2 S3 */
  for (int p = 0; p < 8; p++) {
    for (int i = 0; i < 3; i++) {
      fdi_ref r = s;
      r.element = i;
      assert_int_equal(fdi_engine_write(e, r, (p >> i) & 1, FDI_GOOD), FDI_OK);
    }
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_near(value_of(e, "rank.BEST"), best[p], 0.0);
  }
  fdi_engine_free(e);
  /* --split 2: learn from seeds 1-2 (F1: S1 S2 twice, F2: S2 S3 twice), judge seeds 3-4 */
  snprintf(cmd, sizeof cmd, "%s/fdi tree --split 2 -o /dev/null %s 2>&1", dir, runs);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, "full patterns 3 of 3")); /* (S1), (S1 S3), (S2 S3) */
  assert_non_null(strstr(out, "1 of 4 runs without a symptom"));
}

static void test_errors_are_named(void **state) {
  (void)state;
  const char *dir = build_dir();
  char cmd[2048], out[4096];
  snprintf(cmd, sizeof cmd,
           "printf 'job,fault,seed\\n0,1,1\\n' > %s/tree_nosym.csv && %s/fdi tree "
           "%s/tree_nosym.csv 2>&1",
           dir, dir, dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "no symptom_ columns"));
  /* a fault with no run: its weights would be unknown */
  snprintf(cmd, sizeof cmd,
           "printf 'job,fault,seed,symptom_1\\n0,2,1,1\\n' > %s/tree_gap.csv && %s/fdi tree "
           "%s/tree_gap.csv 2>&1",
           dir, dir, dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "no run of fault 1"));
  snprintf(cmd, sizeof cmd, "%s/fdi tree --split 2 --test x.csv y.csv 2>&1", dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 2);
}

/* fdi mc records the study's symptoms: one 0/1 column per element, after the onset. */
static void test_mc_records_symptoms(void **state) {
  (void)state;
  const char *dir = build_dir();
  char cmd[4096], out[8192], path[512];
  char cwd[1024];
  assert_non_null(getcwd(cwd, sizeof cwd)); /* the study names its config from its own folder */
  snprintf(path, sizeof path, "%s/tree_small.study", dir);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f,
          "config = \"%s/configs/study/three_tank_study.cfg\";\nruns = 3;\nticks = 60;\n"
          "onset = 6.8;\nsymptoms = \"cusum.SYMPTOM\";\n"
          "methods = ( { name = \"cusum\"; fault = \"cusum_iso.FAULT\"; } );\n"
          "scenarios = ( { name = \"bias\"; blocks = [\"bias1\"]; param = \"bias\";"
          " values = [-20.0]; } );\n",
          cwd);
  fclose(f);
  snprintf(cmd, sizeof cmd,
           "%s/fdi mc -o %s/tree_small.csv %s > /dev/null 2>&1 && cat "
           "%s/tree_small.csv",
           dir, dir, path, dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, ",isolation_delay,named,symptom_1,symptom_2,symptom_3\n"));
  /* a 20 mm bias on h1: its symptom in every run */
  int rows = 0;
  for (char *line = strchr(out, '\n'); line && line[1]; line = strchr(line + 1, '\n')) {
    int s1 = -1;
    const char *last = line + 1;
    for (int c = 0; c < 14; c++) last = strchr(last, ',') + 1;
    assert_int_equal(sscanf(last, "%d", &s1), 1);
    assert_int_equal(s1, 1);
    rows++;
  }
  assert_int_equal(rows, 3);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_weights_and_ranking_by_hand),
      cmocka_unit_test(test_errors_are_named),
      cmocka_unit_test(test_mc_records_symptoms),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
