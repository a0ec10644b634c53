/* test_rls.c - the fuzzy box against centroids by hand and by sampling; RLS against batch least
 * squares, its tracking with fuzzy forgetting, its covariance over 10^8 poorly excited steps. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../blocks/fuzzy.h"
#include "../blocks/rls.h"
#include "support.h"

/* ---- Fuzzy inference ------------------------------------------------------------------------ */

/* The paper's box (seed 000 figs. 2-3, table 1) with eta_min = 1.25, eta_max = 10. */
static fdi_fis paper_box(void) {
  fdi_fis f;
  fdi_fis_forgetting_box(&f, 1.25, 10.0, NULL, NULL);
  return f;
}

/* Centroid by brute force: the midpoint rule on n cells. */
static double sampled_centroid(const fdi_fis *f, double x1, double x2, int n) {
  double level[FDI_FUZZY_SETS], a = 0.0, m = 0.0, h = (f->hi - f->lo) / n;
  fdi_fis_clip(f, x1, x2, level);
  for (int i = 0; i < n; i++) {
    double z = f->lo + (i + 0.5) * h, mu = fdi_fis_aggregate(f, level, z);
    a += mu, m += mu * z;
  }
  return m / a;
}

static void test_centroids_by_hand(void **state) {
  (void)state;
  fdi_fis f = paper_box();
  /* At the peaks only one rule fires, fully: the output is the centroid of that set over
   * [0.8, 1]. Small = 1 on [0.8, 0.85], down to 0 at 0.9: area 0.075, moment
   * 0.04125 + 0.0216667 (integral of z (0.9 - z) / 0.05 over [0.85, 0.9]), centroid 0.838889;
   * Great is its mirror about 0.9, 0.961111; Mean, a symmetric triangle, 0.9. */
  const double small =
      (0.04125 + 20.0 * (0.9 * (0.81 - 0.7225) / 2.0 - (0.729 - 0.614125) / 3.0)) / 0.075;
  const double centroid[3] = {small, 0.9, 1.8 - small};
  const double d_eps_peak[3] = {-20.0, 0.0, 20.0}, lambda_peak[3] = {0.82, 0.9, 0.97};
  const int table[3][3] = {{0, 1, 2}, {1, 2, 2}, {0, 0, 1}}; /* seed 000 table 1 */
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      assert_near(fdi_fis_centroid(&f, d_eps_peak[i], lambda_peak[j]), centroid[table[i][j]],
                  1e-12);
  assert_near(small, 0.8388888888888889, 1e-12);
  /* Mean of maxima at the peaks: the middle of Small's plateau, Mean's apex. */
  assert_near(fdi_fis_mean_of_maxima(&f, 0.0, 0.82), 0.9, 1e-12);    /* Null, Small -> Mean */
  assert_near(fdi_fis_mean_of_maxima(&f, 20.0, 0.82), 0.825, 1e-12); /* Positive, Small -> Small */
  /* A triangle clipped at one half keeps its centroid by symmetry. */
  fdi_fis t = {.n1 = 1, .n2 = 1, .n_out = 1, .lo = 0.0, .hi = 2.0};
  t.in1[0] = fdi_mf_trapezoid(-1.0, -0.5, 0.5, 1.0);
  t.in2[0] = fdi_mf_triangle(-1.0, 0.0, 1.0);
  t.out[0] = fdi_mf_triangle(0.0, 1.0, 2.0);
  assert_near(fdi_fis_centroid(&t, 0.0, 0.5), 1.0, 1e-15);
}

static void test_centroid_equals_fine_sampling(void **state) {
  (void)state;
  fdi_fis f = paper_box();
  /* Between the peaks several rules fire with partial strengths and the clipped sets cross. */
  unsigned long seed = 12345;
  for (int trial = 0; trial < 200; trial++) {
    seed = seed * 6364136223846793005ul + 1442695040888963407ul;
    double de = ((double)(seed >> 11) / 9007199254740992.0 - 0.5) * 30.0;
    seed = seed * 6364136223846793005ul + 1442695040888963407ul;
    double l = 0.8 + 0.2 * (double)(seed >> 11) / 9007199254740992.0;
    double exact = fdi_fis_centroid(&f, de, l), sampled = sampled_centroid(&f, de, l, 200000);
    /* The midpoint rule errs by O(h^2) on smooth parts and O(h) at kinks: h = 1e-6. */
    assert_near(exact, sampled, 1e-8);
  }
}

/* The fast centroid (grid sorted once, clip points and crossings per interval) against the
 * general one (everything sorted per call), on the paper's box and on a lopsided one with
 * another rule table: two exact methods, so they agree to rounding. */
static void test_fast_centroid_equals_the_general_method(void **state) {
  (void)state;
  fdi_fis boxes[2];
  fdi_fis_forgetting_box(&boxes[0], 1.25, 10.0, NULL, NULL);
  const double lp[5] = {0.7, 0.78, 0.9, 0.93, 1.0}, rules[9] = {2, 1, 0, 0, 2, 1, 1, 0, 2};
  fdi_fis_forgetting_box(&boxes[1], 0.5, 3.0, lp, rules);
  unsigned long seed = 99;
  double worst = 0.0;
  for (int b = 0; b < 2; b++)
    for (int trial = 0; trial < 20000; trial++) {
      seed = seed * 6364136223846793005ul + 1442695040888963407ul;
      double de = ((double)(seed >> 11) / 9007199254740992.0 - 0.5) * 30.0;
      seed = seed * 6364136223846793005ul + 1442695040888963407ul;
      double l = 0.68 + 0.34 * (double)(seed >> 11) / 9007199254740992.0;
      double d =
          fabs(fdi_fis_centroid(&boxes[b], de, l) - fdi_fis_centroid_reference(&boxes[b], de, l));
      if (d > worst) worst = d;
    }
  print_message("fast centroid against the general method: worst |difference| %.2g\n", worst);
  assert_true(worst < 1e-14);
}

/* The same on random systems of up to five output sets (triangles, trapezoids, shoulders, some
 * with a vertical edge, on and past the universe's ends) and random rule tables with gaps, so that
 * intervals with one, two and three or more fired sets (each its own code) all occur. */
static fdi_mf random_set(unsigned long *seed, double lo, double hi) {
  double p[4];
  for (int i = 0; i < 4; i++) {
    *seed = *seed * 6364136223846793005ul + 1442695040888963407ul;
    p[i] = lo + (hi - lo) * (double)(*seed >> 11) / 9007199254740992.0;
  }
  for (int i = 1; i < 4; i++)
    for (int j = i; j > 0 && p[j - 1] > p[j]; j--) {
      double x = p[j];
      p[j] = p[j - 1], p[j - 1] = x;
    }
  *seed = *seed * 6364136223846793005ul + 1442695040888963407ul;
  unsigned r = (unsigned)(*seed >> 40);
  if (r % 5 == 0) p[1] = p[0]; /* a vertical edge */
  switch ((r >> 4) % 4) {
  case 0: return fdi_mf_triangle(p[0], p[1], p[2]);
  case 1: return fdi_mf_trapezoid(p[0], p[1], p[2], p[3]);
  case 2: return fdi_mf_left_shoulder(p[0], p[1]);
  default: return fdi_mf_right_shoulder(p[0], p[1]);
  }
}

static void test_fast_centroid_on_random_systems(void **state) {
  (void)state;
  unsigned long seed = 4242;
  double worst = 0.0;
  long intervals[4] = {0, 0, 0, 0}; /* fired sets in an interval: 1, 2, 3 or more */
  for (int sys = 0; sys < 2000; sys++) {
    fdi_fis f = {.lo = 0.0, .hi = 1.0};
    seed = seed * 6364136223846793005ul + 1442695040888963407ul;
    f.n1 = 1 + (int)(seed >> 33) % 5, f.n2 = 1 + (int)(seed >> 43) % 5;
    f.n_out = 1 + (int)(seed >> 53) % 5;
    for (int k = 0; k < f.n1; k++) f.in1[k] = random_set(&seed, -1.0, 1.0);
    for (int k = 0; k < f.n2; k++) f.in2[k] = random_set(&seed, -1.0, 1.0);
    for (int k = 0; k < f.n_out; k++) f.out[k] = random_set(&seed, -0.2, 1.2);
    for (int i = 0; i < FDI_FUZZY_SETS; i++)
      for (int j = 0; j < FDI_FUZZY_SETS; j++) {
        seed = seed * 6364136223846793005ul + 1442695040888963407ul;
        int r = (int)(seed >> 33) % 10;
        f.rule[i][j] = r == 0 ? -1 : r % f.n_out;
      }
    fdi_fis_prepare(&f);
    for (int trial = 0; trial < 50; trial++) {
      seed = seed * 6364136223846793005ul + 1442695040888963407ul;
      double x1 = 2.4 * (double)(seed >> 11) / 9007199254740992.0 - 1.2;
      seed = seed * 6364136223846793005ul + 1442695040888963407ul;
      double x2 = 2.4 * (double)(seed >> 11) / 9007199254740992.0 - 1.2;
      double level[FDI_FUZZY_SETS];
      fdi_fis_clip(&f, x1, x2, level);
      unsigned fired = 0;
      for (int k = 0; k < f.n_out; k++) fired |= (unsigned)(level[k] > 0.0) << k;
      for (int i = 0; i + 1 < f.n_grid; i++) {
        int n = 0;
        for (unsigned b = fired & f.nonzero[i]; b; b &= b - 1) n++;
        if (n > 0) intervals[n > 3 ? 3 : n]++;
      }
      double d = fabs(fdi_fis_centroid(&f, x1, x2) - fdi_fis_centroid_reference(&f, x1, x2));
      if (d > worst) worst = d;
    }
  }
  print_message("random systems: intervals with 1, 2, 3 or more fired sets %ld, %ld, %ld; worst "
                "|difference| from the general method %.2g\n",
                intervals[1], intervals[2], intervals[3], worst);
  assert_true(intervals[1] > 1000 && intervals[2] > 1000 && intervals[3] > 1000);
  assert_true(worst < 1e-14);
}

/* The memo gives what the centroid gives, bit for bit, in stretches of 50 inputs: random ones,
 * the estimator at rest (d_eps inside Null, lambda fixed: the levels repeat), and lambda fixed
 * where Small and Mean overlap with d_eps random (its memberships reused, the levels changing). */
static void test_memo_centroid_is_the_centroid(void **state) {
  (void)state;
  fdi_fis f = paper_box();
  fdi_fis_memo memo = {.valid = 0};
  unsigned long seed = 5;
  int repeats = 0;
  for (int k = 0; k < 20000; k++) {
    seed = seed * 6364136223846793005ul + 1442695040888963407ul;
    double u = (double)(seed >> 11) / 9007199254740992.0;
    int kind = (k / 50) % 3;
    double de = kind == 1 ? (u - 0.5) * 2.0 : (u - 0.5) * 30.0;
    double l = kind == 0 ? 0.75 + 0.3 * u : kind == 1 ? 0.97 : 0.87;
    double level[FDI_FUZZY_SETS];
    fdi_fis_clip(&f, de, l, level);
    int same = memo.valid;
    for (int i = 0; i < f.n_out; i++) same &= level[i] == memo.level[i];
    repeats += same && kind == 1;
    double got = fdi_fis_centroid_memo(&f, &memo, de, l), want = fdi_fis_centroid(&f, de, l);
    assert_memory_equal(&got, &want, sizeof got);
  }
  /* all but the first input of each of the 133 stretches at rest reuse the levels */
  assert_int_equal(repeats, 133 * 49);
  /* a NaN d_eps leaves nothing to reuse for the numbers after it */
  const double after_nan[][2] = {{NAN, 0.87}, {0.0, 0.87}, {NAN, 0.97}, {0.5, 0.97}, {12.0, 0.97}};
  for (int i = 0; i < 5; i++) {
    double got = fdi_fis_centroid_memo(&f, &memo, after_nan[i][0], after_nan[i][1]),
           want = fdi_fis_centroid(&f, after_nan[i][0], after_nan[i][1]);
    assert_memory_equal(&got, &want, sizeof got);
  }
}

/* ---- RLS against batch least squares --------------------------------------------------------- */

/* A 2-output, 1-input ARX process y(k+1) = A y(k) + B u(k) + noise. */
static const double TA[2][2] = {{0.7, 0.2}, {-0.1, 0.5}}, TB[2] = {1.0, 0.4};

static double uniform(unsigned long *s) {
  *s = *s * 6364136223846793005ul + 1442695040888963407ul;
  return (double)(*s >> 11) / 9007199254740992.0 - 0.5;
}

static fdi_engine *rls_engine(const char *params) {
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           "base_tick = 1.0;\n"
           "blocks = ( { name = \"y\"; type = \"input\"; width = 2; }, { name = \"u\"; type = "
           "\"input\"; },\n"
           "  { name = \"est\"; type = \"rls\"; outputs = 2; inputs = 1; %s } );\n"
           "connections = [ \"y.OUT -> est.Y\", \"u.OUT -> est.U\" ];\n",
           params);
  return load_ok(cfg);
}

enum { MAXN = 12, MAXK = 400 };

/* Solves the n x n system M x = b (Gaussian elimination with partial pivoting). */
static void solve(int n, double M[MAXN][MAXN], double b[MAXN], double x[MAXN]) {
  for (int c = 0; c < n; c++) {
    int p = c;
    for (int r = c + 1; r < n; r++)
      if (fabs(M[r][c]) > fabs(M[p][c])) p = r;
    for (int k = 0; k < n; k++) {
      double t = M[c][k];
      M[c][k] = M[p][k], M[p][k] = t;
    }
    double t = b[c];
    b[c] = b[p], b[p] = t;
    for (int r = c + 1; r < n; r++) {
      double f = M[r][c] / M[c][c];
      for (int k = c; k < n; k++) M[r][k] -= f * M[c][k];
      b[r] -= f * b[c];
    }
  }
  for (int c = n - 1; c >= 0; c--) {
    x[c] = b[c];
    for (int k = c + 1; k < n; k++) x[c] -= M[c][k] * x[k];
    x[c] /= M[c][c];
  }
}

/* A regressor: delays of both outputs, of the input, and whether a constant 1 ends it. */
typedef struct {
  int nyd, yd[3], nud, ud[3], cst;
} regressor;

static int regressor_size(const regressor *g) { return 2 * g->nyd + g->nud + g->cst; }

/* Feeds n samples of the ARX process to the estimator, accumulating the exponentially weighted
 * normal equations with P(0) = G I, theta(0) = 0, and compares theta with their solution (and,
 * tol_true > 0, with the process's parameters: the regressor y(k), u(k) only). */
static void compare_with_batch(const regressor *g, double lambda, double G, double noise, int n,
                               double tol_batch, double tol_true) {
  char params[512], list[2][64];
  for (int w = 0; w < 2; w++) {
    int len = w ? g->nud : g->nyd, pos = snprintf(list[w], sizeof list[w], "[");
    for (int i = 0; i < len; i++)
      pos += snprintf(list[w] + pos, sizeof list[w] - (size_t)pos, "%s%d.0", i ? ", " : "",
                      w ? g->ud[i] : g->yd[i]);
    snprintf(list[w] + pos, sizeof list[w] - (size_t)pos, "]");
  }
  snprintf(params, sizeof params,
           "forgetting = \"constant\"; lambda0 = %.17g; G = %.17g; trace_max = 1e30; "
           "y_delays = %s; u_delays = %s; constant = %s;",
           lambda, G, list[0], list[1], g->cst ? "true" : "false");
  fdi_engine *e = rls_engine(params);
  const int nth = regressor_size(g);
  int depth = 1;
  for (int i = 0; i < g->nyd; i++) depth = g->yd[i] > depth ? g->yd[i] : depth;
  for (int i = 0; i < g->nud; i++) depth = g->ud[i] > depth ? g->ud[i] : depth;
  unsigned long seed = 99;
  static double Y[MAXK][2], U[MAXK];
  double y[2] = {0.0, 0.0}, R[MAXN][MAXN] = {{0}}, r[2][MAXN] = {{0}};
  for (int a = 0; a < nth; a++) R[a][a] = 1.0 / G; /* lambda^k P(0)^-1, decayed below */
  assert_true(n <= MAXK && nth <= MAXN);
  for (int k = 0; k < n; k++) {
    Y[k][0] = y[0], Y[k][1] = y[1], U[k] = uniform(&seed) * 4.0;
    fdi_engine_write(e, ref_of(e, "y.OUT[0]"), y[0], FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "y.OUT[1]"), y[1], FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "u.OUT"), U[k], FDI_GOOD);
    fdi_engine_tick(e);
    if (k >= depth) { /* the block updated with phi(k-1) = [y(k-d); u(k-d); 1] and y(k) */
      double phi[MAXN];
      int m = 0;
      for (int i = 0; i < g->nyd; i++)
        for (int o = 0; o < 2; o++) phi[m++] = Y[k - g->yd[i]][o];
      for (int i = 0; i < g->nud; i++) phi[m++] = U[k - g->ud[i]];
      if (g->cst) phi[m++] = 1.0;
      for (int a = 0; a < nth; a++) {
        for (int b = 0; b < nth; b++) R[a][b] = lambda * R[a][b] + phi[a] * phi[b];
        for (int j = 0; j < 2; j++) r[j][a] = lambda * r[j][a] + phi[a] * Y[k][j];
      }
    }
    double n0 = TA[0][0] * y[0] + TA[0][1] * y[1] + TB[0] * U[k] + noise * uniform(&seed);
    double n1 = TA[1][0] * y[0] + TA[1][1] * y[1] + TB[1] * U[k] + noise * uniform(&seed);
    y[0] = n0, y[1] = n1;
  }
  for (int j = 0; j < 2; j++) {
    double M[MAXN][MAXN], b[MAXN], th[MAXN];
    memcpy(M, R, sizeof M);
    memcpy(b, r[j], sizeof b);
    solve(nth, M, b, th);
    const double truth[3] = {TA[j][0], TA[j][1], TB[j]};
    for (int a = 0; a < nth; a++) {
      char name[32];
      snprintf(name, sizeof name, "est.THETA[%d]", j * nth + a);
      double got = value_of(e, name);
      assert_near(got, th[a], tol_batch * fmax(1.0, fabs(th[a])));
      if (tol_true > 0.0) assert_near(got, truth[a], tol_true);
    }
  }
  fdi_engine_free(e);
}

static const regressor first_order = {.nyd = 1, .yd = {1}, .nud = 1, .ud = {1}};

static void test_lambda_one_converges_to_the_true_parameters(void **state) {
  (void)state;
  /* Noise-free: the true parameters to 1e-8, the (regularised) batch solution to 1e-9. */
  compare_with_batch(&first_order, 1.0, 1e8, 0.0, 400, 1e-9, 1e-8);
}

static void test_constant_forgetting_equals_weighted_batch_least_squares(void **state) {
  (void)state;
  compare_with_batch(&first_order, 0.95, 10.0, 0.2, 300, 1e-9, 0.0);
}

/* Every model size from 1 to 10 parameters: the UD update has a form unrolled per size for 2 to
 * 6 and the general loop for the others; all agree with the batch solution. */
static void test_every_model_size_equals_weighted_batch_least_squares(void **state) {
  (void)state;
  const regressor sizes[] = {
      {.nud = 1, .ud = {1}},                                            /* 1 */
      {.nyd = 1, .yd = {1}},                                            /* 2 */
      {.nyd = 1, .yd = {1}, .nud = 1, .ud = {1}},                       /* 3 */
      {.nyd = 1, .yd = {1}, .nud = 1, .ud = {1}, .cst = 1},             /* 4 */
      {.nyd = 1, .yd = {1}, .nud = 3, .ud = {1, 2, 3}},                 /* 5 */
      {.nyd = 2, .yd = {1, 2}, .nud = 1, .ud = {1}, .cst = 1},          /* 6 */
      {.nyd = 2, .yd = {1, 2}, .nud = 3, .ud = {1, 2, 3}},              /* 7 */
      {.nyd = 3, .yd = {1, 2, 3}, .nud = 2, .ud = {1, 3}},              /* 8 */
      {.nyd = 3, .yd = {1, 2, 3}, .nud = 3, .ud = {1, 2, 3}},           /* 9 */
      {.nyd = 3, .yd = {1, 2, 3}, .nud = 3, .ud = {1, 2, 3}, .cst = 1}, /* 10 */
  };
  for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
    compare_with_batch(&sizes[i], 0.95, 10.0, 0.2, 300, 1e-9, 0.0);
}

/* Samples after a parameter jump until |theta - theta_new| < 0.02 for 20 samples in a row. */
static int settle_after_jump(const char *forgetting) {
  char params[256];
  snprintf(params, sizeof params, "%s G = 10.0; error_sign = 1.0;", forgetting);
  fdi_engine *e = rls_engine(params);
  unsigned long seed = 7;
  double y[2] = {0.0, 0.0}, b0 = TB[0];
  int settled = -1, run = 0;
  for (int k = 0; k < 3000 && settled < 0; k++) {
    if (k == 1000) b0 = 2.0 * TB[0]; /* the gain of y0 doubles */
    double u = uniform(&seed) * 20.0;
    fdi_engine_write(e, ref_of(e, "y.OUT[0]"), y[0], FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "y.OUT[1]"), y[1], FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "u.OUT"), u, FDI_GOOD);
    fdi_engine_tick(e);
    if (k > 1000) {
      double err = fabs(value_of(e, "est.THETA[2]") - b0);
      run = err < 0.02 ? run + 1 : 0;
      if (run == 20) settled = k - 1000 - 19;
    }
    double n0 = TA[0][0] * y[0] + TA[0][1] * y[1] + b0 * u + 0.1 * uniform(&seed);
    double n1 = TA[1][0] * y[0] + TA[1][1] * y[1] + TB[1] * u + 0.1 * uniform(&seed);
    y[0] = n0, y[1] = n1;
  }
  fdi_engine_free(e);
  return settled;
}

static void test_fuzzy_forgetting_tracks_a_jump_faster_than_constant(void **state) {
  (void)state;
  int fuzzy = settle_after_jump("forgetting = \"fuzzy\"; lambda0 = 0.96;");
  int constant = settle_after_jump("forgetting = \"constant\"; lambda0 = 0.99;");
  print_message(
      "parameter jump: settled in %d samples with fuzzy forgetting, %d with lambda = 0.99\n", fuzzy,
      constant);
  assert_true(fuzzy > 0 && constant > 0);
  assert_true(2 * fuzzy <= constant); /* at least twice as fast */
}

/* ---- Breakpoints from the noise (eta_unit = noise) ----------------------------------------- */

/* The two-output plant of settle_after_jump driven with noise of amplitude `noise`, every value
 * multiplied by `scale`; per scan, LAMBDA[0], its quality, NOISE[0] and E[0]. */
typedef struct {
  double lambda, noise, e;
  int q_lambda, q_noise, q_e;
} rls_trace;

static void run_scaled(const char *params, double scale, double noise, int n, rls_trace *t) {
  fdi_engine *e = rls_engine(params);
  unsigned long seed = 3;
  double y[2] = {0.0, 0.0};
  for (int k = 0; k < n; k++) {
    double u = uniform(&seed) * 20.0;
    fdi_engine_write(e, ref_of(e, "y.OUT[0]"), scale * y[0], FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "y.OUT[1]"), scale * y[1], FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "u.OUT"), scale * u, FDI_GOOD);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    fdi_signal l = fdi_engine_read(e, ref_of(e, "est.LAMBDA[0]"));
    fdi_signal z = fdi_engine_read(e, ref_of(e, "est.NOISE[0]"));
    fdi_signal r = fdi_engine_read(e, ref_of(e, "est.E[0]"));
    t[k] = (rls_trace){l.v, z.v, r.v, l.q, z.q, r.q};
    if (k == n / 2) y[0] += 3.0 * noise; /* a step the box must see */
    double n0 = TA[0][0] * y[0] + TA[0][1] * y[1] + TB[0] * u + noise * uniform(&seed);
    double n1 = TA[1][0] * y[0] + TA[1][1] * y[1] + TB[1] * u + noise * uniform(&seed);
    y[0] = n0, y[1] = n1;
  }
  fdi_engine_free(e);
}

/* NOISE is the RMS of the first `calibrate` d_eps = (e(k) - e(k-N)) / N, computed here from the
 * block's own E; lambda is held (UNCERTAIN) until then. */
static void test_noise_is_the_rms_of_the_calibration_window(void **state) {
  (void)state;
  enum { K = 40, N = 3, SCANS = 300 };
  char params[256];
  snprintf(params, sizeof params,
           "forgetting = \"fuzzy\"; G = 10.0; window = %d; eta_unit = \"noise\"; calibrate = %d;",
           N, K);
  static rls_trace t[SCANS];
  run_scaled(params, 1.0, 0.1, SCANS, t);
  double e[SCANS], sum = 0.0;
  int n = 0, done = -1;
  for (int k = 0; k < SCANS; k++)
    if (t[k].q_e == FDI_GOOD) e[n++] = t[k].e;
  for (int i = N; i < N + K; i++) sum += pow((e[i] - e[i - N]) / N, 2);
  double rms = sqrt(sum / K);
  for (int k = 0; k < SCANS && done < 0; k++)
    if (t[k].q_noise == FDI_GOOD) done = k;
  assert_true(done > 0);
  assert_near(t[done].noise, rms, 1e-12 * rms);
  assert_true(rms > 0.0);
  for (int k = 0; k < done; k++) {
    assert_int_equal(t[k].q_lambda, FDI_UNCERTAIN);
    assert_near(t[k].lambda, 0.96, 0.0); /* lambda(0), held */
  }
  assert_int_equal(t[done].q_lambda, FDI_GOOD);
  for (int k = done; k < SCANS; k++) assert_near(t[k].noise, rms, 0.0); /* noise_rate 0: held */
}

/* With the breakpoints in noise units the forgetting factor does not depend on the signals'
 * scale: every value times 4 (exact in binary) and P(0) / 16 give the same lambda to the bit;
 * with the breakpoints in the error's units they do not. */
static void test_noise_units_make_lambda_scale_free(void **state) {
  (void)state;
  enum { SCANS = 400 };
  static rls_trace a[SCANS], b[SCANS];
  const char *noise = "forgetting = \"fuzzy\"; window = 2; eta_unit = \"noise\"; calibrate = 50; "
                      "eta_min = 1.25; eta_max = 4.0; noise_rate = 0.02;";
  char p1[512], p2[512];
  snprintf(p1, sizeof p1, "%s G = 16.0;", noise);
  snprintf(p2, sizeof p2, "%s G = 1.0;", noise);
  run_scaled(p1, 1.0, 1.0, SCANS, a);
  run_scaled(p2, 4.0, 1.0, SCANS, b);
  int moved = 0;
  for (int k = 0; k < SCANS; k++) {
    assert_true(a[k].lambda == b[k].lambda);
    assert_true(b[k].noise == 4.0 * a[k].noise);
    moved += a[k].lambda < 0.95;
  }
  assert_true(moved > 0); /* the step at SCANS / 2 moved it */
  const char *absolute = "forgetting = \"fuzzy\"; window = 2; eta_min = 1.25; eta_max = 4.0;";
  snprintf(p1, sizeof p1, "%s G = 16.0;", absolute);
  snprintf(p2, sizeof p2, "%s G = 1.0;", absolute);
  run_scaled(p1, 1.0, 1.0, SCANS, a);
  run_scaled(p2, 4.0, 1.0, SCANS, b);
  int differ = 0;
  for (int k = 0; k < SCANS; k++) differ += a[k].lambda != b[k].lambda;
  assert_true(differ > 0);
}

/* Noise-free data: there is no noise to scale by, so the calibration starts again and lambda stays
 * UNCERTAIN (no division by zero, no decision). */
static void test_noise_free_data_never_calibrate(void **state) {
  (void)state;
  enum { SCANS = 200 };
  static rls_trace t[SCANS];
  /* theta0 the plant's own parameters: the error is exactly 0 */
  char params[512];
  snprintf(params, sizeof params,
           "forgetting = \"fuzzy\"; eta_unit = \"noise\"; calibrate = 20; "
           "theta0 = [%.17e, %.17e, %.17e, %.17e, %.17e, %.17e];",
           TA[0][0], TA[0][1], TB[0], TA[1][0], TA[1][1], TB[1]);
  run_scaled(params, 1.0, 0.0, SCANS / 2, t);
  for (int k = 0; k < SCANS / 2; k++) {
    assert_int_equal(t[k].q_lambda, FDI_UNCERTAIN);
    assert_true(t[k].q_noise != FDI_GOOD);
    assert_true(isfinite(t[k].lambda));
  }
}

/* ---- Numerical safety --------------------------------------------------------------------- */

static void test_covariance_stays_positive_definite_and_bounded(void **state) {
  (void)state;
  /* A constant, unexciting input with lambda = 0.96: without care P grows as 0.96^-k and
   * overflows within 20 000 steps. make test runs 10^6 steps, 50 times that; make check-soak
   * (FDI_SOAK=1, CI runs it) 10^8, 116 days of 0.1 s scans, for the rounding's slow walk in
   * the last bits of P (a unit in the last place every few thousand steps). */
  const char *soak = getenv("FDI_SOAK");
  long steps = soak && *soak && strcmp(soak, "0") ? 100000000L : 1000000L;
  print_message("%ld steps\n", steps);
  fdi_engine *e =
      rls_engine("forgetting = \"constant\"; lambda0 = 0.96; G = 0.1; trace_max = 1000.0;");
  fdi_engine_write(e, ref_of(e, "y.OUT[0]"), 400.0, FDI_GOOD);
  fdi_engine_write(e, ref_of(e, "y.OUT[1]"), 300.0, FDI_GOOD);
  fdi_engine_write(e, ref_of(e, "u.OUT"), 35.0, FDI_GOOD);
  assert_int_equal(fdi_engine_run(e, (uint64_t)steps, 0.0), FDI_OK);
  const void *st = fdi_engine_block_state(e, fdi_engine_find_block(e, "est"));
  for (int j = 0; j < 2; j++) {
    double P[32 * 32], L[9] = {0};
    int n = fdi_rls_covariance(st, j, P);
    assert_int_equal(n, 3);
    double tr = 0.0;
    for (int a = 0; a < 3; a++) {
      tr += P[a * 3 + a];
      for (int b = 0; b < 3; b++) {
        assert_true(isfinite(P[a * 3 + b]));
        assert_near(P[a * 3 + b], P[b * 3 + a], 1e-12 * fabs(P[a * 3 + a] + P[b * 3 + b]));
      }
    }
    assert_true(tr <= 1000.0 * (1.0 + 1e-9));
    /* Positive definite: Cholesky succeeds with positive pivots. */
    for (int a = 0; a < 3; a++)
      for (int b = 0; b <= a; b++) {
        double s = P[a * 3 + b];
        for (int k = 0; k < b; k++) s -= L[a * 3 + k] * L[b * 3 + k];
        if (a == b) {
          assert_true(s > 0.0);
          L[a * 3 + a] = sqrt(s);
        } else {
          L[a * 3 + b] = s / L[b * 3 + b];
        }
      }
    assert_near(value_of(e, j ? "est.TRACE[1]" : "est.TRACE[0]"), tr, 1e-9 * tr);
    /* And the prediction still fits the constant data. */
    assert_near(value_of(e, j ? "est.E[1]" : "est.E[0]"), 0.0, 1e-6);
  }
  fdi_engine_free(e);
}

static void test_bad_sample_freezes_the_update(void **state) {
  (void)state;
  fdi_engine *e = rls_engine("forgetting = \"constant\"; lambda0 = 0.98; G = 10.0;");
  unsigned long seed = 3;
  double y[2] = {0.0, 0.0};
  for (int k = 0; k < 50; k++) {
    double u = uniform(&seed);
    fdi_engine_write(e, ref_of(e, "y.OUT[0]"), y[0], FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "y.OUT[1]"), y[1], FDI_GOOD);
    fdi_engine_write(e, ref_of(e, "u.OUT"), u, FDI_GOOD);
    fdi_engine_tick(e);
    y[0] = 0.7 * y[0] + u, y[1] = 0.5 * y[1] + 0.4 * u;
  }
  double th = value_of(e, "est.THETA[0]");
  fdi_engine_write(e, ref_of(e, "y.OUT[0]"), NAN, FDI_GOOD);
  fdi_engine_tick(e);
  assert_int_equal(fdi_engine_read(e, ref_of(e, "est.THETA[0]")).q, FDI_BAD);
  assert_near(value_of(e, "est.THETA[0]"), th, 0.0);
  /* The NaN is in the regressor of the next sample too: no update from it either. */
  fdi_engine_write(e, ref_of(e, "y.OUT[0]"), 1e9, FDI_GOOD);
  fdi_engine_tick(e);
  assert_near(value_of(e, "est.THETA[0]"), th, 0.0);
  assert_true(isfinite(value_of(e, "est.THETA[1]")));
  fdi_engine_free(e);
}

/* ---- Closed loop: seed 000's fuzzy diagnosis of a sensor bias on the three-tank ------------- */

/* Lowest lambda of each level after the batch fit (t > 110 s), over one run. */
static void lambda_minima(uint64_t seed, double bias, double *lo) {
  char set[64];
  snprintf(set, sizeof set, "fault1.bias=%.17g", bias);
  const char *sets[] = {set};
  fdi_load_options opt = {.use_seed = 1, .seed = seed, .overrides = sets, .n_overrides = 1};
  fdi_engine *e = load_file_ok("configs/three_tank_fuzzy_rls.cfg", &opt);
  fdi_ref l[3] = {ref_of(e, "est.LAMBDA[0]"), ref_of(e, "est.LAMBDA[1]"),
                  ref_of(e, "est.LAMBDA[2]")};
  lo[0] = lo[1] = lo[2] = 1.0;
  for (int k = 0; k < 500; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (fdi_engine_time(e) > 110.0)
      for (int i = 0; i < 3; i++) lo[i] = fmin(lo[i], fdi_engine_read(e, l[i]).v);
  }
  fdi_engine_free(e);
}

static void test_sensor_bias_lowers_only_its_own_lambda(void **state) {
  (void)state;
  int below = 0;
  for (uint64_t seed = 1; seed <= 20; seed++) {
    double lo[3], clean[3];
    lambda_minima(seed, -8.0, lo); /* h1 reads 8 mm low from sample 300 */
    lambda_minima(seed, 0.0, clean);
    below += lo[0] < 0.9;
    for (int i = 0; i < 3; i++) {
      assert_true(clean[i] >= 0.9);     /* no false alarm in 20 fault-free runs */
      if (i) assert_true(lo[i] >= 0.9); /* the healthy sensors stay above */
    }
  }
  print_message("-8 mm bias on h1: lambda_1 below 0.9 in %d of 20 runs\n", below);
  assert_true(below >= 15); /* 18 of 20 when measured */
}

/* The adaptation switch with one criterion: su > 0, sy = 0 (the prediction-miss criterion off).
 * A constant input with a large error freezes theta (before the fix sy = 0 made every error a
 * miss); an input step adapts. */
static void test_switch_with_one_criterion(void **state) {
  (void)state;
  fdi_engine *e =
      load_ok("blocks = ( { name = \"y\"; type = \"input\"; },"
              " { name = \"u\"; type = \"input\"; },"
              " { name = \"m\"; type = \"rls\"; forgetting = \"constant\";"
              "   lambda0 = 0.99; G = 1.0; su = 0.05; sy = 0.0; } );"
              "connections = [ \"y.OUT -> m.Y\", \"u.OUT -> m.U\" ];"
              "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"y\", \"u\", \"m\"]; } );");
  fdi_ref y = ref_of(e, "y.OUT"), u = ref_of(e, "u.OUT");
  for (int k = 0; k < 10; k++) { /* constant input, an output far from the model's 0 */
    assert_int_equal(fdi_engine_write(e, u, 1.0, FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_write(e, y, 5.0 + k, FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (k >= 2) assert_near(value_of(e, "m.M[0]"), 0.0, 0.0);
  }
  double th = value_of(e, "m.THETA[0]");
  assert_int_equal(fdi_engine_write(e, u, 2.0, FDI_GOOD), FDI_OK); /* a step of 1 > 0.05 */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_int_equal(fdi_engine_write(e, u, 2.0, FDI_GOOD), FDI_OK);
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_true(value_of(e, "m.THETA[0]") != th);
  fdi_engine_free(e);
}

/* Exponential forgetting (eq. 14) from lambda_start: lambda(k) = 1 - (1 - lambda(0)) lambda0^k,
 * one step per update. */
static void test_exponential_forgetting_closed_form(void **state) {
  (void)state;
  fdi_engine *e =
      load_ok("blocks = ( { name = \"y\"; type = \"source.sine\"; amplitude = 1.0;"
              "   frequency = 0.1; }, { name = \"u\"; type = \"source.sine\";"
              "   amplitude = 2.0; frequency = 0.07; },"
              " { name = \"m\"; type = \"rls\"; forgetting = \"exponential\";"
              "   lambda0 = 0.9; lambda_start = 0.5; } );"
              "connections = [ \"y.OUT -> m.Y\", \"u.OUT -> m.U\" ];"
              "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"y\", \"u\", \"m\"]; } );");
  int k = -1;
  for (int scan = 0; scan < 40; scan++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    double l = value_of(e, "m.LAMBDA[0]");
    if (k < 0 && l != 0.5)
      k = 1; /* the first update */
    else if (k < 0)
      continue;
    else
      k++;
    assert_near(l, 1.0 - 0.5 * pow(0.9, k), 1e-12);
  }
  assert_true(k > 30);
  fdi_engine_free(e);
}

/* The switch with the prediction-miss criterion alone (su = 0): under a constant input a small
 * error freezes theta and P, a large one adapts both. */
static void test_switch_on_prediction_misses(void **state) {
  (void)state;
  fdi_engine *e =
      load_ok("blocks = ( { name = \"y\"; type = \"input\"; },"
              " { name = \"u\"; type = \"input\"; },"
              " { name = \"m\"; type = \"rls\"; forgetting = \"constant\";"
              "   lambda0 = 0.99; G = 1.0; su = 0.0; sy = 0.5; y_n = [10.0]; } );"
              "connections = [ \"y.OUT -> m.Y\", \"u.OUT -> m.U\" ];"
              "tasks = ( { name = \"a\"; period = 1.0; blocks = [\"y\", \"u\", \"m\"]; } );");
  fdi_ref y = ref_of(e, "y.OUT"), u = ref_of(e, "u.OUT");
  double th = 0.0, tr = 0.0;
  for (int k = 0; k < 10; k++) { /* |e| <= 4 < sy y_n = 5: frozen */
    assert_int_equal(fdi_engine_write(e, u, 1.0, FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_write(e, y, k % 2 ? 2.0 : -2.0, FDI_GOOD), FDI_OK);
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    if (k == 2) th = value_of(e, "m.THETA[0]"), tr = value_of(e, "m.TRACE[0]");
    if (k >= 2) {
      assert_near(value_of(e, "m.M[0]"), 0.0, 0.0);
      assert_near(value_of(e, "m.THETA[0]"), th, 0.0);
      assert_near(value_of(e, "m.TRACE[0]"), tr, 0.0);
    }
  }
  assert_int_equal(fdi_engine_write(e, y, 40.0, FDI_GOOD), FDI_OK); /* a miss of 40 > 5 */
  assert_int_equal(fdi_engine_tick(e), FDI_OK);
  assert_near(value_of(e, "m.M[0]"), 1.0, 0.0);
  assert_true(value_of(e, "m.THETA[0]") != th);
  assert_true(value_of(e, "m.TRACE[0]") < tr); /* lambda 0.99 and a rich sample: P shrinks */
  fdi_engine_free(e);
}

/* The largest trace(P) of the three-tank study's estimators over a fault-free run, with the
 * cap lifted, with or without configs/study/three_tank_switch.study's switch settings. */
static double study_trace_max(int switched, int samples) {
  const char *sets[] = {"est.trace_max=1e300", "est.su=0.1", "est.sy=0.02",
                        "est.u_max=[100.0, 100.0]", "est.y_n=[400.0, 300.0, 200.0]"};
  fdi_load_options opt = {
      .use_seed = 1, .seed = 1, .overrides = sets, .n_overrides = switched ? 5 : 1};
  fdi_engine *e = load_file_ok("configs/study/three_tank_study.cfg", &opt);
  fdi_ref t[3] = {ref_of(e, "est.TRACE[0]"), ref_of(e, "est.TRACE[1]"), ref_of(e, "est.TRACE[2]")};
  double mx = 0.0;
  for (int k = 0; k < samples; k++) {
    assert_int_equal(fdi_engine_tick(e), FDI_OK);
    for (int i = 0; i < 3; i++) mx = fmax(mx, fdi_engine_read(e, t[i]).v);
  }
  fdi_engine_free(e);
  return mx;
}

/* Covariance wind-up in the study's closed loop: fuzzy forgetting (lambda < 1) under the poor
 * excitation of a constant setpoint makes trace(P) explode; the switch of seed 000's eqs. 7-10
 * with the study's settings keeps it at most trace(P(0)) = 6 x G = 0.6 over 20000 samples, no
 * cap. The settings are the switch study's. */
static void test_switch_keeps_the_study_covariance_bounded(void **state) {
  (void)state;
  char *study = read_text("configs/study/three_tank_switch.study");
  assert_non_null(strstr(study, "\"est.su=0.1\", \"est.sy=0.02\", \"est.u_max=[100.0, 100.0]\", "
                                "\"est.y_n=[400.0, 300.0, 200.0]\""));
  free(study);
  double free_run = study_trace_max(0, 2000), switched = study_trace_max(1, 20000);
  print_message("trace(P) max: %.3g in 2000 samples without the switch, %.6g in 20000 with it\n",
                free_run, switched);
  assert_true(free_run > 1e6);
  assert_near(switched, 0.6, 1e-12);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_switch_with_one_criterion),
      cmocka_unit_test(test_switch_on_prediction_misses),
      cmocka_unit_test(test_switch_keeps_the_study_covariance_bounded),
      cmocka_unit_test(test_exponential_forgetting_closed_form),
      cmocka_unit_test(test_centroids_by_hand),
      cmocka_unit_test(test_centroid_equals_fine_sampling),
      cmocka_unit_test(test_fast_centroid_equals_the_general_method),
      cmocka_unit_test(test_fast_centroid_on_random_systems),
      cmocka_unit_test(test_memo_centroid_is_the_centroid),
      cmocka_unit_test(test_lambda_one_converges_to_the_true_parameters),
      cmocka_unit_test(test_constant_forgetting_equals_weighted_batch_least_squares),
      cmocka_unit_test(test_every_model_size_equals_weighted_batch_least_squares),
      cmocka_unit_test(test_fuzzy_forgetting_tracks_a_jump_faster_than_constant),
      cmocka_unit_test(test_noise_is_the_rms_of_the_calibration_window),
      cmocka_unit_test(test_noise_units_make_lambda_scale_free),
      cmocka_unit_test(test_noise_free_data_never_calibrate),
      cmocka_unit_test(test_covariance_stays_positive_definite_and_bounded),
      cmocka_unit_test(test_bad_sample_freezes_the_update),
      cmocka_unit_test(test_sensor_bias_lowers_only_its_own_lambda),
  };
  return cmocka_run_group_tests_name("rls", tests, NULL, NULL);
}
