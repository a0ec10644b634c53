/*
 * load.c - builds an engine from a config file parsed by libconfig.
 *
 * Every check names the file, the line and the thing at fault, so a user can fix a config
 * without reading code. The loader allocates everything the scans will touch; after it
 * returns, scans allocate nothing.
 */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <libconfig.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/csv.h"
#include "fdi/rng.h"
#include "engine_internal.h"

/* "did you mean" for names and enum values (defined with the name lists below). */
static const char *did_you_mean(char *buf, size_t len, const char *word, int n,
                                const char *(*name_at)(const void *, int), const void *ctx);
static const char *string_at(const void *list, int i);

/* A parameter override "block.param=value" from the caller (fdi sim --set). */
typedef struct {
  const char *text; /* as given, for messages */
  char block[128], param[128];
  config_t cfg; /* "v = value;" parsed by libconfig */
  const config_setting_t *value;
  int used;
} override;

typedef struct {
  const char *file;    /* name used in messages */
  const char *context; /* set while applying an override: messages name it instead of a line */
  int writing;         /* a write while running: file is the assignment, no line */
  override *over;
  int n_over;
  char dir[4096]; /* directory of the config, for relative plugin paths ("" = cwd) */
  char *err;
  size_t len;
  fdi_engine *e;
  config_t cfg;
  const char *text; /* the config's text, for line numbers */
  long *line_start; /* offset of each line of text (made on first use), n_lines of them */
  int n_lines;
  /* Connections, kept until the copy lists and task orders are built. */
  int *edge_src, *edge_dst, *edge_line;
  int n_edges;
  int **driven; /* per block, per input element (flattened): line of its driver, 0 = none */
} loader;

static fdi_status fail(loader *L, int line, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static fdi_status fail(loader *L, int line, const char *fmt, ...) {
  char msg[FDI_ERR_LEN];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  if (L->context)
    fdi_fmt(L->err, L->len, "%s: --set %s: %s", L->file, L->context, msg);
  else if (L->writing)
    fdi_fmt(L->err, L->len, "%s", msg);
  else if (line > 0)
    fdi_fmt(L->err, L->len, "%s:%d: %s", L->file, line, msg);
  else
    fdi_fmt(L->err, L->len, "%s: %s", L->file, msg);
  return FDI_ERR_CONFIG;
}

/* The start of line `line` (from 1) of the config's text, by an index of line starts made on
 * first use (a line number per connection stays linear in the number of connections); NULL
 * past the end or when out of memory. */
static const char *line_text(loader *L, int line) {
  if (!L->line_start) {
    int n = 1;
    for (const char *p = L->text; *p; p++) n += *p == '\n';
    L->line_start = malloc((size_t)n * sizeof *L->line_start);
    if (!L->line_start) return NULL;
    L->n_lines = 0;
    L->line_start[L->n_lines++] = 0;
    for (const char *p = L->text; *p; p++)
      if (*p == '\n') L->line_start[L->n_lines++] = (long)(p + 1 - L->text);
  }
  return line >= 1 && line <= L->n_lines ? L->text + L->line_start[line - 1] : NULL;
}

/* libconfig records a setting's line once it has read the next token, so the last element of
 * an array whose closing bracket sits on a line of its own is reported on the bracket's line.
 * Step back to the element's own line in that case. */
static int line_of(loader *L, const config_setting_t *s) {
  if (!s) return 0;
  int line = (int)config_setting_source_line(s);
  const config_setting_t *parent = config_setting_parent(s);
  if (!L->text || line <= 1 || !parent || config_setting_is_aggregate(s) ||
      !(config_setting_is_array(parent) || config_setting_is_list(parent)))
    return line;
  const char *p = line_text(L, line);
  if (!p) return line;
  while (*p == ' ' || *p == '\t') p++;
  if (*p != ']' && *p != ')') return line;
  /* Back to the previous line holding something other than blanks and comments. */
  for (int l = line - 1; l >= 1; l--) {
    const char *q = line_text(L, l);
    if (!q) break;
    while (*q == ' ' || *q == '\t') q++;
    if (*q && *q != '\n' && *q != '#' && !(q[0] == '/' && (q[1] == '/' || q[1] == '*'))) return l;
  }
  return line;
}

static const char *kind_name(int type) {
  switch (type) {
  case CONFIG_TYPE_INT:
  case CONFIG_TYPE_INT64: return "an integer";
  case CONFIG_TYPE_FLOAT: return "a real number";
  case CONFIG_TYPE_STRING: return "a string";
  case CONFIG_TYPE_BOOL: return "a boolean";
  case CONFIG_TYPE_ARRAY: return "an array [ ]";
  case CONFIG_TYPE_LIST: return "a list ( )";
  case CONFIG_TYPE_GROUP: return "a group { }";
  }
  return "nothing";
}

static const char *param_kind_name(fdi_param_kind k) {
  switch (k) {
  case FDI_PARAM_REAL: return "a real number";
  case FDI_PARAM_INT: return "an integer";
  case FDI_PARAM_BOOL: return "a boolean (true/false)";
  case FDI_PARAM_ENUM: return "one of the names listed for it";
  case FDI_PARAM_STRING: return "a string";
  case FDI_PARAM_REAL_ARRAY: return "an array of real numbers";
  case FDI_PARAM_STRING_ARRAY: return "an array of strings";
  }
  return "?";
}

static int get_number(const config_setting_t *s, double *out) {
  switch (config_setting_type(s)) {
  case CONFIG_TYPE_INT: *out = config_setting_get_int(s); return 0;
  case CONFIG_TYPE_INT64: *out = (double)config_setting_get_int64(s); return 0;
  case CONFIG_TYPE_FLOAT: *out = config_setting_get_float(s); return 0;
  default: return -1;
  }
}

static char *dup_str(const char *s) {
  size_t n = strlen(s) + 1;
  char *p = malloc(n);
  if (p) memcpy(p, s, n);
  return p;
}

/* A double as a long without undefined behaviour: saturated, NaN as 0. */
static long to_long(double x) {
  if (!(x == x)) return 0;
  if (x >= 0x1p62) return 0x3fffffffffffffffL;
  if (x <= -0x1p62) return -0x3fffffffffffffffL;
  return (long)x;
}

/* Periods: from a microsecond to about four months; a tick count: at most 2^53 (exact in a
 * double, so times stay exact multiples of the base tick). */
#define MIN_PERIOD 1e-6
#define MAX_PERIOD 1e7
#define MAX_TICKS  0x1p53

/* Every real number in the tree is finite: libconfig reads 1e999 (or a 400-digit literal with a
 * decimal point) as infinity without a word. */
static fdi_status check_finite(loader *L, const config_setting_t *s) {
  if (config_setting_type(s) == CONFIG_TYPE_FLOAT && !isfinite(config_setting_get_float(s))) {
    const char *name = L->context ? NULL : config_setting_name(s); /* an override's is "v" */
    return fail(L, line_of(L, s),
                "%s%s%sthe number is too large for a double (it overflows to infinity); "
                "give a finite value",
                name ? "'" : "", name ? name : "", name ? "': " : "");
  }
  if (config_setting_is_aggregate(s))
    for (int i = 0; i < config_setting_length(s); i++) {
      fdi_status st = check_finite(L, config_setting_get_elem(s, (unsigned)i));
      if (st != FDI_OK) return st;
    }
  return FDI_OK;
}

static fdi_status check_integer_literals_in(loader *L, const char *text, const char *file,
                                            int depth);

/* An @include at p (`@include "name"`): its file, relative to the config's folder as libconfig
 * takes it, is checked like the config itself; p moves past the directive. */
static fdi_status check_included(loader *L, const char **pp, int line, int depth) {
  const char *p = *pp + strlen("@include");
  while (*p == ' ' || *p == '\t') p++;
  if (*p != '"') return FDI_OK; /* not a directive libconfig takes: its parser says so */
  const char *name = ++p;
  while (*p && *p != '"' && *p != '\n') p++;
  char path[8192];
  snprintf(path, sizeof path, "%s%s%.*s", name[0] == '/' || !L->dir[0] ? "" : L->dir,
           name[0] == '/' || !L->dir[0] ? "" : "/", (int)(p - name), name);
  *pp = p;
  if (depth >= 10) return FDI_OK; /* libconfig refuses deeper nesting itself */
  FILE *f = fopen(path, "rb");
  if (!f) return FDI_OK; /* libconfig's parser names a missing file */
  char *buf = NULL;
  size_t len = 0, cap = 0;
  for (;;) {
    if (len + 4096 + 1 > cap) {
      char *nb = realloc(buf, cap = 2 * cap + 8192);
      if (!nb) {
        free(buf);
        fclose(f);
        return fail(L, line, "out of memory reading %s", path);
      }
      buf = nb;
    }
    size_t got = fread(buf + len, 1, 4096, f);
    len += got;
    if (got < 4096) break;
  }
  fclose(f);
  buf[len] = '\0';
  fdi_status st = check_integer_literals_in(L, buf, path, depth + 1);
  free(buf);
  return st;
}

/* libconfig 1.5 reads an integer literal with atoi-like wrapping: 4294967297 becomes 1, a
 * 40-digit number -1. Before trusting any integer, find every integer literal in the text
 * (outside strings and comments) and refuse those beyond 32 bits that lack the L suffix of a
 * 64-bit integer, and 64-bit ones beyond 64 bits; in every file @include pulls in too. */
static fdi_status check_integer_literals(loader *L, const char *text) {
  return check_integer_literals_in(L, text, NULL, 0);
}

static fdi_status check_integer_literals_in(loader *L, const char *text, const char *file,
                                            int depth) {
  const char *p = text;
  int line = 1;
  if (!p) return FDI_OK;
  while (*p) {
    if (*p == '\n') {
      line++, p++;
    } else if (*p == '@' && strncmp(p, "@include", 8) == 0) {
      fdi_status st = check_included(L, &p, line, depth);
      if (st != FDI_OK) return st;
    } else if (*p == '"') { /* a string, with escapes */
      for (p++; *p && *p != '"'; p++) {
        if (*p == '\\' && p[1]) p++;
        if (*p == '\n') line++;
      }
      if (*p) p++;
    } else if (*p == '#' || (p[0] == '/' && p[1] == '/')) {
      while (*p && *p != '\n') p++;
    } else if (p[0] == '/' && p[1] == '*') {
      for (p += 2; *p && !(p[0] == '*' && p[1] == '/'); p++)
        if (*p == '\n') line++;
      if (*p) p += 2;
    } else if (isdigit((unsigned char)*p) &&
               (p == text || !(isalnum((unsigned char)p[-1]) || p[-1] == '_' || p[-1] == '.'))) {
      const char *start = p;
      int hex = p[0] == '0' && (p[1] == 'x' || p[1] == 'X');
      if (hex) p += 2;
      while (hex ? isxdigit((unsigned char)*p) : isdigit((unsigned char)*p)) p++;
      if (!hex && (*p == '.' || *p == 'e' || *p == 'E')) { /* a real number: skip it */
        while (isalnum((unsigned char)*p) || *p == '.' || *p == '+' || *p == '-') p++;
        continue;
      }
      int is64 = *p == 'L';
      int neg = start > text && start[-1] == '-';
      errno = 0;
      unsigned long long u = strtoull(start, NULL, hex ? 16 : 10);
      int over =
          errno == ERANGE || (is64 ? u > (neg ? 0x8000000000000000ull : 0x7fffffffffffffffull)
                                   : u > (neg ? 0x80000000ull : 0x7fffffffull));
      if (over && file) { /* in an included file: its name and line, and where from */
        fdi_fmt(L->err, L->len,
                "%s:%d: the integer %s%.*s%s does not fit in %s bits: libconfig would read it "
                "wrapped around%s (included from %s)",
                file, line, neg ? "-" : "", (int)(p - start) > 40 ? 40 : (int)(p - start), start,
                p - start > 40 ? "..." : "", is64 ? "64" : "32",
                is64 ? "" : "; write it with an L suffix (64-bit) or as a real number", L->file);
        return FDI_ERR_CONFIG;
      }
      if (over)
        return fail(L, line,
                    "the integer %s%.*s%s does not fit in %s bits: libconfig would read it "
                    "wrapped around%s",
                    neg ? "-" : "", (int)(p - start) > 40 ? 40 : (int)(p - start), start,
                    p - start > 40 ? "..." : "", is64 ? "64" : "32",
                    is64 ? "" : "; write it with an L suffix (64-bit) or as a real number");
      while (*p == 'L') p++;
    } else {
      p++;
    }
  }
  return FDI_OK;
}

/* ---- Parameters ----------------------------------------------------------------------------- */

static void describe_range(const fdi_param_desc *d, char *buf, size_t len) {
  int lo = d->limits & FDI_HAS_MIN, hi = d->limits & FDI_HAS_MAX;
  if (lo && hi)
    snprintf(buf, len, "in %c%g, %g%c", d->limits & FDI_MIN_OPEN ? '(' : '[', d->min, d->max,
             d->limits & FDI_MAX_OPEN ? ')' : ']');
  else if (lo)
    snprintf(buf, len, "%s %g", d->limits & FDI_MIN_OPEN ? ">" : ">=", d->min);
  else if (hi)
    snprintf(buf, len, "%s %g", d->limits & FDI_MAX_OPEN ? "<" : "<=", d->max);
  else
    snprintf(buf, len, "any value");
}

static int in_range(const fdi_param_desc *d, double v) {
  if (d->limits & FDI_HAS_MIN && (d->limits & FDI_MIN_OPEN ? !(v > d->min) : !(v >= d->min)))
    return 0;
  if (d->limits & FDI_HAS_MAX && (d->limits & FDI_MAX_OPEN ? !(v < d->max) : !(v <= d->max)))
    return 0;
  return 1;
}

static fdi_status range_error(loader *L, int line, const fdi_block *b, const fdi_param_desc *d,
                              double v) {
  char r[96];
  describe_range(d, r, sizeof r);
  return fail(L, line, "block '%s' (%s): parameter '%s' = %g is out of range: must be %s", b->name,
              b->type->name, d->name, v, r);
}

static fdi_status set_default(loader *L, fdi_block *b, int i) {
  const fdi_param_desc *d = &b->type->params[i];
  fdi_param_value *v = &b->params[i];
  switch (d->kind) {
  case FDI_PARAM_REAL:
  case FDI_PARAM_INT:
  case FDI_PARAM_BOOL:
    v->real = d->def;
    v->integer = to_long(d->def); /* a default may be infinite (no limit) */
    break;
  case FDI_PARAM_STRING:
  case FDI_PARAM_ENUM:
    v->string = d->def_str ? d->def_str : "";
    if (d->kind == FDI_PARAM_ENUM) {
      v->integer = 0;
      for (int k = 0; d->enum_values[k]; k++)
        if (d->def_str && strcmp(d->enum_values[k], d->def_str) == 0) v->integer = k;
    }
    break;
  case FDI_PARAM_REAL_ARRAY:
    v->array = d->def_array;
    v->len = d->def_array_len;
    break;
  case FDI_PARAM_STRING_ARRAY:
    v->strings = NULL;
    v->len = 0;
    break;
  }
  (void)L;
  return FDI_OK;
}

static fdi_status set_param(loader *L, fdi_block *b, int i, const config_setting_t *s) {
  const fdi_param_desc *d = &b->type->params[i];
  fdi_param_value *v = &b->params[i];
  int line = line_of(L, s), type = config_setting_type(s);
  double x;
  /* param_line marks the parameter as given, and, for strings and arrays, as owning its memory:
   * set it once the value is stored. */
#define WRONG_KIND()                                                                               \
  fail(L, line, "block '%s' (%s): parameter '%s' must be %s, not %s", b->name, b->type->name,      \
       d->name, param_kind_name(d->kind), kind_name(type))
  switch (d->kind) {
  case FDI_PARAM_REAL:
    if (get_number(s, &x)) return WRONG_KIND();
    if (!in_range(d, x)) return range_error(L, line, b, d, x);
    v->real = x;
    v->integer = to_long(x);
    b->param_line[i] = line;
    return FDI_OK;
  case FDI_PARAM_INT:
    if (get_number(s, &x)) return WRONG_KIND();
    if (x != floor(x))
      return fail(L, line, "block '%s' (%s): parameter '%s' must be an integer, not %g", b->name,
                  b->type->name, d->name, x);
    if (!(fabs(x) <= 2147483647.0))
      return fail(L, line,
                  "block '%s' (%s): parameter '%s' = %.17g is too large: an integer parameter "
                  "is at most 2147483647 in magnitude",
                  b->name, b->type->name, d->name, x);
    if (!in_range(d, x)) return range_error(L, line, b, d, x);
    v->real = x;
    v->integer = (long)x;
    b->param_line[i] = line;
    return FDI_OK;
  case FDI_PARAM_BOOL:
    if (type != CONFIG_TYPE_BOOL) return WRONG_KIND();
    v->integer = config_setting_get_bool(s);
    v->real = (double)v->integer;
    b->param_line[i] = line;
    return FDI_OK;
  case FDI_PARAM_STRING:
  case FDI_PARAM_ENUM: {
    if (type != CONFIG_TYPE_STRING) return WRONG_KIND();
    const char *str = config_setting_get_string(s);
    if (d->kind == FDI_PARAM_ENUM) {
      int k;
      for (k = 0; d->enum_values[k]; k++)
        if (strcmp(d->enum_values[k], str) == 0) break;
      if (!d->enum_values[k]) {
        char list[256] = "";
        for (int j = 0; d->enum_values[j]; j++) {
          strncat(list, j ? ", " : "", sizeof list - strlen(list) - 1);
          strncat(list, d->enum_values[j], sizeof list - strlen(list) - 1);
        }
        char hint[160];
        did_you_mean(hint, sizeof hint, str, k, string_at, d->enum_values);
        return fail(L, line, "block '%s' (%s): parameter '%s' = \"%s\" is not one of: %s%s",
                    b->name, b->type->name, d->name, str, list, hint);
      }
      v->integer = k;
    }
    char *copy = dup_str(str);
    if (!copy) return fail(L, line, "out of memory");
    v->string = copy;
    b->param_line[i] = line;
    return FDI_OK;
  }
  case FDI_PARAM_REAL_ARRAY: {
    int n = 1, scalar = get_number(s, &x) == 0;
    if (!scalar) {
      if (type != CONFIG_TYPE_ARRAY && type != CONFIG_TYPE_LIST) return WRONG_KIND();
      n = config_setting_length(s);
    }
    if (n < d->min_len || (d->max_len > 0 && n > d->max_len)) {
      char need[64];
      if (d->max_len <= 0)
        snprintf(need, sizeof need, "at least %d", d->min_len);
      else if (d->max_len == d->min_len)
        snprintf(need, sizeof need, "%d", d->min_len);
      else
        snprintf(need, sizeof need, "%d to %d", d->min_len, d->max_len);
      return fail(L, line, "block '%s' (%s): parameter '%s' has %d element%s; it needs %s", b->name,
                  b->type->name, d->name, n, n == 1 ? "" : "s", need);
    }
    double *a = malloc((size_t)(n > 0 ? n : 1) * sizeof *a);
    if (!a) return fail(L, line, "out of memory");
    v->array = a;
    v->len = n;
    b->param_line[i] = line;
    for (int k = 0; k < n; k++) {
      const config_setting_t *el = scalar ? s : config_setting_get_elem(s, (unsigned)k);
      if (get_number(el, &a[k]))
        return fail(L, line_of(L, el),
                    "block '%s' (%s): parameter '%s'[%d] must be a number, not %s", b->name,
                    b->type->name, d->name, k, kind_name(config_setting_type(el)));
      if (!in_range(d, a[k])) return range_error(L, line_of(L, el), b, d, a[k]);
    }
    return FDI_OK;
  }
  case FDI_PARAM_STRING_ARRAY: {
    int n = 1, single = type == CONFIG_TYPE_STRING;
    if (!single) {
      if (type != CONFIG_TYPE_ARRAY && type != CONFIG_TYPE_LIST) return WRONG_KIND();
      n = config_setting_length(s);
    }
    if (n < d->min_len || (d->max_len > 0 && n > d->max_len))
      return fail(L, line, "block '%s' (%s): parameter '%s' has %d element%s; it needs %s%d",
                  b->name, b->type->name, d->name, n, n == 1 ? "" : "s",
                  d->max_len > 0 ? "at most " : "at least ",
                  d->max_len > 0 ? d->max_len : d->min_len);
    /* One allocation: the pointers, then the strings they point to. */
    size_t bytes = (size_t)(n > 0 ? n : 1) * sizeof(char *);
    for (int k = 0; k < n; k++) {
      const config_setting_t *el = single ? s : config_setting_get_elem(s, (unsigned)k);
      if (config_setting_type(el) != CONFIG_TYPE_STRING)
        return fail(L, line_of(L, el),
                    "block '%s' (%s): parameter '%s'[%d] must be a string, not %s", b->name,
                    b->type->name, d->name, k, kind_name(config_setting_type(el)));
      bytes += strlen(config_setting_get_string(el)) + 1;
    }
    char **ptr = malloc(bytes);
    if (!ptr) return fail(L, line, "out of memory");
    char *text = (char *)(ptr + (n > 0 ? n : 1));
    for (int k = 0; k < n; k++) {
      const char *str =
          config_setting_get_string(single ? s : config_setting_get_elem(s, (unsigned)k));
      size_t m = strlen(str) + 1;
      memcpy(text, str, m);
      ptr[k] = text;
      text += m;
    }
    v->strings = (const char *const *)ptr;
    v->len = n;
    b->param_line[i] = line;
    return FDI_OK;
  }
  }
#undef WRONG_KIND
  return FDI_OK;
}

/* Frees a parameter's memory when the config gave it (defaults live in the descriptor). */
static void release_param(fdi_block *b, int i) {
  fdi_param_kind k = b->type->params[i].kind;
  if (!b->param_line[i]) return;
  if (k == FDI_PARAM_REAL_ARRAY) free((void *)b->params[i].array);
  if (k == FDI_PARAM_STRING_ARRAY) free((void *)b->params[i].strings);
  if (k == FDI_PARAM_STRING || k == FDI_PARAM_ENUM) free((void *)b->params[i].string);
  b->params[i] = (fdi_param_value){0};
  b->param_line[i] = 0;
}

static int find_param(const fdi_block_type *t, const char *name) {
  for (int i = 0; i < t->n_params; i++)
    if (strcmp(t->params[i].name, name) == 0) return i;
  return -1;
}

static void list_names(char *buf, size_t len, int n, const char *(*name_at)(const void *, int),
                       const void *ctx) {
  buf[0] = '\0';
  for (int i = 0; i < n; i++) {
    strncat(buf, i ? ", " : "", len - strlen(buf) - 1);
    strncat(buf, name_at(ctx, i), len - strlen(buf) - 1);
  }
  if (n == 0) strncat(buf, "(none)", len - strlen(buf) - 1);
}

static const char *param_name_at(const void *t, int i) {
  return ((const fdi_block_type *)t)->params[i].name;
}
static const char *input_name_at(const void *t, int i) {
  return ((const fdi_block_type *)t)->inputs[i].name;
}
static const char *output_name_at(const void *t, int i) {
  return ((const fdi_block_type *)t)->outputs[i].name;
}
static const char *type_name_at(const void *reg, int i) { return fdi_registry_at(reg, i)->name; }
static const char *string_at(const void *list, int i) { return ((const char *const *)list)[i]; }
static const char *block_name_at(const void *e, int i) {
  return ((const fdi_engine *)e)->blocks[i].name;
}

/* " (did you mean 'X'?)" when a known name is a slip away from word, else "". */
static const char *did_you_mean(char *buf, size_t len, const char *word, int n,
                                const char *(*name_at)(const void *, int), const void *ctx) {
  const char *near = fdi_nearest(word, n, name_at, ctx);
  if (near)
    snprintf(buf, len, " (did you mean '%s'?)", near);
  else
    buf[0] = '\0';
  return buf;
}

/* ---- Blocks --------------------------------------------------------------------------------- */

static int port_width(const fdi_block *b, const fdi_port_desc *p) {
  if (p->width_of) return p->width_of(b->params);
  if (p->width_param) {
    int i = find_param(b->type, p->width_param);
    if (i < 0) return -1;
    return b->type->params[i].kind >= FDI_PARAM_REAL_ARRAY ? b->params[i].len
                                                           : (int)b->params[i].integer;
  }
  return p->width > 0 ? p->width : 1;
}

static fdi_status load_block(loader *L, int index, const config_setting_t *g) {
  fdi_engine *e = L->e;
  fdi_block *b = &e->blocks[index];
  int line = line_of(L, g);
  b->line = line;
  if (!config_setting_is_group(g))
    return fail(L, line, "blocks: entry %d must be a group { name = ...; type = ...; }", index + 1);
  const char *name = NULL, *type = NULL;
  if (!config_setting_lookup_string(g, "name", &name))
    return fail(L, line, "blocks: entry %d has no name (name = \"...\";)", index + 1);
  if (!fdi_valid_name(name))
    return fail(L, line,
                "block name '%s' is not valid: use letters, digits and '_', starting with a letter",
                name);
  int first = fdi_engine_find_block(e, name); /* the blocks before this one, by the index */
  if (first >= 0 && first < index)
    return fail(L, line, "duplicate block name '%s' (first defined on line %d)", name,
                e->blocks[first].line);
  b->name = dup_str(name);
  if (!b->name) return fail(L, line, "out of memory");
  fdi_engine_index_add(e, index);
  if (!config_setting_lookup_string(g, "type", &type))
    return fail(L, line, "block '%s' has no type (type = \"...\";)", name);
  b->type = fdi_registry_find(e->reg, type);
  if (!b->type) {
    char hint[160];
    did_you_mean(hint, sizeof hint, type, fdi_registry_count(e->reg), type_name_at, e->reg);
    if (!hint[0] && strncmp(type, "plant.", 6) == 0)
      snprintf(hint, sizeof hint,
               " (the plants are in libfdi-sim: a host links it and loads with "
               "fdi_load_options.add_types = fdi_sim_add_types)");
    return fail(L, line,
                "block '%s': unknown type '%s'%s; `fdi blocks` lists the types, and a plugin may "
                "be missing from `plugins`",
                name, type, hint);
  }
  const fdi_block_type *t = b->type;
  b->params = calloc((size_t)t->n_params + 1, sizeof *b->params);
  b->param_line = calloc((size_t)t->n_params + 1, sizeof *b->param_line);
  if (!b->params || !b->param_line) return fail(L, line, "out of memory");
  for (int i = 0; i < t->n_params; i++) set_default(L, b, i);

  for (int k = 0; k < config_setting_length(g); k++) {
    const config_setting_t *s = config_setting_get_elem(g, (unsigned)k);
    const char *key = config_setting_name(s);
    if (strcmp(key, "name") == 0 || strcmp(key, "type") == 0) continue;
    int i = find_param(t, key);
    if (i < 0) {
      char list[512], hint[160];
      list_names(list, sizeof list, t->n_params, param_name_at, t);
      did_you_mean(hint, sizeof hint, key, t->n_params, param_name_at, t);
      return fail(L, line_of(L, s), "block '%s' (%s) has no parameter '%s'%s; its parameters: %s",
                  name, t->name, key, hint, list);
    }
    fdi_status st = set_param(L, b, i, s);
    if (st != FDI_OK) return st;
  }
  for (int k = 0; k < L->n_over; k++) {
    override *o = &L->over[k];
    if (strcmp(o->block, name) != 0) continue;
    o->used = 1;
    L->context = o->text;
    int i = find_param(t, o->param);
    if (i < 0) {
      char list[512], hint[160];
      list_names(list, sizeof list, t->n_params, param_name_at, t);
      did_you_mean(hint, sizeof hint, o->param, t->n_params, param_name_at, t);
      return fail(L, 0, "block '%s' (%s) has no parameter '%s'%s; its parameters: %s", name,
                  t->name, o->param, hint, list);
    }
    release_param(b, i);
    fdi_status st = set_param(L, b, i, o->value);
    if (st != FDI_OK) return st;
    b->param_line[i] = b->param_line[i] ? b->line : 0; /* messages from init point at the block */
    L->context = NULL;
  }
  for (int i = 0; i < t->n_params; i++) {
    const fdi_param_desc *d = &t->params[i];
    if (d->required && b->param_line[i] == 0)
      return fail(L, line, "block '%s' (%s): parameter '%s' is missing (%s%s%s)", name, t->name,
                  d->name, d->description ? d->description : "required",
                  d->unit && *d->unit ? ", " : "", d->unit ? d->unit : "");
  }

  /* Port widths and signal buffers. */
  b->in_width = calloc((size_t)t->n_inputs + 1, sizeof(int));
  b->out_width = calloc((size_t)t->n_outputs + 1, sizeof(int));
  b->in = calloc((size_t)t->n_inputs + 1, sizeof(fdi_signal *));
  b->out = calloc((size_t)t->n_outputs + 1, sizeof(fdi_signal *));
  b->in_connected = calloc((size_t)t->n_inputs + 1, 1);
  L->driven[index] = NULL;
  if (!b->in_width || !b->out_width || !b->in || !b->out || !b->in_connected)
    return fail(L, line, "out of memory");
  int total_in = 0;
  for (int dir = 0; dir < 2; dir++) {
    int n = dir ? t->n_outputs : t->n_inputs;
    for (int p = 0; p < n; p++) {
      const fdi_port_desc *pd = dir ? &t->outputs[p] : &t->inputs[p];
      int w = port_width(b, pd);
      if (w < 1 || w > 1000000)
        return fail(L, line, "block '%s' (%s): port '%s' would have width %d (from parameter '%s')",
                    name, t->name, pd->name, w, pd->width_param ? pd->width_param : "?");
      fdi_signal *buf = calloc((size_t)w, sizeof *buf);
      if (!buf) return fail(L, line, "out of memory");
      for (int k = 0; k < w; k++) buf[k].q = FDI_BAD;
      if (dir) {
        b->out_width[p] = w;
        b->out[p] = buf;
      } else {
        b->in_width[p] = w;
        b->in[p] = buf;
        total_in += w;
      }
    }
  }
  L->driven[index] = calloc((size_t)total_in + 1, sizeof(int));
  if (!L->driven[index]) return fail(L, line, "out of memory");

  /* State, zeroed; the extra memory waits for the task period (fdi_init_blocks). */
  b->state = calloc(1, t->state_size ? t->state_size : 1);
  if (!b->state) return fail(L, line, "out of memory");
  return FDI_OK;
}

/* ---- Connections ---------------------------------------------------------------------------- */

typedef struct {
  int block, port, input, first, count; /* port index among inputs or outputs; elements */
} port_range;

static int find_port(const fdi_port_desc *ports, int n, const char *name) {
  for (int i = 0; i < n; i++)
    if (strcmp(ports[i].name, name) == 0) return i;
  return -1;
}

/* Resolves "block.PORT[i]" for one end of a connection; want_input selects the side. */
static fdi_status resolve_end(loader *L, int line, const char *text, const char *end,
                              int want_input, port_range *r) {
  char bname[128], pname[128];
  int idx;
  const char *why;
  if (fdi_parse_ref(end, bname, sizeof bname, pname, sizeof pname, &idx, &why))
    return fail(L, line, "connection '%s': %s", text, why);
  r->block = fdi_engine_find_block(L->e, bname);
  if (r->block < 0) {
    char hint[160];
    did_you_mean(hint, sizeof hint, bname, L->e->n_blocks, block_name_at, L->e);
    return fail(L, line, "connection '%s': unknown block '%s'%s", text, bname, hint);
  }
  const fdi_block *b = &L->e->blocks[r->block];
  const fdi_block_type *t = b->type;
  int in = find_port(t->inputs, t->n_inputs, pname);
  int out = find_port(t->outputs, t->n_outputs, pname);
  int p = want_input ? in : out;
  if (p < 0) {
    char list[512];
    if (want_input ? out >= 0 : in >= 0)
      return fail(L, line,
                  "connection '%s': '%s' is an %s of block '%s'; connections go from an "
                  "output to an input",
                  text, pname, want_input ? "output" : "input", bname);
    char hint[160];
    list_names(list, sizeof list, want_input ? t->n_inputs : t->n_outputs,
               want_input ? input_name_at : output_name_at, t);
    did_you_mean(hint, sizeof hint, pname, want_input ? t->n_inputs : t->n_outputs,
                 want_input ? input_name_at : output_name_at, t);
    return fail(L, line, "connection '%s': block '%s' (%s) has no %s port '%s'%s; its %ss: %s",
                text, bname, t->name, want_input ? "input" : "output", pname, hint,
                want_input ? "input" : "output", list);
  }
  int w = want_input ? b->in_width[p] : b->out_width[p];
  r->port = p;
  r->input = want_input;
  if (idx >= 0) {
    if (idx >= w)
      return fail(L, line,
                  "connection '%s': index %d is out of range; %s.%s has %d element%s "
                  "(0 to %d)",
                  text, idx, bname, pname, w, w == 1 ? "" : "s", w - 1);
    r->first = idx;
    r->count = 1;
  } else {
    r->first = 0;
    r->count = w;
  }
  return FDI_OK;
}

static int input_offset(const fdi_block *b, int port) {
  int off = 0;
  for (int p = 0; p < port; p++) off += b->in_width[p];
  return off;
}

static fdi_status load_connections(loader *L, fdi_copy **copies, int **copy_block, int *n_copies) {
  fdi_engine *e = L->e;
  const config_setting_t *list = config_lookup(&L->cfg, "connections");
  *n_copies = 0;
  if (!list) return FDI_OK;
  if (!config_setting_is_aggregate(list) || config_setting_is_group(list))
    return fail(L, line_of(L, list), "connections must be a list of strings \"a.OUT -> b.IN\"");
  int n = config_setting_length(list), cap = 0;
  L->edge_src = calloc((size_t)n + 1, sizeof(int));
  L->edge_dst = calloc((size_t)n + 1, sizeof(int));
  L->edge_line = calloc((size_t)n + 1, sizeof(int));
  if (!L->edge_src || !L->edge_dst || !L->edge_line) return fail(L, 0, "out of memory");
  for (int k = 0; k < n; k++) {
    const config_setting_t *s = config_setting_get_elem(list, (unsigned)k);
    int line = line_of(L, s);
    if (config_setting_type(s) != CONFIG_TYPE_STRING)
      return fail(L, line, "connection %d must be a string \"a.OUT -> b.IN\", not %s", k + 1,
                  kind_name(config_setting_type(s)));
    const char *text = config_setting_get_string(s);
    const char *arrow = strstr(text, "->");
    if (!arrow) return fail(L, line, "connection '%s' has no '->' (write \"a.OUT -> b.IN\")", text);
    if (strstr(arrow + 2, "->"))
      /* libconfig joins adjacent strings: "a.OUT -> b.IN" "b.OUT -> c.IN" is one */
      return fail(L, line,
                  "connection '%s' has two '->': a comma missing between two connections? "
                  "(\"a.OUT -> b.IN\", \"b.OUT -> c.IN\")",
                  text);
    char left[256];
    size_t ln = (size_t)(arrow - text);
    if (ln >= sizeof left) return fail(L, line, "connection '%s' is too long", text);
    memcpy(left, text, ln);
    left[ln] = '\0';
    port_range src, dst;
    fdi_status st = resolve_end(L, line, text, left, 0, &src);
    if (st == FDI_OK) st = resolve_end(L, line, text, arrow + 2, 1, &dst);
    if (st != FDI_OK) return st;
    if (src.count != dst.count)
      return fail(L, line,
                  "connection '%s': width mismatch: %d element%s to %d (pick elements "
                  "with [i])",
                  text, src.count, src.count == 1 ? "" : "s", dst.count);
    fdi_block *sb = &e->blocks[src.block], *db = &e->blocks[dst.block];
    int *driven = L->driven[dst.block] + input_offset(db, dst.port);
    for (int i = 0; i < dst.count; i++) {
      int el = dst.first + i;
      if (driven[el])
        return fail(L, line, "connection '%s': input %s.%s[%d] is already driven (line %d)", text,
                    db->name, db->type->inputs[dst.port].name, el, driven[el]);
      driven[el] = line;
      if (*n_copies == cap) {
        cap = cap ? 2 * cap : 64;
        fdi_copy *c = realloc(*copies, (size_t)cap * sizeof *c);
        int *cb = realloc(*copy_block, (size_t)cap * sizeof *cb);
        if (c) *copies = c;
        if (cb) *copy_block = cb;
        if (!c || !cb) return fail(L, line, "out of memory");
      }
      (*copies)[*n_copies].src = &sb->out[src.port][src.first + i];
      (*copies)[*n_copies].dst = &db->in[dst.port][el];
      (*copy_block)[*n_copies] = dst.block;
      (*n_copies)++;
    }
    db->in_connected[dst.port] = 1;
    L->edge_src[L->n_edges] = src.block;
    L->edge_dst[L->n_edges] = dst.block;
    L->edge_line[L->n_edges] = line;
    L->n_edges++;
  }
  return FDI_OK;
}

/* Every required input fully wired; an optional one wired fully or not at all. */
static fdi_status check_inputs(loader *L) {
  for (int bi = 0; bi < L->e->n_blocks; bi++) {
    const fdi_block *b = &L->e->blocks[bi];
    const int *driven = L->driven[bi];
    for (int p = 0; p < b->type->n_inputs; p++) {
      const fdi_port_desc *pd = &b->type->inputs[p];
      int w = b->in_width[p], n = 0, missing = -1;
      for (int i = 0; i < w; i++) {
        if (driven[i])
          n++;
        else if (missing < 0)
          missing = i;
      }
      driven += w;
      if (n == 0 && !pd->optional)
        return fail(L, b->line, "block '%s' (%s): required input '%s' is not connected", b->name,
                    b->type->name, pd->name);
      if (n > 0 && n < w)
        return fail(L, b->line,
                    "block '%s' (%s): input %s[%d] is not connected (%d of %d elements "
                    "are); wire every element",
                    b->name, b->type->name, pd->name, missing, n, w);
    }
  }
  return FDI_OK;
}

/* Sorts the copies by destination block (stable), so each block copies one contiguous range. */
static fdi_status place_copies(loader *L, fdi_copy *copies, const int *copy_block, int n) {
  fdi_engine *e = L->e;
  e->copies = malloc((size_t)(n > 0 ? n : 1) * sizeof *e->copies);
  if (!e->copies) return fail(L, 0, "out of memory");
  /* a counting sort: each block's count, the ranges' starts, then the copies in their order */
  for (int bi = 0; bi < e->n_blocks; bi++) e->blocks[bi].copy_count = 0;
  for (int k = 0; k < n; k++) e->blocks[copy_block[k]].copy_count++;
  int pos = 0;
  for (int bi = 0; bi < e->n_blocks; bi++)
    e->blocks[bi].copy_first = pos, pos += e->blocks[bi].copy_count, e->blocks[bi].copy_count = 0;
  for (int k = 0; k < n; k++) {
    fdi_block *d = &e->blocks[copy_block[k]];
    e->copies[d->copy_first + d->copy_count++] = copies[k];
  }
  e->n_copies = n;
  return FDI_OK;
}

/* ---- Tasks ---------------------------------------------------------------------------------- */

static fdi_status load_tasks(loader *L) {
  fdi_engine *e = L->e;
  const config_setting_t *tasks = config_lookup(&L->cfg, "tasks");
  const config_setting_t *bt = config_lookup(&L->cfg, "base_tick");
  double base = 0.0;
  if (bt) {
    if (get_number(bt, &base) || !(base >= MIN_PERIOD && base <= MAX_PERIOD))
      return fail(L, line_of(L, bt), "base_tick must be a number of seconds from %g to %g",
                  MIN_PERIOD, MAX_PERIOD);
  }
  if (!tasks) {
    if (!bt)
      return fail(L, 0,
                  "no tasks: give `tasks = ( { name = ...; period = ...; blocks = [...]; } )` "
                  "or a base_tick to run every block at that period");
    e->n_tasks = 1;
    e->tasks = calloc(1, sizeof *e->tasks);
    if (!e->tasks || !(e->tasks[0].name = dup_str("main"))) return fail(L, 0, "out of memory");
    e->tasks[0].period = base;
    e->tasks[0].line = line_of(L, bt);
    for (int i = 0; i < e->n_blocks; i++) e->blocks[i].task = 0;
  } else {
    if (!config_setting_is_list(tasks) && !config_setting_is_array(tasks))
      return fail(L, line_of(L, tasks), "tasks must be a list ( { name = ...; period = ...; } )");
    e->n_tasks = config_setting_length(tasks);
    if (e->n_tasks == 0) return fail(L, line_of(L, tasks), "tasks is empty");
    e->tasks = calloc((size_t)e->n_tasks, sizeof *e->tasks);
    if (!e->tasks) return fail(L, 0, "out of memory");
    for (int i = 0; i < e->n_blocks; i++) e->blocks[i].task = -1;
    int *assigned_line = calloc((size_t)e->n_blocks + 1, sizeof(int));
    if (!assigned_line) return fail(L, 0, "out of memory");
    fdi_status st = FDI_OK;
    for (int k = 0; k < e->n_tasks && st == FDI_OK; k++) {
      const config_setting_t *g = config_setting_get_elem(tasks, (unsigned)k);
      fdi_task *t = &e->tasks[k];
      const char *name;
      t->line = line_of(L, g);
      if (!config_setting_is_group(g) || !config_setting_lookup_string(g, "name", &name)) {
        st = fail(L, t->line, "task %d must be a group with a name", k + 1);
        break;
      }
      for (int j = 0; j < k && st == FDI_OK; j++)
        if (strcmp(e->tasks[j].name, name) == 0)
          st = fail(L, t->line, "duplicate task name '%s' (first on line %d)", name,
                    e->tasks[j].line);
      if (st != FDI_OK) break;
      if (!(t->name = dup_str(name))) {
        st = fail(L, 0, "out of memory");
        break;
      }
      const config_setting_t *per = config_setting_get_member(g, "period");
      if (!per || get_number(per, &t->period) ||
          !(t->period >= MIN_PERIOD && t->period <= MAX_PERIOD)) {
        st = fail(L, per ? line_of(L, per) : t->line,
                  "task '%s': period must be a number of seconds from %g to %g", name, MIN_PERIOD,
                  MAX_PERIOD);
        break;
      }
      const config_setting_t *bl = config_setting_get_member(g, "blocks");
      if (!bl || !config_setting_is_aggregate(bl) || config_setting_is_group(bl)) {
        st = fail(L, bl ? line_of(L, bl) : t->line,
                  "task '%s': blocks must be an array of block "
                  "names",
                  name);
        break;
      }
      for (int j = 0; j < config_setting_length(bl) && st == FDI_OK; j++) {
        const config_setting_t *el = config_setting_get_elem(bl, (unsigned)j);
        const char *bn = config_setting_get_string(el);
        int bi = bn ? fdi_engine_find_block(e, bn) : -1;
        if (!bn)
          st = fail(L, line_of(L, el), "task '%s': blocks must be names (strings)", name);
        else if (bi < 0) {
          char hint[160];
          did_you_mean(hint, sizeof hint, bn, e->n_blocks, block_name_at, e);
          st = fail(L, line_of(L, el), "task '%s': unknown block '%s'%s", name, bn, hint);
        } else if (e->blocks[bi].task >= 0)
          st = fail(L, line_of(L, el), "task '%s': block '%s' is already in task '%s' (line %d)",
                    name, bn, e->tasks[e->blocks[bi].task].name, assigned_line[bi]);
        else {
          e->blocks[bi].task = k;
          assigned_line[bi] = line_of(L, el);
        }
      }
    }
    free(assigned_line);
    if (st != FDI_OK) return st;
    for (int i = 0; i < e->n_blocks; i++)
      if (e->blocks[i].task < 0)
        return fail(L, e->blocks[i].line, "block '%s' is in no task: add it to a task's blocks",
                    e->blocks[i].name);
    if (!bt) {
      base = e->tasks[0].period;
      for (int k = 1; k < e->n_tasks; k++)
        if (e->tasks[k].period < base) base = e->tasks[k].period;
    }
  }
  e->base_tick = base;
  /* stats_every: every how many scans a task's execution time is measured (1: every one) */
  int every = 16;
  const config_setting_t *se = config_lookup(&L->cfg, "stats_every");
  if (se && (config_setting_type(se) != CONFIG_TYPE_INT || config_setting_get_int(se) < 1 ||
             config_setting_get_int(se) > 1000000))
    return fail(L, line_of(L, se), "stats_every must be an integer from 1 to 1000000 (scans)");
  if (se) every = config_setting_get_int(se);
  for (int k = 0; k < e->n_tasks; k++) e->tasks[k].every = every;
  for (int k = 0; k < e->n_tasks; k++) {
    fdi_task *t = &e->tasks[k];
    double ratio = t->period / base;
    double r = floor(ratio + 0.5);
    if (r < 1.0 || fabs(ratio - r) > 1e-9 * r)
      return fail(L, t->line,
                  "task '%s': period %g s is not an integer multiple of the base tick "
                  "%g s",
                  t->name, t->period, base);
    t->ticks = (uint64_t)r;
  }
  return FDI_OK;
}

/* ---- Top level ------------------------------------------------------------------------------ */

static const char *const top_keys[] = {"seed",        "base_tick",   "plugins", "blocks",
                                       "connections", "tasks",       "sim",     "description",
                                       "lcm",         "stats_every", "labels",  0};

static fdi_status check_top_keys(loader *L) {
  const config_setting_t *root = config_root_setting(&L->cfg);
  for (int k = 0; k < config_setting_length(root); k++) {
    const config_setting_t *s = config_setting_get_elem(root, (unsigned)k);
    int j;
    for (j = 0; top_keys[j]; j++)
      if (strcmp(top_keys[j], config_setting_name(s)) == 0) break;
    if (!top_keys[j])
      return fail(L, line_of(L, s),
                  "unknown setting '%s'; a config has: seed, base_tick, plugins, "
                  "blocks, connections, tasks, sim, labels, lcm, description, stats_every",
                  config_setting_name(s));
  }
  return FDI_OK;
}

static fdi_status load_plugins(loader *L) {
  const config_setting_t *pl = config_lookup(&L->cfg, "plugins");
  if (!pl) return FDI_OK;
  if (config_setting_type(pl) == CONFIG_TYPE_STRING || config_setting_is_group(pl) ||
      !config_setting_is_aggregate(pl))
    return fail(L, line_of(L, pl), "plugins must be an array of paths [\"x.so\"]");
  for (int k = 0; k < config_setting_length(pl); k++) {
    const config_setting_t *s = config_setting_get_elem(pl, (unsigned)k);
    const char *path = config_setting_get_string(s);
    if (!path) return fail(L, line_of(L, s), "plugins: entry %d must be a path string", k + 1);
    char full[8192], msg[FDI_ERR_LEN];
    if (path[0] != '/' && L->dir[0])
      snprintf(full, sizeof full, "%s/%s", L->dir, path);
    else
      snprintf(full, sizeof full, "%s", path);
    if (fdi_registry_load_plugin(L->e->reg, full, msg, sizeof msg) != FDI_OK)
      return fail(L, line_of(L, s), "%s", msg);
  }
  return FDI_OK;
}

static fdi_status load_sim(loader *L) {
  fdi_engine *e = L->e;
  const config_setting_t *sim = config_lookup(&L->cfg, "sim");
  if (!sim) return FDI_OK;
  if (!config_setting_is_group(sim))
    return fail(L, line_of(L, sim), "sim must be a group { ticks = ...; record = [...]; }");
  for (int k = 0; k < config_setting_length(sim); k++) {
    const config_setting_t *s = config_setting_get_elem(sim, (unsigned)k);
    const char *key = config_setting_name(s);
    double x;
    if (strcmp(key, "ticks") == 0) {
      if (get_number(s, &x) || !(x >= 0 && x <= MAX_TICKS) || x != floor(x))
        return fail(L, line_of(L, s), "sim.ticks must be an integer from 0 to 2^53");
      e->sim_ticks = (uint64_t)x;
    } else if (strcmp(key, "duration") == 0) {
      if (get_number(s, &x) || !(x >= 0) || !(x / e->base_tick < MAX_TICKS))
        return fail(L, line_of(L, s),
                    "sim.duration must be a non-negative number of seconds, at most 2^53 base "
                    "ticks (%g s)",
                    MAX_TICKS * e->base_tick);
      e->sim_ticks = (uint64_t)floor(x / e->base_tick + 0.5) + 1;
    } else if (strcmp(key, "record") == 0) {
      if (!config_setting_is_aggregate(s) || config_setting_is_group(s))
        return fail(L, line_of(L, s), "sim.record must be an array of signal names [\"b.OUT\"]");
      int n = config_setting_length(s);
      e->record = calloc((size_t)n + 1, sizeof(char *));
      if (!e->record) return fail(L, 0, "out of memory");
      for (int j = 0; j < n; j++) {
        const config_setting_t *el = config_setting_get_elem(s, (unsigned)j);
        const char *name = config_setting_get_string(el);
        fdi_ref ref;
        if (!name) return fail(L, line_of(L, el), "sim.record: entry %d must be a string", j + 1);
        if (fdi_engine_find(e, name, &ref) != FDI_OK)
          return fail(L, line_of(L, el), "sim.record: %s", e->error);
        if (!(e->record[j] = dup_str(name))) return fail(L, 0, "out of memory");
        e->n_record = j + 1;
      }
    } else {
      return fail(L, line_of(L, s), "unknown setting sim.%s (sim has ticks, duration, record)",
                  key);
    }
  }
  return FDI_OK;
}

/* The port descriptor a reference points into. */
static const fdi_port_desc *port_of(const fdi_engine *e, fdi_ref r) {
  const fdi_block_type *t = e->blocks[r.block].type;
  return r.port >= 0 ? &t->outputs[r.port] : &t->inputs[-r.port - 1];
}

static fdi_status add_label(loader *L, int line, fdi_ref ref, const char *label, const char *unit) {
  fdi_engine *e = L->e;
  char text[256];
  if (unit && *unit)
    snprintf(text, sizeof text, "%s [%s]", label, unit);
  else
    snprintf(text, sizeof text, "%s", label);
  if (strpbrk(text, ",\"\n"))
    return fail(L, line, "labels: '%s' has a comma, a quote or a line break: it heads a CSV column",
                text);
  for (int i = 0; i < e->n_labels; i++) {
    const struct fdi_label *o = &e->labels[i];
    if (o->ref.block == ref.block && o->ref.port == ref.port && o->ref.element == ref.element)
      return fail(L, line, "labels: %s.%s[%d] is labelled twice ('%s' and '%s')",
                  e->blocks[ref.block].name, port_of(e, ref)->name, ref.element, o->text, text);
    if (strcmp(o->text, text) == 0)
      return fail(L, line,
                  "labels: '%s' names two signals: a CSV column or message element "
                  "must say which one it is",
                  text);
  }
  struct fdi_label *l = &e->labels[e->n_labels];
  if (!(l->text = dup_str(text))) return fail(L, 0, "out of memory");
  l->ref = ref;
  e->n_labels++;
  return FDI_OK;
}

/* labels = ( { signal = "tank.H"; label = ["h1", "h2", "h3"]; unit = "mm"; }, ... ): the names
 * a CSV header, a plot legend and an LCM message use instead of block.PORT[i]. The unit defaults
 * to the port's. */
static fdi_status load_labels(loader *L) {
  fdi_engine *e = L->e;
  const config_setting_t *ls = config_lookup(&L->cfg, "labels");
  if (!ls) return FDI_OK;
  if (!config_setting_is_list(ls) && !config_setting_is_array(ls))
    return fail(
        L, line_of(L, ls),
        "labels must be a list ( { signal = \"b.PORT\"; label = \"...\"; unit = \"...\"; } )");
  int cap = 0;
  for (int k = 0; k < config_setting_length(ls); k++) {
    const config_setting_t *g = config_setting_get_elem(ls, (unsigned)k);
    const char *sig = NULL;
    if (!config_setting_is_group(g) || !config_setting_lookup_string(g, "signal", &sig))
      return fail(L, line_of(L, g), "labels: entry %d needs signal = \"block.PORT\" (a group)",
                  k + 1);
    fdi_ref r;
    if (fdi_engine_find(e, sig, &r) != FDI_OK)
      return fail(L, line_of(L, g), "labels: %s", e->error);
    cap += fdi_engine_port_width(e, r);
  }
  e->labels = calloc((size_t)(cap > 0 ? cap : 1), sizeof *e->labels);
  if (!e->labels) return fail(L, 0, "out of memory");
  for (int k = 0; k < config_setting_length(ls); k++) {
    const config_setting_t *g = config_setting_get_elem(ls, (unsigned)k);
    int line = line_of(L, g);
    const char *sig = NULL, *unit = NULL;
    config_setting_lookup_string(g, "signal", &sig);
    for (int m = 0; m < config_setting_length(g); m++) {
      const char *key = config_setting_name(config_setting_get_elem(g, (unsigned)m));
      if (strcmp(key, "signal") && strcmp(key, "label") && strcmp(key, "unit"))
        return fail(L, line, "labels: unknown setting '%s' (an entry has signal, label, unit)",
                    key);
    }
    fdi_ref r;
    fdi_engine_find(e, sig, &r);
    const config_setting_t *lab = config_setting_get_member(g, "label");
    if (!lab) return fail(L, line, "labels: %s has no label", sig);
    if (config_setting_lookup_string(g, "unit", &unit) == CONFIG_FALSE) unit = port_of(e, r)->unit;
    int whole = !strchr(sig, '['), width = whole ? fdi_engine_port_width(e, r) : 1;
    fdi_status st;
    if (config_setting_type(lab) == CONFIG_TYPE_STRING) {
      const char *text = config_setting_get_string(lab);
      for (int i = 0; i < width; i++) {
        char one[200];
        if (width > 1)
          snprintf(one, sizeof one, "%s[%d]", text, i);
        else
          snprintf(one, sizeof one, "%s", text);
        fdi_ref ri = r;
        ri.element = r.element + i;
        if ((st = add_label(L, line_of(L, lab), ri, one, unit)) != FDI_OK) return st;
      }
    } else if (config_setting_is_aggregate(lab) && config_setting_length(lab) == width) {
      for (int i = 0; i < width; i++) {
        const char *text = config_setting_get_string(config_setting_get_elem(lab, (unsigned)i));
        if (!text) return fail(L, line_of(L, lab), "labels: the labels of %s are strings", sig);
        fdi_ref ri = r;
        ri.element = r.element + i;
        if ((st = add_label(L, line_of(L, lab), ri, text, unit)) != FDI_OK) return st;
      }
    } else {
      return fail(L, line_of(L, lab),
                  "labels: %s has %d element%s: give one label, or a list of %d", sig, width,
                  width == 1 ? "" : "s", width);
    }
  }
  return FDI_OK;
}

static uint64_t name_hash(const char *s) {
  uint64_t h = 1469598103934665603ull; /* FNV-1a */
  for (; *s; s++) h = (h ^ (unsigned char)*s) * 1099511628211ull;
  return h;
}

/* Per-instance seeds depend on the run seed and the instance name only, so adding a block
 * does not change the noise of the others. */
void fdi_seed_blocks(fdi_engine *e) {
  for (int i = 0; i < e->n_blocks; i++) {
    uint64_t s = e->seed ^ name_hash(e->blocks[i].name);
    e->blocks[i].io.fault = &e->blocks[i].fault;
    e->blocks[i].seed = fdi_splitmix64(&s);
  }
}

static fdi_status parse_overrides(loader *L, const fdi_load_options *opt) {
  if (!opt || opt->n_overrides <= 0) return FDI_OK;
  L->over = calloc((size_t)opt->n_overrides, sizeof *L->over);
  if (!L->over) return fail(L, 0, "out of memory");
  for (int k = 0; k < opt->n_overrides; k++) {
    override *o = &L->over[k];
    const char *text = opt->overrides[k], *eq = strchr(text, '='), *dot = strchr(text, '.');
    config_init(&o->cfg);
    L->n_over = k + 1;
    o->text = text;
    size_t nb = dot ? (size_t)(dot - text) : 0, np = dot && eq ? (size_t)(eq - dot - 1) : 0;
    if (!eq || !dot || dot > eq || nb == 0 || np == 0 || nb >= sizeof o->block ||
        np >= sizeof o->param)
      return fdi_fmt(L->err, L->len, "--set %s: write block.param=value", text), FDI_ERR_CONFIG;
    memcpy(o->block, text, nb);
    memcpy(o->param, dot + 1, np);
    char buf[1024];
    snprintf(buf, sizeof buf, "v = %s;", eq + 1);
    if (config_read_string(&o->cfg, buf) != CONFIG_TRUE)
      return fdi_fmt(L->err, L->len, "--set %s: cannot read the value '%s': %s", text, eq + 1,
                     config_error_text(&o->cfg)),
             FDI_ERR_CONFIG;
    o->value = config_lookup(&o->cfg, "v");
    L->context = o->text;
    fdi_status st = check_integer_literals(L, eq + 1);
    if (st == FDI_OK) st = check_finite(L, o->value);
    L->context = NULL;
    if (st != FDI_OK) return st;
  }
  return FDI_OK;
}

static fdi_status build(loader *L, const fdi_load_options *opt) {
  fdi_engine *e = L->e;
  fdi_status st = check_integer_literals(L, L->text);
  if (st == FDI_OK) st = check_finite(L, config_root_setting(&L->cfg));
  if (st == FDI_OK) st = check_top_keys(L);
  if (st == FDI_OK) st = parse_overrides(L, opt);
  if (st != FDI_OK) return st;

  e->seed = 1;
  const config_setting_t *seed = config_lookup(&L->cfg, "seed");
  if (seed) {
    double x;
    if (get_number(seed, &x) || !(x >= 0 && x < 0x1p64) || x != floor(x))
      return fail(L, line_of(L, seed), "seed must be a non-negative integer below 2^64");
    e->seed = config_setting_type(seed) == CONFIG_TYPE_INT64
                  ? (uint64_t)config_setting_get_int64(seed)
                  : (uint64_t)x;
  }
  if (opt && opt->use_seed) e->seed = opt->seed;

  if ((st = load_plugins(L)) != FDI_OK) return st;

  const config_setting_t *blocks = config_lookup(&L->cfg, "blocks");
  if (!blocks)
    return fail(L, 0, "no blocks: a config needs `blocks = ( { name = ...; type = ...; } )`");
  if (!config_setting_is_list(blocks) &&
      !(config_setting_is_array(blocks) && !config_setting_length(blocks)))
    return fail(L, line_of(L, blocks), "blocks must be a list ( { ... }, { ... } )");
  e->n_blocks = config_setting_length(blocks);
  e->blocks = calloc((size_t)e->n_blocks + 1, sizeof *e->blocks);
  if (e->blocks && !fdi_engine_index_blocks(e, e->n_blocks)) free(e->blocks), e->blocks = NULL;
  L->driven = calloc((size_t)e->n_blocks + 1, sizeof *L->driven);
  if (!e->blocks || !L->driven) {
    if (!e->blocks) e->n_blocks = 0; /* nothing to free */
    return fail(L, 0, "out of memory");
  }
  for (int i = 0; i < e->n_blocks; i++) {
    st = load_block(L, i, config_setting_get_elem(blocks, (unsigned)i));
    if (st != FDI_OK) {
      e->n_blocks = i + 1; /* free what was built */
      return st;
    }
  }

  for (int k = 0; k < L->n_over; k++)
    if (!L->over[k].used) {
      char hint[160];
      did_you_mean(hint, sizeof hint, L->over[k].block, e->n_blocks, block_name_at, e);
      return fdi_fmt(L->err, L->len, "%s: --set %s: unknown block '%s'%s", L->file, L->over[k].text,
                     L->over[k].block, hint),
             FDI_ERR_CONFIG;
    }

  fdi_copy *copies = NULL;
  int *copy_block = NULL, n_copies = 0;
  st = load_connections(L, &copies, &copy_block, &n_copies);
  if (st == FDI_OK) st = check_inputs(L);
  if (st == FDI_OK) st = place_copies(L, copies, copy_block, n_copies);
  free(copies);
  free(copy_block);
  if (st != FDI_OK) return st;

  if ((st = load_tasks(L)) != FDI_OK) return st;
  for (int k = 0; k < e->n_tasks; k++) {
    char msg[FDI_ERR_LEN];
    int line = 0;
    if (fdi_order_task(e, k, L->edge_src, L->edge_dst, L->edge_line, L->n_edges, msg, sizeof msg,
                       &line))
      return fail(L, line, "%s", msg);
  }
  if ((st = load_sim(L)) != FDI_OK) return st;
  if ((st = load_labels(L)) != FDI_OK) return st;

  fdi_seed_blocks(e);
  char msg[FDI_ERR_LEN];
  int line = 0, bad_block = -1, bad_param = -1;
  if (fdi_init_blocks(e, msg, sizeof msg, &line, &bad_block, &bad_param) != FDI_OK) {
    /* A parameter given by --set is named by it, not by the block's line. */
    const fdi_block *b = &e->blocks[bad_block];
    for (int k = 0; k < L->n_over && bad_param >= 0; k++)
      if (strcmp(L->over[k].block, b->name) == 0 &&
          find_param(b->type, L->over[k].param) == bad_param)
        L->context = L->over[k].text;
    st = fail(L, line, "%s", msg);
    L->context = NULL;
    return st;
  }
  return FDI_OK;
}

static fdi_engine *load(loader *L, const fdi_load_options *opt, const char *text) {
  fdi_engine *e = calloc(1, sizeof *e);
  if (!e) {
    fail(L, 0, "out of memory");
    return NULL;
  }
  L->e = e;
  if (opt && opt->registry) {
    e->reg = opt->registry;
  } else {
    e->reg = fdi_registry_new();
    e->own_reg = 1;
    if (!e->reg) {
      fail(L, 0, "out of memory");
      free(e);
      return NULL;
    }
    if (opt && opt->add_types && opt->add_types(e->reg) != FDI_OK) {
      fail(L, 0, "the types of a library could not be added (out of memory, or a duplicate name)");
      fdi_registry_free(e->reg);
      free(e);
      return NULL;
    }
  }
  config_init(&L->cfg);
  config_set_include_dir(&L->cfg, L->dir[0] ? L->dir : ".");
  L->text = text;
  int ok = config_read_string(&L->cfg, text);
  fdi_status st;
  if (ok != CONFIG_TRUE) {
    const char *ef = config_error_file(&L->cfg);
    if (ef && strcmp(ef, L->file) != 0)
      fdi_fmt(L->err, L->len, "%s:%d: syntax error: %s (included from %s)", ef,
              config_error_line(&L->cfg), config_error_text(&L->cfg), L->file);
    else
      fail(L, config_error_line(&L->cfg), "syntax error: %s", config_error_text(&L->cfg));
    st = FDI_ERR_CONFIG;
  } else {
    st = build(L, opt);
  }
  config_destroy(&L->cfg);
  for (int k = 0; k < L->n_over; k++) config_destroy(&L->over[k].cfg);
  free(L->over);
  if (L->driven)
    for (int i = 0; i < e->n_blocks; i++) free(L->driven[i]);
  free(L->driven);
  free(L->edge_src);
  free(L->edge_dst);
  free(L->edge_line);
  free(L->line_start);
  if (st != FDI_OK) {
    fdi_engine_free(e);
    return NULL;
  }
  return e;
}

fdi_engine *fdi_engine_load(const char *path, const fdi_load_options *opt, char *err, size_t len) {
  loader L = {.file = path, .err = err, .len = len};
  if (!path) {
    fdi_fmt(err, len, "fdi_engine_load: no path");
    return NULL;
  }
  const char *slash = strrchr(path, '/');
  if (slash) {
    size_t n = (size_t)(slash - path);
    if (n >= sizeof L.dir) n = sizeof L.dir - 1;
    memcpy(L.dir, path, n);
    L.dir[n] = '\0';
    if (n == 0) strcpy(L.dir, "/");
  }
  FILE *fp = fopen(path, "rb");
  if (!fp) {
    fdi_fmt(err, len, "%s: cannot open: %s", path, strerror(errno));
    return NULL;
  }
  /* Read it whole: the text is kept for line numbers (see line_of). */
  size_t cap = 1 << 16, n = 0, got;
  char *text = malloc(cap);
  while (text && (got = fread(text + n, 1, cap - n - 1, fp)) > 0) {
    n += got;
    if (n + 1 == cap) {
      char *bigger = realloc(text, cap *= 2);
      if (!bigger) free(text);
      text = bigger;
    }
  }
  int read_error = ferror(fp);
  fclose(fp);
  if (!text || read_error) {
    fdi_fmt(err, len, "%s: cannot read: %s", path, text ? strerror(errno) : "out of memory");
    free(text);
    return NULL;
  }
  text[n] = '\0';
  fdi_engine *e = load(&L, opt, text);
  free(text);
  return e;
}

fdi_engine *fdi_engine_load_string(const char *text, const char *name, const fdi_load_options *opt,
                                   char *err, size_t len) {
  loader L = {.file = name ? name : "<string>", .err = err, .len = len};
  if (!text) {
    fdi_fmt(err, len, "fdi_engine_load_string: no text");
    return NULL;
  }
  return load(&L, opt, text);
}

/* ---- Writes while running -------------------------------------------------------------------- */

/* A value in config syntax (what fdi_engine_get_param and a write's old value say). */
static void format_value(const fdi_param_desc *d, const fdi_param_value *v, char *buf, size_t len) {
  char num[32];
  size_t n = 0;
  buf[0] = '\0';
  switch (d->kind) {
  case FDI_PARAM_REAL: snprintf(buf, len, "%s", fdi_shortest(num, v->real)); return;
  case FDI_PARAM_INT: snprintf(buf, len, "%ld", v->integer); return;
  case FDI_PARAM_BOOL: snprintf(buf, len, "%s", v->integer ? "true" : "false"); return;
  case FDI_PARAM_STRING:
  case FDI_PARAM_ENUM: snprintf(buf, len, "\"%s\"", v->string ? v->string : ""); return;
  case FDI_PARAM_REAL_ARRAY:
  case FDI_PARAM_STRING_ARRAY:
    n += (size_t)snprintf(buf + n, len - n, "[");
    for (int k = 0; k < v->len && n < len; k++) {
      if (d->kind == FDI_PARAM_REAL_ARRAY)
        n += (size_t)snprintf(buf + n, len - n, "%s%s", k ? ", " : "",
                              fdi_shortest(num, v->array[k]));
      else
        n += (size_t)snprintf(buf + n, len - n, "%s\"%s\"", k ? ", " : "", v->strings[k]);
    }
    if (n < len) snprintf(buf + n, len - n, "]");
    return;
  }
}

/* "block.param" (up to '=' or the end) into its block and parameter index; err says why not. */
static fdi_status find_target(const fdi_engine *e, const char *text, size_t n, fdi_block **b,
                              int *param, char *err, size_t len) {
  const char *dot = memchr(text, '.', n);
  char block[128], name[128], hint[160];
  size_t nb = dot ? (size_t)(dot - text) : 0, np = dot ? n - nb - 1 : 0;
  while (nb > 0 && text[nb - 1] == ' ') nb--;
  while (np > 0 && dot[np] == ' ') np--;
  const char *pn = dot ? dot + 1 : "";
  while (np > 0 && *pn == ' ') pn++, np--;
  if (!dot || nb == 0 || np == 0 || nb >= sizeof block || np >= sizeof name) {
    fdi_fmt(err, len, "'%.*s': write block.param", (int)n, text);
    return FDI_ERR_ARG;
  }
  memcpy(block, text, nb), block[nb] = '\0';
  memcpy(name, pn, np), name[np] = '\0';
  int bi = fdi_engine_find_block(e, block);
  if (bi < 0) {
    fdi_fmt(err, len, "no block '%s'%s", block,
            did_you_mean(hint, sizeof hint, block, e->n_blocks, block_name_at, e));
    return FDI_ERR_NOT_FOUND;
  }
  *b = &e->blocks[bi];
  *param = find_param((*b)->type, name);
  if (*param < 0) {
    char names[1024];
    list_names(names, sizeof names, (*b)->type->n_params, param_name_at, (*b)->type);
    fdi_fmt(err, len, "block '%s' (%s) has no parameter '%s'%s; its parameters: %s", block,
            (*b)->type->name, name,
            did_you_mean(hint, sizeof hint, name, (*b)->type->n_params, param_name_at, (*b)->type),
            names);
    return FDI_ERR_NOT_FOUND;
  }
  return FDI_OK;
}

fdi_status fdi_engine_get_param(const fdi_engine *e, const char *name, char *buf, size_t len) {
  fdi_block *b;
  int i;
  char err[FDI_ERR_LEN];
  fdi_status st = find_target(e, name, strlen(name), &b, &i, err, sizeof err);
  if (st != FDI_OK) {
    snprintf(buf, len, "%s", err);
    return st;
  }
  format_value(&b->type->params[i], &b->params[i], buf, len);
  return FDI_OK;
}

int fdi_engine_write_count(const fdi_engine *e) { return e->n_writes; }
const char *fdi_engine_write_at(const fdi_engine *e, int i) {
  return i >= 0 && i < e->n_writes ? e->writes[i] : NULL;
}

/* The memory set_param gave a parameter (an array, a string), or NULL. */
static void *owned(const fdi_param_desc *d, const fdi_param_value *v) {
  if (d->kind == FDI_PARAM_REAL_ARRAY) return (void *)v->array;
  if (d->kind == FDI_PARAM_STRING_ARRAY) return (void *)v->strings;
  if (d->kind == FDI_PARAM_STRING || d->kind == FDI_PARAM_ENUM) return (void *)v->string;
  return NULL;
}

/* force: a snapshot's write made again at restore: the saved run took it, and the state comes
 * from the snapshot, so a refusal that depends on the block's state (a manual output outside
 * MAN) does not stop it. */
static fdi_status write_param(fdi_engine *e, const char *a, int role, char *old, size_t old_len,
                              char *err, size_t len, int force) {
  const char *eq = strchr(a, '=');
  fdi_block *b;
  int i;
  fdi_status st = find_target(e, a, eq ? (size_t)(eq - a) : strlen(a), &b, &i, err, len);
  if (st != FDI_OK) return st;
  if (!eq) {
    fdi_fmt(err, len, "'%s': write block.param=value", a);
    return FDI_ERR_ARG;
  }
  const fdi_block_type *t = b->type;
  const fdi_param_desc *d = &t->params[i];
  if (!d->tunable || !t->retune) {
    fdi_fmt(err, len,
            "block '%s' (%s): parameter '%s' is not tunable while the diagram runs (the block "
            "takes it at load only): change it in the config",
            b->name, t->name, d->name);
    return FDI_ERR_PARAM;
  }
  if (role && role < d->tunable) {
    fdi_fmt(err, len,
            "block '%s' (%s): parameter '%s' is an engineer's to write (tuning, limits); an "
            "operator writes setpoints, modes and manual outputs",
            b->name, t->name, d->name);
    return FDI_ERR_PARAM;
  }
  if (e->faulted) {
    fdi_fmt(err, len, "the run stopped on a block fault: %s", e->error);
    return FDI_ERR_RUNTIME;
  }
  /* the value as the loader reads it, into a scratch copy of the parameters */
  config_t cfg;
  config_init(&cfg);
  char buf[4096];
  snprintf(buf, sizeof buf, "v = %s;", eq + 1);
  loader L = {.file = a, .err = err, .len = len, .e = e, .text = eq + 1, .writing = 1};
  int n = t->n_params;
  fdi_param_value *np = malloc((size_t)(n ? n : 1) * sizeof *np);
  int *nl = malloc((size_t)(n ? n : 1) * sizeof *nl);
  if (!np || !nl) {
    free(np), free(nl), config_destroy(&cfg);
    fdi_fmt(err, len, "out of memory");
    return FDI_ERR_NOMEM;
  }
  memcpy(np, b->params, (size_t)n * sizeof *np);
  memcpy(nl, b->param_line, (size_t)n * sizeof *nl);
  nl[i] = 0;
  fdi_block tmp = *b;
  tmp.params = np, tmp.param_line = nl;
  if (config_read_string(&cfg, buf) != CONFIG_TRUE) {
    fdi_fmt(err, len, "block '%s' (%s): parameter '%s': cannot read the value '%s': %s", b->name,
            t->name, d->name, eq + 1, config_error_text(&cfg));
    st = FDI_ERR_PARAM;
  } else {
    const config_setting_t *v = config_lookup(&cfg, "v");
    st = check_finite(&L, v);
    if (st == FDI_OK) st = set_param(&L, &tmp, i, v);
  }
  free(L.line_start), L.line_start = NULL; /* the line index, if a message wanted one */
  if (st == FDI_OK) {
    /* the block takes it: a context like init's, with scratch outputs and memory */
    fdi_signal **outs = calloc((size_t)t->n_outputs + 1, sizeof *outs);
    void *scratch = b->extra_size ? calloc(1, b->extra_size) : NULL;
    int ok = outs && (!b->extra_size || scratch);
    for (int p = 0; ok && p < t->n_outputs; p++)
      ok = (outs[p] = calloc((size_t)b->out_width[p] + 1, sizeof(fdi_signal))) != NULL;
    char msg[FDI_ERR_LEN] = "";
    fdi_init_ctx ctx = {.instance = b->name,
                        .params = np,
                        .in_width = b->in_width,
                        .out_width = b->out_width,
                        .dt = b->io.dt,
                        .seed = b->seed,
                        .extra = scratch,
                        .out = outs,
                        .bad_param = -1,
                        .msg = msg,
                        .msg_len = sizeof msg};
    if (!ok) {
      fdi_fmt(err, len, "out of memory");
      st = FDI_ERR_NOMEM;
    } else if (t->retune(b->state, &ctx, i) != FDI_OK && !force) {
      fdi_fmt(err, len, "block '%s' (%s): parameter '%s': %s", b->name, t->name, d->name,
              msg[0] ? msg : "refused");
      st = FDI_ERR_PARAM;
    }
    for (int p = 0; outs && p < t->n_outputs; p++) free(outs[p]);
    free(outs), free(scratch);
  }
  if (st == FDI_OK) {
    if (old) format_value(d, &b->params[i], old, old_len);
    void *prev = b->param_line[i] ? owned(d, &b->params[i]) : NULL;
    void **r = prev ? realloc(e->retired, (size_t)(e->n_retired + 1) * sizeof *r) : e->retired;
    char **w = realloc(e->writes, (size_t)(e->n_writes + 1) * sizeof *w);
    char *text = malloc(strlen(a) + 1);
    if (w) e->writes = w;
    if (r) e->retired = r;
    if (!w || !text || (prev && !r)) {
      free(text);
      st = FDI_ERR_NOMEM; /* not taken: the block has it, though; say so */
      fdi_fmt(err, len, "out of memory recording the write");
    } else {
      if (prev) e->retired[e->n_retired++] = prev; /* the block may have pointed into it */
      strcpy(text, a);
      e->writes[e->n_writes++] = text;
      b->params[i] = np[i];
      b->param_line[i] = nl[i] ? nl[i] : 1;
    }
  }
  if (st != FDI_OK && nl[i]) free(owned(d, &np[i]));
  free(np), free(nl);
  config_destroy(&cfg);
  return st;
}

fdi_status fdi_engine_set_param(fdi_engine *e, const char *assignment, int role, char *old,
                                size_t old_len, char *err, size_t len) {
  return write_param(e, assignment, role, old, old_len, err, len, 0);
}

fdi_status fdi_restore_param(fdi_engine *e, const char *assignment, char *err, size_t len) {
  return write_param(e, assignment, 0, NULL, 0, err, len, 1);
}
