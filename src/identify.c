/*
 * identify.c - `fdi identify ts`: a Takagi-Sugeno model (the `ts` block) from recorded CSV, as
 * seed 002 section 4 does it:
 *
 *   1. regressors x(k) = [y(k-1..k-n), u_1(k-1..k-n), ..] and targets y(k) from the CSV columns;
 *   2. Gustafson-Kessel clustering of z = [x, y] (K clusters, fuzziness m), on standardised data:
 *        v_i = sum u_ik^m z_k / sum u_ik^m,   F_i = fuzzy covariance,
 *        d_ik^2 = det(F_i)^(1/d) (z_k - v_i)^T F_i^-1 (z_k - v_i),
 *        u_ik = 1 / sum_j (d_ik / d_jk)^(2/(m-1));
 *      F_i's eigenvalues are floored at 1e-10 of its largest (Babuska's conditioning), so a
 *      flat cluster does not make it singular;
 *   3. antecedents projected onto x: Gaussian (centre and fuzzy standard deviation per
 *      regressor) or inverse distance (centre and GK norm matrix of the x block);
 *   4. consequents by weighted least squares per rule, the weights the model's own normalised
 *      memberships (LAPACK dgelsd, rank-checked);
 *   5. the Predicted Per Cent Reconstruction Error of seed 002 table 6,
 *        PPCRE = 100 sum (y - yhat)^2 / sum (y - mean y)^2,
 *      one step ahead and in simulation (the model fed its own output), on estimation,
 *      validation and test files.
 *
 * The model is written as a config fragment (the parameters of a `ts` block) to @include.
 * Linear algebra by LAPACKE (Debian liblapacke-dev); this tool is offline, the block is not.
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <errno.h>
#include <getopt.h>
#include <lapacke.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/csv.h"
#include "cli.h"
#include "identify.h"

enum { MAX_INPUTS = 16, MAX_ORDER = 8, MAX_RULES = 32, AUTO_RULES = 10, AUTO_ORDER = 4 };

typedef struct {
  const char *path;
  long n;       /* rows */
  double *cols; /* (1 + m) x n: y then the inputs */
} dataset;

typedef struct {
  int m, n, K, p, d, gaussian, max_iter;
  double fuzz, skip;
  int fuzz_auto; /* fuzz not given: lowered from 2 while prototypes coincide */
  int K_auto;    /* --rules auto: K from 2 to AUTO_RULES by the Xie-Beni index */
  uint64_t seed;
  int refine;                   /* instrumental-variable refinement passes */
  int oe;                       /* output-error (Levenberg-Marquardt) iterations */
  double oe_ridge;              /* its pull towards the local least-squares consequents */
  int cluster_lags;             /* delays of each signal in the clustering space */
  int eiv;                      /* 0 plain WLS, 1 Frisch scheme, 2 known noise (--noise) */
  double noise[1 + MAX_INPUTS]; /* --noise: sigma of y and of each input, original units */
  double nz[1 + MAX_INPUTS];    /* per signal (y, then each input), refined per cluster */
  /* the model, in original units */
  double *v;     /* K x p antecedent centres */
  double *s;     /* K x p sigmas (gaussian) */
  double *A;     /* K x p x p norms (inverse distance) */
  double *theta; /* K x (p + 1) */
} model;

/* A refusal of the data or the arguments: "fdi identify: ..." on standard error, exit 3. */
#define fail(...) cli_fail(&fdi_identify_ts_spec, FDI_EXIT_CONFIG, __VA_ARGS__)

/* Reads the output and input columns of a CSV; drops rows before `skip` seconds. */
static fdi_exit read_csv(dataset *ds, const char *path, const char *ycol, char **ucol, int m,
                         double skip) {
  const char *names[1 + MAX_INPUTS];
  char err[512];
  names[0] = ycol;
  for (int j = 0; j < m; j++) names[1 + j] = ucol[j];
  ds->path = path;
  if (fdi_csv_read(path, names, 1 + m, skip, &ds->n, &ds->cols, err, sizeof err))
    return fail("%s", err);
  return 0;
}

/* Regressor of sample k (k >= n) into x[p]. */
static void regressor(const model *md, const dataset *ds, const double *yfeed, long k, double *x) {
  for (int g = 0; g <= md->m; g++)
    for (int j = 0; j < md->n; j++)
      x[g * md->n + j] = g == 0 ? yfeed[k - 1 - j] : ds->cols[g * ds->n + k - 1 - j];
}

/* ---- The model as the block computes it ------------------------------------------------------ */

static void memberships(const model *md, const double *x, double *mu) {
  const int K = md->K, p = md->p;
  if (md->gaussian) {
    double best = -INFINITY;
    for (int i = 0; i < K; i++) {
      double q = 0.0;
      for (int j = 0; j < p; j++) {
        double z = (x[j] - md->v[i * p + j]) / md->s[i * p + j];
        q += z * z;
      }
      mu[i] = -0.5 * q;
      if (mu[i] > best) best = mu[i];
    }
    double sum = 0.0;
    for (int i = 0; i < K; i++) sum += mu[i] = exp(mu[i] - best);
    for (int i = 0; i < K; i++) mu[i] /= sum;
    return;
  }
  double d2min = INFINITY, e = 1.0 / (md->fuzz - 1.0), sum = 0.0;
  for (int i = 0; i < K; i++) {
    const double *v = md->v + i * p, *A = md->A + (size_t)i * p * p;
    double d2 = 0.0;
    for (int a = 0; a < p; a++) {
      double row = 0.0;
      for (int b = 0; b < p; b++) row += A[a * p + b] * (x[b] - v[b]);
      d2 += (x[a] - v[a]) * row;
    }
    mu[i] = fmax(d2, 0.0);
    d2min = fmin(d2min, mu[i]);
  }
  for (int i = 0; i < K; i++) {
    mu[i] = d2min <= 0.0 ? (mu[i] <= 0.0) : pow(d2min / mu[i], e);
    sum += mu[i];
  }
  for (int i = 0; i < K; i++) mu[i] /= sum;
}

static double evaluate(const model *md, const double *x) {
  double mu[MAX_RULES], y = 0.0;
  memberships(md, x, mu);
  for (int i = 0; i < md->K; i++) {
    const double *th = md->theta + i * (md->p + 1);
    double yi = th[md->p];
    for (int j = 0; j < md->p; j++) yi += th[j] * x[j];
    y += mu[i] * yi;
  }
  return y;
}

/* PPCRE one step ahead (sim = 0) or in simulation (sim = 1), over samples n .. N-1. */
static double ppcre(const model *md, const dataset *ds, int sim) {
  const double *y = ds->cols;
  double *feed = malloc((size_t)ds->n * sizeof *feed), x[MAX_ORDER * (MAX_INPUTS + 1)];
  if (!feed) return NAN;
  memcpy(feed, y, (size_t)md->n * sizeof *feed);
  double mean = 0.0, se = 0.0, sy = 0.0;
  for (long k = md->n; k < ds->n; k++) mean += y[k];
  mean /= (double)(ds->n - md->n);
  for (long k = md->n; k < ds->n; k++) {
    regressor(md, ds, sim ? feed : y, k, x);
    double e = evaluate(md, x);
    feed[k] = isfinite(e) ? e : y[k];
    se += (y[k] - e) * (y[k] - e);
    sy += (y[k] - mean) * (y[k] - mean);
  }
  free(feed);
  return 100.0 * se / sy;
}

/* ---- Gustafson-Kessel ---------------------------------------------------------------------- */

static double rng_uniform(uint64_t *s) {
  *s += 0x9e3779b97f4a7c15u;
  uint64_t z = *s;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
  z ^= z >> 31;
  return ((double)(z >> 11) + 0.5) / 9007199254740992.0;
}

/* Eigen-decomposition of the symmetric d x d matrix F (overwritten by its eigenvectors, in
 * columns), eigenvalues in lam ascending, floored at 1e-10 of the largest. -1 when F has no
 * positive eigenvalue. */
static int eig_floor(double *F, double *lam, int d) {
  if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', d, F, d, lam)) return -1;
  if (!(lam[d - 1] > 0.0)) return -1;
  for (int j = 0; j < d; j++) lam[j] = fmax(lam[j], 1e-10 * lam[d - 1]);
  return 0;
}

/* Prototypes that coincide: the distance of v_i and v_j in the metric of their clusters' mean
 * covariance, d_ij^2 = (v_i - v_j)' ((F_i + F_j) / 2)^-1 (v_i - v_j). Below COINCIDE the two rules
 * cover the same region (their prototypes within a quarter of a standard deviation of their
 * clusters): warned, with the number of distinct regions (the groups of rules linked by such
 * pairs). Otherwise the closest pair is reported. */
#define COINCIDE 0.25
static int coinciding_prototypes(const double *V, const double *F, int K, int d, int quiet) {
  int group[MAX_RULES], pairs = 0;
  double closest = INFINITY;
  int ci = 0, cj = 0;
  double *S = malloc((size_t)d * d * sizeof *S);
  if (!S) return K; /* a check, not the identification: without memory it is skipped */
  for (int i = 0; i < K; i++) group[i] = i;
  for (int i = 0; i < K; i++)
    for (int j = i + 1; j < K; j++) {
      double x[MAX_ORDER * (MAX_INPUTS + 1) + 1], dv[MAX_ORDER * (MAX_INPUTS + 1) + 1];
      for (int a = 0; a < d * d; a++)
        S[a] = 0.5 * (F[(size_t)i * d * d + a] + F[(size_t)j * d * d + a]);
      for (int a = 0; a < d; a++) x[a] = dv[a] = V[i * d + a] - V[j * d + a];
      if (LAPACKE_dposv(LAPACK_ROW_MAJOR, 'U', d, 1, S, d, x, 1)) continue;
      double q = 0.0;
      for (int a = 0; a < d; a++) q += dv[a] * x[a];
      double dist = sqrt(fmax(q, 0.0));
      if (dist < closest) closest = dist, ci = i, cj = j;
      if (dist >= COINCIDE) continue;
      pairs++;
      if (!quiet)
        fprintf(
            stderr,
            "fdi identify: warning: rules %d and %d coincide: their prototypes are %.2f cluster "
            "standard deviations apart\n",
            i + 1, j + 1, dist);
      int gi = group[i], gj = group[j]; /* merge the two groups */
      for (int k = 0; k < K; k++)
        if (group[k] == gj) group[k] = gi;
    }
  free(S);
  int regions = 0;
  for (int i = 0; i < K; i++) regions += group[i] == i;
  if (quiet) return regions;
  if (pairs)
    fprintf(stderr,
            "fdi identify: warning: %d rules cover %d distinct regions: fewer rules "
            "(--rules %d) may do as well with fewer parameters\n",
            K, regions, regions);
  else if (K > 1)
    fprintf(stderr,
            "fdi identify: prototypes: the closest, rules %d and %d, %.2f cluster "
            "standard deviations apart\n",
            ci + 1, cj + 1, closest);
  return regions;
}

/* GK on the standardised data Z (N x d, row-major; d the clustered dimensions). Writes U (K x N),
 * the centres V (K x d) and the fuzzy covariances F (K x d x d). */
static int gk(const model *md, const double *Z, long N, int d, double *U, double *V, double *F) {
  const int K = md->K;
  /* Initial partition from k-means++ prototypes (seeded) and Euclidean distances: a random
   * partition would put every prototype at the grand mean, a fixed point of the iteration from
   * which it does not leave in many dimensions. */
  uint64_t rs = md->seed;
  double *D = malloc((size_t)N * sizeof *D);
  if (!D) return fail("out of memory");
  long first = (long)(rng_uniform(&rs) * (double)N);
  if (first >= N) first = N - 1;
  memcpy(V, Z + first * d, (size_t)d * sizeof *V);
  for (long k = 0; k < N; k++) D[k] = INFINITY;
  for (int i = 1; i <= K; i++) {
    double total = 0.0;
    for (long k = 0; k < N; k++) {
      double q = 0.0;
      for (int a = 0; a < d; a++)
        q += (Z[k * d + a] - V[(i - 1) * d + a]) * (Z[k * d + a] - V[(i - 1) * d + a]);
      D[k] = fmin(D[k], q);
      total += D[k];
    }
    if (i == K) break;
    double pick = rng_uniform(&rs) * total, acc = 0.0;
    long k = 0;
    for (; k < N - 1; k++) {
      acc += D[k];
      if (acc >= pick) break;
    }
    memcpy(V + i * d, Z + k * d, (size_t)d * sizeof *V);
  }
  free(D);
  for (long k = 0; k < N; k++) {
    double q[MAX_RULES], qmin = INFINITY, sum = 0.0;
    for (int i = 0; i < K; i++) {
      q[i] = 0.0;
      for (int a = 0; a < d; a++)
        q[i] += (Z[k * d + a] - V[i * d + a]) * (Z[k * d + a] - V[i * d + a]);
      q[i] = fmax(q[i], 1e-300);
      qmin = fmin(qmin, q[i]);
    }
    for (int i = 0; i < K; i++) sum += U[i * N + k] = pow(qmin / q[i], 1.0 / (md->fuzz - 1.0));
    for (int i = 0; i < K; i++) U[i * N + k] /= sum;
  }
  double *Q = malloc((size_t)d * d * sizeof *Q), *lam = malloc((size_t)d * sizeof *lam);
  double *D2 = malloc((size_t)K * N * sizeof *D2), *w = malloc((size_t)N * sizeof *w);
  double *proj = malloc((size_t)d * sizeof *proj);
  int rc = -1, it;
  if (!Q || !lam || !D2 || !w || !proj) goto out;
  for (it = 0; it < md->max_iter; it++) {
    for (int i = 0; i < K; i++) {
      double S = 0.0, *v = V + i * d, *Fi = F + (size_t)i * d * d;
      for (long k = 0; k < N; k++) S += w[k] = pow(U[i * N + k], md->fuzz);
      if (!(S > 1e-6 * (double)N / K)) {
        rc = fail("cluster %d of %d collapsed (total membership %.3g of %ld samples): fewer "
                  "rules (--rules) or more varied data",
                  i + 1, K, S, N);
        goto out;
      }
      for (int a = 0; a < d; a++) v[a] = 0.0;
      for (long k = 0; k < N; k++)
        for (int a = 0; a < d; a++) v[a] += w[k] * Z[k * d + a];
      for (int a = 0; a < d; a++) v[a] /= S;
      for (int a = 0; a < d * d; a++) Fi[a] = 0.0;
      for (long k = 0; k < N; k++) {
        for (int a = 0; a < d; a++) proj[a] = Z[k * d + a] - v[a];
        for (int a = 0; a < d; a++) {
          double wa = w[k] * proj[a];
          for (int b = a; b < d; b++) Fi[a * d + b] += wa * proj[b];
        }
      }
      for (int a = 0; a < d; a++)
        for (int b = a; b < d; b++) Fi[b * d + a] = Fi[a * d + b] /= S;
      memcpy(Q, Fi, (size_t)d * d * sizeof *Q);
      if (eig_floor(Q, lam, d)) {
        rc =
            fail("cluster %d of %d collapsed: its covariance has no positive eigenvalue", i + 1, K);
        goto out;
      }
      double logdet = 0.0;
      for (int a = 0; a < d; a++) logdet += log(lam[a]);
      double scale = exp(logdet / d);
      /* The sample's coordinates on the eigenvectors, t = Q' (z - v): the loop over a outside
       * lets the d sums run side by side, each still added in the order of a. */
      for (long k = 0; k < N; k++) {
        double t[MAX_ORDER * (MAX_INPUTS + 1) + 1], q = 0.0;
        for (int c = 0; c < d; c++) t[c] = 0.0;
        for (int a = 0; a < d; a++) {
          double dz = Z[k * d + a] - v[a];
          for (int c = 0; c < d; c++) t[c] += dz * Q[a * d + c];
        }
        for (int c = 0; c < d; c++) q += t[c] * t[c] / lam[c];
        D2[i * N + k] = fmax(scale * q, 1e-300);
      }
    }
    double change = 0.0, e = 1.0 / (md->fuzz - 1.0);
    for (long k = 0; k < N; k++) {
      double sum = 0.0, dmin = INFINITY;
      for (int i = 0; i < K; i++) dmin = fmin(dmin, D2[i * N + k]);
      for (int i = 0; i < K; i++) sum += w[i] = pow(dmin / D2[i * N + k], e);
      for (int i = 0; i < K; i++) {
        double u = w[i] / sum;
        change = fmax(change, fabs(u - U[i * N + k]));
        U[i * N + k] = u;
      }
    }
    if (change < 1e-5) break;
  }
  fprintf(stderr, "fdi identify: Gustafson-Kessel: %d clusters, %d iterations\n", K,
          it < md->max_iter ? it + 1 : it);
  rc = 0;
out:
  free(Q), free(lam), free(D2), free(w), free(proj);
  return rc;
}

/* ---- Errors in variables: the Frisch scheme (seed 002 eqs. 9-15) ----------------------------- */

/* Covariance of the standardised, centred data [y(k), y(k-1..k-q), u_g(k-1..k-q)] into S
 * (dq x dq, dq = 1 + q (m + 1)); isy[a] = 1 for the output's entries. */
static void frisch_cov(const model *md, const dataset *ds, int q, const double *mean,
                       const double *sd, double *S, int *isy) {
  const int dq = 1 + q * (md->m + 1);
  double *row = malloc((size_t)dq * sizeof *row), *mu = calloc((size_t)dq, sizeof *mu);
  long N = ds->n - q;
  for (int a = 0; a < dq * dq; a++) S[a] = 0.0;
  for (int pass = 0; pass < 2; pass++)
    for (long k = q; k < ds->n; k++) {
      for (int a = 0; a < dq; a++) {
        int g = a == 0 ? 0 : (a - 1) / q, lag = a == 0 ? 0 : 1 + (a - 1) % q;
        row[a] = (ds->cols[g * ds->n + k - lag] - mean[g]) / sd[g];
        isy[a] = g == 0;
      }
      if (pass == 0) {
        for (int a = 0; a < dq; a++) mu[a] += row[a] / (double)N;
        continue;
      }
      for (int a = 0; a < dq; a++)
        for (int b = 0; b < dq; b++) S[a * dq + b] += (row[a] - mu[a]) * (row[b] - mu[b]) / N;
    }
  free(row), free(mu);
}

/* Each signal's mean and standard deviation over the data (y, then the m inputs): the Frisch
 * schemes standardise every signal by its own spread. */
static void signal_moments(const dataset *ds, int m, double *mean, double *sd) {
  for (int g = 0; g <= m; g++) {
    double s1 = 0.0, s2 = 0.0;
    for (long k = 0; k < ds->n; k++) s1 += ds->cols[g * ds->n + k];
    mean[g] = s1 / ds->n;
    for (long k = 0; k < ds->n; k++)
      s2 += (ds->cols[g * ds->n + k] - mean[g]) * (ds->cols[g * ds->n + k] - mean[g]);
    sd[g] = sqrt(s2 / ds->n);
  }
}

/* The Frisch scheme's common noise point, reported: on the locus of (s_y, s_u) where Sigma_n -
 * diag(s_y I, s_u I) is singular (eq. 12), the point that leaves Sigma_{n+1} - diag(..) closest
 * to singular twice (the selection the seed describes after eq. 12), searched over the locus'
 * direction, one variance for all inputs (eq. 11). The compensation uses the per-signal
 * variances of frisch_per_signal. */
static int frisch(model *md, const dataset *ds) {
  const int m = md->m, n = md->n, d1 = 1 + n * (m + 1), d2 = 1 + (n + 1) * (m + 1);
  double mean[1 + MAX_INPUTS], sd[1 + MAX_INPUTS];
  signal_moments(ds, m, mean, sd);
  double *S1 = malloc((size_t)d1 * d1 * sizeof *S1), *S2 = malloc((size_t)d2 * d2 * sizeof *S2);
  double *M = malloc((size_t)d2 * d2 * sizeof *M), *ev = malloc((size_t)d2 * sizeof *ev);
  int *y1 = malloc((size_t)d2 * sizeof *y1), *y2 = malloc((size_t)d2 * sizeof *y2), rc = -1;
  if (!S1 || !S2 || !M || !ev || !y1 || !y2) goto out;
  frisch_cov(md, ds, n, mean, sd, S1, y1);
  frisch_cov(md, ds, n + 1, mean, sd, S2, y2);
  double best = INFINITY, nz_y = 0.0, nz_u = 0.0;
  enum { STEPS = 400 };
  for (int s = 1; s < STEPS; s++) {
    double phi = 0.5 * 3.14159265358979323846 * s / STEPS, c = cos(phi), sn = sin(phi);
    /* lambda = min eig of D^-1/2 S1 D^-1/2: the largest noise in this direction */
    for (int a = 0; a < d1; a++)
      for (int b = 0; b < d1; b++)
        M[a * d1 + b] = S1[a * d1 + b] / sqrt((y1[a] ? c : sn) * (y1[b] ? c : sn));
    if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'U', d1, M, d1, ev)) goto out;
    double lam = ev[0], sy = lam * c, su = lam * sn;
    if (!(lam > 0.0)) continue;
    for (int a = 0; a < d2; a++)
      for (int b = 0; b < d2; b++)
        M[a * d2 + b] = S2[a * d2 + b] - (a == b ? (y2[a] ? sy : su) : 0.0);
    if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'U', d2, M, d2, ev)) goto out;
    double crit = fabs(ev[0]) + fabs(ev[1]);
    if (crit < best) best = crit, nz_y = sy, nz_u = su;
  }
  if (!isfinite(best)) { /* noise-free data, say: the per-signal scheme still runs */
    fprintf(stderr,
            "fdi identify: %s: the common-noise Frisch search found no admissible point (no "
            "positive locus)\n",
            ds->path);
    rc = 0;
    goto out;
  }
  fprintf(stderr,
          "fdi identify: Frisch scheme: noise of the output %.2f %% of its standard deviation, "
          "of the inputs %.2f %%\n",
          100.0 * sqrt(nz_y), 100.0 * sqrt(nz_u));
  rc = 0;
out:
  free(S1), free(S2), free(M), free(ev), free(y1), free(y2);
  return rc;
}

/* The Frisch scheme with a noise variance per signal (seed 002 eq. 11 and Table 5: the noise is
 * common to all regions). In region i the noise-free relation theta_i = [1, -a, -b] makes the
 * covariance of psi = [y(k), x(k)] singular once its noise D is taken away, (Sigma^(i) - D)
 * theta_i = 0 (eq. 12), so that for each entry a of signal g(a):
 *   theta_ia s_g(a) = (Sigma^(i) theta_i)_a.
 * The double-singularity selection of the common-noise search leaves a flat valley when each
 * signal has its own variance (measured: two inputs at 5 and 15 % came out 0 and 14 %), so the
 * relation is taken from the extended equations instead: theta_i by instrumental variables,
 * the instruments the signals' delays n + 1 .. 2n (older than any noise in the regressor, as
 * the noise is white), weighted by the cluster's memberships. The entries of all clusters give
 * each s_g by least squares, weighted by the clusters' shares; a signal whose entries are all
 * near zero (the relation hardly involves it) is not determined, and said so. Signals
 * standardised by their own standard deviations; writes md->nz. */
static int frisch_per_signal(model *md, const dataset *ds, const double *U, long N) {
  const int m = md->m, n = md->n, K = md->K, G = m + 1, q = n * G, d1 = 1 + q;
  double mean[1 + MAX_INPUTS], sd[1 + MAX_INPUTS];
  signal_moments(ds, m, mean, sd);
  double *A = malloc((size_t)(q + 1) * (q + 1) * sizeof *A),
         *b = malloc((size_t)(q + 1) * sizeof *b);
  double *S = malloc((size_t)d1 * d1 * sizeof *S), *psi = malloc((size_t)d1 * sizeof *psi);
  double *mu = malloc((size_t)d1 * sizeof *mu), *z = malloc((size_t)(q + 1) * sizeof *z);
  lapack_int *ipiv = malloc((size_t)(q + 1) * sizeof *ipiv);
  double num[1 + MAX_INPUTS] = {0}, den[1 + MAX_INPUTS] = {0};
  int grp[MAX_ORDER * (MAX_INPUTS + 1) + 1], rc = -1;
  if (!A || !b || !S || !psi || !mu || !z || !ipiv) {
    fail("out of memory");
    goto out;
  }
  for (int a = 0; a < d1; a++) grp[a] = a == 0 ? 0 : (a - 1) / n;
    /* psi(k) = [y(k), y(k-1..k-n), u_1(k-1..k-n), ..]; z(k) the same signals at k-n-1 .. k-2n */
#define SIG(g, row) ((ds->cols[(g)*ds->n + (row)] - mean[g]) / sd[g])
  for (int i = 0; i < K; i++) {
    double wsum = 0.0;
    for (int a = 0; a < (q + 1) * (q + 1); a++) A[a] = 0.0;
    for (int a = 0; a <= q; a++) b[a] = 0.0;
    for (int a = 0; a < d1; a++) mu[a] = 0.0;
    for (int a = 0; a < d1 * d1; a++) S[a] = 0.0;
    for (int pass = 0; pass < 2; pass++) {
      for (long k = n; k < N; k++) { /* sample k of U is data row k + n, row - 2n >= 0 */
        long row = k + n;
        double w = U[(size_t)i * N + k];
        psi[0] = SIG(0, row);
        for (int a = 1; a < d1; a++) psi[a] = SIG(grp[a], row - 1 - (a - 1) % n);
        if (pass == 0) {
          for (int a = 0; a < q; a++) z[a] = SIG(a / n, row - n - 1 - a % n);
          z[q] = 1.0;
          for (int a = 0; a <= q; a++) {
            b[a] += w * z[a] * psi[0];
            for (int c = 0; c < q; c++) A[a * (q + 1) + c] += w * z[a] * psi[1 + c];
            A[a * (q + 1) + q] += w * z[a];
          }
          for (int a = 0; a < d1; a++) mu[a] += w * psi[a];
          wsum += w;
        } else {
          for (int a = 0; a < d1; a++)
            for (int c = 0; c < d1; c++)
              S[a * d1 + c] += w * (psi[a] - mu[a]) * (psi[c] - mu[c]) / wsum;
        }
      }
      if (pass == 0)
        for (int a = 0; a < d1; a++) mu[a] /= wsum;
    }
    if (!(wsum > (double)(q + 1))) continue; /* a cluster with too little data says nothing */
    if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, q + 1, 1, A, q + 1, ipiv, b, 1)) continue;
    double th[MAX_ORDER * (MAX_INPUTS + 1) + 1], share = wsum / (double)(N - n);
    th[0] = 1.0;
    for (int a = 0; a < q; a++) th[1 + a] = -b[a];
    for (int a = 0; a < d1; a++) {
      double v = 0.0;
      for (int c = 0; c < d1; c++) v += S[a * d1 + c] * th[c];
      num[grp[a]] += share * th[a] * v, den[grp[a]] += share * th[a] * th[a];
    }
  }
#undef SIG
  double top = 0.0;
  for (int g = 0; g < G; g++) top = fmax(top, den[g]);
  if (!(top > 0.0)) {
    fail("%s: the Frisch scheme per signal: no cluster gave a relation", ds->path);
    goto out;
  }
  fprintf(stderr,
          "fdi identify: Frisch scheme per signal (%d clusters), noise in %% of each signal's "
          "standard deviation:",
          K);
  for (int g = 0; g < G; g++) {
    double v = den[g] > 0.0 ? num[g] / den[g] : 0.0;
    md->nz[g] = fmax(v, 0.0);
    char label[32] = "output";
    if (g) snprintf(label, sizeof label, "input %d", g);
    fprintf(stderr, "%s %s %.2f%s", g ? "," : "", label, 100.0 * sqrt(md->nz[g]),
            v < 0.0               ? " (negative variance: taken as 0)"
            : den[g] < 1e-6 * top ? " (not determined)"
                                  : "");
  }
  fputc('\n', stderr);
  rc = 0;
out:
  free(A), free(b), free(S), free(psi), free(mu), free(z), free(ipiv);
  return rc;
}

/* ---- The whole identification -------------------------------------------------------------- */

/* ---- Output-error refinement: Levenberg-Marquardt on the simulation error ------------------- */

/* Simulates the model over ds (fed its own output) into yhat, and, when S is given, the
 * sensitivities of yhat(k) to the consequents theta into J (rows n .. N-1, K (p + 1) columns):
 *   S(k) = mu(k) (x) phi(k) + sum_j a_j(k) S(k - j),   a_j(k) = sum_i mu_i(k) theta_i[j],
 * the memberships held at their values (their own dependence on the fed-back output is left
 * out: a Gauss-Newton direction, checked by the step's acceptance). Returns the sum of squared
 * errors, or INFINITY when the simulation leaves the finite numbers. */
static double simulate_oe(const model *md, const dataset *ds, double *yhat, double *JtJ,
                          double *Jte) {
  const int K = md->K, p = md->p, n = md->n, P = K * (p + 1);
  double x[MAX_ORDER * (MAX_INPUTS + 1)], mu[MAX_RULES], sse = 0.0;
  double *S = JtJ ? calloc((size_t)(n + 1) * P, sizeof *S) : NULL; /* ring of n + 1 rows */
  if (JtJ && !S) return INFINITY;
  if (JtJ) {
    for (int a = 0; a < P * P; a++) JtJ[a] = 0.0;
    for (int a = 0; a < P; a++) Jte[a] = 0.0;
  }
  memcpy(yhat, ds->cols, (size_t)n * sizeof *yhat);
  for (long k = n; k < ds->n; k++) {
    regressor(md, ds, yhat, k, x);
    memberships(md, x, mu);
    double y = 0.0;
    for (int i = 0; i < K; i++) {
      const double *th = md->theta + i * (p + 1);
      double yi = th[p];
      for (int j = 0; j < p; j++) yi += th[j] * x[j];
      y += mu[i] * yi;
    }
    if (!isfinite(y) || fabs(y) > 1e12) {
      free(S);
      return INFINITY;
    }
    yhat[k] = y;
    double e = ds->cols[k] - y;
    sse += e * e;
    if (!JtJ) continue;
    double *row = S + (k % (n + 1)) * P;
    for (int i = 0; i < K; i++) {
      for (int j = 0; j < p; j++) row[i * (p + 1) + j] = mu[i] * x[j];
      row[i * (p + 1) + p] = mu[i];
    }
    for (int lag = 1; lag <= n && k - lag >= n; lag++) {
      double a = 0.0;
      for (int i = 0; i < K; i++) a += mu[i] * md->theta[i * (p + 1) + lag - 1];
      const double *prev = S + ((k - lag) % (n + 1)) * P;
      for (int c = 0; c < P; c++) row[c] += a * prev[c];
    }
    for (int a = 0; a < P; a++) {
      if (row[a] == 0.0) continue;
      Jte[a] += row[a] * e;
      for (int b = a; b < P; b++) JtJ[a * P + b] += row[a] * row[b];
    }
  }
  free(S);
  return sse;
}

/* Levenberg-Marquardt on the consequents: each step solves (J'J + lambda diag J'J) d = J'e and is
 * kept only when the simulation error falls, so the result is never worse than the start. */
static int refine_oe(model *md, const dataset *ds, int iterations) {
  const int P = md->K * (md->p + 1);
  double *theta0 = malloc((size_t)P * sizeof *theta0), *W = malloc((size_t)P * sizeof *W);
  if (!theta0 || !W) {
    free(theta0), free(W);
    return fail("out of memory");
  }
  memcpy(theta0, md->theta, (size_t)P * sizeof *theta0);
  double *JtJ = malloc((size_t)P * P * sizeof *JtJ), *Jte = malloc((size_t)P * sizeof *Jte);
  double *A = malloc((size_t)P * P * sizeof *A), *d = malloc((size_t)P * sizeof *d);
  double *keep = malloc((size_t)P * sizeof *keep), *yhat = malloc((size_t)ds->n * sizeof *yhat);
  int rc = -1;
  if (!JtJ || !Jte || !A || !d || !keep || !yhat) goto out;
  double sse = simulate_oe(md, ds, yhat, JtJ, Jte), lambda = 1e-3;
  if (!isfinite(sse)) {
    fail("the model to refine is unstable in simulation");
    goto out;
  }
  /* Ridge towards the local least-squares consequents, weighted by each parameter's own
   * curvature: the global fit may not trade the local models' meaning (and stability) for a
   * cancellation between rules. J(theta) = sse + ridge sum W_a (theta_a - theta0_a)^2. */
  for (int a = 0; a < P; a++) W[a] = md->oe_ridge * fmax(JtJ[a * P + a], 1e-300);
  double cost = sse;
  for (int it = 0; it < iterations && lambda < 1e12; it++) {
    memcpy(keep, md->theta, (size_t)P * sizeof *keep);
    for (int a = 0; a < P; a++)
      for (int b = 0; b < P; b++) A[a * P + b] = a <= b ? JtJ[a * P + b] : JtJ[b * P + a];
    for (int a = 0; a < P; a++) {
      A[a * P + a] += lambda * fmax(JtJ[a * P + a], 1e-300) + W[a];
      d[a] = Jte[a] - W[a] * (md->theta[a] - theta0[a]);
    }
    if (LAPACKE_dposv(LAPACK_ROW_MAJOR, 'U', P, 1, A, P, d, 1)) {
      lambda *= 10.0;
      continue;
    }
    for (int a = 0; a < P; a++) md->theta[a] += d[a];
    double trial = simulate_oe(md, ds, yhat, NULL, NULL);
    for (int a = 0; a < P; a++)
      trial += W[a] * (md->theta[a] - theta0[a]) * (md->theta[a] - theta0[a]);
    if (trial < cost) {
      cost = trial;
      sse = simulate_oe(md, ds, yhat, JtJ, Jte);
      lambda = fmax(lambda / 3.0, 1e-9);
      fprintf(stderr, "fdi identify: output error %d: simulation PPCRE %.4f %% (lambda %.2g)\n",
              it + 1, ppcre(md, ds, 1), lambda);
    } else {
      memcpy(md->theta, keep, (size_t)P * sizeof *keep);
      lambda *= 10.0;
    }
  }
  rc = 0;
out:
  free(JtJ), free(Jte), free(A), free(d), free(keep), free(yhat), free(theta0), free(W);
  return rc;
}

/* Section 6.1's "optimal number of clusters" from the data: GK for K = 2 .. AUTO_RULES at the
 * fuzziness given (2 by default), each partition scored by Bezdek's partition coefficient PC =
 * sum u^2 / N and entropy PE = -sum u ln u / N (printed) and the Xie-Beni index
 *   XB = sum_i sum_k u_ik^m |z_k - v_i|^2 / (N min_{i != j} |v_i - v_j|^2),
 * compactness over separation on the standardised clustering space (chosen: the least). Two
 * coinciding prototypes make the separation 0 and XB large: such a K is not chosen. Returns K,
 * -1 when a clustering failed (the message printed). */
static int choose_clusters(model *md, const double *Zc, long N, int dc, double *U, double *V,
                           double *F) {
  int best = -1;
  double best_xb = INFINITY;
  fprintf(stderr,
          "fdi identify: clusters from the data (fuzziness %g):\n"
          "fdi identify:   K   partition coefficient   partition entropy   Xie-Beni   "
          "distinct regions\n",
          md->fuzz);
  for (int K = 2; K <= AUTO_RULES; K++) {
    md->K = K;
    if (gk(md, Zc, N, dc, U, V, F)) return -1;
    double pc = 0.0, pe = 0.0, jm = 0.0, sep = INFINITY;
    for (int i = 0; i < K; i++)
      for (long k = 0; k < N; k++) {
        double u = U[i * N + k], q = 0.0;
        for (int a = 0; a < dc; a++)
          q += (Zc[k * dc + a] - V[i * dc + a]) * (Zc[k * dc + a] - V[i * dc + a]);
        pc += u * u, pe -= u > 0.0 ? u * log(u) : 0.0, jm += pow(u, md->fuzz) * q;
      }
    for (int i = 0; i < K; i++)
      for (int j = i + 1; j < K; j++) {
        double q = 0.0;
        for (int a = 0; a < dc; a++)
          q += (V[i * dc + a] - V[j * dc + a]) * (V[i * dc + a] - V[j * dc + a]);
        sep = fmin(sep, q);
      }
    double xb = jm / ((double)N * fmax(sep, 1e-300));
    int regions = coinciding_prototypes(V, F, K, dc, 1);
    fprintf(stderr, "fdi identify:  %2d   %21.4f   %17.4f   %8.4g   %16d\n", K, pc / (double)N,
            pe / (double)N, xb, regions);
    if (xb < best_xb) best_xb = xb, best = K;
  }
  fprintf(stderr, "fdi identify: %d clusters (the least Xie-Beni index)\n", best);
  return best;
}

static fdi_exit identify(model *md, const dataset *ds) {
  const int p = md->p, d = md->d;
  int K = md->K_auto ? AUTO_RULES : md->K; /* the arrays' size; K chosen below when auto */
  const int fewest = md->K_auto ? 2 : K;   /* rules the data must support */
  long N = ds->n - md->n;
  if (N < 10L * fewest * (p + 1))
    return fail("%s: %ld usable samples; %d rules of %d parameters need at least %ld (10 per "
                "parameter)",
                ds->path, N, fewest, p + 1, 10L * fewest * (p + 1));
  double *Z = malloc((size_t)N * d * sizeof *Z), *U = malloc((size_t)K * N * sizeof *U);
  double *V = malloc((size_t)K * d * sizeof *V), *F = malloc((size_t)K * d * d * sizeof *F);
  double *mean = calloc((size_t)d, sizeof *mean), *sd = calloc((size_t)d, sizeof *sd);
  double *X = malloc((size_t)N * (p + 1) * sizeof *X), *rhs = malloc((size_t)N * sizeof *rhs);
  double *MU = malloc((size_t)N * K * sizeof *MU), *sv = malloc((size_t)(p + 1) * sizeof *sv);
  int rc = 3;
  if (!Z || !U || !V || !F || !mean || !sd || !X || !rhs || !MU || !sv) {
    fail("out of memory");
    goto out;
  }
  for (long k = 0; k < N; k++) {
    regressor(md, ds, ds->cols, k + md->n, Z + k * d);
    Z[k * d + p] = ds->cols[k + md->n];
  }
  for (int a = 0; a < d; a++) {
    for (long k = 0; k < N; k++) mean[a] += Z[k * d + a];
    mean[a] /= (double)N;
    for (long k = 0; k < N; k++) sd[a] += (Z[k * d + a] - mean[a]) * (Z[k * d + a] - mean[a]);
    sd[a] = sqrt(sd[a] / (double)N);
    if (!(sd[a] > 1e-12 * fmax(fabs(mean[a]), 1.0))) {
      int g = a / md->n;
      fail("%s: %s is constant over the data: it does not excite the model (drop it)", ds->path,
           a == p   ? "the output"
           : g == 0 ? "the output's lag"
                    : "an input");
      goto out;
    }
  }
  for (long k = 0; k < N; k++)
    for (int a = 0; a < d; a++) Z[k * d + a] = (Z[k * d + a] - mean[a]) / sd[a];
  if (md->eiv == 1 && frisch(md, ds)) goto out;
  /* Clustering space: the output and the first `cluster_lags` delays of each signal (all of them
   * when cluster_lags >= n). The other delays of a signal are nearly copies of the first; in
   * GK's adaptive norm their differences (mostly noise) would dominate the distances and pull
   * every prototype to the grand mean. Antecedents are then defined on the clustered delays. */
  int cl[MAX_ORDER * (MAX_INPUTS + 1) + 1], dc = 0;
  for (int a = 0; a < p; a++) cl[a] = a % md->n < md->cluster_lags ? dc++ : -1;
  cl[p] = dc++;
  double *Zc = malloc((size_t)N * dc * sizeof *Zc);
  if (!Zc) {
    fail("out of memory");
    goto out;
  }
  for (long k = 0; k < N; k++)
    for (int a = 0; a <= p; a++)
      if (cl[a] >= 0) Zc[k * dc + cl[a]] = Z[k * d + a];
  /* Coinciding prototypes are a fixed point of a too fuzzy partition: at m = 2 two prototypes
   * of these data settle on one working point, whatever the seed, and split it without
   * separating (Yu, Cheng and Huang 2004, IEEE TSMC-B 34(1): above a bound set by the data's
   * spread, coincident prototypes are stable). Unless --fuzziness was given, m is lowered step
   * by step until the K prototypes are distinct. */
  static const double lower[] = {1.8, 1.6, 1.5, 1.4, 1.3, 1.2};
  if (md->K_auto) {
    int best = choose_clusters(md, Zc, N, dc, U, V, F);
    if (best < 0) {
      free(Zc);
      goto out;
    }
    K = md->K = best;
    md->K_auto = 0;
  }
  int gk_rc = gk(md, Zc, N, dc, U, V, F),
      regions = gk_rc ? 0 : coinciding_prototypes(V, F, K, dc, 1);
  for (size_t t = 0; !gk_rc && md->fuzz_auto && regions < K && t < FDI_COUNT(lower); t++) {
    if (lower[t] >= md->fuzz) continue;
    fprintf(stderr, "fdi identify: fuzziness %g: %d rules cover %d distinct regions; trying %g\n",
            md->fuzz, K, regions, lower[t]);
    md->fuzz = lower[t];
    gk_rc = gk(md, Zc, N, dc, U, V, F);
    if (!gk_rc) regions = coinciding_prototypes(V, F, K, dc, 1);
  }
  free(Zc);
  if (gk_rc) goto out;
  if (md->fuzz_auto) fprintf(stderr, "fdi identify: fuzziness %g\n", md->fuzz);
  coinciding_prototypes(V, F, K, dc, 0);
  if (md->eiv == 1 && frisch_per_signal(md, ds, U, N)) goto out; /* the message printed */
  /* Antecedents in x, original units; an unclustered delay gets a spread so wide (1e30 of its
   * standard deviation) that it does not act on the membership. */
  for (int i = 0; i < K; i++) {
    const double *Fc = F + (size_t)i * dc * dc;
    for (int a = 0; a < p; a++) {
      int c = cl[a];
      md->v[i * p + a] = mean[a] + (c >= 0 ? sd[a] * V[i * dc + c] : 0.0);
      md->s[i * p + a] = sd[a] * (c >= 0 ? sqrt(fmax(Fc[c * dc + c], 1e-12)) : 1e30);
    }
    if (!md->gaussian) {
      /* GK norm of the clustered delays, det(F_x)^(1/q) F_x^-1 in original units (F_x scaled
       * by sd on both sides), on them; zero for the other delays (no weight). */
      int ix[MAX_ORDER * (MAX_INPUTS + 1)], q = 0;
      for (int a = 0; a < p; a++)
        if (cl[a] >= 0) ix[q++] = a;
      double *Q = malloc((size_t)q * q * sizeof *Q), lam[MAX_ORDER * (MAX_INPUTS + 1)];
      if (!Q) goto out;
      for (int a = 0; a < q; a++)
        for (int b = 0; b < q; b++)
          Q[a * q + b] = Fc[cl[ix[a]] * dc + cl[ix[b]]] * sd[ix[a]] * sd[ix[b]];
      if (eig_floor(Q, lam, q)) {
        free(Q);
        fail("cluster %d: its regressor covariance has no positive eigenvalue", i + 1);
        goto out;
      }
      double logdet = 0.0;
      for (int a = 0; a < q; a++) logdet += log(lam[a]);
      double scale = exp(logdet / q);
      double *A = md->A + (size_t)i * p * p;
      for (int a = 0; a < p * p; a++) A[a] = 0.0;
      for (int a = 0; a < q; a++)
        for (int b = 0; b < q; b++) {
          double t = 0.0;
          for (int c = 0; c < q; c++) t += Q[a * q + c] * Q[b * q + c] / lam[c];
          A[ix[a] * p + ix[b]] = scale * t;
        }
      free(Q);
    }
  }
  /* Output-error refinement (--refine R): the consequents are fitted again with the model's
   * own simulated output in place of the measured y in the regressor, so that the regressor
   * carries no measurement noise (the bias that makes a one-step fit drift in simulation);
   * kept while the simulation error on the estimation data falls. */
  double *feed = malloc((size_t)ds->n * sizeof *feed), *ZI = malloc((size_t)N * p * sizeof *ZI);
  double *best_theta = malloc((size_t)K * (p + 1) * sizeof *best_theta), best_sim = INFINITY;
  if (!feed || !best_theta || !ZI) {
    free(feed), free(best_theta), free(ZI);
    fail("out of memory");
    goto out;
  }
  for (int pass = 0; pass <= md->refine; pass++) {
    if (pass > 0) {
      memcpy(feed, ds->cols, (size_t)md->n * sizeof *feed);
      double xs[MAX_ORDER * (MAX_INPUTS + 1)];
      int ok = 1;
      for (long k = md->n; k < ds->n && ok; k++) {
        regressor(md, ds, feed, k, xs);
        feed[k] = evaluate(md, xs);
        ok = isfinite(feed[k]);
      }
      if (!ok) break;
      for (long k = 0; k < N; k++) {
        regressor(md, ds, feed, k + md->n, xs);
        for (int a = 0; a < p; a++) ZI[k * p + a] = (xs[a] - mean[a]) / sd[a];
      }
    }
    /* Consequents: weighted least squares per rule on standardised regressors, the weights the
     * model's normalised memberships. */
    double x[MAX_ORDER * (MAX_INPUTS + 1)];
    for (long k = 0; k < N; k++) {
      for (int a = 0; a < p; a++) x[a] = mean[a] + sd[a] * Z[k * d + a];
      memberships(md, x, MU + k * K);
    }
    for (int i = 0; i < K; i++) {
      double wsum = 0.0;
      for (long k = 0; k < N; k++) {
        double sw = sqrt(MU[k * K + i]);
        wsum += MU[k * K + i];
        for (int a = 0; a < p; a++) X[k * (p + 1) + a] = sw * Z[k * d + a];
        X[k * (p + 1) + p] = sw;
        rhs[k] = sw * ds->cols[k + md->n];
      }
      if (!(wsum > (double)(p + 1))) {
        fail("rule %d: total membership %.3g over the data, fewer than its %d parameters: "
             "fewer rules (--rules)",
             i + 1, wsum, p + 1);
        goto out;
      }
      if (pass > 0 || md->eiv) {
        /* Normal equations G theta = c: with instrumental variables (pass > 0) the simulated
         * regressor is the instrument, uncorrelated with the measurement noise; bias-compensated
         * (eq. 15 with the noise known) each regressor's noise variance, weighted by the rule's
         * total membership, leaves the diagonal. */
        double *G = malloc((size_t)(p + 1) * (p + 1) * sizeof *G),
               c2[MAX_ORDER * (MAX_INPUTS + 1) + 1];
        lapack_int ipiv[MAX_ORDER * (MAX_INPUTS + 1) + 1];
        if (!G) goto out;
        for (int a = 0; a <= p; a++) {
          c2[a] = 0.0;
          for (int b = 0; b <= p; b++) G[a * (p + 1) + b] = 0.0;
        }
        for (long k = 0; k < N; k++) {
          const double *r = X + k * (p + 1);
          double sw = sqrt(MU[k * K + i]);
          for (int a = 0; a <= p; a++) {
            double za = pass == 0 ? r[a] : a < p ? sw * ZI[k * p + a] : sw;
            c2[a] += za * rhs[k];
            for (int b = 0; b <= p; b++) G[a * (p + 1) + b] += za * r[b];
          }
        }
        for (int a = 0; pass == 0 && a < p; a++) {
          int g = a / md->n;
          double nz = md->eiv == 1 ? md->nz[g] : md->noise[g] * md->noise[g] / (sd[a] * sd[a]);
          G[a * (p + 1) + a] -= wsum * nz;
        }
        lapack_int info = LAPACKE_dgesv(LAPACK_ROW_MAJOR, p + 1, 1, G, p + 1, ipiv, c2, 1);
        free(G);
        if (info && pass > 0) break;
        if (info) {
          fail("rule %d: singular fit after the noise compensation: lower --order or fewer "
               "--rules",
               i + 1);
          goto out;
        }
        for (int a = 0; a <= p; a++) rhs[a] = c2[a];
      } else {
        lapack_int rank;
        if (LAPACKE_dgelsd(LAPACK_ROW_MAJOR, (lapack_int)N, p + 1, 1, X, p + 1, rhs, 1, sv, 1e-10,
                           &rank)) {
          fail("rule %d: the least-squares solver failed", i + 1);
          goto out;
        }
        if (rank < p + 1) {
          fail("rule %d: singular fit (rank %d of %d): the data do not excite its regressors; "
               "lower --order, fewer --rules or richer data",
               i + 1, (int)rank, p + 1);
          goto out;
        }
      }
      /* back to original units: y = sum a_s (x - mean) / sd + b_s */
      double *th = md->theta + i * (p + 1), b = rhs[p];
      for (int a = 0; a < p; a++) {
        th[a] = rhs[a] / sd[a];
        b -= th[a] * mean[a];
      }
      th[p] = b;
    }

    double sim = ppcre(md, ds, 1);
    fprintf(stderr, "fdi identify: pass %d: PPCRE on the estimation data, simulation %.4f %%\n",
            pass, sim);
    if (!(sim < best_sim)) {
      memcpy(md->theta, best_theta, (size_t)K * (p + 1) * sizeof *best_theta);
      break;
    }
    best_sim = sim;
    memcpy(best_theta, md->theta, (size_t)K * (p + 1) * sizeof *best_theta);
  }
  free(feed), free(best_theta), free(ZI);
  if (md->oe > 0 && refine_oe(md, ds, md->oe)) goto out;
  rc = 0;
out:
  free(Z), free(U), free(V), free(F), free(mean), free(sd), free(X), free(rhs), free(MU), free(sv);
  return rc;
}

typedef struct {
  const char *ycol, *ulist, *out, *val, *test, *noise;
  int n, K, membership, max_iter, refine, oe, cluster_lags, frisch;
  double fuzz, skip, ridge;
  uint64_t seed;
} ts_opts;

static const char *const membership_names[] = {"gaussian", "inverse_distance", NULL};

#define INT_FROM(lo_) .limits = FDI_HAS_MIN, .lo = lo_
static const cli_option ts_options[] = {
    CLI_OPT("output", 'y', CLI_STRING, ts_opts, ycol, "COL", "the modelled output column"),
    CLI_OPT("inputs", 'u', CLI_STRING, ts_opts, ulist, "A,B,..", "input columns (1 to 16)"),
    CLI_OPT("order", 'n', CLI_INT, ts_opts, n, "N|auto",
            "delays of the output and of each input (default 3); auto: the\n"
            "order of 1 to 4 that simulates the validation data best\n(needs --validate)",
            .limits = FDI_HAS_MIN | FDI_HAS_MAX, .lo = 1, .hi = MAX_ORDER,
            .wants = "an integer from 1 to 8 or auto", .word = "auto", .word_value = 0),
    CLI_OPT("rules", 'K', CLI_INT, ts_opts, K, "K|auto",
            "clusters / rules (default 7); auto: 2 to 10 by the Xie-Beni index",
            .limits = FDI_HAS_MIN | FDI_HAS_MAX, .lo = 1, .hi = MAX_RULES,
            .wants = "an integer from 1 to 32 or auto", .word = "auto", .word_value = 0),
    CLI_OPT("clusters", 0, CLI_INT, ts_opts, K, "K|auto", "the same as --rules",
            .limits = FDI_HAS_MIN | FDI_HAS_MAX, .lo = 1, .hi = MAX_RULES,
            .wants = "an integer from 1 to 32 or auto", .word = "auto", .word_value = 0),
    CLI_OPT("fuzziness", 'm', CLI_REAL, ts_opts, fuzz, "M",
            "GK fuzziness exponent (default 2, lowered to as little as 1.2\n"
            "while prototypes coincide; given: kept)",
            .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .lo = 1, .wants = "a number above 1"),
    CLI_OPT("membership", 0, CLI_ENUM, ts_opts, membership, "MF",
            "gaussian (default) or inverse_distance", .values = membership_names),
    CLI_OPT("cluster-lags", 0, CLI_INT, ts_opts, cluster_lags, "L",
            "delays of each signal the clustering sees (default 1)", INT_FROM(1)),
    CLI_OPT("skip", 0, CLI_REAL, ts_opts, skip, "S",
            "drop the first S seconds of every file (warm-up; default 0)", .limits = FDI_HAS_MIN,
            .wants = "a number of seconds"),
    CLI_OPT("validate", 0, CLI_STRING, ts_opts, val, "FILE", "validation data: PPCRE reported"),
    CLI_OPT("test", 0, CLI_STRING, ts_opts, test, "FILE", "test data: PPCRE reported"),
    CLI_OPT("seed", 0, CLI_U64, ts_opts, seed, "N", "seed of the initial partition (default 1)"),
    CLI_OPT("max-iter", 0, CLI_INT, ts_opts, max_iter, "N", "clustering iterations (default 100)",
            INT_FROM(1)),
    CLI_OPT("refine", 0, CLI_INT, ts_opts, refine, "R",
            "refit the consequents R times on the simulated output\n"
            "(instrumental variables; default 0)",
            INT_FROM(0)),
    CLI_OPT("output-error", 0, CLI_INT, ts_opts, oe, "N",
            "then N Levenberg-Marquardt steps on the simulation error\n"
            "of the consequents (default 0)",
            INT_FROM(0)),
    CLI_OPT("ridge", 0, CLI_REAL, ts_opts, ridge, "R",
            "its pull towards the local fit, relative to each parameter's\n"
            "curvature (default 0.01)",
            .limits = FDI_HAS_MIN),
    CLI_OPT("frisch", 0, CLI_FLAG, ts_opts, frisch, NULL,
            "errors in variables: noise variances by the Frisch scheme,\n"
            "consequents by bias-compensated least squares (eqs. 9-15)"),
    CLI_OPT("noise", 0, CLI_STRING, ts_opts, noise, "SY,S1,..",
            "the same with known noise sigmas (output, then each input)"),
    CLI_OPT("out", 'o', CLI_STRING, ts_opts, out, "FILE",
            "write the fragment here (default: standard output)"),
};

const cli_spec fdi_identify_ts_spec = {
    .name = "identify",
    .synopsis = "usage: fdi identify ts [options] --output COL --inputs COL,COL,... "
                "ESTIMATION.csv\n",
    .about = "Identifies a Takagi-Sugeno model of COL from the input columns (a CSV as `fdi sim` "
             "writes\nit) and writes the parameters of a `ts` block as a config fragment to "
             "@include.\n",
    .options = ts_options,
    .n_options = FDI_COUNT(ts_options),
    .epilogue = "The report (clusters, PPCRE one-step and simulation) goes to standard error.\n"
                "\nfdi identify frm (fuzzy relational models, seed 001): fdi identify frm "
                "--help\nfdi identify ss (state-space models by N4SID, for the kalman block): "
                "fdi identify ss --help\n",
    .min_args = 1,
    .max_args = 1,
    .column = 27,
};

static fdi_exit run_identify_ts(void *opts, char **args, int n_args);

/* --order auto: the consequents' order from the data. Orders 1 to AUTO_ORDER identified (the
 * clusters and the fuzziness found at the first, no output-error steps), each scored by its
 * one-step PPCRE on the estimation and validation data and its simulation PPCRE on the
 * validation data, the bank's mode; chosen: the lowest order within 5 % of the best simulation
 * PPCRE (a higher order that gains less is fitting the noise). Sets md->n, p, d. */
static fdi_exit choose_order(model *md, const dataset *est, const dataset *val) {
  double sim[AUTO_ORDER + 1], one[AUTO_ORDER + 1], fit[AUTO_ORDER + 1], best = INFINITY;
  for (int n = 1; n <= AUTO_ORDER; n++) {
    model t = *md;
    t.n = n, t.p = n * (md->m + 1), t.d = t.p + 1, t.refine = 0, t.oe = 0;
    fdi_exit rc = identify(&t, est);
    if (rc) return rc;
    md->K = t.K, md->K_auto = t.K_auto, md->fuzz = t.fuzz; /* found once */
    fit[n] = ppcre(&t, est, 0), one[n] = ppcre(&t, val, 0), sim[n] = ppcre(&t, val, 1);
    if (sim[n] < best) best = sim[n];
  }
  int chosen = AUTO_ORDER;
  fprintf(stderr,
          "fdi identify: order from the data (%d rules, fuzziness %g), PPCRE %%:\n"
          "fdi identify:   n   parameters   estimation one step   validation one step   "
          "validation simulation\n",
          md->K, md->fuzz);
  for (int n = AUTO_ORDER; n >= 1; n--)
    if (sim[n] <= 1.05 * best) chosen = n;
  for (int n = 1; n <= AUTO_ORDER; n++)
    fprintf(stderr, "fdi identify:  %2d   %10d   %19.4f   %19.4f   %21.4f\n", n,
            md->K * (n * (md->m + 1) + 1), fit[n], one[n], sim[n]);
  fprintf(stderr, "fdi identify: order %d (the lowest within 5 %% of the best simulation)\n",
          chosen);
  md->n = chosen, md->p = chosen * (md->m + 1), md->d = md->p + 1;
  return FDI_EXIT_OK;
}

/* One BLAS thread unless OPENBLAS_NUM_THREADS says otherwise: the matrices here are a few
 * dozen columns wide, where OpenBLAS's threads took twice the processor time for the same wall
 * time (26 s against 12 s, docs/performance.md), and its threaded sums made the identified
 * model depend on the machine's number of cores (the 13th digit, one thread against two).
 * Another BLAS has no such symbol and is left as it is. */
static void blas_one_thread(void) {
  if (getenv("OPENBLAS_NUM_THREADS")) return;
  void *self = dlopen(NULL, RTLD_LAZY);
  void *sym = self ? dlsym(self, "openblas_set_num_threads") : NULL;
  if (sym) {
    void (*set_threads)(int);
    memcpy(&set_threads, &sym, sizeof set_threads);
    set_threads(1);
  }
  if (self) dlclose(self);
}

fdi_exit fdi_identify_main(int argc, char **argv) {
  blas_one_thread();
  if (argc >= 2 && !strcmp(argv[1], "frm")) return fdi_identify_frm_main(argc - 1, argv + 1);
  if (argc >= 2 && !strcmp(argv[1], "ss")) return fdi_identify_ss_main(argc - 1, argv + 1);
  if (argc < 2 || strcmp(argv[1], "ts")) {
    /* `fdi identify --help` shows ts's usage, which names frm's */
    int help = argc == 2 && (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help"));
    cli_usage(&fdi_identify_ts_spec, help ? stdout : stderr);
    return help ? FDI_EXIT_OK : FDI_EXIT_USAGE;
  }
  ts_opts o = {
      .n = 3, .K = 7, .fuzz = 0.0, .seed = 1, .max_iter = 100, .ridge = 0.01, .cluster_lags = 1};
  return cli_main(&fdi_identify_ts_spec, argc - 1, argv + 1, &o, run_identify_ts);
}

static fdi_exit run_identify_ts(void *opts, char **args, int n_args) {
  const ts_opts *o = opts;
  const char *estimation = args[0];
  (void)n_args;
  model md = {.n = o->n ? o->n : 3,
              .K = o->K ? o->K : AUTO_RULES,
              .K_auto = o->K == 0,
              .fuzz = o->fuzz > 0.0 ? o->fuzz : 2.0,
              .fuzz_auto = !(o->fuzz > 0.0),
              .gaussian = o->membership == 0,
              .skip = o->skip,
              .seed = o->seed,
              .max_iter = o->max_iter,
              .eiv = o->frisch,
              .refine = o->refine,
              .oe = o->oe,
              .oe_ridge = o->ridge,
              .cluster_lags = o->cluster_lags};
  const char *ycol = o->ycol, *out_path = o->out, *val = o->val, *test = o->test;
  char ulist[1024], noise[1024], *ucol[MAX_INPUTS];
  int noise_given = 0;
  if (!o->ycol || !o->ulist) {
    cli_usage(&fdi_identify_ts_spec, stderr);
    return FDI_EXIT_USAGE;
  }
  snprintf(ulist, sizeof ulist, "%s", o->ulist);
  for (char *tok = strtok(ulist, ","); tok; tok = strtok(NULL, ",")) {
    if (md.m == MAX_INPUTS)
      return cli_fail(&fdi_identify_ts_spec, FDI_EXIT_USAGE, "at most %d inputs", MAX_INPUTS);
    ucol[md.m++] = tok;
  }
  if (o->noise) {
    md.eiv = 2;
    snprintf(noise, sizeof noise, "%s", o->noise);
    for (char *tok = strtok(noise, ","); tok && noise_given <= MAX_INPUTS; tok = strtok(NULL, ","))
      md.noise[noise_given++] = atof(tok);
    if (noise_given != md.m + 1)
      return cli_fail(&fdi_identify_ts_spec, FDI_EXIT_USAGE,
                      "--noise wants %d sigmas (the output, then each input), got %d", md.m + 1,
                      noise_given);
  }
  md.p = md.n * (md.m + 1), md.d = md.p + 1;
  dataset est = {0}, sets[2] = {{0}, {0}};
  fdi_exit rc = read_csv(&est, estimation, ycol, ucol, md.m, md.skip);
  if (!rc && val) rc = read_csv(&sets[0], val, ycol, ucol, md.m, md.skip);
  if (!rc && test) rc = read_csv(&sets[1], test, ycol, ucol, md.m, md.skip);
  /* room for the largest model tried (--rules auto, --order auto) */
  size_t pcap = (size_t)(o->n ? md.n : (md.n > AUTO_ORDER ? md.n : AUTO_ORDER)) * (md.m + 1);
  md.v = calloc((size_t)md.K * pcap, sizeof *md.v);
  md.s = calloc((size_t)md.K * pcap, sizeof *md.s);
  md.A = md.gaussian ? NULL : calloc((size_t)md.K * pcap * pcap, sizeof *md.A);
  md.theta = calloc((size_t)md.K * (pcap + 1), sizeof *md.theta);
  if (!rc && (!md.v || !md.s || !md.theta || (!md.gaussian && !md.A))) rc = fail("out of memory");
  for (int i = 0; !rc && i < 2; i++) {
    if (sets[i].path && sets[i].n <= 2L * md.n)
      rc = fail("%s: %ld samples after --skip, too few to evaluate an order-%d model", sets[i].path,
                sets[i].n, md.n);
    long same = 1;
    while (!rc && sets[i].path && same < sets[i].n && sets[i].cols[same] == sets[i].cols[0]) same++;
    if (!rc && sets[i].path && same == sets[i].n)
      rc = fail("%s: %s is constant: its PPCRE (relative to its variance) is undefined",
                sets[i].path, ycol);
  }
  if (!rc && o->n == 0 && !val)
    rc = fail("--order auto chooses the order by the validation data's simulation PPCRE: give "
              "--validate FILE");
  if (!rc && o->n == 0) rc = choose_order(&md, &est, &sets[0]);
  if (!rc) rc = identify(&md, &est);
  for (long i = 0; !rc && i < (long)md.K * (md.p + 1); i++)
    if (!isfinite(md.theta[i]) ||
        (i < (long)md.K * md.p && !(isfinite(md.v[i]) && isfinite(md.s[i]))))
      rc = fail("the fit gave a non-finite parameter (rule %ld): the data are not enough for "
                "this model",
                i / (md.p + 1) + 1);
  for (long i = 0; !rc && !md.gaussian && i < (long)md.K * md.p * md.p; i++)
    if (!isfinite(md.A[i]))
      rc = fail("the fit gave a non-finite norm matrix (rule %ld)", i / (md.p * md.p) + 1);
  if (!rc) {
    FILE *f = out_path ? fopen(out_path, "w") : stdout;
    if (!f) {
      rc = fail("%s: %s", out_path, strerror(errno));
    } else {
      double pe[3][2];
      const dataset *all[3] = {&est, sets[0].path ? &sets[0] : NULL,
                               sets[1].path ? &sets[1] : NULL};
      const char *label[3] = {"estimation", "validation", "test"};
      fprintf(f, "# Takagi-Sugeno model of %s from", ycol);
      for (int j = 0; j < md.m; j++) fprintf(f, " %s", ucol[j]);
      fprintf(f, "\n# fdi identify ts: %s, order %d, %d rules, %s memberships, fuzziness %g\n",
              estimation, md.n, md.K, md.gaussian ? "gaussian" : "inverse-distance", md.fuzz);
      fprintf(f, "# PPCRE %% (100 sum r^2 / sum (y - mean y)^2), one step / simulation:\n");
      for (int s = 0; s < 3; s++) {
        if (!all[s]) continue;
        pe[s][0] = ppcre(&md, all[s], 0), pe[s][1] = ppcre(&md, all[s], 1);
        fprintf(f, "#   %-10s %-40s %9.4f %9.4f\n", label[s], all[s]->path, pe[s][0], pe[s][1]);
        fprintf(stderr, "fdi identify: PPCRE %-10s one step %.4f %%, simulation %.4f %%\n",
                label[s], pe[s][0], pe[s][1]);
      }
      fprintf(f, "inputs = %d;\norder = %d;\nrules = %d;\nmembership = \"%s\";\n", md.m, md.n, md.K,
              md.gaussian ? "gaussian" : "inverse_distance");
      if (!md.gaussian) fprintf(f, "fuzziness = %.17g;\n", md.fuzz);
      fdi_cfg_write_array(f, "centers", md.v, (long)md.K * md.p, md.p);
      if (md.gaussian)
        fdi_cfg_write_array(f, "sigmas", md.s, (long)md.K * md.p, md.p);
      else
        fdi_cfg_write_array(f, "norms", md.A, (long)md.K * md.p * md.p, md.p);
      fdi_cfg_write_array(f, "theta", md.theta, (long)md.K * (md.p + 1), md.p + 1);
      if (out_path) fclose(f);
    }
  }
  free(est.cols), free(sets[0].cols), free(sets[1].cols);
  free(md.v), free(md.s), free(md.A), free(md.theta);
  return rc;
}
