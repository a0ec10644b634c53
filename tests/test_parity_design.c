/* test_parity_design.c - parity relations designed for fault and noise directions
 * (scripts/parity_design.py, seed 003 section 3.1) run in the parity_space block: blind to an
 * actuator fault through its transient, where the static decoupling of the parity block leaks;
 * and, at equal fault energy, the noise variance the design predicts against the noise-blind
 * choice, both measured under the sensor noise the model states. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

/* x(k+1) = A x + B (u + f), y = x + v: 3 states, 2 inputs, 3 outputs; faults on the actuators */
static const double A[9] = {0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9};
static const double B[6] = {1.0, 0.0, 0.0, 0.5, 0.3, 1.0};
static const double RN[3] = {0.01, 1.0, 0.1}; /* sensor noise variances */

static unsigned long long rng = 0x9E3779B97F4A7C15ull;
static double gauss(void) { return gauss_draw(&rng); }

static char fragment[4096], blind[2048];
static double predicted; /* the noise-blind choice's variance at the designed one's fault energy */

/* Runs the design: decouple actuator fault 1, window of 3 samples. */
static int design(void) {
  if (system("/usr/bin/python3 -c 'import numpy, scipy' 2> /dev/null") != 0) return 0;
  char model[256];
  snprintf(model, sizeof model, "%s/tests/parity_design_model.json", build_dir());
  write_text(model, "{\"A\": [[0.8, 0.1, 0.0], [0.0, 0.7, 0.2], [0.1, 0.0, 0.9]],\n"
                    " \"B\": [[1.0, 0.0], [0.0, 0.5], [0.3, 1.0]],\n"
                    " \"C\": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],\n"
                    " \"Bf\": [[1.0, 0.0], [0.0, 0.5], [0.3, 1.0]],\n"
                    " \"Rn\": [[0.01, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.1]]}\n");
  char cmd[1024];
  static char out[1 << 14];
  snprintf(cmd, sizeof cmd, "scripts/parity_design.py %s --s 2 --decouple 1 2> %s.err", model,
           model);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  if (strlen(out) >= sizeof fragment) fail_msg("the design printed %zu bytes", strlen(out));
  memcpy(fragment, out, strlen(out) + 1);
  snprintf(cmd, sizeof cmd, "%s.err", model);
  char *err = read_text(cmd);
  const char *p = strstr(err, "against ");
  assert_non_null(p);
  predicted = atof(p + strlen("against "));
  p = strstr(err, "noise-blind omega = ");
  assert_non_null(p);
  p += strlen("noise-blind omega = ");
  size_t len = strcspn(p, "\n");
  if (len >= sizeof blind) fail_msg("noise-blind omega of %zu bytes", len);
  memcpy(blind, p, len), blind[len] = '\0';
  free(err);
  return 1;
}

static fdi_engine *load(void) {
  static char cfg[16384];
  snprintf(
      cfg, sizeof cfg,
      "base_tick = 1.0;\n"
      "blocks = ( { name = \"u\"; type = \"input\"; width = 2; },\n"
      "  { name = \"y\"; type = \"input\"; width = 3; },\n"
      "  { name = \"d\"; type = \"parity_space\"; %s },\n"
      "  { name = \"b\"; type = \"parity_space\"; states = 3; inputs = 2; outputs = 3; s = 2;"
      " residuals = 1;\n"
      "    A = [0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9]; B = [1.0, 0.0, 0.0, 0.5, 0.3, 1.0];"
      "\n    C = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]; omega = %s; },\n"
      "  { name = \"st\"; type = \"parity\"; states = 3; inputs = 2; outputs = 3;\n"
      "    A = [0.8, 0.1, 0.0, 0.0, 0.7, 0.2, 0.1, 0.0, 0.9]; B = [1.0, 0.0, 0.0, 0.5, 0.3, 1.0];"
      "\n    C = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]; faults = 2;"
      " Bf = [1.0, 0.0, 0.0, 0.5, 0.3, 1.0];\n"
      "    decouple = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0]; } );\n"
      "connections = [ \"u.OUT -> d.U\", \"y.OUT -> d.Y\", \"u.OUT -> b.U\", \"y.OUT -> b.Y\","
      " \"u.OUT -> st.U\", \"y.OUT -> st.Y\" ];\n",
      fragment, blind);
  return load_ok(cfg);
}

/* One plant step with actuator faults f and sensor noise (scaled by `noise`). */
static void drive(fdi_engine *e, double x[3], const double u[2], const double f[2], double noise) {
  for (int i = 0; i < 2; i++) {
    char name[32];
    snprintf(name, sizeof name, "u.OUT[%d]", i);
    fdi_engine_write(e, ref_of(e, name), u[i], FDI_GOOD);
  }
  for (int i = 0; i < 3; i++) {
    char name[32];
    snprintf(name, sizeof name, "y.OUT[%d]", i);
    fdi_engine_write(e, ref_of(e, name), x[i] + noise * sqrt(RN[i]) * gauss(), FDI_GOOD);
  }
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  double n[3];
  for (int i = 0; i < 3; i++)
    n[i] = A[3 * i] * x[0] + A[3 * i + 1] * x[1] + A[3 * i + 2] * x[2] + B[2 * i] * (u[0] + f[0]) +
           B[2 * i + 1] * (u[1] + f[1]);
  memcpy(x, n, sizeof n);
}

/* Fault 1 steps on at scan 60 (the plant starts from a state the blocks do not know): the designed
 * residual stays at 0 (1e-9) through the transient, while the parity block's residual decoupled
 * from it in steady state leaks during the transient (then settles back); fault 2 moves the
 * designed residual. */
static void test_dynamic_decoupling_holds_through_the_transient(void **state) {
  (void)state;
  if (!design()) skip();
  fdi_engine *e = load();
  double x[3] = {2.0, -1.0, 0.5}, worst = 0.0, leak = 0.0, late = 0.0, moved = 0.0;
  for (int k = 0; k < 400; k++) {
    double u[2] = {sin(0.1 * k), cos(0.07 * k)}, f[2] = {k >= 60 ? 1.0 : 0.0, k >= 250 ? 0.5 : 0.0};
    drive(e, x, u, f, 0.0);
    double r = value_of(e, "d.R[0]");
    if (k >= 2 && k < 250) worst = fmax(worst, fabs(r));
    if (k >= 250) moved = fmax(moved, fabs(r));
    /* the static decoupling: residual 2 (y2) is decoupled from fault 1; its model starts at 0,
     * so judge it against its own value just before the step */
    double st = value_of(e, "st.R[1]");
    if (k == 59) late = st;
    if (k >= 60 && k < 120) leak = fmax(leak, fabs(st - late));
  }
  print_message("fault 1: designed residual within %.2g, static decoupling leaks %.3g in the "
                "transient; fault 2 moves the designed residual by %.3g\n",
                worst, leak, moved);
  assert_true(worst < 1e-9);
  assert_true(leak > 1e-2);
  assert_true(moved > 0.1);
  fdi_engine_free(e);
}

/* Sensor noise only: the designed residual's variance is 1 (it is scaled so) and the noise-blind
 * relation's, at the same fault energy, what the design predicts (about 2.2), both within 3 %
 * over 100 000 samples. */
static void test_designed_residual_has_the_predicted_noise(void **state) {
  (void)state;
  if (!design()) skip();
  fdi_engine *e = load();
  double x[3] = {0.0, 0.0, 0.0}, sd = 0.0, sb = 0.0;
  const int N = 100000;
  for (int k = 0; k < N + 2; k++) {
    double u[2] = {sin(0.1 * k), cos(0.07 * k)}, f[2] = {0.0, 0.0};
    drive(e, x, u, f, 1.0);
    if (k < 2) continue;
    double d = value_of(e, "d.R[0]"), b = value_of(e, "b.R[0]");
    sd += d * d, sb += b * b;
  }
  double vd = sd / N, vb = sb / N;
  print_message("noise variance: designed %.4f (1 expected), noise-blind %.4f (%.4f predicted)\n",
                vd, vb, predicted);
  assert_near(vd, 1.0, 0.03);
  assert_near(vb, predicted, 0.03 * predicted);
  assert_true(predicted > 2.0);
  fdi_engine_free(e);
}

/* Refusals: a fault index the model does not have; every fault decoupled. */
static void test_design_refusals_name_the_cause(void **state) {
  (void)state;
  if (!design()) skip();
  char cmd[512], out[2048];
  snprintf(cmd, sizeof cmd,
           "scripts/parity_design.py %s/tests/parity_design_model.json --s 2 --decouple 3 2>&1",
           build_dir());
  assert_int_not_equal(run_command(cmd, out, sizeof out), 0);
  if (!strstr(out, "--decouple 3: the model has faults 1 to 2")) fail_msg("%s", out);
  snprintf(cmd, sizeof cmd,
           "scripts/parity_design.py %s/tests/parity_design_model.json --s 2 --decouple 1,2 2>&1",
           build_dir());
  assert_int_not_equal(run_command(cmd, out, sizeof out), 0);
  if (!strstr(out, "nothing is left to detect")) fail_msg("%s", out);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_dynamic_decoupling_holds_through_the_transient),
      cmocka_unit_test(test_designed_residual_has_the_predicted_noise),
      cmocka_unit_test(test_design_refusals_name_the_cause),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
