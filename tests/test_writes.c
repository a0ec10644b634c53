/*
 * test_writes.c - parameters written while a diagram runs (fdi_engine_set_param): a PID's gain
 * changed in a transient does not kick OUT, a setpoint written acts as a wired one, a PFC's CLTR
 * changed at rest moves nothing; every refusal names its reason (no such block or parameter, not
 * tunable, out of range, the wrong kind, the wrong role, a width fixed at load); the value read
 * back; a snapshot carries the writes; `fdi sim --write` says each write and is repeatable.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/sim.h"
#include "support.h"

/* A first-order plant under PID (configs/fopdt_pid_pfc.cfg's pid loop, without its PFC half). */
static fdi_engine *pid_loop(void) {
  return load_ok(
      "base_tick = 1.0;\n"
      "blocks = ( { name = \"sp\"; type = \"source.step\"; t0 = 5.0; final = 1.0; },\n"
      "  { name = \"pid\"; type = \"pid\"; K = 0.5; Ti = 20.0; out_min = -10.0;"
      " out_max = 10.0; },\n"
      "  { name = \"p\"; type = \"plant.first_order\"; K = 1.0; T = 10.0; } );\n"
      "connections = [ \"sp.OUT -> pid.SP\", \"p.Y -> pid.PV\", \"pid.OUT -> p.U\" ];\n");
}

static void set_ok(fdi_engine *e, const char *a, int role, char *old, size_t len) {
  char err[FDI_ERR_LEN];
  if (fdi_engine_set_param(e, a, role, old, len, err, sizeof err) != FDI_OK)
    fail_msg("%s: %s", a, err);
}

/* K doubled at t = 12 s, the error then 0.4: a plain gain change would move OUT by 0.5 x 0.4
 * at once; the write's first scan keeps OUT where it was, the next ones follow the new law
 * (the run diverges from the unwritten one from there). */
static void test_a_pid_gain_written_in_a_transient_does_not_kick(void **state) {
  (void)state;
  fdi_engine *a = pid_loop(), *b = pid_loop();
  double before = 0.0, err = 0.0;
  for (int k = 0; k < 12; k++) {
    assert_int_equal(fdi_engine_tick(a), FDI_OK);
    assert_int_equal(fdi_engine_tick(b), FDI_OK);
  }
  before = value_of(a, "pid.OUT");
  err = value_of(a, "pid.ERR");
  char old[64], now[64];
  set_ok(a, "pid.K = 1.0", FDI_TUNE_ENGINEER, old, sizeof old);
  assert_string_equal(old, "0.5");
  assert_int_equal(fdi_engine_get_param(a, "pid.K", now, sizeof now), FDI_OK);
  assert_string_equal(now, "1");
  assert_int_equal(fdi_engine_tick(a), FDI_OK);
  assert_int_equal(fdi_engine_tick(b), FDI_OK);
  double after = value_of(a, "pid.OUT"), unwritten = value_of(b, "pid.OUT");
  print_message("error %.3f; OUT %.6f before the write, %.6f after it (unwritten run %.6f); a "
                "plain gain change would add %.3f\n",
                err, before, after, unwritten, 0.5 * err);
  assert_true(fabs(err) > 0.2);
  assert_near(after, before, 1e-12); /* no kick */
  for (int k = 0; k < 5; k++) {
    assert_int_equal(fdi_engine_tick(a), FDI_OK);
    assert_int_equal(fdi_engine_tick(b), FDI_OK);
  }
  assert_true(fabs(value_of(a, "pid.OUT") - value_of(b, "pid.OUT")) > 1e-3); /* it took it */
  assert_int_equal(fdi_engine_write_count(a), 1);
  assert_string_equal(fdi_engine_write_at(a, 0), "pid.K = 1.0");
  fdi_engine_free(a);
  fdi_engine_free(b);
}

/* The setpoint written (an operator's) acts as a wired setpoint does: the proportional kick of
 * b = 1, K times the step; the mode written to man holds OUT. */
static void test_setpoint_and_mode_written_by_an_operator(void **state) {
  (void)state;
  fdi_engine *e =
      load_ok("base_tick = 1.0;\n"
              "blocks = ( { name = \"pid\"; type = \"pid\"; K = 2.0; Ti = 50.0;"
              " out_min = -100.0; out_max = 100.0; sp = 0.0; },\n"
              "  { name = \"p\"; type = \"plant.first_order\"; K = 1.0; T = 10.0; } );\n"
              "connections = [ \"p.Y -> pid.PV\", \"pid.OUT -> p.U\" ];\n");
  for (int k = 0; k < 3; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  double out0 = value_of(e, "pid.OUT");
  set_ok(e, "pid.sp=1.5", FDI_TUNE_OPERATOR, NULL, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pid.SP_USED"), 1.5, 0.0);
  /* K (b SP - PV) + I: the kick 2 x 1.5 and one integral step 2 / 50 x 1.5 */
  assert_near(value_of(e, "pid.OUT") - out0, 2.0 * 1.5 + 2.0 / 50.0 * 0.0, 1e-9);
  set_ok(e, "pid.mode=\"man\"", FDI_TUNE_OPERATOR, NULL, 0);
  double held = value_of(e, "pid.OUT");
  for (int k = 0; k < 3; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pid.MODE_OUT"), 0.0, 0.0);
  assert_near(value_of(e, "pid.OUT"), held, 0.0);
  fdi_engine_free(e);
}

/* The manual output written: refused outside MAN (the reason says to write the mode first); in
 * MAN with MAN_OUT unwired OUT goes to it (within the rate limit) and the return to AUTO is
 * bumpless; a later MAN holds OUT where it finds it (the written value lasted one MAN spell);
 * a snapshot taken in MAN with a written output restores as it was. */
static void test_a_manual_output_written_in_man(void **state) {
  (void)state;
  fdi_engine *e = pid_loop();
  for (int k = 0; k < 20; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  char err[FDI_ERR_LEN];
  assert_int_not_equal(
      fdi_engine_set_param(e, "pid.man_out=3.0", FDI_TUNE_OPERATOR, NULL, 0, err, sizeof err),
      FDI_OK);
  assert_non_null(strstr(err, "a manual output is taken in MAN, and the loop is in AUTO"));
  set_ok(e, "pid.mode=\"man\"", FDI_TUNE_OPERATOR, NULL, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  double held = value_of(e, "pid.OUT");
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pid.OUT"), held, 0.0); /* MAN holds where it found OUT */
  set_ok(e, "pid.man_out=3.0", FDI_TUNE_OPERATOR, NULL, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pid.OUT"), 3.0, 0.0);
  FILE *f = tmpfile();
  assert_int_equal(fdi_engine_snapshot(e, f, err, sizeof err), FDI_OK);
  rewind(f);
  fdi_engine *r = pid_loop();
  if (fdi_engine_restore(r, f, err, sizeof err) != FDI_OK) fail_msg("%s", err);
  fclose(f);
  assert_int_equal(fdi_engine_tick(r), FDI_OK);
  assert_near(value_of(r, "pid.OUT"), 3.0, 0.0);
  fdi_engine_free(r);
  set_ok(e, "pid.mode=\"auto\"", FDI_TUNE_OPERATOR, NULL, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pid.OUT"), 3.0, 1e-12); /* bumpless: the law starts from OUT */
  for (int k = 0; k < 5; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  set_ok(e, "pid.mode=\"man\"", FDI_TUNE_OPERATOR, NULL, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  held = value_of(e, "pid.OUT");
  assert_true(fabs(held - 3.0) > 1e-6); /* the old written 3.0 does not come back */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pid.OUT"), held, 0.0);
  fdi_engine_free(e);
}

/* A PFC at rest (error zero) takes a new CLTR without moving its MV; the new trajectory acts on
 * the next setpoint step (a slower CLTR, a smaller first move). */
static void test_a_pfc_cltr_written_at_rest_moves_nothing(void **state) {
  (void)state;
  const char *cfg = "base_tick = 1.0;\n"
                    "blocks = ( { name = \"c\"; type = \"pfc\"; K = 1.0; T1 = 10.0; cltr = 30.0;"
                    " h = 3; mv_min = -100.0; mv_max = 100.0; sp = 0.0; },\n"
                    "  { name = \"p\"; type = \"plant.first_order\"; K = 1.0; T = 10.0; } );\n"
                    "connections = [ \"p.Y -> c.PV\", \"c.OUT -> p.U\" ];\n";
  fdi_engine *a = load_ok(cfg), *b = load_ok(cfg);
  for (int k = 0; k < 5; k++) fdi_engine_tick(a), fdi_engine_tick(b);
  set_ok(a, "c.cltr=90.0", FDI_TUNE_ENGINEER, NULL, 0);
  fdi_engine_tick(a), fdi_engine_tick(b);
  assert_near(value_of(a, "c.OUT"), value_of(b, "c.OUT"), 0.0);
  set_ok(a, "c.sp=1.0", FDI_TUNE_OPERATOR, NULL, 0);
  set_ok(b, "c.sp=1.0", FDI_TUNE_OPERATOR, NULL, 0);
  fdi_engine_tick(a), fdi_engine_tick(b);
  /* the first move: (1 - beta^h) / (K (1 - a^h)) per unit of error */
  double h = 3.0, ah = pow(exp(-1.0 / 10.0), h);
  double slow = (1.0 - pow(exp(-1.0 / 30.0), h)) / (1.0 - ah);
  double fast = (1.0 - pow(exp(-1.0 / 10.0), h)) / (1.0 - ah);
  assert_near(value_of(a, "c.OUT"), slow, 1e-9);
  assert_near(value_of(b, "c.OUT"), fast, 1e-9);
  fdi_engine_free(a);
  fdi_engine_free(b);
}

/* A PFC's CLTR written in a transient: the first scan gives the MV the old trajectory would
 * (no kick), the difference then decays along the new trajectory; a plain change would have
 * moved the MV by (beta_old^h - beta_new^h) eps / S_h at once. */
static void test_a_pfc_cltr_written_in_a_transient_does_not_kick(void **state) {
  (void)state;
  const char *cfg =
      "base_tick = 1.0;\n"
      "blocks = ( { name = \"sp\"; type = \"source.step\"; t0 = 2.0; final = 1.0; },\n"
      "  { name = \"c\"; type = \"pfc\"; K = 1.0; T1 = 10.0; cltr = 30.0;"
      " h = 3; mv_min = -100.0; mv_max = 100.0; },\n"
      "  { name = \"p\"; type = \"plant.first_order\"; K = 1.0; T = 10.0; } );\n"
      "connections = [ \"sp.OUT -> c.SP\", \"p.Y -> c.PV\", \"c.OUT -> p.U\" ];\n";
  fdi_engine *a = load_ok(cfg), *b = load_ok(cfg);
  for (int k = 0; k < 6; k++) fdi_engine_tick(a), fdi_engine_tick(b);
  double eps = value_of(a, "c.SP_USED") - value_of(a, "p.Y");
  set_ok(a, "c.cltr=6.0", FDI_TUNE_ENGINEER, NULL, 0);
  fdi_engine_tick(a), fdi_engine_tick(b);
  double h = 3.0, ah = pow(exp(-1.0 / 10.0), h), Sh = 1.0 - ah;
  double plain = (pow(exp(-1.0 / 10.0), h) - pow(exp(-1.0 / 2.0), h)) * eps / Sh;
  print_message("error %.3f: a plain CLTR change would move the MV by %.3f; it moved by %.2g "
                "against the unwritten run\n",
                eps, plain, value_of(a, "c.OUT") - value_of(b, "c.OUT"));
  assert_true(fabs(plain) > 0.05);
  assert_near(value_of(a, "c.OUT"), value_of(b, "c.OUT"), 1e-12); /* no kick */
  for (int k = 0; k < 60; k++) fdi_engine_tick(a), fdi_engine_tick(b);
  /* the new trajectory (2 s) has long taken over: the written loop has settled, the old one
   * (10 s) is still on its way */
  assert_near(value_of(a, "p.Y"), 1.0, 1e-3);
  assert_true(fabs(value_of(a, "p.Y") - value_of(b, "p.Y")) > 1e-3);
  fdi_engine_free(a);
  fdi_engine_free(b);
}

/* Every refusal says why, and changes nothing. */
static void test_refusals_name_the_reason(void **state) {
  (void)state;
  fdi_engine *e = load_ok("base_tick = 1.0;\n"
                          "blocks = ( { name = \"k\"; type = \"constant\"; value = [1.0, 2.0]; },\n"
                          "  { name = \"pid\"; type = \"pid\"; K = 0.5; Ti = 20.0; },\n"
                          "  { name = \"g\"; type = \"gain\"; k = 2.0; } );\n"
                          "connections = [ \"k.OUT[0] -> pid.PV\", \"k.OUT[1] -> g.IN\" ];\n");
  static const struct {
    const char *write;
    int role;
    const char *why;
  } bad[] = {
      {"pdi.K=1.0", 0, "no block 'pdi' (did you mean 'pid'?)"},
      {"pid.Kp=1.0", 0, "block 'pid' (pid) has no parameter 'Kp'"},
      {"pid.form=\"parallel\"", 0, "parameter 'form' is not tunable while the diagram runs"},
      {"pid.K=-1.0", 0, "parameter 'K' = -1 is out of range: must be >= 0"},
      {"pid.K=\"fast\"", 0, "parameter 'K' must be a real number, not a string"},
      {"pid.K=1.0", FDI_TUNE_OPERATOR, "parameter 'K' is an engineer's to write"},
      {"pid.mode=\"auto2\"", FDI_TUNE_OPERATOR, "is not one of: man, auto, cas"},
      {"k.value=[1.0, 2.0, 3.0]", 0, "parameter 'value': has 3 elements; the output has 2"},
      {"pid.K", 0, "write block.param=value"},
      {"pid.out_max=-5.0", 0, "out_max must exceed out_min"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char err[FDI_ERR_LEN];
    assert_int_not_equal(
        fdi_engine_set_param(e, bad[i].write, bad[i].role, NULL, 0, err, sizeof err), FDI_OK);
    if (!strstr(err, bad[i].why))
      fail_msg("%s: expected '%s' in: %s", bad[i].write, bad[i].why, err);
  }
  char v[128];
  assert_int_equal(fdi_engine_get_param(e, "pid.K", v, sizeof v), FDI_OK);
  assert_string_equal(v, "0.5"); /* unchanged by the refusals */
  assert_int_equal(fdi_engine_get_param(e, "pid.out_max", v, sizeof v), FDI_OK);
  assert_string_equal(v, "100");
  assert_int_equal(fdi_engine_write_count(e), 0);
  /* read back: an enum, an array; an array written of its width */
  assert_int_equal(fdi_engine_get_param(e, "pid.form", v, sizeof v), FDI_OK);
  assert_string_equal(v, "\"isa\"");
  set_ok(e, "k.value=[3.5, -1.0]", FDI_TUNE_ENGINEER, v, sizeof v);
  assert_string_equal(v, "[1, 2]");
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "k.OUT[0]"), 3.5, 0.0);
  assert_near(value_of(e, "g.OUT"), -2.0, 0.0);
  set_ok(e, "g.k=0.25", FDI_TUNE_ENGINEER, NULL, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "g.OUT"), -0.25, 0.0);
  fdi_engine_free(e);
}

/* A limit alarm's high limit written while running: in force from the next scan (PV 7 above a
 * new h of 5), the deadband rule clears it by the new limit; limits out of order refused by the
 * block's own check; a snapshot after the write restores the new limit. */
static void test_a_limit_written_while_running(void **state) {
  (void)state;
  const char *cfg = "base_tick = 1.0;\n"
                    "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
                    "  { name = \"lim\"; type = \"limit_alarm\"; h = 10.0; l = 0.0;"
                    " deadband = 1.0; } );\n"
                    "connections = [ \"pv.OUT -> lim.PV\" ];\n";
  fdi_engine *e = load_ok(cfg);
  assert_int_equal(fdi_engine_write(e, ref_of(e, "pv.OUT"), 7.0, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "lim.H"), 0.0, 0.0);
  set_ok(e, "lim.h=5.0", FDI_TUNE_ENGINEER, NULL, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "lim.H"), 1.0, 0.0);
  char err[FDI_ERR_LEN];
  assert_int_not_equal(fdi_engine_set_param(e, "lim.l=6.0", 0, NULL, 0, err, sizeof err), FDI_OK);
  assert_non_null(strstr(err, "l (6) is not below h (5)"));
  FILE *f = tmpfile();
  assert_int_equal(fdi_engine_snapshot(e, f, err, sizeof err), FDI_OK);
  rewind(f);
  fdi_engine *r = load_ok(cfg);
  if (fdi_engine_restore(r, f, err, sizeof err) != FDI_OK) fail_msg("%s", err);
  fclose(f);
  /* 4.5: inside h = 5 but not beyond its deadband (4): still raised; 3.9: cleared */
  for (int k = 0; k < 2; k++) {
    fdi_engine *x = k ? r : e;
    assert_int_equal(fdi_engine_write(x, ref_of(x, "pv.OUT"), 4.5, FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_tick(x), FDI_OK);
    assert_near(value_of(x, "lim.H"), 1.0, 0.0);
    assert_int_equal(fdi_engine_write(x, ref_of(x, "pv.OUT"), 3.9, FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_tick(x), FDI_OK);
    assert_near(value_of(x, "lim.H"), 0.0, 0.0);
  }
  fdi_engine_free(e);
  fdi_engine_free(r);
}

/* A snapshot taken after writes restores into a fresh load of the config: the writes are made
 * again, and the run carries on as the written one. */
static void test_a_snapshot_carries_the_writes(void **state) {
  (void)state;
  fdi_engine *a = pid_loop();
  for (int k = 0; k < 12; k++) assert_int_equal(fdi_engine_tick(a), FDI_OK);
  set_ok(a, "pid.K=1.0", 0, NULL, 0);
  set_ok(a, "pid.Ti=10.0", 0, NULL, 0);
  for (int k = 0; k < 3; k++) assert_int_equal(fdi_engine_tick(a), FDI_OK);
  FILE *f = tmpfile();
  char err[FDI_ERR_LEN];
  assert_int_equal(fdi_engine_snapshot(a, f, err, sizeof err), FDI_OK);
  rewind(f);
  fdi_engine *b = pid_loop();
  if (fdi_engine_restore(b, f, err, sizeof err) != FDI_OK) fail_msg("%s", err);
  fclose(f);
  char v[64];
  assert_int_equal(fdi_engine_get_param(b, "pid.Ti", v, sizeof v), FDI_OK);
  assert_string_equal(v, "10");
  for (int k = 0; k < 20; k++) {
    assert_int_equal(fdi_engine_tick(a), FDI_OK);
    assert_int_equal(fdi_engine_tick(b), FDI_OK);
    double x = value_of(a, "pid.OUT"), y = value_of(b, "pid.OUT");
    if (memcmp(&x, &y, sizeof x) != 0) fail_msg("tick %d: %.17g written, %.17g restored", k, x, y);
  }
  fdi_engine_free(a);
  fdi_engine_free(b);
}

/* fdi sim --write: each write said with its old and new value, a refused one ends the run
 * (status 2), and the written run is the same run every time (a log of writes replays). */
static void test_fdi_sim_writes_at_their_times(void **state) {
  (void)state;
  char cmd[1024], out[4096], again[4096];
  const char *b = build_dir();
  snprintf(cmd, sizeof cmd,
           "%s/fdi sim -n 60 --write 20:pid.K=1.0 --write 30:pfc.sp=2.0 configs/fopdt_pid_pfc.cfg "
           "2>&1 | grep -e wrote -e '^40,'",
           b);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  assert_int_equal(run_command(cmd, again, sizeof again), 0);
  assert_string_equal(out, again);
  assert_non_null(strstr(out, "t = 20 s: wrote pid.K: 0.5 -> 1"));
  assert_non_null(strstr(out, "t = 30 s: wrote pfc.sp: 0 -> 2"));
  snprintf(cmd, sizeof cmd,
           "%s/fdi sim -n 60 --write 20:pid.Ti=-3 configs/fopdt_pid_pfc.cfg > /dev/null 2> "
           "%s/tests/writes.err; echo $?",
           b, b);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  assert_string_equal(out, "2\n");
  snprintf(cmd, sizeof cmd, "%s/tests/writes.err", b);
  char *msg = read_text(cmd);
  assert_non_null(strstr(msg, "t = 20 s: write pid.Ti=-3 refused: block 'pid' (pid): parameter "
                              "'Ti' = -3 is out of range"));
  free(msg);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_a_pid_gain_written_in_a_transient_does_not_kick),
      cmocka_unit_test(test_setpoint_and_mode_written_by_an_operator),
      cmocka_unit_test(test_a_manual_output_written_in_man),
      cmocka_unit_test(test_a_pfc_cltr_written_at_rest_moves_nothing),
      cmocka_unit_test(test_a_pfc_cltr_written_in_a_transient_does_not_kick),
      cmocka_unit_test(test_refusals_name_the_reason),
      cmocka_unit_test(test_a_limit_written_while_running),
      cmocka_unit_test(test_a_snapshot_carries_the_writes),
      cmocka_unit_test(test_fdi_sim_writes_at_their_times),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
