/*
 * plant.c - the adapter that makes a continuous-time model (fdi/plant.h) a block type, with
 * SUNDIALS CVODE (6.4, SUNContext API) integrating between samples.
 *
 * All solver memory is allocated at init; CVode() itself does not allocate. Between two samples
 * the input is held; the integrator is re-initialised only when the applied input changed (or a
 * projection moved the state), and a stop time keeps it from stepping past the sample.
 */
#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "fdi/plant.h"

const char *const fdi_plant_methods[] = {"bdf", "adams", "erk", NULL};
enum { METHOD_BDF, METHOD_ADAMS, METHOD_ERK };

struct fdi_plant {
  const fdi_plant_model *m;
  void *data;
  int n, nu, ny;
  double *x0;     /* initial state */
  double *u;      /* input applied to the model now */
  double *u_init; /* input before any command: the model's defaults */
  double *cmd;    /* last good command per input */
  double *hist;   /* ring of commands for the dead time, hist_len slots of nu */
  double *jbuf;   /* row-major Jacobian from the model */
  double *y;      /* outputs */
  int hist_len, hist_head;
  int delay_samples; /* dead time = delay_samples * dt + delay_frac */
  double delay_frac, dt, t;
  uint8_t in_q; /* GOOD, or UNCERTAIN while holding a lost input */
  int need_reinit, failed;
  SUNContext sun;
  N_Vector xv;
  void *cvode;
  void *erk;     /* method = erk: ARKODE's explicit Runge-Kutta stepper instead of CVODE */
  double h_last; /* erk: the last step, the first one after an input change */
  int method_adams;
  long erk_base[3]; /* erk: its counters (steps, rhs, error-test failures) at the last reset */
  SUNMatrix A;
  SUNLinearSolver LS;
  char solver_msg[160];
  fdi_plant_stats total; /* counts of the integrations before the last restart */
  long restarts, root_events;
};

/* The counts CVODE holds since its last (re)start. */
static void cvode_counts(const fdi_plant *p, fdi_plant_stats *c) {
  if (p->erk) { /* ERKStep's counters run on across resets */
    long steps = 0, nfe = 0, fails = 0;
    ERKStepGetNumSteps(p->erk, &steps);
    ERKStepGetNumRhsEvals(p->erk, &nfe);
    ERKStepGetNumErrTestFails(p->erk, &fails);
    *c = (fdi_plant_stats){.steps = steps - p->erk_base[0],
                           .rhs_evals = nfe - p->erk_base[1],
                           .err_test_fails = fails - p->erk_base[2]};
    return;
  }
  long v[6] = {0, 0, 0, 0, 0, 0};
  CVodeGetNumSteps(p->cvode, &v[0]);
  CVodeGetNumRhsEvals(p->cvode, &v[1]);
  CVodeGetNumLinSolvSetups(p->cvode, &v[2]);
  CVodeGetNumJacEvals(p->cvode, &v[3]);
  CVodeGetNumErrTestFails(p->cvode, &v[4]);
  CVodeGetNumNonlinSolvConvFails(p->cvode, &v[5]);
  *c = (fdi_plant_stats){.steps = v[0],
                         .rhs_evals = v[1],
                         .lin_setups = v[2],
                         .jac_evals = v[3],
                         .err_test_fails = v[4],
                         .conv_fails = v[5]};
}

/* A restart resets CVODE's counters: keep what it had counted. */
static void reinit(fdi_plant *p, double t0) {
  if (p->erk) {
    /* One-step method: nothing to restart but the first stage, at the new input; keep the step
     * size it had reached (its own estimate would start far smaller). */
    p->restarts++;
    if (p->h_last > 0.0) ERKStepSetInitStep(p->erk, p->h_last);
    ERKStepReset(p->erk, t0, p->xv);
    return;
  }
  fdi_plant_stats c;
  cvode_counts(p, &c);
  p->total.steps += c.steps, p->total.rhs_evals += c.rhs_evals;
  p->total.lin_setups += c.lin_setups, p->total.jac_evals += c.jac_evals;
  p->total.err_test_fails += c.err_test_fails, p->total.conv_fails += c.conv_fails;
  p->restarts++;
  CVodeReInit(p->cvode, t0, p->xv);
}

/* ---- CVODE callbacks ------------------------------------------------------------------------ */

static int cv_rhs(sunrealtype t, N_Vector x, N_Vector dx, void *user) {
  fdi_plant *p = user;
  double *d = N_VGetArrayPointer(dx);
  int rc = p->m->rhs(t, N_VGetArrayPointer(x), p->u, d, p->data);
  if (rc) return rc;
  for (int i = 0; i < p->n; i++)
    if (!isfinite(d[i])) return 1; /* recoverable: CVODE retries with a smaller step */
  return 0;
}

static int cv_jac(sunrealtype t, N_Vector x, N_Vector fx, SUNMatrix J, void *user, N_Vector t1,
                  N_Vector t2, N_Vector t3) {
  (void)fx, (void)t1, (void)t2, (void)t3;
  fdi_plant *p = user;
  int rc = p->m->jac(t, N_VGetArrayPointer(x), p->u, p->jbuf, p->data);
  if (rc) return rc;
  for (int i = 0; i < p->n; i++)
    for (int j = 0; j < p->n; j++) SM_ELEMENT_D(J, i, j) = p->jbuf[i * p->n + j];
  return 0;
}

static int cv_roots(sunrealtype t, N_Vector x, sunrealtype *g, void *user) {
  const fdi_plant *p = user;
  return p->m->roots(t, N_VGetArrayPointer(x), p->u, g, p->data);
}

/* SUNDIALS would print to stderr; keep its message for the fault report instead. */
static void cv_error(int code, const char *module, const char *function, char *msg, void *user) {
  (void)code, (void)module;
  fdi_plant *p = user;
  snprintf(p->solver_msg, sizeof p->solver_msg, "%s: %s", function, msg);
}

/* ---- Life cycle ----------------------------------------------------------------------------- */

static void plant_free(fdi_plant *p) {
  if (!p) return;
  if (p->cvode) CVodeFree(&p->cvode);
  if (p->erk) ERKStepFree(&p->erk);
  if (p->LS) SUNLinSolFree(p->LS);
  if (p->A) SUNMatDestroy(p->A);
  if (p->xv) N_VDestroy(p->xv);
  if (p->sun) SUNContext_Free(&p->sun);
  free(p->data), free(p->x0), free(p->u), free(p->u_init), free(p->cmd), free(p->hist);
  free(p->jbuf), free(p->y);
  free(p);
}

void fdi_plant_destroy(void *state) {
  fdi_plant_handle *h = state;
  plant_free(h->p);
  h->p = NULL;
}

static void fill_history(fdi_plant *p) {
  for (int s = 0; s < p->hist_len; s++)
    memcpy(&p->hist[s * p->nu], p->u_init, (size_t)p->nu * sizeof(double));
  p->hist_head = 0;
}

fdi_status fdi_plant_init(void *state, fdi_init_ctx *ctx, const fdi_plant_model *m) {
  fdi_plant_handle *h = state;
  fdi_plant *p = calloc(1, sizeof *p);
  h->p = p;
  if (!p) return fdi_param_error(ctx, -1, "out of memory");
  p->m = m;
  p->n = m->n_states;
  p->nu = m->n_inputs;
  p->ny = m->n_outputs;
  p->dt = ctx->dt;
  const fdi_param_value *pv = ctx->params;
  double dead = pv[FDI_PLANT_P_DEAD_TIME].real;
  p->delay_samples = (int)floor(dead / p->dt + 1e-9);
  p->delay_frac = dead - p->delay_samples * p->dt;
  if (p->delay_frac < 1e-9 * p->dt) p->delay_frac = 0.0;
  p->hist_len = p->delay_samples + 2;
  size_t nu = (size_t)(p->nu > 0 ? p->nu : 1), n = (size_t)p->n;
  p->data = calloc(1, m->data_size ? m->data_size : 1);
  p->x0 = calloc(n, sizeof(double));
  p->u = calloc(nu, sizeof(double));
  p->u_init = calloc(nu, sizeof(double));
  p->cmd = calloc(nu, sizeof(double));
  p->hist = calloc(nu * (size_t)p->hist_len, sizeof(double));
  p->jbuf = calloc(n * n, sizeof(double));
  p->y = calloc((size_t)(p->ny > 0 ? p->ny : 1), sizeof(double));
  if (!p->data || !p->x0 || !p->u || !p->u_init || !p->cmd || !p->hist || !p->jbuf || !p->y) {
    fdi_plant_destroy(state);
    return fdi_param_error(ctx, -1, "out of memory");
  }
  fdi_status st = m->setup(p->data, p->x0, p->u_init, ctx);
  if (st != FDI_OK) {
    fdi_plant_destroy(state);
    return st;
  }
  memcpy(p->u, p->u_init, nu * sizeof(double));
  memcpy(p->cmd, p->u_init, nu * sizeof(double));
  fill_history(p);
  p->in_q = FDI_GOOD;

  int method = (int)pv[FDI_PLANT_P_METHOD].integer;
  const char *what = NULL;
  if (SUNContext_Create(NULL, &p->sun) != 0)
    what = "SUNContext_Create";
  else if (!(p->xv = N_VNew_Serial((sunindextype)n, p->sun)))
    what = "N_VNew_Serial";
  else if (method == METHOD_ERK) {
    memcpy(N_VGetArrayPointer(p->xv), p->x0, n * sizeof(double));
    N_VEnableFusedOps_Serial(p->xv, SUNTRUE); /* one pass for a stage's linear combination */
    if (!(p->erk = ERKStepCreate(cv_rhs, 0.0, p->xv, p->sun)))
      what = "ERKStepCreate";
    else if (ERKStepSetErrHandlerFn(p->erk, cv_error, p) || ERKStepSetUserData(p->erk, p))
      what = "ERKStepSet...";
    else if (ERKStepSStolerances(p->erk, pv[FDI_PLANT_P_RTOL].real, pv[FDI_PLANT_P_ATOL].real))
      what = "ERKStepSStolerances";
    else if (ERKStepSetOrder(p->erk, 4) ||
             ERKStepSetMaxNumSteps(p->erk, pv[FDI_PLANT_P_MAX_STEPS].integer))
      what = "ERKStepSetOrder";
    else if (m->n_roots > 0 && m->roots && ERKStepRootInit(p->erk, m->n_roots, cv_roots))
      what = "ERKStepRootInit";
  } else if (p->method_adams = method == METHOD_ADAMS,
             !(p->cvode = CVodeCreate(p->method_adams ? CV_ADAMS : CV_BDF, p->sun)))
    what = "CVodeCreate";
  if (!what && !p->erk) {
    memcpy(N_VGetArrayPointer(p->xv), p->x0, n * sizeof(double));
    CVodeSetErrHandlerFn(p->cvode, cv_error, p);
    if (CVodeInit(p->cvode, cv_rhs, 0.0, p->xv) != CV_SUCCESS)
      what = "CVodeInit";
    else if (CVodeSStolerances(p->cvode, pv[FDI_PLANT_P_RTOL].real, pv[FDI_PLANT_P_ATOL].real))
      what = "CVodeSStolerances";
    else if (CVodeSetUserData(p->cvode, p) ||
             CVodeSetMaxNumSteps(p->cvode, pv[FDI_PLANT_P_MAX_STEPS].integer))
      what = "CVodeSet...";
    else if (!(p->A = SUNDenseMatrix((sunindextype)n, (sunindextype)n, p->sun)))
      what = "SUNDenseMatrix";
    else if (!(p->LS = SUNLinSol_Dense(p->xv, p->A, p->sun)))
      what = "SUNLinSol_Dense";
    else if (CVodeSetLinearSolver(p->cvode, p->LS, p->A) != CV_SUCCESS)
      what = "CVodeSetLinearSolver";
    else if (m->jac && CVodeSetJacFn(p->cvode, cv_jac) != CV_SUCCESS)
      what = "CVodeSetJacFn";
    else if (m->n_roots > 0 && m->roots && CVodeRootInit(p->cvode, m->n_roots, cv_roots))
      what = "CVodeRootInit";
  }
  if (what) {
    fdi_param_error(ctx, -1, "cannot set up the CVODE solver (%s failed%s%s)", what,
                    p->solver_msg[0] ? ": " : "", p->solver_msg);
    fdi_plant_destroy(state);
    return FDI_ERR_PARAM;
  }
  /* Outputs at t = 0, so a reader before the first scan sees the initial state. */
  m->output(0.0, p->x0, p->u, p->y, p->data);
  for (int i = 0; i < p->ny; i++) ctx->out[i][0] = (fdi_signal){.v = p->y[i], .q = FDI_GOOD};
  return FDI_OK;
}

void fdi_plant_reset(void *state) {
  fdi_plant *p = ((fdi_plant_handle *)state)->p;
  if (!p) return;
  memcpy(N_VGetArrayPointer(p->xv), p->x0, (size_t)p->n * sizeof(double));
  memcpy(p->u, p->u_init, (size_t)p->nu * sizeof(double));
  memcpy(p->cmd, p->u_init, (size_t)p->nu * sizeof(double));
  fill_history(p);
  p->t = 0.0;
  p->in_q = FDI_GOOD;
  p->failed = 0;
  p->solver_msg[0] = '\0';
  if (p->erk) {
    p->h_last = 0.0;
    ERKStepSetInitStep(p->erk, 0.0); /* its own estimate again */
    ERKStepReset(p->erk, 0.0, p->xv);
    ERKStepGetNumSteps(p->erk, &p->erk_base[0]);
    ERKStepGetNumRhsEvals(p->erk, &p->erk_base[1]);
    ERKStepGetNumErrTestFails(p->erk, &p->erk_base[2]);
  } else {
    CVodeReInit(p->cvode, 0.0, p->xv);
  }
  p->total = (fdi_plant_stats){0};
  p->restarts = p->root_events = 0;
  p->need_reinit = 0;
}

/* ---- Scans ---------------------------------------------------------------------------------- */

void fdi_plant_step(void *state, const fdi_io *io) {
  fdi_plant *p = ((fdi_plant_handle *)state)->p;
  p->m->output(p->t, N_VGetArrayPointer(p->xv), p->u, p->y, p->data);
  uint8_t q = p->failed ? FDI_BAD : p->in_q;
  for (int i = 0; i < p->ny; i++) fdi_set(&io->out[i][0], p->y[i], q);
}

static void report_failure(fdi_plant *p, const fdi_io *io, int flag, double t) {
  const char *name;
  switch (flag) {
  case CV_TOO_MUCH_WORK: name = "too many steps (raise max_steps?)"; break;
  case CV_TOO_MUCH_ACC: name = "accuracy not reachable (loosen rtol/atol?)"; break;
  case CV_ERR_FAILURE: name = "repeated error test failures"; break;
  case CV_CONV_FAILURE: name = "repeated convergence failures"; break;
  case CV_RHSFUNC_FAIL:
  case CV_UNREC_RHSFUNC_ERR: name = "the right-hand side failed"; break;
  case CV_FIRST_RHSFUNC_ERR: name = "the right-hand side failed at the first call"; break;
  case CV_REPTD_RHSFUNC_ERR: name = "the right-hand side failed repeatedly"; break;
  case CV_LSETUP_FAIL:
  case CV_LSOLVE_FAIL: name = "the linear solver failed"; break;
  default: name = "solver error"; break;
  }
  const double *x = N_VGetArrayPointer(p->xv);
  char buf[sizeof io->fault->msg];
  int len =
      snprintf(buf, sizeof buf, "CVODE stopped at t = %.6g s: %s (flag %d); state", t, name, flag);
  for (int i = 0; i < p->n && len > 0 && (size_t)len < sizeof buf; i++)
    len += snprintf(buf + len, sizeof buf - (size_t)len, "%s %s = %.6g %s", i ? "," : "",
                    p->m->state_names ? p->m->state_names[i] : "x", x[i],
                    p->m->state_units ? p->m->state_units[i] : "");
  memcpy(io->fault->msg, buf, sizeof buf);
  io->fault->code = FDI_ERR_RUNTIME;
  p->failed = 1;
  for (int i = 0; i < p->ny; i++) io->out[i][0].q = FDI_BAD;
}

/* One call of the solver up to t1, never past it. CV_ROOT_RETURN and ARK_ROOT_RETURN are both 2,
 * and the failures of both are negative. */
static int advance(fdi_plant *p, double t1, sunrealtype *tret) {
  if (!p->erk) {
    CVodeSetStopTime(p->cvode, t1);
    return CVode(p->cvode, t1, p->xv, tret, CV_NORMAL);
  }
  ERKStepSetStopTime(p->erk, t1);
  int flag = ERKStepEvolve(p->erk, t1, p->xv, tret, ARK_NORMAL);
  sunrealtype h = 0.0;
  /* the step it would take next is the best first step after an input change; the last one may
   * have been cut short by the stop time */
  if (ERKStepGetCurrentStep(p->erk, &h) == ARK_SUCCESS && h > 0.0) p->h_last = h;
  return flag;
}

/* Integrates [t0, t1] with input u held. */
static int integrate(fdi_plant *p, const fdi_io *io, double t0, double t1, const double *u) {
  if (t1 <= t0) return 0;
  if (p->need_reinit || memcmp(u, p->u, (size_t)p->nu * sizeof(double)) != 0) {
    memcpy(p->u, u, (size_t)p->nu * sizeof(double));
    reinit(p, t0);
    p->need_reinit = 0;
  }
  sunrealtype tret = t0;
  int flag = advance(p, t1, &tret);
  /* A switching surface crossed inside the interval: stop there, put the state on the surface,
   * restart, and go on to t1 (a bound on the events keeps a chattering model from looping). */
  for (int events = 0; flag == CV_ROOT_RETURN && events < 1000; events++) {
    p->root_events++;
    if (p->m->project) p->m->project(N_VGetArrayPointer(p->xv), p->data);
    reinit(p, tret);
    flag = advance(p, t1, &tret);
  }
  if (flag < 0) {
    report_failure(p, io, flag, tret);
    return -1;
  }
  if (p->m->project && p->m->project(N_VGetArrayPointer(p->xv), p->data)) p->need_reinit = 1;
  return 0;
}

void fdi_plant_update(void *state, const fdi_io *io) {
  fdi_plant *p = ((fdi_plant_handle *)state)->p;
  if (p->failed) return;
  p->in_q = FDI_GOOD;
  for (int i = 0; i < p->nu; i++) {
    if (!io->in_connected[i]) continue; /* the default stays */
    const fdi_signal *s = &io->in[i][0];
    if (fdi_usable(s))
      p->cmd[i] = s->v;
    else
      p->in_q = FDI_UNCERTAIN; /* actuator holds its last good command */
  }
  /* Ring of commands: slot head is the newest. The input applied during [t, t + dt) is the
   * command of d samples ago, and of d + 1 samples ago before t + delay_frac. */
  p->hist_head = (p->hist_head + 1) % p->hist_len;
  memcpy(&p->hist[p->hist_head * p->nu], p->cmd, (size_t)p->nu * sizeof(double));
  int d = p->delay_samples;
  const double *u_new = &p->hist[((p->hist_head - d + p->hist_len) % p->hist_len) * p->nu];
  const double *u_old = &p->hist[((p->hist_head - d - 1 + 2 * p->hist_len) % p->hist_len) * p->nu];
  double t0 = p->t, t1 = p->t + p->dt, split = t0 + p->delay_frac;
  if (p->delay_frac > 0.0 && integrate(p, io, t0, split, u_old)) return;
  if (integrate(p, io, p->delay_frac > 0.0 ? split : t0, t1, u_new)) return;
  p->t = t1;
}

/* ---- Snapshots ------------------------------------------------------------------------------ */

/* What a snapshot needs beyond the engine's memory: the state vector, the inputs and their dead
 * time's history, the time, and the solver's counters. The integrator's own history (BDF order,
 * step) is not portable: a snapshot is a restart point, in the run that saves as in the one
 * restored, so the two carry on identically (in closed loop the integrator restarts at every
 * sample anyway). */
typedef struct {
  double t, h_last;
  int32_t hist_head, failed, in_q, pad;
  int64_t restarts, root_events;
  fdi_plant_stats total;
} plant_snap;

static size_t snap_doubles(const fdi_plant *p) {
  return (size_t)p->n + 2 * (size_t)p->nu + (size_t)p->nu * (size_t)p->hist_len;
}

static size_t plant_snap_size(const void *state) {
  const fdi_plant *p = ((const fdi_plant_handle *)state)->p;
  return sizeof(plant_snap) + snap_doubles(p) * sizeof(double);
}

static void plant_snap_save(void *state, void *buf) {
  fdi_plant *p = ((fdi_plant_handle *)state)->p;
  plant_snap h = {.t = p->t,
                  .h_last = p->h_last,
                  .hist_head = p->hist_head,
                  .failed = p->failed,
                  .in_q = p->in_q,
                  .restarts = p->restarts,
                  .root_events = p->root_events,
                  .total = p->total};
  unsigned char *c = buf;
  memcpy(c, &h, sizeof h);
  double *d = (double *)(void *)(c + sizeof h);
  memcpy(d, N_VGetArrayPointer(p->xv), (size_t)p->n * sizeof(double)), d += p->n;
  memcpy(d, p->u, (size_t)p->nu * sizeof(double)), d += p->nu;
  memcpy(d, p->cmd, (size_t)p->nu * sizeof(double)), d += p->nu;
  memcpy(d, p->hist, (size_t)(p->nu * p->hist_len) * sizeof(double));
  p->need_reinit = 1; /* the restart point */
}

static fdi_status plant_snap_restore(void *state, const void *buf, size_t len, char *err,
                                     size_t err_len) {
  fdi_plant *p = ((fdi_plant_handle *)state)->p;
  if (len != plant_snap_size(state)) {
    snprintf(err, err_len,
             "a plant's snapshot of %zu bytes where this model (%d states, %d inputs, %d samples "
             "of dead time) takes %zu",
             len, p->n, p->nu, p->delay_samples, plant_snap_size(state));
    return FDI_ERR_CONFIG;
  }
  plant_snap h;
  memcpy(&h, buf, sizeof h);
  const double *d = (const double *)(const void *)((const unsigned char *)buf + sizeof h);
  for (size_t i = 0; i < snap_doubles(p); i++)
    if (!isfinite(d[i])) {
      snprintf(err, err_len, "a plant's snapshot with a value that is not finite");
      return FDI_ERR_CONFIG;
    }
  p->t = h.t, p->h_last = h.h_last, p->hist_head = h.hist_head, p->failed = h.failed;
  p->in_q = (uint8_t)h.in_q, p->restarts = h.restarts, p->root_events = h.root_events;
  p->total = h.total;
  memcpy(N_VGetArrayPointer(p->xv), d, (size_t)p->n * sizeof(double)), d += p->n;
  memcpy(p->u, d, (size_t)p->nu * sizeof(double)), d += p->nu;
  memcpy(p->cmd, d, (size_t)p->nu * sizeof(double)), d += p->nu;
  memcpy(p->hist, d, (size_t)(p->nu * p->hist_len) * sizeof(double));
  p->need_reinit = 1;
  return FDI_OK;
}

const fdi_snapshot_ops fdi_plant_snapshot = {
    .size = plant_snap_size, .save = plant_snap_save, .restore = plant_snap_restore};

/* ---- Analysis ------------------------------------------------------------------------------- */

const fdi_plant_model *fdi_plant_model_of(const void *state) {
  const fdi_plant *p = ((const fdi_plant_handle *)state)->p;
  return p ? p->m : NULL;
}
const void *fdi_plant_data_of(const void *state) {
  const fdi_plant *p = ((const fdi_plant_handle *)state)->p;
  return p ? p->data : NULL;
}
const double *fdi_plant_state_of(const void *state) {
  const fdi_plant *p = ((const fdi_plant_handle *)state)->p;
  return p ? N_VGetArrayPointer(p->xv) : NULL;
}
const double *fdi_plant_input_of(const void *state) {
  const fdi_plant *p = ((const fdi_plant_handle *)state)->p;
  return p ? p->u : NULL;
}

static int dynamic_states(const fdi_plant_model *m) {
  return m->n_dynamic > 0 ? m->n_dynamic : m->n_states;
}

/* Central-difference step: the cube root of the machine epsilon, scaled. */
static double fd_step(double v) { return 6e-6 * fmax(fabs(v), 1e-3); }

fdi_status fdi_plant_linearize_numeric(const fdi_plant_model *m, const void *data, const double *x,
                                       const double *u, double *A, double *B, double *C,
                                       double *D) {
  int n = m->n_states, nd = dynamic_states(m), nu = m->n_inputs, ny = m->n_outputs;
  double *xp = malloc((size_t)n * sizeof *xp), *up = malloc((size_t)(nu + 1) * sizeof *up);
  double *f1 = malloc((size_t)n * sizeof *f1), *f2 = malloc((size_t)n * sizeof *f2);
  double *y1 = malloc((size_t)(ny + 1) * sizeof *y1), *y2 = malloc((size_t)(ny + 1) * sizeof *y2);
  fdi_status st = FDI_OK;
  if (!xp || !up || !f1 || !f2 || !y1 || !y2) st = FDI_ERR_NOMEM;
  for (int j = 0; st == FDI_OK && j < nd + nu; j++) {
    memcpy(xp, x, (size_t)n * sizeof *xp);
    memcpy(up, u, (size_t)nu * sizeof *up);
    double *v = j < nd ? &xp[j] : &up[j - nd], h = fd_step(*v), v0 = *v;
    *v = v0 + h;
    if (m->rhs(0.0, xp, up, f1, data)) st = FDI_ERR_RUNTIME;
    m->output(0.0, xp, up, y1, data);
    *v = v0 - h;
    if (m->rhs(0.0, xp, up, f2, data)) st = FDI_ERR_RUNTIME;
    m->output(0.0, xp, up, y2, data);
    for (int i = 0; i < nd; i++) {
      double g = (f1[i] - f2[i]) / (2.0 * h);
      if (j < nd)
        A[i * nd + j] = g;
      else
        B[i * nu + (j - nd)] = g;
    }
    for (int i = 0; i < ny; i++) {
      double g = (y1[i] - y2[i]) / (2.0 * h);
      if (j < nd)
        C[i * nd + j] = g;
      else
        D[i * nu + (j - nd)] = g;
    }
  }
  free(xp), free(up), free(f1), free(f2), free(y1), free(y2);
  return st;
}

fdi_status fdi_plant_linearize_how(const fdi_plant_model *m, const void *data, const double *x,
                                   const double *u, double *A, double *B, double *C, double *D,
                                   int *analytic) {
  int n = m->n_states, nd = dynamic_states(m), nu = m->n_inputs, ny = m->n_outputs;
  fdi_status st = fdi_plant_linearize_numeric(m, data, x, u, A, B, C, D);
  int how[4] = {0, 0, 0, 0};
  double *J = malloc((size_t)(n * n + n * nu + ny * n + ny * nu + 1) * sizeof *J);
  if (!J) st = FDI_ERR_NOMEM;
  double *Bu = J + n * n, *Cx = Bu + n * nu, *Du = Cx + ny * n;
  /* the model's own Jacobians replace the differences, restricted to the dynamic states */
  if (st == FDI_OK && m->jac && m->jac(0.0, x, u, J, data) == 0) {
    for (int i = 0; i < nd; i++)
      for (int j = 0; j < nd; j++) A[i * nd + j] = J[i * n + j];
    how[0] = 1;
  }
  if (st == FDI_OK && m->jac_u && m->jac_u(0.0, x, u, Bu, data) == 0) {
    for (int i = 0; i < nd; i++)
      for (int j = 0; j < nu; j++) B[i * nu + j] = Bu[i * nu + j];
    how[1] = 1;
  }
  if (st == FDI_OK && m->output_jac && m->output_jac(0.0, x, u, Cx, Du, data) == 0) {
    for (int i = 0; i < ny; i++) {
      for (int j = 0; j < nd; j++) C[i * nd + j] = Cx[i * n + j];
      for (int j = 0; j < nu; j++) D[i * nu + j] = Du[i * nu + j];
    }
    how[2] = how[3] = 1;
  }
  free(J);
  if (analytic) memcpy(analytic, how, sizeof how);
  return st;
}

fdi_status fdi_plant_linearize(const fdi_plant_model *m, const void *data, const double *x,
                               const double *u, double *A, double *B, double *C, double *D) {
  return fdi_plant_linearize_how(m, data, x, u, A, B, C, D, NULL);
}

/* Solves the m x m system M z = b in place by Gaussian elimination with partial pivoting. */
static int solve_small(double *M, double *b, int m) {
  for (int c = 0; c < m; c++) {
    int piv = c;
    for (int r = c + 1; r < m; r++)
      if (fabs(M[r * m + c]) > fabs(M[piv * m + c])) piv = r;
    if (fabs(M[piv * m + c]) < 1e-300) return -1;
    for (int k = 0; k < m; k++) {
      double t = M[c * m + k];
      M[c * m + k] = M[piv * m + k];
      M[piv * m + k] = t;
    }
    double t = b[c];
    b[c] = b[piv];
    b[piv] = t;
    for (int r = c + 1; r < m; r++) {
      double f = M[r * m + c] / M[c * m + c];
      for (int k = c; k < m; k++) M[r * m + k] -= f * M[c * m + k];
      b[r] -= f * b[c];
    }
  }
  for (int c = m - 1; c >= 0; c--) {
    for (int k = c + 1; k < m; k++) b[c] -= M[c * m + k] * b[k];
    b[c] /= M[c * m + c];
  }
  return 0;
}

double fdi_plant_equilibrium(const fdi_plant_model *m, const void *data, const double *x,
                             double *u) {
  int n = m->n_states, nd = dynamic_states(m), nu = m->n_inputs, ny = m->n_outputs;
  double *A = malloc((size_t)(nd * nd) * sizeof *A), *B = malloc((size_t)(nd * nu + 1) * sizeof *B);
  double *C = malloc((size_t)(ny * nd + 1) * sizeof *C),
         *D = malloc((size_t)(ny * nu + 1) * sizeof *D);
  double *f = malloc((size_t)n * sizeof *f), *M = malloc((size_t)(nu * nu + 1) * sizeof *M);
  double *g = malloc((size_t)(nu + 1) * sizeof *g);
  double norm = INFINITY;
  if (A && B && C && D && f && M && g) {
    for (int it = 0; it < 50; it++) {
      if (m->rhs(0.0, x, u, f, data)) break;
      norm = 0.0;
      for (int i = 0; i < nd; i++) norm += f[i] * f[i];
      norm = sqrt(norm);
      if (norm < 1e-15 || fdi_plant_linearize(m, data, x, u, A, B, C, D) != FDI_OK) break;
      /* Gauss-Newton: (B^T B) du = -B^T f */
      for (int a = 0; a < nu; a++) {
        g[a] = 0.0;
        for (int i = 0; i < nd; i++) g[a] -= B[i * nu + a] * f[i];
        for (int b = 0; b < nu; b++) {
          M[a * nu + b] = 0.0;
          for (int i = 0; i < nd; i++) M[a * nu + b] += B[i * nu + a] * B[i * nu + b];
        }
      }
      if (solve_small(M, g, nu)) break;
      for (int a = 0; a < nu; a++) u[a] += g[a];
    }
  }
  free(A), free(B), free(C), free(D), free(f), free(M), free(g);
  return norm;
}

fdi_status fdi_plant_get_stats(const void *state, fdi_plant_stats *st) {
  const fdi_plant *p = ((const fdi_plant_handle *)state)->p;
  if (!p || (!p->cvode && !p->erk)) return FDI_ERR_ARG;
  fdi_plant_stats c;
  cvode_counts(p, &c);
  *st = p->total;
  st->steps += c.steps, st->rhs_evals += c.rhs_evals, st->lin_setups += c.lin_setups;
  st->jac_evals += c.jac_evals, st->err_test_fails += c.err_test_fails;
  st->conv_fails += c.conv_fails;
  st->restarts = p->restarts;
  st->root_events = p->root_events;
  st->solver = p->erk ? "ARKODE ERK" : p->method_adams ? "CVODE Adams" : "CVODE BDF";
  return FDI_OK;
}

const fdi_plant_ops fdi_plant_capability = {.model = fdi_plant_model_of,
                                            .data = fdi_plant_data_of,
                                            .x = fdi_plant_state_of,
                                            .u = fdi_plant_input_of,
                                            .stats = fdi_plant_get_stats};
