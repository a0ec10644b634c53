/* identify.h - `fdi identify ts` (Takagi-Sugeno models) and `fdi identify frm` (fuzzy relational
 * models) from recorded CSV (offline, LAPACK). */
#ifndef FDI_IDENTIFY_H
#define FDI_IDENTIFY_H

extern const char *const fdi_identify_usage;

/* argv[0] is "identify"; returns the exit status (0, 2 usage, 3 bad data or a failed fit). */
int fdi_identify_main(int argc, char **argv);

extern const char *const fdi_identify_frm_usage;

/* argv[0] is "frm"; the same exit statuses. */
int fdi_identify_frm_main(int argc, char **argv);

#endif
