/* support.c - see support.h. */
#define _POSIX_C_SOURCE 200809L
#include "support.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fdi/sim.h"

/* The tests load configs with plants: libfdi-sim's types are added to the registry of each
 * engine they load (no registry is process-wide). */
static const fdi_load_options with_plants = {.add_types = fdi_sim_add_types};

static const fdi_load_options *plants(const fdi_load_options *opt, fdi_load_options *copy) {
  if (!opt) return &with_plants;
  *copy = *opt;
  if (!copy->registry && !copy->add_types) copy->add_types = fdi_sim_add_types;
  return copy;
}

void assert_near_at(double a, double b, double tol, const char *file, int line) {
  if (fabs(a - b) <= tol) return;
  print_error("%.17g != %.17g (difference %.3g, tolerance %.3g)\n", a, b, fabs(a - b), tol);
  _fail(file, line);
}

static char last_error[FDI_ERR_LEN];

fdi_engine *load_ok(const char *text) {
  fdi_engine *e =
      fdi_engine_load_string(text, "test.cfg", &with_plants, last_error, sizeof last_error);
  if (!e) fail_msg("config did not load: %s", last_error);
  return e;
}

fdi_engine *load_file_ok(const char *path, const fdi_load_options *opt) {
  fdi_load_options copy;
  fdi_engine *e = fdi_engine_load(path, plants(opt, &copy), last_error, sizeof last_error);
  if (!e) fail_msg("config did not load: %s", last_error);
  return e;
}

const char *load_fails(const char *text) {
  last_error[0] = '\0';
  fdi_engine *e =
      fdi_engine_load_string(text, "test.cfg", &with_plants, last_error, sizeof last_error);
  if (e) {
    fdi_engine_free(e);
    fail_msg("config loaded but should have failed:\n%s", text);
  }
  return last_error;
}

const char *build_dir(void) {
  const char *b = getenv("FDI_BUILD");
  return b && *b ? b : "build";
}

fdi_ref ref_of(fdi_engine *e, const char *name) {
  fdi_ref r = {0, 0, 0};
  if (fdi_engine_find(e, name, &r) != FDI_OK) fail_msg("%s", fdi_engine_error(e));
  return r;
}

double value_of(fdi_engine *e, const char *name) { return fdi_engine_read(e, ref_of(e, name)).v; }

int run_command(const char *cmd, char *out, size_t len) {
  FILE *p = popen(cmd, "r");
  if (!p) return -1;
  size_t n = fread(out, 1, len - 1, p);
  out[n] = '\0';
  int st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

void write_text(const char *path, const char *fmt, ...) {
  FILE *f = fopen(path, "w");
  if (!f) fail_msg("cannot write %s", path);
  va_list ap;
  va_start(ap, fmt);
  int ok = vfprintf(f, fmt, ap) >= 0;
  va_end(ap);
  ok &= fclose(f) == 0;
  if (!ok) fail_msg("cannot write %s", path);
}

char *read_text(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) fail_msg("cannot read %s", path);
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *s = n >= 0 ? malloc((size_t)n + 1) : NULL;
  if (!s) {
    fclose(f);
    fail_msg("cannot read %s", path);
  }
  s[fread(s, 1, (size_t)n, f)] = '\0';
  fclose(f);
  return s;
}

stderr_capture capture_stderr_begin(void) {
  fflush(stderr);
  stderr_capture c = {.file = tmpfile(), .saved = dup(fileno(stderr))};
  assert_non_null(c.file);
  assert_true(c.saved >= 0);
  dup2(fileno(c.file), fileno(stderr));
  return c;
}

void capture_stderr_end(stderr_capture c, char *out, size_t len) {
  fflush(stderr);
  dup2(c.saved, fileno(stderr));
  close(c.saved);
  rewind(c.file);
  size_t got = fread(out, 1, len - 1, c.file);
  out[got] = '\0';
  fclose(c.file);
}

static double uniform_draw(unsigned long long *x) {
  *x ^= *x << 13, *x ^= *x >> 7, *x ^= *x << 17;
  return ((double)(*x >> 11) + 0.5) / 9007199254740992.0;
}

double gauss_draw(unsigned long long *state) {
  double u = uniform_draw(state);
  return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * uniform_draw(state));
}
