/* test_kalman.c - the kalman block against closed forms (the scalar Riccati equation), an
 * independent recursion written here, its own steady state, the statistics its innovations
 * must have, missing measurements, long runs, and the configs it must refuse. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fdi/rng.h"
#include "support.h"

static fdi_engine *load_filter(const char *params, int outputs) {
  char cfg[4096];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\n"
           "blocks = ( { name = \"u\"; type = \"input\"; width = 1; },\n"
           "  { name = \"y\"; type = \"input\"; width = %d; },\n"
           "  { name = \"kf\"; type = \"kalman\"; outputs = %d; %s } );\n"
           "connections = [ \"u.OUT -> kf.U\", \"y.OUT -> kf.Y\" ];\n",
           outputs, outputs, params);
  return load_ok(cfg);
}

static void put(fdi_engine *e, const char *name, double v, fdi_quality q) {
  assert_int_equal(fdi_engine_write(e, ref_of(e, name), v, q), FDI_OK);
}

static fdi_signal get(fdi_engine *e, const char *name) {
  return fdi_engine_read(e, ref_of(e, name));
}

/* x(k+1) = a x + w, y = x + v: the a priori P solves P^2 - b P - Q R = 0, b = Q + (a^2 - 1) R. */
static double scalar_p(double a, double q, double r) {
  double b = q + (a * a - 1.0) * r;
  return 0.5 * (b + sqrt(b * b + 4.0 * q * r));
}

static void test_scalar_steady_state_is_the_closed_form(void **state) {
  (void)state;
  const double a = 0.9, q = 0.5, r = 2.0, P = scalar_p(a, q, r);
  for (int mode = 0; mode < 2; mode++) {
    char params[512];
    snprintf(params, sizeof params,
             "states = 1; A = [0.9]; B = [0.0]; C = [1.0]; Q = 0.5; R = 2.0; mode = \"%s\";",
             mode ? "steady_state" : "time_varying");
    fdi_engine *e = load_filter(params, 1);
    put(e, "u.OUT", 0.0, FDI_GOOD);
    /* time-varying: let P converge on zero measurements (x stays 0), then a unit innovation */
    for (int k = 0; mode == 0 && k < 400; k++) {
      put(e, "y.OUT", 0.0, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
    }
    put(e, "y.OUT", 1.0, FDI_GOOD); /* x- = 0: X = K e with e = 1 */
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_near(get(e, "kf.S").v, P + r, 1e-12 * (P + r));
    assert_near(get(e, "kf.X").v, P / (P + r), 1e-12);
    assert_near(get(e, "kf.NIS").v, 1.0 / (P + r), 1e-12);
    assert_near(get(e, "kf.Z").v, 1.0 / sqrt(P + r), 1e-12);
    assert_int_equal(get(e, "kf.X").q, FDI_GOOD);
    fdi_engine_free(e);
  }
}

/* A 3-state, 2-output plant with an input, and the filter in the plain textbook form written
 * here (S^-1 by its 2 x 2 closed form, P = (I - K C) P-): the block's Joseph form must agree. */
static const double A3[9] = {0.8, 0.2, 0.0, -0.1, 0.9, 0.1, 0.0, 0.05, 0.95};
static const double B3[3] = {1.0, 0.0, 0.5}, C3[6] = {1.0, 0.0, 0.0, 0.0, 0.0, 1.0};
static const double Q3[3] = {0.1, 0.2, 0.05}, R3[2] = {0.5, 0.3};
static const char *three_state = "states = 3; inputs = 1; A = [0.8, 0.2, 0.0, -0.1, 0.9, 0.1, "
                                 "0.0, 0.05, 0.95]; B = [1.0, 0.0, 0.5]; C = [1.0, 0.0, 0.0, "
                                 "0.0, 0.0, 1.0]; Q = [0.1, 0.2, 0.05]; R = [0.5, 0.3]; P0 = 2.0;";

typedef struct {
  double x[3], P[9];
} reference_filter;

static void reference_step(reference_filter *f, double u, const double y[2], double xo[3]) {
  double CP[6], S[4], Si[4], K[6], e[2];
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 3; j++) {
      CP[i * 3 + j] = 0.0;
      for (int k = 0; k < 3; k++) CP[i * 3 + j] += C3[i * 3 + k] * f->P[k * 3 + j];
    }
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 2; j++) {
      S[i * 2 + j] = i == j ? R3[i] : 0.0;
      for (int k = 0; k < 3; k++) S[i * 2 + j] += CP[i * 3 + k] * C3[j * 3 + k];
    }
  double det = S[0] * S[3] - S[1] * S[2];
  Si[0] = S[3] / det, Si[1] = -S[1] / det, Si[2] = -S[2] / det, Si[3] = S[0] / det;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 2; j++)
      K[i * 2 + j] = CP[0 * 3 + i] * Si[0 * 2 + j] + CP[1 * 3 + i] * Si[1 * 2 + j];
  for (int i = 0; i < 2; i++) {
    e[i] = y[i];
    for (int k = 0; k < 3; k++) e[i] -= C3[i * 3 + k] * f->x[k];
  }
  double x[3], P[9];
  for (int i = 0; i < 3; i++) x[i] = f->x[i] + K[i * 2] * e[0] + K[i * 2 + 1] * e[1];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      P[i * 3 + j] = f->P[i * 3 + j];
      for (int a = 0; a < 2; a++) P[i * 3 + j] -= K[i * 2 + a] * CP[a * 3 + j];
    }
  memcpy(xo, x, sizeof x);
  for (int i = 0; i < 3; i++) {
    f->x[i] = B3[i] * u;
    for (int k = 0; k < 3; k++) f->x[i] += A3[i * 3 + k] * x[k];
  }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double v = i == j ? Q3[i] : 0.0;
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) v += A3[i * 3 + a] * P[a * 3 + b] * A3[j * 3 + b];
      f->P[i * 3 + j] = v;
    }
}

/* The plant with its noise, seeded: x(k+1) = A x + B u + w, y = C x + v. */
static void plant_step(double x[3], double u, fdi_rng *rng, double y[2]) {
  for (int i = 0; i < 2; i++) {
    y[i] = sqrt(R3[i]) * fdi_rng_normal(rng);
    for (int k = 0; k < 3; k++) y[i] += C3[i * 3 + k] * x[k];
  }
  double n[3];
  for (int i = 0; i < 3; i++) {
    n[i] = B3[i] * u + sqrt(Q3[i]) * fdi_rng_normal(rng);
    for (int k = 0; k < 3; k++) n[i] += A3[i * 3 + k] * x[k];
  }
  memcpy(x, n, sizeof n);
}

static void test_time_varying_agrees_with_the_textbook_recursion(void **state) {
  (void)state;
  fdi_engine *e = load_filter(three_state, 2);
  reference_filter f = {.P = {2, 0, 0, 0, 2, 0, 0, 0, 2}};
  double x[3] = {1.0, -2.0, 0.5}, worst = 0.0;
  fdi_rng rng;
  fdi_rng_seed(&rng, 7);
  for (int k = 0; k < 500; k++) {
    double u = sin(0.05 * k), y[2], xr[3];
    plant_step(x, u, &rng, y);
    put(e, "u.OUT", u, FDI_GOOD);
    put(e, "y.OUT[0]", y[0], FDI_GOOD);
    put(e, "y.OUT[1]", y[1], FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    reference_step(&f, u, y, xr);
    for (int i = 0; i < 3; i++) {
      char name[32];
      snprintf(name, sizeof name, "kf.X[%d]", i);
      worst = fmax(worst, fabs(value_of(e, name) - xr[i]));
    }
  }
  assert_true(worst < 1e-10);
  fdi_engine_free(e);
}

/* The gain the block uses, read as X for unit measurements from x- = 0 on its first scan. */
static void first_scan_gain(const char *params, double K[6], double S[4]) {
  for (int j = 0; j < 2; j++) {
    fdi_engine *e = load_filter(params, 2);
    put(e, "u.OUT", 0.0, FDI_GOOD);
    put(e, "y.OUT[0]", j == 0, FDI_GOOD);
    put(e, "y.OUT[1]", j == 1, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    for (int i = 0; i < 3; i++) {
      char name[32];
      snprintf(name, sizeof name, "kf.X[%d]", i);
      K[i * 2 + j] = value_of(e, name);
    }
    for (int i = 0; i < 4; i++) {
      char name[32];
      snprintf(name, sizeof name, "kf.S[%d]", i);
      S[i] = value_of(e, name);
    }
    fdi_engine_free(e);
  }
}

static void test_steady_state_is_the_limit_of_the_time_varying_filter(void **state) {
  (void)state;
  char params[1024];
  snprintf(params, sizeof params, "%s mode = \"steady_state\";", three_state);
  double K[6], S[4];
  first_scan_gain(params, K, S);
  /* the time-varying filter after 3000 scans of zero measurements (its P alone evolves) */
  fdi_engine *e = load_filter(three_state, 2);
  for (int k = 0; k < 3000; k++) {
    put(e, "u.OUT", 0.0, FDI_GOOD);
    put(e, "y.OUT[0]", 0.0, FDI_GOOD);
    put(e, "y.OUT[1]", 0.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
  }
  for (int i = 0; i < 4; i++) {
    char name[32];
    snprintf(name, sizeof name, "kf.S[%d]", i);
    assert_near(value_of(e, name), S[i], 1e-10 * fabs(S[0]));
  }
  assert_near(S[1], S[2], 0.0); /* symmetric */
  fdi_engine_free(e);
  /* the same gain given: its S from the Lyapunov equation must be the Riccati one */
  char given[1536];
  snprintf(given, sizeof given,
           "%s mode = \"steady_state\"; gain = [%.17g, %.17g, %.17g, %.17g, "
           "%.17g, %.17g];",
           three_state, K[0], K[1], K[2], K[3], K[4], K[5]);
  double K2[6], S2[4];
  first_scan_gain(given, K2, S2);
  for (int i = 0; i < 6; i++) assert_near(K2[i], K[i], 1e-15);
  for (int i = 0; i < 4; i++) assert_near(S2[i], S[i], 1e-9 * fabs(S[0]));
}

/* The block computes by one of three paths: the size instantiated with constants (3 states,
 * 2 outputs), the fixed-size one with the sizes as variables (4 states, 3 outputs) and the
 * general one (5 states). The 3-state filter with extra states that nothing drives and only an
 * extra output sees is the same filter on the first three states (P stays block-diagonal, so
 * their gains are zero): the three paths must agree, in both modes, with noise (cross) too. */
static void test_its_three_paths_agree(void **state) {
  (void)state;
  const char *a4 = "A = [0.8, 0.2, 0.0, 0.0,  -0.1, 0.9, 0.1, 0.0,  0.0, 0.05, 0.95, 0.0,  0.0, "
                   "0.0, 0.0, 0.5]; B = [1.0, 0.0, 0.5, 0.0]; C = [1.0, 0.0, 0.0, 0.0,  0.0, "
                   "0.0, 1.0, 0.0,  0.0, 0.0, 0.0, 1.0]; Q = [0.1, 0.2, 0.05, 0.0]; R = [0.5, 0.3, "
                   "0.7]; P0 = [2.0, 2.0, 2.0, 1.5]; cross = [0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, "
                   "0.02, 0.0, 0.0, 0.0, 0.0];";
  const char *a5 = "A = [0.8, 0.2, 0.0, 0.0, 0.0,  -0.1, 0.9, 0.1, 0.0, 0.0,  0.0, 0.05, 0.95, "
                   "0.0, 0.0,  0.0, 0.0, 0.0, 0.5, 0.1,  0.0, 0.0, 0.0, 0.0, 0.3]; B = [1.0, 0.0, "
                   "0.5, 0.0, 0.0]; C = [1.0, 0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 1.0, 0.0, 0.0]; "
                   "Q = [0.1, 0.2, 0.05, 0.0, 0.0]; R = [0.5, 0.3]; P0 = [2.0, 2.0, 2.0, 1.0, "
                   "3.0]; cross = [0.05, 0.0, 0.0, 0.0, 0.0, 0.02, 0.0, 0.0, 0.0, 0.0];";
  const char *a3 = "A = [0.8, 0.2, 0.0, -0.1, 0.9, 0.1, 0.0, 0.05, 0.95]; B = [1.0, 0.0, 0.5]; "
                   "C = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]; Q = [0.1, 0.2, 0.05]; R = [0.5, 0.3]; "
                   "P0 = 2.0; cross = [0.05, 0.0, 0.0, 0.0, 0.0, 0.02];";
  for (int steady = 0; steady < 2; steady++) {
    const char *mode = steady ? "mode = \"steady_state\";" : "mode = \"time_varying\";";
    char p3[1024], p4[1024], p5[1024];
    snprintf(p3, sizeof p3, "states = 3; inputs = 1; %s %s", a3, mode);
    snprintf(p4, sizeof p4, "states = 4; inputs = 1; %s %s", a4, mode);
    snprintf(p5, sizeof p5, "states = 5; inputs = 1; %s %s", a5, mode);
    fdi_engine *e[3] = {load_filter(p3, 2), load_filter(p4, 3), load_filter(p5, 2)};
    double x[3] = {1.0, -2.0, 0.5}, worst = 0.0, largest = 0.0;
    fdi_rng rng;
    fdi_rng_seed(&rng, 11);
    for (int k = 0; k < 300; k++) {
      double u = sin(0.05 * k), y[2];
      plant_step(x, u, &rng, y);
      for (int f = 0; f < 3; f++) {
        put(e[f], "u.OUT", u, FDI_GOOD);
        put(e[f], "y.OUT[0]", y[0], FDI_GOOD);
        put(e[f], "y.OUT[1]", y[1], FDI_GOOD);
        if (f == 1) put(e[f], "y.OUT[2]", cos(0.3 * k), FDI_GOOD);
        assert_int_equal(fdi_engine_tick(e[f]), FDI_OK);
      }
      for (int i = 0; i < 3; i++) {
        char name[32];
        snprintf(name, sizeof name, "kf.X[%d]", i);
        double ref = value_of(e[0], name);
        largest = fmax(largest, fabs(ref));
        for (int f = 1; f < 3; f++) worst = fmax(worst, fabs(value_of(e[f], name) - ref));
      }
      for (int i = 0; i < 2; i++) {
        char name[32];
        snprintf(name, sizeof name, "kf.Z[%d]", i);
        for (int f = 1; f < 3; f++)
          worst = fmax(worst, fabs(value_of(e[f], name) - value_of(e[0], name)));
      }
    }
    assert_true(largest > 1.0); /* the estimates moved */
    assert_true(worst < 1e-9);
    for (int f = 0; f < 3; f++) fdi_engine_free(e[f]);
  }
}

/* Correlated noise, E[w v] = c: the filter is the one for the decorrelated model a' = a - c / r,
 * q' = q - c^2 / r, whose Riccati equation has the scalar closed form; and fault-free its
 * innovations on data with that correlation are white with the S it reports. */
static void test_correlated_noise_is_the_decorrelated_filter(void **state) {
  (void)state;
  const double a = 0.9, q = 0.5, r = 2.0, c = 0.6;
  const double ad = a - c / r, qd = q - c * c / r, P = scalar_p(ad, qd, r);
  fdi_engine *e = load_filter("states = 1; A = [0.9]; C = [1.0]; Q = 0.5; R = 2.0; "
                              "cross = [0.6]; mode = \"steady_state\";",
                              1);
  put(e, "u.OUT", 0.0, FDI_GOOD);
  put(e, "y.OUT", 0.0, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(get(e, "kf.S").v, P + r, 1e-12 * (P + r));
  fdi_rng rng;
  fdi_rng_seed(&rng, 5);
  double x = 0.0, nis = 0.0, lag = 0.0, prev = 0.0;
  const int N = 40000;
  for (int k = 0; k < N + 100; k++) {
    double v = sqrt(r) * fdi_rng_normal(&rng), w = c / r * v + sqrt(qd) * fdi_rng_normal(&rng);
    put(e, "y.OUT", x + v, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    x = a * x + w;
    if (k < 100) continue;
    double z = value_of(e, "kf.Z");
    nis += z * z, lag += z * prev, prev = z;
  }
  assert_true(fabs(nis / N - 1.0) < 4.0 * sqrt(2.0 / N));
  assert_true(fabs(lag / N) < 4.0 / sqrt(N));
  fdi_engine_free(e);
  /* a cross-covariance [Q c; c R] cannot have */
  const char *msg =
      load_fails("base_tick = 1.0;\nblocks = ( { name = \"y\"; type = \"input\"; },\n"
                 "  { name = \"kf\"; type = \"kalman\"; A = [0.9]; C = [1.0]; Q = 0.5; "
                 "R = 2.0; cross = [1.5]; } );\nconnections = [ \"y.OUT -> kf.Y\" ];\n");
  assert_non_null(strstr(msg, "is no covariance"));
}

/* The parity block's observer form with the output injection L = A K (K the steady-state gain)
 * is the Kalman predictor: its residual is the filter's innovation, scan by scan. */
static void test_parity_observer_form_is_the_kalman_predictor(void **state) {
  (void)state;
  char params[1024], cfg[4096];
  snprintf(params, sizeof params, "%s mode = \"steady_state\";", three_state);
  double K[6], S[4], L[6];
  first_scan_gain(params, K, S);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 2; j++)
      L[i * 2 + j] = A3[i * 3] * K[j] + A3[i * 3 + 1] * K[2 + j] + A3[i * 3 + 2] * K[4 + j];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\n"
           "blocks = ( { name = \"u\"; type = \"input\"; }, { name = \"y\"; type = \"input\"; "
           "width = 2; },\n"
           "  { name = \"kf\"; type = \"kalman\"; outputs = 2; %s },\n"
           "  { name = \"obs\"; type = \"parity\"; states = 3; inputs = 1; outputs = 2;\n"
           "    A = [0.8, 0.2, 0.0, -0.1, 0.9, 0.1, 0.0, 0.05, 0.95]; B = [1.0, 0.0, 0.5];\n"
           "    C = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0];\n"
           "    L = [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g]; } );\n"
           "connections = [ \"u.OUT -> kf.U\", \"y.OUT -> kf.Y\", \"u.OUT -> obs.U\", "
           "\"y.OUT -> obs.Y\" ];\n",
           params, L[0], L[1], L[2], L[3], L[4], L[5]);
  fdi_engine *e = load_ok(cfg);
  double x[3] = {1.0, -2.0, 0.5}, worst = 0.0, largest = 0.0;
  fdi_rng rng;
  fdi_rng_seed(&rng, 21);
  for (int k = 0; k < 300; k++) {
    double u = sin(0.05 * k), y[2];
    plant_step(x, u, &rng, y);
    put(e, "u.OUT", u, FDI_GOOD);
    put(e, "y.OUT[0]", y[0], FDI_GOOD);
    put(e, "y.OUT[1]", y[1], FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    for (int i = 0; i < 2; i++) {
      char r[32], en[32];
      snprintf(r, sizeof r, "obs.R[%d]", i);
      snprintf(en, sizeof en, "kf.E[%d]", i);
      worst = fmax(worst, fabs(value_of(e, r) - value_of(e, en)));
      largest = fmax(largest, fabs(value_of(e, en)));
    }
  }
  assert_true(largest > 1.0); /* the residuals are not trivially 0 */
  assert_true(worst < 1e-12);
  fdi_engine_free(e);
  /* an injection that makes A - L C unstable is refused */
  const char *msg = load_fails(
      "base_tick = 1.0;\nblocks = ( { name = \"u\"; type = \"input\"; }, { name = \"y\"; type = "
      "\"input\"; },\n  { name = \"obs\"; type = \"parity\"; states = 1; A = [0.5]; B = [1.0]; "
      "C = [1.0]; L = [3.0]; } );\nconnections = [ \"u.OUT -> obs.U\", \"y.OUT -> obs.Y\" ];\n");
  assert_non_null(strstr(msg, "A - L C is not stable"));
}

/* Fault-free, the innovations are white with covariance S: NIS has mean p (= 2) and variance 2p,
 * Z has covariance I, and no correlation from one scan to the next. */
static void test_fault_free_innovations_are_white_with_covariance_s(void **state) {
  (void)state;
  char params[1024];
  snprintf(params, sizeof params, "%s mode = \"steady_state\";", three_state);
  fdi_engine *e = load_filter(params, 2);
  double x[3] = {0, 0, 0}, nis = 0.0, zz[3] = {0}, lag = 0.0, z0_prev = 0.0;
  const int N = 40000, skip = 100;
  fdi_rng rng;
  fdi_rng_seed(&rng, 11);
  for (int k = 0; k < N + skip; k++) {
    double u = sin(0.05 * k), y[2];
    plant_step(x, u, &rng, y);
    put(e, "u.OUT", u, FDI_GOOD);
    put(e, "y.OUT[0]", y[0], FDI_GOOD);
    put(e, "y.OUT[1]", y[1], FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (k < skip) continue;
    double z0 = value_of(e, "kf.Z[0]"), z1 = value_of(e, "kf.Z[1]");
    nis += value_of(e, "kf.NIS");
    zz[0] += z0 * z0, zz[1] += z0 * z1, zz[2] += z1 * z1;
    lag += z0 * z0_prev;
    z0_prev = z0;
  }
  double se = sqrt(4.0 / N); /* the standard error of NIS's mean: sqrt(2p / N) */
  assert_true(fabs(nis / N - 2.0) < 4.0 * se);
  assert_true(fabs(zz[0] / N - 1.0) < 4.0 * sqrt(2.0 / N));
  assert_true(fabs(zz[2] / N - 1.0) < 4.0 * sqrt(2.0 / N));
  assert_true(fabs(zz[1] / N) < 4.0 / sqrt(N));
  assert_true(fabs(lag / N) < 4.0 / sqrt(N));
  fdi_engine_free(e);
}

/* A lost measurement: the filter predicts, S grows as P- = a^2 P + Q does, X is UNCERTAIN and E,
 * Z, NIS are BAD; one of two lost: the other still updates, and NIS over it is UNCERTAIN. */
static void test_missing_measurements_keep_predicting(void **state) {
  (void)state;
  const double a = 0.9, q = 0.5, r = 2.0;
  fdi_engine *e = load_filter("states = 1; A = [0.9]; C = [1.0]; Q = 0.5; R = 2.0;", 1);
  put(e, "u.OUT", 0.0, FDI_GOOD);
  for (int k = 0; k < 300; k++) {
    put(e, "y.OUT", 0.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
  }
  /* P- after this scan's update is P+ = P R / (P + R); then predictions alone */
  double P = scalar_p(a, q, r), Pplus = P * r / (P + r), Pm = a * a * Pplus + q;
  for (int k = 0; k < 5; k++) {
    put(e, "y.OUT", NAN, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_near(get(e, "kf.S").v, Pm + r, 1e-12 * (Pm + r));
    assert_int_equal(get(e, "kf.X").q, FDI_UNCERTAIN);
    assert_int_equal(get(e, "kf.E").q, FDI_BAD);
    assert_int_equal(get(e, "kf.NIS").q, FDI_BAD);
    Pm = a * a * Pm + q; /* no update: P+ = P- */
  }
  put(e, "y.OUT", 0.0, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(get(e, "kf.S").v, Pm + r, 1e-12 * (Pm + r));
  assert_int_equal(get(e, "kf.X").q, FDI_GOOD);
  fdi_engine_free(e);
  /* two outputs, the second lost: the first still corrects the estimate */
  e = load_filter(three_state, 2);
  fdi_engine *both = load_filter(three_state, 2);
  put(e, "u.OUT", 0.0, FDI_GOOD);
  put(both, "u.OUT", 0.0, FDI_GOOD);
  put(e, "y.OUT[0]", 1.0, FDI_GOOD);
  put(e, "y.OUT[1]", 5.0, FDI_BAD);
  put(both, "y.OUT[0]", 1.0, FDI_GOOD);
  put(both, "y.OUT[1]", 5.0, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_tick(both), FDI_OK);
  assert_int_equal(get(e, "kf.E[1]").q, FDI_BAD);
  assert_int_equal(get(e, "kf.E[0]").q, FDI_GOOD);
  assert_int_equal(get(e, "kf.X[0]").q, FDI_UNCERTAIN);
  assert_int_equal(get(e, "kf.NIS").q, FDI_UNCERTAIN);
  /* P0 = 2 I, C picks x1 and x3: with y2 lost, x1's update is the scalar one, 2 / (2 + 0.5) */
  assert_near(value_of(e, "kf.X[0]"), 2.0 / 2.5, 1e-15);
  assert_near(value_of(e, "kf.X[2]"), 0.0, 1e-15);
  assert_true(fabs(value_of(both, "kf.X[2]")) > 1.0); /* with it, x3 moves */
  assert_near(value_of(e, "kf.NIS"), 1.0 / 2.5, 1e-15);
  fdi_engine_free(e);
  fdi_engine_free(both);
}

/* Two million scans of the time-varying filter on an ill-conditioned plant (noise six decades
 * apart): S - R = C P- C' stays symmetric and equal to the Riccati solution. */
static void test_a_long_run_keeps_p_symmetric_and_at_its_limit(void **state) {
  (void)state;
  const char *stiff = "states = 3; inputs = 1; A = [0.999, 0.01, 0.0, 0.0, 0.995, 0.02, 0.0, "
                      "0.0, 0.9]; B = [0.0, 0.0, 1.0]; C = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, "
                      "0.0, 1.0]; Q = [1e-6, 1e-3, 1.0]; R = [1e-4, 1.0, 1e2]; P0 = 1e3;";
  char params[1024];
  snprintf(params, sizeof params, "%s mode = \"steady_state\";", stiff);
  fdi_engine *ss = load_filter(params, 3), *tv = load_filter(stiff, 3);
  put(ss, "u.OUT", 0.0, FDI_GOOD);
  put(tv, "u.OUT", 0.0, FDI_GOOD);
  for (int i = 0; i < 3; i++) {
    char name[32];
    snprintf(name, sizeof name, "y.OUT[%d]", i);
    put(ss, name, 0.0, FDI_GOOD);
    put(tv, name, 0.0, FDI_GOOD);
  }
  assert_int_equal(fdi_engine_tick(ss), FDI_OK);
  assert_int_equal(fdi_engine_run(tv, 2000000, 0.0), FDI_OK);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      char a[32], b[32];
      snprintf(a, sizeof a, "kf.S[%d]", i * 3 + j);
      snprintf(b, sizeof b, "kf.S[%d]", j * 3 + i);
      assert_near(value_of(tv, a), value_of(tv, b), 0.0);
      assert_near(value_of(tv, a), value_of(ss, a), 1e-9 * (1.0 + fabs(value_of(ss, a))));
    }
  assert_int_equal(get(tv, "kf.NIS").q, FDI_GOOD);
  fdi_engine_free(ss);
  fdi_engine_free(tv);
}

/* An absurd value is reported and not believed: a measurement 1e300 off leaves the estimate as
 * if that output were missing, and an absurd input (every innovation then beyond the gate)
 * restarts the filter from x0, P0 instead of letting it coast on the absurd prediction. */
static void test_absurd_values_do_not_poison_the_estimate(void **state) {
  (void)state;
  fdi_engine *e = load_filter(three_state, 2), *missing = load_filter(three_state, 2);
  put(e, "u.OUT", 0.0, FDI_GOOD);
  put(missing, "u.OUT", 0.0, FDI_GOOD);
  put(e, "y.OUT[0]", 1.0, FDI_GOOD);
  put(missing, "y.OUT[0]", 1.0, FDI_GOOD);
  put(e, "y.OUT[1]", 1e300, FDI_GOOD);
  put(missing, "y.OUT[1]", NAN, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_tick(missing), FDI_OK);
  for (int i = 0; i < 3; i++) {
    char name[32];
    snprintf(name, sizeof name, "kf.X[%d]", i);
    assert_near(value_of(e, name), value_of(missing, name), 0.0);
  }
  assert_int_equal(get(e, "kf.E[1]").q, FDI_UNCERTAIN); /* reported, not used */
  assert_near(get(e, "kf.E[1]").v, 1e300, 1e285);
  fdi_engine_free(missing);
  /* an absurd input for three scans, then good data: a clean filter again within a few scans */
  fdi_engine *clean = load_filter(three_state, 2);
  for (int k = 0; k < 60; k++) {
    double u = k >= 10 && k < 13 ? 1e300 : 0.0;
    put(e, "u.OUT", u, FDI_GOOD);
    put(clean, "u.OUT", 0.0, FDI_GOOD);
    put(e, "y.OUT[0]", 0.0, FDI_GOOD);
    put(e, "y.OUT[1]", 0.0, FDI_GOOD);
    put(clean, "y.OUT[0]", 0.0, FDI_GOOD);
    put(clean, "y.OUT[1]", 0.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_int_equal(fdi_engine_tick(clean), FDI_OK);
  }
  assert_int_equal(get(e, "kf.NIS").q, FDI_GOOD);
  assert_true(fabs(value_of(e, "kf.X[0]")) < 1e-6);
  assert_near(value_of(e, "kf.S[0]"), value_of(clean, "kf.S[0]"),
              1e-3 * value_of(clean, "kf.S[0]"));
  fdi_engine_free(e);
  fdi_engine_free(clean);
}

static void test_configs_it_cannot_run_are_refused_and_named(void **state) {
  (void)state;
  static const struct {
    const char *params, *said;
  } cases[] = {
      {"states = 2; A = [1.0, 0.0, 0.0];", "parameter 'A': has 3 elements; n x n = 2 x 2 needs 4"},
      {"states = 1; A = [2.0]; C = [0.0]; mode = \"steady_state\";",
       "the Riccati equation has no stabilising solution"},
      {"states = 1; A = [0.5]; C = [1.0]; R = [0.0];", "parameter 'R': is not positive definite"},
      {"states = 2; A = [0.5, 0.0, 0.0, 0.5]; C = [1.0, 0.0]; Q = [1.0, 0.5, 0.4, 1.0];",
       "parameter 'Q': is not symmetric"},
      {"states = 1; A = [0.5]; C = [1.0]; gain = [0.3];",
       "parameter 'gain': is for mode = \"steady_state\""},
      {"states = 1; A = [1.5]; C = [1.0]; mode = \"steady_state\"; gain = [0.1];",
       "A (I - K C) is not stable"},
      {"states = 1; A = [0.5]; C = [1.0]; x0 = [1.0, 2.0];",
       "parameter 'x0': needs 1 element, not 2"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    char cfg[1024];
    snprintf(
        cfg, sizeof cfg,
        "base_tick = 1.0;\nblocks = ( { name = \"y\"; type = \"input\"; },\n"
        "  { name = \"kf\"; type = \"kalman\"; %s } );\nconnections = [ \"y.OUT -> kf.Y\" ];\n",
        cases[i].params);
    const char *msg = load_fails(cfg);
    if (!strstr(msg, cases[i].said) || !strstr(msg, "kf"))
      fail_msg("%s: said '%s', not '%s'", cases[i].params, msg, cases[i].said);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_scalar_steady_state_is_the_closed_form),
      cmocka_unit_test(test_time_varying_agrees_with_the_textbook_recursion),
      cmocka_unit_test(test_steady_state_is_the_limit_of_the_time_varying_filter),
      cmocka_unit_test(test_its_three_paths_agree),
      cmocka_unit_test(test_correlated_noise_is_the_decorrelated_filter),
      cmocka_unit_test(test_parity_observer_form_is_the_kalman_predictor),
      cmocka_unit_test(test_fault_free_innovations_are_white_with_covariance_s),
      cmocka_unit_test(test_missing_measurements_keep_predicting),
      cmocka_unit_test(test_a_long_run_keeps_p_symmetric_and_at_its_limit),
      cmocka_unit_test(test_absurd_values_do_not_poison_the_estimate),
      cmocka_unit_test(test_configs_it_cannot_run_are_refused_and_named),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
