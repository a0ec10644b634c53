/*
 * test_static_limits.c - seed 003 figure 5: the static_limits block's learnt band against the
 * closed form (per-bin least-squares lines and their residual spread), the settling condition,
 * the places without a curve, and the three-tank experiment of
 * configs/three_tank_static_limits.cfg (no normal settled point flagged, the biased sensor's
 * points flagged while h3 stays inside its own normal range).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

static fdi_engine *limits(const char *params) {
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           "blocks = ( { name = \"x\"; type = \"input\"; }, { name = \"y\"; type = \"input\"; },"
           " { name = \"s\"; type = \"input\"; }, { name = \"l\"; type = \"input\"; },"
           " { name = \"m\"; type = \"static_limits\"; x_min = 0.0; x_max = 10.0; bins = 2;"
           "   min_count = 4; %s } );"
           "connections = [ \"x.OUT -> m.X\", \"y.OUT -> m.Y\", \"s.OUT -> m.S\","
           "  \"l.OUT -> m.LEARN\" ];"
           "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"x\", \"y\", \"s\", \"l\", \"m\"];"
           " } );",
           params);
  return load_ok(cfg);
}

static void put(fdi_engine *e, double x, double y, double s, double learn) {
  assert_int_equal(fdi_engine_write(e, ref_of(e, "x.OUT"), x, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_write(e, ref_of(e, "y.OUT"), y, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_write(e, ref_of(e, "s.OUT"), s, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_write(e, ref_of(e, "l.OUT"), learn, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
}

/* y = 2 x + 1 +- 0.5, each x twice (once + and once -): the first bin's line is exactly
 * 2 x + 1, its residual deviation 0.5 sqrt(n / (n - 2)); the band is k times that around it, and
 * a point is in or out by it. The second bin (x >= 5) learns y = -x + 20 the same way. */
static void test_band_is_the_closed_form(void **state) {
  (void)state;
  fdi_engine *e = limits("k = 3.0; settle_inputs = 0;");
  const double xs[] = {0.5, 1.5, 2.5, 3.5, 4.5};
  for (int i = 0; i < 5; i++)
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      put(e, xs[i], 2 * xs[i] + 1 + 0.5 * sgn, 0.0, 1.0);
      put(e, xs[i] + 5.0, -(xs[i] + 5.0) + 20 + 0.5 * sgn, 0.0, 1.0);
    }
  double sd = 0.5 * sqrt(10.0 / 8.0), w = 3.0 * sd;
  /* at x = 1.0, in the first half-bin: the first bin's line alone */
  put(e, 1.0, 3.0 + 0.9 * w, 0.0, 0.0);
  assert_near(value_of(e, "m.UPPER"), 3.0 + w, 1e-9);
  assert_near(value_of(e, "m.LOWER"), 3.0 - w, 1e-9);
  assert_near(value_of(e, "m.DEV"), 0.9, 1e-9);
  assert_near(value_of(e, "m.OUT"), 0.0, 0.0);
  assert_near(value_of(e, "m.LEARNING"), 0.0, 0.0);
  put(e, 1.0, 3.0 - 1.1 * w, 0.0, 0.0);
  assert_near(value_of(e, "m.OUT"), 1.0, 0.0);
  /* at x = 5.0, halfway between the bin centres 2.5 and 7.5: the two lines blended */
  put(e, 5.0, 0.0, 0.0, 0.0);
  assert_near(value_of(e, "m.UPPER"), 0.5 * (11.0 + 15.0) + w, 1e-9);
  /* outside [x_min, x_max]: no curve, UNCERTAIN, no symptom */
  put(e, 11.0, 100.0, 0.0, 0.0);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "m.DEV")).q, FDI_UNCERTAIN);
  assert_near(value_of(e, "m.OUT"), 0.0, 0.0);
  fdi_engine_free(e);
}

/* Settling: a point counts once S has held within band_s for settle_time; a moving S neither
 * teaches nor judges; a bin with too few samples has no curve. */
static void test_settling_and_missing_curves(void **state) {
  (void)state;
  fdi_engine *e = limits("settle_inputs = 1; settle_time = 3.0; band_s = 0.1;");
  for (int k = 0; k < 3; k++) {
    put(e, 2.0, 5.0, 1.0 * k, 1.0); /* S moving: not settled, nothing learnt */
    assert_near(value_of(e, "m.SETTLED"), 0.0, 0.0);
  }
  for (int k = 0; k < 3; k++) put(e, 2.0, 5.0, 5.0, 1.0); /* S still, but not for 3 s yet */
  assert_near(value_of(e, "m.SETTLED"), 0.0, 0.0);
  put(e, 2.0, 5.0, 5.0, 1.0);
  assert_near(value_of(e, "m.SETTLED"), 1.0, 0.0); /* 4 samples = 3 s within the band */
  put(e, 2.0, 5.0, 5.0, 0.0);
  /* one learnt sample of the 4 min_count wants: no curve */
  assert_int_equal(fdi_engine_read(e, ref_of(e, "m.UPPER")).q, FDI_UNCERTAIN);
  /* a BAD input restarts the settling */
  assert_int_equal(fdi_engine_write(e, ref_of(e, "y.OUT"), NAN, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "m.DEV")).q, FDI_BAD);
  put(e, 2.0, 5.0, 5.0, 0.0);
  assert_near(value_of(e, "m.SETTLED"), 0.0, 0.0);
  fdi_engine_free(e);
  const char *msg =
      load_fails("blocks = ( { name = \"c\"; type = \"constant\"; value = 1.0; },"
                 " { name = \"m\"; type = \"static_limits\"; x_min = 2.0; x_max = 1.0; } );"
                 "connections = [ \"c.OUT -> m.X\", \"c.OUT -> m.Y\" ]; base_tick = 1.0;");
  assert_non_null(strstr(msg, "'x_max'"));
  assert_non_null(strstr(msg, "must exceed x_min"));
}

/* The settling window's max - min, kept by monotonic queues, against the plain scan of the last
 * settle_time / Ts + 1 samples: X and S random walks with jumps (so SETTLED changes both ways),
 * values rounded to 0.1 at times (ties), and a BAD sample now and then (the window starts
 * again). SETTLED must be the brute-force answer at every one of 20 000 samples. */
static void test_settling_window_equals_the_plain_scan(void **state) {
  (void)state;
  enum { N = 20000, WINDOW = 51 }; /* settle_time 50 s at 1 s: 51 samples */
  fdi_engine *e = limits("settle_inputs = 1; settle_time = 50.0; band_s = 0.5; band_x = 0.8;");
  static double xs[N], ss[N];
  unsigned long long r = 12345;
  double x = 5.0, sv = 1.0;
  long since_bad = 0, n_settled = 0, n_moving = 0;
  for (int k = 0; k < N; k++) {
    r = r * 6364136223846793005ull + 1442695040888963407ull;
    double u1 = (double)(r >> 11) / 9007199254740992.0;
    r = r * 6364136223846793005ull + 1442695040888963407ull;
    double u2 = (double)(r >> 11) / 9007199254740992.0;
    x += 0.03 * (u1 - 0.5) + (u1 < 0.004 ? 1.0 : u1 > 0.996 ? -1.0 : 0.0);
    sv += 0.02 * (u2 - 0.5) + (u2 < 0.003 ? 0.7 : 0.0);
    if ((k / 700) % 2) x = round(x * 10.0) / 10.0, sv = round(sv * 10.0) / 10.0;
    int bad = k % 997 == 500;
    if (bad) {
      assert_int_equal(fdi_engine_write(e, ref_of(e, "y.OUT"), NAN, FDI_GOOD), FDI_OK);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      since_bad = 0;
      continue;
    }
    put(e, x, 1.0, sv, 0.0);
    xs[since_bad] = x, ss[since_bad] = sv;
    since_bad++;
    int want = 0;
    if (since_bad >= WINDOW) {
      double xlo = INFINITY, xhi = -INFINITY, slo = INFINITY, shi = -INFINITY;
      for (long i = since_bad - WINDOW; i < since_bad; i++) {
        xlo = fmin(xlo, xs[i]), xhi = fmax(xhi, xs[i]);
        slo = fmin(slo, ss[i]), shi = fmax(shi, ss[i]);
      }
      want = xhi - xlo <= 0.8 && shi - slo <= 0.5;
    }
    double got = value_of(e, "m.SETTLED");
    if (got != want) fail_msg("sample %d: SETTLED %g, the plain scan says %d", k, got, want);
    n_settled += want, n_moving += !want;
  }
  assert_true(n_settled > N / 10 && n_moving > N / 10); /* both answers tested */
  fdi_engine_free(e);
}

/* configs/three_tank_static_limits.cfg: learning to 180 000 s, normal to 240 000 s, then the
 * h3 sensor 8 mm low. No settled normal point outside the band; nearly every settled faulty one
 * outside (at least 99 %); and the faulty h3 readings inside the range h3 covered while
 * learning, so a limit on h3 alone would have said nothing. */
static void test_three_tank_experiment(void **state) {
  (void)state;
  fdi_engine *e = load_file_ok("configs/three_tank_static_limits.cfg", NULL);
  long judged[2] = {0, 0}, out[2] = {0, 0};
  double lo = INFINITY, hi = -INFINITY, flo = INFINITY, fhi = -INFINITY;
  for (long k = 0; k < 60000; k++) {
    double t = fdi_engine_time(e);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double h3 = value_of(e, "fault3.OUT");
    if (t < 180000.0) {
      lo = fmin(lo, h3), hi = fmax(hi, h3);
      continue;
    }
    int faulty = t >= 240000.0;
    if (faulty) flo = fmin(flo, h3), fhi = fmax(fhi, h3);
    if (value_of(e, "limits.SETTLED") > 0) {
      judged[faulty]++;
      out[faulty] += value_of(e, "limits.OUT") > 0;
    }
  }
  fdi_engine_free(e);
  assert_true(judged[0] > 1000 && judged[1] > 1000);
  assert_int_equal(out[0], 0);
  assert_true(out[1] >= 0.99 * judged[1]);
  assert_true(flo > lo && fhi < hi);
}

/* configs/reactor_static_limits.cfg, figure 5 on the reactor's temperature-pressure relation
 * under the PFC loop: no settled normal point outside the band, at least 99 % of the settled
 * points with the temperature sensor 1 K low outside; and scripts/reactor_static_limits.py
 * --check: the same counts, and the swept biases' measured fractions within 0.1 of what the
 * learnt band and the Antoine slope predict (the smallest bias the band sees, computed). */
static void test_reactor_temperature_pressure(void **state) {
  (void)state;
  fdi_engine *e = load_file_ok("configs/reactor_static_limits.cfg", NULL);
  long judged[2] = {0, 0}, out[2] = {0, 0};
  for (long k = 0; k < 30000; k++) {
    double t = fdi_engine_time(e);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (t < 150000.0 || !(value_of(e, "limits.SETTLED") > 0)) continue;
    int faulty = t >= 200000.0;
    judged[faulty]++;
    out[faulty] += value_of(e, "limits.OUT") > 0;
  }
  fdi_engine_free(e);
  print_message("normal %ld of %ld out, faulty %ld of %ld\n", out[0], judged[0], out[1], judged[1]);
  assert_true(judged[0] > 1000 && judged[1] > 1000);
  assert_int_equal(out[0], 0);
  assert_true(out[1] >= 0.99 * judged[1]);
  char cmd[256];
  snprintf(cmd, sizeof cmd, "scripts/reactor_static_limits.py --fdi %s/fdi --check > /dev/null",
           build_dir());
  if (system(cmd) != 0) fail_msg("%s failed", cmd);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_band_is_the_closed_form),
      cmocka_unit_test(test_settling_and_missing_curves),
      cmocka_unit_test(test_settling_window_equals_the_plain_scan),
      cmocka_unit_test(test_three_tank_experiment),
      cmocka_unit_test(test_reactor_temperature_pressure),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
