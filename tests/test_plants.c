/* test_plants.c - plant models under CVODE against closed forms, invariants and their error paths.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/plant.h"
#include "support.h"

/* DTS200 constants, as the model's defaults. */
static const double S = 0.0154, SN = 5e-5, G = 9.81;

static double torricelli(double az, double dh) { return az * SN * sqrt(2.0 * G * dh); }

/* Pump flows in ml/s that hold (h1, h2, h3) in m, from the algebraic balance. */
static void equilibrium_flows(double h1, double h2, double h3, double *q1, double *q2) {
  *q1 = 1e6 * torricelli(0.5, h1 - h2);
  *q2 = 1e6 * (torricelli(0.675, h3) - torricelli(0.5, h2 - h3));
}

static fdi_engine *tank_with_inputs(const char *q1_block, const char *q2_block,
                                    const char *tank_params) {
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.68;\n"
           "blocks = ( %s, %s,\n"
           "  { name = \"tank\"; type = \"plant.three_tank\"; %s } );\n"
           "connections = [ \"q1.OUT -> tank.Q1\", \"q2.OUT -> tank.Q2\" ];\n",
           q1_block, q2_block, tank_params);
  return load_ok(cfg);
}

static void test_three_tank_operating_point_is_an_equilibrium(void **state) {
  (void)state;
  double q1, q2;
  equilibrium_flows(0.4, 0.3, 0.2, &q1, &q2);
  assert_near(q1, 35.0, 0.1); /* the "about 35 and 32 ml/s" */
  assert_near(q2, 31.8, 0.1);
  char b1[128], b2[128];
  snprintf(b1, sizeof b1, "{ name = \"q1\"; type = \"constant\"; value = %.17g; }", q1);
  snprintf(b2, sizeof b2, "{ name = \"q2\"; type = \"constant\"; value = %.17g; }", q2);
  fdi_engine *e = tank_with_inputs(b1, b2, "");
  /* The block starts with the same inputs, found by Gauss-Newton on the model. */
  int bi = fdi_engine_find_block(e, "tank");
  const void *st = fdi_engine_block_state(e, bi);
  double u[2] = {30.0, 30.0};
  double res = fdi_plant_equilibrium(fdi_plant_model_of(st), fdi_plant_data_of(st),
                                     fdi_plant_state_of(st), u);
  assert_true(res < 1e-14);
  assert_near(u[0], q1, 1e-9);
  assert_near(u[1], q2, 1e-9);
  assert_int_equal(fdi_engine_run(e, 1000, 0.0), FDI_OK); /* 680 s */
  assert_near(value_of(e, "tank.H1"), 400.0, 1e-6);
  assert_near(value_of(e, "tank.H2"), 300.0, 1e-6);
  assert_near(value_of(e, "tank.H3"), 200.0, 1e-6);
  fdi_engine_free(e);
}

/* S (sum h - sum h0) = V_in - V_out - V_over, and V_in = sum of the applied flows * Ts. */
static void check_mass_balance(fdi_engine *e, double h0_sum, double v_in_expected) {
  double stored =
      S * 1e-3 * (value_of(e, "tank.H1") + value_of(e, "tank.H2") + value_of(e, "tank.H3"));
  double v_in = value_of(e, "tank.V_IN"), v_out = value_of(e, "tank.V_OUT");
  double v_over = value_of(e, "tank.V_OVER");
  double imbalance = (stored - S * h0_sum) - (v_in - v_out - v_over);
  assert_true(fabs(imbalance) < 1e-6 * v_in);
  if (v_in_expected >= 0.0) assert_near(v_in, v_in_expected, 1e-9 * v_in_expected);
}

static void test_three_tank_mass_balance_holds(void **state) {
  (void)state;
  /* Moving inputs, beyond the pump range too (saturated to [0, 100] ml/s). */
  fdi_engine *e = tank_with_inputs(
      "{ name = \"q1\"; type = \"source.sine\"; amplitude = 60.0; offset = 40.0; frequency = "
      "0.003; }",
      "{ name = \"q2\"; type = \"source.step\"; t0 = 100.0; initial = 10.0; final = 60.0; }", "");
  fdi_ref q1 = ref_of(e, "q1.OUT"), q2 = ref_of(e, "q2.OUT");
  double pumped = 0.0;
  for (int k = 0; k < 2000; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    /* The plant integrates the commands of this scan over the next 0.68 s. */
    double a = fmin(fmax(fdi_engine_read(e, q1).v, 0.0), 100.0);
    double b = fmin(fmax(fdi_engine_read(e, q2).v, 0.0), 100.0);
    if (k < 1999) pumped += 1e-6 * (a + b) * 0.68;
  }
  check_mass_balance(e, 0.9, pumped);
  fdi_engine_free(e);
}

static void test_levels_stay_within_the_tanks(void **state) {
  (void)state;
  /* Pump 1 at full capacity: T1 fills to h_max and overflows; the balance still holds. */
  fdi_engine *e = tank_with_inputs("{ name = \"q1\"; type = \"constant\"; value = 100.0; }",
                                   "{ name = \"q2\"; type = \"constant\"; value = 0.0; }", "");
  double h1max = 0.0;
  for (int k = 0; k < 3000; k++) {
    fdi_engine_tick(e);
    h1max = fmax(h1max, value_of(e, "tank.H1"));
  }
  assert_true(h1max <= 620.0 + 1e-6);
  assert_near(value_of(e, "tank.H1"), 620.0, 1e-3);
  assert_true(value_of(e, "tank.V_OVER") > 1e-3);
  check_mass_balance(e, 0.9, -1.0);
  fdi_engine_free(e);
  /* Pumps off: the tanks drain towards empty, never below. */
  e = tank_with_inputs("{ name = \"q1\"; type = \"constant\"; value = -5.0; }",
                       "{ name = \"q2\"; type = \"constant\"; value = 0.0; }", "");
  for (int k = 0; k < 5000; k++) {
    fdi_engine_tick(e);
    assert_true(value_of(e, "tank.H1") >= 0.0 && value_of(e, "tank.H3") >= 0.0);
  }
  assert_true(value_of(e, "tank.H1") < 10.0);
  assert_near(value_of(e, "tank.V_IN"), 0.0, 0.0); /* a negative command pumps nothing */
  fdi_engine_free(e);
}

static void test_linearisation_matches_the_analytic_jacobian(void **state) {
  (void)state;
  fdi_engine *e = tank_with_inputs("{ name = \"q1\"; type = \"constant\"; value = 35.0; }",
                                   "{ name = \"q2\"; type = \"constant\"; value = 31.8; }", "");
  const void *st = fdi_engine_block_state(e, fdi_engine_find_block(e, "tank"));
  const fdi_plant_model *m = fdi_plant_model_of(st);
  const void *data = fdi_plant_data_of(st);
  const double *x = fdi_plant_state_of(st);
  double u[2] = {35.0, 31.8}, A[9], B[6], C[21], D[14], J[36];
  double An[9], Bn[6], Cn[21], Dn[14];
  int how[4];
  assert_int_equal(fdi_plant_linearize_how(m, data, x, u, A, B, C, D, how), FDI_OK);
  for (int i = 0; i < 4; i++) assert_int_equal(how[i], 1); /* all from the model's Jacobians */
  assert_int_equal(fdi_plant_linearize_numeric(m, data, x, u, An, Bn, Cn, Dn), FDI_OK);
  assert_int_equal(m->jac(0.0, x, u, J, data), 0);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      assert_near(A[i * 3 + j], J[i * 6 + j], 0.0); /* the model's own */
      assert_near(An[i * 3 + j], J[i * 6 + j], 1e-7 * fabs(J[i * 6 + j]) + 1e-15);
    }
  /* the analytic B, C, D against central differences: the model's Jacobians are right */
  for (int i = 0; i < 6; i++) assert_near(B[i], Bn[i], 1e-9 * fabs(B[i]) + 1e-15);
  for (int i = 0; i < 21; i++) assert_near(C[i], Cn[i], 1e-7 * fabs(C[i]) + 1e-12);
  for (int i = 0; i < 14; i++) assert_near(D[i], Dn[i], 1e-12);
  /* Closed form: d(dh1/dt)/dh1 = -az12 Sn sqrt(2g) / (2 S sqrt(h1 - h2)). */
  assert_near(A[0], -0.5 * SN * sqrt(2.0 * G) / (2.0 * S * sqrt(0.1)), 1e-9);
  /* B: 1 ml/s raises dh/dt by 1e-6 / S; C: levels in mm. */
  assert_near(B[0], 1e-6 / S, 1e-12);
  assert_near(B[5], 1e-6 / S, 1e-12);
  assert_near(B[1] + B[2] + B[3] + B[4], 0.0, 1e-15);
  assert_near(C[0], 1000.0, 0.0);   /* exactly: levels in mm (differences gave 999.99999999767) */
  assert_near(Cn[0], 1000.0, 1e-6); /* differences: right to about 1e-12 relative */
  fdi_engine_free(e);
}

static void test_first_order_step_equals_the_exponential(void **state) {
  (void)state;
  /* K = 2, T = 3 s, from rest at y0 = offset = 1; step of 0.5 at t = 1 s; Ts = 0.1 s. Also
   * with a dead time of 0.25 s, which is not a multiple of Ts: the interval is split. */
  for (int delayed = 0; delayed < 2; delayed++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.1;\n"
             "blocks = ( { name = \"u\"; type = \"source.step\"; t0 = 1.0; final = 0.5; },\n"
             "  { name = \"p\"; type = \"plant.first_order\"; K = 2.0; T = 3.0; offset = 1.0; y0 = "
             "1.0;\n"
             "    rtol = 1e-10; atol = 1e-12; dead_time = %g; } );\n"
             "connections = [ \"u.OUT -> p.U\" ];\n",
             delayed ? 0.25 : 0.0);
    fdi_engine *e = load_ok(cfg);
    double theta = delayed ? 0.25 : 0.0, worst = 0.0;
    for (int k = 0; k < 150; k++) {
      double t = fdi_engine_time(e);
      fdi_engine_tick(e);
      double tau = t - 1.0 - theta;
      double expect = 1.0 + (tau > 0.0 ? 2.0 * 0.5 * (1.0 - exp(-tau / 3.0)) : 0.0);
      worst = fmax(worst, fabs(value_of(e, "p.Y") - expect));
    }
    assert_true(worst < 1e-8);
    fdi_engine_free(e);
  }
}

static void test_reactor_follows_the_second_order_transfer(void **state) {
  (void)state;
  /* K/((T1 s + 1)(T2 s + 1)): step of +10 % on the valve at t = 0 from the operating point. */
  fdi_engine *e = load_ok(
      "base_tick = 5.0;\n"
      "blocks = ( { name = \"v\"; type = \"constant\"; value = 50.0; },\n"
      "  { name = \"f\"; type = \"constant\"; value = 2.0; },\n"
      "  { name = \"r\"; type = \"plant.jacket_reactor\"; K = -0.5; T1 = 120.0; T2 = 900.0;\n"
      "    v0 = 40.0; T_op = 80.0; rtol = 1e-10; atol = 1e-10; } );\n"
      "connections = [ \"v.OUT -> r.VALVE\", \"f.OUT -> r.FOULING\" ];\n");
  const double K = -0.5, T1 = 120.0, T2 = 900.0, du = 10.0;
  double worst = 0.0;
  for (int k = 0; k < 1000; k++) {
    double t = fdi_engine_time(e);
    fdi_engine_tick(e);
    double step = 1.0 - (T1 * exp(-t / T1) - T2 * exp(-t / T2)) / (T1 - T2);
    worst = fmax(worst, fabs(value_of(e, "r.T_REACTOR") - (80.0 + K * du * step)));
  }
  assert_true(worst < 1e-7);
  /* The fouled sensor lags: tau = 10 + 30 * 2 s, and it reads behind the true temperature. */
  assert_near(value_of(e, "r.TAU"), 70.0, 0.0);
  /* the head-space pressure: the 1 bar blanket plus water's vapour pressure at T_REACTOR
   * (Antoine in bar), and at the operating point the steam tables' 0.4739 bar at 80 degC */
  double T = value_of(e, "r.T_REACTOR");
  assert_near(value_of(e, "r.PRESSURE"), 1.0 + pow(10.0, 5.19621 - 1730.63 / (233.426 + T)), 1e-12);
  fdi_engine_free(e);
  e = load_ok("base_tick = 1.0;\n"
              "blocks = ( { name = \"v\"; type = \"constant\"; value = 40.0; },\n"
              "  { name = \"r\"; type = \"plant.jacket_reactor\"; p_inert = 0.0; } );\n"
              "connections = [ \"v.OUT -> r.VALVE\" ];\n");
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "r.PRESSURE"), 0.4739, 0.002);
  fdi_engine_free(e);
}

static void test_vehicle_matches_the_linear_bicycle_model_below_the_limit(void **state) {
  (void)state;
  /* 0.5 deg at the steering wheel: the tyres stay linear, and the steady yaw rate is
   * r = v delta / (L + K v^2), K = m / L (lr / c_f - lf / c_r) the understeer gradient. */
  fdi_engine *e = load_ok("base_tick = 0.01;\n"
                          "blocks = ( { name = \"sw\"; type = \"constant\"; value = 0.5; },\n"
                          "  { name = \"car\"; type = \"plant.vehicle_lateral\"; } );\n"
                          "connections = [ \"sw.OUT -> car.STEER\" ];\n");
  assert_int_equal(fdi_engine_run(e, 1000, 0.0), FDI_OK); /* 10 s */
  const double m = 1500.0, L = 2.6, lf = 1.2, lr = 1.4, cf = 80000.0, cr = 90000.0, v = 20.0;
  double K = m / L * (lr / cf - lf / cr), delta = 0.5 * 0.017453292519943295 / 16.0;
  double r = v * delta / (L + K * v * v);
  assert_near(value_of(e, "car.YAW_RATE"), r / 0.017453292519943295,
              1e-4 * r / 0.017453292519943295);
  assert_near(value_of(e, "car.AY"), v * r, 1e-4 * v * r);
  fdi_engine_free(e);
}

/* Steering lag and tyre relaxation below the limit: the road-wheel angle is the first-order
 * step response delta (1 - exp(-t / T_s)); yaw rate and lateral acceleration follow the linear
 * five-state model (beta, r, delta, alpha_f', alpha_r'; forces c alpha'), integrated here by
 * RK4 with a step 100 times finer than the ticks; at rest the lags leave the steady state of the
 * bicycle model unchanged. */
static void test_vehicle_steering_lag_and_tyre_relaxation(void **state) {
  (void)state;
  fdi_engine *e = load_ok("base_tick = 0.01;\n"
                          "blocks = ( { name = \"sw\"; type = \"constant\"; value = 0.5; },\n"
                          "  { name = \"car\"; type = \"plant.vehicle_lateral\"; steer_lag = 0.12;"
                          " relaxation = 0.5; } );\n"
                          "connections = [ \"sw.OUT -> car.STEER\" ];\n");
  const double m = 1500.0, Iz = 2500.0, L = 2.6, lf = 1.2, lr = 1.4, cf = 80000.0, cr = 90000.0,
               v = 20.0, Ts = 0.12, sigma = 0.5, DEGR = 0.017453292519943295;
  const double dcmd = 0.5 * DEGR / 16.0, K = m / L * (lr / cf - lf / cr);
  const double r_ss = v * dcmd / (L + K * v * v); /* the bicycle model's steady yaw rate */
  double x[5] = {0};                              /* beta, r, delta, alpha_f', alpha_r' */
  double worst_r = 0.0, worst_ay = 0.0, worst_delta = 0.0;
  for (int k = 0; k <= 1000; k++) { /* a tick gives the outputs at its start, 0.01 k */
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double t = 0.01 * k, ay = (cf * x[3] * cos(x[2]) + cr * x[4]) / m;
    worst_delta =
        fmax(worst_delta, fabs(value_of(e, "car.DELTA") * DEGR - dcmd * (1.0 - exp(-t / Ts))));
    worst_r = fmax(worst_r, fabs(value_of(e, "car.YAW_RATE") * DEGR - x[1]));
    worst_ay = fmax(worst_ay, fabs(value_of(e, "car.AY") - ay));
    if (k == 10) assert_true(value_of(e, "car.YAW_RATE") * DEGR < 0.2 * r_ss);
    for (int sub = 0; sub < 100; sub++) {
      double h = 1e-4, kx[4][5], xs[5];
      for (int st = 0; st < 4; st++) {
        for (int i = 0; i < 5; i++)
          xs[i] = x[i] + (st == 0 ? 0.0 : st == 3 ? h : 0.5 * h) * (st ? kx[st - 1][i] : 0.0);
        double ff = cf * xs[3], fr = cr * xs[4];
        kx[st][0] = (ff * cos(xs[2]) + fr) / (m * v) - xs[1];
        kx[st][1] = (lf * ff * cos(xs[2]) - lr * fr) / Iz;
        kx[st][2] = (dcmd - xs[2]) / Ts;
        kx[st][3] = (xs[2] - xs[0] - lf * xs[1] / v - xs[3]) * v / sigma;
        kx[st][4] = (-xs[0] + lr * xs[1] / v - xs[4]) * v / sigma;
      }
      for (int i = 0; i < 5; i++)
        x[i] += h / 6.0 * (kx[0][i] + 2.0 * kx[1][i] + 2.0 * kx[2][i] + kx[3][i]);
    }
  }
  assert_true(worst_delta < 1e-4 * dcmd);
  assert_true(worst_r < 2e-4 * r_ss);
  assert_true(worst_ay < 2e-4 * v * r_ss);
  assert_near(value_of(e, "car.YAW_RATE") * DEGR, r_ss, 1e-4 * r_ss);
  fdi_engine_free(e);
}

static void test_vehicle_oversteers_when_the_rear_saturates(void **state) {
  (void)state;
  /* 40 deg at the wheel at 20 m/s: held with equal grip, a spin when the rear grip is 0.6. */
  for (int wet_rear = 0; wet_rear < 2; wet_rear++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.01;\n"
             "blocks = ( { name = \"sw\"; type = \"source.step\"; t0 = 0.5; final = 40.0; },\n"
             "  { name = \"car\"; type = \"plant.vehicle_lateral\"; mu_r = %g; } );\n"
             "connections = [ \"sw.OUT -> car.STEER\" ];\n",
             wet_rear ? 0.6 : 1.0);
    fdi_engine *e = load_ok(cfg);
    double worst_beta = 0.0;
    for (int k = 0; k < 300; k++) {
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      worst_beta = fmax(worst_beta, fabs(value_of(e, "car.BETA")));
    }
    if (wet_rear)
      assert_true(worst_beta > 20.0 && value_of(e, "car.YAW_RATE") > 60.0);
    else
      assert_true(worst_beta < 3.0 && value_of(e, "car.YAW_RATE") < 20.0);
    fdi_engine_free(e);
  }
}

static void test_lost_command_holds_the_actuator(void **state) {
  (void)state;
  fdi_engine *e = load_ok("base_tick = 0.1;\n"
                          "blocks = ( { name = \"x\"; type = \"input\"; },\n"
                          "  { name = \"p\"; type = \"plant.first_order\"; T = 1.0; } );\n"
                          "connections = [ \"x.OUT -> p.U\" ];\n");
  fdi_ref x = ref_of(e, "x.OUT"), y = ref_of(e, "p.Y");
  for (int k = 0; k < 10; k++) fdi_engine_write(e, x, 1.0, FDI_GOOD), fdi_engine_tick(e);
  fdi_engine_write(e, x, NAN, FDI_GOOD); /* the command is lost */
  for (int k = 0; k < 10; k++) fdi_engine_tick(e);
  /* Held at 1: 20 samples of a unit step through a 1 s lag. */
  fdi_engine_write(e, x, 1.0, FDI_GOOD);
  fdi_engine_tick(e);
  assert_near(fdi_engine_read(e, y).v, 1.0 - exp(-2.0), 1e-6);
  assert_int_equal(fdi_engine_read(e, y).q, FDI_UNCERTAIN); /* the last interval held */
  fdi_engine_tick(e);
  assert_int_equal(fdi_engine_read(e, y).q, FDI_GOOD);
  fdi_engine_free(e);
}

static void test_bad_plant_parameters_are_refused(void **state) {
  (void)state;
  static const struct {
    const char *params, *expect;
  } cases[] = {
      {"section = -0.0154;", "parameter 'section' = -0.0154 is out of range: must be > 0"},
      {"pipe_section = 0.02;", "parameter 'pipe_section': pipe_section (0.02 m2) must be smaller"},
      {"h0 = [400.0, 300.0, 700.0];", "parameter 'h0': h0[2] = 700 mm is above h_max = 0.62 m"},
      {"method = \"rk4\";", "method' = \"rk4\" is not one of: bdf, adams"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.68;\n"
             "blocks = ( { name = \"q\"; type = \"constant\"; value = 1.0; },\n"
             "  { name = \"tank\"; type = \"plant.three_tank\";\n    %s } );\n"
             "connections = [ \"q.OUT -> tank.Q1\", \"q.OUT -> tank.Q2\" ];\n",
             cases[i].params);
    const char *msg = load_fails(cfg);
    if (strncmp(msg, "test.cfg:4: ", 12) || !strstr(msg, cases[i].expect))
      fail_msg("unexpected message: %s", msg);
  }
  const char *msg = load_fails("base_tick = 0.1;\n"
                               "blocks = ( { name = \"u\"; type = \"constant\"; value = 1.0; },\n"
                               "  { name = \"p\"; type = \"plant.first_order\"; T = 0.0; } );\n"
                               "connections = [ \"u.OUT -> p.U\" ];\n");
  assert_non_null(strstr(
      msg,
      "test.cfg:3: block 'p' (plant.first_order): parameter 'T' = 0 is out of range: must be > 0"));
}

static void test_solver_failure_stops_the_run_with_time_and_state(void **state) {
  (void)state;
  char cfg[1024];
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.1;\nplugins = [ \"%s/tests/plugins/failing_plant.so\" ];\n"
           "blocks = ( { name = \"u\"; type = \"constant\"; value = 0.0; },\n"
           "  { name = \"p\"; type = \"test.failing_plant\"; t_fail = 0.45; } );\n"
           "connections = [ \"u.OUT -> p.U\" ];\n",
           build_dir());
  fdi_engine *e = load_ok(cfg);
  assert_int_equal(fdi_engine_run(e, 100, 0.0), FDI_ERR_RUNTIME);
  const char *msg = fdi_engine_error(e);
  if (!strstr(msg, "t = 0.4 s: block 'p' (test.failing_plant): CVODE stopped at t = 0.4") ||
      !strstr(msg, "the right-hand side failed") || !strstr(msg, "state x = "))
    fail_msg("unexpected message: %s", msg);
  /* The reported state is the solution at the reported time: x = exp(-t). */
  double t_fail = 0.0, x_fail = 0.0;
  assert_int_equal(
      sscanf(strstr(msg, "CVODE stopped at t = "), "CVODE stopped at t = %lf", &t_fail), 1);
  assert_int_equal(sscanf(strstr(msg, "state x = "), "state x = %lf", &x_fail), 1);
  assert_true(t_fail >= 0.4 && t_fail <= 0.45 + 1e-9);
  assert_near(x_fail, exp(-t_fail), 1e-5);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "p.Y")).q, FDI_BAD);
  /* Reset brings the plant back: it runs again until the same failure. */
  fdi_engine_reset(e);
  assert_int_equal(fdi_engine_run(e, 4, 0.0), FDI_OK);
  assert_near(value_of(e, "p.Y"), exp(-0.3), 1e-6);
  fdi_engine_free(e);

  /* The program exits with status 1 and says why. */
  char path[512], cmd[1024], out[4096];
  snprintf(path, sizeof path, "%s/tests/failing.cfg", build_dir());
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "base_tick = 0.1;\nplugins = [ \"plugins/failing_plant.so\" ];\n"
             "blocks = ( { name = \"u\"; type = \"constant\"; value = 0.0; },\n"
             "  { name = \"p\"; type = \"test.failing_plant\"; t_fail = 0.45; } );\n"
             "connections = [ \"u.OUT -> p.U\" ];\n");
  fclose(f);
  snprintf(cmd, sizeof cmd, "%s/fdi sim -n 100 %s p.Y 2>&1", build_dir(), path);
  assert_int_equal(run_command(cmd, out, sizeof out), 1);
  assert_non_null(strstr(out, "fdi sim: t = 0.4 s: block 'p' (test.failing_plant): CVODE stopped"));

  /* fdi mc: its check before the workers start scans once, so the failure at 0.4 s is a
   * worker's, which names the run; the status is 1 and no summary is printed */
  snprintf(path, sizeof path, "%s/tests/failing.study", build_dir());
  f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "config = \"failing.cfg\";\nruns = 2;\nticks = 100;\nonset = 1.0;\n"
             "methods = ( { name = \"m\"; fault = \"p.Y\"; } );\n"
             "scenarios = ( { name = \"none\"; } );\n");
  fclose(f);
  snprintf(cmd, sizeof cmd, "%s/fdi mc -j 2 %s 2>&1", build_dir(), path);
  assert_int_equal(run_command(cmd, out, sizeof out), 1);
  if (!strstr(out, "fdi mc: scenario 'none', seed ") ||
      !strstr(out, ": t = 0.4 s: block 'p' (test.failing_plant): CVODE stopped") ||
      !strstr(out, "fdi mc: a worker failed (0 of 2 rows)") || strstr(out, "| m "))
    fail_msg("unexpected output: %s", out);

  /* and the other workers stop when one run fails: job 0 (the failing cell) goes to the first
   * worker, the 40 cells whose plant does not fail (0.15 s a run here) to both; the second
   * worker would have written its 20 rows, it is stopped after a few at most */
  f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "config = \"failing.cfg\";\nruns = 1;\nticks = 100000;\nonset = 1.0;\n"
             "methods = ( { name = \"m\"; fault = \"p.Y\"; } );\n"
             "scenarios = ( { name = \"none\"; }, { name = \"fine\"; blocks = [\"p\"];\n"
             "  param = \"t_fail\"; values = [");
  for (int i = 0; i < 40; i++) fprintf(f, "%s1e9", i ? ", " : "");
  fprintf(f, "]; } );\n");
  fclose(f);
  assert_int_equal(run_command(cmd, out, sizeof out), 1);
  const char *at = strstr(out, "fdi mc: a worker failed (");
  long rows = -1;
  if (!at || sscanf(at, "fdi mc: a worker failed (%ld of 41 rows)", &rows) != 1 || rows > 5)
    fail_msg("the other worker ran on (%ld rows): %s", rows, out);
}

/* ---- Closed loop ---------------------------------------------------------------------------- */

/* The shipped closed-loop config, with parameter overrides. */
static fdi_engine *closed_loop(const char *const *sets, int n) {
  fdi_load_options opt = {.overrides = sets, .n_overrides = n};
  return load_file_ok("configs/three_tank_lq.cfg", &opt);
}

static const char *const quiet[] = {"noise1.sigma=0.0", "noise2.sigma=0.0", "noise3.sigma=0.0"};

static void test_closed_loop_holds_the_operating_point(void **state) {
  (void)state;
  fdi_engine *e = closed_loop(NULL, 0);
  double s[3] = {0, 0, 0};
  const char *h[3] = {"tank.H1", "tank.H2", "tank.H3"};
  for (int k = 0; k < 2000; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    for (int i = 0; i < 3; i++) {
      double v = value_of(e, h[i]);
      if (k >= 500) s[i] += v;
      assert_true(fabs(v - 400.0 + 100.0 * i) < 5.0); /* noise of 1 mm moves the levels little */
    }
  }
  for (int i = 0; i < 3; i++) assert_near(s[i] / 1500.0, 400.0 - 100.0 * i, 0.5);
  fdi_engine_free(e);
  /* Without noise it stays put to the solver's accuracy. */
  e = closed_loop(quiet, 3);
  assert_int_equal(fdi_engine_run(e, 1000, 0.0), FDI_OK);
  assert_near(value_of(e, "tank.H1"), 400.0, 1e-4);
  assert_near(value_of(e, "tank.H2"), 300.0, 1e-4);
  assert_near(value_of(e, "tank.H3"), 200.0, 1e-4);
  fdi_engine_free(e);
}

static void test_closed_loop_setpoint_step_settles_without_offset(void **state) {
  (void)state;
  const char *sets[] = {quiet[0], quiet[1], quiet[2], "sp_h1.final=401.0"};
  fdi_engine *e = closed_loop(sets, 4);
  double peak = 0.0, h3_dev = 0.0;
  for (int k = 0; k < 1500; k++) { /* step at sample 100; 950 s after it */
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    peak = fmax(peak, value_of(e, "tank.H1"));
    h3_dev = fmax(h3_dev, fabs(value_of(e, "tank.H3") - 200.0));
  }
  /* h1 reaches 401 mm with no offset and h3 returns to 200 mm: integral action on both. */
  assert_near(value_of(e, "tank.H1"), 401.0, 1e-3);
  assert_near(value_of(e, "tank.H3"), 200.0, 1e-3);
  assert_true(peak < 401.5 && h3_dev < 0.5);
  /* h2 settles where the flows balance: q12 = Q1 = q23 gives h2 = (h1 + h3) / 2. */
  assert_near(value_of(e, "tank.H2"), 300.5, 1e-3);
  check_mass_balance(e, 0.9, -1.0);
  fdi_engine_free(e);
}

/* Runs a design script and checks that every parameter line it prints stands in the config,
 * whose lines may be wrapped (a newline and indentation count as one space). */
static void design_is_in_config(const char *args, const char *config, int expect_lines) {
  char cmd[1024], out[4096];
  snprintf(cmd, sizeof cmd, "scripts/lq_design.py %s --fdi %s/fdi 2>/dev/null", args, build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  char *raw = read_text(config);
  static char cfg[1 << 15];
  size_t n = 0;
  for (const char *c = raw; *c && n + 1 < sizeof cfg; c++) {
    if (*c == '\n') {
      while (c[1] == ' ') c++;
      cfg[n++] = ' ';
    } else {
      cfg[n++] = *c;
    }
  }
  cfg[n] = '\0';
  free(raw);
  int lines = 0;
  for (char *line = strtok(out, "\n"); line; line = strtok(NULL, "\n")) {
    if (line[0] == '#') continue;
    if (!strstr(cfg, line))
      fail_msg("%s lacks '%s': rerun scripts/lq_design.py %s", config, line, args);
    lines++;
  }
  assert_int_equal(lines, expect_lines);
}

static void test_lq_design_reproduces_the_shipped_gains(void **state) {
  (void)state;
  /* y_op, u_op, kx, ki, integrate */
  design_is_in_config(
      "configs/three_tank_lq.cfg tank --outputs H1,H2,H3 --integrate H1,H3 --ts 0.68",
      "configs/three_tank_lq.cfg", 5);
  /* the drift diagram's parity model: sizes, A, B, C, u_op, y_op */
  design_is_in_config("configs/three_tank_lq.cfg tank --outputs H1,H2,H3 --ts 0.68 --parity",
                      "configs/three_tank_drift.cfg", 6);
}

/* The solver statistics a plant keeps (fdi sim -v): with constant inputs CVODE runs on from its
 * one start, with an input that changes every sample it restarts every sample and works far
 * harder (the closed-loop cost docs/performance.md reports); a reset clears the counts. */
/* The solver's counters, per integrator: CVODE BDF restarts at order 1 with a small step after
 * every input change, so a moving input costs it several times the steps; the explicit
 * Runge-Kutta default of the three-tank keeps its step across the change. Both count a restart
 * per change, and a reset zeroes the counters. */
static void test_plant_solver_statistics(void **state) {
  (void)state;
  const char *methods[2] = {"method = \"bdf\";", ""}; /* "": the model's default, erk */
  const char *solvers[2] = {"CVODE BDF", "ARKODE ERK"};
  for (int m = 0; m < 2; m++) {
    fdi_plant_stats st[2];
    for (int moving = 0; moving < 2; moving++) {
      fdi_engine *e = tank_with_inputs(
          moving ? "{ name = \"q1\"; type = \"source.sine\"; offset = 35.0; amplitude = 5.0; "
                   "frequency = 0.01; }"
                 : "{ name = \"q1\"; type = \"constant\"; value = 35.0; }",
          "{ name = \"q2\"; type = \"constant\"; value = 31.8; }", methods[m]);
      for (int k = 0; k < 100; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
      const void *ps = fdi_engine_block_state(e, fdi_engine_find_block(e, "tank"));
      assert_int_equal(fdi_plant_get_stats(ps, &st[moving]), FDI_OK);
      assert_string_equal(st[moving].solver, solvers[m]);
      assert_true(st[moving].steps > 0 && st[moving].rhs_evals >= st[moving].steps);
      fdi_engine_reset(e);
      fdi_plant_stats zero;
      assert_int_equal(fdi_plant_get_stats(ps, &zero), FDI_OK);
      assert_int_equal(zero.steps + zero.restarts + zero.rhs_evals, 0);
      fdi_engine_free(e);
    }
    print_message("%s, 100 samples: %ld steps, %ld restarts with constant inputs; %ld steps, "
                  "%ld restarts with a moving one\n",
                  solvers[m], st[0].steps, st[0].restarts, st[1].steps, st[1].restarts);
    assert_true(st[0].restarts <= 1);
    assert_true(st[1].restarts >= 99);
    if (m == 0)
      assert_true(st[1].steps > 3 * st[0].steps);
    else
      assert_true(st[1].steps <= 2 * st[0].steps);
  }
}

/* The default integrator of the three-tank in closed loop (configs/three_tank_fuzzy_rls.cfg:
 * LQ servo on noisy levels, 1000 samples, the pump commands changing every sample) against a
 * tight reference (CVODE BDF at rtol 1e-12, atol 1e-14 m), and against itself converged (rtol
 * 1e-13): issue 21 asks for 1e-6 mm. */
static void test_closed_loop_levels_match_a_tight_reference(void **state) {
  (void)state;
  const char *sets[3][2] = {{"tank.method=\"erk\"", NULL},
                            {"tank.method=\"bdf\"", "tank.rtol=1e-12"},
                            {"tank.rtol=1e-13", "tank.atol=1e-15"}};
  static double h[3][1000][3];
  for (int r = 0; r < 3; r++) {
    const char *ov[3] = {sets[r][0], sets[r][1], r == 1 ? "tank.atol=1e-14" : NULL};
    fdi_load_options opt = {.overrides = ov, .n_overrides = ov[1] ? (ov[2] ? 3 : 2) : 1};
    fdi_engine *e = load_file_ok("configs/three_tank_fuzzy_rls.cfg", &opt);
    for (int k = 0; k < 1000; k++) {
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      h[r][k][0] = value_of(e, "tank.H1"), h[r][k][1] = value_of(e, "tank.H2");
      h[r][k][2] = value_of(e, "tank.H3");
    }
    fdi_engine_free(e);
  }
  double vs_bdf = 0.0, vs_converged = 0.0;
  for (int k = 0; k < 1000; k++)
    for (int i = 0; i < 3; i++) {
      vs_bdf = fmax(vs_bdf, fabs(h[0][k][i] - h[1][k][i]));
      vs_converged = fmax(vs_converged, fabs(h[0][k][i] - h[2][k][i]));
    }
  print_message("erk (default tolerances) against CVODE BDF at rtol 1e-12: %.2g mm; against "
                "itself at rtol 1e-13: %.2g mm\n",
                vs_bdf, vs_converged);
  assert_true(vs_bdf < 1e-6);
  assert_true(vs_converged < 1e-8);
}

/* Overflow and emptying are switching surfaces that CVODE's rootfinding locates: the integration
 * stops on them and restarts there, so no step straddles the switch. T1 filled at full pump
 * rate reaches h_max = 620 mm and stays exactly there, the overflow counted, mass conserved to
 * 1e-9 of what was pumped. Draining tanks come to rest on 0 without chattering on it: resting
 * on a bound is no crossing (a first version counted one every step, 4.3 million events in 5000
 * samples); T3 ends at 0 and never below. */
static void overflow_and_emptying(const char *method, int bdf) {
  print_message("%s\n", bdf ? "CVODE BDF" : "ARKODE ERK (the default)");
  fdi_engine *e = tank_with_inputs("{ name = \"q1\"; type = \"constant\"; value = 100.0; }",
                                   "{ name = \"q2\"; type = \"constant\"; value = 0.0; }", method);
  const void *ps = fdi_engine_block_state(e, fdi_engine_find_block(e, "tank"));
  double h1max = 0.0;
  for (int k = 0; k < 3000; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    h1max = fmax(h1max, value_of(e, "tank.H1"));
  }
  fdi_plant_stats st;
  assert_int_equal(fdi_plant_get_stats(ps, &st), FDI_OK);
  /* CVODE finds the crossing; the explicit Runge-Kutta steps resolve the kink by their error
   * control (its overshoot stays inside the nanometre the surface sits beyond h_max) */
  if (bdf) assert_true(st.root_events >= 1);
  assert_true(h1max <= 620.0);
  assert_near(value_of(e, "tank.H1"), 620.0, 1e-9);
  double stored =
      S * 1e-3 * (value_of(e, "tank.H1") + value_of(e, "tank.H2") + value_of(e, "tank.H3"));
  double v_in = value_of(e, "tank.V_IN"), v_out = value_of(e, "tank.V_OUT");
  double v_over = value_of(e, "tank.V_OVER");
  assert_true(v_over > 1e-3);
  assert_true(fabs((stored - S * 0.9) - (v_in - v_out - v_over)) < 1e-9 * v_in);
  print_message("T1 to h_max: %ld switching events found, %ld steps, %ld error-test failures\n",
                st.root_events, st.steps, st.err_test_fails);
  fdi_engine_free(e);
  e = tank_with_inputs("{ name = \"q1\"; type = \"constant\"; value = 0.0; }",
                       "{ name = \"q2\"; type = \"constant\"; value = 0.0; }", method);
  ps = fdi_engine_block_state(e, fdi_engine_find_block(e, "tank"));
  for (int k = 0; k < 20000; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_true(value_of(e, "tank.H3") >= 0.0);
  }
  assert_int_equal(fdi_plant_get_stats(ps, &st), FDI_OK);
  print_message("20000 samples draining: %ld switching events, %ld restarts, %ld steps\n",
                st.root_events, st.restarts, st.steps);
  assert_true(st.root_events <= 10 && st.restarts <= 20);
  assert_true(st.steps < 5 * 20000);
  assert_near(value_of(e, "tank.H3"), 0.0, 1e-9);
  fdi_engine_free(e);
}

static void test_overflow_and_emptying_are_found_by_rootfinding(void **state) {
  (void)state;
  for (int m = 0; m < 2; m++) overflow_and_emptying(m ? "" : "method = \"bdf\";", m == 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_three_tank_operating_point_is_an_equilibrium),
      cmocka_unit_test(test_three_tank_mass_balance_holds),
      cmocka_unit_test(test_levels_stay_within_the_tanks),
      cmocka_unit_test(test_linearisation_matches_the_analytic_jacobian),
      cmocka_unit_test(test_plant_solver_statistics),
      cmocka_unit_test(test_closed_loop_levels_match_a_tight_reference),
      cmocka_unit_test(test_overflow_and_emptying_are_found_by_rootfinding),
      cmocka_unit_test(test_first_order_step_equals_the_exponential),
      cmocka_unit_test(test_reactor_follows_the_second_order_transfer),
      cmocka_unit_test(test_vehicle_matches_the_linear_bicycle_model_below_the_limit),
      cmocka_unit_test(test_vehicle_oversteers_when_the_rear_saturates),
      cmocka_unit_test(test_vehicle_steering_lag_and_tyre_relaxation),
      cmocka_unit_test(test_lost_command_holds_the_actuator),
      cmocka_unit_test(test_bad_plant_parameters_are_refused),
      cmocka_unit_test(test_solver_failure_stops_the_run_with_time_and_state),
      cmocka_unit_test(test_closed_loop_holds_the_operating_point),
      cmocka_unit_test(test_closed_loop_setpoint_step_settles_without_offset),
      cmocka_unit_test(test_lq_design_reproduces_the_shipped_gains),
  };
  return cmocka_run_group_tests_name("plants", tests, NULL, NULL);
}
