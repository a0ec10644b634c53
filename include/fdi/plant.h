/*
 * fdi/plant.h - continuous-time plant models, integrated by SUNDIALS CVODE, as block types.
 *
 * A model declares its states, its right-hand side dx/dt = f(t, x, u), its outputs
 * y = g(t, x, u) and its parameters; fdi_plant_* turn it into a block type, so one config holds
 * plant, controller and FDI in one scan. The block has no direct feedthrough:
 *
 *   step   (scan k, in data-flow order)   Y(k) = g(t_k, x(t_k), u held over the last interval)
 *   update (end of scan k)                integrate x from t_k to t_k + Ts with u(k) held (ZOH)
 *
 * CVODE is restarted (CVodeReInit) at every sample where the applied input changes and never
 * steps past the sample instant (CVodeSetStopTime), so it never integrates across an input step.
 * Every plant has the parameters `method` (bdf | adams), `rtol`, `atol`, `max_steps` and
 * `dead_time` (a transport delay on all inputs, any multiple of the period or not: the interval
 * is split where the delayed input switches).
 *
 * A BAD or non-finite input holds the last good value (an actuator keeps its position when the
 * command is lost) and marks the outputs UNCERTAIN. A solver failure raises io->fault with the
 * time, the solver's message and the state, marks the outputs BAD and stops the run.
 *
 * No SUNDIALS type appears here: a model is plain C and could run under another integrator.
 */
#ifndef FDI_PLANT_H
#define FDI_PLANT_H

#include "export.h"

#include "block.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fdi_plant_model {
  const char *name;
  int n_states;
  int n_dynamic; /* leading states that are dynamic; the rest are totalisers (integrals of flows),
                    left out of equilibria and linearisations. 0 means all. */
  const char *const *state_names;
  const char *const *state_units;
  int n_inputs;     /* equal to the block type's n_inputs (scalar ports) */
  int n_outputs;    /* equal to the block type's n_outputs (scalar ports) */
  size_t data_size; /* model data derived from the parameters by setup() */
  /* Validates the parameters (fdi_param_error names the one at fault), fills data, the initial
   * state x0 and the input u0 applied before the first command (and for ever by an unconnected
   * optional input); u0 comes zeroed. */
  fdi_status (*setup)(void *data, double *x0, double *u0, fdi_init_ctx *ctx);
  /* dx/dt; 0 on success, > 0 recoverable (CVODE retries a smaller step), < 0 fatal. */
  int (*rhs)(double t, const double *x, const double *u, double *dxdt, const void *data);
  /* Optional: J = df/dx, row-major n_states x n_states; same return convention. */
  int (*jac)(double t, const double *x, const double *u, double *J, const void *data);
  /* Outputs from the state and the applied input. */
  void (*output)(double t, const double *x, const double *u, double *y, const void *data);
  /* Optional: brings x back into its feasible set (levels in [0, h_max]); 1 when it moved. */
  int (*project)(double *x, const void *data);
  /* Optional, for linearisation (fdi linearize): Bu = df/du (n_states x n_inputs), and the
   * outputs' Jacobians Cx = dy/dx (n_outputs x n_states) and Du = dy/du (n_outputs x n_inputs),
   * row-major; 0 on success. Where a model gives them (and jac), the linearisation is exact. */
  int (*jac_u)(double t, const double *x, const double *u, double *Bu, const void *data);
  int (*output_jac)(double t, const double *x, const double *u, double *Cx, double *Du,
                    const void *data);
  /* Optional: switching surfaces g_i(t, x, u), n_roots of them, where the right-hand side
   * changes form (a tank full or empty). CVODE's rootfinding stops the integration where one
   * crosses zero; the adapter projects the state there and restarts, so no step straddles the
   * switch. 0 on success. */
  int n_roots;
  int (*roots)(double t, const double *x, const double *u, double *g, const void *data);
} fdi_plant_model;

/* Parameters every plant has, first in its parameter table. */
enum {
  FDI_PLANT_P_METHOD,
  FDI_PLANT_P_RTOL,
  FDI_PLANT_P_ATOL,
  FDI_PLANT_P_MAX_STEPS,
  FDI_PLANT_P_DEAD_TIME,
  FDI_PLANT_N_COMMON
};

FDI_API extern const char *const fdi_plant_methods[]; /* "bdf", "adams", NULL */

/* The parameters every plant has; a model whose default integrator is not BDF names its own
 * with FDI_PLANT_COMMON_PARAMS_WITH("erk"). */
#define FDI_PLANT_COMMON_PARAMS FDI_PLANT_COMMON_PARAMS_WITH("bdf")
#define FDI_PLANT_COMMON_PARAMS_WITH(default_method)                                               \
  [FDI_PLANT_P_METHOD] = {.name = "method",                                                        \
                          .kind = FDI_PARAM_ENUM,                                                  \
                          .def_str = default_method,                                               \
                          .enum_values = fdi_plant_methods,                                        \
                          .description = "integrator: bdf or adams (CVODE), or erk (ARKODE's "     \
                                         "explicit Runge-Kutta, order 5): docs/plants.md"},        \
  [FDI_PLANT_P_RTOL] = {.name = "rtol",                                                            \
                        .kind = FDI_PARAM_REAL,                                                    \
                        .def = 1e-8,                                                               \
                        .limits = FDI_HAS_MIN | FDI_HAS_MAX | FDI_MIN_OPEN,                        \
                        .min = 0.0,                                                                \
                        .max = 1e-2,                                                               \
                        .description = "relative tolerance"},                                      \
  [FDI_PLANT_P_ATOL] = {.name = "atol",                                                            \
                        .kind = FDI_PARAM_REAL,                                                    \
                        .def = 1e-10,                                                              \
                        .limits = FDI_HAS_MIN | FDI_MIN_OPEN,                                      \
                        .min = 0.0,                                                                \
                        .description = "absolute tolerance, in state units"},                      \
  [FDI_PLANT_P_MAX_STEPS] = {.name = "max_steps",                                                  \
                             .kind = FDI_PARAM_INT,                                                \
                             .def = 5000,                                                          \
                             .limits = FDI_HAS_MIN,                                                \
                             .min = 1,                                                             \
                             .description = "solver steps allowed per sample"},                    \
  [FDI_PLANT_P_DEAD_TIME] = {.name = "dead_time",                                                  \
                             .kind = FDI_PARAM_REAL,                                               \
                             .def = 0.0,                                                           \
                             .limits = FDI_HAS_MIN,                                                \
                             .min = 0.0,                                                           \
                             .unit = "s",                                                          \
                             .description = "transport delay on every input"}

/* Block entry points shared by every plant type. */
FDI_API fdi_status fdi_plant_init(void *state, fdi_init_ctx *ctx, const fdi_plant_model *model);
FDI_API void fdi_plant_step(void *state, const fdi_io *io);
FDI_API void fdi_plant_update(void *state, const fdi_io *io);
FDI_API void fdi_plant_reset(void *state);
FDI_API void fdi_plant_destroy(void *state);

/* The plant capability (fdi/block.h) every plant type has: model, data, state, input, stats. */
FDI_API extern const fdi_plant_ops fdi_plant_capability;
FDI_API extern const fdi_snapshot_ops fdi_plant_snapshot;

/* The block state of a plant: a handle to memory the adapter allocates at init. */
typedef struct fdi_plant fdi_plant;
typedef struct {
  fdi_plant *p;
} fdi_plant_handle;

/* Defines the block type `ident` for `model` (all arrays must be static). */
#define FDI_PLANT_TYPE(ident, type_name, text, model, in_ports, out_ports, param_table)            \
  static fdi_status ident##_init(void *state, fdi_init_ctx *ctx) {                                 \
    return fdi_plant_init(state, ctx, &(model));                                                   \
  }                                                                                                \
  const fdi_block_type ident = {.name = type_name,                                                 \
                                .summary = text,                                                   \
                                .inputs = in_ports,                                                \
                                .n_inputs = FDI_COUNT(in_ports),                                   \
                                .outputs = out_ports,                                              \
                                .n_outputs = FDI_COUNT(out_ports),                                 \
                                .params = param_table,                                             \
                                .n_params = FDI_COUNT(param_table),                                \
                                .state_size = sizeof(fdi_plant_handle),                            \
                                .init = ident##_init,                                              \
                                .step = fdi_plant_step,                                            \
                                .update = fdi_plant_update,                                        \
                                .reset = fdi_plant_reset,                                          \
                                .destroy = fdi_plant_destroy,                                      \
                                .plant = &fdi_plant_capability,                                    \
                                .snapshot = &fdi_plant_snapshot}

/* ---- Analysis of a loaded plant block (for design tools and tests) -------------------------- */

/* The integrator's work since the start (or reset) of a plant block: the solver's counters
 * summed over its restarts (one per input change). */
typedef struct fdi_plant_stats {
  long steps, rhs_evals, lin_setups, jac_evals, err_test_fails, conv_fails, restarts;
  long root_events;   /* switching surfaces crossed (the restarts they caused are in restarts) */
  const char *solver; /* "CVODE BDF", "CVODE Adams" or "ARKODE ERK" (the method parameter) */
} fdi_plant_stats;
FDI_API fdi_status fdi_plant_get_stats(const void *state, fdi_plant_stats *st);

/* The model and its current state and applied input, for a plant block's state pointer. */
FDI_API const fdi_plant_model *fdi_plant_model_of(const void *state);
FDI_API const void *fdi_plant_data_of(const void *state);
FDI_API const double *fdi_plant_state_of(const void *state);
FDI_API const double *fdi_plant_input_of(const void *state);

/* Linearisation at (x, u) over the nd dynamic states: A (nd x nd), B (nd x m), C (p x nd),
 * D (p x m), row-major; from the model's analytic Jacobians (jac, jac_u, output_jac) where it
 * has them, else by central differences. `analytic` (may be NULL) gets, for A, B, C, D in turn,
 * 1 where the model's Jacobian gave the matrix. */
FDI_API fdi_status fdi_plant_linearize(const fdi_plant_model *m, const void *data, const double *x,
                                       const double *u, double *A, double *B, double *C, double *D);
FDI_API fdi_status fdi_plant_linearize_how(const fdi_plant_model *m, const void *data,
                                           const double *x, const double *u, double *A, double *B,
                                           double *C, double *D, int *analytic);
/* The same by central differences only (to check a model's Jacobians against). */
FDI_API fdi_status fdi_plant_linearize_numeric(const fdi_plant_model *m, const void *data,
                                               const double *x, const double *u, double *A,
                                               double *B, double *C, double *D);
/* The inputs that hold x at rest (dx/dt = 0 over the dynamic states), by Gauss-Newton from the
 * guess in u. Returns the norm of dx/dt left, in state units per second. */
FDI_API double fdi_plant_equilibrium(const fdi_plant_model *m, const void *data, const double *x,
                                     double *u);

#ifdef __cplusplus
}
#endif
#endif /* FDI_PLANT_H */
