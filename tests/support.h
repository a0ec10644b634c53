/* support.h - helpers shared by the test programs. Tests run from the repository root. */
#ifndef FDI_TEST_SUPPORT_H
#define FDI_TEST_SUPPORT_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
/* cmocka.h needs the three above */
#include <cmocka.h>

#include "fdi/fdi.h"

/* Fails unless |a - b| <= tol (NaN never passes); prints both values in full precision. */
#define assert_near(a, b, tol) assert_near_at((a), (b), (tol), __FILE__, __LINE__)
void assert_near_at(double a, double b, double tol, const char *file, int line);

/* Loads a config from text (named "test.cfg" in messages); fails the test on error. */
fdi_engine *load_ok(const char *text);
/* Loads a config file with options (may be NULL); fails the test, with the message, on error. */
fdi_engine *load_file_ok(const char *path, const fdi_load_options *opt);
/* Loads a config that must fail; returns the message. */
const char *load_fails(const char *text);
/* The build directory (FDI_BUILD, default "build"). */
const char *build_dir(void);
/* Finds a signal; fails the test when it does not exist. */
fdi_ref ref_of(fdi_engine *e, const char *name);
/* Reads a signal value by name. */
double value_of(fdi_engine *e, const char *name);
/* A whole file as a string (malloc'd; the caller frees it); fails the test when unreadable. */
char *read_text(const char *path);
/* Writes a file from a printf format; fails the test when it cannot. */
void write_text(const char *path, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Standard error into a temporary file from begin to end (end puts it back and copies what was
 * written into out, NUL-terminated), for testing what code prints or does not. Nothing between
 * the two may fail an assertion: cmocka's message would go to the file. */
typedef struct {
  FILE *file;
  int saved;
} stderr_capture;
stderr_capture capture_stderr_begin(void);
void capture_stderr_end(stderr_capture c, char *out, size_t len);

/* A standard normal sample from a xorshift64 generator (Box-Muller); *state is the generator's
 * state (any nonzero seed), so that each test draws its own reproducible sequence. */
double gauss_draw(unsigned long long *state);

/* Runs a shell command, returns its exit status and its standard output in out. */
int run_command(const char *cmd, char *out, size_t len);

#endif
