/*
 * fmea.c - `fdi fmea`: seed 002's fault sensitivity analysis (eqs. 1-5). For each fault case, a
 * faulty run paired with the fault-free one (same seed, same length), and each measured signal x:
 *
 *   S_x = ||x_f - x_h||_2 / ||x_h||_2,   N_x = S_x / max_x S_x,
 *
 * and table 1: 1 for the signal the fault affects most (N_x = 1), 0 elsewhere. The table of N_x
 * is printed too, so that a second-most-sensitive signal shows.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/csv.h"
#include "cli.h"
#include "fmea.h"

enum { MAX_SIGNALS = 64, MAX_CASES = 32 };

typedef struct {
  const char *signals, *names;
} fmea_opts;

static const cli_option fmea_options[] = {
    CLI_OPT("signals", 's', CLI_STRING, fmea_opts, signals, "A,B,..",
            "the signals (CSV columns) to analyse"),
    CLI_OPT("names", 0, CLI_STRING, fmea_opts, names, "N1,N2,..",
            "labels of the cases (default: the file names)"),
};

const cli_spec fdi_fmea_spec = {
    .name = "fmea",
    .synopsis = "usage: fdi fmea --signals A,B,.. FAULT_FREE.csv CASE1.csv [CASE2.csv ...]\n",
    .about =
        "Fault sensitivity analysis (seed 002 eqs. 1-5): for each faulty run, paired with the\n"
        "fault-free one (same seed and length, as `fdi sim --set` writes them), the "
        "normalised\nsensitivity N_x of every signal, and table 1 (1 for the most sensitive "
        "signal of each case).\n",
    .options = fmea_options,
    .n_options = FDI_COUNT(fmea_options),
    .min_args = 2,
    .max_args = -1,
};

static fdi_exit run_fmea(void *opts, char **args, int n_args);

fdi_exit fdi_fmea_main(int argc, char **argv) {
  fmea_opts o = {0};
  return cli_main(&fdi_fmea_spec, argc, argv, &o, run_fmea);
}

/* runs[0] the fault-free run, then the cases */
static fdi_exit run_fmea(void *opts, char **args, int n_args) {
  const fmea_opts *o = opts;
  char **runs = args;
  int n_runs = n_args;
  if (!o->signals) {
    cli_usage(&fdi_fmea_spec, stderr);
    return FDI_EXIT_USAGE;
  }
  char signals[2048], labels[2048];
  snprintf(signals, sizeof signals, "%s", o->signals);
  snprintf(labels, sizeof labels, "%s", o->names ? o->names : "");
  int argc = n_runs + 1;
  char **argv = runs - 1; /* argv[1] the fault-free run, as the code below reads it */
  const char *name[MAX_SIGNALS], *label[MAX_CASES];
  int ns = 0, nc = argc - 2;
  for (char *t = strtok(signals, ","); t && ns < MAX_SIGNALS; t = strtok(NULL, ",")) name[ns++] = t;
  if (nc > MAX_CASES) {
    fprintf(stderr, "fdi fmea: at most %d fault cases\n", MAX_CASES);
    return FDI_EXIT_USAGE;
  }
  for (int c = 0; c < nc; c++) label[c] = argv[2 + c];
  if (o->names) {
    int k = 0;
    for (char *t = strtok(labels, ","); t && k < nc; t = strtok(NULL, ",")) label[k++] = t;
  }
  char err[512];
  long nh, nf;
  double *h = NULL, *f = NULL, S[MAX_CASES][MAX_SIGNALS];
  if (fdi_csv_read(argv[1], name, ns, -INFINITY, &nh, &h, err, sizeof err)) {
    fprintf(stderr, "fdi fmea: %s\n", err);
    return FDI_EXIT_CONFIG;
  }
  for (int c = 0; c < nc; c++) {
    if (fdi_csv_read(argv[2 + c], name, ns, -INFINITY, &nf, &f, err, sizeof err)) {
      fprintf(stderr, "fdi fmea: %s\n", err);
      free(h);
      return FDI_EXIT_CONFIG;
    }
    if (nf != nh) {
      fprintf(stderr,
              "fdi fmea: %s has %ld rows, the fault-free %s %ld: pair runs of the same "
              "length and seed\n",
              argv[2 + c], nf, argv[1], nh);
      free(h), free(f);
      return FDI_EXIT_CONFIG;
    }
    for (int x = 0; x < ns; x++) {
      double num = 0.0, den = 0.0;
      for (long k = 0; k < nh; k++) {
        double a = h[x * nh + k], b = f[x * nh + k];
        num += (b - a) * (b - a);
        den += a * a;
      }
      if (!(den > 0.0)) {
        fprintf(stderr, "fdi fmea: %s: signal %s is zero throughout: S_x is undefined\n", argv[1],
                name[x]);
        free(h), free(f);
        return FDI_EXIT_CONFIG;
      }
      S[c][x] = sqrt(num / den);
    }
    free(f);
  }
  free(h);
  printf("| signal |");
  for (int c = 0; c < nc; c++) printf(" %s: N_x | %s |", label[c], label[c]);
  printf("\n|---|");
  for (int c = 0; c < nc; c++) printf("---|---|");
  printf("\n");
  double smax[MAX_CASES];
  for (int c = 0; c < nc; c++) {
    smax[c] = 0.0;
    for (int x = 0; x < ns; x++) smax[c] = fmax(smax[c], S[c][x]);
  }
  for (int x = 0; x < ns; x++) {
    printf("| %s |", name[x]);
    for (int c = 0; c < nc; c++) {
      double N = smax[c] > 0.0 ? S[c][x] / smax[c] : 0.0;
      printf(" %.3g | %d |", N, smax[c] > 0.0 && S[c][x] == smax[c]);
    }
    printf("\n");
  }
  for (int c = 0; c < nc; c++)
    if (!(smax[c] > 0.0)) printf("(%s: identical to the fault-free run: no effect)\n", label[c]);
  return FDI_EXIT_OK;
}
