/* test_plugin.c - plugins loaded from a config: one that works, and each way one can be wrong. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/alarms.h"
#include "support.h"

static void plugin_config(char *buf, size_t len, const char *plugin, const char *rest) {
  snprintf(buf, len, "base_tick = 1.0;\nplugins = [\n \"%s/tests/plugins/%s.so\" ];\n%s",
           build_dir(), plugin, rest);
}

static void test_plugin_type_loads_from_config_and_runs(void **state) {
  (void)state;
  char cfg[1024];
  plugin_config(cfg, sizeof cfg, "example_plugin",
                "blocks = ( { name = \"u\"; type = \"constant\"; value = 3.0; },\n"
                "  { name = \"k\"; type = \"constant\"; value = 0.25; },\n"
                "  { name = \"p\"; type = \"example.affine\"; a = 2.0; b = -1.0; },\n"
                "  { name = \"q\"; type = \"example.affine\"; a = 2.0; b = -1.0; } );\n"
                "connections = [ \"u.OUT -> p.IN\", \"u.OUT -> q.IN\", \"k.OUT -> q.OFFSET\" ];\n");
  fdi_engine *e = load_ok(cfg);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "p.OUT"), 5.0, 0.0);  /* OFFSET left unconnected: optional */
  assert_near(value_of(e, "q.OUT"), 5.25, 0.0); /* OFFSET wired */
  assert_int_equal(fdi_engine_read(e, ref_of(e, "p.OUT")).q, FDI_GOOD);
  fdi_engine_free(e);
}

/* A plugin's type can be an alarm board (the alarm_board capability): fdi/alarms.h lists, reads
 * and commands it as it does the built-in `alarm` block, and refuses a type without it. */
static void test_a_plugin_provides_an_alarm_board(void **state) {
  (void)state;
  char cfg[1024], err[256];
  plugin_config(cfg, sizeof cfg, "board_plugin",
                "blocks = ( { name = \"sw\"; type = \"input\"; },\n"
                "  { name = \"door\"; type = \"acme.door\"; } );\n"
                "connections = [ \"sw.OUT -> door.IN\" ];\n");
  fdi_engine *e = load_ok(cfg);
  int b = fdi_engine_find_block(e, "door");
  assert_int_equal(fdi_alarm_count(e, b), 1);
  assert_int_equal(fdi_alarm_count(e, fdi_engine_find_block(e, "sw")), -1); /* no capability */
  assert_int_equal(fdi_alarm_find(e, b, "door open"), 0);
  assert_int_equal(fdi_alarm_find(e, b, "window"), -1);
  fdi_engine_write(e, ref_of(e, "sw.OUT"), 1.0, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  fdi_alarm_info a;
  assert_int_equal(fdi_alarm_get(e, b, 0, &a), FDI_OK);
  assert_string_equal(a.name, "door open");
  assert_int_equal(a.state, FDI_ALARM_UNACK);
  assert_int_equal(fdi_alarm_command(e, b, "ack", 0, 0.0, err, sizeof err), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_alarm_get(e, b, 0, &a), FDI_OK);
  assert_int_equal(a.state, FDI_ALARM_ACKED);
  assert_int_equal(fdi_alarm_command(e, b, "shelve", 0, 0.0, err, sizeof err), FDI_ERR_ARG);
  assert_non_null(strstr(err, "this board only acknowledges"));
  fdi_alarm_metrics m;
  assert_int_equal(fdi_alarm_get_metrics(e, b, &m), FDI_ERR_NOT_FOUND); /* it keeps none */
  fdi_engine_free(e);
}

static void test_plugin_load_errors_name_line_and_cause(void **state) {
  (void)state;
  static const struct {
    const char *plugin, *expect;
  } cases[] = {
      {"wrong_abi", "was built for block ABI version 7, this program has 6: rebuild it"},
      {"no_entry", "has no entry point fdi_plugin_entry()"},
      {"duplicate_type", "duplicate block type 'gain'"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    char cfg[1024];
    plugin_config(cfg, sizeof cfg, cases[i].plugin,
                  "blocks = ( { name = \"u\"; type = \"constant\"; value = 3.0; } );\n");
    const char *msg = load_fails(cfg);
    if (strncmp(msg, "test.cfg:3: ", 12) || !strstr(msg, cases[i].expect))
      fail_msg("plugin %s: unexpected message: %s", cases[i].plugin, msg);
  }
  /* A plugin whose tables are broken: refused with the cause, by the loader, `fdi check` and
   * `fdi blocks --plugin` alike (these crashed on types = NULL with n_types = 1). */
  static const struct {
    const char *mode, *expect;
  } bad[] = {
      {"none", "fdi_plugin_entry() returned 1 types and no table of them (types = NULL)"},
      {"negative", "fdi_plugin_entry() returned -3 types"},
      {"port", "block type 'bad.unnamed_output': output 0 has no name"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    setenv("FDI_TEST_BAD_PLUGIN", bad[i].mode, 1);
    char cfg[1024], cmd[1024], out[4096];
    plugin_config(cfg, sizeof cfg, "bad_tables",
                  "blocks = ( { name = \"u\"; type = \"constant\"; value = 3.0; } );\n");
    const char *msg = load_fails(cfg);
    if (!strstr(msg, bad[i].expect)) fail_msg("bad_tables %s: %s", bad[i].mode, msg);
    snprintf(cmd, sizeof cmd, "%s/fdi blocks --plugin %s/tests/plugins/bad_tables.so 2>&1",
             build_dir(), build_dir());
    int rc = run_command(cmd, out, sizeof out);
    if (rc == 0 || rc > 3 || !strstr(out, bad[i].expect))
      fail_msg("fdi blocks --plugin (%s): status %d: %s", bad[i].mode, rc, out);
  }
  unsetenv("FDI_TEST_BAD_PLUGIN");
}

static void test_refused_plugin_leaves_registry_unchanged(void **state) {
  (void)state;
  char err[FDI_ERR_LEN], path[512];
  fdi_registry *reg = fdi_registry_new();
  int n = fdi_registry_count(reg);
  snprintf(path, sizeof path, "%s/tests/plugins/duplicate_type.so", build_dir());
  assert_int_equal(fdi_registry_load_plugin(reg, path, err, sizeof err), FDI_ERR_PLUGIN);
  assert_int_equal(fdi_registry_count(reg), n);
  snprintf(path, sizeof path, "%s/tests/plugins/example_plugin.so", build_dir());
  assert_int_equal(fdi_registry_load_plugin(reg, path, err, sizeof err), FDI_OK);
  assert_int_equal(fdi_registry_count(reg), n + 1);
  assert_non_null(fdi_registry_find(reg, "example.affine"));
  fdi_registry_free(reg);
}

/* docs/writing-blocks.md's complete plugin, built with the doc's own line from a checkout (both
 * the code block on the page and docs/examples/window_plugin.c), loads into a host linked
 * statically against libfdi.a without -rdynamic (the embedding example), whose init error it
 * names, and runs there. Before the helpers were inline, such a host left fdi_param_error
 * undefined. */
static void test_documented_plugin_builds_and_loads_into_a_static_host(void **state) {
  (void)state;
  char *doc = read_text("docs/writing-blocks.md");
  const char *code = strstr(doc, "A complete plugin, [examples/window_plugin.c]");
  assert_non_null(code);
  code = strstr(code, "```c\n");
  assert_non_null(code);
  code += 5;
  const char *end = strstr(code, "```");
  assert_non_null(end);
  char src[512], cfg[512], cmd[2048];
  snprintf(src, sizeof src, "%s/tests/doc_plugin.c", build_dir());
  FILE *f = fopen(src, "w");
  assert_non_null(f);
  fwrite(code, 1, (size_t)(end - code), f);
  fclose(f);
  /* the documented build line, with our paths */
  const char *line = strstr(
      doc,
      "cc -std=c11 -shared -fPIC -Iinclude docs/examples/window_plugin.c -o build/acme_window.so");
  assert_non_null(line);
  static char out[1 << 14];
  for (int which = 0; which < 2; which++) {
    snprintf(cmd, sizeof cmd,
             "cc -std=c11 -shared -fPIC -Iinclude %s -o %s/tests/acme_window%d.so 2>&1",
             which ? "docs/examples/window_plugin.c" : src, build_dir(), which);
    if (run_command(cmd, out, sizeof out) != 0) fail_msg("%s: %s", cmd, out);
    snprintf(cfg, sizeof cfg, "%s/tests/window%d.cfg", build_dir(), which);
    f = fopen(cfg, "w");
    assert_non_null(f);
    fprintf(f,
            "plugins = [ \"acme_window%d.so\" ];\n"
            "blocks = ( { name = \"level\"; type = \"input\"; },\n"
            "  { name = \"dev\"; type = \"acme.window\"; lo = 370.0; hi = 400.0; } );\n"
            "connections = [ \"level.OUT -> dev.IN\" ];\n"
            "tasks = ( { name = \"control\"; period = 0.1; blocks = [\"level\", \"dev\"]; } );\n",
            which);
    fclose(f);
    snprintf(cmd, sizeof cmd, "%s/docs/examples/embed %s 2>/dev/null", build_dir(), cfg);
    if (run_command(cmd, out, sizeof out) != 0) fail_msg("the static host: %s", out);
    /* 380 (inside) until 1 s, 420 (outside) after, BAD for three cycles at 2 s */
    assert_non_null(strstr(out, "0.50,380.0,1.000000000000,GOOD"));
    assert_non_null(strstr(out, "1.50,420.0,0.000000000000,GOOD"));
    assert_non_null(strstr(out, "2.10,420.0,0.000000000000,BAD"));
    /* its init error, through the inline fdi_param_error, in the static host */
    f = fopen(cfg, "w");
    assert_non_null(f);
    fprintf(f,
            "plugins = [ \"acme_window%d.so\" ];\n"
            "blocks = ( { name = \"level\"; type = \"input\"; },\n"
            "  { name = \"dev\"; type = \"acme.window\"; lo = 400.0; hi = 370.0; } );\n"
            "connections = [ \"level.OUT -> dev.IN\" ];\n"
            "tasks = ( { name = \"control\"; period = 0.1; blocks = [\"level\", \"dev\"]; } );\n",
            which);
    fclose(f);
    snprintf(cmd, sizeof cmd, "%s/docs/examples/embed %s 2>&1", build_dir(), cfg);
    assert_int_equal(run_command(cmd, out, sizeof out), 3);
    assert_non_null(strstr(out, "hi = 370 must exceed lo = 400"));
  }
  free(doc);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_documented_plugin_builds_and_loads_into_a_static_host),
      cmocka_unit_test(test_plugin_type_loads_from_config_and_runs),
      cmocka_unit_test(test_a_plugin_provides_an_alarm_board),
      cmocka_unit_test(test_plugin_load_errors_name_line_and_cause),
      cmocka_unit_test(test_refused_plugin_leaves_registry_unchanged),
  };
  return cmocka_run_group_tests_name("plugins", tests, NULL, NULL);
}
