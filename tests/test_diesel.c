/*
 * test_diesel.c - seed 002's pieces: the diesel air-path plant (mass balances, the signs of its
 * static gains, the actuator time constant), the relative-ramp fault, the drive profile, the
 * Takagi-Sugeno block against closed forms, and `fdi identify ts` recovering a known model.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

/* The engine at a fixed working point, run to rest; the outputs named in `out` read at the end. */
static void engine_at(double n, double fuel, double egr, double tva, double seconds,
                      const char *const *names, double *out, int count) {
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           "blocks = ( { name = \"n\"; type = \"constant\"; value = %.17g; },"
           " { name = \"f\"; type = \"constant\"; value = %.17g; },"
           " { name = \"e\"; type = \"constant\"; value = %.17g; },"
           " { name = \"t\"; type = \"constant\"; value = %.17g; },"
           " { name = \"eng\"; type = \"plant.diesel_air\"; n0 = 1500.0; fuel0 = 20.0; }"
           " );"
           "connections = [ \"n.OUT -> eng.N\", \"f.OUT -> eng.FUEL\", \"e.OUT -> eng.EGR\","
           " \"t.OUT -> eng.TVA\" ];"
           "tasks = ( { name = \"a\"; period = 0.1; blocks = [\"n\", \"f\", \"e\", \"t\", "
           "\"eng\"]; } );",
           n, fuel, egr, tva);
  fdi_engine *e = load_ok(cfg);
  for (int k = 0; k < (int)(seconds / 0.1); k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
  for (int i = 0; i < count; i++) out[i] = value_of(e, names[i]);
  fdi_engine_free(e);
}

static void test_diesel_mass_balance_at_rest(void **state) {
  (void)state;
  const char *const names[] = {"eng.W_AIR", "eng.W_EGR", "eng.W_CYL", "eng.W_TURB", "eng.W_FUEL"};
  double v[5];
  /* oil warm-up is slow (600 s) but leaves the gas states at rest within 1e-6 */
  engine_at(2200.0, 30.0, 30.0, 80.0, 60.0, names, v, 5);
  /* intake: fresh air + EGR = cylinder flow; exhaust: cylinder + fuel = EGR + turbine */
  assert_near(v[0] + v[1], v[2], 1e-4 * v[2]);
  assert_near(v[2] + v[4] - v[1], v[3], 1e-4 * v[3]);
  /* overall: fresh air + fuel leaves through the turbine */
  assert_near(v[0] + v[4], v[3], 1e-4 * v[3]);
  /* a plausible operating point for a 2.8 l engine: 60 to 120 g/s of air, 5 to 20 % EGR */
  assert_true(v[0] > 60.0 && v[0] < 120.0);
  assert_true(v[1] / v[2] > 0.05 && v[1] / v[2] < 0.2);
}

static void test_diesel_static_gain_signs(void **state) {
  (void)state;
  const char *const names[] = {"eng.W_AIR"};
  double base, egr_more, tva_less, fuel_more;
  engine_at(2000.0, 25.0, 30.0, 80.0, 40.0, names, &base, 1);
  engine_at(2000.0, 25.0, 40.0, 80.0, 40.0, names, &egr_more, 1);
  engine_at(2000.0, 25.0, 30.0, 30.0, 40.0, names, &tva_less, 1);
  engine_at(2000.0, 35.0, 30.0, 80.0, 40.0, names, &fuel_more, 1);
  assert_true(egr_more < base - 1.0); /* more EGR, less fresh air */
  assert_true(tva_less < base - 1.0); /* throttled, less fresh air */
  assert_true(fuel_more > base);      /* more exhaust energy, more boost, more air */
}

/* The TVA position answers a command step as a first-order lag of time constant tau_tva, and
 * TVA_LAG multiplies it. */
static void test_diesel_tva_time_constant(void **state) {
  (void)state;
  for (int lag = 1; lag <= 2; lag++) {
    char cfg[2048];
    snprintf(cfg, sizeof cfg,
             "blocks = ( { name = \"n\"; type = \"constant\"; value = 1500.0; },"
             " { name = \"f\"; type = \"constant\"; value = 20.0; },"
             " { name = \"e\"; type = \"constant\"; value = 30.0; },"
             " { name = \"t\"; type = \"source.step\"; t0 = 1.0; initial = 100.0; final = 50.0; },"
             " { name = \"g\"; type = \"constant\"; value = %d.0; },"
             " { name = \"eng\"; type = \"plant.diesel_air\"; tau_tva = 0.25; }"
             " );"
             "connections = [ \"n.OUT -> eng.N\", \"f.OUT -> eng.FUEL\", \"e.OUT -> eng.EGR\","
             " \"t.OUT -> eng.TVA\", \"g.OUT -> eng.TVA_LAG\" ];"
             "tasks = ( { name = \"a\"; period = 0.05; blocks = [\"n\", \"f\", \"e\", \"t\", \"g\","
             " \"eng\"]; } );",
             lag);
    fdi_engine *e = load_ok(cfg);
    /* the command steps at t = 1 s; the plant applies it from the end of that scan */
    for (int k = 0; k <= 20; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
    for (int k = 1; k <= 20; k++) {
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      double want = 50.0 + 50.0 * exp(-0.05 * k / (0.25 * lag));
      assert_near(value_of(e, "eng.TVA_POS"), want, 1e-4);
    }
    fdi_engine_free(e);
  }
}

static void test_fault_ramp_rel_closed_form(void **state) {
  (void)state;
  fdi_engine *e =
      load_ok("blocks = ( { name = \"c\"; type = \"constant\"; value = 80.0; },"
              " { name = \"f\"; type = \"fault.ramp_rel\"; rate = -5.0; t_start = 10.0; } );"
              "connections = [ \"c.OUT -> f.IN\" ];"
              "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"c\", \"f\"]; } );");
  for (int k = 0; k <= 3610; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double t = k, want = t < 10.0 ? 80.0 : 80.0 * (1.0 - 0.05 * (t - 10.0) / 3600.0);
    assert_near(value_of(e, "f.OUT"), want, 1e-12);
  }
  assert_near(value_of(e, "f.OUT"), 76.0, 1e-9); /* 5 % down after one hour */
  fdi_engine_free(e);
}

static void test_profile_holds_ramps_and_repeats_by_seed(void **state) {
  (void)state;
  const char *cfg = "blocks = ( { name = \"p\"; type = \"source.profile\"; columns = 2;"
                    " points = [1.0, 10.0, 3.0, 30.0, 5.0, 50.0]; hold = 10.0; ramp = 4.0; } );"
                    "tasks = ( { name = \"a\"; period = 0.5; blocks = [\"p\"]; } );";
  fdi_engine *e = load_ok(cfg);
  double at[64][2];
  for (int k = 0; k < 64; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    at[k][0] = value_of(e, "p.OUT[0]"), at[k][1] = value_of(e, "p.OUT[1]");
  }
  assert_near(at[0][0], 1.0, 1e-12);   /* t = 0: first point */
  assert_near(at[20][1], 10.0, 1e-12); /* t = 10: end of the hold */
  assert_near(at[24][0], 2.0, 1e-12);  /* t = 12: half way to the second point */
  assert_near(at[28][1], 30.0, 1e-12); /* t = 14: arrived */
  assert_near(at[56][0], 5.0, 1e-12);  /* t = 28: third point */
  fdi_engine_free(e);
  /* random order: never the same point twice in a row; the same seed, the same cycle */
  const char *rnd = "blocks = ( { name = \"p\"; type = \"source.profile\"; columns = 1;"
                    " points = [0.0, 1.0, 2.0, 3.0]; hold = 1.0; ramp = 0.0; order = \"random\";"
                    " dither = 0.0; } );"
                    "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"p\"]; } );";
  double seq[2][200];
  for (int run = 0; run < 2; run++) {
    e = load_ok(rnd);
    for (int k = 0; k < 200; k++) {
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      seq[run][k] = value_of(e, "p.OUT");
      if (k) assert_true(seq[run][k] != seq[run][k - 1]);
    }
    fdi_engine_free(e);
  }
  assert_memory_equal(seq[0], seq[1], sizeof seq[0]);
}

/* Two Gaussian rules in one dimension, order 1, one input: the estimate against the formula. */
static void test_ts_two_rules_closed_form(void **state) {
  (void)state;
  fdi_engine *e =
      load_ok("blocks = ( { name = \"y\"; type = \"source.ramp\"; slope = 0.5; },"
              " { name = \"u\"; type = \"source.sine\"; amplitude = 2.0; frequency = 0.1; },"
              " { name = \"m\"; type = \"ts\"; inputs = 1; order = 1; rules = 2;"
              "   centers = [0.0, 0.0, 4.0, 1.0]; sigmas = [2.0, 1.0, 3.0, 2.0];"
              "   theta = [0.9, 0.2, 1.0, 0.5, -0.3, 2.0]; } );"
              "connections = [ \"y.OUT -> m.Y\", \"u.OUT -> m.U\" ];"
              "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"y\", \"u\", \"m\"]; } );");
  double yp = 0.0, up = 0.0;
  for (int k = 0; k < 30; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double yk = value_of(e, "y.OUT"), uk = value_of(e, "u.OUT");
    if (k == 0) yp = yk, up = uk; /* primed with the first sample */
    double l1 = -0.5 * (pow((yp - 0.0) / 2.0, 2) + pow((up - 0.0) / 1.0, 2));
    double l2 = -0.5 * (pow((yp - 4.0) / 3.0, 2) + pow((up - 1.0) / 2.0, 2));
    double w1 = exp(l1), w2 = exp(l2);
    double y1 = 0.9 * yp + 0.2 * up + 1.0, y2 = 0.5 * yp - 0.3 * up + 2.0;
    double want = (w1 * y1 + w2 * y2) / (w1 + w2);
    assert_near(value_of(e, "m.YHAT"), want, 1e-12);
    assert_near(value_of(e, "m.R"), yk - want, 1e-12);
    assert_near(value_of(e, "m.MU[0]") + value_of(e, "m.MU[1]"), 1.0, 1e-15);
    fdi_signal q = fdi_engine_read(e, ref_of(e, "m.YHAT"));
    assert_int_equal(q.q, k == 0 ? FDI_UNCERTAIN : FDI_GOOD);
    yp = yk, up = uk;
  }
  fdi_engine_free(e);
}

/* Simulation mode feeds its own estimate; a BAD input marks the outputs BAD and the model starts
 * again from the next good sample (UNCERTAIN for `order` scans). */
static void test_ts_simulation_and_bad_input(void **state) {
  (void)state;
  fdi_engine *e = load_ok(
      "blocks = ( { name = \"y\"; type = \"input\"; }, { name = \"u\"; type = \"input\"; },"
      " { name = \"m\"; type = \"ts\"; inputs = 1; order = 2; rules = 1; mode = \"simulation\";"
      "   centers = [0.0, 0.0, 0.0, 0.0]; sigmas = [1.0, 1.0, 1.0, 1.0];"
      "   theta = [0.5, 0.1, 1.0, 0.0, 0.0]; min_activation = 0.0; } );"
      "connections = [ \"y.OUT -> m.Y\", \"u.OUT -> m.U\" ];"
      "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"y\", \"u\", \"m\"]; } );");
  fdi_ref y = ref_of(e, "y.OUT"), u = ref_of(e, "u.OUT");
  /* yhat(k) = 0.5 yhat(k-1) + 0.1 yhat(k-2) + u(k-1), primed with y = 4, u = 1 */
  double h1 = 4.0, h2 = 4.0, u1 = 1.0;
  for (int k = 0; k < 10; k++) {
    assert_int_equal(fdi_engine_write(e, y, 100.0 + k, FDI_GOOD), FDI_OK);
    if (k == 0) assert_int_equal(fdi_engine_write(e, y, 4.0, FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_write(e, u, 1.0, FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double want = 0.5 * h1 + 0.1 * h2 + u1;
    assert_near(value_of(e, "m.YHAT"), want, 1e-12);
    h2 = h1, h1 = want;
  }
  assert_int_equal(fdi_engine_write(e, u, NAN, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "m.YHAT")).q, FDI_BAD);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "m.R")).q, FDI_BAD);
  assert_int_equal(fdi_engine_write(e, u, 2.0, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_write(e, y, 3.0, FDI_GOOD), FDI_OK);
  for (int k = 0; k < 3; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    fdi_signal s = fdi_engine_read(e, ref_of(e, "m.YHAT"));
    assert_int_equal(s.q, k < 2 ? FDI_UNCERTAIN : FDI_GOOD);
    if (k == 0) assert_near(s.v, 0.5 * 3.0 + 0.1 * 3.0 + 2.0, 1e-12); /* re-primed */
  }
  fdi_engine_free(e);
}

static void test_ts_rejects_wrong_shapes(void **state) {
  (void)state;
  const char *msg =
      load_fails("blocks = ( { name = \"c\"; type = \"constant\"; value = [1.0, 2.0]; },"
                 " { name = \"m\"; type = \"ts\"; inputs = 2; order = 3; rules = 2;"
                 "   centers = [0.0, 1.0]; theta = [0.0]; } );"
                 "connections = [ \"c.OUT[0] -> m.Y\", \"c.OUT -> m.U\" ]; base_tick = 1.0;");
  assert_non_null(strstr(msg, "centers"));
  assert_non_null(strstr(msg, "rules x p = 2 x 9 needs 18"));
}

/* fdi identify ts names rules whose prototypes coincide (the first shipped r1, from the TVA
 * open-loop data, had rules 4 and 7 on one point): at a given fuzziness 2 it warns of them and
 * counts the distinct regions; left to choose, it lowers the fuzziness until the prototypes are
 * distinct (1.8 here) and reports the closest pair. */
static void test_identify_names_coinciding_prototypes(void **state) {
  (void)state;
  static char out[1 << 16];
  char cmd[2048];
  const char *dir = build_dir();
  snprintf(cmd, sizeof cmd,
           "%s/fdi sim --seed 11 -n 64500 configs/diesel/open_loop/diesel_record.cfg > "
           "%s/coincide.csv && "
           "%s/fdi identify ts --output y.OUT --inputs u1.OUT,u2.OUT,u3.OUT,u5.OUT --order 3 "
           "--rules 7 --skip 20 --ridge 0.001 --fuzziness 2 -o /dev/null %s/coincide.csv 2>&1",
           dir, dir, dir, dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  const char *w = strstr(out, "rules 4 and 7 coincide: their prototypes are ");
  assert_non_null(w);
  double dist = atof(w + strlen("rules 4 and 7 coincide: their prototypes are "));
  assert_true(dist < 0.25);
  assert_non_null(strstr(out, "rules 2 and 3 coincide"));
  assert_non_null(strstr(out, "7 rules cover 5 distinct regions"));
  snprintf(cmd, sizeof cmd,
           "%s/fdi identify ts --output y.OUT --inputs u1.OUT,u2.OUT,u3.OUT,u5.OUT --order 3 "
           "--rules 7 --skip 20 --ridge 0.001 -o /dev/null %s/coincide.csv 2>&1",
           dir, dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, "fuzziness 2: 7 rules cover 5 distinct regions; trying 1.8"));
  assert_non_null(strstr(out, "fdi identify: fuzziness 1.8\n"));
  assert_null(strstr(out, "coincide"));
  const char *c = strstr(out, "prototypes: the closest, rules ");
  assert_non_null(c);
  const char *apart = strstr(c + strlen("prototypes: the closest, rules "), ", ");
  assert_non_null(apart);
  assert_true(atof(apart + 2) >= 0.25);
}

/* fdi identify ts on a first-order lag sampled with zero-order hold: one rule, order 1, no
 * noise, recovers a = exp(-Ts/T) and b = K (1 - a) of the exact discretisation. */
static void test_identify_recovers_a_known_model(void **state) {
  (void)state;
  char cmd[1024], out[8192];
  const char *dir = build_dir();
  snprintf(cmd, sizeof cmd,
           "%s/fdi sim tests/data/identify_lag.cfg > %s/identify_lag.csv && "
           "%s/fdi identify ts -y lag.OUT -u u.OUT -n 1 -K 1 -o %s/identify_lag.ts "
           "%s/identify_lag.csv 2>&1",
           dir, dir, dir, dir, dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  snprintf(cmd, sizeof cmd, "%s/identify_lag.ts", dir);
  char *text = read_text(cmd);
  const char *th = strstr(text, "theta = [");
  assert_non_null(th);
  double a, b, c;
  assert_int_equal(sscanf(th, "theta = [ %lf, %lf, %lf", &a, &b, &c), 3);
  double want_a = exp(-0.1 / 2.0);
  assert_near(a, want_a, 1e-9);
  assert_near(b, 1.5 * (1.0 - want_a), 1e-9);
  assert_near(c, 0.0, 1e-9);
  free(text);
  /* too little data for 7 rules of order 3: named */
  snprintf(cmd, sizeof cmd,
           "head -30 %s/identify_lag.csv > %s/identify_short.csv && %s/fdi identify ts -y lag.OUT "
           "-u u.OUT -n 3 -K 7 %s/identify_short.csv 2>&1",
           dir, dir, dir, dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "need at least"));
  /* a constant validation output has no PPCRE: named */
  snprintf(cmd, sizeof cmd,
           "awk -F, 'NR == 1 { print; next } { print $1 \",\" $2 \",1.0\" }' %s/identify_lag.csv > "
           "%s/identify_const.csv && %s/fdi identify ts -y lag.OUT -u u.OUT -n 1 -K 1 --validate "
           "%s/identify_const.csv -o /dev/null %s/identify_lag.csv 2>&1",
           dir, dir, dir, dir, dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "lag.OUT is constant"));
  /* a missing column is named */
  snprintf(cmd, sizeof cmd, "%s/fdi identify ts -y nope.OUT -u u.OUT %s/identify_lag.csv 2>&1", dir,
           dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "no column 'nope.OUT'"));
}

/* Two regimes scheduled by the input, y(k) = a y(k-1) + b u(k-1) + c: the clustering must find
 * both (not one prototype at the grand mean) and the rules' consequents must be the regimes'. */
static void test_identify_finds_two_regimes(void **state) {
  (void)state;
  char path[512], cmd[2048], out[8192];
  snprintf(path, sizeof path, "%s/two_regimes.csv", build_dir());
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "t,u,y\n");
  double y = 0.0, u = -1.5;
  uint64_t r = 12345;
  for (int k = 0; k < 4000; k++) {
    if (k % 80 == 0) u = (k / 80) % 2 ? 1.5 : -1.5; /* regime switch every 80 samples */
    r = r * 6364136223846793005u + 1442695040888963407u;
    double un = u + 0.5 * ((double)(r >> 11) / 9007199254740992.0 - 0.5);
    fprintf(f, "%d,%.17g,%.17g\n", k, un, y);
    y = un < 0.0 ? 0.8 * y + 0.5 * un + 1.0 : 0.3 * y + 2.0 * un - 1.0;
  }
  fclose(f);
  snprintf(cmd, sizeof cmd, "%s/fdi identify ts -y y -u u -n 1 -K 2 -o %s.ts %s 2>&1", build_dir(),
           path, path);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  snprintf(cmd, sizeof cmd, "%s.ts", path);
  char *text = read_text(cmd);
  const char *th = strstr(text, "theta = [");
  assert_non_null(th);
  double t[6];
  assert_int_equal(sscanf(th, "theta = [ %lf, %lf, %lf, %lf, %lf, %lf", &t[0], &t[1], &t[2], &t[3],
                          &t[4], &t[5]),
                   6);
  /* which rule is which: the one with the larger y coefficient is regime A */
  const double *A = t[0] > t[3] ? t : t + 3, *B = t[0] > t[3] ? t + 3 : t;
  assert_near(A[0], 0.8, 0.05);
  assert_near(A[1], 0.5, 0.1);
  assert_near(B[0], 0.3, 0.05);
  assert_near(B[1], 2.0, 0.1);
  free(text);
}

/* Uniform on (0, 1) from an LCG, and a Gaussian by Box-Muller: test data with known noise. */
static double lcg_uniform(uint64_t *r) {
  *r = *r * 6364136223846793005u + 1442695040888963407u;
  return ((double)(*r >> 11) + 0.5) / 9007199254740992.0;
}
static double lcg_gauss(uint64_t *r) {
  double a = lcg_uniform(r), b = lcg_uniform(r);
  return sqrt(-2.0 * log(a)) * cos(6.283185307179586 * b);
}

/* Errors in variables where the Frisch scheme's assumptions hold: a first-order system, white noise
 * of 10 % of each signal's standard deviation on both input and output. It finds both noise levels
 * and removes the bias that noise in the regressor puts into least squares. */
static void test_identify_frisch_recovers_noise_and_removes_bias(void **state) {
  (void)state;
  enum { N = 20000 };
  static double u[N], ys[N];
  uint64_t r = 99;
#define GAUSS() lcg_gauss(&r)
  double level = 0.0, s2y = 0.0, s2u = 0.0;
  for (int k = 0; k < N; k++) {
    if (k % 20 == 0) level = GAUSS();
    u[k] = level;
    ys[k] = k ? 0.8 * ys[k - 1] + 0.5 * u[k - 1] : 0.0;
    s2y += ys[k] * ys[k], s2u += u[k] * u[k];
  }
  double sdy = sqrt(s2y / N), sdu = sqrt(s2u / N);
  char path[512], cmd[2048], out[8192];
  snprintf(path, sizeof path, "%s/frisch.csv", build_dir());
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "t,u,y\n");
  for (int k = 0; k < N; k++)
    fprintf(f, "%d,%.17g,%.17g\n", k, u[k] + 0.1 * sdu * GAUSS(), ys[k] + 0.1 * sdy * GAUSS());
  fclose(f);
#undef GAUSS
  /* plain least squares, the Frisch scheme, instrumental variables, output error */
  const char *const method[] = {"", "--frisch", "--refine 3", "--output-error 20"};
  double theta[4][3];
  for (int frisch = 0; frisch < 4; frisch++) {
    snprintf(cmd, sizeof cmd, "%s/fdi identify ts -y y -u u -n 1 -K 1 %s -o %s.ts %s 2>&1",
             build_dir(), method[frisch], path, path);
    assert_int_equal(run_command(cmd, out, sizeof out), 0);
    if (frisch == 1) {
      const char *at = strstr(out, "noise of the output ");
      assert_non_null(at);
      double ny, nu;
      assert_int_equal(sscanf(at,
                              "noise of the output %lf %% of its standard deviation, of the "
                              "inputs %lf",
                              &ny, &nu),
                       2);
      assert_near(ny, 10.0, 1.0);
      assert_near(nu, 10.0, 1.5);
    }
    snprintf(cmd, sizeof cmd, "%s.ts", path);
    char *text = read_text(cmd);
    const char *th = strstr(text, "theta = [");
    assert_non_null(th);
    assert_int_equal(sscanf(th, "theta = [ %lf, %lf, %lf", &theta[frisch][0], &theta[frisch][1],
                            &theta[frisch][2]),
                     3);
    free(text);
  }
  /* least squares is biased by the noise in y(k-1) and u(k-1); the other three are not */
  assert_true(fabs(theta[0][0] - 0.8) > 0.015);
  assert_near(theta[1][0], 0.8, 0.005);
  assert_near(theta[1][1], 0.5, 0.01);
  assert_near(theta[2][0], 0.8, 0.01);
  assert_near(theta[2][1], 0.5, 0.025);
  assert_near(theta[3][0], 0.8, 0.005);
  assert_near(theta[3][1], 0.5, 0.01);
}

/* The tool and the block compute the same model: the simulation PPCRE `fdi identify ts` reports
 * equals the one of the `ts` block (mode simulation) run on the same data in a diagram. */
static void identify_and_block_agree(const char *membership) {
  const char *dir = build_dir();
  char cmd[4096], out[8192], path[512];
  snprintf(cmd, sizeof cmd,
           "%s/fdi sim tests/data/identify_check.cfg > %s/check.csv && %s/fdi identify ts -y y.OUT "
           "-u u.OUT -n 2 -K 3 --membership %s -o %s/check.ts %s/check.csv 2>&1",
           dir, dir, dir, membership, dir, dir);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  const char *at = strstr(out, "PPCRE estimation one step");
  assert_non_null(at);
  double one, sim;
  assert_int_equal(sscanf(at, "PPCRE estimation one step %lf %%, simulation %lf", &one, &sim), 2);
  /* the same data, the identified block in the diagram */
  snprintf(path, sizeof path, "%s/check_ts.cfg", dir);
  /* identify_check.cfg's blocks, the identified ts block after them (@include is relative to
   * the config's folder, where the fragment is) */
  const char *fragment = "check.ts";
  char *base = read_text("tests/data/identify_check.cfg");
  char *b = strstr(base, "  { name = \"y\"; type = \"fault.noise\"; sigma = 0.05; }");
  assert_non_null(b);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f,
          "%.*s  { name = \"y\"; type = \"fault.noise\"; sigma = 0.05; },\n"
          "  { name = \"m\"; type = \"ts\"; mode = \"simulation\"; min_activation = 0.0;\n"
          "@include \"%s\"\n  }\n);\n"
          "connections = [ \"u.OUT -> lag.IN\", \"lag.OUT -> y.IN\", \"y.OUT -> m.Y\","
          " \"u.OUT -> m.U\" ];\n"
          "tasks = ( { name = \"a\"; period = 0.1; blocks = [\"u\", \"lag\", \"y\", \"m\"]; } );\n",
          (int)(b - base), base, fragment);
  fclose(f);
  free(base);
  fdi_engine *e = load_file_ok(path, NULL);
  double se = 0.0, sy = 0.0, sum = 0.0;
  static double yv[3000], rv[3000];
  for (int k = 0; k < 3000; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    yv[k] = value_of(e, "y.OUT"), rv[k] = value_of(e, "m.R");
  }
  fdi_engine_free(e);
  /* the tool scores samples n .. N-1 after starting from the measured first n; the block primes
   * with the first sample: skip 50 samples of start-up on both sides of the comparison */
  for (int k = 50; k < 3000; k++) sum += yv[k];
  for (int k = 50; k < 3000; k++) {
    se += rv[k] * rv[k];
    sy += (yv[k] - sum / 2950.0) * (yv[k] - sum / 2950.0);
  }
  assert_true(sim > 0.05); /* noise makes it measurable */
  assert_near(100.0 * se / sy, sim, 0.02 * sim);
}

static void test_identify_and_block_agree(void **state) {
  (void)state;
  identify_and_block_agree("gaussian");
  identify_and_block_agree("inverse_distance"); /* GK norms on the clustered delays */
}

/* fdi fmea against the formula: S_x = ||x_f - x_h|| / ||x_h||, N_x = S_x / max S. */
static void test_fmea_closed_form(void **state) {
  (void)state;
  char h[512], c1[512], cmd[2048], out[8192];
  snprintf(h, sizeof h, "%s/fmea_h.csv", build_dir());
  snprintf(c1, sizeof c1, "%s/fmea_1.csv", build_dir());
  FILE *f = fopen(h, "w"), *g = fopen(c1, "w");
  assert_non_null(f);
  assert_non_null(g);
  fprintf(f, "t,a,b\n0,3,1\n1,4,1\n");
  fprintf(g, "t,a,b\n0,3,1\n1,4,1.5\n"); /* S_a = 0, S_b = 0.5 / sqrt(2) */
  fclose(f), fclose(g);
  snprintf(cmd, sizeof cmd, "%s/fdi fmea -s a,b --names c1 %s %s 2>&1", build_dir(), h, c1);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, "| a | 0 | 0 |"));
  assert_non_null(strstr(out, "| b | 1 | 1 |"));
  /* unpaired runs are refused, named */
  f = fopen(c1, "w");
  fprintf(f, "t,a,b\n0,3,1\n");
  fclose(f);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "pair runs of the same length"));
}

/* --frisch with a noise variance per signal: y(k) = 0.8 y(k-1) + 0.5 u1(k-1) - 0.3 u2(k-1), the
 * inputs held for 20 and 27 samples, white noise of 10 % on y, 5 % on u1 and 15 % on u2 (of each
 * signal's standard deviation); the scheme must find each within its tolerance, where the
 * common-noise search gives the two inputs one figure. */
static void test_identify_frisch_per_signal(void **state) {
  (void)state;
  enum { N = 40000 };
  static double u1[N], u2[N], ys[N];
  uint64_t r = 2024;
  double l1 = 0.0, l2 = 0.0, m[3] = {0}, s2[3] = {0};
  for (int k = 0; k < N; k++) {
    if (k % 20 == 0) l1 = lcg_gauss(&r);
    if (k % 27 == 0) l2 = lcg_gauss(&r);
    u1[k] = l1, u2[k] = l2;
    ys[k] = k ? 0.8 * ys[k - 1] + 0.5 * u1[k - 1] - 0.3 * u2[k - 1] : 0.0;
    m[0] += ys[k] / N, m[1] += u1[k] / N, m[2] += u2[k] / N;
  }
  for (int k = 0; k < N; k++)
    s2[0] += (ys[k] - m[0]) * (ys[k] - m[0]) / N, s2[1] += (u1[k] - m[1]) * (u1[k] - m[1]) / N,
        s2[2] += (u2[k] - m[2]) * (u2[k] - m[2]) / N;
  char path[512], cmd[2048];
  static char out[1 << 14];
  snprintf(path, sizeof path, "%s/frisch2.csv", build_dir());
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "t,u1,u2,y\n");
  for (int k = 0; k < N; k++)
    fprintf(f, "%d,%.17g,%.17g,%.17g\n", k, u1[k] + 0.05 * sqrt(s2[1]) * lcg_gauss(&r),
            u2[k] + 0.15 * sqrt(s2[2]) * lcg_gauss(&r), ys[k] + 0.10 * sqrt(s2[0]) * lcg_gauss(&r));
  fclose(f);
  snprintf(cmd, sizeof cmd, "%s/fdi identify ts -y y -u u1,u2 -n 1 -K 1 --frisch -o %s.ts %s 2>&1",
           build_dir(), path, path);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  const char *at = strstr(out, "standard deviation: output ");
  if (!at) fail_msg("%s", out);
  double ny, n1, n2;
  assert_int_equal(
      sscanf(at, "standard deviation: output %lf, input 1 %lf, input 2 %lf", &ny, &n1, &n2), 3);
  assert_near(ny, 10.0, 0.5); /* measured 9.95, 4.77, 14.78 */
  assert_near(n1, 5.0, 1.0);
  assert_near(n2, 15.0, 1.0);
  snprintf(cmd, sizeof cmd, "%s.ts", path);
  char *text = read_text(cmd);
  const char *th = strstr(text, "theta = [");
  assert_non_null(th);
  double a, b1, b2;
  assert_int_equal(sscanf(th, "theta = [ %lf, %lf, %lf", &a, &b1, &b2), 3);
  assert_near(a, 0.8, 0.005);
  assert_near(b1, 0.5, 0.01);
  assert_near(b2, -0.3, 0.01);
  free(text);
}

/* --rules auto and --order auto (seed 002 section 6.1) on three regimes scheduled by the input,
 * one of them second order: y(k) = 0.8 y(k-1) + 0.5 u + 1 (u < -0.75), 1.2 y(k-1) - 0.5 y(k-2) + u
 * (|u| <= 0.75), 0.3 y(k-1) + 2 u - 1 (u > 0.75). The Xie-Beni index must choose 3 clusters and
 * the validation simulation order 2; their tables printed. */
static void write_three_regimes(const char *path, uint64_t r) {
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "t,u,y\n");
  double y1 = 0.0, y2 = 0.0, u = 0.0;
  for (int k = 0; k < 6000; k++) {
    if (k % 80 == 0) u = 1.5 * (double)((int)(3.0 * lcg_uniform(&r)) - 1);
    double un = u + 0.3 * (lcg_uniform(&r) - 0.5);
    fprintf(f, "%d,%.17g,%.17g\n", k, un, y1 + 0.01 * lcg_gauss(&r));
    double y = un < -0.75  ? 0.8 * y1 + 0.5 * un + 1.0
               : un < 0.75 ? 1.2 * y1 - 0.5 * y2 + un
                           : 0.3 * y1 + 2.0 * un - 1.0;
    y2 = y1, y1 = y;
  }
  fclose(f);
}

static void test_identify_chooses_clusters_and_order(void **state) {
  (void)state;
  char est[512], val[512], cmd[2048];
  static char out[1 << 14];
  snprintf(est, sizeof est, "%s/three_regimes_est.csv", build_dir());
  snprintf(val, sizeof val, "%s/three_regimes_val.csv", build_dir());
  write_three_regimes(est, 7);
  write_three_regimes(val, 8);
  snprintf(cmd, sizeof cmd,
           "%s/fdi identify ts -y y -u u --order auto --clusters auto --validate %s -o /dev/null "
           "%s 2>&1",
           build_dir(), val, est);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  if (!strstr(out, "fdi identify: 3 clusters (the least Xie-Beni index)")) fail_msg("%s", out);
  if (!strstr(out, "fdi identify: order 2 (the lowest")) fail_msg("%s", out);
  assert_non_null(strstr(out, "partition coefficient   partition entropy   Xie-Beni"));
  /* at the chosen K the partition is crisp: PC near 1 */
  const char *row = strstr(out, "fdi identify:   3 ");
  assert_non_null(row);
  int k;
  double pc;
  assert_int_equal(sscanf(row, "fdi identify: %d %lf", &k, &pc), 2);
  assert_true(pc > 0.95);
  /* --order auto without validation data is refused, named */
  snprintf(cmd, sizeof cmd, "%s/fdi identify ts -y y -u u --order auto -o /dev/null %s 2>&1",
           build_dir(), est);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "give --validate FILE"));
  snprintf(cmd, sizeof cmd, "%s/fdi identify ts -y y -u u --rules many %s 2>&1", build_dir(), est);
  assert_int_equal(run_command(cmd, out, sizeof out), 2);
  assert_non_null(strstr(out, "--rules wants an integer from 1 to 32 or auto, not 'many'"));
}

/* scripts/detectability.py against closed forms: a drift of rate rho from 50 s in noise. The
 * best test for a known ramp within n samples needs d = z(1 - alpha) + z(1 - beta), d^2 = sum_k
 * e_k^2 / s^2 of the whitened signature: in white noise of sigma 1, e_k = rho Ts k; in the same
 * noise through a lag of 1 s (AR(1): a = exp(-Ts / T), innovations (1 - a) sigma), e_k = rho Ts
 * (k - a (k - 1)). The second noise is 4.4 times smaller in standard deviation, yet the bound is
 * about the first's: a test of the plain standard deviation would be 4.4 times too hopeful. */
static double detectability_rate(const char *cfg_text, const char *name, double horizon) {
  char cfg[512], cmd[2048];
  static char out[8192];
  snprintf(cfg, sizeof cfg, "%s/detect_%s.cfg", build_dir(), name);
  write_text(cfg, "%s", cfg_text);
  snprintf(cmd, sizeof cmd,
           "scripts/detectability.py --fdi %s/fdi --config %s --residuals r.OUT --onset 50 "
           "--case ramp:r.rate=0.003 --horizon %g --cycles 20 --order 5 --skip 0 2>&1",
           build_dir(), cfg, horizon);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  double T, rate;
  const char *row = strstr(out, "| ramp |");
  if (!row || sscanf(row, "| ramp | %lf | %lf |", &T, &rate) != 2) fail_msg("%s", out);
  return rate;
}

static void test_detectability_bound_closed_form(void **state) {
  (void)state;
  if (system("/usr/bin/python3 -c 'import numpy, scipy' 2> /dev/null") != 0) skip();
  const double z = 2.8781617 + 2.7477814; /* z(0.998) + z(0.997) */
  const double ts = 0.1, horizon = 60.0, a = exp(-ts / 1.0);
  const int n = 600;
  double white = 0.0, ar1 = 0.0;
  for (int k = 1; k < n; k++)
    white += (ts * k) * (ts * k), ar1 += (ts * (k - a * (k - 1))) * (ts * (k - a * (k - 1)));
  const char *tail = "connections = [ \"zero.OUT -> n.IN\", %s ];\n"
                     "tasks = ( { name = \"t\"; period = 0.1; blocks = [\"zero\", \"n\", %s"
                     "\"r\"]; } );\nsim = { duration = 150.0; };\n";
  char text[2048], fmt[1024];
  snprintf(fmt, sizeof fmt,
           "blocks = ( { name = \"zero\"; type = \"constant\"; value = 0.0; },\n"
           "  { name = \"n\"; type = \"fault.noise\"; sigma = 1.0; },\n%%s"
           "  { name = \"r\"; type = \"fault.drift\"; rate = 0.0; t_start = 50.0; } );\n%s",
           tail);
  snprintf(text, sizeof text, fmt, "", "\"n.OUT -> r.IN\"", "");
  assert_near(detectability_rate(text, "white", horizon), z / sqrt(white), 0.04 * z / sqrt(white));
  snprintf(text, sizeof text, fmt, "  { name = \"lag\"; type = \"lag\"; T = 1.0; },\n",
           "\"n.OUT -> lag.IN\", \"lag.OUT -> r.IN\"", "\"lag\", ");
  double want = z * (1.0 - a) / sqrt(ar1);
  assert_near(detectability_rate(text, "ar1", horizon), want, 0.04 * want);
}

/* signature with confirm: a pattern is named once it has held `confirm` seconds; meanwhile -3,
 * or the last fault named. */
static void test_signature_confirm(void **state) {
  (void)state;
  fdi_engine *e = load_ok("blocks = ( { name = \"s\"; type = \"input\"; width = 2; },"
                          " { name = \"i\"; type = \"signature\"; symptoms = 2; faults = 2;"
                          "   matrix = [1.0, 1.0, 0.0, 1.0]; confirm = 3.0; } );"
                          "connections = [ \"s.OUT -> i.S\" ];"
                          "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"s\", \"i\"]; } );");
  fdi_ref s0 = ref_of(e, "s.OUT[0]"), s1 = ref_of(e, "s.OUT[1]");
  /* pattern (1,0) = fault 1 for 2 s, then (1,1) = fault 2 for good */
  const int pat[][2] = {{0, 0}, {1, 0}, {1, 0}, {1, 1}, {1, 1}, {1, 1}, {1, 1}, {1, 0}, {1, 1}};
  const double want[] = {0, -3, -3, -3, -3, -3, 2, 2, 2};
  for (int k = 0; k < 9; k++) {
    assert_int_equal(fdi_engine_write(e, s0, pat[k][0], FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_write(e, s1, pat[k][1], FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_near(value_of(e, "i.FAULT"), want[k], 0.0);
  }
  fdi_engine_free(e);
}

/* threshold uncertain = "hold": an UNCERTAIN residual raises nothing and moves no counter. */
static void test_threshold_holds_uncertain(void **state) {
  (void)state;
  fdi_engine *e = load_ok("blocks = ( { name = \"r\"; type = \"input\"; },"
                          " { name = \"d\"; type = \"threshold\"; method = \"fixed\"; t = 1.0;"
                          "   n_on = 2; uncertain = \"hold\"; } );"
                          "connections = [ \"r.OUT -> d.R\" ];"
                          "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"r\", \"d\"]; } );");
  fdi_ref r = ref_of(e, "r.OUT");
  const uint8_t q[] = {FDI_UNCERTAIN, FDI_UNCERTAIN, FDI_UNCERTAIN,
                       FDI_GOOD,      FDI_UNCERTAIN, FDI_GOOD};
  const double want[] = {0, 0, 0, 0, 0, 1}; /* two GOOD samples beyond, an UNCERTAIN between */
  for (int k = 0; k < 6; k++) {
    assert_int_equal(fdi_engine_write(e, r, 5.0, (fdi_quality)q[k]), FDI_OK);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    fdi_signal sy = fdi_engine_read(e, ref_of(e, "d.SYMPTOM"));
    assert_near(sy.v, want[k], 0.0);
    assert_int_equal(sy.q, q[k]);
  }
  fdi_engine_free(e);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_diesel_mass_balance_at_rest),
      cmocka_unit_test(test_diesel_static_gain_signs),
      cmocka_unit_test(test_diesel_tva_time_constant),
      cmocka_unit_test(test_fault_ramp_rel_closed_form),
      cmocka_unit_test(test_profile_holds_ramps_and_repeats_by_seed),
      cmocka_unit_test(test_ts_two_rules_closed_form),
      cmocka_unit_test(test_ts_simulation_and_bad_input),
      cmocka_unit_test(test_ts_rejects_wrong_shapes),
      cmocka_unit_test(test_identify_recovers_a_known_model),
      cmocka_unit_test(test_identify_names_coinciding_prototypes),
      cmocka_unit_test(test_identify_finds_two_regimes),
      cmocka_unit_test(test_identify_frisch_recovers_noise_and_removes_bias),
      cmocka_unit_test(test_identify_and_block_agree),
      cmocka_unit_test(test_fmea_closed_form),
      cmocka_unit_test(test_identify_frisch_per_signal),
      cmocka_unit_test(test_identify_chooses_clusters_and_order),
      cmocka_unit_test(test_detectability_bound_closed_form),
      cmocka_unit_test(test_signature_confirm),
      cmocka_unit_test(test_threshold_holds_uncertain),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
