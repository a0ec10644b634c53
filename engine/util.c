/* util.c - small helpers: messages, names, signal references, status strings. */
#include <ctype.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

void fdi_fmt(char *err, size_t len, const char *fmt, ...) {
  if (!err || len == 0) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(err, len, fmt, ap);
  va_end(ap);
}

int fdi_valid_name(const char *s) {
  if (!s || !(isalpha((unsigned char)*s) || *s == '_')) return 0;
  for (s++; *s; s++)
    if (!(isalnum((unsigned char)*s) || *s == '_')) return 0;
  return 1;
}

static const char *skip_space(const char *s) {
  while (isspace((unsigned char)*s)) s++;
  return s;
}

/* Copies an identifier [A-Za-z0-9_]+ from *s into out; advances *s. */
static int take_ident(const char **s, char *out, size_t len) {
  size_t n = 0;
  const char *p = *s;
  while (isalnum((unsigned char)p[n]) || p[n] == '_') n++;
  if (n == 0 || n >= len) return -1;
  memcpy(out, p, n);
  out[n] = '\0';
  *s = p + n;
  return 0;
}

int fdi_parse_ref(const char *s, char *block, size_t block_len, char *port, size_t port_len,
                  int *index, const char **why) {
  const char *p = skip_space(s);
  *index = -1;
  if (take_ident(&p, block, block_len)) {
    *why = "expected a block name";
    return -1;
  }
  if (*p != '.') {
    *why = "expected '.' between block and port (block.PORT)";
    return -1;
  }
  p++;
  if (take_ident(&p, port, port_len)) {
    *why = "expected a port name after '.'";
    return -1;
  }
  if (*p == '[') {
    char *end;
    p = skip_space(p + 1);
    if (!isdigit((unsigned char)*p)) {
      *why = "expected a non-negative element index in [ ]";
      return -1;
    }
    long v = strtol(p, &end, 10);
    p = skip_space(end);
    if (*p != ']' || v > 1000000) {
      *why = "expected ']' after the element index";
      return -1;
    }
    *index = (int)v;
    p++;
  }
  p = skip_space(p);
  if (*p) {
    *why = "unexpected characters after the port";
    return -1;
  }
  return 0;
}

const char *fdi_status_str(fdi_status s) {
  switch (s) {
#define FDI_STATUS_CASE(name, value, text)                                                         \
  case name: return text;
    FDI_STATUS_LIST(FDI_STATUS_CASE)
#undef FDI_STATUS_CASE
  }
  return "unknown status";
}

const char *fdi_quality_str(fdi_quality q) {
  switch (q) {
  case FDI_GOOD: return "GOOD";
  case FDI_UNCERTAIN: return "UNCERTAIN";
  case FDI_BAD: return "BAD";
  }
  return "?";
}

/* Optimal-string-alignment distance of a and b (lengths below 64), case-insensitive. */
static int edit_distance(const char *a, const char *b) {
  enum { M = 64 };
  int la = (int)strlen(a), lb = (int)strlen(b);
  if (la >= M || lb >= M) return M;
  int d[M][M];
  for (int i = 0; i <= la; i++) d[i][0] = i;
  for (int j = 0; j <= lb; j++) d[0][j] = j;
  for (int i = 1; i <= la; i++)
    for (int j = 1; j <= lb; j++) {
      int ca = tolower((unsigned char)a[i - 1]), cb = tolower((unsigned char)b[j - 1]);
      int best = d[i - 1][j - 1] + (ca != cb);
      if (d[i - 1][j] + 1 < best) best = d[i - 1][j] + 1;
      if (d[i][j - 1] + 1 < best) best = d[i][j - 1] + 1;
      if (i > 1 && j > 1 && ca == tolower((unsigned char)b[j - 2]) &&
          tolower((unsigned char)a[i - 2]) == cb && d[i - 2][j - 2] + 1 < best)
        best = d[i - 2][j - 2] + 1;
      d[i][j] = best;
    }
  return d[la][lb];
}

const char *fdi_nearest(const char *word, int n, const char *(*name_at)(const void *, int),
                        const void *ctx) {
  int len = (int)strlen(word), limit = len <= 4 ? 1 : len / 3;
  const char *best = NULL;
  int best_d = limit + 1;
  for (int i = 0; i < n; i++) {
    const char *name = name_at(ctx, i);
    int d = edit_distance(word, name);
    if (d < best_d) best_d = d, best = name;
  }
  return best;
}
