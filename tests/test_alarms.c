/* test_alarms.c - alarm management (ISA-18.2): the alarm block's state machine over scripted
 * sequences (acknowledged before and after the return to normal, latching, shelving and its
 * timeout, suppression by design, out of service, chattering held off by delays and by the
 * limit alarm's deadband, the bad-quality alarm), the EEMUA 191 metrics on a sequence whose
 * figures are counted by hand, operator commands through fdi/alarms.h, and the threshold
 * block's asymmetric bounds. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../blocks/alarm.h"
#include "support.h"

enum { A = FDI_ALARM_NORMAL, B, C, D, E, F, G, H };

/* A board of n alarms fed by inputs: c (conditions), ack (all), each (ACK_EACH), sh (SHELVE),
 * sup (SUPPRESS); base tick 1 s. */
static fdi_engine *board(int n, const char *params) {
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\n"
           "blocks = ( { name = \"c\"; type = \"input\"; width = %d; initial = 0.0; },\n"
           "  { name = \"ack\"; type = \"input\"; initial = 0.0; },\n"
           "  { name = \"each\"; type = \"input\"; width = %d; initial = 0.0; },\n"
           "  { name = \"sh\"; type = \"input\"; width = %d; initial = 0.0; },\n"
           "  { name = \"sup\"; type = \"input\"; initial = 0.0; },\n"
           "  { name = \"a\"; type = \"alarm\"; width = %d; %s } );\n"
           "connections = [ \"c.OUT -> a.IN\", \"ack.OUT -> a.ACK\", \"each.OUT -> a.ACK_EACH\",\n"
           "  \"sh.OUT -> a.SHELVE\", \"sup.OUT -> a.SUPPRESS\" ];\n",
           n, n, n, n, params);
  return load_ok(cfg);
}

static void put(fdi_engine *e, const char *name, double v) {
  assert_int_equal(fdi_engine_write(e, ref_of(e, name), v, FDI_GOOD), FDI_OK);
}

static int state_of(fdi_engine *e, int i) {
  char name[32];
  snprintf(name, sizeof name, "a.STATE[%d]", i);
  return (int)value_of(e, name);
}

/* One scan of alarm 0: condition c, ACK_EACH[0] level k; returns its state. */
static int scan1(fdi_engine *e, int c, int k) {
  put(e, "c.OUT[0]", c);
  put(e, "each.OUT[0]", k);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  return state_of(e, 0);
}

static void test_acknowledged_before_and_after_the_return(void **state) {
  (void)state;
  fdi_engine *e = board(2, "");
  /* ack while active: B -> C, then the return takes it to A */
  const int before[][3] = {{0, 0, A}, {1, 0, B}, {1, 1, C}, {1, 0, C}, {0, 0, A}};
  for (size_t k = 0; k < 5; k++)
    assert_int_equal(scan1(e, before[k][0], before[k][1]), before[k][2]);
  /* return first: B -> D, ack -> A; the condition coming back from D re-annunciates */
  const int after[][3] = {{1, 0, B}, {0, 0, D}, {1, 0, B}, {0, 0, D}, {0, 1, A}, {0, 0, A}};
  for (size_t k = 0; k < 6; k++) assert_int_equal(scan1(e, after[k][0], after[k][1]), after[k][2]);
  assert_near(value_of(e, "a.COUNT[0]"), 3.0, 0.0); /* t = 1, 5, 7 */
  assert_near(value_of(e, "a.T_RAISED[0]"), 7.0, 0.0);
  assert_int_equal(state_of(e, 1), A); /* the other alarm never moved */
  /* an acknowledgement in the scan an alarm rises does not acknowledge it (it was not shown) */
  assert_int_equal(scan1(e, 1, 1), B);
  assert_near(value_of(e, "a.UNACK[0]"), 1.0, 0.0);
  /* ACK (all) acknowledges both */
  put(e, "c.OUT[1]", 1.0);
  assert_int_equal(scan1(e, 1, 0), B);
  assert_int_equal(state_of(e, 1), B);
  put(e, "ack.OUT", 1.0);
  fdi_engine_tick(e);
  assert_int_equal(state_of(e, 0), C);
  assert_int_equal(state_of(e, 1), C);
  assert_near(value_of(e, "a.ALARM[1]"), 1.0, 0.0);
  assert_near(value_of(e, "a.UNACK[1]"), 0.0, 0.0);
  fdi_engine_free(e);
}

static void test_latching_alarm_waits_for_a_reset(void **state) {
  (void)state;
  fdi_engine *e = board(1, "latching = 1;");
  const int seq[][3] = {{1, 0, B}, {1, 1, C}, {0, 0, E}, {0, 0, E}, /* cleared, still latched */
                        {1, 0, B},                                  /* it returns: annunciated */
                        {1, 1, C}, {0, 0, E}, {0, 1, A}};           /* the reset */
  for (size_t k = 0; k < sizeof seq / sizeof seq[0]; k++)
    assert_int_equal(scan1(e, seq[k][0], seq[k][1]), seq[k][2]);
  assert_near(value_of(e, "a.ALARM[0]"), 0.0, 0.0);
  assert_near(value_of(e, "a.COUNT[0]"), 2.0, 0.0);
  fdi_engine_free(e);
}

static void test_shelving_times_out_and_reannunciates(void **state) {
  (void)state;
  fdi_engine *e = board(1, "shelve_time = 5.0;");
  assert_int_equal(scan1(e, 1, 0), B); /* t = 0 */
  put(e, "sh.OUT[0]", 1.0);            /* shelved at t = 1 (until 6) */
  assert_int_equal(scan1(e, 1, 0), F);
  assert_near(value_of(e, "a.ALARM[0]"), 0.0, 0.0);
  for (int t = 2; t <= 5; t++) assert_int_equal(scan1(e, 1, 0), F);
  assert_int_equal(scan1(e, 1, 0), B); /* t = 6: back, active: annunciated again */
  assert_near(value_of(e, "a.COUNT[0]"), 2.0, 0.0);
  assert_near(value_of(e, "a.T_RAISED[0]"), 6.0, 0.0);
  /* shelved while clear, it comes back to A; the SHELVE input held high shelves once */
  put(e, "sh.OUT[0]", 0.0);
  scan1(e, 0, 1);
  put(e, "sh.OUT[0]", 1.0);
  assert_int_equal(scan1(e, 0, 0), F); /* t = 8, until 13 */
  for (int t = 9; t <= 12; t++) assert_int_equal(scan1(e, 0, 0), F);
  assert_int_equal(scan1(e, 0, 0), A);
  assert_int_equal(scan1(e, 0, 0), A);
  /* a command shelves for the time it asks, capped at shelve_time */
  char err[FDI_ERR_LEN];
  int b = fdi_engine_find_block(e, "a");
  assert_int_equal(fdi_alarm_command(e, b, "shelve", 0, 2.0, err, sizeof err), FDI_OK);
  assert_int_equal(scan1(e, 1, 0), F); /* t = 15, until 17 */
  assert_int_equal(scan1(e, 1, 0), F);
  assert_int_equal(scan1(e, 1, 0), B);
  fdi_alarm_info info;
  assert_int_equal(fdi_alarm_get(e, b, 0, &info), FDI_OK);
  assert_near(info.count, 3.0, 0.0);
  assert_int_equal(fdi_alarm_command(e, b, "shelve", 0, 100.0, err, sizeof err), FDI_OK);
  scan1(e, 1, 0); /* t = 18: capped at 5 s, until 23 */
  assert_int_equal(fdi_alarm_get(e, b, 0, &info), FDI_OK);
  assert_near(info.shelved_until, 23.0, 1e-12);
  assert_int_equal(fdi_alarm_command(e, b, "unshelve", 0, 0.0, err, sizeof err), FDI_OK);
  assert_int_equal(scan1(e, 1, 0), B);
  fdi_engine_free(e);
}

static void test_suppression_by_design_and_out_of_service(void **state) {
  (void)state;
  fdi_engine *e = board(2, "suppressible = [1.0, 0.0]; out_of_service = [0.0, 0.0];");
  put(e, "sup.OUT", 1.0); /* the plant is starting up */
  put(e, "c.OUT[1]", 1.0);
  assert_int_equal(scan1(e, 1, 0), G);
  assert_int_equal(state_of(e, 1), B); /* not suppressible */
  for (int k = 0; k < 3; k++) assert_int_equal(scan1(e, 1, 0), G);
  assert_near(value_of(e, "a.COUNT[0]"), 0.0, 0.0);
  put(e, "sup.OUT", 0.0); /* start-up over, condition still there: annunciated now */
  assert_int_equal(scan1(e, 1, 0), B);
  assert_near(value_of(e, "a.FIRST_OUT"), 2.0, 0.0);
  char err[FDI_ERR_LEN];
  int b = fdi_engine_find_block(e, "a");
  assert_int_equal(fdi_alarm_command(e, b, "remove", 0, 0.0, err, sizeof err), FDI_OK);
  assert_int_equal(scan1(e, 1, 0), H);
  assert_int_equal(scan1(e, 0, 1), H); /* acknowledgements do not reach it */
  assert_int_equal(fdi_alarm_command(e, b, "restore", 0, 0.0, err, sizeof err), FDI_OK);
  assert_int_equal(scan1(e, 0, 0), A);
  /* configured out of service: it starts in H and a reset keeps it there */
  fdi_engine *f = board(1, "out_of_service = 1;");
  put(f, "c.OUT[0]", 1.0);
  fdi_engine_tick(f);
  assert_int_equal(state_of(f, 0), H);
  fdi_engine_reset(f);
  fdi_engine_tick(f);
  assert_int_equal(state_of(f, 0), H);
  fdi_engine_free(f);
  fdi_engine_free(e);
}

/* A condition that flips every scan for 20 s: chattering without delays, one alarm with an
 * off-delay longer than the gaps, none with an on-delay longer than the pulses. */
static void test_delays_hold_off_a_chattering_condition(void **state) {
  (void)state;
  static const struct {
    const char *params;
    double count, chattering;
  } cases[] = {{"", 10, 1}, {"off_delay = 3.0;", 1, 0}, {"on_delay = 2.0;", 0, 0}};
  for (int k = 0; k < 3; k++) {
    fdi_engine *e = board(1, cases[k].params);
    for (int t = 0; t < 20; t++) scan1(e, t % 2 == 0, 0);
    assert_near(value_of(e, "a.COUNT[0]"), cases[k].count, 0.0);
    fdi_alarm_metrics m;
    assert_int_equal(fdi_alarm_get_metrics(e, fdi_engine_find_block(e, "a"), &m), FDI_OK);
    assert_near(m.chattering, cases[k].chattering, 0.0);
    if (k == 0) {
      /* 3 annunciations within 60 s from the third on: 8 of the 10 came while chattering */
      assert_near(m.chatter_events, 8.0, 0.0);
      assert_near(value_of(e, "a.CHATTER[0]"), 1.0, 0.0);
      for (int t = 20; t < 85; t++) scan1(e, 0, 0);
      assert_near(value_of(e, "a.CHATTER[0]"), 0.0, 0.0); /* 60 s quiet */
    }
    fdi_engine_free(e);
  }
  /* an on-delay of 2 s: a condition held 3 s is annunciated 2 s after it started */
  fdi_engine *e = board(1, "on_delay = 2.0;");
  const int seq[][2] = {{0, A}, {1, A}, {1, A}, {1, B}, {0, D}};
  for (int k = 0; k < 5; k++) assert_int_equal(scan1(e, seq[k][0], 0), seq[k][1]);
  assert_near(value_of(e, "a.T_RAISED[0]"), 3.0, 0.0);
  fdi_engine_free(e);
}

/* HH/H/L/LL with a deadband: noise of +-0.3 around h = 50 chatters without one, not with 1. */
/* ISA-18.2's deadband, at both edges exactly: H stays at PV = h - deadband and clears only below
 * it; L stays at l + deadband and clears only above it; a raise needs PV beyond the limit
 * itself (PV = h raises nothing). */
static void test_limit_alarm_deadband_edges_exactly(void **state) {
  (void)state;
  fdi_engine *e = load_ok("base_tick = 1.0;\n"
                          "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
                          "  { name = \"lim\"; type = \"limit_alarm\"; h = 50.0; l = 20.0;\n"
                          "    deadband = 5.0; } );\n"
                          "connections = [ \"pv.OUT -> lim.PV\" ];\n");
  static const struct {
    double pv;
    int h, l;
  } steps[] = {
      {50.0, 0, 0}, {50.25, 1, 0}, {45.0, 1, 0}, {nextafter(45.0, 0.0), 0, 0},  {45.0, 0, 0},
      {20.0, 0, 0}, {19.75, 0, 1}, {25.0, 0, 1}, {nextafter(25.0, 30.0), 0, 0}, {25.0, 0, 0}};
  for (size_t k = 0; k < sizeof steps / sizeof steps[0]; k++) {
    put(e, "pv.OUT", steps[k].pv);
    fdi_engine_tick(e);
    if ((int)value_of(e, "lim.H") != steps[k].h || (int)value_of(e, "lim.L") != steps[k].l)
      fail_msg("PV = %.17g: H %g L %g, want %d %d", steps[k].pv, value_of(e, "lim.H"),
               value_of(e, "lim.L"), steps[k].h, steps[k].l);
  }
  fdi_engine_free(e);
}

static void test_limit_alarm_levels_and_deadband(void **state) {
  (void)state;
  const char *cfg = "base_tick = 1.0;\n"
                    "blocks = ( { name = \"pv\"; type = \"input\"; },\n"
                    "  { name = \"lim\"; type = \"limit_alarm\"; hh = 80.0; h = 50.0; l = 20.0;\n"
                    "    ll = 10.0; deadband = %s; } );\n"
                    "connections = [ \"pv.OUT -> lim.PV\" ];\n";
  const double pv[] = {30, 50.2, 49.8, 50.3, 49.7, 50.1, 49.9, 85, 79.5, 49.5, 15, 5, 10.5, 25};
  const int level0[] = {0, 1, 0, 1, 0, 1, 0, 2, 1, 0, -1, -2, -1, 0}; /* deadband 0 */
  const int level1[] = {0, 1, 1, 1, 1, 1, 1, 2, 2, 1, -1, -2, -2, 0}; /* deadband 1 */
  for (int d = 0; d < 2; d++) {
    char text[512];
    snprintf(text, sizeof text, cfg, d ? "1.0" : "0.0");
    fdi_engine *e = load_ok(text);
    int raised = 0, last = 0;
    for (size_t k = 0; k < sizeof pv / sizeof pv[0]; k++) {
      put(e, "pv.OUT", pv[k]);
      fdi_engine_tick(e);
      int lv = (int)value_of(e, "lim.LEVEL");
      assert_int_equal(lv, d ? level1[k] : level0[k]);
      int h = (int)value_of(e, "lim.H");
      raised += h && !last;
      last = h;
    }
    assert_int_equal(raised, d ? 1 : 4);
    /* a BAD value holds the conditions, marked BAD, and raises INVALID */
    assert_int_equal(fdi_engine_write(e, ref_of(e, "pv.OUT"), NAN, FDI_BAD), FDI_OK);
    fdi_engine_tick(e);
    fdi_signal s = fdi_engine_read(e, ref_of(e, "lim.L"));
    assert_int_equal(s.q, FDI_BAD);
    assert_near(value_of(e, "lim.INVALID"), 1.0, 0.0);
    fdi_engine_free(e);
  }
  assert_non_null(
      strstr(load_fails("base_tick = 1.0; blocks = ( { name = \"p\"; type = \"input\"; },\n"
                        "  { name = \"x\"; type = \"limit_alarm\"; h = 5.0;\n"
                        "    hh = 4.0; } );\n"
                        "connections = [ \"p.OUT -> x.PV\" ];"),
             ":3: block 'x' (limit_alarm): parameter 'hh'"));
}

static void test_bad_quality_alarm_of_its_own(void **state) {
  (void)state;
  fdi_engine *e = board(1, "names = [\"LT-101 high\"]; priority = 2; on_delay = 1.0;");
  int b = fdi_engine_find_block(e, "a");
  assert_int_equal(fdi_alarm_count(e, b), 2);
  fdi_alarm_info info;
  assert_int_equal(fdi_alarm_get(e, b, 1, &info), FDI_OK);
  assert_string_equal(info.name, "LT-101 high bad quality");
  assert_int_equal(info.priority, 2);
  assert_int_equal(info.quality, 1);
  assert_int_equal(fdi_alarm_find(e, b, "LT-101 high"), 0);
  assert_int_equal(fdi_alarm_find(e, b, "1"), 1);
  assert_int_equal(fdi_alarm_find(e, b, "nothing"), -1);
  /* BAD from the start: initialising, not failed; no bad-quality alarm */
  for (int k = 0; k < 3; k++) {
    assert_int_equal(fdi_engine_write(e, ref_of(e, "c.OUT[0]"), NAN, FDI_BAD), FDI_OK);
    fdi_engine_tick(e);
  }
  assert_near(value_of(e, "a.BAD_STATE[0]"), A, 0.0);
  scan1(e, 1, 0);
  assert_int_equal(scan1(e, 1, 0), B); /* after the 1 s on-delay */
  for (int k = 0; k < 3; k++) {
    assert_int_equal(fdi_engine_write(e, ref_of(e, "c.OUT[0]"), NAN, FDI_BAD), FDI_OK);
    fdi_engine_tick(e);
  }
  assert_int_equal(state_of(e, 0), B); /* the process alarm holds */
  fdi_signal st = fdi_engine_read(e, ref_of(e, "a.STATE[0]"));
  assert_int_equal(st.q, FDI_UNCERTAIN);
  assert_near(value_of(e, "a.BAD_STATE[0]"), B, 0.0);
  assert_int_equal(scan1(e, 1, 0), B); /* the value is back, the process alarm still stands */
  assert_near(value_of(e, "a.BAD_STATE[0]"), D, 0.0); /* returned, not acknowledged */
  assert_int_equal(scan1(e, 1, 1), C);                /* one acknowledgement: both */
  assert_near(value_of(e, "a.BAD_STATE[0]"), A, 0.0);
  fdi_engine_free(e);
  fdi_engine *f = board(1, "bad_alarm = false;");
  assert_int_equal(fdi_alarm_count(f, fdi_engine_find_block(f, "a")), 1);
  /* and no record is reserved for the bad-quality alarm it does not have */
  fdi_engine *g = board(1, "");
  assert_int_equal(fdi_engine_block_memory(g, fdi_engine_find_block(g, "a")) -
                       fdi_engine_block_memory(f, fdi_engine_find_block(f, "a")),
                   sizeof(alarm_record));
  fdi_engine_free(g);
  fdi_engine_free(f);
}

/* EEMUA 191 figures on a sequence counted by hand: 12 alarms raised one a second from t = 10,
 * cleared at t = 1200 after standing 1000 s; alarm 0 then chatters at 1300, 1310, 1320; 1800 s
 * in all (three 10-minute periods). The rolling count passes 10 at t = 20 (the 11th) and falls
 * below 5 at t = 617 (the alarms of 10..17 have left the window): one flood of 597 s. */
static void test_eemua_metrics_on_a_known_sequence(void **state) {
  (void)state;
  fdi_engine *e = board(12, "standing_time = 1000.0;");
  int b = fdi_engine_find_block(e, "a");
  char name[32];
  int flood_on = -1, flood_off = -1, peak_rate = 0;
  for (int t = 0; t < 1800; t++) {
    for (int i = 0; i < 12; i++) {
      int c = t >= 10 + i && t < 1200;
      if (i == 0 && (t == 1300 || t == 1310 || t == 1320)) c = 1;
      snprintf(name, sizeof name, "c.OUT[%d]", i);
      put(e, name, c);
    }
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    int flood = (int)value_of(e, "a.FLOOD"), rate = (int)value_of(e, "a.RATE");
    if (flood && flood_on < 0) flood_on = t;
    if (!flood && flood_on >= 0 && flood_off < 0) flood_off = t;
    if (rate > peak_rate) peak_rate = rate;
    if (t == 1015) assert_near(value_of(e, "a.STANDING"), 6.0, 0.0); /* raised at 10..15 */
  }
  assert_int_equal(flood_on, 20);
  assert_int_equal(flood_off, 617);
  assert_int_equal(peak_rate, 12);
  fdi_alarm_metrics m;
  assert_int_equal(fdi_alarm_get_metrics(e, b, &m), FDI_OK);
  assert_near(m.annunciated, 15.0, 0.0);
  assert_near(m.duration, 1800.0, 1e-9);
  assert_near(m.per_10min, 15.0 / 3.0, 1e-12);
  assert_near(m.periods, 3.0, 0.0);
  assert_near(m.peak_10min, 12.0, 0.0);
  assert_near(m.flood_periods, 1.0, 0.0);
  assert_near(m.floods, 1.0, 0.0);
  assert_near(m.flood_time, 597.0, 1e-9);
  assert_near(m.chattering, 1.0, 0.0);
  assert_near(m.standing_max, 12.0, 0.0);
  assert_near(m.standing, 0.0, 0.0);
  fdi_engine_free(e);
}

static void test_commands_are_checked(void **state) {
  (void)state;
  fdi_engine *e = board(2, "");
  char err[FDI_ERR_LEN];
  int b = fdi_engine_find_block(e, "a"), c = fdi_engine_find_block(e, "c");
  assert_true(fdi_alarm_command(e, b, "silence", 0, 0.0, err, sizeof err) < 0);
  assert_non_null(strstr(err, "unknown alarm command 'silence'"));
  assert_true(fdi_alarm_command(e, b, "ack", 4, 0.0, err, sizeof err) < 0);
  assert_non_null(strstr(err, "block 'a' has alarms 0 to 3, not 4"));
  assert_true(fdi_alarm_command(e, c, "ack", 0, 0.0, err, sizeof err) < 0);
  assert_non_null(strstr(err, "block 'c' is not an alarm block"));
  assert_true(fdi_alarm_command(e, b, "shelve", 0, -1.0, err, sizeof err) < 0);
  assert_int_equal(fdi_alarm_count(e, c), -1);
  /* ack of every alarm (-1) */
  put(e, "c.OUT[1]", 1.0);
  scan1(e, 1, 0);
  assert_int_equal(fdi_alarm_command(e, b, "ack", -1, 0.0, err, sizeof err), FDI_OK);
  scan1(e, 1, 0);
  assert_int_equal(state_of(e, 0), C);
  assert_int_equal(state_of(e, 1), C);
  assert_string_equal(fdi_alarm_state_str(C), "acked");
  assert_string_equal(fdi_alarm_priority_str(1), "critical");
  /* a names list of the wrong length is refused with its line */
  const char *msg =
      load_fails("base_tick = 1.0; blocks = ( { name = \"p\"; type = \"input\"; width = 2; },\n"
                 "  { name = \"x\"; type = \"alarm\"; width = 2;\n"
                 "    names = [\"one\"]; } );\n"
                 "connections = [ \"p.OUT -> x.IN\" ];");
  assert_non_null(strstr(msg, ":3: block 'x' (alarm): parameter 'names'"));
  assert_non_null(strstr(msg, "needs one name per alarm (2), not 1"));
  msg = load_fails("base_tick = 1.0; blocks = ( { name = \"p\"; type = \"input\"; width = 2; },\n"
                   "  { name = \"x\"; type = \"alarm\"; width = 2;\n"
                   "    names = (\"one\", 2); } );\n"
                   "connections = [ \"p.OUT -> x.IN\" ];");
  assert_non_null(strstr(msg, ":3: block 'x' (alarm): parameter 'names'[1] must be a string, not "
                              "an integer"));
  fdi_engine_free(e);
}

/* Asymmetric bounds: t = 1 above, t_low = 3 below; the statistical test likewise. */
static void test_threshold_asymmetric_bounds(void **state) {
  (void)state;
  fdi_engine *e = load_ok("base_tick = 1.0;\n"
                          "blocks = ( { name = \"r\"; type = \"input\"; width = 2; },\n"
                          "  { name = \"s\"; type = \"threshold\"; width = 2; method = \"fixed\";\n"
                          "    t = 1.0; t_low = [3.0, 0.0]; } );\n"
                          "connections = [ \"r.OUT -> s.R\" ];\n");
  const double r[] = {1.5, -1.5, -3.5, 0.5};
  const int s0[] = {1, 0, 1, 0}, s1[] = {1, 1, 1, 0};
  for (int k = 0; k < 4; k++) {
    put(e, "r.OUT[0]", r[k]);
    put(e, "r.OUT[1]", r[k]);
    fdi_engine_tick(e);
    assert_near(value_of(e, "s.SYMPTOM[0]"), s0[k], 0.0);
    assert_near(value_of(e, "s.SYMPTOM[1]"), s1[k], 0.0); /* t_low = 0: symmetric */
  }
  assert_near(value_of(e, "s.RN[0]"), 0.5, 1e-15);
  put(e, "r.OUT[0]", -1.5);
  fdi_engine_tick(e);
  assert_near(value_of(e, "s.RN[0]"), -0.5, 1e-15);
  fdi_engine_free(e);
  fdi_engine *f =
      load_ok("base_tick = 1.0;\n"
              "blocks = ( { name = \"r\"; type = \"input\"; },\n"
              "  { name = \"s\"; type = \"threshold\"; method = \"statistical\";\n"
              "    learn = 0; mu = 10.0; sigma = 2.0; delta = 3.0; delta_low = 1.0; } );\n"
              "connections = [ \"r.OUT -> s.R\" ];\n");
  const double x[] = {15.0, 16.5, 10.0, 7.5, 10.0};
  const int sx[] = {0, 1, 0, 1, 0}; /* above mu + 6, below mu - 2 */
  for (int k = 0; k < 5; k++) {
    put(f, "r.OUT", x[k]);
    fdi_engine_tick(f);
    assert_near(value_of(f, "s.SYMPTOM"), sx[k], 0.0);
  }
  fdi_engine_free(f);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_acknowledged_before_and_after_the_return),
      cmocka_unit_test(test_latching_alarm_waits_for_a_reset),
      cmocka_unit_test(test_shelving_times_out_and_reannunciates),
      cmocka_unit_test(test_suppression_by_design_and_out_of_service),
      cmocka_unit_test(test_delays_hold_off_a_chattering_condition),
      cmocka_unit_test(test_limit_alarm_levels_and_deadband),
      cmocka_unit_test(test_limit_alarm_deadband_edges_exactly),
      cmocka_unit_test(test_bad_quality_alarm_of_its_own),
      cmocka_unit_test(test_eemua_metrics_on_a_known_sequence),
      cmocka_unit_test(test_commands_are_checked),
      cmocka_unit_test(test_threshold_asymmetric_bounds),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
