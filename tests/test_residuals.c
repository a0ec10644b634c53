/* test_residuals.c - parity residuals, thresholds and CUSUM against theory, isolation, alarms. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../blocks/threshold.h"
#include "support.h"

/* ---- Parity residuals ----------------------------------------------------------------------- */

/* The plant: x(k+1) = A x + B u, y = x (2 states, 1 input, 2 outputs). */
static const double PA[4] = {0.9, 0.1, 0.0, 0.8}, PB[2] = {0.5, 1.0};

static const char *residual_cfg =
    "base_tick = 1.0;\n"
    "blocks = ( { name = \"u\"; type = \"input\"; }, { name = \"y\"; type = \"input\"; width = 2; "
    "},\n"
    "  { name = \"ss\"; type = \"parity\"; states = 2; inputs = 1; outputs = 2;\n"
    "    A = [0.9, 0.1, 0.0, 0.8]; B = [0.5, 1.0]; C = [1.0, 0.0, 0.0, 1.0];\n"
    "    w_num = [0.2]; w_den = [1.0, -0.8]; },\n"
    "  { name = \"ps\"; type = \"parity_space\"; states = 2; inputs = 1; outputs = 2; s = 2;\n"
    "    residuals = 4; A = [0.9, 0.1, 0.0, 0.8]; B = [0.5, 1.0]; C = [1.0, 0.0, 0.0, 1.0]; } );\n"
    "connections = [ \"u.OUT -> ss.U\", \"y.OUT -> ss.Y\", \"u.OUT -> ps.U\", \"y.OUT -> ps.Y\" "
    "];\n";

/* Runs the plant from x0 with a fault f added to y[0] from sample 50 on; checks both forms. */
static void run_parity(double x1, double x2, double fault) {
  fdi_engine *e = load_ok(residual_cfg);
  fdi_ref u = ref_of(e, "u.OUT"), y0 = ref_of(e, "y.OUT[0]"), y1 = ref_of(e, "y.OUT[1]");
  double x[2] = {x1, x2}, w = 0.0, worst_ss = 0.0, worst_ps = 0.0;
  int moved = 0;
  for (int k = 0; k < 200; k++) {
    double uk = sin(0.3 * k) + 0.5 * cos(0.07 * k), f = k >= 50 ? fault : 0.0;
    fdi_engine_write(e, u, uk, FDI_GOOD);
    fdi_engine_write(e, y0, x[0] + f, FDI_GOOD);
    fdi_engine_write(e, y1, x[1], FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    /* The residual of channel 0 is the fault through W = 0.2 / (1 - 0.8 q^-1). */
    w = 0.8 * w + 0.2 * f;
    if (x1 == 0.0 && x2 == 0.0) {
      worst_ss = fmax(worst_ss, fabs(value_of(e, "ss.R[0]") - w));
      worst_ss = fmax(worst_ss, fabs(value_of(e, "ss.R[1]")));
    }
    if (k >= 2) {
      double r2 = 0.0;
      for (int i = 0; i < 4; i++) {
        char name[32];
        snprintf(name, sizeof name, "ps.R[%d]", i);
        r2 += value_of(e, name) * value_of(e, name);
      }
      if (k < 50)
        worst_ps = fmax(worst_ps, sqrt(r2)); /* before the fault */
      else
        moved |= sqrt(r2) > 0.1 * fault;
    }
    double n0 = PA[0] * x[0] + PA[1] * x[1] + PB[0] * uk,
           n1 = PA[2] * x[0] + PA[3] * x[1] + PB[1] * uk;
    x[0] = n0, x[1] = n1;
  }
  if (x1 == 0.0 && x2 == 0.0) assert_true(worst_ss < 1e-12);
  /* The parity space does not depend on the initial state. */
  assert_true(worst_ps < 1e-12);
  if (fault != 0.0) assert_true(moved);
  fdi_engine_free(e);
}

static void test_parity_residual_is_zero_for_a_matched_model(void **state) {
  (void)state;
  run_parity(0.0, 0.0, 0.0);
}

static void test_parity_residual_equals_the_filtered_sensor_fault(void **state) {
  (void)state;
  run_parity(0.0, 0.0, 3.0);
}

static void test_parity_space_ignores_the_initial_state(void **state) {
  (void)state;
  run_parity(4.0, -2.0, 3.0);
}

static void test_parity_transfer_function_form(void **state) {
  (void)state;
  /* y(k) = 0.9 y(k-1) + 0.5 u(k-1): P = 0.5 q^-1 / (1 - 0.9 q^-1). */
  fdi_engine *e = load_ok(
      "base_tick = 1.0;\n"
      "blocks = ( { name = \"u\"; type = \"input\"; }, { name = \"y\"; type = \"input\"; },\n"
      "  { name = \"p\"; type = \"parity\"; num = [0.0, 0.5]; den = [1.0, -0.9]; } );\n"
      "connections = [ \"u.OUT -> p.U\", \"y.OUT -> p.Y\" ];\n");
  double y = 0.0, worst = 0.0;
  for (int k = 0; k < 100; k++) {
    double uk = sin(0.2 * k);
    fdi_engine_write(e, ref_of(e, "u.OUT"), uk, FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "y.OUT"), y, FDI_GOOD);
    fdi_engine_tick(e);
    worst = fmax(worst, fabs(value_of(e, "p.R")));
    y = 0.9 * y + 0.5 * uk;
  }
  assert_true(worst < 1e-12);
  fdi_engine_free(e);
}

/* A model linearised at an operating point: the process y = 50 + 0.9 (y - 50) + 0.5 (u - 20)
 * seen in absolute units; with u_op = 20, y_op = 50 the residual is zero, and without them it
 * is off by the operating point's own output. */
static void test_parity_works_in_deviations_from_the_operating_point(void **state) {
  (void)state;
  for (int with_op = 0; with_op < 2; with_op++) {
    char cfg[1024];
    snprintf(
        cfg, sizeof cfg,
        "base_tick = 1.0;\n"
        "blocks = ( { name = \"u\"; type = \"input\"; }, { name = \"y\"; type = \"input\"; },\n"
        "  { name = \"p\"; type = \"parity\"; states = 1; A = [0.9]; B = [0.5]; C = [1.0];%s "
        "} );\n"
        "connections = [ \"u.OUT -> p.U\", \"y.OUT -> p.Y\" ];\n",
        with_op ? " u_op = 20.0; y_op = 50.0;" : "");
    fdi_engine *e = load_ok(cfg);
    double y = 50.0, worst = 0.0, last = 0.0;
    for (int k = 0; k < 100; k++) {
      double uk = 20.0 + sin(0.2 * k);
      fdi_engine_write(e, ref_of(e, "u.OUT"), uk, FDI_GOOD);
      fdi_engine_write(e, ref_of(e, "y.OUT"), y, FDI_GOOD);
      fdi_engine_tick(e);
      last = value_of(e, "p.R");
      worst = fmax(worst, fabs(last));
      y = 50.0 + 0.9 * (y - 50.0) + 0.5 * (uk - 20.0);
    }
    if (with_op)
      assert_true(worst < 1e-12);
    else /* the model's own steady state for u = 20 is 100, so R tends to 50 - 100 */
      assert_near(last, -50.0, 0.01); /* less its 100 * 0.9^k transient, 3e-3 at k = 99 */
    fdi_engine_free(e);
  }
  /* One value for all, or one per element; else refused and named. */
  const char *msg = load_fails(
      "base_tick = 1.0;\n"
      "blocks = ( { name = \"u\"; type = \"input\"; }, { name = \"y\"; type = \"input\"; },\n"
      "  { name = \"p\"; type = \"parity\"; states = 1; A = [0.9]; B = [0.5]; C = [1.0];\n"
      "    u_op = [20.0, 1.0]; } );\n"
      "connections = [ \"u.OUT -> p.U\", \"y.OUT -> p.Y\" ];\n");
  if (!strstr(msg, "test.cfg:4: block 'p' (parity): parameter 'u_op': needs 1 element, not 2"))
    fail_msg("unexpected: %s", msg);
}

static void test_parity_space_checks_the_number_of_relations(void **state) {
  (void)state;
  const char *msg = load_fails(
      "base_tick = 1.0;\n"
      "blocks = ( { name = \"u\"; type = \"input\"; }, { name = \"y\"; type = \"input\"; width = "
      "2; },\n"
      "  { name = \"ps\"; type = \"parity_space\"; states = 2; inputs = 1; outputs = 2; s = 2;\n"
      "    residuals = 3; A = [0.9, 0.1, 0.0, 0.8]; B = [0.5, 1.0]; C = [1.0, 0.0, 0.0, 1.0]; } "
      ");\n"
      "connections = [ \"u.OUT -> ps.U\", \"y.OUT -> ps.Y\" ];\n");
  assert_non_null(strstr(msg, "test.cfg:4: block 'ps' (parity_space): parameter 'residuals': is 3, "
                              "but (s + 1) p - rank(O_s) = 3 x 2 - 2 = 4 relations exist"));
}

/* ---- Thresholds ----------------------------------------------------------------------------- */

/* N(0, sigma^2) noise into a threshold block configured by `params`. */
static fdi_engine *noisy_threshold(double mean, double sigma, const char *params) {
  char cfg[1024];
  snprintf(cfg, sizeof cfg,
           "seed = 5;\nbase_tick = 1.0;\n"
           "blocks = ( { name = \"m\"; type = \"constant\"; value = %.17g; },\n"
           "  { name = \"n\"; type = \"fault.noise\"; sigma = %.17g; },\n"
           "  { name = \"th\"; type = \"threshold\"; %s } );\n"
           "connections = [ \"m.OUT -> n.IN\", \"n.OUT -> th.R\" ];\n",
           mean, sigma, params);
  return load_ok(cfg);
}

static double active_fraction(fdi_engine *e, long samples) {
  fdi_ref sym = ref_of(e, "th.SYMPTOM");
  long on = 0;
  for (long k = 0; k < samples; k++) {
    fdi_engine_tick(e);
    on += fdi_engine_read(e, sym).v != 0.0;
  }
  return (double)on / (double)samples;
}

static void test_statistical_false_alarm_rate_matches_the_gaussian_tail(void **state) {
  (void)state;
  const long N = 1000000;
  for (int n_on = 1; n_on <= 2; n_on++) {
    char params[256];
    snprintf(params, sizeof params, "method = \"statistical\"; learn = 0; delta = 2.0; n_on = %d;",
             n_on);
    fdi_engine *e = noisy_threshold(0.0, 1.0, params);
    double p = erfc(2.0 / sqrt(2.0)); /* P(|z| > 2) = 0.0455 */
    /* n_on consecutive exceedances: active while the current run is at least n_on long. */
    double expect = pow(p, n_on), got = active_fraction(e, N);
    /* Five standard errors of a binomial fraction, widened by the run correlation (1 + p). */
    double tol = 5.0 * sqrt(expect * (1.0 - expect) * (1.0 + 2.0 * p) / (double)N);
    if (fabs(got - expect) > tol)
      fail_msg("n_on = %d: fraction %.6f, expected %.6f +/- %.6f", n_on, got, expect, tol);
    fdi_engine_free(e);
  }
}

static void test_statistical_bound_is_learned_then_frozen(void **state) {
  (void)state;
  fdi_engine *e =
      noisy_threshold(5.0, 2.0, "method = \"statistical\"; learn = 10000; delta = 3.0;");
  for (int k = 0; k < 10000; k++) {
    fdi_engine_tick(e);
    assert_near(value_of(e, "th.SYMPTOM"), 0.0, 0.0); /* no symptom while learning */
  }
  assert_near(value_of(e, "th.LEARNING"), 0.0, 0.0);
  /* RN = (r - mu) / (3 sigma): its spread shows what was learned. */
  double s1 = 0.0, s2 = 0.0;
  for (int k = 0; k < 100000; k++) {
    fdi_engine_tick(e);
    double v = value_of(e, "th.RN");
    s1 += v, s2 += v * v;
  }
  double m = s1 / 1e5, sd = sqrt(s2 / 1e5 - m * m);
  /* mu within 5 standard errors of the learning window (2/100 each), sigma within 5 %. */
  assert_near(m * 3.0 * 2.0, 0.0, 5.0 * 0.02 + 5.0 * 2.0 / sqrt(1e5));
  assert_near(sd, 1.0 / 3.0, 0.05 / 3.0);
  fdi_engine_free(e);
}

static void test_hysteresis_and_bad_input(void **state) {
  (void)state;
  fdi_engine *e = load_ok("base_tick = 1.0;\n"
                          "blocks = ( { name = \"r\"; type = \"input\"; },\n"
                          "  { name = \"th\"; type = \"threshold\"; method = \"fixed\"; t = 1.0;\n"
                          "    n_on = 2; n_off = 3; clear_ratio = 0.5; } );\n"
                          "connections = [ \"r.OUT -> th.R\" ];\n");
  const double r[] = {2.0, NAN, 2.0, 0.8, 0.4, 0.4, 0.8, 0.4, 0.4, 0.4, 0.0};
  const int sym[] = {0, 0, 1, 1, 1, 1, 1, 1, 1, 0, 0};
  for (int k = 0; k < 11; k++) {
    fdi_engine_write(e, ref_of(e, "r.OUT"), r[k], FDI_GOOD);
    fdi_engine_tick(e);
    fdi_signal s = fdi_engine_read(e, ref_of(e, "th.SYMPTOM"));
    assert_near(s.v, sym[k], 0.0);
    assert_int_equal(s.q, isfinite(r[k]) ? FDI_GOOD : FDI_BAD);
  }
  /* Raised at t = 2 s: the NaN sample advanced no counter. */
  assert_near(value_of(e, "th.T_DETECT"), 2.0, 0.0);
  fdi_engine_free(e);
}

/* Mean run length: samples from start to the first symptom, over runs with seeds 1..runs. */
static double mean_run_length(double mean, int runs) {
  char cfg[1024], err[FDI_ERR_LEN];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\n"
           "blocks = ( { name = \"m\"; type = \"constant\"; value = %.17g; },\n"
           "  { name = \"n\"; type = \"fault.noise\"; sigma = 1.0; },\n"
           "  { name = \"th\"; type = \"threshold\"; method = \"cusum\"; learn = 0;\n"
           "    cusum_k = 0.25; arl0 = 400.0; } );\n"
           "connections = [ \"m.OUT -> n.IN\", \"n.OUT -> th.R\" ];\n",
           mean);
  long total = 0;
  for (int r = 1; r <= runs; r++) {
    fdi_load_options opt = {.use_seed = 1, .seed = (uint64_t)r};
    fdi_engine *e = fdi_engine_load_string(cfg, "cusum.cfg", &opt, err, sizeof err);
    if (!e) fail_msg("%s", err);
    fdi_ref sym = ref_of(e, "th.SYMPTOM");
    long k = 0;
    do {
      fdi_engine_tick(e);
      k++;
    } while (fdi_engine_read(e, sym).v == 0.0 && k < 100000);
    total += k;
    fdi_engine_free(e);
  }
  return (double)total / runs;
}

/* One wild sample (1e308) raises the symptom; the capped sum (2 h) drains by k a sample on a
 * residual back at mu, so the symptom clears when S reaches h: (7.5 - 4) / 0.5 = 7 samples. */
static void test_cusum_clears_after_a_wild_sample(void **state) {
  (void)state;
  fdi_engine *e = load_ok("blocks = ( { name = \"r\"; type = \"input\"; },\n"
                          "  { name = \"c\"; type = \"threshold\"; method = \"cusum\"; learn = 0; "
                          "cusum_k = 0.5; cusum_h = 4.0; } );\n"
                          "connections = [ \"r.OUT -> c.R\" ];\nbase_tick = 1.0;\n");
  fdi_ref r = ref_of(e, "r.OUT"), sym = ref_of(e, "c.SYMPTOM"), rn = ref_of(e, "c.RN");
  fdi_signal out;
  for (int k = 0; k < 5; k++) fdi_engine_write(e, r, 0.0, FDI_GOOD), fdi_engine_tick(e);
  /* Not through the input block's check: a block upstream could pass 1e308 on as GOOD. */
  fdi_engine_write(e, r, 1e308, FDI_GOOD);
  fdi_engine_tick(e);
  assert_near(fdi_engine_read(e, sym).v, 1.0, 0.0);
  assert_near(fdi_engine_read(e, rn).v, 7.5 / 4.0, 1e-15);
  for (int k = 1; k <= 7; k++) {
    fdi_engine_write(e, r, 0.0, FDI_GOOD);
    fdi_engine_tick(e);
    out = fdi_engine_read(e, sym);
    assert_int_equal(out.q, FDI_GOOD);
    assert_near(out.v, k < 7 ? 1.0 : 0.0, 0.0);
  }
  fdi_engine_free(e);
}

static void test_cusum_run_lengths_match_the_design(void **state) {
  (void)state;
  /* k = 0.25 (to detect 0.5 sigma), h from a target ARL0 of 400 samples. */
  const double k = 0.25;
  double arl0 = mean_run_length(0.0, 2000);
  /* The run length is roughly exponential: the mean of 2000 has a 2.2 % standard error; the
   * Siegmund approximation adds a few percent. */
  if (fabs(arl0 - 400.0) > 0.12 * 400.0) fail_msg("in-control ARL %.1f, design 400", arl0);
  /* The h of that design, then the delay to a 0.5 sigma shift against the same formula. */
  double lo = 0.0, hi = 20.0;
  for (int i = 0; i < 100; i++) {
    double mid = 0.5 * (lo + hi);
    if (fdi_cusum_arl(0.0, k, mid) < 400.0)
      lo = mid;
    else
      hi = mid;
  }
  double h = 0.5 * (lo + hi), arl1 = fdi_cusum_arl(0.5, k, h);
  double delay = mean_run_length(0.5, 2000);
  if (fabs(delay - arl1) > 0.12 * arl1) fail_msg("delay %.2f samples, theory %.2f", delay, arl1);
  /* And the design is worth having: a 3-sigma Shewhart check would wait about 155
   * samples for the same shift. */
  assert_true(arl1 < 40.0);
}

/* ---- Isolation ------------------------------------------------------------------------------ */

static fdi_engine *with_symptoms(int n, const char *block) {
  char cfg[1024];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\n"
           "blocks = ( { name = \"s\"; type = \"input\"; width = %d; }, %s );\n"
           "connections = [ \"s.OUT -> b.S\" ];\n",
           n, block);
  return load_ok(cfg);
}

static void set_symptoms(fdi_engine *e, const int *s, int n) {
  for (int i = 0; i < n; i++) {
    char name[32];
    snprintf(name, sizeof name, "s.OUT[%d]", i);
    fdi_engine_write(e, ref_of(e, name), s[i], FDI_GOOD);
  }
  fdi_engine_tick(e);
}

static void test_signature_isolates_a_generalised_observer_bank(void **state) {
  (void)state;
  /* Estimator i ignores input i: a fault on input j shows in every residual but the j-th. */
  fdi_engine *e =
      with_symptoms(3, "{ name = \"b\"; type = \"signature\"; symptoms = 3; faults = 3;\n"
                       "  matrix = [0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0]; }");
  for (int j = 0; j < 3; j++) {
    int s[3] = {1, 1, 1};
    s[j] = 0;
    set_symptoms(e, s, 3);
    assert_near(value_of(e, "b.FAULT"), j + 1, 0.0);
  }
  set_symptoms(e, (int[]){1, 1, 1}, 3);
  assert_near(value_of(e, "b.FAULT"), -2.0, 0.0); /* no single fault explains it */
  set_symptoms(e, (int[]){0, 0, 0}, 3);
  assert_near(value_of(e, "b.FAULT"), 0.0, 0.0);
  fdi_engine_free(e);
}

static void test_signature_reports_ambiguity(void **state) {
  (void)state;
  /* Faults 1 and 2 may or may not show symptom 3 / 2: pattern (1, 1, 1) fits both. */
  fdi_engine *e =
      with_symptoms(3, "{ name = \"b\"; type = \"signature\"; symptoms = 3; faults = 3;\n"
                       "  matrix = [1.0, 1.0, 0.0, 1.0, -1.0, 0.0, -1.0, 1.0, 1.0]; }");
  set_symptoms(e, (int[]){1, 1, 1}, 3);
  assert_near(value_of(e, "b.FAULT"), -1.0, 0.0);
  assert_near(value_of(e, "b.CANDIDATES[0]"), 1.0, 0.0);
  assert_near(value_of(e, "b.CANDIDATES[1]"), 1.0, 0.0);
  assert_near(value_of(e, "b.CANDIDATES[2]"), 0.0, 0.0);
  set_symptoms(e, (int[]){1, 1, 0}, 3); /* only fault 1 allows S3 to stay off */
  assert_near(value_of(e, "b.FAULT"), 1.0, 0.0);
  set_symptoms(e, (int[]){1, 0, 1}, 3);
  assert_near(value_of(e, "b.FAULT"), 2.0, 0.0);
  /* Seed 000's rule, the identity: one residual names its sensor, two name nothing. */
  fdi_engine_free(e);
  e = with_symptoms(3, "{ name = \"b\"; type = \"signature\"; symptoms = 3; faults = 3;\n"
                       "  matrix = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]; }");
  set_symptoms(e, (int[]){0, 1, 0}, 3);
  assert_near(value_of(e, "b.FAULT"), 2.0, 0.0);
  set_symptoms(e, (int[]){0, 1, 1}, 3);
  assert_near(value_of(e, "b.FAULT"), -2.0, 0.0);
  fdi_engine_free(e);
}

static void test_symptom_tree_names_the_most_probable_cause(void **state) {
  (void)state;
  /* Seed 003 fig. 6: F2 shows S1, S2, S3; F3 shows S2, S3; F1 shows S1 only. */
  fdi_engine *e =
      with_symptoms(3, "{ name = \"b\"; type = \"symptom_tree\"; symptoms = 3; faults = 3;\n"
                       "  weights = [0.6, 0.2, 0.0,  0.0, 0.5, 0.3,  0.0, 0.5, 0.2]; }");
  /* S2 and S3 without S1: F2 scores (0.5 + 0.5) / 1.5, F3 (0.3 + 0.2) / 1.5. */
  set_symptoms(e, (int[]){0, 1, 1}, 3);
  assert_near(value_of(e, "b.BEST"), 2.0, 0.0);
  assert_near(value_of(e, "b.SCORE[1]"), 1.0 / 1.5, 1e-15);
  assert_near(value_of(e, "b.SCORE[2]"), 0.5 / 1.5, 1e-15);
  assert_near(value_of(e, "b.SCORE[0]"), 0.0, 0.0);
  assert_near(value_of(e, "b.COVERAGE[1]"), 1.0 / 1.2, 1e-15);
  assert_near(value_of(e, "b.COVERAGE[2]"), 1.0, 1e-15);
  set_symptoms(e, (int[]){1, 0, 0}, 3);
  assert_near(value_of(e, "b.BEST"), 1.0, 0.0);
  set_symptoms(e, (int[]){0, 0, 0}, 3);
  assert_near(value_of(e, "b.BEST"), 0.0, 0.0);
  fdi_engine_free(e);
}

static void test_alarms_latch_until_acknowledged_with_first_out(void **state) {
  (void)state;
  fdi_engine *e = load_ok("base_tick = 1.0;\n"
                          "blocks = ( { name = \"c\"; type = \"input\"; width = 3; },\n"
                          "  { name = \"ack\"; type = \"input\"; },\n"
                          "  { name = \"a\"; type = \"alarm\"; width = 3; } );\n"
                          "connections = [ \"c.OUT -> a.IN\", \"ack.OUT -> a.ACK\" ];\n");
  fdi_ref c[3] = {ref_of(e, "c.OUT[0]"), ref_of(e, "c.OUT[1]"), ref_of(e, "c.OUT[2]")};
  fdi_ref ack = ref_of(e, "ack.OUT");
  struct {
    int c0, c1, c2, ack, alarm0, alarm2, unack2, first;
  } seq[] = {
      {0, 0, 0, 0, 0, 0, 0, 0}, /* t = 0 quiet */
      {0, 0, 1, 0, 0, 1, 1, 3}, /* t = 1 alarm 3 first */
      {1, 0, 1, 0, 1, 1, 1, 3}, /* t = 2 then alarm 1: first out stays 3 */
      {0, 0, 0, 0, 1, 1, 1, 3}, /* t = 3 conditions gone, unacknowledged: latched */
      {0, 0, 0, 1, 0, 0, 0, 0}, /* t = 4 acknowledged: all clear, first out reset */
      {1, 0, 0, 0, 1, 0, 0, 1}, /* t = 5 a new episode starts with alarm 1 */
      {1, 0, 0, 0, 1, 0, 0, 1}, /* t = 6 ack held high: only its rising edge counts */
  };
  for (int k = 0; k < 7; k++) {
    fdi_engine_write(e, c[0], seq[k].c0, FDI_GOOD);
    fdi_engine_write(e, c[1], seq[k].c1, FDI_GOOD);
    fdi_engine_write(e, c[2], seq[k].c2, FDI_GOOD);
    fdi_engine_write(e, ack, k >= 4 ? 1.0 : 0.0, FDI_GOOD);
    fdi_engine_tick(e);
    assert_near(value_of(e, "a.ALARM[0]"), seq[k].alarm0, 0.0);
    assert_near(value_of(e, "a.ALARM[2]"), seq[k].alarm2, 0.0);
    assert_near(value_of(e, "a.UNACK[2]"), seq[k].unack2, 0.0);
    assert_near(value_of(e, "a.FIRST_OUT"), seq[k].first, 0.0);
  }
  assert_near(value_of(e, "a.T_RAISED[2]"), 1.0, 0.0);
  assert_near(value_of(e, "a.T_RAISED[0]"), 5.0, 0.0);
  assert_near(value_of(e, "a.COUNT[0]"), 2.0, 0.0);
  assert_near(value_of(e, "a.UNACK[0]"), 1.0, 0.0);
  fdi_engine_free(e);
}

/* ---- A drifting sensor in closed loop (configs/three_tank_drift.cfg) ------------------------- */

/* The shipped config, with a drift of `rate` mm/s on sensor `sensor` (0: none) and a seed. */
static fdi_engine *drift_run(int sensor, double rate, uint64_t seed) {
  char set[64];
  snprintf(set, sizeof set, "drift%d.rate=%.17g", sensor ? sensor : 1, sensor ? rate : 0.0);
  const char *sets[] = {set};
  fdi_load_options opt = {.overrides = sets, .n_overrides = 1, .use_seed = 1, .seed = seed};
  return load_file_ok("configs/three_tank_drift.cfg", &opt);
}

/* The LQ servo holds the drifting measurement on its setpoint and walks the true level away;
 * the parity residual against the tanks' model exposes the drift. For every sensor, both signs
 * and ten seeds: the first alarm names the drifting sensor, while the true level is less than
 * 3 mm off its operating point (the spec a level loop might have is +-10 mm). */
static void test_a_drifting_sensor_is_named_before_the_level_is_off_spec(void **state) {
  (void)state;
  const double op[3] = {400.0, 300.0, 200.0}, rate = 0.01, onset = 68.0; /* 0.6 mm/min */
  double worst_true = 0.0, worst_delay = 0.0, worst_drift = 0.0;
  for (int sensor = 1; sensor <= 3; sensor++)
    for (int sign = -1; sign <= 1; sign += 2)
      for (uint64_t seed = 1; seed <= 10; seed++) {
        fdi_engine *e = drift_run(sensor, sign * rate, seed);
        char h[32];
        snprintf(h, sizeof h, "tank.H%d", sensor);
        int first = 0, k = 0;
        for (; k < 2000 && !first; k++) {
          fdi_engine_tick(e);
          first = (int)value_of(e, "alarms.FIRST_OUT");
        }
        double t = 0.68 * (k - 1);
        if (first != sensor)
          fail_msg("drift %+g mm/s on h%d, seed %llu: first alarm %d at t = %.2f s", sign * rate,
                   sensor, (unsigned long long)seed, first, t);
        assert_true(t > onset); /* nothing before the fault */
        assert_near(value_of(e, "isolate.FAULT"), sensor, 0.0);
        worst_true = fmax(worst_true, fabs(value_of(e, h) - op[sensor - 1]));
        worst_delay = fmax(worst_delay, t - onset);
        worst_drift = fmax(worst_drift, rate * (t - onset));
        fdi_engine_free(e);
      }
  print_message("sensor drift 0.6 mm/min, 60 runs: alarm at most %.0f s after the onset (drift "
                "%.2f mm), true level at most %.2f mm off\n",
                worst_delay, worst_drift, worst_true);
  assert_true(worst_true < 3.0);
}

/* Fault-free: five runs of 10^4 samples (1.9 hours each), three channels, CUSUM designed for
 * ARL0 = 10^5 samples: 1.5 false raises expected in all; more than 4 would say the design is
 * off (with sigma learned from 100 samples it gave 17 in one run). */
static void test_the_drift_diagram_is_quiet_without_a_fault(void **state) {
  (void)state;
  int raises = 0;
  for (uint64_t seed = 1; seed <= 5; seed++) {
    fdi_engine *e = drift_run(0, 0.0, seed);
    assert_int_equal(fdi_engine_run(e, 10000, 0.0), FDI_OK);
    for (int i = 0; i < 3; i++) {
      char name[32];
      snprintf(name, sizeof name, "alarms.COUNT[%d]", i);
      raises += (int)value_of(e, name);
    }
    fdi_engine_free(e);
  }
  print_message("fault-free: %d false raises in 5 x 10^4 samples x 3 channels (1.5 expected)\n",
                raises);
  assert_true(raises <= 4);
}

/* threshold track > 0: CENTRE is the exponential mean of R with weight dt / (track + dt), R is
 * judged against its value before the sample; a step stands out at once, a ramp slower than
 * the tracking does not. */
static void test_threshold_tracks_a_drifting_mean(void **state) {
  (void)state;
  fdi_engine *e = load_ok("blocks = ( { name = \"r\"; type = \"input\"; },"
                          " { name = \"th\"; type = \"threshold\"; method = \"fixed\"; t = 1.0;"
                          "   track = 9.0; } );"
                          "connections = [ \"r.OUT -> th.R\" ];"
                          "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"r\", \"th\"]; } );");
  fdi_ref r = ref_of(e, "r.OUT");
  double centre = 0.0, a = 1.0 / 10.0;
  for (int k = 0; k < 200; k++) { /* a ramp of 0.05 a sample: the lag settles at 0.45 < t */
    double v = 0.05 * k;
    assert_int_equal(fdi_engine_write(e, r, v, FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (k == 0) centre = v;
    assert_near(value_of(e, "th.RN[0]"), v - centre, 1e-12);
    centre += a * (v - centre);
    assert_near(value_of(e, "th.CENTRE[0]"), centre, 1e-12);
    assert_near(value_of(e, "th.SYMPTOM[0]"), 0.0, 0.0);
  }
  assert_int_equal(fdi_engine_write(e, r, 0.05 * 200 + 1.5, FDI_GOOD), FDI_OK); /* a step */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "th.SYMPTOM[0]"), 1.0, 0.0);
  fdi_engine_free(e);
}

/* configs/three_tank_model_error.cfg (seed 003 figures 3-4): with the 10 % outlet mismatch the
 * fault-free h3 residual's mean drifts far beyond the 5 mm bound, so the fixed bound is raised
 * most of the time; the tracked bound raises nothing in the 6000 s; a 10 mm bias on h3 at
 * 3000 s is raised by the tracked bound within 2 s. */
static void test_parity_under_model_error(void **state) {
  (void)state;
  for (int faulty = 0; faulty < 2; faulty++) {
    const char *set[] = {"bias3.bias=-10.0"};
    fdi_load_options o = {.overrides = set, .n_overrides = faulty};
    fdi_engine *e = load_file_ok("configs/three_tank_model_error.cfg", &o);
    long n = 0, fixed_on = 0, tracked_before = 0;
    double first = -1.0, worst = 0.0;
    for (long k = 0; k < 8824; k++) {
      double t = fdi_engine_time(e);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      worst = fmin(worst, value_of(e, "model.R[2]"));
      if (t < 3000.0) {
        n++;
        fixed_on += value_of(e, "fixed.SYMPTOM[2]") > 0;
        tracked_before += value_of(e, "tracked.SYMPTOM[2]") > 0;
      } else if (first < 0 && value_of(e, "tracked.SYMPTOM[2]") > 0) {
        first = t;
      }
    }
    fdi_engine_free(e);
    assert_true(worst < -20.0);      /* the drifting mean, far beyond the noise */
    assert_true(fixed_on > 0.9 * n); /* the fixed bound is useless under it */
    assert_int_equal(tracked_before, 0);
    if (faulty)
      assert_true(first >= 3000.0 && first < 3002.0);
    else
      assert_true(first < 0.0);
  }
}

/* Directional residuals (seed 003 eqs. 11-19): the three-tank's parity model with two fault
 * directions, pump 1 (Bf = B's first column) and an h1 sensor offset (Df = e1); residual 1 made
 * insensitive to the pump, residual 2 to the h1 sensor. The measurements are simulated here:
 * a constant pump fault leaves the directional residual 1 at 0 in steady state while the plain
 * one shows it; a constant h1 offset never reaches residual 2 (a static direction); residual 3
 * is the plain one. */
static void test_parity_directional_residuals(void **state) {
  (void)state;
  const double A[9] = {0.9923281744,    0.007642245719, 2.950701052e-05,
                       0.007642245719,  0.9847154357,   0.007614078499,
                       2.950701053e-05, 0.007614078499, 0.9850316524};
  const double B0[3] = {0.04398603053, 0.0001693771257, 4.356901818e-07}; /* B's column 1 */
  const char *model =
      "states = 3; inputs = 2; outputs = 3;"
      " A = [0.9923281744, 0.007642245719, 2.950701052e-05, 0.007642245719, 0.9847154357,"
      "      0.007614078499, 2.950701053e-05, 0.007614078499, 0.9850316524];"
      " B = [0.04398603053, 4.356901817e-07, 0.0001693771257, 0.0001689612184,"
      "      4.356901818e-07, 0.04382432523];"
      " C = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];";
  char cfg[4096];
  snprintf(cfg, sizeof cfg,
           "blocks = ( { name = \"u\"; type = \"input\"; width = 2; },"
           " { name = \"y\"; type = \"input\"; width = 3; },"
           " { name = \"plain\"; type = \"parity\"; %s },"
           " { name = \"dir\"; type = \"parity\"; %s faults = 2;"
           "   Bf = [0.04398603053, 0.0, 0.0001693771257, 0.0, 4.356901818e-07, 0.0];"
           "   Df = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];"
           "   decouple = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]; } );"
           "connections = [ \"u.OUT -> plain.U\", \"y.OUT -> plain.Y\", \"u.OUT -> dir.U\","
           "  \"y.OUT -> dir.Y\" ];"
           "tasks = ( { name = \"a\"; period = 0.68; blocks = [\"u\", \"y\", \"plain\", \"dir\"];"
           " } );",
           model, model);
  for (int sensor = 0; sensor < 2; sensor++) {
    fdi_engine *e = load_ok(cfg);
    fdi_ref u = ref_of(e, "u.OUT"), y = ref_of(e, "y.OUT");
    double x[3] = {0, 0, 0};
    for (int k = 0; k < 6000; k++) {
      double meas[3] = {x[0], x[1], x[2]};
      if (sensor) meas[0] += 3.0;
      for (int i = 0; i < 2; i++) {
        fdi_ref r = u;
        r.element = i;
        assert_int_equal(fdi_engine_write(e, r, 0.0, FDI_GOOD), FDI_OK);
      }
      for (int i = 0; i < 3; i++) {
        fdi_ref r = y;
        r.element = i;
        assert_int_equal(fdi_engine_write(e, r, meas[i], FDI_GOOD), FDI_OK);
      }
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      if (sensor) {
        assert_near(value_of(e, "dir.R[1]"), 0.0, 1e-12); /* at every sample */
        assert_near(value_of(e, "plain.R[0]"), 3.0, 1e-12);
      }
      assert_near(value_of(e, "dir.R[2]"), value_of(e, "plain.R[2]"), 1e-12);
      double nx[3];
      for (int i = 0; i < 3; i++) {
        nx[i] = sensor ? 0.0 : 2.0 * B0[i]; /* the pump delivers 2 ml/s more than commanded */
        for (int j = 0; j < 3; j++) nx[i] += A[i * 3 + j] * x[j];
      }
      memcpy(x, nx, sizeof x);
    }
    if (!sensor) {
      double plain = value_of(e, "plain.R[0]"), dir = value_of(e, "dir.R[0]");
      assert_true(fabs(plain) > 10.0); /* the pump fault is all over the plain residual */
      assert_true(fabs(dir) < 1e-3 * fabs(plain));
      assert_true(fabs(value_of(e, "dir.R[1]")) > 1.0); /* the others still see it */
    }
    fdi_engine_free(e);
  }
  /* a decoupling that leaves nothing is refused, named */
  snprintf(cfg, sizeof cfg,
           "blocks = ( { name = \"c\"; type = \"constant\"; value = 1.0; },"
           " { name = \"m\"; type = \"parity\"; num = [1.0]; faults = 1; Df = [1.0];"
           "   decouple = [1.0]; } );"
           "connections = [ \"c.OUT -> m.U\", \"c.OUT -> m.Y\" ]; base_tick = 1.0;");
  const char *msg = load_fails(cfg);
  assert_non_null(strstr(msg, "'decouple'"));
  assert_non_null(strstr(msg, "sees no output at all"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_threshold_tracks_a_drifting_mean),
      cmocka_unit_test(test_parity_under_model_error),
      cmocka_unit_test(test_parity_directional_residuals),
      cmocka_unit_test(test_parity_residual_is_zero_for_a_matched_model),
      cmocka_unit_test(test_parity_residual_equals_the_filtered_sensor_fault),
      cmocka_unit_test(test_parity_space_ignores_the_initial_state),
      cmocka_unit_test(test_parity_transfer_function_form),
      cmocka_unit_test(test_parity_works_in_deviations_from_the_operating_point),
      cmocka_unit_test(test_parity_space_checks_the_number_of_relations),
      cmocka_unit_test(test_statistical_false_alarm_rate_matches_the_gaussian_tail),
      cmocka_unit_test(test_statistical_bound_is_learned_then_frozen),
      cmocka_unit_test(test_hysteresis_and_bad_input),
      cmocka_unit_test(test_cusum_run_lengths_match_the_design),
      cmocka_unit_test(test_cusum_clears_after_a_wild_sample),
      cmocka_unit_test(test_signature_isolates_a_generalised_observer_bank),
      cmocka_unit_test(test_signature_reports_ambiguity),
      cmocka_unit_test(test_symptom_tree_names_the_most_probable_cause),
      cmocka_unit_test(test_alarms_latch_until_acknowledged_with_first_out),
      cmocka_unit_test(test_a_drifting_sensor_is_named_before_the_level_is_off_spec),
      cmocka_unit_test(test_the_drift_diagram_is_quiet_without_a_fault),
  };
  return cmocka_run_group_tests_name("residuals", tests, NULL, NULL);
}
