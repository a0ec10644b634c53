/*
 * test_param_estimate.c - seed 003 section 3.2: the param_estimate block recovers K, T1, T2 of
 * the reactor's valve-to-temperature lag exactly from noise-free batches (output error and ARX),
 * in batch and moving modes; the distance is the formula over its own outputs; its statuses are
 * named; and the 40-batch experiment of configs/reactor_batches.cfg shows what figures 7 and 8
 * show (the fouled batches leave the normal cluster, mainly along the fast time constant, and the
 * distance crosses its limit before the maintenance and falls back after it).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../blocks/linalg.h"
#include "support.h"

/* The reactor with a noise-free sensor of lag `tau` and batches of random valve steps; the
 * estimator in the same task. */
static fdi_engine *reactor_lag(double tau, const char *pe_params) {
  char cfg[4096];
  snprintf(
      cfg, sizeof cfg,
      "blocks = ( { name = \"batch\"; type = \"source.profile\"; columns = 2;"
      "   points = [40.0, 1.0, 40.0, 0.0]; hold = 3000.0; ramp = 0.0; dither = [8.0, 0.0];"
      "   dither_period = 300.0; },"
      " { name = \"reactor\"; type = \"plant.jacket_reactor\"; K = -0.5; T1 = 120.0;"
      "   T2 = 900.0; dead_time = 30.0; tau_sensor = %g; fouling_lag = 0.0; },"
      " { name = \"pe\"; type = \"param_estimate\"; dead_time = 30.0; %s } );"
      "connections = [ \"batch.OUT[0] -> reactor.VALVE\", \"batch.OUT[0] -> pe.U\","
      "  \"reactor.T_MEAS -> pe.Y\", \"batch.OUT[1] -> pe.TRIGGER\" ];"
      "tasks = ( { name = \"a\"; period = 10.0; blocks = [\"batch\", \"reactor\", \"pe\"]; } );",
      tau, pe_params);
  return load_ok(cfg);
}

/* ... with a clean sensor (its lag 1 ms) */
static fdi_engine *reactor(const char *pe_params) { return reactor_lag(0.001, pe_params); }

static void recovers_exactly(const char *params, double tol) {
  fdi_engine *e = reactor(params);
  int seen = 0;
  for (int k = 0; k < 3 * 600; k++) { /* three batches of 6000 s */
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (value_of(e, "pe.COUNT") > seen) {
      seen = (int)value_of(e, "pe.COUNT");
      assert_near(value_of(e, "pe.THETA[0]"), -0.5, 0.5 * tol);
      assert_near(value_of(e, "pe.THETA[1]"), 120.0, 120.0 * tol);
      assert_near(value_of(e, "pe.THETA[2]"), 900.0, 900.0 * tol);
      assert_near(value_of(e, "pe.STATUS"), 1.0, 0.0); /* learning (5 by default) */
    }
  }
  assert_int_equal(seen, 3);
  fdi_engine_free(e);
}

/* Noise-free data of the exact model: the output-error fit from a guess far off (K = 1, T = 10
 * and 100 s), and ARX's least squares, give Theta back. */
static void test_recovers_k_t1_t2_exactly(void **state) {
  (void)state;
  recovers_exactly("", 1e-4);
  recovers_exactly("method = \"arx\";", 1e-5); /* the plant is integrated to 1e-6 */
}

/* fdi_expm, which the physical fit discretises with, against closed forms: a rotation
 * exp([0 w; -w 0]) = [cos w, sin w; -sin w, cos w] at a large angle (many squarings), and the
 * zero-order hold of one lag, exp([-h/T h/T; 0 0]) = [a, 1 - a; 0, 1], a = e^(-h/T). */
static void test_matrix_exponential(void **state) {
  (void)state;
  const double w = 7.3, R[4] = {0.0, w, -w, 0.0};
  double E[4];
  assert_int_equal(fdi_expm(R, E, 2), 0);
  assert_near(E[0], cos(w), 1e-13);
  assert_near(E[1], sin(w), 1e-13);
  assert_near(E[2], -sin(w), 1e-13);
  assert_near(E[3], cos(w), 1e-13);
  const double h = 10.0, T = 3.0, Z[4] = {-h / T, h / T, 0.0, 0.0};
  assert_int_equal(fdi_expm(Z, E, 2), 0);
  assert_near(E[0], exp(-h / T), 1e-15);
  assert_near(E[1], 1.0 - exp(-h / T), 1e-15);
  assert_near(E[2], 0.0, 0.0);
  assert_near(E[3], 1.0, 1e-15);
  const double nan_m[1] = {NAN};
  assert_int_equal(fdi_expm(nan_m, E, 1), -1);
}

/* Eq. 21: with the jacket's lag known (120 s), the physical fit gives the reactor's lag and the
 * sensor's (40 s here) back from noise-free batches, and DPHYS is PHYS against the mean of the
 * learning batches (all equal here: 0). The second-order THETA is the same as without it. */
static void test_physical_parameters_exactly(void **state) {
  (void)state;
  fdi_engine *e = reactor_lag(40.0, "known_lag = 120.0; learn = 2;");
  fdi_engine *plain = reactor_lag(40.0, "learn = 2;");
  int seen = 0;
  for (int k = 0; k < 3 * 600; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_int_equal(fdi_engine_tick(plain), FDI_OK);
    if (value_of(e, "pe.COUNT") > seen) {
      seen = (int)value_of(e, "pe.COUNT");
      assert_near(value_of(e, "pe.PHYS[0]"), -0.5, 0.5e-4);
      assert_near(value_of(e, "pe.PHYS[1]"), 900.0, 900e-4);
      assert_near(value_of(e, "pe.PHYS[2]"), 40.0, 40e-4);
      for (int i = 0; i < 3; i++) {
        char name[32];
        snprintf(name, sizeof name, "pe.THETA[%d]", i);
        assert_true(value_of(e, name) == value_of(plain, name));
      }
      /* a 40 s sensor lag is not a second-order lag: THETA's fast lag carries it */
      assert_true(value_of(e, "pe.THETA[1]") > 150.0);
    }
  }
  assert_int_equal(seen, 3);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "pe.DPHYS[2]")).q, FDI_GOOD);
  assert_near(value_of(e, "pe.DPHYS[2]"), 0.0, 40e-4);
  assert_int_equal(fdi_engine_read(plain, ref_of(plain, "pe.PHYS[2]")).q, FDI_BAD);
  fdi_engine_free(e);
  fdi_engine_free(plain);
  /* phys0 given: DPHYS against it from the first estimate, no learning */
  e = reactor_lag(40.0, "known_lag = 120.0; phys0 = [-0.5, 900.0, 10.0];");
  for (int k = 0; k < 600; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pe.COUNT"), 1.0, 0.0);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "pe.DPHYS[2]")).q, FDI_GOOD);
  assert_near(value_of(e, "pe.DPHYS[2]"), 30.0, 40e-4);
  assert_near(value_of(e, "pe.DPHYS[1]"), 0.0, 900e-4);
  fdi_engine_free(e);
  /* the physical fit is output error's; phys0 needs it and three values */
  const char *head = "blocks = ( { name = \"c\"; type = \"constant\"; value = 1.0; },"
                     " { name = \"pe\"; type = \"param_estimate\"; ";
  const char *tail = " } ); connections = [ \"c.OUT -> pe.U\", \"c.OUT -> pe.Y\","
                     " \"c.OUT -> pe.TRIGGER\" ]; base_tick = 1.0;";
  const char *bad[][2] = {
      {"method = \"arx\"; known_lag = 120.0;", "physical fit is by output error"},
      {"phys0 = [-0.5, 900.0, 10.0];", "known_lag is 0"},
      {"known_lag = 120.0; phys0 = [1.0, 2.0];", "[K, T_slow, T_fast] needs 3"}};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg, "%s%s%s", head, bad[i][0], tail);
    const char *msg = load_fails(cfg);
    if (!strstr(msg, bad[i][1])) fail_msg("%s: %s", bad[i][0], msg);
  }
}

/* Moving mode: the last 300 samples (fewer at first), every 100 scans, no trigger wired. */
static void test_moving_window(void **state) {
  (void)state;
  fdi_engine *e = load_ok(
      "blocks = ( { name = \"v\"; type = \"source.profile\"; columns = 1; points = [40.0];"
      "   hold = 1e6; dither = 8.0; dither_period = 300.0; },"
      " { name = \"reactor\"; type = \"plant.jacket_reactor\"; tau_sensor = 0.001; dead_time = "
      "30.0; },"
      " { name = \"pe\"; type = \"param_estimate\"; mode = \"moving\"; window = 300; every = 100;"
      "   dead_time = 30.0; } );"
      "connections = [ \"v.OUT -> reactor.VALVE\", \"v.OUT -> pe.U\", \"reactor.T_MEAS -> pe.Y\" ];"
      "tasks = ( { name = \"a\"; period = 10.0; blocks = [\"v\", \"reactor\", \"pe\"]; } );");
  for (int k = 0; k < 1000; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pe.COUNT"), 10.0, 0.0); /* at 100, 200, .. 1000 samples */
  assert_near(value_of(e, "pe.THETA[1]"), 120.0, 0.05);
  assert_near(value_of(e, "pe.THETA[2]"), 900.0, 0.5);
  assert_near(value_of(e, "pe.STATUS"), 0.0, 0.0);
  fdi_engine_free(e);
}

/* With theta0 and spread given, DIST is the weighted distance of THETA, and SYMPTOM its
 * comparison with the limit; a given spread that is not positive is refused. */
static void test_distance_is_the_formula(void **state) {
  (void)state;
  fdi_engine *e = reactor("theta0 = [-0.45, 100.0, 1000.0]; spread = [0.01, 5.0, 20.0];"
                          " distance = \"weighted\"; limit = 4.0;");
  for (int k = 0; k < 600; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  double d = 0.0;
  const double t0[3] = {-0.45, 100.0, 1000.0}, sd[3] = {0.01, 5.0, 20.0};
  for (int i = 0; i < 3; i++) {
    char name[32];
    snprintf(name, sizeof name, "pe.THETA[%d]", i);
    double th = value_of(e, name);
    snprintf(name, sizeof name, "pe.DTHETA[%d]", i);
    assert_near(value_of(e, name), th - t0[i], 1e-12);
    d += pow((th - t0[i]) / sd[i], 2);
  }
  assert_near(value_of(e, "pe.DIST"), sqrt(d), 1e-9);
  assert_true(sqrt(d) > 4.0); /* K is 5 sigma off, T_fast 4 */
  assert_near(value_of(e, "pe.SYMPTOM"), 1.0, 0.0);
  assert_near(value_of(e, "pe.STATUS"), 0.0, 0.0);
  fdi_engine_free(e);
  const char *msg =
      load_fails("blocks = ( { name = \"c\"; type = \"constant\"; value = 1.0; },"
                 " { name = \"pe\"; type = \"param_estimate\"; theta0 = [1.0, 2.0, 3.0];"
                 "   spread = [1.0, 0.0, 1.0]; } );"
                 "connections = [ \"c.OUT -> pe.U\", \"c.OUT -> pe.Y\", \"c.OUT -> pe.TRIGGER\" ];"
                 "base_tick = 1.0;");
  assert_non_null(strstr(msg, "'spread'"));
  assert_non_null(strstr(msg, "standard deviations are > 0"));
}

/* Statuses: batch mode without a trigger says so; a batch without excitation is singular; a
 * batch longer than max_samples is used in part, and says so. */
static void test_statuses_are_named(void **state) {
  (void)state;
  fdi_engine *e = load_ok("blocks = ( { name = \"c\"; type = \"constant\"; value = 1.0; },"
                          " { name = \"pe\"; type = \"param_estimate\"; } );"
                          "connections = [ \"c.OUT -> pe.U\", \"c.OUT -> pe.Y\" ];"
                          "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"c\", \"pe\"]; } );");
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pe.STATUS"), 2.0, 0.0);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "pe.THETA[0]")).q, FDI_BAD);
  fdi_engine_free(e);
  /* constant valve: nothing to identify */
  e = load_ok("blocks = ( { name = \"t\"; type = \"source.profile\"; columns = 1;"
              "   points = [1.0, 0.0]; hold = 600.0; ramp = 0.0; },"
              " { name = \"reactor\"; type = \"plant.jacket_reactor\"; },"
              " { name = \"v\"; type = \"constant\"; value = 40.0; },"
              " { name = \"pe\"; type = \"param_estimate\"; } );"
              "connections = [ \"v.OUT -> reactor.VALVE\", \"v.OUT -> pe.U\","
              "  \"reactor.T_MEAS -> pe.Y\", \"t.OUT -> pe.TRIGGER\" ];"
              "tasks = ( { name = \"a\"; period = 10.0; blocks = [\"t\", \"v\", \"reactor\","
              " \"pe\"]; } );");
  for (int k = 0; k < 70; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pe.STATUS"), 4.0, 0.0);
  assert_near(value_of(e, "pe.COUNT"), 0.0, 0.0);
  fdi_engine_free(e);
  e = reactor("max_samples = 100;");
  for (int k = 0; k < 600; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "pe.STATUS"), 6.0, 0.0);
  assert_near(value_of(e, "pe.COUNT"), 1.0, 0.0);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "pe.THETA[0]")).q, FDI_UNCERTAIN);
  assert_near(value_of(e, "pe.THETA[1]"), 120.0, 0.1); /* 100 samples still identify it */
  fdi_engine_free(e);
}

/* Eq. 21 on the 40 batches (known_lag = 120 in both batch configs): the physical fit's sensor
 * lag follows the plant's, 10 s clean and 10 + 3 (b - 8) s in batch b = 9..32 (within 4 s on
 * average, 10 s at worst, against noise that moves THETA's fast lag by 20-60 s); K and the
 * reactor's lag stay within 20 % of -0.5 and 900 s in every batch (measured: 10 % open loop,
 * 15 % under the loop, the two moving together); DPHYS at batch 32 is more than 50 s. */
static double phys[41][3], dphys[41]; /* run_batches' physical fits, by batch */
static void sensor_lag_tracked(const char *which) {
  double sum = 0.0, worst = 0.0;
  for (int b = 1; b <= 32; b++) {
    double err = fabs(phys[b][2] - (b <= 8 ? 10.0 : 10.0 + 3.0 * (b - 8)));
    sum += err, worst = fmax(worst, err);
  }
  for (int b = 1; b <= 40; b++)
    if (!(fabs(phys[b][0] / -0.5 - 1.0) < 0.2 && fabs(phys[b][1] / 900.0 - 1.0) < 0.2))
      fail_msg("%s, batch %d: K %.4f, reactor lag %.1f s", which, b, phys[b][0], phys[b][1]);
  print_message("%s: sensor lag within %.1f s on average, %.1f s at worst; batch 32: %.1f s,"
                " DPHYS %.1f s\n",
                which, sum / 32, worst, phys[32][2], dphys[32]);
  assert_true(sum / 32 < 4.0);
  assert_true(worst < 10.0);
  assert_true(dphys[32] > 50.0);
}

/* Figures 7 and 8 (configs/reactor_batches.cfg, 40 batches, noise 0.05 K): the estimates of the
 * 8 clean batches form the normal cluster; as the deposit grows the fast time constant rises far
 * more than the others move; the distance is above its limit for every batch from 16 to 32 and
 * below it for every batch after the maintenance. */
/* The 40 batches' estimates and distances of a batch config, by pe.COUNT. */
static void run_batches(const char *config, double th[41][3], double dist[41]) {
  fdi_engine *e = load_file_ok(config, NULL);
  int n = 0;
  while (n < 40) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (value_of(e, "pe.COUNT") > n) {
      n = (int)value_of(e, "pe.COUNT");
      for (int i = 0; i < 3; i++) {
        char name[32];
        snprintf(name, sizeof name, "pe.THETA[%d]", i);
        th[n][i] = value_of(e, name);
        snprintf(name, sizeof name, "pe.PHYS[%d]", i);
        phys[n][i] = value_of(e, name);
      }
      dist[n] = value_of(e, "pe.DIST");
      dphys[n] = value_of(e, "pe.DPHYS[2]");
    }
  }
  fdi_engine_free(e);
}

static void test_forty_batches(void **state) {
  (void)state;
  double th[41][3], dist[41];
  run_batches("configs/reactor_batches.cfg", th, dist);
  double limit = 7.5, clean[3] = {0, 0, 0};
  for (int b = 1; b <= 8; b++)
    for (int i = 0; i < 3; i++) clean[i] += th[b][i] / 8;
  for (int b = 16; b <= 32; b++)
    if (!(dist[b] > limit)) fail_msg("batch %d: distance %.2f, not above %.1f", b, dist[b], limit);
  for (int b = 33; b <= 40; b++)
    if (!(dist[b] < limit)) fail_msg("batch %d: distance %.2f after the cleaning", b, dist[b]);
  /* along T_fast: at batch 32 it has more than doubled; K and T_slow moved by less than 25 % */
  assert_true(th[32][1] > 2.0 * clean[1]);
  assert_true(fabs(th[32][0] / clean[0] - 1.0) < 0.25);
  assert_true(fabs(th[32][2] / clean[2] - 1.0) < 0.25);
  sensor_lag_tracked("open loop");
}

/* The same under the PFC loop (configs/reactor_batches_pfc.cfg: the valve is the controller's,
 * the excitation its answer to setpoint steps): the clean batches' K and T_fast as in open loop
 * (within 10 % of -0.5 and of the open loop's 136 s), the distance first above the limit no
 * later than the open loop's batch 15 and above it through batch 32, below it after the cleaning.
 */
static void test_forty_batches_under_the_pfc_loop(void **state) {
  (void)state;
  double th[41][3], dist[41], clean[3] = {0, 0, 0};
  run_batches("configs/reactor_batches_pfc.cfg", th, dist);
  for (int b = 1; b <= 8; b++)
    for (int i = 0; i < 3; i++) clean[i] += th[b][i] / 8;
  assert_true(fabs(clean[0] / -0.5 - 1.0) < 0.1);
  assert_true(fabs(clean[1] / 136.0 - 1.0) < 0.1);
  int first = 0;
  for (int b = 9; b <= 32 && !first; b++)
    if (dist[b] > 7.5) first = b;
  print_message("under the loop: the distance first above 7.5 at batch %d\n", first);
  assert_true(first >= 9 && first <= 15);
  for (int b = first; b <= 32; b++)
    if (!(dist[b] > 7.5)) fail_msg("batch %d: distance %.2f, not above 7.5", b, dist[b]);
  for (int b = 33; b <= 40; b++)
    if (!(dist[b] < 7.5)) fail_msg("batch %d: distance %.2f after the cleaning", b, dist[b]);
  sensor_lag_tracked("under the loop");
}

/* The block's physical fit against scipy's (scripts/reactor_physical.py: expm, lstsq and
 * least_squares, none of the block's code) on both batch configs: K within 1e-4 relative, the
 * lags within 1e-4 of the reactor's lag. */
static void test_physical_fit_against_scipy(void **state) {
  (void)state;
  if (system("/usr/bin/python3 -c 'import numpy, scipy' 2> /dev/null") != 0) {
    print_message("no numpy/scipy: the cross-check is skipped\n");
    return;
  }
  const char *configs[] = {"configs/reactor_batches.cfg", "configs/reactor_batches_pfc.cfg"};
  for (int i = 0; i < 2; i++) {
    char cmd[512];
    snprintf(cmd, sizeof cmd,
             "scripts/reactor_physical.py --fdi %s/fdi --config %s --check 1e-4 > /dev/null",
             build_dir(), configs[i]);
    if (system(cmd) != 0) fail_msg("%s: the block and scipy differ (%s)", configs[i], cmd);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_recovers_k_t1_t2_exactly),
      cmocka_unit_test(test_matrix_exponential),
      cmocka_unit_test(test_physical_parameters_exactly),
      cmocka_unit_test(test_moving_window),
      cmocka_unit_test(test_distance_is_the_formula),
      cmocka_unit_test(test_statuses_are_named),
      cmocka_unit_test(test_forty_batches),
      cmocka_unit_test(test_forty_batches_under_the_pfc_loop),
      cmocka_unit_test(test_physical_fit_against_scipy),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
