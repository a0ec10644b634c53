/* csv.c - chosen columns of a CSV as `fdi sim` writes it: a header of names, then numbers. */
#define _POSIX_C_SOURCE 200809L
#include "fdi/csv.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_FIELDS = 1024 };

static int split(char *line, char **field, int max) {
  int n = 0;
  for (char *p = line; n < max;) {
    field[n++] = p;
    char *c = strchr(p, ',');
    if (!c) break;
    *c = 0;
    p = c + 1;
  }
  if (n) field[n - 1][strcspn(field[n - 1], "\r\n")] = 0;
  return n;
}

fdi_status fdi_csv_read(const char *path, const char *const *names, int n, double skip, long *rows,
                        double **cols, char *err, size_t len) {
  *rows = 0, *cols = NULL;
  FILE *f = fopen(path, "r");
  if (!f) {
    snprintf(err, len, "%s: %s", path, strerror(errno));
    return FDI_ERR_IO;
  }
  static char line[1 << 16];
  char *field[MAX_FIELDS];
  int idx[MAX_FIELDS], tcol = -1;
  fdi_status rc = FDI_ERR_IO;
  double *buf = NULL;
  if (n < 1 || n > MAX_FIELDS) {
    snprintf(err, len, "%s: %d columns asked for", path, n);
    goto out;
  }
  if (!fgets(line, sizeof line, f)) {
    snprintf(err, len, "%s: empty file", path);
    goto out;
  }
  int nf = split(line, field, MAX_FIELDS);
  for (int c = 0; c < n; c++) {
    idx[c] = -1;
    for (int j = 0; j < nf; j++)
      if (!strcmp(field[j], names[c])) idx[c] = j;
    if (idx[c] < 0) {
      snprintf(err, len, "%s: no column '%s' (the header has %d columns)", path, names[c], nf);
      goto out;
    }
  }
  for (int j = 0; j < nf; j++)
    if (!strcmp(field[j], "t")) tcol = j;
  long cap = 4096, lineno = 1, nr = 0;
  buf = malloc((size_t)cap * n * sizeof *buf);
  while (buf && fgets(line, sizeof line, f)) {
    lineno++;
    int k = split(line, field, MAX_FIELDS);
    if (k != nf) {
      snprintf(err, len, "%s:%ld: %d fields, the header has %d", path, lineno, k, nf);
      goto out;
    }
    if (tcol >= 0 && strtod(field[tcol], NULL) < skip - 1e-9) continue;
    if (nr == cap) {
      cap *= 2;
      double *nb = realloc(buf, (size_t)cap * n * sizeof *buf);
      if (!nb) {
        snprintf(err, len, "out of memory");
        goto out;
      }
      buf = nb;
    }
    for (int c = 0; c < n; c++) {
      char *end;
      double v = strtod(field[idx[c]], &end);
      if (end == field[idx[c]] || !isfinite(v)) {
        snprintf(err, len, "%s:%ld: column '%s' is '%.40s', not a finite number", path, lineno,
                 names[c], field[idx[c]]);
        goto out;
      }
      buf[nr * n + c] = v;
    }
    nr++;
  }
  if (!buf) {
    snprintf(err, len, "out of memory");
    goto out;
  }
  *cols = malloc((size_t)(nr ? nr : 1) * n * sizeof **cols);
  if (!*cols) {
    snprintf(err, len, "out of memory");
    goto out;
  }
  for (long r = 0; r < nr; r++)
    for (int c = 0; c < n; c++) (*cols)[c * nr + r] = buf[r * n + c];
  *rows = nr;
  rc = FDI_OK;
out:
  free(buf);
  fclose(f);
  return rc;
}

const char *fdi_shortest(char *buf, double v) {
  /* If a shorter form reads back as v, %.15g prints it (its trailing zeros dropped); otherwise
   * 16 or 17 digits are needed. Infinities and NaN print as inf and nan. */
  for (int digits = 15; digits <= 17; digits++) {
    snprintf(buf, 32, "%.*g", digits, v);
    if (!isfinite(v) || strtod(buf, NULL) == v) break;
  }
  return buf;
}

FILE *fdi_open_out(const char *path) { return strcmp(path, "-") ? fopen(path, "w") : stdout; }

fdi_status fdi_close_out(FILE *f) {
  return (f == stdout ? fflush(f) : fclose(f)) == 0 ? FDI_OK : FDI_ERR_IO;
}

void fdi_cfg_write_array(FILE *f, const char *name, const double *a, long n, int per_line) {
  fprintf(f, "%s = [", name);
  for (long i = 0; i < n; i++) {
    char num[40];
    fdi_shortest(num, a[i]);
    if (!strpbrk(num, ".eE")) strcat(num, ".0");
    fprintf(f, "%s%s%s", i ? "," : "", i % per_line == 0 ? "\n  " : " ", num);
  }
  fprintf(f, " ];\n");
}
