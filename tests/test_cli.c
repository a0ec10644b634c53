/* test_cli.c - the fdi program and the embedding example, run as a user runs them. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

static char out[1 << 17];

static int fdi(const char *args) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "%s/fdi %s", build_dir(), args);
  return run_command(cmd, out, sizeof out);
}

/* Splits the next CSV line of *p into up to n numbers; returns how many, 0 at the end. */
static int next_row(char **p, double *v, int n) {
  if (!**p) return 0;
  char *line = *p, *nl = strchr(line, '\n');
  if (nl)
    *nl = '\0', *p = nl + 1;
  else
    *p = line + strlen(line);
  int k = 0;
  for (char *tok = strtok(line, ","); tok && k < n; tok = strtok(NULL, ","))
    v[k++] = strtod(tok, NULL);
  return k;
}

static void test_sim_csv_matches_the_closed_form(void **state) {
  (void)state;
  /* step (t0 = 1, 0 -> 2) -> lag (K = 1.5, T = 0.5) -> gain 10 -> bias -4 from t = 3 */
  assert_int_equal(fdi("sim configs/step_lag.cfg"), 0);
  char *p = strchr(out, '\n');
  assert_non_null(p);
  *p++ = '\0';
  assert_string_equal(out, "t,u.OUT,lag.OUT,amp.OUT,meas.OUT");
  double v[5];
  int rows = 0;
  while (next_row(&p, v, 5) == 5) {
    double t = v[0], x = t < 1.0 - 1e-9 ? 0.0 : 3.0 * (1.0 - exp(-(t - 1.0) / 0.5));
    assert_near(t, 0.1 * rows, 1e-12);
    assert_near(v[1], t < 1.0 - 1e-9 ? 0.0 : 2.0, 0.0);
    assert_near(v[2], x, 1e-9);
    assert_near(v[3], 10.0 * x, 1e-9);
    assert_near(v[4], 10.0 * x - (t >= 3.0 - 1e-9 ? 4.0 : 0.0), 1e-9);
    rows++;
  }
  assert_int_equal(rows, 51); /* sim.duration = 5 s at 0.1 s, both ends included */
}

static void test_sim_takes_signals_ticks_and_quality_from_the_command_line(void **state) {
  (void)state;
  assert_int_equal(fdi("sim -n 3 --quality configs/step_lag.cfg lag.OUT u.OUT"), 0);
  assert_string_equal(out, "t,lag.OUT,lag.OUT.q,u.OUT,u.OUT.q\n0,0,0,0,0\n"
                           "0.1,0,0,0,0\n0.2,0,0,0,0\n");
  assert_int_equal(fdi("sim -n 3 configs/step_lag.cfg lag.NOPE 2>&1"), 2);
  assert_non_null(strstr(out, "block 'lag' (lag) has no port 'NOPE'"));
  /* a vector port without [i] is all its elements, one column each (it was element 0 alone) */
  char path[256], args[512];
  snprintf(path, sizeof path, "%s/vector.cfg", build_dir());
  write_text(path, "%s",
             "blocks = ( { name = \"c\"; type = \"constant\"; value = [1.0, 2.0, 3.0]; } );\n"
             "base_tick = 1.0;\n");
  snprintf(args, sizeof args, "sim -n 1 %s c.OUT c.OUT[1]", path);
  assert_int_equal(fdi(args), 0);
  assert_string_equal(out, "t,c.OUT[0],c.OUT[1],c.OUT[2],c.OUT[1]\n0,1,2,3,2\n");
}

static void test_check_prints_the_execution_order(void **state) {
  (void)state;
  assert_int_equal(fdi("check configs/step_lag.cfg"), 0);
  assert_non_null(strstr(out, "task fast: period 0.1 s (1 tick), order: u -> lag -> amp -> meas"));
}

static void test_broken_config_exits_3_with_file_and_line(void **state) {
  (void)state;
  char path[512], args[600];
  snprintf(path, sizeof path, "%s/tests/broken.cfg", build_dir());
  write_text(path, "%s",
             "base_tick = 0.1;\nblocks = ( { name = \"a\"; type = \"lag\"; T = 1.0; } );\n");
  snprintf(args, sizeof args, "check %s 2>&1", path);
  assert_int_equal(fdi(args), 3);
  char expect[600];
  snprintf(expect, sizeof expect, "%s:2: block 'a' (lag): required input 'IN' is not connected",
           path);
  assert_non_null(strstr(out, expect));
  snprintf(args, sizeof args, "sim %s 2>&1", path);
  assert_int_equal(fdi(args), 3);
}

static void test_usage_errors_exit_2_and_help_exits_0(void **state) {
  (void)state;
  assert_int_equal(fdi("frobnicate 2>&1"), 2);
  assert_non_null(strstr(out, "'frobnicate' is not a command"));
  assert_null(strstr(out, "did you mean"));
  assert_int_equal(fdi("simm 2>&1"), 2); /* a slip is named */
  assert_non_null(strstr(out, "'simm' is not a command (did you mean 'sim'?)"));
  assert_int_equal(fdi("2>&1"), 2);
  assert_int_equal(fdi("sim 2>&1"), 2);
  assert_int_equal(fdi("sim --ticks many configs/step_lag.cfg 2>&1"), 2);
  assert_int_equal(fdi("check 2>&1"), 2);
  assert_int_equal(fdi("blocks no.such.type 2>&1"), 2);
  /* --pace: positive, for the plant, and not with --realtime. */
  assert_int_equal(fdi("plant --pace 0 configs/live/three_tank_plant.cfg 2>&1"), 2);
  assert_non_null(strstr(out, "--pace wants a positive speed factor"));
  assert_int_equal(fdi("run --pace 5 configs/live/three_tank_diagram.cfg 2>&1"), 2);
  assert_non_null(strstr(out, "--pace is for fdi plant"));
  assert_int_equal(fdi("plant --pace 5 --realtime=2 configs/live/three_tank_plant.cfg 2>&1"), 2);
  assert_non_null(strstr(out, "--realtime paces by itself"));
  assert_int_equal(fdi("--help"), 0);
  assert_non_null(strstr(out, "commands:"));
  const char *cmds[] = {"blocks", "check", "sim", "identify", "fmea", "mc"};
  for (int i = 0; i < 6; i++) {
    char args[64];
    snprintf(args, sizeof args, "%s --help", cmds[i]);
    assert_int_equal(fdi(args), 0);
    assert_non_null(strstr(out, "usage: fdi "));
    snprintf(args, sizeof args, "help %s", cmds[i]);
    assert_int_equal(fdi(args), 0);
  }
}

static void test_block_reference_in_docs_is_current(void **state) {
  (void)state;
  assert_int_equal(fdi("blocks --markdown"), 0);
  char *doc = read_text("docs/blocks.md");
  int stale = strcmp(doc, out) != 0;
  free(doc);
  if (stale) fail_msg("docs/blocks.md is stale: run `make docs`");
}

static void test_embedding_example_matches_the_closed_form(void **state) {
  (void)state;
  char cmd[512];
  snprintf(cmd, sizeof cmd, "%s/docs/examples/embed docs/examples/embed.cfg 2>/dev/null",
           build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  /* Lag from 380 mm, input 420 mm from k = 10, input BAD for k = 20..22: the sum holds the
   * last good deviation (k = 19) meanwhile, and the frozen lag resumes 3 samples late. */
  const double a = exp(-0.1 / 0.5);
  char *p = strchr(out, '\n') + 1;
  for (int k = 0; k < 40; k++) {
    char *line = p, *nl = strchr(p, '\n');
    assert_non_null(nl);
    *nl = '\0';
    p = nl + 1;
    double t, level, dev;
    char q[16];
    assert_int_equal(sscanf(line, "%lf,%lf,%lf,%15s", &t, &level, &dev, q), 4);
    int n = k < 20 ? k - 10 : k < 23 ? 9 : k - 13; /* samples of 420 mm the lag has seen */
    double x = k <= 10 ? 380.0 : 420.0 - 40.0 * pow(a, n);
    assert_near(dev, x - 400.0, 1e-9);
    assert_string_equal(q, k >= 20 && k < 23 ? "BAD" : "GOOD");
  }
}

/* One version everywhere: fdi --version, the library's call, the man page (generated from the
 * help texts, every command in it), and make install's fdi.pc and man page, all from VERSION. */
static void test_version_man_page_and_install(void **state) {
  (void)state;
  char *file = read_text("VERSION");
  file[strcspn(file, "\n")] = '\0';
  assert_string_equal(fdi_version(), file);
  char cmd[1024], want[64];
  snprintf(cmd, sizeof cmd, "%s/fdi --version", build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  snprintf(want, sizeof want, "fdi %s\n", file);
  assert_string_equal(out, want);
  char path[512];
  snprintf(path, sizeof path, "%s/fdi.1", build_dir());
  char *man = read_text(path);
  assert_non_null(strstr(man, ".SH COMMANDS"));
  /* beyond the help texts: examples, environment, files, exit status, see also */
  static const char *const sections[] = {".SH EXAMPLES", ".SH ENVIRONMENT",     ".B FDI_LCM_KEYS",
                                         ".SH FILES",    ".SH \"EXIT STATUS\"", ".SH \"SEE ALSO\""};
  for (size_t i = 0; i < sizeof sections / sizeof sections[0]; i++)
    if (!strstr(man, sections[i])) fail_msg("the man page lacks %s", sections[i]);
  static const char *const cmds[] = {"blocks", "check", "sim",      "linearize", "plant", "run",
                                     "keygen", "mc",    "identify", "fmea",      "tree"};
  for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
    char head[64];
    snprintf(head, sizeof head, ".SS fdi %s\n", cmds[i]);
    if (!strstr(man, head)) fail_msg("the man page lacks %s", head);
  }
  snprintf(want, sizeof want, "fdi %s", file);
  assert_non_null(strstr(man, want)); /* help2man's version line */
  free(man);
  snprintf(cmd, sizeof cmd,
           "rm -rf %s/tests/inst && make -s BUILD=%s FDI_NO_DEPS=1 PREFIX=/opt/fdi "
           "DESTDIR=%s/tests/inst install >/dev/null 2>&1 && cat "
           "%s/tests/inst/opt/fdi/lib/pkgconfig/fdi.pc",
           build_dir(), build_dir(), build_dir(), build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  snprintf(want, sizeof want, "Version: %s\n", file);
  assert_non_null(strstr(out, want));
  assert_non_null(strstr(out, "prefix=/opt/fdi"));
  snprintf(path, sizeof path, "%s/tests/inst/opt/fdi/share/man/man1/fdi.1", build_dir());
  free(read_text(path));
  snprintf(path, sizeof path, "%s/tests/inst/opt/fdi/share/man/man5/fdi.cfg.5", build_dir());
  char *man5 = read_text(path);
  assert_non_null(strstr(man5, ".TH FDI.CFG 5"));
  free(man5);
  /* the plant and LCM libraries have their own pkg-config files, on top of fdi */
  static const char *const pcs[] = {"fdi-sim", "fdi-lcm"};
  for (int i = 0; i < 2; i++) {
    snprintf(path, sizeof path, "%s/tests/inst/opt/fdi/lib/pkgconfig/%s.pc", build_dir(), pcs[i]);
    char *pc = read_text(path);
    assert_non_null(strstr(pc, want));
    char req[64];
    snprintf(req, sizeof req, "Requires: fdi = %s", file);
    assert_non_null(strstr(pc, req));
    free(pc);
  }
  free(file);
}

/* The core library needs neither SUNDIALS nor LCM: libfdi references no CVODE or LCM symbol and
 * links neither; the plants are in libfdi-sim, the live bridge in libfdi-lcm. A host with the
 * core alone (the embedding example) is told where a plant type lives. */
static void test_core_library_has_no_sundials_or_lcm(void **state) {
  (void)state;
  char cmd[1024];
  snprintf(cmd, sizeof cmd,
           "nm -u %s/libfdi.a %s/libfdi.so | grep -ci 'cvode\\|sundials\\|lcm_'; "
           "ldd %s/libfdi.so | grep -ci 'sundials\\|liblcm'",
           build_dir(), build_dir(), build_dir());
  run_command(cmd, out, sizeof out);
  assert_string_equal(out, "0\n0\n");
  snprintf(cmd, sizeof cmd,
           "nm %s/libfdi-sim.a | grep -c ' T fdi_sim_add_types'; nm %s/libfdi-lcm.a | grep -c ' T "
           "fdi_live_run'",
           build_dir(), build_dir());
  run_command(cmd, out, sizeof out);
  assert_string_equal(out, "1\n1\n");
  char cfg[512];
  snprintf(cfg, sizeof cfg, "%s/tests/core_plant.cfg", build_dir());
  FILE *f = fopen(cfg, "w");
  assert_non_null(f);
  fputs("blocks = ( { name = \"level\"; type = \"input\"; },\n"
        "  { name = \"dev\"; type = \"plant.first_order\"; T = 1.0; } );\n"
        "connections = [ \"level.OUT -> dev.U\" ];\n"
        "tasks = ( { name = \"control\"; period = 0.1; blocks = [\"level\", \"dev\"]; } );\n",
        f);
  fclose(f);
  snprintf(cmd, sizeof cmd, "%s/docs/examples/embed %s 2>&1", build_dir(), cfg);
  assert_int_equal(run_command(cmd, out, sizeof out), 3);
  assert_non_null(strstr(out, "unknown type 'plant.first_order' (the plants are in libfdi-sim"));
}

/* fdi sim's numbers are the shortest that read back exactly: every field equals, bit for bit,
 * what the engine computed in this process for the same config, the time reads 0.1 (not
 * 0.10000000000000001), and no field has a digit it could drop; -o - is standard output. */
static void test_sim_numbers_are_shortest_and_exact(void **state) {
  (void)state;
  char cmd[512];
  snprintf(cmd, sizeof cmd, "%s/fdi sim -n 200 -o - configs/step_lag.cfg", build_dir());
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, "\n0.1,"));
  fdi_engine *e = load_file_ok("configs/step_lag.cfg", NULL);
  int n = fdi_engine_record_count(e), rows = 0, long_fields = 0;
  char *p = strchr(out, '\n') + 1;
  for (char *line = strtok(p, "\n"); line; line = strtok(NULL, "\n"), rows++) {
    double t = fdi_engine_time(e);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    char *field = line;
    for (int i = -1; i < n; i++) {
      char *end = strchr(field, ',');
      if (end) *end = '\0';
      double v = strtod(field, NULL), want = i < 0 ? t : value_of(e, fdi_engine_record_name(e, i));
      if (v != want)
        fail_msg("row %d field %d: '%s' reads %.17g, the engine has %.17g", rows, i + 1, field, v,
                 want);
      /* shortest: one significant digit fewer would not read back */
      int digits = 0, leading = 1; /* significant digits: leading zeros do not count */
      for (const char *c = field; *c && *c != 'e'; c++) {
        if (*c < '0' || *c > '9') continue;
        if (leading && *c == '0') continue;
        leading = 0, digits++;
      }
      if (digits > 15) {
        char shorter[400];
        snprintf(shorter, sizeof shorter, "%.*g", digits - 1, v);
        assert_true(strtod(shorter, NULL) != v);
        long_fields++;
      }
      field = end ? end + 1 : field + strlen(field);
    }
  }
  fdi_engine_free(e);
  assert_int_equal(rows, 200);
  assert_true(long_fields > 0); /* the lag's output needs 16 or 17 digits: checked above */
}

/* A file:// URL that cannot be opened is reported as a file, with what is wrong with it. */
static void test_lcm_log_that_cannot_be_opened_is_named(void **state) {
  (void)state;
  assert_int_equal(fdi("run --lcm file:///nonexistent/dir/run.lcmlog "
                       "configs/live/three_tank_diagram.cfg 2>&1"),
                   1);
  assert_non_null(strstr(out, "cannot open the LCM log /nonexistent/dir/run.lcmlog: no such file"));
  assert_null(strstr(out, "multicast"));
}

/* make spy starts lcm-spy's class with a class path that resolves (lcm, jchart2d, our types)
 * on this JVM: its usage, printed headless. */
static void test_make_spy_starts_lcm_spy(void **state) {
  (void)state;
  char cmd[512];
  snprintf(cmd, sizeof cmd,
           "JAVA_TOOL_OPTIONS=-Djava.awt.headless=true make -s BUILD=%s FDI_NO_DEPS=1 spy "
           "SPY_ARGS=--help 2>&1",
           build_dir());
  run_command(cmd, out, sizeof out); /* lcm-spy exits 1 after its usage */
  assert_non_null(strstr(out, "usage: lcm-spy"));
  assert_null(strstr(out, "Could not find or load main class"));
  assert_null(strstr(out, "Unrecognized VM option"));
}

/* A publication's names must be one string per signal: refused with the file and line. */
static void test_lcm_publication_names_are_checked(void **state) {
  (void)state;
  char path[512];
  snprintf(path, sizeof path, "%s/tests/names.cfg", build_dir());
  write_text(path, "%s",
             "base_tick = 0.1;\nblocks = ( { name = \"x\"; type = \"input\"; width = 2; } );\n"
             "lcm = { publish = ( { channel = \"C\"; type = \"signals\"; signals = [\"x.OUT[0]\", "
             "\"x.OUT[1]\"];\n  names = [\"only one\"]; } ); };\n");
  char args[600];
  snprintf(args, sizeof args, "run --lcm memq:// -n 1 %s 2>&1", path);
  assert_int_not_equal(fdi(args), 0);
  assert_non_null(
      strstr(out, "names.cfg:4: lcm: names must be a list of one string per signal (2 signals)"));
}

/* The alarm side of a live config and of fdi alarm: each mistake named with its line, or a usage
 * error before anything is sent. */
static void test_live_alarm_settings_and_fdi_alarm_are_checked(void **state) {
  (void)state;
  static const struct {
    const char *lcm, *want;
  } cases[] = {
      {"publish = ( { channel = \"A\"; type = \"alarm\"; board = \"x\"; } );",
       "alarm.cfg:5: lcm: board must name an alarm block; no such block: x"},
      {"publish = ( { channel = \"A\"; type = \"alarm\"; board = \"b\"; refresh = -1.0; } );",
       "alarm.cfg:5: lcm: refresh must be 0 (never) or more seconds"},
      {"publish = ( { channel = \"A\"; type = \"alarm\"; } );",
       "alarm.cfg:5: lcm: an alarm publication needs board = \"an alarm block\" or fault"},
      {"alarm_commands = 5;", "alarm.cfg:5: lcm: alarm_commands is the channel"},
      {"alarm_commands = \"C123456789C123456789C123456789C123456789C123456789C123456789C1234\";",
       "alarm.cfg:5: lcm: channel names are 1 to 63 characters (LCM's limit), not 65: C1234"},
      {"publish = ( { channel = \"\"; type = \"alarm\"; board = \"b\"; } );",
       "alarm.cfg:5: lcm: channel names are 1 to 63 characters (LCM's limit), not 0:"},
      {"spin = 0.5;", "alarm.cfg:5: lcm: spin is 0 (sleep at once) to 0.01 s of polling"},
      {"spin = 1;", "alarm.cfg:5: lcm: spin is 0 (sleep at once) to 0.01 s of polling"},
      {"receiver = \"thread\";",
       "alarm.cfg:5: lcm: receiver is \"direct\" (udpm read on the scan's thread) or \"lcm\""},
  };
  char path[512], args[700];
  snprintf(path, sizeof path, "%s/tests/alarm.cfg", build_dir());
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
    write_text(path,
               "base_tick = 0.1;\nblocks = ( { name = \"x\"; type = \"input\"; },\n"
               "  { name = \"b\"; type = \"alarm\"; } );\nconnections = [ \"x.OUT -> b.IN\" ];\n"
               "lcm = { %s };\n",
               cases[c].lcm);
    snprintf(args, sizeof args, "run --lcm memq:// -n 1 %s 2>&1", path);
    assert_int_equal(fdi(args), 3);
    if (!strstr(out, cases[c].want)) fail_msg("expected '%s' in: %s", cases[c].want, out);
  }
  /* a diagram without alarm blocks has nothing to take commands */
  write_text(path, "%s",
             "base_tick = 0.1;\nblocks = ( { name = \"x\"; type = \"input\"; } );\n"
             "lcm = { alarm_commands = \"C\"; };\n");
  snprintf(args, sizeof args, "run --lcm memq:// -n 1 %s 2>&1", path);
  assert_int_equal(fdi(args), 3);
  assert_non_null(strstr(out, "alarm.cfg:3: lcm: alarm_commands given, but the diagram has no "
                              "alarm block to take them"));
  assert_int_equal(fdi("alarm --lcm memq:// silence board 2>&1"), 2);
  assert_non_null(strstr(out, "unknown alarm command 'silence': ack, reset, shelve"));
  assert_int_equal(fdi("alarm --lcm memq:// --for 0 shelve board 2>&1"), 2);
  assert_non_null(strstr(out, "--for wants a positive number of seconds, not '0'"));
  assert_int_equal(fdi("alarm --lcm memq:// ack 2>&1"), 2); /* no block */
  /* nobody listening: no answer, said, and exit 1 (it used to exit 0 having said nothing) */
  assert_int_equal(fdi("alarm --lcm memq:// --wait 0.3 ack board 2>&1"), 1);
  assert_non_null(strstr(out, "no answer on FDI_ALARM_COMMANDS_REPLY within 0.3 s: no diagram"));
  assert_int_equal(fdi("alarm --lcm memq:// --wait 0.2 list 2>&1"), 1);
  assert_non_null(strstr(out, "no alarm heard within 0.2 s"));
}

/* make demo: fdi sim reports the demo's alarm itself (it was an awk script): no alarm before the
 * -6 mm bias at 60 s, and the first within 5 samples of 0.5 s after it (the 10-sample moving
 * average of the bias alone crosses -3 mm at the 5th; noise may bring it a sample or two
 * sooner). */
static void test_the_demo_reports_its_alarm(void **state) {
  (void)state;
  assert_int_equal(fdi("sim -q --onset 60 configs/sensor_fault_demo.cfg 2>&1 >/dev/null"), 0);
  assert_non_null(strstr(out, "fdi sim: no false alarm before the onset"));
  const char *at = strstr(out, "first alarm after the onset at 60.00 s: 'level sensor bias' "
                               "(board) at t = ");
  assert_non_null(at);
  double t = 0.0;
  assert_int_equal(sscanf(at + strlen("first alarm after the onset at 60.00 s: 'level sensor "
                                      "bias' (board) at t = "),
                          "%lf", &t),
                   1);
  assert_true(t > 60.0 && t <= 62.5);
}

/* The security side of a live config, of the key file and of fdi keygen: each mistake named
 * with its file and line (docs/security.md). */
static void test_live_security_settings_and_key_files_are_checked(void **state) {
  (void)state;
  static const struct {
    const char *lcm, *want;
  } cases[] = {
      {"security = 5;", "sec.cfg:4: lcm: security is a group"},
      {"security = { key = \"x\"; };", "sec.cfg:4: lcm: security has keys, identity, max_skew, "
                                       "operators, engineers and insecure; not key"},
      {"security = { max_skew = -1.0; };", "sec.cfg:4: lcm: max_skew is the most seconds"},
      {"security = { identity = \"\"; };",
       "sec.cfg:4: lcm: identity is a name of 1 to 63 characters"},
      {"security = { operators = [1]; };",
       "sec.cfg:4: lcm: sender names are strings of 1 to 63 characters: operators"},
      {"subscribe = ( { channel = \"S\"; block = \"x\"; from = []; } );",
       "sec.cfg:4: lcm: from is a list of 1 to 16 sender names"},
  };
  char path[512], keys[512], args[3000];
  snprintf(path, sizeof path, "%s/tests/sec.cfg", build_dir());
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
    write_text(path,
               "base_tick = 0.1;\nblocks = ( { name = \"x\"; type = \"input\"; } );\n"
               "sim = { ticks = 1; };\nlcm = { %s };\n",
               cases[c].lcm);
    snprintf(args, sizeof args, "run --lcm memq:// -n 1 %s 2>&1", path);
    assert_int_equal(fdi(args), 3);
    if (!strstr(out, cases[c].want)) fail_msg("expected '%s' in: %s", cases[c].want, out);
  }
  /* a plant takes actuator commands: without a key it does not start, with --insecure it does */
  write_text(
      path, "%s",
      "base_tick = 0.1;\nblocks = ( { name = \"x\"; type = \"input\"; } );\n"
      "lcm = { subscribe = ( { channel = \"C\"; type = \"commands\"; block = \"x\"; } ); };\n");
  snprintf(args, sizeof args, "plant --lcm memq:// -n 1 %s 2>&1", path);
  assert_int_equal(fdi(args), 3);
  assert_non_null(
      strstr(out, "fdi plant: no key file (--keys, FDI_LCM_KEYS or lcm.security.keys)"));
  snprintf(args, sizeof args, "plant --lcm memq:// -n 1 -P 0.2 --insecure %s 2>&1", path);
  assert_int_equal(fdi(args), 1); /* it ran: nobody answered on memq */
  assert_non_null(strstr(out, "WARNING: no key file"));
  assert_non_null(strstr(out, "peer lost"));
  /* key files: missing, readable by others, without the identity or a peer's key */
  snprintf(args, sizeof args, "plant --lcm memq:// -n 1 --keys /nonexistent/k %s 2>&1", path);
  assert_int_equal(fdi(args), 3);
  assert_non_null(strstr(out, "key file /nonexistent/k: No such file or directory"));
  snprintf(keys, sizeof keys, "%s/tests/sec.keys", build_dir());
  remove(keys);
  snprintf(args, sizeof args, "keygen %s plant 2>&1", keys);
  assert_int_equal(fdi(args), 0);
  snprintf(args, sizeof args, "plant --lcm memq:// -n 1 --keys %s %s 2>&1", keys, path);
  assert_int_equal(fdi(args), 3);
  assert_non_null(strstr(out, "C takes messages from 'diagram', who has no key in"));
  snprintf(args, sizeof args, "plant --lcm memq:// -n 1 --keys %s --identity bob %s 2>&1", keys,
           path);
  assert_int_equal(fdi(args), 3);
  assert_non_null(strstr(out, "no key for 'bob', the name this process signs as"));
  snprintf(args, sizeof args, "chmod 644 %s && %s/fdi plant --lcm memq:// --keys %s %s 2>&1", keys,
           build_dir(), keys, path);
  assert_int_not_equal(run_command(args, out, sizeof out), 0);
  assert_non_null(strstr(out, "readable or writable by others (mode 0644"));
  /* fdi keygen: usage, a bad name, an existing file */
  assert_int_equal(fdi("keygen 2>&1"), 2);
  snprintf(args, sizeof args, "keygen %s.2 'two words' 2>&1", keys);
  assert_int_equal(fdi(args), 1);
  assert_non_null(strstr(out, "'two words' is not a sender name"));
  snprintf(args, sizeof args, "keygen %s plant 2>&1", keys);
  assert_int_equal(fdi(args), 1);
  assert_non_null(strstr(out, "a key file is never overwritten"));
  /* fdi alarm signs as its operator: no key for that name, nothing sent */
  snprintf(args, sizeof args, "alarm --lcm memq:// -k %s.none -u alice ack board 2>&1", keys);
  assert_int_equal(fdi(args), 1);
  assert_non_null(strstr(out, "No such file or directory"));
}

/* scripts/plot_csv.py with the labelled columns fdi sim writes, markers, quality shading and an
 * alarm-state panel; a missing column is named. Needs matplotlib (install-deps.sh installs it). */
static void test_plot_csv_draws_labels_markers_quality_and_states(void **state) {
  (void)state;
  if (system("/usr/bin/python3 -c 'import matplotlib' 2> /dev/null") != 0) skip();
  char path[512], png[512], cmd[2048];
  snprintf(path, sizeof path, "%s/tests/plot_in.csv", build_dir());
  snprintf(png, sizeof png, "%s/tests/plot_out.png", build_dir());
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "t,h1 [mm],h1 [mm].q,h1 alarm\n");
  for (int k = 0; k < 50; k++)
    fprintf(f, "%g,%g,%d,%d\n", 0.1 * k, k < 20 ? 1.0 : 2.0, k >= 30 && k < 35 ? 2 : 0,
            k < 20   ? 0
            : k < 40 ? 1
                     : 2);
  fclose(f);
  remove(png);
  snprintf(cmd, sizeof cmd,
           "scripts/plot_csv.py %s %s --quality --panel 'h1 [mm]' --panel 'h1 alarm' --states 1 "
           "--vline '2:fault onset' --hline '0:1.5:limit' 2>&1",
           path, png);
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  f = fopen(png, "rb");
  assert_non_null(f);
  fseek(f, 0, SEEK_END);
  assert_true(ftell(f) > 10000);
  fclose(f);
  snprintf(cmd, sizeof cmd, "scripts/plot_csv.py %s %s --panel 'h1 [mm],nosuch' 2>&1", path, png);
  assert_int_not_equal(run_command(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, "no column 'nosuch'; columns: t, h1 [mm], h1 [mm].q, h1 alarm"));
}

int main(void) {
  /* the live commands look for a key in the environment: these tests give theirs explicitly */
  unsetenv("FDI_LCM_KEYS");
  unsetenv("FDI_LCM_IDENTITY");
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sim_csv_matches_the_closed_form),
      cmocka_unit_test(test_sim_takes_signals_ticks_and_quality_from_the_command_line),
      cmocka_unit_test(test_check_prints_the_execution_order),
      cmocka_unit_test(test_broken_config_exits_3_with_file_and_line),
      cmocka_unit_test(test_usage_errors_exit_2_and_help_exits_0),
      cmocka_unit_test(test_block_reference_in_docs_is_current),
      cmocka_unit_test(test_embedding_example_matches_the_closed_form),
      cmocka_unit_test(test_version_man_page_and_install),
      cmocka_unit_test(test_core_library_has_no_sundials_or_lcm),
      cmocka_unit_test(test_sim_numbers_are_shortest_and_exact),
      cmocka_unit_test(test_lcm_log_that_cannot_be_opened_is_named),
      cmocka_unit_test(test_lcm_publication_names_are_checked),
      cmocka_unit_test(test_make_spy_starts_lcm_spy),
      cmocka_unit_test(test_plot_csv_draws_labels_markers_quality_and_states),
      cmocka_unit_test(test_live_alarm_settings_and_fdi_alarm_are_checked),
      cmocka_unit_test(test_live_security_settings_and_key_files_are_checked),
      cmocka_unit_test(test_the_demo_reports_its_alarm),
  };
  return cmocka_run_group_tests_name("cli", tests, NULL, NULL);
}
