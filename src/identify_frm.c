/*
 * identify_frm.c - `fdi identify frm`: a fuzzy relational model (the `frm` block) from recorded
 * CSV, as seed 001 section 2 builds one:
 *
 *   1. the universes: s_i triangular sets per regressor with cores spread evenly over the
 *      signal's range in the estimation data, s_y over the output's;
 *   2. the regressor x(k) (chosen delays of the inputs and the output), fuzzified into the
 *      sparse X(k) exactly as the block does it (frm.h), and the target Y(k), the measured
 *      y(k) fuzzified over the output sets;
 *   3. the relation R minimising  eps(R) = 1/N sum_k |Y(k) - R^T X(k)|^2  by
 *        ls        direct least squares, R = (sum X X^T)^-1 sum X Y^T (LAPACK dposv), which
 *                  needs every cell excited,
 *        rls       Jang's recursive least squares, S_0 = g I, R_0 = 0, one pass per iteration:
 *                    S <- S - S X X^T S / (1 + X^T S X),  R <- R + S X (Y^T - X^T R),
 *        gradient  first-order gradient steps R <- R - k dJ/dR with a variable step: doubled
 *                  after two successive decreases of eps, halved (and the step undone) after
 *                  an increase;
 *   4. structure (section 2.3, the complete check restricted to delays below a bound): for
 *      kappa = 1, 2, .. every model with 1 to kappa samples of each signal is fitted by least
 *      squares and scored on validation data, until the best score stops improving;
 *   5. the one-step residual on validation data: its mean and standard deviation are the mu
 *      and sigma of RN = (r - mu) / (3 sigma), written with the model.
 *
 * The model is written as a config fragment (the parameters of an `frm` block) to @include.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <getopt.h>
#include <lapacke.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/frm.h"
#include "fdi/csv.h"
#include "cli.h"
#include "identify.h"

enum { MAX_INPUTS = 8, MAX_REG = FDI_FRM_MAX_REGRESSORS, MAX_DELAY = 32, MAX_CELLS = 4096 };
enum { M_LS, M_RLS, M_GRADIENT };

typedef struct {
  const char *path;
  long n;
  double *cols; /* (1 + m) x n: y then the inputs */
} dataset;

typedef struct {
  int m, n, sig[MAX_REG], del[MAX_REG], s[MAX_REG], off[MAX_REG], sy, maxd;
  double cores[MAX_REG * FDI_FRM_MAX_SETS], yc[FDI_FRM_MAX_SETS];
  int area;                                          /* defuzzification: area, else cores */
  double ya[FDI_FRM_MAX_SETS], ym[FDI_FRM_MAX_SETS]; /* its weights and centres */
  long P;                                            /* cells */
  double *R;                                         /* P x sy */
} frm_model;

/* The fuzzified data of one file for one structure. */
typedef struct {
  long N;    /* usable samples (k >= maxd) */
  int f;     /* fired cells per sample, 2^n */
  int *cell; /* N x f */
  double *w; /* N x f */
  int *ylo;  /* N: the output's lower set */
  double *yw;
  double *y; /* N: measured outputs */
} fuzzy_data;

/* A refusal of the data or the arguments: "fdi identify frm: ..." on standard error, exit 3. */
#define fail(...) cli_fail(&fdi_identify_frm_spec, FDI_EXIT_CONFIG, __VA_ARGS__)

static const double *column(const dataset *ds, int sig) { return ds->cols + (long)sig * ds->n; }

static void describe(const frm_model *md, char *buf, size_t len) {
  size_t at = 0;
  buf[0] = 0;
  for (int i = 0; i < md->n && at < len; i++) {
    if (md->sig[i])
      at += (size_t)snprintf(buf + at, len - at, "%su%d(k-%d)", i ? ", " : "", md->sig[i],
                             md->del[i]);
    else
      at += (size_t)snprintf(buf + at, len - at, "%sy(k-%d)", i ? ", " : "", md->del[i]);
  }
}

/* Cores evenly over each regressor's signal range in ds (and the output's); sets cells. */
static int set_universes(frm_model *md, const dataset *ds, const char *const *names) {
  md->P = 1;
  md->maxd = 0;
  int total = 0;
  for (int i = 0; i < md->n; i++) {
    const double *c = column(ds, md->sig[i]);
    double lo = c[0], hi = c[0];
    for (long k = 1; k < ds->n; k++) lo = fmin(lo, c[k]), hi = fmax(hi, c[k]);
    if (!(hi > lo))
      return fail("%s: %s is constant: it cannot be fuzzified (no excitation)", ds->path,
                  names[md->sig[i]]);
    md->off[i] = total;
    for (int j = 0; j < md->s[i]; j++) md->cores[total + j] = lo + (hi - lo) * j / (md->s[i] - 1);
    total += md->s[i];
    md->P *= md->s[i];
    if (md->del[i] > md->maxd) md->maxd = md->del[i];
  }
  if (md->P > MAX_CELLS)
    return fail("%ld cells of R: at most %d; use fewer sets", md->P, MAX_CELLS);
  return 0;
}

static void set_output_universe(frm_model *md, const dataset *ds) {
  const double *y = column(ds, 0);
  double lo = y[0], hi = y[0];
  for (long k = 1; k < ds->n; k++) lo = fmin(lo, y[k]), hi = fmax(hi, y[k]);
  for (int j = 0; j < md->sy; j++) md->yc[j] = lo + (hi - lo) * j / (md->sy - 1);
  if (md->area)
    fdi_frm_set_moments(md->yc, md->sy, md->ya, md->ym);
  else
    memcpy(md->ym, md->yc, (size_t)md->sy * sizeof *md->ym);
}

static void fuzzy_free(fuzzy_data *fz) {
  free(fz->cell), free(fz->w), free(fz->ylo), free(fz->yw), free(fz->y);
  memset(fz, 0, sizeof *fz);
}

/* Fuzzifies ds with the measured outputs in the regressor (one step ahead). */
static int fuzzify(const frm_model *md, const dataset *ds, fuzzy_data *fz) {
  fz->N = ds->n - md->maxd;
  fz->f = 1 << md->n;
  if (fz->N < 1) return fail("%s: %ld samples, fewer than the largest delay", ds->path, ds->n);
  fz->cell = malloc((size_t)fz->N * fz->f * sizeof *fz->cell);
  fz->w = malloc((size_t)fz->N * fz->f * sizeof *fz->w);
  fz->ylo = malloc((size_t)fz->N * sizeof *fz->ylo);
  fz->yw = malloc((size_t)fz->N * sizeof *fz->yw);
  fz->y = malloc((size_t)fz->N * sizeof *fz->y);
  if (!fz->cell || !fz->w || !fz->ylo || !fz->yw || !fz->y) return fail("out of memory");
  for (long k = 0; k < fz->N; k++) {
    long t = k + md->maxd;
    double x[MAX_REG];
    int outside = 0;
    for (int i = 0; i < md->n; i++) x[i] = column(ds, md->sig[i])[t - md->del[i]];
    int c = fdi_frm_fire(md->n, md->s, md->cores, md->off, x, fz->cell + k * fz->f,
                         fz->w + k * fz->f, &outside);
    for (int j = c; j < fz->f; j++) fz->cell[k * fz->f + j] = 0, fz->w[k * fz->f + j] = 0.0;
    fz->y[k] = column(ds, 0)[t];
    fdi_frm_fuzzify(md->yc, md->sy, fz->y[k], &fz->ylo[k], &fz->yw[k]);
  }
  return 0;
}

/* Target membership of output set j at sample k. */
static double target(const frm_model *md, const fuzzy_data *fz, long k, int j) {
  if (j == fz->ylo[k]) return 1.0 - fz->yw[k];
  if (j == fz->ylo[k] + 1 && j < md->sy) return fz->yw[k];
  return 0.0;
}

/* eps(R) and the RMS of the defuzzified one-step error on fz. */
static void errors(const frm_model *md, const fuzzy_data *fz, double *eps, double *rms) {
  double e = 0.0, o = 0.0;
  for (long k = 0; k < fz->N; k++) {
    const int *c = fz->cell + k * fz->f;
    const double *w = fz->w + k * fz->f;
    for (int j = 0; j < md->sy; j++) {
      double yj = 0.0;
      for (int a = 0; a < fz->f; a++) yj += w[a] * md->R[(long)c[a] * md->sy + j];
      double d = target(md, fz, k, j) - yj;
      e += d * d;
    }
    double yhat = 0.0;
    double sum =
        fdi_frm_compose(md->R, md->sy, md->ym, md->area ? md->ya : NULL, fz->f, c, w, NULL, &yhat);
    double d = sum > 1e-6 ? fz->y[k] - yhat : fz->y[k]; /* no support: no estimate */
    o += d * d;
  }
  *eps = e / fz->N, *rms = sqrt(o / fz->N);
}

static void history_row(FILE *h, int it, const frm_model *md, const fuzzy_data *fz) {
  if (!h) return;
  double eps, rms;
  errors(md, fz, &eps, &rms);
  fprintf(h, "%d,%.10g,%.10g\n", it, eps, rms);
}

static int fit_ls(frm_model *md, const fuzzy_data *fz, double ridge, int quiet) {
  long P = md->P;
  int sy = md->sy;
  double *A = calloc((size_t)(P * P), sizeof *A), *B = calloc((size_t)(P * sy), sizeof *B);
  if (!A || !B) {
    free(A), free(B);
    return fail("out of memory (%ld cells)", P);
  }
  for (long k = 0; k < fz->N; k++) {
    const int *c = fz->cell + k * fz->f;
    const double *w = fz->w + k * fz->f;
    for (int a = 0; a < fz->f; a++) {
      if (w[a] == 0.0) continue;
      for (int b = 0; b < fz->f; b++) A[(long)c[a] * P + c[b]] += w[a] * w[b];
      B[(long)c[a] * sy + fz->ylo[k]] += w[a] * (1.0 - fz->yw[k]);
      if (fz->yw[k] > 0.0) B[(long)c[a] * sy + fz->ylo[k] + 1] += w[a] * fz->yw[k];
    }
  }
  long unexcited = 0, first = -1;
  double trace = 0.0;
  for (long i = 0; i < P; i++) {
    trace += A[i * P + i];
    if (A[i * P + i] == 0.0 && unexcited++ == 0) first = i;
  }
  int rc = 0;
  if (unexcited && ridge <= 0.0) {
    rc = quiet ? 3
               : fail("the data do not excite %ld of the %ld cells of R (cell %ld first): least "
                      "squares needs them all; give --ridge, fewer sets, or --method rls",
                      unexcited, P, first);
  } else {
    double add = ridge * trace / P;
    for (long i = 0; i < P; i++) A[i * P + i] += add;
    lapack_int info =
        LAPACKE_dposv(LAPACK_ROW_MAJOR, 'U', (lapack_int)P, sy, A, (lapack_int)P, B, sy);
    if (info != 0)
      rc = quiet ? 3
                 : fail("sum X X^T is singular (LAPACK dposv: %d): the data do not excite the "
                        "model's modes; give --ridge or fewer sets",
                        (int)info);
    else
      memcpy(md->R, B, (size_t)(P * sy) * sizeof *B);
  }
  free(A), free(B);
  return rc;
}

static int fit_rls(frm_model *md, const fuzzy_data *fz, double gain, int passes, FILE *hist) {
  long P = md->P;
  int sy = md->sy;
  double *S = calloc((size_t)(P * P), sizeof *S), *Sx = malloc((size_t)P * sizeof *Sx);
  if (!S || !Sx) {
    free(S), free(Sx);
    return fail("out of memory (%ld cells)", P);
  }
  for (long i = 0; i < P; i++) S[i * P + i] = gain;
  memset(md->R, 0, (size_t)(P * sy) * sizeof *md->R);
  history_row(hist, 0, md, fz);
  for (int it = 1; it <= passes; it++) {
    for (long k = 0; k < fz->N; k++) {
      const int *c = fz->cell + k * fz->f;
      const double *w = fz->w + k * fz->f;
      double xSx = 0.0;
      for (long i = 0; i < P; i++) {
        double v = 0.0;
        for (int a = 0; a < fz->f; a++) v += S[i * P + c[a]] * w[a];
        Sx[i] = v;
      }
      for (int a = 0; a < fz->f; a++) xSx += w[a] * Sx[c[a]];
      double inv = 1.0 / (1.0 + xSx);
      for (long i = 0; i < P; i++) {
        if (Sx[i] == 0.0) continue;
        double si = Sx[i] * inv;
        double *row = S + i * P;
        for (long j = 0; j < P; j++) row[j] -= si * Sx[j];
      }
      /* R += S_new X e^T with S_new X = S X / (1 + X^T S X) */
      double e[FDI_FRM_MAX_SETS];
      for (int j = 0; j < sy; j++) {
        double yj = 0.0;
        for (int a = 0; a < fz->f; a++) yj += w[a] * md->R[(long)c[a] * sy + j];
        e[j] = target(md, fz, k, j) - yj;
      }
      for (long i = 0; i < P; i++) {
        if (Sx[i] == 0.0) continue;
        double g = Sx[i] * inv;
        for (int j = 0; j < sy; j++) md->R[i * sy + j] += g * e[j];
      }
    }
    history_row(hist, it, md, fz);
  }
  free(S), free(Sx);
  return 0;
}

static int fit_gradient(frm_model *md, const fuzzy_data *fz, double step, int iters, FILE *hist) {
  long P = md->P;
  int sy = md->sy;
  double *G = malloc((size_t)(P * sy) * sizeof *G), *prev = malloc((size_t)(P * sy) * sizeof *G);
  if (!G || !prev) {
    free(G), free(prev);
    return fail("out of memory (%ld cells)", P);
  }
  memset(md->R, 0, (size_t)(P * sy) * sizeof *md->R);
  double eps, rms, k = step;
  errors(md, fz, &eps, &rms);
  if (hist) fprintf(hist, "0,%.10g,%.10g\n", eps, rms);
  int decreases = 0;
  for (int it = 1; it <= iters; it++) {
    memset(G, 0, (size_t)(P * sy) * sizeof *G);
    for (long t = 0; t < fz->N; t++) { /* dJ/dR = -2/N sum X (Y - R^T X)^T */
      const int *c = fz->cell + t * fz->f;
      const double *w = fz->w + t * fz->f;
      for (int j = 0; j < sy; j++) {
        double yj = 0.0;
        for (int a = 0; a < fz->f; a++) yj += w[a] * md->R[(long)c[a] * sy + j];
        double e = target(md, fz, t, j) - yj;
        for (int a = 0; a < fz->f; a++) G[(long)c[a] * sy + j] -= 2.0 * w[a] * e / fz->N;
      }
    }
    memcpy(prev, md->R, (size_t)(P * sy) * sizeof *prev);
    for (long i = 0; i < P * sy; i++) md->R[i] -= k * G[i];
    double e2, r2;
    errors(md, fz, &e2, &r2);
    if (e2 < eps) {
      eps = e2, rms = r2;
      if (++decreases >= 2) k *= 2.0, decreases = 0;
    } else { /* undo, and a smaller step */
      memcpy(md->R, prev, (size_t)(P * sy) * sizeof *prev);
      k *= 0.5, decreases = 0;
    }
    if (hist) fprintf(hist, "%d,%.10g,%.10g\n", it, eps, rms);
  }
  free(G), free(prev);
  return 0;
}

/* One-step (sim = 0) or simulated (sim = 1) run of the model over ds: residual statistics. */
typedef struct {
  double rms, mean, sd;
  long n, unsupported;
} run_stats;

static run_stats run_model(const frm_model *md, const dataset *ds, int sim, double mu, double sigma,
                           double *inside) {
  double *yfb = malloc((size_t)ds->n * sizeof *yfb);
  const double *y = column(ds, 0);
  run_stats st = {0};
  double s1 = 0.0, s2 = 0.0;
  long in = 0;
  if (!yfb) return st;
  for (long t = 0; t < ds->n; t++) {
    yfb[t] = y[t];
    if (t < md->maxd) continue;
    double x[MAX_REG], w[FDI_FRM_MAX_FIRED], yhat = 0.0;
    int cell[FDI_FRM_MAX_FIRED], outside = 0;
    for (int i = 0; i < md->n; i++)
      x[i] = md->sig[i] ? column(ds, md->sig[i])[t - md->del[i]] : yfb[t - md->del[i]];
    int f = fdi_frm_fire(md->n, md->s, md->cores, md->off, x, cell, w, &outside);
    double sum =
        fdi_frm_compose(md->R, md->sy, md->ym, md->area ? md->ya : NULL, f, cell, w, NULL, &yhat);
    if (!(sum > 1e-6)) {
      st.unsupported++;
      continue; /* no estimate: the measurement stays in the regressor */
    }
    double r = y[t] - yhat;
    if (sim) yfb[t] = yhat;
    s1 += r, s2 += r * r, st.n++;
    if (fabs((r - mu) / (3.0 * sigma)) <= 1.0) in++;
  }
  free(yfb);
  if (st.n > 0) {
    st.mean = s1 / st.n;
    st.rms = sqrt(s2 / st.n);
    st.sd = st.n > 1 ? sqrt(fmax(s2 - s1 * s1 / st.n, 0.0) / (st.n - 1)) : 0.0;
  }
  if (inside) *inside = st.n ? 100.0 * in / st.n : 0.0;
  return st;
}

static int parse_regressor(frm_model *md, char *spec) {
  md->n = 0;
  for (char *tok = strtok(spec, ","); tok; tok = strtok(NULL, ",")) {
    char *colon = strchr(tok, ':'), *end;
    if (!colon || md->n == MAX_REG) return -1;
    int sig;
    if (tok[0] == 'y' && colon == tok + 1)
      sig = 0;
    else if (tok[0] == 'u') {
      sig = (int)strtol(tok + 1, &end, 10);
      if (end != colon || sig < 1 || sig > md->m) return -1;
    } else
      return -1;
    long d = strtol(colon + 1, &end, 10);
    if (*end || d < (sig ? 0 : 1) || d > MAX_DELAY) return -1;
    md->sig[md->n] = sig, md->del[md->n] = (int)d, md->n++;
  }
  return md->n ? 0 : -1;
}

/* A fitted model scored on validation data: the one-step RMS error, unsupported samples
 * counted at the output's full deviation (no estimate there). */
static double score(frm_model *md, const dataset *est, const dataset *val, const char *const *nm) {
  fuzzy_data fz = {0};
  double result = INFINITY;
  if (set_universes(md, est, nm) == 0 && fuzzify(md, est, &fz) == 0) {
    md->R = calloc((size_t)(md->P * md->sy), sizeof *md->R);
    if (md->R && fit_ls(md, &fz, 1e-6, 1) == 0) {
      run_stats st = run_model(md, val, 0, 0.0, 1.0, NULL);
      const double *y = column(val, 0);
      double m = 0.0, pen = 0.0;
      for (long k = 0; k < val->n; k++) m += y[k] / val->n;
      for (long k = 0; k < val->n; k++) pen += (y[k] - m) * (y[k] - m) / val->n;
      long all = st.n + st.unsupported;
      if (all > 0) result = sqrt((st.rms * st.rms * st.n + pen * st.unsupported) / all);
    }
    free(md->R);
    md->R = NULL;
  }
  fuzzy_free(&fz);
  return result;
}

/* Every subset of `avail` delays of size 1..kappa, as bit masks (delays up to 31). */
static int subsets(int lo, int hi, int kappa, unsigned *out, int cap) {
  int count = 0;
  for (unsigned mask = 1; mask < (1u << (hi - lo + 1)); mask++) {
    int bits = 0;
    for (unsigned m = mask; m; m &= m - 1) bits++;
    if (bits > kappa) continue;
    if (count == cap) return -1;
    out[count++] = mask << lo;
  }
  return count;
}

/* Section 2.3: kappa = 1, 2, .. until the best validation score stops improving. */
static int search(frm_model *best, const dataset *est, const dataset *val, int kmax, int du, int dy,
                  int sets, const char *const *nm) {
  enum { CAP = 4096 };
  static unsigned us[CAP], ys[CAP];
  double best_score = INFINITY;
  if (best->m != 1) return fail("--search handles one input");
  for (int kappa = 1; kappa <= kmax; kappa++) {
    int nu = subsets(0, du, kappa, us, CAP), ny = subsets(1, dy, kappa, ys, CAP);
    if (nu < 0 || ny < 0)
      return fail("kappa %d: more than %d delay subsets of one signal; lower --search or the "
                  "--max-delay options",
                  kappa, CAP);
    double kbest = INFINITY;
    frm_model kmodel = *best;
    long tried = 0;
    for (int a = 0; a < nu; a++)
      for (int b = 0; b < ny; b++) {
        frm_model md = *best;
        md.n = 0;
        for (int d = 0; d <= du; d++)
          if (us[a] >> d & 1u) md.sig[md.n] = 1, md.del[md.n] = d, md.n++;
        for (int d = 1; d <= dy; d++)
          if (ys[b] >> d & 1u) md.sig[md.n] = 0, md.del[md.n] = d, md.n++;
        if (md.n > MAX_REG) continue;
        for (int i = 0; i < md.n; i++) md.s[i] = sets;
        long cells = 1;
        for (int i = 0; i < md.n; i++) cells *= sets;
        if (cells > MAX_CELLS) continue;
        double sc = score(&md, est, val, nm);
        tried++;
        if (sc < kbest) kbest = sc, kmodel = md;
      }
    char desc[256];
    describe(&kmodel, desc, sizeof desc);
    fprintf(stderr, "fdi identify frm: kappa %d: %ld models, best %s, validation RMS %.6g\n", kappa,
            tried, desc, kbest);
    if (!(kbest < best_score)) break;
    best_score = kbest, *best = kmodel;
  }
  if (!isfinite(best_score)) return fail("no model of the search could be fitted");
  return 0;
}

static int read_set(dataset *ds, const char *path, const char *const *names, int n, double skip) {
  char err[512];
  ds->path = path;
  if (fdi_csv_read(path, names, n, skip, &ds->n, &ds->cols, err, sizeof err))
    return fail("%s", err);
  return 0;
}

typedef struct {
  const char *ycol, *ulist, *reg, *sets, *out, *val, *test, *hist;
  int sy, defuzz, method, iters, kmax, du, dy;
  double gain, step, ridge, skip;
} frm_opts;

static const char *const defuzz_names[] = {"cores", "area", NULL};
static const char *const method_names[] = {"ls", "rls", "gradient", NULL};

static const cli_option frm_options[] = {
    CLI_OPT("output", 'y', CLI_STRING, frm_opts, ycol, "COL", "the modelled output column"),
    CLI_OPT("inputs", 'u', CLI_STRING, frm_opts, ulist, "A,B,..",
            "input columns (1 to 8); u1 is the first"),
    CLI_OPT("regressor", 'r', CLI_STRING, frm_opts, reg, "LIST",
            "the regressor, e.g. u1:4,y:1,y:4 for u1(k-4), y(k-1), y(k-4)"),
    CLI_OPT("sets", 's', CLI_STRING, frm_opts, sets, "N[,N..]",
            "triangular sets per regressor (default 5)"),
    CLI_OPT("out-sets", 0, CLI_INT, frm_opts, sy, "N", "sets of the output (default 7)",
            .limits = FDI_HAS_MIN | FDI_HAS_MAX, .lo = 2, .hi = FDI_FRM_MAX_SETS,
            .wants = "an integer from 2 to 16"),
    CLI_OPT("defuzzification", 0, CLI_ENUM, frm_opts, defuzz, "D",
            "cores (default: the centroid over the cores) or area (the exact\n"
            "centroid of the output fuzzy set), as the block's parameter",
            .values = defuzz_names),
    CLI_OPT("method", 'M', CLI_ENUM, frm_opts, method, "M", "ls (default), rls (Jang) or gradient",
            .values = method_names),
    CLI_OPT("iterations", 0, CLI_INT, frm_opts, iters, "N",
            "rls passes over the data (default 5) or gradient steps (200)", .limits = FDI_HAS_MIN,
            .lo = 0),
    CLI_OPT("gain", 0, CLI_REAL, frm_opts, gain, "G", "rls: S_0 = G I (default 10)",
            .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .wants = "a positive number"),
    CLI_OPT("step", 0, CLI_REAL, frm_opts, step, "K", "gradient: the first step size (default 1)",
            .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .wants = "a positive number"),
    CLI_OPT("ridge", 0, CLI_REAL, frm_opts, ridge, "R",
            "ls: R times the mean diagonal added to it, for data that do not\n"
            "excite every cell (default 0: such data are refused)",
            .limits = FDI_HAS_MIN, .wants = "a number >= 0"),
    CLI_OPT("history", 0, CLI_STRING, frm_opts, hist, "FILE",
            "eps and the output's RMS error after every iteration, as CSV"),
    CLI_OPT("search", 0, CLI_INT, frm_opts, kmax, "KMAX",
            "structure search up to KMAX samples per signal (needs\n"
            "--validate; replaces --regressor)",
            .limits = FDI_HAS_MIN, .lo = 1, .wants = "a positive integer"),
    CLI_OPT("max-delay-u", 0, CLI_INT, frm_opts, du, "D", "search: input delays 0..D (default 8)",
            .limits = FDI_HAS_MIN | FDI_HAS_MAX, .lo = 0, .hi = 16,
            .wants = "an integer from 0 to 16"),
    CLI_OPT("max-delay-y", 0, CLI_INT, frm_opts, dy, "D", "search: output delays 1..D (default 4)",
            .limits = FDI_HAS_MIN | FDI_HAS_MAX, .lo = 1, .hi = 16,
            .wants = "an integer from 1 to 16"),
    CLI_OPT("skip", 0, CLI_REAL, frm_opts, skip, "S",
            "drop the first S seconds of every file (default 0)", .limits = FDI_HAS_MIN,
            .wants = "a number of seconds"),
    CLI_OPT("validate", 0, CLI_STRING, frm_opts, val, "FILE",
            "validation data: errors, and mu and sigma of the residual"),
    CLI_OPT("test", 0, CLI_STRING, frm_opts, test, "FILE", "test data: errors reported"),
    CLI_OPT("out", 'o', CLI_STRING, frm_opts, out, "FILE",
            "write the fragment here (default: standard output)"),
};

const cli_spec fdi_identify_frm_spec = {
    .name = "identify frm",
    .synopsis = "usage: fdi identify frm [options] --output COL --inputs COL,.. ESTIMATION.csv\n",
    .about = "Identifies a fuzzy relational model of COL (seed 001) and writes the parameters of "
             "an\n`frm` block as a config fragment to @include.\n",
    .options = frm_options,
    .n_options = FDI_COUNT(frm_options),
    .epilogue = "The report (errors, share of |RN| <= 1, the search's ranking) goes to standard "
                "error.\n",
    .min_args = 1,
    .max_args = 1,
    .column = 27,
};

static fdi_exit run_identify_frm(void *opts, char **args, int n_args);

fdi_exit fdi_identify_frm_main(int argc, char **argv) {
  frm_opts o = {.sy = 7, .iters = -1, .du = 8, .dy = 4, .gain = 10.0, .step = 1.0};
  return cli_main(&fdi_identify_frm_spec, argc, argv, &o, run_identify_frm);
}

static fdi_exit run_identify_frm(void *opts, char **args, int n_args) {
  frm_opts *o = opts;
  const char *estimation = args[0];
  (void)n_args;
  const cli_spec *spec = &fdi_identify_frm_spec;
  frm_model md = {.sy = o->sy, .area = o->defuzz == 1};
  const char *ycol = o->ycol, *out_path = o->out, *val = o->val, *test = o->test,
             *hist_path = o->hist;
  int method = o->method == 0   ? M_LS
               : o->method == 1 ? M_RLS
                                : M_GRADIENT,
      iters = o->iters, kmax = o->kmax, du = o->du, dy = o->dy;
  double gain = o->gain, step = o->step, ridge = o->ridge, skip = o->skip;
  char ulist[1024], sets_buf[1024], *sets = NULL, *reg = (char *)o->reg;
  if (!ycol || !o->ulist || (!reg && !kmax)) {
    cli_usage(spec, stderr);
    return FDI_EXIT_USAGE;
  }
  if (kmax && !val) return cli_fail(spec, FDI_EXIT_USAGE, "--search needs --validate");
  snprintf(ulist, sizeof ulist, "%s", o->ulist);
  if (o->sets) snprintf(sets_buf, sizeof sets_buf, "%s", o->sets), sets = sets_buf;
  const char *names[1 + MAX_INPUTS];
  names[0] = ycol;
  for (char *tok = strtok(ulist, ","); tok; tok = strtok(NULL, ",")) {
    if (md.m == MAX_INPUTS) return cli_fail(spec, FDI_EXIT_USAGE, "at most %d inputs", MAX_INPUTS);
    names[1 + md.m++] = tok;
  }
  if (reg && parse_regressor(&md, reg))
    return cli_fail(spec, FDI_EXIT_USAGE,
                    "--regressor is a list of y:D (D >= 1) and uI:D (I = 1..%d, D >= 0), at most "
                    "%d, delays up to %d; e.g. u1:4,y:1,y:4",
                    md.m, MAX_REG, MAX_DELAY);
  int nsets = 0, setv[MAX_REG];
  for (char *tok = sets ? strtok(sets, ",") : NULL; tok && nsets < MAX_REG; tok = strtok(NULL, ","))
    setv[nsets++] = atoi(tok);
  if (!sets) setv[nsets++] = 5;
  int bad = nsets != 1 && nsets != md.n;
  for (int i = 0; i < nsets; i++) bad |= setv[i] < 2 || setv[i] > FDI_FRM_MAX_SETS;
  if (bad)
    return cli_fail(spec, FDI_EXIT_USAGE, "--sets are 2..%d, one value or one per regressor",
                    FDI_FRM_MAX_SETS);
  for (int i = 0; i < md.n; i++) md.s[i] = setv[nsets == 1 ? 0 : i];
  if (iters < 0) iters = method == M_RLS ? 5 : 200;

  dataset est = {0}, vset = {0}, tset = {0};
  fuzzy_data fz = {0};
  FILE *hist = NULL;
  fdi_exit rc = read_set(&est, estimation, names, 1 + md.m, skip);
  if (!rc && val) rc = read_set(&vset, val, names, 1 + md.m, skip);
  if (!rc && test) rc = read_set(&tset, test, names, 1 + md.m, skip);
  if (!rc) {
    const double *y = column(&est, 0);
    long k = 1;
    while (k < est.n && y[k] == y[0]) k++;
    if (k >= est.n) rc = fail("%s: %s is constant: nothing to model", est.path, ycol);
  }
  for (int g = 1; !rc && g <= md.m; g++) {
    const double *u = column(&est, g);
    long k = 1;
    while (k < est.n && u[k] == u[0]) k++;
    if (k >= est.n)
      rc = fail("%s: %s is constant: it cannot be fuzzified (no excitation)", est.path, names[g]);
  }
  if (!rc) set_output_universe(&md, &est);
  if (!rc && kmax) rc = search(&md, &est, &vset, kmax, du, dy, setv[0], names);
  if (!rc) rc = set_universes(&md, &est, names);
  if (!rc) rc = fuzzify(&md, &est, &fz);
  if (!rc && fz.N < md.P)
    rc = fail("%s: %ld samples for %ld cells of R: too few to identify them; record longer or "
              "use fewer sets",
              est.path, fz.N, md.P);
  if (!rc && !(md.R = calloc((size_t)(md.P * md.sy), sizeof *md.R))) rc = fail("out of memory");
  if (!rc && hist_path && !(hist = fopen(hist_path, "w")))
    rc = fail("%s: %s", hist_path, strerror(errno));
  if (hist) fprintf(hist, "iteration,eps,rms\n");
  if (!rc) {
    if (method == M_LS) {
      rc = fit_ls(&md, &fz, ridge, 0);
      if (!rc) history_row(hist, 1, &md, &fz);
    } else if (method == M_RLS) {
      rc = fit_rls(&md, &fz, gain, iters, hist);
    } else {
      rc = fit_gradient(&md, &fz, step, iters, hist);
    }
  }
  if (hist) fclose(hist);
  for (long i = 0; !rc && i < md.P * md.sy; i++)
    if (!isfinite(md.R[i]))
      rc = fail("the fit gave a non-finite relation: the data do not suffice");
  if (!rc) {
    double eps, rms, inside = 0.0;
    errors(&md, &fz, &eps, &rms);
    const dataset *nominal = val ? &vset : &est;
    run_stats st = run_model(&md, nominal, 0, 0.0, 1.0, NULL);
    double mu = st.mean, sigma = st.sd > 0.0 ? st.sd : 1.0;
    FILE *f = NULL;
    if (st.n < 10)
      rc = fail("%s: %ld samples with an estimate: too few for the residual's mean and spread",
                nominal->path, st.n);
    else if (!(f = out_path ? fopen(out_path, "w") : stdout))
      rc = fail("%s: %s", out_path, strerror(errno));
    if (!rc) {
      char desc[256];
      describe(&md, desc, sizeof desc);
      const char *mname[] = {"least squares", "Jang's recursive least squares", "gradient"};
      fprintf(f, "# fuzzy relational model of %s: %s(k) = f{%s}\n", ycol, ycol, desc);
      fprintf(f, "# fdi identify frm: %s, %s, %ld cells x %d output sets; eps %.6g\n", est.path,
              mname[method], md.P, md.sy, eps);
      fprintf(stderr, "fdi identify frm: %s(k) = f{%s}: %ld cells, eps %.6g, one-step RMS %.6g\n",
              ycol, desc, md.P, eps, rms);
      const dataset *all[3] = {&est, val ? &vset : NULL, test ? &tset : NULL};
      const char *label[3] = {"estimation", "validation", "test"};
      for (int s = 0; s < 3; s++) {
        if (!all[s]) continue;
        run_stats one = run_model(&md, all[s], 0, mu, sigma, &inside);
        run_stats sim = run_model(&md, all[s], 1, mu, sigma, NULL);
        fprintf(f, "#   %-10s %s: RMS one step %.6g, simulation %.6g; |RN| <= 1 in %.2f %%\n",
                label[s], all[s]->path, one.rms, sim.rms, inside);
        fprintf(stderr,
                "fdi identify frm: %-10s RMS one step %.6g, simulation %.6g, |RN| <= 1 in "
                "%.2f %% of %ld samples%s\n",
                label[s], one.rms, sim.rms, inside, one.n,
                one.unsupported ? " (some without support)" : "");
      }
      fprintf(f,
              "# RN = (r - mu) / (3 sigma), mu and sigma of the one-step residual on the %s "
              "data\n",
              val ? "validation" : "estimation");
      double sig[MAX_REG], del[MAX_REG], sv[MAX_REG], total = 0;
      for (int i = 0; i < md.n; i++)
        sig[i] = md.sig[i], del[i] = md.del[i], sv[i] = md.s[i], total += md.s[i];
      fprintf(f, "inputs = %d;\n", md.m);
      fdi_cfg_write_array(f, "signals", sig, md.n, 16);
      fdi_cfg_write_array(f, "delays", del, md.n, 16);
      fdi_cfg_write_array(f, "sets", sv, md.n, 16);
      fdi_cfg_write_array(f, "centers", md.cores, (long)total, 8);
      fdi_cfg_write_array(f, "out_centers", md.yc, md.sy, 8);
      fprintf(f, "defuzzification = \"%s\";\n", md.area ? "area" : "cores");
      fdi_cfg_write_array(f, "relation", md.R, md.P * md.sy, md.sy);
      fprintf(f, "mu = %.17g;\nsigma = %.17g;\n", mu, sigma);
      if (out_path) fclose(f);
    }
  }
  fuzzy_free(&fz);
  free(md.R), free(est.cols), free(vset.cols), free(tset.cols);
  return rc;
}
