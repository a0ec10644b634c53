/* test_pid.c - the pid block against closed forms: a PI loop's step response on a first-order
 * plant against the continuous solution (and its first-order convergence in the period), the
 * filtered derivative against its exact recursion, the two forms against each other, the
 * anti-windup fixed point of back-calculation, bumpless mode changes and tracking, a bad PV. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

/* A loop: pid c (parameters ctl) on plant.first_order p (K, T), base tick ts, extra blocks and
 * connections appended. */
static fdi_engine *loop_of(double ts, const char *ctl, const char *plant, const char *blocks,
                           const char *conns) {
  char cfg[4096];
  snprintf(cfg, sizeof cfg,
           "base_tick = %.17g;\n"
           "blocks = ( { name = \"c\"; type = \"pid\"; %s },\n"
           "  { name = \"p\"; type = \"plant.first_order\"; rtol = 1e-11; atol = 1e-13; %s }%s );\n"
           "connections = [ \"p.Y -> c.PV\", \"c.OUT -> p.U\"%s ];\n",
           ts, ctl, plant, blocks ? blocks : "", conns ? conns : "");
  return load_ok(cfg);
}

/* PI with Ti = T on K / (T s + 1): the continuous loop is first order, y = 1 - exp(-t Kc K / T)
 * for a unit setpoint step. Sampling adds an error of first order in the period. */
static double pi_loop_error(double ts) {
  fdi_engine *e = loop_of(ts, "K = 0.5; Ti = 10.0; sp = 1.0; out_min = -100.0; out_max = 100.0;",
                          "K = 2.0; T = 10.0;", NULL, NULL);
  double worst = 0.0;
  int n = (int)lround(40.0 / ts);
  for (int k = 0; k < n; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double t = fdi_engine_time(e); /* p.Y is now the output at t */
    worst = fmax(worst, fabs(value_of(e, "p.Y") - (1.0 - exp(-t * 0.5 * 2.0 / 10.0))));
  }
  fdi_engine_free(e);
  return worst;
}

static void test_pi_loop_step_response_is_the_continuous_one(void **state) {
  (void)state;
  double coarse = pi_loop_error(0.1), fine = pi_loop_error(0.01);
  print_message("PI loop against 1 - exp(-t / 10): worst %.3g at Ts 0.1 s, %.3g at 0.01 s\n",
                coarse, fine);
  assert_true(fine < 1.2e-3);
  /* first order in Ts: ten times the period, ten times the error */
  assert_true(coarse / fine > 8.0 && coarse / fine < 12.0);
}

/* The two forms are one law: isa K, Ti, Td and parallel K, K / Ti, K Td give the same OUT. */
static void test_isa_and_parallel_forms_agree(void **state) {
  (void)state;
  const char *forms[2] = {"form = \"isa\"; K = 2.0; Ti = 5.0; Td = 1.0; N = 8.0; b = 0.7; c = "
                          "0.2; sp = 1.0; out_min = -50.0; out_max = 50.0;",
                          "form = \"parallel\"; K = 2.0; Ki = 0.4; Kd = 2.0; N = 8.0; b = 0.7; "
                          "c = 0.2; sp = 1.0; out_min = -50.0; out_max = 50.0;"};
  fdi_engine *e[2];
  for (int i = 0; i < 2; i++) e[i] = loop_of(0.1, forms[i], "K = 1.0; T = 4.0;", NULL, NULL);
  double worst = 0.0, moved = 0.0;
  for (int k = 0; k < 600; k++)
    for (int i = 0; i < 2; i++) {
      assert_int_equal(fdi_engine_tick(e[i]), FDI_OK);
      if (i) {
        double a = value_of(e[0], "c.OUT"), b = value_of(e[1], "c.OUT");
        worst = fmax(worst, fabs(a - b)), moved = fmax(moved, fabs(a));
      }
    }
  assert_true(worst < 1e-12 * fmax(moved, 1.0));
  assert_true(moved > 1.0);
  for (int i = 0; i < 2; i++) fdi_engine_free(e[i]);
}

/* Open loop, PV a ramp of slope r from a written input: with the derivative on PV (c = 0),
 * D(k) = ad D(k-1) - bd r Ts gives D = -kd r (1 - ad^k) exactly; a setpoint step then moves OUT
 * by K b dSP alone (no derivative kick), and with c = 1 by K b dSP + kd / (Tf + Ts) dSP. */
static void test_filtered_derivative_on_pv_and_the_setpoint_kick(void **state) {
  (void)state;
  for (int c = 0; c <= 1; c++) {
    char cfg[2048];
    snprintf(
        cfg, sizeof cfg,
        "base_tick = 0.1;\n"
        "blocks = ( { name = \"pv\"; type = \"input\"; }, { name = \"sp\"; type = \"input\"; },\n"
        "  { name = \"c\"; type = \"pid\"; K = 1.5; Td = 2.0; N = 10.0; c = %d.0; out0 = 5.0;"
        "    out_min = -1000.0; out_max = 1000.0; } );\n"
        "connections = [ \"pv.OUT -> c.PV\", \"sp.OUT -> c.SP\" ];\n",
        c);
    fdi_engine *e = load_ok(cfg);
    fdi_ref pv = ref_of(e, "pv.OUT"), sp = ref_of(e, "sp.OUT");
    const double r = 0.3, Ts = 0.1, kd = 1.5 * 2.0, Tf = 0.2, ad = Tf / (Tf + Ts);
    double bias = 0.0;
    for (int k = 0; k < 50; k++) {
      fdi_engine_write(e, pv, r * Ts * k, FDI_GOOD);
      fdi_engine_write(e, sp, 0.0, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      double P = 1.5 * (0.0 - r * Ts * k), out = value_of(e, "c.OUT");
      if (k == 0) {
        assert_near(out, 5.0 + P, 1e-12); /* the integral starts at out0 */
        bias = out - P;
        continue;
      }
      assert_near(out, bias + P - kd * r * (1.0 - pow(ad, k)), 1e-12);
    }
    double before = value_of(e, "c.OUT");
    fdi_engine_write(e, pv, r * Ts * 49, FDI_GOOD); /* PV stops; SP steps by 2 */
    fdi_engine_write(e, sp, 2.0, FDI_GOOD);
    double D_before = before - bias - 1.5 * (0.0 - r * Ts * 49);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double kick = c ? kd / (Tf + Ts) * 2.0 : 0.0;
    assert_near(value_of(e, "c.OUT") - before, 1.5 * 2.0 + (ad - 1.0) * D_before + kick, 1e-12);
    fdi_engine_free(e);
  }
}

/* Back-calculation's fixed point: with the output held at out_max by a constant error e, the
 * integral settles where I = out_max - P + Tt ki e, so that when the error vanishes OUT starts
 * from out_max - P + Tt ki e (here 0.2), not from a wound-up integral (none: pinned at out_max) nor
 * where the saturation began (conditional: the integral frozen there, OUT at its low limit). */
static void test_antiwindup_fixed_point_and_conditional_integration(void **state) {
  (void)state;
  static const struct {
    const char *aw;
    double want;
  } cases[] = {{"back_calculation", 0.2}, {"conditional", 0.0}, {"none", 1.2}};
  for (int i = 0; i < 3; i++) {
    char cfg[2048];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.1;\n"
             "blocks = ( { name = \"pv\"; type = \"constant\"; value = 0.0; },\n"
             "  { name = \"sp\"; type = \"input\"; },\n"
             "  { name = \"c\"; type = \"pid\"; K = 2.0; Ti = 10.0; Tt = 5.0; antiwindup = \"%s\";"
             "    out_min = 0.0; out_max = 1.2; } );\n"
             "connections = [ \"pv.OUT -> c.PV\", \"sp.OUT -> c.SP\" ];\n",
             cases[i].aw);
    fdi_engine *e = load_ok(cfg);
    fdi_ref sp = ref_of(e, "sp.OUT");
    for (int k = 0; k < 3000; k++) { /* 300 s at e = 1: saturated from 6 s on */
      fdi_engine_write(e, sp, 1.0, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
    }
    assert_near(value_of(e, "c.OUT"), 1.2, 0.0);
    assert_near(value_of(e, "c.LIMITED"), 1.0, 0.0);
    fdi_engine_write(e, sp, 0.0, FDI_GOOD); /* e = 0, P = 0: OUT is the integral */
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    print_message("%s: OUT %.12g after the saturation\n", cases[i].aw, value_of(e, "c.OUT"));
    assert_near(value_of(e, "c.OUT"), cases[i].want, 1e-9);
    fdi_engine_free(e);
  }
}

/* The same in closed loop: a setpoint step that saturates OUT for long; the overshoot without
 * anti-windup is several times that with back-calculation or conditional integration. */
static double overshoot(const char *aw) {
  char ctl[512];
  snprintf(ctl, sizeof ctl,
           "K = 4.0; Ti = 5.0; sp = 1.0; out_min = 0.0; out_max = 1.1; antiwindup = \"%s\";", aw);
  fdi_engine *e = loop_of(0.1, ctl, "K = 1.0; T = 10.0;", NULL, NULL);
  double peak = 0.0;
  for (int k = 0; k < 3000; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    peak = fmax(peak, value_of(e, "p.Y"));
  }
  assert_near(value_of(e, "p.Y"), 1.0, 1e-6); /* no offset in the end */
  fdi_engine_free(e);
  return peak - 1.0;
}

static void test_antiwindup_limits_the_overshoot_after_saturation(void **state) {
  (void)state;
  double none = overshoot("none"), back = overshoot("back_calculation"),
         cond = overshoot("conditional");
  print_message("overshoot: none %.4f, back-calculation %.4f, conditional %.4f\n", none, back,
                cond);
  assert_true(none > 0.05);
  assert_true(back < none / 3.0);
  assert_true(cond < none / 3.0);
}

/* Every mode change is bumpless: a settled loop goes AUTO -> MAN (OUT held) -> AUTO (the local SP
 * took the PV) -> output tracking -> AUTO; at each change OUT moves by less than 1e-6 (of 3). Then
 * a cascade: the master follows its slave's setpoint while the slave is in AUTO (IMAN), and the
 * slave's switch to CAS moves nothing (shedding on a BAD remote setpoint is loop_mode's, tested
 * with pfc in test_pfc.c). */
static void test_mode_changes_are_bumpless(void **state) {
  (void)state;
  fdi_engine *e =
      loop_of(0.1, "K = 1.0; Ti = 4.0; Td = 0.5; sp = 2.0; out_max = 10.0;", "K = 1.0; T = 5.0;",
              ",\n  { name = \"mode\"; type = \"input\"; initial = 1.0; },\n"
              "  { name = \"trk\"; type = \"input\"; },\n"
              "  { name = \"trkv\"; type = \"constant\"; value = 3.0; }",
              ", \"mode.OUT -> c.MODE\", \"trk.OUT -> c.TRK_IN\", \"trkv.OUT -> "
              "c.TRK_VAL\"");
  fdi_ref mode = ref_of(e, "mode.OUT"), trk = ref_of(e, "trk.OUT");
  static const struct {
    double mode, trk;
    int scans;
  } seq[] = {{1, 0, 600}, {0, 0, 300}, {1, 0, 300}, {1, 1, 300}, {1, 0, 1500}};
  double prev = NAN;
  for (size_t i = 0; i < sizeof seq / sizeof seq[0]; i++)
    for (int k = 0; k < seq[i].scans; k++) {
      fdi_engine_write(e, mode, seq[i].mode, FDI_GOOD);
      fdi_engine_write(e, trk, seq[i].trk, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      double out = value_of(e, "c.OUT");
      if (k == 0 && i > 0 && seq[i].trk == seq[i - 1].trk) {
        if (fabs(out - prev) > 1e-6) /* the PV's own motion over one scan, 5 time constants on */
          fail_msg("change %zu (mode %g): OUT jumped by %g", i, seq[i].mode, out - prev);
      }
      if (k == 0 && i == 3) assert_near(out, 3.0, 0.0); /* tracking: TRK_VAL */
      /* released: the law goes on from 3 (a bump would be K (SP - PV) = 1) */
      if (k == 0 && i == 4) assert_near(out, 3.0, 1e-4);
      prev = out;
    }
  assert_near(value_of(e, "p.Y"), value_of(e, "c.SP_USED"), 1e-6);
  fdi_engine_free(e);

  /* A cascade: master m on the slow plant p2, slave c on p; the slave's BKCAL_OUT reaches the
   * master's BKCAL_IN through a unit delay. The master keeps its own setpoint while it tracks
   * (pv_tracking off), so that it then drives the cascade there. */
  char cfg[4096];
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.1;\n"
           "blocks = ( { name = \"c\"; type = \"pid\"; K = 2.0; Ti = 2.0; sp = 1.0; out_max = "
           "100.0; },\n"
           "  { name = \"p\"; type = \"plant.first_order\"; K = 1.0; T = 2.0; },\n"
           "  { name = \"p2\"; type = \"plant.first_order\"; K = 1.0; T = 20.0; },\n"
           "  { name = \"m\"; type = \"pid\"; K = 1.0; Ti = 20.0; sp = 3.0; out_min = -100.0;"
           "    out_max = 100.0; pv_tracking = false; },\n"
           "  { name = \"bk\"; type = \"delay\"; },\n"
           "  { name = \"cm\"; type = \"input\"; initial = 1.0; } );\n"
           "connections = [ \"p.Y -> c.PV\", \"c.OUT -> p.U\", \"p.Y -> p2.U\", \"p2.Y -> m.PV\","
           " \"m.OUT -> c.CAS_SP\", \"c.BKCAL_OUT -> bk.IN\", \"bk.OUT -> m.BKCAL_IN\","
           " \"cm.OUT -> c.MODE\" ];\n");
  e = load_ok(cfg);
  fdi_ref cm = ref_of(e, "cm.OUT");
  for (int k = 0; k < 800; k++) { /* slave in AUTO on sp 1: the master tracks it (IMAN) */
    fdi_engine_write(e, cm, 1.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
  }
  assert_near(value_of(e, "m.MODE_OUT"), 3.0, 0.0);
  assert_near(value_of(e, "m.OUT"), 1.0, 1e-9);
  double out = value_of(e, "c.OUT"), mout = value_of(e, "m.OUT");
  fdi_engine_write(e, cm, 2.0, FDI_GOOD); /* the slave to CAS */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "c.MODE_OUT"), 2.0, 0.0);
  assert_near(value_of(e, "c.OUT"), out, 1e-9);
  assert_near(value_of(e, "c.SP_USED"), mout, 1e-9);
  for (int k = 0; k < 6000; k++) { /* the master now drives the cascade to its sp 3 */
    fdi_engine_write(e, cm, 2.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
  }
  assert_near(value_of(e, "m.MODE_OUT"), 1.0, 0.0);
  assert_near(value_of(e, "p2.Y"), 3.0, 1e-3);
  fdi_engine_free(e);
}

/* MAN -> AUTO with the SP input wired (2, the parameter sp 5): with pv_tracking the SP in MAN is
 * the PV, without it the wired SP; either way OUT goes on from the MAN value (it bumped by 3.7
 * before: MAN held the integral against the parameter). */
static void test_man_to_auto_with_a_wired_setpoint_is_bumpless(void **state) {
  (void)state;
  for (int tracking = 0; tracking < 2; tracking++) {
    char ctl[256];
    snprintf(ctl, sizeof ctl,
             "K = 1.5; Ti = 4.0; Td = 0.5; sp = 5.0; out_max = 10.0; "
             "pv_tracking = %s;",
             tracking ? "true" : "false");
    fdi_engine *e = loop_of(0.1, ctl, "K = 1.0; T = 5.0;",
                            ",\n  { name = \"mode\"; type = \"input\"; initial = 1.0; },\n"
                            "  { name = \"spw\"; type = \"constant\"; value = 2.0; },\n"
                            "  { name = \"man\"; type = \"input\"; initial = 1.0; }",
                            ", \"mode.OUT -> c.MODE\", \"spw.OUT -> c.SP\", \"man.OUT -> "
                            "c.MAN_OUT\"");
    fdi_ref mode = ref_of(e, "mode.OUT"), man = ref_of(e, "man.OUT");
    double last_man = NAN;
    for (int k = 0; k < 1200; k++) {
      int in_man = k >= 300 && k < 600;
      fdi_engine_write(e, mode, in_man ? 0.0 : 1.0, FDI_GOOD);
      fdi_engine_write(e, man, 1.0, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      double out = value_of(e, "c.OUT");
      if (in_man) {
        assert_near(out, 1.0, 0.0); /* MAN_OUT */
        /* the SP in use: the PV with tracking, else the wired one AUTO will take */
        assert_near(value_of(e, "c.SP_USED"), tracking ? value_of(e, "p.Y") : 2.0, 1e-12);
        last_man = out;
      }
      if (k == 600) {
        if (fabs(out - last_man) > 1e-9)
          fail_msg("pv_tracking %d: OUT jumped by %g at the return to AUTO", tracking,
                   out - last_man);
        assert_near(value_of(e, "c.SP_USED"), 2.0, 0.0);
      }
    }
    assert_near(value_of(e, "p.Y"), 2.0, 1e-4); /* and it then drives PV to the wired SP */
    fdi_engine_free(e);
  }
}

/* A BAD PV holds OUT (UNCERTAIN) and freezes the state; a NaN marked GOOD likewise; when the PV
 * returns the law resumes from the held OUT. With bad_pv = manual the block drops to MAN. */
static void test_bad_pv_holds_then_resumes_without_a_bump(void **state) {
  (void)state;
  for (int manual = 0; manual <= 1; manual++) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "base_tick = 0.1;\n"
             "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
             "  { name = \"c\"; type = \"pid\"; K = 1.0; Ti = 2.0; Td = 0.3; sp = 1.0; out_max = "
             "10.0; bad_pv = \"%s\"; } );\n"
             "connections = [ \"pv.OUT -> c.PV\" ];\n",
             manual ? "manual" : "hold");
    fdi_engine *e = load_ok(cfg);
    fdi_ref pv = ref_of(e, "pv.OUT");
    for (int k = 0; k < 20; k++) {
      fdi_engine_write(e, pv, 0.5, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
    }
    double held = value_of(e, "c.OUT");
    for (int k = 0; k < 10; k++) {
      fdi_engine_write(e, pv, k % 2 ? NAN : 1e300, k % 2 ? FDI_GOOD : FDI_BAD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      fdi_signal o = fdi_engine_read(e, ref_of(e, "c.OUT"));
      assert_near(o.v, held, 0.0);
      assert_int_equal(o.q, FDI_UNCERTAIN);
      assert_int_equal(fdi_engine_read(e, ref_of(e, "c.ERR")).q, FDI_BAD);
    }
    if (manual) assert_near(value_of(e, "c.MODE_OUT"), 0.0, 0.0);
    fdi_engine_write(e, pv, 0.6, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    fdi_signal o = fdi_engine_read(e, ref_of(e, "c.OUT"));
    assert_true(isfinite(o.v));
    if (!manual) {
      assert_near(o.v, held, 1e-12); /* resumes from the held OUT */
      assert_int_equal(o.q, FDI_GOOD);
      fdi_engine_write(e, pv, 0.6, FDI_GOOD);
      assert_int_equal(fdi_engine_tick(e), FDI_OK); /* and integrates on: e = 0.4 */
      assert_near(value_of(e, "c.OUT") - held, 1.0 * 0.1 / 2.0 * 0.4, 1e-12);
    }
    fdi_engine_free(e);
  }
}

/* Feedforward and the rate limit: an FF step moves OUT by ff_gain x dFF in the same scan; a
 * setpoint step that asks for a large move is taken at out_rate per second. */
static void test_feedforward_and_rate_limit(void **state) {
  (void)state;
  fdi_engine *e = load_ok("base_tick = 0.5;\n"
                          "blocks = ( { name = \"pv\"; type = \"constant\"; value = 1.0; },\n"
                          "  { name = \"ff\"; type = \"input\"; }, { name = \"sp\"; type = "
                          "\"input\"; initial = 1.0; },\n"
                          "  { name = \"c\"; type = \"pid\"; K = 3.0; ff_gain = -0.5; out0 = 50.0;"
                          "    out_rate = 2.0; } );\n"
                          "connections = [ \"pv.OUT -> c.PV\", \"ff.OUT -> c.FF\", \"sp.OUT -> "
                          "c.SP\" ];\n");
  fdi_ref ff = ref_of(e, "ff.OUT"), sp = ref_of(e, "sp.OUT");
  fdi_engine_write(e, ff, 0.0, FDI_GOOD);
  fdi_engine_write(e, sp, 1.0, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "c.OUT"), 50.0, 1e-12);
  fdi_engine_write(e, ff, 1.0, FDI_GOOD);
  fdi_engine_write(e, sp, 1.0, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "c.OUT"), 49.5, 1e-12);
  for (int k = 1; k <= 5; k++) { /* +10 asked (K x 3.33): 1 a scan at 2 / s and 0.5 s */
    fdi_engine_write(e, ff, 1.0, FDI_GOOD);
    fdi_engine_write(e, sp, 1.0 + 10.0 / 3.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_near(value_of(e, "c.OUT"), 49.5 + k, 1e-9);
  }
  fdi_engine_free(e);
}

static void test_parameter_errors_are_named(void **state) {
  (void)state;
  static const struct {
    const char *params, *message;
  } bad[] = {
      {"Ki = 1.0;", "'Ki': Ki and Kd belong to the parallel form"},
      {"form = \"parallel\"; Ti = 3.0;", "'Ti': Ti and Td belong to the isa form"},
      {"K = 0.0;", "no action"},
      {"form = \"parallel\"; K = 0.0; Kd = 1.0;", "'Tf': a derivative without proportional"},
      {"form = \"parallel\"; K = 0.0; Ki = 1.0;", "'Tt': an integral without proportional"},
      {"out0 = 200.0;", "'out0': out0 = 200 is outside"},
      {"out_min = 5.0; out_max = 5.0;", "'out_max': out_max must exceed out_min"},
      {"pv_lo = 5.0; pv_hi = 1.0;", "'pv_hi': pv_hi must exceed pv_lo"},
      {"pv_lo = 0.0; pv_hi = 10.0; sp_lo = 8.0; sp_hi = 2.0;", "'sp_hi': sp_hi must exceed sp_lo"},
      /* sp_hi left infinite takes pv_hi = 10: below sp_lo = 20 */
      {"pv_lo = 0.0; pv_hi = 10.0; sp_lo = 20.0;", "'sp_hi': sp_hi must exceed sp_lo"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char cfg[512];
    snprintf(cfg, sizeof cfg,
             "base_tick = 1.0; blocks = ( { name = \"pv\"; type = \"constant\"; value = 1.0; },"
             " { name = \"ctl\"; type = \"pid\"; %s } ); connections = [ \"pv.OUT -> ctl.PV\" ];",
             bad[i].params);
    const char *msg = load_fails(cfg);
    if (!strstr(msg, bad[i].message) || !strstr(msg, "ctl"))
      fail_msg("%s: '%s' (want '%s')", bad[i].params, msg, bad[i].message);
  }
}

/* docs/blocks/pid.md's comparison with PFC on the FOPDT process: every row recomputed through
 * the engine (IAE over [10, 400) and [400, 800) s, the setpoint response's overshoot) against the
 * page, and the orderings the page reads from it. */
static void test_pid_against_pfc_table_of_the_page(void **state) {
  (void)state;
  static const struct {
    const char *cfg, *sets[3];
    int n;
  } cases[] = {
      {"configs/fopdt_pid_pfc.cfg", {0}, 0},
      {"configs/fopdt_pid_pfc.cfg", {"p_pid.dead_time=12.0", "p_pfc.dead_time=12.0"}, 2},
      {"configs/fopdt_pid_pfc_long.cfg", {0}, 0},
      {"configs/fopdt_pid_pfc_long.cfg", {"p_pid.dead_time=48.0", "p_pfc.dead_time=48.0"}, 2},
      {"configs/fopdt_pid_pfc_long.cfg", {"pfc.cltr=30.0"}, 1},
      {"configs/fopdt_pid_pfc_long.cfg",
       {"pfc.cltr=30.0", "p_pid.dead_time=48.0", "p_pfc.dead_time=48.0"},
       3},
  };
  char *page = read_text("docs/blocks/pid.md");
  const char *row = strstr(page, "| theta / T | case |");
  assert_non_null(row);
  row = strchr(strchr(row, '\n') + 1, '\n') + 1; /* past the rule */
  double got[6][6];
  for (int c = 0; c < 6; c++) {
    fdi_load_options opt = {.overrides = cases[c].sets, .n_overrides = cases[c].n};
    fdi_engine *e = load_file_ok(cases[c].cfg, &opt);
    double f[6] = {0, 0, 0, 0, 0, 0}, peak[2] = {-1e9, -1e9};
    for (int k = 0; k < 800; k++) {
      double t = fdi_engine_time(e);
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      double sp = value_of(e, "sp.OUT"), y[2] = {value_of(e, "p_pid.Y"), value_of(e, "p_pfc.Y")};
      for (int i = 0; i < 2; i++) {
        if (t >= 10.0 && t < 400.0) f[3 * i] += fabs(sp - y[i]), peak[i] = fmax(peak[i], y[i]);
        if (t >= 400.0) f[3 * i + 1] += fabs(sp - y[i]);
      }
    }
    fdi_engine_free(e);
    for (int i = 0; i < 2; i++) f[3 * i + 2] = 100.0 * fmax(peak[i] - 1.0, 0.0);
    double want[6];
    assert_int_equal(sscanf(strchr(strchr(row + 1, '|') + 1, '|'),
                            "| %lf | %lf | %lf | %lf | %lf | %lf |", &want[0], &want[1], &want[2],
                            &want[3], &want[4], &want[5]),
                     6);
    for (int i = 0; i < 6; i++) {
      if (fabs(f[i] - want[i]) > 0.05 + 1e-9)
        fail_msg("docs/blocks/pid.md row %d column %d: %.2f computed, %.1f on the page", c + 1,
                 i + 1, f[i], want[i]);
      got[c][i] = f[i];
    }
    row = strchr(row, '\n') + 1;
  }
  free(page);
  /* the readings: PFC at theta + tau_c, the PI above it; PFC's load rejection worse where the
   * lag dominates, better where the dead time does; the fast PFC's margin */
  assert_true(fabs(got[0][3] - 20.0) < 1.0 && fabs(got[2][3] - 80.0) < 1.0);
  assert_true(got[0][0] > 1.1 * got[0][3] && got[2][0] > 1.08 * got[2][3]);
  assert_true(got[0][1] < got[0][4] && got[2][1] > got[2][4]);
  assert_true(got[4][3] < 0.7 * got[4][0]);
  assert_true(got[5][5] > 20.0 && got[3][2] > got[3][5]);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_pi_loop_step_response_is_the_continuous_one),
      cmocka_unit_test(test_isa_and_parallel_forms_agree),
      cmocka_unit_test(test_filtered_derivative_on_pv_and_the_setpoint_kick),
      cmocka_unit_test(test_antiwindup_fixed_point_and_conditional_integration),
      cmocka_unit_test(test_antiwindup_limits_the_overshoot_after_saturation),
      cmocka_unit_test(test_mode_changes_are_bumpless),
      cmocka_unit_test(test_man_to_auto_with_a_wired_setpoint_is_bumpless),
      cmocka_unit_test(test_bad_pv_holds_then_resumes_without_a_bump),
      cmocka_unit_test(test_feedforward_and_rate_limit),
      cmocka_unit_test(test_parameter_errors_are_named),
      cmocka_unit_test(test_pid_against_pfc_table_of_the_page),
  };
  return cmocka_run_group_tests_name("pid", tests, NULL, NULL);
}
