/* internal.h - shared between the engine's modules; not installed. */
#ifndef FDI_INTERNAL_H
#define FDI_INTERNAL_H

#include <stddef.h>

#include "fdi/fdi.h"

/* snprintf into an optional buffer (err may be NULL). */
void fdi_fmt(char *err, size_t len, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Parses "block.PORT" or "block.PORT[i]" into its parts; index -1 when no [i] is given.
 * Returns 0, or -1 with a reason in why. */
int fdi_parse_ref(const char *s, char *block, size_t block_len, char *port, size_t port_len,
                  int *index, const char **why);

/* Whether a name is a valid instance name: [A-Za-z_][A-Za-z0-9_]*. */
int fdi_valid_name(const char *s);

/* The built-in block types, in blocks/builtin.c: the explicit list every registry starts from
 * (declared here so that the engine includes no header of blocks/). */
extern const fdi_block_type *const fdi_builtin_types[];
extern const int fdi_builtin_count;

#endif
