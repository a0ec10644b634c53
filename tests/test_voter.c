/* test_voter.c - the selector and the 2oo3 voter on scripted fault sequences, and
 * configs/voter_loop.cfg: a level loop kept on its setpoint through a drifting and a failed
 * transmitter by the voter and a parity residual together, where the voter alone loses it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

static fdi_engine *three_inputs(const char *type, const char *params, int exclude) {
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.1;\n"
           "blocks = ( { name = \"x\"; type = \"input\"; width = 3; },\n"
           "  { name = \"ex\"; type = \"input\"; width = 3; initial = 0.0; },\n"
           "  { name = \"b\"; type = \"%s\"; n = 3; %s } );\n"
           "connections = [ \"x.OUT -> b.IN\"%s ];\n",
           type, params, exclude ? ", \"ex.OUT -> b.EXCLUDE\"" : "");
  return load_ok(cfg);
}

static fdi_signal scan(fdi_engine *e, double a, double b, double c, const uint8_t *q) {
  const double v[3] = {a, b, c};
  char name[32];
  for (int i = 0; i < 3; i++) {
    snprintf(name, sizeof name, "x.OUT[%d]", i);
    assert_int_equal(fdi_engine_write(e, ref_of(e, name), v[i], q ? q[i] : FDI_GOOD), FDI_OK);
  }
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  return fdi_engine_read(e, ref_of(e, "b.OUT"));
}

static void test_select_leaves_bad_inputs_out(void **state) {
  (void)state;
  static const struct {
    const char *mode;
    double all, without0; /* of 4, 7, 5; and of 7, 5 with input 0 BAD */
    int sel_all, sel_without0;
  } cases[] = {{"high", 7, 7, 2, 2},
               {"low", 4, 5, 1, 3},
               {"median", 5, 6, 3, 0},
               {"average", 16.0 / 3, 6, 0, 0}};
  const uint8_t bad0[3] = {FDI_BAD, FDI_GOOD, FDI_GOOD}, bad01[3] = {FDI_BAD, FDI_BAD, FDI_GOOD};
  for (int c = 0; c < 4; c++) {
    char par[64];
    snprintf(par, sizeof par, "mode = \"%s\"; min_good = 2;", cases[c].mode);
    fdi_engine *e = three_inputs("select", par, 0);
    fdi_signal y = scan(e, 4.0, 7.0, 5.0, NULL);
    assert_near(y.v, cases[c].all, 1e-12);
    assert_int_equal(y.q, FDI_GOOD);
    assert_near(value_of(e, "b.SELECTED"), cases[c].sel_all, 0.0);
    y = scan(e, NAN, 7.0, 5.0, bad0);
    assert_near(y.v, cases[c].without0, 1e-12);
    assert_int_equal(y.q, FDI_UNCERTAIN); /* one left out */
    assert_near(value_of(e, "b.SELECTED"), cases[c].sel_without0, 0.0);
    assert_near(value_of(e, "b.COUNT"), 2.0, 0.0);
    y = scan(e, 1.0, 2.0, 5.0, bad01); /* one left: below min_good */
    assert_int_equal(y.q, FDI_BAD);
    assert_near(y.v, cases[c].without0, 1e-12);
    fdi_engine_free(e);
  }
}

/* 2oo3, deviation 1, delay 0.3 s (3 scans): a 2-scan excursion is not flagged; a lasting one is,
 * on its third scan beyond, and left out (OUT the median of the two agreeing, still GOOD);
 * a second input BAD leaves one (UNCERTAIN); the deviating input back in line is accepted after
 * 3 scans; an exclusion by diagnosis leaves an input out at once. */
static void test_voter_scripted_fault_sequence(void **state) {
  (void)state;
  fdi_engine *e = three_inputs("voter", "deviation = 1.0; delay = 0.3;", 1);
  const uint8_t bad0[3] = {FDI_BAD, FDI_GOOD, FDI_GOOD};
  static const struct {
    double a, b, c;
    int bad0;
    double out;
    int agree, q, flagged2, discrepancy;
  } seq[] = {
      {10.0, 10.2, 9.9, 0, 10.0, 3, FDI_GOOD, 0, 0},
      {10.0, 10.2, 12.5, 0, 10.2, 3, FDI_GOOD, 0, 0},
      {10.0, 10.2, 12.5, 0, 10.2, 3, FDI_GOOD, 0, 0},
      {10.0, 10.2, 9.9, 0, 10.0, 3, FDI_GOOD, 0, 0},
      {10.0, 10.2, 12.5, 0, 10.2, 3, FDI_GOOD, 0, 0},
      {10.0, 10.2, 12.5, 0, 10.2, 3, FDI_GOOD, 0, 0},
      {10.0, 10.2, 12.5, 0, 10.1, 2, FDI_GOOD, 1, 1},
      {10.0, 10.2, 12.5, 0, 10.1, 2, FDI_GOOD, 1, 1},
      {0.0, 10.2, 12.5, 1, 10.2, 1, FDI_UNCERTAIN, 1, 1},
      {10.0, 10.2, 10.3, 0, 10.1, 2, FDI_GOOD, 1, 1},
      {10.0, 10.2, 10.3, 0, 10.1, 2, FDI_GOOD, 1, 1},
      {10.0, 10.2, 10.3, 0, 10.2, 3, FDI_GOOD, 0, 0},
  };
  for (size_t k = 0; k < sizeof seq / sizeof seq[0]; k++) {
    fdi_signal y = scan(e, seq[k].a, seq[k].b, seq[k].c, seq[k].bad0 ? bad0 : NULL);
    if (fabs(y.v - seq[k].out) > 1e-12 || y.q != seq[k].q ||
        value_of(e, "b.AGREE") != seq[k].agree ||
        value_of(e, "b.DEVIATING[2]") != seq[k].flagged2 ||
        value_of(e, "b.DISCREPANCY") != seq[k].discrepancy)
      fail_msg("scan %zu: OUT %g (q %d), AGREE %g, DEVIATING[2] %g, DISCREPANCY %g", k, y.v, y.q,
               value_of(e, "b.AGREE"), value_of(e, "b.DEVIATING[2]"), value_of(e, "b.DISCREPANCY"));
  }
  /* a diagnosis excludes input 1 at once: the other two vote (their mean) */
  assert_int_equal(fdi_engine_write(e, ref_of(e, "ex.OUT[1]"), 1.0, FDI_GOOD), FDI_OK);
  fdi_signal y = scan(e, 10.0, 10.2, 10.3, NULL);
  assert_near(y.v, 10.15, 1e-12);
  assert_near(value_of(e, "b.AGREE"), 2.0, 0.0);
  assert_near(value_of(e, "b.DISCREPANCY"), 1.0, 0.0);
  fdi_engine_free(e);
}

/* configs/voter_loop.cfg's two runs, the true level against the setpoint 50 %. */
static void run_loop(int use_fdi, double *worst, double *diagnosed_at, int *vote_lost,
                     int *wrong_latch) {
  const char *sets[] = {use_fdi ? "use_fdi.k=1.0" : "use_fdi.k=0.0"};
  fdi_load_options opt = {.overrides = sets, .n_overrides = 1};
  fdi_engine *e = load_file_ok("configs/voter_loop.cfg", &opt);
  *worst = 0.0, *diagnosed_at = -1.0, *vote_lost = 0, *wrong_latch = 0;
  for (int k = 0; k < 600; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double t = fdi_engine_time(e);
    *worst = fmax(*worst, fabs(value_of(e, "tank.Y") - 50.0));
    if (*diagnosed_at < 0.0 && value_of(e, "latch2.Q1") > 0.5) *diagnosed_at = t;
    *vote_lost |= fdi_engine_read(e, ref_of(e, "vote.OUT")).q == FDI_BAD;
    *wrong_latch |= value_of(e, "latch3.Q1") > 0.5;
    if (t < 200.0) *wrong_latch |= value_of(e, "latch1.Q1") > 0.5;
  }
  fdi_engine_free(e);
}

static void test_voter_and_parity_keep_the_loop_through_two_faults(void **state) {
  (void)state;
  double worst_fdi, worst_alone, at, at_alone;
  int lost_fdi, lost_alone, wrong, wrong_alone;
  run_loop(1, &worst_fdi, &at, &lost_fdi, &wrong);
  run_loop(0, &worst_alone, &at_alone, &lost_alone, &wrong_alone);
  print_message("level off its setpoint: %.3f %% with the parity diagnosis (transmitter 2 named "
                "at %.0f s), %.3f %% with the voter alone (vote lost: %s)\n",
                worst_fdi, at, worst_alone, lost_alone ? "yes" : "no");
  assert_true(at > 100.0 && at < 160.0); /* within a minute of the drift's onset */
  assert_false(wrong);                   /* no healthy transmitter named */
  assert_false(lost_fdi);
  assert_true(worst_fdi < 0.5);   /* the noise's reach through the loop */
  assert_true(worst_alone > 1.5); /* half the drift, then the loop open */
  assert_true(lost_alone);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_select_leaves_bad_inputs_out),
      cmocka_unit_test(test_voter_scripted_fault_sequence),
      cmocka_unit_test(test_voter_and_parity_keep_the_loop_through_two_faults),
  };
  return cmocka_run_group_tests_name("voter", tests, NULL, NULL);
}
