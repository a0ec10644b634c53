/* test_engine.c - execution order, tasks and clocks, statistics, faults, reset, embedding API. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "support.h"

static double wall(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- Test-only block types, registered through the public registry API ---------------------- */

/* test.busy: burns `ms` of CPU per scan, to provoke overruns. */
static const fdi_param_desc busy_params[] = {
    {.name = "ms", .kind = FDI_PARAM_REAL, .required = 1, .description = "time burnt per scan"}};
typedef struct {
  double ms;
} busy_state;
static fdi_status busy_init(void *s, fdi_init_ctx *ctx) {
  ((busy_state *)s)->ms = ctx->params[0].real;
  return FDI_OK;
}
static void busy_step(void *s, const fdi_io *io) {
  (void)io;
  double end = wall() + 1e-3 * ((busy_state *)s)->ms;
  while (wall() < end) {
  }
}
static const fdi_block_type busy_type = {.name = "test.busy",
                                         .summary = "burns CPU",
                                         .params = busy_params,
                                         .n_params = 1,
                                         .state_size = sizeof(busy_state),
                                         .init = busy_init,
                                         .step = busy_step};

/* test.fail: raises a fault from t_fail on, as a plant whose solver gives up would. */
static const fdi_param_desc fail_params[] = {
    {.name = "t_fail", .kind = FDI_PARAM_REAL, .required = 1, .description = "when"}};
static const fdi_port_desc fail_out[] = {{.name = "OUT", .description = "1 while healthy"}};
static fdi_status fail_init(void *s, fdi_init_ctx *ctx) {
  *(double *)s = ctx->params[0].real;
  return FDI_OK;
}
static void fail_step(void *s, const fdi_io *io) {
  io->out[0][0] = (fdi_signal){.v = 1.0, .q = FDI_GOOD};
  if (io->t >= *(double *)s - 1e-9) {
    io->out[0][0].q = FDI_BAD;
    io->fault->code = -1;
    snprintf(io->fault->msg, sizeof io->fault->msg, "solver failed, state x = %g", 42.0);
  }
}
static const fdi_block_type fail_type = {.name = "test.fail",
                                         .summary = "fails on purpose",
                                         .outputs = fail_out,
                                         .n_outputs = 1,
                                         .params = fail_params,
                                         .n_params = 1,
                                         .state_size = sizeof(double),
                                         .init = fail_init,
                                         .step = fail_step};

/* test.once: its init succeeds `inits_left` times, then refuses (a device or file gone since
 * the load), to see what a reset or a reseed makes of a block that cannot start again. It has a
 * reset of its own, which a block that did not start must not be given. */
static int inits_left;
typedef struct {
  double v;
  uint64_t seed;
  int started;
} once_state;
static const fdi_port_desc once_out[] = {{.name = "OUT", .description = "the seed's low bits"}};
static fdi_status once_init(void *s, fdi_init_ctx *ctx) {
  if (inits_left-- <= 0) {
    snprintf(ctx->msg, ctx->msg_len, "the device is gone");
    return FDI_ERR_PARAM;
  }
  once_state *o = s;
  *o = (once_state){.v = (double)(ctx->seed & 0xffff), .seed = ctx->seed, .started = 1};
  return FDI_OK;
}
static void once_reset(void *s) {
  once_state *o = s;
  o->v = o->started ? (double)(o->seed & 0xffff) : -1.0; /* -1: reset without a start */
}
static void once_step(void *s, const fdi_io *io) {
  io->out[0][0] = (fdi_signal){.v = ((once_state *)s)->v, .q = FDI_GOOD};
}
static const fdi_block_type once_type = {.name = "test.once",
                                         .summary = "starts a given number of times",
                                         .outputs = once_out,
                                         .n_outputs = 1,
                                         .state_size = sizeof(once_state),
                                         .init = once_init,
                                         .reset = once_reset,
                                         .step = once_step};

static fdi_registry *test_registry(void) {
  char err[FDI_ERR_LEN];
  fdi_registry *reg = fdi_registry_new();
  assert_non_null(reg);
  assert_int_equal(fdi_registry_add(reg, &busy_type, err, sizeof err), FDI_OK);
  assert_int_equal(fdi_registry_add(reg, &fail_type, err, sizeof err), FDI_OK);
  assert_int_equal(fdi_registry_add(reg, &once_type, err, sizeof err), FDI_OK);
  return reg;
}

static fdi_engine *load_with(fdi_registry *reg, const char *cfg) {
  char err[FDI_ERR_LEN];
  fdi_load_options opt = {.registry = reg};
  fdi_engine *e = fdi_engine_load_string(cfg, "test.cfg", &opt, err, sizeof err);
  if (!e) fail_msg("%s", err);
  return e;
}

/* ---- Order ---------------------------------------------------------------------------------- */

static void order_names(fdi_engine *e, int task, char *buf, size_t len) {
  fdi_task_info ti;
  assert_int_equal(fdi_engine_task_info(e, task, &ti), FDI_OK);
  buf[0] = '\0';
  for (int i = 0; i < ti.n_blocks; i++) {
    strncat(buf, fdi_engine_block_name(e, ti.order[i]), len - strlen(buf) - 1);
    strncat(buf, " ", len - strlen(buf) - 1);
  }
}

static void test_order_follows_data_flow_then_declaration(void **state) {
  (void)state;
  /* Declared against the flow: c <- b <- a; x and y are independent and keep their places. */
  const char *cfg = "blocks = ( { name = \"x\"; type = \"constant\"; value = 0.0; },\n"
                    "  { name = \"c\"; type = \"gain\"; },\n"
                    "  { name = \"b\"; type = \"gain\"; },\n"
                    "  { name = \"y\"; type = \"constant\"; value = 0.0; },\n"
                    "  { name = \"a\"; type = \"constant\"; value = 2.0; } );\n"
                    "connections = [ \"b.OUT -> c.IN\", \"a.OUT -> b.IN\" ];\n"
                    "base_tick = 1.0;\n";
  char first[256], again[256];
  fdi_engine *e = load_ok(cfg);
  order_names(e, 0, first, sizeof first);
  assert_string_equal(first, "x y a b c ");
  fdi_engine_free(e);
  e = load_ok(cfg);
  order_names(e, 0, again, sizeof again);
  assert_string_equal(first, again);
  /* One scan suffices for the value to cross the chain: no stale reads. */
  fdi_engine_tick(e);
  assert_near(value_of(e, "c.OUT"), 2.0, 0.0);
  fdi_engine_free(e);
}

/* ---- Tasks ---------------------------------------------------------------------------------- */

static void test_tasks_run_at_their_own_periods(void **state) {
  (void)state;
  /* Each task counts its scans with an accumulator through a delay. */
  fdi_engine *e = load_ok(
      "blocks = ( { name = \"one\"; type = \"constant\"; value = 1.0; },\n"
      "  { name = \"fast_n\"; type = \"sum\"; }, { name = \"fz\"; type = \"delay\"; },\n"
      "  { name = \"slow_n\"; type = \"sum\"; }, { name = \"sz\"; type = \"delay\"; },\n"
      "  { name = \"seen\"; type = \"gain\"; } );\n"
      "connections = [ \"one.OUT -> fast_n.IN[0]\", \"fz.OUT -> fast_n.IN[1]\", "
      "\"fast_n.OUT -> fz.IN\",\n"
      "  \"one.OUT -> slow_n.IN[0]\", \"sz.OUT -> slow_n.IN[1]\", \"slow_n.OUT -> sz.IN\",\n"
      "  \"fast_n.OUT -> seen.IN\" ];\n"
      "tasks = ( { name = \"fast\"; period = 0.1; blocks = [\"one\", \"fast_n\", \"fz\"]; },\n"
      "          { name = \"slow\"; period = 0.5; blocks = [\"slow_n\", \"sz\", \"seen\"]; } );\n");
  assert_near(fdi_engine_base_tick(e), 0.1, 0.0);
  assert_int_equal(fdi_engine_run(e, 12, 0.0), FDI_OK);
  assert_near(value_of(e, "fast_n.OUT"), 12.0, 0.0);
  assert_near(value_of(e, "slow_n.OUT"), 3.0, 0.0); /* ticks 0, 5, 10 */
  /* The slow task last ran at tick 10, after the fast task of that tick: it saw 11. */
  assert_near(value_of(e, "seen.OUT"), 11.0, 0.0);
  fdi_task_stats st;
  fdi_engine_task_stats(e, fdi_engine_find_task(e, "slow"), &st);
  assert_int_equal(st.scans, 3);
  assert_true(st.exec_min <= st.exec_mean && st.exec_mean <= st.exec_max);
  assert_int_equal(st.overruns, 0);
  /* run_task runs one task now, whatever the tick. */
  assert_int_equal(fdi_engine_run_task(e, fdi_engine_find_task(e, "slow")), FDI_OK);
  assert_near(value_of(e, "slow_n.OUT"), 4.0, 0.0);
  assert_int_equal(fdi_engine_run_task(e, 7), FDI_ERR_ARG);
  fdi_engine_free(e);
}

static void test_paced_run_follows_the_wall_clock(void **state) {
  (void)state;
  fdi_engine *e = load_ok("blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; } );\n"
                          "base_tick = 0.005;\n");
  /* 21 releases span 20 periods: at least 100 ms at real time, 50 ms at twice the speed. */
  double t0 = wall();
  assert_int_equal(fdi_engine_run(e, 21, 1.0), FDI_OK);
  assert_true(wall() - t0 >= 0.100 - 1e-4);
  t0 = wall();
  assert_int_equal(fdi_engine_run(e, 21, 2.0), FDI_OK);
  assert_true(wall() - t0 >= 0.050 - 1e-4);
  fdi_engine_free(e);
}

static void test_overruns_and_worst_lateness_are_counted(void **state) {
  (void)state;
  fdi_registry *reg = test_registry();
  fdi_engine *e = load_with(reg, "blocks = ( { name = \"b\"; type = \"test.busy\"; ms = 3.0; } );\n"
                                 "base_tick = 0.001;\n");
  assert_int_equal(fdi_engine_run(e, 10, 0.0), FDI_OK); /* virtual time: no deadlines */
  fdi_task_stats st;
  fdi_engine_task_stats(e, 0, &st);
  assert_int_equal(st.overruns, 0);
  assert_true(st.exec_min >= 3e-3);
  fdi_engine_reset(e);
  assert_int_equal(fdi_engine_run(e, 10, 1.0), FDI_OK); /* 3 ms of work in a 1 ms period */
  fdi_engine_task_stats(e, 0, &st);
  assert_int_equal(st.scans, 10);
  assert_int_equal(st.overruns, 10);
  assert_true(st.worst_late >= 2e-3);
  fdi_engine_free(e);
  fdi_registry_free(reg);
}

/* ---- Faults and reset ----------------------------------------------------------------------- */

static void test_block_fault_stops_the_run_and_names_block_and_time(void **state) {
  (void)state;
  fdi_registry *reg = test_registry();
  fdi_engine *e =
      load_with(reg, "blocks = ( { name = \"plant\"; type = \"test.fail\"; t_fail = 0.3; } );\n"
                     "base_tick = 0.1;\n");
  assert_int_equal(fdi_engine_run(e, 10, 0.0), FDI_ERR_RUNTIME);
  assert_string_equal(fdi_engine_error(e),
                      "t = 0.3 s: block 'plant' (test.fail): solver failed, state x = 42");
  assert_int_equal(fdi_engine_read(e, ref_of(e, "plant.OUT")).q, FDI_BAD);
  assert_int_equal(fdi_engine_tick(e), FDI_ERR_RUNTIME); /* stays stopped */
  assert_int_equal(fdi_engine_tick_begin(e), FDI_ERR_RUNTIME);
  fdi_engine_reset(e);
  assert_string_equal(fdi_engine_error(e), "");
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  fdi_engine_free(e);
  fdi_registry_free(reg);
}

static void test_reset_replays_the_run_exactly(void **state) {
  (void)state;
  fdi_engine *e = load_ok("seed = 3;\n"
                          "blocks = ( { name = \"u\"; type = \"source.step\"; t0 = 0.5; },\n"
                          "  { name = \"f\"; type = \"lag\"; T = 0.3; },\n"
                          "  { name = \"n\"; type = \"fault.noise\"; sigma = 0.1; },\n"
                          "  { name = \"m\"; type = \"moving_average\"; window = 5; },\n"
                          "  { name = \"z\"; type = \"delay\"; samples = 2; } );\n"
                          "connections = [ \"u.OUT -> f.IN\", \"f.OUT -> n.IN\", \"n.OUT -> "
                          "m.IN\", \"m.OUT -> z.IN\" ];\n"
                          "base_tick = 0.05;\n");
  enum { N = 200 };
  static double first[N];
  for (int k = 0; k < N; k++) fdi_engine_tick(e), first[k] = value_of(e, "z.OUT");
  fdi_engine_reset(e);
  assert_near(fdi_engine_time(e), 0.0, 0.0);
  for (int k = 0; k < N; k++) {
    fdi_engine_tick(e);
    assert_true(value_of(e, "z.OUT") == first[k]);
  }
  fdi_engine_free(e);
}

/* A reseed draws every block again from the new seed, as a load with it would; a block whose
 * init refuses the second time stops the engine with its name and reason, and no tick runs. */
static void test_reseed_is_a_load_with_that_seed_or_says_why_not(void **state) {
  (void)state;
  fdi_registry *reg = test_registry();
  const char *cfg = "seed = 5;\nblocks = ( { name = \"b\"; type = \"test.once\"; } );\n"
                    "base_tick = 0.1;\n";
  inits_left = 3;
  fdi_engine *fresh =
      load_with(reg, "seed = 9;\nblocks = ( { name = \"b\"; type = \"test.once\"; } );\n"
                     "base_tick = 0.1;\n");
  fdi_engine *e = load_with(reg, cfg);
  assert_int_equal(fdi_engine_tick(fresh), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  double at5 = value_of(e, "b.OUT"), at9 = value_of(fresh, "b.OUT");
  assert_true(at5 != at9); /* the seed reaches the block */
  assert_int_equal(fdi_engine_reseed(e, 9), FDI_OK);
  assert_int_equal(fdi_engine_seed(e), 9);
  assert_near(fdi_engine_time(e), 0.0, 0.0);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_true(value_of(e, "b.OUT") == at9);
  /* the fourth init refuses */
  assert_int_equal(fdi_engine_reseed(e, 5), FDI_ERR_RUNTIME);
  assert_string_equal(fdi_engine_error(e),
                      "block 'b' (test.once): cannot be initialised again: the device is gone");
  assert_int_equal(fdi_engine_tick(e), FDI_ERR_RUNTIME);
  /* a reset runs its init, not its reset, since its state was never made: it starts with seed
   * 5's value when the device is back */
  inits_left = 1;
  fdi_engine_reset(e);
  assert_string_equal(fdi_engine_error(e), "");
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_true(value_of(e, "b.OUT") == at5);
  fdi_engine_reset(e); /* started: its own reset now */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_true(value_of(e, "b.OUT") == at5);
  assert_int_equal(fdi_engine_reseed(e, 5), FDI_ERR_RUNTIME);
  fdi_engine_free(e); /* no destroy owed for the block that did not start */
  fdi_engine_free(fresh);
  fdi_registry_free(reg);
}

/* ---- Embedding API -------------------------------------------------------------------------- */

static void test_find_resolves_and_rejects_references(void **state) {
  (void)state;
  fdi_engine *e = load_ok("blocks = ( { name = \"x\"; type = \"input\"; width = 2; },\n"
                          "  { name = \"s\"; type = \"sum\"; } );\n"
                          "connections = [ \"x.OUT -> s.IN\" ];\n"
                          "base_tick = 1.0;\n");
  fdi_ref r;
  assert_int_equal(fdi_engine_find(e, "x.OUT[1]", &r), FDI_OK);
  assert_int_equal(r.element, 1);
  fdi_engine_write(e, r, 5.0, FDI_GOOD);
  fdi_engine_write(e, ref_of(e, "x.OUT"), 2.0, FDI_GOOD);
  fdi_engine_tick(e);
  /* An input port reads what the block saw this scan. */
  assert_near(value_of(e, "s.IN[1]"), 5.0, 0.0);
  assert_near(value_of(e, "s.OUT"), 7.0, 0.0);
  assert_int_equal(fdi_engine_find(e, "x", &r), FDI_ERR_ARG);
  assert_non_null(strstr(fdi_engine_error(e), "expected '.'"));
  assert_int_equal(fdi_engine_tick(e), FDI_OK); /* a failed lookup is no fault of the run */
  assert_int_equal(fdi_engine_find(e, "x.OUT[2]", &r), FDI_ERR_NOT_FOUND);
  assert_non_null(strstr(fdi_engine_error(e), "index 2 out of range (width 2)"));
  assert_int_equal(fdi_engine_find(e, "q.OUT", &r), FDI_ERR_NOT_FOUND);
  assert_int_equal(fdi_engine_find(e, "s.PV", &r), FDI_ERR_NOT_FOUND);
  /* Only `input` blocks take writes; the diagram's own signals are not the host's to set. */
  assert_int_equal(fdi_engine_write(e, ref_of(e, "s.OUT"), 1.0, FDI_GOOD), FDI_ERR_ARG);
  assert_non_null(strstr(fdi_engine_error(e), "not an `input` block"));
  assert_near(value_of(e, "s.OUT"), 7.0, 0.0);
  fdi_engine_free(e);
}

static void test_registry_refuses_duplicates_and_incomplete_types(void **state) {
  (void)state;
  char err[FDI_ERR_LEN];
  fdi_registry *reg = fdi_registry_new();
  fdi_block_type dup = busy_type;
  dup.name = "gain";
  assert_int_equal(fdi_registry_add(reg, &dup, err, sizeof err), FDI_ERR_ARG);
  assert_string_equal(err,
                      "duplicate block type 'gain': a type of that name is already registered");
  fdi_block_type nostep = busy_type;
  nostep.step = NULL;
  assert_int_equal(fdi_registry_add(reg, &nostep, err, sizeof err), FDI_ERR_ARG);
  assert_non_null(strstr(err, "lacks an init or step function"));
  int n = fdi_registry_count(reg);
  assert_int_equal(fdi_registry_add(reg, &busy_type, err, sizeof err), FDI_OK);
  assert_int_equal(fdi_registry_count(reg), n + 1);
  assert_ptr_equal(fdi_registry_find(reg, "test.busy"), &busy_type);
  fdi_registry_free(reg);
}

/* Scan timing is sampled: every stats_every-th scan (16 by default, the first always) is timed,
 * 1 times every scan; overruns of a paced run are counted on every scan whatever the sampling;
 * a bad stats_every is refused with its line. */
static void test_scan_timing_is_sampled(void **state) {
  (void)state;
  static const struct {
    const char *key;
    uint64_t timed;
  } cases[] = {{"", 7}, {"stats_every = 1;\n", 100}, {"stats_every = 30;\n", 4}};
  for (int i = 0; i < 3; i++) {
    char cfg[512];
    snprintf(cfg, sizeof cfg,
             "%sblocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; } );\n"
             "base_tick = 0.1;\n",
             cases[i].key);
    fdi_engine *e = load_ok(cfg);
    assert_int_equal(fdi_engine_run(e, 100, 0.0), FDI_OK);
    fdi_task_stats st;
    fdi_engine_task_stats(e, 0, &st);
    assert_int_equal(st.scans, 100);
    assert_int_equal(st.timed, cases[i].timed); /* scans 0, 16, .., 96; all; 0, 30, 60, 90 */
    assert_true(st.exec_min <= st.exec_mean && st.exec_mean <= st.exec_max && st.exec_max > 0.0);
    fdi_engine_free(e);
  }
  const char *msg =
      load_fails("stats_every = 0;\nbase_tick = 0.1;\n"
                 "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; } );\n");
  assert_non_null(strstr(msg, "test.cfg:1: stats_every must be an integer from 1 to 1000000"));
}

/* The execution order of a large random diagram (600 blocks, sums fed by any earlier-declared
 * or later-declared block without a cycle, the declaration order shuffled) is the order the
 * rule gives, recomputed here the slow way: at each step the ready block declared first. */
static void test_order_of_a_large_diagram_is_the_rules(void **state) {
  (void)state;
  enum { N = 600 };
  static int rank[N], src[N][2], pos_of[N];
  uint64_t r = 99;
  for (int i = 0; i < N; i++) rank[i] = i; /* rank: position in the data flow */
  for (int i = N - 1; i > 0; i--) {        /* declaration order: a shuffle of the data flow */
    r = r * 6364136223846793005ULL + 1442695040888963407ULL;
    int j = (int)((r >> 33) % (uint64_t)(i + 1)), t = rank[i];
    rank[i] = rank[j], rank[j] = t;
  }
  for (int i = 0; i < N; i++) pos_of[rank[i]] = i; /* block declared at i has flow rank rank[i] */
  static char cfg[N * 160];
  int at = snprintf(cfg, sizeof cfg, "base_tick = 1.0;\nblocks = (\n");
  for (int i = 0; i < N; i++)
    at += snprintf(cfg + at, sizeof cfg - (size_t)at, "%s{ name = \"b%d\"; type = %s; }",
                   i ? ",\n" : "", i, rank[i] < 2 ? "\"constant\"; value = 1.0" : "\"sum\"");
  at += snprintf(cfg + at, sizeof cfg - (size_t)at, ");\nconnections = [\n");
  int first = 1;
  for (int i = 0; i < N; i++) {
    if (rank[i] < 2) continue;
    for (int k = 0; k < 2; k++) { /* two sources of lower flow rank */
      r = r * 6364136223846793005ULL + 1442695040888963407ULL;
      int fr = (int)((r >> 33) % (uint64_t)rank[i]);
      src[i][k] = pos_of[fr];
      at += snprintf(cfg + at, sizeof cfg - (size_t)at, "%s\"b%d.OUT -> b%d.IN[%d]\"",
                     first ? "" : ",\n", src[i][k], i, k);
      first = 0;
    }
  }
  snprintf(cfg + at, sizeof cfg - (size_t)at, "\n];\n");
  fdi_engine *e = load_ok(cfg);
  fdi_task_info info;
  assert_int_equal(fdi_engine_task_info(e, 0, &info), FDI_OK);
  assert_int_equal(info.n_blocks, N);
  static int done[N];
  memset(done, 0, sizeof done);
  for (int step = 0; step < N; step++) {
    int pick = -1;
    for (int i = 0; i < N && pick < 0; i++) {
      if (done[i]) continue;
      int ready = rank[i] < 2 || (done[src[i][0]] && done[src[i][1]]);
      if (ready) pick = i;
    }
    assert_int_equal(info.order[step], pick);
    done[pick] = 1;
  }
  fdi_engine_free(e);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_scan_timing_is_sampled),
      cmocka_unit_test(test_order_follows_data_flow_then_declaration),
      cmocka_unit_test(test_order_of_a_large_diagram_is_the_rules),
      cmocka_unit_test(test_tasks_run_at_their_own_periods),
      cmocka_unit_test(test_paced_run_follows_the_wall_clock),
      cmocka_unit_test(test_overruns_and_worst_lateness_are_counted),
      cmocka_unit_test(test_block_fault_stops_the_run_and_names_block_and_time),
      cmocka_unit_test(test_reset_replays_the_run_exactly),
      cmocka_unit_test(test_reseed_is_a_load_with_that_seed_or_says_why_not),
      cmocka_unit_test(test_find_resolves_and_rejects_references),
      cmocka_unit_test(test_registry_refuses_duplicates_and_incomplete_types),
  };
  return cmocka_run_group_tests_name("engine", tests, NULL, NULL);
}
