/* test_identify_ss.c - `fdi identify ss` (N4SID) on data from a known system: from exact data
 * its poles, its Markov parameters (the transfer function) and its operating point to 1e-9; from
 * noisy data within a bound, and a kalman block running the identified model on fresh data has
 * white innovations of the covariance it predicts; too few samples and unsupported orders are
 * refused. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/rng.h"
#include "support.h"

/* The plant: 2 states, 1 input, 2 outputs, around an operating point (u0, x0 offsets). */
static const double A[4] = {0.9, 0.2, -0.1, 0.7}, B[2] = {1.0, 0.5};
static const double C[4] = {1.0, 0.0, 0.3, 1.0}, D[2] = {0.0, 0.1};
static const double U0 = 2.0, Y_OFF[2] = {5.0, -3.0}; /* a constant input and sensor offsets */

/* Writes N samples: a random +/-1 input held 3 samples about U0, noise of deviation sigma on
 * every state and output. */
static void write_data(const char *path, int N, double sigma, uint64_t seed) {
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "t,u,y1,y2\n");
  fdi_rng rng;
  fdi_rng_seed(&rng, seed);
  double x[2] = {0.0, 0.0}, u = U0;
  for (int k = 0; k < N; k++) {
    if (k % 3 == 0) u = U0 + (fdi_rng_uniform(&rng) < 0.5 ? -1.0 : 1.0);
    double y[2];
    for (int i = 0; i < 2; i++)
      y[i] = Y_OFF[i] + C[i * 2] * x[0] + C[i * 2 + 1] * x[1] + D[i] * u +
             sigma * fdi_rng_normal(&rng);
    fprintf(f, "%d,%.17g,%.17g,%.17g\n", k, u, y[0], y[1]);
    double n0 = A[0] * x[0] + A[1] * x[1] + B[0] * u + sigma * fdi_rng_normal(&rng);
    double n1 = A[2] * x[0] + A[3] * x[1] + B[1] * u + sigma * fdi_rng_normal(&rng);
    x[0] = n0, x[1] = n1;
  }
  fclose(f);
}

/* The values of `name = [ ... ];` in a fragment. */
static int read_array(const char *text, const char *name, double *v, int max) {
  char key[32];
  snprintf(key, sizeof key, "\n%s = [", name);
  const char *p = strstr(text, key);
  assert_non_null(p);
  p += strlen(key);
  int n = 0;
  while (n < max) {
    char *end;
    double x = strtod(p, &end);
    if (end == p) break;
    v[n++] = x;
    p = end;
    while (*p == ',' || *p == ' ' || *p == '\n') p++;
  }
  return n;
}

typedef struct {
  double A[4], B[2], C[4], D[2], u_op, y_op[2], R[4];
} model;

static void identify(const char *data, const char *frag, const char *extra, model *m) {
  char cmd[1024], out[4096];
  snprintf(cmd, sizeof cmd, "%s/fdi identify ss -y y1,y2 -u u %s -o %s %s 2>&1", build_dir(), extra,
           frag, data);
  int rc = run_command(cmd, out, sizeof out);
  if (rc != 0) fail_msg("%s: exit %d: %s", cmd, rc, out);
  char *text = read_text(frag);
  assert_int_equal(read_array(text, "A", m->A, 4), 4);
  assert_int_equal(read_array(text, "B", m->B, 2), 2);
  assert_int_equal(read_array(text, "C", m->C, 4), 4);
  assert_int_equal(read_array(text, "D", m->D, 2), 2);
  assert_int_equal(read_array(text, "u_op", &m->u_op, 1), 1);
  assert_int_equal(read_array(text, "y_op", m->y_op, 2), 2);
  assert_int_equal(read_array(text, "R", m->R, 4), 4);
  assert_non_null(strstr(text, "states = 2;"));
  free(text);
}

/* C A^k B, k = 0..5, and D: the same for every realisation of the transfer function. */
static void markov(const double *a, const double *b, const double *c, double out[6][2]) {
  double v[2] = {b[0], b[1]};
  for (int k = 0; k < 6; k++) {
    out[k][0] = c[0] * v[0] + c[1] * v[1];
    out[k][1] = c[2] * v[0] + c[3] * v[1];
    double w0 = a[0] * v[0] + a[1] * v[1], w1 = a[2] * v[0] + a[3] * v[1];
    v[0] = w0, v[1] = w1;
  }
}

/* y at rest for input u: C (I - A)^-1 B u + D u + offsets. */
static void at_rest(double u, double y[2]) {
  double det = (1 - A[0]) * (1 - A[3]) - A[1] * A[2];
  double x0 = ((1 - A[3]) * B[0] + A[1] * B[1]) / det * u,
         x1 = (A[2] * B[0] + (1 - A[0]) * B[1]) / det * u;
  for (int i = 0; i < 2; i++) y[i] = Y_OFF[i] + C[i * 2] * x0 + C[i * 2 + 1] * x1 + D[i] * u;
}

static void test_exact_data_give_the_system_back(void **state) {
  (void)state;
  char data[512], frag[512];
  snprintf(data, sizeof data, "%s/tests/ss_exact.csv", build_dir());
  snprintf(frag, sizeof frag, "%s/tests/ss_exact.frag", build_dir());
  write_data(data, 2000, 0.0, 3);
  model m;
  identify(data, frag, "", &m);                    /* the order from the singular values: 2 */
  assert_near(m.A[0] + m.A[3], A[0] + A[3], 1e-9); /* trace */
  assert_near(m.A[0] * m.A[3] - m.A[1] * m.A[2], A[0] * A[3] - A[1] * A[2], 1e-9); /* det */
  double h[6][2], hm[6][2];
  markov(A, B, C, h);
  markov(m.A, m.B, m.C, hm);
  for (int k = 0; k < 6; k++)
    for (int i = 0; i < 2; i++) assert_near(hm[k][i], h[k][i], 1e-9);
  assert_near(m.D[0], D[0], 1e-9);
  assert_near(m.D[1], D[1], 1e-9);
  /* the operating point is a rest point of the plant: y_op = y at rest for u_op */
  double y[2];
  at_rest(m.u_op, y);
  assert_near(m.y_op[0], y[0], 1e-8);
  assert_near(m.y_op[1], y[1], 1e-8);
}

static void test_noisy_data_and_the_kalman_block_on_fresh_data(void **state) {
  (void)state;
  char data[512], frag[512], fresh[512];
  snprintf(data, sizeof data, "%s/tests/ss_noisy.csv", build_dir());
  snprintf(frag, sizeof frag, "%s/tests/ss_noisy.frag", build_dir());
  snprintf(fresh, sizeof fresh, "%s/tests/ss_fresh.csv", build_dir());
  write_data(data, 6000, 0.1, 5);
  write_data(fresh, 6000, 0.1, 77);
  model m;
  identify(data, frag, "--order 2", &m);
  assert_near(m.A[0] + m.A[3], A[0] + A[3], 0.02);
  assert_near(m.A[0] * m.A[3] - m.A[1] * m.A[2], A[0] * A[3] - A[1] * A[2], 0.02);
  /* the identified model in a kalman block, on fresh data of the same plant */
  char cfg[1024];
  snprintf(
      cfg, sizeof cfg,
      "base_tick = 1.0;\nblocks = ( { name = \"u\"; type = \"input\"; },\n"
      "  { name = \"y\"; type = \"input\"; width = 2; },\n"
      "  { name = \"kf\"; type = \"kalman\"; mode = \"steady_state\";\n@include \"%s\"\n } );\n"
      "connections = [ \"u.OUT -> kf.U\", \"y.OUT -> kf.Y\" ];\n",
      frag);
  fdi_engine *e = load_ok(cfg);
  FILE *f = fopen(fresh, "r");
  assert_non_null(f);
  char line[256];
  assert_non_null(fgets(line, sizeof line, f));
  double nis = 0.0, e0 = 0.0;
  int n = 0;
  for (int k = 0; fgets(line, sizeof line, f); k++) {
    double t, u, y1, y2;
    assert_int_equal(sscanf(line, "%lf,%lf,%lf,%lf", &t, &u, &y1, &y2), 4);
    fdi_engine_write(e, ref_of(e, "u.OUT"), u, FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "y.OUT[0]"), y1, FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "y.OUT[1]"), y2, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (k < 100) continue; /* the filter's start from x0 = 0 */
    nis += value_of(e, "kf.NIS");
    e0 += value_of(e, "kf.E[0]");
    n++;
  }
  fclose(f);
  fdi_engine_free(e);
  /* white with the covariance S the model predicts: NIS's mean is p = 2 (its standard error
   * over 5900 scans is 0.026; the rest is the model's own error) and the innovations' mean 0 */
  printf("identify ss: mean NIS of the identified model on fresh data %.4f (p = 2), mean "
         "innovation %.4f\n",
         nis / n, e0 / n);
  if (!(fabs(nis / n - 2.0) < 0.15)) fail_msg("mean NIS %.4f, not 2", nis / n);
  assert_true(fabs(e0 / n) < 0.02);
}

static void test_data_that_cannot_give_a_model_are_refused(void **state) {
  (void)state;
  char data[512], cmd[1024], out[4096];
  snprintf(data, sizeof data, "%s/tests/ss_short.csv", build_dir());
  write_data(data, 150, 0.0, 3);
  snprintf(cmd, sizeof cmd, "%s/fdi identify ss -y y1,y2 -u u %s 2>&1", build_dir(), data);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "150 samples: too few for a horizon of 10 block rows"));
  snprintf(data, sizeof data, "%s/tests/ss_exact.csv", build_dir());
  write_data(data, 2000, 0.0, 3);
  snprintf(cmd, sizeof cmd, "%s/fdi identify ss -y y1,y2 -u u --order 5 %s 2>&1", build_dir(),
           data);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "order 5: the data support only 2"));
  snprintf(cmd, sizeof cmd, "%s/fdi identify ss -y y1,y2 -u u --order 12 %s 2>&1", build_dir(),
           data);
  assert_int_equal(run_command(cmd, out, sizeof out), 2);
  assert_non_null(strstr(out, "needs a --horizon above it"));
  snprintf(cmd, sizeof cmd, "%s/fdi identify ss -y y1,nosuch -u u %s 2>&1", build_dir(), data);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "nosuch"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_exact_data_give_the_system_back),
      cmocka_unit_test(test_noisy_data_and_the_kalman_block_on_fresh_data),
      cmocka_unit_test(test_data_that_cannot_give_a_model_are_refused),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
