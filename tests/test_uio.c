/* test_uio.c - the unknown-input observer: its error obeys e(k+1) = F e(k) whatever the
 * unknown input does (F worked out by hand below), its residual is blind to that input and not
 * to a sensor fault, a lost sample, and the designs that cannot exist are refused and named. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fdi/rng.h"
#include "support.h"

/* The plant: 3 states, 1 known input, 2 measured states (x1, x3), an unknown input d entering
 * along E = (0.5, 0, 1)'. */
static const double A[9] = {0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9};
static const double B[3] = {1.0, 0.0, 0.5}, E[3] = {0.5, 0.0, 1.0};

/* By hand: C E = (0.5, 1)', H = E (C E)' / |C E|^2 = [0.2 0.4; 0 0; 0.4 0.8],
 * T = I - H C = [0.8 0 -0.4; 0 1 0; -0.4 0 0.2] (T E = 0), T A = [0.6 0.08 -0.36; 0 0.7 0.2;
 * -0.3 -0.04 0.18]; with K1 = [0.6 -0.36; 0 0.2; -0.3 0.18] (K1 C cancels T A's first and
 * third columns), F = T A - K1 C = [0 0.08 0; 0 0.7 0; 0 -0.04 0], eigenvalues 0, 0.7, 0. */
static const double F[9] = {0.0, 0.08, 0.0, 0.0, 0.7, 0.0, 0.0, -0.04, 0.0};

static const char *observer = "states = 3; inputs = 1; outputs = 2; unknowns = 1;\n"
                              "    A = [0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9];\n"
                              "    B = [1.0, 0.0, 0.5]; C = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0];\n"
                              "    E = [0.5, 0.0, 1.0];";

static fdi_engine *load_observer(const char *extra) {
  char cfg[4096];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\n"
           "blocks = ( { name = \"u\"; type = \"input\"; }, { name = \"y\"; type = \"input\"; "
           "width = 2; },\n"
           "  { name = \"obs\"; type = \"uio\"; %s %s },\n"
           "  { name = \"par\"; type = \"parity\"; states = 3; inputs = 1; outputs = 2;\n"
           "    A = [0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9]; B = [1.0, 0.0, 0.5];\n"
           "    C = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]; } );\n"
           "connections = [ \"u.OUT -> obs.U\", \"y.OUT -> obs.Y\", \"u.OUT -> par.U\", "
           "\"y.OUT -> par.Y\" ];\n",
           observer, extra);
  return load_ok(cfg);
}

/* One plant step: x(k+1) = A x + B u + E d; y = (x1, x3) + bias on y1. */
static void drive(fdi_engine *e, double x[3], double u, double d, double bias, fdi_quality q0) {
  assert_int_equal(fdi_engine_write(e, ref_of(e, "u.OUT"), u, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_write(e, ref_of(e, "y.OUT[0]"), x[0] + bias, q0), FDI_OK);
  assert_int_equal(fdi_engine_write(e, ref_of(e, "y.OUT[1]"), x[2], FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  double n[3];
  for (int i = 0; i < 3; i++)
    n[i] = A[i * 3] * x[0] + A[i * 3 + 1] * x[1] + A[i * 3 + 2] * x[2] + B[i] * u + E[i] * d;
  memcpy(x, n, sizeof n);
}

static double unknown_input(int k) { return 5.0 * sin(0.13 * k) + 3.0 + (k % 17 == 0 ? 4.0 : 0.0); }

static void test_the_error_obeys_f_whatever_the_unknown_input(void **state) {
  (void)state;
  fdi_engine *e = load_observer("K1 = [0.6, -0.36, 0.0, 0.2, -0.3, 0.18];");
  double x[3] = {1.0, -1.0, 2.0}, prev[3] = {0}, worst = 0.0;
  for (int k = 0; k < 60; k++) {
    double xk[3] = {x[0], x[1], x[2]};
    drive(e, x, sin(0.05 * k), unknown_input(k), 0.0, FDI_GOOD);
    double err[3];
    for (int i = 0; i < 3; i++) {
      char name[32];
      snprintf(name, sizeof name, "obs.X[%d]", i);
      err[i] = xk[i] - value_of(e, name);
    }
    if (k > 0)
      for (int i = 0; i < 3; i++) {
        double fe = F[i * 3] * prev[0] + F[i * 3 + 1] * prev[1] + F[i * 3 + 2] * prev[2];
        worst = fmax(worst, fabs(err[i] - fe));
      }
    memcpy(prev, err, sizeof err);
  }
  assert_true(worst < 1e-12);
  fdi_engine_free(e);
}

/* The designed K1 (no K1 given): the residual decays to zero through a large unknown input that
 * the parity residual of the same model shows in full; a sensor bias shows in it. */
static void test_the_residual_is_blind_to_e_d_and_not_to_a_sensor_fault(void **state) {
  (void)state;
  fdi_engine *e = load_observer("");
  double x[3] = {1.0, -1.0, 2.0}, worst_uio = 0.0, least_parity = INFINITY, biased = 0.0;
  for (int k = 0; k < 400; k++) {
    double bias = k >= 300 ? 2.0 : 0.0;
    drive(e, x, sin(0.05 * k), unknown_input(k), bias, FDI_GOOD);
    double r = hypot(value_of(e, "obs.R[0]"), value_of(e, "obs.R[1]"));
    if (k >= 100 && k < 300) {
      worst_uio = fmax(worst_uio, r);
      least_parity = fmin(least_parity, hypot(value_of(e, "par.R[0]"), value_of(e, "par.R[1]")));
    }
    if (k >= 300) biased = fmax(biased, fabs(value_of(e, "obs.R[0]")));
  }
  assert_true(worst_uio < 1e-9);
  assert_true(least_parity > 0.1); /* the parallel model never sees d: its residual carries it */
  assert_true(biased > 0.5);       /* a 2-unit bias on y1 shows */
  fdi_engine_free(e);
}

static void test_a_lost_sample_is_predicted_and_named(void **state) {
  (void)state;
  fdi_engine *e = load_observer("");
  double x[3] = {0.0, 0.0, 0.0};
  for (int k = 0; k < 100; k++) drive(e, x, sin(0.05 * k), 0.0, 0.0, FDI_GOOD);
  drive(e, x, sin(0.05 * 100), 0.0, 0.0, FDI_BAD);
  fdi_signal r0 = fdi_engine_read(e, ref_of(e, "obs.R[0]")),
             r1 = fdi_engine_read(e, ref_of(e, "obs.R[1]"));
  assert_int_equal(r0.q, FDI_BAD);
  assert_int_equal(r1.q, FDI_UNCERTAIN);
  assert_true(fabs(r1.v) < 1e-6); /* the prediction stood in well on a quiet plant */
  for (int k = 101; k < 130; k++) drive(e, x, sin(0.05 * k), 0.0, 0.0, FDI_GOOD);
  r0 = fdi_engine_read(e, ref_of(e, "obs.R[0]"));
  assert_int_equal(r0.q, FDI_GOOD);
  assert_true(fabs(r0.v) < 1e-6);
  fdi_engine_free(e);
}

/* With the plant's noise covariances K1 is designed for them (an unknown-input Kalman filter):
 * under process noise, sensor noise two hundred times larger on y1 than on y2 and the unknown
 * input, its estimate of the unmeasured state x2 is better than the unit-covariance design's,
 * and neither is biased by d. */
static void test_noise_covariances_make_it_an_unknown_input_kalman_filter(void **state) {
  (void)state;
  fdi_engine *plain = load_observer(""), *tuned = load_observer("Q = 0.01; R = [4.0, 0.02];");
  fdi_rng rng;
  fdi_rng_seed(&rng, 9);
  double x[3] = {0, 0, 0}, mse[2] = {0, 0}, bias[2] = {0, 0};
  const int N = 20000;
  for (int k = 0; k < N + 200; k++) {
    double u = sin(0.05 * k), d = unknown_input(k);
    double y0 = x[0] + 2.0 * fdi_rng_normal(&rng), y1 = x[2] + sqrt(0.02) * fdi_rng_normal(&rng);
    fdi_engine *e[2] = {plain, tuned};
    for (int i = 0; i < 2; i++) {
      fdi_engine_write(e[i], ref_of(e[i], "u.OUT"), u, FDI_GOOD);
      fdi_engine_write(e[i], ref_of(e[i], "y.OUT[0]"), y0, FDI_GOOD);
      fdi_engine_write(e[i], ref_of(e[i], "y.OUT[1]"), y1, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e[i]), FDI_OK);
      if (k < 200) continue;
      double err = x[1] - value_of(e[i], "obs.X[1]"); /* the state no sensor reads */
      mse[i] += err * err, bias[i] += err;
    }
    double n[3];
    for (int i = 0; i < 3; i++)
      n[i] = A[i * 3] * x[0] + A[i * 3 + 1] * x[1] + A[i * 3 + 2] * x[2] + B[i] * u + E[i] * d +
             0.1 * fdi_rng_normal(&rng);
    memcpy(x, n, sizeof n);
  }
  printf("uio: mean squared error of x2, unit design %.4f, noise design %.4f\n", mse[0] / N,
         mse[1] / N);
  assert_true(mse[1] < 0.8 * mse[0]);
  for (int i = 0; i < 2; i++) assert_true(fabs(bias[i] / N) < 0.05); /* d does not leak in */
  fdi_engine_free(plain);
  fdi_engine_free(tuned);
}

/* As many decoupled directions as outputs (q = p): C T = 0, so C z decays by -C K1 C whatever
 * the data and R goes to zero: nothing is left to detect with (X is still an estimate). This is
 * why a bank of UIOs on the diesel's single output y cannot be built (docs/results-diesel.md). */
static void test_as_many_unknowns_as_outputs_leave_no_residual(void **state) {
  (void)state;
  fdi_engine *e = load_ok(
      "base_tick = 1.0;\n"
      "blocks = ( { name = \"u\"; type = \"input\"; }, { name = \"y\"; type = \"input\"; },\n"
      "  { name = \"obs\"; type = \"uio\"; states = 2; outputs = 1; A = [0.9, 0.1, 0.0, 0.8];\n"
      "    B = [1.0, 0.5]; C = [1.0, 1.0]; E = [1.0, 0.0]; } );\n"
      "connections = [ \"u.OUT -> obs.U\", \"y.OUT -> obs.Y\" ];\n");
  double worst = 0.0;
  for (int k = 0; k < 300; k++) {
    /* any data at all: a step, a ramp, noise-like values */
    fdi_engine_write(e, ref_of(e, "u.OUT"), sin(0.3 * k) + (k > 100), FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "y.OUT"), 5.0 * cos(0.7 * k) + 0.02 * k, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (k >= 50) worst = fmax(worst, fabs(value_of(e, "obs.R[0]")));
  }
  assert_true(worst < 1e-9);
  fdi_engine_free(e);
}

static void test_designs_that_cannot_exist_are_refused(void **state) {
  (void)state;
  static const struct {
    int outputs;
    const char *params, *said;
  } cases[] = {
      /* d into x2, which neither output sees: rank(C E) = 0 < rank(E) = 1 */
      {2,
       "states = 3; outputs = 2; A = [0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9]; "
       "C = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]; E = [0.0, 1.0, 0.0];",
       "rank(C E) < rank(E)"},
      {1,
       "states = 2; outputs = 1; unknowns = 2; A = [0.5, 0.0, 0.0, 0.5]; C = [1.0, 0.0]; "
       "E = [1.0, 0.0, 0.0, 1.0];",
       "at most outputs = 1 directions"},
      {2,
       "states = 2; outputs = 2; unknowns = 2; A = [0.5, 0.0, 0.0, 0.5]; C = [1.0, 0.0, 0.0, "
       "1.0]; E = [1.0, 2.0, 2.0, 4.0];",
       "columns are not independent"},
      /* an unstable mode the decoupling hides from the outputs: (C, T A) not detectable */
      {1, "states = 2; outputs = 1; A = [1.5, 0.0, 1.0, 0.5]; C = [0.0, 1.0]; E = [0.0, 1.0];",
       "(C, T A) is not detectable"},
      {2,
       "states = 3; outputs = 2; A = [0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9]; "
       "C = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]; E = [0.5, 0.0, 1.0]; "
       "K1 = [-2.0, 0.0, 0.0, 0.0, 0.0, 0.0];",
       "F = T A - K1 C is not stable"},
      {2,
       "states = 3; outputs = 2; A = [0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9]; "
       "C = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]; E = [0.5, 0.0, 1.0]; Q = 0.01;",
       "parameter 'R': is needed with Q"},
      {2,
       "states = 3; outputs = 2; A = [0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9]; "
       "C = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]; E = [0.5, 0.0, 1.0]; Q = 0.01; R = [1.0, 2.0, 2.0, "
       "1.0];",
       "parameter 'R': is not positive definite"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "base_tick = 1.0;\nblocks = ( { name = \"y\"; type = \"input\"; width = %d; },\n"
             "  { name = \"obs\"; type = \"uio\"; %s } );\nconnections = [ \"y.OUT -> obs.Y\" ];\n",
             cases[i].outputs, cases[i].params);
    const char *msg = load_fails(cfg);
    if (!strstr(msg, cases[i].said) || !strstr(msg, "obs"))
      fail_msg("%s: said '%s', not '%s'", cases[i].params, msg, cases[i].said);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_the_error_obeys_f_whatever_the_unknown_input),
      cmocka_unit_test(test_the_residual_is_blind_to_e_d_and_not_to_a_sensor_fault),
      cmocka_unit_test(test_a_lost_sample_is_predicted_and_named),
      cmocka_unit_test(test_noise_covariances_make_it_an_unknown_input_kalman_filter),
      cmocka_unit_test(test_as_many_unknowns_as_outputs_leave_no_residual),
      cmocka_unit_test(test_designs_that_cannot_exist_are_refused),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
