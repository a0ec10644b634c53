/* test_pfc.c - the PFC block: its control law in closed form, and in closed loop with CVODE
 * plants: reference tracking, offset-free control, limits, bumpless modes, dead time, and
 * Richalet's own worked example reproduced to the numbers his script computes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

/* Plant K = 2, T = 10 s, Ts = 0.5 s; PFC matched; setpoint 0 -> 1 at t = 5 s (sample 10). */
static fdi_engine *loop(const char *pfc, const char *plant, const char *extra_blocks,
                        const char *extra_wires) {
  char cfg[4096];
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.5;\n"
           "blocks = ( { name = \"sp\"; type = \"source.step\"; t0 = 5.0; final = 1.0; },\n"
           "  { name = \"c\"; type = \"pfc\"; %s },\n"
           "  { name = \"p\"; type = \"plant.first_order\"; rtol = 1e-10; atol = 1e-12; %s }%s );\n"
           "connections = [ \"sp.OUT -> c.SP\", \"p.Y -> c.PV\"%s ];\n",
           pfc, plant, extra_blocks, extra_wires);
  return load_ok(cfg);
}

#define MATCHED "K = 2.0; T1 = 10.0; cltr = 15.0; h = 2; mv_min = -100.0; mv_max = 100.0;"

static void test_control_law_matches_the_closed_form(void **state) {
  (void)state;
  fdi_engine *e = loop(MATCHED, "K = 2.0; T = 10.0;", "", ", \"c.OUT -> p.U\"");
  const double a = exp(-0.5 / 10.0), b = exp(-0.5 / 5.0), K = 2.0;
  double ym = 0.0;
  for (int k = 0; k < 40; k++) {
    fdi_engine_tick(e);
    double sp = k >= 10 ? 1.0 : 0.0, pv = value_of(e, "p.Y");
    /* MV = [(1 - b^h) (SP - PV) + (1 - a^h) ym] / [K (1 - a^h)], h = 2, no dead time */
    double mv = ((1.0 - b * b) * (sp - pv) + (1.0 - a * a) * ym) / (K * (1.0 - a * a));
    assert_near(value_of(e, "c.OUT"), mv, 1e-12);
    assert_near(value_of(e, "c.RES"), 0.0, 1e-7); /* matched: PV = model output */
    ym = a * ym + K * (1.0 - a) * mv;
  }
  fdi_engine_free(e);
}

/* The second-order and integrating models against their own forward simulation. */
/* The reference trajectory by its time constant instead of the CLTR: tau_ref = 5 s is cltr =
 * 15 s, bit for bit; neither, or both, is refused with the parameter named. */
static void test_reference_by_tau_ref_or_cltr(void **state) {
  (void)state;
  fdi_engine *a = loop(MATCHED, "K = 2.0; T = 10.0;", "", ", \"c.OUT -> p.U\"");
  fdi_engine *b = loop("K = 2.0; T1 = 10.0; tau_ref = 5.0; h = 2; mv_min = -100.0; mv_max = 100.0;",
                       "K = 2.0; T = 10.0;", "", ", \"c.OUT -> p.U\"");
  for (int k = 0; k < 100; k++) {
    fdi_engine_tick(a);
    fdi_engine_tick(b);
    assert_near(value_of(b, "c.OUT"), value_of(a, "c.OUT"), 0.0);
  }
  fdi_engine_free(a);
  fdi_engine_free(b);
  const char *base = "base_tick = 0.5;\n"
                     "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
                     "  { name = \"c\"; type = \"pfc\"; K = 2.0; T1 = 10.0;%s } );\n"
                     "connections = [ \"pv.OUT -> c.PV\" ];\n";
  char cfg[512];
  snprintf(cfg, sizeof cfg, base, "");
  const char *msg = load_fails(cfg);
  if (!strstr(msg, "test.cfg:3: block 'c' (pfc): parameter 'cltr': give the closed-loop response "
                   "time cltr (to 95 %) or its time constant tau_ref"))
    fail_msg("unexpected: %s", msg);
  snprintf(cfg, sizeof cfg, base, " cltr = 15.0; tau_ref = 5.0;");
  msg = load_fails(cfg);
  if (!strstr(msg, "test.cfg:3: block 'c' (pfc): parameter 'tau_ref': give cltr or tau_ref, not "
                   "both"))
    fail_msg("unexpected: %s", msg);
}

static void test_other_models_against_forward_simulation(void **state) {
  (void)state;
  const char *models[] = {
      "model = \"second_order\"; K = 1.5; T1 = 4.0; T2 = 9.0; cltr = 20.0; h = 6;",
      "model = \"integrating\"; K = 0.2; cltr = 10.0; h = 4;"};
  for (int m = 0; m < 2; m++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.5;\n"
             "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
             "  { name = \"c\"; type = \"pfc\"; %s sp = 3.0; mv_min = -1e6; mv_max = 1e6; } );\n"
             "connections = [ \"pv.OUT -> c.PV\" ];\n",
             models[m]);
    fdi_engine *e = load_ok(cfg);
    /* Replica of the model: x(k+1) = Ad x + bd u, ym = x2. */
    double a1 = exp(-0.5 / 4.0), a2 = exp(-0.5 / 9.0), x[2] = {0.0, 0.0};
    int h = m ? 4 : 6;
    double beta_h = pow(exp(-0.5 / ((m ? 10.0 : 20.0) / 3.0)), h);
    for (int k = 0; k < 30; k++) {
      double pv = 0.7 * sin(0.3 * k);
      fdi_engine_write(e, ref_of(e, "pv.OUT"), pv, FDI_GOOD);
      fdi_engine_tick(e);
      /* Free response and step response over h, by simulation. */
      double f[2] = {x[0], x[1]}, s[2] = {0.0, 0.0};
      for (int i = 0; i < h; i++) {
        if (m == 0) {
          f[1] = (1.0 - a2) * f[0] + a2 * f[1], f[0] = a1 * f[0];
          s[1] = (1.0 - a2) * s[0] + a2 * s[1], s[0] = a1 * s[0] + 1.5 * (1.0 - a1);
        } else {
          s[1] += 0.2 * 0.5;
        }
      }
      double mv = ((1.0 - beta_h) * (3.0 - pv) + x[1] - f[1]) / s[1];
      assert_near(value_of(e, "c.OUT"), mv, 1e-9 * fmax(1.0, fabs(mv)));
      if (m == 0) {
        double n1 = (1.0 - a2) * x[0] + a2 * x[1];
        x[0] = a1 * x[0] + 1.5 * (1.0 - a1) * mv, x[1] = n1;
      } else {
        x[1] += 0.2 * 0.5 * mv;
      }
    }
    fdi_engine_free(e);
  }
}

/* The integrating model in closed loop with an exact integrating process y(k+1) = y(k) + K Ts u(k)
 * (a sum and a unit delay): with MV held over h the law is MV = (1 - beta^h) eps / (K Ts h), so
 * the error decays by exactly 1 - (1 - beta^h) / h per sample. */
static void test_integrating_model_closed_loop_pole(void **state) {
  (void)state;
  fdi_engine *e = load_ok(
      "base_tick = 0.5;\n"
      "blocks = ( { name = \"sp\"; type = \"source.step\"; t0 = 5.0; final = 1.0; },\n"
      "  { name = \"c\"; type = \"pfc\"; model = \"integrating\"; K = 0.2; cltr = 10.0; h = 4;\n"
      "    mv_min = -100.0; mv_max = 100.0; },\n"
      "  { name = \"ku\"; type = \"gain\"; k = 0.1; },\n" /* K Ts */
      "  { name = \"y\"; type = \"sum\"; }, { name = \"z\"; type = \"delay\"; } );\n"
      "connections = [ \"sp.OUT -> c.SP\", \"c.OUT -> ku.IN\", \"ku.OUT -> y.IN[0]\",\n"
      "  \"z.OUT -> y.IN[1]\", \"y.OUT -> z.IN\", \"z.OUT -> c.PV\" ];\n");
  const double beta_h = pow(exp(-0.5 / (10.0 / 3.0)), 4), pole = 1.0 - (1.0 - beta_h) / 4.0;
  double prev = 0.0;
  for (int k = 0; k < 80; k++) {
    fdi_engine_tick(e);
    double err = 1.0 - value_of(e, "z.OUT");
    if (k > 11) assert_near(err / prev, pole, 1e-9);
    prev = err;
  }
  assert_near(value_of(e, "z.OUT"), 1.0, 1e-3);
  fdi_engine_free(e);
}

static void test_closed_loop_follows_the_reference_trajectory(void **state) {
  (void)state;
  fdi_engine *e = loop(MATCHED, "K = 2.0; T = 10.0;", "", ", \"c.OUT -> p.U\"");
  const double beta = exp(-0.5 / 5.0);
  double cv[200];
  for (int k = 0; k < 200; k++) fdi_engine_tick(e), cv[k] = value_of(e, "p.Y");
  /* h = 2 samples after the step the CV is on the designed trajectory within 1 % of the step. */
  assert_near(cv[10 + 2], 1.0 - beta * beta, 0.01);
  /* 95 % settling time: the CLTR (15 s = 30 samples) within one sample. */
  int settle = 0;
  for (int k = 199; k >= 10; k--)
    if (fabs(cv[k] - 1.0) > 0.05) {
      settle = k + 1 - 10;
      break;
    }
  assert_true(abs(settle - 30) <= 1);
  fdi_engine_free(e);
}

/* Final |CV - SP| after a load step and with a model gain 30 % off. */
static void test_no_offset_after_a_load_step_or_with_gain_mismatch(void **state) {
  (void)state;
  for (int mismatch = 0; mismatch < 2; mismatch++) {
    fdi_engine *e =
        loop(MATCHED, mismatch ? "K = 2.6; T = 10.0;" : "K = 2.0; T = 10.0;",
             ",\n  { name = \"load\"; type = \"source.step\"; t0 = 60.0; final = -0.3; },\n"
             "  { name = \"u\"; type = \"sum\"; }",
             ", \"c.OUT -> u.IN[0]\", \"load.OUT -> u.IN[1]\", \"u.OUT -> p.U\"");
    assert_int_equal(fdi_engine_run(e, 400, 0.0), FDI_OK); /* 200 s */
    assert_near(value_of(e, "p.Y"), 1.0, 1e-4);
    fdi_engine_free(e);
  }
}

static void test_mv_respects_limits_and_rate_without_windup(void **state) {
  (void)state;
  fdi_engine *e =
      loop("K = 2.0; T1 = 10.0; cltr = 3.0; h = 1; mv_min = 0.0; mv_max = 0.7; mv_rate = 0.1;",
           "K = 2.0; T = 10.0;", "", ", \"c.OUT -> p.U\"");
  double prev = 0.0, peak = 0.0;
  for (int k = 0; k < 300; k++) {
    fdi_engine_tick(e);
    double mv = value_of(e, "c.OUT");
    assert_true(mv >= 0.0 && mv <= 0.7);
    assert_true(fabs(mv - prev) <= 0.1 * 0.5 + 1e-12);
    prev = mv;
    peak = fmax(peak, value_of(e, "p.Y"));
  }
  /* The setpoint 1 needs MV = 0.5, inside the limits: reached without overshoot from windup. */
  assert_near(value_of(e, "p.Y"), 1.0, 1e-3);
  assert_true(peak < 1.02);
  fdi_engine_free(e);
}

static void test_man_to_auto_is_bumpless(void **state) {
  (void)state;
  fdi_engine *e = loop(
      MATCHED " mode = \"man\";", "K = 2.0; T = 10.0;",
      ",\n  { name = \"mode\"; type = \"source.step\"; t0 = 100.0; initial = 0.0; final = 1.0; },\n"
      "  { name = \"man\"; type = \"constant\"; value = 0.3; }",
      ", \"c.OUT -> p.U\", \"mode.OUT -> c.MODE\", \"man.OUT -> c.MAN_OUT\"");
  /* The SP input steps to 1 at 5 s, but in MAN it is not used; the plant settles at 0.6. */
  double before = 0.0;
  for (int k = 0; k < 200; k++) {
    fdi_engine_tick(e);
    assert_near(value_of(e, "c.MODE_OUT"), 0.0, 0.0);
    before = value_of(e, "c.OUT");
  }
  assert_near(before, 0.3, 0.0);
  fdi_engine_tick(e); /* t = 100 s: AUTO, now towards SP = 1 */
  assert_near(value_of(e, "c.MODE_OUT"), 1.0, 0.0);
  fdi_engine_free(e);
  /* With the SP unwired, the tracked local setpoint makes the switch itself bumpless. */
  char cfg[2048];
  snprintf(
      cfg, sizeof cfg,
      "base_tick = 0.5;\n"
      "blocks = ( { name = \"c\"; type = \"pfc\"; " MATCHED " mode = \"man\"; },\n"
      "  { name = \"p\"; type = \"plant.first_order\"; K = 2.0; T = 10.0; },\n"
      "  { name = \"mode\"; type = \"source.step\"; t0 = 200.0; initial = 0.0; final = 1.0; },\n"
      "  { name = \"man\"; type = \"constant\"; value = 0.3; } );\n"
      "connections = [ \"p.Y -> c.PV\", \"c.OUT -> p.U\", \"mode.OUT -> c.MODE\", \"man.OUT -> "
      "c.MAN_OUT\" ];\n");
  e = load_ok(cfg);
  fdi_engine_run(e, 400, 0.0); /* 200 s in MAN: 20 time constants, settled */
  double mv_man = value_of(e, "c.OUT"), pv = value_of(e, "p.Y");
  fdi_engine_tick(e);
  assert_near(value_of(e, "c.SP_USED"), pv, 1e-6); /* SP took the PV */
  assert_near(value_of(e, "c.OUT"), mv_man, 1e-6); /* no bump */
  fdi_engine_run(e, 100, 0.0);
  assert_near(value_of(e, "p.Y"), 0.6, 1e-4); /* and it holds there */
  fdi_engine_free(e);
}

static void test_bad_pv_holds_or_drops_to_manual(void **state) {
  (void)state;
  for (int manual = 0; manual < 2; manual++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.5;\n"
             "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
             "  { name = \"c\"; type = \"pfc\"; " MATCHED " sp = 1.0; bad_pv = \"%s\"; } );\n"
             "connections = [ \"pv.OUT -> c.PV\" ];\n",
             manual ? "manual" : "hold");
    fdi_engine *e = load_ok(cfg);
    fdi_engine_write(e, ref_of(e, "pv.OUT"), 0.2, FDI_GOOD);
    fdi_engine_tick(e);
    double mv = value_of(e, "c.OUT");
    fdi_engine_write(e, ref_of(e, "pv.OUT"), 1e6, FDI_BAD);
    for (int k = 0; k < 5; k++) fdi_engine_tick(e);
    assert_near(value_of(e, "c.OUT"), mv, 0.0);
    assert_int_equal(fdi_engine_read(e, ref_of(e, "c.OUT")).q, FDI_UNCERTAIN);
    assert_near(value_of(e, "c.MODE_OUT"), manual ? 0.0 : 1.0, 0.0);
    fdi_engine_free(e);
  }
}

/* 2 % settling time after the step (s), and the overshoot. */
static void step_quality(const char *pfc, double *settle, double *overshoot) {
  fdi_engine *e = loop(pfc, "K = 2.0; T = 10.0; dead_time = 3.0;", "", ", \"c.OUT -> p.U\"");
  *settle = 0.0, *overshoot = 0.0;
  for (int k = 0; k < 400; k++) {
    fdi_engine_tick(e);
    double y = value_of(e, "p.Y");
    if (k >= 10 && fabs(1.0 - y) > 0.02) *settle = 0.5 * (k + 1 - 10);
    *overshoot = fmax(*overshoot, y - 1.0);
  }
  fdi_engine_free(e);
}

static void test_dead_time_correction_is_needed(void **state) {
  (void)state;
  double ts_c, os_c, ts_n, os_n;
  step_quality(
      "K = 2.0; T1 = 10.0; dead_time = 3.0; cltr = 12.0; h = 4; mv_min = -100.0; mv_max = 100.0;",
      &ts_c, &os_c);
  step_quality(
      "K = 2.0; T1 = 10.0; dead_time = 0.0; cltr = 12.0; h = 4; mv_min = -100.0; mv_max = 100.0;",
      &ts_n, &os_n);
  print_message("dead time 3 s: 2 %% settling %.1f s with the correction, %.1f s without; "
                "overshoot %.3f vs %.3f\n",
                ts_c, ts_n, os_c, os_n);
  /* With it: the reference trajectory delayed by 3 s, no overshoot. Without: it overshoots and
   * rings, and settles later. */
  assert_true(os_c < 1e-3);
  assert_true(os_n > 0.1);
  assert_true(ts_n > ts_c + 2.0);
}

/* AUTO to MAN with MAN_OUT unwired: the output stays where AUTO left it (the other way is
 * test_man_to_auto_is_bumpless). */
static void test_auto_to_man_holds_the_output(void **state) {
  (void)state;
  fdi_engine *e = loop(
      MATCHED, "K = 2.0; T = 10.0;",
      ",\n  { name = \"mode\"; type = \"source.step\"; t0 = 8.0; initial = 1.0; final = 0.0; }",
      ", \"c.OUT -> p.U\", \"mode.OUT -> c.MODE\"");
  double last_auto = 0.0;
  for (int k = 0; k < 16; k++) fdi_engine_tick(e), last_auto = value_of(e, "c.OUT");
  assert_true(fabs(last_auto) > 0.1); /* mid-transient: the loop was moving the MV */
  for (int k = 16; k < 60; k++) {
    fdi_engine_tick(e);
    assert_near(value_of(e, "c.MODE_OUT"), 0.0, 0.0);
    assert_near(value_of(e, "c.OUT"), last_auto, 0.0);
  }
  fdi_engine_free(e);
}

/* CAS: the setpoint comes from another block. When it turns BAD the block sheds to AUTO on the
 * last remote setpoint, so the MV follows exactly the path it would have with the remote SP
 * held; when it is good again the block is back in CAS on the new value. */
static void test_cas_uses_the_remote_setpoint_and_sheds_when_it_is_bad(void **state) {
  (void)state;
  const char *cfg = "base_tick = 0.5;\n"
                    "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
                    "  { name = \"remote\"; type = \"input\"; },\n"
                    "  { name = \"c\"; type = \"pfc\"; " MATCHED " mode = \"cas\"; sp = 5.0; } );\n"
                    "connections = [ \"pv.OUT -> c.PV\", \"remote.OUT -> c.CAS_SP\" ];\n";
  fdi_engine *e = load_ok(cfg), *twin = load_ok(cfg);
  const double a = exp(-0.5 / 10.0), b = exp(-0.5 / 5.0);
  for (int k = 0; k < 40; k++) {
    double pv = 0.3 * (1.0 - exp(-0.05 * k));
    int bad = k >= 10 && k < 20;
    double remote = k < 20 ? 1.0 : 1.5;
    fdi_engine_write(e, ref_of(e, "pv.OUT"), pv, FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "remote.OUT"), bad ? 1e6 : remote, bad ? FDI_BAD : FDI_GOOD);
    fdi_engine_write(twin, ref_of(twin, "pv.OUT"), pv, FDI_GOOD);
    fdi_engine_write(twin, ref_of(twin, "remote.OUT"), remote, FDI_GOOD);
    fdi_engine_tick(e);
    fdi_engine_tick(twin);
    if (k == 0) /* the law with SP = 1 (not the local 5), ym = 0 */
      assert_near(value_of(e, "c.OUT"), (1.0 - b * b) * (1.0 - pv) / (2.0 * (1.0 - a * a)), 1e-12);
    assert_near(value_of(e, "c.SP_USED"), k < 20 ? 1.0 : 1.5, 0.0);
    assert_near(value_of(e, "c.MODE_OUT"), bad ? 1.0 : 2.0, 0.0);
    assert_int_equal(fdi_engine_read(e, ref_of(e, "c.SP_USED")).q, bad ? FDI_UNCERTAIN : FDI_GOOD);
    assert_near(value_of(e, "c.OUT"), value_of(twin, "c.OUT"), 0.0);
  }
  fdi_engine_free(e);
  fdi_engine_free(twin);
}

/* A measured disturbance entering like the MV (U = MV + 0.5 DV, so gain 1 and lag 10 s from DV
 * to CV): with the feedforward model matched the PFC moves the MV in the same scan the DV
 * steps, and the CV never leaves the setpoint; without it the CV is knocked off. */
static void test_measured_disturbance_feedforward_cancels_it(void **state) {
  (void)state;
  double worst[2];
  for (int ff = 0; ff < 2; ff++) {
    char cfg[2048];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.5;\n"
             "blocks = ( { name = \"c\"; type = \"pfc\"; " MATCHED
             " dv_gain = %s; dv_tau = 10.0; },\n"
             "  { name = \"p\"; type = \"plant.first_order\"; K = 2.0; T = 10.0; rtol = 1e-10;\n"
             "    atol = 1e-12; },\n"
             "  { name = \"dv\"; type = \"source.step\"; t0 = 20.0; final = 1.0; },\n"
             "  { name = \"u\"; type = \"sum\"; signs = [1.0, 0.5]; } );\n"
             "connections = [ \"c.OUT -> u.IN[0]\", \"dv.OUT -> u.IN[1]\", \"u.OUT -> p.U\",\n"
             "  \"p.Y -> c.PV\", \"dv.OUT -> c.DV\" ];\n",
             ff ? "1.0" : "0.0");
    fdi_engine *e = load_ok(cfg);
    worst[ff] = 0.0;
    for (int k = 0; k < 200; k++) {
      fdi_engine_tick(e);
      worst[ff] = fmax(worst[ff], fabs(value_of(e, "p.Y")));
      if (ff) assert_near(value_of(e, "c.RES"), 0.0, 1e-9); /* the model explains the DV */
    }
    assert_near(value_of(e, "c.OUT"), -0.5, 1e-3); /* both end where the MV must */
    fdi_engine_free(e);
  }
  print_message("DV step 1: peak |CV - SP| %.3g without feedforward, %.3g with\n", worst[0],
                worst[1]);
  assert_true(worst[1] < 1e-9);
  assert_true(worst[0] > 0.1);
}

/* BKCAL_OUT is the law solved for the setpoint: SP itself while OUT is free, and while OUT sits
 * on its limit the setpoint that would ask for exactly that OUT; at rest on the limit, the PV
 * the loop can hold (K mv_max). */
static void test_bkcal_out_is_the_setpoint_the_applied_output_answers(void **state) {
  (void)state;
  fdi_engine *e = loop("K = 2.0; T1 = 10.0; cltr = 15.0; h = 2; mv_min = -100.0; mv_max = 0.3;",
                       "K = 2.0; T = 10.0;", "", ", \"c.OUT -> p.U\"");
  const double a = exp(-0.5 / 10.0), b = exp(-0.5 / 5.0), K = 2.0;
  double ym = 0.0;
  int limited = 0;
  for (int k = 0; k < 400; k++) {
    fdi_engine_tick(e);
    double sp = k >= 10 ? 1.0 : 0.0, pv = value_of(e, "p.Y"), mv = value_of(e, "c.OUT");
    double bk = value_of(e, "c.BKCAL_OUT");
    if (mv < 0.3) {
      assert_near(bk, sp, 0.0);
    } else {
      limited++;
      double expect = pv + (K * (1.0 - a * a) * mv - (1.0 - a * a) * ym) / (1.0 - b * b);
      assert_near(bk, expect, 1e-12);
      assert_true(bk < sp); /* it asks less than the SP */
    }
    ym = a * ym + K * (1.0 - a) * mv;
  }
  assert_true(limited > 300);
  assert_near(value_of(e, "c.BKCAL_OUT"), 0.6, 1e-6);
  fdi_engine_free(e);
}

/* ... and with the ramp and parabola bases: at rest on the limit, the same PV the loop can hold
 * (the law solved for SP with the setpoint's extrapolated change held; the bases' first row of
 * the inverse sums the step responses to 1, so the free response cancels the applied MV). */
static void test_bkcal_out_of_the_polynomial_bases(void **state) {
  (void)state;
  static const char *const bases[2] = {"basis = \"ramp\"; h2 = 5;",
                                       "basis = \"parabola\"; h2 = 5; h3 = 9;"};
  for (int b = 0; b < 2; b++) {
    char params[256];
    snprintf(params, sizeof params,
             "K = 2.0; T1 = 10.0; cltr = 15.0; h = 2; mv_min = -100.0; mv_max = 0.3; %s", bases[b]);
    fdi_engine *e = loop(params, "K = 2.0; T = 10.0;", "", ", \"c.OUT -> p.U\"");
    for (int k = 0; k < 400; k++) fdi_engine_tick(e);
    assert_near(value_of(e, "c.OUT"), 0.3, 0.0);
    assert_near(value_of(e, "c.BKCAL_OUT"), 0.6, 1e-6);
    fdi_engine_free(e);
  }
}

/* A cascade: a slow outer loop (K 2, T 60 s, 10 s dead time) sets the setpoint of a fast inner
 * one (K 0.5, T 20 s) whose valve stops at 120. A setpoint step of 100 drives the valve onto
 * its stop; without back-calculation the master's model assumes the inner loop followed and the
 * outer level overshoots; with the slave's BKCAL_OUT fed back (through a unit delay) to the
 * master's BKCAL_IN it does not. A step that never reaches the stop runs bit for bit the same
 * either way. */
static fdi_engine *cascade(double step, int bkcal) {
  char cfg[2048];
  snprintf(
      cfg, sizeof cfg,
      "base_tick = 1.0;\n"
      "blocks = ( { name = \"sp\"; type = \"source.step\"; t0 = 10.0; final = %g; },\n"
      "  { name = \"master\"; type = \"pfc\"; K = 2.0; T1 = 60.0; dead_time = 10.0;\n"
      "    cltr = 110.0; h = 20; mv_min = -1000.0; mv_max = 1000.0; },\n"
      "  { name = \"slave\"; type = \"pfc\"; K = 0.5; T1 = 20.0; cltr = 25.0; h = 1;\n"
      "    mode = \"cas\"; mv_min = 0.0; mv_max = 120.0; },\n"
      "  { name = \"inner\"; type = \"plant.first_order\"; K = 0.5; T = 20.0; },\n"
      "  { name = \"outer\"; type = \"plant.first_order\"; K = 2.0; T = 60.0; dead_time = 10.0; "
      "},\n"
      "  { name = \"bk\"; type = \"delay\"; } );\n"
      "connections = [ \"sp.OUT -> master.SP\", \"master.OUT -> slave.CAS_SP\",\n"
      "  \"slave.OUT -> inner.U\", \"inner.Y -> slave.PV\", \"inner.Y -> outer.U\",\n"
      "  \"outer.Y -> master.PV\", \"slave.BKCAL_OUT -> bk.IN\"%s ];\n",
      step, bkcal ? ", \"bk.OUT -> master.BKCAL_IN\"" : "");
  return load_ok(cfg);
}

static void test_cascade_back_calculation_stops_the_master_winding_up(void **state) {
  (void)state;
  double peak[2], settle[2];
  for (int bk = 0; bk < 2; bk++) {
    fdi_engine *e = cascade(100.0, bk);
    peak[bk] = 0.0, settle[bk] = 0.0;
    for (int k = 0; k < 1200; k++) {
      fdi_engine_tick(e);
      double y = value_of(e, "outer.Y"), mv = value_of(e, "slave.OUT");
      assert_true(mv >= 0.0 && mv <= 120.0);
      peak[bk] = fmax(peak[bk], y);
      if (fabs(y - 100.0) > 2.0) settle[bk] = k - 10.0;
    }
    assert_near(value_of(e, "outer.Y"), 100.0, 1e-3); /* no offset either way, after 1200 s */
    fdi_engine_free(e);
  }
  print_message("cascade, valve on its stop: outer peak %.2f without back-calculation, %.2f with; "
                "2 %% settling %.0f s vs %.0f s\n",
                peak[0], peak[1], settle[0], settle[1]);
  assert_true(peak[0] > 110.0);
  assert_true(peak[1] < 100.5);
  assert_true(settle[1] < 0.6 * settle[0]);

  /* Off the stop the feedback changes nothing. */
  fdi_engine *free_run = cascade(10.0, 0), *fed = cascade(10.0, 1);
  for (int k = 0; k < 400; k++) {
    fdi_engine_tick(free_run);
    fdi_engine_tick(fed);
    assert_true(value_of(free_run, "slave.OUT") < 120.0);
    assert_near(value_of(fed, "outer.Y"), value_of(free_run, "outer.Y"), 0.0);
  }
  fdi_engine_free(free_run);
  fdi_engine_free(fed);
}

/* The slave of the cascade goes to MAN for 300 s (an operator opens the valve to 90 %) and comes
 * back to CAS. Its BKCAL_OUT turns UNCERTAIN: "not following you"; the master initialises
 * (MODE_OUT 3, IMAN): its OUT tracks the slave's setpoint and its local SP the PV, so the return
 * to CAS moves nothing. Without BKCAL the master winds up meanwhile and the valve slams shut
 * on the return. */
static fdi_engine *cascade_with_manual_slave(int bkcal) {
  char cfg[2048];
  snprintf(
      cfg, sizeof cfg,
      "base_tick = 1.0;\n"
      "blocks = ( { name = \"master\"; type = \"pfc\"; K = 2.0; T1 = 60.0; dead_time = 10.0;\n"
      "    cltr = 110.0; h = 20; mv_min = -1000.0; mv_max = 1000.0; sp = 60.0; mv0 = 30.0;\n"
      "    pv0 = 60.0; },\n"
      "  { name = \"slave\"; type = \"pfc\"; K = 0.5; T1 = 20.0; cltr = 25.0; h = 1;\n"
      "    mode = \"cas\"; mv_min = 0.0; mv_max = 120.0; mv0 = 60.0; pv0 = 30.0; },\n"
      "  { name = \"to_man\"; type = \"source.step\"; t0 = 200.0; initial = 2.0; final = 0.0; "
      "},\n"
      "  { name = \"back\"; type = \"source.step\"; t0 = 500.0; final = 2.0; },\n"
      "  { name = \"mode\"; type = \"sum\"; },\n"
      "  { name = \"man\"; type = \"constant\"; value = 90.0; },\n"
      "  { name = \"inner\"; type = \"plant.first_order\"; K = 0.5; T = 20.0; y0 = 30.0; },\n"
      "  { name = \"outer\"; type = \"plant.first_order\"; K = 2.0; T = 60.0; dead_time = 10.0;\n"
      "    y0 = 60.0; },\n"
      "  { name = \"bk\"; type = \"delay\"; initial = 30.0; } );\n"
      "connections = [ \"master.OUT -> slave.CAS_SP\", \"slave.OUT -> inner.U\",\n"
      "  \"inner.Y -> slave.PV\", \"inner.Y -> outer.U\", \"outer.Y -> master.PV\",\n"
      "  \"slave.BKCAL_OUT -> bk.IN\", \"to_man.OUT -> mode.IN[0]\", \"back.OUT -> mode.IN[1]\",\n"
      "  \"mode.OUT -> slave.MODE\", \"man.OUT -> slave.MAN_OUT\"%s ];\n",
      bkcal ? ", \"bk.OUT -> master.BKCAL_IN\"" : "");
  return load_ok(cfg);
}

static void test_cascade_master_tracks_a_slave_in_manual(void **state) {
  (void)state;
  double step[2], drift[2], wound[2];
  for (int bk = 0; bk < 2; bk++) {
    fdi_engine *e = cascade_with_manual_slave(bk);
    double before = 0.0, y_before = 0.0;
    drift[bk] = 0.0;
    for (int k = 0; k < 700; k++) {
      fdi_engine_tick(e);
      double bk_in = value_of(e, "bk.OUT"); /* what the master read this scan */
      double mv = value_of(e, "slave.OUT");
      if (bk && k > 200 && k < 500) {
        assert_near(value_of(e, "master.MODE_OUT"), 3.0, 0.0);
        assert_near(value_of(e, "master.OUT"), bk_in, 0.0);
        assert_near(value_of(e, "master.SP_USED"), value_of(e, "outer.Y"), 0.0);
      }
      if (k == 499)
        before = mv, y_before = value_of(e, "outer.Y"), wound[bk] = value_of(e, "master.OUT");
      if (k == 500) step[bk] = fabs(mv - before);
      if (k >= 500 && k < 600) {
        drift[bk] = fmax(drift[bk], fabs(mv - before));
        if (bk) assert_near(value_of(e, "outer.Y"), y_before, 0.5);
      }
      if (k > 500 && bk) assert_near(value_of(e, "master.MODE_OUT"), 1.0, 0.0); /* a scan late */
    }
    fdi_engine_free(e);
  }
  print_message("slave back to CAS after 300 s in MAN: master OUT %.1f without BKCAL (wound up), "
                "%.1f with; valve step on the return %.2f without, %.2g with (within %.2f over "
                "the next 100 s)\n",
                wound[0], wound[1], step[0], step[1], drift[1]);
  assert_true(step[0] > 50.0);
  assert_true(step[1] < 1e-3);
  /* after it, the master regulates the level the MAN episode left still rising: 0.78 measured */
  assert_true(drift[1] < 1.0);
}

/* configs/reactor_cascade.cfg against the single loop of reactor_pfc.cfg on the same
 * disturbance, cooling water 5 K warmer from t = 3600 s: the jacket loop takes most of it out
 * before the reactor sees it. Both reach the 76 degC setpoint; the valve keeps its limits. */
static double reactor_peak(fdi_engine *e, const char *valve) {
  double peak = 0.0, prev = 40.0;
  for (int k = 0; k < 2880; k++) { /* 4 hours at 5 s */
    fdi_engine_tick(e);
    double tr = value_of(e, "reactor.T_REACTOR"), v = value_of(e, valve);
    if (k * 5.0 >= 3600.0) peak = fmax(peak, tr - 76.0);
    assert_true(v >= 0.0 && v <= 100.0);
    assert_true(fabs(v - prev) <= 0.5 * 5.0 + 1e-9);
    prev = v;
  }
  assert_near(value_of(e, "reactor.T_REACTOR"), 76.0, 0.05);
  return peak;
}

static void test_reactor_cascade_rejects_a_jacket_disturbance(void **state) {
  (void)state;
  fdi_engine *e = load_file_ok("configs/reactor_cascade.cfg", NULL);
  double cascade = reactor_peak(e, "slave.OUT");
  fdi_engine_free(e);
  e = load_ok(
      "seed = 3;\n"
      "blocks = ( { name = \"sp\"; type = \"source.step\"; t0 = 600.0; initial = 80.0; final = "
      "76.0; },\n"
      "  { name = \"warm\"; type = \"source.step\"; t0 = 3600.0; final = -10.0; },\n"
      "  { name = \"valve\"; type = \"sum\"; },\n"
      "  { name = \"reactor\"; type = \"plant.jacket_reactor\"; dead_time = 30.0; },\n"
      "  { name = \"sensor\"; type = \"fault.noise\"; sigma = 0.02; },\n"
      "  { name = \"ctl\"; type = \"pfc\"; model = \"second_order\"; K = -0.5; T1 = 120.0;\n"
      "    T2 = 900.0; dead_time = 30.0; cltr = 1200.0; h = 60; mv_min = 0.0; mv_max = 100.0;\n"
      "    mv_rate = 0.5; mv0 = 40.0; pv0 = 80.0; sp = 80.0; } );\n"
      "connections = [ \"reactor.T_MEAS -> sensor.IN\", \"sensor.OUT -> ctl.PV\",\n"
      "  \"sp.OUT -> ctl.SP\", \"ctl.OUT -> valve.IN[0]\", \"warm.OUT -> valve.IN[1]\",\n"
      "  \"valve.OUT -> reactor.VALVE\" ];\n"
      "tasks = ( { name = \"c\"; period = 5.0; blocks = [\"sp\", \"warm\", \"valve\", \"reactor\", "
      "\"sensor\", \"ctl\"]; } );\n");
  double single = reactor_peak(e, "ctl.OUT");
  fdi_engine_free(e);
  print_message("jacket disturbance: reactor up by %.2f K in the single loop, %.2f K in the "
                "cascade\n",
                single, cascade);
  assert_true(cascade < 0.5 * single);
}

/* A dead time of thousands of samples (5 min at a 0.1 s scan): the model output YM is the
 * first-order step response shifted by exactly d samples, and the history costs 8 bytes a
 * sample of the instance's memory, nothing when there is no dead time. */
static void test_long_dead_time_is_sized_from_the_period(void **state) {
  (void)state;
  const char *fmt = "base_tick = 0.1;\n"
                    "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
                    "  { name = \"u\"; type = \"constant\"; value = 1.0; },\n"
                    "  { name = \"c\"; type = \"pfc\"; K = 2.0; T1 = 40.0; dead_time = %s;\n"
                    "    cltr = 60.0; h = 10; mode = \"man\"; mv_min = -10.0; mv_max = 10.0; } );\n"
                    "connections = [ \"pv.OUT -> c.PV\", \"u.OUT -> c.MAN_OUT\" ];\n";
  char cfg[1024];
  snprintf(cfg, sizeof cfg, fmt, "300.0");
  fdi_engine *e = load_ok(cfg);
  const int d = 3000;
  const double a = exp(-0.1 / 40.0);
  for (int k = 0; k < d + 2000; k++) {
    fdi_engine_write(e, ref_of(e, "pv.OUT"), 0.0, FDI_GOOD);
    fdi_engine_tick(e);
    /* MV = 1 from scan 0; ym after n model steps is K (1 - a^n); YM shows it d scans later. */
    double expect = k > d ? 2.0 * (1.0 - pow(a, k - d)) : 0.0;
    if (fabs(value_of(e, "c.YM") - expect) > 1e-9)
      fail_msg("scan %d: YM = %.12g, expected %.12g", k, value_of(e, "c.YM"), expect);
  }
  size_t with = fdi_engine_block_memory(e, fdi_engine_find_block(e, "c"));
  fdi_engine_free(e);
  snprintf(cfg, sizeof cfg, fmt, "0.0");
  e = load_ok(cfg);
  size_t without = fdi_engine_block_memory(e, fdi_engine_find_block(e, "c"));
  fdi_engine_free(e);
  print_message("pfc instance: %zu bytes without dead time, %zu with 3000 samples\n", without,
                with);
  assert_int_equal(with - without, (size_t)d * sizeof(double));
  /* about 3 kB, most of it 33 parameter values of 48 bytes (24 before the transfer-function
   * and state-space models, the polynomial basis and the manual output written live: 2.1 kB);
   * the model's arrays are sized by its order and the basis, 16 doubles for these two states
   * and the step basis */
  assert_true(without < 3200);

  /* Beyond the history's bound the load fails and names the parameter. */
  snprintf(cfg, sizeof cfg, fmt, "1e9");
  const char *msg = load_fails(cfg);
  if (!strstr(msg, "test.cfg:4: block 'c' (pfc): parameter 'dead_time': dead time of 1e+09 s is "
                   "more than 4194304 samples of the 0.1 s period"))
    fail_msg("unexpected message: %s", msg);
}

/* Richalet's own PFC worked example with dead time, saturation and a rate limit
 * (J. Richalet, elem-PFC-3.sce, 2007, in the Scilab source tree at
 * scilab/test/CIRA/apres/): first-order process K = 1, T = 30 s with a 20-sample delay, Ts = 1 s,
 * CLTR = 50 s, h = 1, MV in [-10, 130] moving at most 50 a sample, setpoint 100, +20 output
 * disturbance at sample 201. tests/data/richalet_elem_pfc_3.txt holds the MV and CV his script's
 * loop computes (run in Scilab; provenance in its header) for the matched model and for a model
 * wrong in gain, lag and delay at once. Against the CVODE plant the two agree to the
 * integrator's accuracy, against the exact discrete process to the file's digits; the first
 * moves are checked by hand as well. */
static void test_richalet_worked_example_is_reproduced(void **state) {
  (void)state;
  static const struct {
    const char *name, *model;
  } cases[] = {
      {"nominal", "K = 1.0; T1 = 30.0; dead_time = 20.0;"},
      {"mismatch", "K = 1.3; T1 = 40.0; dead_time = 15.0;"},
  };
  FILE *f = fopen("tests/data/richalet_elem_pfc_3.txt", "r");
  assert_non_null(f);
  static double mv_ref[2][400], cv_ref[2][400];
  int seen[2] = {0, 0};
  char line[256];
  while (fgets(line, sizeof line, f)) {
    char name[16];
    int ii;
    double mv, cv, sm;
    if (line[0] == '#' || sscanf(line, "%15s %d %lf %lf %lf", name, &ii, &mv, &cv, &sm) != 5)
      continue;
    int c = strcmp(name, "nominal") == 0 ? 0 : 1;
    assert_true(ii >= 22 && ii <= 400);
    mv_ref[c][ii - 22] = mv, cv_ref[c][ii - 22] = cv;
    seen[c]++;
  }
  fclose(f);
  assert_int_equal(seen[0], 379);
  assert_int_equal(seen[1], 379);

  /* The process twice: the shipped configs/pfc_richalet.cfg (CVODE's first-order plant with
   * its dead time), and the exact discrete process (a 20-sample delay into a ZOH lag), which
   * must match to the file's digits. */
  static const char *const mismatch[] = {"c.K=1.3", "c.T1=40.0", "c.dead_time=15.0"};
  for (int c = 0; c < 2; c++) {
    for (int pl = 0; pl < 2; pl++) {
      fdi_engine *e;
      if (pl == 0) {
        fdi_load_options opt = {.overrides = c ? mismatch : NULL, .n_overrides = c ? 3 : 0};
        e = load_file_ok("configs/pfc_richalet.cfg", &opt);
      } else {
        char cfg[2048];
        snprintf(cfg, sizeof cfg,
                 "base_tick = 1.0;\n"
                 "blocks = ( { name = \"c\"; type = \"pfc\"; %s cltr = 50.0; h = 1;\n"
                 "    mv_min = -10.0; mv_max = 130.0; mv_rate = 50.0; sp = 100.0; },\n"
                 "  { name = \"dt\"; type = \"delay\"; samples = 20; },\n"
                 "  { name = \"p\"; type = \"lag\"; K = 1.0; T = 30.0; },\n"
                 "  { name = \"load\"; type = \"source.step\"; t0 = 179.0; final = 20.0; },\n"
                 "  { name = \"cv\"; type = \"sum\"; } );\n"
                 "connections = [ \"c.OUT -> dt.IN\", \"dt.OUT -> p.IN\", \"p.OUT -> cv.IN[0]\",\n"
                 "  \"load.OUT -> cv.IN[1]\", \"cv.OUT -> c.PV\" ];\n",
                 cases[c].model);
        e = load_ok(cfg);
      }
      const double tol = pl == 0 ? 1e-6 : 2e-9;
      double worst_mv = 0.0, worst_cv = 0.0, mv_hi = -1e9, prev = 0.0, jump = 0.0;
      for (int k = 0; k < 379; k++) {
        fdi_engine_tick(e);
        double mv = value_of(e, "c.OUT"), cv = value_of(e, "cv.OUT");
        worst_mv = fmax(worst_mv, fabs(mv - mv_ref[c][k]));
        worst_cv = fmax(worst_cv, fabs(cv - cv_ref[c][k]));
        mv_hi = fmax(mv_hi, mv);
        jump = fmax(jump, fabs(mv - prev));
        prev = mv;
      }
      fdi_engine_free(e);
      print_message("Richalet elem-PFC-3, %s model, %s plant: worst |MV - printed| %.2g, "
                    "|CV - printed| %.2g\n",
                    cases[c].name, pl ? "discrete" : "CVODE", worst_mv, worst_cv);
      assert_true(worst_mv < tol);
      assert_true(worst_cv < tol);
      /* The example runs into the MV limit and the rate limit. */
      assert_near(mv_hi, 130.0, 1e-12);
      assert_near(jump, 50.0, 1e-12);
    }
  }
  /* By hand, nominal: MV = [(1 - e^(-3/50)) (100 - CV') + (1 - e^(-1/30)) ym] / (1 - e^(-1/30))
   * asks 177.6 at the first sample; the rate limit gives 50, then 100, then the limit 130. */
  double lh = 1.0 - exp(-3.0 / 50.0), bh = 1.0 - exp(-1.0 / 30.0);
  static const char *const free_mv[] = {"c.mv_rate=0.0", "c.mv_max=1000.0"};
  fdi_load_options unconstrained = {.overrides = free_mv, .n_overrides = 2};
  fdi_engine *e = load_file_ok("configs/pfc_richalet.cfg", &unconstrained);
  fdi_engine_tick(e);
  assert_near(value_of(e, "c.OUT"), 100.0 * lh / bh, 1e-9); /* 177.6, without the limits */
  fdi_engine_free(e);
  assert_near(mv_ref[0][0], 50.0, 1e-9);
  assert_near(mv_ref[0][1], 100.0, 1e-9);
  assert_near(mv_ref[0][2], 130.0, 1e-9);
  /* After the +20 load the matched loop settles where the process needs MV = 80. */
  assert_near(mv_ref[0][378], 80.0, 1e-3);
  assert_near(cv_ref[0][378], 100.0, 1e-3);
}

/* A model given as a transfer function in q^-1 at the task period: the first-order model
 * written as K (1 - a) q^-1 / (1 - a q^-1) runs as `first_order` does (1e-12 at every scan);
 * a third-order one against its own difference equation, the free and the step response over h
 * simulated by it (not by the block's state space); the same model as a state space in another
 * realisation (controllable canonical form) gives the same MV. */
static void test_transfer_and_state_space_models(void **state) {
  (void)state;
  const double a = exp(-0.5 / 10.0);
  char tf[256];
  snprintf(tf, sizeof tf,
           "model = \"transfer\"; num = [%.17g]; den = [1.0, %.17g]; cltr = 15.0; h = 2; "
           "mv_min = -100.0; mv_max = 100.0;",
           2.0 * (1.0 - a), -a);
  fdi_engine *ref = loop(MATCHED, "K = 2.0; T = 10.0;", "", ", \"c.OUT -> p.U\"");
  fdi_engine *e = loop(tf, "K = 2.0; T = 10.0;", "", ", \"c.OUT -> p.U\"");
  for (int k = 0; k < 80; k++) {
    fdi_engine_tick(ref), fdi_engine_tick(e);
    assert_near(value_of(e, "c.OUT"), value_of(ref, "c.OUT"), 1e-12);
  }
  fdi_engine_free(ref), fdi_engine_free(e);

  /* third order: y(k) = b1 u(k-1) + b2 u(k-2) + b3 u(k-3) - a1 y(k-1) - a2 y(k-2) - a3 y(k-3) */
  const double b[3] = {0.05, 0.03, 0.01}, den[3] = {-1.6, 0.85, -0.2};
  const int h = 5;
  const double beta_h = pow(exp(-0.5 / (12.0 / 3.0)), h);
  const char *forms[2] = {
      "model = \"transfer\"; num = [0.05, 0.03, 0.01]; den = [1.0, -1.6, 0.85, -0.2];",
      /* controllable canonical form of the same transfer function */
      "model = \"state_space\"; A = [1.6, -0.85, 0.2, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];"
      " B = [1.0, 0.0, 0.0]; C = [0.05, 0.03, 0.01];"};
  double first[60];
  for (int f = 0; f < 2; f++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.5;\n"
             "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
             "  { name = \"c\"; type = \"pfc\"; %s cltr = 12.0; h = %d; sp = 2.0; mv_min = -1e6;"
             " mv_max = 1e6; } );\n"
             "connections = [ \"pv.OUT -> c.PV\" ];\n",
             forms[f], h);
    e = load_ok(cfg);
    double u[64] = {0}, y[64] = {0}; /* histories, index 3 + k is scan k */
    for (int k = 0; k < 60; k++) {
      double pv = 0.5 * sin(0.2 * k);
      fdi_engine_write(e, ref_of(e, "pv.OUT"), pv, FDI_GOOD);
      fdi_engine_tick(e);
      /* the model's output now: y(k) from the past */
      int n = 3 + k;
      y[n] = b[0] * u[n - 1] + b[1] * u[n - 2] + b[2] * u[n - 3] - den[0] * y[n - 1] -
             den[1] * y[n - 2] - den[2] * y[n - 3];
      /* free response (u = 0 from now) and unit-step response from rest, h samples on */
      double fu[16], fy[16], su[16] = {0}, sy[16] = {0};
      for (int i = 0; i < 3; i++) fu[i] = u[n - 3 + i], fy[i] = y[n - 3 + i];
      fy[3] = y[n];
      for (int i = 3; i < 3 + h; i++) {
        fu[i] = 0.0, su[i] = 1.0;
        fy[i + 1] = b[0] * fu[i] + b[1] * fu[i - 1] + b[2] * fu[i - 2] - den[0] * fy[i] -
                    den[1] * fy[i - 1] - den[2] * fy[i - 2];
        sy[i + 1] = b[0] * su[i] + b[1] * su[i - 1] + b[2] * su[i - 2] - den[0] * sy[i] -
                    den[1] * sy[i - 1] - den[2] * sy[i - 2];
      }
      double mv = ((1.0 - beta_h) * (2.0 - pv) + y[n] - fy[3 + h]) / sy[3 + h];
      assert_near(value_of(e, "c.OUT"), mv, 1e-9 * fmax(1.0, fabs(mv)));
      if (f == 0)
        first[k] = mv;
      else
        assert_near(value_of(e, "c.OUT"), first[k], 1e-9 * fmax(1.0, fabs(mv)));
      u[n] = mv;
    }
    fdi_engine_free(e);
  }
}

/* Richalet's polynomial basis: with the step basis a setpoint ramp is followed with a constant
 * lag; with the step and ramp basis (coincidence points h and h2) the lag goes to zero, on the
 * matched first-order CVODE plant. */
static void test_ramp_basis_follows_a_ramp_setpoint_without_lag(void **state) {
  (void)state;
  double lag[2];
  for (int basis = 0; basis < 2; basis++) {
    char cfg[2048];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.5;\n"
             "blocks = ( { name = \"sp\"; type = \"source.ramp\"; t0 = 5.0; slope = 0.05; },\n"
             "  { name = \"c\"; type = \"pfc\"; K = 2.0; T1 = 10.0; cltr = 15.0; h = 3; %s "
             "mv_min = -100.0; mv_max = 100.0; },\n"
             "  { name = \"p\"; type = \"plant.first_order\"; rtol = 1e-11; atol = 1e-13; "
             "K = 2.0; T = 10.0; } );\n"
             "connections = [ \"sp.OUT -> c.SP\", \"p.Y -> c.PV\", \"c.OUT -> p.U\" ];\n",
             basis ? "basis = \"ramp\"; h2 = 8;" : "");
    fdi_engine *e = load_ok(cfg);
    for (int k = 0; k < 600; k++) fdi_engine_tick(e); /* 300 s: 20 tau_ref */
    lag[basis] = value_of(e, "c.SP_USED") - value_of(e, "p.Y");
    fdi_engine_free(e);
  }
  print_message("ramp setpoint 0.05/s: lag %.3g with the step basis, %.3g with the ramp basis\n",
                lag[0], lag[1]);
  assert_true(lag[0] > 0.1);        /* about tau_ref times the slope */
  assert_true(fabs(lag[1]) < 1e-6); /* none */
}

/* The parabola basis (step, ramp and parabola, coincidence points h, h2, h3) on a parabolic
 * setpoint SP = 0.0005 (t - 5)^2 (0.001/s^2), the matched first-order plant: the step basis's
 * lag grows with the setpoint's slope (about tau_ref times it), the ramp basis's settles to a
 * constant (the extrapolation misses the curvature by the same amount every scan), the parabola
 * basis's goes to zero. */
static void test_parabola_basis_follows_a_parabolic_setpoint_without_lag(void **state) {
  (void)state;
  static const char *const bases[3] = {"", "basis = \"ramp\"; h2 = 8;",
                                       "basis = \"parabola\"; h2 = 8; h3 = 14;"};
  double lag[3][2];
  for (int b = 0; b < 3; b++) {
    char cfg[2048];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.5;\n"
             "blocks = ( { name = \"r\"; type = \"source.ramp\"; t0 = 5.0; slope = 1.0; },\n"
             "  { name = \"sq\"; type = \"product\"; },\n"
             "  { name = \"sp\"; type = \"gain\"; k = 0.0005; },\n"
             "  { name = \"c\"; type = \"pfc\"; K = 2.0; T1 = 10.0; cltr = 15.0; h = 3; %s "
             "mv_min = -100.0; mv_max = 100.0; },\n"
             "  { name = \"p\"; type = \"plant.first_order\"; rtol = 1e-11; atol = 1e-13; "
             "K = 2.0; T = 10.0; } );\n"
             "connections = [ \"r.OUT -> sq.IN[0]\", \"r.OUT -> sq.IN[1]\", \"sq.OUT -> sp.IN\","
             " \"sp.OUT -> c.SP\", \"p.Y -> c.PV\", \"c.OUT -> p.U\" ];\n",
             bases[b]);
    fdi_engine *e = load_ok(cfg);
    for (int k = 0; k < 600; k++) {
      fdi_engine_tick(e);
      if (k == 399 || k == 599) /* 200 and 300 s */
        lag[b][k == 599] = value_of(e, "c.SP_USED") - value_of(e, "p.Y");
    }
    fdi_engine_free(e);
  }
  print_message("parabolic setpoint, lag at 200 s and 300 s: step %.4g, %.4g; ramp %.4g, %.4g;"
                " parabola %.3g, %.3g\n",
                lag[0][0], lag[0][1], lag[1][0], lag[1][1], lag[2][0], lag[2][1]);
  /* the step basis: the lag grows with the slope 0.001 (t - 5), by about tau_ref = 5 s times
   * its growth of 0.1 from 200 to 300 s (measured 5.5 s) */
  double per_slope = (lag[0][1] - lag[0][0]) / 0.1;
  assert_true(per_slope > 4.0 && per_slope < 6.5);
  /* the ramp basis: a constant lag, smaller */
  assert_true(lag[1][1] > 1e-3 && lag[1][1] < lag[0][1] / 10);
  assert_near(lag[1][1], lag[1][0], 1e-7);
  /* the parabola basis: none */
  assert_true(fabs(lag[2][0]) < 1e-6 && fabs(lag[2][1]) < 1e-6);
}

static void test_general_models_refuse_bad_parameters_by_name(void **state) {
  (void)state;
  static const char *const bad[][2] = {
      {"model = \"transfer\"; num = [1.0]; den = [2.0, -0.5];", "'den': must start with 1"},
      {"model = \"transfer\"; num = [1.0]; den = [1.0, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, "
       "0.1];",
       "'den': gives a model of order 9"},
      {"model = \"transfer\"; num = [0.0]; den = [1.0, -0.5];", "'num': is zero"},
      {"model = \"state_space\"; A = [0.5, 0.0, 0.0, 0.5]; B = [1.0, 0.0]; C = [1.0];",
       "'C': has 1 elements"},
      {"K = 2.0; T1 = 10.0; basis = \"ramp\"; h2 = 2;", "'h2': equals h"},
      {"K = 2.0; T1 = 10.0; basis = \"parabola\"; h2 = 5; h3 = 5;", "'h3': is 5, as h or h2"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.5;\nblocks = ( { name = \"pv\"; type = \"input\"; },\n"
             "  { name = \"c\"; type = \"pfc\"; %s cltr = 10.0; h = 2; } );\n"
             "connections = [ \"pv.OUT -> c.PV\" ];\n",
             bad[i][0]);
    const char *msg = load_fails(cfg);
    if (!strstr(msg, bad[i][1]) || !strstr(msg, "block 'c' (pfc)"))
      fail_msg("%s: expected '%s' in: %s", bad[i][0], bad[i][1], msg);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_control_law_matches_the_closed_form),
      cmocka_unit_test(test_reference_by_tau_ref_or_cltr),
      cmocka_unit_test(test_other_models_against_forward_simulation),
      cmocka_unit_test(test_integrating_model_closed_loop_pole),
      cmocka_unit_test(test_closed_loop_follows_the_reference_trajectory),
      cmocka_unit_test(test_no_offset_after_a_load_step_or_with_gain_mismatch),
      cmocka_unit_test(test_mv_respects_limits_and_rate_without_windup),
      cmocka_unit_test(test_man_to_auto_is_bumpless),
      cmocka_unit_test(test_bad_pv_holds_or_drops_to_manual),
      cmocka_unit_test(test_auto_to_man_holds_the_output),
      cmocka_unit_test(test_cas_uses_the_remote_setpoint_and_sheds_when_it_is_bad),
      cmocka_unit_test(test_measured_disturbance_feedforward_cancels_it),
      cmocka_unit_test(test_bkcal_out_is_the_setpoint_the_applied_output_answers),
      cmocka_unit_test(test_bkcal_out_of_the_polynomial_bases),
      cmocka_unit_test(test_cascade_back_calculation_stops_the_master_winding_up),
      cmocka_unit_test(test_cascade_master_tracks_a_slave_in_manual),
      cmocka_unit_test(test_reactor_cascade_rejects_a_jacket_disturbance),
      cmocka_unit_test(test_dead_time_correction_is_needed),
      cmocka_unit_test(test_long_dead_time_is_sized_from_the_period),
      cmocka_unit_test(test_richalet_worked_example_is_reproduced),
      cmocka_unit_test(test_transfer_and_state_space_models),
      cmocka_unit_test(test_ramp_basis_follows_a_ramp_setpoint_without_lag),
      cmocka_unit_test(test_parabola_basis_follows_a_parabolic_setpoint_without_lag),
      cmocka_unit_test(test_general_models_refuse_bad_parameters_by_name),
  };
  return cmocka_run_group_tests_name("pfc", tests, NULL, NULL);
}
