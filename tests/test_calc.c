/*
 * test_calc.c - the calc block: random expressions against Python's own evaluation of the same
 * trees (tests/calc_reference.py: Python's operators and math module), the quality rules (a BAD
 * input spoils OUT only where the expression used it), an operation with no finite answer, and
 * the load-time errors with their column.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"

/* gen() writes children of BUF bytes into a parent of BUF bytes, and checks what it wrote for
 * truncation itself (a case that does not fit is drawn again) */
#pragma GCC diagnostic ignored "-Wformat-truncation"

static unsigned long long rs = 0x2545F4914F6CDD1Dull;
static unsigned rnd(unsigned n) {
  rs ^= rs << 13, rs ^= rs >> 7, rs ^= rs << 17;
  return (unsigned)(rs % n);
}

enum { BUF = 1536 };

/* Writes child text c (of binding level lc) into out, in parentheses when the parent needs a
 * level of at least need (the grammar's levels: 0 ?:, 1 ||, 2 &&, 3 comparison, 4 + -,
 * 5 * / %, 6 unary, 7 ^, 8 primary). */
static void wrap(char *out, size_t n, const char *c, int lc, int need) {
  snprintf(out, n, lc < need ? "(%s)" : "%s", c);
}

/* A random expression tree of at most `depth` levels, as calc text (minimal parentheses, so the
 * parser's precedence and associativity are what is tested) and as Python text (explicit).
 * Returns the calc text's level, -1 when a text did not fit. */
static int gen(int depth, char *c, char *py) {
  char c1[BUF], p1[BUF], c2[BUF], p2[BUF], c3[BUF], p3[BUF], w1[BUF], w2[BUF];
  int kind = depth == 0 ? (int)rnd(2) : (int)rnd(16);
  static const char *const consts[] = {"0", "0.5", "1", "2", "3", "10", "0.001", "1.5e1"};
  if (kind == 0) {
    snprintf(c, BUF, "%c", 'A' + rnd(4));
    snprintf(py, BUF, "%s", c);
    return 8;
  }
  if (kind == 1) {
    if (rnd(10) == 0) {
      snprintf(c, BUF, "pi");
      snprintf(py, BUF, "math.pi");
    } else {
      snprintf(c, BUF, "%s", consts[rnd(8)]);
      snprintf(py, BUF, "%s", c);
    }
    return 8;
  }
  int l1 = gen(depth - 1, c1, p1), l2 = gen(depth - 1, c2, p2), l3 = 0, n;
  if (l1 < 0 || l2 < 0) return -1;
  int level;
  if (kind <= 6) { /* arithmetic: + - * / % ^ */
    static const char *const ops[] = {"+", "-", "*", "/", "%", "^"};
    int op = kind - 2 > 5 ? 5 : kind - 2, lv = op < 2 ? 4 : op < 5 ? 5 : 7;
    if (op == 5) {
      wrap(w1, BUF, c1, l1, 8), wrap(w2, BUF, c2, l2, 6);
    } else {
      wrap(w1, BUF, c1, l1, lv), wrap(w2, BUF, c2, l2, lv + 1);
    }
    n = snprintf(c, BUF, "%s %s %s", w1, ops[op], w2);
    if (op == 3)
      snprintf(py, BUF, "F(%s / %s)", p1, p2);
    else if (op == 4)
      snprintf(py, BUF, "F(math.fmod(%s, %s))", p1, p2);
    else if (op == 5)
      snprintf(py, BUF, "F(math.pow(%s, %s))", p1, p2);
    else
      snprintf(py, BUF, "F(%s %s %s)", p1, ops[op], p2);
    level = lv;
  } else if (kind == 7) { /* a comparison */
    static const char *const ops[] = {"<", "<=", ">", ">=", "==", "!="};
    int op = rnd(6);
    wrap(w1, BUF, c1, l1, 4), wrap(w2, BUF, c2, l2, 4);
    n = snprintf(c, BUF, "%s %s %s", w1, ops[op], w2);
    snprintf(py, BUF, "float(%s %s %s)", p1, ops[op], p2);
    level = 3;
  } else if (kind == 8 || kind == 9) { /* && or || */
    int is_or = kind == 9;
    wrap(w1, BUF, c1, l1, is_or ? 1 : 2), wrap(w2, BUF, c2, l2, is_or ? 2 : 3);
    n = snprintf(c, BUF, "%s %s %s", w1, is_or ? "||" : "&&", w2);
    snprintf(py, BUF, "float(bool(%s) %s bool(%s))", p1, is_or ? "or" : "and", p2);
    level = is_or ? 1 : 2;
  } else if (kind == 10) { /* unary - or ! */
    int neg = rnd(2);
    wrap(w1, BUF, c1, l1, 6);
    n = snprintf(c, BUF, "%s%s", neg ? "-" : "!", w1);
    snprintf(py, BUF, neg ? "(-%s)" : "float(not %s)", p1);
    level = 6;
  } else if (kind == 11) { /* the conditional */
    l3 = gen(depth - 1, c3, p3);
    if (l3 < 0) return -1;
    wrap(w1, BUF, c1, l1, 1);
    n = snprintf(c, BUF, "%s ? %s : %s", w1, c2, c3);
    snprintf(py, BUF, "(%s if %s else %s)", p2, p1, p3);
    level = 0;
  } else if (kind <= 13) { /* a function of one argument */
    static const char *const f[] = {"abs", "sqrt", "exp",  "ln",   "log10", "sin", "cos",
                                    "tan", "asin", "acos", "atan", "floor", "ceil"};
    static const char *const pf[] = {
        "math.fabs", "math.sqrt", "math.exp",  "math.log",  "math.log10", "math.sin", "math.cos",
        "math.tan",  "math.asin", "math.acos", "math.atan", "math.floor", "math.ceil"};
    int i = rnd(13);
    n = snprintf(c, BUF, "%s(%s)", f[i], c1);
    snprintf(py, BUF, "F(%s(%s))", pf[i], p1);
    level = 8;
  } else if (kind == 14) { /* two arguments */
    static const char *const f[] = {"atan2", "pow", "hypot", "fmod"};
    int i = rnd(4);
    n = snprintf(c, BUF, "%s(%s, %s)", f[i], c1, c2);
    snprintf(py, BUF, "F(math.%s(%s, %s))", f[i], p1, p2);
    level = 8;
  } else { /* min or max of two or three */
    int mx = rnd(2), three = rnd(2);
    l3 = three ? gen(depth - 1, c3, p3) : 0;
    if (l3 < 0) return -1;
    n = snprintf(c, BUF, "%s(%s, %s%s%s)", mx ? "max" : "min", c1, c2, three ? ", " : "",
                 three ? c3 : "");
    snprintf(py, BUF, "F(%s(%s, %s%s%s))", mx ? "max" : "min", p1, p2, three ? ", " : "",
             three ? p3 : "");
    level = 8;
  }
  if (n < 0 || n >= BUF - 2 || strlen(py) >= BUF - 2) return -1;
  return level;
}

static fdi_engine *calc_engine(const char *expr, int n) {
  static char cfg[4 * BUF];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\n"
           "blocks = ( { name = \"in\"; type = \"input\"; width = %d; },\n"
           "  { name = \"c\"; type = \"calc\"; n = %d; expr = \"%s\"; } );\n"
           "connections = [ \"in.OUT -> c.IN\" ];\n",
           n, n, expr);
  return load_ok(cfg);
}

static void put(fdi_engine *e, int i, double v, fdi_quality q) {
  char name[32];
  snprintf(name, sizeof name, "in.OUT[%d]", i);
  assert_int_equal(fdi_engine_write(e, ref_of(e, name), v, q), FDI_OK);
}

/* 1500 random expressions of up to 4 levels over four inputs in [-4, 4]: the calc block's OUT
 * against Python's value of the same tree, exactly (the same IEEE arithmetic and libm), and BAD
 * exactly where Python raises or meets a value that is not finite. */
static void test_random_expressions_against_python(void **state) {
  (void)state;
  if (system("/usr/bin/python3 -c 'import math' 2> /dev/null") != 0) {
    print_message("no python3: the comparison is skipped\n");
    return;
  }
  enum { N = 1500 };
  static char cexpr[N][BUF];
  static double in[N][4];
  char path[256], cmd[600];
  snprintf(path, sizeof path, "%s/tests/calc_cases.txt", build_dir());
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  for (int k = 0; k < N; k++) {
    char py[BUF];
    while (gen(1 + rnd(4), cexpr[k], py) < 0) {
    }
    fprintf(f, "%s", py);
    for (int i = 0; i < 4; i++) {
      in[k][i] = ((int)rnd(8001) - 4000) / 1000.0;
      fprintf(f, "\t%.17g", in[k][i]);
    }
    fprintf(f, "\n");
  }
  fclose(f);
  snprintf(cmd, sizeof cmd, "/usr/bin/python3 tests/calc_reference.py < %s > %s.out", path, path);
  assert_int_equal(system(cmd), 0);
  snprintf(cmd, sizeof cmd, "%s.out", path);
  FILE *r = fopen(cmd, "r");
  assert_non_null(r);
  int bad = 0, good = 0;
  for (int k = 0; k < N; k++) {
    char line[64];
    assert_non_null(fgets(line, sizeof line, r));
    fdi_engine *e = calc_engine(cexpr[k], 4);
    for (int i = 0; i < 4; i++) put(e, i, in[k][i], FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    fdi_signal y = fdi_engine_read(e, ref_of(e, "c.OUT"));
    fdi_engine_free(e);
    if (strncmp(line, "bad", 3) == 0) {
      if (y.q != FDI_BAD)
        fail_msg("%s at %g %g %g %g: calc %.17g, Python raises", cexpr[k], in[k][0], in[k][1],
                 in[k][2], in[k][3], y.v);
      bad++;
      continue;
    }
    double want = strtod(line, NULL);
    if (y.q == FDI_BAD || y.v != want)
      fail_msg("%s at %g %g %g %g: calc %.17g (quality %d), Python %.17g", cexpr[k], in[k][0],
               in[k][1], in[k][2], in[k][3], y.v, y.q, want);
    good++;
  }
  fclose(r);
  print_message("%d expressions equal to Python's value, %d BAD where Python raises\n", good, bad);
  assert_true(good > N / 2 && bad > 20); /* both answers tested */
}

/* Quality: a BAD input makes OUT BAD only where the expression uses it this scan (the
 * conditional's other branch, the right side of a decided && or ||); UNCERTAIN carries through;
 * an operation with no finite answer holds the last good value, BAD. */
static void test_quality_follows_what_was_used(void **state) {
  (void)state;
  fdi_engine *e = calc_engine("A > 0 ? B : C", 3);
  put(e, 0, 1.0, FDI_GOOD), put(e, 1, 5.0, FDI_GOOD), put(e, 2, NAN, FDI_BAD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  fdi_signal y = fdi_engine_read(e, ref_of(e, "c.OUT"));
  assert_near(y.v, 5.0, 0.0);
  assert_int_equal(y.q, FDI_GOOD);
  put(e, 0, -1.0, FDI_GOOD); /* now C is used */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  y = fdi_engine_read(e, ref_of(e, "c.OUT"));
  assert_int_equal(y.q, FDI_BAD);
  assert_near(y.v, 5.0, 0.0);                               /* the last good value held */
  put(e, 0, -1.0, FDI_UNCERTAIN), put(e, 2, 7.0, FDI_GOOD); /* the condition's quality */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  y = fdi_engine_read(e, ref_of(e, "c.OUT"));
  assert_near(y.v, 7.0, 0.0);
  assert_int_equal(y.q, FDI_UNCERTAIN);
  fdi_engine_free(e);

  e = calc_engine("A && B || C", 3);
  put(e, 0, 0.0, FDI_GOOD), put(e, 1, NAN, FDI_BAD), put(e, 2, 2.0, FDI_UNCERTAIN);
  assert_int_equal(fdi_engine_tick(e), FDI_OK); /* A false: B unused; C decides, UNCERTAIN */
  y = fdi_engine_read(e, ref_of(e, "c.OUT"));
  assert_near(y.v, 1.0, 0.0);
  assert_int_equal(y.q, FDI_UNCERTAIN);
  put(e, 0, 3.0, FDI_GOOD); /* A true: B is used */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "c.OUT")).q, FDI_BAD);
  fdi_engine_free(e);

  e = calc_engine("(A - 32) / 1.8 + sqrt(B) + 0 * ln(A)", 2); /* degF to degC, a root */
  put(e, 0, 212.0, FDI_GOOD), put(e, 1, 16.0, FDI_GOOD);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "c.OUT"), 104.0, 1e-12);
  put(e, 1, -1.0, FDI_GOOD); /* sqrt(-1): no finite answer */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  y = fdi_engine_read(e, ref_of(e, "c.OUT"));
  assert_int_equal(y.q, FDI_BAD);
  assert_near(y.v, 104.0, 1e-12);
  put(e, 0, 0.0, FDI_GOOD), put(e, 1, 0.0, FDI_GOOD); /* ln(0), however it is weighted */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "c.OUT")).q, FDI_BAD);
  put(e, 0, 50.0, FDI_GOOD); /* recovers */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "c.OUT"), 10.0, 1e-12);
  fdi_engine_free(e);
}

/* Numbers are read without the C library (blocks use none of it but libm and strings): every
 * decimal one writes in a diagram to the double the C compiler makes of it. */
static void test_numbers_read_exactly(void **state) {
  (void)state;
  static const struct {
    const char *text;
    double v;
  } nums[] = {{"0.1 + 0.2", 0.1 + 0.2},
              {"1e-3", 1e-3},
              {"123.456e2", 123.456e2},
              {".5", .5},
              {"2.5E+3", 2.5E+3},
              {"1e22", 1e22},
              {"9007199254740991", 9007199254740991.0},
              {"0.000001234", 0.000001234},
              {"3.14159265358979", 3.14159265358979}};
  for (size_t i = 0; i < sizeof nums / sizeof nums[0]; i++) {
    fdi_engine *e = calc_engine(nums[i].text, 1);
    put(e, 0, 0.0, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double got = value_of(e, "c.OUT");
    if (got != nums[i].v) fail_msg("%s: %.17g, the compiler's %.17g", nums[i].text, got, nums[i].v);
    fdi_engine_free(e);
  }
}

/* Mistakes are refused at load, with the column of the mistake. */
static void test_mistakes_name_their_column(void **state) {
  (void)state;
  static const char *const bad[][2] = {
      {"A +", "column 4: the expression ends early"},
      {"A ** 2", "column 4: unexpected '*'"},
      {"sin(A, B)", "column 1: sin takes one argument, not 2"},
      {"min(A)", "column 1: min takes 2 to 16 arguments, not 1"},
      {"A + E", "column 5: E is not an input (n = 2: A to B)"},
      {"A < B < 1", "column 7: comparisons do not chain"},
      {"foo(A)", "column 1: 'foo' is no function, input or constant"},
      {"(A + 1", "column 7: expected ')'"},
      {"A = 2", "column 3: unexpected '='"},
      {"A & B", "column 3: unexpected '&'"},
      {"2A", "column 2: a number runs into a name"},
      {"1e + A", "column 1: a number that does not read"},
      {"A ? B", "column 6: expected ':' of the conditional"},
      {"A B", "column 3: unexpected 'B'"},
      {"", "column 1: the expression ends early"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char cfg[512];
    snprintf(cfg, sizeof cfg,
             "base_tick = 1.0;\nblocks = ( { name = \"in\"; type = \"input\"; width = 2; },\n"
             "  { name = \"c\"; type = \"calc\"; n = 2; expr = \"%s\"; } );\n"
             "connections = [ \"in.OUT -> c.IN\" ];\n",
             bad[i][0]);
    const char *msg = load_fails(cfg);
    if (!strstr(msg, bad[i][1]) || !strstr(msg, "block 'c' (calc): parameter 'expr'"))
      fail_msg("'%s': expected '%s' in: %s", bad[i][0], bad[i][1], msg);
  }
  /* nesting past 200 levels is refused before it could exhaust the stack */
  static char deep[1202], cfg[1600];
  memset(deep, '(', 600);
  deep[600] = 'A';
  memset(deep + 601, ')', 600);
  deep[1201] = '\0';
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\nblocks = ( { name = \"in\"; type = \"input\"; },\n"
           "  { name = \"c\"; type = \"calc\"; expr = \"%s\"; } );\n"
           "connections = [ \"in.OUT -> c.IN\" ];\n",
           deep);
  assert_non_null(strstr(load_fails(cfg), "nests too deeply"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_random_expressions_against_python),
      cmocka_unit_test(test_quality_follows_what_was_used),
      cmocka_unit_test(test_numbers_read_exactly),
      cmocka_unit_test(test_mistakes_name_their_column),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
