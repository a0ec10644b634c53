/*
 * fuzzy.h - Mamdani inference with piecewise-linear membership functions, for blocks that
 * need it (the RLS block's fuzzy forgetting factor).
 *
 * A membership function is a piecewise-linear curve through up to FDI_MF_POINTS points,
 * constant beyond its first and last point: a triangle is 3 points, a trapezoid 4, a left
 * shoulder (1 below b, 0 above c) the 2 points (b, 1), (c, 0).
 *
 * A system has two inputs and one output, each with up to FDI_FUZZY_SETS sets, and a rule table
 * rule[i][j] = output set for input 1 in set i and input 2 in set j (-1: no rule). Inference is
 * max-min: rule strength min(mu_1i(x1), mu_2j(x2)); each output set is clipped at the largest
 * strength of its rules, and the output set is the max of the clipped sets. The centre of gravity
 * of that piecewise-linear set over the output universe is computed exactly, interval by
 * interval between every breakpoint, clipping point and crossing: no sampling. The sets'
 * breakpoints are sorted once (fdi_fis_prepare), so a scan only finds where the clip levels and
 * the crossings fall inside each interval. Everything runs in bounded time without allocation.
 */
#ifndef FDI_BLOCKS_FUZZY_H
#define FDI_BLOCKS_FUZZY_H

enum { FDI_MF_POINTS = 4, FDI_FUZZY_SETS = 5, FDI_FIS_GRID = FDI_MF_POINTS * FDI_FUZZY_SETS + 2 };

typedef struct {
  int n; /* points, 1 to FDI_MF_POINTS, x increasing */
  double x[FDI_MF_POINTS], y[FDI_MF_POINTS];
} fdi_mf;

typedef struct {
  int n1, n2, n_out;
  fdi_mf in1[FDI_FUZZY_SETS], in2[FDI_FUZZY_SETS], out[FDI_FUZZY_SETS];
  int rule[FDI_FUZZY_SETS][FDI_FUZZY_SETS];
  double lo, hi; /* output universe */
  /* Filled by fdi_fis_prepare: every output set's breakpoints in [lo, hi], sorted, so that each
   * set is linear between two of them (from v0 at the left end to v1 at the right). */
  int prepared, n_grid;
  double grid[FDI_FIS_GRID];
  double v0[FDI_FIS_GRID][FDI_FUZZY_SETS], v1[FDI_FIS_GRID][FDI_FUZZY_SETS];
  double inv_dv[FDI_FIS_GRID][FDI_FUZZY_SETS]; /* 1 / (v1 - v0), 0 where the set is flat */
  unsigned nonzero[FDI_FIS_GRID];              /* bit k: set k is above 0 in interval i */
} fdi_fis;

/* Membership of x. */
double fdi_mf_eval(const fdi_mf *mf, double x);
/* Triangle (a, b, c), trapezoid (a, b, c, d), shoulders: 1 at or below b falling to 0 at c, and
 * 0 at or below a rising to 1 at b. */
fdi_mf fdi_mf_triangle(double a, double b, double c);
fdi_mf fdi_mf_trapezoid(double a, double b, double c, double d);
fdi_mf fdi_mf_left_shoulder(double b, double c);
fdi_mf fdi_mf_right_shoulder(double a, double b);

/* Seed 000's values: the lambda sets' points [lo, Small's end, Mean's peak, Great's start, hi],
 * and table 1, rows d_eps Negative/Null/Positive, columns lambda Small/Mean/Great, entries
 * 0 Small, 1 Mean, 2 Great. */
extern const double fdi_seed000_lambda_points[5];
extern const double fdi_seed000_rules[9];

/* The forgetting-factor box of seed 000 (figs. 2-3): input 1 d_eps with Negative, Null, Positive
 * (breakpoints eta_min, eta_max), input 2 lambda and the output with Small, Mean, Great on the
 * five points lp = [lo, Small's end, Mean's peak, Great's start, hi]; rules9 row-major, rows
 * d_eps, columns lambda, entries 0 Small, 1 Mean, 2 Great. NULL takes the paper's values. */
void fdi_fis_forgetting_box(fdi_fis *f, double eta_min, double eta_max, const double *lp,
                            const double *rules9);

/* Precomputes the output sets' grid (once the sets are set up); fdi_fis_forgetting_box prepares
 * its own. The centroid of a system never prepared is computed by the general method. */
void fdi_fis_prepare(fdi_fis *f);
/* Clip levels of the output sets for inputs (x1, x2): level[k] = max strength of rules -> k. */
void fdi_fis_clip(const fdi_fis *f, double x1, double x2, double *level);
/* Centre of gravity of the aggregated output; (lo + hi) / 2 when no rule fires. */
double fdi_fis_centroid(const fdi_fis *f, double x1, double x2);
/* What one user of a system saw last: the second input and its memberships (have_x2), the open
 * interval of the first input where its memberships stay as they were, the clip levels and the
 * centroid they gave (valid). A memo of zeros holds nothing. */
typedef struct {
  double x2, m2[FDI_FUZZY_SETS];
  int on2[FDI_FUZZY_SETS], n2, have_x2;
  double lo1, hi1;
  double level[FDI_FUZZY_SETS], value;
  int valid;
} fdi_fis_memo;
/* fdi_fis_centroid, bit for bit, with as little recomputed as the inputs allow: nothing when the
 * second input is the last call's and the first stays where its memberships are flat, the
 * aggregation when the clip levels come out the same. An estimator at rest (d_eps inside Null,
 * lambda at the fixed point of its rule) repeats them exactly, scan after scan. */
double fdi_fis_centroid_memo(const fdi_fis *f, fdi_fis_memo *m, double x1, double x2);
/* The same centroid by the general method: every breakpoint, clip point and crossing of the
 * aggregate found and sorted at each call, the aggregate evaluated between them. About three
 * times slower; kept as the independent cross-check of fdi_fis_centroid (tests/test_rls.c). */
double fdi_fis_centroid_reference(const fdi_fis *f, double x1, double x2);
/* Mean of maxima of the aggregated output. */
double fdi_fis_mean_of_maxima(const fdi_fis *f, double x1, double x2);
/* The aggregated output membership at z, for given clip levels (for tests and plots). */
double fdi_fis_aggregate(const fdi_fis *f, const double *level, double z);

#endif
