/*
 * test_diagnosis.c - the diagnosis block against hand-made flag sequences: the weighted vote,
 * the confirmation time to the scan, FIRST, the auto and latched reset policies (a reset while
 * the cause holds refused and counted), a BAD flag that could turn the decision; and the
 * oversteer diagram's combined diagnosis of the two observers.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "support.h"

static fdi_engine *diag(const char *params) {
  char cfg[1024];
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.1;\n"
           "blocks = ( { name = \"f\"; type = \"input\"; width = 3; },\n"
           "  { name = \"r\"; type = \"input\"; },\n"
           "  { name = \"d\"; type = \"diagnosis\"; n = 3; %s } );\n"
           "connections = [ \"f.OUT -> d.FLAG\", \"r.OUT -> d.RESET\" ];\n",
           params);
  return load_ok(cfg);
}

static void flags(fdi_engine *e, int a, int b, int c) {
  const int v[3] = {a, b, c};
  for (int i = 0; i < 3; i++) {
    char name[32];
    snprintf(name, sizeof name, "f.OUT[%d]", i);
    assert_int_equal(
        fdi_engine_write(e, ref_of(e, name), v[i] < 0 ? NAN : v[i], v[i] < 0 ? FDI_BAD : FDI_GOOD),
        FDI_OK);
  }
}

static void reset_input(fdi_engine *e, double v) {
  assert_int_equal(fdi_engine_write(e, ref_of(e, "r.OUT"), v, FDI_GOOD), FDI_OK);
}

/* Weights [2, 1, 1], need 2: flag 1 alone is a cause, flag 2 alone is not, 2 and 3 together
 * are; confirm 0.3 s = 3 scans of 0.1 s: DIAG on the third scan of the cause, PENDING before. */
static void test_vote_and_confirmation(void **state) {
  (void)state;
  fdi_engine *e = diag("weights = [2.0, 1.0, 1.0]; need = 2.0; confirm = 0.3;");
  reset_input(e, 0.0);
  flags(e, 0, 1, 0); /* vote 1 < 2 */
  for (int k = 0; k < 5; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "d.VOTE"), 1.0, 0.0);
  assert_near(value_of(e, "d.DIAG"), 0.0, 0.0);
  assert_near(value_of(e, "d.PENDING"), 0.0, 0.0);
  flags(e, 0, 1, 1); /* vote 2: a cause, flag 2 first */
  for (int k = 1; k <= 3; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_near(value_of(e, "d.DIAG"), k >= 3, 0.0);
    assert_near(value_of(e, "d.PENDING"), k < 3, 0.0);
  }
  assert_near(value_of(e, "d.FIRST"), 2.0, 0.0);
  assert_near(value_of(e, "d.VOTE"), 2.0, 0.0);
  /* auto, release 0: the cause gone, DIAG falls on that scan */
  flags(e, 0, 0, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "d.DIAG"), 0.0, 0.0);
  assert_near(value_of(e, "d.FIRST"), 0.0, 0.0);
  /* a cause interrupted before its confirmation starts again */
  flags(e, 1, 0, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  flags(e, 0, 0, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  flags(e, 1, 0, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "d.DIAG"), 0.0, 0.0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "d.DIAG"), 1.0, 0.0);
  assert_near(value_of(e, "d.FIRST"), 1.0, 0.0);
  fdi_engine_free(e);
}

/* latched: DIAG stays after the cause; a reset while the cause holds is refused and counted; a
 * reset (rising edge) after it has gone clears DIAG; a reset held high does not clear the next
 * diagnosis. auto with release 0.5 s: DIAG falls on the fifth scan without the cause. */
static void test_reset_policies(void **state) {
  (void)state;
  fdi_engine *e = diag("policy = \"latched\";");
  reset_input(e, 0.0);
  flags(e, 0, 0, 1);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "d.DIAG"), 1.0, 0.0);
  reset_input(e, 1.0); /* the cause still holds: refused */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "d.DIAG"), 1.0, 0.0);
  assert_near(value_of(e, "d.REFUSED"), 1.0, 0.0);
  flags(e, 0, 0, 0); /* gone, but the reset is still high: no new edge */
  for (int k = 0; k < 3; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "d.DIAG"), 1.0, 0.0);
  reset_input(e, 0.0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  reset_input(e, 1.0); /* the edge, the cause gone: cleared */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "d.DIAG"), 0.0, 0.0);
  flags(e, 1, 0, 0); /* the reset held high does not clear the next one */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  flags(e, 0, 0, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "d.DIAG"), 1.0, 0.0);
  fdi_engine_free(e);

  e = diag("release = 0.5;");
  flags(e, 1, 1, 0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  flags(e, 0, 0, 0);
  for (int k = 1; k <= 5; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_near(value_of(e, "d.DIAG"), k < 5, 0.0);
  }
  fdi_engine_free(e);
}

/* A BAD flag counts as not raised; it makes DIAG UNCERTAIN only where its weight could have
 * made the cause. need 2 of unit weights. */
static void test_a_bad_flag_is_uncertain_where_it_matters(void **state) {
  (void)state;
  fdi_engine *e = diag("need = 2.0;");
  flags(e, 1, -1, 0); /* 1 raised, 1 unknown: it could make 2 */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  fdi_signal d = fdi_engine_read(e, ref_of(e, "d.DIAG"));
  assert_near(d.v, 0.0, 0.0);
  assert_int_equal(d.q, FDI_UNCERTAIN);
  flags(e, 0, -1, 0); /* 0 raised, 1 unknown: cannot reach 2 */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "d.DIAG")).q, FDI_GOOD);
  flags(e, 1, -1, 1); /* the cause stands whatever the unknown one says */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  d = fdi_engine_read(e, ref_of(e, "d.DIAG"));
  assert_near(d.v, 1.0, 0.0);
  assert_int_equal(d.q, FDI_GOOD);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "d.VOTE")).q, FDI_UNCERTAIN);
  fdi_engine_free(e);
  const char *msg = load_fails("base_tick = 0.1;\n"
                               "blocks = ( { name = \"f\"; type = \"input\"; width = 2; },\n"
                               "  { name = \"d\"; type = \"diagnosis\"; need = 3.0; } );\n"
                               "connections = [ \"f.OUT -> d.FLAG\" ];\n");
  assert_non_null(strstr(msg, "'need': is 3; the weights sum to 2"));
}

/* The oversteer diagram (configs/vehicle/oversteer_diagnosis.cfg): the diagnosis stands from the
 * scan the second observer flags (both agree), latched after the flags fall, and the alarm board
 * annunciates it on that scan. */
static void test_the_oversteer_diagram_combines_its_observers(void **state) {
  (void)state;
  fdi_engine *e = load_file_ok("configs/vehicle/oversteer_diagnosis.cfg", NULL);
  double first[3] = {NAN, NAN, NAN}; /* yaw flag, ay flag, diagnosis */
  const char *const sig[3] = {"yaw_obs.FLAG", "ay_obs.FLAG", "oversteer.DIAG"};
  for (int k = 0; k < 300; k++) {
    double t = fdi_engine_time(e);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    for (int i = 0; i < 3; i++)
      if (isnan(first[i]) && value_of(e, sig[i]) >= 0.5) first[i] = t;
  }
  print_message("yaw flag %.2f s, lateral-acceleration flag %.2f s, diagnosis %.2f s\n", first[0],
                first[1], first[2]);
  assert_true(first[0] > 8.0 && first[1] > 8.0);
  assert_near(first[2], fmax(first[0], first[1]), 1e-9);
  assert_near(value_of(e, "oversteer.DIAG"), 1.0, 0.0); /* latched to the end */
  assert_near(value_of(e, "board.ALARM"), 1.0, 0.0);
  fdi_engine_free(e);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_vote_and_confirmation),
      cmocka_unit_test(test_reset_policies),
      cmocka_unit_test(test_a_bad_flag_is_uncertain_where_it_matters),
      cmocka_unit_test(test_the_oversteer_diagram_combines_its_observers),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
