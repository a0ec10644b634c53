/*
 * test_snapshot.c - warm restarts: every shipped config run 2000 ticks (or its length) with a
 * snapshot halfway, and a fresh engine restored from it, run the second half: every recorded
 * signal identical to the last bit (estimators, integrators, alarm states, CUSUM sums, plants'
 * integrators as they were); across two processes by `fdi sim --snapshot / --restore`; and every
 * snapshot that does not fit refused with the reason.
 */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/sim.h"
#include "support.h"

static fdi_engine *load(const char *path, char *err, size_t len) {
  fdi_load_options o = {.add_types = fdi_sim_add_types};
  return fdi_engine_load(path, &o, err, len);
}

/* Every signal the config records, or every block's first output when it records none. */
static int signals(fdi_engine *e, fdi_ref *refs, int cap) {
  int n = 0;
  for (int i = 0; i < fdi_engine_record_count(e) && n < cap; i++) {
    fdi_ref r;
    if (fdi_engine_find(e, fdi_engine_record_name(e, i), &r) != FDI_OK) continue;
    int w = strchr(fdi_engine_record_name(e, i), '[') ? 1 : fdi_engine_port_width(e, r);
    for (int j = 0; j < w && n < cap; j++) refs[n] = r, refs[n++].element = w > 1 ? j : r.element;
  }
  return n;
}

/* The run of path for `ticks` ticks, a snapshot after `half` of them into snap; the recorded
 * signals of the second half into rec (ticks - half rows of n). */
static int run_saving(const char *path, long ticks, long half, FILE *snap, double *rec, int *n) {
  char err[FDI_ERR_LEN];
  fdi_engine *e = load(path, err, sizeof err);
  if (!e) return -1;
  fdi_ref refs[256];
  *n = signals(e, refs, 256);
  for (long k = 0; k < ticks; k++) {
    if (k == half) {
      fdi_status st = fdi_engine_snapshot(e, snap, err, sizeof err);
      if (st != FDI_OK) fail_msg("%s: snapshot: %s", path, err);
    }
    if (fdi_engine_tick(e) != FDI_OK) fail_msg("%s: %s", path, fdi_engine_error(e));
    for (int i = 0; k >= half && i < *n; i++)
      rec[(k - half) * *n + i] = fdi_engine_read(e, refs[i]).v;
  }
  fdi_engine_free(e);
  return 0;
}

/* The shipped configs (configs/ and configs/diesel/), their paths into path, their number
 * returned. */
enum { MAX_CONFIGS = 64 };
static int shipped_configs(char path[][512]) {
  const char *dirs[] = {"configs", "configs/diesel"};
  int n = 0;
  for (int d = 0; d < 2; d++) {
    DIR *dir = opendir(dirs[d]);
    assert_non_null(dir);
    struct dirent *ent;
    while ((ent = readdir(dir)) && n < MAX_CONFIGS) {
      size_t l = strlen(ent->d_name);
      if (l >= 5 && strcmp(ent->d_name + l - 4, ".cfg") == 0)
        snprintf(path[n++], 512, "%s/%s", dirs[d], ent->d_name);
    }
    closedir(dir);
  }
  return n;
}

static void test_every_config_restarts_warm(void **state) {
  (void)state;
  static double a[2000 * 256], b[2000 * 256];
  int tested = 0, with_plant = 0;
  static char paths[MAX_CONFIGS][512];
  int n_paths = shipped_configs(paths);
  for (int c = 0; c < n_paths; c++) {
    const char *path = paths[c];
    char err[FDI_ERR_LEN];
    fdi_engine *e = load(path, err, sizeof err);
    if (!e) fail_msg("%s: %s", path, err);
    long ticks = (long)fdi_engine_sim_ticks(e);
    int plants = 0;
    for (int i = 0; i < fdi_engine_block_count(e); i++)
      plants += fdi_engine_block_type(e, i)->plant != NULL;
    fdi_engine_free(e);
    if (ticks <= 1) continue; /* a live diagram: its inputs come from a plant process */
    if (ticks > 2000) ticks = 2000;
    long half = ticks / 2;
    FILE *snap = tmpfile();
    assert_non_null(snap);
    int n = 0, m = 0;
    assert_int_equal(run_saving(path, ticks, half, snap, a, &n), 0);
    rewind(snap);
    e = load(path, err, sizeof err);
    assert_non_null(e);
    fdi_ref refs[256];
    m = signals(e, refs, 256);
    assert_int_equal(m, n);
    if (fdi_engine_restore(e, snap, err, sizeof err) != FDI_OK) fail_msg("%s: %s", path, err);
    fclose(snap);
    assert_near(fdi_engine_time(e), half * fdi_engine_base_tick(e), 1e-9 * half);
    for (long k = half; k < ticks; k++) {
      if (fdi_engine_tick(e) != FDI_OK) fail_msg("%s: %s", path, fdi_engine_error(e));
      for (int i = 0; i < n; i++) b[(k - half) * n + i] = fdi_engine_read(e, refs[i]).v;
    }
    fdi_engine_free(e);
    for (long r = 0; r < (ticks - half) * n; r++)
      if (memcmp(&a[r], &b[r], sizeof(double)) != 0)
        fail_msg("%s: tick %ld, signal %ld: %.17g saved, %.17g restored", path, half + r / n, r % n,
                 a[r], b[r]);
    tested++, with_plant += plants > 0;
  }
  print_message("%d configs (%d with plants) identical after a warm restart\n", tested, with_plant);
  assert_true(tested >= 20 && with_plant >= 10);
}

/* The run of path with seed `seed` for `ticks` ticks, its recorded signals into rec (their number
 * returned); `reuse` (not NULL): on that engine, drawn again with the seed (fdi_engine_reseed)
 * instead of a fresh load, after a run of its own. */
static int run_seeded(const char *path, fdi_engine *reuse, uint64_t seed, long ticks, double *rec) {
  char err[FDI_ERR_LEN];
  fdi_load_options o = {.add_types = fdi_sim_add_types, .use_seed = 1, .seed = seed};
  fdi_engine *e = reuse;
  if (e)
    fdi_engine_reseed(e, seed);
  else if (!(e = fdi_engine_load(path, &o, err, sizeof err)))
    fail_msg("%s: %s", path, err);
  fdi_ref refs[256];
  int n = signals(e, refs, 256);
  for (long k = 0; k < ticks; k++) {
    if (fdi_engine_tick(e) != FDI_OK) fail_msg("%s: %s", path, fdi_engine_error(e));
    for (int i = 0; i < n; i++) rec[k * n + i] = fdi_engine_read(e, refs[i]).v;
  }
  if (!reuse) fdi_engine_free(e);
  return n;
}

/* fdi mc reuses a cell's engine from run to run (fdi_engine_reseed): on every shipped config, an
 * engine that ran with seed 3 and was drawn again with seed 7 makes seed 7's run of a fresh load,
 * every recorded signal to the last bit. (Snapshots are not compared: a block's state holds
 * addresses, which differ between engines.) */
static void test_every_config_reseeds_as_a_fresh_load(void **state) {
  (void)state;
  static double a[600 * 256], b[600 * 256], c[600 * 256];
  int tested = 0, seeded = 0;
  static char paths[MAX_CONFIGS][512];
  int n_paths = shipped_configs(paths);
  for (int k = 0; k < n_paths; k++) {
    const char *path = paths[k];
    char err[FDI_ERR_LEN];
    fdi_load_options o = {.add_types = fdi_sim_add_types, .use_seed = 1, .seed = 3};
    fdi_engine *e = fdi_engine_load(path, &o, err, sizeof err);
    if (!e) fail_msg("%s: %s", path, err);
    long ticks = (long)fdi_engine_sim_ticks(e);
    if (ticks <= 1) { /* a live diagram: its inputs come from a plant process */
      fdi_engine_free(e);
      continue;
    }
    if (ticks > 600) ticks = 600;
    run_seeded(path, e, 3, ticks, c); /* seed 3's run, on the engine to be reused */
    int n_sig = run_seeded(path, NULL, 7, ticks, a);
    assert_int_equal(run_seeded(path, e, 7, ticks, b), n_sig);
    fdi_engine_free(e);
    for (long r = 0; r < ticks * n_sig; r++)
      if (memcmp(&a[r], &b[r], sizeof(double)) != 0)
        fail_msg("%s: tick %ld, signal %ld: %.17g loaded, %.17g reseeded", path, r / n_sig,
                 r % n_sig, a[r], b[r]);
    seeded += memcmp(a, c, (size_t)(ticks * n_sig) * sizeof(double)) != 0;
    tested++;
  }
  print_message("%d configs reseeded as freshly loaded; in %d the seed changes the run\n", tested,
                seeded);
  assert_true(tested >= 20 && seeded >= 10);
}

/* Across processes (other addresses for everything): `fdi sim --snapshot-at` after 200 ticks of
 * a 400-tick run, and `fdi sim --restore` for the other 200, give the saving run's CSV byte for
 * byte, on diagrams with plants, estimators, thresholds and alarms. */
static void test_across_processes(void **state) {
  (void)state;
  static const char *const configs[] = {"reactor_batches_pfc.cfg",  "three_tank_kalman.cfg",
                                        "three_tank_fuzzy_rls.cfg", "vehicle_oversteer.cfg",
                                        "diesel/diesel_bank.cfg",   "three_tank_gos.cfg"};
  for (size_t c = 0; c < sizeof configs / sizeof configs[0]; c++) {
    char cmd[2048], full[2200], out[256];
    snprintf(
        cmd, sizeof cmd,
        "B=%s && D=$B/tests/x && F=configs/%s && "
        "$B/fdi sim -n 400 $F > $D.full.csv 2> /dev/null && "
        "T=$(sed -n 202p $D.full.csv | cut -d, -f1) && "
        "$B/fdi sim -n 400 --snapshot $D.snap --snapshot-at $T $F > $D.saving.csv 2> /dev/null "
        "&& $B/fdi sim -n 200 --restore $D.snap $F > $D.restored.csv 2> /dev/null && "
        "{ head -n 201 $D.saving.csv; tail -n +2 $D.restored.csv; } | cmp - $D.saving.csv && "
        "echo same",
        build_dir(), configs[c]);
    snprintf(full, sizeof full, "bash -c '%s'", cmd);
    int rc = run_command(full, out, sizeof out);
    if (rc != 0 || !strstr(out, "same"))
      fail_msg("%s: the restored run differs (%s)", configs[c], cmd);
  }
}

/* A snapshot that does not fit is refused, the reason named, and the engine left as loaded. */
static void test_refusals_name_the_reason(void **state) {
  (void)state;
  const char *cfg = "base_tick = 1.0;\n"
                    "blocks = ( { name = \"s\"; type = \"source.sine\"; frequency = 0.01; },\n"
                    "  { name = \"f\"; type = \"lag\"; T = 5.0; } );\n"
                    "connections = [ \"s.OUT -> f.IN\" ];\n";
  fdi_engine *e = load_ok(cfg);
  for (int k = 0; k < 10; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  FILE *good = tmpfile();
  char err[FDI_ERR_LEN];
  assert_int_equal(fdi_engine_snapshot(e, good, err, sizeof err), FDI_OK);
  long size = ftell(good);
  /* into an engine that ran */
  rewind(good);
  assert_int_equal(fdi_engine_restore(e, good, err, sizeof err), FDI_ERR_CONFIG);
  assert_non_null(strstr(err, "freshly loaded"));
  fdi_engine_free(e);
  struct {
    const char *cfg;
    long at;       /* a byte to change, -1 none */
    long truncate; /* bytes to keep, -1 all */
    const char *why;
  } cases[] = {
      {"base_tick = 1.0;\nblocks = ( { name = \"s\"; type = \"source.sine\"; frequency = 0.01; },\n"
       "  { name = \"g\"; type = \"lag\"; T = 5.0; } );\nconnections = [ \"s.OUT -> g.IN\" ];\n",
       -1, -1, "the snapshot has block 'f' (lag) where this config has 'g' (lag)"},
      {"base_tick = 1.0;\nblocks = ( { name = \"s\"; type = \"source.sine\"; frequency = 0.01; },\n"
       "  { name = \"f\"; type = \"lag\"; T = 6.0; } );\nconnections = [ \"s.OUT -> f.IN\" ];\n",
       -1, -1, "another configuration: the parameters, the seed or the wiring differ"},
      {"base_tick = 1.0;\nblocks = ( { name = \"f\"; type = \"constant\"; value = 1.0; } );\n", -1,
       -1, "the snapshot has 2 blocks in 1 tasks, this config 1 in 1"},
      {NULL, 0, -1, "no FDISNAP header"},
      {NULL, 8, -1, "snapshot format"},
      {NULL, -1, 60, "truncated or damaged"},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
    fdi_engine *r = load_ok(cases[c].cfg ? cases[c].cfg : cfg);
    FILE *f = tmpfile();
    rewind(good);
    for (long i = 0; i < size && (cases[c].truncate < 0 || i < cases[c].truncate); i++) {
      int ch = fgetc(good);
      fputc(i == cases[c].at ? ch ^ 0x5a : ch, f);
    }
    rewind(f);
    assert_int_not_equal(fdi_engine_restore(r, f, err, sizeof err), FDI_OK);
    if (!strstr(err, cases[c].why))
      fail_msg("case %zu: expected '%s' in: %s", c, cases[c].why, err);
    assert_near(fdi_engine_time(r), 0.0, 0.0); /* left as loaded */
    assert_int_equal(fdi_engine_tick(r), FDI_OK);
    fclose(f);
    fdi_engine_free(r);
  }
  fclose(good);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_every_config_restarts_warm),
      cmocka_unit_test(test_every_config_reseeds_as_a_fresh_load),
      cmocka_unit_test(test_across_processes),
      cmocka_unit_test(test_refusals_name_the_reason),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
