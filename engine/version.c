/* version.c - the library's version, from the file VERSION at the top of the tree (the Makefile
 * passes it as FDI_VERSION; fdi.pc and `fdi --version` take it from the same place). */
#include "fdi/fdi.h"

#ifndef FDI_VERSION
#error "FDI_VERSION is set by the Makefile from the file VERSION"
#endif

const char *fdi_version(void) { return FDI_VERSION; }
