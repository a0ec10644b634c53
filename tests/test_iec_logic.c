/* test_iec_logic.c - the IEC 61131-3 blocks against the standard's semantics: truth tables,
 * the three timers at their edges (a pulse shorter than the preset, a retrigger and a restart
 * during timing, a BAD input), edge detectors, bistables, counters and comparisons with
 * hysteresis. Times are in scans of 0.1 s. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

/* Block "b" fed by inputs i0..i(n-1) on the given ports. */
static fdi_engine *with_inputs(const char *type, const char *params, int n,
                               const char *const *ports) {
  char cfg[4096], blocks[1024] = "", conns[1024] = "";
  for (int i = 0; i < n; i++) {
    char one[160];
    snprintf(one, sizeof one, "{ name = \"i%d\"; type = \"input\"; }, ", i);
    strcat(blocks, one);
    snprintf(one, sizeof one, "%s\"i%d.OUT -> b.%s\"", i ? ", " : "", i, ports[i]);
    strcat(conns, one);
  }
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.1;\nblocks = ( %s{ name = \"b\"; type = \"%s\"; %s } );\n"
           "connections = [ %s ];\n",
           blocks, type, params, conns);
  return load_ok(cfg);
}

static void put(fdi_engine *e, int i, double v, uint8_t q) {
  char name[32];
  snprintf(name, sizeof name, "i%d.OUT", i);
  assert_int_equal(fdi_engine_write(e, ref_of(e, name), v, q), FDI_OK);
}

static double tick_read(fdi_engine *e, const char *out) {
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  return value_of(e, out);
}

static void test_and_or_xor_not_truth_tables(void **state) {
  (void)state;
  static const char *const types[] = {"and", "or", "xor"};
  const char *ports[] = {"IN[0]", "IN[1]", "IN[2]"};
  for (int t = 0; t < 3; t++) {
    fdi_engine *e = with_inputs(types[t], "n = 3;", 3, ports);
    for (int m = 0; m < 8; m++) {
      int ones = 0;
      for (int i = 0; i < 3; i++) put(e, i, (m >> i & 1) ? 0.9 : 0.1, FDI_GOOD), ones += m >> i & 1;
      int want = t == 0 ? ones == 3 : t == 1 ? ones > 0 : ones % 2;
      assert_near(tick_read(e, "b.OUT"), want, 0.0);
    }
    put(e, 1, 1.0, FDI_BAD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    assert_int_equal(fdi_engine_read(e, ref_of(e, "b.OUT")).q, FDI_BAD);
    fdi_engine_free(e);
  }
  fdi_engine *e = with_inputs("not", "", 1, (const char *[]){"IN"});
  put(e, 0, 0.0, FDI_GOOD);
  assert_near(tick_read(e, "b.OUT"), 1.0, 0.0);
  put(e, 0, 1.0, FDI_UNCERTAIN);
  assert_near(tick_read(e, "b.OUT"), 0.0, 0.0);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "b.OUT")).q, FDI_UNCERTAIN);
  fdi_engine_free(e);
}

/* Runs a timer over an IN sequence (one char a scan: '1', '0', 'x' BAD); Q and ET per scan. */
static void run_timer(const char *type, double pt, const char *in, char *q, double *et) {
  char par[64];
  snprintf(par, sizeof par, "PT = %g;", pt);
  fdi_engine *e = with_inputs(type, par, 1, (const char *[]){"IN"});
  for (int k = 0; in[k]; k++) {
    put(e, 0, in[k] == '1', in[k] == 'x' ? FDI_BAD : FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    fdi_signal s = fdi_engine_read(e, ref_of(e, "b.Q"));
    q[k] = s.q == FDI_BAD ? 'x' : s.v > 0.5 ? '1' : '0';
    et[k] = value_of(e, "b.ET");
  }
  q[strlen(in)] = '\0';
  fdi_engine_free(e);
}

static void test_timers_at_their_edges(void **state) {
  (void)state;
  char q[64];
  double et[64];
  /* TON, PT = 0.3 s = 3 scans: a 2-scan pulse never reaches Q; held, Q from the 4th scan (ET
   * 0, 0.1, 0.2, 0.3); a BAD scan stops the clock (Q BAD, ET stands still). */
  run_timer("ton", 0.3, "0110111110011x11", q, et);
  assert_string_equal(q, "0000000110000x01");
  assert_near(et[2], 0.1, 1e-12);
  assert_near(et[3], 0.0, 0.0); /* reset by the falling IN */
  assert_near(et[7], 0.3, 1e-12);
  assert_near(et[13], et[12], 0.0);
  /* TOF, PT = 0.3 s: Q holds for 3 scans from the fall (ET 0, 0.1, 0.2) and falls at ET = PT; a
   * rise during timing restarts it. */
  run_timer("tof", 0.3, "0110010000", q, et);
  assert_string_equal(q, "0111111110");
  assert_near(et[4], 0.1, 1e-12);
  assert_near(et[5], 0.0, 0.0);
  assert_near(et[9], 0.3, 1e-12);
  /* TP, PT = 0.4 s = 4 scans: a 1-scan IN still gives the full pulse; a retrigger inside the
   * pulse is ignored; held beyond it, ET stays PT until IN falls. */
  run_timer("tp", 0.4, "0100000110100011111100", q, et);
  assert_string_equal(q, "0111100111100011110000");
  assert_near(et[5], 0.4, 1e-12); /* the pulse's end */
  assert_near(et[6], 0.0, 0.0);
  assert_near(et[18], 0.4, 1e-12);
  assert_near(et[20], 0.0, 0.0);
}

static void test_edges_and_bistables(void **state) {
  (void)state;
  fdi_engine *e = with_inputs("r_trig", "", 1, (const char *[]){"CLK"});
  const char *clk = "1101100", *want = "1001000";
  for (int k = 0; clk[k]; k++) {
    put(e, 0, clk[k] == '1', FDI_GOOD);
    assert_near(tick_read(e, "b.Q"), want[k] == '1', 0.0);
  }
  fdi_engine_free(e);
  e = with_inputs("f_trig", "", 1, (const char *[]){"CLK"});
  want = "0010010";
  for (int k = 0; clk[k]; k++) {
    put(e, 0, clk[k] == '1', FDI_GOOD);
    assert_near(tick_read(e, "b.Q"), want[k] == '1', 0.0);
  }
  fdi_engine_free(e);
  /* S R: 10 00 11 01 00 11: SR (set dominant) 1 1 1 0 0 1; RS (reset dominant) 1 1 0 0 0 0 */
  const int s_in[] = {1, 0, 1, 0, 0, 1}, r_in[] = {0, 0, 1, 1, 0, 1};
  const int sr[] = {1, 1, 1, 0, 0, 1}, rs[] = {1, 1, 0, 0, 0, 0};
  fdi_engine *a = with_inputs("sr", "", 2, (const char *[]){"S1", "R"});
  fdi_engine *b = with_inputs("rs", "", 2, (const char *[]){"S", "R1"});
  for (int k = 0; k < 6; k++) {
    put(a, 0, s_in[k], FDI_GOOD), put(a, 1, r_in[k], FDI_GOOD);
    put(b, 0, s_in[k], FDI_GOOD), put(b, 1, r_in[k], FDI_GOOD);
    assert_near(tick_read(a, "b.Q1"), sr[k], 0.0);
    assert_near(tick_read(b, "b.Q1"), rs[k], 0.0);
  }
  fdi_engine_free(a);
  fdi_engine_free(b);
}

static void test_counters_count_edges(void **state) {
  (void)state;
  /* CTU, PV 3: a level held TRUE counts once; R clears */
  fdi_engine *e = with_inputs("ctu", "pv = 3;", 2, (const char *[]){"CU", "R"});
  const char *cu = "1110101010", *r = "0000000010";
  const int cv[] = {1, 1, 1, 1, 2, 2, 3, 3, 0, 0};
  for (int k = 0; cu[k]; k++) {
    put(e, 0, cu[k] == '1', FDI_GOOD), put(e, 1, r[k] == '1', FDI_GOOD);
    assert_near(tick_read(e, "b.CV"), cv[k], 0.0);
    assert_near(value_of(e, "b.Q"), cv[k] >= 3, 0.0);
  }
  fdi_engine_free(e);
  /* CTD from LD = PV 2 down past 0 (Q at CV <= 0) */
  e = with_inputs("ctd", "pv = 2;", 2, (const char *[]){"CD", "LD"});
  const char *cd = "0101010", *ld = "1000000";
  const int cvd[] = {2, 1, 1, 0, 0, -1, -1};
  for (int k = 0; cd[k]; k++) {
    put(e, 0, cd[k] == '1', FDI_GOOD), put(e, 1, ld[k] == '1', FDI_GOOD);
    assert_near(tick_read(e, "b.CV"), cvd[k], 0.0);
    assert_near(value_of(e, "b.Q"), cvd[k] <= 0, 0.0);
  }
  fdi_engine_free(e);
  /* CTUD: simultaneous edges cancel; a BAD CU freezes it and does not count twice */
  e = with_inputs("ctud", "pv = 2;", 2, (const char *[]){"CU", "CD"});
  const char *u = "1011x10", *d = "0010000";
  const int cvud[] = {1, 1, 1, 1, 1, 1, 1};
  for (int k = 0; u[k]; k++) {
    put(e, 0, u[k] == '1', u[k] == 'x' ? FDI_BAD : FDI_GOOD), put(e, 1, d[k] == '1', FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (u[k] == 'x') {
      assert_int_equal(fdi_engine_read(e, ref_of(e, "b.CV")).q, FDI_BAD);
      continue;
    }
    assert_near(value_of(e, "b.CV"), cvud[k], 0.0);
  }
  fdi_engine_free(e);
}

static void test_comparisons_with_hysteresis(void **state) {
  (void)state;
  fdi_engine *e = with_inputs("gt", "b = 10.0; hysteresis = 1.0;", 1, (const char *[]){"A"});
  const double a[] = {9.0, 10.5, 9.5, 9.1, 8.9, 10.0, 10.01};
  const int q[] = {0, 1, 1, 1, 0, 0, 1};
  for (int k = 0; k < 7; k++) {
    put(e, 0, a[k], FDI_GOOD);
    assert_near(tick_read(e, "b.Q"), q[k], 0.0);
  }
  fdi_engine_free(e);
  e = with_inputs("eq", "tol = 0.5; hysteresis = 0.5;", 2, (const char *[]){"A", "B"});
  const double x[] = {1.0, 1.4, 1.9, 2.1, 1.2};
  const int qe[] = {1, 1, 1, 0, 1};
  for (int k = 0; k < 5; k++) {
    put(e, 0, x[k], FDI_GOOD), put(e, 1, 1.0, FDI_GOOD);
    assert_near(tick_read(e, "b.Q"), qe[k], 0.0);
  }
  fdi_engine_free(e);
  e = with_inputs("le", "b = 0.0;", 1, (const char *[]){"A"});
  put(e, 0, 0.0, FDI_GOOD);
  assert_near(tick_read(e, "b.Q"), 1.0, 0.0);
  put(e, 0, 1e-12, FDI_GOOD);
  assert_near(tick_read(e, "b.Q"), 0.0, 0.0);
  fdi_engine_free(e);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_and_or_xor_not_truth_tables),
      cmocka_unit_test(test_timers_at_their_edges),
      cmocka_unit_test(test_edges_and_bistables),
      cmocka_unit_test(test_counters_count_edges),
      cmocka_unit_test(test_comparisons_with_hysteresis),
  };
  return cmocka_run_group_tests_name("iec logic", tests, NULL, NULL);
}
