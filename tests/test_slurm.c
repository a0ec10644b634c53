/* A study spread over a real Slurm (docs/cli.md, "Spreading a study over machines"): a private
 * one-node cluster (munged, slurmctld, slurmd, started and stopped by scripts/slurm-study.sh),
 * an array job of `fdi mc --shard I/N` tasks and a merge job that waits for them (afterok). The
 * merge's summary (with table 8) and CSV are the whole run's byte for byte. Skipped when Slurm is
 * not installed (scripts/install-deps.sh installs slurm-wlm) or the test does not run as root
 * (slurmd launches the jobs). */
#include <stdlib.h>
#include <string.h>

#include "support.h"

static void run_on_slurm(const char *study, int shards, int runs, const char *table8) {
  const char *b = build_dir();
  static char whole[1 << 16], out[1 << 14];
  char cmd[2048], work[512], path[640];
  snprintf(work, sizeof work, "%s/tests/slurm_%d", b, shards);
  snprintf(cmd, sizeof cmd, "scripts/slurm-study.sh %s/fdi %s %d %d %s '%s' 2>&1", b, study, shards,
           runs, work, table8);
  int rc = run_command(cmd, out, sizeof out);
  if (rc == 77) {
    print_message("%s", out);
    skip();
  }
  if (rc != 0) fail_msg("%s: exit %d:\n%s", cmd, rc, out);
  print_message("%s", out);

  snprintf(cmd, sizeof cmd, "%s/fdi mc -n %d %s -o %s/whole.csv %s 2>/dev/null", b, runs, table8,
           work, study);
  assert_int_equal(run_command(cmd, whole, sizeof whole), 0);
  assert_true(strlen(whole) > 100);
  snprintf(path, sizeof path, "%s/summary.md", work);
  char *merged = read_text(path);
  assert_string_equal(merged, whole);
  free(merged);
  snprintf(path, sizeof path, "%s/runs.csv", work);
  char *csv = read_text(path);
  snprintf(path, sizeof path, "%s/whole.csv", work);
  char *csv_whole = read_text(path);
  assert_true(strlen(csv_whole) > 100);
  assert_string_equal(csv, csv_whole);
  free(csv), free(csv_whole);
  /* every shard ran as a task of the array job (its own log), and the merge after them */
  for (int i = 1; i <= shards; i++) {
    snprintf(path, sizeof path, "%s/job/shard-%d.log", work, i);
    free(read_text(path));
  }
  assert_non_null(strstr(out, "merge job"));
}

/* The parity study of the docs' example in 5 shards of 4 runs a cell, with seed 002's table 8
 * after the summary: a cell has fewer runs than there are shards, so some shards hold none of
 * it. */
static void test_slurm_array_and_merge_give_the_whole_run(void **state) {
  (void)state;
  run_on_slurm("configs/study/three_tank_parity.study", 5, 4, "--table8");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_slurm_array_and_merge_give_the_whole_run),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
