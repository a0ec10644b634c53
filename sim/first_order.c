/*
 * plant.first_order - a first-order process, with the common `dead_time` a first-order plus
 * dead time (FOPDT) process:
 *
 *   T dx/dt = K u(t - theta) - x,    Y = offset + x
 *
 * The step response from rest is Y(t) = offset + K du (1 - exp(-(t - t0 - theta) / T)).
 */
#include "fdi/plant.h"
#include "sim_types.h"

enum { P_K = FDI_PLANT_N_COMMON, P_T, P_OFFSET, P_Y0 };

static const fdi_param_desc params[] = {
    FDI_PLANT_COMMON_PARAMS,
    FDI_REAL_PARAM(P_K, "K", 1.0, "static gain"),
    FDI_REAL_PARAM(P_T, "T", 0, "time constant", .required = 1,
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .min = 0.0, .unit = "s"),
    FDI_REAL_PARAM(P_OFFSET, "offset", 0.0, "output at u = 0 in steady state"),
    FDI_REAL_PARAM(P_Y0, "y0", 0.0, "initial output, offset included"),
};

static const fdi_port_desc inputs[] = {{.name = "U", .description = "manipulated variable"}};
static const fdi_port_desc outputs[] = {{.name = "Y", .description = "process output"}};
static const char *const state_names[] = {"x"};
static const char *const state_units[] = {""};

typedef struct {
  double K, T, offset;
} fo_data;

static fdi_status fo_setup(void *data, double *x0, double *u0, fdi_init_ctx *ctx) {
  fo_data *d = data;
  const fdi_param_value *p = ctx->params;
  *d = (fo_data){.K = p[P_K].real, .T = p[P_T].real, .offset = p[P_OFFSET].real};
  x0[0] = p[P_Y0].real - d->offset;
  u0[0] = d->K != 0.0 ? x0[0] / d->K : 0.0; /* at rest */
  return FDI_OK;
}

static int fo_rhs(double t, const double *x, const double *u, double *dx, const void *data) {
  (void)t;
  const fo_data *d = data;
  dx[0] = (d->K * u[0] - x[0]) / d->T;
  return 0;
}

static int fo_jac(double t, const double *x, const double *u, double *J, const void *data) {
  (void)t, (void)x, (void)u;
  J[0] = -1.0 / ((const fo_data *)data)->T;
  return 0;
}

static int fo_jac_u(double t, const double *x, const double *u, double *Bu, const void *data) {
  (void)t, (void)x, (void)u;
  const fo_data *d = data;
  Bu[0] = d->K / d->T;
  return 0;
}

static int fo_output_jac(double t, const double *x, const double *u, double *Cx, double *Du,
                         const void *data) {
  (void)t, (void)x, (void)u, (void)data;
  Cx[0] = 1.0, Du[0] = 0.0;
  return 0;
}

static void fo_output(double t, const double *x, const double *u, double *y, const void *data) {
  (void)t, (void)u;
  y[0] = ((const fo_data *)data)->offset + x[0];
}

static const fdi_plant_model first_order = {
    .name = "first_order",
    .n_states = 1,
    .state_names = state_names,
    .state_units = state_units,
    .n_inputs = 1,
    .n_outputs = 1,
    .data_size = sizeof(fo_data),
    .setup = fo_setup,
    .rhs = fo_rhs,
    .jac = fo_jac,
    .output = fo_output,
    .jac_u = fo_jac_u,
    .output_jac = fo_output_jac,
};

FDI_PLANT_TYPE(fdi_type_plant_first_order, "plant.first_order",
               "First-order process K/(Ts+1); with dead_time, FOPDT", first_order, inputs, outputs,
               params);
