/* mc.h - `fdi mc`: Monte-Carlo studies (mc.c). */
#ifndef FDI_MC_H
#define FDI_MC_H

#include "cli.h"

enum { FDI_MC_MAX_METHODS = 8, FDI_MC_MAX_CELLS = 512, FDI_MC_MAX_OVERRIDES = 64 };

/* The counts behind the summary table, for a caller that sweeps studies (--roc). */
typedef struct {
  int n_cells, n_methods, runs;
  char method[FDI_MC_MAX_METHODS][64];
  int fault[FDI_MC_MAX_CELLS]; /* the cell's expected fault, 0 fault-free */
  long detected[FDI_MC_MAX_CELLS][FDI_MC_MAX_METHODS],
      isolated[FDI_MC_MAX_CELLS][FDI_MC_MAX_METHODS];
  long false_alarms[FDI_MC_MAX_CELLS][FDI_MC_MAX_METHODS];
} fdi_mc_summary;

typedef struct {
  const char *study;
  const char *output;           /* CSV, one row per run and method; NULL: none */
  int runs;                     /* > 0 overrides the study's runs */
  int workers;                  /* 0: all cores */
  const char *const *overrides; /* applied to every run, before the scenario's */
  int n_overrides;
  int table8; /* also print seed 002's table 8 metrics (r_fa, r_mf, r_td, r_ti, tau_md, tau_mi) */
  fdi_mc_summary *summary;   /* when set: filled with the counts, and nothing printed */
  const char *roc;           /* "B.P=V1,V2,..": the study once per value (a sweep) */
  int shard_i, shard_n;      /* shard_n > 0: only jobs j with j mod shard_n = shard_i - 1 */
  const char *const *inputs; /* --merge: the shards' CSVs, summarised as one whole run */
  int n_inputs;
} fdi_mc_options;

/* Runs the study; prints the summary table (Markdown) on standard output. */
fdi_exit fdi_mc_main(const fdi_mc_options *o);

#endif
