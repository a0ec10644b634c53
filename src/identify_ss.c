/*
 * identify_ss.c - `fdi identify ss`: a linear state-space model with its noise covariances
 * from recorded CSV, by subspace identification (N4SID, unweighted; Van Overschee and De Moor),
 * written as the parameters of a `kalman` block:
 *
 *   1. the signals scaled to unit variance (not centred: an operating point is a constant input);
 *   2. block Hankel matrices of s block rows: past inputs and outputs Z = [U_p; Y_p], future
 *      inputs U_f and outputs Y_f, j = N - 2 s + 1 columns; a row of ones beside U_f stands for
 *      the constant input that carries the operating point;
 *   3. the LQ factorisation of [U_f; 1; Z; Y_f] (LAPACK dgeqrf of its transpose) and the oblique
 *      projection of Y_f along [U_f; 1] onto Z, O = L32 L22^+ Z;
 *   4. O = U S V': the order n from the singular values (printed; --order N or the largest gap),
 *      the extended observability matrix U1 S1^1/2 and the state sequence X = S1^1/2 V1';
 *   5. [x(k+1); y(k)] = [A B b0; C D d0] [x(k); u(k); 1] + [w; v] by least squares over
 *      consecutive states (dgels), and [Q S; S' R] from its residuals;
 *   6. A, B, C, D, Q, R back in engineering units; the operating point: u_op the mean input,
 *      x_op = (I - A)^-1 (B u_op + b0), y_op = C x_op + D u_op + d0, so that the kalman block's
 *      deviations are exact; the fit of a simulation of the model (no noise, from x_op) on the
 *      estimation and validation data, per output.
 * Offline: LAPACKE (Debian liblapacke-dev); the kalman block that runs the model is not.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "fdi/csv.h"
#include "identify.h"

enum { MAX_SIG = 16, MAX_ORDER = 16 };

typedef struct {
  const char *outputs, *inputs, *out, *val;
  int order, horizon;
  double skip;
} ss_opts;

static const cli_option ss_options[] = {
    CLI_OPT("output", 'y', CLI_STRING, ss_opts, outputs, "A,B,..", "the measured output columns"),
    CLI_OPT("inputs", 'u', CLI_STRING, ss_opts, inputs, "A,B,..", "the input columns"),
    CLI_OPT("order", 'n', CLI_INT, ss_opts, order, "N",
            "model order (default 0: the largest gap in the singular values)",
            .limits = FDI_HAS_MIN | FDI_HAS_MAX, .lo = 0, .hi = MAX_ORDER),
    CLI_OPT("horizon", 's', CLI_INT, ss_opts, horizon, "S",
            "block rows of the Hankel matrices (default 10; above the order)",
            .limits = FDI_HAS_MIN | FDI_HAS_MAX, .lo = 2, .hi = 50),
    CLI_OPT("skip", 0, CLI_REAL, ss_opts, skip, "S",
            "drop the first S seconds of every file (default 0)", .limits = FDI_HAS_MIN,
            .wants = "a number of seconds"),
    CLI_OPT("validate", 0, CLI_STRING, ss_opts, val, "FILE", "validation data: fit reported"),
    CLI_OPT("out", 'o', CLI_STRING, ss_opts, out, "FILE",
            "write the fragment here (default: standard output)"),
};

const cli_spec fdi_identify_ss_spec = {
    .name = "identify ss",
    .synopsis = "usage: fdi identify ss [options] --output COL,.. --inputs COL,.. ESTIMATION.csv\n",
    .about = "Identifies a linear state-space model and its noise covariances by subspace\n"
             "identification (N4SID) and writes the parameters of a `kalman` block as a config\n"
             "fragment to @include.\n",
    .options = ss_options,
    .n_options = FDI_COUNT(ss_options),
    .epilogue = "The singular values and the fit (100 (1 - |y - ysim| / |y - mean y|) per output) "
                "go to\nstandard error.\n",
    .min_args = 1,
    .max_args = 1,
    .column = 27,
};

/* "a,b,c" into at most MAX_SIG names (pointers into buf). */
static int split_names(const char *list, char *buf, size_t len, const char **names) {
  snprintf(buf, len, "%s", list);
  int n = 0;
  for (char *t = strtok(buf, ","); t; t = strtok(NULL, ",")) {
    if (n == MAX_SIG) return -1;
    names[n++] = t;
  }
  return n;
}

typedef struct {
  int m, p, n, s;
  double A[MAX_ORDER * MAX_ORDER], B[MAX_ORDER * MAX_SIG], C[MAX_SIG * MAX_ORDER];
  double D[MAX_SIG * MAX_SIG], Q[MAX_ORDER * MAX_ORDER], R[MAX_SIG * MAX_SIG];
  double Scross[MAX_ORDER * MAX_SIG];
  double u_op[MAX_SIG], y_op[MAX_SIG], su[MAX_SIG], sy[MAX_SIG], x_op[MAX_ORDER];
  double x_start[MAX_ORDER];   /* the estimated state at sample s, less x_op */
  double sv[2 * 50 * MAX_SIG]; /* the singular values of O */
  int n_sv;
} ss_model;

/* The fit of the model simulated without noise on the data (columns: outputs, then inputs) from
 * sample k0 and the deviation state x0, per output, in %: 100 (1 - |y - ysim| / |y - mean y|). */
static void simulation_fit(const ss_model *md, const double *cols, long N, long k0,
                           const double *x0, double *fit) {
  int n = md->n, m = md->m, p = md->p;
  double x[MAX_ORDER] = {0}, err[MAX_SIG] = {0}, var[MAX_SIG] = {0}, mean[MAX_SIG] = {0};
  if (x0) memcpy(x, x0, (size_t)n * sizeof *x);
  for (int i = 0; i < p; i++) {
    for (long k = k0; k < N; k++) mean[i] += cols[i * N + k];
    mean[i] /= (double)(N - k0);
  }
  for (long k = k0; k < N; k++) {
    double u[MAX_SIG], xn[MAX_ORDER];
    for (int j = 0; j < m; j++) u[j] = cols[(p + j) * N + k] - md->u_op[j];
    for (int i = 0; i < p; i++) {
      double y = md->y_op[i];
      for (int a = 0; a < n; a++) y += md->C[i * n + a] * x[a];
      for (int j = 0; j < m; j++) y += md->D[i * m + j] * u[j];
      double d = cols[i * N + k] - y, v = cols[i * N + k] - mean[i];
      err[i] += d * d, var[i] += v * v;
    }
    for (int a = 0; a < n; a++) {
      double v = 0.0;
      for (int b = 0; b < n; b++) v += md->A[a * n + b] * x[b];
      for (int j = 0; j < m; j++) v += md->B[a * m + j] * u[j];
      xn[a] = v;
    }
    memcpy(x, xn, sizeof xn);
  }
  for (int i = 0; i < p; i++) fit[i] = var[i] > 0.0 ? 100.0 * (1.0 - sqrt(err[i] / var[i])) : 0.0;
}

/* Steps 1 to 5 (the header); cols: outputs then inputs, column-major N x (p + m). */
static fdi_exit n4sid(ss_model *md, const double *cols, long N, int order) {
  int m = md->m, p = md->p, s = md->s;
  long j = N - 2L * s + 1;
  int rows = 2 * s * (m + p) + 1, r1 = s * m + 1, r2 = s * (m + p), r3 = s * p;
  if (j < 4L * rows)
    return cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG,
                    "%ld samples: too few for a horizon of %d block rows (%d inputs, %d outputs); "
                    "at least %ld are needed (or a shorter --horizon)",
                    N, s, m, p, 4L * rows + 2L * s - 1);
  /* 1. scales (about the mean, which is not removed) */
  double *w = malloc((size_t)N * (size_t)(m + p) * sizeof *w);
  if (!w) return cli_fail(&fdi_identify_ss_spec, FDI_EXIT_RUN, "out of memory");
  for (int g = 0; g < m + p; g++) {
    double mean = 0.0, var = 0.0;
    for (long k = 0; k < N; k++) mean += cols[g * N + k];
    mean /= (double)N;
    for (long k = 0; k < N; k++) var += (cols[g * N + k] - mean) * (cols[g * N + k] - mean);
    double sd = sqrt(var / (double)N);
    if (!(sd > 0.0)) {
      free(w);
      return cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG,
                      "signal %d of the file is constant: nothing to identify from it", g + 1);
    }
    if (g < p)
      md->sy[g] = sd;
    else
      md->u_op[g - p] = mean, md->su[g - p] = sd;
    for (long k = 0; k < N; k++) w[g * N + k] = cols[g * N + k] / sd;
  }
  /* the scaled signals: y_i(k) = w[i N + k], u_j(k) = w[(p + j) N + k] */
#define Y(i, k)  w[(long)(i)*N + (k)]
#define U(jj, k) w[(long)(p + (jj)) * N + (k)]
  /* 2. H' (j x rows, column-major for LAPACK): row block order U_f, U_p, Y_p, Y_f */
  double *Ht = malloc((size_t)j * (size_t)rows * sizeof *Ht);
  double *Z = malloc((size_t)r2 * (size_t)j * sizeof *Z);
  double *tau = malloc((size_t)rows * sizeof *tau);
  fdi_exit rc = FDI_EXIT_OK;
  double *O = NULL, *U_ = NULL, *Vt = NULL, *Xs = NULL, *Phi = NULL, *T = NULL;
  if (!Ht || !Z || !tau) {
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_RUN, "out of memory");
    goto done;
  }
  for (long c = 0; c < j; c++) {
    int r = 0;
    for (int b = 0; b < s; b++)
      for (int a = 0; a < m; a++) Ht[(long)r++ * j + c] = U(a, c + s + b); /* U_f */
    Ht[(long)r++ * j + c] = 1.0;                                           /* the constant input */
    for (int b = 0; b < s; b++)
      for (int a = 0; a < m; a++) Ht[(long)r++ * j + c] = U(a, c + b); /* U_p */
    for (int b = 0; b < s; b++)
      for (int a = 0; a < p; a++) Ht[(long)r++ * j + c] = Y(a, c + b); /* Y_p */
    for (int b = 0; b < s; b++)
      for (int a = 0; a < p; a++) Ht[(long)r++ * j + c] = Y(a, c + s + b); /* Y_f */
  }
  for (int r = 0; r < r2; r++) /* Z = [U_p; Y_p], row-major r2 x j */
    for (long c = 0; c < j; c++) Z[(long)r * j + c] = Ht[(long)(r1 + r) * j + c];
  /* 3. QR of H' = Q R: L = R' */
  if (LAPACKE_dgeqrf(LAPACK_COL_MAJOR, (lapack_int)j, rows, Ht, (lapack_int)j, tau)) {
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG, "the QR factorisation failed");
    goto done;
  }
  /* R is the upper triangle of Ht's first `rows` rows: R(a, b) = Ht[b j + a], a <= b; L = R' */
#define L_(a, b) ((a) >= (b) ? Ht[(long)(a)*j + (b)] : 0.0)
  /* M = L32 L22^+ (r3 x r2): solve L22' X = L32' in the least-squares sense (dgelss) */
  {
    double *L22t = malloc((size_t)r2 * r2 * sizeof *L22t),
           *Bm = malloc((size_t)r2 * r3 * sizeof *Bm);
    double *sv = malloc((size_t)r2 * sizeof *sv);
    if (!L22t || !Bm || !sv) {
      free(L22t), free(Bm), free(sv);
      rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_RUN, "out of memory");
      goto done;
    }
    for (int a = 0; a < r2; a++) /* column-major L22': element (a, b) = L22(b, a) */
      for (int b = 0; b < r2; b++) L22t[(long)b * r2 + a] = L_(r1 + b, r1 + a);
    for (int a = 0; a < r2; a++) /* B = L32' (r2 x r3), column-major */
      for (int b = 0; b < r3; b++) Bm[(long)b * r2 + a] = L_(r1 + r2 + b, r1 + a);
    lapack_int rank;
    lapack_int info =
        LAPACKE_dgelss(LAPACK_COL_MAJOR, r2, r2, r3, L22t, r2, Bm, r2, sv, 1e-12, &rank);
    free(L22t), free(sv);
    if (info) {
      free(Bm);
      rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG,
                    "the projection's least-squares problem failed");
      goto done;
    }
    /* O = M Z with M = X' (X = Bm, r2 x r3): O (r3 x j, column-major for the SVD) */
    O = malloc((size_t)r3 * (size_t)j * sizeof *O);
    if (!O) {
      free(Bm);
      rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_RUN, "out of memory");
      goto done;
    }
    for (long c = 0; c < j; c++)
      for (int a = 0; a < r3; a++) {
        double v = 0.0;
        for (int b = 0; b < r2; b++) v += Bm[(long)a * r2 + b] * Z[(long)b * j + c];
        O[c * r3 + a] = v;
      }
    free(Bm);
  }
  /* 4. SVD of O */
  int k_sv = r3 < j ? r3 : (int)j;
  U_ = malloc((size_t)r3 * (size_t)k_sv * sizeof *U_);
  Vt = malloc((size_t)k_sv * (size_t)j * sizeof *Vt);
  double *superb = malloc((size_t)k_sv * sizeof *superb);
  if (!U_ || !Vt || !superb) {
    free(superb);
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_RUN, "out of memory");
    goto done;
  }
  lapack_int info = LAPACKE_dgesvd(LAPACK_COL_MAJOR, 'S', 'S', r3, (lapack_int)j, O, r3, md->sv, U_,
                                   r3, Vt, k_sv, superb);
  free(superb);
  if (info) {
    rc =
        cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG, "the singular value decomposition failed");
    goto done;
  }
  md->n_sv = k_sv;
  int n = order;
  if (n == 0) { /* the largest gap, among orders the horizon supports, above rounding */
    double best = 0.0;
    for (int i = 0; i + 1 < k_sv && i < MAX_ORDER && i + 1 < s; i++) {
      if (!(md->sv[i] > 1e-10 * md->sv[0])) break;
      double gap = md->sv[i] / fmax(md->sv[i + 1], 1e-300 * md->sv[0]);
      if (gap > best) best = gap, n = i + 1;
    }
  }
  if (n < 1 || n >= s) {
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG,
                  "order %d: the horizon of %d block rows supports orders 1 to %d (--horizon)", n,
                  s, s - 1);
    goto done;
  }
  if (!(md->sv[n - 1] > 1e-10 * md->sv[0])) {
    int supported = 0; /* the singular values above rounding */
    while (supported < k_sv && md->sv[supported] > 1e-10 * md->sv[0]) supported++;
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG,
                  "order %d: the data support only %d (singular value %d is %.3g of the first)", n,
                  supported, supported + 1, md->sv[supported] / md->sv[0]);
    goto done;
  }
  md->n = n;
  /* X = S1^1/2 V1' (n x j), row-major */
  Xs = malloc((size_t)n * (size_t)j * sizeof *Xs);
  if (!Xs) {
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_RUN, "out of memory");
    goto done;
  }
  for (int a = 0; a < n; a++)
    for (long c = 0; c < j; c++) Xs[(long)a * j + c] = sqrt(md->sv[a]) * Vt[c * k_sv + a];
  /* 5. [x(c+1); y(s+c)] = Theta [x(c); u(s+c)], c = 0 .. j-2: Phi (j-1 x n+m), T (j-1 x n+p) */
  long rowsls = j - 1;
  int nr = n + m + 1, nt = n + p;
  Phi = malloc((size_t)rowsls * (size_t)nr * sizeof *Phi);
  T = malloc((size_t)rowsls * (size_t)nt * sizeof *T);
  if (!Phi || !T) {
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_RUN, "out of memory");
    goto done;
  }
  for (long c = 0; c < rowsls; c++) { /* column-major */
    for (int a = 0; a < n; a++) Phi[(long)a * rowsls + c] = Xs[(long)a * j + c];
    for (int a = 0; a < m; a++) Phi[(long)(n + a) * rowsls + c] = U(a, s + c);
    Phi[(long)(n + m) * rowsls + c] = 1.0;
    for (int a = 0; a < n; a++) T[(long)a * rowsls + c] = Xs[(long)a * j + c + 1];
    for (int a = 0; a < p; a++) T[(long)(n + a) * rowsls + c] = Y(a, s + c);
  }
  double *Phi0 = malloc((size_t)rowsls * (size_t)nr * sizeof *Phi0);
  double *T0 = malloc((size_t)rowsls * (size_t)nt * sizeof *T0);
  if (!Phi0 || !T0) {
    free(Phi0), free(T0);
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_RUN, "out of memory");
    goto done;
  }
  memcpy(Phi0, Phi, (size_t)rowsls * (size_t)nr * sizeof *Phi0);
  memcpy(T0, T, (size_t)rowsls * (size_t)nt * sizeof *T0);
  if (LAPACKE_dgels(LAPACK_COL_MAJOR, 'N', (lapack_int)rowsls, nr, nt, Phi, (lapack_int)rowsls, T,
                    (lapack_int)rowsls)) {
    free(Phi0), free(T0);
    rc = cli_fail(
        &fdi_identify_ss_spec, FDI_EXIT_CONFIG,
        "the least-squares fit of A, B, C, D failed (the input does not excite the model?)");
    goto done;
  }
  /* Theta' (nr x nt) is in T's first nr rows: Theta(r, c) = T[r * rowsls + c] transposed */
  double Th[(MAX_ORDER + MAX_SIG) * (MAX_ORDER + MAX_SIG + 1)];
  for (int a = 0; a < nt; a++)
    for (int b = 0; b < nr; b++) Th[a * nr + b] = T[(long)a * rowsls + b];
  /* residual covariance of [w; v] */
  double Sig[(MAX_ORDER + MAX_SIG) * (MAX_ORDER + MAX_SIG)] = {0};
  for (long c = 0; c < rowsls; c++) {
    double res[MAX_ORDER + MAX_SIG];
    for (int a = 0; a < nt; a++) {
      double v = T0[(long)a * rowsls + c];
      for (int b = 0; b < nr; b++) v -= Th[a * nr + b] * Phi0[(long)b * rowsls + c];
      res[a] = v;
    }
    for (int a = 0; a < nt; a++)
      for (int b = 0; b < nt; b++) Sig[a * nt + b] += res[a] * res[b];
  }
  free(Phi0), free(T0);
  double dof = (double)(rowsls - nr);
  /* 6. back to engineering units; the constant input's columns are b0 and d0 */
  double b0[MAX_ORDER], d0[MAX_SIG];
  for (int a = 0; a < n; a++) {
    for (int b = 0; b < n; b++) md->A[a * n + b] = Th[a * nr + b];
    for (int b = 0; b < m; b++) md->B[a * m + b] = Th[a * nr + n + b] / md->su[b];
    b0[a] = Th[a * nr + n + m];
    for (int b = 0; b < n; b++) md->Q[a * n + b] = Sig[a * nt + b] / dof;
    for (int b = 0; b < p; b++) md->Scross[a * p + b] = Sig[a * nt + n + b] / dof * md->sy[b];
  }
  for (int a = 0; a < p; a++) {
    for (int b = 0; b < n; b++) md->C[a * n + b] = md->sy[a] * Th[(n + a) * nr + b];
    for (int b = 0; b < m; b++) md->D[a * m + b] = md->sy[a] * Th[(n + a) * nr + n + b] / md->su[b];
    d0[a] = md->sy[a] * Th[(n + a) * nr + n + m];
    for (int b = 0; b < p; b++)
      md->R[a * p + b] = Sig[(n + a) * nt + n + b] / dof * md->sy[a] * md->sy[b];
  }
  /* the operating point: x_op = (I - A)^-1 (B u_op + b0) */
  double IA[MAX_ORDER * MAX_ORDER], xop[MAX_ORDER];
  lapack_int ipiv[MAX_ORDER];
  for (int a = 0; a < n; a++) {
    xop[a] = b0[a];
    for (int b = 0; b < m; b++) xop[a] += md->B[a * m + b] * md->u_op[b];
    for (int b = 0; b < n; b++) IA[a * n + b] = (a == b) - md->A[a * n + b];
  }
  if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, n, 1, IA, n, ipiv, xop, 1)) {
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG,
                  "the model has a pole at 1 (an integrator): it has no operating point to write "
                  "as u_op, y_op; identify it in increments instead");
    goto done;
  }
  memcpy(md->x_op, xop, (size_t)n * sizeof *xop);
  for (int a = 0; a < n; a++) md->x_start[a] = Xs[a * j] - xop[a];
  for (int a = 0; a < p; a++) {
    double v = d0[a];
    for (int b = 0; b < n; b++) v += md->C[a * n + b] * xop[b];
    for (int b = 0; b < m; b++) v += md->D[a * m + b] * md->u_op[b];
    md->y_op[a] = v;
  }
done:
#undef Y
#undef U
#undef L_
  free(w), free(Ht), free(Z), free(tau), free(O), free(U_), free(Vt), free(Xs), free(Phi), free(T);
  return rc;
}

static fdi_exit run_identify_ss(void *opts, char **args, int n_args) {
  const ss_opts *o = opts;
  (void)n_args;
  const cli_spec *spec = &fdi_identify_ss_spec;
  if (!o->outputs || !o->inputs) {
    cli_usage(spec, stderr);
    return FDI_EXIT_USAGE;
  }
  char ybuf[1024], ubuf[1024];
  const char *names[2 * MAX_SIG];
  int p = split_names(o->outputs, ybuf, sizeof ybuf, names);
  int m = p < 0 ? -1 : split_names(o->inputs, ubuf, sizeof ubuf, names + p);
  if (p < 1 || m < 1)
    return cli_fail(spec, FDI_EXIT_USAGE, "1 to %d outputs and 1 to %d inputs", MAX_SIG, MAX_SIG);
  ss_model md = {.m = m, .p = p, .s = o->horizon > 0 ? o->horizon : 10};
  if (o->order >= md.s)
    return cli_fail(spec, FDI_EXIT_USAGE, "--order %d needs a --horizon above it (it is %d)",
                    o->order, md.s);
  char err[512];
  long N = 0, Nv = 0;
  double *cols = NULL, *vcols = NULL;
  fdi_exit rc = FDI_EXIT_OK;
  if (fdi_csv_read(args[0], names, p + m, o->skip, &N, &cols, err, sizeof err)) {
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG, "%s", err);
    goto done;
  }
  if (o->val && fdi_csv_read(o->val, names, p + m, o->skip, &Nv, &vcols, err, sizeof err)) {
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG, "%s", err);
    goto done;
  }
  if ((rc = n4sid(&md, cols, N, o->order)) != FDI_EXIT_OK) goto done;
  fprintf(stderr, "fdi identify ss: singular values (order %d chosen):", md.n);
  for (int i = 0; i < md.n_sv && i < 2 * MAX_ORDER; i++) fprintf(stderr, " %.4g", md.sv[i]);
  fputc('\n', stderr);
  double fit[MAX_SIG], vfit[MAX_SIG];
  simulation_fit(&md, cols, N, md.s, md.x_start, fit);      /* from the first state estimated */
  if (vcols) simulation_fit(&md, vcols, Nv, 0, NULL, vfit); /* from the operating point */
  for (int i = 0; i < p; i++) {
    fprintf(stderr, "fdi identify ss: %s: simulation fit %.2f %% (estimation)", names[i], fit[i]);
    if (vcols) fprintf(stderr, ", %.2f %% (validation)", vfit[i]);
    fputc('\n', stderr);
  }
  FILE *f = o->out ? fopen(o->out, "w") : stdout;
  if (!f) {
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG, "%s: %s", o->out, strerror(errno));
    goto done;
  }
  int n = md.n;
  fprintf(f, "# state-space model of");
  for (int i = 0; i < p; i++) fprintf(f, " %s", names[i]);
  fprintf(f, " from");
  for (int j = 0; j < m; j++) fprintf(f, " %s", names[p + j]);
  fprintf(f,
          "\n# fdi identify ss (N4SID): %s, %ld samples, horizon %d, order %d\n# singular values:",
          args[0], N, md.s, n);
  for (int i = 0; i < md.n_sv && i < 2 * MAX_ORDER; i++) fprintf(f, " %.4g", md.sv[i]);
  fprintf(f, "\n# simulation fit %%:");
  for (int i = 0; i < p; i++) fprintf(f, " %s %.2f", names[i], fit[i]);
  fprintf(f, "\n# noise: [Q cross; cross' R], the residual covariance of the state and output "
             "equations\n");
  fprintf(f, "states = %d;\ninputs = %d;\noutputs = %d;\n", n, m, p);
  fdi_cfg_write_array(f, "A", md.A, (long)n * n, n);
  fdi_cfg_write_array(f, "B", md.B, (long)n * m, m);
  fdi_cfg_write_array(f, "C", md.C, (long)p * n, n);
  fdi_cfg_write_array(f, "D", md.D, (long)p * m, m);
  fdi_cfg_write_array(f, "Q", md.Q, (long)n * n, n);
  fdi_cfg_write_array(f, "R", md.R, (long)p * p, p);
  fdi_cfg_write_array(f, "cross", md.Scross, (long)n * p, p);
  fdi_cfg_write_array(f, "u_op", md.u_op, m, m);
  fdi_cfg_write_array(f, "y_op", md.y_op, p, p);
  if (o->out && fclose(f) != 0)
    rc = cli_fail(&fdi_identify_ss_spec, FDI_EXIT_CONFIG, "%s: %s", o->out, strerror(errno));
done:
  free(cols), free(vcols);
  return rc;
}

fdi_exit fdi_identify_ss_main(int argc, char **argv) {
  ss_opts o = {0};
  return cli_main(&fdi_identify_ss_spec, argc, argv, &o, run_identify_ss);
}
