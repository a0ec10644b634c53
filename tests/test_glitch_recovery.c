/* test_glitch_recovery.c - controllers and trackers after a finite extreme: a 3 s burst of
 * 1e308 (or a value beyond the engineering range) on a PV, a setpoint, a feedforward DV, a
 * BKCAL_IN or a tracked residual. Each run is compared with the same run undisturbed: within a
 * few time constants of the burst's end the loop is back within 1 % of it (outside checks found
 * pid at its output limit a minute later, pfc the same, lq_servo 18-25 % off, a tracked
 * threshold raised for about an hour). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

enum { TICKS = 1200 }; /* 120 s at 0.1 s */

/* The burst: a fault.stuck block `g` reading `value` over [20, 23) s (or never, for the
 * reference run). */
static void burst(char *out, size_t len, double value, int on) {
  snprintf(out, len,
           "{ name = \"g\"; type = \"fault.stuck\"; mode = \"value\"; value = %.17g; "
           "%s }",
           value, on ? "t_start = 20.0; t_end = 23.0;" : "t_start = 1e9; t_end = 2e9;");
}

/* Runs cfg_fmt (with %s for the burst block) burst on and off, recording `signal` each tick;
 * returns the largest |difference| from t = t_back on, and prints it with `what`. */
static double gap_after(const char *what, const char *cfg_fmt, double value, const char *signal,
                        double t_back) {
  double *trace[2];
  for (int on = 0; on < 2; on++) {
    char b[256], cfg[4096];
    burst(b, sizeof b, value, on);
    snprintf(cfg, sizeof cfg, cfg_fmt, b);
    fdi_engine *e = load_ok(cfg);
    trace[on] = malloc(TICKS * sizeof(double));
    for (int k = 0; k < TICKS; k++) {
      assert_int_equal(fdi_engine_tick(e), FDI_OK);
      trace[on][k] = value_of(e, signal);
    }
    fdi_engine_free(e);
  }
  double worst = 0.0, during = 0.0;
  for (int k = 0; k < TICKS; k++) {
    double t = 0.1 * (k + 1), d = fabs(trace[1][k] - trace[0][k]);
    if (t >= t_back) worst = fmax(worst, isfinite(d) ? d : INFINITY);
    if (t >= 20.0 && t < 23.0) during = fmax(during, d);
  }
  print_message("%-44s %s differs by %.3g during the burst, at most %.3g from t = %g s\n", what,
                signal, during, worst, t_back);
  free(trace[0]), free(trace[1]);
  return worst;
}

/* A PI on K / (T s + 1), K = 2, T = 10 s: closed-loop time constant 10 s; OUT in [0, 10]. */
#define PID_LOOP                                                                                   \
  "base_tick = 0.1;\n"                                                                             \
  "blocks = ( { name = \"c\"; type = \"pid\"; K = 0.5; Ti = 10.0; out_min = 0.0; "                 \
  "out_max = 10.0; %s },\n"                                                                        \
  "  { name = \"p\"; type = \"plant.first_order\"; K = 2.0; T = 10.0; },\n"                        \
  "  { name = \"s\"; type = \"constant\"; value = 4.0; }, %%s );\n"

static void test_pid_recovers_from_a_burst_on_pv_and_on_sp(void **state) {
  (void)state;
  char cfg[2048];
  /* PV 1e308 for 3 s, no range configured: the tuning's plausibility limit refuses it */
  snprintf(cfg, sizeof cfg,
           PID_LOOP "connections = [ \"p.Y -> g.IN\", \"g.OUT -> c.PV\", \"c.OUT -> p.U\", "
                    "\"s.OUT -> c.SP\" ];\n",
           "");
  double gap = gap_after("pid, PV = 1e308, derived limit", cfg, 1e308, "p.Y", 53.0);
  assert_true(gap <= 0.01 * 4.0);
  gap = gap_after("pid, PV = 1e308, derived limit (OUT)", cfg, 1e308, "c.OUT", 53.0);
  assert_true(gap <= 0.01 * 10.0);
  /* PV 60 for 3 s, inside what the tuning allows, beyond the range [0, 50] configured */
  snprintf(cfg, sizeof cfg,
           PID_LOOP "connections = [ \"p.Y -> g.IN\", \"g.OUT -> c.PV\", \"c.OUT -> p.U\", "
                    "\"s.OUT -> c.SP\" ];\n",
           "pv_lo = 0.0; pv_hi = 50.0;");
  gap = gap_after("pid, PV = 60 beyond pv_hi = 50", cfg, 60.0, "p.Y", 53.0);
  assert_true(gap <= 0.01 * 4.0);
  /* the wired SP at 1e308 for 3 s: not taken, the last good one kept */
  snprintf(cfg, sizeof cfg,
           PID_LOOP "connections = [ \"p.Y -> c.PV\", \"c.OUT -> p.U\", \"s.OUT -> g.IN\", "
                    "\"g.OUT -> c.SP\" ];\n",
           "sp_lo = 0.0; sp_hi = 20.0;");
  gap = gap_after("pid, SP = 1e308 beyond sp_hi", cfg, 1e308, "p.Y", 23.0);
  assert_true(gap <= 1e-12); /* the SP never changed for the law */
  snprintf(cfg, sizeof cfg,
           PID_LOOP "connections = [ \"p.Y -> c.PV\", \"c.OUT -> p.U\", \"s.OUT -> g.IN\", "
                    "\"g.OUT -> c.SP\" ];\n",
           "");
  gap = gap_after("pid, SP = 1e308, derived limit", cfg, 1e308, "p.Y", 53.0);
  assert_true(gap <= 0.01 * 4.0);
}

/* A first-order PFC on the same plant, a DV fed forward, BKCAL_IN from its own OUT delayed. */
#define PFC_LOOP                                                                                   \
  "base_tick = 0.1;\n"                                                                             \
  "blocks = ( { name = \"c\"; type = \"pfc\"; K = 2.0; T1 = 10.0; cltr = 30.0; h = 10; "           \
  "mv_min = 0.0; mv_max = 10.0; sp = 4.0; dv_gain = 0.5; dv_tau = 5.0; %s },\n"                    \
  "  { name = \"p\"; type = \"plant.first_order\"; K = 2.0; T = 10.0; },\n"                        \
  "  { name = \"d\"; type = \"constant\"; value = 1.0; }, %s %%s );\n"

static void test_pfc_recovers_from_a_burst_on_pv_dv_and_bkcal_in(void **state) {
  (void)state;
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           PFC_LOOP "connections = [ \"p.Y -> g.IN\", \"g.OUT -> c.PV\", \"c.OUT -> p.U\", "
                    "\"d.OUT -> c.DV\" ];\n",
           "", "");
  double gap = gap_after("pfc, PV = 1e308, derived limit", cfg, 1e308, "p.Y", 53.0);
  assert_true(gap <= 0.01 * 4.0);
  snprintf(cfg, sizeof cfg,
           PFC_LOOP "connections = [ \"p.Y -> c.PV\", \"c.OUT -> p.U\", \"d.OUT -> g.IN\", "
                    "\"g.OUT -> c.DV\" ];\n",
           "", "");
  gap = gap_after("pfc, DV = 1e308, derived limit", cfg, 1e308, "p.Y", 53.0);
  assert_true(gap <= 0.01 * 4.0);
  snprintf(cfg, sizeof cfg,
           PFC_LOOP "connections = [ \"p.Y -> c.PV\", \"c.OUT -> p.U\", \"d.OUT -> g.IN\", "
                    "\"g.OUT -> c.DV\" ];\n",
           "dv_lo = -5.0; dv_hi = 5.0;", "");
  gap = gap_after("pfc, DV = 50 beyond dv_hi = 5", cfg, 50.0, "p.Y", 23.0);
  assert_true(gap <= 1e-12); /* never fed forward */
  snprintf(cfg, sizeof cfg,
           PFC_LOOP "connections = [ \"p.Y -> c.PV\", \"c.OUT -> p.U\", \"c.OUT -> z.IN\", "
                    "\"z.OUT -> g.IN\", \"g.OUT -> c.BKCAL_IN\" ];\n",
           "", "{ name = \"z\"; type = \"delay\"; samples = 1; },");
  gap = gap_after("pfc, BKCAL_IN = 1e308", cfg, 1e308, "p.Y", 23.0);
  assert_true(gap <= 1e-12); /* implausible: not taken */
}

/* The LQ servo on the same plant (one output, one input, integral action), SP 1000 against a
 * range of [0, 10]. */
#define LQ_LOOP                                                                                    \
  "base_tick = 0.1;\n"                                                                             \
  "blocks = ( { name = \"c\"; type = \"lq_servo\"; y_op = [4.0]; u_op = [2.0]; kx = [0.5]; "       \
  "ki = [0.05]; u_min = [0.0]; u_max = [10.0]; %s },\n"                                            \
  "  { name = \"p\"; type = \"plant.first_order\"; K = 2.0; T = 10.0; },\n"                        \
  "  { name = \"s\"; type = \"constant\"; value = 4.0; }, %%s );\n"                                \
  "connections = [ \"p.Y -> c.Y\", \"c.U -> p.U\", \"s.OUT -> g.IN\", \"g.OUT -> c.SP\" ];\n"

static void test_lq_servo_recovers_from_a_setpoint_burst(void **state) {
  (void)state;
  char cfg[2048];
  snprintf(cfg, sizeof cfg, LQ_LOOP, "y_lo = [0.0]; y_hi = [10.0];");
  double gap = gap_after("lq_servo, SP = 1000 beyond y_hi = 10", cfg, 1000.0, "p.Y", 23.0);
  assert_true(gap <= 0.01 * 4.0);
  snprintf(cfg, sizeof cfg, LQ_LOOP, "y_lo = [0.0]; y_hi = [10.0];");
  gap = gap_after("lq_servo, SP = -1000 beyond y_lo = 0", cfg, -1000.0, "p.Y", 23.0);
  assert_true(gap <= 0.01 * 4.0);
}

/* A tracked fixed threshold (t = 1, track = 10 s) on a residual of 0 with a burst of 1e308:
 * raised during it, cleared and the centre back near 0 within a few `track`s. */
static void test_a_tracked_threshold_clears_after_a_burst(void **state) {
  (void)state;
  const char *cfg_fmt =
      "base_tick = 0.1;\n"
      "blocks = ( { name = \"r\"; type = \"constant\"; value = 0.0; }, %s,\n"
      "  { name = \"th\"; type = \"threshold\"; method = \"fixed\"; t = [1.0]; learn = 0; "
      "track = 10.0; } );\n"
      "connections = [ \"r.OUT -> g.IN\", \"g.OUT -> th.R\" ];\n";
  char b[256], cfg[2048];
  burst(b, sizeof b, 1e308, 1);
  snprintf(cfg, sizeof cfg, cfg_fmt, b);
  fdi_engine *e = load_ok(cfg);
  int raised = 0;
  double cleared_at = -1.0;
  for (int k = 0; k < TICKS; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double t = fdi_engine_time(e), sym = value_of(e, "th.SYMPTOM");
    if (t >= 20.0 && t < 23.0) raised |= sym != 0.0;
    if (t >= 23.0 && sym == 0.0 && cleared_at < 0.0) cleared_at = t;
    if (t >= 23.0 && sym != 0.0) cleared_at = -1.0;
  }
  double centre = value_of(e, "th.CENTRE");
  print_message("tracked threshold: raised during the burst %d, cleared at %.1f s, centre at "
                "120 s %.3g (bound 1)\n",
                raised, cleared_at, centre);
  assert_true(raised);
  assert_true(cleared_at >= 23.0 && cleared_at <= 23.0 + 3 * 10.0);
  assert_true(fabs(centre) <= 0.01); /* 9.7 tracks after the burst */
  fdi_engine_free(e);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_pid_recovers_from_a_burst_on_pv_and_on_sp),
      cmocka_unit_test(test_pfc_recovers_from_a_burst_on_pv_dv_and_bkcal_in),
      cmocka_unit_test(test_lq_servo_recovers_from_a_setpoint_burst),
      cmocka_unit_test(test_a_tracked_threshold_clears_after_a_burst),
  };
  return cmocka_run_group_tests_name("glitch_recovery", tests, NULL, NULL);
}
