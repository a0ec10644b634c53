/* fmea.h - `fdi fmea`: normalised fault sensitivities and seed 002's table 1. */
#ifndef FDI_FMEA_H
#define FDI_FMEA_H

#include "cli.h"

extern const cli_spec fdi_fmea_spec;
/* argv[0] is "fmea": FDI_EXIT_USAGE, or FDI_EXIT_CONFIG for data that do not pair. */
fdi_exit fdi_fmea_main(int argc, char **argv);

#endif
