/* test_config_errors.c - every config error names the file, the line and the thing at fault. */
#include <stdio.h>
#include <string.h>

#include "fdi/sim.h"
#include "support.h"

/* Loading must fail with "test.cfg:LINE:" and every fragment in the message. */
static void expect_error(const char *cfg, int line, const char *frag1, const char *frag2) {
  const char *msg = load_fails(cfg);
  char where[64];
  snprintf(where, sizeof where, "test.cfg:%d: ", line);
  if (strncmp(msg, where, strlen(where)) != 0) fail_msg("expected '%s...', got: %s", where, msg);
  if (frag1 && !strstr(msg, frag1)) fail_msg("expected '%s' in: %s", frag1, msg);
  if (frag2 && !strstr(msg, frag2)) fail_msg("expected '%s' in: %s", frag2, msg);
}

/* Two blocks and a task: line 1 base_tick, lines 2-3 blocks, line 4 connections. */
#define PRELUDE "base_tick = 0.1;\n"

static void test_syntax_error_names_line(void **state) {
  (void)state;
  expect_error(PRELUDE
               "blocks = (\n  { name = \"a\"; type = \"gain\"; }\n  { name = \"b\"; }\n);\n",
               4, "syntax error", NULL);
}

static void test_unknown_type(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = (\n  { name = \"a\"; type = \"pid_magic\"; }\n);\n", 3,
               "unknown type 'pid_magic'", "block 'a'");
}

static void test_unknown_block_in_connection(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; } );\n"
                       "connections = [\n \"a.OUT -> nosuch.IN\"\n];\n",
               4, "unknown block 'nosuch'", NULL);
}

static void test_unknown_port_lists_the_ports(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"g\"; type = \"gain\"; } );\n"
                       "connections = [ \"a.OUT -> g.INPUT\" ];\n",
               4, "no input port 'INPUT'", "its inputs: IN");
}

static void test_connection_from_an_input_is_refused(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"g\"; type = \"gain\"; },\n"
                       "  { name = \"h\"; type = \"gain\"; } );\n"
                       "connections = [ \"g.IN -> h.IN\" ];\n",
               4, "'IN' is an input of block 'g'", NULL);
}

static void test_width_mismatch(void **state) {
  (void)state;
  expect_error(PRELUDE
               "blocks = ( { name = \"a\"; type = \"constant\"; value = [1.0, 2.0, 3.0]; },\n"
               "  { name = \"s\"; type = \"sum\"; } );\n"
               "connections = [ \"a.OUT -> s.IN\" ];\n",
               4, "width mismatch", "3 elements to 2");
}

static void test_element_index_out_of_range(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = [1.0, 2.0]; },\n"
                       "  { name = \"g\"; type = \"gain\"; } );\n"
                       "connections = [\n\"a.OUT[2] -> g.IN\" ];\n",
               5, "index 2 is out of range", "a.OUT has 2 elements");
}

static void test_required_input_unconnected(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"g\"; type = \"gain\"; } );\n",
               3, "block 'g' (gain): required input 'IN' is not connected", NULL);
}

static void test_partially_connected_vector_input(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"s\"; type = \"sum\"; signs = [1.0, 1.0, 1.0]; } );\n"
                       "connections = [ \"a.OUT -> s.IN[0]\", \"a.OUT -> s.IN[2]\" ];\n",
               3, "input IN[1] is not connected", NULL);
}

static void test_input_driven_twice(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"g\"; type = \"gain\"; } );\n"
                       "connections = [\n  \"a.OUT -> g.IN\",\n  \"a.OUT -> g.IN[0]\"\n];\n",
               6, "input g.IN[0] is already driven (line 5)", NULL);
}

static void test_duplicate_instance_name(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = (\n  { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"a\"; type = \"constant\"; value = 2.0; } );\n",
               4, "duplicate block name 'a' (first defined on line 3)", NULL);
}

static void test_invalid_instance_name(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"tank.1\"; type = \"constant\"; value = 1.0; } );\n",
               2, "block name 'tank.1' is not valid", NULL);
}

static void test_parameter_missing(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"f\"; type = \"lag\"; K = 2.0; } );\n"
                       "connections = [ \"a.OUT -> f.IN\" ];\n",
               3, "block 'f' (lag): parameter 'T' is missing", "time constant, s");
}

static void test_parameter_of_wrong_kind(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"f\"; type = \"lag\";\n    T = \"fast\"; } );\n"
                       "connections = [ \"a.OUT -> f.IN\" ];\n",
               4, "parameter 'T' must be a real number, not a string", NULL);
  expect_error(PRELUDE "blocks = ( { name = \"m\"; type = \"moving_average\"; window = 2.5; } );\n",
               2, "parameter 'window' must be an integer, not 2.5", NULL);
  expect_error(PRELUDE
               "blocks = ( { name = \"a\"; type = \"constant\";\n value = (1.0, \"x\"); } );\n",
               3, "parameter 'value'[1] must be a number, not a string", NULL);
}

static void test_parameter_out_of_range(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"f\"; type = \"lag\"; T = -0.5; } );\n"
                       "connections = [ \"a.OUT -> f.IN\" ];\n",
               3, "parameter 'T' = -0.5 is out of range: must be > 0", NULL);
}

static void test_enum_value_not_in_list(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"s\"; type = \"fault.stuck\"; mode = \"frozen\"; } );\n"
                       "connections = [ \"a.OUT -> s.IN\" ];\n",
               3, "mode' = \"frozen\" is not one of: hold, value", NULL);
}

static void test_unknown_parameter_lists_the_parameters(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"f\"; type = \"lag\";\n  T = 1.0;\n  tau = 2.0; } );\n"
                       "connections = [ \"a.OUT -> f.IN\" ];\n",
               5, "has no parameter 'tau'", "its parameters: K, T, initial");
}

static void test_init_check_names_parameter_line(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"l\"; type = \"limit\"; lo = 5.0;\n    hi = 1.0; } );\n"
                       "connections = [ \"a.OUT -> l.IN\" ];\n",
               4, "block 'l' (limit): parameter 'hi': hi (1) must not be below lo (5)", NULL);
}

static void test_cycle_without_delay_names_blocks(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"one\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"acc\"; type = \"sum\"; },\n"
                       "  { name = \"g\"; type = \"gain\"; } );\n"
                       "connections = [ \"one.OUT -> acc.IN[0]\",\n \"acc.OUT -> g.IN\",\n"
                       " \"g.OUT -> acc.IN[1]\" ];\n",
               7, "algebraic loop without a delay in task 'main'", "acc -> g -> acc");
}

static void test_unknown_plugin(void **state) {
  (void)state;
  expect_error(PRELUDE "plugins = [\n \"no/such/plugin.so\" ];\n"
                       "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; } );\n",
               3, "cannot load plugin 'no/such/plugin.so'", NULL);
}

static void test_bad_connection_syntax(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"g\"; type = \"gain\"; } );\n"
                       "connections = [ \"a.OUT => g.IN\" ];\n",
               4, "has no '->'", NULL);
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"g\"; type = \"gain\"; } );\n"
                       "connections = [ \"a -> g.IN\" ];\n",
               4, "expected '.' between block and port", NULL);
}

static void test_unknown_top_level_setting(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; } );\n"
                       "conections = [ ];\n",
               3, "unknown setting 'conections'", NULL);
}

static void test_task_errors(void **state) {
  (void)state;
  const char *blocks = "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
                       "  { name = \"b\"; type = \"constant\"; value = 2.0; } );\n";
  char cfg[1024];
  snprintf(cfg, sizeof cfg,
           "%stasks = ( { name = \"fast\"; period = 0.1; blocks = [\"a\"]; },\n"
           "  { name = \"slow\"; period = 0.25; blocks = [\"b\"]; } );\n",
           blocks);
  expect_error(
      cfg, 4, "task 'slow': period 0.25 s is not an integer multiple of the base tick 0.1 s", NULL);
  snprintf(cfg, sizeof cfg, "%stasks = ( { name = \"fast\"; period = 0.1; blocks = [\"a\"]; } );\n",
           blocks);
  expect_error(cfg, 2, "block 'b' is in no task", NULL);
  snprintf(cfg, sizeof cfg,
           "%stasks = ( { name = \"fast\"; period = 0.1; blocks = [\"a\", \"b\"]; },\n"
           "  { name = \"slow\"; period = 0.2; blocks = [\"b\"]; } );\n",
           blocks);
  expect_error(cfg, 4, "block 'b' is already in task 'fast' (line 3)", NULL);
  snprintf(cfg, sizeof cfg,
           "%stasks = ( { name = \"fast\"; period = 0.1; blocks = [\"a\", \"x\"]; } );\n", blocks);
  expect_error(cfg, 3, "task 'fast': unknown block 'x'", NULL);
  snprintf(cfg, sizeof cfg,
           "%stasks = ( { name = \"fast\"; period = -1.0; blocks = [\"a\", \"b\"]; } );\n", blocks);
  expect_error(cfg, 3, "task 'fast': period must be a number of seconds from 1e-06 to 1e+07", NULL);
  snprintf(cfg, sizeof cfg,
           "%stasks = ( { name = \"fast\"; period = 1e-300; blocks = [\"a\", \"b\"]; } );\n",
           blocks);
  expect_error(cfg, 3, "task 'fast': period must be a number of seconds from 1e-06", NULL);
}

/* Numbers libconfig would take silently but wrongly: every one refused, with its line. */
static void test_numbers_that_overflow_are_refused(void **state) {
  (void)state;
  const char *tail = "tasks = ( { name = \"t\"; period = 0.1; blocks = [\"a\"]; } );\n";
  char cfg[12000], digits[6000];
  /* A period, a gain, a duration written as 1e999 (infinity to libconfig). */
  snprintf(cfg, sizeof cfg,
           "blocks = ( { name = \"a\"; type = \"lag\"; T = 1.0;\n  K = 1e999; } );\n%s", tail);
  expect_error(cfg, 2, "'K': the number is too large for a double", NULL);
  snprintf(cfg, sizeof cfg,
           "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; } );\n%s"
           "sim = { duration = 1e999; };\n",
           tail);
  expect_error(cfg, 3, "'duration': the number is too large for a double", NULL);
  /* A 5000-digit literal, as a real and as an integer. */
  memset(digits, '9', 5000);
  digits[5000] = '\0';
  snprintf(cfg, sizeof cfg, "blocks = ( { name = \"a\"; type = \"lag\"; T = %s.0; } );\n%s", digits,
           tail);
  expect_error(cfg, 1, "'T': the number is too large for a double", NULL);
  snprintf(cfg, sizeof cfg,
           "seed = %s;\nblocks = ( { name = \"a\"; type = \"lag\"; T = 1.0; } );\n%s", digits,
           tail);
  expect_error(cfg, 1,
               "the integer 9999999999999999999999999999999999999999... does not fit in 32 bits",
               NULL);
  /* Integers beyond 32 bits wrap in libconfig 1.5 unless written with L. */
  snprintf(cfg, sizeof cfg,
           "blocks = ( { name = \"a\"; type = \"moving_average\";\n  window = 4294967297; } );\n%s",
           tail);
  expect_error(cfg, 2, "the integer 4294967297 does not fit in 32 bits",
               "write it with an L suffix");
  snprintf(cfg, sizeof cfg,
           "seed = 4294967296;\nblocks = ( { name = \"a\"; type = \"lag\"; T = 1.0; } );\n%s",
           tail);
  expect_error(cfg, 1, "the integer 4294967296 does not fit in 32 bits", NULL);
  snprintf(cfg, sizeof cfg,
           "seed = 1;\nblocks = ( { name = \"a\"; type = \"moving_average\"; window = 0x1FFFFFFFF; "
           "} );\n%s",
           tail);
  expect_error(cfg, 2, "the integer 0x1FFFFFFFF does not fit in 32 bits", NULL);
  /* With L: a 64-bit seed is read as written; in a string or a comment nothing is checked. */
  snprintf(cfg, sizeof cfg,
           "seed = 4294967296L; # 99999999999\ndescription = \"99999999999\";\n"
           "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; } );\n%s",
           tail);
  fdi_engine *e = load_ok(cfg);
  assert_true(fdi_engine_seed(e) == 4294967296ull);
  fdi_engine_free(e);
  /* An integer parameter too large for its kind, a real one near the double's limit. */
  snprintf(cfg, sizeof cfg,
           "blocks = ( { name = \"a\"; type = \"moving_average\"; window = 1e12; } );\n%s", tail);
  expect_error(cfg, 1, "parameter 'window' = 1000000000000 is too large", NULL);
  /* Arrays: the length rule says what it needs ("at least 1", not "1 to 0"). */
  snprintf(cfg, sizeof cfg, "blocks = ( { name = \"a\"; type = \"constant\"; value = []; } );\n%s",
           tail);
  expect_error(cfg, 1, "parameter 'value' has 0 elements; it needs at least 1", NULL);
}

/* The same check in a file @include pulls in: named with its own file and line (it was not
 * scanned, and libconfig read 4294967297 as 1). */
static void test_numbers_that_overflow_in_an_included_file_are_refused(void **state) {
  (void)state;
  char part[512], main_cfg[512], err[FDI_ERR_LEN];
  snprintf(part, sizeof part, "%s/tests/inc_part.cfg", build_dir());
  snprintf(main_cfg, sizeof main_cfg, "%s/tests/inc_main.cfg", build_dir());
  write_text(part, "%s",
             "# the blocks\nblocks = ( { name = \"d\"; type = \"delay\";\n"
             "  samples = 4294967297; } );\n");
  write_text(main_cfg, "%s", "base_tick = 0.1;\n@include \"inc_part.cfg\"\n");
  assert_null(fdi_engine_load(main_cfg, NULL, err, sizeof err));
  if (!strstr(err, "inc_part.cfg:3: the integer 4294967297 does not fit in 32 bits") ||
      !strstr(err, "(included from "))
    fail_msg("%s", err);
  /* and a good included file loads */
  write_text(part, "%s",
             "blocks = ( { name = \"c\"; type = \"constant\"; value = 1.0; },\n"
             "  { name = \"d\"; type = \"delay\"; samples = 3; } );\n"
             "connections = [ \"c.OUT -> d.IN\" ];\n");
  fdi_engine *e = fdi_engine_load(main_cfg, NULL, err, sizeof err);
  if (!e) fail_msg("%s", err);
  fdi_engine_free(e);
}

/* No registry is process-wide: an engine knows the plants only when its load options add them
 * (or its registry has them), and two engines loaded with and without them do not affect each
 * other. */
static void test_plant_types_come_from_the_load_options_not_from_a_global(void **state) {
  (void)state;
  char err[FDI_ERR_LEN];
  const char *cfg = "base_tick = 0.1;\n"
                    "blocks = ( { name = \"u\"; type = \"constant\"; value = 1.0; },\n"
                    "  { name = \"p\"; type = \"plant.first_order\"; K = 1.0; T = 2.0; } );\n"
                    "connections = [ \"u.OUT -> p.U\" ];\n";
  assert_null(fdi_engine_load_string(cfg, "plain.cfg", NULL, err, sizeof err));
  assert_non_null(strstr(err, "unknown type 'plant.first_order'"));
  assert_non_null(strstr(err, "add_types = fdi_sim_add_types"));
  fdi_load_options with = {.add_types = fdi_sim_add_types};
  fdi_engine *e = fdi_engine_load_string(cfg, "plants.cfg", &with, err, sizeof err);
  if (!e) fail_msg("%s", err);
  fdi_engine_free(e);
  assert_null(fdi_engine_load_string(cfg, "plain.cfg", NULL, err, sizeof err)); /* still none */
  fdi_registry *reg = fdi_registry_new();
  assert_null(fdi_registry_find(reg, "plant.three_tank"));
  assert_int_equal(fdi_sim_add_types(reg), FDI_OK);
  assert_non_null(fdi_registry_find(reg, "plant.three_tank"));
  assert_int_not_equal(fdi_sim_add_types(reg), FDI_OK); /* twice: duplicate names, refused */
  fdi_registry_free(reg);
}

static void test_unknown_record_signal(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; } );\n"
                       "sim = { ticks = 10;\n record = [\"a.OUT\", \"a.OUTPUT\"]; };\n",
               4, "sim.record: signal 'a.OUTPUT': block 'a' (constant) has no port 'OUTPUT'", NULL);
}

static void test_missing_file_names_the_file(void **state) {
  (void)state;
  char err[FDI_ERR_LEN];
  fdi_engine *e = fdi_engine_load("configs/does-not-exist.cfg", NULL, err, sizeof err);
  assert_null(e);
  assert_non_null(strstr(err, "configs/does-not-exist.cfg: cannot open: No such file"));
}

/* --set overrides: named in the message instead of a line. */
static void expect_override_error(const char *set, const char *expect) {
  char err[FDI_ERR_LEN];
  const char *sets[] = {set};
  fdi_load_options opt = {.overrides = sets, .n_overrides = 1};
  fdi_engine *e = fdi_engine_load("configs/step_lag.cfg", &opt, err, sizeof err);
  assert_null(e);
  if (!strstr(err, expect)) fail_msg("expected '%s' in: %s", expect, err);
}

static void test_parameter_overrides_are_checked_like_the_file(void **state) {
  (void)state;
  expect_override_error("lag.T=-1.0", "configs/step_lag.cfg: --set lag.T=-1.0: block 'lag' (lag): "
                                      "parameter 'T' = -1 is out of range: must be > 0");
  expect_override_error("lagg.T=1.0",
                        "configs/step_lag.cfg: --set lagg.T=1.0: unknown block 'lagg'");
  expect_override_error("lag.tau=1.0",
                        "--set lag.tau=1.0: block 'lag' (lag) has no parameter 'tau'");
  expect_override_error("lag.T=\"slow\"", "parameter 'T' must be a real number, not a string");
  expect_override_error("lag.T=[1.0", "--set lag.T=[1.0: cannot read the value '[1.0'");
  expect_override_error("lagT=1.0", "--set lagT=1.0: write block.param=value");
  expect_override_error("lag.K=1e999", "--set lag.K=1e999: the number is too large for a double");
  expect_override_error("lag.K=4294967297", "--set lag.K=4294967297: the integer 4294967297 does "
                                            "not fit in 32 bits");
  /* A value the block's init refuses is named by its --set too, not by the block's line. */
  {
    char err[FDI_ERR_LEN];
    const char *sets[] = {"c.T1=40.0", "c.K=0.0"};
    fdi_load_options opt = {.overrides = sets, .n_overrides = 2, .add_types = fdi_sim_add_types};
    assert_null(fdi_engine_load("configs/pfc_richalet.cfg", &opt, err, sizeof err));
    const char *expect = "configs/pfc_richalet.cfg: --set c.K=0.0: block 'c' (pfc): parameter 'K': "
                         "the model gain must not be 0";
    if (strcmp(err, expect)) fail_msg("expected '%s', got: %s", expect, err);
  }
  /* And an override that is right takes effect. */
  char err[FDI_ERR_LEN];
  const char *sets[] = {"lag.K=2.0", "u.final=1.0"};
  fdi_load_options opt = {.overrides = sets, .n_overrides = 2};
  fdi_engine *e = fdi_engine_load("configs/step_lag.cfg", &opt, err, sizeof err);
  assert_non_null(e);
  fdi_engine_run(e, 100, 0.0);
  assert_near(value_of(e, "lag.OUT"), 2.0, 1e-6);
  fdi_engine_free(e);
}

/* A slip of the keyboard gets the name meant: types, parameters, ports, blocks (in connections,
 * tasks and --set), case included; nothing is suggested for a name far from every one. */
static void test_did_you_mean(void **state) {
  (void)state;
  expect_error(PRELUDE "blocks = (\n  { name = \"a\"; type = \"constnt\"; value = 1.0; }\n);\n", 3,
               "unknown type 'constnt' (did you mean 'constant'?)", NULL);
  expect_error(PRELUDE "blocks = (\n  { name = \"c\"; type = \"pid\";\n    Tii = 3.0; }\n);\n", 4,
               "has no parameter 'Tii' (did you mean 'Ti'?); its parameters: form", NULL);
  expect_error(PRELUDE
               "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
               "  { name = \"g\"; type = \"gain\"; } );\nconnections = [ \"a.OUT -> g.in\" ];\n",
               4, "has no input port 'in' (did you mean 'IN'?); its inputs: IN", NULL);
  expect_error(PRELUDE
               "blocks = ( { name = \"src\"; type = \"constant\"; value = 1.0; },\n"
               "  { name = \"g\"; type = \"gain\"; } );\nconnections = [ \"scr.OUT -> g.IN\" ];\n",
               4, "unknown block 'scr' (did you mean 'src'?)", NULL);
  expect_error(PRELUDE
               "blocks = ( { name = \"lag1\"; type = \"lag\"; T = 1.0; },\n"
               "  { name = \"s\"; type = \"constant\"; value = 1.0; } );\n"
               "connections = [ \"s.OUT -> lag1.IN\" ];\n"
               "tasks = ( { name = \"t\"; period = 0.1; blocks = [\"s\",\n \"lag2\"]; } );\n",
               6, "task 't': unknown block 'lag2' (did you mean 'lag1'?)", NULL);
  const char *msg = load_fails(PRELUDE "blocks = ( { name = \"a\"; type = \"zzzzzz\"; } );\n");
  assert_null(strstr(msg, "did you mean"));
  char err[FDI_ERR_LEN];
  const char *sets[] = {"lg.T=2.0"};
  fdi_load_options opt = {.overrides = sets, .n_overrides = 1};
  assert_null(fdi_engine_load("configs/step_lag.cfg", &opt, err, sizeof err));
  assert_non_null(strstr(err, "unknown block 'lg' (did you mean 'lag'?)"));
  sets[0] = "lag.t=2.0";
  assert_null(fdi_engine_load("configs/step_lag.cfg", &opt, err, sizeof err));
  assert_non_null(strstr(err, "has no parameter 't' (did you mean 'T'?)"));
  /* enum values and recorded ports too (issue 40) */
  expect_error(PRELUDE "blocks = (\n  { name = \"t\"; type = \"threshold\";\n"
                       "    method = \"cusm\"; }\n);\n",
               4, "is not one of: fixed, statistical, cusum (did you mean 'cusum'?)", NULL);
  expect_error(PRELUDE "blocks = ( { name = \"sp\"; type = \"constant\"; value = 1.0; } );\n"
                       "sim = { ticks = 2;\n  record = [\"sp.OUTT\"]; };\n",
               4, "has no port 'OUTT' (did you mean 'OUT'?)", NULL);
}

/* A missing comma between two connection strings: libconfig joins them into one, and the message
 * says what happened instead of "unexpected characters after the port". */
static void test_a_missing_comma_between_connections_is_named(void **state) {
  (void)state;
  expect_error(PRELUDE
               "blocks = ( { name = \"a\"; type = \"constant\"; value = 1.0; },\n"
               "  { name = \"g\"; type = \"gain\"; }, { name = \"h\"; type = \"gain\"; } );\n"
               "connections = [ \"a.OUT -> g.IN\" \"g.OUT -> h.IN\" ];\n",
               4, "has two '->': a comma missing between two connections?", NULL);
}

/* labels: each mistake refused with its line; a good set read back by fdi_engine_label. */
static void test_labels_are_checked_and_read_back(void **state) {
  (void)state;
#define TWO                                                                                        \
  PRELUDE "blocks = ( { name = \"c\"; type = \"constant\"; value = 1.0; },\n"                      \
          "  { name = \"m\"; type = \"input\"; width = 2; } );\n"
  expect_error(TWO "labels = (\n { signal = \"c.OTU\"; label = \"x\"; } );\n", 5,
               "labels:", "no port 'OTU'");
  expect_error(TWO "labels = ( { signal = \"m.OUT\";\n label = [\"a\", \"b\", \"c\"]; } );\n", 5,
               "m.OUT has 2 elements: give one label, or a list of 2", NULL);
  expect_error(TWO "labels = ( { signal = \"c.OUT\"; label = \"x\"; },\n"
                   " { signal = \"m.OUT[1]\"; label = \"x\"; } );\n",
               5, "'x' names two signals", NULL);
  expect_error(TWO "labels = ( { signal = \"c.OUT\"; label = \"x\"; },\n"
                   " { signal = \"c.OUT\"; label = \"y\"; } );\n",
               5, "c.OUT[0] is labelled twice ('x' and 'y')", NULL);
  expect_error(TWO "labels = ( { signal = \"c.OUT\";\n label = \"a, b\"; } );\n", 5,
               "'a, b' has a comma", NULL);
  expect_error(TWO "labels = ( { signal = \"c.OUT\"; label = \"x\"; colour = \"red\"; } );\n", 4,
               "unknown setting 'colour'", NULL);
  fdi_engine *e =
      load_ok(TWO "labels = ( { signal = \"m.OUT\"; label = \"level\"; unit = \"mm\"; },\n"
                  "  { signal = \"c.OUT\"; label = \"one\"; } );\n");
  assert_string_equal(fdi_engine_label(e, ref_of(e, "m.OUT[1]")), "level[1] [mm]");
  assert_string_equal(fdi_engine_label(e, ref_of(e, "c.OUT")), "one");
  fdi_engine_free(e);
  e = load_ok(TWO);
  assert_null(fdi_engine_label(e, ref_of(e, "c.OUT")));
  fdi_engine_free(e);
#undef TWO
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_did_you_mean),
      cmocka_unit_test(test_a_missing_comma_between_connections_is_named),
      cmocka_unit_test(test_syntax_error_names_line),
      cmocka_unit_test(test_unknown_type),
      cmocka_unit_test(test_unknown_block_in_connection),
      cmocka_unit_test(test_unknown_port_lists_the_ports),
      cmocka_unit_test(test_connection_from_an_input_is_refused),
      cmocka_unit_test(test_width_mismatch),
      cmocka_unit_test(test_element_index_out_of_range),
      cmocka_unit_test(test_required_input_unconnected),
      cmocka_unit_test(test_partially_connected_vector_input),
      cmocka_unit_test(test_input_driven_twice),
      cmocka_unit_test(test_duplicate_instance_name),
      cmocka_unit_test(test_invalid_instance_name),
      cmocka_unit_test(test_parameter_missing),
      cmocka_unit_test(test_parameter_of_wrong_kind),
      cmocka_unit_test(test_parameter_out_of_range),
      cmocka_unit_test(test_enum_value_not_in_list),
      cmocka_unit_test(test_unknown_parameter_lists_the_parameters),
      cmocka_unit_test(test_init_check_names_parameter_line),
      cmocka_unit_test(test_cycle_without_delay_names_blocks),
      cmocka_unit_test(test_unknown_plugin),
      cmocka_unit_test(test_bad_connection_syntax),
      cmocka_unit_test(test_unknown_top_level_setting),
      cmocka_unit_test(test_task_errors),
      cmocka_unit_test(test_numbers_that_overflow_are_refused),
      cmocka_unit_test(test_numbers_that_overflow_in_an_included_file_are_refused),
      cmocka_unit_test(test_plant_types_come_from_the_load_options_not_from_a_global),
      cmocka_unit_test(test_unknown_record_signal),
      cmocka_unit_test(test_missing_file_names_the_file),
      cmocka_unit_test(test_parameter_overrides_are_checked_like_the_file),
      cmocka_unit_test(test_labels_are_checked_and_read_back),
  };
  return cmocka_run_group_tests_name("config errors", tests, NULL, NULL);
}
