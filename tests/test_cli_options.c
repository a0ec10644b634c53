/* test_cli_options.c - the option tables of the fdi program (src/cli.c): parsing by kind and
 * range, the errors naming the option, repeatable options, --help, the positional count, the
 * usage written from the same rows, and the one mapping from fdi_status to an exit status. */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/cli.h"
#include "support.h"

typedef struct {
  uint64_t ticks;
  int have_ticks, flag, every, level;
  double speed, loss;
  const char *out;
  cli_list sets;
} opts;

static const char *const levels[] = {"low", "high", NULL};

static const cli_option rows[] = {
    CLI_OPT("ticks", 'n', CLI_U64, opts, ticks, "N", "ticks to run",
            .given = CLI_GIVEN(opts, have_ticks)),
    CLI_OPT("flag", 'f', CLI_FLAG, opts, flag, NULL, "a flag"),
    CLI_OPT("no-flag", 0, CLI_UNFLAG, opts, flag, NULL, "the flag off"),
    CLI_OPT("every", 'e', CLI_INT, opts, every, "N", "every N", .limits = FDI_HAS_MIN | FDI_HAS_MAX,
            .lo = 1, .hi = 10),
    CLI_OPT("realtime", 'r', CLI_REAL, opts, speed, "X", "pace\nby the clock", .optional = 1,
            .implied = "1", .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .wants = "a positive speed"),
    CLI_OPT("loss", 0, CLI_REAL, opts, loss, "F", "a fraction",
            .limits = FDI_HAS_MIN | FDI_HAS_MAX | FDI_MAX_OPEN, .lo = 0, .hi = 1),
    CLI_OPT("level", 0, CLI_ENUM, opts, level, "L", "low or high", .values = levels),
    CLI_OPT("output", 'o', CLI_STRING, opts, out, "FILE", "where"),
    CLI_OPT("a-very-long-option-name", 0, CLI_LIST, opts, sets, "B.P=V", "repeatable"),
};

static const cli_spec spec = {.name = "demo",
                              .synopsis = "usage: fdi demo [options] A [B]\n",
                              .about = "A demo.\n",
                              .options = rows,
                              .n_options = FDI_COUNT(rows),
                              .epilogue = "The end.\n",
                              .min_args = 1,
                              .max_args = 2};

static char err_text[4096];

/* Parses the words of line (space-separated) with stderr captured into err_text. */
static int parse(const char *line, opts *o, char ***args, int *n, fdi_exit *code) {
  static char buf[1024];
  static char *argv[64];
  snprintf(buf, sizeof buf, "demo %s", line);
  int argc = 0;
  for (char *t = strtok(buf, " "); t && argc < 63; t = strtok(NULL, " ")) argv[argc++] = t;
  argv[argc] = NULL;
  stderr_capture cap = capture_stderr_begin();
  int ok = cli_parse(&spec, argc, argv, o, args, n, code);
  capture_stderr_end(cap, err_text, sizeof err_text);
  return ok;
}

static void test_values_by_kind(void **state) {
  (void)state;
  opts o = {.every = 3};
  char **args;
  int n;
  fdi_exit code = FDI_EXIT_RUN;
  assert_true(parse("-n 42 --flag --every 10 -r --loss 0.25 --level high -o x.csv "
                    "--a-very-long-option-name a.b=1 --a-very-long-option-name c.d=2 first second",
                    &o, &args, &n, &code));
  assert_true(o.ticks == 42 && o.have_ticks == 1 && o.flag == 1 && o.every == 10);
  assert_true(o.speed == 1.0); /* --realtime without a value: the implied 1 */
  assert_true(o.loss == 0.25 && o.level == 1 && !strcmp(o.out, "x.csv"));
  assert_int_equal(o.sets.n, 2);
  assert_string_equal(o.sets.v[1], "c.d=2");
  assert_int_equal(n, 2);
  assert_string_equal(args[0], "first");
  assert_string_equal(err_text, "");
  cli_free(&spec, &o);
  assert_null(o.sets.v);
  opts p = {0};
  assert_true(parse("--flag --no-flag --realtime=2.5 only", &p, &args, &n, &code));
  assert_true(p.flag == 0 && p.speed == 2.5 && p.have_ticks == 0 && n == 1);
  cli_free(&spec, &p);
}

static void test_bad_values_name_the_option(void **state) {
  (void)state;
  static const struct {
    const char *line, *said;
  } cases[] = {
      {"--ticks many a", "fdi demo: --ticks wants a non-negative integer, not 'many'"},
      {"--ticks -3 a", "fdi demo: --ticks wants a non-negative integer, not '-3'"},
      {"--every 11 a", "fdi demo: --every wants an integer from 1 to 10, not '11'"},
      {"--every 2.5 a", "fdi demo: --every wants an integer from 1 to 10, not '2.5'"},
      {"--realtime=0 a", "fdi demo: --realtime wants a positive speed, not '0'"},
      {"--realtime=nan a", "fdi demo: --realtime wants a positive speed, not 'nan'"},
      {"--loss 1 a", "fdi demo: --loss wants a number in [0, 1), not '1'"},
      {"--level medium a", "fdi demo: --level is low or high, not 'medium'"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    opts o = {0};
    char **args;
    int n;
    fdi_exit code = FDI_EXIT_OK;
    assert_false(parse(cases[i].line, &o, &args, &n, &code));
    assert_int_equal(code, FDI_EXIT_USAGE);
    if (!strstr(err_text, cases[i].said)) fail_msg("%s: said '%s'", cases[i].line, err_text);
    assert_null(strstr(err_text, "usage:")); /* a bad value says what is wrong, no more */
    cli_free(&spec, &o);
  }
}

static void test_usage_errors_show_the_usage(void **state) {
  (void)state;
  const char *lines[] = {"--bogus a", "-x a", "", "a b c", "--output"};
  const char *said[] = {"unknown option --bogus", "unknown option -x", "usage: fdi demo",
                        "usage: fdi demo", "--output wants a value"};
  for (int i = 0; i < 5; i++) {
    opts o = {0};
    char **args;
    int n;
    fdi_exit code = FDI_EXIT_OK;
    assert_false(parse(lines[i], &o, &args, &n, &code));
    assert_int_equal(code, FDI_EXIT_USAGE);
    if (!strstr(err_text, said[i])) fail_msg("'%s': said '%s'", lines[i], err_text);
    cli_free(&spec, &o);
  }
  opts o = {0};
  char **args;
  int n;
  fdi_exit code = FDI_EXIT_RUN;
  assert_false(parse("--help", &o, &args, &n, &code)); /* the usage on stdout, exit 0 */
  assert_int_equal(code, FDI_EXIT_OK);
}

static void test_usage_is_written_from_the_rows(void **state) {
  (void)state;
  char *text = NULL;
  size_t len = 0;
  FILE *m = open_memstream(&text, &len);
  cli_usage(&spec, m);
  fclose(m);
  const char *want = "usage: fdi demo [options] A [B]\n"
                     "\n"
                     "A demo.\n"
                     "  -n, --ticks N        ticks to run\n"
                     "  -f, --flag           a flag\n"
                     "      --no-flag        the flag off\n"
                     "  -e, --every N        every N\n"
                     "  -r, --realtime[=X]   pace\n"
                     "                       by the clock\n"
                     "      --loss F         a fraction\n"
                     "      --level L        low or high\n"
                     "  -o, --output FILE    where\n"
                     "      --a-very-long-option-name B.P=V\n"
                     "                       repeatable\n"
                     "The end.\n";
  assert_string_equal(text, want);
  free(text);
}

static void test_exit_status_of_a_library_status(void **state) {
  (void)state;
  assert_int_equal(fdi_exit_of(FDI_OK), FDI_EXIT_OK);
  assert_int_equal(fdi_exit_of(FDI_ERR_ARG), FDI_EXIT_USAGE);
  assert_int_equal(fdi_exit_of(FDI_ERR_CONFIG), FDI_EXIT_CONFIG);
  assert_int_equal(fdi_exit_of(FDI_ERR_PARAM), FDI_EXIT_CONFIG);
  assert_int_equal(fdi_exit_of(FDI_ERR_PLUGIN), FDI_EXIT_CONFIG);
  assert_int_equal(fdi_exit_of(FDI_ERR_IO), FDI_EXIT_RUN);
  assert_int_equal(fdi_exit_of(FDI_ERR_RUNTIME), FDI_EXIT_RUN);
  assert_int_equal(fdi_exit_of(FDI_ERR_NOMEM), FDI_EXIT_RUN);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_values_by_kind),
      cmocka_unit_test(test_bad_values_name_the_option),
      cmocka_unit_test(test_usage_errors_show_the_usage),
      cmocka_unit_test(test_usage_is_written_from_the_rows),
      cmocka_unit_test(test_exit_status_of_a_library_status),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
