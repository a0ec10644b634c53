/* identify.h - `fdi identify ts` (Takagi-Sugeno models) and `fdi identify frm` (fuzzy relational
 * models) from recorded CSV (offline, LAPACK). */
#ifndef FDI_IDENTIFY_H
#define FDI_IDENTIFY_H

#include "cli.h"

extern const cli_spec fdi_identify_ts_spec, fdi_identify_frm_spec, fdi_identify_ss_spec;

/* argv[0] is "identify": FDI_EXIT_USAGE, or FDI_EXIT_CONFIG for bad data or a failed fit. */
fdi_exit fdi_identify_main(int argc, char **argv);

/* argv[0] is "frm"; the same exit statuses. */
fdi_exit fdi_identify_frm_main(int argc, char **argv);

/* argv[0] is "ss" (subspace identification, identify_ss.c); the same exit statuses. */
fdi_exit fdi_identify_ss_main(int argc, char **argv);

#endif
