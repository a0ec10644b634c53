/*
 * tree.c - `fdi tree`: the weights of seed 003's symptom tree (figure 6) learnt from labelled
 * runs, the per-run CSV of `fdi mc` with a study's `symptoms` recorded:
 *
 *   W_ij = (runs of fault j in which symptom i appeared) / (runs of fault j)
 *
 * written as the parameters of a `symptom_tree` block, and the ranking judged on runs (the same
 * or a test file, or the seeds above --split): for each faulty run with at least one symptom,
 * the full pattern, and every incomplete pattern made by dropping one of its active symptoms,
 * scored as the block scores them (SCORE_j = sum_{i in A} W_ij / sum_{i in A} sum_j' W_ij',
 * the best named, ties to the fault listed first); the share named right is reported, beside
 * what a binary signature (W_ij >= 0.5, exact match, as the signature block) names on the same
 * patterns.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/csv.h"
#include "cli.h"
#include "tree.h"

enum { MAX_S = 64, MAX_F = 64 };

typedef struct {
  long n;
  int ns;
  double *cols; /* (3 + ns) x n: job, fault, seed, symptoms */
} runs;

/* A refusal of the data or the arguments: "fdi tree: ..." on standard error, exit 3. */
#define fail(...) cli_fail(&fdi_tree_spec, FDI_EXIT_CONFIG, __VA_ARGS__)

/* The symptom columns the header names, counted. */
static int count_symptoms(const char *path) {
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  char line[8192];
  int n = 0;
  if (fgets(line, sizeof line, f))
    for (char *p = strstr(line, "symptom_"); p; p = strstr(p + 1, "symptom_")) n++;
  fclose(f);
  return n;
}

static int read_runs(const char *path, runs *r) {
  int ns = count_symptoms(path);
  if (ns < 0) return fail("%s: %s", path, strerror(errno));
  if (ns == 0)
    return fail("%s: no symptom_ columns: run fdi mc -o on a study with `symptoms = \"B.P\"`",
                path);
  if (ns > MAX_S) return fail("%s: more than 64 symptoms", path);
  char names[3 + MAX_S][24];
  const char *np[3 + MAX_S];
  snprintf(names[0], sizeof names[0], "job");
  snprintf(names[1], sizeof names[1], "fault");
  snprintf(names[2], sizeof names[2], "seed");
  for (int i = 0; i < ns; i++) snprintf(names[3 + i], sizeof names[3 + i], "symptom_%d", i + 1);
  for (int i = 0; i < 3 + ns; i++) np[i] = names[i];
  char err[512];
  if (fdi_csv_read(path, np, 3 + ns, -1e300, &r->n, &r->cols, err, sizeof err))
    return fail("%s", err);
  r->ns = ns;
  return 0;
}

/* The fault whose binary pattern (W_ij >= 0.5) the symptom set matches exactly, as a signature
 * block isolates: 1-based, 0 for none (or several). */
static int signature_of(const double *W, int ns, int nf, const int *on) {
  int found = 0;
  for (int j = 0; j < nf; j++) {
    int same = 1;
    for (int i = 0; i < ns && same; i++) same = (W[i * nf + j] >= 0.5) == (on[i] != 0);
    if (same) {
      if (found) return 0;
      found = j + 1;
    }
  }
  return found;
}

/* The best fault for symptom set `on` (ns flags) under W (ns x nf): 1-based, 0 for none. */
static int best_of(const double *W, int ns, int nf, const int *on) {
  double best = 0.0, total = 0.0, score[MAX_F];
  int j_best = 0;
  for (int j = 0; j < nf; j++) {
    score[j] = 0.0;
    for (int i = 0; i < ns; i++)
      if (on[i]) score[j] += W[i * nf + j];
    total += score[j];
  }
  if (!(total > 0.0)) return 0;
  for (int j = 0; j < nf; j++)
    if (score[j] > best) best = score[j], j_best = j + 1;
  return j_best;
}

typedef struct {
  const char *test, *out;
  int split;
} tree_opts;

static const cli_option tree_options[] = {
    CLI_OPT("test", 't', CLI_STRING, tree_opts, test, "FILE",
            "judge on these runs (default: the learning runs)"),
    CLI_OPT("split", 's', CLI_INT, tree_opts, split, "SEED",
            "learn from seeds <= SEED, judge on the seeds above", .limits = FDI_HAS_MIN, .lo = 1,
            .wants = "a positive seed"),
    CLI_OPT("out", 'o', CLI_STRING, tree_opts, out, "FILE",
            "the fragment (default: standard output)"),
};

const cli_spec fdi_tree_spec = {
    .name = "tree",
    .synopsis = "usage: fdi tree [--test RUNS.csv | --split SEED] [-o FRAGMENT] RUNS.csv\n",
    .about = "Learns the weights of a symptom_tree block from the per-run CSV of `fdi mc -o` (a "
             "study\nwith `symptoms` recorded): W_ij = share of the runs of fault j showing "
             "symptom i. Writes\nthe block's parameters as a config fragment and reports how "
             "often the tree names the right\nfault on the full and on incomplete patterns (one "
             "active symptom dropped).\n",
    .options = tree_options,
    .n_options = FDI_COUNT(tree_options),
    .min_args = 1,
    .max_args = 1,
};

static fdi_exit run_tree(void *opts, char **args, int n_args);

fdi_exit fdi_tree_main(int argc, char **argv) {
  tree_opts o = {0};
  return cli_main(&fdi_tree_spec, argc, argv, &o, run_tree);
}

static fdi_exit run_tree(void *opts, char **args, int n_args) {
  const tree_opts *o = opts;
  const char *path = args[0];
  (void)n_args;
  const char *test = o->test, *out_path = o->out;
  long split = o->split;
  if (test && split) return cli_fail(&fdi_tree_spec, FDI_EXIT_USAGE, "--test or --split, not both");
  runs learn = {0}, judge = {0};
  fdi_exit rc = read_runs(path, &learn);
  if (!rc && test) rc = read_runs(test, &judge);
  if (!rc && test && judge.ns != learn.ns) rc = fail("%s: not the learning runs' symptoms", test);
  const runs *jr = test ? &judge : &learn;
  int ns = learn.ns, nf = 0;
  double W[MAX_S * MAX_F] = {0};
  long per_fault[MAX_F] = {0};
  /* one row per run: fdi mc writes one per decision method, the symptoms are the same */
  double last_job = -1.0;
  for (long k = 0; !rc && k < learn.n; k++) {
    double job = learn.cols[k], fault = learn.cols[learn.n + k], seed = learn.cols[2 * learn.n + k];
    if (job == last_job) continue;
    last_job = job;
    if (fault < 1 || (split && seed > split)) continue;
    int j = (int)fault - 1;
    if (j >= MAX_F) {
      rc = fail("%s: a fault index above 64", path);
      break;
    }
    if (j + 1 > nf) nf = j + 1;
    per_fault[j]++;
    for (int i = 0; i < ns; i++) W[i * MAX_F + j] += learn.cols[(3 + i) * learn.n + k] > 0.5;
  }
  if (!rc && nf == 0) rc = fail("%s: no faulty runs to learn from", path);
  double Wc[MAX_S * MAX_F];
  for (int i = 0; !rc && i < ns; i++)
    for (int j = 0; j < nf; j++)
      Wc[i * nf + j] = per_fault[j] ? W[i * MAX_F + j] / per_fault[j] : 0.0;
  for (int j = 0; !rc && j < nf; j++)
    if (per_fault[j] == 0)
      rc = fail("%s: no run of fault %d: its weights would be unknown", path, j + 1);
  if (!rc) {
    /* judge: full patterns and patterns with one active symptom dropped */
    long full = 0, full_ok = 0, part = 0, part_ok = 0, silent = 0, judged_runs = 0;
    long sig_full = 0, sig_part = 0; /* the binary signature's score on the same patterns */
    last_job = -1.0;
    for (long k = 0; k < jr->n; k++) {
      double job = jr->cols[k], fault = jr->cols[jr->n + k], seed = jr->cols[2 * jr->n + k];
      if (job == last_job) continue;
      last_job = job;
      if (fault < 1 || fault > nf || (split && seed <= split)) continue;
      judged_runs++;
      int on[MAX_S], active = 0;
      for (int i = 0; i < ns; i++) active += on[i] = jr->cols[(3 + i) * jr->n + k] > 0.5;
      if (!active) {
        silent++;
        continue;
      }
      full++;
      full_ok += best_of(Wc, ns, nf, on) == (int)fault;
      sig_full += signature_of(Wc, ns, nf, on) == (int)fault;
      for (int i = 0; i < ns && active > 1; i++) {
        if (!on[i]) continue;
        on[i] = 0;
        part++;
        part_ok += best_of(Wc, ns, nf, on) == (int)fault;
        sig_part += signature_of(Wc, ns, nf, on) == (int)fault;
        on[i] = 1;
      }
    }
    FILE *f = out_path ? fopen(out_path, "w") : stdout;
    if (!f) {
      rc = fail("%s: %s", out_path, strerror(errno));
    } else {
      fprintf(f,
              "# symptom tree learnt by fdi tree from %s: W_ij = share of fault j's runs "
              "showing symptom i\n# runs per fault:",
              path);
      for (int j = 0; j < nf; j++) fprintf(f, " %ld", per_fault[j]);
      fprintf(f,
              "\n# named right: %ld of %ld full patterns, %ld of %ld with one symptom "
              "dropped; %ld of %ld faulty runs showed no symptom\n"
              "# the binary signature (W_ij >= 0.5, exact match): %ld and %ld\n",
              full_ok, full, part_ok, part, silent, judged_runs, sig_full, sig_part);
      fprintf(f, "symptoms = %d;\nfaults = %d;\n", ns, nf);
      fdi_cfg_write_array(f, "weights", Wc, (long)ns * nf, nf);
      if (out_path) fclose(f);
      fprintf(stderr,
              "fdi tree: %d symptoms x %d faults; named right: full patterns %ld of %ld "
              "(%.1f %%), one symptom dropped %ld of %ld (%.1f %%); the binary signature: "
              "%ld and %ld; %ld of %ld runs without a symptom\n",
              ns, nf, full_ok, full, full ? 100.0 * full_ok / full : 0.0, part_ok, part,
              part ? 100.0 * part_ok / part : 0.0, sig_full, sig_part, silent, judged_runs);
    }
  }
  free(learn.cols), free(judge.cols);
  return rc;
}
