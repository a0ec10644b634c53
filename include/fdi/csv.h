/* fdi/csv.h - the CSV the fdi tools write and read, public on purpose for hosts that exchange
 * data with them: numbers in the shortest form that reads back exactly, "-" for standard
 * output, chosen columns of a CSV as `fdi sim` writes it, config-fragment arrays (libfdi). */
#ifndef FDI_CSV_H
#define FDI_CSV_H

#include "block.h" /* fdi_status */
#include "export.h"

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Reads the columns `names[0..n-1]` of `path` into *cols, column-major (n x *rows), keeping the
 * rows whose time column `t` (when there is one) is at least `skip`. FDI_OK, or FDI_ERR_IO with
 * a message naming the file, and the line for a bad cell, in err. *cols is malloc'd. */
FDI_API fdi_status fdi_csv_read(const char *path, const char *const *names, int n, double skip,
                                long *rows, double **cols, char *err, size_t len);

/* The shortest decimal form of v that reads back as exactly v (0.1, not 0.10000000000000001):
 * %.15g, %.16g or %.17g, whichever is the first to round-trip. buf holds at least 32 chars. */
FDI_API const char *fdi_shortest(char *buf, double v);

/* fopen() for an output path, with "-" meaning standard output (fdi_close leaves it open). */
FDI_API FILE *fdi_open_out(const char *path);
FDI_API fdi_status fdi_close_out(FILE *f); /* FDI_ERR_IO when the data did not reach it */

/* Writes `name = [ ... ];` for a config fragment, per_line values a line, every value with 17
 * in its shortest exact form with a decimal point (a libconfig array holds one type: 0 must
 * read as 0.0). */
FDI_API void fdi_cfg_write_array(FILE *f, const char *name, const double *a, long n, int per_line);

#ifdef __cplusplus
}
#endif
#endif
