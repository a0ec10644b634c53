/* fuzzy.c - Mamdani max-min inference and exact centroids; see fuzzy.h. */
#include "fuzzy.h"

#include <math.h>

/* Inlined where the inference calls it: a call per membership was a fifth of an inference. */
static inline double mf_eval(const fdi_mf *mf, double x) {
  if (x <= mf->x[0]) return mf->y[0];
  for (int i = 1; i < mf->n; i++)
    if (x <= mf->x[i]) {
      double w = mf->x[i] - mf->x[i - 1];
      if (w <= 0.0) return mf->y[i];
      return mf->y[i - 1] + (mf->y[i] - mf->y[i - 1]) * (x - mf->x[i - 1]) / w;
    }
  return mf->y[mf->n - 1];
}

double fdi_mf_eval(const fdi_mf *mf, double x) { return mf_eval(mf, x); }

/* Narrows (lo, hi) to the open interval around x where mf_eval gives exactly what it gives at x:
 * a flat segment (y + 0 * t is y), or beyond the first or last point; empty on a slope. */
static void mf_flat(const fdi_mf *mf, double x, double *lo, double *hi) {
  double a = -HUGE_VAL, b = HUGE_VAL;
  if (isnan(x)) { /* what mf_eval gives for NaN holds for no number: an empty interval */
    *lo = HUGE_VAL, *hi = -HUGE_VAL;
    return;
  }
  if (x <= mf->x[0]) {
    b = mf->x[0];
  } else if (x > mf->x[mf->n - 1]) {
    a = mf->x[mf->n - 1];
  } else {
    int i = 1;
    while (x > mf->x[i]) i++;
    if (mf->y[i] == mf->y[i - 1])
      a = mf->x[i - 1], b = mf->x[i];
    else
      a = b = x;
  }
  if (a > *lo) *lo = a;
  if (b < *hi) *hi = b;
}

fdi_mf fdi_mf_triangle(double a, double b, double c) {
  return (fdi_mf){.n = 3, .x = {a, b, c}, .y = {0.0, 1.0, 0.0}};
}
fdi_mf fdi_mf_trapezoid(double a, double b, double c, double d) {
  return (fdi_mf){.n = 4, .x = {a, b, c, d}, .y = {0.0, 1.0, 1.0, 0.0}};
}
fdi_mf fdi_mf_left_shoulder(double b, double c) {
  return (fdi_mf){.n = 2, .x = {b, c}, .y = {1.0, 0.0}};
}
fdi_mf fdi_mf_right_shoulder(double a, double b) {
  return (fdi_mf){.n = 2, .x = {a, b}, .y = {0.0, 1.0}};
}

const double fdi_seed000_lambda_points[5] = {0.8, 0.85, 0.9, 0.95, 1.0};
const double fdi_seed000_rules[9] = {0, 1, 2, 1, 2, 2, 0, 0, 1};

void fdi_fis_forgetting_box(fdi_fis *f, double eta_min, double eta_max, const double *lp,
                            const double *rules9) {
  const double *l = lp ? lp : fdi_seed000_lambda_points, *r = rules9 ? rules9 : fdi_seed000_rules;
  *f = (fdi_fis){.n1 = 3, .n2 = 3, .n_out = 3, .lo = l[0], .hi = l[4]};
  f->in1[0] = fdi_mf_left_shoulder(-eta_max, -eta_min);
  f->in1[1] = fdi_mf_trapezoid(-eta_max, -eta_min, eta_min, eta_max);
  f->in1[2] = fdi_mf_right_shoulder(eta_min, eta_max);
  /* lambda: Small 1 up to l1, 0 at l2; Mean triangle l1, l2, l3; Great 0 at l2, 1 from l3 */
  f->in2[0] = f->out[0] = fdi_mf_left_shoulder(l[1], l[2]);
  f->in2[1] = f->out[1] = fdi_mf_triangle(l[1], l[2], l[3]);
  f->in2[2] = f->out[2] = fdi_mf_right_shoulder(l[2], l[3]);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) f->rule[i][j] = (int)r[i * 3 + j];
  fdi_fis_prepare(f);
}

static void sort_small(double *t, int n);

void fdi_fis_prepare(fdi_fis *f) {
  double z[FDI_FIS_GRID], *g = f->grid;
  int m = 0, n = 0;
  for (int k = 0; k < f->n_out; k++)
    for (int i = 0; i < f->out[k].n; i++)
      if (f->out[k].x[i] > f->lo && f->out[k].x[i] < f->hi) z[m++] = f->out[k].x[i];
  sort_small(z, m);
  g[n++] = f->lo;
  for (int j = 0; j < m; j++)
    if (z[j] != g[n - 1]) g[n++] = z[j];
  g[n++] = f->hi;
  /* Each set is linear inside an interval: its values at the ends, as limits from inside (a set
   * may jump at a breakpoint), from two interior points. */
  for (int i = 0; i + 1 < n; i++) {
    double a = g[i], h = g[i + 1] - a;
    f->nonzero[i] = 0;
    for (int k = 0; k < f->n_out; k++) {
      double q1 = fdi_mf_eval(&f->out[k], a + 0.25 * h), q3 = fdi_mf_eval(&f->out[k], a + 0.75 * h);
      f->v0[i][k] = 1.5 * q1 - 0.5 * q3;
      f->v1[i][k] = 1.5 * q3 - 0.5 * q1;
      double dv = f->v1[i][k] - f->v0[i][k];
      f->inv_dv[i][k] = dv != 0.0 ? 1.0 / dv : 0.0;
      if (f->v0[i][k] > 0.0 || f->v1[i][k] > 0.0) f->nonzero[i] |= 1u << k;
    }
  }
  f->n_grid = n;
  f->prepared = 1;
}

/* Memberships of x in n sets; the indices of those above 0 in on, their count returned. */
static int memberships(const fdi_mf *sets, int n, double x, double *m, int *on) {
  int count = 0;
  for (int i = 0; i < n; i++)
    if ((m[i] = mf_eval(&sets[i], x)) > 0.0) on[count++] = i;
  return count;
}

/* The clip levels from the premises that hold. */
static void fire(const fdi_fis *f, const double *m1, const int *on1, int n1, const double *m2,
                 const int *on2, int n2, double *level) {
  for (int k = 0; k < f->n_out; k++) level[k] = 0.0;
  /* only rules whose two premises both hold can raise a level above 0 */
  for (int a = 0; a < n1; a++)
    for (int b = 0; b < n2; b++) {
      int i = on1[a], j = on2[b], k = f->rule[i][j];
      if (k < 0 || k >= f->n_out) continue;
      double w = m1[i] < m2[j] ? m1[i] : m2[j];
      if (w > level[k]) level[k] = w;
    }
}

void fdi_fis_clip(const fdi_fis *f, double x1, double x2, double *level) {
  double m1[FDI_FUZZY_SETS], m2[FDI_FUZZY_SETS];
  int on1[FDI_FUZZY_SETS], on2[FDI_FUZZY_SETS];
  int n1 = memberships(f->in1, f->n1, x1, m1, on1), n2 = memberships(f->in2, f->n2, x2, m2, on2);
  fire(f, m1, on1, n1, m2, on2, n2, level);
}

double fdi_fis_aggregate(const fdi_fis *f, const double *level, double z) {
  double mu = 0.0;
  for (int k = 0; k < f->n_out; k++)
    if (level[k] > 0.0) mu = fmax(mu, fmin(level[k], fdi_mf_eval(&f->out[k], z)));
  return mu;
}

/* Breakpoints of the aggregated set over [lo, hi], sorted, so that it is linear between them. */
enum { MAX_PTS = 512 };

static void insert(double *pts, int *n, double z, double lo, double hi) {
  if (!(z >= lo && z <= hi) || *n >= MAX_PTS) return;
  int i = *n;
  while (i > 0 && pts[i - 1] > z) pts[i] = pts[i - 1], i--;
  pts[i] = z;
  (*n)++;
}

/* A set clipped at L on [a, b], where it is one line: its ends as limits from inside, from two
 * interior points (at a or b itself a set with a vertical edge has the other side's value). */
static void clipped_ends(const fdi_mf *m, double L, double a, double b, double *va, double *vb) {
  double q1 = fmin(L, fdi_mf_eval(m, a + 0.25 * (b - a))),
         q3 = fmin(L, fdi_mf_eval(m, a + 0.75 * (b - a)));
  *va = 1.5 * q1 - 0.5 * q3, *vb = 1.5 * q3 - 0.5 * q1;
}

static int breakpoints(const fdi_fis *f, const double *level, double *pts) {
  int n = 0;
  insert(pts, &n, f->lo, f->lo, f->hi);
  insert(pts, &n, f->hi, f->lo, f->hi);
  /* Sets that no rule fired add nothing to the aggregate: leave them out. */
  int act[FDI_FUZZY_SETS], na = 0;
  for (int k = 0; k < f->n_out; k++)
    if (level[k] > 0.0) act[na++] = k;
  for (int a = 0; a < na; a++) {
    int k = act[a];
    const fdi_mf *m = &f->out[k];
    for (int i = 0; i < m->n; i++) insert(pts, &n, m->x[i], f->lo, f->hi);
    /* Where a segment crosses its clip level. */
    for (int i = 1; i < m->n; i++) {
      double dy = m->y[i] - m->y[i - 1];
      if (dy == 0.0) continue;
      double t = (level[k] - m->y[i - 1]) / dy;
      if (t > 0.0 && t < 1.0)
        insert(pts, &n, m->x[i - 1] + t * (m->x[i] - m->x[i - 1]), f->lo, f->hi);
    }
  }
  /* Between those points each clipped set is linear; add where two of them cross. */
  int base = n;
  double tmp[MAX_PTS];
  for (int i = 0; i < base; i++) tmp[i] = pts[i];
  for (int s = 0; s + 1 < base && na > 1; s++) {
    double a = tmp[s], b = tmp[s + 1];
    if (b <= a) continue;
    for (int p = 0; p < na; p++)
      for (int r = p + 1; r < na; r++) {
        int k = act[p], l = act[r];
        double ka, kb, la, lb;
        clipped_ends(&f->out[k], level[k], a, b, &ka, &kb);
        clipped_ends(&f->out[l], level[l], a, b, &la, &lb);
        double da = ka - la, db = kb - lb;
        if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0))
          insert(pts, &n, a + (b - a) * da / (da - db), f->lo, f->hi);
      }
  }
  return n;
}

/* Adds the exact area and moment of a membership linear from (za, ma) to (zb, mb). */
static void add_linear(double za, double zb, double ma, double mb, double *area, double *moment) {
  double h = zb - za;
  *area += 0.5 * h * (ma + mb);
  *moment += h * (1.0 / 6.0) * (za * (2.0 * ma + mb) + zb * (ma + 2.0 * mb));
}

static void sort_small(double *t, int n) {
  for (int i = 1; i < n; i++)
    for (int j = i; j > 0 && t[j - 1] > t[j]; j--) {
      double x = t[j];
      t[j] = t[j - 1], t[j - 1] = x;
    }
}

static double min2(double a, double b) { return a < b ? a : b; }
static double max2(double a, double b) { return a > b ? a : b; }

/* An interval where one set k is above 0 (the box's two ends): linear, or two pieces meeting
 * at its clip level; the operations of centroid_interval's one-set case. */
static void interval_one_set(const fdi_fis *f, int i, int k, const double *level, double *area,
                             double *moment) {
  double L = level[k], x0 = f->v0[i][k], dv = f->v1[i][k] - x0;
  double t = (L - x0) * f->inv_dv[i][k];
  double za = f->grid[i], h = f->grid[i + 1] - za;
  double m0 = min2(L, x0), m1 = min2(L, x0 + dv);
  if (!(t > 0.0 && t < 1.0)) {
    add_linear(za, za + h, m0, m1, area, moment);
  } else {
    double zc = za + h * t;
    add_linear(za, zc, m0, L, area, moment);
    add_linear(zc, za + h, L, m1, area, moment);
  }
}

/* An interval where exactly two sets k0 < k1 are above 0 (in seed 000's box, every interval
 * but the two ends): what centroid_interval does, the same operations in the same order, with
 * the two sets in registers instead of gathered into arrays. */
static void interval_two_sets(const fdi_fis *f, int i, int k0, int k1, const double *level,
                              double *area, double *moment) {
  double L0 = level[k0], a0 = f->v0[i][k0], d0 = f->v1[i][k0] - a0;
  double L1 = level[k1], a1 = f->v0[i][k1], d1 = f->v1[i][k1] - a1;
  double c0 = (L0 - a0) * f->inv_dv[i][k0], c1 = (L1 - a1) * f->inv_dv[i][k1];
  double cut[4];
  int nc = 0;
  cut[nc++] = 0.0;
  if (c0 > 0.0 && c0 < 1.0) cut[nc++] = c0;
  if (c1 > 0.0 && c1 < 1.0) cut[nc++] = c1;
  if (nc == 3 && cut[1] > cut[2]) {
    double x = cut[1];
    cut[1] = cut[2], cut[2] = x;
  }
  cut[nc++] = 1.0;
  double za = f->grid[i], h = f->grid[i + 1] - za;
  double fa0 = min2(L0, a0 + d0 * cut[0]), fa1 = min2(L1, a1 + d1 * cut[0]);
  double mu_a = max2(max2(0.0, fa0), fa1);
  for (int c = 0; c + 1 < nc; c++) {
    double ta = cut[c], tb = cut[c + 1];
    double fb0 = min2(L0, a0 + d0 * tb), fb1 = min2(L1, a1 + d1 * tb);
    double mu_b = max2(max2(0.0, fb0), fb1);
    if (tb > ta) {
      double da = fa0 - fa1, db = fb0 - fb1, t_prev = ta, prev = mu_a;
      if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0)) { /* where the two cross */
        double tx = ta + (tb - ta) * da / (da - db);
        double mu = max2(max2(0.0, min2(L0, a0 + d0 * tx)), min2(L1, a1 + d1 * tx));
        if (tx > t_prev) add_linear(za + h * t_prev, za + h * tx, prev, mu, area, moment);
        t_prev = tx, prev = mu;
      }
      if (tb > t_prev) add_linear(za + h * t_prev, za + h * tb, prev, mu_b, area, moment);
    }
    fa0 = fb0, fa1 = fb1, mu_a = mu_b;
  }
}

/* Interval i of the grid where three or more sets are above 0 (one and two have their own
 * functions above, the same operations unrolled): each fired set k is min(L_k, v0 + dv t) for t
 * in [0, 1]. The clip levels split it where a set meets its level; between those splits every
 * clipped set is linear, and the aggregate (their max) changes line only where two of them
 * cross. Divisions are few (1 / dv is precomputed): a scan's cost is mostly here. */
static void centroid_interval(const fdi_fis *f, int i, unsigned sets, const double *level,
                              double *area, double *moment) {
  double L[FDI_FUZZY_SETS], v0[FDI_FUZZY_SETS], dv[FDI_FUZZY_SETS], cut[FDI_FUZZY_SETS + 2];
  int na = 0, nc = 0;
  cut[nc++] = 0.0;
  for (int k = 0; sets; k++, sets >>= 1) {
    if (!(sets & 1u)) continue;
    double x0 = f->v0[i][k];
    L[na] = level[k], v0[na] = x0, dv[na] = f->v1[i][k] - x0;
    double t = (L[na] - x0) * f->inv_dv[i][k];
    cut[nc] = t;
    nc += t > 0.0 && t < 1.0;
    na++;
  }
  double za = f->grid[i], h = f->grid[i + 1] - za;
  sort_small(cut + 1, nc - 1);
  cut[nc++] = 1.0;
  /* Every set at each cut point once (fa at a piece's left end, fb at its right end, which is
   * the next piece's left end), and the aggregate there: only the crossings are new points. */
  double fa[FDI_FUZZY_SETS], fb[FDI_FUZZY_SETS], mu_a = 0.0;
  for (int a = 0; a < na; a++) mu_a = max2(mu_a, fa[a] = min2(L[a], v0[a] + dv[a] * cut[0]));
  for (int c = 0; c + 1 < nc; c++) {
    double ta = cut[c], tb = cut[c + 1], mu_b = 0.0;
    for (int a = 0; a < na; a++) mu_b = max2(mu_b, fb[a] = min2(L[a], v0[a] + dv[a] * tb));
    if (tb > ta) {
      /* where two sets cross between ta and tb (each is one line there), in order */
      double t[FDI_FUZZY_SETS * FDI_FUZZY_SETS];
      int nt = 0;
      for (int p = 0; p < na; p++)
        for (int q = p + 1; q < na; q++) {
          double da = fa[p] - fa[q], db = fb[p] - fb[q];
          if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0))
            t[nt++] = ta + (tb - ta) * da / (da - db);
        }
      sort_small(t, nt);
      double t_prev = ta, prev = mu_a;
      for (int m = 0; m < nt; m++) {
        double mu = 0.0;
        for (int a = 0; a < na; a++) mu = max2(mu, min2(L[a], v0[a] + dv[a] * t[m]));
        if (t[m] > t_prev) add_linear(za + h * t_prev, za + h * t[m], prev, mu, area, moment);
        t_prev = t[m], prev = mu;
      }
      if (tb > t_prev) add_linear(za + h * t_prev, za + h * tb, prev, mu_b, area, moment);
    }
    for (int a = 0; a < na; a++) fa[a] = fb[a];
    mu_a = mu_b;
  }
}

/* The centroid for given clip levels, on the prepared grid. */
static double centroid_of_levels(const fdi_fis *f, const double *level) {
  unsigned fired = 0; /* sets no rule fired add nothing */
  for (int k = 0; k < f->n_out; k++) fired |= (unsigned)(level[k] > 0.0) << k;
  double area = 0.0, moment = 0.0;
  /* nor do the sets that are 0 all along an interval */
  for (int i = 0; fired && i + 1 < f->n_grid; i++)
    if (fired & f->nonzero[i]) {
      unsigned sets = fired & f->nonzero[i], rest = sets & (sets - 1);
      if (!rest) { /* one set: its index */
        int k = 0;
        while (!(sets >> k & 1u)) k++;
        interval_one_set(f, i, k, level, &area, &moment);
      } else if (!(rest & (rest - 1))) { /* two sets: their indices */
        int k0 = 0, k1;
        while (!(sets >> k0 & 1u)) k0++;
        k1 = k0 + 1;
        while (!(rest >> k1 & 1u)) k1++;
        interval_two_sets(f, i, k0, k1, level, &area, &moment);
      } else {
        centroid_interval(f, i, sets, level, &area, &moment);
      }
    }
  return area > 0.0 ? moment / area : 0.5 * (f->lo + f->hi);
}

double fdi_fis_centroid(const fdi_fis *f, double x1, double x2) {
  /* a system set up by hand and never prepared: the general method, as exact, no copy made */
  if (!f->prepared) return fdi_fis_centroid_reference(f, x1, x2);
  double level[FDI_FUZZY_SETS];
  fdi_fis_clip(f, x1, x2, level);
  return centroid_of_levels(f, level);
}

double fdi_fis_centroid_memo(const fdi_fis *f, fdi_fis_memo *m, double x1, double x2) {
  if (!f->prepared) return fdi_fis_centroid_reference(f, x1, x2);
  /* x1 where the first input's memberships are those of the last call, x2 the same: so are the
   * levels and the centroid (the estimator at rest: d_eps inside Null, lambda at a fixed point) */
  if (m->valid && x1 > m->lo1 && x1 < m->hi1 && x2 == m->x2) return m->value;
  double m1[FDI_FUZZY_SETS], level[FDI_FUZZY_SETS];
  int on1[FDI_FUZZY_SETS], n1 = memberships(f->in1, f->n1, x1, m1, on1);
  m->lo1 = -HUGE_VAL, m->hi1 = HUGE_VAL;
  for (int i = 0; i < f->n1; i++) mf_flat(&f->in1[i], x1, &m->lo1, &m->hi1);
  if (!m->have_x2 || !(x2 == m->x2)) {
    m->n2 = memberships(f->in2, f->n2, x2, m->m2, m->on2);
    m->x2 = x2;
    m->have_x2 = 1;
  }
  fire(f, m1, on1, n1, m->m2, m->on2, m->n2, level);
  int same = m->valid;
  for (int k = 0; k < f->n_out; k++) same &= level[k] == m->level[k];
  if (same) return m->value; /* the centroid is a function of the levels alone */
  for (int k = 0; k < f->n_out; k++) m->level[k] = level[k];
  m->valid = 1;
  return m->value = centroid_of_levels(f, level);
}

double fdi_fis_centroid_reference(const fdi_fis *f, double x1, double x2) {
  double level[FDI_FUZZY_SETS], pts[MAX_PTS];
  fdi_fis_clip(f, x1, x2, level);
  int n = breakpoints(f, level, pts);
  double area = 0.0, moment = 0.0;
  for (int i = 0; i + 1 < n; i++) {
    double a = pts[i], b = pts[i + 1];
    if (!(b > a)) continue;
    /* The aggregate's ends on this piece as limits from inside, from two interior points (it is
     * linear here): a set with a vertical edge jumps at a breakpoint, and its value at the
     * point itself belongs to one side only. */
    double q1 = fdi_fis_aggregate(f, level, a + 0.25 * (b - a)),
           q3 = fdi_fis_aggregate(f, level, a + 0.75 * (b - a));
    add_linear(a, b, 1.5 * q1 - 0.5 * q3, 1.5 * q3 - 0.5 * q1, &area, &moment);
  }
  return area > 0.0 ? moment / area : 0.5 * (f->lo + f->hi);
}

double fdi_fis_mean_of_maxima(const fdi_fis *f, double x1, double x2) {
  double level[FDI_FUZZY_SETS], pts[MAX_PTS], mu[MAX_PTS];
  fdi_fis_clip(f, x1, x2, level);
  int n = breakpoints(f, level, pts);
  double top = 0.0;
  for (int i = 0; i < n; i++) top = fmax(top, mu[i] = fdi_fis_aggregate(f, level, pts[i]));
  if (top <= 0.0) return 0.5 * (f->lo + f->hi);
  /* Plateaus at the top weigh by their length; without any, the top points count equally. */
  double len = 0.0, mom = 0.0, sum = 0.0;
  int count = 0;
  const double eps = 1e-12;
  for (int i = 0; i < n; i++) {
    if (mu[i] < top - eps) continue;
    sum += pts[i], count++;
    if (i + 1 < n && mu[i + 1] >= top - eps && pts[i + 1] > pts[i]) {
      double h = pts[i + 1] - pts[i];
      len += h, mom += h * 0.5 * (pts[i] + pts[i + 1]);
    }
  }
  return len > 0.0 ? mom / len : sum / count;
}
