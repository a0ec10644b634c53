/*
 * bench.c - what a scan costs. Prints one line per figure in a stable format:
 *
 *   bench <name> <value> <unit>
 *
 * Each block is timed in a diagram of its own (source -> block), as the engine runs it,
 * so the figure includes the copy-in of its inputs; "scan.overhead" is the same diagram with
 * only the source. Median of 7 repeats of 50000 scans. docs/performance.md records results.
 * `bench lcm` prints only the LCM lockstep figures; `bench auth` only the authentication's;
 * `bench glr` the glr block's beside the scan overhead.
 */
#define _GNU_SOURCE /* sched_setaffinity */
#include <errno.h>
#include <poll.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <modbus.h>
#include <unistd.h>

#include <fdi/fdi.h>
#include <fdi/plant.h>
#include <fdi/sim.h>

#include <sodium.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "../live/auth.h"
#include "../live/wire.h"
#include "../tests/alloc_counter.h"
#include "fdi_signals_t.h"

enum { REPEATS = 7, SCANS = 50000 };

/* Every config here may name plants: libfdi-sim's types in each engine's registry. */
static const fdi_load_options plants = {.add_types = fdi_sim_add_types};

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Median ns per tick of a diagram. */
static double ns_per_tick(const char *cfg) {
  char err[FDI_ERR_LEN];
  fdi_engine *e = fdi_engine_load_string(cfg, "bench", &plants, err, sizeof err);
  if (!e) {
    fprintf(stderr, "bench: %s\n", err);
    exit(1);
  }
  double t[REPEATS];
  fdi_engine_run(e, SCANS / 10, 0.0); /* warm up */
  for (int r = 0; r < REPEATS; r++) {
    double t0 = now_s();
    fdi_engine_run(e, SCANS, 0.0);
    t[r] = (now_s() - t0) / SCANS * 1e9;
  }
  fdi_engine_free(e);
  qsort(t, REPEATS, sizeof t[0], cmp_double);
  return t[REPEATS / 2];
}

static void bench_block(const char *name, const char *block_cfg, const char *wiring) {
  char cfg[2048];
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.1;\n"
           "blocks = ( { name = \"src\"; type = \"source.sine\"; frequency = 0.1; } %s%s );\n"
           "connections = [ %s ];\n",
           block_cfg[0] ? ", " : "", block_cfg, wiring);
  printf("bench %-24s %8.1f ns/scan\n", name, ns_per_tick(cfg));
}

/* A file (a config, an identified model's parameters) into buf; 0 when it cannot be read. */
static int read_file(const char *path, char *buf, size_t len) {
  FILE *f = fopen(path, "r");
  if (!f) {
    fprintf(stderr, "bench: cannot open %s\n", path);
    return 0;
  }
  size_t n = fread(buf, 1, len - 1, f);
  fclose(f);
  buf[n] = '\0';
  return 1;
}

/* The glr block at the diesel bank's settings (configs/diesel/glr.inc: VARX of order 24 on 3
 * residuals, 3 hypotheses, 140 candidate onsets, a test sample every 5 scans), and the same
 * evaluated at every scan: the figure per scan. */
static void bench_glr(void) {
  static char inc[1 << 14], cfg[1 << 15];
  if (!read_file("configs/diesel/glr.inc", inc, sizeof inc)) return;
  for (int every = 0; every < 2; every++) {
    char *d = strstr(inc, "decimate = ");
    if (!d) {
      fprintf(stderr, "bench: configs/diesel/glr.inc names no decimate\n");
      return;
    }
    if (every) { /* decimate = N -> decimate = 1, blanks where N's other digits were */
      char *n = d + strlen("decimate = ");
      size_t digits = strspn(n, "0123456789");
      if (digits == 0) return;
      n[0] = '1';
      memset(n + 1, ' ', digits - 1);
    }
    snprintf(
        cfg, sizeof cfg,
        "base_tick = 0.1;\n"
        "blocks = ( { name = \"src\"; type = \"source.sine\"; frequency = 0.1; },\n"
        "  { name = \"b\"; type = \"glr\"; width = 3; faults = 3;\n"
        "    directions = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0, 1.0];\n"
        "    window = 1400.0; spacing = 10.0;\n%s } );\n"
        "connections = [ \"src.OUT -> b.R[0]\", \"src.OUT -> b.R[1]\", \"src.OUT -> b.R[2]\" ];\n",
        inc);
    printf("bench %-24s %8.1f ns/scan\n", every ? "block.glr(diesel,every)" : "block.glr(diesel)",
           ns_per_tick(cfg));
  }
}

/* A whole config file, scans per second. */
static void bench_config(const char *name, const char *path) {
  static char text[1 << 16];
  if (!read_file(path, text, sizeof text)) return;
  double ns = ns_per_tick(text);
  printf("bench %-24s %8.1f ns/scan (%.2g scans/s)\n", name, ns, 1e9 / ns);
}

/* The ts block at seed 002's size (K = 7, n = 3, 5 inputs: 18 regressors), the parameters of
 * configs/diesel/r3.ts, one-step mode, driven by a sine on every input; and the whole diesel
 * bank diagram (plant, noise, three estimators, thresholds, isolation) in scans per second. */
static void bench_ts(void) {
  static char params[1 << 16], cfg[1 << 17];
  if (!read_file("configs/diesel/r3.ts", params, sizeof params)) return;
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.1;\n"
           "blocks = ( { name = \"src\"; type = \"source.sine\"; frequency = 0.01; "
           "amplitude = 10.0; offset = 60.0; },\n"
           "{ name = \"b\"; type = \"ts\";\n%s\n} );\n"
           "connections = [ \"src.OUT -> b.Y\", \"src.OUT -> b.U[0]\", \"src.OUT -> b.U[1]\", "
           "\"src.OUT -> b.U[2]\", \"src.OUT -> b.U[3]\", \"src.OUT -> b.U[4]\" ];\n",
           params);
  double with = ns_per_tick(cfg);
  double without = ns_per_tick("base_tick = 0.1;\n"
                               "blocks = ( { name = \"src\"; type = \"source.sine\"; "
                               "frequency = 0.01; } );\n");
  printf("bench %-24s %8.1f ns/evaluation (scan %.1f minus the source alone %.1f)\n",
         "block.ts(K7,n3,m5)", with - without, with, without);
  char err[FDI_ERR_LEN];
  fdi_engine *e = fdi_engine_load("configs/diesel/diesel_bank.cfg", &plants, err, sizeof err);
  if (!e) {
    fprintf(stderr, "bench: %s\n", err);
    return;
  }
  double t0 = now_s();
  fdi_engine_run(e, 20000, 0.0);
  double s = (now_s() - t0) / 20000;
  fdi_engine_free(e);
  printf("bench %-24s %8.1f us/scan (%.3g scans/s, %.0fx real time at 0.1 s)\n", "diesel_bank",
         s * 1e6, 1.0 / s, 0.1 / s);
}

/* The diesel bank's scan beside the three-tank LQ diagram's, taken in turn in one run:
 * the ratio is the issue's figure. Where the bank's time goes: the engine alone (its config
 * for recording identification data: drive cycle, TVA loop, plant, noise), the model's
 * right-hand side by itself, and the integrator's counters per scan. */
static fdi_engine *load_or_exit(const char *path) {
  char err[FDI_ERR_LEN];
  fdi_engine *e = fdi_engine_load(path, &plants, err, sizeof err);
  if (!e) {
    fprintf(stderr, "bench: %s\n", err);
    exit(1);
  }
  return e;
}

/* us a scan over `scans` scans from the start; with st, the solver's counters of its plant
 * block "eng" and the plant's number of states. */
static double us_per_scan(const char *path, long scans, fdi_plant_stats *st, int *n_states) {
  fdi_engine *e = load_or_exit(path);
  double t0 = now_s();
  fdi_engine_run(e, scans, 0.0);
  double s = (now_s() - t0) / (double)scans;
  if (st) {
    const void *ps = fdi_engine_block_state(e, fdi_engine_find_block(e, "eng"));
    fdi_plant_get_stats(ps, st);
    *n_states = fdi_plant_model_of(ps)->n_states;
  }
  fdi_engine_free(e);
  return s * 1e6;
}

static double diesel_rhs_ns(void) {
  fdi_engine *e = load_or_exit("configs/diesel/diesel_record.cfg");
  fdi_engine_run(e, 3000, 0.0); /* a point of the drive cycle, not the rest point */
  const void *ps = fdi_engine_block_state(e, fdi_engine_find_block(e, "eng"));
  const fdi_plant_model *m = fdi_plant_model_of(ps);
  double x[16], dx[16], sum = 0.0;
  memcpy(x, fdi_plant_state_of(ps), (size_t)m->n_states * sizeof x[0]);
  enum { N = 200000 };
  double t0 = now_s();
  for (int k = 0; k < N; k++) {
    x[0] += 1e-12; /* a new point each time, so nothing is hoisted */
    m->rhs(0.0, x, fdi_plant_input_of(ps), dx, fdi_plant_data_of(ps));
    sum += dx[0];
  }
  double ns = (now_s() - t0) / N * 1e9;
  fdi_engine_free(e);
  if (sum == 42.0) printf(" "); /* keep the results live */
  return ns;
}

/* CVODE's own cost on this problem: the diesel's linearisation at a point of the drive cycle,
 * dx/dt = A (x - x0) + B (u(t) - u0) with u(t) the inputs the plant block received scan by
 * scan, at the plant's tolerances on the same (absolute) states, restarted each scan as the
 * plant is, with A as the analytic Jacobian.
 * Its right-hand side is a 7 x 7 product (tens of ns): what a scan costs here is the solver's
 * own work at the stiffness and accuracy of the real model, which no faster model can remove. */
enum { LIN_MAX = 8, LIN_MAXU = 8 };
typedef struct {
  int n;
  double A[LIN_MAX * LIN_MAX], b[LIN_MAX], x0[LIN_MAX];
} linear_model;

static int linear_rhs(sunrealtype t, N_Vector x, N_Vector dx, void *user) {
  (void)t;
  const linear_model *lm = user;
  const double *xv = N_VGetArrayPointer(x);
  double *d = N_VGetArrayPointer(dx);
  for (int i = 0; i < lm->n; i++) {
    double s = lm->b[i];
    for (int j = 0; j < lm->n; j++) s += lm->A[i * lm->n + j] * (xv[j] - lm->x0[j]);
    d[i] = s;
  }
  return 0;
}

static int linear_jac(sunrealtype t, N_Vector x, N_Vector fx, SUNMatrix J, void *user, N_Vector t1,
                      N_Vector t2, N_Vector t3) {
  (void)t, (void)x, (void)fx, (void)t1, (void)t2, (void)t3;
  const linear_model *lm = user;
  for (int i = 0; i < lm->n; i++)
    for (int j = 0; j < lm->n; j++) SM_ELEMENT_D(J, i, j) = lm->A[i * lm->n + j];
  return 0;
}

typedef struct {
  double us, steps, rhs, setups, rtol, atol;
} solver_floor;

static solver_floor diesel_cvode_floor(long scans) {
  solver_floor out = {0};
  fdi_engine *e = load_or_exit("configs/diesel/diesel_record.cfg");
  fdi_engine_run(e, 3000, 0.0);
  const void *ps = fdi_engine_block_state(e, fdi_engine_find_block(e, "eng"));
  const fdi_plant_model *m = fdi_plant_model_of(ps);
  int n = m->n_states, nu = m->n_inputs;
  /* (the linearisation covers the dynamic states only: all of them here) */
  if (n > LIN_MAX || nu > LIN_MAXU || (m->n_dynamic && m->n_dynamic != n)) {
    fprintf(stderr, "bench: diesel_air.cvode_floor: %d states, %d inputs: not measured\n", n, nu);
    fdi_engine_free(e);
    return out;
  }
  linear_model lm = {.n = n};
  double B[LIN_MAX * LIN_MAXU], C[64 * LIN_MAX], D[64 * LIN_MAXU], u0[LIN_MAXU];
  memcpy(u0, fdi_plant_input_of(ps), (size_t)nu * sizeof u0[0]);
  memcpy(lm.x0, fdi_plant_state_of(ps), (size_t)n * sizeof lm.x0[0]);
  char rtol[64] = "", atol[64] = ""; /* the plant block's own tolerances */
  if (fdi_engine_get_param(e, "eng.rtol", rtol, sizeof rtol) != FDI_OK ||
      fdi_engine_get_param(e, "eng.atol", atol, sizeof atol) != FDI_OK || m->n_outputs > 64 ||
      fdi_plant_linearize(m, fdi_plant_data_of(ps), fdi_plant_state_of(ps), u0, lm.A, B, C, D)) {
    fprintf(stderr, "bench: diesel_air.cvode_floor: no tolerances or linearisation of 'eng': "
                    "not measured\n");
    fdi_engine_free(e);
    return out;
  }
  double *u = malloc((size_t)scans * nu * sizeof *u);
  for (long k = 0; u && k < scans; k++) { /* the inputs the plant saw, scan by scan */
    fdi_engine_tick(e);
    memcpy(u + k * nu, fdi_plant_input_of(ps), (size_t)nu * sizeof *u);
  }
  fdi_engine_free(e);
  SUNContext sun = NULL;
  N_Vector x = NULL;
  SUNMatrix J = NULL;
  SUNLinearSolver LS = NULL;
  void *cv = NULL;
  if (!u || SUNContext_Create(NULL, &sun) || !(x = N_VNew_Serial(n, sun)) ||
      !(J = SUNDenseMatrix(n, n, sun)) || !(LS = SUNLinSol_Dense(x, J, sun)) ||
      !(cv = CVodeCreate(CV_BDF, sun)))
    goto out;
  N_VEnableFusedOps_Serial(x, SUNTRUE);
  memcpy(N_VGetArrayPointer(x), lm.x0, (size_t)n * sizeof lm.x0[0]);
  CVodeInit(cv, linear_rhs, 0.0, x);
  CVodeSStolerances(cv, atof(rtol), atof(atol));
  CVodeSetUserData(cv, &lm);
  CVodeSetMaxNumSteps(cv, 100000);
  CVodeSetLinearSolver(cv, LS, J);
  CVodeSetJacFn(cv, linear_jac);
  double t = 0.0, t0 = now_s();
  long steps = 0, rhs = 0, setups = 0;
  for (long k = 0; k < scans; k++) {
    for (int i = 0; i < n; i++) {
      lm.b[i] = 0.0;
      for (int j = 0; j < nu; j++) lm.b[i] += B[i * nu + j] * (u[k * nu + j] - u0[j]);
    }
    CVodeReInit(cv, t, x);
    CVodeSetStopTime(cv, t + 0.1);
    sunrealtype tret;
    if (CVode(cv, t + 0.1, x, &tret, CV_NORMAL) < 0) {
      fprintf(stderr, "bench: diesel_air.cvode_floor: CVODE failed at t = %g s\n", t);
      goto out;
    }
    t = tret;
    long v[3];
    CVodeGetNumSteps(cv, &v[0]);
    CVodeGetNumRhsEvals(cv, &v[1]);
    CVodeGetNumLinSolvSetups(cv, &v[2]);
    steps += v[0], rhs += v[1], setups += v[2];
  }
  out.us = (now_s() - t0) / (double)scans * 1e6;
  out.steps = (double)steps / (double)scans, out.rhs = (double)rhs / (double)scans;
  out.setups = (double)setups / (double)scans;
  out.rtol = atof(rtol), out.atol = atof(atol);
out:
  if (cv) CVodeFree(&cv);
  if (LS) SUNLinSolFree(LS);
  if (J) SUNMatDestroy(J);
  if (x) N_VDestroy(x);
  if (sun) SUNContext_Free(&sun);
  free(u);
  return out;
}

static void bench_diesel(void) {
  double bank[REPEATS], eng[REPEATS], lq[REPEATS], ratio[REPEATS], fl[REPEATS], fl_ratio[REPEATS];
  solver_floor floor_st = {0};
  fdi_plant_stats st = {0};
  int nx = 0;
  enum { BANK_SCANS = 10000 };
  for (int r = 0; r < REPEATS; r++) {
    bank[r] = us_per_scan("configs/diesel/diesel_bank.cfg", BANK_SCANS, &st, &nx);
    eng[r] = us_per_scan("configs/diesel/diesel_record.cfg", BANK_SCANS, NULL, NULL);
    lq[r] = us_per_scan("configs/three_tank_lq.cfg", 50000, NULL, NULL);
    floor_st = diesel_cvode_floor(BANK_SCANS);
    fl[r] = floor_st.us;
    ratio[r] = bank[r] / lq[r];
    fl_ratio[r] = fl[r] / lq[r];
  }
  double rhs = diesel_rhs_ns();
  qsort(bank, REPEATS, sizeof bank[0], cmp_double);
  qsort(eng, REPEATS, sizeof eng[0], cmp_double);
  qsort(lq, REPEATS, sizeof lq[0], cmp_double);
  qsort(ratio, REPEATS, sizeof ratio[0], cmp_double);
  qsort(fl, REPEATS, sizeof fl[0], cmp_double);
  qsort(fl_ratio, REPEATS, sizeof fl_ratio[0], cmp_double);
  printf("bench %-24s %8.2f us/scan (1000 s of drive cycle from rest, loaded each time)\n",
         "diesel_bank", bank[REPEATS / 2]);
  printf("bench %-24s %8.2f us/scan (the same without the estimators, thresholds, isolation)\n",
         "diesel_engine", eng[REPEATS / 2]);
  printf("bench %-24s %8.1f ns/evaluation\n", "diesel_air.rhs", rhs);
  /* CVODE's counts leave out the Jacobian's difference quotients: one evaluation a state */
  double n = BANK_SCANS, jac_rhs = (double)nx * (double)st.jac_evals / n;
  printf("bench %-24s %8.2f steps, %.2f rhs evaluations (%.2f of them for %.2f Jacobians), "
         "%.2f LU factorisations a scan (%s)\n",
         "diesel_air.solver", st.steps / n, st.rhs_evals / n + jac_rhs, jac_rhs, st.jac_evals / n,
         st.lin_setups / n, st.solver);
  printf("bench %-24s %8.2f us/scan, %.2f steps, %.2f rhs evaluations, %.2f LU "
         "factorisations a scan (CVODE BDF on the linearised model, the same inputs, rtol %g, "
         "atol %g)\n",
         "diesel_air.cvode_floor", fl[REPEATS / 2], floor_st.steps, floor_st.rhs, floor_st.setups,
         floor_st.rtol, floor_st.atol);
  printf("bench %-24s %8.2f us/scan\n", "diagram.three_tank_lq", lq[REPEATS / 2]);
  printf("bench %-24s %8.2f (median of %d pairs, range %.2f-%.2f)\n", "diesel_bank/three_tank_lq",
         ratio[REPEATS / 2], REPEATS, ratio[0], ratio[REPEATS - 1]);
  printf("bench %-24s %8.2f (median of %d pairs, range %.2f-%.2f)\n", "cvode_floor/three_tank_lq",
         fl_ratio[REPEATS / 2], REPEATS, fl_ratio[0], fl_ratio[REPEATS - 1]);
}

/* Replaces the first `from` in buf (of size len) by `to`; 0 when there is none or no room. */
static int replace_once(char *buf, size_t len, const char *from, const char *to) {
  char *c = strstr(buf, from);
  size_t nf = strlen(from), nt = strlen(to), rest = strlen(c ? c + nf : "");
  if (!c || (size_t)(c - buf) + nt + rest + 1 > len) return 0;
  memmove(c + nt, c + nf, rest + 1);
  memcpy(c, to, nt);
  return 1;
}

/* The parity study's diagram (configs/three_tank_parity.cfg, the config of bench/
 * parity_study_numpy.py's comparison): its scan, the same diagram with the plant's three levels
 * held by constants (what the blocks cost without the integration), one load of the config (fdi
 * mc's first run of a cell in a worker) and one reseed (its next runs). */
static void bench_parity(void) {
  static char text[1 << 16], held[1 << 16];
  if (!read_file("configs/three_tank_parity.cfg", text, sizeof text)) return;
  const char *tank =
      "{ name = \"tank\"; type = \"plant.three_tank\"; h0 = [400.0, 300.0, 200.0]; },";
  char *at = strstr(text, tank);
  if (!at) {
    fprintf(stderr, "bench: configs/three_tank_parity.cfg: no tank block as expected\n");
    return;
  }
  /* the levels as constants, the plant's connections and its place in the task changed */
  snprintf(held, sizeof held, "%.*s%s%s", (int)(at - text), text,
           "{ name = \"tank_h1\"; type = \"constant\"; value = 400.0; }, "
           "{ name = \"tank_h2\"; type = \"constant\"; value = 300.0; }, "
           "{ name = \"tank_h3\"; type = \"constant\"; value = 200.0; },",
           at + strlen(tank));
  const char *edits[][2] = {{"\"tank.H1 ->", "\"tank_h1.OUT ->"},
                            {"\"tank.H2 ->", "\"tank_h2.OUT ->"},
                            {"\"tank.H3 ->", "\"tank_h3.OUT ->"},
                            {"\"lq.U[0] -> tank.Q1\", ", ""},
                            {"\"lq.U[1] -> tank.Q2\", ", ""},
                            {"\"tank\", ", "\"tank_h1\", \"tank_h2\", \"tank_h3\", "}};
  for (size_t i = 0; i < sizeof edits / sizeof edits[0]; i++)
    if (!replace_once(held, sizeof held, edits[i][0], edits[i][1])) {
      fprintf(stderr, "bench: configs/three_tank_parity.cfg: no '%s'\n", edits[i][0]);
      return;
    }
  double t_whole = ns_per_tick(text), t_held = ns_per_tick(held);
  double t0 = now_s();
  enum { LOADS = 200 };
  for (int i = 0; i < LOADS; i++) fdi_engine_free(load_or_exit("configs/three_tank_parity.cfg"));
  double load = (now_s() - t0) / LOADS;
  /* what fdi mc does instead for a cell's next run: the same engine drawn with another seed */
  fdi_engine *e = load_or_exit("configs/three_tank_parity.cfg");
  t0 = now_s();
  for (int i = 0; i < LOADS; i++) fdi_engine_reseed(e, (uint64_t)i + 2);
  double reseed = (now_s() - t0) / LOADS;
  fdi_engine_free(e);
  printf("bench %-24s %8.1f ns/scan\n", "diagram.three_tank_parity", t_whole);
  printf("bench %-24s %8.1f ns/scan (the plant's levels held by constants)\n",
         "diagram.parity(no plant)", t_held);
  printf("bench %-24s %8.1f us/load\n", "load.three_tank_parity", load * 1e6);
  printf("bench %-24s %8.1f us/reseed (fdi mc's next run of a cell, instead of a load)\n",
         "reseed.three_tank_parity", reseed * 1e6);
}

static double run_seconds(const char *cmd) {
  double t0 = now_s();
  if (system(cmd) != 0) return -1.0;
  return now_s() - t0;
}

/* The frm block at seed 001's size (3 regressors of 5 sets, 7 output sets: configs/vehicle/
 * ay.frm), switched mode, driven by a sine; and `fdi identify frm` per iteration on a 120 s lap
 * (2997 samples): RLS passes (125 cells) and gradient steps, from the difference of two runs. */
static void bench_frm(void) {
  static char params[1 << 16], cfg[1 << 17];
  if (!read_file("configs/vehicle/ay.frm", params, sizeof params)) return;
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.04;\n"
           "blocks = ( { name = \"src\"; type = \"source.sine\"; frequency = 0.2; "
           "amplitude = 40.0; },\n"
           "{ name = \"g\"; type = \"gain\"; k = 0.1; },\n"
           "{ name = \"b\"; type = \"frm\"; mode = \"switched\";\n%s\n} );\n"
           "connections = [ \"src.OUT -> g.IN\", \"g.OUT -> b.Y\", \"src.OUT -> b.U\" ];\n",
           params);
  double with = ns_per_tick(cfg);
  double without = ns_per_tick("base_tick = 0.04;\n"
                               "blocks = ( { name = \"src\"; type = \"source.sine\"; "
                               "frequency = 0.2; }, { name = \"g\"; type = \"gain\"; } );\n"
                               "connections = [ \"src.OUT -> g.IN\" ];\n");
  printf("bench %-24s %8.1f ns/evaluation (scan %.1f minus source and gain %.1f)\n",
         "block.frm(3x5,7 out)", with - without, with, without);
  if (system("build/fdi sim --seed 1 configs/vehicle/lap.cfg > build/bench_lap.csv") != 0) return;
  const char *base = "build/fdi identify frm -y accel.OUT -u driver.OUT -r u1:4,y:1,y:4 -s 5 "
                     "-o /dev/null build/bench_lap.csv 2>/dev/null";
  char cmd[512];
  double t[2][2];
  const char *method[2] = {"rls", "gradient"};
  const int iters[2][2] = {{1, 21}, {1, 201}};
  for (int m = 0; m < 2; m++)
    for (int k = 0; k < 2; k++) {
      snprintf(cmd, sizeof cmd, "%s -M %s --iterations %d", base, method[m], iters[m][k]);
      t[m][k] = run_seconds(cmd);
    }
  printf("bench %-24s %8.2f ms/pass over 2997 samples, 125 cells (%.3f us/sample)\n",
         "identify.frm.rls", 1e3 * (t[0][1] - t[0][0]) / 20, 1e6 * (t[0][1] - t[0][0]) / 20 / 2997);
  printf("bench %-24s %8.2f ms/step over 2997 samples\n", "identify.frm.gradient",
         1e3 * (t[1][1] - t[1][0]) / 200);
}

/* Bytes per instance, for the blocks of the closed-loop FDI diagram and the demo. */
static void memory_per_instance(void) {
  const char *configs[] = {"configs/three_tank_fuzzy_rls.cfg", "configs/reactor_pfc.cfg"};
  char err[FDI_ERR_LEN];
  for (int c = 0; c < 2; c++) {
    fdi_engine *e = fdi_engine_load(configs[c], &plants, err, sizeof err);
    if (!e) {
      fprintf(stderr, "bench: %s\n", err);
      continue;
    }
    for (int i = 0; i < fdi_engine_block_count(e); i++) {
      char name[96];
      snprintf(name, sizeof name, "memory.%s", fdi_engine_block_type(e, i)->name);
      printf("bench %-24s %8zu bytes (%s in %s)\n", name, fdi_engine_block_memory(e, i),
             fdi_engine_block_name(e, i), configs[c]);
    }
    fdi_engine_free(e);
  }
}

/* Heap calls during 10 000 closed-loop scans, CVODE included: must be zero. */
static void allocations_during_scans(void) {
  char err[FDI_ERR_LEN];
  fdi_engine *e = fdi_engine_load("configs/three_tank_fuzzy_rls.cfg", NULL, err, sizeof err);
  if (!e) return;
  fdi_engine_run(e, 10, 0.0);
  alloc_counter_start();
  fdi_engine_run(e, 10000, 0.0);
  long calls = alloc_counter_stop();
  printf("bench %-24s %8ld calls in 10000 scans of the three-tank FDI diagram\n",
         "heap.during_scans", calls);
  fdi_engine_free(e);
}

/* The floor under any transport on udpm: two processes sending one byte back and forth on a
 * multicast group of this host through plain sockets, each hearing both (as LCM's receivers
 * do); round trips a second. `pin` nonzero: both on processor 0. */
static int group_socket(int port, int receive) {
  int fd = socket(AF_INET, SOCK_DGRAM, 0), one = 1;
  unsigned char ttl = 0, loop = 1;
  if (fd < 0) return -1;
  if (!receive) {
    setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
    setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop);
    return fd;
  }
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  struct ip_mreq m = {.imr_interface.s_addr = htonl(INADDR_ANY)};
  inet_pton(AF_INET, "239.255.76.67", &m.imr_multiaddr);
  if (bind(fd, (struct sockaddr *)&a, sizeof a) < 0 ||
      setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m) < 0) {
    close(fd);
    return -1;
  }
  return fd;
}

static int send_byte(int fd, int port, char c) {
  struct sockaddr_in to = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
  inet_pton(AF_INET, "239.255.76.67", &to.sin_addr);
  return sendto(fd, &c, 1, 0, (struct sockaddr *)&to, sizeof to) == 1 ? 0 : -1;
}

static int wait_byte(int fd, char want) {
  char c = 0;
  while (c != want)
    if (recv(fd, &c, 1, 0) < 0) return -1;
  return 0;
}

/* The same, polled as the live loop polls (live/live.c): non-blocking reads, yielding between
 * them, for up to 200 us, then a sleep in poll(); `size` bytes each way. */
static int wait_polling(int fd, char want, size_t size) {
  char buf[2048];
  for (;;) {
    double until = now_s() + 200e-6;
    while (now_s() < until) {
      ssize_t n = recv(fd, buf, size, MSG_DONTWAIT);
      if (n > 0 && buf[0] == want) return 0;
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return -1;
      if (n <= 0) sched_yield();
    }
    struct pollfd p = {.fd = fd, .events = POLLIN};
    if (poll(&p, 1, 100) < 0) return -1;
  }
}

static int send_polling(int fd, int port, char c, size_t size) {
  char buf[2048];
  memset(buf, 0, size), buf[0] = c;
  struct sockaddr_in to = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
  inet_pton(AF_INET, "239.255.76.67", &to.sin_addr);
  return sendto(fd, buf, size, 0, (struct sockaddr *)&to, sizeof to) == (ssize_t)size ? 0 : -1;
}

/* One side sends a datagram of size_a bytes; the other, on receiving it, answers with nb
 * datagrams of the sizes in b, of which the first is the one the first side waits for (the
 * others it drains while waiting for the next): the lockstep's pattern, a sensors message from
 * the plant, and the commands (waited for) and the residuals from the diagram. */
static double multicast_polling_us(size_t size_a, const size_t *b, int nb, int n) {
  const int port = 7692;
  int r1 = group_socket(port, 1), r2 = group_socket(port, 1), t1 = group_socket(port, 0),
      t2 = group_socket(port, 0);
  double us = -1.0;
  if (r1 >= 0 && r2 >= 0 && t1 >= 0 && t2 >= 0) {
    pid_t child = fork();
    if (child == 0) {
      for (int i = 0; i < n + 10; i++) {
        if (wait_polling(r2, 'a', size_a)) _exit(1);
        for (int k = 0; k < nb; k++)
          if (send_polling(t2, port, (char)('b' + k), b[k])) _exit(1);
      }
      _exit(0);
    }
    int ok = child > 0;
    for (int i = 0; ok && i < 10; i++)
      ok = !send_polling(t1, port, 'a', size_a) && !wait_polling(r1, 'b', b[0]);
    double t0 = now_s();
    for (int i = 0; ok && i < n; i++)
      ok = !send_polling(t1, port, 'a', size_a) && !wait_polling(r1, 'b', b[0]);
    if (ok) us = (now_s() - t0) / n * 1e6;
    if (child > 0) {
      if (!ok) kill(child, SIGKILL);
      waitpid(child, NULL, 0);
    }
  }
  if (r1 >= 0) close(r1);
  if (r2 >= 0) close(r2);
  if (t1 >= 0) close(t1);
  if (t2 >= 0) close(t2);
  return us;
}

static double multicast_round_trip_us(int pin, int n) {
  const int port = 7691;
  int r1 = group_socket(port, 1), r2 = group_socket(port, 1), t1 = group_socket(port, 0),
      t2 = group_socket(port, 0);
  double us = -1.0;
  cpu_set_t was, cpu0;
  CPU_ZERO(&cpu0);
  CPU_SET(0, &cpu0);
  int pinned = pin && sched_getaffinity(0, sizeof was, &was) == 0 &&
               sched_setaffinity(0, sizeof cpu0, &cpu0) == 0; /* the child inherits it */
  if (r1 >= 0 && r2 >= 0 && t1 >= 0 && t2 >= 0 && pinned == pin) {
    pid_t child = fork();
    if (child == 0) {
      for (int i = 0; i < n + 10; i++)
        if (wait_byte(r2, 'a') || send_byte(t2, port, 'b')) _exit(1);
      _exit(0);
    }
    int ok = child > 0;
    for (int i = 0; ok && i < 10; i++) ok = !send_byte(t1, port, 'a') && !wait_byte(r1, 'b');
    double t0 = now_s();
    for (int i = 0; ok && i < n; i++) ok = !send_byte(t1, port, 'a') && !wait_byte(r1, 'b');
    if (ok) us = (now_s() - t0) / n * 1e6;
    if (child > 0) {
      if (!ok) kill(child, SIGKILL);
      waitpid(child, NULL, 0);
    }
  }
  if (pinned) sched_setaffinity(0, sizeof was, &was);
  if (r1 >= 0) close(r1);
  if (r2 >= 0) close(r2);
  if (t1 >= 0) close(t1);
  if (t2 >= 0) close(t2);
  return us;
}

/* A copy of a live config with `line` at the start of its lcm group (build/bench/NAME). */
static int config_with_lcm_line(const char *from, const char *name, const char *line, char *out,
                                size_t len) {
  static char text[1 << 16];
  if (!read_file(from, text, sizeof text)) return 0;
  char *at = strstr(text, "lcm = {\n");
  if (!at) return 0;
  at += strlen("lcm = {\n");
  snprintf(out, len, "build/bench/%s", name);
  FILE *f = fopen(out, "w");
  if (!f) return 0;
  fprintf(f, "%.*s%s\n%s", (int)(at - text), text, line, at);
  fclose(f);
  return 1;
}

/* Wall seconds of a lockstep run of n samples; `pin` prefixes both processes (taskset). Signed
 * and checked with the key file in FDI_LCM_KEYS, or (insecure) without a key. */
static double lockstep_seconds(const char *pin, const char *plant, const char *diagram, int n,
                               int insecure) {
  const char *url = "udpm://239.255.76.67:7690?ttl=0", *env = insecure ? "FDI_LCM_KEYS=" : "",
             *flag = insecure ? "--insecure" : "";
  char cmd[2048];
  snprintf(cmd, sizeof cmd,
           "%s %s build/fdi plant --lcm '%s' -n %d %s %s 2>/dev/null & "
           "%s %s build/fdi run --lcm '%s' -n %d %s %s 2>/dev/null; wait",
           env, pin, url, n, flag, plant, env, pin, url, n, flag, diagram);
  return run_seconds(cmd);
}

/* The lockstep loop's cost a sample: the slope between runs of 1000 and 11000 samples (start-up
 * and the handshake cancel out), median of 5, against the same blocks in one engine (the scans
 * of configs/three_tank_fuzzy_rls.cfg). Both processes free, and both on one processor (the
 * loop strictly alternates: a wake-up on the same processor is the cheaper one); as configured
 * (the direct receiver of udpm_rx.c, polling 200 us before sleeping), sleeping at once
 * (spin = 0), and as before issue 21 (LCM's receive thread, spin = 0). */
static void lcm_round_trip(void) {
  static char text[1 << 16];
  if (!read_file("configs/three_tank_fuzzy_rls.cfg", text, sizeof text)) return;
  double one = ns_per_tick(text) * 1e-3;
  const char *plant = "configs/live/three_tank_plant.cfg",
             *diagram = "configs/live/three_tank_diagram.cfg";
  char plant_lcm[256], diagram_lcm[256], plant_nospin[256], diagram_nospin[256];
  /* as before issue 21: LCM's receive thread, sleeping at once for each message */
  const char *old_way = "  receiver = \"lcm\";\n  spin = 0.0;";
  if (!config_with_lcm_line(plant, "plant_lcm_receiver.cfg", old_way, plant_lcm,
                            sizeof plant_lcm) ||
      !config_with_lcm_line(diagram, "diagram_lcm_receiver.cfg", old_way, diagram_lcm,
                            sizeof diagram_lcm) ||
      !config_with_lcm_line(plant, "plant_no_spin.cfg", "  spin = 0.0;", plant_nospin,
                            sizeof plant_nospin) ||
      !config_with_lcm_line(diagram, "diagram_no_spin.cfg", "  spin = 0.0;", diagram_nospin,
                            sizeof diagram_nospin)) {
    printf("bench %-24s (not measured: the live configs cannot be read)\n", "lcm.lockstep");
    return;
  }
  /* the runs are authenticated, as a live run is by default; one without a key beside them */
  char keys[] = "build/bench/bench.keys", err[512];
  const char *names[] = {"plant", "diagram"};
  remove(keys);
  if (fdi_auth_keygen(keys, names, 2, err, sizeof err)) {
    printf("bench %-24s (not measured: %s)\n", "lcm.lockstep", err);
    return;
  }
  setenv("FDI_LCM_KEYS", keys, 1);
  int pin_ok = system("taskset -c 0 true 2>/dev/null") == 0;
  const struct {
    const char *name, *pin, *plant, *diagram;
    int insecure;
  } runs[] = {
      {"lcm.lockstep", "", plant, diagram, 0},
      {"lcm.lockstep(no key)", "", plant, diagram, 1},
      {"lcm.lockstep(one cpu)", "taskset -c 0", plant, diagram, 0},
      {"lcm.lockstep(no key,one cpu)", "taskset -c 0", plant, diagram, 1},
      {"lcm.lockstep(spin 0)", "", plant_nospin, diagram_nospin, 0},
      {"lcm.lockstep(spin 0,one cpu)", "taskset -c 0", plant_nospin, diagram_nospin, 0},
      {"lcm.lockstep(lcm thread,spin 0)", "", plant_lcm, diagram_lcm, 0},
      {"lcm.lockstep(lcm thread,spin 0,one cpu)", "taskset -c 0", plant_lcm, diagram_lcm, 0},
  };
  /* the floor polled as the live loop polls: one byte each way, and the datagrams of a
   * lockstep sample (counted on the group during a run: the plant's FDI_SENSORS, 177 bytes
   * with its authentication trailer; the diagram's FDI_COMMANDS, 163, then FDI_RESIDUALS, 208) */
  const size_t one_byte[1] = {1}, diagram_sends[2] = {163, 208};
  double floor_1 = multicast_polling_us(1, one_byte, 1, 20000);
  double floor_ls = multicast_polling_us(177, diagram_sends, 2, 20000);
  if (floor_1 > 0.0)
    printf("bench %-24s %8.1f us/round trip (plain sockets, two processes, 1 byte each way)\n",
           "udp.multicast(polling)", floor_1);
  if (floor_ls > 0.0)
    printf("bench %-24s %8.1f us/round trip (plain sockets, two processes, the lockstep's "
           "datagrams: 177 bytes one way, 163 + 208 back)\n",
           "udp.multicast(polling)", floor_ls);
  for (int pin = 0; pin <= pin_ok; pin++) {
    double us = multicast_round_trip_us(pin, 20000);
    if (us > 0.0)
      printf("bench %-24s %8.1f us/round trip (plain sockets, two processes%s)\n",
             pin ? "udp.multicast(one cpu)" : "udp.multicast", us, pin ? ", one processor" : "");
  }
  for (size_t r = 0; r < sizeof runs / sizeof runs[0]; r++) {
    if (runs[r].pin[0] && !pin_ok) continue;
    double slope[5];
    for (int k = 0; k < 5; k++) {
      double a = lockstep_seconds(runs[r].pin, runs[r].plant, runs[r].diagram, 1000,
                                  runs[r].insecure),
             b = lockstep_seconds(runs[r].pin, runs[r].plant, runs[r].diagram, 11000,
                                  runs[r].insecure);
      if (a < 0.0 || b < 0.0) {
        printf("bench %-24s (not measured: the live run failed)\n", runs[r].name);
        return;
      }
      slope[k] = (b - a) / 10000 * 1e6;
    }
    qsort(slope, 5, sizeof slope[0], cmp_double);
    /* the floor again right after: the ratio is to the mean of the two */
    double floor_after = multicast_polling_us(177, diagram_sends, 2, 20000),
           floor = 0.5 * (floor_ls + floor_after);
    printf("bench %-24s %8.1f us/sample (two processes; one engine: %.1f us/sample, LCM adds "
           "%.1f; spread %.1f to %.1f; %.2fx the lockstep's datagrams polled, %.1f us)\n",
           runs[r].name, slope[2], one, slope[2] - one, slope[0], slope[4], slope[2] / floor,
           floor);
    floor_ls = floor_after;
  }
}

/* What authentication adds to a message: the three-tank's sensor sample (three levels with
 * names and the trailer, as fdi plant sends it) signed, and received (decoded, its tag checked,
 * its counter judged), against decoding it alone, in the same run. Median of REPEATS. */
static void bench_auth(void) {
  char path[] = "/tmp/fdi_bench_keys_XXXXXX", err[512];
  int fd = mkstemp(path);
  if (fd < 0) return;
  close(fd);
  remove(path);
  const char *names[] = {"plant", "diagram"};
  fdi_auth *a = fdi_auth_keygen(path, names, 2, err, sizeof err) == 0
                    ? fdi_auth_load(path, "plant", err, sizeof err)
                    : NULL;
  remove(path);
  if (!a) {
    printf("bench %-24s (not measured: %s)\n", "auth", err);
    return;
  }
  double v[3] = {401.7, 301.8, 202.1};
  int8_t q[3] = {0, 0, 0};
  char *nm[3] = {"h1 [mm]", "h2 [mm]", "h3 [mm]"};
  fdi_signals_t m = {.utime = 1,
                     .seq = 1,
                     .t = 0.68,
                     .n = 3,
                     .values = v,
                     .quality = q,
                     .names = nm,
                     .auth = {.sender = "plant", .epoch = 1, .counter = 1}};
  unsigned char buf[512];
  int n = fdi_signals_t_encode(buf, 0, sizeof buf, &m);
  int64_t hash = __fdi_signals_t_get_hash();
  enum { N = 20000 };
  double t_dec[REPEATS], t_sign[REPEATS], t_recv[REPEATS], t_hmac[REPEATS];
  unsigned char hkey[crypto_auth_hmacsha512256_KEYBYTES] = {1}, htag[32];
  volatile int sink = 0;
  for (int r = 0; r < REPEATS; r++) {
    double vv[64];
    int8_t qq[64];
    fdi_wire_vector w;
    double t0 = now_s();
    for (int i = 0; i < N; i++)
      sink += fdi_wire_decode_vector(buf, (size_t)n, hash, 64, &w, vv, qq);
    double t1 = now_s();
    for (int i = 0; i < N; i++) fdi_auth_sign(a, "FDI_SENSORS", buf, (size_t)n);
    double t2 = now_s();
    fdi_replay rp = {.n = 0};
    for (int i = 0; i < N; i++) {
      sink += fdi_wire_decode_vector(buf, (size_t)n, hash, 64, &w, vv, qq);
      sink += fdi_auth_verify(a, "FDI_SENSORS", buf, &w.auth);
      sink += fdi_replay_admit(&rp, w.auth.sender, w.auth.epoch, 1 + i, NULL);
    }
    double t3 = now_s();
    /* the reference a tag could have been: HMAC-SHA-512-256 (crypto_auth) on the same bytes */
    crypto_auth_hmacsha512256_state hk;
    crypto_auth_hmacsha512256_init(&hk, hkey, sizeof hkey); /* its pads hashed once, as ours */
    for (int i = 0; i < N; i++) {
      crypto_auth_hmacsha512256_state st = hk;
      crypto_auth_hmacsha512256_update(&st, (const unsigned char *)"FDI_SENSORS", 12);
      crypto_auth_hmacsha512256_update(&st, buf, (size_t)n - 32);
      crypto_auth_hmacsha512256_final(&st, htag);
    }
    double t4 = now_s();
    t_dec[r] = (t1 - t0) / N, t_sign[r] = (t2 - t1) / N, t_recv[r] = (t3 - t2) / N;
    t_hmac[r] = (t4 - t3) / N;
  }
  qsort(t_dec, REPEATS, sizeof(double), cmp_double);
  qsort(t_sign, REPEATS, sizeof(double), cmp_double);
  qsort(t_recv, REPEATS, sizeof(double), cmp_double);
  qsort(t_hmac, REPEATS, sizeof(double), cmp_double);
  double dec = t_dec[REPEATS / 2] * 1e9, sign = t_sign[REPEATS / 2] * 1e9,
         recv = t_recv[REPEATS / 2] * 1e9;
  printf("bench %-24s %8.1f ns/message (%d bytes: the reference below is its decoding alone)\n",
         "auth.sign", sign, n);
  printf("bench %-24s %8.1f ns/message (decode %.1f + tag + replay window; %.1fx the decoding)\n",
         "auth.receive", recv, dec, recv / dec);
  printf("bench %-24s %8.1f ns/message\n", "wire.decode", dec);
  printf("bench %-24s %8.1f ns/message (HMAC-SHA-512-256, pads precomputed, same bytes; the tag is "
         "%.2fx it)\n",
         "auth.hmac_reference", t_hmac[REPEATS / 2] * 1e9, sign / (t_hmac[REPEATS / 2] * 1e9));
  (void)sink;
  fdi_auth_free(a);
}

/* The Kalman filter at the size of the issue's target: 3 states, 2 outputs, 1 input; beside the
 * scan overhead of the same diagram, measured in the same run. */
static void bench_kalman(int with_overhead) {
  if (with_overhead) bench_block("scan.overhead", "", ""); /* the full run prints it once, first */
  for (int steady = 1; steady >= 0; steady--) {
    char cfg[1024];
    snprintf(cfg, sizeof cfg,
             "{ name = \"b\"; type = \"kalman\"; states = 3; inputs = 1; outputs = 2; "
             "A = [0.8, 0.2, 0.0, -0.1, 0.9, 0.1, 0.0, 0.05, 0.95]; B = [1.0, 0.0, 0.5]; "
             "C = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]; Q = [0.1, 0.2, 0.05]; R = [0.5, 0.3]; "
             "mode = \"%s\"; }",
             steady ? "steady_state" : "time_varying");
    bench_block(steady ? "block.kalman(ss,n3,p2)" : "block.kalman(tv,n3,p2)", cfg,
                "\"src.OUT -> b.U\", \"src.OUT -> b.Y[0]\", \"src.OUT -> b.Y[1]\"");
  }
}

/* calc: a 10-operation expression with a conditional and a function, run by its stack machine,
 * beside the hand-wired blocks that compute the same (gain, sum, max, a comparison, select) */
static void bench_calc(void) {
  bench_block("block.calc(10 ops)",
              "{ name = \"b\"; type = \"calc\"; n = 2; "
              "expr = \"A > 0 ? (A - 32) / 1.8 + max(B, 0.5) : -A^2 + 1\"; }",
              "\"src.OUT -> b.IN[0]\", \"src.OUT -> b.IN[1]\"");
  bench_block("block.calc(A*B+C)", "{ name = \"b\"; type = \"calc\"; n = 3; expr = \"A*B + C\"; }",
              "\"src.OUT -> b.IN[0]\", \"src.OUT -> b.IN[1]\", \"src.OUT -> b.IN[2]\"");
  bench_block("block.product+sum",
              "{ name = \"p\"; type = \"product\"; }, { name = \"b\"; type = \"sum\"; }",
              "\"src.OUT -> p.IN[0]\", \"src.OUT -> p.IN[1]\", \"p.OUT -> b.IN[0]\", "
              "\"src.OUT -> b.IN[1]\"");
}

/* Seed 003's estimator and controller: param_estimate with and without the physical fit,
 * pfc with the step, ramp and parabola bases. */
static void bench_seed003(void) {
  /* param_estimate in moving mode, 300 samples fitted by output error every 300 scans: the
   * figure is the mean per scan (collecting, plus a fit's cost spread over its 300 scans) */
  bench_block("block.param_estimate(300)",
              "{ name = \"g\"; type = \"lag\"; K = -0.5; T = 20.0; }, "
              "{ name = \"b\"; type = \"param_estimate\"; mode = \"moving\"; window = 300; "
              "every = 300; }",
              "\"src.OUT -> g.IN\", \"src.OUT -> b.U\", \"g.OUT -> b.Y\"");
  /* the same with the physical third-order fit beside it (known_lag): two fits a window */
  bench_block("block.param_estimate(300,phys)",
              "{ name = \"g\"; type = \"lag\"; K = -0.5; T = 20.0; }, "
              "{ name = \"b\"; type = \"param_estimate\"; mode = \"moving\"; window = 300; "
              "every = 300; known_lag = 5.0; }",
              "\"src.OUT -> g.IN\", \"src.OUT -> b.U\", \"g.OUT -> b.Y\"");
  bench_block("block.pfc(2nd order,d=3000)",
              "{ name = \"b\"; type = \"pfc\"; model = \"second_order\"; K = 2.0; T1 = 10.0; "
              "T2 = 30.0; dead_time = 300.0; cltr = 60.0; h = 10; mv_min = -1e3; mv_max = 1e3; "
              "mv_rate = 5.0; sp = 1.0; }",
              "\"src.OUT -> b.PV\"");
  /* a fourth-order transfer-function model with the step-and-ramp basis (two coincidence points) */
  bench_block("block.pfc(tf n4,ramp)",
              "{ name = \"b\"; type = \"pfc\"; model = \"transfer\"; num = [0.02, 0.03, 0.01]; "
              "den = [1.0, -2.2, 1.8, -0.65, 0.09]; cltr = 60.0; h = 10; basis = \"ramp\"; "
              "mv_min = -1e3; mv_max = 1e3; sp = 1.0; }",
              "\"src.OUT -> b.PV\"");
  /* the same model with the parabola basis (three coincidence points) */
  bench_block("block.pfc(tf n4,parabola)",
              "{ name = \"b\"; type = \"pfc\"; model = \"transfer\"; num = [0.02, 0.03, 0.01]; "
              "den = [1.0, -2.2, 1.8, -0.65, 0.09]; cltr = 60.0; h = 10; basis = \"parabola\"; "
              "mv_min = -1e3; mv_max = 1e3; sp = 1.0; }",
              "\"src.OUT -> b.PV\"");
}

/* ---- scale ----------------------------------------------------------------------------------- */

/* A generated diagram of n blocks: chains of 50 (a sine, then gain, lag, limit, pid and a
 * threshold on the chain's signal, repeated), as scripts would write a plant's worth of loops. */
static char *big_diagram(int n) {
  size_t cap = (size_t)n * 200 + 4096, at = 0;
  char *t = malloc(cap), *c = malloc(cap);
  size_t ct = 0;
  if (!t || !c) exit(1);
  at += (size_t)snprintf(t + at, cap - at, "base_tick = 0.1;\nblocks = (\n");
  ct += (size_t)snprintf(c + ct, cap - ct, "connections = [\n");
  int chains = n / 50 > 0 ? n / 50 : 1, k = 0;
  for (int ch = 0; ch < chains; ch++) {
    char prev[64];
    at += (size_t)snprintf(t + at, cap - at,
                           "%s{ name = \"s%d\"; type = \"source.sine\"; "
                           "frequency = 0.01; }",
                           k ? ",\n" : "", ch);
    snprintf(prev, sizeof prev, "s%d.OUT", ch);
    k++;
    for (int i = 0; k < (ch + 1) * n / chains; i++, k++) {
      static const char *const kind[5][3] = {{"gain", "k = 0.99;", "IN"},
                                             {"lag", "T = 1.0;", "IN"},
                                             {"limit", "lo = -10.0; hi = 10.0;", "IN"},
                                             {"pid", "K = 0.5; Ti = 10.0;", "PV"},
                                             {"threshold", "learn = 0;", "R"}};
      const char *const *kd = kind[i % 5];
      at += (size_t)snprintf(t + at, cap - at, ",\n{ name = \"c%d_%d\"; type = \"%s\"; %s }", ch, i,
                             kd[0], kd[1]);
      ct += (size_t)snprintf(c + ct, cap - ct, "%s\"%s -> c%d_%d.%s\"", ct > 20 ? ",\n" : "", prev,
                             ch, i, kd[2]);
      if (i % 5 != 4) snprintf(prev, sizeof prev, "c%d_%d.OUT", ch, i);
    }
  }
  at += (size_t)snprintf(t + at, cap - at, "\n);\n");
  ct += (size_t)snprintf(c + ct, cap - ct, "\n];\n");
  char *all = malloc(at + ct + 1);
  if (!all) exit(1);
  memcpy(all, t, at), memcpy(all + at, c, ct + 1);
  free(t), free(c);
  return all;
}

/* ns a block-scan of a loaded engine, over about 2e6 block-scans after a tenth as many. */
static double scan_ns_per_block(fdi_engine *e) {
  int n = fdi_engine_block_count(e), ticks = (int)(2e6 / n) + 10;
  fdi_engine_run(e, ticks / 10 + 1, 0.0);
  double t0 = now_s();
  fdi_engine_run(e, ticks, 0.0);
  return (now_s() - t0) / ticks / n * 1e9;
}

/* Load time, scan cost per block (beside the 10-block diagram's) and memory per block against
 * the number of blocks. */
static void bench_scale(void) {
  const int sizes[] = {10, 100, 1000, 2000, 5000, 10000, 20000};
  char err[FDI_ERR_LEN];
  char *small_text = big_diagram(10);
  fdi_engine *small = fdi_engine_load_string(small_text, "bench", &plants, err, sizeof err);
  if (!small) {
    fprintf(stderr, "bench: %s\n", err);
    exit(1);
  }
  for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
    int n = sizes[si];
    char *text = big_diagram(n);
    double load[REPEATS], scan[REPEATS], ratio[REPEATS];
    size_t mem = 0;
    int reps = n >= 10000 ? 3 : REPEATS;
    for (int r = 0; r < reps; r++) {
      double t0 = now_s();
      fdi_engine *e = fdi_engine_load_string(text, "bench", &plants, err, sizeof err);
      load[r] = now_s() - t0;
      if (!e) {
        fprintf(stderr, "bench: %s\n", err);
        exit(1);
      }
      /* each figure beside the 10-block diagram's, measured right after it: the ratio is
       * taken pair by pair (the machine's speed drifts between pairs) */
      double ref = scan_ns_per_block(small);
      scan[r] = scan_ns_per_block(e);
      ratio[r] = scan[r] / ref;
      if (r == 0)
        for (int b = 0; b < fdi_engine_block_count(e); b++) mem += fdi_engine_block_memory(e, b);
      fdi_engine_free(e);
    }
    qsort(load, (size_t)reps, sizeof load[0], cmp_double);
    qsort(scan, (size_t)reps, sizeof scan[0], cmp_double);
    qsort(ratio, (size_t)reps, sizeof ratio[0], cmp_double);
    printf("bench scale(%5d blocks)    load %8.2f ms  scan %6.1f ns/block (%.2fx 10 blocks', "
           "%.2f-%.2f)  %6.0f bytes/block\n",
           n, load[reps / 2] * 1e3, scan[reps / 2], ratio[reps / 2], ratio[0], ratio[reps - 1],
           (double)mem / n);
    free(text);
  }
  fdi_engine_free(small);
  free(small_text);
}

/* ---- device I/O ---------------------------------------------------------------------------- */

/* A plain TCP echo on loopback, the floor of a request-answer exchange: one thread answers. */
static void *echo_loop(void *arg) {
  int fd = *(int *)arg;
  char buf[64];
  ssize_t n;
  while ((n = recv(fd, buf, sizeof buf, 0)) > 0)
    if (send(fd, buf, (size_t)n, 0) != n) break;
  return NULL;
}

static double tcp_echo_us(int rounds) {
  int ls = socket(AF_INET, SOCK_STREAM, 0), one = 1;
  setsockopt(ls, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  struct sockaddr_in a = {.sin_family = AF_INET};
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t al = sizeof a;
  if (bind(ls, (struct sockaddr *)&a, sizeof a) || listen(ls, 1) ||
      getsockname(ls, (struct sockaddr *)&a, &al))
    return NAN;
  int c = socket(AF_INET, SOCK_STREAM, 0);
  if (connect(c, (struct sockaddr *)&a, sizeof a)) return NAN;
  int srv = accept(ls, NULL, NULL);
  setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  setsockopt(srv, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  pthread_t th;
  pthread_create(&th, NULL, echo_loop, &srv);
  char msg[12] = "0123456789a", back[12];
  double t0 = now_s();
  for (int i = 0; i < rounds; i++) {
    if (send(c, msg, sizeof msg, 0) != (ssize_t)sizeof msg) break;
    size_t got = 0;
    while (got < sizeof back) {
      ssize_t n = recv(c, back + got, sizeof back - got, 0);
      if (n <= 0) break;
      got += (size_t)n;
    }
  }
  double us = (now_s() - t0) / rounds * 1e6;
  close(c);
  pthread_join(th, NULL);
  close(srv), close(ls);
  return us;
}

/* io.modbus and io.modbus_server on loopback: the scan cost of a diagram that serves 4 signals
 * (8 registers) and polls them every scan (neither waits: the figure is the blocks' own cost beside
 * the scan overhead), and the round trip of a read of the server's registers by a libmodbus
 * client (a value and its status) beside a plain TCP echo of 12 bytes on the same loopback. */
static void bench_io(void) {
  int port = 21000 + (int)(getpid() % 20000);
  char cfg[1024];
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.1;\nblocks = ( { name = \"src\"; type = \"source.sine\"; frequency = "
           "0.1; },\n  { name = \"srv\"; type = \"io.modbus_server\"; port = %d; n = 4; scale = "
           "0.01; },\n  { name = \"cli\"; type = \"io.modbus\"; port = %d; count = 4; scale = "
           "0.01; } );\nconnections = [ \"src.OUT -> srv.IN[0]\", \"src.OUT -> srv.IN[1]\", "
           "\"src.OUT -> srv.IN[2]\", \"src.OUT -> srv.IN[3]\" ];\n",
           port, port);
  printf("bench %-24s %8.1f ns/scan\n", "io.modbus(server+poll)", ns_per_tick(cfg));
  snprintf(cfg, sizeof cfg,
           "base_tick = 0.1;\nblocks = ( { name = \"src\"; type = \"source.sine\"; frequency = "
           "0.1; },\n  { name = \"srv\"; type = \"io.modbus_server\"; port = %d; n = 1; } );\n"
           "connections = [ \"src.OUT -> srv.IN\" ];\n",
           port + 1);
  char err[FDI_ERR_LEN];
  fdi_engine *e = fdi_engine_load_string(cfg, "bench", &plants, err, sizeof err);
  if (!e) {
    fprintf(stderr, "bench: %s\n", err);
    exit(1);
  }
  fdi_engine_tick(e);
  enum { ROUNDS = 5000 };
  modbus_t *m = modbus_new_tcp("127.0.0.1", port + 1);
  uint16_t regs[8];
  double rt[REPEATS], floor_us[REPEATS];
  if (!m || modbus_connect(m) != 0) {
    fprintf(stderr, "bench: no connection to io.modbus_server\n");
    exit(1);
  }
  for (int r = 0; r < REPEATS; r++) {
    double t0 = now_s();
    for (int i = 0; i < ROUNDS; i++)
      if (modbus_read_input_registers(m, 0, 2, regs) != 2) exit(1);
    rt[r] = (now_s() - t0) / ROUNDS * 1e6;
    floor_us[r] = tcp_echo_us(ROUNDS);
  }
  modbus_close(m), modbus_free(m);
  fdi_engine_free(e);
  qsort(rt, REPEATS, sizeof rt[0], cmp_double);
  qsort(floor_us, REPEATS, sizeof floor_us[0], cmp_double);
  printf("bench %-24s %8.2f us/read\n", "modbus.read(loopback)", rt[REPEATS / 2]);
  printf("bench %-24s %8.2f us/round trip\n", "tcp.echo(loopback)", floor_us[REPEATS / 2]);
}

/* bench_kalman with its own reference figures, as a group of its own */
static void bench_kalman_alone(void) { bench_kalman(1); }

int main(int argc, char **argv) {
  if (argc > 1) { /* one group of figures: `build/bench/bench lcm` */
    /* some groups' figures are read against the empty scan of the same run */
    static const struct {
      const char *name;
      void (*run)(void);
      int with_overhead;
    } groups[] = {{"lcm", lcm_round_trip, 0},
                  {"auth", bench_auth, 0},
                  {"kalman", bench_kalman_alone, 0},
                  {"glr", bench_glr, 1},
                  {"seed003", bench_seed003, 1},
                  {"calc", bench_calc, 1},
                  {"io", bench_io, 1},
                  {"scale", bench_scale, 0},
                  {"frm", bench_frm, 0},
                  {"diesel", bench_diesel, 0},
                  {"parity", bench_parity, 0}};
    for (size_t g = 0; g < sizeof groups / sizeof groups[0]; g++)
      if (strcmp(argv[1], groups[g].name) == 0) {
        if (groups[g].with_overhead) bench_block("scan.overhead", "", "");
        groups[g].run();
        return 0;
      }
    fprintf(stderr, "usage: bench [");
    for (size_t g = 0; g < sizeof groups / sizeof groups[0]; g++)
      fprintf(stderr, "%s%s", g ? " | " : "", groups[g].name);
    fprintf(stderr, "]  (no argument: every figure)\n");
    return 2;
  }
  bench_auth();
  bench_block("scan.overhead", "", "");
  bench_block("block.gain", "{ name = \"b\"; type = \"gain\"; k = 2.0; }", "\"src.OUT -> b.IN\"");
  bench_block("block.sum", "{ name = \"b\"; type = \"sum\"; }",
              "\"src.OUT -> b.IN[0]\", \"src.OUT -> b.IN[1]\"");
  bench_block("block.limit", "{ name = \"b\"; type = \"limit\"; lo = -0.5; hi = 0.5; }",
              "\"src.OUT -> b.IN\"");
  bench_block("block.lag", "{ name = \"b\"; type = \"lag\"; T = 1.0; }", "\"src.OUT -> b.IN\"");
  bench_block("block.delay", "{ name = \"b\"; type = \"delay\"; samples = 10; }",
              "\"src.OUT -> b.IN\"");
  bench_block("block.moving_average", "{ name = \"b\"; type = \"moving_average\"; window = 50; }",
              "\"src.OUT -> b.IN\"");
  bench_block("block.fault.bias", "{ name = \"b\"; type = \"fault.bias\"; bias = 1.0; }",
              "\"src.OUT -> b.IN\"");
  bench_block("block.fault.noise", "{ name = \"b\"; type = \"fault.noise\"; sigma = 1.0; }",
              "\"src.OUT -> b.IN\"");

  /* Residual evaluation at realistic sizes: 3 channels, a 2-state parity model, a 3 x 3 bank. */
  bench_block("block.parity(n2,m1,p2)",
              "{ name = \"b\"; type = \"parity\"; states = 2; inputs = 1; outputs = 2; "
              "A = [0.9, 0.1, 0.0, 0.8]; B = [0.5, 1.0]; C = [1.0, 0.0, 0.0, 1.0]; "
              "w_num = [0.2]; w_den = [1.0, -0.8]; }",
              "\"src.OUT -> b.U\", \"src.OUT -> b.Y[0]\", \"src.OUT -> b.Y[1]\"");
  bench_block(
      "block.parity_space(s2)",
      "{ name = \"b\"; type = \"parity_space\"; states = 2; inputs = 1; outputs = 2; s = 2; "
      "residuals = 4; A = [0.9, 0.1, 0.0, 0.8]; B = [0.5, 1.0]; C = [1.0, 0.0, 0.0, 1.0]; }",
      "\"src.OUT -> b.U\", \"src.OUT -> b.Y[0]\", \"src.OUT -> b.Y[1]\"");
  bench_kalman(0);
  bench_block("block.threshold.stat(3)",
              "{ name = \"b\"; type = \"threshold\"; width = 3; learn = 0; n_on = 3; }",
              "\"src.OUT -> b.R[0]\", \"src.OUT -> b.R[1]\", \"src.OUT -> b.R[2]\"");
  bench_block("block.threshold.cusum(3)",
              "{ name = \"b\"; type = \"threshold\"; width = 3; method = \"cusum\"; learn = 0; }",
              "\"src.OUT -> b.R[0]\", \"src.OUT -> b.R[1]\", \"src.OUT -> b.R[2]\"");
  bench_block("block.signature(3x3)",
              "{ name = \"b\"; type = \"signature\"; symptoms = 3; faults = 3; "
              "matrix = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]; }",
              "\"src.OUT -> b.S[0]\", \"src.OUT -> b.S[1]\", \"src.OUT -> b.S[2]\"");
  bench_block("block.alarm(3)", "{ name = \"b\"; type = \"alarm\"; width = 3; }",
              "\"src.OUT -> b.IN[0]\", \"src.OUT -> b.IN[1]\", \"src.OUT -> b.IN[2]\"");

  bench_io();
  bench_scale();
  bench_ts();
  bench_diesel();
  bench_parity();
  bench_frm();
  bench_glr();
  bench_seed003();
  /* static_limits judging every sample against learnt curves (5 bins), with a 2 s settling
   * window (20 samples of X and one S) checked per scan */
  bench_block("block.static_limits(5,20)",
              "{ name = \"b\"; type = \"static_limits\"; x_min = -1.0; x_max = 1.0; bins = 5; "
              "min_count = 2; learn = 2000; settle_inputs = 1; settle_time = 2.0; band_s = 10.0; }",
              "\"src.OUT -> b.X\", \"src.OUT -> b.Y\", \"src.OUT -> b.S\"");
  /* the same with a 60 s window (600 samples): the window's extremes are monotonic queues, so
   * the scan should cost about the same */
  bench_block(
      "block.static_limits(5,600)",
      "{ name = \"b\"; type = \"static_limits\"; x_min = -1.0; x_max = 1.0; bins = 5; "
      "min_count = 2; learn = 2000; settle_inputs = 1; settle_time = 60.0; band_s = 10.0; }",
      "\"src.OUT -> b.X\", \"src.OUT -> b.Y\", \"src.OUT -> b.S\"");

  /* RLS, 3 outputs x 5 regressors (y(k-1) of 3 outputs, u(k-1) of 2 inputs), fuzzy forgetting:
   * per output a UD update of 5 parameters and a Mamdani inference. */
  bench_block(
      "block.rls(3x5,fuzzy)",
      "{ name = \"g\"; type = \"gain\"; k = 0.5; }, "
      "{ name = \"b\"; type = \"rls\"; outputs = 3; inputs = 2; forgetting = \"fuzzy\"; }",
      "\"src.OUT -> g.IN\", \"src.OUT -> b.Y[0]\", \"g.OUT -> b.Y[1]\", \"src.OUT -> b.Y[2]\", "
      "\"g.OUT -> b.U[0]\", \"src.OUT -> b.U[1]\"");
  /* The same with noise (sigma 20) on the outputs: d_eps leaves Null and lambda moves, so the
   * box's memo rarely holds and every scan runs three whole inferences (the noise block's cost
   * is in the figure too). */
  bench_block("block.rls(3x5,fuzzy,noisy)",
              "{ name = \"g\"; type = \"gain\"; k = 0.5; }, "
              "{ name = \"n\"; type = \"fault.noise\"; sigma = 20.0; }, "
              "{ name = \"b\"; type = \"rls\"; outputs = 3; inputs = 2; forgetting = \"fuzzy\"; }",
              "\"src.OUT -> g.IN\", \"src.OUT -> n.IN\", \"n.OUT -> b.Y[0]\", \"g.OUT -> b.Y[1]\", "
              "\"n.OUT -> b.Y[2]\", \"g.OUT -> b.U[0]\", \"src.OUT -> b.U[1]\"");
  bench_block(
      "block.rls(3x5,constant)",
      "{ name = \"g\"; type = \"gain\"; k = 0.5; }, "
      "{ name = \"b\"; type = \"rls\"; outputs = 3; inputs = 2; forgetting = \"constant\"; }",
      "\"src.OUT -> g.IN\", \"src.OUT -> b.Y[0]\", \"g.OUT -> b.Y[1]\", \"src.OUT -> b.Y[2]\", "
      "\"g.OUT -> b.U[0]\", \"src.OUT -> b.U[1]\"");
  bench_block("block.pid(isa,PID,b/c)",
              "{ name = \"b\"; type = \"pid\"; K = 2.0; Ti = 10.0; Td = 1.0; b = 0.8; c = 0.2; "
              "sp = 0.5; out_min = -1e3; out_max = 1e3; out_rate = 50.0; }",
              "\"src.OUT -> b.PV\"");
  bench_block("block.voter(2oo3)",
              "{ name = \"g\"; type = \"gain\"; k = 1.1; }, "
              "{ name = \"b\"; type = \"voter\"; n = 3; deviation = 0.05; delay = 0.5; }",
              "\"src.OUT -> g.IN\", \"src.OUT -> b.IN[0]\", \"g.OUT -> b.IN[1]\", "
              "\"src.OUT -> b.IN[2]\"");
  bench_block("block.select(median,3)",
              "{ name = \"g\"; type = \"gain\"; k = 1.1; }, "
              "{ name = \"b\"; type = \"select\"; n = 3; }",
              "\"src.OUT -> g.IN\", \"src.OUT -> b.IN[0]\", \"g.OUT -> b.IN[1]\", "
              "\"src.OUT -> b.IN[2]\"");
  bench_calc();
  bench_block("block.ton", "{ name = \"b\"; type = \"ton\"; PT = 0.5; }", "\"src.OUT -> b.IN\"");

  /* A plant alone, its inputs constant (CVODE continues without restarts), and with inputs
   * that change every sample (a restart per sample, the closed-loop case). */
  bench_block("plant.three_tank.const",
              "{ name = \"q1\"; type = \"constant\"; value = 35.0; }, "
              "{ name = \"b\"; type = \"plant.three_tank\"; }",
              "\"q1.OUT -> b.Q1\", \"q1.OUT -> b.Q2\"");
  bench_block("plant.three_tank.moving",
              "{ name = \"g\"; type = \"gain\"; k = 5.0; }, "
              "{ name = \"q\"; type = \"sum\"; signs = [1.0]; bias = 33.0; }, "
              "{ name = \"b\"; type = \"plant.three_tank\"; }",
              "\"src.OUT -> g.IN\", \"g.OUT -> q.IN\", \"q.OUT -> b.Q1\", \"q.OUT -> b.Q2\"");
  /* the same with each integrator named (the model's default is the first line's) */
  bench_block("plant.three_tank.moving(bdf)",
              "{ name = \"g\"; type = \"gain\"; k = 5.0; }, "
              "{ name = \"q\"; type = \"sum\"; signs = [1.0]; bias = 33.0; }, "
              "{ name = \"b\"; type = \"plant.three_tank\"; method = \"bdf\"; }",
              "\"src.OUT -> g.IN\", \"g.OUT -> q.IN\", \"q.OUT -> b.Q1\", \"q.OUT -> b.Q2\"");
  bench_block("plant.three_tank.moving(erk)",
              "{ name = \"g\"; type = \"gain\"; k = 5.0; }, "
              "{ name = \"q\"; type = \"sum\"; signs = [1.0]; bias = 33.0; }, "
              "{ name = \"b\"; type = \"plant.three_tank\"; method = \"erk\"; }",
              "\"src.OUT -> g.IN\", \"g.OUT -> q.IN\", \"q.OUT -> b.Q1\", \"q.OUT -> b.Q2\"");

  memory_per_instance();
  allocations_during_scans();
  lcm_round_trip();

  bench_config("diagram.sensor_fault_demo", "configs/sensor_fault_demo.cfg");
  bench_config("diagram.three_tank_lq", "configs/three_tank_lq.cfg");
  bench_config("diagram.three_tank_fuzzy_rls", "configs/three_tank_fuzzy_rls.cfg");
  bench_config("diagram.three_tank_drift", "configs/three_tank_drift.cfg");
  bench_config("diagram.reactor_cascade", "configs/reactor_cascade.cfg");
  return 0;
}
