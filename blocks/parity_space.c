/*
 * parity_space - Chow-Willsky parity-space residuals over a window of s + 1 samples.
 *
 * For x(k+1) = A x(k) + B u(k), y(k) = C x(k) + D u(k), stack the window
 *   Y_s(k) = [y(k-s); ...; y(k)],  U_s(k) = [u(k-s); ...; u(k)]
 * so that Y_s = O_s x(k-s) + H_s U_s, with O_s = [C; CA; ...; CA^s] and H_s the block
 * lower-triangular Toeplitz matrix of D and the Markov parameters C A^(i-j-1) B. The rows of the
 * parity matrix Omega span the left null space of O_s (Omega O_s = 0), so
 *
 *   R(k) = Omega (Y_s(k) - H_s U_s(k))
 *
 * is zero for any initial state when model and plant agree, and moves with additive faults.
 * Omega is given (`omega`) or computed at init as an orthonormal basis of that null space
 * (Gram-Schmidt, twice, against the range of O_s); `residuals` must equal its row count,
 * (s + 1) p - rank(O_s). Until the window is full, and while a BAD or non-finite sample is in
 * it, R holds and is marked BAD.
 */
#include <string.h>

#include "builtin.h"

enum { P_STATES, P_INPUTS, P_OUTPUTS, P_WINDOW, P_RESIDUALS, P_A, P_B, P_C, P_D, P_OMEGA };

static const double zero[] = {0.0};

static const fdi_param_desc params[] = {
    FDI_INT_PARAM(P_STATES, "states", 0, "model order n", .required = 1,
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 32),
    FDI_INT_PARAM(P_INPUTS, "inputs", 1, "number of inputs m", .limits = FDI_HAS_MIN | FDI_HAS_MAX,
                  .min = 1, .max = 16),
    FDI_INT_PARAM(P_OUTPUTS, "outputs", 1, "number of outputs p",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 16),
    FDI_INT_PARAM(P_WINDOW, "s", 0, "window order: s + 1 samples", .required = 1,
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = 32),
    FDI_INT_PARAM(P_RESIDUALS, "residuals", 0,
                  "parity relations: (s + 1) p - rank(O_s), the R width", .required = 1,
                  .limits = FDI_HAS_MIN, .min = 1),
    [P_A] = {.name = "A",
             .kind = FDI_PARAM_REAL_ARRAY,
             .required = 1,
             .min_len = 1,
             .description = "n x n, row-major"},
    [P_B] = {.name = "B",
             .kind = FDI_PARAM_REAL_ARRAY,
             .required = 1,
             .min_len = 1,
             .description = "n x m, row-major"},
    [P_C] = {.name = "C",
             .kind = FDI_PARAM_REAL_ARRAY,
             .required = 1,
             .min_len = 1,
             .description = "p x n, row-major"},
    FDI_MATRIX_PARAM(P_D, "D", zero, "p x m, row-major (one 0 for none)"),
    FDI_MATRIX_PARAM(P_OMEGA, "omega", zero,
                     "parity matrix, residuals x (s + 1) p (one 0: computed)"),
};

static const fdi_port_desc inputs[] = {
    {.name = "U", .width_param = "inputs", .description = "plant inputs, as applied"},
    {.name = "Y", .width_param = "outputs", .description = "measured plant outputs"},
};
static const fdi_port_desc outputs[] = {
    {.name = "R", .width_param = "residuals", .description = "parity residuals"},
};

typedef struct {
  int n, m, p, s, nr, rows, cols; /* rows = (s+1) p, cols = (s+1) m */
  int filled, head;               /* samples in the window; slot of the oldest */
  double *omega;                  /* nr x rows */
  double *h;                      /* rows x cols */
  double *ybuf, *ubuf;            /* rings of s+1 samples */
  uint8_t *bad;                   /* ring: sample had a BAD element */
  double *work;                   /* rows */
} pspace_state;

static void dims(const fdi_param_value *p, int *n, int *m, int *q, int *s, int *nr) {
  *n = (int)p[P_STATES].integer, *m = (int)p[P_INPUTS].integer, *q = (int)p[P_OUTPUTS].integer;
  *s = (int)p[P_WINDOW].integer, *nr = (int)p[P_RESIDUALS].integer;
}

static size_t pspace_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  int n, m, q, s, nr;
  dims(p, &n, &m, &q, &s, &nr);
  size_t rows = (size_t)(s + 1) * (size_t)q, cols = (size_t)(s + 1) * (size_t)m;
  /* omega, h, ybuf, ubuf, work, and scratch for O_s and its basis at init */
  size_t doubles =
      (size_t)nr * rows + rows * cols + rows + cols + rows + 2 * rows * rows + rows * (size_t)n;
  return doubles * sizeof(double) + (size_t)(s + 1);
}

/* Orthogonalises v against the k orthonormal rows of Q (length len), twice; returns |v|. */
static double orthogonalise(double *v, const double *Q, int k, int len) {
  for (int pass = 0; pass < 2; pass++)
    for (int r = 0; r < k; r++) {
      double d = 0.0;
      for (int i = 0; i < len; i++) d += Q[r * len + i] * v[i];
      for (int i = 0; i < len; i++) v[i] -= d * Q[r * len + i];
    }
  double nrm = 0.0;
  for (int i = 0; i < len; i++) nrm += v[i] * v[i];
  return sqrt(nrm);
}

static void pspace_reset(void *state) {
  pspace_state *s = state;
  s->filled = s->head = 0;
}

static fdi_status pspace_init(void *state, fdi_init_ctx *ctx) {
  pspace_state *st = state;
  const fdi_param_value *p = ctx->params;
  int n, m, q, s, nr;
  dims(p, &n, &m, &q, &s, &nr);
  int rows = (s + 1) * q, cols = (s + 1) * m;
  *st = (pspace_state){.n = n, .m = m, .p = q, .s = s, .nr = nr, .rows = rows, .cols = cols};
  double *mem = ctx->extra;
  st->omega = mem, mem += nr * rows;
  st->h = mem, mem += rows * cols;
  st->ybuf = mem, mem += rows;
  st->ubuf = mem, mem += cols;
  st->work = mem, mem += rows;
  double *basis = mem, *cand = mem + rows * rows, *O = mem + 2 * rows * rows;
  st->bad = (uint8_t *)(O + rows * n);
  const struct {
    int param, r, c;
    const char *shape;
  } shapes[] = {
      {P_A, n, n, "n x n"}, {P_B, n, m, "n x m"}, {P_C, q, n, "p x n"}, {P_D, q, m, "p x m"}};
  for (int i = 0; i < 4; i++) {
    const fdi_param_value *v = &p[shapes[i].param];
    int ok = v->len == shapes[i].r * shapes[i].c ||
             (shapes[i].param == P_D && v->len == 1 && v->array[0] == 0.0);
    if (!ok)
      return fdi_param_error(ctx, shapes[i].param, "has %d elements; %s = %d x %d needs %d", v->len,
                             shapes[i].shape, shapes[i].r, shapes[i].c, shapes[i].r * shapes[i].c);
  }
  const double *A = p[P_A].array, *B = p[P_B].array, *C = p[P_C].array, *D = p[P_D].array;
  int has_d = p[P_D].len > 1 || D[0] != 0.0;
  /* O_s, block row i = C A^i; CA holds C A^i as it goes (p x n). */
  double CA[16 * 32], next[16 * 32];
  memcpy(CA, C, (size_t)(q * n) * sizeof *C);
  for (int i = 0; i <= s; i++) {
    memcpy(&O[i * q * n], CA, (size_t)(q * n) * sizeof *CA);
    for (int r = 0; r < q; r++)
      for (int c = 0; c < n; c++) {
        double v = 0.0;
        for (int k = 0; k < n; k++) v += CA[r * n + k] * A[k * n + c];
        next[r * n + c] = v;
      }
    memcpy(CA, next, (size_t)(q * n) * sizeof *CA);
  }
  /* H_s: block (i, j) = D for i = j, C A^(i-j-1) B for i > j. */
  memset(st->h, 0, (size_t)(rows * cols) * sizeof(double));
  for (int i = 0; i <= s; i++)
    for (int j = 0; j <= i; j++)
      for (int r = 0; r < q; r++)
        for (int c = 0; c < m; c++) {
          double v = 0.0;
          if (i == j)
            v = has_d ? D[r * m + c] : 0.0;
          else
            for (int k = 0; k < n; k++) v += O[((i - j - 1) * q + r) * n + k] * B[k * m + c];
          st->h[(i * q + r) * cols + j * m + c] = v;
        }
  const fdi_param_value *om = &p[P_OMEGA];
  if (om->len == 1 && om->array[0] == 0.0) {
    /* Orthonormal basis of range(O_s) from its columns, then of its complement. */
    int rank = 0;
    double scale = 0.0;
    for (int i = 0; i < rows * n; i++) scale = fmax(scale, fabs(O[i]));
    for (int c = 0; c < n; c++) {
      for (int i = 0; i < rows; i++) cand[i] = O[i * n + c];
      double nrm = orthogonalise(cand, basis, rank, rows);
      if (nrm > 1e-10 * (scale > 0.0 ? scale : 1.0)) {
        for (int i = 0; i < rows; i++) basis[rank * rows + i] = cand[i] / nrm;
        rank++;
      }
    }
    if (rows - rank != nr)
      return fdi_param_error(ctx, P_RESIDUALS,
                             "is %d, but (s + 1) p - rank(O_s) = %d x %d - %d = %d relations exist",
                             nr, s + 1, q, rank, rows - rank);
    int k = rank;
    for (int e = 0; e < rows && k < rows; e++) {
      memset(cand, 0, (size_t)rows * sizeof *cand);
      cand[e] = 1.0;
      double nrm = orthogonalise(cand, basis, k, rows);
      if (nrm > 1e-8) {
        for (int i = 0; i < rows; i++) basis[k * rows + i] = cand[i] / nrm;
        k++;
      }
    }
    memcpy(st->omega, &basis[rank * rows], (size_t)(nr * rows) * sizeof(double));
  } else {
    if (om->len != nr * rows)
      return fdi_param_error(ctx, P_OMEGA,
                             "has %d elements; residuals x (s + 1) p = %d x %d needs %d", om->len,
                             nr, rows, nr * rows);
    memcpy(st->omega, om->array, (size_t)(nr * rows) * sizeof(double));
  }
  pspace_reset(st);
  return FDI_OK;
}

static void pspace_step(void *state, const fdi_io *io) {
  pspace_state *st = state;
  const fdi_signal *U = io->in[0], *Y = io->in[1];
  int slot = st->filled <= st->s ? st->filled : st->head, bad = 0;
  uint8_t q = FDI_GOOD;
  for (int j = 0; j < st->m; j++) {
    bad |= !fdi_usable(&U[j]);
    q = fdi_worst(q, U[j].q);
    st->ubuf[slot * st->m + j] = U[j].v;
  }
  for (int i = 0; i < st->p; i++) {
    bad |= !fdi_usable(&Y[i]);
    q = fdi_worst(q, Y[i].q);
    st->ybuf[slot * st->p + i] = Y[i].v;
  }
  st->bad[slot] = (uint8_t)bad;
  if (st->filled <= st->s)
    st->filled++;
  else
    st->head = (st->head + 1) % (st->s + 1);
  int any_bad = 0;
  for (int w = 0; w < st->filled; w++) any_bad |= st->bad[w];
  if (st->filled <= st->s || any_bad) {
    for (int r = 0; r < st->nr; r++) io->out[0][r].q = FDI_BAD;
    return;
  }
  /* work = Y_s - H_s U_s, window in time order from the oldest slot. */
  int oldest = st->head;
  for (int i = 0; i <= st->s; i++) {
    int si = (oldest + i) % (st->s + 1);
    for (int r = 0; r < st->p; r++) {
      double v = st->ybuf[si * st->p + r];
      const double *hrow = &st->h[(i * st->p + r) * st->cols];
      for (int j = 0; j <= i; j++) {
        int sj = (oldest + j) % (st->s + 1);
        for (int c = 0; c < st->m; c++) v -= hrow[j * st->m + c] * st->ubuf[sj * st->m + c];
      }
      st->work[i * st->p + r] = v;
    }
  }
  for (int r = 0; r < st->nr; r++) {
    double v = 0.0;
    for (int i = 0; i < st->rows; i++) v += st->omega[r * st->rows + i] * st->work[i];
    fdi_set(&io->out[0][r], v, q);
  }
}

const fdi_block_type fdi_type_parity_space = {
    .name = "parity_space",
    .summary = "Chow-Willsky parity-space residuals over a window, parity matrix given or computed",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(pspace_state),
    .extra_size = pspace_extra,
    .init = pspace_init,
    .step = pspace_step,
    .reset = pspace_reset,
};
