/* cli.c - option tables: parsing (getopt_long) and usage text from the same rows. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_OPTIONS = 48, DEFAULT_COLUMN = 23 };

fdi_exit fdi_exit_of(fdi_status st) {
  switch (st) {
  case FDI_OK: return FDI_EXIT_OK;
  case FDI_ERR_ARG: return FDI_EXIT_USAGE;
  case FDI_ERR_CONFIG:
  case FDI_ERR_PARAM:
  case FDI_ERR_PLUGIN: return FDI_EXIT_CONFIG;
  default: return FDI_EXIT_RUN;
  }
}

fdi_exit cli_fail(const cli_spec *spec, fdi_exit code, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fprintf(stderr, "fdi %s: ", spec->name);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
  return code;
}

static int takes_value(const cli_option *o) { return o->kind != CLI_FLAG && o->kind != CLI_UNFLAG; }

void cli_usage(const cli_spec *spec, FILE *out) {
  const int column = spec->column > 0 ? spec->column : DEFAULT_COLUMN;
  fputs(spec->synopsis, out);
  if (spec->about) fprintf(out, "\n%s", spec->about);
  for (int i = 0; i < spec->n_options; i++) {
    const cli_option *o = &spec->options[i];
    char head[96];
    int n = o->short_name ? snprintf(head, sizeof head, "  -%c, --%s", o->short_name, o->name)
                          : snprintf(head, sizeof head, "      --%s", o->name);
    if (takes_value(o) && o->metavar)
      snprintf(head + n, sizeof head - (size_t)n, o->optional ? "[=%s]" : " %s", o->metavar);
    fputs(head, out);
    int col = (int)strlen(head);
    /* the help starts at column, or on the next line after a long head */
    if (col + 2 > column) fprintf(out, "\n%*s", column, ""), col = column;
    fprintf(out, "%*s", column - col, "");
    for (const char *h = o->help; *h; h++) {
      fputc(*h, out);
      if (*h == '\n' && h[1]) fprintf(out, "%*s", column, "");
    }
    fputc('\n', out);
  }
  if (spec->epilogue) fputs(spec->epilogue, out);
}

static void *field(void *opts, size_t offset) { return (char *)opts + offset; }

/* Whether text is a number within the option's limits; stores it. */
static int parse_real(const cli_option *o, const char *text, double *v) {
  char *end;
  errno = 0;
  *v = strtod(text, &end);
  if (end == text || *end || errno || !isfinite(*v)) return 0;
  if ((o->limits & FDI_HAS_MIN) && ((o->limits & FDI_MIN_OPEN) ? !(*v > o->lo) : !(*v >= o->lo)))
    return 0;
  if ((o->limits & FDI_HAS_MAX) && ((o->limits & FDI_MAX_OPEN) ? !(*v < o->hi) : !(*v <= o->hi)))
    return 0;
  return 1;
}

static int is_whole(const char *text) {
  if (!*text) return 0;
  for (const char *c = text; *c; c++)
    if (*c < '0' || *c > '9') return 0;
  return 1;
}

/* What a value of o must be, for its error: its own words, else its kind and range. */
static void describe(const cli_option *o, char *buf, size_t len) {
  if (o->wants) {
    snprintf(buf, len, "%s", o->wants);
    return;
  }
  if (o->kind == CLI_U64) {
    snprintf(buf, len, "a non-negative integer");
    return;
  }
  const char *what = o->kind == CLI_INT ? "an integer" : "a number";
  int lo = o->limits & FDI_HAS_MIN, hi = o->limits & FDI_HAS_MAX;
  if (lo && hi && o->kind == CLI_INT)
    snprintf(buf, len, "%s from %g to %g", what, o->lo, o->hi);
  else if (lo && hi)
    snprintf(buf, len, "%s in %c%g, %g%c", what, o->limits & FDI_MIN_OPEN ? '(' : '[', o->lo, o->hi,
             o->limits & FDI_MAX_OPEN ? ')' : ']');
  else if (lo)
    snprintf(buf, len, "%s %s %g", what, o->limits & FDI_MIN_OPEN ? ">" : ">=", o->lo);
  else if (hi)
    snprintf(buf, len, "%s %s %g", what, o->limits & FDI_MAX_OPEN ? "<" : "<=", o->hi);
  else
    snprintf(buf, len, "%s", what);
}

/* Stores the value of option o; 0 and a message when it is not one. */
static int store(const cli_spec *spec, const cli_option *o, const char *text, void *opts,
                 int max_list) {
  void *dst = field(opts, o->offset);
  switch (o->kind) {
  case CLI_FLAG: *(int *)dst = 1; return 1;
  case CLI_UNFLAG: *(int *)dst = 0; return 1;
  case CLI_STRING: *(const char **)dst = text; return 1;
  case CLI_LIST: {
    cli_list *l = dst;
    if (!l->v && !(l->v = calloc((size_t)max_list + 1, sizeof *l->v))) {
      cli_fail(spec, FDI_EXIT_RUN, "out of memory");
      return -1;
    }
    l->v[l->n++] = text;
    return 1;
  }
  case CLI_U64: {
    errno = 0;
    unsigned long long v = is_whole(text) ? strtoull(text, NULL, 10) : 0;
    if (!is_whole(text) || errno) break;
    *(uint64_t *)dst = (uint64_t)v;
    return 1;
  }
  case CLI_INT: {
    double v;
    char *end;
    if (o->word && !strcmp(text, o->word)) {
      *(int *)dst = o->word_value;
      return 1;
    }
    errno = 0;
    long l = strtol(text, &end, 10);
    if (end == text || *end || errno || l < -2147483647L || l > 2147483647L) break;
    if (!parse_real(o, text, &v)) break;
    *(int *)dst = (int)l;
    return 1;
  }
  case CLI_REAL:
    if (!parse_real(o, text, (double *)dst)) break;
    return 1;
  case CLI_ENUM:
    for (int k = 0; o->values[k]; k++)
      if (!strcmp(text, o->values[k])) {
        *(int *)dst = k;
        return 1;
      }
    {
      char list[256] = "";
      size_t n = 0;
      for (int k = 0; o->values[k] && n < sizeof list; k++)
        n += (size_t)snprintf(list + n, sizeof list - n, "%s%s", k ? " or " : "", o->values[k]);
      cli_fail(spec, FDI_EXIT_USAGE, "--%s is %s, not '%s'", o->name, list, text);
    }
    return 0;
  }
  char w[128];
  describe(o, w, sizeof w);
  cli_fail(spec, FDI_EXIT_USAGE, "--%s wants %s, not '%s'", o->name, w, text);
  return 0;
}

int cli_parse(const cli_spec *spec, int argc, char **argv, void *opts, char ***args, int *n_args,
              fdi_exit *code) {
  struct option lo[MAX_OPTIONS + 2];
  char shorts[3 * MAX_OPTIONS + 4] = ":";
  size_t ns = 1;
  if (spec->n_options > MAX_OPTIONS) {
    *code = cli_fail(spec, FDI_EXIT_RUN, "too many options in its table");
    return 0;
  }
  for (int i = 0; i < spec->n_options; i++) {
    const cli_option *o = &spec->options[i];
    int has = !takes_value(o) ? no_argument : o->optional ? optional_argument : required_argument;
    lo[i] = (struct option){o->name, has, NULL, 256 + i};
    if (o->short_name) {
      shorts[ns++] = o->short_name;
      if (has != no_argument) shorts[ns++] = ':';
      if (has == optional_argument) shorts[ns++] = ':';
    }
  }
  lo[spec->n_options] = (struct option){"help", no_argument, NULL, 'h'};
  lo[spec->n_options + 1] = (struct option){0, 0, 0, 0};
  shorts[ns++] = 'h';
  shorts[ns] = '\0';
  optind = 0; /* 0, not 1: glibc then also forgets a previous parse half-way through a word */
  opterr = 0;
  int c;
  while ((c = getopt_long(argc, argv, shorts, lo, NULL)) != -1) {
    if (c == 'h') {
      cli_usage(spec, stdout);
      *code = FDI_EXIT_OK;
      return 0;
    }
    const cli_option *o = NULL;
    if (c >= 256)
      o = &spec->options[c - 256];
    else
      for (int i = 0; i < spec->n_options && c != '?' && c != ':'; i++)
        if (spec->options[i].short_name == c) o = &spec->options[i];
    if (!o) {
      const char *bad = argv[optind - 1];
      if (c == ':')
        cli_fail(spec, FDI_EXIT_USAGE, "%s wants a value", bad);
      else if (optopt && optopt < 256)
        cli_fail(spec, FDI_EXIT_USAGE, "unknown option -%c", optopt);
      else
        cli_fail(spec, FDI_EXIT_USAGE, "unknown option %s", bad);
      cli_usage(spec, stderr);
      *code = FDI_EXIT_USAGE;
      return 0;
    }
    const char *text = optarg ? optarg : o->optional ? o->implied : NULL;
    int r = store(spec, o, text, opts, argc);
    if (r <= 0) {
      *code = r < 0 ? FDI_EXIT_RUN : FDI_EXIT_USAGE;
      return 0;
    }
    if (o->given) *(int *)field(opts, o->given - 1) = 1;
  }
  int left = argc - optind;
  if (left < spec->min_args || (spec->max_args >= 0 && left > spec->max_args)) {
    cli_usage(spec, stderr);
    *code = FDI_EXIT_USAGE;
    return 0;
  }
  *args = argv + optind;
  *n_args = left;
  return 1;
}

void cli_free(const cli_spec *spec, void *opts) {
  for (int i = 0; i < spec->n_options; i++)
    if (spec->options[i].kind == CLI_LIST) {
      cli_list *l = field(opts, spec->options[i].offset);
      free(l->v);
      *l = (cli_list){0};
    }
}

fdi_exit cli_main(const cli_spec *spec, int argc, char **argv, void *opts, cli_run_fn run) {
  char **args;
  int n_args;
  fdi_exit rc;
  if (cli_parse(spec, argc, argv, opts, &args, &n_args, &rc)) rc = run(opts, args, n_args);
  cli_free(spec, opts);
  return rc;
}
