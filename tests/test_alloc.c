/* test_alloc.c - scans allocate nothing, in our code or in the libraries under it (CVODE); the
 * counter is tests/alloc_counter.c. */
#include <libconfig.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc_counter.h"
#include "fdi/sim.h"
#include "support.h"

#define SKIP_UNDER_VALGRIND()                                                                      \
  do {                                                                                             \
    if (!alloc_counter_live()) skip();                                                             \
  } while (0)

/* Every built-in type, with vectors, windows, a loop through a delay and two rates. */
static const char *diagram =
    "seed = 11;\n"
    "blocks = (\n"
    "  { name = \"sp\"; type = \"source.step\"; t0 = 1.0; final = 2.0; },\n"
    "  { name = \"ramp\"; type = \"source.ramp\"; slope = 0.1; },\n"
    "  { name = \"wave\"; type = \"source.sine\"; frequency = 0.2; },\n"
    "  { name = \"host\"; type = \"input\"; width = 2; },\n"
    "  { name = \"c\"; type = \"constant\"; value = [1.0, 2.0]; },\n"
    "  { name = \"err\"; type = \"sum\"; signs = [1.0, -1.0]; },\n"
    "  { name = \"k\"; type = \"gain\"; k = 0.5; },\n"
    "  { name = \"sat\"; type = \"limit\"; lo = -1.0; hi = 1.0; },\n"
    "  { name = \"plant\"; type = \"lag\"; T = 2.0; },\n"
    "  { name = \"z\"; type = \"delay\"; samples = 3; },\n"
    "  { name = \"meas\"; type = \"fault.noise\"; sigma = 0.01; },\n"
    "  { name = \"bias\"; type = \"fault.bias\"; bias = 0.2; t_start = 50.0; },\n"
    "  { name = \"cal\"; type = \"fault.gain\"; gamma = 0.98; t_start = 60.0; },\n"
    "  { name = \"dr\"; type = \"fault.drift\"; rate = 0.01; t_start = 70.0; },\n"
    "  { name = \"st\"; type = \"fault.stuck\"; t_start = 80.0; },\n"
    "  { name = \"avg\"; type = \"moving_average\"; window = 20; },\n"
    "  { name = \"prod\"; type = \"product\"; n = 3; } );\n"
    "connections = [ \"sp.OUT -> err.IN[0]\", \"z.OUT -> err.IN[1]\", \"err.OUT -> k.IN\",\n"
    "  \"k.OUT -> sat.IN\", \"sat.OUT -> plant.IN\", \"plant.OUT -> meas.IN\", \"meas.OUT -> "
    "bias.IN\",\n"
    "  \"bias.OUT -> cal.IN\", \"cal.OUT -> dr.IN\", \"dr.OUT -> st.IN\", \"st.OUT -> z.IN\",\n"
    "  \"st.OUT -> avg.IN\", \"ramp.OUT -> prod.IN[0]\", \"wave.OUT -> prod.IN[1]\",\n"
    "  \"host.OUT[1] -> prod.IN[2]\" ];\n"
    "tasks = ( { name = \"fast\"; period = 0.1; blocks = [\"sp\", \"err\", \"k\", \"sat\", "
    "\"plant\", "
    "\"meas\", \"bias\", \"cal\", \"dr\", \"st\", \"z\", \"c\", \"host\"]; },\n"
    "  { name = \"slow\"; period = 0.5; blocks = [\"avg\", \"ramp\", \"wave\", \"prod\"]; } );\n";

static void test_scans_allocate_nothing(void **state) {
  (void)state;
  SKIP_UNDER_VALGRIND();
  fdi_engine *e = load_ok(diagram);
  fdi_ref in = ref_of(e, "host.OUT[1]"), out = ref_of(e, "avg.OUT");
  fdi_task_stats st;
  alloc_counter_start();
  double last = 0.0;
  for (int k = 0; k < 100000; k++) { /* the host's cycle: write, scan, read */
    fdi_engine_write(e, in, 0.001 * k, k % 97 ? FDI_GOOD : FDI_BAD);
    fdi_engine_tick(e);
    last = fdi_engine_read(e, out).v;
  }
  fdi_engine_run(e, 20, 50.0); /* paced: sleeping and timing must not allocate either */
  fdi_engine_task_stats(e, 0, &st);
  fdi_engine_reset(e);
  fdi_engine_run(e, 1000, 0.0);
  long calls = alloc_counter_stop();
  assert_int_equal(calls, 0);
  assert_true(isfinite(last) && last != 0.0); /* the diagram really ran */
  assert_int_equal(st.scans, 100020);
  fdi_engine_free(e);
}

static void test_closed_loop_plant_scans_allocate_nothing(void **state) {
  (void)state;
  SKIP_UNDER_VALGRIND();
  fdi_engine *e = load_file_ok("configs/three_tank_lq.cfg", NULL);
  fdi_engine_run(e, 10, 0.0); /* CVODE's first steps */
  alloc_counter_start();
  fdi_status st = fdi_engine_run(e, 20000, 0.0);
  fdi_engine_reset(e); /* CVodeReInit too */
  fdi_engine_run(e, 100, 0.0);
  long calls = alloc_counter_stop();
  assert_int_equal(st, FDI_OK);
  assert_int_equal(calls, 0);
  assert_near(value_of(e, "tank.H1"), 400.0, 10.0);
  fdi_engine_free(e);
}

static void test_the_counter_sees_allocations(void **state) {
  (void)state;
  SKIP_UNDER_VALGRIND();
  /* The counter is live: loading allocates, and the counter notices. */
  alloc_counter_start();
  fdi_engine *e = load_ok(diagram);
  assert_true(alloc_counter_stop() > 50);
  fdi_engine_free(e);
#ifndef FDI_ALLOC_WRAP
  /* ... including allocations made inside a shared library (libconfig here). */
  config_t cfg;
  alloc_counter_start();
  config_init(&cfg);
  int ok = config_read_string(&cfg, "a = [1.0, 2.0]; b = \"text\";");
  config_destroy(&cfg);
  assert_int_equal(ok, CONFIG_TRUE);
  assert_true(alloc_counter_stop() > 0);
#endif
}

/* Every allocation of a config load failed in turn, as Lua's test allocator and SQLite's fault
 * injection do: each time the load refuses cleanly (NULL and a message, no crash; nothing leaks
 * under make check's LeakSanitizer), and once the n-th is past the last the load succeeds. It
 * found three crashes in fdi_engine_free on a half-built engine (a count set, its array not).
 * The diagram has a plant (CVODE's allocations), an alarm board, windows and a plugin-free
 * registry: every kind of memory a load takes. */
static void test_a_failed_allocation_anywhere_in_a_load_is_refused_cleanly(void **state) {
  (void)state;
  SKIP_UNDER_VALGRIND();
  static const char *cfg =
      "base_tick = 0.1;\n"
      "blocks = ( { name = \"u\"; type = \"source.step\"; t0 = 1.0; final = 2.0; },\n"
      "  { name = \"p\"; type = \"plant.first_order\"; K = 2.0; T = 5.0; },\n"
      "  { name = \"avg\"; type = \"moving_average\"; window = 20; },\n"
      "  { name = \"th\"; type = \"threshold\"; width = 1; method = \"fixed\"; learn = 0; },\n"
      "  { name = \"board\"; type = \"alarm\"; names = [\"high\"]; } );\n"
      "connections = [ \"u.OUT -> p.U\", \"p.Y -> avg.IN\", \"avg.OUT -> th.R\",\n"
      "  \"th.SYMPTOM -> board.IN\" ];\n";
  fdi_load_options plants = {.add_types = fdi_sim_add_types};
  char err[FDI_ERR_LEN];
  long n, refused = 0;
  for (n = 1; n < 100000; n++) {
    err[0] = '\0';
    alloc_counter_fail_at(n);
    alloc_counter_start();
    fdi_engine *e = fdi_engine_load_string(cfg, "fail.cfg", &plants, err, sizeof err);
    alloc_counter_stop();
    long failed = alloc_counter_failed();
    alloc_counter_fail_at(0);
    if (!failed) { /* past the last allocation: it loaded, and runs */
      assert_non_null(e);
      for (int k = 0; k < 30; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
      fdi_engine_free(e);
      break;
    }
    if (e) { /* the failure was survived (a cache, a buffer retried): it must still run */
      for (int k = 0; k < 30; k++) assert_int_equal(fdi_engine_tick(e), FDI_OK);
      fdi_engine_free(e);
      continue;
    }
    refused++;
    if (!err[0]) fail_msg("allocation %ld failed: refused, but with no message", n);
  }
  print_message("%ld allocations in the load; each failed in turn: %ld refusals, each with a "
                "message\n",
                n - 1, refused);
  assert_true(n > 20 && n < 100000);
  assert_true(refused > 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_a_failed_allocation_anywhere_in_a_load_is_refused_cleanly),
      cmocka_unit_test(test_scans_allocate_nothing),
      cmocka_unit_test(test_closed_loop_plant_scans_allocate_nothing),
      cmocka_unit_test(test_the_counter_sees_allocations),
  };
  return cmocka_run_group_tests_name("allocation", tests, NULL, NULL);
}
