/*
 * cli.h - the fdi program's commands: one exit status list, and each command's options as one
 * table that both parses them and writes the usage text.
 *
 * A command is a spec (its synopsis, description, options and epilogue) and two functions:
 * cli_parse fills the command's options struct from argv by the table (and checks each value's
 * kind and range, naming the option), then the command's run function does the work with one
 * cleanup path and returns an fdi_exit.
 */
#ifndef FDI_CLI_H
#define FDI_CLI_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "fdi/fdi.h"

/* The exit status of every command, and of fdi itself. */
typedef enum {
  FDI_EXIT_OK = 0,     /* done */
  FDI_EXIT_RUN = 1,    /* a run failed: a block fault, an output error, a lost peer, a refusal */
  FDI_EXIT_USAGE = 2,  /* wrong usage: an unknown option, a value out of range, a missing file */
  FDI_EXIT_CONFIG = 3, /* an invalid config, plugin, study or data set */
} fdi_exit;

/* The exit status for a library status (FDI_OK 0, an invalid argument 2, an invalid config,
 * parameter or plugin 3, anything else 1): the one place the two meet. */
fdi_exit fdi_exit_of(fdi_status st);

typedef enum {
  CLI_FLAG,   /* int = 1 */
  CLI_UNFLAG, /* int = 0 (--no-view beside --view) */
  CLI_STRING, /* const char * */
  CLI_LIST,   /* cli_list: repeatable */
  CLI_U64,    /* uint64_t, a non-negative integer */
  CLI_INT,    /* int, within [lo, hi] when limits say so */
  CLI_REAL,   /* double, finite, within the limits */
  CLI_ENUM,   /* int: the index of the value in values (NULL-terminated) */
} cli_kind;

/* Range flags for CLI_INT and CLI_REAL, as fdi_param_desc's (FDI_HAS_MIN, ...). */

typedef struct {
  const char **v;
  int n;
} cli_list;

typedef struct {
  const char *name; /* the long name, without -- */
  char short_name;  /* 0: none */
  cli_kind kind;
  size_t offset;       /* of the value in the command's options struct */
  const char *metavar; /* the value's name in the usage ("N", "FILE"); NULL for a flag */
  const char *help;    /* its lines in the usage, '\n' between them */
  int optional;        /* the value may be left out (--realtime[=X]): then `implied` is parsed */
  const char *implied;
  int limits; /* FDI_HAS_MIN | FDI_MIN_OPEN | FDI_HAS_MAX | FDI_MAX_OPEN */
  double lo, hi;
  const char *wants;         /* the error's words: "--pace wants <wants>, not 'x'" */
  const char *const *values; /* CLI_ENUM */
  size_t given;              /* offset + 1 of an int set to 1 when given; 0: none */
  const char *word;          /* CLI_INT: a word also taken ("auto"), stored as word_value */
  int word_value;
} cli_option;

#define CLI_GIVEN(type, field) (offsetof(type, field) + 1)
/* One row: long name, short name (0: none), kind, the options struct and its field, the
 * value's name in the usage (NULL for a flag), the help, then any other fields
 * (.limits = ..., .wants = ..., .given = CLI_GIVEN(type, field), ...). */
#define CLI_OPT(lname, sname, k, type, f, mv, text, ...)                                           \
  {                                                                                                \
    .name = lname, .short_name = sname, .kind = k, .offset = offsetof(type, f), .metavar = mv,     \
    .help = text, __VA_ARGS__                                                                      \
  }

typedef struct {
  const char *name;     /* "sim", "identify ts": named in errors as "fdi <name>: " */
  const char *synopsis; /* the "usage: ..." lines, each ending in '\n' */
  const char *about;    /* the description after a blank line, or NULL */
  const cli_option *options;
  int n_options;
  const char *epilogue;   /* after the options, or NULL */
  int min_args, max_args; /* positional arguments; max_args -1: any number */
  int column;             /* where the options' help starts in the usage (0: 23) */
} cli_spec;

/* The usage text: synopsis, about, one line per option (-h, --help is not listed), epilogue. */
void cli_usage(const cli_spec *spec, FILE *out);

/* Parses argv[1..] (argv[0] is the command's name) into opts, whose fields the table's offsets
 * name (the caller presets the defaults). On success returns 1 and sets *args and *n_args to
 * the positional arguments. Otherwise returns 0 and *code: FDI_EXIT_OK after --help (the usage
 * on standard output), FDI_EXIT_USAGE with the reason (and, for an unknown option or a wrong
 * number of arguments, the usage) on standard error, FDI_EXIT_RUN when out of memory. Lists are
 * allocated: cli_free releases them, also after a failed parse. */
int cli_parse(const cli_spec *spec, int argc, char **argv, void *opts, char ***args, int *n_args,
              fdi_exit *code);
void cli_free(const cli_spec *spec, void *opts);

/* A command's work once its options are parsed: opts is the struct cli_parse filled. */
typedef fdi_exit (*cli_run_fn)(void *opts, char **args, int n_args);

/* A whole command: cli_parse, then run (when the parse says so), then cli_free. opts holds the
 * defaults on entry. Returns the exit status. */
fdi_exit cli_main(const cli_spec *spec, int argc, char **argv, void *opts, cli_run_fn run);

/* Prints "fdi <name>: <message>\n" to standard error and returns code. */
fdi_exit cli_fail(const cli_spec *spec, fdi_exit code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif
