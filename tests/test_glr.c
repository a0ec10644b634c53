/* test_glr.c - the likelihood-ratio test for incipient faults (blocks/glr.c) against closed
 * forms: the statistic of a noise-free ramp, its whitened energy under a vector autoregression
 * computed here independently, the chi-square law of one candidate under the noise it is
 * designed for, isolation by direction, and bad input. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "support.h"

/* A diagram of two inputs (R of width w, PHI of width f) into a glr block with `params`. */
static fdi_engine *load_glr(int w, int f, int phi, const char *params) {
  char cfg[4096];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\n"
           "blocks = ( { name = \"r\"; type = \"input\"; width = %d; },\n"
           "  { name = \"phi\"; type = \"input\"; width = %d; },\n"
           "  { name = \"reset\"; type = \"input\"; },\n"
           "  { name = \"t\"; type = \"glr\"; width = %d; faults = %d; %s } );\n"
           "connections = [ \"r.OUT -> t.R\" %s, \"reset.OUT -> t.RESET\" ];\n",
           w, f, w, f, params, phi ? ", \"phi.OUT -> t.PHI\"" : "");
  return load_ok(cfg);
}

static void put(fdi_engine *e, const char *port, int i, double v, fdi_quality q) {
  char name[32];
  snprintf(name, sizeof name, "%s.OUT[%d]", port, i);
  assert_int_equal(fdi_engine_write(e, ref_of(e, name), v, q), FDI_OK);
}

static double out(fdi_engine *e, const char *port, int i) {
  char name[32];
  snprintf(name, sizeof name, "t.%s[%d]", port, i);
  return value_of(e, name);
}

static int quality(fdi_engine *e, const char *name) {
  return fdi_engine_read(e, ref_of(e, name)).q;
}

/* A noise-free ramp theta (k - k0) from scan k0, white noise of unit variance: the candidate at
 * k0 fits it exactly, so G = theta^2 sum_{u=0..U} u^2 = theta^2 U (U + 1) (2U + 1) / 6, the slope
 * theta and the onset k0. */
static void test_ramp_in_white_noise_closed_form(void **state) {
  (void)state;
  fdi_engine *e = load_glr(1, 1, 0, "noise = 1.0; directions = [1.0]; window = 500.0; h = 1e9;");
  const double theta = 0.03;
  const int k0 = 40, K = 300;
  for (int k = 0; k <= K; k++) {
    put(e, "r", 0, k >= k0 ? theta * (k - k0) : 0.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
  }
  double U = K - k0;
  assert_near(out(e, "G", 0), theta * theta * U * (U + 1) * (2 * U + 1) / 6.0, 1e-9 * U * U * U);
  assert_near(out(e, "SLOPE", 0), theta, 1e-12);
  assert_near(value_of(e, "t.ONSET"), k0, 1e-9);
  assert_near(value_of(e, "t.DETECT"), 0.0, 0.0);
  fdi_engine_free(e);
}

/* Two channels, a VAR(2) noise model with a full innovation covariance, a time-varying
 * regressor, a fault along v from k0: fed the noise-free signature, the best candidate is k0
 * and G equals the energy of the whitened signature, e = L^-1 (m - A1 m(-1) - A2 m(-2)), m zero
 * before k0, computed here directly (L L' = S by hand). */
static void test_whitened_signature_energy_under_a_var2(void **state) {
  (void)state;
  const double A1[4] = {0.5, 0.2, -0.1, 0.4}, A2[4] = {0.1, 0.0, 0.05, -0.2};
  const double S[4] = {1.0, 0.3, 0.3, 0.5}, v[2] = {0.6, -1.0}, theta = 0.02;
  char params[512];
  snprintf(params, sizeof params,
           "order = 2; ar = [%f, %f, %f, %f, %f, %f, %f, %f]; noise = [%f, %f, %f, %f];\n"
           "    directions = [%f, 0.0, %f, 1.0]; window = 400.0; h = 1e9; mu = [0.5, -0.25];",
           A1[0], A1[1], A1[2], A1[3], A2[0], A2[1], A2[2], A2[3], S[0], S[1], S[2], S[3], v[0],
           v[1]);
  fdi_engine *e = load_glr(2, 2, 1, params);
  double l11 = sqrt(S[0]), l21 = S[2] / l11, l22 = sqrt(S[3] - l21 * l21);
  const int k0 = 25, K = 240;
  double m[2][2] = {{0}}, energy = 0.0; /* m[0] one sample back, m[1] two */
  for (int k = 0; k <= K; k++) {
    double phi = 1.0 + 0.5 * sin(0.1 * k), now[2];
    for (int i = 0; i < 2; i++) now[i] = k >= k0 ? v[i] * theta * (k - k0) * phi : 0.0;
    put(e, "r", 0, 0.5 + now[0], FDI_GOOD);
    put(e, "r", 1, -0.25 + now[1], FDI_GOOD);
    put(e, "phi", 0, phi, FDI_GOOD);
    put(e, "phi", 1, 1.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double w[2];
    for (int i = 0; i < 2; i++)
      w[i] = now[i] - A1[2 * i] * m[0][0] - A1[2 * i + 1] * m[0][1] - A2[2 * i] * m[1][0] -
             A2[2 * i + 1] * m[1][1];
    double e1 = w[0] / l11, e2 = (w[1] - l21 * e1) / l22;
    if (k >= k0) energy += e1 * e1 + e2 * e2;
    memcpy(m[1], m[0], sizeof m[0]);
    memcpy(m[0], now, sizeof now);
  }
  assert_true(energy > 10.0);
  assert_near(out(e, "G", 0), energy, 1e-9 * energy);
  assert_near(out(e, "SLOPE", 0), theta, 1e-12);
  assert_near(value_of(e, "t.ONSET"), k0, 1e-9);
  assert_true(out(e, "G", 1) < out(e, "G", 0)); /* the wrong direction fits worse */
  fdi_engine_free(e);
}

/* Gaussian samples from a xorshift generator (Box-Muller). */
static unsigned long long rng_state = 88172645463325252ull;
static double gauss(void) { return gauss_draw(&rng_state); }

/* Under the noise it is designed for (here AR(1), a = 0.8, innovations of variance 0.25), one
 * candidate's G is chi-square with one degree of freedom: P(G > 3.841) = 0.05, over 4000 runs
 * within 4 standard errors. The same noise judged as white (order 0, its marginal variance)
 * exceeds it far more often: the whitening is what makes the test's level. */
static void test_one_candidate_is_chi_square_under_its_noise(void **state) {
  (void)state;
  const int runs = 4000, K = 150;
  for (int whiten = 1; whiten >= 0; whiten--) {
    fdi_engine *e = load_glr(1, 1, 0,
                             whiten ? "order = 1; ar = [0.8]; noise = 0.25; directions = [1.0]; "
                                      "window = 1e5; spacing = 1e5; h = 1e9;"
                                    : "noise = 0.6944444444444444; directions = [1.0]; "
                                      "window = 1e5; spacing = 1e5; h = 1e9;");
    fdi_ref reset = ref_of(e, "reset.OUT");
    int over = 0;
    for (int r = 0; r < runs; r++) {
      double x = gauss() * 0.5 / sqrt(1.0 - 0.64);
      for (int k = 0; k < K; k++) {
        put(e, "r", 0, x, FDI_GOOD);
        fdi_engine_write(e, reset, k == 0 ? 1.0 : 0.0, FDI_GOOD);
        assert_int_equal(fdi_engine_tick(e), FDI_OK);
        x = 0.8 * x + 0.5 * gauss();
      }
      over += out(e, "G", 0) > 3.841459;
    }
    double p = (double)over / runs, se = sqrt(0.05 * 0.95 / runs);
    if (whiten) {
      if (fabs(p - 0.05) > 4.0 * se)
        fail_msg("P(G > 3.84) = %.4f, expected 0.05 +/- %.4f", p, 4 * se);
    } else if (p < 0.15) {
      fail_msg("judged as white, the AR(1) noise exceeded 3.84 in only %.4f of the runs", p);
    }
    fdi_engine_free(e);
  }
}

/* Two channels, identity directions, white noise: a ramp on channel 2 is detected, then named
 * fault 2 once DETECT has held `confirm` s (-3 before), with G_2 over its h and G_1 under. */
static void test_a_ramp_is_isolated_by_its_direction(void **state) {
  (void)state;
  fdi_engine *e = load_glr(2, 2, 0,
                           "noise = 0.01; directions = [1.0, 0.0, 0.0, 1.0]; window = 300.0;"
                           " spacing = 5.0; h = [30.0, 40.0]; confirm = 20.0;");
  int detected_at = -1, named_at = -1, unconfirmed = 0;
  for (int k = 0; k < 400; k++) {
    put(e, "r", 0, 0.1 * gauss(), FDI_GOOD);
    put(e, "r", 1, 0.1 * gauss() + (k >= 100 ? 0.002 * (k - 100) : 0.0), FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double fault = value_of(e, "t.FAULT");
    if (k < 100) assert_near(value_of(e, "t.DETECT"), 0.0, 0.0);
    if (detected_at < 0 && value_of(e, "t.DETECT") != 0.0) detected_at = k;
    unconfirmed |= fault == -3.0;
    if (named_at < 0 && fault > 0.0) named_at = k;
  }
  assert_true(detected_at > 100 && detected_at < 250);
  assert_true(unconfirmed);
  assert_int_equal(named_at, detected_at + 20);
  assert_near(value_of(e, "t.FAULT"), 2.0, 0.0);
  assert_true(out(e, "G", 1) > 40.0 && out(e, "G", 0) < 30.0);
  assert_near(out(e, "SLOPE", 1), 0.002, 0.0005);
  fdi_engine_free(e);
}

/* A NaN residual leaves G as it was, marked BAD, and restarts the whitening; a finite glitch
 * of 1e300 is left out (OUTLIERS 1, UNCERTAIN) instead of holding a symptom for the window;
 * RESET forgets the candidates. */
static void test_bad_input_and_glitches_do_not_poison_the_test(void **state) {
  (void)state;
  fdi_engine *e = load_glr(1, 1, 0,
                           "order = 1; ar = [0.5]; noise = 1.0; directions = [1.0]; "
                           "window = 200.0; h = 25.0;");
  double x = 0.0; /* the AR(1) noise the block is told of */
  for (int k = 0; k < 100; k++) {
    put(e, "r", 0, x = 0.5 * x + gauss(), FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
  }
  double g = out(e, "G", 0);
  put(e, "r", 0, NAN, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(out(e, "G", 0), g, 0.0);
  assert_int_equal(quality(e, "t.G[0]"), FDI_BAD);
  put(e, "r", 0, 0.0, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK); /* priming the past again: one sample */
  assert_int_equal(quality(e, "t.G[0]"), FDI_UNCERTAIN);
  assert_near(out(e, "G", 0), g, 0.0);
  for (int k = 0; k < 20; k++) {
    put(e, "r", 0, x = 0.5 * x + gauss(), FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
  }
  assert_int_equal(quality(e, "t.G[0]"), FDI_GOOD);
  g = out(e, "G", 0);
  put(e, "r", 0, 1e300, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "t.OUTLIERS"), 1.0, 0.0);
  assert_int_equal(quality(e, "t.G[0]"), FDI_UNCERTAIN);
  assert_near(out(e, "G", 0), g, 0.0);
  int alarmed = 0;
  for (int k = 0; k < 150; k++) {
    put(e, "r", 0, x = 0.5 * x + gauss(), FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    alarmed |= value_of(e, "t.DETECT") != 0.0;
    assert_true(isfinite(out(e, "G", 0)) && out(e, "G", 0) < 25.0);
  }
  assert_false(alarmed);
  assert_near(value_of(e, "t.OUTLIERS"), 0.0, 0.0);
  fdi_engine_write(e, ref_of(e, "reset.OUT"), 1.0, FDI_GOOD);
  put(e, "r", 0, 0.0, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(out(e, "G", 0), 0.0, 0.0);
  fdi_engine_free(e);
}

/* Decimation: the test on 10-scan means of a ramp equals the test fed those means directly. */
static void test_decimation_is_the_mean_of_its_scans(void **state) {
  (void)state;
  fdi_engine *fine = load_glr(1, 1, 0,
                              "noise = 0.1; directions = [1.0]; window = 1000.0; h = 1e9; "
                              "decimate = 10;");
  fdi_engine *coarse =
      load_glr(1, 1, 0, "noise = 0.1; directions = [1.0]; window = 1000.0; h = 1e9;");
  double sum = 0.0;
  for (int k = 0; k < 600; k++) {
    double x = 0.3 * gauss() + (k >= 200 ? 0.001 * (k - 200) : 0.0);
    put(fine, "r", 0, x, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(fine), FDI_OK);
    sum += x;
    if (k % 10 == 9) {
      put(coarse, "r", 0, sum / 10.0, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(coarse), FDI_OK);
      sum = 0.0;
      assert_near(out(fine, "G", 0), out(coarse, "G", 0), 1e-9 * (1.0 + out(coarse, "G", 0)));
      /* the slope per second: the coarse diagram's sample is 1 s, the fine one's 10 s */
      assert_near(10.0 * out(fine, "SLOPE", 0), out(coarse, "SLOPE", 0), 1e-12);
    }
  }
  assert_true(out(coarse, "G", 0) > 10.0);
  fdi_engine_free(fine);
  fdi_engine_free(coarse);
}

/* The regressors' fault-free share (phi_gain) is taken out before the test: residuals that are
 * exactly B phi give G = 0, the same residuals judged without it a G that grows. A whitened
 * innovation of 8 sigmas weighs as 2 with clip = 2: G = (u 2)^2 / sum u^2 for one candidate. */
static void test_phi_gain_and_clip(void **state) {
  (void)state;
  for (int with = 0; with <= 1; with++) {
    fdi_engine *e = load_glr(1, 1, 1,
                             with ? "noise = 1.0; directions = [1.0]; window = 500.0; h = 1e9; "
                                    "phi_gain = [0.5];"
                                  : "noise = 1.0; directions = [1.0]; window = 500.0; h = 1e9;");
    for (int k = 0; k < 200; k++) {
      double phi = 2.0 + sin(0.05 * k);
      put(e, "r", 0, 0.5 * phi, FDI_GOOD);
      put(e, "phi", 0, phi, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
    }
    if (with)
      assert_near(out(e, "G", 0), 0.0, 1e-20);
    else
      assert_true(out(e, "G", 0) > 100.0);
    fdi_engine_free(e);
  }
  for (int clip = 0; clip <= 1; clip++) {
    fdi_engine *e = load_glr(1, 1, 0,
                             clip ? "noise = 1.0; directions = [1.0]; window = 1e4; spacing = 1e4; "
                                    "h = 1e9; clip = 2.0;"
                                  : "noise = 1.0; directions = [1.0]; window = 1e4; spacing = 1e4; "
                                    "h = 1e9;");
    const int K = 60, spike = 40; /* the one candidate's onset is scan 0 */
    for (int k = 0; k <= K; k++) {
      put(e, "r", 0, k == spike ? 8.0 : 0.0, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
    }
    double sum_u2 = K * (K + 1.0) * (2.0 * K + 1.0) / 6.0, w = clip ? 2.0 : 8.0;
    assert_near(out(e, "G", 0), (spike * w) * (spike * w) / sum_u2, 1e-12);
    fdi_engine_free(e);
  }
}

static void expect_refused(const char *params, const char *needle) {
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\nblocks = ( { name = \"r\"; type = \"input\"; width = 2; },\n"
           "  { name = \"t\"; type = \"glr\"; width = 2; faults = 2; %s } );\n"
           "connections = [ \"r.OUT -> t.R\" ];\n",
           params);
  const char *msg = load_fails(cfg);
  if (!strstr(msg, needle)) fail_msg("expected '%s' in: %s", needle, msg);
  if (!strstr(msg, "'t'") && !strstr(msg, "\"t\"") && !strstr(msg, " t"))
    fail_msg("the message does not name the block: %s", msg);
}

static void test_bad_parameters_are_refused_by_name(void **state) {
  (void)state;
  const char *ok = "noise = 1.0; directions = [1.0, 0.0, 0.0, 1.0]; window = 10.0; h = 5.0;";
  char p[512];
  snprintf(p, sizeof p, "order = 1; ar = [0.5, 0.1]; %s", ok);
  expect_refused(p, "ar");
  expect_refused("noise = 1.0; directions = [1.0, 0.0, 0.0, 0.0]; window = 10.0; h = 5.0;",
                 "column 2 is zero");
  expect_refused("noise = [1.0, 2.0, 2.0, 1.0]; directions = [1.0, 0.0, 0.0, 1.0]; "
                 "window = 10.0; h = 5.0;",
                 "positive definite");
  expect_refused("noise = 1.0; directions = [1.0, 0.0, 0.0, 1.0]; window = 10.0; "
                 "h = [5.0, 6.0, 7.0];",
                 "h");
  expect_refused("noise = 1.0; directions = [1.0, 0.0, 0.0, 1.0]; window = 1e9; h = 5.0;",
                 "window");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ramp_in_white_noise_closed_form),
      cmocka_unit_test(test_whitened_signature_energy_under_a_var2),
      cmocka_unit_test(test_one_candidate_is_chi_square_under_its_noise),
      cmocka_unit_test(test_a_ramp_is_isolated_by_its_direction),
      cmocka_unit_test(test_bad_input_and_glitches_do_not_poison_the_test),
      cmocka_unit_test(test_decimation_is_the_mean_of_its_scans),
      cmocka_unit_test(test_phi_gain_and_clip),
      cmocka_unit_test(test_bad_parameters_are_refused_by_name),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
