/* mc.h - `fdi mc`: Monte-Carlo studies (mc.c). */
#ifndef FDI_MC_H
#define FDI_MC_H

typedef struct {
  const char *study;
  const char *output;           /* CSV, one row per run and method; NULL: none */
  int runs;                     /* > 0 overrides the study's runs */
  int workers;                  /* 0: all cores */
  const char *const *overrides; /* applied to every run, before the scenario's */
  int n_overrides;
  int table8; /* also print seed 002's table 8 metrics (r_fa, r_mf, r_td, r_ti, tau_md, tau_mi) */
} fdi_mc_options;

/* Runs the study; prints the summary table (Markdown) on standard output. Exit status. */
int fdi_mc_main(const fdi_mc_options *o);

#endif
