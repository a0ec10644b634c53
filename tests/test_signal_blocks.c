/* test_signal_blocks.c - the signal-conditioning and math blocks against closed forms: lead-lag
 * and dead time against exact discretisations, rate limits, deadbands, the totaliser's rules,
 * the characteriser's table, split range, scaling with live-zero faults, and the math blocks'
 * BAD instead of NaN. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

/* Block "b" of the given type and parameters, at period ts, fed by inputs "x" (to port IN, or
 * to the ports named in conns). */
static fdi_engine *one_block(double ts, const char *type, const char *params, const char *extra,
                             const char *conns) {
  char cfg[4096];
  snprintf(
      cfg, sizeof cfg,
      "base_tick = %.17g;\n"
      "blocks = ( { name = \"x\"; type = \"input\"; }, { name = \"b\"; type = \"%s\"; %s }%s );\n"
      "connections = [ %s ];\n",
      ts, type, params, extra ? extra : "", conns ? conns : "\"x.OUT -> b.IN\"");
  return load_ok(cfg);
}

static fdi_signal step_with(fdi_engine *e, double x, uint8_t q, const char *out) {
  assert_int_equal(fdi_engine_write(e, ref_of(e, "x.OUT"), x, q), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  return fdi_engine_read(e, ref_of(e, out));
}

/* The sampled unit-step response of K (T1 s + 1) / (T2 s + 1) is K [1 - (1 - T1/T2) e^(-t/T2)],
 * for a lead (T1 > T2) and a lag (T1 < T2). */
static void test_lead_lag_step_response_is_exact(void **state) {
  (void)state;
  const double cases[2][2] = {{6.0, 2.0}, {1.0, 4.0}};
  for (int c = 0; c < 2; c++) {
    char par[128];
    snprintf(par, sizeof par, "K = 1.5; T1 = %g; T2 = %g;", cases[c][0], cases[c][1]);
    fdi_engine *e = one_block(0.25, "lead_lag", par, NULL, NULL);
    assert_near(step_with(e, 0.0, FDI_GOOD, "b.OUT").v, 0.0, 0.0);
    for (int k = 0; k < 80; k++) {
      double y = step_with(e, 1.0, FDI_GOOD, "b.OUT").v, t = 0.25 * k;
      double want = 1.5 * (1.0 - (1.0 - cases[c][0] / cases[c][1]) * exp(-t / cases[c][1]));
      assert_near(y, want, 1e-12);
    }
    fdi_engine_free(e);
  }
}

/* T = 2.5 s at 0.5 s is 5 samples, at 0.1 s 25: OUT(k) = IN(k - d) exactly, `initial` before,
 * a BAD sample (or a NaN) comes out BAD d samples later. */
static void test_dead_time_is_sized_from_the_period(void **state) {
  (void)state;
  const double ts[2] = {0.5, 0.1};
  const int d[2] = {5, 25};
  for (int c = 0; c < 2; c++) {
    fdi_engine *e = one_block(ts[c], "dead_time", "T = 2.5; initial = -1.0;", NULL, NULL);
    for (int k = 0; k < 100; k++) {
      int bad = k == 40, nan = k == 41;
      fdi_signal y = step_with(e, nan ? NAN : sin(0.3 * k), bad ? FDI_BAD : FDI_GOOD, "b.OUT");
      if (k < d[c]) {
        assert_near(y.v, -1.0, 0.0);
      } else if (k - d[c] == 40 || k - d[c] == 41) {
        assert_int_equal(y.q, FDI_BAD);
      } else {
        assert_int_equal(y.q, FDI_GOOD);
        assert_near(y.v, sin(0.3 * (k - d[c])), 0.0);
      }
    }
    fdi_engine_free(e);
  }
}

/* rise 2 / s at 0.5 s: a step of 10 is taken at 1 a scan (RAMPING until there), an unlimited fall
 * at once; ramp_sp from a tracked PV ramps from there. */
static void test_rate_limit_and_setpoint_ramp(void **state) {
  (void)state;
  fdi_engine *e = one_block(0.5, "rate_limit", "rise = 2.0;", NULL, NULL);
  assert_near(step_with(e, 0.0, FDI_GOOD, "b.OUT").v, 0.0, 0.0);
  for (int k = 1; k <= 12; k++) {
    double y = step_with(e, 10.0, FDI_GOOD, "b.OUT").v;
    assert_near(y, fmin(k, 10.0), 1e-12);
    assert_near(value_of(e, "b.RAMPING"), k < 10 ? 1.0 : 0.0, 0.0);
  }
  assert_near(step_with(e, -5.0, FDI_GOOD, "b.OUT").v, -5.0, 0.0);
  fdi_signal held = step_with(e, 3.0, FDI_BAD, "b.OUT");
  assert_near(held.v, -5.0, 0.0);
  assert_int_equal(held.q, FDI_UNCERTAIN);
  fdi_engine_free(e);

  e = one_block(1.0, "ramp_sp", "rate = 0.5;",
                ", { name = \"pv\"; type = \"input\"; }, { name = \"trk\"; type = \"input\"; }",
                "\"x.OUT -> b.SP_TARGET\", \"pv.OUT -> b.TRK_VAL\", \"trk.OUT -> b.TRK_IN\"");
  fdi_engine_write(e, ref_of(e, "pv.OUT"), 40.0, FDI_GOOD);
  fdi_engine_write(e, ref_of(e, "trk.OUT"), 1.0, FDI_GOOD);
  assert_near(step_with(e, 50.0, FDI_GOOD, "b.OUT").v, 40.0, 0.0); /* tracking the PV */
  fdi_engine_write(e, ref_of(e, "trk.OUT"), 0.0, FDI_GOOD);
  for (int k = 1; k <= 25; k++)
    assert_near(step_with(e, 50.0, FDI_GOOD, "b.OUT").v, fmin(40.0 + 0.5 * k, 50.0), 1e-12);
  fdi_engine_free(e);
}

static void test_deadband_zone_and_hold(void **state) {
  (void)state;
  fdi_engine *e = one_block(1.0, "deadband", "width = 1.0; centre = 2.0;", NULL, NULL);
  const double in[] = {2.0, 2.9, 3.5, 0.5, 1.2, -4.0};
  const double zone[] = {0.0, 0.0, 0.5, -0.5, 0.0, -5.0};
  for (int i = 0; i < 6; i++) assert_near(step_with(e, in[i], FDI_GOOD, "b.OUT").v, zone[i], 1e-12);
  fdi_engine_free(e);
  e = one_block(1.0, "deadband", "width = 1.0; mode = \"hold\";", NULL, NULL);
  const double seq[] = {5.0, 5.9, 4.1, 6.2, 5.5, 7.3};
  const double held[] = {5.0, 5.0, 5.0, 6.2, 6.2, 7.3};
  for (int i = 0; i < 6; i++) assert_near(step_with(e, seq[i], FDI_GOOD, "b.OUT").v, held[i], 0.0);
  fdi_engine_free(e);
}

/* The totaliser: the trapezoid rule integrates a ramp a t exactly (a t^2 / 2), the rectangle
 * rule a constant c to c k Ts; RESET restarts, HOLD freezes, a BAD sample is not counted and
 * leaves the total UNCERTAIN; the limits clamp. */
static void test_integrator_rules_reset_hold_and_limits(void **state) {
  (void)state;
  const char *ports = "\"x.OUT -> b.IN\", \"r.OUT -> b.RESET\", \"h.OUT -> b.HOLD\"";
  const char *extra = ", { name = \"r\"; type = \"input\"; }, { name = \"h\"; type = \"input\"; }";
  fdi_engine *e = one_block(0.2, "integrator", "k = 2.0;", extra, ports);
  for (int k = 0; k <= 50; k++) {
    double t = 0.2 * k, y = step_with(e, 3.0 * t, FDI_GOOD, "b.OUT").v;
    assert_near(y, 2.0 * 3.0 * t * t / 2.0, 1e-9);
  }
  double total = value_of(e, "b.OUT");
  fdi_engine_write(e, ref_of(e, "h.OUT"), 1.0, FDI_GOOD);
  assert_near(step_with(e, 100.0, FDI_GOOD, "b.OUT").v, total, 0.0); /* held */
  fdi_engine_write(e, ref_of(e, "h.OUT"), 0.0, FDI_GOOD);
  fdi_engine_write(e, ref_of(e, "r.OUT"), 1.0, FDI_GOOD);
  assert_near(step_with(e, 100.0, FDI_GOOD, "b.OUT").v, 0.0, 0.0); /* reset */
  fdi_engine_free(e);

  e = one_block(0.5, "integrator", "method = \"rectangle\"; hi = 10.0;", NULL, NULL);
  for (int k = 1; k <= 8; k++) assert_near(step_with(e, 2.0, FDI_GOOD, "b.OUT").v, k, 1e-12);
  fdi_signal y = step_with(e, 2.0, FDI_BAD, "b.OUT");
  assert_near(y.v, 8.0, 0.0);
  assert_int_equal(y.q, FDI_UNCERTAIN);
  for (int k = 0; k < 10; k++) y = step_with(e, 2.0, FDI_GOOD, "b.OUT");
  assert_near(y.v, 10.0, 0.0);
  assert_near(value_of(e, "b.LIMITED"), 1.0, 0.0);
  assert_int_equal(y.q, FDI_UNCERTAIN); /* a missed sample is not forgotten until RESET */
  fdi_engine_free(e);
}

static void test_characteriser_table(void **state) {
  (void)state;
  fdi_engine *e = one_block(1.0, "characteriser",
                            "points = [0.0, 0.0, 10.0, 5.0, 20.0, 25.0, 30.0, 25.0];", NULL, NULL);
  const double x[] = {0.0, 5.0, 10.0, 12.5, 20.0, 29.0, 30.0, 3.0};
  const double fx[] = {0.0, 2.5, 5.0, 10.0, 25.0, 25.0, 25.0, 1.5};
  for (int i = 0; i < 8; i++) assert_near(step_with(e, x[i], FDI_GOOD, "b.OUT").v, fx[i], 1e-12);
  fdi_signal y = step_with(e, 45.0, FDI_GOOD, "b.OUT");
  assert_near(y.v, 25.0, 0.0);
  assert_int_equal(y.q, FDI_UNCERTAIN); /* beyond the table, clamped */
  y = step_with(e, -2.0, FDI_GOOD, "b.OUT");
  assert_near(y.v, 0.0, 0.0);
  fdi_engine_free(e);
  e = one_block(1.0, "characteriser", "points = [0.0, 0.0, 10.0, 5.0]; beyond = \"extrapolate\";",
                NULL, NULL);
  y = step_with(e, 14.0, FDI_GOOD, "b.OUT");
  assert_near(y.v, 7.0, 1e-12);
  assert_int_equal(y.q, FDI_GOOD);
  fdi_engine_free(e);
  const char *msg = load_fails("base_tick = 1.0; blocks = ( { name = \"x\"; type = \"input\"; }, "
                               "{ name = \"c\"; type = \"characteriser\"; points = [0.0, 0.0, "
                               "2.0, 1.0, 2.0, 3.0]; } ); connections = [ \"x.OUT -> c.IN\" ];");
  assert_non_null(strstr(msg, "x must increase strictly: x2 = 2 after x1 = 2"));
  msg = load_fails("base_tick = 1.0; blocks = ( { name = \"x\"; type = \"input\"; }, { name = "
                   "\"c\"; type = \"characteriser\"; points = [0.0, 0.0, 2.0, 1.0, 3.0]; } ); "
                   "connections = [ \"x.OUT -> c.IN\" ];");
  assert_non_null(strstr(msg, "not even"));
}

static void test_split_range_is_continuous_at_the_split(void **state) {
  (void)state;
  fdi_engine *e = one_block(1.0, "split_range", "a_start = 100.0; a_end = 0.0;", NULL, NULL);
  const double in[] = {-10.0, 0.0, 25.0, 50.0, 75.0, 100.0, 120.0};
  const double a[] = {100.0, 100.0, 50.0, 0.0, 0.0, 0.0, 0.0};
  const double b[] = {0.0, 0.0, 0.0, 0.0, 50.0, 100.0, 100.0};
  for (int i = 0; i < 7; i++) {
    assert_near(step_with(e, in[i], FDI_GOOD, "b.OUT_A").v, a[i], 1e-12);
    assert_near(value_of(e, "b.OUT_B"), b[i], 1e-12);
    assert_near(value_of(e, "b.BKCAL_OUT"), fmin(fmax(in[i], 0.0), 100.0), 0.0);
  }
  fdi_engine_free(e);
}

/* 4-20 mA to 0-250 degC with NAMUR NE 43's fault limits. */
static void test_scale_with_live_zero_faults(void **state) {
  (void)state;
  fdi_engine *e = one_block(1.0, "scale",
                            "in_lo = 4.0; in_hi = 20.0; out_lo = 0.0; out_hi = 250.0; unit = "
                            "\"degC\"; bad_below = 3.6; bad_above = 21.0;",
                            NULL, NULL);
  assert_near(step_with(e, 12.0, FDI_GOOD, "b.OUT").v, 125.0, 1e-12);
  assert_near(step_with(e, 20.5, FDI_GOOD, "b.OUT").v, 257.8125, 1e-12); /* over-range, usable */
  fdi_signal y = step_with(e, 3.5, FDI_GOOD, "b.OUT");                   /* a broken loop */
  assert_int_equal(y.q, FDI_BAD);
  assert_near(y.v, 257.8125, 0.0);
  assert_int_equal(step_with(e, 22.0, FDI_GOOD, "b.OUT").q, FDI_BAD);
  fdi_engine_free(e);
}

/* Division by zero and a negative root give BAD with the last good value, never NaN or Inf. */
static void test_math_blocks_give_bad_not_nan(void **state) {
  (void)state;
  const char *ab = ", { name = \"y\"; type = \"input\"; }";
  fdi_engine *e = one_block(1.0, "div", "eps = 1e-9;", ab, "\"x.OUT -> b.A\", \"y.OUT -> b.B\"");
  fdi_engine_write(e, ref_of(e, "y.OUT"), 4.0, FDI_GOOD);
  assert_near(step_with(e, 10.0, FDI_GOOD, "b.OUT").v, 2.5, 0.0);
  fdi_engine_write(e, ref_of(e, "y.OUT"), 0.0, FDI_GOOD);
  fdi_signal y = step_with(e, 10.0, FDI_GOOD, "b.OUT");
  assert_int_equal(y.q, FDI_BAD);
  assert_near(y.v, 2.5, 0.0);
  fdi_engine_write(e, ref_of(e, "y.OUT"), 1e-12, FDI_GOOD);
  assert_int_equal(step_with(e, 10.0, FDI_GOOD, "b.OUT").q, FDI_BAD);
  fdi_engine_free(e);

  e = one_block(1.0, "sqrt", "tol = 0.01;", NULL, NULL);
  assert_near(step_with(e, 9.0, FDI_GOOD, "b.OUT").v, 3.0, 0.0);
  y = step_with(e, -0.005, FDI_GOOD, "b.OUT");
  assert_near(y.v, 0.0, 0.0);
  assert_int_equal(y.q, FDI_UNCERTAIN);
  y = step_with(e, -1.0, FDI_GOOD, "b.OUT");
  assert_int_equal(y.q, FDI_BAD);
  assert_true(isfinite(y.v));
  fdi_engine_free(e);

  e = one_block(1.0, "abs", "", NULL, NULL);
  assert_near(step_with(e, -3.25, FDI_GOOD, "b.OUT").v, 3.25, 0.0);
  fdi_engine_free(e);

  const char *three = ", { name = \"v\"; type = \"constant\"; value = [4.0, -1.0, 7.0]; }";
  e = one_block(1.0, "max", "n = 3;", three, "\"v.OUT -> b.IN\"");
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "b.OUT"), 7.0, 0.0);
  fdi_engine_free(e);
  e = one_block(1.0, "min", "n = 3;", three, "\"v.OUT -> b.IN\"");
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "b.OUT"), -1.0, 0.0);
  fdi_engine_free(e);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lead_lag_step_response_is_exact),
      cmocka_unit_test(test_dead_time_is_sized_from_the_period),
      cmocka_unit_test(test_rate_limit_and_setpoint_ramp),
      cmocka_unit_test(test_deadband_zone_and_hold),
      cmocka_unit_test(test_integrator_rules_reset_hold_and_limits),
      cmocka_unit_test(test_characteriser_table),
      cmocka_unit_test(test_split_range_is_continuous_at_the_split),
      cmocka_unit_test(test_scale_with_live_zero_faults),
      cmocka_unit_test(test_math_blocks_give_bad_not_nan),
  };
  return cmocka_run_group_tests_name("signal blocks", tests, NULL, NULL);
}
