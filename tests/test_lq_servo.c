/* test_lq_servo.c - the LQ servo block: its control law by hand, anti-windup, quality, checks. */
#include <stdio.h>
#include <string.h>

#include <stdlib.h>
#include <string.h>

#include "support.h"

/* Two measured outputs from an input block, one plant input; Ts = 0.5 s. */
static fdi_engine *servo(const char *extra) {
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.5;\n"
           "blocks = ( { name = \"y\"; type = \"input\"; width = 2; },\n"
           "  { name = \"sp\"; type = \"input\"; width = 2; },\n"
           "  { name = \"c\"; type = \"lq_servo\"; y_op = [10.0, 20.0]; u_op = [5.0];\n"
           "    kx = [0.5, -0.25]; ki = [0.1, 0.2]; %s } );\n"
           "connections = [ \"y.OUT -> c.Y\", \"sp.OUT -> c.SP\" ];\n",
           extra);
  return load_ok(cfg);
}

static void put(fdi_engine *e, const char *name, double a, double b, fdi_quality q) {
  char n0[64], n1[64];
  snprintf(n0, sizeof n0, "%s.OUT[0]", name);
  snprintf(n1, sizeof n1, "%s.OUT[1]", name);
  fdi_engine_write(e, ref_of(e, n0), a, q);
  fdi_engine_write(e, ref_of(e, n1), b, q);
}

static void test_control_law_matches_hand_computation(void **state) {
  (void)state;
  fdi_engine *e = servo("");
  /* u = 5 - 0.5 (y1 - 10) + 0.25 (y2 - 20) - 0.1 z1 - 0.2 z2, z += 0.5 (y - sp) after. */
  const double y[3][2] = {{11.0, 19.0}, {12.0, 18.0}, {10.0, 20.0}};
  double z1 = 0.0, z2 = 0.0;
  for (int k = 0; k < 3; k++) {
    put(e, "y", y[k][0], y[k][1], FDI_GOOD);
    put(e, "sp", 10.0, 21.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double u = 5.0 - 0.5 * (y[k][0] - 10.0) + 0.25 * (y[k][1] - 20.0) - 0.1 * z1 - 0.2 * z2;
    assert_near(value_of(e, "c.U"), u, 1e-12);
    z1 += 0.5 * (y[k][0] - 10.0);
    z2 += 0.5 * (y[k][1] - 21.0);
    assert_near(value_of(e, "c.Z[0]"), z1, 1e-12);
    assert_near(value_of(e, "c.Z[1]"), z2, 1e-12);
  }
  assert_int_equal(fdi_engine_read(e, ref_of(e, "c.U")).q, FDI_GOOD);
  fdi_engine_free(e);
}

static void test_saturation_stops_the_integrators(void **state) {
  (void)state;
  fdi_engine *e = servo("u_min = 0.0; u_max = 6.0; integrate = [1.0, 0.0];");
  /* y1 far below: u wants 5 + 0.5 * 8 = 9 > 6, so it saturates and z must not wind up. */
  for (int k = 0; k < 20; k++) {
    put(e, "y", 2.0, 20.0, FDI_GOOD);
    put(e, "sp", 10.0, 20.0, FDI_GOOD);
    fdi_engine_tick(e);
    assert_near(value_of(e, "c.U"), 6.0, 0.0);
    assert_near(value_of(e, "c.Z[0]"), 0.0, 0.0);
  }
  /* Back in range: integration resumes, on the selected output only. */
  put(e, "y", 9.0, 21.0, FDI_GOOD);
  fdi_engine_tick(e);
  assert_near(value_of(e, "c.U"), 5.0 + 0.5 + 0.25, 1e-12);
  assert_near(value_of(e, "c.Z[0]"), -0.5, 1e-12);
  assert_near(value_of(e, "c.Z[1]"), 0.0, 0.0);
  fdi_engine_free(e);
}

/* The three-tank loop (configs/three_tank_lq.cfg) with a setpoint glitch of +1e4 mm (and
 * -1e3) for 3.4 s: the pumps saturate, and once the setpoint is back the integrators unwind
 * and h1 returns to 400 mm (it stayed saturated for good when integration simply stopped on a
 * limit). */
static void test_a_setpoint_glitch_does_not_leave_the_pumps_saturated(void **state) {
  (void)state;
  const double glitches[] = {1e4, -1e3};
  for (int g = 0; g < 2; g++) {
    char *text = read_text("configs/three_tank_lq.cfg");
    const char *old = "{ name = \"sp_h1\"; type = \"source.step\"; t0 = 68.0; initial = 400.0; "
                      "final = 400.0; }";
    char *at = strstr(text, old);
    assert_non_null(at);
    const char *rep = "{ name = \"sp_h1\"; type = \"input\"; }";
    size_t n = strlen(text) + 1;
    char *cfg = malloc(n);
    snprintf(cfg, n, "%.*s%s%s", (int)(at - text), text, rep, at + strlen(old));
    free(text);
    fdi_engine *e = load_ok(cfg);
    free(cfg);
    fdi_ref sp = ref_of(e, "sp_h1.OUT"), h1 = ref_of(e, "tank.H1"), u0 = ref_of(e, "lq.U[0]");
    int saturated = 0;
    for (int k = 0; k < 1500; k++) {
      fdi_engine_write(e, sp, k >= 100 && k < 105 ? glitches[g] : 400.0, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      saturated |= k >= 100 && k < 110 &&
                   (fdi_engine_read(e, u0).v <= 0.0 || fdi_engine_read(e, u0).v >= 100.0 - 1e-9);
    }
    assert_true(saturated); /* the glitch did drive the pump to a limit */
    assert_near(fdi_engine_read(e, h1).v, 400.0, 2.0);
    double u = fdi_engine_read(e, u0).v;
    assert_true(u > 0.0 && u < 100.0);
    fdi_engine_free(e);
  }
}

static void test_bad_measurement_holds_the_command(void **state) {
  (void)state;
  fdi_engine *e = servo("");
  put(e, "y", 11.0, 20.0, FDI_GOOD);
  put(e, "sp", 10.0, 20.0, FDI_GOOD);
  fdi_engine_tick(e);
  double u = value_of(e, "c.U"), z = value_of(e, "c.Z[0]");
  put(e, "y", 1000.0, 20.0, FDI_BAD);
  for (int k = 0; k < 5; k++) fdi_engine_tick(e);
  assert_near(value_of(e, "c.U"), u, 0.0);
  assert_near(value_of(e, "c.Z[0]"), z, 0.0);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "c.U")).q, FDI_UNCERTAIN);
  fdi_engine_free(e);
}

static void test_gain_sizes_are_checked(void **state) {
  (void)state;
  const char *msg =
      load_fails("base_tick = 0.5;\n"
                 "blocks = ( { name = \"y\"; type = \"input\"; width = 2; },\n"
                 "  { name = \"c\"; type = \"lq_servo\"; y_op = [10.0, 20.0]; u_op = [5.0];\n"
                 "    kx = [0.5, -0.25, 1.0]; ki = [0.1, 0.2]; } );\n"
                 "connections = [ \"y.OUT -> c.Y\" ];\n");
  assert_non_null(strstr(msg, "test.cfg:4: block 'c' (lq_servo): parameter 'kx': has 3 elements; "
                              "nu x ny = 1 x 2 needs 2"));
  msg =
      load_fails("base_tick = 0.5;\n"
                 "blocks = ( { name = \"y\"; type = \"input\"; width = 2; },\n"
                 "  { name = \"c\"; type = \"lq_servo\"; y_op = [10.0, 20.0]; u_op = [5.0];\n"
                 "    kx = [0.5, -0.25]; ki = [0.1, 0.2];\n    integrate = [1.0, 0.0, 1.0]; } );\n"
                 "connections = [ \"y.OUT -> c.Y\" ];\n");
  assert_non_null(
      strstr(msg, "test.cfg:5: block 'c' (lq_servo): parameter 'integrate': needs 1 or 2"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_control_law_matches_hand_computation),
      cmocka_unit_test(test_saturation_stops_the_integrators),
      cmocka_unit_test(test_a_setpoint_glitch_does_not_leave_the_pumps_saturated),
      cmocka_unit_test(test_bad_measurement_holds_the_command),
      cmocka_unit_test(test_gain_sizes_are_checked),
  };
  return cmocka_run_group_tests_name("lq_servo", tests, NULL, NULL);
}
